//! LQR with integral action (LQI), gain-scheduled on the rope length (not in the paper): the
//! linear baseline a control engineer compares every nonlinear law against, as MATLAB's `lqi`
//! designs it.
//!
//! Linearized about the load hanging at rest in still water (delta = theta = 0, qd = 0) at
//! rope length l, the model of `docs/model.md` splits into three independent axes
//! (`m11 = m22 = m_t + m_p`, `m14 = -m_p l`, `m25 = m_p l`, `m44 = m55 = m_p l^2`,
//! `G4 = m_p g l delta`, `G5 = m_p g l theta`, `G3 = -m_p g`):
//!
//! ```text
//! x'' = (fx - m_p g delta) / m_t         delta'' = fx / (m_t l) - g (m_t + m_p) delta / (m_t l)
//! y'' = (fy + m_p g theta) / m_t         theta'' = -fy / (m_t l) - g (m_t + m_p) theta / (m_t l)
//! l'' = (fl + m_p g) / m_p
//! ```
//!
//! The trolley axis is the gantry axis with theta -> -theta, so one design serves both. Each
//! horizontal axis regulates `xi = [e, e', sway, sway', z]` (e the tracking error of the planned
//! reference, z = integral of e; sway = delta for x, -theta for y), the hoist `[e, e', z]`:
//!
//! ```text
//! fx = (m_t + m_p) x_ref''  - K(l) [e_x, e_x', delta,  delta',  z_x]
//! fy = (m_t + m_p) y_ref''  - K(l) [e_y, e_y', -theta, -theta', z_y]
//! fl = m_p (l_ref'' - g)    - K_l  [e_l, e_l', z_l]
//! z' = q_a - q_ref
//! ```
//!
//! with `K = R^-1 B^T P` and P the stabilizing solution of the continuous algebraic Riccati
//! equation `A^T P + P A - P B R^-1 B^T P + Q = 0` for diagonal weights Q and R. The
//! feedforward is the rigid-body force (crane and load accelerated together, and the load's
//! weight on the hoist); the integral terms take out what it and the linearization miss (a
//! payload heavier than the model, the ship's mean heel). The law does not use a measured
//! ship motion. K(l) is designed at [`SCHEDULE_POINTS`] rope lengths evenly spaced over
//! `[shortest_rope, longest_rope]` when the law is made, and interpolated linearly in l at
//! each sample; outside that range the nearest end's gains are used (the law still runs, with
//! the design of the nearest rope).
//!
//! The Riccati equation is solved with the matrix sign function of the Hamiltonian (Roberts
//! 1971, scaled by norms as Higham recommends): no eigenvalue solver, a fixed iteration bound,
//! plain arithmetic that is the same bits on every CPU, and no allocation. The solution is
//! checked by its residual; a design without a stabilizing solution is refused by name.
//!
//! Roberts, J. D. (1980, report of 1971). Linear model reduction and solution of the algebraic
//! Riccati equation by use of the sign function. International Journal of Control 32(4).
//! Higham, N. J. (2008). Functions of Matrices: Theory and Computation, ch. 5. SIAM.

use super::{check_gains, ControlOutput, Controller, Measurement};
use crate::error::Error;
use crate::params::CraneParams;
use nalgebra::{Const, DimMin, SMatrix, SVector, Vector3};

/// How many rope lengths the horizontal gains are designed at.
pub const SCHEDULE_POINTS: usize = 8;

/// The design weights of LQI (diagonal Q and R) and the rope lengths it is scheduled over.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LqiWeights {
    /// Q on the gantry's and trolley's tracking error, 1/m^2 (> 0).
    pub horizontal_position: f64,
    /// Q on their velocity error, s^2/m^2 (>= 0).
    pub horizontal_velocity: f64,
    /// Q on the integral of their tracking error, 1/(m s)^2 (> 0).
    pub horizontal_integral: f64,
    /// Q on each sway angle, 1/rad^2 (> 0: the undamped pendulum must be seen by the cost).
    pub sway: f64,
    /// Q on each sway rate, s^2/rad^2 (>= 0).
    pub sway_rate: f64,
    /// R on fx and fy, 1/N^2 (> 0).
    pub horizontal_force: f64,
    /// Q on the hoist's tracking error, 1/m^2 (> 0).
    pub hoist_position: f64,
    /// Q on its velocity error, s^2/m^2 (>= 0).
    pub hoist_velocity: f64,
    /// Q on the integral of its error, 1/(m s)^2 (> 0).
    pub hoist_integral: f64,
    /// R on fl, 1/N^2 (> 0).
    pub hoist_force: f64,
    /// The shortest rope the gains are designed for, m (> 0).
    pub shortest_rope: f64,
    /// The longest, m (>= shortest_rope).
    pub longest_rope: f64,
}

