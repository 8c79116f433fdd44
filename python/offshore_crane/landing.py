"""A container transfer to a second vessel, as a scenario describes it, and what the run found
(``docs/transfer.md``).

:class:`Transfer` is a scenario's ``transfer``: the landing point on the second vessel's deck
(:class:`~offshore_crane.sea.LandingPoint` in the crane ship's waves, or
:class:`~offshore_crane.sea.MeasuredLandingPoint` from a measured record), the container's
height, what the run does at touchdown, and whether the hoist compensates the deck's heave
relative to the trolley (:class:`Compensation`). The core watches the landing inside the run
(``touchdown::LandingWatch``): it locates the touchdown in its step and ends the run there
(status ``"landed"``), or holds on and looks for a bounce. :class:`LandingReport` is what it
found, on :attr:`SimulationResult.landing <offshore_crane.SimulationResult.landing>`.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from . import _core
from ._checks import real
from .errors import InvalidInputError
from .hardware import EXACT, SensorChannel
from .sea.two_vessels import LandingPoint, MeasuredLandingPoint

__all__ = [
    "Transfer",
    "Compensation",
    "MotionSensing",
    "Touchdown",
    "LandingReport",
    "LANDING_METRICS",
    "LANDING_METRIC_UNITS",
    "STANDARD_CONTAINER_HEIGHT",
]

STANDARD_CONTAINER_HEIGHT = 2.591
"""A standard ISO container's height, m (8 ft 6 in)."""

ON_TOUCHDOWN = ("end", "hold")

LANDING_METRICS = (
    "touchdown_time",
    "touchdown_speed",
    "touchdown_offset",
    "deck_velocity",
    "relift_time",
    "bounce",
)
"""The columns a landing adds to a campaign's runs: when the box touched down (s), its closing
speed on the deck (m/s, positive), how far from the landing point (m, horizontal), the deck's
vertical velocity then (m/s, positive rising), and in a held run when the deck fell away from
the box (s; NaN if it did not) and whether it bounced (1: a re-contact followed the re-lift
within the run, 0: none). NaN where it never touched down; ``relift_time`` and ``bounce`` NaN in
a run that ends at touchdown (nothing after it was looked at)."""

LANDING_METRIC_UNITS = {
    "touchdown_time": "s",
    "touchdown_speed": "m/s",
    "touchdown_offset": "m",
    "deck_velocity": "m/s",
    "relift_time": "s",
    "bounce": "1",
}
"""The unit of each of :data:`LANDING_METRICS`."""


def _channels(name: str, values: Sequence[SensorChannel]) -> tuple[SensorChannel, ...]:
    try:
        items = tuple(values)
    except TypeError:
        items = ()
    if len(items) != 9 or not all(isinstance(c, SensorChannel) for c in items):
        raise InvalidInputError(
            f"{name} = {values!r} is not allowed: must be 9 SensorChannel (z, dz, ddz, phi, dphi, ddphi, psi, dpsi, ddpsi)"
        )
    return items


def _time(name: str, value: Any) -> float:
    return real(name, value, "s")


