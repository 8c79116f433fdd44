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
use crate::ship::{ShipKinematics, ShipMotion};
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
        self.write_with::<true>(params, i, time, out)
    }

    /// [`Disturbances::write_at`], the rail frame left as it was unless `FRAME` (for a caller
    /// that builds four runs' frames at once in lanes, [`frames_lanes`]).
    #[inline(always)]
    pub(crate) fn write_with<const FRAME: bool>(
        &mut self,
        params: &CraneParams,
        i: usize,
        time: f64,
        out: &mut StageInputs,
    ) -> Result<(), Error> {
        let ship = self.ship.at(i, time)?;
        let payload_force = self.payload_force.at(i, time)?;
        out.ship = ship;
        if FRAME {
            out.rail = RailFrame::of_motion(params, &ship);
        }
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

impl<L: Lanes> LaneState<L> {
    /// Every lane's q and qd finite (`State::validate`'s test).
    #[inline(always)]
    fn is_finite(&self) -> bool {
        let [a, b, c, d, e]: [L; 5] = self.q.into();
        let [f, g, h, i, j]: [L; 5] = self.qd.into();
        let q = a.all_finite() & b.all_finite() & c.all_finite() & d.all_finite() & e.all_finite();
        q & f.all_finite() & g.all_finite() & h.all_finite() & i.all_finite() & j.all_finite()
    }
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

/// Four runs' rail frames at their ship motions, built at once in lanes of `L`: each the frame
/// [`RailFrame::of_motion`] builds for that run alone, to the bit (the general frame of a ship
/// at rest is `RailFrame::at_rest`'s, to the bit).
#[inline(always)]
pub fn frames_lanes<L: Lanes>(params: [&CraneParams; 4], ships: [&ShipMotion; 4]) -> [RailFrame; 4] {
    let motion = transpose(ships.map(ShipMotion::to_array)).map(L::from_lanes);
    let kinematics = ShipKinematics::<L>::of_motion(motion);
    let gravity = L::from_lanes(params.map(CraneParams::gravity));
    let height = L::from_lanes(params.map(CraneParams::height));
    RailFrame::of_ship(gravity, height, &kinematics).scatter()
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

/// Four runs' plant steps of one `dt`: run `i`'s crane `params[i]`, state `states[i]`, held
/// forces `u[i]` and stage inputs `stages[i]` (start, midpoint, end).
#[derive(Clone, Copy, Debug)]
pub struct PlantSteps<'a> {
    /// The runs' cranes.
    pub params: [&'a CraneParams; 4],
    /// The step, s.
    pub dt: f64,
    /// The runs' states at the step's start.
    pub states: [&'a State; 4],
    /// The runs' held actuator forces, N.
    pub u: [&'a Vector3<f64>; 4],
    /// The runs' stage inputs.
    pub stages: [[&'a StageInputs; 3]; 4],
}

impl PlantSteps<'_> {
    /// Each run's [`advance`], one after another.
    pub fn each_alone(&self) -> [Result<State, Error>; 4] {
        let ([p0, p1, p2, p3], [y0, y1, y2, y3]) = (self.params, self.states);
        let ([u0, u1, u2, u3], [s0, s1, s2, s3]) = (self.u, self.stages);
        let dt = self.dt;
        [
            advance(p0, dt, y0, u0, s0),
            advance(p1, dt, y1, u1, s1),
            advance(p2, dt, y2, u2, s2),
            advance(p3, dt, y3, u3, s3),
        ]
    }
}

/// [`advance`] of four runs at once, each in a lane of `L`: each result the same as `advance`
/// gives for that run alone, to the bit (the lanes do its operations in its order). A step
/// where a lane fails one of `advance`'s checks (a singular state, a non-finite result) is
/// taken again by `advance`, run by run ([`PlantSteps::each_alone`]), so that each run gets
/// exactly its result or its error. Always inlined, so that a caller compiled for a vector
/// extension (`#[target_feature]`) compiles the lanes' arithmetic with it.
#[inline(always)]
pub fn advance_lanes<L: Lanes>(runs: &PlantSteps<'_>) -> [Result<State, Error>; 4] {
    let PlantSteps {
        params,
        dt,
        states,
        u,
        stages,
    } = *runs;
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
    match lanes {
        Ok(next) if next.is_finite() => {
            let [q0, q1, q2, q3] = transpose(<[L; 5]>::from(next.q).map(L::to_lanes));
            let [d0, d1, d2, d3] = transpose(<[L; 5]>::from(next.qd).map(L::to_lanes));
            [
                Ok(State::new(q0, d0)),
                Ok(State::new(q1, d1)),
                Ok(State::new(q2, d2)),
                Ok(State::new(q3, d3)),
            ]
        }
        // A lane failed a check: every run's step again on its own, for its result or error.
        _ => runs.each_alone(),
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
