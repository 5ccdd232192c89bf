//! The tensor baseline of [`ContactPartials`]: the contracted second order
//! computed the conventional way, through the rank-3 tensor `∂²ν/∂z∂y`
//! (what the paper's way avoids), built as a careful engineer would, so that
//! the paper's speed-up is measured against the conventional route at its
//! best rather than at its most naive.
//!
//! # The route
//!
//! Differentiating `r(z, ν(z)) = 0` twice (see the [parent module's
//! derivation](super)) gives, for every residual component `c`,
//!
//! ```text
//! K ν_zz = -P,   P[c] = R_zz[c] + R_zν[c] ν_z + (R_zν[c] ν_z)ᵀ   (r_νν = 0),
//! ```
//!
//! so the tensor is `ν_zz = -K⁻¹ P`, one KKT solve per tensor entry, and the
//! contraction is `γᵀ ν_zz`. What is done, and what is skipped:
//!
//! * **Residual tensor `R_zz`, `R_zν`**: the Hessian blocks of residual
//!   component `c` are mRNEAc's Hessian at a unit multiplier (`μ = e_c` for
//!   the inverse-dynamics rows, `π = -e_k` for the contact rows, whose
//!   residual is `-a_c`): `n + r` generated `mrneac_hess` calls (for the
//!   impact, `impact_hess` calls). Each gives the whole `c`-slice at once
//!   (`qq`, `qv`, `vv` and the mixed `M[c] = [H_qa  H_qλ]`) from the fastest
//!   second-derivative code the crate compiles. One generated function for
//!   the whole residual tensor would do less work: on the Mini Cheetah its
//!   traced program has 190 k operations against 30 × 52 k for the calls
//!   (`codegen/tests/residual_tensor_ops.rs`), but it is not compiled into
//!   the robots (36 k outputs per robot). At mrneac_hess's time per
//!   operation it would take the Mini Cheetah's baseline from ~1.45 ms to
//!   ~0.6-0.7 ms (README, "Speed").
//! * **Baumgarte gains** ([`ContactPartials::set_baumgarte`]): a contact
//!   row's residual is then `-(a_c + K_d Jc v + K_p (p - p*))_k`; its slice
//!   also gets the gain term's own q–q and q–v Hessian (`task_hess` at
//!   `π = -e_k`, one call per contact row) before the products, so the
//!   tensor is the stabilized one (the term is linear in `v` and meets
//!   neither `q̈` nor `λ`: the other blocks and the structure below stand).
//!   The impact map has no gains.
//! * **Structural zeros.** The forward dynamics are affine in `τ` (it enters
//!   the KKT right-hand side linearly): `R_qτ = R_vτ = R_ττ = 0` and
//!   `R_τν = 0`, so the `ττ` block of `P` is zero, and so is `vτ`, because
//!   `v` meets neither `q̈` nor `λ` in a product (`R_vν = 0`), leaving
//!   `P_vτ = R_vν ν_τ = 0`. Likewise `P_vv = R_vv`. Only `qq`, `qv`, `vv`
//!   and `qτ` are formed. For the impact map (`z = (q, v⁻)`, linear in
//!   `v⁻`), only `qq` and `qv⁻`; `v⁻v⁻` is zero. In the products, a contact
//!   row's residual (`-a_c`, or `-Jc v⁺` at impact) has no `λ` (`Λ`, `d`), so
//!   its `H_qλ` block is skipped.
//! * **Symmetry**: the symmetric `qq` and `vv` blocks are formed and solved
//!   for one triangle only: `3n² + n` entries of the `(3n)²` (990 of 2 916 on
//!   the Mini Cheetah), `n(n+1)/2 + n²` for the impact.
//! * **One multi-right-hand-side KKT solve**: the tensor is laid out one
//!   entry per row (`E × (n + r)`, a residual component per column), so the
//!   factorization of `K` from the dynamics is reused for all `E` entries in
//!   one [`crate::ContactDynamics::solve_kkt_rows_in_place`], vectorized
//!   across entries.
//! * **Blocked products**: `M[c] ν_z` for all three blocks of `z` in one
//!   register-blocked product per component; the contraction `γᵀ ν_zz` is
//!   one matrix-vector product over the whole tensor.
//!
//! [`ContactPartials::forward_hess_tensor_naive`] (every entry, both
//! triangles and the zero blocks, one solve each) is kept as the test oracle.

