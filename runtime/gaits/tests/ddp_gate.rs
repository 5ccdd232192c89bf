//! The second-order gate (`SecondOrderGate::AfterFullStep`, ANYmal's
//! default) on a short ANYmal bound (generic backend):
//!
//! * from the warm start the gated full second order takes the Gauss–Newton
//!   iterates (the same as iLQR's) until a full step closes the gaps;
//! * a sweep with the second-order terms that fails (an indefinite `Q_uu`)
//!   is redone without them at the same regularization, where the ungated
//!   solver raises the regularization;
//! * mRNEAc and Tensor take the same gate decisions and the same iterates,
//!   before and after the gate opens;
//! * `expected_reduction` keeps the full second-order model, exact to
//!   second order, whatever the gate did in the iterations before.

mod common;

use common::ddp_model::model_error;
use common::fixtures::generic_anymal as anymal;
use rbdgen_codegen::GenericRobot;
use rbdgen_ddp::{DdpOptions, DdpSolver, IterationStats, SecondOrder, SecondOrderGate, Shooting};
use rbdgen_gaits::problems::anymal::{self, GaitSpec};

/// A short bound (2 support, 3 swing knots per step) from Crocoddyl's warm
/// start (multiple shooting), with `options`.
fn short_bound(options: DdpOptions) -> DdpSolver<GenericRobot> {
    let robot = anymal();
    let x0 = anymal::standing_state(&robot).unwrap();
    let spec = GaitSpec {
        step_knots: 3,
        support_knots: 2,
        ..GaitSpec::bounding()
    };
    let problem = anymal::bounding(robot, &x0, spec).unwrap();
    anymal::solver(problem, options).unwrap()
}

/// Whether the gate opens after the iteration `prev`: a full step that
/// closed the gaps and used the second-order terms or had a Gauss–Newton
/// model within 25 % of the actual change.
fn gate_opens(prev: &IterationStats, gap_tol: f64) -> bool {
    let agrees = prev.dv_expected > 0.0 && (prev.dv / prev.dv_expected - 1.0).abs() <= 0.25;
    prev.alpha == 1.0 && prev.gaps <= gap_tol && (prev.second_order || agrees)
}

#[test]
fn anymal_options_gate_the_second_order_terms() {
    let o = anymal::options(SecondOrder::Mrneac, 10);
    assert_eq!(o.second_order_gate, SecondOrderGate::AfterFullStep);
    assert_eq!(o.shooting, Shooting::Multiple);
    assert_eq!(
        DdpOptions::default().second_order_gate,
        SecondOrderGate::Always
    );
}

#[test]
fn gated_second_order_starts_as_gauss_newton_and_opens_after_a_full_step() {
    let mut gated = short_bound(anymal::options(SecondOrder::Mrneac, 30));
    let mut gn = short_bound(anymal::options(SecondOrder::None, 30));
    // the first iteration (gaps open): Gauss–Newton's, bit for bit
    gated.iterate().unwrap();
    gn.iterate().unwrap();
    let (a, b) = (gated.history()[0], gn.history()[0]);
    assert!(!a.second_order, "the gate was open at the warm start");
    assert_eq!(a.cost, b.cost);
    assert_eq!(a.alpha, b.alpha);
    assert_eq!(a.sweeps, b.sweeps);
    // later: each iteration the gate opens for starts with the second-order
    // terms, and keeps them unless its sweep failed
    let mut opened = 0;
    for _ in 0..20 {
        if gated.iterate().is_none() {
            break;
        }
        let h = gated.history();
        let (prev, now) = (h[h.len() - 2], h[h.len() - 1]);
        let open = gate_opens(&prev, gated.options.gap_tol);
        if !open {
            assert!(!now.second_order, "iteration {}: gate open", now.iteration);
        } else if now.sweeps == 1 {
            assert!(now.second_order, "iteration {}: gate shut", now.iteration);
        }
        opened += usize::from(now.second_order);
    }
    assert!(opened > 0, "the gate never opened");
}

#[test]
fn a_failed_second_order_sweep_falls_back_at_the_same_regularization() {
    // single shooting from the quasi-static controls rolled out: no gaps,
    // and after the first full step the second-order terms far from the
    // optimum make some Q_uu indefinite at a tiny regularization
    let (problem, us) = common::fixtures::short_anymal_bound_controls();
    let o = DdpOptions {
        shooting: Shooting::Single,
        ..anymal::options(SecondOrder::Mrneac, 30)
    };
    let mut s = DdpSolver::new(problem, o, &us).unwrap();
    let mut fell_back = 0;
    for _ in 0..30 {
        let tol = s.options.gap_tol;
        let open = s.history().last().is_some_and(|b| gate_opens(b, tol));
        let reg = s.regularization();
        // the full second-order sweep at this trajectory and regularization
        let full_ok = s.expected_reduction().is_some();
        if s.iterate().is_none() {
            break;
        }
        let now = *s.history().last().unwrap();
        if !open {
            assert!(!now.second_order, "{now:?}");
            continue;
        }
        if full_ok {
            // no fallback when the second-order sweep succeeds
            assert!(now.second_order || now.sweeps > 1, "{now:?}");
        } else {
            // the fallback: Gauss–Newton at the same regularization
            assert!(!now.second_order, "{now:?}");
            if now.sweeps == 2 {
                assert_eq!(now.reg, reg, "the fallback raised the regularization");
                fell_back += 1;
            }
        }
    }
    assert!(
        fell_back > 0,
        "no second-order sweep failed: {:?}",
        s.history()
    );
}

#[test]
fn mrneac_and_tensor_take_the_same_gate_decisions() {
    // The same gate decisions and the same iterates, before the gate opens
    // and after (the tensor baseline carries the Baumgarte gains too).
    let mut a = short_bound(anymal::options(SecondOrder::Mrneac, 30));
    let mut b = short_bound(anymal::options(SecondOrder::Tensor, 30));
    let mut opened = None;
    // on SE(3) nodes the gate opens at iteration 10 (Euler-angle nodes: by 9)
    for it in 0..16 {
        a.iterate().unwrap();
        b.iterate().unwrap();
        let (x, y) = (a.history()[it], b.history()[it]);
        assert_eq!(x.second_order, y.second_order, "iteration {it}");
        assert_eq!(x.sweeps, y.sweeps, "iteration {it}");
        if x.second_order && opened.is_none() {
            opened = Some(it);
        }
        if opened.is_some_and(|o| it >= o + 3) {
            return;
        }
        let scale = x.cost.abs().max(1.0);
        assert!(
            (x.cost - y.cost).abs() <= 1e-8 * scale,
            "iteration {it}: costs {} vs {}",
            x.cost,
            y.cost
        );
    }
    panic!("the gate never opened in 16 iterations");
}

#[test]
fn the_expected_change_stays_exact_to_second_order_under_the_gate() {
    let mut s = short_bound(DdpOptions {
        regularize_state: false,
        ..anymal::options(SecondOrder::Mrneac, 30)
    });
    // gated iterations first, then the model of the full second order
    for _ in 0..3 {
        s.iterate().unwrap();
    }
    let err = model_error(&mut s, "gated short ANYmal bound", true);
    assert!(err < 1e-3, "second-order coefficient off by {err:.2e}");
}
