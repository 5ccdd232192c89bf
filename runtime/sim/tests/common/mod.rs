//! What the plant tests share: the shipped models on the generic backend,
//! the planar quadruped's standing pose and its ground.

#![allow(dead_code)]

use rbdgen_codegen::{GenericRobot, Model, load};
use rbdgen_runtime::{Frame, Robot};
use rbdgen_sim::{LinearPolicy, PlantOptions};

pub fn model(name: &str) -> Model {
    load(format!(
        "{}/../../models/{name}.urdf",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

/// The planar quadruped, optionally with a frame at each knee (the shank
/// link's origin) for the fall detector.
pub fn quadruped(knees: bool) -> GenericRobot {
    let mut m = model("planar_quadruped");
    if knees {
        for leg in ["front", "back"] {
            m.frames.push(Frame {
                name: format!("{leg}_knee"),
                link: format!("{leg}_shank"),
                point: [0.0, 0.0, 0.0],
            });
        }
    }
    GenericRobot::new(m)
}

/// A symmetric crouch, trunk level at z = 0 (q = x, z, pitch, front hip,
/// knee, back hip, knee).
pub fn stand_pose() -> Vec<f64> {
    let (hip, knee) = (0.3 * std::f64::consts::PI, -0.6 * std::f64::consts::PI);
    vec![0.0, 0.0, 0.0, hip, knee, hip, knee]
}

/// World z of each foot at `q`.
pub fn foot_heights<R: Robot>(r: &mut R, q: &[f64]) -> Vec<f64> {
    let mut p = vec![0.0; r.contact_rows()];
    r.contact_positions(q, &mut p);
    p.chunks(2).map(|c| c[1]).collect()
}

/// `|Jc v|_∞` of every contact.
pub fn foot_speed<R: Robot>(r: &mut R, q: &[f64], v: &[f64]) -> f64 {
    let mut jc = nalgebra::DMatrix::zeros(r.contact_rows(), r.nv());
    r.contact_jacobian(q, jc.as_view_mut());
    (jc * nalgebra::DVector::from_column_slice(v)).amax()
}

/// Options with the ground `drop` below the standing pose's feet.
pub fn drop_options(r: &mut GenericRobot, drop: f64) -> PlantOptions {
    let feet = foot_heights(r, &stand_pose());
    PlantOptions {
        ground_height: feet[0] - drop,
        ..PlantOptions::default()
    }
}

/// Joint PD about the standing pose: stiff enough to carry 8 kg on two
/// legs with a few degrees of sag; its damping is bounded by the explicit
/// step: a shank's joint inertia is about 1e-3 kg m², and `kd dt / I`
/// must stay below 2 (here 1.5).
pub fn stand_policy(r: &GenericRobot) -> LinearPolicy {
    LinearPolicy::pd(r, &stand_pose(), 200.0, 1.5)
}
