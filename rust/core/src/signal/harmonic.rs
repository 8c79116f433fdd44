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
//! seconds), so the sum is evaluated only at nodes `t_m = m h`, with its first ORDER + 2 = 7
//! derivatives, and each of `f`, `f'` and `f''` is interpolated between two nodes by the
//! Hermite polynomial of degree 2 ORDER + 1 = 11 on its own value and first ORDER = 5
//! derivatives at both ends (`f` uses `f .. f^(5)`, `f'` uses `f' .. f^(6)`, `f''` uses
//! `f'' .. f^(7)`).
//!
//! Error bound: the Hermite interpolant of degree 2K + 1 on [t_m, t_m + h] of a smooth g has
//! `|g - p| <= max|g^(2K+2)| (h/2)^(2K+2) / (2K+2)!`. For `g = f^(n)`,
//! `max|g^(12)| <= W^12 sum_j |a_j| |w_j|^n` with `W = max |w_j|`, so the error relative to the
//! channel's scale `sum_j |a_j| |w_j|^n` is at most `(W h / 2)^12 / 12!`. The spacing is
//! `h = min(1 s, KAPPA / W)` with KAPPA = 1.1, which bounds it by 1.6e-12 (`docs/runs.md` gives
//! the measured error).
//!
//! Why this order: a node costs about 90 instructions a component whatever the order, as long
//! as its derivatives fill whole pairs of vector lanes (ORDER + 3 = 8 here), and the spacing
//! that keeps the bound grows with the order. The quintic on three derivatives that this
//! replaced needed nodes 14 times closer (KAPPA = 0.08 for a bound of 5.7e-12), and its node
//! was 64 % of a closed-loop step at the 16.7 ms steps of `benches/compare.py`. A higher
//! order costs more at every evaluation (12 coefficients per polynomial here) for a node that
//! is already rare at 1 kHz.
//!
//! The phasors `e^{i w_j t_m}` are advanced from node to node by one complex multiplication
//! with `e^{i w_j h}`, and recomputed directly (libm's sine and cosine, the same on every
//! machine) at every RESYNC-th node, so that rounding cannot accumulate. The phasor at node m is
//! always computed the same way (directly at the last multiple of RESYNC, then rotated), so the
//! values do not depend on the order in which times are asked for: a run is a pure function of
//! its description, bit for bit.

use crate::error::Error;

/// Derivatives matched at each end of a node interval by each interpolating polynomial.
pub const ORDER: usize = 5;

/// Derivatives 0..DERIVATIVES of each channel computed at a node: those of f'' up to ORDER.
pub const DERIVATIVES: usize = ORDER + 3;

/// Coefficients of an interpolating polynomial (degree 2 ORDER + 1).
const COEFFICIENTS: usize = 2 * ORDER + 2;

/// The node spacing's constant: h = KAPPA / max |w| (see the module docs).
pub const KAPPA: f64 = 1.1;

/// The largest node spacing, s (a sum of slow components still gets a node every second).
pub const MAX_SPACING: f64 = 1.0;

