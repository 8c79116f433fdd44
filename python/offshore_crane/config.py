"""Scenario files: TOML in, validated :class:`Experiment` objects out.

A scenario file describes one experiment: shared settings and one or more runs that differ
(usually in the controller). Every problem is reported at once, one line each, naming the
file, the key, the value and what is allowed (:class:`ScenarioError`). The shipped files
(``offshore_crane/scenarios/*.toml``, listed by :func:`shipped_scenarios`) are the paper's
experiments; ``docs/scenarios.md`` describes every key. A short one::

    title = "TP-SMC in Sea State III"
    duration = 40.0            # s
    dt = 0.001                 # s

    [ship]
    kind = "sea-state"
    code = 3
    heading_deg = 135.0
    seed = 1

    [[run]]
    label = "TP-SMC"
    controller = { kind = "tp-smc" }
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Optional, Union

from . import forces, sea
from ._core import CraneParams, InvalidInputError
from .control import ASMC, TPPD, TPSMC, OpenLoop
from .scenario import CONTROL_MODES, Scenario
from .trajectory import FREQUENCY_CHOICES, SHAPERS, Move

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["ScenarioError", "Experiment", "load_scenario", "shipped_scenarios", "SCENARIO_DIR"]

SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"
"""Where the shipped scenario files live."""


class ScenarioError(InvalidInputError):
    """A scenario file with problems; ``problems`` lists them, one per line of the message."""

    def __init__(self, source: str, problems: list[str]):
        self.source = source
        self.problems = problems
        super().__init__(f"{source}: {len(problems)} problem(s)\n" + "\n".join(f"  {source}: {p}" for p in problems))


@dataclass(frozen=True)
class Experiment:
    """A loaded scenario file: its title, description, the runs (label, Scenario) and what to
    draw (``figure``: the name of the comparison figure; ``ship_figure``: also draw the ship's
    motion, the paper's Fig. 4)."""

    name: str
    title: str
    description: str
    runs: tuple[tuple[str, Scenario], ...]
    figure: str
    ship_figure: str
    ship_title: str = ""
    paper_table: Optional[dict[str, dict[str, float]]] = None
    source: str = ""


# The schema: key -> checker. A checker returns the converted value or raises _Bad.
class _Bad(Exception):
    pass


def _number(lo: Optional[float] = None, hi: Optional[float] = None, *, strict_lo: bool = False, unit: str = "") -> Callable:
    def check(v: Any) -> float:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise _Bad(f"must be a finite number{(' in ' + unit) if unit else ''}")
        v = float(v)
        if lo is not None and (v < lo or (strict_lo and v == lo)):
            raise _Bad(f"must be {'>' if strict_lo else '>='} {lo:g}{(' ' + unit) if unit else ''}")
        if hi is not None and v > hi:
            raise _Bad(f"must be <= {hi:g}{(' ' + unit) if unit else ''}")
        return v

    return check


def _integer(lo: int, hi: Optional[int] = None) -> Callable:
    def check(v: Any) -> int:
        if isinstance(v, bool) or not isinstance(v, int):
            raise _Bad("must be an integer")
        if v < lo or (hi is not None and v > hi):
            raise _Bad(f"must be an integer from {lo}" + (f" to {hi}" if hi is not None else " up"))
        return v

    return check


def _text(choices: Optional[tuple[str, ...]] = None) -> Callable:
    def check(v: Any) -> str:
        if not isinstance(v, str):
            raise _Bad("must be a string")
        if choices is not None and v not in choices:
            raise _Bad(f"must be one of {', '.join(repr(c) for c in choices)}")
        return v

    return check


def _boolean(v: Any) -> bool:
    if not isinstance(v, bool):
        raise _Bad("must be true or false")
    return v


def _numbers(n: int, unit: str = "") -> Callable:
    def check(v: Any) -> tuple[float, ...]:
        if not isinstance(v, list) or len(v) != n or any(isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) for x in v):
            raise _Bad(f"must be a list of {n} finite numbers{(' in ' + unit) if unit else ''}")
        return tuple(float(x) for x in v)

    return check


def _booleans(n: int) -> Callable:
    def check(v: Any) -> tuple[bool, ...]:
        if not isinstance(v, list) or len(v) != n or not all(isinstance(x, bool) for x in v):
            raise _Bad(f"must be a list of {n} booleans")
        return tuple(v)

    return check


