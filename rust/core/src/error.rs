//! The one error type of the core. Every variant names the quantity, the value and what
//! is allowed, so that a message is useful without the source at hand.

use core::fmt;

/// Why an integration stopped early. Carried by [`Error::Diverged`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DivergenceCause {
    /// The state reached a configuration where the model is singular.
    Singular {
        /// The quantity, e.g. `"rope length l"`.
        name: &'static str,
        /// Its value there, SI units.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// A computed quantity became NaN or infinite.
    NonFinite {
        /// Which quantity.
        name: &'static str,
    },
    /// A matrix that must be positive definite was not (numerically).
    NotPositiveDefinite {
        /// Which matrix.
        name: &'static str,
    },
}

/// A run's divergence: the last good step and state, and why the step after it failed. The one
/// type of both [`Error::Diverged`] (a function that fills a buffer) and
/// [`crate::record::RunStatus::Diverged`] (a run that reports its status).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Divergence {
    /// Index of the last good step (0 = the initial state).
    pub step: usize,
    /// Time of the last good state, s.
    pub time: f64,
    /// Generalized coordinates there, `[x, y, l, delta, theta]`.
    pub q: [f64; 5],
    /// Generalized velocities there.
    pub qd: [f64; 5],
    /// What went wrong in the step that followed.
    pub cause: DivergenceCause,
}

impl fmt::Display for Divergence {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let Divergence {
            step,
            time,
            q,
            qd,
            cause,
        } = self;
        write!(
            f,
            "simulation diverged after t = {time:?} s (step {step}): {cause}; last good state \
             q = [x {:?}, y {:?}, l {:?}, delta {:?}, theta {:?}], qd = [{:?}, {:?}, {:?}, {:?}, {:?}]",
            q[0], q[1], q[2], q[3], q[4], qd[0], qd[1], qd[2], qd[3], qd[4]
        )
    }
}

/// Everything that can go wrong in the core.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Error {
    /// A parameter is outside its allowed range (non-finite, non-positive, ...).
    InvalidParameter {
        /// The parameter, e.g. `"payload_mass"`.
        name: &'static str,
        /// The value given.
        value: f64,
        /// The allowed range, in words with units.
        allowed: &'static str,
    },
    /// An input vector has a component that is NaN or infinite.
    NonFiniteInput {
        /// The input, e.g. `"q"` or `"ship motion"`.
        name: &'static str,
        /// The offending component (0-based).
        component: usize,
        /// Its value.
        value: f64,
    },
    /// The state is one where the model is singular (rope length <= 0, |theta| at pi/2).
    SingularState {
        /// The quantity, e.g. `"rope length l"`.
        name: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
    /// A matrix that must be positive definite is not (numerically).
    NotPositiveDefinite {
        /// Which matrix.
        name: &'static str,
    },
    /// A result came out NaN or infinite although the inputs were finite.
    NonFiniteResult {
        /// Which result.
        name: &'static str,
    },
    /// A sampled signal or buffer does not have the length the step count requires.
    LengthMismatch {
        /// The signal or buffer.
        name: &'static str,
        /// The length required.
        expected: usize,
        /// The length given.
        found: usize,
    },
    /// A setting that is not a number is not allowed with the others (it has no value to name).
    Unsupported {
        /// The setting, e.g. `"continuous control timing"`.
        name: &'static str,
        /// What is allowed, in words.
        allowed: &'static str,
    },
    /// A law was given another law's internal states ([`crate::control::Law`]).
    WrongInternalState {
        /// The law's kind, e.g. `"asmc"`.
        law: &'static str,
    },
    /// An integration stopped: the last good state, its time, and why.
    Diverged(Divergence),
}

impl Error {
    /// Whether the error is about the caller's input (maps to `ValueError` in Python) rather
    /// than something that happened during an integration (`RuntimeError`).
    pub fn is_input_error(&self) -> bool {
        !matches!(self, Error::Diverged(_))
    }

    /// Turns an error met while stepping into [`Error::Diverged`] at the last good state.
    /// Input errors that cannot be caused by the state (bad parameters, lengths) pass through.
    pub fn diverged_at(self, step: usize, time: f64, q: [f64; 5], qd: [f64; 5]) -> Error {
        let cause = match self {
            Error::SingularState { name, value, allowed } => {
                DivergenceCause::Singular { name, value, allowed }
            }
            Error::NonFiniteInput { name, .. } | Error::NonFiniteResult { name } => {
                DivergenceCause::NonFinite { name }
            }
            Error::NotPositiveDefinite { name } => DivergenceCause::NotPositiveDefinite { name },
            other => return other,
        };
        Error::Diverged(Divergence {
            step,
            time,
            q,
            qd,
            cause,
        })
    }
}

impl fmt::Display for DivergenceCause {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DivergenceCause::Singular { name, value, allowed } => {
                write!(f, "{name} reached {value:?} ({allowed})")
            }
            DivergenceCause::NonFinite { name } => write!(f, "{name} became NaN or infinite"),
            DivergenceCause::NotPositiveDefinite { name } => {
                write!(f, "{name} lost positive definiteness")
            }
        }
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::InvalidParameter { name, value, allowed } => {
                write!(f, "{name} = {value:?} is not allowed: {allowed}")
            }
            Error::NonFiniteInput {
                name,
                component,
                value,
            } => write!(
                f,
                "{name}[{component}] = {value:?} is not allowed: every component must be finite"
            ),
            Error::SingularState { name, value, allowed } => write!(
                f,
                "{name} = {value:?} is a singular state of the model: {allowed}"
            ),
            Error::NotPositiveDefinite { name } => write!(
                f,
                "{name} is not positive definite (the model is singular at this state)"
            ),
            Error::NonFiniteResult { name } => write!(
                f,
                "{name} came out NaN or infinite from finite inputs (inputs too large for double precision, or a state too close to a singularity)"
            ),
            Error::LengthMismatch {
                name,
                expected,
                found,
            } => write!(f, "{name} has {found} samples but {expected} are required"),
            Error::Unsupported { name, allowed } => write!(f, "{name} is not allowed: {allowed}"),
            Error::WrongInternalState { law } => write!(
                f,
                "the {law} law was given another law's internal states: start them with its initial_internal()"
            ),
            Error::Diverged(d) => d.fmt(f),
        }
    }
}

#[cfg(feature = "std")]
impl std::error::Error for Error {}
