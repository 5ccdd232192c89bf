//! The sidecar options on embedded robots.
//!
//! Rotor inertia (`robots/armature_arm.toml`: floating root,
//! `[armature]`): the generated code against the generic backend on every
//! function, the armature's own terms against the same model without it
//! (`H - H₀ = diag(armature)`, `τ - τ₀ = armature .* a`), the derivatives
//! against central differences, and the contact dynamics' KKT residual.
//!
//! Coupled mimic joints (`robots/mimic_gripper.toml`: `mimic = "coupled"`,
//! multipliers -1 and 0.5, offsets, an independent joint below a mimic
//! joint): generated == generic on every function, and both equal the same
//! URDF loaded with independent mimic joints through the coupling `G`
//! (`τ = Gᵀ τ(Gq + o, Gv, Ga)`, `H = Gᵀ H G`, `Jc G`, `∂τ/∂q = Gᵀ ∂τ G`).
//!
//! Tolerances: generated vs generic run the same operations, 1e-11 max-norm
//! relative; the armature and coupling identities are exact up to rounding,
//! 1e-12; central differences with step 1e-6 are O(1e-10) accurate, 1e-6
//! relative.

use nalgebra::DMatrix;
use rbdgen_codegen::{GenericRobot, LoadOptions, MimicPolicy, load, load_with};
use rbdgen_embed_example::armature_arm::Generated;
use rbdgen_embed_example::mimic_gripper;
use rbdgen_runtime::util::SplitMix64 as Rng;
use rbdgen_runtime::{
    ContactDynamics, ContactIdJacobians, ImpactArgs, ImpactHess, ImpactJacobians, MrneacArgs,
    MrneacGrad, MrneacHess, ResidualDerivatives, RneaDerivatives, Robot, TaskKinematics, TaskSpace,
    TaskWeights,
};
use std::path::PathBuf;

const SAME: f64 = 1e-11;
const EXACT: f64 = 1e-12;
const FD: f64 = 1e-6;
const STEP: f64 = 1e-6;

fn model() -> rbdgen_codegen::Model {
    load(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("robots/armature_arm.urdf"))
        .expect("robots/armature_arm.urdf loads")
}

fn gripper(mimic: Option<MimicPolicy>) -> rbdgen_codegen::Model {
    let opts = LoadOptions {
        mimic,
        ..Default::default()
    };
    load_with(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("robots/mimic_gripper.urdf"),
        &opts,
    )
    .expect("robots/mimic_gripper.urdf loads")
}

mod common;
use common::check;

struct State {
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    lambda: Vec<f64>,
    mu: Vec<f64>,
    pi: Vec<f64>,
}

fn state(rng: &mut Rng, n: usize, r: usize) -> State {
    State {
        q: rng.vec(n, -1.0, 1.0),
        v: rng.vec(n, -2.0, 2.0),
        a: rng.vec(n, -3.0, 3.0),
        lambda: rng.vec(r, -10.0, 10.0),
        mu: rng.vec(n, -1.0, 1.0),
        pi: rng.vec(r, -1.0, 1.0),
    }
}

