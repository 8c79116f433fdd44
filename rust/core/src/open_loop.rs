//! The two open-loop integrations over sampled inputs.
//!
//! * [`integrate_forces`]: the actuator forces `u = [fx, fy, fl]` are given, one per step,
//!   held over the step; all five coordinates are integrated.
//! * [`integrate_prescribed_motion`]: the actuated axes `q_a = [x, y, l]` follow a reference
//!   exactly (position, velocity and acceleration at every RK4 stage) and only the sway
//!   angles are integrated with eq. (9): `qdd_u = M22^-1 (Q_u - h_u - M21 qdd_a)`. This is
//!   the paper's open-loop experiment (Fig. 3), where an ideal drive follows the reference.
//!   It also reports the actuator forces that following the reference takes.
//!
//! Both write into caller-provided buffers and allocate nothing. On divergence they return
//! [`Error::Diverged`] with the last good step; the buffers hold every state up to it.

use crate::error::Error;
use crate::integrate::{check_step, rk4_step};
use crate::kinematics::RailFrame;
use crate::model::EquationsOfMotion;
use crate::params::CraneParams;
use crate::ship::{ShipKinematics, ShipMotion};
use crate::signal::Signal;
use crate::state::{check_finite, ActuatedReference, State, Vector5};
use nalgebra::{Vector3, Vector4};

/// Sampled disturbances: ship motion and a force on the payload (inertial frame, N).
#[derive(Clone, Copy, Debug)]
pub struct Disturbances<'a> {
    /// Heave, roll, pitch with derivatives at every half step.
    pub ship: Signal<'a, ShipMotion>,
    /// Force on the payload at every half step.
    pub payload_force: Signal<'a, Vector3<f64>>,
}

impl Disturbances<'_> {
    /// Still water, no force on the payload.
    pub const NONE: Disturbances<'static> = Disturbances {
        ship: Signal::Constant(ShipMotion::STILL),
        payload_force: Signal::Constant(Vector3::new(0.0, 0.0, 0.0)),
    };

    /// Checks lengths for `steps` steps and that every sample is finite.
    pub fn check(&self, steps: usize) -> Result<(), Error> {
        self.ship.check("ship motion", steps)?;
        self.payload_force.check("payload force", steps)?;
        self.ship.validate_each(ShipMotion::validate)?;
        self.payload_force
            .validate_each(|f| check_finite("payload force", f.as_slice()))
    }

    /// The rail frame and payload force at half-step index `i`.
    pub fn at(&self, params: &CraneParams, i: usize) -> Result<StageInputs, Error> {
        let ship = self.ship.at("ship motion", i)?;
        Ok(StageInputs {
            ship,
            rail: RailFrame::new(params, &ShipKinematics::new(&ship)),
            payload_force: self.payload_force.at("payload force", i)?,
        })
    }

    /// The inputs at the midpoint and the end of step k. The start is the end of step k - 1:
    /// the ship's motion is evaluated twice per step, not four times.
    pub fn step(&self, params: &CraneParams, k: usize) -> Result<(StageInputs, StageInputs), Error> {
        Ok((self.at(params, 2 * k + 1)?, self.at(params, 2 * k + 2)?))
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

/// The inputs of an RK4 stage from its half-step offset (0, 1 or 2, see [`rk4_step`]).
#[inline]
pub(crate) fn stage<'a, T>(offset: usize, start: &'a T, mid: &'a T, end: &'a T) -> &'a T {
    match offset {
        0 => start,
        1 => mid,
        _ => end,
    }
}

fn expect_len(name: &'static str, found: usize, expected: usize) -> Result<(), Error> {
    if found == expected {
        Ok(())
    } else {
        Err(Error::LengthMismatch {
            name,
            expected,
            found,
        })
    }
}

