//! The model evaluated at one state or a batch of states.
//!
//! Every function accepts one state (`q` of shape (5,)) or N states (`q` of shape (N, 5));
//! companion arguments are either one row (broadcast) or N rows. The loop over rows runs
//! in Rust with the GIL released.

use crate::arrays::{array, check_broadcast, rows, FloatArray, Rows};
use crate::errors::to_py;
use crate::params::PyCraneParams;
use nalgebra::Vector3;
use offshore_crane_core::model::{self, EquationsOfMotion};
use offshore_crane_core::{CraneParams, Error, ShipMotion, State};
use pyo3::prelude::*;

/// The per-row arguments of a model call, validated for shape and broadcasting.
struct Batch {
    q: Rows<5>,
    qd: Option<Rows<5>>,
    ship: Option<Rows<9>>,
    vector: Option<Rows<3>>,
}

impl Batch {
    fn new(
        q: &FloatArray<'_>,
        qd: Option<&FloatArray<'_>>,
        ship: Option<&FloatArray<'_>>,
        vector: Option<(&str, &FloatArray<'_>)>,
    ) -> PyResult<Self> {
        let q = rows::<5>("q", q)?;
        let (n, batched) = (q.len(), q.batched);
        let qd = qd.map(|a| rows::<5>("qd", a)).transpose()?;
        if let Some(qd) = &qd {
            if qd.batched != batched || qd.len() != n {
                return Err(crate::errors::invalid(format!(
                    "qd must have the shape of q: q has {} row(s){}, qd {} row(s){}",
                    n,
                    if batched { "" } else { " (1-D)" },
                    qd.len(),
                    if qd.batched { "" } else { " (1-D)" },
                )));
            }
        }
        let ship = ship.map(|a| rows::<9>("ship", a)).transpose()?;
        if let Some(s) = &ship {
            check_broadcast("ship", s, "q", n, batched)?;
        }
        let vector = match vector {
            Some((name, a)) => {
                let r = rows::<3>(name, a)?;
                check_broadcast(name, &r, "q", n, batched)?;
                Some(r)
            }
            None => None,
        };
        Ok(Batch { q, qd, ship, vector })
    }

    fn len(&self) -> usize {
        self.q.len()
    }

    /// The leading shape of outputs: `[]` for one state, `[N]` for a batch.
    fn lead(&self) -> Vec<usize> {
        if self.q.batched {
            vec![self.q.len()]
        } else {
            vec![]
        }
    }

    fn state(&self, i: usize) -> State {
        let qd = self.qd.as_ref().map_or([0.0; 5], |r| r.get(i));
        State::new(self.q.get(i), qd)
    }

    fn ship(&self, i: usize) -> ShipMotion {
        self.ship
            .as_ref()
            .map_or(ShipMotion::STILL, |r| ShipMotion::from_array(r.get(i)))
    }

    fn vector(&self, i: usize) -> Vector3<f64> {
        self.vector
            .as_ref()
            .map_or(Vector3::zeros(), |r| Vector3::from(r.get(i)))
    }

    /// Evaluates `f` on every row with the GIL released; errors name the row of a batch. A
    /// result that is not finite (inputs too large for double precision) is an error naming
    /// `what`, never a silent NaN or infinity.
    fn map<const K: usize, F>(&self, py: Python<'_>, what: &'static str, f: F) -> PyResult<Vec<f64>>
    where
        F: Fn(&Batch, usize) -> Result<[f64; K], Error> + Send + Sync,
    {
        let mut out: Vec<f64> = crate::memory::py_vec_with_capacity(
            &format!("the result for {} rows", self.len()),
            self.len() * K,
        )?;
        let result = py.detach(move || {
            for i in 0..self.len() {
                let row = f(self, i).map_err(|e| (i, e))?;
                if row.iter().any(|v| !v.is_finite()) {
                    return Err((i, Error::NonFiniteResult { name: what }));
                }
                out.extend_from_slice(&row);
            }
            Ok(out)
        });
        result.map_err(|(i, e): (usize, Error)| {
            let context = if self.q.batched {
                format!("row {i}")
            } else {
                String::new()
            };
            to_py(e, &context)
        })
    }
}

fn shape(lead: &[usize], tail: &[usize]) -> Vec<usize> {
    lead.iter().chain(tail).copied().collect()
}

fn eom(p: &CraneParams, b: &Batch, i: usize) -> Result<EquationsOfMotion, Error> {
    EquationsOfMotion::new(p, &b.state(i), &b.ship(i))
}

/// Generalized accelerations qdd from M(q, t) qdd + h(q, qd, t) = [fx, fy, fl, 0, 0] + J^T F.
///
/// See ``offshore_crane.model.accelerations`` for the full description.
#[pyfunction]
#[pyo3(signature = (params, q, qd, u, ship=None, payload_force=None))]
pub(crate) fn accelerations<'py>(
    py: Python<'py>,
    params: &PyCraneParams,
    q: FloatArray<'py>,
    qd: FloatArray<'py>,
    u: FloatArray<'py>,
    ship: Option<FloatArray<'py>>,
    payload_force: Option<FloatArray<'py>>,
) -> PyResult<Bound<'py, PyAny>> {
    let b = Batch::new(
        &q,
        Some(&qd),
        ship.as_ref(),
        payload_force.as_ref().map(|f| ("payload_force", f)),
    )?;
    let u = rows::<3>("u", &u)?;
    check_broadcast("u", &u, "q", b.len(), b.q.batched)?;
    let p = params.inner;
    let out = b.map::<5, _>(py, "accelerations", |b, i| {
        let qdd = model::accelerations(
            &p,
            &b.state(i),
            &Vector3::from(u.get(i)),
            &b.ship(i),
            &b.vector(i),
        )?;
        Ok(qdd.into())
    })?;
    array(py, out, &shape(&b.lead(), &[5]))
}

