//! Sliding mode control with trajectory planning (TP-SMC), eqs. (20)-(26).
//!
//! ```text
//! e_a = q_a - q_ref                                     (20)
//! s   = e_a' + lambda e_a + k e_u,   k = [[k1, 0], [0, k2], [0, 0]],  e_u = [delta, theta]   (21)
//! u   = Mbar (q_ref'' - lambda e_a' - k q_u') + hbar - K sat(s, mu)                  (26)
//! ```
//!
//! `Mbar` and `hbar = Cbar_1 qd_a + Cbar_2 qd_u + Gbar` are eq. (10) evaluated with the
//! controller's own model. With `Mbar qdd_a + hbar = u` the law gives `s' = -Mbar^-1 K sat(s)`,
//! so s reaches the boundary layer |s| <= mu; on the surface the sway is coupled to the
//! tracking error through k. With eq. (2)'s angles (a positive delta swings the load towards
//! -x, a positive theta towards +y) the zero dynamics are damped only for k1 > 0 and k2 < 0:
//! linearized about the hanging load, `delta'' = (x'' - g delta) / l` and
//! `theta'' = -(y'' + g theta) / l`, and on the surface `x'' = ... - k1 delta'`,
//! `y'' = ... - k2 theta'`, which damps delta with `k1 / l` and theta with `-k2 / l`.

use super::model_based::{ModelBasedGains, ModelBasedLaw};
use super::{check_gains, saturate, ControlOutput, Measurement};
use crate::error::Error;
use crate::model::EquationsOfMotion;
use crate::params::CraneParams;
use crate::ship::ShipMotion;
use nalgebra::Vector3;

/// The sliding surface of eq. (21): `s = e_a' + lambda e_a + k e_u`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlidingSurface {
    /// lambda = diag(lambda1, lambda2, lambda3), 1/s (each > 0).
    pub lambda: [f64; 3],
    /// k1: couples the lateral sway delta into the gantry's surface, m/(s rad).
    pub k1: f64,
    /// k2: couples the longitudinal sway theta into the trolley's surface, m/(s rad).
    pub k2: f64,
}

impl SlidingSurface {
    /// Checks lambda > 0 and finite k1, k2.
    pub fn validate(&self) -> Result<(), Error> {
        check_gains(
            "lambda",
            &self.lambda,
            "each lambda must be finite and > 0 1/s",
            true,
        )?;
        check_gains("k1", &[self.k1], "must be finite", false)?;
        check_gains("k2", &[self.k2], "must be finite", false)
    }

    /// Checks that a law sampled every `period` s can hold this surface: on it each tracking
    /// error decays as `e' = -lambda e`, which a digital controller advances one held sample
    /// at a time, `e_(k+1) = (1 - lambda T) e_k` to first order, stable only for
    /// `lambda T < 2`. Necessary, not sufficient: TP-SMC at the paper's other gains diverged
    /// at lambda T = 1.98 in a 30 s run, held at 1.9, and diverged at every lambda T > 2 tried.
    pub fn check_period(&self, period: f64) -> Result<(), Error> {
        check_sampled_rates(
            "lambda",
            &self.lambda,
            period,
            "each lambda times the control period must be below 2 (a sampled law cannot hold a surface whose pole is faster than that)",
        )
    }

    /// s at a measurement.
    #[inline]
    pub fn sliding(&self, m: &Measurement) -> Vector3<f64> {
        let [_, _, _, delta, theta] = m.state.q_array();
        let q_a = m.state.q.fixed_rows::<3>(0);
        let qd_a = m.state.qd.fixed_rows::<3>(0);
        let e = q_a - m.reference.position;
        let e_dot = qd_a - m.reference.velocity;
        e_dot
            + e.component_mul(&Vector3::from(self.lambda))
            + Vector3::new(self.k1 * delta, self.k2 * theta, 0.0)
    }

