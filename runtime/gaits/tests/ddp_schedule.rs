//! The regularization schedules on the short planar bound of tests/ddp.rs
//! with full second order: Tassa's (the default) and the authors' fixed
//! factors reach the same optimum (full second order and iLQR), Tassa's
//! with fewer backward sweeps in full second order (where `Q_uu + reg I`
//! fails most; iLQR never fails here, and takes 4 % more iterations with
//! Tassa's gentler decrease).

mod common;

use rbdgen_ddp::{DdpOptions, DdpSolver, RegSchedule, SecondOrder, Termination};
use rbdgen_gaits::problems::planar_bound::{BoundingSpec, bounding, options, pd_guess};

fn small() -> BoundingSpec {
    BoundingSpec {
        stance_knots: 10,
        flight_knots: 8,
        h: 2e-3,
        ..BoundingSpec::default()
    }
}

/// Solves the short bound from its PD rollout: (cost, iterations,
/// backward sweeps).
fn solve(schedule: RegSchedule, mode: SecondOrder) -> (f64, usize, usize) {
    let mut p = bounding(rbdgen_testkit::generic_robot("planar_quadruped"), &small()).unwrap();
    let us = pd_guess(&mut p, 30.0, 1.0);
    let o = DdpOptions {
        schedule,
        ..options(mode, 100)
    };
    let mut s = DdpSolver::new(p, o, &us).unwrap();
    let r = s.solve();
    assert_eq!(r.termination, Termination::Converged, "{schedule:?}: {r:?}");
    let sweeps = s.history().iter().map(|h| h.sweeps).sum();
    (r.cost, r.iterations, sweeps)
}

#[test]
fn tassas_schedule_is_the_default_and_needs_fewer_full_second_order_sweeps() {
    assert_eq!(DdpOptions::default().schedule, RegSchedule::TASSA);
    for mode in [SecondOrder::Mrneac, SecondOrder::None] {
        let (ct, it, st) = solve(RegSchedule::TASSA, mode);
        let (cf, iff, sf) = solve(RegSchedule::Fixed, mode);
        eprintln!(
            "{mode:?}: Tassa {it} iterations {st} sweeps, fixed {iff} iterations {sf} sweeps"
        );
        assert!((ct - cf).abs() <= 1e-6 * cf.abs(), "{mode:?}: {ct} vs {cf}");
        if mode == SecondOrder::Mrneac {
            assert!(st * 5 <= sf * 4, "{mode:?}: Tassa {st} sweeps, fixed {sf}");
        }
    }
}
