//! Crocoddyl's bound activation and the linearized friction cone it
//! activates: [`QuadraticBarrier`] (`ActivationModelQuadraticBarrier`) and
//! [`LinearFrictionCone`] ([`ConeFacets`], Crocoddyl's
//! `ResidualModelContactFrictionCone` on a `FrictionCone` with
//! `inner_appr = true`, activated by that barrier with upper bound 0).

use super::barrier::check_contacts;
use super::{
    Activation, CostDerivatives, CostError, CostTerm, IntoCost, Jacobians, NodeData, NodeDims,
    Reads, Residual, Sizes, check_len,
};
use nalgebra::DVector;
use rbdgen_runtime::Axes;

/// Crocoddyl's `ActivationModelQuadraticBarrier`: bounds `lb ≤ r ≤ ub` per
/// residual entry, value `½ w_i (min(r_i − lb_i, 0)² + max(r_i − ub_i, 0)²)`,
/// zero inside the bounds. The gradient is exact; the second derivative is
/// the piecewise-constant `w_i` outside the bounds and 0 inside (exact away
/// from the kinks, as Crocoddyl's `Arr`). An infinite bound (`lb_i = −∞`,
/// `ub_i = +∞`) means no bound on that side and contributes zero.
#[derive(Clone, Debug, PartialEq)]
pub struct QuadraticBarrier {
    /// Lower bounds `lb` (Crocoddyl's `ActivationBounds::lb`), `−∞` for none.
    pub lower: DVector<f64>,
    /// Upper bounds `ub` (Crocoddyl's `ActivationBounds::ub`), `+∞` for none.
    pub upper: DVector<f64>,
    /// Weights `w ≥ 0`, one per entry.
    pub weights: DVector<f64>,
}

impl QuadraticBarrier {
    /// Bounds `lower ≤ r ≤ upper` with weights `weights`, checked by
    /// [`QuadraticBarrier::check`] against their own length.
    pub fn new(lower: &[f64], upper: &[f64], weights: &[f64]) -> Result<Self, CostError> {
        let b = QuadraticBarrier {
            lower: DVector::from_column_slice(lower),
            upper: DVector::from_column_slice(upper),
            weights: DVector::from_column_slice(weights),
        };
        b.check(lower.len())?;
        Ok(b)
    }

    /// Checks an activation of `n` residual entries: three vectors of length
    /// `n`, no NaN, `lb_i ≤ ub_i`, `lb_i < +∞`, `ub_i > −∞`, weights finite
    /// and non-negative.
    pub fn check(&self, n: usize) -> Result<(), CostError> {
        self.check_as("quadratic barrier", "residual entry", n)
    }

    fn check_as(&self, term: &'static str, per: &'static str, n: usize) -> Result<(), CostError> {
        check_len(term, "lower", self.lower.len(), n, per)?;
        check_len(term, "upper", self.upper.len(), n, per)?;
        check_len(term, "weights", self.weights.len(), n, per)?;
        for i in 0..n {
            let (lo, hi) = (self.lower[i], self.upper[i]);
            let ok = lo <= hi && lo < f64::INFINITY && hi > f64::NEG_INFINITY;
            if !ok {
                return Err(CostError::BadBounds {
                    term,
                    index: i,
                    lower: lo,
                    upper: hi,
                });
            }
            let w = self.weights[i];
            if !(w.is_finite() && w >= 0.0) {
                return Err(CostError::BadEntry {
                    term,
                    field: "weights",
                    index: i,
                    value: w,
                });
            }
        }
        Ok(())
    }

    /// Entry `i`'s `(a, a', a'')` at `r`; an index past the bounds has none
    /// (value and derivatives 0).
    pub fn eval(&self, i: usize, r: f64) -> (f64, f64, f64) {
        let (Some(&lo), Some(&hi), Some(&w)) =
            (self.lower.get(i), self.upper.get(i), self.weights.get(i))
        else {
            return (0.0, 0.0, 0.0);
        };
        let e = if r < lo {
            r - lo
        } else if r > hi {
            r - hi
        } else {
            return (0.0, 0.0, 0.0);
        };
        (0.5 * w * e * e, w * e, w)
    }
}

