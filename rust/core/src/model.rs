//! The equations of motion `M(q, t) qdd + h(q, qd, t) = [fx, fy, fl, 0, 0] + J_l^T F`.
//!
//! With the Jacobians and bias accelerations of [`crate::kinematics`]:
//!
//! ```text
//! M = m_t J_t^T J_t + m_p J_l^T J_l
//! h = m_t J_t^T (b_t + g e_z) + m_p J_l^T (b_l + g e_z)
//! J_t = [c1, c2, 0, 0, 0],   J_l = [c1, c2, n, l n_delta, l n_theta]
//! ```
//!
//! c1, c2 (the drive axes) are orthonormal, so the trolley contributes m_t to M11 and M22
//! only; n, n_delta, n_theta are mutually orthogonal, which gives the paper's sparsity:
//! M12 = M34 = M35 = M45 = 0 and the diagonal sway block M22 = diag(m_p l^2 cos^2 theta,
//! m_p l^2). `tools/derive_model.py` derives the same M and h from the Lagrangian of eqs.
//! (4)-(5) symbolically, and `tests/test_derivation.py` checks the two agree.
//!
//! Partition q = [q_a; q_u] with q_a = [x, y, l] and q_u = [delta, theta]:
//!
//! ```text
//! [A   B] [qdd_a]   [h_a]   [u + Q_a]
//! [B^T D] [qdd_u] + [h_u] = [    Q_u]
//! ```
//!
//! D is diagonal, so the solve eliminates qdd_u with the Schur complement
//! `Mbar = A - B D^-1 B^T` (eq. 10 of the paper) and solves the 3x3 system by its adjugate
//! (Cramer's rule, one division: see `solve_spd3`); no general inverse is formed.

use crate::error::Error;
use crate::kinematics::{Kinematics, RailFrame, RopeGeometry};
use crate::lanes::{Lanes, Real};
use crate::params::CraneParams;
use crate::ship::{ShipKinematics, ShipMotion};
use crate::state::{check_finite, State, Vector5};
use nalgebra::{Matrix2, Matrix3, SMatrix, SVector, Vector2, Vector3};

/// A 5x5 matrix over the generalized coordinates.
pub type Matrix5 = SMatrix<f64, 5, 5>;

/// cos(theta) below this is treated as |theta| at pi/2 or beyond, where M22 loses rank.
pub const MIN_COS_THETA: f64 = 1e-6;

/// The shortest rope the model accepts, m. At l = 0 it is singular (M44 = m_p l^2 cos^2
/// theta and M55 = m_p l^2 vanish); well before, l^2 underflows (at l = 1e-300, M55 is 0 in
/// double precision): a micrometre keeps M positive definite with 60 orders of magnitude to
/// spare and is no limit for a crane.
pub const MIN_ROPE_LENGTH: f64 = 1e-6;

/// The quantities of eq. (10): `Mbar(q) qdd_a + hbar(q, qd, t) = u` once the sway
/// accelerations are eliminated with eq. (9) (external payload forces excluded: a controller
/// does not know them).
///
/// `hbar = h_a - B D^-1 h_u` is the paper's `Cbar_1 qd_a + Cbar_2 qd_u + Gbar` in one vector
/// (the split into C and G is not unique; their sum is).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActuatedDynamics {
    /// Mbar = M11 - M12 M22^-1 M21, kg (symmetric positive definite).
    pub mbar: Matrix3<f64>,
    /// hbar = Cbar_1 qd_a + Cbar_2 qd_u + Gbar, N.
    pub hbar: Vector3<f64>,
}

