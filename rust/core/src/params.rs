//! Physical parameters of the crane (the paper's Table 1).

use crate::error::Error;

/// Masses, crane height and gravity. Construct with [`CraneParams::new`], which validates;
/// the fields are private so that an invalid set cannot exist.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CraneParams {
    trolley_mass: f64,
    payload_mass: f64,
    height: f64,
    gravity: f64,
}

/// Rejects values that are NaN, infinite or not strictly positive.
pub(crate) fn positive(name: &'static str, value: f64, allowed: &'static str) -> Result<f64, Error> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Error::InvalidParameter { name, value, allowed })
    }
}

impl CraneParams {
    /// Table 1 of the paper: m_t = 6000 kg, m_p = 20000 kg, h = 10 m, g = 9.81 m/s^2.
    pub const PAPER: CraneParams = CraneParams {
        trolley_mass: 6000.0,
        payload_mass: 20000.0,
        height: 10.0,
        gravity: 9.81,
    };

    /// Validated parameters.
    ///
    /// * `trolley_mass` m_t, kg: the mass moved by both the gantry and the trolley drives
    ///   (the paper's model uses one mass for both, see `docs/model.md`);
    /// * `payload_mass` m_p, kg: container and spreader;
    /// * `height` h, m: height of the trolley rail above the ship's centre of gravity O_s;
    /// * `gravity` g, m/s^2.
    ///
    /// Each must be finite and strictly positive.
    pub fn new(trolley_mass: f64, payload_mass: f64, height: f64, gravity: f64) -> Result<Self, Error> {
        Ok(CraneParams {
            trolley_mass: positive("trolley_mass", trolley_mass, "must be finite and > 0 kg")?,
            payload_mass: positive("payload_mass", payload_mass, "must be finite and > 0 kg")?,
            height: positive("height", height, "must be finite and > 0 m")?,
            gravity: positive("gravity", gravity, "must be finite and > 0 m/s^2")?,
        })
    }

    /// m_t, kg.
    pub fn trolley_mass(&self) -> f64 {
        self.trolley_mass
    }

    /// m_p, kg.
    pub fn payload_mass(&self) -> f64 {
        self.payload_mass
    }

    /// h, m.
    pub fn height(&self) -> f64 {
        self.height
    }

    /// g, m/s^2.
    pub fn gravity(&self) -> f64 {
        self.gravity
    }

    /// m_t + m_p, kg: the mass the gantry and trolley drives accelerate.
    pub fn total_mass(&self) -> f64 {
        self.trolley_mass + self.payload_mass
    }
}

impl Default for CraneParams {
    fn default() -> Self {
        CraneParams::PAPER
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_values_are_valid() {
        let p = CraneParams::new(6000.0, 20000.0, 10.0, 9.81);
        assert_eq!(p, Ok(CraneParams::PAPER));
    }

    #[test]
    fn each_bad_value_is_named() {
        let cases = [
            (CraneParams::new(0.0, 1.0, 1.0, 1.0), "trolley_mass"),
            (CraneParams::new(1.0, -5.0, 1.0, 1.0), "payload_mass"),
            (CraneParams::new(1.0, 1.0, f64::NAN, 1.0), "height"),
            (CraneParams::new(1.0, 1.0, 1.0, f64::INFINITY), "gravity"),
        ];
        for (result, expected) in cases {
            match result {
                Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, expected),
                other => panic!("expected an error naming {expected}, got {other:?}"),
            }
        }
    }
}
