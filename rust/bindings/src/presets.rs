//! The controllers' named presets (Table 2 and our documented choices), read from the core's
//! constants so that Python's defaults cannot drift from Rust's.

use offshore_crane_core::control::{AdaptiveGainLaw, ProportionalDerivativeGains, SlidingModeGains};
use pyo3::prelude::*;
use pyo3::types::PyDict;

fn sliding<'py>(py: Python<'py>, g: &SlidingModeGains) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("lambda", g.surface.lambda.to_vec())?;
    d.set_item("k1", g.surface.k1)?;
    d.set_item("k2", g.surface.k2)?;
    d.set_item("switching_gain", g.switching.to_vec())?;
    d.set_item("boundary_layer", g.boundary_layer)?;
    Ok(d)
}

fn pd<'py>(py: Python<'py>, g: &ProportionalDerivativeGains) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("kp", g.proportional.to_vec())?;
    d.set_item("kd", g.derivative.to_vec())?;
    d.set_item("ku1", g.ku1)?;
    d.set_item("ku2", g.ku2)?;
    Ok(d)
}

/// The presets: ``{"tp-smc": {...}, "tp-smc-sea-state-4": {...}, "asmc": {...}, "tp-pd-paper": {...},
/// "tp-pd-stable": {...}}``.
#[pyfunction]
pub(crate) fn controller_presets(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let out = PyDict::new(py);
    out.set_item("tp-smc", sliding(py, &SlidingModeGains::PAPER)?)?;
    out.set_item("tp-smc-sea-state-4", sliding(py, &SlidingModeGains::SEA_STATE_4)?)?;
    let asmc = sliding(py, &SlidingModeGains::PAPER)?;
    asmc.del_item("switching_gain")?;
    let law = AdaptiveGainLaw::PAPER;
    asmc.set_item("gamma", law.gamma.to_vec())?;
    asmc.set_item("band", law.band)?;
    asmc.set_item("alpha", law.alpha.to_vec())?;
    asmc.set_item("filter_time_constant", law.filter_time_constant)?;
    asmc.set_item("relaxation_time", law.relaxation_time)?;
    asmc.set_item("initial_gain", law.initial_gain.to_vec())?;
    out.set_item("asmc", asmc)?;
    out.set_item("tp-pd-paper", pd(py, &ProportionalDerivativeGains::PAPER)?)?;
    out.set_item("tp-pd-stable", pd(py, &ProportionalDerivativeGains::STABLE)?)?;
    Ok(out)
}
