//! World-frame analytical derivatives of inverse dynamics (Carpentier &
//! Mansard, "Analytical derivatives of rigid body dynamics algorithms", RSS
//! 2018), written once over any [`Scalar`] for this crate's 1-DoF joints:
//! `∂τ/∂q`, `∂τ/∂v` of `τ = RNEA(q, v, a) - Jcᵀ λ`, and the q- and
//! v-Jacobians of the contact points' accelerations `Jc a + Jċ v` and
//! velocities `Jc u`.
//!
//! Every spatial quantity is in one inertial frame, so subtree sums need no
//! transforms; the formulas are covariant, and the pass runs in the frame
//! of a floating root's base (world axes about the world origin written
//! below; gravity and contact forces are rotated in, the contact points'
//! Jacobians back to world axes). With `S_k` joint `k`'s world motion
//! axis, `λ(k)` its parent and `j ⪰ k` a body in `k`'s subtree:
//! - `v_j = Σ_{m⪯j} S_m q̇_m`, `a_j = a_0 + Σ_{m⪯j} (S_m q̈_m + d_m q̇_m)`
//!   with `a_0 = +g ẑ` (gravity as a base acceleration, as [`crate::algo::rnea`]);
//! - `d_k = v_λ(k) × S_k`, `e_k = a_λ(k) × S_k + v_λ(k) × d_k`;
//! - `∂v_j/∂q_k = S_k × v_j + d_k`, `∂a_j/∂q_k = S_k × a_j + e_k + d_k × v_j`,
//!   `∂v_j/∂q̇_k = S_k`, `∂a_j/∂q̇_k = 2 d_k + S_k × v_j`: the subtree moves
//!   rigidly (`S_k ×`) plus a part that is the same for the whole subtree.
//!
//! A body force `f_j = I_j a_j + v_j ×* I_j v_j` then varies as `S_k ×* f_j`
//! (rigid) plus `I_j δa + İ_j δv + δv ×* h_j` (`İ_j = v_j ×* I_j - I_j v_j ×`
//! the inertia's rate, `h_j = I_j v_j`). With the subtree sums `I^C`, `İ^C`,
//! `H^C`, `F^C` and `τ_i = S_iᵀ F^C_i`, the rigid parts cancel against
//! `∂S_i/∂q_k = S_k × S_i` for `k ⪯ i`, leaving
//! - `∂τ_i/∂q_k = u_i·e_k + w_i·d_k`, `∂τ_i/∂q̇_k = 2 u_i·d_k + w_i·S_k` for
//!   `k ⪯ i`, with `u_i = I^C_i S_i`, `w_i = İ^C_i S_i - S_i ×* H^C_i`;
//! - `∂τ_i/∂q_k = S_i·(S_k ×* F^C_k + I^C_k e_k + İ^C_k d_k + d_k ×* H^C_k)`,
//!   `∂τ_i/∂q̇_k = S_i·(2 I^C_k d_k + İ^C_k S_k + S_k ×* H^C_k)` for `i ≺ k`.
//!
//! A contact force `λ` (world, constant) at a moving point `p` does not
//! rotate with the body: its spatial force `(p × λ, λ)` varies as `S_k ×*`
//! of itself minus `(p × (ω_k × λ), ω_k × λ)`, which enters through the
//! subtree sums `σ = Σ p·λ`, `P = Σ λ pᵀ`, `Λ = Σ λ`.

mod points;

pub use points::impact_derivatives;

use crate::dynamics::algo::{ContactRow, Workspace, kinematics};
use crate::dynamics::scalar::Scalar;
use crate::dynamics::spatial::{
    Force, IDENTITY3, Inertia, M3, Motion, Placement, V3, add, cross, dot, m3_const, mat_t_vec,
    mat_vec, scale, sub, v3_const, v3_zero,
};
use crate::model::{JointKind, Model};
use rbdgen_runtime::GRAVITY;

/// The rate of a world-frame spatial inertia under its body's motion (the
/// mass does not change): first-moment rate `h` and rotational rate `i`
/// (symmetric), so `İ x = (i ω + h × ν, -h × ω)` for `x = (ω, ν)`.
#[derive(Clone, Copy, Debug)]
pub struct InertiaRate<S> {
    /// Rate of the first moment `m c`.
    pub h: V3<S>,
    /// Rate of the rotational inertia about the origin (symmetric).
    pub i: M3<S>,
}

