//! Bad input is a first-class case: every broken URDF or sidecar under
//! `tests/fixtures/bad/` gets a typed error that names the file, the element
//! (and its line when known) and the fix; several problems in one file are
//! all reported; and mutated real URDFs never make the loader panic.

mod common;

use rbdgen_codegen::algo::{Workspace, crba};
use rbdgen_codegen::{
    DiagnosticKind, LoadOptions, MimicPolicy, Model, ModelError, Sidecar, SidecarSource, load,
    load_str, load_with, parse_sidecar,
};
use rbdgen_runtime::RootKind;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

// ---------------------------------------------------------------- helpers

/// A file under `tests/fixtures/bad/`.
fn bad(name: &str) -> PathBuf {
    common::repo("tests/fixtures/bad").join(name)
}

/// Loads `tests/fixtures/bad/NAME` (sidecar beside it, if any) and expects an error.
fn load_err(name: &str) -> ModelError {
    match load(bad(name)) {
        Ok(m) => panic!("{name} loaded ({} coordinates) but is broken", m.nv()),
        Err(e) => e,
    }
}

/// The valid `sidecar_base.urdf` with the broken sidecar `tests/fixtures/bad/TOML`.
fn sidecar_err(toml: &str) -> ModelError {
    let opts = LoadOptions {
        sidecar: SidecarSource::File(bad(toml)),
        ..Default::default()
    };
    match load_with(bad("sidecar_base.urdf"), &opts) {
        Ok(_) => panic!("sidecar_base.urdf with {toml} loaded, but {toml} is broken"),
        Err(e) => e,
    }
}

/// 1-based line of the first line of `file` containing `needle`, comments skipped.
fn line_with(file: &Path, needle: &str) -> u32 {
    let text = std::fs::read_to_string(file).unwrap();
    let i = text
        .lines()
        .position(|l| {
            let t = l.trim_start();
            !t.starts_with("<!--") && !t.starts_with('#') && l.contains(needle)
        })
        .unwrap_or_else(|| panic!("{needle:?} not in {}", file.display()));
    i as u32 + 1
}

/// Asserts that `err` has a problem matching `pred`, in `file`, at `line`,
/// whose message names `element` (and shows `file:line` when there is a line),
/// and returns its message.
fn expect(
    err: &ModelError,
    pred: impl Fn(&DiagnosticKind) -> bool,
    file: &Path,
    line: Option<u32>,
    element: &str,
) -> String {
    assert!(err.has(&pred), "no matching problem in:\n{err}\n{err:?}");
    let p = err.problems.iter().find(|p| pred(&p.kind)).unwrap();
    let msg = p.to_string();
    assert_eq!(p.file, file, "wrong file in {msg}");
    assert_eq!(p.line, line, "wrong line in {msg}");
    assert!(
        msg.contains(&file.display().to_string()),
        "{msg}\n does not name the file {}",
        file.display()
    );
    if let Some(l) = line {
        let at = format!("{}:{l}:", file.display());
        assert!(msg.contains(&at), "{msg}\n does not give the line as {at}");
    }
    assert!(
        msg.contains(element),
        "{msg}\n does not name the element {element:?}"
    );
    // the whole error prints this problem too
    assert!(err.to_string().contains(&msg));
    msg
}

/// The line of `<joint name="NAME"` in a fixture.
fn joint_line(file: &Path, name: &str) -> Option<u32> {
    Some(line_with(file, &format!("<joint name=\"{name}\"")))
}

/// The line of `<link name="NAME"` in a fixture.
fn link_line(file: &Path, name: &str) -> Option<u32> {
    Some(line_with(file, &format!("<link name=\"{name}\"")))
}

// ---------------------------------------------------------------- files

#[test]
fn urdf_file_that_does_not_exist() {
    let f = bad("no_such_robot.urdf");
    let e = load(&f).unwrap_err();
    assert_eq!(e.problems.len(), 1);
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::Io { .. }),
        &f,
        None,
        "cannot read",
    );
}

