"""The signals Rust generates inside a run, against what Python computes directly."""

import numpy as np
import pytest

import offshore_crane as oc
from offshore_crane import _core, forces, sea
from offshore_crane.trajectory import Quintic, RopeScheduledShaper


def direct_ship_motion(record: sea.WaveShipMotion, t: np.ndarray) -> np.ndarray:
    """Re sum_j (i w_j)^n c_dj e^{i w_j t}, summed directly (no blocks, no interpolation)."""
    w, c = record.encounter_frequency, record.coefficients
    out = np.empty((len(t), 9))
    for a in range(0, len(t), 5000):
        e = np.exp(1j * np.outer(t[a : a + 5000], w))
        for d in range(3):
            for n in range(3):
                out[a : a + 5000, 3 * d + n] = (e @ (c[d] * (1j * w) ** n)).real
    return out


@pytest.mark.parametrize("code, heading, speed", [(3, 135.0, 0.0), (4, 30.0, 3.0), (4, 200.0, -2.0)])
def test_generated_sea_equals_the_direct_sum_over_three_hours(code, heading, speed):
    record = sea.ship_motion(
        sea.sea_state_waves(sea.sea_state(code), seed=7, heading_deg=heading), forward_speed=speed
    )
    t = np.sort(np.random.default_rng(1).uniform(0.0, 3 * 3600.0, 60_000))
    got = record.generator.sample(t)
    want = direct_ship_motion(record, t)
    relative = np.abs(got - want).max(axis=0) / np.abs(want).max(axis=0)
    # Measured 0.4e-12 to 1.8e-12 for each of the nine columns, dominated by the rounding of
    # w t near t = 3 h (w t ~ 4.5e4 rad), not by the interpolation: ten times that.
    assert relative.max() < 1.5e-11, relative


def test_generated_sea_does_not_depend_on_the_order_of_the_times():
    record = sea.ship_motion(sea.sea_state_waves(sea.PAPER_SEA_STATE_III, seed=3))
    t = np.random.default_rng(2).uniform(-50.0, 500.0, 2000)
    order = np.argsort(t)
    a = record.generator.sample(t)
    b = record.generator.sample(t[order])
    assert np.array_equal(a[order], b)


def test_the_shaped_reference_generator_equals_the_planner():
    for move in [
        oc.Move(),
        oc.Move(shaper="zvdd", start_time=2.0),
        oc.Move(shaper="ei", shape_axes=(True, False, True)),
    ]:
        plan = move.plan(9.81)
        t = np.linspace(-1.0, 40.0, 4001)
        p, v, a = plan.generator.sample(t)
        r = plan.sample(t)
        # Same operations in the same order: equal to rounding (measured: bit-identical).
        np.testing.assert_allclose(p, r.position, rtol=0, atol=1e-14)
        np.testing.assert_allclose(v, r.velocity, rtol=0, atol=1e-15)
        np.testing.assert_allclose(a, r.acceleration, rtol=0, atol=1e-15)
        assert plan.generator.end_time == plan.end_time


@pytest.mark.parametrize(
    "l0, l1, duration, zeta, kind",
    [
        (10.0, 6.0, 15.0, 0.02, "zvd"),
        (8.0, 12.0, 10.0, 0.0, "zv"),
        (10.0, 8.0, 300.0, 0.05, "zvdd"),
        (10.0, 10.0, 5.0, 0.0, "zvd"),
    ],
)
def test_the_rope_scheduled_generator_equals_the_planner(l0, l1, duration, zeta, kind):
    plan = RopeScheduledShaper(Quintic((0, 0, l0), (5, 10, l1), duration, 0.5), kind=kind, damping_ratio=zeta)
    t = np.linspace(-1.0, duration + 15.0, 20001)
    p, v, a = plan.generator.sample(t)
    r = plan.sample(t)
    # The same table, quadrature and Newton steps: measured 1.4e-14 m, 1.3e-15 m/s, 1.1e-15 m/s^2.
    np.testing.assert_allclose(p, r.position, rtol=0, atol=1.5e-13)
    np.testing.assert_allclose(v, r.velocity, rtol=0, atol=1.5e-14)
    np.testing.assert_allclose(a, r.acceleration, rtol=0, atol=1.5e-14)
    assert plan.generator.end_time == pytest.approx(plan.end_time, abs=1e-12)


def test_a_rope_scheduled_run_equals_the_run_on_python_samples(monkeypatch):
    s = oc.Scenario(
        duration=25.0,
        move=oc.Move(shaper="scheduled-zvd"),
        ship=sea.ship_motion(sea.sea_state_waves(sea.PAPER_SEA_STATE_III, seed=3, heading_deg=100)),
    )
    generated = oc.simulate(s)

    def samples(plan):
        r = plan.sample(s.t0 + 0.5 * s.dt * np.arange(2 * s.steps + 1))
        return (r.position, r.velocity, r.acceleration)

    monkeypatch.setattr(RopeScheduledShaper, "generator", property(samples))
    sampled = oc.simulate(s)
    gap = np.abs(generated.q - sampled.q).max()
    # The references agree to ~1e-14 m; the closed loop carries that over: measured 3.6e-15 m.
    assert gap < 4e-14, gap


