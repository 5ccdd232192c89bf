//! Writes Crocoddyl's warm start for one of its ANYmal gaits — the standing
//! state `runtime/gaits/data/anymal.standing.json` at every node, and per running node
//! the quasi-static controls (the least-norm `(u, λ)` with
//! `S u + Jcᵀ λ = g(q0)` over that node's support feet; none at impacts) —
//! in Pinocchio's convention (`rbdgen::pinocchio_export`), for
//! `scripts/crocoddyl_eval.py`:
//!
//!     cargo run --example anymal_warm_start -- bounding OUT.json
//!
//! Gaits (Crocoddyl's node sequences, `docs/crocoddyl-gaits.md`): bounding,
//! walking, jumping.

use nalgebra::{DMatrix, DVector};
use rbdgen::pinocchio_export::PinocchioLayout;
use rbdgen::robots::anymal::Generated;
use rbdgen_gaits::problems::anymal::standing_state;
use rbdgen_runtime::Robot;

/// Feet in the sidecar's (the contact rows') order.
const LF: usize = 0;
const RF: usize = 1;
const LH: usize = 2;
const RH: usize = 3;
const ALL: &[usize] = &[LF, RF, LH, RH];

/// `None` = an impact node; `Some(feet)` = a running node on those feet.
fn sequence(gait: &str) -> Option<Vec<Option<&'static [usize]>>> {
    let run = |n: usize, feet: &'static [usize]| vec![Some(feet); n];
    let mut s = Vec::new();
    match gait {
        "bounding" => {
            s.extend(run(5, ALL));
            s.extend(run(25, &[LH, RH]));
            s.push(None);
            s.extend(run(5, ALL));
            s.extend(run(25, &[LF, RF]));
            s.push(None);
        }
        "walking" => {
            for (swing_a, swing_b) in [
                (&[LF, RF, LH][..], &[LF, LH, RH][..]),
                (&[LF, RF, RH][..], &[RF, LH, RH][..]),
            ] {
                s.extend(run(2, ALL));
                s.extend(run(25, swing_a));
                s.push(None);
                s.extend(run(25, swing_b));
                s.push(None);
            }
        }
        "jumping" => {
            s.extend(run(10, ALL));
            s.extend(run(40, &[]));
            s.push(None);
            s.extend(run(9, ALL));
        }
        _ => return None,
    }
    Some(s)
}

fn quasi_static(robot: &mut Generated, q: &[f64], feet: &[usize]) -> Vec<f64> {
    let nv = robot.nv();
    let act = robot.actuated().to_vec();
    let mut g = vec![0.0; nv];
    robot.bias(q, &vec![0.0; nv], &mut g);
    let mut jc = DMatrix::zeros(robot.contact_rows(), nv);
    robot.contact_jacobian(q, jc.as_view_mut());
    let cols = act.len() + 3 * feet.len();
    let mut a = DMatrix::zeros(nv, cols);
    for (k, &i) in act.iter().enumerate() {
        a[(i, k)] = 1.0;
    }
    for (m, &f) in feet.iter().enumerate() {
        for r in 0..3 {
            for j in 0..nv {
                a[(j, act.len() + 3 * m + r)] = jc[(3 * f + r, j)];
            }
        }
    }
    let y = a
        .svd(true, true)
        .solve(&DVector::from_column_slice(&g), 1e-10)
        .expect("SVD with both factors");
    y.as_slice()[..act.len()].to_vec()
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let usage = "usage: anymal_warm_start bounding|walking|jumping OUT.json";
    let (Some(gait), Some(out)) = (args.first(), args.get(1)) else {
        eprintln!("{usage}");
        std::process::exit(2);
    };
    let Some(seq) = sequence(gait) else {
        eprintln!("unknown gait '{gait}'; {usage}");
        std::process::exit(2);
    };
    let layout = PinocchioLayout::shipped("anymal")
        .expect("anymal is shipped")
        .unwrap_or_else(|e| {
            eprintln!("{e}");
            std::process::exit(1)
        });
    let x0 = standing_state(&Generated::new()).expect("the shipped ANYmal stands");
    let mut robot = Generated::new();
    let nv = robot.nv();
    let mut us = Vec::new();
    let mut nodes = Vec::new();
    for node in &seq {
        match node {
            Some(feet) => {
                us.push(quasi_static(&mut robot, &x0[..nv], feet));
                nodes.push("running".to_string());
            }
            None => {
                us.push(Vec::new());
                nodes.push("impact".to_string());
            }
        }
    }
    let xs = vec![x0; seq.len() + 1];
    let result = layout
        .trajectory("anymal", &xs, &us, &nodes)
        .and_then(|t| t.to_json());
    match result.map(|json| std::fs::write(out, json)) {
        Ok(Ok(())) => println!("wrote {out}: {gait}, {} nodes", seq.len()),
        Ok(Err(e)) => {
            eprintln!("cannot write {out}: {e}");
            std::process::exit(1)
        }
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(1)
        }
    }
}
