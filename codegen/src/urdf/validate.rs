//! Validation of what urdf-rs read: unique names, finite numbers in range,
//! physical inertias, supported joint types, consistent limits, links that
//! exist, and a tree (one root, one parent per link). Every problem is
//! reported, each with the element's line and a fix.

use super::precheck::ElementLines;
use crate::model::bounds::range_rule;
pub use crate::model::bounds::{ANGLE_MAX, INERTIA_MAX, LENGTH_MAX, MASS_MAX, MASS_MIN};
use crate::model::error::{Diagnostic, DiagnosticKind, Warning};
use crate::model::sidecar::{InertiaPolicy, MimicPolicy, Sidecar};
use std::collections::HashMap;
use std::path::Path;

/// Relative part of the PSD tolerance on `<inertia>` (times the largest |entry|).
const INERTIA_PSD_REL_TOL: f64 = 1e-9;
/// Absolute floor of the PSD tolerance on `<inertia>`, in kg·m².
const INERTIA_PSD_ABS_TOL: f64 = 1e-12;

/// An accepted range of magnitudes (see [`range_rule`]).
#[derive(Clone, Copy)]
struct Range {
    min: f64,
    max: f64,
    unit: &'static str,
}

const LENGTH: Range = Range {
    min: 0.0,
    max: LENGTH_MAX,
    unit: "m",
};
const ANGLE: Range = Range {
    min: 0.0,
    max: ANGLE_MAX,
    unit: "rad",
};
const MASS: Range = Range {
    min: MASS_MIN,
    max: MASS_MAX,
    unit: "kg",
};
const INERTIA: Range = Range {
    min: 0.0,
    max: INERTIA_MAX,
    unit: "kg m^2",
};
/// Any normal number (subnormals refused).
const ANY: Range = Range {
    min: 0.0,
    max: f64::MAX,
    unit: "",
};

/// Euclidean norm of a finite 3-vector, without overflow or underflow.
pub(super) fn axis_norm(v: &[f64; 3]) -> f64 {
    let big = v.iter().fold(0.0f64, |m, a| m.max(a.abs()));
    if big == 0.0 {
        return 0.0;
    }
    big * v.iter().map(|a| (a / big) * (a / big)).sum::<f64>().sqrt()
}

fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn joint_type_name(t: &urdf_rs::JointType) -> &'static str {
    match t {
        urdf_rs::JointType::Revolute => "revolute",
        urdf_rs::JointType::Continuous => "continuous",
        urdf_rs::JointType::Prismatic => "prismatic",
        urdf_rs::JointType::Fixed => "fixed",
        urdf_rs::JointType::Floating => "floating",
        urdf_rs::JointType::Planar => "planar",
        urdf_rs::JointType::Spherical => "spherical",
    }
}

/// Collects the problems of one file.
pub(super) struct Checker<'a> {
    pub(super) file: &'a Path,
    pub(super) lines: &'a ElementLines,
    pub(super) problems: Vec<Diagnostic>,
    pub(super) warnings: Vec<Warning>,
    /// Links whose rotational inertia is replaced (`inertia = "project"`).
    pub(super) projected: Vec<(String, [[f64; 3]; 3])>,
}

impl Checker<'_> {
    pub(super) fn warn(&mut self, line: Option<u32>, message: String) {
        self.warnings.push(Warning {
            file: self.file.to_path_buf(),
            line,
            message,
        });
    }

    pub(super) fn push(&mut self, line: Option<u32>, kind: DiagnosticKind) {
        self.problems.push(Diagnostic {
            file: self.file.to_path_buf(),
            line,
            kind,
        });
    }

    /// Reports each number of `values` outside its range.
    fn ranges(
        &mut self,
        line: Option<u32>,
        element: &str,
        what: &str,
        values: &[f64],
        range: Range,
    ) {
        if let Some((value, rule)) = values
            .iter()
            .find_map(|&x| range_rule(x, range.min, range.max, range.unit).map(|r| (x, r)))
        {
            self.push(
                line,
                DiagnosticKind::OutOfRange {
                    element: element.to_string(),
                    what: what.to_string(),
                    value,
                    rule,
                },
            );
        }
    }
}

