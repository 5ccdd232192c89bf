//! Costs and inequality constraints of a hybrid shooting problem: one cost
//! model, residual × activation (Crocoddyl's `CostModelResidual` over its
//! `ResidualModel*` and `ActivationModel*`, summed as in `CostModelSum`).
//!
//! Every term implements one trait, [`Cost`]: a value, exact first and
//! second derivatives added into one accumulator ([`CostDerivatives`]: the
//! `x`, `u`, `λ` blocks and the task-space curvature weights), an optional
//! violation and a size check, all over one node's data ([`NodeData`]: the
//! state; the controls and contact forces at running nodes; the task-space
//! kinematics when a term [`Reads`] them; the knot index). The same term
//! serves every node a phase charges ([`Where`]):
//!
//! * [`Where::Running`]: every running node, integrated by the solver
//!   (node `k` adds `h ℓ(x_k, u_k, λ_k)`, `λ_k` the contact forces of the
//!   phase's mode in its contact-then-axis row order);
//! * [`Where::Impact`]: the touchdown node that starts the phase, on the
//!   pre-impact state, not integrated (Crocoddyl's impulse-node costs);
//! * [`Where::End`]: the state that ends the phase (terminal costs).
//!
//! Impact and end nodes have no controls or forces: a term that reads them
//! there is refused when the problem is built ([`CostError::NotTerminal`]).
//!
//! The ready-made terms are [`CostTerm`]s — a name, a weight, a
//! [`Residual`], an [`Activation`] and an optional per-knot reference
//! ([`Target`]) — given by convenience constructors:
//!
//! * [`Quadratic`]: `½ Σ w_i (s_i − s_ref,i)²` of the state, controls or
//!   contact forces a [`Selector`] picks ([`Select`] × [`WeightedSquare`]).
//! * [`TorqueLimits`] ([`Select`] of `u` × [`RelaxedBounds`]) and
//!   [`FrictionCone`] (`λ_z`, `μ λ_z ± λ_t` × [`RelaxedBarrier`]): the seed
//!   paper's eq. 6d inequalities as HSDDP's relaxed log barriers.
//! * [`LinearFrictionCone`]: Crocoddyl's 4-facet pyramid `A λ ≤ 0` ×
//!   [`QuadraticBarrier`] (`ActivationModelQuadraticBarrier`), upper bound 0.
//! * [`StateBounds`] ([`Select`] of `x` × [`QuadraticBarrier`]) and
//!   [`FreeFlyerStateReg`] (Crocoddyl's tangent-space `ResidualModelState`).
//! * [`TaskTerm`]: a frame's position or linear velocity or the centre of
//!   mass against a point [`Target`] fixed or per knot; the residual reads the
//!   node's [`NodeKinematics`] (evaluated once per node by the solver) and
//!   hands its curvature `Σ (∂ℓ/∂s) ∇²s` to one contracted
//!   `TaskSpace::task_hess` per node ([`TaskCurvature`], full second-order
//!   modes only; Gauss–Newton drops it, as Crocoddyl does).
//!
//! A user writes a residual by implementing [`Residual`] (its Jacobians,
//! and optionally a structured fast path and its curvature) and an
//! activation by implementing [`Activation`]; or a whole term by
//! implementing [`Cost`]. A phase holds one list of terms ([`CostSum`] is
//! a list too, appended as a whole). Switching constraints (a landing foot
//! at ground height at touchdown) live in the solver (augmented
//! Lagrangian, `crate::solver`).
//!
//! Cross terms between `λ` and `(x, u)` are not part of the interface: a
//! cost may couple `x` and `u`, and `λ` with itself.

mod barrier;
mod error;
mod quadratic_barrier;
mod residuals;
mod state;
mod task;
#[cfg(test)]
mod task_tests;
mod term;

pub use barrier::{FrictionCone, FrictionFaces, RelaxedBarrier, RelaxedBounds, TorqueLimits};
pub use error::CostError;
pub(crate) use error::{check_entries, check_len, not_terminal};
pub use quadratic_barrier::{ConeFacets, LinearFrictionCone, QuadraticBarrier};
pub use residuals::{Quadratic, Select, Selector};
pub use state::{FreeFlyerResidual, FreeFlyerStateReg, StateBounds};
pub use task::{NodeKinematics, TaskCurvature, TaskQuantity, TaskResidual, TaskTerm};
pub use term::{Activation, CostTerm, HessianKind, Jacobians, Residual, Target, WeightedSquare};

