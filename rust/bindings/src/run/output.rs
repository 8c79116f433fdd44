//! `RunOutput`: what a run produced, handed to numpy without copying.

use super::execute::{Outcome, RunData};
use crate::arrays::array;
use crate::errors::to_py;
use offshore_crane_core::metrics::Metrics;
use offshore_crane_core::record::{RunStatus, Sample};
use offshore_crane_core::Error;
use pyo3::exceptions::{PyKeyboardInterrupt, PyMemoryError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// What a run returned: its status, metrics, and the recorded trajectory (if asked for).
#[pyclass(frozen, module = "offshore_crane._core", name = "RunOutput")]
pub(crate) struct PyRunOutput {
    #[pyo3(get)]
    label: String,
    /// "completed", "diverged", "stopped" or "landed" (ended at the container's touchdown).
    #[pyo3(get)]
    status: &'static str,
    /// Empty for a completed run; what happened otherwise.
    #[pyo3(get)]
    message: String,
    /// For a diverged run, the cause ("rope length l reached ..."); else None.
    #[pyo3(get)]
    reason: Option<String>,
    /// The last recorded step and its time (the last good state for a diverged run).
    #[pyo3(get)]
    last_step: usize,
    #[pyo3(get)]
    last_time: f64,
    last_q: [f64; 5],
    last_qd: [f64; 5],
    #[pyo3(get)]
    metrics: Py<PyDict>,
    #[pyo3(get)]
    t: Py<PyAny>,
    #[pyo3(get)]
    q: Py<PyAny>,
    #[pyo3(get)]
    qd: Py<PyAny>,
    #[pyo3(get)]
    u: Py<PyAny>,
    /// The force the drives applied over the step from each recorded time, N (the command
    /// itself with ideal hardware).
    #[pyo3(get)]
    applied: Py<PyAny>,
    #[pyo3(get)]
    sliding: Py<PyAny>,
    #[pyo3(get)]
    gain: Py<PyAny>,
    /// With a landing: the first touchdown (a dict of ``transfer.Touchdown``'s fields) or None.
    #[pyo3(get)]
    touchdown: Option<Py<PyDict>>,
    /// With a landing held after touchdown: when the box left the deck again, s, or None.
    #[pyo3(get)]
    relift_time: Option<f64>,
    /// With a landing held after touchdown: the touchdown after a re-lift (a bounce) or None.
    #[pyo3(get)]
    recontact: Option<Py<PyDict>>,
    /// Whether the run had a landing to watch.
    #[pyo3(get)]
    watched_landing: bool,
}

#[pymethods]
impl PyRunOutput {
    /// q at the last recorded step.
    #[getter]
    pub(super) fn last_q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(py, self.last_q.to_vec(), &[5])
    }

    /// qd at the last recorded step.
    #[getter]
    pub(super) fn last_qd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(py, self.last_qd.to_vec(), &[5])
    }

    pub(super) fn __repr__(&self) -> String {
        format!(
            "RunOutput(label={:?}, status={:?}, last_time={:?})",
            self.label, self.status, self.last_time
        )
    }
}

pub(super) fn to_python(py: Python<'_>, data: &RunData, outcome: Outcome) -> PyResult<PyRunOutput> {
    let Outcome {
        status,
        metrics,
        trajectory: tr,
        last,
        landing,
    } = outcome;
    let (last_step, last_time, last_sample) = last.unwrap_or((0, data.config.t0, Sample::default()));
    let (name, message, reason) = match status {
        RunStatus::Completed => ("completed", String::new(), None),
        RunStatus::Stopped { step, time } if landing.as_ref().is_some_and(|(_, landed)| *landed) => (
            "landed",
            format!("ended at t = {time:.6} s (step {step}): the container touched down in this step"),
            None,
        ),
        RunStatus::Stopped { step, time } => (
            "stopped",
            format!("stopped after t = {time:?} s (step {step}): interrupted"),
            None,
        ),
        RunStatus::Diverged(d) => ("diverged", d.to_string(), Some(d.cause.to_string())),
    };
    let d = PyDict::new(py);
    for (k, v) in Metrics::NAMES.iter().zip(metrics.values()) {
        d.set_item(*k, v)?;
    }
    let n = tr.t.len();
    let (touchdown, relift_time, recontact) = match &landing {
        Some((report, _)) => report.to_python(py)?,
        None => (None, None, None),
    };
    Ok(PyRunOutput {
        touchdown: touchdown.map(Bound::unbind),
        relift_time,
        recontact: recontact.map(Bound::unbind),
        watched_landing: landing.is_some(),
        label: data.label.clone(),
        status: name,
        message,
        reason,
        last_step,
        last_time,
        last_q: last_sample.state.q_array(),
        last_qd: last_sample.state.qd_array(),
        metrics: d.unbind(),
        t: array(py, tr.t, &[n])?.unbind(),
        q: array(py, tr.q, &[n, 5])?.unbind(),
        qd: array(py, tr.qd, &[n, 5])?.unbind(),
        u: array(py, tr.u, &[n, 3])?.unbind(),
        applied: array(py, tr.applied, &[n, 3])?.unbind(),
        sliding: array(py, tr.sliding, &[n, 3])?.unbind(),
        gain: array(py, tr.gain, &[n, 3])?.unbind(),
    })
}

pub(super) type Executed = Result<Result<Outcome, Error>, String>;

pub(super) fn finish(py: Python<'_>, data: &RunData, executed: Executed) -> PyResult<PyRunOutput> {
    match executed {
        Ok(Ok(outcome)) => to_python(py, data, outcome),
        Ok(Err(e)) => Err(to_py(e, &format!("run {:?}", data.label))),
        Err(message) => Err(PyMemoryError::new_err(format!("run {:?}: {message}", data.label))),
    }
}

/// A KeyboardInterrupt that carries what was computed (`results`).
pub(super) fn interrupted(py: Python<'_>, e: PyErr, results: Bound<'_, PyAny>) -> PyErr {
    if e.is_instance_of::<PyKeyboardInterrupt>(py) {
        let _ = e.value(py).setattr("results", results);
    }
    e
}
