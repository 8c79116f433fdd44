//! Running descriptions: one on the calling thread, a batch on the shared thread pool.

use super::description::PyRunDescription;
use super::execute::{Outcome, RunData};
use super::output::{finish, interrupted, PyRunOutput};
use super::ROW_FLOATS;
use crate::errors::invalid;
use crate::interrupt::{run_on_caller, run_on_caller_until, run_on_pool_until, PyStopRequest, StopFlag};
use offshore_crane_core::Error;
use pyo3::exceptions::PyMemoryError;
use pyo3::prelude::*;
use pyo3::types::PyList;
use rayon::prelude::*;
use std::sync::{Arc, Mutex};

/// Runs one description; Ctrl-C stops it and raises KeyboardInterrupt (with the stopped run
/// as ``.results[0]``).
#[pyfunction]
pub(crate) fn run(py: Python<'_>, description: PyRef<'_, PyRunDescription>) -> PyResult<PyRunOutput> {
    let data = Arc::clone(&description.data);
    let (executed, interrupt) = run_on_caller(py, |cancel| data.execute(cancel))?;
    let out = finish(py, &data, executed)?;
    match interrupt {
        None => Ok(out),
        Some(e) => {
            let list = PyList::new(py, [Py::new(py, out)?])?;
            Err(interrupted(py, e, list.into_any()))
        }
    }
}

/// The thread pool of the last batch, reused while the same size is asked for in the same
/// process (with the id of the process that made it).
pub(super) static POOL: Mutex<Option<(u32, usize, Arc<rayon::ThreadPool>)>> = Mutex::new(None);

pub(crate) fn pool(threads: usize) -> PyResult<Arc<rayon::ThreadPool>> {
    let mut cached = POOL.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    let process = std::process::id();
    if let Some((pid, n, p)) = cached.as_ref() {
        if *pid == process && *n == threads {
            return Ok(Arc::clone(p));
        }
    }
    if cached.as_ref().is_some_and(|(pid, _, _)| *pid != process) {
        // After os.fork() the child has none of the parent's pool threads: a job handed to that
        // pool would wait forever, and dropping it would wait for threads that are not there.
        // It is left as it is, and the child makes its own.
        std::mem::forget(cached.take());
    }
    let p = Arc::new(
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| invalid(format!("could not start {threads} threads: {e}")))?,
    );
    *cached = Some((process, threads, Arc::clone(&p)));
    Ok(p)
}

/// The threads a batch of `jobs` runs on: `requested` (None: every core), capped at the cores
/// and at the number of runs, which is all that can help.
pub(crate) fn batch_threads(requested: Option<usize>, jobs: usize) -> PyResult<usize> {
    let cores = std::thread::available_parallelism().map_or(1, std::num::NonZeroUsize::get);
    match requested {
        Some(0) => Err(invalid(
            "threads = 0 is not allowed: must be >= 1 (or None for every core)".to_string(),
        )),
        Some(n) => Ok(n.min(cores).min(jobs.max(1))),
        None => Ok(cores.min(jobs.max(1))),
    }
}

/// The runs a batch steps together in lanes.
const LANES: usize = 4;

/// A run's outcome: `Err` is a message for `MemoryError`.
type Executed = Result<Result<Outcome, Error>, String>;

/// The most runs of one lanes job: their storage (a sea's phasors, about 20 kB a run) is held
/// while the job runs.
const MOST_IN_LANES: usize = 64;

/// A batch's job: one run, or runs of one `RunData::lane_key` to step in lanes.
enum Job {
    Alone(usize),
    Lanes(Vec<usize>),
}

