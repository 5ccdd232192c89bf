//! Bad input is a first-class case, as data: every broken URDF or sidecar
//! under `tests/fixtures/bad/` sits beside `NAME.expected`, the exact message
//! the loader must produce (paths relative to the repository). One test walks
//! the folder; `RBDGEN_BLESS=1 cargo test --test bad_input` rewrites the
//! expectations after an intended change (review the diff).
//!
//! Cases: `NAME.urdf` is loaded with `NAME.toml` beside it when there is one;
//! a `NAME.toml` without a `NAME.urdf` is a broken sidecar, loaded with the
//! valid `sidecar_base.urdf`. A case that loads expects `ok: ...`, a summary
//! of the model, then its load warnings. What cannot be a file stays a test here: missing files,
//! numeric tolerance boundaries, and the no-panic mutation test over real
//! URDFs (huge generated inputs are in `loader_errors.rs`).

mod common;

use rbdgen_codegen::algo::{Workspace, crba};
use rbdgen_codegen::{
    DiagnosticKind, LoadOptions, MimicPolicy, Model, Sidecar, SidecarSource, load, load_str,
    load_with, parse_sidecar,
};
use rbdgen_runtime::RootKind;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

// ---------------------------------------------------------------- the walker

/// A file under `tests/fixtures/bad/`.
fn bad(name: &str) -> PathBuf {
    common::repo("tests/fixtures/bad").join(name)
}

/// The sidecar-less URDF the broken sidecars are tried on.
const SIDECAR_BASE: &str = "sidecar_base.urdf";

/// What loading one case gives: the error message, or a model summary, with
/// every path shown relative to the repository root (machine-independent).
fn outcome(case: &Path) -> String {
    let dir = case.parent().expect("a case is in a folder");
    let result = if case.extension().is_some_and(|e| e == "toml") {
        let opts = LoadOptions {
            sidecar: SidecarSource::File(case.to_path_buf()),
            ..Default::default()
        };
        load_with(dir.join(SIDECAR_BASE), &opts)
    } else {
        load(case)
    };
    let text = match result {
        Ok(m) => summary(&m),
        Err(e) => e.to_string(),
    };
    let root = format!("{}/", common::root().display());
    text.replace(&root, "") + "\n"
}

/// A loaded model in one line, then its load warnings, one a line.
fn summary(m: &Model) -> String {
    let names: Vec<&str> = m.bodies.iter().map(|b| b.joint_name.as_str()).collect();
    let mut s = format!(
        "ok: {} coordinates ({}), {} links, total mass {}, {} contacts",
        m.nv(),
        names.join(", "),
        m.links.len(),
        m.total_mass(),
        m.contacts.len()
    );
    for w in &m.warnings {
        s.push_str(&format!("\n{w}"));
    }
    s
}

/// The cases in `dir`: every `.urdf`, and every `.toml` without a `.urdf`
/// of the same stem, sorted.
fn cases(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| match p.extension().and_then(|e| e.to_str()) {
            Some("urdf") => true,
            Some("toml") => !p.with_extension("urdf").exists(),
            _ => false,
        })
        .collect();
    v.sort();
    v
}

/// Checks (or, with `bless`, rewrites) every case's `.expected` in `dir`;
/// returns one line per failure: a missing, stale or orphaned expectation.
fn check_dir(dir: &Path, bless: bool) -> (usize, Vec<String>) {
    let all = cases(dir);
    let mut failures = Vec::new();
    for case in &all {
        let want_path = case.with_extension("expected");
        let got = outcome(case);
        let name = case.file_name().unwrap().to_string_lossy().into_owned();
        match std::fs::read_to_string(&want_path) {
            _ if bless => std::fs::write(&want_path, &got).unwrap(),
            Ok(want) if want == got => {}
            Ok(want) => failures.push(format!(
                "{name}: stale {}\n--- expected\n{want}--- got\n{got}",
                want_path.display()
            )),
            Err(_) => failures.push(format!("{name}: no {} (got:)\n{got}", want_path.display())),
        }
    }
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|e| e == "expected")
            && !all.iter().any(|c| c.with_extension("expected") == p)
        {
            failures.push(format!("{}: no case for this expectation", p.display()));
        }
    }
    (all.len(), failures)
}

