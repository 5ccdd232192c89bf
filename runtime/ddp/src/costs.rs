//! Costs and inequality constraints of a hybrid shooting problem, as
//! residual × activation (Crocoddyl's `ResidualModel*` + `ActivationModel*`).
//!
//! A phase's running cost is `ℓ(x, u, λ)`, integrated by the solver: node
//! `k` contributes `h ℓ(x_k, u_k, λ_k)`, where `λ_k` are the contact forces
//! of the phase's contact mode (rows in the mode's contact-then-axis order).
//! A phase's terminal cost `Φ(x)` is charged at the state that ends the
//! phase (before the next touchdown).
//!
//! Every ready-made term is a residual `r` (affine in one of `x`, `u`, `λ`)
//! put through an elementwise [`Activation`]:
//!
//! * [`Quadratic`]: `r = s - s_ref` for the quantity `s` a [`Selector`]
//!   picks (state, control or contact force), activated by
//!   [`WeightedSquare`] `½ w_i r_i²`: tracking and effort terms, running
//!   or (state) terminal. One term for what used to be four copies.
//! * [`TorqueLimits`]: `r = (u_upper - u, u - u_lower)`, and
//!   [`FrictionCone`]: `r = (λ_z, μ λ_z ± λ_t)` (unilateral force and the
//!   linearized friction pyramid), both activated by the [`RelaxedBarrier`]
//!   (the seed paper's eq. 6d inequalities, HSDDP's treatment).
//! * [`LinearFrictionCone`]: Crocoddyl's 4-facet inner pyramid `A λ ≤ 0`
//!   (2 facets on planar contacts, optionally `−λ_z ≤ 0`), activated by
//!   [`QuadraticBarrier`] (Crocoddyl's `ActivationModelQuadraticBarrier`,
//!   `½ w (min(r − lb, 0)² + max(r − ub, 0)²)`) with upper bound 0.
//!
//! * [`TaskTerm`]: a frame's position or linear velocity or the centre of
//!   mass against a reference fixed or per knot ([`Reference`]), a
//!   [`NodeCost`] that reads the node's task-space kinematics
//!   ([`NodeKinematics`], evaluated once per node by the solver); with
//!   [`StateBounds`] and [`FreeFlyerStateReg`] (Crocoddyl's `stateBounds`
//!   and tangent-space `stateReg`), node costs go on a phase's running
//!   nodes, its touchdown node or its end state (`Phase::task`,
//!   `impact_task`, `end_task`; details in `costs/task.rs`).
//!
//! [`CostSum`] adds terms. Users write their own by implementing
//! [`RunningCost`] or [`TerminalCost`] (value and exact first and second
//! derivatives, added into [`CostDerivatives`]). Switching constraints (a
//! landing foot at ground height at touchdown) need the robot's kinematics
//! and live in the solver (augmented Lagrangian, `crate::solver`).
//!
//! Cross terms between `λ` and `(x, u)` are not part of the interface: a cost
//! may couple `x` and `u`, and `λ` with itself.

mod barrier;
mod jet;
mod quadratic_barrier;
mod state;
mod task;
#[cfg(test)]
mod task_tests;

pub use barrier::{FrictionCone, RelaxedBarrier, TorqueLimits};
pub use quadratic_barrier::{LinearFrictionCone, QuadraticBarrier};
pub use state::{FreeFlyerStateReg, StateBounds};
pub use task::{
    NodeCost, NodeCostSum, NodeKinematics, Reference, StateDerivatives, TaskCurvature,
    TaskQuantity, TaskTerm,
};

use nalgebra::{DMatrix, DVector};
use rbdgen_runtime::Axes;
use std::fmt::Debug;

/// First and second derivatives of a running cost, accumulated by terms.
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
}

impl CostDerivatives {
    /// Zeroed, for `nx` states, `nu` controls and `nc` contact rows.
    pub fn new(nx: usize, nu: usize, nc: usize) -> Self {
        CostDerivatives {
            lx: DVector::zeros(nx),
            lu: DVector::zeros(nu),
            ll: DVector::zeros(nc),
            lxx: DMatrix::zeros(nx, nx),
            lux: DMatrix::zeros(nu, nx),
            luu: DMatrix::zeros(nu, nu),
            lll: DMatrix::zeros(nc, nc),
        }
    }

    /// Sets every entry to zero.
    pub fn clear(&mut self) {
        for part in self.parts_mut() {
            part.fill(0.0);
        }
    }

