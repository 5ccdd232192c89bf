//! The dynamics algorithms, written once over any [`Scalar`]: RNEA, CRBA,
//! contact Jacobians and drift, and mRNEAc (the seed paper's Algorithm 1
//! extended with contact forces and contact accelerations).
//!
//! Every function takes a preallocated [`Workspace`] and writes into
//! caller-provided slices: nothing allocates. Matrices are column-major
//! slices (`m[i + rows * j]` is row `i`, column `j`).

use crate::dynamics::scalar::Scalar;
use crate::dynamics::spatial::{
    Force, Inertia, M3, Motion, Placement, V3, add, axis_angle, cross, dot, mat_t_vec, mat_vec,
    scale, sub, v3_const, v3_zero,
};
use crate::model::{ContactSite, JointKind, Model};
use rbdgen_runtime::{Axes, Contact, GRAVITY};

/// A contact resolved against a model: where the point is, which axes count.
#[derive(Clone, Copy, Debug)]
pub struct ContactRow {
    /// Body and point.
    pub site: ContactSite,
    /// Constrained world axes.
    pub axes: Axes,
}

/// A contact whose link the model does not have.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "contact '{contact}' names link '{link}', which the model does not have; use one of its link names"
)]
pub struct UnknownLink {
    /// The contact.
    pub contact: String,
    /// The link it names.
    pub link: String,
}

/// Resolves `contacts` against `model`; the error names the first contact
/// whose link the model does not have.
pub fn resolve_contacts(
    model: &Model,
    contacts: &[Contact],
) -> Result<Vec<ContactRow>, UnknownLink> {
    contacts
        .iter()
        .map(|c| {
            model
                .contact_site(c)
                .map(|site| ContactRow { site, axes: c.axes })
                .ok_or_else(|| UnknownLink {
                    contact: c.name.clone(),
                    link: c.link.clone(),
                })
        })
        .collect()
}

/// Scratch state for the algorithms, one entry per body.
#[derive(Clone, Debug)]
pub struct Workspace<S> {
    /// Body placement in its parent body (joint included).
    pub x_up: Vec<Placement<S>>,
    /// Body placement in the world.
    pub x_world: Vec<Placement<S>>,
    /// Body spatial velocities (body frame).
    pub v: Vec<Motion<S>>,
    /// Body spatial accelerations (body frame).
    pub a: Vec<Motion<S>>,
    /// mRNEAc's virtual velocities `w` (body frame).
    pub w: Vec<Motion<S>>,
    /// Body forces (body frame).
    pub f: Vec<Force<S>>,
    /// Composite inertias (body frame).
    pub ic: Vec<Inertia<S>>,
}

impl<S: Scalar> Workspace<S> {
    /// A workspace for `model`.
    pub fn new(model: &Model) -> Self {
        let n = model.nb();
        Workspace {
            x_up: vec![Placement::identity(); n],
            x_world: vec![Placement::identity(); n],
            v: vec![Motion::zero(); n],
            a: vec![Motion::zero(); n],
            w: vec![Motion::zero(); n],
            f: vec![Force::zero(); n],
            ic: vec![Inertia::zero(); n],
        }
    }
}

/// The joint's motion subspace as a spatial motion.
fn subspace<S: Scalar>(j: &JointKind) -> Motion<S> {
    match *j {
        JointKind::Revolute { axis } => Motion {
            w: v3_const(axis),
            v: v3_zero(),
        },
        JointKind::Prismatic { axis } => Motion {
            w: v3_zero(),
            v: v3_const(axis),
        },
    }
}

/// `S_iᵀ f`.
fn project<S: Scalar>(j: &JointKind, f: &Force<S>) -> S {
    match *j {
        JointKind::Revolute { axis } => dot(v3_const(axis), f.n),
        JointKind::Prismatic { axis } => dot(v3_const(axis), f.f),
    }
}

/// The joint placement at coordinate value `q`.
fn joint_placement<S: Scalar>(j: &JointKind, q: S) -> Placement<S> {
    match *j {
        JointKind::Revolute { axis } => Placement {
            r: axis_angle(axis, q),
            p: v3_zero(),
        },
        JointKind::Prismatic { axis } => Placement {
            r: crate::dynamics::spatial::m3_const(&crate::dynamics::spatial::IDENTITY3),
            p: scale(q, v3_const(axis)),
        },
    }
}

