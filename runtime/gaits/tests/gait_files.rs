//! Gait files build the same problems as the Rust constructors: the
//! shipped `examples/gaits/planar_bound.toml` and `cheetah_bound.toml`
//! against `planar_bound::solver` and `mini_cheetah::solver` — the
//! same nodes and phases, the same warm start, initial cost, cost
//! derivatives (the first backward sweep's expected change and gains) and
//! the same iterates (to 1e-9); `cheetah_crocoddyl.toml` and the ANYmal
//! files (`anymal_bounding`, `_walking`, `_jumping`: Crocoddyl's terms)
//! against `crocoddyl_phases::solver` and `problems::anymal` the same up to
//! the first sweep, and the same solver options — and gaits for a robot
//! no one wrote Rust for (solo12) optimize to a physical bound and a
//! physical trot (full second order).

use nalgebra::DVector;
use rbdgen_ddp::{DdpOptions, DdpSolver};
use rbdgen_gaits::checks::{CheckKind, CheckLimits, physical_checks};
use rbdgen_gaits::gait_file;
use rbdgen_gaits::problems::{mini_cheetah, planar_bound};
use rbdgen_runtime::ResidualDerivatives;
use std::path::Path;

fn from_file<R: ResidualDerivatives + Clone>(robot: R, name: &str, file: &str) -> DdpSolver<R> {
    let g = gait_file::load(Path::new(file)).unwrap_or_else(|e| panic!("{e}"));
    g.expect_robot(name).unwrap();
    g.build(robot, &defaults(name))
        .unwrap_or_else(|e| panic!("{e}"))
        .solver()
        .unwrap()
}

fn close(a: &[DVector<f64>], b: &[DVector<f64>], tol: f64, what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: lengths");
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        let scale = 1.0 + x.amax().max(y.amax());
        assert!((x - y).amax() <= tol * scale, "{what}[{k}]: {} vs {}", x, y);
    }
}

/// Same structure, warm start, cost, first sweep and `iterations` iterates.
fn same_solver<R: ResidualDerivatives + Clone>(
    a: &mut DdpSolver<R>,
    b: &mut DdpSolver<R>,
    iterations: usize,
) {
    assert_eq!(a.problem().nodes(), b.problem().nodes());
    assert_eq!(a.problem().phase_count(), b.problem().phase_count());
    for i in 0..a.problem().phase_count() {
        assert_eq!(a.problem().phase_name(i), b.problem().phase_name(i));
        assert_eq!(a.problem().phase_h(i), b.problem().phase_h(i));
        assert_eq!(a.problem().phase_contacts(i), b.problem().phase_contacts(i));
    }
    assert_eq!(a.problem().x0(), b.problem().x0());
    assert_eq!(a.problem().ground_height(), b.problem().ground_height());
    // the warm start and the cost at it, to the bit
    assert_eq!(a.controls(), b.controls());
    assert_eq!(a.states(), b.states());
    assert_eq!(a.cost(), b.cost());
    // cost and dynamics derivatives at the warm start: the backward sweep's
    // expected change and feedforward gains
    a.linearize().unwrap();
    b.linearize().unwrap();
    let reg0 = a.regularization();
    let mut swept = false;
    for reg in [1e-3, 1e-1, 1e1, 1e3, 1e5] {
        a.set_regularization(reg);
        b.set_regularization(reg);
        let (ea, eb) = (a.expected_reduction(), b.expected_reduction());
        assert_eq!(ea.is_some(), eb.is_some(), "reg {reg}");
        let (Some(ea), Some(eb)) = (ea, eb) else {
            continue;
        };
        assert!(
            (ea.0 - eb.0).abs() <= 1e-9 * ea.0.abs().max(1.0),
            "{ea:?} vs {eb:?}"
        );
        assert!(
            (ea.1 - eb.1).abs() <= 1e-9 * ea.1.abs().max(1.0),
            "{ea:?} vs {eb:?}"
        );
        for k in 0..a.problem().nodes().len() {
            if let (Some((ka, _)), Some((kb, _))) = (a.gains(k), b.gains(k)) {
                close(
                    std::slice::from_ref(ka),
                    std::slice::from_ref(kb),
                    1e-9,
                    "gains",
                );
            }
        }
        swept = true;
        break;
    }
    assert!(swept, "no regularization gave a positive-definite sweep");
    a.set_regularization(reg0);
    b.set_regularization(reg0);
    for it in 0..iterations {
        let (ca, cb) = (a.iterate(), b.iterate());
        match (ca, cb) {
            (Some(x), Some(y)) => assert!(
                (x - y).abs() <= 1e-9 * x.abs().max(1.0),
                "iteration {it}: {x} vs {y}"
            ),
            (x, y) => assert_eq!(x.is_some(), y.is_some(), "iteration {it}"),
        }
        close(a.states(), b.states(), 1e-9, "states");
        close(a.controls(), b.controls(), 1e-9, "controls");
    }
}

