//! The solver's accessors: the problem, the current trajectory, gains,
//! cost, history and regularization.

use super::{DdpSolver, IterationStats, NodeWork};
use crate::problem::ShootingProblem;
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
}
