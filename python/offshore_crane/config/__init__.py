"""Scenario files: TOML in, validated :class:`Experiment` objects out.

A scenario file describes one experiment: shared settings and one or more runs that differ
(usually in the controller). Every problem is reported at once, one line each, naming the
file, the key, the value and what is allowed (:class:`ScenarioError`). The shipped files
(``offshore_crane/scenarios/*.toml``, listed by :func:`shipped_scenarios`) are the paper's
experiments (:func:`paper_scenarios`) and a ship-to-ship landing; ``docs/scenarios.md`` describes every key. A short one::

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

import dataclasses
import math
import os
import re
import sys
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from .. import _core, forces, sea
from .._core import CraneParams, InvalidInputError
from ..control import LAWS, SCHEMA, OpenLoop, is_core_controller
from ..errors import ScenarioError
from ..hardware import Drive, Friction, Hardware, SensorChannel, Sensors
from ..landing import ON_TOUCHDOWN, STANDARD_CONTAINER_HEIGHT, Compensation, MotionSensing, Transfer
from ..results import METRICS
from ..scenario import CONTROL_MODES, Scenario
from ..trajectory import FREQUENCY_CHOICES, SHAPERS, Move
from .schema import Check, Invalid, Reader, boolean, integer, number, numbers, text

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = [
    "ScenarioError",
    "Experiment",
    "load_scenario",
    "shipped_scenarios",
    "paper_scenarios",
    "SCENARIO_DIR",
]

SCENARIO_DIR = Path(__file__).resolve().parent.parent / "scenarios"
"""Where the shipped scenario files live."""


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
    paper_table: dict[str, dict[str, float]] | None = None
    source: str = ""


def _position(v: Any) -> tuple[float, ...]:
    """``[x, y, l]`` in m with a rope length l > 0."""
    text = "must be a list of 3 finite numbers [x, y, l] in m with the rope length l > 0"
    values = numbers(3, "m")
    try:
        out = values(v)
    except Invalid:
        raise Invalid(text) from None
    if not out[2] > 0:
        raise Invalid(text)
    return out


def _sway(v: Any) -> tuple[float, ...]:
    """``[delta, theta]`` in rad, each inside (-pi/2, pi/2), where the model is defined."""
    text = "must be a list of 2 finite angles [delta, theta] in rad, each strictly between -pi/2 and pi/2"
    try:
        out = numbers(2, "rad")(v)
    except Invalid:
        raise Invalid(text) from None
    if any(abs(a) >= math.pi / 2 for a in out):
        raise Invalid(text)
    return out


_FILE_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]{0,99}")


def _file_name(v: Any) -> str:
    """A plain file name (no folder), so that an output stays inside the output folder."""
    if not isinstance(v, str) or not _FILE_NAME.fullmatch(v) or ".." in v:
        raise Invalid(
            "must be a plain file name: 1 to 100 letters, digits, '_', '-' or '.', not starting with '.' or '-', "
            "without '..' or a folder ('/', '\\')"
        )
    return v


def _label(v: Any) -> str:
    if not isinstance(v, str) or not v.strip():
        raise Invalid("must be a non-empty string")
    return v


def _smoothing(v: Any) -> float | str:
    if v == "gcv" and isinstance(v, str):
        return v
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
        raise Invalid('must be a finite number > 0 (lam, s^3) or "gcv"')
    return float(v)


def _sentinels(v: Any) -> tuple[float, ...]:
    if not isinstance(v, list) or any(
        isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) for x in v
    ):
        raise Invalid("must be a list of finite numbers ([] for none)")
    return tuple(float(x) for x in v)


def _booleans(n: int) -> Callable[[Any], tuple[bool, ...]]:
    def check(v: Any) -> tuple[bool, ...]:
        if not isinstance(v, list) or len(v) != n or not all(isinstance(x, bool) for x in v):
            raise Invalid(f"must be a list of {n} booleans")
        return tuple(v)

    return check


PLANT_KEYS = {
    "trolley_mass": number(0, strict_lo=True, unit="kg"),
    "payload_mass": number(0, strict_lo=True, unit="kg"),
    "height": number(0, strict_lo=True, unit="m"),
    "gravity": number(0, strict_lo=True, unit="m/s^2"),
}
MIN_DT = 1e-6
"""The smallest RK4 step a scenario file may ask for, s (a microsecond: a million steps per
simulated second)."""
MAX_MOVE_DURATION = 86400.0
"""The longest transport time (and the largest move start time) a file may give, s: a day."""

MOVE_KEYS = {
    "start": _position,
    "target": _position,
    "duration": number(0, MAX_MOVE_DURATION, strict_lo=True, unit="s"),
    "start_time": number(-MAX_MOVE_DURATION, MAX_MOVE_DURATION, unit="s"),
    "shaper": text((*SHAPERS, "scheduled-zv", "scheduled-zvd", "scheduled-zvdd")),
    "frequency_from": text(FREQUENCY_CHOICES),
    "damping_ratio": number(0, 0.99),
    "ei_tolerance": number(0, 0.99, strict_lo=True),
    "shape_axes": _booleans(3),
}
COMMON_KEYS = {
    "duration": number(0, strict_lo=True, unit="s"),
    "dt": number(MIN_DT, 1.0, unit="s"),
    "control_period": number(0, strict_lo=True, unit="s"),
    "control_mode": text(CONTROL_MODES),
    "motion_reference_unit": boolean,
    "initial_sway": _sway,
}
TOP_KEYS = {
    "title": text(),
    "description": text(),
    "figure": _file_name,
    "ship_figure": _file_name,
    "ship_title": text(),
    **COMMON_KEYS,
}
TOP_TABLES = ("plant", "move", "ship", "payload_force", "run", "paper", "hardware", "transfer")


def _gain_check(g: dict[str, Any]) -> Callable[[Any], float | tuple[float, ...]]:
    """A scenario file's check of one gain of the core's schema (control.SCHEMA)."""
    if g["count"] == 1:
        return number(g["lower"], strict_lo=g["strict"], unit=g["unit"])
    return numbers(g["count"], g["unit"], g["lower"], strict_lo=g["strict"])


# Kinds of older files that named a preset as a kind of its own; still read, with a
# DeprecationWarning, as the law and its preset.
DEPRECATED_KINDS = {"tp-smc-sea-state-4": ("tp-smc", "sea-state-4"), "tp-pd-paper": ("tp-pd", "paper")}
# The controller tables' keys: the core's schema (and the deprecated kinds, their law's).
CONTROLLER_KEYS = {kind: {g["key"]: _gain_check(g) for g in spec["gains"]} for kind, spec in SCHEMA.items()}
CONTROLLER_KEYS.update({old: CONTROLLER_KEYS[kind] for old, (kind, _) in DEPRECATED_KINDS.items()})
CONTROLLER_KEYS["open-loop"] = {}
TAKES_MODEL = frozenset(
    [k for k, spec in SCHEMA.items() if spec["model"]]
    + [old for old, (kind, _) in DEPRECATED_KINDS.items() if SCHEMA[kind]["model"]]
)
"""The controller kinds that take a ``model`` table (the parameters they believe in)."""
WAVE_KEYS = {
    "gamma": number(1, 7),
    "heading_deg": number(unit="deg"),
    "spreading": number(1),
    "seed": integer(0),
    "n_components": integer(1, 100_000),
    "forward_speed": number(unit="m/s"),
    "vessel": None,  # a table, checked separately
    "rao_file": text(),
    "rao_frequency_unit": text(("rad/s", "Hz", "s")),
    "rao_rotation_unit": text(("deg/m", "rad/m")),
    "rao_phase_unit": text(("deg", "rad")),
}
SHIP_KEYS: dict[str, dict[str, Check | None]] = {
    "none": {},
    "sea-state": {"code": integer(1, 6), **WAVE_KEYS},
    # hs up to 30 m (about the highest waves measured at sea), tp from 1 to 40 s (wind sea and swell).
    "jonswap": {"hs": number(0, 30, strict_lo=True, unit="m"), "tp": number(1, 40, unit="s"), **WAVE_KEYS},
    "measured": {
        "file": text(),
        "time": text(),
        "heave": text(),
        "roll": text(),
        "pitch": text(),
        "heave_rate": text(),
        "roll_rate": text(),
        "pitch_rate": text(),
        "angle_unit": text(("deg", "rad")),
        "length_unit": text(("m", "cm")),
        "time_unit": text(("s", "ms")),
        "roll_positive": text(("starboard-down", "port-up", "port-down", "starboard-up")),
        "pitch_positive": text(("bow-down", "bow-up")),
        "heave_positive": text(("up", "down")),
        "max_gap": number(0, strict_lo=True, unit="s"),
        "cutoff_frequency": number(0, strict_lo=True, unit="Hz"),
        "start_time": number(0, unit="s"),
        "sentinels": _sentinels,
        "min_samples": integer(5),
        "smoothing": _smoothing,
    },
}
TRANSFER_KEYS: dict[str, Check | None] = {
    "container_height": number(0, strict_lo=True, unit="m"),
    "on_touchdown": text(ON_TOUCHDOWN),
    "second_vessel": None,  # tables, checked separately
    "landing_point": None,
    "compensation": None,
}
"""The keys of [transfer] (``offshore_crane.landing``; docs/scenarios.md)."""
LANDING_POINT_KEYS = {k: number(unit="m") for k in ("x", "y", "height")}
SENSING_KEYS: dict[str, Check | None] = {
    "delay": number(0, unit="s"),
    "period": number(0, strict_lo=True, unit="s"),
    "seed": integer(0, 2**64 - 1),
    "predict": boolean,
    **{
        f"{unit}_{kind}": numbers(9, "the quantity's unit", 0 if kind != "bias" else None)
        for unit in ("crane", "second")
        for kind in ("noise_std", "bias", "resolution")
    },
}
"""A compensation's motion reference units (``landing.MotionSensing``): any of these keys in a
compensation table makes it measure the two vessels instead of knowing them."""
COMPENSATION_KEYS: dict[str, Check | None] = {
    "start": number(unit="s"),
    "ramp": number(0, strict_lo=True, unit="s"),
    **SENSING_KEYS,
}
SECOND_VESSEL_KEYS: dict[str, Check | None] = {
    "x": number(unit="m"),
    "y": number(unit="m"),
    "heading_deg": number(unit="deg"),
    "level": number(unit="m"),
    "vessel": None,
    "rao_file": text(),
    "rao_frequency_unit": WAVE_KEYS["rao_frequency_unit"],
    "rao_rotation_unit": WAVE_KEYS["rao_rotation_unit"],
    "rao_phase_unit": WAVE_KEYS["rao_phase_unit"],
    **{k: v for k, v in SHIP_KEYS["measured"].items() if k != "start_time"},
}
"""The keys of [transfer.second_vessel]: its placement, and its response (a vessel table or an
RAO file) or its measured record (``file`` and the reading options of a measured [ship]; its
clock is the crane ship's record's, ``ship.start_time``)."""
VESSEL_KEYS = {
    name: number(0, strict_lo=not name.endswith("damping"))
    for name in (
        "length",
        "beam",
        "heave_period",
        "heave_damping",
        "roll_period",
        "roll_damping",
        "pitch_period",
        "pitch_damping",
    )
}
FORCE_KEYS: dict[str, dict[str, Check | None]] = {
    "impact": {
        "time": number(unit="s"),
        "duration": number(0, strict_lo=True, unit="s"),
        "force": numbers(3, "N"),
        "shape": text(("half-sine", "rectangular")),
    },
    "step": {"time": number(unit="s"), "force": numbers(3, "N")},
    "wind": {
        "mean_speed": number(0, strict_lo=True, unit="m/s"),
        "direction_deg": number(unit="deg"),
        "turbulence_intensity": number(0),
        "height": number(0, strict_lo=True, unit="m"),
        "drag_coefficient": number(0, strict_lo=True),
        "area": number(0, strict_lo=True, unit="m^2"),
        "seed": integer(0),
    },
}


def _limits(n: int, unit: str) -> Callable[[Any], tuple[float, ...]]:
    """n numbers > 0 in unit, inf allowed (no limit)."""

    def check(v: Any) -> tuple[float, ...]:
        if (
            not isinstance(v, list)
            or len(v) != n
            or any(
                isinstance(x, bool)
                or not isinstance(x, (int, float))
                or math.isnan(x)
                or x <= 0
                or x == -math.inf
                for x in v
            )
        ):
            raise Invalid(f"must be a list of {n} numbers > 0 in {unit} (inf: no limit)")
        return tuple(float(x) for x in v)

    return check


HARDWARE_KEYS = {
    "measurement_delay": number(0, unit="s"),
    "actuation_delay": number(0, unit="s"),
    "force_limit": _limits(3, "N"),
    "rate_limit": _limits(3, "N/s"),
    "time_constant": numbers(3, "s", 0),
    "inertia": numbers(3, "kg", 0),
    "viscous": numbers(3, "N s/m", 0),
    "coulomb": numbers(3, "N", 0),
    "smoothing_speed": number(0, strict_lo=True, unit="m/s"),
    "seed": integer(0, 2**64 - 1),
    **{
        f"{group}_{kind}": numbers(n, "the quantity's unit", 0 if kind != "bias" else None)
        for group, n in (("position", 5), ("rate", 5), ("ship", 9))
        for kind in ("noise_std", "bias", "resolution")
    },
}
"""The keys of [hardware] (``offshore_crane.hardware``; docs/scenarios.md)."""

RUN_KEYS = {
    "label": _label,
    "controller": None,
    "plant": None,
    "move": None,
    "compensation": None,  # a table, or false: this run's relative-motion compensation ([transfer])
    **COMMON_KEYS,
}
PAPER_METRICS = METRICS[:7]  # the core orders its metrics with Table 3's seven first


def _plant(r: Reader, where: str, table: Any, base: CraneParams) -> CraneParams:
    values = r.fields(where, table, PLANT_KEYS)
    return r.build(where, lambda: base.replace(**values)) or base


def _ship(r: Reader, table: Any, folder: Path, gravity: float) -> Any:
    if table is None:
        return None
    if not isinstance(table, dict):
        r.problems.append("[ship] must be a table")
        return None
    kind = table.get("kind", "none")
    if not isinstance(kind, str) or kind not in SHIP_KEYS:
        r.problems.append(f"ship.kind = {kind!r}: must be one of {', '.join(repr(k) for k in SHIP_KEYS)}")
        return None
    before = len(r.problems)
    values = r.fields("ship", {k: v for k, v in table.items() if k != "kind"}, SHIP_KEYS[kind])
    if kind == "none" or len(r.problems) > before:
        return None  # a ship built from the rest of its keys would only add problems that follow from these
    if kind == "measured":
        start = values.pop("start_time", 0.0)
        record = _measured(r, "ship", values, folder)
        return None if record is None else _Shifted(record, start)
    vessel = _vessel(r, "ship", values, folder, gravity)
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


def _measured(r: Reader, where: str, values: dict[str, Any], folder: Path) -> Any:
    """A measured motion record from a table's ``file`` and reading options (they are popped)."""
    if "file" not in values:
        r.problems.append(f"{where}.file is required for a measured motion")
        return None
    path = file_path(folder, values.pop("file"))
    if not path.is_file():
        r.problems.append(f"{where}.file = {str(path)!r}: the file does not exist")
        return None
    return r.build(where, lambda: sea.read_ship_motion_csv(path, **values))


