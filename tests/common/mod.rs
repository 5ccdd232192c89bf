//! Shared helpers for the integration tests.
#![allow(dead_code)]

pub mod alloc;
pub mod ddp_model;
pub mod fixtures;

use std::path::{Path, PathBuf};

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `path` relative to the repository root.
pub fn repo(path: impl AsRef<Path>) -> PathBuf {
    root().join(path)
}

/// Max-norm relative error `max|got - want| / max|want|`; with an all-zero
/// `want` the absolute error is returned.
pub fn rel_err(got: &[f64], want: &[f64]) -> f64 {
    assert_eq!(got.len(), want.len(), "length mismatch");
    let scale = want.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let err = got
        .iter()
        .zip(want)
        .fold(0.0f64, |m, (g, w)| m.max((g - w).abs()));
    if scale > 0.0 { err / scale } else { err }
}

/// The deterministic generator of the test states (one shared copy:
/// `rbdgen_runtime::util::SplitMix64`).
#[allow(unused_imports)]
pub use rbdgen_runtime::util::SplitMix64 as Rng;

/// Central difference of `f` along every coordinate of `x` with step `h`:
/// column j is `(f(x + h e_j) - f(x - h e_j)) / 2h`.
pub fn fd_jacobian(
    x: &[f64],
    h: f64,
    mut f: impl FnMut(&[f64]) -> Vec<f64>,
) -> nalgebra::DMatrix<f64> {
    let m = f(x).len();
    let mut out = nalgebra::DMatrix::zeros(m, x.len());
    for j in 0..x.len() {
        let (mut xp, mut xm) = (x.to_vec(), x.to_vec());
        xp[j] += h;
        xm[j] -= h;
        let (fp, fm) = (f(&xp), f(&xm));
        for i in 0..m {
            out[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    out
}
