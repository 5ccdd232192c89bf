//! Small dense factorizations that work in place on preallocated storage.
//!
//! nalgebra's decompositions take their matrix by value; these helpers keep
//! the workspace owned by the caller so a solve never allocates.

use nalgebra::DMatrix;

/// Why a Cholesky factorization stopped.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NotPositiveDefinite {
    /// Index of the first pivot that was not safely positive.
    pub index: usize,
    /// The pivot value found there.
    pub pivot: f64,
}

/// Factors the symmetric positive-definite `a = L Lᵀ` in place: on success
/// the lower triangle holds `L` (the strict upper triangle is left as is).
///
/// A pivot `<= rel_tol * max(diag(a))` (or not finite) is reported as
/// [`NotPositiveDefinite`], so a rank-deficient matrix is caught before it
/// produces huge or non-finite solutions.
pub fn cholesky_in_place(a: &mut DMatrix<f64>, rel_tol: f64) -> Result<(), NotPositiveDefinite> {
    let n = a.nrows();
    assert_eq!(n, a.ncols(), "cholesky_in_place needs a square matrix");
    let scale = (0..n).map(|i| a[(i, i)].abs()).fold(0.0, f64::max);
    let floor = rel_tol * scale;
    let s = a.as_mut_slice();
    // left-looking, by columns: a[j.., j] -= Σ_k<j a[j.., k] a[j, k]
    for j in 0..n {
        let (done, rest) = s.split_at_mut(j * n);
        let colj = &mut rest[..n];
        for k in 0..j {
            let colk = &done[k * n..(k + 1) * n];
            let ljk = colk[j];
            for (x, l) in colj[j..].iter_mut().zip(&colk[j..]) {
                *x -= l * ljk;
            }
        }
        let d = colj[j];
        if !d.is_finite() || d <= floor || d <= 0.0 {
            return Err(NotPositiveDefinite { index: j, pivot: d });
        }
        let l = d.sqrt();
        colj[j] = l;
        let inv = 1.0 / l;
        colj[j + 1..].iter_mut().for_each(|x| *x *= inv);
    }
    Ok(())
}

/// Solves `L Lᵀ x = b` in place, with `L` the lower triangle of `l`.
///
/// Column-oriented (contiguous column slices of the column-major factor), so
/// both sweeps vectorize.
pub fn cholesky_solve_in_place(l: &DMatrix<f64>, b: &mut [f64]) {
    let n = l.nrows();
    assert_eq!(b.len(), n, "right-hand side has the wrong length");
    let ls = l.as_slice();
    // L y = b: axpy with each column below the diagonal
    for k in 0..n {
        let col = &ls[k * n..(k + 1) * n];
        let yk = b[k] / col[k];
        b[k] = yk;
        for (bi, li) in b[k + 1..].iter_mut().zip(&col[k + 1..]) {
            *bi -= yk * li;
        }
    }
    // Lᵀ x = y: dot with each column below the diagonal
    for k in (0..n).rev() {
        let col = &ls[k * n..(k + 1) * n];
        let s = dot(&col[k + 1..], &b[k + 1..]);
        b[k] = (b[k] - s) / col[k];
    }
}

/// Solves `L Lᵀ xₖ = bₖ` in place for every *row* `bₖ` of `bt` (`m × n`,
/// one right-hand side per row). Every step is an axpy over a contiguous
/// column of `bt`, across all right-hand sides at once, so it vectorizes and
/// has no dependency chains.
pub fn cholesky_solve_rows_in_place(l: &DMatrix<f64>, bt: &mut DMatrix<f64>) {
    let n = l.nrows();
    assert_eq!(bt.ncols(), n, "right-hand sides have the wrong length");
    let m = bt.nrows();
    if m == 0 {
        return;
    }
    let ls = l.as_slice();
    let xs = bt.as_mut_slice();
    // L Y = B
    for k in 0..n {
        let inv = 1.0 / ls[k + n * k];
        let (head, tail) = xs.split_at_mut((k + 1) * m);
        let yk = &mut head[k * m..];
        yk.iter_mut().for_each(|x| *x *= inv);
        for i in k + 1..n {
            let lik = ls[i + n * k];
            if lik != 0.0 {
                let xi = &mut tail[(i - k - 1) * m..(i - k) * m];
                for (a, b) in xi.iter_mut().zip(yk.iter()) {
                    *a -= lik * b;
                }
            }
        }
    }
    // Lᵀ X = Y
    for k in (0..n).rev() {
        let (head, tail) = xs.split_at_mut((k + 1) * m);
        let xk = &mut head[k * m..];
        for i in k + 1..n {
            let lik = ls[i + n * k];
            if lik != 0.0 {
                let xi = &tail[(i - k - 1) * m..(i - k) * m];
                for (a, b) in xk.iter_mut().zip(xi) {
                    *a -= lik * b;
                }
            }
        }
        let inv = 1.0 / ls[k + n * k];
        xk.iter_mut().for_each(|x| *x *= inv);
    }
}

