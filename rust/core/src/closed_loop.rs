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
use crate::disturbance::{advance_from, advance_with, half_step_time, stage, Disturbances, StageInputs};
use crate::error::Error;
use crate::friction::Friction;
use crate::hardware::Hardware;
use crate::integrate::{check_step, rk4_step, OdeState};
use crate::model::EquationsOfMotion;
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

struct Loop<'a, 'd, C: Controller> {
    plant: &'a CraneParams,
    controller: &'a C,
    config: &'a ClosedLoopConfig,
    reference: &'a ReferenceSource<'a>,
    disturbances: &'a mut Disturbances<'d>,
    /// The controller's model is the plant's and it measures the ship: M and h at a state
    /// are the same for both and are built once.
    shared: bool,
}

impl<C: Controller> Loop<'_, '_, C> {
    #[inline]
    fn inputs(&mut self, i: usize) -> Result<Inputs, Error> {
        let time = half_step_time(self.config.t0, self.config.dt, i);
        let reference = self.reference.at(i, time)?;
        reference.validate()?;
        // Written out rather than through disturbance_inputs: the struct update costs some 24
        // instructions a step here (callgrind), on the loop's hot path.
        Ok(Inputs {
            disturbances: self.disturbances.at(self.plant, i, time)?,
            reference,
        })
    }

