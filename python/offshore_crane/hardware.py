"""The crane's hardware beyond the ideal: drives, friction, delays and sensors (the paper's
future work). A :class:`Hardware` on a :class:`~offshore_crane.Scenario` puts them between the
controller and the plant, in the Rust core's sampled loop; the default is the ideal crane, and
every result is then what it was without.

* :class:`Drive` per axis (gantry, trolley, hoist): a force limit, a rate limit, a first-order
  lag and the drive's reflected inertia (a mass the axis must also accelerate); the first three
  discrete at the integrator step (the applied force is held over each RK4 step), so the
  limits hold exactly in the applied force. At the start a drive without lag and rate limit
  applies the first command (limited); one with either starts at 0 N on the gantry and trolley
  and at the first command on the hoist (a crane at rest already holds its load).
* :class:`Friction` on x, y, l: viscous ``c v`` and Coulomb ``F_c tanh(v / v_s)`` (a regularized
  sign that RK4 integrates without chattering; ``v_s`` must be at least ``F_c dt / m``).
* Delays of whole controller samples: the controller at sample k sees the sensors' reading of
  sample k - d_m, and the drives receive the command of sample k - d_a (before that, the first
  one). Given in seconds here, whole multiples of the control period; at most 511 samples.
* :class:`SensorChannel` per measured quantity: ``Q(true + bias + noise_std n)`` with n a seeded
  standard normal and Q the quantization to ``resolution``; the positions q, the rates qd and the
  motion reference unit's nine ship signals each have one. The controller sees only these. A
  reading outside the model's range (a rope length <= 0, |theta| >= pi/2 after noise or bias)
  stops the run there, as a divergence whose reason names the quantity as read; one at the
  first sample, before anything has run, is refused up front with the same words
  (``SingularStateError`` from ``simulate``; a row with status ``invalid`` in a campaign).

``docs/robustness.md`` measures what each does to TP-SMC, ASMC and TP-PD.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

from . import _core
from ._core import InvalidInputError

__all__ = ["Drive", "Friction", "SensorChannel", "Sensors", "Hardware", "MAX_DELAY_SAMPLES"]

MAX_DELAY_SAMPLES = 511
"""The longest delay, in controller samples (the core's ring buffers hold 512)."""


def _number(
    name: str, value: Any, *, lo: float = -math.inf, strict: bool = False, infinite: bool = False
) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InvalidInputError(f"{name} = {value!r} is not allowed: must be a number")
    v = float(value)
    if math.isnan(v) or (math.isinf(v) and not (infinite and v > 0)) or v < lo or (strict and v == lo):
        what = f"{'>' if strict else '>='} {lo:g}" if lo > -math.inf else "finite"
        raise InvalidInputError(
            f"{name} = {value!r} is not allowed: must be {what}{' (inf: no limit)' if infinite else ''}"
        )
    return v


def _tuple(name: str, values: Any, n: int, **kw: Any) -> tuple[float, ...]:
    try:
        items = list(values)
    except TypeError:
        items = None
    if items is None or len(items) != n:
        raise InvalidInputError(f"{name} = {values!r} is not allowed: must be {n} numbers")
    return tuple(_number(f"{name}[{i}]", v, **kw) for i, v in enumerate(items))


@dataclass(frozen=True)
class Drive:
    """One axis's drive: ``force_limit`` (N, > 0, inf: none), ``rate_limit`` (N/s, > 0, inf:
    none), ``time_constant`` of the first-order lag (s, >= 0, 0: none), and ``inertia``, the
    motor and gearbox reflected to the axis (kg, >= 0, added to the axis's mass)."""

    force_limit: float = math.inf
    rate_limit: float = math.inf
    time_constant: float = 0.0
    inertia: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "force_limit", _number("force_limit", self.force_limit, lo=0.0, strict=True, infinite=True)
        )
        object.__setattr__(
            self, "rate_limit", _number("rate_limit", self.rate_limit, lo=0.0, strict=True, infinite=True)
        )
        object.__setattr__(self, "time_constant", _number("time_constant", self.time_constant, lo=0.0))
        object.__setattr__(self, "inertia", _number("inertia", self.inertia, lo=0.0))


