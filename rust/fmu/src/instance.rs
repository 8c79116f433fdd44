//! One FMU instance, whatever the FMI version: its variables' values, the phase it is in, and
//! the plant or the controller it runs. The FMI 2.0 and 3.0 layers (`fmi2`, `fmi3`) only
//! convert arguments and statuses; everything that decides a result is here.
//!
//! The plant takes the simulator's RK4 steps (`disturbance::advance`, the step every loop of
//! the core takes) under the forces held over a communication step, with the ship's motion at
//! the steps' start, midpoint and end from the packaged sea (the run's own generator, at the
//! run's half-step times), from still water, or from the `ship.*` inputs extrapolated over the
//! step by their rates and accelerations. The controller is the firmware's
//! [`CraneController`]: one sample at each communication point, its force an output that
//! depends directly on the inputs (set the sensors, read the force, then step), its internal
//! states advanced by the step.

use crate::variables::{self, Causality, Model, Type, Variable, COORDINATES, SHAPERS, SHIP};
use nalgebra::Vector3;
use offshore_crane_core::control::Law;
use offshore_crane_core::disturbance::{advance, half_step_time, StageInputs};
use offshore_crane_core::firmware::{Command, CraneController, SensorReading};
use offshore_crane_core::model::{payload_motion, EquationsOfMotion};
use offshore_crane_core::signal::harmonic::{CursorState, Harmonic, HarmonicCursor, HarmonicSum, PhasorSlot};
use offshore_crane_core::signal::reference::ShapedQuintic;
use offshore_crane_core::signal::shaper::shaper;
use offshore_crane_core::{CraneParams, ShipMotion, State};

/// The largest RK4 step the plant takes, s: a tenth of the shortest pendulum period the model
/// is used at (a 0.25 m rope swings in 1 s), where RK4's error per period is still below 1e-4.
pub const LARGEST_STEP: f64 = 0.1;

/// The smallest RK4 step the plant takes, s: below it the state's rounding in a step outgrows
/// RK4's truncation error, and a second takes ten million steps.
pub const SMALLEST_STEP: f64 = 1e-7;

/// The most RK4 steps one communication step may take (a step of 1e-6 s over 10 s).
pub const MOST_STEPS: f64 = 1e7;

/// Where an instance is in FMI's state machine.
#[derive(Clone, Debug, PartialEq)]
pub enum Phase {
    /// Instantiated: parameters may be set.
    Instantiated,
    /// In initialization mode: parameters may still be set.
    Initialization,
    /// Stepping.
    Stepping,
    /// Terminated.
    Terminated,
    /// A call failed with this message; only reset and free are accepted.
    Failed(String),
}

/// The ship's motion the plant moves with.
#[derive(Clone, Copy, Debug)]
enum ShipFrom {
    Still,
    Sea,
    Inputs,
}

#[derive(Clone, Debug)]
struct PlantRun {
    params: CraneParams,
    dt: f64,
    state: State,
    steps: u64,
    start: StageInputs,
    ship: ShipFrom,
    phasors: Vec<PhasorSlot>,
    /// The sea cursor's state, kept here between stages and steps (resumed, not copied).
    cursor: CursorState<3>,
}

/// The controller before and after the current sample, in two slots so that a sample is
/// computed (on a get of an output) without committing it (the step commits it by flipping
/// `current`): one copy of the controller per sample.
#[derive(Clone, Copy, Debug)]
struct ControllerRun {
    controllers: [CraneController; 2],
    current: usize,
    samples: u64,
    /// This sample's command, once computed from the inputs (the controller after it is in
    /// the other slot).
    pending: Option<Command>,
}

impl ControllerRun {
    fn controller(&self) -> &CraneController {
        let [a, b] = &self.controllers;
        if self.current == 0 {
            a
        } else {
            b
        }
    }
}

#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)]
enum Running {
    Plant(PlantRun),
    Controller(ControllerRun),
}

/// Where the variables a step reads and writes are in the value array (looked up once, by
/// name; `usize::MAX` for a variable the model does not have).
#[derive(Clone, Debug)]
struct Slots {
    forces: [usize; 3],
    ship: [usize; 9],
    state: [usize; 10],
    mru: [usize; 9],
    payload: [usize; 3],
    sliding: [usize; 3],
    gain: [usize; 3],
    arrived: usize,
    reads_mru: usize,
}