    /// The disturbances of half step i alone, for a sample the controller does not read (the
    /// sampled loop's midpoints and the ends of steps between samples): the reference, which
    /// only the controller reads, is not evaluated there.
    #[inline]
    fn disturbance_inputs(&mut self, i: usize) -> Result<Inputs, Error> {
        let time = half_step_time(self.config.t0, self.config.dt, i);
        Ok(Inputs {
            disturbances: self.disturbances.at(self.plant, i, time)?,
            reference: ActuatedReference::default(),
        })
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
            return Err(Error::InvalidParameter {
                name: "control timing",
                value: 0.0,
                allowed: "sensors, delays, drives and friction need a sampled controller (control_mode = 'sampled')",
            });
        }
    }
    if !config.t0.is_finite() {
        return Err(Error::InvalidParameter {
            name: "t0",
            value: config.t0,
            allowed: "must be finite",
        });
    }
    reference.check(steps)?;
    disturbances.check(steps, config.t0, config.dt)?;
    initial.validate()?;
    let every = match config.timing {
        ControlTiming::Sampled { every: 0 } => {
            return Err(Error::InvalidParameter {
                name: "control period / dt",
                value: 0.0,
                allowed: "the controller must run every >= 1 integrator steps",
            })
        }
        ControlTiming::Sampled { every } => Some(every),
        ControlTiming::Continuous => None,
    };
    if let Some(every) = every {
        controller.check_period(every as f64 * config.dt)?;
    }
    let mut run = Loop {
        plant,
        controller,
        config,
        reference,
        disturbances,
        shared: config.motion_reference_unit && controller.model() == Some(plant),
    };
    let start = run.inputs(0)?;
    EquationsOfMotion::on_rail(plant, initial, &start.disturbances.rail)?;
    RunStatus::from_result(match every {
        Some(every) if ideal => run_sampled(&mut run, &mut Ideal, every, initial, start, steps, recorder),
        Some(every) => run_sampled(
            &mut run,
            &mut Real::new(hardware)?,
            every,
            initial,
            start,
            steps,
            recorder,
        ),
        None => run_continuous(&mut run, initial, start, steps, recorder),
    })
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
    fn reading(&self, e: Error) -> Error {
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

struct Real {
    hardware: Hardware,
    inertia: Option<[f64; 3]>,
    /// Exact sensors draw no noise.
    exact_sensors: bool,
    sensors: SensorReadout,
    measured: Delay<(State, ShipMotion), DELAY_SLOTS>,
    commanded: Delay<Vector3<f64>, DELAY_SLOTS>,
}

impl Real {
    fn new(hardware: &Hardware) -> Result<Real, Error> {
        Ok(Real {
            hardware: *hardware,
            inertia: hardware.actuators.inertia(),
            exact_sensors: hardware.sensors.is_exact(),
            sensors: SensorReadout::new(hardware.sensors)?,
            measured: Delay::new(
                hardware.measurement_delay,
                (State::default(), ShipMotion::STILL),
                "measurement delay",
            )?,
            commanded: Delay::new(hardware.actuation_delay, Vector3::zeros(), "actuation delay")?,
        })
    }
}

impl Interface for Real {
    fn exact(&self) -> bool {
        self.exact_sensors && self.hardware.measurement_delay == 0 && self.inertia.is_none()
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
    fn reading(&self, e: Error) -> Error {
        if self.exact_sensors {
            return e;
        }
        match e {
            Error::SingularState { name, value, allowed } => Error::SingularState {
                name: match name {
                    "rope length l" => "the sensors' reading of the rope length l",
                    "longitudinal sway theta" => "the sensors' reading of the longitudinal sway theta",
                    other => other,
                },
                value,
                allowed,
            },
            other => other,
        }
    }
}

fn run_sampled<C: Controller, R: Recorder + ?Sized, I: Interface>(
    run: &mut Loop<'_, '_, C>,
    io: &mut I,
    every: usize,
    initial: &State,
    mut start: Inputs,
    steps: usize,
    recorder: &mut R,
) -> Result<RunStatus, Error> {
    let (dt, t0) = (run.config.dt, run.config.t0);
    let period = every as f64 * dt;
    let mut internal = run.controller.initial_internal();
    let (sensed, ship) = io.sense(initial, &start.disturbances.ship);
    let m = run.measured(t0, &sensed, &ship, &start);
    let mut held = run.controller.output(&m, &internal).map_err(|e| io.reading(e))?;
    let rate = run
        .controller
        .internal_rate(&m, &internal)
        .map_err(|e| io.reading(e))?;
    internal = internal.add_scaled(&rate, period);
    let mut command = io.transmit(held.force);
    let mut applied = io.start(&command);
    let mut y = *initial;
    // M and h at y on the step's first ship sample, when they were built for the controller.
    let mut first: Option<EquationsOfMotion> = None;
    for k in 0..=steps {
        let time = t0 + k as f64 * dt;
        let sample = Sample {
            state: y,
            control: held,
            applied,
        };
        if !recorder.record(k, time, &sample) {
            return Ok(RunStatus::Stopped { step: k, time });
        }
        if k == steps {
            break;
        }
        let last = y;
        let diverged = |e: Error| e.diverged_at(k, time, last.q_array(), last.qd_array());
        let sample_at_end = (k + 1) % every == 0;
        let mid = run.disturbance_inputs(2 * k + 1).map_err(diverged)?;
        let end = if sample_at_end {
            run.inputs(2 * k + 2)
        } else {
            run.disturbance_inputs(2 * k + 2)
        }
        .map_err(diverged)?;
        let stages = [&start.disturbances, &mid.disturbances, &end.disturbances];
        y = match (io.friction(), io.inertia()) {
            // The ideal loop's path (known at compile time for the ideal crane).
            (None, None) => advance_from(run.plant, dt, &y, &applied, first.take().as_ref(), stages),
            (friction, inertia) => advance_with(
                run.plant,
                dt,
                &y,
                &applied,
                first.take().as_ref(),
                friction,
                inertia,
                stages,
            ),
        }
        .map_err(diverged)?;
        start = end;
        if sample_at_end {
            let (sensed, ship) = io.sense(&y, &start.disturbances.ship);
            let m = run.measured(time + dt, &sensed, &ship, &start);
            held = if run.shared && io.exact() {
                let eom =
                    EquationsOfMotion::on_rail(run.plant, &y, &start.disturbances.rail).map_err(diverged)?;
                let out = run.controller.output_with_model(&m, &internal, &eom);
                first = Some(eom);
                out
            } else {
                run.controller.output(&m, &internal)
            }
            .map_err(|e| diverged(io.reading(e)))?;
            let rate = run
                .controller
                .internal_rate(&m, &internal)
                .map_err(|e| diverged(io.reading(e)))?;
            internal = internal.add_scaled(&rate, period);
            command = io.transmit(held.force);
        }
        applied = io.drive(&applied, &command, dt);
    }
    Ok(RunStatus::Completed)
}

fn run_continuous<C: Controller, R: Recorder + ?Sized>(
    run: &mut Loop<'_, '_, C>,
    initial: &State,
    mut start: Inputs,
    steps: usize,
    recorder: &mut R,
) -> Result<RunStatus, Error> {
    let (dt, t0) = (run.config.dt, run.config.t0);
    let mut y = Augmented {
        plant: *initial,
        internal: run.controller.initial_internal(),
    };
    initial_control(run, initial, &y.internal, &start)?;
    for k in 0..=steps {
        let time = t0 + k as f64 * dt;
        let last = y.plant;
        if k == steps {
            // The last instant has no step after it: the law is evaluated once for the record.
            let m = run.measurement(time, &last, &start);
            let control = run.controller.output(&m, &y.internal).map_err(|e| {
                e.diverged_at(k.saturating_sub(1), time - dt, last.q_array(), last.qd_array())
            })?;
            if !recorder.record(k, time, &Sample::ideal(last, control)) {
                return Ok(RunStatus::Stopped { step: k, time });
            }
            break;
        }
        let diverged = |e: Error| e.diverged_at(k, time, last.q_array(), last.qd_array());
        let mid = run.inputs(2 * k + 1).map_err(diverged)?;
        let end = run.inputs(2 * k + 2).map_err(diverged)?;
        // The first stage (offset 0, only k1) is the law at this step's own state: the record.
        let mut control = ControlOutput::default();
        let stepped = {
            let run = &*run;
            rk4_step(dt, &y, |s, v| {
                let inputs = stage(s, &start, &mid, &end);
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
        if !recorder.record(k, time, &Sample::ideal(last, control)) {
            return Ok(RunStatus::Stopped { step: k, time });
        }
        y = stepped.map_err(diverged)?;
        start = end;
    }
    Ok(RunStatus::Completed)
}
