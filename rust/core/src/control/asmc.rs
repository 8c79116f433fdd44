//! Adaptive sliding mode control without trajectory planning (ASMC), eqs. (33)-(37).
//!
//! ```text
//! s = q_a' + lambda (q_a - q_d) + k q_u                                   (33)
//! u = Mbar (-lambda q_a' - k q_u') + hbar - K(t) sat(s, mu)                 (34)
//! ```
//!
//! (33)-(34) are TP-SMC's surface and law with the reference held at the target q_d, so the
//! closed loop feeds ASMC a constant reference and this module reuses [`SlidingSurface`].
//!
//! The adaptive gain, per axis, as we read eqs. (35)-(37) (the paper leaves them open; see
//! `docs/control.md`):
//!
//! ```text
//! |s_i| >  eps:  dK_i/dt = gamma_i |s_i|                    (35, read as a rate: Plestan et al. 2010)
//! |s_i| <= eps:  dK_i/dt = (alpha_i |eta_i| - K_i) / tau     (36: K relaxes to alpha |eta|)
//! sigma d(eta_i)/dt + eta_i = sgn(s_i)                        (37)
//! ```
//!
//! Eq. (35) as printed, `K = gamma |s|` with `K(0) > 0`, is not a law for K(0) to be an
//! initial condition of, and a gain proportional to |s| vanishes on the surface; Plestan's
//! law grows the gain while s is outside the band. Inside, eq. (36)'s `alpha |eta|` follows
//! Utkin and Poznyak: the filtered sign eta estimates the fraction of the gain the
//! equivalent control needs, so the gain is brought to alpha |eta|. As printed, alpha = 0.5
//! would make that 0.5 N, which holds nothing; we read alpha in newtons, as a fraction of
//! the TP-SMC switching gains, and make the jump to alpha |eta| a first-order relaxation with
//! time constant tau so that K stays continuous.

use super::smc::{model_at, sliding_mode_output};
use super::{check_gains, sign, ControlOutput, Controller, Measurement, SlidingSurface};
use crate::error::Error;
use crate::integrate::OdeState;
use crate::model::EquationsOfMotion;
use crate::params::CraneParams;
use nalgebra::Vector3;

/// The parameters of the adaptive gain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveGainLaw {
    /// gamma_i, N s/m per second: growth rate of K_i per unit |s_i| outside the band.
    pub gamma: [f64; 3],
    /// eps, m/s: half-width of the band in which K relaxes instead of growing (> 0).
    pub band: f64,
    /// alpha_i, N: the gain inside the band when |eta_i| = 1 (>= 0).
    pub alpha: [f64; 3],
    /// sigma, s: time constant of the low-pass filter of sgn(s), eq. (37) (> 0).
    pub filter_time_constant: f64,
    /// tau, s: time constant with which K relaxes to alpha |eta| inside the band (> 0).
    pub relaxation_time: f64,
    /// K(0), N (each > 0).
    pub initial_gain: [f64; 3],
}

impl AdaptiveGainLaw {
    /// Table 2's gamma = (100, 100, 500), eps = 0.01, and our choices for what it leaves
    /// open: alpha = 0.5 K_TP-SMC = (2500, 4500, 1500) N, sigma = 0.05 s, tau = 0.5 s,
    /// K(0) = (1000, 1000, 1000) N.
    pub const PAPER: AdaptiveGainLaw = AdaptiveGainLaw {
        gamma: [100.0, 100.0, 500.0],
        band: 0.01,
        alpha: [2500.0, 4500.0, 1500.0],
        filter_time_constant: 0.05,
        relaxation_time: 0.5,
        initial_gain: [1000.0, 1000.0, 1000.0],
    };

    /// Checks every parameter.
    pub fn validate(&self) -> Result<(), Error> {
        check_gains("gamma", &self.gamma, "each gamma must be finite and > 0", true)?;
        check_gains("band eps", &[self.band], "must be finite and > 0 m/s", true)?;
        for &value in &self.alpha {
            if !(value.is_finite() && value >= 0.0) {
                return Err(Error::InvalidParameter {
                    name: "alpha",
                    value,
                    allowed: "each alpha must be finite and >= 0 N",
                });
            }
        }
        check_gains(
            "filter time constant sigma",
            &[self.filter_time_constant],
            "must be finite and > 0 s",
            true,
        )?;
        check_gains(
            "relaxation time tau",
            &[self.relaxation_time],
            "must be finite and > 0 s",
            true,
        )?;
        check_gains(
            "initial gain K(0)",
            &self.initial_gain,
            "each K(0) must be finite and > 0 N",
            true,
        )
    }
}

