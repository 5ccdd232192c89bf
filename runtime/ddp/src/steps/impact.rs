//! [`ImpactStep`]: a touchdown node.

use super::{check_gamma_x, hstack};
use nalgebra::{DMatrix, DVector};
use rbdgen_runtime::{ContactPartials, DynamicsError, GammaError, ResidualDerivatives};

/// A touchdown node `x⁺ = [q; v⁺(q, v⁻)]` with impulse `Λ`.
/// Allocation-free after [`ImpactStep::new`].
#[derive(Clone, Debug)]
pub struct ImpactStep {
    n: usize,
    /// The impact map and its partials at the last [`ImpactStep::step`].
    pub partials: ContactPartials,
    /// `x⁺`.
    pub x_next: DVector<f64>,
    /// `∂x⁺/∂x`.
    pub fx: DMatrix<f64>,
    /// `∂Λ/∂x` (rows × 2nv).
    pub impulse_x: DMatrix<f64>,
    /// Contracted `∂²/∂x²` from the last [`ImpactStep::second_order`].
    pub xx: DMatrix<f64>,
}

impl ImpactStep {
    /// A touchdown for `nv` coordinates and `nc` rows of the landing contacts.
    pub fn new(nv: usize, nc: usize) -> Self {
        ImpactStep {
            n: nv,
            partials: ContactPartials::new(nv, nc),
            x_next: DVector::zeros(2 * nv),
            fx: DMatrix::zeros(2 * nv, 2 * nv),
            impulse_x: DMatrix::zeros(nc, 2 * nv),
            xx: DMatrix::zeros(2 * nv, 2 * nv),
        }
    }

    /// Applies the impact map at `x = [q; v⁻]` and computes `∂x⁺/∂x`.
    pub fn step<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &mut R,
        x: &[f64],
    ) -> Result<(), DynamicsError> {
        let n = self.n;
        assert_eq!(x.len(), 2 * n, "x must be [q; v]");
        let (q, v) = x.split_at(n);
        self.partials.dynamics.impact(robot, q, v)?;
        self.step_solved(robot, x);
        Ok(())
    }

    /// [`ImpactStep::step`] when `self.partials.dynamics` already holds the
    /// impact map solved at `x` (a rollout's workspace swapped in).
    pub fn step_solved<R: ResidualDerivatives + ?Sized>(&mut self, robot: &mut R, x: &[f64]) {
        let n = self.n;
        assert_eq!(x.len(), 2 * n, "x must be [q; v]");
        let (q, v) = x.split_at(n);
        self.partials.impact_solved(robot, q, v);
        let p = &self.partials;
        self.fx.fill(0.0);
        for (i, &qi) in q.iter().enumerate() {
            self.x_next[i] = qi;
            self.x_next[n + i] = p.dynamics.v_plus[i];
            self.fx[(i, i)] = 1.0;
        }
        hstack(&mut self.fx, n, (&p.dvplus_dq, &p.dvplus_dvminus), 1.0);
        hstack(
            &mut self.impulse_x,
            0,
            (&p.dimpulse_dq, &p.dimpulse_dvminus),
            1.0,
        );
    }

    /// [`ImpactStep::second_order`] the conventional way (the baseline of
    /// `SecondOrder::Tensor`): the rank-3 tensor `∂²(v⁺, Λ)/∂x²` formed, then
    /// contracted ([`ContactPartials::impact_hess_tensor`]; allocates its
    /// tensor on first use).
    pub fn second_order_tensor<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &mut R,
        gamma_x: &[f64],
        gamma_impulse: &[f64],
    ) -> Result<(), GammaError> {
        let n = self.n;
        check_gamma_x(n, gamma_x)?;
        self.partials
            .impact_hess_tensor(robot, &gamma_x[n..], gamma_impulse)?;
        self.copy_impact_hess();
        Ok(())
    }

    /// `xx` from the partials' last impact Hessian (`v⁻v⁻` is zero).
    fn copy_impact_hess(&mut self) {
        let (n, p) = (self.n, &self.partials);
        self.xx.fill(0.0);
        for j in 0..n {
            for i in 0..n {
                self.xx[(i, j)] = p.impact_hess_qq[(i, j)];
                self.xx[(i, n + j)] = p.impact_hess_qv[(i, j)];
                self.xx[(n + j, i)] = p.impact_hess_qv[(i, j)];
            }
        }
    }

    /// `Σ γ_x,i ∂²x⁺_i + Σ γ_Λ,k ∂²Λ_k` at the last [`ImpactStep::step`].
    pub fn second_order<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &mut R,
        gamma_x: &[f64],
        gamma_impulse: &[f64],
    ) -> Result<(), GammaError> {
        let n = self.n;
        check_gamma_x(n, gamma_x)?;
        // only v⁺ is non-linear in x
        self.partials
            .impact_hess(robot, &gamma_x[n..], gamma_impulse)?;
        self.copy_impact_hess();
        Ok(())
    }
}
