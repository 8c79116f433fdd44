"""Bad input of each kind gives a named error, never a crash."""

import math

import numpy as np
import pytest

import offshore_crane as oc

Q = [0.0, 0.0, 10.0, 0.0, 0.0]
QD = [0.0] * 5


def test_exception_hierarchy():
    assert issubclass(oc.InvalidInputError, ValueError)
    assert issubclass(oc.SingularStateError, oc.InvalidInputError)
    assert issubclass(oc.SimulationDivergedError, RuntimeError)


@pytest.mark.parametrize(
    "field, value, allowed",
    [
        ("trolley_mass", 0.0, "> 0 kg"),
        ("payload_mass", -20000.0, "> 0 kg"),
        ("height", math.nan, "> 0 m"),
        ("gravity", math.inf, "> 0 m/s^2"),
    ],
)
def test_invalid_parameters_name_field_value_and_range(field, value, allowed):
    with pytest.raises(oc.InvalidInputError) as info:
        oc.CraneParams(**{field: value})
    message = str(info.value)
    assert field in message and allowed in message
    assert f"= {value!r}".lower() in message.lower()


def test_replace_validates_too():
    with pytest.raises(oc.InvalidInputError, match="payload_mass"):
        oc.CraneParams().replace(payload_mass=-1.0)


def test_non_positive_rope_length_is_singular(params):
    with pytest.raises(oc.SingularStateError, match=r"rope length l = -0\.5.*>= 1e-6 m"):
        oc.accelerations(params, [0, 0, -0.5, 0, 0], QD, [0, 0, 0])


def test_theta_at_pi_over_2_is_singular(params):
    with pytest.raises(oc.SingularStateError, match=r"longitudinal sway theta.*pi/2"):
        oc.mass_matrix(params, [0, 0, 5.0, 0, math.pi / 2])


def test_non_finite_inputs_are_named(params):
    with pytest.raises(oc.InvalidInputError, match=r"q\[3\] = NaN is not allowed"):
        oc.accelerations(params, [0, 0, 5, math.nan, 0], QD, [0, 0, 0])
    with pytest.raises(oc.InvalidInputError, match=r"u\[1\] = inf"):
        oc.accelerations(params, Q, QD, [0, math.inf, 0])
    with pytest.raises(oc.InvalidInputError, match=r"ship motion\[6\]"):
        oc.accelerations(params, Q, QD, [0, 0, 0], ship=[0, 0, 0, 0, 0, 0, math.nan, 0, 0])
    with pytest.raises(oc.InvalidInputError, match=r"payload force\[2\]"):
        oc.accelerations(params, Q, QD, [0, 0, 0], payload_force=[0, 0, -math.inf])


def test_batched_errors_name_the_row(params):
    q = np.tile(Q, (4, 1))
    q[2, 2] = 0.0
    with pytest.raises(oc.SingularStateError, match="row 2: rope length"):
        oc.accelerations(params, q, np.zeros((4, 5)), [0, 0, 0])


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        (dict(q=[0, 0, 10], qd=QD, u=[0, 0, 0]), r"q must have shape \(5,\) or \(N, 5\); got \[3\]"),
        (dict(q=Q, qd=np.zeros((2, 5)), u=[0, 0, 0]), "qd must have the shape of q"),
        (
            dict(q=np.tile(Q, (3, 1)), qd=np.zeros((3, 5)), u=np.zeros((2, 3))),
            "u has 2 rows but q has 3 rows",
        ),
        (dict(q=Q, qd=QD, u=[0, 0, 0], ship=np.zeros(8)), r"ship must have shape \(9,\)"),
        (dict(q=Q, qd=QD, u=np.zeros((1, 1, 3))), r"u must have shape \(3,\) or \(N, 3\)"),
    ],
)
def test_shape_errors_name_the_argument(params, kwargs, pattern):
    with pytest.raises(oc.InvalidInputError, match=pattern):
        oc.accelerations(params, **kwargs)


def test_integration_argument_errors(params):
    u = np.zeros((10, 3))
    with pytest.raises(oc.InvalidInputError, match=r"dt = -0\.01 is not allowed"):
        oc.integrate_forces(params, Q, QD, u, -0.01)
    with pytest.raises(oc.InvalidInputError, match=r"dt = 0.0 is not allowed"):
        oc.integrate_forces(params, Q, QD, u, 0.0)
    with pytest.raises(oc.InvalidInputError, match="ship has 20 rows but 10 steps need 21"):
        oc.integrate_forces(params, Q, QD, u, 0.01, ship=np.zeros((20, 9)))
    with pytest.raises(oc.InvalidInputError, match="payload_force has 5 rows"):
        oc.integrate_forces(params, Q, QD, u, 0.01, payload_force=np.zeros((5, 3)))
    with pytest.raises(oc.InvalidInputError, match=r"u must have shape \(N, 3\)"):
        oc.integrate_forces(params, Q, QD, [0, 0, 0], 0.01)
    with pytest.raises(oc.SingularStateError, match="rope length"):
        oc.integrate_forces(params, [0, 0, 0, 0, 0], QD, u, 0.01)
    with pytest.raises(oc.InvalidInputError, match="velocity has 3 rows but 5 are required"):
        oc.integrate_prescribed_motion(params, np.zeros((5, 3)), np.zeros((3, 3)), np.zeros((5, 3)), 0.01)
    with pytest.raises(oc.InvalidInputError, match="2N \\+ 1 rows"):
        oc.integrate_prescribed_motion(params, np.zeros((4, 3)), np.zeros((4, 3)), np.zeros((4, 3)), 0.01)


def test_divergence_raises_with_time_state_and_partial_result(params):
    # Reel the rope in far harder than gravity: l reaches zero within a second.
    u = np.tile([0.0, 0.0, -10 * params.payload_mass * params.gravity], (300, 1))
    with pytest.raises(
        oc.SimulationDivergedError, match=r"diverged after t = .* rope length l reached"
    ) as info:
        oc.integrate_forces(params, [0, 0, 2.0, 0, 0], QD, u, 0.01)
    err = info.value
    partial = err.partial
    assert not partial.complete
    assert 0 < len(partial.t) < 301
    assert err.time == pytest.approx(partial.t[-1])
    np.testing.assert_array_equal(err.state[:5], partial.q[-1])
    assert partial.rope_length[-1] > 0


@pytest.mark.parametrize(
    "q, match",
    [
        ("abc", "q0? = 'abc' is not allowed: must be real numbers"),
        ({"x": 1}, "q0? = {'x': 1} is not allowed: must be real numbers"),
        ([[0, 0, 10, 0, 0], [0, 0]], r"q0? = .* is not allowed: must be an array of real numbers"),
        (np.array([0, 0, 10, 0, 0], dtype=complex), "must be real numbers, got complex numbers"),
    ],
)
def test_strings_dicts_ragged_and_complex_arrays_are_named_errors(params, q, match):
    with pytest.raises(oc.InvalidInputError, match=match):
        oc.mass_matrix(params, q)
    with pytest.raises(oc.InvalidInputError, match=match):
        oc.integrate_forces(params, q, np.zeros(5), np.zeros((3, 3)), 0.01)
