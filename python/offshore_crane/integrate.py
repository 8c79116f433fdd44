"""Open-loop integration of the crane with fixed-step RK4, run entirely in Rust.

Two loops:

* :func:`integrate_forces`: actuator forces ``u = [fx, fy, fl]`` given for every step and
  held over it (zero-order hold, as a digital drive would apply them);
* :func:`integrate_prescribed_motion`: the gantry, trolley and hoist follow a reference
  exactly and only the sway angles are integrated with eq. (9). This is the paper's
  open-loop experiment (Fig. 3). The forces that following the reference takes come back
  with the result.

Prescribed signals (ship motion, a force on the payload, the reference) are read at RK4's
stage times t_k, t_k + dt/2 and t_k + dt, so they are sampled on the half-step grid
``t0 + i dt/2, i = 0..2N`` (:func:`half_step_times`): 2N + 1 samples for N steps.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import _core
from ._core import CraneParams, SimulationDivergedError
from .model import floats

__all__ = [
    "CoordinateViews",
    "OpenLoopResult",
    "Trajectory",
    "half_step_times",
    "integrate_forces",
    "integrate_prescribed_motion",
]


class CoordinateViews:
    """Named views of the columns of ``self.q`` (shape (K, 5))."""

    q: np.ndarray

    @property
    def x(self) -> np.ndarray:
        """Gantry position x, m."""
        return self.q[:, 0]

    @property
    def y(self) -> np.ndarray:
        """Trolley position y, m."""
        return self.q[:, 1]

    @property
    def rope_length(self) -> np.ndarray:
        """l, m."""
        return self.q[:, 2]

    @property
    def lateral_sway(self) -> np.ndarray:
        """delta, rad."""
        return self.q[:, 3]

    @property
    def longitudinal_sway(self) -> np.ndarray:
        """theta, rad."""
        return self.q[:, 4]


@dataclass(frozen=True)
class OpenLoopResult(CoordinateViews):
    """The result of an open-loop integration.

    Attributes
    ----------
    t : numpy.ndarray, shape (K,)
        Times t0 + k dt, s.
    q : numpy.ndarray, shape (K, 5)
        ``[x, y, l, delta, theta]`` at each time.
    qd : numpy.ndarray, shape (K, 5)
        Their rates.
    u : numpy.ndarray, shape (K - 1, 3) or (K, 3)
        Actuator forces ``[fx, fy, fl]``, N. From :func:`integrate_forces`: the input, ``u[k]``
        held over ``[t[k], t[k+1])``. From :func:`integrate_prescribed_motion`: the forces the
        reference takes at each ``t[k]``.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    u: np.ndarray
    complete: bool = field(default=True)


Trajectory = OpenLoopResult
"""The former name of :class:`OpenLoopResult`, kept so that existing code runs."""


def half_step_times(steps: int, dt: float, t0: float = 0.0) -> np.ndarray:
    """The 2N + 1 times ``t0 + i dt/2`` at which prescribed signals are sampled for N steps."""
    if (
        isinstance(steps, (bool, np.bool_))
        or not isinstance(steps, (int, np.integer))
        or not 1 <= steps <= _core.MAX_STEPS
    ):
        raise _core.InvalidInputError(f"steps = {steps!r} is not allowed: must be an integer from 1 to 2^36")
    if not isinstance(dt, (int, float, np.number)) or not np.isfinite(dt) or dt <= 0:
        raise _core.InvalidInputError(f"dt = {dt!r} is not allowed: must be finite and > 0 s")
    if not isinstance(t0, (int, float, np.number)) or not np.isfinite(t0):
        raise _core.InvalidInputError(f"t0 = {t0!r} is not allowed: must be finite (s)")
    return float(t0) + 0.5 * float(dt) * np.arange(2 * int(steps) + 1)


def _result(
    raw: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, dict[str, Any] | None],
) -> OpenLoopResult:
    t, q, qd, u, divergence = raw
    if divergence is None:
        return OpenLoopResult(t, q, qd, u)
    partial = OpenLoopResult(t, q, qd, u, complete=False)
    error = SimulationDivergedError(divergence["message"])
    error.time = divergence["time"]
    error.state = np.concatenate([divergence["q"], divergence["qd"]])
    error.partial = partial
    raise error


def integrate_forces(
    params: CraneParams,
    q0: ArrayLike,
    qd0: ArrayLike,
    u: ArrayLike,
    dt: float,
    ship: ArrayLike | None = None,
    payload_force: ArrayLike | None = None,
    t0: float = 0.0,
) -> OpenLoopResult:
    """Integrates ``M qdd + h = [u, 0, 0] + J^T F`` with RK4 under given actuator forces.

    Parameters
    ----------
    params : CraneParams
    q0, qd0 : array_like, shape (5,)
        Initial coordinates and rates.
    u : array_like, shape (N, 3)
        ``[fx, fy, fl]`` for each of the N steps, N, held over the step.
    dt : float
        Step, s (> 0).
    ship : array_like, shape (9,) or (2N + 1, 9), optional
        Ship motion, constant or sampled at :func:`half_step_times`; None is still water.
    payload_force : array_like, shape (3,) or (2N + 1, 3), optional
        Force on the payload in the inertial frame, N, constant or at the half steps.
    t0 : float
        Start time, s.

    Returns
    -------
    OpenLoopResult
        N + 1 states from t0 to t0 + N dt.

    Raises
    ------
    InvalidInputError, SingularStateError
        Bad arguments or initial state (the message names them).
    SimulationDivergedError
        The state became singular or non-finite; ``error.time`` and ``error.state`` give the
        last good state and ``error.partial`` the trajectory up to it.
    """
    f = floats
    return _result(
        _core.integrate_forces(
            params,
            f("q0", q0),
            f("qd0", qd0),
            f("u", u),
            dt,
            f("ship", ship),
            f("payload_force", payload_force),
            t0,
        )
    )


def integrate_prescribed_motion(
    params: CraneParams,
    position: ArrayLike,
    velocity: ArrayLike,
    acceleration: ArrayLike,
    dt: float,
    sway0: ArrayLike = (0.0, 0.0),
    sway_rate0: ArrayLike = (0.0, 0.0),
    ship: ArrayLike | None = None,
    payload_force: ArrayLike | None = None,
    t0: float = 0.0,
) -> OpenLoopResult:
    """Integrates the sway while ``[x, y, l]`` follows a reference exactly (eq. 9).

    ``qdd_u = M22^-1 (Q_u - h_u - M21 qdd_a)``: the actuated axes take the reference's
    position, velocity and acceleration at every RK4 stage; only delta and theta are
    integrated. Also returns the actuator forces ``u = M11 qdd_a + M12 qdd_u + h_a - Q_a``
    that an ideal drive would apply.

    Parameters
    ----------
    position, velocity, acceleration : array_like, shape (2N + 1, 3)
        The reference of ``[x, y, l]`` and its first two derivatives at
        :func:`half_step_times`.
    dt : float
        Step, s.
    sway0, sway_rate0 : array_like, shape (2,)
        Initial ``[delta, theta]`` and their rates.
    ship, payload_force : optional
        As in :func:`integrate_forces`.

    Returns
    -------
    OpenLoopResult
        N + 1 states; ``u`` has N + 1 rows, the required forces at each time.
    """
    return _result(
        _core.integrate_prescribed_motion(
            params,
            floats("position", position),
            floats("velocity", velocity),
            floats("acceleration", acceleration),
            dt,
            floats("sway0", sway0),
            floats("sway_rate0", sway_rate0),
            floats("ship", ship),
            floats("payload_force", payload_force),
            t0,
        )
    )