use super::{ContactPartials, GammaError, gamma_check};
use crate::derivatives::ResidualDerivatives;
use crate::linalg::gemm_nn_add;
use nalgebra::DMatrix;

/// The tensor of one route, one structurally non-zero unique entry per row.
#[derive(Clone, Debug, Default)]
struct Slab {
    /// `P` then `ν_zz` entries: the `q̈` (or `v⁺`) components, `E × n`.
    bt: DMatrix<f64>,
    /// The `λ` (or `Λ`) components, `E × r`.
    ct: DMatrix<f64>,
    /// `ν_z` stacked: `[∂q̈/∂z; ∂λ/∂z]`, `(n + r) × nz`.
    nu_z: DMatrix<f64>,
    /// `M[c] ν_z` of one component, `n × nz`.
    t: DMatrix<f64>,
    /// `γᵀ ν_zz` per entry.
    acc: DMatrix<f64>,
    /// `γ`, stacked `[γ_q̈; γ_λ]`.
    gamma: Vec<f64>,
}

impl Slab {
    /// Sized for `e` entries, `n` coordinates, `r` rows and `nz` columns of
    /// `z`; allocates only when the sizes change (first use).
    fn ensure(&mut self, e: usize, n: usize, r: usize, nz: usize) {
        if self.bt.shape() != (e, n) || self.ct.shape() != (e, r) || self.t.shape() != (n, nz) {
            self.bt = DMatrix::zeros(e, n);
            self.ct = DMatrix::zeros(e, r);
            self.nu_z = DMatrix::zeros(n + r, nz);
            self.t = DMatrix::zeros(n, nz);
            self.acc = DMatrix::zeros(e, 1);
            self.gamma = vec![0.0; n + r];
        }
    }

    /// Column `c` of the tensor (`c < n`: a `q̈` component, else `λ`).
    fn column(&mut self, c: usize) -> &mut [f64] {
        let (e, n) = self.bt.shape();
        if c < n {
            &mut self.bt.as_mut_slice()[c * e..(c + 1) * e]
        } else {
            &mut self.ct.as_mut_slice()[(c - n) * e..(c - n + 1) * e]
        }
    }

    /// `t = [A B] ν_z` (`A` n × n, `B` n × r): every block of `z` at once;
    /// `B = None` when it is structurally zero.
    fn mul_m(&mut self, a: &DMatrix<f64>, b: Option<&DMatrix<f64>>) {
        let (n, nz) = (a.nrows(), self.t.ncols());
        let ld = self.nu_z.nrows();
        self.t.fill(0.0);
        let (nu, t) = (self.nu_z.as_slice(), self.t.as_mut_slice());
        gemm_nn_add((n, nz, n), 1.0, (a.as_slice(), n), (nu, ld), (t, n));
        if let Some(b) = b {
            let r = b.ncols();
            gemm_nn_add((n, nz, r), 1.0, (b.as_slice(), n), (&nu[n..], ld), (t, n));
        }
    }

    /// `ν_zz = -K⁻¹ P` in one multi-right-hand-side solve, then
    /// `acc = γᵀ ν_zz` (sign included).
    fn solve_and_contract(&mut self, p: &ContactPartials, gq: &[f64], gl: &[f64]) {
        p.dynamics
            .solve_kkt_rows_in_place(&mut self.bt, &mut self.ct);
        let (e, n, r) = (self.bt.nrows(), self.bt.ncols(), self.ct.ncols());
        self.gamma[..n].copy_from_slice(gq);
        self.gamma[n..].copy_from_slice(gl);
        self.acc.fill(0.0);
        let acc = self.acc.as_mut_slice();
        let g = self.gamma.as_slice();
        gemm_nn_add((e, 1, n), -1.0, (self.bt.as_slice(), e), (g, n), (acc, e));
        gemm_nn_add(
            (e, 1, r),
            -1.0,
            (self.ct.as_slice(), e),
            (&g[n..], r.max(1)),
            (acc, e),
        );
    }
}

