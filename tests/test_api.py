"""The Python face of the model: shapes, batching, broadcasting and CraneParams."""

import pickle

import numpy as np
import pytest

import offshore_crane as oc
from conftest import random_states


def test_crane_params_defaults_are_table_1():
    p = oc.CraneParams()
    assert (p.trolley_mass, p.payload_mass, p.height, p.gravity) == (6000.0, 20000.0, 10.0, 9.81)
    assert p.to_dict() == {"trolley_mass": 6000.0, "payload_mass": 20000.0, "height": 10.0, "gravity": 9.81}


def test_crane_params_replace_equality_and_pickle():
    p = oc.CraneParams()
    light = p.replace(payload_mass=5000.0)
    assert light.payload_mass == 5000.0 and light.trolley_mass == 6000.0
    assert light != p
    assert pickle.loads(pickle.dumps(light)) == light
    assert "payload_mass=5000.0" in repr(light)


def test_batch_equals_row_by_row(params, rng):
    q, qd, ship = random_states(rng, 20)
    u = rng.uniform(-1e4, 1e4, size=(20, 3))
    f = rng.uniform(-1e3, 1e3, size=(20, 3))
    batch = oc.accelerations(params, q, qd, u, ship, f)
    assert batch.shape == (20, 5)
    for i in range(20):
        np.testing.assert_array_equal(batch[i], oc.accelerations(params, q[i], qd[i], u[i], ship[i], f[i]))
    assert oc.mass_matrix(params, q, ship).shape == (20, 5, 5)
    assert oc.energy(params, q, qd, ship).shape == (20,)
    mbar, hbar = oc.actuated_dynamics(params, q, qd, ship)
    assert mbar.shape == (20, 3, 3) and hbar.shape == (20, 3)


def test_single_rows_broadcast_over_a_batch(params, rng):
    q, qd, _ = random_states(rng, 5)
    u = [0.0, 0.0, -params.payload_mass * params.gravity]
    ship = [0.1, 0, 0.2, 0.05, 0, 0, -0.02, 0.01, 0]
    batch = oc.accelerations(params, q, qd, u, ship)
    for i in range(5):
        np.testing.assert_array_equal(batch[i], oc.accelerations(params, q[i], qd[i], u, ship))


def test_single_state_gives_single_results(params):
    q = [1.0, 2.0, 9.0, 0.1, -0.05]
    qd = [0.1, 0.0, 0.0, 0.0, 0.02]
    assert oc.accelerations(params, q, qd, [0, 0, 0]).shape == (5,)
    assert oc.mass_matrix(params, q).shape == (5, 5)
    assert isinstance(oc.energy(params, q, qd), float)
    assert oc.payload_position(params, q).shape == (3,)


def test_mass_matrix_row_major_layout(params):
    # m13 = -m_p cos(theta) sin(delta - psi) (eq. 6): sits at [0, 2] and [2, 0].
    q = [0.0, 0.0, 10.0, 0.3, 0.1]
    m = oc.mass_matrix(params, q)
    expected = -params.payload_mass * np.cos(0.1) * np.sin(0.3)
    assert m[0, 2] == pytest.approx(expected) and m[2, 0] == pytest.approx(expected)
    np.testing.assert_array_equal(m, m.T)


def test_actuated_dynamics_is_the_schur_complement(params, rng):
    q, qd, ship = random_states(rng, 10)
    m = oc.mass_matrix(params, q, ship)
    h = oc.bias_forces(params, q, qd, ship)
    mbar, hbar = oc.actuated_dynamics(params, q, qd, ship)
    for i in range(10):
        a, b, d = m[i, :3, :3], m[i, :3, 3:], m[i, 3:, 3:]
        np.testing.assert_allclose(mbar[i], a - b @ np.linalg.solve(d, b.T), rtol=1e-12)
        np.testing.assert_allclose(
            hbar[i], h[i, :3] - b @ np.linalg.solve(d, h[i, 3:]), rtol=1e-10, atol=1e-6
        )


def test_payload_velocity_is_the_time_derivative_of_its_position(params):
    # Straight-line motion of q with constant qd and a still ship: dp/dt by central difference.
    q = np.array([1.0, -2.0, 9.0, 0.2, -0.1])
    qd = np.array([0.3, 0.2, -0.1, 0.05, 0.04])
    e = 1e-6
    fd = (oc.payload_position(params, q + e * qd) - oc.payload_position(params, q - e * qd)) / (2 * e)
    np.testing.assert_allclose(oc.payload_velocity(params, q, qd), fd, rtol=1e-8)


def test_generalized_force_of_a_horizontal_push(params):
    # Still water, hanging load: a push along x_0 shows up in the x row and, through
    # d p_lx / d delta = -l cos(theta) cos(delta) = -l, as -l F in the delta row.
    g = oc.generalized_force(params, [0, 0, 10.0, 0, 0], [100.0, 0, 0])
    np.testing.assert_allclose(g, [100.0, 0, 0, -1000.0, 0], atol=1e-12)


def test_accepts_lists_and_integer_arrays(params):
    a = oc.accelerations(params, [0, 0, 10, 0, 0], np.zeros(5, dtype=int), [0, 0, -196200])
    np.testing.assert_allclose(a, 0.0, atol=1e-12)


def test_the_linearized_crane_is_the_pendulum_on_a_cart_at_the_hanging_load():
    """``linearize`` (central differences of the full model) against the linearization derived
    by hand in docs/control.md (LQI): x'' = (fx - m_p g delta) / m_t,
    delta'' = fx / (m_t l) - g (m_t + m_p) delta / (m_t l), the trolley's with theta's sense
    reversed, l'' = (fl + m_p g) / m_p; every other entry zero."""
    p = oc.CraneParams()
    mt, mp, g, rope = p.trolley_mass, p.payload_mass, p.gravity, 10.0
    a, b = oc.linearize(p, [1.0, -2.0, rope, 0.0, 0.0])
    expected_a = np.zeros((10, 10))
    expected_a[:5, 5:] = np.eye(5)
    expected_a[5, 3], expected_a[6, 4] = -mp * g / mt, mp * g / mt
    expected_a[8, 3] = expected_a[9, 4] = -g * (mt + mp) / (mt * rope)
    expected_b = np.zeros((10, 3))
    expected_b[5, 0] = expected_b[6, 1] = 1 / mt
    expected_b[7, 2] = 1 / mp
    expected_b[8, 0], expected_b[9, 1] = 1 / (mt * rope), -1 / (mt * rope)
    # Central differences with steps of 1e-6: measured within 1e-9 of each entry's scale.
    np.testing.assert_allclose(a, expected_a, rtol=1e-8, atol=1e-8)
    np.testing.assert_allclose(b, expected_b, rtol=1e-8, atol=1e-12)
    system = oc.state_space(p, [1.0, -2.0, rope, 0.0, 0.0])
    assert (system.ninputs, system.noutputs, system.nstates) == (3, 10, 10)
    # The sway's undamped frequency sqrt(g (m_t + m_p) / (m_t l)), twice (delta and theta).
    sway = np.sort(np.abs(system.poles().imag))[-4:]
    np.testing.assert_allclose(sway, np.sqrt(g * (mt + mp) / (mt * rope)), rtol=1e-8)
