//! Criterion benchmarks of the core: one model evaluation, one RK4 step, and 60 s of
//! simulated time at 1 kHz on a moving ship. Run with `cargo bench --bench model`.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::panic
)]

#[path = "floor.rs"]
mod floor;
#[path = "rk4_step.rs"]
mod rk4_step;

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;
use offshore_crane_core::model::EquationsOfMotion;
use offshore_crane_core::open_loop::{integrate_forces, Disturbances};
use offshore_crane_core::signal::PayloadForce;
use offshore_crane_core::{CraneParams, ShipMotion, ShipSource, Signal, State};
use rk4_step::{ship_at, MovingShipStep};
use std::hint::black_box;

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

    // One step as the integrators take it (`benches/rk4_step.rs`).
    let step = MovingShipStep::new();
    c.bench_function("rk4 step", |b| b.iter(|| black_box(step.step().unwrap())));

    // The CPU's floor for scalar adds and multiplies (`benches/floor.rs`): 1000 rounds of 14.
    #[cfg(target_arch = "x86_64")]
    c.bench_function("floor: 14000 scalar adds and multiplies", |b| {
        b.iter(|| {
            black_box(floor::mixed_add_mul(
                1000,
                black_box(1.0),
                black_box(1.000_000_1),
                black_box(1e-9),
            ))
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