/// M, h and the payload Jacobian at one state, ready to be solved.
///
/// M is kept as its independent non-zero entries (the sparsity of the derivation, see the
/// module docs); [`EquationsOfMotion::mass`] assembles the full matrix.
///
/// Generic over [`Real`]: `f64` for one run (the default), lanes for several
/// (`disturbance::advance_lanes`).
#[derive(Clone, Copy, Debug)]
pub struct EquationsOfMotion<T = f64> {
    /// m11 = m22 = m_t + m_p (plus a drive's reflected inertia, see
    /// [`EquationsOfMotion::with_drive_inertia`]).
    m11: T,
    m22: T,
    m13: T,
    m23: T,
    /// m33 = m_p.
    m33: T,
    m14: T,
    m15: T,
    m24: T,
    m25: T,
    /// m44 = m_p l^2 cos^2 theta.
    m44: T,
    /// m55 = m_p l^2.
    m55: T,
    /// h(q, qd, t) = C qd + G.
    bias: SVector<T, 5>,
    /// What the payload Jacobian J_l = [c1, c2, n, l n_d, l n_t] is made of.
    gantry_axis: Vector3<T>,
    trolley_axis: Vector3<T>,
    rope: RopeGeometry<T>,
    rope_length: T,
}

/// Solves `m x = b` for a symmetric positive definite 3x3 `m` (here Mbar).
///
/// With `m = [[a, b, c], [b, d, e], [c, e, f]]`, `x = adj(m) b / det(m)`: the six distinct
/// cofactors, one determinant and a single division. A factorization (Cholesky, `L D L^T`)
/// chains three divisions, and at this size their latency, not the arithmetic, sets the cost
/// of a step. Mbar is well conditioned (at rest it is diag(m_t, m_t, m_p) up to the
/// l-coupling), so the adjugate loses nothing measurable (the tests compare with an LU
/// solve). Positive definiteness is checked by Sylvester's criterion: `a > 0`,
/// `a d - b^2 > 0`, `det > 0`, by [`Checks::positive`].
#[inline(always)]
fn solve_spd3<T: Real, C: Checks<T>>(m: &Matrix3<T>, rhs: &Vector3<T>) -> Result<Vector3<T>, Error> {
    let [[a, b, c], [_, d, e], [_, _, f]] = m.data.0;
    let (c11, c12, c13) = (d * f - e * e, c * e - b * f, b * e - c * d);
    let (c22, c23, c33) = (a * f - c * c, b * c - a * e, a * d - b * b);
    let det = a * c11 + b * c12 + c * c13;
    C::positive(a, c33, det)?;
    let inv_det = T::splat(1.0) / det;
    let (r1, r2, r3) = (rhs.x, rhs.y, rhs.z);
    Ok(Vector3::new(
        (c11 * r1 + c12 * r2 + c13 * r3) * inv_det,
        (c12 * r1 + c22 * r2 + c23 * r3) * inv_det,
        (c13 * r1 + c23 * r2 + c33 * r3) * inv_det,
    ))
}

/// The model's checks at the points where it makes them, for one run (`f64`: the named errors
/// of [`EquationsOfMotion::on_rail`] and [`EquationsOfMotion::solve`]) or for runs in lanes
/// (every lane by the same tests). Associated functions, not closures, so that they inline
/// wherever the arithmetic does (a vector extension's operations compile as such only there).
pub(crate) trait Checks<T> {
    /// Rejects a singular configuration: l, theta and cos(theta).
    fn configuration(l: T, theta: T, cos_theta: T) -> Result<(), Error>;
    /// Sylvester's criterion on Mbar's leading minors `a`, `a d - b^2` and `det`.
    fn positive(a: T, c33: T, det: T) -> Result<(), Error>;
    /// Rejects a non-finite qdd.
    fn finite(qdd: &SVector<T, 5>) -> Result<(), Error>;
}

/// One run's checks.
pub(crate) struct RunChecks;

impl Checks<f64> for RunChecks {
    #[inline(always)]
    fn configuration(l: f64, theta: f64, cos_theta: f64) -> Result<(), Error> {
        check_configuration(l, theta, cos_theta)
    }

    #[inline(always)]
    fn positive(a: f64, c33: f64, det: f64) -> Result<(), Error> {
        sylvester(a, c33, det)
    }

    #[inline(always)]
    fn finite(qdd: &Vector5) -> Result<(), Error> {
        check_finite("qdd", qdd.as_slice()).map_err(|_| Error::NonFiniteResult { name: "qdd" })
    }
}

/// Four runs' checks, every lane by one run's test (the caller takes a step where a lane fails
/// again run by run).
pub(crate) struct LaneChecks;

