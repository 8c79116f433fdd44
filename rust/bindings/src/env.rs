//! Episodes stepped one control period per call: the fast path of the Gymnasium environments
//! (`offshore_crane.envs`).
//!
//! An [`Episode`](PyEpisode) is a run description (a `RunDescription`: plant, sea, planned
//! move, base controller) expanded step by step instead of all at once. Each `step(action)`
//! evaluates the base controller at the sample (the digital controller of the simulator's
//! sampled loop, bit for bit), adds the action (a residual scaled by `action_scale`, or the
//! whole force), holds the force for one control period of `control_every` RK4 steps through
//! the plant with the sea generated at every stage, and returns the observation, the reward
//! and whether the episode ended. An `EpisodeBatch` steps many in parallel threads with the GIL
//! released; each episode runs the same code as alone, so the trajectories are identical.
//!
//! The sea's cursor keeps its phasors and state in the episode's storage between calls
//! ([`CursorStorage`]) and resumes from it, so that an episode stepped period by period reads
//! the very numbers a whole run reads, without copying the cursor's kilobyte of state.

use crate::arrays::{array, step_vector, table, vector, FloatArray};
use crate::errors::invalid;
use crate::interrupt::{
    run_holding_gil, run_on_caller, run_split, signal_before_return, StopFlag, SHORT_STEPS, SPLIT_ABOVE_STEPS,
};
use crate::run::{batch_threads, pool, signal, OwnedShip, PyRunDescription, RunData};
use crate::sources::CursorStorage;
use nalgebra::Vector3;
use numpy::{PyArray1, PyReadonlyArray1};
use offshore_crane_core::closed_loop::{ControlTiming, SampledStepper};
use offshore_crane_core::control::{Controller, Law};
use offshore_crane_core::disturbance::Disturbances;
use offshore_crane_core::signal::force::ForcePart;
use offshore_crane_core::signal::measured::ShipRecord;
use offshore_crane_core::signal::PayloadForce;
use offshore_crane_core::{ActuatedReference, Divergence, Error, ShipMotion, ShipSource, State};
use pyo3::prelude::*;
use std::sync::Arc;

/// Observation length without and with a motion reference unit: q (5), qd (5), the planned
/// reference's position, velocity and acceleration (3 each), then the ship's motion (9).
const OBSERVATION: usize = 19;
const OBSERVATION_WITH_SHIP: usize = OBSERVATION + 9;

/// The weights of the reward (see `docs/learning.md`).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Reward {
    /// Per m^2 s of tracking error |p - p_ref|^2 of the actuated axes [x, y, l].
    tracking: f64,
    /// Per rad^2 s of sway delta^2 + theta^2.
    sway: f64,
    /// Per s of |action|^2 (the action is dimensionless, in [-1, 1]^3).
    effort: f64,
    /// Once, when the crane has arrived and settled.
    arrival: f64,
    /// Once, subtracted when the plant diverges.
    divergence: f64,
}

/// How an episode turns actions into forces and scores them; the same for every episode of an
/// environment.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Setup {
    /// The action is added to the base controller's force (true) or is the force (false).
    residual: bool,
    /// Force per unit action, N, per axis.
    scale: [f64; 3],
    reward: Reward,
    /// How long the crane must stay in the settling band after arrival to end the episode, s.
    settle_time: f64,
}

/// How an episode ended.
#[derive(Clone, Debug, PartialEq)]
enum Ending {
    Running,
    Arrived,
    TimeLimit,
    Diverged(String),
    /// Ctrl-C stopped a step part-way through its period: the episode must be reset.
    Stopped,
}

impl Ending {
    fn name(&self) -> &'static str {
        match self {
            Ending::Running => "running",
            Ending::Arrived => "arrived",
            Ending::TimeLimit => "time_limit",
            Ending::Diverged(_) => "diverged",
            Ending::Stopped => "stopped",
        }
    }
}

/// What one step returned.
#[derive(Clone, Copy, Debug, Default)]
struct Step {
    reward: f64,
    terminated: bool,
    truncated: bool,
}

/// Where the signal generators' cursors were left between calls.
#[derive(Clone)]
struct Cursors {
    sea: CursorStorage<3>,
    /// A measured record's last interval (its search hint).
    record_interval: usize,
    gusts: Vec<CursorStorage<1>>,
}

