//! A trajectory in Pinocchio's (and Crocoddyl's) convention, for a robot
//! whose URDF Pinocchio loads with `pinocchio.buildModelFromUrdf(urdf,
//! JointModelFreeFlyer())` (floating root) or without a root joint (fixed
//! root):
//!
//! * `q` = base position `x y z`, base quaternion `qx qy qz qw`, then the
//!   joints in Pinocchio's order (depth-first over the URDF tree, the child
//!   joints of each link sorted by name, as urdfdom hands them to
//!   Pinocchio); a continuous joint is `cos θ, sin θ`.
//! * `v` = base linear velocity in the base frame (`v_local = Rᵀ ṗ`), base
//!   angular velocity in the base frame (`ω_local = E(θ) θ̇`, `E` of the
//!   intrinsic Z-Y-X Euler angles), then the joint rates in the same order.
//!   The rotation, quaternion and `E` are `rbdgen_ddp::math::zyx`'s, the
//!   ones the optimizer's SE(3) step and free-flyer cost use.
//! * `u` = the actuated joints' efforts in that order; empty at impacts.
//!
//! Our floating root is `root_x, root_y, root_z` (world translation) then
//! `root_rz, root_ry, root_rx` (`R = Rz(rz) Ry(ry) Rx(rx)`). A planar root
//! has no Pinocchio counterpart with the same coordinates (Pinocchio's
//! planar joint moves in x-y, ours in x-z): [`PinocchioLayout::new`]
//! refuses it.

use crate::finite::non_finite_path;
use rbdgen_ddp::math::mat_tr_vec;
use rbdgen_ddp::math::zyx::{Zyx, quaternion_zyx};
use rbdgen_runtime::RootKind;
use serde::Serialize;
use std::collections::HashMap;

/// Why a trajectory cannot be exported in Pinocchio's convention.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// A planar root (ours is x-z + pitch; Pinocchio's planar joint is x-y + yaw).
    #[error(
        "robot '{robot}' has a planar root, which has no Pinocchio joint with the same coordinates (Pinocchio's JointModelPlanar moves in x-y); export a floating- or fixed-root robot, or read trajectory.json"
    )]
    PlanarRoot {
        /// The robot.
        robot: String,
    },
    /// A robot that is not one of the shipped models.
    #[error("robot '{0}' is not a shipped model (models/); export a shipped robot")]
    NotShipped(String),
    /// The URDF text is not XML.
    #[error("the URDF of '{robot}' is not XML: {message}")]
    Xml {
        /// The robot.
        robot: String,
        /// The parser's message.
        message: String,
    },
    /// A URDF joint Pinocchio models with several coordinates we do not have.
    #[error(
        "URDF joint '{joint}' of '{robot}' is of type '{kind}', which has no 1-DoF counterpart; only revolute, continuous, prismatic and fixed joints export"
    )]
    UnsupportedJoint {
        /// The robot.
        robot: String,
        /// The joint.
        joint: String,
        /// Its URDF type.
        kind: String,
    },
    /// The URDF's tree has no single root link.
    #[error("the URDF of '{robot}' has {roots} root links; Pinocchio needs exactly one")]
    Roots {
        /// The robot.
        robot: String,
        /// How many links are no joint's child.
        roots: usize,
    },
    /// The robot's coordinates are not the URDF's moving joints (+ the root chain).
    #[error(
        "robot '{robot}': coordinate '{name}' {problem}; the coordinates must be the URDF's moving joints (plus root_x ... root_rx for a floating root)"
    )]
    Coordinates {
        /// The robot.
        robot: String,
        /// The coordinate or joint at fault.
        name: String,
        /// What is wrong with it.
        problem: &'static str,
    },
    /// The robot has coupled mimic joints, which the export does not map.
    #[error(
        "robot '{robot}': joint '{joint}' is a coupled mimic joint; the Pinocchio export maps independent joints only: load the robot with mimic = \"independent\" in its sidecar to export it"
    )]
    Mimic {
        /// The robot.
        robot: String,
        /// The first coupled mimic joint.
        joint: String,
    },
    /// A state or control has the wrong length.
    #[error("{what} has {got} entries, expected {expected}")]
    Length {
        /// Which vector.
        what: String,
        /// Its length.
        got: usize,
        /// The expected length.
        expected: usize,
    },
    /// A number to write is not finite.
    #[error("'{0}' is not finite: the trajectory cannot be exported")]
    NotFinite(String),
    /// JSON serialization failed.
    #[error("JSON: {0}")]
    Json(#[from] serde_json::Error),
}