/// Every output of every function at `s`, flattened in a fixed order.
fn outputs<R: ResidualDerivatives>(r: &mut R, s: &State) -> Vec<(&'static str, Vec<f64>)> {
    let n = r.nv();
    let nc = r.contact_rows();
    let m = |rows, cols| DMatrix::<f64>::zeros(rows, cols);
    let mut out = Vec::new();
    let mut tau = vec![0.0; n];
    r.rnea(&s.q, &s.v, &s.a, &mut tau);
    out.push(("rnea", tau.clone()));
    r.bias(&s.q, &s.v, &mut tau);
    out.push(("bias", tau.clone()));
    let mut h = m(n, n);
    r.mass_matrix(&s.q, h.as_view_mut());
    out.push(("crba", h.as_slice().to_vec()));
    let args = MrneacArgs {
        q: &s.q,
        v: &s.v,
        a: &s.a,
        lambda: &s.lambda,
        mu: &s.mu,
        pi: &s.pi,
    };
    out.push((
        "mrneac",
        vec![r.mrneac(&s.q, &s.v, &s.a, &s.lambda, &s.mu, &s.pi)],
    ));
    let (mut dq, mut dv) = (m(n, n), m(n, n));
    r.rnea_derivatives(&s.q, &s.v, &s.a, dq.as_view_mut(), dv.as_view_mut());
    out.push(("rnea_dq", dq.as_slice().to_vec()));
    out.push(("rnea_dv", dv.as_slice().to_vec()));
    let (mut gq, mut gv, mut ga, mut gl) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; nc]);
    let sg = r.mrneac_grad(
        args,
        MrneacGrad {
            q: &mut gq,
            v: &mut gv,
            a: &mut ga,
            lambda: &mut gl,
        },
    );
    out.push(("mrneac_grad", [vec![sg], gq, gv, ga, gl].concat()));
    let mut hb = [m(n, n), m(n, n), m(n, n), m(n, n), m(n, nc)];
    {
        let [qq, qv, vv, qa, ql] = &mut hb;
        r.mrneac_hess(
            args,
            MrneacHess {
                qq: qq.as_view_mut(),
                qv: qv.as_view_mut(),
                vv: vv.as_view_mut(),
                qa: qa.as_view_mut(),
                qlambda: ql.as_view_mut(),
            },
        );
    }
    out.push((
        "mrneac_hess",
        hb.iter().flat_map(|b| b.as_slice().to_vec()).collect(),
    ));
    let mut cb = [m(n, n), m(n, n), m(nc, n), m(nc, n)];
    {
        let [a, b, c, d] = &mut cb;
        r.contact_id_derivatives(
            &s.q,
            &s.v,
            &s.a,
            &s.lambda,
            ContactIdJacobians {
                dtau_dq: a.as_view_mut(),
                dtau_dv: b.as_view_mut(),
                dacc_dq: c.as_view_mut(),
                dacc_dv: d.as_view_mut(),
            },
        );
    }
    out.push((
        "contact_id_derivatives",
        cb.iter().flat_map(|b| b.as_slice().to_vec()).collect(),
    ));
    let (mut ia, mut ib) = (m(n, n), m(nc, n));
    r.impact_derivatives(
        &s.q,
        &s.v,
        &s.a,
        &s.lambda,
        ImpactJacobians {
            dtau_dq: ia.as_view_mut(),
            dvel_dq: ib.as_view_mut(),
        },
    );
    out.push((
        "impact_derivatives",
        [ia.as_slice(), ib.as_slice()].concat(),
    ));
    let mut ih = [m(n, n), m(n, n), m(n, n), m(n, nc)];
    {
        let [qq, qd, qu, qi] = &mut ih;
        r.impact_hess(
            ImpactArgs {
                q: &s.q,
                d: &s.v,
                u: &s.a,
                impulse: &s.lambda,
                mu: &s.mu,
                pi: &s.pi,
            },
            ImpactHess {
                qq: qq.as_view_mut(),
                qd: qd.as_view_mut(),
                qu: qu.as_view_mut(),
                qimpulse: qi.as_view_mut(),
            },
        );
    }
    out.push((
        "impact_hess",
        ih.iter().flat_map(|b| b.as_slice().to_vec()).collect(),
    ));
    let (pos, vel, com, dq) = task(r, &s.q, &s.v);
    out.push(("task_kinematics", [pos, vel, com, dq].concat()));
    let t = 3 * r.frames().len();
    let (wp, wv) = (vec![0.3; t], vec![-0.2; t]);
    let (mut qq, mut qv) = (m(n, n), m(n, n));
    r.task_hess(
        &s.q,
        &s.v,
        TaskWeights {
            pos: &wp,
            vel: &wv,
            com: &[0.5, -0.1, 0.2],
        },
        qq.as_view_mut(),
        qv.as_view_mut(),
    );
    out.push(("task_hess", [qq.as_slice(), qv.as_slice()].concat()));
    out
}

