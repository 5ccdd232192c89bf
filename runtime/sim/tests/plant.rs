//! The plant on the generic backend: energy without contacts, a drop onto
//! the ground (touchdown at the crossing step, zero foot velocity after the
//! impact, standing under PD with the weight on the feet), falls, pushes,
//! noise and typed errors.

mod common;

use common::*;
use rbdgen_codegen::GenericRobot;
use rbdgen_runtime::{GRAVITY, Robot, TaskKinematics, TaskSpace};
use rbdgen_sim::{
    EventKind, FallOptions, FallReason, LinearPolicy, Plant, PlantError, PlantOptions, Push,
    SensorNoise, Status,
};

/// Total energy `½ vᵀ H v + m g c_z` of a robot.
fn energy(r: &mut GenericRobot, q: &[f64], v: &[f64]) -> f64 {
    let n = r.nv();
    let mut h = nalgebra::DMatrix::zeros(n, n);
    r.mass_matrix(q, h.as_view_mut());
    let v = nalgebra::DVector::from_column_slice(v);
    let nf = r.frames().len();
    let (mut pos, mut vel, mut com) = (vec![0.0; 3 * nf], vec![0.0; 3 * nf], [0.0; 3]);
    let (mut a, mut b, mut c) = (
        nalgebra::DMatrix::zeros(3 * nf, n),
        nalgebra::DMatrix::zeros(3 * nf, n),
        nalgebra::DMatrix::zeros(3, n),
    );
    r.task_kinematics(
        q,
        v.as_slice(),
        TaskKinematics {
            pos: &mut pos,
            vel: &mut vel,
            com: &mut com,
            pos_dq: a.as_view_mut(),
            vel_dq: b.as_view_mut(),
            com_dq: c.as_view_mut(),
        },
    );
    0.5 * v.dot(&(h * &v)) + r.total_mass() * GRAVITY * com[2]
}

/// The largest energy error over 1 s of a zero-torque swing of the free
/// 4-link pendulum at step `dt`, relative to the swing's energy scale.
fn pendulum_energy_error(dt: f64) -> f64 {
    let robot = GenericRobot::with_contacts(model("pendubot_4"), vec![]).unwrap();
    let mut probe = robot.clone();
    let q0 = [1.0, -0.5, 0.3, 0.2];
    let options = PlantOptions {
        dt,
        ..PlantOptions::default()
    };
    let mut plant = Plant::new(robot, &q0, &[0.0; 4], options).unwrap();
    let e0 = energy(&mut probe, &q0, &[0.0; 4]);
    // scale: the potential energy drop from this pose to hanging straight down
    let scale = e0
        - energy(
            &mut probe,
            &[-std::f64::consts::FRAC_PI_2, 0.0, 0.0, 0.0],
            &[0.0; 4],
        );
    let (u, mut worst) = ([0.0], 0.0f64);
    for _ in 0..(1.0 / dt).round() as usize {
        plant.step(&u).unwrap();
        let e = energy(&mut probe, plant.q(), plant.v());
        worst = worst.max((e - e0).abs() / scale.abs());
    }
    worst
}

#[test]
fn energy_is_conserved_to_first_order_without_contacts() {
    let (e1, e2) = (pendulum_energy_error(1e-3), pendulum_energy_error(5e-4));
    // symplectic Euler keeps the energy error bounded and O(dt): a few
    // per cent of the swing's energy at 1 ms (a fast 4-link swing), about halving with the step
    // (ratio 2 for first order; 1.6–2.4 leaves room for the oscillating error)
    assert!(e1 < 0.1, "energy error {e1} at 1 ms, {e2} at 0.5 ms");
    let ratio = e1 / e2;
    assert!(
        (1.6..2.4).contains(&ratio),
        "errors {e1} (1 ms) / {e2} (0.5 ms) = {ratio}"
    );
}

