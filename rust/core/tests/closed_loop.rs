//! Closed-loop behaviour of the paper's controllers on the derived model, in still water.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::panic
)]

use nalgebra::Vector3;
use offshore_crane_core::closed_loop::{run_closed_loop, ClosedLoopConfig, ControlTiming, Sample};
use offshore_crane_core::control::{
    AdaptiveGainLaw, AdaptiveSlidingMode, Controller, ProportionalDerivative, ProportionalDerivativeGains,
    SlidingModeGains, TrajectorySlidingMode,
};
use offshore_crane_core::open_loop::Disturbances;
use offshore_crane_core::{ActuatedReference, CraneParams, Error, ReferenceSource, Signal, State};

const PAPER: CraneParams = CraneParams::PAPER;
const START: [f64; 3] = [0.0, 0.0, 10.0];
const TARGET: [f64; 3] = [5.0, 10.0, 8.0];

/// The quintic of eqs. (11)-(15) from START to TARGET in `duration`, at half steps.
fn quintic(duration: f64, steps: usize, dt: f64) -> Vec<ActuatedReference> {
    (0..=2 * steps)
        .map(|i| {
            let s = (i as f64 * dt / 2.0 / duration).min(1.0);
            let (p, v, a) = (
                10.0 * s.powi(3) - 15.0 * s.powi(4) + 6.0 * s.powi(5),
                (30.0 * s.powi(2) - 60.0 * s.powi(3) + 30.0 * s.powi(4)) / duration,
                (60.0 * s - 180.0 * s.powi(2) + 120.0 * s.powi(3)) / duration.powi(2),
            );
            let d = Vector3::from(TARGET) - Vector3::from(START);
            ActuatedReference {
                position: Vector3::from(START) + d * p,
                velocity: d * v,
                acceleration: d * a,
            }
        })
        .collect()
}

/// A sampled law taking a sample at every step.
const EVERY_STEP: ControlTiming = ControlTiming::Sampled { every: 1 };

/// A run following `reference`, sampled at every half step (`Signal::HalfSteps`).
fn run<C: Controller>(
    controller: &C,
    timing: ControlTiming,
    dt: f64,
    duration: f64,
    reference: &[ActuatedReference],
) -> Result<Vec<Sample>, Error> {
    let reference = ReferenceSource::Sampled(Signal::HalfSteps(reference));
    run_from(controller, timing, dt, duration, &reference)
}

/// A run following any reference source from rest at START.
fn run_from<C: Controller>(
    controller: &C,
    timing: ControlTiming,
    dt: f64,
    duration: f64,
    reference: &ReferenceSource<'_>,
) -> Result<Vec<Sample>, Error> {
    let steps = (duration / dt).round() as usize;
    let mut out = vec![Sample::default(); steps + 1];
    let config = ClosedLoopConfig {
        dt,
        t0: 0.0,
        timing,
        motion_reference_unit: true,
    };
    let start = State::at_rest([START[0], START[1], START[2], 0.0, 0.0]);
    run_closed_loop(
        &PAPER,
        controller,
        &config,
        &start,
        reference,
        &mut Disturbances::none(),
        &mut out,
    )?;
    Ok(out)
}

fn final_error(out: &[Sample]) -> f64 {
    let last = out.last().unwrap().state;
    (last.q.fixed_rows::<3>(0) - Vector3::from(TARGET)).norm()
}

