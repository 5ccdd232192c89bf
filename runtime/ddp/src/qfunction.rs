//! The Q-function expansion of one running node, the
//! building block of the hybrid DDP backward sweep (the seed paper's eq. 8).
//!
//! For a node `x⁺ = f(x, u)` with contact forces `λ(x, u)`, running cost
//! `ℓ(x, u, λ)` and a quadratic model of the next value function
//! (`V'_x`, `V'_xx`):
//!
//! ```text
//! Q_x  = ℓ_x + λ_xᵀ ℓ_λ + f_xᵀ V'_x            Q_u  = ℓ_u + λ_uᵀ ℓ_λ + f_uᵀ V'_x
//! Q_xx = ℓ_xx + λ_xᵀ ℓ_λλ λ_x + f_xᵀ V'_xx f_x + S_xx
//! Q_ux = ℓ_ux + λ_uᵀ ℓ_λλ λ_x + f_uᵀ V'_xx f_x + S_ux
//! Q_uu = ℓ_uu + λ_uᵀ ℓ_λλ λ_u + f_uᵀ V'_xx f_u + S_uu
//! ```
//!
//! where `S = Σ V'_x,i ∂²f_i + Σ ℓ_λ,k ∂²λ_k` are the second-order dynamics
//! terms: the paper's tensor-free contraction ([`SecondOrder::Mrneac`]), the
//! same through the full tensor ([`SecondOrder::Tensor`]), or dropped
//! ([`SecondOrder::None`], iLQR / Gauss-Newton).

use crate::costs::CostDerivatives;
use crate::steps::{EulerStep, Integrator};
use nalgebra::{DMatrix, DVector};
use rbdgen_runtime::DynamicsError;
use rbdgen_runtime::GammaError;
use rbdgen_runtime::ResidualDerivatives;
use rbdgen_runtime::linalg::{gemm_nn_add, gemm_tn_add};

/// Which second-order dynamics information the expansion uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SecondOrder {
    /// The paper's way: contracted through mRNEAc's Hessian, no tensor.
    Mrneac,
    /// The conventional way: the rank-3 tensor, then contracted.
    Tensor,
    /// None: iLQR / Gauss-Newton.
    None,
}

/// The Q-function expansion of one running node, preallocated.
#[derive(Clone, Debug)]
pub struct QExpansion {
    /// `Q_x`.
    pub qx: DVector<f64>,
    /// `Q_u`.
    pub qu: DVector<f64>,
    /// `Q_xx`.
    pub qxx: DMatrix<f64>,
    /// `Q_ux`.
    pub qux: DMatrix<f64>,
    /// `Q_uu`.
    pub quu: DMatrix<f64>,
    l_lambda: DVector<f64>,
    tmp_x: DMatrix<f64>,
    tmp_u: DMatrix<f64>,
    tmp_lx: DMatrix<f64>,
    tmp_lu: DMatrix<f64>,
    /// `Tᵀ V'_xx T` for symplectic nodes (see [`QExpansion::expand`]).
    vt: DMatrix<f64>,
    scratch: Vec<f64>,
}

impl QExpansion {
    /// For `nx` states, `nu` controls and `nc` contact rows.
    pub fn new(nx: usize, nu: usize, nc: usize) -> Self {
        QExpansion {
            qx: DVector::zeros(nx),
            qu: DVector::zeros(nu),
            qxx: DMatrix::zeros(nx, nx),
            qux: DMatrix::zeros(nu, nx),
            quu: DMatrix::zeros(nu, nu),
            l_lambda: DVector::zeros(nc),
            tmp_x: DMatrix::zeros(nx, nx),
            tmp_u: DMatrix::zeros(nx, nu),
            tmp_lx: DMatrix::zeros(nc, nx),
            tmp_lu: DMatrix::zeros(nc, nu),
            vt: DMatrix::zeros(nx, nx),
            scratch: vec![0.0; nx * nx.max(nu).max(nc)],
        }
    }