impl<S: Scalar> InertiaRate<S> {
    /// The zero rate.
    pub fn zero() -> Self {
        InertiaRate {
            h: v3_zero(),
            i: [v3_zero(); 3],
        }
    }

    /// `v ×* I - I v×` for the world inertia `inertia` moving with `v`.
    pub fn of(inertia: &Inertia<S>, v: Motion<S>) -> Self {
        let (w, nu, c1) = (v.w, v.v, inertia.h);
        let h = add(scale(inertia.m, nu), cross(w, c1));
        // m = [ω]× Ī, column j = ω × Ī_j (Ī symmetric); rate = m + mᵀ
        // - (c1 νᵀ + ν c1ᵀ) + 2 (ν·c1) 1
        let cols = [
            cross(w, inertia.i[0]),
            cross(w, inertia.i[1]),
            cross(w, inertia.i[2]),
        ];
        let nc = dot(nu, c1);
        let mut i = [v3_zero(); 3];
        for r in 0..3 {
            for c in r..3 {
                let e = if r == c {
                    let two = S::constant(2.0);
                    two * (cols[r][r] + nc - c1[r] * nu[r])
                } else {
                    (cols[c][r] + cols[r][c]) - (c1[r] * nu[c] + nu[r] * c1[c])
                };
                i[r][c] = e;
                i[c][r] = e;
            }
        }
        InertiaRate { h, i }
    }

    /// `self + o`.
    pub fn add(&self, o: &Self) -> Self {
        let mut i = self.i;
        for (row, orow) in i.iter_mut().zip(&o.i) {
            *row = add(*row, *orow);
        }
        InertiaRate {
            h: add(self.h, o.h),
            i,
        }
    }

    /// `İ x`.
    pub fn apply(&self, x: Motion<S>) -> Force<S> {
        Force {
            n: add(mat_vec(&self.i, x.w), cross(self.h, x.v)),
            f: cross(x.w, self.h),
        }
    }
}

/// A body inertia split for cheap rotation: mass `m`, centre of mass `c`
/// (body frame) and the rotational inertia about `c` as `α 1 + Σ β_k e_k
/// e_kᵀ` over two principal axes `e_k` (the third eigenvalue is `α`).
struct InertiaForm {
    m: f64,
    c: [f64; 3],
    alpha: f64,
    terms: [(f64, [f64; 3]); 2],
}

impl InertiaForm {
    fn new(b: &Inertia<f64>) -> Self {
        let m = b.m;
        let c = if m != 0.0 {
            b.h.map(|x| x / m)
        } else {
            [0.0; 3]
        };
        let cc = dot(c, c);
        let mut ic = b.i;
        for (r, row) in ic.iter_mut().enumerate() {
            for (k, e) in row.iter_mut().enumerate() {
                let id = if r == k { cc } else { 0.0 };
                *e -= m * (id - c[r] * c[k]);
            }
        }
        let diagonal = (0..3).all(|r| (0..3).all(|k| r == k || ic[r][k] == 0.0));
        let (vals, vecs) = if diagonal {
            ([ic[0][0], ic[1][1], ic[2][2]], IDENTITY3)
        } else {
            let e =
                nalgebra::Matrix3::from_fn(|r, k| 0.5 * (ic[r][k] + ic[k][r])).symmetric_eigen();
            let col = |k: usize| {
                [
                    e.eigenvectors[(0, k)],
                    e.eigenvectors[(1, k)],
                    e.eigenvectors[(2, k)],
                ]
            };
            (
                [e.eigenvalues[0], e.eigenvalues[1], e.eigenvalues[2]],
                [col(0), col(1), col(2)],
            )
        };
        // α: the eigenvalue repeated most often (a rod or a sphere drops terms)
        let reps = |k: usize| vals.iter().filter(|v| **v == vals[k]).count();
        let a = (0..3).max_by_key(|&k| (reps(k), 3 - k)).unwrap_or(0);
        let (k1, k2) = ((a + 1) % 3, (a + 2) % 3);
        InertiaForm {
            m,
            c,
            alpha: vals[a],
            terms: [
                (vals[k1] - vals[a], vecs[k1]),
                (vals[k2] - vals[a], vecs[k2]),
            ],
        }
    }