impl Cursors {
    fn new(data: &RunData) -> Cursors {
        let sea = match &data.ship {
            OwnedShip::Waves(c) => CursorStorage::new(c.len()),
            OwnedShip::Record(..) | OwnedShip::Sampled(_) => CursorStorage::default(),
        };
        Cursors {
            gusts: data.force_parts.iter().map(|p| p.storage()).collect(),
            sea,
            record_interval: 0,
        }
    }

    /// Runs `f` on the disturbances with the generators' cursors where they were left, and
    /// puts the cursors away again.
    fn with<R>(
        &mut self,
        data: &RunData,
        f: impl FnOnce(&mut Disturbances<'_>) -> Result<R, Error>,
    ) -> Result<R, Error> {
        let ship = match &data.ship {
            OwnedShip::Waves(c) => ShipSource::Waves(self.sea.cursor(c)?),
            // Checked whole when the description was built; resumed where it was left.
            OwnedShip::Record(t, r) => ShipSource::Record(ShipRecord::resume(t, r, self.record_interval)),
            OwnedShip::Sampled(v) => ShipSource::Sampled(signal(v)),
        };
        let mut parts = data
            .force_parts
            .iter()
            .zip(self.gusts.iter_mut())
            .map(|(p, s)| p.view(s))
            .collect::<Result<Vec<ForcePart<'_>>, Error>>()?;
        let mut d = Disturbances {
            ship,
            payload_force: PayloadForce {
                sampled: signal(&data.force_samples),
                parts: &mut parts,
            },
        };
        let out = f(&mut d);
        // The cursors' states are in their storage already; a record keeps its search hint.
        if let ShipSource::Record(r) = &d.ship {
            self.record_interval = r.state();
        }
        out
    }
}

/// Where an episode that did not finish a period (a divergence, or Ctrl-C part-way) stays: the
/// period's start, the last state it returned. Kept in place of stepping a copy of the whole
/// loop and writing it back (4 kB with the MPC's warm start and DPF's delay line: two copies a
/// period, a quarter of a one-step period's instructions).
#[derive(Clone, Copy)]
struct PeriodStart {
    /// Integrator steps taken, and the time then.
    k: usize,
    time: f64,
    y: State,
    ship: ShipMotion,
}

impl PeriodStart {
    fn of<C: Controller + Copy>(stepper: &SampledStepper<C>) -> PeriodStart {
        PeriodStart {
            k: stepper.steps(),
            time: stepper.time(),
            y: *stepper.state(),
            ship: stepper.disturbances().ship,
        }
    }
}

/// An episode's whole state: the description, the core's sampled loop (plant, base controller
/// and its internal states, held force), the signals' cursors and the episode's score.
#[derive(Clone)]
struct EpisodeCore {
    data: Arc<RunData>,
    setup: Setup,
    /// The simulator's sampled loop, stepped one control period per call; its law is the base
    /// controller (None: the action is the whole force).
    stepper: SampledStepper<Option<Law>>,
    /// The controller tracks the planned reference itself (TP-SMC, TP-PD): it is evaluated once.
    same_references: bool,
    /// The planned reference at the current step (the observation's; ASMC's own is its target).
    planned: ActuatedReference,
    cursors: Cursors,
    /// The force held over the last period (the base controller's plus or replaced by the
    /// action), N; zero before the first step.
    force: Vector3<f64>,
    /// Integrator steps spent in the settling band since arrival.
    settled: usize,
    ending: Ending,
    /// Set when a period was not finished: what the episode shows from then on (the loop is
    /// past it, and is not stepped again).
    unfinished: Option<PeriodStart>,
}

impl EpisodeCore {
    fn new(data: Arc<RunData>, setup: Setup) -> Result<EpisodeCore, String> {
        if data.config.timing == ControlTiming::Continuous {
            return Err("an environment steps a sampled controller: control_mode must be 'sampled'".into());
        }
        if !data.hardware.is_ideal() {
            return Err(
                "an environment runs the ideal crane: hardware (sensors, delays, drives, friction) is not supported"
                    .into(),
            );
        }
        let base: Option<Law> = match (&data.controller, setup.residual) {
            (_, false) => None,
            (None, true) => {
                return Err(
                    "a residual action is added to the base controller's force, and the description has none (an open-loop run): use residual = False for whole forces"
                        .into(),
                )
            }
            (Some(law), true) => Some(*law),
        };
        let mut cursors = Cursors::new(&data);
        let stepper = cursors
            .with(&data, |d| {
                SampledStepper::new(
                    &data.plant,
                    base,
                    &data.config,
                    &data.initial,
                    &data.reference.view(),
                    d,
                )
            })
            .map_err(|e| e.to_string())?;
        let mut episode = EpisodeCore {
            same_references: data.reference.same_as(&data.planned),
            stepper,
            planned: ActuatedReference::default(),
            cursors,
            force: Vector3::zeros(),
            settled: 0,
            ending: Ending::Running,
            unfinished: None,
            setup,
            data,
        };
        episode.read_planned().map_err(|e| e.to_string())?;
        Ok(episode)
    }

