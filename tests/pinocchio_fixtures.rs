//! Every field of `rbdgen eval` against Pinocchio 4.1 fixtures
//! (tests/fixtures/pinocchio/*.json, written by tests/fixtures/make_fixtures.py),
//! to 1e-9 relative (max-norm per field), coordinates matched by name.

mod common;

use rbdgen::eval::evaluate;
use serde::Deserialize;

const TOL: f64 = 1e-9;

type Fixture = common::fixtures::Fixture<Expected>;

#[derive(Deserialize)]
struct Expected {
    coords: Vec<String>,
    total_mass: f64,
    rnea: Vec<f64>,
    mass_matrix: Vec<Vec<f64>>,
    contact_jacobian: Option<Vec<Vec<f64>>>,
    contact_drift: Option<Vec<f64>>,
    mrneac: f64,
    forward: ExpectedForward,
}

#[derive(Deserialize)]
struct ExpectedForward {
    qdd: Vec<f64>,
    #[serde(default)]
    lambda: Vec<f64>,
}

fn check_fixture(path: &std::path::Path) -> Vec<String> {
    let fx: Fixture = common::fixtures::read(path);
    let model = common::fixtures::model(&fx);
    let mut failures = Vec::new();
    let mut check = |case: usize, field: &str, got: &[f64], want: &[f64]| {
        let e = common::rel_err(got, want);
        if std::env::var("FIXTURE_VERBOSE").is_ok() {
            eprintln!("{} {case} {field} {e:e}", fx.name);
        }
        if e.is_nan() || e > TOL {
            failures.push(format!(
                "{} case {case}: {field} relative error {e:e}",
                fx.name
            ));
        }
    };
    for (k, case) in fx.cases.iter().enumerate() {
        let out =
            evaluate(&model, &case.input).unwrap_or_else(|e| panic!("{} case {k}: {e}", fx.name));
        // permutation: ours index -> Pinocchio's index
        let perm = common::fixtures::permutation(&fx.name, &out.coords, &case.expected.coords);
        let n = perm.len();
        let pv = |v: &[f64]| -> Vec<f64> { perm.iter().map(|&j| v[j]).collect() };
        check(
            k,
            "total_mass",
            &[model.total_mass()],
            &[case.expected.total_mass],
        );
        check(k, "rnea", &out.rnea, &pv(&case.expected.rnea));
        let h_got: Vec<f64> = out.mass_matrix.concat();
        let h_want: Vec<f64> = (0..n)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| case.expected.mass_matrix[perm[i]][perm[j]])
            .collect();
        check(k, "mass_matrix", &h_got, &h_want);
        if let Some(jw) = &case.expected.contact_jacobian {
            let jg = out
                .contact_jacobian
                .as_ref()
                .expect("contact_jacobian present");
            let got: Vec<f64> = jg.concat();
            let want: Vec<f64> = jw.iter().flat_map(|row| pv(row)).collect();
            check(k, "contact_jacobian", &got, &want);
            check(
                k,
                "contact_drift",
                out.contact_drift.as_ref().unwrap(),
                case.expected.contact_drift.as_ref().unwrap(),
            );
        }
        check(k, "mrneac", &[out.mrneac], &[case.expected.mrneac]);
        let forward = out.forward.as_ref().expect("forward present");
        check(
            k,
            "forward.qdd",
            &forward.qdd,
            &pv(&case.expected.forward.qdd),
        );
        check(
            k,
            "forward.lambda",
            &forward.lambda,
            &case.expected.forward.lambda,
        );
    }
    failures
}

#[test]
fn every_fixture_matches_pinocchio() {
    let paths = common::fixtures::paths();
    assert!(
        paths.len() >= 12,
        "expected the committed fixtures, found {}",
        paths.len()
    );
    let failures: Vec<String> = paths.iter().flat_map(|p| check_fixture(p)).collect();
    assert!(
        failures.is_empty(),
        "{} mismatches:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
