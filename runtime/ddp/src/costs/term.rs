//! The one generic cost term: [`CostTerm`] = a name, a weight, a
//! [`Residual`] `r(x, u, λ, kinematics)`, an [`Activation`] `a(r)` and an
//! optional per-knot reference ([`Target`]): `ℓ = weight · a(r − r_ref)`
//! (Crocoddyl's `CostModelResidual`). Its derivatives are `Jᵀ a'` and
//! `Jᵀ a'' J` (Gauss–Newton) plus the residual's curvature `Σ a'_i ∇²r_i`:
//! through a residual's structured fast path when the activation's Hessian
//! is diagonal ([`Residual::add_diagonal`]), else through its dense
//! Jacobians.

use super::{
    Cost, CostDerivatives, CostError, NodeData, NodeDims, Reads, Sizes, check_entries, check_len,
};
use nalgebra::{DMatrix, DVector};
use std::fmt::Debug;
use std::sync::Mutex;

/// Dense Jacobians of a residual of `n` entries (zeroed before
/// [`Residual::jacobians`] writes them).
#[derive(Debug)]
pub struct Jacobians<'a> {
    /// `∂r/∂x`, `n × nx`.
    pub x: &'a mut DMatrix<f64>,
    /// `∂r/∂u`, `n × nu` (0 columns where the node has no controls).
    pub u: &'a mut DMatrix<f64>,
    /// `∂r/∂λ`, `n × nc` (0 columns where the node has no forces).
    pub lambda: &'a mut DMatrix<f64>,
}

/// A residual `r` of a node's data (Crocoddyl's `ResidualModelAbstract`).
/// Implementations must not allocate in the evaluating methods.
pub trait Residual: Debug + Send + Sync {
    /// Number of entries at a node of these sizes.
    fn size(&self, sizes: &Sizes) -> usize;
    /// What it reads besides the state.
    fn reads(&self) -> Reads;
    /// The friction coefficient the residual's faces use (friction cones;
    /// `None` for others), for reports.
    fn friction(&self) -> Option<f64> {
        None
    }
    /// What one entry is, for errors ("state entry", "control", …).
    fn entry(&self) -> &'static str {
        "residual entry"
    }
    /// Checks the residual fits the node (frames, contacts, …).
    fn check(&self, _term: &'static str, _dims: &NodeDims<'_>) -> Result<(), CostError> {
        Ok(())
    }
    /// Writes `r` (its [`Residual::size`] entries).
    fn value(&self, node: &NodeData<'_>, r: &mut [f64]);
    /// Writes the dense Jacobians into `j` (zeroed).
    fn jacobians(&self, node: &NodeData<'_>, j: &mut Jacobians<'_>);
    /// Adds the curvature `Σ g_i ∇²r_i` of a nonlinear residual: its own
    /// part into `d.lxx` (when `d.second_order`), a task-space part as
    /// weights into `d.curvature`. Affine residuals add nothing (default).
    fn add_curvature(&self, _node: &NodeData<'_>, _g: &[f64], _d: &mut CostDerivatives) {}
    /// The structured fast path for a diagonal activation Hessian `h`: adds
    /// `Jᵀ g`, `Jᵀ diag(h) J` and the curvature itself (what the dense path
    /// would add) and returns true; false (the default) uses the dense path.
    fn add_diagonal(
        &self,
        _node: &NodeData<'_>,
        _g: &[f64],
        _h: &[f64],
        _d: &mut CostDerivatives,
    ) -> bool {
        false
    }
}

/// How an activation's Hessian is laid out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HessianKind {
    /// Diagonal: `n` entries.
    Diagonal,
    /// Dense: `n × n`, column-major.
    Dense,
}

