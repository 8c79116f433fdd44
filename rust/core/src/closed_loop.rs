//! The closed loop: plant, controller and sampled signals, integrated with RK4.
//!
//! Two ways to run the controller ([`ControlTiming`]):
//!
//! * `Sampled { every }`: a digital controller. At every `every`-th integrator step it reads
//!   the state, computes u, advances its internal states by forward Euler over its period
//!   `every * dt`, and holds u until its next sample (zero-order hold).
//! * `Continuous`: the control law is part of the ODE, evaluated at every RK4 stage with the
//!   stage's state, reference and ship motion, and its internal states (ASMC's gain and
//!   filtered sign) are integrated with the plant. This is the model a Simulink diagram or
//!   `scipy.integrate.solve_ivp` integrates, and what a comparison with them needs.
//!
//! The plant and the controller have separate [`CraneParams`] (the controller's live inside
//! it). With `motion_reference_unit` the controller sees the ship's motion; without, it works
//! from a still-water model while the plant moves with the ship.

pub use crate::record::{Recorder, RunStatus, Sample};

use crate::control::{ControlOutput, Controller, Measurement};
use crate::delay::{Delay, MAX_DELAY};
use crate::disturbance::{
    advance_from, advance_lanes, advance_with, frames_lanes, half_step_time, stage, Disturbances, PlantSteps,
    StageInputs,
};
use crate::error::Error;
use crate::friction::Friction;
use crate::hardware::Hardware;
use crate::integrate::{check_step, rk4_step, OdeState};
use crate::kinematics::RailFrame;
use crate::lanes::Lanes;
use crate::model::{check_reading, EquationsOfMotion};
use crate::params::CraneParams;
use crate::sensor::SensorReadout;
use crate::ship::ShipMotion;
use crate::signal::ReferenceSource;
use crate::state::{ActuatedReference, State};
use nalgebra::Vector3;

/// When the control law is evaluated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControlTiming {
    /// Every `every` integrator steps, held in between (controller period `every * dt`).
    Sampled {
        /// Integrator steps per control period (>= 1).
        every: usize,
    },
    /// At every RK4 stage, with internal states integrated with the plant.
    Continuous,
}

/// How a closed-loop run is set up.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClosedLoopConfig {
    /// Integrator step, s.
    pub dt: f64,
    /// Start time, s.
    pub t0: f64,
    /// When the controller runs.
    pub timing: ControlTiming,
    /// Whether the controller measures the ship's motion (a motion reference unit).
    pub motion_reference_unit: bool,
}

/// The plant state together with the controller's internal states.
#[derive(Clone, Copy, Debug)]
struct Augmented<I> {
    plant: State,
    internal: I,
}

impl<I: OdeState> OdeState for Augmented<I> {
    #[inline]
    fn add_scaled(&self, k: &Self, h: f64) -> Self {
        Augmented {
            plant: self.plant.add_scaled(&k.plant, h),
            internal: self.internal.add_scaled(&k.internal, h),
        }
    }
}

/// The inputs of one half-step sample: disturbances and reference.
#[derive(Clone, Copy, Debug)]
struct Inputs {
    disturbances: StageInputs,
    reference: ActuatedReference,
}

/// A step's start and end in two slots that take turns: the end is written in place into the
/// slot that is not the start, and becomes the next step's start by a flip, not a copy (the
/// inputs returned by value were copied by `memcpy` two or three times a step: callgrind).
#[derive(Clone, Copy, Debug)]
struct Turns<T> {
    slots: (T, T),
    /// Whether the start is in the second slot.
    second: bool,
}

impl<T: Copy> Turns<T> {
    fn new(start: T) -> Self {
        Turns {
            slots: (start, start),
            second: false,
        }
    }

    /// The step's start.
    #[inline(always)]
    fn start(&self) -> &T {
        if self.second {
            &self.slots.1
        } else {
            &self.slots.0
        }
    }

    /// The slot the step's end is written into.
    #[inline(always)]
    fn end_mut(&mut self) -> &mut T {
        if self.second {
            &mut self.slots.0
        } else {
            &mut self.slots.1
        }
    }

    /// The step's start and end.
    #[inline(always)]
    fn both(&self) -> (&T, &T) {
        if self.second {
            (&self.slots.1, &self.slots.0)
        } else {
            (&self.slots.0, &self.slots.1)
        }
    }

    /// The end becomes the next step's start.
    #[inline(always)]
    fn turn(&mut self) {
        self.second = !self.second;
    }

    /// The start, to change in place, for a loop that keeps one slot: moved into the first slot
    /// if it is in the second (once: a stepper whose disturbances turned constant after a step
    /// that was not), so that the write goes to a fixed place (choosing the slot at every write
    /// cost 24 instructions a still-water step, callgrind).
    #[inline(always)]
    fn kept_start_mut(&mut self) -> &mut T {
        if self.second {
            self.slots.0 = self.slots.1;
            self.second = false;
        }
        &mut self.slots.0
    }
}

struct Loop<'a, 'd, C: Controller> {
    plant: &'a CraneParams,
    controller: &'a C,
    config: &'a ClosedLoopConfig,
    reference: &'a ReferenceSource<'a>,
    disturbances: &'a mut Disturbances<'d>,
    /// The controller's model is the plant's and it measures the ship: M and h at a state
    /// are the same for both and are built once.
    shared: bool,
    /// The disturbances are the same at every stage ([`Disturbances::is_constant`]): the
    /// sampled loop keeps the start's for every stage instead of building them each half step.
    fixed: bool,
}

impl<C: Controller> Loop<'_, '_, C> {
    /// The reference at half step i, checked. (`write_inputs` repeats these three lines rather
    /// than calling this: through the call, the sea's step cost 190 instructions more and the
    /// continuous loop's 400, callgrind.)
    #[inline]
    fn reference_at(&self, i: usize) -> Result<ActuatedReference, Error> {
        let time = half_step_time(self.config.t0, self.config.dt, i);
        let reference = self.reference.at(i, time)?;
        reference.validate()?;
        Ok(reference)
    }