    /// Multiplies every entry by `s`.
    pub fn scale(&mut self, s: f64) {
        for part in self.parts_mut() {
            part.iter_mut().for_each(|v| *v *= s);
        }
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

/// Why a cost term does not fit its phase.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CostError {
    /// A vector of the wrong length.
    #[error("{term}: `{field}` has {got} entries, the phase needs {want}: give one per {per}")]
    WrongLength {
        /// The term.
        term: &'static str,
        /// The field.
        field: &'static str,
        /// Its length.
        got: usize,
        /// The length the phase needs.
        want: usize,
        /// What one entry is for.
        per: &'static str,
    },
    /// A non-finite reference or weight, or a negative weight.
    #[error(
        "{term}: `{field}` entry {index} is {value}: references must be finite and weights finite and non-negative"
    )]
    BadEntry {
        /// The term.
        term: &'static str,
        /// The field.
        field: &'static str,
        /// The entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A torque limit interval that is empty.
    #[error(
        "torque limits: control {control} has lower {lower} ≥ upper {upper}: swap them or widen the interval"
    )]
    InvertedLimits {
        /// The control.
        control: usize,
        /// Its lower limit.
        lower: f64,
        /// Its upper limit.
        upper: f64,
    },
    /// Bounds of a [`QuadraticBarrier`] entry that admit no residual: NaN,
    /// `lower > upper`, `lower = +∞` or `upper = −∞`.
    #[error(
        "{term}: entry {index} has bounds [{lower}, {upper}]: give lower ≤ upper, no NaN, lower < +inf and upper > -inf (±inf means no bound)"
    )]
    BadBounds {
        /// The term.
        term: &'static str,
        /// The entry.
        index: usize,
        /// Its lower bound.
        lower: f64,
        /// Its upper bound.
        upper: f64,
    },
    /// A barrier with a bad weight or threshold.
    #[error(
        "{term}: barrier weight and delta must be finite and positive (got {weight} and {delta})"
    )]
    BadBarrier {
        /// The term.
        term: &'static str,
        /// The weight.
        weight: f64,
        /// The threshold.
        delta: f64,
    },
    /// A friction cone built for other contacts than the phase's.
    #[error(
        "friction cone: built for contacts with axes {built}, the phase's mode has {mode}: build it from the phase's contacts"
    )]
    ContactMismatch {
        /// The axes it was built for.
        built: String,
        /// The mode's axes.
        mode: String,
    },
    /// A non-positive friction coefficient.
    #[error("friction cone: the friction coefficient must be finite and positive (got {mu})")]
    BadFriction {
        /// The coefficient.
        mu: f64,
    },
    /// A task-space term naming a frame the robot does not have.
    #[error(
        "{term}: frame {frame} does not exist, the robot has {frames} frames (its contacts, then the sidecar's frames): look it up with TaskSpace::frame_index"
    )]
    UnknownFrame {
        /// The term.
        term: &'static str,
        /// The frame index.
        frame: usize,
        /// How many frames the robot has.
        frames: usize,
    },
    /// An activation of the wrong size for its residual.
    #[error("{term}: the activation has {got} entries, the residual {want}")]
    ActivationSize {
        /// The term.
        term: &'static str,
        /// The activation's entries.
        got: usize,
        /// The residual's entries.
        want: usize,
    },
    /// A terminal term that reads controls or forces.
    #[error(
        "a terminal cost sees the state only, but this quadratic term selects the {selector}: use Selector::State"
    )]
    NotTerminal {
        /// The quantity it selects.
        selector: &'static str,
    },
}

/// A running cost term `ℓ(x, u, λ)`. Implementations must not allocate in
/// [`RunningCost::value`] or [`RunningCost::add_derivatives`] (the solver's
/// iterations are allocation-free).
pub trait RunningCost: Debug + Send + Sync {
    /// The value.
    fn value(&self, x: &[f64], u: &[f64], lambda: &[f64]) -> f64;
    /// Adds the exact first and second derivatives into `d`.
    fn add_derivatives(&self, x: &[f64], u: &[f64], lambda: &[f64], d: &mut CostDerivatives);
    /// The violation of the constraint this term enforces (0 when satisfied;
    /// plain costs return 0), reported per iteration.
    fn violation(&self, _x: &[f64], _u: &[f64], _lambda: &[f64]) -> f64 {
        0.0
    }
    /// Checks sizes against the phase (`nx` states, `nu` controls, the
    /// mode's contacts).
    fn check(&self, _nx: usize, _nu: usize, _contacts: &[Axes]) -> Result<(), CostError> {
        Ok(())
    }
    /// The friction coefficient this term enforces (a friction cone's;
    /// `None` for other terms), for reports and figures.
    fn friction(&self) -> Option<f64> {
        None
    }
    /// The torque limits `(lower, upper)` per control this term enforces
    /// (`None` for other terms), for reports and figures.
    fn torque_limits(&self) -> Option<(&[f64], &[f64])> {
        None
    }
}

