//! The golden module (prost-build's `_expected_*.rs`): the exact module the
//! generator emits for `models/pendubot_4.urdf` and its sidecar, kept in
//! `tests/golden/pendubot_4.rs.golden` and compared byte for byte, so that a
//! generator change shows up in review as a diff of emitted code.
//!
//! The options are pinned so that the text is the same on every machine:
//! four tangent lanes (`Builder::lanes(LaneWidth::Four)`, which also makes
//! `RBDGEN_LANES` and the target's AVX/AVX-512 irrelevant); fused
//! multiply-adds are chosen when the module is compiled (`#[cfg(target_feature
//! = "fma")]` in its `fma` helper), never in the text; and pendubot_4's
//! functions are small enough to be one chunk each, so the chunking's
//! dependence on `OPT_LEVEL` cannot change them (checked below).
//!
//! After an intended generator change, re-bless and review the diff:
//! `RBDGEN_BLESS=1 cargo test -p rbdgen-codegen --test golden`.
//!
//! Also here: the generated code a reviewer reads states its inputs' layout
//! (every `x[i]` a chunk reads is named at its top), and no generated item
//! shadows a runtime trait.

use rbdgen_codegen::emit::CHUNK;
use rbdgen_codegen::{Builder, LaneWidth, RuntimeTrait};
use std::path::{Path, PathBuf};

/// The golden file, relative to this crate.
const GOLDEN: &str = "tests/golden/pendubot_4.rs.golden";

fn workspace() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("the codegen crate sits in the workspace")
}

/// The module the Builder writes for `models/NAME.urdf` with four lanes.
fn emitted(name: &str) -> rbdgen_codegen::BuiltRobot {
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("golden_{name}"));
    let mut built = Builder::new()
        .model(workspace().join(format!("models/{name}.urdf")))
        .out_dir(&out)
        .emit_rerun_if_changed(false)
        .lanes(LaneWidth::Four)
        .compile()
        .unwrap_or_else(|e| panic!("{name} compiles: {e}"));
    assert_eq!(built.len(), 1);
    built.remove(0)
}

/// The first line where `actual` differs from `expected`, with a few lines
/// of each from there; `None` when they are equal.
fn first_difference(expected: &str, actual: &str) -> Option<String> {
    if expected == actual {
        return None;
    }
    let (e, a): (Vec<&str>, Vec<&str>) = (expected.lines().collect(), actual.lines().collect());
    let at = (0..e.len().max(a.len()))
        .find(|&i| e.get(i) != a.get(i))
        // same lines: they differ in line endings or a final newline
        .unwrap_or(e.len().min(a.len()));
    let show = |lines: &[&str]| {
        let shown: Vec<String> = lines
            .iter()
            .enumerate()
            .skip(at)
            .take(5)
            .map(|(i, l)| format!("  {:>5} | {l}", i + 1))
            .collect();
        if shown.is_empty() {
            "  (end of text)".to_string()
        } else {
            shown.join("\n")
        }
    };
    Some(format!(
        "first difference at line {} ({} lines expected, {} emitted)\nexpected:\n{}\nemitted:\n{}",
        at + 1,
        e.len(),
        a.len(),
        show(&e),
        show(&a)
    ))
}

#[test]
fn pendubot_4_module_matches_the_golden_copy() {
    let built = emitted("pendubot_4");
    // unoptimized, a vector statement weighs its 4 lanes in a chunk
    for (f, stmts) in &built.generated.statements {
        assert!(
            stmts * 4 <= CHUNK,
            "{} has {stmts} statements: over CHUNK / 4 its chunking depends on OPT_LEVEL, \
             so the golden module would not be machine-independent; use a smaller model",
            f.name()
        );
    }
    let actual = &built.generated.source;
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(GOLDEN);
    if std::env::var_os("RBDGEN_BLESS").is_some_and(|v| v == "1") {
        std::fs::create_dir_all(path.parent().unwrap()).expect("golden folder");
        std::fs::write(&path, actual).expect("write the golden module");
        eprintln!("blessed {}", path.display());
        return;
    }
    let expected = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "cannot read {}: {e}; create it with RBDGEN_BLESS=1 cargo test -p rbdgen-codegen --test golden",
            path.display()
        )
    });
    if let Some(diff) = first_difference(&expected, actual) {
        panic!(
            "the module emitted for models/pendubot_4.urdf differs from codegen/{GOLDEN}: {diff}\n\
             If the change is intended, re-bless with \
             `RBDGEN_BLESS=1 cargo test -p rbdgen-codegen --test golden` and review the diff \
             of the golden file with the generator change."
        );
    }
}

