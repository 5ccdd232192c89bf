//! The scalar the dynamics algorithms are written over.
//!
//! `f64` runs them numerically (the generic backend); a recording symbolic
//! scalar runs the very same code to trace it into the IR the generator
//! differentiates and emits. The algorithms use only the operations below:
//! no division, no square root, no branches on values.

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

/// A number the dynamics algorithms can compute with.
pub trait Scalar:
    Copy
    + Debug
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + SubAssign
{
    /// The constant `x`. Model constants (masses, offsets, axes) enter
    /// through this, so a tracing scalar can fold them.
    fn constant(x: f64) -> Self;
    /// Sine.
    fn sin(self) -> Self;
    /// Cosine.
    fn cos(self) -> Self;

    /// The constant zero.
    #[inline]
    fn zero() -> Self {
        Self::constant(0.0)
    }
}

impl Scalar for f64 {
    #[inline]
    fn constant(x: f64) -> Self {
        x
    }
    #[inline]
    fn sin(self) -> Self {
        f64::sin(self)
    }
    #[inline]
    fn cos(self) -> Self {
        f64::cos(self)
    }
}
