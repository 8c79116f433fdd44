"""What ``reproduce`` and ``simulate`` share: loading scenario files, checking the output folder,
running, printing the tables and writing, in that order."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from ..studies.reproduce import ExperimentResult


def run_and_write(
    paths: list[Path],
    overrides: dict[str, Any] | None,
    args: argparse.Namespace,
    plot: bool,
    one_scenario: bool = False,
) -> list[ExperimentResult]:
    """Loads, checks the output folder, runs, prints the tables, writes; in that order, so that
    a bad file or folder stops everything before anything runs. ``one_scenario`` (``simulate``):
    its data files are named after the scenario, and only ``--clean`` removes what other
    scenarios wrote into the folder; else (``reproduce``) the folder is the reproduction's."""
    from ..io.folder import MANIFEST
    from ..io.writers import REPRODUCTION, DataNames, output_folder, write_outputs
    from ..studies.reproduce import format_table, load_experiments, run_loaded

    experiments = load_experiments(paths, overrides)
    names = DataNames.of(experiments[0].name) if one_scenario else REPRODUCTION
    clean = bool(getattr(args, "clean", False)) or not one_scenario
    folder = output_folder(Path(args.out), experiments, plot, args.overwrite, names, clean)
    results = run_loaded(experiments, threads=args.threads, progress=True)
    for er in results:
        print()
        print(format_table(er))
    written = write_outputs(results, folder, plot=plot, rate=args.rate, names=names)
    if folder.replaced:
        print(f"\nreplaced {len(folder.replaced)} file(s) in {args.out}/: {listing(folder.replaced)}")
    if folder.removed:
        print(
            f"removed {len(folder.removed)} file(s) of the earlier run that this run does not write: {listing(folder.removed)}"
        )
    if folder.kept:
        print(
            f"kept {len(folder.kept)} file(s) of other scenarios (--clean removes them): {listing(folder.kept)}"
        )
    print(
        f"\nwrote {len(written)} files to {args.out}/ (CSV per run in runs/, {names.mat}, {names.metrics}"
        f"{', PNG figures' if plot else ''}; listed in {MANIFEST})"
    )
    return results


def listing(names: list[str], limit: int = 8) -> str:
    return ", ".join(names[:limit]) + (f" and {len(names) - limit} more" if len(names) > limit else "")
