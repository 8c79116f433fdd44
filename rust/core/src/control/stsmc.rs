//! Super-twisting sliding mode control with trajectory planning (ST-SMC): TP-SMC's surface and
//! equivalent control with the boundary layer's switching term replaced by Levant's
//! super-twisting algorithm, a continuous second-order sliding mode.
//!
//! ```text
//! s   = e_a' + lambda e_a + k e_u                                    (eq. 21, as TP-SMC)
//! u   = Mbar (q_ref'' - lambda e_a' - k q_u') + hbar - alpha |s|^(1/2) sgn(s) + w
//! w'  = -beta sgn(s)                                                 (per actuated axis)
//! ```
//!
//! With `Mbar qdd_a + hbar = u + d` (d the unmodelled force) the surface obeys
//! `Mbar s' = -alpha |s|^(1/2) sgn(s) + w + d`: w integrates the sign, so the force is
//! continuous (no boundary layer to trade accuracy for chattering), and s and s' reach zero in
//! finite time when the disturbance's rate is bounded and the gains are large enough against
//! it (Levant 1993 gives a sufficient condition, Moreno and Osorio 2012 a Lyapunov proof).
//! Sampled every T, s stays within O(T^2) of zero (Levant 2003), where a sign law chatters
//! within O(T). The gains are forces: `alpha` in N per (m/s)^(1/2), `beta` in N/s. The preset
//! takes the common choice `alpha = 1.5 sqrt(L) M`, `beta = 1.1 L M` (Levant 2003) for a
//! disturbance rate L; it is checked in simulation, not proven (`docs/control.md`).
//!
//! Levant, A. (2003). Higher-order sliding modes, differentiation and output-feedback control.
//! International Journal of Control 76(9-10), 924-941.

use super::model_based::{ModelBasedGains, ModelBasedLaw};
use super::smc::sliding_mode_output;
use super::{check_gains, sign, ControlOutput, Measurement, SlidingModeGains};
use crate::error::Error;
use crate::model::EquationsOfMotion;
use nalgebra::Vector3;

/// The gains of ST-SMC.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SuperTwistingGains {
    /// The sliding surface (TP-SMC's).
    pub surface: super::SlidingSurface,
    /// alpha_i, N/(m/s)^(1/2): the gain of the |s|^(1/2) sgn(s) term (each > 0).
    pub alpha: [f64; 3],
    /// beta_i, N/s: the rate at which the integral term w follows -sgn(s) (each > 0).
    pub beta: [f64; 3],
}

impl SuperTwistingGains {
    /// Our preset (the paper has no super-twisting law): TP-SMC's surface of Table 2, and
    /// `alpha = 1.5 sqrt(L) M`, `beta = 1.1 L M` for a disturbance rate `L = 0.5 m/s^3`, with
    /// M = 26 000 kg on x and y (trolley and payload) and 20 000 kg on the hoist.
    pub const STANDARD: SuperTwistingGains = SuperTwistingGains {
        surface: SlidingModeGains::PAPER.surface,
        alpha: [27_577.0, 27_577.0, 21_213.0],
        beta: [14_300.0, 14_300.0, 11_000.0],
    };

    /// Checks every gain.
    pub fn validate(&self) -> Result<(), Error> {
        self.surface.validate()?;
        check_gains(
            "alpha",
            &self.alpha,
            "each alpha must be finite and > 0 N/(m/s)^0.5",
            true,
        )?;
        check_gains("beta", &self.beta, "each beta must be finite and > 0 N/s", true)
    }
}

/// ST-SMC: tracks the planned reference; its internal state is the integral term w, N.
pub type SuperTwistingSlidingMode = ModelBasedLaw<SuperTwistingGains>;

impl ModelBasedGains for SuperTwistingGains {
    /// The integral term w, N, per actuated axis (zero at the start: the equivalent control
    /// already holds the load).
    type Internal = Vector3<f64>;

    fn validate(&self) -> Result<(), Error> {
        SuperTwistingGains::validate(self)
    }

    fn check_period(&self, period: f64) -> Result<(), Error> {
        self.surface.check_period(period)
    }

    fn initial_internal(&self) -> Vector3<f64> {
        Vector3::zeros()
    }

    fn internal_rate(&self, m: &Measurement, _: &Vector3<f64>) -> Result<Vector3<f64>, Error> {
        let s = self.surface.sliding(m);
        let b = &self.beta;
        Ok(Vector3::new(
            -b[0] * sign(s.x),
            -b[1] * sign(s.y),
            -b[2] * sign(s.z),
        ))
    }

    /// The equivalent control is TP-SMC's with no switching term; the reported gain is the
    /// super-twisting term's size at this s, `alpha |s|^(1/2)`, N.
    #[inline]
    fn output(
        &self,
        m: &Measurement,
        w: &Vector3<f64>,
        eom: &EquationsOfMotion,
    ) -> Result<ControlOutput, Error> {
        let equivalent = sliding_mode_output(&self.surface, Vector3::zeros(), 1.0, m, eom);
        let s = equivalent.sliding;
        let gain = Vector3::new(
            self.alpha[0] * libm::sqrt(s.x.abs()),
            self.alpha[1] * libm::sqrt(s.y.abs()),
            self.alpha[2] * libm::sqrt(s.z.abs()),
        );
        let twist = Vector3::new(gain.x * sign(s.x), gain.y * sign(s.y), gain.z * sign(s.z));
        Ok(ControlOutput {
            force: equivalent.force - twist + w,
            sliding: s,
            gain,
        })
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]
    use super::*;
    use crate::control::{Controller, TrajectorySlidingMode};
    use crate::params::CraneParams;
    use crate::state::{ActuatedReference, State};

