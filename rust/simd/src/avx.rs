//! `Avx4`: four `f64` lanes in one `__m256d`. The type is private to this crate, and its values
//! are made (by `Real::splat` and `Lanes::from_lanes`, its only constructors) and used only
//! while one of this module's `#[target_feature(enable = "avx")]` functions runs: the core's
//! generic code they call (`advance_lanes`, `run_closed_loop_lanes` and what those inline)
//! returns no `L`, so no value outlives the call. The crate calls those functions only after
//! `is_x86_feature_detected!("avx")` (which also checks that the OS saves the AVX registers):
//! that is the whole safety argument of the `unsafe` blocks here. Any other code of this crate
//! that made an `Avx4` would have to keep it; the constructors check it in debug builds.
#![allow(unsafe_code)]

use core::arch::x86_64::{
    __m256d, _mm256_add_pd, _mm256_and_pd, _mm256_andnot_pd, _mm256_cmp_pd, _mm256_div_pd, _mm256_loadu_pd,
    _mm256_movemask_pd, _mm256_mul_pd, _mm256_set1_pd, _mm256_storeu_pd, _mm256_sub_pd, _mm256_xor_pd,
    _CMP_GE_OQ, _CMP_GT_OQ, _CMP_LE_OQ, _CMP_LT_OQ,
};
use core::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};
use offshore_crane_core::closed_loop::{run_closed_loop_lanes, LaneRun, Recorder, RunStatus};
use offshore_crane_core::control::Controller;
use offshore_crane_core::disturbance::{advance_lanes, PlantSteps};
use offshore_crane_core::lanes::{lanes_sin_cos, Lanes, Real};
use offshore_crane_core::{Error, State};

#[derive(Clone, Copy, Debug)]
pub(crate) struct Avx4(__m256d);

impl PartialEq for Avx4 {
    fn eq(&self, other: &Avx4) -> bool {
        self.to_lanes() == other.to_lanes()
    }
}

macro_rules! avx_op {
    ($trait:ident, $f:ident, $assign:ident, $fa:ident, $intrinsic:ident) => {
        impl $trait for Avx4 {
            type Output = Avx4;
            #[inline(always)]
            fn $f(self, b: Avx4) -> Avx4 {
                // SAFETY: AVX is present (module docs).
                Avx4(unsafe { $intrinsic(self.0, b.0) })
            }
        }
        impl $assign for Avx4 {
            #[inline(always)]
            fn $fa(&mut self, b: Avx4) {
                *self = self.$f(b);
            }
        }
    };
}
avx_op!(Add, add, AddAssign, add_assign, _mm256_add_pd);
avx_op!(Sub, sub, SubAssign, sub_assign, _mm256_sub_pd);
avx_op!(Mul, mul, MulAssign, mul_assign, _mm256_mul_pd);
avx_op!(Div, div, DivAssign, div_assign, _mm256_div_pd);

impl Neg for Avx4 {
    type Output = Avx4;
    #[inline(always)]
    fn neg(self) -> Avx4 {
        // SAFETY: AVX is present (module docs). -x flips the sign bit, as f64's negation does.
        Avx4(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
    }
}

impl Real for Avx4 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        debug_assert!(std::arch::is_x86_feature_detected!("avx"));
        // SAFETY: AVX is present (module docs).
        Avx4(unsafe { _mm256_set1_pd(x) })
    }

    #[inline(always)]
    fn sincos(self) -> (Self, Self) {
        lanes_sin_cos(self)
    }
}

impl Lanes for Avx4 {
    #[inline(always)]
    fn from_lanes(values: [f64; 4]) -> Self {
        debug_assert!(std::arch::is_x86_feature_detected!("avx"));
        // SAFETY: AVX is present (module docs); the load reads the array's four values.
        Avx4(unsafe { _mm256_loadu_pd(values.as_ptr()) })
    }

    #[inline(always)]
    fn to_lanes(self) -> [f64; 4] {
        let mut out = [0.0; 4];
        // SAFETY: AVX is present (module docs); the store writes the array's four values.
        unsafe { _mm256_storeu_pd(out.as_mut_ptr(), self.0) };
        out
    }

    // The tests as one ordered compare (false for NaN, as the trait's defaults) and a mask of
    // the four lanes' results.

    #[inline(always)]
    fn all_at_least(self, bound: f64) -> bool {
        // SAFETY: AVX is present (module docs).
        unsafe { _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_GE_OQ>(self.0, _mm256_set1_pd(bound))) == 0b1111 }
    }

    #[inline(always)]
    fn all_above(self, bound: f64) -> bool {
        // SAFETY: AVX is present (module docs).
        unsafe { _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_GT_OQ>(self.0, _mm256_set1_pd(bound))) == 0b1111 }
    }

    #[inline(always)]
    fn all_finite(self) -> bool {
        // |x| < infinity: false for both infinities and NaN.
        // SAFETY: AVX is present (module docs).
        unsafe {
            let abs = _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0);
            _mm256_movemask_pd(_mm256_cmp_pd::<_CMP_LT_OQ>(abs, _mm256_set1_pd(f64::INFINITY))) == 0b1111
        }
    }

    #[inline(always)]
    fn all_abs_within(self, low: f64, high: f64) -> bool {
        // SAFETY: AVX is present (module docs).
        unsafe {
            let abs = _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0);
            let at_least = _mm256_cmp_pd::<_CMP_GE_OQ>(abs, _mm256_set1_pd(low));
            let at_most = _mm256_cmp_pd::<_CMP_LE_OQ>(abs, _mm256_set1_pd(high));
            _mm256_movemask_pd(_mm256_and_pd(at_least, at_most)) == 0b1111
        }
    }
}

/// [`crate::advance4`] in AVX lanes.
///
/// # Safety
/// The CPU must have AVX.
#[target_feature(enable = "avx")]
pub(crate) unsafe fn advance4(runs: &PlantSteps<'_>) -> [Result<State, Error>; 4] {
    advance_lanes::<Avx4>(runs)
}

/// [`crate::run_closed_loops`] in AVX lanes.
///
/// # Safety
/// The CPU must have AVX.
#[target_feature(enable = "avx")]
pub(crate) unsafe fn run_closed_loops<'a, 'r: 'a, 'd: 'a, C, R, I, F>(runs: I, report: F)
where
    C: Controller + 'a,
    R: Recorder + ?Sized + 'a,
    I: IntoIterator<Item = LaneRun<'a, 'r, 'd, C, R>>,
    F: FnMut(usize, Result<RunStatus, Error>),
{
    run_closed_loop_lanes::<Avx4, C, R, I, F>(runs, report);
}
