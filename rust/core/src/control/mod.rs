//! Control laws and the interface firmware implements to be simulated.
//!
//! A controller is a continuous-time dynamic system
//!
//! ```text
//! d(internal)/dt = internal_rate(measurement, internal)
//! u              = output(measurement, internal)
//! ```
//!
//! with `Internal = ()` for static laws (TP-SMC, TP-PD), the adaptive gain and filtered sign
//! for ASMC, the integral term w for ST-SMC and the integrated tracking error for LQI. The closed loop ([`crate::closed_loop`]) either samples it like a digital
//! controller (zero-order hold, internal states advanced by forward Euler over the sample
//! period, see [`DigitalController`]) or evaluates it at every RK4 stage and integrates its
//! internal states with the plant (the continuous-time model Simulink and `solve_ivp` use).
//!
//! Each controller carries its own [`CraneParams`] (the model it believes in): the plant's
//! may differ, which is what parametric uncertainty means. It sees the ship's motion only if
//! the measurement carries it (a motion reference unit on the ship); otherwise it uses a
//! still-water model.

mod asmc;
mod delayed;
mod governor;
mod hsmc;
mod law;
mod lqi;
mod model_based;
mod mpc;
mod pd;
mod smc;
mod stsmc;

pub use asmc::{AdaptiveGainLaw, AdaptiveSlidingMode, AsmcInternal};
pub use delayed::{
    load_offset, periods_per_entry, DelayInternal, DelayedFeedbackGains, DelayedPositionFeedback,
    DELAY_ENTRIES, DELAY_STEP,
};
pub use governor::{acceleration_bounds, GovernorState, HISTORY_ENTRIES, HISTORY_STEP, MAX_LAG};
pub use hsmc::{HierarchicalGains, HierarchicalSlidingMode};
pub use law::{Gain, Law, LawInternal, LawKind, LawVisitor, MAX_INTERNAL, MAX_VALUES};
pub use lqi::{LinearQuadraticIntegral, LqiWeights, SCHEDULE_POINTS};
pub use model_based::{ModelBasedGains, ModelBasedLaw};
pub use mpc::{
    solve_axis, AxisIterates, AxisProblem, AxisSolution, ModelPredictive, MpcInternal, MpcSettings,
    HORIZON_STEPS, MAX_ITERATIONS, MPC_ROWS, WAVE_FILTER, WAVE_MEAN,
};
pub use pd::{ProportionalDerivative, ProportionalDerivativeGains};
pub use smc::{SlidingModeGains, SlidingSurface, TrajectorySlidingMode};
pub use stsmc::{SuperTwistingGains, SuperTwistingSlidingMode};

use crate::error::Error;
use crate::integrate::OdeState;
use crate::model::EquationsOfMotion;
use crate::params::CraneParams;
use crate::ship::ShipMotion;
use crate::state::{ActuatedReference, State};
use nalgebra::Vector3;

/// What a controller sees at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Measurement {
    /// Time, s.
    pub time: f64,
    /// Measured q and qd.
    pub state: State,
    /// Reference of the actuated axes [x, y, l] (position, velocity, acceleration).
    pub reference: ActuatedReference,
    /// The ship's motion if a motion reference unit measures it; `None` otherwise.
    pub ship: Option<ShipMotion>,
}

/// What a controller returns: the actuator forces and, for logging, its sliding variable and
/// the switching gain in use (zero for laws that have none).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ControlOutput {
    /// u = [fx, fy, fl], N.
    pub force: Vector3<f64>,
    /// The sliding variable s (eq. 21 or 33), m/s.
    pub sliding: Vector3<f64>,
    /// The switching gain (K of eq. 24, or ASMC's adaptive K(t)), N.
    pub gain: Vector3<f64>,
}

/// A control law, as the closed loop and firmware call it.
pub trait Controller {
    /// Internal states integrated alongside the plant (`()` for static laws).
    type Internal: OdeState + core::fmt::Debug;

    /// The internal states at the start of a run.
    fn initial_internal(&self) -> Self::Internal;

    /// The control at one measurement.
    fn output(&self, measurement: &Measurement, internal: &Self::Internal) -> Result<ControlOutput, Error>;

