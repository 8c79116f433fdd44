"""Two hulls in one wave field and a container landing on the second one's deck: the phase law
of the hulls' motions, the landing point's displacement, and touchdown located inside a step."""

from __future__ import annotations

import numpy as np
import pytest

import offshore_crane as oc
from offshore_crane.integrate import half_step_times, integrate_prescribed_motion
from offshore_crane.sea import (
    DEFAULT_VESSEL,
    LandingPoint,
    SecondOrderVessel,
    SecondVessel,
    WaveShipMotion,
    sea_state,
    sea_state_waves,
    vessel_pair,
)
from offshore_crane.transfer import find_touchdown, touchdown_of_track


def waves(heading: float = 100.0, seed: int = 1) -> oc.sea.WaveComponents:
    return sea_state_waves(sea_state(3), seed=seed, heading_deg=heading)


def test_with_way_on_both_hulls_meet_the_waves_at_the_crane_ships_encounter_frequency() -> None:
    w = waves(heading=150.0)
    crane, second = vessel_pair(w, SecondVessel(position=(0.0, 30.0)), forward_speed=3.0)
    assert np.array_equal(second.encounter_frequency, crane.encounter_frequency)
    assert not np.allclose(crane.encounter_frequency, w.omega), "3 m/s shifts the encounter frequency"
    with pytest.raises(oc.InvalidInputError, match="head the same way"):
        vessel_pair(w, SecondVessel(position=(0.0, 30.0), heading_deg=20.0), forward_speed=3.0)


def test_two_hulls_at_one_point_move_identically() -> None:
    crane, second = vessel_pair(waves(), SecondVessel(position=(0.0, 0.0)))
    assert np.array_equal(crane.coefficients, second.coefficients)
    assert np.array_equal(crane.encounter_frequency, second.encounter_frequency)


@pytest.mark.parametrize("heading", [90.0, 135.0, 180.0])
def test_the_phase_between_the_hulls_is_the_waves_travel_between_them(heading: float) -> None:
    """Each component's heave at O_2 = (X, Y) is the crane ship's times e^{-i k (X cos b + Y sin b)}
    for hulls of the same response at the same heading (to rounding: 1e-15 measured)."""
    w = waves(heading)
    x, y = 30.0, -25.0
    crane, second = vessel_pair(w, SecondVessel(position=(x, y)))
    expected = np.exp(-1j * w.wavenumber * (x * np.cos(w.direction) + y * np.sin(w.direction)))
    for dof in range(3):
        ratio = second.coefficients[dof] / crane.coefficients[dof]
        assert np.abs(ratio - expected).max() < 1e-12


def test_the_cross_spectrum_phase_at_separation_d_is_k_d_cos_beta() -> None:
    """Measured on the records as a spectral analyst would: the heaves' cross-spectrum (scipy's
    csd, 20 minutes at 4 Hz) has, near the peak, the phase -k d cos(beta) of separation d along x.
    Tolerance 0.15 rad: the estimate's scatter over Welch segments at this length."""
    from scipy.signal import csd

    w = waves(heading=150.0, seed=3)
    d = 40.0
    crane, second = vessel_pair(w, SecondVessel(position=(d, 0.0)))
    t = np.arange(0.0, 1200.0, 0.25)
    z1, z2 = crane.sample(t)[:, 0], second.sample(t)[:, 0]
    f, pxy = csd(z1, z2, fs=4.0, nperseg=1024)
    omega = 2 * np.pi * f
    band = (omega > 0.75) & (omega < 0.9)  # around Sea State III's peak, 2 pi / 7.5 s
    k = omega[band] ** 2 / 9.81
    # csd(x, y) is E[conj(X) Y]: the phase of y relative to x.
    measured = np.angle(pxy[band])
    predicted = np.angle(np.exp(-1j * k * d * np.cos(np.deg2rad(150.0))))
    assert np.abs(np.angle(np.exp(1j * (measured - predicted)))).max() < 0.15


