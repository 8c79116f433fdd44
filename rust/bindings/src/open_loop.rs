//! The two open-loop integrations: arrays in, arrays out, the GIL released while they run.
//!
//! Both return `(t, q, qd, u, divergence)`: `divergence` is `None` for a complete run, or a
//! dict with the core's message, the step, time and state where the run stopped; the arrays
//! then hold every state up to that one (nothing computed is dropped). The Python layer
//! turns a divergence into `SimulationDivergedError` with the partial result attached.

use crate::arrays::{array, rows, table, vector, FloatArray, Rows};
use crate::errors::{invalid, to_py};
use crate::interrupt::{run_on_caller, StopFlag};
use crate::params::PyCraneParams;
use nalgebra::Vector3;
use offshore_crane_core::open_loop::{self, Disturbances};
use offshore_crane_core::record::{Recorder, RunStatus, Sample};
use offshore_crane_core::signal::{half_step_samples, PayloadForce};
use offshore_crane_core::{ActuatedReference, Error, ReferenceSource, ShipMotion, ShipSource, Signal, State};
use pyo3::exceptions::{PyKeyboardInterrupt, PyMemoryError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PySlice};

/// What a run returns to Python.
type RunOutput<'py> = (
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Bound<'py, PyAny>,
    Option<Bound<'py, PyDict>>,
);

/// A disturbance argument: None (absent), one row (constant) or 2N + 1 half-step rows.
pub(crate) enum Sampled<const K: usize> {
    Absent,
    Constant([f64; K]),
    HalfSteps(Vec<[f64; K]>),
}

pub(crate) fn sampled<const K: usize>(
    name: &str,
    a: Option<&FloatArray<'_>>,
    steps: usize,
) -> PyResult<Sampled<K>> {
    let Some(a) = a else {
        return Ok(Sampled::Absent);
    };
    let r: Rows<K> = rows(name, a)?;
    if !r.batched {
        return Ok(Sampled::Constant(r.get(0)));
    }
    let expected = half_step_samples(steps);
    if r.len() != expected {
        return Err(invalid(format!(
            "{name} has {} rows but {steps} steps need {expected}: one sample at every half step t0 + i dt/2, i = 0..2N",
            r.len()
        )));
    }
    Ok(Sampled::HalfSteps(r.rows))
}

/// Owned disturbance samples converted to the core's types.
pub(crate) struct OwnedDisturbances {
    ship: Vec<ShipMotion>,
    force: Vec<Vector3<f64>>,
}

impl OwnedDisturbances {
    pub(crate) fn new(ship: Sampled<9>, force: Sampled<3>) -> Self {
        let ship = match ship {
            Sampled::Absent => vec![ShipMotion::STILL],
            Sampled::Constant(s) => vec![ShipMotion::from_array(s)],
            Sampled::HalfSteps(v) => v.into_iter().map(ShipMotion::from_array).collect(),
        };
        let force = match force {
            Sampled::Absent => vec![Vector3::zeros()],
            Sampled::Constant(f) => vec![Vector3::from(f)],
            Sampled::HalfSteps(v) => v.into_iter().map(Vector3::from).collect(),
        };
        OwnedDisturbances { ship, force }
    }

    /// The samples as arrays `(ship (n, 9), force (m, 3))`, one row for a constant.
    pub(crate) fn arrays<'py>(&self, py: Python<'py>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let ship = flatten(self.ship.iter().map(ShipMotion::to_array));
        let force = flatten(self.force.iter().map(|f| [f.x, f.y, f.z]));
        let shape = |n: usize, k: usize| if n == 1 { vec![k] } else { vec![n, k] };
        Ok((
            array(py, ship, &shape(self.ship.len(), 9))?,
            array(py, force, &shape(self.force.len(), 3))?,
        ))
    }

    pub(crate) fn view(&self) -> Disturbances<'_> {
        fn signal<T: Copy + Default>(v: &[T]) -> Signal<'_, T> {
            match v {
                [single] => Signal::Constant(*single),
                many => Signal::HalfSteps(many),
            }
        }
        Disturbances {
            ship: ShipSource::Sampled(signal(&self.ship)),
            payload_force: PayloadForce {
                sampled: signal(&self.force),
                parts: &mut [],
            },
        }
    }
}

pub(crate) fn time_grid(t0: f64, dt: f64, n: usize) -> Vec<f64> {
    (0..n).map(|k| t0 + k as f64 * dt).collect()
}

pub(crate) fn flatten<const K: usize>(rows: impl Iterator<Item = [f64; K]>) -> Vec<f64> {
    rows.flat_map(|r| r.into_iter()).collect()
}

