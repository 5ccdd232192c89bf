//! The kinematic-tree model: bodies with one 1-DoF joint each, in
//! topological order (a parent always precedes its children).
//!
//! This is what the URDF loader produces and every algorithm reads. It holds
//! no urdf-rs types: the emitter and the algorithms never see the URDF.

pub mod bounds;
pub mod error;
pub mod perturb;
pub mod sidecar;

use crate::dynamics::spatial::{Inertia, Placement};
use error::Warning;
use rbdgen_runtime::{Contact, Frame, RootKind};

/// The kind and axis of a body's joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointKind {
    /// Rotation about the unit `axis` (joint frame = body frame).
    Revolute {
        /// Unit axis.
        axis: [f64; 3],
    },
    /// Translation along the unit `axis`.
    Prismatic {
        /// Unit axis.
        axis: [f64; 3],
    },
}

impl JointKind {
    /// The unit axis.
    pub fn axis(&self) -> [f64; 3] {
        match *self {
            JointKind::Revolute { axis } | JointKind::Prismatic { axis } => axis,
        }
    }
}

/// One moving body: a coordinate, its joint, and the links merged into it.
#[derive(Clone, Debug)]
pub struct Body {
    /// Name of the coordinate (URDF joint name or `root_*`).
    pub joint_name: String,
    /// Name of the body (its URDF link, or `root_*_body` for root-chain bodies).
    pub name: String,
    /// Parent body index; `None` is the world (or a fixed root link).
    pub parent: Option<usize>,
    /// Joint frame in the parent body's frame, at zero joint angle.
    pub x_tree: Placement<f64>,
    /// The joint.
    pub joint: JointKind,
    /// Spatial inertia of the body and all links merged into it, body frame.
    pub inertia: Inertia<f64>,
    /// Whether the coordinate is actuated (`S` selects it).
    pub actuated: bool,
    /// Joint position limits `[lower, upper]`, if the URDF gives finite ones.
    pub limits: Option<[f64; 2]>,
    /// Effort limit, if the URDF gives a positive one.
    pub effort: Option<f64>,
    /// Velocity limit (bound on `|v|`), if the URDF gives a finite positive one.
    pub velocity: Option<f64>,
    /// Rotor inertia added to `H`'s diagonal (Pinocchio's `armature`), 0 if none.
    pub armature: f64,
}

/// How a body's joint value follows a coordinate: `q_b = multiplier · q_c +
/// offset`, `v_b = multiplier · v_c`, `a_b = multiplier · a_c` (a coupled
/// `<mimic>` joint; `multiplier = 1`, `offset = 0` for the coordinate's own
/// body).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coupling {
    /// The coordinate driving the body.
    pub coordinate: usize,
    /// `<mimic multiplier>` (1 for an independent joint).
    pub multiplier: f64,
    /// `<mimic offset>` (0 for an independent joint).
    pub offset: f64,
    /// Whether the body's joint is a coupled mimic joint.
    pub mimic: bool,
}

/// A URDF link's frame: the body it was merged into and where it sits there.
#[derive(Clone, Debug)]
pub struct LinkFrame {
    /// Link name.
    pub name: String,
    /// The body carrying it; `None` = the world (links fixed to a fixed root).
    pub body: Option<usize>,
    /// The link frame in that body's frame.
    pub placement: Placement<f64>,
    /// The link's own mass (before merging).
    pub mass: f64,
}

/// A contact resolved against the model: the body and the point in its frame.
#[derive(Clone, Copy, Debug)]
pub struct ContactSite {
    /// The body carrying the point; `None` = the world.
    pub body: Option<usize>,
    /// The point in the body frame.
    pub point: [f64; 3],
}

/// A loaded robot: the tree, its link frames, the sidecar's contacts.
///
/// Without coupled mimic joints there is one body per coordinate (body `i`
/// is coordinate `i`). With them (sidecar `mimic = "coupled"`) a mimic
/// joint's body follows its leader's coordinate ([`Model::coupling`]) and
/// has none of its own: the coordinates are the independent joints
/// ([`Model::coords`]), and the algorithms expand `q, v, a` to every body at
/// their start and project torques (`τ_leader += multiplier · τ_mimic`) and
/// Jacobian columns onto the coordinates at their end.
#[derive(Clone, Debug)]
pub struct Model {
    /// Robot name (URDF `<robot name>`, or the file stem).
    pub name: String,
    /// How the root is attached.
    pub root: RootKind,
    /// Bodies, one per moving joint, parents before children.
    pub bodies: Vec<Body>,
    /// The body of each coordinate, increasing (every body without mimics).
    pub coords: Vec<usize>,
    /// Per body, the coordinate driving it.
    pub coupling: Vec<Coupling>,
    /// Every URDF link's frame, in URDF order.
    pub links: Vec<LinkFrame>,
    /// Contacts declared by the sidecar (may be empty).
    pub contacts: Vec<Contact>,
    /// The sidecar's extra task-space frames (`[[frames]]`, may be empty).
    pub frames: Vec<Frame>,
    /// Coordinates that move no mass (`H` is singular; loaded only with the
    /// sidecar's `massless = "allow"`), in coordinate order.
    pub singular: Vec<usize>,
    /// What the loader accepted with a warning (non-physical inertias kept or
    /// projected, coordinates that move no mass).
    pub warnings: Vec<Warning>,
}

impl Model {
    /// Number of coordinates.
    pub fn nv(&self) -> usize {
        self.coords.len()
    }

    /// Number of bodies (`nv` plus the coupled mimic joints).
    pub fn nb(&self) -> usize {
        self.bodies.len()
    }

