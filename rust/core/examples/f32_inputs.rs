//! What single precision would cost: the f64 core in the firmware loop with every sensor
//! value rounded to f32 (as a controller with a single-precision sensor bus or FPU would see
//! it), against exact sensors, over 60 s of the Fig. 5 move on a rolling, pitching ship.
//! Prints the largest difference of the state and of the forces the two runs reach.
//!
//! ```text
//! cargo run --release -p offshore-crane-core --example f32_inputs
//! ```
#![allow(clippy::print_stdout, clippy::indexing_slicing)]

use nalgebra::Vector3;
use offshore_crane_core::control::{SlidingModeGains, TrajectorySlidingMode};
use offshore_crane_core::disturbance::{advance, StageInputs};
use offshore_crane_core::firmware::{CraneController, Law, SensorReading};
use offshore_crane_core::signal::reference::ShapedQuintic;
use offshore_crane_core::{CraneParams, Error, ShipMotion, State};

const DT: f64 = 1e-3;
const STEPS: usize = 60_000;

fn ship(t: f64) -> ShipMotion {
    let (w1, w2, w3) = (0.84, 0.52, 1.05);
    ShipMotion::from_array([
        0.2 * (w1 * t).sin(),
        0.2 * w1 * (w1 * t).cos(),
        -0.2 * w1 * w1 * (w1 * t).sin(),
        0.008 * (w2 * t).sin(),
        0.008 * w2 * (w2 * t).cos(),
        -0.008 * w2 * w2 * (w2 * t).sin(),
        0.012 * (w3 * t).cos(),
        -0.012 * w3 * (w3 * t).sin(),
        -0.012 * w3 * w3 * (w3 * t).cos(),
    ])
}

fn round(v: f64, single: bool) -> f64 {
    if single {
        v as f32 as f64
    } else {
        v
    }
}

/// A run's q and forces at every step.
type Run = (Vec<[f64; 5]>, Vec<[f64; 3]>);

fn run(single: bool) -> Result<Run, Error> {
    let plant = CraneParams::default();
    let plan = ShapedQuintic::fig5(15.0, 6.0)?;
    let law = Law::Smc(TrajectorySlidingMode::new(SlidingModeGains::PAPER, plant)?);
    let mut c = CraneController::new(law, plan, DT)?;
    let mut y = State::at_rest([0.0, 0.0, 10.0, 0.0, 0.0]);
    let (mut states, mut forces) = (Vec::with_capacity(STEPS), Vec::with_capacity(STEPS));
    for k in 0..STEPS {
        let time = k as f64 * DT;
        let q = y.q_array().map(|v| round(v, single));
        let qd = y.qd_array().map(|v| round(v, single));
        let measured = ShipMotion::from_array(ship(time).to_array().map(|v| round(v, single)));
        let sensors = SensorReading {
            time: round(time, single),
            position: [q[0], q[1], q[2]],
            velocity: [qd[0], qd[1], qd[2]],
            sway: [q[3], q[4]],
            sway_rate: [qd[3], qd[4]],
            ship: Some(measured),
        };
        let force = c.update(&sensors)?.force;
        let stages =
            [time, time + DT / 2.0, time + DT].map(|s| StageInputs::new(&plant, ship(s), Vector3::zeros()));
        y = advance(
            &plant,
            DT,
            &y,
            &Vector3::from(force),
            [&stages[0], &stages[1], &stages[2]],
        )?;
        states.push(y.q_array());
        forces.push(force);
    }
    Ok((states, forces))
}

fn main() -> Result<(), Error> {
    let (exact_q, exact_u) = run(false)?;
    let (single_q, single_u) = run(true)?;
    let mut dq = [0.0f64; 5];
    let mut du = [0.0f64; 3];
    for (a, b) in exact_q.iter().zip(&single_q) {
        for i in 0..5 {
            dq[i] = dq[i].max((a[i] - b[i]).abs());
        }
    }
    for (a, b) in exact_u.iter().zip(&single_u) {
        for i in 0..3 {
            du[i] = du[i].max((a[i] - b[i]).abs());
        }
    }
    let last = (exact_q[STEPS - 1], single_q[STEPS - 1]);
    println!("60 s of TP-SMC at 1 kHz, sensors rounded to f32 against exact:");
    println!(
        "  largest |difference| of x, y, l: {:.3e} m, {:.3e} m, {:.3e} m",
        dq[0], dq[1], dq[2]
    );
    println!("  of delta, theta: {:.3e} rad, {:.3e} rad", dq[3], dq[4]);
    println!(
        "  of fx, fy, fl: {:.3e} N, {:.3e} N, {:.3e} N",
        du[0], du[1], du[2]
    );
    println!(
        "  at 60 s: x differs by {:.3e} m, y by {:.3e} m",
        (last.0[0] - last.1[0]).abs(),
        (last.0[1] - last.1[1]).abs()
    );
    Ok(())
}
