//! Hybrid-systems DDP (Li & Wensing's HSDDP with the seed paper's
//! tensor-free second-order terms).
//!
//! One iteration:
//! 1. **Backward sweep** from the last state: the value function's
//!    `V_x, V_xx` start at the last phase's terminal cost; at every state that
//!    ends a phase the phase's terminal cost and its switching-constraint
//!    augmented-Lagrangian term are added; a running node forms the
//!    Q-function of the seed paper's eq. 8 ([`crate::QExpansion`]) with the
//!    second-order dynamics terms of the chosen [`crate::SecondOrder`] mode; an
//!    impact node forms `Q_x = P_xᵀ V'_x`, `Q_xx = P_xᵀ V'_xx P_x + Σ V'_x,i
//!    ∂²P_i` (the last term dropped in `SecondOrder::None`).
//!    **Regularization**: `reg·I` is added to `Q_xx` and `Q_uu` after the
//!    second-order terms; if `Q_uu + reg·I` is not positive definite
//!    anywhere, `reg` is raised ([`RegSchedule`]: the authors' fixed
//!    factor, or Tassa's remembering rate) and the sweep restarts.
//!    Gains: `k = -(Q_uu + reg I)⁻¹ Q_u`, `K = -(Q_uu + reg I)⁻¹ Q_ux`, and
//!    the value of that (regularized) policy, `V_x = Q_x + Kᵀ Q_u` (the
//!    closed-loop costate, which the next node's second-order terms contract
//!    with) and `V_xx = Q_xx + Kᵀ Q_uu K + Kᵀ Q_ux + Q_uxᵀ K` (symmetrized;
//!    `Q_uu` unregularized). The sweep also carries `s`, the rate at which
//!    the value gradient moves with the step: `s = (f_x + f_u K)ᵀ s' +
//!    (Kᵀ Q_uu + Q_uxᵀ) k`, so the expected change of a step `α`,
//!    `α Σ kᵀQ_u + α² Σ (½ kᵀ Q_uu k + kᵀ f_uᵀ s')`, is the rollout's cost
//!    change exactly to second order in `α` for any regularization of `Q_uu`
//!    (with `regularize_state` off and full second order; iLQR's second
//!    coefficient lacks the dropped terms). Tassa's `V_x = Q_x + KᵀQ_uu k +
//!    KᵀQ_u + Q_uxᵀ k` would fold the `α = 1` part of `s` into `V_x` and make
//!    the first coefficient wrong whenever `reg > 0`.
//! 2. **Forward sweep with line search**: `u = ū + α k + K (x̂ - x̄)` rolled out
//!    from `x0` for `α = 1, ½, ¼, …`; a step is accepted when the cost drops
//!    by at least `armijo · |ΔV(α)|`, `ΔV(α) = α Σ kᵀQ_u + ½ α² Σ kᵀ Q_uu k`
//!    (the expected reduction). A rollout that fails (singular dynamics,
//!    non-finite values) counts as a rejection. Accepted: `reg` is lowered;
//!    no step accepted: `reg` is raised and the backward sweep is redone.
//!    **Multiple shooting** ([`Shooting::Multiple`], `gaps.rs`): the node
//!    states are kept with their gaps `f̄_k = f(x_k, u_k) - x_(k+1)`, the
//!    sweep models the value across them, the rollout is `x̂_(k+1) = f(x̂_k,
//!    û_k) - (1 - α) f̄_k` and a step expected to raise the cost (closing
//!    gaps) is accepted when it rises by at most `accept_increase` times
//!    that (Crocoddyl's FDDP); the expected change stays exact to second
//!    order.
//! 3. **Stop** when an accepted step changes the cost by less than
//!    `cost_tol` (with every gap below `gap_tol`), at `max_iterations`, or when `reg` exceeds `reg_max` (the
//!    best trajectory so far, the current one, is kept: it is always finite).
//!
//! Switching constraints (a landing foot at ground height when its phase
//! ends) are handled by an augmented Lagrangian, `β g + ½ σ g²`: after each
//! inner DDP solve, `β ← β + σ g` and `σ ← growth · σ` (HSDDP: 5 outer
//! updates, growth 8). The constraint's curvature `∂²g/∂q²` is exact: it is
//! half the `v v` block of mRNEAc's Hessian with `π` selecting the foot's z
//! row (the drift `J̇ v = vᵀ ∂²p/∂q² v`).
//!
//! The three [`crate::SecondOrder`] modes share everything but the dynamics'
//! second-order terms, so their timings compare like for like. After
//! [`DdpSolver::new`] an iteration does not allocate (the tensor baseline
//! allocates its tensors on first use only).

