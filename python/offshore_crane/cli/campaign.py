"""``offshore-crane campaign``: a campaign file run locally or on Dask, stored, resumed and
reported, or one of its runs again."""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._core import InvalidInputError
from ..io.files import save_figure, write_csv
from .options import command, shipped_or_path, threads

if TYPE_CHECKING:
    from ..campaign import Campaign


def campaign_file(args: argparse.Namespace) -> int:
    """Runs a campaign file into its output folder, or reruns one of its runs (--run)."""
    from ..campaign import load_campaign, read_results, run_campaign
    from ..campaign.report import write_report
    from ..campaign.store import MANIFEST

    if args.run_id is None and args.plot:
        raise InvalidInputError(
            "--plot draws one run: it needs --run ID (the campaign's own figures are drawn unless --no-plots)"
        )
    if args.run_id is not None and (args.resume or args.scheduler or args.scheduler_file):
        raise InvalidInputError(
            "--run ID reruns one run here, alone: it does not take --resume, --scheduler or --scheduler-file"
        )
    c = load_campaign(_campaign_path(args.campaign))
    out = Path(args.out)
    if args.run_id is not None:
        return _rerun(c, args.run_id, out, args.plot)
    print(
        f"{c.title}: {c.runs} runs ({c.cells} cells x {c.repetitions} repetitions x {len(c.labels)} controllers) into {out}/"
    )
    client = dask_client(args)
    where = args.scheduler or args.scheduler_file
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
        done = run_campaign(c, out, workers=args.threads, client=client, resume=args.resume, progress=True)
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
            f"\noffshore-crane: the Dask cluster at {where} was lost ({type(e).__name__}: {e}): {stored()} of "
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
        print("not finished: " + ", ".join(f"{n} {status}" for status, n in done.statuses.items()))
    print("\n".join(write_report(c, done.results(), out, plot=not args.no_plots)))
    figures = "" if args.no_plots else " and the figures (PNG)"
    print(f"\nwrote the runs (chunks/*.parquet), the tables (CSV){figures} to {out}/")
    return 0


def dask_client(args: argparse.Namespace) -> Any:
    """The Dask client of ``--scheduler`` or ``--scheduler-file`` (None for neither: local
    threads), after saying where it connected; an InvalidInputError if Dask is missing or the
    scheduler does not answer."""
    where = args.scheduler or args.scheduler_file
    if not where:
        return None
    option = "--scheduler" if args.scheduler else "--scheduler-file"
    try:
        from distributed import Client
    except ImportError:
        raise InvalidInputError(f"{option} needs Dask: pip install 'offshore-crane[dask]'") from None
    if args.scheduler_file:
        _check_scheduler_file(Path(args.scheduler_file))
    client = _connect(Client, option, where, SCHEDULER_TIMEOUT)
    link = getattr(client, "dashboard_link", None)
    print(f"on the Dask cluster at {client.scheduler.address}" + (f"; dashboard: {link}" if link else ""))
    return client


def _check_scheduler_file(path: Path) -> None:
    """Refuses a --scheduler-file that is not a scheduler's: a JSON object with its ``address``
    (Dask's client fails on anything else with a bare AssertionError)."""
    import json

    if not path.is_file():
        raise InvalidInputError(
            f"--scheduler-file {str(path)!r}: no such file (dask scheduler --scheduler-file writes it)"
        )
    try:
        info = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise InvalidInputError(
            f"--scheduler-file {str(path)!r}: not a scheduler's file (not JSON: {e}); dask scheduler "
            "--scheduler-file writes it"
        ) from None
    if not (isinstance(info, dict) and isinstance(info.get("address"), str)):
        raise InvalidInputError(
            f"--scheduler-file {str(path)!r}: not a scheduler's file (no 'address' in it); dask scheduler "
            "--scheduler-file writes it"
        )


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


def _connect(client_type: Callable[..., Any], option: str, where: str, timeout: float) -> Any:
    """A Dask client of the scheduler at ``where`` (an address for ``--scheduler``, the
    scheduler's JSON file for ``--scheduler-file``), or an InvalidInputError within ``timeout``
    s. Dask's own timeout covers opening the connection, not a service there that
    accepts it and never answers (it waited for ever): the client is made on a thread of its own
    and given up on after the timeout."""
    import threading

    made: dict[str, Any] = {}

    def connect() -> None:
        try:
            if option == "--scheduler-file":
                made["client"] = client_type(scheduler_file=where, timeout=timeout)
            else:
                made["client"] = client_type(where, timeout=timeout)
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
    raise InvalidInputError(f"{option} {where!r}: cannot connect to a Dask scheduler there ({why})")


def _campaign_path(name: str) -> Path:
    """A campaign file, or a shipped campaign named without its folder and suffix."""
    from ..campaign.design import SHIPPED_DIR

    return shipped_or_path(name, SHIPPED_DIR)


