//! URDF (+ sidecar) → [`Model`], with validation that reports every problem.
//!
//! Pipeline: the text is parsed with roxmltree (well-formedness, line
//! numbers); elements dynamics never reads (`<visual>`, `<collision>`,
//! `<material>`, `<gazebo>`, `<transmission>`) are blanked out, keeping line
//! numbers, so odd meshes never stop a robot from loading; urdf-rs then reads
//! the kinematics and inertias; this module checks them and builds the tree.

use crate::algo::{Workspace, crba};
use crate::error::{ModelError, Problem, ProblemKind};
use crate::model::{Body, JointKind, LinkFrame, Model};
use crate::sidecar::{MimicPolicy, Sidecar, line_of, read_sidecar, sidecar_path};
use crate::spatial::{Inertia, Placement, rpy};
use rbdgen_runtime::RootKind;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Elements that carry no dynamics and are removed before urdf-rs parses.
const IGNORED_ELEMENTS: [&str; 5] = ["visual", "collision", "material", "gazebo", "transmission"];

/// Where the sidecar comes from.
#[derive(Clone, Debug, Default)]
pub enum SidecarSource {
    /// `NAME.toml` beside `NAME.urdf` if it exists, else defaults.
    #[default]
    Beside,
    /// This file (it must exist).
    File(PathBuf),
    /// Already parsed.
    Parsed(Sidecar),
    /// No sidecar: fixed root, no contacts, every joint actuated.
    None,
}

/// Options for [`load_with`].
#[derive(Clone, Debug, Default)]
pub struct LoadOptions {
    /// Where the sidecar comes from.
    pub sidecar: SidecarSource,
    /// Overrides the sidecar's root kind.
    pub root: Option<RootKind>,
    /// Overrides the sidecar's mimic policy.
    pub mimic: Option<MimicPolicy>,
}

/// Loads `urdf` with the sidecar beside it (if any).
pub fn load(urdf: impl AsRef<Path>) -> Result<Model, ModelError> {
    load_with(urdf, &LoadOptions::default())
}

/// Loads `urdf` with explicit options.
pub fn load_with(urdf: impl AsRef<Path>, opts: &LoadOptions) -> Result<Model, ModelError> {
    let path = urdf.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| {
        ModelError::single(Problem {
            file: path.to_path_buf(),
            line: None,
            kind: ProblemKind::Io {
                message: e.to_string(),
            },
        })
    })?;
    let sidecar = match &opts.sidecar {
        SidecarSource::Beside => {
            let sp = sidecar_path(path);
            if sp.is_file() {
                read_sidecar(&sp).map_err(|problems| ModelError { problems })?
            } else {
                Sidecar::default()
            }
        }
        SidecarSource::File(f) => read_sidecar(f).map_err(|problems| ModelError { problems })?,
        SidecarSource::Parsed(s) => s.clone(),
        SidecarSource::None => Sidecar::default(),
    };
    let mut sidecar = sidecar;
    if let Some(m) = opts.mimic {
        sidecar.mimic = m;
    }
    load_str(&text, path, &sidecar, opts.root)
}

/// Builds a model from URDF text (`file` names it in errors) and a sidecar.
pub fn load_str(
    text: &str,
    file: &Path,
    sidecar: &Sidecar,
    root_override: Option<RootKind>,
) -> Result<Model, ModelError> {
    let err = |line, kind| Problem {
        file: file.to_path_buf(),
        line,
        kind,
    };
    // 1. well-formed XML, with positions
    let doc = roxmltree::Document::parse(text).map_err(|e| {
        let pos = e.pos();
        ModelError::single(err(
            Some(pos.row),
            ProblemKind::Xml {
                message: e.to_string(),
            },
        ))
    })?;
    let root_el = doc.root_element();
    if root_el.tag_name().name() != "robot" {
        return Err(ModelError::single(err(
            Some(doc.text_pos_at(root_el.range().start).row),
            ProblemKind::NotRobot {
                found: root_el.tag_name().name().to_string(),
            },
        )));
    }
    let lines = ElementLines::new(&doc, text);
    // 2. blank what dynamics never reads, keeping line numbers
    let mut stripped = text.as_bytes().to_vec();
    for node in doc.descendants().filter(|n| n.is_element()) {
        if IGNORED_ELEMENTS.contains(&node.tag_name().name()) && node.parent() != Some(doc.root()) {
            for b in &mut stripped[node.range()] {
                if *b != b'\n' {
                    *b = b' ';
                }
            }
        }
    }
    let stripped = String::from_utf8(stripped).unwrap_or_else(|_| text.to_string());
    let robot = urdf_rs::read_from_string(&stripped).map_err(|e| {
        ModelError::single(err(
            None,
            ProblemKind::Urdf {
                message: e.to_string(),
            },
        ))
    })?;
    build(&robot, file, &lines, sidecar, root_override)
}