/// Body `b`'s value of a coordinate vector `x` (`q` with `offset`, else a
/// velocity, acceleration or multiplier): its own coordinate's, or for a
/// coupled mimic joint `multiplier · x_leader (+ offset)`.
fn body_value<S: Scalar>(model: &Model, b: usize, x: &[S], offset: bool) -> S {
    if !model.has_mimic() {
        return x[b];
    }
    let c = &model.coupling[b];
    if !c.mimic {
        return x[c.coordinate];
    }
    let y = S::constant(c.multiplier) * x[c.coordinate];
    if offset && c.offset != 0.0 {
        y + S::constant(c.offset)
    } else {
        y
    }
}

/// Adds body `b`'s generalized force `f` to its coordinate's (times the
/// multiplier for a coupled mimic joint): `τ_leader += multiplier · τ_mimic`.
fn project_onto<S: Scalar>(model: &Model, b: usize, f: S, out: &mut [S]) {
    if !model.has_mimic() {
        out[b] = f;
        return;
    }
    let c = &model.coupling[b];
    if c.mimic {
        out[c.coordinate] += S::constant(c.multiplier) * f;
    } else {
        out[c.coordinate] += f;
    }
}

/// Gravity as a fictitious base acceleration: `a_0 = -a_g = +9.81 ẑ`.
fn gravity_offset<S: Scalar>() -> Motion<S> {
    Motion {
        w: v3_zero(),
        v: v3_const([0.0, 0.0, GRAVITY]),
    }
}

/// Forward kinematics: body placements in their parents and in the world.
pub fn kinematics<S: Scalar>(model: &Model, ws: &mut Workspace<S>, q: &[S]) {
    assert_eq!(q.len(), model.nv(), "q has the wrong length");
    for (i, b) in model.bodies.iter().enumerate() {
        let xt = Placement::constant(&b.x_tree);
        ws.x_up[i] = xt.compose(&joint_placement(&b.joint, body_value(model, i, q, true)));
        ws.x_world[i] = match b.parent {
            Some(p) => ws.x_world[p].compose(&ws.x_up[i]),
            None => ws.x_up[i],
        };
    }
}

/// Velocities and accelerations of every body (after [`kinematics`]).
/// `qdd = None` means zero joint accelerations; `gravity` adds the `-a_g`
/// base acceleration.
pub(crate) fn forward_pass<S: Scalar>(
    model: &Model,
    ws: &mut Workspace<S>,
    qd: &[S],
    qdd: Option<&[S]>,
    gravity: bool,
) {
    assert_eq!(qd.len(), model.nv(), "v has the wrong length");
    for (i, b) in model.bodies.iter().enumerate() {
        let s = subspace::<S>(&b.joint);
        let (vp, ap) = match b.parent {
            Some(p) => (
                ws.x_up[i].motion_to_child(ws.v[p]),
                ws.x_up[i].motion_to_child(ws.a[p]),
            ),
            None => {
                let a0 = if gravity {
                    gravity_offset()
                } else {
                    Motion::zero()
                };
                (Motion::zero(), ws.x_up[i].motion_to_child(a0))
            }
        };
        let vj = s.scale(body_value(model, i, qd, false));
        let v = vp + vj;
        let mut a = ap + v.cross_motion(vj);
        if let Some(qdd) = qdd {
            a = a + s.scale(body_value(model, i, qdd, false));
        }
        ws.v[i] = v;
        ws.a[i] = a;
    }
}