/// Validates `robot`; returns the name of its root link when the links form
/// one tree (problems are in `ck` either way).
pub(super) fn validate<'r>(
    robot: &'r urdf_rs::Robot,
    sidecar: &Sidecar,
    ck: &mut Checker<'_>,
) -> Option<&'r str> {
    if robot.links.is_empty() {
        ck.push(None, DiagnosticKind::NoLinks);
        return None;
    }
    let link_index = names(robot, ck);
    for l in &robot.links {
        link_numbers(l, sidecar.inertia, ck);
    }
    for j in &robot.joints {
        joint(j, &link_index, sidecar, ck);
    }
    topology(robot, ck)
}

/// Duplicate link and joint names; the index of each link by name.
fn names<'r>(robot: &'r urdf_rs::Robot, ck: &mut Checker<'_>) -> HashMap<&'r str, usize> {
    let lines = ck.lines;
    let mut link_index: HashMap<&str, usize> = HashMap::new();
    let mut seen_links: HashMap<&str, usize> = HashMap::new();
    for (i, l) in robot.links.iter().enumerate() {
        let k = seen_links.entry(&l.name).or_insert(0);
        *k += 1;
        if link_index.insert(&l.name, i).is_some() {
            ck.push(
                lines.nth_link(&l.name, *k - 1),
                DiagnosticKind::DuplicateLink {
                    link: l.name.clone(),
                },
            );
        }
    }
    let mut seen_joints: HashMap<&str, usize> = HashMap::new();
    for j in &robot.joints {
        let k = seen_joints.entry(&j.name).or_insert(0);
        *k += 1;
        if *k > 1 {
            ck.push(
                lines.nth_joint(&j.name, *k - 1),
                DiagnosticKind::DuplicateJoint {
                    joint: j.name.clone(),
                },
            );
        }
    }
    link_index
}

