"""The ``offshore-crane`` command line."""

from __future__ import annotations

import argparse
import math
import sys
import textwrap
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from . import __version__
from ._core import InvalidInputError
from .animation import MAX_FRAMES
from .files import save_figure, write_csv
from .integrate import integrate_forces, integrate_prescribed_motion
from .model import CraneParams, energy

if TYPE_CHECKING:
    from .campaign import Campaign
    from .reproduce import ExperimentResult
    from .results import SimulationResult

__all__ = ["main"]


def _zero_crossing_period(t: np.ndarray, v: np.ndarray) -> float:
    up = np.nonzero((v[:-1] < 0) & (v[1:] >= 0))[0]
    crossings = t[up] - v[up] * (t[up + 1] - t[up]) / (v[up + 1] - v[up])
    return float((crossings[-1] - crossings[0]) / (len(crossings) - 1))


def swing(args: argparse.Namespace) -> int:
    """A 20 t container swinging on a 10 m rope, simulated three ways."""
    p = CraneParams()
    l0, sway0, dt, duration = 10.0, args.sway_deg * np.pi / 180.0, 1e-3, args.duration
    steps = round(duration / dt)
    g = p.gravity
    print(
        f"offshore-crane {__version__}: a {p.payload_mass / 1000:.0f} t load on a {l0:.0f} m rope, "
        f"released at {args.sway_deg:g} deg of lateral sway, still water, RK4 at dt = {dt * 1e3:g} ms\n"
    )

    # 1. Crane held still: a spherical pendulum, period 2 pi sqrt(l/g) (plus an amplitude term).
    hold = np.tile([0.0, 0.0, l0], (2 * steps + 1, 1))
    zero = np.zeros_like(hold)
    started = time.perf_counter()
    held = integrate_prescribed_motion(p, hold, zero, zero, dt, sway0=[sway0, 0.0])
    elapsed = time.perf_counter() - started
    small = 2 * np.pi * np.sqrt(l0 / g)
    large = small * (1 + sway0**2 / 16)
    print("gantry, trolley and hoist held:")
    print(
        f"  period {_zero_crossing_period(held.t, held.lateral_sway):.4f} s; small-angle theory "
        f"{small:.4f} s, with the amplitude correction (1 + a^2/16) {large:.4f} s"
    )
    print(
        f"  hoist force {held.u[:, 2].min() / 1e3:.1f} to {held.u[:, 2].max() / 1e3:.1f} kN "
        f"(m_p g = {p.payload_mass * g / 1e3:.1f} kN)"
    )

    # 2. Gantry and trolley free, the hoist pulling with the load's weight. A constant force
    #    is no brake: the sway's centripetal pull makes the rope creep out (second order in
    #    the amplitude), so this runs at a tenth of the amplitude for three periods.
    fl = -p.payload_mass * g
    coupled = 2 * np.pi * np.sqrt(p.trolley_mass * l0 / (g * (p.trolley_mass + p.payload_mass)))
    n_free = round(3 * coupled / dt)
    u = np.tile([0.0, 0.0, fl], (n_free, 1))
    q0 = [0.0, 0.0, l0, sway0 / 10, 0.0]
    free = integrate_forces(p, q0, np.zeros(5), u, dt)
    e = energy(p, free.q, free.qd) - fl * (free.rope_length - l0)
    print(f"gantry and trolley free, hoist force -m_p g, {args.sway_deg / 10:g} deg:")
    print(
        f"  period {_zero_crossing_period(free.t, free.lateral_sway):.4f} s; theory "
        f"2 pi sqrt(m_t l / (g (m_t + m_p))) = {coupled:.4f} s"
    )
    print(
        f"  the gantry swings {np.ptp(free.x) * 1e3:.1f} mm peak to peak against the load; "
        f"the rope creeps out by {(free.rope_length[-1] - l0) * 1e3:.2f} mm"
    )
    print(f"  energy minus the hoist's work drifts by {np.abs(e / e[0] - 1).max():.1e} (relative)")

    # 3. Nothing holds the rope: the load falls while it swings.
    fall = integrate_forces(p, [0.0, 0.0, l0, sway0, 0.0], np.zeros(5), np.zeros((2000, 3)), dt)
    e = np.asarray(energy(p, fall.q, fall.qd))  # one energy per sample
    print("nothing holds the rope (u = 0), 2 s:")
    print(
        f"  rope pays out to {fall.rope_length[-1]:.2f} m (free fall: {l0 + 0.5 * g * 4:.2f} m); "
        f"energy drift {np.abs(e / e[0] - 1).max():.1e}"
    )
    print(
        f"\n{duration:g} s of simulated time with the crane held took {elapsed * 1e3:.1f} ms "
        f"({duration / elapsed:,.0f}x real time)"
    )
    return 0


