"""A campaign file and the runs it stands for: :class:`Campaign`, :func:`load_campaign`.

A campaign file is a scenario file (``docs/scenarios.md``: the plant, the move, the ship, the
forces and the ``[[run]]`` controllers) with a ``[campaign]`` table that says what to vary::

    [campaign]
    seed = 7              # the campaign seed: every sea seed and random design is drawn from it
    repetitions = 20      # sea realizations per cell
    limits = { residual_longitudinal_sway = 0.02, rmse_after_arrival_x = 0.1 }

    [campaign.grid]       # a full factorial design, in the order given
    "ship.hs" = [0.5, 1.0, 1.5, 2.0]
    "ship.tp" = [6.0, 8.0, 10.0]

    [campaign.random]     # and/or a space-filling design over ranges (scipy.stats.qmc)
    method = "sobol"      # or "lhs"
    samples = 16
    axes = { "plant.payload_mass" = { low = 10000.0, high = 30000.0 } }

An axis is a path into the scenario document: ``table.key`` (``ship.hs``, ``plant.payload_mass``,
``move.duration``), ``table.key[i]`` for one element of a list (``move.target[2]``, the rope
length at the target), or ``controller.key`` / ``controller.model.key``, which set the key of every
``[[run]]`` whose controller has it (a gain; ``model``, the plant TP-SMC and ASMC believe in: the
mismatch); the others keep theirs (TP-PD has no model). The ``[[run]]`` entries are the
controller axis.

The runs: every cell (a point of the grid, times a point of the random design) is run
``repetitions`` times with each ``[[run]]``. Run ``id`` = ``(repetition * cells + cell) *
len(runs) + run index``: a repetition of every cell comes before the next, so that a campaign
given more repetitions keeps the ids (and so the stored runs) of the ones it had. Sea seeds (``ship.seed``, and each wind force's ``seed``) come from
``numpy.random.SeedSequence(campaign seed, spawn_key=(sea, repetition))`` where ``sea`` numbers
the cells by everything but the controller (``[[run]]`` and ``controller.*`` axes): every
controller meets the same seas (``paired = true``, the default). With ``paired = false`` every
run draws its own sea (``spawn_key = (id,)``). Any run can therefore be rebuilt alone from the
file and its id (:meth:`Campaign.scenario`).
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import re
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from .. import portable
from ..config import CONTROLLER_KEYS, TAKES_MODEL, ScenarioError, file_path, load_document, read_toml
from ..config.schema import Check, Invalid, Reader, boolean, integer, number
from ..landing import LANDING_METRICS
from ..results import METRICS
from ..scenario import Scenario

__all__ = [
    "Campaign",
    "CampaignError",
    "load_campaign",
    "campaign_from_document",
    "METRICS",
    "RANDOM_METHODS",
    "Axis",
]

CampaignError = ScenarioError
"""A campaign file with problems (one per line, each naming the file, the key and the value)."""

RANDOM_METHODS = ("sobol", "lhs")
DISTRIBUTIONS = ("uniform", "log-uniform")
MAX_RUNS = 10_000_000
"""The most runs a campaign may have (at 40 ms a run, five days of one core)."""
# Axes a campaign may not vary: it draws the seeds itself, and a kind changes which keys exist.
FORBIDDEN_AXES = {
    "ship.seed": "the campaign draws sea seeds from campaign.seed (use repetitions)",
    "ship.kind": "the ship's kind decides which keys exist: make one campaign per kind",
}
AXIS_ROOTS = (
    "plant",
    "move",
    "ship",
    "payload_force",
    "controller",
    "hardware",
    "duration",
    "dt",
    "control_period",
    "control_mode",
    "motion_reference_unit",
    "initial_sway",
    "transfer",
)
"""Where an axis may point: a scenario table, a controller key, or a run setting."""
_SEGMENT = re.compile(r"([A-Za-z_][A-Za-z0-9_-]*)(?:\[(\d+)\])?")


@dataclass(frozen=True)
class Axis:
    """One varied key: its path, its values (a grid axis) or its range (a random axis), and
    whether it belongs to the controller (``controller.*``) rather than to the situation."""

    key: str
    values: tuple[Any, ...] = ()
    low: float = math.nan
    high: float = math.nan
    distribution: str = "uniform"

    @property
    def controller(self) -> bool:
        return self.key.startswith("controller.")

    @property
    def random(self) -> bool:
        return not self.values


@dataclass(frozen=True)
class Campaign:
    """A loaded, validated campaign: the base scenario document, its axes, and the runs."""

    source: str
    folder: Path
    document: dict[str, Any]
    identity: str
    seed: int
    repetitions: int
    paired: bool
    grid: tuple[Axis, ...]
    random_axes: tuple[Axis, ...]
    method: str
    samples: int
    labels: tuple[str, ...]
    limits: dict[str, float]
    acceptable_probability: float
    scatter: Path | None
    chunk_size: int
    title: str

    @property
    def metric_names(self) -> tuple[str, ...]:
        """The metrics each run's row holds: the core's, and a landing's with a [transfer]."""
        return METRICS + (LANDING_METRICS if "transfer" in self.document else ())

    @property
    def axes(self) -> tuple[Axis, ...]:
        return self.grid + self.random_axes

    @property
    def cells(self) -> int:
        """Grid points times random points."""
        return math.prod(len(a.values) for a in self.grid) * max(self.samples, 1)

    @property
    def runs(self) -> int:
        return self.cells * self.repetitions * len(self.labels)

    @cached_property
    def random_points(self) -> np.ndarray:
        """The random design, (samples, len(random_axes)), in the axes' units."""
        if not self.random_axes:
            return np.zeros((0, 0))
        from scipy.stats import qmc

        d = len(self.random_axes)
        rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(2**31,)))
        engine = qmc.Sobol(d, rng=rng) if self.method == "sobol" else qmc.LatinHypercube(d, rng=rng)
        unit = engine.random(self.samples)
        out: np.ndarray = np.empty_like(unit)
        for j, a in enumerate(self.random_axes):
            if a.distribution == "log-uniform":
                # offshore_crane.portable: a design's values decide its runs, on any CPU.
                low, high = portable.log(a.low), portable.log(a.high)
                out[:, j] = portable.exp(low + unit[:, j] * (high - low))
            else:
                out[:, j] = a.low + unit[:, j] * (a.high - a.low)
        return out

    def _split(self, run_id: int) -> tuple[int, int, int]:
        """The run's cell, repetition and [[run]] index (repetition-major: module docstring)."""
        sea_run, label = divmod(run_id, len(self.labels))
        repetition, cell = divmod(sea_run, self.cells)
        return cell, repetition, label

    def _cell(self, cell: int) -> tuple[tuple[int, ...], int]:
        """The grid indices and the random point of a cell."""
        samples = max(self.samples, 1)
        grid_index, point = divmod(cell, samples)
        shape = tuple(len(a.values) for a in self.grid)
        return (tuple(int(i) for i in np.unravel_index(grid_index, shape)) if shape else ()), point

    def sea_index(self, cell: int) -> int:
        """The cell's number counted over the situation's axes only (not the controller's)."""
        index, point = self._cell(cell)
        n = 0
        for a, i in zip(self.grid, index, strict=True):
            if not a.controller:
                n = n * len(a.values) + i
        if any(not a.controller for a in self.random_axes):
            n = n * self.samples + point
        return n

    def seeds(self, run_id: int) -> tuple[int, int]:
        """The run's sea seed and force seed."""
        cell, repetition, _ = self._split(run_id)
        key = (self.sea_index(cell), repetition) if self.paired else (run_id,)
        ship, force = np.random.SeedSequence(self.seed, spawn_key=key).generate_state(2)
        return int(ship), int(force)

    def assignments(self, run_id: int) -> dict[str, Any]:
        """The axis values of a run, by key."""
        cell, _, _ = self._split(run_id)
        index, point = self._cell(cell)
        out: dict[str, Any] = {a.key: a.values[i] for a, i in zip(self.grid, index, strict=True)}
        for j, a in enumerate(self.random_axes):
            out[a.key] = float(self.random_points[point, j])
        return out

    def row(self, run_id: int) -> dict[str, Any]:
        """What identifies a run in the results: its id, cell, repetition, label, seed and axes."""
        self._check_id(run_id)
        cell, repetition, label = self._split(run_id)
        return {
            "run_id": run_id,
            "cell": cell,
            "sea": self.sea_index(cell),
            "repetition": repetition,
            "label": self.labels[label],
            "seed": self.seeds(run_id)[0],
            **self.assignments(run_id),
        }

    def _check_id(self, run_id: Any) -> None:
        if (
            isinstance(run_id, bool)
            or not isinstance(run_id, (int, np.integer))
            or not 0 <= run_id < self.runs
        ):
            raise CampaignError(
                self.source, [f"run id {run_id!r} is not allowed: the campaign has runs 0 to {self.runs - 1}"]
            )

    def document_for(self, run_id: int) -> dict[str, Any]:
        """The scenario document of a run's cell and repetition (with every [[run]])."""
        doc = copy.deepcopy(self.document)
        for key, value in self.assignments(run_id).items():
            _assign(doc, key, value)
        ship_seed, force_seed = self.seeds(run_id)
        if _has_waves(doc):
            doc["ship"]["seed"] = ship_seed
        for i, force in enumerate(doc.get("payload_force", []) or []):
            if isinstance(force, dict) and force.get("kind") == "wind":
                force["seed"] = (force_seed + i) % 2**32
        return doc

    def scenarios(self, run_ids: Sequence[int], record_every: int = 0) -> list[Scenario]:
        """The runs' scenarios, built from the file: those of one cell and repetition share one
        load (and so one sea)."""
        out: list[Scenario] = []
        loaded: dict[int, Any] = {}
        for run_id in run_ids:
            self._check_id(run_id)
            first = run_id - run_id % len(self.labels)
            if first not in loaded:
                loaded.clear()
                where = f"{self.source} (run {run_id}: {_describe(self.assignments(run_id))})"
                doc = self.document_for(run_id)
                if len(run_ids) == 1:
                    # One run alone: load only its [[run]], so that a problem is its own (and
                    # none of the paper's values, which name the others).
                    doc["run"] = [doc["run"][run_id % len(self.labels)]]
                    doc.pop("paper", None)
                    first = -1 - run_id
                loaded[first] = load_document(doc, where, self.folder, Path(self.source).stem)
            index = 0 if first < 0 else run_id % len(self.labels)
            scenario = loaded[first].runs[index][1]
            out.append(
                scenario.replace(
                    record_every=record_every, name=f"{self.labels[run_id % len(self.labels)]} #{run_id}"
                )
            )
        return out

    def scenario(self, run_id: int, record_every: int = 1) -> Scenario:
        """One run's scenario, alone (``--run ID``): the same numbers as inside the campaign."""
        return self.scenarios([run_id], record_every)[0]