#[test]
fn first_difference_names_the_line_and_shows_both_sides() {
    assert_eq!(first_difference("a\nb\n", "a\nb\n"), None);
    let d = first_difference("a\nb\nc\n", "a\nB\nc\n").expect("differs");
    assert!(d.starts_with("first difference at line 2"), "{d}");
    assert!(d.contains("2 | b") && d.contains("2 | B"), "{d}");
    let d = first_difference("a\n", "a\nextra\n").expect("differs");
    assert!(
        d.contains("line 2") && d.contains("(end of text)") && d.contains("extra"),
        "{d}"
    );
    let d = first_difference("a\n", "a").expect("differs");
    assert!(d.contains("line 2"), "{d}");
}

/// Every `x[i]` a function of the module reads, per function of the text
/// (`fn` up to its closing `}` at the start of a line), is named by a
/// `// reads ... x[i] label` comment inside that function.
fn unnamed_inputs(source: &str) -> Vec<String> {
    let mut missing = Vec::new();
    let mut named: Vec<String> = Vec::new();
    let mut used: Vec<String> = Vec::new();
    let mut current = None;
    for line in source.lines() {
        if line.starts_with("fn c") || line.starts_with("pub(super) fn run(") {
            current = Some(line.to_string());
            named.clear();
            used.clear();
        } else if line == "}" {
            if let Some(f) = current.take() {
                for x in used.iter().filter(|x| !named.contains(x)) {
                    missing.push(format!("{x} in {f}"));
                }
            }
        } else if current.is_some() {
            let comment = line.starts_with("//");
            for (k, _) in line.match_indices("x[") {
                let rest = &line[k + 2..];
                let Some(end) = rest.find(']') else { continue };
                let index = &rest[..end];
                if !index.bytes().all(|b| b.is_ascii_digit()) {
                    continue;
                }
                let entry = format!("x[{index}]");
                // a named entry is `x[i] label`
                let labelled = rest[end + 1..].starts_with(' ')
                    && rest[end + 1..]
                        .chars()
                        .nth(1)
                        .is_some_and(|c| c.is_alphabetic());
                if comment && labelled {
                    named.push(entry);
                } else if !comment {
                    used.push(entry);
                }
            }
        }
    }
    missing
}

#[test]
fn every_input_a_chunk_reads_is_named_in_it() {
    for name in ["pendubot_4", "planar_quadruped"] {
        let built = emitted(name);
        let missing = unnamed_inputs(&built.generated.source);
        assert!(
            missing.is_empty(),
            "{name}: inputs read without their layout comment: {missing:?}"
        );
        let src = &built.generated.source;
        assert!(
            src.contains("x[2] q.root_ry") || name != "planar_quadruped",
            "planar_quadruped names root_ry's entry"
        );
        assert!(
            src.contains("lambda.front_foot.x") || name != "planar_quadruped",
            "planar_quadruped names the contact rows"
        );
    }
}

#[test]
fn the_layout_check_catches_an_unnamed_input() {
    let src = "fn c0(x: &[f64; NI]) {\n// reads x[0] q.a\nlet t0=x[0]+x[1];\n}\n";
    assert_eq!(unnamed_inputs(src), vec!["x[1] in fn c0(x: &[f64; NI]) {"]);
}

#[test]
fn no_generated_item_shadows_a_runtime_trait() {
    let src = emitted("pendubot_4").generated.source;
    let mut names: Vec<&str> = RuntimeTrait::ALL
        .into_iter()
        .map(RuntimeTrait::name)
        .collect();
    names.extend(["Robot", "Derivatives"]);
    for name in names {
        for item in ["struct", "enum", "type", "trait", "fn", "const"] {
            let decl = format!("pub {item} {name} ");
            let decl_brace = format!("pub {item} {name}{{");
            assert!(
                !src.contains(&decl) && !src.contains(&decl_brace),
                "the generated module declares `{decl}`, shadowing rbdgen_runtime::{name}; \
                 give the item a name of its own"
            );
        }
    }
}
