//! Loader defects of issue 10, each a regression test that failed before its
//! fix: robots without coordinates (D1), deeply nested XML (D2), masses and
//! lengths whose dynamics cannot be represented (D3), duplicate coordinate
//! names (D4), quadratic parsing (D9), silently dropped joint limits and the
//! line of end-of-file XML errors (D11); bounded chains of mimics (issue 8),
//! Bullet's inverted limits and repeated elements read as urdfdom does
//! (issue 13).
//!
//! Inputs that are too large to keep as files are generated here; every
//! other broken input is a file under `tests/fixtures/bad/` (see
//! `bad_input.rs`).

use rbdgen_codegen::{
    Builder, DiagnosticKind, GenericRobot, ModelError, Sidecar, load_str, parse_sidecar,
};
use rbdgen_runtime::{Robot, RootKind};
use std::path::Path;
use std::time::{Duration, Instant};

const FILE: &str = "robot.urdf";

fn load(text: &str, root: RootKind) -> Result<rbdgen_codegen::Model, ModelError> {
    load_str(text, Path::new(FILE), &Sidecar::default(), Some(root))
}

fn err(text: &str, root: RootKind) -> ModelError {
    match load(text, root) {
        Ok(m) => panic!("loaded ({} coordinates) but is broken", m.nv()),
        Err(e) => e,
    }
}

/// A one-link robot whose link has these `<inertial>` numbers.
fn one_link(mass: &str, xyz: &str, inertia: &str) -> String {
    format!(
        r#"<robot name="r">
  <link name="base"/>
  <joint name="j" type="revolute">
    <parent link="base"/>
    <child link="arm"/>
    <origin xyz="{xyz}"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="arm">
    <inertial>
      <origin xyz="0.1 0 0"/>
      <mass value="{mass}"/>
      <inertia ixx="{inertia}" ixy="0" ixz="0" iyy="{inertia}" iyz="0" izz="{inertia}"/>
    </inertial>
  </link>
</robot>
"#
    )
}

// ------------------------------------------------------------------ D1

const ALL_FIXED: &str = r#"<robot name="statue">
  <link name="base"/>
  <joint name="weld" type="fixed">
    <parent link="base"/>
    <child link="body"/>
  </joint>
  <link name="body">
    <inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>
  </link>
</robot>
"#;

#[test]
fn d1_robot_without_coordinates_is_refused_at_load() {
    let result = std::panic::catch_unwind(|| load(ALL_FIXED, RootKind::Fixed));
    let e = result.expect("the loader must not panic").unwrap_err();
    assert!(e.has(|k| matches!(k, DiagnosticKind::NoCoordinates)), "{e}");
    let msg = e.to_string();
    assert!(msg.starts_with("error: robot.urdf:1: "), "{msg}");
    assert!(msg.contains("revolute") && msg.contains("root"), "{msg}");
    // with a moving root the same file is a valid one-body robot
    let m = load(ALL_FIXED, RootKind::Planar).unwrap();
    let mut r = GenericRobot::new(m);
    let mut tau = [0.0; 3];
    r.rnea(&[0.0; 3], &[0.0; 3], &[0.0; 3], &mut tau);
    assert!(tau.iter().all(|t| t.is_finite()));
}

#[test]
fn d1_builder_refuses_robot_without_coordinates() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("loader_errors_d1");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let urdf = dir.join("statue.urdf");
    std::fs::write(&urdf, ALL_FIXED).unwrap();
    let e = std::panic::catch_unwind(|| {
        Builder::new()
            .model(&urdf)
            .out_dir(dir.join("out"))
            .emit_rerun_if_changed(false)
            .compile()
    })
    .expect("the builder must not panic")
    .unwrap_err();
    assert!(e.to_string().contains("statue.urdf:1:"), "{e}");
    assert!(!dir.join("out/statue.rs").exists());
}

// ------------------------------------------------------------------ D2

/// Runs `f` on a thread with a small (512 KiB) stack, as a build script's or
/// test's thread could have: an unbounded recursion would abort the process.
fn on_small_stack<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    std::thread::Builder::new()
        .stack_size(512 * 1024)
        .spawn(f)
        .unwrap()
        .join()
        .unwrap()
}

fn nested(depth: usize, inside_gazebo: bool) -> String {
    let mut s = String::from("<robot name=\"deep\">\n  <link name=\"base\"/>\n");
    if inside_gazebo {
        s.push_str("  <gazebo>\n");
    }
    for _ in 0..depth {
        s.push_str("<a>");
    }
    for _ in 0..depth {
        s.push_str("</a>");
    }
    if inside_gazebo {
        s.push_str("\n  </gazebo>");
    }
    s.push_str("\n</robot>\n");
    s
}