/// Marks "no parent" in the parent arrays of the tree-sparse routines.
pub const NO_PARENT: usize = usize::MAX;

/// Featherstone's `LᵀL` factorization of a joint-space mass matrix in place
/// (lower triangle), exploiting branch-induced sparsity: `H[i, j]` is non-zero
/// only when one coordinate is an ancestor of the other, and `L` has exactly
/// that pattern (no fill-in). `parent[i] < i` or [`NO_PARENT`]. Entries of the
/// lower triangle off the pattern are ignored. Fails like
/// [`cholesky_in_place`], with the pivot's coordinate.
pub fn ltl_in_place(
    h: &mut DMatrix<f64>,
    parent: &[usize],
    rel_tol: f64,
) -> Result<(), NotPositiveDefinite> {
    let n = h.nrows();
    assert_eq!(n, h.ncols(), "ltl_in_place needs a square matrix");
    assert_eq!(parent.len(), n, "one parent per coordinate");
    let scale = (0..n).map(|i| h[(i, i)].abs()).fold(0.0, f64::max);
    let floor = rel_tol * scale;
    for k in (0..n).rev() {
        let d = h[(k, k)];
        if !d.is_finite() || d <= floor || d <= 0.0 {
            return Err(NotPositiveDefinite { index: k, pivot: d });
        }
        let l = d.sqrt();
        h[(k, k)] = l;
        let mut i = parent[k];
        while i != NO_PARENT {
            h[(k, i)] /= l;
            i = parent[i];
        }
        let mut i = parent[k];
        while i != NO_PARENT {
            let hki = h[(k, i)];
            let mut j = i;
            while j != NO_PARENT {
                h[(i, j)] -= hki * h[(k, j)];
                j = parent[j];
            }
            i = parent[i];
        }
    }
    Ok(())
}

/// Solves `Lᵀ L x = b` in place with the factor of [`ltl_in_place`].
pub fn ltl_solve_in_place(l: &DMatrix<f64>, parent: &[usize], b: &mut [f64]) {
    let n = l.nrows();
    assert_eq!(b.len(), n, "right-hand side has the wrong length");
    // Lᵀ y = b, leaves first
    for k in (0..n).rev() {
        b[k] /= l[(k, k)];
        let mut i = parent[k];
        while i != NO_PARENT {
            b[i] -= l[(k, i)] * b[k];
            i = parent[i];
        }
    }
    // L x = y, root first
    for k in 0..n {
        let mut i = parent[k];
        let mut s = b[k];
        while i != NO_PARENT {
            s -= l[(k, i)] * b[i];
            i = parent[i];
        }
        b[k] = s / l[(k, k)];
    }
}

