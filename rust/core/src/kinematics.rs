//! Positions, velocities, Jacobians and velocity-product accelerations of the two masses.
//!
//! Trolley (eq. 1) and payload (eq. 2) in the inertial frame:
//!
//! ```text
//! p_t = z e_z + R r,          r = [x, y, h]  (the trolley in the ship frame)
//! p_l = p_t + l n(delta, theta),  n = [-cos(theta) sin(delta), sin(theta), -cos(theta) cos(delta)]
//! ```
//!
//! n is the unit vector from the trolley to the payload. At delta = theta = 0 the load hangs
//! straight down (-e_z); a positive delta swings it towards -x_0, a positive theta towards
//! +y_0 (both angles are measured in the inertial frame, as in the paper).
//!
//! Differentiating with the ship's angular velocity omega and acceleration alpha:
//!
//! ```text
//! v_t = z' e_z + omega x (R r) + R r'
//! a_t = z'' e_z + alpha x (R r) + omega x (omega x R r) + 2 omega x (R r') + R r''
//! v_l = v_t + l' n + l n'
//! a_l = a_t + l'' n + 2 l' n' + l n'',   n'' = n_d delta'' + n_t theta'' + n_dd delta'^2
//!                                            + 2 n_dt delta' theta' + n_tt theta'^2
//! ```
//!
//! The accelerations are linear in qdd: `a_i = J_i qdd + b_i`. J_i are the Jacobians
//! `d p_i / d q` and b_i the "bias" accelerations (everything with qdd = 0). Lagrange's
//! equations for point masses with rheonomic constraints are exactly
//! `sum_i m_i J_i^T (a_i + g e_z) = Q`, which is how [`crate::model`] assembles M and h.
//!
//! The trolley's bias acceleration plus gravity is affine in x, y, x', y' once the ship's
//! motion is fixed, so [`RailFrame`] evaluates its coefficients once per ship-motion sample
//! (RK4 shares a sample between stages) and the per-stage work is a few multiply-adds.

use crate::math::sin_cos;
use crate::params::CraneParams;
use crate::ship::ShipKinematics;
use crate::state::State;
use nalgebra::Vector3;

/// The rope direction n(delta, theta) and its derivatives (`n_tt = -n` is not stored).
#[derive(Clone, Copy, Debug)]
pub struct RopeGeometry {
    /// n: unit vector from trolley to payload.
    pub direction: Vector3<f64>,
    /// dn / d delta, of length cos(theta).
    pub d_delta: Vector3<f64>,
    /// dn / d theta, a unit vector.
    pub d_theta: Vector3<f64>,
    /// d2n / d delta2.
    pub d_delta_delta: Vector3<f64>,
    /// d2n / d delta d theta.
    pub d_delta_theta: Vector3<f64>,
    /// cos(theta); M22 = diag(m_p l^2 cos^2 theta, m_p l^2).
    pub cos_theta: f64,
}

impl RopeGeometry {
    /// n and its derivatives at the sway angles `delta`, `theta`.
    #[inline]
    pub fn new(delta: f64, theta: f64) -> Self {
        let (sd, cd) = sin_cos(delta);
        let (st, ct) = sin_cos(theta);
        RopeGeometry {
            direction: Vector3::new(-ct * sd, st, -ct * cd),
            d_delta: Vector3::new(-ct * cd, 0.0, ct * sd),
            d_theta: Vector3::new(st * sd, ct, st * cd),
            d_delta_delta: Vector3::new(ct * sd, 0.0, ct * cd),
            d_delta_theta: Vector3::new(st * cd, 0.0, -st * sd),
            cos_theta: ct,
        }
    }

    /// dn/dt = n_d delta' + n_t theta'.
    #[inline]
    pub fn rate(&self, ddelta: f64, dtheta: f64) -> Vector3<f64> {
        self.d_delta * ddelta + self.d_theta * dtheta
    }

    /// d2n/dt2 with the angular accelerations set to zero:
    /// `n_dd delta'^2 + 2 n_dt delta' theta' - n theta'^2`.
    #[inline]
    pub fn bias_acceleration(&self, ddelta: f64, dtheta: f64) -> Vector3<f64> {
        self.d_delta_delta * (ddelta * ddelta) + self.d_delta_theta * (2.0 * ddelta * dtheta)
            - self.direction * (dtheta * dtheta)
    }
}

/// The ship frame as the trolley rail sees it at one ship-motion sample: the drive axes and
/// the acceleration of a point of the rail plus gravity, as an affine function of the
/// trolley's position and velocity on the rail.
///
/// ```text
/// b_t + g e_z = apparent_gravity + x transport_x + y transport_y + x' coriolis_x + y' coriolis_y
/// apparent_gravity = (g + z'') e_z + alpha x (h c3) + omega x (omega x (h c3))
/// transport_i      = alpha x c_i + omega x (omega x c_i)       (c_i = R e_i)
/// coriolis_i       = 2 omega x c_i
/// ```
#[derive(Clone, Copy, Debug)]
pub struct RailFrame {
    /// c1 = R e_x: the gantry's direction of travel.
    pub gantry_axis: Vector3<f64>,
    /// c2 = R e_y: the trolley's direction of travel.
    pub trolley_axis: Vector3<f64>,
    /// The specific force a point at x = y = 0 on the rail needs against gravity, m/s^2.
    pub apparent_gravity: Vector3<f64>,
    /// Its change per metre of x, 1/s^2.
    pub transport_x: Vector3<f64>,
    /// Its change per metre of y, 1/s^2.
    pub transport_y: Vector3<f64>,
    /// Coriolis acceleration per m/s of x', 1/s.
    pub coriolis_x: Vector3<f64>,
    /// Coriolis acceleration per m/s of y', 1/s.
    pub coriolis_y: Vector3<f64>,
}

