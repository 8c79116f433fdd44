//! Physics checks of the model and the integrator: conservation laws, convergence order,
//! known small-oscillation frequencies, mirror symmetry and positive definiteness.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::panic
)]

mod common;

use nalgebra::Vector3;
use offshore_crane_core::model::{accelerations, energy, EquationsOfMotion};
use offshore_crane_core::open_loop::{integrate_forces, integrate_prescribed_motion, Disturbances};
use offshore_crane_core::signal::PayloadForce;
use offshore_crane_core::{
    ActuatedReference, CraneParams, ReferenceSource, ShipMotion, ShipSource, Signal, State, Vector5,
};

const PAPER: CraneParams = CraneParams::PAPER;

fn run(
    start: State,
    u: Vector3<f64>,
    dt: f64,
    steps: usize,
    disturbances: &mut Disturbances<'_>,
) -> Vec<State> {
    let forces = vec![u; steps];
    let mut out = vec![start; steps + 1];
    integrate_forces(&PAPER, dt, 0.0, &start, &forces, disturbances, &mut out).unwrap();
    out
}

fn relative_drift(energies: impl Iterator<Item = f64>, reference: f64) -> f64 {
    energies
        .map(|e| ((e - reference) / reference).abs())
        .fold(0.0, f64::max)
}

/// A tiny deterministic generator (xorshift) so the tests need no dependency.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

#[test]
fn energy_is_conserved_in_free_motion() {
    // u = 0: nothing holds the rope, the load falls while it swings and drags the crane.
    let start = State::new([0.5, -0.3, 10.0, 0.3, -0.2], [0.1, 0.0, 0.0, 0.05, 0.1]);
    let states = run(start, Vector3::zeros(), 1e-3, 2000, &mut Disturbances::none());
    assert!(states.last().unwrap().q[2] > 20.0, "the load should have fallen");
    let e0 = energy(&PAPER, &start, &ShipMotion::STILL).unwrap();
    let drift = relative_drift(
        states
            .iter()
            .map(|s| energy(&PAPER, s, &ShipMotion::STILL).unwrap()),
        e0,
    );
    assert!(drift < 1e-9, "relative energy drift {drift:e}");
}

#[test]
fn energy_balances_the_work_of_a_constant_hoist_force() {
    // fl = -1.02 m_p g: the hoist lifts and the sway pumps the rope; E - fl (l - l0) is constant.
    let fl = -1.02 * PAPER.payload_mass() * PAPER.gravity();
    let start = State::new([0.0, 0.0, 10.0, 0.25, 0.15], [0.0; 5]);
    let states = run(
        start,
        Vector3::new(0.0, 0.0, fl),
        1e-3,
        20_000,
        &mut Disturbances::none(),
    );
    let e0 = energy(&PAPER, &start, &ShipMotion::STILL).unwrap();
    let balance = states
        .iter()
        .map(|s| energy(&PAPER, s, &ShipMotion::STILL).unwrap() - fl * (s.q[2] - start.q[2]));
    let drift = relative_drift(balance, e0);
    assert!(drift < 1e-9, "relative drift of E - W {drift:e}");
}

/// Ship motion with analytic derivatives, sampled at half steps.
fn ship_signal(steps: usize, dt: f64) -> Vec<ShipMotion> {
    (0..=2 * steps)
        .map(|i| common::heaving_ship(i as f64 * dt / 2.0, 1.0))
        .collect()
}

#[test]
fn rk4_converges_with_order_four_on_a_moving_ship() {
    let duration = 4.0;
    let start = State::new([0.0, 0.0, 10.0, 0.2, -0.1], [0.2, 0.1, 0.0, 0.0, 0.0]);
    let u = Vector3::new(500.0, -300.0, -PAPER.payload_mass() * PAPER.gravity());
    let final_state = |steps: usize| {
        let dt = duration / steps as f64;
        let ship = ship_signal(steps, dt);
        let mut d = Disturbances {
            ship: ShipSource::Sampled(Signal::HalfSteps(&ship)),
            payload_force: PayloadForce::none(),
        };
        *run(start, u, dt, steps, &mut d).last().unwrap()
    };
    let reference = final_state(6400);
    let error = |steps: usize| {
        let s = final_state(steps);
        ((s.q - reference.q).norm_squared() + (s.qd - reference.qd).norm_squared()).sqrt()
    };
    let (e1, e2, e3) = (error(100), error(200), error(400));
    for ratio in [e1 / e2, e2 / e3] {
        assert!(
            (ratio - 16.0).abs() < 1.5,
            "error ratio {ratio} (errors {e1:e} {e2:e} {e3:e})"
        );
    }
}

