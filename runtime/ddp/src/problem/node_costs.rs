//! A built problem's cost terms at its nodes: the robot's task-space
//! kinematics (`TaskSpace`, which every `ResidualDerivatives` robot has)
//! evaluated once per node when a term charged there reads them, the
//! terms' values, violations and derivatives in list order, and the
//! task residuals' curvature through one contracted `TaskSpace::task_hess`
//! per node (full second-order modes only).

use super::{NodeKind, PhaseTerm, ShootingProblem};
use crate::costs::{Cost, CostDerivatives, NodeData, NodeKinematics, Where};
use nalgebra::{DMatrix, DVector};
use rbdgen_runtime::{ContactSubset, ResidualDerivatives, TaskKinematics, TaskWeights};

/// Which terms a node charges: where, in which phase, at which knot.
pub(crate) type Charge = (Where, usize, usize);

/// The per-node task-space scratch, and the accumulator of state-only
/// (touchdown and end) nodes.
#[derive(Debug)]
pub(crate) struct TaskWork {
    kin: NodeKinematics,
    hqq: DMatrix<f64>,
    hqv: DMatrix<f64>,
    state: CostDerivatives,
}

impl TaskWork {
    /// For `frames` frames and `nv` coordinates.
    pub(crate) fn new(frames: usize, nv: usize) -> Self {
        TaskWork {
            kin: NodeKinematics::new(frames, nv),
            hqq: DMatrix::zeros(nv, nv),
            hqv: DMatrix::zeros(nv, nv),
            state: CostDerivatives::with_frames(2 * nv, 0, 0, frames),
        }
    }

    /// Frames the kinematics have.
    pub(crate) fn frames(&self) -> usize {
        self.kin.frames()
    }
}

/// Which of a node's terms a walk visits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Terms {
    /// Every term (values, derivatives).
    All,
    /// Only the terms that can be violated ([`Cost::constrains`]): the
    /// violations skip the others, and the kinematics unless one of them
    /// reads it.
    Constraints,
}

impl Terms {
    fn visits(self, t: &PhaseTerm, at: Where) -> bool {
        t.at == at && (self == Terms::All || t.cost.constrains())
    }
}

/// Runs `kinematics` once if a term of `terms` charged `at` that `which`
/// visits reads the kinematics; false if `which` visits no term there.
fn prepare(terms: &[PhaseTerm], at: Where, which: Terms, kinematics: impl FnOnce()) -> bool {
    let (mut any, mut need) = (false, false);
    for t in terms.iter().filter(|t| which.visits(t, at)) {
        any = true;
        need |= t.cost.reads().kinematics;
    }
    if need {
        kinematics();
    }
    any
}

/// Fills `kin` at `x` by the robot's `task_kinematics`.
fn fill<R: ResidualDerivatives>(robot: &mut ContactSubset<R>, kin: &mut NodeKinematics, x: &[f64]) {
    let (q, v) = x.split_at(kin.nv());
    robot.inner_mut().task_kinematics(
        q,
        v,
        TaskKinematics {
            pos: &mut kin.pos,
            vel: &mut kin.vel,
            com: &mut kin.com,
            pos_dq: kin.pos_dq.as_view_mut(),
            vel_dq: kin.vel_dq.as_view_mut(),
            com_dq: kin.com_dq.as_view_mut(),
        },
    );
}

impl<R: ResidualDerivatives> ShootingProblem<R> {
    /// The value of the terms `c` charges at `(x, u, λ)` (unscaled; `u`, `λ`
    /// empty at touchdown and end nodes).
    pub(crate) fn charged_value(&mut self, c: Charge, x: &[f64], u: &[f64], l: &[f64]) -> f64 {
        // -0.0: the neutral element `Iterator::sum` starts from
        let mut sum = -0.0;
        self.each_charged(c, Terms::All, (x, u, l), |t, node| sum += t.value(node));
        sum
    }