impl LqiWeights {
    /// Bryson's rule (each weight one over the square of the largest value acceptable): 5 cm
    /// of tracking error, 0.1 m/s of velocity error, 5 cm s of integrated error, 0.01 rad of
    /// sway and 0.02 rad/s of sway rate, 20 kN of horizontal correction force and 50 kN on the
    /// hoist; designed for ropes of 2 to 30 m.
    pub const BRYSON: LqiWeights = LqiWeights {
        horizontal_position: 400.0,
        horizontal_velocity: 100.0,
        horizontal_integral: 400.0,
        sway: 1e4,
        sway_rate: 2500.0,
        horizontal_force: 2.5e-9,
        hoist_position: 400.0,
        hoist_velocity: 100.0,
        hoist_integral: 400.0,
        hoist_force: 4e-10,
        shortest_rope: 2.0,
        longest_rope: 30.0,
    };

    /// Checks every weight's sign and the rope range.
    pub fn validate(&self) -> Result<(), Error> {
        let positive = [
            ("horizontal_position_weight", self.horizontal_position),
            ("horizontal_integral_weight", self.horizontal_integral),
            ("sway_weight", self.sway),
            ("horizontal_force_weight", self.horizontal_force),
            ("hoist_position_weight", self.hoist_position),
            ("hoist_integral_weight", self.hoist_integral),
            ("hoist_force_weight", self.hoist_force),
            ("shortest_rope", self.shortest_rope),
        ];
        for (name, value) in positive {
            check_gains(name, &[value], "must be finite and > 0", true)?;
        }
        for (name, value) in [
            ("horizontal_velocity_weight", self.horizontal_velocity),
            ("sway_rate_weight", self.sway_rate),
            ("hoist_velocity_weight", self.hoist_velocity),
        ] {
            if !(value.is_finite() && value >= 0.0) {
                return Err(Error::InvalidParameter {
                    name,
                    value,
                    allowed: "must be finite and >= 0",
                });
            }
        }
        if !(self.longest_rope.is_finite() && self.longest_rope >= self.shortest_rope) {
            return Err(Error::InvalidParameter {
                name: "longest_rope",
                value: self.longest_rope,
                allowed: "must be finite and >= shortest_rope",
            });
        }
        Ok(())
    }

    /// The rope length of schedule point `i`.
    pub fn schedule_length(&self, i: usize) -> f64 {
        let span = self.longest_rope - self.shortest_rope;
        self.shortest_rope + span * i as f64 / (SCHEDULE_POINTS - 1) as f64
    }
}

/// LQI: tracks the planned reference; its internal state is the integral of the tracking
/// error, m s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearQuadraticIntegral {
    weights: LqiWeights,
    model: CraneParams,
    /// K of the gantry axis at each schedule point, on `[e, e', delta, delta', z]`.
    horizontal: [[f64; 5]; SCHEDULE_POINTS],
    /// K of the hoist, on `[e, e', z]`.
    hoist: [f64; 3],
}

