//! `rbdgen info --json`: the same facts as the text table, for every
//! shipped model, checked against the library's loader.

mod common;

use rbdgen_codegen::urdf::load;
use serde_json::Value;
use std::process::Command;

fn info_json(urdf: &str) -> Value {
    let o = Command::new(env!("CARGO_BIN_EXE_rbdgen"))
        .args(["info", urdf, "--json"])
        .current_dir(common::root())
        .output()
        .expect("run rbdgen");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("info --json prints one JSON document")
}

#[test]
fn info_json_matches_the_loaded_model_for_every_shipped_model() {
    for name in [
        "planar_quadruped",
        "mini_cheetah",
        "anymal",
        "ur5",
        "pendubot_4",
    ] {
        let urdf = format!("models/{name}.urdf");
        let doc = info_json(&urdf);
        let model = load(common::repo(&urdf)).expect("shipped models load");
        assert_eq!(doc["format"], 1);
        assert_eq!(doc["robot"], model.name.as_str());
        assert_eq!(doc["root"], model.root.to_string().as_str());
        assert_eq!(doc["nv"], model.nv());
        let coords = doc["coordinates"].as_array().unwrap();
        assert_eq!(coords.len(), model.nv(), "{name}");
        for (i, c) in coords.iter().enumerate() {
            let b = model.coordinate(i);
            assert_eq!(c["index"], i);
            assert_eq!(c["name"], b.joint_name.as_str());
            assert_eq!(c["actuated"], b.actuated);
            match b.limits {
                Some([lo, hi]) => {
                    assert_eq!(c["limits"][0].as_f64(), Some(lo));
                    assert_eq!(c["limits"][1].as_f64(), Some(hi));
                }
                None => assert!(c["limits"].is_null()),
            }
            assert_eq!(c["effort"].as_f64(), b.effort, "{name}: {}", b.joint_name);
        }
        let mass: f64 = doc["links"]
            .as_array()
            .unwrap()
            .iter()
            .map(|l| l["mass"].as_f64().unwrap())
            .sum();
        let total = doc["total_mass"].as_f64().unwrap();
        assert!((mass - total).abs() <= 1e-12 * total.max(1.0), "{name}");
        assert!((total - model.total_mass()).abs() == 0.0, "{name}");
        let contacts = doc["contacts"].as_array().unwrap();
        assert_eq!(contacts.len(), model.contacts.len(), "{name}");
        for (c, m) in contacts.iter().zip(&model.contacts) {
            assert_eq!(c["name"], m.name.as_str());
            assert_eq!(c["link"], m.link.as_str());
            assert_eq!(c["axes"], m.axes.to_string().as_str());
        }
    }
}

#[test]
fn info_json_body_masses_sum_to_the_total() {
    let doc = info_json("models/mini_cheetah.urdf");
    let bodies: f64 = doc["bodies"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["mass"].as_f64().unwrap())
        .sum();
    let total = doc["total_mass"].as_f64().unwrap();
    // links fixed to the world carry mass no body does; the Mini Cheetah has none
    assert!(
        (bodies - total).abs() <= 1e-9 * total,
        "{bodies} vs {total}"
    );
}

#[test]
fn info_json_lists_coupled_mimic_joints_and_armature() {
    let doc = info_json("embed/robots/mimic_gripper.urdf");
    let model = load(common::repo("embed/robots/mimic_gripper.urdf")).expect("loads");
    assert!(model.has_mimic());
    assert_eq!(doc["nv"], model.nv());
    let coords = doc["coordinates"].as_array().unwrap();
    assert_eq!(coords.len(), model.nv());
    let mimic = doc["mimic"].as_array().unwrap();
    let expected: Vec<_> = model
        .coupling
        .iter()
        .zip(&model.bodies)
        .filter(|(c, _)| c.mimic)
        .collect();
    assert!(!expected.is_empty());
    assert_eq!(mimic.len(), expected.len());
    for (m, (c, b)) in mimic.iter().zip(expected) {
        assert_eq!(m["name"], b.joint_name.as_str());
        assert_eq!(m["coordinate"], c.coordinate);
        assert_eq!(m["multiplier"].as_f64(), Some(c.multiplier));
        assert_eq!(m["offset"].as_f64(), Some(c.offset));
        // a mimic joint is not a coordinate
        assert!(coords.iter().all(|x| x["name"] != b.joint_name.as_str()));
    }
    for (i, c) in coords.iter().enumerate() {
        assert_eq!(c["armature"].as_f64(), Some(model.coordinate(i).armature));
    }
}