    /// Whether some body is a coupled mimic joint (`nb > nv`).
    pub fn has_mimic(&self) -> bool {
        self.bodies.len() != self.coords.len()
    }

    /// The body of coordinate `i` (its joint's name is the coordinate's).
    pub fn coordinate(&self, i: usize) -> &Body {
        &self.bodies[self.coords[i]]
    }

    /// The coordinates' bodies with their parents as coordinate indices
    /// ([`Model::coordinate_parents`]): what a coordinate-indexed consumer
    /// (the emitter's constants, `Robot::parent`) reads. The bodies
    /// themselves without mimic joints.
    pub fn coordinate_bodies(&self) -> Vec<Body> {
        if !self.has_mimic() {
            return self.bodies.clone();
        }
        let parents = self.coordinate_parents();
        (0..self.nv())
            .map(|i| Body {
                parent: parents[i],
                ..self.coordinate(i).clone()
            })
            .collect()
    }

    /// A parent per coordinate such that `H`'s nonzeros below the diagonal
    /// lie at ancestors (the tree-sparse factorization's requirement): the
    /// nearest coordinate ancestor's body when coupling keeps that pattern,
    /// else the chain `i - 1` (a dense factorization). The bodies' parents
    /// without mimic joints.
    pub fn coordinate_parents(&self) -> Vec<Option<usize>> {
        if !self.has_mimic() {
            return self.bodies.iter().map(|b| b.parent).collect();
        }
        let n = self.nv();
        let mut coord_of_body = vec![None; self.nb()];
        for (i, &b) in self.coords.iter().enumerate() {
            coord_of_body[b] = Some(i);
        }
        let tree: Vec<Option<usize>> = self
            .coords
            .iter()
            .map(|&b| {
                let mut p = self.bodies[b].parent;
                while let Some(k) = p {
                    if let Some(c) = coord_of_body[k] {
                        return Some(c);
                    }
                    p = self.bodies[k].parent;
                }
                None
            })
            .collect();
        let mut members: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (b, c) in self.coupling.iter().enumerate() {
            members[c.coordinate].push(b);
        }
        let related = |a: usize, b: usize| self.is_ancestor(a, b) || self.is_ancestor(b, a);
        let tree_ancestor = |i: usize, j: usize| {
            let mut cur = Some(j);
            while let Some(k) = cur {
                if k == i {
                    return true;
                }
                cur = tree[k];
            }
            false
        };
        for j in 0..n {
            for i in 0..j {
                let coupled = members[i]
                    .iter()
                    .any(|&a| members[j].iter().any(|&b| related(a, b)));
                if coupled && !tree_ancestor(i, j) {
                    return (0..n).map(|i| i.checked_sub(1)).collect();
                }
            }
        }
        tree
    }

    /// Index of the coordinate named `name`.
    pub fn coordinate_index(&self, name: &str) -> Option<usize> {
        self.coords
            .iter()
            .position(|&b| self.bodies[b].joint_name == name)
    }

    /// The frame of link `name`.
    pub fn link(&self, name: &str) -> Option<&LinkFrame> {
        self.links.iter().find(|l| l.name == name)
    }

    /// Total mass of the robot.
    pub fn total_mass(&self) -> f64 {
        self.links.iter().map(|l| l.mass).sum()
    }

    /// Resolves a contact's link and point to a body and a point in its frame.
    pub fn contact_site(&self, c: &Contact) -> Option<ContactSite> {
        let link = self.link(&c.link)?;
        Some(ContactSite {
            body: link.body,
            point: link.placement.act_point(c.point),
        })
    }

    /// Total mass of the moving bodies (what the centre of mass averages:
    /// links welded to the world on a fixed root are left out, as in
    /// Pinocchio's `computeTotalMass`).
    pub fn moving_mass(&self) -> f64 {
        self.bodies.iter().map(|b| b.inertia.m).sum()
    }

    /// The task-space frames with `contacts` as the contacts: one frame per
    /// contact (its name, link and point), then the sidecar's frames.
    pub fn task_frames(&self, contacts: &[Contact]) -> Vec<Frame> {
        contacts
            .iter()
            .map(|c| Frame {
                name: c.name.clone(),
                link: c.link.clone(),
                point: c.point,
            })
            .chain(self.frames.iter().cloned())
            .collect()
    }

    /// Resolves a frame's link and point to a body and a point in its frame.
    pub fn frame_site(&self, f: &Frame) -> Option<ContactSite> {
        let link = self.link(&f.link)?;
        Some(ContactSite {
            body: link.body,
            point: link.placement.act_point(f.point),
        })
    }

    /// Position limits `(lower, upper)` per coordinate (infinite where none).
    pub fn position_limits(&self) -> Vec<(f64, f64)> {
        self.coords
            .iter()
            .map(|&b| &self.bodies[b])
            .map(|b| {
                b.limits
                    .map_or((f64::NEG_INFINITY, f64::INFINITY), |[l, u]| (l, u))
            })
            .collect()
    }

    /// Velocity limits per coordinate (infinite where none).
    pub fn velocity_limits(&self) -> Vec<f64> {
        self.coords
            .iter()
            .map(|&b| self.bodies[b].velocity.unwrap_or(f64::INFINITY))
            .collect()
    }

    /// Whether body `anc` is `b` or one of its ancestors.
    pub fn is_ancestor(&self, anc: usize, b: usize) -> bool {
        let mut cur = Some(b);
        while let Some(i) = cur {
            if i == anc {
                return true;
            }
            cur = self.bodies[i].parent;
        }
        false
    }
}