@dataclass(frozen=True)
class Friction:
    """Viscous ``c`` (N s/m) and Coulomb ``F_c`` (N) friction per axis x, y, l, the Coulomb part
    smoothed by ``tanh(v / smoothing_speed)`` (m/s)."""

    viscous: tuple[float, float, float] = (0.0, 0.0, 0.0)
    coulomb: tuple[float, float, float] = (0.0, 0.0, 0.0)
    smoothing_speed: float = 1e-3

    def __post_init__(self) -> None:
        object.__setattr__(self, "viscous", _tuple("friction.viscous", self.viscous, 3, lo=0.0))
        object.__setattr__(self, "coulomb", _tuple("friction.coulomb", self.coulomb, 3, lo=0.0))
        object.__setattr__(
            self,
            "smoothing_speed",
            _number("friction.smoothing_speed", self.smoothing_speed, lo=0.0, strict=True),
        )


@dataclass(frozen=True)
class SensorChannel:
    """One measured quantity: ``noise_std`` and ``bias`` in its unit, and the quantization
    ``resolution`` (0: none)."""

    noise_std: float = 0.0
    bias: float = 0.0
    resolution: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "noise_std", _number("noise_std", self.noise_std, lo=0.0))
        object.__setattr__(self, "bias", _number("bias", self.bias))
        object.__setattr__(self, "resolution", _number("resolution", self.resolution, lo=0.0))
        if 0 < self.resolution < 1e-12:
            raise InvalidInputError(
                f"resolution = {self.resolution!r} is not allowed: must be 0 (none) or at least 1e-12 (finer steps overflow)"
            )


EXACT = SensorChannel()


def _channels(name: str, values: Any, n: int) -> tuple[SensorChannel, ...]:
    try:
        items = tuple(values)
    except TypeError:
        items = ()
    if len(items) != n or not all(isinstance(c, SensorChannel) for c in items):
        raise InvalidInputError(f"{name} = {values!r} is not allowed: must be {n} SensorChannel")
    return items


@dataclass(frozen=True)
class Sensors:
    """The sensor of every measured quantity: ``position`` for q = [x, y, l, delta, theta],
    ``rate`` for qd, ``ship`` for the motion reference unit's [z, dz, ddz, phi, dphi, ddphi,
    psi, dpsi, ddpsi]; ``seed`` (an integer >= 0) for the noise."""

    position: tuple[SensorChannel, ...] = (EXACT,) * 5
    rate: tuple[SensorChannel, ...] = (EXACT,) * 5
    ship: tuple[SensorChannel, ...] = (EXACT,) * 9
    seed: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "position", _channels("sensors.position", self.position, 5))
        object.__setattr__(self, "rate", _channels("sensors.rate", self.rate, 5))
        object.__setattr__(self, "ship", _channels("sensors.ship", self.ship, 9))
        if (
            isinstance(self.seed, bool)
            or not isinstance(self.seed, numbers.Integral)
            or not 0 <= self.seed < 2**64
        ):
            raise InvalidInputError(
                f"sensors.seed = {self.seed!r} is not allowed: must be an integer from 0 to 2^64 - 1"
            )
        object.__setattr__(self, "seed", int(self.seed))

    @classmethod
    def sway_noise(cls, std: float, seed: int = 0) -> Sensors:
        """Exact sensors but for Gaussian noise of ``std`` rad on both sway angles."""
        noisy = SensorChannel(noise_std=std)
        return cls(position=(EXACT, EXACT, EXACT, noisy, noisy), seed=seed)


