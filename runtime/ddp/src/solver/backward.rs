//! The backward sweep: from the last state, the value function through
//! every node — a running node's Q-function ([`crate::QExpansion`]),
//! regularization, gains and the value update; an impact node's
//! `Q_x = P_xᵀ V'_x`, `Q_xx = P_xᵀ V'_xx P_x + Σ V'_x,i ∂²P_i` — with the
//! terminal and switching terms added at every phase's end state (the
//! formulas are in the `solver` module docs).

use super::constraints::{PointWork, add_clearance};
use super::gaps::{closed_loop_costate, shift_by_gap};
use super::{DdpSolver, ImpactWork, NodeWork, RunningWork, Sweep};
use crate::problem::ShootingProblem;
use crate::qfunction::{SecondOrder, mat_mul, mat_tr_mul_add};
use nalgebra::DMatrix;
use rbdgen_runtime::ResidualDerivatives;
use rbdgen_runtime::linalg::{
    cholesky_in_place, cholesky_solve_in_place, cholesky_solve_rows_in_place, gemm_nn_add,
    gemm_tn_add,
};

/// The settings a sweep needs.
#[derive(Clone, Copy)]
struct Settings {
    mode: SecondOrder,
    reg: f64,
    reg_state: bool,
    /// Multiple shooting across nonzero gaps (see `gaps.rs`).
    gapped: bool,
}

/// The nominal at one running node.
struct At<'a> {
    k: usize,
    x: &'a [f64],
    u: &'a [f64],
    l: &'a [f64],
}

impl<R: ResidualDerivatives> DdpSolver<R> {
    /// The backward sweep at the current regularization; false if some
    /// `Q_uu + reg I` is not positive definite (or a value is not finite).
    pub(super) fn backward(&mut self) -> bool {
        let n_nodes = self.nodes.len();
        let set = Settings {
            mode: self.sweep_mode,
            reg: self.reg,
            reg_state: self.options.regularize_state,
            gapped: self.gapped(),
        };
        self.sweep.vx.fill(0.0);
        self.sweep.vxx.fill(0.0);
        self.sweep.sx.fill(0.0);
        if let Some(p) = self.terminal_at[n_nodes] {
            self.add_terminal(p, n_nodes);
        }
        if set.gapped {
            self.sweep.wx.copy_from(&self.sweep.vx);
        }
        self.sweep.dv1 = 0.0;
        self.sweep.dv2 = 0.0;
        self.sweep.grad = 0.0;
        for k in (0..n_nodes).rev() {
            let sw = &mut self.sweep;
            std::mem::swap(&mut sw.vx, &mut sw.vx_next);
            std::mem::swap(&mut sw.vxx, &mut sw.vxx_next);
            std::mem::swap(&mut sw.sx, &mut sw.sx_next);
            if set.gapped {
                std::mem::swap(&mut sw.wx, &mut sw.wx_next);
                shift_by_gap(sw, &self.gaps[k]);
            }
            let ok = match &mut self.nodes[k] {
                NodeWork::Running { phase, work } => {
                    let at = At {
                        k,
                        x: self.nominal.xs[k].as_slice(),
                        u: self.nominal.us[k].as_slice(),
                        l: self.nominal.ls[k].as_slice(),
                    };
                    running(
                        work,
                        &mut self.problem,
                        *phase,
                        at,
                        &mut self.al.clearance,
                        sw,
                        set,
                    )
                }
                NodeWork::Impact { work, .. } => {
                    let x = self.nominal.xs[k].as_slice();
                    impact(work, &mut self.problem, (k, x), sw, set)
                }
            };
            if !ok {
                return false;
            }
            if let Some(p) = self.terminal_at[k]
                && k > 0
            {
                if set.gapped {
                    self.sweep.gap_v.copy_from(&self.sweep.vx);
                }
                self.add_terminal(p, k);
                if set.gapped {
                    // the terminal gradient enters W_x too
                    let sw = &mut self.sweep;
                    sw.wx += &sw.vx;
                    sw.wx -= &sw.gap_v;
                }
            }
            if !self.sweep.vx.iter().all(|v| v.is_finite()) {
                return false;
            }
        }
        true
    }
}

