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
from dataclasses import dataclass
from typing import Any

from . import _core
from ._checks import positive
from .errors import InvalidInputError
from .sea.two_vessels import LandingPoint, MeasuredLandingPoint

__all__ = [
    "Transfer",
    "Compensation",
    "Touchdown",
    "LandingReport",
    "LANDING_METRICS",
    "LANDING_METRIC_UNITS",
    "STANDARD_CONTAINER_HEIGHT",
]

STANDARD_CONTAINER_HEIGHT = 2.591
"""A standard ISO container's height, m (8 ft 6 in)."""

ON_TOUCHDOWN = ("end", "hold")

LANDING_METRICS = ("touchdown_time", "touchdown_speed", "touchdown_offset", "deck_velocity", "bounce")
"""The columns a landing adds to a campaign's runs: when the box touched down (s), its closing
speed on the deck (m/s, positive), how far from the landing point (m, horizontal), the deck's
vertical velocity then (m/s, positive rising), and whether it bounced (1: a re-lift and a
re-contact followed, in a held run; 0 otherwise). NaN where it never touched down."""

LANDING_METRIC_UNITS = {
    "touchdown_time": "s",
    "touchdown_speed": "m/s",
    "touchdown_offset": "m",
    "deck_velocity": "m/s",
    "bounce": "1",
}
"""The unit of each of :data:`LANDING_METRICS`."""


@dataclass(frozen=True)
class Compensation:
    """Relative-motion compensation: from ``start`` (s) the hoist follows the landing point's
    heave relative to the trolley, blended in over ``ramp`` s
    (:func:`offshore_crane.transfer.compensated_reference`)."""

    start: float
    ramp: float = 3.0

    def __post_init__(self) -> None:
        if (
            isinstance(self.start, bool)
            or not isinstance(self.start, (int, float))
            or not math.isfinite(self.start)
        ):
            raise InvalidInputError(
                f"compensation.start = {self.start!r} is not allowed: must be a finite time (s)"
            )
        object.__setattr__(self, "start", float(self.start))
        object.__setattr__(self, "ramp", positive("compensation.ramp", self.ramp, "s"))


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
            self, "container_height", positive("transfer.container_height", self.container_height, "m")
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
    met the deck), and in a held run ``relift_time`` (when the deck fell away from the box, s)
    and ``recontact`` (the touchdown after it: a bounce)."""

    touchdown: Touchdown | None
    relift_time: float | None = None
    recontact: Touchdown | None = None

    @property
    def bounced(self) -> bool:
        """Whether the box left the deck after touching down and met it again."""
        return self.recontact is not None

    @classmethod
    def from_core(
        cls, found: tuple[dict[str, Any] | None, float | None, dict[str, Any] | None]
    ) -> LandingReport:
        """From the core's ``(touchdown, relift_time, recontact)``."""
        first, relift, again = found
        return cls(
            touchdown=None if first is None else Touchdown.from_core(first),
            relift_time=None if relift is None else float(relift),
            recontact=None if again is None else Touchdown.from_core(again),
        )

    def metrics(self) -> dict[str, float]:
        """The :data:`LANDING_METRICS` of this landing (NaN where it never touched down)."""
        t = self.touchdown
        if t is None:
            return dict.fromkeys(LANDING_METRICS, math.nan)
        return {
            "touchdown_time": t.time,
            "touchdown_speed": t.closing_speed,
            "touchdown_offset": math.hypot(*t.offset),
            "deck_velocity": t.deck_velocity,
            "bounce": float(self.bounced),
        }
