"""Landing a container on the second vessel's moving deck: when and how the container's bottom
meets it, from a recorded track, and the hoist's relative-motion compensation
(``docs/transfer.md``).

A scenario's :class:`~offshore_crane.landing.Transfer` has the core watch the landing inside the
run (``SimulationResult.landing``). :func:`find_touchdown` and :func:`touchdown_of_track` run the
same watch (``_core.watch_landing``) over a track already recorded at every step: the first
instant the container's bottom reaches the deck, located inside the integrator step by the core
(the payload's height as the step's cubic Hermite interpolant, the deck's evaluated by its
generator; to 1e-12 s), with what offshore lifting standards judge a landing by: the relative
vertical velocity, whether the deck was rising or falling, the horizontal offset from the
landing point and the container's horizontal velocity relative to it, and the sway then.

Contact is a point: the container's bottom against the deck's height at the landing point (no
footprint, no corner first, and no check that the box is over the deck at all: ``offset`` says
how far off it is).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import _core
from ._checks import positive
from .errors import InvalidInputError
from .integrate import half_step_times
from .landing import STANDARD_CONTAINER_HEIGHT, MotionSensing, Touchdown, Transfer
from .model import CraneParams, payload_position
from .results import SimulationResult
from .scenario import Scenario
from .sea.two_vessels import LandingPoint, MeasuredLandingPoint

__all__ = ["Touchdown", "find_touchdown", "touchdown_of_track", "deck_clearance", "compensated_reference"]


def touchdown_of_track(
    params: CraneParams,
    t0: float,
    dt: float,
    q: ArrayLike,
    qd: ArrayLike,
    ship: ArrayLike | None,
    point: LandingPoint | MeasuredLandingPoint,
    container_height: float = STANDARD_CONTAINER_HEIGHT,
) -> Touchdown | None:
    """The first touchdown of the crane's payload, at ``q``, ``qd`` (N, 5) every ``dt`` from
    ``t0`` on a ship moving as ``ship`` ((N, 9) at the same instants, or None for still water),
    hanging a container ``container_height`` m tall (default: a standard 8'6" box) from the
    rope's end, on the deck point ``point``. None if the container never reaches it."""
    q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
    if q.ndim != 2 or q.shape[1] != 5 or qd.shape != q.shape or len(q) < 2:
        raise InvalidInputError(f"q and qd must both be (N, 5) with N >= 2; got {q.shape} and {qd.shape}")
    landing = Transfer(point, positive("container_height", container_height, "m")).core()
    first, _, _ = _core.watch_landing(landing, params, float(t0), float(dt), q, qd, ship)
    return None if first is None else Touchdown.from_core(first)


def find_touchdown(
    result: SimulationResult,
    point: LandingPoint | MeasuredLandingPoint,
    container_height: float = STANDARD_CONTAINER_HEIGHT,
) -> Touchdown | None:
    """The first touchdown of a run's container on ``point`` (see :func:`touchdown_of_track`).
    The run must record every step (``record_every = 1``, the default)."""
    s = result.scenario
    if s.record_every != 1:
        raise InvalidInputError(
            f"record_every = {s.record_every!r}: a touchdown is located between recorded steps, so every step must be recorded"
        )
    ship = s.ship_at(np.asarray(result.t, dtype=float))
    return touchdown_of_track(s.plant, s.t0, s.dt, result.q, result.qd, ship, point, container_height)


def deck_clearance(result: SimulationResult) -> np.ndarray:
    """How far the container's bottom is above the landing point's deck at each of a run's
    recorded times ``result.t`` (m; zero at touchdown, negative after it in a held run: the
    rope's slack, to first order in the sway), for a run of a scenario with a ``transfer``."""
    s = result.scenario
    if s.transfer is None:
        raise InvalidInputError(
            f"run {s.name!r} has no transfer: there is no deck to measure the clearance to"
        )
    t = np.asarray(result.t, dtype=float)
    ship = s.ship_at(t)
    bottom = payload_position(s.plant, result.q, ship)[:, 2] - s.transfer.container_height
    deck = s.transfer.point.mean_position[2] + s.transfer.point.sample(t)[:, 6]
    clearance: np.ndarray = bottom - deck
    return clearance


def _trolley_heave(ship: np.ndarray | None, p: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """``z + phi y - psi x`` of the trolley at the move's planned (x, y), and its two time
    derivatives (product rule: the trolley moves), (N, 3); zeros for a ship at rest (None)."""
    if ship is None:
        return np.zeros((len(p), 3))
    (z, dz, ddz), (r, dr, ddr), (w, dw, ddw) = ship[:, 0:3].T, ship[:, 3:6].T, ship[:, 6:9].T
    (x, y), (dx, dy), (ddx, ddy) = p[:, :2].T, v[:, :2].T, a[:, :2].T
    return np.stack(
        [
            z + r * y - w * x,
            dz + dr * y + r * dy - dw * x - w * dx,
            ddz + ddr * y + 2 * dr * dy + r * ddy - ddw * x - 2 * dw * dx - w * ddx,
        ],
        axis=1,
    )


def _measured_relative_heave(
    s: Scenario, point: LandingPoint | MeasuredLandingPoint, sensing: MotionSensing, generator: Any, n: int
) -> np.ndarray:
    """The deck's heave relative to the trolley and its two rates, (n, 3) at the run's n half
    steps, as the compensation's motion reference units read the two vessels: at every
    reading (``sensing.period``), through their channels (the core's sensor model), ``delay``
    late, each reading held until the next."""
    per_reading, lag = sensing.schedule(s.control_every * s.dt)
    steps = s.control_every * per_reading  # integrator steps between readings
    tk = s.t0 + np.arange(s.steps // steps + 1) * (steps * s.dt)
    truth = s.ship_at(tk)
    crane, second = _core.read_motion_units(
        MotionSensing.table(sensing.crane),
        MotionSensing.table(sensing.second),
        sensing.seed,
        np.zeros((len(tk), 9)) if truth is None else truth,
        point.vessel_motion(tk),
    )
    # Reading k - lag arrives at sample k; before the first one arrives there is none to
    # compensate with (the term is zero there).
    arrived = np.arange(len(tk)) >= lag
    late = np.maximum(np.arange(len(tk)) - lag, 0)
    crane, second = crane[late], second[late]
    h, r, w = point.lever[2]
    deck = h * second[:, 0:3] + r * second[:, 3:6] + w * second[:, 6:9]
    pk, vk, ak = (np.array(x, dtype=float) for x in generator.sample(tk))
    relative = np.where(arrived[:, None], deck - _trolley_heave(crane, pk, vk, ak), 0.0)
    which = np.minimum(np.arange(n) // (2 * steps), len(tk) - 1)
    held: np.ndarray = relative[which]
    if not sensing.predict:
        return held
    # From the instant each reading was measured (its sample's time, lag readings back) to each
    # half step: d + tau d' + tau^2 d'' / 2, d' + tau d'', d''.
    tau = np.where(arrived[which], (s.t0 + np.arange(n) * (0.5 * s.dt)) - tk[late[which]], 0.0)
    d, dd, ddd = held.T
    return np.stack([d + tau * dd + 0.5 * tau * tau * ddd, dd + tau * ddd, ddd], axis=1)


def compensated_reference(
    s: Scenario,
    point: LandingPoint | MeasuredLandingPoint,
    start: float,
    ramp: float = 3.0,
    sensing: MotionSensing | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The move's reference with the hoist compensating the landing point's heave relative to
    the crane's trolley from ``start`` (s), blended in over ``ramp`` s (a quintic smoothstep b):

    ``l_ref = l_move - b (dz_deck - dz_trolley)``, with its rate and acceleration,

    where ``dz_deck`` is the point's vertical displacement (:class:`LandingPoint`) and
    ``dz_trolley = z + phi y - psi x`` the trolley's on the crane ship at the move's planned
    (x, y)(t) (first order in roll and pitch). The container then approaches the deck as the move
    lowers it, not as the deck heaves: the relative-motion compensation of ship-to-ship
    transfer. Position, velocity and acceleration of x, y, l at the run's half steps, for
    ``simulate(s, reference=...)``; the motions come from the core's generators.

    Without ``sensing`` it knows both hulls' motions exactly, at every instant: an upper bound.
    With a :class:`~offshore_crane.landing.MotionSensing` the two motions are what a motion
    reference unit on each vessel reads (the core's sensor model: bias, noise, resolution) at
    its readings, ``delay`` late, held between readings; the compensation then depends on the
    run only through time (the planned move, the two vessels), so it is computed here for the
    whole run as the controller would compute it at its samples."""
    ramp = positive("ramp", ramp, "s")
    if not np.isfinite(start):
        raise InvalidInputError(f"start = {start!r} is not allowed: must be finite (s)")
    t = half_step_times(s.steps, s.dt, s.t0)
    generator = getattr(s.planned, "generator", None)
    if generator is None or not hasattr(generator, "sample"):
        raise InvalidInputError("the move's planned reference has no core generator to compensate")
    p, v, a = (np.array(x, dtype=float) for x in generator.sample(t))
    if sensing is None:
        relative = point.sample(t)[:, 6:9] - _trolley_heave(s.ship_at(t), p, v, a)
    else:
        if s.control_mode != "sampled":
            raise InvalidInputError(
                "sensing needs control_mode = 'sampled': the units are read at the controller's samples"
            )
        relative = _measured_relative_heave(s, point, sensing, generator, len(t))
    d, dd, ddd = relative.T
    u = np.clip((t - start) / ramp, 0.0, 1.0)
    b = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u)
    db = 30.0 * u * u * (1.0 - u) ** 2 / ramp
    ddb = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / (ramp * ramp)
    p[:, 2] -= b * d
    v[:, 2] -= db * d + b * dd
    a[:, 2] -= ddb * d + 2.0 * db * dd + b * ddd
    # The rope must stay a rope: a compensation that drives its reference to zero length or
    # below (a long delay extrapolated, a deck far above) is refused rather than run. (A rope
    # longer than the crane is high is fine: the barge's deck can lie below the crane ship's.)
    shortest = int(np.argmin(np.where(np.isfinite(p[:, 2]), p[:, 2], -np.inf)))
    if not p[shortest, 2] > 0.0:
        raise InvalidInputError(
            f"the compensated rope-length reference reaches l = {p[shortest, 2]:.4g} m at t = {t[shortest]:.4g} s: it "
            "must stay above 0; check the compensation's start, ramp and sensing (a long delay extrapolated by "
            "predict) and the landing point"
        )
    return p, v, a