    /// Half step i's inputs, reference included (a loop's start; the steps write theirs in
    /// place, [`Loop::write_inputs`]).
    fn inputs(&mut self, i: usize) -> Result<Inputs, Error> {
        let mut out = Inputs {
            disturbances: StageInputs::still(self.plant),
            reference: ActuatedReference::default(),
        };
        self.write_inputs(i, &mut out, true)?;
        Ok(out)
    }

    /// Half step i's inputs written into `out`, the reference only `with_reference` (the
    /// sampled loop's slots: returned by value, the inputs were copied by memcpy on their way).
    #[inline]
    fn write_inputs(&mut self, i: usize, out: &mut Inputs, with_reference: bool) -> Result<(), Error> {
        self.write_inputs_with::<true>(i, out, with_reference)
    }

    /// [`Loop::write_inputs`], the rail frame left as it was unless `FRAME`
    /// (`Disturbances::write_with`).
    #[inline(always)]
    fn write_inputs_with<const FRAME: bool>(
        &mut self,
        i: usize,
        out: &mut Inputs,
        with_reference: bool,
    ) -> Result<(), Error> {
        let time = half_step_time(self.config.t0, self.config.dt, i);
        out.reference = if with_reference {
            let reference = self.reference.at(i, time)?;
            reference.validate()?;
            reference
        } else {
            ActuatedReference::default()
        };
        self.disturbances
            .write_with::<FRAME>(self.plant, i, time, &mut out.disturbances)
    }

    fn measurement(&self, time: f64, state: &State, inputs: &Inputs) -> Measurement {
        self.measured(time, state, &inputs.disturbances.ship, inputs)
    }

    /// The measurement of a state and ship motion as the sensors read them.
    #[inline]
    fn measured(&self, time: f64, state: &State, ship: &ShipMotion, inputs: &Inputs) -> Measurement {
        Measurement {
            time,
            state: *state,
            reference: inputs.reference,
            ship: self.config.motion_reference_unit.then_some(*ship),
        }
    }

    /// d(plant)/dt under held actuator forces.
    #[inline]
    fn plant_rate(
        &self,
        state: &State,
        inputs: &Inputs,
        force: &nalgebra::Vector3<f64>,
    ) -> Result<State, Error> {
        let d = &inputs.disturbances;
        let qdd =
            EquationsOfMotion::on_rail(self.plant, state, &d.rail)?.accelerations(force, &d.payload_force)?;
        Ok(State { q: state.qd, qd: qdd })
    }
}

/// Runs the closed loop from `initial` for N = `out.len() - 1` steps; `out[k]` receives the
/// state at `t0 + k dt` and the controller output in force then. On divergence,
/// [`Error::Diverged`] names the last good step and `out` holds everything up to it. See
/// [`run_closed_loop_into`] for the inputs.
pub fn run_closed_loop<C: Controller>(
    plant: &CraneParams,
    controller: &C,
    config: &ClosedLoopConfig,
    initial: &State,
    reference: &ReferenceSource<'_>,
    disturbances: &mut Disturbances<'_>,
    out: &mut [Sample],
) -> Result<(), Error> {
    let steps = crate::record::steps_for(out.len())?;
    run_closed_loop_into(
        plant,
        controller,
        config,
        initial,
        steps,
        reference,
        disturbances,
        out,
    )?
    .into_result()
}

/// Runs the closed loop from `initial` for `steps` steps, handing every step's sample to
/// `recorder` as it is made.
///
/// `reference` (what the controller tracks) and the disturbances are read at every half step
/// `t0 + i dt/2`, i = 0..=2N (sampled signals need 2N + 1 samples, or are constant). Bad input
/// is an `Err`; a run that diverges or is stopped returns its [`RunStatus`], the recorder
/// holding everything up to it.
#[allow(clippy::too_many_arguments)]
pub fn run_closed_loop_into<C: Controller, R: Recorder + ?Sized>(
    plant: &CraneParams,
    controller: &C,
    config: &ClosedLoopConfig,
    initial: &State,
    steps: usize,
    reference: &ReferenceSource<'_>,
    disturbances: &mut Disturbances<'_>,
    recorder: &mut R,
) -> Result<RunStatus, Error> {
    run_closed_loop_with(
        plant,
        controller,
        config,
        &Hardware::IDEAL,
        initial,
        steps,
        reference,
        disturbances,
        recorder,
    )
}

/// [`run_closed_loop_into`] on a crane with sensors, delays, drives and friction
/// ([`Hardware`]; sampled control only). With [`Hardware::IDEAL`] it is the ideal loop.
#[allow(clippy::too_many_arguments)]
pub fn run_closed_loop_with<C: Controller, R: Recorder + ?Sized>(
    plant: &CraneParams,
    controller: &C,
    config: &ClosedLoopConfig,
    hardware: &Hardware,
    initial: &State,
    steps: usize,
    reference: &ReferenceSource<'_>,
    disturbances: &mut Disturbances<'_>,
    recorder: &mut R,
) -> Result<RunStatus, Error> {
    check_step(config.dt)?;
    let ideal = hardware.is_ideal();
    if !ideal {
        hardware.validate(plant, config.dt)?;
        if config.timing == ControlTiming::Continuous {
            return Err(Error::Unsupported {
                name: "continuous control timing",
                allowed: "sensors, delays, drives and friction need a sampled controller (control_mode = 'sampled')",
            });
        }
    }
    let (mut run, every, start) =
        checked_loop(plant, controller, config, initial, steps, reference, disturbances)?;
    RunStatus::from_result(match every {
        Some(every) if ideal => run_sampled(&mut run, &mut Ideal, every, initial, start, steps, recorder),
        Some(every) => run_sampled(
            &mut run,
            &mut WithHardware::new(hardware)?,
            every,
            initial,
            start,
            steps,
            recorder,
        ),
        None => run_continuous(&mut run, initial, start, steps, recorder),
    })
}