#[test]
fn planar_bound_file_is_the_constructor() {
    rbdgen_testkit::at_repo_root();
    let opts = DdpOptions {
        max_iterations: 200,
        ..DdpOptions::default()
    };
    let mut rust = planar_bound::solver(
        rbdgen_testkit::generic_robot("planar_quadruped"),
        &Default::default(),
        opts,
    )
    .unwrap();
    let mut file = from_file(
        rbdgen_testkit::generic_robot("planar_quadruped"),
        "planar_quadruped",
        "examples/gaits/planar_bound.toml",
    );
    assert_eq!(file.problem().nodes().len(), 319);
    same_solver(&mut rust, &mut file, 3);
}

#[test]
fn cheetah_bound_file_is_the_constructor() {
    rbdgen_testkit::at_repo_root();
    let opts = DdpOptions {
        max_iterations: 200,
        ..DdpOptions::default()
    };
    let mut rust = mini_cheetah::solver(
        rbdgen_testkit::generic_robot("mini_cheetah"),
        &Default::default(),
        opts,
    )
    .unwrap();
    let mut file = from_file(
        rbdgen_testkit::generic_robot("mini_cheetah"),
        "mini_cheetah",
        "examples/gaits/cheetah_bound.toml",
    );
    assert_eq!(file.problem().nodes().len(), 319);
    same_solver(&mut rust, &mut file, 1);
}

#[test]
fn solo12_bound_from_a_file_is_physical() {
    rbdgen_testkit::at_repo_root();
    let mut s = from_file(
        rbdgen_testkit::generic_robot("solo12"),
        "solo12",
        "examples/gaits/solo12_bound.toml",
    );
    let initial = s.cost();
    let report = s.solve();
    assert!(report.cost < initial, "{} -> {}", initial, report.cost);
    let (xs, us, ls) = (
        s.states().to_vec(),
        s.controls().to_vec(),
        s.forces().to_vec(),
    );
    let limits = CheckLimits::new(0.7, 1e-3).with_torque(vec![(-2.7, 2.7); 12]);
    let c = physical_checks(s.problem_mut(), &xs, &us, &ls, &limits);
    // feet above the ground (1 mm tolerance), forces pushing and inside the
    // mu = 0.7 pyramid, the URDF's joint limits, everything finite,
    // landings on the ground
    let relaxed = [CheckKind::Torque]; // relaxed barriers: checked to 1 % below
    assert!(c.failures().all(|f| relaxed.contains(&f.kind)), "{c}");
    assert!(c.get(CheckKind::SwingHeight).worst.is_some(), "{c}");
    assert!(c.get(CheckKind::NormalForce).worst.unwrap() > 0.0, "{c}");
    assert!(
        report.switching < 5e-3,
        "switching violation {}",
        report.switching
    );
    // the 2.7 N m motors' limits hold (relaxed barriers: to 1 %)
    let worst = s
        .running_controls()
        .iter()
        .map(|u| u.amax())
        .fold(0.0, f64::max);
    assert!(worst <= 2.7 * 1.01, "a torque of {worst} N m");
    assert!(
        report.violation < 1e-2,
        "inequality violation {}",
        report.violation
    );
}