    /// Why the episode ended (empty while it runs).
    fn message(&self) -> String {
        let spec = &self.data.metrics;
        let band = format!(
            "the actuated axes within {} m of the target {:?} and both sway angles within {} rad for {} s, from the planned arrival at {} s on",
            spec.position_tolerance, spec.target, spec.sway_tolerance, self.setup.settle_time, spec.arrival_time
        );
        match &self.ending {
            Ending::Running => String::new(),
            Ending::Arrived => format!("arrived at {} s: {band}", self.time()),
            Ending::TimeLimit => format!(
                "the time limit ({} steps of {} s, to {} s) came before the crane settled ({band})",
                self.data.steps,
                self.data.config.dt,
                self.time()
            ),
            Ending::Diverged(m) => m.clone(),
            Ending::Stopped => {
                "Ctrl-C stopped a step part-way through its control period; reset the episode".into()
            }
        }
    }

    /// Where the episode is: the loop's step, or the start of a period it did not finish.
    fn shown(&self) -> PeriodStart {
        self.unfinished.unwrap_or_else(|| PeriodStart::of(&self.stepper))
    }

    /// The time of the current step, `t0 + k dt`.
    fn time(&self) -> f64 {
        self.shown().time
    }

    /// The planned reference at the current step: the controller's own when it tracks it
    /// (read at its sample), else read here.
    fn read_planned(&mut self) -> Result<(), Error> {
        let k = self.stepper.steps();
        self.planned = match (self.same_references, self.stepper.reference()) {
            (true, Some(reference)) => *reference,
            _ => self.data.planned.at(2 * k, self.time())?,
        };
        Ok(())
    }

    /// The observation: its first `observation_len()` values.
    fn observation(&self) -> [f64; OBSERVATION_WITH_SHIP] {
        let shown = self.shown();
        let ([x, y, l, d, t], [vx, vy, vl, vd, vt]) = (shown.y.q_array(), shown.y.qd_array());
        let r = &self.planned;
        let (p, v, a) = (r.position, r.velocity, r.acceleration);
        let [z, dz, ddz, f, df, ddf, g, dg, ddg] = shown.ship.to_array();
        [
            x, y, l, d, t, vx, vy, vl, vd, vt, p.x, p.y, p.z, v.x, v.y, v.z, a.x, a.y, a.z, z, dz, ddz, f,
            df, ddf, g, dg, ddg,
        ]
    }

    /// Writes the observation into `out` (of `observation_len()` values).
    fn observe_into(&self, out: &mut [f64]) {
        for (o, v) in out.iter_mut().zip(self.observation()) {
            *o = v;
        }
    }

    fn observation_len(&self) -> usize {
        if self.data.config.motion_reference_unit {
            OBSERVATION_WITH_SHIP
        } else {
            OBSERVATION
        }
    }

    /// Integrator steps the next control period takes: a whole period, or what is left of the
    /// time limit.
    fn period_steps(&self) -> usize {
        let k = self.stepper.steps();
        self.stepper.every().min(self.data.steps.saturating_sub(k))
    }

