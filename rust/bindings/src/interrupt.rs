//! Long calls into Rust that Ctrl-C can stop.
//!
//! Python runs its signal handlers (`check_signals`) only on its main thread and only when
//! asked, with the GIL. Work that runs on the calling thread ([`run_on_caller`]: one run, one
//! open-loop integration, a batch on one thread) releases the GIL and, on the main thread,
//! every [`POLL_STEPS`] steps looks at the clock: every [`CALLER_CHECK_INTERVAL`] it takes the
//! GIL back for a moment to check for signals (off the main thread it never does: the check
//! would do nothing, and waiting for the GIL while another Python thread holds it would slow
//! the run). Work spread over a pool ([`run_on_pool`]) runs on the pool's threads while the
//! calling thread, the GIL released, wakes every [`POOL_CHECK_INTERVAL`] to check. Either way,
//! when a handler raises (a `KeyboardInterrupt` from Ctrl-C) the work is told through a flag
//! that recorders poll every [`POLL_STEPS`] steps (about a millisecond at 1 us a step); its
//! results are kept, and the exception is handed back to the caller with them.
//!
//! A run on the calling thread costs no thread: spawning one for every call cost about 80 us
//! (its stack mapped and unmapped), more than a short run itself. A run needs some 220 KiB of
//! stack, so a caller with less than [`STACK_NEEDED`] left (a thread made with a small
//! `threading.stack_size`, musl's 128 KiB default) gets a thread of its own, as before.

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How often (in integrator steps) a run looks at the stop flag.
pub(crate) const POLL_STEPS: usize = 1024;

/// How often a run on the main thread checks for signals. Each check waits for the GIL, up to
/// Python's switch interval (5 ms) while another thread runs Python: at this interval that
/// costs at most a few per cent, and Ctrl-C still stops a run within about 0.1 s.
pub(crate) const CALLER_CHECK_INTERVAL: Duration = Duration::from_millis(100);

/// How often the caller checks for signals while a pool runs the work.
pub(crate) const POOL_CHECK_INTERVAL: Duration = Duration::from_millis(20);

/// The stack a caller must have left for a run on its own thread (a run needs about 220 KiB).
pub(crate) const STACK_NEEDED: usize = 1 << 20;

/// How long [`run_split`]'s calling thread, its share done, spins waiting for the pool's
/// shares before it parks. Parked, it is woken by the last share's `unpark`, which took 10 to
/// 12 us of a vector environment's call on this project's AMD EPYC (2 cores under KVM: a call
/// of 64 one-step episodes on 2 threads 32 -> 20.5 us with the spin, 256 episodes 83 -> 74 us,
/// builds interleaved); the shares of one call end microseconds apart, so the spin rarely lasts
/// long, and it is bounded where they do not (skipped or diverged episodes on one side).
const SPIN_BEFORE_PARK: Duration = Duration::from_micros(200);

/// The stack of a thread made for a run whose caller has too little (as the main thread's).
const WORKER_STACK: usize = 8 << 20;

const BUG: &str = "a simulation thread failed unexpectedly; please report this as a bug";

/// A request to stop a call's runs, made from any thread: a call given one stops its runs
/// where they are, within about a thousand steps of set(), as Ctrl-C would, and returns their
/// results (stopped) instead of raising. For work run off Python's main thread, where Ctrl-C
/// cannot reach it (a campaign's chunks on worker threads). A request stays set: a later call
/// given it stops at its first look. It cannot be pickled (it is one process's flag).
//
// (Plain text above: it is the class's Python docstring. The flag is polled every POLL_STEPS.)
#[pyclass(name = "StopRequest", module = "offshore_crane._core", frozen)]
#[derive(Default)]
pub(crate) struct PyStopRequest {
    requested: Arc<AtomicBool>,
}

#[pymethods]
impl PyStopRequest {
    #[new]
    fn new() -> Self {
        PyStopRequest::default()
    }

    /// Asks every call given this request to stop its runs (for good: a request is not reset).
    fn set(&self) {
        self.requested.store(true, Ordering::Relaxed);
    }

    /// Whether `set` has been called.
    fn is_set(&self) -> bool {
        self.requested.load(Ordering::Relaxed)
    }

    fn __repr__(&self) -> String {
        format!(
            "StopRequest(set={})",
            if self.is_set() { "True" } else { "False" }
        )
    }
}

impl PyStopRequest {
    /// The flag a call's [`StopFlag`] watches.
    pub(crate) fn flag(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.requested)
    }
}

/// What a run polls to know whether to stop.
pub(crate) struct StopFlag {
    cancel: AtomicBool,
    /// A [`PyStopRequest`]'s flag, if the call was given one.
    requested: Option<Arc<AtomicBool>>,
    /// Set when the work runs on Python's main thread, which then checks for signals itself.
    caller: Option<CallerSignals>,
}

