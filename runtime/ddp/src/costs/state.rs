//! State terms as Crocoddyl writes them: [`StateBounds`] (its
//! `stateBounds`, [`Select`] of the state × [`QuadraticBarrier`] on the
//! URDF's position and velocity limits) and [`FreeFlyerStateReg`] (its
//! `ResidualModelState` on a free-flyer in the tangent space:
//! [`FreeFlyerResidual`] × [`WeightedSquare`]), usable at any node.

use super::{
    CostDerivatives, CostError, CostTerm, IntoCost, Jacobians, NodeData, NodeDims,
    QuadraticBarrier, Reads, Residual, Select, Selector, Sizes, WeightedSquare, check_entries,
    check_len,
};
use crate::math::jet::{Dual, Jet, Real};
use crate::math::zyx::{Zyx, rotation_zyx};
use crate::math::{cross, dot, mat_tr_vec};
use nalgebra::DVector;

/// Crocoddyl's `stateBounds`: `½ w (min(x − lb, 0)² + max(x − ub, 0)²)`
/// per state entry (a [`QuadraticBarrier`] on the state). From the URDF
/// ([`StateBounds::from_limits`]) it bounds joint positions by their
/// limits and velocities by `±` their velocity limits, the root not at all
/// — what `SimpleQuadrupedalGaitProblem` builds from `state.lb`/`state.ub`
/// (Pinocchio's limits, no safety margin: `ActivationBounds` with β = 1).
#[derive(Clone, Debug, PartialEq)]
pub struct StateBounds(pub QuadraticBarrier);

impl StateBounds {
    /// From per-coordinate position limits `(lower, upper)` and velocity
    /// limits (`TaskSpace::position_limits`, `velocity_limits`), weight `w`
    /// on every entry (Crocoddyl's cost weight; its activation is
    /// unweighted).
    pub fn from_limits(
        position: &[(f64, f64)],
        velocity: &[f64],
        w: f64,
    ) -> Result<Self, CostError> {
        let lower: Vec<f64> = position
            .iter()
            .map(|p| p.0)
            .chain(velocity.iter().map(|v| -v))
            .collect();
        let upper: Vec<f64> = position
            .iter()
            .map(|p| p.1)
            .chain(velocity.iter().copied())
            .collect();
        let weights = vec![w; lower.len()];
        Ok(StateBounds(QuadraticBarrier::new(
            &lower, &upper, &weights,
        )?))
    }

    /// The term it stands for.
    pub fn term(self) -> CostTerm<Select, QuadraticBarrier> {
        CostTerm::new("state bounds", Select(Selector::State), self.0)
    }
}

impl IntoCost for StateBounds {
    fn into_cost(self) -> Box<dyn super::Cost> {
        Box::new(self.term())
    }
}

/// Crocoddyl's state regularization `½ Σ w_i r_i²` with `r = x ⊖ x_ref` of
/// a free-flyer (`ResidualModelState` + `ActivationModelWeightedQuad`), on
/// rbdgen's state (root `x y z`, Z-Y-X Euler angles `yaw pitch roll`, their
/// rates, then joints): [`FreeFlyerResidual`] × [`WeightedSquare`]. So the
/// cost equals Crocoddyl's on the same physical state (joint order aside:
/// the weights are in rbdgen's coordinate order). Derivatives are exact;
/// the residual's curvature is dropped in Gauss–Newton mode, as Crocoddyl
/// does.
#[derive(Clone, Debug, PartialEq)]
pub struct FreeFlyerStateReg {
    /// The reference state `x_ref` (rbdgen's coordinates).
    pub reference: DVector<f64>,
    /// The weights `w_i` (Crocoddyl's `ActivationModelWeightedQuad`
    /// weights times the cost weight), one per residual entry.
    pub weights: DVector<f64>,
}

impl FreeFlyerStateReg {
    /// Reference `reference`, weights `weights` (both `2 nv`).
    pub fn new(reference: &[f64], weights: &[f64]) -> Self {
        FreeFlyerStateReg {
            reference: DVector::from_column_slice(reference),
            weights: DVector::from_column_slice(weights),
        }
    }