/// How many of `len` recorded states a run kept, and the divergence record if it stopped
/// early; input errors become exceptions.
pub(crate) fn outcome<'py>(
    py: Python<'py>,
    len: usize,
    result: Result<(), Error>,
) -> PyResult<(usize, Option<Bound<'py, PyDict>>)> {
    match result {
        Ok(()) => Ok((len, None)),
        Err(
            e @ Error::Diverged(offshore_crane_core::Divergence {
                step, time, q, qd, ..
            }),
        ) => {
            let d = PyDict::new(py);
            d.set_item("message", e.to_string())?;
            d.set_item("step", step)?;
            d.set_item("time", time)?;
            d.set_item("q", q.to_vec())?;
            d.set_item("qd", qd.to_vec())?;
            Ok(((step + 1).min(len), Some(d)))
        }
        Err(e) => Err(to_py(e, "")),
    }
}

/// Writes the states and drive forces of an open-loop run as the rows of its output arrays
/// (reserved up front: pages are only mapped when written); stops on Ctrl-C. The buffers
/// become the numpy arrays without a copy, so that Ctrl-C's latency and a long run's memory do
/// not grow by a conversion pass (it was about 0.2 us a state, some 0.2 s for a run interrupted
/// after 1.5 M steps).
struct Collect<'a> {
    q: Vec<f64>,
    qd: Vec<f64>,
    u: Vec<f64>,
    cancel: &'a StopFlag,
}

impl<'a> Collect<'a> {
    fn new(rows: usize, cancel: &'a StopFlag) -> Result<Self, String> {
        let mut c = Collect {
            q: Vec::new(),
            qd: Vec::new(),
            u: Vec::new(),
            cancel,
        };
        c.q.try_reserve_exact(5 * rows)
            .and_then(|()| c.qd.try_reserve_exact(5 * rows))
            .and_then(|()| c.u.try_reserve_exact(3 * rows))
            .map_err(|_| {
                format!(
                    "recording {rows} states needs {:.3} GB, which could not be allocated",
                    (rows * 13 * 8) as f64 / 1e9
                )
            })?;
        Ok(c)
    }
}

impl Recorder for Collect<'_> {
    fn record(&mut self, step: usize, _time: f64, sample: &Sample) -> bool {
        self.q.extend_from_slice(&sample.state.q_array());
        self.qd.extend_from_slice(&sample.state.qd_array());
        self.u.extend_from_slice(sample.control.force.as_slice());
        !self.cancel.should_stop(step)
    }
}

/// What an open-loop run's worker returns: its rows `(q, qd, u)` and status, or a message for
/// `MemoryError`.
type Collected = Result<([Vec<f64>; 3], Result<RunStatus, Error>), String>;

/// The arrays of a collected run, or the exception: an input error, MemoryError, or the
/// KeyboardInterrupt of Ctrl-C with the partial result as ``.results[0]``.
fn collected<'py>(
    py: Python<'py>,
    t0: f64,
    dt: f64,
    executed: (Collected, Option<PyErr>),
    forces_per_step: bool,
) -> PyResult<RunOutput<'py>> {
    let (run, interrupt) = executed;
    let ([q, qd, u], status) = run.map_err(PyMemoryError::new_err)?;
    let status = status.map_err(|e| to_py(e, ""))?;
    let rows = q.len() / 5;
    let (kept, divergence) = outcome(py, rows, status.into_result())?;
    // One held force per step: the last sample has none after it.
    let forces_kept = if forces_per_step {
        kept.saturating_sub(1)
    } else {
        kept
    };
    // The buffers' first rows, as views of arrays that own them.
    let first = |values: Vec<f64>, width: usize, n: usize| -> PyResult<Bound<'py, PyAny>> {
        let written = values.len() / width;
        let all = array(py, values, &[written, width])?;
        if n == written {
            Ok(all)
        } else {
            all.get_item(PySlice::new(py, 0, n as isize, 1))
        }
    };
    let out = (
        array(py, time_grid(t0, dt, kept), &[kept])?,
        first(q, 5, kept)?,
        first(qd, 5, kept)?,
        first(u, 3, forces_kept)?,
        divergence,
    );
    match interrupt {
        None => Ok(out),
        Some(e) => {
            if e.is_instance_of::<PyKeyboardInterrupt>(py) {
                let results = pyo3::types::PyList::new(py, [out.into_pyobject(py)?])?;
                let _ = e.value(py).setattr("results", results);
            }
            Err(e)
        }
    }
}

