//! The distribution of the time of one firmware sample on this host: each law's
//! `CraneController::update` and the plant's RK4 step, timed one by one over 10^6 samples of a
//! 1 kHz loop (the Fig. 5 move, then holding; Sea State III-like ship motion measured by the
//! motion reference unit). Prints the median, the 99.9th percentile and the maximum, and the
//! median against the plant step's in the same process. A worst case on a time-shared host is
//! an upper bound of what a dedicated controller sees: preemption, page faults and frequency
//! changes land in the tail. Instruction counts, which repeat, are in `docs/firmware.md`.
//!
//! ```text
//! cargo bench --bench firmware_jitter
//! ```
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::print_stdout
)]

use nalgebra::Vector3;
use offshore_crane_core::control::{
    AdaptiveGainLaw, AdaptiveSlidingMode, ProportionalDerivative, ProportionalDerivativeGains,
    SlidingModeGains, TrajectorySlidingMode,
};
use offshore_crane_core::disturbance::{advance, StageInputs};
use offshore_crane_core::firmware::{CraneController, Law, SensorReading};
use offshore_crane_core::{CraneParams, State};
use std::hint::black_box;
use std::time::Instant;

const SAMPLES: usize = 1_000_000;
const DT: f64 = 1e-3;

#[path = "../rust/core/tests/common/mod.rs"]
mod common;
use common::{fig5_plan, rolling_ship as ship};

struct Timings {
    controller: Vec<u32>,
    plant: Vec<u32>,
}

fn run(law: Law) -> Timings {
    let plant = CraneParams::default();
    let plan = fig5_plan();
    let mut c = CraneController::new(law, plan, DT).unwrap();
    let mut y = State::at_rest([0.0, 0.0, 10.0, 0.0, 0.0]);
    let mut t = Timings {
        controller: Vec::with_capacity(SAMPLES),
        plant: Vec::with_capacity(SAMPLES),
    };
    for k in 0..SAMPLES {
        let time = k as f64 * DT;
        let [x, yy, l, d, th] = y.q_array();
        let [vx, vy, vl, vd, vt] = y.qd_array();
        let sensors = SensorReading {
            time,
            position: [x, yy, l],
            velocity: [vx, vy, vl],
            sway: [d, th],
            sway_rate: [vd, vt],
            ship: Some(ship(time)),
        };
        let start = Instant::now();
        let command = black_box(c.update(black_box(&sensors))).unwrap();
        t.controller.push(start.elapsed().as_nanos() as u32);
        let stages =
            [time, time + DT / 2.0, time + DT].map(|s| StageInputs::new(&plant, ship(s), Vector3::zeros()));
        let start = Instant::now();
        y = black_box(advance(
            &plant,
            DT,
            &y,
            &Vector3::from(command.force),
            [&stages[0], &stages[1], &stages[2]],
        ))
        .unwrap();
        t.plant.push(start.elapsed().as_nanos() as u32);
    }
    t
}

fn summary(name: &str, mut ns: Vec<u32>, baseline: Option<f64>) -> f64 {
    ns.sort_unstable();
    let at = |q: f64| ns[((ns.len() - 1) as f64 * q) as usize] as f64 / 1000.0;
    let median = at(0.5);
    let ratio = baseline.map_or(String::new(), |b| {
        format!("  ({:.2}x the plant step)", median / b)
    });
    println!(
        "{name:<28} median {median:6.3} us   99.9 % {:6.3} us   max {:8.3} us{ratio}",
        at(0.999),
        at(1.0)
    );
    median
}

fn main() {
    let model = CraneParams::default();
    let g = SlidingModeGains::PAPER;
    let laws = [
        ("TP-SMC", Law::Smc(TrajectorySlidingMode::new(g, model).unwrap())),
        (
            "ASMC",
            Law::Asmc(
                AdaptiveSlidingMode::new(g.surface, AdaptiveGainLaw::PAPER, g.boundary_layer, model).unwrap(),
            ),
        ),
        (
            "TP-PD",
            Law::Pd(ProportionalDerivative::new(ProportionalDerivativeGains::STABLE).unwrap()),
        ),
    ];
    println!("{SAMPLES} samples of a 1 kHz loop, each timed alone (Instant::now around the call):");
    let mut plant = None;
    for (name, law) in laws {
        let t = run(law);
        let base = plant.get_or_insert_with(|| summary("plant RK4 step (TP-SMC run)", t.plant.clone(), None));
        summary(&format!("{name} update"), t.controller, Some(*base));
    }
}
