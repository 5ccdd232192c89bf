//! State terms as Crocoddyl writes them: [`StateBounds`] (its
//! `stateBounds`, a quadratic barrier on the URDF's position and velocity
//! limits) and [`FreeFlyerStateReg`] (its `ResidualModelState` on a
//! free-flyer, in the tangent space: base pose as the SE(3) logarithm,
//! base velocity as the local twist), both usable as node costs; plain
//! [`Quadratic`] state terms are node costs too.

use super::jet::{Jet, beta, cross, dot, log3, rotation_zyx};
use super::task::{NodeCost, NodeKinematics, StateDerivatives};
use super::{
    Activation, CostDerivatives, CostError, Quadratic, QuadraticBarrier, RunningCost, TerminalCost,
    check_len,
};
use nalgebra::{DMatrix, DVector};
use rbdgen_runtime::Axes;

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

    fn eval(&self, x: &[f64]) -> f64 {
        x.iter()
            .enumerate()
            .map(|(i, &xi)| self.0.eval(i, xi).0)
            .sum()
    }

    fn add(&self, x: &[f64], lx: &mut DVector<f64>, lxx: &mut DMatrix<f64>) {
        for (i, &xi) in x.iter().enumerate() {
            let (_, g, h) = self.0.eval(i, xi);
            lx[i] += g;
            lxx[(i, i)] += h;
        }
    }
}

impl RunningCost for StateBounds {
    fn value(&self, x: &[f64], _u: &[f64], _l: &[f64]) -> f64 {
        self.eval(x)
    }
    fn add_derivatives(&self, x: &[f64], _u: &[f64], _l: &[f64], d: &mut CostDerivatives) {
        self.add(x, &mut d.lx, &mut d.lxx);
    }
    fn violation(&self, x: &[f64], _u: &[f64], _l: &[f64]) -> f64 {
        let (lo, hi) = (&self.0.lower, &self.0.upper);
        x.iter()
            .enumerate()
            .map(|(i, &xi)| (lo[i] - xi).max(xi - hi[i]).max(0.0))
            .fold(0.0, f64::max)
    }
    fn check(&self, nx: usize, _nu: usize, _c: &[Axes]) -> Result<(), CostError> {
        self.0.check(nx)
    }
}

impl TerminalCost for StateBounds {
    fn value(&self, x: &[f64]) -> f64 {
        self.eval(x)
    }
    fn add_derivatives(&self, x: &[f64], dx: &mut DVector<f64>, dxx: &mut DMatrix<f64>) {
        self.add(x, dx, dxx);
    }
    fn check(&self, nx: usize) -> Result<(), CostError> {
        self.0.check(nx)
    }
}

impl NodeCost for StateBounds {
    fn value(&self, _k: &NodeKinematics, x: &[f64]) -> f64 {
        self.eval(x)
    }
    fn add_derivatives(&self, _k: &NodeKinematics, x: &[f64], d: &mut StateDerivatives<'_>) {
        self.add(x, d.lx, d.lxx);
    }
    fn needs_kinematics(&self) -> bool {
        false
    }
    fn check(&self, nx: usize, _f: usize, _k: usize) -> Result<(), CostError> {
        self.0.check(nx)
    }
}

/// A [`Quadratic`] state term at a node (e.g. an impact node's state
/// regularization in Euler coordinates).
impl NodeCost for Quadratic {
    fn value(&self, _k: &NodeKinematics, x: &[f64]) -> f64 {
        TerminalCost::value(self, x)
    }
    fn add_derivatives(&self, _k: &NodeKinematics, x: &[f64], d: &mut StateDerivatives<'_>) {
        TerminalCost::add_derivatives(self, x, d.lx, d.lxx);
    }
    fn needs_kinematics(&self) -> bool {
        false
    }
    fn check(&self, nx: usize, _f: usize, _k: usize) -> Result<(), CostError> {
        TerminalCost::check(self, nx)
    }
}