impl Slots {
    fn new(table: &[Variable]) -> Slots {
        let at = |name: &str| variables::find(table, name).unwrap_or(usize::MAX);
        let mut state = [usize::MAX; 10];
        for (i, name) in COORDINATES.iter().enumerate() {
            if let Some(s) = state.get_mut(i) {
                *s = at(name);
            }
            if let Some(s) = state.get_mut(i + 5) {
                *s = at(&format!("{name}_rate"));
            }
        }
        Slots {
            forces: variables::FORCES.map(at),
            ship: SHIP.map(|n| at(&format!("ship.{n}"))),
            state,
            mru: SHIP.map(|n| at(&format!("mru.{n}"))),
            payload: ["x", "y", "z"].map(|a| at(&format!("payload.{a}"))),
            sliding: [1, 2, 3].map(|i| at(&format!("sliding[{i}]"))),
            gain: [1, 2, 3].map(|i| at(&format!("gain[{i}]"))),
            arrived: at("arrived"),
            reads_mru: at("motion_reference_unit"),
        }
    }
}

/// The stage inputs of the packaged sea at `time`.
fn sea_stage(params: &CraneParams, cursor: &mut HarmonicCursor<'_, 3>, time: f64) -> Outcome<StageInputs> {
    let [z, phi, psi] = cursor.at(time).map_err(core)?;
    let ship = ShipMotion::from_array([z[0], z[1], z[2], phi[0], phi[1], phi[2], psi[0], psi[1], psi[2]]);
    ship.validate()
        .map_err(|e| format!("the ship's motion at t = {time:?} s: {e}"))?;
    Ok(StageInputs::new(params, ship, Vector3::zeros()))
}

/// `n` RK4 steps of `dt` from step `steps` under the held force `u`, the stage inputs of half
/// step `i` (`offset` s into the communication step) from `stage`.
#[allow(clippy::too_many_arguments)]
fn take_steps(
    params: &CraneParams,
    dt: f64,
    t0: f64,
    n: u64,
    u: &Vector3<f64>,
    state: &mut State,
    start: &mut StageInputs,
    steps: &mut u64,
    mut stage: impl FnMut(usize, f64) -> Outcome<StageInputs>,
) -> Outcome<()> {
    for j in 0..n {
        let k = *steps as usize;
        let offset = j as f64 * dt;
        let mid = stage(2 * k + 1, offset + 0.5 * dt)?;
        let end = stage(2 * k + 2, offset + dt)?;
        let t = half_step_time(t0, dt, 2 * k);
        *state = advance(params, dt, state, u, [&*start, &mid, &end])
            .map_err(|e| format!("the plant's step from t = {t:?} s: {e}"))?;
        *start = end;
        *steps += 1;
    }
    Ok(())
}

/// One instance of an FMU.
#[derive(Clone, Debug)]
pub struct Instance {
    /// Which FMU.
    pub model: Model,
    slots: Slots,
    table: Vec<Variable>,
    values: Vec<f64>,
    phase: Phase,
    start_time: f64,
    sea: Vec<Harmonic<3>>,
    /// Boxed: a law's run is kilobytes (the MPC's warm start), moved in and out per call.
    running: Option<Box<Running>>,
}

/// `Err` with a message: FMI's error status and its log line.
pub type Outcome<T> = Result<T, String>;

fn at(values: &[f64], table: &[Variable], name: &str) -> f64 {
    variables::find(table, name)
        .and_then(|i| values.get(i).copied())
        .unwrap_or(f64::NAN)
}

fn flag(values: &[f64], table: &[Variable], name: &str) -> bool {
    at(values, table, name) != 0.0
}

fn core(e: offshore_crane_core::Error) -> String {
    e.to_string()
}