#[test]
fn solo12_trot_from_a_file_is_physical() {
    rbdgen_testkit::at_repo_root();
    use rbdgen_ddp::Termination;
    let g = gait_file::load(Path::new("examples/gaits/solo12_trot.toml")).unwrap();
    g.expect_robot("solo12").unwrap();
    let built = g
        .build(rbdgen_testkit::generic_robot("solo12"), &defaults("solo12"))
        .unwrap();
    // full second order (the paper's mRNEAc contraction)
    assert_eq!(built.options.mode, rbdgen_ddp::SecondOrder::Mrneac);
    let mut s = built.solver().unwrap();
    // diagonal pairs alternate stance, no flight, all four feet at the end
    let p = s.problem();
    let pairs: Vec<Vec<String>> = (0..p.phase_count())
        .map(|i| p.phase_contacts(i).iter().map(|c| c.name.clone()).collect())
        .collect();
    let (a, b) = (["FL_FOOT", "HR_FOOT"], ["FR_FOOT", "HL_FOOT"]);
    for (i, c) in pairs.iter().take(4).enumerate() {
        assert_eq!(c, &if i % 2 == 0 { a } else { b }, "phase {i}");
    }
    assert_eq!(pairs[4].len(), 4);
    let initial = s.cost();
    let report = s.solve();
    // (it ends at the iteration limit of its last AL inner solve, not at
    // `cost_tol`: see the file's header)
    assert_ne!(
        report.termination,
        Termination::RegularizationLimit,
        "{report:?}"
    );
    assert!(report.cost < initial, "{} -> {}", initial, report.cost);
    let (xs, us, ls) = (
        s.states().to_vec(),
        s.controls().to_vec(),
        s.forces().to_vec(),
    );
    let limits = CheckLimits::new(0.7, 1e-3).with_torque(vec![(-2.7, 2.7); 12]);
    let c = physical_checks(s.problem_mut(), &xs, &us, &ls, &limits);
    let relaxed = [CheckKind::Torque]; // relaxed barriers: checked to 1 % below
    assert!(c.failures().all(|f| relaxed.contains(&f.kind)), "{c}");
    assert!(c.get(CheckKind::SwingHeight).worst.is_some(), "{c}");
    assert!(c.get(CheckKind::NormalForce).worst.unwrap() > 0.0, "{c}");
    assert!(report.switching < 5e-3, "switching {}", report.switching);
    let worst = s
        .running_controls()
        .iter()
        .map(|u| u.amax())
        .fold(0.0, f64::max);
    assert!(worst <= 2.7 * 1.01, "a torque of {worst} N m");
    assert!(report.violation < 1e-2, "violation {}", report.violation);
    // forward: most of 0.3 m/s over the 0.7 s
    let dx = xs.last().unwrap()[0] - xs[0][0];
    assert!(dx > 0.15, "the base moved {dx} m forward");
}