use nalgebra::{DMatrix, DVector};
use rbdgen_runtime::Axes;
use std::fmt::Debug;

/// The derivatives of a node's costs, accumulated by its terms: the `x`,
/// `u`, `λ` blocks and the task-space curvature weights.
#[derive(Clone, Debug, PartialEq)]
pub struct CostDerivatives {
    /// `ℓ_x`.
    pub lx: DVector<f64>,
    /// `ℓ_u`.
    pub lu: DVector<f64>,
    /// `ℓ_λ`.
    pub ll: DVector<f64>,
    /// `ℓ_xx`.
    pub lxx: DMatrix<f64>,
    /// `ℓ_ux` (nu × nx).
    pub lux: DMatrix<f64>,
    /// `ℓ_uu`.
    pub luu: DMatrix<f64>,
    /// `ℓ_λλ`.
    pub lll: DMatrix<f64>,
    /// The task residuals' `∂ℓ/∂s`, for the curvature the solver adds
    /// through `TaskSpace::task_hess` (sized for the robot's frames).
    pub curvature: TaskCurvature,
    /// Whether the solver's mode keeps residual curvature (false in
    /// iLQR / Gauss–Newton: a term then adds `Jᵀ a'' J` only). Default true.
    pub second_order: bool,
}

impl CostDerivatives {
    /// Zeroed, for `nx` states, `nu` controls and `nc` contact rows (no
    /// task frames: see [`CostDerivatives::with_frames`]).
    pub fn new(nx: usize, nu: usize, nc: usize) -> Self {
        Self::with_frames(nx, nu, nc, 0)
    }

    /// Zeroed, with curvature weights for `frames` task frames.
    pub fn with_frames(nx: usize, nu: usize, nc: usize, frames: usize) -> Self {
        CostDerivatives {
            lx: DVector::zeros(nx),
            lu: DVector::zeros(nu),
            ll: DVector::zeros(nc),
            lxx: DMatrix::zeros(nx, nx),
            lux: DMatrix::zeros(nu, nx),
            luu: DMatrix::zeros(nu, nu),
            lll: DMatrix::zeros(nc, nc),
            curvature: TaskCurvature::new(frames),
            second_order: true,
        }
    }

    /// Sets every entry (and curvature weight) to zero.
    pub fn clear(&mut self) {
        for part in self.parts_mut() {
            part.fill(0.0);
        }
        self.curvature.clear();
    }

    /// Multiplies every entry (and curvature weight) by `s`.
    pub fn scale(&mut self, s: f64) {
        for part in self.parts_mut() {
            part.iter_mut().for_each(|v| *v *= s);
        }
        self.curvature.scale(s);
    }

    /// Every block's entries as one slice each (contiguous storage: the
    /// fills and scalings vectorize, nalgebra's element iterators do not).
    fn parts_mut(&mut self) -> [&mut [f64]; 7] {
        [
            self.lx.as_mut_slice(),
            self.lu.as_mut_slice(),
            self.ll.as_mut_slice(),
            self.lxx.as_mut_slice(),
            self.lux.as_mut_slice(),
            self.luu.as_mut_slice(),
            self.lll.as_mut_slice(),
        ]
    }
}

/// Where a phase charges a term.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Where {
    /// Every running node (integrated by the solver: `h ℓ`).
    Running,
    /// The touchdown impact node that starts the phase, on the pre-impact
    /// state (not integrated; unused if the phase starts without one).
    Impact,
    /// The state that ends the phase (not integrated).
    End,
}

impl Where {
    /// Words for errors.
    pub fn describe(self) -> &'static str {
        match self {
            Where::Running => "the running nodes",
            Where::Impact => "the touchdown node",
            Where::End => "the phase's end state",
        }
    }
}

/// What a term reads besides the state (which every node has).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Reads {
    /// The controls `u` (running nodes only).
    pub control: bool,
    /// The contact forces `λ` (running nodes only).
    pub force: bool,
    /// The task-space kinematics ([`NodeKinematics`]).
    pub kinematics: bool,
}

