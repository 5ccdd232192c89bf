//! [`Integrator::SymplecticSe3`] inside an [`EulerStep`]: its first
//! derivatives, the weight on `q̈`'s second derivatives, the curvature of
//! its own map and the congruence the Q-expansion uses.
//!
//! With `y = (q, w)`, `w` the velocities after the step in the map's own
//! coordinates (`ν⁺` for the base, `v⁺` for the joints), the node is
//! `x⁺ = Ψ(q, w)` and `w = W(x, u)`: `f_x = Ψ_y G_x`, `f_u = Ψ_y G_u`, where
//! `G`'s q rows are `[I, 0]` (x) and `0` (u), and `Ψ_y` is symplectic
//! Euler's `T = [[I, hI], [0, I]]` on the joints with a dense 12 × 12 block
//! `B` on the base (`(q_b, ν⁺) → (q⁺_b, v⁺_b)`). The base's `ν⁺ =
//! N(θ, ṗ, θ̇, p̈, θ̈)` is linear in `q̈`, so for a costate `γ`, with `μ =
//! Ψ_yᵀ γ` on `w`:
//!
//! ```text
//! Σ γ_i ∂²x⁺_i = Σ_j γ_q̈,j ∂²q̈_j + Y₉ᵀ (Σ γ_i Ψ_i'') Y₉ + Y₁₅ᵀ (Σ μ_k N_k'') Y₁₅
//! γ_q̈ = [N_q̈ᵀ μ_b; h γ_v + h² γ_q (joints)]
//! ```
//!
//! `Y₉`, `Y₁₅` the Jacobians of Ψ's and N's inputs in `(x, u)`. Everything
//! is preallocated in [`LieWork`] (nothing allocates per step).

use super::se3::{nu_plus, psi};
use super::{EulerStep, Integrator};
use crate::math::jet::{Dual, Jet9, Real};
use nalgebra::DMatrix;

/// The factors of the last SE(3) step and the scratch of its second order.
#[derive(Clone, Debug)]
pub(crate) struct LieWork {
    /// Inputs of N: `[θ; ṗ; θ̇; p̈; θ̈]`.
    y: [f64; 15],
    /// Inputs of Ψ: `[θ; ν⁺]`.
    z: [f64; 9],
    /// `∂ν⁺/∂y`.
    n: [[f64; 15]; 6],
    /// `B = ∂(p⁺, θ⁺, ṗ⁺, θ̇⁺)/∂(p, θ, v⁺, ω⁺)`.
    b: [[f64; 12]; 12],
    /// `μ_b = B_{:, ν⁺}ᵀ γ` of the last second order.
    mu: [f64; 6],
    /// `G_x` (its w rows; the q rows stay zero).
    gx: DMatrix<f64>,
    /// `G_u` (its w rows).
    gu: DMatrix<f64>,
    yx: Vec<f64>,
    yu: Vec<f64>,
    hy: Vec<f64>,
    hyu: Vec<f64>,
    hess: [[f64; 15]; 15],
    /// Which rows of `Y` are unit rows of x (and where).
    unit: [Option<usize>; 15],
}

impl LieWork {
    pub(super) fn new(nv: usize, nu: usize) -> Self {
        let nx = 2 * nv;
        LieWork {
            y: [0.0; 15],
            z: [0.0; 9],
            n: [[0.0; 15]; 6],
            b: [[0.0; 12]; 12],
            mu: [0.0; 6],
            gx: DMatrix::zeros(nx, nx),
            gu: DMatrix::zeros(nx, nu),
            yx: vec![0.0; 15 * nx],
            yu: vec![0.0; 15 * nu],
            hy: vec![0.0; 15 * nx],
            hyu: vec![0.0; 15 * nu],
            hess: [[0.0; 15]; 15],
            unit: [None; 15],
        }
    }
}

/// Base index `k < 12` (`q_b` then `v_b`) in the state.
fn full(k: usize, n: usize) -> usize {
    if k < 6 { k } else { n + k - 6 }
}

impl EulerStep {
    /// `G_x`, `G_u` of the last SE(3) step (`None` for the other rules).
    pub(crate) fn lie_g(&self) -> Option<(&DMatrix<f64>, &DMatrix<f64>)> {
        self.lie.as_deref().map(|w| (&w.gx, &w.gu))
    }

