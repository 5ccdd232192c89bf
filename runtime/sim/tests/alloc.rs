//! No allocation inside a step: a drop with a touchdown, PD control through
//! `step_policy`, sensor noise, a scheduled push, watched frames and the
//! log, all counted by a global allocator.

mod common;

use common::*;
use rbdgen_sim::{EventKind, Plant, PlantOptions, Push, SensorNoise};
use rbdgen_testkit::alloc::allocations_in;

rbdgen_testkit::count_allocations!();

#[test]
fn no_step_allocates() {
    let mut robot = quadruped(true);
    let options = PlantOptions {
        noise: Some(SensorNoise::uniform(7, 1e-4, 1e-3, 3)),
        pushes: vec![Push {
            time: 0.3,
            dv: [0.2, 0.0, 0.0],
        }],
        ..drop_options(&mut robot, 0.05)
    };
    let policy = stand_policy(&robot);
    let mut plant = Plant::new(robot, &stand_pose(), &[0.0; 7], options).unwrap();
    plant.watch_frames(None).unwrap();
    let n = allocations_in(|| {
        plant.advance(&policy, 0.5).unwrap();
    });
    assert_eq!(n, 0, "{n} allocations in 500 steps");
    let kinds: Vec<_> = plant.events().iter().map(|e| e.kind).collect();
    assert!(
        kinds
            .iter()
            .any(|k| matches!(k, EventKind::Touchdown { .. }))
    );
    assert!(kinds.iter().any(|k| matches!(k, EventKind::Push { .. })));
    assert_eq!(plant.log().len(), 500);
}
