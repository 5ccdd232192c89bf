//! The build script's contract with cargo (issue 10, D7 and D8): a URDF
//! whose file stem is a Rust keyword compiles (`robots/type.urdf` →
//! `type_`), and `cargo:rerun-if-changed` names only paths that exist, plus
//! the models directory, so an unchanged crate is not rebuilt on every
//! `cargo build`, and a sidecar or URDF added later is noticed.

use rbdgen_codegen::Builder;
use rbdgen_runtime::Robot;
use std::path::{Path, PathBuf};

#[test]
fn d7_keyword_file_stem_compiles_as_module_type_() {
    use rbdgen_embed_example::type_;
    assert_eq!(type_::NV, 1);
    assert_eq!(type_::COORDINATES, ["hinge"]);
    let mut r = type_::Generated::new();
    // hanging straight down: no torque; a quarter turn: m g l = 1 * 9.81 * 0.5
    let mut tau = [0.0];
    r.rnea(&[0.0], &[0.0], &[0.0], &mut tau);
    assert!(tau[0].abs() < 1e-12, "{tau:?}");
    r.rnea(&[std::f64::consts::FRAC_PI_2], &[0.0], &[0.0], &mut tau);
    assert!((tau[0].abs() - 9.81 * 0.5).abs() < 1e-9, "{tau:?}");
}

/// The `cargo:rerun-if-changed` paths this crate's build script printed.
fn printed_rerun_paths() -> Vec<PathBuf> {
    let output = Path::new(env!("OUT_DIR"))
        .parent()
        .expect("OUT_DIR has a parent")
        .join("output");
    let text = std::fs::read_to_string(&output)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", output.display()));
    text.lines()
        .filter_map(|l| l.strip_prefix("cargo:rerun-if-changed="))
        .map(PathBuf::from)
        .collect()
}

#[test]
fn d8_build_script_watches_only_existing_paths_and_the_models_dir() {
    let manifest = Path::new(env!("CARGO_MANIFEST_DIR"));
    let paths = printed_rerun_paths();
    assert!(!paths.is_empty(), "no rerun-if-changed printed");
    for p in &paths {
        let abs = manifest.join(p);
        assert!(
            abs.exists(),
            "rerun-if-changed names {}, which does not exist: cargo reruns the build script and recompiles the crate on every build",
            p.display()
        );
    }
    assert!(
        paths
            .iter()
            .any(|p| manifest.join(p) == manifest.join("robots")),
        "the models directory is not watched: {paths:?}"
    );
    assert!(paths.iter().any(|p| p.ends_with("type.urdf")), "{paths:?}");
    assert!(!paths.iter().any(|p| p.ends_with("type.toml")), "{paths:?}");
    assert!(
        paths.iter().any(|p| p.ends_with("two_link_arm.toml")),
        "{paths:?}"
    );
}

#[test]
fn d8_rerun_paths_name_existing_sidecars_only() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("rbdgen-embed-rerun");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("robots");
    std::fs::copy(src.join("type.urdf"), dir.join("a.urdf")).unwrap();
    std::fs::copy(src.join("type.urdf"), dir.join("b.urdf")).unwrap();
    std::fs::write(dir.join("b.toml"), "root = \"fixed\"\n").unwrap();
    let paths = Builder::new().models_dir(&dir).rerun_paths().unwrap();
    assert_eq!(
        paths,
        [
            dir.clone(),
            dir.join("a.urdf"),
            dir.join("b.urdf"),
            dir.join("b.toml")
        ]
    );
}

#[test]
fn d10_hostile_names_compile_as_data() {
    use rbdgen_embed_example::hostile;
    let payload = "pub fn evil() { std::process::exit(42) }";
    assert!(hostile::ROBOT_NAME.starts_with("robot\n"));
    assert!(hostile::ROBOT_NAME.contains(payload));
    assert!(hostile::ROBOT_NAME.contains("*/") && hostile::ROBOT_NAME.contains('\u{202E}'));
    assert_eq!(hostile::NV, 4); // planar root + shoulder
    assert!(hostile::COORDINATES[3].starts_with("shoulder\n"));
    let shoulder = hostile::COORDINATES[3];
    for c in ['"', '\\', '#', '}', '\u{2028}', '\u{2066}', '\u{feff}'] {
        assert!(shoulder.contains(c), "{c:?} lost from {shoulder:?}");
    }
    assert_eq!(hostile::ACTUATED, [3]);
    let (name, link, _, axes) = hostile::CONTACTS[0];
    assert_eq!(name, "contact"); // contact names are [A-Za-z0-9_-]
    assert!(link.contains('\r') && link.contains(payload));
    assert!(link.starts_with("tip\n"));
    assert_eq!(axes, "xz");
    let r = hostile::Generated::new();
    assert_eq!(r.contacts()[0].name, name);
}
