//! The planned reference of the actuated axes, generated at any time: the rest-to-rest
//! quintic of eqs. (11)-(15) convolved with an input shaper's impulses, eq. (19).
//!
//! ```text
//! p(s)   = 10 s^3 - 15 s^4 + 6 s^5,   s = clamp((t - t_start) / T, 0, 1)
//! p'(t)  = 30 s^2 (1 - s)^2 / T,      p''(t) = 60 s (1 - s)(1 - 2 s) / T^2
//! P(t)   = sum_i A_i p(t - t_i)        (sum A_i = 1; an unshaped axis uses p itself)
//! q_ref  = q_start + (q_target - q_start) P,  and the same for the derivatives.
//! ```
//!
//! The arithmetic is written in the order of the Python planner
//! (`offshore_crane.trajectory.ShapedReference.sample`), so the two agree to the last bit
//! where numpy's and Rust's floating-point operations do.

use crate::error::Error;
use crate::state::{check_finite, ActuatedReference};
use nalgebra::Vector3;

/// The normalized rest-to-rest profile (p, p', p'') at time t of a move over `duration` s from
/// `start_time` (0 before, 1 after).
#[inline]
pub(crate) fn quintic_profile(t: f64, start_time: f64, duration: f64) -> [f64; 3] {
    let big_t = duration;
    let s = normalized_time(t, start_time, duration);
    let s2 = s * s;
    let r = 1.0 - s;
    [
        s2 * s * (10.0 - 15.0 * s + 6.0 * s2),
        (30.0 / big_t) * s2 * r * r,
        (60.0 / (big_t * big_t)) * s * r * (1.0 - 2.0 * s),
    ]
}

/// The move's progress `(t - start_time) / duration`, clamped to [0, 1]: the profile depends on
/// t through this alone.
#[inline]
fn normalized_time(t: f64, start_time: f64, duration: f64) -> f64 {
    ((t - start_time) / duration).clamp(0.0, 1.0)
}

/// The next number above x (`f64::next_up`, which is newer than this crate's Rust 1.80).
fn next_up(x: f64) -> f64 {
    if x.is_nan() || x == f64::INFINITY {
        x
    } else if x == 0.0 {
        f64::from_bits(1)
    } else if x > 0.0 {
        f64::from_bits(x.to_bits() + 1)
    } else {
        f64::from_bits(x.to_bits() - 1)
    }
}

/// The next number below x.
fn next_down(x: f64) -> f64 {
    -next_up(-x)
}

/// The most impulses a shaper may have (ZVDD has four; a convolution of two shapers nine).
pub const MAX_IMPULSES: usize = 16;

/// A quintic move shaped by up to [`MAX_IMPULSES`] impulses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShapedQuintic {
    start: [f64; 3],
    span: [f64; 3],
    duration: f64,
    start_time: f64,
    amplitudes: [f64; MAX_IMPULSES],
    times: [f64; MAX_IMPULSES],
    impulses: usize,
    shaped: [bool; 3],
    /// From this time on every copy of the move has arrived (each one's normalized time is
    /// exactly 1, and stays 1 at later times: the operations are monotone in t), so the
    /// reference is `settled`, to the bit; infinite if no such time was found.
    settled_from: f64,
    /// The reference at `settled_from`, computed as at any other time.
    settled: ActuatedReference,
}

impl ShapedQuintic {
    /// The paper's Fig. 5 move, (0, 0, 10) m to (5, 10, 8) m over `duration` s from t = 0,
    /// shaped on every axis by a ZVD shaper of period `period` s (impulses 1/4, 1/2, 1/4 at
    /// 0, T/2 and T, undamped): the move of the examples, the benchmarks and the tests.
    pub fn fig5(duration: f64, period: f64) -> Result<Self, Error> {
        Self::new(
            [0.0, 0.0, 10.0],
            [5.0, 10.0, 8.0],
            duration,
            0.0,
            &[0.25, 0.5, 0.25],
            &[0.0, period / 2.0, period],
            [true; 3],
        )
    }