/// An activation `a(r)` of a residual (Crocoddyl's
/// `ActivationModelAbstract`). Must not allocate when evaluating.
pub trait Activation: Debug + Send + Sync {
    /// Checks the activation fits a residual of `n` entries (`term` and
    /// `per` name them in errors).
    fn check(&self, _term: &'static str, _per: &'static str, _n: usize) -> Result<(), CostError> {
        Ok(())
    }
    /// The number of entries it is built for, if it fixes one (weights,
    /// bounds): the term then sizes its buffers at construction, so even
    /// an unchecked term never allocates when evaluated.
    fn size_hint(&self) -> Option<usize> {
        None
    }
    /// The layout of [`Activation::derivatives`]'s Hessian.
    fn hessian(&self) -> HessianKind {
        HessianKind::Diagonal
    }
    /// The bounds `(lower, upper)` per entry the activation keeps the
    /// residual within (two-sided barriers; `None` for others), for reports.
    fn bounds(&self) -> Option<(&[f64], &[f64])> {
        None
    }
    /// `a(r)`.
    fn value(&self, r: &[f64]) -> f64;
    /// `a'(r)` into `g` and `a''(r)` into `h` (`n` or `n²` entries, per
    /// [`Activation::hessian`]).
    fn derivatives(&self, r: &[f64], g: &mut [f64], h: &mut [f64]);
    /// The violation of the constraint the activation enforces on `r` (0
    /// when satisfied; plain costs 0).
    fn violation(&self, _r: &[f64]) -> f64 {
        0.0
    }
    /// Whether [`Activation::violation`] can be non-zero (bounds,
    /// barriers); default false (see [`crate::Cost::constrains`]).
    fn constrains(&self) -> bool {
        false
    }
}

/// The weighted square `½ Σ w_i r_i²` (diagonal weights;
/// Crocoddyl's `ActivationModelWeightedQuad`).
#[derive(Clone, Debug, PartialEq)]
pub struct WeightedSquare(pub DVector<f64>);

impl Activation for WeightedSquare {
    fn size_hint(&self) -> Option<usize> {
        Some(self.0.len())
    }
    fn check(&self, term: &'static str, per: &'static str, n: usize) -> Result<(), CostError> {
        check_len(term, "weights", self.0.len(), n, per)?;
        check_entries(term, "weights", self.0.as_slice(), true)
    }
    fn value(&self, r: &[f64]) -> f64 {
        r.iter()
            .enumerate()
            .map(|(i, r)| 0.5 * self.0[i] * r * r)
            .sum()
    }
    fn derivatives(&self, r: &[f64], g: &mut [f64], h: &mut [f64]) {
        for (i, &ri) in r.iter().enumerate() {
            let w = self.0[i];
            g[i] = w * ri;
            h[i] = w;
        }
    }
}

/// A reference (subtracted from a residual): none, one for every node, or
/// one per knot of the phase. `R` is one reference: `Vec<f64>` for a
/// [`CostTerm`]'s (as many entries as its residual), `[f64; 3]` for a task
/// term's point ([`super::TaskTerm`]: a swing foot's path, a CoM that
/// moves with the step).
#[derive(Clone, Debug, Default, PartialEq)]
pub enum Target<R = Vec<f64>> {
    /// No reference (`r` itself is activated).
    #[default]
    None,
    /// The same reference at every node.
    Fixed(R),
    /// Entry `k` at knot `k` (as many entries as the phase has knots).
    PerKnot(Vec<R>),
}

impl<R> Target<R> {
    /// The reference at `knot` (the last entry past the end), if any.
    pub fn at(&self, knot: usize) -> Option<&R> {
        match self {
            Target::None => None,
            Target::Fixed(r) => Some(r),
            Target::PerKnot(v) => v.get(knot.min(v.len().saturating_sub(1))),
        }
    }

    /// Each reference as `S` (e.g. a task point as a residual's `Vec`).
    pub fn map<S>(self, f: impl Fn(R) -> S) -> Target<S> {
        match self {
            Target::None => Target::None,
            Target::Fixed(r) => Target::Fixed(f(r)),
            Target::PerKnot(v) => Target::PerKnot(v.into_iter().map(f).collect()),
        }
    }
}

