"""Trajectory planning: the quintic of eqs. (11)-(15), the shapers and shaped references."""

import re

import numpy as np
import pytest

import offshore_crane as oc
from offshore_crane import trajectory as tr

OMEGA = np.sqrt(9.81 / 8.0)


def test_quintic_matches_its_coefficients_and_boundary_conditions():
    q = tr.Quintic(start=(0, 0, 10), target=(5, 10, 8), duration=15.0)
    a = q.coefficients()
    t = np.linspace(0, 15, 31)
    powers = np.vstack([t**i for i in range(6)]).T
    pos, vel, acc = q.evaluate(t)
    np.testing.assert_allclose(pos, powers @ a, atol=1e-12)
    d_powers = np.vstack([i * t ** max(i - 1, 0) for i in range(6)]).T
    np.testing.assert_allclose(vel, d_powers @ a, atol=1e-12)
    np.testing.assert_allclose(pos[0], (0, 0, 10), rtol=0, atol=1e-12)
    np.testing.assert_allclose(pos[-1], (5, 10, 8), rtol=0, atol=1e-12)
    np.testing.assert_allclose([vel[0], vel[-1], acc[0], acc[-1]], 0, atol=1e-12)
    # Held before and after.
    p, v, c = q.evaluate([-1.0, 20.0])
    np.testing.assert_allclose(p, [[0, 0, 10], [5, 10, 8]], rtol=0, atol=1e-12)
    np.testing.assert_allclose([v, c], 0, rtol=0, atol=1e-12)


@pytest.mark.parametrize("name", ["zv", "zvd", "zvdd", "ei"])
@pytest.mark.parametrize("zeta", [0.0, 0.02, 0.1])
def test_shaper_amplitudes_sum_to_one(name, zeta):
    s = tr.shaper(name, OMEGA, zeta)
    assert s.amplitudes.sum() == pytest.approx(1.0, abs=1e-14)
    assert np.all(s.amplitudes > 0) and s.times[0] == 0


@pytest.mark.parametrize("zeta", [0.0, 0.02, 0.1])
def test_zv_and_zvd_cancel_the_design_mode_and_zvd_is_flat_there(zeta):
    assert tr.residual_vibration(tr.zv(OMEGA, zeta), OMEGA, zeta)[0] < 1e-14
    zvd = tr.zvd(OMEGA, zeta)
    assert tr.residual_vibration(zvd, OMEGA, zeta)[0] < 1e-14
    h = 1e-5 * OMEGA
    slope = (tr.residual_vibration(zvd, OMEGA + h, zeta) - tr.residual_vibration(zvd, OMEGA - h, zeta)) / (
        2 * h
    )
    assert abs(slope[0]) < 1e-8
    # ZV alone is not flat: its slope at the design frequency is finite.
    zv = tr.zv(OMEGA, zeta)
    assert tr.residual_vibration(zv, OMEGA + h, zeta)[0] / h > 0.1


def test_ei_holds_its_tolerance_over_a_wider_band_than_zvd():
    v = 0.05
    ei = tr.ei(OMEGA, 0.0, v)
    np.testing.assert_allclose(ei.amplitudes, [(1 + v) / 4, (1 - v) / 2, (1 + v) / 4])
    assert tr.residual_vibration(ei, OMEGA)[0] == pytest.approx(v, abs=1e-12)
    ratios = np.linspace(0.3, 1.7, 2801)

    def band(s):
        ok = tr.sensitivity_curve(s, OMEGA, 0.0, ratios)[1] <= v + 1e-12
        centre = np.argmin(np.abs(ratios - 1))
        lo, hi = centre, centre
        while lo > 0 and ok[lo - 1]:
            lo -= 1
        while hi < len(ok) - 1 and ok[hi + 1]:
            hi += 1
        return ratios[hi] - ratios[lo]

    assert band(ei) > 1.3 * band(tr.zvd(OMEGA))


def test_sensitivity_curve_of_no_shaper_is_one():
    ratios, residual = tr.sensitivity_curve(tr.shaper("none", OMEGA), OMEGA)
    np.testing.assert_allclose(residual, 1.0)
    assert ratios[0] > 0


def _finite_difference_check(ref, t):
    h = 1e-5
    plus, minus = ref.sample(t + h), ref.sample(t - h)
    mid = ref.sample(t)
    np.testing.assert_allclose((plus.position - minus.position) / (2 * h), mid.velocity, atol=2e-8)
    np.testing.assert_allclose((plus.velocity - minus.velocity) / (2 * h), mid.acceleration, atol=2e-7)


@pytest.mark.parametrize("name", ["none", "zv", "zvd", "zvdd", "ei"])
def test_shaped_reference_derivatives_are_exact(name):
    move = oc.Move(shaper=name)
    ref = move.plan()
    t = np.linspace(0.3, ref.end_time - 0.3, 173)
    _finite_difference_check(ref, t)
    end = ref.sample([ref.end_time + 1.0])
    np.testing.assert_allclose(end.position[0], move.target, atol=1e-12)


