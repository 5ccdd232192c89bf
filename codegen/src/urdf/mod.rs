//! URDF (+ sidecar) → [`Model`], with validation that reports every problem.
//!
//! Pipeline: the text is parsed with roxmltree (well-formedness, line
//! numbers); elements dynamics never reads (`<visual>`, `<collision>`,
//! `<material>`, `<gazebo>`, `<transmission>`) are blanked out, keeping line
//! numbers, so odd meshes never stop a robot from loading; urdf-rs then reads
//! the kinematics and inertias; this module checks them and builds the tree.

use crate::dynamics::algo::{Workspace, crba};
use crate::dynamics::spatial::{Inertia, Placement, rpy};
use crate::model::error::{Diagnostic, DiagnosticKind, ModelError};
use crate::model::sidecar::{MimicPolicy, Sidecar, line_of, read_sidecar, sidecar_path};
use crate::model::{Body, JointKind, LinkFrame, Model};
use rbdgen_runtime::RootKind;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Relative part of the PSD tolerance on `<inertia>` (times the largest |entry|).
const INERTIA_PSD_REL_TOL: f64 = 1e-9;
/// Absolute floor of the PSD tolerance on `<inertia>`, in kg·m².
const INERTIA_PSD_ABS_TOL: f64 = 1e-12;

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
        ModelError::single(Diagnostic {
            file: path.to_path_buf(),
            line: None,
            kind: DiagnosticKind::Io {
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
    let err = |line, kind| Diagnostic {
        file: file.to_path_buf(),
        line,
        kind,
    };
    // 1. well-formed XML, with positions
    let doc = roxmltree::Document::parse(text).map_err(|e| {
        let pos = e.pos();
        ModelError::single(err(
            Some(pos.row),
            DiagnosticKind::Xml {
                message: e.to_string(),
            },
        ))
    })?;
    let root_el = doc.root_element();
    if root_el.tag_name().name() != "robot" {
        return Err(ModelError::single(err(
            Some(doc.text_pos_at(root_el.range().start).row),
            DiagnosticKind::NotRobot {
                found: root_el.tag_name().name().to_string(),
            },
        )));
    }
    let lines = ElementLines::new(&doc, text);
    let pre = precheck(&doc, text, file);
    if !pre.is_empty() {
        return Err(ModelError { problems: pre });
    }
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
            DiagnosticKind::Urdf {
                message: e.to_string(),
            },
        ))
    })?;
    build(&robot, file, &lines, sidecar, root_override)
}

/// Line numbers of `<link>` and `<joint>` elements by name.
struct ElementLines {
    links: HashMap<String, Vec<u32>>,
    joints: HashMap<String, Vec<u32>>,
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
                "link" => links
                    .entry(name.to_string())
                    .or_insert_with(Vec::new)
                    .push(line),
                "joint" => joints
                    .entry(name.to_string())
                    .or_insert_with(Vec::new)
                    .push(line),
                _ => {}
            }
        }
        ElementLines { links, joints }
    }
    fn link(&self, n: &str) -> Option<u32> {
        self.nth_link(n, 0)
    }
    fn joint(&self, n: &str) -> Option<u32> {
        self.nth_joint(n, 0)
    }
    /// Line of the `k`-th (0-based) `<link>` named `n`.
    fn nth_link(&self, n: &str, k: usize) -> Option<u32> {
        self.links
            .get(n)
            .and_then(|v| v.get(k).or(v.first()))
            .copied()
    }
    /// Line of the `k`-th (0-based) `<joint>` named `n`.
    fn nth_joint(&self, n: &str, k: usize) -> Option<u32> {
        self.joints
            .get(n)
            .and_then(|v| v.get(k).or(v.first()))
            .copied()
    }
}

