//! Node costs in a built problem: the robot's task-space kinematics
//! (`TaskSpace`, which every `ResidualDerivatives` robot has) evaluated
//! once per node (when a term needs them), the terms' values and
//! derivatives, and the residual curvature through one contracted
//! `TaskSpace::task_hess` per node (full second-order modes only).

use super::{NodeKind, ShootingProblem};
use crate::costs::{NodeCost, NodeCostSum, NodeKinematics, StateDerivatives, TaskCurvature};
use nalgebra::{DMatrix, DVector};
use rbdgen_runtime::{ResidualDerivatives, TaskKinematics, TaskWeights};

/// Which of a phase's node costs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Slot {
    /// At every running node (integrated by the solver: `h ℓ`).
    Running,
    /// At the impact node that starts the phase, on the pre-impact state.
    Impact,
    /// At the state that ends the phase.
    End,
}

/// The per-node task-space scratch.
#[derive(Debug)]
pub(crate) struct TaskWork {
    kin: NodeKinematics,
    curv: TaskCurvature,
    hqq: DMatrix<f64>,
    hqv: DMatrix<f64>,
}

impl TaskWork {
    /// For `frames` frames and `nv` coordinates.
    pub(crate) fn new(frames: usize, nv: usize) -> Self {
        TaskWork {
            kin: NodeKinematics::new(frames, nv),
            curv: TaskCurvature::new(frames),
            hqq: DMatrix::zeros(nv, nv),
            hqv: DMatrix::zeros(nv, nv),
        }
    }

    /// Frames the kinematics have.
    pub(crate) fn frames(&self) -> usize {
        self.kin.frames()
    }
}

impl<R: ResidualDerivatives> ShootingProblem<R> {
    fn sum(&self, slot: Slot, phase: usize) -> &NodeCostSum {
        let p = &self.phases[phase];
        match slot {
            Slot::Running => &p.node_cost,
            Slot::Impact => &p.impact_cost,
            Slot::End => &p.end_cost,
        }
    }

    /// Fills the kinematics at `x` if the slot's terms need them; false if
    /// there is nothing to evaluate.
    fn prepare(&mut self, slot: Slot, phase: usize, knot: usize, x: &[f64]) -> bool {
        let sum = self.sum(slot, phase);
        if sum.is_empty() {
            return false;
        }
        let need = sum.needs_kinematics();
        let mode = self.phases[phase].mode;
        let t = &mut self.task;
        t.kin.knot = knot;
        if need {
            let (q, v) = x.split_at(self.nv);
            let k = &mut t.kin;
            self.modes[mode].inner_mut().task_kinematics(
                q,
                v,
                TaskKinematics {
                    pos: &mut k.pos,
                    vel: &mut k.vel,
                    com: &mut k.com,
                    pos_dq: k.pos_dq.as_view_mut(),
                    vel_dq: k.vel_dq.as_view_mut(),
                    com_dq: k.com_dq.as_view_mut(),
                },
            );
        }
        true
    }

    /// The value of phase `phase`'s `slot` costs at `x`, knot `knot`
    /// (unscaled).
    pub(crate) fn node_value(&mut self, slot: Slot, phase: usize, knot: usize, x: &[f64]) -> f64 {
        if !self.prepare(slot, phase, knot, x) {
            return 0.0;
        }
        self.sum(slot, phase).value(&self.task.kin, x)
    }

    /// Adds the derivatives of phase `phase`'s `slot` costs at `x` into
    /// `(lx, lxx)` (unscaled); with `second_order`, the residual curvature
    /// too.
    pub(crate) fn add_node_derivatives(
        &mut self,
        (slot, phase, knot): (Slot, usize, usize),
        x: &[f64],
        lx: &mut DVector<f64>,
        lxx: &mut DMatrix<f64>,
        second_order: bool,
    ) {
        if !self.prepare(slot, phase, knot, x) {
            return;
        }
        let second_order = second_order && self.cost_curvature;
        let t = &mut self.task;
        t.curv.clear();
        let p = &self.phases[phase];
        let sum = match slot {
            Slot::Running => &p.node_cost,
            Slot::Impact => &p.impact_cost,
            Slot::End => &p.end_cost,
        };
        sum.add_derivatives(
            &t.kin,
            x,
            &mut StateDerivatives {
                lx,
                lxx,
                curvature: &mut t.curv,
                second_order,
            },
        );
        if !second_order || t.curv.is_zero() {
            return;
        }
        let nv = self.nv;
        let (q, v) = x.split_at(nv);
        t.hqq.fill(0.0);
        t.hqv.fill(0.0);
        self.modes[p.mode].inner_mut().task_hess(
            q,
            v,
            TaskWeights {
                pos: &t.curv.pos,
                vel: &t.curv.vel,
                com: &t.curv.com,
            },
            t.hqq.as_view_mut(),
            t.hqv.as_view_mut(),
        );
        for j in 0..nv {
            for i in 0..nv {
                lxx[(i, j)] += t.hqq[(i, j)];
                lxx[(i, nv + j)] += t.hqv[(i, j)];
                lxx[(nv + j, i)] += t.hqv[(i, j)];
            }
        }
    }
}

impl<R> ShootingProblem<R> {
    /// Whether the full second-order modes ([`crate::SecondOrder::Mrneac`],
    /// `Tensor`) add the node costs' residual curvature `Σ (∂ℓ/∂s) ∇²s`
    /// (default true: the exact Hessian). False keeps the dynamics'
    /// second-order terms but treats the costs Gauss–Newton, as Crocoddyl
    /// does (far from the optimum, large residuals make that curvature
    /// indefinite).
    pub fn set_cost_curvature(&mut self, on: bool) {
        self.cost_curvature = on;
    }
}

impl<R: ResidualDerivatives> ShootingProblem<R> {
    /// The slot, phase and knot of node `k`'s own costs.
    fn node_slot(&self, k: usize) -> (Slot, usize, usize) {
        match self.nodes[k] {
            NodeKind::Running { phase } => (Slot::Running, phase, self.knot_of[k]),
            NodeKind::Impact { phase } => (Slot::Impact, phase, 0),
        }
    }

    /// Node `k`'s node costs at its state `x` (unscaled: a running node's
    /// integrate as `h ℓ`).
    pub(crate) fn node_cost(&mut self, k: usize, x: &[f64]) -> f64 {
        let (slot, phase, knot) = self.node_slot(k);
        self.node_value(slot, phase, knot, x)
    }

    /// Adds node `k`'s node-cost derivatives at `x` (unscaled).
    pub(crate) fn add_node_cost(
        &mut self,
        k: usize,
        x: &[f64],
        (lx, lxx): (&mut DVector<f64>, &mut DMatrix<f64>),
        second_order: bool,
    ) {
        let at = self.node_slot(k);
        self.add_node_derivatives(at, x, lx, lxx, second_order);
    }
}
