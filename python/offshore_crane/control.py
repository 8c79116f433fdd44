"""The core's controllers as configuration: the paper's TP-SMC, ASMC and TP-PD, and the laws
beyond it (ST-SMC, LQI, HSMC, MPC, DPF).

The control laws themselves run in the Rust core (``rust/core/src/control``); these classes
hold their gains, validate nothing themselves (the core does, and names the gain), and say
whether the controller tracks the planned trajectory (TP-SMC, TP-PD) or regulates straight
to the target (ASMC, "without trajectory planning").

The defaults are the presets compiled into the core: Table 2 of the paper, with the
corrections and choices of ``docs/control.md``:

* TP-SMC: ``lambda = (1.8, 1.8, 0.8)``, ``k1 = 24``, ``k2 = -24``, ``K = (5000, 9000, 3000)``,
  ``mu = 0.01`` (Table 2, unchanged).
* TP-PD: Table 2 with ``k_u1 = -5e5`` instead of ``+5e5``: the printed sign makes the
  gantry-sway loop unstable on the derived model (:meth:`TPPD.paper` keeps it for the record).
* ASMC: Table 2's ``gamma``, ``eps`` and the surface, with eq. (35) read as an adaptation rate
  and the unstated constants (``alpha`` in newtons, sigma, the relaxation time, K(0)) chosen.

Any controller may carry its own ``model`` (the :class:`CraneParams` it believes in); by
default it uses the plant's.

A controller written in Python is any callable ``f(t, q, qd, reference, ship) -> u`` (see
:class:`ControllerCallable`); :func:`offshore_crane.simulate` steps the Rust plant for it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar, Protocol, TypeGuard, TypeVar

import numpy as np

from . import _core
from ._core import CraneParams, InvalidInputError

__all__ = [
    "field_of",
    "TPSMC",
    "ASMC",
    "TPPD",
    "STSMC",
    "LQI",
    "HSMC",
    "MPC",
    "DPF",
    "OpenLoop",
    "ControllerCallable",
    "Controller",
    "CoreLaw",
    "CoreController",
    "LAWS",
    "PRESETS",
    "LAW_PRESETS",
    "SCHEMA",
    "is_core_controller",
]

SCHEMA: dict[str, dict[str, Any]] = _core.controller_schema()
"""The core's controller specs by kind: ``{"model": bool, "tracks_reference": bool, "presets":
[name, ...], "gains": [{"key", "count", "unit", "lower", "strict"}, ...]}``. The one list of the gains' keys: the specs below, the scenario
files' controller tables and the core's parser all follow it."""

# The spec's keys are the dataclasses' field names, but for lambda (a Python keyword).
_FIELD = {"lambda": "lambda_gains"}


def field_of(key: str) -> str:
    """The dataclass field of a gain's key as the scenario files and the core spell it
    (``lambda`` is ``lambda_gains``; every other key is its own field)."""
    return _FIELD.get(key, key)


def _spec(kind: str, controller: Any) -> dict[str, Any]:
    """The dict the core's closed loop reads: the kind and every gain of its schema."""
    out: dict[str, Any] = {"kind": kind}
    for g in SCHEMA[kind]["gains"]:
        value = getattr(controller, _FIELD.get(g["key"], g["key"]))
        out[g["key"]] = list(value) if isinstance(value, tuple) else value
    return out


PRESETS: dict[str, dict[str, Any]] = _core.controller_presets()
"""The core's presets by their flat names: ``tp-smc``, ``tp-smc-sea-state-4``, ``asmc``,
``tp-pd-paper``, ``tp-pd-stable`` (:data:`LAW_PRESETS` is the table by law and preset)."""

LAW_PRESETS: dict[str, dict[str, dict[str, Any]]] = _core.law_presets()
"""The core's presets by law and preset name, ``{kind: {preset: {key: value}}}``; each law's
first preset is its default (the dataclasses' defaults below)."""


def _triple(values: Any) -> tuple[float, float, float]:
    a, b, c = (float(v) for v in values)  # the core's presets: three numbers each
    return a, b, c


def _default(kind: str, key: str) -> Any:
    """A gain's default: its value in the law's first (default) preset."""
    value = next(iter(LAW_PRESETS[kind].values()))[key]
    return _triple(value) if isinstance(value, list) else value


