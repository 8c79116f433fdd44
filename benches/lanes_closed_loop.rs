//! Issue 22's four-lane kernel on whole runs: a batch of 64 sampled TP-SMC closed loops, each
//! in its own sea, run one by one (the scalar kernel) against four at a time in AVX lanes.
//!
//! ```text
//! cargo run --release --example lanes_closed_loop [runs] [seconds]
//! ```
//!
//! The scalar side is what `simulate_batch` runs for a run alone: `run_closed_loop_with` on the
//! concrete law (`Law::visit`, so its loop is compiled for TP-SMC). The lanes side is what it
//! runs for runs it groups: `offshore_crane_simd::run_closed_loops` on the `Law` enum, a lane
//! taking the next run when its run ends. Both on one thread, interleaved rounds in one process,
//! and every run's samples compared to the bit (as a checksum of their bits).
//!
//! The runs: the paper's crane and TP-SMC preset at 1 kHz along the Fig. 5 move, each in a sea
//! of 200 components of its own (frequencies over 0.42-4.2 rad/s, weights of a few centimetres
//! and milliradians: the lane checks' kind of sea, not a vessel's RAOs; the node spacing, set by
//! the highest frequency, is that of a Sea State III sea). The recorder folds every sample into
//! a checksum (the campaign's metrics cost some 250 instructions a step more on both sides).
#![allow(clippy::indexing_slicing)]

use offshore_crane_core::closed_loop::{run_closed_loop_with, ClosedLoopConfig, ControlTiming, LaneRun};
use offshore_crane_core::control::{Controller, Law, LawKind, LawVisitor};
use offshore_crane_core::hardware::Hardware;
use offshore_crane_core::open_loop::Disturbances;
use offshore_crane_core::record::{Recorder, RunStatus, Sample};
use offshore_crane_core::signal::harmonic::{CursorState, Harmonic, HarmonicCursor, HarmonicSum, PhasorSlot};
use offshore_crane_core::signal::reference::ShapedQuintic;
use offshore_crane_core::signal::PayloadForce;
use offshore_crane_core::{CraneParams, Error, ReferenceSource, ShipSource, State};
use std::time::Instant;

/// A checksum of every sample's bits (order-sensitive).
#[derive(Default)]
struct Checksum(u64);

impl Recorder for Checksum {
    fn record(&mut self, step: usize, time: f64, s: &Sample) -> bool {
        let mut h = self.0 ^ (step as u64) ^ time.to_bits();
        for v in s.state.q.iter().chain(s.state.qd.iter()).chain(s.applied.iter()) {
            h = (h ^ v.to_bits()).wrapping_mul(0x100_0000_01b3);
        }
        self.0 = h;
        true
    }
}

/// A deterministic stream in [-1, 1) (a linear congruential generator: the seas' numbers).
struct Stream(u64);

impl Stream {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// Run `i`'s sea: 200 components.
fn sea(i: u64) -> Vec<Harmonic<3>> {
    let mut r = Stream(i + 1);
    (0..200)
        .map(|j| Harmonic {
            omega: 0.42 + 3.78 * (j as f64 + 0.5 + 0.4 * r.next()) / 200.0,
            weight: [
                [0.01 * r.next(), 0.01 * r.next()],
                [0.001 * r.next(), 0.001 * r.next()],
                [0.0005 * r.next(), 0.0005 * r.next()],
            ],
        })
        .collect()
}

/// What every run shares.
struct Batch {
    plant: CraneParams,
    law: Law,
    config: ClosedLoopConfig,
    hardware: Hardware,
    initial: State,
    steps: usize,
    reference: ReferenceSource<'static>,
    seas: Vec<Vec<Harmonic<3>>>,
}

impl Batch {
    fn new(runs: usize, seconds: f64) -> Result<Batch, String> {
        let plant = CraneParams::PAPER;
        Ok(Batch {
            plant,
            law: Law::preset(LawKind::TpSmc, "paper", plant)
                .ok_or("TP-SMC has no preset \"paper\"")?
                .map_err(|e| format!("{e:?}"))?,
            config: ClosedLoopConfig {
                dt: 1e-3,
                t0: 0.0,
                timing: ControlTiming::Sampled { every: 1 },
                motion_reference_unit: true,
            },
            hardware: Hardware::IDEAL,
            initial: State::new([0.0, 0.0, 10.0, 0.0, 0.0], [0.0; 5]),
            steps: (seconds * 1000.0).round() as usize,
            reference: ReferenceSource::Shaped(ShapedQuintic::fig5(0.5, 0.3).map_err(|e| format!("{e:?}"))?),
            seas: (0..runs as u64).map(sea).collect(),
        })
    }

    /// Each run's sea cursor storage.
    fn storage(&self) -> Vec<(Vec<PhasorSlot>, CursorState<3>)> {
        self.seas
            .iter()
            .map(|s| (vec![PhasorSlot::EMPTY; s.len()], CursorState::EMPTY))
            .collect()
    }