@dataclass(frozen=True)
class Hardware:
    """Drives, friction, delays and sensors; the default is the ideal crane.

    Parameters
    ----------
    drives : 3 Drive
        Gantry, trolley, hoist.
    friction : Friction
    measurement_delay, actuation_delay : float
        s, whole multiples of the scenario's control period (at most 511 of them).
    sensors : Sensors
    """

    drives: tuple[Drive, Drive, Drive] = (Drive(), Drive(), Drive())
    friction: Friction = field(default_factory=Friction)
    measurement_delay: float = 0.0
    actuation_delay: float = 0.0
    sensors: Sensors = field(default_factory=Sensors)

    def __post_init__(self) -> None:
        try:
            drives = tuple(self.drives)
        except TypeError:
            drives = ()
        if len(drives) != 3 or not all(isinstance(d, Drive) for d in drives):
            raise InvalidInputError(
                f"hardware.drives = {self.drives!r} is not allowed: must be 3 Drive (x, y, l)"
            )
        object.__setattr__(self, "drives", drives)
        if not isinstance(self.friction, Friction):
            raise InvalidInputError(
                f"hardware.friction = {self.friction!r} is not allowed: must be a Friction"
            )
        if not isinstance(self.sensors, Sensors):
            raise InvalidInputError(f"hardware.sensors = {self.sensors!r} is not allowed: must be a Sensors")
        for name in ("measurement_delay", "actuation_delay"):
            object.__setattr__(self, name, _number(f"hardware.{name}", getattr(self, name), lo=0.0))

    @cached_property
    def ideal(self) -> bool:
        """Whether nothing departs from the ideal crane (the noise seed of exact sensors and the
        smoothing speed of zero friction do not count, as in the core). Computed once: a
        scenario asks at every check."""
        f = self.friction
        return (
            self.drives == (Drive(),) * 3
            and f.viscous == (0.0,) * 3
            and f.coulomb == (0.0,) * 3
            and self.measurement_delay == 0
            and self.actuation_delay == 0
            and all(c == EXACT for c in self.sensors.position + self.sensors.rate + self.sensors.ship)
        )

    def samples(self, name: str, period: float) -> int:
        """A delay in whole controller samples of ``period`` s."""
        delay = getattr(self, name)
        ratio = delay / period
        n = round(ratio) if math.isfinite(ratio) and ratio <= MAX_DELAY_SAMPLES + 1 else MAX_DELAY_SAMPLES + 1
        if abs(ratio - n) > 1e-9 * max(ratio, 1.0) or n > MAX_DELAY_SAMPLES:
            raise InvalidInputError(
                f"hardware.{name} = {delay!r} s is not allowed: must be a whole multiple of the control period "
                f"{period!r} s, at most {MAX_DELAY_SAMPLES} of them"
            )
        return int(n)

    def core(self, period: float) -> _core.Hardware:
        """The core's :class:`~offshore_crane._core.Hardware`, for a controller sampled every
        ``period`` s (the delays in whole samples)."""
        return _core.Hardware(**self.spec(period))

    def spec(self, period: float) -> dict[str, Any]:
        """The hardware as the core's keywords, for a controller sampled every ``period`` s."""
        s = self.sensors

        def columns(channels: tuple[SensorChannel, ...], prefix: str) -> dict[str, list[float]]:
            return {
                f"{prefix}_noise_std": [c.noise_std for c in channels],
                f"{prefix}_bias": [c.bias for c in channels],
                f"{prefix}_resolution": [c.resolution for c in channels],
            }

        return {
            "force_limit": [d.force_limit for d in self.drives],
            "rate_limit": [d.rate_limit for d in self.drives],
            "time_constant": [d.time_constant for d in self.drives],
            "inertia": [d.inertia for d in self.drives],
            "viscous": list(self.friction.viscous),
            "coulomb": list(self.friction.coulomb),
            "smoothing_speed": self.friction.smoothing_speed,
            "measurement_delay_samples": self.samples("measurement_delay", period),
            "actuation_delay_samples": self.samples("actuation_delay", period),
            **columns(s.position, "position"),
            **columns(s.rate, "rate"),
            **columns(s.ship, "ship"),
            "seed": s.seed,
        }
