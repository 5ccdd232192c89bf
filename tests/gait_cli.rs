//! `rbdgen ddp --robot NAME --gait FILE` end to end with the built binary:
//! a shipped gait file runs and writes its files, broken files and misuse
//! fail with the file, line, key and fix (never a panic, before any
//! output directory is made), and clap refuses `--gait` with `--problem`
//! or without `--robot`. On a small copy of the planar bound, run in a
//! temporary folder: the default output folder is a plain folder of
//! `results/` whatever the file's name, `--max-iterations` wins over the
//! file's `solver.max_iterations`, which wins over 200, and the file's
//! friction coefficient is the run's.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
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
fn the_solo12_trot_runs_and_draws_its_tree() {
    let dir = scratch("trot");
    let d = dir.to_str().unwrap();
    let out = rbdgen(&[
        "ddp",
        "--robot",
        "solo12",
        "--gait",
        "examples/gaits/solo12_trot.toml",
        "--max-iterations",
        "1",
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
        stdout.contains("Solo12 trotting at 0.3 m/s (gait file): 74 nodes (5 phases)"),
        "{stdout}"
    );
    assert!(stdout.contains("physical checks (tolerance"), "{stdout}");
    for f in ["trajectory.json", "convergence.png", "motion.png"] {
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

/// The planar bound of `examples/gaits/planar_bound.toml` with 4 and 3
/// knots per phase (21 nodes), `solver` as its `[solver]` table and `mu`
/// as its friction coefficient.
fn tiny_gait(solver: &str, mu: f64) -> String {
    let text = std::fs::read_to_string("examples/gaits/planar_bound.toml").unwrap();
    let (head, _) = text
        .split_once("[solver]")
        .expect("the example has a [solver] table");
    for key in ["knots = 72", "knots = 50", "mu = 0.7"] {
        assert!(
            head.contains(key),
            "examples/gaits/planar_bound.toml lost `{key}`"
        );
    }
    let head = head
        .replace("knots = 72", "knots = 4")
        .replace("knots = 50", "knots = 3")
        .replace("mu = 0.7", &format!("mu = {mu}"));
    format!("{head}[solver]\n{solver}\n")
}

/// Runs `rbdgen ddp --robot planar_quadruped --gait NAME` (plus `extra`)
/// with the working directory `cwd`, the gait file written there as
/// `name`; fails on a failed run.
fn run_in(cwd: &Path, name: &std::ffi::OsStr, gait: &str, extra: &[&str]) -> String {
    std::fs::create_dir_all(cwd).unwrap();
    std::fs::write(cwd.join(name), gait).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_rbdgen"))
        .args(["ddp", "--robot", "planar_quadruped", "--quiet", "--gait"])
        .arg(name)
        .args(extra)
        .current_dir(cwd)
        .output()
        .expect("the binary runs");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "{name:?}: {stdout} {}",
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

fn entries(dir: &Path) -> BTreeSet<std::ffi::OsString> {
    std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().file_name())
        .collect()
}

fn trajectory(dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("trajectory.json"))
        .unwrap_or_else(|e| panic!("{}/trajectory.json: {e}", dir.display()));
    serde_json::from_str(&text).unwrap()
}

#[test]
fn any_gait_file_name_writes_into_a_plain_folder_of_results() {
    let gait = tiny_gait("max_iterations = 1\nal_updates = 0", 0.7);
    let mut cases: Vec<(std::ffi::OsString, &str)> = vec![
        ("...toml".into(), "gait"),
        ("..toml".into(), "gait"),
        ("a\\..\\b.toml".into(), "a_.._b"),
        (".hidden\n\u{1b}[31m.toml".into(), "hidden___31m"),
    ];
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        let bytes: &[u8] = b"n\xff.toml";
        cases.push((std::ffi::OsStr::from_bytes(bytes).into(), "n_"));
    }
    for (i, (name, folder)) in cases.iter().enumerate() {
        let cwd = scratch(&format!("stem{i}"));
        let stdout = run_in(&cwd, name, &gait, &[]);
        let want = BTreeSet::from([name.clone(), "results".into()]);
        assert_eq!(entries(&cwd), want, "{name:?}: files beside the gait file");
        let results = cwd.join("results");
        assert_eq!(
            entries(&results),
            BTreeSet::from([std::ffi::OsString::from(folder)]),
            "{name:?}: the folders of results/"
        );
        assert!(results.join(folder).join("trajectory.json").is_file());
        assert!(
            stdout.contains(&format!("wrote results/{folder}/trajectory.json")),
            "{name:?}: {stdout}"
        );
        let _ = std::fs::remove_dir_all(&cwd);
    }
}

#[test]
fn max_iterations_comes_from_the_command_line_else_the_file_else_200() {
    let cwd = scratch("iterations");
    // a cost tolerance so large that every solve stops after its first
    // iteration: the cap is read back from trajectory.json
    let cases = [
        (
            "max_iterations = 1\nal_updates = 0",
            &["--max-iterations", "3"][..],
            3,
        ),
        ("max_iterations = 1\nal_updates = 0", &[][..], 1),
        ("al_updates = 0\ncost_tol = 1e6", &[][..], 200),
    ];
    for (i, (solver, extra, want)) in cases.iter().enumerate() {
        let name = format!("iterations{i}.toml");
        let stdout = run_in(&cwd, name.as_ref(), &tiny_gait(solver, 0.7), extra);
        let t = trajectory(&cwd.join(format!("results/iterations{i}")));
        assert_eq!(t["max_iterations"], *want, "{solver:?} {extra:?}: {stdout}");
        let done = t["iterations"].as_array().unwrap().len();
        assert!(done <= *want, "{done} iterations, at most {want}");
        if *want == 1 {
            assert!(
                stdout.contains("reached the iteration limit: 1 iterations"),
                "{stdout}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&cwd);
}

#[test]
fn a_gait_files_own_friction_is_what_its_run_reports() {
    let cwd = scratch("friction");
    let name = "mu.toml";
    run_in(
        &cwd,
        name.as_ref(),
        &tiny_gait("max_iterations = 1\nal_updates = 0", 0.45),
        &[],
    );
    let t = trajectory(&cwd.join("results/mu"));
    assert_eq!(t["friction"], 0.45, "the run's friction coefficient");
    let _ = std::fs::remove_dir_all(&cwd);
}