/// A run's checks after its hardware's, and its loop at the start: the loop, the integrator
/// steps per control period (None: continuous) and the inputs at step 0.
/// Always inlined: a loop returned from a call lives in memory, and the steps then load its
/// fields (callgrind: 28 instructions a step).
#[inline(always)]
#[allow(clippy::type_complexity)]
fn checked_loop<'a, 'd, C: Controller>(
    plant: &'a CraneParams,
    controller: &'a C,
    config: &'a ClosedLoopConfig,
    initial: &State,
    steps: usize,
    reference: &'a ReferenceSource<'a>,
    disturbances: &'a mut Disturbances<'d>,
) -> Result<(Loop<'a, 'd, C>, Option<usize>, Inputs), Error> {
    check_t0(config.t0)?;
    reference.check(steps)?;
    disturbances.check(steps, config.t0, config.dt)?;
    initial.validate()?;
    let every = samples_every(config.timing)?;
    if let Some(every) = every {
        controller.check_period(every as f64 * config.dt)?;
    }
    let fixed = disturbances.is_constant();
    let mut run = Loop {
        plant,
        controller,
        config,
        reference,
        disturbances,
        shared: config.motion_reference_unit && controller.model() == Some(plant),
        fixed,
    };
    let start = run.inputs(0)?;
    EquationsOfMotion::on_rail(plant, initial, &start.disturbances.rail)?;
    Ok((run, every, start))
}

/// A run's start time must be finite.
fn check_t0(t0: f64) -> Result<(), Error> {
    if t0.is_finite() {
        Ok(())
    } else {
        Err(Error::InvalidParameter {
            name: "t0",
            value: t0,
            allowed: "must be finite",
        })
    }
}

/// The integrator steps per control period of a sampled controller (>= 1), None for a
/// continuous one.
fn samples_every(timing: ControlTiming) -> Result<Option<usize>, Error> {
    match timing {
        ControlTiming::Sampled { every: 0 } => Err(Error::InvalidParameter {
            name: "control period / dt",
            value: 0.0,
            allowed: "the controller must run every >= 1 integrator steps",
        }),
        ControlTiming::Sampled { every } => Ok(Some(every)),
        ControlTiming::Continuous => Ok(None),
    }
}

/// The law's output and internal rate at the start, so that a law that cannot run on the
/// initial state is reported as bad input rather than as a divergence.
fn initial_control<C: Controller>(
    run: &Loop<'_, '_, C>,
    initial: &State,
    internal: &C::Internal,
    start: &Inputs,
) -> Result<(ControlOutput, C::Internal), Error> {
    let m = run.measurement(run.config.t0, initial, start);
    Ok((
        run.controller.output(&m, internal)?,
        run.controller.internal_rate(&m, internal)?,
    ))
}

/// What the sampled loop puts between the controller and the plant: the ideal crane, or
/// [`Hardware`] (sensors, delays, drives). Monomorphized, so the ideal loop is today's loop.
trait Interface {
    /// Whether the controller measures the plant's exact state now and the plant's M is the
    /// model's (M and h can then be shared between them).
    fn exact(&self) -> bool;
    /// What the controller sees of the plant's state and the ship at a sample.
    fn sense(&mut self, state: &State, ship: &ShipMotion) -> (State, ShipMotion);
    /// The command the drives receive now, given the controller's command now.
    fn transmit(&mut self, command: Vector3<f64>) -> Vector3<f64>;
    /// The force applied over the first step.
    fn start(&mut self, command: &Vector3<f64>) -> Vector3<f64>;
    /// The force applied over the next step, from the last one and the drives' command.
    fn drive(&mut self, applied: &Vector3<f64>, command: &Vector3<f64>, dt: f64) -> Vector3<f64>;
    /// Friction on the axes, if any.
    fn friction(&self) -> Option<&Friction>;
    /// The drives' reflected inertia, if any.
    fn inertia(&self) -> Option<&[f64; 3]>;
    /// An error of the law at a measured state, named as what the sensors read when they are
    /// not exact (a noisy sway reading past pi/2 is not the plant's sway).
    fn reading(&self, e: Error, sensed: &State) -> Error {
        let _ = sensed;
        e
    }
}

struct Ideal;

impl Interface for Ideal {
    #[inline(always)]
    fn exact(&self) -> bool {
        true
    }
    #[inline(always)]
    fn sense(&mut self, state: &State, ship: &ShipMotion) -> (State, ShipMotion) {
        (*state, *ship)
    }
    #[inline(always)]
    fn transmit(&mut self, command: Vector3<f64>) -> Vector3<f64> {
        command
    }
    #[inline(always)]
    fn start(&mut self, command: &Vector3<f64>) -> Vector3<f64> {
        *command
    }
    #[inline(always)]
    fn drive(&mut self, _: &Vector3<f64>, command: &Vector3<f64>, _: f64) -> Vector3<f64> {
        *command
    }
    #[inline(always)]
    fn friction(&self) -> Option<&Friction> {
        None
    }
    #[inline(always)]
    fn inertia(&self) -> Option<&[f64; 3]> {
        None
    }
}

/// The capacity of the delay lines (one more than the longest delay).
const DELAY_SLOTS: usize = MAX_DELAY + 1;

struct WithHardware {
    hardware: Hardware,
    inertia: Option<[f64; 3]>,
    /// Exact sensors draw no noise.
    exact_sensors: bool,
    sensors: SensorReadout,
    measured: Delay<(State, ShipMotion), DELAY_SLOTS>,
    commanded: Delay<Vector3<f64>, DELAY_SLOTS>,
}

impl WithHardware {
    fn new(hardware: &Hardware) -> Result<WithHardware, Error> {
        Ok(WithHardware {
            hardware: *hardware,
            inertia: hardware.actuators.inertia(),
            exact_sensors: hardware.sensors.is_exact(),
            sensors: SensorReadout::new(hardware.sensors)?,
            measured: Delay::new(
                hardware.measurement_delay_samples,
                (State::default(), ShipMotion::STILL),
                "measurement delay",
            )?,
            commanded: Delay::new(
                hardware.actuation_delay_samples,
                Vector3::zeros(),
                "actuation delay",
            )?,
        })
    }
}

