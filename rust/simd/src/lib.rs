//! Four runs of the core at once in the lanes of one AVX register, chosen at run time.
//!
//! The core writes its plant arithmetic once over `lanes::Real` and stays `unsafe`-free; this
//! crate holds the one lane type that uses the CPU's vector instructions (`Avx4`, private) and
//! the run-time check that guards it. Its entry points are safe: on a CPU without AVX (or off
//! x86_64) they take each run's step on its own, with the same results, since a lane does the
//! scalar run's operations in its order (Rust never fuses a multiply and an add). Its tests
//! run the core's lane checks (`rust/core/tests/lane_checks`) on the AVX lanes.
//!
//! The lanes' arithmetic must be inlined into the function compiled for AVX here (the core
//! marks it `#[inline(always)]` and steps RK4 through a type, not a closure): an operation
//! called out of line would be compiled without AVX, and each intrinsic would become a call.

use offshore_crane_core::closed_loop::{LaneRun, Recorder, RunStatus};
use offshore_crane_core::control::Controller;
use offshore_crane_core::disturbance::PlantSteps;
use offshore_crane_core::{Error, State};

#[cfg(target_arch = "x86_64")]
mod avx;

/// Whether this CPU runs the AVX lanes (else every entry point takes the runs one by one).
pub fn lanes_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// `disturbance::advance` of four runs: in AVX lanes where the CPU has them, one by one
/// otherwise; the same results either way.
pub fn advance4(runs: &PlantSteps<'_>) -> [Result<State, Error>; 4] {
    #[cfg(target_arch = "x86_64")]
    if lanes_available() {
        // SAFETY: AVX was just detected.
        #[allow(unsafe_code)]
        return unsafe { avx::advance4(runs) };
    }
    runs.each_alone()
}

/// `closed_loop::run_closed_loop_with` of each run of a queue, four at a time, their plant
/// steps in AVX lanes where the CPU has them (`closed_loop::run_closed_loop_lanes`: a lane takes
/// the next run when its run ends; runs of another `closed_loop::lane_key` than the first's run
/// alone), each run alone otherwise; `report` gets each run's place in the queue and its status
/// as it ends, the same samples and statuses either way.
pub fn run_closed_loops<'a, 'r: 'a, 'd: 'a, C, R, I, F>(runs: I, mut report: F)
where
    C: Controller + 'a,
    R: Recorder + ?Sized + 'a,
    I: IntoIterator<Item = LaneRun<'a, 'r, 'd, C, R>>,
    F: FnMut(usize, Result<RunStatus, Error>),
{
    #[cfg(target_arch = "x86_64")]
    if lanes_available() {
        // SAFETY: AVX was just detected.
        #[allow(unsafe_code)]
        return unsafe { avx::run_closed_loops(runs, report) };
    }
    for (index, run) in runs.into_iter().enumerate() {
        report(index, run.run_alone());
    }
}
