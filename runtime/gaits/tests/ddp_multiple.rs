//! Multiple shooting (FDDP) on the short planar bound of tests/ddp.rs:
//! the expected change across nonzero gaps (running and impact nodes) is
//! the rollout's cost change exactly to second order (full second order,
//! both ways; iLQR's second coefficient is not), a full step closes the
//! gaps and a step α leaves (1 - α) of them, with zero gaps the iterates
//! are single shooting's bit for bit, mRNEAc == Tensor across gaps, the
//! bound converges from x0 at every node with quasi-static controls (and
//! so does the Mini Cheetah on Crocoddyl's bounding phases, from
//! Crocoddyl's warm start), and an iteration allocates nothing.

mod common;

use rbdgen_codegen::GenericRobot as Generated;
use rbdgen_ddp::{DdpOptions, DdpSolver, SecondOrder, Shooting, Termination};
use rbdgen_gaits::checks::{CheckKind, CheckLimits, physical_checks};
use rbdgen_gaits::problems::crocoddyl_phases::{self, quasi_static};
use rbdgen_gaits::problems::noisy_guess;
use rbdgen_gaits::problems::planar_bound::FRICTION;
use rbdgen_gaits::problems::planar_bound::{BoundingSpec, bounding, options, pd_guess};

/// The short bound of tests/ddp.rs (every phase kind, both impacts, both
/// switching constraints, 48 nodes).
fn small() -> BoundingSpec {
    BoundingSpec {
        stance_knots: 10,
        flight_knots: 8,
        h: 2e-3,
        ..BoundingSpec::default()
    }
}

fn multiple(mut o: DdpOptions) -> DdpOptions {
    o.shooting = Shooting::Multiple;
    o
}

/// A solver from the PD rollout (no gaps).
fn from_rollout(opts: DdpOptions) -> DdpSolver<Generated> {
    let mut p = bounding(rbdgen_testkit::generic_robot("planar_quadruped"), &small()).unwrap();
    let us = pd_guess(&mut p, 30.0, 1.0);
    DdpSolver::new(p, opts, &us).unwrap()
}

/// A multiple-shooting solver from a few single-shooting iterations'
/// trajectory with Wiener noise on its states and controls: nonzero gaps
/// at every node, impacts included.
fn gapped(mode: SecondOrder, regularize_state: bool) -> DdpSolver<Generated> {
    let mut s = from_rollout(options(mode, 10));
    for _ in 0..4 {
        s.iterate().unwrap();
    }
    let (xs, us) = noisy_guess(s.states(), &s.running_controls(), 2e-3, 3, 2.0, 0.05);
    let p = bounding(rbdgen_testkit::generic_robot("planar_quadruped"), &small()).unwrap();
    let o = DdpOptions {
        regularize_state,
        ..multiple(options(mode, 10))
    };
    let d = DdpSolver::with_guess(p, o, &xs, &us).unwrap();
    assert!(d.max_gap() > 1e-4, "gaps {:e}", d.max_gap());
    let impacts = d.problem().nodes().iter().enumerate();
    for (k, _) in impacts.filter(|(_, n)| matches!(n, rbdgen_ddp::NodeKind::Impact { .. })) {
        assert!(d.gaps()[k].amax() > 1e-6, "no gap at impact node {k}");
    }
    d
}

#[test]
fn the_expected_change_across_gaps_is_exact_to_second_order() {
    let mut ilqr_error = 0.0;
    let mut full_error: f64 = 0.0;
    for mode in [SecondOrder::Mrneac, SecondOrder::Tensor, SecondOrder::None] {
        let mut s = gapped(mode, false);
        s.update_multipliers();
        let what = format!("{mode:?} across gaps");
        let err = common::ddp_model::model_error(&mut s, &what, false);
        match mode {
            SecondOrder::None => ilqr_error = err,
            _ => full_error = full_error.max(err),
        }
        if mode == SecondOrder::Mrneac {
            // the model's error is third order in α: each halving of the
            // step divides it by about 8
            let reg = common::ddp_model::min_regularization(&mut s, 1e-9);
            s.set_regularization(reg);
            let dv = s.expected_reduction().unwrap();
            let e = common::ddp_model::model_errors(&mut s, dv, 0.05, 4);
            eprintln!("model errors {e:?}");
            for w in e.windows(2) {
                let ratio = w[0] / w[1];
                assert!((6.0..10.0).contains(&ratio), "errors {e:?}");
            }
        }
    }
    assert!(
        full_error < 1e-3,
        "the second-order coefficient across gaps is off by {full_error:e}"
    );
    assert!(
        ilqr_error > 100.0 * full_error,
        "iLQR {ilqr_error:e} vs full second order {full_error:e}"
    );
}

#[test]
fn a_step_alpha_leaves_one_minus_alpha_of_the_gaps() {
    let mut s = gapped(SecondOrder::Mrneac, true);
    let mut full_step = false;
    for _ in 0..10 {
        let before = s.gaps().to_vec();
        s.iterate().unwrap();
        let alpha = s.history().last().unwrap().alpha;
        for (k, (g, g0)) in s.gaps().iter().zip(&before).enumerate() {
            let want = g0 * (1.0 - alpha);
            assert!(
                (g - &want).amax() <= 1e-9 * g0.amax().max(1.0),
                "node {k}, step {alpha}: gap {:e}, want {:e}",
                g.amax(),
                want.amax()
            );
        }
        if alpha == 1.0 {
            // a full step closes them exactly
            assert_eq!(s.max_gap(), 0.0);
            assert!(s.gaps().iter().all(|g| g.iter().all(|&v| v == 0.0)));
            full_step = true;
            break;
        }
    }
    assert!(full_step, "no full step in 10 iterations");
}