impl Interface for WithHardware {
    fn exact(&self) -> bool {
        self.exact_sensors && self.hardware.measurement_delay_samples == 0 && self.inertia.is_none()
    }
    fn sense(&mut self, state: &State, ship: &ShipMotion) -> (State, ShipMotion) {
        let reading = if self.exact_sensors {
            (*state, *ship)
        } else {
            self.sensors.read(state, ship)
        };
        self.measured.push(reading)
    }
    fn transmit(&mut self, command: Vector3<f64>) -> Vector3<f64> {
        self.commanded.push(command)
    }
    fn start(&mut self, command: &Vector3<f64>) -> Vector3<f64> {
        self.hardware.actuators.initial(command)
    }
    fn drive(&mut self, applied: &Vector3<f64>, command: &Vector3<f64>, dt: f64) -> Vector3<f64> {
        self.hardware.actuators.step(applied, command, dt)
    }
    fn friction(&self) -> Option<&Friction> {
        (!self.hardware.friction.is_none()).then_some(&self.hardware.friction)
    }
    fn inertia(&self) -> Option<&[f64; 3]> {
        self.inertia.as_ref()
    }
    fn reading(&self, e: Error, sensed: &State) -> Error {
        match e {
            // The law failed on a reading the model cannot take: named as the sensors' reading
            // (by the model's own check) when it is the reading that is singular.
            Error::SingularState { .. } if !self.exact_sensors => check_reading(sensed).err().unwrap_or(e),
            other => other,
        }
    }
}

/// The sampled loop between two integrator steps: everything it carries from one step to the
/// next, so that it can be stepped as far as a caller likes and resumed ([`SampledStepper`]).
#[derive(Clone, Copy, Debug)]
struct Sampled<S> {
    /// Integrator steps taken.
    k: usize,
    /// The plant's state at step k.
    y: State,
    /// The disturbances (and, at a sample, the reference) at step k, and the slot its end is
    /// written into.
    inputs: Turns<Inputs>,
    /// The disturbances at step k's midpoint (written in place, as the ends).
    mid: StageInputs,
    /// The controller's output held since its last sample.
    held: ControlOutput,
    /// The controller's internal states, advanced to the next sample.
    internal: S,
    /// The command the drives received at the last sample.
    command: Vector3<f64>,
    /// The force applied over step k.
    applied: Vector3<f64>,
    /// M and h at y on step k's first ship sample, when they were built for the controller.
    first: Option<EquationsOfMotion>,
}

impl<S: OdeState> Sampled<S> {
    /// The first sample, at `initial` and `start`: an error of the law there is bad input
    /// (named as the sensors read it), not a divergence. Always inlined: a state built behind
    /// a call's return pointer stays in memory, and the loop then loads and stores it every
    /// step (callgrind: 111 instructions a step more).
    #[inline(always)]
    fn start<C: Controller<Internal = S>, I: Interface>(
        run: &mut Loop<'_, '_, C>,
        io: &mut I,
        every: usize,
        initial: &State,
        start: Inputs,
    ) -> Result<Self, Error> {
        let period = every as f64 * run.config.dt;
        let mut internal = run.controller.initial_internal();
        let (sensed, ship) = io.sense(initial, &start.disturbances.ship);
        let m = run.measured(run.config.t0, &sensed, &ship, &start);
        let held = run
            .controller
            .sample(&m, &mut internal, period, None)
            .map_err(|e| io.reading(e, &sensed))?;
        let command = io.transmit(held.force);
        let applied = io.start(&command);
        Ok(Sampled {
            k: 0,
            y: *initial,
            inputs: Turns::new(start),
            mid: start.disturbances,
            held,
            internal,
            command,
            applied,
            first: None,
        })
    }

    /// The inputs at step k.
    #[inline(always)]
    fn now(&self) -> &Inputs {
        self.inputs.start()
    }

    /// The controller's sample at step k (its time `time`), the command it sends and, when
    /// the plant's M and h were built for it, those for the next step's first stage. Its own
    /// function, not inlined: the law then inlines into it as it did into the loop before the
    /// loop was resumable (callgrind, `benches/README.md`).
    #[inline(never)]
    fn sample_now<C: Controller<Internal = S>, I: Interface>(
        &mut self,
        run: &mut Loop<'_, '_, C>,
        io: &mut I,
        every: usize,
        time: f64,
    ) -> Result<(), Error> {
        let period = every as f64 * run.config.dt;
        let y = self.y;
        let now = self.now();
        let (sensed, ship) = io.sense(&y, &now.disturbances.ship);
        let m = run.measured(time, &sensed, &ship, now);
        let model = if run.shared && io.exact() {
            // Built in place: the next step's first stage reads it from here.
            Some(&*self.first.insert(EquationsOfMotion::on_rail(
                run.plant,
                &y,
                &self.now().disturbances.rail,
            )?))
        } else {
            None
        };
        self.held = run
            .controller
            .sample(&m, &mut self.internal, period, model)
            .map_err(|e| io.reading(e, &sensed))?;
        self.command = io.transmit(self.held.force);
        Ok(())
    }

    /// One RK4 step of the plant from step k under the applied force, its stages' inputs
    /// `stages` (start, midpoint, end).
    #[inline(always)]
    fn advance<C: Controller<Internal = S>, I: Interface>(
        &self,
        run: &Loop<'_, '_, C>,
        io: &I,
        dt: f64,
        stages: [&StageInputs; 3],
    ) -> Result<State, Error> {
        // Read where it lies (taking it out would copy it: a memcpy a step).
        let first = self.first.as_ref();
        match (io.friction(), io.inertia()) {
            // The ideal loop's path (known at compile time for the ideal crane).
            (None, None) => advance_from(run.plant, dt, &self.y, &self.applied, first, stages),
            (friction, inertia) => advance_with(
                run.plant,
                dt,
                &self.y,
                &self.applied,
                first,
                friction,
                inertia,
                stages,
            ),
        }
    }

    /// What is recorded at step k.
    #[inline]
    fn sample(&self) -> Sample {
        Sample {
            state: self.y,
            control: self.held,
            applied: self.applied,
        }
    }