#[test]
fn a_drop_lands_at_the_crossing_step_and_stands_under_pd() {
    let mut robot = quadruped(false);
    let mut probe = robot.clone();
    let options = drop_options(&mut robot, 0.05);
    let ground = options.ground_height;
    let policy = stand_policy(&robot);
    let mut plant = Plant::new(robot, &stand_pose(), &[0.0; 7], options).unwrap();
    assert_eq!(plant.active_mask(), 0, "5 cm up: no foot starts active");
    let mut prev_feet = foot_heights(&mut probe, plant.q());
    let mut landed = [None; 2];
    while landed.iter().any(Option::is_none) {
        let n_events = plant.events().len();
        assert_eq!(plant.step_policy(&policy).unwrap(), Status::Running);
        let feet = foot_heights(&mut probe, plant.q());
        for e in &plant.events()[n_events..] {
            if let EventKind::Touchdown { contact, impulse } = e.kind {
                // the step that crossed: above the ground before, at or below after
                assert!(prev_feet[contact] > ground && feet[contact] <= ground);
                assert!(impulse > 0.0);
                landed[contact] = Some(e.time);
                // the impact map leaves the feet still (to rounding of ~1 m/s)
                assert!(foot_speed(&mut probe, plant.q(), plant.v()) < 1e-9);
            }
        }
        for (k, l) in landed.iter().enumerate() {
            assert_eq!(plant.is_active(k), l.is_some());
        }
        prev_feet = feet;
        assert!(plant.time() < 0.5, "no touchdown in 0.5 s");
    }
    // legs held rigid in free fall: both land together after
    // sqrt(2 · 0.05 / g) = 0.101 s, give or take the step and the penetration
    let fall_time = (2.0 * 0.05 / GRAVITY).sqrt();
    for t in landed.map(Option::unwrap) {
        assert!(
            (t - fall_time).abs() <= 2e-3,
            "touchdown at {t} s, free fall {fall_time} s"
        );
    }
    plant.advance(&policy, 4.0).unwrap();
    assert_eq!(plant.status(), Status::Running);
    assert_eq!(plant.active_mask(), 0b11, "both feet stay on the ground");
    // at rest: PD damping has had 4 s (time constants below 0.1 s)
    let speed = plant.v().iter().fold(0.0f64, |a, v| a.max(v.abs()));
    // a lightly damped trunk mode (kd is bounded by the step) is still
    // decaying: below 1e-3 (m or rad)/s, i.e. 4 µm per 4 ms
    assert!(speed < 1e-3, "still moving at {speed}");
    // the feet carry the weight: Σ f_z = m g + m a_z, |a_z| ≤ ω |v| with the
    // residual mode's ω ~ 30 rad/s, i.e. below 1e-2 of the weight
    let weight = probe.total_mass() * GRAVITY;
    let (f0, f1) = (plant.normal_force(0), plant.normal_force(1));
    assert!(f0 > 0.0 && f1 > 0.0);
    assert!(
        ((f0 + f1) - weight).abs() < 1e-2 * weight,
        "{f0} + {f1} vs {weight}"
    );
    // the feet did not drift: within the touchdown's penetration (≤ dt |v_z| = 1 mm)
    for z in foot_heights(&mut probe, plant.q()) {
        assert!(
            z <= ground && z > ground - 1.1e-3,
            "foot at {z}, ground {ground}"
        );
    }
    assert!(plant.log().len() >= 2000);
}

