//! The controller as firmware calls it: [`CraneController`] holds a control law, its
//! internal states and the planned move, and turns what the sensors measured at one sample
//! into the three drive forces.
//!
//! ```text
//! every period T:   sensors -> CraneController::update -> Command { force = [fx, fy, fl] }
//! ```
//!
//! At each sample the controller evaluates the law at the measured state against the planned
//! reference at the sample time (eqs. 11-19; ASMC regulates to the move's target instead),
//! and advances the law's internal states (ASMC's adaptive gain) by forward Euler over T: the
//! digital controller the simulator's sampled loop runs (`closed_loop`, `ControlTiming::Sampled`),
//! so a controller tuned in simulation behaves the same in firmware. The forces are to be held
//! until the next sample.
//!
//! Nothing here allocates or panics: [`CraneController::new`] checks every parameter and
//! [`CraneController::update`] every sensor value, and each failure is an [`Error`] naming the
//! quantity, its value and what is allowed. The object is a plain value (`Copy`, a few hundred
//! bytes, see `docs/firmware.md`), so it can live in a static or on the stack.
//!
//! ```
//! use offshore_crane_core::firmware::{CraneController, Law, SensorReading};
//! use offshore_crane_core::control::{SlidingModeGains, TrajectorySlidingMode};
//! use offshore_crane_core::signal::reference::ShapedQuintic;
//! use offshore_crane_core::CraneParams;
//!
//! // Table 1's crane, Table 2's TP-SMC gains, a ZVD-shaped move of 15 s (impulses from the planner).
//! let model = CraneParams::default();
//! let law = Law::Smc(TrajectorySlidingMode::new(SlidingModeGains::PAPER, model)?);
//! let plan = ShapedQuintic::new(
//!     [0.0, 0.0, 10.0], [5.0, 10.0, 8.0], 15.0, 0.0,
//!     &[0.25, 0.5, 0.25], &[0.0, 3.0, 6.0], [true; 3],
//! )?;
//! let mut controller = CraneController::new(law, plan, 0.001)?;
//!
//! // One sample: encoders, sway sensor, no motion reference unit.
//! let sensors = SensorReading {
//!     time: 0.0,
//!     position: [0.0, 0.0, 10.0],
//!     velocity: [0.0; 3],
//!     sway: [0.0; 2],
//!     sway_rate: [0.0; 2],
//!     ship: None,
//! };
//! let command = controller.update(&sensors)?;
//! // At rest on the start point the hoist holds the load: fl = -m_p g.
//! assert!((command.force[2] + 20000.0 * 9.81).abs() < 1e-6);
//! # Ok::<(), offshore_crane_core::Error>(())
//! ```

pub use crate::control::Law;
use crate::control::{Controller, LawInternal, Measurement};
use crate::error::Error;
use crate::params::positive;
use crate::ship::ShipMotion;
use crate::signal::reference::ShapedQuintic;
use crate::state::{check_finite, ActuatedReference, State};
use nalgebra::Vector3;

/// [`Error::NonFiniteResult`] unless every value is finite.
fn finite_result(name: &'static str, values: &[f64]) -> Result<(), Error> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(Error::NonFiniteResult { name })
    }
}

/// The older name of [`SensorReading`] (one name per concept: `sensor::Sensors` is the sensors'
/// model, this what they read).
pub type Sensors = SensorReading;

/// What the sensors measured at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorReading {
    /// The sample's time on the move's clock, s (the planned reference is evaluated at it).
    pub time: f64,
    /// Encoders: gantry x, trolley y and rope length l, m (l > 0).
    pub position: [f64; 3],
    /// Their rates dx/dt, dy/dt, dl/dt, m/s.
    pub velocity: [f64; 3],
    /// The sway angles [delta, theta] of eq. (2), rad, each inside (-pi/2, pi/2).
    pub sway: [f64; 2],
    /// Their rates, rad/s.
    pub sway_rate: [f64; 2],
    /// The ship's heave, roll and pitch with their first and second derivatives from a motion
    /// reference unit, if the crane has one; `None` uses the still-water model.
    pub ship: Option<ShipMotion>,
}

impl SensorReading {
    /// The measured state `q = [x, y, l, delta, theta]` and its rate.
    pub fn state(&self) -> State {
        let [x, y, l] = self.position;
        let [vx, vy, vl] = self.velocity;
        let [delta, theta] = self.sway;
        let [vd, vt] = self.sway_rate;
        State::new([x, y, l, delta, theta], [vx, vy, vl, vd, vt])
    }

    fn validate(&self) -> Result<(), Error> {
        check_finite("sensors.time", &[self.time])?;
        check_finite("sensors.position [x, y, l]", &self.position)?;
        check_finite("sensors.velocity", &self.velocity)?;
        check_finite("sensors.sway [delta, theta]", &self.sway)?;
        check_finite("sensors.sway_rate", &self.sway_rate)?;
        if let Some(ship) = &self.ship {
            ship.validate()?;
        }
        Ok(())
    }
}