impl<L: Lanes> Checks<L> for LaneChecks {
    /// `check_configuration`'s acceptance: l >= MIN_ROPE_LENGTH and cos(theta) >= MIN_COS_THETA
    /// (both false for NaN, which it rejects).
    #[inline(always)]
    fn configuration(l: L, _theta: L, cos_theta: L) -> Result<(), Error> {
        lane_test(l.all_at_least(MIN_ROPE_LENGTH) & cos_theta.all_at_least(MIN_COS_THETA))
    }

    /// `sylvester`'s acceptance: every minor > 0.
    #[inline(always)]
    fn positive(a: L, c33: L, det: L) -> Result<(), Error> {
        lane_test(a.all_above(0.0) & c33.all_above(0.0) & det.all_above(0.0))
    }

    #[inline(always)]
    fn finite(qdd: &SVector<L, 5>) -> Result<(), Error> {
        let [a, b, c, d, e]: [L; 5] = (*qdd).into();
        lane_test(a.all_finite() & b.all_finite() & c.all_finite() & d.all_finite() & e.all_finite())
    }
}

/// A lane test's outcome: a lane that failed is not named, since the caller takes the step
/// again run by run, where the scalar check names it.
#[inline(always)]
fn lane_test(passed: bool) -> Result<(), Error> {
    if passed {
        Ok(())
    } else {
        Err(Error::Unsupported {
            name: "a step in lanes",
            allowed: "every lane passing the scalar checks (else the step is taken run by run)",
        })
    }
}

/// `(a . b)`, in nalgebra's order for three components (so the bits are its).
#[inline(always)]
fn dot3<T: Real>(a: &Vector3<T>, b: &Vector3<T>) -> T {
    a.x * b.x + a.y * b.y + a.z * b.z
}

/// Sylvester's criterion on Mbar's leading minors `a`, `a d - b^2` and `det`.
#[inline(always)]
fn sylvester(a: f64, c33: f64, det: f64) -> Result<(), Error> {
    // The comparisons are false for NaN too.
    if !(a > 0.0 && c33 > 0.0 && det > 0.0) {
        return Err(Error::NotPositiveDefinite { name: "Mbar" });
    }
    Ok(())
}

/// The names a singular configuration is reported under: the plant's state, or the sensors'
/// reading of it (a noisy reading past pi/2 is not the plant's sway).
struct ConfigurationNames {
    rope: &'static str,
    theta: &'static str,
}

const PLANT: ConfigurationNames = ConfigurationNames {
    rope: "rope length l",
    theta: "longitudinal sway theta",
};

const READING: ConfigurationNames = ConfigurationNames {
    rope: "the sensors' reading of the rope length l",
    theta: "the sensors' reading of the longitudinal sway theta",
};

/// Rejects the configurations where the model is singular: l <= 0 (or NaN), and |theta|
/// at pi/2, where `cos_theta` vanishes.
#[inline]
fn check_configuration(l: f64, theta: f64, cos_theta: f64) -> Result<(), Error> {
    check_named(l, theta, cos_theta, &PLANT)
}

/// Checks what the sensors read as [`EquationsOfMotion::new`] checks a state, and names a
/// singular reading as the sensors' (a law that fails on a noisy reading reports this).
pub fn check_reading(reading: &State) -> Result<(), Error> {
    let [_, _, l, _, theta] = reading.q_array();
    check_named(l, theta, crate::math::sin_cos(theta).1, &READING)
}

#[inline]
fn check_named(l: f64, theta: f64, cos_theta: f64, names: &ConfigurationNames) -> Result<(), Error> {
    if l.is_nan() || l < MIN_ROPE_LENGTH {
        return Err(Error::SingularState {
            name: names.rope,
            value: l,
            allowed: "must be >= 1e-6 m (the model is singular at l = 0)",
        });
    }
    // cos(theta) > 0 is |theta| < pi/2 (modulo 2 pi, which sin and cos cannot tell apart).
    if cos_theta.is_nan() || cos_theta < MIN_COS_THETA {
        return Err(Error::SingularState {
            name: names.theta,
            value: theta,
            allowed:
                "|theta| must stay below pi/2 rad, where M22 = diag(m_p l^2 cos^2 theta, m_p l^2) loses rank",
        });
    }
    Ok(())
}

