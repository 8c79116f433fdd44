"""What an episode of the crane environment is: a scenario drawn from ranges, and the
settings that turn actions into forces and score them. Nothing here needs Gymnasium.

An episode is one transport of the planned move on a ship in an irregular sea. At each reset
the environment draws from :class:`EpisodeRanges`, with the environment's random generator:

* the sea: significant height Hs, peak period Tp, the mean wave heading (JONSWAP spectrum,
  ``gamma``, long-crested, through the vessel's RAOs) and the seed of its components;
* the payload mass (the plant's, and the base controller's model unless it has its own);
* the rope length at the start and at the target of the move.

Each range is a pair ``(low, high)`` drawn uniformly; ``low == high`` fixes the value. The rest
of the episode (crane, move in x and y, controller, control period, time limit) is the
``base`` scenario's.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._checks import real
from .._core import InvalidInputError
from ..control import TPSMC
from ..runs import describe
from ..scenario import Scenario
from ..sea import DEFAULT_VESSEL, SeaState, sea_state_waves, ship_motion
from ..trajectory import Move

__all__ = [
    "EpisodeRanges",
    "RewardWeights",
    "ActionSettings",
    "ObservationSettings",
    "OBSERVATION_BOUND",
    "default_scenario",
    "draw_scenario",
    "episode",
    "real_array",
]


def _pair(name: str, value: Any, lo: float, hi: float, strict: bool, unit: str) -> tuple[float, float]:
    try:
        a, b = value
    except (TypeError, ValueError):
        raise InvalidInputError(
            f"{name} = {value!r} is not allowed: must be a pair (low, high) in {unit}"
        ) from None
    a, b = (real(name, v, unit) for v in (a, b))
    ok = a <= b and (a > lo if strict else a >= lo) and b <= hi
    if not ok:
        bound = f"> {lo:g}" if strict else f">= {lo:g}"
        upper = f", high <= {hi:g}" if np.isfinite(hi) else ""
        raise InvalidInputError(
            f"{name} = {value!r} is not allowed: must be finite, low <= high, low {bound}{upper} ({unit})"
        )
    return (a, b)


@dataclass(frozen=True)
class EpisodeRanges:
    """The ranges an episode is drawn from (uniformly; ``(v, v)`` fixes a value).

    Parameters
    ----------
    hs : (float, float)
        Significant wave height, m (> 0). Default: Sea States III and IV (0.5 to 2.5 m).
    tp : (float, float)
        Peak period, s (> 0).
    heading_deg : (float, float)
        Mean wave heading from the bow, degrees.
    payload_mass : (float, float)
        kg (> 0, at most 1e6: a 1000 t load; the heaviest containers are 36 t).
    start_rope : (float, float)
        Rope length at the start of the move, m (1e-6, where the model is singular, to 1000).
    target_rope : (float, float)
        Rope length at its target, m (1e-6 to 1000).
    gamma : float
        JONSWAP peak enhancement.
    n_components : int
        Wave components of the sea (>= 1).
    """

    hs: tuple[float, float] = (0.5, 2.5)
    tp: tuple[float, float] = (6.0, 10.0)
    heading_deg: tuple[float, float] = (60.0, 120.0)
    payload_mass: tuple[float, float] = (15000.0, 25000.0)
    start_rope: tuple[float, float] = (9.0, 11.0)
    target_rope: tuple[float, float] = (7.0, 9.0)
    gamma: float = 3.3
    n_components: int = 200

    def __post_init__(self) -> None:
        # The same bounds as a scenario file's [ship] and [plant] (docs/scenarios.md).
        bounds = {
            "hs": (0.0, 30.0, True, "m"),
            "tp": (1.0, 40.0, False, "s"),
            "heading_deg": (-np.inf, np.inf, False, "degrees"),
            "payload_mass": (0.0, 1e6, True, "kg"),
            "start_rope": (1e-6, 1000.0, False, "m"),
            "target_rope": (1e-6, 1000.0, False, "m"),
        }
        for name, (lo, hi, strict, unit) in bounds.items():
            object.__setattr__(self, name, _pair(f"ranges.{name}", getattr(self, name), lo, hi, strict, unit))
        if not 1 <= real("ranges.gamma", self.gamma, "1 to 7") <= 7:
            raise InvalidInputError(
                f"ranges.gamma = {self.gamma!r} is not allowed: must be from 1 to 7 (JONSWAP)"
            )
        n = self.n_components
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or not 1 <= n <= 100_000:
            raise InvalidInputError(
                f"ranges.n_components = {n!r} is not allowed: must be an integer from 1 to 100000"
            )


@dataclass(frozen=True)
class RewardWeights:
    """The reward of one control period of length T (a time integral, so the return does not
    depend on the period)::

        r = -T (tracking |p - p_ref|^2 + sway (delta^2 + theta^2) + effort |a|^2)
            + arrival      (once, when the crane has arrived and settled: the episode ends)
            - divergence   (once, when the plant diverges: the episode ends)

    ``p = [x, y, l]`` and ``p_ref`` the planned reference at the period's end, ``a`` the
    action in [-1, 1]^3. All weights >= 0.
    """

    tracking: float = 1.0
    sway: float = 100.0
    effort: float = 0.01
    arrival: float = 10.0
    divergence: float = 100.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = real(f"reward.{f.name}", getattr(self, f.name), "reward units")
            if v < 0:
                raise InvalidInputError(f"reward.{f.name} = {v!r} is not allowed: must be >= 0")

    def vector(self) -> np.ndarray:
        return np.array([self.tracking, self.sway, self.effort, self.arrival, self.divergence], dtype=float)


@dataclass(frozen=True)
class ActionSettings:
    """How an action in [-1, 1]^3 becomes the drive forces [fx, fy, fl].

    Parameters
    ----------
    mode : str
        "residual": added to the base controller's force (the ``base`` scenario's TP-SMC,
        ASMC or TP-PD); "force": the whole force, no base controller.
    scale : 3 floats
        N per unit action. Defaults: 5 kN on x and y, 20 kN on the hoist as a residual; 50 kN on
        x and y and 400 kN on the hoist (which must carry m g, about 196 kN for 20 t) as forces.
    """

    mode: str = "residual"
    scale: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        if self.mode not in ("residual", "force"):
            raise InvalidInputError(
                f"action mode = {self.mode!r} is not allowed: must be 'residual' or 'force'"
            )
        scale = self.scale
        if scale is None:
            scale = (5e3, 5e3, 2e4) if self.mode == "residual" else (5e4, 5e4, 4e5)
        try:
            s = np.asarray(scale, dtype=float)
        except (TypeError, ValueError):
            s = np.full(1, np.nan)
        if s.shape != (3,) or not np.all(np.isfinite(s) & (s > 0)):
            raise InvalidInputError(
                f"action scale = {self.scale!r} is not allowed: must be 3 finite numbers > 0 (N)"
            )
        object.__setattr__(self, "scale", tuple(float(v) for v in s))


FLOAT64 = np.dtype(np.float64)


def real_array(name: str, value: Any) -> np.ndarray:
    """``value`` as a float64 array if it holds real numbers (bools and integers included);
    complex numbers, strings and objects are refused rather than cast (numpy would drop an
    imaginary part with only a warning)."""
    if type(value) is np.ndarray and value.dtype is FLOAT64:  # the fast path of every step
        return value
    try:
        a = np.asarray(value)
    except (TypeError, ValueError):
        a = np.asarray(None)
    if a.dtype.kind not in "biuf":
        raise InvalidInputError(f"{name} = {value!r} is not allowed: must hold real numbers")
    return a.astype(np.float64)


DEFAULT_CONTROL_PERIOD = 0.05
"""The default episode's control period, s: one step is 50 RK4 steps of 1 ms, an episode of
30 s is 600 steps, and the 10 m pendulum's period (6.3 s) some 130: a horizon a learner can
span (TP-SMC sampled at 20 Hz places the load as it does at 1 kHz, docs/learning.md)."""


def default_scenario() -> Scenario:
    """The base of an episode: the paper's crane and move (Table 1, ZVD) under TP-SMC with a
    motion reference unit, integrated at 1 ms and controlled every 50 ms
    (:data:`DEFAULT_CONTROL_PERIOD`), for at most 30 s."""
    return Scenario(
        controller=TPSMC(),
        move=Move(),
        duration=30.0,
        dt=1e-3,
        control_period=DEFAULT_CONTROL_PERIOD,
        motion_reference_unit=True,
    )


OBSERVATION_BOUND = 1e6
"""The bound of every observation but the sway angles (which lie within (-pi/2, pi/2), where the
model is defined): positions in m, rates in m/s and rad/s, accelerations in m/s^2. No run that has
not diverged comes near it (the largest forces move the 26 t load some 7 km in 30 s); it is
finite so that learners and Gymnasium's checker can scale the observations."""


