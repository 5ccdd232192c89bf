//! Costs and inequality constraints of a hybrid shooting problem.
//!
//! A phase's running cost is `ℓ(x, u, λ)`, integrated by the solver: node
//! `k` contributes `h ℓ(x_k, u_k, λ_k)`, where `λ_k` are the contact forces
//! of the phase's contact mode (rows in the mode's contact-then-axis order).
//! A phase's terminal cost `Φ(x)` is charged at the state that ends the
//! phase (before the next touchdown).
//!
//! Users write their own terms by implementing [`RunningCost`] or
//! [`TerminalCost`] (value and exact first and second derivatives, added
//! into [`CostDerivatives`]). Ready-made terms: [`StateCost`] (tracking, also
//! terminal), [`ControlCost`] (effort), [`ForceCost`] (contact-force
//! tracking), and the inequality constraints of the seed paper's eq. 6d as
//! relaxed log barriers (HSDDP's treatment): [`TorqueLimits`] and
//! [`FrictionCone`] (unilateral force plus the linearized friction pyramid).
//! [`CostSum`] adds terms. Switching constraints (a landing foot at ground
//! height at touchdown) need the robot's kinematics and live in the solver
//! (augmented Lagrangian, see `crate::ddp`).
//!
//! Cross terms between `λ` and `(x, u)` are not part of the interface: a cost
//! may couple `x` and `u`, and `λ` with itself.

use crate::robot::Axes;
use nalgebra::{DMatrix, DVector};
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
        self.lx.fill(0.0);
        self.lu.fill(0.0);
        self.ll.fill(0.0);
        self.lxx.fill(0.0);
        self.lux.fill(0.0);
        self.luu.fill(0.0);
        self.lll.fill(0.0);
    }

    /// Multiplies every entry by `s`.
    pub fn scale(&mut self, s: f64) {
        self.lx *= s;
        self.lu *= s;
        self.ll *= s;
        self.lxx *= s;
        self.lux *= s;
        self.luu *= s;
        self.lll *= s;
    }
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
    /// mode's contacts): a message naming the mismatch.
    fn check(&self, _nx: usize, _nu: usize, _contacts: &[Axes]) -> Result<(), String> {
        Ok(())
    }
}

/// A terminal cost term `Φ(x)`. Must not allocate.
pub trait TerminalCost: Debug + Send + Sync {
    /// The value.
    fn value(&self, x: &[f64]) -> f64;
    /// Adds `Φ_x` into `dx` and `Φ_xx` into `dxx`.
    fn add_derivatives(&self, x: &[f64], dx: &mut DVector<f64>, dxx: &mut DMatrix<f64>);
    /// Checks the state size.
    fn check(&self, _nx: usize) -> Result<(), String> {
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
    fn check(&self, nx: usize, nu: usize, contacts: &[Axes]) -> Result<(), String> {
        self.0.iter().try_for_each(|t| t.check(nx, nu, contacts))
    }
}

fn check_len(what: &str, field: &str, got: usize, want: usize) -> Result<(), String> {
    if got == want {
        Ok(())
    } else {
        Err(format!(
            "{what}: `{field}` has {got} entries, the phase needs {want}"
        ))
    }
}

/// `½ Σ w_i (x_i - x_ref,i)²`: state tracking (running or terminal).
#[derive(Clone, Debug, PartialEq)]
pub struct StateCost {
    /// Reference state.
    pub x_ref: DVector<f64>,
    /// Diagonal weights.
    pub w: DVector<f64>,
}

impl StateCost {
    /// Tracking of `x_ref` with diagonal weights `w`.
    pub fn new(x_ref: &[f64], w: &[f64]) -> Self {
        StateCost {
            x_ref: DVector::from_column_slice(x_ref),
            w: DVector::from_column_slice(w),
        }
    }

