//! Test helpers shared by rbdgen's crates (dev-only, never published): the
//! deterministic [`Rng`], central differences ([`fd_jacobian`]),
//! [`rel_err`], repository paths ([`repo`]), the shipped models of
//! `models/` on the generic backend ([`generic_robot`], [`model`],
//! [`effort_limits`]), the counting allocator behind every no-allocation
//! test ([`alloc`]) and the asserting wrappers of `rbdgen_ddp::check`
//! ([`ddp_model`]).
//!
//! A dev-dependency of the root package, rbdgen-ddp and rbdgen-gaits; it
//! depends on neither the root package nor the gaits, so every crate's
//! tests can use it.

pub mod alloc;
pub mod ddp_model;

use rbdgen_codegen::{GenericRobot, Model};
use std::path::{Path, PathBuf};

/// The repository root (the workspace's).
pub fn root() -> PathBuf {
    let kit = Path::new(env!("CARGO_MANIFEST_DIR"));
    kit.parent().and_then(Path::parent).unwrap().to_path_buf()
}

/// `path` relative to the repository root.
pub fn repo(path: impl AsRef<Path>) -> PathBuf {
    root().join(path)
}

/// Makes the repository root the current directory (idempotent), for tests
/// whose fixtures and messages name paths relative to it.
pub fn at_repo_root() {
    std::env::set_current_dir(root()).expect("the repository root exists");
}

/// The shipped model `models/NAME.urdf` with its sidecar.
pub fn model(name: &str) -> Model {
    rbdgen_codegen::load(repo(format!("models/{name}.urdf")))
        .unwrap_or_else(|e| panic!("models/{name}.urdf: {e}"))
}

/// The shipped model `name` on the generic backend, the sidecar's contacts
/// active (what `rbdgen::robots::NAME::Generated` computes, interpreted).
pub fn generic_robot(name: &str) -> GenericRobot {
    GenericRobot::new(model(name))
}

/// The URDF effort limits of the actuated joints of `model`, in control
/// order (`None` unless every one has a positive one): the same as
/// `rbdgen::robots::effort_limits` for a shipped model.
pub fn effort_limits(model: &Model) -> Option<Vec<f64>> {
    model
        .bodies
        .iter()
        .filter(|b| b.actuated)
        .map(|b| b.effort.filter(|e| *e > 0.0))
        .collect()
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