/// Positions and velocities at a validated, non-singular state.
fn checked_kinematics(params: &CraneParams, state: &State, ship: &ShipMotion) -> Result<Kinematics, Error> {
    state.validate()?;
    ship.validate()?;
    let kin = Kinematics::new(params, state, &ShipKinematics::new(ship));
    let [_, _, l, _, theta] = state.q_array();
    check_configuration(l, theta, kin.cos_theta)?;
    Ok(kin)
}

impl<T: Real> EquationsOfMotion<T> {
    /// M and h at `q`, `qd` on `rail` for a trolley of mass `masses.0` and a payload of
    /// `masses.1`, after [`Checks::configuration`] accepts the state.
    #[inline(always)]
    pub(crate) fn assemble<C: Checks<T>>(
        masses: (T, T),
        [x, y, l, delta, theta]: [T; 5],
        [dx, dy, dl, ddelta, dtheta]: [T; 5],
        rail: &RailFrame<T>,
    ) -> Result<Self, Error> {
        let rope = RopeGeometry::new(delta, theta);
        C::configuration(l, theta, rope.cos_theta)?;
        let (m_t, m_p) = masses;
        let (c1, c2) = (rail.gantry_axis, rail.trolley_axis);

        // M: m_t J_t^T J_t + m_p J_l^T J_l (|c1| = |c2| = |n| = |n_theta| = 1,
        // |n_delta| = cos theta, c1.c2 = 0, n.n_delta = n.n_theta = n_delta.n_theta = 0).
        let (c1_n, c1_nd, c1_nt) = rope.project(&c1);
        let (c2_n, c2_nd, c2_nt) = rope.project(&c2);
        let m55 = m_p * l * l;
        let mpl = m_p * l;

        // h: the masses' accelerations at qdd = 0 plus gravity, through the Jacobians.
        let a_t = rail.trolley_acceleration(x, y, dx, dy);
        let f_l = (a_t + rope.relative_acceleration(l, dl, ddelta, dtheta)) * m_p;
        let f_both = a_t * m_t + f_l;
        let (fl_n, fl_nd, fl_nt) = rope.project(&f_l);
        Ok(EquationsOfMotion {
            m11: m_t + m_p,
            m22: m_t + m_p,
            m13: m_p * c1_n,
            m23: m_p * c2_n,
            m33: m_p,
            m14: mpl * c1_nd,
            m15: mpl * c1_nt,
            m24: mpl * c2_nd,
            m25: mpl * c2_nt,
            m44: m55 * rope.cos_theta * rope.cos_theta,
            m55,
            bias: SVector::<T, 5>::new(dot3(&c1, &f_both), dot3(&c2, &f_both), fl_n, l * fl_nd, l * fl_nt),
            gantry_axis: c1,
            trolley_axis: c2,
            rope,
            rope_length: l,
        })
    }

    /// The generalized force J_l^T F of a force F (N, inertial frame) on the payload.
    #[inline(always)]
    pub fn generalized_force(&self, force: &Vector3<T>) -> SVector<T, 5> {
        let (f_n, f_nd, f_nt) = self.rope.project(force);
        let l = self.rope_length;
        SVector::<T, 5>::new(
            dot3(&self.gantry_axis, force),
            dot3(&self.trolley_axis, force),
            f_n,
            l * f_nd,
            l * f_nt,
        )
    }

    /// B D^-1 as its four non-zero entries, and D^-1: the factors that eliminate the sway.
    #[inline(always)]
    fn coupling_over_sway(&self) -> ([T; 4], [T; 2]) {
        let (inv4, inv5) = (T::splat(1.0) / self.m44, T::splat(1.0) / self.m55);
        (
            [self.m14 * inv4, self.m15 * inv5, self.m24 * inv4, self.m25 * inv5],
            [inv4, inv5],
        )
    }

