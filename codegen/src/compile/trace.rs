//! Tracing the compiled functions: the primal algorithms (and the
//! analytical derivative recursions) run over [`Sym`], then reverse and
//! forward mode on the IR, forward mode with either engine (scalar tangents
//! or lane vectors); the output layouts are [`Function::outputs`]'.

use crate::compile::ad;
use crate::compile::ir::{Graph, NodeId, Sym, trace};
use crate::compile::lanes::{Elem, LaneGraph, LaneTangent};
use crate::compile::program::Program;
use crate::compile::signature::Function;
use crate::compile::tangents::{Layout, forward_any, scalars};
use crate::dynamics::algo::{self, ContactRow, Workspace};
use crate::dynamics::rnea_derivs::{self, Residual};
use crate::model::Model;

/// Traces `f`: the graph, the lane graph (with `lanes`, its width), the
/// input count and the outputs. The task functions' frames are `contacts`
/// (all three axes) then the model's extra frames ([`Model::frames`]).
pub(super) fn trace_function(
    model: &Model,
    contacts: &[ContactRow],
    f: Function,
    lanes: Option<usize>,
) -> (Graph, Option<LaneGraph>, usize, Vec<Elem>) {
    let mut lg = lanes.map(LaneGraph::new);
    if matches!(f, Function::TaskKinematics | Function::TaskHess) {
        let sites: Vec<_> = contacts
            .iter()
            .map(|c| c.site)
            .chain(model.frames.iter().map(|fr| {
                model
                    .frame_site(fr)
                    .expect("the loader checked the frames' links")
            }))
            .collect();
        return crate::compile::task::trace(model, &sites, f, lg);
    }
    let n = model.nv();
    let r: usize = contacts.iter().map(|c| c.axes.count()).sum();
    let ni: usize = f.inputs(n, r).iter().map(|x| x.1).sum();
    match f {
        Function::ContactIdDerivatives | Function::ImpactDerivatives | Function::ImpactHess => {
            return residual_function(model, contacts, f, n, r, lg);
        }
        _ => {}
    }
    let ((outs, ins), mut g) = trace(|| {
        let x: Vec<Sym> = (0..ni).map(Sym::input).collect();
        let mut ws = Workspace::<Sym>::new(model);
        let zero = <Sym as crate::Scalar>::zero();
        let (q, rest) = x.split_at(n.min(ni));
        let outs: Vec<Sym> = match f {
            Function::Rnea | Function::RneaDerivatives => {
                let mut tau = vec![zero; n];
                algo::rnea(
                    model,
                    &mut ws,
                    q,
                    &rest[..n],
                    Some(&rest[n..2 * n]),
                    &mut tau,
                );
                tau
            }
            Function::Bias => {
                let mut tau = vec![zero; n];
                algo::rnea(model, &mut ws, q, &rest[..n], None, &mut tau);
                tau
            }
            Function::Crba => {
                let mut h = vec![zero; n * n];
                algo::crba(model, &mut ws, q, &mut h);
                h
            }
            Function::ContactJacobian => {
                let mut j = vec![zero; n * r];
                algo::contact_jacobian(model, &mut ws, q, contacts, &mut j);
                j
            }
            Function::ContactDrift => {
                let mut d = vec![zero; r];
                algo::contact_drift(model, &mut ws, q, &rest[..n], contacts, &mut d);
                d
            }
            Function::ContactPositions => {
                let mut p = vec![zero; r];
                algo::contact_positions(model, &mut ws, q, contacts, &mut p);
                p
            }
            Function::ContactIdDerivatives
            | Function::ImpactDerivatives
            | Function::ImpactHess
            | Function::TaskKinematics
            | Function::TaskHess => {
                unreachable!("traced by residual_function / task::trace")
            }
            Function::Mrneac | Function::MrneacGrad | Function::MrneacHess => {
                let v = &rest[..n];
                let a = &rest[n..2 * n];
                let lambda = &rest[2 * n..2 * n + r];
                let mu = &rest[2 * n + r..3 * n + r];
                let pi = &rest[3 * n + r..];
                vec![algo::mrneac(
                    model, &mut ws, q, v, a, contacts, lambda, mu, pi,
                )]
            }
        };
        (
            outs.into_iter().map(|s| s.0).collect::<Vec<NodeId>>(),
            x.into_iter().map(|s| s.0).collect::<Vec<NodeId>>(),
        )
    });
    let outputs: Vec<Elem> = match f {
        Function::RneaDerivatives => {
            // forward mode: q and v lanes of each coordinate side by side
            let lay = Layout::new(model, 2, &lg);
            let seeds: Vec<(NodeId, u16)> = (0..2 * n)
                .map(|k| (ins[k], lay.lane(k % n, k / n)))
                .collect();
            let tans = forward_any(&mut g, &mut lg, &seeds, &outs);
            let zero = Elem::Scalar(g.constant(0.0));
            let mut o = vec![zero; 2 * n * n];
            for (i, t) in tans.iter().enumerate() {
                for &(lane, node) in t {
                    // column-major: dq[(i, j)] at i + n j; dv after n*n
                    let (block, j) = lay.coord(lane);
                    o[block * n * n + i + n * j] = node;
                }
            }
            o
        }
        Function::MrneacGrad | Function::MrneacHess => {
            let s = outs[0];
            let wrt: Vec<NodeId> = ins[..3 * n + r].to_vec();
            let grad = ad::reverse(&mut g, s, &wrt);
            if f == Function::MrneacGrad {
                std::iter::once(s).chain(grad).map(Elem::Scalar).collect()
            } else {
                hessian_blocks(model, &mut g, &mut lg, n, r, &ins, &grad)
            }
        }
        _ => outs.into_iter().map(Elem::Scalar).collect(),
    };
    (g, lg, ni, outputs)
}