PLANT_KEYS = {
    "trolley_mass": _number(0, strict_lo=True, unit="kg"),
    "payload_mass": _number(0, strict_lo=True, unit="kg"),
    "height": _number(0, strict_lo=True, unit="m"),
    "gravity": _number(0, strict_lo=True, unit="m/s^2"),
}
MOVE_KEYS = {
    "start": _numbers(3, "m"),
    "target": _numbers(3, "m"),
    "duration": _number(0, strict_lo=True, unit="s"),
    "start_time": _number(unit="s"),
    "shaper": _text(SHAPERS + ("scheduled-zv", "scheduled-zvd", "scheduled-zvdd")),
    "frequency_from": _text(FREQUENCY_CHOICES),
    "damping_ratio": _number(0, 0.99),
    "ei_tolerance": _number(0, 0.99, strict_lo=True),
    "shape_axes": _booleans(3),
}
COMMON_KEYS = {
    "duration": _number(0, strict_lo=True, unit="s"),
    "dt": _number(0, 1.0, strict_lo=True, unit="s"),
    "control_period": _number(0, strict_lo=True, unit="s"),
    "control_mode": _text(CONTROL_MODES),
    "motion_reference_unit": _boolean,
    "initial_sway": _numbers(2, "rad"),
}
TOP_KEYS = {
    "title": _text(),
    "description": _text(),
    "figure": _text(),
    "ship_figure": _text(),
    "ship_title": _text(),
    **COMMON_KEYS,
}
TOP_TABLES = ("plant", "move", "ship", "payload_force", "run", "paper")
SMC_GAINS = {
    "lambda": _numbers(3, "1/s"),
    "k1": _number(),
    "k2": _number(),
    "boundary_layer": _number(0, strict_lo=True, unit="m/s"),
}
CONTROLLER_KEYS = {
    "tp-smc": {**SMC_GAINS, "switching_gain": _numbers(3, "N")},
    "asmc": {
        **SMC_GAINS,
        "gamma": _numbers(3),
        "band": _number(0, strict_lo=True, unit="m/s"),
        "alpha": _numbers(3, "N"),
        "filter_time_constant": _number(0, strict_lo=True, unit="s"),
        "relaxation_time": _number(0, strict_lo=True, unit="s"),
        "initial_gain": _numbers(3, "N"),
    },
    "tp-pd": {"kp": _numbers(3, "N/m"), "kd": _numbers(3, "N s/m"), "ku1": _number(unit="N/rad"), "ku2": _number(unit="N/rad")},
    "tp-pd-paper": {},
    "open-loop": {},
}
WAVE_KEYS = {
    "gamma": _number(1, 7),
    "heading_deg": _number(unit="deg"),
    "spreading": _number(1),
    "seed": _integer(0),
    "n_components": _integer(1, 100_000),
    "forward_speed": _number(unit="m/s"),
    "vessel": None,  # a table, checked separately
    "rao_file": _text(),
    "rao_frequency_unit": _text(("rad/s", "Hz", "s")),
    "rao_rotation_unit": _text(("deg/m", "rad/m")),
    "rao_phase_unit": _text(("deg", "rad")),
}
SHIP_KEYS = {
    "none": {},
    "sea-state": {"code": _integer(1, 6), **WAVE_KEYS},
    "jonswap": {"hs": _number(0, strict_lo=True, unit="m"), "tp": _number(0, strict_lo=True, unit="s"), **WAVE_KEYS},
    "measured": {
        "file": _text(),
        "time": _text(),
        "heave": _text(),
        "roll": _text(),
        "pitch": _text(),
        "heave_rate": _text(),
        "roll_rate": _text(),
        "pitch_rate": _text(),
        "angle_unit": _text(("deg", "rad")),
        "length_unit": _text(("m", "cm")),
        "time_unit": _text(("s", "ms")),
        "roll_positive": _text(("starboard-down", "port-up", "port-down", "starboard-up")),
        "pitch_positive": _text(("bow-down", "bow-up")),
        "heave_positive": _text(("up", "down")),
        "max_gap": _number(0, strict_lo=True, unit="s"),
        "cutoff_frequency": _number(0, strict_lo=True, unit="Hz"),
        "start_time": _number(0, unit="s"),
    },
}
VESSEL_KEYS = {
    name: _number(0, strict_lo=not name.endswith("damping"))
    for name in ("length", "beam", "heave_period", "heave_damping", "roll_period", "roll_damping", "pitch_period", "pitch_damping")
}
FORCE_KEYS = {
    "impact": {"time": _number(unit="s"), "duration": _number(0, strict_lo=True, unit="s"), "force": _numbers(3, "N"), "shape": _text(("half-sine", "rectangular"))},
    "step": {"time": _number(unit="s"), "force": _numbers(3, "N")},
    "wind": {
        "mean_speed": _number(0, strict_lo=True, unit="m/s"),
        "direction_deg": _number(unit="deg"),
        "turbulence_intensity": _number(0),
        "height": _number(0, strict_lo=True, unit="m"),
        "drag_coefficient": _number(0, strict_lo=True),
        "area": _number(0, strict_lo=True, unit="m^2"),
        "seed": _integer(0),
    },
}
RUN_KEYS = {"label": _text(), "controller": None, "plant": None, "move": None, **COMMON_KEYS}
PAPER_METRICS = ("rmse_x", "rmse_y", "max_lateral_sway", "max_longitudinal_sway", "max_fx", "max_fy", "max_fl")