/// Crocoddyl's state regularization `½ Σ w_i r_i²` with `r = x ⊖ x_ref` of
/// a free-flyer (`ResidualModelState` + `ActivationModelWeightedQuad`), on
/// rbdgen's state (root `x y z`, Z-Y-X Euler angles `yaw pitch roll`, their
/// rates, then joints). Entries of `r` and `weights`, per half of `x`:
///
/// * `0..3`: the base pose's `log₆(M_ref⁻¹ M)` linear part `V⁻¹(ω) R_refᵀ
///   (p − p_ref)`, `3..6`: its angular part `ω = log₃(R_refᵀ R)` (exact for
///   relative rotations below π);
/// * `6..nv`: joints, `q − q_ref`;
/// * `nv..nv+3`: the base's linear velocity in the base frame, `Rᵀ ṗ −
///   R_refᵀ ṗ_ref`; `nv+3..nv+6`: its body angular velocity `E(θ) θ̇ −
///   E(θ_ref) θ̇_ref`; then joint rates.
///
/// So the cost equals Crocoddyl's on the same physical state (joint order
/// aside: the weights are in rbdgen's coordinate order). Derivatives are
/// exact (forward-mode second order on the closed forms); the residual's
/// curvature is dropped in Gauss–Newton mode, as Crocoddyl does.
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

    /// `log₆(M_ref⁻¹ M)` over inputs `q[0..6]` (`N = 6`), or its value
    /// alone (`N = 0`); with Hessians when `H = N`.
    fn pose<const N: usize, const H: usize>(&self, q: &[f64]) -> [Jet<N, H>; 6] {
        let j = |i| Jet::<N, H>::input(q[i], i);
        let rr = rotation_zyx::<0, 0>(
            Jet::c(self.reference[3]),
            Jet::c(self.reference[4]),
            Jet::c(self.reference[5]),
        );
        let r = rotation_zyx(j(3), j(4), j(5));
        let dp = [
            j(0) - Jet::c(self.reference[0]),
            j(1) - Jet::c(self.reference[1]),
            j(2) - Jet::c(self.reference[2]),
        ];
        // R_refᵀ R and R_refᵀ dp
        let mut rel = [[Jet::c(0.0); 3]; 3];
        let mut t = [Jet::c(0.0); 3];
        for a in 0..3 {
            for b in 0..3 {
                for k in 0..3 {
                    rel[a][b] = rel[a][b] + r[k][b].scale(rr[k][a].v);
                }
                t[a] = t[a] + dp[b].scale(rr[b][a].v);
            }
        }
        let w = log3(&rel);
        let wt = cross(&w, &t);
        let wwt = cross(&w, &wt);
        let s = dot(&w, &w);
        let b = s.map(beta(s.v));
        let lin: [Jet<N, H>; 3] = std::array::from_fn(|i| t[i] - wt[i].scale(0.5) + b * wwt[i]);
        [lin[0], lin[1], lin[2], w[0], w[1], w[2]]
    }

    /// The local twist `[Rᵀ ṗ; E(θ) θ̇]` over inputs (angles, ṗ, rates) at
    /// `(angles, rates)`, as jets (`N = 9`, Hessians when `H = N`) or
    /// values (`N = 0`).
    fn twist<const N: usize, const H: usize>(
        angles: &[f64],
        pdot: &[f64],
        rates: &[f64],
    ) -> [Jet<N, H>; 6] {
        let j = |v: f64, i: usize| Jet::<N, H>::input(v, i);
        let (yaw, pitch, roll) = (j(angles[0], 0), j(angles[1], 1), j(angles[2], 2));
        let p: [Jet<N, H>; 3] = std::array::from_fn(|i| j(pdot[i], 3 + i));
        let d: [Jet<N, H>; 3] = std::array::from_fn(|i| j(rates[i], 6 + i));
        let r = rotation_zyx(yaw, pitch, roll);
        let lin: [Jet<N, H>; 3] =
            std::array::from_fn(|a| r[0][a] * p[0] + r[1][a] * p[1] + r[2][a] * p[2]);
        let (sp, cp) = (pitch.sin(), pitch.cos());
        let (sr, cr) = (roll.sin(), roll.cos());
        // ω_body = [φ̇ − ψ̇ sθ; θ̇ cφ + ψ̇ cθ sφ; −θ̇ sφ + ψ̇ cθ cφ]
        [
            lin[0],
            lin[1],
            lin[2],
            d[2] - d[0] * sp,
            d[1] * cr + d[0] * cp * sr,
            d[0] * cp * cr - d[1] * sr,
        ]
    }

    fn twist_ref(&self, nv: usize) -> [f64; 6] {
        let x = self.reference.as_slice();
        let t = Self::twist::<0, 0>(&x[3..6], &x[nv..nv + 3], &x[nv + 3..nv + 6]);
        std::array::from_fn(|i| t[i].v)
    }

    /// The value `½ Σ w_i r_i²`.
    fn residual_value(&self, x: &[f64]) -> f64 {
        let nv = x.len() / 2;
        let pose = self.pose::<0, 0>(&x[..6]);
        let tw = Self::twist::<0, 0>(&x[3..6], &x[nv..nv + 3], &x[nv + 3..nv + 6]);
        let tr = self.twist_ref(nv);
        let w = &self.weights;
        let mut c = 0.0;
        for i in 0..6 {
            c += 0.5 * w[i] * pose[i].v * pose[i].v;
            let r = tw[i].v - tr[i];
            c += 0.5 * w[nv + i] * r * r;
        }
        for i in (6..nv).chain(nv + 6..2 * nv) {
            let r = x[i] - self.reference[i];
            c += 0.5 * w[i] * r * r;
        }
        c
    }
}