impl RailFrame {
    /// The rail frame of a crane of height `params.height()` on a ship moving as `ship`.
    pub fn new(params: &CraneParams, ship: &ShipKinematics) -> Self {
        let w = ship.angular_velocity;
        let a = ship.angular_acceleration;
        let transport = |p: Vector3<f64>| a.cross(&p) + w.cross(&w.cross(&p));
        let c1: Vector3<f64> = ship.rotation.column(0).into();
        let c2: Vector3<f64> = ship.rotation.column(1).into();
        let c3: Vector3<f64> = ship.rotation.column(2).into();
        RailFrame {
            gantry_axis: c1,
            trolley_axis: c2,
            apparent_gravity: Vector3::z() * (params.gravity() + ship.heave_acceleration)
                + transport(c3 * params.height()),
            transport_x: transport(c1),
            transport_y: transport(c2),
            coriolis_x: w.cross(&c1) * 2.0,
            coriolis_y: w.cross(&c2) * 2.0,
        }
    }

    /// `b_t + g e_z` for the trolley at (x, y) moving with (x', y').
    #[inline]
    pub fn trolley_acceleration(&self, x: f64, y: f64, dx: f64, dy: f64) -> Vector3<f64> {
        self.apparent_gravity
            + self.transport_x * x
            + self.transport_y * y
            + self.coriolis_x * dx
            + self.coriolis_y * dy
    }
}

/// Positions and velocities of trolley and payload (for energies and outputs; the equations
/// of motion use [`RailFrame`] and [`RopeGeometry`] directly).
#[derive(Clone, Copy, Debug)]
pub struct Kinematics {
    /// p_t, m.
    pub trolley_position: Vector3<f64>,
    /// v_t, m/s.
    pub trolley_velocity: Vector3<f64>,
    /// p_l, m.
    pub payload_position: Vector3<f64>,
    /// v_l, m/s.
    pub payload_velocity: Vector3<f64>,
    /// cos(theta), for the singularity check.
    pub cos_theta: f64,
}

impl Kinematics {
    /// Evaluates p_t, v_t, p_l, v_l at `state` on a ship moving as `ship`.
    pub fn new(params: &CraneParams, state: &State, ship: &ShipKinematics) -> Self {
        let [x, y, l, delta, theta] = state.q_array();
        let [dx, dy, dl, ddelta, dtheta] = state.qd_array();
        let rot = &ship.rotation;
        let rho = rot * Vector3::new(x, y, params.height());
        let r_dot = rot * Vector3::new(dx, dy, 0.0);
        let rope = RopeGeometry::new(delta, theta);
        let n = rope.direction;
        let trolley_position = Vector3::z() * ship.heave + rho;
        let trolley_velocity =
            Vector3::z() * ship.heave_rate + ship.angular_velocity.cross(&rho) + r_dot;
        Kinematics {
            trolley_position,
            trolley_velocity,
            payload_position: trolley_position + n * l,
            payload_velocity: trolley_velocity + n * dl + rope.rate(ddelta, dtheta) * l,
            cos_theta: rope.cos_theta,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ship::ShipMotion;

    #[test]
    fn rope_derivatives_match_finite_differences() {
        let (d, t, e) = (0.3, -0.2, 1e-6);
        let g = RopeGeometry::new(d, t);
        let dn = |dd: f64, dt: f64| RopeGeometry::new(d + dd, t + dt).direction;
        assert!(((dn(e, 0.0) - dn(-e, 0.0)) / (2.0 * e) - g.d_delta).norm() < 1e-9);
        assert!(((dn(0.0, e) - dn(0.0, -e)) / (2.0 * e) - g.d_theta).norm() < 1e-9);
        let nd = |dd: f64, dt: f64| RopeGeometry::new(d + dd, t + dt).d_delta;
        assert!(((nd(e, 0.0) - nd(-e, 0.0)) / (2.0 * e) - g.d_delta_delta).norm() < 1e-9);
        assert!(((nd(0.0, e) - nd(0.0, -e)) / (2.0 * e) - g.d_delta_theta).norm() < 1e-9);
        let nt = |dt: f64| RopeGeometry::new(d, t + dt).d_theta;
        assert!(((nt(e) - nt(-e)) / (2.0 * e) + g.direction).norm() < 1e-9);
    }

    #[test]
    fn rail_frame_acceleration_matches_the_rigid_body_formula() {
        let ship = ShipKinematics::new(&ShipMotion::from_array([
            0.4, -0.2, 0.3, 0.05, -0.03, 0.02, -0.04, 0.025, -0.015,
        ]));
        let p = CraneParams::PAPER;
        let rail = RailFrame::new(&p, &ship);
        let (x, y, dx, dy) = (1.5, -2.0, 0.3, -0.4);
        let rho = ship.rotation * Vector3::new(x, y, p.height());
        let r_dot = ship.rotation * Vector3::new(dx, dy, 0.0);
        let (w, a) = (ship.angular_velocity, ship.angular_acceleration);
        let expected = Vector3::z() * (p.gravity() + ship.heave_acceleration)
            + a.cross(&rho)
            + w.cross(&w.cross(&rho))
            + w.cross(&r_dot) * 2.0;
        assert!((rail.trolley_acceleration(x, y, dx, dy) - expected).norm() < 1e-14);
    }
}