def _rerun(c: Campaign, run_id: int, out: Path, plot: bool) -> int:
    """One run of a campaign again, alone, with its whole trajectory."""

    from ..campaign import read_results
    from ..campaign.store import MANIFEST
    from ..runs import simulate

    row = c.row(run_id)
    print(f"run {run_id} of {c.source}: " + ", ".join(f"{k} = {v}" for k, v in row.items() if k != "run_id"))
    result = simulate(c.scenario(run_id))
    metrics = result.measures()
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
        elif table is not None:
            print(f"(run {run_id} is not stored in {out}/ yet: nothing to compare with)")
    if plot:
        from ..forces import impacts
        from ..results import COLUMNS
        from ..viz.plotting import plot_comparison, pyplot

        if out.exists() and not out.is_dir():
            raise InvalidInputError(f"--out {str(out)!r} is a file: the figure goes into a folder")
        scenario = c.scenario(run_id)
        fig = plot_comparison(
            [result],
            [row["label"]],
            title=f"{c.title}: run {run_id}\n{_run_conditions(row, c.document_for(run_id))}",
            reference=result.reference,
            marks=[(p.time, "impact") for p in impacts(scenario.payload_force)],
        )
        path = save_figure(out, f"run_{run_id}.png", fig)
        pyplot().close(fig)
        units = dict(COLUMNS)
        frame = result.to_pandas()
        frame.columns = [f"{name} [{units[name]}]" for name in frame.columns]
        data = write_csv(out, f"run_{run_id}.csv", frame)
        print(f"wrote {path} and {data}")
    return 0 if result.finished else 2


def _run_conditions(row: dict[str, Any], document: dict[str, Any]) -> str:
    """A run's sea and draw in words, for its figure's title: its sea (kind, Hs, Tp, heading,
    as its scenario document gives them), its sea seed, and the axes the campaign varies."""
    ship = document.get("ship")
    parts = []
    if isinstance(ship, dict):
        for key, name, unit in (
            ("kind", "", ""),
            ("code", "Sea State", ""),
            ("hs", "Hs =", " m"),
            ("tp", "Tp =", " s"),
            ("heading_deg", "heading", " deg"),
        ):
            if key in ship:
                parts.append(f"{name} {ship[key]}{unit}".strip())
    parts.append(f"sea seed {row['seed']}")
    skip = {"run_id", "cell", "sea", "repetition", "label", "seed"}
    parts += [f"{k} = {v}" for k, v in row.items() if k not in skip and not k.startswith("ship.")]
    return ", ".join(parts)


def _run_id(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = -1
    if n < 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not allowed: must be a run id, an integer >= 0")
    return n


SUMMARY = "run a campaign: many runs over seas, headings, masses, controllers and gains"
"""The command's line in ``offshore-crane --help``."""

DESCRIPTION = """\
Runs a campaign file (docs/campaigns.md; a scenario file with a [campaign]
table of axes and repetitions) in chunks, locally on every core or on a Dask
cluster, storing each finished chunk as a Parquet file in the output folder;
then prints and writes the statistics, the paired comparisons of the
controllers and, with Hs and Tp axes, the operational limit diagrams. A
campaign killed at any moment is finished by the same command with --resume,
which runs only what is missing. The shipped campaigns can be named without a
path: lift_limits (an operational limit diagram), table3_sea_state_3 (Table 3
over many seas), tuned_tp_smc_sea_state_4 (the Sea State IV tuned TP-SMC
against the paper's).

example:
  offshore-crane campaign lift_limits --out lift_limits
more:
  offshore-crane campaign my_campaign.toml --out campaign_out
  offshore-crane campaign my_campaign.toml --out campaign_out --resume
  offshore-crane campaign my_campaign.toml --scheduler tcp://host:8786
  offshore-crane campaign my_campaign.toml --scheduler-file scheduler.json
  offshore-crane campaign my_campaign.toml --out campaign_out --run 17 --plot"""
"""What ``offshore-crane campaign --help`` says, its examples included."""


def where_options(p: argparse.ArgumentParser) -> None:
    """Where the runs go: ``--threads`` here, or a Dask cluster by ``--scheduler`` or
    ``--scheduler-file`` (one of them; :func:`dask_client` connects)."""
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--threads",
        "--workers",
        dest="threads",
        type=threads,
        default=None,
        help="local threads, 1 to 4096 (default: all cores; --workers is its old name)",
    )
    where.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help="a Dask scheduler, e.g. tcp://host:8786, whose workers have offshore-crane installed",
    )
    where.add_argument(
        "--scheduler-file",
        default=None,
        metavar="FILE",
        help="a Dask scheduler's JSON file (dask scheduler --scheduler-file FILE), as on a shared file system",
    )


def add(commands: Any) -> None:
    """Registers the ``campaign`` command."""
    p = command(commands, "campaign", campaign_file, SUMMARY, DESCRIPTION)
    p.add_argument("campaign", help="the campaign file (TOML), or the name of a shipped campaign")
    p.add_argument("--out", default="campaign", help="output folder (default: campaign)")
    where_options(p)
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
        "--plot",
        action="store_true",
        help="with --run: draw the run's panels to OUT/run_ID.png and write its data to OUT/run_ID.csv",
    )
    p.add_argument("--no-plots", action="store_true", help="skip the campaign's figures")
