//! Dense Cholesky factorisation `A = L Lᵀ` in place, for the small symmetric positive definite matrices
//! of the dynamics (`M(q)`, `M_θ`), and the triangular solves that use it.
//!
//! Hand-written because nalgebra's generic `Cholesky` on a dynamic 7 × 7 matrix costs several hundred
//! nanoseconds, most of the impact map's budget; this one works on the column-major slice (Golub & Van
//! Loan, *Matrix Computations*, Alg. 4.2.1) and allocates nothing. For `n ≤ 8` (every arm of this
//! project: planar RRR, Panda) each routine runs a copy compiled for that size, with the loops fully
//! unrolled and no bounds checks (the factor in the outer-product, right-looking order, whose column
//! updates run several lanes at a time, with the same bits as the dot-product order: checked in this
//! file's tests); larger `n` take the dot-product loops on dynamic sizes. Checked against
//! nalgebra in the tests, for every size from 1 to 14.

use multiversion::multiversion;
use nalgebra::{DMatrix, DVector};

/// Call `$f::<N>($args)` for the matrix size `$n` when `$n ≤ 8`, else `$dynamic($args, $n)`.
macro_rules! by_size {
    ($n:expr, $f:ident, $dynamic:ident, $($arg:expr),*) => {
        match $n {
            1 => $f::<1>($($arg),*),
            2 => $f::<2>($($arg),*),
            3 => $f::<3>($($arg),*),
            4 => $f::<4>($($arg),*),
            5 => $f::<5>($($arg),*),
            6 => $f::<6>($($arg),*),
            7 => $f::<7>($($arg),*),
            8 => $f::<8>($($arg),*),
            n => $dynamic($($arg),*, n),
        }
    };
}

/// Overwrite the lower triangle of the SPD matrix `a` with `L` (`A = L Lᵀ`); the strict upper triangle
/// is left untouched. Returns `false` (and leaves `a` partly overwritten) if a pivot is not positive.
#[multiversion(targets("x86_64+avx+avx2"))]
pub fn factor_in_place(a: &mut DMatrix<f64>) -> bool {
    let n = a.nrows();
    debug_assert_eq!(n, a.ncols());
    by_size!(n, factor_fixed, factor_dynamic, a.as_mut_slice())
}

/// Solve `L z = b` in place (forward substitution) with the factor from [`factor_in_place`].
/// Always inlined, so it is compiled with its caller's target features (the AVX2 copies of `predict` and
/// [`solve_in_place`]) without a dispatch of its own.
#[inline(always)]
pub fn forward_substitute(l: &DMatrix<f64>, b: &mut [f64]) {
    let n = l.nrows();
    assert_eq!(b.len(), n, "forward_substitute: b has the factor's size");
    by_size!(n, forward_fixed, forward_dynamic, l.as_slice(), b)
}

/// Solve `Lᵀ x = z` in place (back substitution); always inlined like [`forward_substitute`].
#[inline(always)]
pub fn backward_substitute(l: &DMatrix<f64>, b: &mut [f64]) {
    let n = l.nrows();
    assert_eq!(b.len(), n, "backward_substitute: b has the factor's size");
    by_size!(n, backward_fixed, backward_dynamic, l.as_slice(), b)
}

/// [`forward_substitute`] with each division by a pivot `L_ii` replaced by a multiplication by its
/// reciprocal `inv[i]` ([`diagonal_reciprocals`]): the substitution's dependency chain then holds
/// multiplications, not divisions (a division's latency is several times a multiplication's). Rounds
/// twice where the division rounds once (last bits). Always inlined, like [`forward_substitute`].
#[inline(always)]
pub fn forward_substitute_with_reciprocals(l: &DMatrix<f64>, inv: &[f64], b: &mut [f64]) {
    let n = l.nrows();
    assert!(
        b.len() == n && inv.len() == n,
        "forward_substitute_with_reciprocals: b and inv have the factor's size"
    );
    by_size!(
        n,
        forward_recip_fixed,
        forward_recip_dynamic,
        l.as_slice(),
        inv,
        b
    )
}

/// [`backward_substitute`] with reciprocal pivots, like [`forward_substitute_with_reciprocals`].
#[inline(always)]
pub fn backward_substitute_with_reciprocals(l: &DMatrix<f64>, inv: &[f64], b: &mut [f64]) {
    let n = l.nrows();
    assert!(
        b.len() == n && inv.len() == n,
        "backward_substitute_with_reciprocals: b and inv have the factor's size"
    );
    by_size!(
        n,
        backward_recip_fixed,
        backward_recip_dynamic,
        l.as_slice(),
        inv,
        b
    )
}

/// Solve `A x = b` in place given the factor of `A`.
#[inline]
pub fn solve_in_place(l: &DMatrix<f64>, b: &mut DVector<f64>) {
    solve_slice_in_place(l, b.as_mut_slice());
}

