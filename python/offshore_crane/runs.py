"""Running scenarios: :func:`simulate` one, :func:`simulate_batch` many in parallel.

A scenario is turned into a :class:`~offshore_crane._core.RunDescription`: the planned
reference as the shaped quintic's polynomials and impulses, the sea as its wave components,
the payload force as its parts. Rust expands them at every RK4 stage (nothing is sampled in
Python), runs the loop with the GIL released, accumulates the metrics
as it goes and returns only what the scenario asked for (``record_every``). Signals that only
Python can compute (a callable ship motion or payload force) are sampled on the half-step grid
``t0 + i dt/2`` and passed as arrays.

A controller written in Python (a callable, see :class:`~offshore_crane.control.ControllerCallable`)
is stepped through :class:`~offshore_crane.Simulator` one RK4 step at a time instead: every step
crosses into Python, so it is much slower (``benches/README.md`` gives the cost per step).

Ctrl-C stops a run (or a whole batch) within about 0.1 s (docs/runs.md) and raises
``KeyboardInterrupt``; its ``results`` attribute holds the results, complete for the runs
that had finished and ``status = "stopped"`` for the others.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from typing import Any, cast

import numpy as np

from . import _core
from ._core import InvalidInputError, RunDescription, Simulator, StopRequest
from .control import ControllerCallable, OpenLoop, is_core_controller
from .forces import PayloadForce
from .io.progress import Progress
from .landing import LandingReport
from .results import METRICS, Metrics, SimulationResult, metrics_from_arrays
from .scenario import Scenario, signal_values
from .sea.measured import MeasuredShipMotion
from .sea.vessel import WaveShipMotion
from .transfer import compensated_reference

__all__ = ["simulate", "simulate_batch", "describe", "Simulator", "Metrics", "SimulationResult"]


def _sample(source: Any, t: np.ndarray, width: int, name: str) -> np.ndarray | None:
    """A signal source as None, one row, or an array of len(t) rows."""
    if source is None:
        return None
    values = signal_values(source, t)
    if values.shape == (width,) or values.shape == (len(t), width):
        return values
    raise InvalidInputError(
        f"{name} must give shape ({width},) or ({len(t)}, {width}) at the {len(t)} half-step times; got {values.shape}"
    )


def _check_memory(what: str, nbytes: int) -> None:
    """MemoryError before a large array is made, if it exceeds the memory available."""
    free = _core.available_memory()
    if free is not None and nbytes > free:
        raise MemoryError(
            f"{what} needs {nbytes / 1e9:.3f} GB but {free / 1e9:.3f} GB of memory are available: a signal only "
            "Python can compute is sampled at every half step; generate it in Rust (a sea state, the forces of "
            "offshore_crane.forces, a measured record) or shorten the run"
        )


def _half_steps(s: Scenario, width: int = 9) -> np.ndarray:
    # The times and the samples of one source (at most 9 columns) at every half step.
    _check_memory(
        f"sampling a signal at the {2 * s.steps + 1} half steps of run {s.name!r}",
        8 * (1 + width) * (2 * s.steps + 1),
    )
    return s.t0 + 0.5 * s.dt * np.arange(2 * s.steps + 1)


class _Cache:
    """Half-step samples shared by the scenarios of one batch that use the same source on the
    same grid (sampling a measured record or a callable is the dear part of preparing a run)."""

    def __init__(self) -> None:
        self._store: dict[tuple[Any, ...], tuple[Any, Any]] = {}

    def get(self, kind: str, source: Any, s: Scenario, make: Callable[[], Any]) -> Any:
        key = (kind, id(source), s.steps, s.dt, s.t0, s.plant.gravity)
        if key not in self._store:
            # The source is kept with its samples so that its id cannot be reused meanwhile.
            self._store[key] = (source, make())
        return self._store[key][1]


def describe(s: Scenario, cache: _Cache | None = None, reference: Any = None) -> RunDescription:
    """The :class:`~offshore_crane._core.RunDescription` of a scenario with one of the core's
    controllers (or :class:`OpenLoop`); checked completely, so it can run. ``reference``, if
    given, is what the controller tracks in place of the move: ``(position, velocity,
    acceleration)`` of x, y, l at the run's half steps, (2N + 1, 3) each (see :func:`simulate`).

    Raises
    ------
    InvalidInputError
        Naming the run, the field, the value and what is allowed.
    """
    if not (is_core_controller(s.controller) or isinstance(s.controller, OpenLoop)):
        raise InvalidInputError(f"run {s.name!r}: a Python controller is stepped from Python; use simulate()")
    cache = cache or _Cache()
    plan = s.planned  # a ShapedReference or a RopeScheduledShaper: both are generated in Rust
    planned: Any = plan.generator
    if reference is not None:
        if s.transfer is not None and s.transfer.compensation is not None:
            raise InvalidInputError(
                f"run {s.name!r}: reference is not allowed with transfer.compensation: the compensation is the "
                "reference the controller tracks (leave one of them out)"
            )
        if not s.controller.uses_reference:
            raise InvalidInputError(
                f"run {s.name!r}: reference is not allowed: {type(s.controller).__name__} regulates to the move's target"
            )
    elif s.transfer is not None and s.transfer.compensation is not None:
        # The move's reference with the deck's relative heave (not cached: it depends on the
        # move and the ship as well as the transfer).
        c = s.transfer.compensation
        reference = compensated_reference(s, s.transfer.point, c.start, c.ramp, c.sensing)
    elif s.controller.uses_reference:
        reference = planned
    else:
        reference = (np.asarray(s.move.target, dtype=float), np.zeros(3), np.zeros(3))
    ship: Any = s.ship
    if isinstance(ship, (WaveShipMotion, MeasuredShipMotion)):
        ship = ship.generator
    elif ship is not None:
        ship = cache.get("ship", s.ship, s, lambda: _sample(s.ship, _half_steps(s), 9, "ship"))
    parts = s.payload_force.parts() if isinstance(s.payload_force, PayloadForce) else None
    force = None
    if s.payload_force is not None and parts is None:
        force = cache.get(
            "force", s.payload_force, s, lambda: _sample(s.payload_force, _half_steps(s), 3, "payload_force")
        )
    q0 = s.initial_q
    return RunDescription(
        label=s.name,
        plant=s.plant,
        control=s.core_control(),
        q0=q0,
        qd0=np.zeros(5),
        dt=s.dt,
        steps=s.steps,
        t0=s.t0,
        reference=reference,
        planned=planned,
        ship=ship,
        payload_force=force,
        force_parts=parts or [],
        record_every=s.record_every,
        scoring=_core.Scoring(
            target=np.asarray(s.move.target, dtype=float),
            arrival_time=float(plan.end_time),
            move_start_time=float(s.move.start_time),
            position_tolerance=s.position_tolerance,
            sway_tolerance=s.sway_tolerance,
        ),
        landing=None if s.transfer is None else s.transfer.core(),
    )


def _result(s: Scenario, out: _core.RunOutput, arrival: float) -> SimulationResult:
    return SimulationResult(
        scenario=s,
        t=out.t,
        q=out.q,
        qd=out.qd,
        u=out.u,
        applied=out.applied,
        sliding=out.sliding,
        gain=out.gain,
        arrival_time=arrival,
        status=out.status,
        stop_reason="completed" if out.status == "completed" else out.message,
        final_time=out.last_time,
        final_q=out.last_q,
        final_qd=out.last_qd,
        streamed_metrics=dict(out.metrics),
        landing=(
            LandingReport.from_core(
                (out.touchdown, out.relift_time, out.recontact),
                held=s.transfer is not None and s.transfer.on_touchdown == "hold",
            )
            if out.watched_landing
            else None
        ),
    )


def _arrival(s: Scenario) -> float:
    return float(s.planned.end_time)


def _interrupted(e: KeyboardInterrupt, scenarios: Sequence[Scenario]) -> KeyboardInterrupt:
    outputs = getattr(e, "results", None)
    if outputs is not None:
        e.results = [_result(s, o, _arrival(s)) for s, o in zip(scenarios, outputs, strict=False)]  # type: ignore[attr-defined]
    return e


def simulate(scenario: Scenario, reference: Any = None) -> SimulationResult:
    """Runs one closed-loop scenario.

    ``reference`` (optional, the core's controllers only) replaces the move as what the
    controller tracks: ``(position, velocity, acceleration)`` of x, y, l, each (2N + 1, 3) at
    the half steps ``t0 + (dt/2) i`` (``integrate.half_step_times``), e.g. the move with the
    hoist compensating a landing deck's relative heave (``offshore_crane.transfer``). The
    metrics are still measured against the move's target and arrival.

    With one of the core's controllers (or :class:`OpenLoop`, where ideal drives follow the
    reference exactly) the whole run is expanded and executed in Rust. With a Python callable
    the plant is stepped from Python (:class:`Simulator`); the callable is sampled every
    ``control_period`` and its output held.

    A run that diverges is returned with ``status = "diverged"`` and the reason in
    ``stop_reason``, holding everything up to the last good state.

    Raises
    ------
    InvalidInputError
        For a scenario that cannot run (the message names the run, the field, the value and
        the range).
    MemoryError
        If the record asked for does not fit in memory (record fewer steps: ``record_every``).
    KeyboardInterrupt
        On Ctrl-C, with the stopped run as ``results[0]``.
    """
    if not (is_core_controller(scenario.controller) or isinstance(scenario.controller, OpenLoop)):
        if reference is not None:
            raise InvalidInputError(f"run {scenario.name!r}: reference is for the core's controllers")
        return _simulate_python(scenario)
    return _simulate_core(scenario, reference)


def _simulate_core(scenario: Scenario, reference: Any = None) -> SimulationResult:
    d = describe(scenario, reference=reference)
    try:
        out = _core.run(d)
    except KeyboardInterrupt as e:
        raise _interrupted(e, [scenario]) from None
    return _result(scenario, out, _arrival(scenario))


def simulate_batch(
    scenarios: Sequence[Scenario],
    threads: int | None = None,
    progress: bool | None = False,
    stop: StopRequest | None = None,
) -> list[SimulationResult]:
    """Runs scenarios in parallel threads in Rust; results come back in order.

    Every scenario is described and checked before any runs: an error names
    ``scenarios[i]`` and its label. ``threads`` = None uses every core (more threads than
    cores or runs cannot help and are not started). A run that diverges is a result with its
    status; the others are unaffected. Python controllers cannot run in a batch.

    ``progress`` reports the runs done (:class:`~offshore_crane.io.progress.Progress`: True a
    bar on a terminal and a line every few seconds elsewhere, None a bar on a terminal only,
    False nothing); the batch then runs in chunks of :data:`PROGRESS_CHUNK` runs a thread, each
    run's result the same as in one batch. A chunk waits for its slowest run, so runs of very
    different lengths leave cores idle at the end of each chunk (a few per cent for the
    paper's runs; none without ``progress``).

    ``stop`` (a :class:`~offshore_crane.StopRequest`) lets another thread stop the batch: after
    ``stop.set()`` every run stops where it is (within about a thousand steps) and the results
    come back, those runs with status ``"stopped"`` (Ctrl-C reaches only a batch on Python's
    main thread).
    """
    scenarios = list(scenarios)
    if stop is not None and not isinstance(stop, StopRequest):
        raise InvalidInputError(
            f"stop = {stop!r} is not allowed: must be an offshore_crane.StopRequest or None"
        )
    if threads is not None and (
        isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1
    ):
        raise InvalidInputError(
            f"threads = {threads!r} is not allowed: must be an integer >= 1, or None for every core"
        )
    cache = _Cache()
    descriptions = []
    for i, s in enumerate(scenarios):
        if not isinstance(s, Scenario):
            raise InvalidInputError(f"scenarios[{i}] = {s!r} is not allowed: must be a Scenario")
        try:
            if not (is_core_controller(s.controller) or isinstance(s.controller, OpenLoop)):
                raise InvalidInputError("a Python controller cannot run in a batch; use simulate()")
            descriptions.append(describe(s, cache))
        except InvalidInputError as e:
            raise type(e)(f"scenarios[{i}] ({s.name or 'unnamed'}): {e}") from None
    bar = Progress(len(descriptions), "run", "simulate_batch", progress)
    size = len(descriptions) if bar.mode == "off" else PROGRESS_CHUNK * (threads or os.cpu_count() or 1)
    outputs: list[Any] = []
    try:
        for start in range(0, len(descriptions), max(size, 1)):
            chunk = descriptions[start : start + size]
            outputs += _core.run_batch(chunk, threads, stop)
            bar.update(len(chunk))
    except KeyboardInterrupt as e:
        # Every run has its result, as in one batch: the finished chunks', the interrupted
        # chunk's (stopped where they were), and a stopped empty one for each run not started.
        done = [_result(s, o, _arrival(s)) for s, o in zip(scenarios, outputs, strict=False)]
        partial = [
            _result(s, o, _arrival(s))
            for s, o in zip(scenarios[len(done) :], getattr(e, "results", None) or [], strict=False)
        ]
        done += partial
        e.results = done + [_not_started(s) for s in scenarios[len(done) :]]  # type: ignore[attr-defined]
        raise e from None
    finally:
        bar.close()
    return [_result(s, o, _arrival(s)) for s, o in zip(scenarios, outputs, strict=True)]


def _not_started(s: Scenario) -> SimulationResult:
    """The result of a run a Ctrl-C stopped before it took a step: its initial state, no
    samples, every metric NaN."""
    q0 = s.initial_q
    empty3 = np.zeros((0, 3))
    return SimulationResult(
        scenario=s,
        t=np.zeros(0),
        q=np.zeros((0, 5)),
        qd=np.zeros((0, 5)),
        u=empty3,
        applied=empty3,
        sliding=empty3,
        gain=empty3,
        arrival_time=_arrival(s),
        status="stopped",
        stop_reason=f"stopped (Ctrl-C) before its first step at t = {s.t0:g} s",
        final_time=float(s.t0),
        final_q=q0,
        final_qd=np.zeros(5),
        streamed_metrics=dict.fromkeys(METRICS, math.nan),
    )


PROGRESS_CHUNK = 4
"""Runs a thread per chunk when :func:`simulate_batch` reports progress (a few seconds of work
for the paper's 40 s runs, against about 10 us of a batch's fixed cost)."""


def _simulate_python(s: Scenario) -> SimulationResult:
    # simulate() sends the core's laws and OpenLoop to the core: what is left is a callable.
    controller = cast(ControllerCallable, s.controller)
    half = _half_steps(s)
    ship = _sample(s.ship, half, 9, "ship")
    force = _sample(s.payload_force, half, 3, "payload_force")
    steps, every = s.steps, s.control_every
    _check_memory(
        f"recording the {steps + 1} steps of the Python-controlled run {s.name!r}", 8 * 16 * (steps + 1)
    )
    sim = Simulator(s.plant, s.dt, steps, ship, force, s.t0)
    q0 = s.initial_q
    sim.reset(q0, np.zeros(5))
    plan = s.planned
    reference = plan.sample(half[::2])
    rows = np.stack([reference.position, reference.velocity, reference.acceleration], axis=1)
    n = steps + 1
    q, qd, u = np.empty((n, 5)), np.empty((n, 5)), np.empty((n, 3))
    q[0], qd[0] = q0, 0.0
    held = np.zeros(3)
    stop = None
    k = 0
    try:
        for k in range(n):
            if k % every == 0:
                measured = None
                if s.motion_reference_unit and ship is not None:
                    measured = (ship if ship.ndim == 1 else ship[2 * k]).copy()
                # Copies: the controller may change its arguments without touching the record.
                try:
                    raw = controller(
                        float(reference.t[k]), q[k].copy(), qd[k].copy(), rows[k].copy(), measured
                    )
                except Exception as e:
                    # Keep what was computed: every sample before the one the controller failed on.
                    why = f"the Python controller raised {type(e).__name__} at t = {reference.t[k]}"
                    e.partial = _python_result(s, plan, reference, q, qd, u, k, "stopped", why) if k else None  # type: ignore[attr-defined]
                    raise
                try:
                    held = np.asarray(raw, dtype=float)
                except (TypeError, ValueError):
                    held = np.full(1, np.nan)
                if held.shape != (3,) or not np.all(np.isfinite(held)):
                    raise InvalidInputError(
                        f"the Python controller returned {raw!r} at t = {reference.t[k]}: "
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
    except KeyboardInterrupt as e:
        # Ctrl-C: keep the samples before the one being computed.
        why = f"stopped after t = {reference.t[max(k - 1, 0)]} s: interrupted"
        e.results = [_python_result(s, plan, reference, q, qd, u, k, "stopped", why)] if k else []  # type: ignore[attr-defined]
        raise
    return _python_result(
        s, plan, reference, q, qd, u, k + 1, "completed" if stop is None else "diverged", stop
    )


def _python_result(
    s: Scenario,
    plan: Any,
    reference: Any,
    q: np.ndarray,
    qd: np.ndarray,
    u: np.ndarray,
    kept: int,
    status: str,
    stop: str | None,
) -> SimulationResult:
    """The result of a Python-controlled run from its first ``kept`` samples (with its metrics
    computed from the arrays)."""
    arrays = {
        "t": reference.t[:kept],
        "q": q[:kept],
        "qd": qd[:kept],
        "u": u[:kept],
        "sliding": np.zeros((kept, 3)),
        "gain": np.zeros((kept, 3)),
    }
    base = {
        "scenario": s,
        "arrival_time": float(plan.end_time),
        "status": status,
        "stop_reason": "completed" if stop is None else stop,
        "final_time": float(reference.t[kept - 1]),
        "final_q": q[kept - 1].copy(),
        "final_qd": qd[kept - 1].copy(),
    }
    m = metrics_from_arrays(SimulationResult(**base, **arrays), s.position_tolerance, s.sway_tolerance)
    if s.record_every != 1:
        keep = np.zeros(kept, dtype=bool)
        if s.record_every:
            keep[:: s.record_every] = True
            keep[-1] = True
        arrays = {name: a[keep] for name, a in arrays.items()}
    return SimulationResult(**base, **arrays, streamed_metrics=m.as_dict())
