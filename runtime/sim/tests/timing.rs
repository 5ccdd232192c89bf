//! The cost of one fine step (ignored: run with `--release -- --ignored
//! --nocapture`): the planar quadruped and ANYmal on the generic backend,
//! standing on all feet under joint PD.

mod common;

use common::*;
use rbdgen_codegen::GenericRobot;
use rbdgen_sim::{LinearPolicy, Plant, PlantOptions};
use std::time::Instant;

fn time_steps(robot: GenericRobot, q: &[f64], kp: f64, kd: f64, name: &str) {
    let mut probe = robot.clone();
    let ground = foot_heights_3d(&mut probe, q);
    let options = PlantOptions {
        ground_height: ground,
        ..PlantOptions::default()
    };
    let policy = LinearPolicy::pd(&robot, q, kp, kd);
    let nv = q.len();
    let mut plant = Plant::new(robot, q, &vec![0.0; nv], options).unwrap();
    plant.advance(&policy, 0.1).unwrap();
    let n = 2000;
    let start = Instant::now();
    plant.advance(&policy, n as f64 * plant.dt()).unwrap();
    let per = start.elapsed().as_secs_f64() / n as f64;
    println!(
        "{name}: {:.1} µs per fine step ({} feet active)",
        per * 1e6,
        plant.active_mask().count_ones()
    );
}

/// The lowest contact's world z (any axes layout: z is each contact's last row).
fn foot_heights_3d(r: &mut GenericRobot, q: &[f64]) -> f64 {
    use rbdgen_runtime::Robot;
    let mut p = vec![0.0; r.contact_rows()];
    r.contact_positions(q, &mut p);
    let mut row = 0;
    let mut low = f64::INFINITY;
    for c in r.contacts() {
        row += c.axes.count();
        low = low.min(p[row - 1]);
    }
    low
}

#[test]
#[ignore]
fn step_cost() {
    time_steps(
        quadruped(false),
        &stand_pose(),
        200.0,
        1.5,
        "planar_quadruped",
    );
    let anymal = GenericRobot::new(model("anymal"));
    let q = [
        0.0, 0.0, 0.4792, 0.0, 0.0, 0.0, -0.1, 0.7, -1.0, 0.1, 0.7, -1.0, -0.1, -0.7, 1.0, 0.1,
        -0.7, 1.0,
    ];
    time_steps(anymal, &q, 200.0, 2.0, "anymal");
}
