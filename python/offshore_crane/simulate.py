"""Closed-loop scenarios: plan, sample the disturbances, run the loop in Rust, measure.

:func:`simulate` takes a :class:`Scenario` (plant, controller, planned move, disturbances,
duration and steps) and returns a :class:`SimulationResult` with named arrays and
:meth:`SimulationResult.metrics`. Python plans the reference and samples the ship motion and
the payload force on the integrator's half-step grid; the whole loop then runs in Rust with
the GIL released. :func:`simulate_batch` runs many scenarios on parallel threads in Rust.

A controller written in Python (a callable, see :class:`~offshore_crane.control.ControllerCallable`)
is stepped through :class:`Simulator` one RK4 step at a time instead: every step crosses
into Python, so it is much slower (``benches/README.md`` gives the cost per step).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Callable, Optional, Sequence, Union

import numpy as np

from . import _core
from ._core import CraneParams, InvalidInputError, Simulator
from .control import ASMC, TPPD, TPSMC, Controller, OpenLoop
from .integrate import CoordinateViews
from .trajectory import Move, Reference

__all__ = ["Scenario", "SimulationResult", "Metrics", "simulate", "simulate_batch", "Simulator", "SignalSource"]

SignalSource = Union[None, np.ndarray, Sequence[float], Callable[[np.ndarray], np.ndarray], Any]
"""A prescribed signal: None, a constant row, an array sampled at the half-step times, an
object with ``.sample(t) -> (len(t), width)``, or a callable ``f(t) -> (len(t), width)``."""

CONTROL_MODES = ("sampled", "continuous")


@dataclass(frozen=True)
class Scenario:
    """Everything a closed-loop run needs.

    Parameters
    ----------
    plant : CraneParams
        The crane being simulated.
    controller : TPSMC, ASMC, TPPD or a callable
        The controller; its ``model`` (default: the plant's parameters) is what it believes.
    move : Move
        The planned transport (quintic and shaper). Tracked by TP-SMC and TP-PD; ASMC
        regulates to ``move.target``. Metrics are measured against it for all.
    duration : float
        Simulated time, s (> 0).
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
        A label for tables and plots.
    """

    plant: CraneParams = field(default_factory=CraneParams)
    controller: Controller = field(default_factory=TPSMC)
    move: Move = field(default_factory=Move)
    duration: float = 30.0
    dt: float = 1e-3
    control_period: Optional[float] = None
    control_mode: str = "sampled"
    motion_reference_unit: bool = True
    initial_sway: tuple[float, float] = (0.0, 0.0)
    ship: SignalSource = None
    payload_force: SignalSource = None
    t0: float = 0.0
    name: str = ""

    @property
    def steps(self) -> int:
        """Number of RK4 steps, round(duration / dt)."""
        return int(round(self.duration / self.dt))

    def replace(self, **changes: Any) -> "Scenario":
        """A copy with some fields changed."""
        return replace(self, **changes)


@dataclass(frozen=True)
class Metrics:
    """The quantities of the paper's Table 3 and more; see :meth:`SimulationResult.metrics`."""

    rmse_x: float
    rmse_y: float
    max_lateral_sway: float
    max_longitudinal_sway: float
    max_fx: float
    max_fy: float
    max_fl: float
    residual_lateral_sway: float
    residual_longitudinal_sway: float
    settling_time: float
    rmse_after_arrival_x: float
    rmse_after_arrival_y: float
    rmse_after_arrival_l: float

    def as_dict(self) -> dict[str, float]:
        """The metrics by name."""
        return dict(self.__dict__)


@dataclass(frozen=True)
class SimulationResult(CoordinateViews):
    """The arrays of a closed-loop run, sampled at the integrator's steps.

    Attributes
    ----------
    scenario : Scenario
    t : (K,) s
    q, qd : (K, 5)
        ``[x, y, l, delta, theta]`` and rates.
    u : (K, 3) N
        The control in force at each time (held between samples of a digital controller).
    sliding : (K, 3) m/s
        The sliding variable s (zeros for TP-PD and Python controllers).
    gain : (K, 3) N
        The switching gain (K of TP-SMC, ASMC's adaptive K(t)).
    reference : Reference
        The planned (shaped) reference at ``t``.
    arrival_time : float
        When the planned reference reaches the target, s.
    complete : bool
        False if the run stopped early; ``stop_reason`` says why.
    stop_reason : str
    """

    scenario: Scenario
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    u: np.ndarray
    sliding: np.ndarray
    gain: np.ndarray
    reference: Reference
    arrival_time: float
    complete: bool
    stop_reason: str

    @property
    def stop_summary(self) -> str:
        """"completed", or when and why the run stopped, in one short line."""
        if self.complete:
            return "completed"
        reason = self.stop_reason
        if "): " in reason:
            reason = reason.split("): ", 1)[1]
        return f"stopped at {self.t[-1]:.3f} s: {reason.split(';')[0]}"

    def metrics(self, position_tolerance: float = 0.05, sway_tolerance: float = 0.01) -> Metrics:
        """Performance measures, computed over the samples of the run:

        * ``rmse_x``, ``rmse_y``: ``sqrt(mean((x - x_ref)^2))`` over the whole run against the
          planned shaped reference (the paper's Table 3 RMSE), m;
        * ``max_lateral_sway``, ``max_longitudinal_sway``: ``max |delta|``, ``max |theta|``, rad;
        * ``max_fx``, ``max_fy``, ``max_fl``: ``max |u_i|``, N;
        * ``residual_lateral_sway``, ``residual_longitudinal_sway``: ``max |delta|``,
          ``max |theta|`` over ``t >= arrival_time`` (NaN if the run ends before), rad;
        * ``settling_time``: time from the move's start to the first instant after which, to the
          end of the run, every actuated axis stays within ``position_tolerance`` (m) of the
          target and both sway angles within ``sway_tolerance`` (rad); NaN if that never holds;
        * ``rmse_after_arrival_x/_y/_l``: ``sqrt(mean((q_i - target_i)^2))`` over
          ``t >= arrival_time``, m (NaN if the run ends before).
        """
        target = np.asarray(self.scenario.move.target, dtype=float)
        after = self.t >= self.arrival_time - 1e-12

        def rms(v: np.ndarray) -> float:
            return float(np.sqrt(np.mean(v**2))) if v.size else math.nan

        def peak(v: np.ndarray) -> float:
            return float(np.max(np.abs(v))) if v.size else math.nan

        inside = (np.abs(self.q[:, :3] - target) <= position_tolerance).all(axis=1) & (
            np.abs(self.q[:, 3:]) <= sway_tolerance
        ).all(axis=1)
        outside = np.nonzero(~inside)[0]
        if not self.complete or not inside[-1]:
            settling = math.nan
        else:
            first = 0 if outside.size == 0 else outside[-1] + 1
            settling = float(self.t[first] - self.scenario.move.start_time)
        e = self.q[:, :3] - self.reference.position
        return Metrics(
            rmse_x=rms(e[:, 0]),
            rmse_y=rms(e[:, 1]),
            max_lateral_sway=peak(self.q[:, 3]),
            max_longitudinal_sway=peak(self.q[:, 4]),
            max_fx=peak(self.u[:, 0]),
            max_fy=peak(self.u[:, 1]),
            max_fl=peak(self.u[:, 2]),
            residual_lateral_sway=peak(self.q[after, 3]),
            residual_longitudinal_sway=peak(self.q[after, 4]),
            settling_time=settling,
            rmse_after_arrival_x=rms(self.q[after, 0] - target[0]),
            rmse_after_arrival_y=rms(self.q[after, 1] - target[1]),
            rmse_after_arrival_l=rms(self.q[after, 2] - target[2]),
        )


def _sample(source: SignalSource, t: np.ndarray, width: int, name: str) -> Optional[np.ndarray]:
    """A signal source as None, one row, or an array of len(t) rows."""
    if source is None:
        return None
    if hasattr(source, "sample"):
        values = source.sample(t)
    elif callable(source):
        values = source(t)
    else:
        values = source
    values = np.asarray(values, dtype=float)
    if values.shape == (width,) or values.shape == (len(t), width):
        return values
    raise InvalidInputError(
        f"{name} must give shape ({width},) or ({len(t)}, {width}) at the {len(t)} half-step times; got {values.shape}"
    )


def _control_every(s: Scenario) -> int:
    if s.control_mode not in CONTROL_MODES:
        raise InvalidInputError(f"control_mode = {s.control_mode!r} is not allowed: must be one of {', '.join(CONTROL_MODES)}")
    if s.control_mode == "continuous":
        if s.control_period is not None:
            raise InvalidInputError("control_period only applies to control_mode = 'sampled'")
        return 0
    period = s.dt if s.control_period is None else float(s.control_period)
    if not math.isfinite(period) or period <= 0:
        raise InvalidInputError(f"control_period = {period!r} is not allowed: must be finite and > 0 s")
    ratio = period / s.dt
    every = int(round(ratio))
    if every < 1 or abs(ratio - every) > 1e-9 * ratio:
        raise InvalidInputError(
            f"control_period = {period!r} s is not allowed: must be a whole multiple of dt = {s.dt!r} s"
        )
    return every


def _check(s: Scenario) -> None:
    for name in ("duration", "dt"):
        v = getattr(s, name)
        if not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise InvalidInputError(f"{name} = {v!r} is not allowed: must be finite and > 0 s")
    if s.steps < 1:
        raise InvalidInputError(f"duration = {s.duration!r} s is shorter than one step dt = {s.dt!r} s")
    sway = np.asarray(s.initial_sway, dtype=float)
    if sway.shape != (2,) or not np.all(np.isfinite(sway)):
        raise InvalidInputError(f"initial_sway = {s.initial_sway!r} is not allowed: must be 2 finite angles [delta, theta] in rad")


@dataclass(frozen=True)
class _Signals:
    """A scenario's sampled inputs: the planned reference at the half steps, the disturbances,
    and the controller's period in steps (0 = continuous)."""

    steps: int
    every: int
    reference: Reference
    arrival: float
    ship: Optional[np.ndarray]
    payload_force: Optional[np.ndarray]
    q0: np.ndarray

    def at_steps(self) -> Reference:
        r = self.reference
        return Reference(r.t[::2], r.position[::2], r.velocity[::2], r.acceleration[::2])


def _signals(s: Scenario, cache: Optional[dict] = None) -> _Signals:
    """The scenario's sampled inputs. ``cache`` (a dict kept for one batch) reuses the samples
    of a ship, force or move that several scenarios share on the same time grid: sampling a
    sea state is the dearest part of preparing a run."""
    _check(s)
    every = _control_every(s)
    steps = s.steps
    grid = (steps, float(s.dt), float(s.t0))
    half = s.t0 + 0.5 * s.dt * np.arange(2 * steps + 1)

    def once(kind: str, source: Any, make: Callable[[], Any], extra: tuple = ()) -> Any:
        if cache is None or source is None:
            return make()
        key = (kind, id(source), grid, extra)
        if key not in cache:
            # The source is kept with its samples so that its id cannot be reused meanwhile.
            cache[key] = (source, make())
        return cache[key][1]

    planned = s.move.plan(s.plant.gravity)
    return _Signals(
        steps=steps,
        every=every,
        reference=once("move", s.move, lambda: planned.sample(half), (s.plant.gravity,)),
        arrival=float(planned.end_time),
        ship=once("ship", s.ship, lambda: _sample(s.ship, half, 9, "ship")),
        payload_force=once("force", s.payload_force, lambda: _sample(s.payload_force, half, 3, "payload_force")),
        q0=np.concatenate([np.asarray(s.move.start, dtype=float), np.asarray(s.initial_sway, dtype=float)]),
    )


def _job(s: Scenario, g: _Signals) -> dict[str, Any]:
    """The dict the core's closed loop reads."""
    if s.controller.uses_reference:
        r = g.reference
        tracked = (r.position, r.velocity, r.acceleration)
    else:
        tracked = (np.asarray(s.move.target, dtype=float), np.zeros(3), np.zeros(3))
    return {
        "plant": s.plant,
        "model": s.controller.model or s.plant,
        "controller": s.controller.spec(),
        "q0": g.q0,
        "qd0": np.zeros(5),
        "dt": float(s.dt),
        "steps": g.steps,
        "t0": float(s.t0),
        "reference_position": tracked[0],
        "reference_velocity": tracked[1],
        "reference_acceleration": tracked[2],
        "ship": g.ship,
        "payload_force": g.payload_force,
        "control_every": g.every,
        "motion_reference_unit": bool(s.motion_reference_unit),
    }


def _result(s: Scenario, raw: tuple, reference: Reference, arrival: float) -> SimulationResult:
    t, q, qd, u, sliding, gain, divergence = raw
    k = len(t)
    cut = Reference(reference.t[:k], reference.position[:k], reference.velocity[:k], reference.acceleration[:k])
    return SimulationResult(
        scenario=s,
        t=t,
        q=q,
        qd=qd,
        u=u,
        sliding=sliding,
        gain=gain,
        reference=cut,
        arrival_time=arrival,
        complete=divergence is None,
        stop_reason="completed" if divergence is None else divergence["message"],
    )


def _is_core_controller(c: Any) -> bool:
    return isinstance(c, (TPSMC, ASMC, TPPD))


def simulate(scenario: Scenario) -> SimulationResult:
    """Runs one closed-loop scenario.

    With one of the core's controllers the whole loop runs in Rust; :class:`OpenLoop` moves
    the drives exactly along the reference (``integrate_prescribed_motion``). With a Python callable
    the plant is stepped from Python (:class:`Simulator`); the callable is sampled every
    ``control_period`` and its output held (``control_mode = "continuous"`` is not available
    for Python controllers).

    A run that diverges is returned with ``complete = False`` and the reason in
    ``stop_reason``, holding everything up to the last good state.

    Raises
    ------
    InvalidInputError
        For a scenario that cannot run (the message names the field, the value and the range).
    """
    if isinstance(scenario.controller, OpenLoop):
        return _simulate_open_loop(scenario)
    if not _is_core_controller(scenario.controller):
        if not callable(scenario.controller):
            raise InvalidInputError(
                f"controller = {scenario.controller!r} is not allowed: must be TPSMC, ASMC, TPPD, OpenLoop or a callable"
            )
        return _simulate_python(scenario)
    g = _signals(scenario)
    return _result(scenario, _core.run_closed_loop_job(_job(scenario, g)), g.at_steps(), g.arrival)


def simulate_batch(scenarios: Sequence[Scenario], threads: Optional[int] = None) -> list[SimulationResult]:
    """Runs scenarios in parallel threads in Rust; results come back in order.

    ``threads`` = None uses every core. Open-loop runs are computed alongside (they are
    integrations without a controller); Python controllers cannot run in a batch.
    """
    results: list[Optional[SimulationResult]] = [None] * len(scenarios)
    batch = []
    cache: dict = {}
    for i, s in enumerate(scenarios):
        if isinstance(s.controller, OpenLoop):
            results[i] = _simulate_open_loop(s)
        elif _is_core_controller(s.controller):
            batch.append((i, s, _signals(s, cache)))
        else:
            raise InvalidInputError(f"scenarios[{i}]: a Python controller cannot run in a batch; use simulate()")
    raws = _core.run_closed_loop_batch([_job(s, g) for _, s, g in batch], threads)
    for (i, s, g), raw in zip(batch, raws):
        results[i] = _result(s, raw, g.at_steps(), g.arrival)
    return [r for r in results if r is not None]


def _simulate_python(s: Scenario) -> SimulationResult:
    if s.control_mode != "sampled":
        raise InvalidInputError("control_mode = 'continuous' is not available for a Python controller")
    g = _signals(s)
    steps, every, ship = g.steps, g.every, g.ship
    sim = Simulator(s.plant, s.dt, steps, g.ship, g.payload_force, s.t0)
    sim.reset(g.q0, np.zeros(5))
    reference = g.at_steps()
    rows = np.stack([reference.position, reference.velocity, reference.acceleration], axis=1)
    n = steps + 1
    q, qd, u = np.empty((n, 5)), np.empty((n, 5)), np.empty((n, 3))
    q[0], qd[0] = g.q0, 0.0
    held = np.zeros(3)
    stop = None
    k = 0
    for k in range(n):
        if k % every == 0:
            measured = None
            if s.motion_reference_unit and ship is not None:
                measured = ship if ship.ndim == 1 else ship[2 * k]
            held = np.asarray(s.controller(reference.t[k], q[k], qd[k], rows[k], measured), dtype=float)
            if held.shape != (3,) or not np.all(np.isfinite(held)):
                raise InvalidInputError(
                    f"the Python controller returned {held!r} at t = {reference.t[k]}: "
                    "it must return 3 finite forces [fx, fy, fl]"
                )
        u[k] = held
        if k == steps:
            break
        try:
            _, q[k + 1], qd[k + 1] = sim.step(held)
        except _core.SimulationDivergedError as e:
            stop = str(e)
            break
    kept = k + 1
    zeros = np.zeros((kept, 3))
    raw = (reference.t[:kept], q[:kept], qd[:kept], u[:kept], zeros, zeros, None if stop is None else {"message": stop})
    return _result(s, raw, reference, g.arrival)


def _simulate_open_loop(s: Scenario) -> SimulationResult:
    if s.control_mode != "sampled" or s.control_period not in (None, s.dt):
        raise InvalidInputError("an open-loop run has no controller: leave control_mode and control_period unset")
    g = _signals(s)
    r = g.reference
    t, q, qd, u, divergence = _core.integrate_prescribed_motion(
        s.plant, r.position, r.velocity, r.acceleration, s.dt, g.q0[3:], np.zeros(2), g.ship, g.payload_force, s.t0
    )
    zeros = np.zeros((len(t), 3))
    return _result(s, (t, q, qd, u, zeros, zeros, divergence), g.at_steps(), g.arrival)