@dataclass(frozen=True)
class MotionSensing:
    """How a compensation measures the two vessels: a motion reference unit on each, ``crane``
    on the crane ship and ``second`` on the second vessel (9
    :class:`~offshore_crane.hardware.SensorChannel` each, ``[z, dz, ddz, phi, dphi, ddphi, psi,
    dpsi, ddpsi]``: the hardware's sensor model, bias, noise and resolution, the noise from
    ``seed``), read every ``period`` s (default: the controller's period; a whole multiple of
    it) and ``delay`` s late (the link's latency; a whole multiple of ``period``). The hoist's
    reference holds the compensation computed from the last reading until the next, or, with
    ``predict``, extrapolates it from the instant it was measured to now by its measured rate
    and acceleration (``d + tau d' + tau^2 d'' / 2``: the delay and the hold bridged by a
    second-order Taylor step)."""

    crane: tuple[SensorChannel, ...] = (EXACT,) * 9
    second: tuple[SensorChannel, ...] = (EXACT,) * 9
    delay: float = 0.0
    period: float | None = None
    seed: int = 0
    predict: bool = False

    def __post_init__(self) -> None:
        if not isinstance(self.predict, bool):
            raise InvalidInputError(
                f"sensing.predict = {self.predict!r} is not allowed: must be True or False"
            )
        object.__setattr__(self, "crane", _channels("sensing.crane", self.crane))
        object.__setattr__(self, "second", _channels("sensing.second", self.second))
        delay = _time("sensing.delay", self.delay)
        if delay < 0:
            raise InvalidInputError(f"sensing.delay = {self.delay!r} is not allowed: must be >= 0 s")
        object.__setattr__(self, "delay", delay)
        if self.period is not None:
            object.__setattr__(self, "period", real("sensing.period", self.period, "s", positive=True))
        seed = self.seed
        if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or not 0 <= seed < 2**64:
            raise InvalidInputError(
                f"sensing.seed = {seed!r} is not allowed: must be an integer from 0 to 2^64 - 1"
            )
        object.__setattr__(self, "seed", int(seed))

    def schedule(self, control_period: float) -> tuple[int, int]:
        """Control periods per reading and readings of delay, for a controller sampled every
        ``control_period`` s: InvalidInputError unless ``period`` is a whole multiple of it and
        ``delay`` a whole multiple of ``period`` (to 1e-9 relative)."""
        period = control_period if self.period is None else self.period

        def whole(name: str, value: float, unit: float, of: str) -> int:
            n = round(value / unit)
            if abs(value - n * unit) > 1e-9 * max(unit, value):
                raise InvalidInputError(
                    f"sensing.{name} = {value!r} s is not allowed: must be a whole multiple of {of} ({unit!r} s)"
                )
            return n

        every = whole("period", period, control_period, "the control period")
        if every < 1:
            raise InvalidInputError(
                f"sensing.period = {period!r} s is not allowed: at least the control period ({control_period!r} s)"
            )
        return every, whole("delay", self.delay, period, "its period")

    @staticmethod
    def table(channels: tuple[SensorChannel, ...]) -> list[tuple[float, float, float]]:
        """A unit's channels as the core reads them: (noise_std, bias, resolution) rows."""
        return [(c.noise_std, c.bias, c.resolution) for c in channels]


@dataclass(frozen=True)
class Compensation:
    """Relative-motion compensation: from ``start`` (s) the hoist follows the landing point's
    heave relative to the trolley, blended in over ``ramp`` s
    (:func:`offshore_crane.transfer.compensated_reference`). Without ``sensing`` it knows both
    vessels' motions exactly and continuously (an upper bound); with a :class:`MotionSensing`
    it measures them through a motion reference unit on each, sampled and late."""

    start: float
    ramp: float = 3.0
    sensing: MotionSensing | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "start", _time("compensation.start", self.start))
        object.__setattr__(self, "ramp", real("compensation.ramp", self.ramp, "s", positive=True))
        if self.sensing is not None and not isinstance(self.sensing, MotionSensing):
            raise InvalidInputError(
                f"compensation.sensing = {self.sensing!r} is not allowed: must be a MotionSensing or None"
            )


@dataclass(frozen=True)
class Transfer:
    """A landing on the second vessel's deck, for a scenario's ``transfer``.

    ``point`` is where the box goes down; ``container_height`` how far its bottom is below
    the rope's end (m; default a standard 8 ft 6 in box); ``on_touchdown`` ``"end"`` (the run
    ends in the step it touched down: status ``"landed"``) or ``"hold"`` (the run goes on,
    and the core looks for a re-lift and a re-contact, a bounce: ``docs/transfer.md`` says
    what the model does and does not do after touchdown); ``compensation``, if given, makes
    the hoist follow the deck's relative heave (the reference the controller tracks)."""

    point: LandingPoint | MeasuredLandingPoint
    container_height: float = STANDARD_CONTAINER_HEIGHT
    on_touchdown: str = "end"
    compensation: Compensation | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.point, (LandingPoint, MeasuredLandingPoint)):
            raise InvalidInputError(
                f"transfer.point = {self.point!r} is not allowed: must be a sea.LandingPoint or sea.MeasuredLandingPoint"
            )
        object.__setattr__(
            self,
            "container_height",
            real("transfer.container_height", self.container_height, "m", positive=True),
        )
        if self.on_touchdown not in ON_TOUCHDOWN:
            raise InvalidInputError(
                f"transfer.on_touchdown = {self.on_touchdown!r} is not allowed: must be one of "
                + ", ".join(map(repr, ON_TOUCHDOWN))
            )
        if self.compensation is not None and not isinstance(self.compensation, Compensation):
            raise InvalidInputError(
                f"transfer.compensation = {self.compensation!r} is not allowed: must be a Compensation or None"
            )

    def core(self) -> _core.Landing:
        """The landing as the core's run watches it."""
        deck, lever = self.point.deck
        return _core.Landing(
            mean=self.point.mean_position,
            container_height=self.container_height,
            deck=deck,
            lever=lever,
            on_touchdown=self.on_touchdown,
        )


