//! Small closed-form math the steps and the costs share, written once over
//! a [`Real`] scalar so that `f64` computes values and the forward-mode
//! numbers of [`jet`] their derivatives, by the same operations:
//!
//! * [`jet`]: the [`Real`] trait (implemented by `f64`), [`Jet`] (value,
//!   gradient, optionally the Hessian) and [`Dual`] (its first-order form);
//! * [`zyx`]: the floating root's Z-Y-X Euler angles: the rotation, its
//!   quaternion, the map from the angles' rates to the body angular
//!   velocity and back;
//! * 3-vectors (`[S; 3]`) and row-major 3 × 3 matrices (`[[S; 3]; 3]`):
//!   [`dot`], [`cross`], [`mat_vec`], [`mat_tr_vec`].
//!
//! Plain arrays: nothing allocates. The helpers here and `Zyx`'s methods
//! are `#[inline(always)]`: left to the inliner, the SE(3) step's
//! small-jet passes got slower (steps/se3.rs' ignored timing test).

pub mod jet;
pub mod zyx;

pub use jet::{Dual, Jet, Real};

/// A 3-vector.
pub type V3<S> = [S; 3];
/// A row-major 3 × 3 matrix.
pub type M3<S> = [[S; 3]; 3];

/// `a · b`.
#[inline(always)]
pub fn dot<S: Real>(a: &V3<S>, b: &V3<S>) -> S {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `a × b`.
#[inline(always)]
pub fn cross<S: Real>(a: &V3<S>, b: &V3<S>) -> V3<S> {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// `r v`.
#[inline(always)]
pub fn mat_vec<S: Real>(r: &M3<S>, v: &V3<S>) -> V3<S> {
    [dot(&r[0], v), dot(&r[1], v), dot(&r[2], v)]
}

/// `rᵀ v`.
#[inline(always)]
pub fn mat_tr_vec<S: Real>(r: &M3<S>, v: &V3<S>) -> V3<S> {
    std::array::from_fn(|j| r[0][j] * v[0] + r[1][j] * v[1] + r[2][j] * v[2])
}
