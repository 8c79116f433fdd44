//! A measured ship-motion record as the loop reads it: samples of heave, roll and pitch with
//! their first and second derivatives at increasing times, interpolated at any time between.
//!
//! On `[t_i, t_{i+1}]`, with `s = (t - t_i) / h`:
//!
//! ```text
//! f   = cubic Hermite on (f, f')   at both ends
//! f'  = cubic Hermite on (f', f'') at both ends
//! f'' = linear between f''_i and f''_{i+1}
//! ```
//!
//! A cubic spline with knots at the sample times (what `offshore_crane.sea` fits to a measured
//! record) is cubic, its rate quadratic and its acceleration linear on each interval, so this
//! reproduces it exactly (to rounding): the record's own smooth motion, with the derivatives
//! it comes with, at the loop's stage times.

use crate::error::Error;
use crate::ship::ShipMotion;

/// Samples of the ship's motion at strictly increasing times.
#[derive(Clone, Copy, Debug)]
pub struct ShipRecord<'a> {
    times: &'a [f64],
    rows: &'a [ShipMotion],
    /// The interval of the last time asked for (a forward sweep finds the next one at once).
    interval: usize,
}

#[inline]
fn cubic_hermite(y0: f64, d0: f64, y1: f64, d1: f64, h: f64, s: f64) -> f64 {
    let s2 = s * s;
    let s3 = s2 * s;
    (2.0 * s3 - 3.0 * s2 + 1.0) * y0
        + (s3 - 2.0 * s2 + s) * h * d0
        + (3.0 * s2 - 2.0 * s3) * y1
        + (s3 - s2) * h * d1
}

impl<'a> ShipRecord<'a> {
    /// Checks at least two samples, strictly increasing finite times and finite rows.
    pub fn new(times: &'a [f64], rows: &'a [ShipMotion]) -> Result<Self, Error> {
        if times.len() < 2 || rows.len() != times.len() {
            return Err(Error::LengthMismatch {
                name: "ship record",
                expected: times.len().max(2),
                found: rows.len(),
            });
        }
        crate::state::check_finite("ship record times", times)?;
        if let Some(w) = times.windows(2).find(|w| matches!(w, [a, b] if b <= a)) {
            return Err(Error::InvalidParameter {
                name: "ship record time",
                value: w.get(1).copied().unwrap_or(f64::NAN),
                allowed: "record times must be strictly increasing",
            });
        }
        rows.iter().try_for_each(ShipMotion::validate)?;
        Ok(ShipRecord {
            times,
            rows,
            interval: 0,
        })
    }

    /// The interval the record last read: a hint for the next time, to [`resume`](ShipRecord::resume)
    /// it by (as a harmonic cursor resumes from its storage between calls of a stepped episode).
    pub fn state(&self) -> usize {
        self.interval
    }

    /// A record that [`ShipRecord::new`] accepted before (the same times and rows), resumed
    /// at the interval [`state`](ShipRecord::state) gave, without checking every sample again.
    /// The interval is only a starting guess: [`ShipRecord::at`] searches again if it is wrong.
    pub fn resume(times: &'a [f64], rows: &'a [ShipMotion], interval: usize) -> Self {
        ShipRecord {
            times,
            rows,
            interval,
        }
    }

    /// Checks that the record covers `[start, end]` (nothing is extrapolated).
    pub fn check(&self, start: f64, end: f64) -> Result<(), Error> {
        let (first, last) = (self.times.first().copied(), self.times.last().copied());
        // A nanosecond, or a few units in the last place where times are large.
        let slack = |t: f64| 1e-9_f64.max(4.0 * f64::EPSILON * t.abs());
        match (first, last) {
            (Some(a), _) if a > start + slack(start) => Err(Error::InvalidParameter {
                name: "ship record start",
                value: a,
                allowed: "the record must cover the run (it starts after the run does)",
            }),
            (_, Some(b)) if b < end - slack(end) => Err(Error::InvalidParameter {
                name: "ship record end",
                value: b,
                allowed: "the record must cover the run (it ends before the run does)",
            }),
            _ => Ok(()),
        }
    }

    /// The motion at time t (clamped to the record's span, which [`ShipRecord::check`] makes
    /// the run's).
    pub fn at(&mut self, t: f64) -> ShipMotion {
        let n = self.times.len();
        let starts_after = |i: usize| self.times.get(i).is_some_and(|&x| x > t);
        if starts_after(self.interval) || !starts_after(self.interval + 1) {
            // partition_point: the first index whose time is > t; the interval starts before it.
            self.interval = self
                .times
                .partition_point(|&x| x <= t)
                .saturating_sub(1)
                .min(n.saturating_sub(2));
        }
        let i = self.interval;
        let (Some(&t0), Some(&t1), Some(a), Some(b)) = (
            self.times.get(i),
            self.times.get(i + 1),
            self.rows.get(i),
            self.rows.get(i + 1),
        ) else {
            return self.rows.first().copied().unwrap_or(ShipMotion::STILL);
        };
        let h = t1 - t0;
        let s = ((t - t0) / h).clamp(0.0, 1.0);
        let [a0, a1, a2, a3, a4, a5, a6, a7, a8] = a.to_array();
        let [b0, b1, b2, b3, b4, b5, b6, b7, b8] = b.to_array();
        let dof = |y0: f64, d0: f64, dd0: f64, y1: f64, d1: f64, dd1: f64| {
            [
                cubic_hermite(y0, d0, y1, d1, h, s),
                cubic_hermite(d0, dd0, d1, dd1, h, s),
                (1.0 - s) * dd0 + s * dd1,
            ]
        };
        let [z, dz, ddz] = dof(a0, a1, a2, b0, b1, b2);
        let [p, dp, ddp] = dof(a3, a4, a5, b3, b4, b5);
        let [q, dq, ddq] = dof(a6, a7, a8, b6, b7, b8);
        ShipMotion::from_array([z, dz, ddz, p, dp, ddp, q, dq, ddq])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cubic_is_reproduced_exactly() {
        // z = t^3 - 2 t, on uneven samples; its rate and acceleration are exact too.
        let times = [0.0, 0.3, 1.0, 1.1, 2.5];
        let rows = times.map(|t: f64| ShipMotion {
            heave: t * t * t - 2.0 * t,
            heave_rate: 3.0 * t * t - 2.0,
            heave_acceleration: 6.0 * t,
            ..ShipMotion::STILL
        });
        let mut r = ShipRecord::new(&times, &rows).unwrap();
        for t in [2.4, 0.05, 0.7, 1.05, 2.5, 0.0, 1.9] {
            let m = r.at(t);
            assert!((m.heave - (t * t * t - 2.0 * t)).abs() < 1e-14, "t = {t}");
            assert!((m.heave_rate - (3.0 * t * t - 2.0)).abs() < 1e-13, "t = {t}");
            assert!((m.heave_acceleration - 6.0 * t).abs() < 1e-13, "t = {t}");
        }
        assert!(r.check(0.0, 2.5).is_ok());
        assert!(r.check(0.0, 2.6).is_err());
        assert!(ShipRecord::new(&[0.0, 0.0], &rows[..2]).is_err());
    }
}