/// Inverse dynamics: `tau = H(q) qdd + C(q, qd)`; `qdd = None` gives `C`.
/// `H` includes the armature (`tau += armature .* qdd`, as Pinocchio).
pub fn rnea<S: Scalar>(
    model: &Model,
    ws: &mut Workspace<S>,
    q: &[S],
    qd: &[S],
    qdd: Option<&[S]>,
    tau: &mut [S],
) {
    assert_eq!(tau.len(), model.nv(), "tau has the wrong length");
    kinematics(model, ws, q);
    forward_pass(model, ws, qd, qdd, true);
    for (i, b) in model.bodies.iter().enumerate() {
        let inertia = Inertia::constant(&b.inertia);
        let iv = inertia.apply(ws.v[i]);
        ws.f[i] = inertia.apply(ws.a[i]) + ws.v[i].cross_force(iv);
    }
    if model.has_mimic() {
        tau.iter_mut().for_each(|t| *t = S::zero());
    }
    for i in (0..model.nb()).rev() {
        let b = &model.bodies[i];
        let mut t = project(&b.joint, &ws.f[i]);
        if let Some(qdd) = qdd
            && b.armature != 0.0
        {
            t += S::constant(b.armature) * body_value(model, i, qdd, false);
        }
        project_onto(model, i, t, tau);
        if let Some(p) = b.parent {
            let fp = ws.x_up[i].force_to_parent(ws.f[i]);
            ws.f[p] = ws.f[p] + fp;
        }
    }
}

/// Composite-rigid-body algorithm: the full symmetric mass matrix `H(q)`,
/// column-major `nv × nv`.
pub fn crba<S: Scalar>(model: &Model, ws: &mut Workspace<S>, q: &[S], h: &mut [S]) {
    let n = model.nv();
    assert_eq!(h.len(), n * n, "H has the wrong size");
    if model.has_mimic() {
        return crba_coupled(model, ws, q, h);
    }
    kinematics(model, ws, q);
    h.iter_mut().for_each(|e| *e = S::zero());
    for (i, b) in model.bodies.iter().enumerate() {
        ws.ic[i] = Inertia::constant(&b.inertia);
    }
    for i in (0..n).rev() {
        if let Some(p) = model.bodies[i].parent {
            let ip = ws.ic[i].to_parent(&ws.x_up[i]);
            ws.ic[p] = ws.ic[p].add(&ip);
        }
    }
    for i in 0..n {
        let bi = &model.bodies[i];
        let mut f = ws.ic[i].apply(subspace(&bi.joint));
        h[i + n * i] = project(&bi.joint, &f);
        if bi.armature != 0.0 {
            h[i + n * i] += S::constant(bi.armature);
        }
        let mut j = i;
        while let Some(p) = model.bodies[j].parent {
            f = ws.x_up[j].force_to_parent(f);
            j = p;
            let hij = project(&model.bodies[j].joint, &f);
            h[i + n * j] = hij;
            h[j + n * i] = hij;
        }
    }
}

/// [`crba`] with coupled mimic joints: `H = Gᵀ H_bodies G` (`G` maps the
/// coordinates to every body's joint rate), accumulated pair by pair.
fn crba_coupled<S: Scalar>(model: &Model, ws: &mut Workspace<S>, q: &[S], h: &mut [S]) {
    let (n, nb) = (model.nv(), model.nb());
    kinematics(model, ws, q);
    h.iter_mut().for_each(|e| *e = S::zero());
    for (i, b) in model.bodies.iter().enumerate() {
        ws.ic[i] = Inertia::constant(&b.inertia);
    }
    for i in (0..nb).rev() {
        if let Some(p) = model.bodies[i].parent {
            let ip = ws.ic[i].to_parent(&ws.x_up[i]);
            ws.ic[p] = ws.ic[p].add(&ip);
        }
    }
    let weight = |b: usize| {
        let c = &model.coupling[b];
        (c.coordinate, c.multiplier)
    };
    for i in 0..nb {
        let bi = &model.bodies[i];
        let (ci, mi) = weight(i);
        let mut f = ws.ic[i].apply(subspace(&bi.joint));
        let hii = project(&bi.joint, &f);
        let add = |h: &mut [S], r: usize, c: usize, w: f64, x: S| {
            h[r + n * c] += if w == 1.0 { x } else { S::constant(w) * x };
        };
        add(h, ci, ci, mi * mi, hii);
        if bi.armature != 0.0 {
            h[ci + n * ci] += S::constant(bi.armature);
        }
        let mut j = i;
        while let Some(p) = model.bodies[j].parent {
            f = ws.x_up[j].force_to_parent(f);
            j = p;
            let hij = project(&model.bodies[j].joint, &f);
            let (cj, mj) = weight(j);
            add(h, ci, cj, mi * mj, hij);
            add(h, cj, ci, mi * mj, hij);
        }
    }
}