    /// The largest violation of the terms `c` charges at `(x, u, λ)`: only
    /// the terms that constrain are evaluated (the others' violation is 0),
    /// and the kinematics only if one of them reads it.
    pub(crate) fn charged_violation(&mut self, c: Charge, x: &[f64], u: &[f64], l: &[f64]) -> f64 {
        let mut worst: f64 = 0.0;
        let each = |t: &dyn Cost, node: &NodeData<'_>| worst = worst.max(t.violation(node));
        self.each_charged(c, Terms::Constraints, (x, u, l), each);
        worst
    }

    /// Calls `f` on every term `c` charges that `which` visits, in list
    /// order, with the node's data at `(x, u, λ)` (the kinematics filled
    /// once if one of those terms reads them).
    fn each_charged(
        &mut self,
        c: Charge,
        which: Terms,
        (x, u, l): (&[f64], &[f64], &[f64]),
        mut f: impl FnMut(&dyn Cost, &NodeData<'_>),
    ) {
        let (at, phase, knot) = c;
        let p = &self.phases[phase];
        let kin = &mut self.task.kin;
        let robot = &mut self.modes[p.mode];
        if !prepare(&p.terms, at, which, || fill(robot, kin, x)) {
            return;
        }
        let node = node_data(x, u, l, kin, knot);
        for t in p.terms.iter().filter(|t| which.visits(t, at)) {
            f(&*t.cost, &node);
        }
    }

    /// Adds the derivatives of the terms `c` charges at `(x, u, λ)` into `d`
    /// (unscaled); with `second_order` (and cost curvature on), the task
    /// residuals' curvature too.
    pub(crate) fn add_charged(
        &mut self,
        c: Charge,
        (x, u, l): (&[f64], &[f64], &[f64]),
        d: &mut CostDerivatives,
        second_order: bool,
    ) {
        let (at, phase, knot) = c;
        let p = &self.phases[phase];
        let robot = &mut self.modes[p.mode];
        let t = &mut self.task;
        if !prepare(&p.terms, at, Terms::All, || fill(robot, &mut t.kin, x)) {
            return;
        }
        let second_order = second_order && self.cost_curvature;
        d.second_order = second_order;
        d.curvature.clear();
        let node = node_data(x, u, l, &t.kin, knot);
        for term in p.terms.iter().filter(|t| t.at == at) {
            term.cost.add_derivatives(&node, d);
        }
        if !second_order || d.curvature.is_zero() {
            return;
        }
        let nv = self.nv;
        let (q, v) = x.split_at(nv);
        t.hqq.fill(0.0);
        t.hqv.fill(0.0);
        let w = &d.curvature;
        robot.inner_mut().task_hess(
            q,
            v,
            TaskWeights {
                pos: &w.pos,
                vel: &w.vel,
                com: &w.com,
            },
            t.hqq.as_view_mut(),
            t.hqv.as_view_mut(),
        );
        let lxx = &mut d.lxx;
        for j in 0..nv {
            for i in 0..nv {
                lxx[(i, j)] += t.hqq[(i, j)];
                lxx[(i, nv + j)] += t.hqv[(i, j)];
                lxx[(nv + j, i)] += t.hqv[(i, j)];
            }
        }
    }

    /// Adds the derivatives of the state-only terms `c` charges (touchdown
    /// or end) at `x` into `(vx, vxx)`, term after term onto what they hold.
    pub(crate) fn add_charged_state(
        &mut self,
        c: Charge,
        x: &[f64],
        (vx, vxx): (&mut DVector<f64>, &mut DMatrix<f64>),
        second_order: bool,
    ) {
        // the accumulator takes the sweep's buffers (swapped: no copy, no
        // allocation) so each term adds onto them as it always did
        let mut d = std::mem::replace(&mut self.task.state, CostDerivatives::new(0, 0, 0));
        std::mem::swap(&mut d.lx, vx);
        std::mem::swap(&mut d.lxx, vxx);
        self.add_charged(c, (x, &[], &[]), &mut d, second_order);
        std::mem::swap(&mut d.lx, vx);
        std::mem::swap(&mut d.lxx, vxx);
        self.task.state = d;
    }
}

fn node_data<'a>(
    x: &'a [f64],
    u: &'a [f64],
    lambda: &'a [f64],
    kin: &'a NodeKinematics,
    knot: usize,
) -> NodeData<'a> {
    NodeData {
        x,
        u,
        lambda,
        kin,
        knot,
    }
}