#[test]
fn d2_deeply_nested_xml_is_refused_before_parsing() {
    for gazebo in [true, false] {
        let text = nested(20_000, gazebo);
        let e = on_small_stack(move || load(&text, RootKind::Fixed).unwrap_err());
        assert!(
            e.has(|k| matches!(k, DiagnosticKind::TooDeep { .. })),
            "{e}"
        );
        let msg = e.to_string();
        let line = if gazebo { 4 } else { 3 };
        assert!(
            msg.starts_with(&format!("error: robot.urdf:{line}: ")),
            "{msg}"
        );
        assert!(msg.contains("64"), "{msg} does not state the limit");
    }
    // at the limit the pre-scan lets it through (and nothing overflows)
    for gazebo in [true, false] {
        let text = nested(62, gazebo);
        let r = on_small_stack(move || load(&text, RootKind::Fixed).map(|m| m.nv()));
        let e = r.expect_err("a fixed robot without coordinates");
        assert!(
            !e.has(|k| matches!(k, DiagnosticKind::TooDeep { .. })),
            "{e}"
        );
    }
}

#[test]
fn d2_comments_and_quoted_brackets_do_not_count_as_nesting() {
    let mut text = String::from("<robot name=\"r\"><!-- ");
    for _ in 0..1000 {
        text.push_str("<a>");
    }
    text.push_str(" --><link name=\"base\" extra=\"");
    for _ in 0..1000 {
        text.push('<');
    }
    text.push_str("\"/><![CDATA[<a><a><a>]]><?pi <a> ?></robot>");
    let e = err(&text, RootKind::Fixed);
    assert!(
        !e.has(|k| matches!(k, DiagnosticKind::TooDeep { .. })),
        "{e}"
    );
}

#[test]
fn d2_too_many_elements_are_refused() {
    let mut text = String::from("<robot name=\"r\">\n<link name=\"base\"/>\n");
    for _ in 0..1_100_000 {
        text.push_str("<x/>");
    }
    text.push_str("</robot>\n");
    let e = err(&text, RootKind::Fixed);
    assert!(
        e.has(|k| matches!(k, DiagnosticKind::TooManyElements { .. })),
        "{e}"
    );
}

// ------------------------------------------------------------------ D3

#[test]
fn d3_extreme_masses_are_refused() {
    for mass in ["1e308", "1e-320", "1e10", "1e-40"] {
        let e = err(&one_link(mass, "0 0 0", "0.1"), RootKind::Fixed);
        assert!(
            e.has(|k| matches!(k, DiagnosticKind::OutOfRange { .. })),
            "mass {mass}: {e}"
        );
        let msg = e.to_string();
        assert!(
            msg.contains("link 'arm'") && msg.contains("<mass>"),
            "{msg}"
        );
    }
    // real-robot extremes load
    for mass in ["0", "1e-9", "1e6"] {
        load(&one_link(mass, "0 0 0", "0.1"), RootKind::Fixed)
            .unwrap_or_else(|e| panic!("mass {mass}: {e}"));
    }
}

#[test]
fn d3_extreme_lengths_and_inertias_are_refused() {
    for (xyz, inertia, what) in [
        ("1e200 0 0", "0.1", "<origin>"),
        ("1e-320 0 0", "0.1", "<origin>"),
        ("0 0 0", "1e300", "<inertia>"),
        ("0 0 0", "1e-320", "<inertia>"),
    ] {
        let e = err(&one_link("1", xyz, inertia), RootKind::Fixed);
        assert!(
            e.has(|k| matches!(k, DiagnosticKind::OutOfRange { .. })),
            "{xyz} {inertia}: {e}"
        );
        assert!(e.to_string().contains(what), "{e}");
    }
}

#[test]
fn d3_extreme_contact_points_are_refused() {
    let sc = parse_sidecar(
        "[[contacts]]\nlink = \"arm\"\npoint = [1e200, 0.0, 0.0]\n",
        Path::new("robot.toml"),
    );
    let e = sc.unwrap_err();
    assert!(
        e.iter()
            .any(|d| matches!(d.kind, DiagnosticKind::OutOfRange { .. })),
        "{e:?}"
    );
}

// ------------------------------------------------------------------ D4

#[test]
fn d4_joint_named_like_a_root_coordinate_is_refused() {
    let text = one_link("1", "0 0 0", "0.1").replace("name=\"j\"", "name=\"root_x\"");
    load(&text, RootKind::Fixed).unwrap();
    for root in [RootKind::Planar, RootKind::Floating] {
        let e = err(&text, root);
        assert!(
            e.has(|k| matches!(k, DiagnosticKind::DuplicateCoordinate { .. })),
            "{e}"
        );
        let msg = e.to_string();
        assert!(msg.starts_with("error: robot.urdf:3: "), "{msg}");
        assert!(msg.contains("rename"), "{msg}");
    }
}

// ------------------------------------------------------------------ D9

