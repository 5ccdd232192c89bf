//! Partials of the forward contact dynamics and the impact map
//! (`rbdgen_runtime::ContactPartials`): first order and the paper's
//! contracted second order against central finite differences of the
//! dynamics themselves, the paper's way against the tensor baseline, on every
//! shipped model (generated code) and fixture robots (generic backend).
//!
//! Tolerances: finite differences with step 1e-6 of quantities of order 1-100
//! have truncation ~1e-12·|f'''| and cancellation ~1e-10 relative, so 1e-6
//! relative (max-norm) is loose but any wrong sign or block fails by O(1).
//! Paper vs tensor: the same numbers by two algebraic routes, 1e-9.

mod common;

use common::alloc::allocations_in;
use common::{Rng, fd_jacobian, rel_err};
use nalgebra::DMatrix;
use rbdgen::robots::MODELS;
use rbdgen::with_robot;
use rbdgen_codegen::{GenericRobot, LoadOptions, load, load_with};
use rbdgen_runtime::{
    Contact, ContactDynamics, ContactPartials, DynamicsError, GammaError, ResidualDerivatives,
    Robot, RootKind,
};

const FD_TOL: f64 = 1e-6;
const H: f64 = 1e-6;

struct Case {
    q: Vec<f64>,
    v: Vec<f64>,
    tau: Vec<f64>,
    gq: Vec<f64>,
    gl: Vec<f64>,
}

fn case(n: usize, r: usize, rng: &mut Rng) -> Case {
    Case {
        q: rng.vec(n, -0.6, 0.6),
        v: rng.vec(n, -1.0, 1.0),
        tau: rng.vec(n, -5.0, 5.0),
        gq: rng.vec(n, -1.0, 1.0),
        gl: rng.vec(r, -0.1, 0.1),
    }
}

/// `[qdd; lambda]` at `(q, v, tau)`.
fn nu<R: Robot>(robot: &mut R, q: &[f64], v: &[f64], tau: &[f64]) -> Vec<f64> {
    let mut d = ContactDynamics::for_robot(robot);
    d.forward(robot, q, v, tau).expect("regular contact set");
    d.qdd.iter().chain(d.lambda.iter()).copied().collect()
}

/// `[v⁺; Λ]` at `(q, v⁻)`.
fn nu_impact<R: Robot>(robot: &mut R, q: &[f64], vm: &[f64]) -> Vec<f64> {
    let mut d = ContactDynamics::for_robot(robot);
    d.impact(robot, q, vm).expect("regular contact set");
    d.v_plus.iter().chain(d.impulse.iter()).copied().collect()
}

fn stack(a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
    let mut s = DMatrix::zeros(a.nrows() + b.nrows(), a.ncols());
    s.rows_mut(0, a.nrows()).copy_from(a);
    s.rows_mut(a.nrows(), b.nrows()).copy_from(b);
    s
}

fn check(what: &str, name: &str, got: &DMatrix<f64>, want: &DMatrix<f64>, tol: f64) {
    let e = rel_err(got.as_slice(), want.as_slice());
    assert!(
        e <= tol,
        "{name}: {what}: relative error {e:.3e} > {tol:.0e}"
    );
}

/// `γᵀ ∂ν/∂z` as a row vector, from fresh first-order partials.
fn gamma_nu_z<R: ResidualDerivatives>(
    robot: &mut R,
    c: &Case,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    which: usize,
) -> Vec<f64> {
    let mut p = ContactPartials::for_robot(robot);
    p.forward(robot, q, v, tau).expect("regular");
    let (a, b) = match which {
        0 => (&p.dqdd_dq, &p.dlambda_dq),
        1 => (&p.dqdd_dv, &p.dlambda_dv),
        _ => (&p.dqdd_dtau, &p.dlambda_dtau),
    };
    let g = nalgebra::DVector::from_column_slice(&c.gq);
    let l = nalgebra::DVector::from_column_slice(&c.gl);
    (a.transpose() * g + b.transpose() * l)
        .iter()
        .copied()
        .collect()
}

fn gamma_impact_z<R: ResidualDerivatives>(
    robot: &mut R,
    c: &Case,
    q: &[f64],
    vm: &[f64],
    which: usize,
) -> Vec<f64> {
    let mut p = ContactPartials::for_robot(robot);
    p.impact(robot, q, vm).expect("regular");
    let (a, b) = if which == 0 {
        (&p.dvplus_dq, &p.dimpulse_dq)
    } else {
        (&p.dvplus_dvminus, &p.dimpulse_dvminus)
    };
    let g = nalgebra::DVector::from_column_slice(&c.gq);
    let l = nalgebra::DVector::from_column_slice(&c.gl);
    (a.transpose() * g + b.transpose() * l)
        .iter()
        .copied()
        .collect()
}

