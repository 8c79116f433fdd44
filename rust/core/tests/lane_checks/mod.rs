//! The lanes' checks, shared by the core's tests (the portable `lanes::Lanes4`) and rust/simd's
//! (its AVX lanes, the type that ships): four runs' plant steps in lanes against each run's own
//! step (`disturbance::advance`), and four closed-loop runs in lanes against each run alone
//! (`run_closed_loop_with`): the same results to the bit, and the same errors, for runs that
//! differ in everything a lane carries (masses, states, forces, ship motion, payload force,
//! laws, sampling, lengths), with lanes on libm's wide-angle sine path and lanes that fail a
//! check. Each check takes the lanes' entry point as an argument.
#![allow(
    dead_code,
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::indexing_slicing
)]

use nalgebra::Vector3;
use offshore_crane_core::disturbance::{advance, PlantSteps, StageInputs};
use offshore_crane_core::{CraneParams, Error, ShipMotion, State};

/// Four runs' plant steps in lanes.
pub trait PlantLanes: Fn(&PlantSteps<'_>) -> [Result<State, Error>; 4] {}
impl<F: Fn(&PlantSteps<'_>) -> [Result<State, Error>; 4]> PlantLanes for F {}

/// A deterministic stream of numbers in [-1, 1) (a 64-bit LCG; the test needs variety, not
/// quality).
pub struct Stream(pub u64);

impl Stream {
    /// The next number.
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

/// One run: its crane, state, held forces and the three stages' inputs.
struct Run {
    params: CraneParams,
    state: State,
    u: Vector3<f64>,
    stages: [StageInputs; 3],
}

fn run(r: &mut Stream, sea: bool, wide: bool) -> Run {
    let params = CraneParams::new(
        10.0 + 5.0 * r.next(),
        2000.0 + 500.0 * r.next(),
        20.0 + 5.0 * r.next(),
        9.81,
    )
    .unwrap();
    // Sways of up to 0.3 rad, or up to 1.3 rad (past pi/4: libm's reduction, not the kernel).
    let sway = if wide { 1.3 } else { 0.3 };
    let state = State::new(
        [
            r.next(),
            r.next(),
            10.0 + 5.0 * r.next(),
            sway * r.next(),
            sway * r.next(),
        ],
        [r.next(), r.next(), 0.5 * r.next(), 0.2 * r.next(), 0.2 * r.next()],
    );
    let u = Vector3::new(200.0 * r.next(), 200.0 * r.next(), -19_620.0 + 500.0 * r.next());
    let stage = |r: &mut Stream| {
        if !sea {
            return StageInputs::still(&params);
        }
        let ship = ShipMotion {
            heave: 0.5 * r.next(),
            heave_rate: 0.3 * r.next(),
            heave_acceleration: 0.2 * r.next(),
            roll: 0.05 * r.next(),
            roll_rate: 0.03 * r.next(),
            roll_acceleration: 0.02 * r.next(),
            pitch: 0.03 * r.next(),
            pitch_rate: 0.02 * r.next(),
            pitch_acceleration: 0.01 * r.next(),
        };
        StageInputs::new(
            &params,
            ship,
            Vector3::new(50.0 * r.next(), 50.0 * r.next(), 20.0 * r.next()),
        )
    };
    let stages = [stage(r), stage(r), stage(r)];
    Run {
        params,
        state,
        u,
        stages,
    }
}

/// Each run's `advance` and the four in lanes, compared: states by their bits, errors as
/// printed (an error may hold a NaN, which is not equal to itself).
fn assert_lanes_match(runs: &[Run; 4], dt: f64, lanes: &impl PlantLanes) {
    let alone = runs.each_ref().map(|r| {
        advance(
            &r.params,
            dt,
            &r.state,
            &r.u,
            [&r.stages[0], &r.stages[1], &r.stages[2]],
        )
    });
    let lanes = lanes(&PlantSteps {
        params: runs.each_ref().map(|r| &r.params),
        dt,
        states: runs.each_ref().map(|r| &r.state),
        u: runs.each_ref().map(|r| &r.u),
        stages: runs
            .each_ref()
            .map(|r| [&r.stages[0], &r.stages[1], &r.stages[2]]),
    });
    for (lane, (a, b)) in alone.iter().zip(&lanes).enumerate() {
        match (a, b) {
            (Ok(a), Ok(b)) => {
                let bits = |s: &State| {
                    [s.q_array(), s.qd_array()]
                        .concat()
                        .iter()
                        .map(|v| v.to_bits())
                        .collect::<Vec<_>>()
                };
                assert_eq!(bits(a), bits(b), "lane {lane}: {a:?} alone, {b:?} in lanes");
            }
            (a, b) => assert_eq!(format!("{a:?}"), format!("{b:?}"), "lane {lane}"),
        }
    }
}

/// Runs of every kind, four at a time, in lanes and alone.
pub fn four_runs_in_lanes_are_each_run_alone_to_the_bit(lanes: &impl PlantLanes) {
    let mut r = Stream(1);
    for case in 0..2000 {
        let (sea, wide) = (case % 2 == 1, case % 3 == 0);
        let runs = [0, 1, 2, 3].map(|_| run(&mut r, sea, wide));
        assert_lanes_match(&runs, 1e-3 * (1.0 + r.next().abs()), lanes);
    }
}

/// A lane that fails a check (a rope too short, a sway at pi/2, a NaN, a result that
/// overflows) gets its own error, and the other lanes their results, as alone.
pub fn a_failing_lane_gets_its_own_error_and_the_others_their_results(lanes: &impl PlantLanes) {
    let mut r = Stream(7);
    let breaks: [fn(&mut Run); 4] = [
        |run| run.state = State::new([0.0, 0.0, 1e-9, 0.0, 0.0], [0.0; 5]),
        |run| run.state = State::new([0.0, 0.0, 10.0, 0.0, core::f64::consts::FRAC_PI_2], [0.0; 5]),
        |run| run.state = State::new([f64::NAN, 0.0, 10.0, 0.0, 0.0], [0.0; 5]),
        |run| run.u = Vector3::new(1e308, 1e308, 1e308),
    ];
    for (case, breaking) in breaks.iter().enumerate() {
        for lane in 0..4 {
            let mut runs = [0, 1, 2, 3].map(|_| run(&mut r, case % 2 == 0, false));
            breaking(&mut runs[lane]);
            let broken = advance(
                &runs[lane].params,
                1e-3,
                &runs[lane].state,
                &runs[lane].u,
                [
                    &runs[lane].stages[0],
                    &runs[lane].stages[1],
                    &runs[lane].stages[2],
                ],
            );
            assert!(broken.is_err(), "case {case} must fail alone: {broken:?}");
            assert_lanes_match(&runs, 1e-3, lanes);
        }
    }
}

pub mod closed_loop {
    //! Four closed-loop runs in lanes against each run alone (`run_closed_loop_with`): every
    //! sample and every status the same, to the bit, for runs with their own laws (every kind),
    //! cranes, seas, starts, lengths and sampling periods, with and without a motion reference
    //! unit, a run its recorder stops, a run that diverges, and runs the lanes refuse
    //! (hardware, another step).

    use super::Stream;
    use offshore_crane_core::closed_loop::{
        run_closed_loop_with, ClosedLoopConfig, ControlTiming, LaneRun, Recorder, RunStatus, Sample,
    };
    use offshore_crane_core::control::{Law, LawKind};
    use offshore_crane_core::hardware::Hardware;
    use offshore_crane_core::open_loop::Disturbances;
    use offshore_crane_core::signal::harmonic::{
        CursorState, Harmonic, HarmonicCursor, HarmonicSum, PhasorSlot,
    };
    use offshore_crane_core::signal::reference::ShapedQuintic;
    use offshore_crane_core::signal::PayloadForce;
    use offshore_crane_core::{CraneParams, Error, ReferenceSource, ShipSource, State};

    std::thread_local! {
        /// Samples recorded on this thread so far, by every recorder: when each run's first and
        /// last were recorded says which runs were in the lanes together.
        static RECORDED: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
    }

    /// Every sample's step, time and numbers as bits; stops after `stop_after` samples.
    #[derive(Default)]
    pub struct Bits {
        rows: Vec<Vec<u64>>,
        stop_after: Option<usize>,
        /// [`RECORDED`] at its first and last sample.
        span: Option<(u64, u64)>,
    }

    impl Recorder for Bits {
        fn record(&mut self, step: usize, time: f64, s: &Sample) -> bool {
            let now = RECORDED.with(|r| {
                r.set(r.get() + 1);
                r.get()
            });
            self.span = Some((self.span.map_or(now, |(first, _)| first), now));
            let mut row = vec![step as u64, time.to_bits()];
            let numbers = [&s.state.q.as_slice(), &s.state.qd.as_slice()]
                .map(|v| v.to_vec())
                .concat();
            let control = [s.control.force, s.applied, s.control.sliding, s.control.gain];
            row.extend(
                numbers
                    .iter()
                    .chain(control.iter().flat_map(|v| v.iter()))
                    .map(|v| v.to_bits()),
            );
            self.rows.push(row);
            self.stop_after.map_or(true, |n| self.rows.len() < n)
        }
    }

    /// A queue of closed-loop runs in lanes: each run's place and status reported as it ends.
    pub trait LoopLanes:
        Fn(Vec<LaneRun<'_, '_, '_, Law, Bits>>, &mut dyn FnMut(usize, Result<RunStatus, Error>))
    {
    }
    impl<F: Fn(Vec<LaneRun<'_, '_, '_, Law, Bits>>, &mut dyn FnMut(usize, Result<RunStatus, Error>))>
        LoopLanes for F
    {
    }

    /// One run's setting.
    struct Setting {
        plant: CraneParams,
        law: Law,
        config: ClosedLoopConfig,
        initial: State,
        steps: usize,
        /// None: still water.
        sea: Option<Vec<Harmonic<3>>>,
        hardware: Hardware,
        stop_after: Option<usize>,
    }

    fn sea(r: &mut Stream) -> Vec<Harmonic<3>> {
        (0..40)
            .map(|j| Harmonic {
                omega: 0.42 + 3.78 * (j as f64 + 0.5 + 0.4 * r.next()) / 40.0,
                weight: [
                    [0.02 * r.next(), 0.02 * r.next()],
                    [0.002 * r.next(), 0.002 * r.next()],
                    [0.001 * r.next(), 0.001 * r.next()],
                ],
            })
            .collect()
    }

    /// Every law the table has, each by its first preset.
    const LAWS: [(LawKind, &str); 8] = [
        (LawKind::TpSmc, "paper"),
        (LawKind::TpPd, "stable"),
        (LawKind::Asmc, "paper"),
        (LawKind::StSmc, "standard"),
        (LawKind::Lqi, "bryson"),
        (LawKind::Hsmc, "standard"),
        (LawKind::Mpc, "standard"),
        (LawKind::Dpf, "standard"),
    ];

    /// Run `i`'s setting: law `i` of [`LAWS`] (modulo), its own crane (masses within 10 % of
    /// the paper's), sea and start, sampled every 1 or 2 steps, with and without a motion
    /// reference unit.
    fn setting(r: &mut Stream, i: usize) -> Setting {
        let p = CraneParams::PAPER;
        let plant = CraneParams::new(
            p.trolley_mass() * (1.0 + 0.1 * r.next()),
            p.payload_mass() * (1.0 + 0.1 * r.next()),
            p.height(),
            p.gravity(),
        )
        .unwrap();
        let (kind, preset) = LAWS[i % LAWS.len()];
        Setting {
            plant,
            law: Law::preset(kind, preset, p).unwrap().unwrap(),
            config: ClosedLoopConfig {
                dt: 1e-3,
                t0: 0.0,
                timing: ControlTiming::Sampled { every: 1 + i % 2 },
                motion_reference_unit: i % 3 != 2,
            },
            initial: State::new(
                [
                    0.1 * r.next(),
                    0.1 * r.next(),
                    10.0,
                    0.02 * r.next(),
                    0.02 * r.next(),
                ],
                [0.0; 5],
            ),
            steps: 600,
            sea: Some(sea(r)),
            hardware: Hardware::IDEAL,
            stop_after: None,
        }
    }

    /// Each run's sea cursor storage.
    fn storage(settings: &[Setting]) -> Vec<(Vec<PhasorSlot>, CursorState<3>)> {
        settings
            .iter()
            .map(|s| {
                (
                    vec![PhasorSlot::EMPTY; s.sea.as_ref().map_or(0, Vec::len)],
                    CursorState::EMPTY,
                )
            })
            .collect()
    }

    /// The runs' ship motions on their cursors' storage.
    fn disturbances<'a>(
        settings: &'a [Setting],
        stores: &'a mut [(Vec<PhasorSlot>, CursorState<3>)],
    ) -> Vec<Disturbances<'a>> {
        settings
            .iter()
            .zip(stores.iter_mut())
            .map(|(s, (slots, state))| Disturbances {
                ship: match &s.sea {
                    Some(c) => ShipSource::Waves(
                        HarmonicCursor::new(HarmonicSum::new(c).unwrap(), slots, state).unwrap(),
                    ),
                    None => ShipSource::STILL,
                },
                payload_force: PayloadForce::none(),
            })
            .collect()
    }

    /// A setting's run.
    fn lane<'a, 'r, 'd>(
        s: &'a Setting,
        reference: &'a ReferenceSource<'r>,
        d: &'a mut Disturbances<'d>,
        rec: &'a mut Bits,
    ) -> LaneRun<'a, 'r, 'd, Law, Bits> {
        LaneRun {
            plant: &s.plant,
            controller: &s.law,
            config: &s.config,
            hardware: &s.hardware,
            initial: &s.initial,
            steps: s.steps,
            reference,
            disturbances: d,
            recorder: rec,
        }
    }

    /// Each setting's run alone and the queue of them in lanes; every sample and status
    /// compared, and every run reported once. The lanes' recorders, for when they recorded.
    fn assert_lanes_match(settings: &[Setting], lanes: &impl LoopLanes) -> Vec<Bits> {
        let reference = ReferenceSource::Shaped(ShapedQuintic::fig5(0.5, 0.3).unwrap());
        let recorder = |s: &Setting| Bits {
            stop_after: s.stop_after,
            ..Bits::default()
        };
        let mut stores = storage(settings);
        let mut d = disturbances(settings, &mut stores);
        let mut alone = Vec::new();
        for (s, d) in settings.iter().zip(d.iter_mut()) {
            let mut rec = recorder(s);
            let status = lane(s, &reference, d, &mut rec).run_alone();
            alone.push((format!("{status:?}"), rec.rows));
        }
        // In lanes, on fresh cursors.
        let mut stores = storage(settings);
        let mut d = disturbances(settings, &mut stores);
        let mut recs: Vec<Bits> = settings.iter().map(recorder).collect();
        let mut statuses: Vec<Option<Result<RunStatus, Error>>> = vec![None; settings.len()];
        let runs = settings
            .iter()
            .zip(d.iter_mut())
            .zip(recs.iter_mut())
            .map(|((s, d), rec)| lane(s, &reference, d, rec))
            .collect();
        lanes(runs, &mut |index, status| {
            assert!(statuses[index].is_none(), "run {index} reported twice");
            statuses[index] = Some(status);
        });
        for (i, ((status, rec), (a_status, a_rows))) in statuses.iter().zip(&recs).zip(&alone).enumerate() {
            let status = status.unwrap_or_else(|| panic!("run {i} not reported"));
            assert_eq!(&format!("{status:?}"), a_status, "run {i}'s status");
            assert_eq!(rec.rows.len(), a_rows.len(), "run {i}'s samples");
            for (k, (a, b)) in a_rows.iter().zip(&rec.rows).enumerate() {
                assert_eq!(a, b, "run {i}, sample {k}");
            }
        }
        recs
    }

    /// Every law in every lane, with their own cranes, seas and sampling.
    pub fn four_seas_and_laws_in_lanes_are_each_run_alone(lanes: &impl LoopLanes) {
        let mut r = Stream(11);
        for round in 0..4 {
            let settings = [0, 1, 2, 3].map(|i| setting(&mut r, i + 4 * round + round));
            assert_lanes_match(&settings, lanes);
        }
    }

    /// Other lengths, still water, a recorder that stops, a rope that runs out (a divergence),
    /// and runs the lanes refuse (hardware; another step), which are then run one by one.
    pub fn runs_that_end_early_or_differ_are_each_run_alone(lanes: &impl LoopLanes) {
        let mut r = Stream(5);
        let mut settings = [0, 2, 4, 5].map(|i| setting(&mut r, i));
        settings[0].steps = 250;
        settings[1].sea = None;
        settings[2].stop_after = Some(123);
        settings[3].initial = State::new([0.0, 0.0, 0.3, 0.0, 0.0], [0.0, 0.0, -20.0, 0.0, 0.0]);
        assert_lanes_match(&settings, lanes);
        let mut settings = [0, 2, 4, 5].map(|i| setting(&mut r, i));
        settings[1].hardware = Hardware {
            measurement_delay_samples: 2,
            ..Hardware::IDEAL
        };
        assert_lanes_match(&settings, lanes);
        let mut settings = [0, 2, 4, 5].map(|i| setting(&mut r, i));
        settings[2].config.dt = 2e-3;
        assert_lanes_match(&settings, lanes);
    }

    /// A queue longer than the lanes, of runs of many lengths (one of no steps), runs that
    /// stop, diverge or fail at their start, and runs the lanes refuse between them: the lanes
    /// take the next run when one ends (when `in_lanes`: the runs are not taken one by one), and
    /// every run is still the run alone.
    pub fn a_queue_refills_its_lanes_and_each_run_is_alone(lanes: &impl LoopLanes, in_lanes: bool) {
        let mut r = Stream(23);
        let mut settings: Vec<Setting> = (0..14).map(|i| setting(&mut r, i)).collect();
        for (i, s) in settings.iter_mut().enumerate() {
            s.steps = 90 + 47 * ((i * 5) % 11);
        }
        settings[1].steps = 0;
        settings[3].stop_after = Some(40);
        settings[5].initial = State::new([0.0, 0.0, 0.3, 0.0, 0.0], [0.0, 0.0, -20.0, 0.0, 0.0]);
        settings[6].hardware = Hardware {
            measurement_delay_samples: 1,
            ..Hardware::IDEAL
        };
        settings[8].config.dt = 2e-3;
        settings[9].sea = None;
        // A start the run rejects (an error, not a status).
        settings[11].initial = State::new([0.0, 0.0, f64::NAN, 0.0, 0.0], [0.0; 5]);
        settings[12].config.timing = ControlTiming::Continuous;
        let recorded = assert_lanes_match(&settings, lanes);
        // Run 4 (the queue's fifth, 513 steps) takes the lane of run 1 (no steps) at once, while
        // runs 0, 2 and 3 run (90, 560 and 278 steps, run 3 stopped at 40 samples): its first
        // sample comes before run 2's last; with each run alone it comes after.
        let span = |i: usize| {
            recorded[i]
                .span
                .unwrap_or_else(|| panic!("run {i} recorded nothing"))
        };
        assert_eq!(
            span(4).0 < span(2).1,
            in_lanes,
            "run 4 {:?}, run 2 {:?}",
            span(4),
            span(2)
        );
        // Fewer runs than lanes, and none.
        assert_lanes_match(&settings[..3], lanes);
        assert_lanes_match(&[], lanes);
    }

    /// The rope run of [`runs_that_end_early_or_differ_are_each_run_alone`] diverges alone (so
    /// that check compares a divergence).
    pub fn the_rope_run_diverges_alone() {
        let mut r = Stream(5);
        let mut s = setting(&mut r, 0);
        s.initial = State::new([0.0, 0.0, 0.3, 0.0, 0.0], [0.0, 0.0, -20.0, 0.0, 0.0]);
        let reference = ReferenceSource::Shaped(ShapedQuintic::fig5(0.5, 0.3).unwrap());
        let mut d = Disturbances {
            ship: ShipSource::STILL,
            payload_force: PayloadForce::none(),
        };
        let status = run_closed_loop_with(
            &s.plant,
            &s.law,
            &s.config,
            &s.hardware,
            &s.initial,
            600,
            &reference,
            &mut d,
            &mut Bits::default(),
        );
        assert!(matches!(status, Ok(RunStatus::Diverged(_))), "{status:?}");
    }
}
