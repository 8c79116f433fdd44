//! `offshore_crane._core`: the pyo3 face of offshore-crane-core.
//!
//! This crate converts numpy arrays to the core's types and back, checks shapes, maps the
//! core's errors to Python exceptions and releases the GIL while Rust runs. It holds no
//! physics: every equation lives in `offshore-crane-core`.

mod arrays;
mod controllers;
mod env;
mod errors;
mod fmu;
mod hardware;
mod interrupt;
mod memory;
mod model;
mod open_loop;
mod params;
mod portable;
mod presets;
pub(crate) mod run;
mod simulator;
mod sources;
mod transfer;

use pyo3::prelude::*;

/// The compiled core of offshore-crane. Import from ``offshore_crane`` instead.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<params::PyCraneParams>()?;
    m.add_class::<simulator::PySimulator>()?;
    m.add("InvalidInputError", py.get_type::<errors::InvalidInputError>())?;
    m.add("SingularStateError", py.get_type::<errors::SingularStateError>())?;
    m.add(
        "SimulationDivergedError",
        py.get_type::<errors::SimulationDivergedError>(),
    )?;
    m.add_function(wrap_pyfunction!(model::accelerations, m)?)?;
    m.add_function(wrap_pyfunction!(model::mass_matrix, m)?)?;
    m.add_function(wrap_pyfunction!(model::bias_forces, m)?)?;
    m.add_function(wrap_pyfunction!(model::actuated_dynamics, m)?)?;
    m.add_function(wrap_pyfunction!(model::energy, m)?)?;
    m.add_function(wrap_pyfunction!(model::payload_position, m)?)?;
    m.add_function(wrap_pyfunction!(model::payload_velocity, m)?)?;
    m.add_function(wrap_pyfunction!(model::generalized_force, m)?)?;
    m.add_function(wrap_pyfunction!(open_loop::integrate_forces, m)?)?;
    m.add_function(wrap_pyfunction!(open_loop::integrate_prescribed_motion, m)?)?;
    m.add_class::<sources::PyWaveMotion>()?;
    m.add_class::<sources::PyShapedQuintic>()?;
    m.add_class::<sources::PyRopeScheduledQuintic>()?;
    m.add_class::<sources::PyShipRecord>()?;
    m.add_class::<sources::PyForcePart>()?;
    m.add_class::<controllers::PyLaw>()?;
    m.add_class::<hardware::PyHardware>()?;
    m.add_class::<run::PyControl>()?;
    m.add_class::<run::PyScoring>()?;
    m.add_class::<run::PyRunDescription>()?;
    m.add_class::<run::PyRunOutput>()?;
    m.add_class::<env::PyEpisode>()?;
    m.add_class::<env::PyEpisodeBatch>()?;
    m.add("MAX_STEPS", run::MAX_STEPS)?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(fmu::fmu_variables, m)?)?;
    m.add_function(wrap_pyfunction!(transfer::watch_landing, m)?)?;
    m.add_function(wrap_pyfunction!(transfer::read_motion_units, m)?)?;
    m.add_class::<transfer::PyLanding>()?;
    m.add_function(wrap_pyfunction!(fmu::fmu_archive, m)?)?;
    m.add_function(wrap_pyfunction!(fmu::fmu_binary_embedded, m)?)?;
    m.add_function(wrap_pyfunction!(memory::available_memory, m)?)?;
    m.add_function(wrap_pyfunction!(run::run_batch, m)?)?;
    m.add_class::<interrupt::PyStopRequest>()?;
    m.add_function(wrap_pyfunction!(run::check_run, m)?)?;
    m.add_function(wrap_pyfunction!(presets::controller_presets, m)?)?;
    m.add_function(wrap_pyfunction!(presets::law_presets, m)?)?;
    m.add_function(wrap_pyfunction!(controllers::controller_schema, m)?)?;
    m.add_function(wrap_pyfunction!(portable::portable_exp, m)?)?;
    m.add_function(wrap_pyfunction!(portable::portable_log, m)?)?;
    m.add_function(wrap_pyfunction!(portable::portable_sin, m)?)?;
    m.add_function(wrap_pyfunction!(portable::portable_cos, m)?)?;
    m.add_function(wrap_pyfunction!(portable::portable_tanh, m)?)?;
    m.add_function(wrap_pyfunction!(portable::portable_pow, m)?)?;
    m.add_function(wrap_pyfunction!(portable::solve_symmetric_five_band, m)?)?;
    Ok(())
}