    /// Mbar = A - B D^-1 B^T, written out: B's l row is zero, so only the x-y block changes.
    #[inline(always)]
    fn schur_complement(&self, b_dinv: &[T; 4]) -> Matrix3<T> {
        let [k14, k15, k24, k25] = *b_dinv;
        let m11 = self.m11 - (k14 * self.m14 + k15 * self.m15);
        let m12 = -(k14 * self.m24 + k15 * self.m25);
        let m22 = self.m22 - (k24 * self.m24 + k25 * self.m25);
        #[rustfmt::skip]
        let mbar = Matrix3::new(
            m11,      m12,      self.m13,
            m12,      m22,      self.m23,
            self.m13, self.m23, self.m33,
        );
        mbar
    }

    /// [`EquationsOfMotion::solve`] with the checks of `C`.
    #[inline(always)]
    pub(crate) fn solve_checked<C: Checks<T>>(&self, rhs: &SVector<T, 5>) -> Result<SVector<T, 5>, Error> {
        let (b_dinv, [inv4, inv5]) = self.coupling_over_sway();
        let [k14, k15, k24, k25] = b_dinv;
        let [r1, r2, r3, r4, r5]: [T; 5] = (*rhs).into();
        let reduced = Vector3::new(r1 - k14 * r4 - k15 * r5, r2 - k24 * r4 - k25 * r5, r3);
        let qdd_a = solve_spd3::<T, C>(&self.schur_complement(&b_dinv), &reduced)?;
        let qdd4 = (r4 - self.m14 * qdd_a.x - self.m24 * qdd_a.y) * inv4;
        let qdd5 = (r5 - self.m15 * qdd_a.x - self.m25 * qdd_a.y) * inv5;
        let qdd = SVector::<T, 5>::new(qdd_a.x, qdd_a.y, qdd_a.z, qdd4, qdd5);
        C::finite(&qdd)?;
        Ok(qdd)
    }

    /// The right-hand side `[fx, fy, fl, 0, 0] + J_l^T F - h` for actuator forces `u` and a
    /// force `payload_force` (N, inertial frame) on the payload.
    #[inline(always)]
    pub(crate) fn forcing(&self, u: &Vector3<T>, payload_force: &Vector3<T>) -> SVector<T, 5> {
        let q_ext = self.generalized_force(payload_force);
        let zero = T::splat(0.0);
        SVector::<T, 5>::new(u.x, u.y, u.z, zero, zero) + q_ext - self.bias
    }
}

impl<L: Lanes> EquationsOfMotion<L> {
    /// [`EquationsOfMotion::on_rail`] for four runs at once, a run a lane, each lane checked as
    /// that function checks one run (an error says a lane failed; `advance_lanes` then takes
    /// the step again run by run, for each run's own error).
    #[inline(always)]
    pub(crate) fn on_rail_lanes(
        masses: (L, L),
        q: [L; 5],
        qd: [L; 5],
        rail: &RailFrame<L>,
    ) -> Result<Self, Error> {
        Self::assemble::<LaneChecks>(masses, q, qd, rail)
    }

    /// [`EquationsOfMotion::accelerations`] of four runs, each lane checked as that function
    /// checks one run.
    #[inline(always)]
    pub(crate) fn accelerations_lanes(
        &self,
        u: &Vector3<L>,
        payload_force: &Vector3<L>,
    ) -> Result<SVector<L, 5>, Error> {
        self.solve_checked::<LaneChecks>(&self.forcing(u, payload_force))
    }
}

impl EquationsOfMotion {
    /// Assembles M and h at `state` on a ship moving as `ship`, after checking that both are
    /// finite and the state is not singular.
    pub fn new(params: &CraneParams, state: &State, ship: &ShipMotion) -> Result<Self, Error> {
        state.validate()?;
        ship.validate()?;
        Self::on_rail(params, state, &RailFrame::of_motion(params, ship))
    }

    /// As [`EquationsOfMotion::new`] for a ship-motion sample already turned into a
    /// [`RailFrame`] (the integrators do this once per sample, not once per RK4 stage).
    ///
    /// Only the singular configurations are checked here, not finiteness: a NaN in the
    /// state propagates into qdd, which [`EquationsOfMotion::solve`] rejects.
    #[inline(always)]
    pub fn on_rail(params: &CraneParams, state: &State, rail: &RailFrame) -> Result<Self, Error> {
        let masses = (params.trolley_mass(), params.payload_mass());
        Self::assemble::<RunChecks>(masses, state.q_array(), state.qd_array(), rail)
    }