    /// One integrator step from k, the controller's sample at its end if one is due there
    /// (every `every` steps), and the force the drives apply over the next step. An error is a
    /// divergence naming step k and its state; when it is the sample that failed, the plant's
    /// state here has already moved to step k + 1 (the controller's internal states have not),
    /// so the loop must not go on after an error.
    #[inline(always)]
    fn step<C: Controller<Internal = S>, I: Interface>(
        &mut self,
        run: &mut Loop<'_, '_, C>,
        io: &mut I,
        every: usize,
    ) -> Result<(), Error> {
        let reference = self.before_plant::<true, C>(run, every)?;
        let y = self
            .advance(run, io, run.config.dt, self.stages(run))
            .map_err(|e| self.diverged(run, e))?;
        self.after_plant(run, io, every, y, reference)
    }

    /// An error of step k as the divergence after its start.
    #[inline(always)]
    fn diverged<C: Controller<Internal = S>>(&self, run: &Loop<'_, '_, C>, e: Error) -> Error {
        let time = run.config.t0 + self.k as f64 * run.config.dt;
        e.diverged_at(self.k, time, self.y.q_array(), self.y.qd_array())
    }

    /// Step k's inputs before the plant's step: the midpoint's and the end's disturbances
    /// written in place (and the end's reference when a sample is due there), or, when the
    /// disturbances are fixed, only the reference of a sample due at the end, returned.
    #[inline(always)]
    fn before_plant<const FRAMES: bool, C: Controller<Internal = S>>(
        &mut self,
        run: &mut Loop<'_, '_, C>,
        every: usize,
    ) -> Result<ActuatedReference, Error> {
        let (dt, k) = (run.config.dt, self.k);
        let sample_at_end = (k + 1) % every == 0;
        if run.fixed {
            // The same disturbances at every stage: the start's, built once; only the
            // reference of a sample at the step's end is new.
            return if sample_at_end {
                run.reference_at(2 * k + 2).map_err(|e| self.diverged(run, e))
            } else {
                Ok(ActuatedReference::default())
            };
        }
        let written = run
            .disturbances
            .write_with::<FRAMES>(
                run.plant,
                2 * k + 1,
                half_step_time(run.config.t0, dt, 2 * k + 1),
                &mut self.mid,
            )
            .and_then(|()| run.write_inputs_with::<FRAMES>(2 * k + 2, self.inputs.end_mut(), sample_at_end));
        written.map_err(|e| self.diverged(run, e))?;
        Ok(ActuatedReference::default())
    }

    /// The plant step's stage inputs (start, midpoint, end) after [`Sampled::before_plant`].
    #[inline(always)]
    fn stages<C: Controller<Internal = S>>(&self, run: &Loop<'_, '_, C>) -> [&StageInputs; 3] {
        if run.fixed {
            let d = &self.now().disturbances;
            [d, d, d]
        } else {
            let (start, end) = self.inputs.both();
            [&start.disturbances, &self.mid, &end.disturbances]
        }
    }

    /// Step k's end once the plant is at `y`: the inputs turned (a fixed loop keeps its start's
    /// and takes the `reference` [`Sampled::before_plant`] returned), the controller's sample
    /// if one is due, the drives' force over the next step.
    #[inline(always)]
    fn after_plant<C: Controller<Internal = S>, I: Interface>(
        &mut self,
        run: &mut Loop<'_, '_, C>,
        io: &mut I,
        every: usize,
        y: State,
        reference: ActuatedReference,
    ) -> Result<(), Error> {
        let (dt, k) = (run.config.dt, self.k);
        let time = run.config.t0 + k as f64 * dt;
        let last = self.y;
        let diverged = |e: Error| e.diverged_at(k, time, last.q_array(), last.qd_array());
        self.y = y;
        if run.fixed {
            self.inputs.kept_start_mut().reference = reference;
        } else {
            self.inputs.turn();
        }
        self.first = None;
        self.k = k + 1;
        if (k + 1) % every == 0 {
            self.sample_now(run, io, every, time + dt).map_err(diverged)?;
        }
        self.applied = io.drive(&self.applied, &self.command, dt);
        Ok(())
    }
}

fn run_sampled<C: Controller, R: Recorder + ?Sized, I: Interface>(
    run: &mut Loop<'_, '_, C>,
    io: &mut I,
    every: usize,
    initial: &State,
    start: Inputs,
    steps: usize,
    recorder: &mut R,
) -> Result<RunStatus, Error> {
    let mut state = Sampled::start(run, io, every, initial, start)?;
    for k in 0..=steps {
        let time = run.config.t0 + k as f64 * run.config.dt;
        if !recorder.record_on(k, time, &state.sample(), &state.now().disturbances.ship) {
            return Ok(RunStatus::Stopped { step: k, time });
        }
        if k == steps {
            break;
        }
        state.step(run, io, every)?;
    }
    Ok(RunStatus::Completed)
}

/// One run of [`run_closed_loop_lanes`]: the arguments of [`run_closed_loop_with`].
pub struct LaneRun<'a, 'r, 'd, C, R: ?Sized> {
    /// The crane.
    pub plant: &'a CraneParams,
    /// The law.
    pub controller: &'a C,
    /// The step, the start time, the control timing, the motion reference unit.
    pub config: &'a ClosedLoopConfig,
    /// The hardware between law and crane (lanes take only the ideal crane's runs).
    pub hardware: &'a Hardware,
    /// The state at `config.t0`.
    pub initial: &'a State,
    /// Integrator steps.
    pub steps: usize,
    /// The reference of the actuated axes.
    pub reference: &'a ReferenceSource<'r>,
    /// The ship's motion and the force on the payload.
    pub disturbances: &'a mut Disturbances<'d>,
    /// Receives the run's samples.
    pub recorder: &'a mut R,
}

impl<C: Controller, R: Recorder + ?Sized> LaneRun<'_, '_, '_, C, R> {
    /// The run alone: [`run_closed_loop_with`].
    pub fn run_alone(self) -> Result<RunStatus, Error> {
        run_closed_loop_with(
            self.plant,
            self.controller,
            self.config,
            self.hardware,
            self.initial,
            self.steps,
            self.reference,
            self.disturbances,
            self.recorder,
        )
    }
}

