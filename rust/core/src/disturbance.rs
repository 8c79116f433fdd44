//! What moves the crane besides its drives: the ship's motion and a force on the payload,
//! read at every RK4 stage, and the one plant step that every loop (open loop, closed loop,
//! the step-wise simulator) takes with them.

use crate::error::Error;
use crate::friction::Friction;
use crate::integrate::{rk4_step, rk4_step_of, OdeState, Rate};
use crate::kinematics::{lanes_of, RailFrame};
use crate::lanes::{Lanes, Real};
use crate::model::EquationsOfMotion;
use crate::params::CraneParams;
use crate::ship::ShipMotion;
use crate::signal::{PayloadForce, ShipSource, Signal};
use crate::state::State;
use nalgebra::{SVector, Vector3};

/// The time of half-step index `i` from `t0` with step `dt`: `t0 + (dt/2) i`, computed in
/// this order everywhere (Python's planner samples `t0 + 0.5 dt arange(2N + 1)` the same way).
#[inline]
pub fn half_step_time(t0: f64, dt: f64, i: usize) -> f64 {
    t0 + (0.5 * dt) * i as f64
}

/// The ship's motion and the force on the payload (inertial frame, N).
#[derive(Debug)]
pub struct Disturbances<'a> {
    /// Heave, roll, pitch with derivatives.
    pub ship: ShipSource<'a>,
    /// Force on the payload.
    pub payload_force: PayloadForce<'a>,
}

impl<'a> Disturbances<'a> {
    /// Still water, no force on the payload.
    pub fn none() -> Disturbances<'a> {
        Disturbances {
            ship: ShipSource::STILL,
            payload_force: PayloadForce::none(),
        }
    }

    /// Checks sampled signals for `steps` steps of `dt` from `t0` (lengths, finite samples)
    /// and that generated parts cover the run.
    pub fn check(&self, steps: usize, t0: f64, dt: f64) -> Result<(), Error> {
        let end = half_step_time(t0, dt, 2 * steps);
        self.ship.check(steps, t0, end)?;
        self.payload_force.check(steps, t0, end)
    }

    /// Whether the inputs are the same at every stage: a constant ship motion (still water, or
    /// a ship held at one attitude) and a constant payload force with no generated parts. The
    /// loops then build them once instead of at every half step.
    pub fn is_constant(&self) -> bool {
        matches!(self.ship, ShipSource::Sampled(Signal::Constant(_)))
            && matches!(self.payload_force.sampled, Signal::Constant(_))
            && self.payload_force.parts.is_empty()
    }

    /// The rail frame, ship motion and payload force at half-step index `i`, time `time`.
    #[inline]
    pub fn at(&mut self, params: &CraneParams, i: usize, time: f64) -> Result<StageInputs, Error> {
        let ship = self.ship.at(i, time)?;
        Ok(StageInputs::new(params, ship, self.payload_force.at(i, time)?))
    }

    /// [`Disturbances::at`] written into `out` (the loops' slots: a returned value of this size
    /// is copied by memcpy on its way), in the same order: the ship's motion, the payload
    /// force, the rail frame.
    #[inline]
    pub fn write_at(
        &mut self,
        params: &CraneParams,
        i: usize,
        time: f64,
        out: &mut StageInputs,
    ) -> Result<(), Error> {
        let ship = self.ship.at(i, time)?;
        let payload_force = self.payload_force.at(i, time)?;
        out.ship = ship;
        out.rail = RailFrame::of_motion(params, &ship);
        out.payload_force = payload_force;
        Ok(())
    }

    /// The inputs at the midpoint and the end of step k (of `dt` from `t0`). The start is the
    /// end of step k - 1: the disturbances are evaluated twice per step, not four times.
    #[inline]
    pub fn step(
        &mut self,
        params: &CraneParams,
        t0: f64,
        dt: f64,
        k: usize,
    ) -> Result<(StageInputs, StageInputs), Error> {
        let (i, j) = (2 * k + 1, 2 * k + 2);
        Ok((
            self.at(params, i, half_step_time(t0, dt, i))?,
            self.at(params, j, half_step_time(t0, dt, j))?,
        ))
    }
}

/// What the dynamics need from the disturbances at one RK4 stage.
#[derive(Clone, Copy, Debug)]
pub struct StageInputs {
    /// The ship's motion (what a motion reference unit would measure).
    pub ship: ShipMotion,
    /// The ship frame as the crane's rail sees it.
    pub rail: RailFrame,
    /// Force on the payload, N, inertial frame.
    pub payload_force: Vector3<f64>,
}

