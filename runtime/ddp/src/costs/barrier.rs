//! The inequality constraints of the seed paper's eq. 6d through HSDDP's
//! relaxed log barrier: the activations [`RelaxedBarrier`] (`z ≥ 0` per
//! entry) and [`RelaxedBounds`] (`lower ≤ r ≤ upper`), the residual
//! [`FrictionFaces`] (the linearized friction cone's faces), and their
//! terms [`TorqueLimits`] and [`FrictionCone`].

use super::{
    Activation, CostDerivatives, CostError, CostTerm, IntoCost, Jacobians, NodeData, NodeDims,
    Reads, Residual, Select, Selector, Sizes, check_len,
};
use nalgebra::DVector;
use rbdgen_runtime::Axes;

/// The relaxed logarithmic barrier of HSDDP for a constraint `z ≥ 0`:
/// `w (-ln z)` for `z > δ`, and below `δ` the quadratic
/// `w (½ [((z - 2δ)/δ)² - 1] - ln δ)` that continues it with matching value,
/// slope and curvature, so it is defined (and finite) for every `z`. As an
/// activation, the same function of every entry.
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

    fn check_params(&self, term: &'static str) -> Result<(), CostError> {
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

impl Activation for RelaxedBarrier {
    fn check(&self, term: &'static str, _per: &'static str, _n: usize) -> Result<(), CostError> {
        self.check_params(term)
    }
    fn value(&self, r: &[f64]) -> f64 {
        r.iter().map(|&z| self.eval(z).0).sum()
    }
    fn derivatives(&self, r: &[f64], g: &mut [f64], h: &mut [f64]) {
        for (i, &z) in r.iter().enumerate() {
            (_, g[i], h[i]) = self.eval(z);
        }
    }
    fn violation(&self, r: &[f64]) -> f64 {
        r.iter().fold(0.0, |v: f64, &z| v.max(-z))
    }
    fn constrains(&self) -> bool {
        true
    }
}

/// Bounds `lower_i ≤ r_i ≤ upper_i` as a relaxed barrier on each side:
/// `B(upper_i − r_i) + B(r_i − lower_i)` per entry.
#[derive(Clone, Debug, PartialEq)]
pub struct RelaxedBounds {
    /// Lower bounds, one per entry.
    pub lower: DVector<f64>,
    /// Upper bounds, one per entry.
    pub upper: DVector<f64>,
    /// The barrier on each side.
    pub barrier: RelaxedBarrier,
}

impl Activation for RelaxedBounds {
    fn bounds(&self) -> Option<(&[f64], &[f64])> {
        Some((self.lower.as_slice(), self.upper.as_slice()))
    }
    fn size_hint(&self) -> Option<usize> {
        Some(self.lower.len())
    }
    fn check(&self, term: &'static str, per: &'static str, n: usize) -> Result<(), CostError> {
        check_len(term, "lower", self.lower.len(), n, per)?;
        check_len(term, "upper", self.upper.len(), n, per)?;
        if let Some(i) = (0..n).find(|&i| {
            let (lo, hi) = (self.lower[i], self.upper[i]);
            lo >= hi || lo.is_nan() || hi.is_nan()
        }) {
            return Err(CostError::InvertedLimits {
                control: i,
                lower: self.lower[i],
                upper: self.upper[i],
            });
        }
        self.barrier.check_params(term)
    }
    fn value(&self, r: &[f64]) -> f64 {
        r.iter()
            .enumerate()
            .map(|(i, ri)| {
                self.barrier.eval(self.upper[i] - ri).0 + self.barrier.eval(ri - self.lower[i]).0
            })
            .sum()
    }
    fn derivatives(&self, r: &[f64], g: &mut [f64], h: &mut [f64]) {
        for (i, ri) in r.iter().enumerate() {
            let (_, g1, h1) = self.barrier.eval(self.upper[i] - ri);
            let (_, g2, h2) = self.barrier.eval(ri - self.lower[i]);
            g[i] = -g1 + g2;
            h[i] = h1 + h2;
        }
    }
    fn violation(&self, r: &[f64]) -> f64 {
        r.iter()
            .enumerate()
            .map(|(i, ri)| (ri - self.upper[i]).max(self.lower[i] - ri).max(0.0))
            .fold(0.0, f64::max)
    }
    fn constrains(&self) -> bool {
        true
    }
}

/// Torque limits `lower ≤ u ≤ upper` as relaxed barriers: [`Select`] of
/// the controls × [`RelaxedBounds`].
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

    /// The term it stands for.
    pub fn term(self) -> CostTerm<Select, RelaxedBounds> {
        let bounds = RelaxedBounds {
            lower: self.lower,
            upper: self.upper,
            barrier: self.barrier,
        };
        CostTerm::new("torque limits", Select(Selector::Control), bounds)
    }
}

