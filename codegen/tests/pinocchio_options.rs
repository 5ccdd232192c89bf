//! The sidecar options (armature, inertia policy, massless subtrees, coupled
//! mimic joints) against Pinocchio 4.1 (`tests/fixtures/options/*.json`,
//! written by `tests/fixtures/make_option_fixtures.py`): RNEA, the mass
//! matrix and the RNEA derivatives (the analytical recursions in `f64`, and
//! on models of at most 20 coordinates or with coupled mimic joints the
//! generic backend's compiled program: AD), 1e-9 relative (max-norm per
//! field), coordinates matched by name; and the coordinates whose subtree
//! carries no mass. Pinocchio 4.1 has no RNEA derivatives with mimic joints:
//! those fixtures' derivatives are Richardson differences of its RNEA
//! (`"derivatives": "differences"`, agreeing to 1e-8 at two step sizes),
//! compared to 1e-7.

use rbdgen_codegen::algo::{self, Workspace};
use rbdgen_codegen::dynamics::rnea_derivs::{self, WorldWorkspace};
use rbdgen_codegen::{GenericRobot, LoadOptions, Model, SidecarSource, load_with, parse_sidecar};
use rbdgen_runtime::{RneaDerivatives, Robot};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const TOL: f64 = 1e-9;
/// Derivatives against differences of Pinocchio's RNEA.
const DIFF_TOL: f64 = 1e-7;

#[derive(Deserialize)]
struct Fixture {
    name: String,
    urdf: String,
    root: String,
    sidecar: BTreeMap<String, serde_json::Value>,
    #[serde(default)]
    derivatives: Option<String>,
    cases: Vec<Case>,
}

#[derive(Deserialize)]
struct Case {
    input: Input,
    expected: Expected,
}

#[derive(Deserialize)]
struct Input {
    q: BTreeMap<String, f64>,
    v: BTreeMap<String, f64>,
    a: BTreeMap<String, f64>,
}

