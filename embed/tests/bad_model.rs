//! What a user sees when their model is broken: `Builder::compile` (what
//! build.rs calls) fails with an error naming the file, the element and the
//! problem, and writes nothing for that model.

use rbdgen_codegen::{BuildError, Builder, DiagnosticKind};
use std::path::{Path, PathBuf};

/// A fresh scratch directory under cargo's per-target temp dir.
fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("rbdgen-embed-bad-model")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("create scratch dir");
    dir
}

fn compile(urdf: &Path, out: &Path) -> BuildError {
    match Builder::new()
        .model(urdf)
        .out_dir(out)
        .emit_rerun_if_changed(false)
        .compile()
    {
        Ok(built) => panic!("a broken model compiled: {built:?}"),
        Err(e) => e,
    }
}

#[test]
fn missing_link_and_bad_joint_type_are_both_reported() {
    let dir = scratch("missing_link");
    let urdf = dir.join("broken_arm.urdf");
    std::fs::write(
        &urdf,
        r#"<?xml version="1.0"?>
<robot name="broken_arm">
  <link name="base"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/>
    <child link="upper_arm"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="forearm">
    <inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
  <joint name="wrist" type="floating">
    <parent link="base"/>
    <child link="forearm"/>
  </joint>
</robot>
"#,
    )
    .unwrap();
    let out = dir.join("out");
    let err = compile(&urdf, &out);
    let BuildError::Models(models) = &err else {
        panic!("expected a model error, got {err:?}");
    };
    assert_eq!(models.len(), 1, "one broken model");
    assert!(
        models[0]
            .has(|k| matches!(k, DiagnosticKind::MissingLink { link, .. } if link == "upper_arm"))
    );
    assert!(models[0].has(
        |k| matches!(k, DiagnosticKind::UnsupportedJointType { joint, .. } if joint == "wrist")
    ));

    let msg = err.to_string();
    let file = urdf.display().to_string();
    for line in msg.lines() {
        assert!(line.contains(&file), "every line names the file: {line}");
    }
    assert!(msg.contains("joint 'shoulder'"), "{msg}");
    assert!(msg.contains("link 'upper_arm'"), "{msg}");
    assert!(msg.contains("no <link name=\"upper_arm\"> exists"), "{msg}");
    assert!(msg.contains("joint 'wrist' has type 'floating'"), "{msg}");
    assert!(
        msg.contains("sidecar"),
        "the fix for 'floating' points to the sidecar: {msg}"
    );
    // Nothing generated for it.
    assert!(!out.join("broken_arm.rs").exists());
}

#[test]
fn malformed_xml_names_the_line() {
    let dir = scratch("malformed");
    let urdf = dir.join("typo.urdf");
    std::fs::write(
        &urdf,
        "<?xml version=\"1.0\"?>\n<robot name=\"typo\">\n  <link name=\"base\">\n</robot>\n",
    )
    .unwrap();
    let err = compile(&urdf, &dir.join("out"));
    let msg = err.to_string();
    assert!(
        msg.contains(&format!("{}:", urdf.display())),
        "names the file and a line: {msg}"
    );
    assert!(msg.contains("malformed XML"), "{msg}");
}

#[test]
fn bad_sidecar_names_the_sidecar() {
    let dir = scratch("sidecar");
    let urdf = dir.join("arm.urdf");
    std::fs::write(
        &urdf,
        std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("robots/two_link_arm.urdf"),
        )
        .unwrap(),
    )
    .unwrap();
    let sidecar = dir.join("arm.toml");
    std::fs::write(
        &sidecar,
        "root = \"fixed\"\n\n[[contacts]]\nlink = \"gripper\"\naxes = \"xyz\"\n",
    )
    .unwrap();
    let err = compile(&urdf, &dir.join("out"));
    let msg = err.to_string();
    assert!(
        msg.contains(&sidecar.display().to_string()),
        "names the sidecar: {msg}"
    );
    assert!(msg.contains("gripper"), "names the unknown link: {msg}");
}

#[test]
fn missing_file_is_an_error_not_a_panic() {
    let dir = scratch("missing_file");
    let urdf = dir.join("nowhere.urdf");
    let msg = compile(&urdf, &dir.join("out")).to_string();
    assert!(msg.contains(&urdf.display().to_string()), "{msg}");
    assert!(msg.contains("cannot read the file"), "{msg}");
}