impl StageInputs {
    /// The inputs of one stage from the ship's motion there and the force on the payload
    /// (N, inertial frame); the rail frame is computed from the ship's motion.
    #[inline]
    pub fn new(params: &CraneParams, ship: ShipMotion, payload_force: Vector3<f64>) -> StageInputs {
        StageInputs {
            ship,
            rail: RailFrame::of_motion(params, &ship),
            payload_force,
        }
    }

    /// Still water and no force on the payload: the frame of a ship at rest, which
    /// [`StageInputs::new`] builds for this motion (every number +0), built without the test.
    /// (Through `new`, whose general frame is inlined, the firmware loop's plant step cost 45
    /// instructions more: callgrind.)
    #[inline]
    pub fn still(params: &CraneParams) -> StageInputs {
        StageInputs {
            ship: ShipMotion::STILL,
            rail: RailFrame::at_rest(params),
            payload_force: Vector3::zeros(),
        }
    }
}

/// The inputs of an RK4 stage from its half-step offset (0, 1 or 2, see [`rk4_step`]).
#[inline]
pub(crate) fn stage<'a, T>(offset: usize, start: &'a T, mid: &'a T, end: &'a T) -> &'a T {
    match offset {
        0 => start,
        1 => mid,
        _ => end,
    }
}

/// One RK4 step of the plant under held forces `u`, given the inputs at the step's start,
/// midpoint and end; the new state is checked to be finite.
#[inline]
pub fn advance(
    params: &CraneParams,
    dt: f64,
    state: &State,
    u: &Vector3<f64>,
    stages: [&StageInputs; 3],
) -> Result<State, Error> {
    advance_from(params, dt, state, u, None, stages)
}

/// [`advance`] with, optionally, M and h at the step's start already assembled (by the
/// closed loop, which built them for the controller): RK4's first stage is evaluated at
/// exactly that state and ship sample, so it reuses them.
#[inline]
pub fn advance_from(
    params: &CraneParams,
    dt: f64,
    state: &State,
    u: &Vector3<f64>,
    first: Option<&EquationsOfMotion>,
    [start, mid, end]: [&StageInputs; 3],
) -> Result<State, Error> {
    // Written out rather than through advance_with: this is the ideal loop's hot path, and its
    // closure inlines only here.
    rk4_step(dt, state, |s, v| {
        let here = stage(s, start, mid, end);
        let qdd = match (s, first) {
            (0, Some(eom)) => eom.accelerations(u, &here.payload_force)?,
            _ => EquationsOfMotion::on_rail(params, v, &here.rail)?.accelerations(u, &here.payload_force)?,
        };
        Ok(State { q: v.qd, qd: qdd })
    })
    .and_then(|next| next.validate().map(|()| next))
}

/// Four runs' plant states, a run a lane.
#[derive(Clone, Copy, Debug)]
struct LaneState<L> {
    q: SVector<L, 5>,
    qd: SVector<L, 5>,
}

impl<L: Real> OdeState for LaneState<L> {
    /// `State`'s `q + h k` in every lane.
    #[inline(always)]
    fn add_scaled(&self, k: &Self, h: f64) -> Self {
        let h = L::splat(h);
        LaneState {
            q: self.q + k.q * h,
            qd: self.qd + k.qd * h,
        }
    }
}

/// Rows and columns exchanged (four runs' vectors to a vector of lanes, and back).
#[inline(always)]
fn transpose<const R: usize, const C: usize>(rows: [[f64; C]; R]) -> [[f64; R]; C] {
    let mut out = [[0.0; R]; C];
    for (r, row) in rows.iter().enumerate() {
        for (column, value) in out.iter_mut().zip(row) {
            if let Some(slot) = column.get_mut(r) {
                *slot = *value;
            }
        }
    }
    out
}

/// Four runs' stage inputs as lanes: the rail frame and the force on the payload.
#[inline(always)]
fn stage_lanes<L: Lanes>(runs: [&StageInputs; 4]) -> (RailFrame<L>, Vector3<L>) {
    (
        RailFrame::gather(runs.map(|s| &s.rail)),
        lanes_of(runs.map(|s| s.payload_force)),
    )
}

/// The plant's rate in lanes: [`advance_from`]'s stage (a type, not a closure, with its method
/// always inlined, so that a caller's vector extension compiles it).
struct LaneRate<L> {
    masses: (L, L),
    force: Vector3<L>,
    inputs: [(RailFrame<L>, Vector3<L>); 3],
}

