//! Sensors, delays, drives and friction in the sampled loop, against known answers.
#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::indexing_slicing,
    clippy::panic
)]

use nalgebra::Vector3;
use offshore_crane_core::actuator::{Actuators, Drive};
use offshore_crane_core::closed_loop::{
    run_closed_loop, run_closed_loop_with, ClosedLoopConfig, ControlTiming, Recorder, Sample,
};
use offshore_crane_core::control::{
    ControlOutput, Controller, Measurement, SlidingModeGains, TrajectorySlidingMode,
};
use offshore_crane_core::friction::Friction;
use offshore_crane_core::hardware::Hardware;
use offshore_crane_core::model::energy;
use offshore_crane_core::open_loop::Disturbances;
use offshore_crane_core::sensor::{Channel, SensorReadout, Sensors};
use offshore_crane_core::{CraneParams, Error, ReferenceSource, ShipMotion, State};

const DT: f64 = 1e-3;

mod common;

fn plan() -> ReferenceSource<'static> {
    ReferenceSource::Shaped(common::fig5_plan())
}

fn config(every: usize) -> ClosedLoopConfig {
    ClosedLoopConfig {
        dt: DT,
        t0: 0.0,
        timing: ControlTiming::Sampled { every },
        motion_reference_unit: true,
    }
}

struct Keep(Vec<Sample>);

impl Recorder for Keep {
    fn record(&mut self, _: usize, _: f64, s: &Sample) -> bool {
        self.0.push(*s);
        true
    }
}

fn run<C: Controller>(
    plant: &CraneParams,
    law: &C,
    hw: &Hardware,
    every: usize,
    start: State,
    steps: usize,
) -> Vec<Sample> {
    let mut keep = Keep(Vec::new());
    run_closed_loop_with(
        plant,
        law,
        &config(every),
        hw,
        &start,
        steps,
        &plan(),
        &mut Disturbances::none(),
        &mut keep,
    )
    .unwrap()
    .into_result()
    .unwrap();
    keep.0
}

fn tp_smc() -> TrajectorySlidingMode {
    TrajectorySlidingMode::new(SlidingModeGains::PAPER, CraneParams::default()).unwrap()
}

fn rest() -> State {
    State::at_rest([0.0, 0.0, 10.0, 0.0, 0.0])
}

#[test]
fn neutral_hardware_takes_the_other_path_and_gives_the_ideal_bits() {
    // Finite but unreachable limits and exact sensors go through the sensors, delay lines and
    // drives (not the ideal fast path); every operation then returns its input exactly.
    let drive = Drive {
        force_limit: 1e300,
        rate_limit: 1e300,
        time_constant: 0.0,
        inertia: 0.0,
    };
    let hw = Hardware {
        actuators: Actuators { axes: [drive; 3] },
        ..Hardware::IDEAL
    };
    assert!(!hw.is_ideal());
    let plant = CraneParams::default();
    let real = run(&plant, &tp_smc(), &hw, 2, rest(), 20_000);
    let mut ideal = vec![Sample::default(); 20_001];
    run_closed_loop(
        &plant,
        &tp_smc(),
        &config(2),
        &rest(),
        &plan(),
        &mut Disturbances::none(),
        &mut ideal,
    )
    .unwrap();
    assert_eq!(real, ideal);
}

