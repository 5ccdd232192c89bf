//! The functions rbdgen compiles, traced from the generic algorithms into
//! [`Program`]s: primal dynamics, and their first and second derivatives by
//! AD on the IR.
//!
//! The derivative functions with an analytical route (the world-frame
//! recursions of [`crate::dynamics::rnea_derivs`]) are traced both ways and
//! the program with fewer operations is kept ([`Route`]).
//!
//! Layouts (shared by the generated code and the interpreted generic
//! backend): inputs are the concatenation of the listed vectors; outputs are
//! the concatenation of the listed blocks, matrices column-major.

use crate::compile::ad;
use crate::compile::ir::{Graph, NodeId, Sym, trace};
use crate::compile::lanes::{self, Elem, LaneGraph, LaneProgram};
use crate::compile::program::Program;
use crate::dynamics::algo::{self, ContactRow, Workspace};
use crate::dynamics::rnea_derivs::{self, Residual};
use crate::model::Model;

/// A compiled function.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Function {
    /// `tau = RNEA(q, v, a)`.
    Rnea,
    /// `C(q, v) = RNEA(q, v, 0)`.
    Bias,
    /// `H(q)`.
    Crba,
    /// `Jc(q)`, rows × nv.
    ContactJacobian,
    /// `Jċ v`.
    ContactDrift,
    /// World positions of the contact points in their rows' axes.
    ContactPositions,
    /// The scalar mRNEAc.
    Mrneac,
    /// `∂tau/∂q`, `∂tau/∂v`.
    RneaDerivatives,
    /// mRNEAc and its gradient in q, v, a, lambda.
    MrneacGrad,
    /// mRNEAc's Hessian blocks qq, qv, vv, qa, qlambda.
    MrneacHess,
    /// Jacobians of the contact inverse-dynamics residual: `∂tau_c/∂q`,
    /// `∂tau_c/∂v`, `∂a_c/∂q`, `∂a_c/∂v` with `tau_c = RNEA - Jcᵀ lambda`,
    /// `a_c = Jc a + drift`.
    ContactIdDerivatives,
    /// Jacobians in q of the impact residual: `∂(H d - Jcᵀ Λ)/∂q`, `∂(Jc u)/∂q`.
    ImpactDerivatives,
    /// Hessian blocks qq, qd, qu, qΛ of `s_imp = muᵀ (H d - Jcᵀ Λ) + piᵀ Jc u`.
    ImpactHess,
    /// Frame positions and velocities and the centre of mass with their
    /// q-Jacobians (frames: the contacts, then the model's extra frames).
    TaskKinematics,
    /// Hessian blocks qq, qv of `s = wpᵀ p + wvᵀ ṗ + wcᵀ c`.
    TaskHess,
}

impl Function {
    /// Every function, in emission order.
    pub const ALL: [Function; 15] = [
        Function::Rnea,
        Function::Bias,
        Function::Crba,
        Function::ContactJacobian,
        Function::ContactDrift,
        Function::ContactPositions,
        Function::Mrneac,
        Function::RneaDerivatives,
        Function::MrneacGrad,
        Function::MrneacHess,
        Function::ContactIdDerivatives,
        Function::ImpactDerivatives,
        Function::ImpactHess,
        Function::TaskKinematics,
        Function::TaskHess,
    ];

