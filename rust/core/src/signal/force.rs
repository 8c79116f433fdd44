//! Forces on the payload generated at any time (inertial frame, N): pulses (an impact), steps,
//! linearly interpolated series, and wind drag with gusts. A payload force is the sum of its
//! parts and of an optional sampled signal (for forces that only Python can compute).

use super::harmonic::HarmonicCursor;
use crate::error::Error;
use nalgebra::Vector3;

/// The shape of a pulse.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PulseShape {
    /// `F sin(pi (t - t0) / d)` during the pulse (impulse `2 F d / pi`).
    HalfSine,
    /// Constant F during the pulse (impulse `F d`).
    Rectangular,
}

/// Wind drag `F = D |U + u(t)| (U + u(t)) [cos b, sin b, 0]` with the gust `u(t)` a one-channel
/// harmonic sum and `D = rho C_d A / 2` (see `offshore_crane.forces.WindForce`).
#[derive(Debug)]
pub struct WindGust<'a> {
    /// The gust u(t), m/s.
    pub gust: HarmonicCursor<'a, 1>,
    /// Mean speed U, m/s.
    pub mean_speed: f64,
    /// D = rho C_d A / 2, N s^2 / m^2.
    pub drag_factor: f64,
    /// [cos b, sin b] of the direction the wind blows towards.
    pub direction: [f64; 2],
}

/// One part of a payload force.
// The generator carries its interpolation state inline (no allocation in no_std); one
// value per run, so its size costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum ForcePart<'a> {
    /// A pulse from `time` lasting `duration` s with peak `force`.
    Pulse {
        /// Start, s.
        time: f64,
        /// Length, s (> 0).
        duration: f64,
        /// Peak force, N.
        force: Vector3<f64>,
        /// Half-sine or rectangular.
        shape: PulseShape,
    },
    /// `force` from `time` on.
    Step {
        /// Switch-on time, s.
        time: f64,
        /// The force, N.
        force: Vector3<f64>,
    },
    /// Samples `(times[i], forces[i])`, linearly interpolated; times strictly increasing.
    Series {
        /// Sample times, s.
        times: &'a [f64],
        /// The force at each, N.
        forces: &'a [Vector3<f64>],
    },
    /// Wind with gusts.
    Wind(WindGust<'a>),
}

