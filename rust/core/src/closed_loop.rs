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

use crate::control::{ControlOutput, Controller, Measurement};
use crate::error::Error;
use crate::integrate::{check_step, rk4_step, OdeState};
use crate::model::EquationsOfMotion;
use crate::open_loop::{advance, stage, Disturbances, StageInputs};
use crate::params::CraneParams;
use crate::signal::Signal;
use crate::state::{ActuatedReference, State};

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

/// One recorded instant: the plant's state and the controller's output in force then.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sample {
    /// q and qd.
    pub state: State,
    /// u, s and the switching gain.
    pub control: ControlOutput,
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

struct Loop<'a, C: Controller> {
    plant: &'a CraneParams,
    controller: &'a C,
    config: &'a ClosedLoopConfig,
    reference: &'a Signal<'a, ActuatedReference>,
    disturbances: &'a Disturbances<'a>,
}

impl<C: Controller> Loop<'_, C> {
    fn inputs(&self, i: usize) -> Result<Inputs, Error> {
        Ok(Inputs {
            disturbances: self.disturbances.at(self.plant, i)?,
            reference: self.reference.at("reference", i)?,
        })
    }

    fn measurement(&self, time: f64, state: &State, inputs: &Inputs) -> Measurement {
        Measurement {
            time,
            state: *state,
            reference: inputs.reference,
            ship: self
                .config
                .motion_reference_unit
                .then_some(inputs.disturbances.ship),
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
/// state at `t0 + k dt` and the controller output in force then.
///
/// `reference` (what the controller tracks) and the disturbances are sampled at every half
/// step, 2N + 1 samples (or constant). On divergence, [`Error::Diverged`] names the last good
/// step and `out` holds everything up to it.
pub fn run_closed_loop<C: Controller>(
    plant: &CraneParams,
    controller: &C,
    config: &ClosedLoopConfig,
    initial: &State,
    reference: &Signal<'_, ActuatedReference>,
    disturbances: &Disturbances<'_>,
    out: &mut [Sample],
) -> Result<(), Error> {
    check_step(config.dt)?;
    if !config.t0.is_finite() {
        return Err(Error::InvalidParameter {
            name: "t0",
            value: config.t0,
            allowed: "must be finite",
        });
    }
    let steps = out.len().saturating_sub(1);
    if out.is_empty() {
        return Err(Error::LengthMismatch {
            name: "output buffer",
            expected: 1,
            found: 0,
        });
    }
    reference.check("reference", steps)?;
    reference.validate_each(ActuatedReference::validate)?;
    disturbances.check(steps)?;
    initial.validate()?;
    let run = Loop {
        plant,
        controller,
        config,
        reference,
        disturbances,
    };
    let start = run.inputs(0)?;
    EquationsOfMotion::on_rail(plant, initial, &start.disturbances.rail)?;
    match config.timing {
        ControlTiming::Sampled { every } => {
            if every == 0 {
                return Err(Error::InvalidParameter {
                    name: "control period / dt",
                    value: 0.0,
                    allowed: "the controller must run every >= 1 integrator steps",
                });
            }
            run_sampled(&run, every, initial, start, out)
        }
        ControlTiming::Continuous => run_continuous(&run, initial, start, out),
    }
}

/// The law's output and internal rate at the start, so that a law that cannot run on the
/// initial state is reported as bad input rather than as a divergence.
fn initial_control<C: Controller>(
    run: &Loop<'_, C>,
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

fn run_sampled<C: Controller>(
    run: &Loop<'_, C>,
    every: usize,
    initial: &State,
    mut start: Inputs,
    out: &mut [Sample],
) -> Result<(), Error> {
    let (dt, t0) = (run.config.dt, run.config.t0);
    let period = every as f64 * dt;
    let steps = out.len() - 1;
    let mut internal = run.controller.initial_internal();
    let (mut held, rate) = initial_control(run, initial, &internal, &start)?;
    internal = internal.add_scaled(&rate, period);
    let mut y = *initial;
    for (k, slot) in out.iter_mut().enumerate() {
        *slot = Sample {
            state: y,
            control: held,
        };
        if k == steps {
            break;
        }
        let time = t0 + k as f64 * dt;
        let last = y;
        let diverged = |e: Error| e.diverged_at(k, time, last.q_array(), last.qd_array());
        let mid = run.inputs(2 * k + 1).map_err(diverged)?;
        let end = run.inputs(2 * k + 2).map_err(diverged)?;
        y = advance(
            run.plant,
            dt,
            &y,
            &held.force,
            [&start.disturbances, &mid.disturbances, &end.disturbances],
        )
        .map_err(diverged)?;
        start = end;
        if (k + 1) % every == 0 {
            let m = run.measurement(time + dt, &y, &start);
            held = run.controller.output(&m, &internal).map_err(diverged)?;
            let rate = run.controller.internal_rate(&m, &internal).map_err(diverged)?;
            internal = internal.add_scaled(&rate, period);
        }
    }
    Ok(())
}

fn run_continuous<C: Controller>(
    run: &Loop<'_, C>,
    initial: &State,
    mut start: Inputs,
    out: &mut [Sample],
) -> Result<(), Error> {
    let (dt, t0) = (run.config.dt, run.config.t0);
    let steps = out.len() - 1;
    let mut y = Augmented {
        plant: *initial,
        internal: run.controller.initial_internal(),
    };
    initial_control(run, initial, &y.internal, &start)?;
    for (k, slot) in out.iter_mut().enumerate() {
        let time = t0 + k as f64 * dt;
        let last = y.plant;
        if k == steps {
            // The last instant has no step after it: the law is evaluated once for the record.
            let m = run.measurement(time, &last, &start);
            let control = run.controller.output(&m, &y.internal).map_err(|e| {
                e.diverged_at(k.saturating_sub(1), time - dt, last.q_array(), last.qd_array())
            })?;
            *slot = Sample { state: last, control };
            break;
        }
        let diverged = |e: Error| e.diverged_at(k, time, last.q_array(), last.qd_array());
        let mid = run.inputs(2 * k + 1).map_err(diverged)?;
        let end = run.inputs(2 * k + 2).map_err(diverged)?;
        // The first stage (offset 0, only k1) is the law at this step's own state: the record.
        slot.state = last;
        y = rk4_step(dt, &y, |s, v| {
            let inputs = stage(s, &start, &mid, &end);
            let m = run.measurement(time + 0.5 * dt * s as f64, &v.plant, inputs);
            let output = run.controller.output(&m, &v.internal)?;
            if s == 0 {
                slot.control = output;
            }
            Ok(Augmented {
                plant: run.plant_rate(&v.plant, inputs, &output.force)?,
                internal: run.controller.internal_rate(&m, &v.internal)?,
            })
        })
        .and_then(|n| n.plant.validate().map(|()| n))
        .map_err(diverged)?;
        start = end;
    }
    Ok(())
}