def _vessel(r: Reader, where: str, values: dict[str, Any], folder: Path, gravity: float) -> Any:
    """A hull's response from a table's ``vessel`` table or ``rao_file`` (popped; default the
    built-in small crane ship)."""
    vessel: Any = sea.DEFAULT_VESSEL
    if "vessel" in values and "rao_file" in values:
        r.problems.append(f"{where}: give either a vessel table or an rao_file, not both")
    if "vessel" in values:
        v = r.fields(f"{where}.vessel", values.pop("vessel"), VESSEL_KEYS)
        vessel = (
            r.build(f"{where}.vessel", lambda: sea.SecondOrderVessel(**v, gravity=gravity))
            or sea.DEFAULT_VESSEL
        )
    if "rao_file" in values:
        path = file_path(folder, values.pop("rao_file"))
        units = {k[4:]: values.pop(k) for k in list(values) if k.startswith("rao_")}
        if not path.is_file():
            r.problems.append(f"{where}.rao_file = {str(path)!r}: the file does not exist")
        else:
            vessel = r.build(f"{where}.rao_file", lambda: sea.RAOTable.from_csv(path, **units)) or vessel
    for key in [k for k in values if k.startswith("rao_")]:
        r.problems.append(
            f"{where}.{key} = {values.pop(key)!r} has no effect: it reads an rao_file, and this table has none"
        )
    return vessel