impl Target {
    fn check(
        &self,
        term: &'static str,
        per: &'static str,
        n: usize,
        knots: usize,
    ) -> Result<(), CostError> {
        let all: &[Vec<f64>] = match self {
            Target::None => return Ok(()),
            Target::Fixed(r) => std::slice::from_ref(r),
            Target::PerKnot(v) => {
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
        for r in all {
            check_len(term, "reference", r.len(), n, per)?;
        }
        for (k, r) in all.iter().enumerate() {
            if let Err(CostError::BadEntry {
                term,
                field,
                index,
                value,
            }) = check_entries(term, "reference", r, false)
            {
                let index = n * k + index;
                return Err(CostError::BadEntry {
                    term,
                    field,
                    index,
                    value,
                });
            }
        }
        Ok(())
    }
}

/// A term's evaluation buffers (sized at construction when the activation
/// fixes the entry count, and when the problem is built, so the solver's
/// iterations never allocate; behind a lock because terms are
/// shared, never contended: the solver is single-threaded).
#[derive(Debug, Default)]
struct Work(Mutex<Buffers>);

#[derive(Clone, Debug, Default)]
struct Buffers {
    r: Vec<f64>,
    g: Vec<f64>,
    h: Vec<f64>,
    jx: DMatrix<f64>,
    ju: DMatrix<f64>,
    jl: DMatrix<f64>,
    /// `H J` of one block (dense activations).
    hj: DMatrix<f64>,
}

impl Buffers {
    /// Sizes for `n` entries at a node of `s` (no-op when they fit).
    fn fit(&mut self, n: usize, s: &Sizes, dense: bool, jacobians: bool) {
        let nh = if dense { n * n } else { n };
        for (v, len) in [(&mut self.r, n), (&mut self.g, n), (&mut self.h, nh)] {
            if v.len() != len {
                v.resize(len, 0.0);
            }
        }
        if jacobians {
            let wide = s.nx.max(s.nu).max(s.nc);
            for (m, cols) in [
                (&mut self.jx, s.nx),
                (&mut self.ju, s.nu),
                (&mut self.jl, s.nc),
                (&mut self.hj, wide),
            ] {
                if m.shape() != (n, cols) {
                    *m = DMatrix::zeros(n, cols);
                }
            }
        }
    }
}

impl Clone for Work {
    fn clone(&self) -> Self {
        Work(Mutex::new(self.lock().clone()))
    }
}

impl Work {
    fn lock(&self) -> std::sync::MutexGuard<'_, Buffers> {
        self.0.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// `ℓ = weight · a(r − r_ref)`: a residual through an activation, with an
/// optional reference, charged at whichever nodes its phase says.
#[derive(Clone, Debug)]
pub struct CostTerm<R, A> {
    /// The term's name (errors).
    pub name: &'static str,
    /// The cost weight (multiplies value and derivatives).
    pub weight: f64,
    /// The residual.
    pub residual: R,
    /// Its activation.
    pub activation: A,
    /// The reference subtracted from the residual.
    pub target: Target,
    work: Work,
}

impl<R: PartialEq, A: PartialEq> PartialEq for CostTerm<R, A> {
    fn eq(&self, o: &Self) -> bool {
        self.name == o.name
            && self.weight == o.weight
            && self.residual == o.residual
            && self.activation == o.activation
            && self.target == o.target
    }
}

impl<R: Residual, A: Activation> CostTerm<R, A> {
    /// `a(r)` with weight 1 and no reference.
    pub fn new(name: &'static str, residual: R, activation: A) -> Self {
        let work = Work::default();
        if let Some(n) = activation.size_hint() {
            let dense = activation.hessian() == HessianKind::Dense;
            let none = Sizes {
                nx: 0,
                nu: 0,
                nc: 0,
                frames: 0,
            };
            work.lock().fit(n, &none, dense, false);
        }
        CostTerm {
            name,
            weight: 1.0,
            residual,
            activation,
            target: Target::None,
            work,
        }
    }

    /// With cost weight `w`.
    pub fn weighted(mut self, w: f64) -> Self {
        self.weight = w;
        self
    }

    /// With reference `target`.
    pub fn with_target(mut self, target: impl Into<Target>) -> Self {
        self.target = target.into();
        self
    }

    /// `r − r_ref` into the buffers; the entry count.
    fn residual_into(&self, node: &NodeData<'_>, b: &mut Buffers, jacobians: bool) -> usize {
        let s = node.sizes();
        let n = self.residual.size(&s);
        let dense = self.activation.hessian() == HessianKind::Dense;
        b.fit(n, &s, dense, jacobians);
        self.residual.value(node, &mut b.r);
        if let Some(t) = self.target.at(node.knot) {
            for (r, t) in b.r.iter_mut().zip(t.iter()) {
                *r -= t;
            }
        }
        n
    }

    /// The dense path: `Jᵀ g`, `Jᵀ H J` per block, then the curvature.
    fn add_dense(&self, node: &NodeData<'_>, b: &mut Buffers, d: &mut CostDerivatives) {
        for m in [&mut b.jx, &mut b.ju, &mut b.jl] {
            m.fill(0.0);
        }
        self.residual.jacobians(
            node,
            &mut Jacobians {
                x: &mut b.jx,
                u: &mut b.ju,
                lambda: &mut b.jl,
            },
        );
        let gv = nalgebra::DVectorView::from_slice(&b.g, b.g.len());
        d.lx.gemv_tr(1.0, &b.jx, &gv, 1.0);
        d.lu.gemv_tr(1.0, &b.ju, &gv, 1.0);
        d.ll.gemv_tr(1.0, &b.jl, &gv, 1.0);
        let dense = self.activation.hessian() == HessianKind::Dense;
        let Buffers {
            h, jx, ju, jl, hj, ..
        } = b;
        gauss_newton(h, dense, jx, jx, hj, &mut d.lxx);
        gauss_newton(h, dense, ju, jx, hj, &mut d.lux);
        gauss_newton(h, dense, ju, ju, hj, &mut d.luu);
        gauss_newton(h, dense, jl, jl, hj, &mut d.lll);
        self.residual.add_curvature(node, &b.g, d);
    }
}

/// `out += Jaᵀ H Jb` for the activation Hessian `h` (diagonal: rows with
/// zero curvature and zero Jacobian entries skipped).
fn gauss_newton(
    h: &[f64],
    dense: bool,
    ja: &DMatrix<f64>,
    jb: &DMatrix<f64>,
    hj: &mut DMatrix<f64>,
    out: &mut DMatrix<f64>,
) {
    let (n, na, nb) = (ja.nrows(), ja.ncols(), jb.ncols());
    if na == 0 || nb == 0 {
        return;
    }
    if dense {
        let hm = nalgebra::DMatrixView::from_slice(h, n, n);
        let mut t = hj.columns_mut(0, nb);
        t.gemm(1.0, &hm, jb, 0.0);
        out.gemm_tr(1.0, ja, &t, 1.0);
        return;
    }
    for (i, &hi) in h.iter().enumerate() {
        if hi == 0.0 {
            continue;
        }
        for a in 0..na {
            let jia = ja[(i, a)];
            if jia == 0.0 {
                continue;
            }
            for b in 0..nb {
                out[(a, b)] += hi * jia * jb[(i, b)];
            }
        }
    }
}

impl<R: Residual, A: Activation> Cost for CostTerm<R, A> {
    fn name(&self) -> &'static str {
        self.name
    }
    fn reads(&self) -> Reads {
        self.residual.reads()
    }
    fn value(&self, node: &NodeData<'_>) -> f64 {
        let mut b = self.work.lock();
        self.residual_into(node, &mut b, false);
        self.weight * self.activation.value(&b.r)
    }
    fn add_derivatives(&self, node: &NodeData<'_>, d: &mut CostDerivatives) {
        let mut guard = self.work.lock();
        let b = &mut *guard;
        let diagonal = self.activation.hessian() == HessianKind::Diagonal;
        self.residual_into(node, b, !diagonal);
        self.activation.derivatives(&b.r, &mut b.g, &mut b.h);
        if self.weight != 1.0 {
            let w = self.weight;
            b.g.iter_mut().chain(b.h.iter_mut()).for_each(|v| *v *= w);
        }
        if diagonal && self.residual.add_diagonal(node, &b.g, &b.h, d) {
            return;
        }
        let s = node.sizes();
        b.fit(b.r.len(), &s, !diagonal, true);
        self.add_dense(node, b, d);
    }
    fn violation(&self, node: &NodeData<'_>) -> f64 {
        let mut b = self.work.lock();
        self.residual_into(node, &mut b, false);
        self.activation.violation(&b.r)
    }
    fn constrains(&self) -> bool {
        self.activation.constrains()
    }
    fn friction(&self) -> Option<f64> {
        self.residual.friction()
    }
    fn torque_limits(&self) -> Option<(&[f64], &[f64])> {
        let r = self.residual.reads();
        let controls_only = r.control && !r.force && !r.kinematics;
        controls_only.then(|| self.activation.bounds()).flatten()
    }
    fn check(&self, dims: &NodeDims<'_>) -> Result<(), CostError> {
        let term = self.name;
        self.residual.check(term, dims)?;
        if !(self.weight.is_finite() && self.weight >= 0.0) {
            return Err(CostError::BadEntry {
                term,
                field: "weight",
                index: 0,
                value: self.weight,
            });
        }
        let s = dims.sizes();
        let n = self.residual.size(&s);
        let per = self.residual.entry();
        self.target.check(term, per, n, dims.knots)?;
        self.activation.check(term, per, n)?;
        let dense = self.activation.hessian() == HessianKind::Dense;
        self.work.lock().fit(n, &s, dense, true);
        Ok(())
    }
}