impl Instance {
    /// A new instance of `model` with the variables `table` (their start values the FMU's) and
    /// the packaged sea (the plant's; empty for still water).
    pub fn new(model: Model, table: Vec<Variable>, sea: Vec<Harmonic<3>>) -> Outcome<Instance> {
        if !sea.is_empty() {
            HarmonicSum::new(&sea).map_err(|e| format!("the packaged sea: {e}"))?;
        }
        let values = table.iter().map(|v| v.start).collect();
        Ok(Instance {
            model,
            slots: Slots::new(&table),
            table,
            values,
            phase: Phase::Instantiated,
            start_time: 0.0,
            sea,
            running: None,
        })
    }

    /// The variables.
    pub fn table(&self) -> &[Variable] {
        &self.table
    }

    /// The phase.
    pub fn phase(&self) -> &Phase {
        &self.phase
    }

    /// The time of the last communication point reached (the start time before any step).
    pub fn time(&self) -> f64 {
        match self.running.as_deref() {
            Some(Running::Plant(p)) => half_step_time(self.start_time, p.dt, 2 * p.steps as usize),
            Some(Running::Controller(c)) => {
                half_step_time(self.start_time, c.controller().period(), 2 * c.samples as usize)
            }
            None => self.start_time,
        }
    }

    /// Marks the instance failed after a call that could not finish (a caught panic).
    pub fn poison(&mut self, message: &str) {
        self.phase = Phase::Failed(message.to_string());
    }

    /// Fails the instance with `message` (later calls are refused) and returns it.
    fn fail<T>(&mut self, message: String) -> Outcome<T> {
        self.phase = Phase::Failed(message.clone());
        Err(message)
    }

    fn usable(&self, call: &str) -> Outcome<()> {
        match &self.phase {
            Phase::Failed(m) => Err(format!(
                "{call} refused: an earlier call failed ({m}); reset or free the instance"
            )),
            Phase::Terminated => Err(format!(
                "{call} refused: the instance was terminated; reset or free it"
            )),
            _ => Ok(()),
        }
    }

    fn variable(&self, vr: u32, ty: Type) -> Outcome<&Variable> {
        let v = self.table.get(vr as usize).ok_or_else(|| {
            format!(
                "value reference {vr} is not one of this FMU's (0 to {})",
                self.table.len().saturating_sub(1)
            )
        })?;
        if v.ty != ty {
            return Err(format!(
                "{} (value reference {vr}) is a {:?} variable, not a {ty:?} one",
                v.name, v.ty
            ));
        }
        Ok(v)
    }

    /// Sets variable `vr` of type `ty` to `value`: a parameter before the simulation starts, an
    /// input at any time. A value that is not finite is refused, naming the variable.
    pub fn set(&mut self, vr: u32, ty: Type, value: f64) -> Outcome<()> {
        self.usable("setting a variable")?;
        let v = self.variable(vr, ty)?;
        let stepping = self.phase == Phase::Stepping;
        let message = match v.causality {
            Causality::Input => None,
            Causality::Parameter if !stepping => None,
            Causality::Parameter => Some(format!(
                "{} is a fixed parameter: it can be set only before the initialization mode is left",
                v.name
            )),
            Causality::Output | Causality::Independent => {
                Some(format!("{} is an {:?}: it cannot be set", v.name, v.causality))
            }
        };
        if let Some(m) = message {
            return self.fail(m);
        }
        if !value.is_finite() {
            let m = format!("{} = {value:?} is not allowed: it must be finite", v.name);
            return self.fail(m);
        }
        if let Some(slot) = self.values.get_mut(vr as usize) {
            *slot = value;
        }
        if let Some(Running::Controller(c)) = self.running.as_deref_mut() {
            c.pending = None;
        }
        Ok(())
    }

    /// The value of variable `vr` of type `ty`; an output is computed from the inputs set.
    pub fn get(&mut self, vr: u32, ty: Type) -> Outcome<f64> {
        let causality = self.variable(vr, ty)?.causality;
        // Terminated or failed: the values as they were (FMI allows reading them then, for
        // the last results and diagnostics), nothing computed.
        if matches!(self.phase, Phase::Terminated | Phase::Failed(_)) {
            return Ok(match causality {
                Causality::Independent => self.time(),
                _ => self.values.get(vr as usize).copied().unwrap_or(f64::NAN),
            });
        }
        match (causality, &self.phase) {
            (Causality::Independent, _) => return Ok(self.time()),
            (Causality::Output, Phase::Initialization) => {
                let run = self.configure();
                match run {
                    Ok(r) => {
                        self.running = Some(Box::new(r));
                        self.outputs()?;
                    }
                    Err(m) => return self.fail(m),
                }
            }
            // The plant's outputs were written when its state last changed; the controller's
            // depend on the inputs set since (computed once per sample).
            (Causality::Output, Phase::Stepping) if self.model != Model::Plant => self.outputs()?,
            _ => {}
        }
        Ok(self.values.get(vr as usize).copied().unwrap_or(f64::NAN))
    }