def _describe(values: dict[str, Any]) -> str:
    return ", ".join(f"{k} = {v!r}" for k, v in values.items()) or "the base scenario"


def _has_waves(doc: dict[str, Any]) -> bool:
    ship = doc.get("ship")
    return isinstance(ship, dict) and ship.get("kind") in ("sea-state", "jonswap")


def _has_wind(doc: dict[str, Any]) -> bool:
    forces = doc.get("payload_force")
    return isinstance(forces, list) and any(isinstance(f, dict) and f.get("kind") == "wind" for f in forces)


def _parse_path(key: str) -> list[tuple[str, int | None]] | None:
    parts = []
    for segment in key.split("."):
        m = _SEGMENT.fullmatch(segment)
        if not m:
            return None
        parts.append((m.group(1), None if m.group(2) is None else int(m.group(2))))
    return parts


def _assign(doc: dict[str, Any], key: str, value: Any) -> None:
    """Sets one axis's value in a scenario document; ``controller.*`` in every [[run]]."""
    path = _parse_path(key)
    assert path is not None  # checked when the campaign was loaded
    if path[0][0] == "controller":
        for run in doc.get("run", []):
            if _accepts(run, path[1][0]):
                _set(run, path, value)
    else:
        _set(doc, path, value)


def _accepts(run: Any, key: str) -> bool:
    """Whether a [[run]]'s controller has a key (a gain, or ``model`` for TP-SMC and ASMC)."""
    controller = run.get("controller") if isinstance(run, dict) else None
    kind: Any = controller.get("kind") if isinstance(controller, dict) else None  # a file's value
    return key in CONTROLLER_KEYS.get(kind, {}) or (key == "model" and kind in TAKES_MODEL)


