"""``offshore-crane reproduce``: the paper's section 4 from the shipped scenario files."""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from ..io.files import write_csv
from .experiments import run_and_write
from .options import OUTPUT_HELP, command, run_options, seeds


def reproduce(args: argparse.Namespace) -> int:
    """Runs every experiment of the paper's section 4 and writes tables, figures and data."""
    from ..config import paper_scenarios
    from ..studies.reproduce import QUICK

    started = time.perf_counter()
    run_and_write(paper_scenarios(), dict(QUICK) if args.quick else None, args, plot=not args.no_plots)
    if args.seeds:
        _table3_distribution(args.seeds, Path(args.out), args.threads)
    print(f"done in {time.perf_counter() - started:.1f} s")
    print("the differences from the paper and their reasons: docs/reproduction.md")
    return 0


def _table3_distribution(seeds: int, out: Path, threads: int | None) -> None:
    """Table 3 over ``seeds`` seas per heading (the shipped campaign), stored in
    ``out/table3_<seeds>seeds`` (resumed if it is there), printed beside the paper's values."""
    from ..campaign import run_campaign
    from ..campaign.design import SHIPPED_DIR, load_campaign
    from ..campaign.report import format_paper_percentiles, paper_percentiles
    from ..campaign.store import MANIFEST
    from ..config import load_document

    c = load_campaign(SHIPPED_DIR / "table3_sea_state_3.toml", repetitions=seeds)
    folder = out / f"table3_{seeds}seeds"
    print(
        f"\nTable 3 over {seeds} sea realizations at each of {len(c.grid[0].values)} headings ({c.runs} runs) into {folder}/"
    )
    done = run_campaign(c, folder, workers=threads, resume=(folder / MANIFEST).is_file())
    paper = load_document(c.document, c.source, c.folder, "table3").paper_table or {}
    by = ["ship.heading_deg", "label"]
    frame = paper_percentiles(done.results(), paper, by)
    write_csv(folder, "paper_percentiles.csv", frame)
    print("\n".join(format_paper_percentiles(frame, by)))


SUMMARY = "regenerate the paper's experiments: tables, figures and data"
"""The command's line in ``offshore-crane --help``."""

DESCRIPTION = (
    """\
Runs the paper's section 4 from the scenario files shipped in the package: Fig.
3 (open loop), Figs. 4-5 and Table 3 (Sea State III), Figs. 6-8 (impact,
parameter change, Sea State IV) and two extra experiments. Prints each table
beside the paper's published numbers and writes PNG figures, a CSV per run, one
MATLAB .mat file with every run and the metrics as JSON.

"""
    + OUTPUT_HELP
    + """

example:
  offshore-crane reproduce --out reproduction"""
)
"""What ``offshore-crane reproduce --help`` says, its examples included."""


def add(commands: Any) -> None:
    """Registers the ``reproduce`` command."""
    p = command(commands, "reproduce", reproduce, SUMMARY, DESCRIPTION)
    p.add_argument("--out", default="reproduction", help="output folder (default: reproduction)")
    p.add_argument(
        "--quick", action="store_true", help="12 s runs at dt = 2 ms (for tests; the tables then differ)"
    )
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument(
        "--seeds",
        type=seeds,
        default=None,
        metavar="N",
        help="also run Table 3 over N sea realizations at each of four headings (a campaign, "
        "stored in OUT/table3_Nseeds) and print where the paper's values fall",
    )
    run_options(p)
