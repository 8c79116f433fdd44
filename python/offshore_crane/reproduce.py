"""Runs scenario files and writes what they produce: tables, figures, CSV, MATLAB and JSON.

``offshore-crane reproduce`` runs every shipped scenario (the paper's section 4);
``offshore-crane simulate FILE`` runs one. Both go through :func:`run_experiments`.
"""

from __future__ import annotations

import json
import math
import re
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any, Optional, Sequence

import numpy as np

from .config import Experiment, load_scenario
from .results import SimulationResult
from .runs import simulate_batch

__all__ = ["ExperimentResult", "run_experiments", "format_table", "write_outputs", "TABLE_ROWS"]

TABLE_ROWS = (
    ("RMSE (x)", "rmse_x", "m"),
    ("RMSE (y)", "rmse_y", "m"),
    ("Max angle (delta)", "max_lateral_sway", "rad"),
    ("Max angle (theta)", "max_longitudinal_sway", "rad"),
    ("Max control force (fx)", "max_fx", "N"),
    ("Max control force (fy)", "max_fy", "N"),
    ("Max control force (fl)", "max_fl", "N"),
    ("Residual sway (delta)", "residual_lateral_sway", "rad"),
    ("Residual sway (theta)", "residual_longitudinal_sway", "rad"),
    ("Settling time", "settling_time", "s"),
    ("RMSE after arrival (x)", "rmse_after_arrival_x", "m"),
    ("RMSE after arrival (y)", "rmse_after_arrival_y", "m"),
    ("RMSE after arrival (l)", "rmse_after_arrival_l", "m"),
)
"""The rows of the printed tables: the paper's Table 3 first, then ours."""


@dataclass
class ExperimentResult:
    """An experiment and the results of its runs, in the file's order."""

    experiment: Experiment
    results: list[SimulationResult]
    seconds: float = 0.0
    metrics: list[dict[str, float]] = field(default_factory=list)


class _Progress:
    """A one-line progress bar on a terminal, plain lines otherwise."""

    def __init__(self, total: int, stream: IO[str]):
        self.total, self.done, self.stream = total, 0, stream
        self.tty = hasattr(stream, "isatty") and stream.isatty()

    def step(self, n: int, what: str) -> None:
        self.done += n
        width = 30
        filled = int(width * self.done / max(self.total, 1))
        bar = "#" * filled + "." * (width - filled)
        line = f"[{bar}] {self.done}/{self.total} runs  {what}"
        if self.tty:
            self.stream.write("\r" + line[:110].ljust(110))
            if self.done >= self.total:
                self.stream.write("\n")
        else:
            self.stream.write(line + "\n")
        self.stream.flush()


def run_experiments(
    paths: Sequence[Path],
    overrides: Optional[dict[str, Any]] = None,
    threads: Optional[int] = None,
    progress: Optional[IO[str]] = None,
) -> list[ExperimentResult]:
    """Loads every file first (so that a bad one stops everything before anything runs), then
    runs each experiment's runs as one parallel batch in Rust."""
    experiments = [load_scenario(p, overrides) for p in paths]
    bar = _Progress(sum(len(e.runs) for e in experiments), progress or sys.stderr)
    out = []
    for e in experiments:
        started = time.perf_counter()
        results = simulate_batch([s for _, s in e.runs], threads)
        seconds = time.perf_counter() - started
        bar.step(len(results), e.name)
        out.append(ExperimentResult(e, results, seconds, [r.metrics().as_dict() for r in results]))
    return out


def _fmt(v: Optional[float]) -> str:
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
    for name, key, unit in TABLE_ROWS:
        row = [f"{name}, {unit}"]
        for label, m in zip(labels, er.metrics):
            row.append(_fmt(m[key]))
            if label in paper:
                row.append(_fmt(paper[label].get(key)))
        rows.append(row)
    status = ["run"] + sum(
        ([r.stop_summary] + ([""] if label in paper else []) for label, r in zip(labels, er.results)),
        [],
    )
    widths = [max(len(str(c)) for c in col) for col in zip(headers, *rows, status)]
    line = lambda cells: "  ".join(str(c).ljust(w) for c, w in zip(cells, widths))  # noqa: E731
    text = [e.title, "=" * len(e.title), line(headers), line(["-" * w for w in widths])]
    text += [line(r) for r in rows] + [line(status)]
    return "\n".join(text)


