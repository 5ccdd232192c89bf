//! The generated robots (`rbdgen::robots::*`, compiled from `models/` by
//! build.rs) against the generic backend, finite differences and analytic
//! identities; and the generated code's allocation freedom.
//!
//! Tolerances: generated vs generic run the same operations (the generated
//! code is the folded IR of the generic algorithms), so they agree to
//! rounding (fused multiply-adds aside): 1e-12 max-norm relative. Derivatives vs central differences with
//! step 1e-6: truncation O(h²) ≈ 1e-12 and cancellation ≈ 1e-16/1e-6 =
//! 1e-10 relative to the function's scale, so 1e-6 relative is a loose,
//! meaningful bound (a wrong entry is off by O(1)).

mod common;

use common::alloc::allocations_in;
use common::{Rng, fd_jacobian, rel_err};
use nalgebra::DMatrix;
use rbdgen::robots::MODELS;
use rbdgen::with_robot;
use rbdgen_codegen::{GenericRobot, load};
use rbdgen_runtime::{
    Derivatives, MrneacArgs, MrneacDerivatives, MrneacGrad, MrneacHess, RneaDerivatives, Robot,
};

const SAME: f64 = 1e-12;
const FD_TOL: f64 = 1e-6;
const H: f64 = 1e-6;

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

/// Every quantity of `robot` at `s`, flattened per function.
#[derive(Debug)]
struct All {
    rnea: Vec<f64>,
    bias: Vec<f64>,
    h: DMatrix<f64>,
    jc: DMatrix<f64>,
    drift: Vec<f64>,
    positions: Vec<f64>,
    s: f64,
    dq: DMatrix<f64>,
    dv: DMatrix<f64>,
    grad: [Vec<f64>; 4],
    s_grad: f64,
    hess: [DMatrix<f64>; 5],
}

fn all<R: Derivatives>(robot: &mut R, s: &State) -> All {
    let n = robot.nv();
    let r = robot.contact_rows();
    let mut rnea = vec![0.0; n];
    robot.rnea(&s.q, &s.v, &s.a, &mut rnea);
    let mut bias = vec![0.0; n];
    robot.bias(&s.q, &s.v, &mut bias);
    let mut h = DMatrix::zeros(n, n);
    robot.mass_matrix(&s.q, h.as_view_mut());
    let mut jc = DMatrix::zeros(r, n);
    robot.contact_jacobian(&s.q, jc.as_view_mut());
    let mut drift = vec![0.0; r];
    robot.contact_drift(&s.q, &s.v, &mut drift);
    let mut positions = vec![0.0; r];
    robot.contact_positions(&s.q, &mut positions);
    let sv = robot.mrneac(&s.q, &s.v, &s.a, &s.lambda, &s.mu, &s.pi);
    let mut dq = DMatrix::zeros(n, n);
    let mut dv = DMatrix::zeros(n, n);
    robot.rnea_derivatives(&s.q, &s.v, &s.a, dq.as_view_mut(), dv.as_view_mut());
    let (mut gq, mut gv, mut ga, mut gl) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; r]);
    let s_grad = robot.mrneac_grad(
        s.args(),
        MrneacGrad {
            q: &mut gq,
            v: &mut gv,
            a: &mut ga,
            lambda: &mut gl,
        },
    );
    let mut hess = [
        DMatrix::zeros(n, n),
        DMatrix::zeros(n, n),
        DMatrix::zeros(n, n),
        DMatrix::zeros(n, n),
        DMatrix::zeros(n, r),
    ];
    {
        let [qq, qv, vv, qa, ql] = &mut hess;
        robot.mrneac_hess(
            s.args(),
            MrneacHess {
                qq: qq.as_view_mut(),
                qv: qv.as_view_mut(),
                vv: vv.as_view_mut(),
                qa: qa.as_view_mut(),
                qlambda: ql.as_view_mut(),
            },
        );
    }
    All {
        rnea,
        bias,
        h,
        jc,
        drift,
        positions,
        s: sv,
        dq,
        dv,
        grad: [gq, gv, ga, gl],
        s_grad,
        hess,
    }
}

fn generic(name: &str) -> GenericRobot {
    let model = load(common::repo(format!("models/{name}.urdf"))).expect("shipped model loads");
    GenericRobot::new(model)
}

fn check(what: &str, model: &str, got: &[f64], want: &[f64], tol: f64) {
    let e = rel_err(got, want);
    assert!(
        e <= tol,
        "{model}: {what}: relative error {e:.3e} > {tol:.0e}"
    );
}

