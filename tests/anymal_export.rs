//! The shipped ANYmal, its standing state and the Pinocchio export, against
//! Pinocchio's own free-flyer model (tests/fixtures/anymal_export/anymal_export.json,
//! written by tests/fixtures/anymal_export/make_anymal_export.py), and the
//! export's joint order against every Pinocchio fixture's coordinate order.

mod common;

use nalgebra::DMatrix;
use rbdgen::pinocchio_export::{PinocchioLayout, pinocchio_joint_order};
use rbdgen::robots::anymal::{COORDINATES, Generated};
use rbdgen_gaits::problems::anymal::standing_state;
use rbdgen_gaits::state_file;
use rbdgen_runtime::Robot;
use serde::Deserialize;
use serde_json::Value;
use std::collections::BTreeMap;

#[derive(Deserialize)]
struct ExportFixture {
    feet: Vec<String>,
    pinocchio_joints: Vec<String>,
    cases: Vec<ExportCase>,
}

#[derive(Deserialize)]
struct ExportCase {
    name: String,
    input: CaseInput,
    expected: Expected,
}

#[derive(Deserialize)]
struct CaseInput {
    q: BTreeMap<String, f64>,
    v: BTreeMap<String, f64>,
}

#[derive(Deserialize)]
struct Expected {
    q: Vec<f64>,
    v: Vec<f64>,
    feet_positions: Vec<[f64; 3]>,
    feet_velocities: Vec<[f64; 3]>,
}

fn fixture() -> ExportFixture {
    let text = std::fs::read_to_string(common::repo(
        "tests/fixtures/anymal_export/anymal_export.json",
    ))
    .unwrap();
    serde_json::from_str(&text).unwrap()
}

fn coords() -> Vec<String> {
    COORDINATES.iter().map(|c| c.to_string()).collect()
}

fn state_of(input: &CaseInput) -> Vec<f64> {
    let text = serde_json::json!({"q": input.q, "v": input.v}).to_string();
    state_file::parse(&text, &coords(), std::path::Path::new("fixture")).unwrap()
}

fn max_abs(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

#[test]
fn the_contacts_are_the_four_feet_in_the_fixture_order() {
    let r = Generated::new();
    let names: Vec<&str> = r.contacts().iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, fixture().feet);
}

#[test]
fn standing_feet_are_level_at_pinocchios_height() {
    let fx = fixture();
    let standing = &fx.cases[0];
    assert_eq!(standing.name, "standing");
    let x0 = standing_state(&Generated::new()).unwrap();
    assert_eq!(
        x0,
        state_of(&standing.input),
        "the shipped file is the fixture's input"
    );
    assert!(x0[18..].iter().all(|&v| v == 0.0), "zero velocity");
    let mut r = Generated::new();
    let mut p = vec![0.0; 12];
    r.contact_positions(&x0[..18], &mut p);
    let z: Vec<f64> = (0..4).map(|k| p[3 * k + 2]).collect();
    let want = standing.expected.feet_positions[0][2];
    for (k, &zk) in z.iter().enumerate() {
        assert!(
            (zk - z[0]).abs() < 1e-14,
            "foot {k} at {zk}, foot 0 at {}",
            z[0]
        );
        assert!(
            (zk - want).abs() < 1e-12,
            "foot {k} at {zk}, Pinocchio {want}"
        );
    }
    assert!(want.abs() < 1e-5, "the standing feet touch z = 0 ({want})");
}

#[test]
fn export_matches_pinocchios_free_flyer_state_and_kinematics() {
    let fx = fixture();
    let layout = PinocchioLayout::shipped("anymal").unwrap().unwrap();
    let joints: Vec<&str> = layout.names.v[6..].iter().map(|s| s.as_str()).collect();
    assert_eq!(joints, fx.pinocchio_joints, "Pinocchio's joint order");
    assert_eq!(
        layout.names.u, fx.pinocchio_joints,
        "u: every joint, Pinocchio's order"
    );
    let mut r = Generated::new();
    for case in &fx.cases {
        let x = state_of(&case.input);
        let (q, v) = layout.state(&x).unwrap();
        let want = &case.expected;
        let sign = if q[6] * want.q[6] + q[3] * want.q[3] < 0.0 {
            -1.0
        } else {
            1.0
        };
        let mut qs = q.clone();
        qs[3..7].iter_mut().for_each(|c| *c *= sign);
        let (eq, ev) = (max_abs(&qs, &want.q), max_abs(&v, &want.v));
        assert!(
            eq < 1e-13 && ev < 1e-13,
            "{}: q err {eq:.1e}, v err {ev:.1e}",
            case.name
        );
        // our kinematics at our state = Pinocchio's at the exported state
        let mut p = vec![0.0; 12];
        r.contact_positions(&x[..18], &mut p);
        let mut jc = DMatrix::zeros(12, 18);
        r.contact_jacobian(&x[..18], jc.as_view_mut());
        let pv = &jc * nalgebra::DVector::from_column_slice(&x[18..]);
        for k in 0..4 {
            let ep = max_abs(&p[3 * k..3 * k + 3], &want.feet_positions[k]);
            let ew = max_abs(&pv.as_slice()[3 * k..3 * k + 3], &want.feet_velocities[k]);
            assert!(
                ep < 1e-12 && ew < 1e-12,
                "{} foot {k}: {ep:.1e} {ew:.1e}",
                case.name
            );
        }
    }
    // controls: ours are in our coordinate order, Pinocchio's in its joint order
    let u: Vec<f64> = (0..12).map(|k| k as f64).collect();
    let pu = layout.control(&u).unwrap();
    for (name, value) in layout.names.u.iter().zip(&pu) {
        let ours = COORDINATES.iter().position(|c| c == name).unwrap() - 6;
        assert_eq!(*value, ours as f64, "{name}");
    }
}

#[test]
fn pinocchio_joint_order_is_every_fixtures_coordinate_order() {
    // make_fixtures writes `coords` in Pinocchio's v order for each URDF
    let mut checked = 0;
    for path in common::fixtures::paths() {
        let fx: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        let urdf = std::fs::read_to_string(common::repo(fx["urdf"].as_str().unwrap())).unwrap();
        let want: Vec<&str> = fx["cases"][0]["expected"]["coords"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c.as_str().unwrap())
            .filter(|c| !c.starts_with("root_"))
            .collect();
        let got = pinocchio_joint_order(fx["name"].as_str().unwrap(), &urdf).unwrap();
        let got: Vec<&str> = got.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(got, want, "{}", path.display());
        checked += 1;
    }
    assert!(checked > 20, "{checked} fixtures");
}