    /// `fx`, `fu` of the SE(3) step at `(q, v)` (the dynamics solved there).
    pub(super) fn lie_first_order(&mut self, q: &[f64], v: &[f64]) {
        let (n, h, nx) = (self.n, self.h, 2 * self.n);
        let Some(w) = self.lie.as_deref_mut() else {
            return;
        };
        let p = &self.partials;
        let qdd = p.dynamics.qdd.as_slice();
        w.y = std::array::from_fn(|i| match i {
            0..3 => q[3 + i],
            3..9 => v[i - 3],
            _ => qdd[i - 9],
        });
        let nu = nu_plus(h, &std::array::from_fn(|i| Dual::<15>::var(w.y[i], i)));
        w.z = std::array::from_fn(|i| if i < 3 { q[3 + i] } else { nu[i - 3].v });
        for (row, d) in w.n.iter_mut().zip(&nu) {
            *row = d.g;
        }
        let Ok(o) = psi(h, &std::array::from_fn(|i| Dual::<9>::var(w.z[i], i))) else {
            return; // unreachable: `advance` at the same values succeeded
        };
        for (r, (row, d)) in w.b.iter_mut().zip(&o).enumerate() {
            row.fill(0.0);
            if r < 3 {
                row[r] = 1.0;
            }
            row[3..].copy_from_slice(&d.g);
        }
        // G: joints v + h q̈, base ν⁺ = N(θ, ṗ, θ̇, q̈_b) (column by column)
        let (dq, dv, dt) = (
            p.dqdd_dq.as_slice(),
            p.dqdd_dv.as_slice(),
            p.dqdd_dtau.as_slice(),
        );
        let gx = w.gx.as_mut_slice();
        for c in 0..nx {
            let src = if c < n {
                &dq[c * n..]
            } else {
                &dv[(c - n) * n..]
            };
            let col = &mut gx[c * nx + n..(c + 1) * nx];
            for j in 6..n {
                col[j] = h * src[j];
            }
            for (k, nk) in w.n.iter().enumerate() {
                col[k] = (0..6).map(|i| nk[9 + i] * src[i]).sum();
            }
        }
        for j in 6..n {
            gx[(n + j) * nx + n + j] += 1.0;
        }
        for (k, nk) in w.n.iter().enumerate() {
            for i in 0..3 {
                gx[(3 + i) * nx + n + k] += nk[i];
            }
            for i in 0..6 {
                gx[(n + i) * nx + n + k] += nk[3 + i];
            }
        }
        let gu = w.gu.as_mut_slice();
        for (l, &a) in self.actuated.iter().enumerate() {
            let src = &dt[a * n..(a + 1) * n];
            let col = &mut gu[l * nx + n..(l + 1) * nx];
            for j in 6..n {
                col[j] = h * src[j];
            }
            for (k, nk) in w.n.iter().enumerate() {
                col[k] = (0..6).map(|i| nk[9 + i] * src[i]).sum();
            }
        }
        // f = Ψ_y G, column by column: joints T's rows, the base B's
        let (fx, fu) = (self.fx.as_mut_slice(), self.fu.as_mut_slice());
        let b = &w.b;
        let psi_col = |g: &[f64], out: &mut [f64], unit: Option<usize>| {
            // g: a column of G (its w rows at n..), out: the column of f
            for j in 6..n {
                out[j] = h * g[n + j];
                out[n + j] = g[n + j];
            }
            for (r, br) in b.iter().enumerate() {
                let mut s: f64 = (6..12).map(|cc| br[cc] * g[n + cc - 6]).sum();
                if let Some(c) = unit {
                    s += br[c];
                }
                out[full(r, n)] = s;
            }
        };
        for c in 0..nx {
            let out = &mut fx[c * nx..(c + 1) * nx];
            let g = &w.gx.as_slice()[c * nx..(c + 1) * nx];
            psi_col(g, out, (c < 6).then_some(c));
            if (6..n).contains(&c) {
                out[c] += 1.0;
            }
        }
        for l in 0..fu.len() / nx {
            let out = &mut fu[l * nx..(l + 1) * nx];
            psi_col(&w.gu.as_slice()[l * nx..(l + 1) * nx], out, None);
        }
    }

