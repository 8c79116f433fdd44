//! The drives between the controller's command and the force on the plant, per actuated axis
//! (gantry, trolley, hoist): a force limit, a rate limit, a first-order lag, and the inertia of
//! the motor and gearbox reflected to the axis (a mass added to the axis's diagonal of M:
//! `J = J_motor (n / r)^2` for a gear ratio n and a drum or pinion of radius r).
//!
//! The drives are discrete at the integrator step dt: the applied force is constant over each
//! RK4 step (the plant sees a zero-order hold at dt, as it sees the controller's command), and
//! from the applied force F_k over the last step and the command u held now,
//!
//! ```text
//! target  = clamp(u, -F_max, F_max)                          force limit
//! lagged  = target + (F_k - target) exp(-dt / tau)           dF/dt = (target - F) / tau, exact for a held target
//! F_{k+1} = lagged if |lagged - F_k| <= r dt, else F_k +- r dt    rate limit r, N/s
//! ```
//!
//! so `|F| <= F_max` and `|F_{k+1} - F_k| <= r dt` hold exactly in the applied force (`F_k`
//! inside the limit and the lag's output between `F_k` and the target keep it there). RK4
//! integrates the plant under a force that does not change within a step: nothing chatters,
//! and nothing costs more than a few flops a step. `tau = 0` is no lag, an infinite limit no
//! limit. At the start, a drive without lag and rate limit applies the first command (limited);
//! one with either starts from rest on the gantry and trolley (0 N, so the lag and the rate
//! limit shape the first command too) and from the first command on the hoist (a crane at rest
//! already holds its load).

use crate::error::Error;
use nalgebra::Vector3;

/// One axis's drive.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Drive {
    /// The largest force magnitude the drive applies, N (> 0; infinite: no limit).
    pub force_limit: f64,
    /// The largest rate of change of the applied force, N/s (> 0; infinite: no limit).
    pub rate_limit: f64,
    /// The first-order lag's time constant tau, s (>= 0; 0: none).
    pub time_constant: f64,
    /// The drive's inertia reflected to the axis, kg (>= 0; 0: none).
    pub inertia: f64,
}

impl Drive {
    /// A drive that applies its command exactly.
    pub const IDEAL: Drive = Drive {
        force_limit: f64::INFINITY,
        rate_limit: f64::INFINITY,
        time_constant: 0.0,
        inertia: 0.0,
    };

    fn validate(&self) -> Result<(), Error> {
        let positive = |name, value: f64| {
            if value > 0.0 && !value.is_nan() {
                Ok(())
            } else {
                Err(Error::InvalidParameter {
                    name,
                    value,
                    allowed: "must be > 0 (infinite for no limit)",
                })
            }
        };
        positive("drive force limit", self.force_limit)?;
        positive("drive rate limit", self.rate_limit)?;
        if !(self.inertia.is_finite() && self.inertia >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "drive inertia",
                value: self.inertia,
                allowed: "must be finite and >= 0 kg (reflected to the axis; 0: none)",
            });
        }
        if !(self.time_constant.is_finite() && self.time_constant >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "drive time constant",
                value: self.time_constant,
                allowed: "must be finite and >= 0 s (0: no lag)",
            });
        }
        Ok(())
    }
}

/// The three drives [gantry, trolley, hoist].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Actuators {
    /// Per axis x, y, l.
    pub axes: [Drive; 3],
}

impl Actuators {
    /// Ideal drives: the applied force is the command.
    pub const IDEAL: Actuators = Actuators {
        axes: [Drive::IDEAL; 3],
    };

    /// Checks every drive: limits > 0, time constants finite and >= 0.
    pub fn validate(&self) -> Result<(), Error> {
        self.axes.iter().try_for_each(Drive::validate)
    }

    /// Whether every drive is ideal.
    pub fn is_ideal(&self) -> bool {
        self.axes == [Drive::IDEAL; 3]
    }

    /// The drives' reflected inertia on x, y, l, kg, if any is not zero.
    pub fn inertia(&self) -> Option<[f64; 3]> {
        let j = self.axes.map(|d| d.inertia);
        (j != [0.0; 3]).then_some(j)
    }

    /// The force applied at the start, for the first command (see the module docs): the
    /// command, limited, where the drive follows at once or on the hoist; 0 N on a gantry or
    /// trolley drive with a lag or a rate limit.
    pub fn initial(&self, command: &Vector3<f64>) -> Vector3<f64> {
        Vector3::from(core::array::from_fn::<f64, 3, _>(|i| {
            let (d, u) = (self.axes.get(i), command.get(i));
            match (d, u) {
                (Some(d), _) if i < 2 && (d.time_constant > 0.0 || d.rate_limit.is_finite()) => 0.0,
                (Some(d), Some(&u)) => u.clamp(-d.force_limit, d.force_limit),
                _ => 0.0,
            }
        }))
    }

    /// The force applied over the next step of `dt` s, from the force applied over the last
    /// and the command held now (see the module docs).
    pub fn step(&self, applied: &Vector3<f64>, command: &Vector3<f64>, dt: f64) -> Vector3<f64> {
        Vector3::from(core::array::from_fn::<f64, 3, _>(|i| {
            let (Some(d), Some(&f), Some(&u)) = (self.axes.get(i), applied.get(i), command.get(i)) else {
                return 0.0;
            };
            let target = u.clamp(-d.force_limit, d.force_limit);
            let lagged = if d.time_constant > 0.0 {
                target + (f - target) * libm::exp(-dt / d.time_constant)
            } else {
                target
            };
            let step = d.rate_limit * dt;
            if (lagged - f).abs() <= step {
                lagged
            } else if lagged > f {
                f + step
            } else {
                f - step
            }
        }))
    }
}

impl Default for Actuators {
    fn default() -> Self {
        Actuators::IDEAL
    }
}