    fn eval(&self, x: &[f64]) -> f64 {
        x.iter()
            .zip(self.x_ref.iter().zip(self.w.iter()))
            .map(|(x, (r, w))| 0.5 * w * (x - r) * (x - r))
            .sum()
    }
}

impl RunningCost for StateCost {
    fn value(&self, x: &[f64], _u: &[f64], _lambda: &[f64]) -> f64 {
        self.eval(x)
    }
    fn add_derivatives(&self, x: &[f64], _u: &[f64], _l: &[f64], d: &mut CostDerivatives) {
        TerminalCost::add_derivatives(self, x, &mut d.lx, &mut d.lxx);
    }
    fn check(&self, nx: usize, _nu: usize, _c: &[Axes]) -> Result<(), String> {
        TerminalCost::check(self, nx)
    }
}

impl TerminalCost for StateCost {
    fn value(&self, x: &[f64]) -> f64 {
        self.eval(x)
    }
    fn add_derivatives(&self, x: &[f64], dx: &mut DVector<f64>, dxx: &mut DMatrix<f64>) {
        for (i, xi) in x.iter().enumerate() {
            dx[i] += self.w[i] * (xi - self.x_ref[i]);
            dxx[(i, i)] += self.w[i];
        }
    }
    fn check(&self, nx: usize) -> Result<(), String> {
        check_len("state cost", "x_ref", self.x_ref.len(), nx)?;
        check_len("state cost", "w", self.w.len(), nx)
    }
}

/// `½ Σ w_i (u_i - u_ref,i)²`: control effort.
#[derive(Clone, Debug, PartialEq)]
pub struct ControlCost {
    /// Reference control.
    pub u_ref: DVector<f64>,
    /// Diagonal weights.
    pub w: DVector<f64>,
}

impl ControlCost {
    /// Effort about `u_ref` with diagonal weights `w`.
    pub fn new(u_ref: &[f64], w: &[f64]) -> Self {
        ControlCost {
            u_ref: DVector::from_column_slice(u_ref),
            w: DVector::from_column_slice(w),
        }
    }
}

impl RunningCost for ControlCost {
    fn value(&self, _x: &[f64], u: &[f64], _l: &[f64]) -> f64 {
        u.iter()
            .zip(self.u_ref.iter().zip(self.w.iter()))
            .map(|(u, (r, w))| 0.5 * w * (u - r) * (u - r))
            .sum()
    }
    fn add_derivatives(&self, _x: &[f64], u: &[f64], _l: &[f64], d: &mut CostDerivatives) {
        for (i, ui) in u.iter().enumerate() {
            d.lu[i] += self.w[i] * (ui - self.u_ref[i]);
            d.luu[(i, i)] += self.w[i];
        }
    }
    fn check(&self, _nx: usize, nu: usize, _c: &[Axes]) -> Result<(), String> {
        check_len("control cost", "u_ref", self.u_ref.len(), nu)?;
        check_len("control cost", "w", self.w.len(), nu)
    }
}

/// `½ Σ w_k (λ_k - λ_ref,k)²`: contact-force tracking.
#[derive(Clone, Debug, PartialEq)]
pub struct ForceCost {
    /// Reference forces (the mode's rows).
    pub lambda_ref: DVector<f64>,
    /// Diagonal weights.
    pub w: DVector<f64>,
}

impl ForceCost {
    /// Tracking of `lambda_ref` with diagonal weights `w`.
    pub fn new(lambda_ref: &[f64], w: &[f64]) -> Self {
        ForceCost {
            lambda_ref: DVector::from_column_slice(lambda_ref),
            w: DVector::from_column_slice(w),
        }
    }
}

impl RunningCost for ForceCost {
    fn value(&self, _x: &[f64], _u: &[f64], l: &[f64]) -> f64 {
        l.iter()
            .zip(self.lambda_ref.iter().zip(self.w.iter()))
            .map(|(l, (r, w))| 0.5 * w * (l - r) * (l - r))
            .sum()
    }
    fn add_derivatives(&self, _x: &[f64], _u: &[f64], l: &[f64], d: &mut CostDerivatives) {
        for (k, lk) in l.iter().enumerate() {
            d.ll[k] += self.w[k] * (lk - self.lambda_ref[k]);
            d.lll[(k, k)] += self.w[k];
        }
    }
    fn check(&self, _nx: usize, _nu: usize, c: &[Axes]) -> Result<(), String> {
        let rows = c.iter().map(|a| a.count()).sum();
        check_len("force cost", "lambda_ref", self.lambda_ref.len(), rows)?;
        check_len("force cost", "w", self.w.len(), rows)
    }
}

/// The relaxed logarithmic barrier of HSDDP for a constraint `z ≥ 0`:
/// `w (-ln z)` for `z > δ`, and below `δ` the quadratic
/// `w (½ [((z - 2δ)/δ)² - 1] - ln δ)` that continues it with matching value,
/// slope and curvature, so it is defined (and finite) for every `z`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RelaxedBarrier {
    /// Weight `w > 0`.
    pub weight: f64,
    /// Relaxation threshold `δ > 0`.
    pub delta: f64,
}

