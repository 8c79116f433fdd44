"""The ``offshore-crane`` command line: one module per command (``swing``, ``reproduce``,
``simulate``, ``campaign``, ``robustness``, ``leaderboard``, ``tune``, ``fmu``), each registering its parser with
``add(commands)``; the argument types they share are in :mod:`.options`."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

from .. import __version__
from .._core import InvalidInputError
from . import campaign, fmu, leaderboard, reproduce, robustness, simulate, swing, tune

__all__ = ["main"]

COMMANDS = (swing, reproduce, simulate, campaign, robustness, leaderboard, tune, fmu)
"""The commands, in the order ``--help`` lists them."""


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="offshore-crane",
        description="Simulator and controllers for container cranes on ships.",
    )
    parser.add_argument("--version", action="version", version=f"offshore-crane {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for command in COMMANDS:
        command.add(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """The ``offshore-crane`` command. Scenario problems are reported, not raised."""
    from ..studies.reproduce import format_table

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
        done = sum(1 for r in runs if r.finished)
        finished = (
            f": {done} of the {len(runs)} runs shown had finished; no output was written" if runs else ""
        )
        print(f"\noffshore-crane: interrupted{finished}", file=sys.stderr)
        return 130
