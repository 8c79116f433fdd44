"""An independent numerical check of the equations of motion: finite differences of the
Lagrangian L = T - V built directly from the paper's eqs. (1), (2), (4), (5) in numpy.

Lagrange's equations  d/dt dL/dqd - dL/dq = Q  expand, with the ship moving as a known
function of time, into

    M_ij = d2L / dqd_i dqd_j
    h_i  = sum_j d2L/(dqd_i dq_j) qd_j + d2L/(dqd_i dt) - dL/dq_i,

which this test evaluates by central differences and compares with the Rust core.
"""

import numpy as np

import offshore_crane as oc


def ship_motion(t: float) -> np.ndarray:
    """z, phi, psi as smooth functions of time, and [z, dz, ddz, phi, ..., ddpsi] at t."""
    w = np.array([0.9, 0.6, 0.75])
    a = np.array([0.5, 0.08, 0.05])
    c = np.array([0.2, -0.3, 1.0])
    value = a * np.sin(w * t + c)
    rate = a * w * np.cos(w * t + c)
    accel = -a * w**2 * np.sin(w * t + c)
    return np.column_stack([value, rate, accel]).ravel()


def positions(p: oc.CraneParams, q: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
    """Eqs. (1) and (2) verbatim."""
    x, y, l, de, th = q
    z, _, _, ph, _, _, ps, _, _ = ship_motion(t)
    h = p.height
    s, c = np.sin, np.cos
    p_t = np.array(
        [
            x * c(ps) + y * s(ph) * s(ps) + h * c(ph) * s(ps),
            y * c(ph) - h * s(ph),
            z - x * s(ps) + y * s(ph) * c(ps) + h * c(ph) * c(ps),
        ]
    )
    p_l = p_t + np.array([-l * c(th) * s(de), l * s(th), -l * c(th) * c(de)])
    return p_t, p_l


def lagrangian(p: oc.CraneParams, q: np.ndarray, qd: np.ndarray, t: float, eps: float = 1e-6) -> float:
    """T - V with velocities dp/dq qd + dp/dt by central differences (exact for the linear
    dependence on qd, O(eps^2) otherwise)."""
    v_t = np.zeros(3)
    v_l = np.zeros(3)
    for j in range(5):
        dq = np.zeros(5)
        dq[j] = eps
        (tp, lp), (tm, lm) = positions(p, q + dq, t), positions(p, q - dq, t)
        v_t += (tp - tm) / (2 * eps) * qd[j]
        v_l += (lp - lm) / (2 * eps) * qd[j]
    (tp, lp), (tm, lm) = positions(p, q, t + eps), positions(p, q, t - eps)
    v_t += (tp - tm) / (2 * eps)
    v_l += (lp - lm) / (2 * eps)
    p_t, p_l = positions(p, q, t)
    kinetic = 0.5 * p.trolley_mass * v_t @ v_t + 0.5 * p.payload_mass * v_l @ v_l
    potential = p.gravity * (p.trolley_mass * p_t[2] + p.payload_mass * p_l[2])
    return kinetic - potential


def dl_dqd(p, q, qd, t, i, e=1e-3):
    """dL/dqd_i: L is quadratic in qd, so the central difference is exact up to rounding."""
    d = np.zeros(5)
    d[i] = e
    return (lagrangian(p, q, qd + d, t) - lagrangian(p, q, qd - d, t)) / (2 * e)


def equations_by_finite_differences(p, q, qd, t):
    e = 1e-4
    mass = np.zeros((5, 5))
    h = np.zeros(5)
    for i in range(5):
        for j in range(5):
            d = np.zeros(5)
            d[j] = 1e-3
            mass[i, j] = (dl_dqd(p, q, qd + d, t, i) - dl_dqd(p, q, qd - d, t, i)) / 2e-3
        for j in range(5):
            d = np.zeros(5)
            d[j] = e
            h[i] += (dl_dqd(p, q + d, qd, t, i) - dl_dqd(p, q - d, qd, t, i)) / (2 * e) * qd[j]
        h[i] += (dl_dqd(p, q, qd, t + e, i) - dl_dqd(p, q, qd, t - e, i)) / (2 * e)
        d = np.zeros(5)
        d[i] = e
        h[i] -= (lagrangian(p, q + d, qd, t) - lagrangian(p, q - d, qd, t)) / (2 * e)
    return mass, h


def test_equations_of_motion_match_finite_differences_of_the_lagrangian(params, rng):
    for _ in range(4):
        q = rng.uniform([-4, -4, 3, -0.5, -0.5], [4, 4, 12, 0.5, 0.5])
        qd = rng.uniform(-1, 1, 5)
        t = rng.uniform(0, 10)
        mass_fd, h_fd = equations_by_finite_differences(params, q, qd, t)
        ship = ship_motion(t)
        np.testing.assert_allclose(oc.mass_matrix(params, q, ship), mass_fd, rtol=1e-6, atol=1e-3)
        np.testing.assert_allclose(
            oc.bias_forces(params, q, qd, ship), h_fd, rtol=1e-5, atol=1e-2 * np.abs(h_fd).max() * 1e-3
        )
