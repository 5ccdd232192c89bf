//! Hybrid-systems DDP (Li & Wensing's HSDDP with the seed paper's
//! tensor-free second-order terms).
//!
//! One iteration:
//! 1. **Backward sweep** from the last state: the value function's
//!    `V_x, V_xx` start at the last phase's terminal cost; at every state that
//!    ends a phase the phase's terminal cost and its switching-constraint
//!    augmented-Lagrangian term are added; a running node forms the
//!    Q-function of the seed paper's eq. 8 ([`QExpansion`]) with the
//!    second-order dynamics terms of the chosen [`SecondOrder`] mode; an
//!    impact node forms `Q_x = P_xᵀ V'_x`, `Q_xx = P_xᵀ V'_xx P_x + Σ V'_x,i
//!    ∂²P_i` (the last term dropped in `SecondOrder::None`).
//!    **Regularization** (the authors' schedule): `reg·I` is added to `Q_xx`
//!    and `Q_uu` after the second-order terms; if `Q_uu + reg·I` is not
//!    positive definite anywhere, `reg ← reg·increase` and the sweep restarts.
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
//!    non-finite values) counts as a rejection. Accepted: `reg ← max(reg /
//!    decrease, reg_min)`; no step accepted: `reg ← reg · increase` and the
//!    backward sweep is redone.
//! 3. **Stop** when an accepted step changes the cost by less than
//!    `cost_tol`, at `max_iterations`, or when `reg` exceeds `reg_max` (the
//!    best trajectory so far, the current one, is kept: it is always finite).
//!
//! Switching constraints (a landing foot at ground height when its phase
//! ends) are handled by an augmented Lagrangian, `β g + ½ σ g²`: after each
//! inner DDP solve, `β ← β + σ g` and `σ ← growth · σ` (HSDDP: 5 outer
//! updates, growth 8). The constraint's curvature `∂²g/∂q²` is exact: it is
//! half the `v v` block of mRNEAc's Hessian with `π` selecting the foot's z
//! row (the drift `J̇ v = vᵀ ∂²p/∂q² v`).
//!
//! The three [`SecondOrder`] modes share everything but the dynamics'
//! second-order terms, so their timings compare like for like. After
//! [`DdpSolver::new`] an iteration does not allocate (the tensor baseline
//! allocates its tensors on first use only).

use crate::contact::ContactDynamics;
use crate::costs::CostDerivatives;
use crate::derivatives::{MrneacArgs, MrneacHess, ResidualDerivatives};
use crate::linalg::{
    cholesky_in_place, cholesky_solve_in_place, cholesky_solve_rows_in_place, gemm_nn_add,
    gemm_tn_add,
};
use crate::problem::{Clearance, NodeKind, Problem, ProblemError, check_finite};
use crate::qfunction::{QExpansion, SecondOrder, mat_mul, mat_tr_mul_add};
use crate::robot::Robot;
use crate::steps::{EulerStep, ImpactStep};
use nalgebra::{DMatrix, DVector};
use std::time::Instant;

/// The regularization a failure raises a zero regularization to.
const REG_FLOOR: f64 = 1e-8;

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
    /// Augmented-Lagrangian outer updates (of [`DdpSolver::solve`]).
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
    /// Wall time of the iteration (s).
    pub seconds: f64,
}