/// Integrates `M qdd + h = [u, 0, 0] + J^T F` with RK4 from `initial` at `t0`, one held force
/// sample per step: N = `forces.len()` steps into `out` (N + 1 states, `out[0] = initial`).
pub fn integrate_forces(
    params: &CraneParams,
    dt: f64,
    t0: f64,
    initial: &State,
    forces: &[Vector3<f64>],
    disturbances: &Disturbances<'_>,
    out: &mut [State],
) -> Result<(), Error> {
    let dt = check_step(dt)?;
    let steps = forces.len();
    expect_len("output buffer", out.len(), steps + 1)?;
    disturbances.check(steps)?;
    forces.iter().try_for_each(|u| check_finite("u", u.as_slice()))?;
    // Check the initial state once so that a bad one is reported as bad input, not as a
    // divergence.
    initial.validate()?;
    let mut start = disturbances.at(params, 0)?;
    EquationsOfMotion::on_rail(params, initial, &start.rail)?;

    let mut y = *initial;
    for (k, (u, slot)) in forces.iter().zip(out.iter_mut()).enumerate() {
        *slot = y;
        let time = t0 + k as f64 * dt;
        let diverged = |e: Error| e.diverged_at(k, time, y.q_array(), y.qd_array());
        let (mid, end) = disturbances.step(params, k).map_err(diverged)?;
        y = advance(params, dt, &y, u, [&start, &mid, &end]).map_err(diverged)?;
        start = end;
    }
    if let Some(last) = out.last_mut() {
        *last = y;
    }
    Ok(())
}

/// One RK4 step of the plant under held forces `u`, given the inputs at the step's start,
/// midpoint and end; the new state is checked to be finite.
#[inline]
pub fn advance(
    params: &CraneParams,
    dt: f64,
    state: &State,
    u: &Vector3<f64>,
    [start, mid, end]: [&StageInputs; 3],
) -> Result<State, Error> {
    rk4_step(dt, state, |s, v| {
        let here = stage(s, start, mid, end);
        let qdd = EquationsOfMotion::on_rail(params, v, &here.rail)?.accelerations(u, &here.payload_force)?;
        Ok(State { q: v.qd, qd: qdd })
    })
    .and_then(|next| next.validate().map(|()| next))
}

