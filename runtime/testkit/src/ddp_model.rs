//! The asserting side of `rbdgen_ddp::check` (the sweep's expected change
//! against rollouts) and of side-by-side iterates, for tests.

use rbdgen_ddp::{DdpSolver, check};
use rbdgen_runtime::ResidualDerivatives;

/// [`check::min_regularization`], panicking when none is found.
pub fn min_regularization<R: ResidualDerivatives>(s: &mut DdpSolver<R>, start: f64) -> f64 {
    check::min_regularization(s, start).unwrap_or_else(|e| panic!("{e}"))
}

/// [`check::rollout_model`], panicking when a rollout fails.
pub fn rollout_model<R: ResidualDerivatives>(
    s: &mut DdpSolver<R>,
    j0: f64,
    dv1: f64,
    alpha: f64,
) -> (f64, f64) {
    check::rollout_model(s, j0, dv1, alpha).unwrap_or_else(|e| panic!("{e}"))
}

/// [`check::model_errors`], panicking when a rollout fails.
pub fn model_errors<R: ResidualDerivatives>(
    s: &mut DdpSolver<R>,
    dv: (f64, f64),
    alpha: f64,
    n: usize,
) -> Vec<f64> {
    check::model_errors(s, dv, alpha, n).unwrap_or_else(|e| panic!("{e}"))
}

/// Iterates `a` and `b` side by side `iterations` times, asserting after
/// each that their costs agree to `1e-8` relative, and calls
/// `also(a, b, iteration, change_a, change_b)` for further checks.
pub fn assert_same_iterates<A: ResidualDerivatives, B: ResidualDerivatives>(
    a: &mut DdpSolver<A>,
    b: &mut DdpSolver<B>,
    iterations: usize,
    mut also: impl FnMut(&DdpSolver<A>, &DdpSolver<B>, usize, f64, f64),
) {
    for it in 0..iterations {
        let ca = a.iterate().unwrap();
        let cb = b.iterate().unwrap();
        let scale = a.cost().abs().max(1.0);
        assert!(
            (a.cost() - b.cost()).abs() <= 1e-8 * scale,
            "iteration {it}: costs {} vs {}",
            a.cost(),
            b.cost()
        );
        also(a, b, it, ca, cb);
    }
}

/// [`check::second_order`]: asserts the predicted slope to `1e-4` relative
/// at both regularizations and returns the larger relative error of the
/// second-order coefficient. Call after `update_multipliers` (so `j0` is
/// the merit the rollouts measure).
pub fn second_order_model_error<R: ResidualDerivatives>(s: &mut DdpSolver<R>, what: &str) -> f64 {
    model_error(s, what, true)
}

/// [`second_order_model_error`]; `descent`: also assert that the first
/// coefficient is negative (not so across gaps, whose closing may raise
/// the cost).
pub fn model_error<R: ResidualDerivatives>(s: &mut DdpSolver<R>, what: &str, descent: bool) -> f64 {
    let result = check::second_order(s).unwrap_or_else(|e| panic!("{what}: {e}"));
    for c in &result.checks {
        let (reg, dv1, dv2) = (c.regularization, c.dv1, c.dv2);
        let (slope, curvature) = (c.slope, c.curvature);
        eprintln!(
            "{what} reg {reg:.1e}: dv1 {dv1:.6e} (rollout {slope:.6e}), dv2 {dv2:.6e} (rollout {curvature:.6e})"
        );
        assert!(!descent || dv1 < 0.0, "{what}: not a descent direction");
        assert!(
            (slope - dv1).abs() <= 1e-4 * dv1.abs(),
            "{what}, reg {reg:e}: predicted slope {dv1:e}, rollout's {slope:e}"
        );
    }
    result.curvature_error()
}