@dataclass(frozen=True)
class ObservationSettings:
    """What an observation holds and in which type.

    Parameters
    ----------
    dtype : "float64" or "float32"
        The observations' type (the physics is float64 either way; float32 is the learners'
        usual type, rounded once per observation).
    relative : bool
        If True, the actuated coordinates and their rates are given relative to the planned
        reference (``q[:3] - p_ref``, ``qd[:3] - v_ref``): what a tracking policy acts on. The
        reference itself stays in the observation (it tells the phase of the move).
    """

    dtype: str = "float64"
    relative: bool = False

    def __post_init__(self) -> None:
        if self.dtype not in ("float64", "float32"):
            raise InvalidInputError(
                f"observation.dtype = {self.dtype!r} is not allowed: must be 'float64' or 'float32'"
            )
        if not isinstance(self.relative, bool):
            raise InvalidInputError(
                f"observation.relative = {self.relative!r} is not allowed: must be True or False"
            )

    def bounds(self, size: int) -> tuple[np.ndarray, np.ndarray]:
        """The observation space's low and high of an observation of ``size`` values."""
        high = np.full(size, OBSERVATION_BOUND)
        high[3:5] = np.pi / 2
        if self.relative:
            high[[0, 1, 2, 5, 6, 7]] = 2 * OBSERVATION_BOUND  # a difference of two bounded values
        low = -high
        low[2] = -2 * OBSERVATION_BOUND if self.relative else 0.0  # a rope length is > 0
        return low.astype(self.dtype), high.astype(self.dtype)

    def convert(self, raw: np.ndarray) -> np.ndarray:
        """The core's observations (the last axis: q, qd, the reference, the ship) as asked."""
        if self.relative:
            raw = raw.copy()
            raw[..., 0:3] -= raw[..., 10:13]
            raw[..., 5:8] -= raw[..., 13:16]
        return raw if self.dtype == "float64" else raw.astype(np.float32)


