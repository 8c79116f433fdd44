//! One RK4 step of the plant on a moving ship, as the integrators take it: the ship's motion at
//! the step's start, midpoint and end turned into rail frames (the start is the previous step's
//! end, so two new ones a step), then four stage evaluations of M, h and the solve. Shared by
//! the criterion benchmark `rk4 step` (`benches/model.rs`) and the flop count of
//! `benches/plant_flops.rs`, so that the time and the count are of the same source (compiled
//! into two binaries of the same profile, each inlined on its own).

use nalgebra::Vector3;
use offshore_crane_core::integrate::rk4_step;
use offshore_crane_core::kinematics::RailFrame;
use offshore_crane_core::model::EquationsOfMotion;
use offshore_crane_core::ship::ShipKinematics;
use offshore_crane_core::{CraneParams, Error, ShipMotion, State};
use std::hint::black_box;

#[path = "../rust/core/tests/common/mod.rs"]
mod common;

/// The ship of the step: [`common::heaving_ship`] with its pitch in phase.
pub fn ship_at(t: f64) -> ShipMotion {
    common::heaving_ship(t, 0.0)
}

/// The step's inputs: a swinging state, the drives' forces, a force on the payload, and the
/// ship's motion at the step's three times (1 ms steps at t = 1.3 s).
pub struct MovingShipStep {
    pub params: CraneParams,
    pub state: State,
    pub u: Vector3<f64>,
    pub force: Vector3<f64>,
    pub samples: [ShipMotion; 3],
    start: RailFrame,
}

impl MovingShipStep {
    pub fn new() -> Self {
        let params = CraneParams::PAPER;
        let samples = [ship_at(1.3), ship_at(1.3005), ship_at(1.301)];
        MovingShipStep {
            params,
            state: State::new([1.0, 2.0, 9.0, 0.05, -0.03], [0.2, 0.1, -0.1, 0.01, 0.02]),
            u: Vector3::new(1e3, -2e3, -1.97e5),
            force: Vector3::new(50.0, 0.0, 0.0),
            start: RailFrame::new(&params, &ShipKinematics::new(&samples[0])),
            samples,
        }
    }

    /// The step: two new rail frames and RK4's four stages.
    #[inline]
    pub fn step(&self) -> Result<State, Error> {
        let (params, u, force) = (&self.params, &self.u, &self.force);
        let mid = RailFrame::new(params, &ShipKinematics::new(black_box(&self.samples[1])));
        let end = RailFrame::new(params, &ShipKinematics::new(black_box(&self.samples[2])));
        rk4_step(1e-3, black_box(&self.state), |stage, v| {
            let rail = match stage {
                0 => &self.start,
                1 => &mid,
                _ => &end,
            };
            let qdd = EquationsOfMotion::on_rail(params, v, rail)?.accelerations(u, force)?;
            Ok(State { q: v.qd, qd: qdd })
        })
    }
}
