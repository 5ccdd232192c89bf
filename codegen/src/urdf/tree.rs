//! The tree build: the root chain of the sidecar's root kind, the URDF
//! joints depth-first (fixed joints merged into their parent body), the
//! links' inertias moved into the bodies that carry them, the sidecar's
//! actuation and contacts, and the checks that need the whole tree (no
//! coordinates, duplicate coordinate names, coordinates that move no mass).

use super::validate::{Checker, axis_norm};
use crate::dynamics::algo::{Workspace, crba};
use crate::dynamics::spatial::{Inertia, Placement, rpy};
use crate::model::error::{Diagnostic, DiagnosticKind};
use crate::model::sidecar::{Sidecar, name_rule, shown};
use crate::model::{Body, JointKind, LinkFrame, Model};
use rbdgen_runtime::RootKind;
use rbdgen_runtime::util::did_you_mean;
use std::collections::HashMap;

/// Most link names listed in a message.
const LINKS_SHOWN: usize = 40;

fn pose(p: &urdf_rs::Pose) -> Placement<f64> {
    Placement {
        r: rpy(*p.rpy),
        p: *p.xyz,
    }
}

/// The link's inertia in its own frame.
fn link_inertia(l: &urdf_rs::Link) -> Inertia<f64> {
    let it = &l.inertial.inertia;
    let at_com = Inertia {
        m: l.inertial.mass.value,
        h: [0.0; 3],
        i: [
            [it.ixx, it.ixy, it.ixz],
            [it.ixy, it.iyy, it.iyz],
            [it.ixz, it.iyz, it.izz],
        ],
    };
    at_com.to_parent(&pose(&l.inertial.origin))
}

/// Where each link lives: the body carrying it (`None`: welded to the world)
/// and its placement in that body.
type Frames<'r> = HashMap<&'r str, (Option<usize>, Placement<f64>)>;

/// Builds the model of a validated `robot` rooted at `root_name`; `None`
/// when a problem was found (it is in `ck`).
pub(super) fn build(
    robot: &urdf_rs::Robot,
    root_name: &str,
    root_kind: RootKind,
    sidecar: &Sidecar,
    ck: &mut Checker<'_>,
) -> Option<Model> {
    let mut bodies = root_chain(root_kind, root_name);
    let frames = walk(robot, root_name, &mut bodies);
    let unreached: Vec<&str> = robot
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|n| !frames.contains_key(n))
        .collect();
    if !unreached.is_empty() {
        ck.push(
            ck.lines.link(unreached[0]),
            DiagnosticKind::Cycle {
                links: unreached.join(", "),
            },
        );
        return None;
    }
    let (links, overflow) = place_inertias(robot, &frames, &mut bodies, ck);
    coordinates(&bodies, root_kind, ck);
    let (coords, coupling) = super::mimic::couple(robot, &mut bodies, sidecar.mimic, ck);
    apply_sidecar(&mut bodies, &coupling, root_kind, sidecar, ck);
    sidecar_links(robot, sidecar, &frames, ck);
    let model = Model {
        name: robot.name.clone(),
        root: root_kind,
        bodies,
        coords,
        coupling,
        links,
        contacts: sidecar.contacts.clone(),
        frames: sidecar.frames.clone(),
        singular: Vec::new(),
        warnings: Vec::new(),
    };
    let mut model = model;
    if !overflow && model.nv() > 0 {
        model.singular = singular_mass(&model, sidecar.allow_massless, ck);
    }
    ck.problems.is_empty().then_some(model)
}

/// The massless bodies of the root chain; the last carries the URDF root link.
fn root_chain(root_kind: RootKind, root_name: &str) -> Vec<Body> {
    let mut bodies: Vec<Body> = Vec::new();
    for &(name, prismatic, axis_i) in root_kind.chain() {
        let mut axis = [0.0; 3];
        axis[axis_i] = 1.0;
        let n = bodies.len();
        bodies.push(Body {
            joint_name: name.to_string(),
            name: format!("{name}_body"),
            parent: n.checked_sub(1),
            x_tree: Placement::identity(),
            joint: if prismatic {
                JointKind::Prismatic { axis }
            } else {
                JointKind::Revolute { axis }
            },
            inertia: Inertia::zero(),
            actuated: false,
            limits: None,
            effort: None,
            velocity: None,
            armature: 0.0,
        });
    }
    if let Some(b) = bodies.last_mut() {
        // the last root-chain body carries the URDF root link: name it so
        b.name = root_name.to_string();
    }
    bodies
}