    /// The equations with the drives' reflected inertia (motor and gearbox as a mass on each
    /// actuated axis, kg) added to the diagonal of M: `J_i qdd_i` more force on axis i to
    /// accelerate it, and `J_i v_i^2 / 2` more kinetic energy.
    #[inline]
    pub fn with_drive_inertia(mut self, inertia: &[f64; 3]) -> Self {
        self.m11 += inertia[0];
        self.m22 += inertia[1];
        self.m33 += inertia[2];
        self
    }

    /// The full mass matrix M(q, t).
    pub fn mass(&self) -> Matrix5 {
        let e = self;
        #[rustfmt::skip]
        let m = Matrix5::new(
            e.m11, 0.0,   e.m13, e.m14, e.m15,
            0.0,   e.m22, e.m23, e.m24, e.m25,
            e.m13, e.m23, e.m33, 0.0,   0.0,
            e.m14, e.m24, 0.0,   e.m44, 0.0,
            e.m15, e.m25, 0.0,   0.0,   e.m55,
        );
        m
    }

    /// h(q, qd, t) = C qd + G.
    pub fn bias(&self) -> Vector5 {
        self.bias
    }

    /// qdd from `M qdd = rhs` through the Schur complement of the diagonal sway block:
    /// `Mbar qdd_a = r_a - B D^-1 r_u`, then `qdd_u = D^-1 (r_u - B^T qdd_a)`.
    #[inline(always)]
    pub fn solve(&self, rhs: &Vector5) -> Result<Vector5, Error> {
        self.solve_checked::<RunChecks>(rhs)
    }

    /// qdd for actuator forces `u = [fx, fy, fl]` and a force `payload_force` (N, inertial
    /// frame) on the payload.
    #[inline(always)]
    pub fn accelerations(&self, u: &Vector3<f64>, payload_force: &Vector3<f64>) -> Result<Vector5, Error> {
        self.solve(&self.forcing(u, payload_force))
    }

    /// Sway accelerations (eq. 9) when the actuated axes move with `qdd_a`:
    /// `qdd_u = D^-1 (Q_u - h_u - B^T qdd_a)`, and the actuator forces that motion takes,
    /// `u = A qdd_a + B qdd_u + h_a - Q_a`.
    pub fn sway_response(
        &self,
        qdd_a: &Vector3<f64>,
        payload_force: &Vector3<f64>,
    ) -> Result<(Vector2<f64>, Vector3<f64>), Error> {
        let [f1, f2, f3, f4, f5]: [f64; 5] = (self.generalized_force(payload_force) - self.bias).into();
        let (ax, ay, al) = (qdd_a.x, qdd_a.y, qdd_a.z);
        let qdd4 = (f4 - self.m14 * ax - self.m24 * ay) / self.m44;
        let qdd5 = (f5 - self.m15 * ax - self.m25 * ay) / self.m55;
        let u = Vector3::new(
            self.m11 * ax + self.m13 * al + self.m14 * qdd4 + self.m15 * qdd5 - f1,
            self.m22 * ay + self.m23 * al + self.m24 * qdd4 + self.m25 * qdd5 - f2,
            self.m13 * ax + self.m23 * ay + self.m33 * al - f3,
        );
        let qdd_u = Vector2::new(qdd4, qdd5);
        check_finite("sway accelerations", qdd_u.as_slice())
            .and_then(|()| check_finite("actuator forces", u.as_slice()))
            .map_err(|_| Error::NonFiniteResult {
                name: "sway accelerations",
            })?;
        Ok((qdd_u, u))
    }