    /// One control period under `action`: the base controller's force from its sample at the
    /// period's start (zero without one) plus, or replaced by, the scaled action, held through
    /// the period. An error is a divergence, and `Ok(false)` is `stop` asking to stop
    /// part-way: either way the episode stays at the period's start (`unfinished`).
    fn advance(&mut self, action: &[f64; 3], stop: &StopFlag) -> Result<bool, Error> {
        let scaled = Vector3::from(*action).component_mul(&Vector3::from(self.setup.scale));
        let base = self.stepper.control().force;
        self.force = if self.setup.residual {
            base + scaled
        } else {
            scaled
        };
        let start = PeriodStart::of(&self.stepper);
        self.stepper.hold(self.force);
        let steps = self.period_steps();
        let data = &*self.data;
        let reference = data.reference.view();
        let stepper = &mut self.stepper;
        let completed = self.cursors.with(data, |d| {
            for _ in 0..steps {
                if stop.should_stop(stepper.steps()) {
                    return Ok(false);
                }
                stepper.step(&reference, d)?;
            }
            Ok(true)
        });
        // On a divergence the episode stays at the period's start, the last state it returned
        // (docs/learning.md); `step` names that state.
        if !matches!(completed, Ok(true)) {
            self.unfinished = Some(start);
        }
        if !completed? {
            return Ok(false);
        }
        self.read_planned()?;
        Ok(true)
    }

    /// One control period; polls `stop` as a run does, and a stop part-way ends the episode
    /// ([`Ending::Stopped`]: the caller raises the KeyboardInterrupt).
    fn step(&mut self, action: &[f64; 3], stop: &StopFlag) -> Step {
        // The reward integrates over the time this period lasts (the last may be shorter).
        let steps = self.period_steps();
        let period = steps as f64 * self.data.config.dt;
        let r = self.setup.reward;
        match self.advance(action, stop) {
            Ok(true) => {}
            Ok(false) => {
                self.ending = Ending::Stopped;
                return Step {
                    reward: 0.0,
                    terminated: false,
                    truncated: true,
                };
            }
            Err(e) => {
                let at = self.shown();
                let (step, time, q, qd) = (at.k, at.time, at.y.q_array(), at.y.qd_array());
                // The loop names the integrator step it diverged after; the episode names the
                // start of the period, the state it stays at.
                let e = match e {
                    Error::Diverged(Divergence { cause, .. }) => Error::Diverged(Divergence {
                        step,
                        time,
                        q,
                        qd,
                        cause,
                    }),
                    other => other.diverged_at(step, time, q, qd),
                };
                self.ending = Ending::Diverged(e.to_string());
                return Step {
                    reward: -r.divergence,
                    terminated: true,
                    truncated: false,
                };
            }
        }
        let q = self.stepper.state().q_array();
        let p = Vector3::new(q[0], q[1], q[2]);
        let tracking = (p - self.planned.position).norm_squared();
        let sway = q[3] * q[3] + q[4] * q[4];
        let effort: f64 = action.iter().map(|v| v * v).sum();
        let mut reward = -period * (r.tracking * tracking + r.sway * sway + r.effort * effort);
        let spec = &self.data.metrics;
        let target = Vector3::from(spec.target);
        let in_band = self.time() >= spec.arrival_time
            && (p - target).amax() <= spec.position_tolerance
            && q[3].abs().max(q[4].abs()) <= spec.sway_tolerance;
        // Counted in integrator steps (a float sum of periods could end one period late): the
        // band must hold for the first whole number of steps that covers settle_time.
        self.settled = if in_band { self.settled + steps } else { 0 };
        let needed = (self.setup.settle_time / self.data.config.dt - 1e-9).ceil();
        let terminated = in_band && self.settled as f64 >= needed;
        let truncated = !terminated && self.stepper.steps() >= self.data.steps;
        if terminated {
            reward += r.arrival;
            self.ending = Ending::Arrived;
        } else if truncated {
            self.ending = Ending::TimeLimit;
        }
        Step {
            reward,
            terminated,
            truncated,
        }
    }
}

fn positive_or_zero(name: &str, v: f64) -> PyResult<f64> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(invalid(format!(
            "{name} = {v:?} is not allowed: must be finite and >= 0"
        )))
    }
}

/// One episode of the crane environment, stepped one control period per call.
///
/// Parameters
/// ----------
/// description : RunDescription
///     The episode's plant, sea, planned move and base controller; its steps are the time limit.
///     The controller must be sampled, the hardware ideal.
/// residual : bool
///     True: the action is added to the base controller's force; False: it is the force.
/// action_scale : (3,) array
///     N per unit action for fx, fy, fl (> 0).
/// reward : (5,) array
///     Weights [tracking, sway, effort, arrival, divergence] (>= 0), see ``docs/learning.md``.
/// settle_time : float
///     Time in the settling band after arrival that ends the episode, s (>= 0).
#[pyclass(module = "offshore_crane._core", name = "Episode")]
pub(crate) struct PyEpisode {
    core: EpisodeCore,
}