def test_generated_forces_equal_their_python_samples():
    t = np.linspace(0.0, 20.0, 20001)
    cases = [
        forces.ImpactForce(time=3.0, duration=0.5, force=(0.0, 2e4, 0.0)),
        forces.ImpactForce(time=3.0, duration=0.5, force=(1e4, 0.0, 0.0), shape="rectangular"),
        forces.StepForce(time=7.5, force=(100.0, -50.0, 10.0)),
        forces.ForceSeries(np.array([0.0, 4.0, 20.0]), np.array([[0.0, 0, 0], [1e3, 0, 0], [0, 2e3, 0]])),
    ]
    for f in cases:
        (part,) = f.parts()
        # Rust's libm sine against numpy's: a few ulps of the peak force.
        np.testing.assert_allclose(part.sample(t), f.sample(t), rtol=0, atol=1e-11)
    wind = forces.WindForce(mean_speed=12.0, direction_deg=30.0, seed=4)
    (part,) = wind.parts()
    want = wind.sample(t)
    # The gust is interpolated between nodes 6 ms apart: measured 2e-13 of the peak drag.
    assert np.abs(part.sample(t) - want).max() < 2e-12 * np.abs(want).max()


def test_forces_that_cannot_be_described_are_sampled():
    class Mine(forces.PayloadForce):
        def sample(self, t):
            return np.outer(np.ones(len(np.atleast_1d(t))), [1.0, 2.0, 3.0])

    assert Mine().parts() is None
    assert (Mine() + forces.StepForce(1.0, (1, 0, 0))).parts() is None
    both = forces.StepForce(1.0, (1, 0, 0)) + forces.StepForce(2.0, (0, 1, 0))
    assert len(both.parts()) == 2
    with pytest.raises(TypeError):
        forces.StepForce(1.0, (1, 0, 0)) + 5


def test_force_series_must_cover_the_run():
    series = forces.ForceSeries(np.array([0.0, 1.0]), np.zeros((2, 3)))
    with pytest.raises(oc.InvalidInputError, match="force series end"):
        oc.simulate(oc.Scenario(duration=2.0, payload_force=series))


def test_generator_inputs_are_checked_and_named():
    with pytest.raises(oc.InvalidInputError, match="harmonic weight"):
        _core.WaveMotion([1.0, 2.0], np.array([[np.nan, 0], [0, 0], [0, 0]]), np.zeros((3, 2)))
    with pytest.raises(oc.InvalidInputError, match=r"real must have shape \(3, 2\)"):
        _core.WaveMotion([1.0, 2.0], np.zeros((2, 2)), np.zeros((3, 2)))
    with pytest.raises(oc.InvalidInputError, match="amplitudes must sum to 1"):
        _core.ShapedQuintic([0, 0, 10], [5, 10, 8], 15.0, 0.0, [0.5, 0.6], [0.0, 1.0], (True, True, True))
    with pytest.raises(oc.InvalidInputError, match='shape = "square" is not allowed'):
        _core.ForcePart.pulse(1.0, 0.5, [1.0, 0, 0], "square")
    with pytest.raises(oc.InvalidInputError, match="pulse duration"):
        _core.ForcePart.pulse(1.0, -0.5, [1.0, 0, 0], "half-sine")


@pytest.mark.parametrize("smoothing", [None, "gcv"])
def test_a_measured_record_is_read_in_rust_exactly_as_its_splines(smoothing):
    kwargs = {} if smoothing is None else {"smoothing": smoothing}
    rec = sea.read_ship_motion_csv(
        sea.EXAMPLE_FILE, heave="heave_cm", roll="roll_deg", pitch="pitch_deg", length_unit="cm", **kwargs
    )
    t = np.sort(np.random.default_rng(5).uniform(0.0, rec.duration, 20_000))
    want = rec.sample(t)
    relative = np.abs(rec.generator.sample(t) - want).max(axis=0) / np.abs(want).max(axis=0)
    # The cubic-Hermite reading reproduces the cubic splines: measured at most 6e-15.
    assert relative.max() < 6e-14, relative
    run = oc.simulate(oc.Scenario(duration=20.0, ship=rec))
    sampled = oc.simulate(oc.Scenario(duration=20.0, ship=rec.sample))
    assert run.complete and np.abs(run.q - sampled.q).max() < 3e-13  # measured 3.4e-14 m
    with pytest.raises(oc.InvalidInputError, match="ship record end"):
        oc.simulate(oc.Scenario(duration=130.0, ship=rec))