/// Integrates the crane under given actuator forces with RK4 (see
/// ``offshore_crane.integrate.integrate_forces``).
#[pyfunction]
#[pyo3(signature = (params, q0, qd0, u, dt, ship=None, payload_force=None, t0=0.0))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn integrate_forces<'py>(
    py: Python<'py>,
    params: &PyCraneParams,
    q0: FloatArray<'py>,
    qd0: FloatArray<'py>,
    u: FloatArray<'py>,
    dt: f64,
    ship: Option<FloatArray<'py>>,
    payload_force: Option<FloatArray<'py>>,
    t0: f64,
) -> PyResult<RunOutput<'py>> {
    let initial = State::new(vector::<5>("q0", &q0)?, vector::<5>("qd0", &qd0)?);
    let u: Vec<[f64; 3]> = table("u", &u, None)?;
    let steps = u.len();
    let disturbances = OwnedDisturbances::new(
        sampled("ship", ship.as_ref(), steps)?,
        sampled("payload_force", payload_force.as_ref(), steps)?,
    );
    if !t0.is_finite() {
        return Err(invalid(format!("t0 = {t0} is not allowed: must be finite")));
    }
    let p = params.inner;
    let forces: Vec<Vector3<f64>> = u.iter().copied().map(Vector3::from).collect();
    let executed = run_on_caller(py, |cancel| {
        let mut c = Collect::new(steps + 1, cancel)?;
        let status =
            open_loop::integrate_forces_into(&p, dt, t0, &initial, &forces, &mut disturbances.view(), &mut c);
        Ok(([c.q, c.qd, c.u], status))
    })?;
    collected(py, t0, dt, executed, true)
}

/// Integrates the sway while x, y, l follow a reference exactly (see
/// ``offshore_crane.integrate.integrate_prescribed_motion``).
#[pyfunction]
#[pyo3(signature = (params, position, velocity, acceleration, dt, sway0=None, sway_rate0=None, ship=None, payload_force=None, t0=0.0))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn integrate_prescribed_motion<'py>(
    py: Python<'py>,
    params: &PyCraneParams,
    position: FloatArray<'py>,
    velocity: FloatArray<'py>,
    acceleration: FloatArray<'py>,
    dt: f64,
    sway0: Option<FloatArray<'py>>,
    sway_rate0: Option<FloatArray<'py>>,
    ship: Option<FloatArray<'py>>,
    payload_force: Option<FloatArray<'py>>,
    t0: f64,
) -> PyResult<RunOutput<'py>> {
    let position: Vec<[f64; 3]> = table("position", &position, None)?;
    let samples = position.len();
    if samples < 3 || samples % 2 == 0 {
        return Err(invalid(format!(
            "position has {samples} rows: the reference must be sampled at every half step, 2N + 1 rows for N >= 1 steps"
        )));
    }
    let steps = (samples - 1) / 2;
    let velocity: Vec<[f64; 3]> = table("velocity", &velocity, Some(samples))?;
    let acceleration: Vec<[f64; 3]> = table("acceleration", &acceleration, Some(samples))?;
    let sway0 = sway0
        .as_ref()
        .map(|a| vector::<2>("sway0", a))
        .transpose()?
        .unwrap_or([0.0; 2]);
    let sway_rate0 = sway_rate0
        .as_ref()
        .map(|a| vector::<2>("sway_rate0", a))
        .transpose()?
        .unwrap_or([0.0; 2]);
    let disturbances = OwnedDisturbances::new(
        sampled("ship", ship.as_ref(), steps)?,
        sampled("payload_force", payload_force.as_ref(), steps)?,
    );
    if !t0.is_finite() {
        return Err(invalid(format!("t0 = {t0} is not allowed: must be finite")));
    }
    let reference: Vec<ActuatedReference> = position
        .iter()
        .zip(&velocity)
        .zip(&acceleration)
        .map(|((p, v), a)| ActuatedReference {
            position: Vector3::from(*p),
            velocity: Vector3::from(*v),
            acceleration: Vector3::from(*a),
        })
        .collect();
    let p = params.inner;
    let executed = run_on_caller(py, |cancel| {
        let mut c = Collect::new(steps + 1, cancel)?;
        let status = open_loop::integrate_prescribed_motion_into(
            &p,
            dt,
            t0,
            steps,
            sway0,
            sway_rate0,
            &ReferenceSource::Sampled(Signal::HalfSteps(&reference)),
            &mut disturbances.view(),
            &mut c,
        );
        Ok(([c.q, c.qd, c.u], status))
    })?;
    collected(py, t0, dt, executed, false)
}
