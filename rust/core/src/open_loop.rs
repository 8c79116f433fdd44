//! The two open-loop integrations.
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

pub use crate::disturbance::{advance, Disturbances, StageInputs};

use crate::control::ControlOutput;
use crate::disturbance::{half_step_time, stage};
use crate::error::Error;
use crate::integrate::{check_step, rk4_step};
use crate::model::EquationsOfMotion;
use crate::params::CraneParams;
use crate::record::{Recorder, RunStatus, Sample};
use crate::signal::ReferenceSource;
use crate::state::{check_finite, expect_len, State, Vector5};
use nalgebra::{Vector3, Vector4};

/// Integrates `M qdd + h = [u, 0, 0] + J^T F` with RK4 from `initial` at `t0`, one held force
/// sample per step: N = `forces.len()` steps into `out` (N + 1 states, `out[0] = initial`).
pub fn integrate_forces(
    params: &CraneParams,
    dt: f64,
    t0: f64,
    initial: &State,
    forces: &[Vector3<f64>],
    disturbances: &mut Disturbances<'_>,
    out: &mut [State],
) -> Result<(), Error> {
    expect_len("output buffer", out.len(), forces.len() + 1)?;
    let mut states = States(out);
    integrate_forces_into(params, dt, t0, initial, forces, disturbances, &mut states)?.into_result()
}

/// Records states only.
struct States<'a>(&'a mut [State]);

impl Recorder for States<'_> {
    fn record(&mut self, step: usize, _time: f64, sample: &Sample) -> bool {
        match self.0.get_mut(step) {
            Some(s) => {
                *s = sample.state;
                true
            }
            None => false,
        }
    }
}

/// [`integrate_forces`] handing every step's state (and the force held over the step that
/// follows it, as `control.force`; the last sample repeats the last force) to `recorder`.
pub fn integrate_forces_into<R: Recorder + ?Sized>(
    params: &CraneParams,
    dt: f64,
    t0: f64,
    initial: &State,
    forces: &[Vector3<f64>],
    disturbances: &mut Disturbances<'_>,
    recorder: &mut R,
) -> Result<RunStatus, Error> {
    let dt = check_step(dt)?;
    check_finite("t0", &[t0])?;
    let steps = forces.len();
    disturbances.check(steps, t0, dt)?;
    forces.iter().try_for_each(|u| check_finite("u", u.as_slice()))?;
    // Check the initial state once so that a bad one is reported as bad input, not as a
    // divergence.
    initial.validate()?;
    let mut start = disturbances.at(params, 0, t0)?;
    EquationsOfMotion::on_rail(params, initial, &start.rail)?;

    let mut y = *initial;
    let result = (|| {
        for k in 0..=steps {
            let time = t0 + k as f64 * dt;
            let held = forces
                .get(k)
                .or(forces.last())
                .copied()
                .unwrap_or_else(Vector3::zeros);
            let sample = Sample::ideal(
                y,
                ControlOutput {
                    force: held,
                    ..ControlOutput::default()
                },
            );
            if !recorder.record_on(k, time, &sample, &start.ship) {
                return Ok(RunStatus::Stopped { step: k, time });
            }
            let Some(u) = forces.get(k) else { break };
            let last = y;
            let diverged = |e: Error| e.diverged_at(k, time, last.q_array(), last.qd_array());
            let (mid, end) = disturbances.step(params, t0, dt, k).map_err(diverged)?;
            y = advance(params, dt, &y, u, [&start, &mid, &end]).map_err(diverged)?;
            start = end;
        }
        Ok(RunStatus::Completed)
    })();
    RunStatus::from_result(result)
}

/// Integrates the sway angles while `q_a = [x, y, l]` follows `reference` exactly.
///
/// `reference` and the disturbances are read at every half step of N steps, N =
/// `out.len() - 1`. `out[k]` receives the full state at t0 + k dt (q_a and qd_a from the
/// reference), `forces[k]` the actuator forces `u = [fx, fy, fl]` that the motion takes there.
#[allow(clippy::too_many_arguments)]
pub fn integrate_prescribed_motion(
    params: &CraneParams,
    dt: f64,
    t0: f64,
    initial_sway: [f64; 2],
    initial_sway_rate: [f64; 2],
    reference: &ReferenceSource<'_>,
    disturbances: &mut Disturbances<'_>,
    out: &mut [State],
    forces: &mut [Vector3<f64>],
) -> Result<(), Error> {
    let steps = crate::record::steps_for(out.len())?;
    expect_len("force buffer", forces.len(), out.len())?;
    let mut both = StatesAndForces { out, forces };
    integrate_prescribed_motion_into(
        params,
        dt,
        t0,
        steps,
        initial_sway,
        initial_sway_rate,
        reference,
        disturbances,
        &mut both,
    )?
    .into_result()
}

