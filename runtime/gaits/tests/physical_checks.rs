//! The physical checks (`rbdgen_gaits::checks`) on constructed trajectories
//! of the planar bound: each check has its limit and verdict, a joint over
//! its URDF velocity limit fails that check, a foot's lift-off state is not
//! a swing state, and a printed report has no non-finite number.

use nalgebra::DVector;
use rbdgen_codegen::GenericRobot as Planar;
use rbdgen_ddp::{NodeKind, ShootingProblem};
use rbdgen_gaits::checks::{CheckKind, CheckLimits, Limit, physical_checks};
use rbdgen_gaits::problems::planar_bound::{BoundingSpec, FRICTION, TORQUE_LIMIT, bounding};
use rbdgen_runtime::Robot;

fn problem() -> ShootingProblem<Planar> {
    bounding(
        rbdgen_testkit::generic_robot("planar_quadruped"),
        &BoundingSpec::default(),
    )
    .unwrap()
}

/// `x0` held at every state, zero controls and forces in each node's rows.
type Trajectory = (Vec<DVector<f64>>, Vec<DVector<f64>>, Vec<DVector<f64>>);

fn held(p: &ShootingProblem<Planar>) -> Trajectory {
    let x0 = DVector::from_column_slice(p.x0());
    let nodes = p.nodes();
    let xs = vec![x0; nodes.len() + 1];
    let us = nodes
        .iter()
        .map(|n| match n {
            NodeKind::Running { .. } => DVector::zeros(p.nu()),
            _ => DVector::zeros(0),
        })
        .collect();
    let ls = nodes
        .iter()
        .map(|n| match n {
            NodeKind::Running { phase } => DVector::zeros(p.phase_rows(*phase)),
            NodeKind::Impact { phase } => DVector::zeros(p.impact_rows(*phase)),
        })
        .collect();
    (xs, us, ls)
}

fn limits() -> CheckLimits {
    CheckLimits::new(FRICTION, 1e-3).with_torque(vec![(-TORQUE_LIMIT, TORQUE_LIMIT); 4])
}

#[test]
fn a_joint_over_its_velocity_limit_fails_that_check() {
    let mut p = problem();
    let nv = p.nv();
    let hip = (0..nv)
        .find(|&i| p.phase_robot(0).coordinate_name(i) == "front_hip")
        .unwrap();
    let (mut xs, us, ls) = held(&p);
    xs[5][nv + hip] = 30.0; // the URDF's limit is 40 rad/s
    let c = physical_checks(&mut p, &xs, &us, &ls, &limits());
    assert!(c.pass(), "{c}");
    xs[5][nv + hip] = -80.0;
    let c = physical_checks(&mut p, &xs, &us, &ls, &limits());
    let v = c.get(CheckKind::JointVelocity);
    assert!(!v.pass && !c.pass(), "{c}");
    assert_eq!(v.worst, Some(80.0));
    assert_eq!(v.limit, Limit::AtMost(40.0));
    let at = v.at.as_ref().unwrap();
    assert_eq!((at.node, at.name.as_str()), (5, "front_hip"));
    let failing: Vec<CheckKind> = c.failures().map(|f| f.kind).collect();
    assert_eq!(failing, [CheckKind::JointVelocity], "{c}");
    let shown = c.to_string();
    assert!(
        shown.contains("joint velocities: 80.0000 (front_hip at node 5), limit ≤ 40.0000, FAIL"),
        "{shown}"
    );
}

#[test]
fn torques_positions_and_non_finite_values_fail_their_checks() {
    let mut p = problem();
    let (mut xs, mut us, mut ls) = held(&p);
    us[3][1] = 1.5 * TORQUE_LIMIT;
    xs[7][4] = 3.0; // front_knee, limit [-2.5, 2.5]
    let c = physical_checks(&mut p, &xs, &us, &ls, &limits());
    let failing: Vec<CheckKind> = c.failures().map(|f| f.kind).collect();
    assert_eq!(
        failing,
        [CheckKind::JointPosition, CheckKind::Torque],
        "{c}"
    );
    assert_eq!(c.get(CheckKind::Torque).limit, Limit::Within(-34.0, 34.0));
    // no torque limits given: the check has nothing to compare with
    let c = physical_checks(&mut p, &xs, &us, &ls, &CheckLimits::new(FRICTION, 1e-3));
    assert!(c.get(CheckKind::Torque).pass, "{c}");
    assert_eq!(c.get(CheckKind::Torque).limit, Limit::None);
    let last = ls.len() - 1;
    ls[last] = DVector::from_element(ls[last].len().max(1), f64::NAN);
    let c = physical_checks(&mut p, &xs, &us, &ls, &limits());
    assert!(!c.get(CheckKind::Finite).pass, "{c}");
    let shown = c.to_string().to_lowercase();
    assert!(!shown.contains("nan") && !shown.contains("inf"), "{shown}");
}

/// Height above the ground of contact `name` at `x`.
fn height(p: &mut ShootingProblem<Planar>, x: &DVector<f64>, name: &str) -> f64 {
    let ground = p.ground_height();
    let mut robot = p.phase_robot(0).inner().clone();
    let mut pos = vec![0.0; robot.contact_rows()];
    robot.contact_positions(&x.as_slice()[..robot.nv()], &mut pos);
    let mut row = 0;
    for c in robot.contacts() {
        let axes: Vec<usize> = c.axes.indices().collect();
        if c.name == name {
            let z = axes.iter().position(|&a| a == 2).unwrap();
            return pos[row + z] - ground;
        }
        row += axes.len();
    }
    panic!("no contact {name}")
}

#[test]
fn the_lift_off_state_is_not_a_swing_state() {
    let mut p = problem();
    let nodes = p.nodes().to_vec();
    let names = |p: &ShootingProblem<Planar>, k: usize| -> Vec<String> {
        let c = p.phase_contacts(nodes[k].phase());
        c.iter().map(|c| c.name.clone()).collect()
    };
    // the first state after a foot leaves the ground, and the foot
    let lift_offs: Vec<(usize, String)> = (1..nodes.len())
        .filter_map(|k| {
            let now = names(&p, k);
            let before = names(&p, k - 1);
            before
                .into_iter()
                .find(|c| !now.contains(c))
                .map(|c| (k, c))
        })
        .collect();
    assert!(lift_offs.len() >= 2, "{lift_offs:?}");
    // every state 5 cm up, but at each lift-off state the lifting leg's
    // knee bent until that foot is under the ground: a check counting
    // lift-off states reports a foot under the ground
    let (mut xs, us, ls) = held(&p);
    for x in xs.iter_mut() {
        x[1] += 0.05;
    }
    for (k, foot) in &lift_offs {
        let knee = if foot == "front_foot" { 4 } else { 6 };
        let x = xs[*k].clone();
        let under = (1..200)
            .flat_map(|i| [0.01 * i as f64, -0.01 * i as f64])
            .map(|d| {
                let mut y = x.clone();
                y[knee] += d;
                y
            })
            .find(|y| height(&mut p, y, foot) < -0.005)
            .expect("a knee angle puts the foot under the ground");
        xs[*k] = under;
    }
    let c = physical_checks(&mut p, &xs, &us, &ls, &limits());
    let swing = c.get(CheckKind::SwingHeight);
    assert!(swing.pass && swing.worst.unwrap() > 0.0, "{c}");
    let node = swing.at.as_ref().unwrap().node;
    assert!(lift_offs.iter().all(|(k, _)| *k != node), "{c}");
}
