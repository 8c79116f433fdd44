"""The command line's shared argument types and options: bounded numbers and counts, the
thread and seed counts, the sample rate, and the options reproduce and simulate share."""

from __future__ import annotations

import argparse
import math
import textwrap
from collections.abc import Callable
from pathlib import Path
from typing import Any

from .._core import InvalidInputError


def bounded(lo: float, hi: float, unit: str, magnitude: bool = False) -> Callable[[str], float]:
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


def count(upper: int, default: str = "") -> Callable[[str], int]:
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


threads = count(MAX_THREADS, " (default: all cores)")


seeds = count(MAX_SEEDS)


def rate(text: str) -> float:
    from ..io.writers import MIN_RATE, check_rate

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
    "files the runs wrote and which scenario wrote each: running a scenario again into the same "
    "folder replaces its files and removes those of its own it no longer writes (so no stale "
    "run stays mixed in), says which, and keeps other scenarios' files (reproduce, and simulate "
    "--clean, remove every file this run does not write). A folder holding "
    "other files is refused unless --overwrite (which replaces the files of this run's names "
    "and leaves everything else alone). The folder is checked before anything runs.",
    width=79,
    break_on_hyphens=False,
)


def run_options(p: argparse.ArgumentParser) -> None:
    """The options reproduce and simulate share."""
    p.add_argument(
        "--threads", type=threads, default=None, help="threads for the runs, 1 to 4096 (default: all cores)"
    )
    p.add_argument(
        "--rate",
        type=rate,
        default=100.0,
        help="sample rate of the CSV and .mat data, Hz: 0 for every step, else >= 0.001 (default 100)",
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="write into a folder that holds files no earlier offshore-crane run listed (replacing those of the same names)",
    )


def shipped_or_path(name: str, folder: Path) -> Path:
    """A file, or a shipped one of ``folder`` named without its folder and suffix (a file of
    that name in the working folder wins)."""
    path = Path(name)
    shipped = folder / f"{name}.toml"
    if not path.is_file() and path.name == name and shipped.is_file():
        return shipped
    if not path.exists() and path.name == name and not path.suffix:
        names = ", ".join(sorted(p.stem for p in folder.glob("*.toml")))
        raise InvalidInputError(f"{name!r} is neither a file nor a shipped one; the shipped ones are {names}")
    return path


def command(
    commands: Any, name: str, run: Callable[[argparse.Namespace], int], summary: str, description: str
) -> argparse.ArgumentParser:
    """A command's parser: its one-line ``summary`` (argparse's help), its ``description`` shown as written (its
    examples included), and the function it runs."""
    p: argparse.ArgumentParser = commands.add_parser(
        name, help=summary, description=description, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.set_defaults(run=run)
    return p
