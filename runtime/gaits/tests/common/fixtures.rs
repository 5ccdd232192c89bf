//! ANYmal on the generic backend from its example-robot-data URDF fixture,
//! and Crocoddyl's bound on it shortened.

use rbdgen_codegen::{LoadOptions, load_with};
use rbdgen_runtime::RootKind;

/// ANYmal from its example-robot-data URDF fixture on the generic backend:
/// floating root, the four feet (`anymal::FEET`) as point contacts at the
/// foot links' origins, xyz.
pub fn generic_anymal() -> rbdgen_codegen::GenericRobot {
    let model = load_with(
        super::repo("tests/fixtures/urdf/anymal.urdf"),
        &LoadOptions {
            root: Some(RootKind::Floating),
            ..Default::default()
        },
    )
    .unwrap();
    let contacts = rbdgen_gaits::problems::anymal::FEET
        .iter()
        .map(|f| rbdgen_runtime::Contact {
            name: f.to_string(),
            link: f.to_string(),
            point: [0.0; 3],
            axes: rbdgen_runtime::Axes::parse("xyz").unwrap(),
        })
        .collect();
    rbdgen_codegen::GenericRobot::with_contacts(model, contacts).unwrap()
}

/// Crocoddyl's ANYmal bound shortened to 3 step and 2 support knots on
/// [`generic_anymal`], from the standing state.
pub fn short_anymal_bound() -> rbdgen_ddp::ShootingProblem<rbdgen_codegen::GenericRobot> {
    use rbdgen_gaits::problems::anymal::{self, GaitSpec};
    let robot = generic_anymal();
    let x0 = anymal::standing_state(&robot).unwrap();
    let spec = GaitSpec {
        step_knots: 3,
        support_knots: 2,
        ..GaitSpec::bounding()
    };
    anymal::bounding(robot, &x0, spec).unwrap()
}

/// [`short_anymal_bound`] and its quasi-static controls (to roll out:
/// single shooting).
pub fn short_anymal_bound_controls() -> (
    rbdgen_ddp::ShootingProblem<rbdgen_codegen::GenericRobot>,
    Vec<nalgebra::DVector<f64>>,
) {
    let mut problem = short_anymal_bound();
    let (_, us) = rbdgen_gaits::problems::crocoddyl_phases::quasi_static(&mut problem);
    (problem, us)
}