    /// The snake-case name (also the generated function's name).
    pub fn name(self) -> &'static str {
        match self {
            Function::Rnea => "rnea",
            Function::Bias => "bias",
            Function::Crba => "crba",
            Function::ContactJacobian => "contact_jacobian",
            Function::ContactDrift => "contact_drift",
            Function::ContactPositions => "contact_positions",
            Function::Mrneac => "mrneac",
            Function::RneaDerivatives => "rnea_derivatives",
            Function::MrneacGrad => "mrneac_grad",
            Function::MrneacHess => "mrneac_hess",
            Function::ContactIdDerivatives => "contact_id_derivatives",
            Function::ImpactDerivatives => "impact_derivatives",
            Function::ImpactHess => "impact_hess",
            Function::TaskKinematics => "task_kinematics",
            Function::TaskHess => "task_hess",
        }
    }

    /// Parses a name of [`Function::name`].
    pub fn parse(s: &str) -> Option<Function> {
        Function::ALL.into_iter().find(|f| f.name() == s)
    }

    /// Input vectors `(name, length)` for a robot with `n` coordinates and
    /// `r` contact rows (for the task functions: `r` = 3 × frames).
    pub fn inputs(self, n: usize, r: usize) -> Vec<(&'static str, usize)> {
        match self {
            Function::Rnea | Function::RneaDerivatives => vec![("q", n), ("v", n), ("a", n)],
            Function::Bias | Function::ContactDrift => vec![("q", n), ("v", n)],
            Function::Crba | Function::ContactJacobian | Function::ContactPositions => {
                vec![("q", n)]
            }
            Function::Mrneac | Function::MrneacGrad | Function::MrneacHess => vec![
                ("q", n),
                ("v", n),
                ("a", n),
                ("lambda", r),
                ("mu", n),
                ("pi", r),
            ],
            Function::ContactIdDerivatives => vec![("q", n), ("v", n), ("a", n), ("lambda", r)],
            Function::ImpactDerivatives => vec![("q", n), ("d", n), ("u", n), ("impulse", r)],
            Function::ImpactHess => vec![
                ("q", n),
                ("d", n),
                ("u", n),
                ("impulse", r),
                ("mu", n),
                ("pi", r),
            ],
            Function::TaskKinematics => vec![("q", n), ("v", n)],
            Function::TaskHess => vec![("q", n), ("v", n), ("wp", r), ("wv", r), ("wc", 3)],
        }
    }

    /// Output blocks `(name, rows, cols)` (`r` as in [`Function::inputs`]).
    pub fn outputs(self, n: usize, r: usize) -> Vec<(&'static str, usize, usize)> {
        match self {
            Function::Rnea => vec![("tau", n, 1)],
            Function::Bias => vec![("c", n, 1)],
            Function::Crba => vec![("h", n, n)],
            Function::ContactJacobian => vec![("jc", r, n)],
            Function::ContactDrift => vec![("drift", r, 1)],
            Function::ContactPositions => vec![("p", r, 1)],
            Function::Mrneac => vec![("s", 1, 1)],
            Function::RneaDerivatives => vec![("dq", n, n), ("dv", n, n)],
            Function::MrneacGrad => vec![
                ("s", 1, 1),
                ("q", n, 1),
                ("v", n, 1),
                ("a", n, 1),
                ("lambda", r, 1),
            ],
            Function::MrneacHess => vec![
                ("qq", n, n),
                ("qv", n, n),
                ("vv", n, n),
                ("qa", n, n),
                ("qlambda", n, r),
            ],
            Function::ContactIdDerivatives => vec![
                ("dtau_dq", n, n),
                ("dtau_dv", n, n),
                ("dacc_dq", r, n),
                ("dacc_dv", r, n),
            ],
            Function::ImpactDerivatives => vec![("dtau_dq", n, n), ("dvel_dq", r, n)],
            Function::ImpactHess => {
                vec![("qq", n, n), ("qd", n, n), ("qu", n, n), ("qimpulse", n, r)]
            }
            Function::TaskKinematics => vec![
                ("pos", r, 1),
                ("vel", r, 1),
                ("com", 3, 1),
                ("pos_dq", r, n),
                ("vel_dq", r, n),
                ("com_dq", 3, n),
            ],
            Function::TaskHess => vec![("qq", n, n), ("qv", n, n)],
        }
    }
}

/// How a derivative function is traced.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Route {
    /// The primal algorithm traced, then AD on the IR.
    Ad,
    /// The world-frame analytical derivatives traced (only the functions
    /// of [`Function::has_analytic_route`]).
    Analytic,
}