def _run_and_write(
    paths: list[Path], overrides: dict[str, Any] | None, args: argparse.Namespace, plot: bool
) -> list[ExperimentResult]:
    """Loads, checks the output folder, runs, prints the tables, writes; in that order, so that
    a bad file or folder stops everything before anything runs."""
    from .reproduce import (
        MANIFEST,
        OutputFolder,
        format_table,
        load_experiments,
        output_names,
        run_loaded,
        write_outputs,
    )

    experiments = load_experiments(paths, overrides)
    folder = OutputFolder(Path(args.out), output_names(experiments, plot), overwrite=args.overwrite)
    results = run_loaded(experiments, threads=args.threads)
    for er in results:
        print()
        print(format_table(er))
    written = write_outputs(results, folder, plot=plot, rate=args.rate)
    if folder.replaced:
        print(f"\nreplaced {len(folder.replaced)} file(s) in {args.out}/: {_listing(folder.replaced)}")
    if folder.removed:
        print(
            f"removed {len(folder.removed)} file(s) of the earlier run that this run does not write: {_listing(folder.removed)}"
        )
    print(
        f"\nwrote {len(written)} files to {args.out}/ (CSV per run in runs/, reproduction.mat, metrics.json"
        f"{', PNG figures' if plot else ''}; listed in {MANIFEST})"
    )
    return results


def _listing(names: list[str], limit: int = 8) -> str:
    return ", ".join(names[:limit]) + (f" and {len(names) - limit} more" if len(names) > limit else "")


def reproduce(args: argparse.Namespace) -> int:
    """Runs every experiment of the paper's section 4 and writes tables, figures and data."""
    from .config import shipped_scenarios
    from .reproduce import QUICK

    started = time.perf_counter()
    _run_and_write(shipped_scenarios(), dict(QUICK) if args.quick else None, args, plot=not args.no_plots)
    if args.seeds:
        _table3_distribution(args.seeds, Path(args.out), args.threads)
    print(f"done in {time.perf_counter() - started:.1f} s")
    print("the differences from the paper and their reasons: docs/reproduction.md")
    return 0


def robustness(args: argparse.Namespace) -> int:
    """Delay, sway-sensor noise and drive saturation against each controller (docs/robustness.md)."""
    from .robustness import run

    started = time.perf_counter()
    print(
        f"the Fig. 5 experiment in {args.seeds} seas with delays, sway noise and force limits into {args.out}/"
    )
    print("\n".join(run(Path(args.out), args.seeds, args.threads, figures=not args.no_plots)))
    print(
        f"\ndone in {time.perf_counter() - started:.1f} s; robustness.csv, robustness_summary.csv and the figures are in {args.out}/"
    )
    return 0


def tune_file(args: argparse.Namespace) -> int:
    """Tunes the gains of a tuning file's controller over its training seas."""
    from .tuning import load_tuning, tune

    t = load_tuning(args.tuning)
    o = t.options
    print(
        f"tuning {t.label} over {len(t.train)} training seas ({len(t.held_out)} held out), "
        f"{o['maxiter']} generations of {o['popsize']} per gain"
    )
    started = time.perf_counter()
    r = tune(
        t.controller,
        t.train,
        held_out=t.held_out,
        gains=o["gains"],
        weights=o["weights"],
        force_limits=o["force_limits"],
        force_tolerance=o["force_tolerance"],
        maxiter=o["maxiter"],
        popsize=o["popsize"],
        seed=o["seed"],
        threads=args.threads,
    )
    print(f"{r.runs} runs in {time.perf_counter() - started:.1f} s")
    print(f"objective on the training seas: {r.train_initial:.5g} -> {r.train_tuned:.5g}")
    if t.held_out:
        print(f"objective on the held-out seas: {r.held_out_initial:.5g} -> {r.held_out_tuned:.5g}")
    print("tuned gains:")
    for k, v in r.gains.items():
        print(f"  {k} = {v:.6g}")
    return 0


