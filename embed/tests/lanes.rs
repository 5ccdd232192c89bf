//! The planar quadruped generated with four and with eight tangent lanes
//! (`planar_lanes4`, `planar_lanes8`: `Builder::lanes`) against the generic
//! backend on every derivative function, whatever the CPU building it has
//! (eight lanes are two four-lane vectors without AVX-512F, arrays without
//! AVX): the lane code is tested at both widths on every machine.
//!
//! Tolerance: generated and generic code run the same operations up to
//! constant folding and fused multiply-adds, so they agree to rounding:
//! 1e-12 max-norm relative (a wrong lane is off by O(1)).

mod common;

use common::check;
use nalgebra::DMatrix;
use rbdgen_codegen::{GenericRobot, load};
use rbdgen_embed_example::{planar_lanes4, planar_lanes8};
use rbdgen_runtime::util::SplitMix64 as Rng;
use rbdgen_runtime::{
    ContactIdJacobians, ImpactArgs, ImpactHess, ImpactJacobians, MrneacArgs, MrneacGrad,
    MrneacHess, ResidualDerivatives, Robot,
};
use std::path::PathBuf;

const SAME: f64 = 1e-12;

fn generic() -> GenericRobot {
    let urdf = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../models/planar_quadruped.urdf");
    GenericRobot::new(load(urdf).expect("models/solo12.urdf loads"))
}

/// A random state and multipliers for a robot with `n` coordinates and `r`
/// contact rows.
struct State {
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    lambda: Vec<f64>,
    mu: Vec<f64>,
    pi: Vec<f64>,
}

impl State {
    fn random(n: usize, r: usize, rng: &mut Rng) -> State {
        State {
            q: rng.vec(n, -1.2, 1.2),
            v: rng.vec(n, -2.0, 2.0),
            a: rng.vec(n, -3.0, 3.0),
            lambda: rng.vec(r, -20.0, 20.0),
            mu: rng.vec(n, -1.0, 1.0),
            pi: rng.vec(r, -1.0, 1.0),
        }
    }
    fn args(&self) -> MrneacArgs<'_> {
        MrneacArgs {
            q: &self.q,
            v: &self.v,
            a: &self.a,
            lambda: &self.lambda,
            mu: &self.mu,
            pi: &self.pi,
        }
    }
}

fn zeros(rows: usize, cols: usize) -> DMatrix<f64> {
    DMatrix::zeros(rows, cols)
}

