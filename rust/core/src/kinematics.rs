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

use crate::lanes::Real;
use crate::params::CraneParams;
use crate::ship::{ShipKinematics, ShipMotion};
use crate::state::State;
use nalgebra::Vector3;

/// The rope direction n(delta, theta) and its derivatives, from the sines and cosines of
/// the sway angles:
///
/// ```text
/// n       = [-cos t sin d,  sin t, -cos t cos d]    (unit)
/// n_d     = [-cos t cos d,  0,      cos t sin d]    (|n_d| = cos t)
/// n_t     = [ sin t sin d,  cos t,  sin t cos d]    (unit)
/// n_dd    = [ cos t sin d,  0,      cos t cos d],  n_dt = [sin t cos d, 0, -sin t sin d],
/// n_tt    = -n
/// ```
///
/// n, n_d and n_t are mutually orthogonal. The products with them are written out so that
/// the zero components cost nothing (`x * 0.0` cannot be folded away in IEEE arithmetic).
#[derive(Clone, Copy, Debug)]
pub struct RopeGeometry<T = f64> {
    sin_delta: T,
    cos_delta: T,
    sin_theta: T,
    /// cos(theta); M22 = diag(m_p l^2 cos^2 theta, m_p l^2).
    pub cos_theta: T,
}

impl<T: Real> RopeGeometry<T> {
    /// The geometry at the sway angles `delta`, `theta`.
    #[inline(always)]
    pub fn new(delta: T, theta: T) -> Self {
        let (sin_delta, cos_delta) = delta.sincos();
        let (sin_theta, cos_theta) = theta.sincos();
        RopeGeometry {
            sin_delta,
            cos_delta,
            sin_theta,
            cos_theta,
        }
    }

    /// `(n . v, n_d . v, n_t . v)`: v's components along the rope and its two sway directions.
    #[inline(always)]
    pub fn project(&self, v: &Vector3<T>) -> (T, T, T) {
        let (sd, cd, st, ct) = (self.sin_delta, self.cos_delta, self.sin_theta, self.cos_theta);
        // n = -cos t (sin d, 0, cos d) + sin t e_y and n_t = sin t (sin d, 0, cos d) + cos t e_y
        // share the horizontal-plane product.
        let radial = sd * v.x + cd * v.z;
        (
            -ct * radial + st * v.y,
            ct * (sd * v.z - cd * v.x),
            st * radial + ct * v.y,
        )
    }

    /// The payload's acceleration relative to the trolley with qdd = 0:
    /// `2 l' dn/dt + l d2n/dt2|qdd=0`, where `dn/dt = n_d delta' + n_t theta'` and
    /// `d2n/dt2|qdd=0 = n_dd delta'^2 + 2 n_dt delta' theta' - n theta'^2`.
    #[inline(always)]
    pub fn relative_acceleration(&self, l: T, dl: T, ddelta: T, dtheta: T) -> Vector3<T> {
        let (sd, cd, st, ct) = (self.sin_delta, self.cos_delta, self.sin_theta, self.cos_theta);
        let rate = Vector3::new(
            -ct * cd * ddelta + st * sd * dtheta,
            ct * dtheta,
            ct * sd * ddelta + st * cd * dtheta,
        );
        let speed2 = ddelta * ddelta + dtheta * dtheta;
        let cross = T::splat(2.0) * ddelta * dtheta;
        let curvature = Vector3::new(
            ct * sd * speed2 + st * cd * cross,
            -st * dtheta * dtheta,
            ct * cd * speed2 - st * sd * cross,
        );
        rate * (T::splat(2.0) * dl) + curvature * l
    }
}

impl RopeGeometry {
    /// n: the unit vector from trolley to payload.
    #[inline]
    pub fn direction(&self) -> Vector3<f64> {
        let (sd, cd, st, ct) = (self.sin_delta, self.cos_delta, self.sin_theta, self.cos_theta);
        Vector3::new(-ct * sd, st, -ct * cd)
    }

    /// dn / d delta.
    #[inline]
    pub fn d_delta(&self) -> Vector3<f64> {
        let (sd, cd, ct) = (self.sin_delta, self.cos_delta, self.cos_theta);
        Vector3::new(-ct * cd, 0.0, ct * sd)
    }