def _fields(kind: str, preset: str) -> dict[str, Any]:
    """A preset's gains as the dataclass's keyword arguments."""
    return {
        _FIELD.get(key, key): _triple(value) if isinstance(value, list) else value
        for key, value in LAW_PRESETS[kind][preset].items()
    }


_Law = TypeVar("_Law", bound="CoreLaw")


class CoreLaw:
    """What every law of the core's law table shares: its ``kind`` (the core's name for it),
    its spec for the core, and its presets (:meth:`preset`, from the core's constants).

    A law's dataclass sets ``kind``, its gains as fields named as the schema's keys (``lambda``
    is ``lambda_gains``), and ``preset_names``, the display names of its presets."""

    kind: ClassVar[str]
    preset_names: ClassVar[dict[str, str]] = {}
    takes_model: ClassVar[bool] = True

    @classmethod
    def presets(cls) -> tuple[str, ...]:
        """The law's preset names, its default first."""
        return tuple(LAW_PRESETS[cls.kind])

    @classmethod
    def preset(cls: type[_Law], preset: str, model: CraneParams | None = None) -> _Law:
        """The law with one of the core's presets (:meth:`presets`) and, for a law that has
        one, the model it believes in (None: the plant's)."""
        if preset not in LAW_PRESETS[cls.kind]:
            raise InvalidInputError(
                f"preset = {preset!r} is not allowed for {cls.kind}: must be one of "
                + ", ".join(repr(p) for p in cls.presets())
            )
        extra: dict[str, Any] = {"model": model} if cls.takes_model else {}
        if preset in cls.preset_names:
            extra["name"] = cls.preset_names[preset]
        return cls(**_fields(cls.kind, preset), **extra)

    def spec(self) -> dict[str, Any]:
        """The law as data: its kind and every gain of its schema (what a scenario file's
        controller table holds)."""
        return _spec(self.kind, self)

    def core(self, plant: CraneParams) -> _core.Law:
        """The core's :class:`~offshore_crane._core.Law` of this law, believing in its own
        ``model`` if it has one, else in ``plant`` (validated by the core)."""
        gains = self.spec()
        kind = gains.pop("kind")
        model = getattr(self, "model", None) or plant
        return _core.Law(kind, model, **gains)


@dataclass(frozen=True)
class TPSMC(CoreLaw):
    """Sliding mode control with trajectory planning, eqs. (20)-(26).

    ``s = e' + lambda e + k e_u``, ``u = Mbar (q_ref'' - lambda e' - k q_u') + hbar - K sat(s, mu)``.

    Parameters
    ----------
    lambda_gains : 3 floats, 1/s
        lambda1, lambda2, lambda3 of the sliding surface (> 0).
    k1, k2 : float, m/(s rad)
        Sway coupling of the surface. Stable only for k1 > 0 and k2 < 0 (docs/control.md).
    switching_gain : 3 floats, N
        K1, K2, K3 (> 0).
    boundary_layer : float, m/s
        mu of sat(s, mu) (> 0).
    model : CraneParams, optional
        The model in Mbar and hbar; None uses the plant's parameters.
    """

    lambda_gains: tuple[float, float, float] = _default("tp-smc", "lambda")
    k1: float = _default("tp-smc", "k1")
    k2: float = _default("tp-smc", "k2")
    switching_gain: tuple[float, float, float] = _default("tp-smc", "switching_gain")
    boundary_layer: float = _default("tp-smc", "boundary_layer")
    model: CraneParams | None = None
    name: str = field(default="TP-SMC", compare=False)

    kind: ClassVar[str] = "tp-smc"
    preset_names: ClassVar[dict[str, str]] = {
        "sea-state-4": "TP-SMC (Sea State IV)",
        "envelope": "TP-SMC (envelope)",
    }
    uses_reference = True

    @classmethod
    def paper(cls) -> TPSMC:
        """Table 2's gains."""
        return cls()

    @classmethod
    def sea_state_4(cls, model: CraneParams | None = None) -> TPSMC:
        """Table 2's law with the surface and boundary layer tuned for Sea State IV with a motion
        reference unit (the core's ``SlidingModeGains::SEA_STATE_4``): lower RMSE after arrival
        and residual sway than the paper's gains on held-out seas, lower peak forces on x and y
        and the same hoist peak (docs/control.md, "A controller that beats the paper's"). Without
        a motion reference unit most of the advantage is lost (and the tracking in x is worse).
        The same as ``TPSMC.preset("sea-state-4", model)``."""
        return cls.preset("sea-state-4", model)