impl LinearQuadraticIntegral {
    /// An LQI designed from `weights` on the linearization of `model`.
    pub fn new(weights: LqiWeights, model: CraneParams) -> Result<Self, Error> {
        weights.validate()?;
        let mut horizontal = [[0.0; 5]; SCHEDULE_POINTS];
        for (i, k) in horizontal.iter_mut().enumerate() {
            let (a, b) = horizontal_model(&model, weights.schedule_length(i));
            let q = SVector::<f64, 5>::from([
                weights.horizontal_position,
                weights.horizontal_velocity,
                weights.sway,
                weights.sway_rate,
                weights.horizontal_integral,
            ]);
            *k = riccati_gain::<5, 10, 25>(&a, &b, &q, weights.horizontal_force)?.into();
        }
        let (a, b) = hoist_model(&model);
        let q = SVector::<f64, 3>::from([
            weights.hoist_position,
            weights.hoist_velocity,
            weights.hoist_integral,
        ]);
        let hoist = riccati_gain::<3, 6, 9>(&a, &b, &q, weights.hoist_force)?.into();
        Ok(LinearQuadraticIntegral {
            weights,
            model,
            horizontal,
            hoist,
        })
    }

    /// The design weights.
    pub fn weights(&self) -> &LqiWeights {
        &self.weights
    }

    /// The model the law was designed on.
    pub fn design_model(&self) -> &CraneParams {
        &self.model
    }

    /// The gantry axis's gains `[e, e', delta, delta', z]` at rope length `l` (interpolated
    /// linearly between the schedule points, the nearest end's outside them).
    pub fn horizontal_gains(&self, l: f64) -> [f64; 5] {
        let w = &self.weights;
        let span = w.longest_rope - w.shortest_rope;
        let last = SCHEDULE_POINTS - 1;
        // Where l falls on the schedule, in points; NaN (a zero span) and beyond the ends hold
        // the nearest end.
        let at = (l - w.shortest_rope) / span * last as f64;
        let at = if at.is_nan() {
            0.0
        } else {
            at.clamp(0.0, last as f64)
        };
        if at >= last as f64 {
            // The last point exactly (lo + 1 (hi - lo) need not round to hi).
            return self.horizontal.last().copied().unwrap_or([f64::NAN; 5]);
        }
        let i = (at as usize).min(last - 1);
        let frac = at - i as f64;
        let point = |i: usize| self.horizontal.get(i).copied().unwrap_or([f64::NAN; 5]);
        let (lo, hi) = (point(i), point(i + 1));
        let mut k = [0.0; 5];
        for ((k, lo), hi) in k.iter_mut().zip(lo).zip(hi) {
            *k = lo + frac * (hi - lo);
        }
        k
    }

    /// The hoist's gains `[e, e', z]`.
    pub fn hoist_gains(&self) -> [f64; 3] {
        self.hoist
    }
}

/// The gantry axis linearized at rope length `l`: A and B on `[e, e', delta, delta', z]`.
fn horizontal_model(p: &CraneParams, l: f64) -> (SMatrix<f64, 5, 5>, SVector<f64, 5>) {
    let (mt, mp, g) = (p.trolley_mass(), p.payload_mass(), p.gravity());
    #[rustfmt::skip]
    let a = SMatrix::<f64, 5, 5>::new(
        0.0, 1.0, 0.0,                      0.0, 0.0,
        0.0, 0.0, -mp * g / mt,             0.0, 0.0,
        0.0, 0.0, 0.0,                      1.0, 0.0,
        0.0, 0.0, -g * (mt + mp) / (mt * l), 0.0, 0.0,
        1.0, 0.0, 0.0,                      0.0, 0.0,
    );
    let b = SVector::<f64, 5>::from([0.0, 1.0 / mt, 0.0, 1.0 / (mt * l), 0.0]);
    (a, b)
}

/// The hoist linearized: A and B on `[e, e', z]`.
fn hoist_model(p: &CraneParams) -> (SMatrix<f64, 3, 3>, SVector<f64, 3>) {
    #[rustfmt::skip]
    let a = SMatrix::<f64, 3, 3>::new(
        0.0, 1.0, 0.0,
        0.0, 0.0, 0.0,
        1.0, 0.0, 0.0,
    );
    (a, SVector::<f64, 3>::from([0.0, 1.0 / p.payload_mass(), 0.0]))
}

/// The refusal of a design whose Riccati equation has no stabilizing solution.
const NO_SOLUTION: &str =
    "the LQI design has no stabilizing Riccati solution for these weights on this model";