/// ASMC's internal states: the adaptive gain K and the filtered sign eta.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AsmcInternal {
    /// K(t), N.
    pub gain: Vector3<f64>,
    /// eta(t), the low-pass filtered sgn(s), in [-1, 1].
    pub eta: Vector3<f64>,
}

impl AsmcInternal {
    /// Whether the gain and eta are finite.
    pub fn is_finite(&self) -> bool {
        self.gain.iter().chain(self.eta.iter()).all(|v| v.is_finite())
    }
}

impl OdeState for AsmcInternal {
    #[inline]
    fn add_scaled(&self, k: &Self, h: f64) -> Self {
        AsmcInternal {
            gain: self.gain + k.gain * h,
            eta: self.eta + k.eta * h,
        }
    }
}

/// ASMC: sliding mode regulation to the target with an adaptive switching gain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdaptiveSlidingMode {
    surface: SlidingSurface,
    law: AdaptiveGainLaw,
    boundary_layer: f64,
    model: CraneParams,
}

impl AdaptiveSlidingMode {
    /// An ASMC with validated parameters and the model the controller uses.
    pub fn new(
        surface: SlidingSurface,
        law: AdaptiveGainLaw,
        boundary_layer: f64,
        model: CraneParams,
    ) -> Result<Self, Error> {
        surface.validate()?;
        law.validate()?;
        check_gains(
            "boundary layer mu",
            &[boundary_layer],
            "must be finite and > 0 m/s",
            true,
        )?;
        Ok(AdaptiveSlidingMode {
            surface,
            law,
            boundary_layer,
            model,
        })
    }

    /// The sliding surface of eq. (33).
    pub fn surface(&self) -> &SlidingSurface {
        &self.surface
    }

    /// The adaptive gain's parameters.
    pub fn gain_law(&self) -> &AdaptiveGainLaw {
        &self.law
    }

    /// The boundary layer mu, m/s.
    pub fn boundary_layer(&self) -> f64 {
        self.boundary_layer
    }
}

impl Controller for AdaptiveSlidingMode {
    type Internal = AsmcInternal;

    fn initial_internal(&self) -> AsmcInternal {
        AsmcInternal {
            gain: Vector3::from(self.law.initial_gain),
            eta: Vector3::zeros(),
        }
    }

    #[inline]
    fn output(&self, m: &Measurement, internal: &AsmcInternal) -> Result<ControlOutput, Error> {
        self.output_with_model(m, internal, &model_at(&self.model, m)?)
    }

    fn model(&self) -> Option<&CraneParams> {
        Some(&self.model)
    }

    #[inline]
    fn output_with_model(
        &self,
        m: &Measurement,
        internal: &AsmcInternal,
        eom: &EquationsOfMotion,
    ) -> Result<ControlOutput, Error> {
        Ok(sliding_mode_output(
            &self.surface,
            internal.gain,
            self.boundary_layer,
            m,
            eom,
        ))
    }

    fn check_period(&self, period: f64) -> Result<(), Error> {
        self.surface.check_period(period)?;
        // Forward Euler of x' = (target - x) / tau is stable for period < 2 tau (and does not
        // overshoot for period < tau); the filter sigma and the relaxation tau both qualify.
        let fastest = self.law.filter_time_constant.min(self.law.relaxation_time);
        if period < 2.0 * fastest {
            Ok(())
        } else {
            Err(Error::InvalidParameter {
                name: "ASMC control period",
                value: period,
                allowed: "must be below twice ASMC's shortest time constant (filter sigma, relaxation tau): forward Euler of its internal states is unstable beyond",
            })
        }
    }

    fn internal_rate(&self, m: &Measurement, internal: &AsmcInternal) -> Result<AsmcInternal, Error> {
        let law = &self.law;
        // Per axis: (dK/dt, d eta/dt).
        let axis = |s: f64, eta: f64, gain: f64, gamma: f64, alpha: f64| {
            let gain_rate = if s.abs() > law.band {
                gamma * s.abs()
            } else {
                (alpha * eta.abs() - gain) / law.relaxation_time
            };
            (gain_rate, (sign(s) - eta) / law.filter_time_constant)
        };
        let [s1, s2, s3]: [f64; 3] = self.surface.sliding(m).into();
        let [e1, e2, e3]: [f64; 3] = internal.eta.into();
        let [k1, k2, k3]: [f64; 3] = internal.gain.into();
        let [g1, g2, g3] = law.gamma;
        let [a1, a2, a3] = law.alpha;
        let (r1, f1) = axis(s1, e1, k1, g1, a1);
        let (r2, f2) = axis(s2, e2, k2, g2, a2);
        let (r3, f3) = axis(s3, e3, k3, g3, a3);
        Ok(AsmcInternal {
            gain: Vector3::new(r1, r2, r3),
            eta: Vector3::new(f1, f2, f3),
        })
    }
}