/// Every derivative output of `robot` at `s`, each named and flattened.
fn derivatives<R: ResidualDerivatives>(robot: &mut R, s: &State) -> Vec<(&'static str, Vec<f64>)> {
    let (n, r) = (robot.nv(), robot.contact_rows());
    let mut out = Vec::new();
    let (mut dq, mut dv) = (zeros(n, n), zeros(n, n));
    robot.rnea_derivatives(&s.q, &s.v, &s.a, dq.as_view_mut(), dv.as_view_mut());
    out.push(("rnea_dq", dq.as_slice().to_vec()));
    out.push(("rnea_dv", dv.as_slice().to_vec()));
    let mut g = [vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; r]];
    let [gq, gv, ga, gl] = &mut g;
    let value = robot.mrneac_grad(
        s.args(),
        MrneacGrad {
            q: gq,
            v: gv,
            a: ga,
            lambda: gl,
        },
    );
    out.push(("mrneac", vec![value]));
    out.extend(
        ["grad_q", "grad_v", "grad_a", "grad_lambda"]
            .into_iter()
            .zip(g),
    );
    let mut h = [
        zeros(n, n),
        zeros(n, n),
        zeros(n, n),
        zeros(n, n),
        zeros(n, r),
    ];
    let [qq, qv, vv, qa, ql] = &mut h;
    let views = MrneacHess {
        qq: qq.as_view_mut(),
        qv: qv.as_view_mut(),
        vv: vv.as_view_mut(),
        qa: qa.as_view_mut(),
        qlambda: ql.as_view_mut(),
    };
    robot.mrneac_hess(s.args(), views);
    let names = ["hess_qq", "hess_qv", "hess_vv", "hess_qa", "hess_qlambda"];
    out.extend(
        names
            .into_iter()
            .zip(h.iter().map(|m| m.as_slice().to_vec())),
    );
    let mut c = [zeros(n, n), zeros(n, n), zeros(r, n), zeros(r, n)];
    let [tq, tv, aq, av] = &mut c;
    let jac = ContactIdJacobians {
        dtau_dq: tq.as_view_mut(),
        dtau_dv: tv.as_view_mut(),
        dacc_dq: aq.as_view_mut(),
        dacc_dv: av.as_view_mut(),
    };
    robot.contact_id_derivatives(&s.q, &s.v, &s.a, &s.lambda, jac);
    let names = ["cid_dtau_dq", "cid_dtau_dv", "cid_dacc_dq", "cid_dacc_dv"];
    out.extend(
        names
            .into_iter()
            .zip(c.iter().map(|m| m.as_slice().to_vec())),
    );
    let (mut iq, mut iv) = (zeros(n, n), zeros(r, n));
    let jac = ImpactJacobians {
        dtau_dq: iq.as_view_mut(),
        dvel_dq: iv.as_view_mut(),
    };
    robot.impact_derivatives(&s.q, &s.a, &s.v, &s.lambda, jac);
    out.push(("impact_dtau_dq", iq.as_slice().to_vec()));
    out.push(("impact_dvel_dq", iv.as_slice().to_vec()));
    let mut ih = [zeros(n, n), zeros(n, n), zeros(n, n), zeros(n, r)];
    let [hq, hd, hu, hi] = &mut ih;
    let args = ImpactArgs {
        q: &s.q,
        d: &s.a,
        u: &s.v,
        impulse: &s.lambda,
        mu: &s.mu,
        pi: &s.pi,
    };
    let views = ImpactHess {
        qq: hq.as_view_mut(),
        qd: hd.as_view_mut(),
        qu: hu.as_view_mut(),
        qimpulse: hi.as_view_mut(),
    };
    robot.impact_hess(args, views);
    let names = ["impact_qq", "impact_qd", "impact_qu", "impact_qimpulse"];
    out.extend(
        names
            .into_iter()
            .zip(ih.iter().map(|m| m.as_slice().to_vec())),
    );
    out
}

fn agrees_with_generic<R: ResidualDerivatives>(width: &str, robot: &mut R) {
    let mut g = generic();
    assert_eq!(robot.nv(), g.nv(), "{width}: coordinates");
    assert_eq!(
        robot.contact_rows(),
        g.contact_rows(),
        "{width}: contact rows"
    );
    assert!(robot.contact_rows() > 0, "the test needs contacts");
    let mut rng = Rng(0x1a_9e5);
    for i in 0..4 {
        let s = State::random(g.nv(), g.contact_rows(), &mut rng);
        let want = derivatives(&mut g, &s);
        let got = derivatives(robot, &s);
        for ((name, got), (_, want)) in got.iter().zip(&want) {
            check(&format!("{width}, state {i}: {name}"), got, want, SAME);
        }
    }
}

#[test]
fn four_lanes_match_the_generic_backend() {
    agrees_with_generic("four lanes", &mut planar_lanes4::Generated::new());
}

#[test]
fn eight_lanes_match_the_generic_backend() {
    agrees_with_generic("eight lanes", &mut planar_lanes8::Generated::new());
}

#[test]
fn both_widths_are_the_same_robot() {
    assert_eq!(planar_lanes4::NV, planar_lanes8::NV);
    assert_eq!(planar_lanes4::COORDINATES, planar_lanes8::COORDINATES);
    let mut four = planar_lanes4::Generated::new();
    let mut eight = planar_lanes8::Generated::new();
    let mut rng = Rng(3);
    let n = four.nv();
    let (q, v, a) = (
        rng.vec(n, -1.0, 1.0),
        rng.vec(n, -1.0, 1.0),
        rng.vec(n, -1.0, 1.0),
    );
    let (mut t4, mut t8) = (vec![0.0; n], vec![0.0; n]);
    four.rnea(&q, &v, &a, &mut t4);
    eight.rnea(&q, &v, &a, &mut t8);
    // the primal functions have no lanes: the same code, the same bits
    assert_eq!(t4, t8);
}