def _transfer(r: Reader, table: Any, ship: Any, folder: Path, gravity: float) -> Transfer | None:
    """[transfer]: the second vessel (in the crane ship's waves, or measured on the crane ship's
    record's clock), the landing point on its deck, the container, and the compensation."""
    if table is None:
        return None
    before = len(r.problems)
    values = r.fields("transfer", table, TRANSFER_KEYS, required=("second_vessel",))
    point_values = r.fields("transfer.landing_point", values.get("landing_point", {}), LANDING_POINT_KEYS)
    vessel_values = r.fields("transfer.second_vessel", values.get("second_vessel", {}), SECOND_VESSEL_KEYS)
    compensation = None
    if "compensation" in values:
        compensation = _compensation(r, "transfer.compensation", values["compensation"])
    if len(r.problems) > before:
        return None
    measured = "file" in vessel_values
    placement = {k: vessel_values.pop(k) for k in ("x", "y", "heading_deg", "level") if k in vessel_values}
    second = r.build(
        "transfer.second_vessel",
        lambda: sea.SecondVessel(
            position=(placement.get("x", 0.0), placement.get("y", 40.0)),
            heading_deg=placement.get("heading_deg", 0.0),
            level=placement.get("level", 0.0),
        ),
    )
    if second is None:
        return None
    point: Any
    if measured:
        if not isinstance(ship, _Shifted):
            r.add(
                "transfer.second_vessel.file: a measured second vessel needs a measured crane ship "
                "([ship] kind = 'measured'): the two records on one clock"
            )
            return None
        if any(k in vessel_values for k in ("vessel", "rao_file")):
            r.add(
                "transfer.second_vessel: a measured vessel has no vessel table or rao_file (its motion is measured)"
            )
            return None
        record = _measured(r, "transfer.second_vessel", vessel_values, folder)
        if record is None:
            return None
        point = r.build(
            "transfer.second_vessel",
            lambda: sea.MeasuredLandingPoint(record, second, **point_values, start_time=ship.offset),
        )
    else:
        if not isinstance(ship, sea.WaveShipMotion):
            r.add(
                "[transfer] needs the crane ship in waves ([ship] kind = 'sea-state' or 'jonswap'), "
                "or transfer.second_vessel.file with a measured crane ship"
            )
            return None
        reading = [k for k in vessel_values if k in SHIP_KEYS["measured"] and k not in ("vessel", "rao_file")]
        if reading:
            r.add(f"transfer.second_vessel: {', '.join(reading)} only apply with a measured record (file)")
            return None
        rao = _vessel(r, "transfer.second_vessel", vessel_values, folder, gravity)
        second = dataclasses.replace(second, rao=rao)
        motion = r.build("transfer.second_vessel", lambda: sea.second_vessel_motion(ship, second))
        if motion is None:
            return None
        point = r.build("transfer.landing_point", lambda: sea.LandingPoint(motion, second, **point_values))
    if point is None:
        return None
    made: Transfer | None = r.build(
        "transfer",
        lambda: Transfer(
            point,
            container_height=values.get("container_height", STANDARD_CONTAINER_HEIGHT),
            on_touchdown=values.get("on_touchdown", "end"),
            compensation=compensation,
        ),
    )
    return made