#[test]
fn every_bad_input_gives_its_expected_message() {
    let bless = std::env::var_os("RBDGEN_BLESS").is_some_and(|v| v == "1");
    let (n, failures) = check_dir(&bad(""), bless);
    assert!(n >= 60, "only {n} cases in tests/fixtures/bad/");
    assert!(
        failures.is_empty(),
        "{} of {n} cases differ (RBDGEN_BLESS=1 rewrites them):\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn walker_fails_on_missing_stale_and_orphaned_expectations() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bad_input_walker");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for f in ["zero_axis.urdf", "negative_mass.urdf", SIDECAR_BASE] {
        std::fs::copy(bad(f), dir.join(f)).unwrap();
    }
    std::fs::write(dir.join("zero_axis.expected"), "error: something else\n").unwrap();
    std::fs::write(dir.join("gone.expected"), "ok\n").unwrap();
    let (n, failures) = check_dir(&dir, false);
    assert_eq!(n, 3);
    let text = failures.join("\n");
    assert_eq!(failures.len(), 4, "{text}");
    assert!(text.contains("zero_axis.urdf: stale"), "{text}");
    assert!(text.contains("negative_mass.urdf: no "), "{text}");
    assert!(text.contains("sidecar_base.urdf: no "), "{text}");
    assert!(text.contains("gone.expected: no case"), "{text}");
    // blessing writes them; then everything but the orphan passes
    let (_, failures) = check_dir(&dir, true);
    assert_eq!(failures.len(), 1, "{failures:?}");
    let want = std::fs::read_to_string(dir.join("zero_axis.expected")).unwrap();
    assert!(
        want.starts_with("error: ") && want.contains("zero <axis>"),
        "{want}"
    );
}

// ---------------------------------------------------------------- what cannot be a file

#[test]
fn urdf_file_that_does_not_exist() {
    let f = bad("no_such_robot.urdf");
    let e = load(&f).unwrap_err();
    assert_eq!(e.problems.len(), 1);
    assert!(matches!(e.problems[0].kind, DiagnosticKind::Io { .. }));
    let msg = e.to_string();
    assert!(
        msg.starts_with(&format!("error: {}: cannot read", f.display())),
        "{msg}"
    );
}

#[test]
fn sidecar_file_that_does_not_exist() {
    let f = bad("no_such_sidecar.toml");
    let opts = LoadOptions {
        sidecar: SidecarSource::File(f.clone()),
        ..Default::default()
    };
    let e = load_with(bad(SIDECAR_BASE), &opts).unwrap_err();
    assert!(matches!(e.problems[0].kind, DiagnosticKind::Io { .. }));
    assert_eq!(e.problems[0].file, f);
}

#[test]
fn sidecar_text_problems_name_the_given_path() {
    let f = Path::new("some/where/robot.toml");
    let e = parse_sidecar("root = 3\n", f).unwrap_err();
    assert!(matches!(e[0].kind, DiagnosticKind::Sidecar { .. }));
    assert!(
        e[0].to_string().contains("some/where/robot.toml:1:"),
        "{}",
        e[0]
    );
}

#[test]
fn the_urdf_of_a_broken_sidecar_loads_without_it() {
    let opts = LoadOptions {
        sidecar: SidecarSource::None,
        ..Default::default()
    };
    let m = load_with(bad("contact_on_missing_link.urdf"), &opts).unwrap();
    assert_eq!(m.nv(), 1);
}

/// A one-link URDF whose link 'arm' has the given six inertia numbers (and a
/// point mass off the axis, so the joint moves inertia either way).
fn arm_with_inertia(ixx: f64, ixy: f64, ixz: f64, iyy: f64, iyz: f64, izz: f64) -> String {
    format!(
        r#"<robot name="r"><link name="base"/>
<joint name="j1" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>
<limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
<link name="arm"><inertial><origin xyz="0.5 0 0"/><mass value="1"/>
<inertia ixx="{ixx:e}" ixy="{ixy:e}" ixz="{ixz:e}" iyy="{iyy:e}" iyz="{iyz:e}" izz="{izz:e}"/>
</inertial></link></robot>"#
    )
}