/// The names of the exported vectors' entries.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Names {
    /// Entries of `q` (`root_joint.x` ... `root_joint.qw`, joints; `J.cos`,
    /// `J.sin` for a continuous joint `J`).
    pub q: Vec<String>,
    /// Entries of `v` (`root_joint.vx` ... `root_joint.wz`, joints).
    pub v: Vec<String>,
    /// Entries of `u` (actuated joints).
    pub u: Vec<String>,
}

/// How our state and controls map onto Pinocchio's.
#[derive(Clone, Debug)]
pub struct PinocchioLayout {
    /// Our indices of root_x, root_y, root_z, root_rz, root_ry, root_rx
    /// (floating root only).
    root: Option<[usize; 6]>,
    /// Per Pinocchio joint: our coordinate index, continuous?
    joints: Vec<(usize, bool)>,
    /// Per Pinocchio actuated joint: its index in our control vector.
    controls: Vec<usize>,
    /// Our coordinate count.
    nv: usize,
    /// Our control count.
    nu: usize,
    /// The entry names.
    pub names: Names,
}

const ROOT: [&str; 6] = [
    "root_x", "root_y", "root_z", "root_rz", "root_ry", "root_rx",
];

struct UrdfJoint {
    name: String,
    kind: String,
    parent: String,
    child: String,
}

/// The URDF's moving joints in Pinocchio's order, each with "continuous?".
///
/// Pinocchio's parser walks urdfdom's tree depth-first from the root link;
/// urdfdom lists a link's child joints in name order (its joints live in a
/// `std::map`), so siblings come sorted by name, fixed joints included.
pub fn pinocchio_joint_order(robot: &str, urdf: &str) -> Result<Vec<(String, bool)>, ExportError> {
    let doc = roxmltree::Document::parse(urdf).map_err(|e| ExportError::Xml {
        robot: robot.into(),
        message: e.to_string(),
    })?;
    let mut joints = Vec::new();
    for j in doc
        .root_element()
        .children()
        .filter(|n| n.has_tag_name("joint"))
    {
        let attr = |tag: &str| {
            j.children()
                .find(|n| n.has_tag_name(tag))
                .and_then(|n| n.attribute("link"))
                .unwrap_or("")
                .to_string()
        };
        joints.push(UrdfJoint {
            name: j.attribute("name").unwrap_or("").into(),
            kind: j.attribute("type").unwrap_or("").into(),
            parent: attr("parent"),
            child: attr("child"),
        });
    }
    let links: Vec<&str> = doc
        .root_element()
        .children()
        .filter(|n| n.has_tag_name("link"))
        .filter_map(|n| n.attribute("name"))
        .collect();
    let roots: Vec<&str> = links
        .iter()
        .copied()
        .filter(|l| !joints.iter().any(|j| j.child == *l))
        .collect();
    if roots.len() != 1 {
        return Err(ExportError::Roots {
            robot: robot.into(),
            roots: roots.len(),
        });
    }
    let mut children: HashMap<&str, Vec<usize>> = HashMap::new();
    for (k, j) in joints.iter().enumerate() {
        children.entry(j.parent.as_str()).or_default().push(k);
    }
    for list in children.values_mut() {
        list.sort_by(|&a, &b| joints[a].name.as_bytes().cmp(joints[b].name.as_bytes()));
    }
    let mut out = Vec::new();
    // explicit stack (preorder): children pushed in reverse name order
    let mut stack: Vec<usize> = children
        .get(roots[0])
        .map(|c| c.iter().rev().copied().collect())
        .unwrap_or_default();
    let mut visited = vec![false; joints.len()];
    while let Some(k) = stack.pop() {
        if std::mem::replace(&mut visited[k], true) {
            continue; // a cycle; the loader refuses those, never loop here
        }
        let j = &joints[k];
        match j.kind.as_str() {
            "fixed" => {}
            "revolute" | "prismatic" => out.push((j.name.clone(), false)),
            "continuous" => out.push((j.name.clone(), true)),
            other => {
                return Err(ExportError::UnsupportedJoint {
                    robot: robot.into(),
                    joint: j.name.clone(),
                    kind: other.into(),
                });
            }
        }
        if let Some(c) = children.get(j.child.as_str()) {
            stack.extend(c.iter().rev().copied());
        }
    }
    Ok(out)
}