impl IterationStats {
    /// The table's header.
    pub fn header() -> String {
        format!(
            "{:>5} {:>3} {:>14} {:>10} {:>10} {:>10} {:>9} {:>8} {:>10} {:>10} {:>3} {:>3} {:>9}",
            "iter",
            "al",
            "cost",
            "viol",
            "switch",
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
            "{:>5} {:>3} {:>14.8e} {:>10.3e} {:>10.3e} {:>10.3e} {:>9.2e} {:>8.5} {:>10.3e} {:>10.3e} {:>3} {:>3} {:>9.2}",
            self.iteration,
            self.outer,
            self.cost,
            self.violation,
            self.switching,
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
    /// An accepted step changed the cost by less than `cost_tol`.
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
    /// `cost_tol` (None if never).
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

/// Per-node workspace.
#[derive(Debug)]
enum Work {
    Running(Box<RunningWork>),
    Impact(Box<ImpactWork>),
}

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

#[derive(Debug)]
struct ImpactWork {
    step: ImpactStep,
    trial: ContactDynamics,
    zeros: Vec<f64>,
}

/// Scratch for contact-point heights: positions, Jacobian and the second
/// derivative of one row.
#[derive(Debug)]
struct PointWork {
    pos: Vec<f64>,
    jac: DMatrix<f64>,
    hess: [DMatrix<f64>; 4],
    hess_ql: DMatrix<f64>,
    pi: Vec<f64>,
    zeros_n: Vec<f64>,
    zeros_r: Vec<f64>,
}

impl PointWork {
    fn new(nv: usize, rows: usize) -> Self {
        PointWork {
            pos: vec![0.0; rows],
            jac: DMatrix::zeros(rows, nv),
            hess: std::array::from_fn(|_| DMatrix::zeros(nv, nv)),
            hess_ql: DMatrix::zeros(nv, rows),
            pi: vec![0.0; rows],
            zeros_n: vec![0.0; nv],
            zeros_r: vec![0.0; rows],
        }
    }

    /// `∂²p_r/∂q²` at `q` into `self.hess[2]`: half the `v v` block of
    /// mRNEAc's Hessian at `π = e_r` (the drift `J̇ v = vᵀ ∂²p/∂q² v`).
    fn row_hessian<R: ResidualDerivatives + ?Sized>(&mut self, robot: &mut R, q: &[f64], r: usize) {
        self.pi.iter_mut().for_each(|v| *v = 0.0);
        self.pi[r] = 1.0;
        let [hqq, hqv, hvv, hqa] = &mut self.hess;
        robot.mrneac_hess(
            MrneacArgs {
                q,
                v: &self.zeros_n,
                a: &self.zeros_n,
                lambda: &self.zeros_r,
                mu: &self.zeros_n,
                pi: &self.pi,
            },
            MrneacHess {
                qq: hqq.as_view_mut(),
                qv: hqv.as_view_mut(),
                vv: hvv.as_view_mut(),
                qa: hqa.as_view_mut(),
                qlambda: self.hess_ql.as_view_mut(),
            },
        );
        *hvv *= 0.5;
    }

    /// Adds a term `φ(p_r(q))` of a contact row's position to a gradient
    /// and Hessian over `x = [q; v]` (the `q` block): `φ' J_r` and `φ'' J_rᵀ
    /// J_r + φ' ∂²p_r/∂q²`, with `(φ', φ'')` = `d` and `self.jac` holding the
    /// Jacobian at `q`.
    fn add_height_term<R: ResidualDerivatives + ?Sized>(
        &mut self,
        robot: &mut R,
        q: &[f64],
        r: usize,
        (d1, d2): (f64, f64),
        gx: &mut DVector<f64>,
        gxx: &mut DMatrix<f64>,
    ) {
        self.row_hessian(robot, q, r);
        let hzz = &self.hess[2];
        for a in 0..q.len() {
            gx[a] += d1 * self.jac[(r, a)];
            for b in 0..q.len() {
                gxx[(a, b)] += d2 * self.jac[(r, a)] * self.jac[(r, b)] + d1 * hzz[(a, b)];
            }
        }
    }
}

/// Scratch for one switching constraint.
#[derive(Debug)]
struct SwitchWork {
    phase: usize,
    mode: usize,
    rows: Vec<usize>,
    beta: Vec<f64>,
    point: PointWork,
}

/// `½ w min(0, z - m)²` summed over the swing rows at `q`.
fn clearance_value<R: Robot + ?Sized>(
    robot: &mut R,
    c: Clearance,
    ground: f64,
    rows: &[usize],
    q: &[f64],
    pos: &mut [f64],
) -> f64 {
    if rows.is_empty() {
        return 0.0;
    }
    robot.contact_positions(q, pos);
    rows.iter()
        .map(|&r| {
            let d = (pos[r] - ground - c.margin).min(0.0);
            0.5 * c.weight * d * d
        })
        .sum()
}

/// A per-iteration callback.
type Callback = Box<dyn FnMut(&IterationStats) + Send>;

/// The hybrid DDP solver with its preallocated workspace.
pub struct DdpSolver<R> {
    problem: Problem<R>,
    /// Settings (may be changed between solves).
    pub options: DdpOptions,
    work: Vec<Work>,
    switches: Vec<SwitchWork>,
    clearance: PointWork,
    sigma: f64,
    /// States, controls (empty at impacts), contact forces / impulses.
    xs: Vec<DVector<f64>>,
    us: Vec<DVector<f64>>,
    ls: Vec<DVector<f64>>,
    xt: Vec<DVector<f64>>,
    ut: Vec<DVector<f64>>,
    lt: Vec<DVector<f64>>,
    tau: DVector<f64>,
    vx: DVector<f64>,
    vxx: DMatrix<f64>,
    vx_next: DVector<f64>,
    vxx_next: DMatrix<f64>,
    /// `∂V_x/∂α` of the step (see the module docs), and the next node's.
    sx: DVector<f64>,
    sx_next: DVector<f64>,
    fus: DVector<f64>,
    quk: DVector<f64>,
    tmp_xx: DMatrix<f64>,
    tmp_ux: DMatrix<f64>,
    tmp_xu: DMatrix<f64>,
    scratch: Vec<f64>,
    dx: DVector<f64>,
    terminal_at: Vec<Option<usize>>,
    cost: f64,
    reg: f64,
    dv1: f64,
    dv2: f64,
    grad: f64,
    iteration: usize,
    outer: usize,
    history: Vec<IterationStats>,
    callback: Option<Callback>,
    /// The nominal is a given guess, not a rollout (first iteration only).
    first_infeasible: bool,
}

impl<R: ResidualDerivatives> std::fmt::Debug for DdpSolver<R> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DdpSolver")
            .field("nodes", &self.problem.nodes.len())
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
        problem: Problem<R>,
        options: DdpOptions,
        us: &[DVector<f64>],
    ) -> Result<Self, ProblemError> {
        let mut s = Self::allocate(problem, options);
        s.set_controls(us)?;
        s.initial_rollout()?;
        Ok(s)
    }

    /// A solver starting from a state and control guess that need not be
    /// dynamically consistent (e.g. a trajectory with noise): the first
    /// iteration linearizes about `(xs, us)` and its forward sweep rolls out
    /// from `x0` with feedback toward `xs`, accepting the best finite step.
    /// `xs` has one state per node plus one.
    pub fn with_guess(
        problem: Problem<R>,
        options: DdpOptions,
        xs: &[DVector<f64>],
        us: &[DVector<f64>],
    ) -> Result<Self, ProblemError> {
        let mut s = Self::allocate(problem, options);
        s.set_controls(us)?;
        let n = s.problem.nodes.len();
        if xs.len() != n + 1 {
            return Err(ProblemError::WrongSize {
                what: "the state guess (one state per node plus one)".into(),
                expected: n + 1,
                got: xs.len(),
            });
        }
        for (k, x) in xs.iter().enumerate() {
            if x.len() != 2 * s.problem.nv {
                return Err(ProblemError::WrongSize {
                    what: format!("state {k} of the guess"),
                    expected: 2 * s.problem.nv,
                    got: x.len(),
                });
            }
            check_finite(&format!("state {k} of the guess"), x.as_slice())?;
            s.xs[k].copy_from(x);
        }
        s.xs[0].copy_from(&s.problem.x0);
        // forces at the guess and derivatives about it
        s.differentiate_guess()?;
        s.cost = s.evaluate_nominal();
        s.first_infeasible = true;
        Ok(s)
    }

    fn allocate(problem: Problem<R>, options: DdpOptions) -> Self {
        let (nv, nu) = (problem.nv, problem.nu);
        let nx = 2 * nv;
        let actuated: Vec<usize> = problem.modes[0].actuated().to_vec();
        let mut work = Vec::with_capacity(problem.nodes.len());
        let mut us = Vec::new();
        let mut ls = Vec::new();
        for node in &problem.nodes {
            match *node {
                NodeKind::Running { phase } => {
                    let r = problem.phase_rows(phase);
                    let h = problem.phases[phase].h;
                    work.push(Work::Running(Box::new(RunningWork {
                        step: EulerStep::new(nv, r, &actuated, h),
                        q: QExpansion::new(nx, nu, r),
                        l: CostDerivatives::new(nx, nu, r),
                        trial: ContactDynamics::new(nv, r),
                        k: DVector::zeros(nu),
                        gain: DMatrix::zeros(nu, nx),
                        quu: DMatrix::zeros(nu, nu),
                    })));
                    us.push(DVector::zeros(nu));
                    ls.push(DVector::zeros(r));
                }
                NodeKind::Impact { phase } => {
                    let r = problem.phase_rows(phase);
                    work.push(Work::Impact(Box::new(ImpactWork {
                        step: ImpactStep::new(nv, r),
                        trial: ContactDynamics::new(nv, r),
                        zeros: vec![0.0; r],
                    })));
                    us.push(DVector::zeros(0));
                    ls.push(DVector::zeros(r));
                }
            }
        }
        let n_states = problem.nodes.len() + 1;
        let mut terminal_at = vec![None; n_states];
        for (i, p) in problem.phases.iter().enumerate() {
            terminal_at[p.end_state] = Some(i);
        }
        let mut switches = Vec::new();
        for (i, p) in problem.phases.iter().enumerate() {
            if let Some((mode, rows)) = &p.switching {
                let r = problem.mode_axes[*mode].iter().map(|a| a.count()).sum();
                switches.push(SwitchWork {
                    phase: i,
                    mode: *mode,
                    rows: rows.clone(),
                    beta: vec![0.0; rows.len()],
                    point: PointWork::new(nv, r),
                });
            }
        }
        let full_rows = problem.modes[0].inner().contact_rows();
        let clearance = PointWork::new(nv, full_rows);
        let history = Vec::with_capacity(options.max_iterations * (options.al_updates + 1) + 1);
        DdpSolver {
            sigma: options.al_penalty,
            reg: options.reg_init,
            options,
            work,
            switches,
            clearance,
            xs: vec![DVector::zeros(nx); n_states],
            xt: vec![DVector::zeros(nx); n_states],
            ut: us.clone(),
            lt: ls.clone(),
            us,
            ls,
            tau: DVector::zeros(nv),
            vx: DVector::zeros(nx),
            vxx: DMatrix::zeros(nx, nx),
            vx_next: DVector::zeros(nx),
            vxx_next: DMatrix::zeros(nx, nx),
            sx: DVector::zeros(nx),
            sx_next: DVector::zeros(nx),
            fus: DVector::zeros(nu),
            quk: DVector::zeros(nu),
            tmp_xx: DMatrix::zeros(nx, nx),
            tmp_ux: DMatrix::zeros(nu, nx),
            tmp_xu: DMatrix::zeros(nx, nu),
            scratch: vec![0.0; nx * nx],
            dx: DVector::zeros(nx),
            terminal_at,
            cost: f64::INFINITY,
            dv1: 0.0,
            dv2: 0.0,
            grad: 0.0,
            iteration: 0,
            outer: 0,
            history,
            callback: None,
            first_infeasible: false,
            problem,
        }
    }

    fn set_controls(&mut self, us: &[DVector<f64>]) -> Result<(), ProblemError> {
        let running: Vec<usize> = (0..self.problem.nodes.len())
            .filter(|&k| matches!(self.problem.nodes[k], NodeKind::Running { .. }))
            .collect();
        if us.len() != running.len() {
            return Err(ProblemError::WrongSize {
                what: "the control guess (one control per running node)".into(),
                expected: running.len(),
                got: us.len(),
            });
        }
        for (j, (&k, u)) in running.iter().zip(us).enumerate() {
            if u.len() != self.problem.nu {
                return Err(ProblemError::WrongSize {
                    what: format!("control {j} of the guess"),
                    expected: self.problem.nu,
                    got: u.len(),
                });
            }
            check_finite(&format!("control {j} of the guess"), u.as_slice())?;
            self.us[k].copy_from(u);
        }
        Ok(())
    }

    /// Sets a callback called after every iteration (the library is quiet
    /// otherwise).
    pub fn set_callback(&mut self, f: impl FnMut(&IterationStats) + Send + 'static) {
        self.callback = Some(Box::new(f));
    }

    /// The problem.
    pub fn problem(&self) -> &Problem<R> {
        &self.problem
    }

    /// The problem, mutably (e.g. to evaluate its robots).
    pub fn problem_mut(&mut self) -> &mut Problem<R> {
        &mut self.problem
    }

    /// Current states (`nodes + 1`).
    pub fn states(&self) -> &[DVector<f64>] {
        &self.xs
    }

    /// Current controls, one per node (empty at impact nodes).
    pub fn controls(&self) -> &[DVector<f64>] {
        &self.us
    }

    /// Controls of the running nodes only, in order (the shape
    /// [`DdpSolver::new`] takes).
    pub fn running_controls(&self) -> Vec<DVector<f64>> {
        self.problem
            .nodes
            .iter()
            .zip(&self.us)
            .filter(|(n, _)| matches!(n, NodeKind::Running { .. }))
            .map(|(_, u)| u.clone())
            .collect()
    }

    /// Contact forces at running nodes, impulses at impact nodes.
    pub fn forces(&self) -> &[DVector<f64>] {
        &self.ls
    }

    /// The feedforward `k` and feedback `K` of node `k` from the last
    /// backward sweep (None at impact nodes): `u = ū + k + K (x - x̄)`.
    pub fn gains(&self, k: usize) -> Option<(&DVector<f64>, &DMatrix<f64>)> {
        match &self.work[k] {
            Work::Running(w) => Some((&w.k, &w.gain)),
            Work::Impact(_) => None,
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

    /// The augmented-Lagrangian state: penalty `σ` and multipliers `β` per
    /// switching constraint.
    pub fn multipliers(&self) -> (f64, Vec<Vec<f64>>) {
        (
            self.sigma,
            self.switches.iter().map(|s| s.beta.clone()).collect(),
        )
    }

    /// Sets the augmented-Lagrangian state (e.g. a converged nominal's) and
    /// re-evaluates the cost.
    pub fn set_multipliers(&mut self, sigma: f64, beta: &[Vec<f64>]) {
        self.sigma = sigma;
        for (s, b) in self.switches.iter_mut().zip(beta) {
            s.beta.copy_from_slice(b);
        }
        self.cost = self.evaluate_nominal();
    }

    /// Switching-constraint values `g` (m) at the current trajectory, per
    /// constraint and landing foot.
    pub fn switching_values(&mut self) -> Vec<Vec<f64>> {
        let mut out = Vec::new();
        for i in 0..self.switches.len() {
            let st = self.problem.phases[self.switches[i].phase].end_state;
            let (q, _) = self.xs[st].as_slice().split_at(self.problem.nv);
            let s = &mut self.switches[i];
            self.problem.modes[s.mode].contact_positions(q, &mut s.point.pos);
            out.push(
                s.rows
                    .iter()
                    .map(|&r| s.point.pos[r] - self.problem.ground)
                    .collect(),
            );
        }
        out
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
            if self.switches.is_empty() || self.max_switching() < self.options.al_tol {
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

    /// One augmented-Lagrangian update: `β ← β + σ g`, `σ ← growth σ`.
    pub fn update_multipliers(&mut self) {
        let g = self.switching_values();
        for (s, g) in self.switches.iter_mut().zip(&g) {
            for (b, gi) in s.beta.iter_mut().zip(g) {
                *b += self.sigma * gi;
            }
        }
        self.sigma = (self.sigma * self.options.al_growth).min(self.options.al_max_penalty);
        self.cost = self.evaluate_nominal();
    }

    fn max_switching(&mut self) -> f64 {
        self.switching_values()
            .iter()
            .flatten()
            .fold(0.0, |a: f64, b| a.max(b.abs()))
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
            match self.iterate_inner() {
                Step::Accepted { change } => {
                    if converged_at.is_none() && change.abs() < self.options.cost_tol {
                        converged_at = Some(it + 1);
                        if stop_at_convergence {
                            break;
                        }
                    }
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
        match self.iterate_inner() {
            Step::Accepted { change } => Some(change),
            Step::Failed => None,
        }
    }

    /// The expected-reduction model of a backward sweep at the current
    /// trajectory and regularization: `(Σ kᵀQ_u, ½ Σ kᵀQ_uu k)`, so a step
    /// `α` is expected to change the cost by `α dv1 + α² dv2` (exact to
    /// second order in α for full second-order DDP). None if `Q_uu + reg I`
    /// is not positive definite. Updates the gains.
    pub fn expected_reduction(&mut self) -> Option<(f64, f64)> {
        self.backward().then_some((self.dv1, self.dv2))
    }

    /// Solves the dynamics and computes the first derivatives of every node
    /// at the current trajectory (what an accepted step does; exposed for
    /// benchmarks: Crocoddyl's `calc` + `calcDiff`).
    pub fn linearize(&mut self) -> Result<(), ProblemError> {
        self.differentiate_guess()
    }

    /// The cost of the rollout with step `α` and the current gains, without
    /// accepting it (None if the rollout fails).
    pub fn trial_cost(&mut self, alpha: f64) -> Option<f64> {
        self.rollout(alpha)
    }

    fn iterate_inner(&mut self) -> Step {
        let start = Instant::now();
        self.iteration += 1;
        let (mut sweeps, mut rollouts) = (0, 0);
        loop {
            if self.reg > self.options.reg_max {
                let (violation, switching) = self.violations();
                let stats = IterationStats {
                    iteration: self.iteration,
                    outer: self.outer,
                    cost: self.cost,
                    violation,
                    switching,
                    grad: self.grad,
                    reg: self.reg,
                    alpha: 0.0,
                    dv_expected: 0.0,
                    dv: 0.0,
                    sweeps,
                    rollouts,
                    seconds: start.elapsed().as_secs_f64(),
                };
                self.record(stats);
                // allow a later solve to start over
                self.reg = self.options.reg_init;
                return Step::Failed;
            }
            sweeps += 1;
            if !self.backward() {
                self.reg = (self.reg * self.options.reg_increase).max(REG_FLOOR);
                continue;
            }
            // line search
            let mut alpha = 1.0;
            let infeasible = self.first_infeasible;
            let mut best: Option<(f64, f64)> = None;
            while alpha >= self.options.alpha_min {
                rollouts += 1;
                if let Some(c) = self.rollout(alpha) {
                    if infeasible {
                        if best.is_none_or(|(_, b)| c < b) {
                            best = Some((alpha, c));
                        }
                    } else {
                        let expected = alpha * self.dv1 + alpha * alpha * self.dv2;
                        let ok = if expected < 0.0 {
                            c - self.cost <= self.options.armijo * expected
                        } else {
                            c < self.cost
                        };
                        if ok {
                            best = Some((alpha, c));
                            break;
                        }
                    }
                }
                alpha *= 0.5;
            }
            if infeasible {
                if let Some((a, _)) = best {
                    // redo the best rollout so the trial buffers hold it
                    let _ = self.rollout(a);
                }
            }
            match best {
                Some((alpha, c)) => {
                    let old = self.cost;
                    let expected = -(alpha * self.dv1 + alpha * alpha * self.dv2);
                    self.accept();
                    self.cost = c;
                    self.first_infeasible = false;
                    let reg = self.reg;
                    self.reg = (self.reg / self.options.reg_decrease).max(self.options.reg_min);
                    let (violation, switching) = self.violations();
                    let stats = IterationStats {
                        iteration: self.iteration,
                        outer: self.outer,
                        cost: c,
                        violation,
                        switching,
                        grad: self.grad,
                        reg,
                        alpha,
                        dv_expected: expected,
                        dv: old - c,
                        sweeps,
                        rollouts,
                        seconds: start.elapsed().as_secs_f64(),
                    };
                    self.record(stats);
                    return Step::Accepted { change: old - c };
                }
                None => {
                    self.reg = (self.reg * self.options.reg_increase).max(REG_FLOOR);
                }
            }
        }
    }

    /// Largest inequality and switching violations at the current trajectory
    /// (inequalities include a swing foot's depth below the ground when the
    /// problem has a ground clearance).
    pub fn violations(&mut self) -> (f64, f64) {
        let mut v: f64 = 0.0;
        let nv = self.problem.nv;
        let ground = self.problem.ground;
        for (k, node) in self.problem.nodes.iter().enumerate() {
            if let NodeKind::Running { phase } = *node {
                let p = &self.problem.phases[phase];
                v = v.max(p.cost.violation(
                    self.xs[k].as_slice(),
                    self.us[k].as_slice(),
                    self.ls[k].as_slice(),
                ));
                if self.problem.clearance.is_some() && !p.swing.is_empty() {
                    let robot = self.problem.modes[p.mode].inner_mut();
                    robot.contact_positions(&self.xs[k].as_slice()[..nv], &mut self.clearance.pos);
                    for &r in &p.swing {
                        v = v.max(ground - self.clearance.pos[r]);
                    }
                }
            }
        }
        let mut s: f64 = 0.0;
        for sw in &mut self.switches {
            let st = self.problem.phases[sw.phase].end_state;
            let q = &self.xs[st].as_slice()[..nv];
            self.problem.modes[sw.mode].contact_positions(q, &mut sw.point.pos);
            for &r in &sw.rows {
                s = s.max((sw.point.pos[r] - self.problem.ground).abs());
            }
        }
        (v, s)
    }

    /// Adds the terminal cost of phase `p` and its switching term at state
    /// `x` into (`vx`, `vxx`).
    fn add_terminal(&mut self, p: usize, state: usize) {
        let x = self.xs[state].as_slice();
        if let Some(t) = &self.problem.phases[p].terminal {
            t.add_derivatives(x, &mut self.vx, &mut self.vxx);
        }
        let nv = self.problem.nv;
        let (q, _) = x.split_at(nv);
        for sw in self.switches.iter_mut().filter(|s| s.phase == p) {
            let robot = &mut self.problem.modes[sw.mode];
            let pt = &mut sw.point;
            robot.contact_positions(q, &mut pt.pos);
            robot.contact_jacobian(q, pt.jac.as_view_mut());
            for (j, &r) in sw.rows.iter().enumerate() {
                let g = pt.pos[r] - self.problem.ground;
                let w = sw.beta[j] + self.sigma * g;
                pt.add_height_term(robot, q, r, (w, self.sigma), &mut self.vx, &mut self.vxx);
            }
        }
    }

    /// Terminal value of phase `p` at state `x` (cost + switching AL term).
    fn terminal_value(&mut self, p: usize, x_is_trial: bool, state: usize) -> f64 {
        let x = if x_is_trial {
            self.xt[state].as_slice()
        } else {
            self.xs[state].as_slice()
        };
        let mut c = match &self.problem.phases[p].terminal {
            Some(t) => t.value(x),
            None => 0.0,
        };
        let q = &x[..self.problem.nv];
        for sw in self.switches.iter_mut().filter(|s| s.phase == p) {
            self.problem.modes[sw.mode].contact_positions(q, &mut sw.point.pos);
            for (j, &r) in sw.rows.iter().enumerate() {
                let g = sw.point.pos[r] - self.problem.ground;
                c += sw.beta[j] * g + 0.5 * self.sigma * g * g;
            }
        }
        c
    }

    /// The backward sweep at the current regularization; false if some
    /// `Q_uu + reg I` is not positive definite (or a value is not finite).
    fn backward(&mut self) -> bool {
        let n_nodes = self.problem.nodes.len();
        let nx = 2 * self.problem.nv;
        let nu = self.problem.nu;
        let mode = self.options.mode;
        let reg = self.reg;
        let reg_state = self.options.regularize_state;
        self.vx.fill(0.0);
        self.vxx.fill(0.0);
        self.sx.fill(0.0);
        if let Some(p) = self.terminal_at[n_nodes] {
            self.add_terminal(p, n_nodes);
        }
        self.dv1 = 0.0;
        self.dv2 = 0.0;
        self.grad = 0.0;
        for k in (0..n_nodes).rev() {
            std::mem::swap(&mut self.vx, &mut self.vx_next);
            std::mem::swap(&mut self.vxx, &mut self.vxx_next);
            std::mem::swap(&mut self.sx, &mut self.sx_next);
            match (&mut self.work[k], self.problem.nodes[k]) {
                (Work::Running(w), NodeKind::Running { phase }) => {
                    let p = &self.problem.phases[phase];
                    let robot = &mut self.problem.modes[p.mode];
                    let clearance = self.problem.clearance;
                    // cost derivatives, integrated
                    w.l.clear();
                    p.cost.add_derivatives(
                        self.xs[k].as_slice(),
                        self.us[k].as_slice(),
                        self.ls[k].as_slice(),
                        &mut w.l,
                    );
                    if let Some(c) = clearance {
                        add_clearance(
                            robot.inner_mut(),
                            &mut self.clearance,
                            c,
                            self.problem.ground,
                            &p.swing,
                            self.xs[k].as_slice(),
                            &mut w.l,
                        );
                    }
                    w.l.scale(p.h);
                    if w.q
                        .expand(
                            robot,
                            &mut w.step,
                            &w.l,
                            &self.vx_next,
                            &self.vxx_next,
                            mode,
                        )
                        .is_err()
                    {
                        return false;
                    }
                    let q = &mut w.q;
                    if reg_state {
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
                            self.tmp_xu[(j, i)] = -q.qux[(i, j)];
                        }
                    }
                    cholesky_solve_rows_in_place(&w.quu, &mut self.tmp_xu);
                    w.gain.tr_copy_from(&self.tmp_xu);
                    // unregularized Quu in the value update and dV;
                    // fus = f_uᵀ s', quk = Quu k
                    self.fus.gemv_tr(1.0, &w.step.fu, &self.sx_next, 0.0);
                    let mut kq = 0.0;
                    let mut kqk = 0.0;
                    let mut kfs = 0.0;
                    for i in 0..nu {
                        kq += w.k[i] * q.qu[i];
                        kfs += w.k[i] * self.fus[i];
                        self.grad = self.grad.max(q.qu[i].abs());
                        let mut quk = 0.0;
                        for j in 0..nu {
                            quk += q.quu[(i, j)] * w.k[j];
                        }
                        self.quk[i] = quk;
                        kqk += w.k[i] * quk;
                    }
                    self.dv1 += kq;
                    self.dv2 += 0.5 * kqk + kfs;
                    // V_x = Qx + Kᵀ Qu
                    // s = f_xᵀ s' + Kᵀ (f_uᵀ s' + Quu k) + Quxᵀ k
                    self.sx.gemv_tr(1.0, &w.step.fx, &self.sx_next, 0.0);
                    for j in 0..nx {
                        let mut v = q.qx[j];
                        let mut sj = self.sx[j];
                        for i in 0..nu {
                            v += w.gain[(i, j)] * q.qu[i];
                            sj += w.gain[(i, j)] * (self.fus[i] + self.quk[i])
                                + q.qux[(i, j)] * w.k[i];
                        }
                        self.vx[j] = v;
                        self.sx[j] = sj;
                    }
                    // V_xx = Qxx + Kᵀ Quu K + Kᵀ Qux + Quxᵀ K = Qxx + P + Pᵀ
                    // with P = Kᵀ G, G = ½ Quu K + Qux
                    self.tmp_ux.copy_from(&q.qux);
                    gemm_nn_add(
                        (nu, nx, nu),
                        0.5,
                        (q.quu.as_slice(), nu),
                        (w.gain.as_slice(), nu),
                        (self.tmp_ux.as_mut_slice(), nu),
                    );
                    self.tmp_xx.fill(0.0);
                    gemm_tn_add(
                        (nx, nx, nu),
                        1.0,
                        (w.gain.as_slice(), nu),
                        (self.tmp_ux.as_slice(), nu),
                        (self.tmp_xx.as_mut_slice(), nx),
                        &mut self.scratch,
                    );
                    // symmetrized: ½ (Qxx + Qxxᵀ) + P + Pᵀ
                    let (v, qx, pm) = (
                        self.vxx.as_mut_slice(),
                        q.qxx.as_slice(),
                        self.tmp_xx.as_slice(),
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
                (Work::Impact(w), NodeKind::Impact { phase }) => {
                    let p = &self.problem.phases[phase];
                    let robot = &mut self.problem.modes[p.mode];
                    let step = &mut w.step;
                    // V = P_xᵀ V'_x ; V_xx = P_xᵀ V'_xx P_x + second order
                    self.vx.gemv_tr(1.0, &step.fx, &self.vx_next, 0.0);
                    self.sx.gemv_tr(1.0, &step.fx, &self.sx_next, 0.0);
                    mat_mul(&self.vxx_next, &step.fx, &mut self.tmp_xx);
                    self.vxx.fill(0.0);
                    mat_tr_mul_add(&step.fx, &self.tmp_xx, &mut self.vxx, &mut self.scratch);
                    let ok = match mode {
                        SecondOrder::None => Ok(()),
                        SecondOrder::Mrneac => {
                            step.second_order(robot, self.vx_next.as_slice(), &w.zeros)
                        }
                        SecondOrder::Tensor => {
                            step.second_order_tensor(robot, self.vx_next.as_slice(), &w.zeros)
                        }
                    };
                    if ok.is_err() {
                        return false;
                    }
                    if mode != SecondOrder::None {
                        self.vxx += &step.xx;
                    }
                    if reg_state {
                        for i in 0..nx {
                            self.vxx[(i, i)] += reg;
                        }
                    }
                    symmetrize(&mut self.vxx);
                }
                _ => unreachable!("node and workspace kinds match"),
            }
            if let Some(p) = self.terminal_at[k] {
                if k > 0 {
                    self.add_terminal(p, k);
                }
            }
            if !self.vx.iter().all(|v| v.is_finite()) {
                return false;
            }
        }
        true
    }

    /// Rolls out `u = ū + α k + K (x̂ - x̄)` into the trial buffers; the
    /// total cost, or None if the dynamics failed or a value is not finite.
    fn rollout(&mut self, alpha: f64) -> Option<f64> {
        let nv = self.problem.nv;
        let nx = 2 * nv;
        self.xt[0].copy_from(&self.problem.x0);
        let mut cost = 0.0;
        let n_nodes = self.problem.nodes.len();
        for k in 0..n_nodes {
            match (&mut self.work[k], self.problem.nodes[k]) {
                (Work::Running(w), NodeKind::Running { phase }) => {
                    let p = &self.problem.phases[phase];
                    let robot = &mut self.problem.modes[p.mode];
                    for i in 0..nx {
                        self.dx[i] = self.xt[k][i] - self.xs[k][i];
                    }
                    let u = &mut self.ut[k];
                    for i in 0..u.len() {
                        let mut s = self.us[k][i] + alpha * w.k[i];
                        for j in 0..nx {
                            s += w.gain[(i, j)] * self.dx[j];
                        }
                        u[i] = s;
                    }
                    self.tau.fill(0.0);
                    for (i, &a) in robot.actuated().iter().enumerate() {
                        self.tau[a] = u[i];
                    }
                    let (q, v) = self.xt[k].as_slice().split_at(nv);
                    if w.trial.forward(robot, q, v, self.tau.as_slice()).is_err() {
                        return None;
                    }
                    let (lo, hi) = self.xt.split_at_mut(k + 1);
                    let (x, xn) = (&lo[k], &mut hi[0]);
                    for i in 0..nv {
                        xn[i] = x[i] + p.h * x[nv + i];
                        xn[nv + i] = x[nv + i] + p.h * w.trial.qdd[i];
                    }
                    self.lt[k].copy_from(&w.trial.lambda);
                    cost += p.h
                        * p.cost
                            .value(x.as_slice(), u.as_slice(), self.lt[k].as_slice());
                    if let Some(c) = self.problem.clearance {
                        cost += p.h
                            * clearance_value(
                                self.problem.modes[p.mode].inner_mut(),
                                c,
                                self.problem.ground,
                                &p.swing,
                                &x.as_slice()[..nv],
                                &mut self.clearance.pos,
                            );
                    }
                }
                (Work::Impact(w), NodeKind::Impact { phase }) => {
                    let p = &self.problem.phases[phase];
                    let robot = &mut self.problem.modes[p.mode];
                    let (q, v) = self.xt[k].as_slice().split_at(nv);
                    if w.trial.impact(robot, q, v).is_err() {
                        return None;
                    }
                    let (lo, hi) = self.xt.split_at_mut(k + 1);
                    let (x, xn) = (&lo[k], &mut hi[0]);
                    for i in 0..nv {
                        xn[i] = x[i];
                        xn[nv + i] = w.trial.v_plus[i];
                    }
                    self.lt[k].copy_from(&w.trial.impulse);
                }
                _ => unreachable!("node and workspace kinds match"),
            }
            if let Some(p) = self.terminal_at[k + 1] {
                cost += self.terminal_value(p, true, k + 1);
            }
            if !self.xt[k + 1].iter().all(|v| v.is_finite()) {
                return None;
            }
        }
        cost.is_finite().then_some(cost)
    }

    /// Makes the trial trajectory the nominal and computes its derivatives
    /// (the rollout's solved dynamics are swapped in, not recomputed).
    fn accept(&mut self) {
        std::mem::swap(&mut self.xs, &mut self.xt);
        std::mem::swap(&mut self.us, &mut self.ut);
        std::mem::swap(&mut self.ls, &mut self.lt);
        let nodes = &self.problem.nodes;
        for (k, node) in nodes.iter().enumerate() {
            match (&mut self.work[k], *node) {
                (Work::Running(w), NodeKind::Running { phase }) => {
                    let robot = &mut self.problem.modes[self.problem.phases[phase].mode];
                    std::mem::swap(&mut w.step.partials.dynamics, &mut w.trial);
                    w.step
                        .step_solved(robot, self.xs[k].as_slice(), self.us[k].as_slice());
                }
                (Work::Impact(w), NodeKind::Impact { phase }) => {
                    let robot = &mut self.problem.modes[self.problem.phases[phase].mode];
                    std::mem::swap(&mut w.step.partials.dynamics, &mut w.trial);
                    w.step.step_solved(robot, self.xs[k].as_slice());
                }
                _ => unreachable!("node and workspace kinds match"),
            }
        }
    }

    /// The rollout of the initial controls (α = 0 with zero gains).
    fn initial_rollout(&mut self) -> Result<(), ProblemError> {
        // zero gains: u = ū
        for w in &mut self.work {
            if let Work::Running(w) = w {
                w.k.fill(0.0);
                w.gain.fill(0.0);
            }
        }
        match self.rollout(0.0) {
            Some(c) => {
                self.accept();
                self.cost = c;
                Ok(())
            }
            None => Err(self.diagnose_rollout()),
        }
    }

    /// Finds the first node where the initial rollout fails and says why.
    fn diagnose_rollout(&mut self) -> ProblemError {
        let nv = self.problem.nv;
        for k in 0..self.problem.nodes.len() {
            let node = self.problem.nodes[k];
            let phase = node.phase();
            let name = self.problem.phases[phase].name.clone();
            let robot = &mut self.problem.modes[self.problem.phases[phase].mode];
            let (q, v) = self.xt[k].as_slice().split_at(nv);
            let res = match (&mut self.work[k], node) {
                (Work::Running(w), _) => {
                    self.tau.fill(0.0);
                    for (i, &a) in robot.actuated().iter().enumerate() {
                        self.tau[a] = self.us[k][i];
                    }
                    w.trial.forward(robot, q, v, self.tau.as_slice())
                }
                (Work::Impact(w), _) => w.trial.impact(robot, q, v),
            };
            if let Err(source) = res {
                return ProblemError::Dynamics {
                    node: k,
                    phase: name,
                    source,
                };
            }
            if !self.xt[k + 1].iter().all(|v| v.is_finite()) {
                return ProblemError::NotFinite {
                    what: format!(
                        "the rollout of the initial controls (state {} in phase '{name}': the motion diverged)",
                        k + 1
                    ),
                    index: self.xt[k + 1]
                        .iter()
                        .position(|v| !v.is_finite())
                        .unwrap_or(0),
                    value: f64::NAN,
                };
            }
        }
        ProblemError::NotFinite {
            what: "the cost of the initial rollout".into(),
            index: 0,
            value: f64::NAN,
        }
    }

    /// Derivatives (and forces) at a given, possibly inconsistent, guess.
    fn differentiate_guess(&mut self) -> Result<(), ProblemError> {
        for k in 0..self.problem.nodes.len() {
            let node = self.problem.nodes[k];
            let phase = node.phase();
            let robot = &mut self.problem.modes[self.problem.phases[phase].mode];
            let res = match &mut self.work[k] {
                Work::Running(w) => {
                    let r = w
                        .step
                        .step(robot, self.xs[k].as_slice(), self.us[k].as_slice());
                    self.ls[k].copy_from(&w.step.partials.dynamics.lambda);
                    r
                }
                Work::Impact(w) => {
                    let r = w.step.step(robot, self.xs[k].as_slice());
                    self.ls[k].copy_from(&w.step.partials.dynamics.impulse);
                    r
                }
            };
            if let Err(source) = res {
                return Err(ProblemError::Dynamics {
                    node: k,
                    phase: self.problem.phases[phase].name.clone(),
                    source,
                });
            }
        }
        Ok(())
    }

    /// Total cost of the nominal trajectory.
    fn evaluate_nominal(&mut self) -> f64 {
        let mut c = 0.0;
        for (k, node) in self.problem.nodes.iter().enumerate() {
            if let NodeKind::Running { phase } = *node {
                let p = &self.problem.phases[phase];
                c += p.h
                    * p.cost.value(
                        self.xs[k].as_slice(),
                        self.us[k].as_slice(),
                        self.ls[k].as_slice(),
                    );
                if let Some(cl) = self.problem.clearance {
                    c += p.h
                        * clearance_value(
                            self.problem.modes[p.mode].inner_mut(),
                            cl,
                            self.problem.ground,
                            &p.swing,
                            &self.xs[k].as_slice()[..self.problem.nv],
                            &mut self.clearance.pos,
                        );
                }
            }
        }
        for k in 0..=self.problem.nodes.len() {
            if let Some(p) = self.terminal_at[k] {
                c += self.terminal_value(p, false, k);
            }
        }
        c
    }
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

/// Adds the ground clearance's derivatives at `x` into `l` (unscaled).
fn add_clearance<R: ResidualDerivatives + ?Sized>(
    robot: &mut R,
    pt: &mut PointWork,
    c: Clearance,
    ground: f64,
    rows: &[usize],
    x: &[f64],
    l: &mut CostDerivatives,
) {
    if rows.is_empty() {
        return;
    }
    let nv = pt.zeros_n.len();
    let q = &x[..nv];
    robot.contact_positions(q, &mut pt.pos);
    let mut jac_done = false;
    for &r in rows {
        let d = pt.pos[r] - ground - c.margin;
        if d >= 0.0 {
            continue;
        }
        if !jac_done {
            robot.contact_jacobian(q, pt.jac.as_view_mut());
            jac_done = true;
        }
        pt.add_height_term(robot, q, r, (c.weight * d, c.weight), &mut l.lx, &mut l.lxx);
    }
}

enum Step {
    Accepted { change: f64 },
    Failed,
}
