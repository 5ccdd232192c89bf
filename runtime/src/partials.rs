//! Partials of the forward contact dynamics and of the impact map: first
//! order, and the contracted second order the seed paper's way (no tensor),
//! with the conventional tensor route as a baseline.
//!
//! # Derivation
//!
//! Forward dynamics solve `r(z, ν) = 0` for `ν = [q̈; λ]`, `z = (q, v, τ)`:
//!
//! ```text
//! r(z, ν) = [ RNEA(q, v, q̈) - Jcᵀ(q) λ - τ ]      r_ν = K = [ H  -Jcᵀ ]
//!           [ -(Jc(q) q̈ + drift(q, v))      ]                [ -Jc  0  ]
//! ```
//!
//! *First order*: `ν_z = -K⁻¹ r_z`, with `r_q = [∂τ_c/∂q; -∂a_c/∂q]`,
//! `r_v = [∂τ_c/∂v; -∂a_c/∂v]`, `r_τ = [-I; 0]` (`τ_c = RNEA - Jcᵀλ`,
//! `a_c = Jc q̈ + drift`, from [`ResidualDerivatives::contact_id_derivatives`]).
//!
//! *Second order, contracted with γ = [γ_q̈; γ_λ]*: let `ξ = K⁻ᵀ γ` (K is
//! symmetric) and `φ(z) = ξᵀ r(z, ν(z)) ≡ 0`. Differentiating twice,
//! `0 = φ_zz = r_zz + r_zν ν_z + ν_zᵀ r_νz + ν_zᵀ r_νν ν_z + r_ν ν_zz`
//! (each contracted with ξ). `r` is affine in ν, so `r_νν = 0`, and
//! `ξᵀ r_ν ν_zz = γᵀ ν_zz`. Hence
//!
//! ```text
//! γᵀ ν_zz = -(T1 + T2 + T2ᵀ),   T1 = ∂²(ξᵀr)/∂z²,   T2 = ∂²(ξᵀr)/∂z∂ν · ν_z.
//! ```
//!
//! And `ξᵀ r = mRNEAc(q, v, q̈, λ; μ = ξ_q̈, π = -ξ_λ) - ξ_q̈ᵀ τ`: T1 is
//! mRNEAc's Hessian at those multipliers (τ enters linearly: no τ block), and
//! `∂²(ξᵀr)/∂z∂ν` is non-zero only in its q rows, the mixed blocks
//! `M = [H_qa  H_qλ]` (`v` meets neither `q̈` nor `λ` in a product). So
//!
//! ```text
//! qq = -(H_qq + M ν_q + (M ν_q)ᵀ)     qv = -(H_qv + M ν_v)     vv = -H_vv
//! qτ = -M ν_τ                          vτ = ττ = 0.
//! ```
//!
//! *Impact map*: `ν = [v⁺; Λ]`, `z = (q, v⁻)`,
//! `r = [H(q)(v⁺ - v⁻) - Jcᵀ Λ; -Jc v⁺]`, the same `K`. With
//! `s_imp(q, d, u, Λ; μ, π) = μᵀ(H d - JcᵀΛ) + πᵀ Jc u`, `ξᵀ r = s_imp(q,
//! v⁺ - v⁻, v⁺, Λ; ξ_v, -ξ_Λ)`, so `T1 = [[H_qq, -H_qd], [-H_qdᵀ, 0]]` and
//! `M = [H_qd + H_qu, H_qΛ]` in the q rows:
//!
//! ```text
//! qq = -(H_qq + M ν_q + (M ν_q)ᵀ)     qv⁻ = H_qd - M ν_v⁻     v⁻v⁻ = 0.
//! ```

use crate::contact::{ContactDynamics, DynamicsError};
use crate::derivatives::{
    ContactIdJacobians, ImpactArgs, ImpactHess, ImpactJacobians, MrneacArgs, MrneacHess,
    ResidualDerivatives,
};
use crate::linalg::gemm_nn_add;
use nalgebra::{DMatrix, DVector};