@dataclass(frozen=True)
class ASMC(CoreLaw):
    """Adaptive sliding mode control without trajectory planning, eqs. (33)-(37).

    Regulates to the target: ``s = q_a' + lambda (q_a - q_d) + k q_u``,
    ``u = Mbar (-lambda q_a' - k q_u') + hbar - K(t) sat(s, mu)``, with the adaptive gain

    * ``dK/dt = gamma |s|`` while ``|s| > eps`` (eq. 35 read as a rate);
    * ``dK/dt = (alpha |eta| - K) / relaxation_time`` inside the band (eq. 36);
    * ``filter_time_constant * d(eta)/dt + eta = sgn(s)`` (eq. 37).

    Parameters
    ----------
    lambda_gains, k1, k2, boundary_layer, model
        As for :class:`TPSMC`.
    gamma : 3 floats, N/m
        Growth of K, in N/s per m/s of |s| (> 0).
    band : float, m/s
        eps (> 0).
    alpha : 3 floats, N
        The in-band gain at |eta| = 1 (>= 0).
    filter_time_constant : float, s
        sigma of eq. (37) (> 0).
    relaxation_time : float, s
        How fast K approaches alpha |eta| inside the band (> 0).
    initial_gain : 3 floats, N
        K(0) (> 0).
    """

    lambda_gains: tuple[float, float, float] = _default("asmc", "lambda")
    k1: float = _default("asmc", "k1")
    k2: float = _default("asmc", "k2")
    boundary_layer: float = _default("asmc", "boundary_layer")
    gamma: tuple[float, float, float] = _default("asmc", "gamma")
    band: float = _default("asmc", "band")
    alpha: tuple[float, float, float] = _default("asmc", "alpha")
    filter_time_constant: float = _default("asmc", "filter_time_constant")
    relaxation_time: float = _default("asmc", "relaxation_time")
    initial_gain: tuple[float, float, float] = _default("asmc", "initial_gain")
    model: CraneParams | None = None
    name: str = field(default="ASMC", compare=False)

    kind: ClassVar[str] = "asmc"
    uses_reference = False

    @classmethod
    def paper(cls) -> ASMC:
        """Table 2's gamma and eps, with the documented choices for the rest."""
        return cls()


@dataclass(frozen=True)
class TPPD(CoreLaw):
    """PD control with trajectory planning, eq. (32): ``u = -k_p e - k_d e' + k_u e_u``.

    No gravity compensation, as printed: the hoist holds the load through its position
    error (about 1 cm for 20 t with k_p3 = 2e7 N/m).

    Parameters
    ----------
    kp : 3 floats, N/m
    kd : 3 floats, N s/m
    ku1, ku2 : float, N/rad
        Sway feedback into fx and fy. The default ku1 = -5e5 is Table 2's with its sign
        flipped (:meth:`paper` has the printed +5e5, unstable on the derived model).
    """

    kp: tuple[float, float, float] = _default("tp-pd", "kp")
    kd: tuple[float, float, float] = _default("tp-pd", "kd")
    ku1: float = _default("tp-pd", "ku1")
    ku2: float = _default("tp-pd", "ku2")
    name: str = field(default="TP-PD", compare=False)

    kind: ClassVar[str] = "tp-pd"
    preset_names: ClassVar[dict[str, str]] = {"paper": "TP-PD (printed gains)"}
    takes_model: ClassVar[bool] = False
    uses_reference = True
    model = None

    @classmethod
    def paper(cls) -> TPPD:
        """Table 2 exactly as printed (ku1 = +5e5): unstable, see docs/control.md. The same as
        ``TPPD.preset("paper")``."""
        return cls.preset("paper")

    @classmethod
    def stable(cls) -> TPPD:
        """Table 2 with ku1 = -5e5 (the default)."""
        return cls()


