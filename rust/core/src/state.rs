//! The crane's state and the reference of its actuated axes.

use crate::error::Error;
use nalgebra::{SVector, Vector3};

/// A vector over the generalized coordinates `[x, y, l, delta, theta]`.
pub type Vector5 = SVector<f64, 5>;

/// Generalized coordinates and velocities.
///
/// `q = [x, y, l, delta, theta]`: gantry position x (m, along the ship's x_s), trolley
/// position y (m, along y_s), rope length l (m), lateral sway delta and longitudinal sway
/// theta (rad, measured in the inertial frame; see `docs/model.md` for their signs).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct State {
    /// q.
    pub q: Vector5,
    /// dq/dt.
    pub qd: Vector5,
}

impl State {
    /// From plain arrays.
    pub fn new(q: [f64; 5], qd: [f64; 5]) -> Self {
        State {
            q: Vector5::from(q),
            qd: Vector5::from(qd),
        }
    }

    /// The crane at rest at `q`.
    pub fn at_rest(q: [f64; 5]) -> Self {
        State::new(q, [0.0; 5])
    }

    /// q as an array.
    pub fn q_array(&self) -> [f64; 5] {
        self.q.into()
    }

    /// qd as an array.
    pub fn qd_array(&self) -> [f64; 5] {
        self.qd.into()
    }

    /// Every component finite.
    pub fn validate(&self) -> Result<(), Error> {
        check_finite("q", self.q.as_slice())?;
        check_finite("qd", self.qd.as_slice())
    }
}

/// [`Error::LengthMismatch`] unless a buffer or signal `name` has the `expected` length.
pub(crate) fn expect_len(name: &'static str, found: usize, expected: usize) -> Result<(), Error> {
    if found == expected {
        Ok(())
    } else {
        Err(Error::LengthMismatch {
            name,
            expected,
            found,
        })
    }
}

/// Whether every value is finite, tested without an early exit (a fixed-size slice unrolls into
/// straight-line code: 33 instructions fewer a TP-SMC step than a search that stops at the
/// first, callgrind): `x * 0` is NaN exactly when x is infinite or NaN (else +-0), and a sum is
/// NaN when a term is.
#[inline]
fn all_finite(values: &[f64]) -> bool {
    !values.iter().fold(0.0, |sum, v| sum + v * 0.0).is_nan()
}

/// Rejects the first NaN or infinite component, naming the input and the component.
pub fn check_finite(name: &'static str, values: &[f64]) -> Result<(), Error> {
    if all_finite(values) {
        return Ok(());
    }
    match values.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        Some((component, &value)) => Err(Error::NonFiniteInput {
            name,
            component,
            value,
        }),
        None => Ok(()),
    }
}

/// A sample of the reference of the actuated axes `q_a = [x, y, l]`: position, velocity
/// and acceleration (the quintic and shaped references provide all three analytically).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ActuatedReference {
    /// [x, y, l], m.
    pub position: Vector3<f64>,
    /// d/dt [x, y, l], m/s.
    pub velocity: Vector3<f64>,
    /// d2/dt2 [x, y, l], m/s^2.
    pub acceleration: Vector3<f64>,
}

impl ActuatedReference {
    /// Every component finite.
    pub fn validate(&self) -> Result<(), Error> {
        check_finite("reference position", self.position.as_slice())?;
        check_finite("reference velocity", self.velocity.as_slice())?;
        check_finite("reference acceleration", self.acceleration.as_slice())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first non-finite component is named wherever it stands, and the largest finite
    /// values pass (their products with 0 are 0: no overflow can make the test fail them).
    #[test]
    fn check_finite_names_the_first_non_finite_component() {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for at in 0..5 {
                let mut values = [f64::MAX, -f64::MAX, 0.0, -0.0, f64::MIN_POSITIVE];
                values[at] = bad;
                let found = check_finite("v", &values).unwrap_err();
                match found {
                    Error::NonFiniteInput {
                        name,
                        component,
                        value,
                    } => {
                        assert_eq!((name, component), ("v", at));
                        assert_eq!(value.to_bits(), bad.to_bits());
                    }
                    other => panic!("{other:?}"),
                }
            }
        }
        assert_eq!(check_finite("v", &[f64::MAX; 7]), Ok(()));
        assert_eq!(check_finite("v", &[]), Ok(()));
    }
}