/// An ANYmal stance from its standing state file, on Crocoddyl's SE(3)
/// integrator, multiple shooting and quasi-static warm start, with an end
/// task on a foot: the task adds exactly `½ w ‖p(q0) − target‖²` to the
/// initial cost (the warm start holds `x0` at every node).
#[test]
fn state_files_tasks_and_quasi_static_starts_build_what_they_say() {
    rbdgen_testkit::at_repo_root();
    use rbdgen_runtime::Robot;
    let text = |task: &str| {
        format!(
            r#"format = 1
robot = "anymal"
[initial]
state = "../../runtime/gaits/data/anymal.standing.json"
[costs.control]
weight = 0.1
[[phases]]
name = "stand"
contacts = ["LF_FOOT", "RF_FOOT", "LH_FOOT", "RH_FOOT"]
knots = 5
h = 0.01
integrator = "symplectic_se3"
{task}
[warm_start]
kind = "quasi_static"
[solver]
shooting = "multiple"
"#
        )
    };
    let task = "[[phases.tasks]]\nquantity = \"position\"\nframe = \"LF_FOOT\"\ntarget = [0.5, 0.3, 0.1]\nweight = 1000.0\nnode = \"end\"";
    let at = Path::new("examples/gaits/inline.toml");
    let build = |t: &str| {
        gait_file::parse(&text(t), at)
            .unwrap_or_else(|e| panic!("{e}"))
            .build(rbdgen_testkit::generic_robot("anymal"), &defaults("anymal"))
            .unwrap_or_else(|e| panic!("{e}"))
            .solver()
            .unwrap()
    };
    let (plain, tasked) = (build(""), build(task));
    // the gait file's `initial.state` and `problems::anymal` read one copy
    let x0 =
        rbdgen_gaits::problems::anymal::standing_state(&rbdgen_testkit::generic_robot("anymal"))
            .unwrap();
    assert_eq!(plain.problem().x0(), x0.as_slice());
    assert_eq!(plain.problem().nodes().len(), 5);
    let mut robot = rbdgen_testkit::generic_robot("anymal");
    let mut p = vec![0.0; robot.contact_rows()];
    robot.contact_positions(&x0[..robot.nv()], &mut p);
    let r = [p[0] - 0.5, p[1] - 0.3, p[2] - 0.1];
    let expected = 0.5 * 1000.0 * (r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
    let added = tasked.cost() - plain.cost();
    assert!(
        (added - expected).abs() <= 1e-9 * expected,
        "{added} vs {expected}"
    );
}

/// [`from_file`], checking the file's solver options are `expected`
/// (`Debug` compared: `DdpOptions` has no `PartialEq`).
fn from_file_with<R: ResidualDerivatives + Clone>(
    robot: R,
    name: &str,
    file: &str,
    expected: &DdpOptions,
) -> DdpSolver<R> {
    let g = gait_file::load(Path::new(file)).unwrap_or_else(|e| panic!("{e}"));
    g.expect_robot(name).unwrap();
    let built = g
        .build(robot, &defaults(name))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(
        format!("{:?}", built.options),
        format!("{expected:?}"),
        "{file}"
    );
    built.solver().unwrap()
}

/// Crocoddyl's ANYmal problems from `examples/gaits/anymal_*.toml` against
/// `problems::anymal`: nodes, phases, x0, warm start, cost (bit for bit),
/// the first backward sweep (1e-9) and the solver options.
fn anymal_file_is_the_constructor(
    path: &str,
    build: fn(
        rbdgen_codegen::GenericRobot,
        &[f64],
    ) -> Result<
        rbdgen_ddp::ShootingProblem<rbdgen_codegen::GenericRobot>,
        rbdgen_ddp::ShootingProblemError,
    >,
    nodes: usize,
) {
    use rbdgen_ddp::SecondOrder;
    use rbdgen_gaits::problems::anymal;
    let opts = anymal::options(SecondOrder::Mrneac, 200);
    let x0 = anymal::standing_state(&rbdgen_testkit::generic_robot("anymal")).unwrap();
    let problem = build(rbdgen_testkit::generic_robot("anymal"), &x0).unwrap();
    let mut rust = anymal::solver(problem, opts.clone()).unwrap();
    let mut file = from_file_with(
        rbdgen_testkit::generic_robot("anymal"),
        "anymal",
        path,
        &opts,
    );
    assert_eq!(file.problem().nodes().len(), nodes);
    same_solver(&mut rust, &mut file, 0);
    // the same at a guess far from the warm start: joints beyond their
    // position and velocity limits (state bounds active), the base moved
    // and turned (free-flyer terms), large torques (forces outside the
    // friction cones)
    let (xs, us) = (rust.states().to_vec(), rust.running_controls().to_vec());
    let nv = x0.len() / 2;
    let xs: Vec<DVector<f64>> = xs
        .iter()
        .enumerate()
        .map(|(k, x)| {
            DVector::from_fn(x.len(), |i, _| {
                let s = ((3 * k + 7 * i) as f64).sin();
                x[i] + match i {
                    i if i < 3 => 0.05 * s,
                    i if i < 6 => 0.2 * s,
                    i if i < nv => 10.0 * s,
                    i if i < nv + 6 => 0.5 * s,
                    _ => 20.0 * s,
                }
            })
        })
        .collect();
    let us: Vec<DVector<f64>> = us
        .iter()
        .enumerate()
        .map(|(k, u)| {
            DVector::from_fn(u.len(), |j, _| u[j] + 60.0 * ((5 * k + 3 * j) as f64).cos())
        })
        .collect();
    let built = gait_file::load(Path::new(path))
        .unwrap()
        .build(rbdgen_testkit::generic_robot("anymal"), &defaults("anymal"))
        .unwrap();
    let problem = build(rbdgen_testkit::generic_robot("anymal"), &x0).unwrap();
    let mut rust = DdpSolver::with_guess(problem, opts.clone(), &xs, &us).unwrap();
    let mut file = DdpSolver::with_guess(built.problem, opts, &xs, &us).unwrap();
    same_solver(&mut rust, &mut file, 0);
}

#[test]
fn anymal_bounding_file_is_the_constructor() {
    rbdgen_testkit::at_repo_root();
    use rbdgen_gaits::problems::anymal;
    anymal_file_is_the_constructor(
        "examples/gaits/anymal_bounding.toml",
        |r, x0| anymal::bounding(r, x0, anymal::GaitSpec::bounding()),
        62,
    );
}

#[test]
fn anymal_walking_file_is_the_constructor() {
    rbdgen_testkit::at_repo_root();
    use rbdgen_gaits::problems::anymal;
    anymal_file_is_the_constructor(
        "examples/gaits/anymal_walking.toml",
        |r, x0| anymal::walking(r, x0, anymal::GaitSpec::walking()),
        108,
    );
}

#[test]
fn anymal_jumping_file_is_the_constructor() {
    rbdgen_testkit::at_repo_root();
    use rbdgen_gaits::problems::anymal;
    anymal_file_is_the_constructor(
        "examples/gaits/anymal_jumping.toml",
        |r, x0| anymal::jumping(r, x0, anymal::JumpSpec::default()),
        60,
    );
}

#[test]
fn cheetah_crocoddyl_file_is_the_constructor() {
    rbdgen_testkit::at_repo_root();
    use rbdgen_gaits::problems::crocoddyl_phases;
    let opts = DdpOptions {
        max_iterations: 200,
        ..DdpOptions::default()
    };
    let mut rust =
        crocoddyl_phases::solver(rbdgen_testkit::generic_robot("mini_cheetah"), opts.clone())
            .unwrap();
    let mut file = from_file_with(
        rbdgen_testkit::generic_robot("mini_cheetah"),
        "mini_cheetah",
        "examples/gaits/cheetah_crocoddyl.toml",
        &opts,
    );
    assert_eq!(file.problem().nodes().len(), 62);
    same_solver(&mut rust, &mut file, 1);
}

/// A phase's `advance` moves `root_x`'s reference from that phase on: with
/// only a terminal cost on `root_x`, the end state pays exactly `½ w (x −
/// a)²` instead of `½ w x²` (the shipped `cheetah_crocoddyl.toml` weighs
/// `root_x` 0, so its equivalence test cannot see it).
#[test]
fn a_phase_advance_moves_the_root_x_reference() {
    rbdgen_testkit::at_repo_root();
    let text = |advance: &str| {
        format!(
            r#"format = 1
robot = "planar_quadruped"
[initial]
q = [0.0, -0.1485, -0.1257, 1.0996, -2.1991, 0.7854, -2.042]
v = {{ root_x = 0.5 }}
[costs.terminal]
q = {{ root_x = 2.0 }}
v = 0.0
[[phases]]
contacts = ["back_foot"]
knots = 3
h = 0.001
terminal_scale = 1.0
{advance}
"#
        )
    };
    let build = |a: &str| {
        gait_file::parse(&text(a), Path::new("inline.toml"))
            .unwrap_or_else(|e| panic!("{e}"))
            .build(
                rbdgen_testkit::generic_robot("planar_quadruped"),
                &defaults("planar_quadruped"),
            )
            .unwrap_or_else(|e| panic!("{e}"))
            .solver()
            .unwrap()
    };
    let (plain, moved) = (build(""), build("advance = 0.25"));
    let x = plain.states().last().unwrap()[0];
    assert!(x > 0.0, "root_x at the end: {x}");
    assert_eq!(plain.cost(), 0.5 * 2.0 * x * x);
    let expected = 0.5 * 2.0 * (x - 0.25) * (x - 0.25);
    assert!(
        (moved.cost() - expected).abs() <= 1e-12 * expected.max(1e-12),
        "{} vs {expected}",
        moved.cost()
    );
}

/// What `rbdgen ddp --robot NAME --gait` passes: the URDF's effort limits.
fn defaults(robot: &str) -> rbdgen_gaits::gait_file::Defaults {
    rbdgen_gaits::gait_file::Defaults {
        effort_limits: rbdgen_testkit::effort_limits(&rbdgen_testkit::model(robot)),
    }
}