    /// The term it stands for.
    pub fn term(self) -> CostTerm<FreeFlyerResidual, WeightedSquare> {
        let r = FreeFlyerResidual {
            reference: self.reference,
        };
        CostTerm::new(
            "free-flyer state regularization",
            r,
            WeightedSquare(self.weights),
        )
    }
}

impl IntoCost for FreeFlyerStateReg {
    fn into_cost(self) -> Box<dyn super::Cost> {
        Box::new(self.term())
    }
}

/// `r = x ⊖ x_ref` of a free-flyer (exact for relative rotations below π).
/// Entries, per half of `x`:
///
/// * `0..3`: the base pose's `log₆(M_ref⁻¹ M)` linear part `V⁻¹(ω) R_refᵀ
///   (p − p_ref)`, `3..6`: its angular part `ω = log₃(R_refᵀ R)`;
/// * `6..nv`: joints, `q − q_ref`;
/// * `nv..nv+3`: the base's linear velocity in the base frame, `Rᵀ ṗ −
///   R_refᵀ ṗ_ref`; `nv+3..nv+6`: its body angular velocity `E(θ) θ̇ −
///   E(θ_ref) θ̇_ref`; then joint rates.
///
/// Jacobians and curvature by forward-mode second order on the closed
/// forms; its fast path adds both per base entry.
#[derive(Clone, Debug, PartialEq)]
pub struct FreeFlyerResidual {
    /// The reference state `x_ref` (rbdgen's coordinates).
    pub reference: DVector<f64>,
}

impl FreeFlyerResidual {
    /// `log₆(M_ref⁻¹ M)` over inputs `q[0..6]`: values (`f64`) or jets
    /// over six inputs.
    fn pose<S: Real>(&self, q: &[f64]) -> [S; 6] {
        let j = |i| S::var(q[i], i);
        let x = self.reference.as_slice();
        let rr = rotation_zyx(x[3], x[4], x[5]);
        let r = rotation_zyx(j(3), j(4), j(5));
        let dp = [j(0) - S::c(x[0]), j(1) - S::c(x[1]), j(2) - S::c(x[2])];
        // R_refᵀ R and R_refᵀ dp
        let mut rel = [[S::c(0.0); 3]; 3];
        let mut t = [S::c(0.0); 3];
        for a in 0..3 {
            for b in 0..3 {
                for k in 0..3 {
                    rel[a][b] = rel[a][b] + r[k][b].scale(rr[k][a]);
                }
                t[a] = t[a] + dp[b].scale(rr[b][a]);
            }
        }
        let w = log3(&rel);
        let wt = cross(&w, &t);
        let wwt = cross(&w, &wt);
        let s = dot(&w, &w);
        let b = s.map(beta(s.val()));
        let lin: [S; 3] = std::array::from_fn(|i| t[i] - wt[i].scale(0.5) + b * wwt[i]);
        [lin[0], lin[1], lin[2], w[0], w[1], w[2]]
    }

    /// The local twist `[Rᵀ ṗ; E(θ) θ̇]` over inputs (angles, ṗ, rates) at
    /// `(angles, rates)`: values (`f64`) or jets over nine inputs.
    fn twist<S: Real>(angles: &[f64], pdot: &[f64], rates: &[f64]) -> [S; 6] {
        let a = Zyx::new(std::array::from_fn(|i| S::var(angles[i], i)));
        let p = std::array::from_fn(|i| S::var(pdot[i], 3 + i));
        let lin = mat_tr_vec(&a.rotation(), &p);
        let w = a.body_rate(std::array::from_fn(|i| S::var(rates[i], 6 + i)));
        [lin[0], lin[1], lin[2], w[0], w[1], w[2]]
    }

    fn twist_ref(&self, nv: usize) -> [f64; 6] {
        let x = self.reference.as_slice();
        Self::twist(&x[3..6], &x[nv..nv + 3], &x[nv + 3..nv + 6])
    }