def test_scheduled_shaper_derivatives_are_exact_and_it_arrives():
    move = oc.Move(start=(0, 0, 15), target=(6, 8, 5), shaper="scheduled-zvd")
    ref = move.plan()
    t = np.linspace(0.2, ref.end_time - 0.2, 151)
    _finite_difference_check(ref, t)
    after = ref.sample([ref.end_time + 0.5])
    np.testing.assert_allclose(after.position[0], move.target, atol=1e-9)


def test_scheduled_shaper_is_the_fixed_one_at_constant_rope_length():
    fixed = oc.Move(start=(0, 0, 9), target=(4, 6, 9), shaper="zvd", frequency_from="initial").plan()
    scheduled = oc.Move(start=(0, 0, 9), target=(4, 6, 9), shaper="scheduled-zvd").plan()
    t = np.linspace(0, 25, 500)
    a, b = fixed.sample(t), scheduled.sample(t)
    np.testing.assert_allclose(a.position, b.position, atol=1e-9)
    np.testing.assert_allclose(a.acceleration, b.acceleration, atol=1e-9)
    assert fixed.end_time == pytest.approx(scheduled.end_time, abs=1e-9)


def test_unshaped_axes_follow_the_plain_quintic():
    move = oc.Move(shape_axes=(True, True, False))
    ref = move.plan().sample(np.linspace(0, 20, 41))
    plain = move.quintic().evaluate(np.linspace(0, 20, 41))
    np.testing.assert_allclose(ref.position[:, 2], plain[0][:, 2])
    assert not np.allclose(ref.position[:, 0], plain[0][:, 0])


@pytest.mark.parametrize(
    "kwargs, pattern",
    [
        (dict(duration=-1.0), "duration = -1.0"),
        (dict(start=(0, 0)), "start"),
        (dict(target=(0, 0, np.nan)), "target"),
    ],
)
def test_bad_quintics_are_named(kwargs, pattern):
    with pytest.raises(oc.InvalidInputError, match=pattern):
        tr.Quintic(**kwargs)


def test_bad_shaper_settings_are_named():
    with pytest.raises(oc.InvalidInputError, match="shaper = 'zvx'"):
        oc.Move(shaper="zvx").plan()
    with pytest.raises(oc.InvalidInputError, match="frequency_from = 'median'"):
        oc.Move(frequency_from="median").plan()
    with pytest.raises(oc.InvalidInputError, match=re.escape("damping_ratio = 1.5")):
        tr.zvd(1.0, 1.5)
    with pytest.raises(oc.InvalidInputError, match=re.escape("natural frequency omega = -1.0")):
        tr.zv(-1.0)


def test_the_documented_shaper_choices_hold():
    # docs/trajectory.md: with ZVD, the mean rope length leaves the least residual sway in
    # the paper's move (so it is the default), and the rope-scheduled ZVD beats every fixed
    # ZVD on the hoisting moves.
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tools"))
    import shaper_study as study

    paper = {src: study.residual_sway(oc.Move(frequency_from=src)) for src in oc.trajectory.FREQUENCY_CHOICES}
    assert min(paper, key=paper.get) == oc.Move().frequency_from == "mean"
    assert paper["mean"] < study.residual_sway(oc.Move(shaper="none")) / 100
    for label in ("lowering: l 5 -> 15 m", "lifting: l 15 -> 5 m"):
        for shape_l in (False, True):
            row = next(r for r in study.scheduled_table(shape_l) if r[0] == label)
            assert row[5] < min(row[2:5]), row


@pytest.mark.parametrize("end", ["start", "target"])
@pytest.mark.parametrize("rope", [0.0, -8.0, float("nan")])
def test_a_move_to_a_rope_length_of_zero_or_less_is_refused(end, rope):
    # The model is singular at l = 0: refused when the move is made, naming the end.
    with pytest.raises(oc.InvalidInputError, match=rf"{end} = .* the rope length l > 0"):
        oc.Move(**{end: (1.0, 2.0, rope)})


def test_a_moves_plan_is_remembered_by_its_exact_values():
    """Planned once per move and gravity (scenarios replaced share it), keyed by the values'
    bits: a move starting at -0.0 is equal to one at 0.0 but gets its own plan, so a run never
    depends on which was planned first."""
    import offshore_crane as oc

    a = oc.Move(start=(0.0, 0.0, 10.0))
    assert a.plan() is a.plan() and a.plan(9.81) is oc.Move(start=(0.0, 0.0, 10.0)).plan()
    assert a.plan(1.62) is not a.plan(9.81)
    b = oc.Move(start=(-0.0, 0.0, 10.0))
    assert a == b and b.plan() is not a.plan()
    s = oc.Scenario(move=a)
    assert s.replace(duration=12.0).planned is s.planned