def _table3_distribution(seeds: int, out: Path, threads: int | None) -> None:
    """Table 3 over ``seeds`` seas per heading (the shipped campaign), stored in
    ``out/table3_<seeds>_seeds`` (resumed if it is there), printed beside the paper's values."""
    from .campaign import run_campaign
    from .campaign.design import SHIPPED_DIR, load_campaign
    from .campaign.report import format_paper_percentiles, paper_percentiles
    from .campaign.store import MANIFEST
    from .config import load_document

    c = load_campaign(SHIPPED_DIR / "table3_sea_state_3.toml", repetitions=seeds)
    folder = out / f"table3_{seeds}_seeds"
    print(
        f"\nTable 3 over {seeds} sea realizations at each of {len(c.grid[0].values)} headings ({c.runs} runs) into {folder}/"
    )
    done = run_campaign(c, folder, workers=threads, resume=(folder / MANIFEST).is_file())
    paper = load_document(c.document, c.source, c.folder, "table3").paper_table or {}
    by = ["ship.heading_deg", "label"]
    frame = paper_percentiles(done.results(), paper, by)
    write_csv(folder, "paper_percentiles.csv", frame)
    print("\n".join(format_paper_percentiles(frame, by)))


def simulate_file(args: argparse.Namespace) -> int:
    """Runs a scenario file and writes its metrics, CSV, MATLAB file and optionally a figure."""
    if args.animate is not None:
        from .animation import check_animation_path

        try:
            check_animation_path(args.animate)
        except InvalidInputError as e:
            raise InvalidInputError(f"--animate {e}") from None
    results = _run_and_write([_scenario_path(args.scenario)], None, args, plot=args.plot)
    if args.animate is not None:
        _animate([r for er in results for r in er.results], Path(args.animate), args.fps, args.max_frames)
    return 0 if all(r.complete for er in results for r in er.results) else 2


def _animate(results: list[SimulationResult], path: Path, fps: float, max_frames: int) -> None:
    """One animation per run: ``path`` itself for one run, ``path``'s stem and the run's label
    for several."""
    import re

    from .animation import animate

    for r in results:
        name = path
        if len(results) > 1:
            slug = re.sub(r"[^A-Za-z0-9_.-]+", "-", r.scenario.name).strip("-") or "run"
            name = path.with_name(f"{path.stem}-{slug}{path.suffix}")
        written = animate(r, name, fps=fps, max_frames=max_frames, progress=sys.stderr.isatty())
        print(f"animated {r.scenario.name!r} into {written}")


def campaign_file(args: argparse.Namespace) -> int:
    """Runs a campaign file into its output folder, or reruns one of its runs (--run)."""
    from .campaign import load_campaign, read_results, run_campaign
    from .campaign.report import write_report
    from .campaign.store import MANIFEST

    if args.run_id is None and args.plot:
        raise InvalidInputError(
            "--plot draws one run: it needs --run ID (the campaign's own figures are drawn unless --no-plots)"
        )
    if args.run_id is not None and (args.resume or args.scheduler):
        raise InvalidInputError(
            "--run ID reruns one run here, alone: it does not take --resume or --scheduler"
        )
    c = load_campaign(_campaign_path(args.campaign))
    out = Path(args.out)
    if args.run_id is not None:
        return _rerun(c, args.run_id, out, args.plot)
    print(
        f"{c.title}: {c.runs} runs ({c.cells} cells x {c.repetitions} repetitions x {len(c.labels)} controllers) into {out}/"
    )
    client = None
    if args.scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise InvalidInputError("--scheduler needs Dask: pip install 'offshore-crane[dask]'") from None
        client = _connect(Client, args.scheduler, SCHEDULER_TIMEOUT)
    started = time.perf_counter()

    def stored() -> str:
        # How many runs are stored, for the message of an interrupted campaign (never an error
        # of its own: a stray file in chunks/ is named by the next --resume).
        try:
            return (
                str(len(read_results(out)))
                if (out / MANIFEST).is_file() and any((out / "chunks").glob("chunk-*"))
                else "0"
            )
        except InvalidInputError:
            return "some"

    try:
        done = run_campaign(c, out, workers=args.workers, client=client, resume=args.resume)
    except KeyboardInterrupt:
        print(
            f"\noffshore-crane: interrupted: {stored()} of {c.runs} runs are stored in {out}/; "
            f"add --resume to run the rest",
            file=sys.stderr,
        )
        return 130
    except _cluster_lost() as e:
        if client is None:
            raise
        # The scheduler or every worker was lost (a cancelled future, a closed connection, a
        # timeout): what is stored stays, as after Ctrl-C.
        print(
            f"\noffshore-crane: the Dask cluster at {args.scheduler} was lost ({type(e).__name__}: {e}): {stored()} of "
            f"{c.runs} runs are stored in {out}/; add --resume to run the rest",
            file=sys.stderr,
        )
        return 1
    finally:
        if client is not None:
            client.close()
    elapsed = time.perf_counter() - started
    for why in done.set_aside:
        print(f"set aside to {out / 'set-aside'}/ and ran again: {why}", file=sys.stderr)
    rate = f", {done.computed / elapsed:.1f} runs/s" if done.computed else ""
    print(
        f"computed {done.computed} runs in {elapsed:.1f} s{rate}"
        + (f"; {done.resumed} were already stored" if done.resumed else "")
    )
    if done.statuses:
        print("not completed: " + ", ".join(f"{n} {status}" for status, n in done.statuses.items()))
    print("\n".join(write_report(c, done.results(), out, plot=not args.no_plots)))
    print(f"\nwrote the runs (chunks/*.parquet), the tables (CSV) and the figures (PNG) to {out}/")
    return 0