    /// The time derivative of the internal states.
    fn internal_rate(
        &self,
        measurement: &Measurement,
        internal: &Self::Internal,
    ) -> Result<Self::Internal, Error>;

    /// The crane model the law builds M and h of, if it uses one (the sliding mode laws do).
    fn model(&self) -> Option<&CraneParams> {
        None
    }

    /// Checks that the law can be sampled every `period` s: forward Euler of its internal
    /// states must be stable (ASMC's filter and relaxation need a period below twice their
    /// time constants). Static laws accept any period.
    fn check_period(&self, period: f64) -> Result<(), Error> {
        let _ = period;
        Ok(())
    }

    /// One sample of the law as a digital controller takes it: the output at `measurement`
    /// (from `model`, M and h of the law's own model at the measurement, when the caller built
    /// them: [`Controller::output_with_model`]), then `internal` advanced by forward Euler over
    /// `period` s. On an error `internal` is left as it was. Laws held in an enum override it
    /// to match once for the whole sample.
    #[inline]
    fn sample(
        &self,
        measurement: &Measurement,
        internal: &mut Self::Internal,
        period: f64,
        model: Option<&EquationsOfMotion>,
    ) -> Result<ControlOutput, Error> {
        let out = match model {
            Some(eom) => self.output_with_model(measurement, internal, eom)?,
            None => self.output(measurement, internal)?,
        };
        let rate = self.internal_rate(measurement, internal)?;
        *internal = internal.add_scaled(&rate, period);
        Ok(out)
    }

    /// [`Controller::sample`] for a caller that samples a copy of the internal states and
    /// keeps it only on success ([`Law::sample_if`]): on an error `internal` may be left partly
    /// advanced, which spares a law whose states are large (the MPC's 2.8 kB) its own copy.
    #[inline]
    fn sample_unguarded(
        &self,
        measurement: &Measurement,
        internal: &mut Self::Internal,
        period: f64,
        model: Option<&EquationsOfMotion>,
    ) -> Result<ControlOutput, Error> {
        self.sample(measurement, internal, period, model)
    }

    /// [`Controller::output`] with M and h of the law's own model already assembled at the
    /// measured state and ship motion (`model` equal to [`Controller::model`]). The closed
    /// loop calls this when the controller's model is the plant's and it measures the ship,
    /// so that M and h are built once for both; the result is the same to the last bit.
    fn output_with_model(
        &self,
        measurement: &Measurement,
        internal: &Self::Internal,
        model: &EquationsOfMotion,
    ) -> Result<ControlOutput, Error> {
        let _ = model;
        self.output(measurement, internal)
    }
}

/// No controller: no force, no internal states (the environments' stepper when the agent's
/// action is the whole force). `Some(law)` is the law.
impl<C: Controller> Controller for Option<C> {
    type Internal = Option<C::Internal>;

    fn initial_internal(&self) -> Self::Internal {
        self.as_ref().map(Controller::initial_internal)
    }

    #[inline]
    fn output(&self, m: &Measurement, internal: &Self::Internal) -> Result<ControlOutput, Error> {
        match (self, internal) {
            (Some(c), Some(i)) => c.output(m, i),
            (None, None) => Ok(ControlOutput::default()),
            _ => Err(Error::WrongInternalState { law: "optional" }),
        }
    }

    #[inline]
    fn internal_rate(&self, m: &Measurement, internal: &Self::Internal) -> Result<Self::Internal, Error> {
        match (self, internal) {
            (Some(c), Some(i)) => c.internal_rate(m, i).map(Some),
            (None, None) => Ok(None),
            _ => Err(Error::WrongInternalState { law: "optional" }),
        }
    }

    fn model(&self) -> Option<&CraneParams> {
        self.as_ref().and_then(Controller::model)
    }

    #[inline]
    fn sample(
        &self,
        m: &Measurement,
        internal: &mut Self::Internal,
        period: f64,
        model: Option<&EquationsOfMotion>,
    ) -> Result<ControlOutput, Error> {
        match (self, internal) {
            (Some(c), Some(i)) => c.sample(m, i, period, model),
            (None, None) => Ok(ControlOutput::default()),
            _ => Err(Error::WrongInternalState { law: "optional" }),
        }
    }

