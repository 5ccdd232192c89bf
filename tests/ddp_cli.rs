//! `rbdgen ddp` and `rbdgen bench-ddp` end to end: a closed standard output
//! (`| head -1`) neither panics nor loses the files, an unwritable output
//! directory is refused before any optimization, counts that would print
//! NaN are refused, and `--help` lists the enumerated values.

use std::path::PathBuf;
use std::process::{Command, Output, Stdio};

/// A fresh scratch directory for one test.
fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rbdgen-ddp-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn rbdgen(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rbdgen"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// Runs the binary with its standard output a pipe whose reading end is
/// closed at once (what `| head -1` does after one line).
fn with_closed_stdout(args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_rbdgen"))
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    drop(child.stdout.take());
    child.wait_with_output().expect("the binary ends")
}

fn assert_quiet_success(what: &str, out: &Output) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{what}: {stderr}");
    assert_ne!(out.status.code(), Some(101), "{what}: {stderr}");
    assert!(out.status.success(), "{what}: {:?} {stderr}", out.status);
}

#[test]
fn ddp_with_a_closed_stdout_writes_its_files_and_ends_quietly() {
    for (name, extra) in [
        ("table", &[][..]),
        ("quiet", &["--quiet"][..]),
        ("tensor", &["--mode", "tensor"][..]),
    ] {
        let dir = scratch(&format!("pipe-{name}"));
        let d = dir.to_str().unwrap();
        let mut args = vec!["ddp", "--max-iterations", "2", "--out", d];
        args.extend_from_slice(extra);
        let out = with_closed_stdout(&args);
        assert_quiet_success(name, &out);
        for f in [
            "trajectory.json",
            "trajectory.csv",
            "joints.png",
            "torques.png",
            "forces.png",
            "convergence.png",
            "motion.png",
        ] {
            assert!(dir.join(f).is_file(), "{name}: {f} not written");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn bench_ddp_with_a_closed_stdout_writes_its_files_and_ends_quietly() {
    let dir = scratch("pipe-bench");
    let d = dir.to_str().unwrap();
    let args = [
        "bench-ddp",
        "--runs",
        "1",
        "--iterations",
        "1",
        "--modes",
        "none",
        "--out",
        d,
    ];
    let out = with_closed_stdout(&args);
    assert_quiet_success("bench-ddp", &out);
    assert!(dir.join("bench_ddp.json").is_file());
    let png = std::fs::read(dir.join("bench_ddp.png")).unwrap();
    assert!(
        png.starts_with(b"\x89PNG\r\n\x1a\n"),
        "bench_ddp.png is not a PNG"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn counts_that_cannot_give_a_result_are_refused() {
    let dir = scratch("counts");
    let d = dir.to_str().unwrap();
    for (option, args) in [
        ("--runs", vec!["bench-ddp", "--runs", "0", "--out", d]),
        (
            "--iterations",
            vec!["bench-ddp", "--iterations", "0", "--out", d],
        ),
        (
            "--reps",
            vec![
                "bench-ddp",
                "--problem",
                "cheetah-crocoddyl",
                "--reps",
                "0",
                "--out",
                d,
            ],
        ),
    ] {
        let out = rbdgen(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(!out.status.success(), "{option} 0 accepted: {stdout}");
        assert!(stderr.contains(option), "{option}: {stderr}");
        assert!(!stdout.contains("NaN"), "{option}: {stdout}");
        assert!(!stderr.contains("panicked"), "{option}: {stderr}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_unwritable_output_directory_is_refused_before_optimizing() {
    let dir = scratch("unwritable");
    // a file where a directory should be: no user (root included) can
    // create the output directory under it
    let blocker = dir.join("not-a-directory");
    std::fs::write(&blocker, "").unwrap();
    let out_dir = blocker.join("out");
    let o = out_dir.to_str().unwrap();
    for args in [
        vec!["ddp", "--max-iterations", "2", "--out", o],
        vec!["bench-ddp", "--runs", "1", "--iterations", "1", "--out", o],
    ] {
        let out = rbdgen(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(!out.status.success(), "{args:?}: {stdout}");
        assert!(
            stderr.contains("not-a-directory") && stderr.contains("--out"),
            "{args:?}: {stderr}"
        );
        // nothing was optimized: no table, no nominal
        assert!(
            stdout.trim().is_empty(),
            "{args:?} optimized first: {stdout}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn help_lists_the_enumerated_values() {
    let out = rbdgen(&["ddp", "--help"]);
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success());
    assert!(
        help.contains("possible values") || help.contains("Possible values"),
        "{help}"
    );
    for v in ["planar", "cheetah-crocoddyl", "mrneac", "tensor", "none"] {
        assert!(help.contains(v), "{v}: {help}");
    }
    let out = rbdgen(&["bench-ddp", "--help"]);
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(
        help.contains("possible values") || help.contains("Possible values"),
        "{help}"
    );
    // a wrong value is refused with the list
    let out = rbdgen(&["ddp", "--mode", "cubic"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(
        stderr.contains("mrneac") && stderr.contains("tensor"),
        "{stderr}"
    );
    // iLQR's other name still works
    let dir = scratch("ilqr");
    let d = dir.to_str().unwrap();
    let out = rbdgen(&[
        "ddp",
        "--mode",
        "ilqr",
        "--max-iterations",
        "0",
        "--quiet",
        "--out",
        d,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_ddp_prints_no_nan_when_no_run_converges() {
    // one iteration per run: no run converges, so there is no median
    // iteration count (main printed `NaN` for it and exited 0)
    let dir = scratch("no-nan");
    let d = dir.to_str().unwrap();
    let args = [
        "bench-ddp",
        "--runs",
        "1",
        "--iterations",
        "1",
        "--modes",
        "mrneac,none",
        "--out",
        d,
    ];
    let out = rbdgen(&args);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("summary"), "{stdout}");
    for bad in ["NaN", "inf"] {
        assert!(!stdout.contains(bad), "{bad} printed:\n{stdout}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_huge_iteration_limit_is_a_limit_not_an_allocation() {
    // main reserved room for every possible iteration up front and
    // aborted on the allocation; the solve stops at convergence anyway
    let dir = scratch("huge");
    let d = dir.to_str().unwrap();
    let out = rbdgen(&[
        "ddp",
        "--max-iterations",
        "100000000000",
        "--quiet",
        "--out",
        d,
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(
        !stderr.contains("panicked") && !stderr.contains("memory allocation"),
        "{stderr}"
    );
    assert!(dir.join("trajectory.json").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn replot_bench_redraws_the_saved_figure_and_names_a_bad_file() {
    let dir = scratch("replot");
    let d = dir.to_str().unwrap();
    let bench = [
        "bench-ddp",
        "--runs",
        "2",
        "--iterations",
        "1",
        "--modes",
        "none,mrneac",
        "--out",
        d,
    ];
    assert_quiet_success("bench-ddp", &rbdgen(&bench));
    let png = dir.join("bench_ddp.png");
    let drawn = std::fs::read(&png).unwrap();
    std::fs::remove_file(&png).unwrap();
    let out = rbdgen(&["replot-bench", d]);
    assert_quiet_success("replot-bench", &out);
    assert!(String::from_utf8_lossy(&out.stdout).contains("bench_ddp.png"));
    assert!(
        std::fs::read(&png).unwrap() == drawn,
        "the redrawn figure differs from bench-ddp's"
    );
    let json = dir.join("bench_ddp.json");
    for (text, expect) in [
        ("[]", "no runs in it"),
        ("{\"mode\": 1}", "not a bench-ddp result"),
        (
            "[{\"mode\": \"none\", \"seconds\": null, \"iterations\": 1}]",
            "not a bench-ddp result",
        ),
    ] {
        std::fs::write(&json, text).unwrap();
        let out = rbdgen(&["replot-bench", d]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{text}: {stderr}");
        assert!(
            stderr.contains(&json.display().to_string()) && stderr.contains(expect),
            "{text}: {stderr}"
        );
        assert!(stderr.contains("rbdgen bench-ddp --out DIR"), "{stderr}");
    }
    std::fs::remove_file(&json).unwrap();
    let stderr = String::from_utf8_lossy(&rbdgen(&["replot-bench", d]).stderr).into_owned();
    assert!(stderr.contains("bench_ddp.json"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}
