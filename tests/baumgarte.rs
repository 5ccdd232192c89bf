//! Baumgarte-stabilized contacts (`ContactDynamics::set_baumgarte`,
//! `ContactPartials::set_baumgarte`, Crocoddyl's `ContactModel3D` gains):
//! the constraint `a_c + K_d v_c + K_p (p - p*) = 0`. Forward dynamics
//! against a direct dense KKT solve, first-order partials against central
//! differences of the dynamics, the contracted second order against
//! differences of the first order, zero gains bit for bit the plain
//! constraint, and no allocation; on generated robots through a
//! `ContactSubset` (a stance subset) and on the generic backend; and
//! `EulerStep` (both integrators) with gains against differences of itself.
//!
//! Tolerances as in contact_partials.rs: step 1e-6, 1e-6 relative
//! (max-norm); the KKT comparison is two exact solves, 1e-9.

mod common;

use common::alloc::allocations_in;
use common::{Rng, fd_jacobian, rel_err};
use nalgebra::{DMatrix, DVector};
use rbdgen::robots::mini_cheetah::MiniCheetah;
use rbdgen::robots::planar_quadruped::PlanarQuadruped;
use rbdgen_codegen::{GenericRobot, load};
use rbdgen_ddp::{EulerStep, Integrator};
use rbdgen_runtime::{
    Baumgarte, BaumgarteError, ContactDynamics, ContactPartials, ContactSubset,
    ResidualDerivatives, Robot,
};

const FD_TOL: f64 = 1e-6;
const H: f64 = 1e-6;

fn gains(robot: &impl Robot, rng: &mut Rng) -> Vec<Baumgarte> {
    robot
        .contacts()
        .iter()
        .map(|_| {
            let r = rng.vec(3, -0.3, 0.3);
            Baumgarte {
                kp: rng.range(5.0, 100.0),
                kd: rng.range(1.0, 50.0),
                reference: [r[0], r[1], r[2]],
            }
        })
        .collect()
}

/// `[qdd; lambda]` with gains `g`.
fn nu<R: Robot>(robot: &mut R, g: &[Baumgarte], q: &[f64], v: &[f64], tau: &[f64]) -> Vec<f64> {
    let mut d = ContactDynamics::for_robot(robot);
    d.set_baumgarte(robot, g).unwrap();
    d.forward(robot, q, v, tau).expect("regular contact set");
    d.qdd.iter().chain(d.lambda.iter()).copied().collect()
}

/// `[qdd; lambda]` by a dense KKT solve of
/// `[H -Jᵀ; -J 0] [qdd; λ] = [τ - C; drift + K_d J v + K_p (p - p*)]`.
fn kkt<R: Robot>(robot: &mut R, g: &[Baumgarte], q: &[f64], v: &[f64], tau: &[f64]) -> Vec<f64> {
    let (n, r) = (robot.nv(), robot.contact_rows());
    let mut h = DMatrix::zeros(n, n);
    robot.mass_matrix(q, h.as_view_mut());
    let mut j = DMatrix::zeros(r, n);
    robot.contact_jacobian(q, j.as_view_mut());
    let (mut c, mut drift, mut p) = (vec![0.0; n], vec![0.0; r], vec![0.0; r]);
    robot.bias(q, v, &mut c);
    robot.contact_drift(q, v, &mut drift);
    robot.contact_positions(q, &mut p);
    let jv = &j * DVector::from_column_slice(v);
    let mut k = DMatrix::zeros(n + r, n + r);
    k.view_mut((0, 0), (n, n)).copy_from(&h);
    k.view_mut((0, n), (n, r)).copy_from(&(-j.transpose()));
    k.view_mut((n, 0), (r, n)).copy_from(&(-&j));
    let mut rhs = DVector::zeros(n + r);
    for i in 0..n {
        rhs[i] = tau[i] - c[i];
    }
    let mut row = 0;
    for (contact, g) in robot.contacts().iter().zip(g) {
        for ax in contact.axes.indices() {
            rhs[n + row] = drift[row] + g.kd * jv[row] + g.kp * (p[row] - g.reference[ax]);
            row += 1;
        }
    }
    k.lu()
        .solve(&rhs)
        .expect("regular KKT")
        .iter()
        .copied()
        .collect()
}