mod access;
mod backward;
mod constraints;
mod forward;
mod gaps;
mod options;
mod regularization;
mod report;
mod warm;
mod workspace;

pub use report::{IterationStats, SolveReport, Termination};

use crate::costs::CostDerivatives;
use crate::problem::{ShootingProblem, ShootingProblemError, check_finite};
use crate::qfunction::{QExpansion, SecondOrder};
use crate::steps::{EulerStep, ImpactStep};
use constraints::Constraints;
use nalgebra::{DMatrix, DVector};
use rbdgen_runtime::{ContactDynamics, ResidualDerivatives};
use std::time::Instant;

pub use options::{DdpOptions, RegSchedule, SecondOrderGate, Shooting};

/// The regularization a failure raises a zero regularization to.
const REG_FLOOR: f64 = 1e-8;

/// The most iterations the history reserves room for up front.
const HISTORY_CAP: usize = 1 << 16;

/// Per-node workspace, one per node of the problem, carrying the node's
/// phase (so the node's kind and its workspace cannot disagree).
#[derive(Debug)]
enum NodeWork {
    /// A running step of `phase` (its `Integrator`).
    Running {
        phase: usize,
        work: Box<RunningWork>,
    },
    /// The touchdown impact that starts `phase`.
    Impact { phase: usize, work: Box<ImpactWork> },
}

impl NodeWork {
    fn phase(&self) -> usize {
        match self {
            NodeWork::Running { phase, .. } | NodeWork::Impact { phase, .. } => *phase,
        }
    }
}

/// A running node's step, Q-function, cost derivatives, rollout dynamics and
/// gains.
#[derive(Debug)]
struct RunningWork {
    step: EulerStep,
    q: QExpansion,
    l: CostDerivatives,
    trial: ContactDynamics,
    k: DVector<f64>,
    gain: DMatrix<f64>,
    quu: DMatrix<f64>,
}

/// An impact node's step and rollout dynamics.
#[derive(Debug)]
struct ImpactWork {
    step: ImpactStep,
    trial: ContactDynamics,
    zeros: Vec<f64>,
}

/// States, controls (empty at impacts), contact forces / impulses.
#[derive(Clone, Debug)]
struct Trajectory {
    xs: Vec<DVector<f64>>,
    us: Vec<DVector<f64>>,
    ls: Vec<DVector<f64>>,
}

/// The backward sweep's value function, its step derivative `s = ∂V_x/∂α`
/// (see the module docs), the next node's, scratch, and the sweep's
/// results (expected-change coefficients, control gradient).
#[derive(Debug)]
struct Sweep {
    vx: DVector<f64>,
    vxx: DMatrix<f64>,
    vx_next: DVector<f64>,
    vxx_next: DMatrix<f64>,
    sx: DVector<f64>,
    sx_next: DVector<f64>,
    /// Multiple shooting: the closed-loop costate `W_x` (and the next
    /// node's), and `V'_xx f̄` (see `gaps.rs`).
    wx: DVector<f64>,
    wx_next: DVector<f64>,
    gap_v: DVector<f64>,
    fus: DVector<f64>,
    quk: DVector<f64>,
    tmp_xx: DMatrix<f64>,
    tmp_ux: DMatrix<f64>,
    tmp_xu: DMatrix<f64>,
    scratch: Vec<f64>,
    dv1: f64,
    dv2: f64,
    grad: f64,
}

