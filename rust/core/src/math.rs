//! Elementary functions.
//!
//! The portable `libm` crate (a Rust port of musl's libm) is used with and without `std`: it
//! is faster here than the platform's `sin_cos` (11 ns against 15 ns for a sine-cosine
//! pair), and it makes firmware and desktop builds produce bit-identical trajectories. It is
//! plain Rust without run-time CPU dispatch and rustc contracts no multiply-add into a fused
//! one, so each function below gives the same bits on every CPU; the Python layer computes
//! the numbers that decide a run (spectra, RAOs, shapers) with them for that reason.

/// sin(x) and cos(x) with one shared argument reduction: `libm::sincos`, to the bit.
///
/// The model takes the sine and cosine of both sway angles at every RK4 stage, and those are
/// small: for 2^-27 sqrt(2) <= |x| <= ~pi/4 libm evaluates its two kernel polynomials
/// (FreeBSD's `__kernel_sin` and `__kernel_cos` with a zero tail) and nothing else. That path is
/// written out here, the same operations in the same order, so it inlines into the model and
/// the two kernels share `x^2` and `x^4`; every other argument goes to libm. A test compares
/// the bits with libm's over a million arguments and the boundaries.
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if !in_kernel_range(x) {
        return libm::sincos(x);
    }
    sin_cos_kernel(x)
}

/// [`in_kernel_range`] as the closed range of |x| it accepts: the high words' bounds with the
/// low word 0 and all ones (for |x| >= 0 the doubles' order is their bits'; a NaN is in no
/// range, as it is outside the high words').
#[inline(always)]
pub(crate) fn kernel_range() -> (f64, f64) {
    (
        f64::from_bits(0x3e46_a09e_0000_0000),
        f64::from_bits(0x3fe9_21fb_ffff_ffff),
    )
}

/// libm's test for its kernels' path: the high word of |x| at most that of pi/4, at least that
/// of 2^-27 sqrt(2).
#[inline(always)]
pub(crate) fn in_kernel_range(x: f64) -> bool {
    let high = ((x.to_bits() >> 32) as u32) & 0x7fff_ffff;
    (0x3e46_a09e..=0x3fe9_21fb).contains(&high)
}

/// The two kernels of [`sin_cos`] for an `x` [`in_kernel_range`], in every lane of `x`.
#[inline(always)]
#[allow(clippy::excessive_precision, clippy::unreadable_literal)]
pub(crate) fn sin_cos_kernel<T: crate::lanes::Real>(x: T) -> (T, T) {
    let c = T::splat;
    // The kernels' coefficients as libm (and FreeBSD) write them (the test checks the bits).
    let (s1, s2, s3) = (
        c(-1.66666666666666324348e-01),
        c(8.33333333332248946124e-03),
        c(-1.98412698298579493134e-04),
    );
    let (s4, s5, s6) = (
        c(2.75573137070700676789e-06),
        c(-2.50507602534068634195e-08),
        c(1.58969099521155010221e-10),
    );
    let (c1, c2, c3) = (
        c(4.16666666666666019037e-02),
        c(-1.38888888888741095749e-03),
        c(2.48015872894767294178e-05),
    );
    let (c4, c5, c6) = (
        c(-2.75573143513906633035e-07),
        c(2.08757232129817482790e-09),
        c(-1.13596475577881948265e-11),
    );
    let z = x * x;
    let w = z * z;
    // __kernel_sin(x, 0, 0).
    let r = s2 + z * (s3 + z * s4) + z * w * (s5 + z * s6);
    let v = z * x;
    let sin = x + v * (s1 + z * r);
    // __kernel_cos(x, 0): its tail y = 0 kept in the arithmetic (x * 0 is -0 for x < 0).
    let y = c(0.0);
    let r = z * (c1 + z * (c2 + z * c3)) + w * w * (c4 + z * (c5 + z * c6));
    let hz = c(0.5) * z;
    let one_minus = c(1.0) - hz;
    let cos = one_minus + (((c(1.0) - one_minus) - hz) + (z * r - x * y));
    (sin, cos)
}

/// e^x.
#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// The natural logarithm (NaN below 0, -inf at 0).
#[inline]
pub fn log(x: f64) -> f64 {
    libm::log(x)
}

/// sin x.
#[inline]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

/// cos x.
#[inline]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// tanh x.
#[inline]
pub fn tanh(x: f64) -> f64 {
    libm::tanh(x)
}

/// x^y.
#[inline]
pub fn pow(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The same bits as libm's sincos: at a million arguments spread over the kernels' range
    /// and beyond it (a xorshift's, no dependency), at the ends of the written-out path and
    /// their neighbours, and at the special values.
    /// The kernels' range as an interval of |x| (the lanes' one compare) is libm's test on the
    /// high word, at its four edges (one ulp either side), at signed zeros, infinities and NaN.
    #[test]
    fn the_kernel_range_as_an_interval_is_libms_high_word_test() {
        let (low, high) = kernel_range();
        let edges = [
            0x3e46_a09e_0000_0000_u64,
            0x3fe9_21fb_ffff_ffff,
            0x3fe9_21fc_0000_0000,
        ];
        let special = [
            0.0,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
            0.5,
            -0.7,
            1e-9,
        ];
        let near = edges.iter().flat_map(|e| [e - 1, *e, e + 1]).map(f64::from_bits);
        for x in special.into_iter().chain(near.flat_map(|x| [x, -x])) {
            assert_eq!((low..=high).contains(&x.abs()), in_kernel_range(x), "{x:e}");
        }
    }

    #[test]
    fn sin_cos_is_libms_to_the_bit() {
        let same = |x: f64| {
            let (a, b) = sin_cos(x);
            let (c, d) = libm::sincos(x);
            assert!(
                a.to_bits() == c.to_bits() && b.to_bits() == d.to_bits(),
                "x = {x:e}: ({a:e}, {b:e}) against libm's ({c:e}, {d:e})"
            );
        };
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        for i in 0..1_000_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let unit = (state >> 11) as f64 / (1u64 << 53) as f64;
            // Half over +-1 (the kernels' range and a little past it), half over +-1e-9..1e3.
            let x = if i % 2 == 0 {
                2.0 * unit - 1.0
            } else {
                (1.0 - 2.0 * (i % 4 / 2) as f64) * libm::pow(10.0, -9.0 + 12.0 * unit)
            };
            same(x);
        }
        for high in [0x3e46_a09e_u64, 0x3fe9_21fb] {
            for low in [0_u64, 1, 0x5444_2d18, 0xffff_ffff] {
                for bits in [
                    (high << 32) | low,
                    ((high - 1) << 32) | low,
                    ((high + 1) << 32) | low,
                ] {
                    same(f64::from_bits(bits));
                    same(-f64::from_bits(bits));
                }
            }
        }
        for x in [
            0.0,
            -0.0,
            f64::MIN_POSITIVE,
            1e-300,
            core::f64::consts::FRAC_PI_4,
            0.785_398_163_397_448_4,
        ] {
            same(x);
            same(-x);
        }
        for x in [f64::INFINITY, f64::NEG_INFINITY] {
            let ((a, b), (c, d)) = (sin_cos(x), libm::sincos(x));
            assert!(a.is_nan() && b.is_nan() && c.is_nan() && d.is_nan());
        }
        assert!(sin_cos(f64::NAN).0.is_nan());
    }
}
