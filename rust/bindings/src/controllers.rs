//! The core's controllers from Python: `Law`, one law of the core's law table with its gains
//! and model, validated when it is built (through `offshore_crane_core::control::LawKind`:
//! kinds, keys, units, bounds and presets spelled once there), the schema Python builds its
//! dataclasses and scenario tables from, and a single evaluation of a law for tests and for
//! users who check it against their own formula.

use crate::arrays::{array, vector, FloatArray};
use crate::errors::{invalid, to_py};
use crate::params::PyCraneParams;
use nalgebra::Vector3;
use offshore_crane_core::control::{
    ControlOutput, Controller, Law, LawInternal, LawKind, Measurement, HORIZON_STEPS, MAX_VALUES,
};
use offshore_crane_core::{ActuatedReference, CraneParams, Error, State};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The names of every law, for messages ("tp-smc, asmc, tp-pd or st-smc").
fn kinds() -> String {
    let names: Vec<&str> = LawKind::ALL.iter().map(|k| k.name()).collect();
    match names.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        _ => names.join(""),
    }
}

/// A law's kind from its name, or an error listing the kinds.
pub(crate) fn law_kind(name: &str) -> PyResult<LawKind> {
    LawKind::from_name(name).ok_or_else(|| {
        invalid(format!(
            "controller kind '{name}' is not allowed: must be {}",
            kinds()
        ))
    })
}

/// The controllers' spec schema from the core's law table: ``{kind: {"model": bool,
/// "tracks_reference": bool, "presets": [name, ...], "gains": [{"key", "count", "unit",
/// "lower", "strict"}, ...]}}``. Python builds its specs and the scenario files' controller
/// tables from it; its dataclasses' fields are checked against it by the tests.
#[pyfunction]
pub(crate) fn controller_schema(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let out = PyDict::new(py);
    for kind in LawKind::ALL {
        let list = pyo3::types::PyList::empty(py);
        for g in kind.gains() {
            let d = PyDict::new(py);
            d.set_item("key", g.key)?;
            d.set_item("count", g.count)?;
            d.set_item("unit", g.unit)?;
            d.set_item("lower", g.lower)?;
            d.set_item("strict", g.strict)?;
            list.append(d)?;
        }
        let entry = PyDict::new(py);
        entry.set_item("model", kind.has_model())?;
        entry.set_item("tracks_reference", kind.tracks_reference())?;
        entry.set_item("presets", kind.presets().to_vec())?;
        entry.set_item("gains", list)?;
        out.set_item(kind.name(), entry)?;
    }
    Ok(out)
}

/// A law's gains as a spec dict ``{key: number or [numbers]}`` (without its kind).
pub(crate) fn gains_dict<'py>(py: Python<'py>, law: &Law) -> PyResult<Bound<'py, PyDict>> {
    let values = law.values();
    let mut rest = &values[..];
    let d = PyDict::new(py);
    for g in law.kind().gains() {
        let (these, tail) = rest.split_at(g.count.min(rest.len()));
        rest = tail;
        match these {
            [one] => d.set_item(g.key, *one)?,
            many => d.set_item(g.key, many.to_vec())?,
        }
    }
    Ok(d)
}

/// A dict's required entry, with an error that names it.
pub(crate) fn required<'py>(d: &Bound<'py, PyDict>, key: &str, what: &str) -> PyResult<Bound<'py, PyAny>> {
    d.get_item(key)?
        .ok_or_else(|| invalid(format!("{what} is missing '{key}'")))
}

pub(crate) fn float(d: &Bound<'_, PyDict>, key: &str, what: &str) -> PyResult<f64> {
    required(d, key, what)?
        .extract::<f64>()
        .map_err(|_| invalid(format!("{what}: '{key}' must be a number")))
}

pub(crate) fn triple(d: &Bound<'_, PyDict>, key: &str, what: &str) -> PyResult<[f64; 3]> {
    required(d, key, what)?
        .extract::<[f64; 3]>()
        .map_err(|_| invalid(format!("{what}: '{key}' must be 3 numbers")))
}

/// Rejects keys a spec does not know, so that a misspelt gain is not silently ignored.
pub(crate) fn only_keys(d: &Bound<'_, PyDict>, allowed: &[&str], what: &str) -> PyResult<()> {
    for key in d.keys() {
        let key: String = key.extract()?;
        if !allowed.contains(&key.as_str()) {
            return Err(invalid(format!(
                "{what}: unknown key '{key}'; allowed: {}",
                allowed.join(", ")
            )));
        }
    }
    Ok(())
}

