//! A run as Python describes it and Rust expands it: `RunDescription` in, `RunOutput` out.
//!
//! A description names its plant and controller, its grid, and its signals: the reference and
//! the ship's motion either generated in Rust (`ShapedQuintic`, `WaveMotion`) or sampled at the
//! half steps by Python, the payload force as generated parts plus optional samples. It is
//! checked completely when it is built, so a batch refuses a bad run before it runs any. Runs
//! execute with the GIL released, in parallel for a batch, and stop within about 20 ms of
//! Ctrl-C (`interrupt.rs`). A run records its metrics always, and its trajectory every `record_every` steps (0:
//! metrics only, memory independent of the duration).

use crate::arrays::{array, rows, vector, FloatArray, Rows};
use crate::controllers::parse_controller;
use crate::errors::{invalid, to_py};
use crate::interrupt::{run_interruptibly, run_on_caller, StopFlag};
use crate::params::PyCraneParams;
use crate::sources::{
    OwnedForcePart, PyForcePart, PyRopeScheduledQuintic, PyShapedQuintic, PyShipRecord, PyWaveMotion,
};
use nalgebra::Vector3;
use offshore_crane_core::closed_loop::{run_closed_loop_with, ClosedLoopConfig, ControlTiming};
use offshore_crane_core::control::{ControlOutput, Controller, Law, LawVisitor, Measurement};
use offshore_crane_core::disturbance::Disturbances;
use offshore_crane_core::hardware::Hardware;
use offshore_crane_core::metrics::{Metrics, MetricsAccumulator, MetricsSpec};
use offshore_crane_core::model::EquationsOfMotion;
use offshore_crane_core::open_loop::integrate_prescribed_motion_into;
use offshore_crane_core::record::{Recorder, RunStatus, Sample};
use offshore_crane_core::signal::force::ForcePart;
use offshore_crane_core::signal::harmonic::{Harmonic, HarmonicCursor, HarmonicSum, PhasorSlot};
use offshore_crane_core::signal::measured::ShipRecord;
use offshore_crane_core::signal::reference::ShapedQuintic;
use offshore_crane_core::signal::scheduled::RopeScheduledQuintic;
use offshore_crane_core::signal::{half_step_samples, PayloadForce};
use offshore_crane_core::{
    ActuatedReference, CraneParams, Error, ReferenceSource, ShipMotion, ShipSource, Signal, State,
};
use pyo3::exceptions::{PyKeyboardInterrupt, PyMemoryError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use rayon::prelude::*;
use std::sync::{Arc, Mutex};

/// The longest run accepted: 2^36 steps (about 19 hours of computing at 1 us a step).
pub(crate) const MAX_STEPS: u64 = 1 << 36;

/// Floats recorded per trajectory row: t, q (5), qd (5), u (3), sliding (3), gain (3).
const ROW_FLOATS: usize = 23;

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
fn half_steps<const K: usize>(name: &str, a: &FloatArray<'_>, steps: usize) -> PyResult<Vec<[f64; K]>> {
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

fn reference_arg(name: &str, value: &Bound<'_, PyAny>, steps: usize) -> PyResult<OwnedReference> {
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

/// A run's controller, hardware and timing, parsed and checked together: the law against its
/// sample period, the hardware against the plant and the step, and what needs a controller.
fn parsed_setup(
    controller: Option<&Bound<'_, PyDict>>,
    model: &PyCraneParams,
    plant: &PyCraneParams,
    dt: f64,
    control_every: usize,
    hardware: Option<&Bound<'_, PyDict>>,
) -> PyResult<(Option<Law>, Hardware, ControlTiming)> {
    let controller = controller
        .map(|spec| parse_controller(spec, model.inner))
        .transpose()?;
    let hardware = hardware
        .map(crate::hardware::parse_hardware)
        .transpose()?
        .unwrap_or(Hardware::IDEAL);
    if !hardware.is_ideal() {
        hardware
            .validate(&plant.inner, dt)
            .map_err(|e| to_py(e, "hardware"))?;
        if controller.is_none() {
            return Err(invalid(
                "hardware (sensors, delays, drives, friction) needs a controller: an open-loop run has none"
                    .to_string(),
            ));
        }
        if control_every == 0 {
            return Err(invalid(
                "hardware (sensors, delays, drives, friction) needs control_mode = 'sampled'".to_string(),
            ));
        }
    }
    let timing = match (control_every, &controller) {
        (0, Some(_)) => ControlTiming::Continuous,
        (every, _) => ControlTiming::Sampled { every: every.max(1) },
    };
    if let (Some(law), ControlTiming::Sampled { every }) = (&controller, timing) {
        law.check_period(every as f64 * dt).map_err(|e| to_py(e, ""))?;
    }
    if control_every == 0 && controller.is_none() {
        return Err(invalid(
            "control_every = 0 (continuous) needs a controller".to_string(),
        ));
    }
    Ok((controller, hardware, timing))
}

/// Checks a run's controller against its sample period and its hardware against the plant
/// and the step, without building the run (the scenario loader's check; no signal is sampled).
#[pyfunction]
#[pyo3(signature = (*, controller, model, plant, dt, control_every, hardware=None))]
pub(crate) fn check_run(
    controller: Option<Bound<'_, PyDict>>,
    model: PyRef<'_, PyCraneParams>,
    plant: PyRef<'_, PyCraneParams>,
    dt: f64,
    control_every: usize,
    hardware: Option<Bound<'_, PyDict>>,
) -> PyResult<()> {
    offshore_crane_core::integrate::check_step(dt).map_err(|e| to_py(e, ""))?;
    parsed_setup(
        controller.as_ref(),
        &model,
        &plant,
        dt,
        control_every,
        hardware.as_ref(),
    )
    .map(|_| ())
}

/// Everything a run needs, owned, so that it can run on any thread.
pub(crate) struct RunData {
    pub(crate) label: String,
    pub(crate) plant: CraneParams,
    /// None: the drives follow the reference exactly (the open-loop experiment).
    pub(crate) controller: Option<Law>,
    pub(crate) config: ClosedLoopConfig,
    pub(crate) initial: State,
    pub(crate) steps: usize,
    pub(crate) reference: OwnedReference,
    pub(crate) planned: OwnedReference,
    pub(crate) ship: OwnedShip,
    pub(crate) force_samples: Arc<Vec<Vector3<f64>>>,
    pub(crate) force_parts: Vec<OwnedForcePart>,
    pub(crate) record_every: usize,
    pub(crate) metrics: MetricsSpec,
    /// Sensors, delays, drives and friction (ideal unless the scenario says otherwise).
    pub(crate) hardware: Hardware,
}

/// What a finished (or stopped, or diverged) run produced.
struct Outcome {
    status: RunStatus,
    metrics: Metrics,
    trajectory: Trajectory,
    last: Option<(usize, f64, Sample)>,
}

/// Recorded rows, flat and row-major, handed to numpy without copying.
#[derive(Default)]
struct Trajectory {
    t: Vec<f64>,
    q: Vec<f64>,
    qd: Vec<f64>,
    u: Vec<f64>,
    applied: Vec<f64>,
    sliding: Vec<f64>,
    gain: Vec<f64>,
}

impl Trajectory {
    fn with_capacity(rows: usize) -> Result<Self, std::collections::TryReserveError> {
        let mut t = Trajectory::default();
        t.t.try_reserve_exact(rows)?;
        for (v, width) in [
            (&mut t.q, 5),
            (&mut t.qd, 5),
            (&mut t.u, 3),
            (&mut t.applied, 3),
            (&mut t.sliding, 3),
            (&mut t.gain, 3),
        ] {
            v.try_reserve_exact(rows * width)?;
        }
        Ok(t)
    }

    fn push(&mut self, time: f64, s: &Sample) {
        self.t.push(time);
        self.q.extend(s.state.q.iter());
        self.qd.extend(s.state.qd.iter());
        self.u.extend(s.control.force.iter());
        self.applied.extend(s.applied.iter());
        self.sliding.extend(s.control.sliding.iter());
        self.gain.extend(s.control.gain.iter());
    }
}

/// Metrics always; every `every`-th sample (and the last) if `every > 0`; stops on request.
struct RunRecorder<'a> {
    metrics: MetricsAccumulator<'a>,
    every: usize,
    trajectory: Trajectory,
    last: Option<(usize, f64, Sample)>,
    last_pushed: Option<usize>,
    cancel: &'a StopFlag,
    failure: Option<Error>,
}

impl Recorder for RunRecorder<'_> {
    fn record(&mut self, step: usize, time: f64, sample: &Sample) -> bool {
        if let Err(e) = self.metrics.add(step, time, sample) {
            self.failure = Some(e);
            return false;
        }
        if self.every > 0 && step % self.every == 0 {
            self.trajectory.push(time, sample);
            self.last_pushed = Some(step);
        }
        self.last = Some((step, time, *sample));
        !self.cancel.should_stop(step)
    }
}

impl RunData {
    /// Rows a full record of this run holds.
    fn recorded_rows(&self) -> usize {
        match self.record_every {
            0 => 0,
            every => self.steps / every + 1 + usize::from(self.steps % every != 0),
        }
    }

    /// Builds the core's views of the signals (with phasor storage for the generators) and
    /// hands them to `f`.
    fn with_sources<R>(
        &self,
        f: impl FnOnce(&ReferenceSource<'_>, &ReferenceSource<'_>, &mut Disturbances<'_>) -> Result<R, Error>,
    ) -> Result<R, Error> {
        let mut sea_store: Vec<PhasorSlot> = match &self.ship {
            OwnedShip::Waves(c) => vec![PhasorSlot::EMPTY; c.len()],
            OwnedShip::Sampled(_) | OwnedShip::Record(..) => Vec::new(),
        };
        let ship = match &self.ship {
            OwnedShip::Waves(c) => {
                ShipSource::Waves(HarmonicCursor::new(HarmonicSum::new(c)?, &mut sea_store)?)
            }
            OwnedShip::Record(t, r) => ShipSource::Record(ShipRecord::new(t, r)?),
            OwnedShip::Sampled(v) => ShipSource::Sampled(signal(v)),
        };
        let mut stores: Vec<Vec<PhasorSlot>> = self.force_parts.iter().map(OwnedForcePart::storage).collect();
        let mut parts: Vec<ForcePart<'_>> = self
            .force_parts
            .iter()
            .zip(stores.iter_mut())
            .map(|(p, s)| p.view(s, None))
            .collect::<Result<_, _>>()?;
        let mut disturbances = Disturbances {
            ship,
            payload_force: PayloadForce {
                sampled: signal(&self.force_samples),
                parts: &mut parts,
            },
        };
        f(&self.reference.view(), &self.planned.view(), &mut disturbances)
    }

    /// Everything that can be checked without running: the signals cover the run, and the
    /// start is a state the model, the law and the metrics accept (a run of no steps).
    fn check(&self) -> Result<(), Error> {
        self.metrics.validate()?;
        self.initial.validate()?;
        self.with_sources(|reference, planned, disturbances| {
            reference.check(self.steps)?;
            planned.check(self.steps)?;
            disturbances.check(self.steps, self.config.t0, self.config.dt)?;
            self.check_start(reference, planned, disturbances)
        })
    }

    /// The start: the signals' first samples, the model at the initial state (or, for the
    /// open loop, at the reference's), the law's first output, the metrics' first sample.
    fn check_start(
        &self,
        reference: &ReferenceSource<'_>,
        planned: &ReferenceSource<'_>,
        disturbances: &mut Disturbances<'_>,
    ) -> Result<(), Error> {
        let t0 = self.config.t0;
        let inputs = disturbances.at(&self.plant, 0, t0)?;
        let r = reference.at(0, t0)?;
        r.validate()?;
        let mut metrics = MetricsAccumulator::new(self.metrics, *planned, t0, self.config.dt)?;
        let mut state = self.initial;
        if self.controller.is_none() {
            // The open loop's drives are on the reference; only the sway is the initial state's.
            let ([_, _, _, d, t], [_, _, _, dd, dt]) = (state.q_array(), state.qd_array());
            let (p, v) = (r.position, r.velocity);
            state = State::new([p.x, p.y, p.z, d, t], [v.x, v.y, v.z, dd, dt]);
        }
        let eom = EquationsOfMotion::on_rail(&self.plant, &state, &inputs.rail)?;
        let m = Measurement {
            time: t0,
            state,
            reference: r,
            ship: self.config.motion_reference_unit.then_some(inputs.ship),
        };
        let control = match &self.controller {
            Some(law) => law.output(&m, &law.initial_internal())?,
            None => ControlOutput {
                force: eom.sway_response(&r.acceleration, &inputs.payload_force)?.1,
                ..ControlOutput::default()
            },
        };
        eom.accelerations(&control.force, &inputs.payload_force)?;
        metrics.add(0, t0, &Sample::ideal(state, control))
    }

    /// Runs it; `Err` is a message for `MemoryError` (the record does not fit) or an input
    /// error met at the start.
    fn execute(&self, cancel: &StopFlag) -> Result<Result<Outcome, Error>, String> {
        let rows = self.recorded_rows();
        let trajectory = Trajectory::with_capacity(rows).map_err(|_| {
            format!(
                "recording {rows} rows of {} steps needs {:.3} GB, which could not be allocated: record fewer (record_every) or metrics only",
                self.steps,
                (rows * ROW_FLOATS * 8) as f64 / 1e9
            )
        })?;
        Ok(self.with_sources(|reference, planned, disturbances| {
            let (t0, dt) = (self.config.t0, self.config.dt);
            let mut recorder = RunRecorder {
                metrics: MetricsAccumulator::new(self.metrics, *planned, t0, dt)?,
                every: self.record_every,
                trajectory,
                last: None,
                last_pushed: None,
                cancel,
                failure: None,
            };
            let status = self.dispatch(self.steps, reference, disturbances, &mut recorder)?;
            if let Some(e) = recorder.failure {
                return Err(e);
            }
            if let (Some((step, time, sample)), true) = (recorder.last, self.record_every > 0) {
                if recorder.last_pushed != Some(step) {
                    recorder.trajectory.push(time, &sample);
                }
            }
            Ok(Outcome {
                metrics: recorder.metrics.finish(status == RunStatus::Completed),
                status,
                trajectory: recorder.trajectory,
                last: recorder.last,
            })
        }))
    }

    /// Runs `steps` steps (0: only the start, as [`RunData::check`] does).
    fn dispatch(
        &self,
        steps: usize,
        reference: &ReferenceSource<'_>,
        disturbances: &mut Disturbances<'_>,
        recorder: &mut RunRecorder<'_>,
    ) -> Result<RunStatus, Error> {
        /// The closed loop monomorphized for the concrete law (`Law::visit`).
        struct Closed<'a, 'r, 'd, 'c> {
            run: &'a RunData,
            steps: usize,
            reference: &'a ReferenceSource<'r>,
            disturbances: &'a mut Disturbances<'d>,
            recorder: &'a mut RunRecorder<'c>,
        }
        impl LawVisitor for Closed<'_, '_, '_, '_> {
            type Output = Result<RunStatus, Error>;
            fn visit<C: Controller>(self, c: &C) -> Self::Output {
                let run = self.run;
                run_closed_loop_with(
                    &run.plant,
                    c,
                    &run.config,
                    &run.hardware,
                    &run.initial,
                    self.steps,
                    self.reference,
                    self.disturbances,
                    self.recorder,
                )
            }
        }
        match &self.controller {
            Some(law) => law.visit(Closed {
                run: self,
                steps,
                reference,
                disturbances,
                recorder,
            }),
            None => {
                let [_, _, _, d, t] = self.initial.q_array();
                let [_, _, _, dd, dt] = self.initial.qd_array();
                integrate_prescribed_motion_into(
                    &self.plant,
                    self.config.dt,
                    self.config.t0,
                    steps,
                    [d, t],
                    [dd, dt],
                    reference,
                    disturbances,
                    recorder,
                )
            }
        }
    }
}

/// One closed-loop (or open-loop) run, described for Rust to expand and execute.
///
/// Built by ``offshore_crane.runs`` from a ``Scenario``; everything is checked here, so a
/// description that exists can run. All arguments are keywords.
#[pyclass(frozen, module = "offshore_crane._core", name = "RunDescription")]
pub(crate) struct PyRunDescription {
    pub(crate) data: Arc<RunData>,
}

#[pymethods]
impl PyRunDescription {
    #[new]
    #[pyo3(signature = (
        *, label, plant, model, controller, q0, qd0, dt, steps, t0, control_every,
        motion_reference_unit, reference, planned, ship=None, payload_force=None,
        force_parts=Vec::new(), record_every=1, target, arrival_time, move_start_time,
        position_tolerance=0.05, sway_tolerance=0.01, hardware=None
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        label: String,
        plant: PyRef<'_, PyCraneParams>,
        model: PyRef<'_, PyCraneParams>,
        controller: Option<Bound<'_, PyDict>>,
        q0: FloatArray<'_>,
        qd0: FloatArray<'_>,
        dt: f64,
        steps: u64,
        t0: f64,
        control_every: usize,
        motion_reference_unit: bool,
        reference: Bound<'_, PyAny>,
        planned: Bound<'_, PyAny>,
        ship: Option<Bound<'_, PyAny>>,
        payload_force: Option<FloatArray<'_>>,
        force_parts: Vec<PyRef<'_, PyForcePart>>,
        record_every: usize,
        target: FloatArray<'_>,
        arrival_time: f64,
        move_start_time: f64,
        position_tolerance: f64,
        sway_tolerance: f64,
        hardware: Option<Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let named = |e: PyErr| -> PyErr {
            Python::attach(|py| {
                let msg = e.value(py).to_string();
                PyErr::from_type(e.get_type(py), format!("run {label:?}: {msg}"))
            })
        };
        let build = || -> PyResult<RunData> {
            if steps == 0 || steps > MAX_STEPS {
                return Err(invalid(format!(
                    "steps = {steps} is not allowed: a run has 1 to 2^36 = {MAX_STEPS} steps (about 19 hours of computing at 1 us a step)"
                )));
            }
            let steps = usize::try_from(steps)
                .map_err(|_| invalid(format!("steps = {steps} does not fit this machine")))?;
            let (controller, hardware, timing) = parsed_setup(
                controller.as_ref(),
                &model,
                &plant,
                dt,
                control_every,
                hardware.as_ref(),
            )?;
            let ship = match ship {
                None => OwnedShip::Sampled(Arc::new(vec![ShipMotion::STILL])),
                Some(s) => match (s.cast::<PyWaveMotion>(), s.cast::<PyShipRecord>()) {
                    (Ok(w), _) => OwnedShip::Waves(Arc::clone(&w.get().components)),
                    (_, Ok(r)) => OwnedShip::Record(Arc::clone(&r.get().times), Arc::clone(&r.get().rows)),
                    _ => {
                        let a: FloatArray<'_> = s.extract().map_err(|_| {
                            invalid(
                                "ship must be None, a WaveMotion, a ShipRecord or a (9,) or (2N + 1, 9) array".to_string(),
                            )
                        })?;
                        let v = half_steps::<9>("ship", &a, steps)?;
                        OwnedShip::Sampled(Arc::new(v.into_iter().map(ShipMotion::from_array).collect()))
                    }
                },
            };
            let force_samples = match payload_force {
                None => vec![Vector3::zeros()],
                Some(a) => half_steps::<3>("payload_force", &a, steps)?
                    .into_iter()
                    .map(Vector3::from)
                    .collect(),
            };
            Ok(RunData {
                label: label.clone(),
                plant: plant.inner,
                controller,
                config: ClosedLoopConfig {
                    dt,
                    t0,
                    timing,
                    motion_reference_unit,
                },
                initial: State::new(vector::<5>("q0", &q0)?, vector::<5>("qd0", &qd0)?),
                steps,
                reference: reference_arg("reference", &reference, steps)?,
                planned: reference_arg("planned", &planned, steps)?,
                ship,
                force_samples: Arc::new(force_samples),
                force_parts: force_parts.iter().map(|p| p.inner.clone()).collect(),
                record_every,
                metrics: MetricsSpec {
                    target: vector::<3>("target", &target)?,
                    arrival_time,
                    move_start_time,
                    position_tolerance,
                    sway_tolerance,
                },
                hardware,
            })
        };
        let data = build().map_err(named)?;
        offshore_crane_core::integrate::check_step(dt)
            .and_then(|_| data.check())
            .map_err(|e| named(to_py(e, "")))?;
        let bytes = (data.recorded_rows() as u64).saturating_mul((ROW_FLOATS * 8) as u64);
        crate::memory::check(
            &format!(
                "recording {} rows ({} steps, every {})",
                data.recorded_rows(),
                data.steps,
                data.record_every
            ),
            bytes,
        )
        .map_err(|m| {
            named(PyMemoryError::new_err(format!(
                "{m}: record fewer rows (record_every) or metrics only (record_every = 0)"
            )))
        })?;
        Ok(PyRunDescription { data: Arc::new(data) })
    }

    /// The run's label (used in messages).
    #[getter]
    fn label(&self) -> &str {
        &self.data.label
    }

    /// Number of integrator steps.
    #[getter]
    fn steps(&self) -> usize {
        self.data.steps
    }

    /// Rows the recorded trajectory will hold (0 for metrics only).
    #[getter]
    fn recorded_rows(&self) -> usize {
        self.data.recorded_rows()
    }
}