    /// The sway accelerations as an affine function of the gantry's and trolley's (eq. 9
    /// without a payload force; the hoist does not enter, m34 = m35 = 0):
    /// `[delta'', theta''] = free - coupling [x'', y'']` with `free = -D^-1 h_u` and
    /// `coupling = D^-1 B_xy^T`. At the hanging load `coupling = diag(-1/l, 1/l)`.
    pub fn sway_coupling(&self) -> (Vector2<f64>, Matrix2<f64>) {
        let ([k14, k15, k24, k25], [inv4, inv5]) = self.coupling_over_sway();
        let [_, _, _, h4, h5]: [f64; 5] = self.bias.into();
        let free = Vector2::new(-h4 * inv4, -h5 * inv5);
        (free, Matrix2::new(k14, k24, k15, k25))
    }

    /// Mbar and hbar of eq. (10).
    pub fn actuated(&self) -> ActuatedDynamics {
        let (b_dinv, _) = self.coupling_over_sway();
        let [k14, k15, k24, k25] = b_dinv;
        let h = &self.bias;
        ActuatedDynamics {
            mbar: self.schur_complement(&b_dinv),
            hbar: Vector3::new(
                h[0] - k14 * h[3] - k15 * h[4],
                h[1] - k24 * h[3] - k25 * h[4],
                h[2],
            ),
        }
    }
}

/// qdd for forces `u`, ship motion and a payload force: the whole model in one call.
pub fn accelerations(
    params: &CraneParams,
    state: &State,
    u: &Vector3<f64>,
    ship: &ShipMotion,
    payload_force: &Vector3<f64>,
) -> Result<Vector5, Error> {
    check_finite("u", u.as_slice())?;
    check_finite("payload force", payload_force.as_slice())?;
    EquationsOfMotion::new(params, state, ship)?.accelerations(u, payload_force)
}

/// Mechanical energy T + V in the inertial frame, J (eqs. 4 and 5; V = 0 at the inertial
/// origin, i.e. V = g (m_t p_tz + m_p p_lz)).
pub fn energy(params: &CraneParams, state: &State, ship: &ShipMotion) -> Result<f64, Error> {
    let kin = checked_kinematics(params, state, ship)?;
    let (m_t, m_p, g) = (params.trolley_mass(), params.payload_mass(), params.gravity());
    let kinetic =
        0.5 * m_t * kin.trolley_velocity.norm_squared() + 0.5 * m_p * kin.payload_velocity.norm_squared();
    let potential = g * (m_t * kin.trolley_position.z + m_p * kin.payload_position.z);
    Ok(kinetic + potential)
}

