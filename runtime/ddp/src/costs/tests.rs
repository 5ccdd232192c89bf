//! Tests of the running-node terms: values, derivatives vs central
//! differences, the dense path against each residual's fast path, typed
//! errors (sizes, and state-only nodes refusing controls and forces).

use super::*;

fn axes(s: &str) -> Axes {
    Axes::parse(s).unwrap()
}

fn node<'a>(x: &'a [f64], u: &'a [f64], l: &'a [f64], kin: &'a NodeKinematics) -> NodeData<'a> {
    NodeData {
        x,
        u,
        lambda: l,
        kin,
        knot: 0,
    }
}

/// The term's derivatives at `(x, u, λ)` (no kinematics).
pub(super) fn derivs(term: &dyn Cost, x: &[f64], u: &[f64], l: &[f64]) -> CostDerivatives {
    let kin = NodeKinematics::new(0, x.len() / 2);
    let mut d = CostDerivatives::new(x.len(), u.len(), l.len());
    term.add_derivatives(&node(x, u, l, &kin), &mut d);
    d
}

/// Central differences of `value` and of the gradient `add_derivatives`
/// writes, against the derivatives, at `(x, u, λ)`.
fn check_derivatives(term: &dyn Cost, x: &[f64], u: &[f64], l: &[f64]) {
    let h = 1e-6;
    let kin = NodeKinematics::new(0, x.len() / 2);
    let d = derivs(term, x, u, l);
    let mut all: Vec<f64> = x.iter().chain(u).chain(l).copied().collect();
    let (nx, nu) = (x.len(), u.len());
    let value = |v: &[f64]| term.value(&node(&v[..nx], &v[nx..nx + nu], &v[nx + nu..], &kin));
    let grad: Vec<f64> =
        d.lx.iter()
            .chain(d.lu.iter())
            .chain(d.ll.iter())
            .copied()
            .collect();
    for j in 0..all.len() {
        let x0 = all[j];
        all[j] = x0 + h;
        let fp = value(&all);
        all[j] = x0 - h;
        let fm = value(&all);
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
    let kin = NodeKinematics::new(0, 1);
    let t = Quadratic::new(Selector::State, &[0.1, 0.1], &[2.0, 4.0]).term();
    let want = 0.5 * 2.0 * 0.2f64.powi(2) + 0.5 * 4.0 * 0.3f64.powi(2);
    assert!((t.value(&node(&x, &u, &l, &kin)) - want).abs() < 1e-15);
    // the state term sees the state alone: the same at a state-only node
    assert_eq!(
        t.value(&node(&x, &[], &[], &kin)),
        t.value(&node(&x, &u, &l, &kin))
    );
    for t in [
        Quadratic::new(Selector::State, &[0.1, 0.1], &[2.0, 4.0]),
        Quadratic::new(Selector::Control, &[1.0], &[0.5]),
        Quadratic::new(Selector::Force, &[0.0, 10.0], &[0.1, 0.2]),
    ] {
        check_derivatives(&t.term(), &x, &u, &l);
    }
    // a cost weight scales value and derivatives
    let w = Quadratic::new(Selector::State, &[0.1, 0.1], &[2.0, 4.0])
        .term()
        .weighted(3.0);
    assert!((w.value(&node(&x, &u, &l, &kin)) - 3.0 * want).abs() < 1e-15);
    check_derivatives(&w, &x, &u, &l);
}

#[test]
fn barriers_have_exact_derivatives() {
    let b = RelaxedBarrier {
        weight: 0.5,
        delta: 0.1,
    };
    // inside, near and beyond the limits, and inside / outside the cone
    let limits = TorqueLimits::symmetric(3, 2.0, b).term();
    check_derivatives(&limits, &[], &[0.5, 1.95, -2.5], &[]);
    let cone = FrictionCone::new(0.7, &[axes("xyz"), axes("xz")], b).term();
    check_derivatives(&cone, &[], &[], &[1.0, -0.5, 4.0, 3.0, 0.05]);
    let kin = NodeKinematics::new(0, 0);
    let l = [0.1, 0.0, 1.0, 0.0, 1.0];
    assert_eq!(cone.violation(&node(&[], &[], &l, &kin)), 0.0);
    assert!(cone.violation(&node(&[], &[], &[1.0, 0.0, -1.0, 0.0, 1.0], &kin)) > 0.0);
    let u = [0.5, 2.5, -2.2];
    assert!((limits.violation(&node(&[], &u, &[], &kin)) - 0.5).abs() < 1e-15);
}

/// A residual that hides its fast path: the generic term takes the dense
/// path (Jacobians, `Jᵀ a'`, `Jᵀ a'' J`, curvature).
#[derive(Debug)]
pub(super) struct Dense<R>(R);

impl<R: Residual> Residual for Dense<R> {
    fn size(&self, s: &Sizes) -> usize {
        self.0.size(s)
    }
    fn reads(&self) -> Reads {
        self.0.reads()
    }
    fn value(&self, node: &NodeData<'_>, r: &mut [f64]) {
        self.0.value(node, r)
    }
    fn jacobians(&self, node: &NodeData<'_>, j: &mut Jacobians<'_>) {
        self.0.jacobians(node, j)
    }
    fn add_curvature(&self, node: &NodeData<'_>, g: &[f64], d: &mut CostDerivatives) {
        self.0.add_curvature(node, g, d)
    }
}

pub(super) fn dense<R: Residual, A: Activation>(t: CostTerm<R, A>) -> CostTerm<Dense<R>, A> {
    CostTerm::new(t.name, Dense(t.residual), t.activation)
        .weighted(t.weight)
        .with_target(t.target)
}

pub(super) fn same(a: &CostDerivatives, b: &CostDerivatives, what: &str) {
    let parts = |d: &CostDerivatives| {
        let mut v: Vec<f64> = Vec::new();
        for m in [&d.lx, &d.lu, &d.ll] {
            v.extend(m.iter());
        }
        for m in [&d.lxx, &d.lux, &d.luu, &d.lll] {
            v.extend(m.iter());
        }
        let c = &d.curvature;
        v.extend(c.pos.iter().chain(&c.vel).chain(&c.com));
        v
    };
    let (pa, pb) = (parts(a), parts(b));
    let scale = 1.0 + pa.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    for (i, (x, y)) in pa.iter().zip(&pb).enumerate() {
        assert!(
            (x - y).abs() <= 1e-12 * scale,
            "{what}: entry {i}: {x} vs {y}"
        );
    }
}

#[test]
fn fast_paths_equal_the_dense_path() {
    let b = RelaxedBarrier {
        weight: 0.5,
        delta: 0.1,
    };
    let c = [axes("xyz"), axes("xz")];
    let (x, u) = ([0.3, -0.2, 0.1, 0.4], [0.5, 1.95, -2.5]);
    let l = [1.0, -0.5, 4.0, 3.0, 0.05];
    let q = |s, r: &[f64], w: &[f64]| Quadratic::new(s, r, w).term().weighted(1.5);
    let check = |fast: &dyn Cost, slow: &dyn Cost, what: &str| {
        same(&derivs(fast, &x, &u, &l), &derivs(slow, &x, &u, &l), what);
    };
    let t = q(Selector::State, &[0.1; 4], &[1.0, 2.0, 3.0, 4.0]);
    check(&t.clone(), &dense(t), "state");
    let t = q(Selector::Control, &[0.2; 3], &[1.0, 0.5, 0.1]);
    check(&t.clone(), &dense(t), "control");
    let t = q(Selector::Force, &[0.0, 0.0, 5.0, 0.0, 5.0], &[0.1; 5]);
    check(&t.clone(), &dense(t), "force");
    let t = TorqueLimits::symmetric(3, 2.0, b).term();
    check(&t.clone(), &dense(t), "torque limits");
    let t = FrictionCone::new(0.7, &c, b).term();
    check(&t.clone(), &dense(t), "friction cone");
    let t = LinearFrictionCone::new(0.7, &c, 3.0, true).unwrap().term();
    check(&t.clone(), &dense(t), "linear friction cone");
    let t = StateBounds::from_limits(&[(-0.1, 0.1), (0.0, 0.5)], &[0.2, 1.0], 7.0)
        .unwrap()
        .term();
    check(&t.clone(), &dense(t), "state bounds");
}

#[test]
fn bad_terms_get_typed_errors() {
    let xz = [axes("xz")];
    let running = NodeDims::running(4, 2, &xz);
    let e = Quadratic::new(Selector::Force, &[0.0], &[1.0])
        .term()
        .check(&running)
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
    let q = Quadratic::new(Selector::Control, &[0.0, 0.0], &[1.0, -1.0]).term();
    let e = q.check(&running).unwrap_err();
    assert!(matches!(e, CostError::BadEntry { index: 1, .. }), "{e}");
    let e = q.clone().weighted(f64::NAN).check(&running).unwrap_err();
    assert!(
        matches!(
            e,
            CostError::BadEntry {
                field: "weight",
                ..
            }
        ),
        "{e}"
    );
    let mut t = TorqueLimits::symmetric(
        2,
        1.0,
        RelaxedBarrier {
            weight: 1.0,
            delta: 0.1,
        },
    );
    t.lower[1] = 2.0;
    let e = t.term().check(&running).unwrap_err();
    assert!(
        matches!(e, CostError::InvertedLimits { control: 1, .. }),
        "{e}"
    );
    let bad = RelaxedBarrier {
        weight: 0.0,
        delta: 0.1,
    };
    let e = FrictionCone::new(0.7, &xz, bad)
        .term()
        .check(&running)
        .unwrap_err();
    assert!(matches!(e, CostError::BadBarrier { .. }), "{e}");
    let e = FrictionCone::new(0.7, &[axes("xyz")], bad)
        .term()
        .check(&running)
        .unwrap_err();
    assert!(matches!(e, CostError::ContactMismatch { .. }), "{e}");
}

#[test]
fn state_only_nodes_refuse_terms_that_read_controls_or_forces() {
    let b = RelaxedBarrier {
        weight: 1.0,
        delta: 0.1,
    };
    let xz = [axes("xz")];
    for at in [Where::Impact, Where::End] {
        let dims = NodeDims::state(at, 4, 0);
        for (sum, reads) in [
            (
                CostSum::from(Quadratic::new(Selector::Control, &[0.0; 2], &[1.0; 2])),
                "controls",
            ),
            (
                CostSum::from(TorqueLimits::symmetric(2, 1.0, b)),
                "controls",
            ),
            (
                CostSum::from(FrictionCone::new(0.7, &xz, b)),
                "contact forces",
            ),
            (
                CostSum::from(LinearFrictionCone::new(0.7, &xz, 1.0, true).unwrap()),
                "contact forces",
            ),
        ] {
            let e = sum.check(&dims).unwrap_err();
            assert!(
                matches!(e, CostError::NotTerminal { reads: r, .. } if r == reads),
                "{e}"
            );
            let shown = e.to_string();
            assert!(
                shown.contains(at.describe()) && shown.contains("running"),
                "{shown}"
            );
        }
        // state terms are fine there
        let s = CostSum::new()
            .with(Quadratic::new(Selector::State, &[0.0; 4], &[1.0; 4]))
            .with(StateBounds::from_limits(&[(-1.0, 1.0); 2], &[1.0; 2], 1.0).unwrap());
        assert!(s.check(&dims).is_ok());
        // and the running node takes them all
        let r = CostSum::from(TorqueLimits::symmetric(2, 1.0, b));
        assert!(r.check(&NodeDims::running(4, 2, &xz)).is_ok());
    }
}
