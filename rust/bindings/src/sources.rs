//! Descriptions of the signals a run generates for itself in Rust: the sea's motion as wave
//! components, the shaped quintic reference, and payload forces. Python builds them
//! (`offshore_crane.sea`, `.trajectory`, `.forces` call these constructors); they are checked
//! when built, shared between runs without copying, and expanded in the worker thread.

use crate::arrays::{array, rows, vector, FloatArray};
use crate::errors::{invalid, to_py};
use nalgebra::Vector3;
use offshore_crane_core::signal::force::{ForcePart, PulseShape, WindGust};
use offshore_crane_core::signal::harmonic::{CursorState, Harmonic, HarmonicCursor, HarmonicSum, PhasorSlot};
use offshore_crane_core::signal::measured::ShipRecord;
use offshore_crane_core::signal::reference::ShapedQuintic;
use offshore_crane_core::signal::scheduled::RopeScheduledQuintic;
use offshore_crane_core::{ActuatedReference, Error, ShipMotion};
use pyo3::prelude::*;
use std::sync::Arc;

/// `(N,)` frequencies and `(C, N)` real and imaginary parts as harmonic components.
fn harmonics<const C: usize>(
    what: &str,
    frequency: &FloatArray<'_>,
    real: &FloatArray<'_>,
    imag: &FloatArray<'_>,
) -> PyResult<Vec<Harmonic<C>>> {
    let w = frequency.as_array();
    let (re, im) = (real.as_array(), imag.as_array());
    let n = match w.shape() {
        [n] => *n,
        s => {
            return Err(invalid(format!(
                "{what}: frequency must have shape (N,); got {s:?}"
            )))
        }
    };
    for (name, a) in [("real", &re), ("imag", &im)] {
        if a.shape() != [C, n] {
            return Err(invalid(format!(
                "{what}: {name} must have shape ({C}, {n}) (one row per channel, one column per frequency); got {:?}",
                a.shape()
            )));
        }
    }
    let mut out = Vec::with_capacity(n);
    for (j, omega) in w.iter().enumerate() {
        let mut weight = [[0.0; 2]; C];
        for (c, slot) in weight.iter_mut().enumerate() {
            let at = [c, j];
            let get =
                |a: &numpy::ndarray::ArrayViewD<'_, f64>| a.get(at.as_slice()).copied().unwrap_or(f64::NAN);
            *slot = [get(&re), get(&im)];
        }
        out.push(Harmonic {
            omega: *omega,
            weight,
        });
    }
    HarmonicSum::new(&out).map_err(|e| to_py(e, what))?;
    Ok(out)
}

/// Times as a 1-D float array.
fn times(name: &str, t: &FloatArray<'_>) -> PyResult<Vec<f64>> {
    let view = t.as_array();
    if view.ndim() > 1 {
        return Err(invalid(format!(
            "{name} must be a 1-D array of times; got shape {:?}",
            view.shape()
        )));
    }
    let out: Vec<f64> = view.iter().copied().collect();
    if let Some(bad) = out.iter().find(|v| !v.is_finite()) {
        return Err(invalid(format!(
            "{name} = {bad:?} is not allowed: times must be finite"
        )));
    }
    Ok(out)
}

/// The ship's heave, roll and pitch in an irregular sea, generated in Rust.
///
/// ``z(t) = Re sum_j c_zj e^{i w_j t}`` (and roll, pitch), with analytic first and second
/// derivatives, interpolated between nodes 0.26 s apart in Sea State III (at most 1 s; Hermite
/// polynomials of degree 11, ``docs/runs.md``). A channel's ``sum (|Re c_j| + |Im c_j|) max(1, |w_j|)^7``
/// must be at most 1e300.
///
/// Parameters
/// ----------
/// frequency : (N,) array, rad/s
///     Encounter frequencies (may be negative).
/// real, imag : (3, N) arrays
///     Real and imaginary parts of the complex weights of heave (m), roll and pitch (rad).
#[pyclass(frozen, module = "offshore_crane._core", name = "WaveMotion")]
pub(crate) struct PyWaveMotion {
    pub(crate) components: Arc<Vec<Harmonic<3>>>,
}

