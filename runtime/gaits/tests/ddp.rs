//! Hybrid DDP: the impact node's Q-function against finite differences, the
//! whole backward sweep's quadratic model against the true cost along the
//! step, mRNEAc == Tensor iterates (generated == generic iterates: the root
//! package's `tests/generated_solve.rs`), bad
//! problem definitions, robustness to bad guesses, allocation-free
//! iterations, and the stop on the sweep's predicted change.

mod common;

use common::Rng;
use nalgebra::{DMatrix, DVector};
use rbdgen_codegen::GenericRobot;
use rbdgen_ddp::{
    CostError, DdpOptions, DdpSolver, GaitBuilder, ImpactStep, Phase, Quadratic, SecondOrder,
    Selector, ShootingProblemError,
};
use rbdgen_gaits::problems::noisy_guess;
use rbdgen_gaits::problems::planar_bound::{BoundingSpec, bounding, options, pd_guess};
use rbdgen_runtime::{Contact, Robot};

/// A short bound: every phase kind, both impacts, both switching
/// constraints, 48 nodes.
fn small() -> BoundingSpec {
    BoundingSpec {
        stance_knots: 10,
        flight_knots: 8,
        h: 2e-3,
        ..BoundingSpec::default()
    }
}

fn solver<R: rbdgen_runtime::ResidualDerivatives + Clone>(
    robot: R,
    opts: DdpOptions,
) -> DdpSolver<R> {
    let mut p = bounding(robot, &small()).unwrap();
    let us = pd_guess(&mut p, 30.0, 1.0);
    DdpSolver::new(p, opts, &us).unwrap()
}

#[test]
fn impact_node_q_function_matches_finite_differences() {
    // Q(x) = V'(P(x)) with a quadratic V': Q_xx = P_xᵀ V'_xx P_x + Σ V'_x,i ∂²P_i
    let mut robot = rbdgen_runtime::ContactSubset::new(
        rbdgen_testkit::generic_robot("planar_quadruped"),
        &[rbdgen_testkit::generic_robot("planar_quadruped").contacts()[1].clone()],
    )
    .unwrap();
    let n = robot.nv();
    let r = robot.contact_rows();
    let mut rng = Rng(11);
    let mut x = rng.vec(2 * n, -0.5, 0.5);
    x[1] = -0.15;
    let vx = DVector::from_vec(rng.vec(2 * n, -3.0, 3.0));
    let a = DMatrix::from_fn(2 * n, 2 * n, |_, _| rng.range(-1.0, 1.0));
    let vxx = &a * a.transpose();
    let mut step = ImpactStep::new(n, r);
    step.step(&mut robot, &x).unwrap();
    let y0 = step.x_next.clone();
    let zeros = vec![0.0; r];
    step.second_order(&mut robot, vx.as_slice(), &zeros)
        .unwrap();
    let qxx = step.fx.transpose() * &vxx * &step.fx + &step.xx;
    let paper = step.xx.clone();
    step.second_order_tensor(&mut robot, vx.as_slice(), &zeros)
        .unwrap();
    let tensor_err = (&step.xx - &paper).amax() / paper.amax();
    assert!(
        tensor_err < 1e-9,
        "impact second order: paper vs tensor {tensor_err:e}"
    );
    // gradient of the true Q: P_xᵀ (V'_x + V'_xx (P(x) - y0))
    let mut grad = |x: &[f64]| -> DVector<f64> {
        let mut s = ImpactStep::new(n, r);
        s.step(&mut robot, x).unwrap();
        s.fx.transpose() * (&vx + &vxx * (&s.x_next - &y0))
    };
    let eps = 1e-6;
    let mut fd = DMatrix::zeros(2 * n, 2 * n);
    for j in 0..2 * n {
        let (mut xp, mut xm) = (x.clone(), x.clone());
        xp[j] += eps;
        xm[j] -= eps;
        let col = (grad(&xp) - grad(&xm)) / (2.0 * eps);
        fd.set_column(j, &col);
    }
    let err = (&fd - &qxx).amax() / qxx.amax();
    assert!(err < 1e-6, "impact Q_xx vs FD: {err:e}");
    // the second-order term matters here
    let gn = step.fx.transpose() * &vxx * &step.fx;
    assert!((&fd - &gn).amax() / qxx.amax() > 1e-3);
}

