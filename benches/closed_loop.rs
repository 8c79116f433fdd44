//! Criterion benchmarks of the closed loop: TP-SMC and ASMC with the plant's RK4, per step,
//! and the batch speed-up is measured from Python (`benches/compare.py`).
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::panic
)]

#[path = "../rust/core/tests/common/mod.rs"]
mod common;
use common::{bench_hardware as hardware_case, fig5_plan, BENCH_CASES};
use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use nalgebra::Vector3;
use offshore_crane_core::closed_loop::{
    run_closed_loop, run_closed_loop_with, ClosedLoopConfig, ControlTiming, Recorder, Sample,
};
use offshore_crane_core::control::{
    AdaptiveGainLaw, AdaptiveSlidingMode, Controller, ProportionalDerivative, ProportionalDerivativeGains,
    SlidingModeGains, TrajectorySlidingMode,
};
use offshore_crane_core::open_loop::Disturbances;
use offshore_crane_core::signal::harmonic::{CursorState, Harmonic, HarmonicCursor, HarmonicSum, PhasorSlot};
use offshore_crane_core::signal::PayloadForce;
use offshore_crane_core::{ActuatedReference, CraneParams, ShipMotion, Signal, State};
use offshore_crane_core::{ReferenceSource, ShipSource};
use std::hint::black_box;

const STEPS: usize = 10_000;
const DT: f64 = 1e-3;

fn reference() -> Vec<ActuatedReference> {
    (0..=2 * STEPS)
        .map(|i| {
            let s = (i as f64 * DT / 2.0 / 15.0).min(1.0);
            let p = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
            ActuatedReference {
                position: Vector3::new(5.0 * p, 10.0 * p, 10.0 - 2.0 * p),
                ..Default::default()
            }
        })
        .collect()
}

fn ship() -> Vec<ShipMotion> {
    (0..=2 * STEPS)
        .map(|i| {
            let t = i as f64 * DT / 2.0;
            ShipMotion {
                heave: 0.4 * (0.8 * t).sin(),
                heave_rate: 0.32 * (0.8 * t).cos(),
                heave_acceleration: -0.256 * (0.8 * t).sin(),
                roll: 0.04 * (0.6 * t).sin(),
                roll_rate: 0.024 * (0.6 * t).cos(),
                roll_acceleration: -0.0144 * (0.6 * t).sin(),
                pitch: 0.02 * (0.7 * t).cos(),
                pitch_rate: -0.014 * (0.7 * t).sin(),
                pitch_acceleration: -0.0098 * (0.7 * t).cos(),
            }
        })
        .collect()
}

fn bench_law<C: Controller>(c: &mut Criterion, name: &str, law: &C, timing: ControlTiming) {
    let reference = reference();
    let ship = ship();
    let mut disturbances = Disturbances {
        ship: ShipSource::Sampled(Signal::HalfSteps(&ship)),
        payload_force: PayloadForce::none(),
    };
    let config = ClosedLoopConfig {
        dt: DT,
        t0: 0.0,
        timing,
        motion_reference_unit: true,
    };
    let start = State::at_rest([0.0, 0.0, 10.0, 0.0, 0.0]);
    let mut out = vec![Sample::default(); STEPS + 1];
    let mut group = c.benchmark_group("closed loop step");
    group.throughput(Throughput::Elements(STEPS as u64));
    group.sample_size(30);
    group.bench_function(name, |b| {
        b.iter(|| {
            run_closed_loop(
                &CraneParams::PAPER,
                law,
                &config,
                black_box(&start),
                &ReferenceSource::Sampled(Signal::HalfSteps(&reference)),
                &mut disturbances,
                &mut out,
            )
            .unwrap();
            black_box(out.last().copied())
        })
    });
    group.finish();
}

/// 200 wave components between 0.42 and 4.2 rad/s (Sea State III's JONSWAP range, 0.5 to 5
/// times the peak frequency), with amplitudes falling off like a spectrum's tail.
fn sea_components() -> Vec<Harmonic<3>> {
    (0..200)
        .map(|j| {
            let x = j as f64;
            let omega = 0.42 + (4.2 - 0.42) * (x + 0.5) / 200.0;
            let a = 0.05 / (1.0 + (omega - 0.84).powi(2) * 4.0);
            let (s, c) = (2.3 * x).sin_cos();
            Harmonic {
                omega,
                weight: [
                    [a * c, a * s],
                    [0.01 * a * s, -0.01 * a * c],
                    [0.005 * a * c, 0.005 * a * s],
                ],
            }
        })
        .collect()
}