#[test]
fn without_torques_it_falls_and_the_detector_says_why() {
    let mut robot = quadruped(true);
    let options = drop_options(&mut robot, 0.05);
    let ground = options.ground_height;
    let trunk = PlantOptions {
        fall: FallOptions {
            min_trunk_height: Some(ground + 0.1),
            max_tilt: Some(1.0),
        },
        ..options.clone()
    };
    let zero = LinearPolicy::zeros(4, 7);
    let mut plant = Plant::new(robot.clone(), &stand_pose(), &[0.0; 7], trunk).unwrap();
    let status = plant.advance(&zero, 3.0).unwrap();
    let Status::Fallen { reason, time } = status else {
        panic!("did not fall: {status:?}");
    };
    assert!(matches!(reason, FallReason::TrunkLow { height } if height < ground + 0.1));
    assert_eq!(plant.time(), time);
    assert!(matches!(
        plant.events().last().unwrap().kind,
        EventKind::Fall(_)
    ));
    // it stopped: another step changes nothing
    let q = plant.q().to_vec();
    assert_eq!(plant.step(&[0.0; 4]).unwrap(), status);
    assert_eq!(plant.q(), &q[..]);

    // the knees (non-foot frames) reach the ground before the trunk is low
    let mut plant = Plant::new(robot, &stand_pose(), &[0.0; 7], options).unwrap();
    assert_eq!(plant.watch_frames(None).unwrap(), 2);
    let Status::Fallen { reason, .. } = plant.advance(&zero, 3.0).unwrap() else {
        panic!("did not fall");
    };
    let FallReason::FrameBelowGround { frame, height } = reason else {
        panic!("{reason:?}");
    };
    assert!(plant.frame_name(frame).unwrap().ends_with("_knee"));
    assert!(height < ground);
}

#[test]
fn a_push_changes_the_trunk_velocity_in_flight_and_keeps_stance_feet_still() {
    // in flight (1 m up): exactly the requested change, nothing else
    let mut robot = quadruped(false);
    let mut probe = robot.clone();
    let high = drop_options(&mut robot, 1.0);
    let dv = [0.3, 0.0, 0.1];
    let options = PlantOptions {
        pushes: vec![Push { time: 0.01, dv }],
        ..high
    };
    let mut plant = Plant::new(robot.clone(), &stand_pose(), &[0.0; 7], options).unwrap();
    let policy = stand_policy(&robot);
    plant.advance(&policy, 0.02).unwrap();
    let push = plant.events().iter().find_map(|e| match e.kind {
        EventKind::Push { requested, applied } => Some((e.time, requested, applied)),
        _ => None,
    });
    let (t, requested, applied) = push.expect("the push happened");
    assert!((t - 0.01).abs() < 1e-12);
    assert_eq!(requested, dv);
    // no foot touches, so no projection: the root velocity moved by dv to rounding
    for a in [0, 2] {
        assert!((applied[a] - dv[a]).abs() < 1e-15);
    }
    let before = plant.v().to_vec();
    assert_eq!(
        plant.apply_push([-0.2, 0.0, 0.0]).unwrap(),
        [-0.2, 0.0, 0.0]
    );
    assert_eq!(plant.v()[0], before[0] - 0.2);
    assert_eq!(&plant.v()[1..], &before[1..]);

    // standing (ground at the feet): the stance feet stay still
    let standing = drop_options(&mut robot, 0.0);
    let ground = standing.ground_height;
    let mut plant = Plant::new(robot, &stand_pose(), &[0.0; 7], standing).unwrap();
    assert_eq!(plant.active_mask(), 0b11, "feet on the ground start active");
    plant.advance(&policy, 0.5).unwrap();
    let feet0 = foot_heights(&mut probe, plant.q());
    let applied = plant.apply_push([0.3, 0.0, 0.0]).unwrap();
    // the impulse through the feet takes part of it back (the legs are
    // pinned at the feet), and leaves them still (rounding of ~0.3 m/s)
    assert!(applied[0] > 0.0 && applied[0] < 0.3, "{applied:?}");
    assert!(foot_speed(&mut probe, plant.q(), plant.v()) < 1e-10);
    let n_events = plant.events().len();
    plant.advance(&policy, 0.02).unwrap();
    // the feet that stayed on the ground did not drift: the per-step
    // position error is second order, (dt |v|)² κ ≈ (0.3 mm)² / 0.2 m ≈
    // 0.5 µm, so ≤ 10 µm over 20 steps (a free foot at 0.3 m/s would move 6 mm)
    let lifted = |k| {
        plant.events()[n_events..]
            .iter()
            .any(|e| e.kind == EventKind::LiftOff { contact: k })
    };
    let feet = foot_heights(&mut probe, plant.q());
    let mut still = 0;
    for k in 0..2 {
        if !lifted(k) {
            still += 1;
            assert!(
                (feet[k] - feet0[k]).abs() < 2e-5,
                "{} -> {}",
                feet0[k],
                feet[k]
            );
        }
    }
    assert!(still > 0, "both feet lifted off");
    assert!(feet0.iter().all(|&z| z <= ground + 1e-5));
}