/// What a run returned: its status, metrics, and the recorded trajectory (if asked for).
#[pyclass(frozen, module = "offshore_crane._core", name = "RunOutput")]
pub(crate) struct PyRunOutput {
    #[pyo3(get)]
    label: String,
    /// "completed", "diverged" or "stopped".
    #[pyo3(get)]
    status: &'static str,
    /// Empty for a completed run; what happened otherwise.
    #[pyo3(get)]
    message: String,
    /// For a diverged run, the cause ("rope length l reached ..."); else None.
    #[pyo3(get)]
    reason: Option<String>,
    /// The last recorded step and its time (the last good state for a diverged run).
    #[pyo3(get)]
    last_step: usize,
    #[pyo3(get)]
    last_time: f64,
    last_q: [f64; 5],
    last_qd: [f64; 5],
    #[pyo3(get)]
    metrics: Py<PyDict>,
    #[pyo3(get)]
    t: Py<PyAny>,
    #[pyo3(get)]
    q: Py<PyAny>,
    #[pyo3(get)]
    qd: Py<PyAny>,
    #[pyo3(get)]
    u: Py<PyAny>,
    /// The force the drives applied over the step from each recorded time, N (the command
    /// itself with ideal hardware).
    #[pyo3(get)]
    applied: Py<PyAny>,
    #[pyo3(get)]
    sliding: Py<PyAny>,
    #[pyo3(get)]
    gain: Py<PyAny>,
}