class _Reader:
    """Collects every problem of one file."""

    def __init__(self, source: str):
        self.source = source
        self.problems: list[str] = []

    def fields(self, where: str, table: Any, schema: dict[str, Optional[Callable]], required: tuple[str, ...] = ()) -> dict[str, Any]:
        out: dict[str, Any] = {}
        if not isinstance(table, dict):
            self.problems.append(f"[{where}] must be a table")
            return out
        for key, value in table.items():
            path = f"{where}.{key}" if where else key
            if key not in schema:
                allowed = ", ".join(sorted(schema))
                self.problems.append(f"unknown key {path!r}; allowed here: {allowed}")
                continue
            check = schema[key]
            if check is None:
                out[key] = value
                continue
            try:
                out[key] = check(value)
            except _Bad as e:
                self.problems.append(f"{path} = {value!r}: {e}")
        for key in required:
            if key not in table:
                self.problems.append(f"{(where + '.') if where else ''}{key} is required")
        return out

    def build(self, where: str, make: Callable[[], Any]) -> Any:
        """Calls a constructor and turns its InvalidInputError into a problem at ``where``."""
        try:
            return make()
        except InvalidInputError as e:
            self.problems.append(f"{where}: {e}")
            return None


def _plant(r: _Reader, where: str, table: Any, base: CraneParams) -> CraneParams:
    values = r.fields(where, table, PLANT_KEYS)
    return r.build(where, lambda: base.replace(**values)) or base


