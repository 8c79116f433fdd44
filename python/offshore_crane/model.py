"""The 5-DOF offshore container crane model, evaluated by the Rust core.

The generalized coordinates are ``q = [x, y, l, delta, theta]``: gantry position ``x`` (m,
along the ship's x_s), trolley position ``y`` (m, along y_s), rope length ``l`` (m), lateral
sway ``delta`` and longitudinal sway ``theta`` (rad, in the inertial frame). The equations of
motion, derived by Lagrange's method from eqs. (1), (2), (4), (5) of the paper (see
``docs/model.md``), are

    M(q, t) qdd + h(q, qd, t) = [fx, fy, fl, 0, 0] + J(q, t)^T F,

with the actuator forces ``u = [fx, fy, fl]`` (N; ``fl`` acts along the rope and is about
``-m_p g`` when it holds the load), the ship's motion as a prescribed input, and ``F`` a force
on the payload in the inertial frame (N).

Ship motion is passed as ``ship``, shape (9,) or (N, 9), ordered
``[z, dz, ddz, phi, dphi, ddphi, psi, dpsi, ddpsi]``: heave (m, up), roll about x_s and pitch
about y_s (rad), with first and second time derivatives. ``None`` means still water.

Every function takes one state (``q`` of shape (5,)) or N states (``q`` of shape (N, 5));
the other arguments are then one row (used for every state) or N rows. The loop over states
runs in Rust without the GIL.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from . import _core
from ._core import CraneParams, InvalidInputError


def floats(name: str, value: Any) -> Any:
    """``value`` as a float array for the core, or an :class:`InvalidInputError` that names the
    argument: strings, dicts, ragged nests and complex numbers are refused (numpy would raise a
    bare error or drop the imaginary part with only a warning). None passes through."""
    if value is None:
        return None
    try:
        a = np.asarray(value)
    except (TypeError, ValueError) as e:
        raise InvalidInputError(
            f"{name} = {value!r} is not allowed: must be an array of real numbers ({e})"
        ) from None
    if a.dtype.kind not in "biuf" or (a.dtype.kind == "b" and a.ndim == 0):
        what = "complex numbers" if a.dtype.kind == "c" else f"a {a.dtype} array"
        raise InvalidInputError(f"{name} = {value!r} is not allowed: must be real numbers, got {what}")
    return a


__all__ = [
    "CraneParams",
    "SHIP_FIELDS",
    "accelerations",
    "mass_matrix",
    "bias_forces",
    "actuated_dynamics",
    "energy",
    "payload_position",
    "payload_velocity",
    "generalized_force",
    "linearize",
    "state_space",
]

SHIP_FIELDS = ("z", "dz", "ddz", "phi", "dphi", "ddphi", "psi", "dpsi", "ddpsi")
"""Column order of ship-motion arrays: heave, roll, pitch, each with two time derivatives."""


def accelerations(
    params: CraneParams,
    q: ArrayLike,
    qd: ArrayLike,
    u: ArrayLike,
    ship: ArrayLike | None = None,
    payload_force: ArrayLike | None = None,
) -> np.ndarray:
    """Generalized accelerations ``qdd`` of the crane.

    Solves ``M qdd = [u, 0, 0] + J^T F - h`` using the structure of M: the sway block
    M22 = diag(m_p l^2 cos^2 theta, m_p l^2) is eliminated with the Schur complement
    ``Mbar = M11 - M12 M22^-1 M21`` (eq. 10), solved by its adjugate (Mbar is 3x3 and well
    conditioned; positive definiteness is checked by Sylvester's criterion).

    Parameters
    ----------
    params : CraneParams
        Masses, height and gravity.
    q : array_like, shape (5,) or (N, 5)
        ``[x, y, l, delta, theta]`` in m and rad.
    qd : array_like, same shape as q
        Time derivatives of q, m/s and rad/s.
    u : array_like, shape (3,) or (N, 3)
        Actuator forces ``[fx, fy, fl]``, N.
    ship : array_like, shape (9,) or (N, 9), optional
        Ship motion ``[z, dz, ddz, phi, dphi, ddphi, psi, dpsi, ddpsi]``; None is still water.
    payload_force : array_like, shape (3,) or (N, 3), optional
        Force on the payload in the inertial frame, N.

    Returns
    -------
    numpy.ndarray, shape of q
        ``qdd`` in m/s^2 and rad/s^2.

    Raises
    ------
    InvalidInputError
        Wrong shapes, or a non-finite input (the message names it).
    SingularStateError
        ``l <= 0`` or ``|theta|`` at pi/2, where the model is singular.
    """
    return _core.accelerations(
        params,
        floats("q", q),
        floats("qd", qd),
        floats("u", u),
        floats("ship", ship),
        floats("payload_force", payload_force),
    )


def mass_matrix(params: CraneParams, q: ArrayLike, ship: ArrayLike | None = None) -> np.ndarray:
    """The mass matrix ``M(q, t)``, symmetric positive definite.

    It depends on time through the roll and pitch angles only (``ship[3]`` and ``ship[6]``).

    Returns
    -------
    numpy.ndarray, shape (5, 5) or (N, 5, 5)
        kg, kg m and kg m^2 entries in the order of q.
    """
    return _core.mass_matrix(params, floats("q", q), floats("ship", ship))


def bias_forces(
    params: CraneParams, q: ArrayLike, qd: ArrayLike, ship: ArrayLike | None = None
) -> np.ndarray:
    """The vector ``h(q, qd, t) = C(q, qd, t) qd + G(q, t)`` of the equations of motion.

    It collects the Coriolis and centrifugal terms of the crane, those of the ship's rotation
    and heave, and gravity (``docs/model.md`` lists them and the paper's misprints).

    Returns
    -------
    numpy.ndarray, shape of q
        N (rows x, y, l) and N m (rows delta, theta).
    """
    return _core.bias_forces(params, floats("q", q), floats("qd", qd), floats("ship", ship))


def actuated_dynamics(
    params: CraneParams, q: ArrayLike, qd: ArrayLike, ship: ArrayLike | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """``Mbar`` and ``hbar`` of eq. (10): ``Mbar qdd_a + hbar = u`` for ``q_a = [x, y, l]``.

    Obtained by eliminating the sway accelerations with eq. (9):
    ``Mbar = M11 - M12 M22^-1 M21`` and ``hbar = h_a - M12 M22^-1 h_u``, which equals the
    paper's ``Cbar_1 qd_a + Cbar_2 qd_u + Gbar``. External payload forces are not included:
    a controller does not know them.

    Returns
    -------
    mbar : numpy.ndarray, shape (3, 3) or (N, 3, 3)
    hbar : numpy.ndarray, shape (3,) or (N, 3)
    """
    return _core.actuated_dynamics(params, floats("q", q), floats("qd", qd), floats("ship", ship))


def energy(
    params: CraneParams, q: ArrayLike, qd: ArrayLike, ship: ArrayLike | None = None
) -> float | np.ndarray:
    """Mechanical energy ``T + V`` in the inertial frame, J (eqs. 4 and 5).

    ``V = g (m_t z_t + m_p z_l)`` with the heights of trolley and payload above the inertial
    origin. Without ship motion and actuator work the energy is conserved.

    Returns
    -------
    float, or numpy.ndarray of shape (N,)
    """
    return _core.energy(params, floats("q", q), floats("qd", qd), floats("ship", ship))


def payload_position(params: CraneParams, q: ArrayLike, ship: ArrayLike | None = None) -> np.ndarray:
    """Payload position ``p_l`` (eq. 2) in the inertial frame, m; shape (3,) or (N, 3)."""
    return _core.payload_position(params, floats("q", q), floats("ship", ship))


def payload_velocity(
    params: CraneParams, q: ArrayLike, qd: ArrayLike, ship: ArrayLike | None = None
) -> np.ndarray:
    """Payload velocity ``dp_l/dt`` in the inertial frame, m/s; shape (3,) or (N, 3)."""
    return _core.payload_velocity(params, floats("q", q), floats("qd", qd), floats("ship", ship))


def generalized_force(
    params: CraneParams, q: ArrayLike, force: ArrayLike, ship: ArrayLike | None = None
) -> np.ndarray:
    """Generalized force ``J(q, t)^T F`` of a force ``F`` on the payload (inertial frame, N).

    ``J = d p_l / d q`` is the payload's Jacobian; the result has the virtual work of F:
    ``F . dp_l = (J^T F) . dq``.

    Returns
    -------
    numpy.ndarray, shape (5,) or (N, 5)
        N (rows x, y, l) and N m (rows delta, theta).
    """
    return _core.generalized_force(params, floats("q", q), floats("force", force), floats("ship", ship))


STATE_NAMES = ("x", "y", "l", "delta", "theta", "dx", "dy", "dl", "ddelta", "dtheta")
"""The linearized state ``[q, qd]``, in the order of :func:`linearize`."""


def linearize(
    params: CraneParams,
    q: ArrayLike,
    qd: ArrayLike | None = None,
    u: ArrayLike | None = None,
    ship: ArrayLike | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The crane's state equation ``x' = f(x, u)``, ``x = [q, qd]``, linearized about an
    operating point: ``A = df/dx`` (10, 10) and ``B = df/du`` (10, 3).

    By central differences of :func:`accelerations` (one batched call), with steps of 1e-6
    times each value's size (at least 1e-6): accurate to about 1e-9 relative. ``qd`` defaults to
    rest and ``u`` to the hoist holding the load, ``[0, 0, -m_p g]``; ``ship`` is held at the
    values given (still water by default). At a point that is not an equilibrium (a sway, a
    velocity, a force that does not hold the load) ``f(x0, u0)`` is not zero: the linear model
    then describes deviations about a moving point.

    Raises
    ------
    InvalidInputError, SingularStateError
        As :func:`accelerations` does for the point.
    """
    q0 = np.asarray(floats("q", q), dtype=float).reshape(5)
    qd0 = np.zeros(5) if qd is None else np.asarray(floats("qd", qd), dtype=float).reshape(5)
    u0 = (
        np.array([0.0, 0.0, -params.payload_mass * params.gravity])
        if u is None
        else np.asarray(floats("u", u), dtype=float).reshape(3)
    )
    x0 = np.concatenate([q0, qd0])
    point = np.concatenate([x0, u0])
    steps = 1e-6 * np.maximum(1.0, np.abs(point))
    # Rows: +h and -h for each of the 13 variables.
    shifted = np.repeat(point[None, :], 26, axis=0)
    for i, h in enumerate(steps):
        shifted[2 * i, i] += h
        shifted[2 * i + 1, i] -= h
    qdd = accelerations(params, shifted[:, :5], shifted[:, 5:10], shifted[:, 10:], ship)
    f = np.concatenate([shifted[:, 5:10], qdd], axis=1)
    # The actual spacing after rounding, for each column.
    spacing = shifted[0::2, :].diagonal() - shifted[1::2, :].diagonal()
    jacobian = (f[0::2] - f[1::2]).T / spacing
    return jacobian[:, :10], jacobian[:, 10:]


def state_space(
    params: CraneParams,
    q: ArrayLike,
    qd: ArrayLike | None = None,
    u: ArrayLike | None = None,
    ship: ArrayLike | None = None,
) -> Any:
    """:func:`linearize` as a python-control ``StateSpace`` (needs the ``control`` extra:
    ``pip install offshore-crane[control]``): the 10 states of :data:`STATE_NAMES` as outputs,
    the inputs ``fx``, ``fy``, ``fl``."""
    try:
        import control
    except ImportError:
        raise ImportError(
            "state_space needs python-control: pip install 'offshore-crane[control]' (or 'control')"
        ) from None
    a, b = linearize(params, q, qd, u, ship)
    return control.ss(
        a,
        b,
        np.eye(10),
        np.zeros((10, 3)),
        states=list(STATE_NAMES),
        inputs=["fx", "fy", "fl"],
        outputs=list(STATE_NAMES),
    )
