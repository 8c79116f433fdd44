//! Friction on the actuated axes (gantry, trolley, hoist): viscous and Coulomb, as a
//! generalized force added to the drive force at every RK4 stage,
//!
//! ```text
//! F_i = -c_i v_i - F_c,i tanh(v_i / v_s)
//! ```
//!
//! with v_i the axis's velocity (dx/dt, dy/dt, dl/dt). Coulomb friction is regularized by a
//! tanh over the speed v_s: a smooth force that RK4 integrates without the chattering of a
//! sign function switching inside a step, at the cost of a creep below v_s (a static load
//! on a still axis slides at about v_s F / F_c instead of sticking). Above a few v_s it is
//! Coulomb's law to rounding (tanh(20) = 1 - 8e-18). Every term opposes the velocity, so
//! friction only removes energy. The tanh makes the axis's dynamics near rest stiff, with a
//! rate (c + F_c / v_s) / m for an axis of effective mass m: [`Friction::validate`] refuses a
//! c or v_s for which one step dt would exceed a rate of one ((c + F_c / v_s) dt / m > 1; RK4
//! is stable to about 2.8), with m the trolley's mass for the gantry and trolley (the load swings free)
//! and the payload's for the hoist. It costs three tanh a stage.

use crate::error::Error;
use crate::params::CraneParams;
use nalgebra::Vector3;

/// Viscous and Coulomb friction on x, y and l.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Friction {
    /// c per axis, N s/m (>= 0).
    pub viscous: [f64; 3],
    /// The Coulomb force F_c per axis, N (>= 0).
    pub coulomb: [f64; 3],
    /// v_s of the tanh, m/s (> 0).
    pub smoothing_speed: f64,
}

impl Friction {
    /// No friction.
    pub const NONE: Friction = Friction {
        viscous: [0.0; 3],
        coulomb: [0.0; 3],
        smoothing_speed: 1e-3,
    };

    /// Whether there is any.
    pub fn is_none(&self) -> bool {
        self.viscous == [0.0; 3] && self.coulomb == [0.0; 3]
    }

    /// Checks the coefficients and that the tanh is not too steep for steps of `dt`.
    pub fn validate(&self, params: &CraneParams, dt: f64) -> Result<(), Error> {
        for (name, values) in [
            ("viscous friction c", &self.viscous),
            ("Coulomb friction force", &self.coulomb),
        ] {
            if let Some(&value) = values.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
                return Err(Error::InvalidParameter {
                    name,
                    value,
                    allowed: "each must be finite and >= 0",
                });
            }
        }
        let v_s = self.smoothing_speed;
        if !(v_s.is_finite() && v_s > 0.0) {
            return Err(Error::InvalidParameter {
                name: "friction smoothing speed",
                value: v_s,
                allowed: "must be finite and > 0 m/s",
            });
        }
        let masses = [
            params.trolley_mass(),
            params.trolley_mass(),
            params.payload_mass(),
        ];
        for ((&f, &c), m) in self.coulomb.iter().zip(&self.viscous).zip(masses) {
            // The friction's rate at rest, (c + F_c / v_s) / m, times dt: RK4 needs it below ~2.8.
            if (c + f / v_s) * dt / m > 1.0 {
                return Err(if c * dt / m > 1.0 {
                    Error::InvalidParameter {
                        name: "viscous friction c",
                        value: c,
                        allowed: "too large for the step: needs c <= m / dt (m: the trolley's mass for x and y, the payload's for l)",
                    }
                } else {
                    Error::InvalidParameter {
                        name: "friction smoothing speed",
                        value: v_s,
                        allowed: "too small for the step: needs (c + F_c / v_s) dt / m <= 1 (m: the trolley's mass for x and y, the payload's for l)",
                    }
                });
            }
        }
        Ok(())
    }

    /// The friction force on x, y, l at the axes' velocities, N.
    #[inline]
    pub fn force(&self, velocity: &Vector3<f64>) -> Vector3<f64> {
        Vector3::from(core::array::from_fn::<f64, 3, _>(|i| {
            match (velocity.get(i), self.viscous.get(i), self.coulomb.get(i)) {
                (Some(&v), Some(&c), Some(&f)) => -c * v - f * libm::tanh(v / self.smoothing_speed),
                _ => 0.0,
            }
        }))
    }
}

impl Default for Friction {
    fn default() -> Self {
        Friction::NONE
    }
}
