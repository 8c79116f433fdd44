//! Python exceptions, declared once, and the mapping from the core's [`Error`].

use offshore_crane_core::Error;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::PyErr;

create_exception!(
    offshore_crane,
    InvalidInputError,
    PyValueError,
    "An argument is outside what the model allows; the message names it, its value and the allowed range."
);
create_exception!(
    offshore_crane,
    SingularStateError,
    InvalidInputError,
    "A state where the model is singular: rope length <= 0, or |theta| at pi/2."
);
create_exception!(
    offshore_crane,
    SimulationDivergedError,
    PyRuntimeError,
    "An integration stopped early; `time`, `state` and `partial` hold the last good state and the result up to it."
);

/// The Python exception for a core error, its message prefixed with `context` if not empty
/// (the row of a batched call, say).
pub(crate) fn to_py(error: Error, context: &str) -> PyErr {
    let message = if context.is_empty() {
        error.to_string()
    } else {
        format!("{context}: {error}")
    };
    match error {
        Error::SingularState { .. } | Error::NotPositiveDefinite { .. } | Error::NonFiniteResult { .. } => {
            SingularStateError::new_err(message)
        }
        Error::Diverged(_) => SimulationDivergedError::new_err(message),
        Error::InvalidParameter { .. }
        | Error::NonFiniteInput { .. }
        | Error::LengthMismatch { .. }
        | Error::WrongInternalState { .. }
        | Error::Unsupported { .. } => InvalidInputError::new_err(message),
    }
}

/// The Python exception for a core error, with `time` and `state` (q and qd, shape (10,)) of
/// the last good state attached to a `SimulationDivergedError`, and `partial` (what was
/// computed up to it; None where the caller keeps it, as the step-wise Simulator does).
pub(crate) fn to_py_with_state(py: pyo3::Python<'_>, error: Error, context: &str) -> PyErr {
    let e = to_py(error, context);
    if let Error::Diverged(offshore_crane_core::Divergence { time, q, qd, .. }) = error {
        let value = e.value(py);
        let state: Vec<f64> = q.iter().chain(qd.iter()).copied().collect();
        let attach = || -> pyo3::PyResult<()> {
            use pyo3::types::PyAnyMethods;
            value.setattr("time", time)?;
            value.setattr("state", numpy::PyArray1::from_vec(py, state))?;
            value.setattr("partial", py.None())
        };
        if let Err(failed) = attach() {
            return failed;
        }
    }
    e
}

/// An [`InvalidInputError`] with a message of the bindings' own (shapes, lengths).
pub(crate) fn invalid(message: String) -> PyErr {
    InvalidInputError::new_err(message)
}