/// `½ w (min(r − lb, 0)² + max(r − ub, 0)²)` entry by entry.
impl Activation for QuadraticBarrier {
    fn size_hint(&self) -> Option<usize> {
        Some(self.lower.len())
    }
    fn check(&self, term: &'static str, per: &'static str, n: usize) -> Result<(), CostError> {
        self.check_as(term, per, n)
    }
    fn value(&self, r: &[f64]) -> f64 {
        r.iter()
            .enumerate()
            .map(|(i, &ri)| self.eval(i, ri).0)
            .sum()
    }
    fn derivatives(&self, r: &[f64], g: &mut [f64], h: &mut [f64]) {
        for (i, &ri) in r.iter().enumerate() {
            (_, g[i], h[i]) = self.eval(i, ri);
        }
    }
    fn violation(&self, r: &[f64]) -> f64 {
        let (lo, hi) = (&self.lower, &self.upper);
        r.iter()
            .enumerate()
            .map(|(i, &ri)| (lo[i] - ri).max(ri - hi[i]).max(0.0))
            .fold(0.0, f64::max)
    }
    fn constrains(&self) -> bool {
        true
    }
}

/// The facet rows `A λ` of Crocoddyl's linearized friction cone
/// (`ResidualModelContactFrictionCone`, world z normal) on every active
/// contact's force. A contact with axes `xyz` gives the 4 facets with rows
/// `[±1, 0, −μ'] λ`, `[0, ±1, −μ'] λ` (`μ' = μ/√2`, the inner pyramid, unless
/// `inner` is false); a contact with one tangential axis (`xz`, `yz`) the 2
/// facets `±λ_t − μ λ_z` (exact in the plane); with `unilateral`, one more
/// row `−λ_z`. Contacts without a `z` row are skipped. Rows are in contact
/// order, then `+x, −x, +y, −y` (the axes the contact has), then the
/// unilateral row. Sparse rows: the fast path adds 2 × 2 blocks.
#[derive(Clone, Debug, PartialEq)]
pub struct ConeFacets {
    /// Friction coefficient `μ`.
    pub mu: f64,
    /// The mode's contacts (their axes), in row order.
    pub contacts: Vec<Axes>,
    /// Whether each cone has the unilateral row `−λ_z`.
    pub unilateral: bool,
    /// The inner pyramid (`μ/√2` on 3D contacts) or facets at `μ` itself.
    pub inner: bool,
}

impl ConeFacets {
    /// Calls `f(facet, row of λ_z, tangential row and its sign or None, μ
    /// of the facet)` for every facet row `a_zλ_z + a_tλ_t` (`a_z = −μ`,
    /// `a_t = ±1`; the unilateral row has `a_z = −1` and no `t`).
    fn facets(&self, mut f: impl FnMut(usize, usize, Option<(usize, f64)>, f64)) {
        let (mut row0, mut j) = (0, 0);
        for axes in &self.contacts {
            let z = axes.indices().position(|a| a == 2).map(|k| row0 + k);
            if let Some(z) = z {
                let nt = axes.count() - 1;
                let mu = if nt == 2 && self.inner {
                    self.mu / std::f64::consts::SQRT_2
                } else {
                    self.mu
                };
                for (k, ax) in axes.indices().enumerate() {
                    if ax != 2 {
                        for s in [1.0, -1.0] {
                            f(j, z, Some((row0 + k, s)), mu);
                            j += 1;
                        }
                    }
                }
                if self.unilateral {
                    f(j, z, None, 1.0);
                    j += 1;
                }
            }
            row0 += axes.count();
        }
    }

    fn check_mu(&self) -> Result<(), CostError> {
        if self.mu > 0.0 && self.mu.is_finite() {
            Ok(())
        } else {
            Err(CostError::BadFriction { mu: self.mu })
        }
    }
}

fn facet_count(contacts: &[Axes], unilateral: bool) -> usize {
    contacts
        .iter()
        .filter(|a| a.contains(2))
        .map(|a| 2 * (a.count() - 1) + usize::from(unilateral))
        .sum()
}