/// [`solve_in_place`] on a slice of `n` entries (the simulator solves into a block of its state
/// derivative).
#[multiversion(targets("x86_64+avx+avx2"))]
pub fn solve_slice_in_place(l: &DMatrix<f64>, b: &mut [f64]) {
    forward_substitute(l, b);
    backward_substitute(l, b);
}

/// The reciprocals of the factor's diagonal, `inv[i] = 1 / L_ii`, for
/// [`solve_slice_with_reciprocals`].
pub fn diagonal_reciprocals(l: &DMatrix<f64>, inv: &mut [f64]) {
    let n = l.nrows();
    assert_eq!(
        inv.len(),
        n,
        "diagonal_reciprocals: inv has the factor's size"
    );
    for (i, r) in inv.iter_mut().enumerate() {
        *r = 1.0 / l[(i, i)];
    }
}

/// [`solve_slice_in_place`] with each division by a pivot `L_ii` replaced by a multiplication by its
/// reciprocal `inv[i]` ([`diagonal_reciprocals`]), for a factor that is solved with many times (the
/// simulator's frozen `M(q_m)`: 16 or more solves per factor with its 4-step windows). A division's latency sits on the
/// substitutions' dependency chain, a multiplication's is a fraction of it. `v · (1/L_ii)` rounds twice
/// where `v / L_ii` rounds once, so the result differs from [`solve_slice_in_place`]'s in the last bits
/// (checked in `tests/dynamics.rs`).
#[multiversion(targets("x86_64+avx+avx2"))]
pub fn solve_slice_with_reciprocals(l: &DMatrix<f64>, inv: &[f64], b: &mut [f64]) {
    let n = l.nrows();
    assert!(
        b.len() == n && inv.len() == n,
        "solve_slice_with_reciprocals: b and inv have the factor's size"
    );
    by_size!(
        n,
        solve_recip_fixed,
        solve_recip_dynamic,
        l.as_slice(),
        inv,
        b
    )
}

#[inline(always)]
fn solve_recip_fixed<const N: usize>(s: &[f64], inv: &[f64], b: &mut [f64]) {
    forward_recip_fixed::<N>(s, inv, b);
    backward_recip_fixed::<N>(s, inv, b);
}

#[inline(always)]
fn forward_recip_fixed<const N: usize>(s: &[f64], inv: &[f64], b: &mut [f64]) {
    let inv: &[f64; N] = inv.try_into().expect("inv of length N");
    forward_pass::<N>(s, b, |i, v| v * inv[i]);
}

#[inline(always)]
fn backward_recip_fixed<const N: usize>(s: &[f64], inv: &[f64], b: &mut [f64]) {
    let inv: &[f64; N] = inv.try_into().expect("inv of length N");
    backward_pass::<N>(s, b, |i, v| v * inv[i]);
}

fn forward_recip_dynamic(s: &[f64], inv: &[f64], b: &mut [f64], n: usize) {
    forward_pass_dynamic(s, b, n, |i, v| v * inv[i]);
}

fn backward_recip_dynamic(s: &[f64], inv: &[f64], b: &mut [f64], n: usize) {
    backward_pass_dynamic(s, b, n, |i, v| v * inv[i]);
}

fn solve_recip_dynamic(s: &[f64], inv: &[f64], b: &mut [f64], n: usize) {
    forward_recip_dynamic(s, inv, b, n);
    backward_recip_dynamic(s, inv, b, n);
}

/// The column-major `N × N` slice as `N` columns.
#[inline(always)]
fn columns<const N: usize>(s: &[f64]) -> &[[f64; N]; N] {
    let (cols, _) = s.as_chunks::<N>();
    cols.try_into().expect("an N × N matrix")
}

/// Right-looking (outer-product) form: column `j` is scaled by the pivot's reciprocal (`1/L_jj`, from
/// [`root_and_reciprocal`]), then subtracted from the trailing columns, `A_ik -= L_ij L_kj` (k > j,
/// i ≥ k): contiguous column updates the compiler runs several lanes at a time. Every entry receives the same subtractions in the same order (`j`
/// ascending) as in the left-looking dot-product form, so the result has the same bits.
#[inline(always)]
fn factor_fixed<const N: usize>(s: &mut [f64]) -> bool {
    let (cols, _) = s.as_chunks_mut::<N>();
    let c: &mut [[f64; N]; N] = cols.try_into().expect("an N × N matrix");
    let mut pivots = 0.0;
    for j in 0..N {
        let d = c[j][j];
        // NaN fails here too; an infinite pivot is caught by the sum below
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let (root, inv) = root_and_reciprocal(d);
        // the square roots: at most 1.34e154 each, so a sum of finite ones cannot overflow
        pivots += root;
        c[j][j] = root;
        let (head, tail) = c.split_at_mut(j + 1);
        let cj = &mut head[j];
        for v in &mut cj[j + 1..] {
            *v *= inv;
        }
        for (ck, k) in tail.iter_mut().zip(j + 1..) {
            let l = cj[k];
            for i in k..N {
                ck[i] -= cj[i] * l;
            }
        }
    }
    // every entry below the diagonal enters a later pivot (`d -= L_ij²`), so a non-finite entry shows
    // as a NaN or non-positive pivot; only an infinite pivot itself is left, which this sum of the
    // pivots' square roots catches (one classification instead of one per column)
    pivots < f64::INFINITY
}

