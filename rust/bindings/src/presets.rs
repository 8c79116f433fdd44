//! The controllers' named presets, read from the core's law table (`Law::preset`) so that
//! Python's defaults cannot drift from Rust's.

use crate::controllers::gains_dict;
use offshore_crane_core::control::{Law, LawKind};
use offshore_crane_core::CraneParams;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Every preset of every law: ``{kind: {preset: {key: value}}}``, each kind's first preset its
/// default (see ``LawKind::presets`` in the core).
#[pyfunction]
pub(crate) fn law_presets(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let out = PyDict::new(py);
    for kind in LawKind::ALL {
        let presets = PyDict::new(py);
        for name in kind.presets() {
            let law = Law::preset(kind, name, CraneParams::default())
                .transpose()
                .map_err(|e| crate::errors::to_py(e, kind.name()))?;
            if let Some(law) = law {
                presets.set_item(*name, gains_dict(py, &law)?)?;
            }
        }
        out.set_item(kind.name(), presets)?;
    }
    Ok(out)
}

/// The presets under their older flat names: ``{"tp-smc": {...}, "tp-smc-sea-state-4": {...},
/// "asmc": {...}, "tp-pd-paper": {...}, "tp-pd-stable": {...}}`` (``law_presets`` by kind and
/// preset is the table; these are its entries named as before).
#[pyfunction]
pub(crate) fn controller_presets(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let table = law_presets(py)?;
    let out = PyDict::new(py);
    for (flat, kind, preset) in [
        ("tp-smc", "tp-smc", "paper"),
        ("tp-smc-sea-state-4", "tp-smc", "sea-state-4"),
        ("asmc", "asmc", "paper"),
        ("tp-pd-paper", "tp-pd", "paper"),
        ("tp-pd-stable", "tp-pd", "stable"),
    ] {
        let entry = table
            .get_item(kind)?
            .map(|presets| presets.get_item(preset))
            .transpose()?;
        if let Some(entry) = entry {
            out.set_item(flat, entry)?;
        }
    }
    Ok(out)
}