    /// The move from `start` to `target` ([x, y, l], m) over `duration` s from `start_time`,
    /// shaped on the axes marked in `shaped` by the impulses `(amplitudes[i], times[i])`
    /// (amplitudes summing to 1 within 1e-12, times >= 0 and non-decreasing).
    pub fn new(
        start: [f64; 3],
        target: [f64; 3],
        duration: f64,
        start_time: f64,
        amplitudes: &[f64],
        times: &[f64],
        shaped: [bool; 3],
    ) -> Result<Self, Error> {
        check_move(&start, &target, duration, start_time)?;
        let n = amplitudes.len();
        if n == 0 || n > MAX_IMPULSES {
            return Err(Error::InvalidParameter {
                name: "shaper impulses",
                value: n as f64,
                allowed: "a shaper has 1 to 16 impulses",
            });
        }
        if times.len() != n {
            return Err(Error::LengthMismatch {
                name: "shaper impulse times",
                expected: n,
                found: times.len(),
            });
        }
        check_amplitudes(amplitudes)?;
        check_finite("shaper impulse times", times)?;
        let mut previous = 0.0;
        for &t in times {
            if t < previous {
                return Err(Error::InvalidParameter {
                    name: "shaper impulse time",
                    value: t,
                    allowed: "impulse times must be >= 0 and non-decreasing",
                });
            }
            previous = t;
        }
        let mut a = [0.0; MAX_IMPULSES];
        let mut ts = [0.0; MAX_IMPULSES];
        for i in 0..n {
            // i < n <= MAX_IMPULSES, and both inputs have n entries.
            if let (Some(slot), Some(v)) = (a.get_mut(i), amplitudes.get(i)) {
                *slot = *v;
            }
            if let (Some(slot), Some(v)) = (ts.get_mut(i), times.get(i)) {
                *slot = *v;
            }
        }
        let span = [target[0] - start[0], target[1] - start[1], target[2] - start[2]];
        let mut q = ShapedQuintic {
            start,
            span,
            duration,
            start_time,
            amplitudes: a,
            times: ts,
            impulses: n,
            shaped,
            settled_from: f64::INFINITY,
            settled: ActuatedReference::default(),
        };
        q.settled_from = q.arrival();
        q.settled = q.evaluate(q.settled_from);
        Ok(q)
    }

    /// The first time from which every copy's normalized time is 1 (the plain move's too: its
    /// time is never behind a shifted copy's), searched from `end_time` by single ulps, up until
    /// it holds and then down while it still does; infinite if 64 ulps up do not reach it
    /// (rounding moves it by one or two).
    fn arrival(&self) -> f64 {
        let arrived = |t: f64| {
            self.times
                .iter()
                .take(self.impulses)
                .chain(core::iter::once(&0.0))
                .all(|ti| normalized_time(t - ti, self.start_time, self.duration) == 1.0)
        };
        let mut t = self.end_time();
        for _ in 0..64 {
            if arrived(t) {
                for _ in 0..64 {
                    if !arrived(next_down(t)) {
                        break;
                    }
                    t = next_down(t);
                }
                return t;
            }
            t = next_up(t);
        }
        f64::INFINITY
    }

    /// The normalized profile (p, p', p'') at time t.
    #[inline]
    fn profile(&self, t: f64) -> [f64; 3] {
        quintic_profile(t, self.start_time, self.duration)
    }

    /// Position, velocity and acceleration of [x, y, l] at time t.
    #[inline]
    pub fn at(&self, t: f64) -> ActuatedReference {
        // After the move the sum below is the same at every time: kept, not summed again.
        if t >= self.settled_from {
            self.settled
        } else {
            self.evaluate(t)
        }
    }

