"""The constrained MPC (docs/control.md, "MPC"): its quadratic programs against an independent
numpy construction from the documented equations, its ADMM against a reference interior-point
solver (Clarabel), its limits held in the applied force over a closed-loop run, its warm start
and budget, and the paper's move."""

from __future__ import annotations

import sys

import clarabel
import numpy as np
import pytest
import scipy.linalg
import scipy.sparse

import offshore_crane as oc
from offshore_crane import _core
from offshore_crane.config import SCENARIO_DIR, load_scenario
from offshore_crane.hardware import Drive, Hardware

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10 (tomllib is new in 3.11)
    import tomli as tomllib

N = 8  # the horizon's steps (rust/core/src/control/mpc.rs, HORIZON_STEPS)


def _law(mpc: oc.MPC, params: oc.CraneParams) -> _core.Law:
    return mpc.core(params)


def _random_measurement(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A crane near the hanging load, off its reference on every axis."""
    rope = rng.uniform(3.0, 25.0)
    q = np.array(
        [rng.uniform(-1, 1), rng.uniform(-1, 1), rope, rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05)]
    )
    qd = np.array(
        [rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(-0.2, 0.2), *rng.uniform(-0.05, 0.05, 2)]
    )
    reference = np.array(
        [
            [rng.uniform(-1, 1), rng.uniform(-1, 1), rope + rng.uniform(-0.5, 0.5)],
            rng.uniform(-0.3, 0.3, 3),
            rng.uniform(-0.15, 0.15, 3),
        ]
    )
    return q, qd, reference


def _hold(a: np.ndarray, b: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """The zero-order hold of x' = A x + B w over h, by the matrix exponential."""
    n, m = a.shape[0], b.shape[1]
    big = np.zeros((n + m, n + m))
    big[:n, :n], big[:n, n:] = a, b
    e = scipy.linalg.expm(big * h)
    return e[:n, :n], e[:n, n:]


def _reference_problems(
    mpc: oc.MPC, p: oc.CraneParams, q: np.ndarray, qd: np.ndarray, ref: np.ndarray
) -> list[dict[str, np.ndarray]]:
    """The three axes' scaled QPs as docs/control.md writes them, at the first sample (no rate
    window, the disturbance measured at the reference's rigid-body force)."""
    mt, mp, g = p.trolley_mass, p.payload_mass, p.gravity
    rope = q[2]
    w2 = g * (mt + mp) / (mt * rope)
    h = min(mpc.horizon / N, 1.2 / np.sqrt(w2))  # shortened on short ropes: W h <= 1.2
    acc = ref[2]
    u_r = np.array([(mt + mp) * acc[0], (mt + mp) * acc[1], mp * (acc[2] - g)])
    qdd = oc.accelerations(p, q, qd, u_r)
    out = []
    for axis in range(3):
        horizontal = axis < 2
        if horizontal:
            sign = 1.0 if axis == 0 else -1.0  # the trolley's sway is -theta
            sway, sway_rate, sway_acc = sign * q[3 + axis], sign * qd[3 + axis], sign * qdd[3 + axis]
            s_r = acc[axis] / g
            u = u_r[axis]
            d = np.array([qdd[axis] - (u - mp * g * sway) / mt, sway_acc - (u / (mt * rope) - w2 * sway)])
            xi0 = np.array([q[axis] - ref[0, axis], qd[axis] - ref[1, axis], sway - s_r, sway_rate])
            a = np.array([[0, 1, 0, 0], [0, 0, -mp * g / mt, 0], [0, 0, 0, 1], [0, 0, -w2, 0]], dtype=float)
            inputs = np.array([[0, 0, 0], [1 / mt, 1, 0], [0, 0, 0], [1 / (mt * rope), 0, 1]], dtype=float)
            weights = [
                mpc.position_weight[axis],
                mpc.velocity_weight[axis],
                mpc.sway_weight,
                mpc.sway_rate_weight,
            ]
        else:
            d = np.array([qdd[2] - (u_r[2] + mp * g) / mp])
            xi0 = np.array([q[2] - ref[0, 2], qd[2] - ref[1, 2]])
            a = np.array([[0, 1], [0, 0]], dtype=float)
            inputs = np.array([[0, 0], [1 / mp, 1]], dtype=float)
            weights = [mpc.position_weight[2], mpc.velocity_weight[2]]
        ad, bd = _hold(a, inputs, h)
        b, e = bd[:, 0], bd[:, 1:]
        n = a.shape[0]
        # xi_k = Phi_k xi0 + sum_j Gamma_kj u_j + Psi_k d, k = 1..N.
        gamma = np.zeros((N * n, N))
        free = np.zeros(N * n)
        state, aff = xi0.copy(), e @ d
        for k in range(1, N + 1):
            state = ad @ state + aff
            free[(k - 1) * n : k * n] = state
            for j in range(k):
                gamma[(k - 1) * n : k * n, j] = np.linalg.matrix_power(ad, k - 1 - j) @ b
        qbar = np.kron(np.eye(N), np.diag(weights))
        diff = np.diff(np.eye(N), axis=0)  # (N - 1, N): u_k - u_(k-1)
        hess = (
            gamma.T @ qbar @ gamma
            + mpc.force_weight[axis] * np.eye(N)
            + mpc.force_rate_weight[axis] * diff.T @ diff
        )
        grad = gamma.T @ qbar @ free
        f = mpc.force_limit[axis]
        big_p, small_q = 2 * f * f * hess, 2 * f * grad
        mean = np.trace(big_p) / N
        rows = [np.eye(N), f / (mpc.rate_limit[axis] * h) * diff]
        lower = [np.full(N, (-f - u_r[axis]) / f), -np.ones(N - 1)]
        upper = [np.full(N, (f - u_r[axis]) / f), np.ones(N - 1)]
        if horizontal:
            s_max = mpc.sway_limit
            rows.append(gamma[2::n] * f / s_max)
            lower.append((-s_max - s_r - free[2::n]) / s_max)
            upper.append((s_max - s_r - free[2::n]) / s_max)
        out.append(
            {
                "P": big_p / mean,
                "q": small_q / mean,
                "A": np.vstack(rows),
                "lower": np.concatenate(lower),
                "upper": np.concatenate(upper),
            }
        )
    return out


def test_the_problems_are_the_documented_ones_at_random_states(params):
    rng = np.random.default_rng(7)
    mpc = oc.MPC(force_limit=(8e3, 9e3, 3e5), velocity_weight=(50.0, 80.0, 20.0))
    law = _law(mpc, params)
    for _ in range(20):
        q, qd, ref = _random_measurement(rng)
        got = law.mpc_problems(0.0, q, qd, ref, 1e-3)
        want = _reference_problems(mpc, params, q, qd, ref)
        for axis, (g, w) in enumerate(zip(got, want, strict=True)):
            for key in ("P", "q", "A", "lower", "upper"):
                scale = max(1.0, np.abs(w[key]).max())
                # The closed-form hold against expm, condensed two ways: measured 2.2e-15 of the
                # largest entry at the worst of these draws.
                np.testing.assert_allclose(
                    g[key], w[key], rtol=0, atol=2e-14 * scale, err_msg=f"{axis} {key}"
                )


def _clarabel(problem: dict[str, np.ndarray]) -> np.ndarray:
    """The QP by Clarabel's interior-point method: lower <= A x <= upper as two cones."""
    a = problem["A"]
    big_a = scipy.sparse.csc_matrix(np.vstack([a, -a]))
    b = np.concatenate([problem["upper"], -problem["lower"]])
    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_gap_abs = settings.tol_gap_rel = settings.tol_feas = 1e-12
    solver = clarabel.DefaultSolver(
        scipy.sparse.csc_matrix(np.triu(problem["P"])),
        problem["q"],
        big_a,
        b,
        [clarabel.NonnegativeConeT(2 * a.shape[0])],
        settings,
    )
    solution = solver.solve()
    assert str(solution.status) == "Solved", solution.status
    return np.array(solution.x)


def test_admm_solves_the_problem_clarabel_solves(params):
    """Random instances with tight drives (the force and often the rate rows active): ADMM with
    a long budget reaches Clarabel's solution (scaled units)."""
    rng = np.random.default_rng(11)
    mpc = oc.MPC(
        force_limit=(3e3, 4e3, 2.5e5), rate_limit=(2e4, 2e4, 2e5), iterations=1000.0, tolerance=1e-10
    )
    law = _law(mpc, params)
    active = 0
    for _ in range(15):
        q, qd, ref = _random_measurement(rng)
        problems = law.mpc_problems(0.0, q, qd, ref, 1e-3)
        out = law.sample(0.0, q, qd, ref, 1e-3)
        internal = out["internal"]
        for axis, problem in enumerate(problems):
            start = 4 + axis * (N + 2 * (3 * N - 1))
            x = internal[start : start + N]
            reference = _clarabel(problem)
            # ADMM to a residual near 1e-10, Clarabel to 1e-12: measured differences 8.4e-9 at
            # most (issue 23 asks for 1e-6).
            np.testing.assert_allclose(x, reference, rtol=0, atol=1e-7, err_msg=f"axis {axis}")
            rows = problem["A"] @ reference
            active += int(np.any(np.isclose(rows, problem["lower"]) | np.isclose(rows, problem["upper"])))
            # 1000 iterations end at 1.6e-10 on the hardest of these (linear convergence).
            assert out["sliding"][axis] <= 2e-9
    assert active >= 10  # the instances exercise the constraints, not only the unconstrained case


def test_the_applied_force_holds_every_limit_over_a_closed_loop_run():
    """Force and rate limits in the applied force to 1e-9, sampled every 10 ms on the Fig. 5 move
    in Sea State III with the MRU."""
    limits, rates, period = (3e3, 5e3, 3e5), (1e4, 2e4, 1e5), 0.01
    mpc = oc.MPC(force_limit=limits, rate_limit=rates)
    fig5 = dict(load_scenario(SCENARIO_DIR / "fig5_sea_state_3.toml").runs)["TP-SMC"]
    r = oc.simulate(fig5.replace(controller=mpc, duration=25.0, control_period=period))
    assert r.complete
    u = r.u
    for axis in range(3):
        assert np.abs(u[:, axis]).max() <= limits[axis] + 1e-9, axis
        # The command changes only at samples, by at most R T from the last; the first sample has
        # no window (the drives' force before the run is not known).
        steps = np.abs(np.diff(u[1:, axis]))
        assert steps.max() <= rates[axis] * period * (1 + 1e-12) + 1e-9, (axis, steps.max())
    m = r.metrics()
    assert m.rmse_after_arrival_x < 0.25 and m.rmse_after_arrival_y < 0.25, m


def test_the_budget_and_the_warm_start():
    params = oc.CraneParams()
    q = np.array([0.0, 0.0, 10.0, 0.0, 0.0])
    ref = np.array([[0.5, -0.3, 10.2], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    one = _law(oc.MPC(iterations=1.0), params).sample(0.0, q, np.zeros(5), ref, 1e-3)
    # One iteration is not enough, and the output says so: the residual is above the tolerance.
    assert np.all(one["sliding"][:2] > oc.MPC().tolerance), one
    assert np.all(one["gain"] == 1.0)
    law = _law(oc.MPC(iterations=500.0, tolerance=1e-9), params)
    cold = law.sample(0.0, q, np.zeros(5), ref, 1e-3)
    warm = law.sample(0.001, q, np.zeros(5), ref, 1e-3, internal=cold["internal"])
    assert np.all(warm["gain"][:2] < cold["gain"][:2]), (cold["gain"], warm["gain"])
    # Nearly the same horizontal forces: the second problem differs by its rate window, by the
    # disturbance measured at the applied force instead of the feedforward, and by the observer's
    # first update (the measured velocity stays zero where the law predicted T a): measured 2.4e-3.
    np.testing.assert_allclose(warm["force"][:2], cold["force"][:2], rtol=2e-2)


def test_the_paper_move_in_still_water_arrives_and_settles():
    r = oc.simulate(oc.Scenario(controller=oc.MPC(), duration=40.0))
    final = r.final_q
    np.testing.assert_allclose(final[:3], oc.Move().target, atol=5e-3)
    assert np.abs(final[3:]).max() < 1e-3
    assert np.abs(r.u[:, :2]).max() <= np.array(oc.MPC().force_limit[:2]).max()


def test_refusals_name_the_field():
    with pytest.raises(oc.InvalidInputError, match="the MPC and DPF run only sampled"):
        oc.simulate(oc.Scenario(controller=oc.MPC(), control_mode="continuous", duration=1.0))
    with pytest.raises(oc.InvalidInputError, match="iterations"):
        oc.simulate(oc.Scenario(controller=oc.MPC(iterations=2.5), duration=1.0))
    with pytest.raises(oc.InvalidInputError, match="force_limit"):
        oc.simulate(oc.Scenario(controller=oc.MPC(force_limit=(1e4, 1e4, 1e5)), duration=1.0))
    with pytest.raises(oc.InvalidInputError, match="horizon step"):
        oc.simulate(oc.Scenario(controller=oc.MPC(), control_period=0.5, duration=1.0))
    with pytest.raises(oc.InvalidInputError, match="mpc_problems is the MPC's"):
        oc.TPSMC().core(oc.CraneParams()).mpc_problems(0.0, np.zeros(5), np.zeros(5), np.zeros((3, 3)), 1e-3)
    with pytest.raises(oc.InvalidInputError, match="reference_share"):
        oc.simulate(oc.Scenario(controller=oc.MPC(reference_share=1.5), duration=1.0))
    # The governor keeps the sample's time: a time that is not finite is refused, not stored.
    q = np.array([0.0, 0.0, 10.0, 0.0, 0.0])
    law = _law(oc.MPC(), oc.CraneParams())
    with pytest.raises(oc.InvalidInputError, match="measurement time"):
        ref = np.array([[0.0, 0.0, 10.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
        law.sample(float("nan"), q, np.zeros(5), ref, 1e-3)


@pytest.mark.parametrize("belief", [0.95, 1.05])
def test_the_observer_takes_out_a_wrong_payload_belief(belief):
    """The disturbance observer is the law's integral action: believing the 20 t payload 5 % light
    or heavy (9.8 kN of weight fed forward wrongly on the hoist), the move still ends on its
    target. Measured 1.4e-4 m RMS on the rope after arrival and 2e-5 m at the end; without the
    observer the hoist settled 0.16-0.18 m off (docs/control.md)."""
    model = oc.CraneParams(payload_mass=20000.0 * belief)
    r = oc.simulate(oc.Scenario(controller=oc.MPC(model=model), duration=40.0))
    assert r.metrics().rmse_after_arrival_l < 1.5e-3
    assert np.abs(r.final_q[:3] - np.array(oc.Move().target)).max() < 2e-4


def test_the_governor_paces_a_plan_the_drives_cannot_follow():
    """The reference governor (docs/control.md): a plan the drives' share allows is tracked to the
    bit whatever the share; one asking more is followed along its path, later, never past its
    target. The paper's move in still water asks a peak 0.26 m/s^2 on the trolley; a share of
    0.02 of the 50 kN drives allows 0.04."""
    base = oc.Scenario(controller=oc.MPC(), control_period=1e-3)
    fits = oc.simulate(base)
    also_fits = oc.simulate(base.replace(controller=oc.MPC(reference_share=0.2)))
    assert np.array_equal(fits.q, also_fits.q)
    assert np.array_equal(fits.u, also_fits.u)
    slow = oc.simulate(base.replace(controller=oc.MPC(reference_share=0.02), duration=40.0))
    assert slow.complete
    target = np.array([5.0, 10.0, 8.0])
    # At the planned arrival (15 s) the paced load is a third of the way (measured 1.66, 3.32 m).
    at_arrival = slow.q[np.searchsorted(slow.t, 15.0), :2]
    assert np.all(at_arrival < 0.5 * target[:2]), at_arrival
    # Never past the target: measured 5.6 and 11.1 mm beyond it at most (the sway's swing), so
    # 5 cm; at 40 s within 0.3 and 0.6 mm of it (1 cm allows ten times that).
    assert np.all(slow.q[:, :2].max(axis=0) <= target[:2] + 0.05), slow.q[:, :2].max(axis=0)
    assert np.abs(slow.q[-1, :3] - target).max() < 1e-2, slow.q[-1, :3]


def test_told_the_seas_period_it_places_a_sea_the_held_disturbance_misses():
    """The wave predictor (docs/control.md): seed 49 of the Fig. 5 sea with the drives at 60 % of
    TP-SMC's ideal peak, a sea whose roll alone asks 1.33 times the trolley's limit after arrival.
    The held disturbance leaves y 0.40 m RMS off after arrival; told Sea State III's 7.5 s period
    the law moves ahead of the push and places it (examples/mpc_saturation.py, measured)."""
    path = SCENARIO_DIR / "fig5_sea_state_3.toml"
    ship = tomllib.loads(path.read_text())["ship"]
    run = dict(load_scenario(path, {"ship": {**ship, "seed": 49}}).runs)
    base = run["TP-SMC"].replace(record_every=0)
    ideal = oc.simulate(base).metrics()
    limits = (0.6 * ideal.max_fx, 0.6 * ideal.max_fy, 400e3)
    drives = Hardware(drives=(Drive(force_limit=limits[0]), Drive(force_limit=limits[1]), Drive()))
    held, told = oc.simulate_batch(
        [
            base.replace(hardware=drives, controller=oc.MPC(force_limit=limits)),
            base.replace(hardware=drives, controller=oc.MPC(force_limit=limits, wave_period=7.5)),
        ]
    )
    # Measured: held 0.163, 0.402 m; told the period, both within 0.25 m (the placing criterion).
    assert held.metrics().rmse_after_arrival_y > 0.3, held.metrics()
    assert told.metrics().rmse_after_arrival_x < 0.25, told.metrics()
    assert told.metrics().rmse_after_arrival_y < 0.25, told.metrics()