/// `task_kinematics`: frame positions, velocities, centre of mass, and
/// their q-Jacobians (pos, vel, com blocks, column-major).
fn task<R: ResidualDerivatives>(
    r: &mut R,
    q: &[f64],
    v: &[f64],
) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let (n, t) = (r.nv(), 3 * r.frames().len());
    let (mut pos, mut vel, mut com) = (vec![0.0; t], vec![0.0; t], [0.0; 3]);
    let (mut pq, mut vq, mut cq) = (
        DMatrix::zeros(t, n),
        DMatrix::zeros(t, n),
        DMatrix::zeros(3, n),
    );
    r.task_kinematics(
        q,
        v,
        TaskKinematics {
            pos: &mut pos,
            vel: &mut vel,
            com: &mut com,
            pos_dq: pq.as_view_mut(),
            vel_dq: vq.as_view_mut(),
            com_dq: cq.as_view_mut(),
        },
    );
    let dq = [pq.as_slice(), vq.as_slice(), cq.as_slice()].concat();
    (pos, vel, com.to_vec(), dq)
}

#[test]
fn the_model_has_its_armature() {
    let m = model();
    let arm: Vec<(&str, f64)> = m
        .bodies
        .iter()
        .map(|b| (b.joint_name.as_str(), b.armature))
        .collect();
    assert!(arm.contains(&("shoulder", 0.02)), "{arm:?}");
    assert!(arm.contains(&("slide", 0.3)), "{arm:?}");
    assert!(arm.contains(&("root_rz", 0.05)), "{arm:?}");
    assert!(
        arm.contains(&("root_x", 0.0)),
        "unactuated root: no default {arm:?}"
    );
}

#[test]
fn generated_matches_generic_on_every_function() {
    let mut g = GenericRobot::new(model());
    let mut gen_ = Generated::new();
    let (n, r) = (g.nv(), g.contact_rows());
    let mut rng = Rng(0xa12a_7e5e);
    for _ in 0..4 {
        let s = state(&mut rng, n, r);
        let want = outputs(&mut g, &s);
        let got = outputs(&mut gen_, &s);
        for ((name, w), (_, x)) in want.iter().zip(&got) {
            check(name, x, w, SAME);
        }
    }
}

#[test]
fn armature_adds_to_the_diagonal_and_to_the_torque() {
    let with = model();
    let mut bare = with.clone();
    bare.bodies.iter_mut().for_each(|b| b.armature = 0.0);
    let arm: Vec<f64> = with.bodies.iter().map(|b| b.armature).collect();
    let mut gen_ = Generated::new();
    let mut b = GenericRobot::new(bare);
    let n = gen_.nv();
    let mut rng = Rng(5);
    for _ in 0..4 {
        let s = state(&mut rng, n, 0);
        let (mut h, mut h0) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
        gen_.mass_matrix(&s.q, h.as_view_mut());
        b.mass_matrix(&s.q, h0.as_view_mut());
        check(
            "H - H0",
            (h - h0).as_slice(),
            DMatrix::from_diagonal(&arm.clone().into()).as_slice(),
            EXACT,
        );
        let (mut t, mut t0) = (vec![0.0; n], vec![0.0; n]);
        gen_.rnea(&s.q, &s.v, &s.a, &mut t);
        b.rnea(&s.q, &s.v, &s.a, &mut t0);
        let d: Vec<f64> = t.iter().zip(&t0).map(|(x, y)| x - y).collect();
        let want: Vec<f64> = arm.iter().zip(&s.a).map(|(x, y)| x * y).collect();
        check("tau - tau0", &d, &want, EXACT);
    }
}