impl PinocchioLayout {
    /// The layout of a robot with coordinates `coords` (ours, in order),
    /// control `k` acting on coordinate `actuated[k]`, root `root`, URDF
    /// text `urdf`.
    pub fn new(
        robot: &str,
        coords: &[String],
        actuated: &[usize],
        root: RootKind,
        urdf: &str,
    ) -> Result<PinocchioLayout, ExportError> {
        let bad = |name: &str, problem| ExportError::Coordinates {
            robot: robot.into(),
            name: name.into(),
            problem,
        };
        let index = |name: &str| coords.iter().position(|c| c == name);
        let root_idx = match root {
            RootKind::Planar => {
                return Err(ExportError::PlanarRoot {
                    robot: robot.into(),
                });
            }
            RootKind::Fixed => None,
            RootKind::Floating => {
                let mut r = [0; 6];
                for (slot, name) in r.iter_mut().zip(ROOT) {
                    *slot = index(name).ok_or_else(|| bad(name, "is missing"))?;
                }
                Some(r)
            }
        };
        let order = pinocchio_joint_order(robot, urdf)?;
        let mut joints = Vec::with_capacity(order.len());
        for (name, continuous) in &order {
            let i = index(name).ok_or_else(|| bad(name, "(a URDF joint) is not a coordinate"))?;
            joints.push((i, *continuous));
        }
        let expected = order.len() + if root_idx.is_some() { 6 } else { 0 };
        if expected != coords.len() {
            let extra = coords
                .iter()
                .find(|c| !order.iter().any(|(n, _)| n == *c) && !ROOT.contains(&c.as_str()))
                .map_or("?", |c| c.as_str());
            return Err(bad(extra, "is no moving URDF joint"));
        }
        let mut controls = Vec::new();
        let mut u_names = Vec::new();
        for &(i, _) in &joints {
            if let Some(k) = actuated.iter().position(|&a| a == i) {
                controls.push(k);
                u_names.push(coords[i].clone());
            }
        }
        if let Some(&a) = actuated
            .iter()
            .find(|&&a| !joints.iter().any(|&(i, _)| i == a))
        {
            let name = coords.get(a).map_or("?", |c| c.as_str());
            return Err(bad(
                name,
                "is actuated but is no URDF joint (Pinocchio's u holds joints only)",
            ));
        }
        let mut q = Vec::new();
        let mut v = Vec::new();
        if root_idx.is_some() {
            q.extend(["x", "y", "z", "qx", "qy", "qz", "qw"].map(|s| format!("root_joint.{s}")));
            v.extend(["vx", "vy", "vz", "wx", "wy", "wz"].map(|s| format!("root_joint.{s}")));
        }
        for &(i, continuous) in &joints {
            if continuous {
                q.push(format!("{}.cos", coords[i]));
                q.push(format!("{}.sin", coords[i]));
            } else {
                q.push(coords[i].clone());
            }
            v.push(coords[i].clone());
        }
        Ok(PinocchioLayout {
            root: root_idx,
            joints,
            controls,
            nv: coords.len(),
            nu: actuated.len(),
            names: Names { q, v, u: u_names },
        })
    }

    /// The layout of a robot compiled from `models/` (`rbdgen::robots`).
    pub fn shipped(name: &str) -> Option<Result<PinocchioLayout, ExportError>> {
        let m = crate::robots::find(name)?;
        let model = crate::robots::model(m);
        if let Some(b) = model
            .coupling
            .iter()
            .zip(&model.bodies)
            .find_map(|(c, b)| c.mimic.then_some(b))
        {
            return Some(Err(ExportError::Mimic {
                robot: name.into(),
                joint: b.joint_name.clone(),
            }));
        }
        let coords: Vec<String> = model.bodies.iter().map(|b| b.joint_name.clone()).collect();
        let actuated: Vec<usize> = (0..model.nv())
            .filter(|&i| model.bodies[i].actuated)
            .collect();
        Some(PinocchioLayout::new(
            name, &coords, &actuated, model.root, m.urdf,
        ))
    }