#[test]
fn tp_smc_reaches_the_target_and_stays_in_the_boundary_layer() {
    // On the surface the gantry-sway zero dynamics are lightly damped with Table 2's gains
    // (linearized: s^3 + 4.8 s^2 + 1.23 s + 2.21 at l = 8 m, a pair at -0.1 +- 0.69i), so the
    // load settles over tens of seconds after the 15 s move.
    let (dt, duration) = (1e-3, 60.0);
    let reference = quintic(15.0, 60_000, dt);
    let smc = TrajectorySlidingMode::new(SlidingModeGains::PAPER, PAPER).unwrap();
    let out = run(&smc, EVERY_STEP, dt, duration, &reference).unwrap();
    assert!(final_error(&out) < 1e-2, "final error {}", final_error(&out));
    // After the first second s stays inside the boundary layer |s| <= mu on every axis.
    let mu = SlidingModeGains::PAPER.boundary_layer;
    let worst = out[1000..]
        .iter()
        .map(|s| s.control.sliding.amax())
        .fold(0.0, f64::max);
    assert!(worst <= mu, "max |s| after 1 s = {worst}");
    let sway = out
        .iter()
        .map(|s| s.state.q[3].abs().max(s.state.q[4].abs()))
        .fold(0.0, f64::max);
    assert!(sway < 0.05, "max sway {sway}");
}

#[test]
fn continuous_and_sampled_timing_agree_at_small_steps() {
    let (dt, duration) = (5e-4, 20.0);
    let reference = quintic(15.0, 40_000, dt);
    let smc = TrajectorySlidingMode::new(SlidingModeGains::PAPER, PAPER).unwrap();
    let a = run(&smc, EVERY_STEP, dt, duration, &reference).unwrap();
    let b = run(&smc, ControlTiming::Continuous, dt, duration, &reference).unwrap();
    let gap = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x.state.q - y.state.q).amax())
        .fold(0.0, f64::max);
    // Measured 6.3e-7 m over these 20 s: ten times that.
    assert!(gap < 6e-6, "max |q_sampled - q_continuous| = {gap}");
}

#[test]
fn paper_pd_gains_are_unstable_and_the_flipped_sign_is_stable() {
    let (dt, duration) = (1e-3, 40.0);
    let reference = quintic(15.0, 40_000, dt);
    let stable = ProportionalDerivative::new(ProportionalDerivativeGains::STABLE).unwrap();
    let out = run(&stable, EVERY_STEP, dt, duration, &reference).unwrap();
    let late_sway = out[35_000..]
        .iter()
        .map(|s| s.state.q[3].abs())
        .fold(0.0, f64::max);
    assert!(late_sway < 1e-3, "stable preset: late sway {late_sway}");
    let paper = ProportionalDerivative::new(ProportionalDerivativeGains::PAPER).unwrap();
    match run(&paper, EVERY_STEP, dt, duration, &reference) {
        Err(Error::Diverged(_)) => {}
        Ok(out) => {
            let late = out[35_000..]
                .iter()
                .map(|s| s.state.q[3].abs())
                .fold(0.0, f64::max);
            let early = out[..15_000]
                .iter()
                .map(|s| s.state.q[3].abs())
                .fold(0.0, f64::max);
            assert!(
                late > 10.0 * early,
                "paper preset should grow: early {early}, late {late}"
            );
        }
        Err(e) => panic!("{e}"),
    }
}

#[test]
fn asmc_regulates_to_the_target_and_its_gain_follows_its_law() {
    let (dt, duration) = (1e-3, 60.0);
    let target = ActuatedReference {
        position: Vector3::from(TARGET),
        ..Default::default()
    };
    let law = AdaptiveGainLaw::PAPER;
    let asmc = AdaptiveSlidingMode::new(SlidingModeGains::PAPER.surface, law, 0.01, PAPER).unwrap();
    let out = run_from(
        &asmc,
        EVERY_STEP,
        dt,
        duration,
        &ReferenceSource::Sampled(Signal::Constant(target)),
    )
    .unwrap();
    // Regulation on the same lightly damped surface as TP-SMC: the error decays over the run.
    let error = |range: core::ops::Range<usize>| {
        out[range]
            .iter()
            .map(|s| (s.state.q.fixed_rows::<3>(0) - Vector3::from(TARGET)).norm())
            .fold(0.0, f64::max)
    };
    let (middle, late) = (error(20_000..30_000), error(50_000..60_001));
    assert!(late < 0.2 * middle, "error 20-30 s {middle}, 50-60 s {late}");
    // While |s| > eps the gain grows at gamma |s|: check the first steps by finite differences.
    for k in 0..50 {
        let (a, b) = (&out[k].control, &out[k + 1].control);
        for i in 0..3 {
            if a.sliding[i].abs() > law.band {
                let rate = (b.gain[i] - a.gain[i]) / dt;
                let expected = law.gamma[i] * a.sliding[i].abs();
                assert!(
                    (rate - expected).abs() < 1e-6 * expected.max(1.0),
                    "axis {i} step {k}: {rate} vs {expected}"
                );
            }
        }
    }
    assert!(out.iter().all(|s| s.control.gain.iter().all(|&g| g >= 0.0)));
}

