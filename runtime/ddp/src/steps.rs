//! The discrete-time nodes of a hybrid shooting problem, in state
//! `x = [q; v]` and control `u` (the actuated joints' torques), with the
//! first derivatives and the contracted second derivatives DDP needs:
//!
//! * [`EulerStep`]: a running node through the contact dynamics of the
//!   robot's active contacts, with `λ(x, u)` for the cost: explicit Euler
//!   `x⁺ = x + h [v; q̈(x, u)]` (the seed paper's eq. 3) or symplectic Euler
//!   `v⁺ = v + h q̈`, `q⁺ = q + h v⁺` on our coordinates, or, on a floating
//!   root, Crocoddyl's `IntegratedActionModelEuler` itself (symplectic Euler
//!   on SE(3), [`Integrator::SymplecticSe3`]: `steps/se3.rs`,
//!   `steps/lie_node.rs`), chosen by [`Integrator`];
//! * [`ImpactStep`]: a touchdown, `x⁺ = [q; v⁺(q, v⁻)]` with the impulse `Λ`.
//!
//! Second order is the paper's way (no tensor): for a costate `γ_x` (DDP's
//! `V'_x`) and a force weight `γ_λ` (the cost's `ℓ_λ`),
//! `Σ γ_x,i ∂²x⁺_i + Σ γ_λ,k ∂²λ_k` is [`ContactPartials::forward_hess`] with
//! `γ_q̈ = h γ_v` (only `q̈` is non-linear in `x⁺`; symplectic Euler's
//! `q⁺ = q + h v + h² q̈` makes it `γ_q̈ = h γ_v + h² γ_q`), mapped to `(x, u)` blocks:
//! `xx = [[qq, qv], [qvᵀ, vv]]`, `ux = [(qτ S)ᵀ, 0]`, `uu = 0` (τ enters the
//! KKT right-hand side linearly). [`Integrator::SymplecticSe3`] adds the
//! curvature of its own map `Φ` (and a non-zero `uu`).

mod impact;
mod lie_node;
mod se3;

pub use impact::ImpactStep;
pub use se3::EULER_SINGULAR_COS;

use lie_node::LieWork;
use nalgebra::{DMatrix, DVector};
use rbdgen_runtime::DynamicsError;
use rbdgen_runtime::ResidualDerivatives;
use rbdgen_runtime::{Baumgarte, BaumgarteError, ContactPartials, GammaError};

/// `γ_x` must have one entry per state entry.
fn check_gamma_x(n: usize, gamma_x: &[f64]) -> Result<(), GammaError> {
    if gamma_x.len() == 2 * n {
        return Ok(());
    }
    Err(GammaError {
        field: "x",
        expected: 2 * n,
        got: gamma_x.len(),
        what: "one per state entry [q; v]",
    })
}

/// `dst[row0.., :] = s [a b]` (`a`, `b` with the same rows; `dst` has
/// `a.ncols() + b.ncols()` columns), by contiguous column copies.
fn hstack(dst: &mut DMatrix<f64>, row0: usize, (a, b): (&DMatrix<f64>, &DMatrix<f64>), s: f64) {
    let (rows, ld) = (a.nrows(), dst.nrows());
    let d = dst.as_mut_slice();
    for (j, col) in a
        .as_slice()
        .chunks_exact(rows.max(1))
        .chain(b.as_slice().chunks_exact(rows.max(1)))
        .enumerate()
    {
        for (o, x) in d[row0 + j * ld..row0 + j * ld + rows].iter_mut().zip(col) {
            *o = s * x;
        }
    }
}

