//! Long calls into Rust that Ctrl-C can stop.
//!
//! Python runs its signal handlers (`check_signals`) only when asked, with the GIL. Work that
//! runs on the calling thread ([`run_on_caller`]: one run, one open-loop integration, a batch
//! on one thread) releases the GIL and, every [`POLL_STEPS`] steps, looks at the clock; every
//! [`CHECK_INTERVAL`] it takes the GIL back for a moment to check for signals. Work spread
//! over a pool ([`run_interruptibly`]) runs on worker threads while the calling thread, the
//! GIL released, wakes every [`CHECK_INTERVAL`] to check. Either way, when a handler raises
//! (a `KeyboardInterrupt` from Ctrl-C) the work is told through a flag that recorders poll
//! every [`POLL_STEPS`] steps (about a millisecond at 1 us a step); its results are kept, and
//! the exception is handed back to the caller with them.
//!
//! A run on the calling thread costs no thread: spawning one for every call cost about 80 us
//! (its stack mapped and unmapped), more than a short run itself.

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How often (in integrator steps) a run looks at the stop flag.
pub(crate) const POLL_STEPS: usize = 1024;

/// How often signals are checked while work runs.
pub(crate) const CHECK_INTERVAL: Duration = Duration::from_millis(20);

/// What a run polls to know whether to stop.
pub(crate) struct StopFlag {
    cancel: AtomicBool,
    /// Set when the work runs on the calling thread, which then checks for signals itself.
    caller: Option<CallerSignals>,
}

/// The signal checks of work on the calling thread.
struct CallerSignals {
    started: Instant,
    /// When signals were last checked, ns after `started`.
    checked: AtomicU64,
    raised: Mutex<Option<PyErr>>,
}

impl StopFlag {
    fn new(caller: bool) -> StopFlag {
        StopFlag {
            cancel: AtomicBool::new(false),
            caller: caller.then(|| CallerSignals {
                started: Instant::now(),
                checked: AtomicU64::new(0),
                raised: Mutex::new(None),
            }),
        }
    }

    /// Whether to stop, looked at every [`POLL_STEPS`] steps (and, on the calling thread, a
    /// check for signals when [`CHECK_INTERVAL`] has passed since the last).
    #[inline]
    pub(crate) fn should_stop(&self, step: usize) -> bool {
        if step % POLL_STEPS != 0 {
            return false;
        }
        if let Some(caller) = &self.caller {
            self.check_signals(caller);
        }
        self.cancel.load(Ordering::Relaxed)
    }

    #[cold]
    fn check_signals(&self, caller: &CallerSignals) {
        let now = u64::try_from(caller.started.elapsed().as_nanos()).unwrap_or(u64::MAX);
        let last = caller.checked.load(Ordering::Relaxed);
        if now.saturating_sub(last) < CHECK_INTERVAL.as_nanos() as u64 {
            return;
        }
        caller.checked.store(now, Ordering::Relaxed);
        if let Err(e) = Python::attach(|py| py.check_signals()) {
            self.cancel.store(true, Ordering::Relaxed);
            let mut raised = caller
                .raised
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            raised.get_or_insert(e);
        }
    }
}

/// Runs `work` on the calling thread with the GIL released, checking for signals while it
/// runs. Returns its result and the exception a signal handler raised, if any (the work was
/// then asked to stop and returned what it had).
pub(crate) fn run_on_caller<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&StopFlag) -> T + Send,
) -> PyResult<(T, Option<PyErr>)> {
    let flag = StopFlag::new(true);
    let out = py.detach(|| work(&flag));
    let raised = flag.caller.and_then(|c| {
        c.raised
            .into_inner()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    });
    // A signal that arrived after the last poll is handled now, as Python would on return.
    let raised = match raised {
        Some(e) => Some(e),
        None => py.check_signals().err(),
    };
    Ok((out, raised))
}

/// Runs `work` on a worker thread (which spreads it over a pool), the GIL released, checking
/// for signals while it runs. Returns its result and the exception a signal handler raised,
/// if any (the work was then asked to stop and returned what it had).
pub(crate) fn run_interruptibly<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&StopFlag) -> T + Send,
) -> PyResult<(T, Option<PyErr>)> {
    let flag = StopFlag::new(false);
    let cancel = &flag.cancel;
    let done = AtomicBool::new(false);
    let caller = std::thread::current();
    std::thread::scope(|scope| {
        let worker = scope.spawn(|| {
            let out = work(&flag);
            done.store(true, Ordering::Release);
            caller.unpark();
            out
        });
        let mut interrupt = None;
        while !done.load(Ordering::Acquire) {
            py.detach(|| std::thread::park_timeout(CHECK_INTERVAL));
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