#[pymethods]
impl PyWaveMotion {
    #[new]
    fn new(frequency: FloatArray<'_>, real: FloatArray<'_>, imag: FloatArray<'_>) -> PyResult<Self> {
        Ok(PyWaveMotion {
            components: Arc::new(harmonics::<3>("WaveMotion", &frequency, &real, &imag)?),
        })
    }

    /// Number of wave components.
    #[getter]
    fn components(&self) -> usize {
        self.components.len()
    }

    /// The spacing of the interpolation nodes, s.
    #[getter]
    fn node_spacing(&self) -> PyResult<f64> {
        Ok(HarmonicSum::new(&self.components)
            .map_err(|e| to_py(e, "WaveMotion"))?
            .spacing())
    }

    /// ``[z, dz, ddz, phi, dphi, ddphi, psi, dpsi, ddpsi]`` at times t, shape (len(t), 9), as
    /// a run evaluates them.
    fn sample<'py>(&self, py: Python<'py>, t: FloatArray<'py>) -> PyResult<Bound<'py, PyAny>> {
        let t = times("t", &t)?;
        let sum = HarmonicSum::new(&self.components).map_err(|e| to_py(e, "WaveMotion"))?;
        let (mut store, mut state) = (vec![PhasorSlot::EMPTY; self.components.len()], CursorState::EMPTY);
        let mut cursor =
            HarmonicCursor::new(sum, &mut store, &mut state).map_err(|e| to_py(e, "WaveMotion"))?;
        let mut out = Vec::with_capacity(9 * t.len());
        for &ti in &t {
            let [z, phi, psi] = cursor.at(ti).map_err(|e| to_py(e, "WaveMotion"))?;
            out.extend(z.into_iter().chain(phi).chain(psi));
        }
        array(py, out, &[t.len(), 9])
    }
}

/// A measured ship-motion record with its derivatives, interpolated in Rust at the loop's
/// stage times (``docs/runs.md``: exact for a cubic spline with knots at ``times``).
///
/// Parameters
/// ----------
/// times : (n,) array, s
///     Strictly increasing sample times (n >= 2).
/// samples : (n, 9) array
///     ``[z, dz, ddz, phi, dphi, ddphi, psi, dpsi, ddpsi]`` at each time.
#[pyclass(frozen, module = "offshore_crane._core", name = "ShipRecord")]
pub(crate) struct PyShipRecord {
    pub(crate) times: Arc<Vec<f64>>,
    pub(crate) rows: Arc<Vec<ShipMotion>>,
}

#[pymethods]
impl PyShipRecord {
    #[new]
    fn new(times: FloatArray<'_>, samples: FloatArray<'_>) -> PyResult<Self> {
        let t = self::times("times", &times)?;
        let r = rows::<9>("samples", &samples)?;
        if !r.batched || r.len() != t.len() {
            return Err(invalid(format!(
                "samples must have shape ({}, 9), one row per time; got {:?}",
                t.len(),
                samples.as_array().shape()
            )));
        }
        let rows: Vec<ShipMotion> = r.rows.into_iter().map(ShipMotion::from_array).collect();
        ShipRecord::new(&t, &rows).map_err(|e| to_py(e, "ShipRecord"))?;
        Ok(PyShipRecord {
            times: Arc::new(t),
            rows: Arc::new(rows),
        })
    }

    /// The record's first and last time, s.
    #[getter]
    fn span(&self) -> (f64, f64) {
        (
            self.times.first().copied().unwrap_or(f64::NAN),
            self.times.last().copied().unwrap_or(f64::NAN),
        )
    }

    /// ``[z, dz, ddz, phi, dphi, ddphi, psi, dpsi, ddpsi]`` at times t inside the record, shape
    /// (len(t), 9), as a run evaluates them.
    fn sample<'py>(&self, py: Python<'py>, t: FloatArray<'py>) -> PyResult<Bound<'py, PyAny>> {
        let t = times("t", &t)?;
        let mut r = ShipRecord::new(&self.times, &self.rows).map_err(|e| to_py(e, "ShipRecord"))?;
        if let (Some(a), Some(b)) = (
            t.iter().copied().reduce(f64::min),
            t.iter().copied().reduce(f64::max),
        ) {
            r.check(a, b).map_err(|e| to_py(e, "ShipRecord"))?;
        }
        let mut out = Vec::with_capacity(9 * t.len());
        for &ti in &t {
            out.extend(r.at(ti).to_array());
        }
        array(py, out, &[t.len(), 9])
    }
}