/// `L z = b` in place over the `N × N` column-major factor `s`, `pivot(i, v)` the last step of row `i`
/// (`v / L_ii`, or `v · (1/L_ii)`): the one forward substitution of both solves.
#[inline(always)]
fn forward_pass<const N: usize>(s: &[f64], b: &mut [f64], pivot: impl Fn(usize, f64) -> f64) {
    let c = columns::<N>(s);
    let b: &mut [f64; N] = b.try_into().expect("b of length N");
    for i in 0..N {
        let mut v = b[i];
        for k in 0..i {
            v -= c[k][i] * b[k];
        }
        b[i] = pivot(i, v);
    }
}

/// `Lᵀ x = z` in place, like [`forward_pass`].
#[inline(always)]
fn backward_pass<const N: usize>(s: &[f64], b: &mut [f64], pivot: impl Fn(usize, f64) -> f64) {
    let c = columns::<N>(s);
    let b: &mut [f64; N] = b.try_into().expect("b of length N");
    for i in (0..N).rev() {
        let mut v = b[i];
        for k in (i + 1)..N {
            v -= c[i][k] * b[k];
        }
        b[i] = pivot(i, v);
    }
}

#[inline(always)]
fn forward_fixed<const N: usize>(s: &[f64], b: &mut [f64]) {
    forward_pass::<N>(s, b, |i, v| v / s[i * (N + 1)]);
}

#[inline(always)]
fn backward_fixed<const N: usize>(s: &[f64], b: &mut [f64]) {
    backward_pass::<N>(s, b, |i, v| v / s[i * (N + 1)]);
}

/// `(√d, 1/√d)` for a pivot `d > 0`, the reciprocal as `√d · (1/d)`: the division and the square root
/// do not wait for each other, which shortens the factor's dependency chain (one per column) by a
/// division. Rounds three times where `1/√d` rounds twice (within 2 ε of it).
#[inline(always)]
fn root_and_reciprocal(d: f64) -> (f64, f64) {
    let root = d.sqrt();
    (root, root * (1.0 / d))
}

fn factor_dynamic(s: &mut [f64], n: usize) -> bool {
    // column-major: (i, j) at j * n + i
    for j in 0..n {
        let mut d = s[j * n + j];
        for k in 0..j {
            d -= s[k * n + j] * s[k * n + j];
        }
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let (root, inv) = root_and_reciprocal(d);
        s[j * n + j] = root;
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

/// [`forward_pass`] on a dynamic size.
#[inline(always)]
fn forward_pass_dynamic(s: &[f64], b: &mut [f64], n: usize, pivot: impl Fn(usize, f64) -> f64) {
    for i in 0..n {
        let mut v = b[i];
        for k in 0..i {
            v -= s[k * n + i] * b[k];
        }
        b[i] = pivot(i, v);
    }
}

/// [`backward_pass`] on a dynamic size.
#[inline(always)]
fn backward_pass_dynamic(s: &[f64], b: &mut [f64], n: usize, pivot: impl Fn(usize, f64) -> f64) {
    for i in (0..n).rev() {
        let mut v = b[i];
        for k in (i + 1)..n {
            v -= s[i * n + k] * b[k];
        }
        b[i] = pivot(i, v);
    }
}

fn forward_dynamic(s: &[f64], b: &mut [f64], n: usize) {
    forward_pass_dynamic(s, b, n, |i, v| v / s[i * n + i]);
}

fn backward_dynamic(s: &[f64], b: &mut [f64], n: usize) {
    backward_pass_dynamic(s, b, n, |i, v| v / s[i * n + i]);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic SPD matrix `B Bᵀ + n 1` of size `n` (B from a fixed linear congruential
    /// sequence).
    fn spd(n: usize, seed: u64) -> DMatrix<f64> {
        let mut x = seed;
        let b = DMatrix::from_fn(n, n, |_, _| {
            x = x
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (x >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        });
        &b * b.transpose() + DMatrix::identity(n, n) * n as f64
    }

    #[test]
    fn the_right_looking_fixed_factor_has_the_left_looking_factors_bits() {
        for n in 1..=8 {
            for seed in 0..20 {
                let a = spd(n, seed);
                let (mut fixed, mut dynamic) = (a.clone(), a.clone());
                assert!(factor_in_place(&mut fixed));
                assert!(factor_dynamic(dynamic.as_mut_slice(), n));
                for j in 0..n {
                    for i in j..n {
                        assert_eq!(
                            fixed[(i, j)].to_bits(),
                            dynamic[(i, j)].to_bits(),
                            "n = {n}, seed {seed}, L[{i}][{j}]"
                        );
                    }
                }
            }
        }
    }
}
