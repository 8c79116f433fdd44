//! What stands between the controller and the crane in a sampled loop, beyond the ideal:
//! the drives ([`crate::actuator`]), friction on the axes ([`crate::friction`]), delays of
//! whole controller samples on the measurement and on the command ([`crate::delay`]), and the
//! sensors ([`crate::sensor`]). [`Hardware::IDEAL`] is none of them: the closed loop then runs
//! exactly as without (bit for bit, at the same cost).
//!
//! At each controller sample k the sensors read the plant (noise, bias, quantization), the
//! measurement delay hands the controller the reading of sample k - d_m, the controller's
//! command enters the actuation delay and the drives receive the command of sample k - d_a;
//! between samples the drives turn their command into the applied force at every integrator
//! step, and friction acts on the plant at every RK4 stage.

use crate::actuator::Actuators;
use crate::error::Error;
use crate::friction::Friction;
use crate::params::CraneParams;
use crate::sensor::Sensors;

/// The non-ideal parts of a sampled loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hardware {
    /// The drives.
    pub actuators: Actuators,
    /// Friction on x, y, l.
    pub friction: Friction,
    /// Measurement delay d_m, controller samples (at most [`crate::delay::MAX_DELAY`]).
    pub measurement_delay_samples: usize,
    /// Actuation delay d_a, controller samples (at most [`crate::delay::MAX_DELAY`]).
    pub actuation_delay_samples: usize,
    /// The sensors.
    pub sensors: Sensors,
}

impl Hardware {
    /// The ideal crane: exact sensors, no delay, ideal drives, no friction.
    pub const IDEAL: Hardware = Hardware {
        actuators: Actuators::IDEAL,
        friction: Friction::NONE,
        measurement_delay_samples: 0,
        actuation_delay_samples: 0,
        sensors: Sensors::EXACT,
    };

    /// Whether nothing departs from the ideal.
    pub fn is_ideal(&self) -> bool {
        self.actuators.is_ideal()
            && self.friction.is_none()
            && self.measurement_delay_samples == 0
            && self.actuation_delay_samples == 0
            && self.sensors.is_exact()
    }

    /// Checks every part for a plant and an integrator step dt.
    pub fn validate(&self, plant: &CraneParams, dt: f64) -> Result<(), Error> {
        self.actuators.validate()?;
        self.friction.validate(plant, dt)?;
        self.sensors.validate()?;
        for (name, d) in [
            ("measurement delay", self.measurement_delay_samples),
            ("actuation delay", self.actuation_delay_samples),
        ] {
            if d > crate::delay::MAX_DELAY {
                return Err(Error::InvalidParameter {
                    name,
                    value: d as f64,
                    allowed: "a delay is at most 511 controller samples",
                });
            }
        }
        Ok(())
    }
}

impl Default for Hardware {
    fn default() -> Self {
        Hardware::IDEAL
    }
}
