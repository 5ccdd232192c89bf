//! The solver's accessors: the problem, the current trajectory, gains,
//! cost, history and regularization; and the parts of an iteration, one at
//! a time, for benchmarks.

use super::{DdpSolver, IterationStats, NodeWork};
use crate::problem::{ShootingProblem, ShootingProblemError};
use nalgebra::{DMatrix, DVector};
use rbdgen_runtime::ResidualDerivatives;

impl<R: ResidualDerivatives> DdpSolver<R> {
    /// Sets a callback called after every iteration (the library is quiet
    /// otherwise).
    pub fn set_callback(&mut self, f: impl FnMut(&IterationStats) + Send + 'static) {
        self.callback = Some(Box::new(f));
    }

    /// The problem.
    pub fn problem(&self) -> &ShootingProblem<R> {
        &self.problem
    }

    /// The problem, mutably (e.g. to evaluate its robots).
    pub fn problem_mut(&mut self) -> &mut ShootingProblem<R> {
        &mut self.problem
    }

    /// Current states (`nodes + 1`).
    pub fn states(&self) -> &[DVector<f64>] {
        &self.nominal.xs
    }

    /// Current controls, one per node (empty at impact nodes).
    pub fn controls(&self) -> &[DVector<f64>] {
        &self.nominal.us
    }

    /// Controls of the running nodes only, in order (the shape
    /// [`DdpSolver::new`] takes).
    pub fn running_controls(&self) -> Vec<DVector<f64>> {
        self.nodes
            .iter()
            .zip(&self.nominal.us)
            .filter(|(n, _)| matches!(n, NodeWork::Running { .. }))
            .map(|(_, u)| u.clone())
            .collect()
    }

    /// Contact forces at running nodes, impulses at impact nodes.
    pub fn forces(&self) -> &[DVector<f64>] {
        &self.nominal.ls
    }

    /// The feedforward `k` and feedback `K` of node `k` from the last
    /// backward sweep (None at impact nodes): `u = ū + k + K (x - x̄)`.
    pub fn gains(&self, k: usize) -> Option<(&DVector<f64>, &DMatrix<f64>)> {
        match &self.nodes[k] {
            NodeWork::Running { work, .. } => Some((&work.k, &work.gain)),
            NodeWork::Impact { .. } => None,
        }
    }

    /// Current total cost (merit).
    pub fn cost(&self) -> f64 {
        self.cost
    }

    /// Every iteration so far.
    pub fn history(&self) -> &[IterationStats] {
        &self.history
    }

    /// Current regularization.
    pub fn regularization(&self) -> f64 {
        self.reg
    }

    /// Sets the regularization the next backward sweep uses.
    pub fn set_regularization(&mut self, reg: f64) {
        self.reg = reg;
    }

    /// The expected-reduction model of a backward sweep at the current
    /// trajectory and regularization: `(Σ kᵀQ_u, ½ Σ kᵀQ_uu k)`, so a step
    /// `α` is expected to change the cost by `α dv1 + α² dv2` (exact to
    /// second order in α for full second-order DDP). None if `Q_uu + reg I`
    /// is not positive definite. Updates the gains.
    pub fn expected_reduction(&mut self) -> Option<(f64, f64)> {
        self.sweep_mode = self.options.mode;
        self.backward().then_some((self.sweep.dv1, self.sweep.dv2))
    }

    /// Solves the dynamics and computes the first derivatives of every node
    /// at the current trajectory (what an accepted step does; exposed for
    /// benchmarks: Crocoddyl's `calc` + `calcDiff`).
    pub fn linearize(&mut self) -> Result<(), ShootingProblemError> {
        self.differentiate_guess()
    }

    /// The cost of the rollout with step `α` and the current gains, without
    /// accepting it (None if the rollout fails).
    pub fn trial_cost(&mut self, alpha: f64) -> Option<f64> {
        self.rollout(alpha)
    }
}
