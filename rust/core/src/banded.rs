//! Symmetric positive definite systems with two bands on each side of the diagonal.
//!
//! A measured record is smoothed by Reinsch's cubic smoothing spline, whose second
//! derivatives solve `(R + lam Q^T Q) gamma = Q^T y`: a symmetric positive definite matrix
//! with five bands. It is solved here rather than by LAPACK so that a record is the same bits
//! on every CPU (LAPACK's banded Cholesky runs on BLAS kernels chosen for the CPU, whose
//! accumulation order and fused multiply-adds differ between them).
//!
//! The factorization is `A = L L^T` with `L` lower triangular of bandwidth two:
//!
//! ```text
//! L[j, j-2] = A[j, j-2] / L[j-2, j-2]
//! L[j, j-1] = (A[j, j-1] - L[j, j-2] L[j-1, j-2]) / L[j-1, j-1]
//! L[j, j]   = sqrt(A[j, j] - L[j, j-2]^2 - L[j, j-1]^2)
//! ```
//!
//! then `L z = b` forwards and `L^T x = z` backwards: `O(m)` operations, in place, nothing
//! allocated.

use crate::error::Error;
use crate::state::expect_len;

/// Solves `A x = b` in place for a symmetric positive definite `A` of size `m` given by its
/// `diagonal` (`A[j, j]`, length `m`), its `first` band (`A[j, j + 1]`, length `m - 1`) and its
/// `second` band (`A[j, j + 2]`, length `m - 2`). On return `diagonal`, `first` and `second`
/// hold the Cholesky factor (`L[j, j]`, `L[j + 1, j]`, `L[j + 2, j]`) and `rhs` the solution.
///
/// # Errors
/// [`Error::LengthMismatch`] if a band or `rhs` has the wrong length (for `m < 2` a band may
/// be empty); [`Error::NotPositiveDefinite`] if a pivot is not a finite positive number.
pub fn solve_symmetric_five_band(
    diagonal: &mut [f64],
    first: &mut [f64],
    second: &mut [f64],
    rhs: &mut [f64],
) -> Result<(), Error> {
    let m = diagonal.len();
    expect_len("first band", first.len(), m.saturating_sub(1))?;
    expect_len("second band", second.len(), m.saturating_sub(2))?;
    expect_len("right-hand side", rhs.len(), m)?;
    const MATRIX: &str = "five-band system";
    // Factor: row j of L from rows j-1 and j-2; `coupling` is L[j-1, j-2] (the first band's
    // entry of the row before, already factored).
    for j in 0..m {
        let (mut l2, mut l1) = (0.0, 0.0);
        let mut pivot = diagonal.get(j).copied().unwrap_or(f64::NAN);
        if j >= 2 {
            let d2 = diagonal.get(j - 2).copied().unwrap_or(f64::NAN);
            l2 = second.get(j - 2).copied().unwrap_or(f64::NAN) / d2;
            pivot -= l2 * l2;
            if let Some(slot) = second.get_mut(j - 2) {
                *slot = l2;
            }
        }
        if j >= 1 {
            let d1 = diagonal.get(j - 1).copied().unwrap_or(f64::NAN);
            let coupling = if j >= 2 {
                first.get(j - 2).copied().unwrap_or(f64::NAN)
            } else {
                0.0
            };
            l1 = (first.get(j - 1).copied().unwrap_or(f64::NAN) - l2 * coupling) / d1;
            pivot -= l1 * l1;
            if let Some(slot) = first.get_mut(j - 1) {
                *slot = l1;
            }
        }
        // `!(pivot > 0)` also catches NaN.
        if !(pivot > 0.0 && pivot.is_finite()) {
            return Err(Error::NotPositiveDefinite { name: MATRIX });
        }
        let l = libm::sqrt(pivot);
        if let Some(slot) = diagonal.get_mut(j) {
            *slot = l;
        }
        // Forward substitution, row j: z_j = (b_j - L[j,j-2] z_{j-2} - L[j,j-1] z_{j-1}) / L[j,j].
        let mut z = rhs.get(j).copied().unwrap_or(f64::NAN);
        if j >= 2 {
            z -= l2 * rhs.get(j - 2).copied().unwrap_or(f64::NAN);
        }
        if j >= 1 {
            z -= l1 * rhs.get(j - 1).copied().unwrap_or(f64::NAN);
        }
        if let Some(slot) = rhs.get_mut(j) {
            *slot = z / l;
        }
    }
    // Backward substitution: x_j = (z_j - L[j+1,j] x_{j+1} - L[j+2,j] x_{j+2}) / L[j,j].
    for j in (0..m).rev() {
        let mut x = rhs.get(j).copied().unwrap_or(f64::NAN);
        if let (Some(&l), Some(&next)) = (first.get(j), rhs.get(j + 1)) {
            x -= l * next;
        }
        if let (Some(&l), Some(&next)) = (second.get(j), rhs.get(j + 2)) {
            x -= l * next;
        }
        if let Some(slot) = rhs.get_mut(j) {
            *slot = x / diagonal.get(j).copied().unwrap_or(f64::NAN);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A x for the five-band matrix given by its bands.
    fn multiply(d: &[f64], e: &[f64], f: &[f64], x: &[f64]) -> [f64; 7] {
        let mut out = [0.0; 7];
        for (i, slot) in out.iter_mut().enumerate().take(d.len()) {
            let mut s = d[i] * x[i];
            for (k, band) in [(1, e), (2, f)] {
                if i + k < d.len() {
                    s += band[i] * x[i + k];
                }
                if i >= k {
                    s += band[i - k] * x[i - k];
                }
            }
            *slot = s;
        }
        out
    }

    #[test]
    #[allow(clippy::indexing_slicing)]
    fn solves_a_diagonally_dominant_system() {
        // A well-conditioned SPD matrix (diagonal 6 against off-diagonal sums of at most 3):
        // the residual is at rounding level, 1e-15 of |b|; 1e-13 is ten times the worst seen.
        let d0 = [6.0, 7.0, 6.5, 8.0, 6.0, 7.5, 6.2];
        let e0 = [1.0, -0.5, 1.5, 0.25, -1.0, 0.75];
        let f0 = [0.5, 1.0, -0.75, 0.5, 1.25];
        let b0 = [1.0, -2.0, 3.0, 0.5, -1.5, 2.5, 4.0];
        let (mut d, mut e, mut f, mut x) = (d0, e0, f0, b0);
        solve_symmetric_five_band(&mut d, &mut e, &mut f, &mut x).unwrap();
        let back = multiply(&d0, &e0, &f0, &x);
        for (got, want) in back.iter().zip(b0) {
            assert!((got - want).abs() < 1e-13, "{got} against {want}");
        }
    }

    #[test]
    fn refuses_an_indefinite_matrix_and_wrong_lengths() {
        let (mut d, mut e, mut f, mut b) = ([1.0, 1.0, 1.0], [2.0, 0.0], [0.0], [1.0, 1.0, 1.0]);
        assert!(matches!(
            solve_symmetric_five_band(&mut d, &mut e, &mut f, &mut b),
            Err(Error::NotPositiveDefinite { .. })
        ));
        let (mut d, mut e, mut f, mut b) = ([1.0, 1.0, 1.0], [0.0], [0.0], [1.0, 1.0, 1.0]);
        assert!(matches!(
            solve_symmetric_five_band(&mut d, &mut e, &mut f, &mut b),
            Err(Error::LengthMismatch {
                expected: 2,
                found: 1,
                ..
            })
        ));
        let (mut d, mut b) = ([f64::NAN], [1.0]);
        assert!(solve_symmetric_five_band(&mut d, &mut [], &mut [], &mut b).is_err());
    }

    #[test]
    fn one_and_two_unknowns() {
        let (mut d, mut b) = ([4.0], [2.0]);
        solve_symmetric_five_band(&mut d, &mut [], &mut [], &mut b).unwrap();
        assert_eq!(b, [0.5]);
        // [[2, 1], [1, 2]] x = [3, 3] -> x = [1, 1].
        let (mut d, mut e, mut b) = ([2.0, 2.0], [1.0], [3.0, 3.0]);
        solve_symmetric_five_band(&mut d, &mut e, &mut [], &mut b).unwrap();
        assert!((b[0] - 1.0).abs() < 1e-15 && (b[1] - 1.0).abs() < 1e-15, "{b:?}");
    }
}