def _set(table: dict[str, Any], path: list[tuple[str, int | None]], value: Any) -> None:
    node: Any = table  # a table, or a list of them ([[run]])
    for name, index in path[:-1]:
        node = node.setdefault(name, {})
        if index is not None:
            node = node[index]
    name, index = path[-1]
    if index is None:
        node[name] = value
    else:
        node[name][index] = value


def _axis_values(p: Reader, key: str, values: Any) -> tuple[Any, ...]:
    where = f"campaign.grid.{key!r}"
    if isinstance(values, dict):
        p.add(
            f'{where} = {values!r}: must be a list; write a dotted path in quotes, e.g. "{key}.{next(iter(values), "key")}" = [...]'
        )
        return ()
    if not isinstance(values, list) or not values:
        p.add(f"{where} = {values!r}: must be a non-empty list of values")
        return ()
    if not all(isinstance(v, (bool, int, float, str)) for v in values):
        p.add(
            f"{where} = {values!r}: each value must be a number, a string or a boolean (use key[i] for one element of a list)"
        )
        return ()
    if len(
        {float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else repr(v) for v in values}
    ) != len(values):
        p.add(f"{where} = {values!r}: the values must differ")
        return ()
    if (
        len({"text" if isinstance(v, str) else "bool" if isinstance(v, bool) else "number" for v in values})
        > 1
    ):
        p.add(f"{where} = {values!r}: the values must all be numbers, all strings or all booleans")
        return ()
    if any(isinstance(v, float) and not math.isfinite(v) for v in values):
        p.add(f"{where} = {values!r}: the values must be finite")
        return ()
    return tuple(values)