    /// The base's pose and twist residuals' `(g, h)`-weighted derivatives
    /// into `d`, with Hessians when `P6`, `P9` are the jets' triangles
    /// (21, 45; `0, 0`: Gauss–Newton); with `curvature_only`, the residual
    /// curvature alone.
    fn add_base<const P6: usize, const P9: usize>(
        &self,
        x: &[f64],
        (g, h): (&[f64], &[f64]),
        d: &mut CostDerivatives,
        curvature_only: bool,
    ) {
        let nv = x.len() / 2;
        let pose = self.pose::<Jet<6, P6>>(&x[..6]);
        let pose_idx = [0, 1, 2, 3, 4, 5];
        let tw = Self::twist::<Jet<9, P9>>(&x[3..6], &x[nv..nv + 3], &x[nv + 3..nv + 6]);
        let tw_idx = [3, 4, 5, nv, nv + 1, nv + 2, nv + 3, nv + 4, nv + 5];
        let gn = if curvature_only { 0.0 } else { 1.0 };
        for i in 0..6 {
            add_jet((g[i], gn * h[i]), &pose[i], &pose_idx, d, curvature_only);
            let hi = gn * h[nv + i];
            add_jet((g[nv + i], hi), &tw[i], &tw_idx, d, curvature_only);
        }
    }
}

/// Adds `g ∇r` and `h ∇r ∇rᵀ + g ∇²r` (the latter when `r` carries its
/// Hessian) of one jet residual `r` with inputs at state indices `idx`
/// (`curvature_only`: `g ∇²r` alone).
fn add_jet<const N: usize, const P: usize>(
    (g, h): (f64, f64),
    r: &Jet<N, P>,
    idx: &[usize; N],
    d: &mut CostDerivatives,
    curvature_only: bool,
) {
    for a in 0..N {
        if !curvature_only {
            d.lx[idx[a]] += g * r.g[a];
        }
        for b in 0..N {
            let mut hh = if curvature_only {
                0.0
            } else {
                h * r.g[a] * r.g[b]
            };
            if P > 0 {
                hh += g * r.hess(a, b);
            }
            d.lxx[(idx[a], idx[b])] += hh;
        }
    }
}

impl Residual for FreeFlyerResidual {
    fn size(&self, s: &Sizes) -> usize {
        s.nx
    }
    fn reads(&self) -> Reads {
        Reads::STATE
    }
    fn entry(&self) -> &'static str {
        "state entry"
    }
    fn check(&self, term: &'static str, dims: &NodeDims<'_>) -> Result<(), CostError> {
        let nx = dims.nx;
        check_len(term, "reference", self.reference.len(), nx, "state entry")?;
        if nx < 12 {
            return Err(CostError::WrongLength {
                term,
                field: "reference",
                got: nx,
                want: 12,
                per: "state entry of a floating base (at least its 6 root coordinates)",
            });
        }
        check_entries(term, "reference", self.reference.as_slice(), false)
    }
    fn value(&self, node: &NodeData<'_>, r: &mut [f64]) {
        let x = node.x;
        let nv = x.len() / 2;
        let pose = self.pose::<f64>(&x[..6]);
        let tw = Self::twist::<f64>(&x[3..6], &x[nv..nv + 3], &x[nv + 3..nv + 6]);
        let tr = self.twist_ref(nv);
        for i in 0..6 {
            r[i] = pose[i];
            r[nv + i] = tw[i] - tr[i];
        }
        for i in (6..nv).chain(nv + 6..2 * nv) {
            r[i] = x[i] - self.reference[i];
        }
    }
    fn jacobians(&self, node: &NodeData<'_>, j: &mut Jacobians<'_>) {
        let x = node.x;
        let nv = x.len() / 2;
        let pose = self.pose::<Dual<6>>(&x[..6]);
        let tw = Self::twist::<Dual<9>>(&x[3..6], &x[nv..nv + 3], &x[nv + 3..nv + 6]);
        let tw_idx = [3, 4, 5, nv, nv + 1, nv + 2, nv + 3, nv + 4, nv + 5];
        for i in 0..6 {
            for a in 0..6 {
                j.x[(i, a)] = pose[i].g[a];
            }
            for (a, &col) in tw_idx.iter().enumerate() {
                j.x[(nv + i, col)] = tw[i].g[a];
            }
        }
        for i in (6..nv).chain(nv + 6..2 * nv) {
            j.x[(i, i)] = 1.0;
        }
    }
    fn add_curvature(&self, node: &NodeData<'_>, g: &[f64], d: &mut CostDerivatives) {
        if d.second_order {
            self.add_base::<21, 45>(node.x, (g, g), d, true);
        }
    }
    fn add_diagonal(
        &self,
        node: &NodeData<'_>,
        g: &[f64],
        h: &[f64],
        d: &mut CostDerivatives,
    ) -> bool {
        let x = node.x;
        let nv = x.len() / 2;
        if d.second_order {
            self.add_base::<21, 45>(x, (g, h), d, false);
        } else {
            self.add_base::<0, 0>(x, (g, h), d, false);
        }
        for i in (6..nv).chain(nv + 6..2 * nv) {
            d.lx[i] += g[i];
            d.lxx[(i, i)] += h[i];
        }
        true
    }
}