    /// The actuated acceleration that keeps s constant: `q_ref'' - lambda e_a' - k q_u'`.
    #[inline]
    pub fn equivalent_acceleration(&self, m: &Measurement) -> Vector3<f64> {
        let [_, _, _, ddelta, dtheta] = m.state.qd_array();
        let e_dot = m.state.qd.fixed_rows::<3>(0) - m.reference.velocity;
        m.reference.acceleration
            - e_dot.component_mul(&Vector3::from(self.lambda))
            - Vector3::new(self.k1 * ddelta, self.k2 * dtheta, 0.0)
    }
}

/// Checks that every decay rate a sampled law asks for (`x' = -rate x`, advanced one held
/// sample at a time as `(1 - rate T) x`) is below 2 over the period T: the error names `name`.
pub(crate) fn check_sampled_rates(
    name: &'static str,
    rates: &[f64],
    period: f64,
    allowed: &'static str,
) -> Result<(), Error> {
    match rates
        .iter()
        .find(|&&r| r * period >= 2.0 || (r * period).is_nan())
    {
        None => Ok(()),
        Some(&value) => Err(Error::InvalidParameter { name, value, allowed }),
    }
}

/// Mbar v + hbar with the controller's model, at the measured state and, if measured, the
/// ship's motion (still water otherwise).
#[inline]
pub(crate) fn model_at(model: &CraneParams, m: &Measurement) -> Result<EquationsOfMotion, Error> {
    EquationsOfMotion::new(model, &m.state, &m.ship.unwrap_or(ShipMotion::STILL))
}

/// The law's model at a measurement for a sample: the caller's, if it built one (the
/// controller builds it once for the law and the rollback check), else built here into `slot`.
#[inline]
pub(crate) fn given_or_built<'a>(
    given: Option<&'a EquationsOfMotion>,
    slot: &'a mut Option<EquationsOfMotion>,
    model: &CraneParams,
    m: &Measurement,
) -> Result<&'a EquationsOfMotion, Error> {
    match given {
        Some(e) => Ok(e),
        None => Ok(slot.insert(model_at(model, m)?)),
    }
}

/// The sliding mode law of eqs. (26) and (34) with switching gain `gain`:
/// `u = Mbar (q_ref'' - lambda e' - k q_u') + hbar - K sat(s, mu)`, from M and h assembled at
/// the measurement.
#[inline]
pub(crate) fn sliding_mode_output(
    surface: &SlidingSurface,
    gain: Vector3<f64>,
    boundary_layer: f64,
    m: &Measurement,
    eom: &EquationsOfMotion,
) -> ControlOutput {
    let s = surface.sliding(m);
    let v = surface.equivalent_acceleration(m);
    let act = eom.actuated();
    ControlOutput {
        force: act.mbar * v + act.hbar - gain.component_mul(&saturate(&s, boundary_layer)),
        sliding: s,
        gain,
    }
}

/// The gains of TP-SMC.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SlidingModeGains {
    /// The sliding surface.
    pub surface: SlidingSurface,
    /// K = diag(K1, K2, K3), N (each > 0).
    pub switching: [f64; 3],
    /// The boundary layer mu of sat(s, mu), m/s (> 0).
    pub boundary_layer: f64,
}

impl SlidingModeGains {
    /// Table 2: lambda1 = lambda2 = 1.8, lambda3 = 0.8, k1 = 24, k2 = -24,
    /// K = (5000, 9000, 3000), mu = 0.01.
    pub const PAPER: SlidingModeGains = SlidingModeGains {
        surface: SlidingSurface {
            lambda: [1.8, 1.8, 0.8],
            k1: 24.0,
            k2: -24.0,
        },
        switching: [5000.0, 9000.0, 3000.0],
        boundary_layer: 0.01,
    };

