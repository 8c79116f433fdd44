//! Sums of sinusoids with analytic derivatives, evaluated at any time: the ship's motion in
//! an irregular sea (heave, roll and pitch through the vessel's RAOs) and wind gusts.
//!
//! Each channel c (heave, roll, pitch; or a gust's speed) is
//!
//! ```text
//! f_c(t)       = Re sum_j a_cj e^{i w_j t}
//! f_c^(n)(t)   = Re sum_j (i w_j)^n a_cj e^{i w_j t}
//! ```
//!
//! with complex weights `a_cj = RAO_c(w_j) A_j e^{i eps_j}` and (encounter) frequencies w_j,
//! which may be negative (a ship overtaking following waves).
//!
//! Summing every component at every RK4 stage costs some 7000 flops a sample for 200
//! components and three channels. The motion is smooth on the scale of the step (periods of
//! seconds), so the sum is evaluated only at nodes `t_m = m h` a few ms apart, with its first
//! four derivatives, and each of `f`, `f'` and `f''` is interpolated between two nodes by the
//! quintic Hermite polynomial on its own value and first two derivatives (so `f` uses `f, f',
//! f''`, `f'` uses `f', f'', f'''` and `f''` uses `f'', f''', f''''` at both ends).
//!
//! Error bound: the quintic Hermite interpolant on [t_m, t_m + h] of a smooth g has
//! `|g - p| <= max|g^(6)| (h/2)^6 / 6!`. For `g = f^(n)`, `max|g^(6)| <= W^6 sum_j |a_j| |w_j|^n`
//! with `W = max |w_j|`, so the error relative to the channel's scale `sum_j |a_j| |w_j|^n` is at
//! most `(W h / 2)^6 / 720`. The spacing is `h = min(20 ms, KAPPA / W)` with KAPPA = 0.08, which
//! bounds it by 5.3e-12 (`docs/sea.md` gives the measured error: about 1e-12 of the amplitude
//! over a 3 h record).
//!
//! The phasors `e^{i w_j t_m}` are advanced from node to node by one complex multiplication
//! with `e^{i w_j h}`, and recomputed directly (libm's sine and cosine, the same on every
//! machine) at every RESYNC-th node, so that rounding cannot accumulate. The phasor at node m is
//! always computed the same way (directly at the last multiple of RESYNC, then rotated), so the
//! values do not depend on the order in which times are asked for: a run is a pure function of
//! its description, bit for bit.

use crate::error::Error;

/// The node spacing's constant: h = KAPPA / max |w| (see the module docs).
pub const KAPPA: f64 = 0.08;

/// The largest node spacing, s.
pub const MAX_SPACING: f64 = 0.02;

/// Nodes between direct evaluations of the phasors.
pub const RESYNC: i64 = 64;

/// One sinusoid of a harmonic sum with `C` channels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Harmonic<const C: usize> {
    /// Angular frequency w, rad/s (may be negative).
    pub omega: f64,
    /// The complex weight a_c of each channel, as `[re, im]`.
    pub weight: [[f64; 2]; C],
}

/// A harmonic sum's components with the node spacing that their highest frequency requires,
/// validated. Borrowed: the components live wherever the caller keeps them (a `Vec` on the
/// desktop, a static array in firmware).
#[derive(Clone, Copy, Debug)]
pub struct HarmonicSum<'a, const C: usize> {
    components: &'a [Harmonic<C>],
    spacing: f64,
}

impl<'a, const C: usize> HarmonicSum<'a, C> {
    /// Checks that every frequency and weight is finite.
    pub fn new(components: &'a [Harmonic<C>]) -> Result<Self, Error> {
        let mut highest: f64 = 0.0;
        for h in components {
            if !h.omega.is_finite() {
                return Err(Error::InvalidParameter {
                    name: "harmonic frequency",
                    value: h.omega,
                    allowed: "every frequency must be finite (rad/s)",
                });
            }
            for w in h.weight.iter().flatten() {
                if !w.is_finite() {
                    return Err(Error::InvalidParameter {
                        name: "harmonic weight",
                        value: *w,
                        allowed: "every weight must be finite",
                    });
                }
            }
            highest = highest.max(h.omega.abs());
        }
        let spacing = if highest > 0.0 {
            (KAPPA / highest).min(MAX_SPACING)
        } else {
            MAX_SPACING
        };
        Ok(HarmonicSum { components, spacing })
    }

