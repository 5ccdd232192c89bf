//! What a solve reports: one [`IterationStats`] row per iteration (the
//! familiar DDP table: iter, cost, stop, |grad|, reg, step, dV-exp, dV),
//! why it stopped ([`Termination`], egg's `StopReason`) and the
//! [`SolveReport`] of a whole solve.

use super::DdpSolver;
use crate::qfunction::SecondOrder;
use rbdgen_runtime::ResidualDerivatives;
use std::time::Instant;

/// One row of the per-iteration table.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IterationStats {
    /// Iteration (counted across augmented-Lagrangian updates).
    pub iteration: usize,
    /// Augmented-Lagrangian update this iteration belongs to.
    pub outer: usize,
    /// Total cost (merit: running + terminal + barrier + AL terms) after the
    /// iteration.
    pub cost: f64,
    /// Largest inequality violation (torque limits, friction cone).
    pub violation: f64,
    /// Largest switching-constraint violation `|g|` (m).
    pub switching: f64,
    /// Largest gap entry `max |f(x_k, u_k) - x_(k+1)|` after the iteration
    /// (multiple shooting; 0 in single shooting).
    pub gaps: f64,
    /// `max |Q_u|` over the nodes (the control gradient).
    pub grad: f64,
    /// Regularization used by the accepted backward sweep.
    pub reg: f64,
    /// Accepted step `α` (0 when none was).
    pub alpha: f64,
    /// Expected reduction `-ΔV(α)`.
    pub dv_expected: f64,
    /// Actual reduction.
    pub dv: f64,
    /// Backward sweeps this iteration took (more than one when `Q_uu` was
    /// not positive definite or no step was accepted).
    pub sweeps: usize,
    /// Rollouts of the line search.
    pub rollouts: usize,
    /// The last sweep used the second-order terms (see
    /// [`super::SecondOrderGate`]).
    pub second_order: bool,
    /// Wall time of the iteration (s).
    pub seconds: f64,
}

impl IterationStats {
    /// The table's header.
    pub fn header() -> String {
        format!(
            "{:>5} {:>3} {:>14} {:>10} {:>10} {:>9} {:>10} {:>9} {:>8} {:>10} {:>10} {:>3} {:>3} {:>9}",
            "iter",
            "al",
            "cost",
            "viol",
            "switch",
            "gaps",
            "|grad|",
            "reg",
            "step",
            "dV-exp",
            "dV",
            "bwd",
            "fwd",
            "ms"
        )
    }

    /// One formatted row.
    pub fn row(&self) -> String {
        format!(
            "{:>5} {:>3} {:>14.8e} {:>10.3e} {:>10.3e} {:>9.2e} {:>10.3e} {:>9.2e} {:>8.5} {:>10.3e} {:>10.3e} {:>3} {:>3} {:>9.2}",
            self.iteration,
            self.outer,
            self.cost,
            self.violation,
            self.switching,
            self.gaps,
            self.grad,
            self.reg,
            self.alpha,
            self.dv_expected,
            self.dv,
            self.sweeps,
            self.rollouts,
            self.seconds * 1e3
        )
    }
}

/// Why a solve ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Termination {
    /// An accepted step changed the cost by less than `cost_tol`, or (in a
    /// solve) the backward sweep predicted a full step would, with every
    /// gap closed.
    Converged,
    /// `max_iterations` reached.
    MaxIterations,
    /// The regularization exceeded `reg_max`: no descent step could be found
    /// (the current, best, trajectory is returned).
    RegularizationLimit,
}

impl Termination {
    /// A short description.
    pub fn describe(self) -> &'static str {
        match self {
            Termination::Converged => "converged (cost change below tolerance)",
            Termination::MaxIterations => "reached the iteration limit",
            Termination::RegularizationLimit => {
                "stopped: regularization limit exceeded, no descent step found (best trajectory kept)"
            }
        }
    }
}

/// Result of a solve.
#[derive(Clone, Debug, PartialEq)]
pub struct SolveReport {
    /// Why it ended.
    pub termination: Termination,
    /// Iterations run.
    pub iterations: usize,
    /// First iteration whose accepted step changed the cost by less than
    /// `cost_tol`, or whose sweep predicted so ([`Termination::Converged`];
    /// None if never).
    pub converged_at: Option<usize>,
    /// Final cost.
    pub cost: f64,
    /// Final inequality violation.
    pub violation: f64,
    /// Final switching violation.
    pub switching: f64,
    /// Wall time (s).
    pub seconds: f64,
}

impl<R: ResidualDerivatives> DdpSolver<R> {
    /// The iteration's row of the table, with the fields of a failed
    /// iteration (no step); an accepted one overwrites cost and step.
    pub(super) fn row(&mut self, start: Instant, sweeps: usize, rollouts: usize) -> IterationStats {
        let (violation, switching) = self.violations();
        IterationStats {
            iteration: self.iteration,
            outer: self.outer,
            cost: self.cost,
            violation,
            switching,
            gaps: self.max_gap,
            grad: self.sweep.grad,
            reg: self.reg,
            alpha: 0.0,
            dv_expected: 0.0,
            dv: 0.0,
            sweeps,
            rollouts,
            second_order: self.sweep_mode != SecondOrder::None,
            seconds: start.elapsed().as_secs_f64(),
        }
    }
}