    /// `γ_q̈ = Φ_q̈ᵀ γ` of the SE(3) step into `gamma_qdd` (and `μ_b`).
    pub(super) fn lie_gamma_qdd(&mut self, gamma_x: &[f64]) {
        let (n, h) = (self.n, self.h);
        let h2 = h * h;
        for i in 6..n {
            self.gamma_qdd[i] = h * gamma_x[n + i] + h2 * gamma_x[i];
        }
        let Some(w) = self.lie.as_deref_mut() else {
            return;
        };
        for k in 0..6 {
            w.mu[k] = (0..12).map(|r| w.b[r][6 + k] * gamma_x[full(r, n)]).sum();
        }
        for i in 0..6 {
            self.gamma_qdd[i] = (0..6).map(|k| w.n[k][9 + i] * w.mu[k]).sum();
        }
    }

    /// Adds the curvature of the SE(3) map to `xx`, `ux`, `uu` (after
    /// [`EulerStep::lie_gamma_qdd`] with the same `gamma_x`).
    pub(super) fn lie_curvature(&mut self, gamma_x: &[f64]) {
        if self.integrator != Integrator::SymplecticSe3 {
            return;
        }
        let (n, h, nx) = (self.n, self.h, 2 * self.n);
        let Some(w) = self.lie.as_deref_mut() else {
            return;
        };
        let nu = self.actuated.len();
        // Ψ's curvature over [θ; ν⁺]
        let Ok(o) = psi(h, &std::array::from_fn(|i| Jet9::var(w.z[i], i))) else {
            return; // unreachable: the step at the same values succeeded
        };
        for row in w.hess.iter_mut() {
            row.fill(0.0);
        }
        for (r, d) in o.iter().enumerate() {
            let g = gamma_x[full(r, n)];
            for a in 0..9 {
                for b in 0..9 {
                    w.hess[a][b] += g * d.hess(a, b);
                }
            }
        }
        for i in 0..9 {
            w.unit[i] = (i < 3).then_some(3 + i);
            if i >= 3 {
                for c in 0..nx {
                    w.yx[i * nx + c] = w.gx[(n + i - 3, c)];
                }
                for l in 0..nu {
                    w.yu[i * nu + l] = w.gu[(n + i - 3, l)];
                }
            }
        }
        add_congruence(9, w, (&mut self.xx, &mut self.ux, &mut self.uu));
        // N's curvature over [θ; ṗ; θ̇; p̈; θ̈], weighted by μ_b: N = N0(θ, ṗ,
        // θ̇) + h M(θ) q̈_b, so Jet<9> over the first nine inputs (q̈_b held)
        // and the θ–q̈_b block h ∂(M(θ)ᵀ μ)/∂θ by Dual<3>; the rest is zero
        let y9: [Jet9; 15] = std::array::from_fn(|i| {
            if i < 9 {
                Jet9::var(w.y[i], i)
            } else {
                Jet9::c(w.y[i])
            }
        });
        let n9 = nu_plus(h, &y9);
        for row in w.hess.iter_mut() {
            row.fill(0.0);
        }
        for (k, d) in n9.iter().enumerate() {
            let m = w.mu[k];
            for a in 0..9 {
                for b in 0..9 {
                    w.hess[a][b] += m * d.hess(a, b);
                }
            }
        }
        for j in 0..6 {
            let yj: [Dual<3>; 15] = std::array::from_fn(|i| match i {
                0..3 => Dual::var(w.y[i], i),
                _ => Dual::c(if i == 9 + j { 1.0 } else { 0.0 }),
            });
            let mj = nu_plus(h, &yj);
            for i in 0..3 {
                let d: f64 = (0..6).map(|k| w.mu[k] * mj[k].g[i]).sum();
                w.hess[i][9 + j] = d;
                w.hess[9 + j][i] = d;
            }
        }
        let p = &self.partials;
        for i in 0..15 {
            w.unit[i] = match i {
                0..3 => Some(3 + i),
                3..9 => Some(n + i - 3),
                _ => None,
            };
            match i {
                0..9 => {}
                _ => {
                    let j = i - 9;
                    for c in 0..n {
                        w.yx[i * nx + c] = p.dqdd_dq[(j, c)];
                        w.yx[i * nx + n + c] = p.dqdd_dv[(j, c)];
                    }
                    for (l, &a) in self.actuated.iter().enumerate() {
                        w.yu[i * nu + l] = p.dqdd_dtau[(j, a)];
                    }
                }
            }
        }
        add_congruence(15, w, (&mut self.xx, &mut self.ux, &mut self.uu));
    }