#[test]
fn backward_sweep_model_is_exact_to_second_order_along_the_step() {
    // The predicted change α dv1 + α² dv2 of the closed-loop step matches
    // the rollout's cost change to O(α³) for full second-order DDP, for any
    // regularization of Q_uu (the sweep evaluates the regularized policy);
    // iLQR's first coefficient is exact but its second is not. This
    // exercises every node kind, costs, barriers, terminal and AL terms.
    let opts = |mode| DdpOptions {
        mode,
        regularize_state: false,
        ..DdpOptions::default()
    };
    let mut ilqr_error = 0.0;
    let mut mrneac_error: f64 = 0.0;
    for mode in [SecondOrder::Mrneac, SecondOrder::None] {
        let mut s = solver(
            rbdgen_testkit::generic_robot("planar_quadruped"),
            opts(mode),
        );
        // a few iterations toward the optimum, non-zero AL multipliers
        for _ in 0..4 {
            s.iterate().unwrap();
        }
        s.update_multipliers();
        let err = common::ddp_model::second_order_model_error(&mut s, &format!("{mode:?}"));
        match mode {
            SecondOrder::None => ilqr_error = err,
            _ => mrneac_error = mrneac_error.max(err),
        }
    }
    assert!(
        mrneac_error < 1e-3,
        "mRNEAc model's second-order coefficient is off by {mrneac_error:e}"
    );
    // ...and iLQR's is not exact (the dropped terms matter on this problem)
    assert!(
        ilqr_error > 100.0 * mrneac_error,
        "iLQR {ilqr_error:e} vs mRNEAc {mrneac_error:e}"
    );
}

#[test]
fn mrneac_and_tensor_produce_the_same_iterates() {
    let mut a = solver(
        rbdgen_testkit::generic_robot("planar_quadruped"),
        options(SecondOrder::Mrneac, 10),
    );
    let mut b = solver(
        rbdgen_testkit::generic_robot("planar_quadruped"),
        options(SecondOrder::Tensor, 10),
    );
    common::ddp_model::assert_same_iterates(&mut a, &mut b, 6, |a, b, it, ca, cb| {
        let scale = a.cost().abs().max(1.0);
        assert!((ca - cb).abs() <= 1e-8 * scale);
        for (xa, xb) in a.states().iter().zip(b.states()) {
            assert!(
                (xa - xb).amax() <= 1e-8 * xa.amax().max(1.0),
                "iteration {it}: states differ"
            );
        }
    });
}

#[test]
fn the_bound_converges_and_respects_its_constraints() {
    let mut s = solver(
        rbdgen_testkit::generic_robot("planar_quadruped"),
        options(SecondOrder::Mrneac, 100),
    );
    let initial = s.cost();
    let r = s.solve();
    assert!(r.cost < initial);
    assert!(r.cost.is_finite());
    assert!(
        r.switching < 1e-4,
        "landing feet at the ground: {:e} m",
        r.switching
    );
    assert!(
        r.violation < 1e-6,
        "torque limits and friction: {:e}",
        r.violation
    );
    // second order needs no more iterations than iLQR to the same point
    let mut g = solver(
        rbdgen_testkit::generic_robot("planar_quadruped"),
        options(SecondOrder::None, 100),
    );
    let rg = g.solve();
    assert!(
        (rg.cost - r.cost).abs() < 1e-4 * r.cost,
        "{} vs {}",
        rg.cost,
        r.cost
    );
    assert!(
        r.iterations <= rg.iterations,
        "{} vs {}",
        r.iterations,
        rg.iterations
    );
}