/// [`ltl_solve_in_place`] for every row of `bt` (`m × n`), vectorized across
/// the right-hand sides.
pub fn ltl_solve_rows_in_place(l: &DMatrix<f64>, parent: &[usize], bt: &mut DMatrix<f64>) {
    let n = l.nrows();
    assert_eq!(bt.ncols(), n, "right-hand sides have the wrong length");
    let m = bt.nrows();
    if m == 0 {
        return;
    }
    let xs = bt.as_mut_slice();
    for k in (0..n).rev() {
        let inv = 1.0 / l[(k, k)];
        xs[k * m..(k + 1) * m].iter_mut().for_each(|x| *x *= inv);
        let mut i = parent[k];
        while i != NO_PARENT {
            // i < k: column i lies before column k
            let lki = l[(k, i)];
            let (head, tail) = xs.split_at_mut(k * m);
            for (a, b) in head[i * m..(i + 1) * m].iter_mut().zip(&tail[..m]) {
                *a -= lki * b;
            }
            i = parent[i];
        }
    }
    for k in 0..n {
        let mut i = parent[k];
        while i != NO_PARENT {
            let lki = l[(k, i)];
            let (head, tail) = xs.split_at_mut(k * m);
            for (a, b) in tail[..m].iter_mut().zip(&head[i * m..(i + 1) * m]) {
                *a -= lki * b;
            }
            i = parent[i];
        }
        let inv = 1.0 / l[(k, k)];
        xs[k * m..(k + 1) * m].iter_mut().for_each(|x| *x *= inv);
    }
}