def draw_scenario(base: Scenario, ranges: EpisodeRanges, rng: np.random.Generator) -> Scenario:
    """The episode's scenario: the base with a sea, a payload mass and rope lengths drawn from
    ``ranges`` with ``rng`` (in this order: Hs, Tp, heading, sea seed, mass, start and target
    rope), metrics only."""

    def uniform(pair: tuple[float, float]) -> float:
        # Drawn even when low == high (it then returns low), so that fixing one range leaves
        # every other draw of a seed as it was: ablations stay paired.
        return float(rng.uniform(pair[0], pair[1]))

    hs, tp, heading = uniform(ranges.hs), uniform(ranges.tp), uniform(ranges.heading_deg)
    seed = int(rng.integers(0, 2**63 - 1))
    mass = uniform(ranges.payload_mass)
    start_rope, target_rope = uniform(ranges.start_rope), uniform(ranges.target_rope)
    plant = base.plant.replace(payload_mass=mass)
    sea = SeaState(-1, "JONSWAP", (hs, hs), hs, tp)
    waves = sea_state_waves(sea, seed, ranges.gamma, ranges.n_components, heading, gravity=plant.gravity)
    move = base.move
    start = (move.start[0], move.start[1], start_rope)
    target = (move.target[0], move.target[1], target_rope)
    # A controller with a model of its own keeps believing in it; one without uses the plant's.
    return base.replace(
        plant=plant,
        move=dataclasses.replace(move, start=start, target=target),
        ship=ship_motion(waves, DEFAULT_VESSEL),
        record_every=0,
        name=f"episode Hs={hs:.3g} m Tp={tp:.3g} s heading={heading:.4g} deg seed={seed}",
    )


def check_ranges(
    base: Scenario, ranges: EpisodeRanges, action: ActionSettings, reward: RewardWeights, settle_time: float
) -> None:
    """Refuses, when the environment is made, ranges whose episodes cannot run: the episodes
    at the ranges' lows and at their highs are made and stepped once with a zero action, and
    must give a finite observation and reward (a safety net behind the ranges' own bounds: a rope
    of 1e200 m, before they had an upper bound, gave a reward of -inf at every step)."""
    rng = np.random.default_rng(0)
    for corner, pick in (("lows", 0), ("highs", 1)):
        corners: dict[str, Any] = {name: (getattr(ranges, name)[pick],) * 2 for name in RANGE_NAMES}
        fixed = dataclasses.replace(ranges, **corners)
        values = ", ".join(f"{name} = {getattr(fixed, name)[0]!r}" for name in RANGE_NAMES)
        e = episode(draw_scenario(base, fixed, rng), action, reward, settle_time)  # names what cannot start
        first = e.observation()
        obs, r, terminated, _ = e.step(np.zeros(3))
        if not (np.all(np.isfinite(first)) and np.all(np.isfinite(obs)) and np.isfinite(r)) or (
            terminated and e.status == "diverged"
        ):
            raise InvalidInputError(
                f"ranges: the episode at the ranges' {corner} ({values}) does not run: its first step gave reward {r!r}"
                f"{' and diverged: ' + e.message if e.status == 'diverged' else ''}; narrow the ranges"
            )


RANGE_NAMES = ("hs", "tp", "heading_deg", "payload_mass", "start_rope", "target_rope")


def episode(scenario: Scenario, action: ActionSettings, reward: RewardWeights, settle_time: float) -> Any:
    """The core's :class:`~offshore_crane._core.Episode` of a scenario (checked completely); an
    episode that cannot start names the values it was drawn with."""
    from .._core import Episode

    try:
        description = describe(scenario)
    except InvalidInputError as e:
        s = scenario
        raise type(e)(
            f"ranges: the episode drawn ({s.name}, payload_mass = {s.plant.payload_mass!r}, start_rope = "
            f"{s.move.start[2]!r}, target_rope = {s.move.target[2]!r}) cannot start: {e}; narrow the ranges"
        ) from None
    return Episode(
        description,
        residual=action.mode == "residual",
        action_scale=np.asarray(action.scale, dtype=float),
        reward=reward.vector(),
        settle_time=float(settle_time),
    )
