//! The shooting-problem nodes (`EulerStep` with either `Integrator`,
//! `ImpactStep`): first derivatives and the contracted second derivatives
//! against central finite differences of the steps themselves, on generated
//! robots. Tolerance 1e-6 relative, as in tests/contact_partials.rs.

use rbdgen_testkit as common;
rbdgen_testkit::count_allocations!();

use common::alloc::allocations_in;
use common::{Rng, fd_jacobian, rel_err};
use nalgebra::{DMatrix, DVector};
use rbdgen_ddp::{EulerStep, ImpactStep, Integrator};
use rbdgen_runtime::{ResidualDerivatives, Robot};

const H: f64 = 1e-6;
const TOL: f64 = 1e-6;

fn check(what: &str, got: &DMatrix<f64>, want: &DMatrix<f64>) {
    let e = rel_err(got.as_slice(), want.as_slice());
    assert!(e <= TOL, "{what}: relative error {e:.3e}");
}

fn euler_checks<R: ResidualDerivatives>(
    robot: &mut R,
    name: &str,
    rng: &mut Rng,
    integrator: Integrator,
) {
    let (n, r) = (robot.nv(), robot.contact_rows());
    // the joints, not the root chain
    let actuated: Vec<usize> = (0..n)
        .filter(|&i| !robot.coordinate_name(i).starts_with("root_"))
        .collect();
    let nu = actuated.len();
    let h = 0.01;
    let x: Vec<f64> = rng.vec(2 * n, -0.5, 0.5);
    let u: Vec<f64> = rng.vec(nu, -3.0, 3.0);
    let gx: Vec<f64> = rng.vec(2 * n, -1.0, 1.0);
    let gl: Vec<f64> = rng.vec(r, -0.05, 0.05);
    let mut s = EulerStep::with_integrator(n, r, &actuated, h, integrator);
    s.step(robot, &x, &u).unwrap();
    let (fx, fu, lx, lu) = (
        s.fx.clone(),
        s.fu.clone(),
        s.lambda_x.clone(),
        s.lambda_u.clone(),
    );
    let out = |robot: &mut R, x: &[f64], u: &[f64]| {
        let mut t = EulerStep::with_integrator(n, r, &actuated, h, integrator);
        t.step(robot, x, u).unwrap();
        let lam: Vec<f64> = t.partials.dynamics.lambda.iter().copied().collect();
        (t.x_next.iter().copied().collect::<Vec<f64>>(), lam, t)
    };
    let want_fx = fd_jacobian(&x, H, |x| out(robot, x, &u).0);
    check(&format!("{name}: fx"), &fx, &want_fx);
    let want_fu = fd_jacobian(&u, H, |u| out(robot, &x, u).0);
    check(&format!("{name}: fu"), &fu, &want_fu);
    if r > 0 {
        check(
            &format!("{name}: lambda_x"),
            &lx,
            &fd_jacobian(&x, H, |x| out(robot, x, &u).1),
        );
        check(
            &format!("{name}: lambda_u"),
            &lu,
            &fd_jacobian(&u, H, |u| out(robot, &x, u).1),
        );
    }
    // second order: derivative of g(x, u) = fxᵀ γx + λxᵀ γλ (resp. u)
    s.second_order(robot, &gx, &gl).unwrap();
    let (gxv, glv) = (
        DVector::from_column_slice(&gx),
        DVector::from_column_slice(&gl),
    );
    let grad_x = |robot: &mut R, x: &[f64], u: &[f64]| {
        let t = out(robot, x, u).2;
        (t.fx.transpose() * &gxv + t.lambda_x.transpose() * &glv)
            .iter()
            .copied()
            .collect::<Vec<f64>>()
    };
    let grad_u = |robot: &mut R, x: &[f64], u: &[f64]| {
        let t = out(robot, x, u).2;
        (t.fu.transpose() * &gxv + t.lambda_u.transpose() * &glv)
            .iter()
            .copied()
            .collect::<Vec<f64>>()
    };
    check(
        &format!("{name}: xx"),
        &s.xx,
        &fd_jacobian(&x, H, |x| grad_x(robot, x, &u)),
    );
    check(
        &format!("{name}: ux"),
        &s.ux,
        &fd_jacobian(&x, H, |x| grad_u(robot, x, &u)),
    );
    let uu = fd_jacobian(&u, H, |u| grad_u(robot, &x, u));
    assert!(
        uu.amax() < 1e-6 * (1.0 + fu.amax()),
        "{name}: uu is not zero: {}",
        uu.amax()
    );
    assert!(s.second_order(robot, &gx[1..], &gl).is_err());
    // the tensor baseline: the same contraction
    let paper = (s.xx.clone(), s.ux.clone());
    s.second_order_tensor(robot, &gx, &gl).unwrap();
    let e = rel_err(s.xx.as_slice(), paper.0.as_slice());
    assert!(e <= 1e-9, "{name}: xx paper vs tensor {e:.3e}");
    let e = rel_err(s.ux.as_slice(), paper.1.as_slice());
    assert!(e <= 1e-9, "{name}: ux paper vs tensor {e:.3e}");
}