impl RelaxedBarrier {
    /// Value, first and second derivative at `z`.
    pub fn eval(&self, z: f64) -> (f64, f64, f64) {
        let (w, d) = (self.weight, self.delta);
        if z > d {
            (-w * z.ln(), -w / z, w / (z * z))
        } else {
            let t = (z - 2.0 * d) / d;
            (w * (0.5 * (t * t - 1.0) - d.ln()), w * t / d, w / (d * d))
        }
    }

    fn check(&self, what: &str) -> Result<(), String> {
        if self.weight > 0.0
            && self.delta > 0.0
            && self.weight.is_finite()
            && self.delta.is_finite()
        {
            Ok(())
        } else {
            Err(format!(
                "{what}: barrier weight and delta must be finite and positive (got {} and {})",
                self.weight, self.delta
            ))
        }
    }
}

/// Torque limits `lower ≤ u ≤ upper` as relaxed barriers.
#[derive(Clone, Debug, PartialEq)]
pub struct TorqueLimits {
    /// Lower limits, one per control.
    pub lower: DVector<f64>,
    /// Upper limits, one per control.
    pub upper: DVector<f64>,
    /// The barrier on each side.
    pub barrier: RelaxedBarrier,
}

impl TorqueLimits {
    /// `|u_i| ≤ limit` for `nu` controls.
    pub fn symmetric(nu: usize, limit: f64, barrier: RelaxedBarrier) -> Self {
        TorqueLimits {
            lower: DVector::from_element(nu, -limit),
            upper: DVector::from_element(nu, limit),
            barrier,
        }
    }
}

impl RunningCost for TorqueLimits {
    fn value(&self, _x: &[f64], u: &[f64], _l: &[f64]) -> f64 {
        u.iter()
            .enumerate()
            .map(|(i, ui)| {
                self.barrier.eval(self.upper[i] - ui).0 + self.barrier.eval(ui - self.lower[i]).0
            })
            .sum()
    }
    fn add_derivatives(&self, _x: &[f64], u: &[f64], _l: &[f64], d: &mut CostDerivatives) {
        for (i, ui) in u.iter().enumerate() {
            let (_, g1, h1) = self.barrier.eval(self.upper[i] - ui);
            let (_, g2, h2) = self.barrier.eval(ui - self.lower[i]);
            d.lu[i] += -g1 + g2;
            d.luu[(i, i)] += h1 + h2;
        }
    }
    fn violation(&self, _x: &[f64], u: &[f64], _l: &[f64]) -> f64 {
        u.iter()
            .enumerate()
            .map(|(i, ui)| (ui - self.upper[i]).max(self.lower[i] - ui).max(0.0))
            .fold(0.0, f64::max)
    }
    fn check(&self, _nx: usize, nu: usize, _c: &[Axes]) -> Result<(), String> {
        check_len("torque limits", "lower", self.lower.len(), nu)?;
        check_len("torque limits", "upper", self.upper.len(), nu)?;
        if let Some(i) = (0..nu).find(|&i| self.lower[i] >= self.upper[i]) {
            return Err(format!(
                "torque limits: control {i} has lower {} ≥ upper {}",
                self.lower[i], self.upper[i]
            ));
        }
        self.barrier.check("torque limits")
    }
}