    /// Expands the node `step` (after [`EulerStep::step`] at `(x, u)`)
    /// with the running cost's derivatives `l` at `(x, u, λ(x, u))` and the
    /// next value function's `vx`, `vxx`. Any [`Integrator`] of the step:
    /// the explicit-Euler path's floating-point operations are those of the
    /// structured products alone (bit-identical iterates).
    pub fn expand<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &mut R,
        step: &mut EulerStep,
        l: &CostDerivatives,
        vx: &DVector<f64>,
        vxx: &DMatrix<f64>,
        mode: SecondOrder,
    ) -> Result<(), QError> {
        self.expand_contracting(robot, step, l, vx, vx, vxx, mode)
    }

    /// [`QExpansion::expand`] with the first-order terms taken from `vx` and
    /// the second-order dynamics terms contracted with `gamma_x` instead
    /// (multiple shooting: `vx = V'_x + V'_xx f̄` is the next value's
    /// gradient across the gap `f̄`, `gamma_x` the closed-loop costate of
    /// the current trajectory, which keeps the sweep's expected change exact
    /// to second order).
    #[allow(clippy::too_many_arguments)]
    pub fn expand_contracting<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &mut R,
        step: &mut EulerStep,
        l: &CostDerivatives,
        vx: &DVector<f64>,
        gamma_x: &DVector<f64>,
        vxx: &DMatrix<f64>,
        mode: SecondOrder,
    ) -> Result<(), QError> {
        let nc = self.l_lambda.len();
        self.l_lambda.copy_from(&l.ll);
        // first order
        self.qx.copy_from(&l.lx);
        self.qu.copy_from(&l.lu);
        self.qx.gemv_tr(1.0, &step.lambda_x, &self.l_lambda, 1.0);
        self.qx.gemv_tr(1.0, &step.fx, vx, 1.0);
        self.qu.gemv_tr(1.0, &step.lambda_u, &self.l_lambda, 1.0);
        self.qu.gemv_tr(1.0, &step.fu, vx, 1.0);
        // Gauss-Newton part: ℓ's Hessians, λᵀ ℓ_λλ λ, fᵀ V'_xx f
        self.qxx.copy_from(&l.lxx);
        self.qux.copy_from(&l.lux);
        self.quu.copy_from(&l.luu);
        if nc > 0 {
            // tmp_l = ℓ_λλ [λ_x λ_u]
            mat_mul(&l.lll, &step.lambda_x, &mut self.tmp_lx);
            mat_mul(&l.lll, &step.lambda_u, &mut self.tmp_lu);
            let t = &mut self.scratch;
            mat_tr_mul_add(&step.lambda_x, &self.tmp_lx, &mut self.qxx, t);
            mat_tr_mul_add(&step.lambda_u, &self.tmp_lx, &mut self.qux, t);
            mat_tr_mul_add(&step.lambda_u, &self.tmp_lu, &mut self.quu, t);
        }
        // fᵀ V'_xx f with the integrators' structure. Explicit Euler: the q
        // rows of f_x are [I, hI] and those of f_u are zero. Symplectic
        // Euler: f = T G with T = [[I, hI], [0, I]] and G explicit Euler's f
        // with q rows [I, 0] (x⁺ = T [q; v⁺]), so fᵀ V' f = Gᵀ (Tᵀ V' T) G:
        // the same structured products with c = 0 on Tᵀ V'_xx T (O(nx²)).
        // SE(3) step: f = Ψ_y G with G's q rows [I, 0] and Ψ_y symplectic
        // Euler's T but for a 12 × 12 base block, so the same products with
        // c = 0 on Ψ_yᵀ V'_xx Ψ_y (O(nx² · 12)).
        let h = step.h();
        let fxu = (step.fx.as_slice(), step.fu.as_slice());
        match step.integrator() {
            Integrator::Euler => self.gauss_newton(fxu, vxx.as_slice(), h),
            Integrator::SymplecticEuler => {
                congruence_t(vxx, h, &mut self.vt);
                let vt = std::mem::replace(&mut self.vt, DMatrix::zeros(0, 0));
                self.gauss_newton(fxu, vt.as_slice(), 0.0);
                self.vt = vt;
            }
            Integrator::SymplecticSe3 => {
                let mut vt = std::mem::replace(&mut self.vt, DMatrix::zeros(0, 0));
                step.lie_congruence(vxx, &mut vt);
                if let Some((gx, gu)) = step.lie_g() {
                    self.gauss_newton((gx.as_slice(), gu.as_slice()), vt.as_slice(), 0.0);
                }
                self.vt = vt;
            }
        }
        // second-order dynamics terms
        let gamma_x = gamma_x.as_slice();
        let gamma_l = self.l_lambda.as_slice();
        match mode {
            SecondOrder::None => return Ok(()),
            SecondOrder::Mrneac => step.second_order(robot, gamma_x, gamma_l)?,
            SecondOrder::Tensor => step.second_order_tensor(robot, gamma_x, gamma_l)?,
        }
        self.qxx += &step.xx;
        self.qux += &step.ux;
        // step.uu is structurally zero but for the SE(3) step
        if step.integrator() == Integrator::SymplecticSe3 {
            self.quu += &step.uu;
        }
        Ok(())
    }

    /// `Q_xx += G_xᵀ V G_x`, `Q_ux += G_uᵀ V G_x`, `Q_uu += G_uᵀ V G_u` for
    /// `V` (`vxx`, nx × nx column-major) and `G` whose q rows are `[I, cI]`
    /// (x) and `0` (u) and whose v rows are those of `fx`, `fu` (nx × nx,
    /// nx × nu, column-major: a step's `f_x`, `f_u`, or the SE(3) step's `G`).
    /// With F_v = f_x[v, :], F_u = f_u[v, :]: M = V G_x = [V_q, c V_q] +
    /// V_v F_v, G_xᵀ M = [M_q; c M_q] + F_vᵀ M_v, G_uᵀ M = F_uᵀ M_v,
    /// G_uᵀ V G_u = F_uᵀ V_vv F_u (half the dense products' work, no
    /// allocation). Explicit Euler is `c = h` on `V'_xx` itself.
    fn gauss_newton(&mut self, (fx, fu): (&[f64], &[f64]), v: &[f64], c: f64) {
        let (nx, nu) = (self.qx.len(), self.qu.len());
        let n = nx / 2;
        let m = self.tmp_x.as_mut_slice();
        for j in 0..n {
            for i in 0..nx {
                m[i + j * nx] = v[i + j * nx];
                m[i + (n + j) * nx] = c * v[i + j * nx];
            }
        }
        gemm_nn_add(
            (nx, nx, n),
            1.0,
            (&v[n * nx..], nx),
            (&fx[n..], nx),
            (m, nx),
        );
        let q = self.qxx.as_mut_slice();
        for j in 0..nx {
            for i in 0..n {
                let mq = m[i + j * nx];
                q[i + j * nx] += mq;
                q[n + i + j * nx] += c * mq;
            }
        }
        let t = &mut self.scratch;
        gemm_tn_add((nx, nx, n), 1.0, (&fx[n..], nx), (&m[n..], nx), (q, nx), t);
        gemm_tn_add(
            (nu, nx, n),
            1.0,
            (&fu[n..], nx),
            (&m[n..], nx),
            (self.qux.as_mut_slice(), nu),
            t,
        );
        // W = V_vv F_u (n × nu, in tmp_u's first rows)
        let w = self.tmp_u.as_mut_slice();
        w.iter_mut().for_each(|x| *x = 0.0);
        gemm_nn_add(
            (n, nu, n),
            1.0,
            (&v[n * nx + n..], nx),
            (&fu[n..], nx),
            (w, nx),
        );
        gemm_tn_add(
            (nu, nu, n),
            1.0,
            (&fu[n..], nx),
            (w, nx),
            (self.quu.as_mut_slice(), nu),
            &mut self.scratch,
        );
    }
}

