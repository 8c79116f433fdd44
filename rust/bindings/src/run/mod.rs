//! A run as Python describes it and Rust expands it: `RunDescription` in, `RunOutput` out.
//!
//! A description names its plant and controller, its grid, and its signals: the reference and
//! the ship's motion either generated in Rust (`ShapedQuintic`, `WaveMotion`) or sampled at the
//! half steps by Python, the payload force as generated parts plus optional samples. It is
//! checked completely when it is built, so a batch refuses a bad run before it runs any. Runs
//! execute with the GIL released, in parallel for a batch, and stop within about 20 ms of
//! Ctrl-C (`interrupt.rs`). A run records its metrics always, and its trajectory every `record_every` steps (0:
//! metrics only, memory independent of the duration).
//!
//! The module follows a run's seams: [`signals`] (what a run owns of its signals), [`setup`]
//! (the typed control side and scoring, checked against the plant and the step), [`description`] (`RunDescription`),
//! [`execute`] (the owned run data and its loop), [`output`] (`RunOutput`) and [`pool`]
//! (running one or a batch).

mod description;
mod execute;
mod output;
mod pool;
mod setup;
mod signals;

pub(crate) use description::PyRunDescription;
pub(crate) use execute::RunData;
pub(crate) use output::PyRunOutput;
pub(crate) use pool::{batch_threads, pool, run, run_batch};
pub(crate) use setup::{check_run, PyControl, PyScoring};
pub(crate) use signals::{signal, OwnedShip};

/// The longest run accepted: 2^36 steps (about 19 hours of computing at 1 us a step).
pub(crate) const MAX_STEPS: u64 = 1 << 36;

/// Floats recorded per trajectory row: t, q (5), qd (5), u (3), sliding (3), gain (3).
const ROW_FLOATS: usize = 23;