/// Period from the upward zero crossings of a signal, interpolated linearly.
fn period(t: &[f64], v: &[f64]) -> f64 {
    let crossings: Vec<f64> = (1..v.len())
        .filter(|&i| v[i - 1] < 0.0 && v[i] >= 0.0)
        .map(|i| t[i - 1] + (t[i] - t[i - 1]) * (-v[i - 1]) / (v[i] - v[i - 1]))
        .collect();
    assert!(crossings.len() >= 3, "not enough oscillations");
    (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64
}

#[test]
fn pendulum_frequency_with_the_crane_held_is_sqrt_g_over_l() {
    let (l, dt, steps) = (8.0, 1e-3, 40_000);
    let hold = ActuatedReference {
        position: Vector3::new(1.0, 2.0, l),
        ..Default::default()
    };
    let mut out = vec![State::at_rest([0.0; 5]); steps + 1];
    let mut forces = vec![Vector3::zeros(); steps + 1];
    integrate_prescribed_motion(
        &PAPER,
        dt,
        0.0,
        [1e-3, 0.0],
        [0.0, 0.0],
        &ReferenceSource::Sampled(Signal::Constant(hold)),
        &mut Disturbances::none(),
        &mut out,
        &mut forces,
    )
    .unwrap();
    let t: Vec<f64> = (0..=steps).map(|k| k as f64 * dt).collect();
    let delta: Vec<f64> = out.iter().map(|s| s.q[3]).collect();
    let expected = 2.0 * core::f64::consts::PI * (l / PAPER.gravity()).sqrt();
    let measured = period(&t, &delta);
    assert!(
        (measured / expected - 1.0).abs() < 1e-5,
        "{measured} vs {expected}"
    );
}

#[test]
fn pendulum_frequency_with_the_trolley_free_includes_the_trolley_mass() {
    // Free gantry and trolley, rope held by fl = -m_p g: omega^2 = g (m_t + m_p) / (m_t l).
    let (l, dt, steps) = (10.0, 1e-3, 30_000);
    let fl = -PAPER.payload_mass() * PAPER.gravity();
    // Small amplitude: the rope is not a constraint here, and its slow second-order stretching
    // (l'' ~ g delta^2 / 2) would otherwise shift the period.
    for (sway, axis) in [([1e-4, 0.0], 3), ([0.0, 1e-4], 4)] {
        let start = State::new([0.0, 0.0, l, sway[0], sway[1]], [0.0; 5]);
        let states = run(
            start,
            Vector3::new(0.0, 0.0, fl),
            dt,
            steps,
            &mut Disturbances::none(),
        );
        let t: Vec<f64> = (0..=steps).map(|k| k as f64 * dt).collect();
        let angle: Vec<f64> = states.iter().map(|s| s.q[axis]).collect();
        let omega2 = PAPER.gravity() * PAPER.total_mass() / (PAPER.trolley_mass() * l);
        let expected = 2.0 * core::f64::consts::PI / omega2.sqrt();
        let measured = period(&t, &angle);
        assert!(
            (measured / expected - 1.0).abs() < 1e-5,
            "axis {axis}: {measured} vs {expected}"
        );
    }
}

#[test]
fn mirror_symmetry_in_still_water() {
    // Reflecting y -> -y maps theta -> -theta (n_y = sin theta); reflecting x -> -x maps
    // delta -> -delta (n_x = -cos theta sin delta). Accelerations must mirror the same way.
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for _ in 0..50 {
        let q = [
            rng.uniform(-5.0, 5.0),
            rng.uniform(-5.0, 5.0),
            rng.uniform(2.0, 15.0),
            rng.uniform(-0.5, 0.5),
            rng.uniform(-0.5, 0.5),
        ];
        let qd = [
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-1.0, 1.0),
            rng.uniform(-0.3, 0.3),
            rng.uniform(-0.3, 0.3),
        ];
        let u = Vector3::new(
            rng.uniform(-1e4, 1e4),
            rng.uniform(-1e4, 1e4),
            rng.uniform(-3e5, -1e5),
        );
        let f = Vector3::new(
            rng.uniform(-1e3, 1e3),
            rng.uniform(-1e3, 1e3),
            rng.uniform(-1e3, 1e3),
        );
        let base = accelerations(&PAPER, &State::new(q, qd), &u, &ShipMotion::STILL, &f).unwrap();
        for (sign, force_sign) in [
            (
                Vector5::new(1.0, -1.0, 1.0, 1.0, -1.0),
                Vector3::new(1.0, -1.0, 1.0),
            ),
            (
                Vector5::new(-1.0, 1.0, 1.0, -1.0, 1.0),
                Vector3::new(-1.0, 1.0, 1.0),
            ),
        ] {
            let mirrored = State {
                q: Vector5::from(q).component_mul(&sign),
                qd: Vector5::from(qd).component_mul(&sign),
            };
            let a = accelerations(
                &PAPER,
                &mirrored,
                &u.component_mul(&force_sign),
                &ShipMotion::STILL,
                &f.component_mul(&force_sign),
            )
            .unwrap();
            let expected = base.component_mul(&sign);
            assert!(
                (a - expected).norm() < 1e-9 * (1.0 + base.norm()),
                "{a} vs {expected}"
            );
        }
    }
}