def _ship(r: _Reader, table: Any, folder: Path, gravity: float) -> Any:
    if table is None:
        return None
    if not isinstance(table, dict):
        r.problems.append("[ship] must be a table")
        return None
    kind = table.get("kind", "none")
    if kind not in SHIP_KEYS:
        r.problems.append(f"ship.kind = {kind!r}: must be one of {', '.join(repr(k) for k in SHIP_KEYS)}")
        return None
    values = r.fields("ship", {k: v for k, v in table.items() if k != "kind"}, SHIP_KEYS[kind])
    if kind == "none":
        return None
    if kind == "measured":
        if "file" not in values:
            r.problems.append("ship.file is required for kind = 'measured'")
            return None
        path = (folder / values.pop("file")).resolve()
        start = values.pop("start_time", 0.0)
        if not path.is_file():
            r.problems.append(f"ship.file = {str(path)!r}: the file does not exist")
            return None
        record = r.build("ship", lambda: sea.read_ship_motion_csv(path, **values))
        return None if record is None else _Shifted(record, start)
    vessel: Any = sea.DEFAULT_VESSEL
    if "vessel" in values and "rao_file" in values:
        r.problems.append("ship: give either a vessel table or an rao_file, not both")
    if "vessel" in values:
        v = r.fields("ship.vessel", values.pop("vessel"), VESSEL_KEYS)
        vessel = r.build("ship.vessel", lambda: sea.SecondOrderVessel(**v, gravity=gravity)) or sea.DEFAULT_VESSEL
    if "rao_file" in values:
        path = (folder / values.pop("rao_file")).resolve()
        units = {k[4:]: values.pop(k) for k in list(values) if k.startswith("rao_")}
        if not path.is_file():
            r.problems.append(f"ship.rao_file = {str(path)!r}: the file does not exist")
        else:
            vessel = r.build("ship.rao_file", lambda: sea.RAOTable.from_csv(path, **units)) or vessel
    speed = values.pop("forward_speed", 0.0)
    wave_args = dict(
        seed=values.pop("seed", 0),
        gamma=values.pop("gamma", 3.3),
        n_components=values.pop("n_components", 200),
        heading_deg=values.pop("heading_deg", 180.0),
        spreading=values.pop("spreading", None),
        gravity=gravity,
    )
    if kind == "sea-state":
        if "code" not in values:
            r.problems.append("ship.code is required for kind = 'sea-state'")
            return None
        state = sea.sea_state(values["code"])
    else:
        if "hs" not in values or "tp" not in values:
            r.problems.append("ship.hs and ship.tp are required for kind = 'jonswap'")
            return None
        state = sea.SeaState(-1, "JONSWAP", (values["hs"], values["hs"]), values["hs"], values["tp"])
    waves = r.build("ship", lambda: sea.sea_state_waves(state, **wave_args))
    if waves is None:
        return None
    return r.build("ship", lambda: sea.ship_motion(waves, vessel, speed))


@dataclass(frozen=True)
class _Shifted:
    """A measured record started ``offset`` seconds into it (to skip the spline's ends)."""

    record: Any
    offset: float

    def sample(self, t: Any) -> Any:
        import numpy as np

        return self.record.sample(np.asarray(t, dtype=float) + self.offset)


def _forces(r: _Reader, tables: Any) -> Any:
    if tables is None:
        return None
    if not isinstance(tables, list):
        r.problems.append("payload_force must be an array of tables ([[payload_force]])")
        return None
    parts = []
    for i, table in enumerate(tables):
        where = f"payload_force[{i}]"
        kind = table.get("kind") if isinstance(table, dict) else None
        if kind not in FORCE_KEYS:
            r.problems.append(f"{where}.kind = {kind!r}: must be one of {', '.join(repr(k) for k in FORCE_KEYS)}")
            continue
        before = len(r.problems)
        required = {"impact": ("time", "duration", "force"), "step": ("time", "force"), "wind": ("mean_speed",)}[kind]
        values = r.fields(where, {k: v for k, v in table.items() if k != "kind"}, FORCE_KEYS[kind], required)
        if len(r.problems) > before:
            continue
        make = {"impact": forces.ImpactForce, "step": forces.StepForce, "wind": forces.WindForce}[kind]
        part = r.build(where, lambda: make(**values))
        if part is not None:
            parts.append(part)
    if not parts:
        return None
    return parts[0] if len(parts) == 1 else forces.ForceSum(tuple(parts))


def _controller(r: _Reader, where: str, table: Any, plant: CraneParams) -> Any:
    if not isinstance(table, dict) or "kind" not in table:
        r.problems.append(f"{where} must be a table with a kind ({', '.join(CONTROLLER_KEYS)})")
        return None
    kind = table["kind"]
    if kind not in CONTROLLER_KEYS:
        r.problems.append(f"{where}.kind = {kind!r}: must be one of {', '.join(repr(k) for k in CONTROLLER_KEYS)}")
        return None
    schema = {**CONTROLLER_KEYS[kind], **({"model": None} if kind not in ("open-loop", "tp-pd", "tp-pd-paper") else {})}
    values = r.fields(where, {k: v for k, v in table.items() if k != "kind"}, schema)
    model = _plant(r, f"{where}.model", values.pop("model"), plant) if "model" in values else None
    if "lambda" in values:
        values["lambda_gains"] = values.pop("lambda")
    make = {
        "tp-smc": lambda: TPSMC(**values, model=model),
        "asmc": lambda: ASMC(**values, model=model),
        "tp-pd": lambda: TPPD(**values),
        "tp-pd-paper": TPPD.paper,
        "open-loop": OpenLoop,
    }[kind]
    return r.build(where, make)