/// The batch's jobs. Runs of one `RunData::lane_key` go to lanes jobs when the CPU has the
/// lanes and there are four such runs for every thread (with fewer, one at a time keeps the
/// threads busier: four runs in lanes take about three runs' time on one thread), in their
/// order, in jobs of a multiple of four runs (the lanes stay full to a job's end when its runs
/// are of one length), about four jobs a thread (to balance the threads) and at most
/// [`MOST_IN_LANES`] runs a job; every other run is its own job, so that runs the lanes do not
/// take keep their own threads.
fn jobs(data: &[Arc<RunData>], threads: usize) -> Vec<Job> {
    let keys: Vec<Option<u64>> = data.iter().map(|d| d.lane_key()).collect();
    let in_lanes = keys.iter().flatten().count();
    let lanes = offshore_crane_simd::lanes_available() && in_lanes >= LANES * threads;
    let mut jobs = Vec::with_capacity(data.len());
    let mut groups: Vec<(u64, Vec<usize>)> = Vec::new();
    for (index, key) in keys.into_iter().enumerate() {
        match key.filter(|_| lanes) {
            None => jobs.push(Job::Alone(index)),
            Some(key) => match groups.iter_mut().find(|(k, _)| *k == key) {
                Some((_, runs)) => runs.push(index),
                None => groups.push((key, vec![index])),
            },
        }
    }
    let size = (in_lanes / (LANES * threads)).clamp(LANES, MOST_IN_LANES) / LANES * LANES;
    for (_, runs) in groups {
        jobs.extend(runs.chunks(size).map(|c| Job::Lanes(c.to_vec())));
    }
    jobs
}

/// A job's outcomes with their runs' indices.
fn execute_job(data: &[Arc<RunData>], job: &Job, cancel: &StopFlag) -> Vec<(usize, Executed)> {
    match job {
        Job::Alone(i) => data
            .get(*i)
            .map(|d| (*i, d.execute(cancel)))
            .into_iter()
            .collect(),
        Job::Lanes(indices) => {
            let runs: Vec<&RunData> = indices
                .iter()
                .filter_map(|&i| data.get(i).map(|d| &**d))
                .collect();
            indices
                .iter()
                .copied()
                .zip(RunData::execute_lanes(&runs, cancel))
                .collect()
        }
    }
}

/// Runs descriptions in parallel threads; results in order. A run that diverges is a result
/// with its status. Ctrl-C stops every run and raises KeyboardInterrupt with ``.results``:
/// the finished runs complete, the others stopped where they were.
/// With a `stop` request, setting it (from any thread) stops every run where it is, and the
/// results come back, those runs stopped.
#[pyfunction]
#[pyo3(signature = (descriptions, threads=None, stop=None))]
pub(crate) fn run_batch(
    py: Python<'_>,
    descriptions: Vec<PyRef<'_, PyRunDescription>>,
    threads: Option<usize>,
    stop: Option<PyRef<'_, PyStopRequest>>,
) -> PyResult<Vec<PyRunOutput>> {
    let request = stop.map(|s| s.flag());
    let data: Vec<Arc<RunData>> = descriptions.iter().map(|d| Arc::clone(&d.data)).collect();
    let rows: u64 = data.iter().map(|d| d.recorded_rows() as u64).sum();
    crate::memory::check(
        &format!("recording the batch's {rows} rows"),
        rows.saturating_mul((ROW_FLOATS * 8) as u64),
    )
    .map_err(|m| {
        PyMemoryError::new_err(format!(
            "{m}: record fewer rows (record_every) or run fewer at once"
        ))
    })?;
    let threads = batch_threads(threads, data.len())?;
    let jobs = jobs(&data, threads);
    let (executed, interrupt) = if threads == 1 {
        run_on_caller_until(py, request, |cancel| {
            jobs.iter()
                .flat_map(|job| execute_job(&data, job, cancel))
                .collect::<Vec<_>>()
        })?
    } else {
        let pool = pool(threads)?;
        run_on_pool_until(py, &pool, request, |cancel| {
            pool.install(|| {
                jobs.par_iter()
                    .flat_map_iter(|job| execute_job(&data, job, cancel))
                    .collect::<Vec<_>>()
            })
        })?
    };
    // The jobs' outcomes back in the runs' order.
    let mut ordered: Vec<Option<Executed>> = data.iter().map(|_| None).collect();
    for (index, e) in executed {
        if let Some(slot) = ordered.get_mut(index) {
            *slot = Some(e);
        }
    }
    let executed: Vec<Executed> = ordered
        .into_iter()
        .map(|e| e.unwrap_or_else(|| Err("a run of the batch was not executed".to_string())))
        .collect();
    let mut outputs = Vec::with_capacity(data.len());
    for (d, e) in data.iter().zip(executed) {
        outputs.push(finish(py, d, e)?);
    }
    match interrupt {
        None => Ok(outputs),
        Some(e) => {
            let items = outputs
                .into_iter()
                .map(|o| Py::new(py, o))
                .collect::<PyResult<Vec<_>>>()?;
            let list = PyList::new(py, items)?;
            Err(interrupted(py, e, list.into_any()))
        }
    }
}
