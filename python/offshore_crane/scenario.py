"""A closed-loop run's description: :class:`Scenario`, checked completely when it is made.

A scenario says what to simulate (plant, controller, planned move, ship motion, payload
force, duration and step) and what to return (every step, every k-th step, or the metrics
only). :func:`offshore_crane.simulate` runs it.
"""

from __future__ import annotations

import numbers
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any

import numpy as np

from . import _core
from ._checks import real
from ._core import MAX_STEPS, CraneParams, InvalidInputError
from .control import LAWS, TPSMC, Controller, OpenLoop, is_core_controller
from .forces import impacts
from .hardware import Hardware
from .landing import Transfer
from .model import payload_position
from .sea.two_vessels import LandingPoint, MeasuredLandingPoint
from .sea.vessel import WaveShipMotion
from .trajectory import Move, RopeScheduledShaper, ShapedReference

__all__ = ["Scenario", "SignalSource", "CONTROL_MODES", "MAX_STEPS"]

SignalSource = None | np.ndarray | Sequence[float] | Callable[[np.ndarray], np.ndarray] | Any
"""A prescribed signal: None, a constant row, an array sampled at the half-step times, an
object with ``.sample(t) -> (len(t), width)``, or a callable ``f(t) -> (len(t), width)``.
The sea's :class:`~offshore_crane.sea.WaveShipMotion` and the forces of
:mod:`offshore_crane.forces` are generated in Rust instead (no sampling in Python)."""

CONTROL_MODES = ("sampled", "continuous")


_CORE_LAWS = ", ".join(law.__name__ for law in LAWS.values())
"""The core's laws by their class names, for messages."""