#[pymethods]
impl PyEpisode {
    #[new]
    #[pyo3(signature = (description, *, residual, action_scale, reward, settle_time))]
    fn new(
        description: PyRef<'_, PyRunDescription>,
        residual: bool,
        action_scale: FloatArray<'_>,
        reward: FloatArray<'_>,
        settle_time: f64,
    ) -> PyResult<Self> {
        let scale = vector::<3>("action_scale", &action_scale)?;
        if let Some(s) = scale.iter().find(|s| !(s.is_finite() && **s > 0.0)) {
            return Err(invalid(format!(
                "action_scale has {s:?}: every scale must be finite and > 0 N per unit action"
            )));
        }
        let [tracking, sway, effort, arrival, divergence] = vector::<5>("reward", &reward)?;
        let reward = Reward {
            tracking: positive_or_zero("reward tracking weight", tracking)?,
            sway: positive_or_zero("reward sway weight", sway)?,
            effort: positive_or_zero("reward effort weight", effort)?,
            arrival: positive_or_zero("reward arrival bonus", arrival)?,
            divergence: positive_or_zero("reward divergence penalty", divergence)?,
        };
        let setup = Setup {
            residual,
            scale,
            reward,
            settle_time: positive_or_zero("settle_time", settle_time)?,
        };
        let data = Arc::clone(&description.data);
        let label = data.label.clone();
        let core = EpisodeCore::new(data, setup).map_err(|m| invalid(format!("run {label:?}: {m}")))?;
        Ok(PyEpisode { core })
    }

    /// The observation now: q, qd, the planned reference (position, velocity, acceleration)
    /// and, with a motion reference unit, the ship's motion.
    fn observation<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let n = self.core.observation_len();
        array(
            py,
            self.core.observation().iter().take(n).copied().collect(),
            &[n],
        )
    }

    /// One control period: (observation, reward, terminated, truncated). A diverged plant
    /// terminates the episode (``status == "diverged"``, ``message`` says why); stepping an
    /// episode that has ended is refused.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        action: &Bound<'py, PyAny>,
    ) -> PyResult<(Bound<'py, PyAny>, f64, bool, bool)> {
        let a = checked_action(&step_vector::<3>("action", action)?, "action")?;
        self.core_ready()?;
        let core = &mut self.core;
        let (s, interrupt) = if core.period_steps() <= SHORT_STEPS {
            (run_holding_gil(|stop| core.step(&a, stop)), None)
        } else {
            run_on_caller(py, |stop| core.step(&a, stop))?
        };
        let observation = self.observation(py)?;
        if let Some(e) = interrupt.or_else(|| signal_before_return(py)) {
            // Stopped part-way, or finished just before the signal was seen: either way the
            // caller never gets this step's result, so the episode ends and must be reset.
            self.core.ending = Ending::Stopped;
            return Err(e);
        }
        Ok((observation, s.reward, s.terminated, s.truncated))
    }

    /// "running", "arrived", "time_limit", "diverged" or "stopped" (Ctrl-C during a step).
    #[getter]
    fn status(&self) -> &'static str {
        self.core.ending.name()
    }

    /// Why the episode ended: the band it settled in, the time limit it reached, or why it
    /// diverged or stopped (empty while it runs).
    #[getter]
    fn message(&self) -> String {
        self.core.message()
    }

    /// Time now, s.
    #[getter]
    fn time(&self) -> f64 {
        self.core.time()
    }

    /// q now.
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(py, self.core.shown().y.q_array().to_vec(), &[5])
    }

    /// qd now.
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(py, self.core.shown().y.qd_array().to_vec(), &[5])
    }

    /// The ship's motion now [z, dz, ddz, phi, dphi, ddphi, psi, dpsi, ddpsi].
    #[getter]
    fn ship<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(py, self.core.shown().ship.to_array().to_vec(), &[9])
    }

    /// The force held over the last period [fx, fy, fl], N (zero before the first step).
    #[getter]
    fn force<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        array(py, self.core.force.as_slice().to_vec(), &[3])
    }

    /// Integrator steps per control period.
    #[getter]
    fn control_every(&self) -> usize {
        self.core.stepper.every()
    }

    /// Length of the observation.
    #[getter]
    fn observation_size(&self) -> usize {
        self.core.observation_len()
    }
}