/// A law of the core's law table from its kind and its gains ``{key: number or [numbers]}``,
/// keyed as the table spells them; unknown keys are refused so a misspelt gain is not ignored.
fn parse_law(name: &str, spec: &Bound<'_, PyDict>, model: CraneParams) -> PyResult<Law> {
    let kind = law_kind(name)?;
    let what = format!("controller '{name}'");
    let keys: Vec<&str> = kind.gains().iter().map(|g| g.key).collect();
    only_keys(spec, &keys, &what)?;
    let mut values = [0.0; MAX_VALUES];
    let mut at = 0;
    for g in kind.gains() {
        let slots = values.get_mut(at..at + g.count).unwrap_or_default();
        match g.count {
            1 => {
                let v = float(spec, g.key, &what)?;
                slots.iter_mut().for_each(|s| *s = v);
            }
            3 => slots.copy_from_slice(&triple(spec, g.key, &what)?),
            n => {
                let v: Vec<f64> = required(spec, g.key, &what)?
                    .extract()
                    .ok()
                    .filter(|v: &Vec<f64>| v.len() == n)
                    .ok_or_else(|| invalid(format!("{what}: '{}' must be {n} numbers", g.key)))?;
                slots.copy_from_slice(&v);
            }
        }
        at += g.count;
    }
    Law::from_values(kind, values.get(..at).unwrap_or_default(), model).map_err(|e| to_py(e, &what))
}

/// One law of the core's law table with its gains and the model it believes in, validated when
/// it is built: what a run, an environment or a single evaluation takes as its controller.
///
/// Parameters
/// ----------
/// kind : str
///     The law's name in the table (``controller_schema()``'s keys).
/// model : CraneParams
///     The crane the law believes in (its equivalent control and scheduling use it).
/// **gains
///     Every gain the schema lists for the kind, keyed as it spells them (``lambda``, ``k1``,
///     ...): a number, or a list of ``count`` numbers.
///
/// Raises
/// ------
/// InvalidInputError
///     For an unknown kind or key, a missing gain, or a value outside its bounds (named).
#[pyclass(frozen, module = "offshore_crane._core", name = "Law")]
pub(crate) struct PyLaw {
    pub(crate) inner: Law,
}

#[pymethods]
impl PyLaw {
    #[new]
    #[pyo3(signature = (kind, model, **gains))]
    fn new(
        py: Python<'_>,
        kind: &str,
        model: PyRef<'_, PyCraneParams>,
        gains: Option<Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let gains = gains.unwrap_or_else(|| PyDict::new(py));
        parse_law(kind, &gains, model.inner).map(|inner| PyLaw { inner })
    }

