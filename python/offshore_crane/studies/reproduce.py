"""Runs scenario files and reports them: the paper's experiments, their tables and data.

``offshore-crane reproduce`` runs every shipped scenario (the paper's section 4);
``offshore-crane simulate FILE`` runs one. Both load every file first
(:func:`load_experiments`), work out every file they will write (:func:`output_names`, which
refuses two runs or figures that would share a file), check the output folder
(:class:`OutputFolder`) and only then run (:func:`run_loaded`) and write
(:func:`write_outputs`). The folder and the writers are in :mod:`offshore_crane.io`
(``io.folder``, ``io.writers``); they are re-exported here.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..config import Experiment, load_scenario
from ..io.files import OutputError
from ..io.folder import MANIFEST, OutputFolder
from ..io.progress import Progress
from ..io.writers import MIN_RATE, check_rate, output_names, run_record, write_outputs
from ..results import SimulationResult
from ..runs import simulate_batch

__all__ = [
    "ExperimentResult",
    "OutputError",
    "OutputFolder",
    "load_experiments",
    "run_loaded",
    "run_experiments",
    "format_table",
    "output_names",
    "write_outputs",
    "check_rate",
    "pinned_metrics",
    "TABLE_ROWS",
    "QUICK",
    "MANIFEST",
    "MIN_RATE",
]

QUICK = {"duration": 12.0, "dt": 0.002}
"""The settings of ``reproduce --quick``: 12 s runs at dt = 2 ms (for tests)."""

TABLE_ROWS = (
    ("RMSE (x)", "rmse_x", "m"),
    ("RMSE (y)", "rmse_y", "m"),
    ("Max lateral sway (delta)", "max_lateral_sway", "rad"),
    ("Max longitudinal sway (theta)", "max_longitudinal_sway", "rad"),
    ("Max control force (fx)", "max_fx", "N"),
    ("Max control force (fy)", "max_fy", "N"),
    ("Max control force (fl)", "max_fl", "N"),
    ("Residual lateral sway (delta)", "residual_lateral_sway", "rad"),
    ("Residual longitudinal sway (theta)", "residual_longitudinal_sway", "rad"),
    ("Settling time", "settling_time", "s"),
    ("RMSE after arrival (x)", "rmse_after_arrival_x", "m"),
    ("RMSE after arrival (y)", "rmse_after_arrival_y", "m"),
    ("RMSE after arrival (l)", "rmse_after_arrival_l", "m"),
)
"""The rows of the printed tables: the paper's Table 3 first, then ours. Each quantity has one
name: the metric's (``max_lateral_sway``), said in words with its symbol (the figures' panel
titles say the same: "(d) Lateral sway angle delta"); the paper's "Max angle" is its max
lateral and longitudinal sway."""
LANDING_ROWS = (
    ("Touchdown time", "touchdown_time", "s"),
    ("Touchdown closing speed", "touchdown_speed", "m/s"),
    ("Touchdown offset", "touchdown_offset", "m"),
    ("Deck velocity at touchdown", "deck_velocity", "m/s"),
    ("Re-lift (a held run)", "relift_time", "s"),
    ("Bounce (re-contact after it)", "bounce", "1 = yes"),
)
"""The rows a scenario with a [transfer] adds (``offshore_crane.landing.LANDING_METRICS``)."""


@dataclass
class ExperimentResult:
    """An experiment and the results of its runs, in the file's order."""

    experiment: Experiment
    results: list[SimulationResult]
    seconds: float = 0.0
    metrics: list[dict[str, float]] = field(default_factory=list)


def load_experiments(paths: Sequence[Path], overrides: dict[str, Any] | None = None) -> list[Experiment]:
    """Loads every file (raising for the first bad one, with all its problems)."""
    return [load_scenario(p, overrides) for p in paths]