    /// [`ShapedQuintic::at`], summed over the impulses.
    #[inline]
    fn evaluate(&self, t: f64) -> ActuatedReference {
        let mut shaped = [0.0; 3];
        for (a, ti) in self.amplitudes.iter().zip(&self.times).take(self.impulses) {
            let p = self.profile(t - ti);
            for (acc, part) in shaped.iter_mut().zip(p) {
                *acc += a * part;
            }
        }
        let plain = if self.shaped.iter().all(|&s| s) {
            shaped
        } else {
            self.profile(t)
        };
        let mut position = [0.0; 3];
        let mut velocity = [0.0; 3];
        let mut acceleration = [0.0; 3];
        let axes = position.iter_mut().zip(&mut velocity).zip(&mut acceleration);
        for (((pos, vel), acc), ((s0, d), on)) in
            axes.zip(self.start.iter().zip(&self.span).zip(&self.shaped))
        {
            let [p, dp, ddp] = if *on { shaped } else { plain };
            *pos = s0 + d * p;
            *vel = d * dp;
            *acc = d * ddp;
        }
        ActuatedReference {
            position: Vector3::from(position),
            velocity: Vector3::from(velocity),
            acceleration: Vector3::from(acceleration),
        }
    }

    /// When the last shaped copy of the move arrives, s.
    pub fn end_time(&self) -> f64 {
        let last = self
            .times
            .get(self.impulses.saturating_sub(1))
            .copied()
            .unwrap_or(0.0);
        self.start_time + self.duration + last
    }

    /// The move's target, [x, y, l].
    pub fn target(&self) -> [f64; 3] {
        end_point(&self.start, &self.span)
    }
}

/// Checks a move's end points (finite), duration (> 0) and start time (finite).
pub(crate) fn check_move(
    start: &[f64; 3],
    target: &[f64; 3],
    duration: f64,
    start_time: f64,
) -> Result<(), Error> {
    check_finite("move start", start)?;
    check_finite("move target", target)?;
    crate::params::positive("move duration", duration, "must be finite and > 0 s")?;
    check_finite("move start time", &[start_time])
}

/// Checks a shaper's amplitudes: finite, summing to 1 within 1e-12.
pub(crate) fn check_amplitudes(amplitudes: &[f64]) -> Result<(), Error> {
    check_finite("shaper amplitudes", amplitudes)?;
    let total: f64 = amplitudes.iter().sum();
    if (total - 1.0).abs() > 1e-12 {
        return Err(Error::InvalidParameter {
            name: "sum of shaper amplitudes",
            value: total,
            allowed: "the amplitudes must sum to 1",
        });
    }
    Ok(())
}