/// The mass matrix M(q, t) (5, 5), or (N, 5, 5) for N states.
#[pyfunction]
#[pyo3(signature = (params, q, ship=None))]
pub(crate) fn mass_matrix<'py>(
    py: Python<'py>,
    params: &PyCraneParams,
    q: FloatArray<'py>,
    ship: Option<FloatArray<'py>>,
) -> PyResult<Bound<'py, PyAny>> {
    let b = Batch::new(&q, None, ship.as_ref(), None)?;
    let p = params.inner;
    let out = b.map::<25, _>(py, "mass_matrix", |b, i| {
        // nalgebra is column-major; M is symmetric, but transpose to be explicit.
        let m = eom(&p, b, i)?.mass().transpose();
        let mut row = [0.0; 25];
        row.copy_from_slice(m.as_slice());
        Ok(row)
    })?;
    array(py, out, &shape(&b.lead(), &[5, 5]))
}

/// The vector h(q, qd, t) = C qd + G (5,), or (N, 5).
#[pyfunction]
#[pyo3(signature = (params, q, qd, ship=None))]
pub(crate) fn bias_forces<'py>(
    py: Python<'py>,
    params: &PyCraneParams,
    q: FloatArray<'py>,
    qd: FloatArray<'py>,
    ship: Option<FloatArray<'py>>,
) -> PyResult<Bound<'py, PyAny>> {
    let b = Batch::new(&q, Some(&qd), ship.as_ref(), None)?;
    let p = params.inner;
    let out = b.map::<5, _>(py, "bias_forces", |b, i| Ok(eom(&p, b, i)?.bias().into()))?;
    array(py, out, &shape(&b.lead(), &[5]))
}

/// Mbar (3, 3) and hbar (3,) of eq. (10), or (N, 3, 3) and (N, 3).
#[pyfunction]
#[pyo3(signature = (params, q, qd, ship=None))]
pub(crate) fn actuated_dynamics<'py>(
    py: Python<'py>,
    params: &PyCraneParams,
    q: FloatArray<'py>,
    qd: FloatArray<'py>,
    ship: Option<FloatArray<'py>>,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let b = Batch::new(&q, Some(&qd), ship.as_ref(), None)?;
    let p = params.inner;
    let out = b.map::<12, _>(py, "actuated_dynamics", |b, i| {
        let a = eom(&p, b, i)?.actuated();
        let mut row = [0.0; 12];
        let (m, h) = row.split_at_mut(9);
        m.copy_from_slice(a.mbar.transpose().as_slice());
        h.copy_from_slice(a.hbar.as_slice());
        Ok(row)
    })?;
    let (mut mbar, mut hbar) = (Vec::with_capacity(out.len()), Vec::with_capacity(out.len()));
    for chunk in out.chunks_exact(12) {
        let (m, h) = chunk.split_at(9);
        mbar.extend_from_slice(m);
        hbar.extend_from_slice(h);
    }
    let lead = b.lead();
    Ok((
        array(py, mbar, &shape(&lead, &[3, 3]))?,
        array(py, hbar, &shape(&lead, &[3]))?,
    ))
}

