//! `rbdgen info --json`: the same facts as `rbdgen info`, as one JSON
//! object for scripts (`format` 1; SI units: kg, m, rad or m per joint kind,
//! N or N·m, rad/s or m/s). Every number is finite, or the command fails
//! naming the first one that is not.

use crate::finite::NotFinite;
use rbdgen_codegen::Model;
use rbdgen_codegen::model::JointKind;
use serde::Serialize;

/// The document `rbdgen info --json` prints.
#[derive(Serialize)]
pub struct InfoJson<'a> {
    /// Version of this layout.
    pub format: u32,
    /// The robot's name.
    pub robot: &'a str,
    /// `fixed`, `planar` or `floating`.
    pub root: String,
    /// Number of coordinates.
    pub nv: usize,
    /// Total mass (kg), merged links included.
    pub total_mass: f64,
    /// One entry per coordinate, in coordinate order.
    pub coordinates: Vec<Coordinate<'a>>,
    /// One entry per moving body (a coordinate's child, fixed links merged).
    pub bodies: Vec<BodyJson<'a>>,
    /// Every URDF link, with the body that carries it.
    pub links: Vec<LinkJson<'a>>,
    /// The sidecar's contacts.
    pub contacts: Vec<ContactJson<'a>>,
    /// The sidecar's extra task-space frames.
    pub frames: Vec<FrameJson<'a>>,
    /// Coupled mimic joints (`mimic = "coupled"`); empty otherwise.
    pub mimic: Vec<MimicJson<'a>>,
    /// What the loader accepted with a warning (kept or projected
    /// inertias, massless subtrees).
    pub warnings: Vec<String>,
}

/// A coupled mimic joint of [`InfoJson`]: `q = multiplier * q[coordinate] + offset`.
#[derive(Serialize)]
pub struct MimicJson<'a> {
    /// The mimic joint's name.
    pub name: &'a str,
    /// The coordinate it follows.
    pub coordinate: usize,
    /// Its multiplier.
    pub multiplier: f64,
    /// Its offset.
    pub offset: f64,
}

/// A coordinate of [`InfoJson`].
#[derive(Serialize)]
pub struct Coordinate<'a> {
    /// Position in q and v.
    pub index: usize,
    /// The joint's name (`root_*` for the root's).
    pub name: &'a str,
    /// `revolute` or `prismatic`.
    pub joint: &'static str,
    /// The joint axis in the joint frame.
    pub axis: [f64; 3],
    /// The parent body, or `world`.
    pub parent: &'a str,
    /// Whether a motor drives it.
    pub actuated: bool,
    /// `[lower, upper]` position limits, or null.
    pub limits: Option<[f64; 2]>,
    /// Effort limit (N or N·m), or null.
    pub effort: Option<f64>,
    /// Velocity limit, or null.
    pub velocity: Option<f64>,
    /// Rotor inertia added to the mass matrix's diagonal (kg·m² or kg).
    pub armature: f64,
}

/// A body of [`InfoJson`].
#[derive(Serialize)]
pub struct BodyJson<'a> {
    /// The body's (first link's) name.
    pub name: &'a str,
    /// Mass (kg) with merged links.
    pub mass: f64,
    /// Centre of mass in the body frame (m); zero for a massless body.
    pub com: [f64; 3],
}

/// A link of [`InfoJson`].
#[derive(Serialize)]
pub struct LinkJson<'a> {
    /// The URDF link's name.
    pub name: &'a str,
    /// The body carrying it, or `world`.
    pub body: &'a str,
    /// Its own mass (kg).
    pub mass: f64,
}

/// A contact of [`InfoJson`].
#[derive(Serialize)]
pub struct ContactJson<'a> {
    /// The contact's name.
    pub name: &'a str,
    /// The link the point is fixed in.
    pub link: &'a str,
    /// The point in the link frame (m).
    pub point: [f64; 3],
    /// The constrained world axes, e.g. `xyz`.
    pub axes: String,
}