/// The facet residual `a_z λ_z + a_t λ_t`.
fn residual(l: &[f64], z: usize, t: Option<(usize, f64)>, mu: f64) -> f64 {
    match t {
        Some((t, s)) => s * l[t] - mu * l[z],
        None => -l[z],
    }
}

impl Residual for ConeFacets {
    fn friction(&self) -> Option<f64> {
        Some(self.mu)
    }
    fn size(&self, _s: &Sizes) -> usize {
        facet_count(&self.contacts, self.unilateral)
    }
    fn reads(&self) -> Reads {
        Reads::FORCE
    }
    fn entry(&self) -> &'static str {
        "facet of the friction cones"
    }
    fn check(&self, _term: &'static str, dims: &NodeDims<'_>) -> Result<(), CostError> {
        check_contacts(&self.contacts, dims.contacts)?;
        self.check_mu()
    }
    fn value(&self, node: &NodeData<'_>, r: &mut [f64]) {
        self.facets(|j, z, t, mu| r[j] = residual(node.lambda, z, t, mu));
    }
    fn jacobians(&self, _node: &NodeData<'_>, jac: &mut Jacobians<'_>) {
        self.facets(|j, z, t, mu| match t {
            None => jac.lambda[(j, z)] = -1.0,
            Some((t, s)) => {
                jac.lambda[(j, z)] = -mu;
                jac.lambda[(j, t)] = s;
            }
        });
    }
    fn add_diagonal(
        &self,
        _node: &NodeData<'_>,
        gs: &[f64],
        hs: &[f64],
        d: &mut CostDerivatives,
    ) -> bool {
        self.facets(|j, z, t, mu| {
            let (g, h) = (gs[j], hs[j]);
            match t {
                None => {
                    d.ll[z] -= g;
                    d.lll[(z, z)] += h;
                }
                Some((t, s)) => {
                    d.ll[z] -= g * mu;
                    d.ll[t] += g * s;
                    d.lll[(z, z)] += h * mu * mu;
                    d.lll[(t, t)] += h;
                    d.lll[(z, t)] -= h * mu * s;
                    d.lll[(t, z)] -= h * mu * s;
                }
            }
        });
        true
    }
}

/// Crocoddyl's linearized friction cone (`FrictionCone` with
/// `inner_appr = true`) activated by `ActivationModelQuadraticBarrier`
/// with `ub = 0`: [`ConeFacets`] × [`QuadraticBarrier`] (lower bounds −∞,
/// upper 0), the cost `Σ ½ w_j max(r_j, 0)²`.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearFrictionCone {
    /// Friction coefficient `μ`.
    pub mu: f64,
    /// The mode's contacts (their axes), in row order.
    pub contacts: Vec<Axes>,
    /// Whether each cone has the unilateral row `−λ_z ≤ 0`.
    pub unilateral: bool,
    /// The inner pyramid (`μ/√2` on 3D contacts, Crocoddyl's `inner_appr =
    /// true`, the default) or facets at `μ` itself (`inner_appr = false`,
    /// what `SimpleQuadrupedalGaitProblem` builds: [`LinearFrictionCone::outer`]).
    pub inner: bool,
    /// The activation of the facet rows (`ub = 0`, `lb = −∞`).
    pub activation: QuadraticBarrier,
}

impl LinearFrictionCone {
    /// For contacts with `contacts` axes, friction coefficient `mu`, weight
    /// `weight` on every facet; `unilateral` adds `−λ_z ≤ 0` per contact.
    pub fn new(
        mu: f64,
        contacts: &[Axes],
        weight: f64,
        unilateral: bool,
    ) -> Result<Self, CostError> {
        let n = facet_count(contacts, unilateral);
        let cone = LinearFrictionCone {
            mu,
            contacts: contacts.to_vec(),
            unilateral,
            inner: true,
            activation: QuadraticBarrier {
                lower: DVector::from_element(n, f64::NEG_INFINITY),
                upper: DVector::zeros(n),
                weights: DVector::from_element(n, weight),
            },
        };
        cone.facets().check_mu()?;
        cone.activation.check(cone.rows())?;
        Ok(cone)
    }