/// Depth-first over the joints (preorder, children in URDF order), so
/// coordinates follow the tree branch by branch; appends a body per moving
/// joint and returns every reached link's frame.
fn walk<'r>(robot: &'r urdf_rs::Robot, root_name: &'r str, bodies: &mut Vec<Body>) -> Frames<'r> {
    let mut children: HashMap<&str, Vec<usize>> = HashMap::new();
    for (ji, j) in robot.joints.iter().enumerate() {
        children.entry(j.parent.link.as_str()).or_default().push(ji);
    }
    let mut frames: Frames<'r> = HashMap::new();
    frames.insert(
        root_name,
        (bodies.len().checked_sub(1), Placement::identity()),
    );
    let kids = |link: &str| children.get(link).map(|v| v.as_slice()).unwrap_or(&[]);
    let mut stack: Vec<usize> = kids(root_name).iter().rev().copied().collect();
    while let Some(ji) = stack.pop() {
        let j = &robot.joints[ji];
        let (body, placement) = frames[j.parent.link.as_str()];
        let x = placement.compose(&pose(&j.origin));
        let child = j.child.link.as_str();
        if frames.contains_key(child) {
            continue; // reached twice: reported as a cycle/multiple parents
        }
        if j.joint_type == urdf_rs::JointType::Fixed {
            frames.insert(child, (body, x));
        } else {
            bodies.push(moving_body(j, body, x));
            frames.insert(child, (Some(bodies.len() - 1), Placement::identity()));
        }
        stack.extend(kids(child).iter().rev());
    }
    frames
}

/// The body of moving joint `j` (unit axis, limits, effort), still massless.
fn moving_body(j: &urdf_rs::Joint, parent: Option<usize>, x_tree: Placement<f64>) -> Body {
    // scaled by the largest component first, so huge axes don't overflow
    let big = j.axis.xyz.iter().fold(0.0f64, |m, a| m.max(a.abs()));
    let norm = axis_norm(&j.axis.xyz) / big;
    let axis = [
        j.axis.xyz[0] / big / norm,
        j.axis.xyz[1] / big / norm,
        j.axis.xyz[2] / big / norm,
    ];
    let joint = if j.joint_type == urdf_rs::JointType::Prismatic {
        JointKind::Prismatic { axis }
    } else {
        JointKind::Revolute { axis }
    };
    let lim = &j.limit;
    let limits = (j.joint_type != urdf_rs::JointType::Continuous
        && lim.lower.is_finite()
        && lim.upper.is_finite()
        && lim.lower < lim.upper)
        .then_some([lim.lower, lim.upper]);
    Body {
        joint_name: j.name.clone(),
        name: j.child.link.clone(),
        parent,
        x_tree,
        joint,
        inertia: Inertia::zero(),
        actuated: true,
        limits,
        effort: (lim.effort.is_finite() && lim.effort > 0.0).then_some(lim.effort),
        velocity: (lim.velocity.is_finite() && lim.velocity > 0.0).then_some(lim.velocity),
        armature: 0.0,
    }
}

/// Adds every link's inertia to the body carrying it; returns the link
/// frames and whether some inertia overflowed (reported).
fn place_inertias(
    robot: &urdf_rs::Robot,
    frames: &Frames<'_>,
    bodies: &mut [Body],
    ck: &mut Checker<'_>,
) -> (Vec<LinkFrame>, bool) {
    let mut links = Vec::with_capacity(robot.links.len());
    let mut overflow = false;
    for l in &robot.links {
        let (body, placement) = frames[l.name.as_str()];
        if let Some(b) = body {
            let li = link_inertia(l).to_parent(&placement);
            bodies[b].inertia = bodies[b].inertia.add(&li);
            // finite inputs can still overflow here (lengths or masses ~1e300)
            let i = &bodies[b].inertia;
            let finite = std::iter::once(i.m)
                .chain(i.h)
                .chain(i.i.into_iter().flatten())
                .chain(placement.p)
                .all(f64::is_finite);
            if !finite {
                overflow = true;
                ck.push(
                    ck.lines.link(&l.name),
                    DiagnosticKind::NonFinite {
                        element: format!("link '{}' <inertial>", l.name),
                        what: "its inertia in the frame of the body carrying it (a length or mass is too large)".into(),
                    },
                );
            }
        }
        links.push(LinkFrame {
            name: l.name.clone(),
            body,
            placement,
            mass: l.inertial.mass.value,
        });
    }
    (links, overflow)
}