#[pymethods]
impl PyRunOutput {
    /// q at the last recorded step.
    #[getter]
    fn last_q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(py, self.last_q.to_vec(), &[5])
    }

    /// qd at the last recorded step.
    #[getter]
    fn last_qd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(py, self.last_qd.to_vec(), &[5])
    }

    fn __repr__(&self) -> String {
        format!(
            "RunOutput(label={:?}, status={:?}, last_time={:?})",
            self.label, self.status, self.last_time
        )
    }
}

fn to_python(py: Python<'_>, data: &RunData, outcome: Outcome) -> PyResult<PyRunOutput> {
    let Outcome {
        status,
        metrics,
        trajectory: tr,
        last,
    } = outcome;
    let (last_step, last_time, last_sample) = last.unwrap_or((0, data.config.t0, Sample::default()));
    let (name, message, reason) = match status {
        RunStatus::Completed => ("completed", String::new(), None),
        RunStatus::Stopped { step, time } => (
            "stopped",
            format!("stopped after t = {time:?} s (step {step}): interrupted"),
            None,
        ),
        RunStatus::Diverged(d) => ("diverged", d.to_string(), Some(d.cause.to_string())),
    };
    let d = PyDict::new(py);
    for (k, v) in Metrics::NAMES.iter().zip(metrics.values()) {
        d.set_item(*k, v)?;
    }
    let n = tr.t.len();
    Ok(PyRunOutput {
        label: data.label.clone(),
        status: name,
        message,
        reason,
        last_step,
        last_time,
        last_q: last_sample.state.q_array(),
        last_qd: last_sample.state.qd_array(),
        metrics: d.unbind(),
        t: array(py, tr.t, &[n])?.unbind(),
        q: array(py, tr.q, &[n, 5])?.unbind(),
        qd: array(py, tr.qd, &[n, 5])?.unbind(),
        u: array(py, tr.u, &[n, 3])?.unbind(),
        applied: array(py, tr.applied, &[n, 3])?.unbind(),
        sliding: array(py, tr.sliding, &[n, 3])?.unbind(),
        gain: array(py, tr.gain, &[n, 3])?.unbind(),
    })
}

