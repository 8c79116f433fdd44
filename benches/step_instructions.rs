//! Instructions per closed-loop step, for callgrind (repeatable where times are not):
//!
//! ```text
//! cargo build --release --example step_instructions
//! valgrind --tool=callgrind --callgrind-out-file=/dev/null target/release/examples/step_instructions smc sampled 20000
//! ```
//!
//! Run it at two step counts and divide the difference of the totals by the difference of
//! the counts: setup and process start cancel out. A fifth argument picks hardware (`sensors`,
//! `delays`, `drives`, `inertia`, `friction`, `all`; the fourth is `sea` or `still`), a sixth
//! the step in ms (1 by default; `benches/compare.py`'s coarse steps are 16.67 and 12.5). With
//! `landing` as the law's name (and `smc` understood), TP-SMC's run also watches a landing on a
//! second vessel's deck moved by 200 components of its own (`touchdown::LandingWatch`, the deck
//! far below so that the watch runs every step). Its own function: the other runs' loops stay as
//! they were compiled before it (their counts move by tens of instructions with the caller's
//! shape).
//! `benches/README.md` has the numbers.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::indexing_slicing
)]

#[path = "../rust/core/tests/common/mod.rs"]
mod common;
use common::{bench_hardware as hardware, fig5_plan};
use offshore_crane_core::closed_loop::{
    run_closed_loop_with, ClosedLoopConfig, ControlTiming, Recorder, Sample,
};
use offshore_crane_core::control::{
    AdaptiveGainLaw, AdaptiveSlidingMode, Controller, ProportionalDerivative, ProportionalDerivativeGains,
    SlidingModeGains, TrajectorySlidingMode,
};
use offshore_crane_core::open_loop::Disturbances;
use offshore_crane_core::signal::harmonic::{CursorState, Harmonic, HarmonicCursor, HarmonicSum, PhasorSlot};
use offshore_crane_core::signal::PayloadForce;
use offshore_crane_core::touchdown::{AfterTouchdown, DeckMotion, LandingWatch};
use offshore_crane_core::{CraneParams, ReferenceSource, ShipMotion, ShipSource, State};

/// 200 components over the band of a Sea State III encounter spectrum, each with `weight`.
fn band(weight: [[f64; 2]; 3]) -> Vec<Harmonic<3>> {
    (0..200)
        .map(|j| Harmonic {
            omega: 0.42 + 3.78 * (j as f64 + 0.5) / 200.0,
            weight,
        })
        .collect()
}

/// The bench's sea: its ship motion's weights.
const SEA: [[f64; 2]; 3] = [[0.01, 0.003], [0.0005, 0.0001], [0.0002, -0.0003]];

/// The ship's motion: the sea's components on `store` and `state`, or still water.
fn ship_source<'a>(
    sea: bool,
    components: &'a [Harmonic<3>],
    store: &'a mut [PhasorSlot],
    state: &'a mut CursorState<3>,
) -> ShipSource<'a> {
    if sea {
        ShipSource::Waves(HarmonicCursor::new(HarmonicSum::new(components).unwrap(), store, state).unwrap())
    } else {
        ShipSource::STILL
    }
}

/// The loop's settings: the step, the timing, a motion reference unit.
fn config(timing: ControlTiming, dt: f64) -> ClosedLoopConfig {
    ClosedLoopConfig {
        dt,
        t0: 0.0,
        timing,
        motion_reference_unit: true,
    }
}

fn run<C: Controller>(law: &C, timing: ControlTiming, steps: usize, sea: bool, hw: &str, dt: f64) {
    let reference = ReferenceSource::Shaped(fig5_plan());
    let components = band(SEA);
    let mut store = vec![PhasorSlot::EMPTY; components.len()];
    let mut state = CursorState::EMPTY;
    let mut d = Disturbances {
        ship: ship_source(sea, &components, &mut store, &mut state),
        payload_force: PayloadForce::none(),
    };
    let config = config(timing, dt);
    let start = State::at_rest([0.0, 0.0, 10.0, 0.0, 0.0]);
    let mut last = Last(None);
    run_closed_loop_with(
        &CraneParams::PAPER,
        law,
        &config,
        &hardware(hw),
        &start,
        steps,
        &reference,
        &mut d,
        &mut last,
    )
    .unwrap();
    std::hint::black_box(last.0);
}