#[test]
fn without_gaps_multiple_shooting_is_single_shooting() {
    for mode in [SecondOrder::Mrneac, SecondOrder::None] {
        let mut a = from_rollout(options(mode, 20));
        let mut b = from_rollout(multiple(options(mode, 20)));
        assert_eq!(b.max_gap(), 0.0);
        let (ra, rb) = (a.solve(), b.solve());
        assert_eq!(ra.iterations, rb.iterations, "{mode:?}");
        assert_eq!(ra.cost.to_bits(), rb.cost.to_bits(), "{mode:?}");
        for (xa, xb) in a.states().iter().zip(b.states()) {
            assert_eq!(xa, xb, "{mode:?}: states differ");
        }
    }
}

#[test]
fn mrneac_and_tensor_take_the_same_iterates_across_gaps() {
    let mut a = gapped(SecondOrder::Mrneac, true);
    let mut b = gapped(SecondOrder::Tensor, true);
    common::ddp_model::assert_same_iterates(&mut a, &mut b, 4, |a, b, it, _, _| {
        for (xa, xb) in a.states().iter().zip(b.states()) {
            assert!(
                (xa - xb).amax() <= 1e-8 * xa.amax().max(1.0),
                "iteration {it}: states differ"
            );
        }
        assert!((a.max_gap() - b.max_gap()).abs() <= 1e-8 * a.max_gap().max(1e-3));
    });
}

/// Crocoddyl's warm start on the short bound: `x0` at every node and
/// per running node the quasi-static controls of its contact mode.
fn from_x0_everywhere(opts: DdpOptions) -> DdpSolver<Generated> {
    let mut p = bounding(rbdgen_testkit::generic_robot("planar_quadruped"), &small()).unwrap();
    let (xs, us) = quasi_static(&mut p);
    DdpSolver::with_guess(p, opts, &xs, &us).unwrap()
}

#[test]
fn the_bound_converges_from_x0_at_every_node() {
    let mut s = from_x0_everywhere(multiple(options(SecondOrder::Mrneac, 100)));
    let initial_gap = s.max_gap();
    assert!(initial_gap > 1e-3, "{initial_gap}");
    let r = s.solve();
    assert_eq!(r.termination, Termination::Converged, "{r:?}");
    assert!(s.max_gap() <= s.options.gap_tol, "gaps {:e}", s.max_gap());
    assert!(r.switching < 1e-4, "switching {:e}", r.switching);
    assert!(r.violation < 1e-6, "violation {:e}", r.violation);
    // the same optimum as single shooting from its PD rollout
    let mut d = from_rollout(options(SecondOrder::Mrneac, 100));
    let rd = d.solve();
    eprintln!(
        "multiple from x0: {} iterations, cost {:.8e}; single from PD: {} iterations, cost {:.8e}",
        r.iterations, r.cost, rd.iterations, rd.cost
    );
    assert!(
        (r.cost - rd.cost).abs() <= 1e-3 * rd.cost,
        "{} vs {}",
        r.cost,
        rd.cost
    );
}

#[test]
fn a_multiple_shooting_iteration_does_not_allocate() {
    for mode in [SecondOrder::Mrneac, SecondOrder::None, SecondOrder::Tensor] {
        let mut s = gapped(mode, true);
        // (the tensor baseline allocates its tensors on first use)
        s.expected_reduction();
        let n = common::alloc::allocations_in(|| {
            s.expected_reduction();
            s.trial_cost(0.5);
            s.iterate();
            let _ = s.max_gap();
        });
        assert_eq!(n, 0, "{mode:?} iterations allocated");
    }
}

#[test]
fn crocoddyls_phases_converge_from_crocoddyls_warm_start() {
    // the Mini Cheetah on Crocoddyl's bounding phases (60 running + 2
    // impact nodes), x0 at every node and quasi-static controls
    let o = multiple(DdpOptions {
        max_iterations: 100,
        ..DdpOptions::default()
    });
    let mut s = crocoddyl_phases::solver(rbdgen_testkit::generic_robot("mini_cheetah"), o).unwrap();
    assert!(s.max_gap() > 1e-2, "gaps {:e}", s.max_gap());
    let r = s.solve();
    eprintln!("{r:?}");
    assert_eq!(r.termination, Termination::Converged, "{r:?}");
    assert!(s.max_gap() <= s.options.gap_tol, "gaps {:e}", s.max_gap());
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
    // the ground clearance is a soft penalty on these phases: single
    // shooting's optimum from the same start has a swing foot 6.4 mm below
    // the ground, this (another local optimum, cost within 0.4 %) 30 mm
    assert!(lowest > -0.05, "a swing foot {lowest} m below the ground");
    assert!(ratio <= FRICTION, "friction ratio {ratio}");
    assert!(normal > 0.0, "a stance foot pulls: {normal} N");
    // the cost of single shooting's optimum from the same start (`rbdgen ddp
    // --problem cheetah-crocoddyl`: -29.547), within 1 %
    assert!((r.cost + 29.547).abs() < 0.3, "cost {}", r.cost);
}