/// The quintic move of eqs. (11)-(15) shaped by impulses, eq. (19), generated in Rust.
///
/// Parameters
/// ----------
/// start, target : 3 floats, m
/// duration, start_time : float, s
/// amplitudes, times : 1-D arrays
///     The shaper's impulses (amplitudes summing to 1, times >= 0 and non-decreasing).
/// shaped_axes : 3 bools
///     Which of x, y, l are shaped (the others follow the plain quintic).
#[pyclass(frozen, module = "offshore_crane._core", name = "ShapedQuintic")]
#[derive(Clone)]
pub(crate) struct PyShapedQuintic {
    pub(crate) inner: ShapedQuintic,
}

#[pymethods]
impl PyShapedQuintic {
    #[new]
    fn new(
        start: FloatArray<'_>,
        target: FloatArray<'_>,
        duration: f64,
        start_time: f64,
        amplitudes: FloatArray<'_>,
        times: FloatArray<'_>,
        shaped_axes: [bool; 3],
    ) -> PyResult<Self> {
        let a: Vec<f64> = amplitudes.as_array().iter().copied().collect();
        let t: Vec<f64> = times.as_array().iter().copied().collect();
        ShapedQuintic::new(
            vector::<3>("start", &start)?,
            vector::<3>("target", &target)?,
            duration,
            start_time,
            &a,
            &t,
            shaped_axes,
        )
        .map(|inner| PyShapedQuintic { inner })
        .map_err(|e| to_py(e, "ShapedQuintic"))
    }

    /// When the shaped reference arrives at the target, s.
    #[getter]
    fn end_time(&self) -> f64 {
        self.inner.end_time()
    }

    /// Position, velocity and acceleration at times t, each (len(t), 3).
    fn sample<'py>(
        &self,
        py: Python<'py>,
        t: FloatArray<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        sampled_reference(py, &t, |ti| self.inner.at(ti))
    }
}

/// A generated reference at times t as three (len(t), 3) arrays.
#[allow(clippy::type_complexity)]
fn sampled_reference<'py>(
    py: Python<'py>,
    t: &FloatArray<'py>,
    at: impl Fn(f64) -> ActuatedReference,
) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
    let t = times("t", t)?;
    let (mut p, mut v, mut a) = (Vec::new(), Vec::new(), Vec::new());
    for &ti in &t {
        let r = at(ti);
        p.extend(r.position.iter());
        v.extend(r.velocity.iter());
        a.extend(r.acceleration.iter());
    }
    let n = t.len();
    Ok((
        array(py, p, &[n, 3])?,
        array(py, v, &[n, 3])?,
        array(py, a, &[n, 3])?,
    ))
}

/// The rope-length scheduled shaper's reference as Rust generates it at every RK4 stage
/// (``RopeScheduledShaper.generator``; the planner's arithmetic, docs/trajectory.md).
///
/// Parameters
/// ----------
/// start, target : 3 floats, m (rope lengths > 0)
/// duration, start_time : float, s
/// gravity : float, m/s^2
/// amplitudes : 1-D array
///     The ZV-family shaper's amplitudes (1 to 4, summing to 1).
/// damping_ratio : float
///     In [0, 1): the copies lie pi / sqrt(1 - zeta^2) of pendulum phase apart.
/// shaped_xy : 2 bools
///     Whether x and y are shaped (the hoist never is).
#[pyclass(frozen, module = "offshore_crane._core", name = "RopeScheduledQuintic")]
pub(crate) struct PyRopeScheduledQuintic {
    pub(crate) inner: Arc<RopeScheduledQuintic>,
}

#[pymethods]
impl PyRopeScheduledQuintic {
    #[new]
    #[allow(clippy::too_many_arguments)]
    fn new(
        start: FloatArray<'_>,
        target: FloatArray<'_>,
        duration: f64,
        start_time: f64,
        gravity: f64,
        amplitudes: FloatArray<'_>,
        damping_ratio: f64,
        shaped_xy: [bool; 2],
    ) -> PyResult<Self> {
        let a: Vec<f64> = amplitudes.as_array().iter().copied().collect();
        RopeScheduledQuintic::new(
            vector::<3>("start", &start)?,
            vector::<3>("target", &target)?,
            duration,
            start_time,
            gravity,
            &a,
            damping_ratio,
            shaped_xy,
        )
        .map(|inner| PyRopeScheduledQuintic {
            inner: Arc::new(inner),
        })
        .map_err(|e| to_py(e, "RopeScheduledQuintic"))
    }

