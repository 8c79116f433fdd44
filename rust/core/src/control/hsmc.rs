//! Hierarchical sliding mode control with trajectory planning (HSMC, not in the paper): the
//! anti-sway law of the crane literature that builds one surface per horizontal axis out of
//! two layers, the drive's tracking surface and the load's sway surface (Wang, Yi, Zhao and Liu
//! 2004; Qian, Yi and Zhao 2008), here on the 3-D crane with the model's full coupling.
//!
//! ```text
//! first layer:   s1_x = e_x' + c1_x e_x        s2_x =   delta' + c2 delta
//!                s1_y = e_y' + c1_y e_y        s2_y = -(theta' + c2 theta)
//! second layer:  S_x = alpha s1_x + s2_x       S_y = alpha s1_y + s2_y       S_l = e_l' + c1_l e_l
//! reaching law:  S' = -k S - eta sat(S, phi)                                  (per axis)
//! ```
//!
//! The trolley's sway surface is mirrored because a positive theta swings the load towards +y
//! where a positive delta swings it towards -x (`docs/model.md`), so one alpha serves both axes.
//! The law asks for actuated accelerations `v = [x'', y'', l'']` that give the reaching law:
//! with the sway's response to them, `[delta'', theta''] = f - K [x'', y'']`
//! ([`crate::model::EquationsOfMotion::sway_coupling`]), `S'` is affine in v, a 2x2 system for
//! x and y (`(alpha - K11) v_x - K12 v_y = ...`, `K21 v_x + (alpha + K22) v_y = ...`, its
//! determinant `(alpha + 1/l)^2` at the hanging load) and the hoist's `v_l` directly; then
//! `u = Mbar v + hbar` (eq. 10) as TP-SMC does. Linearized about the hanging load
//! (`delta'' = (x'' - g delta) / l`), the motion on S = 0 has the characteristic polynomial
//! `(1 + alpha l) s^3 + (alpha l c1 + c2) s^2 + alpha g s + alpha g c1`, stable by
//! Routh-Hurwitz exactly when alpha > 0, c1 > 0 and c2 > c1 (in this sign convention; alpha <
//! 0, the sign the references' convention would suggest, is unstable here). Both are checked
//! when the law is made, and in `tests/test_control.py` by the eigenvalues of the linearized
//! loop. `sliding` reports S (rad/s for x and
//! y, m/s for the hoist), `gain` eta.
//!
//! Wang, W., Yi, J., Zhao, D., Liu, D. (2004). Design of a stable sliding-mode controller for a
//! class of second-order underactuated systems. IEE Proc. Control Theory Appl. 151(6), 683-690.
//! Qian, D., Yi, J., Zhao, D. (2008). Hierarchical sliding mode control for a class of SIMO
//! under-actuated systems. Control and Cybernetics 37(1), 159-175.

use super::model_based::{ModelBasedGains, ModelBasedLaw};
use super::smc::check_sampled_rates;
use super::{check_gains, ControlOutput, Measurement};
use crate::error::Error;
use crate::model::EquationsOfMotion;
use nalgebra::Vector3;

/// The gains of HSMC.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HierarchicalGains {
    /// alpha, rad/m: the weight of the drive's surface in the second layer (> 0).
    pub alpha: f64,
    /// c1 of the drives' surfaces `e' + c1 e` (x, y, l), 1/s (each > 0).
    pub lambda: [f64; 3],
    /// c2 of the sway surfaces `delta' + c2 delta`, 1/s (> 0).
    pub sway_gain: f64,
    /// k of the reaching law, 1/s (each > 0).
    pub reaching_rate: [f64; 3],
    /// eta of the reaching law: rad/s^2 on x and y, m/s^2 on the hoist (each > 0).
    pub switching_gain: [f64; 3],
    /// phi of sat(S, phi): rad/s on x and y, m/s on the hoist (each > 0).
    pub boundary_layer: [f64; 3],
}

impl HierarchicalGains {
    /// Our preset (the paper has no HSMC): alpha = 0.5 rad/m, c1 = 0.3 1/s on x and y (0.8 on the
    /// hoist, TP-SMC's lambda3), c2 = 6 1/s, k = 2 1/s, eta = 0.05 and phi = 0.01. The surfaces
    /// were chosen on the linearized loop at a 9 m rope (its slowest pole at -0.37 +- 0.56i 1/s,
    /// all poles in the left half-plane from 2 to 30 m), not tuned on seas.
    pub const STANDARD: HierarchicalGains = HierarchicalGains {
        alpha: 0.5,
        lambda: [0.3, 0.3, 0.8],
        sway_gain: 6.0,
        reaching_rate: [2.0, 2.0, 2.0],
        switching_gain: [0.05, 0.05, 0.05],
        boundary_layer: [0.01, 0.01, 0.01],
    };