/// How a running node integrates `q̈` over its step `h`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Integrator {
    /// Explicit Euler, `q⁺ = q + h v`, `v⁺ = v + h q̈` (the seed paper's
    /// eq. 3): `∂q⁺/∂(x, u) = [I, hI, 0]`.
    #[default]
    Euler,
    /// Symplectic (semi-implicit) Euler, `v⁺ = v + h q̈`, `q⁺ = q + h v⁺ =
    /// q + h v + h² q̈` (Crocoddyl's `IntegratedActionModelEuler` on a
    /// vector space; for its free-flyer see [`Integrator::SymplecticSe3`]): the
    /// position rows gain `h² ∂q̈`, and the second-order contraction weight
    /// on `q̈` becomes `h γ_v + h² γ_q`.
    SymplecticEuler,
    /// Crocoddyl's `IntegratedActionModelEuler` on a floating root
    /// (Pinocchio's free-flyer, a Lie group): with `ν = [Rᵀ ṗ; ω_body]` the
    /// base's local twist and `a = dν/dt`, `ν⁺ = ν + h a`, `M⁺ = M exp6(h
    /// ν⁺)` (SE(3) exponential), written back in our coordinates: `p⁺`, the
    /// Z-Y-X angles of `R⁺` on the branch nearest the current ones (never a
    /// 2π jump), `ṗ⁺ = R⁺ v⁺`, `θ̇⁺ = E(θ⁺)⁻¹ ω⁺`; the joints as
    /// [`Integrator::SymplecticEuler`]. Only for a floating root (the first
    /// six coordinates `root_x, root_y, root_z, root_rz, root_ry, root_rx`):
    /// [`crate::GaitBuilder::build`] refuses it on any other robot
    /// ([`crate::ShootingProblemError::NotFloating`]). A step whose `R⁺` has
    /// `|cos(pitch⁺)| <` [`EULER_SINGULAR_COS`] fails with
    /// [`DynamicsError::SingularMassMatrix`] at `root_ry` (our mass matrix
    /// is singular there too), never a NaN.
    SymplecticSe3,
}

impl Integrator {
    /// `x⁺ = [q⁺; v⁺]` into `out` (length `2 nv`) from `q`, `v`, `q̈` (each
    /// `nv`). The one place either rule is written, so a rollout, a node's
    /// step and a simulated guess take the same floating-point operations.
    /// Fails only for [`Integrator::SymplecticSe3`] at the Euler singularity
    /// (`out` then unspecified). Panics if that integrator gets fewer than
    /// six coordinates (the problem builder refuses such robots).
    pub fn advance(
        self,
        h: f64,
        q: &[f64],
        v: &[f64],
        qdd: &[f64],
        out: &mut [f64],
    ) -> Result<(), DynamicsError> {
        let n = q.len();
        let (qn, vn) = out.split_at_mut(n);
        match self {
            Integrator::Euler => {
                for i in 0..n {
                    qn[i] = q[i] + h * v[i];
                    vn[i] = v[i] + h * qdd[i];
                }
            }
            Integrator::SymplecticEuler => {
                for i in 0..n {
                    vn[i] = v[i] + h * qdd[i];
                    qn[i] = q[i] + h * vn[i];
                }
            }
            Integrator::SymplecticSe3 => {
                let b = se3::base_step(h, q, v, qdd).map_err(singular)?;
                qn[..6].copy_from_slice(&b[..6]);
                vn[..6].copy_from_slice(&b[6..]);
                for i in 6..n {
                    vn[i] = v[i] + h * qdd[i];
                    qn[i] = q[i] + h * vn[i];
                }
            }
        }
        Ok(())
    }
}

/// The Euler singularity of the next state, as the dynamics report it.
fn singular(cos_pitch: f64) -> DynamicsError {
    DynamicsError::SingularMassMatrix {
        coordinate: "root_ry".into(),
        pivot: cos_pitch,
    }
}