/// The two output slices of [`integrate_prescribed_motion`] as one recorder.
struct StatesAndForces<'a> {
    out: &'a mut [State],
    forces: &'a mut [Vector3<f64>],
}

impl Recorder for StatesAndForces<'_> {
    fn record(&mut self, step: usize, _time: f64, sample: &Sample) -> bool {
        match (self.out.get_mut(step), self.forces.get_mut(step)) {
            (Some(s), Some(f)) => {
                *s = sample.state;
                *f = sample.control.force;
                true
            }
            _ => false,
        }
    }
}

/// [`integrate_prescribed_motion`] for `steps` steps, handing every step's full state and the
/// drive forces it takes (as `control.force`; sliding variable and gain zero) to `recorder`.
#[allow(clippy::too_many_arguments)]
pub fn integrate_prescribed_motion_into<R: Recorder + ?Sized>(
    params: &CraneParams,
    dt: f64,
    t0: f64,
    steps: usize,
    initial_sway: [f64; 2],
    initial_sway_rate: [f64; 2],
    reference: &ReferenceSource<'_>,
    disturbances: &mut Disturbances<'_>,
    recorder: &mut R,
) -> Result<RunStatus, Error> {
    let dt = check_step(dt)?;
    check_finite("t0", &[t0])?;
    reference.check(steps)?;
    disturbances.check(steps, t0, dt)?;
    check_finite("initial sway", &initial_sway)?;
    check_finite("initial sway rate", &initial_sway_rate)?;

    // The full state and the dynamics at half-step index i for sway state v = [d, t, d', t'].
    let evaluate = |i: usize,
                    inputs: &StageInputs,
                    v: &Vector4<f64>|
     -> Result<(State, Vector4<f64>, Vector3<f64>), Error> {
        let r = reference.at(i, half_step_time(t0, dt, i))?;
        r.validate()?;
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
    let mut start = disturbances.at(params, 0, t0)?;
    // A bad initial state is bad input, not a divergence.
    let (mut state, _, mut u) = evaluate(0, &start, &y)?;
    let result = (|| {
        for k in 0..=steps {
            let time = t0 + k as f64 * dt;
            let sample = Sample::ideal(
                state,
                ControlOutput {
                    force: u,
                    ..ControlOutput::default()
                },
            );
            if !recorder.record_on(k, time, &sample, &start.ship) {
                return Ok(RunStatus::Stopped { step: k, time });
            }
            if k == steps {
                break;
            }
            let last_good = state;
            let diverged = |e: Error| e.diverged_at(k, time, last_good.q_array(), last_good.qd_array());
            let (mid, end) = disturbances.step(params, t0, dt, k).map_err(diverged)?;
            y = rk4_step(dt, &y, |s, v| {
                Ok(evaluate(2 * k + s, stage(s, &start, &mid, &end), v)?.1)
            })
            .and_then(|next| check_finite("sway state", next.as_slice()).map(|_| next))
            .map_err(diverged)?;
            start = end;
            (state, _, u) = evaluate(2 * k + 2, &start, &y).map_err(diverged)?;
        }
        Ok(RunStatus::Completed)
    })();
    RunStatus::from_result(result)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::energy;
    use crate::ship::ShipMotion;
    use crate::signal::{ShipSource, Signal};
    use crate::state::ActuatedReference;

    #[test]
    fn rejects_mismatched_lengths_and_bad_steps() {
        let p = CraneParams::PAPER;
        let s = State::at_rest([0.0, 0.0, 10.0, 0.0, 0.0]);
        let forces = [Vector3::zeros(); 4];
        let mut out = [s; 4];
        assert!(matches!(
            integrate_forces(&p, 0.01, 0.0, &s, &forces, &mut Disturbances::none(), &mut out),
            Err(Error::LengthMismatch {
                name: "output buffer",
                expected: 5,
                found: 4
            })
        ));
        let mut out = [s; 5];
        assert!(matches!(
            integrate_forces(&p, -0.01, 0.0, &s, &forces, &mut Disturbances::none(), &mut out),
            Err(Error::InvalidParameter { name: "dt", .. })
        ));
        let ship = [ShipMotion::STILL; 8];
        let mut d = Disturbances {
            ship: ShipSource::Sampled(Signal::HalfSteps(&ship)),
            payload_force: crate::signal::PayloadForce::none(),
        };
        assert!(matches!(
            integrate_forces(&p, 0.01, 0.0, &s, &forces, &mut d, &mut out),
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
        match integrate_forces(&p, 0.01, 0.0, &s, &forces, &mut Disturbances::none(), &mut out) {
            Err(Error::Diverged(crate::error::Divergence {
                step, time, q, cause, ..
            })) => {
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
        integrate_forces(&p, 1e-3, 0.0, &s, &forces, &mut Disturbances::none(), &mut out).unwrap();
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
            &ReferenceSource::Sampled(Signal::Constant(r)),
            &mut Disturbances::none(),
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