/// `x · y` with four independent accumulators (a sequential sum is bound by
/// the latency of one addition per element).
#[inline]
fn dot(x: &[f64], y: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (xc, xr) = x.split_at(x.len() / 4 * 4);
    let (yc, yr) = y.split_at(xc.len());
    for (a, b) in xc.chunks_exact(4).zip(yc.chunks_exact(4)) {
        for k in 0..4 {
            acc[k] += a[k] * b[k];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (a, b) in xr.iter().zip(yr) {
        s += a * b;
    }
    s
}

/// `out += α a b` for column-major blocks: `a` is `m × k` (leading
/// dimension `lda`), `b` is `k × n` (`ldb`), `out` is `m × n` (`ldo`); each
/// slice starts at the block's first entry. Register-blocked: `8 × 4`
/// tiles of `out` are accumulated in registers over all of `k` (the
/// compiler vectorizes the fixed-size tile, with fused multiply-adds where
/// the target has them; larger tiles spill), with `4`-, `2`- and `1`-row
/// and `1`-column tiles at the edges.
pub fn gemm_nn_add(
    (m, n, k): (usize, usize, usize),
    alpha: f64,
    (a, lda): (&[f64], usize),
    (b, ldb): (&[f64], usize),
    (out, ldo): (&mut [f64], usize),
) {
    if m == 0 || n == 0 || k == 0 {
        return;
    }
    let mut j = 0;
    while j + 4 <= n {
        rows::<4>(m, k, j, alpha, (a, lda), (b, ldb), (out, ldo));
        j += 4;
    }
    while j < n {
        rows::<1>(m, k, j, alpha, (a, lda), (b, ldb), (out, ldo));
        j += 1;
    }
}

/// The tiles of `NR` columns starting at column `j`, over all rows.
#[inline(always)]
fn rows<const NR: usize>(
    m: usize,
    k: usize,
    j: usize,
    alpha: f64,
    a: (&[f64], usize),
    b: (&[f64], usize),
    out: (&mut [f64], usize),
) {
    let mut i = 0;
    let (o, ldo) = out;
    while i + 8 <= m {
        tile::<8, NR>(i, j, k, alpha, a, b, (&mut *o, ldo));
        i += 8;
    }
    if i + 4 <= m {
        tile::<4, NR>(i, j, k, alpha, a, b, (&mut *o, ldo));
        i += 4;
    }
    if i + 2 <= m {
        tile::<2, NR>(i, j, k, alpha, a, b, (&mut *o, ldo));
        i += 2;
    }
    if i < m {
        tile::<1, NR>(i, j, k, alpha, a, b, (&mut *o, ldo));
    }
}

/// `a b + c`, fused where the target has a fused multiply-add instruction
/// (elsewhere `f64::mul_add` would be a slow library call).
#[inline(always)]
pub(crate) fn fma(a: f64, b: f64, c: f64) -> f64 {
    #[cfg(any(target_feature = "fma", target_arch = "aarch64"))]
    {
        a.mul_add(b, c)
    }
    #[cfg(not(any(target_feature = "fma", target_arch = "aarch64")))]
    {
        a * b + c
    }
}

/// `out[i.., j..] += α a[i.., :] b[:, j..]` for one `MR × NR` tile.
#[inline(always)]
fn tile<const MR: usize, const NR: usize>(
    i: usize,
    j: usize,
    k: usize,
    alpha: f64,
    (a, lda): (&[f64], usize),
    (b, ldb): (&[f64], usize),
    (out, ldo): (&mut [f64], usize),
) {
    let mut acc = [[0.0f64; MR]; NR];
    for l in 0..k {
        let ac: &[f64; MR] = a[i + l * lda..i + l * lda + MR]
            .try_into()
            .expect("tile inside a");
        for (c, accc) in acc.iter_mut().enumerate() {
            let bl = b[l + (j + c) * ldb];
            for r in 0..MR {
                accc[r] = fma(ac[r], bl, accc[r]);
            }
        }
    }
    for (c, accc) in acc.iter().enumerate() {
        let oc = &mut out[i + (j + c) * ldo..i + (j + c) * ldo + MR];
        for r in 0..MR {
            oc[r] += alpha * accc[r];
        }
    }
}

/// `out += α aᵀ b` for column-major blocks: `a` is `k × m` (`lda`), `b` is
/// `k × n` (`ldb`), `out` is `m × n` (`ldo`). `a` is transposed into
/// `scratch` (at least `m k` entries) and the product runs in axpy form.
pub fn gemm_tn_add(
    (m, n, k): (usize, usize, usize),
    alpha: f64,
    (a, lda): (&[f64], usize),
    b: (&[f64], usize),
    out: (&mut [f64], usize),
    scratch: &mut [f64],
) {
    let t = &mut scratch[..m * k];
    for i in 0..m {
        let col = &a[i * lda..i * lda + k];
        for (l, &x) in col.iter().enumerate() {
            t[i + l * m] = x;
        }
    }
    gemm_nn_add((m, n, k), alpha, (t, m), b, out);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic entries in [-1, 1).
    fn filled(rows: usize, cols: usize, seed: usize) -> DMatrix<f64> {
        DMatrix::from_fn(rows, cols, |i, j| {
            let h = (i * 7919 + j * 104_729 + seed * 15_485_863) % 1000;
            h as f64 / 500.0 - 1.0
        })
    }

    #[test]
    fn block_products_match_nalgebra_on_every_edge_size() {
        // sub-blocks of larger matrices (leading dimensions > rows), every
        // tile remainder, and k = 0
        for m in (1..14).chain([15, 16, 17, 24, 31, 32, 33, 36, 40]) {
            for n in 1..10 {
                for k in 0..7 {
                    let (pad_a, pad_b, pad_o) = (3, 2, 5);
                    let a = filled(m + pad_a, k.max(1), 1);
                    let at = filled(k.max(1) + pad_a, m, 2);
                    let b = filled(k.max(1) + pad_b, n, 3);
                    let o0 = filled(m + pad_o, n, 4);
                    let (ab, atb, bb) = (
                        a.view((0, 0), (m, k)).into_owned(),
                        at.view((0, 0), (k, m)).into_owned(),
                        b.view((0, 0), (k, n)).into_owned(),
                    );
                    let mut o = o0.clone();
                    gemm_nn_add(
                        (m, n, k),
                        0.5,
                        (a.as_slice(), m + pad_a),
                        (b.as_slice(), k.max(1) + pad_b),
                        (o.as_mut_slice(), m + pad_o),
                    );
                    let want = o0.view((0, 0), (m, n)) + &ab * &bb * 0.5;
                    assert!(
                        (o.view((0, 0), (m, n)) - &want).amax() < 1e-13,
                        "nn {m} {n} {k}"
                    );
                    // the padding rows are untouched
                    assert_eq!(o.rows(m, pad_o), o0.rows(m, pad_o));
                    let mut o = o0.clone();
                    let mut scratch = vec![0.0; m * k];
                    gemm_tn_add(
                        (m, n, k),
                        -2.0,
                        (at.as_slice(), k.max(1) + pad_a),
                        (b.as_slice(), k.max(1) + pad_b),
                        (o.as_mut_slice(), m + pad_o),
                        &mut scratch,
                    );
                    let want = o0.view((0, 0), (m, n)) + atb.transpose() * &bb * -2.0;
                    assert!(
                        (o.view((0, 0), (m, n)) - &want).amax() < 1e-13,
                        "tn {m} {n} {k}"
                    );
                }
            }
        }
    }

    #[test]
    fn solves_spd_system() {
        let a = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0]);
        let mut l = a.clone();
        cholesky_in_place(&mut l, 1e-14).unwrap();
        let mut x = [1.0, 2.0, 3.0];
        cholesky_solve_in_place(&l, &mut x);
        let r = &a * nalgebra::DVector::from_column_slice(&x);
        for (ri, bi) in r.iter().zip([1.0, 2.0, 3.0]) {
            assert!((ri - bi).abs() < 1e-14, "{ri} vs {bi}");
        }
    }

    #[test]
    fn row_solves_match_column_solves() {
        let n = 7;
        let a = DMatrix::from_fn(n, n, |i, j| {
            let x = ((i * 7 + j * 3) as f64 * 0.37).sin();
            let y = ((j * 7 + i * 3) as f64 * 0.37).sin();
            x + y + if i == j { 2.0 * n as f64 } else { 0.0 }
        });
        let mut l = a.clone();
        cholesky_in_place(&mut l, 1e-14).unwrap();
        let b = DMatrix::from_fn(5, n, |i, j| ((i + 2 * j) as f64).cos());
        let mut rows = b.clone();
        cholesky_solve_rows_in_place(&l, &mut rows);
        for k in 0..5 {
            let mut x: Vec<f64> = b.row(k).iter().copied().collect();
            cholesky_solve_in_place(&l, &mut x);
            for j in 0..n {
                assert!((rows[(k, j)] - x[j]).abs() < 1e-13);
            }
            // and it solves the system
            let r = &a * nalgebra::DVector::from_column_slice(&x);
            for j in 0..n {
                assert!((r[j] - b[(k, j)]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn ltl_on_a_branched_tree_solves_the_system() {
        // tree: 0 root, 1 and 3 children of 0, 2 child of 1, 4 child of 3
        let parent = [NO_PARENT, 0, 1, 0, 3];
        let anc = |i: usize, j: usize| {
            let (mut a, b) = (i.max(j), i.min(j));
            loop {
                if a == b {
                    return true;
                }
                if parent[a] == NO_PARENT {
                    return false;
                }
                a = parent[a];
            }
        };
        let n = 5;
        // H = Aᵀ A with A tree-sparse lower triangular: branch-sparse SPD
        let a = DMatrix::from_fn(n, n, |i, j| {
            if i == j {
                2.0 + i as f64
            } else if j < i && anc(i, j) {
                0.3 * ((i + j) as f64).sin()
            } else {
                0.0
            }
        });
        let h = a.transpose() * &a;
        for i in 0..n {
            for j in 0..n {
                if !anc(i, j) {
                    assert!(h[(i, j)].abs() < 1e-15);
                }
            }
        }
        let mut l = h.clone();
        ltl_in_place(&mut l, &parent, 1e-14).unwrap();
        let b: Vec<f64> = (0..n).map(|i| (i as f64 * 0.7).cos()).collect();
        let mut x = b.clone();
        ltl_solve_in_place(&l, &parent, &mut x);
        let r = &h * nalgebra::DVector::from_column_slice(&x);
        for i in 0..n {
            assert!((r[i] - b[i]).abs() < 1e-12, "{} vs {}", r[i], b[i]);
        }
        let mut bt = DMatrix::from_fn(3, n, |k, i| b[i] * (k as f64 + 1.0));
        ltl_solve_rows_in_place(&l, &parent, &mut bt);
        for k in 0..3 {
            for i in 0..n {
                assert!((bt[(k, i)] - x[i] * (k as f64 + 1.0)).abs() < 1e-12);
            }
        }
        // a chain parent array is always valid (dense)
        let chain = [NO_PARENT, 0, 1, 2, 3];
        let mut l = h.clone();
        ltl_in_place(&mut l, &chain, 1e-14).unwrap();
        let mut y = b.clone();
        ltl_solve_in_place(&l, &chain, &mut y);
        for i in 0..n {
            assert!((y[i] - x[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn rejects_singular() {
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
        let mut l = a.clone();
        let err = cholesky_in_place(&mut l, 1e-12).unwrap_err();
        assert_eq!(err.index, 1);
    }
}
