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
use offshore_crane_core::closed_loop::{
    run_closed_loop, run_closed_loop_into, ClosedLoopConfig, ControlTiming, Recorder, Sample,
};
use offshore_crane_core::control::{
    AdaptiveGainLaw, AdaptiveSlidingMode, SlidingModeGains, TrajectorySlidingMode,
};
use offshore_crane_core::metrics::{MetricsAccumulator, MetricsSpec};
use offshore_crane_core::open_loop::{integrate_forces, integrate_prescribed_motion, Disturbances};
use offshore_crane_core::signal::force::{ForcePart, PulseShape, WindGust};
use offshore_crane_core::signal::harmonic::{CursorState, Harmonic, HarmonicCursor, HarmonicSum, PhasorSlot};
use offshore_crane_core::signal::reference::ShapedQuintic;
use offshore_crane_core::signal::PayloadForce;
use offshore_crane_core::{
    model, ActuatedReference, CraneParams, ReferenceSource, ShipMotion, ShipSource, Signal, State,
};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    // Per thread, so that tests running in parallel do not count each other's allocations.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator unchanged; only counts calls.
#[allow(unsafe_code)]
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|n| n.set(n.get() + 1));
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
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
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
fn the_counter_counts() {
    let n = allocations_during(|| {
        std::hint::black_box(vec![1u8; 16]);
    });
    assert!(n >= 1, "a Vec allocation was not counted");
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
    let mut disturbances = Disturbances {
        ship: ShipSource::Sampled(Signal::HalfSteps(&ship)),
        payload_force: PayloadForce {
            sampled: Signal::Constant(Vector3::new(10.0, 0.0, 0.0)),
            parts: &mut [],
        },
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
        integrate_forces(&params, dt, 0.0, &start, &forces, &mut disturbances, &mut out).unwrap();
    });
    assert_eq!(n, 0, "integrate_forces allocated {n} times");

    let n = allocations_during(|| {
        integrate_prescribed_motion(
            &params,
            dt,
            0.0,
            [0.05, -0.03],
            [0.0, 0.0],
            &ReferenceSource::Sampled(Signal::HalfSteps(&reference)),
            &mut disturbances,
            &mut out,
            &mut required,
        )
        .unwrap();
    });
    assert_eq!(n, 0, "integrate_prescribed_motion allocated {n} times");

    let mut samples = vec![Sample::default(); steps + 1];
    let smc = TrajectorySlidingMode::new(SlidingModeGains::PAPER, params).unwrap();
    let asmc = AdaptiveSlidingMode::new(
        SlidingModeGains::PAPER.surface,
        AdaptiveGainLaw::PAPER,
        0.01,
        params,
    )
    .unwrap();
    for timing in [ControlTiming::Sampled { every: 2 }, ControlTiming::Continuous] {
        let config = ClosedLoopConfig {
            dt,
            t0: 0.0,
            timing,
            motion_reference_unit: true,
        };
        let reference = ReferenceSource::Sampled(Signal::HalfSteps(&reference));
        let n = allocations_during(|| {
            run_closed_loop(
                &params,
                &smc,
                &config,
                &start,
                &reference,
                &mut disturbances,
                &mut samples,
            )
            .unwrap();
            run_closed_loop(
                &params,
                &asmc,
                &config,
                &start,
                &reference,
                &mut disturbances,
                &mut samples,
            )
            .unwrap();
        });
        assert_eq!(n, 0, "the closed loop ({timing:?}) allocated {n} times");
    }

    let n = allocations_during(|| {
        let eom = model::EquationsOfMotion::new(&params, &start, &ship[3]).unwrap();
        let _ = eom.accelerations(&forces[0], &Vector3::zeros()).unwrap();
        let _ = eom.actuated();
        let _ = model::energy(&params, &start, &ship[3]).unwrap();
    });
    assert_eq!(n, 0, "a model evaluation allocated {n} times");
}

/// Records nothing but the metrics, as a metrics-only run from Python does.
struct MetricsOnly<'a>(MetricsAccumulator<'a>);

impl Recorder for MetricsOnly<'_> {
    fn record(&mut self, step: usize, time: f64, sample: &Sample) -> bool {
        self.0.add(step, time, sample).is_ok()
    }
}

/// 50 components from 0.4 rad/s, 0.05 rad/s apart, each with `weight`.
fn band(weight: [[f64; 2]; 3]) -> Vec<Harmonic<3>> {
    (0..50)
        .map(|j| Harmonic {
            omega: 0.4 + 0.05 * j as f64,
            weight,
        })
        .collect()
}