    /// dn / d theta.
    #[inline]
    pub fn d_theta(&self) -> Vector3<f64> {
        let (sd, cd, st, ct) = (self.sin_delta, self.cos_delta, self.sin_theta, self.cos_theta);
        Vector3::new(st * sd, ct, st * cd)
    }

    /// dn/dt = n_d delta' + n_t theta'.
    #[inline]
    pub fn rate(&self, ddelta: f64, dtheta: f64) -> Vector3<f64> {
        self.d_delta() * ddelta + self.d_theta() * dtheta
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
pub struct RailFrame<T = f64> {
    /// c1 = R e_x: the gantry's direction of travel.
    pub gantry_axis: Vector3<T>,
    /// c2 = R e_y: the trolley's direction of travel.
    pub trolley_axis: Vector3<T>,
    /// The specific force a point at x = y = 0 on the rail needs against gravity, m/s^2.
    pub apparent_gravity: Vector3<T>,
    /// Its change per metre of x, 1/s^2.
    pub transport_x: Vector3<T>,
    /// Its change per metre of y, 1/s^2.
    pub transport_y: Vector3<T>,
    /// Coriolis acceleration per m/s of x', 1/s.
    pub coriolis_x: Vector3<T>,
    /// Coriolis acceleration per m/s of y', 1/s.
    pub coriolis_y: Vector3<T>,
}

impl<T: Real> RailFrame<T> {
    /// [`RailFrame::new`] for gravity `gravity` and a crane of height `height`.
    #[inline(always)]
    pub fn of_ship(gravity: T, height: T, ship: &ShipKinematics<T>) -> Self {
        let w = ship.angular_velocity;
        let a = ship.angular_acceleration;
        let c1: Vector3<T> = ship.rotation.column(0).into();
        let c2: Vector3<T> = ship.rotation.column(1).into();
        let c3: Vector3<T> = ship.rotation.column(2).into();
        // e_z * (g + z''): nalgebra's `Vector3::z() * s`, whose zeros take the sign of s.
        let (zero, one) = (T::splat(0.0), T::splat(1.0));
        RailFrame {
            gantry_axis: c1,
            trolley_axis: c2,
            apparent_gravity: Vector3::new(zero, zero, one) * (gravity + ship.heave_acceleration)
                + transport(&a, &w, c3 * height),
            transport_x: transport(&a, &w, c1),
            transport_y: transport(&a, &w, c2),
            coriolis_x: cross(&w, &c1) * T::splat(2.0),
            coriolis_y: cross(&w, &c2) * T::splat(2.0),
        }
    }

    /// `b_t + g e_z` for the trolley at (x, y) moving with (x', y').
    #[inline(always)]
    pub fn trolley_acceleration(&self, x: T, y: T, dx: T, dy: T) -> Vector3<T> {
        self.apparent_gravity
            + self.transport_x * x
            + self.transport_y * y
            + self.coriolis_x * dx
            + self.coriolis_y * dy
    }
}

impl<L: crate::lanes::Lanes> RailFrame<L> {
    /// Four runs' frames, one a lane.
    #[inline(always)]
    pub fn gather(frames: [&RailFrame; 4]) -> Self {
        RailFrame {
            gantry_axis: lanes_of(frames.map(|f| f.gantry_axis)),
            trolley_axis: lanes_of(frames.map(|f| f.trolley_axis)),
            apparent_gravity: lanes_of(frames.map(|f| f.apparent_gravity)),
            transport_x: lanes_of(frames.map(|f| f.transport_x)),
            transport_y: lanes_of(frames.map(|f| f.transport_y)),
            coriolis_x: lanes_of(frames.map(|f| f.coriolis_x)),
            coriolis_y: lanes_of(frames.map(|f| f.coriolis_y)),
        }
    }
}

impl<L: crate::lanes::Lanes> RailFrame<L> {
    /// The four runs' frames of [`RailFrame::gather`]ed lanes.
    #[inline(always)]
    pub fn scatter(&self) -> [RailFrame; 4] {
        let [g0, g1, g2, g3] = runs_of(&self.gantry_axis);
        let [t0, t1, t2, t3] = runs_of(&self.trolley_axis);
        let [a0, a1, a2, a3] = runs_of(&self.apparent_gravity);
        let [x0, x1, x2, x3] = runs_of(&self.transport_x);
        let [y0, y1, y2, y3] = runs_of(&self.transport_y);
        let [cx0, cx1, cx2, cx3] = runs_of(&self.coriolis_x);
        let [cy0, cy1, cy2, cy3] = runs_of(&self.coriolis_y);
        let frame = |gantry_axis,
                     trolley_axis,
                     apparent_gravity,
                     transport_x,
                     transport_y,
                     coriolis_x,
                     coriolis_y| {
            RailFrame {
                gantry_axis,
                trolley_axis,
                apparent_gravity,
                transport_x,
                transport_y,
                coriolis_x,
                coriolis_y,
            }
        };
        [
            frame(g0, t0, a0, x0, y0, cx0, cy0),
            frame(g1, t1, a1, x1, y1, cx1, cy1),
            frame(g2, t2, a2, x2, y2, cx2, cy2),
            frame(g3, t3, a3, x3, y3, cx3, cy3),
        ]
    }
}

/// A vector of lanes as four runs' 3-vectors.
#[inline(always)]
fn runs_of<L: crate::lanes::Lanes>(v: &Vector3<L>) -> [Vector3<f64>; 4] {
    let (x, y, z) = (v.x.to_lanes(), v.y.to_lanes(), v.z.to_lanes());
    let [x0, x1, x2, x3] = x;
    let [y0, y1, y2, y3] = y;
    let [z0, z1, z2, z3] = z;
    [
        Vector3::new(x0, y0, z0),
        Vector3::new(x1, y1, z1),
        Vector3::new(x2, y2, z2),
        Vector3::new(x3, y3, z3),
    ]
}

/// alpha x p + omega x (omega x p): a point p's acceleration in the turning frame.
#[inline(always)]
fn transport<T: Real>(alpha: &Vector3<T>, omega: &Vector3<T>, p: Vector3<T>) -> Vector3<T> {
    cross(alpha, &p) + cross(omega, &cross(omega, &p))
}

/// a x b in nalgebra's order of operations (so its bits), always inlined (nalgebra's `cross`
/// is only `#[inline]`, and called out of line it is compiled without the lanes' vector
/// extension).
#[inline(always)]
fn cross<T: Real>(a: &Vector3<T>, b: &Vector3<T>) -> Vector3<T> {
    Vector3::new(
        a.y * b.z - a.z * b.y,
        a.z * b.x - a.x * b.z,
        a.x * b.y - a.y * b.x,
    )
}

/// Four runs' 3-vectors as one vector of lanes. (A function, not a closure: a vector
/// extension's operations compile as such only where they are inlined into the function that
/// enables it, and a closure may be called out of line.)
#[inline(always)]
pub(crate) fn lanes_of<L: crate::lanes::Lanes>(runs: [Vector3<f64>; 4]) -> Vector3<L> {
    let [a, b, c, d] = runs;
    Vector3::new(
        L::from_lanes([a.x, b.x, c.x, d.x]),
        L::from_lanes([a.y, b.y, c.y, d.y]),
        L::from_lanes([a.z, b.z, c.z, d.z]),
    )
}

impl RailFrame {
    /// The rail frame of a crane of height `params.height()` on a ship moving as `ship`.
    /// Always inlined: called out of line, the frame was returned into a temporary and copied
    /// into the loop's inputs by `memcpy` (callgrind).
    #[inline(always)]
    pub fn new(params: &CraneParams, ship: &ShipKinematics) -> Self {
        RailFrame::of_ship(params.gravity(), params.height(), ship)
    }

    /// The rail frame of a ship at rest, built without the cross products: the same numbers as
    /// `RailFrame::new(params, &ShipKinematics::new(&ShipMotion::STILL))` to the bit, the signs
    /// of the zeros included (the rotation's `-sin(0)` entries are -0, and so are the products
    /// they enter; `tests` compare the bits), so a run in still water is the same run.
    #[inline]
    pub fn at_rest(params: &CraneParams) -> Self {
        RailFrame {
            gantry_axis: Vector3::new(1.0, 0.0, -0.0),
            trolley_axis: Vector3::new(0.0, 1.0, 0.0),
            apparent_gravity: Vector3::new(0.0, 0.0, params.gravity()),
            transport_x: Vector3::new(0.0, 0.0, 0.0),
            transport_y: Vector3::new(0.0, -0.0, 0.0),
            coriolis_x: Vector3::new(0.0, 0.0, 0.0),
            coriolis_y: Vector3::new(0.0, -0.0, 0.0),
        }
    }

    /// The rail frame of a ship-motion sample: [`RailFrame::at_rest`] when every number of
    /// the sample is +0 (still water: the frame is then the same at every stage, and building
    /// it cost 14 % of a still-water plant step), [`RailFrame::new`] otherwise.
    #[inline]
    pub fn of_motion(params: &CraneParams, ship: &ShipMotion) -> Self {
        if ship.is_at_rest() {
            RailFrame::at_rest(params)
        } else {
            RailFrame::new(params, &ShipKinematics::new(ship))
        }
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
        let n = rope.direction();
        let trolley_position = Vector3::z() * ship.heave + rho;
        let trolley_velocity = Vector3::z() * ship.heave_rate + ship.angular_velocity.cross(&rho) + r_dot;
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

    /// The frame at rest is the general frame of a ship at rest to the bit, zeros' signs
    /// included, for any crane; a -0 in the motion is not "at rest" (its frame's zeros differ).
    #[test]
    fn the_frame_at_rest_is_the_general_frame_bit_for_bit() {
        let bits = |r: &RailFrame| -> [u64; 21] {
            let mut out = [0; 21];
            let parts = [
                r.gantry_axis,
                r.trolley_axis,
                r.apparent_gravity,
                r.transport_x,
                r.transport_y,
                r.coriolis_x,
                r.coriolis_y,
            ];
            for (slot, v) in out.iter_mut().zip(parts.iter().flat_map(|p| p.iter())) {
                *slot = v.to_bits();
            }
            out
        };
        for (gravity, height) in [(9.81, 10.0), (1.62, 0.5), (9.81, 60.0), (24.8, 3.0)] {
            let p = CraneParams::new(6000.0, 20000.0, height, gravity).expect("valid");
            let general = RailFrame::new(&p, &ShipKinematics::new(&ShipMotion::STILL));
            assert_eq!(bits(&RailFrame::at_rest(&p)), bits(&general));
            assert_eq!(
                bits(&RailFrame::of_motion(&p, &ShipMotion::STILL)),
                bits(&general)
            );
        }
        let negative_zero = ShipMotion {
            roll: -0.0,
            ..ShipMotion::STILL
        };
        assert!(!negative_zero.is_at_rest());
        assert!(ShipMotion::STILL.is_at_rest());
    }

    #[test]
    fn rope_derivatives_match_finite_differences() {
        let (d, t, e) = (0.3, -0.2, 1e-6);
        let g = RopeGeometry::new(d, t);
        let at = |dd: f64, dt: f64| RopeGeometry::new(d + dd, t + dt);
        let fd_delta = (at(e, 0.0).direction() - at(-e, 0.0).direction()) / (2.0 * e);
        let fd_theta = (at(0.0, e).direction() - at(0.0, -e).direction()) / (2.0 * e);
        assert!((fd_delta - g.d_delta()).norm() < 1e-9);
        assert!((fd_theta - g.d_theta()).norm() < 1e-9);
        let v = Vector3::new(0.3, -1.2, 0.7);
        let (a, b, c) = g.project(&v);
        assert!((a - g.direction().dot(&v)).abs() < 1e-15);
        assert!((b - g.d_delta().dot(&v)).abs() < 1e-15);
        assert!((c - g.d_theta().dot(&v)).abs() < 1e-15);
    }

    #[test]
    fn relative_acceleration_is_the_second_derivative_of_l_n() {
        // Along delta(t) = d0 + d1 t, theta(t) = t0 + t1 t, l(t) = l0 + l1 t (no second
        // derivatives), d2/dt2 (l n) must equal relative_acceleration.
        let (d0, d1, t0, t1, l0, l1) = (0.2, 0.3, -0.1, 0.25, 8.0, -0.4);
        let p = |t: f64| RopeGeometry::new(d0 + d1 * t, t0 + t1 * t).direction() * (l0 + l1 * t);
        let e = 1e-4;
        let fd = (p(e) - p(0.0) * 2.0 + p(-e)) / (e * e);
        let exact = RopeGeometry::new(d0, t0).relative_acceleration(l0, l1, d1, t1);
        assert!((fd - exact).norm() < 1e-6, "{fd} vs {exact}");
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