impl Reads {
    /// The state only.
    pub const STATE: Reads = Reads {
        control: false,
        force: false,
        kinematics: false,
    };
    /// The controls.
    pub const CONTROL: Reads = Reads {
        control: true,
        ..Reads::STATE
    };
    /// The contact forces.
    pub const FORCE: Reads = Reads {
        force: true,
        ..Reads::STATE
    };
    /// The task-space kinematics.
    pub const KINEMATICS: Reads = Reads {
        kinematics: true,
        ..Reads::STATE
    };

    /// What either reads.
    pub fn union(self, o: Reads) -> Reads {
        Reads {
            control: self.control || o.control,
            force: self.force || o.force,
            kinematics: self.kinematics || o.kinematics,
        }
    }

    /// `Ok` where the node has what the term reads, else
    /// [`CostError::NotTerminal`].
    pub fn check_at(self, term: &'static str, at: Where) -> Result<(), CostError> {
        if at == Where::Running {
            return Ok(());
        }
        if self.control {
            return Err(not_terminal(term, "controls", at));
        }
        if self.force {
            return Err(not_terminal(term, "contact forces", at));
        }
        Ok(())
    }
}

/// One node's data, handed to every term the node charges. Controls and
/// forces are empty where the node has none (touchdown, end state);
/// `kin` holds the kinematics at `x` when a term of the node reads them
/// (otherwise it may be another state's).
#[derive(Clone, Copy, Debug)]
pub struct NodeData<'a> {
    /// The state `x = [q; v]`.
    pub x: &'a [f64],
    /// The controls (running nodes), else empty.
    pub u: &'a [f64],
    /// The contact forces of the phase's mode (running nodes), else empty.
    pub lambda: &'a [f64],
    /// Task-space kinematics at `x`.
    pub kin: &'a NodeKinematics,
    /// The knot of the phase (running nodes `0..knots`; 0 elsewhere).
    pub knot: usize,
}

impl NodeData<'_> {
    /// The sizes of this node.
    pub fn sizes(&self) -> Sizes {
        Sizes {
            nx: self.x.len(),
            nu: self.u.len(),
            nc: self.lambda.len(),
            frames: self.kin.frames(),
        }
    }
}

/// The sizes of a node's vectors.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sizes {
    /// States.
    pub nx: usize,
    /// Controls (0 at touchdown and end nodes).
    pub nu: usize,
    /// Contact-force rows (0 at touchdown and end nodes).
    pub nc: usize,
    /// Task frames of the robot.
    pub frames: usize,
}

/// What a term is checked against when the problem is built.
#[derive(Clone, Copy, Debug)]
pub struct NodeDims<'a> {
    /// Where it is charged.
    pub at: Where,
    /// States.
    pub nx: usize,
    /// Controls (0 at touchdown and end nodes).
    pub nu: usize,
    /// The mode's contacts (their axes, in row order; none at touchdown and
    /// end nodes).
    pub contacts: &'a [Axes],
    /// Task frames of the robot.
    pub frames: usize,
    /// Knots the term is charged at (the phase's at running nodes, else 1).
    pub knots: usize,
}

impl<'a> NodeDims<'a> {
    /// A running node of `knots` knots without task frames.
    pub fn running(nx: usize, nu: usize, contacts: &'a [Axes]) -> Self {
        NodeDims {
            at: Where::Running,
            nx,
            nu,
            contacts,
            frames: 0,
            knots: 1,
        }
    }

    /// A state-only node (`at` = [`Where::Impact`] or [`Where::End`]).
    pub fn state(at: Where, nx: usize, frames: usize) -> Self {
        NodeDims {
            at,
            nx,
            nu: 0,
            contacts: &[],
            frames,
            knots: 1,
        }
    }

    /// The sizes of the node's vectors.
    pub fn sizes(&self) -> Sizes {
        Sizes {
            nx: self.nx,
            nu: self.nu,
            nc: self.contacts.iter().map(|a| a.count()).sum(),
            frames: self.frames,
        }
    }
}