    /// The runs' disturbances on `stores`.
    fn disturbances<'a>(
        &'a self,
        stores: &'a mut [(Vec<PhasorSlot>, CursorState<3>)],
    ) -> Result<Vec<Disturbances<'a>>, String> {
        self.seas
            .iter()
            .zip(stores.iter_mut())
            .map(|(s, (slots, state))| {
                let cursor = HarmonicSum::new(s).and_then(|sum| HarmonicCursor::new(sum, slots, state));
                Ok(Disturbances {
                    ship: ShipSource::Waves(cursor.map_err(|e| format!("{e:?}"))?),
                    payload_force: PayloadForce::none(),
                })
            })
            .collect()
    }
}

/// One run alone on the concrete law (`Law::visit`), as `simulate_batch` runs a single run.
struct Alone<'a, 'd> {
    batch: &'a Batch,
    disturbances: &'a mut Disturbances<'d>,
    recorder: &'a mut Checksum,
}

impl LawVisitor for Alone<'_, '_> {
    type Output = Result<RunStatus, Error>;
    fn visit<C: Controller>(self, law: &C) -> Self::Output {
        let b = self.batch;
        run_closed_loop_with(
            &b.plant,
            law,
            &b.config,
            &b.hardware,
            &b.initial,
            b.steps,
            &b.reference,
            self.disturbances,
            self.recorder,
        )
    }
}

/// Every run one by one: their checksums.
#[inline(never)]
fn one_by_one(b: &Batch) -> Result<Vec<u64>, String> {
    let mut stores = b.storage();
    let mut d = b.disturbances(&mut stores)?;
    d.iter_mut()
        .enumerate()
        .map(|(i, d)| {
            let mut recorder = Checksum::default();
            match b.law.visit(Alone {
                batch: b,
                disturbances: d,
                recorder: &mut recorder,
            }) {
                Ok(RunStatus::Completed) => Ok(recorder.0),
                other => Err(format!("run {i} alone: {other:?}")),
            }
        })
        .collect()
}

/// The runs four at a time in AVX lanes (one by one on a CPU without AVX): their checksums.
#[inline(never)]
fn in_lanes(b: &Batch) -> Result<Vec<u64>, String> {
    let mut stores = b.storage();
    let mut d = b.disturbances(&mut stores)?;
    let mut recorders: Vec<Checksum> = d.iter().map(|_| Checksum::default()).collect();
    let runs: Vec<LaneRun<'_, '_, '_, Law, Checksum>> = d
        .iter_mut()
        .zip(recorders.iter_mut())
        .map(|(d, recorder)| LaneRun {
            plant: &b.plant,
            controller: &b.law,
            config: &b.config,
            hardware: &b.hardware,
            initial: &b.initial,
            steps: b.steps,
            reference: &b.reference,
            disturbances: d,
            recorder,
        })
        .collect();
    let mut failed = None;
    offshore_crane_simd::run_closed_loops(runs, |i, status| {
        if status != Ok(RunStatus::Completed) {
            failed.get_or_insert(format!("run {i} in lanes: {status:?}"));
        }
    });
    match failed {
        Some(e) => Err(e),
        None => Ok(recorders.iter().map(|r| r.0).collect()),
    }
}

/// A way to run the batch: every run's checksum.
type Way = fn(&Batch) -> Result<Vec<u64>, String>;

/// Seconds a call took, and what it returned.
fn timed(b: &Batch, f: Way) -> Result<(f64, Vec<u64>), String> {
    let start = Instant::now();
    let out = f(b)?;
    Ok((start.elapsed().as_secs_f64(), out))
}

fn main() {
    let mut args = std::env::args().skip(1);
    let runs: usize = args.next().and_then(|s| s.parse().ok()).unwrap_or(64);
    let seconds: f64 = args.next().and_then(|s| s.parse().ok()).unwrap_or(40.0);
    if let Err(e) = measure(runs, seconds) {
        println!("  failed: {e}");
    }
}

fn measure(runs: usize, seconds: f64) -> Result<(), String> {
    let b = Batch::new(runs, seconds)?;
    let lanes = if offshore_crane_simd::lanes_available() {
        "AVX lanes"
    } else {
        "no AVX here: one by one"
    };
    println!("{runs} runs of {seconds} s of sampled TP-SMC at 1 kHz, each in its own sea, one thread:");
    for round in 1..=3 {
        let (t_alone, alone) = timed(&b, one_by_one)?;
        let (t_lanes, lanes_out) = timed(&b, in_lanes)?;
        let same = if alone == lanes_out { "equal" } else { "DIFFER" };
        println!(
            "  round {round}: one by one {t_alone:.2} s, four at a time ({lanes}) {t_lanes:.2} s: {:.2}x, every run's samples {same}",
            t_alone / t_lanes
        );
    }
    Ok(())
}
