//! Prescribed signals: what the loop reads at every RK4 stage.
//!
//! RK4 evaluates the dynamics at t_k, t_k + dt/2 and t_k + dt, so a prescribed signal (ship
//! motion, a force on the payload, a reference) is read at the half steps
//! `t_i = t_0 + (dt/2) i, i = 0, 1, ..., 2N` for N steps: index `2k` is the start of step k,
//! `2k + 1` its midpoint and `2k + 2` its end. A source is one of
//!
//! * a [`Signal`]: a constant, or samples given at every half step (a record prepared
//!   elsewhere, e.g. measured ship motion smoothed in Python);
//! * a generator evaluated at the stage time itself: the irregular sea ([`harmonic`]), the
//!   shaped quintic reference ([`reference`](mod@reference)), the rope-length scheduled
//!   shaper's reference ([`scheduled`]) and payload forces ([`force`]).
//!
//! Generators allocate nothing: their data is borrowed, and the little state they keep (the
//! sea's phasors) lives in storage the caller provides.

pub mod force;
pub mod harmonic;
pub mod measured;
/// The older name of [`measured`] (the crate's `record` module is the run's recorder).
pub use measured as record;
pub mod reference;
pub mod scheduled;
pub mod shaper;

use crate::error::Error;
use crate::ship::ShipMotion;
use crate::state::{check_finite, ActuatedReference};
use force::ForcePart;
use harmonic::HarmonicCursor;
use measured::ShipRecord;
use nalgebra::Vector3;
use reference::ShapedQuintic;
use scheduled::RopeScheduledQuintic;

/// A signal held constant or sampled at every half step.
#[derive(Clone, Copy, Debug)]
pub enum Signal<'a, T> {
    /// The same value at every time.
    Constant(T),
    /// Samples at `t_0 + i dt/2`, `i = 0..=2N`.
    HalfSteps(&'a [T]),
}

/// The number of half-step samples N steps need: 2N + 1.
pub fn half_step_samples(steps: usize) -> usize {
    2 * steps + 1
}

impl<T: Copy> Signal<'_, T> {
    /// Checks that a sampled signal covers `steps` steps.
    pub fn check(&self, name: &'static str, steps: usize) -> Result<(), Error> {
        match self {
            Signal::Constant(_) => Ok(()),
            Signal::HalfSteps(samples) => {
                let expected = half_step_samples(steps);
                if samples.len() == expected {
                    Ok(())
                } else {
                    Err(Error::LengthMismatch {
                        name,
                        expected,
                        found: samples.len(),
                    })
                }
            }
        }
    }

    /// The sample at half-step index `index`.
    pub fn at(&self, name: &'static str, index: usize) -> Result<T, Error> {
        match self {
            Signal::Constant(value) => Ok(*value),
            Signal::HalfSteps(samples) => samples.get(index).copied().ok_or(Error::LengthMismatch {
                name,
                expected: index + 1,
                found: samples.len(),
            }),
        }
    }

    /// Applies `check` to every sample (e.g. finiteness), so that bad samples are reported
    /// before an integration starts rather than as a divergence in the middle of it.
    pub fn validate_each(&self, check: impl Fn(&T) -> Result<(), Error>) -> Result<(), Error> {
        match self {
            Signal::Constant(value) => check(value),
            Signal::HalfSteps(samples) => samples.iter().try_for_each(check),
        }
    }
}

