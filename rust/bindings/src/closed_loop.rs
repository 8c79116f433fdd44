//! The closed loop from Python: scenario dicts in, arrays out; single runs and batches run
//! in Rust with the GIL released (batches on a rayon pool).
//!
//! A run is described by a dict (built by `offshore_crane.simulate`):
//!
//! ```text
//! plant: CraneParams, model: CraneParams, controller: {"kind": ..., gains...},
//! q0, qd0: (5,), dt: float, steps: int, t0: float,
//! reference_position, reference_velocity, reference_acceleration: (2N+1, 3) or (3,),
//! ship: None | (9,) | (2N+1, 9), payload_force: None | (3,) | (2N+1, 3),
//! control_every: int >= 1 (sampled) or 0 (continuous), motion_reference_unit: bool
//! ```
//!
//! and returns `(t, q, qd, u, sliding, gain, divergence)`.

use crate::arrays::{array, rows, vector, FloatArray, Rows};
use crate::errors::{invalid, to_py};
use crate::open_loop::{flatten, outcome, sampled, time_grid, OwnedDisturbances};
use crate::params::PyCraneParams;
use nalgebra::Vector3;
use offshore_crane_core::closed_loop::{run_closed_loop, ClosedLoopConfig, ControlTiming, Sample};
use offshore_crane_core::control::{
    AdaptiveGainLaw, AdaptiveSlidingMode, Controller, ProportionalDerivative, ProportionalDerivativeGains,
    SlidingModeGains, SlidingSurface, TrajectorySlidingMode,
};
use offshore_crane_core::signal::half_step_samples;
use offshore_crane_core::{ActuatedReference, CraneParams, Error, Signal, State};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rayon::prelude::*;

/// One of the core's controllers.
#[derive(Clone, Copy, Debug)]
enum AnyController {
    Smc(TrajectorySlidingMode),
    Asmc(AdaptiveSlidingMode),
    Pd(ProportionalDerivative),
}

/// A fully converted run, owning its data so that it can cross threads.
struct Job {
    plant: CraneParams,
    controller: AnyController,
    config: ClosedLoopConfig,
    initial: State,
    reference: Vec<ActuatedReference>,
    disturbances: OwnedDisturbances,
    steps: usize,
}

/// A dict's required entry, with an error that names it.
fn required<'py>(d: &Bound<'py, PyDict>, key: &str, what: &str) -> PyResult<Bound<'py, PyAny>> {
    d.get_item(key)?
        .ok_or_else(|| invalid(format!("{what} is missing '{key}'")))
}

fn float(d: &Bound<'_, PyDict>, key: &str, what: &str) -> PyResult<f64> {
    required(d, key, what)?
        .extract::<f64>()
        .map_err(|_| invalid(format!("{what}: '{key}' must be a number")))
}

fn triple(d: &Bound<'_, PyDict>, key: &str, what: &str) -> PyResult<[f64; 3]> {
    required(d, key, what)?
        .extract::<[f64; 3]>()
        .map_err(|_| invalid(format!("{what}: '{key}' must be 3 numbers")))
}