/// `K = R^-1 B^T P` for the stabilizing solution P of `A^T P + P A - P B R^-1 B^T P + Q = 0`
/// (Q = diag(q), one input): P spans the stable invariant subspace `[I; P]` of the Hamiltonian
/// `H = [[A, -G], [-Q, -A^T]]`, `G = B R^-1 B^T`, which is the null space of `sign(H) + I`.
/// `M` must be `2 N` and `NN` `N^2`.
pub(crate) fn riccati_gain<const N: usize, const M: usize, const NN: usize>(
    a: &SMatrix<f64, N, N>,
    b: &SVector<f64, N>,
    q: &SVector<f64, N>,
    r: f64,
) -> Result<SVector<f64, N>, Error>
where
    Const<NN>: DimMin<Const<NN>, Output = Const<NN>>,
{
    let refuse = |value: f64| Error::InvalidParameter {
        name: "lqi weights",
        value,
        allowed: NO_SOLUTION,
    };
    if M != 2 * N || NN != N * N {
        return Err(refuse(M as f64));
    }
    let g = b * b.transpose() / r;
    let identity = SMatrix::<f64, N, N>::identity();
    let mut h = SMatrix::<f64, M, M>::zeros();
    h.fixed_view_mut::<N, N>(0, 0).copy_from(a);
    h.fixed_view_mut::<N, N>(0, N).copy_from(&(-g));
    h.fixed_view_mut::<N, N>(N, 0)
        .copy_from(&(-SMatrix::<f64, N, N>::from_diagonal(q)));
    h.fixed_view_mut::<N, N>(N, N).copy_from(&(-a.transpose()));
    // Newton's iteration for the sign, Z <- (mu Z + Z^-1 / mu) / 2 with the norm scaling
    // mu = (|Z^-1|_F / |Z|_F)^(1/2) (Higham 2008, Functions of Matrices, 5.5): it converges
    // quadratically once near, to a relative change of 1e-10, or until the change stops halving
    // below 1e-6 (the rounding floor of an ill-conditioned Hamiltonian: 1e-11 at a sway weight
    // of 1e6 and a force weight of 1e-10). Newton's method on the Riccati equation below then
    // refines P. 100 steps is far beyond what any design takes (about 15).
    let mut z = h;
    let mut converged = false;
    let mut last_change = f64::INFINITY;
    for _ in 0..100 {
        let Some(inverse) = z.try_inverse() else {
            return Err(refuse(0.0));
        };
        let mu = libm::sqrt(inverse.norm() / z.norm());
        let next = (z * mu + inverse / mu) * 0.5;
        let change = (next - z).norm() / next.norm();
        z = next;
        if !z.iter().all(|v| v.is_finite()) {
            return Err(refuse(f64::NAN));
        }
        if change <= 1e-10 || (change < 1e-6 && change > 0.5 * last_change) {
            converged = true;
            break;
        }
        last_change = change;
    }
    if !converged {
        return Err(refuse(f64::NAN));
    }
    // [W12; W22 + I] P = -[W11 + I; W21], solved by its normal equations.
    let mut lhs = SMatrix::<f64, M, N>::zeros();
    lhs.fixed_view_mut::<N, N>(0, 0)
        .copy_from(&z.fixed_view::<N, N>(0, N));
    lhs.fixed_view_mut::<N, N>(N, 0)
        .copy_from(&(z.fixed_view::<N, N>(N, N) + identity));
    let mut rhs = SMatrix::<f64, M, N>::zeros();
    rhs.fixed_view_mut::<N, N>(0, 0)
        .copy_from(&(-(z.fixed_view::<N, N>(0, 0) + identity)));
    rhs.fixed_view_mut::<N, N>(N, 0)
        .copy_from(&(-z.fixed_view::<N, N>(N, 0)));
    let Some(normal_inverse) = (lhs.transpose() * lhs).try_inverse() else {
        return Err(refuse(0.0));
    };
    let p = normal_inverse * (lhs.transpose() * rhs);
    let mut p = (p + p.transpose()) * 0.5;
    // Newton's method on the equation (Kleinman 1968) from there: with K = R^-1 B^T P and
    // A_K = A - B K, the next P solves A_K^T P' + P' A_K = -(Q + K^T R K). The sign function
    // alone leaves the rounding of an ill-conditioned Hamiltonian (a relative residual of 5e-3
    // at a sway weight of 1e6); Newton converges quadratically from any stabilizing P.
    let q_matrix = SMatrix::<f64, N, N>::from_diagonal(q);
    for _ in 0..8 {
        let k = b.transpose() * p / r;
        let closed = a - b * k;
        let constant = q_matrix + k.transpose() * k * r;
        let Some(next) = lyapunov::<N, NN>(&closed, &constant) else {
            return Err(refuse(0.0));
        };
        let change = (next - p).amax();
        p = next;
        if change <= 1e-13 * p.amax() {
            break;
        }
    }
    // The backward error, entry by entry: each residual entry against the size of the products
    // that make it, |A^T||P| + |P||A| + |P||G||P| + |Q| (the terms of P G P cancel: at a sway
    // weight of 1e6 and a 30 m rope P reaches 6e6 and the residual's rounding floor is 1e-2
    // absolute, scipy's too). Every solution of the equation passes that, the non-stabilizing
    // ones too: the stabilizing one is the only positive definite one here (the validated
    // weights make (A, Q^1/2) observable), so P must also have a Cholesky factor.
    let (abs_a, abs_p, abs_g) = (a.abs(), p.abs(), g.abs());
    let atp = a.transpose() * p;
    let residual = atp + atp.transpose() - p * g * p + q_matrix;
    let size = abs_a.transpose() * abs_p + abs_p * abs_a + abs_p * abs_g * abs_p + q_matrix.abs();
    let mut worst = 0.0f64;
    for (r, s) in residual.iter().zip(size.iter()) {
        let e = r.abs() / s.max(f64::MIN_POSITIVE);
        worst = if e.is_nan() { f64::NAN } else { worst.max(e) };
    }
    if worst.is_nan() || worst > 1e-10 {
        return Err(refuse(worst));
    }
    if p.cholesky().is_none() {
        return Err(refuse(-1.0));
    }
    Ok(p * b / r)
}