def test_each_hulls_spectrum_is_its_rao_times_the_seas() -> None:
    """|c_j| = |RAO(omega_j, beta_j - heading)| a_j for the second hull, a vessel of its own at
    its own heading: its motion spectrum is |RAO|^2 times the sea's."""
    w = waves(heading=120.0)
    barge = SecondOrderVessel(length=40.0, beam=12.0, heave_period=5.0, roll_period=8.0)
    _, second = vessel_pair(w, SecondVessel(position=(10.0, 35.0), heading_deg=30.0, rao=barge))
    rao = barge(w.omega, w.direction - np.deg2rad(30.0))
    for dof in range(3):
        assert np.allclose(
            np.abs(second.coefficients[dof]), np.abs(rao[dof]) * w.amplitude, rtol=1e-12, atol=0
        )


def test_the_landing_point_moves_with_the_deck() -> None:
    """The point's vertical displacement is heave + y roll - x pitch, its horizontal ones the
    roll and pitch lever arms of its height, turned by the vessel's heading; the core's
    generator gives the same as the direct sum (to its interpolation's 1e-12 of the amplitude)."""
    _, motion = vessel_pair(waves(), SecondVessel(position=(0.0, 40.0), heading_deg=90.0))
    point = LandingPoint(
        motion, SecondVessel(position=(0.0, 40.0), heading_deg=90.0), x=5.0, y=-3.0, height=2.0
    )
    t = np.linspace(0.0, 60.0, 301)
    m = motion.sample(t)
    heave, roll, pitch = m[:, 0], m[:, 3], m[:, 6]
    own = np.stack([2.0 * pitch, -2.0 * roll, heave - 3.0 * roll - 5.0 * pitch], axis=1)
    # A quarter turn: the vessel's x is the crane ship's y, its y the crane ship's -x.
    expected = np.stack([-own[:, 1], own[:, 0], own[:, 2]], axis=1)
    d = point.sample(t)
    assert np.abs(d[:, [0, 3, 6]] - expected).max() < 1e-12
    assert np.abs(point.generator.sample(t) - d).max() < 1e-11
    assert np.allclose(point.mean_position, [3.0, 45.0, 2.0], atol=1e-12)


def test_a_load_lowered_onto_a_heaving_deck_touches_down_at_the_analytic_instant() -> None:
    """The issue's constructed case: the hoist pays out at 0.4 m/s (the load
    straight below the trolley, z = h - l exactly) from l = 6 m over a deck heaving as 0.3 sin(0.9 t) at
    z = -0.5 m; the container's bottom 2.591 m below the rope's end. The root of
    h - l(t) - 2.591 - (-0.5 + 0.3 sin 0.9 t) by Newton (near 4.6 s), against the located touchdown: within
    1e-9 s (measured 0: the payload's height is linear, so its Hermite interpolant is exact)."""
    params = oc.CraneParams()
    dt, steps, rate = 1e-3, 6000, 0.4
    th = half_step_times(steps, dt)
    hold = np.zeros((len(th), 3))
    hold[:, 2] = 6.0 + rate * th
    speed = np.zeros_like(hold)
    speed[:, 2] = rate
    run = integrate_prescribed_motion(params, hold, speed, np.zeros_like(hold), dt)
    deck = WaveShipMotion(np.array([0.9]), np.array([[-0.3j], [0.0], [0.0]]))
    point = LandingPoint(deck, SecondVessel(position=(0.0, 0.0), level=-0.5))
    found = touchdown_of_track(params, 0.0, dt, run.q, run.qd, None, point, 2.591)
    assert found is not None
    t = 4.5
    for _ in range(60):
        g = params.height - (6.0 + rate * t) - 2.591 - (-0.5 + 0.3 * np.sin(0.9 * t))
        t -= g / (-rate - 0.27 * np.cos(0.9 * t))
    assert abs(found.time - t) < 1e-9
    assert found.relative_velocity == pytest.approx(-rate - 0.27 * np.cos(0.9 * t), abs=1e-9)
    assert found.deck_rising == (np.cos(0.9 * t) > 0)
    assert np.abs(found.offset).max() < 1e-12
    assert np.abs(found.sway).max() < 1e-12


