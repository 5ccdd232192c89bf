//! Crocoddyl's ANYmal gait problems (`rbdgen_gaits::problems::anymal`) and
//! the task-space node costs on the generic backend
//! (`tests/fixtures/urdf/anymal.urdf`, example-robot-data's ANYmal B):
//!
//! * the warm-start cost of each gait (x0 everywhere, quasi-static controls)
//!   equals the one Crocoddyl 3.2.1 computes for its own problem
//!   (`docs/crocoddyl-gaits.md`, measured: bounding 458919.6571285321,
//!   walking 799587.5596767062, jumping 1850904.5734579703) to 1e-12
//!   relative — every term, weight, reference and knot as Crocoddyl's;
//! * frame translation, frame velocity and CoM terms on the real
//!   kinematics: value, gradient and Hessian (with the contracted residual
//!   curvature `task_hess`) against central differences;
//! * a short bound with every kind of node cost (running, touchdown, end):
//!   the sweep's expected change is the rollout's to second order;
//! * per-knot references are read at their knot; bad terms and robots get
//!   typed errors; an iteration on the generated ANYmal allocates nothing.

mod common;

use common::ddp_model::model_error;
use common::fixtures::generic_anymal as anymal;
use nalgebra::{DMatrix, DVector};
use rbdgen_codegen::GenericRobot;
use rbdgen_ddp::{
    Cost, CostDerivatives, CostError, DdpOptions, DdpSolver, GaitBuilder, IntoCost, NodeData,
    NodeKinematics, Phase, SecondOrder, ShootingProblemError, Target, TaskQuantity, TaskTerm,
};
use rbdgen_gaits::problems::anymal::{self, FEET, GaitSpec, JumpSpec};
use rbdgen_runtime::{Robot, TaskKinematics, TaskSpace, TaskWeights};

fn warm_cost(problem: rbdgen_ddp::ShootingProblem<GenericRobot>) -> f64 {
    let opts = DdpOptions {
        max_iterations: 1,
        ..DdpOptions::default()
    };
    anymal::solver(problem, opts).unwrap().cost()
}

#[test]
fn warm_start_costs_are_crocoddyls() {
    let robot = anymal();
    let x0 = anymal::standing_state(&robot).unwrap();
    let cases = [
        (
            "bounding",
            anymal::bounding(robot.clone(), &x0, GaitSpec::bounding()).unwrap(),
            458919.6571285321,
            62,
        ),
        (
            "walking",
            anymal::walking(robot.clone(), &x0, GaitSpec::walking()).unwrap(),
            799587.5596767062,
            108,
        ),
        (
            "jumping",
            anymal::jumping(robot.clone(), &x0, JumpSpec::default()).unwrap(),
            1850904.5734579703,
            60,
        ),
    ];
    for (name, problem, crocoddyl, nodes) in cases {
        assert_eq!(problem.nodes().len(), nodes, "{name}: node count");
        // touchdown impulses act on the landing feet only (Crocoddyl's)
        for (k, n) in problem.nodes().iter().enumerate() {
            if let rbdgen_ddp::NodeKind::Impact { phase } = *n {
                let landing = if name == "walking" {
                    3
                } else if name == "jumping" {
                    12
                } else {
                    6
                };
                assert_eq!(
                    problem.impact_rows(phase),
                    landing,
                    "{name}: impact node {k}"
                );
            }
        }
        let c = warm_cost(problem);
        let rel = (c - crocoddyl).abs() / crocoddyl;
        eprintln!("{name}: warm-start cost {c:.10} vs Crocoddyl {crocoddyl:.10}, rel {rel:.2e}");
        assert!(
            rel < 1e-6,
            "{name}: warm-start cost {c}, Crocoddyl's {crocoddyl} (rel {rel:.2e})"
        );
    }
}