/// A running node `x⁺ = f(x, u)`: `x + h [v; q̈(x, u)]` (explicit Euler),
/// its symplectic variant, or the SE(3) step, per [`Integrator`].
/// Allocation-free after [`EulerStep::new`].
///
/// One type for both rules, not a sibling type: they share the contact
/// dynamics, their partials, `λ` and the contracted Hessian, and differ only
/// in `f`'s position rows and in the weight on `q̈`'s second derivatives, so
/// one node kind keeps the solver's workspaces, sweeps and
/// [`crate::QExpansion::expand`] to a single path with one branch each.
#[derive(Clone, Debug)]
pub struct EulerStep {
    n: usize,
    h: f64,
    integrator: Integrator,
    actuated: Vec<usize>,
    tau: DVector<f64>,
    gamma_qdd: DVector<f64>,
    /// The contact dynamics and their partials at the last [`EulerStep::step`].
    pub partials: ContactPartials,
    /// `x⁺`.
    pub x_next: DVector<f64>,
    /// `∂x⁺/∂x` (2nv × 2nv).
    pub fx: DMatrix<f64>,
    /// `∂x⁺/∂u` (2nv × nu).
    pub fu: DMatrix<f64>,
    /// `∂λ/∂x` (rows × 2nv).
    pub lambda_x: DMatrix<f64>,
    /// `∂λ/∂u` (rows × nu).
    pub lambda_u: DMatrix<f64>,
    /// Contracted `∂²/∂x²` from the last [`EulerStep::second_order`].
    pub xx: DMatrix<f64>,
    /// Contracted `∂²/∂u∂x` (nu × 2nv).
    pub ux: DMatrix<f64>,
    /// Contracted `∂²/∂u²` (nu × nu): structurally zero except with
    /// [`Integrator::SymplecticSe3`] (its SE(3) map is non-linear in `q̈`).
    pub uu: DMatrix<f64>,
    /// The SE(3) step's factors and scratch ([`Integrator::SymplecticSe3`]).
    lie: Option<Box<LieWork>>,
}

impl EulerStep {
    /// An explicit-Euler node for `nv` coordinates, `nc` contact rows, the
    /// `actuated` coordinate indices (`u_k` is the torque on coordinate
    /// `actuated[k]`) and step `h`.
    pub fn new(nv: usize, nc: usize, actuated: &[usize], h: f64) -> Self {
        Self::with_integrator(nv, nc, actuated, h, Integrator::Euler)
    }

    /// [`EulerStep::new`] with the given [`Integrator`]. Panics on an
    /// actuated index out of range, or for [`Integrator::SymplecticSe3`]
    /// with fewer than six coordinates.
    pub fn with_integrator(
        nv: usize,
        nc: usize,
        actuated: &[usize],
        h: f64,
        integrator: Integrator,
    ) -> Self {
        assert!(
            actuated.iter().all(|&i| i < nv),
            "actuated index out of range"
        );
        let nu = actuated.len();
        let lie = (integrator == Integrator::SymplecticSe3).then(|| {
            assert!(nv >= 6, "the SE(3) step needs a floating root");
            Box::new(LieWork::new(nv, nu))
        });
        EulerStep {
            n: nv,
            h,
            integrator,
            actuated: actuated.to_vec(),
            tau: DVector::zeros(nv),
            gamma_qdd: DVector::zeros(nv),
            partials: ContactPartials::new(nv, nc),
            x_next: DVector::zeros(2 * nv),
            fx: DMatrix::zeros(2 * nv, 2 * nv),
            fu: DMatrix::zeros(2 * nv, nu),
            lambda_x: DMatrix::zeros(nc, 2 * nv),
            lambda_u: DMatrix::zeros(nc, nu),
            xx: DMatrix::zeros(2 * nv, 2 * nv),
            ux: DMatrix::zeros(nu, 2 * nv),
            uu: DMatrix::zeros(nu, nu),
            lie,
        }
    }

