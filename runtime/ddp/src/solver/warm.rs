//! Warm starts for a receding horizon (`crate::mpc`): a solver built
//! without a rollout, node data copied from another solver of the same
//! gait (or from itself, shifted), and a restart from a new initial
//! state. Nothing here allocates (error paths aside).

use super::{DdpOptions, DdpSolver, NodeWork, Shooting};
use crate::problem::{ShootingProblem, ShootingProblemError, check_finite};
use nalgebra::{DMatrix, DVector};
use rbdgen_runtime::ResidualDerivatives;

impl<R: ResidualDerivatives> DdpSolver<R> {
    /// A solver with its workspace and a zero trajectory: to be filled by
    /// `copy_node_from` / `set_state` and started by `restart`.
    pub(crate) fn unstarted(problem: ShootingProblem<R>, options: DdpOptions) -> Self {
        Self::allocate(problem, options)
    }

    /// Node `k`'s control and gains from node `sk` of `src` (both running
    /// nodes with the same sizes; otherwise the control and gains are
    /// zeroed). Impact nodes have neither.
    pub(crate) fn copy_node_from(&mut self, k: usize, src: Option<(&DdpSolver<R>, usize)>) {
        let NodeWork::Running { work: w, .. } = &mut self.nodes[k] else {
            return;
        };
        let from = src.and_then(|(s, sk)| match &s.nodes[sk] {
            NodeWork::Running { work: sw, .. } => Some((&s.nominal.us[sk], &sw.k, &sw.gain)),
            NodeWork::Impact { .. } => None,
        });
        match from {
            Some((u, kf, g))
                if u.len() == self.nominal.us[k].len() && g.shape() == w.gain.shape() =>
            {
                self.nominal.us[k].copy_from(u);
                w.k.copy_from(kf);
                w.gain.copy_from(g);
            }
            _ => {
                self.nominal.us[k].fill(0.0);
                w.k.fill(0.0);
                w.gain.fill(0.0);
            }
        }
    }

    /// Node `k`'s control and gains from this solver's node `sk`.
    pub(crate) fn copy_node_within(&mut self, k: usize, sk: usize) {
        if k == sk {
            return;
        }
        let (lo, hi) = (k.min(sk), k.max(sk));
        let (a, b) = self.nodes.split_at_mut(hi);
        let (a, b) = (&mut a[lo], &mut b[0]);
        let (dst, src) = if k < sk { (a, &*b) } else { (b, &*a) };
        let (NodeWork::Running { work: d, .. }, NodeWork::Running { work: s, .. }) = (dst, src)
        else {
            return;
        };
        d.k.copy_from(&s.k);
        d.gain.copy_from(&s.gain);
        let (ua, ub) = self.nominal.us.split_at_mut(hi);
        if k < sk {
            ua[lo].copy_from(&ub[0]);
        } else {
            ub[0].copy_from(&ua[lo]);
        }
    }

    /// State `k` from `x`.
    pub(crate) fn set_state(&mut self, k: usize, x: &DVector<f64>) {
        self.nominal.xs[k].copy_from(x);
    }

    /// State `k` from this solver's state `sk`.
    pub(crate) fn copy_state_within(&mut self, k: usize, sk: usize) {
        if k == sk {
            return;
        }
        let (lo, hi) = (k.min(sk), k.max(sk));
        let (a, b) = self.nominal.xs.split_at_mut(hi);
        if k < sk {
            a[lo].copy_from(&b[0]);
        } else {
            b[0].copy_from(&a[lo]);
        }
    }

    /// The regularization of another solver (a warm start's).
    pub(crate) fn set_reg_from(&mut self, src: &DdpSolver<R>) {
        self.reg = src.reg;
        self.reg_rate = src.reg_rate;
    }

    /// Starts from `x0` about the current (copied) trajectory, as
    /// [`DdpSolver::with_guess`] does: `x0` replaces the first state and
    /// the problem's initial state, the dynamics' derivatives and the cost
    /// are those of the guess, the history is cleared.
    pub(crate) fn restart(&mut self, x0: &[f64]) -> Result<(), ShootingProblemError> {
        let nx = 2 * self.problem.nv;
        if x0.len() != nx {
            return Err(ShootingProblemError::WrongSize {
                what: "the measured state x0 = [q; v]".into(),
                expected: nx,
                got: x0.len(),
            });
        }
        check_finite("the measured state x0", x0)?;
        self.problem.x0.copy_from_slice(x0);
        self.nominal.xs[0].copy_from_slice(x0);
        self.history.clear();
        self.differentiate_guess()?;
        self.cost = self.evaluate_nominal();
        self.first_infeasible = self.options.shooting == Shooting::Single;
        Ok(())
    }

    /// The running node's control `ū`, and gain `K` (None at an impact node).
    pub(crate) fn node_policy(&self, k: usize) -> Option<(&DVector<f64>, &DMatrix<f64>)> {
        match &self.nodes[k] {
            NodeWork::Running { work, .. } => Some((&self.nominal.us[k], &work.gain)),
            NodeWork::Impact { .. } => None,
        }
    }
}