/// At least one coordinate, and no URDF joint named like a root coordinate.
fn coordinates(bodies: &[Body], root_kind: RootKind, ck: &mut Checker<'_>) {
    if bodies.is_empty() {
        ck.push(ck.lines.robot(), DiagnosticKind::NoCoordinates);
    }
    let chain: Vec<&str> = root_kind.chain().iter().map(|c| c.0).collect();
    for b in &bodies[chain.len()..] {
        if chain.contains(&b.joint_name.as_str()) {
            ck.push(
                ck.lines.joint(&b.joint_name),
                DiagnosticKind::DuplicateCoordinate {
                    joint: b.joint_name.clone(),
                    root: root_kind.as_str(),
                    chain: chain.join(", "),
                },
            );
        }
    }
}

/// The sidecar's actuated joints and armatures, checked against the tree.
fn apply_sidecar(
    bodies: &mut [Body],
    coupling: &[crate::model::Coupling],
    root_kind: RootKind,
    sidecar: &Sidecar,
    ck: &mut Checker<'_>,
) {
    let n_root = root_kind.chain().len();
    if let Some(act) = &sidecar.actuated {
        let mut index: HashMap<&str, usize> = HashMap::new();
        for (i, b) in bodies.iter().enumerate().skip(n_root) {
            if !coupling[i].mimic {
                index.entry(b.joint_name.as_str()).or_insert(i);
            }
        }
        let mut actuated = vec![false; bodies.len()];
        for name in act {
            match index.get(name.as_str()) {
                Some(&i) => actuated[i] = true,
                None => {
                    let known: Vec<&str> = bodies[n_root..]
                        .iter()
                        .zip(&coupling[n_root..])
                        .filter(|(_, c)| !c.mimic)
                        .map(|(b, _)| b.joint_name.as_str())
                        .collect();
                    let otherwise = "list URDF revolute/continuous/prismatic joint names";
                    ck.problems.push(Diagnostic {
                        file: sidecar.file.clone(),
                        line: sidecar.actuated_line,
                        kind: DiagnosticKind::UnknownActuatedJoint {
                            joint: name.clone(),
                            known: listed(&known),
                            fix: joint_fix(name, &known, otherwise),
                        },
                    });
                }
            }
        }
        for (b, a) in bodies.iter_mut().zip(actuated).skip(n_root) {
            b.actuated = a;
        }
    }
    for (j, _) in &sidecar.armature.joints {
        let coordinate = |(b, c): &(&Body, &crate::model::Coupling)| !c.mimic && &b.joint_name == j;
        if !bodies.iter().zip(coupling).any(|x| coordinate(&x)) {
            let known: Vec<&str> = bodies
                .iter()
                .zip(coupling)
                .filter(|(_, c)| !c.mimic)
                .map(|(b, _)| b.joint_name.as_str())
                .collect();
            let otherwise = "use a coordinate name, or \"*\" for every actuated joint";
            ck.problems.push(Diagnostic {
                file: sidecar.file.clone(),
                line: sidecar.armature_line,
                kind: DiagnosticKind::UnknownArmatureJoint {
                    joint: j.clone(),
                    known: listed(&known),
                    fix: joint_fix(j, &known, otherwise),
                },
            });
        }
    }
    for (b, c) in bodies.iter_mut().zip(coupling) {
        b.armature = if c.mimic {
            0.0
        } else {
            sidecar.armature.of(&b.joint_name, b.actuated)
        };
    }
}

/// `names` comma-separated, the first [`LINKS_SHOWN`] of a longer list
/// with the count.
fn listed(names: &[&str]) -> String {
    if names.len() > LINKS_SHOWN {
        format!(
            "{}, ... ({} in all)",
            names[..LINKS_SHOWN].join(", "),
            names.len()
        )
    } else {
        names.join(", ")
    }
}

/// The fix for a sidecar name `joint` that is none of the coordinates
/// `known`: the closest one, or `otherwise`.
fn joint_fix(joint: &str, known: &[&str], otherwise: &str) -> String {
    match did_you_mean(joint, known) {
        Some(m) => format!("did you mean '{m}'?"),
        None => otherwise.to_string(),
    }
}

