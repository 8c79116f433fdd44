"""The run-data writers, one registry: what ``reproduce`` and ``simulate`` write of their runs.

Each :class:`Writer` of :data:`WRITERS` names the files it will write (so that two runs or
figures that would share a file are refused before anything runs, and the output folder's
manifest knows what is ours) and writes them into an :class:`~.folder.OutputFolder`:

* ``csv``: ``runs/<experiment>__<label>.csv``, one table per run, each column headed with its
  unit (``x [m]``);
* ``mat``: every run of every experiment as MATLAB structs, each with its ``units`` and
  ``metric_units`` (``reproduction.mat`` for
  ``reproduce``, ``<scenario>.mat`` for ``simulate``: :class:`DataNames`);
* ``json``: each run's metrics, status and final state (``metrics.json``, or
  ``<scenario>_metrics.json``);
* ``png``: the experiment's comparison figure (and its ship motion where asked), with ``plot``.

A new format is one more :class:`Writer` here. The data files hold the runs at ``rate`` Hz
(:func:`check_rate`); the metrics are always computed from every step.
"""

from __future__ import annotations

import functools
import json
import math
import numbers
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from .._core import InvalidInputError
from ..results import COLUMNS, METRIC_UNITS
from .files import OutputError
from .folder import OutputFolder

if TYPE_CHECKING:
    from ..config import Experiment
    from ..results import SimulationResult

__all__ = [
    "Writer",
    "DataNames",
    "REPRODUCTION",
    "planned_files",
    "WRITERS",
    "OURS",
    "MIN_RATE",
    "check_rate",
    "output_names",
    "output_folder",
    "write_outputs",
    "run_record",
]

UNITS = dict(COLUMNS)
"""Each data column's unit, for the CSV headers (``x [m]``) and the MATLAB file's ``units``."""

MIN_RATE = 1e-3
"""The lowest sample rate of the data files, Hz (one sample per 1000 s); 0 means every step."""


class WrittenExperiment(Protocol):
    """What the writers take of an experiment's results (``reproduce.ExperimentResult``)."""

    experiment: Experiment
    results: list[SimulationResult]
    seconds: float
    metrics: list[dict[str, float]]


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


