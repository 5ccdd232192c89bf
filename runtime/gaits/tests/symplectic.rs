//! Hybrid DDP with symplectic-Euler running nodes on a short planar bound:
//! the option reaches every running node (the rollout obeys
//! `v⁺ = v + h q̈`, `q⁺ = q + h v⁺`), the backward sweep's quadratic model is
//! exact to second order along the step, mRNEAc == Tensor iterates, the solve
//! converges within its constraints, and an iteration allocates nothing.

mod common;

use rbdgen_codegen::GenericRobot as Generated;
use rbdgen_ddp::{DdpOptions, DdpSolver, Integrator, NodeKind, SecondOrder, Termination};
use rbdgen_gaits::problems::planar_bound::{BoundingSpec, bounding, options, pd_guess};

/// The short bound of tests/ddp.rs (every phase kind, both impacts, both
/// switching constraints, 48 nodes), integrated by symplectic Euler.
fn small() -> BoundingSpec {
    BoundingSpec {
        stance_knots: 10,
        flight_knots: 8,
        h: 2e-3,
        integrator: Integrator::SymplecticEuler,
        ..BoundingSpec::default()
    }
}

fn solver(opts: DdpOptions) -> DdpSolver<Generated> {
    let mut p = bounding(rbdgen_testkit::generic_robot("planar_quadruped"), &small()).unwrap();
    let us = pd_guess(&mut p, 30.0, 1.0);
    DdpSolver::new(p, opts, &us).unwrap()
}

/// Every running node of `s`'s trajectory is a symplectic step:
/// `q⁺ = q + h v⁺` holds exactly (and not explicit Euler's `q + h v`).
fn assert_symplectic(s: &DdpSolver<Generated>) {
    let p = s.problem();
    let n = p.nv();
    let xs = s.states();
    let mut differs = false;
    for (k, node) in p.nodes().iter().enumerate() {
        if let NodeKind::Running { phase } = *node {
            assert_eq!(p.phase_integrator(phase), Integrator::SymplecticEuler);
            let h = p.phase_h(phase);
            for i in 0..n {
                let (q, v, qn, vn) = (xs[k][i], xs[k][n + i], xs[k + 1][i], xs[k + 1][n + i]);
                assert_eq!(qn, q + h * vn, "node {k}, coordinate {i}");
                differs |= qn != q + h * v;
            }
        }
    }
    assert!(differs, "the trajectory is also an explicit-Euler one");
}

#[test]
fn symplectic_sweep_model_is_exact_to_second_order_along_the_step() {
    // as tests/ddp.rs's explicit-Euler test: α dv1 + α² dv2 matches the
    // rollout's cost change to O(α³) with full second order (both ways of
    // computing it), for a minimal and a large Q_uu regularization; iLQR's
    // second coefficient is not exact
    let opts = |mode| DdpOptions {
        mode,
        regularize_state: false,
        ..DdpOptions::default()
    };
    let mut ilqr_error = 0.0;
    let mut full_error: f64 = 0.0;
    for mode in [SecondOrder::Mrneac, SecondOrder::Tensor, SecondOrder::None] {
        let mut s = solver(opts(mode));
        for _ in 0..4 {
            s.iterate().unwrap();
        }
        assert_symplectic(&s);
        s.update_multipliers();
        let err = common::ddp_model::second_order_model_error(&mut s, &format!("{mode:?}"));
        match mode {
            SecondOrder::None => ilqr_error = err,
            _ => full_error = full_error.max(err),
        }
    }
    assert!(
        full_error < 1e-3,
        "the second-order model's coefficient is off by {full_error:e}"
    );
    assert!(
        ilqr_error > 100.0 * full_error,
        "iLQR {ilqr_error:e} vs full second order {full_error:e}"
    );
}

#[test]
fn symplectic_mrneac_and_tensor_produce_the_same_iterates() {
    let mut a = solver(options(SecondOrder::Mrneac, 10));
    let mut b = solver(options(SecondOrder::Tensor, 10));
    common::ddp_model::assert_same_iterates(&mut a, &mut b, 4, |a, b, it, _, _| {
        for (xa, xb) in a.states().iter().zip(b.states()) {
            assert!(
                (xa - xb).amax() <= 1e-8 * xa.amax().max(1.0),
                "iteration {it}: states differ"
            );
        }
    });
}

#[test]
fn the_symplectic_bound_converges_and_respects_its_constraints() {
    let mut s = solver(options(SecondOrder::Mrneac, 100));
    let initial = s.cost();
    let r = s.solve();
    assert_eq!(r.termination, Termination::Converged, "{r:?}");
    assert!(r.cost < initial && r.cost.is_finite(), "{r:?}");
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
    assert_symplectic(&s);
}

#[test]
fn a_symplectic_iteration_does_not_allocate() {
    for mode in [SecondOrder::Mrneac, SecondOrder::None, SecondOrder::Tensor] {
        let mut s = solver(options(mode, 10));
        // (the tensor baseline allocates its tensors in its first iteration)
        s.iterate();
        let n = common::alloc::allocations_in(|| {
            s.iterate();
        });
        assert_eq!(n, 0, "{mode:?} iterations allocated");
    }
}