    /// Pinocchio's `(q, v)` of our state `x = [q; q̇]`.
    pub fn state(&self, x: &[f64]) -> Result<(Vec<f64>, Vec<f64>), ExportError> {
        if x.len() != 2 * self.nv {
            return Err(ExportError::Length {
                what: "a state".into(),
                got: x.len(),
                expected: 2 * self.nv,
            });
        }
        let (q, qd) = x.split_at(self.nv);
        let mut pq = Vec::with_capacity(self.names.q.len());
        let mut pv = Vec::with_capacity(self.names.v.len());
        if let Some(r) = self.root {
            let p = [q[r[0]], q[r[1]], q[r[2]]];
            let pd = [qd[r[0]], qd[r[1]], qd[r[2]]];
            let (rz, ry, rx) = (q[r[3]], q[r[4]], q[r[5]]);
            let rates = [qd[r[3]], qd[r[4]], qd[r[5]]];
            pq.extend(p);
            pq.extend(quaternion_zyx(rz, ry, rx));
            let angles = Zyx::new([rz, ry, rx]);
            pv.extend(mat_tr_vec(&angles.rotation(), &pd));
            pv.extend(angles.body_rate(rates));
        }
        for &(i, continuous) in &self.joints {
            if continuous {
                pq.extend([q[i].cos(), q[i].sin()]);
            } else {
                pq.push(q[i]);
            }
            pv.push(qd[i]);
        }
        Ok((pq, pv))
    }

    /// Pinocchio's `u` of our control `u` (empty stays empty: an impact).
    pub fn control(&self, u: &[f64]) -> Result<Vec<f64>, ExportError> {
        if u.is_empty() {
            return Ok(Vec::new());
        }
        if u.len() != self.nu {
            return Err(ExportError::Length {
                what: "a control".into(),
                got: u.len(),
                expected: self.nu,
            });
        }
        Ok(self.controls.iter().map(|&k| u[k]).collect())
    }

    /// The export of states `xs` (one per node plus one) and controls `us`
    /// (one per node, empty at impacts), with the node kinds.
    pub fn trajectory(
        &self,
        robot: &str,
        xs: &[Vec<f64>],
        us: &[Vec<f64>],
        nodes: &[String],
    ) -> Result<PinocchioTrajectory, ExportError> {
        let mut t = PinocchioTrajectory {
            robot: robot.into(),
            convention: CONVENTION.into(),
            names: self.names.clone(),
            nodes: nodes.to_vec(),
            time: Vec::new(),
            ground: 0.0,
            contacts: Vec::new(),
            active: Vec::new(),
            q: Vec::with_capacity(xs.len()),
            v: Vec::with_capacity(xs.len()),
            u: Vec::with_capacity(us.len()),
        };
        for x in xs {
            let (q, v) = self.state(x)?;
            t.q.push(q);
            t.v.push(v);
        }
        for u in us {
            t.u.push(self.control(u)?);
        }
        Ok(t)
    }
}

const CONVENTION: &str = "pinocchio.buildModelFromUrdf(urdf, JointModelFreeFlyer()) (fixed root: no root joint): q = [x y z qx qy qz qw, joints], v = [base linear velocity in the base frame, base angular velocity in the base frame, joint rates], u = actuated joints, in Pinocchio's joint order; u = [] at impact nodes";

/// A contact of the exported robot.
#[derive(Clone, Debug, Serialize)]
pub struct ExportContact {
    /// The contact's name (the sidecar's).
    pub name: String,
    /// The URDF link the point is fixed in (a frame of Pinocchio's model).
    pub link: String,
    /// The point in that link's frame (m).
    pub point: [f64; 3],
}

/// The exported file (`rbdgen ddp --export-pinocchio FILE.json`).
#[derive(Clone, Debug, Serialize)]
pub struct PinocchioTrajectory {
    /// The robot (`models/NAME.urdf`).
    pub robot: String,
    /// The convention, in words.
    pub convention: String,
    /// Entry names of `q`, `v`, `u`.
    pub names: Names,
    /// `running` or `impact` per node.
    pub nodes: Vec<String>,
    /// Time of each state (s), one per node plus one (an impact takes none).
    pub time: Vec<f64>,
    /// The ground height (m), the world z the feet land on.
    pub ground: f64,
    /// The robot's contacts: name, URDF link (a Pinocchio frame) and point.
    pub contacts: Vec<ExportContact>,
    /// Per state, the names of the contacts active there.
    pub active: Vec<Vec<String>>,
    /// Configurations, one per node plus one.
    pub q: Vec<Vec<f64>>,
    /// Velocities, one per node plus one.
    pub v: Vec<Vec<f64>>,
    /// Controls, one per node (empty at impacts).
    pub u: Vec<Vec<f64>>,
}