/// The solution X of the Lyapunov equation `A^T X + X A = -C` (C symmetric), by its Kronecker
/// form `(I (x) A^T + A^T (x) I) vec X = -vec C` (N^2 unknowns: 25 for the horizontal axes);
/// None if that is singular (A has two eigenvalues that sum to zero).
fn lyapunov<const N: usize, const NN: usize>(
    a: &SMatrix<f64, N, N>,
    c: &SMatrix<f64, N, N>,
) -> Option<SMatrix<f64, N, N>>
where
    Const<NN>: DimMin<Const<NN>, Output = Const<NN>>,
{
    let mut l = SMatrix::<f64, NN, NN>::zeros();
    // vec is column-major: X[(i, j)] is unknown i + N j. Row (i, j) of A^T X + X A:
    // sum_k A[(k, i)] X[(k, j)] + sum_k X[(i, k)] A[(k, j)].
    for (row, mut line) in l.row_iter_mut().enumerate() {
        let (i, j) = (row % N, row / N);
        for (col, entry) in line.iter_mut().enumerate() {
            let (k, m) = (col % N, col / N);
            let mut v = 0.0;
            if m == j {
                v += a.get((k, i)).copied().unwrap_or(0.0);
            }
            if k == i {
                v += a.get((m, j)).copied().unwrap_or(0.0);
            }
            *entry = v;
        }
    }
    let rhs = SVector::<f64, NN>::from_iterator(c.iter().map(|v| -v));
    let x = l.lu().solve::<Const<NN>, Const<1>, _>(&rhs)?;
    let x = SMatrix::<f64, N, N>::from_iterator(x.iter().copied());
    Some((x + x.transpose()) * 0.5)
}

impl Controller for LinearQuadraticIntegral {
    /// The integral of the tracking error of x, y and l, m s (zero at the start).
    type Internal = Vector3<f64>;

    fn initial_internal(&self) -> Vector3<f64> {
        Vector3::zeros()
    }

