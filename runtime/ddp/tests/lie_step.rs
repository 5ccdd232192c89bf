//! `Integrator::SymplecticSe3` (Crocoddyl's free-flyer step in our Z-Y-X
//! coordinates), node by node, on the generated Mini Cheetah:
//!
//! * the step against an independent evaluation written here (rotation
//!   matrices, the twist's time derivative by finite differences in time,
//!   `exp6` by the series of the 4 × 4 twist matrix) and against
//!   Pinocchio's `pin.integrate` (tests/fixtures/lie/se3_step.json, from
//!   tests/fixtures/lie/make_lie_fixture.py);
//! * `f_x`, `f_u`, `λ_x`, `λ_u` against central differences, the
//!   contracted second order (mRNEAc and tensor, `uu` included) against
//!   differences of `γᵀ f_x`;
//! * nearest-branch angles, the singularity as a typed error, the
//!   refusal of a non-floating root, no allocation.

use rbdgen_testkit as common;
rbdgen_testkit::count_allocations!();

use common::alloc::allocations_in;
use common::{Rng, fd_jacobian, rel_err};
use nalgebra::{DMatrix, DVector, Matrix3, Matrix4, Rotation3, Vector3};
use rbdgen_codegen::GenericRobot;
use rbdgen_ddp::{EulerStep, GaitBuilder, Integrator, Phase, ShootingProblemError};
use rbdgen_runtime::{DynamicsError, Robot};
use std::f64::consts::PI;

const SE3: Integrator = Integrator::SymplecticSe3;

fn rot(th: [f64; 3]) -> Matrix3<f64> {
    let r = Rotation3::from_axis_angle(&Vector3::z_axis(), th[0])
        * Rotation3::from_axis_angle(&Vector3::y_axis(), th[1])
        * Rotation3::from_axis_angle(&Vector3::x_axis(), th[2]);
    *r.matrix()
}

/// `ω_local = Rxᵀ Ryᵀ e_z ṙz + Rxᵀ e_y ṙy + e_x ṙx` by elementary rotations.
fn omega(th: [f64; 3], rates: [f64; 3]) -> Vector3<f64> {
    let ry = Rotation3::from_axis_angle(&Vector3::y_axis(), th[1]);
    let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), th[2]);
    rx.inverse() * ry.inverse() * Vector3::z() * rates[0]
        + rx.inverse() * Vector3::y() * rates[1]
        + Vector3::x() * rates[2]
}

/// The local twist `[Rᵀ ṗ; ω]` of base state `(θ, ṗ, θ̇)`.
fn twist(th: [f64; 3], pd: [f64; 3], thd: [f64; 3]) -> [f64; 6] {
    let v = rot(th).transpose() * Vector3::from(pd);
    let w = omega(th, thd);
    [v[0], v[1], v[2], w[0], w[1], w[2]]
}

fn hat(w: &[f64]) -> Matrix3<f64> {
    Matrix3::new(0.0, -w[2], w[1], w[2], 0.0, -w[0], -w[1], w[0], 0.0)
}

/// `exp` of the 4 × 4 matrix of twist `xi` (scaling and squaring of the series).
fn exp6(xi: &[f64; 6]) -> Matrix4<f64> {
    let mut m = Matrix4::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&hat(&xi[3..]));
    for i in 0..3 {
        m[(i, 3)] = xi[i];
    }
    let m = m / 256.0;
    let (mut e, mut term) = (Matrix4::identity(), Matrix4::identity());
    for k in 1..30 {
        term = term * m / k as f64;
        e += term;
    }
    for _ in 0..8 {
        e = e * e;
    }
    e
}

