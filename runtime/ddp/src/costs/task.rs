//! Node costs that see the robot's task-space kinematics: Crocoddyl's
//! `ResidualModelFrameTranslation`, `ResidualModelFrameVelocity`
//! (`LOCAL_WORLD_ALIGNED`, linear part) and `ResidualModelCoMPosition`,
//! each through an elementwise [`Activation`], with references that may
//! move knot by knot ([`Reference::PerKnot`]).
//!
//! The solver evaluates the robot's `TaskSpace::task_kinematics` once per
//! node into a [`NodeKinematics`] (frame positions, velocities, the centre
//! of mass and their Jacobians) and hands it to every [`NodeCost`] of the
//! node. A term with residual `r(s)` of a task quantity `s` (a frame's
//! position or velocity, the CoM) adds the Gauss–Newton part `ℓ_x = J_xᵀ
//! a'`, `ℓ_xx = J_xᵀ diag(a'') J_x` itself and accumulates `∂ℓ/∂s = a'`
//! into the node's [`TaskCurvature`]; the solver then adds the residual
//! curvature `Σ (∂ℓ/∂s) ∇²s` through one contracted `TaskSpace::task_hess`
//! per node — in the full second-order modes only. In
//! [`crate::SecondOrder::None`] (iLQR / Gauss–Newton) the curvature is
//! dropped, as Crocoddyl does for every cost in all its solvers.

use super::{Activation, CostError, WeightedSquare, check_len};
use nalgebra::{DMatrix, DVector};
use std::fmt::Debug;

/// Task-space kinematics at one node's state (filled by the solver), and
/// the node's knot index within its phase (0 at impact and end nodes).
#[derive(Clone, Debug, PartialEq)]
pub struct NodeKinematics {
    /// Knot of the phase (running nodes `0..knots`; 0 elsewhere).
    pub knot: usize,
    /// Frame positions `p_f`, world, `3F`.
    pub pos: Vec<f64>,
    /// Frame linear velocities `ṗ_f`, world, `3F`.
    pub vel: Vec<f64>,
    /// Centre of mass, world.
    pub com: [f64; 3],
    /// `∂p/∂q` (= `∂ṗ/∂v`), `3F × nv`.
    pub pos_dq: DMatrix<f64>,
    /// `∂ṗ/∂q`, `3F × nv`.
    pub vel_dq: DMatrix<f64>,
    /// `∂c/∂q`, `3 × nv`.
    pub com_dq: DMatrix<f64>,
}

impl NodeKinematics {
    /// Zeroed, for `frames` frames and `nv` coordinates.
    pub fn new(frames: usize, nv: usize) -> Self {
        NodeKinematics {
            knot: 0,
            pos: vec![0.0; 3 * frames],
            vel: vec![0.0; 3 * frames],
            com: [0.0; 3],
            pos_dq: DMatrix::zeros(3 * frames, nv),
            vel_dq: DMatrix::zeros(3 * frames, nv),
            com_dq: DMatrix::zeros(3, nv),
        }
    }

    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.pos.len() / 3
    }

    /// Coordinates `nv`.
    pub fn nv(&self) -> usize {
        self.pos_dq.ncols()
    }
}

/// The weights `∂ℓ/∂s` of the residual curvature a node's task terms
/// accumulate (the `w` of `TaskSpace::task_hess`).
#[derive(Clone, Debug, PartialEq)]
pub struct TaskCurvature {
    /// On frame positions, `3F`.
    pub pos: Vec<f64>,
    /// On frame velocities, `3F`.
    pub vel: Vec<f64>,
    /// On the centre of mass.
    pub com: [f64; 3],
}

impl TaskCurvature {
    /// Zeroed, for `frames` frames.
    pub fn new(frames: usize) -> Self {
        TaskCurvature {
            pos: vec![0.0; 3 * frames],
            vel: vec![0.0; 3 * frames],
            com: [0.0; 3],
        }
    }

    /// Sets every weight to zero.
    pub fn clear(&mut self) {
        self.pos.fill(0.0);
        self.vel.fill(0.0);
        self.com = [0.0; 3];
    }

    /// Whether every weight is zero (no curvature to add).
    pub fn is_zero(&self) -> bool {
        self.pos
            .iter()
            .chain(&self.vel)
            .chain(&self.com)
            .all(|w| *w == 0.0)
    }
}