impl PyEpisode {
    fn core_ready(&self) -> PyResult<()> {
        match &self.core.ending {
            Ending::Running => Ok(()),
            e => Err(invalid(format!(
                "the episode has ended ({}); reset the environment",
                e.name()
            ))),
        }
    }
}

/// An action: three finite numbers in [-1, 1] (not clipped: a value outside is refused).
fn checked_action(a: &[f64; 3], name: &str) -> PyResult<[f64; 3]> {
    for (i, v) in a.iter().enumerate() {
        if !(v.is_finite() && v.abs() <= 1.0) {
            return Err(invalid(format!(
                "{name}[{i}] = {v:?} is not allowed: actions are in [-1, 1] (scaled by ActionSettings.scale to newtons); clip them in the policy if it can leave the box"
            )));
        }
    }
    Ok(*a)
}

/// Many episodes stepped together in parallel threads (the GIL released); see ``Episode``.
///
/// Parameters
/// ----------
/// episodes : list of Episode
///     Copied: the batch steps its own. All must have the same observation size.
/// threads : int, optional
///     Threads to step them on (default: every core). More threads than cores or episodes
///     cannot help and are not started: ``threads`` says how many are used.
#[pyclass(module = "offshore_crane._core", name = "EpisodeBatch")]
pub(crate) struct PyEpisodeBatch {
    cores: Vec<EpisodeCore>,
    threads: usize,
    /// Every episode's observation length.
    size: usize,
    /// Which episodes the last step ended (terminated or truncated): the next step's
    /// autoresets. All false after a step Ctrl-C stopped: its episodes must be reset, not
    /// autoreset.
    ended: Vec<bool>,
}

#[pymethods]
impl PyEpisodeBatch {
    #[new]
    #[pyo3(signature = (episodes, threads=None))]
    fn new(episodes: Vec<PyRef<'_, PyEpisode>>, threads: Option<usize>) -> PyResult<Self> {
        if episodes.is_empty() {
            return Err(invalid(
                "episodes is empty: a batch needs at least one".to_string(),
            ));
        }
        let cores: Vec<EpisodeCore> = episodes.iter().map(|e| e.core.clone()).collect();
        let size = cores.first().map_or(0, EpisodeCore::observation_len);
        if let Some((i, c)) = cores
            .iter()
            .enumerate()
            .find(|(_, c)| c.observation_len() != size)
        {
            return Err(invalid(format!(
                "episodes[{i}] observes {} values but episodes[0] {size}: every episode needs the same motion_reference_unit",
                c.observation_len()
            )));
        }
        Ok(PyEpisodeBatch {
            threads: batch_threads(threads, cores.len())?,
            ended: vec![false; cores.len()],
            cores,
            size,
        })
    }

    fn __len__(&self) -> usize {
        self.cores.len()
    }

    /// The threads the batch steps on: the requested number, at most the cores and the
    /// episodes.
    #[getter]
    fn threads(&self) -> usize {
        self.threads
    }

    /// Replaces episode i (a reset) with a copy of `episode`.
    fn set(&mut self, i: usize, episode: PyRef<'_, PyEpisode>) -> PyResult<()> {
        let (n, size) = (self.cores.len(), self.size);
        let slot = self
            .cores
            .get_mut(i)
            .ok_or_else(|| invalid(format!("episode index {i} is out of range for a batch of {n}")))?;
        if episode.core.observation_len() != size {
            return Err(invalid(format!(
                "the episode observes {} values but the batch {size}: every episode needs the same motion_reference_unit",
                episode.core.observation_len()
            )));
        }
        *slot = episode.core.clone();
        Ok(())
    }