#[test]
fn sidecar_file_that_does_not_exist() {
    let f = bad("no_such_sidecar.toml");
    let e = load_with(
        bad("sidecar_base.urdf"),
        &LoadOptions {
            sidecar: SidecarSource::File(f.clone()),
            ..Default::default()
        },
    )
    .unwrap_err();
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::Io { .. }),
        &f,
        None,
        "cannot read",
    );
}

// ---------------------------------------------------------------- XML and URDF syntax

#[test]
fn malformed_xml() {
    let f = bad("malformed_xml.urdf");
    let e = load_err("malformed_xml.urdf");
    // the unclosed <link name="arm"> is noticed at </robot>
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::Xml { .. }),
        &f,
        Some(line_with(&f, "</robot>")),
        "link",
    );
}

#[test]
fn root_element_is_not_robot() {
    let f = bad("not_robot.urdf");
    let e = load_err("not_robot.urdf");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::NotRobot { found } if found == "sdf"),
        &f,
        Some(line_with(&f, "<sdf")),
        "<sdf>",
    );
}

#[test]
fn empty_robot() {
    let f = bad("empty_robot.urdf");
    let e = load_err("empty_robot.urdf");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::NoLinks),
        &f,
        None,
        "<link>",
    );
}

#[test]
fn number_that_is_not_a_number() {
    let f = bad("not_a_number.urdf");
    let e = load_err("not_a_number.urdf");
    let msg = expect(
        &e,
        |k| matches!(k, DiagnosticKind::Urdf { .. }),
        &f,
        Some(line_with(&f, "<origin xyz=\"0 abc 0\"")),
        "joint 'j1' <origin>",
    );
    assert!(msg.contains("abc"), "{msg}");
}

#[test]
fn comma_separated_vector() {
    let f = bad("comma_vector.urdf");
    let e = load_err("comma_vector.urdf");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::Urdf { .. }),
        &f,
        Some(line_with(&f, "<origin xyz=\"0,0,1\"")),
        "joint 'j1' <origin>",
    );
}

#[test]
fn four_number_vector() {
    let f = bad("four_number_vector.urdf");
    let e = load_err("four_number_vector.urdf");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::Urdf { .. }),
        &f,
        Some(line_with(&f, "<axis xyz=\"0 0 1 0\"")),
        "joint 'j1' <axis>",
    );
}

#[test]
fn duplicate_axis_element() {
    let f = bad("duplicate_axis.urdf");
    let e = load_err("duplicate_axis.urdf");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::Urdf { .. }),
        &f,
        Some(line_with(&f, "<axis xyz=\"0 1 0\"")),
        "joint 'j1'",
    );
}

#[test]
fn limit_without_velocity() {
    let f = bad("missing_velocity.urdf");
    let e = load_err("missing_velocity.urdf");
    let msg = expect(
        &e,
        |k| matches!(k, DiagnosticKind::Urdf { .. }),
        &f,
        Some(line_with(&f, "<limit")),
        "joint 'j1' <limit>",
    );
    assert!(msg.contains("velocity"), "{msg}");
}

#[test]
fn inertial_without_mass() {
    let f = bad("missing_mass.urdf");
    let e = load_err("missing_mass.urdf");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::Urdf { .. }),
        &f,
        Some(line_with(&f, "<inertial>")),
        "link 'arm' <inertial>",
    );
}

#[test]
fn joint_without_parent() {
    let f = bad("missing_parent.urdf");
    let e = load_err("missing_parent.urdf");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::Urdf { .. }),
        &f,
        joint_line(&f, "j1"),
        "joint 'j1'",
    );
}

// ---------------------------------------------------------------- joint types