def run_record(r: SimulationResult, metrics: dict[str, Any]) -> dict[str, Any]:
    """What metrics.json holds of a run: its metrics (NaN as None), its status, the time and
    state it reached as numbers, and why it stopped in words (for a reader: the numbers are
    what a comparison reads, the words carry them only as text)."""
    record: dict[str, Any] = _json_safe(
        {
            "metrics": metrics,
            "complete": r.complete,
            "finished": r.finished,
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


def _ship_figure(e: Experiment) -> str:
    """The name of the experiment's ship-motion figure, or "" if it draws none."""
    return e.ship_figure if e.ship_figure and e.runs and e.runs[0][1].ship is not None else ""


def _sampled(r: SimulationResult, rate: float) -> tuple[list[str], np.ndarray]:
    """A run's columns at ``rate`` Hz (every step if 0 or if the run's own rate is lower)."""
    names, data = r.columns()
    # Rows are record_every steps apart (every step for the runs simulate and reproduce make).
    spacing = r.scenario.dt * max(r.scenario.record_every, 1)
    stride = 1.0 / (rate * spacing) if rate > 0 else 1.0
    every = int(min(max(1.0, round(stride)), max(len(data), 1)))
    return names, data[::every]


def _runs(er: WrittenExperiment) -> Any:
    """(label, result, metrics) of each run of an experiment, in the file's order."""
    return zip((label for label, _ in er.experiment.runs), er.results, er.metrics, strict=False)


Claim = tuple[str, str, str]
"""A file a writer will write (relative to the output folder), what it holds (for messages), and
whose it is (the experiment's name: a later run of another experiment leaves it alone)."""


@dataclass(frozen=True)
class DataNames:
    """The names of the files that gather every run: the MATLAB file and the metrics."""

    mat: str = "reproduction.mat"
    metrics: str = "metrics.json"

    @classmethod
    def of(cls, name: str) -> DataNames:
        """The data files of one scenario, named after it (``simulate``)."""
        return cls(f"{name}.mat", f"{name}_metrics.json")


REPRODUCTION = DataNames()
"""``reproduce``'s data files: ``reproduction.mat`` and ``metrics.json``."""


@dataclass(frozen=True)
class Writer:
    """One output format: the pattern of the names it writes, the files it will write for some
    experiments, and how it writes them."""

    name: str
    pattern: str
    files: Callable[[Sequence[Experiment], bool, DataNames], list[Claim]]
    write: Callable[[Sequence[WrittenExperiment], OutputFolder, float, bool, DataNames], None]


def _owner(experiments: Sequence[Experiment]) -> str:
    """Whose a file gathering these experiments is."""
    return "+".join(e.name for e in experiments)


def _mat_files(experiments: Sequence[Experiment], plot: bool, names: DataNames) -> list[Claim]:
    fields: dict[str, str] = {}
    for e in experiments:
        where = e.source or e.name
        name = _safe(e.name)
        if name in fields:
            raise OutputError(
                f"the experiments {fields[name]} and {where} would share the MATLAB field "
                f"{name!r} of {names.mat}: rename one of the files"
            )
        fields[name] = where
    return [(names.mat, "the MATLAB file", _owner(experiments))]


def _write_mat(
    results: Sequence[WrittenExperiment], folder: OutputFolder, rate: float, plot: bool, names: DataNames
) -> None:
    from scipy.io import savemat

    mat: dict[str, Any] = {}
    for er in results:
        runs: dict[str, Any] = {}
        for label, r, m in _runs(er):
            columns, data = _sampled(r, rate)
            runs[_safe(label)] = {
                "label": label,
                **{n: data[:, i] for i, n in enumerate(columns)},
                "units": {n: UNITS[n] for n in columns},
                "metric_units": dict(METRIC_UNITS),
                "complete": r.complete,
                "stop_reason": r.stop_reason,
                "metrics": {k: (np.nan if v is None else v) for k, v in m.items()},
            }
        mat[_safe(er.experiment.name)] = {"title": er.experiment.title, **runs}
    folder.write(names.mat, lambda f: savemat(f, mat, long_field_names=True))


def _metrics_files(experiments: Sequence[Experiment], plot: bool, names: DataNames) -> list[Claim]:
    return [(names.metrics, "the metrics", _owner(experiments))]


def _write_json(
    results: Sequence[WrittenExperiment], folder: OutputFolder, rate: float, plot: bool, names: DataNames
) -> None:
    summary = {
        er.experiment.name: {
            "title": er.experiment.title,
            "source": er.experiment.source,
            "seconds": er.seconds,
            "runs": {label: run_record(r, m) for label, r, m in _runs(er)},
            "paper": er.experiment.paper_table,
        }
        for er in results
    }
    text = json.dumps(_json_safe(summary), indent=2)
    folder.write(names.metrics, lambda f: f.write(text.encode("utf-8")))


def _csv_files(experiments: Sequence[Experiment], plot: bool, names: DataNames) -> list[Claim]:
    return [
        (_csv_name(e, label), f"the run {label!r} of {e.source or e.name}", e.name)
        for e in experiments
        for label, _ in e.runs
    ]


def _write_csv(
    results: Sequence[WrittenExperiment], folder: OutputFolder, rate: float, plot: bool, names: DataNames
) -> None:
    for er in results:
        for label, r, _ in _runs(er):
            columns, data = _sampled(r, rate)

            header = ",".join(f"{name} [{UNITS[name]}]" for name in columns)

            def write(f: Any, data: np.ndarray = data, header: str = header) -> None:
                np.savetxt(f, data, delimiter=",", header=header, comments="", fmt="%.9g")

            folder.write(_csv_name(er.experiment, label), write)


def _png_files(experiments: Sequence[Experiment], plot: bool, names: DataNames) -> list[Claim]:
    if not plot:
        return []
    out = []
    for e in experiments:
        where = e.source or e.name
        out.append((f"{e.figure}.png", f"the figure of {where}", e.name))
        if _lands(e):
            out.append((f"{e.figure}_landing.png", f"the landing figure of {where}", e.name))
        if _ship_figure(e):
            out.append((f"{_ship_figure(e)}.png", f"the ship figure of {where}", e.name))
    return out


def _lands(e: Experiment) -> bool:
    """Whether the experiment's runs land a container on a second vessel (a landing figure)."""
    return any(s.transfer is not None for _, s in e.runs)


def _write_png(
    results: Sequence[WrittenExperiment], folder: OutputFolder, rate: float, plot: bool, names: DataNames
) -> None:
    if not plot:
        return
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ..forces import impacts
    from ..viz.plotting import plot_comparison, plot_landing, plot_ship_motion

    for er in results:
        e = er.experiment
        # The reference of the run that went furthest: one that diverged early stops its own.
        longest = max(er.results, key=lambda r: len(r.t))
        first = e.runs[0][1]
        marks = [(p.time, "impact") for p in impacts(first.payload_force)]
        marks += [
            (r.landing.touchdown.time, "touchdown")
            for r in er.results
            if r.landing is not None and r.landing.touchdown is not None
        ]
        fig = plot_comparison(
            er.results,
            [label for label, _ in e.runs],
            title=e.title,
            reference=longest.reference,
            marks=marks,
        )
        try:
            folder.write(f"{e.figure}.png", functools.partial(fig.savefig, format="png", dpi=90))
        finally:
            plt.close(fig)
        if _lands(e):
            from ..transfer import deck_clearance

            labels = [label for label, _ in e.runs]
            fig = plot_landing(er.results, labels, [deck_clearance(r) for r in er.results], title=e.title)
            try:
                folder.write(f"{e.figure}_landing.png", functools.partial(fig.savefig, format="png", dpi=90))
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


WRITERS: tuple[Writer, ...] = (
    Writer("csv", r"runs/[^/]+\.csv", _csv_files, _write_csv),
    Writer("mat", r"[^/]+\.mat", _mat_files, _write_mat),
    Writer("json", r"[^/]*metrics\.json", _metrics_files, _write_json),
    Writer("png", r"[^/]+\.png", _png_files, _write_png),
)
"""Every output format, in the order its files are written."""

OURS = re.compile("|".join(f"({w.pattern})" for w in WRITERS))
"""The names the writers write: what an output folder's manifest may list as ours."""


def planned_files(
    experiments: Sequence[Experiment], plot: bool = True, names: DataNames = REPRODUCTION
) -> list[Claim]:
    """Every file :func:`write_outputs` will write (relative to the output folder), what it
    holds and whose it is.

    Raises
    ------
    OutputError
        If two runs, experiments or figures would share a file (or a MATLAB field): labels
        are cleaned to letters, digits and '_' for the file names, and letter case does not
        tell files apart on every file system, so "TP-SMC", "TP_SMC" and "tp smc" collide.
    """
    taken: dict[str, str] = {}
    claims: list[Claim] = []
    for w in WRITERS:
        for name, what, owner in w.files(experiments, plot, names):
            key = name.casefold()
            if key in taken:
                raise OutputError(
                    f"{taken[key]} and {what} would both be written to {name} (labels and names are cleaned to "
                    "letters, digits and '_' for file names, and letter case does not tell files apart on every "
                    "file system): rename one of them"
                )
            taken[key] = what
            claims.append((name, what, owner))
    return claims


def output_names(
    experiments: Sequence[Experiment], plot: bool = True, names: DataNames = REPRODUCTION
) -> list[str]:
    """The names of :func:`planned_files`."""
    return [name for name, _, _ in planned_files(experiments, plot, names)]


def output_folder(
    root: str | Path,
    experiments: Sequence[Experiment],
    plot: bool = True,
    overwrite: bool = False,
    names: DataNames = REPRODUCTION,
    clean: bool = True,
) -> OutputFolder:
    """The output folder for these experiments' files, checked before anything runs. With
    ``clean`` every file an earlier run wrote there and this one does not is removed; without,
    only those of the same experiments (a second scenario keeps the first one's files)."""
    claims = planned_files(experiments, plot, names)
    return OutputFolder(
        root,
        [name for name, _, _ in claims],
        overwrite,
        pattern=OURS,
        owners={name: owner for name, _, owner in claims},
        clean=clean,
    )


def write_outputs(
    results: Sequence[WrittenExperiment],
    out: Path | OutputFolder,
    plot: bool = True,
    rate: float = 100.0,
    overwrite: bool = False,
    names: DataNames = REPRODUCTION,
    clean: bool = True,
) -> list[Path]:
    """Writes every format of :data:`WRITERS`: a CSV per run, one MATLAB file with every run,
    the metrics as JSON and (with ``plot``) a PNG per experiment (and its ship motion where
    asked). Returns the paths.

    ``out`` is an :class:`OutputFolder` prepared before the runs (what the command line does,
    :func:`output_folder`, with the same ``names``), or a folder, checked now by the same
    rules (``overwrite`` and ``clean`` as there).

    The data files hold the runs at ``rate`` Hz (every integrator step if 0 or if the run's
    own rate is lower; see :func:`check_rate`). At the default 100 Hz, which resolves the sway
    (periods of seconds) and the controllers' transients, the paper's 18 runs take 15 MB; at
    every step of 1 kHz they would take 150 MB and ten times as long to write. The metrics are
    always computed from every step."""
    rate = check_rate(rate)
    folder = (
        out
        if isinstance(out, OutputFolder)
        else output_folder(out, [er.experiment for er in results], plot, overwrite, names, clean)
    )
    for w in WRITERS:
        w.write(results, folder, rate, plot, names)
    folder.finish()
    return list(folder.written)
