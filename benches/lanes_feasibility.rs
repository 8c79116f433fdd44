//! Issue 22's four-lane kernel: what four runs in the lanes of one AVX register gain over the
//! same four runs one after the other, on the plant's RK4 step.
//!
//! ```text
//! cargo run --release --example lanes_feasibility [steps]
//! ```
//!
//! Four runs of the plant in a tilted, turning ship's frame (the sea's general rail frame),
//! stepped three ways in interleaved rounds of one process: the core's `disturbance::advance`,
//! run after run; `disturbance::advance_lanes` on the portable `lanes::Lanes4` (`[f64; 4]`
//! arrays, left to the compiler's vectorizer: on the SSE2 baseline two lanes an instruction);
//! and `offshore_crane_simd::advance4`, `advance_lanes` on AVX lanes (`__m256d`, chosen at
//! run time). Each way's
//! final states are checked equal to the first's, bit for bit (`rust/core/tests/lanes.rs`
//! tests that on every kind of input).
//!
//! What this does not measure: the sea's interpolation, the laws and the recording over lanes,
//! and runs that leave their lane early (`lanes_closed_loop` runs whole closed loops;
//! benches/README.md, "Four runs a core").
#![allow(clippy::indexing_slicing)]

use nalgebra::Vector3;
use offshore_crane_core::disturbance::{advance, advance_lanes, PlantSteps, StageInputs};
use offshore_crane_core::lanes::{Lanes, Lanes4};
use offshore_crane_core::{CraneParams, ShipMotion, State};
use std::time::Instant;

/// The four runs' initial sways; their forces hold the payload near equilibrium, so that the
/// runs stay finite over millions of steps.
const SWAY: [f64; 4] = [0.0, 0.01, 0.02, 0.03];
const FORCE: [f64; 3] = [20.0, -10.0, -19_620.0];

/// A ship rolled, pitched and turning: every term of the rail frame non-zero.
fn sea(p: &CraneParams) -> StageInputs {
    let ship = ShipMotion {
        heave: 0.1,
        heave_rate: 0.05,
        heave_acceleration: 0.02,
        roll: 0.02,
        roll_rate: 0.01,
        roll_acceleration: 0.005,
        pitch: -0.01,
        pitch_rate: 0.004,
        pitch_acceleration: -0.002,
    };
    StageInputs::new(p, ship, Vector3::zeros())
}

fn initial() -> [State; 4] {
    SWAY.map(|sway| State::at_rest([0.0, 0.0, 10.0, sway, 0.02]))
}

/// The core's step, four runs one after the other.
#[inline(never)]
fn alone(steps: usize) -> Option<[State; 4]> {
    let p = CraneParams::PAPER;
    let (inputs, u) = (sea(&p), Vector3::from(FORCE));
    let mut runs = initial();
    for y in &mut runs {
        for _ in 0..steps {
            *y = advance(&p, 1e-3, y, &u, [&inputs; 3]).ok()?;
        }
    }
    Some(runs)
}

/// The four runs' next plant steps, of 1 ms, under the same forces in the same frame.
fn plant_steps<'a>(
    p: &'a CraneParams,
    runs: &'a [State; 4],
    u: &'a Vector3<f64>,
    inputs: &'a StageInputs,
) -> PlantSteps<'a> {
    PlantSteps {
        params: [p; 4],
        dt: 1e-3,
        states: runs.each_ref(),
        u: [u; 4],
        stages: [[inputs; 3]; 4],
    }
}

/// The four runs in lanes of `L`.
#[inline(always)]
fn in_lanes<L: Lanes>(steps: usize) -> Option<[State; 4]> {
    let p = CraneParams::PAPER;
    let (inputs, u) = (sea(&p), Vector3::from(FORCE));
    let mut runs = initial();
    for _ in 0..steps {
        let next = advance_lanes::<L>(&plant_steps(&p, &runs, &u, &inputs));
        for (y, n) in runs.iter_mut().zip(next) {
            *y = n.ok()?;
        }
    }
    Some(runs)
}

#[inline(never)]
fn portable(steps: usize) -> Option<[State; 4]> {
    in_lanes::<Lanes4>(steps)
}

/// The four runs in AVX lanes (`offshore_crane_simd::advance4`; `None` on a CPU without
/// AVX, where it takes the runs one by one).
#[inline(never)]
fn avx(steps: usize) -> Option<[State; 4]> {
    if !offshore_crane_simd::lanes_available() {
        return None;
    }
    let p = CraneParams::PAPER;
    let (inputs, u) = (sea(&p), Vector3::from(FORCE));
    let mut runs = initial();
    for _ in 0..steps {
        let next = offshore_crane_simd::advance4(&plant_steps(&p, &runs, &u, &inputs));
        for (y, n) in runs.iter_mut().zip(next) {
            *y = n.ok()?;
        }
    }
    Some(runs)
}

fn bits(runs: &[State; 4]) -> Vec<u64> {
    runs.iter()
        .flat_map(|s| [s.q_array(), s.qd_array()].concat())
        .map(f64::to_bits)
        .collect()
}

/// A way to take the four runs' steps: their final states, or `None` (no such CPU, a failure).
type Runs = fn(usize) -> Option<[State; 4]>;

/// Nanoseconds a step of one run, and the runs' final states.
fn timed(steps: usize, f: Runs) -> Option<(f64, [State; 4])> {
    let start = Instant::now();
    let out = f(steps)?;
    Some((start.elapsed().as_secs_f64() * 1e9 / (4 * steps) as f64, out))
}

fn main() {
    let steps: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(500_000);
    println!("{steps} RK4 steps of four runs, ns a step of one run (interleaved rounds):");
    for round in 1..=3 {
        let Some((t_alone, reference)) = timed(steps, alone) else {
            println!("  the runs failed");
            return;
        };
        let mut line = format!("  round {round}: advance, run after run {t_alone:.1}");
        let ways: [(&str, Runs); 2] = [("advance_lanes on Lanes4", portable), ("advance4 on AVX", avx)];
        for (name, way) in ways {
            match timed(steps, way) {
                Some((t, out)) => {
                    let same = if bits(&out) == bits(&reference) {
                        "equal"
                    } else {
                        "DIFFER"
                    };
                    line += &format!("; {name} {t:.1} ({:.2}x, bits {same})", t_alone / t);
                }
                None => line += &format!("; {name}: not on this CPU"),
            }
        }
        println!("{line}");
    }
}