fn unsupported(name: &str, ty: &str) {
    let f = bad(name);
    let e = load_err(name);
    let msg = expect(
        &e,
        |k| matches!(k, DiagnosticKind::UnsupportedJointType { joint, joint_type } if joint == "j1" && joint_type == ty),
        &f,
        joint_line(&f, "j1"),
        "joint 'j1'",
    );
    assert!(msg.contains(ty) && msg.contains("root ="), "{msg}");
}

#[test]
fn floating_joint() {
    unsupported("floating_joint.urdf", "floating");
}

#[test]
fn planar_joint() {
    unsupported("planar_joint.urdf", "planar");
}

#[test]
fn spherical_joint() {
    unsupported("spherical_joint.urdf", "spherical");
}

#[test]
fn unknown_joint_type() {
    unsupported("ball_joint.urdf", "ball");
}

#[test]
fn mimic_joint() {
    let f = bad("mimic.urdf");
    let e = load_err("mimic.urdf");
    let msg = expect(
        &e,
        |k| matches!(k, DiagnosticKind::Mimic { joint, mimicked } if joint == "j2" && mimicked == "j1"),
        &f,
        joint_line(&f, "j2"),
        "joint 'j2'",
    );
    assert!(msg.contains("remove the <mimic>"), "{msg}");
}

// ---------------------------------------------------------------- tree structure

#[test]
fn joint_naming_a_missing_link() {
    let f = bad("missing_link.urdf");
    let e = load_err("missing_link.urdf");
    expect(
        &e,
        |k| {
            matches!(k, DiagnosticKind::MissingLink { joint, link, role }
                if joint == "j1" && link == "forearm" && *role == "child")
        },
        &f,
        joint_line(&f, "j1"),
        "'forearm'",
    );
}

#[test]
fn several_roots() {
    let f = bad("several_roots.urdf");
    let e = load_err("several_roots.urdf");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::MultipleRoots { roots } if roots.contains("base") && roots.contains("stray")),
        &f,
        link_line(&f, "stray"),
        "stray",
    );
}

#[test]
fn cycle_without_root() {
    let f = bad("cycle.urdf");
    let e = load_err("cycle.urdf");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::Cycle { links } if links.contains('a') && links.contains('c')),
        &f,
        link_line(&f, "a"),
        "cycle",
    );
}

#[test]
fn cycle_not_reached_from_the_root() {
    let f = bad("detached_cycle.urdf");
    let e = load_err("detached_cycle.urdf");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::Cycle { links } if links.contains("loop_a") && links.contains("loop_b")),
        &f,
        link_line(&f, "loop_a"),
        "loop_a",
    );
}

#[test]
fn duplicate_link_name() {
    let f = bad("duplicate_link.urdf");
    let e = load_err("duplicate_link.urdf");
    // the line is the second (duplicate) definition
    let second = line_with(&f, "<link name=\"arm\"/>");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::DuplicateLink { link } if link == "arm"),
        &f,
        Some(second),
        "link 'arm'",
    );
}

#[test]
fn duplicate_joint_name() {
    let f = bad("duplicate_joint.urdf");
    let e = load_err("duplicate_joint.urdf");
    // the second <joint name="j1"> is the one after link 'arm'
    let second = line_with(&f, "<parent link=\"arm\"/>") - 1;
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::DuplicateJoint { joint } if joint == "j1"),
        &f,
        Some(second),
        "joint 'j1'",
    );
}

#[test]
fn link_with_two_parent_joints() {
    let f = bad("two_parents.urdf");
    let e = load_err("two_parents.urdf");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::MultipleParents { link, joints } if link == "hand" && joints == "j2, j3"),
        &f,
        link_line(&f, "hand"),
        "link 'hand'",
    );
}

// ---------------------------------------------------------------- numbers

#[test]
fn zero_axis() {
    let f = bad("zero_axis.urdf");
    let e = load_err("zero_axis.urdf");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::ZeroAxis { joint } if joint == "j1"),
        &f,
        joint_line(&f, "j1"),
        "joint 'j1'",
    );
}