    /// The inertia in world coordinates at placement `x`:
    /// `α 1 + Σ β_k (R e_k)(R e_k)ᵀ + m ((c_w·c_w) 1 - c_w c_wᵀ)`, one triangle.
    fn world<S: Scalar>(&self, x: &Placement<S>) -> Inertia<S> {
        let m = S::constant(self.m);
        let cw = x.act_point(v3_const(self.c));
        let h = scale(m, cw);
        let us = self.terms.map(|(beta, e)| {
            let u = mat_vec(&x.r, v3_const(e));
            (scale(S::constant(beta), u), u)
        });
        let diag = S::constant(self.alpha) + dot(h, cw);
        let mut i = [v3_zero(); 3];
        for r in 0..3 {
            for k in r..3 {
                let mut e = us[0].0[r] * us[0].1[k] + us[1].0[r] * us[1].1[k] - h[r] * cw[k];
                if r == k {
                    e += diag;
                }
                i[r][k] = e;
                i[k][r] = e;
            }
        }
        Inertia { m, h, i }
    }
}

/// The quantities of one evaluation in the pass's frame, one entry per body
/// (after [`contact_id_derivatives`] or [`rnea_derivatives`] ran, the
/// composites hold subtree sums).
#[derive(Clone, Debug)]
pub struct WorldWorkspace<S> {
    /// Placements in the pass's frame (`x_world`; see `frame`).
    pub kin: Workspace<S>,
    /// The pass's frame: its axes in world coordinates (the identity, or
    /// the floating base's rotation; its origin is then the base's).
    pub frame: M3<S>,
    /// World joint axes `S_i`.
    pub s: Vec<Motion<S>>,
    /// World body velocities.
    pub v: Vec<Motion<S>>,
    /// World body accelerations (gravity offset included when enabled).
    pub a: Vec<Motion<S>>,
    /// `d_i = v_λ(i) × S_i`.
    pub d: Vec<Motion<S>>,
    /// `e_i = a_λ(i) × S_i + v_λ(i) × d_i`.
    pub e: Vec<Motion<S>>,
    /// Subtree inertias.
    pub ic: Vec<Inertia<S>>,
    /// Subtree inertia rates.
    pub idot: Vec<InertiaRate<S>>,
    /// Subtree momenta.
    pub hc: Vec<Force<S>>,
    /// Subtree forces (contact forces subtracted).
    pub fc: Vec<Force<S>>,
    /// Subtree sums of `p·λ` over contacts.
    pub sigma: Vec<S>,
    /// Subtree sums of `λ pᵀ` over contacts.
    pub pl: Vec<M3<S>>,
    /// Subtree sums of `λ` over contacts.
    pub lam: Vec<V3<S>>,
}

impl<S: Scalar> WorldWorkspace<S> {
    /// A workspace for `model`. Panics with coupled mimic joints (no
    /// analytical route for those: `functions::build` takes AD).
    pub fn new(model: &Model) -> Self {
        assert!(!model.has_mimic(), "no analytical route with mimic joints");
        let n = model.nv();
        WorldWorkspace {
            kin: Workspace::new(model),
            frame: m3_const(&IDENTITY3),
            s: vec![Motion::zero(); n],
            v: vec![Motion::zero(); n],
            a: vec![Motion::zero(); n],
            d: vec![Motion::zero(); n],
            e: vec![Motion::zero(); n],
            ic: vec![Inertia::zero(); n],
            idot: vec![InertiaRate::zero(); n],
            hc: vec![Force::zero(); n],
            fc: vec![Force::zero(); n],
            sigma: vec![S::zero(); n],
            pl: vec![[v3_zero(); 3]; n],
            lam: vec![v3_zero(); n],
        }
    }
}

/// A contact's world force vector from its rows' entries.
fn world_rows<S: Scalar>(c: &ContactRow, x: &[S]) -> V3<S> {
    let mut w = v3_zero::<S>();
    for (k, ax) in c.axes.indices().enumerate() {
        w[ax] = x[k];
    }
    w
}

/// `m` at point `p`: the linear velocity (or acceleration) of `p`.
fn at<S: Scalar>(m: &Motion<S>, p: V3<S>) -> V3<S> {
    add(m.v, cross(m.w, p))
}