impl ForcePart<'_> {
    /// Checks the part's data and that it covers `[start, end]` (series do not extrapolate).
    pub fn check(&self, start: f64, end: f64) -> Result<(), Error> {
        match self {
            ForcePart::Pulse {
                time,
                duration,
                force,
                ..
            } => {
                crate::state::check_finite("pulse time", &[*time])?;
                crate::params::positive("pulse duration", *duration, "must be finite and > 0 s")?;
                crate::state::check_finite("pulse force", force.as_slice())
            }
            ForcePart::Step { time, force } => {
                crate::state::check_finite("step time", &[*time])?;
                crate::state::check_finite("step force", force.as_slice())
            }
            ForcePart::Series { times, forces } => {
                if times.len() < 2 || forces.len() != times.len() {
                    return Err(Error::LengthMismatch {
                        name: "force series",
                        expected: times.len().max(2),
                        found: forces.len(),
                    });
                }
                crate::state::check_finite("force series times", times)?;
                for f in forces.iter() {
                    crate::state::check_finite("force series", f.as_slice())?;
                }
                if times.windows(2).any(|w| matches!(w, [a, b] if b <= a)) {
                    return Err(Error::InvalidParameter {
                        name: "force series times",
                        value: f64::NAN,
                        allowed: "must be strictly increasing",
                    });
                }
                let (first, last) = (times.first().copied(), times.last().copied());
                match (first, last) {
                    (Some(a), Some(b)) if a <= start + 1e-12 && b >= end - 1e-12 => Ok(()),
                    (Some(a), _) if a > start + 1e-12 => Err(Error::InvalidParameter {
                        name: "force series start",
                        value: a,
                        allowed: "the series must cover the run (it starts after the run does)",
                    }),
                    (_, b) => Err(Error::InvalidParameter {
                        name: "force series end",
                        value: b.unwrap_or(f64::NAN),
                        allowed: "the series must cover the run (it ends before the run does)",
                    }),
                }
            }
            ForcePart::Wind(w) => {
                crate::params::positive("wind mean speed", w.mean_speed, "must be finite and > 0 m/s")?;
                crate::params::positive(
                    "wind drag factor",
                    w.drag_factor,
                    "must be finite and > 0 N s^2/m^2",
                )?;
                crate::state::check_finite("wind direction", &w.direction)
            }
        }
    }

    /// The part's force at time t.
    pub fn at(&mut self, t: f64) -> Result<Vector3<f64>, Error> {
        Ok(match self {
            ForcePart::Pulse {
                time,
                duration,
                force,
                shape,
            } => {
                let s = (t - *time) / *duration;
                if (0.0..=1.0).contains(&s) {
                    match shape {
                        PulseShape::HalfSine => *force * libm::sin(core::f64::consts::PI * s),
                        PulseShape::Rectangular => *force,
                    }
                } else {
                    Vector3::zeros()
                }
            }
            ForcePart::Step { time, force } => {
                if t >= *time {
                    *force
                } else {
                    Vector3::zeros()
                }
            }
            ForcePart::Series { times, forces } => interpolate(times, forces, t),
            ForcePart::Wind(w) => {
                let [[u, _, _]] = w.gust.at(t)?;
                let v = w.mean_speed + u;
                let drag = w.drag_factor * v.abs() * v;
                Vector3::new(drag * w.direction[0], drag * w.direction[1], 0.0)
            }
        })
    }
}

/// Linear interpolation in a series, clamped to its ends (coverage is checked beforehand).
fn interpolate(times: &[f64], forces: &[Vector3<f64>], t: f64) -> Vector3<f64> {
    let i = times.partition_point(|&x| x <= t);
    match (i.checked_sub(1), times.get(i), forces.get(i)) {
        (Some(j), Some(&t1), Some(f1)) => match (times.get(j), forces.get(j)) {
            (Some(&t0), Some(f0)) => f0 + (f1 - f0) * ((t - t0) / (t1 - t0)),
            _ => *f1,
        },
        (None, _, Some(f)) => *f,
        _ => forces.last().copied().unwrap_or_else(Vector3::zeros),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pulse_step_and_series() {
        let mut pulse = ForcePart::Pulse {
            time: 1.0,
            duration: 0.5,
            force: Vector3::new(0.0, 2.0, 0.0),
            shape: PulseShape::HalfSine,
        };
        assert_eq!(pulse.at(0.99).unwrap(), Vector3::zeros());
        assert!((pulse.at(1.25).unwrap().y - 2.0).abs() < 1e-15);
        let mut step = ForcePart::Step {
            time: 2.0,
            force: Vector3::new(1.0, 0.0, 0.0),
        };
        assert_eq!(step.at(1.999).unwrap(), Vector3::zeros());
        assert_eq!(step.at(2.0).unwrap().x, 1.0);
        let times = [0.0, 1.0, 3.0];
        let forces = [
            Vector3::zeros(),
            Vector3::new(2.0, 0.0, 0.0),
            Vector3::new(0.0, 0.0, 4.0),
        ];
        let mut series = ForcePart::Series {
            times: &times,
            forces: &forces,
        };
        assert!((series.at(0.5).unwrap().x - 1.0).abs() < 1e-15);
        assert!((series.at(2.0).unwrap() - Vector3::new(1.0, 0.0, 2.0)).norm() < 1e-15);
        assert_eq!(series.at(3.0).unwrap(), Vector3::new(0.0, 0.0, 4.0));
        assert!(series.check(0.0, 3.0).is_ok());
        assert!(series.check(0.0, 3.5).is_err());
        assert!(series.check(-0.5, 3.0).is_err());
    }
}
