//! The core's lanes checks (`rust/core/tests/lane_checks`) on this crate's entry points, so on
//! its AVX lanes, the type that ships: four runs' plant steps and queues of closed-loop runs, each
//! the same as alone, to the bit. On a CPU without AVX the entry points take the runs one by
//! one, and the checks say so instead of passing for the lanes.

#[path = "../../core/tests/lane_checks/mod.rs"]
mod lane_checks;

use lane_checks::closed_loop::{self, Bits};
use offshore_crane_core::closed_loop::{LaneRun, RunStatus};
use offshore_crane_core::control::Law;
use offshore_crane_core::Error;
use offshore_crane_simd::{advance4, lanes_available, run_closed_loops};

/// The queue on this crate's entry point.
fn in_lanes(
    runs: Vec<LaneRun<'_, '_, '_, Law, Bits>>,
    report: &mut dyn FnMut(usize, Result<RunStatus, Error>),
) {
    run_closed_loops(runs, report);
}

/// Whether the AVX lanes run here (else the test reports that it checked the fallback).
fn avx() -> bool {
    let available = lanes_available();
    if !available {
        eprintln!("no AVX on this CPU: the entry points' one-by-one path is checked, not the lanes");
    }
    available
}

#[test]
fn four_runs_in_avx_lanes_are_each_run_alone_to_the_bit() {
    avx();
    lane_checks::four_runs_in_lanes_are_each_run_alone_to_the_bit(&advance4);
}

#[test]
fn a_failing_avx_lane_gets_its_own_error_and_the_others_their_results() {
    avx();
    lane_checks::a_failing_lane_gets_its_own_error_and_the_others_their_results(&advance4);
}

#[test]
fn four_closed_loops_in_avx_lanes_are_each_run_alone() {
    avx();
    closed_loop::four_seas_and_laws_in_lanes_are_each_run_alone(&in_lanes);
}

#[test]
fn closed_loops_that_end_early_or_differ_in_avx_lanes_are_each_run_alone() {
    avx();
    closed_loop::runs_that_end_early_or_differ_are_each_run_alone(&in_lanes);
}

#[test]
fn a_queue_in_avx_lanes_refills_them_and_each_run_is_alone() {
    closed_loop::a_queue_refills_its_lanes_and_each_run_is_alone(&in_lanes, avx());
}