def _cluster_lost() -> tuple[type[BaseException], ...]:
    """What Dask raises when the scheduler or every worker goes away mid-campaign."""
    import asyncio

    lost: list[type[BaseException]] = [asyncio.CancelledError]
    try:
        from distributed.client import CancelledError, ClosedClientError, FutureCancelledError
        from distributed.comm.core import CommClosedError
    except ImportError:
        return tuple(lost)
    return (*lost, CancelledError, ClosedClientError, FutureCancelledError, CommClosedError)


SCHEDULER_TIMEOUT = 30.0
"""Seconds to wait for a Dask scheduler to answer before --scheduler fails."""


def _connect(client_type: Callable[..., Any], address: str, timeout: float) -> Any:
    """A Dask client of the scheduler at ``address``, or an InvalidInputError within
    ``timeout`` s. Dask's own timeout covers opening the connection, not a service there that
    accepts it and never answers (it waited for ever): the client is made on a thread of its own
    and given up on after the timeout."""
    import threading

    made: dict[str, Any] = {}

    def connect() -> None:
        try:
            made["client"] = client_type(address, timeout=timeout)
        except BaseException as e:  # handed to the caller below
            made["error"] = e

    thread = threading.Thread(target=connect, name="offshore-crane-dask-connect", daemon=True)
    thread.start()
    thread.join(timeout + 5.0)
    if "client" in made:
        return made["client"]
    why = (
        f"{type(made['error']).__name__}: {made['error']}"
        if "error" in made
        else f"no answer within {timeout:g} s"
    )
    raise InvalidInputError(f"--scheduler {address!r}: cannot connect to a Dask scheduler there ({why})")


def _shipped_or_path(name: str, folder: Path) -> Path:
    """A file, or a shipped one of ``folder`` named without its folder and suffix (a file of
    that name in the working folder wins)."""
    path = Path(name)
    shipped = folder / f"{name}.toml"
    if not path.is_file() and path.name == name and shipped.is_file():
        return shipped
    return path


def _campaign_path(name: str) -> Path:
    """A campaign file, or a shipped campaign named without its folder and suffix."""
    from .campaign.design import SHIPPED_DIR

    return _shipped_or_path(name, SHIPPED_DIR)


def _scenario_path(name: str) -> Path:
    """A scenario file, or a shipped scenario named without its folder and suffix
    (``fig5_sea_state_3``)."""
    from .config import SCENARIO_DIR

    return _shipped_or_path(name, SCENARIO_DIR)


