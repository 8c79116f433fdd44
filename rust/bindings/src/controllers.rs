//! The core's controllers from Python: a controller's spec (a dict of its gains, built by
//! `offshore_crane.control`) parsed and validated into one of the core's laws, and a single
//! evaluation of a law for tests and for users who check it against their own formula.

use crate::arrays::{array, vector, FloatArray};
use crate::errors::{invalid, to_py};
use crate::params::PyCraneParams;
use nalgebra::Vector3;
use offshore_crane_core::control::{
    AdaptiveGainLaw, AdaptiveSlidingMode, Controller, ProportionalDerivative, ProportionalDerivativeGains,
    SlidingModeGains, SlidingSurface, TrajectorySlidingMode,
};
use offshore_crane_core::{ActuatedReference, CraneParams, Error, State};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// One of the core's controllers (the firmware API's law enum).
pub(crate) use offshore_crane_core::firmware::Law as AnyController;

/// One gain of a controller's spec: its key, how many numbers it is, its unit and the bound
/// the core's validation puts on each number (`lower`, exclusive if `strict`; None: any finite
/// number).
pub(crate) struct GainKey {
    key: &'static str,
    count: usize,
    unit: &'static str,
    lower: Option<f64>,
    strict: bool,
}

const fn gain(
    key: &'static str,
    count: usize,
    unit: &'static str,
    lower: Option<f64>,
    strict: bool,
) -> GainKey {
    GainKey {
        key,
        count,
        unit,
        lower,
        strict,
    }
}

const TP_SMC_KEYS: [GainKey; 5] = [
    gain("lambda", 3, "1/s", Some(0.0), true),
    gain("k1", 1, "m/(s rad)", None, false),
    gain("k2", 1, "m/(s rad)", None, false),
    gain("switching_gain", 3, "N", Some(0.0), true),
    gain("boundary_layer", 1, "m/s", Some(0.0), true),
];
const ASMC_KEYS: [GainKey; 10] = [
    gain("lambda", 3, "1/s", Some(0.0), true),
    gain("k1", 1, "m/(s rad)", None, false),
    gain("k2", 1, "m/(s rad)", None, false),
    gain("boundary_layer", 1, "m/s", Some(0.0), true),
    gain("gamma", 3, "N/m", Some(0.0), true),
    gain("band", 1, "m/s", Some(0.0), true),
    gain("alpha", 3, "N", Some(0.0), false),
    gain("filter_time_constant", 1, "s", Some(0.0), true),
    gain("relaxation_time", 1, "s", Some(0.0), true),
    gain("initial_gain", 3, "N", Some(0.0), true),
];
const TP_PD_KEYS: [GainKey; 4] = [
    gain("kp", 3, "N/m", Some(0.0), false),
    gain("kd", 3, "N s/m", Some(0.0), false),
    gain("ku1", 1, "N/rad", None, false),
    gain("ku2", 1, "N/rad", None, false),
];

/// Every controller's spec: its kind, whether it carries a model of its own, and its gains. The
/// one list of the keys: `parse_controller` accepts exactly these, and Python builds its specs
/// and the scenario files' controller tables from it (``_core.controller_schema()``); its
/// dataclasses' fields are checked against it by the tests.
pub(crate) const SCHEMA: [(&str, bool, &[GainKey]); 3] = [
    ("tp-smc", true, &TP_SMC_KEYS),
    ("asmc", true, &ASMC_KEYS),
    ("tp-pd", false, &TP_PD_KEYS),
];

fn keys_of(kind: &str) -> Vec<&'static str> {
    let gains = SCHEMA
        .iter()
        .find(|(k, ..)| *k == kind)
        .map_or(&[][..], |(_, _, g)| g);
    core::iter::once("kind")
        .chain(gains.iter().map(|g| g.key))
        .collect()
}