    /// `out = Ψ_yᵀ v Ψ_y` (`v` nx × nx) for the Q-expansion's `fᵀ V' f =
    /// Gᵀ (Ψ_yᵀ V' Ψ_y) G` (O(nx² · 12)).
    pub(crate) fn lie_congruence(&self, v: &DMatrix<f64>, out: &mut DMatrix<f64>) {
        let (n, h, nx) = (self.n, self.h, 2 * self.n);
        let Some(w) = self.lie.as_deref() else {
            return;
        };
        let (vs, os) = (v.as_slice(), out.as_mut_slice());
        let col = |j: usize| j * nx..(j + 1) * nx;
        // columns: X = v Ψ_y
        for j in 6..n {
            os[col(j)].copy_from_slice(&vs[col(j)]);
            let (vq, vv) = (&vs[col(j)], &vs[col(n + j)]);
            for ((o, a), b) in os[col(n + j)].iter_mut().zip(vq).zip(vv) {
                *o = h * a + b;
            }
        }
        for cc in 0..12 {
            let o = &mut os[col(full(cc, n))];
            o.fill(0.0);
            for (r, br) in w.b.iter().enumerate() {
                let bb = br[cc];
                if bb != 0.0 {
                    o.iter_mut()
                        .zip(&vs[col(full(r, n))])
                        .for_each(|(o, x)| *o += bb * x);
                }
            }
        }
        // rows: Ψ_yᵀ X, column by column
        for c in 0..nx {
            let o = &mut os[col(c)];
            for j in 6..n {
                o[n + j] += h * o[j];
            }
            let mut t = [0.0; 12];
            for (r, br) in w.b.iter().enumerate() {
                let x = o[full(r, n)];
                for (t, &bb) in t.iter_mut().zip(br) {
                    *t += bb * x;
                }
            }
            for (cc, &t) in t.iter().enumerate() {
                o[full(cc, n)] = t;
            }
        }
    }
}

/// `xx += Yxᵀ H Yx`, `ux += Yuᵀ H Yx`, `uu += Yuᵀ H Yu` for the first `m`
/// rows/columns of `w.hess` and `Y`'s rows: `w.unit[i]` (`Some(j)`: the
/// unit row `e_j` in x, zero in u) or dense in `w.yx` (m × nx) and `w.yu`
/// (m × nu), row-major.
fn add_congruence(
    m: usize,
    w: &mut LieWork,
    (xx, ux, uu): (&mut DMatrix<f64>, &mut DMatrix<f64>, &mut DMatrix<f64>),
) {
    let (nx, nu) = (xx.nrows(), uu.nrows());
    // T = H Yx, TU = H Yu
    w.hy[..m * nx].fill(0.0);
    w.hyu[..m * nu].fill(0.0);
    for i in 0..m {
        for j in 0..m {
            let hij = w.hess[i][j];
            if hij == 0.0 {
                continue;
            }
            match w.unit[j] {
                Some(c) => w.hy[i * nx + c] += hij,
                None => {
                    let (t, y) = (&mut w.hy[i * nx..(i + 1) * nx], &w.yx[j * nx..(j + 1) * nx]);
                    t.iter_mut().zip(y).for_each(|(t, y)| *t += hij * y);
                    let (t, y) = (
                        &mut w.hyu[i * nu..(i + 1) * nu],
                        &w.yu[j * nu..(j + 1) * nu],
                    );
                    t.iter_mut().zip(y).for_each(|(t, y)| *t += hij * y);
                }
            }
        }
    }
    let (xs, us, uus) = (xx.as_mut_slice(), ux.as_mut_slice(), uu.as_mut_slice());
    for i in 0..m {
        let t = &w.hy[i * nx..(i + 1) * nx];
        match w.unit[i] {
            Some(a) => {
                for (c, &tc) in t.iter().enumerate() {
                    xs[a + c * nx] += tc;
                }
            }
            None => {
                let (yx, yu) = (&w.yx[i * nx..(i + 1) * nx], &w.yu[i * nu..(i + 1) * nu]);
                for (c, &tc) in t.iter().enumerate() {
                    let col = &mut xs[c * nx..(c + 1) * nx];
                    col.iter_mut().zip(yx).for_each(|(o, y)| *o += y * tc);
                    let col = &mut us[c * nu..(c + 1) * nu];
                    col.iter_mut().zip(yu).for_each(|(o, y)| *o += y * tc);
                }
                for (l2, &tu) in w.hyu[i * nu..(i + 1) * nu].iter().enumerate() {
                    let col = &mut uus[l2 * nu..(l2 + 1) * nu];
                    col.iter_mut().zip(yu).for_each(|(o, y)| *o += y * tu);
                }
            }
        }
    }
}
