"""``offshore-crane tune``: a controller's gains tuned over a tuning file's seas."""

from __future__ import annotations

import argparse
import time
from typing import Any

from .options import command, threads


def tune_file(args: argparse.Namespace) -> int:
    """Tunes the gains of a tuning file's controller over its training seas."""
    from ..studies.tuning import load_tuning, tune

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


SUMMARY = "tune a controller's gains over many seas (differential evolution)"
"""The command's line in ``offshore-crane --help``."""

DESCRIPTION = """\
Tunes the gains of the one [[run]] controller of a tuning file (a scenario file
in a random sea with a [tune] table: seed, train_seeds, held_out_seeds,
maxiter, popsize, gains, weights, force_limits; docs/control.md, 'Tuning') over
its training seas, each generation one parallel batch, and reports the
objective on the training and on the held-out seas before and after.

example:
  offshore-crane tune my_tuning.toml"""
"""What ``offshore-crane tune --help`` says, its examples included."""


def add(commands: Any) -> None:
    """Registers the ``tune`` command."""
    p = command(commands, "tune", tune_file, SUMMARY, DESCRIPTION)
    p.add_argument("tuning", help="the tuning file (TOML)")
    p.add_argument("--threads", type=threads, default=None, help="threads, 1 to 4096 (default: all cores)")
