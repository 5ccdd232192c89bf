//! The expected-change model of a DDP step against the rollout's cost.

use rbdgen_ddp::DdpSolver;
use rbdgen_runtime::ResidualDerivatives;

/// The smallest regularization `start · 4^k` at which every `Q_uu + reg I`
/// of the backward sweep is positive definite (left set on the solver).
pub fn min_regularization<R: ResidualDerivatives>(s: &mut DdpSolver<R>, start: f64) -> f64 {
    let mut reg = start;
    while {
        s.set_regularization(reg);
        s.expected_reduction().is_none()
    } {
        reg *= 4.0;
        assert!(reg < 1e6, "no regularization makes Q_uu positive definite");
    }
    reg
}

/// The rollout's slope and second-order coefficient along the step, from
/// `J(α) - J0 = α dv1' + α² c2 + α³ c3 + …` at `α` and `α/2`, Richardson
/// extrapolated (errors O(α²)); `dv1` is the predicted slope the second
/// coefficient is measured against.
pub fn rollout_model<R: ResidualDerivatives>(
    s: &mut DdpSolver<R>,
    j0: f64,
    dv1: f64,
    alpha: f64,
) -> (f64, f64) {
    let mut quotient = |a: f64| (s.trial_cost(a).unwrap() - j0) / a;
    let (d1, d2) = (quotient(alpha), quotient(alpha / 2.0));
    let slope = 2.0 * d2 - d1;
    let curvature = 2.0 * (d2 - dv1) / (alpha / 2.0) - (d1 - dv1) / alpha;
    (slope, curvature)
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

/// The sweep's expected change against rollouts at the smallest
/// regularization that makes every `Q_uu` positive definite and at a large
/// one (a very different policy): asserts the predicted slope to `1e-4`
/// relative at both and returns the larger relative error of the
/// second-order coefficient. Call after `update_multipliers` (so `j0` is
/// the merit the rollouts measure).
pub fn second_order_model_error<R: ResidualDerivatives>(s: &mut DdpSolver<R>, what: &str) -> f64 {
    model_error(s, what, true)
}

/// [`second_order_model_error`]; `descent`: also assert that the first
/// coefficient is negative (not so across gaps, whose closing may raise
/// the cost).
pub fn model_error<R: ResidualDerivatives>(s: &mut DdpSolver<R>, what: &str, descent: bool) -> f64 {
    let j0 = s.cost();
    let reg = min_regularization(s, 1e-9);
    let mut worst: f64 = 0.0;
    for reg in [reg, 30.0 * reg.max(1e-2)] {
        s.set_regularization(reg);
        let (dv1, dv2) = s.expected_reduction().unwrap();
        assert!(!descent || dv1 < 0.0, "{what}: not a descent direction");
        let (slope, curvature) = rollout_model(s, j0, dv1, 4e-3);
        eprintln!(
            "{what} reg {reg:.1e}: dv1 {dv1:.6e} (rollout {slope:.6e}), dv2 {dv2:.6e} (rollout {curvature:.6e})"
        );
        assert!(
            (slope - dv1).abs() <= 1e-4 * dv1.abs(),
            "{what}, reg {reg:e}: predicted slope {dv1:e}, rollout's {slope:e}"
        );
        worst = worst.max((curvature - dv2).abs() / dv2.abs());
    }
    worst
}

/// The model's error `|J(α) - J0 - α dv1 - α² dv2|` at `α = alpha / 2^i`,
/// `i = 0..n`, with the gains of the last sweep (`(dv1, dv2)` its
/// coefficients): third order when the model is exact to second order
/// (each halving divides it by about 8).
pub fn model_errors<R: ResidualDerivatives>(
    s: &mut DdpSolver<R>,
    (dv1, dv2): (f64, f64),
    alpha: f64,
    n: usize,
) -> Vec<f64> {
    let j0 = s.cost();
    (0..n)
        .map(|i| {
            let a = alpha / f64::powi(2.0, i as i32);
            (s.trial_cost(a).unwrap() - j0 - a * dv1 - a * a * dv2).abs()
        })
        .collect()
}
