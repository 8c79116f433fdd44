//! A run's controller, hardware and timing, parsed from Python and checked together.

use crate::controllers::parse_controller;
use crate::errors::{invalid, to_py};
use crate::params::PyCraneParams;
use offshore_crane_core::closed_loop::ControlTiming;
use offshore_crane_core::control::{Controller, Law};
use offshore_crane_core::hardware::Hardware;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// A run's controller, hardware and timing, parsed and checked together: the law against its
/// sample period, the hardware against the plant and the step, and what needs a controller.
pub(super) fn parsed_setup(
    controller: Option<&Bound<'_, PyDict>>,
    model: &PyCraneParams,
    plant: &PyCraneParams,
    dt: f64,
    control_every: usize,
    hardware: Option<&Bound<'_, PyDict>>,
) -> PyResult<(Option<Law>, Hardware, ControlTiming)> {
    let controller = controller
        .map(|spec| parse_controller(spec, model.inner))
        .transpose()?;
    let hardware = hardware
        .map(crate::hardware::parse_hardware)
        .transpose()?
        .unwrap_or(Hardware::IDEAL);
    if !hardware.is_ideal() {
        hardware
            .validate(&plant.inner, dt)
            .map_err(|e| to_py(e, "hardware"))?;
        if controller.is_none() {
            return Err(invalid(
                "hardware (sensors, delays, drives, friction) needs a controller: an open-loop run has none"
                    .to_string(),
            ));
        }
        if control_every == 0 {
            return Err(invalid(
                "hardware (sensors, delays, drives, friction) needs control_mode = 'sampled'".to_string(),
            ));
        }
    }
    let timing = match (control_every, &controller) {
        (0, Some(_)) => ControlTiming::Continuous,
        (every, _) => ControlTiming::Sampled { every: every.max(1) },
    };
    if let (Some(law), ControlTiming::Sampled { every }) = (&controller, timing) {
        law.check_period(every as f64 * dt).map_err(|e| to_py(e, ""))?;
    }
    if control_every == 0 && controller.is_none() {
        return Err(invalid(
            "control_every = 0 (continuous) needs a controller".to_string(),
        ));
    }
    Ok((controller, hardware, timing))
}

/// Checks a run's controller against its sample period and its hardware against the plant
/// and the step, without building the run (the scenario loader's check; no signal is sampled).
#[pyfunction]
#[pyo3(signature = (*, controller, model, plant, dt, control_every, hardware=None))]
pub(crate) fn check_run(
    controller: Option<Bound<'_, PyDict>>,
    model: PyRef<'_, PyCraneParams>,
    plant: PyRef<'_, PyCraneParams>,
    dt: f64,
    control_every: usize,
    hardware: Option<Bound<'_, PyDict>>,
) -> PyResult<()> {
    offshore_crane_core::integrate::check_step(dt).map_err(|e| to_py(e, ""))?;
    parsed_setup(
        controller.as_ref(),
        &model,
        &plant,
        dt,
        control_every,
        hardware.as_ref(),
    )
    .map(|_| ())
}
