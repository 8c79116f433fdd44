//! The rope-length scheduled shaper's reference, generated at any time (the arithmetic of
//! `offshore_crane.trajectory.RopeScheduledShaper`, `docs/trajectory.md`).
//!
//! A fixed shaper places its copies of the command half a pendulum period apart; when the rope
//! is hoisted the period changes. This shaper works in the pendulum's phase
//!
//! ```text
//! Phi(t) = int omega(tau) d tau,   omega(t) = sqrt(g / l0(t))      (l0: the unshaped quintic's rope)
//! q_ref(t) = sum_i A_i q0(s_i(t)),  Phi(s_i(t)) = Phi(t) - i pi / sqrt(1 - zeta^2)
//! s_i' = omega(t) / omega(s_i),     s_i'' = (omega'(t) - omega'(s_i) s_i'^2) / omega(s_i)
//! q_ref' = sum A_i q0'(s_i) s_i',   q_ref'' = sum A_i (q0''(s_i) s_i'^2 + q0'(s_i) s_i'')
//! ```
//!
//! on x and y (the hoist axis follows the plain quintic: the spacing follows the reference's own
//! rope length). Before the move the phase runs at the initial length's frequency, after it at
//! the final one's.
//!
//! Phi is tabulated at construction on a uniform grid over the move (the planner's: at least
//! 201 nodes, one every 50 ms, at most [`MAX_PHASE_NODES`]), each cell by 4-point
//! Gauss-Legendre, exact to rounding for this smooth omega; between nodes it is integrated the
//! same way, and it is inverted by interpolation and three Newton steps (Phi' = omega).

use super::reference::{check_amplitudes, check_move, end_point, quintic_profile};
use crate::error::Error;
use crate::params::positive;
use crate::state::ActuatedReference;
use nalgebra::Vector3;

/// The most nodes of the phase table (a move of up to 204.8 s gets one every 50 ms).
pub const MAX_PHASE_NODES: usize = 4097;

/// The most impulses (ZVDD has four).
pub const MAX_SCHEDULED_IMPULSES: usize = 4;

/// numpy's `leggauss(4)` to the bit (its values, which differ from the exactly rounded ones by
/// a few units in the last place): nodes in ascending order and their weights.
const GAUSS_NODES: [f64; 4] = [
    -0.861_136_311_594_052_6,
    -0.339_981_043_584_856_26,
    0.339_981_043_584_856_26,
    0.861_136_311_594_052_6,
];
const GAUSS_WEIGHTS: [f64; 4] = [
    0.347_854_845_137_453_57,
    0.652_145_154_862_546_4,
    0.652_145_154_862_546_4,
    0.347_854_845_137_453_57,
];

/// The phase table's node count for a move of `duration` s: `max(201, floor(duration / 0.05) + 1)`,
/// at most [`MAX_PHASE_NODES`] (the Python planner's rule).
pub fn phase_nodes(duration: f64) -> usize {
    let wanted = libm::floor(duration / 0.05) + 1.0;
    if wanted >= MAX_PHASE_NODES as f64 {
        MAX_PHASE_NODES
    } else {
        (wanted as usize).max(201)
    }
}

/// A quintic move of x and y shaped by a ZV-family shaper whose spacing follows the rope length.
#[derive(Clone, Debug, PartialEq)]
pub struct RopeScheduledQuintic {
    start: [f64; 3],
    span: [f64; 3],
    duration: f64,
    start_time: f64,
    gravity: f64,
    amplitudes: [f64; MAX_SCHEDULED_IMPULSES],
    impulses: usize,
    /// pi / sqrt(1 - zeta^2): the phase between two copies.
    half_period: f64,
    /// Whether x and y are shaped (the hoist never is).
    shaped: [bool; 2],
    nodes: usize,
    /// The grid step, s.
    step: f64,
    /// omega at the start and at the end of the move (the phase's slope outside it), 1/s.
    omega_ends: [f64; 2],
    /// Phi at the grid's nodes (Phi = 0 at the start of the move).
    phase: [f64; MAX_PHASE_NODES],
}

