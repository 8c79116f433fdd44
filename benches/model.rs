//! Criterion benchmarks of the core: one model evaluation, one RK4 step, and 60 s of
//! simulated time at 1 kHz on a moving ship. Run with `cargo bench --bench model`.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::panic
)]

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;
use offshore_crane_core::integrate::rk4_step;
use offshore_crane_core::kinematics::RailFrame;
use offshore_crane_core::model::EquationsOfMotion;
use offshore_crane_core::open_loop::{integrate_forces, Disturbances};
use offshore_crane_core::ship::ShipKinematics;
use offshore_crane_core::signal::PayloadForce;
use offshore_crane_core::{CraneParams, ShipMotion, ShipSource, Signal, State};
use std::hint::black_box;

fn ship_at(t: f64) -> ShipMotion {
    let (w_h, w_r, w_p) = (0.9, 0.6, 0.75);
    ShipMotion {
        heave: 0.5 * (w_h * t).sin(),
        heave_rate: 0.5 * w_h * (w_h * t).cos(),
        heave_acceleration: -0.5 * w_h * w_h * (w_h * t).sin(),
        roll: 0.05 * (w_r * t).sin(),
        roll_rate: 0.05 * w_r * (w_r * t).cos(),
        roll_acceleration: -0.05 * w_r * w_r * (w_r * t).sin(),
        pitch: 0.03 * (w_p * t).cos(),
        pitch_rate: -0.03 * w_p * (w_p * t).sin(),
        pitch_acceleration: -0.03 * w_p * w_p * (w_p * t).cos(),
    }
}

fn benches(c: &mut Criterion) {
    let params = CraneParams::PAPER;
    let state = State::new([1.0, 2.0, 9.0, 0.05, -0.03], [0.2, 0.1, -0.1, 0.01, 0.02]);
    let u = Vector3::new(1e3, -2e3, -1.97e5);
    let force = Vector3::new(50.0, 0.0, 0.0);
    let ship = ship_at(1.3);

    c.bench_function("model evaluation (M, h, solve)", |b| {
        b.iter(|| {
            let eom =
                EquationsOfMotion::new(black_box(&params), black_box(&state), black_box(&ship)).unwrap();
            black_box(eom.accelerations(black_box(&u), black_box(&force)).unwrap())
        })
    });

    // One step as the integrators take it: the ship's motion at the step's start, midpoint
    // and end turned into rail frames (the start is the previous step's end, so two new ones
    // per step), then four stage evaluations.
    let samples = [ship_at(1.3), ship_at(1.3005), ship_at(1.301)];
    c.bench_function("rk4 step", |b| {
        let start = RailFrame::new(&params, &ShipKinematics::new(&samples[0]));
        b.iter(|| {
            let mid = RailFrame::new(&params, &ShipKinematics::new(black_box(&samples[1])));
            let end = RailFrame::new(&params, &ShipKinematics::new(black_box(&samples[2])));
            let next = rk4_step(1e-3, black_box(&state), |stage, v| {
                let rail = match stage {
                    0 => &start,
                    1 => &mid,
                    _ => &end,
                };
                let qdd = EquationsOfMotion::on_rail(&params, v, rail)?.accelerations(&u, &force)?;
                Ok(State { q: v.qd, qd: qdd })
            });
            black_box(next.unwrap())
        })
    });

    let steps = 60_000;
    let dt = 1e-3;
    let ship_samples: Vec<ShipMotion> = (0..=2 * steps).map(|i| ship_at(i as f64 * dt / 2.0)).collect();
    let forces = vec![u; steps];
    let mut out = vec![state; steps + 1];
    let mut disturbances = Disturbances {
        ship: ShipSource::Sampled(Signal::HalfSteps(&ship_samples)),
        payload_force: PayloadForce {
            sampled: Signal::Constant(force),
            parts: &mut [],
        },
    };
    let mut group = c.benchmark_group("integration");
    group.sample_size(20);
    group.bench_function("60 s at 1 kHz, moving ship", |b| {
        b.iter(|| {
            integrate_forces(
                &params,
                dt,
                0.0,
                black_box(&state),
                &forces,
                &mut disturbances,
                &mut out,
            )
            .unwrap();
            black_box(out.last().copied())
        })
    });
    group.finish();
}

criterion_group!(model, benches);
criterion_main!(model);
