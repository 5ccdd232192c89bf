//! Task-space kinematics over any [`Scalar`]: world positions and linear
//! velocities of points fixed in links ("frames") and the centre of mass.
//! The compiled `task_kinematics` / `task_hess` functions differentiate
//! exactly this code; see the runtime's `TaskSpace` for the conventions.

use crate::dynamics::algo::{Workspace, forward_pass, kinematics};
use crate::dynamics::scalar::Scalar;
use crate::dynamics::spatial::{add, cross, mat_vec, scale, v3_const, v3_zero};
use crate::model::{ContactSite, Model};

/// Positions `pos` and velocities `vel` (length `3 × sites`, xyz per site,
/// world axes) of the frame points `sites`, and the centre of mass `com`
/// of the moving bodies, at `(q, v)`.
#[allow(clippy::too_many_arguments)]
pub fn task_kinematics<S: Scalar>(
    model: &Model,
    ws: &mut Workspace<S>,
    q: &[S],
    v: &[S],
    sites: &[ContactSite],
    pos: &mut [S],
    vel: &mut [S],
    com: &mut [S; 3],
) {
    assert_eq!(pos.len(), 3 * sites.len(), "pos has the wrong length");
    assert_eq!(vel.len(), 3 * sites.len(), "vel has the wrong length");
    kinematics(model, ws, q);
    forward_pass(model, ws, v, None, false);
    for (k, site) in sites.iter().enumerate() {
        let o = v3_const::<S>(site.point);
        let (p, pd) = match site.body {
            Some(b) => {
                let x = &ws.x_world[b];
                let vb = &ws.v[b];
                (x.act_point(o), mat_vec(&x.r, add(vb.v, cross(vb.w, o))))
            }
            None => (o, v3_zero()),
        };
        pos[3 * k..3 * k + 3].copy_from_slice(&p);
        vel[3 * k..3 * k + 3].copy_from_slice(&pd);
    }
    *com = centre_of_mass(model, ws);
}

/// The centre of mass of the moving bodies (after [`kinematics`]):
/// `Σ m_b (R_b c_b + p_b) / M = Σ (R_b h_b + m_b p_b) / M`.
pub fn centre_of_mass<S: Scalar>(model: &Model, ws: &Workspace<S>) -> [S; 3] {
    let total = model.moving_mass();
    let mut c = v3_zero::<S>();
    if total <= 0.0 {
        return c;
    }
    for (b, body) in model.bodies.iter().enumerate() {
        if body.inertia.m == 0.0 {
            continue;
        }
        let x = &ws.x_world[b];
        let first = add(
            mat_vec(&x.r, v3_const(body.inertia.h)),
            scale(S::constant(body.inertia.m), x.p),
        );
        c = add(c, first);
    }
    scale(S::constant(1.0 / total), c)
}
