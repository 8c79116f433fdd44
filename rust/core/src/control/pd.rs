//! PD control with trajectory planning (TP-PD), eq. (32):
//!
//! ```text
//! u = -k_p e_a - k_d e_a' + k_u e_u,   k_u = [[k_u1, 0], [0, k_u2], [0, 0]]
//! ```
//!
//! As printed the law has no gravity compensation: the hoist holds the load through its
//! position error (with Table 2's k_p3 = 2e7 N/m, a 20 t load hangs about 1 cm low).
//!
//! Table 2's k_u1 = k_u2 = +5e5 make the gantry-delta loop unstable on the derived model:
//! a positive delta swings the load towards -x, so feeding +k_u1 delta into fx pushes the
//! gantry away from the load and the sway grows. k_u2 = +5e5 is right for theta, which
//! swings the load towards +y. [`ProportionalDerivativeGains::STABLE`] flips the sign of
//! k_u1; `tests/test_control.py` shows both with the eigenvalues of the linearized loop.

use super::{check_gains, ControlOutput, Controller, Measurement};
use crate::error::Error;
use nalgebra::Vector3;

/// The gains of TP-PD.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProportionalDerivativeGains {
    /// k_p = diag(k_p1, k_p2, k_p3), N/m.
    pub proportional: [f64; 3],
    /// k_d = diag(k_d1, k_d2, k_d3), N s/m.
    pub derivative: [f64; 3],
    /// k_u1: lateral sway into fx, N/rad.
    pub ku1: f64,
    /// k_u2: longitudinal sway into fy, N/rad.
    pub ku2: f64,
}

impl ProportionalDerivativeGains {
    /// Table 2 as printed: k_p1 = k_p2 = k_d1 = k_d2 = 8e4, k_p3 = 2e7, k_d3 = 1e6,
    /// k_u1 = k_u2 = 5e5. Unstable on the derived model (see the module docs).
    pub const PAPER: ProportionalDerivativeGains = ProportionalDerivativeGains {
        proportional: [8e4, 8e4, 2e7],
        derivative: [8e4, 8e4, 1e6],
        ku1: 5e5,
        ku2: 5e5,
    };

    /// Table 2 with the sign of k_u1 flipped (k_u1 = -5e5): stable on the derived model.
    pub const STABLE: ProportionalDerivativeGains = ProportionalDerivativeGains {
        ku1: -5e5,
        ..ProportionalDerivativeGains::PAPER
    };

    /// Checks every gain is finite and k_p, k_d are >= 0.
    pub fn validate(&self) -> Result<(), Error> {
        for (name, values) in [("k_p", &self.proportional), ("k_d", &self.derivative)] {
            for &value in values {
                if !(value.is_finite() && value >= 0.0) {
                    return Err(Error::InvalidParameter {
                        name,
                        value,
                        allowed: "each gain must be finite and >= 0",
                    });
                }
            }
        }
        check_gains("k_u1", &[self.ku1], "must be finite", false)?;
        check_gains("k_u2", &[self.ku2], "must be finite", false)
    }
}

/// TP-PD: PD tracking of the planned reference with sway feedback (eq. 32).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ProportionalDerivative {
    gains: ProportionalDerivativeGains,
}

impl ProportionalDerivative {
    /// A TP-PD with validated gains.
    pub fn new(gains: ProportionalDerivativeGains) -> Result<Self, Error> {
        gains.validate()?;
        Ok(ProportionalDerivative { gains })
    }

    /// The gains.
    pub fn gains(&self) -> &ProportionalDerivativeGains {
        &self.gains
    }
}

impl Controller for ProportionalDerivative {
    type Internal = ();

    fn initial_internal(&self) {}

    #[inline]
    fn output(&self, m: &Measurement, _: &()) -> Result<ControlOutput, Error> {
        let [_, _, _, delta, theta] = m.state.q_array();
        let e = m.state.q.fixed_rows::<3>(0) - m.reference.position;
        let e_dot = m.state.qd.fixed_rows::<3>(0) - m.reference.velocity;
        let g = &self.gains;
        let u = -e.component_mul(&Vector3::from(g.proportional))
            - e_dot.component_mul(&Vector3::from(g.derivative))
            + Vector3::new(g.ku1 * delta, g.ku2 * theta, 0.0);
        Ok(ControlOutput {
            force: u,
            ..ControlOutput::default()
        })
    }

    fn internal_rate(&self, _: &Measurement, _: &()) -> Result<(), Error> {
        Ok(())
    }
}
