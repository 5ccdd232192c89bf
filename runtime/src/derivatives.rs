//! First- and second-order derivatives a robot provides: RNEA derivatives and
//! the gradient and contracted Hessian of mRNEAc.
//!
//! Generated robots implement these with unrolled straight-line code; the
//! generic backend interprets the same intermediate representation, so both
//! backends compute the same operations.

use crate::robot::Robot;
use nalgebra::DMatrixViewMut;

/// The arguments of mRNEAc: state, contact forces and the two multipliers.
///
/// `q`, `v`, `a`, `mu` have length [`Robot::nv`]; `lambda` and `pi` have one
/// entry per contact row (contact-then-axis order).
#[derive(Clone, Copy, Debug)]
pub struct MrneacArgs<'a> {
    /// Coordinates.
    pub q: &'a [f64],
    /// Velocities.
    pub v: &'a [f64],
    /// Accelerations.
    pub a: &'a [f64],
    /// Contact forces (environment on robot, world axes).
    pub lambda: &'a [f64],
    /// Multiplier of the inverse-dynamics residual.
    pub mu: &'a [f64],
    /// Multiplier of the contact-acceleration residual.
    pub pi: &'a [f64],
}

/// The gradient of `s = mRNEAc(q, v, a, lambda; mu, pi)`.
#[derive(Debug)]
pub struct MrneacGrad<'a> {
    /// `∂s/∂q`, length nv.
    pub q: &'a mut [f64],
    /// `∂s/∂v`, length nv.
    pub v: &'a mut [f64],
    /// `∂s/∂a` (= `H mu + Jcᵀ pi`), length nv.
    pub a: &'a mut [f64],
    /// `∂s/∂lambda` (= `-Jc mu`), one per contact row.
    pub lambda: &'a mut [f64],
}

/// Blocks of the Hessian of `s = mRNEAc(q, v, a, lambda; mu, pi)`.
///
/// The blocks not listed are structurally zero (`vv`'s partners `va`, `vλ`,
/// and `aa`, `aλ`, `λλ`, because `s` is affine in `a` and `lambda` and
/// `v` enters RNEA without touching `a` or `lambda`).
#[derive(Debug)]
pub struct MrneacHess<'a> {
    /// `∂²s/∂q∂q`, nv × nv, symmetric.
    pub qq: DMatrixViewMut<'a, f64>,
    /// `∂²s/∂q∂v`: rows q, columns v.
    pub qv: DMatrixViewMut<'a, f64>,
    /// `∂²s/∂v∂v`, nv × nv, symmetric.
    pub vv: DMatrixViewMut<'a, f64>,
    /// `∂²s/∂q∂a`: rows q, columns a.
    pub qa: DMatrixViewMut<'a, f64>,
    /// `∂²s/∂q∂lambda`: rows q, columns contact rows.
    pub qlambda: DMatrixViewMut<'a, f64>,
}

/// Derivatives of the dynamics, on top of [`Robot`]. Every method is
/// allocation-free for generated robots.
pub trait Derivatives: Robot {
    /// `∂tau/∂q` and `∂tau/∂v` of `tau = RNEA(q, v, a)` (Pinocchio's
    /// `computeRNEADerivatives`), rows tau, columns coordinates.
    fn rnea_derivatives(
        &mut self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        dq: DMatrixViewMut<'_, f64>,
        dv: DMatrixViewMut<'_, f64>,
    );

    /// The value and gradient of mRNEAc, in one reverse sweep.
    fn mrneac_grad(&mut self, args: MrneacArgs<'_>, grad: MrneacGrad<'_>) -> f64;

    /// The Hessian blocks of mRNEAc (forward-over-reverse), O(n²).
    fn mrneac_hess(&mut self, args: MrneacArgs<'_>, hess: MrneacHess<'_>);
}