/// The signal checks of work on the main thread.
struct CallerSignals {
    /// The main thread: work it shares with a pool ([`run_split`]) is checked from it alone.
    thread: std::thread::ThreadId,
    started: Instant,
    /// When signals were last checked, ns after `started`.
    checked: AtomicU64,
    raised: Mutex<Option<PyErr>>,
}

impl StopFlag {
    fn new(checks_signals: bool, requested: Option<Arc<AtomicBool>>) -> StopFlag {
        StopFlag {
            cancel: AtomicBool::new(false),
            requested,
            caller: checks_signals.then(|| CallerSignals {
                thread: std::thread::current().id(),
                started: Instant::now(),
                checked: AtomicU64::new(0),
                raised: Mutex::new(None),
            }),
        }
    }

    /// The flag of work about to run on the calling thread, which checks for signals itself if
    /// it is Python's main thread. Asking that runs Python code, in which a signal's handler may
    /// raise (a Ctrl-C just before the work, seen on a loaded machine): the work then starts
    /// stopped, as it would have been a moment later, and the exception is handed back with its
    /// results (`e.results`), not raised before the work with none.
    fn for_caller(py: Python<'_>, requested: Option<Arc<AtomicBool>>) -> StopFlag {
        match on_main_thread(py) {
            Ok(main) => StopFlag::new(main, requested),
            Err(e) => {
                let flag = StopFlag::new(true, requested);
                flag.cancel.store(true, Ordering::Relaxed);
                if let Some(caller) = &flag.caller {
                    let mut raised = caller
                        .raised
                        .lock()
                        .unwrap_or_else(std::sync::PoisonError::into_inner);
                    *raised = Some(e);
                }
                flag
            }
        }
    }

    /// Whether to stop, looked at every [`POLL_STEPS`] steps (and, on the main thread, a check
    /// for signals when [`CALLER_CHECK_INTERVAL`] has passed since the last).
    #[inline]
    pub(crate) fn should_stop(&self, step: usize) -> bool {
        if step % POLL_STEPS != 0 {
            return false;
        }
        if let Some(caller) = &self.caller {
            self.check_signals(caller);
        }
        self.cancel.load(Ordering::Relaxed)
            || self.requested.as_ref().is_some_and(|r| r.load(Ordering::Relaxed))
    }

    /// A check for signals now (on the main thread, when [`CALLER_CHECK_INTERVAL`] has passed
    /// since the last), for a caller that waits rather than steps.
    fn poll_signals(&self) {
        if let Some(caller) = &self.caller {
            self.check_signals(caller);
        }
    }

    #[cold]
    fn check_signals(&self, caller: &CallerSignals) {
        if std::thread::current().id() != caller.thread {
            return;
        }
        let now = u64::try_from(caller.started.elapsed().as_nanos()).unwrap_or(u64::MAX);
        let last = caller.checked.load(Ordering::Relaxed);
        if now.saturating_sub(last) < CALLER_CHECK_INTERVAL.as_nanos() as u64 {
            return;
        }
        caller.checked.store(now, Ordering::Relaxed);
        // None: the interpreter is finalizing, and no handler can run.
        if let Some(Err(e)) = Python::try_attach(|py| py.check_signals()) {
            self.cancel.store(true, Ordering::Relaxed);
            let mut raised = caller
                .raised
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            raised.get_or_insert(e);
        }
    }
}

/// A signal that arrived after the work's last check, handled now (as Python would on return)
/// so that the results go with its exception.
fn after_the_work(py: Python<'_>) -> Option<PyErr> {
    py.check_signals().err()
}

/// A signal that arrived while a call built its results, handled before it returns them: a
/// signal taken by Python after the return would lose results the work had already kept (an
/// episode a period further on than its caller knows). What is left is the return itself.
pub(crate) fn signal_before_return(py: Python<'_>) -> Option<PyErr> {
    after_the_work(py)
}

/// Whether this is Python's main thread, the only one on which signal handlers run. Asked of
/// Python once per OS thread and process and remembered, so that a short call (an
/// environment's step) does not pay two Python calls for it. The process id is kept with the
/// answer: after `os.fork()` the forking thread is the child's main thread, whatever it was in
/// the parent, and the child asks again.
fn on_main_thread(py: Python<'_>) -> PyResult<bool> {
    thread_local! {
        static MAIN: std::cell::Cell<Option<(u32, bool)>> = const { std::cell::Cell::new(None) };
    }
    let process = std::process::id();
    if let Some((pid, known)) = MAIN.with(std::cell::Cell::get) {
        if pid == process {
            return Ok(known);
        }
    }
    let threading = py.import("threading")?;
    let main = threading.call_method0("main_thread")?.getattr("ident")?;
    let here = threading.call_method0("get_ident")?.eq(main)?;
    MAIN.with(|m| m.set(Some((process, here))));
    Ok(here)
}