    /// The components.
    pub fn components(&self) -> &'a [Harmonic<C>] {
        self.components
    }

    /// The node spacing h, s.
    pub fn spacing(&self) -> f64 {
        self.spacing
    }

    /// `f_c^(n)(t)` for n = 0..=4 summed directly (no interpolation), with the phasor from
    /// libm's sine and cosine of `w t`. The reference the interpolation is tested against.
    pub fn direct(&self, t: f64) -> [[f64; 5]; C] {
        let mut out = [[0.0; 5]; C];
        for h in self.components {
            let (s, c) = libm::sincos(h.omega * t);
            accumulate(&mut out, h, [c, s]);
        }
        out
    }
}

/// Adds one component's contribution to the derivatives 0..=4 of every channel:
/// `Re((i w)^n a z)` with `a z = u + i v` is `u, -w v, -w^2 u, w^3 v, w^4 u`.
#[inline]
fn accumulate<const C: usize>(out: &mut [[f64; 5]; C], h: &Harmonic<C>, [zr, zi]: [f64; 2]) {
    let w = h.omega;
    let w2 = w * w;
    for (channel, [ar, ai]) in out.iter_mut().zip(h.weight) {
        let u = ar * zr - ai * zi;
        let v = ar * zi + ai * zr;
        channel[0] += u;
        channel[1] -= w * v;
        channel[2] -= w2 * u;
        channel[3] += w2 * w * v;
        channel[4] += w2 * w2 * u;
    }
}

/// The quintic `p(s) = sum_k c_k s^k`, s in [0, 1], that matches value, first and second
/// derivative (with respect to t = t_m + s h) at both ends of a node interval.
#[inline]
fn hermite(y0: [f64; 3], y1: [f64; 3], h: f64) -> [f64; 6] {
    let (a0, a1, a2) = (y0[0], h * y0[1], 0.5 * h * h * y0[2]);
    // The remainders the cubic, quartic and quintic terms must supply at s = 1.
    let d0 = y1[0] - a0 - a1 - a2;
    let d1 = h * y1[1] - a1 - 2.0 * a2;
    let d2 = h * h * y1[2] - 2.0 * a2;
    [
        a0,
        a1,
        a2,
        10.0 * d0 - 4.0 * d1 + 0.5 * d2,
        -15.0 * d0 + 7.0 * d1 - d2,
        6.0 * d0 - 3.0 * d1 + 0.5 * d2,
    ]
}

#[inline]
fn horner(c: &[f64; 6], s: f64) -> f64 {
    ((((c[5] * s + c[4]) * s + c[3]) * s + c[2]) * s + c[1]) * s + c[0]
}

/// Storage for one component's phasor in a [`HarmonicCursor`]: `e^{i w t_m}` at the current
/// node and the rotation `e^{i w h}` to the next, as `[re, im, re, im]`.
pub type PhasorSlot = [f64; 4];

/// A [`HarmonicCursor`] put away: its node spacing, the node its phasors are at and the
/// polynomials of its current interval (the phasors stay in their storage).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CursorState<const C: usize> {
    spacing: f64,
    phasor_node: Option<i64>,
    interval: Option<i64>,
    right: [[f64; 5]; C],
    polynomials: [[[f64; 6]; 3]; C],
}

/// Evaluates a [`HarmonicSum`] at a sequence of times, interpolating between nodes.
///
/// It keeps the phasors of the last node it computed in caller-provided storage (one
/// [`PhasorSlot`] per component) and the interpolating polynomials of the current node interval,
/// so a forward sweep costs one node evaluation per h and a few Horner steps per time.
#[derive(Debug)]
pub struct HarmonicCursor<'a, const C: usize> {
    sum: HarmonicSum<'a, C>,
    phasors: &'a mut [PhasorSlot],
    /// The node the phasors are at (None before the first).
    phasor_node: Option<i64>,
    /// The left node of the interval whose polynomials are held.
    interval: Option<i64>,
    /// Derivatives 0..=4 at the interval's right node, kept for the next interval.
    right: [[f64; 5]; C],
    /// Per channel, the quintics of f, f' and f'' over the interval.
    polynomials: [[[f64; 6]; 3]; C],
}

impl<'a, const C: usize> HarmonicCursor<'a, C> {
    /// A cursor over `sum` with storage for its phasors (`phasors.len()` must equal the
    /// number of components).
    pub fn new(sum: HarmonicSum<'a, C>, phasors: &'a mut [PhasorSlot]) -> Result<Self, Error> {
        if phasors.len() != sum.components.len() {
            return Err(Error::LengthMismatch {
                name: "harmonic phasor storage",
                expected: sum.components.len(),
                found: phasors.len(),
            });
        }
        for (slot, c) in phasors.iter_mut().zip(sum.components) {
            let (s, co) = libm::sincos(c.omega * sum.spacing);
            *slot = [1.0, 0.0, co, s];
        }
        Ok(HarmonicCursor {
            sum,
            phasors,
            phasor_node: None,
            interval: None,
            right: [[0.0; 5]; C],
            polynomials: [[[0.0; 6]; 3]; C],
        })
    }

