//! The generic backend's derivative traits against Pinocchio 4.1 fixtures
//! (tests/fixtures/pinocchio/*.json, written by tests/fixtures/make_fixtures.py):
//!
//! - `rnea_derivatives` vs `rnea_dq` / `rnea_dv` (`pin.computeRNEADerivatives`), 1e-9;
//! - `mrneac_hess` with lambda = pi = 0 vs `rnea_hess_mu` (Pinocchio's
//!   `ComputeRNEASecondOrderDerivatives` contracted with the case's mu), 1e-8;
//! - `mrneac_grad` with lambda = pi = 0: the value vs muᵀ RNEA, `grad.q` / `grad.v`
//!   vs `rnea_dqᵀ mu` / `rnea_dvᵀ mu`, `grad.a` vs `H mu` (from `mass_matrix`),
//!   and `grad.lambda` vs `-Jc mu` (from `contact_jacobian`), 1e-9.
//!
//! Errors are max-norm relative per field; coordinates are matched by name.

mod common;

use nalgebra::DMatrix;
use rbdgen::eval::contacts_of;
use rbdgen_codegen::GenericRobot;
use rbdgen_runtime::{
    MrneacArgs, MrneacDerivatives, MrneacGrad, MrneacHess, RneaDerivatives, Robot,
};
use serde::Deserialize;
use std::collections::BTreeMap;

/// First-order quantities (and gradients).
const TOL1: f64 = 1e-9;
/// Second-order quantities.
const TOL2: f64 = 1e-8;

type Fixture = common::fixtures::Fixture<Expected>;

#[derive(Deserialize)]
struct Expected {
    coords: Vec<String>,
    rnea: Vec<f64>,
    mass_matrix: Vec<Vec<f64>>,
    contact_jacobian: Option<Vec<Vec<f64>>>,
    rnea_dq: Vec<Vec<f64>>,
    rnea_dv: Vec<Vec<f64>>,
    /// Absent for robots where Pinocchio's second-order tensors are known wrong
    /// (make_fixtures.py's `HESS_OMIT`; empty with pin 4.1.0).
    rnea_hess_mu: Option<HessMu>,
}

/// Blocks of the Hessian of `s = muᵀ RNEA(q, v, a)`, rows the first variable.
#[derive(Deserialize)]
struct HessMu {
    qq: Vec<Vec<f64>>,
    qv: Vec<Vec<f64>>,
    vv: Vec<Vec<f64>>,
    qa: Vec<Vec<f64>>,
}

/// `map` in our coordinate order (missing names are 0, as in `rbdgen eval`).
fn ours(robot: &GenericRobot, map: &BTreeMap<String, f64>) -> Vec<f64> {
    for name in map.keys() {
        assert!(
            robot.model().coordinate_index(name).is_some(),
            "fixture names coordinate {name}, which the model does not have"
        );
    }
    (0..robot.nv())
        .map(|i| map.get(robot.coordinate_name(i)).copied().unwrap_or(0.0))
        .collect()
}

/// Row-major entries of `m`.
fn row_major(m: &DMatrix<f64>) -> Vec<f64> {
    (0..m.nrows())
        .flat_map(|i| (0..m.ncols()).map(move |j| m[(i, j)]))
        .collect()
}

/// Row-major entries of the fixture's n × n matrix `m` in our order: entry
/// (i, j) is `m[perm[i]][perm[j]]`.
fn permuted(m: &[Vec<f64>], perm: &[usize]) -> Vec<f64> {
    perm.iter()
        .flat_map(|&pi| perm.iter().map(move |&pj| m[pi][pj]))
        .collect()
}

/// `mᵀ x` for the fixture's row-major matrix `m` (rows × our n, permuted columns).
fn mtv(m: &[Vec<f64>], x: &[f64]) -> Vec<f64> {
    let ncols = m.first().map_or(0, Vec::len);
    (0..ncols)
        .map(|j| m.iter().zip(x).map(|(row, xi)| row[j] * xi).sum())
        .collect()
}