/// `dst[rows.., col0 + j] = [top; bottom][:, j]`: a block of `ν_z`.
fn put(dst: &mut DMatrix<f64>, col0: usize, top: &DMatrix<f64>, bottom: &DMatrix<f64>) {
    let (n, r, ld) = (top.nrows(), bottom.nrows(), dst.nrows());
    let d = dst.as_mut_slice();
    for j in 0..top.ncols() {
        let d = &mut d[(col0 + j) * ld..(col0 + j + 1) * ld];
        d[..n].copy_from_slice(&top.as_slice()[j * n..(j + 1) * n]);
        d[n..].copy_from_slice(&bottom.as_slice()[j * r..(j + 1) * r]);
    }
}

/// Writes the lower triangle of the symmetric `a + t[:, 0..n] + t[:, 0..n]ᵀ`
/// (`add_t`) or of `a` alone into `col`, by columns; returns the entries
/// written.
fn lower(col: &mut [f64], a: &DMatrix<f64>, t: Option<&DMatrix<f64>>) -> usize {
    let n = a.nrows();
    let (a, mut e) = (a.as_slice(), 0);
    for j in 0..n {
        let len = n - j;
        let dst = &mut col[e..e + len];
        dst.copy_from_slice(&a[j + j * n..(j + 1) * n]);
        if let Some(t) = t {
            let t = t.as_slice();
            for (k, d) in dst.iter_mut().enumerate() {
                let i = j + k;
                *d += t[i + j * n] + t[j + i * n];
            }
        }
        e += len;
    }
    e
}

/// Writes `s a + t[:, col0..col0 + n]` (or `t`'s block alone) into `col`,
/// column by column; returns the entries written.
fn full(col: &mut [f64], a: Option<(&DMatrix<f64>, f64)>, t: &DMatrix<f64>, col0: usize) -> usize {
    let n = t.nrows();
    let ts = &t.as_slice()[col0 * n..(col0 + n) * n];
    let dst = &mut col[..n * n];
    dst.copy_from_slice(ts);
    if let Some((a, s)) = a {
        for (d, x) in dst.iter_mut().zip(a.as_slice()) {
            *d += s * x;
        }
    }
    n * n
}

/// Reads the symmetric block stored as its lower triangle from `acc` into
/// `out` (both triangles); returns the entries read.
fn read_lower(acc: &[f64], out: &mut DMatrix<f64>) -> usize {
    let n = out.nrows();
    let mut e = 0;
    for j in 0..n {
        for i in j..n {
            out[(i, j)] = acc[e];
            out[(j, i)] = acc[e];
            e += 1;
        }
    }
    e
}

/// Workspaces of the tensor routes and of the oracle, allocated on first use.
#[derive(Clone, Debug, Default)]
pub(crate) struct TensorWork {
    forward: Slab,
    impact: Slab,
    /// The oracle's `(3n)²` slices, one per residual component.
    pub(crate) naive: Vec<DMatrix<f64>>,
    /// The oracle's contracted result.
    pub(crate) naive_acc: DMatrix<f64>,
}