def _rerun(c: Campaign, run_id: int, out: Path, plot: bool) -> int:
    """One run of a campaign again, alone, with its whole trajectory."""
    import math

    from .campaign import read_results
    from .campaign.store import MANIFEST
    from .runs import simulate

    row = c.row(run_id)
    print(f"run {run_id} of {c.source}: " + ", ".join(f"{k} = {v}" for k, v in row.items() if k != "run_id"))
    result = simulate(c.scenario(run_id))
    metrics = result.metrics().as_dict()
    print(f"status: {result.stop_summary}")
    for name, value in metrics.items():
        print(f"  {name:<28} {value:.6g}")
    if (out / MANIFEST).is_file():
        import json

        try:
            manifest = json.loads((out / MANIFEST).read_text(encoding="utf-8"))
            same_campaign = isinstance(manifest, dict) and manifest.get("identity_sha256") == c.identity
            table = read_results(out) if same_campaign else None
        except (InvalidInputError, OSError, ValueError):
            same_campaign, table = False, None
        if not same_campaign:
            print(f"({out}/ holds another campaign's runs: nothing to compare with)")
        elif table is not None and run_id in set(table["run_id"]):
            stored = table[table["run_id"] == run_id].iloc[0]
            same = all(
                (math.isnan(v) and math.isnan(stored[k])) or v == stored[k] for k, v in metrics.items()
            )
            print(
                f"the campaign stored in {out}/ has {'the same' if same else 'DIFFERENT'} metrics for this run"
            )
    if plot:
        from .plotting import plot_comparison, pyplot

        if out.exists() and not out.is_dir():
            raise InvalidInputError(f"--out {str(out)!r} is a file: the figure goes into a folder")
        fig = plot_comparison(
            [result], [row["label"]], title=f"{c.title}: run {run_id}", reference=result.reference
        )
        path = save_figure(out, f"run_{run_id}.png", fig)
        pyplot().close(fig)
        print(f"wrote {path}")
    return 0 if result.complete else 2


def _bounded(lo: float, hi: float, unit: str, magnitude: bool = False) -> Callable[[str], float]:
    """An argparse type: a finite number from lo to hi (in magnitude if asked)."""

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            v = float("nan")
        if not (math.isfinite(v) and lo <= (abs(v) if magnitude else v) <= hi):
            allowed = (
                f"from -{hi:g} to -{lo:g} or from {lo:g} to {hi:g}" if magnitude else f"from {lo:g} to {hi:g}"
            )
            raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be a number {allowed} {unit}")
        return v

    return parse


MAX_THREADS = 4096
"""The most threads or workers a command takes (more than any machine's cores)."""

MAX_SEEDS = 100_000
"""The most sea realizations a command takes (reproduce --seeds N runs 12 N runs, robustness
--seeds N some 57 N: a million runs, hours on a workstation)."""


def _count(upper: int, default: str = "") -> Callable[[str], int]:
    """An argparse type: a whole number from 1 to ``upper``."""

    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            n = 0
        if not 1 <= n <= upper:
            raise argparse.ArgumentTypeError(
                f"{text!r} is not allowed: must be an integer from 1 to {upper}{default}"
            )
        return n

    return parse


_threads = _count(MAX_THREADS, " (default: all cores)")
_seeds = _count(MAX_SEEDS)


def _rate(text: str) -> float:
    from ._core import InvalidInputError
    from .reproduce import MIN_RATE, check_rate

    try:
        return check_rate(float(text))
    except (ValueError, InvalidInputError):
        raise argparse.ArgumentTypeError(
            f"{text!r} is not allowed: must be 0 (every step) or a finite number >= {MIN_RATE:g} Hz"
        ) from None


OUTPUT_HELP = textwrap.fill(
    "Each file is written under a temporary name and renamed into place, so an interrupted or "
    "failed write leaves the old file or the new one, never half a file; nothing is written "
    "outside the output folder. The folder keeps offshore-crane-outputs.json, the list of the "
    "files the last run wrote: running again into the same folder replaces them, removes those "
    "this run does not write (so no stale run stays mixed in) and says which. A folder holding "
    "other files is refused unless --overwrite (which replaces the files of this run's names "
    "and leaves everything else alone). The folder is checked before anything runs.",
    width=79,
    break_on_hyphens=False,
)