/// World position of a contact point and the world rotation of its body.
fn site_world<S: Scalar>(ws: &Workspace<S>, site: &ContactSite) -> Option<(M3<S>, V3<S>)> {
    let b = site.body?;
    let x = &ws.x_world[b];
    Some((x.r, x.act_point(v3_const(site.point))))
}

/// Contact Jacobian (after [`kinematics`] has run or is run here): world-
/// aligned linear velocity Jacobian of each contact point, rows in
/// contact-then-axis order, column-major `rows × nv`.
pub fn contact_jacobian<S: Scalar>(
    model: &Model,
    ws: &mut Workspace<S>,
    q: &[S],
    contacts: &[ContactRow],
    jac: &mut [S],
) {
    let n = model.nv();
    let rows: usize = contacts.iter().map(|c| c.axes.count()).sum();
    assert_eq!(jac.len(), rows * n, "Jc has the wrong size");
    kinematics(model, ws, q);
    jac.iter_mut().for_each(|e| *e = S::zero());
    let mut row0 = 0;
    for c in contacts {
        if let Some((_, pw)) = site_world(ws, &c.site) {
            let mut j = c.site.body;
            while let Some(jj) = j {
                let b = &model.bodies[jj];
                let x = &ws.x_world[jj];
                let axis_w = mat_vec(&x.r, v3_const(b.joint.axis()));
                let col = match b.joint {
                    JointKind::Revolute { .. } => cross(axis_w, sub(pw, x.p)),
                    JointKind::Prismatic { .. } => axis_w,
                };
                if model.has_mimic() {
                    // column of the body's coordinate, times its multiplier
                    let cp = &model.coupling[jj];
                    for (k, ax) in c.axes.indices().enumerate() {
                        let e = &mut jac[row0 + k + rows * cp.coordinate];
                        *e += if cp.mimic {
                            S::constant(cp.multiplier) * col[ax]
                        } else {
                            col[ax]
                        };
                    }
                } else {
                    for (k, ax) in c.axes.indices().enumerate() {
                        jac[row0 + k + rows * jj] = col[ax];
                    }
                }
                j = b.parent;
            }
        }
        row0 += c.axes.count();
    }
}

/// World positions of the contact points, in the contacts' declared axes
/// (the rows of [`contact_jacobian`], which is their derivative in `q`).
pub fn contact_positions<S: Scalar>(
    model: &Model,
    ws: &mut Workspace<S>,
    q: &[S],
    contacts: &[ContactRow],
    p: &mut [S],
) {
    let rows: usize = contacts.iter().map(|c| c.axes.count()).sum();
    assert_eq!(p.len(), rows, "positions have the wrong length");
    kinematics(model, ws, q);
    let mut row0 = 0;
    for c in contacts {
        let pw = match site_world(ws, &c.site) {
            Some((_, pw)) => pw,
            // a point on the world body
            None => v3_const(c.site.point),
        };
        for (k, ax) in c.axes.indices().enumerate() {
            p[row0 + k] = pw[ax];
        }
        row0 += c.axes.count();
    }
}

/// Classical acceleration of a body-fixed point `p` (body frame) given the
/// body's spatial velocity and acceleration, still in body coordinates.
fn point_acceleration<S: Scalar>(v: &Motion<S>, a: &Motion<S>, p: V3<S>) -> V3<S> {
    let vp = add(v.v, cross(v.w, p));
    add(add(a.v, cross(a.w, p)), cross(v.w, vp))
}

/// Contact drift `Jċ qd`: classical acceleration of each contact point at
/// `qdd = 0` without gravity, world axes, contact-then-axis order.
pub fn contact_drift<S: Scalar>(
    model: &Model,
    ws: &mut Workspace<S>,
    q: &[S],
    qd: &[S],
    contacts: &[ContactRow],
    drift: &mut [S],
) {
    let rows: usize = contacts.iter().map(|c| c.axes.count()).sum();
    assert_eq!(drift.len(), rows, "drift has the wrong length");
    kinematics(model, ws, q);
    forward_pass(model, ws, qd, None, false);
    let mut row0 = 0;
    for c in contacts {
        let acc = match c.site.body {
            Some(b) => {
                let ab = point_acceleration(&ws.v[b], &ws.a[b], v3_const(c.site.point));
                mat_vec(&ws.x_world[b].r, ab)
            }
            None => v3_zero(),
        };
        for (k, ax) in c.axes.indices().enumerate() {
            drift[row0 + k] = acc[ax];
        }
        row0 += c.axes.count();
    }
}