/// Integrator steps a call may take with the GIL held ([`run_holding_gil`]).
pub(crate) const SHORT_STEPS: usize = 32;

/// Integrator steps in all above which a vector environment's call is split over its threads
/// ([`run_split`]); at most this many run on the calling thread alone. Measured on this
/// project's AMD EPYC (2 cores, one-step episodes, builds interleaved): 2 threads 0.85x as fast
/// at 4 episodes, even at 8, 1.3x at 16, 1.4x at 24 to 32, 1.55x at 48 to 64.
pub(crate) const SPLIT_ABOVE_STEPS: usize = 8;

/// Runs short work (at most [`SHORT_STEPS`] integrator steps: some 30 us, 0.6 ms with the MPC
/// sampling every step) on the calling thread with the GIL held: releasing and taking it back
/// cost more than a one-step environment call's integration (a sixth of its instructions
/// outside Python). Nothing asks it to stop: the caller takes a signal that arrived meanwhile
/// with [`signal_before_return`] and ends what it stepped. Another Python thread waits for the
/// interpreter's switch interval meanwhile, as behind any Python loop.
pub(crate) fn run_holding_gil<T>(work: impl FnOnce(&StopFlag) -> T) -> T {
    work(&StopFlag::new(false, None))
}

/// Runs `work` on the calling thread with the GIL released (on a thread of its own if the
/// caller has too little stack left), checking for signals while it runs. Returns its result
/// and the exception a signal handler raised, if any (the work was then asked to stop and
/// returned what it had).
pub(crate) fn run_on_caller<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&StopFlag) -> T + Send,
) -> PyResult<(T, Option<PyErr>)> {
    run_on_caller_until(py, None, work)
}

/// [`run_on_caller`], the work also stopped when `request` (a [`PyStopRequest`]'s flag) is set.
pub(crate) fn run_on_caller_until<T: Send>(
    py: Python<'_>,
    request: Option<Arc<AtomicBool>>,
    work: impl FnOnce(&StopFlag) -> T + Send,
) -> PyResult<(T, Option<PyErr>)> {
    if stacker::remaining_stack().is_some_and(|left| left < STACK_NEEDED) {
        return run_interruptibly(py, request, work);
    }
    let flag = StopFlag::for_caller(py, request);
    let out = py
        .detach(|| catch_unwind(AssertUnwindSafe(|| work(&flag))))
        .map_err(|_| PyRuntimeError::new_err(BUG))?;
    let raised = flag.caller.and_then(|c| {
        c.raised
            .into_inner()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    });
    Ok((out, raised.or_else(|| after_the_work(py))))
}

/// Runs `work` on every item, the items split into `parts` runs of consecutive items: the first
/// on the calling thread (the GIL released, checking for signals as [`run_on_caller`] does),
/// the others as jobs of `pool`. Results in the items' order. For short calls of even work (a
/// vector environment's step): the caller computes instead of waiting, so only `parts - 1` of
/// the pool's threads are woken, and no thread is spawned.
pub(crate) fn run_split<I: Send, T: Send>(
    py: Python<'_>,
    pool: &rayon::ThreadPool,
    items: Vec<I>,
    parts: usize,
    work: impl Fn(&StopFlag, I) -> T + Sync,
) -> PyResult<(Vec<T>, Option<PyErr>)> {
    let low_stack = stacker::remaining_stack().is_some_and(|left| left < STACK_NEEDED);
    if parts <= 1 || low_stack {
        return run_on_pool(py, pool, |stop| {
            items.into_iter().map(|i| work(stop, i)).collect()
        });
    }
    let flag = StopFlag::for_caller(py, None);
    let size = items.len().div_ceil(parts);
    let mut rest = items.into_iter();
    let mine: Vec<I> = rest.by_ref().take(size).collect();
    let theirs: Vec<Vec<I>> = (1..parts).map(|_| rest.by_ref().take(size).collect()).collect();
    let mut results: Vec<Option<Vec<T>>> = theirs.iter().map(|_| None).collect();
    let (stop, work) = (&flag, &work);
    let run = &|chunk: Vec<I>| chunk.into_iter().map(|i| work(stop, i)).collect::<Vec<T>>();
    let pending = &AtomicUsize::new(theirs.len());
    let caller = &std::thread::current();
    let first = py.detach(|| {
        pool.in_place_scope(|scope| {
            for (chunk, slot) in theirs.into_iter().zip(results.iter_mut()) {
                scope.spawn(move |_| {
                    *slot = catch_unwind(AssertUnwindSafe(|| run(chunk))).ok();
                    pending.fetch_sub(1, Ordering::AcqRel);
                    caller.unpark();
                });
            }
            let mine = catch_unwind(AssertUnwindSafe(|| run(mine))).ok();
            // Its share done (or cut short: diverged, skipped), the calling thread waits for the
            // pool's shares: spinning first (SPIN_BEFORE_PARK), then parked and checking for
            // signals until they are done, as run_on_pool's does.
            let spinning = std::time::Instant::now();
            while pending.load(Ordering::Acquire) > 0 && spinning.elapsed() < SPIN_BEFORE_PARK {
                std::hint::spin_loop();
            }
            while pending.load(Ordering::Acquire) > 0 {
                std::thread::park_timeout(POOL_CHECK_INTERVAL);
                flag.poll_signals();
            }
            mine
        })
    });
    let mut out = first.ok_or_else(|| PyRuntimeError::new_err(BUG))?;
    for part in results {
        out.extend(part.ok_or_else(|| PyRuntimeError::new_err(BUG))?);
    }
    let raised = flag.caller.and_then(|c| {
        c.raised
            .into_inner()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    });
    Ok((out, raised.or_else(|| after_the_work(py))))
}

