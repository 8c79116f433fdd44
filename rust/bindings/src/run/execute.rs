//! A run's owned data and its execution: the closed or open loop with its recorder (metrics
//! always, the trajectory every `record_every` steps).

use super::signals::{signal, OwnedReference, OwnedShip};
use super::ROW_FLOATS;
use crate::interrupt::StopFlag;
use crate::sources::{CursorStorage, OwnedForcePart};
use crate::transfer::{LandingReport, OwnedLanding};
use nalgebra::Vector3;
use offshore_crane_core::closed_loop::{
    lane_key, run_closed_loop_with, ClosedLoopConfig, ControlTiming, LaneRun,
};
use offshore_crane_core::control::{ControlOutput, Controller, Law, LawVisitor, Measurement};
use offshore_crane_core::disturbance::Disturbances;
use offshore_crane_core::hardware::Hardware;
use offshore_crane_core::metrics::{Metrics, MetricsAccumulator, MetricsSpec};
use offshore_crane_core::model::EquationsOfMotion;
use offshore_crane_core::open_loop::integrate_prescribed_motion_into;
use offshore_crane_core::record::{Recorder, RunStatus, Sample};
use offshore_crane_core::signal::force::ForcePart;
use offshore_crane_core::signal::measured::ShipRecord;
use offshore_crane_core::signal::PayloadForce;
use offshore_crane_core::touchdown::LandingWatch;
use offshore_crane_core::{CraneParams, Error, ReferenceSource, ShipMotion, ShipSource, State};
use std::sync::Arc;

/// The phasor storage of a run's generators.
struct SourceStorage {
    sea: CursorStorage<3>,
    forces: Vec<CursorStorage<1>>,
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
    /// A landing on a moving deck to watch, if any.
    pub(crate) landing: Option<OwnedLanding>,
}

/// What a finished (or stopped, or diverged) run produced.
pub(super) struct Outcome {
    pub(super) status: RunStatus,
    pub(super) metrics: Metrics,
    pub(super) trajectory: Trajectory,
    pub(super) last: Option<(usize, f64, Sample)>,
    /// What the landing watch found (None without one), and whether the run ended at its
    /// touchdown.
    pub(super) landing: Option<(LandingReport, bool)>,
}

/// Recorded rows, flat and row-major, handed to numpy without copying.
#[derive(Default)]
pub(super) struct Trajectory {
    pub(super) t: Vec<f64>,
    pub(super) q: Vec<f64>,
    pub(super) qd: Vec<f64>,
    pub(super) u: Vec<f64>,
    pub(super) applied: Vec<f64>,
    pub(super) sliding: Vec<f64>,
    pub(super) gain: Vec<f64>,
}

impl Trajectory {
    pub(super) fn with_capacity(rows: usize) -> Result<Self, std::collections::TryReserveError> {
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

    pub(super) fn push(&mut self, time: f64, s: &Sample) {
        self.t.push(time);
        self.q.extend(s.state.q.iter());
        self.qd.extend(s.state.qd.iter());
        self.u.extend(s.control.force.iter());
        self.applied.extend(s.applied.iter());
        self.sliding.extend(s.control.sliding.iter());
        self.gain.extend(s.control.gain.iter());
    }
}

/// Metrics always; every `every`-th sample (and the last) if `every > 0`; the landing watch
/// if there is one; stops on request or at a touchdown that ends the run.
pub(super) struct RunRecorder<'a> {
    metrics: MetricsAccumulator<'a>,
    every: usize,
    trajectory: Trajectory,
    last: Option<(usize, f64, Sample)>,
    last_pushed: Option<usize>,
    cancel: &'a StopFlag,
    failure: Option<Error>,
    landing: Option<LandingWatch<'a>>,
    landed: bool,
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

    #[inline(always)]
    fn record_on(&mut self, step: usize, time: f64, sample: &Sample, ship: &ShipMotion) -> bool {
        let go_on = self.record(step, time, sample);
        match self
            .landing
            .as_mut()
            .map(|w| w.observe(time, &sample.state, ship))
        {
            Some(Err(e)) => {
                self.failure = Some(e);
                false
            }
            Some(Ok(false)) => {
                self.landed = true;
                false
            }
            Some(Ok(true)) | None => go_on,
        }
    }
}

