//! A run's control side (law, sample period, motion reference unit, hardware) and its scoring,
//! the typed parts a `RunDescription` is built from, and their checks against the plant and
//! the step.

use crate::arrays::{vector, FloatArray};
use crate::controllers::PyLaw;
use crate::errors::{invalid, to_py};
use crate::hardware::PyHardware;
use crate::params::PyCraneParams;
use offshore_crane_core::closed_loop::ControlTiming;
use offshore_crane_core::control::{Controller, Law};
use offshore_crane_core::hardware::Hardware;
use offshore_crane_core::metrics::MetricsSpec;
use pyo3::prelude::*;

/// A run's control side.
///
/// Parameters
/// ----------
/// law : Law or None
///     The controller; None: ideal drives follow the reference exactly (open loop).
/// every : int
///     The controller is sampled every ``every`` integrator steps and its output held (0:
///     evaluated at every RK4 stage, continuous control; needs a law).
/// motion_reference_unit : bool
///     Whether the law measures the ship's motion.
/// hardware : Hardware or None
///     Drives, friction, delays and sensors between the law and the crane (None: ideal).
#[pyclass(frozen, module = "offshore_crane._core", name = "Control")]
pub(crate) struct PyControl {
    pub(super) law: Option<Law>,
    pub(super) every: usize,
    pub(super) motion_reference_unit: bool,
    pub(super) hardware: Hardware,
}

#[pymethods]
impl PyControl {
    #[new]
    #[pyo3(signature = (law, *, every, motion_reference_unit=false, hardware=None))]
    fn new(
        law: Option<PyRef<'_, PyLaw>>,
        every: usize,
        motion_reference_unit: bool,
        hardware: Option<PyRef<'_, PyHardware>>,
    ) -> PyResult<Self> {
        let law = law.map(|l| l.inner);
        let hardware = hardware.map(|h| h.inner).unwrap_or(Hardware::IDEAL);
        if !hardware.is_ideal() {
            if law.is_none() {
                return Err(invalid(
                    "hardware (sensors, delays, drives, friction) needs a controller: an open-loop run has none"
                        .to_string(),
                ));
            }
            if every == 0 {
                return Err(invalid(
                    "hardware (sensors, delays, drives, friction) needs control_mode = 'sampled'".to_string(),
                ));
            }
        }
        if every == 0 && law.is_none() {
            return Err(invalid(
                "control_every = 0 (continuous) needs a controller".to_string(),
            ));
        }
        Ok(PyControl {
            law,
            every,
            motion_reference_unit,
            hardware,
        })
    }
}

impl PyControl {
    /// The timing of the sampled loop, after checking the law against its sample period and
    /// the hardware against the plant and the step.
    pub(super) fn checked_timing(&self, plant: &PyCraneParams, dt: f64) -> PyResult<ControlTiming> {
        if !self.hardware.is_ideal() {
            self.hardware
                .validate(&plant.inner, dt)
                .map_err(|e| to_py(e, "hardware"))?;
        }
        let timing = match (self.every, &self.law) {
            (0, Some(_)) => ControlTiming::Continuous,
            (every, _) => ControlTiming::Sampled { every: every.max(1) },
        };
        if let (Some(law), ControlTiming::Sampled { every }) = (&self.law, timing) {
            law.check_period(every as f64 * dt).map_err(|e| to_py(e, ""))?;
        }
        Ok(timing)
    }
}

/// How a run is scored: the move's target and when it should arrive, and the tolerances of
/// "arrived" (the metrics' settling and residual-sway windows start there).
///
/// Parameters
/// ----------
/// target : array_like, (3,)
///     The move's end (x, y, l), m.
/// arrival_time, move_start_time : float
///     When the planned move ends and starts, s.
/// position_tolerance : float
///     m, within which a coordinate counts as arrived.
/// sway_tolerance : float
///     rad, within which a sway angle counts as settled.
#[pyclass(frozen, module = "offshore_crane._core", name = "Scoring")]
pub(crate) struct PyScoring {
    pub(super) inner: MetricsSpec,
}

#[pymethods]
impl PyScoring {
    #[new]
    #[pyo3(signature = (*, target, arrival_time, move_start_time, position_tolerance=0.05, sway_tolerance=0.01))]
    fn new(
        target: FloatArray<'_>,
        arrival_time: f64,
        move_start_time: f64,
        position_tolerance: f64,
        sway_tolerance: f64,
    ) -> PyResult<Self> {
        Ok(PyScoring {
            inner: MetricsSpec {
                target: vector::<3>("target", &target)?,
                arrival_time,
                move_start_time,
                position_tolerance,
                sway_tolerance,
            },
        })
    }
}

/// Checks a run's control side against the plant and the step without building the run (the
/// scenario loader's check; no signal is sampled).
#[pyfunction]
#[pyo3(signature = (*, control, plant, dt))]
pub(crate) fn check_run(
    control: PyRef<'_, PyControl>,
    plant: PyRef<'_, PyCraneParams>,
    dt: f64,
) -> PyResult<()> {
    offshore_crane_core::integrate::check_step(dt).map_err(|e| to_py(e, ""))?;
    control.checked_timing(&plant, dt).map(|_| ())
}