fn check(what: &str, name: &str, got: &[f64], want: &[f64], tol: f64) {
    let e = rel_err(got, want);
    assert!(
        e <= tol,
        "{name}: {what}: relative error {e:.3e} > {tol:.0e}"
    );
}

/// `γᵀ ∂ν/∂z` (z = q: 0, v: 1) from fresh first-order partials with gains.
fn gamma_nu_z<R: ResidualDerivatives>(
    robot: &mut R,
    g: &[Baumgarte],
    (gq, gl): (&[f64], &[f64]),
    (q, v, tau): (&[f64], &[f64], &[f64]),
    which: usize,
) -> Vec<f64> {
    let mut p = ContactPartials::for_robot(robot);
    p.set_baumgarte(robot, g).unwrap();
    p.forward(robot, q, v, tau).expect("regular");
    let (a, b) = if which == 0 {
        (&p.dqdd_dq, &p.dlambda_dq)
    } else {
        (&p.dqdd_dv, &p.dlambda_dv)
    };
    let (g, l) = (
        DVector::from_column_slice(gq),
        DVector::from_column_slice(gl),
    );
    (a.transpose() * g + b.transpose() * l)
        .iter()
        .copied()
        .collect()
}

fn stack(a: &DMatrix<f64>, b: &DMatrix<f64>) -> Vec<f64> {
    let mut s = DMatrix::zeros(a.nrows() + b.nrows(), a.ncols());
    s.rows_mut(0, a.nrows()).copy_from(a);
    s.rows_mut(a.nrows(), b.nrows()).copy_from(b);
    s.as_slice().to_vec()
}

/// Every check on one robot (its active contacts) at one random state.
fn check_robot<R: ResidualDerivatives>(robot: &mut R, name: &str, rng: &mut Rng) {
    let (n, r) = (robot.nv(), robot.contact_rows());
    let g = gains(robot, rng);
    let (q, v, tau) = (
        rng.vec(n, -0.5, 0.5),
        rng.vec(n, -1.0, 1.0),
        rng.vec(n, -5.0, 5.0),
    );
    let (gq, gl) = (rng.vec(n, -1.0, 1.0), rng.vec(r, -0.1, 0.1));
    // forward dynamics vs a direct KKT solve
    check(
        "forward vs KKT",
        name,
        &nu(robot, &g, &q, &v, &tau),
        &kkt(robot, &g, &q, &v, &tau),
        1e-9,
    );
    // first order vs FD of the dynamics
    let mut p = ContactPartials::for_robot(robot);
    p.set_baumgarte(robot, &g).unwrap();
    p.forward(robot, &q, &v, &tau).unwrap();
    let fq = fd_jacobian(&q, H, |x| nu(robot, &g, x, &v, &tau));
    check(
        "d/dq",
        name,
        &stack(&p.dqdd_dq, &p.dlambda_dq),
        fq.as_slice(),
        FD_TOL,
    );
    let fv = fd_jacobian(&v, H, |x| nu(robot, &g, &q, x, &tau));
    check(
        "d/dv",
        name,
        &stack(&p.dqdd_dv, &p.dlambda_dv),
        fv.as_slice(),
        FD_TOL,
    );
    let ft = fd_jacobian(&tau, H, |x| nu(robot, &g, &q, &v, x));
    check(
        "d/dtau",
        name,
        &stack(&p.dqdd_dtau, &p.dlambda_dtau),
        ft.as_slice(),
        FD_TOL,
    );
    // the gains change the answer (the test can fail)
    let plain = nu(robot, &vec![Baumgarte::default(); g.len()], &q, &v, &tau);
    assert!(
        rel_err(&plain, &nu(robot, &g, &q, &v, &tau)) > 1e-3,
        "{name}: gains do nothing"
    );
    // contracted second order vs FD of the first order
    p.forward_hess(robot, &gq, &gl).unwrap();
    let (hqq, hqv, hvv, hqt) = (
        p.hess_qq.clone(),
        p.hess_qv.clone(),
        p.hess_vv.clone(),
        p.hess_qtau.clone(),
    );
    let w = (&gq[..], &gl[..]);
    let fqq = fd_jacobian(&q, H, |x| gamma_nu_z(robot, &g, w, (x, &v, &tau), 0));
    check("hess qq", name, hqq.as_slice(), fqq.as_slice(), FD_TOL);
    let fqv = fd_jacobian(&q, H, |x| gamma_nu_z(robot, &g, w, (x, &v, &tau), 1));
    check(
        "hess qv",
        name,
        hqv.as_slice(),
        fqv.transpose().as_slice(),
        FD_TOL,
    );
    let fvv = fd_jacobian(&v, H, |x| gamma_nu_z(robot, &g, w, (&q, x, &tau), 1));
    check("hess vv", name, hvv.as_slice(), fvv.as_slice(), FD_TOL);
    // qτ: d(γᵀ ν_τ)/dq; ν_τ from the τ partials
    let fqt = fd_jacobian(&q, H, |x| {
        let mut p = ContactPartials::for_robot(robot);
        p.set_baumgarte(robot, &g).unwrap();
        p.forward(robot, x, &v, &tau).unwrap();
        let (gv, lv) = (
            DVector::from_column_slice(&gq),
            DVector::from_column_slice(&gl),
        );
        (p.dqdd_dtau.transpose() * gv + p.dlambda_dtau.transpose() * lv)
            .iter()
            .copied()
            .collect()
    });
    check(
        "hess qtau",
        name,
        hqt.as_slice(),
        fqt.transpose().as_slice(),
        FD_TOL,
    );
    // no allocation once set up
    let allocs = allocations_in(|| {
        p.forward(robot, &q, &v, &tau).unwrap();
        p.forward_hess(robot, &gq, &gl).unwrap();
    });
    assert_eq!(allocs, 0, "{name}: allocations");
}