#[test]
fn an_iteration_does_not_allocate() {
    let mut s = solver(
        rbdgen_testkit::generic_robot("planar_quadruped"),
        options(SecondOrder::Mrneac, 10),
    );
    s.iterate();
    let n = common::alloc::allocations_in(|| {
        for _ in 0..3 {
            s.iterate();
        }
        let _ = s.violations();
    });
    assert_eq!(n, 0, "mRNEAc iterations allocated");
    let mut s = solver(
        rbdgen_testkit::generic_robot("planar_quadruped"),
        options(SecondOrder::None, 10),
    );
    s.iterate();
    let n = common::alloc::allocations_in(|| {
        s.iterate();
    });
    assert_eq!(n, 0, "iLQR iterations allocated");
    // the tensor baseline allocates its tensors on first use only
    let mut s = solver(
        rbdgen_testkit::generic_robot("planar_quadruped"),
        options(SecondOrder::Tensor, 10),
    );
    s.iterate();
    let n = common::alloc::allocations_in(|| {
        s.iterate();
    });
    assert_eq!(n, 0, "Tensor iterations allocated after the first");
}

#[test]
fn a_terrible_guess_ends_finite_with_the_best_trajectory() {
    let mut s = solver(
        rbdgen_testkit::generic_robot("planar_quadruped"),
        options(SecondOrder::Mrneac, 30),
    );
    s.solve();
    let xs = s.states().to_vec();
    let us = s.running_controls();
    let (gx, gu) = noisy_guess(&xs, &us, 2e-3, 7, 400.0, 20.0);
    let p = bounding(rbdgen_testkit::generic_robot("planar_quadruped"), &small()).unwrap();
    let mut d = DdpSolver::with_guess(p, options(SecondOrder::Mrneac, 30), &gx, &gu).unwrap();
    let r = d.solve_inner(30);
    assert!(r.cost.is_finite());
    assert!(d.states().iter().all(|x| x.iter().all(|v| v.is_finite())));
    assert!(d.controls().iter().all(|x| x.iter().all(|v| v.is_finite())));
    // costs never increase once a rollout is accepted
    let h = d.history();
    for w in h.windows(2).skip(1) {
        assert!(
            w[1].cost <= w[0].cost + 1e-9 * w[0].cost.abs(),
            "{} -> {}",
            w[0].cost,
            w[1].cost
        );
    }
}

fn x0() -> Vec<f64> {
    let mut x = vec![0.0; 14];
    x[..7].copy_from_slice(&rbdgen_gaits::problems::planar_bound::planar_q0());
    x
}

