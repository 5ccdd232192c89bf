//! The inequality constraints of the seed paper's eq. 6d as residuals
//! activated by the [`RelaxedBarrier`] (HSDDP's treatment): torque limits
//! and the linearized friction cone.

use super::{Activation, CostDerivatives, CostError, RunningCost, check_len};
use nalgebra::DVector;
use rbdgen_runtime::Axes;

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

    fn check(&self, term: &'static str) -> Result<(), CostError> {
        if self.weight > 0.0
            && self.delta > 0.0
            && self.weight.is_finite()
            && self.delta.is_finite()
        {
            Ok(())
        } else {
            Err(CostError::BadBarrier {
                term,
                weight: self.weight,
                delta: self.delta,
            })
        }
    }
}

/// The barrier as an activation (the same function for every entry).
impl Activation for RelaxedBarrier {
    fn eval(&self, _i: usize, z: f64) -> (f64, f64, f64) {
        RelaxedBarrier::eval(self, z)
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
    fn check(&self, _nx: usize, nu: usize, _c: &[Axes]) -> Result<(), CostError> {
        check_len("torque limits", "lower", self.lower.len(), nu, "control")?;
        check_len("torque limits", "upper", self.upper.len(), nu, "control")?;
        if let Some(i) = (0..nu).find(|&i| {
            let (lo, hi) = (self.lower[i], self.upper[i]);
            lo >= hi || lo.is_nan() || hi.is_nan()
        }) {
            return Err(CostError::InvertedLimits {
                control: i,
                lower: self.lower[i],
                upper: self.upper[i],
            });
        }
        self.barrier.check("torque limits")
    }
    fn torque_limits(&self) -> Option<(&[f64], &[f64])> {
        Some((self.lower.as_slice(), self.upper.as_slice()))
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
    fn check(&self, _nx: usize, _nu: usize, c: &[Axes]) -> Result<(), CostError> {
        if c != self.contacts.as_slice() {
            return Err(CostError::ContactMismatch {
                built: format!(
                    "{:?}",
                    self.contacts.iter().map(|a| a.as_str()).collect::<Vec<_>>()
                ),
                mode: format!("{:?}", c.iter().map(|a| a.as_str()).collect::<Vec<_>>()),
            });
        }
        if !(self.mu > 0.0 && self.mu.is_finite()) {
            return Err(CostError::BadFriction { mu: self.mu });
        }
        self.barrier.check("friction cone")
    }
    fn friction(&self) -> Option<f64> {
        Some(self.mu)
    }
}