@dataclass(frozen=True)
class _Shifted:
    """A measured record started ``offset`` seconds into it (to skip the spline's ends)."""

    record: Any
    offset: float

    def sample(self, t: Any) -> Any:
        import numpy as np

        return self.record.sample(np.asarray(t, dtype=float) + self.offset)


def _forces(r: Reader, tables: Any) -> Any:
    if tables is None:
        return None
    if not isinstance(tables, list):
        r.problems.append("payload_force must be an array of tables ([[payload_force]])")
        return None
    parts = []
    for i, table in enumerate(tables):
        where = f"payload_force[{i}]"
        kind = table.get("kind") if isinstance(table, dict) else None
        if not isinstance(kind, str) or kind not in FORCE_KEYS:
            r.problems.append(
                f"{where}.kind = {kind!r}: must be one of {', '.join(repr(k) for k in FORCE_KEYS)}"
            )
            continue
        before = len(r.problems)
        required = {
            "impact": ("time", "duration", "force"),
            "step": ("time", "force"),
            "wind": ("mean_speed",),
        }[kind]
        values = r.fields(where, {k: v for k, v in table.items() if k != "kind"}, FORCE_KEYS[kind], required)
        if len(r.problems) > before:
            continue
        make = {"impact": forces.ImpactForce, "step": forces.StepForce, "wind": forces.WindForce}[kind]
        part = r.build(where, partial(make, **values))
        if part is not None:
            parts.append(part)
    if not parts:
        return None
    return parts[0] if len(parts) == 1 else forces.ForceSum(tuple(parts))


