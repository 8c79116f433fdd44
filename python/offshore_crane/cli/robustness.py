"""``offshore-crane robustness``: delays, sensor noise and drive limits against each controller."""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from .options import command, seeds, threads


def robustness(args: argparse.Namespace) -> int:
    """Delay, sway-sensor noise and drive saturation against each controller (docs/robustness.md)."""
    from ..studies.robustness import run

    started = time.perf_counter()
    print(
        f"the Fig. 5 experiment in {args.seeds} seas with delays, sway noise and force limits into {args.out}/"
    )
    print("\n".join(run(Path(args.out), args.seeds, args.threads, figures=not args.no_plots)))
    print(
        f"\ndone in {time.perf_counter() - started:.1f} s; robustness.csv, robustness_summary.csv and the figures are in {args.out}/"
    )
    return 0


SUMMARY = "what delays, sensor noise and drive limits do to each controller"
"""The command's line in ``offshore-crane --help``."""

DESCRIPTION = """\
Runs the Fig. 5 experiment (TP-SMC, ASMC, TP-PD in Sea State III) in several
seas with a measurement delay of 0 to 300 ms, sway-sensor noise of 0 to 0.01
rad, and gantry and trolley force limits from 100 % down to 30 % of each run's
ideal peak; prints each controller's margins and writes every run
(robustness.csv), the summary and the figures (docs/robustness.md).

example:
  offshore-crane robustness --out robustness --seeds 8"""
"""What ``offshore-crane robustness --help`` says, its examples included."""


def add(commands: Any) -> None:
    """Registers the ``robustness`` command."""
    p = command(commands, "robustness", robustness, SUMMARY, DESCRIPTION)
    p.add_argument("--out", default="robustness", help="output folder (default: robustness)")
    p.add_argument(
        "--seeds", type=seeds, default=8, help="sea realizations per point, 1 to 100000 (default 8)"
    )
    p.add_argument("--threads", type=threads, default=None, help="threads, 1 to 4096 (default: all cores)")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
