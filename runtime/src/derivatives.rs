//! First- and second-order derivatives a robot provides: RNEA derivatives and
//! the gradient and contracted Hessian of mRNEAc.
//!
//! The traits follow what can be compiled apart (rbdgen-codegen's
//! `Builder::functions`): [`RneaDerivatives`] and [`MrneacDerivatives`] are
//! implemented separately, [`Derivatives`] is their union (blanket impl), and
//! [`ResidualDerivatives`] needs both and [`TaskSpace`].
//!
//! Generated robots implement these with unrolled straight-line code; the
//! generic backend interprets the same intermediate representation, so both
//! backends compute the same operations.

use crate::robot::Robot;
use crate::task::TaskSpace;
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

/// The RNEA derivatives, on top of [`Robot`]: what an embedder that needs
/// `∂tau/∂q`, `∂tau/∂v` alone compiles (`Builder::functions` in
/// rbdgen-codegen). Allocation-free for generated robots.
pub trait RneaDerivatives: Robot {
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
}

/// The first and contracted second derivatives of mRNEAc, on top of
/// [`Robot`]. Allocation-free for generated robots.
pub trait MrneacDerivatives: Robot {
    /// The value and gradient of mRNEAc, in one reverse sweep.
    fn mrneac_grad(&mut self, args: MrneacArgs<'_>, grad: MrneacGrad<'_>) -> f64;

    /// The Hessian blocks of mRNEAc (forward-over-reverse), O(n²).
    fn mrneac_hess(&mut self, args: MrneacArgs<'_>, hess: MrneacHess<'_>);
}

/// Every derivative of the dynamics: [`RneaDerivatives`] and
/// [`MrneacDerivatives`] together, implemented for every robot that has both
/// (a blanket impl; implement the two parts, never this).
pub trait Derivatives: RneaDerivatives + MrneacDerivatives {}

impl<R: RneaDerivatives + MrneacDerivatives + ?Sized> Derivatives for R {}

/// Jacobians of the contact inverse-dynamics residual, the pieces of the
/// forward-dynamics partials: `tau_c = RNEA(q, v, a) - Jcᵀ lambda` and the
/// contact acceleration `a_c = Jc a + drift`.
#[derive(Debug)]
pub struct ContactIdJacobians<'a> {
    /// `∂tau_c/∂q`, nv × nv.
    pub dtau_dq: DMatrixViewMut<'a, f64>,
    /// `∂tau_c/∂v`, nv × nv.
    pub dtau_dv: DMatrixViewMut<'a, f64>,
    /// `∂a_c/∂q`, rows × nv.
    pub dacc_dq: DMatrixViewMut<'a, f64>,
    /// `∂a_c/∂v`, rows × nv.
    pub dacc_dv: DMatrixViewMut<'a, f64>,
}

/// Arguments of the impact residual scalar
/// `s_imp = muᵀ (H(q) d - Jc(q)ᵀ impulse) + piᵀ Jc(q) u`.
#[derive(Clone, Copy, Debug)]
pub struct ImpactArgs<'a> {
    /// Coordinates.
    pub q: &'a [f64],
    /// The velocity jump `v⁺ - v⁻` (multiplies `H`).
    pub d: &'a [f64],
    /// The post-impact velocity `v⁺` (multiplies `Jc`).
    pub u: &'a [f64],
    /// The contact impulse.
    pub impulse: &'a [f64],
    /// Multiplier of the momentum residual.
    pub mu: &'a [f64],
    /// Multiplier of the contact-velocity residual.
    pub pi: &'a [f64],
}

/// q-Jacobians of the impact residual.
#[derive(Debug)]
pub struct ImpactJacobians<'a> {
    /// `∂(H d - Jcᵀ impulse)/∂q`, nv × nv.
    pub dtau_dq: DMatrixViewMut<'a, f64>,
    /// `∂(Jc u)/∂q`, rows × nv.
    pub dvel_dq: DMatrixViewMut<'a, f64>,
}

/// Hessian blocks of `s_imp` (rows q).
#[derive(Debug)]
pub struct ImpactHess<'a> {
    /// `∂²s/∂q²`.
    pub qq: DMatrixViewMut<'a, f64>,
    /// `∂²s/∂q∂d`.
    pub qd: DMatrixViewMut<'a, f64>,
    /// `∂²s/∂q∂u`.
    pub qu: DMatrixViewMut<'a, f64>,
    /// `∂²s/∂q∂impulse`, nv × rows.
    pub qimpulse: DMatrixViewMut<'a, f64>,
}

/// The residual derivatives behind the contact-dynamics and impact-map
/// partials ([`crate::ContactPartials`]), and the task-space kinematics
/// ([`TaskSpace`]) behind task-space costs and Baumgarte gains.
pub trait ResidualDerivatives: Derivatives + TaskSpace {
    /// Jacobians of `tau_c` and `a_c` at `(q, v, a, lambda)`.
    fn contact_id_derivatives(
        &mut self,
        q: &[f64],
        v: &[f64],
        a: &[f64],
        lambda: &[f64],
        out: ContactIdJacobians<'_>,
    );

    /// q-Jacobians of the impact residual.
    fn impact_derivatives(
        &mut self,
        q: &[f64],
        d: &[f64],
        u: &[f64],
        impulse: &[f64],
        out: ImpactJacobians<'_>,
    );

    /// Hessian blocks of the impact residual scalar.
    fn impact_hess(&mut self, args: ImpactArgs<'_>, hess: ImpactHess<'_>);
}
