"""Forces on the payload in the inertial frame: impacts, steps, time series and wind.

Each force has ``sample(t) -> (len(t), 3)`` in newtons, which ``Scenario(payload_force=...)``
takes; forces add with ``+``. The core turns a payload force F into generalized forces
``J(q)^T F`` (``docs/model.md``).

The forces defined here also describe themselves to the Rust core (:meth:`PayloadForce.parts`),
which then generates them at every RK4 stage of a run; a force of your own that only has
``sample`` is sampled on the run's half-step grid in Python instead.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import portable
from ._checks import real
from ._core import ForcePart, InvalidInputError


def check_seed(seed: object) -> int:
    """A seed is an integer >= 0: a run must be fully determined by its description, so None
    (a fresh random draw each time) is refused."""
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise InvalidInputError(
            f"seed = {seed!r} is not allowed: must be an integer >= 0 (the same seed gives the same draw)"
        )
    return int(seed)


__all__ = [
    "impacts",
    "switched",
    "PayloadForce",
    "ImpactForce",
    "StepForce",
    "ForceSeries",
    "ForceSum",
    "WindForce",
    "kaimal_spectrum",
    "CONTAINER_20FT_SIDE_AREA",
]

CONTAINER_20FT_SIDE_AREA = 6.058 * 2.591
"""Side area of a 20 ft ISO container (6.058 m x 2.591 m), m^2."""


def _vector(name: str, value: Sequence[float]) -> np.ndarray:
    v = np.asarray(value, dtype=float)
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise InvalidInputError(
            f"{name} = {value!r} is not allowed: must be 3 finite components [Fx, Fy, Fz] in N"
        )
    return v


class PayloadForce(ABC):
    """Base of payload forces: ``sample(t)`` and addition."""

    @abstractmethod
    def sample(self, t: ArrayLike) -> np.ndarray:
        """The force at times t, shape (len(t), 3), N."""

    def parts(self) -> list[ForcePart] | None:
        """The force as parts the Rust core generates, or None if it can only be sampled."""
        return None

    def __add__(self, other: PayloadForce) -> ForceSum:
        if not isinstance(other, PayloadForce):
            return NotImplemented
        return ForceSum((self, other))


@dataclass(frozen=True)
class ImpactForce(PayloadForce):
    """A pulse of force on the payload (a collision, a gust) from ``time`` lasting
    ``duration`` s, with peak ``force`` (N, inertial frame).

    ``shape="half-sine"`` (default): ``F sin(pi (t - t0) / d)`` during the pulse, impulse
    ``2 F d / pi``; ``"rectangular"``: constant F, impulse ``F d``.
    """

    time: float
    duration: float
    force: Sequence[float]
    shape: str = "half-sine"

    def __post_init__(self) -> None:
        real("time", self.time, "s")
        real("duration", self.duration, "s", positive=True)
        object.__setattr__(self, "force", tuple(_vector("force", self.force)))
        if self.shape not in ("half-sine", "rectangular"):
            raise InvalidInputError(
                f"shape = {self.shape!r} is not allowed: must be half-sine or rectangular"
            )

    def parts(self) -> list[ForcePart]:
        return [ForcePart.pulse(self.time, self.duration, self.force, self.shape)]

    @property
    def impulse(self) -> np.ndarray:
        """The pulse's impulse, N s."""
        factor = 2 / np.pi if self.shape == "half-sine" else 1.0
        return np.asarray(factor * self.duration * np.asarray(self.force))

    def sample(self, t: ArrayLike) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        s = (t - self.time) / self.duration
        inside = (s >= 0) & (s <= 1)
        profile = np.where(inside, np.sin(np.pi * s) if self.shape == "half-sine" else 1.0, 0.0)
        return np.outer(profile, self.force)


@dataclass(frozen=True)
class StepForce(PayloadForce):
    """A force switched on at ``time`` and held (N)."""

    time: float
    force: Sequence[float]

    def __post_init__(self) -> None:
        real("time", self.time, "s")
        object.__setattr__(self, "force", tuple(_vector("force", self.force)))

    def parts(self) -> list[ForcePart]:
        return [ForcePart.step(self.time, self.force)]

    def sample(self, t: ArrayLike) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return np.outer((t >= self.time).astype(float), self.force)