def _safe(name: str) -> str:
    """A MATLAB-valid identifier from a label."""
    s = re.sub(r"[^0-9A-Za-z_]", "_", name).strip("_") or "run"
    s = re.sub(r"_+", "_", s)
    return ("r_" + s if not s[0].isalpha() else s)[:63]


def _columns(r: SimulationResult) -> tuple[list[str], np.ndarray]:
    names = ["t", "x", "y", "l", "delta", "theta", "dx", "dy", "dl", "ddelta", "dtheta", "fx", "fy", "fl",
             "x_ref", "y_ref", "l_ref", "s_x", "s_y", "s_l", "gain_x", "gain_y", "gain_l"]
    data = np.column_stack([r.t, r.q, r.qd, r.u, r.reference.position, r.sliding, r.gain])
    return names, data


def _json_safe(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _json_safe(x) for k, x in v.items()}
    return v


def write_outputs(results: list[ExperimentResult], out: Path, plot: bool = True, rate: float = 100.0) -> list[Path]:
    """Writes a CSV per run, one MATLAB file with every run, the metrics as JSON and (with
    ``plot``) a PNG per experiment (and its ship motion where asked). Returns the paths.

    The data files hold the runs at ``rate`` Hz (every integrator step if 0 or if the run's
    own rate is lower). At the default 100 Hz, which resolves the sway (periods of seconds)
    and the controllers' transients, the paper's 18 runs take 15 MB; at every step of 1 kHz
    they would take 150 MB and ten times as long to write. The metrics are always computed
    from every step."""
    from scipy.io import savemat

    out.mkdir(parents=True, exist_ok=True)
    (out / "runs").mkdir(exist_ok=True)
    written: list[Path] = []
    mat: dict[str, Any] = {}
    summary: dict[str, Any] = {}
    for er in results:
        e = er.experiment
        mat_runs: dict[str, Any] = {}
        runs_json: dict[str, Any] = {}
        for (label, _), r, m in zip(e.runs, er.results, er.metrics):
            names, data = _columns(r)
            path = out / "runs" / f"{e.name}__{_safe(label)}.csv"
            every = max(1, int(round(1.0 / (rate * r.scenario.dt)))) if rate > 0 else 1
            data = data[::every]
            np.savetxt(path, data, delimiter=",", header=",".join(names), comments="", fmt="%.9g")
            written.append(path)
            mat_runs[_safe(label)] = {
                "label": label,
                **{n: data[:, i] for i, n in enumerate(names)},
                "complete": r.complete,
                "stop_reason": r.stop_reason,
                "metrics": {k: (np.nan if v is None else v) for k, v in m.items()},
            }
            runs_json[label] = {"metrics": m, "complete": r.complete, "stop_reason": r.stop_reason}
        mat[_safe(e.name)] = {"title": e.title, **mat_runs}
        summary[e.name] = {"title": e.title, "source": e.source, "seconds": er.seconds, "runs": runs_json,
                           "paper": e.paper_table}
    mat_path = out / "reproduction.mat"
    savemat(mat_path, mat, long_field_names=True)
    json_path = out / "metrics.json"
    json_path.write_text(json.dumps(_json_safe(summary), indent=2), encoding="utf-8")
    written += [mat_path, json_path]
    if plot:
        written += _figures(results, out)
    return written


def _figures(results: list[ExperimentResult], out: Path) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plotting import plot_comparison, plot_ship_motion

    paths = []
    for er in results:
        e = er.experiment
        fig = plot_comparison(er.results, [label for label, _ in e.runs], title=e.title, reference=er.results[0].reference)
        path = out / f"{e.figure}.png"
        fig.savefig(path, dpi=90)
        plt.close(fig)
        paths.append(path)
        ship = e.runs[0][1].ship
        if e.ship_figure and ship is not None:
            t = er.results[0].t
            fig = plot_ship_motion(t, ship.sample(t), title=e.ship_title or f"Ship motion: {e.title}")
            path = out / f"{e.ship_figure}.png"
            fig.savefig(path, dpi=90)
            plt.close(fig)
            paths.append(path)
    return paths