/// A per-iteration callback.
type Callback = Box<dyn FnMut(&IterationStats) + Send>;

/// The hybrid DDP solver with its preallocated workspace: the problem, the
/// nominal and trial trajectories, per-node workspaces, the switching
/// constraints' augmented-Lagrangian state, and the iteration's progress.
pub struct DdpSolver<R> {
    problem: ShootingProblem<R>,
    /// Settings (may be changed between solves).
    pub options: DdpOptions,
    nodes: Vec<NodeWork>,
    nominal: Trajectory,
    trial: Trajectory,
    al: Constraints,
    sweep: Sweep,
    /// Joint torques of a rollout step, and its state deviation.
    tau: DVector<f64>,
    dx: DVector<f64>,
    /// The phase whose terminal cost is charged at each state.
    terminal_at: Vec<Option<usize>>,
    cost: f64,
    reg: f64,
    iteration: usize,
    outer: usize,
    history: Vec<IterationStats>,
    callback: Option<Callback>,
    /// The nominal is a given guess, not a rollout (first iteration only).
    first_infeasible: bool,
    /// Multiple shooting: the nominal's gaps and their largest entry.
    gaps: Vec<DVector<f64>>,
    max_gap: f64,
    /// The Tassa schedule's rate `Δ`.
    reg_rate: f64,
    /// The second-order mode of the next sweep ([`SecondOrderGate`]), and
    /// whether the last accepted step lets the gate open.
    sweep_mode: SecondOrder,
    trusted: bool,
    /// A solve that stops at convergence also stops when the model predicts
    /// less than `cost_tol` (`Step::Stationary`).
    stop_when_stationary: bool,
}

impl<R: ResidualDerivatives> std::fmt::Debug for DdpSolver<R> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DdpSolver")
            .field("nodes", &self.nodes.len())
            .field("options", &self.options)
            .field("cost", &self.cost)
            .finish_non_exhaustive()
    }
}

impl<R: ResidualDerivatives> DdpSolver<R> {
    /// A solver for `problem` starting from the control sequence `us` (one
    /// entry per running node, in node order). The initial trajectory is the
    /// rollout of `us` from `x0`.
    pub fn new(
        problem: ShootingProblem<R>,
        options: DdpOptions,
        us: &[DVector<f64>],
    ) -> Result<Self, ShootingProblemError> {
        let mut s = Self::allocate(problem, options);
        s.set_controls(us)?;
        s.initial_rollout()?;
        Ok(s)
    }

    /// A solver starting from a state and control guess that need not be
    /// dynamically consistent (e.g. a trajectory with noise, or `x0` at every
    /// node with quasi-static controls). Single shooting: the first
    /// iteration linearizes about `(xs, us)` and its forward sweep rolls out
    /// from `x0` with feedback toward `xs`, accepting the best finite step.
    /// Multiple shooting: `xs` are the node states, their gaps closed by the
    /// iterations. `xs` has one state per node plus one (the first is
    /// replaced by `x0`).
    pub fn with_guess(
        problem: ShootingProblem<R>,
        options: DdpOptions,
        xs: &[DVector<f64>],
        us: &[DVector<f64>],
    ) -> Result<Self, ShootingProblemError> {
        let mut s = Self::allocate(problem, options);
        s.set_controls(us)?;
        let n = s.nodes.len();
        if xs.len() != n + 1 {
            return Err(ShootingProblemError::WrongSize {
                what: "the state guess (one state per node plus one)".into(),
                expected: n + 1,
                got: xs.len(),
            });
        }
        for (k, x) in xs.iter().enumerate() {
            if x.len() != 2 * s.problem.nv {
                return Err(ShootingProblemError::WrongSize {
                    what: format!("state {k} of the guess"),
                    expected: 2 * s.problem.nv,
                    got: x.len(),
                });
            }
            check_finite(&format!("state {k} of the guess"), x.as_slice())?;
            s.nominal.xs[k].copy_from(x);
        }
        s.nominal.xs[0].copy_from(&s.problem.x0);
        // forces at the guess and derivatives about it
        s.differentiate_guess()?;
        s.cost = s.evaluate_nominal();
        s.first_infeasible = s.options.shooting == Shooting::Single;
        Ok(s)
    }

