//! What the core's tests and benches share: the Fig. 5 move and a moving ship. Included with
//! `#[path]` (benches/firmware_jitter.rs) or `mod common;` (the tests).
#![allow(dead_code, clippy::unwrap_used)]

use offshore_crane_core::actuator::{Actuators, Drive};
use offshore_crane_core::friction::Friction;
use offshore_crane_core::hardware::Hardware;
use offshore_crane_core::sensor::{Channel, Sensors};
use offshore_crane_core::signal::reference::ShapedQuintic;
use offshore_crane_core::ShipMotion;

/// The names of [`bench_hardware`]'s cases, with what each adds.
pub const BENCH_CASES: [(&str, &str); 7] = [
    ("ideal", "ideal"),
    ("sensors", "sensors (noise, quantization on q and qd)"),
    ("delays", "delays (10 + 10 samples)"),
    ("drives", "drives (limits, lag)"),
    ("inertia", "drive inertia"),
    ("friction", "friction"),
    ("all", "all of them"),
];

/// The Fig. 5 move, (0, 0, 10) to (5, 10, 8) in 15 s, shaped by a ZVD-like 1/4, 1/2, 1/4 at
/// 0, 3 and 6 s.
pub fn fig5_plan() -> ShapedQuintic {
    ShapedQuintic::fig5(15.0, 6.0).unwrap()
}

/// A ship heaving 0.2 m, rolling 8 mrad and pitching 12 mrad at three frequencies (rad/s),
/// with the exact derivatives.
pub fn rolling_ship(t: f64) -> ShipMotion {
    let (w1, w2, w3) = (0.84, 0.52, 1.05);
    let (z, phi, psi) = (0.2, 0.008, 0.012);
    ShipMotion::from_array([
        z * (w1 * t).sin(),
        z * w1 * (w1 * t).cos(),
        -z * w1 * w1 * (w1 * t).sin(),
        phi * (w2 * t).sin(),
        phi * w2 * (w2 * t).cos(),
        -phi * w2 * w2 * (w2 * t).sin(),
        psi * (w3 * t).cos(),
        -psi * w3 * (w3 * t).sin(),
        -psi * w3 * w3 * (w3 * t).cos(),
    ])
}

/// A ship heaving 0.5 m at 0.9 rad/s, rolling 50 mrad at 0.6 rad/s and pitching 30 mrad at
/// 0.75 rad/s (`pitch_phase` rad into its cosine), with the exact derivatives: larger motion
/// than [`rolling_ship`], for the physics tests and the plant's step benchmark.
pub fn heaving_ship(t: f64, pitch_phase: f64) -> ShipMotion {
    let (w_h, w_r, w_p) = (0.9, 0.6, 0.75);
    ShipMotion {
        heave: 0.5 * (w_h * t).sin(),
        heave_rate: 0.5 * w_h * (w_h * t).cos(),
        heave_acceleration: -0.5 * w_h * w_h * (w_h * t).sin(),
        roll: 0.05 * (w_r * t).sin(),
        roll_rate: 0.05 * w_r * (w_r * t).cos(),
        roll_acceleration: -0.05 * w_r * w_r * (w_r * t).sin(),
        pitch: 0.03 * (w_p * t + pitch_phase).cos(),
        pitch_rate: -0.03 * w_p * (w_p * t + pitch_phase).sin(),
        pitch_acceleration: -0.03 * w_p * w_p * (w_p * t + pitch_phase).cos(),
    }
}

/// The hardware of the benchmark cases, by name: `sensors`, `delays`, `drives`, `inertia`,
/// `friction`, `all`; anything else is the ideal crane (benches/closed_loop.rs and
/// benches/step_instructions.rs measure the same cases).
pub fn bench_hardware(name: &str) -> Hardware {
    let drive = Drive {
        force_limit: 2e4,
        rate_limit: 1e5,
        time_constant: 0.05,
        inertia: 0.0,
    };
    let noisy = Channel {
        noise_std: 1e-3,
        bias: 0.0,
        resolution: 1e-4,
    };
    let sensors = Sensors {
        position: [noisy; 5],
        rate: [noisy; 5],
        seed: 1,
        ..Sensors::EXACT
    };
    let friction = Friction {
        viscous: [100.0; 3],
        coulomb: [500.0; 3],
        smoothing_speed: 1e-3,
    };
    let heavy = Drive {
        inertia: 500.0,
        ..Drive::IDEAL
    };
    match name {
        "sensors" => Hardware {
            sensors,
            ..Hardware::IDEAL
        },
        "delays" => Hardware {
            measurement_delay_samples: 10,
            actuation_delay_samples: 10,
            ..Hardware::IDEAL
        },
        "drives" => Hardware {
            actuators: Actuators {
                axes: [drive, drive, Drive::IDEAL],
            },
            ..Hardware::IDEAL
        },
        "inertia" => Hardware {
            actuators: Actuators { axes: [heavy; 3] },
            ..Hardware::IDEAL
        },
        "friction" => Hardware {
            friction,
            ..Hardware::IDEAL
        },
        "all" => Hardware {
            actuators: Actuators {
                axes: [
                    Drive {
                        inertia: 500.0,
                        ..drive
                    },
                    Drive {
                        inertia: 500.0,
                        ..drive
                    },
                    Drive::IDEAL,
                ],
            },
            friction,
            measurement_delay_samples: 10,
            actuation_delay_samples: 10,
            sensors,
        },
        _ => Hardware::IDEAL,
    }
}