    /// Checks every gain.
    pub fn validate(&self) -> Result<(), Error> {
        check_gains("alpha", &[self.alpha], "must be finite and > 0 rad/m", true)?;
        check_gains(
            "lambda",
            &self.lambda,
            "each lambda must be finite and > 0 1/s",
            true,
        )?;
        check_gains("sway_gain", &[self.sway_gain], "must be finite and > 0 1/s", true)?;
        let [c1x, c1y, _] = self.lambda;
        if self.sway_gain <= c1x.max(c1y) {
            return Err(Error::InvalidParameter {
                name: "sway_gain",
                value: self.sway_gain,
                allowed: "must exceed the horizontal lambdas (c2 > c1): on the surface the loop's (1 + alpha l) s^3 + (alpha l c1 + c2) s^2 + alpha g s + alpha g c1 is stable only then",
            });
        }
        check_gains(
            "reaching_rate",
            &self.reaching_rate,
            "each must be finite and > 0 1/s",
            true,
        )?;
        check_gains(
            "switching_gain",
            &self.switching_gain,
            "each must be finite and > 0",
            true,
        )?;
        check_gains(
            "boundary_layer",
            &self.boundary_layer,
            "each must be finite and > 0",
            true,
        )
    }
}

/// HSMC: tracks the planned reference; no internal states.
pub type HierarchicalSlidingMode = ModelBasedLaw<HierarchicalGains>;

impl ModelBasedGains for HierarchicalGains {
    type Internal = ();

    fn validate(&self) -> Result<(), Error> {
        HierarchicalGains::validate(self)
    }

    /// Every first-order decay the law asks for (the drives' `e' = -c1 e`, the sway's
    /// `delta' = -c2 delta`, the reaching law's `S' = -k S`) is held by a sampled law only for
    /// rate times period below 2, as TP-SMC's lambda ([`super::SlidingSurface::check_period`]).
    fn check_period(&self, period: f64) -> Result<(), Error> {
        let allowed =
            "times the control period must be below 2 (a sampled law cannot hold a decay faster than that)";
        check_sampled_rates("lambda", &self.lambda, period, allowed)?;
        check_sampled_rates("sway_gain", &[self.sway_gain], period, allowed)?;
        check_sampled_rates("reaching_rate", &self.reaching_rate, period, allowed)
    }

    fn initial_internal(&self) {}

    fn internal_rate(&self, _: &Measurement, _: &()) -> Result<(), Error> {
        Ok(())
    }

    #[inline]
    fn output(&self, m: &Measurement, _: &(), eom: &EquationsOfMotion) -> Result<ControlOutput, Error> {
        let [_, _, _, delta, theta] = m.state.q_array();
        let [_, _, _, ddelta, dtheta] = m.state.qd_array();
        let e = m.state.q.fixed_rows::<3>(0) - m.reference.position;
        let e_dot = m.state.qd.fixed_rows::<3>(0) - m.reference.velocity;
        let a_ref = &m.reference.acceleration;
        let [c1x, c1y, c1l] = self.lambda;
        let (alpha, c2) = (self.alpha, self.sway_gain);
        let surface = Vector3::new(
            alpha * (e_dot.x + c1x * e.x) + (ddelta + c2 * delta),
            alpha * (e_dot.y + c1y * e.y) - (dtheta + c2 * theta),
            e_dot.z + c1l * e.z,
        );
        let eta = Vector3::from(self.switching_gain);
        // sat(S, phi) of eq. (25), with a boundary layer per axis.
        let sat = |s: f64, phi: f64| (s / phi).clamp(-1.0, 1.0);
        let [phi_x, phi_y, phi_l] = self.boundary_layer;
        let switching = Vector3::new(
            sat(surface.x, phi_x),
            sat(surface.y, phi_y),
            sat(surface.z, phi_l),
        );
        let reach =
            -Vector3::from(self.reaching_rate).component_mul(&surface) - eta.component_mul(&switching);
        // S_x' = alpha (x'' - x_ref'' + c1 e_x') + delta'' + c2 delta' with
        // delta'' = f_d - K11 x'' - K12 y'', and S_y' likewise with the mirrored sway.
        let (free, k) = eom.sway_coupling();
        let rhs_x = reach.x - alpha * (c1x * e_dot.x - a_ref.x) - free.x - c2 * ddelta;
        let rhs_y = reach.y - alpha * (c1y * e_dot.y - a_ref.y) + free.y + c2 * dtheta;
        let (a11, a12) = (alpha - k.m11, -k.m12);
        let (a21, a22) = (k.m21, alpha + k.m22);
        let det = a11 * a22 - a12 * a21;
        if !(det.is_finite() && det != 0.0) {
            return Err(Error::NonFiniteResult {
                name:
                    "HSMC's surface coupling (its determinant, (alpha + 1/l)^2 at the hanging load, is zero)",
            });
        }
        let v = Vector3::new(
            (rhs_x * a22 - a12 * rhs_y) / det,
            (a11 * rhs_y - a21 * rhs_x) / det,
            reach.z + a_ref.z - c1l * e_dot.z,
        );
        let act = eom.actuated();
        Ok(ControlOutput {
            force: act.mbar * v + act.hbar,
            sliding: surface,
            gain: eta,
        })
    }
}