    #[inline]
    fn output(&self, m: &Measurement, z: &Vector3<f64>) -> Result<ControlOutput, Error> {
        let [_, _, l, delta, theta] = m.state.q_array();
        let [_, _, _, ddelta, dtheta] = m.state.qd_array();
        let e = m.state.q.fixed_rows::<3>(0) - m.reference.position;
        let e_dot = m.state.qd.fixed_rows::<3>(0) - m.reference.velocity;
        let [k0, k1, k2, k3, k4] = self.horizontal_gains(l);
        let [kl0, kl1, kl2] = self.hoist;
        let p = &self.model;
        let (mass, mp) = (p.trolley_mass() + p.payload_mass(), p.payload_mass());
        let a = &m.reference.acceleration;
        let axis = |e: f64, e_dot: f64, sway: f64, sway_rate: f64, z: f64| {
            k0 * e + k1 * e_dot + k2 * sway + k3 * sway_rate + k4 * z
        };
        let force = Vector3::new(
            mass * a.x - axis(e.x, e_dot.x, delta, ddelta, z.x),
            mass * a.y - axis(e.y, e_dot.y, -theta, -dtheta, z.y),
            mp * (a.z - p.gravity()) - (kl0 * e.z + kl1 * e_dot.z + kl2 * z.z),
        );
        Ok(ControlOutput {
            force,
            ..ControlOutput::default()
        })
    }

    fn internal_rate(&self, m: &Measurement, _: &Vector3<f64>) -> Result<Vector3<f64>, Error> {
        Ok(m.state.q.fixed_rows::<3>(0) - m.reference.position)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used, clippy::indexing_slicing)]
    use super::*;

    /// The design's closed loop `A - B K` is stable at every schedule point, and P solves the
    /// Riccati equation (checked by `riccati_gain` itself, each residual entry to 1e-10 of the
    /// products that make it).
    #[test]
    fn every_scheduled_design_is_stable() {
        let model = CraneParams::default();
        let law = LinearQuadraticIntegral::new(LqiWeights::BRYSON, model).unwrap();
        for i in 0..SCHEDULE_POINTS {
            let (a, b) = horizontal_model(&model, LqiWeights::BRYSON.schedule_length(i));
            let k = SVector::<f64, 5>::from(law.horizontal[i]);
            let closed = a - b * k.transpose();
            let eig = closed.complex_eigenvalues();
            assert!(eig.iter().all(|e| e.re < 0.0), "point {i}: {eig:?}");
        }
        let (a, b) = hoist_model(&model);
        let closed = a - b * SVector::<f64, 3>::from(law.hoist).transpose();
        assert!(closed.complex_eigenvalues().iter().all(|e| e.re < 0.0));
    }

    #[test]
    fn the_schedule_interpolates_and_holds_its_ends() {
        let law = LinearQuadraticIntegral::new(LqiWeights::BRYSON, CraneParams::default()).unwrap();
        let w = LqiWeights::BRYSON;
        assert_eq!(law.horizontal_gains(w.shortest_rope), law.horizontal[0]);
        assert_eq!(law.horizontal_gains(0.5), law.horizontal[0]);
        assert_eq!(law.horizontal_gains(100.0), law.horizontal[SCHEDULE_POINTS - 1]);
        let mid = 0.5 * (w.schedule_length(2) + w.schedule_length(3));
        let k = law.horizontal_gains(mid);
        for j in 0..5 {
            let expected = 0.5 * (law.horizontal[2][j] + law.horizontal[3][j]);
            assert!((k[j] - expected).abs() <= 1e-12 * expected.abs(), "{j}: {k:?}");
        }
    }

    #[test]
    fn bad_weights_are_named() {
        let model = CraneParams::default();
        type Change = fn(&mut LqiWeights);
        let cases: [(Change, &str); 4] = [
            (|w| w.sway = 0.0, "sway_weight"),
            (|w| w.horizontal_force = f64::NAN, "horizontal_force_weight"),
            (|w| w.hoist_velocity = -1.0, "hoist_velocity_weight"),
            (|w| w.longest_rope = 1.0, "longest_rope"),
        ];
        for (change, expected) in cases {
            let mut w = LqiWeights::BRYSON;
            change(&mut w);
            match LinearQuadraticIntegral::new(w, model) {
                Err(Error::InvalidParameter { name, .. }) => assert_eq!(name, expected),
                other => panic!("{expected}: {other:?}"),
            }
        }
    }
}