/// What runs must share to share lanes: `Some(the step's bits)` for the ideal crane under a
/// sampled law (the lanes' RK4 step is one `dt`, and they take no hardware), None for a run
/// the lanes do not take.
pub fn lane_key(hardware: &Hardware, config: &ClosedLoopConfig) -> Option<u64> {
    let sampled = matches!(config.timing, ControlTiming::Sampled { .. });
    (hardware.is_ideal() && sampled).then_some(config.dt.to_bits())
}

/// A lane of [`run_closed_loop_lanes`]: a run (its place in the queue, its loop, its state
/// between steps, whose `k` is its step, its recorder) or none. Not boxed: the core allocates nothing, and the
/// four lanes live on the caller's stack.
#[allow(clippy::large_enum_variant)]
enum Lane<'a, 'd, C: Controller, R: ?Sized> {
    Running {
        index: usize,
        run: Loop<'a, 'd, C>,
        state: Sampled<C::Internal>,
        every: usize,
        steps: usize,
        recorder: &'a mut R,
    },
    Empty,
}

/// The queue's runs of [`run_closed_loop_with`], four at a time, their plant steps in the lanes
/// of `L` ([`advance_lanes`]): each run's recorder receives its samples, and `report` each run's
/// place in the queue (from 0) with the status `run_closed_loop_with` returns for that run alone,
/// to the bit (the lanes do the scalar step's operations in its order), as the run ends. A lane
/// whose run ends (completed, stopped by its recorder, diverged) takes the next run of the
/// queue, so runs of other lengths keep the lanes full; only when the queue is empty do fewer
/// than four run, and their plant steps are then taken one by one. A run the lanes cannot take
/// (another [`lane_key`] than the first run's: hardware, continuous control, another step) is
/// run alone when its turn comes.
///
/// Always inlined, so that a caller compiled for a vector extension (`#[target_feature]`)
/// compiles the lanes' arithmetic with it.
#[inline(always)]
pub fn run_closed_loop_lanes<'a, 'r: 'a, 'd: 'a, L, C, R, I, F>(runs: I, mut report: F)
where
    L: Lanes,
    C: Controller + 'a,
    R: Recorder + ?Sized + 'a,
    I: IntoIterator<Item = LaneRun<'a, 'r, 'd, C, R>>,
    F: FnMut(usize, Result<RunStatus, Error>),
{
    let mut queue = runs.into_iter().enumerate();
    let mut key = None;
    let mut lanes: [Lane<'a, 'd, C, R>; 4] = [Lane::Empty, Lane::Empty, Lane::Empty, Lane::Empty];
    loop {
        // Each lane's sample at its step, and its run's end (run_sampled's order); an empty lane
        // takes the queue's next run.
        for lane in &mut lanes {
            loop {
                if let Lane::Empty = lane {
                    match next_lane(&mut queue, &mut key, &mut report) {
                        Some(next) => *lane = next,
                        None => break,
                    }
                }
                if let Lane::Running {
                    index,
                    run,
                    state,
                    steps,
                    recorder,
                    ..
                } = lane
                {
                    let k = state.k;
                    let time = run.config.t0 + k as f64 * run.config.dt;
                    let ended =
                        if !recorder.record_on(k, time, &state.sample(), &state.now().disturbances.ship) {
                            Some(RunStatus::Stopped { step: k, time })
                        } else {
                            (k == *steps).then_some(RunStatus::Completed)
                        };
                    match ended {
                        Some(status) => {
                            report(*index, Ok(status));
                            *lane = Lane::Empty;
                        }
                        None => break,
                    }
                }
            }
        }
        // Every lane empty: the queue is done.
        if let [Lane::Empty, Lane::Empty, Lane::Empty, Lane::Empty] = &lanes {
            return;
        }
        // The step's inputs, their rail frames after (in lanes when all four need them).
        let mut references = [ActuatedReference::default(); 4];
        for (lane, reference) in lanes.iter_mut().zip(&mut references) {
            if let Lane::Running {
                index,
                run,
                state,
                every,
                ..
            } = lane
            {
                match state.before_plant::<false, C>(run, *every) {
                    Ok(r) => *reference = r,
                    Err(e) => {
                        report(*index, RunStatus::from_result(Err(e)));
                        *lane = Lane::Empty;
                    }
                }
            }
        }
        write_frames::<L, C, R>(&mut lanes);
        // The plants' steps: in lanes when all four run, one by one otherwise.
        let next: [Option<Result<State, Error>>; 4] = match all_running(&mut lanes) {
            Some([(r0, s0), (r1, s1), (r2, s2), (r3, s3)]) => {
                let stepped = advance_lanes::<L>(&PlantSteps {
                    params: [r0.plant, r1.plant, r2.plant, r3.plant],
                    dt: r0.config.dt,
                    states: [&s0.y, &s1.y, &s2.y, &s3.y],
                    u: [&s0.applied, &s1.applied, &s2.applied, &s3.applied],
                    stages: [s0.stages(r0), s1.stages(r1), s2.stages(r2), s3.stages(r3)],
                });
                stepped.map(Some)
            }
            _ => lanes.each_ref().map(|lane| match lane {
                Lane::Running { run, state, .. } => {
                    Some(state.advance(run, &Ideal, run.config.dt, state.stages(run)))
                }
                Lane::Empty => None,
            }),
        };
        for ((lane, next), reference) in lanes.iter_mut().zip(next).zip(references) {
            if let (
                Lane::Running {
                    index,
                    run,
                    state,
                    every,
                    ..
                },
                Some(next),
            ) = (&mut *lane, next)
            {
                let stepped = next
                    .map_err(|e| state.diverged(run, e))
                    .and_then(|y| state.after_plant(run, &mut Ideal, *every, y, reference));
                if let Err(e) = stepped {
                    report(*index, RunStatus::from_result(Err(e)));
                    *lane = Lane::Empty;
                }
            }
        }
    }
}