    /// Facets at `μ` itself, not the inner pyramid (Crocoddyl's
    /// `FrictionCone(R, mu, 4, inner_appr = false)`).
    pub fn outer(mut self) -> Self {
        self.inner = false;
        self
    }

    /// The number of facet rows (residual entries).
    pub fn rows(&self) -> usize {
        facet_count(&self.contacts, self.unilateral)
    }

    fn facets(&self) -> ConeFacets {
        ConeFacets {
            mu: self.mu,
            contacts: self.contacts.clone(),
            unilateral: self.unilateral,
            inner: self.inner,
        }
    }

    /// The term it stands for.
    pub fn term(self) -> CostTerm<ConeFacets, QuadraticBarrier> {
        CostTerm::new("linear friction cone", self.facets(), self.activation)
    }
}

impl IntoCost for LinearFrictionCone {
    fn into_cost(self) -> Box<dyn super::Cost> {
        Box::new(self.term())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::costs::{CostSum, NodeDims};

    const INF: f64 = f64::INFINITY;

    fn close(a: f64, b: f64, what: &str) {
        assert!(
            (a - b).abs() <= 1e-7 * a.abs().max(b.abs()).max(1.0),
            "{what}: {a} vs {b}"
        );
    }

    #[test]
    fn quadratic_barrier_matches_central_differences_away_from_the_kinks() {
        let b = QuadraticBarrier::new(
            &[-1.0, -INF, 0.5, -2.0],
            &[1.0, 0.0, INF, -2.0],
            &[2.0, 3.0, 0.5, 4.0],
        )
        .unwrap();
        let h = 1e-5;
        // below, inside, above each finite bound (never within h of a kink)
        for (i, r) in [
            (0, -3.2),
            (0, 0.3),
            (0, 2.7),
            (1, -5.0),
            (1, 1.9),
            (2, -0.8),
            (2, 4.0),
            (3, -2.6),
            (3, -1.1),
        ] {
            let (v, g, hh) = b.eval(i, r);
            let (vp, gp, _) = b.eval(i, r + h);
            let (vm, gm, _) = b.eval(i, r - h);
            close(g, (vp - vm) / (2.0 * h), "gradient");
            close(hh, (gp - gm) / (2.0 * h), "Hessian");
            let (lo, hi, w) = (b.lower[i], b.upper[i], b.weights[i]);
            let want = 0.5 * w * ((r - lo).min(0.0).powi(2) + (r - hi).max(0.0).powi(2));
            close(v, want, "value");
        }
        // the formula's numbers at one point: ½ · 2 · 1.7² above ub = 1
        let (v, g, hh) = b.eval(0, 2.7);
        close(v, 0.5 * 2.0 * 1.7 * 1.7, "value above");
        close(g, 2.0 * 1.7, "slope above");
        assert_eq!(hh, 2.0);
        assert!(b.eval(0, -3.2).1 < 0.0);
    }

    #[test]
    fn quadratic_barrier_is_zero_inside_and_on_infinite_sides() {
        let b = QuadraticBarrier::new(&[-1.0, -INF, -INF], &[1.0, 0.0, INF], &[5.0; 3]).unwrap();
        for r in [-1.0, -0.4, 0.0, 1.0] {
            assert_eq!(b.eval(0, r), (0.0, 0.0, 0.0), "r = {r}");
        }
        for r in [-1e300, -7.0, 0.0] {
            assert_eq!(b.eval(1, r), (0.0, 0.0, 0.0), "r = {r}");
        }
        for r in [-1e300, 0.0, 1e300] {
            assert_eq!(b.eval(2, r), (0.0, 0.0, 0.0), "r = {r}");
        }
        assert!(b.eval(1, 0.1).0 > 0.0);
        // an entry past the bounds has none
        assert_eq!(b.eval(3, 9.0), (0.0, 0.0, 0.0));
    }

    /// Central differences of the value (gradient) and of the gradient
    /// (Hessian) of a cost on `λ` alone, relative 1e-7.
    fn check_lambda_derivatives(term: &CostSum, l: &[f64]) {
        let h = 1e-5;
        let n = l.len();
        let grad = |l: &[f64]| {
            let mut d = CostDerivatives::new(0, 0, n);
            term.add_derivatives(&[], &[], l, &mut d);
            d
        };
        let d = grad(l);
        let mut p = l.to_vec();
        for j in 0..n {
            p[j] = l[j] + h;
            let (fp, gp) = (term.value(&[], &[], &p), grad(&p).ll);
            p[j] = l[j] - h;
            let (fm, gm) = (term.value(&[], &[], &p), grad(&p).ll);
            p[j] = l[j];
            close(d.ll[j], (fp - fm) / (2.0 * h), &format!("ℓ_λ[{j}]"));
            for i in 0..n {
                let fd = (gp[i] - gm[i]) / (2.0 * h);
                close(d.lll[(i, j)], fd, &format!("ℓ_λλ[{i}, {j}]"));
            }
        }
    }

    fn axes(s: &str) -> Axes {
        Axes::parse(s).unwrap()
    }

    #[test]
    fn linear_friction_cone_has_exact_derivatives() {
        let c = [axes("xyz"), axes("xz"), axes("xyz")];
        let cone = LinearFrictionCone::new(0.7, &c, 3.0, true).unwrap();
        assert_eq!(cone.rows(), 5 + 3 + 5);
        let cone = CostSum::from(cone);
        // outside on +x and −y, outside on −x in the plane, pulling (fz < 0)
        let l = [2.0, -1.5, 1.0, -3.0, 2.0, 0.4, 0.3, -1.0];
        check_lambda_derivatives(&cone, &l);
        let d = {
            let mut d = CostDerivatives::new(0, 0, l.len());
            cone.add_derivatives(&[], &[], &l, &mut d);
            d
        };
        assert!(d.ll.iter().all(|g| g.is_finite()) && d.ll.norm() > 0.0);
        // the facets the forces leave by: +x and −y of the first contact,
        // −x of the planar one, all five of the pulling third (½ w r² each)
        let m = 0.7 / 2f64.sqrt();
        let out = [
            2.0 - m,
            1.5 - m,
            3.0 - 0.7 * 2.0,
            0.4 + m,
            -0.4 + m,
            0.3 + m,
            -0.3 + m,
            1.0,
        ];
        let want = 1.5 * out.iter().map(|r| r * r).sum::<f64>();
        close(cone.value(&[], &[], &l), want, "value");
        close(
            cone.violation(&[], &[], &l),
            1.6,
            "violation (the planar −x facet)",
        );
    }

    #[test]
    fn a_force_inside_the_cone_costs_nothing() {
        let c = [axes("xyz"), axes("xz")];
        let cone = CostSum::from(LinearFrictionCone::new(0.7, &c, 10.0, true).unwrap());
        // inside the inner pyramid (|f_t| ≤ μ/√2 fz), on its facet, planar
        for l in [
            [0.3, -0.2, 1.0, 0.5, 1.0],
            [0.7 / 2f64.sqrt(), 0.0, 1.0, -0.7, 1.0],
            [0.0, 0.0, 0.0, 0.0, 0.0],
        ] {
            assert_eq!(cone.value(&[], &[], &l), 0.0, "{l:?}");
            assert_eq!(cone.violation(&[], &[], &l), 0.0, "{l:?}");
            let mut d = CostDerivatives::new(0, 0, 5);
            cone.add_derivatives(&[], &[], &l, &mut d);
            assert_eq!(d, CostDerivatives::new(0, 0, 5));
        }
        // outside the inner pyramid although inside the true cone
        let l = [0.6, 0.0, 1.0, 0.0, 1.0];
        assert!(cone.value(&[], &[], &l) > 0.0);
        // pulling: only the unilateral row catches fz < 0 with f_t = 0
        let l = [0.0, 0.0, -1.0, 0.0, 1.0];
        assert!(cone.value(&[], &[], &l) > 0.0);
        let open = LinearFrictionCone::new(0.7, &c, 10.0, false).unwrap();
        assert_eq!(open.rows(), 6);
        let open = CostSum::from(open);
        assert!(open.value(&[], &[], &l) > 0.0);
        assert_eq!(open.value(&[], &[], &[0.0, 0.0, 1.0, 0.0, 1.0]), 0.0);
    }

    #[test]
    fn bad_bounds_and_cones_get_typed_errors() {
        let e = QuadraticBarrier::new(&[0.0, 0.0], &[1.0], &[1.0, 1.0]).unwrap_err();
        assert!(
            matches!(
                e,
                CostError::WrongLength {
                    field: "upper",
                    got: 1,
                    want: 2,
                    ..
                }
            ),
            "{e}"
        );
        let e = QuadraticBarrier::new(&[0.0], &[1.0], &[1.0, 1.0]).unwrap_err();
        assert!(
            matches!(
                e,
                CostError::WrongLength {
                    field: "weights",
                    ..
                }
            ),
            "{e}"
        );
        let e = QuadraticBarrier::new(&[0.0, 2.0], &[1.0, 1.0], &[1.0; 2]).unwrap_err();
        assert!(matches!(e, CostError::BadBounds { index: 1, .. }), "{e}");
        for (lo, hi) in [(f64::NAN, 1.0), (0.0, f64::NAN), (INF, INF), (-INF, -INF)] {
            let e = QuadraticBarrier::new(&[lo], &[hi], &[1.0]).unwrap_err();
            assert!(matches!(e, CostError::BadBounds { index: 0, .. }), "{e}");
        }
        for w in [-1.0, f64::NAN, INF] {
            let e = QuadraticBarrier::new(&[0.0], &[1.0], &[w]).unwrap_err();
            assert!(
                matches!(
                    e,
                    CostError::BadEntry {
                        field: "weights",
                        ..
                    }
                ),
                "{e}"
            );
        }
        assert!(QuadraticBarrier::new(&[-INF, 1.0], &[INF, 1.0], &[0.0, 1.0]).is_ok());
        let c = [axes("xyz")];
        for mu in [0.0, -0.5, f64::NAN, INF] {
            let e = LinearFrictionCone::new(mu, &c, 1.0, true).unwrap_err();
            assert!(matches!(e, CostError::BadFriction { .. }), "{e}");
        }
        let e = LinearFrictionCone::new(0.7, &c, -1.0, true).unwrap_err();
        assert!(matches!(e, CostError::BadEntry { .. }), "{e}");
        let cone = LinearFrictionCone::new(0.7, &c, 1.0, true).unwrap();
        let xz = [axes("xz")];
        let e = CostSum::from(cone.clone())
            .check(&NodeDims::running(4, 2, &xz))
            .unwrap_err();
        assert!(matches!(e, CostError::ContactMismatch { .. }), "{e}");
        let dims = NodeDims::running(4, 2, &c);
        assert!(CostSum::from(cone.clone()).check(&dims).is_ok());
        let mut bent = cone.clone();
        bent.activation.upper = DVector::zeros(3);
        let e = CostSum::from(bent).check(&dims).unwrap_err();
        assert!(
            matches!(e, CostError::WrongLength { field: "upper", .. }),
            "{e}"
        );
    }

    #[test]
    fn linear_friction_cone_plugs_into_a_cost_sum() {
        use crate::costs::{CostSum, Quadratic, Selector};
        let c = [axes("xyz"), axes("xz")];
        let sum = CostSum::new()
            .with(Quadratic::new(
                Selector::Force,
                &[0.0, 0.0, 40.0, 0.0, 40.0],
                &[1e-2; 5],
            ))
            .with(LinearFrictionCone::new(0.7, &c, 50.0, true).unwrap());
        assert!(sum.check(&NodeDims::running(4, 2, &c)).is_ok());
        let e = sum.check(&NodeDims::running(4, 2, &c[..1])).unwrap_err();
        assert!(matches!(e, CostError::WrongLength { .. }), "{e}");
        let l = [30.0, -5.0, 20.0, 25.0, 30.0];
        check_lambda_derivatives(&sum, &l);
        assert!(sum.violation(&[], &[], &l) > 0.0);
    }
}
