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

use offshore_crane_core::closed_loop::{lanes_apply, LaneRun, Recorder, RunStatus};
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

/// `closed_loop::run_closed_loop_with` of four runs: their plant steps in AVX lanes where the
/// CPU has them and the runs allow it (`closed_loop::lanes_apply`: the ideal crane, a sampled
/// law, one step), each run alone otherwise; the same samples and statuses either way.
pub fn run_closed_loop4<C: Controller, R: Recorder + ?Sized>(
    runs: [LaneRun<'_, '_, '_, C, R>; 4],
) -> [Result<RunStatus, Error>; 4] {
    #[cfg(target_arch = "x86_64")]
    if lanes_available() && lanes_apply(&runs) {
        // SAFETY: AVX was just detected.
        #[allow(unsafe_code)]
        return unsafe { avx::run_closed_loop4(runs) };
    }
    runs.map(LaneRun::run_alone)
}