#[test]
fn negative_mass() {
    let f = bad("negative_mass.urdf");
    let e = load_err("negative_mass.urdf");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::NegativeMass { link, mass } if link == "arm" && *mass == -2.0),
        &f,
        link_line(&f, "arm"),
        "link 'arm'",
    );
}

// URDF writes a rotational inertia as its 6 upper-triangle numbers, so a
// non-symmetric inertia cannot be written; the non-positive cases are tested.

#[test]
fn inertia_with_a_negative_moment() {
    let f = bad("negative_inertia.urdf");
    let e = load_err("negative_inertia.urdf");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::BadInertia { link, min_eigenvalue } if link == "arm" && *min_eigenvalue < 0.0),
        &f,
        link_line(&f, "arm"),
        "link 'arm'",
    );
}

#[test]
fn inertia_with_a_huge_product() {
    let f = bad("huge_product_inertia.urdf");
    let e = load_err("huge_product_inertia.urdf");
    // eigenvalues of [[0.1, 5], [5, 0.1]] are 5.1 and -4.9
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::BadInertia { link, min_eigenvalue } if link == "arm" && (*min_eigenvalue + 4.9).abs() < 1e-9),
        &f,
        link_line(&f, "arm"),
        "link 'arm'",
    );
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

fn non_finite(name: &str, line: Option<u32>, element: &str) {
    let f = bad(name);
    let e = load_err(name);
    let msg = expect(
        &e,
        |k| matches!(k, DiagnosticKind::NonFinite { .. }),
        &f,
        line,
        element,
    );
    assert!(msg.contains("not a finite number"), "{msg}");
}

#[test]
fn nan_in_a_joint_origin() {
    let f = bad("nan_origin.urdf");
    non_finite(
        "nan_origin.urdf",
        joint_line(&f, "j1"),
        "joint 'j1' <origin>",
    );
}

#[test]
fn nan_in_an_inertia() {
    let f = bad("nan_inertia.urdf");
    non_finite(
        "nan_inertia.urdf",
        link_line(&f, "arm"),
        "link 'arm' <inertial>",
    );
}

#[test]
fn infinite_mass() {
    let f = bad("inf_mass.urdf");
    non_finite(
        "inf_mass.urdf",
        link_line(&f, "arm"),
        "link 'arm' <inertial>",
    );
}

#[test]
fn number_that_overflows_to_infinity() {
    let f = bad("overflow_axis.urdf");
    non_finite(
        "overflow_axis.urdf",
        joint_line(&f, "j1"),
        "joint 'j1' <axis>",
    );
}

// ---------------------------------------------------------------- singular mass matrix

fn singular(name: &str) {
    let f = bad(name);
    let e = load_err(name);
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::SingularMass { joint } if joint == "j1"),
        &f,
        joint_line(&f, "j1"),
        "joint 'j1'",
    );
}

#[test]
fn massless_leaf_behind_a_revolute_joint() {
    singular("massless_leaf.urdf");
}

#[test]
fn massless_subtree_behind_a_prismatic_joint() {
    singular("massless_prismatic.urdf");
}

#[test]
fn point_mass_on_a_revolute_axis() {
    // mass, but no inertia about the joint's axis
    singular("point_mass_on_axis.urdf");
}

// ---------------------------------------------------------------- several problems at once

#[test]
fn several_problems_in_one_urdf_are_all_reported() {
    let f = bad("several_problems.urdf");
    let e = load_err("several_problems.urdf");
    assert_eq!(e.problems.len(), 3, "{e}");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::NegativeMass { link, .. } if link == "arm"),
        &f,
        link_line(&f, "arm"),
        "link 'arm'",
    );
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::ZeroAxis { joint } if joint == "j2"),
        &f,
        joint_line(&f, "j2"),
        "joint 'j2'",
    );
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::NonFinite { element, .. } if element.contains("j3")),
        &f,
        joint_line(&f, "j3"),
        "joint 'j3' <origin>",
    );
    assert_eq!(e.to_string().lines().count(), 3);
}