/// The queue's next run that the lanes take, started (its setup checked, the law's first
/// sample taken; `key` is the first such run's [`lane_key`]): the runs before it that ended at
/// their start, or that the lanes cannot take (run alone), are reported on the way. None when
/// the queue is empty.
#[inline(always)]
fn next_lane<'a, 'r: 'a, 'd: 'a, C: Controller + 'a, R: Recorder + ?Sized + 'a>(
    queue: &mut impl Iterator<Item = (usize, LaneRun<'a, 'r, 'd, C, R>)>,
    key: &mut Option<u64>,
    report: &mut impl FnMut(usize, Result<RunStatus, Error>),
) -> Option<Lane<'a, 'd, C, R>> {
    for (index, r) in queue {
        let run_key = lane_key(r.hardware, r.config);
        if run_key.is_none() || (key.is_some() && run_key != *key) {
            report(index, r.run_alone());
            continue;
        }
        *key = run_key;
        let setup = check_step(r.config.dt).and_then(|_| {
            checked_loop(
                r.plant,
                r.controller,
                r.config,
                r.initial,
                r.steps,
                r.reference,
                r.disturbances,
            )
        });
        match setup {
            Ok((mut run, Some(every), start)) => {
                match Sampled::start(&mut run, &mut Ideal, every, r.initial, start) {
                    Ok(state) => {
                        return Some(Lane::Running {
                            index,
                            run,
                            state,
                            every,
                            steps: r.steps,
                            recorder: r.recorder,
                        })
                    }
                    Err(e) => report(index, RunStatus::from_result(Err(e))),
                }
            }
            // lane_key took only sampled runs.
            Ok((_, None, _)) => report(
                index,
                Err(Error::Unsupported {
                    name: "continuous control timing",
                    allowed: "lanes run sampled controllers",
                }),
            ),
            Err(e) => report(index, Err(e)),
        }
    }
    None
}

/// The four lanes' loops and states, if all four have a run.
#[inline(always)]
#[allow(clippy::type_complexity)]
fn all_running<'l, 'a, 'd, C: Controller, R: ?Sized>(
    lanes: &'l mut [Lane<'a, 'd, C, R>; 4],
) -> Option<[(&'l Loop<'a, 'd, C>, &'l mut Sampled<C::Internal>); 4]> {
    match lanes {
        [Lane::Running {
            run: r0, state: s0, ..
        }, Lane::Running {
            run: r1, state: s1, ..
        }, Lane::Running {
            run: r2, state: s2, ..
        }, Lane::Running {
            run: r3, state: s3, ..
        }] => Some([(&*r0, s0), (&*r1, s1), (&*r2, s2), (&*r3, s3)]),
        _ => None,
    }
}

/// The rail frames of the running runs' new inputs (the midpoint's and the end's; none for a
/// run whose disturbances are fixed), which [`Sampled::before_plant`] left unbuilt: in lanes
/// when all four runs need them, one by one otherwise ([`frames_lanes`], `RailFrame::of_motion`:
/// the same frames).
#[inline(always)]
fn write_frames<L: Lanes, C: Controller, R: Recorder + ?Sized>(lanes: &mut [Lane<'_, '_, C, R>; 4]) {
    if let Some([(r0, s0), (r1, s1), (r2, s2), (r3, s3)]) = all_running(lanes) {
        if !(r0.fixed || r1.fixed || r2.fixed || r3.fixed) {
            let params = [r0.plant, r1.plant, r2.plant, r3.plant];
            let [m0, m1, m2, m3] =
                frames_lanes::<L>(params, [&s0.mid.ship, &s1.mid.ship, &s2.mid.ship, &s3.mid.ship]);
            let ends = [&mut *s0, &mut *s1, &mut *s2, &mut *s3].map(|s| s.inputs.end_mut().disturbances.ship);
            let [e0, e1, e2, e3] = frames_lanes::<L>(params, ends.each_ref());
            for (state, (mid, end)) in
                [s0, s1, s2, s3]
                    .into_iter()
                    .zip([(m0, e0), (m1, e1), (m2, e2), (m3, e3)])
            {
                state.mid.rail = mid;
                state.inputs.end_mut().disturbances.rail = end;
            }
            return;
        }
    }
    for lane in lanes {
        if let Lane::Running { run, state, .. } = lane {
            if !run.fixed {
                state.mid.rail = RailFrame::of_motion(run.plant, &state.mid.ship);
                let end = &mut state.inputs.end_mut().disturbances;
                end.rail = RailFrame::of_motion(run.plant, &end.ship);
            }
        }
    }
}

/// The ideal crane's sampled loop, stepped by its caller one integrator step at a time and
/// resumed where it was left: the loop [`run_closed_loop_with`] runs (the same code, so a run
/// stepped here is the same to the bit), for callers that act between steps, as the
/// reinforcement-learning environments do (`hold` replaces the drives' command until the next
/// sample, e.g. the controller's force plus an agent's action).
///
/// The reference and the disturbances are the caller's, handed in at every call (their cursors
/// resumed by the caller), and must cover the steps taken: they are checked for that by
/// [`run_closed_loop_with`], not here.
#[derive(Clone, Copy, Debug)]
pub struct SampledStepper<C: Controller> {
    plant: CraneParams,
    controller: C,
    config: ClosedLoopConfig,
    every: usize,
    shared: bool,
    state: Sampled<C::Internal>,
}

impl<C: Controller + Copy> SampledStepper<C> {
    /// The loop at `initial`, with the controller's first sample taken (an error there is bad
    /// input, as a run's). `config.timing` must be sampled.
    pub fn new(
        plant: &CraneParams,
        controller: C,
        config: &ClosedLoopConfig,
        initial: &State,
        reference: &ReferenceSource<'_>,
        disturbances: &mut Disturbances<'_>,
    ) -> Result<Self, Error> {
        check_step(config.dt)?;
        let every = samples_every(config.timing)?.ok_or(Error::Unsupported {
            name: "continuous control timing",
            allowed: "a stepped loop runs a sampled controller",
        })?;
        check_t0(config.t0)?;
        initial.validate()?;
        controller.check_period(every as f64 * config.dt)?;
        let shared = config.motion_reference_unit && controller.model() == Some(plant);
        let fixed = disturbances.is_constant();
        let mut run = Loop {
            plant,
            controller: &controller,
            config,
            reference,
            disturbances,
            shared,
            fixed,
        };
        let start = run.inputs(0)?;
        EquationsOfMotion::on_rail(plant, initial, &start.disturbances.rail)?;
        let state = Sampled::start(&mut run, &mut Ideal, every, initial, start)?;
        Ok(SampledStepper {
            plant: *plant,
            controller,
            config: *config,
            every,
            shared,
            state,
        })
    }