/// A link's `<inertial>`: finite, in range, a physical inertia.
fn link_numbers(l: &urdf_rs::Link, policy: InertiaPolicy, ck: &mut Checker<'_>) {
    let el = format!("link '{}' <inertial>", l.name);
    let line = ck.lines.link(&l.name);
    let inl = &l.inertial;
    if !finite3(&inl.origin.xyz) || !finite3(&inl.origin.rpy) {
        ck.push(
            line,
            DiagnosticKind::NonFinite {
                element: el.clone(),
                what: "<origin> xyz/rpy".into(),
            },
        );
    } else {
        ck.ranges(line, &el, "<origin> xyz", &inl.origin.xyz[..], LENGTH);
        ck.ranges(line, &el, "<origin> rpy", &inl.origin.rpy[..], ANGLE);
    }
    if !inl.mass.value.is_finite() {
        ck.push(
            line,
            DiagnosticKind::NonFinite {
                element: el.clone(),
                what: "<mass> value".into(),
            },
        );
    } else if inl.mass.value < 0.0 {
        ck.push(
            line,
            DiagnosticKind::NegativeMass {
                link: l.name.clone(),
                mass: inl.mass.value,
            },
        );
    } else {
        ck.ranges(line, &el, "<mass> value", &[inl.mass.value], MASS);
    }
    let it = &inl.inertia;
    let vals = [it.ixx, it.ixy, it.ixz, it.iyy, it.iyz, it.izz];
    if vals.iter().any(|x| !x.is_finite()) {
        ck.push(
            line,
            DiagnosticKind::NonFinite {
                element: el,
                what: "<inertia>".into(),
            },
        );
        return;
    }
    let before = ck.problems.len();
    ck.ranges(line, &el, "an <inertia> entry", &vals, INERTIA);
    if ck.problems.len() > before {
        return;
    }
    let m = nalgebra::Matrix3::new(
        it.ixx, it.ixy, it.ixz, it.ixy, it.iyy, it.iyz, it.ixz, it.iyz, it.izz,
    );
    let eig = m.symmetric_eigen();
    let min = eig.eigenvalues.min();
    let scale = vals.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    // Relative tolerance for round-off on a real tensor, plus an absolute
    // floor (kg·m²) so noise on a negligible tensor (iCub: -2.4e-35 on an
    // all-but-zero inertia) is accepted. See `DiagnosticKind::BadInertia`.
    if min < -(INERTIA_PSD_REL_TOL * scale + INERTIA_PSD_ABS_TOL) {
        let what = format!(
            "link '{}' has an <inertia> that is not positive semi-definite (smallest eigenvalue {min:e} kg m^2, largest |entry| {scale:e})",
            l.name
        );
        match policy {
            InertiaPolicy::Strict => ck.push(
                line,
                DiagnosticKind::BadInertia {
                    link: l.name.clone(),
                    min_eigenvalue: min,
                },
            ),
            InertiaPolicy::Keep => {
                ck.warn(line, format!("{what}; kept as given (inertia = \"keep\")"))
            }
            InertiaPolicy::Project => {
                let mut d = eig.eigenvalues;
                d.iter_mut().for_each(|x| *x = x.max(0.0));
                let p = eig.eigenvectors
                    * nalgebra::Matrix3::from_diagonal(&d)
                    * eig.eigenvectors.transpose();
                let sym = |i: usize, j: usize| 0.5 * (p[(i, j)] + p[(j, i)]);
                let t = [0, 1, 2].map(|i| [0, 1, 2].map(|j| sym(i, j)));
                let change = (p - m).abs().max();
                ck.warn(
                    line,
                    format!("{what}; replaced by the nearest positive semi-definite tensor (negative eigenvalues set to 0, largest entry change {change:e}; inertia = \"project\")"),
                );
                ck.projected.push((l.name.clone(), t));
            }
        }
    }
}

/// One joint: supported type, no rejected mimic, links that exist, finite
/// numbers in range, a nonzero axis, consistent limits.
fn joint(
    j: &urdf_rs::Joint,
    link_index: &HashMap<&str, usize>,
    sidecar: &Sidecar,
    ck: &mut Checker<'_>,
) {
    let line = ck.lines.joint(&j.name);
    let el = format!("joint '{}'", j.name);
    match j.joint_type {
        urdf_rs::JointType::Floating
        | urdf_rs::JointType::Planar
        | urdf_rs::JointType::Spherical => {
            ck.push(
                line,
                DiagnosticKind::UnsupportedJointType {
                    joint: j.name.clone(),
                    joint_type: joint_type_name(&j.joint_type).into(),
                },
            );
        }
        _ => {}
    }
    if let Some(m) = j
        .mimic
        .as_ref()
        .filter(|_| sidecar.mimic == MimicPolicy::Reject)
    {
        ck.push(
            line,
            DiagnosticKind::Mimic {
                joint: j.name.clone(),
                mimicked: m.joint.clone(),
            },
        );
    }
    for (role, link) in [("parent", &j.parent.link), ("child", &j.child.link)] {
        if !link_index.contains_key(link.as_str()) {
            ck.push(
                line,
                DiagnosticKind::MissingLink {
                    joint: j.name.clone(),
                    link: link.clone(),
                    role,
                },
            );
        }
    }
    if !finite3(&j.origin.xyz) || !finite3(&j.origin.rpy) {
        ck.push(
            line,
            DiagnosticKind::NonFinite {
                element: format!("{el} <origin>"),
                what: "xyz/rpy".into(),
            },
        );
    } else {
        let el = format!("{el} <origin>");
        ck.ranges(line, &el, "xyz", &j.origin.xyz[..], LENGTH);
        ck.ranges(line, &el, "rpy", &j.origin.rpy[..], ANGLE);
    }
    let moving = matches!(
        j.joint_type,
        urdf_rs::JointType::Revolute
            | urdf_rs::JointType::Continuous
            | urdf_rs::JointType::Prismatic
    );
    if !moving {
        return;
    }
    if !finite3(&j.axis.xyz) {
        ck.push(
            line,
            DiagnosticKind::NonFinite {
                element: format!("{el} <axis>"),
                what: "xyz".into(),
            },
        );
    } else if axis_norm(&j.axis.xyz) < 1e-12 {
        ck.push(
            line,
            DiagnosticKind::ZeroAxis {
                joint: j.name.clone(),
            },
        );
    } else {
        ck.ranges(line, &format!("{el} <axis>"), "xyz", &j.axis.xyz[..], ANY);
    }
    limits(j, ck);
}

