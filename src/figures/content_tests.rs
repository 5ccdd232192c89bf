//! Tests of the run figures' content, not only that they are PNGs: `motion.png`'s
//! stick figures are the robot's kinematic tree (one segment per
//! parent → child joint and per contact point, a trunk outline, bent knees,
//! feet where the generated robot puts them; the Mini Cheetah's tree passes
//! through its hand-drawn figure's hips, knees and toes), and
//! `convergence.png`'s cost panel has finite positive points when the cost
//! is ≤ 0. The PNGs are kept under rbdgen-figures in the system temporary folder to look at.

use crate::ddp::files::Run;
use crate::ddp::frames::{Side, Stick, side_view, tree_frames};
use crate::ddp::gait::defaults;
use crate::figures::convergence::{convergence, cost_series};
use crate::figures::motion::motion;
use nalgebra::DVector;
use rbdgen_codegen::Model;
use rbdgen_codegen::algo::{Workspace, kinematics};
use rbdgen_ddp::IterationStats;
use rbdgen_gaits::gait_file;
use rbdgen_runtime::Robot;
use std::path::{Path, PathBuf};

fn model(name: &str) -> Model {
    rbdgen::robots::model(rbdgen::robots::find(name).expect("a shipped robot"))
}

fn out_dir() -> PathBuf {
    let d = std::env::temp_dir().join("rbdgen-figures");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A state of `model` by coordinate name (the others 0), zero velocity.
fn state(model: &Model, q: &[(String, f64)]) -> DVector<f64> {
    let nv = model.nv();
    let mut x = DVector::zeros(2 * nv);
    for (name, v) in q {
        let v = *v;
        let i = (0..nv)
            .find(|&i| model.coordinate(i).joint_name == *name)
            .unwrap_or_else(|| panic!("no coordinate {name}"));
        x[i] = v;
    }
    x
}

fn named(q: &[(&str, f64)]) -> Vec<(String, f64)> {
    q.iter().map(|&(n, v)| (n.to_string(), v)).collect()
}

/// A bent-legged solo12 pitched and rolled a little.
fn solo12_state(m: &Model) -> DVector<f64> {
    let mut q = named(&[
        ("root_x", 0.1),
        ("root_z", 0.235),
        ("root_ry", 0.1),
        ("root_rx", 0.05),
    ]);
    for (leg, s) in [("FL", 1.0), ("FR", 1.0), ("HL", -1.0), ("HR", -1.0)] {
        q.push((format!("{leg}_HAA"), 0.1));
        q.push((format!("{leg}_HFE"), 0.8 * s));
        q.push((format!("{leg}_KFE"), -1.6 * s));
    }
    state(m, &q)
}

fn close(a: (f64, f64), b: (f64, f64)) -> bool {
    (a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9
}

/// The segments the tree must draw, independently from the model: one per
/// parent → child joint whose parent is not a trunk (two or more children)
/// and whose joint is off the parent's origin, one per contact point.
fn expected_segments(m: &Model, ws: &Workspace<f64>) -> Vec<((f64, f64), (f64, f64))> {
    let children = |p: usize| m.bodies.iter().filter(|b| b.parent == Some(p)).count();
    let side = |p: [f64; 3]| (p[0], p[2]);
    let mut out = Vec::new();
    for (i, b) in m.bodies.iter().enumerate() {
        let Some(p) = b.parent else { continue };
        let len = b.x_tree.p.iter().map(|x| x * x).sum::<f64>().sqrt();
        if children(p) < 2 && len > 1e-6 {
            out.push((side(ws.x_world[p].p), side(ws.x_world[i].p)));
        }
    }
    for c in &m.contacts {
        let s = m.contact_site(c).unwrap();
        let b = s.body.unwrap();
        if children(b) < 2 {
            let foot = ws.x_world[b].act_point(s.point);
            out.push((side(ws.x_world[b].p), side(foot)));
        }
    }
    out
}

/// The tree's segments (2-point lines of the legs) are exactly the
/// expected ones, and there is one trunk outline per trunk.
fn check_tree(name: &str, x: &DVector<f64>) -> Stick {
    let m = model(name);
    let mut ws = Workspace::<f64>::new(&m);
    kinematics(&m, &mut ws, &x.as_slice()[..m.nv()]);
    let stick = tree_frames(&m, std::slice::from_ref(x)).remove(0);
    let trunks = (0..m.nb())
        .filter(|&p| m.bodies.iter().filter(|b| b.parent == Some(p)).count() >= 2)
        .count();
    let expected = expected_segments(&m, &ws);
    assert_eq!(stick.lines.len(), expected.len() + trunks, "{name}");
    let mut legs: Vec<&Vec<(f64, f64)>> = stick
        .lines
        .iter()
        .filter(|l| l.0 != Side::Body)
        .map(|l| &l.1)
        .collect();
    assert_eq!(legs.len(), expected.len(), "{name}: leg segments");
    for (a, b) in &expected {
        let k = legs
            .iter()
            .position(|l| l.len() == 2 && close(l[0], *a) && close(l[1], *b))
            .unwrap_or_else(|| panic!("{name}: no segment {a:?} -> {b:?}"));
        legs.swap_remove(k);
    }
    // the trunk's outline is closed (or a segment, seen edge-on) and spans
    // its front and hind joints
    let trunk = stick.lines.iter().find(|l| l.0 == Side::Body).unwrap();
    let closed = trunk.1.len() >= 4 && close(trunk.1[0], *trunk.1.last().unwrap());
    assert!(closed || trunk.1.len() == 2, "{name}: {:?}", trunk.1);
    let xs: Vec<f64> = trunk.1.iter().map(|p| p.0).collect();
    let span = xs.iter().fold(f64::NEG_INFINITY, |a, &b| a.max(b))
        - xs.iter().fold(f64::INFINITY, |a, &b| a.min(b));
    assert!(span > 0.2, "{name}: trunk outline spans {span} m");
    // both sides are drawn, and a front view
    assert!(stick.lines.iter().any(|l| l.0 == Side::Left), "{name}");
    assert!(stick.lines.iter().any(|l| l.0 == Side::Right), "{name}");
    assert_eq!(stick.front.len(), stick.lines.len(), "{name}");
    stick
}

/// The feet are where the generated robot's kinematics put them.
fn check_feet<R: Robot>(robot: &mut R, stick: &Stick, x: &DVector<f64>) {
    let mut p = vec![0.0; robot.contact_rows()];
    robot.contact_positions(&x.as_slice()[..robot.nv()], &mut p);
    for (i, c) in robot.contacts().iter().enumerate() {
        let f = stick.feet.iter().find(|f| f.0 == c.name).unwrap();
        let g = stick.front_feet.iter().find(|f| f.0 == c.name).unwrap();
        assert!(close(f.1, (p[3 * i], p[3 * i + 2])), "{}", c.name);
        assert!(close(g.1, (p[3 * i + 1], p[3 * i + 2])), "{}", c.name);
    }
}

/// The distance of `k` from the line through `a` and `b`.
fn off_line(a: (f64, f64), b: (f64, f64), k: (f64, f64)) -> f64 {
    let (dx, dz) = (b.0 - a.0, b.1 - a.1);
    ((k.0 - a.0) * dz - (k.1 - a.1) * dx).abs() / (dx * dx + dz * dz).sqrt()
}

#[test]
fn solo12_motion_is_its_kinematic_tree_with_bent_knees() {
    let m = model("solo12");
    let x = solo12_state(&m);
    let stick = check_tree("solo12", &x);
    check_feet(&mut rbdgen::robots::solo12::Generated::new(), &stick, &x);
    // each knee is drawn, off the hip-foot line by most of a bent leg
    let mut ws = Workspace::<f64>::new(&m);
    kinematics(&m, &mut ws, &x.as_slice()[..m.nv()]);
    let origin = |joint: &str| {
        let b = m.bodies.iter().position(|b| b.joint_name == joint).unwrap();
        (ws.x_world[b].p[0], ws.x_world[b].p[2])
    };
    for leg in ["FL", "FR", "HL", "HR"] {
        let (hip, knee) = (origin(&format!("{leg}_HFE")), origin(&format!("{leg}_KFE")));
        let foot = stick
            .feet
            .iter()
            .find(|f| f.0 == format!("{leg}_FOOT"))
            .unwrap()
            .1;
        let ends = stick.lines.iter().flat_map(|l| l.1.iter());
        assert_eq!(ends.filter(|&&p| close(p, knee)).count(), 2, "{leg}: knee");
        let d = off_line(hip, foot, knee);
        assert!(d > 0.05, "{leg}: the knee is {d} m off the hip-foot line");
    }
}

#[test]
fn anymal_motion_is_its_kinematic_tree() {
    let m = model("anymal");
    let mut q = named(&[("root_z", 0.45), ("root_ry", -0.1)]);
    for leg in ["LF", "RF", "LH", "RH"] {
        let s = if leg.ends_with('F') { 1.0 } else { -1.0 };
        q.push((format!("{leg}_HFE"), 0.6 * s));
        q.push((format!("{leg}_KFE"), -1.2 * s));
    }
    let x = state(&m, &q);
    let stick = check_tree("anymal", &x);
    check_feet(&mut rbdgen::robots::anymal::Generated::new(), &stick, &x);
}

/// What `rbdgen ddp --problem anymal-*` draws is the tree.
#[test]
fn anymal_problem_frames_are_the_tree() {
    use crate::ddp::anymal::{anymal_frames, anymal_solver};
    let o = rbdgen_gaits::problems::anymal::options(rbdgen_ddp::SecondOrder::None, 1);
    let mut s = anymal_solver(crate::ddp::choice::GaitChoice::AnymalWalking, o).unwrap();
    let frames = anymal_frames(&mut s);
    assert_eq!(frames.len(), s.states().len());
    assert!(frames == tree_frames(&model("anymal"), s.states()));
    check_tree("anymal", &s.states()[0]);
}

#[test]
fn the_mini_cheetah_tree_passes_through_its_drawn_hips_knees_and_toes() {
    let m = model("mini_cheetah");
    let mut q = named(&[("root_z", 0.3), ("root_ry", 0.15), ("root_rx", -0.05)]);
    let names: Vec<String> = (0..m.nv())
        .map(|i| m.coordinate(i).joint_name.clone())
        .collect();
    for (i, n) in names.iter().enumerate().skip(6) {
        q.push((n.clone(), [0.1, -0.8, 1.6][(i - 6) % 3]));
    }
    let x = state(&m, &q);
    let tree = check_tree("mini_cheetah", &x);
    let drawn = side_view(
        &mut rbdgen::robots::mini_cheetah::Generated::new(),
        std::slice::from_ref(&x),
    )
    .remove(0);
    let points = |lines: &[(Side, Vec<(f64, f64)>)]| -> Vec<(f64, f64)> {
        lines.iter().flat_map(|l| l.1.iter().copied()).collect()
    };
    let (tp, tf) = (points(&tree.lines), points(&tree.front));
    for (view, hand, tree) in [
        ("side", points(&drawn.lines), &tp),
        ("front", points(&drawn.front), &tf),
    ] {
        for p in hand {
            assert!(
                tree.iter()
                    .any(|&t| (t.0 - p.0).abs() < 1e-6 && (t.1 - p.1).abs() < 1e-6),
                "{view} view: the hand-drawn point {p:?} is not on the tree"
            );
        }
    }
}

/// `motion.png` of solo12's bound warm start with the tree frames: written
/// (look at it under rbdgen-figures in the system temporary folder).
#[test]
fn solo12_motion_png_is_drawn_from_the_tree() {
    let g = gait_file::load(Path::new("examples/gaits/solo12_bound.toml")).unwrap();
    let built = g
        .build(
            rbdgen::robots::solo12::Generated::new(),
            &defaults("solo12"),
        )
        .unwrap();
    let mut s = built.solver().unwrap();
    let run = Run::collect(&mut s, "solo12", "solo12 warm start", "full", "none");
    // what `rbdgen ddp --robot solo12 --gait` draws is the tree
    let frames = crate::ddp::gait::frames("solo12", &mut s);
    assert_eq!(frames.len(), s.states().len());
    assert!(frames == tree_frames(&model("solo12"), s.states()));
    check_tree("solo12", &s.states()[5]);
    let file = out_dir().join("solo12_motion.png");
    motion(&file, &run, &frames, 6).unwrap();
    let bytes = std::fs::read(&file).unwrap();
    assert!(bytes.starts_with(b"\x89PNG") && bytes.len() > 10_000);
}

fn stats(iteration: usize, cost: f64) -> IterationStats {
    IterationStats {
        iteration,
        outer: 0,
        cost,
        violation: 1e-3,
        switching: 1e-4,
        gaps: 0.0,
        grad: 1.0 / (1.0 + iteration as f64),
        reg: 1e-6,
        alpha: 1.0,
        dv_expected: 1.0,
        dv: 1.0,
        sweeps: 1,
        rollouts: 1,
        second_order: true,
        seconds: 0.01,
    }
}

#[test]
fn the_cost_panel_plots_costs_at_or_below_zero() {
    // a log-barrier cost: positive, then negative, then converged
    let costs = [12.0, 3.0, -0.5, -2.0, -2.4, -2.45, -2.45];
    let history: Vec<IterationStats> = costs
        .iter()
        .enumerate()
        .map(|(i, &c)| stats(i + 1, c))
        .collect();
    let s = cost_series(&history);
    assert_eq!(s.points.len(), costs.len());
    for (&(_, y), &c) in s.points.iter().zip(&costs) {
        assert!(y.is_finite() && y > 0.0, "{y}");
        // the cost minus its minimum, plus a floor of 1e-6 of the range
        assert!((y - (c + 2.45) - 1e-6 * 14.45).abs() < 1e-12, "{y} for {c}");
    }
    assert!(s.y_desc.contains("min"), "{}", s.y_desc);
    assert!(s.title.contains("minimum") && s.title.contains("floor"));
    // all equal and negative: still points (the floor)
    let flat: Vec<IterationStats> = (1..4).map(|i| stats(i, -3.0)).collect();
    assert!(cost_series(&flat).points.iter().all(|p| p.1 > 0.0));
    // positive costs: unchanged
    let pos: Vec<IterationStats> = (1..4).map(|i| stats(i, 1.0 / i as f64)).collect();
    let s = cost_series(&pos);
    assert!(s.points.iter().zip(&pos).all(|(p, h)| p.1 == h.cost));
    assert_eq!(s.y_desc, "cost (–)");
    let file = out_dir().join("negative_cost_convergence.png");
    convergence(&file, "negative costs", &history).unwrap();
    assert!(std::fs::read(&file).unwrap().starts_with(b"\x89PNG"));
}