def run_loaded(
    experiments: Sequence[Experiment], threads: int | None = None, progress: bool | None = None
) -> list[ExperimentResult]:
    """Runs each experiment's runs as one parallel batch in Rust, reporting progress by
    experiment (:class:`~offshore_crane.io.progress.Progress`: None a bar on a terminal only,
    True lines off a terminal too).

    On Ctrl-C the ``KeyboardInterrupt`` carries ``experiments``: the results so far, the
    interrupted experiment's runs included (finished ones complete, the others stopped)."""
    bar = Progress(sum(len(e.runs) for e in experiments), "run", "running", progress)
    out = []
    for e in experiments:
        started = time.perf_counter()
        try:
            results = simulate_batch([s for _, s in e.runs], threads)
        except KeyboardInterrupt as stop:
            partial = getattr(stop, "results", None) or []
            if partial:
                out.append(
                    ExperimentResult(
                        e, partial, time.perf_counter() - started, [r.measures() for r in partial]
                    )
                )
            stop.experiments = out  # type: ignore[attr-defined]
            bar.close()
            raise
        seconds = time.perf_counter() - started
        bar.update(len(results), e.name)
        out.append(ExperimentResult(e, results, seconds, [r.measures() for r in results]))
    bar.close()
    return out


def run_experiments(
    paths: Sequence[Path],
    overrides: dict[str, Any] | None = None,
    threads: int | None = None,
    progress: bool | None = None,
) -> list[ExperimentResult]:
    """Loads every file first (so that a bad one stops everything before anything runs), then
    runs each experiment's runs as one parallel batch in Rust."""
    return run_loaded(load_experiments(paths, overrides), threads, progress)


def _fmt(v: float | None) -> str:
    if v is None:
        return "-"
    if isinstance(v, float) and math.isnan(v):
        return "n/a"
    a = abs(v)
    if a != 0 and (a >= 1e4 or a < 1e-3):
        return f"{v:.4e}"
    return f"{v:.4f}"


def format_table(er: ExperimentResult) -> str:
    """The experiment's metrics, runs as columns; where the paper published a value (Table 3),
    it stands beside ours."""
    e = er.experiment
    labels = [label for label, _ in e.runs]
    paper = e.paper_table or {}
    headers = ["metric"]
    for label in labels:
        headers.append(label)
        if label in paper:
            headers.append(f"{label} (paper)")
    rows = []
    landing = any(r.landing is not None for r in er.results)
    for name, key, unit in TABLE_ROWS + (LANDING_ROWS if landing else ()):
        row = [f"{name}, {unit}"]
        for label, m in zip(labels, er.metrics, strict=False):
            row.append(_fmt(m.get(key)))
            if label in paper:
                row.append(_fmt(paper[label].get(key)))
        rows.append(row)
    status = ["run"]
    # An interrupted experiment has the results of its first runs only.
    for label, r in zip(labels, er.results, strict=False):
        status += [r.stop_summary, ""] if label in paper else [r.stop_summary]
    widths = [max(len(str(c)) for c in col) for col in zip(headers, *rows, status, strict=False)]

    def line(cells: Sequence[Any]) -> str:
        return "  ".join(str(c).ljust(w) for c, w in zip(cells, widths, strict=False))

    text = [e.title, "=" * len(e.title), line(headers), line(["-" * w for w in widths])]
    text += [line(r) for r in rows] + [line(status)]
    if any("n/a" in r for r in rows):
        text.append(
            "n/a: the run has no such value (a settling time needs every step taken; a metric after arrival, "
            "the run going on past the planned arrival; a re-lift and a bounce, a landing held on)"
        )
    return "\n".join(text)


def pinned_metrics(results: Sequence[ExperimentResult]) -> dict[str, Any]:
    """Per experiment and run label: the metrics (NaN as None), the status, the final time and
    state and the stop reason; what metrics.json holds of each run, and what the regression
    pin of ``reproduce --quick`` (tests/data/reproduce_quick_metrics.json) stores."""
    return {
        er.experiment.name: {
            label: run_record(r, m)
            for (label, _), r, m in zip(er.experiment.runs, er.results, er.metrics, strict=False)
        }
        for er in results
    }