/// Euclidean norm of a finite 3-vector, without overflow or underflow.
fn axis_norm(v: &[f64; 3]) -> f64 {
    let big = v.iter().fold(0.0f64, |m, a| m.max(a.abs()));
    if big == 0.0 {
        return 0.0;
    }
    big * v.iter().map(|a| (a / big) * (a / big)).sum::<f64>().sqrt()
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
    let mut problems: Vec<Diagnostic> = Vec::new();
    let problem = |line: Option<u32>, kind| Diagnostic {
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
        push!(None, DiagnosticKind::NoLinks);
        return Err(ModelError { problems });
    }
    // names
    let mut link_index: HashMap<&str, usize> = HashMap::new();
    let mut seen_links: HashMap<&str, usize> = HashMap::new();
    for (i, l) in robot.links.iter().enumerate() {
        let k = seen_links.entry(&l.name).or_insert(0);
        *k += 1;
        if link_index.insert(&l.name, i).is_some() {
            push!(
                lines.nth_link(&l.name, *k - 1),
                DiagnosticKind::DuplicateLink {
                    link: l.name.clone()
                }
            );
        }
    }
    let mut seen_joints: HashMap<&str, usize> = HashMap::new();
    for j in &robot.joints {
        let k = seen_joints.entry(&j.name).or_insert(0);
        *k += 1;
        if *k > 1 {
            push!(
                lines.nth_joint(&j.name, *k - 1),
                DiagnosticKind::DuplicateJoint {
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
                DiagnosticKind::NonFinite {
                    element: el.clone(),
                    what: "<origin> xyz/rpy".into()
                }
            );
        }
        if !inl.mass.value.is_finite() {
            push!(
                line,
                DiagnosticKind::NonFinite {
                    element: el.clone(),
                    what: "<mass> value".into()
                }
            );
        } else if inl.mass.value < 0.0 {
            push!(
                line,
                DiagnosticKind::NegativeMass {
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
                DiagnosticKind::NonFinite {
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
            // Relative tolerance for round-off on a real tensor, plus an absolute
            // floor (kg·m²) so noise on a negligible tensor (iCub: -2.4e-35 on an
            // all-but-zero inertia) is accepted. See `DiagnosticKind::BadInertia`.
            if min < -(INERTIA_PSD_REL_TOL * scale + INERTIA_PSD_ABS_TOL) {
                push!(
                    line,
                    DiagnosticKind::BadInertia {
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
                    DiagnosticKind::UnsupportedJointType {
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
                DiagnosticKind::Mimic {
                    joint: j.name.clone(),
                    mimicked: m.joint.clone()
                }
            );
        }
        for (role, link) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !link_index.contains_key(link.as_str()) {
                push!(
                    line,
                    DiagnosticKind::MissingLink {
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
                DiagnosticKind::NonFinite {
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
                    DiagnosticKind::NonFinite {
                        element: format!("{el} <axis>"),
                        what: "xyz".into()
                    }
                );
            } else if axis_norm(&j.axis.xyz) < 1e-12 {
                push!(
                    line,
                    DiagnosticKind::ZeroAxis {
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
                DiagnosticKind::MultipleParents {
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
            DiagnosticKind::MultipleRoots {
                roots: roots.join(", ")
            }
        );
    }
    if roots.is_empty() {
        let names: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
        push!(
            lines.link(names[0]),
            DiagnosticKind::Cycle {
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
            // scaled by the largest component first, so huge axes don't overflow
            let big = j.axis.xyz.iter().fold(0.0f64, |m, a| m.max(a.abs()));
            let norm = axis_norm(&j.axis.xyz) / big;
            let axis = [
                j.axis.xyz[0] / big / norm,
                j.axis.xyz[1] / big / norm,
                j.axis.xyz[2] / big / norm,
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
            DiagnosticKind::Cycle {
                links: unreached.join(", ")
            }
        );
        return Err(ModelError { problems });
    }

    // inertias into bodies; link frames
    let mut links = Vec::new();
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
                push!(
                    lines.link(&l.name),
                    DiagnosticKind::NonFinite {
                        element: format!("link '{}' <inertial>", l.name),
                        what: "its inertia in the frame of the body carrying it (a length or mass is too large)".into(),
                    }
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
                None => problems.push(Diagnostic {
                    file: sidecar.file.clone(),
                    line: None,
                    kind: DiagnosticKind::UnknownActuatedJoint {
                        joint: name.clone(),
                        known: known.join(", "),
                    },
                }),
            }
        }
    }
    for (k, c) in sidecar.contacts.iter().enumerate() {
        if !frames.contains_key(c.link.as_str()) {
            problems.push(Diagnostic {
                file: sidecar.file.clone(),
                line: sidecar.contact_lines.get(k).copied().flatten(),
                kind: DiagnosticKind::UnknownContactLink {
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
    match massless_coordinates(&model) {
        _ if overflow => {}
        Ok(joints) => {
            for joint in joints {
                let line = lines.joint(&joint);
                problems.push(Diagnostic {
                    file: file.to_path_buf(),
                    line,
                    kind: DiagnosticKind::SingularMass { joint },
                });
            }
        }
        Err(()) => problems.push(Diagnostic {
            file: file.to_path_buf(),
            line: None,
            kind: DiagnosticKind::NonFinite {
                element: "the mass matrix".into(),
                what: "an entry (the lengths or masses are so large that it overflows)".into(),
            },
        }),
    }
    if !problems.is_empty() {
        return Err(ModelError { problems });
    }
    Ok(model)
}

/// Coordinates whose diagonal mass-matrix entry vanishes at two different
/// configurations (zero and a fixed generic one); `Err` if the mass matrix
/// overflows there.
fn massless_coordinates(model: &Model) -> Result<Vec<String>, ()> {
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
            return Err(());
        }
        let max = (0..n).map(|i| h[i + n * i]).fold(0.0, f64::max);
        for (i, z) in zero_everywhere.iter_mut().enumerate() {
            if h[i + n * i] > 1e-12 * max && h[i + n * i] > 0.0 {
                *z = false;
            }
        }
    }
    Ok((0..n)
        .filter(|&i| zero_everywhere[i])
        .map(|i| model.bodies[i].joint_name.clone())
        .collect())
}

/// Problems found by [`precheck`], with the line of each element.
struct Precheck<'t> {
    file: &'t Path,
    text: &'t str,
    problems: Vec<Diagnostic>,
}

type XmlNode<'a, 'i> = roxmltree::Node<'a, 'i>;

impl Precheck<'_> {
    fn push(&mut self, n: XmlNode, kind: DiagnosticKind) {
        self.problems.push(Diagnostic {
            file: self.file.to_path_buf(),
            line: Some(line_of(self.text, n.range().start)),
            kind,
        });
    }
    fn bad(&mut self, n: XmlNode, message: String) {
        self.push(n, DiagnosticKind::Urdf { message });
    }
    /// The single `<tag>` child of `n`, if any (a repeated one is reported).
    fn once<'a, 'i>(
        &mut self,
        n: XmlNode<'a, 'i>,
        who: &str,
        tag: &str,
    ) -> Option<XmlNode<'a, 'i>> {
        let mut v = n
            .children()
            .filter(|c| c.is_element() && c.tag_name().name() == tag);
        let first = v.next();
        if let Some(extra) = v.next() {
            self.bad(extra, format!("{who} has more than one <{tag}>; keep one"));
        }
        first
    }
    /// Attribute `attr` of `n` as `count` numbers (`count == 1`: a scalar).
    fn number(
        &mut self,
        n: XmlNode,
        who: &str,
        attr: &str,
        count: usize,
        required: bool,
    ) -> Option<Vec<f64>> {
        let tag = n.tag_name().name();
        let Some(v) = n.attribute(attr) else {
            if required {
                self.bad(
                    n,
                    format!("{who} <{tag}> has no {attr} attribute; add {attr}=\"...\""),
                );
            }
            return None;
        };
        let parsed: Result<Vec<f64>, _> = if count == 1 {
            v.trim().parse::<f64>().map(|x| vec![x])
        } else {
            v.split_whitespace().map(str::parse::<f64>).collect()
        };
        match parsed {
            Ok(x) if x.len() == count => Some(x),
            _ => {
                let want = if count == 1 {
                    "a number".to_string()
                } else {
                    format!("{count} space-separated numbers")
                };
                self.bad(n, format!("{who} <{tag}> {attr}=\"{v}\" is not {want}"));
                None
            }
        }
    }
}

/// Checks the `<link>` and `<joint>` elements for what urdf-rs would refuse
/// without naming the element or its line, or would silently misread (it
/// drops the words of a vector that are not numbers, so `xyz="0 abc 0 1"`
/// reads as `0 0 1`): missing names, required elements and attributes,
/// unknown joint types, numbers that do not parse, vectors that are not
/// exactly three numbers, repeated elements, NaN joint limits.
fn precheck(doc: &roxmltree::Document<'_>, text: &str, file: &Path) -> Vec<Diagnostic> {
    const JOINT_TYPES: [&str; 7] = [
        "revolute",
        "continuous",
        "prismatic",
        "fixed",
        "floating",
        "planar",
        "spherical",
    ];
    let mut pc = Precheck {
        file,
        text,
        problems: Vec::new(),
    };
    let robot = doc.root_element();
    // urdf-rs: `velocity` has a default (infinity) only from URDF 1.2 on
    let version_1_2 = robot
        .attribute("version")
        .and_then(|v| {
            let (major, minor) = v.trim().split_once('.')?;
            Some((major.parse::<u32>().ok()?, minor.parse::<u32>().ok()?))
        })
        .is_some_and(|v| v >= (1, 2));
    for el in robot.children().filter(|n| n.is_element()) {
        let tag = el.tag_name().name();
        if tag != "link" && tag != "joint" {
            continue;
        }
        let Some(name) = el.attribute("name") else {
            pc.bad(
                el,
                format!("a <{tag}> has no name attribute; add name=\"...\""),
            );
            continue;
        };
        let who = format!("{tag} '{name}'");
        if tag == "link" {
            let Some(inertial) = pc.once(el, &who, "inertial") else {
                continue;
            };
            let who = format!("{who} <inertial>");
            if let Some(o) = pc.once(inertial, &who, "origin") {
                pc.number(o, &who, "xyz", 3, false);
                pc.number(o, &who, "rpy", 3, false);
            }
            match pc.once(inertial, &who, "mass") {
                Some(m) => {
                    pc.number(m, &who, "value", 1, true);
                }
                None => pc.bad(
                    inertial,
                    format!("{who} has no <mass>; add <mass value=\"...\"/>"),
                ),
            }
            match pc.once(inertial, &who, "inertia") {
                Some(i) => {
                    for a in ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"] {
                        pc.number(i, &who, a, 1, true);
                    }
                }
                None => pc.bad(
                    inertial,
                    format!("{who} has no <inertia>; add <inertia ixx=\"..\" ixy=\"..\" ixz=\"..\" iyy=\"..\" iyz=\"..\" izz=\"..\"/>"),
                ),
            }
            continue;
        }
        match el.attribute("type") {
            None => pc.bad(
                el,
                format!("{who} has no type attribute; add type=\"revolute\" (or continuous, prismatic, fixed)"),
            ),
            Some(t) if !JOINT_TYPES.contains(&t) => pc.push(
                el,
                DiagnosticKind::UnsupportedJointType {
                    joint: name.to_string(),
                    joint_type: t.to_string(),
                },
            ),
            Some(_) => {}
        }
        for link in ["parent", "child"] {
            match pc.once(el, &who, link) {
                Some(n) if n.attribute("link").is_none() => pc.bad(
                    n,
                    format!("{who} <{link}> has no link attribute; add link=\"...\""),
                ),
                Some(_) => {}
                None => pc.bad(
                    el,
                    format!("{who} has no <{link}>; add <{link} link=\"...\"/>"),
                ),
            }
        }
        if let Some(o) = pc.once(el, &who, "origin") {
            pc.number(o, &who, "xyz", 3, false);
            pc.number(o, &who, "rpy", 3, false);
        }
        if let Some(a) = pc.once(el, &who, "axis") {
            pc.number(a, &who, "xyz", 3, true);
        }
        if let Some(l) = pc.once(el, &who, "limit") {
            for (a, required) in [
                ("lower", false),
                ("upper", false),
                ("effort", false),
                ("velocity", !version_1_2),
            ] {
                if pc
                    .number(l, &who, a, 1, required)
                    .is_some_and(|x| x[0].is_nan())
                {
                    pc.push(
                        l,
                        DiagnosticKind::NonFinite {
                            element: format!("{who} <limit>"),
                            what: a.to_string(),
                        },
                    );
                }
            }
        }
        for (tag, attrs) in [
            ("dynamics", &[("damping", false), ("friction", false)][..]),
            ("calibration", &[("rising", false), ("falling", false)][..]),
            ("mimic", &[("multiplier", false), ("offset", false)][..]),
            (
                "safety_controller",
                &[
                    ("soft_lower_limit", false),
                    ("soft_upper_limit", false),
                    ("k_position", false),
                    ("k_velocity", true),
                ][..],
            ),
        ] {
            if let Some(n) = pc.once(el, &who, tag) {
                for &(a, required) in attrs {
                    pc.number(n, &who, a, 1, required);
                }
                if tag == "mimic" && n.attribute("joint").is_none() {
                    pc.bad(
                        n,
                        format!("{who} <mimic> has no joint attribute; add joint=\"...\""),
                    );
                }
            }
        }
    }
    pc.problems
}