    /// Sets Baumgarte gains on the node's contact constraint, one per
    /// active contact of `robot` ([`ContactPartials::set_baumgarte`]); the
    /// step, its first derivatives, [`EulerStep::second_order`] and the
    /// tensor baseline [`EulerStep::second_order_tensor`] include them. A
    /// rollout workspace swapped into `partials.dynamics` must
    /// carry the same gains ([`rbdgen_runtime::ContactDynamics::set_baumgarte`]).
    pub fn set_baumgarte<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &R,
        gains: &[Baumgarte],
    ) -> Result<(), BaumgarteError> {
        self.partials.set_baumgarte(robot, gains)
    }

    /// The step `h`.
    pub fn h(&self) -> f64 {
        self.h
    }

    /// The integration rule.
    pub fn integrator(&self) -> Integrator {
        self.integrator
    }

    /// Steps from `x` with control `u` and computes the first derivatives.
    pub fn step<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &mut R,
        x: &[f64],
        u: &[f64],
    ) -> Result<(), DynamicsError> {
        let n = self.n;
        assert_eq!(x.len(), 2 * n, "x must be [q; v]");
        assert_eq!(
            u.len(),
            self.actuated.len(),
            "one control per actuated joint"
        );
        self.tau.fill(0.0);
        for (k, &i) in self.actuated.iter().enumerate() {
            self.tau[i] = u[k];
        }
        let (q, v) = x.split_at(n);
        self.partials
            .dynamics
            .forward(robot, q, v, self.tau.as_slice())?;
        self.solved(robot, x, u)
    }

    /// [`EulerStep::step`] when `self.partials.dynamics` already holds the
    /// forward dynamics solved at `(x, u)` (a rollout's workspace swapped
    /// in): computes `x⁺` and the first derivatives only. With
    /// [`Integrator::SymplecticSe3`] at the Euler singularity (which a
    /// rollout's [`Integrator::advance`] at the same `(x, u)` has already
    /// refused) `x⁺` is NaN: use [`EulerStep::step`] for a typed error.
    pub fn step_solved<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &mut R,
        x: &[f64],
        u: &[f64],
    ) {
        if self.solved(robot, x, u).is_err() {
            self.x_next.fill(f64::NAN);
        }
    }

    fn solved<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &mut R,
        x: &[f64],
        u: &[f64],
    ) -> Result<(), DynamicsError> {
        let n = self.n;
        assert_eq!(x.len(), 2 * n, "x must be [q; v]");
        assert_eq!(
            u.len(),
            self.actuated.len(),
            "one control per actuated joint"
        );
        let (q, v) = x.split_at(n);
        self.partials.forward_solved(robot, q, v);
        let p = &self.partials;
        let h = self.h;
        let qdd = p.dynamics.qdd.as_slice();
        self.integrator
            .advance(h, q, v, qdd, self.x_next.as_mut_slice())?;
        if self.integrator == Integrator::SymplecticSe3 {
            self.lie_first_order(q, v);
            let p = &self.partials;
            hstack(&mut self.lambda_x, 0, (&p.dlambda_dq, &p.dlambda_dv), 1.0);
            for (k, &a) in self.actuated.iter().enumerate() {
                for r in 0..p.dlambda_dtau.nrows() {
                    self.lambda_u[(r, k)] = p.dlambda_dtau[(r, a)];
                }
            }
            return Ok(());
        }
        // explicit Euler: q rows [I, hI], v rows [h ∂q̈ + [0, I]];
        // symplectic: the q rows gain h² ∂q̈ (q⁺ = q + h v + h² q̈)
        let h2 = match self.integrator {
            Integrator::Euler => None,
            _ => Some(h * h),
        };
        self.fx.fill(0.0);
        hstack(&mut self.fx, n, (&p.dqdd_dq, &p.dqdd_dv), h);
        if let Some(h2) = h2 {
            hstack(&mut self.fx, 0, (&p.dqdd_dq, &p.dqdd_dv), h2);
        }
        for i in 0..n {
            self.fx[(i, i)] += 1.0;
            self.fx[(i, n + i)] += h;
            self.fx[(n + i, n + i)] += 1.0;
        }
        self.fu.fill(0.0);
        for (k, &a) in self.actuated.iter().enumerate() {
            for i in 0..n {
                self.fu[(n + i, k)] = h * p.dqdd_dtau[(i, a)];
            }
            if let Some(h2) = h2 {
                for i in 0..n {
                    self.fu[(i, k)] = h2 * p.dqdd_dtau[(i, a)];
                }
            }
            for r in 0..p.dlambda_dtau.nrows() {
                self.lambda_u[(r, k)] = p.dlambda_dtau[(r, a)];
            }
        }
        hstack(&mut self.lambda_x, 0, (&p.dlambda_dq, &p.dlambda_dv), 1.0);
        Ok(())
    }

    /// `Σ γ_x,i ∂²x⁺_i + Σ γ_λ,k ∂²λ_k` at the last [`EulerStep::step`], into
    /// `xx`, `ux`, `uu`: the paper's way.
    pub fn second_order<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &mut R,
        gamma_x: &[f64],
        gamma_lambda: &[f64],
    ) -> Result<(), GammaError> {
        self.second_order_with(robot, gamma_x, gamma_lambda, false)
    }

    /// [`EulerStep::second_order`] through the tensor baseline (allocates
    /// its tensor on first use).
    pub fn second_order_tensor<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &mut R,
        gamma_x: &[f64],
        gamma_lambda: &[f64],
    ) -> Result<(), GammaError> {
        self.second_order_with(robot, gamma_x, gamma_lambda, true)
    }

    fn second_order_with<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &mut R,
        gamma_x: &[f64],
        gamma_lambda: &[f64],
        tensor: bool,
    ) -> Result<(), GammaError> {
        let n = self.n;
        check_gamma_x(n, gamma_x)?;
        let h = self.h;
        match self.integrator {
            Integrator::Euler => {
                for i in 0..n {
                    self.gamma_qdd[i] = h * gamma_x[n + i];
                }
            }
            Integrator::SymplecticEuler => {
                let h2 = h * h;
                for i in 0..n {
                    self.gamma_qdd[i] = h * gamma_x[n + i] + h2 * gamma_x[i];
                }
            }
            Integrator::SymplecticSe3 => self.lie_gamma_qdd(gamma_x),
        }
        if tensor {
            self.partials
                .forward_hess_tensor(robot, self.gamma_qdd.as_slice(), gamma_lambda)?;
        } else {
            self.partials
                .forward_hess(robot, self.gamma_qdd.as_slice(), gamma_lambda)?;
        }
        let p = &self.partials;
        let nx = 2 * n;
        let xx = self.xx.as_mut_slice();
        let (qq, qv, vv) = (
            p.hess_qq.as_slice(),
            p.hess_qv.as_slice(),
            p.hess_vv.as_slice(),
        );
        // column j of [[qq, qv], [qvᵀ, vv]]: contiguous copies, with the
        // transposed block read by rows of qv
        for j in 0..n {
            xx[j * nx..j * nx + n].copy_from_slice(&qq[j * n..(j + 1) * n]);
            xx[(n + j) * nx..(n + j) * nx + n].copy_from_slice(&qv[j * n..(j + 1) * n]);
            xx[(n + j) * nx + n..(n + j + 1) * nx].copy_from_slice(&vv[j * n..(j + 1) * n]);
            for i in 0..n {
                xx[n + i + j * nx] = qv[j + i * n];
            }
        }
        // ux = [(qτ S)ᵀ, 0]: row k is column actuated[k] of qτ
        let nu = self.actuated.len();
        let ux = self.ux.as_mut_slice();
        let qt = p.hess_qtau.as_slice();
        for (k, &a) in self.actuated.iter().enumerate() {
            for i in 0..n {
                ux[k + i * nu] = qt[i + a * n];
            }
        }
        // the v columns of ux and all of uu are structurally zero
        ux[n * nu..].fill(0.0);
        self.uu.fill(0.0);
        if self.integrator == Integrator::SymplecticSe3 {
            self.lie_curvature(gamma_x);
        }
        Ok(())
    }
}