    /// Table 2's law with the surface and boundary layer tuned for Sea State IV with a motion
    /// reference unit: lambda1 = 0.75, lambda2 = 0.23, lambda3 = 0.8, k1 = 18.9, k2 = -6.9,
    /// K = (5000, 9000, 3000), mu = 0.2.
    ///
    /// Found by `offshore_crane.tune` (differential evolution over 12 Sea State IV seas of the
    /// Fig. 8 experiment, peak forces held within the paper's largest peaks over 8 of them;
    /// `examples/tune_sea_state_4.toml`)
    /// and checked on 50 held-out seas, where it lowers the RMSE after arrival and both residual
    /// sways in 90 to 98 % of the seas, with lower peak forces on x and y and the same hoist peak
    /// to 0.004 % (`docs/control.md`, "A controller that beats the paper's"). The surface bandwidths below the pendulum's frequency
    /// (about 1.1 rad/s) let the trolley follow the load instead of holding it on the rolling
    /// deck, and the wide boundary layer keeps the law linear where the sea keeps s.
    pub const SEA_STATE_4: SlidingModeGains = SlidingModeGains {
        surface: SlidingSurface {
            lambda: [0.75, 0.23, 0.8],
            k1: 18.9,
            k2: -6.9,
        },
        switching: [5000.0, 9000.0, 3000.0],
        boundary_layer: 0.2,
    };

    /// Table 2's law with every gain tuned over the leaderboard's envelope (Sea States III to V,
    /// Tp -20 % to +20 %, beam to head seas, a payload belief off by up to 5 %, ropes of 4 to
    /// 16 m, a 50 ms delay in half the seas, sway noise up to 2 mrad; with a motion reference
    /// unit): lambda = (0.743, 0.364, 2.91), k1 = 14.8, k2 = -11.3, K = (3510, 10200, 18700) N,
    /// mu = 0.127.
    ///
    /// Found by `offshore_crane.tune` in two searches over 24 seas in 24 conditions of a Latin
    /// hypercube: every gain from Table 2 (the shipped `tune_envelope.toml`: the gantry's and
    /// trolley's peaks held to the starting law's, the hoist's RMSE after arrival in the
    /// objective, the hoist's K searched above the 10.3 kN of weight a 5 % belief error misses),
    /// then the horizontal surfaces' lambda1, lambda2, k1 and k2 from that result by the relative
    /// objective, every sea alike (`tune_envelope_relative.toml`); each rounded to three digits.
    /// Its record over the leaderboard's cells, on seas it was not tuned on, is in
    /// `docs/leaderboard.md`.
    pub const ENVELOPE: SlidingModeGains = SlidingModeGains {
        surface: SlidingSurface {
            lambda: [0.743, 0.364, 2.91],
            k1: 14.8,
            k2: -11.3,
        },
        switching: [3510.0, 10200.0, 18700.0],
        boundary_layer: 0.127,
    };

    /// Checks every gain.
    pub fn validate(&self) -> Result<(), Error> {
        self.surface.validate()?;
        check_gains(
            "switching gain K",
            &self.switching,
            "each K must be finite and > 0 N",
            true,
        )?;
        check_gains(
            "boundary layer mu",
            &[self.boundary_layer],
            "must be finite and > 0 m/s",
            true,
        )
    }
}

/// TP-SMC: the sliding mode controller tracking a planned reference (eq. 26), with no
/// internal states.
pub type TrajectorySlidingMode = ModelBasedLaw<SlidingModeGains>;

impl ModelBasedGains for SlidingModeGains {
    type Internal = ();

    fn validate(&self) -> Result<(), Error> {
        SlidingModeGains::validate(self)
    }

    fn check_period(&self, period: f64) -> Result<(), Error> {
        self.surface.check_period(period)
    }

    fn initial_internal(&self) {}

    fn internal_rate(&self, _: &Measurement, _: &()) -> Result<(), Error> {
        Ok(())
    }

    #[inline]
    fn output(&self, m: &Measurement, _: &(), eom: &EquationsOfMotion) -> Result<ControlOutput, Error> {
        Ok(sliding_mode_output(
            &self.surface,
            Vector3::from(self.switching),
            self.boundary_layer,
            m,
            eom,
        ))
    }
}
