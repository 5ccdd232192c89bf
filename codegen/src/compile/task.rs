//! The task-space functions ([`Function::TaskKinematics`],
//! [`Function::TaskHess`]) traced from [`crate::dynamics::task`]: the values
//! once, their q-Jacobians by sparse forward mode (each node carries only
//! the coordinates it depends on, so a foot's rows cost its leg and the
//! root), the contracted Hessian by forward-over-reverse.

use crate::compile::ad;
use crate::compile::ir::{Graph, NodeId, Sym};
use crate::compile::lanes::{Elem, LaneGraph, LaneTangent};
use crate::compile::signature::Function;
use crate::compile::tangents::{Layout, forward_any};
use crate::dynamics::algo::Workspace;
use crate::dynamics::task::task_kinematics;
use crate::model::{ContactSite, Model};

/// Traces `f` (a task function) for the frame points `sites`: the graph,
/// the lane graph (when given), the input count and the outputs.
pub(crate) fn trace(
    model: &Model,
    sites: &[ContactSite],
    f: Function,
    mut lg: Option<LaneGraph>,
) -> (Graph, Option<LaneGraph>, usize, Vec<Elem>) {
    let n = model.nv();
    let t = 3 * sites.len();
    let ni: usize = f.inputs(n, t).iter().map(|x| x.1).sum();
    let ((vals, s, ins), mut g) = crate::compile::ir::trace(|| {
        let x: Vec<Sym> = (0..ni).map(Sym::input).collect();
        let mut ws = Workspace::<Sym>::new(model);
        let zero = <Sym as crate::Scalar>::zero();
        let (mut pos, mut vel, mut com) = (vec![zero; t], vec![zero; t], [zero; 3]);
        task_kinematics(
            model,
            &mut ws,
            &x[..n],
            &x[n..2 * n],
            sites,
            &mut pos,
            &mut vel,
            &mut com,
        );
        let s = (f == Function::TaskHess).then(|| {
            let (wp, wv, wc) = (
                &x[2 * n..2 * n + t],
                &x[2 * n + t..2 * n + 2 * t],
                &x[2 * n + 2 * t..],
            );
            let mut s = zero;
            for k in 0..t {
                s += wp[k] * pos[k] + wv[k] * vel[k];
            }
            for k in 0..3 {
                s += wc[k] * com[k];
            }
            s.0
        });
        let vals: Vec<NodeId> = pos.iter().chain(&vel).chain(&com).map(|s| s.0).collect();
        (vals, s, x.iter().map(|s| s.0).collect::<Vec<NodeId>>())
    });
    let lay = Layout::new(model, 1, &lg);
    let q_seeds: Vec<(NodeId, u16)> = (0..n).map(|k| (ins[k], lay.lane(k, 0))).collect();
    let outputs = match s {
        None => jacobians(&mut g, &mut lg, (n, &lay), &q_seeds, vals),
        Some(s) => hessian(&mut g, &mut lg, (n, &lay), &q_seeds, s, &ins[..2 * n]),
    };
    (g, lg, ni, outputs)
}

/// `[pos, vel, com, pos_dq, vel_dq, com_dq]`, matrices column-major.
fn jacobians(
    g: &mut Graph,
    lg: &mut Option<LaneGraph>,
    (n, lay): (usize, &Layout),
    q_seeds: &[(NodeId, u16)],
    vals: Vec<NodeId>,
) -> Vec<Elem> {
    let m = vals.len();
    let tans = forward_any(g, lg, q_seeds, &vals);
    let zero = Elem::Scalar(g.constant(0.0));
    let mut o: Vec<Elem> = vals.into_iter().map(Elem::Scalar).collect();
    o.resize(m + m * n, zero);
    let t = (m - 3) / 2;
    for (i, tan) in tans.iter().enumerate() {
        for &(lane, node) in tan {
            let j = lay.coord(lane).1;
            // rows of pos_dq, vel_dq: t each; com_dq: 3
            let idx = if i < t {
                m + i + t * j
            } else if i < 2 * t {
                m + t * n + (i - t) + t * j
            } else {
                m + 2 * t * n + (i - 2 * t) + 3 * j
            };
            o[idx] = node;
        }
    }
    o
}

/// `[qq, qv]` of the scalar `s`: its gradient in `(q, v)` by reverse mode,
/// then q lanes over it (qq's lower triangle mirrored from the upper).
fn hessian(
    g: &mut Graph,
    lg: &mut Option<LaneGraph>,
    (n, lay): (usize, &Layout),
    q_seeds: &[(NodeId, u16)],
    s: NodeId,
    qv: &[NodeId],
) -> Vec<Elem> {
    let grad = ad::reverse(g, s, qv);
    let tq = forward_any(g, lg, q_seeds, &grad);
    let zero = Elem::Scalar(g.constant(0.0));
    let dense = |t: &LaneTangent, k: usize| lay.entry(t, k, zero);
    let mut o = vec![zero; 2 * n * n];
    for j in 0..n {
        for i in 0..n {
            let (a, b) = if i <= j { (i, j) } else { (j, i) };
            o[i + n * j] = dense(&tq[a], b);
            o[n * n + i + n * j] = dense(&tq[n + j], i);
        }
    }
    o
}