#[test]
fn several_syntax_problems_are_all_reported() {
    // the three syntax fixtures glued into one robot
    let text = r#"<robot name="glued">
  <link name="base"/>
  <joint name="a" type="revolute">
    <parent link="base"/>
    <child link="l1"/>
    <origin xyz="0,0,1"/>
    <limit effort="1"/>
  </joint>
  <link name="l1"><inertial><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <joint name="b" type="ball">
    <parent link="l1"/>
    <child link="l2"/>
  </joint>
  <link name="l2"/>
</robot>
"#;
    let f = Path::new("in/memory.urdf");
    let e = load_str(text, f, &Sidecar::default(), None).unwrap_err();
    assert!(e.problems.len() >= 4, "{e}");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::Urdf { message } if message.contains("<origin>")),
        f,
        Some(6),
        "joint 'a'",
    );
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::Urdf { message } if message.contains("velocity")),
        f,
        Some(7),
        "joint 'a' <limit>",
    );
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::Urdf { message } if message.contains("<mass>")),
        f,
        Some(9),
        "link 'l1'",
    );
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::UnsupportedJointType { joint, .. } if joint == "b"),
        f,
        Some(10),
        "joint 'b'",
    );
}

// ---------------------------------------------------------------- odd visuals still load

#[test]
fn odd_visual_and_collision_geometry_still_loads() {
    let m = load(bad("odd_visuals.urdf")).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(m.nv(), 1);
    assert_eq!(m.bodies[0].joint_name, "j1");
    assert!((m.total_mass() - 3.0).abs() < 1e-12);
}

// ---------------------------------------------------------------- sidecars

#[test]
fn sidecar_with_invalid_toml() {
    let f = bad("sidecar_invalid_toml.toml");
    let e = sidecar_err("sidecar_invalid_toml.toml");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::Sidecar { .. }),
        &f,
        Some(line_with(&f, "actuated")),
        "invalid sidecar",
    );
}

#[test]
fn sidecar_with_an_unknown_key() {
    let f = bad("sidecar_unknown_key.toml");
    let e = sidecar_err("sidecar_unknown_key.toml");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::Sidecar { message } if message.contains("pont")),
        &f,
        Some(line_with(&f, "pont =")),
        "`pont`",
    );
}

#[test]
fn sidecar_with_a_contact_point_of_two_numbers() {
    let f = bad("sidecar_short_point.toml");
    let e = sidecar_err("sidecar_short_point.toml");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::Sidecar { .. }),
        &f,
        Some(line_with(&f, "point =")),
        "length 3",
    );
}

#[test]
fn sidecar_with_a_bad_root_kind() {
    let f = bad("sidecar_bad_root.toml");
    let e = sidecar_err("sidecar_bad_root.toml");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::SidecarRoot { given } if given == "free"),
        &f,
        Some(line_with(&f, "root =")),
        "\"free\"",
    );
}

#[test]
fn contact_axes_out_of_order() {
    let f = bad("sidecar_axes_zx.toml");
    let e = sidecar_err("sidecar_axes_zx.toml");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::ContactAxes { contact, given } if contact == "tip" && given == "zx"),
        &f,
        Some(line_with(&f, "[[contacts]]")),
        "contact 'tip'",
    );
}

#[test]
fn contact_axes_with_a_bad_letter() {
    let f = bad("sidecar_axes_xq.toml");
    let e = sidecar_err("sidecar_axes_xq.toml");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::ContactAxes { contact, given } if contact == "tip" && given == "xq"),
        &f,
        Some(line_with(&f, "[[contacts]]")),
        "contact 'tip'",
    );
}

#[test]
fn contact_point_with_nan() {
    let f = bad("sidecar_nan_point.toml");
    let e = sidecar_err("sidecar_nan_point.toml");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::ContactPoint { contact } if contact == "tip"),
        &f,
        Some(line_with(&f, "[[contacts]]")),
        "contact 'tip'",
    );
}