fn check_fixture(path: &std::path::Path, checked_hess: &mut usize) -> Vec<String> {
    let fx: Fixture = common::fixtures::read(path);
    let model = common::fixtures::model(&fx);
    let mut failures = Vec::new();
    let verbose = std::env::var("FIXTURE_VERBOSE").is_ok();
    let mut check = |case: usize, field: &str, got: &[f64], want: &[f64], tol: f64| {
        let e = common::rel_err(got, want);
        if verbose {
            eprintln!("{} {case} {field} {e:e}", fx.name);
        }
        if e.is_nan() || e > tol {
            failures.push(format!(
                "{} case {case}: {field} relative error {e:e} (tolerance {tol:e})",
                fx.name
            ));
        }
    };
    for (k, case) in fx.cases.iter().enumerate() {
        let contacts = contacts_of(&model, &case.input)
            .unwrap_or_else(|e| panic!("{} case {k}: {e}", fx.name));
        let mut robot = GenericRobot::with_contacts(model.clone(), contacts)
            .unwrap_or_else(|e| panic!("{} case {k}: {e}", fx.name));
        let n = robot.nv();
        let m = robot.contact_rows();
        let exp = &case.expected;
        // permutation: our index -> the fixture's (Pinocchio's) index
        let names: Vec<&str> = (0..n).map(|i| robot.coordinate_name(i)).collect();
        let perm = common::fixtures::permutation(&fx.name, &names, &exp.coords);
        let pv = |x: &[f64]| -> Vec<f64> { perm.iter().map(|&j| x[j]).collect() };
        let q = ours(&robot, &case.input.q);
        let v = ours(&robot, &case.input.v);
        let a = ours(&robot, &case.input.a);
        let mu = ours(&robot, &case.input.mu);
        let zeros = vec![0.0; m];

        // RNEA derivatives
        let mut dq = DMatrix::zeros(n, n);
        let mut dv = DMatrix::zeros(n, n);
        robot.rnea_derivatives(&q, &v, &a, dq.as_view_mut(), dv.as_view_mut());
        check(
            k,
            "rnea_dq",
            &row_major(&dq),
            &permuted(&exp.rnea_dq, &perm),
            TOL1,
        );
        check(
            k,
            "rnea_dv",
            &row_major(&dv),
            &permuted(&exp.rnea_dv, &perm),
            TOL1,
        );

        let args = MrneacArgs {
            q: &q,
            v: &v,
            a: &a,
            lambda: &zeros,
            mu: &mu,
            pi: &zeros,
        };

        // mRNEAc gradient at lambda = pi = 0
        let (mut gq, mut gv, mut ga, mut gl) =
            (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; m]);
        let value = robot.mrneac_grad(
            args,
            MrneacGrad {
                q: &mut gq,
                v: &mut gv,
                a: &mut ga,
                lambda: &mut gl,
            },
        );
        let mu_theirs: Vec<f64> = exp.coords.iter().map(|c| case.input.mu[c]).collect();
        let mu_rnea: f64 = exp.rnea.iter().zip(&mu_theirs).map(|(r, m)| r * m).sum();
        check(k, "mrneac_grad value (mu'rnea)", &[value], &[mu_rnea], TOL1);
        check(
            k,
            "mrneac_grad.q (rnea_dq' mu)",
            &gq,
            &pv(&mtv(&exp.rnea_dq, &mu_theirs)),
            TOL1,
        );
        check(
            k,
            "mrneac_grad.v (rnea_dv' mu)",
            &gv,
            &pv(&mtv(&exp.rnea_dv, &mu_theirs)),
            TOL1,
        );
        // H is symmetric, so H mu = H' mu
        check(
            k,
            "mrneac_grad.a (H mu)",
            &ga,
            &pv(&mtv(&exp.mass_matrix, &mu_theirs)),
            TOL1,
        );
        if let Some(jc) = &exp.contact_jacobian {
            let jmu: Vec<f64> = jc
                .iter()
                .map(|row| -row.iter().zip(&mu_theirs).map(|(j, m)| j * m).sum::<f64>())
                .collect();
            check(k, "mrneac_grad.lambda (-Jc mu)", &gl, &jmu, TOL1);
        } else {
            assert_eq!(m, 0, "{}: contact rows but no contact_jacobian", fx.name);
        }

        // mRNEAc Hessian at lambda = pi = 0
        let Some(hm) = &exp.rnea_hess_mu else {
            continue;
        };
        let mut qq = DMatrix::zeros(n, n);
        let mut qv = DMatrix::zeros(n, n);
        let mut vv = DMatrix::zeros(n, n);
        let mut qa = DMatrix::zeros(n, n);
        let mut ql = DMatrix::zeros(n, m);
        robot.mrneac_hess(
            args,
            MrneacHess {
                qq: qq.as_view_mut(),
                qv: qv.as_view_mut(),
                vv: vv.as_view_mut(),
                qa: qa.as_view_mut(),
                qlambda: ql.as_view_mut(),
            },
        );
        for (field, got, want) in [
            ("rnea_hess_mu.qq", &qq, &hm.qq),
            ("rnea_hess_mu.qv", &qv, &hm.qv),
            ("rnea_hess_mu.vv", &vv, &hm.vv),
            ("rnea_hess_mu.qa", &qa, &hm.qa),
        ] {
            check(k, field, &row_major(got), &permuted(want, &perm), TOL2);
        }
        *checked_hess += 1;
    }
    failures
}

#[test]
fn every_fixture_matches_pinocchio_derivatives() {
    let paths = common::fixtures::paths();
    assert!(
        paths.len() >= 12,
        "expected the committed fixtures, found {}",
        paths.len()
    );
    let mut checked_hess = 0;
    let failures: Vec<String> = paths
        .iter()
        .flat_map(|p| check_fixture(p, &mut checked_hess))
        .collect();
    assert!(
        failures.is_empty(),
        "{} mismatches:\n{}",
        failures.len(),
        failures.join("\n")
    );
    assert!(checked_hess > 0, "no fixture has rnea_hess_mu");
}