impl Function {
    /// Whether `f` can be traced by [`Route::Analytic`].
    pub fn has_analytic_route(self) -> bool {
        matches!(
            self,
            Function::RneaDerivatives
                | Function::ContactIdDerivatives
                | Function::ImpactDerivatives
        )
    }
}

/// Traces `f` for `model` with `contacts` active into a program: for the
/// functions with an analytical route, whichever of [`Route::Ad`] and
/// [`Route::Analytic`] gives fewer operations. The task functions' frames
/// are `contacts` (all three axes) then the model's extra frames
/// ([`Model::frames`]).
///
/// # Panics
/// When a model frame names a link the model does not have (the loader
/// checks this).
pub fn build(model: &Model, contacts: &[ContactRow], f: Function) -> Program {
    if f.has_analytic_route() {
        let routes = [Route::Analytic, Route::Ad].map(|r| build_route(model, contacts, f, r));
        let best = routes.into_iter().min_by_key(|p| p.counts().total());
        return best.expect("two routes");
    }
    build_route(model, contacts, f, Route::Ad)
}

/// Traces `f` by `route` ([`Route::Analytic`] falls back to [`Route::Ad`]
/// for a function without an analytical route); see [`build`].
///
/// # Panics
/// As [`build`].
pub fn build_route(model: &Model, contacts: &[ContactRow], f: Function, route: Route) -> Program {
    if route == Route::Analytic && f.has_analytic_route() {
        return analytic_function(model, contacts, f);
    }
    if matches!(f, Function::TaskKinematics | Function::TaskHess) {
        return task_program(model, contacts, f);
    }
    let (g, _, ni, outs) = trace_function(model, contacts, f, None);
    let outs: Vec<NodeId> = outs
        .iter()
        .map(|e| match e {
            Elem::Scalar(x) => *x,
            Elem::Lane(..) => unreachable!("no lanes without a lane graph"),
        })
        .collect();
    Program::extract(&g, ni, &outs)
}

/// [`build`] with forward mode over lane vectors ([`lanes`]) of `width`
/// lanes (4 or 8): the same function as straight-line code over scalars
/// and vectors, for the emitter. Functions without forward mode have no
/// vectors.
///
/// # Panics
/// As [`build`], and unless `width` is 4 or 8.
pub fn build_lanes(
    model: &Model,
    contacts: &[ContactRow],
    f: Function,
    width: usize,
) -> LaneProgram {
    if matches!(f, Function::TaskKinematics | Function::TaskHess) {
        return LaneProgram::scalar_only(task_program(model, contacts, f));
    }
    let (g, lg, ni, outs) = trace_function(model, contacts, f, Some(width));
    let lg = lg.expect("traced with a lane graph");
    LaneProgram::extract(&g, &lg, ni, &outs)
}

/// Forward mode with either engine: scalar tangents ([`ad::forward`]) or
/// lane vectors ([`lanes::forward`]) when `lg` is given.
fn forward_any(
    g: &mut Graph,
    lg: &mut Option<LaneGraph>,
    seeds: &[(NodeId, u16)],
    targets: &[NodeId],
) -> Vec<lanes::LaneTangent> {
    match lg {
        Some(lg) => lanes::forward(g, lg, seeds, targets),
        None => ad::forward(g, seeds, targets)
            .into_iter()
            .map(|t| t.into_iter().map(|(l, x)| (l, Elem::Scalar(x))).collect())
            .collect(),
    }
}

fn task_program(model: &Model, contacts: &[ContactRow], f: Function) -> Program {
    {
        let sites: Vec<_> = contacts
            .iter()
            .map(|c| c.site)
            .chain(model.frames.iter().map(|fr| {
                model
                    .frame_site(fr)
                    .expect("the loader checked the frames' links")
            }))
            .collect();
        crate::compile::task::build(model, &sites, f)
    }
}