/// The body whose frame the pass runs in: the last of the leading chain
/// (each body the only child of the one before, the first the only body on
/// the world) whose earlier members are massless and carry no contact; a
/// floating root's base. Every formula here is covariant under a rigid
/// change of frame, and in the base's frame the legs' placements do not
/// depend on the root's coordinates. `None` (world frame) when several
/// bodies hang from the world.
fn base_body(model: &Model, contacts: &[ContactRow]) -> Option<usize> {
    let b = &model.bodies;
    if b.is_empty() || b.iter().skip(1).any(|x| x.parent.is_none()) {
        return None;
    }
    let massless = |j: usize| {
        let i = &b[j].inertia;
        i.m == 0.0
            && i.h == [0.0; 3]
            && i.i == [[0.0; 3]; 3]
            && !contacts.iter().any(|c| c.site.body == Some(j))
    };
    let only_child = |j: usize| {
        b.iter()
            .enumerate()
            .all(|(k, bk)| bk.parent != Some(j) || k == j + 1)
    };
    let mut m = 0;
    while m + 1 < b.len() && massless(m) && only_child(m) && b[m + 1].parent == Some(m) {
        m += 1;
    }
    Some(m)
}

/// Joint `b`'s axis as a motion in the frame where its body sits at `x`.
fn axis_motion<S: Scalar>(b: &crate::model::Body, x: &Placement<S>) -> Motion<S> {
    let axis = mat_vec(&x.r, v3_const(b.joint.axis()));
    match b.joint {
        JointKind::Revolute { .. } => Motion {
            w: axis,
            v: cross(x.p, axis),
        },
        JointKind::Prismatic { .. } => Motion {
            w: v3_zero(),
            v: axis,
        },
    }
}

/// Velocities, accelerations, `d`, `e` and the per-body terms (world).
fn forward<S: Scalar>(
    model: &Model,
    ws: &mut WorldWorkspace<S>,
    q: &[S],
    v: &[S],
    a: &[S],
    contacts: &[ContactRow],
    gravity: bool,
) {
    let n = model.nv();
    assert_eq!(q.len(), n, "q has the wrong length");
    assert_eq!(v.len(), n, "v has the wrong length");
    assert_eq!(a.len(), n, "a has the wrong length");
    kinematics(model, &mut ws.kin, q);
    let g = if gravity { GRAVITY } else { 0.0 };
    let mut a0 = Motion {
        w: v3_zero(),
        v: v3_const([0.0, 0.0, g]),
    };
    ws.frame = m3_const(&IDENTITY3);
    let base = base_body(model, contacts).unwrap_or(0);
    let xm = ws.kin.x_world[base];
    let lead = if base_body(model, contacts).is_some() {
        // the chain's axes and gravity into the base's frame, placements
        // relative to the base
        let lead: Vec<Motion<S>> = (0..base)
            .map(|j| xm.motion_to_child(axis_motion(&model.bodies[j], &ws.kin.x_world[j])))
            .collect();
        ws.frame = xm.r;
        a0 = xm.motion_to_child(a0);
        for j in 0..=base {
            ws.kin.x_world[j] = Placement::identity();
        }
        for i in base + 1..n {
            let p = model.bodies[i]
                .parent
                .expect("bodies below the base have parents");
            ws.kin.x_world[i] = ws.kin.x_world[p].compose(&ws.kin.x_up[i]);
        }
        lead
    } else {
        Vec::new()
    };
    for (i, b) in model.bodies.iter().enumerate() {
        let x = ws.kin.x_world[i];
        let s = lead.get(i).copied().unwrap_or_else(|| axis_motion(b, &x));
        let (vp, ap) = match b.parent {
            Some(p) => (ws.v[p], ws.a[p]),
            None => (Motion::zero(), a0),
        };
        let d = vp.cross_motion(s);
        let e = ap.cross_motion(s) + vp.cross_motion(d);
        let vi = vp + s.scale(v[i]);
        let ai = ap + d.scale(v[i]) + s.scale(a[i]);
        let inertia = InertiaForm::new(&b.inertia).world(&x);
        let h = inertia.apply(vi);
        ws.fc[i] = inertia.apply(ai) + vi.cross_force(h);
        ws.hc[i] = h;
        ws.idot[i] = InertiaRate::of(&inertia, vi);
        ws.ic[i] = inertia;
        ws.s[i] = s;
        ws.v[i] = vi;
        ws.a[i] = ai;
        ws.d[i] = d;
        ws.e[i] = e;
        ws.sigma[i] = S::zero();
        ws.pl[i] = [v3_zero(); 3];
        ws.lam[i] = v3_zero();
    }
}