type Executed = Result<Result<Outcome, Error>, String>;

fn finish(py: Python<'_>, data: &RunData, executed: Executed) -> PyResult<PyRunOutput> {
    match executed {
        Ok(Ok(outcome)) => to_python(py, data, outcome),
        Ok(Err(e)) => Err(to_py(e, &format!("run {:?}", data.label))),
        Err(message) => Err(PyMemoryError::new_err(format!("run {:?}: {message}", data.label))),
    }
}

/// A KeyboardInterrupt that carries what was computed (`results`).
fn interrupted(py: Python<'_>, e: PyErr, results: Bound<'_, PyAny>) -> PyErr {
    if e.is_instance_of::<PyKeyboardInterrupt>(py) {
        let _ = e.value(py).setattr("results", results);
    }
    e
}

/// Runs one description; Ctrl-C stops it and raises KeyboardInterrupt (with the stopped run
/// as ``.results[0]``).
#[pyfunction]
pub(crate) fn run(py: Python<'_>, description: PyRef<'_, PyRunDescription>) -> PyResult<PyRunOutput> {
    let data = Arc::clone(&description.data);
    let (executed, interrupt) = run_on_caller(py, |cancel| data.execute(cancel))?;
    let out = finish(py, &data, executed)?;
    match interrupt {
        None => Ok(out),
        Some(e) => {
            let list = PyList::new(py, [Py::new(py, out)?])?;
            Err(interrupted(py, e, list.into_any()))
        }
    }
}

