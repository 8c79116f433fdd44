"""The Rust model against the symbolic Lagrange derivation of tools/derive_model.py.

The derivation starts from the paper's eqs. (1), (2), (4), (5) only; the Rust core uses the
point-mass form M = sum m J^T J, h = sum m J^T (b + g e_z). If either drifts, this fails.
"""

import re
import sys
from pathlib import Path

import numpy as np
import pytest

import offshore_crane as oc
from conftest import random_states

sympy = pytest.importorskip("sympy")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
import derive_model as dm  # noqa: E402


@pytest.fixture(scope="module")
def derived():
    mass, rest = dm.derive()
    args = dm.ALL_SYMBOLS
    return (
        sympy.lambdify(args, mass, "numpy"),
        sympy.lambdify(args, rest, "numpy"),
    )


def _args(p, q, qd, ship):
    return (p.trolley_mass, p.payload_mass, p.height, p.gravity, *q, *qd, *ship)


def test_rust_model_matches_the_lagrangian_derivation(derived, rng):
    mass_fn, rest_fn = derived
    q, qd, ship = random_states(rng, 200)
    for _ in range(3):
        p = oc.CraneParams(
            trolley_mass=rng.uniform(1e3, 1e4),
            payload_mass=rng.uniform(1e3, 3e4),
            height=rng.uniform(5, 20),
            gravity=9.81,
        )
        rust_m = oc.mass_matrix(p, q, ship)
        rust_h = oc.bias_forces(p, q, qd, ship)
        for i in range(len(q)):
            a = _args(p, q[i], qd[i], ship[i])
            sym_m = np.array(mass_fn(*a), dtype=float)
            sym_h = np.array(rest_fn(*a), dtype=float).ravel()
            np.testing.assert_allclose(rust_m[i], sym_m, rtol=1e-12, atol=1e-9 * np.abs(sym_m).max())
            np.testing.assert_allclose(rust_h[i], sym_h, rtol=1e-10, atol=1e-9 * np.abs(sym_h).max())


def test_printed_mass_matrix_is_right():
    # The premise, checked: M of section 2.2 equals the derived one.
    mass, _ = dm.derive()
    printed, _, _ = dm.paper_printed()
    rng = dm.random.Random(3)
    points = [dm.random_point(rng) for _ in range(4)]
    for i in range(5):
        for j in range(5):
            assert not dm._differs(mass[i, j], printed[i, j], points), f"m{i + 1}{j + 1}"


def test_potential_energy_of_eq5_is_gravity_on_both_masses():
    _, potential = dm.energies()
    p_t, p_l = dm.positions()
    expected = dm.g * (dm.m_t * p_t[2] + dm.m_p * p_l[2])
    assert sympy.simplify(potential - expected) == 0


def test_docs_table_lists_exactly_the_misprinted_entries():
    names = set(dm.differing_entry_names())
    doc = (ROOT / "docs" / "model.md").read_text(encoding="utf-8")
    table = doc.split("<!-- misprints:begin -->")[1].split("<!-- misprints:end -->")[0]
    documented = set(re.findall(r"^\| ([mcg]\d+) \|", table, flags=re.M))
    assert documented == names


def _rk4_energy_drift(accel, p, q0, qd0, dt, steps):
    """Relative drift of T + V over an RK4 run of qdd = accel(q, qd), still water, u = 0."""
    y = np.concatenate([q0, qd0])
    f = lambda v: np.concatenate([v[5:], accel(v[:5], v[5:])])  # noqa: E731
    e0 = oc.energy(p, q0, qd0)
    drift = 0.0
    for _ in range(steps):
        k1 = f(y)
        k2 = f(y + 0.5 * dt * k1)
        k3 = f(y + 0.5 * dt * k2)
        k4 = f(y + dt * k3)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        drift = max(drift, abs(oc.energy(p, y[:5], y[5:]) / e0 - 1))
    return drift


def test_the_printed_model_does_not_conserve_energy_and_the_derived_one_does(params):
    # Still water, no actuator force: the load falls on a paying-out rope while it swings.
    # The printed c14 and c44 ("l" where "l-dot" belongs) inject energy; ours conserves it.
    _, pc, pg = dm.paper_printed()
    args = (*dm.ALL_SYMBOLS[:4], *dm.q, *dm.qd, *dm.SHIP)
    c_fn = sympy.lambdify(args, pc, "numpy")
    g_fn = sympy.lambdify(args, pg, "numpy")
    still = np.zeros(9)

    def printed(q, qd):
        a = (params.trolley_mass, params.payload_mass, params.height, params.gravity, *q, *qd, *still)
        h = np.asarray(c_fn(*a), dtype=float) @ qd + np.asarray(g_fn(*a), dtype=float).ravel()
        return np.linalg.solve(oc.mass_matrix(params, q), -h)

    def derived(q, qd):
        return oc.accelerations(params, q, qd, [0.0, 0.0, 0.0])

    q0 = np.array([0.0, 0.0, 10.0, 0.2, 0.1])
    qd0 = np.array([0.0, 0.0, 0.0, 0.3, 0.0])
    assert _rk4_energy_drift(derived, params, q0, qd0, 1e-3, 1500) < 1e-9
    assert _rk4_energy_drift(printed, params, q0, qd0, 1e-3, 1500) > 1e-3