@dataclass(frozen=True)
class Touchdown:
    """The instant the container's bottom meets the deck, and the state then.

    ``relative_velocity`` is the container's vertical velocity minus the deck's (m/s, negative:
    closing); ``deck_velocity`` the deck's (positive: rising, the harder landing);
    ``offset`` the payload's horizontal position minus the landing point's (m, the crane ship's
    x and y) and ``horizontal_velocity`` its rate (m/s); ``sway`` and ``sway_rate``
    ``[delta, theta]`` and their rates (rad, rad/s; the rates between the step's end values)."""

    time: float
    relative_velocity: float
    deck_velocity: float
    offset: tuple[float, float]
    horizontal_velocity: tuple[float, float]
    sway: tuple[float, float]
    sway_rate: tuple[float, float]

    @property
    def deck_rising(self) -> bool:
        """Whether the deck was moving up at touchdown."""
        return self.deck_velocity > 0

    @property
    def closing_speed(self) -> float:
        """How fast the box and the deck met, m/s (positive)."""
        return -self.relative_velocity

    @classmethod
    def from_core(cls, d: dict[str, Any]) -> Touchdown:
        """From the core's dict of a contact."""
        return cls(
            time=float(d["time"]),
            relative_velocity=float(d["relative_velocity"]),
            deck_velocity=float(d["deck_velocity"]),
            offset=(float(d["offset"][0]), float(d["offset"][1])),
            horizontal_velocity=(float(d["horizontal_velocity"][0]), float(d["horizontal_velocity"][1])),
            sway=(float(d["sway"][0]), float(d["sway"][1])),
            sway_rate=(float(d["sway_rate"][0]), float(d["sway_rate"][1])),
        )


@dataclass(frozen=True)
class LandingReport:
    """What the core's landing watch found: the first ``touchdown`` (None if the box never
    met the deck), and in a held run (``held``) ``relift_time`` (when the deck fell away from
    the box, s) and ``recontact`` (the touchdown after it: a bounce)."""

    touchdown: Touchdown | None
    relift_time: float | None = None
    recontact: Touchdown | None = None
    held: bool = False

    @property
    def bounced(self) -> bool:
        """Whether the box left the deck after touching down and met it again."""
        return self.recontact is not None

    @classmethod
    def from_core(
        cls, found: tuple[dict[str, Any] | None, float | None, dict[str, Any] | None], held: bool = False
    ) -> LandingReport:
        """From the core's ``(touchdown, relift_time, recontact)`` of a run that ended at
        touchdown or, ``held``, went on."""
        first, relift, again = found
        return cls(
            touchdown=None if first is None else Touchdown.from_core(first),
            relift_time=None if relift is None else float(relift),
            recontact=None if again is None else Touchdown.from_core(again),
            held=held,
        )

    def metrics(self) -> dict[str, float]:
        """The :data:`LANDING_METRICS` of this landing (NaN where it never touched down, and
        for what a run that ended at touchdown did not look at)."""
        t = self.touchdown
        if t is None:
            return dict.fromkeys(LANDING_METRICS, math.nan)
        return {
            "touchdown_time": t.time,
            "touchdown_speed": t.closing_speed,
            "touchdown_offset": math.hypot(*t.offset),
            "deck_velocity": t.deck_velocity,
            "relift_time": self.relift_time if self.held and self.relift_time is not None else math.nan,
            "bounce": float(self.bounced) if self.held else math.nan,
        }