/// Parsing is linear. Not a benchmark: the test times the same loader on an
/// input and on one four times as large (best of two runs each, so a busy
/// machine slows both) and asserts the ratio is below 7: linear growth gives
/// about 4, the quadratic loader (line numbers by rescanning the text) gave
/// 10 to 16. A generous absolute bound catches a loader that is slow at any
/// size (the quadratic one took 17 s in debug, 9.7 s in release, on the
/// 10 000-joint chain; the linear one about 2 s in debug, most of it in
/// urdf-rs).
fn assert_linear(
    make: impl Fn(usize) -> String,
    small: usize,
    root: RootKind,
) -> rbdgen_codegen::Model {
    let time = |n: usize| {
        let text = make(n);
        let mut best = Duration::MAX;
        let mut model = None;
        for _ in 0..2 {
            let t = Instant::now();
            model = Some(load(&text, root).unwrap_or_else(|e| panic!("{e}")));
            best = best.min(t.elapsed());
        }
        (best, model.unwrap())
    };
    let ((t1, _), (t4, model)) = (time(small), time(4 * small));
    let ratio = t4.as_secs_f64() / t1.as_secs_f64().max(1e-6);
    assert!(ratio < 7.0, "x4 input took x{ratio:.1} ({t1:?} -> {t4:?})");
    assert!(t4 < Duration::from_secs(30), "{t4:?}");
    model
}

/// A chain of `n` fixed joints.
fn fixed_chain(n: usize) -> String {
    let mut text = String::from("<robot name=\"long\">\n<link name=\"l0\"/>\n");
    for k in 1..=n {
        text.push_str(&format!(
            "<joint name=\"j{k}\" type=\"fixed\"><parent link=\"l{}\"/><child link=\"l{k}\"/><origin xyz=\"0 0 0.01\"/></joint>\n<link name=\"l{k}\"><inertial><mass value=\"0.1\"/><inertia ixx=\"0.001\" ixy=\"0\" ixz=\"0\" iyy=\"0.001\" iyz=\"0\" izz=\"0.001\"/></inertial></link>\n",
            k - 1
        ));
    }
    text.push_str("</robot>\n");
    text
}