mod baumgarte;
mod tensor;
mod tensor_naive;

/// `γ` has the wrong length.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("gamma.{field} has {got} entries but needs {expected} ({what}); give one number per entry")]
pub struct GammaError {
    /// `qdd`, `lambda`, `v_plus` or `impulse`.
    pub field: &'static str,
    /// Entries needed.
    pub expected: usize,
    /// Entries given.
    pub got: usize,
    /// What the entries are.
    pub what: &'static str,
}

/// First- and second-order partials of the forward contact dynamics and the
/// impact map, for one robot and contact set. Allocation-free after
/// [`ContactPartials::new`].
#[derive(Clone, Debug)]
pub struct ContactPartials {
    nv: usize,
    nc: usize,
    /// The factored KKT system, `qdd`, `lambda`, `v_plus`, `impulse`.
    pub dynamics: ContactDynamics,
    /// `∂q̈/∂q`, `∂q̈/∂v`, `∂q̈/∂τ` (nv × nv each).
    pub dqdd_dq: DMatrix<f64>,
    /// See [`ContactPartials::dqdd_dq`].
    pub dqdd_dv: DMatrix<f64>,
    /// See [`ContactPartials::dqdd_dq`].
    pub dqdd_dtau: DMatrix<f64>,
    /// `∂λ/∂q`, `∂λ/∂v`, `∂λ/∂τ` (rows × nv each).
    pub dlambda_dq: DMatrix<f64>,
    /// See [`ContactPartials::dlambda_dq`].
    pub dlambda_dv: DMatrix<f64>,
    /// See [`ContactPartials::dlambda_dq`].
    pub dlambda_dtau: DMatrix<f64>,
    /// `γᵀ ∂²ν/∂q²` from the last second-order call.
    pub hess_qq: DMatrix<f64>,
    /// `γᵀ ∂²ν/∂q∂v` (rows q).
    pub hess_qv: DMatrix<f64>,
    /// `γᵀ ∂²ν/∂v²`.
    pub hess_vv: DMatrix<f64>,
    /// `γᵀ ∂²ν/∂q∂τ` (rows q); `vτ` and `ττ` are structurally zero.
    pub hess_qtau: DMatrix<f64>,
    /// `∂v⁺/∂q`, `∂v⁺/∂v⁻` (nv × nv).
    pub dvplus_dq: DMatrix<f64>,
    /// See [`ContactPartials::dvplus_dq`].
    pub dvplus_dvminus: DMatrix<f64>,
    /// `∂Λ/∂q`, `∂Λ/∂v⁻` (rows × nv).
    pub dimpulse_dq: DMatrix<f64>,
    /// See [`ContactPartials::dimpulse_dq`].
    pub dimpulse_dvminus: DMatrix<f64>,
    /// `γᵀ ∂²(v⁺, Λ)/∂q²` from the last [`ContactPartials::impact_hess`].
    pub impact_hess_qq: DMatrix<f64>,
    /// `γᵀ ∂²(v⁺, Λ)/∂q∂v⁻` (rows q); `v⁻v⁻` is zero (the map is linear in v⁻).
    pub impact_hess_qv: DMatrix<f64>,
    // state of the last forward / impact call
    q: DVector<f64>,
    v: DVector<f64>,
    v_minus: DVector<f64>,
    // scratch
    a_nn: [DMatrix<f64>; 5],
    a_rn: [DMatrix<f64>; 2],
    a_nr: DMatrix<f64>,
    b: DVector<f64>,
    c: DVector<f64>,
    xi_q: DVector<f64>,
    xi_l: DVector<f64>,
    pi: DVector<f64>,
    d: DVector<f64>,
    tensor: tensor::TensorWork,
    /// Right-hand sides, one per row: forward (3nv rows), impact (2nv rows).
    bt: DMatrix<f64>,
    ct: DMatrix<f64>,
    bt_imp: DMatrix<f64>,
    ct_imp: DMatrix<f64>,
    /// Task-space buffers of the Baumgarte terms (`None` without gains).
    baumgarte: Option<Box<baumgarte::BaumgarteTask>>,
}