#[test]
fn inertia_psd_tolerance_has_an_absolute_floor() {
    let f = Path::new("inline.urdf");
    let ok = |t: &str| load_str(t, f, &Sidecar::default(), None);
    // iCub's noise on all-but-zero tensors: eigenvalues -5.4e-20, -2.4e-35.
    ok(&arm_with_inertia(
        -5.42101e-20,
        0.0,
        0.0,
        -5.42101e-20,
        0.0,
        0.0,
    ))
    .expect("noise accepted");
    ok(&arm_with_inertia(0.0, 0.0, 2.40741e-35, 0.0, 0.0, 0.0)).expect("noise accepted");
    // Just inside / outside -(1e-9 * scale + 1e-12): scale 0.1 gives a floor of -1.001e-10.
    ok(&arm_with_inertia(-1.0e-10, 0.0, 0.0, 0.1, 0.0, 0.1)).expect("inside the tolerance");
    let e = ok(&arm_with_inertia(-1.1e-10, 0.0, 0.0, 0.1, 0.0, 0.1)).unwrap_err();
    assert!(
        e.has(|k| matches!(k, DiagnosticKind::BadInertia { link, .. } if link == "arm")),
        "{e}"
    );
    // Below the absolute floor on a tiny tensor: still rejected.
    let e = ok(&arm_with_inertia(-2e-12, 0.0, 0.0, 0.0, 0.0, 0.0)).unwrap_err();
    assert!(
        e.has(|k| matches!(k, DiagnosticKind::BadInertia { link, .. } if link == "arm")),
        "{e}"
    );
}

// ---------------------------------------------------------------- robustness

/// Every number in the model is finite, and so is its mass matrix at q = 0
/// (whose diagonal is positive: no coordinate is massless).
fn assert_finite(m: &Model, what: &str) {
    let fin = |x: f64, field: &str| assert!(x.is_finite(), "{what}: {field} = {x}");
    for b in &m.bodies {
        b.x_tree
            .r
            .iter()
            .flatten()
            .for_each(|&x| fin(x, "x_tree.r"));
        b.x_tree.p.iter().for_each(|&x| fin(x, "x_tree.p"));
        fin(b.inertia.m, "inertia.m");
        b.inertia.h.iter().for_each(|&x| fin(x, "inertia.h"));
        b.inertia
            .i
            .iter()
            .flatten()
            .for_each(|&x| fin(x, "inertia.i"));
        b.joint.axis().iter().for_each(|&x| fin(x, "axis"));
        let n = b.joint.axis().iter().map(|a| a * a).sum::<f64>().sqrt();
        assert!(
            (n - 1.0).abs() < 1e-9,
            "{what}: axis of {} is not unit",
            b.joint_name
        );
        b.limits.iter().flatten().for_each(|&x| fin(x, "limits"));
        b.effort.iter().for_each(|&x| fin(x, "effort"));
    }
    for l in &m.links {
        l.placement
            .r
            .iter()
            .flatten()
            .for_each(|&x| fin(x, "link r"));
        l.placement.p.iter().for_each(|&x| fin(x, "link p"));
        fin(l.mass, "link mass");
    }
    for c in &m.contacts {
        c.point.iter().for_each(|&x| fin(x, "contact point"));
    }
    let n = m.nv();
    let mut ws = Workspace::<f64>::new(m);
    let mut h = vec![0.0; n * n];
    crba(m, &mut ws, &vec![0.0; n], &mut h);
    h.iter().for_each(|&x| fin(x, "H"));
    for i in 0..n {
        assert!(h[i + n * i] > 0.0, "{what}: H[{i},{i}] = {}", h[i + n * i]);
    }
}