impl IntoCost for TorqueLimits {
    fn into_cost(self) -> Box<dyn super::Cost> {
        Box::new(self.term())
    }
}

/// The faces of the linearized friction cone of every active contact
/// (rows of `λ` in the mode's order): `λ_z` (unilateral) and `μ λ_z ± λ_t`
/// for each tangential axis `t` the contact constrains (the friction
/// pyramid, inside the true cone in 3D); contacts without a `z` row are
/// skipped. Each face is a sparse row, so the fast path adds 2 × 2 blocks.
#[derive(Clone, Debug, PartialEq)]
pub struct FrictionFaces {
    /// Friction coefficient `μ`.
    pub mu: f64,
    /// The mode's contacts (their axes), in row order.
    pub contacts: Vec<Axes>,
}

impl FrictionFaces {
    /// Calls `f(row of λ_z, row of a tangential axis or None, sign)` for
    /// every face.
    fn faces(&self, mut f: impl FnMut(usize, Option<usize>, f64)) {
        let mut row0 = 0;
        for axes in &self.contacts {
            let z = axes.indices().position(|a| a == 2).map(|k| row0 + k);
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

/// `Ok` if the term was built for the mode's contacts.
pub(super) fn check_contacts(built: &[Axes], mode: &[Axes]) -> Result<(), CostError> {
    if built == mode {
        return Ok(());
    }
    let names = |c: &[Axes]| format!("{:?}", c.iter().map(|a| a.as_str()).collect::<Vec<_>>());
    Err(CostError::ContactMismatch {
        built: names(built),
        mode: names(mode),
    })
}

impl Residual for FrictionFaces {
    fn friction(&self) -> Option<f64> {
        Some(self.mu)
    }
    fn size(&self, _s: &Sizes) -> usize {
        let mut n = 0;
        self.faces(|_, _, _| n += 1);
        n
    }
    fn reads(&self) -> Reads {
        Reads::FORCE
    }
    fn entry(&self) -> &'static str {
        "face of the friction cones"
    }
    fn check(&self, _term: &'static str, dims: &NodeDims<'_>) -> Result<(), CostError> {
        check_contacts(&self.contacts, dims.contacts)?;
        if !(self.mu > 0.0 && self.mu.is_finite()) {
            return Err(CostError::BadFriction { mu: self.mu });
        }
        Ok(())
    }
    fn value(&self, node: &NodeData<'_>, r: &mut [f64]) {
        let mut j = 0;
        self.faces(|z, t, s| {
            r[j] = self.face_value(node.lambda, z, t, s);
            j += 1;
        });
    }
    fn jacobians(&self, _node: &NodeData<'_>, jac: &mut Jacobians<'_>) {
        let mut j = 0;
        self.faces(|z, t, s| {
            match t {
                None => jac.lambda[(j, z)] = 1.0,
                Some(t) => {
                    jac.lambda[(j, z)] = self.mu;
                    jac.lambda[(j, t)] = s;
                }
            }
            j += 1;
        });
    }
    fn add_diagonal(
        &self,
        _node: &NodeData<'_>,
        gs: &[f64],
        hs: &[f64],
        d: &mut CostDerivatives,
    ) -> bool {
        let mut j = 0;
        self.faces(|z, t, s| {
            let (g, h) = (gs[j], hs[j]);
            j += 1;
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
        true
    }
}

/// Unilateral contact forces and the linearized friction cone of every
/// active contact as relaxed barriers: [`FrictionFaces`] ×
/// [`RelaxedBarrier`] (`λ_z ≥ 0`, `μ λ_z ± λ_t ≥ 0`).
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

    /// The term it stands for.
    pub fn term(self) -> CostTerm<FrictionFaces, RelaxedBarrier> {
        let faces = FrictionFaces {
            mu: self.mu,
            contacts: self.contacts,
        };
        CostTerm::new("friction cone", faces, self.barrier)
    }
}

impl IntoCost for FrictionCone {
    fn into_cost(self) -> Box<dyn super::Cost> {
        Box::new(self.term())
    }
}