/// The largest `sum_j (|Re a_cj| + |Im a_cj|) max(1, |w_j|)^7` of a channel: every derivative a
/// node computes is below it, and the interpolation's own arithmetic (factors up to a few thousand) stays far
/// from overflow. Finite frequencies and weights beyond it (1e45 rad/s, or 1e295 at 100 rad/s)
/// would overflow to an infinite or NaN seventh derivative.
pub const LARGEST_SCALE: f64 = 1e300;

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
    /// Checks that every frequency and weight is finite, and that no channel's scale
    /// `sum_j (|Re a_cj| + |Im a_cj|) max(1, |w_j|)^7` exceeds [`LARGEST_SCALE`].
    pub fn new(components: &'a [Harmonic<C>]) -> Result<Self, Error> {
        let mut highest: f64 = 0.0;
        let mut scales = [0.0; C];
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
            // |a| <= |re| + |im|: a bound within sqrt 2, without a square root per weight.
            let w = h.omega.abs().max(1.0);
            let w3 = w * w * w;
            let w7 = w3 * w3 * w;
            for (scale, [ar, ai]) in scales.iter_mut().zip(h.weight) {
                *scale += (ar.abs() + ai.abs()) * w7;
            }
        }
        for scale in scales {
            // NaN: a zero weight at a frequency whose 7th power overflowed.
            if scale.is_nan() || scale > LARGEST_SCALE {
                return Err(Error::InvalidParameter {
                    name: "harmonic sum",
                    value: scale,
                    allowed: "sum of (|Re weight| + |Im weight|) max(1, |frequency|)^7 over the components must be at most 1e300 for each channel (derivatives up to the 7th are computed)",
                });
            }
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

    /// `f_c^(n)(t)` for n = 0..DERIVATIVES summed directly (no interpolation), with the
    /// phasor from libm's sine and cosine of `w t`. The reference the interpolation is tested
    /// against.
    pub fn direct(&self, t: f64) -> [[f64; DERIVATIVES]; C] {
        core::array::from_fn(|channel| {
            channel_sum(
                channel,
                self.components.iter().map(|h| {
                    let (s, c) = libm::sincos(h.omega * t);
                    (h, [c, s], derivative_scales(h.omega))
                }),
            )
        })
    }
}

/// Derivatives 0..8 of one channel in pairs `(2p, 2p + 1)`: the layout a node's sum is
/// accumulated in, so that the even (from u) and odd (from v) derivatives of a pair are two
/// lanes of one vector operation.
type Pairs = [[f64; 2]; DERIVATIVES.div_ceil(2)];

/// The factors that take `a z = u + i v` to the derivatives of `Re(a e^{i w t})`, in
/// [`Pairs`]: `Re((i w)^n a z)` is `u, -w v, -w^2 u, w^3 v, w^4 u, -w^5 v, -w^6 u, w^7 v`.
fn derivative_scales(w: f64) -> Pairs {
    let w2 = w * w;
    let w3 = w2 * w;
    let w4 = w2 * w2;
    [[1.0, -w], [-w2, w3], [w4, -(w4 * w)], [-(w3 * w3), w4 * w3]]
}

/// The derivatives 0..DERIVATIVES of `channel` summed over components at their phasors `z_j`
/// (with each component's [`derivative_scales`]). One channel at a time: with all three at
/// once the 24 sums do not fit in the registers, and the spills cost more than reading the
/// phasors three times.
#[inline]
fn channel_sum<'a, const C: usize>(
    channel: usize,
    components: impl Iterator<Item = (&'a Harmonic<C>, [f64; 2], Pairs)>,
) -> [f64; DERIVATIVES] {
    let mut out: Pairs = [[0.0; 2]; DERIVATIVES.div_ceil(2)];
    for (h, [zr, zi], scales) in components {
        let Some(&[ar, ai]) = h.weight.get(channel) else {
            continue;
        };
        let uv = [ar * zr - ai * zi, ar * zi + ai * zr];
        for (pair, scale) in out.iter_mut().zip(scales) {
            pair[0] += scale[0] * uv[0];
            pair[1] += scale[1] * uv[1];
        }
    }
    core::array::from_fn(|n| out.as_flattened().get(n).copied().unwrap_or(0.0))
}

/// `1 / n!` for n = 0..=ORDER: derivatives to Taylor coefficients.
const INVERSE_FACTORIALS: [f64; ORDER + 1] = [1.0, 1.0, 0.5, 1.0 / 6.0, 1.0 / 24.0, 1.0 / 120.0];

/// `binom(n, r)` for r, n = 0..=ORDER: the r-th Taylor coefficient at s = 1 of `s^n`.
const LOW_BINOMIALS: [[f64; ORDER + 1]; ORDER + 1] = [
    [1.0, 1.0, 1.0, 1.0, 1.0, 1.0],
    [0.0, 1.0, 2.0, 3.0, 4.0, 5.0],
    [0.0, 0.0, 1.0, 3.0, 6.0, 10.0],
    [0.0, 0.0, 0.0, 1.0, 4.0, 10.0],
    [0.0, 0.0, 0.0, 0.0, 1.0, 5.0],
    [0.0, 0.0, 0.0, 0.0, 0.0, 1.0],
];