    /// The law's name in the table.
    #[getter]
    fn kind(&self) -> &'static str {
        self.inner.kind().name()
    }

    /// The law's gains ``{key: number or [numbers]}``, as the constructor takes them.
    #[getter]
    fn gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        gains_dict(py, &self.inner)
    }

    fn __repr__(&self) -> String {
        format!(
            "Law({:?}, {} values)",
            self.kind(),
            self.inner.kind().value_count()
        )
    }

    /// Evaluates the law once: its output and internal rate at one measurement. For tests and
    /// for users who check a law against their own formula.
    ///
    /// ``reference`` is (3, 3): the actuated position, velocity and acceleration; ``ship`` the
    /// (9,) motion the law measures (None: it measures none); ``internal`` the law's internal
    /// state (None: its initial one). Returns ``{"force", "sliding", "gain", "internal_rate"}``.
    /// A law that runs only sampled (the MPC) refuses: :meth:`sample` takes it.
    #[pyo3(signature = (t, q, qd, reference, ship=None, internal=None))]
    #[allow(clippy::too_many_arguments)]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        q: FloatArray<'py>,
        qd: FloatArray<'py>,
        reference: FloatArray<'py>,
        ship: Option<FloatArray<'py>>,
        internal: Option<FloatArray<'py>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let law = &self.inner;
        let (m, state) = self.measured(t, &q, &qd, &reference, ship.as_ref(), internal.as_ref())?;
        let eval = |e: Error| to_py(e, "controller");
        let out = law.output(&m, &state).map_err(eval)?;
        let (values, len) = law.internal_rate(&m, &state).map_err(eval)?.values();
        let d = output_dict(py, &out)?;
        let rate: Vec<f64> = values.iter().take(len).copied().collect();
        d.set_item("internal_rate", array(py, rate.clone(), &[rate.len()])?)?;
        Ok(d)
    }

    /// One sample of the law as a digital controller every ``period`` s takes it: its output,
    /// then its internal states advanced (forward Euler of its rates; the MPC's warm start and
    /// last force). Arguments as :meth:`evaluate`. Returns ``{"force", "sliding", "gain",
    /// "internal"}``, ``internal`` the states for the next sample. For the MPC ``sliding`` is
    /// each axis's final solver residual (above its ``tolerance``: the iteration budget ended
    /// unconverged) and ``gain`` its iterations.
    #[pyo3(signature = (t, q, qd, reference, period, ship=None, internal=None))]
    #[allow(clippy::too_many_arguments)]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        q: FloatArray<'py>,
        qd: FloatArray<'py>,
        reference: FloatArray<'py>,
        period: f64,
        ship: Option<FloatArray<'py>>,
        internal: Option<FloatArray<'py>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (m, mut state) = self.measured(t, &q, &qd, &reference, ship.as_ref(), internal.as_ref())?;
        let eval = |e: Error| to_py(e, "controller");
        self.inner.check_period(period).map_err(eval)?;
        let out = self.inner.sample(&m, &mut state, period, None).map_err(eval)?;
        let d = output_dict(py, &out)?;
        let (values, len) = state.values();
        let next: Vec<f64> = values.iter().take(len).copied().collect();
        d.set_item("internal", array(py, next.clone(), &[next.len()])?)?;
        Ok(d)
    }

    /// The MPC's three quadratic programs at one measurement (x, y, l), as it builds them before
    /// solving: each ``{"P", "q", "A", "lower", "upper", "force_scale", "feedforward",
    /// "first"}`` for ``minimize 1/2 x'Px + q'x subject to lower <= A x <= upper``, the applied
    /// force being ``feedforward + force_scale x[0]`` clamped to ``first`` (N). Arguments as
    /// :meth:`sample`. For tests against a reference QP solver and for users who check the
    /// formulation (docs/control.md); refused for the other laws.
    #[pyo3(signature = (t, q, qd, reference, period, ship=None, internal=None))]
    #[allow(clippy::too_many_arguments)]
    fn mpc_problems<'py>(
        &self,
        py: Python<'py>,
        t: f64,
        q: FloatArray<'py>,
        qd: FloatArray<'py>,
        reference: FloatArray<'py>,
        period: f64,
        ship: Option<FloatArray<'py>>,
        internal: Option<FloatArray<'py>>,
    ) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let Law::Mpc(mpc) = &self.inner else {
            return Err(invalid(format!(
                "mpc_problems is the MPC's: this law is '{}'",
                self.kind()
            )));
        };
        let (m, state) = self.measured(t, &q, &qd, &reference, ship.as_ref(), internal.as_ref())?;
        let LawInternal::Mpc(state) = state else {
            return Err(invalid("the MPC's internal states are not the MPC's".to_string()));
        };
        let eval = |e: Error| to_py(e, "controller");
        self.inner.check_period(period).map_err(eval)?;
        let problems = mpc.problems(&m, &state, period, None).map_err(eval)?;
        problems
            .iter()
            .map(|p| {
                let n = HORIZON_STEPS;
                let d = PyDict::new(py);
                d.set_item("P", array(py, p.p.iter().flatten().copied().collect(), &[n, n])?)?;
                d.set_item("q", array(py, p.q.to_vec(), &[n])?)?;
                let a = p.constraint_matrix();
                let rows: Vec<f64> = a.iter().take(p.rows).flatten().copied().collect();
                d.set_item("A", array(py, rows, &[p.rows, n])?)?;
                d.set_item(
                    "lower",
                    array(py, p.lo.iter().take(p.rows).copied().collect(), &[p.rows])?,
                )?;
                d.set_item(
                    "upper",
                    array(py, p.hi.iter().take(p.rows).copied().collect(), &[p.rows])?,
                )?;
                d.set_item("force_scale", p.force_scale)?;
                d.set_item("feedforward", p.feedforward)?;
                d.set_item("first", (p.first.0, p.first.1))?;
                Ok(d)
            })
            .collect()
    }
}

impl PyLaw {
    /// The measurement and the law's internal states of `evaluate`'s arguments.
    fn measured(
        &self,
        t: f64,
        q: &FloatArray<'_>,
        qd: &FloatArray<'_>,
        reference: &FloatArray<'_>,
        ship: Option<&FloatArray<'_>>,
        internal: Option<&FloatArray<'_>>,
    ) -> PyResult<(Measurement, LawInternal)> {
        let r = crate::arrays::table::<3>("reference", reference, Some(3))?;
        let [pos, vel, acc] =
            [r.first(), r.get(1), r.get(2)].map(|row| Vector3::from(row.copied().unwrap_or([0.0; 3])));
        let m = Measurement {
            time: t,
            state: State::new(vector::<5>("q", q)?, vector::<5>("qd", qd)?),
            reference: ActuatedReference {
                position: pos,
                velocity: vel,
                acceleration: acc,
            },
            ship: ship
                .map(|s| vector::<9>("ship", s))
                .transpose()?
                .map(offshore_crane_core::ShipMotion::from_array),
        };
        let initial = self.inner.initial_internal();
        let state = match internal {
            Some(a) => {
                let values = a.as_array().iter().copied().collect::<Vec<f64>>();
                initial.with_values(&values).map_err(|e| to_py(e, "controller"))?
            }
            None => initial,
        };
        Ok((m, state))
    }
}

/// A law's output as ``{"force", "sliding", "gain"}``.
fn output_dict<'py>(py: Python<'py>, out: &ControlOutput) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("force", array(py, out.force.iter().copied().collect(), &[3])?)?;
    d.set_item("sliding", array(py, out.sliding.iter().copied().collect(), &[3])?)?;
    d.set_item("gain", array(py, out.gain.iter().copied().collect(), &[3])?)?;
    Ok(d)
}