def _run_options(p: argparse.ArgumentParser) -> None:
    """The options reproduce and simulate share."""
    p.add_argument(
        "--threads", type=_threads, default=None, help="threads for the runs, 1 to 4096 (default: all cores)"
    )
    p.add_argument(
        "--rate",
        type=_rate,
        default=100.0,
        help="sample rate of the CSV and .mat data, Hz: 0 for every step, else >= 0.001 (default 100)",
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="write into a folder that holds files no earlier offshore-crane run listed (replacing those of the same names)",
    )


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="offshore-crane",
        description="Simulator and controllers for container cranes on ships.",
    )
    parser.add_argument("--version", action="version", version=f"offshore-crane {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    p = commands.add_parser(
        "swing",
        help="simulate a swinging load three ways and check it against theory",
        description=(swing.__doc__ or "") + "\n\nexample:\n  offshore-crane swing --sway-deg 5 --duration 30",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--sway-deg",
        type=_bounded(0.1, 60.0, "degrees", magnitude=True),
        default=5.0,
        help="initial lateral sway, degrees: 0.1 to 60 in magnitude (default 5)",
    )
    p.add_argument(
        "--duration",
        type=_bounded(15.0, 600.0, "s"),
        default=30.0,
        help="simulated time, s: 15 (two periods, to measure one) to 600 (default 30)",
    )
    p.set_defaults(run=swing)

    p = commands.add_parser(
        "reproduce",
        help="regenerate the paper's experiments: tables, figures and data",
        description=(
            "Runs the paper's section 4 from the scenario files shipped in the package: Fig. 3 "
            "(open loop), Figs. 4-5 and Table 3 (Sea State III), Figs. 6-8 (impact, parameter "
            "change, Sea State IV) and two extra experiments. Prints each table beside the "
            "paper's published numbers and writes PNG figures, a CSV per run, one MATLAB .mat "
            "file with every run and the metrics as JSON.\n\n" + OUTPUT_HELP + "\n\n"
            "example:\n  offshore-crane reproduce --out reproduction"
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--out", default="reproduction", help="output folder (default: reproduction)")
    p.add_argument(
        "--quick", action="store_true", help="12 s runs at dt = 2 ms (for tests; the tables then differ)"
    )
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument(
        "--seeds",
        type=_seeds,
        default=None,
        metavar="N",
        help="also run Table 3 over N sea realizations at each of four headings (a campaign, "
        "stored in OUT/table3_N_seeds) and print where the paper's values fall",
    )
    _run_options(p)
    p.set_defaults(run=reproduce)

    p = commands.add_parser(
        "simulate",
        help="run a scenario file",
        description=(
            "Runs the runs of a TOML scenario file (see docs/scenarios.md; the shipped ones are "
            "in offshore_crane/scenarios/, can be named without a path, e.g. fig5_sea_state_3, "
            "and make good starting points), prints their metrics "
            "and writes a CSV per run, a .mat file and metrics.json (and a figure with --plot). "
            "Exits with 2 if a run stopped early.\n\n" + OUTPUT_HELP + "\n\n"
            "example:\n  offshore-crane simulate my_scenario.toml --out results --plot"
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "scenario", help="the scenario file (TOML), or the name of a shipped one (e.g. fig5_sea_state_3)"
    )
    p.add_argument("--out", default="results", help="output folder (default: results)")
    p.add_argument("--plot", action="store_true", help="also draw the five-panel figure")
    p.add_argument(
        "--animate",
        metavar="FILE",
        default=None,
        help="also animate the run (side and top view) into FILE.gif, or FILE.mp4 where ffmpeg is "
        "installed (FILE may be outside the output folder; a GIF takes about 15 ms a frame, with a "
        "progress bar); with several runs, one file per run named after its label",
    )
    p.add_argument(
        "--fps",
        type=_bounded(1.0, 100.0, "frames a second"),
        default=25.0,
        help="the animation's frames a second, one simulated second a second (default 25)",
    )
    p.add_argument(
        "--max-frames",
        type=_count(100_000),
        default=MAX_FRAMES,
        help=f"the most frames an animation takes: a longer run is sped up to fit (default {MAX_FRAMES})",
    )
    _run_options(p)
    p.set_defaults(run=simulate_file)

    p = commands.add_parser(
        "campaign",
        help="run a campaign: many runs over seas, headings, masses, controllers and gains",
        description=(
            "Runs a campaign file (docs/campaigns.md; a scenario file with a [campaign] table of axes "
            "and repetitions) in chunks, locally on every core or on a Dask cluster, storing each "
            "finished chunk as a Parquet file in the output folder; then prints and writes the "
            "statistics, the paired comparisons of the controllers and, with Hs and Tp axes, the "
            "operational limit diagrams. A campaign killed at any moment is finished by the same "
            "command with --resume, which runs only what is missing. The shipped campaigns can be named "
            "without a path: lift_limits (an operational limit diagram), table3_sea_state_3 (Table 3 over "
            "many seas), tuned_tp_smc_sea_state_4 (the Sea State IV tuned TP-SMC against the paper's).\n\n"
            "example:\n"
            "  offshore-crane campaign lift_limits --out lift_limits\n"
            "more:\n"
            "  offshore-crane campaign my_campaign.toml --out campaign_out\n"
            "  offshore-crane campaign my_campaign.toml --out campaign_out --resume\n"
            "  offshore-crane campaign my_campaign.toml --scheduler tcp://host:8786\n"
            "  offshore-crane campaign my_campaign.toml --out campaign_out --run 17 --plot"
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("campaign", help="the campaign file (TOML), or the name of a shipped campaign")
    p.add_argument("--out", default="campaign", help="output folder (default: campaign)")
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--workers", type=_threads, default=None, help="local threads, 1 to 4096 (default: all cores)"
    )
    where.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="a Dask scheduler, e.g. tcp://host:8786, whose workers have offshore-crane installed",
    )
    p.add_argument(
        "--resume",
        action="store_true",
        help="finish the campaign stored in --out (only what is missing runs)",
    )
    p.add_argument(
        "--run",
        dest="run_id",
        type=_run_id,
        default=None,
        metavar="ID",
        help="rerun one run alone with its full trajectory and print its metrics (nothing else runs)",
    )
    p.add_argument(
        "--plot", action="store_true", help="with --run: draw the run's five panels to OUT/run_ID.png"
    )
    p.add_argument("--no-plots", action="store_true", help="skip the campaign's figures")
    p.set_defaults(run=campaign_file)

    p = commands.add_parser(
        "robustness",
        help="what delays, sensor noise and drive limits do to each controller",
        description=(
            "Runs the Fig. 5 experiment (TP-SMC, ASMC, TP-PD in Sea State III) in several seas with a "
            "measurement delay of 0 to 300 ms, sway-sensor noise of 0 to 0.01 rad, and gantry and trolley "
            "force limits from 100 % down to 30 % of each run's ideal peak; prints each controller's margins "
            "and writes every run (robustness.csv), the summary and the figures (docs/robustness.md).\n\n"
            "example:\n  offshore-crane robustness --out robustness --seeds 8"
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--out", default="robustness", help="output folder (default: robustness)")
    p.add_argument(
        "--seeds", type=_seeds, default=8, help="sea realizations per point, 1 to 100000 (default 8)"
    )
    p.add_argument("--threads", type=_threads, default=None, help="threads, 1 to 4096 (default: all cores)")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.set_defaults(run=robustness)

    p = commands.add_parser(
        "tune",
        help="tune a controller's gains over many seas (differential evolution)",
        description=(
            "Tunes the gains of the one [[run]] controller of a tuning file (a scenario file in a random "
            "sea with a [tune] table: seed, train_seeds, held_out_seeds, maxiter, popsize, gains, weights, "
            "force_limits; docs/control.md, 'Tuning') over its training seas, each generation one parallel "
            "batch, and reports the objective on the training and on the held-out seas before and after.\n\n"
            "example:\n  offshore-crane tune my_tuning.toml"
        ),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("tuning", help="the tuning file (TOML)")
    p.add_argument("--threads", type=_threads, default=None, help="threads, 1 to 4096 (default: all cores)")
    p.set_defaults(run=tune_file)
    return parser


def _run_id(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = -1
    if n < 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be a run id, an integer >= 0")
    return n


def main(argv: Sequence[str] | None = None) -> int:
    """The ``offshore-crane`` command. Scenario problems are reported, not raised."""
    from ._core import InvalidInputError
    from .reproduce import format_table

    args = _parser().parse_args(argv)
    try:
        return int(args.run(args))
    except InvalidInputError as e:
        print(f"offshore-crane: {e}", file=sys.stderr)
        return 1
    except BrokenPipeError:
        # The reader of our output went away (a pipe into head): stop quietly.
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except OSError as e:
        # A folder or file the command cannot use (a path through a file, no permission, a full disk).
        print(f"offshore-crane: {e.filename or ''}: {e.strerror or e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as e:
        # Ctrl-C: the runs stop within milliseconds. Show what was computed (the metrics of
        # stopped runs cover the steps they took), write nothing, no traceback.
        experiments = getattr(e, "experiments", None) or []
        runs = [r for er in experiments for r in er.results]
        if hasattr(e, "results") and not experiments:
            runs = list(e.results)
        for er in experiments:
            print()
            print(format_table(er))
        done = sum(1 for r in runs if r.status == "completed")
        finished = (
            f": {done} of the {len(runs)} runs shown had finished; no output was written" if runs else ""
        )
        print(f"\noffshore-crane: interrupted{finished}", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