/// Central differences of `f` in `x`, columns per entry of `x`.
fn fd(x: &[f64], mut f: impl FnMut(&[f64]) -> Vec<f64>) -> Vec<f64> {
    let mut out = Vec::new();
    for j in 0..x.len() {
        let (mut p, mut m) = (x.to_vec(), x.to_vec());
        p[j] += STEP;
        m[j] -= STEP;
        let (fp, fm) = (f(&p), f(&m));
        out.extend(fp.iter().zip(&fm).map(|(a, b)| (a - b) / (2.0 * STEP)));
    }
    out
}

#[test]
fn derivatives_match_finite_differences() {
    let mut r = Generated::new();
    let (n, nc) = (r.nv(), r.contact_rows());
    let mut rng = Rng(77);
    let s = state(&mut rng, n, nc);
    let o = outputs(&mut r, &s);
    let get = |k: &str| o.iter().find(|x| x.0 == k).unwrap().1.clone();
    let grad = get("mrneac_grad");
    let mut s2 = |x: &[f64], which: usize| {
        let (mut q, mut v, mut a) = (s.q.clone(), s.v.clone(), s.a.clone());
        match which {
            0 => q = x.to_vec(),
            1 => v = x.to_vec(),
            _ => a = x.to_vec(),
        }
        vec![r.mrneac(&q, &v, &a, &s.lambda, &s.mu, &s.pi)]
    };
    check(
        "mrneac_grad q",
        &grad[1..1 + n],
        &fd(&s.q, |x| s2(x, 0)),
        FD,
    );
    check(
        "mrneac_grad v",
        &grad[1 + n..1 + 2 * n],
        &fd(&s.v, |x| s2(x, 1)),
        FD,
    );
    check(
        "mrneac_grad a",
        &grad[1 + 2 * n..1 + 3 * n],
        &fd(&s.a, |x| s2(x, 2)),
        FD,
    );
    let mut rr = Generated::new();
    let rnea_q = fd(&s.q, |q| {
        let mut t = vec![0.0; n];
        rr.rnea(q, &s.v, &s.a, &mut t);
        t
    });
    check("rnea_dq", &get("rnea_dq"), &rnea_q, FD);
    // impact residual H(q) d - Jcᵀ Λ with d = s.v, Λ = s.lambda
    let imp_q = fd(&s.q, |q| {
        let mut h = DMatrix::zeros(n, n);
        rr.mass_matrix(q, h.as_view_mut());
        let mut jc = DMatrix::zeros(nc, n);
        rr.contact_jacobian(q, jc.as_view_mut());
        let res = h * nalgebra::DVector::from_column_slice(&s.v)
            - jc.transpose() * nalgebra::DVector::from_column_slice(&s.lambda);
        res.as_slice().to_vec()
    });
    check(
        "impact dtau_dq",
        &get("impact_derivatives")[..n * n],
        &imp_q,
        FD,
    );
}

#[test]
fn contact_dynamics_use_the_armature() {
    let mut r = Generated::new();
    let (n, nc) = (r.nv(), r.contact_rows());
    let mut cd = ContactDynamics::for_robot(&r);
    let mut rng = Rng(9);
    let s = state(&mut rng, n, nc);
    cd.forward(&mut r, &s.q, &s.v, &s.a)
        .expect("H is invertible");
    let mut lhs = vec![0.0; n];
    r.rnea(&s.q, &s.v, cd.qdd.as_slice(), &mut lhs);
    let mut jc = DMatrix::zeros(nc, n);
    r.contact_jacobian(&s.q, jc.as_view_mut());
    let rhs = nalgebra::DVector::from_column_slice(&s.a) + jc.transpose() * &cd.lambda;
    check("H qdd + C = tau + Jcᵀ λ", &lhs, rhs.as_slice(), 1e-10);
}