def _check_key(p: Reader, where: str, key: Any, document: dict[str, Any]) -> bool:
    if not isinstance(key, str) or _parse_path(key) is None:
        p.add(f"{where} key {key!r}: must be a path such as 'ship.hs', 'move.target[2]' or 'controller.k1'")
        return False
    if key in FORBIDDEN_AXES:
        p.add(f"{where} key {key!r} cannot be varied: {FORBIDDEN_AXES[key]}")
        return False
    path = _parse_path(key)
    assert path is not None
    if path[0][0] not in AXIS_ROOTS:
        p.add(
            f"{where} key {key!r}: an axis starts with one of {', '.join(AXIS_ROOTS)} (the controllers are the "
            "[[run]] entries; their gains are controller.* axes)"
        )
        return False
    runs = (
        [r for r in document.get("run", []) if isinstance(r, dict)]
        if isinstance(document.get("run"), list)
        else []
    )
    if path[0][0] != "controller":
        # A [[run]] that sets the key itself would silently keep its own value.
        for i, run in enumerate(runs):
            if _lookup(run, path) is not _MISSING:
                p.add(
                    f"{where} key {key!r}: run[{i}] ({run.get('label', '?')!r}) sets {key} itself, so the axis would "
                    "not reach it; remove it from the [[run]] or make the run a campaign of its own"
                )
                return False
    if path[0][0] == "controller":
        if len(path) < 2:
            p.add(
                f"{where} key {key!r}: name the controller's key, e.g. 'controller.k1' or 'controller.model.payload_mass'"
            )
            return False
        runs = [r for r in runs if _accepts(r, path[1][0])]
        if not runs:
            p.add(
                f"{where} key {key!r}: no [[run]]'s controller has the key {path[1][0]!r} (docs/scenarios.md lists each kind's)"
            )
            return False
    tables = [document] if path[0][0] != "controller" else runs
    for table in tables:
        for depth, (name, index) in enumerate(path):
            if not isinstance(table, dict):
                break
            item = table.get(name)
            inner = depth < len(path) - 1
            if inner and index is None and item is not None and not isinstance(item, dict):
                p.add(
                    f"{where} key {key!r}: {name} is a value ({item!r}), not a table, in the base scenario, so nothing "
                    "inside it can be set"
                )
                return False
            if index is not None:
                if not isinstance(item, list):
                    p.add(
                        f"{where} key {key!r}: {name} is not a list in the base scenario, so {name}[{index}] cannot be set"
                    )
                    return False
                if index >= len(item):
                    p.add(
                        f"{where} key {key!r}: {name} has {len(item)} elements in the base scenario, so {name}[{index}] does not exist"
                    )
                    return False
                item = item[index]
                if inner and not isinstance(item, dict):
                    p.add(
                        f"{where} key {key!r}: {name}[{index}] is a value ({item!r}), not a table, so nothing inside it can be set"
                    )
                    return False
            table = item if isinstance(item, dict) else {}
    return True