/// Crocoddyl's step of base state `b = [p, θ, ṗ, θ̇]` with acceleration
/// `a = [p̈, θ̈]`, independently: `(p⁺, R⁺, ν⁺)`.
fn reference(h: f64, b: &[f64], a: &[f64]) -> (Vector3<f64>, Matrix3<f64>, [f64; 6]) {
    let th = [b[3], b[4], b[5]];
    let at = |t: f64| {
        let th_t = std::array::from_fn(|i| b[3 + i] + t * b[9 + i] + 0.5 * t * t * a[3 + i]);
        let pd_t = std::array::from_fn(|i| b[6 + i] + t * a[i]);
        let thd_t = std::array::from_fn(|i| b[9 + i] + t * a[3 + i]);
        twist(th_t, pd_t, thd_t)
    };
    // dν/dt by the five-point stencil
    let e = 1e-3;
    let (p2, p1, m1, m2) = (at(2.0 * e), at(e), at(-e), at(-2.0 * e));
    let nu0 = at(0.0);
    let nu: [f64; 6] = std::array::from_fn(|i| {
        nu0[i] + h * (-p2[i] + 8.0 * p1[i] - 8.0 * m1[i] + m2[i]) / (12.0 * e)
    });
    let mut m = Matrix4::identity();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&rot(th));
    for i in 0..3 {
        m[(i, 3)] = b[i];
    }
    let mn = m * exp6(&nu.map(|x| h * x));
    let p = Vector3::new(mn[(0, 3)], mn[(1, 3)], mn[(2, 3)]);
    (p, mn.fixed_view::<3, 3>(0, 0).into_owned(), nu)
}

/// Our next base state `[p⁺, θ⁺, ṗ⁺, θ̇⁺]` from base `b` and `a`.
fn ours(h: f64, b: &[f64], a: &[f64]) -> Result<Vec<f64>, DynamicsError> {
    let mut out = vec![0.0; 12];
    SE3.advance(h, &b[..6], &b[6..], a, &mut out)?;
    Ok(out)
}

/// `x⁺` (base) as Pinocchio's `(p⁺, R⁺, ν⁺)`.
fn as_pinocchio(x: &[f64]) -> (Vector3<f64>, Matrix3<f64>, [f64; 6]) {
    let th = [x[3], x[4], x[5]];
    let nu = twist(th, [x[6], x[7], x[8]], [x[9], x[10], x[11]]);
    (Vector3::new(x[0], x[1], x[2]), rot(th), nu)
}

#[test]
fn se3_step_matches_an_independent_evaluation() {
    let mut rng = Rng(31);
    for (case, h, scale) in [
        (0, 0.01, 1.0),
        (1, 0.01, 1.0),
        (2, 0.05, 6.0),
        (3, 0.1, 12.0),
    ] {
        let mut b = rng.vec(12, -1.2, 1.2);
        for x in &mut b[6..] {
            *x *= scale;
        }
        let a = rng.vec(6, -20.0, 20.0);
        let x = ours(h, &b, &a).unwrap();
        let (p, r, nu) = reference(h, &b, &a);
        let (gp, gr, gnu) = as_pinocchio(&x);
        let tol = 1e-9 * (1.0 + scale);
        assert!(
            (gp - p).amax() < tol,
            "case {case}: p⁺ {:e}",
            (gp - p).amax()
        );
        assert!(
            (gr - r).amax() < tol,
            "case {case}: R⁺ {:e}",
            (gr - r).amax()
        );
        assert!(
            rel_err(&gnu, &nu) < tol,
            "case {case}: ν⁺ {:e}",
            rel_err(&gnu, &nu)
        );
        for i in 3..6 {
            // the nearest branch: no angle moves by more than π
            assert!((x[i] - b[i]).abs() <= PI, "case {case}: angle {i} jumped");
        }
    }
}

#[test]
fn se3_step_matches_pinocchio_integrate() {
    let text = std::fs::read_to_string(common::repo("tests/fixtures/lie/se3_step.json")).unwrap();
    let fx: serde_json::Value = serde_json::from_str(&text).unwrap();
    let v3 = |c: &serde_json::Value, k: &str| -> Vec<f64> {
        c[k].as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let cases = fx["cases"].as_array().unwrap();
    assert!(cases.len() >= 6);
    for (i, c) in cases.iter().enumerate() {
        let h = c["h"].as_f64().unwrap();
        let b: Vec<f64> = ["p", "theta", "pdot", "thetadot"]
            .iter()
            .flat_map(|k| v3(c, k))
            .collect();
        let a: Vec<f64> = ["pddot", "thetaddot"]
            .iter()
            .flat_map(|k| v3(c, k))
            .collect();
        let x = ours(h, &b, &a).unwrap();
        let (p, r, nu) = as_pinocchio(&x);
        let q = v3(c, "quat_next");
        let quat = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            q[3], q[0], q[1], q[2],
        ));
        let want_r = *quat.to_rotation_matrix().matrix();
        let want_p = Vector3::from_vec(v3(c, "p_next"));
        assert!((p - want_p).amax() < 1e-12, "case {i}: p⁺");
        assert!((r - want_r).amax() < 1e-12, "case {i}: R⁺");
        assert!(rel_err(&nu, &v3(c, "nu_next")) < 1e-12, "case {i}: ν⁺");
        for k in 3..6 {
            assert!((x[k] - b[k]).abs() <= PI, "case {i}: angle {k} jumped");
        }
    }
}