/// A running node: cost derivatives (integrated), the Q-function, gains,
/// the expected-change terms and the value update. False if `Q_uu + reg I`
/// is not positive definite or the expansion failed.
fn running<R: ResidualDerivatives>(
    w: &mut RunningWork,
    problem: &mut ShootingProblem<R>,
    phase: usize,
    at: At<'_>,
    clearance: &mut PointWork,
    sw: &mut Sweep,
    set: Settings,
) -> bool {
    // cost derivatives, integrated
    w.l.clear();
    let second = set.mode != SecondOrder::None;
    let charge = problem.charge(at.k);
    problem.add_charged(charge, (at.x, at.u, at.l), &mut w.l, second);
    let p = &problem.phases[phase];
    let robot = &mut problem.modes[p.mode];
    if let Some(c) = problem.clearance {
        let ground = problem.ground;
        add_clearance(
            robot.inner_mut(),
            clearance,
            c,
            ground,
            &p.swing,
            at.x,
            &mut w.l,
        );
    }
    w.l.scale(p.h);
    let expanded = if set.gapped {
        w.q.expand_contracting(
            robot,
            &mut w.step,
            &w.l,
            &sw.vx_next,
            &sw.wx_next,
            &sw.vxx_next,
            set.mode,
        )
    } else {
        w.q.expand(
            robot,
            &mut w.step,
            &w.l,
            &sw.vx_next,
            &sw.vxx_next,
            set.mode,
        )
    };
    if expanded.is_err() {
        return false;
    }
    if !gains(w, sw, set) {
        return false;
    }
    value_update(w, sw);
    if set.gapped {
        closed_loop_costate(w, sw);
    }
    true
}

/// Regularizes, factors `Q_uu + reg I` and solves for `k` and `K`; adds
/// the node's expected-change terms. False if not positive definite.
fn gains(w: &mut RunningWork, sw: &mut Sweep, set: Settings) -> bool {
    let q = &mut w.q;
    let (nx, nu) = (q.qx.len(), q.qu.len());
    let reg = set.reg;
    if set.reg_state {
        for i in 0..nx {
            q.qxx[(i, i)] += reg;
        }
    }
    w.quu.copy_from(&q.quu);
    for i in 0..nu {
        w.quu[(i, i)] += reg;
    }
    if cholesky_in_place(&mut w.quu, 1e-14).is_err() {
        return false;
    }
    // k = -Quu⁻¹ Qu, K = -Quu⁻¹ Qux
    for i in 0..nu {
        w.k[i] = -q.qu[i];
    }
    cholesky_solve_in_place(&w.quu, w.k.as_mut_slice());
    // all nx right-hand sides at once, as rows of -Quxᵀ
    for j in 0..nx {
        for i in 0..nu {
            sw.tmp_xu[(j, i)] = -q.qux[(i, j)];
        }
    }
    cholesky_solve_rows_in_place(&w.quu, &mut sw.tmp_xu);
    w.gain.tr_copy_from(&sw.tmp_xu);
    // unregularized Quu in the value update and dV;
    // fus = f_uᵀ s', quk = Quu k
    sw.fus.gemv_tr(1.0, &w.step.fu, &sw.sx_next, 0.0);
    let mut kq = 0.0;
    let mut kqk = 0.0;
    let mut kfs = 0.0;
    for i in 0..nu {
        kq += w.k[i] * q.qu[i];
        kfs += w.k[i] * sw.fus[i];
        sw.grad = sw.grad.max(q.qu[i].abs());
        let mut quk = 0.0;
        for j in 0..nu {
            quk += q.quu[(i, j)] * w.k[j];
        }
        sw.quk[i] = quk;
        kqk += w.k[i] * quk;
    }
    sw.dv1 += kq;
    sw.dv2 += 0.5 * kqk + kfs;
    true
}

