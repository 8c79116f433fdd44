//! Long calls into Rust that Ctrl-C can stop.
//!
//! The work runs on a worker thread while the calling thread, with the GIL released, wakes
//! every 20 ms to let Python run its signal handlers (`check_signals`). When one raises (a
//! `KeyboardInterrupt` from Ctrl-C), the worker is told through a flag that recorders poll
//! every [`POLL_STEPS`] steps (about a millisecond at 1 us a step); its results are kept, and
//! the exception is handed back to the caller with them.

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// How often (in integrator steps) a run looks at the stop flag.
pub(crate) const POLL_STEPS: usize = 1024;

/// Whether the flag asks to stop, looked at every [`POLL_STEPS`] steps.
#[inline]
pub(crate) fn should_stop(cancel: &AtomicBool, step: usize) -> bool {
    step % POLL_STEPS == 0 && cancel.load(Ordering::Relaxed)
}

/// Runs `work` on a worker thread, the GIL released, checking for signals while it runs.
/// Returns its result and the exception a signal handler raised, if any (the work was then
/// asked to stop and returned what it had).
pub(crate) fn run_interruptibly<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&AtomicBool) -> T + Send,
) -> PyResult<(T, Option<PyErr>)> {
    let cancel = AtomicBool::new(false);
    let done = AtomicBool::new(false);
    let caller = std::thread::current();
    std::thread::scope(|scope| {
        let worker = scope.spawn(|| {
            let out = work(&cancel);
            done.store(true, Ordering::Release);
            caller.unpark();
            out
        });
        let mut interrupt = None;
        while !done.load(Ordering::Acquire) {
            py.detach(|| std::thread::park_timeout(Duration::from_millis(20)));
            if interrupt.is_none() {
                if let Err(e) = py.check_signals() {
                    cancel.store(true, Ordering::Relaxed);
                    interrupt = Some(e);
                }
            }
        }
        let out = py.detach(|| worker.join()).map_err(|_| {
            PyRuntimeError::new_err("a simulation thread failed unexpectedly; please report this as a bug")
        })?;
        Ok((out, interrupt))
    })
}