    /// When the last copy of the command arrives, s.
    #[getter]
    fn end_time(&self) -> f64 {
        self.inner.end_time()
    }

    /// Position, velocity and acceleration at times t, each (len(t), 3).
    fn sample<'py>(
        &self,
        py: Python<'py>,
        t: FloatArray<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        sampled_reference(py, &t, |ti| self.inner.at(ti))
    }
}

/// A harmonic cursor's storage between uses: its phasors and its state, so that the next cursor
/// resumes where the last left off (an environment's period, a run's whole length) without
/// copying the state (`CursorState`, about 1 kB for the sea).
#[derive(Clone, Debug)]
pub(crate) struct CursorStorage<const C: usize> {
    phasors: Vec<PhasorSlot>,
    state: CursorState<C>,
}

impl<const C: usize> Default for CursorStorage<C> {
    /// Storage for a sum of no components.
    fn default() -> Self {
        CursorStorage::new(0)
    }
}

impl<const C: usize> CursorStorage<C> {
    /// Storage for a sum of `components` components.
    pub(crate) fn new(components: usize) -> Self {
        CursorStorage {
            phasors: vec![PhasorSlot::EMPTY; components],
            state: CursorState::EMPTY,
        }
    }

    /// A cursor over `components` (always the same ones for one storage): new at the first
    /// use, then resumed where the last one left off.
    pub(crate) fn cursor<'a>(
        &'a mut self,
        components: &'a [Harmonic<C>],
    ) -> Result<HarmonicCursor<'a, C>, Error> {
        HarmonicCursor::on_storage(components, &mut self.phasors, &mut self.state)
    }
}

/// A force part as a run keeps it (owning its data).
#[derive(Clone, Debug)]
pub(crate) enum OwnedForcePart {
    Pulse {
        time: f64,
        duration: f64,
        force: Vector3<f64>,
        shape: PulseShape,
    },
    Step {
        time: f64,
        force: Vector3<f64>,
    },
    Series {
        times: Arc<Vec<f64>>,
        forces: Arc<Vec<Vector3<f64>>>,
    },
    Wind {
        gust: Arc<Vec<Harmonic<1>>>,
        mean_speed: f64,
        drag_factor: f64,
        direction: [f64; 2],
    },
}

impl OwnedForcePart {
    /// Phasor storage the part needs while it runs (none but for wind).
    pub(crate) fn storage(&self) -> CursorStorage<1> {
        match self {
            OwnedForcePart::Wind { gust, .. } => CursorStorage::new(gust.len()),
            _ => CursorStorage::default(),
        }
    }

    /// The core's view of the part, its generator's cursor on `store` (new on the store's first
    /// view, resumed where the last one left it after).
    pub(crate) fn view<'a>(&'a self, store: &'a mut CursorStorage<1>) -> Result<ForcePart<'a>, Error> {
        Ok(match self {
            OwnedForcePart::Pulse {
                time,
                duration,
                force,
                shape,
            } => ForcePart::Pulse {
                time: *time,
                duration: *duration,
                force: *force,
                shape: *shape,
            },
            OwnedForcePart::Step { time, force } => ForcePart::Step {
                time: *time,
                force: *force,
            },
            OwnedForcePart::Series { times, forces } => ForcePart::Series { times, forces },
            OwnedForcePart::Wind {
                gust,
                mean_speed,
                drag_factor,
                direction,
            } => ForcePart::Wind(WindGust {
                gust: store.cursor(gust)?,
                mean_speed: *mean_speed,
                drag_factor: *drag_factor,
                direction: *direction,
            }),
        })
    }
}

/// One part of a force on the payload, generated in Rust; build with the static methods.
#[pyclass(frozen, module = "offshore_crane._core", name = "ForcePart")]
pub(crate) struct PyForcePart {
    pub(crate) inner: OwnedForcePart,
}

fn force3(name: &str, f: &FloatArray<'_>) -> PyResult<Vector3<f64>> {
    let v = vector::<3>(name, f)?;
    if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
        return Err(invalid(format!(
            "{name} = {bad:?} is not allowed: forces must be finite (N)"
        )));
    }
    Ok(Vector3::from(v))
}