fn gamma_check(
    field: &'static str,
    got: usize,
    expected: usize,
    what: &'static str,
) -> Result<(), GammaError> {
    if got == expected {
        Ok(())
    } else {
        Err(GammaError {
            field,
            expected,
            got,
            what,
        })
    }
}

impl ContactPartials {
    /// Workspace for `nv` coordinates and `nc` contact rows.
    pub fn new(nv: usize, nc: usize) -> Self {
        let nn = || DMatrix::zeros(nv, nv);
        let rn = || DMatrix::zeros(nc, nv);
        ContactPartials {
            nv,
            nc,
            dynamics: ContactDynamics::new(nv, nc),
            dqdd_dq: nn(),
            dqdd_dv: nn(),
            dqdd_dtau: nn(),
            dlambda_dq: rn(),
            dlambda_dv: rn(),
            dlambda_dtau: rn(),
            hess_qq: nn(),
            hess_qv: nn(),
            hess_vv: nn(),
            hess_qtau: nn(),
            dvplus_dq: nn(),
            dvplus_dvminus: nn(),
            dimpulse_dq: rn(),
            dimpulse_dvminus: rn(),
            impact_hess_qq: nn(),
            impact_hess_qv: nn(),
            q: DVector::zeros(nv),
            v: DVector::zeros(nv),
            v_minus: DVector::zeros(nv),
            a_nn: std::array::from_fn(|_| nn()),
            a_rn: std::array::from_fn(|_| rn()),
            a_nr: DMatrix::zeros(nv, nc),
            b: DVector::zeros(nv),
            c: DVector::zeros(nc),
            xi_q: DVector::zeros(nv),
            xi_l: DVector::zeros(nc),
            pi: DVector::zeros(nc),
            d: DVector::zeros(nv),
            tensor: Default::default(),
            bt: DMatrix::zeros(3 * nv, nv),
            ct: DMatrix::zeros(3 * nv, nc),
            bt_imp: DMatrix::zeros(2 * nv, nv),
            ct_imp: DMatrix::zeros(2 * nv, nc),
            baumgarte: None,
        }
    }

    /// A workspace sized for `robot` and its active contacts.
    pub fn for_robot<R: ResidualDerivatives + ?Sized>(robot: &R) -> Self {
        Self::new(robot.nv(), robot.contact_rows())
    }