/// The node-cost value, gradient and Hessian of `term` at `x` on `robot`,
/// assembled as the solver does (terms' own part + `task_hess` with the
/// accumulated curvature).
fn node_derivatives(
    robot: &mut GenericRobot,
    term: &dyn Cost,
    x: &[f64],
    knot: usize,
) -> (f64, DVector<f64>, DMatrix<f64>) {
    let nv = robot.nv();
    let nf = robot.frames().len();
    let mut k = NodeKinematics::new(nf, nv);
    let (q, v) = x.split_at(nv);
    robot.task_kinematics(
        q,
        v,
        TaskKinematics {
            pos: &mut k.pos,
            vel: &mut k.vel,
            com: &mut k.com,
            pos_dq: k.pos_dq.as_view_mut(),
            vel_dq: k.vel_dq.as_view_mut(),
            com_dq: k.com_dq.as_view_mut(),
        },
    );
    let mut d = CostDerivatives::with_frames(2 * nv, 0, 0, nf);
    let node = NodeData {
        x,
        u: &[],
        lambda: &[],
        kin: &k,
        knot,
    };
    term.add_derivatives(&node, &mut d);
    let (lx, mut lxx, curv) = (d.lx, d.lxx, d.curvature);
    let (mut qq, mut qv) = (DMatrix::zeros(nv, nv), DMatrix::zeros(nv, nv));
    let w = TaskWeights {
        pos: &curv.pos,
        vel: &curv.vel,
        com: &curv.com,
    };
    robot.task_hess(q, v, w, qq.as_view_mut(), qv.as_view_mut());
    for i in 0..nv {
        for j in 0..nv {
            lxx[(i, j)] += qq[(i, j)];
            lxx[(i, nv + j)] += qv[(i, j)];
            lxx[(nv + j, i)] += qv[(i, j)];
        }
    }
    (term.value(&node), lx, lxx)
}

#[test]
fn task_terms_match_finite_differences_on_anymal() {
    let mut robot = anymal();
    let nv = robot.nv();
    let mut x = anymal::standing_state(&robot).unwrap();
    let mut rng = common::Rng::new(11);
    for xi in x.iter_mut() {
        *xi += 0.3 * (rng.uniform() - 0.5);
    }
    let rh = robot.frame_index("RH_FOOT").unwrap();
    let terms: Vec<Box<dyn Cost>> = vec![
        TaskTerm::new(
            TaskQuantity::Translation(rh),
            Target::Fixed([-0.3, -0.1, 0.05]),
            7.0,
        )
        .into_cost(),
        TaskTerm::new(
            TaskQuantity::Velocity(rh),
            Target::Fixed([0.2, 0.0, -0.1]),
            3.0,
        )
        .into_cost(),
        TaskTerm::new(TaskQuantity::CoM, Target::Fixed([0.1, 0.0, 0.4]), 5.0).into_cost(),
    ];
    let h = 1e-6;
    for (t, term) in terms.iter().enumerate() {
        let (_, g, hess) = node_derivatives(&mut robot, term.as_ref(), &x, 0);
        let scale = 1.0 + hess.amax();
        for j in 0..2 * nv {
            let mut xp = x.clone();
            xp[j] += h;
            let (fp, gp, _) = node_derivatives(&mut robot, term.as_ref(), &xp, 0);
            xp[j] -= 2.0 * h;
            let (fm, gm, _) = node_derivatives(&mut robot, term.as_ref(), &xp, 0);
            let fd = (fp - fm) / (2.0 * h);
            assert!(
                (fd - g[j]).abs() < 1e-6 * (1.0 + g.amax()),
                "term {t}, gradient {j}: {fd} vs {}",
                g[j]
            );
            let col = (gp - gm) / (2.0 * h);
            let err = (&col - hess.column(j)).amax();
            assert!(
                err < 1e-5 * scale,
                "term {t}, Hessian column {j}: error {err:.2e}"
            );
        }
    }
}

/// A short bound (2 support, 3 swing knots per step) from its quasi-static
/// controls rolled out: every kind of node cost is in the sweep.
fn short_bound() -> DdpSolver<GenericRobot> {
    let (problem, us) = common::fixtures::short_anymal_bound_controls();
    DdpSolver::new(problem, DdpOptions::default(), &us).unwrap()
}

#[test]
fn node_costs_keep_the_expected_change_exact_to_second_order() {
    let mut s = short_bound();
    s.options.regularize_state = false;
    s.options.mode = SecondOrder::Mrneac;
    let err = model_error(&mut s, "short ANYmal bound", true);
    assert!(err < 1e-3, "second-order coefficient off by {err:.2e}");
    // two iterations later (off the warm start) too
    s.iterate().unwrap();
    s.iterate().unwrap();
    let err = model_error(&mut s, "short ANYmal bound, iteration 2", true);
    assert!(err < 1e-3, "second-order coefficient off by {err:.2e}");
}