def _controller(r: Reader, where: str, table: Any, plant: CraneParams) -> Any:
    kinds = [*LAWS, "open-loop"]
    if not isinstance(table, dict) or "kind" not in table:
        r.problems.append(f"{where} must be a table with a kind ({', '.join(kinds)})")
        return None
    kind = table["kind"]
    given = {k: v for k, v in table.items() if k != "kind"}
    if isinstance(kind, str) and kind in DEPRECATED_KINDS:
        law_kind, preset = DEPRECATED_KINDS[kind]
        if "preset" in given:
            r.problems.append(
                f"{where}: kind = {kind!r} names its preset; remove preset, or write kind = {law_kind!r}"
            )
            return None
        warnings.warn(
            f"{r.source}: {where}.kind = {kind!r} is deprecated: write kind = {law_kind!r}, preset = {preset!r}",
            DeprecationWarning,
            stacklevel=2,
        )
        kind, given = law_kind, {**given, "preset": preset}
    if kind == "open-loop":
        r.fields(where, given, {})
        return OpenLoop()
    if not isinstance(kind, str) or kind not in LAWS:
        r.problems.append(f"{where}.kind = {kind!r}: must be one of {', '.join(repr(k) for k in kinds)}")
        return None
    law = LAWS[kind]
    schema = {
        **CONTROLLER_KEYS[kind],
        "preset": text(law.presets()),
        **({"model": None} if law.takes_model else {}),
    }
    values = r.fields(where, given, schema)
    preset = values.pop("preset", law.presets()[0])
    model = _plant(r, f"{where}.model", values.pop("model"), plant) if "model" in values else None
    if "lambda" in values:
        values["lambda_gains"] = values.pop("lambda")
    if values and preset in law.preset_names:
        # A named preset with gains changed is no longer that preset.
        values["name"] = law.preset_names[preset].removesuffix(")") + ", changed gains)"

    def make() -> Any:
        base = law.preset(preset, model) if law.takes_model else law.preset(preset)
        return dataclasses.replace(base, **values)

    return r.build(where, make)


SHAPED_BY = {
    "frequency_from": ("zv", "zvd", "zvdd", "ei"),
    "damping_ratio": ("zv", "zvd", "zvdd", "ei", "scheduled-zv", "scheduled-zvd", "scheduled-zvdd"),
    "ei_tolerance": ("ei",),
}
"""The move keys that only some shapers read, and those shapers."""


def _unread_move_keys(source: str, where: str, values: dict[str, Any], shapers: set[str]) -> None:
    """A warning for each key of ``values`` (the move table at ``where``) that none of
    ``shapers`` (the shapers of the runs it applies to) reads. Not an error: a campaign whose
    grid varies the shaper keeps the keys its other cells read."""
    for key, readers in SHAPED_BY.items():
        if key in values and not shapers & set(readers):
            warnings.warn(
                f"{source}: {where}.{key} = {values[key]!r} has no effect with shaper = "
                f"{', '.join(map(repr, sorted(shapers)))}: only {', '.join(map(repr, readers))} read it",
                UserWarning,
                stacklevel=3,
            )


def _paper_table(r: Reader, table: Any) -> dict[str, dict[str, float]] | None:
    if table is None:
        return None
    out: dict[str, dict[str, float]] = {}
    if not isinstance(table, dict):
        r.problems.append("[paper] must be a table of runs")
        return None
    for label, metrics in table.items():
        out[label] = r.fields(f"paper.{label}", metrics, {m: number() for m in PAPER_METRICS})
    return out