/// `f` traced through the analytical recursions.
pub(super) fn analytic_function(model: &Model, contacts: &[ContactRow], f: Function) -> Program {
    let r: usize = contacts.iter().map(|c| c.axes.count()).sum();
    let ni: usize = f.inputs(model.nv(), r).iter().map(|x| x.1).sum();
    let which = match f {
        Function::RneaDerivatives => Residual::Rnea,
        Function::ContactIdDerivatives => Residual::ContactId,
        _ => Residual::Impact,
    };
    let (outs, g) = trace(|| {
        let x: Vec<Sym> = (0..ni).map(Sym::input).collect();
        let o = rnea_derivs::jacobian_blocks(model, contacts, which, &x);
        o.into_iter().map(|s| s.0).collect::<Vec<NodeId>>()
    });
    Program::extract(&g, ni, &outs)
}

/// The contact and impact residual functions. Both residuals are the
/// gradient in the multipliers of an mRNEAc-shaped scalar
/// (`s = muᵀ r1 + piᵀ r2`), so they are traced as that scalar with symbolic
/// multipliers, differentiated once in reverse (giving `r1`, `r2`, linear in
/// nothing else) and then in forward q (and v) lanes.
fn residual_function(
    model: &Model,
    contacts: &[ContactRow],
    f: Function,
    n: usize,
    r: usize,
    mut lg: Option<LaneGraph>,
) -> (Graph, Option<LaneGraph>, usize, Vec<Elem>) {
    // trace inputs: [q, v|d, a|u, lambda|impulse, mu, pi]
    let nt = 4 * n + 2 * r;
    let (ins_s, mut g) = trace(|| {
        let x: Vec<Sym> = (0..nt).map(Sym::input).collect();
        let mut ws = Workspace::<Sym>::new(model);
        let zero = <Sym as crate::Scalar>::zero();
        let (q, second, third) = (&x[..n], &x[n..2 * n], &x[2 * n..3 * n]);
        let lam = &x[3 * n..3 * n + r];
        let mu = &x[3 * n + r..4 * n + r];
        let pi = &x[4 * n + r..];
        let s = if f == Function::ContactIdDerivatives {
            algo::mrneac(model, &mut ws, q, second, third, contacts, lam, mu, pi)
        } else {
            // impact: muᵀ (H d - Jcᵀ Λ) + piᵀ Jc u, at zero velocity, no gravity
            let zv = vec![zero; n];
            let zr = vec![zero; r];
            let s1 = algo::mrneac_with_gravity(
                model, &mut ws, q, &zv, second, contacts, lam, mu, &zr, false,
            );
            let s2 = algo::mrneac_with_gravity(
                model, &mut ws, q, &zv, third, contacts, &zr, &zv, pi, false,
            );
            s1 + s2
        };
        (s.0, x.into_iter().map(|s| s.0).collect::<Vec<NodeId>>())
    });
    let (s, ins) = ins_s;
    let zero = Elem::Scalar(g.constant(0.0));
    let lay1 = Layout::new(model, 1, &lg);
    let q_seeds: Vec<(NodeId, u16)> = (0..n).map(|k| (ins[k], lay1.lane(k, 0))).collect();
    let (outputs, n_inputs) = match f {
        Function::ContactIdDerivatives | Function::ImpactDerivatives => {
            let res = ad::reverse(&mut g, s, &ins[3 * n + r..]);
            let lanes = if f == Function::ContactIdDerivatives {
                2 * n
            } else {
                n
            };
            let lay = Layout::new(model, lanes / n, &lg);
            let seeds: Vec<(NodeId, u16)> = (0..lanes)
                .map(|k| (ins[k], lay.lane(k % n, k / n)))
                .collect();
            let tans = forward_any(&mut g, &mut lg, &seeds, &res);
            let blocks = lanes / n;
            // [d r1/dq, (d r1/dv,) d r2/dq, (d r2/dv)], column-major
            let mut o = vec![zero; blocks * (n * n + r * n)];
            for (i, t) in tans.iter().enumerate() {
                for &(lane, node) in t {
                    let (lb, j) = lay.coord(lane);
                    let idx = if i < n {
                        lb * n * n + i + n * j
                    } else {
                        blocks * n * n + lb * r * n + (i - n) + r * j
                    };
                    o[idx] = node;
                }
            }
            (o, 3 * n + r)
        }
        _ => {
            let grad = ad::reverse(&mut g, s, &ins[..3 * n + r]);
            let tq = forward_any(&mut g, &mut lg, &q_seeds, &grad);
            let dense = |t: &LaneTangent, k: usize| lay1.entry(t, k, zero);
            let mut o = vec![zero; 3 * n * n + n * r];
            for j in 0..n {
                for i in 0..n {
                    let (a, b) = if i <= j { (i, j) } else { (j, i) };
                    o[i + n * j] = dense(&tq[a], b);
                    o[n * n + i + n * j] = dense(&tq[n + j], i);
                    o[2 * n * n + i + n * j] = dense(&tq[2 * n + j], i);
                }
            }
            for k in 0..r {
                for i in 0..n {
                    o[3 * n * n + i + n * k] = dense(&tq[3 * n + k], i);
                }
            }
            (o, nt)
        }
    };
    if lg.is_none() {
        let p = Program::extract(&g, n_inputs, &scalars(&outputs));
        assert!(
            p.instrs
                .iter()
                .flat_map(|i| [i.a, i.b])
                .chain(p.outputs.iter().copied())
                .all(|o| !matches!(o, crate::compile::program::Operand::Input(k) if k as usize >= n_inputs)),
            "residual Jacobian depends on the multipliers"
        );
    }
    (g, lg, n_inputs, outputs)
}