#[test]
fn every_shipped_model_is_generated() {
    assert!(MODELS.len() >= 3);
    for m in MODELS {
        let nv = with_robot!(m.name, |r| r.nv()).expect("a generated robot per model");
        assert_eq!(nv, generic(m.name).nv(), "{}", m.name);
    }
}

#[test]
fn generated_matches_generic_on_every_function() {
    let mut rng = Rng(7);
    for m in MODELS {
        let mut g = generic(m.name);
        let (n, r) = (g.nv(), g.contact_rows());
        for _ in 0..3 {
            let s = State::random(n, r, &mut rng);
            let want = all(&mut g, &s);
            let got = with_robot!(m.name, |robot| all(&mut robot, &s)).unwrap();
            let name = m.name;
            check("rnea", name, &got.rnea, &want.rnea, SAME);
            check("bias", name, &got.bias, &want.bias, SAME);
            check("crba", name, got.h.as_slice(), want.h.as_slice(), SAME);
            check("jc", name, got.jc.as_slice(), want.jc.as_slice(), SAME);
            check("drift", name, &got.drift, &want.drift, SAME);
            check(
                "contact_positions",
                name,
                &got.positions,
                &want.positions,
                SAME,
            );
            check(
                "mrneac",
                name,
                &[got.s, got.s_grad],
                &[want.s, want.s],
                SAME,
            );
            check("rnea_dq", name, got.dq.as_slice(), want.dq.as_slice(), SAME);
            check("rnea_dv", name, got.dv.as_slice(), want.dv.as_slice(), SAME);
            for k in 0..4 {
                check("mrneac_grad", name, &got.grad[k], &want.grad[k], SAME);
            }
            for k in 0..5 {
                check(
                    "mrneac_hess",
                    name,
                    got.hess[k].as_slice(),
                    want.hess[k].as_slice(),
                    SAME,
                );
            }
        }
    }
}

fn grad_of(g: &mut GenericRobot, s: &State) -> [Vec<f64>; 4] {
    all(g, s).grad
}

/// The derivatives (interpreted IR of the generic backend, which the
/// generated code matches above) against finite differences, on the shipped
/// models and on fixture robots from example-robot-data.
#[test]
fn derivatives_match_finite_differences() {
    let mut robots: Vec<(String, GenericRobot)> = MODELS
        .iter()
        .map(|m| (m.name.to_string(), generic(m.name)))
        .collect();
    for f in ["anymal", "ur5", "kinova"] {
        let path = common::repo(format!("tests/fixtures/urdf/{f}.urdf"));
        if let Ok(model) = load(&path) {
            robots.push((f.to_string(), GenericRobot::new(model)));
        }
    }
    assert!(robots.len() >= 5, "fixture URDFs missing");
    let mut rng = Rng(11);
    for (name, g) in &mut robots {
        let (n, r) = (g.nv(), g.contact_rows());
        let s = State::random(n, r, &mut rng);
        let base = all(g, &s);
        // rnea_dq, rnea_dv
        let dq = fd_jacobian(&s.q, H, |q| {
            let mut t = vec![0.0; n];
            g.rnea(q, &s.v, &s.a, &mut t);
            t
        });
        check("rnea_dq", name, base.dq.as_slice(), dq.as_slice(), FD_TOL);
        let dv = fd_jacobian(&s.v, H, |v| {
            let mut t = vec![0.0; n];
            g.rnea(&s.q, v, &s.a, &mut t);
            t
        });
        check("rnea_dv", name, base.dv.as_slice(), dv.as_slice(), FD_TOL);
        // mrneac_grad vs FD of mrneac
        let sq = fd_jacobian(&s.q, H, |q| {
            vec![g.mrneac(q, &s.v, &s.a, &s.lambda, &s.mu, &s.pi)]
        });
        check("mrneac_grad.q", name, &base.grad[0], sq.as_slice(), FD_TOL);
        let sv = fd_jacobian(&s.v, H, |v| {
            vec![g.mrneac(&s.q, v, &s.a, &s.lambda, &s.mu, &s.pi)]
        });
        check("mrneac_grad.v", name, &base.grad[1], sv.as_slice(), FD_TOL);
        // analytic: ds/da = H mu + Jcᵀ pi, ds/dlambda = -Jc mu
        let mu = nalgebra::DVector::from_column_slice(&s.mu);
        let pi = nalgebra::DVector::from_column_slice(&s.pi);
        let ga = &base.h * &mu + base.jc.transpose() * &pi;
        check("mrneac_grad.a", name, &base.grad[2], ga.as_slice(), 1e-12);
        let gl = -(&base.jc * &mu);
        check(
            "mrneac_grad.lambda",
            name,
            &base.grad[3],
            gl.as_slice(),
            1e-12,
        );
        // Hessian blocks vs FD of the gradient: qq[(i, j)] = d gq_j / dq_i etc.
        let dgq = fd_jacobian(&s.q, H, |q| {
            let st = State {
                q: q.to_vec(),
                ..clone_state(&s)
            };
            grad_of(g, &st).concat()
        });
        // rows of dgq: [gq; gv; ga; gl], columns: q_i
        let (qq, qv, vv, qa, ql) = (
            &base.hess[0],
            &base.hess[1],
            &base.hess[2],
            &base.hess[3],
            &base.hess[4],
        );
        let block = |r0: usize, rows: usize| dgq.rows(r0, rows).transpose();
        check(
            "hess.qq",
            name,
            qq.as_slice(),
            block(0, n).as_slice(),
            FD_TOL,
        );
        check(
            "hess.qv",
            name,
            qv.as_slice(),
            block(n, n).as_slice(),
            FD_TOL,
        );
        check(
            "hess.qa",
            name,
            qa.as_slice(),
            block(2 * n, n).as_slice(),
            FD_TOL,
        );
        if r > 0 {
            check(
                "hess.qlambda",
                name,
                ql.as_slice(),
                block(3 * n, r).as_slice(),
                FD_TOL,
            );
        }
        let dgv = fd_jacobian(&s.v, H, |v| {
            let st = State {
                v: v.to_vec(),
                ..clone_state(&s)
            };
            grad_of(g, &st)[1].clone()
        });
        check("hess.vv", name, vv.as_slice(), dgv.as_slice(), FD_TOL);
        assert!(
            (qq - qq.transpose()).amax() <= 1e-12 * qq.amax().max(1.0),
            "{name}: qq not symmetric"
        );
    }
}