impl ContactPartials {
    /// The contraction `γᵀ ∂²ν/∂z∂y` of [`ContactPartials::forward_hess`]
    /// the conventional way (after [`ContactPartials::forward`] at the same
    /// state), into `hess_*`: the tensor `∂²ν/∂z∂y` is formed (its
    /// structurally non-zero blocks `qq`, `qv`, `vv`, `qτ`, one triangle of
    /// the symmetric ones, all `n + r` components), then contracted with γ.
    /// With Baumgarte gains set, each contact row's slice includes the gain
    /// term's Hessian (the stabilized tensor). The route is documented in
    /// `runtime/src/partials/tensor.rs`. The baseline the paper's way is
    /// timed against; allocates its tensor on first use only.
    pub fn forward_hess_tensor<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &mut R,
        gamma_qdd: &[f64],
        gamma_lambda: &[f64],
    ) -> Result<(), GammaError> {
        gamma_check("qdd", gamma_qdd.len(), self.nv, "one per coordinate")?;
        gamma_check("lambda", gamma_lambda.len(), self.nc, "one per contact row")?;
        let (n, r) = (self.nv, self.nc);
        let tri = n * (n + 1) / 2;
        let mut s = std::mem::take(&mut self.tensor.forward);
        s.ensure(2 * tri + 2 * n * n, n, r, 3 * n);
        put(&mut s.nu_z, 0, &self.dqdd_dq, &self.dlambda_dq);
        put(&mut s.nu_z, n, &self.dqdd_dv, &self.dlambda_dv);
        put(&mut s.nu_z, 2 * n, &self.dqdd_dtau, &self.dlambda_dtau);
        for c in 0..n + r {
            // residual component c: mRNEAc's Hessian at a unit multiplier
            self.xi_q.fill(0.0);
            self.pi.fill(0.0);
            if c < n {
                self.xi_q[c] = 1.0;
            } else {
                self.pi[c - n] = -1.0;
            }
            self.mrneac_hess_at_multipliers(robot);
            if c >= n {
                // the gains' rows -(K_d Jc v + K_p (p - p*))_k: their own
                // q–q and q–v Hessian at π = -e_k, into this slice
                self.baumgarte_hess_into_a_nn(robot);
            }
            let [hqq, hqv, hvv, hqa, _] = &self.a_nn;
            // a contact row's residual -a_c has no λ: its H_qλ is zero
            s.mul_m(hqa, (c < n).then_some(&self.a_nr));
            let t = std::mem::take(&mut s.t);
            let col = s.column(c);
            // qq (lower), qv, vv (lower), qτ: P = R_zz + M ν_z + (M ν_z)ᵀ
            let mut e = lower(col, hqq, Some(&t));
            e += full(&mut col[e..], Some((hqv, 1.0)), &t, n);
            e += lower(&mut col[e..], hvv, None);
            full(&mut col[e..], None, &t, 2 * n);
            s.t = t;
        }
        s.solve_and_contract(self, gamma_qdd, gamma_lambda);
        let acc = s.acc.as_slice();
        let mut e = read_lower(acc, &mut self.hess_qq);
        self.hess_qv
            .as_mut_slice()
            .copy_from_slice(&acc[e..e + n * n]);
        e += n * n;
        e += read_lower(&acc[e..], &mut self.hess_vv);
        self.hess_qtau
            .as_mut_slice()
            .copy_from_slice(&acc[e..e + n * n]);
        self.tensor.forward = s;
        Ok(())
    }

    /// The contraction `γᵀ ∂²(v⁺, Λ)/∂z∂y` of [`ContactPartials::impact_hess`]
    /// the conventional way (after [`ContactPartials::impact`] at the same
    /// state), into `impact_hess_*`: the tensor's `qq` (one triangle) and
    /// `qv⁻` blocks for all `n + r` components (`v⁻v⁻` is zero: the map is
    /// linear in `v⁻`), residual slices from `impact_hess` at unit
    /// multipliers, one multi-right-hand-side KKT solve, then contracted.
    /// Allocates its tensor on first use only.
    pub fn impact_hess_tensor<R: ResidualDerivatives + ?Sized>(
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
        let (n, r) = (self.nv, self.nc);
        let mut s = std::mem::take(&mut self.tensor.impact);
        s.ensure(n * (n + 1) / 2 + n * n, n, r, 2 * n);
        put(&mut s.nu_z, 0, &self.dvplus_dq, &self.dimpulse_dq);
        put(&mut s.nu_z, n, &self.dvplus_dvminus, &self.dimpulse_dvminus);
        for c in 0..n + r {
            self.xi_q.fill(0.0);
            self.pi.fill(0.0);
            if c < n {
                self.xi_q[c] = 1.0;
            } else {
                self.pi[c - n] = -1.0;
            }
            self.impact_hess_at_multipliers(robot);
            let [hqq, hqd, hqu, ..] = &mut self.a_nn;
            // M = [H_qd + H_qu, H_qΛ]; R_qv⁻ = -H_qd (d = v⁺ - v⁻); a contact
            // row's residual -Jc v⁺ has neither d nor Λ: H_qd = H_qΛ = 0
            *hqu += &*hqd;
            s.mul_m(hqu, (c < n).then_some(&self.a_nr));
            let t = std::mem::take(&mut s.t);
            let col = s.column(c);
            let e = lower(col, hqq, Some(&t));
            full(&mut col[e..], Some((hqd, -1.0)), &t, n);
            s.t = t;
        }
        s.solve_and_contract(self, gamma_v, gamma_impulse);
        let acc = s.acc.as_slice();
        let e = read_lower(acc, &mut self.impact_hess_qq);
        self.impact_hess_qv
            .as_mut_slice()
            .copy_from_slice(&acc[e..e + n * n]);
        self.tensor.impact = s;
        Ok(())
    }
}