/// Adds `½ w r²` of one jet residual `r` (inputs at state indices `idx`):
/// its Gauss–Newton part, and `w e ∇²r` when `r` carries its Hessian.
fn add_jet<const N: usize, const H: usize>(
    w: f64,
    r: &Jet<N, H>,
    shift: f64,
    idx: &[usize; N],
    d: &mut StateDerivatives<'_>,
) {
    let e = r.v - shift;
    for a in 0..N {
        d.lx[idx[a]] += w * e * r.g[a];
        for b in 0..N {
            let mut h = w * r.g[a] * r.g[b];
            if H > 0 {
                h += w * e * r.hess(a, b);
            }
            d.lxx[(idx[a], idx[b])] += h;
        }
    }
}

impl FreeFlyerStateReg {
    /// The base's pose and twist residuals into `d`, with Hessians when
    /// `H = 9` (`H = 0`: Gauss–Newton).
    fn add_base<const H6: usize, const H9: usize>(&self, x: &[f64], d: &mut StateDerivatives<'_>) {
        let nv = x.len() / 2;
        let w = &self.weights;
        let pose = self.pose::<6, H6>(&x[..6]);
        let pose_idx = [0, 1, 2, 3, 4, 5];
        let tw = Self::twist::<9, H9>(&x[3..6], &x[nv..nv + 3], &x[nv + 3..nv + 6]);
        let tr = self.twist_ref(nv);
        let tw_idx = [3, 4, 5, nv, nv + 1, nv + 2, nv + 3, nv + 4, nv + 5];
        for i in 0..6 {
            add_jet(w[i], &pose[i], 0.0, &pose_idx, d);
            add_jet(w[nv + i], &tw[i], tr[i], &tw_idx, d);
        }
    }
}

impl NodeCost for FreeFlyerStateReg {
    fn value(&self, _k: &NodeKinematics, x: &[f64]) -> f64 {
        self.residual_value(x)
    }
    fn add_derivatives(&self, _k: &NodeKinematics, x: &[f64], d: &mut StateDerivatives<'_>) {
        let nv = x.len() / 2;
        let w = &self.weights;
        if d.second_order {
            self.add_base::<6, 9>(x, d);
        } else {
            self.add_base::<0, 0>(x, d);
        }
        for i in (6..nv).chain(nv + 6..2 * nv) {
            d.lx[i] += w[i] * (x[i] - self.reference[i]);
            d.lxx[(i, i)] += w[i];
        }
    }
    fn needs_kinematics(&self) -> bool {
        false
    }
    fn check(&self, nx: usize, _f: usize, _k: usize) -> Result<(), CostError> {
        let term = "free-flyer state regularization";
        check_len(term, "reference", self.reference.len(), nx, "state entry")?;
        check_weights(term, &self.weights, nx)?;
        if nx < 12 {
            return Err(CostError::WrongLength {
                term,
                field: "reference",
                got: nx,
                want: 12,
                per: "state entry of a floating base (at least its 6 root coordinates)",
            });
        }
        if let Some(index) = self.reference.iter().position(|v| !v.is_finite()) {
            return Err(CostError::BadEntry {
                term,
                field: "reference",
                index,
                value: self.reference[index],
            });
        }
        Ok(())
    }
}

fn check_weights(term: &'static str, w: &DVector<f64>, n: usize) -> Result<(), CostError> {
    check_len(term, "weights", w.len(), n, "state entry")?;
    match w.iter().position(|v| !(v.is_finite() && *v >= 0.0)) {
        None => Ok(()),
        Some(index) => Err(CostError::BadEntry {
            term,
            field: "weights",
            index,
            value: w[index],
        }),
    }
}
