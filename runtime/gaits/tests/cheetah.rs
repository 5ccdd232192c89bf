//! The Mini Cheetah (floating base, 18 DoF, four feet) on hybrid DDP: a
//! short 3D bound converges to a physically sensible motion, the
//! backward sweep's model (3D contact dynamics, impacts, ground clearance,
//! friction pyramid) is exact to second order along the step, and
//! Crocoddyl's bounding phases give the node structure the anchor has;
//! the paper's and the tensor baseline's iterates agree.

mod common;

use rbdgen_codegen::GenericRobot as Generated;
use rbdgen_ddp::{DdpOptions, DdpSolver, NodeKind, SecondOrder, ShootingProblemError, Termination};
use rbdgen_gaits::checks::{CheckKind, CheckLimits, physical_checks};
use rbdgen_gaits::problems::crocoddyl_phases::bounding;
use rbdgen_gaits::problems::mini_cheetah::{self as cheetah, CheetahSpec};
use rbdgen_gaits::problems::planar_bound::FRICTION;
use rbdgen_gaits::problems::total_mass;

fn short() -> CheetahSpec {
    CheetahSpec {
        speed: 0.5,
        h: 4e-3,
        stance_knots: 18,
        flight_knots: 12,
    }
}

fn solver(options: DdpOptions) -> DdpSolver<Generated> {
    let mut problem =
        cheetah::bounding(rbdgen_testkit::generic_robot("mini_cheetah"), &short()).unwrap();
    let us = cheetah::pd_guess(&mut problem).unwrap();
    DdpSolver::new(problem, options, &us).unwrap()
}

#[test]
fn a_short_3d_bound_converges_to_a_physical_motion() {
    let mut s = solver(DdpOptions {
        max_iterations: 100,
        ..DdpOptions::default()
    });
    let initial = s.cost();
    let r = s.solve();
    assert_eq!(r.termination, Termination::Converged, "{r:?}");
    assert!(r.cost < initial, "{} vs {initial}", r.cost);
    // torque limits, friction pyramid, unilateral forces, swing feet above
    // the ground (relaxed barriers and a penalty: small, not zero)
    assert!(r.violation < 1e-3, "violation {}", r.violation);
    assert!(r.switching < 1e-3, "switching {}", r.switching);
    let xs = s.states().to_vec();
    let (us, ls) = (s.controls().to_vec(), s.forces().to_vec());
    let c = physical_checks(
        s.problem_mut(),
        &xs,
        &us,
        &ls,
        &CheckLimits::new(FRICTION, 1e-3),
    );
    let lowest = c.get(CheckKind::SwingHeight).worst.unwrap();
    let ratio = c.get(CheckKind::Friction).worst.unwrap();
    let normal = c.get(CheckKind::NormalForce).worst.unwrap();
    assert!(
        c.get(CheckKind::Friction).pass && c.get(CheckKind::Finite).pass,
        "{c}"
    );
    assert!(lowest > -1e-3, "a swing foot {lowest} m below the ground");
    assert!(ratio <= FRICTION, "friction ratio {ratio}");
    assert!(normal > 0.0, "a stance foot pulls: {normal} N");
    // it moves forward, about at the commanded speed
    let t = s.problem().times();
    let n = xs.len() - 1;
    let speed = (xs[n][0] - xs[0][0]) / (t[n] - t[0]);
    assert!((0.25..0.75).contains(&speed), "average speed {speed} m/s");
    assert!(s.states().iter().all(|x| x.iter().all(|v| v.is_finite())));
}

#[test]
fn the_3d_sweep_model_is_exact_to_second_order_along_the_step() {
    // as tests/ddp.rs does on the planar bound, here with 3D contacts
    // (friction pyramid in x and y), the ground clearance and the 18-DoF
    // floating base
    let mut s = solver(DdpOptions {
        regularize_state: false,
        ..DdpOptions::default()
    });
    for _ in 0..3 {
        s.iterate().unwrap();
    }
    s.update_multipliers();
    let j0 = s.cost();
    let reg = common::ddp_model::min_regularization(&mut s, 1e-6);
    let (dv1, dv2) = s.expected_reduction().unwrap();
    assert!(dv1 < 0.0);
    let (slope, curvature) = common::ddp_model::rollout_model(&mut s, j0, dv1, 2e-3);
    eprintln!("reg {reg:e}: dv1 {dv1:e} (rollout {slope:e}), dv2 {dv2:e} (rollout {curvature:e})");
    assert!(
        (slope - dv1).abs() <= 1e-5 * dv1.abs(),
        "slope {dv1:e} vs rollout {slope:e}"
    );
    assert!(
        (curvature - dv2).abs() <= 1e-4 * dv2.abs(),
        "second-order coefficient {dv2:e} vs rollout {curvature:e}"
    );
}

#[test]
fn crocoddyl_phases_have_the_anchor_node_structure() {
    let p = bounding(rbdgen_testkit::generic_robot("mini_cheetah"), 0.15).unwrap();
    let running = p
        .nodes()
        .iter()
        .filter(|n| matches!(n, NodeKind::Running { .. }))
        .count();
    let impacts = p.nodes().len() - running;
    assert_eq!((running, impacts), (60, 2));
    assert!((p.times().last().unwrap() - 0.6).abs() < 1e-12);
    // a robot without the toes gets a clear error
    let e = bounding(rbdgen_testkit::generic_robot("planar_quadruped"), 0.15).unwrap_err();
    assert!(
        matches!(e, ShootingProblemError::UnknownContact { .. }),
        "{e}"
    );
    assert!(e.to_string().contains("toe_fr"), "{e}");
}

#[test]
fn mrneac_and_tensor_take_the_same_iterates_in_3d() {
    let opts = |mode| DdpOptions {
        mode,
        max_iterations: 4,
        ..DdpOptions::default()
    };
    let mut a = solver(opts(SecondOrder::Mrneac));
    let mut b = solver(opts(SecondOrder::Tensor));
    common::ddp_model::assert_same_iterates(&mut a, &mut b, 3, |_, _, _, _, _| {});
}

#[test]
fn the_total_mass_comes_from_the_robot() {
    // the model's masses: 8.252 kg (planar quadruped), 8.852 kg (Mini
    // Cheetah), from gravity on root_z by RNEA
    let planar = total_mass(&mut rbdgen_testkit::generic_robot("planar_quadruped")).unwrap();
    assert!((planar - 8.252).abs() < 1e-12, "{planar}");
    let cheetah = total_mass(&mut rbdgen_testkit::generic_robot("mini_cheetah")).unwrap();
    assert!((cheetah - 8.852).abs() < 1e-12, "{cheetah}");
    // a robot without a vertical root coordinate gets a clear error
    let pendubot = rbdgen_testkit::generic_robot("pendubot_4");
    let mut p = pendubot;
    let e = total_mass(&mut p).unwrap_err();
    assert!(e.to_string().contains("root_z"), "{e}");
}
