//! Unit tests of `player.html`: the pages of the planar quadruped's and
//! the Mini Cheetah's warm starts are self-contained and their data
//! consistent (frames, bodies, forces carrying the weight), the feet are
//! where the generated robot puts them, bad input is a named error and a
//! title cannot end the script. `tests/player.rs` runs the binary's pages
//! in headless Chromium.

use super::{ContactForce, PlayerError, PlayerInput, PlayerNode, player_html, shipped_player};
use rbdgen::robots::mini_cheetah::Generated as Cheetah;
use rbdgen::robots::planar_quadruped::Generated as Planar;
use rbdgen_ddp::SecondOrder;
use rbdgen_gaits::problems::mini_cheetah::{self, CheetahSpec};
use rbdgen_gaits::problems::planar_bound::{self, BoundingSpec, options};

fn planar_page() -> String {
    let opts = options(SecondOrder::Mrneac, 1);
    let s = planar_bound::solver(Planar::new(), &BoundingSpec::default(), opts).unwrap();
    shipped_player(
        &s,
        "planar_quadruped",
        "planar quadruped bound (warm start)",
    )
    .unwrap()
}

fn cheetah_page() -> String {
    let opts = options(SecondOrder::Mrneac, 1);
    let s = mini_cheetah::solver(Cheetah::new(), &CheetahSpec::default(), opts).unwrap();
    shipped_player(&s, "mini_cheetah", "Mini Cheetah 3D bound (warm start)").unwrap()
}

/// The text between the data element's tags.
fn data_text(page: &str) -> &str {
    let start = page
        .find(r#"<script id="data" type="application/json">"#)
        .unwrap();
    let rest = &page[start..];
    let open = rest.find('>').unwrap() + 1;
    let close = rest.find("</script>").unwrap();
    &rest[open..close]
}

/// The page's data.
fn data(page: &str) -> serde_json::Value {
    serde_json::from_str(data_text(page)).unwrap()
}

#[test]
fn the_page_is_self_contained_and_its_data_consistent() {
    for page in [planar_page(), cheetah_page()] {
        for banned in ["http://", "https://", " src=", "<link", "@import", "fetch("] {
            assert!(!page.contains(banned), "the page references {banned}");
        }
        assert!(page.len() < 1 << 20, "{} bytes", page.len());
        let d = data(&page);
        let n = d["times"].as_array().unwrap().len();
        let nb = d["bodies"].as_array().unwrap().len();
        assert!(n > 10 && nb >= 5, "{n} frames, {nb} bodies");
        for key in ["poses", "forces", "phase", "impact"] {
            assert_eq!(d[key].as_array().unwrap().len(), n, "{key}");
        }
        for p in d["poses"].as_array().unwrap() {
            assert_eq!(p.as_array().unwrap().len(), 12 * nb);
        }
        // some frame has stance forces that carry about the weight
        let w = d["weight"].as_f64().unwrap();
        let most = d["forces"]
            .as_array()
            .unwrap()
            .iter()
            .map(|f| {
                f.as_array()
                    .unwrap()
                    .iter()
                    .map(|c| c[6].as_f64().unwrap())
                    .sum::<f64>()
            })
            .fold(0.0, f64::max);
        assert!(
            most > 0.3 * w,
            "largest total normal force {most} N, weight {w} N"
        );
    }
}

#[test]
fn the_feet_are_where_the_generated_robot_puts_them() {
    use rbdgen_runtime::Robot;
    let opts = options(SecondOrder::Mrneac, 1);
    let s = mini_cheetah::solver(Cheetah::new(), &CheetahSpec::default(), opts).unwrap();
    let d = data(&shipped_player(&s, "mini_cheetah", "t").unwrap());
    let mut robot = Cheetah::new();
    let names: Vec<String> = robot.contacts().iter().map(|c| c.name.clone()).collect();
    let mut p = vec![0.0; robot.contact_rows()];
    let mut checked = 0;
    for (k, forces) in d["forces"].as_array().unwrap().iter().enumerate() {
        robot.contact_positions(&s.states()[k].as_slice()[..18], &mut p);
        for f in forces.as_array().unwrap() {
            let name = &d["contacts"][f[0].as_f64().unwrap() as usize];
            let c = names.iter().position(|n| n == name).unwrap();
            for i in 0..3 {
                let e = (f[1 + i].as_f64().unwrap() - p[3 * c + i]).abs();
                assert!(e < 2e-5, "frame {k}, {name}, axis {i}: {e}");
            }
            checked += 1;
        }
    }
    assert!(checked > 100, "{checked} contact points");
}

fn one_node(q: Vec<f64>, time: f64) -> PlayerNode {
    PlayerNode {
        time,
        q,
        phase: "stance".into(),
        impact: false,
        contacts: vec![ContactForce {
            name: "front_foot".into(),
            position: [0.0; 3],
            force: [0.0, 0.0, 40.0],
        }],
    }
}

#[test]
fn bad_input_is_a_named_error_and_names_cannot_end_the_script() {
    let shipped = rbdgen::robots::find("planar_quadruped").unwrap();
    let model = rbdgen::robots::model(shipped);
    let input = |nodes: &[PlayerNode], title| {
        player_html(&PlayerInput {
            title,
            model: &model,
            urdf: Some(shipped.urdf),
            ground: 0.0,
            nodes,
        })
    };
    let ok = one_node(vec![0.0; 7], 0.0);
    assert!(matches!(input(&[], "x"), Err(PlayerError::NoNodes)));
    let mut nan = ok.clone();
    nan.q[3] = f64::NAN;
    let e = input(&[nan], "x").unwrap_err();
    assert!(e.to_string().contains("front_hip"), "{e}");
    let mut inf = ok.clone();
    inf.contacts[0].force[2] = f64::INFINITY;
    assert!(matches!(
        input(&[inf], "x"),
        Err(PlayerError::NotFinite { .. })
    ));
    let short = one_node(vec![0.0; 6], 0.0);
    assert!(matches!(
        input(&[short], "x"),
        Err(PlayerError::WrongLength { len: 6, .. })
    ));
    let back = [one_node(vec![0.0; 7], 1.0), one_node(vec![0.0; 7], 0.5)];
    assert!(matches!(
        input(&back, "x"),
        Err(PlayerError::Decreasing { node: 1, .. })
    ));
    let mut far = ok.clone();
    far.q[0] = 1e300;
    far.contacts[0].position[0] = 1e300;
    let far = input(&[far], "far").unwrap();
    let text = data_text(&far);
    assert!(!text.contains("null") && text.contains("e+300"), "{text}");
    let page = input(&[ok], "</script><script>alert(1)</script> /*SCRIPT*/").unwrap();
    assert_eq!(
        page.matches("</script>").count(),
        2,
        "only the page's own script ends"
    );
    assert_eq!(
        data(&page)["title"],
        "</script><script>alert(1)</script> /*SCRIPT*/"
    );
}