/// The inverse of `B[r][i] = binom(ORDER + 1 + i, r)` (r, i = 0..=ORDER), exact in integers
/// (computed in rational arithmetic; the test multiplies it back): it maps what the terms
/// `s^6 .. s^11` must supply to the r-th Taylor coefficient at s = 1 onto their coefficients.
const HIGH_INVERSE: [[f64; ORDER + 1]; ORDER + 1] = [
    [462.0, -210.0, 84.0, -28.0, 7.0, -1.0],
    [-1980.0, 930.0, -384.0, 132.0, -34.0, 5.0],
    [3465.0, -1665.0, 705.0, -249.0, 66.0, -10.0],
    [-3080.0, 1505.0, -650.0, 235.0, -64.0, 10.0],
    [1386.0, -686.0, 301.0, -111.0, 31.0, -5.0],
    [-252.0, 126.0, -56.0, 21.0, -6.0, 1.0],
];

/// The polynomial `p(s) = sum_k c_k s^k`, s in [0, 1], of degree 2 ORDER + 1 that matches
/// `g = f^(n)` and its first ORDER derivatives (with respect to t = t_m + s h) at both ends of
/// a node interval, from the nodes' derivatives of f: `y[n..=n + ORDER]` are g's.
#[inline]
fn hermite(y0: &[f64; DERIVATIVES], y1: &[f64; DERIVATIVES], n: usize, h: f64) -> [f64; COEFFICIENTS] {
    // Taylor coefficients h^r g^(r) / r! at both ends; those at s = 0 are p's first ones.
    let mut low = [0.0; ORDER + 1];
    let mut remainder = [0.0; ORDER + 1];
    let mut scale = 1.0;
    let ends = y0.iter().skip(n).zip(y1.iter().skip(n));
    for (((lo, rem), (a, b)), f) in low
        .iter_mut()
        .zip(&mut remainder)
        .zip(ends)
        .zip(INVERSE_FACTORIALS)
    {
        *lo = scale * f * a;
        *rem = scale * f * b;
        scale *= h;
    }
    // What s^6 .. s^11 must supply to each Taylor coefficient at s = 1 once s^0 .. s^5 have
    // given theirs, and the coefficients that supply it.
    for (rem, binomials) in remainder.iter_mut().zip(&LOW_BINOMIALS) {
        *rem -= binomials.iter().zip(&low).map(|(b, c)| b * c).sum::<f64>();
    }
    let high = HIGH_INVERSE.map(|row| row.iter().zip(&remainder).map(|(a, d)| a * d).sum::<f64>());
    let mut c = [0.0; COEFFICIENTS];
    for (ck, v) in c.iter_mut().zip(low.iter().chain(&high)) {
        *ck = *v;
    }
    c
}

/// The interpolating polynomials of `f, f', f''` of every channel, coefficient by coefficient:
/// `[k][c][n]` is the coefficient of `s^k` in channel c's n-th derivative. This order lets the
/// nine Horner recurrences of an evaluation run side by side in vector lanes.
type Coefficients<const C: usize> = [[[f64; 3]; C]; COEFFICIENTS];

/// Storage for one component in a [`HarmonicCursor`]: its phasor at the current node, the
/// rotation to the next and the factors of its derivatives (computed once, not at every node).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhasorSlot {
    /// `e^{i w t_m}` at the current node, `[re, im]`.
    phasor: [f64; 2],
    /// `e^{i w h}`, `[re, im]`.
    rotation: [f64; 2],
    /// [`derivative_scales`] of w.
    scales: Pairs,
}

impl PhasorSlot {
    /// A slot before its cursor fills it.
    pub const EMPTY: PhasorSlot = PhasorSlot {
        phasor: [0.0; 2],
        rotation: [0.0; 2],
        scales: [[0.0; 2]; DERIVATIVES.div_ceil(2)],
    };
}

