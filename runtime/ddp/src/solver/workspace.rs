//! The solver's workspaces, allocated once by `DdpSolver::new`: the
//! sweep's buffers, each node's workspace (running: step, Q-function, cost
//! derivatives, rollout dynamics, gains; impact: step and rollout), the
//! history's capacity.

use super::{HISTORY_CAP, ImpactWork, NodeWork, RunningWork, Sweep};
use crate::costs::CostDerivatives;
use crate::problem::{NodeKind, ShootingProblem};
use crate::qfunction::QExpansion;
use crate::solver::DdpOptions;
use crate::steps::{EulerStep, ImpactStep};
use nalgebra::{DMatrix, DVector};
use rbdgen_runtime::{ContactDynamics, ResidualDerivatives, Robot};

impl Sweep {
    /// Zeroed, for `nx` states and `nu` controls.
    pub(super) fn new(nx: usize, nu: usize) -> Self {
        Sweep {
            vx: DVector::zeros(nx),
            vxx: DMatrix::zeros(nx, nx),
            vx_next: DVector::zeros(nx),
            vxx_next: DMatrix::zeros(nx, nx),
            sx: DVector::zeros(nx),
            sx_next: DVector::zeros(nx),
            wx: DVector::zeros(nx),
            wx_next: DVector::zeros(nx),
            gap_v: DVector::zeros(nx),
            fus: DVector::zeros(nu),
            quk: DVector::zeros(nu),
            tmp_xx: DMatrix::zeros(nx, nx),
            tmp_ux: DMatrix::zeros(nu, nx),
            tmp_xu: DMatrix::zeros(nx, nu),
            scratch: vec![0.0; nx * nx],
            dv1: 0.0,
            dv2: 0.0,
            grad: 0.0,
        }
    }
}

/// Room for every iteration of a solve, so recording never allocates
/// (capped: a huge iteration limit from the command line must not reserve
/// memory it will not use; beyond the cap the history grows).
pub(super) fn history_rows(options: &DdpOptions) -> usize {
    options
        .max_iterations
        .saturating_mul(options.al_updates.saturating_add(1))
        .saturating_add(1)
        .min(HISTORY_CAP)
}

/// Every node's workspace, with the nominal controls and forces (zeros).
#[allow(clippy::type_complexity)]
pub(super) fn node_works<R: ResidualDerivatives>(
    problem: &ShootingProblem<R>,
) -> (Vec<NodeWork>, Vec<DVector<f64>>, Vec<DVector<f64>>) {
    let nu = problem.nu;
    let mut nodes = Vec::with_capacity(problem.nodes.len());
    let (mut us, mut ls) = (Vec::new(), Vec::new());
    for node in &problem.nodes {
        match *node {
            NodeKind::Running { phase } => {
                let work = running_work(problem, phase);
                ls.push(DVector::zeros(problem.phase_rows(phase)));
                nodes.push(NodeWork::Running { phase, work });
                us.push(DVector::zeros(nu));
            }
            NodeKind::Impact { phase } => {
                let (nv, r) = (problem.nv, problem.impact_rows(phase));
                let work = Box::new(ImpactWork {
                    step: ImpactStep::new(nv, r),
                    trial: ContactDynamics::new(nv, r),
                    zeros: vec![0.0; r],
                });
                nodes.push(NodeWork::Impact { phase, work });
                us.push(DVector::zeros(0));
                ls.push(DVector::zeros(r));
            }
        }
    }
    (nodes, us, ls)
}

/// A running node's workspace (its step and rollout carry the phase's
/// Baumgarte gains).
fn running_work<R: ResidualDerivatives>(
    problem: &ShootingProblem<R>,
    phase: usize,
) -> Box<RunningWork> {
    let (nv, nu) = (problem.nv, problem.nu);
    let nx = 2 * nv;
    let actuated = problem.modes[0].actuated();
    let r = problem.phase_rows(phase);
    let p = &problem.phases[phase];
    let frames = problem.task.frames();
    let mut work = Box::new(RunningWork {
        step: EulerStep::with_integrator(nv, r, actuated, p.h, p.integrator),
        q: QExpansion::new(nx, nu, r),
        l: CostDerivatives::with_frames(nx, nu, r, frames),
        trial: ContactDynamics::new(nv, r),
        k: DVector::zeros(nu),
        gain: DMatrix::zeros(nu, nx),
        quu: DMatrix::zeros(nu, nu),
    });
    if let Some((kp, kd)) = p.baumgarte {
        // the step and its rollout workspace carry the same gains
        let robot = &problem.modes[p.mode];
        let g = rbdgen_runtime::Baumgarte {
            kp,
            kd,
            reference: [0.0; 3],
        };
        let gains = vec![g; robot.contacts().len()];
        let ok = "finite gains (checked by the builder) on the robot's own contacts";
        work.step.set_baumgarte(robot, &gains).expect(ok);
        work.trial.set_baumgarte(robot, &gains).expect(ok);
    }
    work
}
