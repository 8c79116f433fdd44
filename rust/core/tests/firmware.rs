//! The firmware API ([`CraneController`]) is the simulator's sampled digital controller: fed
//! the plant's state at each sample, it gives the closed loop's forces to the last bit, for
//! every law (ASMC's adaptive gain included), with a motion reference unit on a moving ship.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]

use nalgebra::Vector3;
use offshore_crane_core::closed_loop::{run_closed_loop, ClosedLoopConfig, ControlTiming, Sample};
use offshore_crane_core::control::{
    AdaptiveGainLaw, AdaptiveSlidingMode, Controller, ProportionalDerivative, ProportionalDerivativeGains,
    SlidingModeGains, TrajectorySlidingMode,
};
use offshore_crane_core::disturbance::{advance, half_step_time, StageInputs};
use offshore_crane_core::firmware::{CraneController, Law, SensorReading};
use offshore_crane_core::open_loop::Disturbances;
use offshore_crane_core::signal::PayloadForce;
use offshore_crane_core::{CraneParams, Error, ReferenceSource, ShipMotion, ShipSource, Signal, State};

const DT: f64 = 1e-3;
const EVERY: usize = 5; // a 5 ms controller over 1 ms RK4 steps
const STEPS: usize = 25_000;

mod common;
use common::{fig5_plan as plan, rolling_ship};

/// The moving ship sampled at every half step.
fn ship(samples: usize) -> Vec<ShipMotion> {
    (0..samples)
        .map(|i| rolling_ship(half_step_time(0.0, DT, i)))
        .collect()
}

fn check_law<C: Controller>(controller: &C, law: Law) -> Result<(), Error> {
    let plant = CraneParams::default();
    let motion = ship(2 * STEPS + 1);
    let start = State::at_rest([0.0, 0.0, 10.0, 0.0, 0.0]);
    let config = ClosedLoopConfig {
        dt: DT,
        t0: 0.0,
        timing: ControlTiming::Sampled { every: EVERY },
        motion_reference_unit: true,
    };
    // The simulator's loop. ASMC regulates to the target, the others track the plan.
    let firmware_reference = CraneController::new(law, plan(), EVERY as f64 * DT)?;
    let reference = if law.tracks_reference() {
        ReferenceSource::Shaped(plan())
    } else {
        ReferenceSource::Sampled(Signal::Constant(firmware_reference.reference_at(0.0)))
    };
    let mut disturbances = Disturbances {
        ship: ShipSource::Sampled(Signal::HalfSteps(&motion)),
        payload_force: PayloadForce::none(),
    };
    let mut out = vec![Sample::default(); STEPS + 1];
    run_closed_loop(
        &plant,
        controller,
        &config,
        &start,
        &reference,
        &mut disturbances,
        &mut out,
    )?;

    // The firmware loop against the same plant and ship.
    let mut firmware = CraneController::new(law, plan(), EVERY as f64 * DT)?;
    let mut y = start;
    let mut force = Vector3::zeros();
    for k in 0..=STEPS {
        if k % EVERY == 0 {
            let [x, yy, l, delta, theta] = y.q_array();
            let [vx, vy, vl, vd, vt] = y.qd_array();
            let sensors = SensorReading {
                // The closed loop reads the reference at the half-step time 2k.
                time: half_step_time(0.0, DT, 2 * k),
                position: [x, yy, l],
                velocity: [vx, vy, vl],
                sway: [delta, theta],
                sway_rate: [vd, vt],
                ship: Some(motion[2 * k]),
            };
            let command = firmware.update(&sensors)?;
            force = Vector3::from(command.force);
            // The gain reported is the one in this sample's force, as the simulator records it.
            assert_eq!(
                Vector3::from(command.gain),
                out[k].control.gain,
                "gain at step {k}"
            );
        }
        assert_eq!(out[k].state, y, "state at step {k}");
        assert_eq!(out[k].control.force, force, "force at step {k}");
        if k == STEPS {
            break;
        }
        let stage = |i: usize| StageInputs::new(&plant, motion[i], Vector3::zeros());
        let (a, b, c) = (stage(2 * k), stage(2 * k + 1), stage(2 * k + 2));
        y = advance(&plant, DT, &y, &force, [&a, &b, &c])?;
    }
    assert_eq!(firmware.samples(), (STEPS / EVERY + 1) as u64);
    Ok(())
}

#[test]
fn tp_smc_in_firmware_is_the_simulated_controller_to_the_bit() {
    let law = TrajectorySlidingMode::new(SlidingModeGains::PAPER, CraneParams::default()).unwrap();
    check_law(&law, Law::Smc(law)).unwrap();
}

/// ASMC with Table 2's surface and the documented adaptive law, on Table 1's crane.
fn paper_asmc() -> AdaptiveSlidingMode {
    let g = SlidingModeGains::PAPER;
    AdaptiveSlidingMode::new(
        g.surface,
        AdaptiveGainLaw::PAPER,
        g.boundary_layer,
        CraneParams::default(),
    )
    .unwrap()
}

#[test]
fn asmc_in_firmware_is_the_simulated_controller_to_the_bit() {
    let law = paper_asmc();
    check_law(&law, Law::Asmc(law)).unwrap();
}

#[test]
fn tp_pd_in_firmware_is_the_simulated_controller_to_the_bit() {
    let law = ProportionalDerivative::new(ProportionalDerivativeGains::STABLE).unwrap();
    check_law(&law, Law::Pd(law)).unwrap();
}

#[test]
fn a_refused_sample_changes_nothing_and_reset_restarts_the_law() {
    let law = paper_asmc();
    let mut c = CraneController::new(Law::Asmc(law), plan(), 0.01).unwrap();
    let good = SensorReading {
        time: 1.0,
        position: [0.5, 0.2, 10.0],
        velocity: [0.1, 0.0, 0.0],
        sway: [0.01, 0.0],
        sway_rate: [0.0; 2],
        ship: None,
    };
    let first = c.update(&good).unwrap();
    let before = c;
    let mut bad = good;
    bad.sway_rate[1] = f64::NAN;
    assert!(matches!(
        c.update(&bad),
        Err(Error::NonFiniteInput { component: 1, .. })
    ));
    bad = good;
    bad.sway[1] = 1.6; // |theta| >= pi/2: singular
    assert!(matches!(c.update(&bad), Err(Error::SingularState { .. })));
    assert_eq!(c.samples(), before.samples());
    assert_eq!(c.update(&good).unwrap(), before.clone().update(&good).unwrap());
    // The adaptive gain moved from K(0); reset brings it back, and the same sample gives the same output.
    assert_ne!(c.update(&good).unwrap().gain, first.gain);
    c.reset();
    assert_eq!(c.update(&good).unwrap(), first);
    assert!(matches!(
        CraneController::new(Law::Asmc(law), plan(), 0.0),
        Err(Error::InvalidParameter {
            name: "control period",
            ..
        })
    ));
    assert!(c.set_period(f64::INFINITY).is_err());
    // Forward Euler of ASMC's filter (sigma = 0.05 s) is unstable from 0.1 s.
    assert!(matches!(
        c.set_period(0.1),
        Err(Error::InvalidParameter {
            name: "ASMC control period",
            ..
        })
    ));
    assert!(matches!(
        CraneController::new(Law::Asmc(law), plan(), 0.12),
        Err(Error::InvalidParameter {
            name: "ASMC control period",
            ..
        })
    ));
    assert_eq!(c.period(), 0.01);
}