/// Every check on one robot at one random state.
fn check_robot<R: ResidualDerivatives>(robot: &mut R, name: &str, rng: &mut Rng) {
    let (n, r) = (robot.nv(), robot.contact_rows());
    let c = case(n, r, rng);
    let mut p = ContactPartials::for_robot(robot);
    p.forward(robot, &c.q, &c.v, &c.tau)
        .expect("regular contact set");
    // first order
    let dq = fd_jacobian(&c.q, H, |q| nu(robot, q, &c.v, &c.tau));
    check(
        "forward_dq",
        name,
        &stack(&p.dqdd_dq, &p.dlambda_dq),
        &dq,
        FD_TOL,
    );
    let dv = fd_jacobian(&c.v, H, |v| nu(robot, &c.q, v, &c.tau));
    check(
        "forward_dv",
        name,
        &stack(&p.dqdd_dv, &p.dlambda_dv),
        &dv,
        FD_TOL,
    );
    let dt = fd_jacobian(&c.tau, H, |t| nu(robot, &c.q, &c.v, t));
    check(
        "forward_dtau",
        name,
        &stack(&p.dqdd_dtau, &p.dlambda_dtau),
        &dt,
        FD_TOL,
    );
    // second order, the paper's way, vs FD of γᵀ ν_z
    p.forward_hess(robot, &c.gq, &c.gl).unwrap();
    let paper = [
        p.hess_qq.clone(),
        p.hess_qv.clone(),
        p.hess_vv.clone(),
        p.hess_qtau.clone(),
    ];
    // qq[(i, j)] = d(γᵀ ν_q)_i / dq_j ; qv[(i, j)] = d(γᵀ ν_v)_j / dq_i
    let fqq = fd_jacobian(&c.q, H, |q| gamma_nu_z(robot, &c, q, &c.v, &c.tau, 0));
    check("forward_hess.qq", name, &paper[0], &fqq, FD_TOL);
    let fqv = fd_jacobian(&c.q, H, |q| gamma_nu_z(robot, &c, q, &c.v, &c.tau, 1));
    check("forward_hess.qv", name, &paper[1], &fqv.transpose(), FD_TOL);
    let fvv = fd_jacobian(&c.v, H, |v| gamma_nu_z(robot, &c, &c.q, v, &c.tau, 1));
    check("forward_hess.vv", name, &paper[2], &fvv, FD_TOL);
    let fqt = fd_jacobian(&c.q, H, |q| gamma_nu_z(robot, &c, q, &c.v, &c.tau, 2));
    check(
        "forward_hess.qtau",
        name,
        &paper[3],
        &fqt.transpose(),
        FD_TOL,
    );
    // the tensor baseline gives the same numbers
    p.forward_hess_tensor(robot, &c.gq, &c.gl).unwrap();
    let tensor = [&p.hess_qq, &p.hess_qv, &p.hess_vv, &p.hess_qtau];
    for (k, (a, b)) in paper.iter().zip(tensor).enumerate() {
        let scale = a.amax().max(1.0);
        let e = (a - b).amax() / scale;
        assert!(e <= 1e-9, "{name}: paper vs tensor block {k}: {e:.3e}");
    }
    if r == 0 {
        return;
    }
    // impact map
    let vm = &c.v;
    p.impact(robot, &c.q, vm).expect("regular contact set");
    let iq = fd_jacobian(&c.q, H, |q| nu_impact(robot, q, vm));
    check(
        "impact_dq",
        name,
        &stack(&p.dvplus_dq, &p.dimpulse_dq),
        &iq,
        FD_TOL,
    );
    let iv = fd_jacobian(vm, H, |v| nu_impact(robot, &c.q, v));
    check(
        "impact_dv",
        name,
        &stack(&p.dvplus_dvminus, &p.dimpulse_dvminus),
        &iv,
        FD_TOL,
    );
    p.impact_hess(robot, &c.gq, &c.gl).unwrap();
    let hq = fd_jacobian(&c.q, H, |q| gamma_impact_z(robot, &c, q, vm, 0));
    check("impact_hess.qq", name, &p.impact_hess_qq, &hq, FD_TOL);
    let hv = fd_jacobian(&c.q, H, |q| gamma_impact_z(robot, &c, q, vm, 1));
    check(
        "impact_hess.qv",
        name,
        &p.impact_hess_qv,
        &hv.transpose(),
        FD_TOL,
    );
    // and v⁻v⁻ really is zero
    let vv = fd_jacobian(vm, H, |v| gamma_impact_z(robot, &c, &c.q, v, 1));
    assert!(vv.amax() < 1e-6, "{name}: impact is not linear in v⁻");
}

