"""Runs scenario files and writes what they produce: tables, figures, CSV, MATLAB and JSON.

``offshore-crane reproduce`` runs every shipped scenario (the paper's section 4);
``offshore-crane simulate FILE`` runs one. Both load every file first
(:func:`load_experiments`), work out every file they will write (:func:`output_names`, which
refuses two runs or figures that would share a file), check the output folder
(:class:`OutputFolder`) and only then run (:func:`run_loaded`) and write
(:func:`write_outputs`).

The output folder. Each file is written under a temporary name in its folder and then renamed
over the old one (``os.replace``), so that a full disk or an interruption leaves either the old
file or the new one, never a file cut short. Nothing is written outside the folder. The folder
keeps a manifest, ``offshore-crane-outputs.json``, of the files the last run wrote: a later run
into the same folder replaces them, removes those it does not write itself (a run or figure
that no longer exists would otherwise stay mixed in with the new ones) and says which. A
folder that holds other files (no manifest, or files of ours that the manifest does not list)
is refused unless ``overwrite`` (``--overwrite``): then the files of the names this run writes
are replaced and every other file is left alone.
"""

from __future__ import annotations

import contextlib
import functools
import json
import math
import numbers
import re
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

import numpy as np

from ._core import InvalidInputError
from .config import Experiment, load_scenario
from .files import TEMPORARY_SUFFIX, OutputError, inside, write_atomic
from .results import SimulationResult
from .runs import simulate_batch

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

MANIFEST = "offshore-crane-outputs.json"
"""The file in an output folder that lists what the last run wrote there."""

MIN_RATE = 1e-3
"""The lowest sample rate of the data files, Hz (one sample per 1000 s); 0 means every step."""

_OURS = re.compile(r"(runs/[^/]+\.csv|[^/]+\.png|reproduction\.mat|metrics\.json)")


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


def load_experiments(paths: Sequence[Path], overrides: dict[str, Any] | None = None) -> list[Experiment]:
    """Loads every file (raising for the first bad one, with all its problems)."""
    return [load_scenario(p, overrides) for p in paths]


def run_loaded(
    experiments: Sequence[Experiment], threads: int | None = None, progress: IO[str] | None = None
) -> list[ExperimentResult]:
    """Runs each experiment's runs as one parallel batch in Rust.

    On Ctrl-C the ``KeyboardInterrupt`` carries ``experiments``: the results so far, the
    interrupted experiment's runs included (finished ones complete, the others stopped)."""
    bar = _Progress(sum(len(e.runs) for e in experiments), progress or sys.stderr)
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
                        e, partial, time.perf_counter() - started, [r.metrics().as_dict() for r in partial]
                    )
                )
            stop.experiments = out  # type: ignore[attr-defined]
            raise
        seconds = time.perf_counter() - started
        bar.step(len(results), e.name)
        out.append(ExperimentResult(e, results, seconds, [r.metrics().as_dict() for r in results]))
    return out


