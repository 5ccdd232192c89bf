//! The sidecar's armature, inertia and massless options on small inline
//! URDFs: what each loads, the warnings (naming the link and the size of
//! the violation), the typed errors (naming the key and the fix), and that
//! a model with a massless joint evaluates inverse dynamics and its
//! derivatives while forward dynamics refuse, naming the joint, unless an
//! armature makes `H` invertible.

use rbdgen_codegen::algo::{self, Workspace};
use rbdgen_codegen::{DiagnosticKind, GenericRobot, Model, ModelError, load_str, parse_sidecar};
use rbdgen_runtime::{ContactDynamics, DynamicsError, RneaDerivatives, Robot};
use std::path::Path;

/// Two links; `tip`'s inertia `ixx` and mass are parameters, `hand` below
/// it carries nothing.
fn urdf(tip_ixx: f64, hand_mass: f64) -> String {
    format!(
        r#"<?xml version="1.0"?>
<robot name="arm">
  <link name="base"/>
  <joint name="j0" type="revolute">
    <parent link="base"/><child link="upper"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="10"/>
  </joint>
  <link name="upper">
    <inertial><origin xyz="0.3 0 0"/><mass value="1.0"/>
      <inertia ixx="{tip_ixx}" ixy="0.02" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="hand_joint" type="revolute">
    <parent link="upper"/><child link="hand"/><origin xyz="0.6 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="10"/>
  </joint>
  <link name="hand">
    <inertial><mass value="{hand_mass}"/>
      <inertia ixx="{hand_mass}" ixy="0" ixz="0" iyy="{hand_mass}" iyz="0" izz="{hand_mass}"/></inertial>
  </link>
</robot>"#
    )
}

fn load(urdf: &str, sidecar: &str) -> Result<Model, ModelError> {
    let file = Path::new("arm.urdf");
    let sc = parse_sidecar(sidecar, Path::new("arm.toml"))
        .map_err(|problems| ModelError { problems })?;
    load_str(urdf, file, &sc, None)
}

fn h_of(m: &Model, q: &[f64]) -> Vec<f64> {
    let n = m.nv();
    let mut ws = Workspace::<f64>::new(m);
    let mut h = vec![0.0; n * n];
    algo::crba(m, &mut ws, q, &mut h);
    h
}

#[test]
fn non_physical_inertia_is_refused_kept_or_projected() {
    // eigenvalues of [[0.01, 0.02], [0.02, 0.01]]: -0.01 and 0.03
    let text = urdf(0.01, 1.0);
    let e = load(&text, "").unwrap_err();
    assert!(
        e.has(|k| matches!(k, DiagnosticKind::BadInertia { link, .. } if link == "upper")),
        "{e}"
    );
    let kept = load(&text, "inertia = \"keep\"").unwrap();
    assert_eq!(kept.warnings.len(), 1, "{:?}", kept.warnings);
    let w = kept.warnings[0].to_string();
    assert!(w.starts_with("warning: arm.urdf:"), "{w}");
    assert!(
        w.contains("link 'upper'") && w.contains("-1e-2") && w.contains("kept as given"),
        "{w}"
    );
    let projected = load(&text, "inertia = \"project\"").unwrap();
    let w = projected.warnings[0].to_string();
    assert!(
        w.contains("link 'upper'") && w.contains("nearest positive semi-definite"),
        "{w}"
    );
    // the projection of [[a, b], [b, a]] clips the eigenvalue a - b: a = b = (a + b)/2 = 0.015
    let i = projected.bodies[0].inertia.i;
    assert!(
        (i[0][0] - 0.015).abs() < 1e-15 && (i[0][1] - 0.015).abs() < 1e-15,
        "{i:?}"
    );
    let i = kept.bodies[0].inertia.i;
    assert!(
        (i[0][0] - 0.01).abs() < 1e-15 && (i[0][1] - 0.02).abs() < 1e-15,
        "{i:?}"
    );
    // a physical tensor: no warning with either policy
    let ok = load(&urdf(0.05, 1.0), "inertia = \"project\"").unwrap();
    assert!(ok.warnings.is_empty());
}

