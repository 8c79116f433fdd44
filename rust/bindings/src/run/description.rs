//! `RunDescription`: a run as Python describes it, checked completely when it is built.

use super::execute::RunData;
use super::setup::{PyControl, PyScoring};
use super::signals::{half_steps, reference_arg, OwnedShip};
use super::{MAX_STEPS, ROW_FLOATS};
use crate::arrays::{vector, FloatArray};
use crate::errors::{invalid, to_py};
use crate::params::PyCraneParams;
use crate::sources::{PyForcePart, PyShipRecord, PyWaveMotion};
use crate::transfer::PyLanding;
use nalgebra::Vector3;
use offshore_crane_core::closed_loop::ClosedLoopConfig;
use offshore_crane_core::{ShipMotion, State};
use pyo3::exceptions::PyMemoryError;
use pyo3::prelude::*;
use std::sync::Arc;

/// One closed-loop (or open-loop) run, described for Rust to expand and execute.
///
/// Built by ``offshore_crane.runs`` from a ``Scenario``; everything is checked here, so a
/// description that exists can run. All arguments are keywords: the plant and its initial
/// state, the grid (``dt``, ``steps``, ``t0``), the control side (:class:`Control`), the
/// reference the controller tracks and the planned one the metrics use, the disturbances
/// (``ship``, ``payload_force`` samples and generated ``force_parts``), what is recorded, how
/// the run is scored (:class:`Scoring`), and a landing on a moving deck to watch
/// (:class:`Landing`: the run's status is then ``"landed"`` if it ended at the touchdown).
#[pyclass(frozen, module = "offshore_crane._core", name = "RunDescription")]
pub(crate) struct PyRunDescription {
    pub(crate) data: Arc<RunData>,
}

#[pymethods]
impl PyRunDescription {
    #[new]
    #[pyo3(signature = (
        *, label, plant, control, q0, qd0, dt, steps, t0, reference, planned, ship=None,
        payload_force=None, force_parts=Vec::new(), record_every=1, scoring, landing=None
    ))]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn new(
        label: String,
        plant: PyRef<'_, PyCraneParams>,
        control: PyRef<'_, PyControl>,
        q0: FloatArray<'_>,
        qd0: FloatArray<'_>,
        dt: f64,
        steps: u64,
        t0: f64,
        reference: Bound<'_, PyAny>,
        planned: Bound<'_, PyAny>,
        ship: Option<Bound<'_, PyAny>>,
        payload_force: Option<FloatArray<'_>>,
        force_parts: Vec<PyRef<'_, PyForcePart>>,
        record_every: usize,
        scoring: PyRef<'_, PyScoring>,
        landing: Option<PyRef<'_, PyLanding>>,
    ) -> PyResult<Self> {
        let named = |e: PyErr| -> PyErr {
            Python::attach(|py| {
                let msg = e.value(py).to_string();
                PyErr::from_type(e.get_type(py), format!("run {label:?}: {msg}"))
            })
        };
        let build = || -> PyResult<RunData> {
            if steps == 0 || steps > MAX_STEPS {
                return Err(invalid(format!(
                    "steps = {steps} is not allowed: a run has 1 to 2^36 = {MAX_STEPS} steps (about 19 hours of computing at 1 us a step)"
                )));
            }
            let steps = usize::try_from(steps)
                .map_err(|_| invalid(format!("steps = {steps} does not fit this machine")))?;
            let timing = control.checked_timing(&plant, dt)?;
            let ship = match ship {
                None => OwnedShip::Sampled(Arc::new(vec![ShipMotion::STILL])),
                Some(s) => match (s.cast::<PyWaveMotion>(), s.cast::<PyShipRecord>()) {
                    (Ok(w), _) => OwnedShip::Waves(Arc::clone(&w.get().components)),
                    (_, Ok(r)) => OwnedShip::Record(Arc::clone(&r.get().times), Arc::clone(&r.get().rows)),
                    _ => {
                        let a: FloatArray<'_> = s.extract().map_err(|_| {
                            invalid(
                                "ship must be None, a WaveMotion, a ShipRecord or a (9,) or (2N + 1, 9) array".to_string(),
                            )
                        })?;
                        let v = half_steps::<9>("ship", &a, steps)?;
                        OwnedShip::Sampled(Arc::new(v.into_iter().map(ShipMotion::from_array).collect()))
                    }
                },
            };
            let force_samples = match payload_force {
                None => vec![Vector3::zeros()],
                Some(a) => half_steps::<3>("payload_force", &a, steps)?
                    .into_iter()
                    .map(Vector3::from)
                    .collect(),
            };
            Ok(RunData {
                label: label.clone(),
                plant: plant.inner,
                controller: control.law,
                config: ClosedLoopConfig {
                    dt,
                    t0,
                    timing,
                    motion_reference_unit: control.motion_reference_unit,
                },
                initial: State::new(vector::<5>("q0", &q0)?, vector::<5>("qd0", &qd0)?),
                steps,
                reference: reference_arg("reference", &reference, steps)?,
                planned: reference_arg("planned", &planned, steps)?,
                ship,
                force_samples: Arc::new(force_samples),
                force_parts: force_parts.iter().map(|p| p.inner.clone()).collect(),
                record_every,
                metrics: scoring.inner,
                hardware: control.hardware,
                landing: landing.as_ref().map(|l| l.inner.clone()),
            })
        };
        let data = build().map_err(named)?;
        offshore_crane_core::integrate::check_step(dt)
            .and_then(|_| data.check())
            .map_err(|e| named(to_py(e, "")))?;
        let bytes = (data.recorded_rows() as u64).saturating_mul((ROW_FLOATS * 8) as u64);
        crate::memory::check(
            &format!(
                "recording {} rows ({} steps, every {})",
                data.recorded_rows(),
                data.steps,
                data.record_every
            ),
            bytes,
        )
        .map_err(|m| {
            named(PyMemoryError::new_err(format!(
                "{m}: record fewer rows (record_every) or metrics only (record_every = 0)"
            )))
        })?;
        Ok(PyRunDescription { data: Arc::new(data) })
    }

    /// The run's label (used in messages).
    #[getter]
    pub(super) fn label(&self) -> &str {
        &self.data.label
    }

    /// Number of integrator steps.
    #[getter]
    pub(super) fn steps(&self) -> usize {
        self.data.steps
    }

    /// Rows the recorded trajectory will hold (0 for metrics only).
    #[getter]
    pub(super) fn recorded_rows(&self) -> usize {
        self.data.recorded_rows()
    }
}