def run_experiments(
    paths: Sequence[Path],
    overrides: dict[str, Any] | None = None,
    threads: int | None = None,
    progress: IO[str] | None = None,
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
    for name, key, unit in TABLE_ROWS:
        row = [f"{name}, {unit}"]
        for label, m in zip(labels, er.metrics, strict=False):
            row.append(_fmt(m[key]))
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
    return "\n".join(text)


def _safe(name: str) -> str:
    """A MATLAB-valid identifier from a label."""
    s = re.sub(r"[^0-9A-Za-z_]", "_", name).strip("_") or "run"
    s = re.sub(r"_+", "_", s)
    return ("r_" + s if not s[0].isalpha() else s)[:63]


def _json_safe(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _json_safe(x) for k, x in v.items()}
    if isinstance(v, list):
        return [_json_safe(x) for x in v]
    return v


def _run_record(r: SimulationResult, metrics: dict[str, Any]) -> dict[str, Any]:
    """What metrics.json holds of a run: its metrics (NaN as None), its status, the time and
    state it reached as numbers, and why it stopped in words (for a reader: the numbers are
    what a comparison reads, the words carry them only as text)."""
    record: dict[str, Any] = _json_safe(
        {
            "metrics": metrics,
            "complete": r.complete,
            "status": r.status,
            "final_time": float(r.final_time),
            "final_q": [float(v) for v in r.final_q],
            "final_qd": [float(v) for v in r.final_qd],
            "stop_reason": r.stop_reason,
        }
    )
    return record


def check_rate(rate: Any) -> float:
    """The data files' sample rate: 0 (every step) or a finite number >= MIN_RATE Hz."""
    if (
        isinstance(rate, bool)
        or not isinstance(rate, numbers.Real)
        or not (rate == 0 or (math.isfinite(rate) and float(rate) >= MIN_RATE))
    ):
        raise InvalidInputError(
            f"rate = {rate!r} is not allowed: must be 0 (every step) or a finite number >= {MIN_RATE:g} Hz"
        )
    return float(rate)


def _csv_name(e: Experiment, label: str) -> str:
    return f"runs/{e.name}__{_safe(label)}.csv"


def _csv_writer(data: np.ndarray, header: str) -> Callable[[IO[bytes]], None]:
    def write(f: IO[bytes]) -> None:
        np.savetxt(f, data, delimiter=",", header=header, comments="", fmt="%.9g")

    return write


def _ship_figure(e: Experiment) -> str:
    """The name of the experiment's ship-motion figure, or "" if it draws none."""
    return e.ship_figure if e.ship_figure and e.runs and e.runs[0][1].ship is not None else ""


def output_names(experiments: Sequence[Experiment], plot: bool = True) -> list[str]:
    """Every file :func:`write_outputs` will write, as paths relative to the output folder.

    Raises
    ------
    OutputError
        If two runs, experiments or figures would share a file (or a MATLAB field): labels
        are cleaned to letters, digits and '_' for the file names, and letter case does not
        tell files apart on every file system, so "TP-SMC", "TP_SMC" and "tp smc" collide.
    """
    taken: dict[str, str] = {}
    names: list[str] = []

    def claim(name: str, what: str) -> None:
        key = name.casefold()
        if key in taken:
            raise OutputError(
                f"{taken[key]} and {what} would both be written to {name} (labels and names are cleaned to "
                "letters, digits and '_' for file names, and letter case does not tell files apart on every "
                "file system): rename one of them"
            )
        taken[key] = what
        names.append(name)

    claim("reproduction.mat", "the MATLAB file")
    claim("metrics.json", "the metrics")
    experiment_fields: dict[str, str] = {}
    for e in experiments:
        where = e.source or e.name
        field_name = _safe(e.name)
        if field_name in experiment_fields:
            raise OutputError(
                f"the experiments {experiment_fields[field_name]} and {where} would share the MATLAB field "
                f"{field_name!r} of reproduction.mat: rename one of the files"
            )
        experiment_fields[field_name] = where
        for label, _ in e.runs:
            claim(_csv_name(e, label), f"the run {label!r} of {where}")
        if plot:
            claim(f"{e.figure}.png", f"the figure of {where}")
            if _ship_figure(e):
                claim(f"{_ship_figure(e)}.png", f"the ship figure of {where}")
    return names


def _listing(names: Sequence[str], limit: int = 6) -> str:
    shown = ", ".join(names[:limit])
    return shown + (f" and {len(names) - limit} more" if len(names) > limit else "")


class OutputFolder:
    """An output folder checked before anything runs, and the writer of its files.

    ``OutputFolder(root, names, overwrite)`` creates the folder and its subfolders, checks
    that every file of ``names`` (relative paths, from :func:`output_names`) can be written
    there and stays inside it, and applies the manifest rule of the module docs. Afterwards
    ``replaced`` lists the existing files that will be replaced and ``stale`` the files of the
    earlier run that this one does not write (removed by :meth:`finish`).

    Raises
    ------
    OutputError
        A folder that is a file, cannot be created or written, or holds files of other
        origin (without ``overwrite``); a name that would leave the folder.
    """

    def __init__(self, root: str | Path, names: Sequence[str], overwrite: bool = False):
        self.root = Path(root)
        self.names = list(names)
        self.written: list[Path] = []
        self.removed: list[str] = []
        root = self.root
        if root.exists() and not root.is_dir():
            raise OutputError(
                f"{root}: the output folder is a file; give a folder (new, empty, or one written before)"
            )
        try:
            root.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise OutputError(f"{root}: the output folder cannot be created: {e.strerror or e}") from None
        for name in self.names:
            if not inside(root, name):
                raise OutputError(f"{name}: would be written outside the output folder {root}; refused")
            target = root / name
            if target.exists() and not target.is_file():
                raise OutputError(f"{target}: exists and is not a file, so it cannot be replaced")
        previous, problem = self._read_manifest()
        planned = set(self.names)
        existing = [n for n in self.names if (root / n).exists()]
        ours = set(previous or ())
        foreign = [n for n in existing if n not in ours]
        if not overwrite:
            if problem:
                raise OutputError(
                    f"{root / MANIFEST}: {problem}; pass --overwrite (overwrite=True) to write into {root} anyway"
                )
            if previous is None and self._has_entries():
                raise OutputError(
                    f"{root}: the folder is not empty and holds no {MANIFEST} of an earlier offshore-crane run; choose a "
                    "new or empty folder, or pass --overwrite (overwrite=True) to write into it (files of the names this "
                    "run writes are then replaced, nothing else is touched)"
                )
            if foreign:
                raise OutputError(
                    f"{root}: {_listing(foreign)} exist(s) but {MANIFEST} does not list them as written by an earlier run; "
                    "move them away or pass --overwrite (overwrite=True) to replace them"
                )
        self.previous = sorted(ours)
        self.replaced = existing
        self.stale = sorted(n for n in ours - planned if (root / n).is_file())
        for folder in sorted({(root / n).parent for n in self.names} | {root}):
            try:
                folder.mkdir(parents=True, exist_ok=True)
                with tempfile.TemporaryFile(dir=folder):
                    pass
            except OSError as e:
                raise OutputError(f"{folder}: cannot write there: {e.strerror or e}") from None
        self._manifest(sorted(ours | planned), complete=False)

    def _read_manifest(self) -> tuple[list[str] | None, str]:
        """The files the manifest lists (only names of ours inside the folder), or None if there
        is none; and a problem with it ("" if none)."""
        path = self.root / MANIFEST
        if not path.exists():
            return None, ""
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
            files = data["files"]
            if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
                raise ValueError("'files' is not a list of names")
        except (OSError, ValueError, KeyError, TypeError) as e:
            return None, f"cannot be read as a manifest ({e})"
        return [f for f in files if _OURS.fullmatch(f) and inside(self.root, f)], ""

    def _has_entries(self) -> bool:
        for entry in self.root.iterdir():
            if entry.name == MANIFEST:
                continue
            if (
                entry.name == "runs"
                and entry.is_dir()
                and not entry.is_symlink()
                and not any(entry.iterdir())
            ):
                continue
            return True
        return False

    def _manifest(self, files: Sequence[str], complete: bool) -> None:
        from . import __version__

        text = json.dumps(
            {"written_by": f"offshore-crane {__version__}", "complete": complete, "files": list(files)},
            indent=1,
        )
        self._atomic(MANIFEST, lambda f: f.write(text.encode("utf-8")))

    def _atomic(self, name: str, write: Callable[[IO[bytes]], Any]) -> Path:
        return write_atomic(
            self.root, name, write, f"{len(self.written)} of {len(self.names)} files were written"
        )

    def write(self, name: str, write: Callable[[IO[bytes]], Any]) -> Path:
        """Writes one planned file atomically: ``write`` gets a binary file to fill."""
        if name not in self.names:
            raise OutputError(f"{name}: not among the planned outputs of this run")  # a bug, not an input
        path = self._atomic(name, write)
        self.written.append(path)
        return path

    def finish(self) -> list[str]:
        """Removes the stale files of the earlier run and our leftover temporary files, and
        writes the manifest of this run. Returns the names removed."""
        removed = []
        for name in self.stale:
            try:
                (self.root / name).unlink()
                removed.append(name)
            except FileNotFoundError:
                pass
            except OSError as e:
                raise OutputError(
                    f"{self.root / name}: a stale file of the earlier run cannot be removed: {e.strerror or e}"
                ) from None
        for folder in {(self.root / n).parent for n in self.names} | {self.root}:
            for leftover in folder.glob(f".*{TEMPORARY_SUFFIX}"):
                with contextlib.suppress(OSError):
                    leftover.unlink()
        self._manifest(self.names, complete=True)
        self.removed = removed
        return removed


def pinned_metrics(results: Sequence[ExperimentResult]) -> dict[str, Any]:
    """Per experiment and run label: the metrics (NaN as None), the status, the final time and
    state and the stop reason; what metrics.json holds of each run, and what the regression
    pin of ``reproduce --quick`` (tests/data/reproduce_quick_metrics.json) stores."""
    return {
        er.experiment.name: {
            label: _run_record(r, m)
            for (label, _), r, m in zip(er.experiment.runs, er.results, er.metrics, strict=False)
        }
        for er in results
    }


def write_outputs(
    results: list[ExperimentResult],
    out: Path | OutputFolder,
    plot: bool = True,
    rate: float = 100.0,
    overwrite: bool = False,
) -> list[Path]:
    """Writes a CSV per run, one MATLAB file with every run, the metrics as JSON and (with
    ``plot``) a PNG per experiment (and its ship motion where asked). Returns the paths.

    ``out`` is an :class:`OutputFolder` prepared before the runs (what the command line does),
    or a folder, checked now by the same rules (``overwrite`` as there).

    The data files hold the runs at ``rate`` Hz (every integrator step if 0 or if the run's
    own rate is lower; see :func:`check_rate`). At the default 100 Hz, which resolves the sway
    (periods of seconds) and the controllers' transients, the paper's 18 runs take 15 MB; at
    every step of 1 kHz they would take 150 MB and ten times as long to write. The metrics are
    always computed from every step."""
    from scipy.io import savemat

    rate = check_rate(rate)
    experiments = [er.experiment for er in results]
    folder = (
        out
        if isinstance(out, OutputFolder)
        else OutputFolder(out, output_names(experiments, plot), overwrite)
    )
    mat: dict[str, Any] = {}
    summary: dict[str, Any] = {}
    for er in results:
        e = er.experiment
        mat_runs: dict[str, Any] = {}
        runs_json: dict[str, Any] = {}
        for (label, _), r, m in zip(e.runs, er.results, er.metrics, strict=False):
            names, data = r.columns()
            stride = 1.0 / (rate * r.scenario.dt) if rate > 0 else 1.0
            every = int(min(max(1.0, round(stride)), max(len(data), 1)))
            data = data[::every]
            header = ",".join(names)
            folder.write(
                _csv_name(e, label),
                _csv_writer(data, header),
            )
            mat_runs[_safe(label)] = {
                "label": label,
                **{n: data[:, i] for i, n in enumerate(names)},
                "complete": r.complete,
                "stop_reason": r.stop_reason,
                "metrics": {k: (np.nan if v is None else v) for k, v in m.items()},
            }
            runs_json[label] = _run_record(r, m)
        mat[_safe(e.name)] = {"title": e.title, **mat_runs}
        summary[e.name] = {
            "title": e.title,
            "source": e.source,
            "seconds": er.seconds,
            "runs": runs_json,
            "paper": e.paper_table,
        }
    folder.write("reproduction.mat", lambda f: savemat(f, mat, long_field_names=True))
    text = json.dumps(_json_safe(summary), indent=2)
    folder.write("metrics.json", lambda f: f.write(text.encode("utf-8")))
    if plot:
        _figures(results, folder)
    folder.finish()
    return list(folder.written)


def _figures(results: list[ExperimentResult], folder: OutputFolder) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .plotting import plot_comparison, plot_ship_motion

    for er in results:
        e = er.experiment
        fig = plot_comparison(
            er.results, [label for label, _ in e.runs], title=e.title, reference=er.results[0].reference
        )
        try:
            folder.write(f"{e.figure}.png", functools.partial(fig.savefig, format="png", dpi=90))
        finally:
            plt.close(fig)
        if _ship_figure(e):
            ship: Any = e.runs[0][1].ship  # a signal object: _ship_figure is "" without one
            t = er.results[0].t
            fig = plot_ship_motion(t, ship.sample(t), title=e.ship_title or f"Ship motion: {e.title}")
            try:
                folder.write(f"{_ship_figure(e)}.png", functools.partial(fig.savefig, format="png", dpi=90))
            finally:
                plt.close(fig)