def _hardware(r: Reader, table: Any) -> Hardware:
    if table is None:
        return Hardware()
    v = r.fields("hardware", table, HARDWARE_KEYS)

    def drive(i: int) -> Drive:
        return Drive(
            force_limit=v.get("force_limit", (math.inf,) * 3)[i],
            rate_limit=v.get("rate_limit", (math.inf,) * 3)[i],
            time_constant=v.get("time_constant", (0.0,) * 3)[i],
            inertia=v.get("inertia", (0.0,) * 3)[i],
        )

    drives = (drive(0), drive(1), drive(2))

    def channels(group: str, n: int) -> tuple[SensorChannel, ...]:
        cols = [v.get(f"{group}_{kind}", (0.0,) * n) for kind in ("noise_std", "bias", "resolution")]
        return tuple(SensorChannel(*(c[i] for c in cols)) for i in range(n))

    made = r.build(
        "hardware",
        lambda: Hardware(
            drives=drives,
            friction=Friction(
                v.get("viscous", (0.0,) * 3), v.get("coulomb", (0.0,) * 3), v.get("smoothing_speed", 1e-3)
            ),
            measurement_delay=v.get("measurement_delay", 0.0),
            actuation_delay=v.get("actuation_delay", 0.0),
            sensors=Sensors(
                channels("position", 5), channels("rate", 5), channels("ship", 9), v.get("seed", 0)
            ),
        ),
    )
    return made or Hardware()


@dataclass(frozen=True)
class _Shared:
    """What the runs of a file share: top-level settings, plant, move, disturbances, hardware."""

    top: dict[str, Any]
    plant: CraneParams
    move: dict[str, Any]
    ship: Any
    payload_force: Any
    hardware: Hardware = Hardware()
    transfer: Transfer | None = None
    transfer_table: bool = False


def _run(
    r: Reader, i: int, run: Any, shared: _Shared, labels: set[str]
) -> tuple[str | None, Scenario | None]:
    """One [[run]]: its label (None if it has none) and its Scenario (None if it has problems)."""
    where = f"run[{i}]"
    values = r.fields(where, run, RUN_KEYS, required=("label", "controller"))
    label = values.get("label")
    if label in labels:
        r.problems.append(f"{where}.label = {label!r}: labels must be unique")
    if label is not None:
        labels.add(label)
    plant = _plant(r, f"{where}.plant", values["plant"], shared.plant) if "plant" in values else shared.plant
    own_move = r.fields(f"{where}.move", values.get("move", {}), MOVE_KEYS)
    _unread_move_keys(
        r.source, f"{where}.move", own_move, {{**shared.move, **own_move}.get("shaper", Move.shaper)}
    )
    move_values = {**shared.move, **own_move}
    controller = (
        _controller(r, f"{where}.controller", values.get("controller"), plant)
        if "controller" in values
        else None
    )
    settings = {k: v for k, v in {**shared.top, **values}.items() if k in COMMON_KEYS}
    transfer = shared.transfer
    if "compensation" in values:
        transfer = _run_compensation(r, where, values["compensation"], transfer, shared.transfer_table)
    before = len(r.problems)
    _check_settings(r, where, settings, move_values, controller)
    move = r.build(f"{where}.move", lambda: Move(**move_values))
    if controller is None or move is None or len(r.problems) > before:
        return label, None
    scenario = r.build(
        where,
        lambda: Scenario(
            plant=plant,
            controller=controller,
            move=move,
            ship=shared.ship,
            payload_force=shared.payload_force,
            name=label or "",
            hardware=shared.hardware,
            transfer=transfer,
            **settings,
        ),
    )
    if scenario is None or not r.build(where, lambda: _probe(scenario)):
        return label, None
    _warn_of_late_events(r.source, scenario)
    return label, scenario


def _warn_of_late_events(source: str, scenario: Scenario) -> None:
    """Warns of a move or a switched payload force that starts at or after the run's end: it
    never acts in the run (not an error: a file may hold a run still, or be cut short on
    purpose)."""
    end = scenario.t0 + scenario.duration
    events = [("the move", scenario.move.start_time)] + [
        (f"the payload force's {type(f).__name__}", f.time) for f in forces.switched(scenario.payload_force)
    ]
    for what, time in events:
        if time >= end:
            # One warning for the runs that share it (the same text is shown once).
            warnings.warn(
                f"{source}: {what} starts at {time:g} s, at or after the run's end at {end:g} s: it never "
                "acts in the run",
                UserWarning,
                stacklevel=3,
            )


def _compensation(r: Reader, where: str, table: Any) -> Compensation | None:
    """A compensation table: start and ramp, and its motion reference units if any of their
    keys is given (``SENSING_KEYS``)."""
    c = r.fields(where, table, COMPENSATION_KEYS, required=("start",))
    if "start" not in c:
        return None
    sensing = {k: c.pop(k) for k in list(c) if k in SENSING_KEYS}
    measured_by_units = bool(sensing)
    units = {
        unit: [sensing.pop(f"{unit}_{kind}", (0.0,) * 9) for kind in ("noise_std", "bias", "resolution")]
        for unit in ("crane", "second")
    }

    def make() -> Compensation:
        measured = None
        if measured_by_units:
            channels = {
                unit: tuple(SensorChannel(n, b, q) for n, b, q in zip(*cols, strict=True))
                for unit, cols in units.items()
            }
            measured = MotionSensing(crane=channels["crane"], second=channels["second"], **sensing)
        return Compensation(**c, sensing=measured)

    made: Compensation | None = r.build(where, make)
    return made