#[test]
fn angles_stay_on_the_branch_nearest_the_current_ones() {
    // yaw just below π turning up, roll just above −π turning down, pitch
    // beyond π/2: the next angles continue, never a 2π jump or a flip
    let b = [
        0.0,
        0.0,
        0.0,
        PI - 0.002,
        2.0,
        0.002 - PI,
        0.0,
        0.0,
        0.0,
        2.0,
        0.3,
        -2.0,
    ];
    let x = ours(0.01, &b, &[0.0; 6]).unwrap();
    assert!(x[3] > std::f64::consts::PI, "yaw {}", x[3]);
    assert!(x[5] < -std::f64::consts::PI, "roll {}", x[5]);
    assert!((x[4] - 2.0).abs() < 0.05, "pitch {}", x[4]);
    let (_, r, _) = as_pinocchio(&x);
    let (_, want, _) = reference(0.01, &b, &[0.0; 6]);
    assert!((r - want).amax() < 1e-9);
}

#[test]
fn the_euler_singularity_is_a_typed_error() {
    let half_pi = std::f64::consts::FRAC_PI_2;
    for pitch in [half_pi, half_pi - 1e-9, -half_pi] {
        let b = [0.0, 0.0, 0.0, 0.2, pitch, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        match ours(0.01, &b, &[0.0; 6]) {
            Err(DynamicsError::SingularMassMatrix { coordinate, pivot }) => {
                assert_eq!(coordinate, "root_ry");
                assert!(pivot.abs() < 1e-6);
            }
            other => panic!("pitch {pitch}: {other:?}"),
        }
    }
    // 1e-3 rad away it steps
    let b = [
        0.0,
        0.0,
        0.0,
        0.2,
        half_pi - 1e-3,
        0.1,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
        0.0,
    ];
    assert!(
        ours(0.01, &b, &[0.0; 6])
            .unwrap()
            .iter()
            .all(|v| v.is_finite())
    );
}

#[test]
fn a_root_that_is_not_floating_is_refused_at_build_time() {
    let robot = common::generic_robot("planar_quadruped");
    let x0 = vec![0.0; 2 * robot.nv()];
    let err = GaitBuilder::new()
        .phase(Phase::new("stance", &[], 4, 0.01).integrator(SE3))
        .build(robot, &x0)
        .unwrap_err();
    assert!(
        matches!(&err, ShootingProblemError::NotFloating { index: 0, name } if name == "stance"),
        "{err}"
    );
}

const H: f64 = 1e-6;

fn check(what: &str, got: &DMatrix<f64>, want: &DMatrix<f64>, tol: f64) {
    let e = rel_err(got.as_slice(), want.as_slice());
    assert!(e <= tol, "{what}: relative error {e:.3e}");
}

#[test]
fn se3_node_derivatives_match_finite_differences() {
    let mut robot = common::generic_robot("mini_cheetah");
    let (n, r) = (robot.nv(), robot.contact_rows());
    let act: Vec<usize> = (6..n).collect();
    let nu = act.len();
    let h = 0.02;
    let mut rng = Rng(7);
    let mut x = rng.vec(2 * n, -0.5, 0.5);
    for v in &mut x[n..n + 6] {
        *v *= 6.0; // a sizeable rotation per step
    }
    let u = rng.vec(nu, -3.0, 3.0);
    let gx = rng.vec(2 * n, -1.0, 1.0);
    let gl = rng.vec(r, -0.05, 0.05);
    let mut s = EulerStep::with_integrator(n, r, &act, h, SE3);
    s.step(&mut robot, &x, &u).unwrap();
    let out = |robot: &mut GenericRobot, x: &[f64], u: &[f64]| {
        let mut t = EulerStep::with_integrator(n, r, &act, h, SE3);
        t.step(robot, x, u).unwrap();
        t
    };
    // x⁺ is the rule itself
    let mut want = vec![0.0; 2 * n];
    let qdd = s.partials.dynamics.qdd.as_slice();
    SE3.advance(h, &x[..n], &x[n..], qdd, &mut want).unwrap();
    assert_eq!(s.x_next.as_slice(), &want[..]);
    let vec = |m: &DVector<f64>| m.iter().copied().collect::<Vec<f64>>();
    let tol = 1e-6;
    check(
        "fx",
        &s.fx,
        &fd_jacobian(&x, H, |x| vec(&out(&mut robot, x, &u).x_next)),
        tol,
    );
    check(
        "fu",
        &s.fu,
        &fd_jacobian(&u, H, |u| vec(&out(&mut robot, &x, u).x_next)),
        tol,
    );
    let lam = |t: EulerStep| vec(&t.partials.dynamics.lambda);
    check(
        "lambda_x",
        &s.lambda_x,
        &fd_jacobian(&x, H, |x| lam(out(&mut robot, x, &u))),
        tol,
    );
    check(
        "lambda_u",
        &s.lambda_u,
        &fd_jacobian(&u, H, |u| lam(out(&mut robot, &x, u))),
        tol,
    );
    let (gxv, glv) = (
        DVector::from_column_slice(&gx),
        DVector::from_column_slice(&gl),
    );
    let grad_x = |t: EulerStep| vec(&(t.fx.transpose() * &gxv + t.lambda_x.transpose() * &glv));
    let grad_u = |t: EulerStep| vec(&(t.fu.transpose() * &gxv + t.lambda_u.transpose() * &glv));
    let want_xx = fd_jacobian(&x, H, |x| grad_x(out(&mut robot, x, &u)));
    let want_ux = fd_jacobian(&x, H, |x| grad_u(out(&mut robot, x, &u)));
    let want_uu = fd_jacobian(&u, H, |u| grad_u(out(&mut robot, &x, u)));
    assert!(
        want_uu.amax() > 1e-6,
        "uu is negligible here: {:e}",
        want_uu.amax()
    );
    for tensor in [false, true] {
        if tensor {
            s.second_order_tensor(&mut robot, &gx, &gl).unwrap();
        } else {
            s.second_order(&mut robot, &gx, &gl).unwrap();
        }
        let m = if tensor { "tensor" } else { "mRNEAc" };
        check(&format!("{m} xx"), &s.xx, &want_xx, tol);
        check(&format!("{m} ux"), &s.ux, &want_ux, tol);
        check(&format!("{m} uu"), &s.uu, &want_uu, 1e-5);
    }
    // the joints' rows are symplectic Euler's
    let mut e = EulerStep::with_integrator(n, r, &act, h, Integrator::SymplecticEuler);
    e.step(&mut robot, &x, &u).unwrap();
    for i in (6..n).chain(n + 6..2 * n) {
        assert_eq!(e.x_next[i], s.x_next[i], "joint entry {i}");
    }
}

#[test]
fn se3_node_does_not_allocate() {
    let mut mc = common::generic_robot("mini_cheetah");
    mc.prepare_derivatives();
    let (n, r) = (mc.nv(), mc.contact_rows());
    let act: Vec<usize> = (6..n).collect();
    let mut s = EulerStep::with_integrator(n, r, &act, 0.01, SE3);
    let (x, u) = (vec![0.1; 2 * n], vec![1.0; n - 6]);
    let (gx, gl) = (vec![0.2; 2 * n], vec![0.01; r]);
    let mut next = vec![0.0; 2 * n];
    let allocs = allocations_in(|| {
        s.step(&mut mc, &x, &u).unwrap();
        s.second_order(&mut mc, &gx, &gl).unwrap();
        let qdd = s.partials.dynamics.qdd.as_slice();
        SE3.advance(0.01, &x[..n], &x[n..], qdd, &mut next).unwrap();
    });
    assert_eq!(allocs, 0);
}