def test_no_touchdown_when_the_container_stays_clear() -> None:
    params = oc.CraneParams()
    q = np.tile([0.0, 0.0, 5.0, 0.0, 0.0], (100, 1))
    deck = WaveShipMotion(np.array([0.9]), np.array([[-0.3j], [0.0], [0.0]]))
    point = LandingPoint(deck, SecondVessel(position=(0.0, 0.0), level=-0.5))
    assert touchdown_of_track(params, 0.0, 1e-3, q, np.zeros_like(q), None, point) is None


def test_tp_smc_lowers_a_container_onto_a_heaving_barge_in_sea_state_3() -> None:
    """A closed-loop landing: TP-SMC lowers the load from l = 5 m to 9.5 m at (5, 10) over a
    barge deck 1.2 m below the crane ship's, both hulls in the Fig. 5 sea, the barge's origin
    beside the landing point. The touchdown comes during the lowering, closing (relative velocity
    below zero: -0.84 m/s measured, the deck rising) and within half a metre of the landing
    point horizontally (0.39 m measured: TP-SMC's tracking error in the sea)."""
    w = waves()
    second = SecondVessel(position=(5.0, 30.0), rao=DEFAULT_VESSEL, level=-1.2)
    crane, barge = vessel_pair(w, second)
    point = LandingPoint(barge, second, x=0.0, y=-20.0)
    s = oc.Scenario(
        move=oc.Move(start=(0.0, 0.0, 5.0), target=(5.0, 10.0, 9.5), duration=15.0),
        ship=crane,
        duration=25.0,
    )
    result = oc.simulate(s)
    found = find_touchdown(result, point)
    assert found is not None
    assert 5.0 < found.time < 25.0
    assert found.relative_velocity < 0
    assert np.hypot(*found.offset) < 0.5
    with pytest.raises(oc.InvalidInputError, match="record_every"):
        find_touchdown(oc.simulate(s.replace(record_every=10)), point)


def test_relative_motion_compensation_lands_softer_on_paired_seas() -> None:
    """The issue's check: TP-SMC lowering a container straight down from l = 5 m onto a barge
    alongside (Sea State III, heading 100 deg, seeds 1-12), the move ending with the box's
    bottom 0.3 m below the deck's mean level, with the hoist compensating the deck's heave
    relative to the trolley from 7.5 s (blended over 3 s; both hulls' motions known exactly: an
    upper bound) and without, on the same seas. With it the box meets the deck at the planned
    descent rate, on every sea at the same point of the move; without it whenever the deck rises
    to meet it, at the planned rate then plus the deck's heave. docs/transfer.md quotes these
    numbers: the test holds the median closing speed below half (measured 0.38 of it)."""
    from offshore_crane.transfer import compensated_reference

    plain, compensated, times = [], [], []
    for seed in range(1, 13):
        second = SecondVessel(position=(5.0, 30.0), level=-1.2)
        crane, barge = vessel_pair(waves(seed=seed), second)
        point = LandingPoint(barge, second, x=0.0, y=-20.0)
        target_rope = oc.CraneParams().height - (-1.2 + 2.591 - 0.3)
        s = oc.Scenario(
            move=oc.Move(start=(5, 10, 5), target=(5, 10, target_rope)), ship=crane, duration=25.0
        )
        a = find_touchdown(oc.simulate(s), point)
        b = find_touchdown(oc.simulate(s, reference=compensated_reference(s, point, start=7.5)), point)
        assert a is not None and b is not None, seed
        plain.append(abs(a.relative_velocity))
        compensated.append(abs(b.relative_velocity))
        times.append(b.time)
    assert all(c < p for c, p in zip(compensated, plain, strict=True))
    assert np.median(compensated) < 0.5 * np.median(plain)
    # The same instant of the move on every sea (the deck's motion compensated away).
    assert np.ptp(times) < 0.1