def _run_compensation(
    r: Reader, where: str, value: Any, transfer: Transfer | None, transfer_table: bool
) -> Transfer | None:
    """A run's ``compensation``: a table (start, ramp) or false, in place of [transfer]'s. Its
    own problems are reported even when [transfer] has some (``transfer_table``: the file has
    the section, whose problems are reported where it is read)."""
    if value is not False and not isinstance(value, dict):
        r.add(f"{where}.compensation = {value!r}: must be a table (start, ramp) or false")
        return transfer
    made = None if value is False else _compensation(r, f"{where}.compensation", value)
    if transfer is None:
        if not transfer_table:
            r.add(f"{where}.compensation needs a [transfer] section (the landing it compensates for)")
        return None
    if value is False:
        return dataclasses.replace(transfer, compensation=None)
    return transfer if made is None else dataclasses.replace(transfer, compensation=made)


def load_scenario(path: str | Path, overrides: dict[str, Any] | None = None) -> Experiment:
    """Reads and validates a scenario file. ``overrides`` replaces top-level settings (the CLI's
    ``--quick`` shortens ``duration`` this way).

    Raises
    ------
    ScenarioError
        With every problem of the file, one per line.
    """
    path = Path(path)
    data = read_toml(path, "scenario")
    data.update(overrides or {})
    return load_document(data, str(path), path.parent, path.stem)


def read_toml(path: Path, what: str) -> dict[str, Any]:
    """A TOML file's contents; ScenarioError if it is missing or not TOML."""
    source = str(path)
    if not path.is_file():
        loop = path.is_symlink() and not path.exists()
        raise ScenarioError(
            source,
            [
                f"the {what} file {'is a symbolic link that leads nowhere (or in a loop)' if loop else 'does not exist'}"
            ],
        )
    try:
        data: dict[str, Any] = tomllib.loads(path.read_text(encoding="utf-8"))
        return data
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise ScenarioError(source, [f"not valid TOML: {e}"]) from None
    except RecursionError:
        raise ScenarioError(
            source, ["its tables or arrays are nested too deeply to read (a scenario needs a few levels)"]
        ) from None
    except OSError as e:
        raise ScenarioError(source, [f"cannot be read: {e.strerror or e}"]) from None


def file_path(folder: Path, name: str) -> Path:
    """``folder / name`` with its symbolic links resolved where they lead (a link loop is left
    as it is, and then is not a file)."""
    return Path(os.path.realpath(folder / name))


def load_document(
    data: dict[str, Any], source: str, folder: Path, name: str, unlisted: frozenset[str] = frozenset()
) -> Experiment:
    """:func:`load_scenario` of a document already read: ``source`` names it in messages,
    ``folder`` is where its relative file names point. A campaign loads each of its runs'
    documents this way, with the keys its axes may not vary ``unlisted`` (left out of an
    unknown key's list of the keys allowed).

    Raises
    ------
    ScenarioError
        With every problem of the document, one per line.
    """
    r = Reader(source, unlisted)
    if "campaign" in data:
        # A campaign file given where a scenario is read: say which command runs it.
        r.add(
            "this is a campaign file (it has a [campaign] table): run it with `offshore-crane campaign FILE`"
        )
        data = {k: v for k, v in data.items() if k != "campaign"}
    top = r.fields("", {k: v for k, v in data.items() if k not in TOP_TABLES}, TOP_KEYS)
    plant = _plant(r, "plant", data.get("plant", {}), CraneParams())
    move_values = r.fields("move", data.get("move", {}), MOVE_KEYS)
    ship = _ship(r, data.get("ship"), folder, plant.gravity)
    payload_force = _forces(r, data.get("payload_force"))
    paper = _paper_table(r, data.get("paper"))
    runs_raw = data.get("run")
    runs: list[tuple[str, Scenario]] = []
    if not isinstance(runs_raw, list) or not runs_raw:
        r.problems.append("at least one [[run]] is required")
        runs_raw = []
    labels: set[str] = set()
    transfer = _transfer(r, data.get("transfer"), ship, folder, plant.gravity)
    shared = _Shared(
        top,
        plant,
        move_values,
        ship,
        payload_force,
        _hardware(r, data.get("hardware")),
        transfer,
        "transfer" in data,
    )
    for i, run in enumerate(runs_raw):
        first_problem = len(r.problems)
        label, scenario = _run(r, i, run, shared, labels)
        if label is not None and scenario is not None:  # a run without a label is a problem
            runs.append((label, scenario))
        if label is not None:
            # Name the run in each of its problems by its label as well as its place.
            r.problems[first_problem:] = [f"{p} (run {label!r})" for p in r.problems[first_problem:]]
    # A shared move key is read if any run's shaper reads it (a run's own keys are its own).
    shapers = set()
    for run in runs_raw:
        own = run.get("move") if isinstance(run, dict) else None
        shaper = {**move_values, **(own if isinstance(own, dict) else {})}.get("shaper", Move.shaper)
        # A shaper that is not a name is the run's own problem, reported with its keys.
        if isinstance(shaper, str):
            shapers.add(shaper)
    if shapers:
        _unread_move_keys(source, "move", move_values, shapers)
    for label in paper or {}:
        if label not in labels:
            r.problems.append(
                f"paper.{label}: no [[run]] has this label (the runs: {', '.join(map(repr, sorted(labels)))})"
            )
    if r.problems:
        raise ScenarioError(source, r.problems)
    return Experiment(
        name=name,
        title=top.get("title", name),
        description=top.get("description", ""),
        runs=tuple(runs),
        figure=top.get("figure", name),
        ship_figure=top.get("ship_figure", ""),
        ship_title=top.get("ship_title", ""),
        paper_table=paper,
        source=source,
    )