#[derive(Deserialize)]
struct Expected {
    coords: Vec<String>,
    rnea: Vec<f64>,
    mass_matrix: Vec<Vec<f64>>,
    rnea_dq: Vec<Vec<f64>>,
    rnea_dv: Vec<Vec<f64>>,
    singular: Vec<String>,
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The fixture's options as sidecar TOML.
fn sidecar_toml(fx: &Fixture) -> String {
    let mut s = format!("root = \"{}\"\n", fx.root);
    for (k, v) in &fx.sidecar {
        if let Some(t) = v.as_str() {
            s += &format!("{k} = \"{t}\"\n");
        }
    }
    if let Some(arm) = fx.sidecar.get("armature").and_then(|a| a.as_object()) {
        s += "[armature]\n";
        for (j, x) in arm {
            s += &format!("\"{j}\" = {}\n", x.as_f64().expect("number"));
        }
    }
    s
}

fn model(fx: &Fixture) -> Model {
    let file = repo().join(&fx.urdf);
    let sc = parse_sidecar(&sidecar_toml(fx), Path::new("options.toml"))
        .unwrap_or_else(|e| panic!("{}: {e:?}", fx.name));
    let opts = LoadOptions {
        sidecar: SidecarSource::Parsed(sc),
        ..Default::default()
    };
    load_with(&file, &opts).unwrap_or_else(|e| panic!("{}: {e}", fx.name))
}

fn rel_err(got: &[f64], want: &[f64]) -> f64 {
    assert_eq!(got.len(), want.len());
    let scale = want.iter().fold(1e-300f64, |m, x| m.max(x.abs()));
    got.iter()
        .zip(want)
        .map(|(g, w)| (g - w).abs())
        .fold(0.0, f64::max)
        / scale
}

fn paths() -> Vec<PathBuf> {
    let mut p: Vec<PathBuf> = std::fs::read_dir(repo().join("tests/fixtures/options"))
        .expect("fixtures")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    p.sort();
    p
}

fn check(path: &Path, failures: &mut Vec<String>) {
    let fx: Fixture = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let m = model(&fx);
    let n = m.nv();
    let names: Vec<&str> = (0..n)
        .map(|i| m.coordinate(i).joint_name.as_str())
        .collect();
    let mut generic = (n <= 20 || m.has_mimic()).then(|| GenericRobot::new(m.clone()));
    let dtol = if fx.derivatives.as_deref() == Some("differences") {
        DIFF_TOL
    } else {
        TOL
    };
    for (k, case) in fx.cases.iter().enumerate() {
        let e = &case.expected;
        let index: BTreeMap<&str, usize> = e
            .coords
            .iter()
            .enumerate()
            .map(|(i, c)| (c.as_str(), i))
            .collect();
        assert_eq!(index.len(), n, "{}: coordinate count", fx.name);
        let perm: Vec<usize> = names.iter().map(|c| index[c]).collect();
        let take =
            |d: &BTreeMap<String, f64>| -> Vec<f64> { names.iter().map(|c| d[*c]).collect() };
        let (q, v, a) = (
            take(&case.input.q),
            take(&case.input.v),
            take(&case.input.a),
        );
        // column-major, our order
        let mat = |rows: &[Vec<f64>]| -> Vec<f64> {
            (0..n * n).map(|x| rows[perm[x % n]][perm[x / n]]).collect()
        };
        let mut fail = |field: &str, got: &[f64], want: &[f64]| {
            let err = rel_err(got, want);
            if std::env::var("FIXTURE_VERBOSE").is_ok() {
                eprintln!("{} {k} {field} {err:e}", fx.name);
            }
            let tol = if field.starts_with("rnea_d") {
                dtol
            } else {
                TOL
            };
            if err.is_nan() || err > tol {
                failures.push(format!(
                    "{} case {k}: {field} relative error {err:e}",
                    fx.name
                ));
            }
        };
        let mut ws = Workspace::<f64>::new(&m);
        let mut tau = vec![0.0; n];
        algo::rnea(&m, &mut ws, &q, &v, Some(&a), &mut tau);
        let want_tau: Vec<f64> = perm.iter().map(|&j| e.rnea[j]).collect();
        fail("rnea", &tau, &want_tau);
        let mut h = vec![0.0; n * n];
        algo::crba(&m, &mut ws, &q, &mut h);
        fail("mass_matrix", &h, &mat(&e.mass_matrix));
        if !m.has_mimic() {
            let mut wws = WorldWorkspace::<f64>::new(&m);
            let (mut dq, mut dv) = (vec![0.0; n * n], vec![0.0; n * n]);
            rnea_derivs::rnea_derivatives(&m, &mut wws, &q, &v, &a, &mut dq, &mut dv);
            fail("rnea_dq (analytical)", &dq, &mat(&e.rnea_dq));
            fail("rnea_dv (analytical)", &dv, &mat(&e.rnea_dv));
        }
        if let Some(g) = generic.as_mut() {
            let mut tg = vec![0.0; n];
            g.rnea(&q, &v, &a, &mut tg);
            fail("rnea (generic)", &tg, &want_tau);
            let mut hg = nalgebra::DMatrix::zeros(n, n);
            g.mass_matrix(&q, hg.as_view_mut());
            fail("mass_matrix (generic)", hg.as_slice(), &mat(&e.mass_matrix));
            let (mut gq, mut gv) = (
                nalgebra::DMatrix::zeros(n, n),
                nalgebra::DMatrix::zeros(n, n),
            );
            g.rnea_derivatives(&q, &v, &a, gq.as_view_mut(), gv.as_view_mut());
            fail("rnea_dq (generic)", gq.as_slice(), &mat(&e.rnea_dq));
            fail("rnea_dv (generic)", gv.as_slice(), &mat(&e.rnea_dv));
        }
        let mut singular: Vec<&str> = m.singular.iter().map(|&i| names[i]).collect();
        let mut want: Vec<&str> = e.singular.iter().map(|s| s.as_str()).collect();
        singular.sort();
        want.sort();
        if singular != want {
            failures.push(format!(
                "{} case {k}: massless coordinates {singular:?}, Pinocchio's H: {want:?}",
                fx.name
            ));
        }
    }
}

#[test]
fn option_fixtures_match_pinocchio() {
    let paths = paths();
    assert!(
        paths.len() >= 18,
        "expected the committed fixtures, found {}",
        paths.len()
    );
    let mut failures = Vec::new();
    for p in &paths {
        check(p, &mut failures);
    }
    assert!(
        failures.is_empty(),
        "{} mismatches:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