/// The ship's motion: sampled (or constant), or generated from wave components.
// The generator carries its interpolation state inline (no allocation in no_std); one
// value per run, so its size costs nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
pub enum ShipSource<'a> {
    /// A constant or half-step samples.
    Sampled(Signal<'a, ShipMotion>),
    /// Heave, roll and pitch as harmonic sums (channels 0, 1, 2), with analytic derivatives.
    Waves(HarmonicCursor<'a, 3>),
    /// A measured record with its derivatives, interpolated at the stage times.
    Record(ShipRecord<'a>),
}

impl ShipSource<'_> {
    /// A ship at rest.
    pub const STILL: ShipSource<'static> = ShipSource::Sampled(Signal::Constant(ShipMotion::STILL));

    /// Checks lengths for `steps` steps, that every given sample is finite and that a record
    /// covers `[start, end]`.
    pub fn check(&self, steps: usize, start: f64, end: f64) -> Result<(), Error> {
        match self {
            ShipSource::Sampled(s) => {
                s.check("ship motion", steps)?;
                s.validate_each(ShipMotion::validate)
            }
            ShipSource::Waves(_) => Ok(()),
            ShipSource::Record(r) => r.check(start, end),
        }
    }

    /// The motion at half-step index `index`, time `time`.
    #[inline]
    pub fn at(&mut self, index: usize, time: f64) -> Result<ShipMotion, Error> {
        match self {
            ShipSource::Sampled(s) => s.at("ship motion", index),
            ShipSource::Waves(w) => {
                // Finite by construction, not checked again: a harmonic sum's channels are
                // bounded by LARGEST_SCALE (checked when it was built) and the interpolation
                // stays orders of magnitude below overflow (`harmonic`'s module docs).
                let [z, phi, psi] = w.at(time)?;
                Ok(ShipMotion::from_array([
                    z[0], z[1], z[2], phi[0], phi[1], phi[2], psi[0], psi[1], psi[2],
                ]))
            }
            ShipSource::Record(r) => {
                let m = r.at(time);
                m.validate()?;
                Ok(m)
            }
        }
    }
}

/// The reference of the actuated axes: sampled (or constant), or the shaped quintic.
// The shaper's impulses live inline (no allocation in no_std).
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug)]
pub enum ReferenceSource<'a> {
    /// A constant or half-step samples.
    Sampled(Signal<'a, ActuatedReference>),
    /// Generated at the stage time.
    Shaped(ShapedQuintic),
    /// The rope-length scheduled shaper's reference, generated at the stage time (borrowed: its
    /// phase table is some 32 KB).
    Scheduled(&'a RopeScheduledQuintic),
}

impl ReferenceSource<'_> {
    /// Checks lengths for `steps` steps and that every given sample is finite.
    pub fn check(&self, steps: usize) -> Result<(), Error> {
        match self {
            ReferenceSource::Sampled(s) => {
                s.check("reference", steps)?;
                s.validate_each(ActuatedReference::validate)
            }
            ReferenceSource::Shaped(_) | ReferenceSource::Scheduled(_) => Ok(()),
        }
    }

    /// The reference at half-step index `index`, time `time`.
    #[inline]
    pub fn at(&self, index: usize, time: f64) -> Result<ActuatedReference, Error> {
        match self {
            ReferenceSource::Sampled(s) => s.at("reference", index),
            ReferenceSource::Shaped(q) => Ok(q.at(time)),
            ReferenceSource::Scheduled(q) => Ok(q.at(time)),
        }
    }
}

/// The force on the payload (inertial frame, N): a sampled signal plus generated parts.
#[derive(Debug)]
pub struct PayloadForce<'a> {
    /// A constant or half-step samples (zero for none).
    pub sampled: Signal<'a, Vector3<f64>>,
    /// Generated parts, added to the samples.
    pub parts: &'a mut [ForcePart<'a>],
}

impl<'a> PayloadForce<'a> {
    /// No force.
    pub fn none() -> PayloadForce<'a> {
        PayloadForce {
            sampled: Signal::Constant(Vector3::zeros()),
            parts: &mut [],
        }
    }

    /// Checks the samples for `steps` steps and that every part covers `[start, end]`.
    pub fn check(&self, steps: usize, start: f64, end: f64) -> Result<(), Error> {
        self.sampled.check("payload force", steps)?;
        self.sampled
            .validate_each(|f| check_finite("payload force", f.as_slice()))?;
        self.parts.iter().try_for_each(|p| p.check(start, end))
    }

    /// The force at half-step index `index`, time `time`.
    #[inline]
    pub fn at(&mut self, index: usize, time: f64) -> Result<Vector3<f64>, Error> {
        let mut total = self.sampled.at("payload force", index)?;
        for part in self.parts.iter_mut() {
            total += part.at(time)?;
        }
        check_finite("payload force", total.as_slice())?;
        Ok(total)
    }
}
