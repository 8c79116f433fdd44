"""Trajectory planning: the quintic rest-to-rest reference and input shapers (section 3.1).

The reference of each actuated axis ``q_a = [x, y, l]`` is the quintic of eqs. (11)-(15),

    q0(t) = q_start + (q_target - q_start) (10 s^3 - 15 s^4 + 6 s^5),   s = t / T,

with zero velocity and acceleration at both ends, held before t = 0 and after t = T. An input
shaper, a sequence of impulses ``(A_i, t_i)`` with ``sum A_i = 1``, turns it into
eq. (19):

    q_ref(t) = sum_i A_i q0(t - t_i),

whose velocity and acceleration are the same sums of the quintic's (all analytic). The
shapers here are the classical ones for a mode of natural frequency ``omega`` and damping
ratio ``zeta`` (Singer and Seering 1990; Singhose et al. 1994), with the damped period
``T_d = 2 pi / (omega sqrt(1 - zeta^2))`` and ``K = exp(-zeta pi / sqrt(1 - zeta^2))``:

* ZV: ``A = [1, K] / (1 + K)``, ``t = [0, T_d/2]``;
* ZVD (the paper's eqs. 17-18): ``A = [1, 2K, K^2] / (1 + K)^2``, ``t = [0, T_d/2, T_d]``;
* ZVDD: ``A = [1, 3K, 3K^2, K^3] / (1 + K)^3``, ``t = [0, T_d/2, T_d, 3 T_d/2]``;
* EI (extra insensitive, tolerance V, default 5 %): ``[(1+V)/4, (1-V)/2, (1+V)/4]`` at
  ``[0, T_d/2, T_d]``, damping-weighted like ZVD (see :func:`ei`).

The paper's eq. (18) spaces the ZVD impulses by pi / omega_n rather than the damped
half-period; at its zeta = 0.02 the two differ by 0.02 %.

The pendulum's frequency is ``omega = sqrt(g / l)`` (eq. 16), and l changes during a move.
:func:`shaper_frequency` offers the initial, target and mean rope length;
:class:`RopeScheduledShaper` goes further and lets the impulse spacing follow the rope length
of the reference as it is hoisted (see ``docs/trajectory.md`` for the comparison).
"""

from __future__ import annotations

import math
import threading
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from . import portable
from ._core import InvalidInputError, RopeScheduledQuintic, ShapedQuintic

__all__ = [
    "Quintic",
    "Shaper",
    "zv",
    "zvd",
    "zvdd",
    "ei",
    "shaper",
    "SHAPERS",
    "residual_vibration",
    "sensitivity_curve",
    "shaper_frequency",
    "ShapedReference",
    "RopeScheduledShaper",
    "Reference",
    "Move",
    "FREQUENCY_CHOICES",
]

FREQUENCY_CHOICES = ("initial", "target", "mean")
"""Which rope length of a move sets a fixed shaper's omega_n = sqrt(g / l)."""

SHAPERS = ("none", "zv", "zvd", "zvdd", "ei")
"""Names accepted by :func:`shaper`."""


def _positive(name: str, value: float, unit: str) -> float:
    value = float(value)
    if not np.isfinite(value) or value <= 0:
        raise InvalidInputError(f"{name} = {value!r} is not allowed: must be finite and > 0 {unit}")
    return value


def _damping(zeta: float) -> float:
    zeta = float(zeta)
    if not np.isfinite(zeta) or not 0 <= zeta < 1:
        raise InvalidInputError(f"damping_ratio = {zeta!r} is not allowed: must be in [0, 1)")
    return zeta


@dataclass(frozen=True)
class Reference:
    """Samples of a reference of ``[x, y, l]``: position (m), velocity (m/s), acceleration
    (m/s^2), each of shape (len(t), 3), at times ``t`` (s)."""

    t: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    acceleration: np.ndarray


