//! The selection residual [`Select`] (the state, the controls or the
//! contact forces themselves, Crocoddyl's `ResidualModelState` /
//! `ResidualModelControl` / `ResidualModelContactForce` on rbdgen's
//! vectors) and its tracking term [`Quadratic`].

use super::{
    CostDerivatives, CostTerm, IntoCost, Jacobians, NodeData, Reads, Residual, Sizes, Target,
    WeightedSquare,
};
use nalgebra::{DMatrix, DVector};

/// Which of a node's vectors a [`Select`] residual (and a [`Quadratic`]
/// term) reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Selector {
    /// The state `x = [q; v]` (any node).
    State,
    /// The controls `u` (running nodes).
    Control,
    /// The contact forces `λ` of the phase's mode (its rows; running nodes).
    Force,
}

/// `r = s`, the vector the [`Selector`] picks: identity Jacobian, so its
/// fast path adds `a'` and `diag(a'')` into that block as they are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Select(pub Selector);

impl Select {
    fn pick<'a>(&self, node: &NodeData<'a>) -> &'a [f64] {
        match self.0 {
            Selector::State => node.x,
            Selector::Control => node.u,
            Selector::Force => node.lambda,
        }
    }
}

impl Residual for Select {
    fn size(&self, s: &Sizes) -> usize {
        match self.0 {
            Selector::State => s.nx,
            Selector::Control => s.nu,
            Selector::Force => s.nc,
        }
    }
    fn reads(&self) -> Reads {
        match self.0 {
            Selector::State => Reads::STATE,
            Selector::Control => Reads::CONTROL,
            Selector::Force => Reads::FORCE,
        }
    }
    fn entry(&self) -> &'static str {
        match self.0 {
            Selector::State => "state entry",
            Selector::Control => "control",
            Selector::Force => "contact-force row of the phase's mode",
        }
    }
    fn value(&self, node: &NodeData<'_>, r: &mut [f64]) {
        r.copy_from_slice(self.pick(node));
    }
    fn jacobians(&self, _node: &NodeData<'_>, j: &mut Jacobians<'_>) {
        let m = match self.0 {
            Selector::State => &mut *j.x,
            Selector::Control => &mut *j.u,
            Selector::Force => &mut *j.lambda,
        };
        m.fill_with_identity();
    }
    fn add_diagonal(
        &self,
        _node: &NodeData<'_>,
        g: &[f64],
        h: &[f64],
        d: &mut CostDerivatives,
    ) -> bool {
        let (lv, lm): (&mut DVector<f64>, &mut DMatrix<f64>) = match self.0 {
            Selector::State => (&mut d.lx, &mut d.lxx),
            Selector::Control => (&mut d.lu, &mut d.luu),
            Selector::Force => (&mut d.ll, &mut d.lll),
        };
        for (i, (&gi, &hi)) in g.iter().zip(h).enumerate() {
            lv[i] += gi;
            lm[(i, i)] += hi;
        }
        true
    }
}

/// `½ Σ w_i (s_i − s_ref,i)²` of the vector `s` the [`Selector`] picks:
/// [`Select`] × [`WeightedSquare`] with a fixed reference. State tracking
/// (any node), control effort, contact-force tracking (running nodes).
#[derive(Clone, Debug, PartialEq)]
pub struct Quadratic {
    /// The vector the residual reads.
    pub selector: Selector,
    /// Its reference.
    pub reference: DVector<f64>,
    /// The activation (diagonal weights).
    pub activation: WeightedSquare,
}

impl Quadratic {
    /// Tracking of `reference` by the selected vector with diagonal
    /// weights `w`.
    pub fn new(selector: Selector, reference: &[f64], w: &[f64]) -> Self {
        Quadratic {
            selector,
            reference: DVector::from_column_slice(reference),
            activation: WeightedSquare(DVector::from_column_slice(w)),
        }
    }

    /// The term it stands for.
    pub fn term(self) -> CostTerm<Select, WeightedSquare> {
        let name = match self.selector {
            Selector::State => "state cost",
            Selector::Control => "control cost",
            Selector::Force => "force cost",
        };
        CostTerm::new(name, Select(self.selector), self.activation)
            .with_target(Target::Fixed(self.reference.as_slice().to_vec()))
    }
}

impl IntoCost for Quadratic {
    fn into_cost(self) -> Box<dyn super::Cost> {
        Box::new(self.term())
    }
}