#[test]
fn the_gripper_couples_its_mimic_joints() {
    let m = gripper(None);
    let names: Vec<&str> = (0..m.nv())
        .map(|i| m.coordinate(i).joint_name.as_str())
        .collect();
    assert_eq!(&names[6..], ["wrist", "finger_left", "tip"]);
    assert_eq!((m.nv(), m.nb()), (9, 11));
    assert_eq!(mimic_gripper::NV, 9);
    assert_eq!(mimic_gripper::COORDINATES, names.as_slice());
    let body = |n: &str| m.bodies.iter().position(|b| b.joint_name == n).unwrap();
    let c = m.coupling[body("finger_right")];
    assert_eq!(
        (c.coordinate, c.multiplier, c.offset, c.mimic),
        (7, -1.0, 0.01, true)
    );
    let c = m.coupling[body("thumb")];
    assert_eq!(
        (c.coordinate, c.multiplier, c.offset, c.mimic),
        (6, 0.5, 0.2, true)
    );
    let arm: Vec<f64> = (0..m.nv()).map(|i| m.coordinate(i).armature).collect();
    assert_eq!(&arm[6..], [0.01; 3]);
    // the tip (below the mimicking thumb) couples to the wrist's subtree:
    // its parent in the coordinates' tree is the wrist or the dense chain
    let g = GenericRobot::new(m);
    assert!(
        matches!(g.parent(8), Some(6) | Some(7)),
        "{:?}",
        g.parent(8)
    );
}

#[test]
fn the_generated_gripper_matches_the_generic_backend() {
    let mut g = GenericRobot::new(gripper(None));
    let mut gen_ = mimic_gripper::Generated::new();
    let (n, r) = (g.nv(), g.contact_rows());
    assert_eq!((gen_.nv(), gen_.contact_rows()), (n, r));
    let mut rng = Rng(0x0006_e1cc);
    for _ in 0..4 {
        let s = state(&mut rng, n, r);
        let want = outputs(&mut g, &s);
        let got = outputs(&mut gen_, &s);
        for ((name, w), (_, x)) in want.iter().zip(&got) {
            check(name, x, w, SAME);
        }
    }
}

#[test]
fn coupling_is_the_independent_model_through_g() {
    let mut coupled = gripper(None);
    let mut free = gripper(Some(MimicPolicy::Independent));
    coupled.bodies.iter_mut().for_each(|b| b.armature = 0.0);
    free.bodies.iter_mut().for_each(|b| b.armature = 0.0);
    let (n, nb) = (coupled.nv(), coupled.nb());
    assert_eq!(free.nv(), nb);
    let mut gm = DMatrix::<f64>::zeros(nb, n);
    let mut off = vec![0.0; nb];
    for (b, c) in coupled.coupling.iter().enumerate() {
        gm[(b, c.coordinate)] = c.multiplier;
        off[b] = c.offset;
    }
    let mut c = GenericRobot::new(coupled);
    let mut f = GenericRobot::new(free);
    let r = c.contact_rows();
    let expand = |x: &[f64], o: bool| -> Vec<f64> {
        let y = &gm * nalgebra::DVector::from_column_slice(x);
        y.iter()
            .zip(&off)
            .map(|(y, o2)| if o { y + o2 } else { *y })
            .collect()
    };
    let mut rng = Rng(31);
    for _ in 0..4 {
        let s = state(&mut rng, n, r);
        let (qf, vf, af, muf) = (
            expand(&s.q, true),
            expand(&s.v, false),
            expand(&s.a, false),
            expand(&s.mu, false),
        );
        let mut t = vec![0.0; n];
        c.rnea(&s.q, &s.v, &s.a, &mut t);
        let mut tf = vec![0.0; nb];
        f.rnea(&qf, &vf, &af, &mut tf);
        let want = gm.transpose() * nalgebra::DVector::from_column_slice(&tf);
        check("rnea = Gᵀ rnea(Gq + o)", &t, want.as_slice(), EXACT);
        let (mut h, mut hf) = (DMatrix::zeros(n, n), DMatrix::zeros(nb, nb));
        c.mass_matrix(&s.q, h.as_view_mut());
        f.mass_matrix(&qf, hf.as_view_mut());
        check(
            "H = Gᵀ H G",
            h.as_slice(),
            (gm.transpose() * &hf * &gm).as_slice(),
            EXACT,
        );
        let (mut j, mut jf) = (DMatrix::zeros(r, n), DMatrix::zeros(r, nb));
        c.contact_jacobian(&s.q, j.as_view_mut());
        f.contact_jacobian(&qf, jf.as_view_mut());
        check("Jc = Jc G", j.as_slice(), (&jf * &gm).as_slice(), EXACT);
        let (mut d, mut df) = (vec![0.0; r], vec![0.0; r]);
        c.contact_drift(&s.q, &s.v, &mut d);
        f.contact_drift(&qf, &vf, &mut df);
        check("drift", &d, &df, EXACT);
        let sc = c.mrneac(&s.q, &s.v, &s.a, &s.lambda, &s.mu, &s.pi);
        let sf = f.mrneac(&qf, &vf, &af, &s.lambda, &muf, &s.pi);
        check("mrneac", &[sc], &[sf], EXACT);
        let (mut dq, mut dv) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
        c.rnea_derivatives(&s.q, &s.v, &s.a, dq.as_view_mut(), dv.as_view_mut());
        let (mut dqf, mut dvf) = (DMatrix::zeros(nb, nb), DMatrix::zeros(nb, nb));
        f.rnea_derivatives(&qf, &vf, &af, dqf.as_view_mut(), dvf.as_view_mut());
        check(
            "dq = Gᵀ dq G",
            dq.as_slice(),
            (gm.transpose() * &dqf * &gm).as_slice(),
            EXACT,
        );
        check(
            "dv = Gᵀ dv G",
            dv.as_slice(),
            (gm.transpose() * &dvf * &gm).as_slice(),
            EXACT,
        );
    }
}