#[test]
fn generated_robots_partials_match_finite_differences() {
    let mut rng = Rng(21);
    for m in MODELS {
        with_robot!(m.name, |robot| check_robot(&mut robot, m.name, &mut rng)).unwrap();
    }
}

#[test]
fn generic_backend_partials_match_finite_differences() {
    let mut rng = Rng(5);
    // a floating quadruped with four 3D feet, a fixed arm with a 3D tool contact
    let anymal = load_with(
        common::repo("tests/fixtures/urdf/anymal.urdf"),
        &LoadOptions {
            root: Some(RootKind::Floating),
            ..Default::default()
        },
    )
    .unwrap();
    let feet = ["LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"];
    let mut anymal =
        GenericRobot::with_contacts(anymal, feet.iter().map(|f| contact(f, "xyz")).collect())
            .unwrap();
    check_robot(&mut anymal, "anymal", &mut rng);
    let ur5 = load(common::repo("tests/fixtures/urdf/ur5.urdf")).unwrap();
    let mut ur5 = GenericRobot::with_contacts(ur5, vec![contact("tool0", "xz")]).unwrap();
    check_robot(&mut ur5, "ur5", &mut rng);
    // no contacts at all: plain (ABA) derivatives
    let kinova = load(common::repo("tests/fixtures/urdf/kinova.urdf")).unwrap();
    let mut kinova = GenericRobot::with_contacts(kinova, vec![]).unwrap();
    check_robot(&mut kinova, "kinova", &mut rng);
}

fn contact(link: &str, axes: &str) -> Contact {
    Contact {
        name: link.into(),
        link: link.into(),
        point: [0.0; 3],
        axes: rbdgen_runtime::Axes::parse(axes).unwrap(),
    }
}

#[test]
fn degenerate_input_gets_clear_errors() {
    let model = load(common::repo("models/planar_quadruped.urdf")).unwrap();
    // the same foot twice: rank-deficient
    let mut twice = GenericRobot::with_contacts(
        model.clone(),
        vec![contact("front_shank", "xz"), contact("front_shank", "xz")],
    )
    .unwrap();
    let n = twice.nv();
    let mut p = ContactPartials::for_robot(&twice);
    let err = p
        .forward(&mut twice, &vec![0.1; n], &vec![0.0; n], &vec![0.0; n])
        .unwrap_err();
    assert!(
        matches!(err, DynamicsError::RankDeficientContacts { .. }),
        "{err}"
    );
    assert!(err.to_string().contains("front_shank"), "{err}");
    // gamma of the wrong length
    let mut robot = GenericRobot::new(model);
    let (n, r) = (robot.nv(), robot.contact_rows());
    let mut p = ContactPartials::for_robot(&robot);
    p.forward(&mut robot, &vec![0.1; n], &vec![0.0; n], &vec![0.0; n])
        .unwrap();
    let e: GammaError = p
        .forward_hess(&mut robot, &vec![0.0; n + 1], &vec![0.0; r])
        .unwrap_err();
    assert_eq!((e.field, e.expected, e.got), ("qdd", n, n + 1));
    let e = p
        .forward_hess(&mut robot, &vec![0.0; n], &vec![0.0; r + 2])
        .unwrap_err();
    assert!(e.to_string().contains("gamma.lambda"), "{e}");
}

#[test]
fn partials_of_generated_robots_do_not_allocate() {
    for m in MODELS {
        let allocs = with_robot!(m.name, |robot| {
            let (n, r) = (robot.nv(), robot.contact_rows());
            let mut p = ContactPartials::for_robot(&robot);
            let (q, v, t) = (vec![0.2; n], vec![0.1; n], vec![0.5; n]);
            let (gq, gl) = (vec![0.3; n], vec![0.01; r]);
            p.forward(&mut robot, &q, &v, &t).unwrap();
            allocations_in(|| {
                p.forward(&mut robot, &q, &v, &t).unwrap();
                p.forward_hess(&mut robot, &gq, &gl).unwrap();
                p.impact(&mut robot, &q, &v).unwrap();
                p.impact_hess(&mut robot, &gq, &gl).unwrap();
            })
        })
        .unwrap();
        assert_eq!(allocs, 0, "{}: partials allocated", m.name);
    }
}