fn stance<R: Robot>(robot: R, names: &[&str]) -> ContactSubset<R> {
    let active: Vec<_> = robot
        .contacts()
        .iter()
        .filter(|c| names.contains(&c.name.as_str()))
        .cloned()
        .collect();
    ContactSubset::new(robot, &active).unwrap()
}

#[test]
fn generated_stance_subsets_match_kkt_and_finite_differences() {
    let mut rng = Rng(31);
    let mut cheetah = stance(MiniCheetah::new(), &["toe_fr", "toe_hl"]);
    check_robot(&mut cheetah, "mini_cheetah fr+hl", &mut rng);
    let names: Vec<String> = PlanarQuadruped::new()
        .contacts()
        .iter()
        .map(|c| c.name.clone())
        .collect();
    let mut planar = stance(PlanarQuadruped::new(), &[names[1].as_str()]);
    check_robot(&mut planar, "planar_quadruped (xz)", &mut rng);
}

#[test]
fn generic_backend_matches_kkt_and_finite_differences() {
    let mut rng = Rng(32);
    let model = load(common::repo("models/mini_cheetah.urdf")).unwrap();
    let mut r = GenericRobot::new(model);
    r.prepare_derivatives();
    check_robot(&mut r, "generic mini_cheetah (4 toes)", &mut rng);
}

#[test]
fn zero_gains_are_the_plain_constraint_bit_for_bit() {
    let mut rng = Rng(33);
    let mut robot = MiniCheetah::new();
    let n = robot.nv();
    let (q, v, tau) = (
        rng.vec(n, -0.5, 0.5),
        rng.vec(n, -1.0, 1.0),
        rng.vec(n, -5.0, 5.0),
    );
    let (gq, gl) = (
        rng.vec(n, -1.0, 1.0),
        rng.vec(robot.contact_rows(), -0.1, 0.1),
    );
    let mut plain = ContactPartials::for_robot(&robot);
    let mut zero = ContactPartials::for_robot(&robot);
    let g = gains(&robot, &mut rng);
    zero.set_baumgarte(&robot, &g).unwrap();
    zero.set_baumgarte(&robot, &vec![Baumgarte::default(); g.len()])
        .unwrap();
    assert!(!zero.dynamics.has_baumgarte());
    for p in [&mut plain, &mut zero] {
        p.forward(&mut robot, &q, &v, &tau).unwrap();
        p.forward_hess(&mut robot, &gq, &gl).unwrap();
    }
    assert_eq!(plain.dynamics.qdd, zero.dynamics.qdd);
    assert_eq!(plain.dynamics.lambda, zero.dynamics.lambda);
    assert_eq!(plain.dqdd_dq, zero.dqdd_dq);
    assert_eq!(plain.dlambda_dv, zero.dlambda_dv);
    assert_eq!(plain.hess_qq, zero.hess_qq);
    assert_eq!(plain.hess_qv, zero.hess_qv);
}

