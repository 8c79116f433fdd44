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
            only_keys(
                spec,
                &["kind", "lambda", "k1", "k2", "switching_gain", "boundary_layer"],
                &what,
            )?;
            let gains = SlidingModeGains {
                surface: surface(spec, &what)?,
                switching: triple(spec, "switching_gain", &what)?,
                boundary_layer: float(spec, "boundary_layer", &what)?,
            };
            core(TrajectorySlidingMode::new(gains, model).map(AnyController::Smc))
        }
        "asmc" => {
            only_keys(
                spec,
                &[
                    "kind",
                    "lambda",
                    "k1",
                    "k2",
                    "boundary_layer",
                    "gamma",
                    "band",
                    "alpha",
                    "filter_time_constant",
                    "relaxation_time",
                    "initial_gain",
                ],
                &what,
            )?;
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
            only_keys(spec, &["kind", "kp", "kd", "ku1", "ku2"], &what)?;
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