    /// Forward dynamics and their first-order partials at `(q, v, tau)`.
    pub fn forward<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &mut R,
        q: &[f64],
        v: &[f64],
        tau: &[f64],
    ) -> Result<(), DynamicsError> {
        self.dynamics.forward(robot, q, v, tau)?;
        self.forward_solved(robot, q, v);
        Ok(())
    }

    /// [`ContactPartials::forward`] when [`ContactPartials::dynamics`] already
    /// holds the solved forward dynamics at `(q, v, tau)` (for example a
    /// rollout's workspace swapped in): computes the partials only. Partials
    /// at any other state than the one `dynamics` was solved at are wrong.
    pub fn forward_solved<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &mut R,
        q: &[f64],
        v: &[f64],
    ) {
        self.q.copy_from_slice(q);
        self.v.copy_from_slice(v);
        let [tq, tv, ..] = &mut self.a_nn;
        let [aq, av] = &mut self.a_rn;
        robot.contact_id_derivatives(
            q,
            v,
            self.dynamics.qdd.as_slice(),
            self.dynamics.lambda.as_slice(),
            ContactIdJacobians {
                dtau_dq: tq.as_view_mut(),
                dtau_dv: tv.as_view_mut(),
                dacc_dq: aq.as_view_mut(),
                dacc_dv: av.as_view_mut(),
            },
        );
        let (n, r) = (self.nv, self.nc);
        // ν_z = -K⁻¹ r_z: right-hand sides [-∂τ_c/∂z; ∂a_c/∂z] for z = q, v
        // and [I; 0] for τ, one per row, solved together
        let (bt, ct) = (&mut self.bt, &mut self.ct);
        let m = 3 * n;
        let (b, c) = (bt.as_mut_slice(), ct.as_mut_slice());
        b.fill(0.0);
        let (tq, tv) = (tq.as_slice(), tv.as_slice());
        for i in 0..n {
            // column i of bt: rows j (q), n + j (v), 2n + i (τ)
            let col = &mut b[i * m..(i + 1) * m];
            for j in 0..n {
                col[j] = -tq[i + j * n];
                col[n + j] = -tv[i + j * n];
            }
            col[2 * n + i] = 1.0;
        }
        let (aq, av) = (aq.as_slice(), av.as_slice());
        for k in 0..r {
            let col = &mut c[k * m..(k + 1) * m];
            for j in 0..n {
                col[j] = aq[k + j * r];
                col[n + j] = av[k + j * r];
                col[2 * n + j] = 0.0;
            }
        }
        self.baumgarte_first_order(robot, q, v);
        let (bt, ct) = (&mut self.bt, &mut self.ct);
        self.dynamics.solve_kkt_rows_in_place(bt, ct);
        let (b, c) = (bt.as_slice(), ct.as_slice());
        let (dq, dv, dt) = (
            self.dqdd_dq.as_mut_slice(),
            self.dqdd_dv.as_mut_slice(),
            self.dqdd_dtau.as_mut_slice(),
        );
        for i in 0..n {
            let col = &b[i * m..(i + 1) * m];
            for j in 0..n {
                dq[i + j * n] = col[j];
                dv[i + j * n] = col[n + j];
                dt[i + j * n] = col[2 * n + j];
            }
        }
        let (lq, lv, lt) = (
            self.dlambda_dq.as_mut_slice(),
            self.dlambda_dv.as_mut_slice(),
            self.dlambda_dtau.as_mut_slice(),
        );
        for k in 0..r {
            let col = &c[k * m..(k + 1) * m];
            for j in 0..n {
                lq[k + j * r] = col[j];
                lv[k + j * r] = col[n + j];
                lt[k + j * r] = col[2 * n + j];
            }
        }
    }

    /// `ξ = K⁻ᵀ γ` into `xi_q`, `xi_l`, and `pi = -ξ_λ`.
    fn xi(&mut self, gq: &[f64], gl: &[f64]) {
        self.xi_q.copy_from_slice(gq);
        self.xi_l.copy_from_slice(gl);
        self.dynamics
            .solve_kkt_in_place(self.xi_q.as_mut_slice(), self.xi_l.as_mut_slice());
        self.pi.copy_from(&self.xi_l);
        self.pi.neg_mut();
    }

    /// The impact residual's Hessian at the last impact state with
    /// `(μ, π) = (xi_q, pi)`, into `a_nn[..3]` (qq, qd, qu) and `a_nr` (qΛ).
    pub(crate) fn impact_hess_at_multipliers<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &mut R,
    ) {
        let [hqq, hqd, hqu, ..] = &mut self.a_nn;
        robot.impact_hess(
            ImpactArgs {
                q: self.q.as_slice(),
                d: self.d.as_slice(),
                u: self.dynamics.v_plus.as_slice(),
                impulse: self.dynamics.impulse.as_slice(),
                mu: self.xi_q.as_slice(),
                pi: self.pi.as_slice(),
            },
            ImpactHess {
                qq: hqq.as_view_mut(),
                qd: hqd.as_view_mut(),
                qu: hqu.as_view_mut(),
                qimpulse: self.a_nr.as_view_mut(),
            },
        );
    }

    /// mRNEAc's Hessian at the last forward state with `(μ, π) = (xi_q, pi)`,
    /// into `a_nn[..4]` (qq, qv, vv, qa) and `a_nr` (qλ).
    fn mrneac_hess_at_multipliers<R: ResidualDerivatives + ?Sized>(&mut self, robot: &mut R) {
        let [hqq, hqv, hvv, hqa, _] = &mut self.a_nn;
        robot.mrneac_hess(
            MrneacArgs {
                q: self.q.as_slice(),
                v: self.v.as_slice(),
                a: self.dynamics.qdd.as_slice(),
                lambda: self.dynamics.lambda.as_slice(),
                mu: self.xi_q.as_slice(),
                pi: self.pi.as_slice(),
            },
            MrneacHess {
                qq: hqq.as_view_mut(),
                qv: hqv.as_view_mut(),
                vv: hvv.as_view_mut(),
                qa: hqa.as_view_mut(),
                qlambda: self.a_nr.as_view_mut(),
            },
        );
    }

    /// The paper's contracted second order `γᵀ ∂²ν/∂z∂y` (after
    /// [`ContactPartials::forward`] at the same state), into `hess_*`.
    pub fn forward_hess<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &mut R,
        gamma_qdd: &[f64],
        gamma_lambda: &[f64],
    ) -> Result<(), GammaError> {
        gamma_check("qdd", gamma_qdd.len(), self.nv, "one per coordinate")?;
        gamma_check("lambda", gamma_lambda.len(), self.nc, "one per contact row")?;
        self.xi(gamma_qdd, gamma_lambda);
        self.mrneac_hess_at_multipliers(robot);
        if self.baumgarte.is_some() {
            let [hqq, hqv, ..] = &mut self.a_nn;
            let (mut qq, mut qv) = (std::mem::take(hqq), std::mem::take(hqv));
            self.baumgarte_hess(robot, &mut qq, &mut qv);
            self.a_nn[0] = qq;
            self.a_nn[1] = qv;
        }
        let [hqq, hqv, hvv, hqa, _] = &mut self.a_nn;
        let m = (&*hqa, &self.a_nr);
        // T2 blocks: M ν_z (negated: the contraction is -(T1 + T2 + T2ᵀ))
        mul_m(
            m,
            (&self.dqdd_dq, &self.dlambda_dq),
            &mut self.hess_qq,
            -1.0,
        );
        mul_m(
            m,
            (&self.dqdd_dv, &self.dlambda_dv),
            &mut self.hess_qv,
            -1.0,
        );
        mul_m(
            m,
            (&self.dqdd_dtau, &self.dlambda_dtau),
            &mut self.hess_qtau,
            -1.0,
        );
        let n = self.nv;
        let (t1, t2) = (hqq.as_slice(), self.hess_qq.as_mut_slice());
        for j in 0..n {
            for i in j..n {
                let (ij, ji) = (i + j * n, j + i * n);
                let t = t2[ij] + t2[ji] - t1[ij];
                t2[ij] = t;
                t2[ji] = t;
            }
        }
        for (o, h) in self.hess_qv.as_mut_slice().iter_mut().zip(hqv.as_slice()) {
            *o -= h;
        }
        for (o, h) in self.hess_vv.as_mut_slice().iter_mut().zip(hvv.as_slice()) {
            *o = -h;
        }
        Ok(())
    }

    /// The impact map at `(q, v⁻)` and its first-order partials.
    pub fn impact<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &mut R,
        q: &[f64],
        v_minus: &[f64],
    ) -> Result<(), DynamicsError> {
        self.dynamics.impact(robot, q, v_minus)?;
        self.impact_solved(robot, q, v_minus);
        Ok(())
    }

    /// [`ContactPartials::impact`] when [`ContactPartials::dynamics`] already
    /// holds the solved impact map at `(q, v⁻)`: computes the partials only.
    pub fn impact_solved<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &mut R,
        q: &[f64],
        v_minus: &[f64],
    ) {
        self.q.copy_from_slice(q);
        self.v_minus.copy_from_slice(v_minus);
        for ((d, vp), vm) in self
            .d
            .iter_mut()
            .zip(self.dynamics.v_plus.iter())
            .zip(v_minus)
        {
            *d = vp - vm;
        }
        let [tq, h, ..] = &mut self.a_nn;
        let [vq, _] = &mut self.a_rn;
        robot.impact_derivatives(
            q,
            self.d.as_slice(),
            self.dynamics.v_plus.as_slice(),
            self.dynamics.impulse.as_slice(),
            ImpactJacobians {
                dtau_dq: tq.as_view_mut(),
                dvel_dq: vq.as_view_mut(),
            },
        );
        robot.mass_matrix(q, h.as_view_mut());
        let (n, r) = (self.nv, self.nc);
        // r_q = [∂(H d - JᵀΛ)/∂q; -∂(J v⁺)/∂q], r_v⁻ = [-H; 0]:
        // ν_z = K⁻¹ [-∂τ/∂q; ∂(J v⁺)/∂q] and K⁻¹ [H; 0], one right-hand side per row
        let (bt, ct) = (&mut self.bt_imp, &mut self.ct_imp);
        for j in 0..n {
            for i in 0..n {
                bt[(j, i)] = -tq[(i, j)];
                bt[(n + j, i)] = h[(i, j)];
            }
            for k in 0..r {
                ct[(j, k)] = vq[(k, j)];
                ct[(n + j, k)] = 0.0;
            }
        }
        self.dynamics.solve_kkt_rows_in_place(bt, ct);
        for j in 0..n {
            for i in 0..n {
                self.dvplus_dq[(i, j)] = bt[(j, i)];
                self.dvplus_dvminus[(i, j)] = bt[(n + j, i)];
            }
            for k in 0..r {
                self.dimpulse_dq[(k, j)] = ct[(j, k)];
                self.dimpulse_dvminus[(k, j)] = ct[(n + j, k)];
            }
        }
    }

    /// `γᵀ ∂²(v⁺, Λ)/∂z∂y` for `z, y ∈ {q, v⁻}` the paper's way (after
    /// [`ContactPartials::impact`] at the same state), into `impact_hess_*`.
    pub fn impact_hess<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &mut R,
        gamma_v: &[f64],
        gamma_impulse: &[f64],
    ) -> Result<(), GammaError> {
        gamma_check("v_plus", gamma_v.len(), self.nv, "one per coordinate")?;
        gamma_check(
            "impulse",
            gamma_impulse.len(),
            self.nc,
            "one per contact row",
        )?;
        self.xi(gamma_v, gamma_impulse);
        self.impact_hess_at_multipliers(robot);
        let [hqq, hqd, hqu, t2, _] = &mut self.a_nn;
        let n = self.nv;
        // M = [H_qd + H_qu, H_qΛ]
        for j in 0..n {
            for i in 0..n {
                hqu[(i, j)] += hqd[(i, j)];
            }
        }
        let m = (&*hqu, &self.a_nr);
        mul_m(m, (&self.dvplus_dq, &self.dimpulse_dq), t2, 1.0);
        for j in 0..n {
            for i in 0..n {
                self.impact_hess_qq[(i, j)] = -(hqq[(i, j)] + t2[(i, j)] + t2[(j, i)]);
            }
        }
        mul_m(m, (&self.dvplus_dvminus, &self.dimpulse_dvminus), t2, 1.0);
        for j in 0..n {
            for i in 0..n {
                self.impact_hess_qv[(i, j)] = hqd[(i, j)] - t2[(i, j)];
            }
        }
        Ok(())
    }
}

/// `out = α (A dq + B dl)` for `M = [A B]` (`A` nv × nv, `B` nv × nc), with the
/// register-blocked block product (no allocation).
fn mul_m(
    (a, b): (&DMatrix<f64>, &DMatrix<f64>),
    (dq, dl): (&DMatrix<f64>, &DMatrix<f64>),
    out: &mut DMatrix<f64>,
    alpha: f64,
) {
    let (n, r, cols) = (a.nrows(), b.ncols(), dq.ncols());
    out.fill(0.0);
    let os = out.as_mut_slice();
    gemm_nn_add(
        (n, cols, n),
        alpha,
        (a.as_slice(), n),
        (dq.as_slice(), n),
        (os, n),
    );
    gemm_nn_add(
        (n, cols, r),
        alpha,
        (b.as_slice(), n),
        (dl.as_slice(), r.max(1)),
        (os, n),
    );
}