/// mRNEAc: `muᵀ (RNEA(q, qd, qdd) - Jcᵀ lambda) + piᵀ (Jc qdd + drift)` in
/// one O(n) pass (the seed paper's Algorithm 1 with contact forces and
/// contact accelerations). `lambda` and `pi` have one entry per contact row.
#[allow(clippy::too_many_arguments)]
pub fn mrneac<S: Scalar>(
    model: &Model,
    ws: &mut Workspace<S>,
    q: &[S],
    qd: &[S],
    qdd: &[S],
    contacts: &[ContactRow],
    lambda: &[S],
    mu: &[S],
    pi: &[S],
) -> S {
    mrneac_with_gravity(model, ws, q, qd, qdd, contacts, lambda, mu, pi, true)
}

/// [`mrneac`] with gravity switched on or off. Without gravity (and with
/// `qd = 0`) it is the impact map's residual: `muᵀ (H qdd - Jcᵀ lambda) +
/// piᵀ Jc qdd`.
#[allow(clippy::too_many_arguments)]
pub fn mrneac_with_gravity<S: Scalar>(
    model: &Model,
    ws: &mut Workspace<S>,
    q: &[S],
    qd: &[S],
    qdd: &[S],
    contacts: &[ContactRow],
    lambda: &[S],
    mu: &[S],
    pi: &[S],
    gravity: bool,
) -> S {
    let rows: usize = contacts.iter().map(|c| c.axes.count()).sum();
    assert_eq!(lambda.len(), rows, "lambda has the wrong length");
    assert_eq!(pi.len(), rows, "pi has the wrong length");
    assert_eq!(mu.len(), model.nv(), "mu has the wrong length");
    kinematics(model, ws, q);
    forward_pass(model, ws, qd, Some(qdd), gravity);
    let mut s = S::zero();
    for (i, b) in model.bodies.iter().enumerate() {
        let sw = subspace::<S>(&b.joint).scale(body_value(model, i, mu, false));
        ws.w[i] = match b.parent {
            Some(p) => ws.x_up[i].motion_to_child(ws.w[p]) + sw,
            None => sw,
        };
        let inertia = Inertia::constant(&b.inertia);
        let iv = inertia.apply(ws.v[i]);
        ws.f[i] = inertia.apply(ws.a[i]) + ws.v[i].cross_force(iv);
    }
    let mut row0 = 0;
    for c in contacts {
        if let Some(b) = c.site.body {
            let p = v3_const::<S>(c.site.point);
            let r = ws.x_world[b].r;
            // contact force on the body: lambda (world) -> body frame at p
            let mut lw = v3_zero::<S>();
            let mut piw = v3_zero::<S>();
            for (k, ax) in c.axes.indices().enumerate() {
                lw[ax] = lambda[row0 + k];
                piw[ax] = pi[row0 + k];
            }
            let fb = mat_t_vec(&r, lw);
            let fext = Force {
                n: cross(p, fb),
                f: fb,
            };
            ws.f[b] = ws.f[b] - fext;
            // contact acceleration (world), gravity offset removed
            let ab = point_acceleration(&ws.v[b], &ws.a[b], p);
            let mut aw = mat_vec(&r, ab);
            if gravity {
                aw[2] -= S::constant(GRAVITY);
            }
            s += dot(piw, aw);
        }
        row0 += c.axes.count();
    }
    for (i, b) in model.bodies.iter().enumerate() {
        s += ws.w[i].dot_force(ws.f[i]);
        if b.armature != 0.0 {
            // armature sits on coordinates' own bodies only
            let c = model.coupling[i].coordinate;
            s += mu[c] * S::constant(b.armature) * qdd[c];
        }
    }
    s
}
