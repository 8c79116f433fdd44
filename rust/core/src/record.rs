//! What a run hands out as it goes: one [`Sample`] per step to a [`Recorder`], and how it
//! ended, a [`RunStatus`]. The closed loop and the open loop share both.

use crate::control::ControlOutput;
use crate::error::{Divergence, Error};
use crate::ship::ShipMotion;
use crate::state::State;
use nalgebra::Vector3;

/// One recorded instant: the plant's state, the controller's output in force then, and the
/// force the drives apply over the step that follows.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sample {
    /// q and qd.
    pub state: State,
    /// The commanded u, s and the switching gain.
    pub control: ControlOutput,
    /// The applied force [fx, fy, fl], N: the command itself with ideal drives and no delay.
    pub applied: Vector3<f64>,
}

impl Sample {
    /// A sample of a loop with ideal drives: the applied force is the command.
    #[inline]
    pub fn ideal(state: State, control: ControlOutput) -> Sample {
        Sample {
            state,
            control,
            applied: control.force,
        }
    }
}

/// Receives a run's samples as they are made: the state at `t0 + k dt` and the control in
/// force then, for k = 0, 1, ..., N in order. Returning `false` stops the run there (a user
/// pressed Ctrl-C, a buffer is full).
pub trait Recorder {
    /// One sample.
    fn record(&mut self, step: usize, time: f64, sample: &Sample) -> bool;

    /// One sample with the crane ship's motion at its instant, for a recorder that needs the
    /// payload's inertial position (a touchdown watch, `touchdown::LandingWatch`): the loops
    /// call this one. By default it is [`Recorder::record`], and the motion costs nothing.
    #[inline(always)]
    fn record_on(&mut self, step: usize, time: f64, sample: &Sample, ship: &ShipMotion) -> bool {
        let _ = ship;
        self.record(step, time, sample)
    }
}

/// The steps a buffer of `len` samples holds (N + 1 samples for N steps), for the functions
/// that fill a caller's slice.
pub fn steps_for(len: usize) -> Result<usize, Error> {
    len.checked_sub(1).ok_or(Error::LengthMismatch {
        name: "output buffer",
        expected: 1,
        found: 0,
    })
}

/// Records into a slice, one sample per step; stops when it is full.
impl Recorder for [Sample] {
    #[inline]
    fn record(&mut self, step: usize, _time: f64, sample: &Sample) -> bool {
        match self.get_mut(step) {
            Some(slot) => {
                *slot = *sample;
                true
            }
            None => false,
        }
    }
}

/// How a run ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RunStatus {
    /// Every step was taken.
    Completed,
    /// The recorder asked to stop after recording `step` (at `time`).
    Stopped {
        /// The last recorded step.
        step: usize,
        /// Its time, s.
        time: f64,
    },
    /// The step after the divergence's `step` failed; its `q`, `qd` are the last good state
    /// (the one recorded at `step`, `time`), `cause` what went wrong.
    Diverged(Divergence),
}

impl RunStatus {
    /// The status as the `Result` of a function that fills a slice: a divergence is
    /// [`Error::Diverged`], completed and stopped runs are `Ok`.
    pub fn into_result(self) -> Result<(), Error> {
        match self {
            RunStatus::Diverged(d) => Err(Error::Diverged(d)),
            RunStatus::Completed | RunStatus::Stopped { .. } => Ok(()),
        }
    }

    /// Splits a loop's result: a divergence is a status, other errors stay errors.
    pub fn from_result(result: Result<RunStatus, Error>) -> Result<RunStatus, Error> {
        match result {
            Err(Error::Diverged(d)) => Ok(RunStatus::Diverged(d)),
            other => other,
        }
    }
}
