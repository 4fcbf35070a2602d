//! Dense Cholesky factorisation `A = L Lᵀ` in place, for the small symmetric positive definite matrices
//! of the dynamics (`M(q)`, `M_θ`), and the triangular solves that use it.
//!
//! Hand-written because nalgebra's generic `Cholesky` on a dynamic 7 × 7 matrix costs several hundred
//! nanoseconds, most of the impact map's budget; this one works on the column-major slice (Golub & Van
//! Loan, *Matrix Computations*, Alg. 4.2.1) and allocates nothing. Checked against nalgebra in the tests.

use nalgebra::{DMatrix, DVector};

/// Overwrite the lower triangle of the SPD matrix `a` with `L` (`A = L Lᵀ`); the strict upper triangle
/// is left untouched. Returns `false` (and leaves `a` partly overwritten) if a pivot is not positive.
pub fn factor_in_place(a: &mut DMatrix<f64>) -> bool {
    let n = a.nrows();
    debug_assert_eq!(n, a.ncols());
    let s = a.as_mut_slice(); // column-major: (i, j) at j * n + i
    for j in 0..n {
        let mut d = s[j * n + j];
        for k in 0..j {
            d -= s[k * n + j] * s[k * n + j];
        }
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let d = d.sqrt();
        s[j * n + j] = d;
        let inv = 1.0 / d;
        for i in (j + 1)..n {
            let mut v = s[j * n + i];
            for k in 0..j {
                v -= s[k * n + i] * s[k * n + j];
            }
            s[j * n + i] = v * inv;
        }
    }
    true
}

/// Solve `L z = b` in place (forward substitution) with the factor from [`factor_in_place`].
pub fn forward_substitute(l: &DMatrix<f64>, b: &mut [f64]) {
    let n = l.nrows();
    let s = l.as_slice();
    for i in 0..n {
        let mut v = b[i];
        for k in 0..i {
            v -= s[k * n + i] * b[k];
        }
        b[i] = v / s[i * n + i];
    }
}

/// Solve `Lᵀ x = z` in place (back substitution).
pub fn backward_substitute(l: &DMatrix<f64>, b: &mut [f64]) {
    let n = l.nrows();
    let s = l.as_slice();
    for i in (0..n).rev() {
        let mut v = b[i];
        for k in (i + 1)..n {
            v -= s[i * n + k] * b[k];
        }
        b[i] = v / s[i * n + i];
    }
}

/// Solve `A x = b` in place given the factor of `A`.
pub fn solve_in_place(l: &DMatrix<f64>, b: &mut DVector<f64>) {
    forward_substitute(l, b.as_mut_slice());
    backward_substitute(l, b.as_mut_slice());
}