@dataclass(frozen=True)
class STSMC(CoreLaw):
    """Super-twisting sliding mode control with trajectory planning (not in the paper).

    TP-SMC's surface and equivalent control with the boundary layer's switching term replaced
    by Levant's super-twisting algorithm, per actuated axis:
    ``u = Mbar (q_ref'' - lambda e' - k q_u') + hbar - alpha |s|^(1/2) sgn(s) + w`` with
    ``dw/dt = -beta sgn(s)``. The force is continuous without a boundary layer (docs/control.md).

    Parameters
    ----------
    lambda_gains, k1, k2, model
        As for :class:`TPSMC`.
    alpha : 3 floats, N/(m/s)^0.5
        Gain of the |s|^(1/2) sgn(s) term (> 0).
    beta : 3 floats, N/s
        Rate of the integral term w (> 0).
    """

    lambda_gains: tuple[float, float, float] = _default("st-smc", "lambda")
    k1: float = _default("st-smc", "k1")
    k2: float = _default("st-smc", "k2")
    alpha: tuple[float, float, float] = _default("st-smc", "alpha")
    beta: tuple[float, float, float] = _default("st-smc", "beta")
    model: CraneParams | None = None
    name: str = field(default="ST-SMC", compare=False)

    kind: ClassVar[str] = "st-smc"
    uses_reference = True


@dataclass(frozen=True)
class LQI(CoreLaw):
    """LQR with integral action, gain-scheduled on the rope length (not in the paper).

    The linear baseline, designed as MATLAB's ``lqi`` designs it, on the crane linearized about
    the hanging load at rest: per horizontal axis ``u = (m_t + m_p) q_ref'' - K(l) [e, e', sway,
    sway', z]`` (sway = delta for x, -theta for y), on the hoist
    ``u = m_p (l_ref'' - g) - K_l [e, e', z]``, with ``z' = e`` the integrated tracking error and
    K = R^-1 B^T P from the continuous algebraic Riccati equation for diagonal Q and R. K(l) is
    designed at 8 rope lengths evenly spaced from ``shortest_rope`` to ``longest_rope`` and
    interpolated linearly; outside that range the nearest end's gains apply. It does not use a
    measured ship motion (docs/control.md).

    Parameters
    ----------
    horizontal_position_weight, horizontal_velocity_weight, horizontal_integral_weight : float
        Q on the gantry's and trolley's error (1/m^2, > 0), velocity error (s^2/m^2, >= 0) and
        integrated error (1/(m s)^2, > 0).
    sway_weight, sway_rate_weight : float
        Q on each sway angle (1/rad^2, > 0) and rate (s^2/rad^2, >= 0).
    horizontal_force_weight : float
        R on fx and fy, 1/N^2 (> 0).
    hoist_position_weight, hoist_velocity_weight, hoist_integral_weight, hoist_force_weight : float
        The same for the hoist.
    shortest_rope, longest_rope : float, m
        The rope lengths the horizontal gains are designed over (0 < shortest <= longest).
    model : CraneParams, optional
        The model the law is designed on; None uses the plant's parameters.
    """

    horizontal_position_weight: float = _default("lqi", "horizontal_position_weight")
    horizontal_velocity_weight: float = _default("lqi", "horizontal_velocity_weight")
    horizontal_integral_weight: float = _default("lqi", "horizontal_integral_weight")
    sway_weight: float = _default("lqi", "sway_weight")
    sway_rate_weight: float = _default("lqi", "sway_rate_weight")
    horizontal_force_weight: float = _default("lqi", "horizontal_force_weight")
    hoist_position_weight: float = _default("lqi", "hoist_position_weight")
    hoist_velocity_weight: float = _default("lqi", "hoist_velocity_weight")
    hoist_integral_weight: float = _default("lqi", "hoist_integral_weight")
    hoist_force_weight: float = _default("lqi", "hoist_force_weight")
    shortest_rope: float = _default("lqi", "shortest_rope")
    longest_rope: float = _default("lqi", "longest_rope")
    model: CraneParams | None = None
    name: str = field(default="LQI", compare=False)

    kind: ClassVar[str] = "lqi"
    uses_reference = True


