//! The solver on generated code: a few iterations of the planar bound with
//! the generated robot and with the generic backend agree (costs, states
//! and controls to 1e-9 relative). The solver's own tests run on the
//! generic backend in rbdgen-ddp and rbdgen-gaits (optimized); this is the
//! one solve kept here, short enough at the root package's opt-level 0.

mod common;

use rbdgen::robots::planar_quadruped::Generated;
use rbdgen_ddp::{DdpOptions, DdpSolver, SecondOrder};
use rbdgen_gaits::problems::planar_bound::{BoundingSpec, bounding, options, pd_guess};
use rbdgen_runtime::ResidualDerivatives;

/// The bound of `runtime/gaits/tests/ddp.rs`: 10 stance and 8 flight knots.
fn solver<R: ResidualDerivatives + Clone>(robot: R, opts: DdpOptions) -> DdpSolver<R> {
    let spec = BoundingSpec {
        stance_knots: 10,
        flight_knots: 8,
        h: 2e-3,
        ..BoundingSpec::default()
    };
    let mut p = bounding(robot, &spec).unwrap();
    let us = pd_guess(&mut p, 30.0, 1.0);
    DdpSolver::new(p, opts, &us).unwrap()
}

fn close(a: &nalgebra::DVector<f64>, b: &nalgebra::DVector<f64>) -> bool {
    (a - b).amax() <= 1e-9 * a.amax().max(1.0)
}

#[test]
fn generated_and_generic_backends_produce_the_same_iterates() {
    let generic = rbdgen_testkit::generic_robot("planar_quadruped");
    let mut a = solver(Generated::new(), options(SecondOrder::Mrneac, 10));
    let mut b = solver(generic, options(SecondOrder::Mrneac, 10));
    let agree = |a: &DdpSolver<Generated>, b: &DdpSolver<_>, it: usize| {
        let scale = a.cost().abs().max(1.0);
        assert!(
            (a.cost() - b.cost()).abs() <= 1e-9 * scale,
            "iteration {it}: costs {} vs {}",
            a.cost(),
            b.cost()
        );
        for (xa, xb) in a.states().iter().zip(b.states()) {
            assert!(close(xa, xb), "iteration {it}: states differ");
        }
        for (ua, ub) in a.controls().iter().zip(b.controls()) {
            assert!(close(ua, ub), "iteration {it}: controls differ");
        }
    };
    agree(&a, &b, 0);
    common::ddp_model::assert_same_iterates(&mut a, &mut b, 3, |a, b, it, _, _| {
        agree(a, b, it + 1)
    });
}
