//! `rbdgen ddp --export-pinocchio FILE.json` end to end: the file is written
//! whatever happens to standard output, in Pinocchio's free-flyer shape
//! (unit quaternions, empty controls exactly at impacts, finite numbers);
//! a planar root and an unwritable file are refused before any optimization.

use serde_json::Value;
use std::path::PathBuf;
use std::process::{Command, Output, Stdio};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rbdgen-export-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(args: &[&str], close_stdout: bool) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_rbdgen"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    if close_stdout {
        drop(child.stdout.take());
    }
    child.wait_with_output().expect("the binary ends")
}

#[test]
fn a_floating_root_exports_pinocchio_states_even_with_a_closed_stdout() {
    let dir = scratch("floating");
    let file = dir.join("sub").join("croc.json");
    let (d, f) = (dir.to_str().unwrap(), file.to_str().unwrap());
    let args = [
        "ddp",
        "--problem",
        "cheetah-crocoddyl",
        "--max-iterations",
        "1",
        "--quiet",
        "--out",
        d,
        "--export-pinocchio",
        f,
    ];
    let out = run(&args, true);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    let e: Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
    let t: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("trajectory.json")).unwrap())
            .unwrap();
    let (q, v, u, nodes) = (
        e["q"].as_array().unwrap(),
        e["v"].as_array().unwrap(),
        e["u"].as_array().unwrap(),
        e["nodes"].as_array().unwrap(),
    );
    assert_eq!(q.len(), t["time"].as_array().unwrap().len());
    assert_eq!((v.len(), u.len()), (q.len(), nodes.len()));
    // the Mini Cheetah's joints are continuous: Pinocchio stores cos, sin
    assert_eq!(e["names"]["q"].as_array().unwrap().len(), 7 + 2 * 12);
    assert_eq!(e["names"]["q"][6], "root_joint.qw");
    assert_eq!(e["names"]["q"][8], "torso_to_abduct_fl_j.sin");
    for (k, qk) in q.iter().enumerate() {
        let qk: Vec<f64> = qk
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!((qk.len(), v[k].as_array().unwrap().len()), (31, 18));
        for (what, pair) in [("quaternion", &qk[3..7]), ("cos, sin", &qk[7..9])] {
            let n: f64 = pair.iter().map(|c| c * c).sum();
            assert!((n - 1.0).abs() < 1e-12, "node {k}: |{what}|² = {n}");
        }
    }
    let impacts = nodes.iter().filter(|n| *n == "impact").count();
    assert_eq!(impacts, 2, "Crocoddyl's phases have two touchdowns");
    for (k, kind) in nodes.iter().enumerate() {
        let len = u[k].as_array().unwrap().len();
        assert_eq!(
            len,
            if kind == "impact" { 0 } else { 12 },
            "node {k} ({kind})"
        );
    }
}

#[test]
fn a_planar_root_is_refused_before_optimizing() {
    let dir = scratch("planar");
    let file = dir.join("croc.json");
    let (d, f) = (dir.to_str().unwrap(), file.to_str().unwrap());
    let out = run(&["ddp", "--out", d, "--export-pinocchio", f], false);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("planar root") && stderr.contains("--export-pinocchio"),
        "{stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(
        out.stdout.is_empty(),
        "no optimization ran: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(!file.exists());
}

#[test]
fn an_unwritable_export_file_is_refused_before_optimizing() {
    let dir = scratch("unwritable");
    let blocker = dir.join("a_file");
    std::fs::write(&blocker, "").unwrap();
    let file = blocker.join("croc.json");
    let (d, f) = (dir.to_str().unwrap(), file.to_str().unwrap());
    let out = run(
        &[
            "ddp",
            "--problem",
            "cheetah",
            "--out",
            d,
            "--export-pinocchio",
            f,
        ],
        false,
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(stderr.contains("croc.json"), "{stderr}");
    assert!(
        out.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    // nor may the export overwrite one of the command's own files
    let own = dir.join("trajectory.json");
    let out = run(
        &[
            "ddp",
            "--out",
            d,
            "--export-pinocchio",
            own.to_str().unwrap(),
        ],
        false,
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("itself"),
        "{stderr}"
    );
    assert!(out.stdout.is_empty() && !own.exists());
}
