"""``offshore-crane leaderboard``: every law over the operating envelope, paired against TP-SMC."""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path
from typing import Any

from .campaign import dask_client, where_options
from .options import command, seeds


def leaderboard(args: argparse.Namespace) -> int:
    """Every law in every cell of the envelope (docs/leaderboard.md); resumes what is stored."""
    from ..studies.leaderboard import FULL, check_envelope, run

    chosen = {
        name: tuple(values)
        for name, values in (
            ("laws", args.laws),
            ("sea_states", args.sea_states),
            ("hardware", args.hardware),
        )
        if values is not None
    }
    env = dataclasses.replace(FULL, **chosen)
    check_envelope(env)  # before connecting to a cluster or running anything
    client = dask_client(args)
    started = time.perf_counter()
    cells = len(env.sea_states) * len(env.hardware)
    runs = cells * env.conditions * len(env.laws) * args.seeds
    print(
        f"{len(env.laws)} laws in {cells} cells x {env.conditions} conditions x {args.seeds} seas: {runs} runs "
        f"into {args.out}/"
    )
    lines = run(
        Path(args.out), args.seeds, env, threads=args.threads, client=client, figures=not args.no_plots
    )
    print("\n".join(lines))
    print(
        f"\ndone in {time.perf_counter() - started:.1f} s; leaderboard.csv (the ranking), leaderboard_cells.csv, "
        f"leaderboard_record.csv, leaderboard_runs.csv, leaderboard.md and leaderboard.png are in {args.out}/"
    )
    return 0


SUMMARY = "every law over the operating envelope, paired against the paper's TP-SMC"
"""The command's line in ``offshore-crane --help``."""

DESCRIPTION = """\
Runs every law of the core (the paper's TP-SMC, ASMC and TP-PD, TP-SMC's two
tuned presets, ST-SMC, LQI, HSMC, the MPC and DPF) in 15 cells: Sea States III, IV and V
times ideal hardware, a 50 ms measurement delay, drives at 75 % and 60 % of
TP-SMC's ideal peak, and 2 mrad of sway-sensor noise; within each cell over Tp
-20 % to +20 %, headings 90 to 180 deg, a payload belief off by -5 % to +5 %
and short and long ropes, every law on the same seas. Prints the ranking and
writes it (leaderboard.csv), the per-cell table, each law's record against
TP-SMC per cell, every run and a figure. Each
cell is a campaign in OUT/parts/: run it again to resume (docs/leaderboard.md).

--laws, --sea-states and --hardware run a smaller board (TP-SMC must be one
of the laws: every other is paired against it; drive-limited cells need the
ideal ones).

examples:
  offshore-crane leaderboard --out leaderboard --seeds 4
  offshore-crane leaderboard --out quick --seeds 1 --laws "TP-SMC,MPC" --sea-states 3 --hardware ideal"""
"""What ``offshore-crane leaderboard --help`` says, its examples included."""


def add(commands: Any) -> None:
    """Registers the ``leaderboard`` command."""
    p = command(commands, "leaderboard", leaderboard, SUMMARY, DESCRIPTION)
    p.add_argument("--out", default="leaderboard", help="output folder (default: leaderboard)")
    p.add_argument(
        "--seeds", type=seeds, default=4, help="sea realizations per condition, 1 to 100000 (default 4)"
    )
    p.add_argument(
        "--laws",
        type=_names,
        default=None,
        help="comma-separated laws to rank (default: all; TP-SMC must be one), e.g. 'TP-SMC,MPC'",
    )
    p.add_argument(
        "--sea-states", type=_codes, default=None, help="comma-separated WMO codes (default: 3,4,5)"
    )
    p.add_argument(
        "--hardware",
        type=_names,
        default=None,
        help="comma-separated hardware conditions (default: all five), e.g. 'ideal,delay 50 ms'",
    )
    where_options(p)
    p.add_argument("--no-plots", action="store_true", help="skip the figure")


def _names(text: str) -> list[str]:
    """A comma-separated list of names (checked against the envelope's by the command)."""
    return [part.strip() for part in text.split(",") if part.strip()]


def _codes(text: str) -> list[int]:
    """A comma-separated list of integer sea state codes."""
    try:
        return [int(part) for part in _names(text)]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: must be comma-separated integers, e.g. 3,4") from None