#[test]
fn massless_joint_loads_with_allow_and_forward_dynamics_refuse() {
    let text = urdf(0.05, 0.0);
    let e = load(&text, "").unwrap_err();
    assert!(
        e.has(|k| matches!(k, DiagnosticKind::SingularMass { joint } if joint == "hand_joint")),
        "{e}"
    );
    let m = load(&text, "massless = \"allow\"").unwrap();
    assert_eq!(m.singular, vec![1]);
    assert!(
        m.warnings[0]
            .to_string()
            .contains("joint 'hand_joint' moves no mass"),
        "{:?}",
        m.warnings
    );
    let mut g = GenericRobot::new(m.clone());
    let (q, v, a) = ([0.3, -0.5], [0.7, 0.2], [1.1, -0.4]);
    let mut tau = [0.0; 2];
    g.rnea(&q, &v, &a, &mut tau);
    assert!(tau.iter().all(|t| t.is_finite()));
    assert_eq!(tau[1], 0.0, "nothing to move");
    let (mut dq, mut dv) = (
        nalgebra::DMatrix::zeros(2, 2),
        nalgebra::DMatrix::zeros(2, 2),
    );
    g.rnea_derivatives(&q, &v, &a, dq.as_view_mut(), dv.as_view_mut());
    assert!(dq.iter().chain(dv.iter()).all(|x| x.is_finite()));
    let mut cd = ContactDynamics::for_robot(&g);
    match cd.forward(&mut g, &q, &v, &tau) {
        Err(e @ DynamicsError::SingularMassMatrix { .. }) => {
            let msg = e.to_string();
            assert!(
                msg.contains("'hand_joint'") && msg.contains("armature"),
                "{msg}"
            );
        }
        other => panic!("expected a singular mass matrix, got {other:?}"),
    }
    let refused = cd.impact(&mut g, &q, &v);
    assert!(
        matches!(&refused, Err(DynamicsError::SingularMassMatrix { coordinate, .. }) if coordinate == "hand_joint"),
        "the impact map inverts H too: {refused:?}"
    );
    // an armature on the massless joint makes H invertible
    let m = load(
        &text,
        "massless = \"allow\"\n[armature]\nhand_joint = 0.01\n",
    )
    .unwrap();
    assert!(m.singular.is_empty() && m.warnings.is_empty());
    let h = h_of(&m, &q);
    assert_eq!(h[3], 0.01);
    let mut g = GenericRobot::new(m);
    let mut cd = ContactDynamics::for_robot(&g);
    cd.forward(&mut g, &q, &v, &tau)
        .expect("armature makes H invertible");
    assert!((cd.qdd[1] - tau[1] / 0.01).abs() < 1e-12);
}

#[test]
fn armature_forms_and_their_errors() {
    let text = urdf(0.05, 1.0);
    let q = [0.3, -0.5];
    let h0 = h_of(&load(&text, "").unwrap(), &q);
    let all = load(&text, "armature = 0.5").unwrap();
    let h = h_of(&all, &q);
    assert_eq!([h[0] - h0[0], h[3] - h0[3], h[1] - h0[1]], [0.5, 0.5, 0.0]);
    let some = load(&text, "actuated = [\"j0\"]\n[armature]\n\"*\" = 0.25\n").unwrap();
    let arm: Vec<f64> = some.bodies.iter().map(|b| b.armature).collect();
    assert_eq!(
        arm,
        [0.25, 0.0],
        "the default applies to actuated joints only"
    );
    let named = load(
        &text,
        "actuated = [\"j0\"]\n[armature]\n\"*\" = 0.25\nhand_joint = 2.0\n",
    )
    .unwrap();
    let arm: Vec<f64> = named.bodies.iter().map(|b| b.armature).collect();
    assert_eq!(arm, [0.25, 2.0]);
    let e = load(&text, "[armature]\nelbow = 0.1\n").unwrap_err();
    assert!(e.has(|k| matches!(k, DiagnosticKind::UnknownArmatureJoint { joint, known, .. } if joint == "elbow" && known.contains("hand_joint"))), "{e}");
    let e = load(&text, "[armature]\nhand_jiont = 0.1\n").unwrap_err();
    assert!(e.has(|k| matches!(k, DiagnosticKind::UnknownArmatureJoint { fix, .. } if fix == "did you mean 'hand_joint'?")), "{e}");
    let e = load(&text, "\n[armature]\nj0 = -0.1\n").unwrap_err();
    assert_eq!(e.problems[0].line, Some(2), "{e}");
    assert!(e.to_string().contains("armature of 'j0' is -1e-1"), "{e}");
    let e = load(&text, "armature = nan").unwrap_err();
    assert!(
        e.has(|k| matches!(k, DiagnosticKind::SidecarArmature { .. })),
        "{e}"
    );
    let e = load(&text, "inertia = \"loose\"").unwrap_err();
    assert!(
        e.to_string().contains("\"strict\"") && e.problems[0].line == Some(1),
        "{e}"
    );
    let e = load(&text, "massless = \"yes\"").unwrap_err();
    assert!(e.to_string().contains("\"allow\""), "{e}");
}

