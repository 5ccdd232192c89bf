//! `rbdgen ddp --problem anymal-bounding|anymal-walking|anymal-jumping`:
//! each problem builds on the generated ANYmal from Crocoddyl's warm start
//! (the initial cost Crocoddyl computes for it), runs, keeps the summary
//! line scripts read and writes its files.

use std::process::Command;

#[test]
fn ddp_runs_crocoddyls_anymal_problems() {
    let cases = [
        ("anymal-bounding", "62 nodes", "4.589197e5"),
        ("anymal-walking", "108 nodes", "7.995876e5"),
        ("anymal-jumping", "60 nodes", "1.850905e6"),
    ];
    for (problem, nodes, initial) in cases {
        let out = std::env::temp_dir().join(format!("rbdgen_{problem}_{}", std::process::id()));
        let o = Command::new(env!("CARGO_BIN_EXE_rbdgen"))
            .args([
                "ddp",
                "--problem",
                problem,
                "--mode",
                "none",
                "--max-iterations",
                "2",
                "--quiet",
            ])
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(
            o.status.success(),
            "{problem}: {text}{}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(
            text.contains(nodes) && text.contains(&format!("initial cost {initial}")),
            "{problem}: {text}"
        );
        assert!(
            text.contains("2 iterations,") && text.contains(" s, cost "),
            "{problem}: {text}"
        );
        assert!(
            out.join("trajectory.json").exists(),
            "{problem}: no trajectory"
        );
        let _ = std::fs::remove_dir_all(&out);
    }
}

/// `bench-ddp --problem anymal-bounding --noise-sigmas`: Crocoddyl's noise
/// protocol; a small multiple-shooting start is back at the optimum, and a
/// bad scale is refused naming the option.
#[test]
fn bench_ddp_runs_the_noise_protocol() {
    let out = std::env::temp_dir().join(format!("rbdgen_anymal_noise_{}", std::process::id()));
    let run = |sigmas: &str| {
        Command::new(env!("CARGO_BIN_EXE_rbdgen"))
            .args(["bench-ddp", "--problem", "anymal-bounding"])
            .arg(format!("--noise-sigmas={sigmas}"))
            .args([
                "--runs",
                "1",
                "--iterations",
                "50",
                "--modes",
                "none",
                "--out",
            ])
            .arg(&out)
            .output()
            .unwrap()
    };
    let o = run("-1");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("--noise-sigmas -1"),
        "{err}"
    );
    let o = run("0.1");
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let rows: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("bench_anymal_noise.json")).unwrap(),
    )
    .unwrap();
    let rows = rows.as_array().unwrap();
    assert_eq!(rows.len(), 2, "{text}");
    let multi = rows.iter().find(|r| r["start"] == "multishoot").unwrap();
    assert_eq!(multi["back"], 1, "{text}");
    let _ = std::fs::remove_dir_all(&out);
}