#[test]
fn bad_configuration_is_named() {
    let smc = TrajectorySlidingMode::new(SlidingModeGains::PAPER, PAPER).unwrap();
    let reference = quintic(15.0, 10, 1e-3);
    match run(&smc, ControlTiming::Sampled { every: 0 }, 1e-3, 0.01, &reference) {
        Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, "control period / dt"),
        other => panic!("{other:?}"),
    }
    match run(&smc, EVERY_STEP, 1e-3, 0.02, &reference) {
        Err(Error::LengthMismatch {
            name: "reference",
            expected: 41,
            found: 21,
        }) => {}
        other => panic!("{other:?}"),
    }
    let bad = SlidingModeGains {
        boundary_layer: 0.0,
        ..SlidingModeGains::PAPER
    };
    assert!(matches!(
        TrajectorySlidingMode::new(bad, PAPER),
        Err(Error::InvalidParameter {
            name: "boundary layer mu",
            ..
        })
    ));
}

#[test]
fn a_model_built_once_for_plant_and_controller_gives_the_same_output_to_the_bit() {
    use offshore_crane_core::kinematics::RailFrame;
    use offshore_crane_core::model::EquationsOfMotion;
    use offshore_crane_core::ship::ShipKinematics;
    use offshore_crane_core::ShipMotion;
    let smc = TrajectorySlidingMode::new(SlidingModeGains::PAPER, PAPER).unwrap();
    let asmc = AdaptiveSlidingMode::new(
        SlidingModeGains::PAPER.surface,
        AdaptiveGainLaw::PAPER,
        0.01,
        PAPER,
    )
    .unwrap();
    for i in 0..50 {
        let x = i as f64;
        let state = State::new(
            [
                0.1 * x,
                -0.05 * x,
                6.0 + 0.1 * x,
                0.01 * (x - 25.0),
                0.008 * (20.0 - x),
            ],
            [0.2, -0.1, 0.05 * (x - 25.0) / 25.0, 0.01, -0.02],
        );
        let ship = ShipMotion::from_array([
            0.3,
            0.1,
            -0.2,
            0.02 * (x - 25.0) / 25.0,
            0.01,
            0.0,
            -0.01,
            0.004,
            0.02,
        ]);
        let m = offshore_crane_core::control::Measurement {
            time: x,
            state,
            reference: quintic(15.0, 50, 0.2)[i],
            ship: Some(ship),
        };
        let eom = EquationsOfMotion::on_rail(
            &PAPER,
            &state,
            &RailFrame::new(&PAPER, &ShipKinematics::new(&ship)),
        )
        .unwrap();
        assert_eq!(
            smc.output(&m, &()).unwrap(),
            smc.output_with_model(&m, &(), &eom).unwrap()
        );
        let internal = asmc.initial_internal();
        assert_eq!(
            asmc.output(&m, &internal).unwrap(),
            asmc.output_with_model(&m, &internal, &eom).unwrap()
        );
    }
    assert_eq!(smc.model(), Some(&PAPER));
}

/// The stepper tests' loop: sampled every `every` steps of `dt`, the ship measured, from rest
/// off the start with a little sway.
fn stepped(dt: f64, every: usize) -> (ClosedLoopConfig, State) {
    let config = ClosedLoopConfig {
        dt,
        t0: 0.0,
        timing: ControlTiming::Sampled { every },
        motion_reference_unit: true,
    };
    (
        config,
        State::at_rest([START[0], START[1], START[2], 0.02, -0.01]),
    )
}

