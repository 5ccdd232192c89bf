//! `rbdgen ddp --robot NAME --gait FILE` end to end with the built binary:
//! a shipped gait file runs and writes its files, broken files and misuse
//! fail with the file, line, key and fix (never a panic, before any
//! output directory is made), and clap refuses `--gait` with `--problem`
//! or without `--robot`.

use std::path::PathBuf;
use std::process::{Command, Output};

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rbdgen-gait-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn rbdgen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rbdgen"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn failure(args: &[&str]) -> String {
    let out = rbdgen(args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(!out.status.success(), "{args:?} succeeded");
    assert_ne!(out.status.code(), Some(101), "{stderr}");
    stderr
}

#[test]
fn a_shipped_gait_file_runs_and_writes_its_files() {
    let dir = scratch("planar");
    let d = dir.to_str().unwrap();
    let out = rbdgen(&[
        "ddp",
        "--robot",
        "planar_quadruped",
        "--gait",
        "examples/gaits/planar_bound.toml",
        "--max-iterations",
        "2",
        "--quiet",
        "--out",
        d,
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout} {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("(gait file): 319 nodes (5 phases)"),
        "{stdout}"
    );
    assert!(stdout.contains("physical checks (tolerance"), "{stdout}");
    for check in [
        "joint velocities",
        "torques",
        "lowest swing foot above the ground",
    ] {
        assert!(
            stdout.contains(&format!("\n  {check}: ")),
            "{check}: {stdout}"
        );
    }
    for f in [
        "trajectory.json",
        "trajectory.csv",
        "joints.png",
        "convergence.png",
        "motion.png",
        "player.html",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn broken_files_fail_with_file_line_key_and_fix_before_any_output() {
    let dir = scratch("bad");
    let d = dir.to_str().unwrap();
    let e = failure(&[
        "ddp",
        "--robot",
        "planar_quadruped",
        "--gait",
        "tests/fixtures/gait_bad/unknown_contact.toml",
        "--out",
        d,
    ]);
    assert!(
        e.contains("unknown_contact.toml:24: phases[2].contacts: unknown contact `toe_xx`")
            && e.contains("fix:"),
        "{e}"
    );
    let e = failure(&[
        "ddp",
        "--robot",
        "planar_quadruped",
        "--gait",
        "tests/fixtures/gait_bad/typo_phase_key.toml",
        "--out",
        d,
    ]);
    assert!(
        e.contains(":20: phases[1].knot:") && e.contains("did you mean `knots`"),
        "{e}"
    );
    let e = failure(&[
        "ddp",
        "--robot",
        "mini_cheetah",
        "--gait",
        "examples/gaits/planar_bound.toml",
        "--out",
        d,
    ]);
    assert!(
        e.contains("robot: the file is written for `planar_quadruped`"),
        "{e}"
    );
    let e = failure(&[
        "ddp",
        "--robot",
        "no_such",
        "--gait",
        "examples/gaits/planar_bound.toml",
        "--out",
        d,
    ]);
    assert!(
        e.contains("--robot no_such: no such robot") && e.contains("solo12"),
        "{e}"
    );
    assert!(
        !dir.exists(),
        "an output directory was made for a failing run"
    );
}

#[test]
fn clap_refuses_gait_with_problem_or_without_robot() {
    let e = failure(&[
        "ddp",
        "--problem",
        "cheetah",
        "--robot",
        "solo12",
        "--gait",
        "x.toml",
    ]);
    assert!(e.contains("cannot be used with"), "{e}");
    let e = failure(&["ddp", "--gait", "examples/gaits/planar_bound.toml"]);
    assert!(e.contains("--robot"), "{e}");
    let e = failure(&["ddp", "--robot", "solo12"]);
    assert!(e.contains("--gait"), "{e}");
}