_MISSING = object()


def _lookup(table: Any, path: list[tuple[str, int | None]]) -> Any:
    """The value at a path in a document (or _MISSING)."""
    for name, index in path:
        if not isinstance(table, dict) or name not in table:
            return _MISSING
        table = table[name]
        if index is not None:
            if not isinstance(table, list) or index >= len(table):
                return _MISSING
            table = table[index]
    return table


def _random_axes(p: Reader, table: Any, document: dict[str, Any]) -> tuple[tuple[Axis, ...], str, int]:
    if table is None:
        return (), "sobol", 0
    if not isinstance(table, dict):
        p.add("[campaign.random] must be a table")
        return (), "sobol", 0
    for key in table:
        if key not in ("method", "samples", "axes"):
            p.add(f"unknown key 'campaign.random.{key}'; allowed here: axes, method, samples")
    method = table.get("method", "sobol")
    if method not in RANDOM_METHODS:
        p.add(f"campaign.random.method = {method!r}: must be one of {', '.join(map(repr, RANDOM_METHODS))}")
        method = "lhs"  # checked on as the design that takes any count (no second, spurious problem)
    samples = table.get("samples")
    if isinstance(samples, bool) or not isinstance(samples, int) or not 1 <= samples <= MAX_RUNS:
        p.add(f"campaign.random.samples = {samples!r}: must be an integer from 1 to {MAX_RUNS}")
        samples = 1
    if method == "sobol" and samples & (samples - 1):
        p.add(
            f"campaign.random.samples = {samples}: a Sobol design needs a power of 2 (its balance holds only then: "
            'e.g. 16, 32, 64); use method = "lhs" for other counts'
        )
    axes_table = table.get("axes")
    if not isinstance(axes_table, dict) or not axes_table:
        p.add(
            f'campaign.random.axes = {axes_table!r}: must be a table of ranges, e.g. axes = {{ "ship.hs" = {{ low = 1.0, high = 3.0 }} }}'
        )
        return (), method, samples
    axes = []
    for key, spec in axes_table.items():
        where = f"campaign.random.axes.{key!r}"
        if not _check_key(p, "campaign.random.axes", key, document):
            continue
        if (
            not isinstance(spec, dict)
            or set(spec) - {"low", "high", "distribution"}
            or not {"low", "high"} <= set(spec)
        ):
            p.add(
                f"{where} = {spec!r}: must be a table {{ low = ..., high = ... }} with an optional distribution"
            )
            continue
        low, high, dist = spec["low"], spec["high"], spec.get("distribution", "uniform")
        if (
            any(
                isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)
                for v in (low, high)
            )
            or not low < high
        ):
            p.add(f"{where}: low = {low!r}, high = {high!r}: must be finite numbers with low < high")
            continue
        if dist not in DISTRIBUTIONS:
            p.add(f"{where}.distribution = {dist!r}: must be one of {', '.join(map(repr, DISTRIBUTIONS))}")
            continue
        if dist == "log-uniform" and low <= 0:
            p.add(f"{where}: low = {low!r}: a log-uniform range needs low > 0")
            continue
        axes.append(Axis(key, low=float(low), high=float(high), distribution=dist))
    return tuple(axes), method, samples


