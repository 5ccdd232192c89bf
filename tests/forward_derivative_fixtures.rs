//! The partials of the forward contact dynamics in `rbdgen eval`
//! (`forward_dq`, `forward_dv`, `forward_dtau`: ∂qdd and ∂lambda with respect to
//! q, v and tau) against Pinocchio 4.1's `computeConstraintDynamicsDerivatives`
//! (tests/fixtures/pinocchio/*.json, written by tests/fixtures/make_fixtures.py),
//! to 1e-8 relative (max-norm per field), coordinates matched by name.
//!
//! Only fixtures whose contacts all have axes `xyz` carry these fields
//! (Pinocchio has no 2D contacts); the others are skipped.

mod common;

use rbdgen::eval::evaluate;
use serde::Deserialize;

/// One compared field: name, rbdgen's qdd and lambda rows, the fixture.
type Block<'a> = (&'a str, &'a [Vec<f64>], &'a [Vec<f64>], &'a ForwardPartial);

const TOL: f64 = 1e-8;

type Fixture = common::fixtures::Fixture<Expected>;

#[derive(Deserialize)]
struct Expected {
    coords: Vec<String>,
    forward_dq: Option<ForwardPartial>,
    forward_dv: Option<ForwardPartial>,
    forward_dtau: Option<ForwardPartial>,
}

/// Partials of `[qdd; lambda]` with respect to one input vector: rows the
/// output components (coordinates in `coords` order, resp. contact rows),
/// columns the coordinates in `coords` order.
#[derive(Deserialize)]
struct ForwardPartial {
    qdd: Vec<Vec<f64>>,
    lambda: Vec<Vec<f64>>,
}

/// Row-major entries of the fixture's `rows × n` matrix `m` with its rows
/// and columns in our order: entry (i, j) is `m[rows[i]][perm[j]]`.
fn permuted(m: &[Vec<f64>], rows: &[usize], perm: &[usize]) -> Vec<f64> {
    rows.iter()
        .flat_map(|&r| perm.iter().map(move |&c| m[r][c]))
        .collect()
}

/// Checks every case of one fixture; returns (mismatches, cases checked).
fn check_fixture(path: &std::path::Path) -> (Vec<String>, usize) {
    let fx: Fixture = common::fixtures::read(path);
    if fx.cases.iter().all(|c| c.expected.forward_dq.is_none()) {
        return (Vec::new(), 0);
    }
    let model = common::fixtures::model(&fx);
    let verbose = std::env::var("FIXTURE_VERBOSE").is_ok();
    let mut failures = Vec::new();
    let mut checked = 0;
    for (k, case) in fx.cases.iter().enumerate() {
        let exp = &case.expected;
        let (Some(want_dq), Some(want_dv), Some(want_dtau)) =
            (&exp.forward_dq, &exp.forward_dv, &exp.forward_dtau)
        else {
            assert!(
                exp.forward_dq.is_none() && exp.forward_dv.is_none() && exp.forward_dtau.is_none(),
                "{} case {k}: forward_dq, forward_dv and forward_dtau come together",
                fx.name
            );
            continue;
        };
        let ev =
            evaluate(&model, &case.input).unwrap_or_else(|e| panic!("{} case {k}: {e}", fx.name));
        // permutation: our index -> the fixture's (Pinocchio's) index
        let perm = common::fixtures::permutation(&fx.name, &ev.coords, &exp.coords);
        // contact rows are in the same (contact-then-axis) order on both sides
        let m = ev.forward.as_ref().expect("forward present").lambda.len();
        let contact_rows: Vec<usize> = (0..m).collect();
        let got_dq = ev
            .forward_dq
            .as_ref()
            .expect("forward_dq present with contacts");
        let got_dv = ev
            .forward_dv
            .as_ref()
            .expect("forward_dv present with contacts");
        let got_dtau = ev
            .forward_dtau
            .as_ref()
            .expect("forward_dtau present with contacts");
        let blocks: [Block<'_>; 3] = [
            ("forward_dq", &got_dq.qdd, &got_dq.lambda, want_dq),
            ("forward_dv", &got_dv.qdd, &got_dv.lambda, want_dv),
            ("forward_dtau", &got_dtau.qdd, &got_dtau.lambda, want_dtau),
        ];
        for (field, got_qdd, got_lambda, want) in blocks {
            assert_eq!(want.lambda.len(), m, "{}: contact row count", fx.name);
            for (part, got, want, rows) in [
                ("qdd", got_qdd, &want.qdd, &perm),
                ("lambda", got_lambda, &want.lambda, &contact_rows),
            ] {
                assert_eq!(
                    got.len(),
                    rows.len(),
                    "{} case {k}: {field}.{part} row count",
                    fx.name
                );
                assert!(
                    got.iter().all(|r| r.len() == perm.len()),
                    "{} case {k}: {field}.{part} column count",
                    fx.name
                );
                let e = common::rel_err(&got.concat(), &permuted(want, rows, &perm));
                if verbose {
                    eprintln!("{} {k} {field}.{part} {e:e}", fx.name);
                }
                if e.is_nan() || e > TOL {
                    failures.push(format!(
                        "{} case {k}: {field}.{part} relative error {e:e}",
                        fx.name
                    ));
                }
            }
        }
        checked += 1;
    }
    (failures, checked)
}

#[test]
fn forward_derivatives_match_pinocchio() {
    let paths = common::fixtures::paths();
    let mut failures = Vec::new();
    let mut fixtures = 0;
    let mut cases = 0;
    for p in &paths {
        let (f, c) = check_fixture(p);
        failures.extend(f);
        fixtures += usize::from(c > 0);
        cases += c;
    }
    // 21 fixtures (every configuration whose contacts are all xyz) carry the fields
    assert!(
        fixtures >= 20,
        "expected the committed forward-derivative fixtures, found {fixtures} ({cases} cases)"
    );
    assert!(
        failures.is_empty(),
        "{} mismatches:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
