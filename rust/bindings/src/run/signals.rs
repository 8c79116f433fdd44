//! A run's signals as it owns them: the reference and the ship's motion, generated in Rust or
//! sampled at the half steps by Python.

use crate::arrays::{rows, FloatArray, Rows};
use crate::errors::invalid;
use crate::sources::{PyRopeScheduledQuintic, PyShapedQuintic};
use nalgebra::Vector3;
use offshore_crane_core::signal::half_step_samples;
use offshore_crane_core::signal::harmonic::Harmonic;
use offshore_crane_core::signal::reference::ShapedQuintic;
use offshore_crane_core::signal::scheduled::RopeScheduledQuintic;
use offshore_crane_core::{ActuatedReference, Error, ReferenceSource, ShipMotion, Signal};
use pyo3::prelude::*;
use std::sync::Arc;

/// A reference as a run keeps it.
#[derive(Clone, Debug)]
pub(crate) enum OwnedReference {
    Shaped(Box<ShapedQuintic>),
    Scheduled(Arc<RopeScheduledQuintic>),
    Sampled(Arc<Vec<ActuatedReference>>),
}

impl OwnedReference {
    pub(crate) fn view(&self) -> ReferenceSource<'_> {
        match self {
            OwnedReference::Shaped(q) => ReferenceSource::Shaped(**q),
            OwnedReference::Scheduled(q) => ReferenceSource::Scheduled(q),
            OwnedReference::Sampled(v) => ReferenceSource::Sampled(signal(v)),
        }
    }

    /// Whether both give the same reference at every time (the same shaped quintic, or the
    /// same samples).
    pub(crate) fn same_as(&self, other: &OwnedReference) -> bool {
        match (self, other) {
            (OwnedReference::Shaped(a), OwnedReference::Shaped(b)) => a == b,
            (OwnedReference::Scheduled(a), OwnedReference::Scheduled(b)) => Arc::ptr_eq(a, b),
            (OwnedReference::Sampled(a), OwnedReference::Sampled(b)) => Arc::ptr_eq(a, b),
            _ => false,
        }
    }

    /// The reference at half-step index `i`, time `time` (as the view gives it, without
    /// copying the shaper).
    #[inline]
    pub(crate) fn at(&self, i: usize, time: f64) -> Result<ActuatedReference, Error> {
        match self {
            OwnedReference::Shaped(q) => Ok(q.at(time)),
            OwnedReference::Scheduled(q) => Ok(q.at(time)),
            OwnedReference::Sampled(v) => signal(v).at("reference", i),
        }
    }
}

/// The ship's motion as a run keeps it.
#[derive(Clone, Debug)]
pub(crate) enum OwnedShip {
    Waves(Arc<Vec<Harmonic<3>>>),
    Record(Arc<Vec<f64>>, Arc<Vec<ShipMotion>>),
    Sampled(Arc<Vec<ShipMotion>>),
}

/// One value for a constant signal, 2N + 1 for a sampled one.
pub(crate) fn signal<T: Copy>(v: &[T]) -> Signal<'_, T> {
    match v {
        [single] => Signal::Constant(*single),
        many => Signal::HalfSteps(many),
    }
}

/// A `(K,)` (constant) or `(2N + 1, K)` (half-step samples) array.
pub(super) fn half_steps<const K: usize>(
    name: &str,
    a: &FloatArray<'_>,
    steps: usize,
) -> PyResult<Vec<[f64; K]>> {
    let r: Rows<K> = rows(name, a)?;
    if r.batched && r.len() != half_step_samples(steps) {
        return Err(invalid(format!(
            "{name} has {} rows but {steps} steps need {}: one sample at every half step t0 + i dt/2, i = 0..2N (or one row for a constant)",
            r.len(),
            half_step_samples(steps)
        )));
    }
    Ok(r.rows)
}

pub(super) fn reference_arg(name: &str, value: &Bound<'_, PyAny>, steps: usize) -> PyResult<OwnedReference> {
    if let Ok(q) = value.cast::<PyShapedQuintic>() {
        return Ok(OwnedReference::Shaped(Box::new(q.get().inner)));
    }
    if let Ok(q) = value.cast::<PyRopeScheduledQuintic>() {
        return Ok(OwnedReference::Scheduled(Arc::clone(&q.get().inner)));
    }
    let (p, v, a): (FloatArray<'_>, FloatArray<'_>, FloatArray<'_>) = value.extract().map_err(|_| {
        invalid(format!(
            "{name} must be a ShapedQuintic, a RopeScheduledQuintic or a tuple (position, velocity, acceleration) of (3,) or (2N + 1, 3) arrays"
        ))
    })?;
    let (p, v, a) = (
        half_steps::<3>(&format!("{name} position"), &p, steps)?,
        half_steps::<3>(&format!("{name} velocity"), &v, steps)?,
        half_steps::<3>(&format!("{name} acceleration"), &a, steps)?,
    );
    if p.len() != v.len() || p.len() != a.len() {
        return Err(invalid(format!(
            "{name}: position, velocity and acceleration must all be sampled or all constant"
        )));
    }
    let rows = p
        .iter()
        .zip(&v)
        .zip(&a)
        .map(|((p, v), a)| ActuatedReference {
            position: Vector3::from(*p),
            velocity: Vector3::from(*v),
            acceleration: Vector3::from(*a),
        })
        .collect();
    Ok(OwnedReference::Sampled(Arc::new(rows)))
}