    /// Sets the start time (before initialization mode).
    pub fn setup(&mut self, start_time: f64) -> Outcome<()> {
        self.usable("setting up the experiment")?;
        if self.phase != Phase::Instantiated {
            return self.fail(format!(
                "the start time can be set only before initialization mode, not in {:?}",
                self.phase
            ));
        }
        if !start_time.is_finite() {
            return self.fail(format!(
                "startTime = {start_time:?} is not allowed: it must be finite"
            ));
        }
        self.start_time = start_time;
        Ok(())
    }

    /// Enters initialization mode.
    pub fn enter_initialization(&mut self) -> Outcome<()> {
        self.usable("entering initialization mode")?;
        if self.phase != Phase::Instantiated {
            return self.fail(format!(
                "initialization mode can be entered only after instantiation, not in {:?}",
                self.phase
            ));
        }
        self.phase = Phase::Initialization;
        Ok(())
    }

    /// Leaves initialization mode: the parameters are checked and the run is set up.
    pub fn exit_initialization(&mut self) -> Outcome<()> {
        self.usable("leaving initialization mode")?;
        if self.phase != Phase::Initialization {
            return self.fail(format!(
                "initialization mode can be left only from initialization mode, not in {:?}",
                self.phase
            ));
        }
        match self.configure() {
            Ok(run) => {
                self.running = Some(Box::new(run));
                self.phase = Phase::Stepping;
                self.outputs()
            }
            Err(m) => self.fail(m),
        }
    }

    /// Terminates the simulation.
    pub fn terminate(&mut self) {
        if !matches!(self.phase, Phase::Failed(_)) {
            self.phase = Phase::Terminated;
        }
    }

    /// Back to the state after instantiation, the start values restored.
    pub fn reset(&mut self) {
        self.values = self.table.iter().map(|v| v.start).collect();
        self.phase = Phase::Instantiated;
        self.running = None;
        self.start_time = 0.0;
    }

    /// One communication step from `t` over `h`.
    pub fn step(&mut self, t: f64, h: f64) -> Outcome<()> {
        self.usable("doStep")?;
        if self.phase != Phase::Stepping {
            return self.fail(format!(
                "doStep refused: the instance is in {:?}, not stepping",
                self.phase
            ));
        }
        let now = self.time();
        if !(t.is_finite() && h.is_finite() && h > 0.0) {
            return self.fail(format!(
                "doStep from currentCommunicationPoint = {t:?} s over communicationStepSize = {h:?} s refused: both must be finite and the step > 0"
            ));
        }
        // The importer's clock may sum its steps; the FMU counts its own (as the run does).
        if (t - now).abs() > 1e-6 * h.abs().max(1e-9) + 1e-12 * now.abs() {
            return self.fail(format!(
                "doStep from currentCommunicationPoint = {t:?} s over {h:?} s refused: the last step ended at {now:?} s (steps must follow each other)"
            ));
        }
        let result = match self.running.take() {
            Some(mut run) => {
                let r = match run.as_mut() {
                    Running::Plant(p) => self.plant_step(p, h),
                    Running::Controller(c) => self.controller_step(c, h),
                };
                self.running = Some(run);
                r
            }
            None => Err("doStep refused: the run was not set up".to_string()),
        };
        // The plant's outputs follow its new state now; a controller's are computed when read,
        // from the inputs set for the new sample.
        let plant = self.model == Model::Plant;
        match result.and_then(|()| if plant { self.outputs() } else { Ok(()) }) {
            Ok(()) => Ok(()),
            Err(m) => self.fail(m),
        }
    }

    fn real(&self, name: &str) -> f64 {
        at(&self.values, &self.table, name)
    }