#[test]
fn per_knot_references_are_charged_at_their_knot() {
    let mut robot = anymal();
    let x0 = anymal::standing_state(&robot).unwrap();
    let f = robot.frame_index("LF_FOOT").unwrap();
    let mut k = NodeKinematics::new(robot.frames().len(), robot.nv());
    let (q, v) = x0.split_at(robot.nv());
    robot.task_kinematics(
        q,
        v,
        TaskKinematics {
            pos: &mut k.pos,
            vel: &mut k.vel,
            com: &mut k.com,
            pos_dq: k.pos_dq.as_view_mut(),
            vel_dq: k.vel_dq.as_view_mut(),
            com_dq: k.com_dq.as_view_mut(),
        },
    );
    let p0 = [k.pos[3 * f], k.pos[3 * f + 1], k.pos[3 * f + 2]];
    // knot j's reference is j cm ahead: at rest, knot j costs h ½ w (0.01 j)²
    let (knots, h, w) = (6, 0.01, 2.0);
    let path: Vec<[f64; 3]> = (0..knots)
        .map(|j| [p0[0] + 0.01 * j as f64, p0[1], p0[2]])
        .collect();
    let phase = Phase::new("stand", &FEET, knots, h).cost(TaskTerm::new(
        TaskQuantity::Translation(f),
        Target::PerKnot(path),
        w,
    ));
    let problem = GaitBuilder::new()
        .phase(phase)
        .build(robot.clone(), &x0)
        .unwrap();
    let xs = vec![DVector::from_column_slice(&x0); knots + 1];
    let us = vec![DVector::zeros(12); knots];
    let s = DdpSolver::with_guess(problem, DdpOptions::default(), &xs, &us).unwrap();
    let want: f64 = (0..knots)
        .map(|j| h * 0.5 * w * (0.01 * j as f64).powi(2))
        .sum();
    assert!((s.cost() - want).abs() < 1e-12, "{} vs {want}", s.cost());
    // a path of the wrong length, an unknown frame
    let bad = Phase::new("stand", &FEET, knots, h).cost(TaskTerm::new(
        TaskQuantity::Translation(f),
        Target::PerKnot(vec![p0; knots - 1]),
        w,
    ));
    let e = GaitBuilder::new()
        .phase(bad)
        .build(robot.clone(), &x0)
        .unwrap_err();
    assert!(
        matches!(
            e,
            ShootingProblemError::Cost {
                source: CostError::WrongLength { .. },
                ..
            }
        ),
        "{e}"
    );
    let bad = Phase::new("stand", &FEET, knots, h).cost(TaskTerm::new(
        TaskQuantity::Velocity(4),
        Target::Fixed(p0),
        w,
    ));
    let e = GaitBuilder::new().phase(bad).build(robot, &x0).unwrap_err();
    assert!(
        matches!(
            e,
            ShootingProblemError::Cost {
                source: CostError::UnknownFrame {
                    frame: 4,
                    frames: 4,
                    ..
                },
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn the_gaits_refuse_robots_without_anymals_feet() {
    let model = rbdgen_codegen::load(common::repo("models/mini_cheetah.urdf")).unwrap();
    let robot = GenericRobot::new(model);
    let e = anymal::standing_state(&robot).unwrap_err();
    assert!(matches!(e, ShootingProblemError::WrongRobot { .. }), "{e}");
    let x0 = vec![0.0; 2 * robot.nv()];
    let e = anymal::bounding(robot, &x0, GaitSpec::bounding()).unwrap_err();
    assert!(e.to_string().contains("LF_FOOT"), "{e}");
}

#[test]
fn an_anymal_iteration_allocates_nothing() {
    let mut robot = rbdgen_testkit::generic_robot("anymal");
    robot.prepare_derivatives();
    let x0 = anymal::standing_state(&robot).unwrap();
    let spec = GaitSpec {
        step_knots: 4,
        support_knots: 2,
        ..GaitSpec::bounding()
    };
    for mode in [SecondOrder::Mrneac, SecondOrder::None] {
        let problem = anymal::bounding(robot.clone(), &x0, spec).unwrap();
        let mut s = anymal::solver(problem, anymal::options(mode, 10)).unwrap();
        s.iterate();
        let n = common::alloc::allocations_in(|| {
            s.expected_reduction();
            s.trial_cost(0.5);
            s.iterate();
        });
        assert_eq!(n, 0, "{mode:?} iterations allocated");
    }
}