#[test]
fn sensor_noise_is_reproducible_and_has_the_asked_deviation() {
    let robot = quadruped(false);
    let noisy = |seed| PlantOptions {
        ground_height: -10.0,
        noise: Some(SensorNoise::uniform(7, 0.01, 0.1, seed)),
        ..PlantOptions::default()
    };
    let q = stand_pose();
    let mut a = Plant::new(robot.clone(), &q, &[0.0; 7], noisy(7)).unwrap();
    let mut b = Plant::new(robot.clone(), &q, &[0.0; 7], noisy(7)).unwrap();
    let mut c = Plant::new(robot.clone(), &q, &[0.0; 7], noisy(8)).unwrap();
    let mut clean = Plant::new(robot, &q, &[0.0; 7], PlantOptions::default()).unwrap();
    assert_eq!(clean.measure()[..7], q[..]);
    let (mut sum, mut sq, n) = (0.0, 0.0, 2000);
    for _ in 0..n {
        let xa = a.measure().to_vec();
        assert_eq!(xa, b.measure());
        assert_ne!(xa, c.measure());
        for (i, x) in xa.iter().enumerate() {
            let (truth, std) = if i < 7 { (q[i], 0.01) } else { (0.0, 0.1) };
            let z = (x - truth) / std;
            sum += z;
            sq += z * z;
        }
    }
    // 28 000 standard normal draws: mean within 4/sqrt(N) = 0.024, variance
    // within 5 % (its standard error is sqrt(2/N) = 0.85 %)
    let m = 14.0 * n as f64;
    assert!((sum / m).abs() < 4.0 / m.sqrt());
    assert!((sq / m - 1.0).abs() < 0.05);
}

#[test]
fn bad_inputs_are_typed_errors() {
    let robot = quadruped(false);
    let q = stand_pose();
    let err = |o: PlantOptions| Plant::new(robot.clone(), &q, &[0.0; 7], o).err().unwrap();
    assert!(matches!(
        err(PlantOptions {
            dt: 0.0,
            ..Default::default()
        }),
        PlantError::Option { option: "dt", .. }
    ));
    let planar_y = PlantOptions {
        pushes: vec![Push {
            time: 0.0,
            dv: [0.0, 1.0, 0.0],
        }],
        ..Default::default()
    };
    assert!(matches!(
        err(planar_y),
        PlantError::Option {
            option: "pushes",
            ..
        }
    ));
    assert!(matches!(
        Plant::new(robot.clone(), &q[..3], &[0.0; 7], PlantOptions::default()),
        Err(PlantError::Size { what: "q0", .. })
    ));
    let options = PlantOptions {
        ground_height: -10.0,
        ..Default::default()
    };
    let mut plant = Plant::new(robot, &q, &[0.0; 7], options).unwrap();
    match plant.step(&[0.0, f64::NAN, 0.0, 0.0]) {
        Err(PlantError::NonFinite { quantity, .. }) => assert_eq!(quantity, "u[front_knee]"),
        other => panic!("{other:?}"),
    }
    // a huge torque makes the state overflow: an error naming it, state kept
    let before = plant.q().to_vec();
    let e = plant.step(&[1e308, 1e308, 1e308, 1e308]).unwrap_err();
    assert!(
        matches!(
            e,
            PlantError::NonFinite { .. } | PlantError::Dynamics { .. }
        ),
        "{e}"
    );
    assert_eq!(plant.q(), &before[..]);
}