/// `start + span`, the move's target.
pub(crate) fn end_point(start: &[f64; 3], span: &[f64; 3]) -> [f64; 3] {
    [start[0] + span[0], start[1] + span[1], start[2] + span[2]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unshaped_move_meets_its_boundary_conditions() {
        let q = ShapedQuintic::new(
            [0.0, 0.0, 10.0],
            [5.0, 10.0, 8.0],
            15.0,
            1.0,
            &[1.0],
            &[0.0],
            [true; 3],
        )
        .unwrap();
        let a = q.at(1.0);
        let b = q.at(16.0);
        assert_eq!(a.position, Vector3::new(0.0, 0.0, 10.0));
        assert!((b.position - Vector3::new(5.0, 10.0, 8.0)).norm() < 1e-15);
        assert!(
            a.velocity.norm() + b.velocity.norm() + a.acceleration.norm() + b.acceleration.norm() < 1e-15
        );
        // Halfway: p = 1/2, p' = 30/16 / T, p'' = 0.
        let m = q.at(8.5);
        assert!((m.position.x - 2.5).abs() < 1e-14);
        assert!((m.velocity.y - 10.0 * 30.0 / 16.0 / 15.0).abs() < 1e-14);
        assert!(m.acceleration.norm() < 1e-14);
    }

    #[test]
    fn velocity_and_acceleration_are_the_derivatives_of_position() {
        let q = ShapedQuintic::new(
            [0.0, 0.0, 10.0],
            [5.0, 10.0, 8.0],
            15.0,
            0.0,
            &[0.25, 0.5, 0.25],
            &[0.0, 3.1, 6.2],
            [true, true, false],
        )
        .unwrap();
        let eps = 1e-5;
        for t in [0.7, 4.0, 9.3, 13.0, 17.5, 20.9] {
            let (m, p) = (q.at(t - eps), q.at(t + eps));
            let v = (p.position - m.position) / (2.0 * eps);
            let a = (p.velocity - m.velocity) / (2.0 * eps);
            assert!((v - q.at(t).velocity).norm() < 1e-8, "t = {t}");
            assert!((a - q.at(t).acceleration).norm() < 1e-8, "t = {t}");
        }
        assert!((q.end_time() - 21.2).abs() < 1e-12);
    }

    /// The reference kept for after the move is the sum's own, to the bit, at every later time,
    /// and it is not used before: around the arrival (by ulps and by steps), far after it, for
    /// moves starting late and with impulse times that do not add up exactly.
    #[test]
    fn the_settled_reference_is_the_sums_to_the_bit() {
        let bits =
            |r: ActuatedReference| [r.position, r.velocity, r.acceleration].map(|v| v.map(f64::to_bits));
        for (start_time, times) in [
            (0.0, [0.0, 3.0, 6.0]),
            (0.1, [0.0, 0.3, 0.7]),
            (1e4 + 0.3, [0.1, 1.0 / 3.0, 2.0 / 3.0]),
        ] {
            let q = ShapedQuintic::new(
                [0.0, 0.0, 10.0],
                [5.0, 10.0, 8.0],
                15.0,
                start_time,
                &[0.25, 0.5, 0.25],
                &times,
                [true, false, true],
            )
            .unwrap();
            let from = q.settled_from;
            assert!(from.is_finite() && (from - q.end_time()).abs() <= 4.0 * f64::EPSILON * from.abs());
            let same = |t: f64| {
                assert_eq!(
                    bits(q.at(t)),
                    bits(q.evaluate(t)),
                    "t = {t:e}, settled from {from:e}"
                );
            };
            let mut t = from;
            for _ in 0..8 {
                t = next_down(t);
            }
            for _ in 0..16 {
                same(t);
                t = next_up(t);
            }
            (0..2000).for_each(|k| same(from - 1.0 + k as f64 * 1e-3));
            [from + 1e6, 1e300, f64::MAX, f64::INFINITY]
                .into_iter()
                .for_each(same);
            // One ulp before, a copy is still moving (the first such time was found): its
            // velocity is not yet exactly zero there.
            assert_ne!(bits(q.evaluate(next_down(from))), bits(q.settled));
        }
    }

    /// The ulp steps are the standard library's (newer than the crate's minimum Rust).
    #[test]
    #[allow(clippy::incompatible_msrv)]
    fn next_up_and_down_are_std_s() {
        for x in [
            0.0,
            -0.0,
            f64::from_bits(1),
            -f64::from_bits(1),
            f64::MIN_POSITIVE,
            1.0,
            -1.0,
            21.0,
            f64::MAX,
            -f64::MAX,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            assert_eq!(next_up(x).to_bits(), x.next_up().to_bits(), "{x:e}");
            assert_eq!(next_down(x).to_bits(), x.next_down().to_bits(), "{x:e}");
        }
    }

    #[test]
    fn rejects_bad_shapers() {
        let make = |a: &[f64], t: &[f64]| ShapedQuintic::new([0.0; 3], [1.0; 3], 1.0, 0.0, a, t, [true; 3]);
        assert!(make(&[0.5, 0.6], &[0.0, 1.0]).is_err());
        assert!(make(&[0.5, 0.5], &[1.0, 0.5]).is_err());
        assert!(make(&[0.5, 0.5], &[0.0]).is_err());
        assert!(make(&[], &[]).is_err());
        assert!(ShapedQuintic::new([0.0; 3], [1.0; 3], 0.0, 0.0, &[1.0], &[0.0], [true; 3]).is_err());
    }
}