    /// The value in slot `i` (NaN for none).
    fn slot(&self, i: usize) -> f64 {
        self.values.get(i).copied().unwrap_or(f64::NAN)
    }

    fn put_slot(&mut self, i: usize, value: f64) {
        if let Some(v) = self.values.get_mut(i) {
            *v = value;
        }
    }

    fn configure(&self) -> Outcome<Running> {
        match self.model {
            Model::Plant => self.configure_plant().map(Running::Plant),
            Model::Controller(_) => self.configure_controller().map(Running::Controller),
        }
    }

    fn crane(&self, prefix: &str) -> Outcome<CraneParams> {
        CraneParams::new(
            self.real(&format!("{prefix}trolley_mass")),
            self.real(&format!("{prefix}payload_mass")),
            self.real(&format!("{prefix}height")),
            self.real(&format!("{prefix}gravity")),
        )
        .map_err(|e| format!("{prefix}{e}"))
    }

    fn configure_plant(&self) -> Outcome<PlantRun> {
        let params = self.crane("")?;
        let mut q = [0.0; 5];
        let mut qd = [0.0; 5];
        for ((name, q), qd) in COORDINATES.iter().zip(q.iter_mut()).zip(qd.iter_mut()) {
            *q = self.real(&format!("{name}0"));
            *qd = self.real(&format!("{name}_rate0"));
        }
        let state = State::new(q, qd);
        state.validate().map_err(|e| format!("the initial state: {e}"))?;
        let dt = self.real("step");
        if !(SMALLEST_STEP..=LARGEST_STEP).contains(&dt) {
            return Err(format!(
                "step = {dt:?} s is not allowed: the RK4 step must be from {SMALLEST_STEP} to {LARGEST_STEP} s"
            ));
        }
        let ship = if flag(&self.values, &self.table, "ship_inputs") {
            ShipFrom::Inputs
        } else if self.sea.is_empty() {
            ShipFrom::Still
        } else {
            ShipFrom::Sea
        };
        let mut run = PlantRun {
            params,
            dt,
            state,
            steps: 0,
            start: StageInputs::still(&params),
            ship,
            phasors: vec![PhasorSlot::EMPTY; self.sea.len()],
            cursor: CursorState::EMPTY,
        };
        run.start = self.stage(&mut run, 0, 0.0)?;
        EquationsOfMotion::on_rail(&params, &state, &run.start.rail)
            .map_err(|e| format!("the initial state: {e}"))?;
        Ok(run)
    }

    /// The inputs of half step `i` of the run (`offset` s after the current communication
    /// point, for the ship.* inputs' extrapolation).
    fn stage(&self, run: &mut PlantRun, i: usize, offset: f64) -> Outcome<StageInputs> {
        match run.ship {
            ShipFrom::Sea => {
                let mut cursor =
                    HarmonicCursor::on_storage(&self.sea, &mut run.phasors, &mut run.cursor).map_err(core)?;
                sea_stage(
                    &run.params,
                    &mut cursor,
                    half_step_time(self.start_time, run.dt, i),
                )
            }
            ship => self.stage_without_sea(&run.params, run.dt, ship, i, offset),
        }
    }

    /// [`Instance::stage`] in still water or from the `ship.*` inputs.
    fn stage_without_sea(
        &self,
        params: &CraneParams,
        dt: f64,
        from: ShipFrom,
        i: usize,
        offset: f64,
    ) -> Outcome<StageInputs> {
        let time = half_step_time(self.start_time, dt, i);
        let ship = match from {
            ShipFrom::Still => return Ok(StageInputs::still(params)),
            ShipFrom::Sea => {
                return Err("the packaged sea's stages come from its cursor (Instance::stage)".to_string())
            }
            ShipFrom::Inputs => {
                // Each of heave, roll and pitch as a parabola through its value, rate and
                // acceleration at the communication point.
                let inputs = self.slots.ship.map(|i| self.slot(i));
                let mut m = [0.0; 9];
                for (out, input) in m.chunks_exact_mut(3).zip(inputs.chunks_exact(3)) {
                    if let ([p, r, q], [x, v, a]) = (out, input) {
                        *p = x + offset * (v + 0.5 * offset * a);
                        *r = v + offset * a;
                        *q = *a;
                    }
                }
                ShipMotion::from_array(m)
            }
        };
        ship.validate()
            .map_err(|e| format!("the ship's motion at t = {time:?} s: {e}"))?;
        Ok(StageInputs::new(params, ship, Vector3::zeros()))
    }