/// The run a Python user makes of Fig. 5: the shaped quintic and the sea generated in the loop,
/// against the same run in still water; the ratio is the cost of the generated sea.
/// The Fig. 5 run both groups below time: TP-SMC along the shaped move, sampled every step.
struct Fig5 {
    p: CraneParams,
    smc: TrajectorySlidingMode,
    reference: ReferenceSource<'static>,
    config: ClosedLoopConfig,
    start: State,
}

impl Fig5 {
    fn new() -> Fig5 {
        let p = CraneParams::PAPER;
        Fig5 {
            p,
            smc: TrajectorySlidingMode::new(SlidingModeGains::PAPER, p).unwrap(),
            reference: ReferenceSource::Shaped(fig5_plan()),
            config: ClosedLoopConfig {
                dt: DT,
                t0: 0.0,
                timing: ControlTiming::Sampled { every: 1 },
                motion_reference_unit: true,
            },
            start: State::at_rest([0.0, 0.0, 10.0, 0.0, 0.0]),
        }
    }
}

fn bench_generated(c: &mut Criterion) {
    let Fig5 {
        p,
        smc,
        reference,
        config,
        start,
    } = Fig5::new();
    let mut out = vec![Sample::default(); STEPS + 1];
    let components = sea_components();
    let mut store = vec![PhasorSlot::EMPTY; components.len()];
    let mut state = CursorState::EMPTY;
    let mut group = c.benchmark_group("generated signals");
    group.throughput(Throughput::Elements(STEPS as u64));
    group.sample_size(30);
    group.bench_function("TP-SMC + RK4, shaped reference, still water", |b| {
        b.iter(|| {
            let mut d = Disturbances::none();
            run_closed_loop(&p, &smc, &config, black_box(&start), &reference, &mut d, &mut out).unwrap();
            black_box(out.last().copied())
        })
    });
    group.bench_function("TP-SMC + RK4, shaped reference, 200-component sea", |b| {
        b.iter(|| {
            let sum = HarmonicSum::new(&components).unwrap();
            let mut d = Disturbances {
                ship: ShipSource::Waves(HarmonicCursor::new(sum, &mut store, &mut state).unwrap()),
                payload_force: PayloadForce::none(),
            };
            run_closed_loop(&p, &smc, &config, black_box(&start), &reference, &mut d, &mut out).unwrap();
            black_box(out.last().copied())
        })
    });
    group.finish();
}

/// The cost of each hardware addition against the ideal loop (TP-SMC, the shaped reference,
/// still water), one addition at a time, and all of them; with none the loop is the ideal one.
fn bench_hardware(c: &mut Criterion) {
    let Fig5 {
        p,
        smc,
        reference,
        config,
        start,
    } = Fig5::new();
    let mut group = c.benchmark_group("hardware");
    group.throughput(Throughput::Elements(STEPS as u64));
    group.sample_size(30);
    for (key, name) in BENCH_CASES {
        let hw = hardware_case(key);
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut out = Keep(None);
                let mut d = Disturbances::none();
                run_closed_loop_with(
                    &p,
                    &smc,
                    &config,
                    &hw,
                    black_box(&start),
                    STEPS,
                    &reference,
                    &mut d,
                    &mut out,
                )
                .unwrap();
                black_box(out.0)
            })
        });
    }
    group.finish();
}

/// Keeps the last sample (the runs above are timed, not recorded).
struct Keep(Option<Sample>);

impl Recorder for Keep {
    fn record(&mut self, _: usize, _: f64, s: &Sample) -> bool {
        self.0 = Some(*s);
        true
    }
}

fn benches(c: &mut Criterion) {
    bench_hardware(c);
    bench_generated(c);
    let p = CraneParams::PAPER;
    let smc = TrajectorySlidingMode::new(SlidingModeGains::PAPER, p).unwrap();
    let asmc =
        AdaptiveSlidingMode::new(SlidingModeGains::PAPER.surface, AdaptiveGainLaw::PAPER, 0.01, p).unwrap();
    let pd = ProportionalDerivative::new(ProportionalDerivativeGains::STABLE).unwrap();
    let sampled = ControlTiming::Sampled { every: 1 };
    bench_law(c, "TP-SMC + RK4, sampled every step", &smc, sampled);
    bench_law(c, "TP-SMC + RK4, continuous", &smc, ControlTiming::Continuous);
    bench_law(c, "ASMC + RK4, sampled every step", &asmc, sampled);
    bench_law(c, "TP-PD + RK4, sampled every step", &pd, sampled);
}

criterion_group!(closed_loop, benches);
criterion_main!(closed_loop);