/// A terminal cost term `Φ(x)`. Must not allocate.
pub trait TerminalCost: Debug + Send + Sync {
    /// The value.
    fn value(&self, x: &[f64]) -> f64;
    /// Adds `Φ_x` into `dx` and `Φ_xx` into `dxx`.
    fn add_derivatives(&self, x: &[f64], dx: &mut DVector<f64>, dxx: &mut DMatrix<f64>);
    /// Checks the state size.
    fn check(&self, _nx: usize) -> Result<(), CostError> {
        Ok(())
    }
}

/// A sum of running-cost terms.
#[derive(Debug, Default)]
pub struct CostSum(pub Vec<Box<dyn RunningCost>>);

impl CostSum {
    /// An empty sum.
    pub fn new() -> Self {
        CostSum(Vec::new())
    }

    /// Adds a term.
    pub fn with(mut self, term: impl RunningCost + 'static) -> Self {
        self.0.push(Box::new(term));
        self
    }
}

impl RunningCost for CostSum {
    fn value(&self, x: &[f64], u: &[f64], lambda: &[f64]) -> f64 {
        self.0.iter().map(|t| t.value(x, u, lambda)).sum()
    }
    fn add_derivatives(&self, x: &[f64], u: &[f64], lambda: &[f64], d: &mut CostDerivatives) {
        for t in &self.0 {
            t.add_derivatives(x, u, lambda, d);
        }
    }
    fn violation(&self, x: &[f64], u: &[f64], lambda: &[f64]) -> f64 {
        self.0
            .iter()
            .map(|t| t.violation(x, u, lambda))
            .fold(0.0, f64::max)
    }
    fn check(&self, nx: usize, nu: usize, contacts: &[Axes]) -> Result<(), CostError> {
        self.0.iter().try_for_each(|t| t.check(nx, nu, contacts))
    }
    fn friction(&self) -> Option<f64> {
        self.0.iter().find_map(|t| t.friction())
    }
    fn torque_limits(&self) -> Option<(&[f64], &[f64])> {
        self.0.iter().find_map(|t| t.torque_limits())
    }
}

fn check_len(
    term: &'static str,
    field: &'static str,
    got: usize,
    want: usize,
    per: &'static str,
) -> Result<(), CostError> {
    if got == want {
        Ok(())
    } else {
        Err(CostError::WrongLength {
            term,
            field,
            got,
            want,
            per,
        })
    }
}

/// An elementwise activation `a_i(r_i)` of a residual: value, first and
/// second derivative of entry `i` at `r`.
pub trait Activation: Debug + Send + Sync {
    /// `(a_i(r), a_i'(r), a_i''(r))`.
    fn eval(&self, i: usize, r: f64) -> (f64, f64, f64);
    /// Checks the activation fits a residual of `n` entries.
    fn check_size(&self, _n: usize) -> Result<(), CostError> {
        Ok(())
    }
}

/// The weighted square `½ w_i r²` (diagonal weights).
#[derive(Clone, Debug, PartialEq)]
pub struct WeightedSquare(pub DVector<f64>);

impl Activation for WeightedSquare {
    fn eval(&self, i: usize, r: f64) -> (f64, f64, f64) {
        let w = self.0[i];
        (0.5 * w * r * r, w * r, w)
    }
    fn check_size(&self, n: usize) -> Result<(), CostError> {
        let term = "weighted square";
        check_len(term, "weights", self.0.len(), n, "residual entry")?;
        match self.0.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
            None => Ok(()),
            Some(index) => Err(CostError::BadEntry {
                term,
                field: "weights",
                index,
                value: self.0[index],
            }),
        }
    }
}

/// Which quantity a [`Quadratic`] term reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Selector {
    /// The state `x = [q; v]` (running or terminal).
    State,
    /// The controls `u`.
    Control,
    /// The contact forces `λ` of the phase's mode (its rows).
    Force,
}