/// Runs `work` as a job of `pool` (which it may spread over the pool's threads), the GIL
/// released, while the calling thread checks for signals as [`run_interruptibly`]'s does. The
/// job runs on a thread the pool already has: a thread spawned per call cost about 80 us (its
/// stack mapped and unmapped), more than a vector environment's whole step of 256 episodes on
/// two threads.
pub(crate) fn run_on_pool<T: Send>(
    py: Python<'_>,
    pool: &rayon::ThreadPool,
    work: impl FnOnce(&StopFlag) -> T + Send,
) -> PyResult<(T, Option<PyErr>)> {
    run_on_pool_until(py, pool, None, work)
}

/// [`run_on_pool`], the work also stopped when `request` (a [`PyStopRequest`]'s flag) is set.
pub(crate) fn run_on_pool_until<T: Send>(
    py: Python<'_>,
    pool: &rayon::ThreadPool,
    request: Option<Arc<AtomicBool>>,
    work: impl FnOnce(&StopFlag) -> T + Send,
) -> PyResult<(T, Option<PyErr>)> {
    let flag = StopFlag::new(false, request);
    let done = AtomicBool::new(false);
    let caller = std::thread::current();
    let mut slot = None;
    let interrupt = pool.in_place_scope(|scope| {
        scope.spawn(|_| {
            slot = Some(catch_unwind(AssertUnwindSafe(|| work(&flag))));
            done.store(true, Ordering::Release);
            caller.unpark();
        });
        let mut interrupt = None;
        while !done.load(Ordering::Acquire) {
            py.detach(|| std::thread::park_timeout(POOL_CHECK_INTERVAL));
            if interrupt.is_none() {
                if let Err(e) = py.check_signals() {
                    flag.cancel.store(true, Ordering::Relaxed);
                    interrupt = Some(e);
                }
            }
        }
        interrupt
    });
    match slot {
        Some(Ok(out)) => Ok((out, interrupt.or_else(|| after_the_work(py)))),
        _ => Err(PyRuntimeError::new_err(BUG)),
    }
}

/// Runs `work` on a worker thread (which may spread it over a pool), the GIL released,
/// checking for signals while it runs. Returns its result and the exception a signal handler
/// raised, if any (the work was then asked to stop and returned what it had).
pub(crate) fn run_interruptibly<T: Send>(
    py: Python<'_>,
    request: Option<Arc<AtomicBool>>,
    work: impl FnOnce(&StopFlag) -> T + Send,
) -> PyResult<(T, Option<PyErr>)> {
    let flag = StopFlag::new(false, request);
    let cancel = &flag.cancel;
    let done = AtomicBool::new(false);
    let caller = std::thread::current();
    std::thread::scope(|scope| {
        let worker = std::thread::Builder::new()
            .stack_size(WORKER_STACK)
            .spawn_scoped(scope, || {
                let out = work(&flag);
                done.store(true, Ordering::Release);
                caller.unpark();
                out
            })
            .map_err(|e| PyRuntimeError::new_err(format!("could not start a simulation thread: {e}")))?;
        let mut interrupt = None;
        while !done.load(Ordering::Acquire) {
            py.detach(|| std::thread::park_timeout(POOL_CHECK_INTERVAL));
            if interrupt.is_none() {
                if let Err(e) = py.check_signals() {
                    cancel.store(true, Ordering::Relaxed);
                    interrupt = Some(e);
                }
            }
        }
        let out = py
            .detach(|| worker.join())
            .map_err(|_| PyRuntimeError::new_err(BUG))?;
        Ok((out, interrupt.or_else(|| after_the_work(py))))
    })
}