/// `base → a` (a coordinate), `base → m` (mimics `a`) `→ c` (a coordinate):
/// `H[a][c] ≠ 0` although `a` is not an ancestor of `c`.
fn cross_branch_mimic(mimic: &str) -> String {
    let link = |n: &str| {
        format!(
            r#"<link name="{n}"><inertial><origin xyz="0.1 0.02 0"/><mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.015"/></inertial></link>"#
        )
    };
    let joint = |n: &str, p: &str, c: &str, extra: &str| {
        format!(
            r#"<joint name="{n}" type="revolute"><parent link="{p}"/><child link="{c}"/>
      <origin xyz="0.2 0 0.1" rpy="0.3 0 0"/><axis xyz="0 1 0"/>
      <limit lower="-3" upper="3" effort="10" velocity="10"/>{extra}</joint>"#
        )
    };
    format!(
        "<robot name=\"cross\"><link name=\"base\"/>{}{}{}{}{}{}</robot>",
        link("la"),
        joint("a", "base", "la", ""),
        link("lm"),
        joint("m", "base", "lm", mimic),
        link("lc"),
        joint("c", "lm", "lc", ""),
    )
}

#[test]
fn a_mimic_on_another_branch_gets_a_dense_factorization() {
    let text = cross_branch_mimic(r#"<mimic joint="a" multiplier="-0.7" offset="0.3"/>"#);
    let m = load(&text, "mimic = \"coupled\"").unwrap();
    assert_eq!((m.nv(), m.nb()), (2, 3));
    assert_eq!(m.coordinate_parents(), [None, Some(0)], "the chain");
    let mut g = GenericRobot::new(m.clone());
    let (q, v, tau) = ([0.4, -0.3], [0.5, 0.8], [1.0, -2.0]);
    let h = h_of(&m, &q);
    assert!(h[2].abs() > 1e-3, "a and c are coupled through m");
    let mut cd = ContactDynamics::for_robot(&g);
    cd.forward(&mut g, &q, &v, &tau).unwrap();
    // H qdd + C = tau
    let mut lhs = [0.0; 2];
    g.rnea(&q, &v, cd.qdd.as_slice(), &mut lhs);
    assert!(
        (lhs[0] - tau[0]).abs() < 1e-12 && (lhs[1] - tau[1]).abs() < 1e-12,
        "{lhs:?}"
    );
}

#[test]
fn mimic_problems_name_the_joint() {
    let bad = |mimic: &str, sidecar: &str| {
        load(&cross_branch_mimic(mimic), sidecar)
            .unwrap_err()
            .to_string()
    };
    let e = bad(r#"<mimic joint="nope"/>"#, "mimic = \"coupled\"");
    assert!(
        e.contains("joint 'm' <mimic joint=\"nope\">") && e.contains("not a moving joint"),
        "{e}"
    );
    let e = bad(
        r#"<mimic joint="a" multiplier="1e9"/>"#,
        "mimic = \"coupled\"",
    );
    assert!(e.contains("multiplier 1e9"), "{e}");
    let e = bad(r#"<mimic joint="a"/>"#, "");
    assert!(
        e.contains("mimic = \"coupled\""),
        "the default refusal names the option: {e}"
    );
    let e = bad(
        r#"<mimic joint="a"/>"#,
        "mimic = \"coupled\"\nactuated = [\"m\"]",
    );
    assert!(
        e.contains("actuated joint 'm'") && e.contains("coordinates: a, c"),
        "{e}"
    );
    let e = bad(
        r#"<mimic joint="a"/>"#,
        "mimic = \"coupled\"\n[armature]\nm = 0.1",
    );
    assert!(e.contains("[armature] names joint 'm'"), "{e}");
    // a cycle: m mimics c, which mimics m
    let text = cross_branch_mimic(r#"<mimic joint="c"/>"#).replace(
        "<child link=\"lc\"/>",
        "<child link=\"lc\"/><mimic joint=\"m\"/>",
    );
    let e = load(&text, "mimic = \"coupled\"").unwrap_err().to_string();
    assert!(e.contains("cycle"), "{e}");
    // independent: three coordinates
    let m = load(
        &cross_branch_mimic(r#"<mimic joint="a"/>"#),
        "mimic = \"independent\"",
    )
    .unwrap();
    assert_eq!((m.nv(), m.nb()), (3, 3));
}