/// The controllers' spec schema: ``{kind: {"model": bool, "gains": [{"key", "count", "unit",
/// "lower", "strict"}, ...]}}`` (see ``SCHEMA`` in the bindings' ``controllers.rs``).
#[pyfunction]
pub(crate) fn controller_schema(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let out = PyDict::new(py);
    for (kind, model, gains) in SCHEMA {
        let list = pyo3::types::PyList::empty(py);
        for g in gains {
            let d = PyDict::new(py);
            d.set_item("key", g.key)?;
            d.set_item("count", g.count)?;
            d.set_item("unit", g.unit)?;
            d.set_item("lower", g.lower)?;
            d.set_item("strict", g.strict)?;
            list.append(d)?;
        }
        let entry = PyDict::new(py);
        entry.set_item("model", model)?;
        entry.set_item("gains", list)?;
        out.set_item(kind, entry)?;
    }
    Ok(out)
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

fn surface(d: &Bound<'_, PyDict>, what: &str) -> PyResult<SlidingSurface> {
    Ok(SlidingSurface {
        lambda: triple(d, "lambda", what)?,
        k1: float(d, "k1", what)?,
        k2: float(d, "k2", what)?,
    })
}

pub(crate) fn parse_controller(spec: &Bound<'_, PyDict>, model: CraneParams) -> PyResult<AnyController> {
    let kind: String = required(spec, "kind", "controller")?.extract()?;
    let what = format!("controller '{kind}'");
    let core = |r: Result<AnyController, Error>| r.map_err(|e| to_py(e, &what));
    match kind.as_str() {
        "tp-smc" => {
            only_keys(spec, &keys_of("tp-smc"), &what)?;
            let gains = SlidingModeGains {
                surface: surface(spec, &what)?,
                switching: triple(spec, "switching_gain", &what)?,
                boundary_layer: float(spec, "boundary_layer", &what)?,
            };
            core(TrajectorySlidingMode::new(gains, model).map(AnyController::Smc))
        }
        "asmc" => {
            only_keys(spec, &keys_of("asmc"), &what)?;
            let law = AdaptiveGainLaw {
                gamma: triple(spec, "gamma", &what)?,
                band: float(spec, "band", &what)?,
                alpha: triple(spec, "alpha", &what)?,
                filter_time_constant: float(spec, "filter_time_constant", &what)?,
                relaxation_time: float(spec, "relaxation_time", &what)?,
                initial_gain: triple(spec, "initial_gain", &what)?,
            };
            let mu = float(spec, "boundary_layer", &what)?;
            core(AdaptiveSlidingMode::new(surface(spec, &what)?, law, mu, model).map(AnyController::Asmc))
        }
        "tp-pd" => {
            only_keys(spec, &keys_of("tp-pd"), &what)?;
            let gains = ProportionalDerivativeGains {
                proportional: triple(spec, "kp", &what)?,
                derivative: triple(spec, "kd", &what)?,
                ku1: float(spec, "ku1", &what)?,
                ku2: float(spec, "ku2", &what)?,
            };
            core(ProportionalDerivative::new(gains).map(AnyController::Pd))
        }
        other => Err(invalid(format!(
            "controller kind '{other}' is not allowed: must be tp-smc, asmc or tp-pd"
        ))),
    }
}

/// Evaluates a controller once: its output and internal rate at one measurement. For tests
/// and for users who check a law against their own formula.
#[pyfunction]
#[pyo3(signature = (controller, model, t, q, qd, reference, ship=None, internal=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn evaluate_controller<'py>(
    py: Python<'py>,
    controller: &Bound<'py, PyDict>,
    model: &PyCraneParams,
    t: f64,
    q: FloatArray<'py>,
    qd: FloatArray<'py>,
    reference: FloatArray<'py>,
    ship: Option<FloatArray<'py>>,
    internal: Option<FloatArray<'py>>,
) -> PyResult<Bound<'py, PyDict>> {
    use offshore_crane_core::control::{AsmcInternal, ControlOutput, Measurement};
    let law = parse_controller(controller, model.inner)?;
    let r = crate::arrays::table::<3>("reference", &reference, Some(3))?;
    let [pos, vel, acc] =
        [r.first(), r.get(1), r.get(2)].map(|row| Vector3::from(row.copied().unwrap_or([0.0; 3])));
    let m = Measurement {
        time: t,
        state: State::new(vector::<5>("q", &q)?, vector::<5>("qd", &qd)?),
        reference: ActuatedReference {
            position: pos,
            velocity: vel,
            acceleration: acc,
        },
        ship: ship
            .as_ref()
            .map(|s| vector::<9>("ship", s))
            .transpose()?
            .map(offshore_crane_core::ShipMotion::from_array),
    };
    let internal = internal
        .as_ref()
        .map(|a| vector::<6>("internal", a))
        .transpose()?;
    let eval = |e: Error| to_py(e, "controller");
    let (out, rate): (ControlOutput, Vec<f64>) = match &law {
        AnyController::Smc(c) => (c.output(&m, &()).map_err(eval)?, vec![]),
        AnyController::Pd(c) => (c.output(&m, &()).map_err(eval)?, vec![]),
        AnyController::Asmc(c) => {
            let state = match internal {
                Some([k1, k2, k3, e1, e2, e3]) => AsmcInternal {
                    gain: Vector3::new(k1, k2, k3),
                    eta: Vector3::new(e1, e2, e3),
                },
                None => c.initial_internal(),
            };
            let r = c.internal_rate(&m, &state).map_err(eval)?;
            (
                c.output(&m, &state).map_err(eval)?,
                r.gain.iter().chain(r.eta.iter()).copied().collect(),
            )
        }
    };
    let d = PyDict::new(py);
    d.set_item("force", array(py, out.force.iter().copied().collect(), &[3])?)?;
    d.set_item("sliding", array(py, out.sliding.iter().copied().collect(), &[3])?)?;
    d.set_item("gain", array(py, out.gain.iter().copied().collect(), &[3])?)?;
    d.set_item("internal_rate", array(py, rate.clone(), &[rate.len()])?)?;
    Ok(d)
}