#[test]
fn bad_problem_definitions_get_clear_errors() {
    let h = 1e-3;
    let e = GaitBuilder::new()
        .build(rbdgen_testkit::generic_robot("planar_quadruped"), &x0())
        .unwrap_err();
    assert!(matches!(e, ShootingProblemError::NoPhases), "{e}");
    let e = GaitBuilder::new()
        .phase(Phase::new("stance", &["back_foot"], 0, h))
        .build(rbdgen_testkit::generic_robot("planar_quadruped"), &x0())
        .unwrap_err();
    assert!(
        e.to_string().contains("'stance'") && e.to_string().contains("no knots"),
        "{e}"
    );
    let e = GaitBuilder::new()
        .phase(Phase::new("stance", &["middle_foot"], 3, h))
        .build(rbdgen_testkit::generic_robot("planar_quadruped"), &x0())
        .unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("'middle_foot'") && msg.contains("'front_foot'"),
        "{msg}"
    );
    let e = GaitBuilder::new()
        .phase(Phase::new("stance", &["back_foot"], 3, -1.0))
        .build(rbdgen_testkit::generic_robot("planar_quadruped"), &x0())
        .unwrap_err();
    assert!(e.to_string().contains("h = -1"), "{e}");
    let e = GaitBuilder::new()
        .phase(
            Phase::new("stance", &["back_foot"], 3, h).end_cost(Quadratic::new(
                Selector::State,
                &[0.0; 3],
                &[1.0; 3],
            )),
        )
        .build(rbdgen_testkit::generic_robot("planar_quadruped"), &x0())
        .unwrap_err();
    assert!(
        e.to_string().contains("reference") && e.to_string().contains("14"),
        "{e}"
    );
    assert!(
        matches!(
            e,
            ShootingProblemError::Cost {
                source: CostError::WrongLength {
                    got: 3,
                    want: 14,
                    ..
                },
                ..
            }
        ),
        "{e:?}"
    );
    // a terminal cost cannot read controls
    let e = GaitBuilder::new()
        .phase(
            Phase::new("stance", &["back_foot"], 3, h).end_cost(Quadratic::new(
                Selector::Control,
                &[0.0; 4],
                &[1.0; 4],
            )),
        )
        .build(rbdgen_testkit::generic_robot("planar_quadruped"), &x0())
        .unwrap_err();
    assert!(e.to_string().contains("Selector::State"), "{e}");
    let mut bad = x0();
    bad[3] = f64::NAN;
    let e = GaitBuilder::new()
        .phase(Phase::new("stance", &["back_foot"], 3, h))
        .build(rbdgen_testkit::generic_robot("planar_quadruped"), &bad)
        .unwrap_err();
    assert!(
        e.to_string().contains("non-finite") && e.to_string().contains("index 3"),
        "{e}"
    );
    // NaN in the control guess
    let p = GaitBuilder::new()
        .phase(Phase::new("stance", &["back_foot"], 3, h))
        .build(rbdgen_testkit::generic_robot("planar_quadruped"), &x0())
        .unwrap();
    let mut us = vec![DVector::zeros(4); 3];
    us[1][2] = f64::INFINITY;
    let e = DdpSolver::new(p, DdpOptions::default(), &us).unwrap_err();
    assert!(e.to_string().contains("control 1"), "{e}");
    // wrong number of controls
    let p = GaitBuilder::new()
        .phase(Phase::new("stance", &["back_foot"], 3, h))
        .build(rbdgen_testkit::generic_robot("planar_quadruped"), &x0())
        .unwrap();
    let e = DdpSolver::new(p, DdpOptions::default(), &us[..2]).unwrap_err();
    assert!(e.to_string().contains("expected 3"), "{e}");
}

#[test]
fn a_singular_contact_set_is_reported_with_its_node() {
    // two contacts at the same point: the stance's KKT system is singular
    let model = rbdgen_testkit::model("planar_quadruped");
    let foot = model.contacts[1].clone();
    let twin = Contact {
        name: "back_foot_twin".into(),
        ..foot.clone()
    };
    let robot = GenericRobot::with_contacts(model, vec![foot, twin]).unwrap();
    let p = GaitBuilder::new()
        .phase(Phase::new(
            "double",
            &["back_foot", "back_foot_twin"],
            3,
            1e-3,
        ))
        .build(robot, &x0())
        .unwrap();
    let e = DdpSolver::new(p, DdpOptions::default(), &vec![DVector::zeros(4); 3]).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("node 0") && msg.contains("'double'") && msg.contains("rank deficient"),
        "{msg}"
    );
}

#[test]
fn a_converged_solve_stops_without_searching_among_rounding_errors() {
    let opts = options(SecondOrder::Mrneac, 100);
    let tol = opts.cost_tol;
    let mut s = solver(rbdgen_testkit::generic_robot("planar_quadruped"), opts);
    s.solve();
    // at the optimum of the current multipliers the sweep predicts less
    // than cost_tol: one iteration, no rollout, the trajectory unchanged
    let mut stationary = false;
    for _ in 0..3 {
        let before = s.cost();
        let r = s.solve_inner(100);
        assert_eq!(r.termination, rbdgen_ddp::Termination::Converged);
        let last = *s.history().last().unwrap();
        if r.iterations == 1 && last.rollouts == 0 {
            assert!(last.dv_expected.abs() < tol, "{:e}", last.dv_expected);
            assert_eq!(last.alpha, 0.0);
            assert_eq!(s.cost(), before);
            assert_eq!(r.converged_at, Some(1));
            stationary = true;
            break;
        }
    }
    assert!(
        stationary,
        "the solve never stopped on the sweep's prediction"
    );
    // a fixed number of iterations (the Fig. 3 protocol) runs them all
    let r = s.run_iterations(3);
    assert_eq!(r.iterations, 3);
    assert!(s.history().iter().rev().take(3).all(|h| h.rollouts > 0));
}