/// Traces `f` (not a task function): the graph, the lane graph (with
/// `lanes`, its width), the input count and the outputs.
fn trace_function(
    model: &Model,
    contacts: &[ContactRow],
    f: Function,
    lanes: Option<usize>,
) -> (Graph, Option<LaneGraph>, usize, Vec<Elem>) {
    let mut lg = lanes.map(LaneGraph::new);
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
                unreachable!("traced by residual_function / task::build")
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
fn analytic_function(model: &Model, contacts: &[ContactRow], f: Function) -> Program {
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
            let dense = |t: &lanes::LaneTangent, k: usize| {
                t.iter()
                    .find(|e| e.0 == lay1.lane(k, 0))
                    .map_or(zero, |e| e.1)
            };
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
        let scalars: Vec<NodeId> = outputs
            .iter()
            .map(|e| match e {
                Elem::Scalar(x) => *x,
                Elem::Lane(..) => unreachable!("no lanes without a lane graph"),
            })
            .collect();
        let p = Program::extract(&g, n_inputs, &scalars);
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

/// Where each coordinate's forward-mode lanes sit: `per` lanes per
/// coordinate (its q lane, then its v lane), side by side in body order,
/// each branch of the tree starting a new block of the lane graph's width
/// (4 without one) so that a
/// subtree's lanes share vector blocks (the lane numbers are free: only the
/// outputs' placement reads them).
struct Layout {
    first: Vec<u16>,
    coord: std::collections::HashMap<u16, (usize, usize)>,
}

impl Layout {
    fn new(model: &Model, per: usize, lg: &Option<LaneGraph>) -> Layout {
        let width = lg.as_ref().map_or(4, |l| l.width);
        let mut first = Vec::with_capacity(model.nv());
        let mut coord = std::collections::HashMap::new();
        let mut next = 0usize;
        for (i, b) in model.bodies.iter().enumerate() {
            if i > 0 && b.parent != Some(i - 1) {
                next = next.div_ceil(width) * width;
            }
            let l = u16::try_from(next).expect("fewer than 2^16 tangent lanes");
            first.push(l);
            for w in 0..per {
                coord.insert(l + w as u16, (w, i));
            }
            next += per;
        }
        Layout { first, coord }
    }

    /// The lane of coordinate `k`'s tangent `which` (0: q, 1: v).
    fn lane(&self, k: usize, which: usize) -> u16 {
        self.first[k] + which as u16
    }

    /// `(which, coordinate)` of a lane.
    fn coord(&self, lane: u16) -> (usize, usize) {
        self.coord[&lane]
    }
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
    let dense = |t: &lanes::LaneTangent, k: usize| {
        t.iter()
            .find(|e| e.0 == lay.lane(k, 0))
            .map_or(zero, |e| e.1)
    };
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::pendubot::{pendubot_sidecar, pendubot_urdf};

    #[test]
    fn rnea_program_matches_generic_rnea() {
        let file = std::path::Path::new("p3.urdf");
        let sc = crate::parse_sidecar(&pendubot_sidecar(3), file).unwrap();
        let model = crate::load_str(&pendubot_urdf(3), file, &sc, None).unwrap();
        let rows = algo::resolve_contacts(&model, &model.contacts).unwrap();
        let p = build(&model, &rows, Function::Rnea);
        let mut it = p.compile();
        let x = [0.3, -0.2, 0.9, 0.1, 0.5, -0.7, 1.1, 0.2, -0.4];
        it.run(&x);
        let mut ws = Workspace::<f64>::new(&model);
        let mut tau = [0.0; 3];
        algo::rnea(&model, &mut ws, &x[..3], &x[3..6], Some(&x[6..]), &mut tau);
        for (i, t) in tau.iter().enumerate() {
            assert!(
                (it.output(i) - t).abs() < 1e-13,
                "{} vs {}",
                it.output(i),
                t
            );
        }
    }
}
