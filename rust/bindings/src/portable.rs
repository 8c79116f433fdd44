//! Elementary functions and a banded solver whose results are the same bits on every CPU,
//! for the numbers Python computes before a run (spectra, wave components, RAOs, shapers,
//! smoothing splines).
//!
//! numpy dispatches `exp`, `log`, `power`, `tanh` and complex products to kernels chosen for
//! the CPU at run time (AVX-512, AVX2 with fused multiply-adds, or the SSE baseline) whose
//! last bits differ; LAPACK runs on BLAS kernels chosen the same way. The `libm` crate is
//! plain Rust compiled for baseline x86-64 (no fused multiply-add is contracted by rustc), so
//! it computes one answer everywhere.

use crate::arrays::FloatArray;
use crate::errors::{invalid, to_py};
use numpy::ndarray::{ArrayD, Zip};
use numpy::{IntoPyArray, PyArray1, PyArrayDyn};
use offshore_crane_core::math;
use pyo3::prelude::*;

/// `f` applied to every element, in a new array of the same shape.
fn map<'py>(py: Python<'py>, x: &FloatArray<'py>, f: fn(f64) -> f64) -> Bound<'py, PyArrayDyn<f64>> {
    let out: ArrayD<f64> = x.as_array().mapv(f);
    out.into_pyarray(py)
}

/// A `#[pyfunction]` applying one of the core's functions to every element.
macro_rules! elementwise {
    ($(#[$doc:meta])* $name:ident, $f:path) => {
        $(#[$doc])*
        #[pyfunction]
        pub(crate) fn $name<'py>(py: Python<'py>, x: FloatArray<'py>) -> Bound<'py, PyArrayDyn<f64>> {
            map(py, &x, $f)
        }
    };
}

elementwise!(
    /// e^x, element by element.
    portable_exp,
    math::exp
);
elementwise!(
    /// The natural logarithm, element by element (NaN below 0, -inf at 0).
    portable_log,
    math::log
);
elementwise!(
    /// sin x, element by element.
    portable_sin,
    math::sin
);
elementwise!(
    /// cos x, element by element.
    portable_cos,
    math::cos
);
elementwise!(
    /// tanh x, element by element.
    portable_tanh,
    math::tanh
);

/// x^y, element by element, for arrays of one shape (the caller broadcasts).
#[pyfunction]
pub(crate) fn portable_pow<'py>(
    py: Python<'py>,
    x: FloatArray<'py>,
    y: FloatArray<'py>,
) -> PyResult<Bound<'py, PyArrayDyn<f64>>> {
    let (x, y) = (x.as_array(), y.as_array());
    if x.shape() != y.shape() {
        return Err(invalid(format!(
            "portable_pow: the base's shape {:?} and the exponent's {:?} must be equal",
            x.shape(),
            y.shape()
        )));
    }
    let out: ArrayD<f64> = Zip::from(&x).and(&y).map_collect(|&a, &b| math::pow(a, b));
    Ok(out.into_pyarray(py))
}

/// Solves the symmetric positive definite five-band system given in LAPACK's upper form
/// (`ab[2]` the diagonal, `ab[1, 1:]` the first superdiagonal, `ab[0, 2:]` the second, as
/// `scipy.linalg.solveh_banded` takes it) for the `(m,)` right-hand side `b`; the core's
/// `banded::solve_symmetric_five_band`.
#[pyfunction]
pub(crate) fn solve_symmetric_five_band<'py>(
    py: Python<'py>,
    ab: FloatArray<'py>,
    b: FloatArray<'py>,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (ab, b) = (ab.as_array(), b.as_array());
    let m = match ab.shape() {
        [3, m] => *m,
        shape => return Err(invalid(format!("ab must have shape (3, m); got {shape:?}"))),
    };
    if b.shape() != [m] {
        return Err(invalid(format!(
            "b must have shape ({m},) as ab has {m} columns; got {:?}",
            b.shape()
        )));
    }
    let band = |i: usize, from: usize| -> Vec<f64> {
        (from..m)
            .map(|j| ab.get([i, j]).copied().unwrap_or(f64::NAN))
            .collect()
    };
    let (mut diagonal, mut first, mut second) = (band(2, 0), band(1, 1), band(0, 2));
    let mut solution: Vec<f64> = b.iter().copied().collect();
    py.detach(|| {
        offshore_crane_core::banded::solve_symmetric_five_band(
            &mut diagonal,
            &mut first,
            &mut second,
            &mut solution,
        )
    })
    .map_err(|e| to_py(e, ""))?;
    Ok(PyArray1::from_vec(py, solution))
}