impl RunData {
    /// Rows a full record of this run holds.
    pub(super) fn recorded_rows(&self) -> usize {
        match self.record_every {
            0 => 0,
            every => self.steps / every + 1 + usize::from(self.steps % every != 0),
        }
    }

    /// Builds the core's views of the signals (with phasor storage for the generators) and
    /// hands them to `f`.
    pub(super) fn with_sources<R>(
        &self,
        f: impl FnOnce(&ReferenceSource<'_>, &ReferenceSource<'_>, &mut Disturbances<'_>) -> Result<R, Error>,
    ) -> Result<R, Error> {
        let mut store = self.source_storage();
        let mut parts = self.force_parts(&mut store.forces)?;
        let mut disturbances = self.disturbances(&mut store.sea, &mut parts)?;
        f(&self.reference.view(), &self.planned.view(), &mut disturbances)
    }

    /// The phasor storage of the run's generators: the sea's and each force part's.
    fn source_storage(&self) -> SourceStorage {
        SourceStorage {
            sea: match &self.ship {
                OwnedShip::Waves(c) => CursorStorage::<3>::new(c.len()),
                OwnedShip::Sampled(_) | OwnedShip::Record(..) => CursorStorage::default(),
            },
            forces: self.force_parts.iter().map(OwnedForcePart::storage).collect(),
        }
    }

    /// The payload force's generated parts on their storage.
    fn force_parts<'a>(&'a self, stores: &'a mut [CursorStorage<1>]) -> Result<Vec<ForcePart<'a>>, Error> {
        self.force_parts
            .iter()
            .zip(stores.iter_mut())
            .map(|(p, s)| p.view(s))
            .collect()
    }

    /// The ship's motion (its sea on `sea`) and the force on the payload (its parts `parts`).
    fn disturbances<'a>(
        &'a self,
        sea: &'a mut CursorStorage<3>,
        parts: &'a mut [ForcePart<'a>],
    ) -> Result<Disturbances<'a>, Error> {
        let ship = match &self.ship {
            OwnedShip::Waves(c) => ShipSource::Waves(sea.cursor(c)?),
            OwnedShip::Record(t, r) => ShipSource::Record(ShipRecord::new(t, r)?),
            OwnedShip::Sampled(v) => ShipSource::Sampled(signal(v)),
        };
        Ok(Disturbances {
            ship,
            payload_force: PayloadForce {
                sampled: signal(&self.force_samples),
                parts,
            },
        })
    }

    /// Everything that can be checked without running: the signals cover the run, and the
    /// start is a state the model, the law and the metrics accept (a run of no steps).
    pub(super) fn check(&self) -> Result<(), Error> {
        self.metrics.validate()?;
        self.initial.validate()?;
        self.with_sources(|reference, planned, disturbances| {
            reference.check(self.steps)?;
            planned.check(self.steps)?;
            disturbances.check(self.steps, self.config.t0, self.config.dt)?;
            if let Some(landing) = &self.landing {
                let (t0, dt) = (self.config.t0, self.config.dt);
                landing.check_span(
                    t0,
                    offshore_crane_core::disturbance::half_step_time(t0, dt, 2 * self.steps),
                )?;
            }
            self.check_start(reference, planned, disturbances)
        })
    }

    /// The start: the signals' first samples, the model at the initial state (or, for the
    /// open loop, at the reference's), the law's first output, the metrics' first sample.
    pub(super) fn check_start(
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
            // A sampled law's first sample (the MPC has no continuous output), the law at the
            // start otherwise.
            Some(law) => match self.config.timing {
                ControlTiming::Sampled { every } => {
                    let period = every.max(1) as f64 * self.config.dt;
                    law.sample(&m, &mut law.initial_internal(), period, None)?
                }
                ControlTiming::Continuous => law.output(&m, &law.initial_internal())?,
            },
            None => ControlOutput {
                force: eom.sway_response(&r.acceleration, &inputs.payload_force)?.1,
                ..ControlOutput::default()
            },
        };
        eom.accelerations(&control.force, &inputs.payload_force)?;
        if let Some(landing) = &self.landing {
            // The container must start above the deck (the watch's first look).
            let mut store = landing.storage();
            landing
                .watch(self.plant, &mut store)?
                .observe(t0, &state, &inputs.ship)?;
        }
        metrics.add(0, t0, &Sample::ideal(state, control))
    }

    /// Runs it; `Err` is a message for `MemoryError` (the record does not fit) or an input
    /// error met at the start.
    pub(super) fn execute(&self, cancel: &StopFlag) -> Result<Result<Outcome, Error>, String> {
        let trajectory = self.trajectory()?;
        Ok(self.with_sources(|reference, planned, disturbances| {
            let mut deck_store = self.deck_storage();
            let mut recorder = self.recorder(trajectory, planned, cancel, &mut deck_store)?;
            let status = self.dispatch(self.steps, reference, disturbances, &mut recorder)?;
            self.outcome(recorder, status)
        }))
    }

    /// What runs must share to share lanes (`closed_loop::lane_key`: the ideal crane, a sampled
    /// law, one step); None for a run the lanes do not take (the open loop among them).
    pub(super) fn lane_key(&self) -> Option<u64> {
        self.controller.as_ref()?;
        lane_key(&self.hardware, &self.config)
    }

    /// Runs of one [`RunData::lane_key`], four at a time, their plant steps in the lanes of one
    /// AVX register (`offshore_crane_simd::run_closed_loops`: a lane takes the next run when its
    /// run ends), each with the outcome [`RunData::execute`] gives it, in their order. A run
    /// whose record or sources cannot be built, or that has no law, is executed alone (which
    /// says what failed).
    pub(super) fn execute_lanes(
        runs: &[&RunData],
        cancel: &StopFlag,
    ) -> Vec<Result<Result<Outcome, Error>, String>> {
        // Each run's storage first, in vectors that outlive the lanes (which borrow from them);
        // the lanes run alone a run of another key than the first's.
        let mut trajectories: Vec<Option<Trajectory>> = runs.iter().map(|r| r.trajectory().ok()).collect();
        let mut stores: Vec<SourceStorage> = runs.iter().map(|r| r.source_storage()).collect();
        let (force_stores, seas): (Vec<_>, Vec<_>) =
            stores.iter_mut().map(|s| (&mut s.forces, &mut s.sea)).unzip();
        let mut parts: Vec<Option<Vec<ForcePart<'_>>>> = runs
            .iter()
            .zip(force_stores)
            .map(|(r, f)| r.force_parts(f).ok())
            .collect();
        let mut disturbances: Vec<Option<Disturbances<'_>>> = runs
            .iter()
            .zip(seas)
            .zip(parts.iter_mut())
            .map(|((r, sea), p)| p.as_mut().and_then(|p| r.disturbances(sea, p).ok()))
            .collect();
        let references: Vec<ReferenceSource<'_>> = runs.iter().map(|r| r.reference.view()).collect();
        let planned: Vec<ReferenceSource<'_>> = runs.iter().map(|r| r.planned.view()).collect();
        let mut decks: Vec<CursorStorage<3>> = runs.iter().map(|r| r.deck_storage()).collect();
        let mut recorders: Vec<Option<RunRecorder<'_>>> = runs
            .iter()
            .zip(&mut trajectories)
            .zip(&planned)
            .zip(&mut decks)
            .map(|(((r, t), p), deck)| t.take().and_then(|t| r.recorder(t, p, cancel, deck).ok()))
            .collect();
        // The runs whose every part was built, in the lanes; `queued` holds their indices.
        let mut statuses: Vec<Option<Result<RunStatus, Error>>> = runs.iter().map(|_| None).collect();
        let mut queued = Vec::with_capacity(runs.len());
        let lane_runs: Vec<LaneRun<'_, '_, '_, Law, RunRecorder<'_>>> = runs
            .iter()
            .zip(&references)
            .zip(disturbances.iter_mut())
            .zip(recorders.iter_mut())
            .enumerate()
            .filter_map(|(i, (((r, reference), d), x))| {
                let run = r.lane_run(reference, d.as_mut()?, x.as_mut()?).ok()?;
                queued.push(i);
                Some(run)
            })
            .collect();
        offshore_crane_simd::run_closed_loops(lane_runs, |place, status| {
            if let Some(slot) = queued.get(place).and_then(|&i| statuses.get_mut(i)) {
                *slot = Some(status);
            }
        });
        runs.iter()
            .zip(recorders)
            .zip(statuses)
            .map(|((r, recorder), status)| match (recorder, status) {
                (Some(recorder), Some(status)) => Ok(status.and_then(|s| r.outcome(recorder, s))),
                // Not in the lanes: alone, which says what could not be built.
                _ => r.execute(cancel),
            })
            .collect()
    }

    /// The recorded rows' storage; `Err` is the message for `MemoryError`.
    fn trajectory(&self) -> Result<Trajectory, String> {
        let rows = self.recorded_rows();
        Trajectory::with_capacity(rows).map_err(|_| {
            format!(
                "recording {rows} rows of {} steps needs {:.3} GB, which could not be allocated: record fewer (record_every) or metrics only",
                self.steps,
                (rows * ROW_FLOATS * 8) as f64 / 1e9
            )
        })
    }

    /// The landing watch's storage for its deck (empty without one).
    fn deck_storage(&self) -> CursorStorage<3> {
        self.landing
            .as_ref()
            .map(OwnedLanding::storage)
            .unwrap_or_default()
    }

    /// The run's recorder: metrics against `planned`, the rows into `trajectory`, the landing
    /// watch on `deck_store`.
    fn recorder<'a>(
        &'a self,
        trajectory: Trajectory,
        planned: &ReferenceSource<'a>,
        cancel: &'a StopFlag,
        deck_store: &'a mut CursorStorage<3>,
    ) -> Result<RunRecorder<'a>, Error> {
        let (t0, dt) = (self.config.t0, self.config.dt);
        let landing = match &self.landing {
            Some(l) => Some(l.watch(self.plant, deck_store)?),
            None => None,
        };
        Ok(RunRecorder {
            metrics: MetricsAccumulator::new(self.metrics, *planned, t0, dt)?,
            every: self.record_every,
            trajectory,
            last: None,
            last_pushed: None,
            cancel,
            failure: None,
            landing,
            landed: false,
        })
    }

    /// The closed-loop run for the lanes (its law; an open loop has none to give).
    fn lane_run<'a, 'r, 'd, 'c>(
        &'a self,
        reference: &'a ReferenceSource<'r>,
        disturbances: &'a mut Disturbances<'d>,
        recorder: &'a mut RunRecorder<'c>,
    ) -> Result<LaneRun<'a, 'r, 'd, Law, RunRecorder<'c>>, Error> {
        Ok(LaneRun {
            plant: &self.plant,
            controller: self.controller.as_ref().ok_or(Error::Unsupported {
                name: "the open loop",
                allowed: "lanes run closed loops",
            })?,
            config: &self.config,
            hardware: &self.hardware,
            initial: &self.initial,
            steps: self.steps,
            reference,
            disturbances,
            recorder,
        })
    }

    /// What a run that ended with `status` produced (a recorder's failure is the run's error).
    fn outcome(&self, mut recorder: RunRecorder<'_>, status: RunStatus) -> Result<Outcome, Error> {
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
            landing: recorder
                .landing
                .as_ref()
                .map(|w| (LandingReport::of(w), recorder.landed)),
            trajectory: recorder.trajectory,
            last: recorder.last,
        })
    }

    /// Runs `steps` steps (0: only the start, as [`RunData::check`] does).
    pub(super) fn dispatch(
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
