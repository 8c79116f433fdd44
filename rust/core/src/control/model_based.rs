//! The laws that are their gains and a crane model: TP-SMC, ST-SMC and HSMC compute their
//! force from M and h of the controller's own model ([`CraneParams`]) at each measurement, and
//! differ only in how the gains turn M, h and the measurement into a force.
//!
//! [`ModelBasedLaw`] holds the gains and the model and implements [`Controller`] once for all
//! of them: its `output` assembles M and h at the measurement (with the measured ship motion,
//! still water otherwise) and hands them to the gains' [`ModelBasedGains::output`], so the
//! closed loop can build M and h once for the plant and the law
//! ([`Controller::output_with_model`]) and get the same bits.

use super::smc::model_at;
use super::{ControlOutput, Controller, Measurement};
use crate::error::Error;
use crate::integrate::OdeState;
use crate::model::EquationsOfMotion;
use crate::params::CraneParams;

/// What a model-based law's gains define: their checks, the law's internal states and its
/// force from M and h assembled at the measurement.
pub trait ModelBasedGains: Copy + core::fmt::Debug + PartialEq {
    /// The law's internal states (`()` for the memoryless laws).
    type Internal: OdeState + core::fmt::Debug;

    /// Checks every gain (called when the law is made).
    fn validate(&self) -> Result<(), Error>;

    /// Checks that the law can be sampled every `period` s ([`Controller::check_period`]).
    fn check_period(&self, period: f64) -> Result<(), Error>;

    /// The internal states at the start of a run.
    fn initial_internal(&self) -> Self::Internal;

    /// The time derivative of the internal states.
    fn internal_rate(&self, m: &Measurement, internal: &Self::Internal) -> Result<Self::Internal, Error>;

    /// The force at a measurement, from `eom`: M and h of the law's model there.
    fn output(
        &self,
        m: &Measurement,
        internal: &Self::Internal,
        eom: &EquationsOfMotion,
    ) -> Result<ControlOutput, Error>;
}

/// A law made of validated gains `G` and the crane model the controller believes in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModelBasedLaw<G> {
    gains: G,
    model: CraneParams,
}

impl<G: ModelBasedGains> ModelBasedLaw<G> {
    /// The law with validated gains and the model the controller uses.
    pub fn new(gains: G, model: CraneParams) -> Result<Self, Error> {
        gains.validate()?;
        Ok(ModelBasedLaw { gains, model })
    }

    /// The gains.
    pub fn gains(&self) -> &G {
        &self.gains
    }
}

impl<G: ModelBasedGains> Controller for ModelBasedLaw<G> {
    type Internal = G::Internal;

    fn initial_internal(&self) -> G::Internal {
        self.gains.initial_internal()
    }

    #[inline]
    fn output(&self, m: &Measurement, internal: &G::Internal) -> Result<ControlOutput, Error> {
        self.gains.output(m, internal, &model_at(&self.model, m)?)
    }

    #[inline]
    fn internal_rate(&self, m: &Measurement, internal: &G::Internal) -> Result<G::Internal, Error> {
        self.gains.internal_rate(m, internal)
    }

    fn model(&self) -> Option<&CraneParams> {
        Some(&self.model)
    }

    fn check_period(&self, period: f64) -> Result<(), Error> {
        self.gains.check_period(period)
    }

    #[inline]
    fn output_with_model(
        &self,
        m: &Measurement,
        internal: &G::Internal,
        eom: &EquationsOfMotion,
    ) -> Result<ControlOutput, Error> {
        self.gains.output(m, internal, eom)
    }
}
