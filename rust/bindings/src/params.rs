//! `offshore_crane.CraneParams`: the core's validated parameters as a frozen Python object.

use crate::errors::to_py;
use offshore_crane_core::CraneParams;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Physical parameters of the crane (the paper's Table 1).
///
/// Parameters
/// ----------
/// trolley_mass : float
///     m_t, kg: the mass the gantry and trolley drives move besides the payload.
/// payload_mass : float
///     m_p, kg: container and spreader.
/// height : float
///     h, m: height of the trolley rail above the ship's centre of gravity.
/// gravity : float
///     g, m/s^2.
///
/// Raises
/// ------
/// InvalidInputError
///     If a value is not finite or not strictly positive.
#[pyclass(frozen, eq, module = "offshore_crane._core", name = "CraneParams")]
#[derive(Clone, PartialEq)]
pub(crate) struct PyCraneParams {
    pub(crate) inner: CraneParams,
}

#[pymethods]
impl PyCraneParams {
    #[new]
    #[pyo3(signature = (trolley_mass=6000.0, payload_mass=20000.0, height=10.0, gravity=9.81))]
    fn new(trolley_mass: f64, payload_mass: f64, height: f64, gravity: f64) -> PyResult<Self> {
        CraneParams::new(trolley_mass, payload_mass, height, gravity)
            .map(|inner| PyCraneParams { inner })
            .map_err(|e| to_py(e, ""))
    }

    /// m_t, kg.
    #[getter]
    fn trolley_mass(&self) -> f64 {
        self.inner.trolley_mass()
    }

    /// m_p, kg.
    #[getter]
    fn payload_mass(&self) -> f64 {
        self.inner.payload_mass()
    }

    /// h, m.
    #[getter]
    fn height(&self) -> f64 {
        self.inner.height()
    }

    /// g, m/s^2.
    #[getter]
    fn gravity(&self) -> f64 {
        self.inner.gravity()
    }

    /// A copy with some values changed (validated like the constructor).
    #[pyo3(signature = (*, trolley_mass=None, payload_mass=None, height=None, gravity=None))]
    fn replace(
        &self,
        trolley_mass: Option<f64>,
        payload_mass: Option<f64>,
        height: Option<f64>,
        gravity: Option<f64>,
    ) -> PyResult<Self> {
        let p = &self.inner;
        Self::new(
            trolley_mass.unwrap_or(p.trolley_mass()),
            payload_mass.unwrap_or(p.payload_mass()),
            height.unwrap_or(p.height()),
            gravity.unwrap_or(p.gravity()),
        )
    }

    /// The values as a dict of keyword arguments.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("trolley_mass", self.inner.trolley_mass())?;
        d.set_item("payload_mass", self.inner.payload_mass())?;
        d.set_item("height", self.inner.height())?;
        d.set_item("gravity", self.inner.gravity())?;
        Ok(d)
    }

    /// Equal parameters hash equally (the values' bits; -0.0 cannot occur, all are > 0).
    fn __hash__(&self) -> u64 {
        use std::hash::{Hash, Hasher};
        let p = &self.inner;
        let mut h = std::collections::hash_map::DefaultHasher::new();
        for v in [p.trolley_mass(), p.payload_mass(), p.height(), p.gravity()] {
            v.to_bits().hash(&mut h);
        }
        h.finish()
    }

    fn __getnewargs__(&self) -> (f64, f64, f64, f64) {
        let p = &self.inner;
        (p.trolley_mass(), p.payload_mass(), p.height(), p.gravity())
    }

    fn __repr__(&self) -> String {
        let p = &self.inner;
        format!(
            "CraneParams(trolley_mass={:?}, payload_mass={:?}, height={:?}, gravity={:?})",
            p.trolley_mass(),
            p.payload_mass(),
            p.height(),
            p.gravity()
        )
    }
}