/// A one-joint robot with `bytes` of `<material>` elements.
fn painted(bytes: usize) -> String {
    let mut text = String::from(
        "<robot name=\"painted\">\n<link name=\"base\"/>\n<joint name=\"j\" type=\"continuous\"><parent link=\"base\"/><child link=\"arm\"/><axis xyz=\"0 0 1\"/></joint>\n",
    );
    let mut k = 0;
    while text.len() < bytes {
        text.push_str(&format!(
            "<material name=\"m{k}\"><color rgba=\"0.1 0.2 0.3 1\"/></material>\n"
        ));
        k += 1;
    }
    text.push_str("<link name=\"arm\"><inertial><origin xyz=\"0.1 0 0\"/><mass value=\"1\"/><inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"/></inertial></link>\n</robot>\n");
    text
}

#[test]
fn d9_ten_thousand_fixed_joints_load_in_linear_time() {
    let m = assert_linear(fixed_chain, 2_500, RootKind::Floating);
    assert_eq!(m.nv(), 6);
    assert_eq!(m.links.len(), 10_001);
}

#[test]
fn d9_four_megabytes_of_materials_load_in_linear_time() {
    let m = assert_linear(painted, 1 << 20, RootKind::Fixed);
    assert_eq!(m.nv(), 1);
}

// ------------------------------------------------------------------ D11

#[test]
fn d11_negative_effort_or_velocity_are_reported() {
    let base = one_link("1", "0 0 0", "0.1");
    for (limit, what) in [
        (
            r#"<limit lower="-1" upper="1" effort="-1" velocity="1"/>"#,
            "effort",
        ),
        (
            r#"<limit lower="-1" upper="1" effort="1" velocity="-1"/>"#,
            "velocity",
        ),
    ] {
        let text = base.replace(
            r#"<limit lower="-1" upper="1" effort="1" velocity="1"/>"#,
            limit,
        );
        let e = err(&text, RootKind::Fixed);
        assert!(
            e.has(|k| matches!(k, DiagnosticKind::BadLimit { .. })),
            "{limit}: {e}"
        );
        let msg = e.to_string();
        assert!(msg.starts_with("error: robot.urdf:8: "), "{msg}");
        assert!(msg.contains("joint 'j'") && msg.contains(what), "{msg}");
    }
}

/// Issue 13: what urdfdom and Bullet load, rbdgen loads the same way, with a
/// warning naming what was taken.
#[test]
fn issue13_inverted_limits_and_repeated_children_load_as_urdfdom_reads_them() {
    let base = one_link("1", "0 0 0", "0.1");
    let limit = r#"<limit lower="-1" upper="1" effort="1" velocity="1"/>"#;
    // lower > upper: no position limit (Bullet), effort and velocity kept
    let text = base.replace(
        limit,
        r#"<limit lower="1" upper="-1" effort="3" velocity="2"/>"#,
    );
    let m = load(&text, RootKind::Fixed).unwrap();
    assert_eq!(m.bodies[0].limits, None);
    assert_eq!(
        (m.bodies[0].effort, m.bodies[0].velocity),
        (Some(3.0), Some(2.0))
    );
    assert_eq!(m.warnings.len(), 1, "{:?}", m.warnings);
    let w = m.warnings[0].to_string();
    assert!(
        w.starts_with("warning: robot.urdf:8: joint 'j' <limit>: lower = 1"),
        "{w}"
    );
    assert!(w.contains("no position limit"), "{w}");
    // repeated children: the first of each, the rest not even read
    let axis = r#"<axis xyz="0 0 1"/>"#;
    let text = base
        .replace(
            axis,
            &format!(r#"{axis}<axis xyz="1 0 0"/><axis xyz="0 abc"/>"#),
        )
        .replace(
            limit,
            &format!(r#"{limit}<limit lower="-3" upper="nan" effort="1" velocity="1"/>"#),
        )
        .replace(
            r#"<mass value="1"/>"#,
            r#"<mass value="1"/><mass value="-5"/>"#,
        );
    let m = load(&text, RootKind::Fixed).unwrap();
    assert_eq!(m.bodies[0].joint.axis(), [0.0, 0.0, 1.0]);
    assert_eq!(m.bodies[0].limits, Some([-1.0, 1.0]));
    assert_eq!(m.total_mass(), 1.0);
    let shown: Vec<String> = m.warnings.iter().map(|w| w.to_string()).collect();
    assert_eq!(shown.len(), 4, "{shown:#?}");
    for (w, tag) in shown.iter().zip(["<axis>", "<axis>", "<limit>", "<mass>"]) {
        assert!(
            w.contains(&format!("more than one {tag}; the first (line")),
            "{w}"
        );
    }
}

#[test]
fn d11_end_of_file_xml_error_gives_the_last_line() {
    let text = "<robot name=\"r\">\n  <link name=\"base\"/>\n  <link name=\"arm\">\n";
    let e = err(text, RootKind::Fixed);
    let msg = e.to_string();
    assert!(
        msg.starts_with("error: robot.urdf:4: ") || msg.starts_with("error: robot.urdf:3: "),
        "{msg}"
    );
}

// ------------------------------------------------------------------ issue 8

/// A chain of `n` revolute joints, each after the first mimicking the one
/// before with `multiplier`.
fn mimic_chain(n: usize, multiplier: &str) -> String {
    let mut s = String::from("<robot name=\"chain\">\n  <link name=\"l0\"/>\n");
    for k in 1..=n {
        let mimic = if k > 1 {
            format!("<mimic joint=\"j{}\" multiplier=\"{multiplier}\"/>", k - 1)
        } else {
            String::new()
        };
        s.push_str(&format!(
            "  <joint name=\"j{k}\" type=\"revolute\"><parent link=\"l{}\"/><child link=\"l{k}\"/><axis xyz=\"0 0 1\"/>{mimic}<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n  <link name=\"l{k}\"><inertial><origin xyz=\"0.1 0 0\"/><mass value=\"1\"/><inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"/></inertial></link>\n",
            k - 1
        ));
    }
    s.push_str("</robot>\n");
    s
}

#[test]
fn issue8_composed_mimic_multipliers_are_bounded_along_a_chain() {
    use rbdgen_codegen::MimicPolicy;
    let with = |mimic| Sidecar {
        mimic,
        ..Sidecar::default()
    };
    for (n, multiplier, bad) in [(20, "1e4", "j3"), (20, "-1e-3", "j4"), (12, "0.5", "")] {
        let text = mimic_chain(n, multiplier);
        let path = Path::new(FILE);
        let coupled = load_str(&text, path, &with(MimicPolicy::Coupled), None);
        if bad.is_empty() {
            // 0.5^11 = 4.9e-4 stays in range
            let m = coupled.unwrap_or_else(|e| panic!("{multiplier}: {e}"));
            assert_eq!(m.nv(), 1);
        } else {
            let e = coupled.expect_err(multiplier);
            // reported once, at the first joint beyond the bounds
            assert_eq!(e.problems.len(), 1, "{e}");
            let msg = e.to_string();
            assert!(
                msg.contains(&format!("joint '{bad}' <mimic joint=")) && msg.contains("composed"),
                "{msg}"
            );
        }
        // independent coordinates compose nothing: each <mimic> is in range
        let m = load_str(&text, path, &with(MimicPolicy::Independent), None).unwrap();
        assert_eq!(m.nv(), n);
    }
}