@dataclass(frozen=True)
class ForceSeries(PayloadForce):
    """A force given as samples (times in s, forces (n, 3) in N), linearly interpolated.
    Sampling outside the series raises (nothing is extrapolated)."""

    times: np.ndarray
    forces: np.ndarray

    def __post_init__(self) -> None:
        t = np.asarray(self.times, dtype=float)
        f = np.asarray(self.forces, dtype=float)
        if t.ndim != 1 or len(t) < 2 or np.any(np.diff(t) <= 0) or not np.all(np.isfinite(t)):
            raise InvalidInputError("times must be finite, strictly increasing, at least two")
        if f.shape != (len(t), 3) or not np.all(np.isfinite(f)):
            raise InvalidInputError(f"forces must be finite with shape ({len(t)}, 3); got {f.shape}")
        object.__setattr__(self, "times", t)
        object.__setattr__(self, "forces", f)

    def parts(self) -> list[ForcePart]:
        return [ForcePart.series(self.times, self.forces)]

    def sample(self, t: ArrayLike) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if t.size and (t.min() < self.times[0] - 1e-12 or t.max() > self.times[-1] + 1e-12):
            raise InvalidInputError(
                f"the force series covers {self.times[0]:g} to {self.times[-1]:g} s; asked for {t.min():g} to {t.max():g} s"
            )
        return np.column_stack([np.interp(t, self.times, self.forces[:, j]) for j in range(3)])


@dataclass(frozen=True)
class ForceSum(PayloadForce):
    """The sum of several payload forces."""

    terms: tuple[PayloadForce, ...]

    def sample(self, t: ArrayLike) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return sum((p.sample(t) for p in self.terms), np.zeros((len(t), 3)))

    def parts(self) -> list[ForcePart] | None:
        """The parts of every term, or None if any term can only be sampled (then the whole
        sum is sampled)."""
        out: list[ForcePart] = []
        for term in self.terms:
            p = term.parts()
            if p is None:
                return None
            out.extend(p)
        return out


def kaimal_spectrum(frequency: ArrayLike, mean_speed: float, sigma: float, length_scale: float) -> np.ndarray:
    """Kaimal spectrum of the longitudinal turbulence (IEC 61400-1 ed. 3, annex B), one-sided
    in Hz: ``S(f) = 4 sigma^2 (L / U) / (1 + 6 f L / U)^(5/3)``, m^2/s^2 per Hz."""
    f = np.asarray(frequency, dtype=float)
    ratio = length_scale / mean_speed
    # offshore_crane.portable's power: the gusts decide a run and numpy's power is CPU-dispatched.
    return np.asarray(4 * (sigma * sigma) * ratio / portable.power(1 + 6 * f * ratio, 5 / 3))


