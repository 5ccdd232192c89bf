//! `Phase::baumgarte` through hybrid DDP: the rollout's running nodes obey
//! the stabilized constraint (checked against `ContactDynamics` with the
//! same gains), the backward sweep's quadratic model stays exact to second
//! order along the step (full second order, the paper's way), the tensor
//! baseline's iterates are mRNEAc's, and non-finite gains are a typed build
//! error. A short double-stance problem
//! on the generated planar quadruped.

mod common;

use nalgebra::DVector;
use rbdgen_codegen::GenericRobot as Generated;
use rbdgen_ddp::{
    CostSum, DdpOptions, DdpSolver, GaitBuilder, Phase, Quadratic, SecondOrder, Selector,
    ShootingProblem, ShootingProblemError,
};
use rbdgen_gaits::problems::planar_bound::{pd_guess, planar_q0};
use rbdgen_runtime::{Baumgarte, ContactDynamics, Robot};

const H: f64 = 0.01;

fn problem(gains: Option<(f64, f64)>) -> Result<ShootingProblem<Generated>, ShootingProblemError> {
    let robot = rbdgen_testkit::generic_robot("planar_quadruped");
    let (n, nu) = (robot.nv(), robot.actuated().len());
    let mut x0 = vec![0.0; 2 * n];
    x0[..n].copy_from_slice(&planar_q0());
    x0[n] = 0.3;
    let cost = CostSum::new()
        .with(Quadratic::new(Selector::State, &x0, &vec![1.0; 2 * n]))
        .with(Quadratic::new(
            Selector::Control,
            &vec![0.0; nu],
            &vec![0.01; nu],
        ));
    let mut phase = Phase::new("stance", &["front_foot", "back_foot"], 12, H)
        .cost(cost)
        .end_cost(Quadratic::new(Selector::State, &x0, &vec![10.0; 2 * n]));
    if let Some((kp, kd)) = gains {
        phase = phase.baumgarte(kp, kd);
    }
    GaitBuilder::new().phase(phase).build(robot, &x0)
}

fn solver(gains: Option<(f64, f64)>, mode: SecondOrder) -> DdpSolver<Generated> {
    let mut p = problem(gains).unwrap();
    let us = pd_guess(&mut p, 30.0, 1.0);
    let opts = DdpOptions {
        mode,
        regularize_state: false,
        ..DdpOptions::default()
    };
    DdpSolver::new(p, opts, &us).unwrap()
}

#[test]
fn the_rollout_obeys_the_stabilized_constraint() {
    let (kp, kd) = (10.0, 30.0);
    let s = solver(Some((kp, kd)), SecondOrder::Mrneac);
    let plain = solver(None, SecondOrder::Mrneac);
    let mut robot = rbdgen_testkit::generic_robot("planar_quadruped");
    let n = robot.nv();
    let g = vec![
        Baumgarte {
            kp,
            kd,
            reference: [0.0; 3]
        };
        robot.contacts().len()
    ];
    let mut d = ContactDynamics::for_robot(&robot);
    d.set_baumgarte(&robot, &g).unwrap();
    let (x, u) = (&s.states()[0], &s.controls()[0]);
    let mut tau = vec![0.0; n];
    for (k, &i) in robot.actuated().to_vec().iter().enumerate() {
        tau[i] = u[k];
    }
    d.forward(&mut robot, &x.as_slice()[..n], &x.as_slice()[n..], &tau)
        .unwrap();
    // explicit Euler: q⁺ = q + h v, v⁺ = v + h q̈
    let want = DVector::from_iterator(
        2 * n,
        (0..n)
            .map(|i| x[i] + H * x[n + i])
            .chain((0..n).map(|i| x[n + i] + H * d.qdd[i])),
    );
    let got = &s.states()[1];
    assert!(
        (got - &want).amax() <= 1e-12 * want.amax(),
        "first node: {got} vs {want}"
    );
    assert!(
        (&s.forces()[0] - &d.lambda).amax() <= 1e-9 * d.lambda.amax(),
        "forces"
    );
    assert!(
        (&plain.states()[2] - &s.states()[2]).amax() > 1e-6,
        "the gains do not reach the rollout"
    );
}

#[test]
fn the_sweep_model_with_gains_is_exact_to_second_order() {
    let mut s = solver(Some((10.0, 30.0)), SecondOrder::Mrneac);
    for _ in 0..2 {
        s.iterate().unwrap();
    }
    s.update_multipliers();
    let err = common::ddp_model::second_order_model_error(&mut s, "baumgarte mrneac");
    assert!(err < 1e-3, "second-order coefficient off by {err:e}");
}

#[test]
fn tensor_iterates_with_gains_are_mrneacs() {
    let gains = Some((10.0, 30.0));
    let mut a = solver(gains, SecondOrder::Mrneac);
    let mut b = solver(gains, SecondOrder::Tensor);
    let mut plain = solver(None, SecondOrder::Tensor);
    common::ddp_model::assert_same_iterates(&mut a, &mut b, 4, |a, b, it, _, _| {
        let scale = a.states().iter().fold(1.0f64, |m, x| m.max(x.amax()));
        for (k, (xa, xb)) in a.states().iter().zip(b.states()).enumerate() {
            let e = (xa - xb).amax() / scale;
            assert!(
                e <= 1e-8,
                "iteration {it}, node {k}: states differ by {e:e}"
            );
        }
    });
    // without the gains the iterates are others (the test can fail)
    for _ in 0..4 {
        plain.iterate().unwrap();
    }
    assert!(
        (plain.cost() - b.cost()).abs() > 1e-6 * b.cost().abs(),
        "the gains do not reach the iterates"
    );
}

#[test]
fn non_finite_gains_are_a_build_error() {
    let e = problem(Some((f64::NAN, 1.0))).unwrap_err();
    assert!(
        matches!(e, ShootingProblemError::BadBaumgarte { index: 0, .. }),
        "{e}"
    );
}