@dataclass(frozen=True)
class Quintic:
    """The rest-to-rest quintic of eqs. (11)-(15) for the three actuated axes.

    Parameters
    ----------
    start, target : sequence of 3 floats
        ``[x, y, l]`` at the start and the end of the move, m.
    duration : float
        Transport time T, s (> 0).
    start_time : float
        When the move starts, s.
    """

    start: Sequence[float] = (0.0, 0.0, 10.0)
    target: Sequence[float] = (5.0, 10.0, 8.0)
    duration: float = 15.0
    start_time: float = 0.0

    def __post_init__(self) -> None:
        for name in ("start", "target"):
            v = np.asarray(getattr(self, name), dtype=float)
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise InvalidInputError(
                    f"{name} = {getattr(self, name)!r} is not allowed: must be 3 finite numbers [x, y, l] in m"
                )
            object.__setattr__(self, name, tuple(float(a) for a in v))
        _positive("duration", self.duration, "s")
        if not np.isfinite(self.start_time):
            raise InvalidInputError(f"start_time = {self.start_time!r} is not allowed: must be finite")

    def coefficients(self) -> np.ndarray:
        """``a_0 ... a_5`` of eq. (15), shape (6, 3): ``a0 = q0``, ``a1 = a2 = 0``,
        ``a3 = 10 d / T^3``, ``a4 = -15 d / T^4``, ``a5 = 6 d / T^5`` with d = target - start."""
        d = np.subtract(self.target, self.start)
        T = self.duration
        return np.array(
            [
                self.start,
                np.zeros(3),
                np.zeros(3),
                10 * d / (T * T * T),
                -15 * d / (T * T * T * T),
                6 * d / (T * T * T * T * T),
            ]
        )

    def profile(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The normalized profile shared by all axes and its derivatives at times t:
        ``p = 10 s^3 - 15 s^4 + 6 s^5`` (0 to 1), ``p' = 30 s^2 (1 - s)^2 / T`` and
        ``p'' = 60 s (1 - s)(1 - 2 s) / T^2``, with s = (t - start_time) / T clipped to [0, 1].
        Each axis is ``start + (target - start) p``."""
        t = np.asarray(t, dtype=float)
        T = self.duration
        s = np.clip((t - self.start_time) / T, 0.0, 1.0)
        # Products, not powers: ** on arrays calls pow() per element.
        s2 = s * s
        r = 1.0 - s
        return (
            s2 * s * (10.0 - 15.0 * s + 6.0 * s2),
            (30.0 / T) * s2 * r * r,
            (60.0 / (T * T)) * s * r * (1.0 - 2.0 * s),
        )

    def axes(
        self, profile: tuple[np.ndarray, np.ndarray, np.ndarray]
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration (len(t), 3) from a profile (p, p', p'')."""
        p, dp, ddp = profile
        d = np.subtract(self.target, self.start)
        out = [np.empty((len(p), 3)) for _ in range(3)]
        # Column by column: numpy's loops then run along time (broadcasting (N, 1) against
        # (1, 3) runs them along the three axes and is several times slower).
        for j in range(3):
            out[0][:, j] = self.start[j] + d[j] * p
            out[1][:, j] = d[j] * dp
            out[2][:, j] = d[j] * ddp
        return out[0], out[1], out[2]

    def evaluate(self, t: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Position, velocity and acceleration at times ``t``, each of shape (len(t), 3)."""
        return self.axes(self.profile(np.atleast_1d(np.asarray(t, dtype=float))))

    @property
    def end_time(self) -> float:
        """When the quintic arrives, s."""
        return self.start_time + self.duration


@dataclass(frozen=True)
class Shaper:
    """An input shaper: impulse amplitudes (summing to one) at non-negative times, s."""

    name: str
    amplitudes: np.ndarray
    times: np.ndarray

    def __post_init__(self) -> None:
        a = np.asarray(self.amplitudes, dtype=float)
        t = np.asarray(self.times, dtype=float)
        if a.ndim != 1 or a.shape != t.shape or len(a) == 0:
            raise InvalidInputError("a shaper needs as many amplitudes as impulse times (at least one)")
        if not np.isclose(a.sum(), 1.0, rtol=0, atol=1e-12):
            raise InvalidInputError(f"shaper amplitudes sum to {a.sum()!r}: they must sum to 1")
        if np.any(t < 0) or np.any(np.diff(t) < 0):
            raise InvalidInputError(f"shaper times {t.tolist()} must be >= 0 and increasing")
        object.__setattr__(self, "amplitudes", a)
        object.__setattr__(self, "times", t)

    @property
    def duration(self) -> float:
        """The time of the last impulse: how much the shaper delays the move, s."""
        return float(self.times[-1])


def _damped(omega: float, zeta: float) -> tuple[float, float]:
    omega = _positive("natural frequency omega", omega, "rad/s")
    zeta = _damping(zeta)
    root = math.sqrt(1 - zeta * zeta)
    # offshore_crane.portable's exponential: the shaper's amplitudes decide a run.
    return 2 * np.pi / (omega * root), portable.exp(-zeta * np.pi / root)


def zv(omega: float, zeta: float = 0.0) -> Shaper:
    """Zero-vibration shaper: two impulses, zero residual vibration at omega."""
    period, k = _damped(omega, zeta)
    return Shaper("zv", np.array([1, k]) / (1 + k), np.array([0, period / 2]))


def zvd(omega: float, zeta: float = 0.0) -> Shaper:
    """Zero-vibration-derivative shaper (eqs. 17-18): zero residual and zero slope at omega."""
    period, k = _damped(omega, zeta)
    # Powers as products here and below: a Python float's ** is the C library's pow, which
    # picks a fused multiply-add variant on some CPUs, and the amplitudes decide a run.
    return Shaper("zvd", np.array([1, 2 * k, k * k]) / ((1 + k) * (1 + k)), np.array([0, period / 2, period]))


def zvdd(omega: float, zeta: float = 0.0) -> Shaper:
    """ZVDD: zero residual, slope and curvature at omega (four impulses)."""
    period, k = _damped(omega, zeta)
    a = np.array([1, 3 * k, 3 * (k * k), k * k * k]) / ((1 + k) * (1 + k) * (1 + k))
    return Shaper("zvdd", a, np.array([0, period / 2, period, 1.5 * period]))


def ei(omega: float, zeta: float = 0.0, tolerance: float = 0.05) -> Shaper:
    """Extra-insensitive shaper (Singhose, Seering and Singer 1994) for tolerance V.

    Undamped, ``A = [(1+V)/4, (1-V)/2, (1+V)/4]`` at ``[0, T/2, T]``: the residual vibration
    is exactly V at omega, where it has a local maximum, and stays below V over a band of
    frequencies wider than ZVD's. With damping, the amplitudes are weighted by ``K`` per
    half period as ZV and ZVD are, ``A ~ [(1+V)/4, K (1-V)/2, K^2 (1+V)/4]`` normalised,
    at ``[0, T_d/2, T_d]`` (the usual approximation; the residual at omega is then
    ``V K^2 / sum(A)``, 4.7 % instead of 5 % at zeta = 0.02)."""
    tolerance = float(tolerance)
    if not 0 < tolerance < 1:
        raise InvalidInputError(f"tolerance = {tolerance!r} is not allowed: must be in (0, 1)")
    period, k = _damped(omega, zeta)
    a = np.array([(1 + tolerance) / 4, k * (1 - tolerance) / 2, (k * k) * (1 + tolerance) / 4])
    return Shaper("ei", a / a.sum(), np.array([0.0, period / 2, period]))


def shaper(name: str, omega: float, zeta: float = 0.0, tolerance: float = 0.05) -> Shaper:
    """A shaper by name: one of :data:`SHAPERS` ("none" is a single unit impulse)."""
    key = str(name).lower()
    if key == "none":
        return Shaper("none", np.array([1.0]), np.array([0.0]))
    if key == "ei":
        return ei(omega, zeta, tolerance)
    builders = {"zv": zv, "zvd": zvd, "zvdd": zvdd}
    if key not in builders:
        raise InvalidInputError(f"shaper = {name!r} is not allowed: must be one of {', '.join(SHAPERS)}")
    return builders[key](omega, zeta)


def residual_vibration(s: Shaper, omega: ArrayLike, zeta: float = 0.0) -> np.ndarray:
    """Residual vibration of a mode (omega, zeta) after the shaper's impulses, relative to a
    single unit impulse (the unshaped command):

        V = exp(-zeta omega t_n) |sum_i A_i exp(zeta omega t_i) exp(j omega_d t_i)|,

    with ``omega_d = omega sqrt(1 - zeta^2)`` and t_n the last impulse time."""
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    zeta = _damping(zeta)
    wd = omega[:, None] * np.sqrt(1 - zeta**2)
    t = s.times[None, :]
    terms = s.amplitudes[None, :] * np.exp(zeta * omega[:, None] * (t - s.times[-1])) * np.exp(1j * wd * t)
    vibration: np.ndarray = np.abs(terms.sum(axis=1))
    return vibration


def sensitivity_curve(
    s: Shaper, design_omega: float, zeta: float = 0.0, ratios: ArrayLike | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """The shaper's sensitivity curve: residual vibration (relative to unshaped) against the
    ratio of the actual to the design frequency. Returns ``(ratios, residual)``."""
    design_omega = _positive("design_omega", design_omega, "rad/s")
    ratios = np.linspace(0.0, 2.0, 401)[1:] if ratios is None else np.asarray(ratios, dtype=float)
    return ratios, residual_vibration(s, ratios * design_omega, zeta)


def shaper_frequency(start_length: float, target_length: float, gravity: float, frequency_from: str) -> float:
    """omega_n = sqrt(g / l) (eq. 16) with l the initial, target or mean rope length of a move."""
    choices = {"initial": start_length, "target": target_length, "mean": 0.5 * (start_length + target_length)}
    if frequency_from not in choices:
        raise InvalidInputError(
            f"frequency_from = {frequency_from!r} is not allowed: must be one of {', '.join(choices)}"
        )
    return float(
        np.sqrt(
            _positive("gravity", gravity, "m/s^2") / _positive("rope length", choices[frequency_from], "m")
        )
    )


def _reference(
    q: Quintic, t: np.ndarray, shaped: tuple[np.ndarray, np.ndarray, np.ndarray], axes: Sequence[bool]
) -> Reference:
    """The reference from the shaped profile, with unshaped axes (if any) on the plain one."""
    pos, vel, acc = q.axes(shaped)
    plain = ~np.asarray(axes, dtype=bool)
    if plain.any():
        raw = q.evaluate(t)
        for out, r in zip((pos, vel, acc), raw, strict=True):
            out[:, plain] = r[:, plain]
    return Reference(t, pos, vel, acc)


@dataclass(frozen=True)
class ShapedReference:
    """The shaped reference of eq. (19): the quintic convolved with a fixed shaper.

    ``shape_axes`` selects which of x, y, l are shaped (the paper shapes all three).
    """

    quintic: Quintic
    shaper: Shaper
    shape_axes: tuple[bool, bool, bool] = (True, True, True)

    @property
    def generator(self) -> ShapedQuintic:
        """The reference as the Rust core generates it at every RK4 stage of a run (the same
        arithmetic as :meth:`sample`, so the two agree to the last bit or two)."""
        q = self.quintic
        return ShapedQuintic(
            q.start,
            q.target,
            q.duration,
            q.start_time,
            self.shaper.amplitudes,
            self.shaper.times,
            self.shape_axes,
        )

    def sample(self, t: ArrayLike) -> Reference:
        """Position, velocity and acceleration at times t (analytic, no differencing)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        total = [np.zeros(len(t)) for _ in range(3)]
        for a, ti in zip(self.shaper.amplitudes, self.shaper.times, strict=True):
            for acc, part in zip(total, self.quintic.profile(t - ti), strict=True):
                acc += a * part
        return _reference(self.quintic, t, (total[0], total[1], total[2]), self.shape_axes)

    @property
    def end_time(self) -> float:
        """When the shaped reference arrives at the target, s."""
        return self.quintic.end_time + self.shaper.duration


@dataclass(frozen=True)
class RopeScheduledShaper:
    """A ZV-family shaper whose impulse spacing follows the rope length as it is hoisted.

    A fixed shaper places its copies of the command half a period apart. When the rope length
    changes, so does the period. This shaper works in the pendulum's phase
    ``Phi(t) = int omega(tau) d tau`` with ``omega(t) = sqrt(g / l0(t))`` from the unshaped
    quintic's rope length ``l0(t)``: the i-th copy of the command is delayed so that it lags by
    i damped half periods, phase ``i pi / sqrt(1 - zeta^2)``,

        q_ref(t) = sum_i A_i q0(s_i(t)),   Phi(s_i(t)) = Phi(t) - i pi / sqrt(1 - zeta^2),

    and, differentiating the phase condition, ``s_i' = omega(t) / omega(s_i)`` and
    ``s_i'' = (omega'(t) - omega'(s_i) s_i'^2) / omega(s_i)``, so velocity and acceleration stay
    analytic: ``q_ref' = sum A_i q0'(s_i) s_i'``,
    ``q_ref'' = sum A_i (q0''(s_i) s_i'^2 + q0'(s_i) s_i'')``. The amplitudes are those of the
    fixed shaper of the same name (``kind``: "zv", "zvd", "zvdd"); at constant rope length it
    is that shaper exactly. Before the move the phase runs at the initial length's frequency.

    The hoist axis is not shaped: the spacing follows the reference's own rope length, and a
    shaped rope length would make that depend on itself. (The sway is excited by x and y;
    ``docs/trajectory.md`` shows that scheduling on a shaped l is worse than a fixed ZVD.)
    """

    quintic: Quintic
    gravity: float = 9.81
    kind: str = "zvd"
    damping_ratio: float = 0.0
    shape_axes: tuple[bool, bool, bool] = (True, True, False)
    _grid: np.ndarray = field(init=False, repr=False, compare=False)
    _phase: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.kind not in ("zv", "zvd", "zvdd"):
            raise InvalidInputError(f"kind = {self.kind!r} is not allowed: must be zv, zvd or zvdd")
        if self.shape_axes[2]:
            raise InvalidInputError(
                "shape_axes = (..., True) is not allowed for a rope-scheduled shaper: it follows the "
                "reference's rope length, so the hoist axis cannot itself be shaped"
            )
        _positive("gravity", self.gravity, "m/s^2")
        _damping(self.damping_ratio)
        q = self.quintic
        if min(q.start[2], q.target[2]) <= 0:
            raise InvalidInputError("rope lengths of the move must be > 0 m")
        # The phase at the nodes of a grid over the move, each cell by 4-point Gauss-Legendre
        # (exact to rounding for this smooth omega); between nodes it is integrated the same
        # way, and inverted by Newton's method, so that s_i(t) is exact and its derivative is
        # the analytic omega(t) / omega(s_i).
        # At most 4097 nodes, as the core's table (signal::scheduled::MAX_PHASE_NODES).
        n = min(max(201, int(q.duration / 0.05) + 1), 4097)
        grid = np.linspace(q.start_time, q.end_time, n)
        cells = self._integral(grid[:-1], grid[1:])
        object.__setattr__(self, "_grid", grid)
        object.__setattr__(self, "_phase", np.concatenate([[0.0], np.cumsum(cells)]))

    _GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(4)

    def _integral(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """int_a^b omega(tau) d tau within the move, by 4-point Gauss-Legendre."""
        half = 0.5 * (b - a)
        mid = 0.5 * (b + a)
        total = np.zeros_like(a)
        for x, w in zip(self._GAUSS_NODES, self._GAUSS_WEIGHTS, strict=True):
            total += w * self._omega(mid + half * x)[0]
        integral: np.ndarray = half * total
        return integral

    @property
    def generator(self) -> RopeScheduledQuintic:
        """The reference as the Rust core generates it at every RK4 stage of a run (the same
        phase table and arithmetic as :meth:`sample`; the two agree to rounding)."""
        q = self.quintic
        return RopeScheduledQuintic(
            q.start,
            q.target,
            q.duration,
            q.start_time,
            self.gravity,
            self.shaper.amplitudes,
            self.damping_ratio,
            (self.shape_axes[0], self.shape_axes[1]),
        )

    @property
    def shaper(self) -> Shaper:
        """The fixed shaper (at the initial length) whose amplitudes this one uses."""
        return shaper(self.kind, self._omega(np.array([self.quintic.start_time]))[0][0], self.damping_ratio)

    def _omega(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """omega = sqrt(g / l0) and its time derivative -omega l0' / (2 l0) at t."""
        q = self.quintic
        p, dp, _ = q.profile(t)
        span = q.target[2] - q.start[2]
        l, dl = q.start[2] + span * p, span * dp
        omega = np.sqrt(self.gravity / l)
        return omega, -0.5 * omega * dl / l

    def _phase_at(self, t: np.ndarray) -> np.ndarray:
        """Phi(t): linear in t before and after the move (the rope length is constant there)."""
        q = self.quintic
        w0 = self._omega(np.array([q.start_time]))[0][0]
        w1 = self._omega(np.array([q.end_time]))[0][0]
        inside = np.clip(t, q.start_time, q.end_time)
        k = np.clip(np.searchsorted(self._grid, inside, side="right") - 1, 0, len(self._grid) - 2)
        phase = self._phase[k] + self._integral(self._grid[k], inside)
        out: np.ndarray = (
            phase + np.minimum(t - q.start_time, 0.0) * w0 + np.maximum(t - q.end_time, 0.0) * w1
        )
        return out

    def _time_at_phase(self, phase: np.ndarray) -> np.ndarray:
        """Phi^-1: linear interpolation as the first guess, then Newton (Phi' = omega)."""
        q = self.quintic
        w0 = self._omega(np.array([q.start_time]))[0][0]
        w1 = self._omega(np.array([q.end_time]))[0][0]
        total = self._phase[-1]
        s = np.interp(phase, self._phase, self._grid)
        for _ in range(3):
            s = np.clip(s - (self._phase_at(s) - phase) / self._omega(s)[0], q.start_time, q.end_time)
        before = q.start_time + phase / w0
        after = q.end_time + (phase - total) / w1
        out: np.ndarray = np.where(phase < 0, before, np.where(phase > total, after, s))
        return out

    def sample(self, t: ArrayLike) -> Reference:
        """Position, velocity and acceleration at times t."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        omega_t, domega_t = self._omega(t)
        phase = self._phase_at(t)
        total = [np.zeros(len(t)) for _ in range(3)]
        half_period = np.pi / math.sqrt(1.0 - self.damping_ratio * self.damping_ratio)
        for i, a in enumerate(self.shaper.amplitudes):
            s = self._time_at_phase(phase - i * half_period)
            omega_s, domega_s = self._omega(s)
            ds = omega_t / omega_s
            dds = (domega_t - domega_s * ds * ds) / omega_s
            p, dp, ddp = self.quintic.profile(s)
            total[0] += a * p
            total[1] += a * dp * ds
            total[2] += a * (ddp * ds * ds + dp * dds)
        return _reference(self.quintic, t, (total[0], total[1], total[2]), self.shape_axes)

    @property
    def end_time(self) -> float:
        """When the last copy of the command arrives, s."""
        n = len(self.shaper.amplitudes) - 1
        half_period = np.pi / math.sqrt(1.0 - self.damping_ratio * self.damping_ratio)
        return float(self._time_at_phase(np.array([self._phase[-1] + n * half_period]))[0])


_PLANS: dict[tuple[str, str], ShapedReference | RopeScheduledShaper] = {}
"""The plans of the last moves planned (:meth:`Move.plan`), most recently used last."""
_MOST_PLANS = 256
# Held while the cache is read or changed: a local campaign builds its chunks' scenarios on
# several threads, and two evicting the same oldest plan at once would raise KeyError.
_PLANS_LOCK = threading.Lock()


@dataclass(frozen=True)
class Move:
    """A planned transport: the quintic from ``start`` to ``target`` and how it is shaped.

    Parameters
    ----------
    start, target : 3 floats
        ``[x, y, l]``, m. Table 1: (0, 0, 10) to (5, 10, 8).
    duration : float
        Transport time T of the quintic, s (Table 1: 15).
    start_time : float
        When the move starts, s.
    shaper : str
        "none", "zv", "zvd" (the paper's), "zvdd", "ei", or "scheduled-zv", "scheduled-zvd",
        "scheduled-zvdd" for the rope-length scheduled shaper (:class:`RopeScheduledShaper`).
    frequency_from : str
        For fixed shapers, which rope length sets omega_n: "initial", "target" or "mean"
        (the default: it leaves the least residual sway in the paper's move with ZVD, see
        docs/trajectory.md).
    damping_ratio : float
        zeta of the shaper (Table 1: 0.02).
    ei_tolerance : float
        V of the EI shaper (5 %).
    shape_axes : 3 bools, optional
        Which of x, y, l are shaped. Default: all three for fixed shapers (as the paper does),
        x and y for the rope-scheduled ones (which must not shape l).
    """

    start: Sequence[float] = (0.0, 0.0, 10.0)
    target: Sequence[float] = (5.0, 10.0, 8.0)
    duration: float = 15.0
    start_time: float = 0.0
    shaper: str = "zvd"
    frequency_from: str = "mean"
    damping_ratio: float = 0.02
    ei_tolerance: float = 0.05
    shape_axes: tuple[bool, bool, bool] | None = None

    def __post_init__(self) -> None:
        # The ends' rope lengths, where the model is singular at l <= 0 (the rest of a move's
        # values are checked where it is planned).
        for name in ("start", "target"):
            end = getattr(self, name)
            try:
                rope = float(end[2]) if len(end) == 3 else math.nan
            except (TypeError, ValueError):
                rope = math.nan
            if not (math.isfinite(rope) and rope > 0):
                raise InvalidInputError(
                    f"{name} = {end!r} is not allowed: must be 3 finite numbers [x, y, l] in m with the rope "
                    "length l > 0 (the model is singular at l = 0)"
                )

    def quintic(self) -> Quintic:
        """The unshaped quintic of the move."""
        return Quintic(self.start, self.target, self.duration, self.start_time)

    def plan(self, gravity: float = 9.81) -> ShapedReference | RopeScheduledShaper:
        """The reference generator: ``.sample(t)`` gives position, velocity, acceleration.
        Planned once per move and gravity (the plans are immutable): the scenarios of a
        campaign, or a scenario replaced, share it."""
        g = float(gravity)
        # Keyed by the fields' exact values (repr round-trips a float's bits, -0.0 included), not
        # by equality: a run must not depend on which equal move was planned first.
        key = (repr(self), g.hex())
        with _PLANS_LOCK:
            plan = _PLANS.pop(key, None)
        if plan is None:
            # Planned outside the lock: two threads may plan one move at once, to the same plan.
            plan = self._plan(g)
        with _PLANS_LOCK:
            _PLANS.pop(key, None)
            if len(_PLANS) >= _MOST_PLANS:
                _PLANS.pop(next(iter(_PLANS)))  # the least recently used
            _PLANS[key] = plan
        return plan

    def _plan(self, gravity: float) -> ShapedReference | RopeScheduledShaper:
        q = self.quintic()
        allowed = (*SHAPERS, "scheduled-zv", "scheduled-zvd", "scheduled-zvdd")
        if str(self.shaper).lower() not in allowed:
            raise InvalidInputError(
                f"shaper = {self.shaper!r} is not allowed: must be one of {', '.join(allowed)}"
            )
        scheduled = str(self.shaper).startswith("scheduled-")
        default = (True, True, not scheduled)
        axes = tuple(bool(a) for a in (default if self.shape_axes is None else self.shape_axes))
        if len(axes) != 3:
            raise InvalidInputError(
                f"shape_axes = {self.shape_axes!r} is not allowed: must be 3 booleans for x, y, l"
            )
        if scheduled:
            kind = str(self.shaper)[len("scheduled-") :]
            return RopeScheduledShaper(q, gravity, kind, self.damping_ratio, axes)
        omega = shaper_frequency(q.start[2], q.target[2], gravity, self.frequency_from)
        return ShapedReference(q, shaper(self.shaper, omega, self.damping_ratio, self.ei_tolerance), axes)
