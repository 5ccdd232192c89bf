//! The contact points' Jacobians of the analytical derivatives: the
//! classical accelerations' `∂/∂q`, `∂/∂v` (contact inverse dynamics) and
//! the velocities' `∂/∂q` (impacts), from the world-frame pass of the
//! parent module, and the impact residual's Jacobians.

use super::{WorldWorkspace, accumulate, add_contacts, at, forward, torque_jacobians};
use crate::dynamics::algo::ContactRow;
use crate::dynamics::scalar::Scalar;
use crate::dynamics::spatial::{Motion, add, cross, mat_vec, scale, v3_const};
use crate::model::Model;

/// The impact residual's q-Jacobians: `∂(H d - Jcᵀ Λ)/∂q` (`nv × nv`) and
/// `∂(Jc u)/∂q` (`rows × nv`), column-major.
#[allow(clippy::too_many_arguments)]
pub fn impact_derivatives<S: Scalar>(
    model: &Model,
    ws: &mut WorldWorkspace<S>,
    q: &[S],
    d: &[S],
    u: &[S],
    contacts: &[ContactRow],
    impulse: &[S],
    dtau_dq: &mut [S],
    dvel_dq: &mut [S],
) {
    let n = model.nv();
    let zero = vec![S::zero(); n];
    let mut unused = vec![S::zero(); n * n];
    forward(model, ws, q, &zero, d, contacts, false);
    add_contacts(ws, contacts, impulse);
    accumulate(model, ws);
    torque_jacobians(model, ws, dtau_dq, &mut unused);
    // the contact points' velocities with v = u
    assert_eq!(u.len(), n, "u has the wrong length");
    for (i, b) in model.bodies.iter().enumerate() {
        let vp = b.parent.map_or(Motion::zero(), |p| ws.v[p]);
        ws.d[i] = vp.cross_motion(ws.s[i]);
        ws.v[i] = vp + ws.s[i].scale(u[i]);
    }
    let rows: usize = contacts.iter().map(|c| c.axes.count()).sum();
    assert_eq!(dvel_dq.len(), rows * n, "dvel/dq has the wrong size");
    dvel_dq.iter_mut().for_each(|x| *x = S::zero());
    let mut row0 = 0;
    for c in contacts {
        if let Some(b) = c.site.body {
            let p = ws.kin.x_world[b].act_point(v3_const(c.site.point));
            let pd = at(&ws.v[b], p);
            let mut j = Some(b);
            while let Some(k) = j {
                let col = mat_vec(&ws.frame, add(cross(ws.s[k].w, pd), at(&ws.d[k], p)));
                for (m, ax) in c.axes.indices().enumerate() {
                    dvel_dq[row0 + m + rows * k] = col[ax];
                }
                j = model.bodies[k].parent;
            }
        }
        row0 += c.axes.count();
    }
}

/// `∂a_c/∂q`, `∂a_c/∂v` of the contact points' classical accelerations
/// (after the forward pass): with `ṗ` and `p̈` the point's velocity and
/// acceleration (gravity offset included), `∂p̈/∂q_k = ω_k × p̈ + e_k(p) +
/// 2 d_k.ω × ṗ` and `∂p̈/∂q̇_k = 2 (d_k(p) + ω_k × ṗ)` for `k ⪯ body`.
pub(super) fn contact_acceleration_jacobians<S: Scalar>(
    model: &Model,
    ws: &WorldWorkspace<S>,
    contacts: &[ContactRow],
    daq: &mut [S],
    dav: &mut [S],
) {
    let n = model.nv();
    let rows: usize = contacts.iter().map(|c| c.axes.count()).sum();
    assert_eq!(daq.len(), rows * n, "dacc/dq has the wrong size");
    assert_eq!(dav.len(), rows * n, "dacc/dv has the wrong size");
    daq.iter_mut().for_each(|x| *x = S::zero());
    dav.iter_mut().for_each(|x| *x = S::zero());
    let two = S::constant(2.0);
    let mut row0 = 0;
    for c in contacts {
        if let Some(b) = c.site.body {
            let p = ws.kin.x_world[b].act_point(v3_const(c.site.point));
            let (vb, ab) = (&ws.v[b], &ws.a[b]);
            let pd = at(vb, p);
            let pdd = add(at(ab, p), cross(vb.w, pd));
            let mut j = Some(b);
            while let Some(k) = j {
                let (s, d, e) = (&ws.s[k], &ws.d[k], &ws.e[k]);
                let cq = add(add(cross(s.w, pdd), at(e, p)), scale(two, cross(d.w, pd)));
                let cv = scale(two, add(at(d, p), cross(s.w, pd)));
                // back to world axes
                let (cq, cv) = (mat_vec(&ws.frame, cq), mat_vec(&ws.frame, cv));
                for (m, ax) in c.axes.indices().enumerate() {
                    daq[row0 + m + rows * k] = cq[ax];
                    dav[row0 + m + rows * k] = cv[ax];
                }
                j = model.bodies[k].parent;
            }
        }
        row0 += c.axes.count();
    }
}
