//! `rbdgen gen` writes exactly what the generator's emitter writes
//! (`emit::generate`, the path `Builder` and build.rs take), so the
//! injection-safety of the emitter (issue 10, D10; `codegen/tests/
//! codegen_safety.rs`) covers the command too.

mod common;

use std::process::Command;

#[test]
fn d10_gen_output_is_the_emitters_and_holds_no_hostile_code() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("gen_safety");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let urdf = dir.join("hostile.urdf");
    let text = std::fs::read_to_string(common::repo("tests/fixtures/bad/sidecar_base.urdf"))
        .unwrap()
        .replace(
            "robot name=\"sidecar_base\"",
            "robot name=\"x&#10;pub fn evil() { std::process::exit(42) }&#10;// */ /*\"",
        )
        .replace(
            "name=\"j1\"",
            "name=\"j&#10;pub fn evil2() {}&#13;&#x202E;\"",
        );
    std::fs::write(&urdf, text).unwrap();
    let out = dir.join("hostile.rs");
    let status = Command::new(env!("CARGO_BIN_EXE_rbdgen"))
        .arg("gen")
        .arg(&urdf)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(status.status.success(), "{status:?}");
    let written = std::fs::read_to_string(&out).unwrap();
    let model = rbdgen_codegen::load(&urdf).unwrap();
    assert!(model.name.contains('\n'));
    assert_eq!(written, rbdgen_codegen::emit::generate(&model).source);
    // no line of it starts the payload: it is inside literals or escaped docs
    for line in written.lines() {
        let t = line.trim_start();
        assert!(!t.starts_with("pub fn evil"), "injected: {line}");
    }
    assert!(!written.contains('\r') && !written.contains('\u{202E}'));
}