    fn allocate(problem: ShootingProblem<R>, options: DdpOptions) -> Self {
        let (nv, nu) = (problem.nv, problem.nu);
        let nx = 2 * nv;
        let (nodes, us, ls) = workspace::node_works(&problem);
        let n_states = problem.nodes.len() + 1;
        let mut terminal_at = vec![None; n_states];
        for (i, p) in problem.phases.iter().enumerate() {
            terminal_at[p.end_state] = Some(i);
        }
        let al = Constraints::new(&problem, options.al_penalty);
        let history = Vec::with_capacity(workspace::history_rows(&options));
        let nominal = Trajectory {
            xs: vec![DVector::zeros(nx); n_states],
            us,
            ls,
        };
        let gaps = vec![DVector::zeros(nx); n_states - 1];
        DdpSolver {
            reg: options.reg_init,
            options,
            nodes,
            trial: nominal.clone(),
            nominal,
            al,
            sweep: Sweep::new(nx, nu),
            tau: DVector::zeros(nv),
            dx: DVector::zeros(nx),
            terminal_at,
            cost: f64::INFINITY,
            iteration: 0,
            outer: 0,
            history,
            callback: None,
            first_infeasible: false,
            gaps,
            max_gap: 0.0,
            reg_rate: 1.0,
            sweep_mode: SecondOrder::None,
            trusted: false,
            stop_when_stationary: false,
            problem,
        }
    }

    fn set_controls(&mut self, us: &[DVector<f64>]) -> Result<(), ShootingProblemError> {
        let running: Vec<usize> = (0..self.nodes.len())
            .filter(|&k| matches!(self.nodes[k], NodeWork::Running { .. }))
            .collect();
        if us.len() != running.len() {
            return Err(ShootingProblemError::WrongSize {
                what: "the control guess (one control per running node)".into(),
                expected: running.len(),
                got: us.len(),
            });
        }
        for (j, (&k, u)) in running.iter().zip(us).enumerate() {
            if u.len() != self.problem.nu {
                return Err(ShootingProblemError::WrongSize {
                    what: format!("control {j} of the guess"),
                    expected: self.problem.nu,
                    got: u.len(),
                });
            }
            check_finite(&format!("control {j} of the guess"), u.as_slice())?;
            self.nominal.us[k].copy_from(u);
        }
        Ok(())
    }

    fn record(&mut self, stats: IterationStats) {
        self.history.push(stats);
        if let Some(cb) = self.callback.as_mut() {
            cb(&stats);
        }
    }

    /// Full solve: inner DDP solves with augmented-Lagrangian updates of the
    /// switching constraints in between (`al_updates` of them, or until the
    /// constraints are below `al_tol`).
    pub fn solve(&mut self) -> SolveReport {
        let start = Instant::now();
        let mut report = self.solve_inner(self.options.max_iterations);
        let mut iterations = report.iterations;
        for _ in 0..self.options.al_updates {
            if self.al.is_empty() || self.max_switching() < self.options.al_tol {
                break;
            }
            self.update_multipliers();
            self.outer += 1;
            report = self.solve_inner(self.options.max_iterations);
            iterations += report.iterations;
            if report.termination == Termination::RegularizationLimit {
                break;
            }
        }
        report.iterations = iterations;
        report.seconds = start.elapsed().as_secs_f64();
        report
    }

    /// Runs up to `max_iterations` DDP iterations with the current
    /// multipliers, stopping at convergence.
    pub fn solve_inner(&mut self, max_iterations: usize) -> SolveReport {
        self.run(max_iterations, true)
    }

    /// Runs exactly `iterations` iterations (continuing after convergence)
    /// and reports the first iteration at which the cost change fell below
    /// `cost_tol`.
    pub fn run_iterations(&mut self, iterations: usize) -> SolveReport {
        self.run(iterations, false)
    }