/// What the controller commands for one sample period.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Command {
    /// The drive forces [fx, fy, fl], N, to hold until the next sample.
    pub force: [f64; 3],
    /// The sliding variable s of eq. (21) or (33), m/s (zero for TP-PD), for logging.
    pub sliding: [f64; 3],
    /// The switching gain in this sample's force, N: K of eq. (24), or ASMC's adaptive K(t)
    /// (the value before this sample's update, as the simulator records it).
    pub gain: [f64; 3],
    /// Whether the planned move has arrived (`time >= ` the shaped reference's end).
    pub arrived: bool,
}

/// A crane controller as firmware runs it: a law, its internal states and the planned move,
/// sampled every `period` seconds. See the module documentation for an example.
#[derive(Clone, Copy, Debug)]
pub struct CraneController {
    law: Law,
    /// The law's internal states (one sample is taken on a copy of the running law's part,
    /// [`Law::sample_if`]).
    internal: LawInternal,
    plan: ShapedQuintic,
    period: f64,
    samples: u64,
}

impl CraneController {
    /// A controller running `law` along `plan`, sampled every `period` s (> 0, finite).
    pub fn new(law: Law, plan: ShapedQuintic, period: f64) -> Result<CraneController, Error> {
        positive("control period", period, "must be finite and > 0 s")?;
        law.check_period(period)?;
        Ok(CraneController {
            law,
            internal: law.initial_internal(),
            plan,
            period,
            samples: 0,
        })
    }

    /// One sample: the forces to hold for the next `period` (see [`Command`]). The law's
    /// internal states advance by one period. An error (a sensor value that is not finite, or
    /// a measured state where the model is singular: l <= 0, |theta| >= pi/2) leaves the
    /// internal states as they were, so the caller can fall back and try the next sample. So
    /// does a result that is not finite although the inputs were (a finite but absurd sample,
    /// sway 3e307 rad, overflows the law): [`Error::NonFiniteResult`] naming it, rather than an
    /// infinite sliding variable returned as a success or an adaptive gain left at infinity.
    pub fn update(&mut self, sensors: &SensorReading) -> Result<Command, Error> {
        sensors.validate()?;
        let measurement = Measurement {
            time: sensors.time,
            state: sensors.state(),
            reference: self.reference_at(sensors.time),
            ship: sensors.ship,
        };
        let out = self
            .law
            .sample_if(&measurement, &mut self.internal, self.period, |out| {
                finite_result("commanded force", out.force.as_slice())?;
                finite_result("sliding variable", out.sliding.as_slice())?;
                finite_result("switching gain", out.gain.as_slice())
            })?;
        self.samples = self.samples.saturating_add(1);
        Ok(Command {
            force: out.force.into(),
            sliding: out.sliding.into(),
            gain: out.gain.into(),
            arrived: sensors.time >= self.plan.end_time(),
        })
    }

    /// The reference the law is given at time t: the planned move, or its target for ASMC.
    pub fn reference_at(&self, t: f64) -> ActuatedReference {
        if self.law().tracks_reference() {
            self.plan.at(t)
        } else {
            ActuatedReference {
                position: Vector3::from(self.plan.target()),
                velocity: Vector3::zeros(),
                acceleration: Vector3::zeros(),
            }
        }
    }

    /// Back to the start of the move: the law's internal states to their initial values
    /// (ASMC's gain to K(0)) and the sample count to zero.
    pub fn reset(&mut self) {
        self.internal = self.law.initial_internal();
        self.samples = 0;
    }

    /// A new move (between moves); resets as [`CraneController::reset`] does.
    pub fn set_plan(&mut self, plan: ShapedQuintic) {
        self.plan = plan;
        self.reset();
    }

    /// New gains or a new law (between moves); resets as [`CraneController::reset`] does.
    /// Refused (and nothing changed) if the law cannot run at the controller's period.
    pub fn set_law(&mut self, law: Law) -> Result<(), Error> {
        law.check_period(self.period)?;
        self.law = law;
        self.internal = law.initial_internal();
        self.samples = 0;
        Ok(())
    }

    /// A new sample period, s (> 0, finite, and one the law can run at); the internal states
    /// are kept.
    pub fn set_period(&mut self, period: f64) -> Result<(), Error> {
        positive("control period", period, "must be finite and > 0 s")?;
        self.law().check_period(period)?;
        self.period = period;
        Ok(())
    }

    /// The law.
    pub fn law(&self) -> &Law {
        &self.law
    }

    /// The planned move.
    pub fn plan(&self) -> &ShapedQuintic {
        &self.plan
    }

    /// The sample period, s.
    pub fn period(&self) -> f64 {
        self.period
    }

    /// Samples taken since the start or the last reset.
    pub fn samples(&self) -> u64 {
        self.samples
    }
}