    fn check_period(&self, period: f64) -> Result<(), Error> {
        self.as_ref().map_or(Ok(()), |c| c.check_period(period))
    }

    #[inline]
    fn output_with_model(
        &self,
        m: &Measurement,
        internal: &Self::Internal,
        model: &EquationsOfMotion,
    ) -> Result<ControlOutput, Error> {
        match (self, internal) {
            (Some(c), Some(i)) => c.output_with_model(m, i, model),
            (None, None) => Ok(ControlOutput::default()),
            _ => Err(Error::WrongInternalState { law: "optional" }),
        }
    }
}

/// Internal states that may be absent (no controller): advanced only when both are there.
impl<S: OdeState> OdeState for Option<S> {
    #[inline]
    fn add_scaled(&self, k: &Self, h: f64) -> Self {
        match (self, k) {
            (Some(s), Some(r)) => Some(s.add_scaled(r, h)),
            _ => *self,
        }
    }
}

/// The empty internal state of static control laws.
impl OdeState for () {
    #[inline]
    fn add_scaled(&self, _k: &Self, _h: f64) -> Self {}
}

/// A controller run as a digital controller: `update` computes the output for a measurement
/// and advances the internal states by forward Euler over the sample period, as a control
/// computer executing the law every `period` seconds does. This is what firmware calls.
#[derive(Clone, Copy, Debug)]
pub struct DigitalController<C: Controller> {
    law: C,
    internal: C::Internal,
}

impl<C: Controller> DigitalController<C> {
    /// The law with its initial internal states.
    pub fn new(law: C) -> Self {
        let internal = law.initial_internal();
        DigitalController { law, internal }
    }

    /// One control period: the output now, then the internal states advanced by `period` s.
    pub fn update(&mut self, measurement: &Measurement, period: f64) -> Result<ControlOutput, Error> {
        self.update_if(measurement, period, |_, _| Ok(()))
    }

    /// [`DigitalController::update`] whose result `accept` may still refuse: the advanced
    /// internal states are kept only if it returns Ok, so a refused sample changes nothing.
    /// Only the internal states are copied aside, not the law (LQI's gain schedule makes a law
    /// some 480 bytes).
    pub fn update_if(
        &mut self,
        measurement: &Measurement,
        period: f64,
        accept: impl FnOnce(&ControlOutput, &C::Internal) -> Result<(), Error>,
    ) -> Result<ControlOutput, Error> {
        let mut next = self.internal;
        let out = self.law.sample(measurement, &mut next, period, None)?;
        accept(&out, &next)?;
        self.internal = next;
        Ok(out)
    }

    /// The law.
    pub fn law(&self) -> &C {
        &self.law
    }

    /// The current internal states.
    pub fn internal(&self) -> &C::Internal {
        &self.internal
    }
}

/// The boundary-layer saturation of eq. (25), componentwise: `s / mu` inside |s| <= mu,
/// `sgn(s)` outside.
#[inline]
pub fn saturate(s: &Vector3<f64>, mu: f64) -> Vector3<f64> {
    s.map(|v| {
        let r = v / mu;
        r.clamp(-1.0, 1.0)
    })
}

/// sgn(v): 1, -1, or 0 at 0 (and at NaN, which the callers' finiteness checks catch).
#[inline]
pub(crate) fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

/// Checks a vector of gains: each finite and, if `positive`, > 0.
/// The refusal of a continuous-time evaluation by a law whose state changes only at its samples
/// (the MPC's warm start, DPF's delay line).
pub(crate) const SAMPLED_ONLY: Error = Error::Unsupported {
    name: "continuous control timing",
    allowed: "the MPC and DPF run only sampled: give the run a control period (control_mode = \"sampled\")",
};

pub(crate) fn check_gains(
    name: &'static str,
    values: &[f64],
    allowed: &'static str,
    positive: bool,
) -> Result<(), Error> {
    for &value in values {
        let ok = value.is_finite() && (!positive || value > 0.0);
        if !ok {
            return Err(Error::InvalidParameter { name, value, allowed });
        }
    }
    Ok(())
}