#[test]
fn mass_matrix_is_symmetric_positive_definite_on_random_states() {
    let mut rng = Rng(42);
    for _ in 0..1000 {
        let q = [
            rng.uniform(-20.0, 20.0),
            rng.uniform(-20.0, 20.0),
            rng.uniform(0.1, 40.0),
            rng.uniform(-3.0, 3.0),
            rng.uniform(-1.5, 1.5),
        ];
        let ship = ShipMotion {
            roll: rng.uniform(-0.5, 0.5),
            pitch: rng.uniform(-0.5, 0.5),
            ..ShipMotion::STILL
        };
        let params = CraneParams::new(
            rng.uniform(100.0, 1e5),
            rng.uniform(100.0, 1e5),
            rng.uniform(1.0, 50.0),
            9.81,
        )
        .unwrap();
        let m = EquationsOfMotion::new(&params, &State::at_rest(q), &ship)
            .unwrap()
            .mass();
        assert_eq!(m, m.transpose());
        let eigen = m.symmetric_eigenvalues();
        assert!(eigen.iter().all(|&e| e > 0.0), "eigenvalues {eigen} at q = {q:?}");
    }
}

#[test]
fn heave_acts_like_extra_gravity() {
    // A ship accelerating upwards at a: the load is as heavy as under g + a.
    let a = 1.7;
    let s = State::new([0.0, 0.0, 10.0, 0.2, -0.1], [0.0, 0.0, 0.1, 0.05, 0.02]);
    let u = Vector3::new(0.0, 0.0, -2e5);
    let heaving = ShipMotion {
        heave_acceleration: a,
        ..ShipMotion::STILL
    };
    let stronger = CraneParams::new(
        PAPER.trolley_mass(),
        PAPER.payload_mass(),
        PAPER.height(),
        PAPER.gravity() + a,
    )
    .unwrap();
    let lhs = accelerations(&PAPER, &s, &u, &heaving, &Vector3::zeros()).unwrap();
    let rhs = accelerations(&stronger, &s, &u, &ShipMotion::STILL, &Vector3::zeros()).unwrap();
    assert!((lhs - rhs).norm() < 1e-12 * rhs.norm());
}
