//! The solver's settings.

use crate::qfunction::SecondOrder;

/// How the trajectory is parametrized.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Shooting {
    /// Controls only: every trajectory is a rollout from `x0` (the first
    /// iteration after [`crate::DdpSolver::with_guess`] excepted).
    #[default]
    Single,
    /// States and controls (feasibility-driven DDP, Mastalli et al. 2020):
    /// a guess keeps its states, the gaps `f(x_k, u_k) - x_(k+1)` enter the
    /// backward sweep and a step `α` shrinks them by `1 - α`.
    Multiple,
}

/// How the regularization moves between backward sweeps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RegSchedule {
    /// The seed paper's authors': `reg · reg_increase` on a failure,
    /// `reg / reg_decrease` on an accepted step.
    Fixed,
    /// Tassa et al. 2012: a rate `Δ` that remembers. A failure sets
    /// `Δ ← max(factor, Δ · factor)`, `reg ← max(reg_min, reg · Δ)`; a
    /// success sets `Δ ← min(1 / factor, Δ / factor)`, `reg ← reg · Δ`
    /// (`reg_min` when that falls below it).
    Tassa {
        /// The rate's factor `Δ0 > 1`.
        factor: f64,
    },
}

/// When an iteration's backward sweep uses the mode's second-order terms
/// (dynamics and cost curvature). Whatever the gate, mRNEAc and Tensor take
/// the same decisions (the same iterates), and a sweep with the terms is
/// exact to second order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SecondOrderGate {
    /// Every sweep; a failed one (`Q_uu + reg I` not positive definite)
    /// raises the regularization.
    #[default]
    Always,
    /// Far from the optimum the exact second-order terms can make the value
    /// function indefinite (so `Q_uu` upstream) and drive the
    /// regularization up by orders of magnitude. Here an iteration uses them
    /// only after a full step (`α = 1`) that left every gap below
    /// `gap_tol`, and a sweep with them that fails is redone at the same
    /// regularization without them (Gauss–Newton, for this iteration only)
    /// before the regularization is raised.
    AfterFullStep,
}

impl RegSchedule {
    /// Tassa's schedule with the factor of his `iLQG` code (1.6).
    pub const TASSA: RegSchedule = RegSchedule::Tassa { factor: 1.6 };
}

/// Solver settings. The defaults follow the seed paper's authors' setup,
/// but for the regularization schedule: Tassa's ([`RegSchedule::TASSA`])
/// needs 30 % fewer backward sweeps on the planar Fig. 3 protocol
/// (`RegSchedule::Fixed` is the authors').
#[derive(Clone, Debug, PartialEq)]
pub struct DdpOptions {
    /// Which second-order dynamics information the backward sweep uses.
    pub mode: SecondOrder,
    /// Single or multiple shooting.
    pub shooting: Shooting,
    /// The regularization schedule.
    pub schedule: RegSchedule,
    /// When the second-order terms are used ([`SecondOrderGate`]).
    pub second_order_gate: SecondOrderGate,
    /// Iterations per inner solve.
    pub max_iterations: usize,
    /// Stop when an accepted step changes the cost by less than this, or a
    /// solve's backward sweep predicts a full step would (gaps closed).
    pub cost_tol: f64,
    /// Initial regularization.
    pub reg_init: f64,
    /// Factor on failure (non-PD `Q_uu` or no step accepted;
    /// [`RegSchedule::Fixed`]).
    pub reg_increase: f64,
    /// Divisor on success ([`RegSchedule::Fixed`]).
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
    /// Multiple shooting: a step expected to raise the cost (closing gaps)
    /// is accepted when the cost rises by at most this multiple of the
    /// expected rise (Crocoddyl's `th_acceptnegstep`).
    pub accept_increase: f64,
    /// Multiple shooting: a solve converges only when every gap is below
    /// this (∞-norm).
    pub gap_tol: f64,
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
            shooting: Shooting::Single,
            schedule: RegSchedule::TASSA,
            second_order_gate: SecondOrderGate::Always,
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
            accept_increase: 2.0,
            gap_tol: 1e-9,
            al_updates: 5,
            al_penalty: 5.0,
            al_growth: 8.0,
            al_max_penalty: 1e8,
            al_tol: 1e-5,
        }
    }
}
