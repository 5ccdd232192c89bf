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
    // a link planted under a run file's name is replaced, never followed
    std::fs::write(dir.join("target.txt"), "keep").unwrap();
    std::os::unix::fs::symlink(dir.join("target.txt"), dir.join("trajectory.csv")).unwrap();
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
    assert_eq!(
        std::fs::read_to_string(dir.join("target.txt")).unwrap(),
        "keep"
    );
    assert!(
        !std::fs::symlink_metadata(dir.join("trajectory.csv"))
            .unwrap()
            .is_symlink()
    );
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".rbdgen-"))
        .collect();
    assert!(left.is_empty(), "temporary files left: {left:?}");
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
    // per-state time and active contacts, the contacts' frames, the ground
    assert_eq!(e["time"], t["time"]);
    assert_eq!(e["active"].as_array().unwrap().len(), q.len());
    assert!(e["ground"].is_number());
    let contacts = e["contacts"].as_array().unwrap();
    assert_eq!(contacts.len(), 4);
    assert!(
        contacts
            .iter()
            .all(|c| c["link"].is_string() && c["point"].is_array())
    );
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
        !out.status.success() && stderr.contains("the run's own trajectory.json"),
        "{stderr}"
    );
    assert!(out.stdout.is_empty() && !own.exists());
}

/// `--export-pinocchio` naming an input of the run (the gait file, by any
/// spelling or through a link) or a file the run writes itself (in `--out`,
/// by any spelling) is refused before anything is written; the file is
/// left as it was and no output folder is created.
#[test]
fn an_export_onto_an_input_or_a_run_file_is_refused() {
    let dir = scratch("inputs");
    let gait = dir.join("g.toml");
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/gaits/cheetah_crocoddyl.toml"
    ))
    .unwrap();
    std::fs::write(&gait, &text).unwrap();
    std::os::unix::fs::symlink(&gait, dir.join("link.json")).unwrap();
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::fs::write(out.join("trajectory.json"), "old").unwrap();
    let d = out.to_str().unwrap();
    for (export, file) in [
        (dir.join("./g.toml"), gait.clone()),
        (dir.join("sub/../g.toml"), gait.clone()),
        (dir.join("link.json"), gait.clone()),
        (out.join("trajectory.json"), out.join("trajectory.json")),
        (
            dir.join("out/../out/trajectory.csv"),
            out.join("trajectory.csv"),
        ),
        (out.join(".rbdgen.lock"), out.join(".rbdgen.lock")),
    ] {
        let before = std::fs::read(&file).ok();
        let e = export.to_str().unwrap();
        let g = gait.to_str().unwrap();
        let args = [
            "ddp",
            "--robot",
            "mini_cheetah",
            "--gait",
            g,
            "--out",
            d,
            "--export-pinocchio",
            e,
        ];
        let o = run(&args, false);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{e}: accepted");
        assert!(
            stderr.contains("--export-pinocchio") && stderr.contains("would overwrite"),
            "{e}: {stderr}"
        );
        assert!(o.stdout.is_empty(), "{e}: a solve ran");
        assert_eq!(
            std::fs::read(&file).ok(),
            before,
            "{e}: {} changed",
            file.display()
        );
    }
    assert_eq!(std::fs::read_to_string(&gait).unwrap(), text);
}

/// A refused export leaves no output folder behind.
#[test]
fn a_refused_export_creates_no_output_folder() {
    let dir = scratch("no-folder");
    let out = dir.join("fresh");
    let file = dir.join("croc.json");
    let (d, f) = (out.to_str().unwrap(), file.to_str().unwrap());
    let o = run(&["ddp", "--out", d, "--export-pinocchio", f], false);
    assert!(!o.status.success());
    assert!(
        !out.exists(),
        "the planar refusal created {}",
        out.display()
    );
}

/// A second run into a folder another run holds is refused naming the
/// folder and the holder, before it solves or writes anything.
#[test]
fn a_held_output_folder_is_refused() {
    let dir = scratch("held");
    let lock = std::fs::OpenOptions::new()
        .create(true)
        .truncate(true)
        .write(true)
        .open(dir.join(".rbdgen.lock"))
        .unwrap();
    lock.lock().unwrap();
    std::fs::write(dir.join(".rbdgen.lock"), "pid 4242").unwrap();
    let d = dir.to_str().unwrap();
    let o = run(
        &["ddp", "--max-iterations", "1", "--quiet", "--out", d],
        false,
    );
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{stderr}");
    assert!(
        stderr.contains("in use by another rbdgen run (pid 4242)") && stderr.contains(d),
        "{stderr}"
    );
    assert!(!dir.join("trajectory.json").exists());
    drop(lock);
}