/// Rejects keys a spec does not know, so that a misspelt gain is not silently ignored.
fn only_keys(d: &Bound<'_, PyDict>, allowed: &[&str], what: &str) -> PyResult<()> {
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

fn parse_controller(spec: &Bound<'_, PyDict>, model: CraneParams) -> PyResult<AnyController> {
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

fn reference(job: &Bound<'_, PyDict>, steps: usize) -> PyResult<Vec<ActuatedReference>> {
    let read = |key: &str| -> PyResult<Rows<3>> {
        let a: FloatArray<'_> = required(job, key, "run")?.extract()?;
        let r = rows::<3>(key, &a)?;
        if r.batched && r.len() != half_step_samples(steps) {
            return Err(invalid(format!(
                "{key} has {} rows but {steps} steps need {}: one sample at every half step",
                r.len(),
                half_step_samples(steps)
            )));
        }
        Ok(r)
    };
    let (p, v, a) = (
        read("reference_position")?,
        read("reference_velocity")?,
        read("reference_acceleration")?,
    );
    if p.batched != v.batched || p.batched != a.batched {
        return Err(invalid(
            "reference_position, reference_velocity and reference_acceleration must all be sampled or all constant"
                .to_string(),
        ));
    }
    Ok((0..p.len())
        .map(|i| ActuatedReference {
            position: Vector3::from(p.get(i)),
            velocity: Vector3::from(v.get(i)),
            acceleration: Vector3::from(a.get(i)),
        })
        .collect())
}

impl Job {
    fn parse(job: &Bound<'_, PyDict>) -> PyResult<Job> {
        only_keys(
            job,
            &[
                "plant",
                "model",
                "controller",
                "q0",
                "qd0",
                "dt",
                "steps",
                "t0",
                "reference_position",
                "reference_velocity",
                "reference_acceleration",
                "ship",
                "payload_force",
                "control_every",
                "motion_reference_unit",
            ],
            "run",
        )?;
        let plant = required(job, "plant", "run")?
            .extract::<PyRef<'_, PyCraneParams>>()?
            .inner;
        let model = required(job, "model", "run")?
            .extract::<PyRef<'_, PyCraneParams>>()?
            .inner;
        let spec = required(job, "controller", "run")?;
        let controller = parse_controller(spec.cast::<PyDict>()?, model)?;
        let steps: usize = required(job, "steps", "run")?
            .extract()
            .map_err(|_| invalid("run: 'steps' must be a non-negative integer".to_string()))?;
        let q0: FloatArray<'_> = required(job, "q0", "run")?.extract()?;
        let qd0: FloatArray<'_> = required(job, "qd0", "run")?.extract()?;
        let initial = State::new(vector::<5>("q0", &q0)?, vector::<5>("qd0", &qd0)?);
        let every: usize = required(job, "control_every", "run")?
            .extract()
            .map_err(|_| invalid("run: 'control_every' must be a non-negative integer".to_string()))?;
        let timing = if every == 0 {
            ControlTiming::Continuous
        } else {
            ControlTiming::Sampled { every }
        };
        let optional = |key: &str| -> PyResult<Option<FloatArray<'_>>> {
            match job.get_item(key)? {
                Some(v) if !v.is_none() => Ok(Some(v.extract()?)),
                _ => Ok(None),
            }
        };
        let ship = optional("ship")?;
        let force = optional("payload_force")?;
        let disturbances = OwnedDisturbances::new(
            sampled("ship", ship.as_ref(), steps)?,
            sampled("payload_force", force.as_ref(), steps)?,
        );
        Ok(Job {
            plant,
            controller,
            config: ClosedLoopConfig {
                dt: float(job, "dt", "run")?,
                t0: float(job, "t0", "run")?,
                timing,
                motion_reference_unit: required(job, "motion_reference_unit", "run")?.extract()?,
            },
            initial,
            reference: reference(job, steps)?,
            disturbances,
            steps,
        })
    }

    fn run(&self) -> (Vec<Sample>, Result<(), Error>) {
        fn go<C: Controller>(job: &Job, c: &C) -> (Vec<Sample>, Result<(), Error>) {
            let mut out = vec![Sample::default(); job.steps + 1];
            let reference = match job.reference.as_slice() {
                [single] => Signal::Constant(*single),
                many => Signal::HalfSteps(many),
            };
            let r = run_closed_loop(
                &job.plant,
                c,
                &job.config,
                &job.initial,
                &reference,
                &job.disturbances.view(),
                &mut out,
            );
            (out, r)
        }
        match &self.controller {
            AnyController::Smc(c) => go(self, c),
            AnyController::Asmc(c) => go(self, c),
            AnyController::Pd(c) => go(self, c),
        }
    }
}

type ClosedLoopOutput<'py> = Bound<'py, PyAny>;

fn to_python<'py>(
    py: Python<'py>,
    job: &Job,
    out: Vec<Sample>,
    result: Result<(), Error>,
) -> PyResult<ClosedLoopOutput<'py>> {
    let (kept, divergence) = outcome(py, out.len(), result)?;
    let out = out.get(..kept).unwrap_or(&out);
    let items: Vec<Bound<'py, PyAny>> = vec![
        array(py, time_grid(job.config.t0, job.config.dt, kept), &[kept])?,
        array(py, flatten(out.iter().map(|s| s.state.q_array())), &[kept, 5])?,
        array(py, flatten(out.iter().map(|s| s.state.qd_array())), &[kept, 5])?,
        array(
            py,
            flatten(out.iter().map(|s| s.control.force.into())),
            &[kept, 3],
        )?,
        array(
            py,
            flatten(out.iter().map(|s| s.control.sliding.into())),
            &[kept, 3],
        )?,
        array(py, flatten(out.iter().map(|s| s.control.gain.into())), &[kept, 3])?,
        divergence.map_or_else(|| py.None().into_bound(py), Bound::into_any),
    ];
    Ok(pyo3::types::PyTuple::new(py, items)?.into_any())
}

/// Runs one closed-loop scenario (see ``offshore_crane.simulate``).
#[pyfunction]
pub(crate) fn run_closed_loop_job<'py>(
    py: Python<'py>,
    job: &Bound<'py, PyDict>,
) -> PyResult<ClosedLoopOutput<'py>> {
    let job = Job::parse(job)?;
    let (out, result) = py.detach(|| job.run());
    to_python(py, &job, out, result)
}

/// Runs many closed-loop scenarios in parallel threads and returns their results in order.
#[pyfunction]
#[pyo3(signature = (jobs, threads=None))]
pub(crate) fn run_closed_loop_batch<'py>(
    py: Python<'py>,
    jobs: &Bound<'py, PyList>,
    threads: Option<usize>,
) -> PyResult<Bound<'py, PyList>> {
    let parsed = jobs
        .iter()
        .enumerate()
        .map(|(i, j)| {
            let d = j
                .cast_into::<PyDict>()
                .map_err(|_| invalid(format!("jobs[{i}] must be a dict")))?;
            Job::parse(&d).map_err(|e| {
                let msg = e.value(py).to_string();
                PyErr::from_type(e.get_type(py), format!("jobs[{i}]: {msg}"))
            })
        })
        .collect::<PyResult<Vec<Job>>>()?;
    let pool = match threads {
        Some(0) => {
            return Err(invalid(
                "threads = 0 is not allowed: must be >= 1 (or None for all cores)".to_string(),
            ))
        }
        Some(n) => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| invalid(format!("could not start {n} threads: {e}")))?,
        ),
        None => None,
    };
    let results = py.detach(|| {
        let work = || parsed.par_iter().map(Job::run).collect::<Vec<_>>();
        match &pool {
            Some(p) => p.install(work),
            None => work(),
        }
    });
    let list = PyList::empty(py);
    for (job, (out, result)) in parsed.iter().zip(results) {
        list.append(to_python(py, job, out, result)?)?;
    }
    Ok(list)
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