impl RopeScheduledQuintic {
    /// The move from `start` to `target` ([x, y, l], m; both rope lengths > 0) over `duration` s
    /// from `start_time`, shaped on x and y (as marked in `shaped`) by the ZV-family amplitudes
    /// `amplitudes` (1 to 4, summing to 1 within 1e-12) with damping ratio `damping_ratio` (in
    /// [0, 1)), under gravity `gravity` (> 0).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        start: [f64; 3],
        target: [f64; 3],
        duration: f64,
        start_time: f64,
        gravity: f64,
        amplitudes: &[f64],
        damping_ratio: f64,
        shaped: [bool; 2],
    ) -> Result<Self, Error> {
        check_move(&start, &target, duration, start_time)?;
        positive("gravity", gravity, "must be finite and > 0 m/s^2")?;
        positive("rope length at the move's start", start[2], "must be > 0 m")?;
        positive("rope length at the move's target", target[2], "must be > 0 m")?;
        if !(0.0..1.0).contains(&damping_ratio) {
            return Err(Error::InvalidParameter {
                name: "shaper damping ratio",
                value: damping_ratio,
                allowed: "must be in [0, 1)",
            });
        }
        let n = amplitudes.len();
        if n == 0 || n > MAX_SCHEDULED_IMPULSES {
            return Err(Error::InvalidParameter {
                name: "scheduled shaper impulses",
                value: n as f64,
                allowed: "a ZV-family shaper has 1 to 4 impulses",
            });
        }
        check_amplitudes(amplitudes)?;
        let mut a = [0.0; MAX_SCHEDULED_IMPULSES];
        for (slot, v) in a.iter_mut().zip(amplitudes) {
            *slot = *v;
        }
        let nodes = phase_nodes(duration);
        let mut q = RopeScheduledQuintic {
            start,
            span: [target[0] - start[0], target[1] - start[1], target[2] - start[2]],
            duration,
            start_time,
            gravity,
            amplitudes: a,
            impulses: n,
            half_period: core::f64::consts::PI / libm::sqrt(1.0 - damping_ratio * damping_ratio),
            shaped,
            nodes,
            step: duration / (nodes - 1) as f64,
            omega_ends: [0.0; 2],
            phase: [0.0; MAX_PHASE_NODES],
        };
        q.omega_ends = [q.omega(start_time).0, q.omega(start_time + duration).0];
        let mut phase = 0.0;
        for k in 1..nodes {
            phase += q.integral(q.node(k - 1), q.node(k));
            if let Some(slot) = q.phase.get_mut(k) {
                *slot = phase;
            }
        }
        Ok(q)
    }

    /// Grid node k (numpy's `linspace`: `start + k step`, the last one the end exactly).
    #[inline]
    fn node(&self, k: usize) -> f64 {
        if k + 1 >= self.nodes {
            self.start_time + self.duration
        } else {
            k as f64 * self.step + self.start_time
        }
    }

    #[inline]
    fn phase_node(&self, k: usize) -> f64 {
        self.phase.get(k).copied().unwrap_or(0.0)
    }

    /// omega = sqrt(g / l0) and its rate -omega l0' / (2 l0) at t.
    #[inline]
    fn omega(&self, t: f64) -> (f64, f64) {
        let [p, dp, _] = quintic_profile(t, self.start_time, self.duration);
        let (l, dl) = (self.start[2] + self.span[2] * p, self.span[2] * dp);
        let w = libm::sqrt(self.gravity / l);
        (w, -0.5 * w * dl / l)
    }

    /// int_a^b omega by 4-point Gauss-Legendre.
    #[inline]
    fn integral(&self, a: f64, b: f64) -> f64 {
        let half = 0.5 * (b - a);
        let mid = 0.5 * (b + a);
        let mut total = 0.0;
        for (x, w) in GAUSS_NODES.iter().zip(&GAUSS_WEIGHTS) {
            total += w * self.omega(mid + half * x).0;
        }
        half * total
    }

    /// The cell k with `node(k) <= t < node(k + 1)`, for t within the move (the last cell for its end).
    #[inline]
    fn cell(&self, t: f64) -> usize {
        let guess = libm::floor((t - self.start_time) / self.step);
        let mut k = if guess <= 0.0 {
            0
        } else {
            (guess as usize).min(self.nodes - 2)
        };
        // Rounding of the division can put the guess one off: settle it against the nodes.
        while k > 0 && self.node(k) > t {
            k -= 1;
        }
        while k + 2 < self.nodes && self.node(k + 1) <= t {
            k += 1;
        }
        k
    }

    fn end_time_of_move(&self) -> f64 {
        self.start_time + self.duration
    }

    /// Phi(t), linear in t before and after the move.
    fn phase_at(&self, t: f64) -> f64 {
        let (t0, t1) = (self.start_time, self.end_time_of_move());
        let inside = t.clamp(t0, t1);
        let k = self.cell(inside);
        let phase = self.phase_node(k) + self.integral(self.node(k), inside);
        let [w0, w1] = self.omega_ends;
        phase + (t - t0).min(0.0) * w0 + (t - t1).max(0.0) * w1
    }

    /// Phi^-1: linear interpolation of the table as the first guess, then three Newton steps.
    fn time_at_phase(&self, phase: f64) -> f64 {
        let (t0, t1) = (self.start_time, self.end_time_of_move());
        let total = self.phase_node(self.nodes - 1);
        let [w0, w1] = self.omega_ends;
        if phase < 0.0 {
            return t0 + phase / w0;
        }
        if phase > total {
            return t1 + (phase - total) / w1;
        }
        // The last node with phase <= the given one (the table increases strictly: omega > 0).
        let (mut lo, mut hi) = (0, self.nodes - 1);
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if self.phase_node(mid) <= phase {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let (p0, p1) = (self.phase_node(lo), self.phase_node(hi));
        let (s0, s1) = (self.node(lo), self.node(hi));
        let mut s = if p1 > p0 {
            s0 + (phase - p0) * (s1 - s0) / (p1 - p0)
        } else {
            s0
        };
        for _ in 0..3 {
            s = (s - (self.phase_at(s) - phase) / self.omega(s).0).clamp(t0, t1);
        }
        s
    }

    /// Position, velocity and acceleration of [x, y, l] at time t.
    pub fn at(&self, t: f64) -> ActuatedReference {
        let (w_t, dw_t) = self.omega(t);
        let phase = self.phase_at(t);
        let mut shaped = [0.0; 3];
        for (i, a) in self.amplitudes.iter().take(self.impulses).enumerate() {
            // The first copy is the command itself (s_0 = t): no inversion needed.
            let s = if i == 0 {
                t
            } else {
                self.time_at_phase(phase - i as f64 * self.half_period)
            };
            let (w_s, dw_s) = self.omega(s);
            let ds = w_t / w_s;
            let dds = (dw_t - dw_s * ds * ds) / w_s;
            let [p, dp, ddp] = quintic_profile(s, self.start_time, self.duration);
            shaped[0] += a * p;
            shaped[1] += a * dp * ds;
            shaped[2] += a * (ddp * ds * ds + dp * dds);
        }
        let plain = quintic_profile(t, self.start_time, self.duration);
        let profile = |axis: usize| match self.shaped.get(axis) {
            Some(true) => shaped,
            _ => plain,
        };
        let axis = |i: usize| {
            let [p, dp, ddp] = profile(i);
            let (s0, d) = (
                self.start.get(i).copied().unwrap_or(0.0),
                self.span.get(i).copied().unwrap_or(0.0),
            );
            (s0 + d * p, d * dp, d * ddp)
        };
        let (x, y, l) = (axis(0), axis(1), axis(2));
        ActuatedReference {
            position: Vector3::new(x.0, y.0, l.0),
            velocity: Vector3::new(x.1, y.1, l.1),
            acceleration: Vector3::new(x.2, y.2, l.2),
        }
    }

    /// When the last copy of the command arrives, s.
    pub fn end_time(&self) -> f64 {
        let last = (self.impulses - 1) as f64 * self.half_period;
        self.time_at_phase(self.phase_node(self.nodes - 1) + last)
    }

    /// The move's target, [x, y, l].
    pub fn target(&self) -> [f64; 3] {
        end_point(&self.start, &self.span)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn zvd() -> [f64; 3] {
        [0.25, 0.5, 0.25]
    }

    #[test]
    fn at_a_constant_rope_length_it_is_the_fixed_shaper() {
        // l = 9 m throughout: omega = sqrt(g / 9), impulses pi / omega apart.
        let (g, l) = (9.81, 9.0);
        let q = RopeScheduledQuintic::new(
            [0.0, 0.0, l],
            [5.0, 10.0, l],
            15.0,
            0.0,
            g,
            &zvd(),
            0.0,
            [true, true],
        )
        .unwrap();
        let w = libm::sqrt(g / l);
        let gap = core::f64::consts::PI / w;
        let fixed = super::super::reference::ShapedQuintic::new(
            [0.0, 0.0, l],
            [5.0, 10.0, l],
            15.0,
            0.0,
            &zvd(),
            &[0.0, gap, 2.0 * gap],
            [true, true, false],
        )
        .unwrap();
        for k in 0..400 {
            let t = -1.0 + 0.05 * k as f64;
            let (a, b) = (q.at(t), fixed.at(t));
            assert!((a.position - b.position).amax() < 1e-12, "t = {t}");
            assert!((a.velocity - b.velocity).amax() < 1e-12, "t = {t}");
            assert!((a.acceleration - b.acceleration).amax() < 1e-11, "t = {t}");
        }
        assert!((q.end_time() - (15.0 + 2.0 * gap)).abs() < 1e-12);
    }

    #[test]
    fn velocity_and_acceleration_are_the_derivatives_of_position() {
        let q = RopeScheduledQuintic::new(
            [0.0, 0.0, 10.0],
            [5.0, 10.0, 6.0],
            15.0,
            0.5,
            9.81,
            &zvd(),
            0.02,
            [true; 2],
        )
        .unwrap();
        let eps = 1e-5;
        for t in [0.7, 4.0, 9.3, 13.0, 15.8, 17.5, 20.9] {
            let (m, p) = (q.at(t - eps), q.at(t + eps));
            let v = (p.position - m.position) / (2.0 * eps);
            let a = (p.velocity - m.velocity) / (2.0 * eps);
            // Central differences at 1e-5 s: about 1e-10 of rounding and truncation here.
            assert!((v - q.at(t).velocity).amax() < 1e-8, "t = {t}");
            assert!((a - q.at(t).acceleration).amax() < 1e-8, "t = {t}");
        }
        let end = q.at(q.end_time() + 1.0);
        assert!((end.position - Vector3::from(q.target())).amax() < 1e-12);
    }

    #[test]
    fn rejects_bad_moves_and_shapers() {
        let make = |l: f64, a: &[f64], zeta: f64| {
            RopeScheduledQuintic::new(
                [0.0, 0.0, l],
                [1.0, 1.0, 8.0],
                10.0,
                0.0,
                9.81,
                a,
                zeta,
                [true; 2],
            )
        };
        assert!(make(0.0, &zvd(), 0.0).is_err());
        assert!(make(10.0, &[0.5, 0.6], 0.0).is_err());
        assert!(make(10.0, &[0.2; 5], 0.0).is_err());
        assert!(make(10.0, &zvd(), 1.0).is_err());
        assert!(make(10.0, &zvd(), 0.0).is_ok());
        assert_eq!(phase_nodes(15.0), 301);
        assert_eq!(phase_nodes(1.0), 201);
        assert_eq!(phase_nodes(1e6), MAX_PHASE_NODES);
    }
}
