"""``offshore-crane simulate``: the runs of a scenario file, their data, figures and animations."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._core import InvalidInputError
from ..viz.animation import DEFAULT_FPS, MAX_FRAMES
from .experiments import run_and_write
from .options import OUTPUT_HELP, bounded, command, count, run_options, shipped_or_path

if TYPE_CHECKING:
    from ..results import SimulationResult


def simulate_file(args: argparse.Namespace) -> int:
    """Runs a scenario file and writes its metrics, CSV, MATLAB file and optionally a figure."""
    if args.animate is None and (args.fps is not None or args.max_frames is not None):
        given = "--fps" if args.fps is not None else "--max-frames"
        raise InvalidInputError(
            f"{given} sets the animation: give --animate FILE too (without it nothing is drawn)"
        )
    if args.animate is not None:
        from ..viz.animation import check_animation_path

        try:
            check_animation_path(args.animate)
        except InvalidInputError as e:
            raise InvalidInputError(f"--animate {e}") from None
    results = run_and_write([_scenario_path(args.scenario)], None, args, plot=args.plot, one_scenario=True)
    if args.animate is not None:
        _animate(
            [r for er in results for r in er.results],
            Path(args.animate),
            DEFAULT_FPS if args.fps is None else args.fps,
            MAX_FRAMES if args.max_frames is None else args.max_frames,
        )
    return 0 if all(r.finished for er in results for r in er.results) else 2


def _animate(results: list[SimulationResult], path: Path, fps: float, max_frames: int) -> None:
    """One animation per run: ``path`` itself for one run, ``path``'s stem and the run's label
    for several."""
    import re

    from ..viz.animation import animate

    for r in results:
        name = path
        if len(results) > 1:
            slug = re.sub(r"[^A-Za-z0-9_.-]+", "-", r.scenario.name).strip("-") or "run"
            name = path.with_name(f"{path.stem}-{slug}{path.suffix}")
        written = animate(r, name, fps=fps, max_frames=max_frames, progress=True)
        print(f"animated {r.scenario.name!r} into {written}")


def _scenario_path(name: str) -> Path:
    """A scenario file, or a shipped scenario named without its folder and suffix
    (``fig5_sea_state_3``)."""
    from ..config import SCENARIO_DIR

    return shipped_or_path(name, SCENARIO_DIR)


SUMMARY = "run a scenario file"
"""The command's line in ``offshore-crane --help``."""

DESCRIPTION = (
    """\
Runs the runs of a TOML scenario file (see docs/scenarios.md; the shipped ones
are in offshore_crane/scenarios/, can be named without a path, e.g.
fig5_sea_state_3, and make good starting points), prints their metrics and
writes a CSV per run, SCENARIO.mat and SCENARIO_metrics.json (and a figure with
--plot). A second scenario run into the same folder keeps the first one's files
(--clean removes them). Exits with 2 if a run stopped early (a run that ends at its container's
touchdown, status 'landed', has finished).

"""
    + OUTPUT_HELP
    + """

example:
  offshore-crane simulate my_scenario.toml --out results --plot"""
)
"""What ``offshore-crane simulate --help`` says, its examples included."""


def add(commands: Any) -> None:
    """Registers the ``simulate`` command."""
    p = command(commands, "simulate", simulate_file, SUMMARY, DESCRIPTION)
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
        type=bounded(1.0, 100.0, "frames a second"),
        default=None,
        help=f"with --animate: the animation's frames a second, one simulated second a second (default {DEFAULT_FPS:g})",
    )
    p.add_argument(
        "--max-frames",
        type=count(100_000),
        default=None,
        help=f"with --animate: the most frames it takes, a longer run sped up to fit (default {MAX_FRAMES})",
    )
    p.add_argument(
        "--clean",
        action="store_true",
        help="also remove the files other scenarios wrote into --out (by default they are kept)",
    )
    run_options(p)