#[test]
fn force_and_rate_limits_hold_exactly_in_the_applied_force() {
    let (limit, rate) = (2000.0, 2.0e4);
    // No lag on the trolley (so the limit is reached, not approached), a lag on the others.
    let drive = |limit: f64, tau: f64| Drive {
        force_limit: limit,
        rate_limit: rate,
        time_constant: tau,
        inertia: 0.0,
    };
    let hw = Hardware {
        actuators: Actuators {
            axes: [drive(limit, 0.05), drive(limit, 0.0), drive(2.5e5, 0.05)],
        },
        ..Hardware::IDEAL
    };
    let out = run(&CraneParams::default(), &tp_smc(), &hw, 1, rest(), 30_000);
    let mut saturated = 0;
    for (a, b) in out.iter().zip(&out[1..]) {
        for i in 0..3 {
            let bound = hw.actuators.axes[i].force_limit;
            assert!(
                b.applied[i].abs() <= bound,
                "axis {i}: {} beyond {bound}",
                b.applied[i]
            );
            // The rate limit: |F_{k+1} - F_k| <= r dt (to the rounding of F_k +- r dt).
            assert!(
                (b.applied[i] - a.applied[i]).abs() <= rate * DT * (1.0 + 1e-9) + 1e-9 * a.applied[i].abs()
            );
        }
        saturated += usize::from(b.control.force[1].abs() > limit && b.applied[1].abs() == limit);
    }
    assert!(
        saturated > 100,
        "the trolley's command must exceed the limit for the test to mean anything ({saturated})"
    );
}

#[test]
fn a_rate_limited_drive_starts_from_rest_and_the_hoist_from_its_command() {
    let rate = 5e4;
    let drive = Drive {
        rate_limit: rate,
        ..Drive::IDEAL
    };
    let hw = Hardware {
        actuators: Actuators {
            axes: [drive, drive, drive],
        },
        ..Hardware::IDEAL
    };
    let out = run(&CraneParams::default(), &Push(3000.0, -2e5), &hw, 1, rest(), 200);
    // The trolley's 3 kN arrive at r dt = 50 N a step; the hoist holds the load from the start.
    assert_eq!(out[0].applied[1], 0.0);
    assert_eq!(out[0].applied[2], -2e5);
    for (k, sample) in out.iter().enumerate().take(61) {
        assert!(
            (sample.applied[1] - (rate * DT * k as f64).min(3000.0)).abs() < 1e-9,
            "step {k}"
        );
    }
}

#[test]
fn an_actuation_delay_of_d_samples_shifts_the_applied_force_by_exactly_d_samples() {
    let (every, d) = (4, 7);
    let hw = Hardware {
        actuation_delay_samples: d,
        ..Hardware::IDEAL
    };
    let out = run(&CraneParams::default(), &tp_smc(), &hw, every, rest(), 8_000);
    for k in 0..out.len() {
        let sample = k / every; // the controller sample in force at step k
        let expected = if sample >= d {
            out[(sample - d) * every].control.force
        } else {
            out[0].control.force
        };
        assert_eq!(out[k].applied, expected, "step {k}");
    }
}

/// A law that commands what it measures: [x, theta, 0] (to check what it sees).
#[derive(Clone, Copy, Debug)]
struct Echo;

impl Controller for Echo {
    type Internal = ();
    fn initial_internal(&self) {}
    fn output(&self, m: &Measurement, _: &()) -> Result<ControlOutput, Error> {
        Ok(ControlOutput {
            force: Vector3::new(m.state.q[0], m.state.q[4], 0.0),
            ..ControlOutput::default()
        })
    }
    fn internal_rate(&self, _: &Measurement, _: &()) -> Result<(), Error> {
        Ok(())
    }
}

#[test]
fn a_measurement_delay_of_d_samples_shows_the_controller_the_state_d_samples_old() {
    let (every, d) = (2, 5);
    let hw = Hardware {
        measurement_delay_samples: d,
        ..Hardware::IDEAL
    };
    let start = State::new([0.0, 0.0, 10.0, 0.0, 0.05], [0.3, 0.0, 0.0, 0.0, 0.0]);
    let plant = CraneParams::default();
    let out = run(&plant, &Echo, &hw, every, start, 400);
    for j in 0..out.len() / every {
        let seen = if j >= d { out[(j - d) * every].state } else { start };
        assert_eq!(out[j * every].control.force[0], seen.q[0], "sample {j}");
        assert_eq!(out[j * every].control.force[1], seen.q[4], "sample {j}");
    }
}

/// Holds the load against gravity and nothing else.
#[derive(Clone, Copy, Debug)]
struct Hold(f64);