/// Byte offsets of the starts of `needle` in `text`.
fn find_all(text: &str, needle: &str) -> Vec<usize> {
    text.match_indices(needle).map(|(i, _)| i).collect()
}

/// A char boundary at or below `i`.
fn floor_boundary(text: &str, mut i: usize) -> usize {
    i = i.min(text.len());
    while !text.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn pick<'a, T>(rng: &mut common::Rng, v: &'a [T]) -> Option<&'a T> {
    if v.is_empty() {
        None
    } else {
        Some(&v[((rng.uniform() * v.len() as f64) as usize).min(v.len() - 1)])
    }
}

fn below(rng: &mut common::Rng, n: usize) -> usize {
    ((rng.uniform() * n as f64) as usize).min(n.saturating_sub(1))
}

/// Byte ranges of the numbers inside attribute values.
fn number_spans(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut spans = Vec::new();
    let mut in_value = false;
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if c == b'"' {
            in_value = !in_value;
            i += 1;
        } else if in_value && (c.is_ascii_digit() || c == b'-' || c == b'.') {
            let s = i;
            while i < b.len() && (b[i].is_ascii_alphanumeric() || b".-+".contains(&b[i])) {
                i += 1;
            }
            if text[s..i].parse::<f64>().is_ok() {
                spans.push((s, i));
            }
        } else {
            i += 1;
        }
    }
    spans
}

/// One deterministic mutation of `text`, described.
fn mutate(text: &str, rng: &mut common::Rng) -> (String, String) {
    let mut t = text.to_string();
    match below(rng, 7) {
        0 => {
            let at = floor_boundary(&t, below(rng, t.len()));
            t.truncate(at);
            (t, format!("truncated at byte {at}"))
        }
        1 => {
            let a = floor_boundary(&t, below(rng, t.len()));
            let b = floor_boundary(&t, a + 1 + below(rng, 300));
            t.replace_range(a..b, "");
            (t, format!("deleted bytes {a}..{b}"))
        }
        2 | 3 => {
            let subs = [
                "nan", "inf", "-inf", "-1e400", "1e400", "abc", "1e300", "-1e300", "1e-320", "",
                "1,2", "0x10", "- 1", "+0", "-0", "1e", "NaN",
            ];
            let spans = number_spans(&t);
            match (pick(rng, &spans), pick(rng, &subs)) {
                (Some(&(a, b)), Some(s)) => {
                    let old = t[a..b].to_string();
                    t.replace_range(a..b, s);
                    (t, format!("number {old:?} at byte {a} -> {s:?}"))
                }
                _ => (t, "no number".into()),
            }
        }
        4 => {
            let types = [
                "revolute",
                "continuous",
                "prismatic",
                "fixed",
                "floating",
                "planar",
                "spherical",
                "ball",
                "",
                "Revolute",
            ];
            let at = find_all(&t, "type=\"");
            match pick(rng, &at) {
                Some(&a) => {
                    let s = a + 6;
                    let e = s + t[s..].find('"').unwrap_or(0);
                    let new = pick(rng, &types).unwrap();
                    let old = t[s..e].to_string();
                    t.replace_range(s..e, new);
                    (t, format!("type {old:?} at byte {a} -> {new:?}"))
                }
                None => (t, "no type".into()),
            }
        }
        5 => {
            let at = find_all(&t, "<joint ");
            match pick(rng, &at) {
                Some(&a) => {
                    let end = t[a..]
                        .find("</joint>")
                        .map(|e| a + e + "</joint>".len())
                        .unwrap_or(t.len());
                    let copy = t[a..end].to_string();
                    let dest = floor_boundary(&t, a + below(rng, t.len() - a));
                    // either right after itself or at a random later point
                    let dest = if rng.uniform() < 0.5 { end } else { dest };
                    t.insert_str(dest, &copy);
                    (t, format!("joint at byte {a} duplicated at {dest}"))
                }
                None => (t, "no joint".into()),
            }
        }
        _ => {
            let refs = find_all(&t, "link=\"");
            let names: Vec<String> = find_all(&t, "<link name=\"")
                .into_iter()
                .filter_map(|a| {
                    let s = a + "<link name=\"".len();
                    t[s..].find('"').map(|e| t[s..s + e].to_string())
                })
                .collect();
            match pick(rng, &refs) {
                Some(&a) => {
                    let s = a + 6;
                    let e = s + t[s..].find('"').unwrap_or(0);
                    let old = t[s..e].to_string();
                    let new = if rng.uniform() < 0.3 {
                        format!("{old}_typo")
                    } else {
                        pick(rng, &names).cloned().unwrap_or_default()
                    };
                    t.replace_range(s..e, &new);
                    (t, format!("link ref {old:?} at byte {a} -> {new:?}"))
                }
                None => (t, "no link ref".into()),
            }
        }
    }
}