    fn plant_step(&self, run: &mut PlantRun, h: f64) -> Outcome<()> {
        let ratio = h / run.dt;
        let n = ratio.round();
        if !((1.0..=MOST_STEPS).contains(&n) && (ratio - n).abs() <= 1e-9 * n) {
            return Err(format!(
                "communicationStepSize = {h:?} s is not allowed: it must be a whole number (1 to 1e7) of the FMU's RK4 step = {:?} s (set the step parameter)",
                run.dt
            ));
        }
        let [fx, fy, fl] = self.slots.forces.map(|i| self.slot(i));
        let u = Vector3::new(fx, fy, fl);
        if let ShipFrom::Inputs = run.ship {
            run.start = self.stage_without_sea(&run.params, run.dt, run.ship, 0, 0.0)?;
        }
        let (t0, dt) = (self.start_time, run.dt);
        if let ShipFrom::Sea = run.ship {
            // One cursor over the whole communication step, its state in the run's storage.
            let PlantRun {
                params,
                state,
                start,
                steps,
                phasors,
                cursor: kept,
                ..
            } = run;
            let mut cursor = HarmonicCursor::on_storage(&self.sea, phasors, kept).map_err(core)?;
            return take_steps(params, dt, t0, n as u64, &u, state, start, steps, |i, _| {
                sea_stage(params, &mut cursor, half_step_time(t0, dt, i))
            });
        }
        let (
            from,
            PlantRun {
                params,
                state,
                start,
                steps,
                ..
            },
        ) = (run.ship, run);
        take_steps(params, dt, t0, n as u64, &u, state, start, steps, |i, offset| {
            self.stage_without_sea(params, dt, from, i, offset)
        })
    }

    fn configure_controller(&self) -> Outcome<ControllerRun> {
        let Model::Controller(kind) = self.model else {
            return Err("not a controller".to_string());
        };
        let model = self.crane("model.")?;
        let names = variables::gain_names(kind);
        // Each parameter against its bound first, so that the message names the FMU's
        // variable (`switching_gain[2]`); the law's own checks (lambda times the period, the
        // MPC's horizon) follow, in the core's words. (The values are finite: set refuses others.)
        for (name, unit) in &names {
            let v = self.real(name);
            let refused = match variables::gain_bound(kind, name) {
                Some((lower, true)) if v <= lower => Some(format!("> {lower}")),
                Some((lower, false)) if v < lower => Some(format!(">= {lower}")),
                _ => None,
            };
            if let Some(allowed) = refused {
                return Err(format!(
                    "{name} = {v:?} is not allowed: the {} law needs it {allowed} {unit}",
                    kind.name()
                ));
            }
        }
        let values: Vec<f64> = names.iter().map(|(n, _)| self.real(n)).collect();
        let law = Law::from_values(kind, &values, model)
            .map_err(|e| format!("the {} law's parameters: {e}", kind.name()))?;
        let code = self.real("move.shaper");
        let kind_of = SHAPERS
            .get(code as usize)
            .filter(|_| code >= 0.0 && code.fract() == 0.0)
            .map(|(_, k)| *k)
            .ok_or_else(|| {
                format!("move.shaper = {code} is not allowed: 0 none, 1 ZV, 2 ZVD, 3 ZVDD or 4 EI")
            })?;
        let impulses = shaper(
            kind_of,
            self.real("move.shaper_frequency"),
            self.real("move.shaper_damping"),
            self.real("move.shaper_tolerance"),
        )
        .map_err(|e| format!("move.{e}"))?;
        let axes = ["x", "y", "l"];
        let read = |prefix: &str| axes.map(|a| self.real(&format!("{prefix}{a}")));
        let shaped = axes.map(|a| flag(&self.values, &self.table, &format!("move.shaped.{a}")));
        let count = impulses.count.min(impulses.amplitudes.len());
        let plan = ShapedQuintic::new(
            read("move.start."),
            read("move.target."),
            self.real("move.duration"),
            self.real("move.start_time"),
            impulses.amplitudes.get(..count).unwrap_or(&[]),
            impulses.times.get(..count).unwrap_or(&[]),
            shaped,
        )
        .map_err(|e| format!("move: {e}"))?;
        let controller = CraneController::new(law, plan, self.real("period")).map_err(|e| {
            format!(
                "period = {:?} s with the {} law: {e}",
                self.real("period"),
                kind.name()
            )
        })?;
        Ok(ControllerRun {
            controllers: [controller; 2],
            current: 0,
            samples: 0,
            pending: None,
        })
    }