/// TP-SMC's run of [`run`] with a landing watched at every step.
fn run_landing(timing: ControlTiming, steps: usize, sea: bool, hw: &str, dt: f64) {
    let law = TrajectorySlidingMode::new(SlidingModeGains::PAPER, CraneParams::PAPER).unwrap();
    let reference = ReferenceSource::Shaped(fig5_plan());
    let components = band(SEA);
    // The deck: the same band of frequencies, other weights.
    let deck = band([[0.002, 0.001], [0.001, -0.002], [0.012, 0.004]]);
    let mut store = vec![PhasorSlot::EMPTY; components.len()];
    let mut state = CursorState::EMPTY;
    let mut deck_store = vec![PhasorSlot::EMPTY; deck.len()];
    let mut deck_state = CursorState::EMPTY;
    let mut d = Disturbances {
        ship: ship_source(sea, &components, &mut store, &mut state),
        payload_force: PayloadForce::none(),
    };
    let config = config(timing, dt);
    let cursor =
        HarmonicCursor::new(HarmonicSum::new(&deck).unwrap(), &mut deck_store, &mut deck_state).unwrap();
    let watch = LandingWatch::new(
        CraneParams::PAPER,
        DeckMotion::Waves(cursor),
        [0.0, 0.0, -100.0],
        2.591,
        AfterTouchdown::End,
    )
    .unwrap();
    let mut watching = Watching {
        last: Last(None),
        watch,
    };
    run_closed_loop_with(
        &CraneParams::PAPER,
        &law,
        &config,
        &hardware(hw),
        &State::at_rest([0.0, 0.0, 10.0, 0.0, 0.0]),
        steps,
        &reference,
        &mut d,
        &mut watching,
    )
    .unwrap();
    std::hint::black_box(watching.last.0);
}

/// The last sample, with a landing watched at every step.
struct Watching<'a> {
    last: Last,
    watch: LandingWatch<'a>,
}

impl Recorder for Watching<'_> {
    fn record(&mut self, step: usize, time: f64, s: &Sample) -> bool {
        self.last.record(step, time, s)
    }

    fn record_on(&mut self, step: usize, time: f64, s: &Sample, ship: &ShipMotion) -> bool {
        self.last.record(step, time, s) && self.watch.observe(time, &s.state, ship).unwrap()
    }
}

struct Last(Option<Sample>);

impl Recorder for Last {
    fn record(&mut self, _: usize, _: f64, s: &Sample) -> bool {
        self.0 = Some(*s);
        true
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let law = args.get(1).map_or("smc", String::as_str);
    let timing = match args.get(2).map_or("sampled", String::as_str) {
        "continuous" => ControlTiming::Continuous,
        _ => ControlTiming::Sampled { every: 1 },
    };
    let steps: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(10_000);
    let sea = args.get(4).is_some_and(|s| s == "sea");
    let hw = args.get(5).map_or("ideal", String::as_str);
    let dt = args.get(6).and_then(|s| s.parse::<f64>().ok()).unwrap_or(1.0) * 1e-3;
    let p = CraneParams::PAPER;
    match law {
        "landing" => run_landing(timing, steps, sea, hw, dt),
        "asmc" => run(
            &AdaptiveSlidingMode::new(SlidingModeGains::PAPER.surface, AdaptiveGainLaw::PAPER, 0.01, p)
                .unwrap(),
            timing,
            steps,
            sea,
            hw,
            dt,
        ),
        "pd" => run(
            &ProportionalDerivative::new(ProportionalDerivativeGains::STABLE).unwrap(),
            timing,
            steps,
            sea,
            hw,
            dt,
        ),
        _ => run(
            &TrajectorySlidingMode::new(SlidingModeGains::PAPER, p).unwrap(),
            timing,
            steps,
            sea,
            hw,
            dt,
        ),
    }
}