    /// The sum being evaluated.
    pub fn sum(&self) -> &HarmonicSum<'a, C> {
        &self.sum
    }

    /// What the cursor holds besides its storage, to [`resume`](HarmonicCursor::resume) it
    /// later (an environment stepped one control period per call keeps this between calls
    /// instead of a borrow of its own storage).
    pub fn state(&self) -> CursorState<C> {
        CursorState {
            spacing: self.sum.spacing,
            phasor_node: self.phasor_node,
            interval: self.interval,
            right: self.right,
            polynomials: self.polynomials,
        }
    }

    /// The cursor again, from the components and phasor storage it had when `state` was
    /// taken (the components were validated then; the storage must be the one it used,
    /// untouched meanwhile). It then gives, bit for bit, what the cursor would have given had
    /// it never been put away.
    pub fn resume(
        components: &'a [Harmonic<C>],
        phasors: &'a mut [PhasorSlot],
        state: CursorState<C>,
    ) -> Result<Self, Error> {
        if phasors.len() != components.len() {
            return Err(Error::LengthMismatch {
                name: "harmonic phasor storage",
                expected: components.len(),
                found: phasors.len(),
            });
        }
        Ok(HarmonicCursor {
            sum: HarmonicSum {
                components,
                spacing: state.spacing,
            },
            phasors,
            phasor_node: state.phasor_node,
            interval: state.interval,
            right: state.right,
            polynomials: state.polynomials,
        })
    }

    /// Moves the phasors to node m: directly at the last multiple of RESYNC at or before m,
    /// then one rotation per node (or just one rotation if they are at m - 1 already).
    fn phasors_at(&mut self, m: i64) {
        let h = self.sum.spacing;
        let base = m.div_euclid(RESYNC) * RESYNC;
        let from = match self.phasor_node {
            Some(p) if p < m && p >= base => p,
            _ => {
                let t = base as f64 * h;
                for (z, c) in self.phasors.iter_mut().zip(self.sum.components) {
                    let (s, co) = libm::sincos(c.omega * t);
                    z[0] = co;
                    z[1] = s;
                }
                base
            }
        };
        for _ in from..m {
            for z in self.phasors.iter_mut() {
                let [zr, zi, rr, ri] = *z;
                z[0] = zr * rr - zi * ri;
                z[1] = zr * ri + zi * rr;
            }
        }
        self.phasor_node = Some(m);
    }

    fn node(&mut self, m: i64) -> [[f64; 5]; C] {
        self.phasors_at(m);
        let mut out = [[0.0; 5]; C];
        for (z, c) in self.phasors.iter().zip(self.sum.components) {
            accumulate(&mut out, c, [z[0], z[1]]);
        }
        out
    }

    fn enter(&mut self, m: i64) {
        let left = match self.interval {
            Some(prev) if prev + 1 == m => self.right,
            _ => self.node(m),
        };
        let right = self.node(m + 1);
        let h = self.sum.spacing;
        for ((poly, l), r) in self.polynomials.iter_mut().zip(&left).zip(&right) {
            let [l0, l1, l2, l3, l4] = *l;
            let [r0, r1, r2, r3, r4] = *r;
            *poly = [
                hermite([l0, l1, l2], [r0, r1, r2], h),
                hermite([l1, l2, l3], [r1, r2, r3], h),
                hermite([l2, l3, l4], [r2, r3, r4], h),
            ];
        }
        self.right = right;
        self.interval = Some(m);
    }

    /// `[f, f', f'']` of every channel at time t (s, finite).
    pub fn at(&mut self, t: f64) -> Result<[[f64; 3]; C], Error> {
        if !t.is_finite() {
            return Err(Error::InvalidParameter {
                name: "time",
                value: t,
                allowed: "a harmonic sum is evaluated at finite times",
            });
        }
        if self.sum.components.is_empty() {
            return Ok([[0.0; 3]; C]);
        }
        let h = self.sum.spacing;
        let position = t / h;
        // |t| / h beyond 2^62 nodes cannot be indexed; no simulation reaches it.
        if position.abs() > 4.0e18 {
            return Err(Error::InvalidParameter {
                name: "time",
                value: t,
                allowed: "a harmonic sum is evaluated within |t| < 4e18 node spacings",
            });
        }
        let m = libm::floor(position) as i64;
        if self.interval != Some(m) {
            self.enter(m);
        }
        let s = position - m as f64;
        let mut out = [[0.0; 3]; C];
        for (o, poly) in out.iter_mut().zip(&self.polynomials) {
            // p is in s = (t - t_m) / h: d/dt = (1/h) d/ds is already folded into the data.
            *o = [horner(&poly[0], s), horner(&poly[1], s), horner(&poly[2], s)];
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sea() -> [Harmonic<3>; 40] {
        // A deterministic spread of frequencies 0.3..4.2 rad/s (one negative) and weights.
        core::array::from_fn(|j| {
            let x = j as f64;
            let sign = if j == 7 { -1.0 } else { 1.0 };
            Harmonic {
                omega: sign * (0.3 + 0.1 * x),
                weight: [
                    [0.1 * libm::cos(1.3 * x), 0.1 * libm::sin(1.3 * x)],
                    [0.01 * libm::cos(0.7 * x), -0.01 * libm::sin(2.1 * x)],
                    [0.005 * libm::sin(0.4 * x), 0.005 * libm::cos(0.9 * x)],
                ],
            }
        })
    }

    fn scale(components: &[Harmonic<3>], channel: usize, order: i32) -> f64 {
        components
            .iter()
            .map(|h| {
                libm::hypot(h.weight[channel][0], h.weight[channel][1])
                    * libm::pow(h.omega.abs(), order.into())
            })
            .sum()
    }

    #[test]
    fn interpolation_matches_the_direct_sum() {
        let comps = sea();
        let sum = HarmonicSum::new(&comps).unwrap();
        assert!((sum.spacing() - KAPPA / 4.2).abs() < 1e-12);
        let mut store = [[0.0; 4]; 40];
        let mut cursor = HarmonicCursor::new(sum, &mut store).unwrap();
        let mut worst: f64 = 0.0;
        for k in 0..20_000 {
            let t = -3.0 + k as f64 * 0.00731;
            let got = cursor.at(t).unwrap();
            let want = sum.direct(t);
            for c in 0..3 {
                for n in 0..3 {
                    let e = (got[c][n] - want[c][n]).abs() / scale(&comps, c, n as i32);
                    worst = worst.max(e);
                }
            }
        }
        // The bound of the module docs is (0.08 / 2)^6 / 720 = 5.7e-12; this set reaches ~3e-13.
        assert!(worst < 5.7e-12, "worst relative error {worst:e}");
    }

    #[test]
    fn values_do_not_depend_on_the_order_of_the_times() {
        let comps = sea();
        let sum = HarmonicSum::new(&comps).unwrap();
        let (mut a, mut b) = ([[0.0; 4]; 40], [[0.0; 4]; 40]);
        let mut forward = HarmonicCursor::new(sum, &mut a).unwrap();
        let times: [f64; 6] = [0.5, 1.7, 2.31, 2.32, 9.9, 10.0];
        let ahead: [[[f64; 3]; 3]; 6] = core::array::from_fn(|i| forward.at(times[i]).unwrap());
        let mut jumping = HarmonicCursor::new(sum, &mut b).unwrap();
        for i in [5usize, 0, 3, 1, 4, 2] {
            assert_eq!(jumping.at(times[i]).unwrap(), ahead[i]);
        }
    }

    #[test]
    fn a_resumed_cursor_continues_bit_for_bit() {
        let comps = sea();
        let sum = HarmonicSum::new(&comps).unwrap();
        let (mut a, mut b) = ([[0.0; 4]; 40], [[0.0; 4]; 40]);
        let mut straight = HarmonicCursor::new(sum, &mut a).unwrap();
        let mut state = HarmonicCursor::new(sum, &mut b).unwrap().state();
        for k in 0..3000 {
            let t = k as f64 * 0.0005;
            let mut resumed = HarmonicCursor::resume(&comps, &mut b, state).unwrap();
            assert_eq!(resumed.at(t).unwrap(), straight.at(t).unwrap(), "t = {t}");
            state = resumed.state();
        }
        assert!(HarmonicCursor::resume(&comps, &mut [[0.0; 4]; 3], state).is_err());
    }

    #[test]
    fn rejects_non_finite_components_and_times() {
        let mut comps = sea();
        comps[3].weight[1][0] = f64::NAN;
        assert!(matches!(
            HarmonicSum::new(&comps),
            Err(Error::InvalidParameter {
                name: "harmonic weight",
                ..
            })
        ));
        let comps = sea();
        let sum = HarmonicSum::new(&comps).unwrap();
        let mut store = [[0.0; 4]; 39];
        assert!(HarmonicCursor::new(sum, &mut store).is_err());
        let mut store = [[0.0; 4]; 40];
        let mut cursor = HarmonicCursor::new(sum, &mut store).unwrap();
        assert!(cursor.at(f64::INFINITY).is_err());
    }
}