/// The stepped loop is the run's loop: stepped one step at a time, with the law as a `Law` and
/// the ship measured (M and h shared), it gives the run's states and outputs to the bit, for
/// every law; holding the controller's own force changes nothing, holding another does.
#[test]
fn the_stepped_loop_is_the_runs_loop_to_the_bit() {
    use offshore_crane_core::closed_loop::SampledStepper;
    use offshore_crane_core::control::{Law, LawKind};
    let (dt, steps, every) = (0.01, 600, 4);
    let samples = quintic(6.0, steps, dt);
    let reference = ReferenceSource::Sampled(Signal::HalfSteps(&samples));
    let (config, start) = stepped(dt, every);
    for kind in LawKind::ALL {
        let law = Law::preset(kind, kind.presets()[0], PAPER).unwrap().unwrap();
        let mut out = vec![Sample::default(); steps + 1];
        run_closed_loop(
            &PAPER,
            &law,
            &config,
            &start,
            &reference,
            &mut Disturbances::none(),
            &mut out,
        )
        .unwrap();
        let mut d = Disturbances::none();
        let mut stepper = SampledStepper::new(&PAPER, law, &config, &start, &reference, &mut d).unwrap();
        let mut other = stepper;
        for (k, row) in out.iter().enumerate() {
            assert_eq!(stepper.steps(), k);
            assert_eq!(stepper.state(), &row.state, "{} step {k}", kind.name());
            assert_eq!(stepper.control(), &row.control, "{} step {k}", kind.name());
            if k == steps {
                break;
            }
            if k % every == 0 {
                // At a sample: the controller's own command, held again, is no change.
                let own = stepper.control().force;
                stepper.hold(own);
                other.hold(own + Vector3::new(500.0, 0.0, 0.0));
            }
            stepper.step(&reference, &mut d).unwrap();
            other.step(&reference, &mut Disturbances::none()).unwrap();
        }
        assert!(
            other.state().q[0] > stepper.state().q[0] + 1e-3,
            "{}",
            kind.name()
        );
    }
}

/// A stepper may be handed disturbances that are constant at one step and not at the next (the
/// loop then keeps its inputs in one slot or takes turns between two): with the same values
/// either way, the steps are the same to the bit as with constant ones throughout.
#[test]
fn a_stepper_switched_between_constant_and_sampled_disturbances_keeps_its_reference() {
    use offshore_crane_core::closed_loop::SampledStepper;
    use offshore_crane_core::control::{Law, LawKind};
    use offshore_crane_core::signal::{PayloadForce, ShipSource};
    use offshore_crane_core::ShipMotion;
    let (dt, steps, every) = (0.01, 300, 1);
    let samples = quintic(3.0, steps, dt);
    let reference = ReferenceSource::Sampled(Signal::HalfSteps(&samples));
    let still = vec![ShipMotion::STILL; 2 * steps + 1];
    let (config, start) = stepped(dt, every);
    let law = Law::preset(LawKind::TpSmc, "paper", PAPER).unwrap().unwrap();
    let mut constant = Disturbances::none();
    let mut plain = SampledStepper::new(&PAPER, law, &config, &start, &reference, &mut constant).unwrap();
    let mut switched = plain;
    for k in 0..steps {
        plain.step(&reference, &mut Disturbances::none()).unwrap();
        // Sampled (not constant by kind, still water by value) at k = 0, 1, 2, then constant at
        // 3, and so on: the constant steps find their start in either slot.
        let mut sampled = Disturbances {
            ship: ShipSource::Sampled(Signal::HalfSteps(&still)),
            payload_force: PayloadForce::none(),
        };
        if k % 4 == 3 {
            switched.step(&reference, &mut Disturbances::none()).unwrap();
        } else {
            switched.step(&reference, &mut sampled).unwrap();
        }
        assert_eq!(switched.state(), plain.state(), "step {k}");
        assert_eq!(switched.control(), plain.control(), "step {k}");
        assert_eq!(switched.reference(), plain.reference(), "step {k}");
    }
}
