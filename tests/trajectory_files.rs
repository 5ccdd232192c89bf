//! `rbdgen ddp`'s files, read back as a user would: `trajectory.json`
//! (format 1) has one entry per node in every per-node array, named
//! columns, the documented nulls; `trajectory.csv` has the same column
//! names as the JSON's flattened groups and one row per node; every figure
//! is a non-empty PNG of plausible size.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rbdgen-traj-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `rbdgen ddp` for `iterations` iterations (the files' shape does not
/// depend on their number) into `dir`.
fn solve(dir: &Path, iterations: &str, extra: &[&str]) {
    let mut args = vec!["ddp", "--max-iterations", iterations, "--quiet", "--out"];
    args.push(dir.to_str().unwrap());
    args.extend_from_slice(extra);
    let out = Command::new(env!("CARGO_BIN_EXE_rbdgen"))
        .args(&args)
        .output()
        .expect("the binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Flattens a JSON group (`{"toe_fr": {"z": [...]}}` under `f`) into
/// `(name, array)` pairs named as the CSV names them (`f.toe_fr.z`).
fn flatten(prefix: &str, v: &Value, out: &mut Vec<(String, Vec<Value>)>) {
    match v {
        Value::Object(m) => {
            for (k, v) in m {
                flatten(&format!("{prefix}.{k}"), v, out);
            }
        }
        Value::Array(a) => out.push((prefix.to_string(), a.clone())),
        other => panic!("{prefix}: not an array or object: {other}"),
    }
}

/// Width and height from a PNG's IHDR chunk (after the signature).
fn png_size(file: &Path) -> (u32, u32) {
    let b = std::fs::read(file).unwrap();
    assert!(
        b.starts_with(b"\x89PNG\r\n\x1a\n"),
        "{}: not a PNG",
        file.display()
    );
    assert_eq!(&b[12..16], b"IHDR", "{}", file.display());
    let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    (be(16), be(20))
}

fn check(dir: &Path, contacts: &[&str], nv: usize, nu: usize) {
    let text = std::fs::read_to_string(dir.join("trajectory.json")).unwrap();
    let t: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(t["format"], 1);
    let n = t["time"].as_array().unwrap().len();
    assert!(n > 10);
    for key in ["phase", "node_kind", "contacts", "feedforward", "feedback"] {
        assert_eq!(t[key].as_array().unwrap().len(), n, "{key}");
    }
    let kinds: Vec<&str> = t["node_kind"]
        .as_array()
        .unwrap()
        .iter()
        .map(|k| k.as_str().unwrap())
        .collect();
    assert_eq!(kinds[n - 1], "terminal");
    assert!(
        kinds[..n - 1]
            .iter()
            .all(|k| *k == "running" || *k == "impact")
    );
    assert!(kinds.contains(&"impact"), "a bound has touchdowns");
    let mut cols = Vec::new();
    for g in ["q", "v", "u", "f", "impulse"] {
        flatten(g, &t[g], &mut cols);
    }
    let count = |p: &str| cols.iter().filter(|c| c.0.starts_with(p)).count();
    assert_eq!((count("q."), count("v."), count("u.")), (nv, nv, nu));
    for c in contacts {
        assert!(count(&format!("f.{c}.")) >= 2, "forces of {c}");
        assert!(count(&format!("impulse.{c}.")) >= 2, "impulses of {c}");
    }
    for (name, col) in &cols {
        assert_eq!(col.len(), n, "{name} is not one entry per node");
        for (k, v) in col.iter().enumerate() {
            let expect_null = match name.split('.').next().unwrap() {
                "u" | "f" => kinds[k] != "running",
                "impulse" => kinds[k] != "impact",
                _ => false,
            };
            assert_eq!(
                v.is_null(),
                expect_null,
                "{name}[{k}] at a {} node",
                kinds[k]
            );
            assert!(
                v.is_null() || v.as_f64().unwrap().is_finite(),
                "{name}[{k}]"
            );
        }
    }
    // an inactive contact has zero force; an active one pushes (f_z > 0 somewhere)
    for c in contacts {
        let fz = &cols.iter().find(|x| x.0 == format!("f.{c}.z")).unwrap().1;
        let active = t["contacts"].as_array().unwrap();
        let mut pushed = false;
        for k in 0..n {
            let on = active[k].as_array().unwrap().iter().any(|a| a == c);
            if let Some(f) = fz[k].as_f64() {
                if !on {
                    assert_eq!(f, 0.0, "{c} is not in contact at node {k}");
                }
                pushed |= on && f > 0.0;
            }
        }
        assert!(pushed, "{c} never pushes");
    }
    // the CSV: the same names, unique, after the node columns; one row per node
    let csv = std::fs::read_to_string(dir.join("trajectory.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(&header[..4], ["time", "phase", "node_kind", "contacts"]);
    // (serde_json's map sorts keys: compare as sets; the file keeps its order)
    let mut names: Vec<&str> = cols.iter().map(|c| c.0.as_str()).collect();
    let mut csv_names = header[4..].to_vec();
    names.sort();
    csv_names.sort();
    assert_eq!(csv_names, names, "CSV header = the JSON's names");
    let mut unique = header.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), header.len(), "column names are unique");
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), n);
    for (k, r) in rows.iter().enumerate() {
        let cells: Vec<&str> = r.split(',').collect();
        assert_eq!(cells.len(), header.len(), "row {k}");
        assert_eq!(cells[2], kinds[k]);
        let time: f64 = cells[0].parse().unwrap();
        // (serde_json parses floats to within an ulp or two)
        let json_time = t["time"][k].as_f64().unwrap();
        assert!(
            (time - json_time).abs() <= 1e-14 * time.abs().max(1.0),
            "row {k}"
        );
    }
    for f in ["joints", "torques", "forces", "convergence", "motion"] {
        let (w, h) = png_size(&dir.join(format!("{f}.png")));
        assert!(w >= 800 && h >= 400, "{f}.png is {w}×{h}");
    }
}

#[test]
fn planar_files_are_rectangular_named_and_drawn() {
    let dir = scratch("planar");
    solve(&dir, "3", &[]);
    check(&dir, &["front_foot", "back_foot"], 7, 4);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn cheetah_files_are_rectangular_named_and_drawn() {
    let dir = scratch("cheetah");
    solve(&dir, "1", &["--problem", "cheetah"]);
    check(&dir, &["toe_fr", "toe_fl", "toe_hr", "toe_hl"], 18, 12);
    let _ = std::fs::remove_dir_all(&dir);
}
