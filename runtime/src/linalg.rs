//! Small dense factorizations that work in place on preallocated storage.
//!
//! nalgebra's decompositions take their matrix by value; these helpers keep
//! the workspace owned by the caller so a solve never allocates.

use nalgebra::{DMatrix, DMatrixViewMut};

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
pub fn cholesky_in_place(
    mut a: DMatrixViewMut<'_, f64>,
    rel_tol: f64,
) -> Result<(), NotPositiveDefinite> {
    let n = a.nrows();
    assert_eq!(n, a.ncols(), "cholesky_in_place needs a square matrix");
    let scale = (0..n).map(|i| a[(i, i)].abs()).fold(0.0, f64::max);
    let floor = rel_tol * scale;
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= a[(j, k)] * a[(j, k)];
        }
        if !d.is_finite() || d <= floor || d <= 0.0 {
            return Err(NotPositiveDefinite { index: j, pivot: d });
        }
        let l = d.sqrt();
        a[(j, j)] = l;
        for i in j + 1..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= a[(i, k)] * a[(j, k)];
            }
            a[(i, j)] = s / l;
        }
    }
    Ok(())
}

/// Solves `L Lᵀ x = b` in place, with `L` the lower triangle of `l`.
pub fn cholesky_solve_in_place(l: &DMatrix<f64>, b: &mut [f64]) {
    let n = l.nrows();
    assert_eq!(b.len(), n, "right-hand side has the wrong length");
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[(i, k)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[(k, i)] * b[k];
        }
        b[i] = s / l[(i, i)];
    }
}

/// Solves `L Lᵀ X = B` in place for every column of `b`.
pub fn cholesky_solve_columns_in_place(l: &DMatrix<f64>, b: &mut DMatrix<f64>) {
    assert_eq!(
        b.nrows(),
        l.nrows(),
        "right-hand side has the wrong row count"
    );
    let n = b.nrows();
    for col in b.as_mut_slice().chunks_exact_mut(n.max(1)) {
        cholesky_solve_in_place(l, col);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solves_spd_system() {
        let a = DMatrix::from_row_slice(3, 3, &[4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 2.0]);
        let mut l = a.clone();
        cholesky_in_place(l.as_view_mut(), 1e-14).unwrap();
        let mut x = [1.0, 2.0, 3.0];
        cholesky_solve_in_place(&l, &mut x);
        let r = &a * nalgebra::DVector::from_column_slice(&x);
        for (ri, bi) in r.iter().zip([1.0, 2.0, 3.0]) {
            assert!((ri - bi).abs() < 1e-14, "{ri} vs {bi}");
        }
    }

    #[test]
    fn rejects_singular() {
        let a = DMatrix::from_row_slice(2, 2, &[1.0, 1.0, 1.0, 1.0]);
        let mut l = a.clone();
        let err = cholesky_in_place(l.as_view_mut(), 1e-12).unwrap_err();
        assert_eq!(err.index, 1);
    }
}