    /// The sample at the current communication point, from the inputs as set: the command,
    /// the controller after it in the other slot of `run` (uncommitted).
    fn sample(&self, run: &mut ControllerRun) -> Outcome<Command> {
        let [x, y, l, delta, theta, vx, vy, vl, vd, vt] = self.slots.state.map(|i| self.slot(i));
        let time = half_step_time(
            self.start_time,
            run.controller().period(),
            2 * run.samples as usize,
        );
        let sensors = SensorReading {
            time,
            position: [x, y, l],
            velocity: [vx, vy, vl],
            sway: [delta, theta],
            sway_rate: [vd, vt],
            ship: (self.slot(self.slots.reads_mru) != 0.0)
                .then(|| ShipMotion::from_array(self.slots.mru.map(|i| self.slot(i)))),
        };
        let now = *run.controller();
        let next = match run.controllers.get_mut(1 - run.current) {
            Some(next) => next,
            None => return Err("the controller's slots are broken".to_string()),
        };
        *next = now;
        let command = next
            .update(&sensors)
            .map_err(|e| format!("the controller's sample at t = {:?} s: {e}", sensors.time))?;
        run.pending = Some(command);
        Ok(command)
    }

    fn controller_step(&self, run: &mut ControllerRun, h: f64) -> Outcome<()> {
        let period = run.controller().period();
        if (h - period).abs() > 1e-9 * period {
            return Err(format!(
                "communicationStepSize = {h:?} s is not allowed: the controller samples once a step, so it must equal period = {period:?} s"
            ));
        }
        if run.pending.is_none() {
            self.sample(run)?;
        }
        run.current = 1 - run.current;
        run.samples += 1;
        run.pending = None;
        Ok(())
    }

    /// Writes the outputs of the current communication point (a controller's once per sample).
    fn outputs(&mut self) -> Outcome<()> {
        let Some(mut run) = self.running.take() else {
            return Ok(());
        };
        let r = match run.as_mut() {
            Running::Plant(p) => self.plant_outputs(p),
            Running::Controller(c) if c.pending.is_some() => Ok(()),
            Running::Controller(c) => self.sample(c).map(|command| self.controller_outputs(&command)),
        };
        self.running = Some(run);
        r
    }

    fn controller_outputs(&mut self, command: &Command) {
        let slots = self.slots.clone();
        for (i, f) in slots.forces.iter().zip(command.force) {
            self.put_slot(*i, f);
        }
        for ((i, j), (s, g)) in slots
            .sliding
            .iter()
            .zip(&slots.gain)
            .zip(command.sliding.iter().zip(command.gain))
        {
            self.put_slot(*i, *s);
            self.put_slot(*j, g);
        }
        self.put_slot(slots.arrived, if command.arrived { 1.0 } else { 0.0 });
    }

    fn plant_outputs(&mut self, p: &PlantRun) -> Outcome<()> {
        let slots = self.slots.clone();
        for (i, v) in slots
            .state
            .iter()
            .zip(p.state.q_array().into_iter().chain(p.state.qd_array()))
        {
            self.put_slot(*i, v);
        }
        for (i, v) in slots.mru.iter().zip(p.start.ship.to_array()) {
            self.put_slot(*i, v);
        }
        let (position, _) = payload_motion(&p.params, &p.state, &p.start.ship).map_err(core)?;
        for (i, v) in slots.payload.iter().zip(position.iter()) {
            self.put_slot(*i, *v);
        }
        Ok(())
    }
}