#[test]
fn contact_point_with_inf() {
    let f = bad("sidecar_inf_point.toml");
    let e = sidecar_err("sidecar_inf_point.toml");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::ContactPoint { contact } if contact == "tip"),
        &f,
        Some(line_with(&f, "[[contacts]]")),
        "contact 'tip'",
    );
}

#[test]
fn duplicate_contact_name() {
    let f = bad("sidecar_duplicate_contact.toml");
    let e = sidecar_err("sidecar_duplicate_contact.toml");
    // the second [[contacts]] table
    let text = std::fs::read_to_string(&f).unwrap();
    let second = text
        .lines()
        .enumerate()
        .filter(|(_, l)| l.starts_with("[[contacts]]"))
        .nth(1)
        .unwrap()
        .0 as u32
        + 1;
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::DuplicateContact { contact } if contact == "tip"),
        &f,
        Some(second),
        "contact 'tip'",
    );
}

#[test]
fn unknown_actuated_joint() {
    let f = bad("sidecar_unknown_actuated.toml");
    let e = sidecar_err("sidecar_unknown_actuated.toml");
    let p = e
        .problems
        .iter()
        .find(|p| matches!(&p.kind, DiagnosticKind::UnknownActuatedJoint { joint, .. } if joint == "elbow"))
        .unwrap_or_else(|| panic!("{e}"));
    let line = p.line;
    assert!(line.is_none() || line == Some(line_with(&f, "actuated")));
    let msg = expect(
        &e,
        |k| matches!(k, DiagnosticKind::UnknownActuatedJoint { joint, known } if joint == "elbow" && known == "j1"),
        &f,
        line,
        "'elbow'",
    );
    assert!(msg.contains("coordinates: j1"), "{msg}");
}

#[test]
fn contact_naming_a_missing_link() {
    let f = bad("sidecar_missing_link.toml");
    let e = sidecar_err("sidecar_missing_link.toml");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::UnknownContactLink { contact, link } if contact == "tip" && link == "hand"),
        &f,
        Some(line_with(&f, "[[contacts]]")),
        "link 'hand'",
    );
}

#[test]
fn sidecar_beside_the_urdf_naming_a_missing_link() {
    // NAME.toml beside NAME.urdf is picked up by `load`
    let f = bad("contact_on_missing_link.toml");
    let e = load_err("contact_on_missing_link.urdf");
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::UnknownContactLink { contact, link } if contact == "foot" && link == "shank"),
        &f,
        Some(line_with(&f, "[[contacts]]")),
        "contact 'foot'",
    );
    // and the same URDF loads without it
    let opts = LoadOptions {
        sidecar: SidecarSource::None,
        ..Default::default()
    };
    assert_eq!(
        load_with(bad("contact_on_missing_link.urdf"), &opts)
            .unwrap()
            .nv(),
        1
    );
}

#[test]
fn several_problems_in_one_sidecar_are_all_reported() {
    let f = bad("sidecar_several_problems.toml");
    let e = sidecar_err("sidecar_several_problems.toml");
    assert_eq!(e.problems.len(), 3, "{e}");
    let tables: Vec<u32> = std::fs::read_to_string(&f)
        .unwrap()
        .lines()
        .enumerate()
        .filter(|(_, l)| l.starts_with("[[contacts]]"))
        .map(|(i, _)| i as u32 + 1)
        .collect();
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::ContactAxes { contact, given } if contact == "a" && given == "yx"),
        &f,
        Some(tables[0]),
        "contact 'a'",
    );
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::ContactPoint { contact } if contact == "b"),
        &f,
        Some(tables[1]),
        "contact 'b'",
    );
    expect(
        &e,
        |k| matches!(k, DiagnosticKind::DuplicateContact { contact } if contact == "a"),
        &f,
        Some(tables[2]),
        "contact 'a'",
    );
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