/// Where a [`NodeCost`] adds its derivatives (over `x = [q; v]`).
#[derive(Debug)]
pub struct StateDerivatives<'a> {
    /// `ℓ_x`.
    pub lx: &'a mut DVector<f64>,
    /// `ℓ_xx`.
    pub lxx: &'a mut DMatrix<f64>,
    /// The task terms' `∂ℓ/∂s` (for the curvature the solver adds).
    pub curvature: &'a mut TaskCurvature,
    /// Whether the solver's mode keeps residual curvature (false in
    /// iLQR / Gauss–Newton: a term then adds `J_xᵀ a'' J_x` only).
    pub second_order: bool,
}

/// A cost term `ℓ(x)` of one node that may read task-space kinematics:
/// charged at every running node of a phase (integrated, `h ℓ`), at the
/// impact node that starts it, or at its end state. Must not allocate.
pub trait NodeCost: Debug + Send + Sync {
    /// The value at `x` (`kin` holds the kinematics at `x` when
    /// [`NodeCost::needs_kinematics`]).
    fn value(&self, kin: &NodeKinematics, x: &[f64]) -> f64;
    /// Adds the first and second derivatives (see [`StateDerivatives`]).
    fn add_derivatives(&self, kin: &NodeKinematics, x: &[f64], d: &mut StateDerivatives<'_>);
    /// Whether the term reads `kin` (false for plain state terms, which the
    /// solver then evaluates without kinematics).
    fn needs_kinematics(&self) -> bool {
        true
    }
    /// Checks sizes: `nx` states, the robot's `frames`, `knots` nodes the
    /// term is charged at (1 at impact and end nodes).
    fn check(&self, nx: usize, frames: usize, knots: usize) -> Result<(), CostError>;
}

/// A sum of node-cost terms.
#[derive(Debug, Default)]
pub struct NodeCostSum(pub Vec<Box<dyn NodeCost>>);

impl NodeCostSum {
    /// An empty sum.
    pub fn new() -> Self {
        NodeCostSum(Vec::new())
    }

    /// Adds a term.
    pub fn with(mut self, term: impl NodeCost + 'static) -> Self {
        self.0.push(Box::new(term));
        self
    }

    /// Whether there are no terms.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

impl NodeCost for NodeCostSum {
    fn value(&self, kin: &NodeKinematics, x: &[f64]) -> f64 {
        self.0.iter().map(|t| t.value(kin, x)).sum()
    }
    fn add_derivatives(&self, kin: &NodeKinematics, x: &[f64], d: &mut StateDerivatives<'_>) {
        for t in &self.0 {
            t.add_derivatives(kin, x, d);
        }
    }
    fn needs_kinematics(&self) -> bool {
        self.0.iter().any(|t| t.needs_kinematics())
    }
    fn check(&self, nx: usize, frames: usize, knots: usize) -> Result<(), CostError> {
        self.0.iter().try_for_each(|t| t.check(nx, frames, knots))
    }
}

/// A task-space reference: one point for every node, or one per knot of
/// the phase (a swing foot's path, a CoM that moves with the step).
#[derive(Clone, Debug, PartialEq)]
pub enum Reference {
    /// The same reference at every node.
    Fixed([f64; 3]),
    /// Entry `k` at knot `k` (as many entries as the phase has knots).
    PerKnot(Vec<[f64; 3]>),
}

impl Reference {
    /// The reference at `knot` (the last entry past the end).
    pub fn at(&self, knot: usize) -> [f64; 3] {
        match self {
            Reference::Fixed(r) => *r,
            Reference::PerKnot(v) => v[knot.min(v.len().saturating_sub(1))],
        }
    }

    fn check(&self, term: &'static str, knots: usize) -> Result<(), CostError> {
        let all: &[[f64; 3]] = match self {
            Reference::Fixed(r) => std::slice::from_ref(r),
            Reference::PerKnot(v) => {
                check_len(
                    term,
                    "reference",
                    v.len(),
                    knots,
                    "knot the term is charged at",
                )?;
                v
            }
        };
        for (k, r) in all.iter().enumerate() {
            if let Some(i) = r.iter().position(|v| !v.is_finite()) {
                return Err(CostError::BadEntry {
                    term,
                    field: "reference",
                    index: 3 * k + i,
                    value: r[i],
                });
            }
        }
        Ok(())
    }
}

/// The task quantity a [`TaskTerm`] reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TaskQuantity {
    /// Frame `f`'s position `p_f(q)` (Crocoddyl's
    /// `ResidualModelFrameTranslation`).
    Translation(usize),
    /// Frame `f`'s linear velocity `ṗ_f = J_f v`, world axes (Crocoddyl's
    /// `ResidualModelFrameVelocity`, `LOCAL_WORLD_ALIGNED`, linear part).
    Velocity(usize),
    /// The centre of mass `c(q)` (Crocoddyl's `ResidualModelCoMPosition`).
    CoM,
}

impl TaskQuantity {
    fn name(self) -> &'static str {
        match self {
            TaskQuantity::Translation(_) => "frame translation",
            TaskQuantity::Velocity(_) => "frame velocity",
            TaskQuantity::CoM => "centre of mass",
        }
    }
}

