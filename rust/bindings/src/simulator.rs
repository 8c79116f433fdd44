//! `offshore_crane._core.Simulator`: the plant stepped one RK4 step at a time, for
//! controllers written in Python and hardware-in-the-loop prototypes. Each step crosses the
//! FFI, so this is the slow path; `run_closed_loop_job` runs the core's controllers in Rust.

use crate::arrays::{array, step_vector, vector, FloatArray};
use crate::errors::{invalid, to_py};
use crate::open_loop::{sampled, OwnedDisturbances};
use crate::params::PyCraneParams;
use nalgebra::Vector3;
use offshore_crane_core::integrate::check_step;
use offshore_crane_core::open_loop::advance;
use offshore_crane_core::state::check_finite;
use offshore_crane_core::{CraneParams, State};
use pyo3::prelude::*;

/// The crane plant, advanced one RK4 step at a time under a held force.
///
/// Parameters
/// ----------
/// params : CraneParams
/// dt : float
///     Step, s.
/// steps : int
///     How many steps the disturbance signals cover.
/// ship, payload_force : array_like, optional
///     As for ``integrate_forces``: constant rows or 2 * steps + 1 half-step samples.
/// t0 : float
///     Start time, s.
#[pyclass(module = "offshore_crane._core", name = "Simulator")]
pub(crate) struct PySimulator {
    params: CraneParams,
    dt: f64,
    t0: f64,
    steps: usize,
    step: usize,
    state: State,
    disturbances: OwnedDisturbances,
}

#[pymethods]
impl PySimulator {
    #[new]
    #[pyo3(signature = (params, dt, steps, ship=None, payload_force=None, t0=0.0))]
    fn new(
        params: &PyCraneParams,
        dt: f64,
        steps: &Bound<'_, PyAny>,
        ship: Option<FloatArray<'_>>,
        payload_force: Option<FloatArray<'_>>,
        t0: f64,
    ) -> PyResult<Self> {
        // Any Python integer: one too large for 64 bits gets the same named error.
        let count = steps.extract::<u64>().ok().and_then(|n| usize::try_from(n).ok());
        let steps = match count {
            Some(n) if n >= 1 && n as u64 <= crate::run::MAX_STEPS => n,
            _ => {
                return Err(invalid(format!(
                    "steps = {steps} is not allowed: must be an integer from 1 to 2^36 = {}",
                    crate::run::MAX_STEPS
                )))
            }
        };
        check_step(dt).map_err(|e| to_py(e, ""))?;
        if !t0.is_finite() {
            return Err(invalid(format!("t0 = {t0:?} is not allowed: must be finite")));
        }
        let disturbances = OwnedDisturbances::new(
            sampled("ship", ship.as_ref(), steps)?,
            sampled("payload_force", payload_force.as_ref(), steps)?,
        );
        disturbances
            .view()
            .check(steps, t0, dt)
            .map_err(|e| to_py(e, ""))?;
        Ok(PySimulator {
            params: params.inner,
            dt,
            t0,
            steps,
            step: 0,
            state: State::at_rest([0.0, 0.0, 10.0, 0.0, 0.0]),
            disturbances,
        })
    }

    /// Pickling: the constructor's arguments, then the step and state reached.
    #[allow(clippy::type_complexity)]
    fn __reduce__<'py>(
        slf: &Bound<'py, Self>,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let me = slf.borrow();
        let (ship, force) = me.disturbances.arrays(py)?;
        let args = (
            Py::new(py, PyCraneParams { inner: me.params })?,
            me.dt,
            me.steps,
            ship,
            force,
            me.t0,
        )
            .into_pyobject(py)?
            .into_any();
        let state = (me.step, me.state.q_array().to_vec(), me.state.qd_array().to_vec())
            .into_pyobject(py)?
            .into_any();
        Ok((slf.get_type().into_any(), args, state))
    }

    /// Restores the step and state of a pickled simulator.
    fn __setstate__(&mut self, state: (usize, [f64; 5], [f64; 5])) -> PyResult<()> {
        let (step, q, qd) = state;
        if step > self.steps {
            return Err(invalid(format!(
                "step = {step} is beyond the simulator's {} steps",
                self.steps
            )));
        }
        self.step = step;
        self.state = State::new(q, qd);
        Ok(())
    }

    /// Puts the crane at q0, qd0 at the start time.
    fn reset(&mut self, q0: FloatArray<'_>, qd0: FloatArray<'_>) -> PyResult<()> {
        let state = State::new(vector::<5>("q0", &q0)?, vector::<5>("qd0", &qd0)?);
        state.validate().map_err(|e| to_py(e, ""))?;
        let start = self
            .disturbances
            .view()
            .at(&self.params, 0, self.t0)
            .map_err(|e| to_py(e, ""))?;
        offshore_crane_core::model::EquationsOfMotion::on_rail(&self.params, &state, &start.rail)
            .map_err(|e| to_py(e, ""))?;
        self.state = state;
        self.step = 0;
        Ok(())
    }

    /// Advances one step with u = [fx, fy, fl] held; returns (t, q, qd) after it.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        u: &Bound<'py, PyAny>,
    ) -> PyResult<(f64, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let u = Vector3::from(step_vector::<3>("u", u)?);
        check_finite("u", u.as_slice()).map_err(|e| to_py(e, ""))?;
        if self.step >= self.steps {
            return Err(invalid(format!(
                "the simulator has taken all {} steps its signals cover; reset it or make a longer one",
                self.steps
            )));
        }
        let k = self.step;
        let time = self.time();
        let mut view = self.disturbances.view();
        let state = self.state;
        let diverged = |e: offshore_crane_core::Error| {
            crate::errors::to_py_with_state(py, e.diverged_at(k, time, state.q_array(), state.qd_array()), "")
        };
        let (t0, dt) = (self.t0, self.dt);
        let mut at = |i: usize| {
            view.at(
                &self.params,
                i,
                offshore_crane_core::disturbance::half_step_time(t0, dt, i),
            )
            .map_err(diverged)
        };
        let (start, mid, end) = (at(2 * k)?, at(2 * k + 1)?, at(2 * k + 2)?);
        self.state = advance(&self.params, self.dt, &state, &u, [&start, &mid, &end]).map_err(diverged)?;
        self.step += 1;
        Ok((self.time(), self.q(py)?, self.qd(py)?))
    }

    /// The current time, s.
    #[getter]
    fn time(&self) -> f64 {
        self.t0 + self.step as f64 * self.dt
    }

    /// Steps taken since the last reset.
    #[getter]
    fn steps_taken(&self) -> usize {
        self.step
    }

    /// q now.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(py, self.state.q_array().to_vec(), &[5])
    }

    /// qd now.
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(py, self.state.qd_array().to_vec(), &[5])
    }
}