/// Subtracts the contact forces and records their sums on the bodies.
fn add_contacts<S: Scalar>(ws: &mut WorldWorkspace<S>, contacts: &[ContactRow], lambda: &[S]) {
    let rows: usize = contacts.iter().map(|c| c.axes.count()).sum();
    assert_eq!(lambda.len(), rows, "lambda has the wrong length");
    let mut row0 = 0;
    for c in contacts {
        let m = c.axes.count();
        if let Some(b) = c.site.body {
            let l = mat_t_vec(&ws.frame, world_rows(c, &lambda[row0..row0 + m]));
            let p = ws.kin.x_world[b].act_point(v3_const(c.site.point));
            ws.fc[b] = ws.fc[b]
                - Force {
                    n: cross(p, l),
                    f: l,
                };
            ws.sigma[b] += dot(p, l);
            for (r, row) in ws.pl[b].iter_mut().enumerate() {
                *row = add(*row, scale(l[r], p));
            }
            ws.lam[b] = add(ws.lam[b], l);
        }
        row0 += m;
    }
}

/// Subtree sums, leaves first.
fn accumulate<S: Scalar>(model: &Model, ws: &mut WorldWorkspace<S>) {
    for i in (0..model.nv()).rev() {
        if let Some(p) = model.bodies[i].parent {
            ws.ic[p] = ws.ic[p].add(&ws.ic[i]);
            ws.idot[p] = ws.idot[p].add(&ws.idot[i]);
            ws.hc[p] = ws.hc[p] + ws.hc[i];
            ws.fc[p] = ws.fc[p] + ws.fc[i];
            let si = ws.sigma[i];
            ws.sigma[p] += si;
            let pli = ws.pl[i];
            for (row, r) in ws.pl[p].iter_mut().zip(pli) {
                *row = add(*row, r);
            }
            ws.lam[p] = add(ws.lam[p], ws.lam[i]);
        }
    }
}

/// `a·f` for a force-like `a` and motion-like `m`.
fn pair<S: Scalar>(f: &Force<S>, m: &Motion<S>) -> S {
    m.dot_force(*f)
}

/// The torque Jacobians from the accumulated workspace.
fn torque_jacobians<S: Scalar>(model: &Model, ws: &WorldWorkspace<S>, dq: &mut [S], dv: &mut [S]) {
    let n = model.nv();
    assert_eq!(dq.len(), n * n, "dtau/dq has the wrong size");
    assert_eq!(dv.len(), n * n, "dtau/dv has the wrong size");
    dq.iter_mut().for_each(|x| *x = S::zero());
    dv.iter_mut().for_each(|x| *x = S::zero());
    let two = S::constant(2.0);
    // column k, rows i ⪯ k: S_i · (the subtree-of-k force variations)
    for k in 0..n {
        let (s, d, e) = (ws.s[k], ws.d[k], ws.e[k]);
        let (ic, idot, hc) = (&ws.ic[k], &ws.idot[k], ws.hc[k]);
        let w = s.w;
        let contact = Force {
            n: sub(scale(ws.sigma[k], w), mat_vec(&ws.pl[k], w)),
            f: cross(w, ws.lam[k]),
        };
        // İ d + d ×* H in one: (ī d.ω + d.ω × H.n + (ḣ - H.f) × d.ν, d.ω × (ḣ + H.f))
        let bd = Force {
            n: add(
                add(mat_vec(&idot.i, d.w), cross(d.w, hc.n)),
                cross(sub(idot.h, hc.f), d.v),
            ),
            f: cross(d.w, add(idot.h, hc.f)),
        };
        let fq = s.cross_force(ws.fc[k]) + ic.apply(e) + bd + contact;
        let id = ic.apply(d);
        let fv = Force {
            n: scale(two, id.n),
            f: scale(two, id.f),
        } + idot.apply(s)
            + s.cross_force(hc);
        let mut j = Some(k);
        while let Some(i) = j {
            dq[i + n * k] = pair(&fq, &ws.s[i]);
            dv[i + n * k] = pair(&fv, &ws.s[i]);
            j = model.bodies[i].parent;
        }
    }
    // row i, columns k ≺ i: u_i · e_k + w_i · d_k (+ contact term)
    for i in 0..n {
        let s = ws.s[i];
        let u = ws.ic[i].apply(s);
        let u2 = Force {
            n: scale(two, u.n),
            f: scale(two, u.f),
        };
        let hs = s.cross_force(ws.hc[i]);
        let w = ws.idot[i].apply(s) - hs;
        let z = add(
            sub(scale(ws.sigma[i], s.w), mat_t_vec(&ws.pl[i], s.w)),
            cross(ws.lam[i], s.v),
        );
        let mut j = model.bodies[i].parent;
        while let Some(k) = j {
            dq[i + n * k] = pair(&u, &ws.e[k]) + pair(&w, &ws.d[k]) + dot(z, ws.s[k].w);
            dv[i + n * k] = pair(&u2, &ws.d[k]) + pair(&w, &ws.s[k]);
            j = model.bodies[k].parent;
        }
    }
}