/// `a(s − s_ref)`: a task quantity's residual through an activation (a
/// [`WeightedSquare`] `½ Σ w_i r_i²` unless given, or a
/// [`super::QuadraticBarrier`]).
#[derive(Clone, Debug, PartialEq)]
pub struct TaskTerm<A = WeightedSquare> {
    /// The quantity.
    pub quantity: TaskQuantity,
    /// Its reference, fixed or per knot.
    pub reference: Reference,
    /// The activation of the three residual entries.
    pub activation: A,
}

impl TaskTerm<WeightedSquare> {
    /// `½ weight ‖s − s_ref‖²` (Crocoddyl's `CostModelResidual` with the
    /// default `ActivationModelQuad`, added with `weight`).
    pub fn new(quantity: TaskQuantity, reference: Reference, weight: f64) -> Self {
        TaskTerm {
            quantity,
            reference,
            activation: WeightedSquare(DVector::from_element(3, weight)),
        }
    }
}

impl<A: Activation> TaskTerm<A> {
    /// The residual at `kin` and the `(start row, block)` of its quantity.
    fn residual(&self, kin: &NodeKinematics) -> [f64; 3] {
        let r = self.reference.at(kin.knot);
        let s = match self.quantity {
            TaskQuantity::Translation(f) => &kin.pos[3 * f..3 * f + 3],
            TaskQuantity::Velocity(f) => &kin.vel[3 * f..3 * f + 3],
            TaskQuantity::CoM => &kin.com[..],
        };
        [s[0] - r[0], s[1] - r[1], s[2] - r[2]]
    }

    /// `∂s_i/∂x_j` for `x = [q; v]`.
    fn jac(&self, kin: &NodeKinematics, i: usize, j: usize) -> f64 {
        let nv = kin.nv();
        match self.quantity {
            TaskQuantity::Translation(f) if j < nv => kin.pos_dq[(3 * f + i, j)],
            TaskQuantity::Velocity(f) if j < nv => kin.vel_dq[(3 * f + i, j)],
            TaskQuantity::Velocity(f) => kin.pos_dq[(3 * f + i, j - nv)],
            TaskQuantity::CoM if j < nv => kin.com_dq[(i, j)],
            _ => 0.0,
        }
    }
}

impl<A: Activation> NodeCost for TaskTerm<A> {
    fn value(&self, kin: &NodeKinematics, _x: &[f64]) -> f64 {
        let r = self.residual(kin);
        (0..3).map(|i| self.activation.eval(i, r[i]).0).sum()
    }

    fn add_derivatives(&self, kin: &NodeKinematics, x: &[f64], d: &mut StateDerivatives<'_>) {
        let r = self.residual(kin);
        let nv = kin.nv();
        // positions and the CoM depend on q only
        let n = match self.quantity {
            TaskQuantity::Velocity(_) => x.len(),
            _ => nv,
        };
        for (i, &ri) in r.iter().enumerate() {
            let (_, g, h) = self.activation.eval(i, ri);
            if g == 0.0 && h == 0.0 {
                continue;
            }
            for a in 0..n {
                let ja = self.jac(kin, i, a);
                if ja == 0.0 {
                    continue;
                }
                d.lx[a] += g * ja;
                if h != 0.0 {
                    for b in 0..n {
                        d.lxx[(a, b)] += h * ja * self.jac(kin, i, b);
                    }
                }
            }
            match self.quantity {
                TaskQuantity::Translation(f) => d.curvature.pos[3 * f + i] += g,
                TaskQuantity::Velocity(f) => d.curvature.vel[3 * f + i] += g,
                TaskQuantity::CoM => d.curvature.com[i] += g,
            }
        }
    }

    fn check(&self, _nx: usize, frames: usize, knots: usize) -> Result<(), CostError> {
        let term = self.quantity.name();
        if let TaskQuantity::Translation(f) | TaskQuantity::Velocity(f) = self.quantity
            && f >= frames
        {
            return Err(CostError::UnknownFrame {
                term,
                frame: f,
                frames,
            });
        }
        self.activation.check_size(3)?;
        self.reference.check(term, knots)
    }
}