/// A task-space frame of [`InfoJson`].
#[derive(Serialize)]
pub struct FrameJson<'a> {
    /// The frame's name.
    pub name: &'a str,
    /// The link the point is fixed in.
    pub link: &'a str,
    /// The point in the link frame (m).
    pub point: [f64; 3],
}

/// Builds the document; fails naming the first non-finite number.
pub fn info_json(model: &Model) -> Result<InfoJson<'_>, NotFinite> {
    let check = |what: &dyn Fn() -> String, xs: &[f64]| {
        if xs.iter().all(|x| x.is_finite()) {
            Ok(())
        } else {
            Err(NotFinite(what()))
        }
    };
    let body_name = |i: Option<usize>| i.map_or("world", |p| model.bodies[p].name.as_str());
    let total_mass = model.total_mass();
    check(&|| "total mass".into(), &[total_mass])?;
    let mut coordinates = Vec::with_capacity(model.nv());
    for (index, b) in (0..model.nv()).map(|i| (i, model.coordinate(i))) {
        let (joint, axis) = match b.joint {
            JointKind::Revolute { axis } => ("revolute", axis),
            JointKind::Prismatic { axis } => ("prismatic", axis),
        };
        let what = |field: &'static str| move || format!("coordinate '{}' {field}", b.joint_name);
        check(&what("axis"), &axis)?;
        check(&what("limits"), &b.limits.unwrap_or_default())?;
        check(&what("effort limit"), &[b.effort.unwrap_or_default()])?;
        check(&what("velocity limit"), &[b.velocity.unwrap_or_default()])?;
        check(&what("armature"), &[b.armature])?;
        coordinates.push(Coordinate {
            index,
            name: &b.joint_name,
            joint,
            axis,
            parent: body_name(b.parent),
            actuated: b.actuated,
            limits: b.limits,
            effort: b.effort,
            velocity: b.velocity,
            armature: b.armature,
        });
    }
    let mut bodies = Vec::with_capacity(model.bodies.len());
    for b in &model.bodies {
        let m = b.inertia.m;
        let com = if m > 0.0 {
            b.inertia.h.map(|x| x / m)
        } else {
            [0.0; 3]
        };
        check(&|| format!("body '{}' mass", b.name), &[m])?;
        check(&|| format!("body '{}' centre of mass", b.name), &com)?;
        bodies.push(BodyJson {
            name: &b.name,
            mass: m,
            com,
        });
    }
    let mut links = Vec::with_capacity(model.links.len());
    for l in &model.links {
        check(&|| format!("link '{}' mass", l.name), &[l.mass])?;
        links.push(LinkJson {
            name: &l.name,
            body: body_name(l.body),
            mass: l.mass,
        });
    }
    let mut contacts = Vec::with_capacity(model.contacts.len());
    for c in &model.contacts {
        check(&|| format!("contact '{}' point", c.name), &c.point)?;
        contacts.push(ContactJson {
            name: &c.name,
            link: &c.link,
            point: c.point,
            axes: c.axes.to_string(),
        });
    }
    let mut frames = Vec::with_capacity(model.frames.len());
    for f in &model.frames {
        check(&|| format!("frame '{}' point", f.name), &f.point)?;
        frames.push(FrameJson {
            name: &f.name,
            link: &f.link,
            point: f.point,
        });
    }
    let mut mimic = Vec::new();
    for (c, b) in model
        .coupling
        .iter()
        .zip(&model.bodies)
        .filter(|(c, _)| c.mimic)
    {
        check(
            &|| format!("mimic '{}'", b.joint_name),
            &[c.multiplier, c.offset],
        )?;
        mimic.push(MimicJson {
            name: &b.joint_name,
            coordinate: c.coordinate,
            multiplier: c.multiplier,
            offset: c.offset,
        });
    }
    Ok(InfoJson {
        format: 1,
        robot: &model.name,
        root: model.root.to_string(),
        nv: model.nv(),
        total_mass,
        coordinates,
        bodies,
        links,
        contacts,
        frames,
        mimic,
        warnings: model.warnings.iter().map(ToString::to_string).collect(),
    })
}
