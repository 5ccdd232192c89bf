//! Task-space residuals: Crocoddyl's `ResidualModelFrameTranslation`,
//! `ResidualModelFrameVelocity` (`LOCAL_WORLD_ALIGNED`, linear part) and
//! `ResidualModelCoMPosition` ([`TaskResidual`]), activated into
//! [`TaskTerm`]s with references that may move knot by knot
//! ([`Target::PerKnot`]).
//!
//! The solver evaluates the robot's `TaskSpace::task_kinematics` once per
//! node into a [`NodeKinematics`] (frame positions, velocities, the centre
//! of mass and their Jacobians) when a term of the node reads them. A task
//! residual `r(s)` of a task quantity `s` adds the Gauss–Newton part `ℓ_x
//! = J_xᵀ a'`, `ℓ_xx = J_xᵀ diag(a'') J_x` itself and accumulates `∂ℓ/∂s =
//! a'` into the node's [`TaskCurvature`]; the solver then adds the residual
//! curvature `Σ (∂ℓ/∂s) ∇²s` through one contracted `TaskSpace::task_hess`
//! per node — in the full second-order modes only. In
//! [`crate::SecondOrder::None`] (iLQR / Gauss–Newton) the curvature is
//! dropped, as Crocoddyl does for every cost in all its solvers.

use super::{
    Activation, CostDerivatives, CostError, CostTerm, IntoCost, Jacobians, NodeData, NodeDims,
    Reads, Residual, Sizes, Target, WeightedSquare,
};
use nalgebra::{DMatrix, DVector};

/// Task-space kinematics at one node's state (filled by the solver).
#[derive(Clone, Debug, PartialEq)]
pub struct NodeKinematics {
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

    /// Multiplies every weight by `s`.
    pub fn scale(&mut self, s: f64) {
        for w in self
            .pos
            .iter_mut()
            .chain(&mut self.vel)
            .chain(&mut self.com)
        {
            *w *= s;
        }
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
    /// Its reference point, fixed or per knot ([`Target::None`]: the
    /// origin).
    pub reference: Target<[f64; 3]>,
    /// The activation of the three residual entries.
    pub activation: A,
}

impl TaskTerm<WeightedSquare> {
    /// `½ weight ‖s − s_ref‖²` (Crocoddyl's `CostModelResidual` with the
    /// default `ActivationModelQuad`, added with `weight`).
    pub fn new(quantity: TaskQuantity, reference: Target<[f64; 3]>, weight: f64) -> Self {
        TaskTerm {
            quantity,
            reference,
            activation: WeightedSquare(DVector::from_element(3, weight)),
        }
    }
}

impl<A: Activation + 'static> TaskTerm<A> {
    /// The term it stands for.
    pub fn term(self) -> CostTerm<TaskResidual, A> {
        CostTerm::new(
            self.quantity.name(),
            TaskResidual(self.quantity),
            self.activation,
        )
        .with_target(self.reference.map(|p| p.to_vec()))
    }
}

impl<A: Activation + 'static> IntoCost for TaskTerm<A> {
    fn into_cost(self) -> Box<dyn super::Cost> {
        Box::new(self.term())
    }
}

/// `r = s`, the task quantity at the node (three entries), read from the
/// node's [`NodeKinematics`]; its curvature goes to the node's
/// [`TaskCurvature`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TaskResidual(pub TaskQuantity);

impl TaskResidual {
    /// `∂s_i/∂x_j` for `x = [q; v]`.
    fn jac(&self, kin: &NodeKinematics, i: usize, j: usize) -> f64 {
        let nv = kin.nv();
        match self.0 {
            TaskQuantity::Translation(f) if j < nv => kin.pos_dq[(3 * f + i, j)],
            TaskQuantity::Velocity(f) if j < nv => kin.vel_dq[(3 * f + i, j)],
            TaskQuantity::Velocity(f) => kin.pos_dq[(3 * f + i, j - nv)],
            TaskQuantity::CoM if j < nv => kin.com_dq[(i, j)],
            _ => 0.0,
        }
    }

    /// Where entry `i`'s curvature weight goes.
    fn weight<'a>(&self, c: &'a mut TaskCurvature, i: usize) -> &'a mut f64 {
        match self.0 {
            TaskQuantity::Translation(f) => &mut c.pos[3 * f + i],
            TaskQuantity::Velocity(f) => &mut c.vel[3 * f + i],
            TaskQuantity::CoM => &mut c.com[i],
        }
    }
}

impl Residual for TaskResidual {
    fn size(&self, _s: &Sizes) -> usize {
        3
    }
    fn reads(&self) -> Reads {
        Reads::KINEMATICS
    }
    fn check(&self, term: &'static str, dims: &NodeDims<'_>) -> Result<(), CostError> {
        match self.0 {
            TaskQuantity::Translation(f) | TaskQuantity::Velocity(f) if f >= dims.frames => {
                Err(CostError::UnknownFrame {
                    term,
                    frame: f,
                    frames: dims.frames,
                })
            }
            _ => Ok(()),
        }
    }
    fn value(&self, node: &NodeData<'_>, r: &mut [f64]) {
        let kin = node.kin;
        let s = match self.0 {
            TaskQuantity::Translation(f) => &kin.pos[3 * f..3 * f + 3],
            TaskQuantity::Velocity(f) => &kin.vel[3 * f..3 * f + 3],
            TaskQuantity::CoM => &kin.com[..],
        };
        r.copy_from_slice(s);
    }
    fn jacobians(&self, node: &NodeData<'_>, j: &mut Jacobians<'_>) {
        for i in 0..3 {
            for a in 0..node.x.len() {
                j.x[(i, a)] = self.jac(node.kin, i, a);
            }
        }
    }
    fn add_curvature(&self, _node: &NodeData<'_>, g: &[f64], d: &mut CostDerivatives) {
        for (i, &gi) in g.iter().enumerate() {
            *self.weight(&mut d.curvature, i) += gi;
        }
    }
    fn add_diagonal(
        &self,
        node: &NodeData<'_>,
        gs: &[f64],
        hs: &[f64],
        d: &mut CostDerivatives,
    ) -> bool {
        let kin = node.kin;
        // positions and the CoM depend on q only
        let n = match self.0 {
            TaskQuantity::Velocity(_) => node.x.len(),
            _ => kin.nv(),
        };
        for (i, (&g, &h)) in gs.iter().zip(hs).enumerate() {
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
            *self.weight(&mut d.curvature, i) += g;
        }
        true
    }
}
