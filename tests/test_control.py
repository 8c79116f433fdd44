"""The control laws against independent numpy evaluations of the paper's formulas, their
linearized stability, and the closed loop from Python."""

import numpy as np
import pytest

import offshore_crane as oc
from conftest import random_states
from offshore_crane import _core


def sat(s, mu):
    return np.clip(s / mu, -1.0, 1.0)


def _reference(rng):
    return rng.uniform([-2, -2, 5], [2, 2, 12], size=(3, 3)) * np.array([[1], [0.3], [0.1]])


@pytest.mark.parametrize(
    "c",
    [oc.TPSMC(), oc.TPSMC.sea_state_4(), oc.TPSMC.preset("envelope")],
    ids=["paper", "sea-state-4", "envelope"],
)
def test_tp_smc_is_eq_26(params, rng, c):
    q, qd, ship = random_states(rng, 20)
    for i in range(20):
        ref = _reference(rng)
        got = c.core(params).evaluate(0.0, q[i], qd[i], ref, ship[i])
        lam = np.array(c.lambda_gains)
        k = np.array([[c.k1, 0], [0, c.k2], [0, 0]])
        e, de = q[i, :3] - ref[0], qd[i, :3] - ref[1]
        s = de + lam * e + k @ q[i, 3:]
        mbar, hbar = oc.actuated_dynamics(params, q[i], qd[i], ship[i])
        u = (
            mbar @ (ref[2] - lam * de - k @ qd[i, 3:])
            + hbar
            - np.array(c.switching_gain) * sat(s, c.boundary_layer)
        )
        np.testing.assert_allclose(got["sliding"], s, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(got["force"], u, rtol=1e-10, atol=1e-6)


def test_without_a_motion_reference_unit_the_model_is_still_water(params, rng):
    c = oc.TPSMC()
    q, qd, _ = random_states(rng, 1)
    ref = _reference(rng)
    blind = c.core(params).evaluate(0.0, q[0], qd[0], ref, None)
    still = c.core(params).evaluate(0.0, q[0], qd[0], ref, np.zeros(9))
    np.testing.assert_array_equal(blind["force"], still["force"])


def test_tp_pd_is_eq_32(params, rng):
    for c in (oc.TPPD(), oc.TPPD.paper()):
        q, qd, _ = random_states(rng, 10)
        for i in range(10):
            ref = _reference(rng)
            got = c.core(params).evaluate(0.0, q[i], qd[i], ref)
            ku = np.array([[c.ku1, 0], [0, c.ku2], [0, 0]])
            u = -np.array(c.kp) * (q[i, :3] - ref[0]) - np.array(c.kd) * (qd[i, :3] - ref[1]) + ku @ q[i, 3:]
            np.testing.assert_allclose(got["force"], u, rtol=1e-12)


def test_asmc_is_eq_34_with_the_documented_adaptive_law(params, rng):
    c = oc.ASMC()
    q, qd, ship = random_states(rng, 20)
    for i in range(20):
        target = np.vstack([rng.uniform([-2, -2, 5], [2, 2, 12]), np.zeros(3), np.zeros(3)])
        internal = np.concatenate([rng.uniform(100, 8000, 3), rng.uniform(-1, 1, 3)])
        # Put some axes inside the band.
        got = c.core(params).evaluate(0.0, q[i], qd[i], target, ship[i], internal)
        lam = np.array(c.lambda_gains)
        k = np.array([[c.k1, 0], [0, c.k2], [0, 0]])
        s = qd[i, :3] + lam * (q[i, :3] - target[0]) + k @ q[i, 3:]
        mbar, hbar = oc.actuated_dynamics(params, q[i], qd[i], ship[i])
        gain, eta = internal[:3], internal[3:]
        u = mbar @ (-lam * qd[i, :3] - k @ qd[i, 3:]) + hbar - gain * sat(s, c.boundary_layer)
        np.testing.assert_allclose(got["force"], u, rtol=1e-10, atol=1e-6)
        outside = np.abs(s) > c.band
        dk = np.where(
            outside,
            np.array(c.gamma) * np.abs(s),
            (np.array(c.alpha) * np.abs(eta) - gain) / c.relaxation_time,
        )
        deta = (np.sign(s) - eta) / c.filter_time_constant
        np.testing.assert_allclose(got["internal_rate"], np.concatenate([dk, deta]), rtol=1e-12)
    # And inside the band explicitly.
    q0 = np.array([5.0, 10.0, 8.0, 0.0, 0.0])
    got = c.core(params).evaluate(
        0.0,
        q0,
        np.zeros(5),
        np.vstack([q0[:3], np.zeros((2, 3))]),
        None,
        [3000, 3000, 3000, 0.5, -0.5, 0.0],
    )
    np.testing.assert_allclose(
        got["internal_rate"][:3], (np.array(c.alpha) * [0.5, 0.5, 0.0] - 3000) / c.relaxation_time
    )


def closed_loop_jacobian(params, controller, q_eq, h=1e-6):
    """Jacobian of x' = f(x) with x = [q, qd], u from the controller tracking a constant
    reference at q_eq, by central differences (in the boundary layer, so the law is smooth)."""
    ref = np.vstack([q_eq[:3], np.zeros((2, 3))])

    def f(x):
        q, qd = x[:5], x[5:]
        u = controller.core(params).evaluate(0.0, q, qd, ref)["force"]
        return np.concatenate([qd, oc.accelerations(params, q, qd, u)])

    x0 = np.concatenate([q_eq, np.zeros(5)])
    if isinstance(controller, oc.TPPD):
        # TP-PD has no gravity compensation: its equilibrium hangs the load lower by
        # m_p g / k_p3. Find it with one Newton step on the hoist.
        x0[2] += params.payload_mass * params.gravity / controller.kp[2]
    assert np.abs(f(x0)).max() < 1e-6
    return np.column_stack([(f(x0 + h * e) - f(x0 - h * e)) / (2 * h) for e in np.eye(10)])


def test_printed_tp_pd_gains_are_unstable_and_the_flipped_sign_is_stable(params):
    q_eq = np.array([5.0, 10.0, 8.0, 0.0, 0.0])
    printed = np.linalg.eigvals(closed_loop_jacobian(params, oc.TPPD.paper(), q_eq))
    stable = np.linalg.eigvals(closed_loop_jacobian(params, oc.TPPD(), q_eq))
    assert printed.real.max() > 1e-3, printed
    assert stable.real.max() < -1e-3, stable


def test_the_sliding_surface_needs_k1_positive_and_k2_negative(params):
    q_eq = np.array([5.0, 10.0, 8.0, 0.0, 0.0])
    for k1, k2, stable in [(24, -24, True), (-24, -24, False), (24, 24, False)]:
        eig = np.linalg.eigvals(closed_loop_jacobian(params, oc.TPSMC(k1=k1, k2=k2), q_eq))
        assert (eig.real.max() < 0) == stable, (k1, k2, eig)


def test_zvd_shaping_leaves_far_less_residual_sway_open_loop(params):
    # Fig. 3: no disturbance, no feedback, the drives follow the reference exactly.
    dt, duration = 1e-3, 40.0
    steps = int(duration / dt)
    t = oc.half_step_times(steps, dt)
    residual = {}
    for name in ("none", "zvd"):
        plan = oc.Move(shaper=name).plan(params.gravity)
        r = plan.sample(t)
        run = oc.integrate_prescribed_motion(params, r.position, r.velocity, r.acceleration, dt)
        after = run.t > plan.end_time
        residual[name] = np.abs(run.q[after, 3:]).max()
    assert residual["none"] / residual["zvd"] > 10, residual


def test_tp_smc_in_still_water_reaches_the_target(params):
    result = oc.simulate(oc.Scenario(duration=60.0))
    assert result.complete
    # Measured: 6.5e-4 m from the target after 60 s; the bound is ten times that.
    assert np.abs(result.q[-1, :3] - np.array(result.scenario.move.target)).max() < 6.5e-3
    assert np.abs(result.sliding[1000:]).max() <= result.scenario.controller.boundary_layer
    m = result.metrics()
    # Measured at dt = 1 ms: RMSE x = 0.0646102 m, y = 0.1291840 m. Halving the step changes
    # them by 2.2e-7 and 4.9e-7 m (RK4's error); the bounds are ten times that.
    assert m.rmse_x == pytest.approx(0.0646102, abs=2.2e-6)
    assert m.rmse_y == pytest.approx(0.1291840, abs=4.9e-6)
    assert m.max_fl < 2.1e5


def test_a_python_controller_runs_the_same_law_as_the_core():
    # TP-PD written in Python, stepped through Simulator, against the core's TP-PD.
    pd = oc.TPPD()
    kp, kd = np.array(pd.kp), np.array(pd.kd)

    def law(t, q, qd, reference, ship):
        return (
            -kp * (q[:3] - reference[0])
            - kd * (qd[:3] - reference[1])
            + np.array([pd.ku1 * q[3], pd.ku2 * q[4], 0.0])
        )

    scenario = oc.Scenario(controller=pd, duration=5.0)
    core = oc.simulate(scenario)
    python = oc.simulate(scenario.replace(controller=law))
    np.testing.assert_allclose(python.q, core.q, rtol=0, atol=1e-9)
    np.testing.assert_allclose(python.u, core.u, rtol=1e-9, atol=1e-6)


def test_batch_returns_the_sequential_results_in_order():
    scenarios = [oc.Scenario(controller=c, duration=5.0) for c in (oc.TPSMC(), oc.ASMC(), oc.TPPD())]
    batch = oc.simulate_batch(scenarios, threads=2)
    for s, b in zip(scenarios, batch, strict=True):
        one = oc.simulate(s)
        np.testing.assert_array_equal(one.q, b.q)
        assert b.scenario is s


def test_sampled_controller_holds_its_output_between_samples():
    r = oc.simulate(oc.Scenario(duration=5.0, control_period=0.01))
    assert r.complete
    np.testing.assert_array_equal(r.u[1:10], np.repeat(r.u[:1], 9, axis=0))
    assert not np.array_equal(r.u[10], r.u[9])


def test_a_controller_that_believes_in_20_t_reels_in_a_5_t_load():
    # Parametric uncertainty: the plant carries 5 t, the controller's model 20 t. Its hoist
    # gravity compensation pulls 4 times too hard: the rope is reeled in until l reaches 0,
    # and the run stops with the reason and everything before it.
    plant = oc.CraneParams(payload_mass=5000.0)
    r = oc.simulate(oc.Scenario(plant=plant, controller=oc.TPSMC(model=oc.CraneParams()), duration=20.0))
    assert not r.complete
    assert "rope length l reached" in r.stop_reason
    assert r.t[-1] < 20.0 and r.rope_length[-1] < r.rope_length[0]
    # The same controller knowing the real mass carries the load.
    ok = oc.simulate(oc.Scenario(plant=plant, controller=oc.TPSMC(model=plant), duration=20.0))
    assert ok.complete


@pytest.mark.parametrize(
    "changes, pattern",
    [
        (dict(duration=-1.0), r"duration = -1.0 is not allowed"),
        (dict(dt=0.0), r"dt = 0.0 is not allowed"),
        (
            dict(control_period=0.0015),
            r"control_period = 0.0015 s is not allowed: must be a whole multiple of dt",
        ),
        (dict(control_mode="discrete"), r"control_mode = 'discrete'"),
        (dict(ship=np.zeros((7, 9))), r"ship must give shape \(9,\) or \(2001, 9\)"),
        (dict(payload_force=np.zeros(2)), r"payload_force must give shape"),
        (dict(initial_sway=(0.1,)), r"initial_sway"),
        (dict(controller=oc.TPSMC(boundary_layer=-1.0)), r"boundary layer mu = -1.0 is not allowed"),
        (dict(controller=oc.ASMC(initial_gain=(0, 1, 1))), r"initial gain K\(0\) = 0.0"),
    ],
)
def test_bad_scenarios_are_named(changes, pattern):
    with pytest.raises(oc.InvalidInputError, match=pattern):
        oc.simulate(oc.Scenario(duration=1.0).replace(**changes))


# Measured max |q_sampled - q_continuous| over 10 s at dt = 0.5 ms on the paper's move:
# TP-SMC 2.5e-7, ASMC 1.70e-4 (its adaptive gain is advanced by forward Euler when sampled,
# by RK4 when continuous), TP-PD 3.5e-5. docs/control.md quotes them; each bound is ten times
# the measured gap.
@pytest.mark.parametrize(
    "controller, bound", [(oc.TPSMC(), 2.5e-6), (oc.ASMC(), 1.7e-3), (oc.TPPD(), 3.5e-4)]
)
def test_continuous_mode_matches_sampled_at_small_steps(controller, bound):
    base = oc.Scenario(controller=controller, duration=10.0, dt=5e-4)
    a = oc.simulate(base)
    b = oc.simulate(base.replace(control_mode="continuous"))
    assert np.abs(a.q - b.q).max() < bound


def test_metrics_are_what_their_docstring_says():
    r = oc.simulate(oc.Scenario(duration=40.0))
    m = r.metrics(position_tolerance=0.05, sway_tolerance=0.01)
    e = r.q[:, :3] - r.reference.position
    assert m.rmse_x == pytest.approx(np.sqrt(np.mean(e[:, 0] ** 2)))
    assert m.max_fl == pytest.approx(np.abs(r.u[:, 2]).max())
    after = r.t >= r.arrival_time
    assert m.residual_longitudinal_sway == pytest.approx(np.abs(r.q[after, 4]).max())
    # After the settling time everything stays inside the tolerances; just before, not.
    k = np.searchsorted(r.t, m.settling_time)
    target = np.array(r.scenario.move.target)
    assert (np.abs(r.q[k:, :3] - target) <= 0.05).all() and (np.abs(r.q[k:, 3:]) <= 0.01).all()
    prev = r.q[k - 1]
    assert (np.abs(prev[:3] - target) > 0.05).any() or (np.abs(prev[3:]) > 0.01).any()


@pytest.mark.parametrize(
    "controller, preset",
    [
        (oc.TPSMC(), "tp-smc"),
        (oc.ASMC(), "asmc"),
        (oc.TPPD(), "tp-pd-stable"),
        (oc.TPPD.paper(), "tp-pd-paper"),
    ],
)
def test_python_specs_carry_exactly_the_cores_keys(params, controller, preset):
    # The keys are the core's (its presets and its parser); Python's spec() must match them.
    spec = controller.spec()
    assert set(spec) - {"kind"} == set(oc.control.PRESETS[preset])
    gains = {k: v for k, v in spec.items() if k != "kind"}
    _core.Law(spec["kind"], params, **gains).evaluate(0.0, [0, 0, 10, 0, 0], np.zeros(5), np.zeros((3, 3)))
    with pytest.raises(oc.InvalidInputError, match="unknown key 'typo'"):
        _core.Law(spec["kind"], params, **gains, typo=1.0)


def damping_of_slowest_oscillation(eigenvalues):
    """zeta = -Re / |lambda| of the oscillatory pair with the largest real part."""
    pairs = eigenvalues[np.abs(eigenvalues.imag) > 1e-6]
    slowest = pairs[np.argmax(pairs.real)]
    return -slowest.real / abs(slowest)


def test_the_sea_state_4_gains_are_stable_and_damp_the_sway_twice_as_well(params):
    # Linearized at the target (l = 8 m, inside the boundary layer). Measured: Table 2's slowest
    # pair -0.081 +- 0.685i (zeta 0.118, both sway modes), the tuned gains' -0.161 +- 0.551i
    # (zeta 0.281, y-theta) and -0.405 +- 0.913i (x-delta), every eigenvalue in the left half.
    q_eq = np.array([5.0, 10.0, 8.0, 0.0, 0.0])
    paper = np.linalg.eigvals(closed_loop_jacobian(params, oc.TPSMC(), q_eq))
    tuned = np.linalg.eigvals(closed_loop_jacobian(params, oc.TPSMC.sea_state_4(), q_eq))
    assert tuned.real.max() < -0.1, tuned
    assert damping_of_slowest_oscillation(tuned) > 2 * damping_of_slowest_oscillation(paper)


def test_the_envelope_preset_holds_a_payload_its_model_believes_light_where_the_papers_drifts():
    """The envelope preset (docs/control.md): its gains as documented; on the paper's move in
    still water it settles; with the law's model 5 % light (the plant 20 t, the model 19 t) its
    hoist, whose K = 18.7 kN exceeds the 9.8 kN of weight the model misses, keeps the rope at its
    target, where Table 2's K = 3 kN lets the payload fall. Measured at 40 s: the envelope law's
    rope 0.023 m past its target (the bound is the leaderboard's placement radius, 0.25 m), the
    paper's 17.3 m past it (the bound 5 m)."""
    c = oc.TPSMC.preset("envelope")
    assert (c.lambda_gains, c.k1, c.k2, c.switching_gain, c.boundary_layer) == (
        (0.743, 0.364, 2.91),
        14.8,
        -11.3,
        (3510.0, 10200.0, 18700.0),
        0.127,
    )
    assert c.name == "TP-SMC (envelope)"
    r = oc.simulate(oc.Scenario(controller=c, duration=40.0, dt=2e-3))
    assert r.complete
    assert np.isfinite(r.metrics().settling_time)
    light = oc.CraneParams(payload_mass=19000.0)
    held = oc.simulate(oc.Scenario(controller=oc.TPSMC.preset("envelope", light), duration=40.0, dt=2e-3))
    assert held.complete
    assert abs(held.final_q[2] - held.scenario.move.target[2]) < 0.25
    paper = oc.simulate(oc.Scenario(controller=oc.TPSMC(model=light), duration=40.0, dt=2e-3))
    assert not paper.complete or abs(paper.final_q[2] - paper.scenario.move.target[2]) > 5.0


def test_the_sea_state_4_preset_is_the_cores_and_reads_from_a_scenario_file(tmp_path):
    from offshore_crane.config import load_scenario

    p = oc.control.PRESETS["tp-smc-sea-state-4"]
    c = oc.TPSMC.sea_state_4()
    assert (c.lambda_gains, c.k1, c.k2, c.boundary_layer) == (
        tuple(p["lambda"]),
        p["k1"],
        p["k2"],
        p["boundary_layer"],
    )
    assert c.switching_gain == oc.TPSMC().switching_gain
    assert oc.TPSMC.preset("sea-state-4") == c
    f = tmp_path / "s.toml"
    f.write_text(
        'duration = 1.0\n[[run]]\nlabel = "a"\ncontroller = { kind = "tp-smc", preset = "sea-state-4", k1 = 20.0 }\n'
    )
    loaded = load_scenario(f).runs[0][1].controller
    assert loaded == oc.TPSMC.sea_state_4().__class__(**{**c.__dict__, "k1": 20.0})
    assert loaded.name == "TP-SMC (Sea State IV, changed gains)"
    # The older kind that named the preset still reads, to the same controller, with a warning.
    f.write_text(
        'duration = 1.0\n[[run]]\nlabel = "a"\ncontroller = { kind = "tp-smc-sea-state-4", k1 = 20.0 }\n'
    )
    with pytest.warns(DeprecationWarning, match="preset = 'sea-state-4'"):
        assert load_scenario(f).runs[0][1].controller == loaded


def test_presets_are_values_of_a_law(tmp_path):
    from offshore_crane.config import ScenarioError, load_scenario
    from offshore_crane.control import LAW_PRESETS, LAWS

    for kind, law in LAWS.items():
        assert law.presets() == tuple(LAW_PRESETS[kind])
        # The first preset is the dataclass's default.
        assert law.preset(law.presets()[0]) == law()
    assert oc.TPPD.preset("paper") == oc.TPPD.paper()
    assert oc.TPPD.paper().ku1 == -oc.TPPD().ku1
    with pytest.raises(oc.InvalidInputError, match="'paper', 'sea-state-4'"):
        oc.TPSMC.preset("sea-state-5")
    f = tmp_path / "s.toml"
    f.write_text('duration = 1.0\n[[run]]\nlabel = "a"\ncontroller = { kind = "tp-pd", preset = "paper" }\n')
    assert load_scenario(f).runs[0][1].controller == oc.TPPD.paper()
    f.write_text(
        'duration = 1.0\n[[run]]\nlabel = "a"\ncontroller = { kind = "asmc", preset = "sea-state-4" }\n'
    )
    with pytest.raises(ScenarioError, match="preset"):
        load_scenario(f)


def test_the_core_schema_is_the_one_list_of_every_controllers_keys(params, tmp_path):
    from offshore_crane.config import CONTROLLER_KEYS, load_scenario
    from offshore_crane.control import PRESETS, SCHEMA

    assert set(SCHEMA) == set(oc.control.LAWS)
    for controller, kind in [
        *((law(), kind) for kind, law in oc.control.LAWS.items()),
        (oc.TPSMC.sea_state_4(), "tp-smc"),
    ]:
        keys = [g["key"] for g in SCHEMA[kind]["gains"]]
        assert list(controller.spec()) == ["kind", *keys]
        assert set(CONTROLLER_KEYS[kind]) == set(keys)
    for preset, kind in [
        ("tp-smc", "tp-smc"),
        ("tp-smc-sea-state-4", "tp-smc"),
        ("asmc", "asmc"),
        ("tp-pd-paper", "tp-pd"),
        ("tp-pd-stable", "tp-pd"),
    ]:
        keys = {g["key"] for g in SCHEMA[kind]["gains"]}
        # ASMC's switching gain is adaptive: its preset has K(0) (initial_gain) instead.
        assert set(PRESETS[preset]) == keys, preset
    # The core refuses what the schema does not list, and a value below its bound.
    with pytest.raises(
        oc.InvalidInputError,
        match="unknown key 'k3'; allowed: lambda, k1, k2, switching_gain, boundary_layer",
    ):
        _core.Law("tp-smc", params, **oc.TPSMC().core(params).gains, k3=1.0)
    for kind, law in oc.control.LAWS.items():
        c = law()
        for g in SCHEMA[kind]["gains"]:
            if g["lower"] is None:
                continue
            bad = c.spec()
            bad[g["key"]] = [g["lower"] - 1.0] * g["count"] if g["count"] > 1 else g["lower"] - 1.0
            with pytest.raises(oc.InvalidInputError):
                _core.Law(bad.pop("kind"), params, **bad)
            f = tmp_path / f"{kind}_{g['key']}.toml"
            value = bad[g["key"]]
            f.write_text(
                f'duration = 1.0\n[[run]]\nlabel = "a"\ncontroller = {{ kind = "{kind}", {g["key"]} = {value} }}\n'
            )
            with pytest.raises(oc.InvalidInputError, match=f"controller.{g['key']}"):
                load_scenario(f)


def test_st_smc_is_tp_smcs_equivalent_control_with_the_super_twisting_term(params, rng):
    c = oc.STSMC()
    q, qd, ship = random_states(rng, 20)
    for i in range(20):
        ref = _reference(rng)
        w = rng.uniform(-1000.0, 1000.0, 3)
        got = c.core(params).evaluate(0.0, q[i], qd[i], ref, ship[i], w)
        lam = np.array(c.lambda_gains)
        k = np.array([[c.k1, 0], [0, c.k2], [0, 0]])
        e, de = q[i, :3] - ref[0], qd[i, :3] - ref[1]
        s = de + lam * e + k @ q[i, 3:]
        mbar, hbar = oc.actuated_dynamics(params, q[i], qd[i], ship[i])
        twist = np.array(c.alpha) * np.sqrt(np.abs(s)) * np.sign(s)
        u = mbar @ (ref[2] - lam * de - k @ qd[i, 3:]) + hbar - twist + w
        np.testing.assert_allclose(got["sliding"], s, rtol=1e-12, atol=1e-12)
        # The same tolerances as TP-SMC's against eq. (26): forces of 1e5 N to 1e-10 relative.
        np.testing.assert_allclose(got["force"], u, rtol=1e-10, atol=1e-6)
        np.testing.assert_array_equal(got["internal_rate"], -np.array(c.beta) * np.sign(s))
    with pytest.raises(oc.InvalidInputError, match="internal states has 6 samples but 3"):
        c.core(params).evaluate(0.0, q[0], qd[0], _reference(rng), None, np.zeros(6))


def test_st_smc_holds_a_payload_its_model_underestimates():
    """A 24 t container under a controller that believes in 20 t: TP-SMC's hoist switching gain
    (3 kN) cannot hold the 39 kN of gravity its model misses and the rope pays out, ST-SMC's
    integral term learns that force and holds the hoist on its reference (still water, the
    default move, 40 s)."""
    plant = oc.CraneParams(payload_mass=24000.0)
    hoist = {}
    for c in (oc.TPSMC(model=oc.CraneParams()), oc.STSMC(model=oc.CraneParams())):
        s = oc.Scenario(controller=c, plant=plant, duration=40.0)
        r = oc.simulate(s)
        assert r.status == "completed"
        hoist[c.name] = (r.metrics().rmse_after_arrival_l, abs(r.final_q[2] - s.move.target[2]))
    # Measured: TP-SMC 67 m RMSE, 87 m off at the end; ST-SMC 2.2e-7 m and below 1e-6 m.
    assert hoist["TP-SMC"][1] > 10.0
    assert hoist["ST-SMC"][0] < 2e-6
    assert hoist["ST-SMC"][1] < 1e-5


def test_st_smc_reads_from_a_scenario_file(tmp_path):
    from offshore_crane.config import load_scenario

    f = tmp_path / "s.toml"
    f.write_text(
        'duration = 1.0\n[[run]]\nlabel = "a"\ncontroller = { kind = "st-smc", beta = [1e4, 1e4, 9e3] }\n'
    )
    c = load_scenario(f).runs[0][1].controller
    assert c == oc.STSMC(beta=(1e4, 1e4, 9e3))
    assert oc.STSMC.presets() == ("standard",)


def test_st_smc_matches_tp_smc_in_the_fig5_sea():
    """docs/control.md's comparison: the Fig. 5 scenario (Sea State III, motion reference unit)
    with TP-SMC and with ST-SMC."""
    from importlib.resources import files

    from offshore_crane.config import load_scenario

    base = load_scenario(files("offshore_crane") / "scenarios" / "fig5_sea_state_3.toml").runs[0][1]
    out = {}
    for c in (oc.TPSMC(), oc.STSMC()):
        r = oc.simulate(base.replace(controller=c))
        m = r.metrics()
        step = np.abs(np.diff(r.u[1:], axis=0)).max()
        out[c.name] = (
            np.array([m.rmse_after_arrival_x, m.rmse_after_arrival_y]),
            np.array([m.max_fx, m.max_fy]),
            step,
        )
    smc, st = out["TP-SMC"], out["ST-SMC"]
    # Measured: the RMSEs agree to 5e-6 relative, ST-SMC's peaks are 1.1 % and 0.6 % higher, its
    # force moves by 99 N a sample against TP-SMC's 6 N; the bounds are about ten times (the
    # step: between 5x TP-SMC's and 10x its own).
    np.testing.assert_allclose(st[0], smc[0], rtol=5e-5)
    np.testing.assert_allclose(st[1], smc[1], rtol=0.1)
    assert 5 * smc[2] < st[2] < 1000.0


@pytest.mark.parametrize("law", [oc.TPSMC, oc.ASMC, oc.STSMC])
def test_a_sampled_sliding_law_refuses_a_surface_pole_beyond_its_period(law):
    # lambda T < 2 (SlidingSurface::check_period); at 1.9 the paper's move still settles.
    period = 0.01
    fast = law(lambda_gains=(1.8, 1.9 / period, 0.8))
    r = oc.simulate(oc.Scenario(duration=2.0, dt=0.001, control_period=period, controller=fast))
    assert r.status == "completed"
    with pytest.raises(
        oc.InvalidInputError, match=r"lambda = 200\.0 is not allowed: each lambda times the control period"
    ):
        oc.simulate(
            oc.Scenario(
                duration=2.0, dt=0.001, control_period=period, controller=law(lambda_gains=(1.8, 200.0, 0.8))
            )
        )


def _lqi_gains(c, params, rope):
    """LQI's gains from scipy's Riccati solver on a linearization made apart from the core's: the
    full model's Jacobian for the gantry axis, and the hoist's double integrator."""
    from scipy.linalg import solve_continuous_are

    # The gantry axis and its sway from the full model's Jacobian at the hanging load
    # (oc.linearize: central differences of the accelerations), with the integral state added.
    full_a, full_b = oc.linearize(params, [0.0, 0.0, rope, 0.0, 0.0])
    a = np.zeros((5, 5))
    a[0, 1] = a[2, 3] = a[4, 0] = 1.0
    a[1, 2], a[3, 2] = full_a[5, 3], full_a[8, 3]
    b = np.array([[0.0], [full_b[5, 0]], [0.0], [full_b[8, 0]], [0.0]])
    mp = params.payload_mass
    q = np.diag(
        [
            c.horizontal_position_weight,
            c.horizontal_velocity_weight,
            c.sway_weight,
            c.sway_rate_weight,
            c.horizontal_integral_weight,
        ]
    )
    p = solve_continuous_are(a, b, q, np.array([[c.horizontal_force_weight]]))
    ah = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    bh = np.array([[0.0], [1 / mp], [0.0]])
    qh = np.diag([c.hoist_position_weight, c.hoist_velocity_weight, c.hoist_integral_weight])
    ph = solve_continuous_are(ah, bh, qh, np.array([[c.hoist_force_weight]]))
    return (b.T @ p)[0] / c.horizontal_force_weight, (bh.T @ ph)[0] / c.hoist_force_weight


@pytest.mark.parametrize(
    "c",
    [
        oc.LQI(),
        oc.LQI(sway_weight=50.0, horizontal_force_weight=1e-8, hoist_integral_weight=1.0, longest_rope=12.0),
    ],
    ids=["bryson", "other"],
)
def test_lqi_is_the_riccati_gain_of_the_linearized_crane_interpolated_on_the_rope(params, rng, c):
    q, qd, ship = random_states(rng, 20)
    schedule = np.linspace(c.shortest_rope, c.longest_rope, 8)
    gains = [_lqi_gains(c, params, r)[0] for r in schedule]
    hoist = _lqi_gains(c, params, 10.0)[1]
    mass = params.trolley_mass + params.payload_mass
    for i in range(20):
        ref = _reference(rng)
        z = rng.uniform(-1.0, 1.0, 3)
        got = c.core(params).evaluate(0.0, q[i], qd[i], ref, ship[i], z)
        rope = np.clip(q[i, 2], c.shortest_rope, c.longest_rope)
        k = np.array([np.interp(rope, schedule, [kk[j] for kk in gains]) for j in range(5)])
        e, de = q[i, :3] - ref[0], qd[i, :3] - ref[1]
        delta, theta, ddelta, dtheta = q[i, 3], q[i, 4], qd[i, 3], qd[i, 4]
        u = np.array(
            [
                mass * ref[2, 0] - k @ [e[0], de[0], delta, ddelta, z[0]],
                mass * ref[2, 1] - k @ [e[1], de[1], -theta, -dtheta, z[1]],
                params.payload_mass * (ref[2, 2] - params.gravity) - hoist @ [e[2], de[2], z[2]],
            ]
        )
        # The two Riccati solvers (sign function and Newton; scipy's Schur method) and the two
        # linearizations (by hand; central differences) agree to about 4e-10 in the gains.
        np.testing.assert_allclose(got["force"], u, rtol=4e-9, atol=1e-4)
        np.testing.assert_array_equal(got["internal_rate"], e)


def test_lqi_settles_the_paper_move_and_refuses_weights_by_name():
    r = oc.simulate(oc.Scenario(controller=oc.LQI(), duration=30.0))
    m = r.metrics()
    assert r.status == "completed"
    # Measured in still water: RMSE after arrival 1.6 mm and 3.3 mm, residual sways 2.3e-4 and
    # 4.6e-4 rad, the hoist 1e-6 m; TP-SMC's are 18 mm, 36 mm, 2.6e-3 and 5.2e-3 rad. The
    # bounds are 1.5 times LQI's (ten times would reach TP-SMC's).
    assert m.rmse_after_arrival_x < 2.4e-3 and m.rmse_after_arrival_y < 5e-3
    assert m.residual_lateral_sway < 3.5e-4 and m.residual_longitudinal_sway < 7e-4
    for bad, match in (
        ({"sway_weight": 0.0}, "sway_weight = 0.0 is not allowed"),
        ({"longest_rope": 1.0}, "longest_rope = 1.0 is not allowed: must be finite and >= shortest_rope"),
        ({"hoist_velocity_weight": -1.0}, "hoist_velocity_weight = -1.0"),
    ):
        with pytest.raises(oc.InvalidInputError, match=match):
            oc.simulate(oc.Scenario(controller=oc.LQI(**bad), duration=1.0))


def test_lqi_integral_action_holds_a_payload_its_model_underestimates():
    """As ST-SMC's: a 24 t container under an LQI designed for 20 t. The integral of the hoist
    error takes out the 39 kN its feedforward misses."""
    plant = oc.CraneParams(payload_mass=24000.0)
    s = oc.Scenario(controller=oc.LQI(model=oc.CraneParams()), plant=plant, duration=40.0)
    r = oc.simulate(s)
    assert r.status == "completed"
    # Measured: the rope 2.0e-11 m from its target at 40 s (RMSE after arrival 4.2e-6 m).
    assert abs(r.final_q[2] - s.move.target[2]) < 1e-9
    assert r.metrics().rmse_after_arrival_l < 4.2e-5


@pytest.mark.parametrize(
    "c",
    [
        oc.HSMC(),
        oc.HSMC(alpha=2.0, lambda_gains=(1.0, 0.5, 0.3), sway_gain=3.0, boundary_layer=(0.5, 0.02, 1e-3)),
    ],
    ids=["standard", "other"],
)
def test_hsmc_gives_its_reaching_law_on_the_full_model(params, rng, c):
    """The force the core returns, put into the full model (a dense solve of M qdd = [u, 0, 0]
    - h, not the core's Schur complement), makes the second-layer surfaces obey
    S' = -k S - eta sat(S, phi), at 50 random states with ship motion."""
    q, qd, ship = random_states(rng, 50)
    for i in range(50):
        ref = _reference(rng)
        got = c.core(params).evaluate(0.0, q[i], qd[i], ref, ship[i])
        e, de = q[i, :3] - ref[0], qd[i, :3] - ref[1]
        (delta, theta), (ddelta, dtheta) = q[i, 3:], qd[i, 3:]
        lam, a, c2 = np.array(c.lambda_gains), c.alpha, c.sway_gain
        s = np.array(
            [
                a * (de[0] + lam[0] * e[0]) + ddelta + c2 * delta,
                a * (de[1] + lam[1] * e[1]) - (dtheta + c2 * theta),
                de[2] + lam[2] * e[2],
            ]
        )
        m = oc.mass_matrix(params, q[i], ship[i])
        h = oc.bias_forces(params, q[i], qd[i], ship[i])
        qdd = np.linalg.solve(m, np.concatenate([got["force"], [0.0, 0.0]]) - h)
        ea = qdd[:3] - ref[2]
        s_dot = np.array(
            [
                a * (ea[0] + lam[0] * de[0]) + qdd[3] + c2 * ddelta,
                a * (ea[1] + lam[1] * de[1]) - (qdd[4] + c2 * dtheta),
                ea[2] + lam[2] * de[2],
            ]
        )
        wanted = -np.array(c.reaching_rate) * s - np.array(c.switching_gain) * sat(
            s, np.array(c.boundary_layer)
        )
        np.testing.assert_allclose(got["sliding"], s, rtol=1e-12, atol=1e-12)
        # Measured within 2.4e-15 of the terms' size over 50 random states (two solvers' rounding).
        scale = np.abs(a * ea).max() + np.abs(qdd[3:]).max() + 1.0
        np.testing.assert_allclose(s_dot, wanted, rtol=0, atol=3e-14 * scale)


def _hsmc_linear_loop(c, rope, g=9.81):
    """The gantry axis under HSMC linearized about the hanging load (the reaching law's linear
    part, k S), on [e, e', delta, delta']: delta'' = (x'' - g delta) / l."""
    a, c1, c2, k = c.alpha, c.lambda_gains[0], c.sway_gain, c.reaching_rate[0]
    s_row = np.array([a * c1, a, c2, 1.0])
    # alpha (v + c1 e') + (v - g delta) / l + c2 delta' = -k S, solved for v = x''.
    v_row = (-k * s_row - np.array([0.0, a * c1, -g / rope, c2])) / (a + 1.0 / rope)
    loop = np.zeros((4, 4))
    loop[0, 1] = loop[2, 3] = 1.0
    loop[1] = v_row
    loop[3] = (v_row - np.array([0.0, 0.0, g, 0.0])) / rope
    return np.linalg.eigvals(loop)


def test_hsmc_is_stable_exactly_for_positive_alpha_and_a_sway_gain_above_lambda():
    # Routh-Hurwitz on (1 + alpha l) s^3 + (alpha l c1 + c2) s^2 + alpha g s + alpha g c1: stable
    # iff c2 > c1 (alpha > 0), whatever the rope and alpha; the law refuses c2 <= c1.
    for alpha, c1, rope in ((0.1, 1.0, 2.0), (1.0, 0.3, 9.0), (3.0, 2.0, 30.0)):
        for c2, stable in ((0.95 * c1, False), (1.05 * c1, True)):
            loop = _hsmc_linear_loop(oc.HSMC(alpha=alpha, lambda_gains=(c1, c1, 0.8), sway_gain=c2), rope)
            assert (loop.real.max() < 0) == stable, (alpha, c1, c2, rope)
    with pytest.raises(
        oc.InvalidInputError, match=r"sway_gain = 0\.9 is not allowed: must exceed the horizontal"
    ):
        oc.simulate(
            oc.Scenario(controller=oc.HSMC(lambda_gains=(1.0, 0.3, 0.8), sway_gain=0.9), duration=1.0)
        )
    with pytest.raises(
        oc.InvalidInputError, match=r"reaching_rate = 300\.0 is not allowed: times the control"
    ):
        oc.simulate(oc.Scenario(controller=oc.HSMC(reaching_rate=(2.0, 300.0, 2.0)), duration=1.0, dt=0.01))
    for rope in (2.0, 9.0, 30.0):
        assert _hsmc_linear_loop(oc.HSMC(), rope).real.max() < 0
        for alpha in (-0.1, -0.3, -1.0, -2.0):  # -1/l itself is singular
            assert _hsmc_linear_loop(oc.HSMC(alpha=alpha), rope).real.max() > 0, (alpha, rope)
    # The preset's slowest pole at a 9 m rope: -0.37 +- 0.56i 1/s.
    slowest = min(_hsmc_linear_loop(oc.HSMC(), 9.0), key=lambda z: -z.real)
    assert abs(slowest.real + 0.372) < 0.01 and abs(abs(slowest.imag) - 0.559) < 0.01
    with pytest.raises(
        oc.InvalidInputError, match=r"alpha = -0\.5 is not allowed: must be finite and > 0 rad/m"
    ):
        oc.simulate(oc.Scenario(controller=oc.HSMC(alpha=-0.5), duration=1.0))


def test_hsmc_settles_the_paper_move_with_less_residual_sway_in_the_fig5_sea():
    from importlib.resources import files

    from offshore_crane.config import load_scenario

    base = load_scenario(files("offshore_crane") / "scenarios" / "fig5_sea_state_3.toml").runs[0][1]
    out = {}
    for c in (oc.TPSMC(), oc.HSMC()):
        r = oc.simulate(base.replace(controller=c))
        assert r.status == "completed"
        m = r.metrics()
        out[c.name] = np.array([m.residual_lateral_sway, m.residual_longitudinal_sway])
    # Measured (one sea): HSMC (0.0051, 0.0072) rad against TP-SMC's (0.0072, 0.0158).
    assert np.all(out["HSMC"] < 0.8 * out["TP-SMC"]), out


def _lqi_core_gains(c, params, rope):
    """The core's gantry gains at one rope, read from the law by unit perturbations (it is
    linear in its state, so the differences are exact up to rounding)."""
    ref = np.array([[0, 0, rope], [0, 0, 0], [0, 0, 0]], float)

    def fx(q=(0, 0, rope, 0, 0), qd=(0, 0, 0, 0, 0), z=(0, 0, 0)):
        return c.core(params).evaluate(0.0, q, qd, ref, None, np.array(z, float))["force"][0]

    base = fx()
    return -np.array(
        [
            fx(q=(1, 0, rope, 0, 0)) - base,
            fx(qd=(1, 0, 0, 0, 0)) - base,
            (fx(q=(0, 0, rope, 1e-3, 0)) - base) / 1e-3,
            (fx(qd=(0, 0, 0, 1e-3, 0)) - base) / 1e-3,
            fx(z=(1, 0, 0)) - base,
        ]
    )


def test_lqi_designs_at_the_corners_of_its_tuning_ranges_match_scipy(params):
    """Every corner of tune's ranges for LQI, at the shortest and longest rope: Hamiltonians
    with condition numbers up to 1e13, where the sign function alone stalls at its rounding
    floor and Newton's method on the Riccati equation finishes."""
    from itertools import product

    from offshore_crane.studies.tuning import DEFAULT_BOUNDS

    bounds = DEFAULT_BOUNDS[oc.LQI]
    worst = 0.0
    for corner in product(*bounds.values()):
        for rope in (2.0, 30.0):
            c = oc.LQI(shortest_rope=rope, longest_rope=rope, **dict(zip(bounds, corner, strict=True)))
            k = _lqi_gains(c, params, rope)[0]
            worst = max(worst, np.abs(_lqi_core_gains(c, params, rope) - k).max() / np.abs(k).max())
    # The two solvers' difference, of the largest gain over the 128 designs: measured 4.2e-10 on
    # an Intel Xeon with AVX-512 and 4.6e-9 on an AMD EPYC without it. The core's gains are the
    # same bits on both; scipy's LAPACK (OpenBLAS picks its kernels by CPU) is not, and on these
    # condition numbers (1e13) its rounding moves the reference by that much.
    assert worst < 5e-8
