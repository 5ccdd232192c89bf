//! Tests of the residual × activation terms: values, derivatives vs
//! central differences, typed errors.

use super::*;

fn axes(s: &str) -> Axes {
    Axes::parse(s).unwrap()
}

/// Central differences of `value` and of the gradient `add_derivatives`
/// writes, against the derivatives, at `(x, u, λ)`.
fn check_derivatives(term: &dyn RunningCost, x: &[f64], u: &[f64], l: &[f64]) {
    let h = 1e-6;
    let mut d = CostDerivatives::new(x.len(), u.len(), l.len());
    term.add_derivatives(x, u, l, &mut d);
    let mut all: Vec<f64> = x.iter().chain(u).chain(l).copied().collect();
    let (nx, nu) = (x.len(), u.len());
    let split = |v: &[f64]| {
        (
            v[..nx].to_vec(),
            v[nx..nx + nu].to_vec(),
            v[nx + nu..].to_vec(),
        )
    };
    let grad: Vec<f64> =
        d.lx.iter()
            .chain(d.lu.iter())
            .chain(d.ll.iter())
            .copied()
            .collect();
    for j in 0..all.len() {
        let x0 = all[j];
        all[j] = x0 + h;
        let (a, b, c) = split(&all);
        let fp = term.value(&a, &b, &c);
        all[j] = x0 - h;
        let (a, b, c) = split(&all);
        let fm = term.value(&a, &b, &c);
        all[j] = x0;
        let fd = (fp - fm) / (2.0 * h);
        assert!(
            (fd - grad[j]).abs() <= 1e-6 * (1.0 + fd.abs()),
            "entry {j}: {fd} vs {}",
            grad[j]
        );
    }
}

#[test]
fn quadratic_terms_are_the_weighted_squares_of_their_selection() {
    let (x, u, l) = ([0.3, -0.2], [1.5], [2.0, 9.0]);
    let t = Quadratic::new(Selector::State, &[0.1, 0.1], &[2.0, 4.0]);
    let want = 0.5 * 2.0 * 0.2f64.powi(2) + 0.5 * 4.0 * 0.3f64.powi(2);
    assert!((RunningCost::value(&t, &x, &u, &l) - want).abs() < 1e-15);
    assert!((TerminalCost::value(&t, &x) - want).abs() < 1e-15);
    for t in [
        t,
        Quadratic::new(Selector::Control, &[1.0], &[0.5]),
        Quadratic::new(Selector::Force, &[0.0, 10.0], &[0.1, 0.2]),
    ] {
        check_derivatives(&t, &x, &u, &l);
    }
}

#[test]
fn barriers_have_exact_derivatives() {
    let b = RelaxedBarrier {
        weight: 0.5,
        delta: 0.1,
    };
    // inside, near and beyond the limits, and inside / outside the cone
    let limits = TorqueLimits::symmetric(3, 2.0, b);
    check_derivatives(&limits, &[], &[0.5, 1.95, -2.5], &[]);
    let cone = FrictionCone::new(0.7, &[axes("xyz"), axes("xz")], b);
    check_derivatives(&cone, &[], &[], &[1.0, -0.5, 4.0, 3.0, 0.05]);
    assert!(cone.violation(&[], &[], &[1.0, 0.0, 1.0, 0.0, 1.0]) > 0.0);
}

#[test]
fn bad_terms_get_typed_errors() {
    let xz = [axes("xz")];
    let e = RunningCost::check(&Quadratic::new(Selector::Force, &[0.0], &[1.0]), 4, 2, &xz)
        .unwrap_err();
    assert!(
        matches!(
            e,
            CostError::WrongLength {
                got: 1,
                want: 2,
                ..
            }
        ),
        "{e}"
    );
    let q = Quadratic::new(Selector::Control, &[0.0, 0.0], &[1.0, -1.0]);
    let e = RunningCost::check(&q, 4, 2, &xz).unwrap_err();
    assert!(matches!(e, CostError::BadEntry { index: 1, .. }), "{e}");
    let e =
        TerminalCost::check(&Quadratic::new(Selector::Force, &[0.0; 2], &[1.0; 2]), 4).unwrap_err();
    assert!(matches!(e, CostError::NotTerminal { .. }), "{e}");
    let mut t = TorqueLimits::symmetric(
        2,
        1.0,
        RelaxedBarrier {
            weight: 1.0,
            delta: 0.1,
        },
    );
    t.lower[1] = 2.0;
    let e = t.check(4, 2, &xz).unwrap_err();
    assert!(
        matches!(e, CostError::InvertedLimits { control: 1, .. }),
        "{e}"
    );
    let bad = RelaxedBarrier {
        weight: 0.0,
        delta: 0.1,
    };
    let e = FrictionCone::new(0.7, &xz, bad)
        .check(4, 2, &xz)
        .unwrap_err();
    assert!(matches!(e, CostError::BadBarrier { .. }), "{e}");
    let e = FrictionCone::new(0.7, &[axes("xyz")], bad)
        .check(4, 2, &xz)
        .unwrap_err();
    assert!(matches!(e, CostError::ContactMismatch { .. }), "{e}");
}