/// The thread pool of the last batch, reused while the same size is asked for.
static POOL: Mutex<Option<(usize, Arc<rayon::ThreadPool>)>> = Mutex::new(None);

pub(crate) fn pool(threads: usize) -> PyResult<Arc<rayon::ThreadPool>> {
    let mut cached = POOL.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    if let Some((n, p)) = cached.as_ref() {
        if *n == threads {
            return Ok(Arc::clone(p));
        }
    }
    let p = Arc::new(
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| invalid(format!("could not start {threads} threads: {e}")))?,
    );
    *cached = Some((threads, Arc::clone(&p)));
    Ok(p)
}

/// The threads a batch of `jobs` runs on: `requested` (None: every core), capped at the cores
/// and at the number of runs, which is all that can help.
pub(crate) fn batch_threads(requested: Option<usize>, jobs: usize) -> PyResult<usize> {
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
    match requested {
        Some(0) => Err(invalid(
            "threads = 0 is not allowed: must be >= 1 (or None for every core)".to_string(),
        )),
        Some(n) => Ok(n.min(cores).min(jobs.max(1))),
        None => Ok(cores.min(jobs.max(1))),
    }
}

/// Runs descriptions in parallel threads; results in order. A run that diverges is a result
/// with its status. Ctrl-C stops every run and raises KeyboardInterrupt with ``.results``:
/// the finished runs complete, the others stopped where they were.
#[pyfunction]
#[pyo3(signature = (descriptions, threads=None))]
pub(crate) fn run_batch(
    py: Python<'_>,
    descriptions: Vec<PyRef<'_, PyRunDescription>>,
    threads: Option<usize>,
) -> PyResult<Vec<PyRunOutput>> {
    let data: Vec<Arc<RunData>> = descriptions.iter().map(|d| Arc::clone(&d.data)).collect();
    let rows: u64 = data.iter().map(|d| d.recorded_rows() as u64).sum();
    crate::memory::check(
        &format!("recording the batch's {rows} rows"),
        rows.saturating_mul((ROW_FLOATS * 8) as u64),
    )
    .map_err(|m| {
        PyMemoryError::new_err(format!(
            "{m}: record fewer rows (record_every) or run fewer at once"
        ))
    })?;
    let threads = batch_threads(threads, data.len())?;
    let (executed, interrupt) = if threads == 1 {
        run_on_caller(py, |cancel| {
            data.iter().map(|d| d.execute(cancel)).collect::<Vec<_>>()
        })?
    } else {
        let pool = pool(threads)?;
        run_interruptibly(py, |cancel| {
            pool.install(|| data.par_iter().map(|d| d.execute(cancel)).collect::<Vec<_>>())
        })?
    };
    let mut outputs = Vec::with_capacity(data.len());
    for (d, e) in data.iter().zip(executed) {
        outputs.push(finish(py, d, e)?);
    }
    match interrupt {
        None => Ok(outputs),
        Some(e) => {
            let items = outputs
                .into_iter()
                .map(|o| Py::new(py, o))
                .collect::<PyResult<Vec<_>>>()?;
            let list = PyList::new(py, items)?;
            Err(interrupted(py, e, list.into_any()))
        }
    }
}