fn clone_state(s: &State) -> State {
    State {
        q: s.q.clone(),
        v: s.v.clone(),
        a: s.a.clone(),
        lambda: s.lambda.clone(),
        mu: s.mu.clone(),
        pi: s.pi.clone(),
    }
}

#[test]
fn generated_code_does_not_allocate() {
    let mut rng = Rng(3);
    for m in MODELS {
        let allocs = with_robot!(m.name, |robot| {
            let (n, r) = (robot.nv(), robot.contact_rows());
            let s = State::random(n, r, &mut rng);
            let mut out = vec![0.0; n];
            let mut mats: Vec<DMatrix<f64>> = (0..6).map(|_| DMatrix::zeros(n, n)).collect();
            let mut jc = DMatrix::zeros(r, n);
            let mut ql = DMatrix::zeros(n, r);
            let mut dr = vec![0.0; r];
            let (mut gq, mut gv, mut ga, mut gl) =
                (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; r]);
            allocations_in(|| {
                robot.rnea(&s.q, &s.v, &s.a, &mut out);
                robot.bias(&s.q, &s.v, &mut out);
                robot.mass_matrix(&s.q, mats[0].as_view_mut());
                robot.contact_jacobian(&s.q, jc.as_view_mut());
                robot.contact_drift(&s.q, &s.v, &mut dr);
                robot.contact_positions(&s.q, &mut dr);
                let _ = robot.mrneac(&s.q, &s.v, &s.a, &s.lambda, &s.mu, &s.pi);
                let (a, b) = mats.split_at_mut(1);
                robot.rnea_derivatives(&s.q, &s.v, &s.a, a[0].as_view_mut(), b[0].as_view_mut());
                let _ = robot.mrneac_grad(
                    s.args(),
                    MrneacGrad {
                        q: &mut gq,
                        v: &mut gv,
                        a: &mut ga,
                        lambda: &mut gl,
                    },
                );
                let [m0, m1, m2, m3, ..] = &mut mats[..] else {
                    unreachable!()
                };
                robot.mrneac_hess(
                    s.args(),
                    MrneacHess {
                        qq: m0.as_view_mut(),
                        qv: m1.as_view_mut(),
                        vv: m2.as_view_mut(),
                        qa: m3.as_view_mut(),
                        qlambda: ql.as_view_mut(),
                    },
                );
            })
        })
        .unwrap();
        assert_eq!(allocs, 0, "{}: generated code allocated", m.name);
    }
}