    /// Every episode's observation, shape (N, size).
    fn observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let size = self.size;
        let mut out = vec![0.0; self.cores.len() * size];
        for (c, o) in self.cores.iter().zip(out.chunks_mut(size)) {
            c.observe_into(o);
        }
        array(py, out, &[self.cores.len(), size])
    }

    /// Steps every episode not in `skip` by one control period under its row of `actions`
    /// (N, 3); skipped episodes (just reset) stay where they are, with reward 0. Returns
    /// (observations (N, size), rewards, terminated, truncated).
    #[pyo3(signature = (actions, skip=None))]
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: FloatArray<'py>,
        skip: Option<PyReadonlyArray1<'py, bool>>,
    ) -> PyResult<(
        Bound<'py, PyAny>,
        Bound<'py, PyAny>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        let n = self.cores.len();
        let a = table::<3>("actions", &actions, Some(n))?;
        let skip = match skip {
            None => vec![false; n],
            Some(s) => s
                .as_slice()
                .map(<[bool]>::to_vec)
                .unwrap_or_else(|_| s.as_array().to_vec()),
        };
        if skip.len() != n {
            return Err(invalid(format!(
                "skip has {} entries for a batch of {n}",
                skip.len()
            )));
        }
        for (i, ((row, skipped), core)) in a.iter().zip(&skip).zip(&self.cores).enumerate() {
            if !skipped {
                if !row.iter().all(|v| v.is_finite() && v.abs() <= 1.0) {
                    checked_action(row, &format!("actions[{i}]"))?;
                }
                if core.ending != Ending::Running {
                    return Err(invalid(format!(
                        "episode {i} has ended ({}); reset it before stepping",
                        core.ending.name()
                    )));
                }
            }
        }
        let size = self.size;
        let mut observations = vec![0.0; n * size];
        let cores = &mut self.cores;
        // Each episode steps and writes its observation in the worker thread; Ctrl-C stops the
        // episodes part-way (each then must be reset) and raises KeyboardInterrupt.
        let work =
            |stop: &StopFlag, ((c, out), (a, skip)): ((&mut EpisodeCore, &mut [f64]), (&[f64; 3], &bool))| {
                let step = if *skip { Step::default() } else { c.step(a, stop) };
                c.observe_into(out);
                step
            };
        let work_steps: usize = cores
            .iter()
            .zip(&skip)
            .filter(|(_, skipped)| !**skipped)
            .map(|(c, _)| c.period_steps())
            .sum();
        let items = cores
            .iter_mut()
            .zip(observations.chunks_mut(size))
            .zip(a.iter().zip(&skip));
        // A short call runs on the calling thread, whatever `threads` says: waking a second
        // thread costs more than it saves (SPLIT_ABOVE_STEPS).
        let (steps, interrupt): (Vec<Step>, _) = if self.threads == 1 || work_steps <= SPLIT_ABOVE_STEPS {
            run_on_caller(py, |stop| items.map(|item| work(stop, item)).collect())?
        } else {
            run_split(py, &*pool(self.threads)?, items.collect(), self.threads, work)?
        };
        let rewards: Vec<f64> = steps.iter().map(|s| s.reward).collect();
        let out = (
            array(py, observations, &[n, size])?,
            array(py, rewards, &[n])?,
            PyArray1::from_vec(py, steps.iter().map(|s| s.terminated).collect()),
            PyArray1::from_vec(py, steps.iter().map(|s| s.truncated).collect()),
        );
        if let Some(e) = interrupt.or_else(|| signal_before_return(py)) {
            // Every episode stepped ends, those that finished their period too: the caller
            // never gets their results, so none may go on out of step with it. None is an
            // episode to autoreset: the caller resets the batch.
            self.ended.fill(false);
            for (core, skipped) in self.cores.iter_mut().zip(&skip) {
                if !skipped {
                    core.ending = Ending::Stopped;
                }
            }
            return Err(e);
        }
        for (ended, s) in self.ended.iter_mut().zip(&steps) {
            *ended = s.terminated || s.truncated;
        }
        Ok(out)
    }

    /// How many episodes the last step ended (terminated or truncated): 0 tells the caller,
    /// without a pass over the arrays, that no episode needs an autoreset. A refused step
    /// leaves it as it was, and so does `set` (it counts the last step); a step Ctrl-C stopped
    /// sets it to 0 (its episodes are "stopped": reset the batch).
    #[getter]
    fn ended(&self) -> usize {
        self.ended.iter().filter(|e| **e).count()
    }

    /// Which episodes the last step ended (N,), as `ended` counts them: the mask of the next
    /// step's autoresets, kept with the episodes (a caller's own copy would go stale when an
    /// exception left it behind).
    fn ended_mask<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_slice(py, &self.ended)
    }

    /// Episode i's status ("running", "arrived", "time_limit", "diverged", "stopped") and message.
    fn status(&self, i: usize) -> PyResult<(&'static str, String)> {
        let c = self.cores.get(i).ok_or_else(|| {
            invalid(format!(
                "episode index {i} is out of range for a batch of {}",
                self.cores.len()
            ))
        })?;
        Ok((c.ending.name(), c.message()))
    }
}