impl Controller for Hold {
    type Internal = ();
    fn initial_internal(&self) {}
    fn output(&self, _: &Measurement, _: &()) -> Result<ControlOutput, Error> {
        Ok(ControlOutput {
            force: Vector3::new(0.0, 0.0, self.0),
            ..ControlOutput::default()
        })
    }
    fn internal_rate(&self, _: &Measurement, _: &()) -> Result<(), Error> {
        Ok(())
    }
}

#[test]
fn coulomb_friction_decelerates_a_sliding_trolley_at_mu_g() {
    // A trolley whose load is negligible (1 mg under 6 t), sliding at 1 m/s: F_c = mu m g.
    let plant = CraneParams::new(6000.0, 1e-6, 10.0, 9.81).unwrap();
    let mu = 0.08;
    let mass = plant.trolley_mass() + plant.payload_mass();
    let friction = Friction {
        viscous: [0.0; 3],
        coulomb: [0.0, mu * mass * 9.81, 0.0],
        smoothing_speed: 1e-3,
    };
    let hw = Hardware {
        friction,
        ..Hardware::IDEAL
    };
    let start = State::new([0.0, 0.0, 10.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0, 0.0]);
    let out = run(&plant, &Hold(-plant.payload_mass() * 9.81), &hw, 1, start, 1000);
    for (k, s) in out.iter().enumerate() {
        let expected = 1.0 - mu * 9.81 * k as f64 * DT;
        // The swinging load's mass couples m_p / m_t = 1.7e-10 of the deceleration (1.3e-10 m/s
        // after 1 s); RK4 is exact for a constant one.
        assert!(
            (s.state.qd[1] - expected).abs() < 1e-9,
            "step {k}: {} against {expected}",
            s.state.qd[1]
        );
    }
}

#[test]
fn viscous_friction_decays_a_sliding_gantry_at_c_over_m() {
    let plant = CraneParams::new(6000.0, 1e-6, 10.0, 9.81).unwrap();
    let mass = plant.trolley_mass() + plant.payload_mass();
    let c = 3000.0; // c / m = 0.5 per second
    let friction = Friction {
        viscous: [c, 0.0, 0.0],
        coulomb: [0.0; 3],
        smoothing_speed: 1e-3,
    };
    let hw = Hardware {
        friction,
        ..Hardware::IDEAL
    };
    let start = State::new([0.0, 0.0, 10.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0, 0.0]);
    let out = run(&plant, &Hold(-plant.payload_mass() * 9.81), &hw, 1, start, 2000);
    for (k, s) in out.iter().enumerate() {
        let expected = (-c / mass * k as f64 * DT).exp();
        // RK4's error of exp(-h) per step is h^5/120 = 3e-18 at h = c dt / m = 5e-4; the load
        // couples 1.7e-10 (as above).
        assert!(
            (s.state.qd[0] - expected).abs() < 1e-9,
            "step {k}: {} against {expected}",
            s.state.qd[0]
        );
    }
}

/// Pushes the trolley with a constant force and holds the load.
#[derive(Clone, Copy, Debug)]
struct Push(f64, f64);

impl Controller for Push {
    type Internal = ();
    fn initial_internal(&self) {}
    fn output(&self, _: &Measurement, _: &()) -> Result<ControlOutput, Error> {
        Ok(ControlOutput {
            force: Vector3::new(0.0, self.0, self.1),
            ..ControlOutput::default()
        })
    }
    fn internal_rate(&self, _: &Measurement, _: &()) -> Result<(), Error> {
        Ok(())
    }
}