    /// With w = 0 the force is TP-SMC's equivalent control minus alpha |s|^(1/2) sgn(s): checked
    /// against TP-SMC with a switching gain K = alpha |s|^(1/2) and a boundary layer far below
    /// |s| (sat = sgn there), and w enters the force one to one.
    #[test]
    fn the_force_is_the_equivalent_control_minus_the_twisting_term_plus_w() {
        let model = CraneParams::default();
        let st = SuperTwistingSlidingMode::new(SuperTwistingGains::STANDARD, model).unwrap();
        let m = crate::control::law::tests::measurement();
        let out = st.output(&m, &Vector3::zeros()).unwrap();
        let s = out.sliding;
        assert!(s.iter().all(|v| v.abs() > 1e-3), "{s:?}");
        let k = [0, 1, 2].map(|i| SuperTwistingGains::STANDARD.alpha[i] * s[i].abs().sqrt());
        let smc = TrajectorySlidingMode::new(
            SlidingModeGains {
                surface: SuperTwistingGains::STANDARD.surface,
                switching: k,
                boundary_layer: 1e-9,
            },
            model,
        )
        .unwrap();
        let reference = smc.output(&m, &()).unwrap();
        // The two differ in rounding only (sqrt in libm and std, sgn against s/mu clamped).
        assert!(
            (out.force - reference.force).amax() < 1e-9,
            "{out:?} {reference:?}"
        );
        assert_eq!(out.gain, Vector3::from(k));
        let w = Vector3::new(100.0, -200.0, 300.0);
        let shifted = st.output(&m, &w).unwrap();
        assert!((shifted.force - out.force - w).amax() < 1e-9);
    }

    #[test]
    fn w_follows_minus_beta_sign_s() {
        let st = SuperTwistingSlidingMode::new(SuperTwistingGains::STANDARD, CraneParams::default()).unwrap();
        let m = crate::control::law::tests::measurement();
        let s = st.output(&m, &Vector3::zeros()).unwrap().sliding;
        let rate = st.internal_rate(&m, &Vector3::zeros()).unwrap();
        for i in 0..3 {
            assert_eq!(rate[i], -SuperTwistingGains::STANDARD.beta[i] * s[i].signum());
        }
    }

    #[test]
    fn bad_gains_are_named() {
        let mut g = SuperTwistingGains::STANDARD;
        g.beta[1] = 0.0;
        assert!(matches!(
            SuperTwistingSlidingMode::new(g, CraneParams::default()),
            Err(Error::InvalidParameter { name: "beta", .. })
        ));
        let mut g = SuperTwistingGains::STANDARD;
        g.alpha[0] = f64::NAN;
        assert!(matches!(
            SuperTwistingSlidingMode::new(g, CraneParams::default()),
            Err(Error::InvalidParameter { name: "alpha", .. })
        ));
    }

    /// The integral term is the unmodelled force: a controller that believes in a 20 t payload
    /// holding 24 t (still water, held at the start) settles with the hoist at its reference and
    /// w_l = -(24 - 20) t g, the gravity its model misses, while the surface is reached again.
    #[test]
    fn w_converges_to_minus_the_unmodelled_force() {
        use crate::closed_loop::{ClosedLoopConfig, ControlTiming, SampledStepper};
        use crate::disturbance::Disturbances;
        use crate::signal::{ReferenceSource, Signal};
        let model = CraneParams::default();
        let plant =
            CraneParams::new(model.trolley_mass(), 24_000.0, model.height(), model.gravity()).unwrap();
        let start = [0.0, 0.0, 10.0];
        let hold = ActuatedReference {
            position: Vector3::from(start),
            velocity: Vector3::zeros(),
            acceleration: Vector3::zeros(),
        };
        let reference = ReferenceSource::Sampled(Signal::Constant(hold));
        let config = ClosedLoopConfig {
            dt: 1e-3,
            t0: 0.0,
            timing: ControlTiming::Sampled { every: 1 },
            motion_reference_unit: false,
        };
        let law = SuperTwistingSlidingMode::new(SuperTwistingGains::STANDARD, model).unwrap();
        let initial = State::at_rest([start[0], start[1], start[2], 0.0, 0.0]);
        let mut d = Disturbances::none();
        let mut run = SampledStepper::new(&plant, law, &config, &initial, &reference, &mut d).unwrap();
        for _ in 0..20_000 {
            run.step(&reference, &mut d).unwrap();
        }
        let missed = -(plant.payload_mass() - model.payload_mass()) * model.gravity();
        let w = *run.controller().1;
        // Achieved: w_l = -39 248 N against -39 240 N (w moves by beta T = 11 N a sample), the
        // rope 2.0e-6 m from 10 m, |s| = 4.0e-7 m/s after 20 s; the bounds are about ten times.
        assert!((w.z - missed).abs() < 100.0, "w = {w:?}, missed = {missed}");
        assert!((run.state().q[2] - 10.0).abs() < 2e-5, "l = {}", run.state().q[2]);
        assert!(
            run.control().sliding.amax() < 4e-6,
            "s = {:?}",
            run.control().sliding
        );
    }
}
