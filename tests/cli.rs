//! The `rbdgen` binary end to end: `info` (a URDF or `--robot`), `eval`
//! (against the library and a Pinocchio fixture), `pendubot`, `bench`, and
//! their errors.

mod common;

use serde_json::Value;
use std::process::Command;

fn rbdgen(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_rbdgen"))
        .args(args)
        .current_dir(common::root())
        .output()
        .expect("run rbdgen")
}

fn stdout(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn info_lists_coordinates_masses_and_contacts() {
    let o = rbdgen(&["info", "models/planar_quadruped.urdf"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = stdout(&o);
    for needle in [
        "root       planar",
        "coords     7",
        "total mass 8.252000",
        "root_ry",
        "front_knee",
        "front_foot",
        "xz",
    ] {
        assert!(s.contains(needle), "info output lacks {needle:?}:\n{s}");
    }
}

#[test]
fn eval_cli_matches_a_pinocchio_fixture() {
    // the first case of the Mini Cheetah fixture, fed through the binary
    let fx: Value = serde_json::from_str(
        &std::fs::read_to_string(common::repo(
            "tests/fixtures/pinocchio/model_mini_cheetah.json",
        ))
        .unwrap(),
    )
    .unwrap();
    let case = &fx["cases"][0];
    let input = std::env::temp_dir().join(format!("rbdgen-cli-{}.json", std::process::id()));
    std::fs::write(&input, case["input"].to_string()).unwrap();
    let o = rbdgen(&[
        "eval",
        "models/mini_cheetah.urdf",
        "--input",
        input.to_str().unwrap(),
    ]);
    std::fs::remove_file(&input).ok();
    assert!(o.status.success(), "{}", stderr(&o));
    let out: Value = serde_json::from_str(&stdout(&o)).expect("eval prints one JSON object");
    let ours: Vec<&str> = out["coords"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap())
        .collect();
    let theirs: Vec<&str> = case["expected"]["coords"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c.as_str().unwrap())
        .collect();
    let perm: Vec<usize> = ours
        .iter()
        .map(|c| theirs.iter().position(|t| t == c).unwrap())
        .collect();
    let num = |v: &Value| v.as_f64().unwrap();
    let got: Vec<f64> = out["rnea"].as_array().unwrap().iter().map(num).collect();
    let want: Vec<f64> = perm
        .iter()
        .map(|&j| num(&case["expected"]["rnea"][j]))
        .collect();
    assert!(
        common::rel_err(&got, &want) < 1e-9,
        "rnea {got:?} vs {want:?}"
    );
    let m = num(&out["mrneac"]);
    let mw = num(&case["expected"]["mrneac"]);
    assert!(
        (m - mw).abs() <= 1e-9 * mw.abs().max(1.0),
        "mrneac {m} vs {mw}"
    );
    for key in [
        "mass_matrix",
        "contact_jacobian",
        "contact_drift",
        "forward",
    ] {
        assert!(out.get(key).is_some(), "eval output lacks {key}");
    }
}

#[test]
fn eval_reads_standard_input_and_defaults_to_sidecar_contacts() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_rbdgen"))
        .args(["eval", "models/planar_quadruped.urdf", "--input", "-"])
        .current_dir(common::root())
        .stdin(std::process::Stdio::piped())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    use std::io::Write;
    child
        .stdin
        .take()
        .unwrap()
        .write_all(
            br#"{"q": {"front_hip": 0.8, "front_knee": -1.4, "back_hip": 0.7, "back_knee": -1.3}}"#,
        )
        .unwrap();
    let o = child.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let out: Value = serde_json::from_str(&stdout(&o)).unwrap();
    // sidecar: two feet, axes xz -> 4 rows
    assert_eq!(out["contact_jacobian"].as_array().unwrap().len(), 4);
    assert_eq!(out["forward"]["lambda"].as_array().unwrap().len(), 4);
}

#[test]
fn eval_rejects_unknown_coordinates_and_wrong_lengths() {
    let dir = std::env::temp_dir();
    let bad = dir.join(format!("rbdgen-cli-bad-{}.json", std::process::id()));
    std::fs::write(&bad, r#"{"q": {"front_hipp": 1.0}}"#).unwrap();
    let o = rbdgen(&[
        "eval",
        "models/planar_quadruped.urdf",
        "--input",
        bad.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("front_hipp") && e.contains("front_hip,") && e.contains(bad.to_str().unwrap()),
        "{e}"
    );

    std::fs::write(&bad, r#"{"lambda": [1.0, 2.0]}"#).unwrap();
    let o = rbdgen(&[
        "eval",
        "models/planar_quadruped.urdf",
        "--input",
        bad.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("\"lambda\" has 2 entries but the contacts have 4 rows"),
        "{}",
        stderr(&o)
    );

    std::fs::write(&bad, r#"{"contacts": [{"link": "no_such_link"}]}"#).unwrap();
    let o = rbdgen(&[
        "eval",
        "models/planar_quadruped.urdf",
        "--input",
        bad.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("no_such_link"), "{}", stderr(&o));

    std::fs::write(&bad, r#"{"q": {"front_hip": "one"}}"#).unwrap();
    let o = rbdgen(&[
        "eval",
        "models/planar_quadruped.urdf",
        "--input",
        bad.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("not a valid state"), "{}", stderr(&o));
    std::fs::remove_file(&bad).ok();

    let o = rbdgen(&[
        "eval",
        "models/planar_quadruped.urdf",
        "--input",
        "/nonexistent/state.json",
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("/nonexistent/state.json"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn root_override_changes_the_coordinates() {
    let o = rbdgen(&["info", "models/planar_quadruped.urdf", "--root", "floating"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("coords     10"), "{}", stdout(&o));
    let o = rbdgen(&[
        "info",
        "models/planar_quadruped.urdf",
        "--root",
        "spherical",
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("possible values: fixed, planar, floating"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn info_robot_prints_the_shipped_model_as_its_urdf_does() {
    for json in [false, true] {
        let flag: &[&str] = if json { &["--json"] } else { &[] };
        let by_name = rbdgen(&[&["info", "--robot", "mini_cheetah"][..], flag].concat());
        assert!(by_name.status.success(), "{}", stderr(&by_name));
        let by_file = rbdgen(&[&["info", "models/mini_cheetah.urdf"][..], flag].concat());
        assert!(by_file.status.success(), "{}", stderr(&by_file));
        assert_eq!(stdout(&by_name), stdout(&by_file), "--json {json}");
        assert!(stdout(&by_name).contains("mini_cheetah"));
    }
    let o = rbdgen(&["info", "--robot", "no_such"]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("--robot no_such: no such robot") && e.contains("planar_quadruped"),
        "{e}"
    );
    assert!(!e.contains("panicked"), "{e}");
    let o = rbdgen(&["info", "--robot", "ur5", "models/ur5.urdf"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("cannot be used with"), "{}", stderr(&o));
}

#[test]
fn pendubot_command_writes_loadable_models() {
    let dir = std::env::temp_dir().join(format!("rbdgen-pendubot-{}", std::process::id()));
    let o = rbdgen(&["pendubot", "7", "--out-dir", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let model =
        rbdgen_codegen::load(dir.join("pendubot_7.urdf")).expect("the written pendubot loads");
    assert_eq!(model.nv(), 7);
    assert_eq!(model.root, rbdgen_runtime::RootKind::Fixed);
    assert_eq!(
        model.bodies.iter().filter(|b| b.actuated).count(),
        1,
        "only joint_1 is actuated"
    );
    assert_eq!(model.contacts.len(), 1);
    assert_eq!(model.contacts[0].axes.count(), 2);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn broken_urdf_reports_file_and_element() {
    let dir = std::env::temp_dir().join(format!("rbdgen-broken-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("r.urdf");
    std::fs::write(
        &f,
        "<robot name=\"r\">\n<link name=\"a\"/>\n<joint name=\"j\" type=\"revolute\">\n<parent link=\"a\"/><child link=\"b\"/>\n</joint>\n</robot>\n",
    )
    .unwrap();
    let o = rbdgen(&["info", f.to_str().unwrap()]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains(&format!("{}:3", f.display())) && e.contains("joint 'j'") && e.contains("'b'"),
        "{e}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Every number in `a` and `b`, flattened in document order.
fn numbers(v: &Value, out: &mut Vec<f64>) {
    match v {
        Value::Number(n) => out.push(n.as_f64().unwrap()),
        Value::Array(a) => a.iter().for_each(|x| numbers(x, out)),
        Value::Object(o) => o.values().for_each(|x| numbers(x, out)),
        _ => {}
    }
}

#[test]
fn eval_with_a_generated_robot_matches_the_generic_backend() {
    let input = "examples/states/mini_cheetah.json";
    let generic = rbdgen(&["eval", "models/mini_cheetah.urdf", "--input", input]);
    let generated = rbdgen(&["eval", "--robot", "mini_cheetah", "--input", input]);
    assert!(generic.status.success(), "{}", stderr(&generic));
    assert!(generated.status.success(), "{}", stderr(&generated));
    let (a, b): (Value, Value) = (
        serde_json::from_str(&stdout(&generic)).unwrap(),
        serde_json::from_str(&stdout(&generated)).unwrap(),
    );
    for key in [
        "rnea_dq",
        "rnea_dv",
        "mrneac_grad",
        "mrneac_hess",
        "contact_jacobian",
        "forward",
    ] {
        assert!(a.get(key).is_some(), "eval output lacks {key}");
    }
    let (mut x, mut y) = (Vec::new(), Vec::new());
    numbers(&a, &mut x);
    numbers(&b, &mut y);
    assert_eq!(x.len(), y.len());
    let err = common::rel_err(&y, &x);
    assert!(err < 1e-11, "generated vs generic eval differ by {err:e}");
}

#[test]
fn eval_with_a_generated_robot_rejects_contacts_it_was_not_compiled_for() {
    let input = std::env::temp_dir().join(format!("rbdgen-cli-sub-{}.json", std::process::id()));
    // a subset of the sidecar's contacts is fine; another point is not
    std::fs::write(
        &input,
        r#"{"q": {}, "contacts": [{"link": "front_shank", "point": [0, 0, -0.195], "axes": "z"}]}"#,
    )
    .unwrap();
    let o = rbdgen(&[
        "eval",
        "--robot",
        "planar_quadruped",
        "--input",
        input.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["contact_jacobian"].as_array().unwrap().len(), 1);
    std::fs::write(
        &input,
        r#"{"q": {}, "contacts": [{"link": "front_shank", "point": [0, 0, 0], "axes": "xz"}]}"#,
    )
    .unwrap();
    let o = rbdgen(&[
        "eval",
        "--robot",
        "planar_quadruped",
        "--input",
        input.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("front_shank") && e.contains("compiled contacts"),
        "{e}"
    );
    let o = rbdgen(&[
        "eval",
        "--robot",
        "no_such_robot",
        "--input",
        input.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("mini_cheetah"), "{}", stderr(&o));
    let _ = std::fs::remove_file(&input);
}

#[test]
fn gen_prints_the_module_with_operation_counts() {
    let o = rbdgen(&["gen", "models/pendubot_4.urdf"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let src = stdout(&o);
    assert!(src.contains("pub struct Pendubot4") && src.contains("impl MrneacDerivatives for"));
    assert!(src.contains("pub const JOINT_1: usize = 0;"));
    let summary = stderr(&o);
    assert!(
        summary.contains("mrneac_hess") && summary.contains("ops"),
        "{summary}"
    );
}

#[test]
fn gen_functions_compiles_a_subset_and_names_valid_and_missing_functions() {
    let o = rbdgen(&[
        "gen",
        "models/pendubot_4.urdf",
        "--functions",
        "rnea,rnea_derivatives",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let src = stdout(&o);
    assert!(src.contains("impl rbdgen_runtime::RneaDerivatives for"));
    assert!(!src.contains("mod mrneac_hess_impl") && !src.contains("impl MrneacDerivatives"));
    let summary = stderr(&o);
    assert!(
        summary.contains("not emitted: mrneac_grad, mrneac_hess,")
            && !summary.contains("  mrneac_hess "),
        "{summary}"
    );
    let o = rbdgen(&[
        "gen",
        "models/pendubot_4.urdf",
        "--functions",
        "rnea,hessian",
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("unknown function 'hessian'; valid: rnea, bias,") && e.contains("task_hess"),
        "{e}"
    );
    let o = rbdgen(&[
        "gen",
        "models/pendubot_4.urdf",
        "--functions",
        "impact_hess",
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(
        e.contains("impact_hess of trait ResidualDerivatives needs rnea_derivatives,"),
        "{e}"
    );
}

#[test]
fn bench_json_has_every_function_for_both_backends() {
    let o = rbdgen(&[
        "bench",
        "--robot",
        "pendubot_4",
        "--json",
        "--samples",
        "3",
        "--sample-ms",
        "1",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["robot"], "pendubot_4");
    let results = v["results"].as_array().unwrap();
    assert_eq!(results.len(), 2 * rbdgen::bench::FUNCTIONS.len());
    for r in results {
        assert!(r["ns"].as_f64().unwrap() > 0.0);
        assert!(["generated", "generic"].contains(&r["backend"].as_str().unwrap()));
    }
}

#[test]
fn eval_reports_contact_partials_and_rejects_a_bad_gamma() {
    let input = std::env::temp_dir().join(format!("rbdgen-cli-gamma-{}.json", std::process::id()));
    std::fs::write(
        &input,
        r#"{"q": {"front_knee": 0.4}, "tau": {"back_hip": 1.0},
            "gamma": {"qdd": {"root_z": 1.0}, "lambda": [0.1, 0.0, 0.0, 0.2]}}"#,
    )
    .unwrap();
    let o = rbdgen(&[
        "eval",
        "--robot",
        "planar_quadruped",
        "--input",
        input.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_str(&stdout(&o)).unwrap();
    assert_eq!(v["forward_dq"]["qdd"].as_array().unwrap().len(), 7);
    assert_eq!(v["forward_dq"]["lambda"].as_array().unwrap().len(), 4);
    assert_eq!(v["forward_hess"]["qtau"].as_array().unwrap().len(), 7);
    assert_eq!(v["impact"]["v_plus"].as_array().unwrap().len(), 7);
    std::fs::write(&input, r#"{"gamma": {"lambda": [0.1, 0.0]}}"#).unwrap();
    let o = rbdgen(&[
        "eval",
        "models/planar_quadruped.urdf",
        "--input",
        input.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    let e = stderr(&o);
    assert!(e.contains("gamma.lambda") && e.contains("4"), "{e}");
    let _ = std::fs::remove_file(&input);
}