#[test]
fn a_drives_reflected_inertia_is_mass_the_axis_must_accelerate() {
    // F = 1000 N on a 6 t trolley with a 1 mg load and a 2 t reflected drive inertia:
    // a = F / (m_t + m_p + J) = 0.125 m/s^2.
    let plant = CraneParams::new(6000.0, 1e-6, 10.0, 9.81).unwrap();
    let j = 2000.0;
    let drive = Drive {
        inertia: j,
        ..Drive::IDEAL
    };
    let hw = Hardware {
        actuators: Actuators {
            axes: [Drive::IDEAL, drive, Drive::IDEAL],
        },
        ..Hardware::IDEAL
    };
    let out = run(
        &plant,
        &Push(1000.0, -plant.payload_mass() * 9.81),
        &hw,
        1,
        rest(),
        1000,
    );
    let a = 1000.0 / (plant.trolley_mass() + plant.payload_mass() + j);
    for (k, s) in out.iter().enumerate() {
        // The load couples m_p / m_t = 1.7e-10 (as above); RK4 is exact for a constant acceleration.
        assert!((s.state.qd[1] - a * k as f64 * DT).abs() < 1e-10, "step {k}");
    }
}

#[test]
fn with_friction_and_no_input_the_energy_never_increases() {
    let plant = CraneParams::default();
    let friction = Friction {
        viscous: [500.0, 500.0, 800.0],
        coulomb: [2000.0, 2000.0, 1000.0],
        smoothing_speed: 1e-3,
    };
    let hw = Hardware {
        friction,
        ..Hardware::IDEAL
    };
    // Swinging, sliding, and the rope paying out under gravity: u = 0.
    let start = State::new([0.0, 0.0, 10.0, 0.2, -0.1], [0.5, -0.3, 0.0, 0.0, 0.1]);
    let out = run(&plant, &Hold(0.0), &hw, 1, start, 1500);
    let e: Vec<f64> = out
        .iter()
        .map(|s| energy(&plant, &s.state, &ShipMotion::STILL).unwrap())
        .collect();
    for (k, pair) in e.windows(2).enumerate() {
        // RK4's own energy error at this step is about 1e-12 of |E| (tests/physics.rs).
        assert!(
            pair[1] <= pair[0] + 1e-9 * pair[0].abs(),
            "step {k}: {} after {}",
            pair[1],
            pair[0]
        );
    }
    assert!(e[e.len() - 1] < e[0] - 1.0, "friction must remove energy");
}