def _check_settings(
    r: Reader, where: str, settings: dict[str, Any], move: dict[str, Any], controller: Any
) -> None:
    """The run's settings that only make sense together, checked before anything is built:
    a whole number of steps, a controller period that is a whole multiple of the step and
    only with sampled control, no controller settings for an open-loop run, a transport no
    shorter than one step."""
    duration = settings.get("duration", Scenario.duration)
    dt = settings.get("dt", Scenario.dt)
    period = settings.get("control_period")
    mode = settings.get("control_mode", Scenario.control_mode)
    steps = duration / dt
    if not math.isfinite(steps):
        r.problems.append(f"{where}: duration = {duration!r} s is too many steps of dt = {dt!r} s to count")
    elif abs(steps - round(steps)) > 1e-9 * steps:
        r.problems.append(f"{where}: duration = {duration!r} s is not a whole number of steps dt = {dt!r} s")
    elif round(steps) < 1:
        r.problems.append(f"{where}: duration = {duration!r} s is shorter than one step dt = {dt!r} s")
    if isinstance(controller, OpenLoop):
        for key in ("control_period", "control_mode"):
            if key in settings:
                r.problems.append(
                    f"{where}: {key} = {settings[key]!r} is not allowed for an open-loop run (it has no controller): remove it"
                )
    elif mode == "continuous" and period is not None:
        r.problems.append(
            f"{where}: control_period = {period!r} s is not allowed with control_mode = 'continuous' (the law then runs "
            "at every RK4 stage): remove one of them"
        )
    elif period is not None:
        ratio = period / dt
        if not math.isfinite(ratio) or round(ratio) < 1 or abs(ratio - round(ratio)) > 1e-9 * ratio:
            r.problems.append(
                f"{where}: control_period = {period!r} s is not allowed: must be a whole multiple of dt = {dt!r} s"
            )
    transport = move.get("duration", Move.duration)
    if transport < dt:
        r.problems.append(
            f"{where}: move.duration = {transport!r} s is not allowed: must be at least one step dt = {dt!r} s "
            "(a shorter transport is a jump the integrator does not resolve)"
        )


def _probe(s: Scenario) -> bool:
    """Plans the move, samples it and the disturbances at the run's first, middle and last
    times, and evaluates the controller once at the start: a value that cannot run is then
    found while loading. Raises InvalidInputError; True if all is well."""
    times = s.t0 + np.array([0.0, 0.5, 1.0]) * s.duration
    with np.errstate(all="ignore"):
        reference = s.planned.sample(times)
        planned = (
            ("position", reference.position),
            ("velocity", reference.velocity),
            ("acceleration", reference.acceleration),
        )
        for name, v in planned:
            if not np.all(np.isfinite(v)):
                raise InvalidInputError(
                    f"the planned reference's {name} is not finite: move.start, move.target, move.duration or "
                    "move.start_time are too extreme for floating point"
                )
        # A file's ship and payload force are signal objects (or None), with .sample(t).
        signals: tuple[tuple[str, Any, int], ...] = (
            ("ship", s.ship, 9),
            ("payload_force", s.payload_force, 3),
        )
        for name, source, width in signals:
            if source is not None:
                sampled = np.asarray(source.sample(times), dtype=float)
                if sampled.shape != (3, width) or not np.all(np.isfinite(sampled)):
                    raise InvalidInputError(
                        f"the [{name}] is not finite at the run's times: its values are too extreme for floating point"
                    )
    c = s.controller
    if is_core_controller(c):
        # The core's checks of the run's setup (the control period, the hardware against the
        # plant), then one evaluation of the law at the start.
        law = c.core(s.plant)
        _core.check_run(control=s.core_control(), plant=s.plant, dt=s.dt)
        q0 = s.initial_q
        rows = np.stack([reference.position[0], reference.velocity[0], reference.acceleration[0]])
        if s.control_every:
            law.sample(float(s.t0), q0, np.zeros(5), rows, s.control_every * s.dt, None)
        else:
            law.evaluate(float(s.t0), q0, np.zeros(5), rows, None)
    return True


def shipped_scenarios() -> list[Path]:
    """Every shipped scenario file: the paper's experiments (:func:`paper_scenarios`) and the
    ones beyond the paper (a ship-to-ship landing)."""
    return sorted(SCENARIO_DIR.glob("*.toml"))


def paper_scenarios() -> list[Path]:
    """The scenario files of the paper's experiments, in the order ``reproduce`` runs them: the
    shipped ones without a [transfer] (the paper lands its load on its own deck)."""
    return [p for p in shipped_scenarios() if "transfer" not in read_toml(p, "scenario")]