#[test]
fn mutated_real_urdfs_never_panic() {
    let mut files: Vec<PathBuf> = Vec::new();
    for dir in ["tests/fixtures/urdf", "models"] {
        for e in std::fs::read_dir(common::repo(dir)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "urdf") {
                files.push(p);
            }
        }
    }
    files.sort();
    assert!(files.len() >= 10, "found only {files:?}");
    let roots = [RootKind::Fixed, RootKind::Planar, RootKind::Floating];
    let mut rng = common::Rng(0xBAD_1A9F);
    let (mut ok, mut errs, mut loaded) = (0usize, 0usize, 0usize);
    let mut failures: Vec<String> = Vec::new();
    let per_file = 400 / files.len() + 1;
    for path in &files {
        let text = std::fs::read_to_string(path).unwrap();
        let sidecar_file = path.with_extension("toml");
        let mut sidecar = match std::fs::read_to_string(&sidecar_file) {
            Ok(s) => parse_sidecar(&s, &sidecar_file).unwrap_or_else(|e| panic!("{e:?}")),
            Err(_) => Sidecar::default(),
        };
        // the unmutated file loads (some need <mimic> joints as independent
        // coordinates); files that don't are other tests' business
        let m = match load_str(&text, path, &sidecar, None) {
            Ok(m) => m,
            Err(_) => {
                sidecar.mimic = MimicPolicy::Independent;
                match load_str(&text, path, &sidecar, None) {
                    Ok(m) => m,
                    Err(e) => {
                        eprintln!("skipped (does not load unmutated): {e}");
                        continue;
                    }
                }
            }
        };
        assert_finite(&m, &path.display().to_string());
        loaded += 1;
        for k in 0..per_file {
            let (mut t, mut what) = mutate(&text, &mut rng);
            if k % 4 == 3 {
                let (t2, w2) = mutate(&t, &mut rng);
                t = t2;
                what = format!("{what}, then {w2}");
            }
            let root = pick(&mut rng, &roots).copied();
            let desc = format!("{} [{what}; root {root:?}]", path.display());
            let result = catch_unwind(AssertUnwindSafe(|| {
                match load_str(&t, path, &sidecar, root) {
                    Ok(m) => {
                        assert_finite(&m, &desc);
                        true
                    }
                    Err(e) => {
                        // an error always has a problem, each naming the file
                        assert!(!e.problems.is_empty());
                        for p in &e.problems {
                            assert!(p.file == path.as_path() || p.file == sidecar_file);
                            let _ = p.to_string();
                        }
                        false
                    }
                }
            }));
            match result {
                Ok(true) => ok += 1,
                Ok(false) => errs += 1,
                Err(panic) => {
                    let msg = panic
                        .downcast_ref::<String>()
                        .cloned()
                        .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                        .unwrap_or_default();
                    failures.push(format!("{desc}: {msg}"));
                }
            }
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} mutations panicked:\n{}",
        failures.len(),
        ok + errs + failures.len(),
        failures.join("\n")
    );
    assert!(loaded >= 10, "only {loaded} unmutated files load");
    // the mutations exercise both outcomes
    assert!(ok > 20 && errs > 100, "ok {ok}, errors {errs}");
}