impl PinocchioTrajectory {
    /// Pretty JSON; every number finite, or [`ExportError::NotFinite`] naming the first.
    pub fn to_json(&self) -> Result<String, ExportError> {
        let value = serde_json::to_value(self)?;
        if let Some(path) = non_finite_path(&value) {
            return Err(ExportError::NotFinite(path));
        }
        Ok(serde_json::to_string_pretty(&value)?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const URDF: &str = r#"<robot name="t">
      <link name="base"/><link name="b"/><link name="a"/><link name="c"/><link name="d"/><link name="e"/>
      <joint name="zz_fixed" type="fixed"><parent link="base"/><child link="c"/></joint>
      <joint name="b_joint" type="revolute"><parent link="base"/><child link="b"/></joint>
      <joint name="a_joint" type="continuous"><parent link="base"/><child link="a"/></joint>
      <joint name="d_joint" type="prismatic"><parent link="c"/><child link="d"/></joint>
      <joint name="e_joint" type="revolute"><parent link="a"/><child link="e"/></joint>
    </robot>"#;

    #[test]
    fn pinocchio_order_is_depth_first_with_sorted_children() {
        let order = pinocchio_joint_order("t", URDF).unwrap();
        let names: Vec<&str> = order.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, ["a_joint", "e_joint", "b_joint", "d_joint"]);
        assert!(order[0].1 && !order[1].1);
    }

    #[test]
    fn layout_maps_names_roots_and_controls() {
        let coords: Vec<String> = ROOT
            .iter()
            .map(|s| s.to_string())
            .chain(["b_joint", "d_joint", "a_joint", "e_joint"].map(String::from))
            .collect();
        // controls act on b, d, e (our order); a is passive
        let l = PinocchioLayout::new("t", &coords, &[6, 7, 9], RootKind::Floating, URDF).unwrap();
        assert_eq!(l.names.u, ["e_joint", "b_joint", "d_joint"]);
        assert_eq!(l.names.q.len(), 7 + 5);
        assert_eq!(l.control(&[1.0, 2.0, 3.0]).unwrap(), [3.0, 1.0, 2.0]);
        assert!(l.control(&[]).unwrap().is_empty());
        let mut x = vec![0.0; 20];
        x[2] = 0.5; // root_z
        x[3] = std::f64::consts::FRAC_PI_2; // yaw 90°
        x[10] = 1.0; // root_x rate: world x = base -y after the yaw
        x[8] = 0.25; // a_joint
        let (q, v) = l.state(&x).unwrap();
        assert_eq!(&q[..3], &[0.0, 0.0, 0.5]);
        assert!((q[5] - (0.5f64).sqrt()).abs() < 1e-15 && (q[6] - (0.5f64).sqrt()).abs() < 1e-15);
        assert!((q[7] - 0.25f64.cos()).abs() < 1e-15 && (q[8] - 0.25f64.sin()).abs() < 1e-15);
        assert!(v[0].abs() < 1e-15 && (v[1] + 1.0).abs() < 1e-15);
        assert!(matches!(l.state(&x[1..]), Err(ExportError::Length { .. })));
        assert!(matches!(
            PinocchioLayout::new("t", &coords, &[6], RootKind::Planar, URDF),
            Err(ExportError::PlanarRoot { .. })
        ));
        assert!(matches!(
            PinocchioLayout::new("t", &coords[..9], &[6], RootKind::Floating, URDF),
            Err(ExportError::Coordinates { .. })
        ));
    }

    #[test]
    fn non_finite_numbers_are_refused() {
        let coords: Vec<String> = ["a_joint", "e_joint", "b_joint", "d_joint"]
            .map(String::from)
            .into();
        let l = PinocchioLayout::new("t", &coords, &[0, 1, 2, 3], RootKind::Fixed, URDF).unwrap();
        let mut x = vec![0.0; 8];
        let t = l.trajectory("t", &[x.clone()], &[], &[]).unwrap();
        assert!(t.to_json().is_ok());
        x[5] = f64::NAN;
        let t = l.trajectory("t", &[x], &[], &[]).unwrap();
        assert!(matches!(t.to_json(), Err(ExportError::NotFinite(p)) if p.starts_with("v[0]")));
    }
}