@dataclass(frozen=True)
class Scenario:
    """Everything a closed-loop run needs; every field is checked when it is made (a core law's
    gains when the run is described, at ``simulate``, by the core that validates them).

    Parameters
    ----------
    plant : CraneParams
        The crane being simulated.
    controller : any law of :data:`offshore_crane.control.LAWS` (TPSMC, ASMC, TPPD, STSMC, LQI, HSMC, MPC, DPF), OpenLoop or a callable
        The controller; its ``model`` (default: the plant's parameters) is what it believes.
    move : Move
        The planned transport (quintic and shaper). Tracked by TP-SMC and TP-PD; ASMC
        regulates to ``move.target``. Metrics are measured against it for all.
    duration : float
        Simulated time, s (> 0): a whole number of steps dt (to 1e-9 relative).
    dt : float
        RK4 step, s (> 0).
    control_period : float, optional
        The digital controller's sample time, a whole multiple of dt (default dt).
    control_mode : str
        "sampled" (zero-order hold at control_period) or "continuous" (the law evaluated at
        every RK4 stage, as a continuous-time simulation does).
    motion_reference_unit : bool
        Whether the controller measures the ship's motion (default True). Without, it uses a
        still-water model while the plant moves with the ship.
    initial_sway : 2 floats
        ``[delta, theta]`` at the start, rad.
    ship : SignalSource
        Ship motion, columns ``[z, dz, ddz, phi, dphi, ddphi, psi, dpsi, ddpsi]``.
    payload_force : SignalSource
        Force on the payload in the inertial frame, N, 3 columns.
    t0 : float
        Start time, s.
    name : str
        A label for tables, plots and error messages.
    record_every : int
        Which steps the result's arrays hold: every step (1, the default), every k-th step and
        the last (k), or none (0: metrics only, memory independent of the duration). The
        metrics always use every step.
    position_tolerance, sway_tolerance : float
        The settling band of the streamed metrics (m, rad); see
        :meth:`~offshore_crane.SimulationResult.metrics`.
    hardware : Hardware
        Drives, friction, delays and sensors between the controller and the plant
        (:mod:`offshore_crane.hardware`); the default is the ideal crane. Needs one of the
        core's controllers, sampled.
    transfer : Transfer, optional
        A landing on a second vessel's moving deck (:mod:`offshore_crane.landing`): the core
        watches it inside the run, ends the run at touchdown (status ``"landed"``) or holds
        on, and, with its ``compensation``, the hoist follows the deck's relative heave. Needs
        one of the core's controllers.
    """

    plant: CraneParams = field(default_factory=CraneParams)
    controller: Controller = field(default_factory=TPSMC)
    move: Move = field(default_factory=Move)
    duration: float = 30.0
    dt: float = 1e-3
    control_period: float | None = None
    control_mode: str = "sampled"
    motion_reference_unit: bool = True
    initial_sway: tuple[float, float] = (0.0, 0.0)
    ship: SignalSource = None
    payload_force: SignalSource = None
    t0: float = 0.0
    name: str = ""
    record_every: int = 1
    position_tolerance: float = 0.05
    sway_tolerance: float = 0.01
    hardware: Hardware = field(default_factory=Hardware)
    transfer: Transfer | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.plant, CraneParams):
            raise InvalidInputError(f"plant = {self.plant!r} is not allowed: must be a CraneParams")
        if not isinstance(self.move, Move):
            raise InvalidInputError(f"move = {self.move!r} is not allowed: must be a Move")
        c = self.controller
        if not (is_core_controller(c) or isinstance(c, OpenLoop) or callable(c)):
            raise InvalidInputError(
                f"controller = {c!r} is not allowed: must be {_CORE_LAWS}, OpenLoop or a callable"
            )
        model = getattr(c, "model", None)
        if is_core_controller(c) and model is not None and not isinstance(model, CraneParams):
            raise InvalidInputError(
                f"controller.model = {model!r} is not allowed: must be a CraneParams or None"
            )
        if not isinstance(self.motion_reference_unit, (bool, np.bool_)):
            raise InvalidInputError(
                f"motion_reference_unit = {self.motion_reference_unit!r} is not allowed: must be True or False"
            )
        for name in ("ship", "payload_force"):
            source = getattr(self, name)
            if isinstance(source, (str, bytes, dict)):
                raise InvalidInputError(
                    f"{name} = {source!r} is not allowed: must be None, a signal object, a callable f(t) or an array"
                )
        duration = real("duration", self.duration, "s", positive=True)
        dt = real("dt", self.dt, "s", positive=True)
        object.__setattr__(self, "duration", duration)
        object.__setattr__(self, "dt", dt)
        object.__setattr__(self, "t0", real("t0", self.t0, "s"))
        ratio = duration / dt
        if not ratio < 2.0 * MAX_STEPS:
            raise InvalidInputError(
                f"duration = {duration!r} s at dt = {dt!r} s is {ratio:.4g} steps: a run has at most "
                f"2^36 = {MAX_STEPS} steps (about 19 hours of computing at 1 us a step)"
            )
        steps = round(ratio)
        if steps < 1:
            raise InvalidInputError(f"duration = {duration!r} s is shorter than one step dt = {dt!r} s")
        if steps > MAX_STEPS:
            raise InvalidInputError(
                f"duration = {duration!r} s at dt = {dt!r} s is {steps} steps: a run has at most 2^36 = {MAX_STEPS}"
            )
        if abs(ratio - steps) > 1e-9 * ratio:
            raise InvalidInputError(
                f"duration = {duration!r} s is not a whole number of steps dt = {dt!r} s "
                f"({ratio!r} steps): choose a duration that is a multiple of dt"
            )
        # Far from t = 0 the doubles are too coarse to tell the RK4 stage times apart.
        spacing = float(np.spacing(abs(self.t0) + duration))
        if spacing > 1e-4 * dt:
            raise InvalidInputError(
                f"t0 = {self.t0!r} s is too far from 0 for steps of dt = {dt!r} s: times there are {spacing:.3g} s "
                "apart in double precision, more than 1e-4 of a step; count time from near 0"
            )
        _ = self.planned  # planning the move checks every field of it
        if self.move.duration < dt:
            raise InvalidInputError(
                f"move.duration = {self.move.duration!r} s is shorter than one step dt = {dt!r} s"
            )
        for pulse in impacts(self.payload_force):
            if pulse.duration < 4 * dt:
                raise InvalidInputError(
                    f"an ImpactForce of duration {pulse.duration!r} s is too short for dt = {dt!r} s: RK4 reads "
                    f"forces every dt/2, so a pulse needs at least 4 dt = {4 * dt!r} s to be integrated (or a smaller dt)"
                )
        if self.control_mode not in CONTROL_MODES:
            raise InvalidInputError(
                f"control_mode = {self.control_mode!r} is not allowed: must be one of {', '.join(CONTROL_MODES)}"
            )
        if self.control_mode == "continuous":
            if self.control_period is not None:
                raise InvalidInputError("control_period only applies to control_mode = 'sampled'")
            if not is_core_controller(c):
                raise InvalidInputError(
                    f"control_mode = 'continuous' needs one of the core's controllers ({_CORE_LAWS})"
                )
        elif self.control_period is not None:
            if isinstance(c, OpenLoop) and self.control_period != dt:
                raise InvalidInputError("an open-loop run has no controller: leave control_period unset")
            self._every(real("control_period", self.control_period, "s", positive=True))
        sway = np.asarray(self.initial_sway, dtype=float) if _all_real(self.initial_sway) else None
        if sway is None or sway.shape != (2,) or not np.all(np.isfinite(sway)):
            raise InvalidInputError(
                f"initial_sway = {self.initial_sway!r} is not allowed: must be 2 finite angles [delta, theta] in rad"
            )
        object.__setattr__(self, "initial_sway", (float(sway[0]), float(sway[1])))
        every = self.record_every
        if (
            isinstance(every, (bool, np.bool_))
            or not isinstance(every, numbers.Integral)
            or not 0 <= every <= MAX_STEPS
        ):
            raise InvalidInputError(
                f"record_every = {every!r} is not allowed: must be an integer from 0 (the metrics only) to 2^36"
            )
        object.__setattr__(self, "record_every", int(every))
        for name in ("position_tolerance", "sway_tolerance"):
            v = real(name, getattr(self, name), "m or rad")
            if v < 0:
                raise InvalidInputError(f"{name} = {v!r} is not allowed: must be >= 0")
            object.__setattr__(self, name, v)
        if not isinstance(self.name, str):
            raise InvalidInputError(f"name = {self.name!r} is not allowed: must be a string")
        if not isinstance(self.hardware, Hardware):
            raise InvalidInputError(
                f"hardware = {self.hardware!r} is not allowed: must be an offshore_crane.hardware.Hardware"
            )
        if not self.hardware.ideal:
            if not is_core_controller(c):
                raise InvalidInputError(
                    f"hardware (drives, friction, delays, sensors) needs one of the core's controllers ({_CORE_LAWS})"
                )
            if self.control_mode != "sampled":
                raise InvalidInputError(
                    "hardware (drives, friction, delays, sensors) needs control_mode = 'sampled'"
                )
            from .hardware import EXACT

            if not self.motion_reference_unit and any(ch != EXACT for ch in self.hardware.sensors.ship):
                raise InvalidInputError(
                    "hardware.sensors.ship sets the motion reference unit's sensors, but motion_reference_unit = False: "
                    "the controller does not measure the ship"
                )
            self.hardware.spec(self.control_every * dt)  # the delays in whole controller samples

        if self.transfer is not None:
            self._check_transfer()

    def _check_transfer(self) -> None:
        """A transfer's consistency with the rest of the scenario: a core law (one that tracks
        a reference for a compensation, sampled for a measured one), the second vessel in the
        crane ship's waves (or measured with a measured crane ship) over the whole run, the
        compensation inside the run, and the container above the deck at the start."""
        transfer, c, dt = self.transfer, self.controller, self.dt
        if not isinstance(transfer, Transfer):
            raise InvalidInputError(
                f"transfer = {transfer!r} is not allowed: must be an offshore_crane.landing.Transfer or None"
            )
        if not is_core_controller(c):
            raise InvalidInputError(
                f"transfer (a landing the core watches inside the run) needs one of the core's controllers ({_CORE_LAWS})"
            )
        point, ship = transfer.point, self.ship
        if (
            isinstance(point, LandingPoint)
            and isinstance(ship, WaveShipMotion)
            and not _same_waves(point.motion.waves, ship.waves)
        ):
            raise InvalidInputError(
                "transfer.point moves in other waves than the crane ship: build both from one sea "
                "(sea.vessel_pair, or sea.second_vessel_motion(ship, ...))"
            )
        if isinstance(point, LandingPoint) and point.motion is ship and point.second.position != (0.0, 0.0):
            raise InvalidInputError(
                "transfer.point.motion is the crane ship's own motion: a LandingPoint takes the second vessel's "
                "(the second of sea.vessel_pair's two, or sea.second_vessel_motion(ship, second))"
            )
        if isinstance(point, MeasuredLandingPoint):
            if isinstance(ship, WaveShipMotion):
                raise InvalidInputError(
                    "transfer.point is a measured second vessel, but the crane ship moves in generated waves: "
                    "measure both (two records on one clock) or generate both"
                )
            first, last = point.start_time + self.t0, point.start_time + self.t0 + self.duration
            tolerance = 1e-9 * max(1.0, point.record.duration)
            if first < -tolerance or last > point.record.duration + tolerance:
                raise InvalidInputError(
                    f"transfer.point's record {point.record.source!r} covers 0 to {point.record.duration:g} s; the run "
                    f"needs {first:g} to {last:g} s of it (start_time {point.start_time:g} s + t0 to the run's end)"
                )
        compensation = transfer.compensation
        if compensation is not None:
            if not c.uses_reference:
                raise InvalidInputError(
                    f"transfer.compensation is not allowed with {type(c).__name__}: it regulates to the move's target, "
                    "so it has no reference for the hoist to compensate"
                )
            # Blended in from before the run's start, the reference would jump at t0; from after
            # its end (a run shortened) the compensation does nothing.
            if compensation.start < self.t0:
                raise InvalidInputError(
                    f"transfer.compensation.start = {compensation.start!r} s is not allowed: must be at or after the "
                    f"run's start t0 = {self.t0!r} s (the hoist's reference would jump there)"
                )
            if compensation.ramp < dt:
                raise InvalidInputError(
                    f"transfer.compensation.ramp = {compensation.ramp!r} s is not allowed: at least one step dt = {dt!r} s "
                    "(a shorter blend is a jump in the hoist's reference)"
                )
            if compensation.sensing is not None:
                if self.control_mode != "sampled":
                    raise InvalidInputError(
                        "transfer.compensation.sensing needs control_mode = 'sampled': the motion reference units are "
                        "read at the controller's samples"
                    )
                compensation.sensing.schedule(self.control_every * dt)
                period = compensation.sensing.period or self.control_every * dt
                if period > self.duration:
                    raise InvalidInputError(
                        f"transfer.compensation.sensing.period = {period!r} s is not allowed: at most the run's "
                        f"duration ({self.duration!r} s)"
                    )
        self._check_container_above_deck()

    def _check_container_above_deck(self) -> None:
        """The container's bottom above the deck at t0, reported with the fields that set it."""
        transfer = self.transfer
        assert transfer is not None
        t = np.array([self.t0])
        motion = self.ship_at(t)
        ship = None if motion is None else motion[0]
        bottom = float(payload_position(self.plant, self.initial_q, ship)[2]) - transfer.container_height
        deck = float(transfer.point.mean_position[2] + transfer.point.sample(t)[0, 6])
        if not bottom > deck:
            raise InvalidInputError(
                f"the container's bottom starts {deck - bottom:.4g} m below the deck it lands on (at {bottom:.4g} m "
                f"against the deck's {deck:.4g} m at t0): raise the start (move.start's rope length), or lower "
                "transfer.container_height, the second vessel's level or the landing point's height"
            )

    def _every(self, period: float) -> int:
        ratio = period / self.dt
        if not ratio <= MAX_STEPS:
            raise InvalidInputError(
                f"control_period = {period!r} s is not allowed: at most 2^36 steps dt = {self.dt!r} s"
            )
        every = round(ratio)
        if every < 1 or abs(ratio - every) > 1e-9 * ratio:
            raise InvalidInputError(
                f"control_period = {period!r} s is not allowed: must be a whole multiple of dt = {self.dt!r} s"
            )
        return every

    @cached_property
    def planned(self) -> ShapedReference | RopeScheduledShaper:
        """The move's reference generator for this plant's gravity, planned once (the run, its
        result and its metrics all use it)."""
        return self.move.plan(self.plant.gravity)

    def ship_at(self, t: np.ndarray) -> np.ndarray | None:
        """The ship's motion at times ``t``, (len(t), 9) (a constant row broadcast), as the run
        sees it (:func:`signal_values`); None in still water (``ship = None``)."""
        if self.ship is None:
            return None
        return np.broadcast_to(signal_values(self.ship, t), (len(t), 9))

    @property
    def initial_q(self) -> np.ndarray:
        """q at the start, ``[x, y, l, delta, theta]``: the move's start and ``initial_sway``
        (the rates start at zero)."""
        return np.concatenate(
            [np.asarray(self.move.start, dtype=float), np.asarray(self.initial_sway, dtype=float)]
        )

    @property
    def steps(self) -> int:
        """Number of RK4 steps, duration / dt."""
        return round(self.duration / self.dt)

    @property
    def control_every(self) -> int:
        """Integrator steps per control period (0 for continuous control)."""
        if self.control_mode == "continuous":
            return 0
        return 1 if self.control_period is None else self._every(float(self.control_period))

    def core_control(self) -> _core.Control:
        """The run's control side as the core takes it: the controller's law (None for
        :class:`OpenLoop`), its sample period in steps, whether it measures the ship, and the
        hardware. Only for the core's controllers; a Python callable is stepped from Python."""
        c = self.controller
        if not (is_core_controller(c) or isinstance(c, OpenLoop)):
            raise InvalidInputError("a Python controller is stepped from Python; it has no core control side")
        return _core.Control(
            c.core(self.plant) if is_core_controller(c) else None,
            every=self.control_every,
            motion_reference_unit=bool(self.motion_reference_unit),
            hardware=None if self.hardware.ideal else self.hardware.core(self.control_every * self.dt),
        )

    def replace(self, **changes: Any) -> Scenario:
        """A copy with some fields changed (checked again)."""
        return replace(self, **changes)


def signal_values(source: Any, t: np.ndarray) -> np.ndarray:
    """A signal source's values at times ``t``, as it gives them: the sea and a measured record
    through the core's generator (the same bits on every CPU: numpy's complex exponentials and
    matrix products are not), other sources by their ``sample``, a callable called, fixed values
    as they are. The caller checks the shape."""
    generator = getattr(source, "generator", None)
    if generator is not None and hasattr(generator, "sample"):
        values = generator.sample(t)
    elif hasattr(source, "sample"):
        values = source.sample(t)
    elif callable(source):
        values = source(t)
    else:
        values = source
    return np.asarray(values, dtype=float)


def _same_waves(a: Any, b: Any) -> bool:
    """Whether two wave fields are the same sea (the same object, or equal components)."""
    if a is b:
        return True
    if a is None or b is None:
        return False
    return bool(
        a.gravity == b.gravity
        and all(
            np.array_equal(np.asarray(getattr(a, f)), np.asarray(getattr(b, f)))
            for f in ("omega", "amplitude", "phase", "direction")
        )
    )


def _all_real(values: Any) -> bool:
    try:
        return all(isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_)) for v in values)
    except TypeError:
        return False