    /// One integrator step, with the controller's sample at its end when one is due. An error
    /// is [`Error::Diverged`] naming the last good step and state; the stepper is not to be
    /// stepped on after it (when the law failed at the step's end, its state is already past).
    pub fn step(
        &mut self,
        reference: &ReferenceSource<'_>,
        disturbances: &mut Disturbances<'_>,
    ) -> Result<(), Error> {
        let fixed = disturbances.is_constant();
        let mut run = Loop {
            plant: &self.plant,
            controller: &self.controller,
            config: &self.config,
            reference,
            disturbances,
            shared: self.shared,
            fixed,
        };
        self.state.step(&mut run, &mut Ideal, self.every)
    }

    /// Replaces the drives' command until the next sample: `force` is applied from the next
    /// step on (the ideal crane's drives apply their command exactly).
    pub fn hold(&mut self, force: Vector3<f64>) {
        self.state.command = force;
        self.state.applied = force;
    }

    /// Integrator steps taken.
    pub fn steps(&self) -> usize {
        self.state.k
    }

    /// Integrator steps per control period.
    pub fn every(&self) -> usize {
        self.every
    }

    /// The time now, `t0 + k dt`, s.
    pub fn time(&self) -> f64 {
        self.config.t0 + self.state.k as f64 * self.config.dt
    }

    /// The plant's state now.
    pub fn state(&self) -> &State {
        &self.state.y
    }

    /// The controller's output at its last sample.
    pub fn control(&self) -> &ControlOutput {
        &self.state.held
    }

    /// The force applied over the next step, N.
    pub fn applied(&self) -> &Vector3<f64> {
        &self.state.applied
    }

    /// The disturbances now (the ship's motion a motion reference unit measures).
    pub fn disturbances(&self) -> &StageInputs {
        &self.state.now().disturbances
    }

    /// The controller's reference now, when a sample was taken now (`steps()` a multiple of
    /// `every()`); between samples the loop does not read it, and this is `None`.
    pub fn reference(&self) -> Option<&ActuatedReference> {
        (self.state.k % self.every == 0).then_some(&self.state.now().reference)
    }

    /// The controller and its internal states at the next sample.
    pub fn controller(&self) -> (&C, &C::Internal) {
        (&self.controller, &self.state.internal)
    }
}

fn run_continuous<C: Controller, R: Recorder + ?Sized>(
    run: &mut Loop<'_, '_, C>,
    initial: &State,
    start: Inputs,
    steps: usize,
    recorder: &mut R,
) -> Result<RunStatus, Error> {
    let (dt, t0) = (run.config.dt, run.config.t0);
    let mut y = Augmented {
        plant: *initial,
        internal: run.controller.initial_internal(),
    };
    initial_control(run, initial, &y.internal, &start)?;
    // Each step's start and end, and its midpoint, written in place (as the sampled loop's).
    let (mut inputs, mut mid) = (Turns::new(start), start);
    for k in 0..=steps {
        let time = t0 + k as f64 * dt;
        let last = y.plant;
        if k == steps {
            let start = inputs.start();
            // The last instant has no step after it: the law is evaluated once for the record.
            let m = run.measurement(time, &last, start);
            let control = run.controller.output(&m, &y.internal).map_err(|e| {
                e.diverged_at(k.saturating_sub(1), time - dt, last.q_array(), last.qd_array())
            })?;
            if !recorder.record_on(k, time, &Sample::ideal(last, control), &start.disturbances.ship) {
                return Ok(RunStatus::Stopped { step: k, time });
            }
            break;
        }
        let diverged = |e: Error| e.diverged_at(k, time, last.q_array(), last.qd_array());
        run.write_inputs(2 * k + 1, &mut mid, true).map_err(diverged)?;
        run.write_inputs(2 * k + 2, inputs.end_mut(), true)
            .map_err(diverged)?;
        let (start, end) = inputs.both();
        // The first stage (offset 0, only k1) is the law at this step's own state: the record.
        let mut control = ControlOutput::default();
        let stepped = {
            let run = &*run;
            rk4_step(dt, &y, |s, v| {
                let inputs = stage(s, start, &mid, end);
                let m = run.measurement(time + 0.5 * dt * s as f64, &v.plant, inputs);
                let (output, plant) = if run.shared {
                    let d = &inputs.disturbances;
                    let eom = EquationsOfMotion::on_rail(run.plant, &v.plant, &d.rail)?;
                    let output = run.controller.output_with_model(&m, &v.internal, &eom)?;
                    let qdd = eom.accelerations(&output.force, &d.payload_force)?;
                    (
                        output,
                        State {
                            q: v.plant.qd,
                            qd: qdd,
                        },
                    )
                } else {
                    let output = run.controller.output(&m, &v.internal)?;
                    (output, run.plant_rate(&v.plant, inputs, &output.force)?)
                };
                if s == 0 {
                    control = output;
                }
                Ok(Augmented {
                    plant,
                    internal: run.controller.internal_rate(&m, &v.internal)?,
                })
            })
            .and_then(|n| n.plant.validate().map(|()| n))
        };
        // Sample k is good whatever the step does; record it before reporting a divergence.
        if !recorder.record_on(k, time, &Sample::ideal(last, control), &start.disturbances.ship) {
            return Ok(RunStatus::Stopped { step: k, time });
        }
        y = stepped.map_err(diverged)?;
        inputs.turn();
    }
    Ok(RunStatus::Completed)
}
