//! The core allocates nothing while it steps: a counting global allocator proves it.
//!
//! Everything the test itself needs (buffers, signals) is allocated before counting starts.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::panic
)]

use nalgebra::Vector3;
use offshore_crane_core::open_loop::{integrate_forces, integrate_prescribed_motion, Disturbances};
use offshore_crane_core::{model, ActuatedReference, CraneParams, ShipMotion, Signal, State};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator unchanged; only counts calls.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_during(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    f();
    ALLOCATIONS.load(Ordering::SeqCst) - before
}

fn ship_samples(n: usize, dt: f64) -> Vec<ShipMotion> {
    (0..2 * n + 1)
        .map(|i| {
            let t = i as f64 * dt / 2.0;
            ShipMotion {
                heave: 0.3 * (0.6 * t).sin(),
                heave_rate: 0.18 * (0.6 * t).cos(),
                heave_acceleration: -0.108 * (0.6 * t).sin(),
                roll: 0.03 * (0.5 * t).sin(),
                roll_rate: 0.015 * (0.5 * t).cos(),
                roll_acceleration: -0.0075 * (0.5 * t).sin(),
                ..ShipMotion::STILL
            }
        })
        .collect()
}

#[test]
fn stepping_allocates_nothing() {
    let params = CraneParams::PAPER;
    let dt = 1e-3;
    let steps = 500;
    let start = State::new([0.0, 0.0, 10.0, 0.05, -0.03], [0.0; 5]);
    let ship = ship_samples(steps, dt);
    let forces = vec![Vector3::new(100.0, -50.0, -params.payload_mass() * params.gravity()); steps];
    let mut out = vec![start; steps + 1];
    let disturbances = Disturbances {
        ship: Signal::HalfSteps(&ship),
        payload_force: Signal::Constant(Vector3::new(10.0, 0.0, 0.0)),
    };
    let reference = vec![
        ActuatedReference {
            position: Vector3::new(0.0, 0.0, 10.0),
            ..Default::default()
        };
        2 * steps + 1
    ];
    let mut required = vec![Vector3::zeros(); steps + 1];

    let n = allocations_during(|| {
        integrate_forces(&params, dt, 0.0, &start, &forces, &disturbances, &mut out).unwrap();
    });
    assert_eq!(n, 0, "integrate_forces allocated {n} times");

    let n = allocations_during(|| {
        integrate_prescribed_motion(
            &params,
            dt,
            0.0,
            [0.05, -0.03],
            [0.0, 0.0],
            &Signal::HalfSteps(&reference),
            &disturbances,
            &mut out,
            &mut required,
        )
        .unwrap();
    });
    assert_eq!(n, 0, "integrate_prescribed_motion allocated {n} times");

    let n = allocations_during(|| {
        let eom = model::EquationsOfMotion::new(&params, &start, &ship[3]).unwrap();
        let _ = eom.accelerations(&forces[0], &Vector3::zeros()).unwrap();
        let _ = eom.actuated();
        let _ = model::energy(&params, &start, &ship[3]).unwrap();
    });
    assert_eq!(n, 0, "a model evaluation allocated {n} times");
}