/// Line numbers of `<link>` and `<joint>` elements by name.
struct ElementLines {
    links: HashMap<String, u32>,
    joints: HashMap<String, u32>,
}

impl ElementLines {
    fn new(doc: &roxmltree::Document<'_>, text: &str) -> Self {
        let mut links = HashMap::new();
        let mut joints = HashMap::new();
        for n in doc.root_element().children().filter(|n| n.is_element()) {
            let Some(name) = n.attribute("name") else {
                continue;
            };
            let line = line_of(text, n.range().start);
            match n.tag_name().name() {
                "link" => {
                    links.entry(name.to_string()).or_insert(line);
                }
                "joint" => {
                    joints.entry(name.to_string()).or_insert(line);
                }
                _ => {}
            }
        }
        ElementLines { links, joints }
    }
    fn link(&self, n: &str) -> Option<u32> {
        self.links.get(n).copied()
    }
    fn joint(&self, n: &str) -> Option<u32> {
        self.joints.get(n).copied()
    }
}

fn finite3(v: &[f64; 3]) -> bool {
    v.iter().all(|x| x.is_finite())
}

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

fn build(
    robot: &urdf_rs::Robot,
    file: &Path,
    lines: &ElementLines,
    sidecar: &Sidecar,
    root_override: Option<RootKind>,
) -> Result<Model, ModelError> {
    let mut problems: Vec<Problem> = Vec::new();
    let problem = |line: Option<u32>, kind| Problem {
        file: file.to_path_buf(),
        line,
        kind,
    };
    macro_rules! push {
        ($line:expr, $kind:expr) => {
            problems.push(problem($line, $kind))
        };
    }

    if robot.links.is_empty() {
        push!(None, ProblemKind::NoLinks);
        return Err(ModelError { problems });
    }
    // names
    let mut link_index: HashMap<&str, usize> = HashMap::new();
    for (i, l) in robot.links.iter().enumerate() {
        if link_index.insert(&l.name, i).is_some() {
            push!(
                lines.link(&l.name),
                ProblemKind::DuplicateLink {
                    link: l.name.clone()
                }
            );
        }
    }
    let mut seen_joints: HashMap<&str, ()> = HashMap::new();
    for j in &robot.joints {
        if seen_joints.insert(&j.name, ()).is_some() {
            push!(
                lines.joint(&j.name),
                ProblemKind::DuplicateJoint {
                    joint: j.name.clone()
                }
            );
        }
    }
    // numbers in links
    for l in &robot.links {
        let el = format!("link '{}' <inertial>", l.name);
        let line = lines.link(&l.name);
        let inl = &l.inertial;
        if !finite3(&inl.origin.xyz) || !finite3(&inl.origin.rpy) {
            push!(
                line,
                ProblemKind::NonFinite {
                    element: el.clone(),
                    what: "<origin> xyz/rpy".into()
                }
            );
        }
        if !inl.mass.value.is_finite() {
            push!(
                line,
                ProblemKind::NonFinite {
                    element: el.clone(),
                    what: "<mass> value".into()
                }
            );
        } else if inl.mass.value < 0.0 {
            push!(
                line,
                ProblemKind::NegativeMass {
                    link: l.name.clone(),
                    mass: inl.mass.value
                }
            );
        }
        let it = &inl.inertia;
        let vals = [it.ixx, it.ixy, it.ixz, it.iyy, it.iyz, it.izz];
        if vals.iter().any(|x| !x.is_finite()) {
            push!(
                line,
                ProblemKind::NonFinite {
                    element: el,
                    what: "<inertia>".into()
                }
            );
        } else {
            let m = nalgebra::Matrix3::new(
                it.ixx, it.ixy, it.ixz, it.ixy, it.iyy, it.iyz, it.ixz, it.iyz, it.izz,
            );
            let min = m.symmetric_eigenvalues().min();
            let scale = vals.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            if min < -1e-9 * scale.max(1e-300) {
                push!(
                    line,
                    ProblemKind::BadInertia {
                        link: l.name.clone(),
                        min_eigenvalue: min
                    }
                );
            }
        }
    }
    // joints: types, links, numbers
    let mut parent_of: HashMap<&str, Vec<usize>> = HashMap::new();
    for (ji, j) in robot.joints.iter().enumerate() {
        let line = lines.joint(&j.name);
        let el = format!("joint '{}'", j.name);
        match j.joint_type {
            urdf_rs::JointType::Floating
            | urdf_rs::JointType::Planar
            | urdf_rs::JointType::Spherical => {
                push!(
                    line,
                    ProblemKind::UnsupportedJointType {
                        joint: j.name.clone(),
                        joint_type: joint_type_name(&j.joint_type).into(),
                    }
                );
            }
            _ => {}
        }
        if let Some(m) = j
            .mimic
            .as_ref()
            .filter(|_| sidecar.mimic == MimicPolicy::Reject)
        {
            push!(
                line,
                ProblemKind::Mimic {
                    joint: j.name.clone(),
                    mimicked: m.joint.clone()
                }
            );
        }
        for (role, link) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !link_index.contains_key(link.as_str()) {
                push!(
                    line,
                    ProblemKind::MissingLink {
                        joint: j.name.clone(),
                        link: link.clone(),
                        role
                    }
                );
            }
        }
        if !finite3(&j.origin.xyz) || !finite3(&j.origin.rpy) {
            push!(
                line,
                ProblemKind::NonFinite {
                    element: format!("{el} <origin>"),
                    what: "xyz/rpy".into()
                }
            );
        }
        let moving = matches!(
            j.joint_type,
            urdf_rs::JointType::Revolute
                | urdf_rs::JointType::Continuous
                | urdf_rs::JointType::Prismatic
        );
        if moving {
            if !finite3(&j.axis.xyz) {
                push!(
                    line,
                    ProblemKind::NonFinite {
                        element: format!("{el} <axis>"),
                        what: "xyz".into()
                    }
                );
            } else if j.axis.xyz.iter().map(|x| x * x).sum::<f64>().sqrt() < 1e-12 {
                push!(
                    line,
                    ProblemKind::ZeroAxis {
                        joint: j.name.clone()
                    }
                );
            }
        }
        parent_of.entry(j.child.link.as_str()).or_default().push(ji);
    }
    for l in &robot.links {
        if let Some(js) = parent_of.get(l.name.as_str()).filter(|js| js.len() > 1) {
            let names: Vec<&str> = js.iter().map(|&k| robot.joints[k].name.as_str()).collect();
            push!(
                lines.link(&l.name),
                ProblemKind::MultipleParents {
                    link: l.name.clone(),
                    joints: names.join(", ")
                }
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
        push!(
            lines.link(roots[1]),
            ProblemKind::MultipleRoots {
                roots: roots.join(", ")
            }
        );
    }
    if roots.is_empty() {
        let names: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
        push!(
            lines.link(names[0]),
            ProblemKind::Cycle {
                links: names.join(", ")
            }
        );
    }
    if !problems.is_empty() {
        return Err(ModelError { problems });
    }
    let root_name = roots[0];

    // children lists in URDF order
    let mut children: HashMap<&str, Vec<usize>> = HashMap::new();
    for (ji, j) in robot.joints.iter().enumerate() {
        children.entry(j.parent.link.as_str()).or_default().push(ji);
    }

    let root_kind = root_override.unwrap_or(sidecar.root);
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
        });
    }
    let root_body = bodies.len().checked_sub(1);
    if let Some(b) = root_body {
        // the last root-chain body carries the URDF root link: name it so
        bodies[b].name = root_name.to_string();
    }

    // depth-first over the joints (preorder, children in URDF order), so
    // coordinates follow the tree branch by branch
    let mut frames: HashMap<&str, (Option<usize>, Placement<f64>)> = HashMap::new();
    frames.insert(root_name, (root_body, Placement::identity()));
    let kids = |link: &str| children.get(link).map(|v| v.as_slice()).unwrap_or(&[]);
    let mut stack: Vec<usize> = kids(root_name).iter().rev().copied().collect();
    while let Some(ji) = stack.pop() {
        let j = &robot.joints[ji];
        let (body, placement) = frames[j.parent.link.as_str()];
        let x = placement.compose(&pose(&j.origin));
        let child = j.child.link.as_str();
        if frames.contains_key(child) {
            continue; // reached twice: reported as a cycle/multiple parents above
        }
        if j.joint_type == urdf_rs::JointType::Fixed {
            frames.insert(child, (body, x));
        } else {
            let norm = j.axis.xyz.iter().map(|a| a * a).sum::<f64>().sqrt();
            let axis = [
                j.axis.xyz[0] / norm,
                j.axis.xyz[1] / norm,
                j.axis.xyz[2] / norm,
            ];
            let kind = if j.joint_type == urdf_rs::JointType::Prismatic {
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
            bodies.push(Body {
                joint_name: j.name.clone(),
                name: child.to_string(),
                parent: body,
                x_tree: x,
                joint: kind,
                inertia: Inertia::zero(),
                actuated: true,
                limits,
                effort: (lim.effort.is_finite() && lim.effort > 0.0).then_some(lim.effort),
            });
            frames.insert(child, (Some(bodies.len() - 1), Placement::identity()));
        }
        stack.extend(kids(child).iter().rev());
    }
    let unreached: Vec<&str> = robot
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|n| !frames.contains_key(n))
        .collect();
    if !unreached.is_empty() {
        push!(
            lines.link(unreached[0]),
            ProblemKind::Cycle {
                links: unreached.join(", ")
            }
        );
        return Err(ModelError { problems });
    }

    // inertias into bodies; link frames
    let mut links = Vec::new();
    for l in &robot.links {
        let (body, placement) = frames[l.name.as_str()];
        if let Some(b) = body {
            let li = link_inertia(l).to_parent(&placement);
            bodies[b].inertia = bodies[b].inertia.add(&li);
        }
        links.push(LinkFrame {
            name: l.name.clone(),
            body,
            placement,
            mass: l.inertial.mass.value,
        });
    }

    // sidecar: actuation and contacts
    let n_root = root_kind.chain().len();
    if let Some(act) = &sidecar.actuated {
        for b in &mut bodies[n_root..] {
            b.actuated = false;
        }
        let known: Vec<String> = bodies[n_root..]
            .iter()
            .map(|b| b.joint_name.clone())
            .collect();
        for name in act {
            match bodies[n_root..].iter_mut().find(|b| &b.joint_name == name) {
                Some(b) => b.actuated = true,
                None => problems.push(Problem {
                    file: sidecar.file.clone(),
                    line: None,
                    kind: ProblemKind::UnknownActuatedJoint {
                        joint: name.clone(),
                        known: known.join(", "),
                    },
                }),
            }
        }
    }
    for (k, c) in sidecar.contacts.iter().enumerate() {
        if !frames.contains_key(c.link.as_str()) {
            problems.push(Problem {
                file: sidecar.file.clone(),
                line: sidecar.contact_lines.get(k).copied().flatten(),
                kind: ProblemKind::UnknownContactLink {
                    contact: c.name.clone(),
                    link: c.link.clone(),
                },
            });
        }
    }
    let model = Model {
        name: robot.name.clone(),
        root: root_kind,
        bodies,
        links,
        contacts: sidecar.contacts.clone(),
    };
    // a coordinate that moves no mass makes H singular
    for joint in massless_coordinates(&model) {
        let line = lines.joint(&joint);
        problems.push(Problem {
            file: file.to_path_buf(),
            line,
            kind: ProblemKind::SingularMass { joint },
        });
    }
    if !problems.is_empty() {
        return Err(ModelError { problems });
    }
    Ok(model)
}

/// Coordinates whose diagonal mass-matrix entry vanishes at two different
/// configurations (zero and a fixed generic one).
fn massless_coordinates(model: &Model) -> Vec<String> {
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
        let max = (0..n).map(|i| h[i + n * i]).fold(0.0, f64::max);
        for (i, z) in zero_everywhere.iter_mut().enumerate() {
            if h[i + n * i] > 1e-12 * max && h[i + n * i] > 0.0 {
                *z = false;
            }
        }
    }
    (0..n)
        .filter(|&i| zero_everywhere[i])
        .map(|i| model.bodies[i].joint_name.clone())
        .collect()
}