@dataclass(frozen=True)
class HSMC(CoreLaw):
    """Hierarchical sliding mode control with trajectory planning (not in the paper).

    Per horizontal axis a first layer of two surfaces, the drive's ``s1 = e' + c1 e`` and the
    load's ``s2 = delta' + c2 delta`` (``-(theta' + c2 theta)`` on the trolley, whose sway has the
    opposite sense), and a second layer ``S = alpha s1 + s2``; on the hoist ``S = e' + c1 e``. The
    law asks for the accelerations that give ``S' = -k S - eta sat(S, phi)``, with the sway's
    response to them from the model, and applies ``u = Mbar v + hbar`` (docs/control.md).

    Parameters
    ----------
    alpha : float, rad/m
        Weight of the drive's surface in the second layer (> 0: the sliding motion is stable
        exactly for alpha > 0 and c2 > c1 in this package's sign convention).
    lambda_gains : 3 floats, 1/s
        c1 of the drives' surfaces, x, y, l (> 0).
    sway_gain : float, 1/s
        c2 of the sway surfaces (greater than the horizontal c1).
    reaching_rate : 3 floats, 1/s
        k of the reaching law (> 0).
    switching_gain : 3 floats
        eta, rad/s^2 on x and y, m/s^2 on the hoist (> 0).
    boundary_layer : 3 floats
        phi of sat(S, phi), rad/s on x and y, m/s on the hoist (> 0).
    model : CraneParams, optional
        The model in Mbar, hbar and the sway's response; None uses the plant's parameters.
    """

    alpha: float = _default("hsmc", "alpha")
    lambda_gains: tuple[float, float, float] = _default("hsmc", "lambda")
    sway_gain: float = _default("hsmc", "sway_gain")
    reaching_rate: tuple[float, float, float] = _default("hsmc", "reaching_rate")
    switching_gain: tuple[float, float, float] = _default("hsmc", "switching_gain")
    boundary_layer: tuple[float, float, float] = _default("hsmc", "boundary_layer")
    model: CraneParams | None = None
    name: str = field(default="HSMC", compare=False)

    kind: ClassVar[str] = "hsmc"
    uses_reference = True


@dataclass(frozen=True)
class MPC(CoreLaw):
    """Constrained linear model predictive control (not in the paper), solved every sample by
    ADMM in a fixed iteration budget with a warm start, so one sample has a known worst case.

    Per axis, on the crane linearized about the hanging load at the measured rope length (the
    schedule on l is exact: the model is discretized again at every sample), with the planned
    reference extrapolated at constant acceleration and the measured disturbance (the full
    model's accelerations minus the linear model's, with the ship's motion when measured) held
    over the horizon, it minimizes ``sum xi'Q xi + r u~^2 + r_d (u_k - u_(k-1))^2`` over N = 8
    steps subject to ``|u| <= force_limit``, the force's rate within ``rate_limit`` (over the
    control period for the first step) and ``|delta|, |theta| <= sway_limit`` (docs/control.md).
    The applied force is the first input clamped to its box: always inside the limits. A
    disturbance observer (time constant 3 s) estimates the acceleration its model misses on x, y
    and l, its integral action (a wrong payload belief is taken out). It runs only sampled
    (``control_period``, at most ``horizon / 8``).

    Parameters
    ----------
    horizon : float, s
        The prediction horizon (> 0), in 8 steps.
    position_weight, velocity_weight : 3 floats
        Q on the position (1/m^2, > 0) and velocity (s^2/m^2, >= 0) error of x, y, l.
    sway_weight, sway_rate_weight : float
        Q on each sway's deviation from ``a / g`` (1/rad^2) and on its rate (s^2/rad^2), >= 0.
    force_weight, force_rate_weight : 3 floats, 1/N^2
        r on each force's deviation from the reference's rigid-body force (> 0) and r_d on its
        change per horizon step (>= 0).
    force_limit : 3 floats, N
        The drives' largest |force| (> 0; the hoist's above the payload's weight).
    rate_limit : 3 floats, N/s
        The drives' largest rate of change of force (> 0).
    sway_limit : float, rad
        The largest |delta| and |theta| over the horizon (> 0).
    iterations : float
        The ADMM budget per axis and sample, a whole number from 1 to 1000.
    tolerance : float
        The residual (scaled units) at which ADMM stops early (> 0).
    reference_share : float
        The share of each drive's spare force (``force_limit``; the hoist's less the payload's
        weight) that the tracked reference's rigid-body force may ask, above 0 and at most 1.
        A planned reference asking more is followed more slowly along its own path (the
        reference governor, docs/control.md): it arrives later instead of being overshot.
    wave_period : float
        The sea's period, s, with which the measured disturbance is predicted over the horizon
        (its wave part as a harmonic of ``2 pi / wave_period`` through its present value and
        rate); 0, the default, holds it constant; otherwise from 1 to 60 s.
    model : CraneParams, optional
        The model it predicts with; None uses the plant's parameters.
    """

    horizon: float = _default("mpc", "horizon")
    position_weight: tuple[float, float, float] = _default("mpc", "position_weight")
    velocity_weight: tuple[float, float, float] = _default("mpc", "velocity_weight")
    sway_weight: float = _default("mpc", "sway_weight")
    sway_rate_weight: float = _default("mpc", "sway_rate_weight")
    force_weight: tuple[float, float, float] = _default("mpc", "force_weight")
    force_rate_weight: tuple[float, float, float] = _default("mpc", "force_rate_weight")
    force_limit: tuple[float, float, float] = _default("mpc", "force_limit")
    rate_limit: tuple[float, float, float] = _default("mpc", "rate_limit")
    sway_limit: float = _default("mpc", "sway_limit")
    iterations: float = _default("mpc", "iterations")
    tolerance: float = _default("mpc", "tolerance")
    reference_share: float = _default("mpc", "reference_share")
    wave_period: float = _default("mpc", "wave_period")
    model: CraneParams | None = None
    name: str = field(default="MPC", compare=False)

    kind: ClassVar[str] = "mpc"
    uses_reference = True