/// A cost term `ℓ` of one node: running (`ℓ(x, u, λ)`, integrated),
/// touchdown or end (`ℓ(x)`), possibly reading task-space kinematics.
/// Implementations must not allocate in `value`, `add_derivatives` or
/// `violation` (the solver's iterations are allocation-free).
pub trait Cost: Debug + Send + Sync {
    /// A name for errors.
    fn name(&self) -> &'static str;
    /// What the term reads besides the state.
    fn reads(&self) -> Reads;
    /// The value at `node`.
    fn value(&self, node: &NodeData<'_>) -> f64;
    /// Adds the exact first and second derivatives into `d` (task-space
    /// residual curvature as weights into `d.curvature`).
    fn add_derivatives(&self, node: &NodeData<'_>, d: &mut CostDerivatives);
    /// The violation of the constraint this term enforces (0 when
    /// satisfied; plain costs return 0), reported per iteration.
    fn violation(&self, _node: &NodeData<'_>) -> f64 {
        0.0
    }
    /// Whether the term enforces a constraint, i.e. [`Cost::violation`]
    /// can be non-zero (bounds, barriers); default false. The solver
    /// evaluates the violations (and the kinematics they read) only at
    /// nodes with such a term, so a term overriding `violation` must say
    /// true here.
    fn constrains(&self) -> bool {
        false
    }
    /// Checks the term fits where it is charged (sizes, frames, contacts,
    /// knots); called once when the problem is built.
    fn check(&self, dims: &NodeDims<'_>) -> Result<(), CostError>;
    /// The friction coefficient this term enforces (a friction cone's;
    /// `None` for other terms), for reports and figures.
    fn friction(&self) -> Option<f64> {
        None
    }
    /// The control limits `(lower, upper)` this term enforces (`None` for
    /// other terms), for reports and figures.
    fn torque_limits(&self) -> Option<(&[f64], &[f64])> {
        None
    }
}

/// Anything that becomes one [`Cost`] term: every `Cost`, and the
/// convenience constructors ([`Quadratic`], [`TorqueLimits`], …).
pub trait IntoCost {
    /// The boxed term.
    fn into_cost(self) -> Box<dyn Cost>;
}

impl<C: Cost + 'static> IntoCost for C {
    fn into_cost(self) -> Box<dyn Cost> {
        Box::new(self)
    }
}

/// An already boxed term.
impl IntoCost for Box<dyn Cost> {
    fn into_cost(self) -> Box<dyn Cost> {
        self
    }
}

/// A list of cost terms (Crocoddyl's `CostModelSum`): what a phase's
/// builder methods append.
#[derive(Debug, Default)]
pub struct CostSum(pub Vec<Box<dyn Cost>>);

impl CostSum {
    /// An empty list.
    pub fn new() -> Self {
        CostSum(Vec::new())
    }

    /// Appends a term.
    pub fn with(mut self, term: impl IntoCost) -> Self {
        self.0.push(term.into_cost());
        self
    }

    /// Whether there are no terms.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The terms' value summed at `(x, u, λ)` (running-node convenience
    /// for terms that read no kinematics).
    pub fn value(&self, x: &[f64], u: &[f64], lambda: &[f64]) -> f64 {
        let kin = NodeKinematics::new(0, 0);
        let node = plain_node(x, u, lambda, &kin);
        self.0.iter().map(|t| t.value(&node)).sum()
    }

    /// Adds the terms' derivatives at `(x, u, λ)` into `d` (as
    /// [`CostSum::value`]).
    pub fn add_derivatives(&self, x: &[f64], u: &[f64], lambda: &[f64], d: &mut CostDerivatives) {
        let kin = NodeKinematics::new(0, 0);
        let node = plain_node(x, u, lambda, &kin);
        for t in &self.0 {
            t.add_derivatives(&node, d);
        }
    }

    /// The largest violation at `(x, u, λ)` (as [`CostSum::value`]).
    pub fn violation(&self, x: &[f64], u: &[f64], lambda: &[f64]) -> f64 {
        let kin = NodeKinematics::new(0, 0);
        let node = plain_node(x, u, lambda, &kin);
        self.0
            .iter()
            .map(|t| t.violation(&node))
            .fold(0.0, f64::max)
    }

    /// Checks every term against `dims`, with where it is charged.
    pub fn check(&self, dims: &NodeDims<'_>) -> Result<(), CostError> {
        self.0.iter().try_for_each(|t| {
            t.reads().check_at(t.name(), dims.at)?;
            t.check(dims)
        })
    }
}

fn plain_node<'a>(
    x: &'a [f64],
    u: &'a [f64],
    lambda: &'a [f64],
    kin: &'a NodeKinematics,
) -> NodeData<'a> {
    NodeData {
        x,
        u,
        lambda,
        kin,
        knot: 0,
    }
}

impl<T: IntoCost> From<T> for CostSum {
    fn from(term: T) -> Self {
        CostSum::new().with(term)
    }
}

#[cfg(test)]
mod tests;
