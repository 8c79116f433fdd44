//! The lanes' checks (`lane_checks`) on the portable `lanes::Lanes4`: four runs' plant steps
//! (`disturbance::advance_lanes`) and four closed-loop runs
//! (`closed_loop::run_closed_loop_lanes`, a queue of them) each the same as alone, to the bit. rust/simd runs the
//! same checks on its AVX lanes.

mod lane_checks;

use lane_checks::closed_loop::{self, Bits};
use offshore_crane_core::closed_loop::{run_closed_loop_lanes, LaneRun, RunStatus};
use offshore_crane_core::control::Law;
use offshore_crane_core::disturbance::advance_lanes;
use offshore_crane_core::lanes::Lanes4;
use offshore_crane_core::Error;

#[test]
fn four_runs_in_lanes_are_each_run_alone_to_the_bit() {
    lane_checks::four_runs_in_lanes_are_each_run_alone_to_the_bit(&advance_lanes::<Lanes4>);
}

#[test]
fn a_failing_lane_gets_its_own_error_and_the_others_their_results() {
    lane_checks::a_failing_lane_gets_its_own_error_and_the_others_their_results(&advance_lanes::<Lanes4>);
}

/// The queue in the portable lanes.
fn in_lanes(
    runs: Vec<LaneRun<'_, '_, '_, Law, Bits>>,
    report: &mut dyn FnMut(usize, Result<RunStatus, Error>),
) {
    run_closed_loop_lanes::<Lanes4, _, _, _, _>(runs, report);
}

#[test]
fn four_seas_and_laws_in_lanes_are_each_run_alone() {
    closed_loop::four_seas_and_laws_in_lanes_are_each_run_alone(&in_lanes);
}

#[test]
fn runs_that_end_early_or_differ_are_each_run_alone() {
    closed_loop::runs_that_end_early_or_differ_are_each_run_alone(&in_lanes);
}

#[test]
fn a_queue_refills_its_lanes_and_each_run_is_alone() {
    closed_loop::a_queue_refills_its_lanes_and_each_run_is_alone(&in_lanes, true);
}

#[test]
fn the_rope_run_diverges_alone() {
    closed_loop::the_rope_run_diverges_alone();
}