impl<L: Lanes> Rate<LaneState<L>> for LaneRate<L> {
    #[inline(always)]
    fn rate(&mut self, s: usize, v: &LaneState<L>) -> Result<LaneState<L>, Error> {
        let [start, mid, end] = &self.inputs;
        let (rail, payload) = stage(s, start, mid, end);
        let eom = EquationsOfMotion::<L>::on_rail_lanes(self.masses, v.q.into(), v.qd.into(), rail)?;
        Ok(LaneState {
            q: v.qd,
            qd: eom.accelerations_lanes(&self.force, payload)?,
        })
    }
}

/// [`advance`] of four runs at once, each in a lane of `L`: run `i`'s plant (`params[i]`,
/// `states[i]`, forces `u[i]`, stage inputs `stages[i]`) through one RK4 step of `dt`, and each
/// result the same as `advance` gives for that run alone, to the bit (the lanes do its
/// operations in its order). A step where a lane fails one of `advance`'s checks (a singular
/// state, a non-finite result) is taken again by `advance`, run by run, so that each run gets
/// exactly its result or its error. Always inlined, so that a caller compiled for a vector
/// extension (`#[target_feature]`) compiles the lanes' arithmetic with it.
#[inline(always)]
pub fn advance_lanes<L: Lanes>(
    params: [&CraneParams; 4],
    dt: f64,
    states: [&State; 4],
    u: [&Vector3<f64>; 4],
    stages: [[&StageInputs; 3]; 4],
) -> [Result<State, Error>; 4] {
    let masses = (
        L::from_lanes(params.map(|p| p.trolley_mass())),
        L::from_lanes(params.map(|p| p.payload_mass())),
    );
    let start = LaneState {
        q: SVector::from(transpose(states.map(State::q_array)).map(L::from_lanes)),
        qd: SVector::from(transpose(states.map(State::qd_array)).map(L::from_lanes)),
    };
    let rate = LaneRate {
        masses,
        force: lanes_of(u.map(|u| *u)),
        inputs: [
            stage_lanes(stages.map(|[start, _, _]| start)),
            stage_lanes(stages.map(|[_, mid, _]| mid)),
            stage_lanes(stages.map(|[_, _, end]| end)),
        ],
    };
    let lanes = rk4_step_of(dt, &start, rate);
    let finite = |next: &LaneState<L>| next.q.iter().chain(next.qd.iter()).all(|v| v.all(f64::is_finite));
    match lanes {
        Ok(next) if finite(&next) => {
            let q = transpose(<[L; 5]>::from(next.q).map(L::to_lanes));
            let qd = transpose(<[L; 5]>::from(next.qd).map(L::to_lanes));
            let mut runs = [Err(Error::NonFiniteResult { name: "state" }); 4];
            for ((run, q), qd) in runs.iter_mut().zip(q).zip(qd) {
                *run = Ok(State::new(q, qd));
            }
            runs
        }
        // A lane failed a check: every run's step again on its own, for its result or error.
        _ => {
            let mut runs = [Err(Error::NonFiniteResult { name: "state" }); 4];
            for ((((run, p), y), u), stages) in runs.iter_mut().zip(params).zip(states).zip(u).zip(stages) {
                *run = advance(p, dt, y, u, stages);
            }
            runs
        }
    }
}

/// [`advance_from`] with friction on the actuated axes, evaluated at every stage's velocity
/// and added to the held drive forces, and the drives' reflected inertia added to M (`None`:
/// none, and then [`advance_from`]'s arithmetic). `first` must not be given with inertia.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn advance_with(
    params: &CraneParams,
    dt: f64,
    state: &State,
    u: &Vector3<f64>,
    first: Option<&EquationsOfMotion>,
    friction: Option<&Friction>,
    inertia: Option<&[f64; 3]>,
    [start, mid, end]: [&StageInputs; 3],
) -> Result<State, Error> {
    rk4_step(dt, state, |s, v| {
        let here = stage(s, start, mid, end);
        let force = match friction {
            None => *u,
            Some(f) => u + f.force(&v.qd.fixed_rows::<3>(0).into_owned()),
        };
        let qdd = match (s, first, inertia) {
            (0, Some(eom), _) => eom.accelerations(&force, &here.payload_force)?,
            (_, _, None) => EquationsOfMotion::on_rail(params, v, &here.rail)?
                .accelerations(&force, &here.payload_force)?,
            (_, _, Some(j)) => EquationsOfMotion::on_rail(params, v, &here.rail)?
                .with_drive_inertia(j)
                .accelerations(&force, &here.payload_force)?,
        };
        Ok(State { q: v.qd, qd: qdd })
    })
    .and_then(|next| next.validate().map(|()| next))
}