fn checked(part: OwnedForcePart) -> PyResult<PyForcePart> {
    let mut store = part.storage();
    part.view(&mut store)
        .and_then(|p| match &p {
            // A series is checked for coverage when a run uses it; here only its data.
            ForcePart::Series { times, .. } => {
                let (a, b) = (
                    times.first().copied().unwrap_or(0.0),
                    times.last().copied().unwrap_or(0.0),
                );
                p.check(a, b)
            }
            _ => p.check(0.0, 0.0),
        })
        .map_err(|e| to_py(e, "ForcePart"))?;
    Ok(PyForcePart { inner: part })
}

#[pymethods]
impl PyForcePart {
    /// A pulse from ``time`` lasting ``duration`` s with peak ``force`` (N);
    /// ``shape`` is "half-sine" or "rectangular".
    #[staticmethod]
    fn pulse(time: f64, duration: f64, force: FloatArray<'_>, shape: &str) -> PyResult<Self> {
        let shape = match shape {
            "half-sine" => PulseShape::HalfSine,
            "rectangular" => PulseShape::Rectangular,
            other => {
                return Err(invalid(format!(
                    "shape = {other:?} is not allowed: must be half-sine or rectangular"
                )))
            }
        };
        checked(OwnedForcePart::Pulse {
            time,
            duration,
            force: force3("force", &force)?,
            shape,
        })
    }

    /// ``force`` (N) from ``time`` on.
    #[staticmethod]
    fn step(time: f64, force: FloatArray<'_>) -> PyResult<Self> {
        checked(OwnedForcePart::Step {
            time,
            force: force3("force", &force)?,
        })
    }

    /// Samples ``(times[i], forces[i])``, linearly interpolated (times strictly increasing).
    #[staticmethod]
    fn series(times: FloatArray<'_>, forces: FloatArray<'_>) -> PyResult<Self> {
        let t = self::times("times", &times)?;
        let f = rows::<3>("forces", &forces)?;
        if !f.batched || f.len() != t.len() {
            return Err(invalid(format!(
                "forces must have shape ({}, 3), one row per time; got {:?}",
                t.len(),
                forces.as_array().shape()
            )));
        }
        checked(OwnedForcePart::Series {
            times: Arc::new(t),
            forces: Arc::new(f.rows.into_iter().map(Vector3::from).collect()),
        })
    }

    /// Wind drag ``D |U + u(t)| (U + u(t))`` towards ``direction_deg`` (from x0 towards y0),
    /// with the gust ``u(t) = Re sum_j (real_j + i imag_j) e^{i w_j t}`` (m/s) and
    /// ``D = rho C_d A / 2`` (``drag_factor``, N s^2/m^2).
    #[staticmethod]
    fn wind(
        frequency: FloatArray<'_>,
        real: FloatArray<'_>,
        imag: FloatArray<'_>,
        mean_speed: f64,
        drag_factor: f64,
        direction_deg: f64,
    ) -> PyResult<Self> {
        let gust = harmonics::<1>("wind gust", &frequency, &real, &imag)?;
        let d = direction_deg.to_radians();
        checked(OwnedForcePart::Wind {
            gust: Arc::new(gust),
            mean_speed,
            drag_factor,
            direction: [d.cos(), d.sin()],
        })
    }

    /// The force at times t, shape (len(t), 3), N, as a run evaluates it.
    fn sample<'py>(&self, py: Python<'py>, t: FloatArray<'py>) -> PyResult<Bound<'py, PyAny>> {
        let t = times("t", &t)?;
        let mut store = self.inner.storage();
        let mut part = self.inner.view(&mut store).map_err(|e| to_py(e, "ForcePart"))?;
        if let (ForcePart::Series { .. }, Some(a), Some(b)) = (
            &part,
            t.iter().copied().reduce(f64::min),
            t.iter().copied().reduce(f64::max),
        ) {
            part.check(a, b).map_err(|e| to_py(e, "ForcePart"))?;
        }
        let mut out = Vec::with_capacity(3 * t.len());
        for &ti in &t {
            out.extend(part.at(ti).map_err(|e| to_py(e, "ForcePart"))?.iter());
        }
        array(py, out, &[t.len(), 3])
    }
}