/// What a [`HarmonicCursor`] keeps besides its phasors, in storage of the caller's: its node
/// spacing, the node its phasors are at and the polynomials of its current interval (about
/// 1 kB for three channels). Kept by the caller, a cursor can be dropped and
/// [`resumed`](HarmonicCursor::resume) without copying it (an environment stepped one control
/// period per call rebuilt and put away a copy every period: 740 of its 6266 instructions).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CursorState<const C: usize> {
    /// Whether a cursor has used it ([`HarmonicCursor::new`] sets it).
    started: bool,
    spacing: f64,
    phasor_node: Option<i64>,
    interval: Option<i64>,
    right: [[f64; DERIVATIVES]; C],
    polynomials: Coefficients<C>,
}

impl<const C: usize> CursorState<C> {
    /// Storage before its first cursor ([`HarmonicCursor::new`] fills it).
    pub const EMPTY: CursorState<C> = CursorState {
        started: false,
        spacing: 0.0,
        phasor_node: None,
        interval: None,
        right: [[0.0; DERIVATIVES]; C],
        polynomials: [[[0.0; 3]; C]; COEFFICIENTS],
    };
}

/// Evaluates a [`HarmonicSum`] at a sequence of times, interpolating between nodes.
///
/// It keeps the phasors of the last node it computed in caller-provided storage (one
/// [`PhasorSlot`] per component) and the interpolating polynomials of the current node interval
/// in a [`CursorState`] of the caller's, so a forward sweep costs one node evaluation per h and
/// a few Horner steps per time.
#[derive(Debug)]
pub struct HarmonicCursor<'a, const C: usize> {
    sum: HarmonicSum<'a, C>,
    phasors: &'a mut [PhasorSlot],
    /// The node the phasors are at (None before the first), the interval whose polynomials are
    /// held, the derivatives at its right node (kept for the next interval), and the
    /// polynomials of f, f' and f'' of every channel over it.
    state: &'a mut CursorState<C>,
}

impl<'a, const C: usize> HarmonicCursor<'a, C> {
    /// A cursor over `sum` with storage for its phasors (`phasors.len()` must equal the
    /// number of components) and for its state (overwritten).
    pub fn new(
        sum: HarmonicSum<'a, C>,
        phasors: &'a mut [PhasorSlot],
        state: &'a mut CursorState<C>,
    ) -> Result<Self, Error> {
        if phasors.len() != sum.components.len() {
            return Err(Error::LengthMismatch {
                name: "harmonic phasor storage",
                expected: sum.components.len(),
                found: phasors.len(),
            });
        }
        for (slot, c) in phasors.iter_mut().zip(sum.components) {
            let (s, co) = libm::sincos(c.omega * sum.spacing);
            *slot = PhasorSlot {
                phasor: [1.0, 0.0],
                rotation: [co, s],
                scales: derivative_scales(c.omega),
            };
        }
        *state = CursorState {
            started: true,
            spacing: sum.spacing,
            ..CursorState::EMPTY
        };
        Ok(HarmonicCursor { sum, phasors, state })
    }

    /// The cursor over `components` on its storage: [`new`](HarmonicCursor::new) if no cursor
    /// has used `state` yet ([`CursorState::EMPTY`]), else [`resumed`](HarmonicCursor::resume)
    /// where the last one left off. For storage kept between calls (an environment's period,
    /// an FMU's step), always with the same components.
    pub fn on_storage(
        components: &'a [Harmonic<C>],
        phasors: &'a mut [PhasorSlot],
        state: &'a mut CursorState<C>,
    ) -> Result<Self, Error> {
        if state.started {
            HarmonicCursor::resume(components, phasors, state)
        } else {
            HarmonicCursor::new(HarmonicSum::new(components)?, phasors, state)
        }
    }

