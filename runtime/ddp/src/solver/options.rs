//! The solver's settings.

use crate::qfunction::SecondOrder;

/// Solver settings. The defaults follow the seed paper's authors' setup.
#[derive(Clone, Debug, PartialEq)]
pub struct DdpOptions {
    /// Which second-order dynamics information the backward sweep uses.
    pub mode: SecondOrder,
    /// Iterations per inner solve.
    pub max_iterations: usize,
    /// Stop when an accepted step changes the cost by less than this.
    pub cost_tol: f64,
    /// Initial regularization.
    pub reg_init: f64,
    /// Factor on failure (non-PD `Q_uu` or no step accepted).
    pub reg_increase: f64,
    /// Divisor on success.
    pub reg_decrease: f64,
    /// Smallest regularization.
    pub reg_min: f64,
    /// Give up above this regularization.
    pub reg_max: f64,
    /// Also add `reg·I` to `Q_xx` (the authors' choice). Without it the
    /// backward sweep evaluates the regularized policy exactly to second
    /// order; with it the value function is damped too.
    pub regularize_state: bool,
    /// Sufficient-decrease fraction of the expected reduction.
    pub armijo: f64,
    /// Smallest line-search step tried.
    pub alpha_min: f64,
    /// Augmented-Lagrangian outer updates (of [`crate::DdpSolver::solve`]).
    pub al_updates: usize,
    /// Initial penalty `σ`.
    pub al_penalty: f64,
    /// Penalty growth per update.
    pub al_growth: f64,
    /// Largest penalty.
    pub al_max_penalty: f64,
    /// Stop the outer loop when every switching constraint is below this.
    pub al_tol: f64,
}

impl Default for DdpOptions {
    fn default() -> Self {
        DdpOptions {
            mode: SecondOrder::Mrneac,
            max_iterations: 100,
            cost_tol: 1e-9,
            reg_init: 1e-3,
            reg_increase: 4.0,
            reg_decrease: 20.0,
            reg_min: 1e-9,
            reg_max: 1e10,
            regularize_state: true,
            armijo: 0.01,
            alpha_min: 1.0 / 1024.0,
            al_updates: 5,
            al_penalty: 5.0,
            al_growth: 8.0,
            al_max_penalty: 1e8,
            al_tol: 1e-5,
        }
    }
}