def _paper_table(r: _Reader, table: Any) -> Optional[dict[str, dict[str, float]]]:
    if table is None:
        return None
    out: dict[str, dict[str, float]] = {}
    if not isinstance(table, dict):
        r.problems.append("[paper] must be a table of runs")
        return None
    for label, metrics in table.items():
        out[label] = r.fields(f"paper.{label}", metrics, {m: _number() for m in PAPER_METRICS})
    return out


def load_scenario(path: Union[str, Path], overrides: Optional[dict[str, Any]] = None) -> Experiment:
    """Reads and validates a scenario file. ``overrides`` replaces top-level settings (the CLI's
    ``--quick`` shortens ``duration`` this way).

    Raises
    ------
    ScenarioError
        With every problem of the file, one per line.
    """
    path = Path(path)
    source = str(path)
    if not path.is_file():
        raise ScenarioError(source, ["the scenario file does not exist"])
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise ScenarioError(source, [f"not valid TOML: {e}"]) from None
    data.update(overrides or {})
    r = _Reader(source)
    top = r.fields("", {k: v for k, v in data.items() if k not in TOP_TABLES}, TOP_KEYS)
    plant = _plant(r, "plant", data.get("plant", {}), CraneParams())
    move_values = r.fields("move", data.get("move", {}), MOVE_KEYS)
    ship = _ship(r, data.get("ship"), path.parent, plant.gravity)
    payload_force = _forces(r, data.get("payload_force"))
    paper = _paper_table(r, data.get("paper"))
    runs_raw = data.get("run")
    runs: list[tuple[str, Scenario]] = []
    if not isinstance(runs_raw, list) or not runs_raw:
        r.problems.append("at least one [[run]] is required")
        runs_raw = []
    labels = set()
    for i, run in enumerate(runs_raw):
        where = f"run[{i}]"
        values = r.fields(where, run, RUN_KEYS, required=("label", "controller"))
        label = values.get("label", f"run {i}")
        if label in labels:
            r.problems.append(f"{where}.label = {label!r}: labels must be unique")
        labels.add(label)
        run_plant = _plant(r, f"{where}.plant", values["plant"], plant) if "plant" in values else plant
        run_move = {**move_values, **r.fields(f"{where}.move", values.get("move", {}), MOVE_KEYS)}
        controller = _controller(r, f"{where}.controller", values.get("controller"), run_plant) if "controller" in values else None
        settings = {**top, **{k: v for k, v in values.items() if k in COMMON_KEYS}}
        settings = {k: v for k, v in settings.items() if k in COMMON_KEYS}
        move = r.build(f"{where}.move", lambda: Move(**run_move))
        if controller is None or move is None:
            continue
        scenario = r.build(
            where,
            lambda: Scenario(plant=run_plant, controller=controller, move=move, ship=ship, payload_force=payload_force, name=label, **settings),
        )
        if scenario is not None:
            _check_timing(r, where, scenario)
            runs.append((label, scenario))
    if r.problems:
        raise ScenarioError(source, r.problems)
    return Experiment(
        name=path.stem,
        title=top.get("title", path.stem),
        description=top.get("description", ""),
        runs=tuple(runs),
        figure=top.get("figure", path.stem),
        ship_figure=top.get("ship_figure", ""),
        ship_title=top.get("ship_title", ""),
        paper_table=paper,
        source=source,
    )


def _check_timing(r: _Reader, where: str, s: Scenario) -> None:
    """The step and controller period must fit: checked here so that a bad file is rejected
    before anything runs."""
    steps = s.duration / s.dt
    if abs(steps - round(steps)) > 1e-6 * steps:
        r.problems.append(f"{where}: duration = {s.duration!r} s is not a whole number of steps dt = {s.dt!r} s")
    if s.control_period is not None:
        ratio = s.control_period / s.dt
        if round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-9 * ratio:
            r.problems.append(
                f"{where}: control_period = {s.control_period!r} s is not allowed: must be a whole multiple of dt = {s.dt!r} s"
            )


def shipped_scenarios() -> list[Path]:
    """The scenario files of the paper's experiments, in the order ``reproduce`` runs them."""
    return sorted(SCENARIO_DIR.glob("*.toml"))