#[test]
fn sensor_noise_has_its_mean_and_std_and_a_seed_repeats_it() {
    let channel = Channel {
        noise_std: 0.01,
        bias: 0.002,
        resolution: 0.0,
    };
    let sensors = Sensors {
        position: [channel; 5],
        rate: [Channel::EXACT; 5],
        ship: [Channel::EXACT; 9],
        seed: 42,
    };
    let truth = State::new([1.0, 2.0, 10.0, 0.1, -0.1], [0.0; 5]);
    let mut a = SensorReadout::new(sensors).unwrap();
    let n = 40_000;
    let errors: Vec<f64> = (0..n)
        .map(|_| a.read(&truth, &ShipMotion::STILL).0.q[3] - truth.q[3])
        .collect();
    let mean = errors.iter().sum::<f64>() / n as f64;
    let std = (errors.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
    // Sampling error: 5 sigma of the mean (0.01 / 200 = 5e-5) and of the std (0.01 / sqrt(2n)).
    assert!(
        (mean - 0.002).abs() < 5.0 * 0.01 / (n as f64).sqrt(),
        "mean {mean}"
    );
    assert!(
        (std - 0.01).abs() < 5.0 * 0.01 / (2.0 * n as f64).sqrt(),
        "std {std}"
    );
    let mut b = SensorReadout::new(sensors).unwrap();
    let again: Vec<f64> = (0..n)
        .map(|_| b.read(&truth, &ShipMotion::STILL).0.q[3] - truth.q[3])
        .collect();
    assert_eq!(errors, again);
    let mut other = SensorReadout::new(Sensors { seed: 43, ..sensors }).unwrap();
    assert_ne!(
        other.read(&truth, &ShipMotion::STILL).0.q[3],
        truth.q[3] + errors[0]
    );
}

#[test]
fn quantized_sensors_read_whole_steps() {
    let encoder = Channel {
        noise_std: 0.0,
        bias: 0.0,
        resolution: 1e-3,
    };
    let sensors = Sensors {
        position: [encoder; 5],
        ..Sensors::EXACT
    };
    let mut r = SensorReadout::new(sensors).unwrap();
    let (q, _) = r.read(
        &State::new([1.23456, -0.00049, 9.9996, 0.0123, 0.0], [0.0; 5]),
        &ShipMotion::STILL,
    );
    assert_eq!(q.q_array(), [1.235, -0.0, 10.0, 0.012, 0.0]);
}

#[test]
fn bad_hardware_is_named() {
    let plant = CraneParams::default();
    let bad = |hw: Hardware| {
        let mut keep = Keep(Vec::new());
        run_closed_loop_with(
            &plant,
            &tp_smc(),
            &config(1),
            &hw,
            &rest(),
            10,
            &plan(),
            &mut Disturbances::none(),
            &mut keep,
        )
        .unwrap_err()
    };
    let drive = Drive {
        force_limit: -1.0,
        ..Drive::IDEAL
    };
    assert!(matches!(
        bad(Hardware {
            actuators: Actuators { axes: [drive; 3] },
            ..Hardware::IDEAL
        }),
        Error::InvalidParameter {
            name: "drive force limit",
            ..
        }
    ));
    assert!(matches!(
        bad(Hardware {
            actuation_delay_samples: 512,
            ..Hardware::IDEAL
        }),
        Error::InvalidParameter {
            name: "actuation delay",
            ..
        }
    ));
    let steep = Friction {
        coulomb: [0.0, 1e5, 0.0],
        smoothing_speed: 1e-6,
        ..Friction::NONE
    };
    assert!(matches!(
        bad(Hardware {
            friction: steep,
            ..Hardware::IDEAL
        }),
        Error::InvalidParameter {
            name: "friction smoothing speed",
            ..
        }
    ));
    let noisy = Sensors {
        position: [Channel {
            noise_std: f64::NAN,
            ..Channel::EXACT
        }; 5],
        ..Sensors::EXACT
    };
    assert!(matches!(
        bad(Hardware {
            sensors: noisy,
            ..Hardware::IDEAL
        }),
        Error::InvalidParameter {
            name: "sensor noise std",
            ..
        }
    ));
    let mut keep = Keep(Vec::new());
    let continuous = ClosedLoopConfig {
        timing: ControlTiming::Continuous,
        ..config(1)
    };
    let hw = Hardware {
        measurement_delay_samples: 1,
        ..Hardware::IDEAL
    };
    assert!(matches!(
        run_closed_loop_with(
            &plant,
            &tp_smc(),
            &continuous,
            &hw,
            &rest(),
            10,
            &plan(),
            &mut Disturbances::none(),
            &mut keep
        ),
        Err(Error::Unsupported {
            name: "continuous control timing",
            ..
        })
    ));
}

#[test]
fn a_reading_outside_the_model_is_named_as_a_reading() {
    // Sway noise of 0.5 rad: a reading soon passes pi/2 while the plant's sway stays small.
    let wild = Channel {
        noise_std: 0.5,
        ..Channel::EXACT
    };
    let sensors = Sensors {
        position: [
            Channel::EXACT,
            Channel::EXACT,
            Channel::EXACT,
            Channel::EXACT,
            wild,
        ],
        seed: 1,
        ..Sensors::EXACT
    };
    let hw = Hardware {
        sensors,
        ..Hardware::IDEAL
    };
    let mut keep = Keep(Vec::new());
    let status = run_closed_loop_with(
        &CraneParams::default(),
        &tp_smc(),
        &config(1),
        &hw,
        &rest(),
        5000,
        &plan(),
        &mut Disturbances::none(),
        &mut keep,
    );
    let message = match status {
        Ok(s) => s.into_result().unwrap_err().to_string(),
        Err(e) => e.to_string(),
    };
    assert!(
        message.contains("the sensors' reading of the longitudinal sway theta"),
        "{message}"
    );
    assert!(
        keep.0.iter().all(|s| s.state.q[4].abs() < 0.5),
        "the plant's own sway stays small"
    );
}