impl<R> ShootingProblem<R> {
    /// Whether the full second-order modes ([`crate::SecondOrder::Mrneac`],
    /// `Tensor`) add the cost terms' residual curvature `Σ (∂ℓ/∂s) ∇²s`
    /// (default true: the exact Hessian). False keeps the dynamics'
    /// second-order terms but treats the costs Gauss–Newton, as Crocoddyl
    /// does (far from the optimum, large residuals make that curvature
    /// indefinite).
    pub fn set_cost_curvature(&mut self, on: bool) {
        self.cost_curvature = on;
    }

    /// What node `k` charges: a running node its phase's running terms at
    /// its knot, a touchdown node its phase's impact terms.
    pub(crate) fn charge(&self, k: usize) -> Charge {
        match self.nodes[k] {
            NodeKind::Running { phase } => (Where::Running, phase, self.knot_of[k]),
            NodeKind::Impact { phase } => (Where::Impact, phase, 0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::costs::{
        IntoCost, Quadratic, QuadraticBarrier, RelaxedBarrier, Selector, Target, TaskQuantity,
        TaskTerm, TorqueLimits,
    };

    fn term(at: Where, cost: impl IntoCost) -> PhaseTerm {
        PhaseTerm {
            at,
            cost: cost.into_cost(),
        }
    }

    /// How often `prepare` evaluates the kinematics, and whether it visits
    /// a term.
    fn walk(terms: &[PhaseTerm], at: Where, which: Terms) -> (usize, bool) {
        let mut calls = 0;
        let any = prepare(terms, at, which, || calls += 1);
        (calls, any)
    }

    #[test]
    fn violations_skip_the_kinematics_no_constraint_reads() {
        let barrier = RelaxedBarrier {
            weight: 1.0,
            delta: 0.1,
        };
        let track = || TaskTerm::new(TaskQuantity::CoM, Target::Fixed([0.0; 3]), 1.0);
        let reg = Quadratic::new(Selector::Control, &[0.0; 2], &[1.0; 2]);
        let terms = vec![
            term(Where::Running, track()),
            term(Where::Running, reg),
            term(Where::Running, TorqueLimits::symmetric(2, 1.0, barrier)),
            term(Where::End, track()),
        ];
        // values and derivatives read the CoM once; the violations visit
        // the torque limits alone, which read no kinematics
        assert_eq!(walk(&terms, Where::Running, Terms::All), (1, true));
        assert_eq!(walk(&terms, Where::Running, Terms::Constraints), (0, true));
        // an end node with a tracking term only: no violation to evaluate
        assert_eq!(walk(&terms, Where::End, Terms::All), (1, true));
        assert_eq!(walk(&terms, Where::End, Terms::Constraints), (0, false));
        assert_eq!(walk(&terms, Where::Impact, Terms::All), (0, false));
        // a bound on a task quantity still reads the kinematics once
        let bounded = TaskTerm {
            quantity: TaskQuantity::CoM,
            reference: Target::Fixed([0.0; 3]),
            activation: QuadraticBarrier::new(&[-1.0; 3], &[1.0; 3], &[1.0; 3]).unwrap(),
        };
        let terms = vec![term(Where::Running, track()), term(Where::Running, bounded)];
        assert_eq!(walk(&terms, Where::Running, Terms::Constraints), (1, true));
    }

    #[test]
    fn only_bounds_and_barriers_constrain() {
        let barrier = RelaxedBarrier {
            weight: 1.0,
            delta: 0.1,
        };
        let reg = Quadratic::new(Selector::Control, &[0.0; 2], &[1.0; 2]);
        assert!(!reg.into_cost().constrains());
        let track = TaskTerm::new(TaskQuantity::CoM, Target::Fixed([0.0; 3]), 1.0);
        assert!(!track.into_cost().constrains());
        assert!(
            TorqueLimits::symmetric(2, 1.0, barrier)
                .into_cost()
                .constrains()
        );
    }
}