/// Mechanical energy T + V, J: a float, or (N,) for N states.
#[pyfunction]
#[pyo3(signature = (params, q, qd, ship=None))]
pub(crate) fn energy<'py>(
    py: Python<'py>,
    params: &PyCraneParams,
    q: FloatArray<'py>,
    qd: FloatArray<'py>,
    ship: Option<FloatArray<'py>>,
) -> PyResult<Bound<'py, PyAny>> {
    let b = Batch::new(&q, Some(&qd), ship.as_ref(), None)?;
    let p = params.inner;
    let out = b.map::<1, _>(py, "energy", |b, i| {
        Ok([model::energy(&p, &b.state(i), &b.ship(i))?])
    })?;
    if b.q.batched {
        array(py, out, &[b.len()])
    } else {
        Ok(out
            .first()
            .copied()
            .unwrap_or(f64::NAN)
            .into_pyobject(py)?
            .into_any())
    }
}

/// The payload's position (`velocity = false`) or velocity at every row.
fn payload_rows<'py>(
    py: Python<'py>,
    params: &PyCraneParams,
    q: &FloatArray<'py>,
    qd: Option<&FloatArray<'py>>,
    ship: Option<&FloatArray<'py>>,
    velocity: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let b = Batch::new(q, qd, ship, None)?;
    let p = params.inner;
    let what = if velocity {
        "payload_velocity"
    } else {
        "payload_position"
    };
    let out = b.map::<3, _>(py, what, |b, i| {
        let (position, rate) = model::payload_motion(&p, &b.state(i), &b.ship(i))?;
        Ok(if velocity { rate } else { position }.into())
    })?;
    array(py, out, &shape(&b.lead(), &[3]))
}

/// Payload position p_l (eq. 2) in the inertial frame, m: (3,) or (N, 3).
#[pyfunction]
#[pyo3(signature = (params, q, ship=None))]
pub(crate) fn payload_position<'py>(
    py: Python<'py>,
    params: &PyCraneParams,
    q: FloatArray<'py>,
    ship: Option<FloatArray<'py>>,
) -> PyResult<Bound<'py, PyAny>> {
    payload_rows(py, params, &q, None, ship.as_ref(), false)
}

/// Payload velocity in the inertial frame, m/s: (3,) or (N, 3).
#[pyfunction]
#[pyo3(signature = (params, q, qd, ship=None))]
pub(crate) fn payload_velocity<'py>(
    py: Python<'py>,
    params: &PyCraneParams,
    q: FloatArray<'py>,
    qd: FloatArray<'py>,
    ship: Option<FloatArray<'py>>,
) -> PyResult<Bound<'py, PyAny>> {
    payload_rows(py, params, &q, Some(&qd), ship.as_ref(), true)
}

/// Generalized force J(q)^T F of a force F (N, inertial frame) on the payload: (5,) or (N, 5).
#[pyfunction]
#[pyo3(signature = (params, q, force, ship=None))]
pub(crate) fn generalized_force<'py>(
    py: Python<'py>,
    params: &PyCraneParams,
    q: FloatArray<'py>,
    force: FloatArray<'py>,
    ship: Option<FloatArray<'py>>,
) -> PyResult<Bound<'py, PyAny>> {
    let b = Batch::new(&q, None, ship.as_ref(), Some(("force", &force)))?;
    let p = params.inner;
    let out = b.map::<5, _>(py, "generalized_force", |b, i| {
        let f = b.vector(i);
        offshore_crane_core::state::check_finite("force", f.as_slice())?;
        Ok(eom(&p, b, i)?.generalized_force(&f).into())
    })?;
    array(py, out, &shape(&b.lead(), &[5]))
}