/// Integrates the sway angles while `q_a = [x, y, l]` follows `reference` exactly.
///
/// `reference` and the disturbances are sampled at every half step of N steps, N =
/// `out.len() - 1`. `out[k]` receives the full state at t0 + k dt (q_a and qd_a from the
/// reference), `forces[k]` the actuator forces `u = [fx, fy, fl]` that the motion takes there.
#[allow(clippy::too_many_arguments)]
pub fn integrate_prescribed_motion(
    params: &CraneParams,
    dt: f64,
    t0: f64,
    initial_sway: [f64; 2],
    initial_sway_rate: [f64; 2],
    reference: &Signal<'_, ActuatedReference>,
    disturbances: &Disturbances<'_>,
    out: &mut [State],
    forces: &mut [Vector3<f64>],
) -> Result<(), Error> {
    let dt = check_step(dt)?;
    let steps = out.len().saturating_sub(1);
    expect_len("output buffer", out.len(), steps + 1)?;
    expect_len("force buffer", forces.len(), out.len())?;
    reference.check("reference", steps)?;
    reference.validate_each(ActuatedReference::validate)?;
    disturbances.check(steps)?;
    check_finite("initial sway", &initial_sway)?;
    check_finite("initial sway rate", &initial_sway_rate)?;

    // The full state and the dynamics at half-step index i for sway state v = [d, t, d', t'].
    let evaluate = |i: usize,
                    inputs: &StageInputs,
                    v: &Vector4<f64>|
     -> Result<(State, Vector4<f64>, Vector3<f64>), Error> {
        let r = reference.at("reference", i)?;
        let state = State {
            q: Vector5::new(r.position.x, r.position.y, r.position.z, v.x, v.y),
            qd: Vector5::new(r.velocity.x, r.velocity.y, r.velocity.z, v.z, v.w),
        };
        let eom = EquationsOfMotion::on_rail(params, &state, &inputs.rail)?;
        let (qdd_u, u) = eom.sway_response(&r.acceleration, &inputs.payload_force)?;
        Ok((state, Vector4::new(v.z, v.w, qdd_u.x, qdd_u.y), u))
    };

    let [d0, t0_sway] = initial_sway;
    let [dd0, td0] = initial_sway_rate;
    let mut y = Vector4::new(d0, t0_sway, dd0, td0);
    let mut start = disturbances.at(params, 0)?;
    // A bad initial state is bad input, not a divergence.
    let (mut state, _, mut u) = evaluate(0, &start, &y)?;
    for (k, (slot, f)) in out.iter_mut().zip(forces.iter_mut()).enumerate() {
        *slot = state;
        *f = u;
        if k == steps {
            break;
        }
        let last_good = state;
        let time = t0 + k as f64 * dt;
        let diverged = |e: Error| e.diverged_at(k, time, last_good.q_array(), last_good.qd_array());
        let (mid, end) = disturbances.step(params, k).map_err(diverged)?;
        y = rk4_step(dt, &y, |s, v| {
            Ok(evaluate(2 * k + s, stage(s, &start, &mid, &end), v)?.1)
        })
        .and_then(|next| check_finite("sway state", next.as_slice()).map(|_| next))
        .map_err(diverged)?;
        start = end;
        (state, _, u) = evaluate(2 * k + 2, &start, &y).map_err(diverged)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::energy;

    #[test]
    fn rejects_mismatched_lengths_and_bad_steps() {
        let p = CraneParams::PAPER;
        let s = State::at_rest([0.0, 0.0, 10.0, 0.0, 0.0]);
        let forces = [Vector3::zeros(); 4];
        let mut out = [s; 4];
        assert!(matches!(
            integrate_forces(&p, 0.01, 0.0, &s, &forces, &Disturbances::NONE, &mut out),
            Err(Error::LengthMismatch {
                name: "output buffer",
                expected: 5,
                found: 4
            })
        ));
        let mut out = [s; 5];
        assert!(matches!(
            integrate_forces(&p, -0.01, 0.0, &s, &forces, &Disturbances::NONE, &mut out),
            Err(Error::InvalidParameter { name: "dt", .. })
        ));
        let ship = [ShipMotion::STILL; 8];
        let d = Disturbances {
            ship: Signal::HalfSteps(&ship),
            ..Disturbances::NONE
        };
        assert!(matches!(
            integrate_forces(&p, 0.01, 0.0, &s, &forces, &d, &mut out),
            Err(Error::LengthMismatch {
                name: "ship motion",
                expected: 9,
                found: 8
            })
        ));
    }

    #[test]
    fn a_rope_paying_out_to_zero_length_diverges_with_time_and_state() {
        // Pull the rope in hard (fl far below -m_p g): l shrinks through 0.
        let p = CraneParams::PAPER;
        let s = State::at_rest([0.0, 0.0, 1.0, 0.0, 0.0]);
        let forces = [Vector3::new(0.0, 0.0, -10.0 * p.payload_mass() * p.gravity()); 200];
        let mut out = [s; 201];
        match integrate_forces(&p, 0.01, 0.0, &s, &forces, &Disturbances::NONE, &mut out) {
            Err(Error::Diverged {
                step, time, q, cause, ..
            }) => {
                assert!(step > 0 && step < 200);
                assert!((time - step as f64 * 0.01).abs() < 1e-12);
                assert_eq!(q, out[step].q_array());
                assert!(q[2] > 0.0);
                assert!(matches!(
                    cause,
                    crate::error::DivergenceCause::Singular {
                        name: "rope length l",
                        ..
                    }
                ));
            }
            other => panic!("expected divergence, got {other:?}"),
        }
    }

    #[test]
    fn free_pendulum_conserves_energy() {
        let p = CraneParams::PAPER;
        let s = State::new([0.0, 0.0, 10.0, 0.2, -0.1], [0.0, 0.0, 0.0, 0.0, 0.05]);
        let hold = Vector3::new(0.0, 0.0, -p.payload_mass() * p.gravity());
        let forces = [hold; 2000];
        let mut out = [s; 2001];
        integrate_forces(&p, 1e-3, 0.0, &s, &forces, &Disturbances::NONE, &mut out).unwrap();
        // Work of the constant hoist force: fl (l - l0).
        let e0 = energy(&p, &out[0], &ShipMotion::STILL).unwrap();
        let last = out[2000];
        let e1 = energy(&p, &last, &ShipMotion::STILL).unwrap() - hold.z * (last.q[2] - s.q[2]);
        assert!(((e1 - e0) / e0).abs() < 1e-9, "drift {}", (e1 - e0) / e0);
    }

    #[test]
    fn prescribed_motion_reports_holding_force() {
        let p = CraneParams::PAPER;
        let r = ActuatedReference {
            position: Vector3::new(0.0, 0.0, 10.0),
            ..Default::default()
        };
        let mut out = [State::at_rest([0.0; 5]); 11];
        let mut forces = [Vector3::zeros(); 11];
        integrate_prescribed_motion(
            &p,
            0.01,
            0.0,
            [0.0, 0.0],
            [0.0, 0.0],
            &Signal::Constant(r),
            &Disturbances::NONE,
            &mut out,
            &mut forces,
        )
        .unwrap();
        let expected = -p.payload_mass() * p.gravity();
        assert!(forces
            .iter()
            .all(|f| (f.z - expected).abs() < 1e-9 && f.x.abs() < 1e-9));
        assert!(out.iter().all(|s| s.q[3] == 0.0 && s.q[2] == 10.0));
    }
}