def _try(p: Reader, where: str, doc: dict[str, Any], folder: Path, name: str, axis: bool = True) -> None:
    """Loads a document and adds its problems, prefixed by what was being tried. For an axis's
    value (``axis``), an unknown key's list of the keys allowed leaves out those an axis may
    not vary; the base scenario's lists every key."""
    unlisted = frozenset(FORBIDDEN_AXES) if axis else frozenset()
    try:
        load_document(doc, where, folder, name, unlisted=unlisted)
    except ScenarioError as e:
        p.problems.extend(f"{where}: {problem}" for problem in e.problems)


SHIPPED_DIR = Path(__file__).resolve().parent.parent / "campaigns"
"""Where the shipped campaign files live (``table3_sea_state_3.toml``: Table 3 over many seas)."""


def _probability(v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 <= v < 1:
        raise Invalid("must be a number from 0 to below 1")
    return float(v)


CAMPAIGN_SCHEMA: dict[str, Check | None] = {
    "seed": integer(0, 2**63 - 1),
    "repetitions": integer(1, MAX_RUNS),
    "paired": boolean,
    "chunk_size": integer(0, 100_000),
    "grid": None,  # axes: read by _check_key and _axis_values
    "random": None,  # read by _random_axes
    "limits": None,  # read by _limits
    "acceptable_probability": _probability,
    "scatter": None,  # a file, read below
    "scenario": None,  # a file, read below
}
"""The ``[campaign]`` table's keys and the checks of its plain values (docs/campaigns.md)."""

CAMPAIGN_DEFAULTS: dict[str, Any] = {
    "seed": 0,
    "repetitions": 1,
    "paired": True,
    "chunk_size": 0,
    "acceptable_probability": 0.1,
}


def load_campaign(path: str | Path, repetitions: int | None = None) -> Campaign:
    """Reads and validates a campaign file: the base scenario, every grid value and both ends of
    every random range are loaded as scenarios, so that a value that cannot run is reported
    before anything runs.

    ``repetitions`` replaces the file's (``reproduce --seeds N``). It is not part of the
    campaign's identity: a store made with fewer repetitions is resumed with more, keeping the
    runs it holds (run ids are repetition-major).

    Raises
    ------
    CampaignError
        With every problem, one per line, each naming the file, the key and the value.
    """
    path = Path(path)
    return campaign_from_document(read_toml(path, "campaign"), path, repetitions)


def campaign_from_document(
    data: dict[str, Any], path: str | Path, repetitions: int | None = None
) -> Campaign:
    """A campaign from a campaign file's contents (``data``, as ``tomllib`` reads it), validated
    as :func:`load_campaign` validates a file; ``path`` is the name its problems are reported
    under, and its folder the one relative file names are read from. For programs that build
    campaigns (``offshore-crane leaderboard``); ``data`` is not changed."""
    path = Path(path)
    source = str(path)
    data = copy.deepcopy(data)
    p = Reader(source)
    table = data.pop("campaign", None)
    if not isinstance(table, dict):
        raise CampaignError(
            source, ["a campaign file needs a [campaign] table (seed, repetitions, grid, random)"]
        )
    folder = path.parent
    if "scenario" in table:
        # The base scenario in a file of its own (relative to the campaign file).
        name = table["scenario"]
        if data:
            p.add(
                f"campaign.scenario = {name!r}: the file also has scenario keys ({', '.join(sorted(data))}); "
                "give the base scenario in one place"
            )
        elif not isinstance(name, str):
            p.add(f"campaign.scenario = {name!r}: must be the name of a scenario file")
        else:
            base = file_path(path.parent, name)
            try:
                data = read_toml(base, "scenario")
            except ScenarioError as e:
                p.problems.extend(f"campaign.scenario = {name!r}: {problem}" for problem in e.problems)
            else:
                folder = base.parent
    if repetitions is not None:
        table["repetitions"] = repetitions
    o = {**CAMPAIGN_DEFAULTS, **p.fields("campaign", table, CAMPAIGN_SCHEMA)}
    seed, repetitions, chunk_size, paired = o["seed"], o["repetitions"], o["chunk_size"], o["paired"]
    grid_table = table.get("grid", {})
    grid: list[Axis] = []
    if not isinstance(grid_table, dict):
        p.add("[campaign.grid] must be a table of lists")
        grid_table = {}
    for key, values in grid_table.items():
        if _check_key(p, "campaign.grid", key, data):
            vals = _axis_values(p, key, values)
            if vals:
                grid.append(Axis(key, values=vals))
    random_axes, method, samples = _random_axes(p, table.get("random"), data)
    keys = [a.key for a in grid + list(random_axes)]
    for key in {k for k in keys if keys.count(k) > 1}:
        p.add(f"axis {key!r} is both in campaign.grid and campaign.random.axes: vary it in one")
    limits = _limits(p, table.get("limits", {}))
    for name in [m for m in limits if m in LANDING_METRICS and "transfer" not in data]:
        p.add(f"campaign.limits.{name}: a landing's limit needs a [transfer] section (the landing it judges)")
    acceptable = o["acceptable_probability"]
    scatter = None
    if "scatter" in table:
        name = table["scatter"]
        if not isinstance(name, str):
            p.add(f"campaign.scatter = {name!r}: must be the name of a wave scatter CSV (docs/campaigns.md)")
        else:
            from .limits import EXAMPLE_SCATTER

            scatter = EXAMPLE_SCATTER if name == "example" else file_path(path.parent, name)
            if not scatter.is_file():
                what = "is not a file" if scatter.exists() else "does not exist"
                p.add(f"campaign.scatter = {name!r}: {str(scatter)!r} {what}")
            else:
                from .limits import read_scatter

                try:
                    read_scatter(scatter)
                except ScenarioError as e:
                    p.problems.extend(f"campaign.scatter = {name!r}: {problem}" for problem in e.problems)
            grid_keys = [k for k in grid_table] if isinstance(grid_table, dict) else []
            if not limits or "ship.hs" not in grid_keys or "ship.tp" not in grid_keys:
                p.add(
                    f"campaign.scatter = {name!r}: workability needs limits and campaign.grid axes 'ship.hs' and "
                    "'ship.tp' (the limit diagram it is read against)"
                )
    if repetitions > 1 and not (_has_waves(data) or _has_wind(data)):
        p.add(
            f"campaign.repetitions = {repetitions}: nothing in the scenario is random (no sea state and no wind), "
            "so every repetition would be the same run; use repetitions = 1"
        )
    runs = data.get("run")
    labels = (
        tuple(r.get("label", f"run {i}") for i, r in enumerate(runs))
        if isinstance(runs, list) and all(isinstance(r, dict) for r in runs)
        else ()
    )
    slugs: dict[str, str] = {}
    for label in labels:
        slug = re.sub(r"[^A-Za-z0-9_.-]+", "_", str(label)).strip("_").lower()
        if slug in slugs:
            p.add(
                f"run labels {slugs[slug]!r} and {label!r} name the same output files (letters, digits, '.', '-' "
                "and '_' count, case does not): make them differ"
            )
        slugs.setdefault(slug, str(label))
    if p.problems:
        raise CampaignError(source, p.problems)
    # The base scenario, then each grid value and each end of each range, alone.
    _try(p, f"the base scenario of {source}", data, folder, path.stem, axis=False)
    if p.problems:
        raise CampaignError(source, p.problems)
    for a in grid:
        for i, v in enumerate(a.values):
            doc = copy.deepcopy(data)
            _assign(doc, a.key, v)
            _try(p, f"campaign.grid.{a.key!r}[{i}] = {v!r}", doc, folder, path.stem)
    for a in random_axes:
        for end, v in (("low", a.low), ("high", a.high)):
            doc = copy.deepcopy(data)
            _assign(doc, a.key, v)
            _try(p, f"campaign.random.axes.{a.key!r}.{end} = {v!r}", doc, folder, path.stem)
    identity = _identity(
        data,
        folder,
        seed=seed,
        paired=paired,
        grid=[(a.key, a.values) for a in grid],
        method=method,
        samples=samples,
        random=[(a.key, a.low, a.high, a.distribution) for a in random_axes],
    )
    campaign = Campaign(
        source=source,
        folder=folder,
        document=data,
        identity=identity,
        seed=seed,
        repetitions=repetitions,
        paired=paired,
        grid=tuple(grid),
        random_axes=random_axes,
        method=method,
        samples=samples if random_axes else 0,
        labels=labels,
        limits=limits,
        acceptable_probability=float(acceptable),
        scatter=scatter,
        chunk_size=chunk_size,
        title=data.get("title", path.stem) if isinstance(data.get("title"), str) else path.stem,
    )
    if campaign.runs > MAX_RUNS:
        p.add(f"the campaign has {campaign.runs} runs (cells x repetitions x [[run]]s): at most {MAX_RUNS}")
    if p.problems:
        raise CampaignError(source, p.problems)
    first = campaign.scenario(0, record_every=0)
    ends, arrival = first.t0 + first.duration, float(first.planned.end_time)
    if ends < arrival:
        warnings.warn(
            f"{source}: the runs end at {ends:g} s, before the planned arrival at {arrival:.3g} s: every metric after "
            "arrival (residual sway, RMSE after arrival, settling time) will be NaN; make the duration longer",
            UserWarning,
            stacklevel=2,
        )
    return campaign


def _identity(document: dict[str, Any], folder: Path, **design: Any) -> str:
    """The SHA-256 of what decides a campaign's runs: the base scenario, the seed, the pairing,
    the axes, and the bytes of the files the scenario reads (a measured record, an RAO table).
    What only decides the analysis (limits, the acceptable probability, the scatter diagram) and
    the chunk size (the store keeps its own) are not in it: changing them and resuming redoes
    the report without rerunning anything. Nor is the number of repetitions, which decides how
    many runs there are, not what any run is: run ``id`` is the same run with 10 repetitions or
    50 (the store checks the number on its own)."""
    h = hashlib.sha256(json.dumps({"scenario": document, **design}, sort_keys=True, default=repr).encode())
    ship = document.get("ship")
    for key in ("file", "rao_file"):
        name = ship.get(key) if isinstance(ship, dict) else None
        if isinstance(name, str) and (folder / name).is_file():
            h.update(b"\0" + (folder / name).read_bytes())
    return h.hexdigest()


def _limits(p: Reader, table: Any) -> dict[str, float]:
    if not isinstance(table, dict):
        p.add(f"campaign.limits = {table!r}: must be a table of metric = limit")
        return {}
    # Touchdown speed and offset are limits too (a landing campaign); a deck velocity is signed.
    return p.fields("campaign.limits", table, dict.fromkeys(METRICS + LANDING_METRICS, number(0)))