#[test]
fn generated_signals_and_streamed_metrics_allocate_nothing() {
    let params = CraneParams::PAPER;
    let (dt, steps) = (1e-3, 2000);
    let sea = band([[0.01, 0.002], [0.001, -0.0005], [0.0002, 0.0004]]);
    let gust: Vec<Harmonic<1>> = (0..30)
        .map(|j| Harmonic {
            omega: 0.1 + 0.3 * j as f64,
            weight: [[0.05, 0.01]],
        })
        .collect();
    let (mut sea_state, mut gust_state) = (CursorState::EMPTY, CursorState::EMPTY);
    let (mut sea_store, mut gust_store) = (
        vec![PhasorSlot::EMPTY; sea.len()],
        vec![PhasorSlot::EMPTY; gust.len()],
    );
    let series_times = [0.0, 1.0, 5.0];
    let series_forces = [Vector3::zeros(), Vector3::new(0.0, 100.0, 0.0), Vector3::zeros()];
    let shaped = ShapedQuintic::fig5(1.5, 0.6).unwrap();
    let reference = ReferenceSource::Shaped(shaped);
    let spec = MetricsSpec {
        target: [5.0, 10.0, 8.0],
        arrival_time: shaped.end_time(),
        move_start_time: 0.0,
        position_tolerance: 0.05,
        sway_tolerance: 0.01,
    };
    let smc = TrajectorySlidingMode::new(SlidingModeGains::PAPER, params).unwrap();
    let start = State::at_rest([0.0, 0.0, 10.0, 0.0, 0.0]);
    let config = ClosedLoopConfig {
        dt,
        t0: 0.0,
        timing: ControlTiming::Sampled { every: 1 },
        motion_reference_unit: true,
    };
    let sea_sum = HarmonicSum::new(&sea).unwrap();
    let gust_sum = HarmonicSum::new(&gust).unwrap();
    let mut parts = [
        ForcePart::Pulse {
            time: 0.5,
            duration: 0.2,
            force: Vector3::new(1000.0, 0.0, 0.0),
            shape: PulseShape::HalfSine,
        },
        ForcePart::Step {
            time: 1.0,
            force: Vector3::new(0.0, 50.0, 0.0),
        },
        ForcePart::Series {
            times: &series_times,
            forces: &series_forces,
        },
        ForcePart::Wind(WindGust {
            gust: HarmonicCursor::new(gust_sum, &mut gust_store, &mut gust_state).unwrap(),
            mean_speed: 8.0,
            drag_factor: 11.0,
            direction: [0.6, 0.8],
        }),
    ];
    let mut disturbances = Disturbances {
        ship: ShipSource::Waves(HarmonicCursor::new(sea_sum, &mut sea_store, &mut sea_state).unwrap()),
        payload_force: PayloadForce {
            sampled: Signal::Constant(Vector3::zeros()),
            parts: &mut parts,
        },
    };
    let mut recorder = MetricsOnly(MetricsAccumulator::new(spec, reference, 0.0, dt).unwrap());
    let n = allocations_during(|| {
        run_closed_loop_into(
            &params,
            &smc,
            &config,
            &start,
            steps,
            &reference,
            &mut disturbances,
            &mut recorder,
        )
        .unwrap();
    });
    assert_eq!(n, 0, "a generated, metrics-only run allocated {n} times");
    assert_eq!(recorder.0.samples(), steps + 1);
    assert!(recorder.0.finish(true).max_fx > 0.0);
}

/// Watches a landing at every step, as a run with a transfer does (and ends at touchdown).
struct Landing<'a> {
    watch: offshore_crane_core::touchdown::LandingWatch<'a>,
    ended: Option<usize>,
}

impl Recorder for Landing<'_> {
    fn record(&mut self, _: usize, _: f64, _: &Sample) -> bool {
        true
    }

    fn record_on(&mut self, step: usize, time: f64, sample: &Sample, ship: &ShipMotion) -> bool {
        let go_on = self.watch.observe(time, &sample.state, ship).unwrap();
        if !go_on {
            self.ended = Some(step);
        }
        go_on
    }
}

#[test]
fn watching_a_landing_allocates_nothing() {
    use offshore_crane_core::touchdown::{AfterTouchdown, DeckMotion, LandingWatch};
    let params = CraneParams::PAPER;
    let (dt, steps) = (1e-3, 3000);
    let deck = band([[0.001, 0.0], [0.0, 0.001], [0.02, -0.01]]);
    let mut store = vec![PhasorSlot::EMPTY; deck.len()];
    let mut state = CursorState::EMPTY;
    // The load paid out from 5 m at 2 m/s (a sampled reference), the deck 3 m below the
    // trolley's rail, a 1 m box: it touches down in the run.
    let reference: Vec<ActuatedReference> = (0..=2 * steps)
        .map(|i| ActuatedReference {
            position: Vector3::new(0.0, 0.0, 5.0 + 2.0 * (i as f64 * dt / 2.0)),
            velocity: Vector3::new(0.0, 0.0, 2.0),
            ..Default::default()
        })
        .collect();
    let smc = TrajectorySlidingMode::new(SlidingModeGains::PAPER, params).unwrap();
    let config = ClosedLoopConfig {
        dt,
        t0: 0.0,
        timing: ControlTiming::Sampled { every: 1 },
        motion_reference_unit: true,
    };
    let start = State::at_rest([0.0, 0.0, 5.0, 0.0, 0.0]);
    let cursor = HarmonicCursor::new(HarmonicSum::new(&deck).unwrap(), &mut store, &mut state).unwrap();
    let watch = LandingWatch::new(
        params,
        DeckMotion::Waves(cursor),
        [0.0, 0.0, params.height() - 8.0],
        1.0,
        AfterTouchdown::End,
    )
    .unwrap();
    let mut landing = Landing { watch, ended: None };
    let mut disturbances = Disturbances {
        ship: ShipSource::STILL,
        payload_force: PayloadForce::none(),
    };
    let n = allocations_during(|| {
        run_closed_loop_into(
            &params,
            &smc,
            &config,
            &start,
            steps,
            &ReferenceSource::Sampled(Signal::HalfSteps(&reference)),
            &mut disturbances,
            &mut landing,
        )
        .unwrap();
    });
    assert_eq!(n, 0, "watching a landing allocated {n} times");
    assert!(landing.ended.is_some(), "the box never touched down");
    assert!(landing.watch.touchdown().is_some());
}