/// `V_x = Q_x + KᵀQ_u`, `s = f_xᵀ s' + Kᵀ(f_uᵀ s' + Q_uu k) + Q_uxᵀ k`,
/// `V_xx = Q_xx + P + Pᵀ` (symmetrized), `P = Kᵀ(½ Q_uu K + Q_ux)`.
fn value_update(w: &mut RunningWork, sw: &mut Sweep) {
    let q = &w.q;
    let (nx, nu) = (q.qx.len(), q.qu.len());
    sw.sx.gemv_tr(1.0, &w.step.fx, &sw.sx_next, 0.0);
    for j in 0..nx {
        let mut v = q.qx[j];
        let mut sj = sw.sx[j];
        for i in 0..nu {
            v += w.gain[(i, j)] * q.qu[i];
            sj += w.gain[(i, j)] * (sw.fus[i] + sw.quk[i]) + q.qux[(i, j)] * w.k[i];
        }
        sw.vx[j] = v;
        sw.sx[j] = sj;
    }
    // V_xx = Qxx + Kᵀ Quu K + Kᵀ Qux + Quxᵀ K = Qxx + P + Pᵀ
    // with P = Kᵀ G, G = ½ Quu K + Qux
    sw.tmp_ux.copy_from(&q.qux);
    gemm_nn_add(
        (nu, nx, nu),
        0.5,
        (q.quu.as_slice(), nu),
        (w.gain.as_slice(), nu),
        (sw.tmp_ux.as_mut_slice(), nu),
    );
    sw.tmp_xx.fill(0.0);
    gemm_tn_add(
        (nx, nx, nu),
        1.0,
        (w.gain.as_slice(), nu),
        (sw.tmp_ux.as_slice(), nu),
        (sw.tmp_xx.as_mut_slice(), nx),
        &mut sw.scratch,
    );
    // symmetrized: ½ (Qxx + Qxxᵀ) + P + Pᵀ
    let (v, qx, pm) = (
        sw.vxx.as_mut_slice(),
        q.qxx.as_slice(),
        sw.tmp_xx.as_slice(),
    );
    for j in 0..nx {
        for i in j..nx {
            let (ij, ji) = (i + j * nx, j + i * nx);
            let a = 0.5 * (qx[ij] + qx[ji]) + pm[ij] + pm[ji];
            v[ij] = a;
            v[ji] = a;
        }
    }
}

/// An impact node: `V = P_xᵀ V'_x`, `V_xx = P_xᵀ V'_xx P_x` + the
/// second-order term (+ `reg I` when the state is regularized). False if
/// the second-order term failed.
fn impact<R: ResidualDerivatives>(
    w: &mut ImpactWork,
    problem: &mut ShootingProblem<R>,
    (k, x): (usize, &[f64]),
    sw: &mut Sweep,
    set: Settings,
) -> bool {
    let robot = &mut problem.modes[problem.node_mode[k]];
    let step = &mut w.step;
    sw.vx.gemv_tr(1.0, &step.fx, &sw.vx_next, 0.0);
    sw.sx.gemv_tr(1.0, &step.fx, &sw.sx_next, 0.0);
    mat_mul(&sw.vxx_next, &step.fx, &mut sw.tmp_xx);
    sw.vxx.fill(0.0);
    mat_tr_mul_add(&step.fx, &sw.tmp_xx, &mut sw.vxx, &mut sw.scratch);
    // the closed-loop costate across a gap (see `gaps.rs`)
    let gamma = if set.gapped {
        sw.wx.gemv_tr(1.0, &step.fx, &sw.wx_next, 0.0);
        sw.wx_next.as_slice()
    } else {
        sw.vx_next.as_slice()
    };
    let ok = match set.mode {
        SecondOrder::None => Ok(()),
        SecondOrder::Mrneac => step.second_order(robot, gamma, &w.zeros),
        SecondOrder::Tensor => step.second_order_tensor(robot, gamma, &w.zeros),
    };
    if ok.is_err() {
        return false;
    }
    if set.mode != SecondOrder::None {
        sw.vxx += &step.xx;
    }
    // the impact node's own costs, on the pre-impact state
    let second = set.mode != SecondOrder::None;
    let charge = problem.charge(k);
    problem.add_charged_state(charge, x, (&mut sw.vx, &mut sw.vxx), second);
    if set.reg_state {
        let nx = sw.vxx.nrows();
        for i in 0..nx {
            sw.vxx[(i, i)] += set.reg;
        }
    }
    symmetrize(&mut sw.vxx);
    true
}

/// `a ← ½ (a + aᵀ)`.
fn symmetrize(a: &mut DMatrix<f64>) {
    let n = a.nrows();
    let s = a.as_mut_slice();
    for j in 0..n {
        for i in j + 1..n {
            let m = 0.5 * (s[i + j * n] + s[j + i * n]);
            s[i + j * n] = m;
            s[j + i * n] = m;
        }
    }
}
