//! Elementary functions.
//!
//! The portable `libm` crate (a Rust port of musl's libm) is used with and without `std`: it
//! is faster here than the platform's `sin_cos` (11 ns against 15 ns for a sine-cosine
//! pair), and it makes firmware and desktop builds produce bit-identical trajectories. It is
//! plain Rust without run-time CPU dispatch and rustc contracts no multiply-add into a fused
//! one, so each function below gives the same bits on every CPU; the Python layer computes
//! the numbers that decide a run (spectra, RAOs, shapers) with them for that reason.

/// sin(x) and cos(x) with one shared argument reduction.
#[inline]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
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