/// The payload's position and velocity in the inertial frame, m and m/s.
pub fn payload_motion(
    params: &CraneParams,
    state: &State,
    ship: &ShipMotion,
) -> Result<(Vector3<f64>, Vector3<f64>), Error> {
    state.validate()?;
    ship.validate()?;
    let kin = Kinematics::new(params, state, &ShipKinematics::new(ship));
    Ok((kin.payload_position, kin.payload_velocity))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_state() -> State {
        State::new([1.2, -0.7, 8.5, 0.13, -0.21], [0.3, -0.4, 0.2, 0.05, -0.08])
    }

    fn sample_ship() -> ShipMotion {
        ShipMotion::from_array([0.4, -0.2, 0.3, 0.05, -0.03, 0.02, -0.04, 0.025, -0.015])
    }

    #[test]
    fn mass_matrix_is_symmetric_positive_definite() {
        let eom = EquationsOfMotion::new(&CraneParams::PAPER, &sample_state(), &sample_ship()).unwrap();
        assert_eq!(eom.mass(), eom.mass().transpose());
        assert!(eom.mass().cholesky().is_some());
    }

    #[test]
    fn solve_matches_a_dense_lu_solve() {
        let eom = EquationsOfMotion::new(&CraneParams::PAPER, &sample_state(), &sample_ship()).unwrap();
        let rhs = Vector5::new(1e4, -2e4, -1.9e5, 3e3, -1e3);
        let qdd = eom.solve(&rhs).unwrap();
        let dense = eom.mass().lu().solve(&rhs).unwrap();
        assert!((qdd - dense).norm() < 1e-12 * dense.norm());
    }

    #[test]
    fn actuated_dynamics_reproduce_the_full_solve() {
        // Mbar qdd_a + hbar = u must give the same qdd_a as the full model without F.
        let eom = EquationsOfMotion::new(&CraneParams::PAPER, &sample_state(), &sample_ship()).unwrap();
        let u = Vector3::new(5e3, -8e3, -2.1e5);
        let qdd = eom.accelerations(&u, &Vector3::zeros()).unwrap();
        let act = eom.actuated();
        let residual = act.mbar * Vector3::new(qdd[0], qdd[1], qdd[2]) + act.hbar - u;
        assert!(residual.norm() < 1e-9 * u.norm(), "{residual}");
    }

    #[test]
    fn hanging_load_is_held_by_minus_mp_g() {
        // Still water, at rest: l'' = 0 needs fl = -m_p g (the rope pulls up).
        let p = CraneParams::PAPER;
        let s = State::at_rest([0.0, 0.0, 10.0, 0.0, 0.0]);
        let u = Vector3::new(0.0, 0.0, -p.payload_mass() * p.gravity());
        let qdd = accelerations(&p, &s, &u, &ShipMotion::STILL, &Vector3::zeros()).unwrap();
        assert!(qdd.norm() < 1e-12, "{qdd}");
    }

    #[test]
    fn positive_sway_angles_move_the_load_as_documented() {
        let p = CraneParams::PAPER;
        let (hang, _) = payload_motion(
            &p,
            &State::at_rest([0.0, 0.0, 10.0, 0.0, 0.0]),
            &ShipMotion::STILL,
        )
        .unwrap();
        let (d, _) = payload_motion(
            &p,
            &State::at_rest([0.0, 0.0, 10.0, 0.1, 0.0]),
            &ShipMotion::STILL,
        )
        .unwrap();
        let (t, _) = payload_motion(
            &p,
            &State::at_rest([0.0, 0.0, 10.0, 0.0, 0.1]),
            &ShipMotion::STILL,
        )
        .unwrap();
        assert!(d.x < hang.x && (d.y - hang.y).abs() < 1e-15);
        assert!(t.y > hang.y && (t.x - hang.x).abs() < 1e-15);
    }

    #[test]
    fn singular_states_are_named() {
        let p = CraneParams::PAPER;
        let s = State::at_rest([0.0, 0.0, 0.0, 0.0, 0.0]);
        match EquationsOfMotion::new(&p, &s, &ShipMotion::STILL) {
            Err(Error::SingularState { name, .. }) => assert_eq!(name, "rope length l"),
            other => panic!("{other:?}"),
        }
        let s = State::at_rest([0.0, 0.0, 5.0, 0.0, core::f64::consts::FRAC_PI_2]);
        match EquationsOfMotion::new(&p, &s, &ShipMotion::STILL) {
            Err(Error::SingularState { name, .. }) => assert_eq!(name, "longitudinal sway theta"),
            other => panic!("{other:?}"),
        }
        let s = State::new([0.0, 0.0, 5.0, f64::NAN, 0.0], [0.0; 5]);
        assert!(matches!(
            EquationsOfMotion::new(&p, &s, &ShipMotion::STILL),
            Err(Error::NonFiniteInput {
                name: "q",
                component: 3,
                ..
            })
        ));
    }

    #[test]
    fn generalized_force_is_virtual_work() {
        // F . (p_l(q + eps dq) - p_l(q - eps dq)) / 2 eps = (J^T F) . dq.
        let p = CraneParams::PAPER;
        let s = sample_state();
        let ship = sample_ship();
        let f = Vector3::new(300.0, -1200.0, 450.0);
        let eom = EquationsOfMotion::new(&p, &s, &ship).unwrap();
        let q_gen = eom.generalized_force(&f);
        let dq = Vector5::new(0.3, -0.2, 0.5, 0.7, -0.4);
        let eps = 1e-6;
        let at = |sign: f64| {
            let shifted = State {
                q: s.q + dq * (sign * eps),
                qd: s.qd,
            };
            payload_motion(&p, &shifted, &ship).unwrap().0
        };
        let work = f.dot(&((at(1.0) - at(-1.0)) / (2.0 * eps)));
        assert!((work - q_gen.dot(&dq)).abs() < 1e-6 * work.abs().max(1.0));
    }
}