#[test]
fn bad_gains_are_typed_errors() {
    let robot = MiniCheetah::new();
    let mut d = ContactDynamics::for_robot(&robot);
    assert!(matches!(
        d.set_baumgarte(&robot, &[Baumgarte::default()]),
        Err(BaumgarteError::Count {
            expected: 4,
            got: 1
        })
    ));
    let mut g = vec![Baumgarte::default(); 4];
    g[2].kd = f64::NAN;
    let e = d.set_baumgarte(&robot, &g).unwrap_err();
    assert!(
        matches!(&e, BaumgarteError::NonFinite { contact } if contact == "toe_hr"),
        "{e}"
    );
}

/// An `EulerStep` with gains: `fx`, `fu`, `λ_x`, `λ_u` against central
/// differences of the step, `xx`, `ux` against differences of
/// `fxᵀγx + λxᵀγλ` (resp. `fuᵀ…`), for `integrator`.
fn step_checks<R: ResidualDerivatives>(
    robot: &mut R,
    name: &str,
    rng: &mut Rng,
    integrator: Integrator,
) {
    let (n, r) = (robot.nv(), robot.contact_rows());
    let actuated: Vec<usize> = (0..n)
        .filter(|&i| !robot.coordinate_name(i).starts_with("root_"))
        .collect();
    let g = gains(robot, rng);
    let (x, u) = (
        rng.vec(2 * n, -0.5, 0.5),
        rng.vec(actuated.len(), -3.0, 3.0),
    );
    let (gx, gl) = (rng.vec(2 * n, -1.0, 1.0), rng.vec(r, -0.05, 0.05));
    let fresh = |robot: &mut R, x: &[f64], u: &[f64]| {
        let mut t = EulerStep::with_integrator(n, r, &actuated, 0.01, integrator);
        t.set_baumgarte(robot, &g).unwrap();
        t.step(robot, x, u).unwrap();
        t
    };
    let mut s = fresh(robot, &x, &u);
    let next = |t: &EulerStep| -> Vec<f64> {
        t.x_next
            .iter()
            .chain(t.partials.dynamics.lambda.iter())
            .copied()
            .collect()
    };
    let fx = fd_jacobian(&x, H, |x| next(&fresh(robot, x, &u)));
    check(
        "[fx; λx]",
        name,
        &stack(&s.fx, &s.lambda_x),
        fx.as_slice(),
        FD_TOL,
    );
    let fu = fd_jacobian(&u, H, |u| next(&fresh(robot, &x, u)));
    check(
        "[fu; λu]",
        name,
        &stack(&s.fu, &s.lambda_u),
        fu.as_slice(),
        FD_TOL,
    );
    s.second_order(robot, &gx, &gl).unwrap();
    let (gxv, glv) = (
        DVector::from_column_slice(&gx),
        DVector::from_column_slice(&gl),
    );
    let grad = |t: &EulerStep, wrt_u: bool| -> Vec<f64> {
        let (a, b) = if wrt_u {
            (&t.fu, &t.lambda_u)
        } else {
            (&t.fx, &t.lambda_x)
        };
        (a.transpose() * &gxv + b.transpose() * &glv)
            .iter()
            .copied()
            .collect()
    };
    let xx = fd_jacobian(&x, H, |x| grad(&fresh(robot, x, &u), false));
    check("xx", name, s.xx.as_slice(), xx.as_slice(), FD_TOL);
    let ux = fd_jacobian(&x, H, |x| grad(&fresh(robot, x, &u), true));
    check("ux", name, s.ux.as_slice(), ux.as_slice(), FD_TOL);
}

#[test]
fn euler_steps_with_gains_match_finite_differences() {
    let mut rng = Rng(34);
    for integrator in [Integrator::Euler, Integrator::SymplecticEuler] {
        let mut cheetah = stance(MiniCheetah::new(), &["toe_fl", "toe_hr"]);
        step_checks(&mut cheetah, "mini_cheetah fl+hr", &mut rng, integrator);
        let mut planar = PlanarQuadruped::new();
        step_checks(&mut planar, "planar_quadruped", &mut rng, integrator);
    }
}