@dataclass(frozen=True)
class DPF(CoreLaw):
    """Delayed position feedback (not in the paper): the anti-sway law proposed for
    ship-mounted cranes by Masoud, Nayfeh and co-workers (2003, 2004). The gantry and trolley are
    commanded to the planned reference plus ``gain`` times the load's horizontal offset from the
    trolley as it was a delay ``tau = delay_phase / sqrt(g / l)`` ago (scheduled on the measured
    rope), ``s = [-l cos(theta) sin(delta), l sin(theta)]``; a computed-force servo
    (``u = Mbar v + hbar``, ``v = r'' + 2 zeta w_s (r' - q') + w_s^2 (r_c - q)``) follows that
    command and the hoist's reference. With an ideal servo the pendulum's damping ratio is about
    ``gain / 2 * sin(delay_phase)`` (docs/control.md). The delay line keeps ``s`` every 50 ms
    (80 entries: delays up to 3.95 s at 1 kHz, a quarter period on a 62 m rope); a longer delay
    is refused, naming it. It runs only sampled, at one period.

    Parameters
    ----------
    gain : float
        k, the share of the delayed offset added to the command (> 0).
    delay_phase : float, rad
        w tau, the delay as a phase of the pendulum's sqrt(g / l) (between 0 and pi; a quarter
        period, pi / 2, with an ideal servo; less to leave room for the servo's lag).
    servo_frequency : 3 floats, rad/s
        w_s of the position servo on x, y and l (> 0).
    servo_damping : float
        zeta of the position servo (> 0).
    model : CraneParams, optional
        The model in Mbar, hbar; None uses the plant's parameters.
    """

    gain: float = _default("dpf", "gain")
    delay_phase: float = _default("dpf", "delay_phase")
    servo_frequency: tuple[float, float, float] = _default("dpf", "servo_frequency")
    servo_damping: float = _default("dpf", "servo_damping")
    model: CraneParams | None = None
    name: str = field(default="DPF", compare=False)

    kind: ClassVar[str] = "dpf"
    uses_reference = True


@dataclass(frozen=True)
class OpenLoop:
    """No feedback: ideal drives move x, y and l exactly along the planned reference, and
    only the sway is free (eq. 9). The paper's open-loop experiment of Fig. 3; ``u`` is then
    the force the drives need."""

    name: str = field(default="open loop", compare=False)

    uses_reference = True
    model = None


class ControllerCallable(Protocol):
    """A controller written in Python.

    Called once per control sample with the time (s), the measured ``q`` and ``qd`` (5,),
    the reference sample of ``[x, y, l]`` as a (3, 3) array of rows position, velocity,
    acceleration, and the measured ship motion (9,) or None; returns ``[fx, fy, fl]`` (N).
    """

    def __call__(
        self, t: float, q: np.ndarray, qd: np.ndarray, reference: np.ndarray, ship: np.ndarray | None
    ) -> Any: ...


Controller = TPSMC | ASMC | TPPD | STSMC | LQI | HSMC | MPC | DPF | OpenLoop | ControllerCallable


CoreController = TPSMC | ASMC | TPPD | STSMC | LQI | HSMC | MPC | DPF
"""The core's laws, as their dataclasses."""

LAWS: dict[str, type[CoreController]] = {
    law.kind: law for law in (TPSMC, ASMC, TPPD, STSMC, LQI, HSMC, MPC, DPF)
}
"""The core's laws by kind (the law table's names, ``SCHEMA``'s keys)."""


def is_core_controller(c: Any) -> TypeGuard[CoreController]:
    """Whether ``c`` is one of the core's laws (run in Rust), not a Python callable."""
    return isinstance(c, CoreLaw)