#[test]
fn gripper_derivatives_match_finite_differences() {
    let mut r = mimic_gripper::Generated::new();
    let (n, nc) = (r.nv(), r.contact_rows());
    let mut rng = Rng(78);
    let s = state(&mut rng, n, nc);
    let o = outputs(&mut r, &s);
    let get = |k: &str| o.iter().find(|x| x.0 == k).unwrap().1.clone();
    let grad = get("mrneac_grad");
    let mut rr = mimic_gripper::Generated::new();
    let sq = fd(&s.q, |q| {
        vec![rr.mrneac(q, &s.v, &s.a, &s.lambda, &s.mu, &s.pi)]
    });
    check("mrneac_grad q", &grad[1..1 + n], &sq, FD);
    let rnea_q = fd(&s.q, |q| {
        let mut t = vec![0.0; n];
        rr.rnea(q, &s.v, &s.a, &mut t);
        t
    });
    check("rnea_dq", &get("rnea_dq"), &rnea_q, FD);
    let cid = get("contact_id_derivatives");
    let acc_q = fd(&s.q, |q| {
        let mut jc = DMatrix::zeros(nc, n);
        rr.contact_jacobian(q, jc.as_view_mut());
        let mut d = vec![0.0; nc];
        rr.contact_drift(q, &s.v, &mut d);
        let acc = jc * nalgebra::DVector::from_column_slice(&s.a)
            + nalgebra::DVector::from_column_slice(&d);
        acc.as_slice().to_vec()
    });
    check("dacc_dq", &cid[2 * n * n..2 * n * n + nc * n], &acc_q, FD);
    // the frames (one on the mimicking finger) and the centre of mass
    let (_, _, _, dq) = task(&mut rr, &s.q, &s.v);
    let t = 3 * rr.frames().len();
    for (k, (name, len)) in [("pos_dq", t), ("vel_dq", t), ("com_dq", 3)]
        .into_iter()
        .enumerate()
    {
        let want = fd(&s.q, |q| {
            let (p, v, c, _) = task(&mut rr, q, &s.v);
            [p, v, c][k].clone()
        });
        let start = k * t * n;
        check(name, &dq[start..start + len * n], &want, FD);
    }
}