fn hessian_blocks(
    model: &Model,
    g: &mut Graph,
    lg: &mut Option<LaneGraph>,
    n: usize,
    r: usize,
    ins: &[NodeId],
    grad: &[NodeId],
) -> Vec<Elem> {
    let zero = Elem::Scalar(g.constant(0.0));
    let gq = &grad[..n];
    let gv = &grad[n..2 * n];
    let ga = &grad[2 * n..3 * n];
    let gl = &grad[3 * n..3 * n + r];
    // q lanes over the whole gradient (rows of qq, and qv, qa, qlambda by
    // symmetry); qq's lower triangle is taken from the upper one
    let lay = Layout::new(model, 1, lg);
    let q_seeds: Vec<(NodeId, u16)> = (0..n).map(|k| (ins[k], lay.lane(k, 0))).collect();
    let mut targets: Vec<NodeId> = Vec::new();
    targets.extend_from_slice(gq);
    targets.extend_from_slice(gv);
    targets.extend_from_slice(ga);
    targets.extend_from_slice(gl);
    let tq = forward_any(g, lg, &q_seeds, &targets);
    let v_seeds: Vec<(NodeId, u16)> = (0..n).map(|k| (ins[n + k], lay.lane(k, 0))).collect();
    let tv = forward_any(g, lg, &v_seeds, gv);
    let dense = |t: &LaneTangent, k: usize| lay.entry(t, k, zero);
    let mut out = vec![zero; 4 * n * n + n * r];
    // qq[(i, j)] = d(gq_i)/dq_j, upper triangle computed, mirrored
    for j in 0..n {
        for i in 0..n {
            let (a, b) = if i <= j { (i, j) } else { (j, i) };
            out[i + n * j] = dense(&tq[a], b);
        }
    }
    // qv[(i, j)] = d²s/dq_i dv_j = d(gv_j)/dq_i
    for j in 0..n {
        for i in 0..n {
            out[n * n + i + n * j] = dense(&tq[n + j], i);
        }
    }
    // vv[(i, j)] = d(gv_i)/dv_j
    for j in 0..n {
        for i in 0..n {
            let (a, b) = if i <= j { (i, j) } else { (j, i) };
            out[2 * n * n + i + n * j] = dense(&tv[a], b);
        }
    }
    // qa[(i, j)] = d(ga_j)/dq_i
    for j in 0..n {
        for i in 0..n {
            out[3 * n * n + i + n * j] = dense(&tq[2 * n + j], i);
        }
    }
    // qlambda[(i, k)] = d(gl_k)/dq_i
    for k in 0..r {
        for i in 0..n {
            out[4 * n * n + i + n * k] = dense(&tq[3 * n + k], i);
        }
    }
    out
}