/// Unilateral contact forces and the linearized friction cone of every
/// active contact, as relaxed barriers: `λ_z ≥ 0` and `μ λ_z ± λ_t ≥ 0` for
/// each tangential axis `t` the contact constrains (the friction pyramid,
/// inside the true cone in 3D). Contacts without a `z` row are skipped.
#[derive(Clone, Debug, PartialEq)]
pub struct FrictionCone {
    /// Friction coefficient `μ`.
    pub mu: f64,
    /// The mode's contacts (their axes), in row order.
    pub contacts: Vec<Axes>,
    /// The barrier on each face.
    pub barrier: RelaxedBarrier,
}

impl FrictionCone {
    /// For contacts with `axes`, friction coefficient `mu`.
    pub fn new(mu: f64, contacts: &[Axes], barrier: RelaxedBarrier) -> Self {
        FrictionCone {
            mu,
            contacts: contacts.to_vec(),
            barrier,
        }
    }

    /// Calls `f(row of λ_z, row of a tangential axis or None, sign)` for
    /// every face.
    fn faces(&self, mut f: impl FnMut(usize, Option<usize>, f64)) {
        let mut row0 = 0;
        for axes in &self.contacts {
            let mut z = None;
            for (k, ax) in axes.indices().enumerate() {
                if ax == 2 {
                    z = Some(row0 + k);
                }
            }
            if let Some(z) = z {
                f(z, None, 1.0);
                for (k, ax) in axes.indices().enumerate() {
                    if ax != 2 {
                        f(z, Some(row0 + k), 1.0);
                        f(z, Some(row0 + k), -1.0);
                    }
                }
            }
            row0 += axes.count();
        }
    }

    fn face_value(&self, l: &[f64], z: usize, t: Option<usize>, s: f64) -> f64 {
        match t {
            None => l[z],
            Some(t) => self.mu * l[z] + s * l[t],
        }
    }
}

impl RunningCost for FrictionCone {
    fn value(&self, _x: &[f64], _u: &[f64], l: &[f64]) -> f64 {
        let mut v = 0.0;
        self.faces(|z, t, s| v += self.barrier.eval(self.face_value(l, z, t, s)).0);
        v
    }
    fn add_derivatives(&self, _x: &[f64], _u: &[f64], l: &[f64], d: &mut CostDerivatives) {
        self.faces(|z, t, s| {
            let (_, g, h) = self.barrier.eval(self.face_value(l, z, t, s));
            match t {
                None => {
                    d.ll[z] += g;
                    d.lll[(z, z)] += h;
                }
                Some(t) => {
                    let (a, b) = (self.mu, s);
                    d.ll[z] += g * a;
                    d.ll[t] += g * b;
                    d.lll[(z, z)] += h * a * a;
                    d.lll[(t, t)] += h * b * b;
                    d.lll[(z, t)] += h * a * b;
                    d.lll[(t, z)] += h * a * b;
                }
            }
        });
    }
    fn violation(&self, _x: &[f64], _u: &[f64], l: &[f64]) -> f64 {
        let mut v: f64 = 0.0;
        self.faces(|z, t, s| v = v.max(-self.face_value(l, z, t, s)));
        v
    }
    fn check(&self, _nx: usize, _nu: usize, c: &[Axes]) -> Result<(), String> {
        if c != self.contacts.as_slice() {
            return Err(format!(
                "friction cone: built for contacts with axes {:?}, the phase's mode has {:?}",
                self.contacts.iter().map(|a| a.as_str()).collect::<Vec<_>>(),
                c.iter().map(|a| a.as_str()).collect::<Vec<_>>()
            ));
        }
        if !(self.mu > 0.0 && self.mu.is_finite()) {
            return Err(format!(
                "friction cone: the friction coefficient must be positive (got {})",
                self.mu
            ));
        }
        self.barrier.check("friction cone")
    }
}