    /// The sum being evaluated.
    pub fn sum(&self) -> &HarmonicSum<'a, C> {
        &self.sum
    }

    /// The cursor again, from the components, phasor storage and state it had (the components
    /// were validated then; the storage must be the one it used, untouched meanwhile). It then
    /// gives, bit for bit, what the cursor would have given had it never been dropped.
    pub fn resume(
        components: &'a [Harmonic<C>],
        phasors: &'a mut [PhasorSlot],
        state: &'a mut CursorState<C>,
    ) -> Result<Self, Error> {
        if phasors.len() != components.len() {
            return Err(Error::LengthMismatch {
                name: "harmonic phasor storage",
                expected: components.len(),
                found: phasors.len(),
            });
        }
        if !state.started {
            return Err(Error::InvalidParameter {
                name: "harmonic cursor state",
                value: state.spacing,
                allowed: "a cursor resumes a state another cursor used (HarmonicCursor::new or on_storage starts one)",
            });
        }
        Ok(HarmonicCursor {
            sum: HarmonicSum {
                components,
                spacing: state.spacing,
            },
            phasors,
            state,
        })
    }

    /// Moves the phasors to node m: directly at the last multiple of RESYNC at or before m,
    /// then one rotation per node (or just one rotation if they are at m - 1 already).
    fn phasors_at(&mut self, m: i64) {
        let h = self.sum.spacing;
        let base = m.div_euclid(RESYNC) * RESYNC;
        let from = match self.state.phasor_node {
            Some(p) if p < m && p >= base => p,
            _ => {
                let t = base as f64 * h;
                for (z, c) in self.phasors.iter_mut().zip(self.sum.components) {
                    let (s, co) = libm::sincos(c.omega * t);
                    z.phasor = [co, s];
                }
                base
            }
        };
        for _ in from..m {
            for z in self.phasors.iter_mut() {
                let ([zr, zi], [rr, ri]) = (z.phasor, z.rotation);
                z.phasor = [zr * rr - zi * ri, zr * ri + zi * rr];
            }
        }
        self.state.phasor_node = Some(m);
    }

    fn node(&mut self, m: i64) -> [[f64; DERIVATIVES]; C] {
        self.phasors_at(m);
        let (components, phasors) = (self.sum.components, &*self.phasors);
        core::array::from_fn(|channel| {
            channel_sum(
                channel,
                components
                    .iter()
                    .zip(phasors)
                    .map(|(c, z)| (c, z.phasor, z.scales)),
            )
        })
    }

    #[inline(never)]
    fn enter(&mut self, m: i64) {
        let left = match self.state.interval {
            Some(prev) if prev + 1 == m => self.state.right,
            _ => self.node(m),
        };
        let right = self.node(m + 1);
        let h = self.sum.spacing;
        for (c, (l, r)) in left.iter().zip(&right).enumerate() {
            // f^(n) is interpolated on its derivatives 0..=ORDER, the node's n..=n + ORDER.
            for n in 0..3 {
                let p = hermite(l, r, n, h);
                for (k, ck) in self.state.polynomials.iter_mut().zip(p) {
                    if let Some(slot) = k.get_mut(c).and_then(|channel| channel.get_mut(n)) {
                        *slot = ck;
                    }
                }
            }
        }
        self.state.right = right;
        self.state.interval = Some(m);
    }

    /// `[f, f', f'']` of every channel at time t (s, finite). Always inlined, so that a caller
    /// compiled for a vector extension (the lanes' loop, `rust/simd`) runs the Horner sums with
    /// it; a new interval's polynomials (`enter`, once a node spacing) stay out of line.
    #[inline(always)]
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
        if self.state.interval != Some(m) {
            self.enter(m);
        }
        let s = position - m as f64;
        // p is in s = (t - t_m) / h: d/dt = (1/h) d/ds is already folded into the data.
        let mut out = [[0.0; 3]; C];
        for k in self.state.polynomials.iter().rev() {
            for (o, ck) in out.as_flattened_mut().iter_mut().zip(k.as_flattened()) {
                *o = *o * s + ck;
            }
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
        let mut store = [PhasorSlot::EMPTY; 40];
        let mut state = CursorState::EMPTY;
        let mut cursor = HarmonicCursor::new(sum, &mut store, &mut state).unwrap();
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
        // The bound of the module docs is (1.1 / 2)^12 / 12! = 1.6e-12; this set reaches 3.3e-13.
        assert!(worst < 1.6e-12, "worst relative error {worst:e}");
    }

    #[test]
    #[allow(clippy::needless_range_loop)] // the indices are the matrices' own
    fn the_high_inverse_inverts_the_binomials() {
        let binom = |n: usize, r: usize| -> f64 {
            if r > n {
                return 0.0;
            }
            (0..r).fold(1.0, |acc, k| acc * (n - k) as f64 / (k + 1) as f64)
        };
        for a in 0..=ORDER {
            for c in 0..=ORDER {
                // (H B)[a][c] with B[r][c] = binom(ORDER + 1 + c, r): integers, so exact.
                let entry: f64 = (0..=ORDER)
                    .map(|r| HIGH_INVERSE[a][r] * binom(ORDER + 1 + c, r))
                    .sum();
                assert_eq!(entry, if a == c { 1.0 } else { 0.0 }, "(H B)[{a}][{c}]");
                assert_eq!(LOW_BINOMIALS[a][c], binom(c, a));
            }
        }
        for (n, f) in INVERSE_FACTORIALS.iter().enumerate() {
            assert_eq!(*f, 1.0 / (1..=n).product::<usize>() as f64);
        }
    }

    #[test]
    fn hermite_reproduces_a_polynomial_of_its_degree() {
        // g(t0 + s h) = sum_k b_k s^k of degree 11: the interpolant on [t0, t0 + h] is g
        // itself, so p(s) = g at any s, to rounding.
        let b: [f64; 12] = [
            0.3, -1.1, 0.7, 0.25, -0.4, 0.9, -0.35, 0.6, -0.2, 0.45, -0.15, 0.05,
        ];
        let h = 0.7;
        // The n-th derivative of g with respect to t at s: h^-n sum_k b_k k!/(k-n)! s^(k-n).
        let derivative = |n: usize, s: f64| -> f64 {
            let falling = |k: usize| (k - n + 1..=k).map(|j| j as f64).product::<f64>();
            (n..12)
                .map(|k| b[k] * falling(k) * libm::pow(s, (k - n) as f64))
                .sum::<f64>()
                / libm::pow(h, n as f64)
        };
        let y0: [f64; DERIVATIVES] = core::array::from_fn(|n| derivative(n, 0.0));
        let y1: [f64; DERIVATIVES] = core::array::from_fn(|n| derivative(n, 1.0));
        let mut worst: f64 = 0.0;
        for n in 0..3 {
            // f^(n) is of degree 11 - n, interpolated exactly by the degree-11 Hermite
            // polynomial. The error is measured against the scale of its data, h^-n.
            let p = hermite(&y0, &y1, n, h);
            for k in 0..=10 {
                let s = k as f64 / 10.0;
                let got = p.iter().rev().fold(0.0, |acc, &ck| acc * s + ck);
                worst = worst.max((got - derivative(n, s)).abs() * libm::pow(h, n as f64));
            }
        }
        // Measured 1.4e-11: the monomial form amplifies the rounding of what s^6 .. s^11 must
        // supply by HIGH_INVERSE's entries (up to 3465), and here that is O(1). A smooth
        // signal's remainders are (W h)^6 / 6! of its size, and the sea's error is the next
        // test's. A wrong table or formula errs by O(1).
        assert!(worst < 1.5e-10, "worst error {worst:e}");
    }

    #[test]
    fn values_do_not_depend_on_the_order_of_the_times() {
        let comps = sea();
        let sum = HarmonicSum::new(&comps).unwrap();
        let (mut a, mut b) = ([PhasorSlot::EMPTY; 40], [PhasorSlot::EMPTY; 40]);
        let (mut sa, mut sb) = (CursorState::EMPTY, CursorState::EMPTY);
        let mut forward = HarmonicCursor::new(sum, &mut a, &mut sa).unwrap();
        // Nodes are 0.26 s apart and the phasors resynchronised every 64 (16.8 s): the times
        // cross several resynchronisation blocks, on both sides of 0.
        let times: [f64; 10] = [-40.0, -17.0, 0.5, 1.7, 2.31, 2.32, 9.9, 10.0, 17.3, 55.0];
        let ahead: [[[f64; 3]; 3]; 10] = core::array::from_fn(|i| forward.at(times[i]).unwrap());
        let mut jumping = HarmonicCursor::new(sum, &mut b, &mut sb).unwrap();
        for i in [9usize, 0, 5, 3, 8, 1, 6, 4, 7, 2] {
            assert_eq!(jumping.at(times[i]).unwrap(), ahead[i], "t = {}", times[i]);
        }
    }

    #[test]
    fn a_resumed_cursor_continues_bit_for_bit() {
        let comps = sea();
        let sum = HarmonicSum::new(&comps).unwrap();
        let (mut a, mut b) = ([PhasorSlot::EMPTY; 40], [PhasorSlot::EMPTY; 40]);
        let (mut sa, mut state) = (CursorState::EMPTY, CursorState::EMPTY);
        let mut straight = HarmonicCursor::new(sum, &mut a, &mut sa).unwrap();
        HarmonicCursor::new(sum, &mut b, &mut state).unwrap();
        // 3000 times over 45 s: past two resynchronisations (every 64 nodes, 16.8 s), a cursor
        // dropped and resumed from its storage at each.
        for k in 0..3000 {
            let t = k as f64 * 0.015;
            let mut resumed = HarmonicCursor::resume(&comps, &mut b, &mut state).unwrap();
            assert_eq!(resumed.at(t).unwrap(), straight.at(t).unwrap(), "t = {t}");
        }
        assert!(HarmonicCursor::resume(&comps, &mut [PhasorSlot::EMPTY; 3], &mut state).is_err());
        // A state no cursor has used is refused by resume, and started by on_storage.
        let mut never = CursorState::EMPTY;
        assert!(HarmonicCursor::resume(&comps, &mut b, &mut never).is_err());
        let (mut c, mut fresh, mut sc) = ([PhasorSlot::EMPTY; 40], CursorState::EMPTY, CursorState::EMPTY);
        let mut again = HarmonicCursor::new(sum, &mut a, &mut sc).unwrap();
        for k in 0..300 {
            let t = k as f64 * 0.15;
            let mut kept = HarmonicCursor::on_storage(&comps, &mut c, &mut fresh).unwrap();
            assert_eq!(kept.at(t).unwrap(), again.at(t).unwrap(), "t = {t}");
        }
    }

    #[test]
    fn rejects_sums_whose_seventh_derivative_would_overflow() {
        // Finite, but w^7 overflows (1e45 rad/s), or |a| w^7 does (1e295 at 100 rad/s); a
        // zero weight does not save a frequency whose power overflows (0 * inf).
        for (omega, weight) in [(1e45, 1.0), (100.0, 1e295), (1e45, 0.0)] {
            let comps = [Harmonic {
                omega,
                weight: [[weight, 0.0], [0.0, 0.0], [0.0, 0.0]],
            }];
            assert!(
                matches!(
                    HarmonicSum::new(&comps),
                    Err(Error::InvalidParameter {
                        name: "harmonic sum",
                        ..
                    })
                ),
                "w = {omega}, a = {weight}"
            );
        }
        // At the limit's scale the values stay finite: 1e286 at 100 rad/s is 1e300.
        let comps = [Harmonic {
            omega: 100.0,
            weight: [[0.99e286, 0.0], [0.0, 0.0], [0.0, 0.0]],
        }];
        let (mut store, mut state) = ([PhasorSlot::EMPTY; 1], CursorState::EMPTY);
        let mut cursor =
            HarmonicCursor::new(HarmonicSum::new(&comps).unwrap(), &mut store, &mut state).unwrap();
        for k in 0..200 {
            let v = cursor.at(k as f64 * 0.0137).unwrap();
            assert!(v.iter().flatten().all(|x| x.is_finite()), "{v:?}");
        }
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
        let (mut store, mut state) = ([PhasorSlot::EMPTY; 39], CursorState::EMPTY);
        assert!(HarmonicCursor::new(sum, &mut store, &mut state).is_err());
        let mut store = [PhasorSlot::EMPTY; 40];
        let mut cursor = HarmonicCursor::new(sum, &mut store, &mut state).unwrap();
        assert!(cursor.at(f64::INFINITY).is_err());
    }
}