/// Why a node could not be expanded.
#[derive(Debug, thiserror::Error)]
pub enum QError {
    /// The contact dynamics failed.
    #[error(transparent)]
    Dynamics(#[from] DynamicsError),
    /// A contraction vector of the wrong length.
    #[error(transparent)]
    Gamma(#[from] GammaError),
}

/// `out = a b`.
pub(crate) fn mat_mul(a: &DMatrix<f64>, b: &DMatrix<f64>, out: &mut DMatrix<f64>) {
    let (m, k) = a.shape();
    let n = b.ncols();
    out.fill(0.0);
    gemm_nn_add(
        (m, n, k),
        1.0,
        (a.as_slice(), m),
        (b.as_slice(), k),
        (out.as_mut_slice(), m),
    );
}

/// `out += aᵀ b`.
pub(crate) fn mat_tr_mul_add(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    out: &mut DMatrix<f64>,
    scratch: &mut [f64],
) {
    let (k, m) = a.shape();
    let n = b.ncols();
    gemm_tn_add(
        (m, n, k),
        1.0,
        (a.as_slice(), k),
        (b.as_slice(), k),
        (out.as_mut_slice(), m),
        scratch,
    );
}

/// `out = Tᵀ v T` with `T = [[I, hI], [0, I]]` (`v` symmetric or not,
/// nx × nx, nx = 2n): `qq = v_qq`, `qv = h v_qq + v_qv`, `vq = h v_qq +
/// v_vq`, `vv = h² v_qq + h (v_qv + v_vq) + v_vv`.
fn congruence_t(v: &DMatrix<f64>, h: f64, out: &mut DMatrix<f64>) {
    let nx = v.nrows();
    let n = nx / 2;
    // columns: (v T)_:q = v_:q, (v T)_:v = h v_:q + v_:v
    for j in 0..n {
        for i in 0..nx {
            out[(i, j)] = v[(i, j)];
            out[(i, n + j)] = h * v[(i, j)] + v[(i, n + j)];
        }
    }
    // rows: (Tᵀ X)_v: = h X_q: + X_v:
    for j in 0..nx {
        for i in 0..n {
            let xq = out[(i, j)];
            out[(n + i, j)] += h * xq;
        }
    }
}