/// `∂τ/∂q`, `∂τ/∂v` of `τ = RNEA(q, v, a)`, column-major `nv × nv`
/// (`dq[i + nv j] = ∂τ_i/∂q_j`).
pub fn rnea_derivatives<S: Scalar>(
    model: &Model,
    ws: &mut WorldWorkspace<S>,
    q: &[S],
    v: &[S],
    a: &[S],
    dq: &mut [S],
    dv: &mut [S],
) {
    forward(model, ws, q, v, a, &[], true);
    accumulate(model, ws);
    torque_jacobians(model, ws, dq, dv);
}

/// The contact inverse-dynamics residual's Jacobians: `∂τ_c/∂q`, `∂τ_c/∂v`
/// (`nv × nv`) of `τ_c = RNEA(q, v, a) - Jcᵀ λ` and `∂a_c/∂q`, `∂a_c/∂v`
/// (`rows × nv`) of `a_c = Jc a + Jċ v`, all column-major.
#[allow(clippy::too_many_arguments)]
pub fn contact_id_derivatives<S: Scalar>(
    model: &Model,
    ws: &mut WorldWorkspace<S>,
    q: &[S],
    v: &[S],
    a: &[S],
    contacts: &[ContactRow],
    lambda: &[S],
    out: [&mut [S]; 4],
) {
    let [dtq, dtv, daq, dav] = out;
    forward(model, ws, q, v, a, contacts, true);
    add_contacts(ws, contacts, lambda);
    accumulate(model, ws);
    torque_jacobians(model, ws, dtq, dtv);
    points::contact_acceleration_jacobians(model, ws, contacts, daq, dav);
}

/// Which residual's Jacobians [`jacobian_blocks`] computes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Residual {
    /// `x = [q, v, a]` → `[∂τ/∂q, ∂τ/∂v]` ([`rnea_derivatives`]).
    Rnea,
    /// `x = [q, v, a, λ]` → `[∂τ_c/∂q, ∂τ_c/∂v, ∂a_c/∂q, ∂a_c/∂v]`
    /// ([`contact_id_derivatives`]).
    ContactId,
    /// `x = [q, d, u, Λ]` → `[∂(H d - Jcᵀ Λ)/∂q, ∂(Jc u)/∂q]`
    /// ([`impact_derivatives`]).
    Impact,
}

/// The Jacobian blocks of `which` at `x`, concatenated column-major blocks
/// (the layouts of the compiled functions).
///
/// # Panics
/// If `x` is shorter than `3 nv` plus the contact rows (for
/// [`Residual::Rnea`], exactly `3 nv`).
pub fn jacobian_blocks<S: Scalar>(
    model: &Model,
    contacts: &[ContactRow],
    which: Residual,
    x: &[S],
) -> Vec<S> {
    let n = model.nv();
    let r: usize = contacts.iter().map(|c| c.axes.count()).sum();
    let mut ws = WorldWorkspace::new(model);
    let (q, second, third) = (&x[..n], &x[n..2 * n], &x[2 * n..3 * n]);
    let mut o = vec![S::zero(); 2 * n * n];
    let (tq, tv) = o.split_at_mut(n * n);
    match which {
        Residual::Rnea => rnea_derivatives(model, &mut ws, q, second, third, tq, tv),
        Residual::ContactId => {
            let mut acc = vec![S::zero(); 2 * r * n];
            let (aq, av) = acc.split_at_mut(r * n);
            let lam = &x[3 * n..];
            let out = [tq, tv, aq, av];
            contact_id_derivatives(model, &mut ws, q, second, third, contacts, lam, out);
            o.extend_from_slice(&acc);
        }
        Residual::Impact => {
            let mut vel = vec![S::zero(); r * n];
            let imp = &x[3 * n..];
            impact_derivatives(
                model, &mut ws, q, second, third, contacts, imp, tq, &mut vel,
            );
            o.truncate(n * n);
            o.extend_from_slice(&vel);
        }
    }
    o
}