/// `θ / sin θ` as a function of `c = cos θ` with its first and second
/// derivatives in `c` (smooth at `c = 1`, where a series is used).
fn theta_over_sin(c: f64) -> (f64, f64, f64) {
    let u = 1.0 - c;
    if u < 1e-5 {
        (
            1.0 + u / 3.0 + 2.0 * u * u / 15.0 + 2.0 * u * u * u / 35.0,
            -(1.0 / 3.0 + 4.0 * u / 15.0 + 6.0 * u * u / 35.0),
            4.0 / 15.0 + 12.0 * u / 35.0,
        )
    } else {
        let w = 1.0 - c * c;
        let g = c.clamp(-1.0, 1.0).acos() / w.sqrt();
        let d1 = (c * g - 1.0) / w;
        (g, d1, (g + 3.0 * c * d1) / w)
    }
}

/// `log₃(R)`: the rotation vector `θ a` of a rotation matrix (row-major),
/// exact with its derivatives for rotations below π.
fn log3<S: Real>(r: &[[S; 3]; 3]) -> [S; 3] {
    let c = (r[0][0] + r[1][1] + r[2][2] - S::c(1.0)).scale(0.5);
    let g = c.map(theta_over_sin(c.val()));
    let half = |a: S, b: S| (a - b).scale(0.5);
    [
        g * half(r[2][1], r[1][2]),
        g * half(r[0][2], r[2][0]),
        g * half(r[1][0], r[0][1]),
    ]
}

/// `β(θ²)` of `V⁻¹(ω) = I − ½ ω^ + β ω^²` (the SE(3) logarithm's
/// translation part), `β = (1 − (θ/2) cot(θ/2)) / θ²`, with its first and
/// second derivatives in `s = θ²`: its Bernoulli series to `s⁶` below 1 rad, the closed
/// form above (exact below 2π).
pub(super) fn beta(s: f64) -> (f64, f64, f64) {
    if s < 1.0 {
        // |B_2n| / (2n)!, n = 1..7
        let k = [
            1.0 / 12.0,
            1.0 / 720.0,
            1.0 / 30240.0,
            1.0 / 1209600.0,
            1.0 / 47900160.0,
            691.0 / (2730.0 * 479001600.0),
            7.0 / (6.0 * 87178291200.0),
        ];
        let (mut f, mut d1, mut d2) = (0.0, 0.0, 0.0);
        for (n, &c) in k.iter().enumerate().rev() {
            let n = n as f64;
            f = f * s + c;
            if n >= 1.0 {
                d1 = d1 * s + n * c;
            }
            if n >= 2.0 {
                d2 = d2 * s + n * (n - 1.0) * c;
            }
        }
        return (f, d1, d2);
    }
    let t = s.sqrt();
    let cot = 1.0 / (0.5 * t).tan();
    let csc2 = 1.0 + cot * cot;
    let f = 1.0 / s - cot / (2.0 * t);
    // derivatives in θ, then in s = θ²
    let f1 = -2.0 / (s * t) + csc2 / (4.0 * t) + cot / (2.0 * s);
    let f2 = 6.0 / (s * s) - csc2 * cot / (4.0 * t) - csc2 / (2.0 * s) - cot / (s * t);
    (f, f1 / (2.0 * t), (f2 - f1 / t) / (4.0 * s))
}