impl Selector {
    fn name(self) -> &'static str {
        match self {
            Selector::State => "state",
            Selector::Control => "controls",
            Selector::Force => "contact forces",
        }
    }
}

/// `½ Σ w_i (s_i - s_ref,i)²` of the quantity `s` the [`Selector`] picks:
/// the residual `s - s_ref` activated by a [`WeightedSquare`]. State
/// tracking (running or terminal), control effort, contact-force tracking.
#[derive(Clone, Debug, PartialEq)]
pub struct Quadratic {
    /// The quantity the residual reads.
    pub selector: Selector,
    /// Its reference.
    pub reference: DVector<f64>,
    /// The activation (diagonal weights).
    pub activation: WeightedSquare,
}

impl Quadratic {
    /// Tracking of `reference` by the selected quantity with diagonal
    /// weights `w`.
    pub fn new(selector: Selector, reference: &[f64], w: &[f64]) -> Self {
        Quadratic {
            selector,
            reference: DVector::from_column_slice(reference),
            activation: WeightedSquare(DVector::from_column_slice(w)),
        }
    }

    fn pick<'a>(&self, x: &'a [f64], u: &'a [f64], l: &'a [f64]) -> &'a [f64] {
        match self.selector {
            Selector::State => x,
            Selector::Control => u,
            Selector::Force => l,
        }
    }

    fn eval(&self, s: &[f64]) -> f64 {
        s.iter()
            .zip(self.reference.iter())
            .enumerate()
            .map(|(i, (s, r))| self.activation.eval(i, s - r).0)
            .sum()
    }

    /// Adds the gradient and (diagonal) Hessian into `g`, `hess`.
    fn add(&self, s: &[f64], g: &mut DVector<f64>, hess: &mut DMatrix<f64>) {
        for (i, si) in s.iter().enumerate() {
            let (_, d1, d2) = self.activation.eval(i, si - self.reference[i]);
            g[i] += d1;
            hess[(i, i)] += d2;
        }
    }

    fn check_size(&self, want: usize) -> Result<(), CostError> {
        let (term, per) = match self.selector {
            Selector::State => ("state cost", "state entry"),
            Selector::Control => ("control cost", "control"),
            Selector::Force => ("force cost", "contact-force row of the phase's mode"),
        };
        check_len(term, "reference", self.reference.len(), want, per)?;
        check_len(term, "weights", self.activation.0.len(), want, per)?;
        let bad_ref = self.reference.iter().position(|v| !v.is_finite());
        if let Some(index) = bad_ref {
            return Err(CostError::BadEntry {
                term,
                field: "reference",
                index,
                value: self.reference[index],
            });
        }
        let w = &self.activation.0;
        if let Some(index) = w.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
            return Err(CostError::BadEntry {
                term,
                field: "weights",
                index,
                value: w[index],
            });
        }
        Ok(())
    }
}

impl RunningCost for Quadratic {
    fn value(&self, x: &[f64], u: &[f64], lambda: &[f64]) -> f64 {
        self.eval(self.pick(x, u, lambda))
    }
    fn add_derivatives(&self, x: &[f64], u: &[f64], l: &[f64], d: &mut CostDerivatives) {
        match self.selector {
            Selector::State => self.add(x, &mut d.lx, &mut d.lxx),
            Selector::Control => self.add(u, &mut d.lu, &mut d.luu),
            Selector::Force => self.add(l, &mut d.ll, &mut d.lll),
        }
    }
    fn check(&self, nx: usize, nu: usize, c: &[Axes]) -> Result<(), CostError> {
        self.check_size(match self.selector {
            Selector::State => nx,
            Selector::Control => nu,
            Selector::Force => c.iter().map(|a| a.count()).sum(),
        })
    }
}

impl TerminalCost for Quadratic {
    fn value(&self, x: &[f64]) -> f64 {
        self.eval(x)
    }
    fn add_derivatives(&self, x: &[f64], dx: &mut DVector<f64>, dxx: &mut DMatrix<f64>) {
        self.add(x, dx, dxx);
    }
    fn check(&self, nx: usize) -> Result<(), CostError> {
        if self.selector != Selector::State {
            return Err(CostError::NotTerminal {
                selector: self.selector.name(),
            });
        }
        self.check_size(nx)
    }
}

#[cfg(test)]
mod tests;
