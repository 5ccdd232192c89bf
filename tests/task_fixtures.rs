//! `TaskSpace` against Pinocchio 4.1 (tests/fixtures/pinocchio/*.json,
//! `expected.frames`, `com`, `com_jacobian`, `moving_mass`): frame positions,
//! `LOCAL_WORLD_ALIGNED` linear Jacobians and velocities of the contact
//! points, `centerOfMass` and `jacobianCenterOfMass`, for the generic
//! backend on every fixture and for the generated robot on the shipped
//! models' fixtures (`model_NAME`), to 1e-9 relative per field (max-norm),
//! coordinates matched by name.

mod common;

use nalgebra::DMatrix;
use rbdgen::eval::contacts_of;
use rbdgen::with_robot;
use rbdgen_codegen::GenericRobot;
use rbdgen_runtime::{TaskKinematics, TaskSpace};
use serde::Deserialize;

const TOL: f64 = 1e-9;

type Fixture = common::fixtures::Fixture<Expected>;

#[derive(Deserialize)]
struct Expected {
    coords: Vec<String>,
    moving_mass: f64,
    frames: Vec<ExpectedFrame>,
    com: Vec<f64>,
    com_jacobian: Vec<Vec<f64>>,
}

#[derive(Deserialize)]
struct ExpectedFrame {
    position: Vec<f64>,
    jacobian: Vec<Vec<f64>>,
    velocity: Vec<f64>,
}

/// Compares `robot`'s task space at every case of `fx` with Pinocchio's;
/// returns the mismatches.
fn compare<R: TaskSpace>(robot: &mut R, fx: &Fixture, label: &str) -> Vec<String> {
    let mut failures = Vec::new();
    let n = robot.nv();
    let ours: Vec<String> = (0..n)
        .map(|i| robot.coordinate_name(i).to_string())
        .collect();
    for (k, case) in fx.cases.iter().enumerate() {
        let e = &case.expected;
        let mut check = |field: &str, got: &[f64], want: &[f64]| {
            let err = common::rel_err(got, want);
            if err.is_nan() || err > TOL {
                failures.push(format!("{label} case {k}: {field} relative error {err:e}"));
            }
        };
        let perm = common::fixtures::permutation(&fx.name, &ours, &e.coords);
        let q: Vec<f64> = ours.iter().map(|c| case.input.q[c]).collect();
        let v: Vec<f64> = ours.iter().map(|c| case.input.v[c]).collect();
        let nf = e.frames.len();
        assert!(robot.frames().len() >= nf, "{label}: frames");
        let t = 3 * robot.frames().len();
        let (mut pos, mut vel, mut com) = (vec![0.0; t], vec![0.0; t], [0.0; 3]);
        let mut pos_dq = DMatrix::zeros(t, n);
        let mut vel_dq = DMatrix::zeros(t, n);
        let mut com_dq = DMatrix::zeros(3, n);
        robot.task_kinematics(
            &q,
            &v,
            TaskKinematics {
                pos: &mut pos,
                vel: &mut vel,
                com: &mut com,
                pos_dq: pos_dq.as_view_mut(),
                vel_dq: vel_dq.as_view_mut(),
                com_dq: com_dq.as_view_mut(),
            },
        );
        // Pinocchio's column of each of our coordinates
        let row =
            |m: &[Vec<f64>], i: usize| -> Vec<f64> { perm.iter().map(|&j| m[i][j]).collect() };
        let ours_row =
            |m: &DMatrix<f64>, i: usize| -> Vec<f64> { m.row(i).iter().copied().collect() };
        for (f, want) in e.frames.iter().enumerate() {
            check(
                &format!("frame {f} position"),
                &pos[3 * f..3 * f + 3],
                &want.position,
            );
            check(
                &format!("frame {f} velocity"),
                &vel[3 * f..3 * f + 3],
                &want.velocity,
            );
            let got: Vec<f64> = (0..3).flat_map(|a| ours_row(&pos_dq, 3 * f + a)).collect();
            let want: Vec<f64> = (0..3).flat_map(|a| row(&want.jacobian, a)).collect();
            check(&format!("frame {f} jacobian"), &got, &want);
        }
        check("com", &com, &e.com);
        let got: Vec<f64> = (0..3).flat_map(|a| ours_row(&com_dq, a)).collect();
        let want: Vec<f64> = (0..3).flat_map(|a| row(&e.com_jacobian, a)).collect();
        check("com_jacobian", &got, &want);
        check("moving_mass", &[robot.total_mass()], &[e.moving_mass]);
    }
    failures
}

#[test]
fn generic_and_generated_task_space_match_pinocchio() {
    let paths = common::fixtures::paths();
    assert!(paths.len() >= 12, "expected the committed fixtures");
    let mut failures = Vec::new();
    let mut generated = 0;
    for path in &paths {
        let fx: Fixture = common::fixtures::read(path);
        let model = common::fixtures::model(&fx);
        let contacts = contacts_of(&model, &fx.cases[0].input).expect("fixture contacts");
        let mut robot = GenericRobot::with_contacts(model, contacts).expect("fixture links");
        failures.extend(compare(&mut robot, &fx, &fx.name));
        if let Some(shipped) = fx.name.strip_prefix("model_") {
            let got = with_robot!(shipped, |r| compare(
                &mut r,
                &fx,
                &format!("generated {shipped}")
            ));
            failures.extend(got.expect("a generated robot per shipped model"));
            generated += 1;
        }
    }
    assert!(generated >= 3, "the shipped models' fixtures");
    assert!(
        failures.is_empty(),
        "{} mismatches:\n{}",
        failures.len(),
        failures.join("\n")
    );
}