/// The links the sidecar's frames and contacts name, each one the URDF has
/// (a wrong one with the closest link name).
fn sidecar_links(
    robot: &urdf_rs::Robot,
    sidecar: &Sidecar,
    frames: &Frames<'_>,
    ck: &mut Checker<'_>,
) {
    let names: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
    let hint = |link: &str| {
        let shown = listed(&names);
        match did_you_mean(link, &names) {
            Some(m) => format!("did you mean '{m}'? (the URDF's links: {shown})"),
            None => format!("use one of the URDF's links: {shown}"),
        }
    };
    // a sidecar parsed from a file has passed this already; one built in
    // code has not
    let contacts = sidecar.contacts.iter().map(|c| ("contact", &c.name));
    for (what, name) in contacts.chain(sidecar.frames.iter().map(|f| ("frame", &f.name))) {
        if let Some(reason) = name_rule(name) {
            ck.problems.push(Diagnostic {
                file: sidecar.file.clone(),
                line: None,
                kind: DiagnosticKind::SidecarName {
                    what,
                    name: shown(name),
                    reason,
                    fix: "rename it",
                },
            });
        }
    }
    for (k, f) in sidecar.frames.iter().enumerate() {
        if !frames.contains_key(f.link.as_str()) {
            ck.problems.push(Diagnostic {
                file: sidecar.file.clone(),
                line: sidecar.frame_lines.get(k).copied().flatten(),
                kind: DiagnosticKind::UnknownFrameLink {
                    frame: f.name.clone(),
                    link: f.link.clone(),
                    hint: hint(&f.link),
                },
            });
        }
    }
    for (k, c) in sidecar.contacts.iter().enumerate() {
        if !frames.contains_key(c.link.as_str()) {
            ck.problems.push(Diagnostic {
                file: sidecar.file.clone(),
                line: sidecar.contact_lines.get(k).copied().flatten(),
                kind: DiagnosticKind::UnknownContactLink {
                    contact: c.name.clone(),
                    link: c.link.clone(),
                    hint: hint(&c.link),
                },
            });
        }
    }
}

/// Reports coordinates that move no mass (`H` would be singular; with
/// `allow`, a warning each, and returns them), or a mass matrix that
/// overflows.
fn singular_mass(model: &Model, allow: bool, ck: &mut Checker<'_>) -> Vec<usize> {
    match massless_coordinates(model) {
        Some(coords) => {
            for &i in &coords {
                let joint = model.coordinate(i).joint_name.clone();
                let line = ck.lines.joint(&joint);
                if allow {
                    ck.warn(line, format!("joint '{joint}' moves no mass (the links below it carry no mass, or no inertia about its axis), so the mass matrix is singular; inverse dynamics and their derivatives work, forward dynamics, the impact map and DDP refuse (massless = \"allow\"; give it an armature to make H invertible)"));
                } else {
                    ck.push(line, DiagnosticKind::SingularMass { joint });
                }
            }
            return coords;
        }
        None => ck.push(
            None,
            DiagnosticKind::NonFinite {
                element: "the mass matrix".into(),
                what: "an entry (the lengths or masses are so large that it overflows)".into(),
            },
        ),
    }
    Vec::new()
}

/// Coordinates whose diagonal mass-matrix entry vanishes at two different
/// configurations (zero and a fixed generic one); `None` if the mass matrix
/// overflows there.
fn massless_coordinates(model: &Model) -> Option<Vec<usize>> {
    let n = model.nv();
    let mut ws = Workspace::<f64>::new(model);
    let mut h = vec![0.0; n * n];
    let mut zero_everywhere = vec![true; n];
    for q in [
        vec![0.0; n],
        (0..n)
            .map(|i| 0.3 + 0.7 * ((i * 7919) % 13) as f64 / 13.0)
            .collect(),
    ] {
        crba(model, &mut ws, &q, &mut h);
        if !h.iter().all(|x| x.is_finite()) {
            return None;
        }
        let max = (0..n).map(|i| h[i + n * i]).fold(0.0, f64::max);
        for (i, z) in zero_everywhere.iter_mut().enumerate() {
            if h[i + n * i] > 1e-12 * max && h[i + n * i] > 0.0 {
                *z = false;
            }
        }
    }
    Some((0..n).filter(|&i| zero_everywhere[i]).collect())
}