@dataclass(frozen=True)
class WindForce(PayloadForce):
    """Wind drag on the container: mean wind plus turbulent gusts along it.

    The wind speed along the mean direction is ``U + u(t)``, with u a sum of sinusoids drawn
    from the Kaimal spectrum (:func:`kaimal_spectrum`; sigma = I U, length scale
    L = 8.1 Lambda with Lambda = 0.7 z below 60 m, IEC 61400-1) by the same random-bin method
    as the waves, seeded. The drag is quasi-steady on the wind alone,
    ``F = 1/2 rho C_d A |U + u| (U + u)`` along the wind, horizontal; the payload's own velocity
    (a few tenths of a m/s against a wind of metres per second) is neglected, which keeps the
    force a prescribed signal.

    Parameters
    ----------
    mean_speed : float
        U, m/s (> 0).
    direction_deg : float
        Direction the wind blows towards, degrees from the inertial x0 axis towards y0.
    turbulence_intensity : float
        I = sigma / U (default 0.12; 0 gives a steady wind).
    height : float
        Height of the payload above the sea, m, for the length scale.
    drag_coefficient, area : float
        C_d (default 1.2, a sharp-edged box) and the exposed area (default a 20 ft container's
        side), m^2.
    air_density : float
        rho, kg/m^3.
    seed : int
        Seed of the gusts.
    n_components : int
        Sinusoids between 0.002 and 2 Hz.
    """

    mean_speed: float
    direction_deg: float = 0.0
    turbulence_intensity: float = 0.12
    height: float = 20.0
    drag_coefficient: float = 1.2
    area: float = CONTAINER_20FT_SIDE_AREA
    air_density: float = 1.225
    seed: int = 0
    n_components: int = 300
    _gust: tuple[np.ndarray, np.ndarray, np.ndarray] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("mean_speed", "height", "drag_coefficient", "area", "air_density"):
            real(name, getattr(self, name), positive=True)
        real("direction_deg", self.direction_deg, "degrees")
        if not (np.isfinite(self.turbulence_intensity) and self.turbulence_intensity >= 0):
            raise InvalidInputError(
                f"turbulence_intensity = {self.turbulence_intensity!r} is not allowed: must be >= 0"
            )
        if (
            isinstance(self.n_components, bool)
            or not isinstance(self.n_components, (int, np.integer))
            or self.n_components < 1
        ):
            raise InvalidInputError(
                f"n_components = {self.n_components!r} is not allowed: must be an integer >= 1"
            )
        check_seed(self.seed)
        if self.mean_speed > 100.0:
            raise InvalidInputError(
                f"mean_speed = {self.mean_speed!r} m/s is not allowed: at most 100 m/s (a crane stops working at 20)"
            )
        rng = np.random.default_rng(self.seed)
        n = int(self.n_components)
        lo, hi = 0.002, 2.0
        width = (hi - lo) / n
        f = lo + width * (np.arange(n) + rng.uniform(size=n))
        phase = rng.uniform(0, 2 * np.pi, size=n)
        scale = 8.1 * (0.7 * min(self.height, 60.0))
        sigma = self.turbulence_intensity * self.mean_speed
        amp = np.sqrt(2 * kaimal_spectrum(f, self.mean_speed, sigma, scale) * width)
        object.__setattr__(self, "_gust", (2 * np.pi * f, amp, phase))

    def parts(self) -> list[ForcePart]:
        # a cos(w t + phi) = Re(a e^{i phi} e^{i w t}).
        omega, amp, phase = self._gust
        # offshore_crane.portable's sine and cosine: the gusts decide a run.
        real, imag = amp * portable.cos(phase), amp * portable.sin(phase)
        drag = 0.5 * self.air_density * self.drag_coefficient * self.area
        return [
            ForcePart.wind(omega, real[None, :], imag[None, :], self.mean_speed, drag, self.direction_deg)
        ]

    def speed(self, t: ArrayLike) -> np.ndarray:
        """Wind speed along the mean direction, U + u(t), m/s."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        omega, amp, phase = self._gust
        out = np.full(len(t), float(self.mean_speed))
        for start in range(0, len(t), 4096):
            chunk = t[start : start + 4096]
            out[start : start + 4096] += np.cos(np.outer(chunk, omega) + phase) @ amp
        return out

    def sample(self, t: ArrayLike) -> np.ndarray:
        v = self.speed(t)
        drag = 0.5 * self.air_density * self.drag_coefficient * self.area * np.abs(v) * v
        d = np.deg2rad(self.direction_deg)
        return np.column_stack([drag * np.cos(d), drag * np.sin(d), np.zeros_like(drag)])


def switched(force: Any) -> list[ImpactForce | StepForce]:
    """The terms of a payload force (through sums) that act from a time on: impacts and steps."""
    if isinstance(force, (ImpactForce, StepForce)):
        return [force]
    if isinstance(force, ForceSum):
        return [p for term in force.terms for p in switched(term)]
    return []


def impacts(force: Any) -> list[ImpactForce]:
    """The :class:`ImpactForce` terms of a payload force (through sums), in order: what the
    scenario checks against its time span and what the figures mark."""
    if isinstance(force, ImpactForce):
        return [force]
    if isinstance(force, ForceSum):
        return [p for term in force.terms for p in impacts(term)]
    return []