/// A moving joint's `<limit>`: `effort >= 0`, `velocity >= 0`; `lower >
/// upper` (revolute, prismatic) is Bullet's way of writing "no limit" and
/// urdfdom takes it as given: loaded as no position limit, with a warning.
fn limits(j: &urdf_rs::Joint, ck: &mut Checker<'_>) {
    let lim = &j.limit;
    let line = ck.limit_line(&j.name);
    if j.joint_type != urdf_rs::JointType::Continuous && lim.lower > lim.upper {
        ck.warn(
            line,
            format!(
                "joint '{}' <limit>: lower = {} is above upper = {}; taken as no position limit (as urdfdom and Bullet read it); write lower <= upper to limit the joint",
                j.name, lim.lower, lim.upper
            ),
        );
    }
    let mut bad = |message: String| {
        ck.problems.push(Diagnostic {
            file: ck.file.to_path_buf(),
            line,
            kind: DiagnosticKind::BadLimit {
                joint: j.name.clone(),
                message,
            },
        })
    };
    if lim.effort < 0.0 {
        bad(format!(
            "effort = {} is negative; give the largest |force or torque| (>= 0)",
            lim.effort
        ));
    }
    if lim.velocity < 0.0 {
        bad(format!(
            "velocity = {} is negative; give the largest |velocity| (>= 0)",
            lim.velocity
        ));
    }
}

impl Checker<'_> {
    /// Line of a joint's `<limit>` element (the joint's when unknown).
    fn limit_line(&self, joint: &str) -> Option<u32> {
        self.lines.limit(joint).or(self.lines.joint(joint))
    }
}

/// One parent per link and exactly one root; returns the root's name.
fn topology<'r>(robot: &'r urdf_rs::Robot, ck: &mut Checker<'_>) -> Option<&'r str> {
    let lines = ck.lines;
    let mut parent_of: HashMap<&str, Vec<usize>> = HashMap::new();
    for (ji, j) in robot.joints.iter().enumerate() {
        parent_of.entry(j.child.link.as_str()).or_default().push(ji);
    }
    for l in &robot.links {
        if let Some(js) = parent_of.get(l.name.as_str()).filter(|js| js.len() > 1) {
            let names: Vec<&str> = js.iter().map(|&k| robot.joints[k].name.as_str()).collect();
            ck.push(
                lines.link(&l.name),
                DiagnosticKind::MultipleParents {
                    link: l.name.clone(),
                    joints: names.join(", "),
                },
            );
        }
    }
    let roots: Vec<&str> = robot
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|n| !parent_of.contains_key(n))
        .collect();
    if roots.len() > 1 {
        ck.push(
            lines.link(roots[1]),
            DiagnosticKind::MultipleRoots {
                roots: roots.join(", "),
            },
        );
    }
    if roots.is_empty() {
        let names: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
        ck.push(
            lines.link(names[0]),
            DiagnosticKind::Cycle {
                links: names.join(", "),
            },
        );
    }
    if ck.problems.is_empty() {
        roots.first().copied()
    } else {
        None
    }
}