fn impact_checks<R: ResidualDerivatives>(robot: &mut R, name: &str, rng: &mut Rng) {
    let (n, r) = (robot.nv(), robot.contact_rows());
    let x: Vec<f64> = rng.vec(2 * n, -0.5, 0.5);
    let gx: Vec<f64> = rng.vec(2 * n, -1.0, 1.0);
    let gl: Vec<f64> = rng.vec(r, -0.5, 0.5);
    let mut s = ImpactStep::new(n, r);
    s.step(robot, &x).unwrap();
    let out = |robot: &mut R, x: &[f64]| {
        let mut t = ImpactStep::new(n, r);
        t.step(robot, x).unwrap();
        t
    };
    let want = fd_jacobian(&x, H, |x| out(robot, x).x_next.iter().copied().collect());
    check(&format!("{name}: impact fx"), &s.fx, &want);
    let want = fd_jacobian(&x, H, |x| {
        out(robot, x)
            .partials
            .dynamics
            .impulse
            .iter()
            .copied()
            .collect()
    });
    check(&format!("{name}: impact impulse_x"), &s.impulse_x, &want);
    s.second_order(robot, &gx, &gl).unwrap();
    let (gxv, glv) = (
        DVector::from_column_slice(&gx),
        DVector::from_column_slice(&gl),
    );
    let want = fd_jacobian(&x, H, |x| {
        let t = out(robot, x);
        (t.fx.transpose() * &gxv + t.impulse_x.transpose() * &glv)
            .iter()
            .copied()
            .collect()
    });
    check(&format!("{name}: impact xx"), &s.xx, &want);
}

#[test]
fn euler_and_impact_steps_match_finite_differences() {
    let mut rng = Rng(99);
    let mut pq = common::generic_robot("planar_quadruped");
    euler_checks(&mut pq, "planar_quadruped", &mut rng, Integrator::Euler);
    impact_checks(&mut pq, "planar_quadruped", &mut rng);
    let mut mc = common::generic_robot("mini_cheetah");
    euler_checks(&mut mc, "mini_cheetah", &mut rng, Integrator::Euler);
    impact_checks(&mut mc, "mini_cheetah", &mut rng);
}

#[test]
fn symplectic_steps_match_finite_differences() {
    let mut rng = Rng(123);
    let mut pq = common::generic_robot("planar_quadruped");
    euler_checks(
        &mut pq,
        "planar_quadruped",
        &mut rng,
        Integrator::SymplecticEuler,
    );
    let mut mc = common::generic_robot("mini_cheetah");
    euler_checks(
        &mut mc,
        "mini_cheetah",
        &mut rng,
        Integrator::SymplecticEuler,
    );
}

#[test]
fn symplectic_step_is_the_semi_implicit_rule() {
    // v⁺ = v + h q̈, q⁺ = q + h v⁺; explicit Euler's q⁺ = q + h v differs
    // (and so do the position rows of f_x, f_u), its v⁺ and λ do not
    let mut pq = common::generic_robot("planar_quadruped");
    let (n, r) = (pq.nv(), pq.contact_rows());
    let act: Vec<usize> = (3..n).collect();
    let mut rng = Rng(5);
    let (x, u) = (rng.vec(2 * n, -0.5, 0.5), rng.vec(n - 3, -3.0, 3.0));
    let h = 0.01;
    let mut e = EulerStep::new(n, r, &act, h);
    let mut s = EulerStep::with_integrator(n, r, &act, h, Integrator::SymplecticEuler);
    assert_eq!(e.integrator(), Integrator::Euler);
    assert_eq!(s.integrator(), Integrator::SymplecticEuler);
    e.step(&mut pq, &x, &u).unwrap();
    s.step(&mut pq, &x, &u).unwrap();
    let qdd = &s.partials.dynamics.qdd;
    for i in 0..n {
        let v_plus = x[n + i] + h * qdd[i];
        assert_eq!(s.x_next[n + i], v_plus);
        assert_eq!(s.x_next[i], x[i] + h * v_plus);
        assert_eq!(e.x_next[n + i], v_plus);
        assert_eq!(e.x_next[i], x[i] + h * x[n + i]);
    }
    assert_eq!(e.lambda_x, s.lambda_x);
    assert_eq!(e.lambda_u, s.lambda_u);
    let v_rows = |m: &DMatrix<f64>| m.rows(n, n).into_owned();
    assert_eq!(v_rows(&e.fx), v_rows(&s.fx));
    assert_eq!(v_rows(&e.fu), v_rows(&s.fu));
    // q rows: Euler's [I, hI] and 0 plus h² ∂q̈
    let p = &s.partials;
    let mut want = DMatrix::zeros(n, 2 * n);
    want.columns_mut(0, n).copy_from(&p.dqdd_dq);
    want.columns_mut(n, n).copy_from(&p.dqdd_dv);
    let got = s.fx.rows(0, n) - e.fx.rows(0, n);
    let err = rel_err(got.as_slice(), (want * (h * h)).as_slice());
    assert!(err < 1e-9, "q rows of f_x: {err:e}");
    assert!((s.fu.rows(0, n) - e.fu.rows(n, n) * h).amax() < 1e-12);
    assert!(e.fu.rows(0, n).amax() == 0.0 && s.fu.rows(0, n).amax() > 0.0);
}

#[test]
fn steps_do_not_allocate() {
    let mut mc = common::generic_robot("mini_cheetah");
    mc.prepare_derivatives();
    let (n, r) = (mc.nv(), mc.contact_rows());
    let act: Vec<usize> = (6..n).collect();
    let mut e = EulerStep::new(n, r, &act, 0.01);
    let mut s = EulerStep::with_integrator(n, r, &act, 0.01, Integrator::SymplecticEuler);
    let mut i = ImpactStep::new(n, r);
    let (x, u) = (vec![0.1; 2 * n], vec![1.0; n - 6]);
    let (gx, gl) = (vec![0.2; 2 * n], vec![0.01; r]);
    let allocs = allocations_in(|| {
        e.step(&mut mc, &x, &u).unwrap();
        e.second_order(&mut mc, &gx, &gl).unwrap();
        s.step(&mut mc, &x, &u).unwrap();
        s.second_order(&mut mc, &gx, &gl).unwrap();
        i.step(&mut mc, &x).unwrap();
        i.second_order(&mut mc, &gx, &gl).unwrap();
    });
    assert_eq!(allocs, 0);
}
