//! Multiple shooting (feasibility-driven DDP, Mastalli et al. 2020): the
//! gaps `f̄_k = f(x_k, u_k) - x_(k+1)` at running and impact nodes, and
//! their terms in the backward sweep.
//!
//! The forward sweep rolls out `x̂_(k+1) = f(x̂_k, û_k) - (1 - α) f̄_k`
//! (`û = ū + α k + K (x̂ - x̄)`), so a full step closes every gap and a
//! step `α` leaves `(1 - α) f̄`. The backward sweep models the next value
//! across the gap: a node's Q-function takes its first-order terms from
//! `V'_x + V'_xx f̄` (the model gradient where the dynamics land), its
//! second-order dynamics terms are contracted with `W'_x`, the closed-loop
//! costate of the current trajectory (`W_x = Q^W_x + Kᵀ Q^W_u`, the
//! Q-function's gradient with `W'_x` in place of `V'_x + V'_xx f̄`), and
//! `V_xx` is then the closed-loop Hessian of the rollout's cost. With `s`
//! the derivative of `W_x` along the step, each node adds to the expected
//! change `α dv1 + α² dv2`
//!
//! ```text
//! dv1 += kᵀ Q^W_u + W'_xᵀ f̄
//! dv2 += ½ kᵀ Q_uu k + kᵀ f_uᵀ s̃' + f̄ᵀ s' + ½ f̄ᵀ V'_xx f̄,   s̃' = s' + V'_xx f̄
//! s    = (f_x + f_u K)ᵀ s̃' + (Kᵀ Q_uu + Q_uxᵀ) k
//! ```
//!
//! (an impact node: `k = 0`, `K` empty), which is the FDDP rollout's cost
//! change exactly to second order in `α` with full second order (the
//! derivatives of `W(δx, α)`, the rollout's cost from `x̄_k + δx`). With
//! every gap zero the sweep is the single-shooting one, operation for
//! operation.

use super::{DdpSolver, NodeWork, RunningWork, Sweep};
use crate::solver::Shooting;
use nalgebra::DVector;
use rbdgen_runtime::ResidualDerivatives;

/// Before a node's expansion across the gap `gap`: adds the gap's
/// expected-change terms and turns `V'_x`, `s'` into `V'_x + V'_xx f̄`,
/// `s' + V'_xx f̄` (`W'_x` stays in `wx_next`).
pub(super) fn shift_by_gap(sw: &mut Sweep, gap: &DVector<f64>) {
    sw.gap_v.gemv(1.0, &sw.vxx_next, gap, 0.0);
    sw.dv1 += sw.wx_next.dot(gap);
    sw.dv2 += gap.dot(&sw.sx_next) + 0.5 * gap.dot(&sw.gap_v);
    sw.vx_next += &sw.gap_v;
    sw.sx_next += &sw.gap_v;
}

/// After a running node's value update across a gap: the closed-loop
/// costate `W_x = V_x - (f_x + f_u K)ᵀ d` with `d = (V'_x + V'_xx f̄) -
/// W'_x`, and the first-order term's correction `-kᵀ f_uᵀ d`.
pub(super) fn closed_loop_costate(w: &RunningWork, sw: &mut Sweep) {
    sw.gap_v.copy_from(&sw.vx_next);
    sw.gap_v -= &sw.wx_next;
    sw.fus.gemv_tr(1.0, &w.step.fu, &sw.gap_v, 0.0);
    sw.wx.copy_from(&sw.vx);
    sw.wx.gemv_tr(-1.0, &w.step.fx, &sw.gap_v, 1.0);
    sw.wx.gemv_tr(-1.0, &w.gain, &sw.fus, 1.0);
    sw.dv1 -= w.k.dot(&sw.fus);
}

impl<R: ResidualDerivatives> DdpSolver<R> {
    /// Multiple shooting: the gaps of the nominal from every node's step
    /// (computed at the nominal), and whether all are zero. Single
    /// shooting: nothing (the nominal counts as feasible).
    pub(super) fn update_gaps(&mut self) {
        self.max_gap = 0.0;
        if self.options.shooting == Shooting::Single {
            return;
        }
        for (k, node) in self.nodes.iter().enumerate() {
            let next = match node {
                NodeWork::Running { work, .. } => &work.step.x_next,
                NodeWork::Impact { work, .. } => &work.step.x_next,
            };
            let gap = &mut self.gaps[k];
            gap.copy_from(next);
            *gap -= &self.nominal.xs[k + 1];
            self.max_gap = self.max_gap.max(gap.amax());
        }
        if !self.max_gap.is_finite() {
            self.max_gap = f64::INFINITY;
        }
    }

    /// Whether the nominal has nonzero gaps (multiple shooting only).
    pub(super) fn gapped(&self) -> bool {
        self.max_gap != 0.0
    }

    /// The gaps `f(x_k, u_k) - x_(k+1)` of the current trajectory, one per
    /// node (all zero in single shooting and after a full step).
    pub fn gaps(&self) -> &[DVector<f64>] {
        &self.gaps
    }

    /// The largest gap entry `max |f(x_k, u_k) - x_(k+1)|` (the
    /// infeasibility; 0 in single shooting).
    pub fn max_gap(&self) -> f64 {
        self.max_gap
    }
}