    fn run(&mut self, iterations: usize, stop_at_convergence: bool) -> SolveReport {
        let start = Instant::now();
        let mut converged_at = None;
        let mut termination = Termination::MaxIterations;
        let mut done = 0;
        for it in 0..iterations {
            done = it + 1;
            self.stop_when_stationary = stop_at_convergence;
            match self.iterate_inner() {
                Step::Accepted { change } => {
                    let feasible = self.max_gap <= self.options.gap_tol;
                    if converged_at.is_none() && change.abs() < self.options.cost_tol && feasible {
                        converged_at = Some(it + 1);
                        if stop_at_convergence {
                            break;
                        }
                    }
                }
                Step::Stationary => {
                    converged_at.get_or_insert(it + 1);
                    break;
                }
                Step::Failed => {
                    termination = Termination::RegularizationLimit;
                    break;
                }
            }
        }
        if termination == Termination::MaxIterations && converged_at.is_some() {
            termination = Termination::Converged;
        }
        let (violation, switching) = self.violations();
        SolveReport {
            termination,
            iterations: done,
            converged_at,
            cost: self.cost,
            violation,
            switching,
            seconds: start.elapsed().as_secs_f64(),
        }
    }

    /// One iteration: backward sweep (with regularization increases until
    /// it succeeds), forward sweep with line search, derivatives at the
    /// accepted trajectory. `Some(cost decrease)` if a step was accepted,
    /// `None` if the regularization limit was hit (trajectory unchanged).
    pub fn iterate(&mut self) -> Option<f64> {
        self.stop_when_stationary = false;
        match self.iterate_inner() {
            Step::Accepted { change } => Some(change),
            Step::Stationary | Step::Failed => None,
        }
    }

    /// One iteration (see the module docs): backward sweeps until one
    /// succeeds, the line search, and on success the accepted trajectory.
    fn iterate_inner(&mut self) -> Step {
        let start = Instant::now();
        self.iteration += 1;
        let (mut sweeps, mut rollouts) = (0, 0);
        self.open_gate();
        loop {
            if self.reg > self.options.reg_max {
                let stats = self.row(start, sweeps, rollouts);
                self.record(stats);
                // allow a later solve to start over
                self.reset_regularization();
                return Step::Failed;
            }
            sweeps += 1;
            if !self.backward() {
                if !self.fall_back() {
                    self.raise_regularization();
                }
                continue;
            }
            // the model predicts less than `cost_tol` on a feasible
            // trajectory: stationary, no line search among rounding errors
            let full = -(self.sweep.dv1 + self.sweep.dv2);
            let feasible = self.max_gap <= self.options.gap_tol;
            if self.stop_when_stationary && feasible && full.abs() < self.options.cost_tol {
                let stats = IterationStats {
                    dv_expected: full,
                    ..self.row(start, sweeps, rollouts)
                };
                self.record(stats);
                return Step::Stationary;
            }
            match self.line_search(&mut rollouts) {
                Some((alpha, c)) => {
                    let old = self.cost;
                    let expected = -(alpha * self.sweep.dv1 + alpha * alpha * self.sweep.dv2);
                    self.accept();
                    self.cost = c;
                    self.first_infeasible = false;
                    self.trust_step(alpha, expected, old - c);
                    let reg = self.reg;
                    self.lower_regularization();
                    let stats = IterationStats {
                        cost: c,
                        reg,
                        alpha,
                        dv_expected: expected,
                        dv: old - c,
                        ..self.row(start, sweeps, rollouts)
                    };
                    self.record(stats);
                    return Step::Accepted { change: old - c };
                }
                None => self.raise_regularization(),
            }
        }
    }
}

/// The outcome of one iteration.
enum Step {
    Accepted {
        change: f64,
    },
    /// The sweep's model predicts a change below `cost_tol` on a feasible
    /// trajectory (only when stopping at convergence): nothing to do.
    Stationary,
    Failed,
}
