//! Numbers that are one run or several runs at once: the plant's arithmetic is written once
//! over [`Real`], and runs as `f64` (one run, the loops' path) or as [`Lanes`] (four runs in the
//! lanes of a vector type, e.g. an AVX register: `disturbance::advance_lanes`).
//!
//! A lane does the same IEEE operations in the same order as the scalar run it stands for (Rust
//! never contracts a multiply and an add into one fused instruction), so every lane's result is
//! the scalar run's to the bit. The checks are made per lane by the scalar tests, and a step
//! where a lane fails one is taken again by the scalar code, run by run, for each run's own
//! result or named error.
//!
//! The core stays `unsafe`-free: a type that uses the CPU's vector instructions implements
//! these traits outside it (rust/simd's AVX lanes); [`Lanes4`] here is the portable one.

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// A real number of the plant's arithmetic: one `f64`, or several in lanes.
pub trait Real:
    Copy
    + Debug
    + PartialEq
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
{
    /// `x` in every lane.
    fn splat(x: f64) -> Self;

    /// Sine and cosine, each lane to the bit of `math::sin_cos` (not `std`'s, whose
    /// `f64::sin_cos` this name avoids).
    fn sincos(self) -> (Self, Self);
}

impl Real for f64 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }

    #[inline(always)]
    fn sincos(self) -> (Self, Self) {
        crate::math::sin_cos(self)
    }
}

/// Four runs' numbers in the lanes of one value.
///
/// The tests a step makes of its lanes (every lane at least a bound, finite, within a range)
/// have portable defaults through [`Lanes::to_lanes`]; a vector type answers them with one
/// compare and mask instead of four scalar tests. Each is false for a NaN lane, as the scalar
/// checks it stands for reject NaN.
pub trait Lanes: Real {
    /// The four lanes' values.
    fn from_lanes(values: [f64; 4]) -> Self;

    /// The lanes as values.
    fn to_lanes(self) -> [f64; 4];

    /// Whether every lane is >= `bound`.
    #[inline(always)]
    fn all_at_least(self, bound: f64) -> bool {
        self.to_lanes().iter().all(|v| *v >= bound)
    }

    /// Whether every lane is > `bound`.
    #[inline(always)]
    fn all_above(self, bound: f64) -> bool {
        self.to_lanes().iter().all(|v| *v > bound)
    }

    /// Whether every lane is finite.
    #[inline(always)]
    fn all_finite(self) -> bool {
        self.to_lanes().iter().all(|v| v.is_finite())
    }

    /// Whether every lane's |x| is in `[low, high]`.
    #[inline(always)]
    fn all_abs_within(self, low: f64, high: f64) -> bool {
        self.to_lanes().iter().all(|v| (low..=high).contains(&v.abs()))
    }
}

/// The sine and cosine of four lanes: the kernel of `math::sin_cos` in every lane,
/// libm's `sincos` for a lane outside the kernel's range (as the scalar function chooses).
#[inline(always)]
pub fn lanes_sin_cos<L: Lanes>(x: L) -> (L, L) {
    let (sin, cos) = crate::math::sin_cos_kernel(x);
    let (low, high) = crate::math::kernel_range();
    if x.all_abs_within(low, high) {
        return (sin, cos);
    }
    let values = x.to_lanes();
    let (mut s, mut c) = (sin.to_lanes(), cos.to_lanes());
    for ((s, c), v) in s.iter_mut().zip(c.iter_mut()).zip(values) {
        if !crate::math::in_kernel_range(v) {
            (*s, *c) = libm::sincos(v);
        }
    }
    (L::from_lanes(s), L::from_lanes(c))
}

/// Four lanes as an array, each operation written per lane: portable, and what the compiler's
/// vectorizer makes of it (on the SSE2 baseline, two lanes an instruction).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lanes4(pub [f64; 4]);

macro_rules! lanes4_op {
    ($trait:ident, $f:ident, $assign:ident, $fa:ident, $op:tt) => {
        impl $trait for Lanes4 {
            type Output = Lanes4;
            #[inline(always)]
            fn $f(self, b: Lanes4) -> Lanes4 {
                let (a, b) = (self.0, b.0);
                Lanes4([a[0] $op b[0], a[1] $op b[1], a[2] $op b[2], a[3] $op b[3]])
            }
        }
        impl $assign for Lanes4 {
            #[inline(always)]
            fn $fa(&mut self, b: Lanes4) {
                *self = *self $op b;
            }
        }
    };
}
lanes4_op!(Add, add, AddAssign, add_assign, +);
lanes4_op!(Sub, sub, SubAssign, sub_assign, -);
lanes4_op!(Mul, mul, MulAssign, mul_assign, *);
lanes4_op!(Div, div, DivAssign, div_assign, /);

impl Neg for Lanes4 {
    type Output = Lanes4;
    #[inline(always)]
    fn neg(self) -> Lanes4 {
        Lanes4(self.0.map(|x| -x))
    }
}

impl Real for Lanes4 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        Lanes4([x; 4])
    }

    #[inline(always)]
    fn sincos(self) -> (Self, Self) {
        lanes_sin_cos(self)
    }
}

impl Lanes for Lanes4 {
    #[inline(always)]
    fn from_lanes(values: [f64; 4]) -> Self {
        Lanes4(values)
    }

    #[inline(always)]
    fn to_lanes(self) -> [f64; 4] {
        self.0
    }
}
