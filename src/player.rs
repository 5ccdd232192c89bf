//! `player.html`: one self-contained HTML page per `rbdgen ddp` run that
//! plays the motion in 3D (no network at view time: the renderer, its
//! styles and the data are inline).
//!
//! The robot is drawn from its kinematic tree: every body's world placement
//! per node comes from forward kinematics on the codegen [`Model`] in `f64`
//! ([`rbdgen_codegen::algo::kinematics`]); a body with two or more children
//! (the trunk) is a box over their joints, any other body a capsule from its
//! origin to each child's joint and contact point (a leaf with neither: to
//! its farthest fixed link) with a joint sphere, feet are spheres, and the
//! URDF's primitive `<visual>` boxes, cylinders and spheres are drawn where
//! it has them (meshes are not: [`visual`]). The page (`player/player.js`, a
//! canvas-2D perspective renderer with the painter's algorithm) adds the
//! ground grid and shadows, contact forces as arrows, a phase timeline, a
//! time slider, play/pause, speed, the time and phase, and an orbit camera.
//! URL parameters: `?t=SECONDS` sets the time, `paused=1` starts paused,
//! `az`, `el` (degrees) and `dist` (m) place the camera; the status element
//! (`#status`) carries `data-status="ok"` (or the error), `data-t`,
//! `data-frame` and `data-phase`.

mod scene;
#[cfg(test)]
mod tests;
pub mod visual;

use rbdgen_codegen::Model;
use rbdgen_codegen::algo::{Workspace, kinematics};
use rbdgen_ddp::{DdpSolver, NodeKind};
use rbdgen_runtime::{GRAVITY, ResidualDerivatives};
use scene::{DrawnBody, flat, robot_scale, round, shapes};
use serde::Serialize;

const TEMPLATE: &str = include_str!("player/player.html");
const SCRIPT: &str = include_str!("player/player.js");

/// At most this many frames (states) are written.
pub const MAX_FRAMES: usize = 100_000;
/// At most this many body placements (frames × drawn bodies) are written.
pub const MAX_PLACEMENTS: usize = 1_000_000;
/// At most this many contact arrows per frame.
pub const MAX_CONTACTS: usize = 256;

/// A contact's force at one node: where it acts and what it is (world
/// axes, N; the force of the environment on the robot).
#[derive(Clone, Debug, PartialEq)]
pub struct ContactForce {
    /// The contact's name.
    pub name: String,
    /// The contact point in the world (m).
    pub position: [f64; 3],
    /// The force (N).
    pub force: [f64; 3],
}

/// One frame of the motion.
#[derive(Clone, Debug, PartialEq)]
pub struct PlayerNode {
    /// Time (s); non-decreasing along the nodes.
    pub time: f64,
    /// Configuration `q` (the model's coordinates).
    pub q: Vec<f64>,
    /// The phase's name.
    pub phase: String,
    /// Whether this is a touchdown impact (pre-impact state).
    pub impact: bool,
    /// The contact forces (empty in flight and at impacts).
    pub contacts: Vec<ContactForce>,
}

/// What [`player_html`] draws.
#[derive(Clone, Copy, Debug)]
pub struct PlayerInput<'a> {
    /// The page's title.
    pub title: &'a str,
    /// The robot's model.
    pub model: &'a Model,
    /// The URDF text the model was loaded from, for its primitive visuals
    /// (`None`: capsules only).
    pub urdf: Option<&'a str>,
    /// The ground height (m).
    pub ground: f64,
    /// The frames, in time order.
    pub nodes: &'a [PlayerNode],
}

/// Why a player cannot be written.
#[derive(Debug, thiserror::Error)]
pub enum PlayerError {
    /// No frame to play.
    #[error("the trajectory has no state to play")]
    NoNodes,
    /// More frames or placements than the bounds.
    #[error(
        "{frames} frames of {bodies} bodies are more than the player holds (at most {MAX_FRAMES} frames and {MAX_PLACEMENTS} placements); shorten the trajectory"
    )]
    TooLarge {
        /// Frames given.
        frames: usize,
        /// Bodies drawn.
        bodies: usize,
    },
    /// A configuration of the wrong length.
    #[error("node {node}: q has {len} entries, the robot {nv} coordinates")]
    WrongLength {
        /// The node.
        node: usize,
        /// Entries given.
        len: usize,
        /// Coordinates of the model.
        nv: usize,
    },
    /// A number that is NaN or infinite.
    #[error("node {node}: {what} is {value}, not a finite number")]
    NotFinite {
        /// The node.
        node: usize,
        /// The quantity.
        what: String,
        /// Its value.
        value: f64,
    },
    /// Times that go backwards.
    #[error("node {node}: time {time} s is before the previous node's; times must not decrease")]
    Decreasing {
        /// The node.
        node: usize,
        /// Its time.
        time: f64,
    },
    /// Too many contacts at one node.
    #[error("node {node}: {count} contacts, more than {MAX_CONTACTS}")]
    TooManyContacts {
        /// The node.
        node: usize,
        /// Contacts given.
        count: usize,
    },
    /// The robot is not one of the shipped models.
    #[error("no shipped model named '{0}'")]
    UnknownRobot(String),
    /// JSON serialization failed.
    #[error("JSON: {0}")]
    Json(#[from] serde_json::Error),
}

#[derive(Serialize)]
struct Data<'a> {
    title: &'a str,
    robot: &'a str,
    ground: f64,
    scale: f64,
    weight: f64,
    times: Vec<f64>,
    phase: Vec<usize>,
    phases: Vec<String>,
    impact: Vec<u8>,
    bodies: Vec<DrawnBody>,
    /// Per frame, per drawn body: rotation rows then origin (12 numbers).
    poses: Vec<Vec<f64>>,
    contacts: Vec<String>,
    /// Per frame: `[contact, px, py, pz, fx, fy, fz]` per active contact.
    forces: Vec<Vec<[f64; 7]>>,
}

fn check(node: usize, what: impl Fn() -> String, v: f64) -> Result<f64, PlayerError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(PlayerError::NotFinite {
            node,
            what: what(),
            value: v,
        })
    }
}

/// The self-contained player page of `input`.
pub fn player_html(input: &PlayerInput) -> Result<String, PlayerError> {
    let model = input.model;
    let nodes = input.nodes;
    let nv = model.nv();
    if nodes.is_empty() {
        return Err(PlayerError::NoNodes);
    }
    check(0, || "the ground height".into(), input.ground)?;
    let mut last = f64::NEG_INFINITY;
    for (k, n) in nodes.iter().enumerate() {
        if n.q.len() != nv {
            return Err(PlayerError::WrongLength {
                node: k,
                len: n.q.len(),
                nv,
            });
        }
        check(k, || "the time".into(), n.time)?;
        if n.time < last {
            return Err(PlayerError::Decreasing {
                node: k,
                time: n.time,
            });
        }
        last = n.time;
        for (i, &v) in n.q.iter().enumerate() {
            check(k, || format!("q[{i}] ({})", model.bodies[i].joint_name), v)?;
        }
        if n.contacts.len() > MAX_CONTACTS {
            return Err(PlayerError::TooManyContacts {
                node: k,
                count: n.contacts.len(),
            });
        }
        for c in &n.contacts {
            for (i, &v) in c.position.iter().chain(&c.force).enumerate() {
                let what = if i < 3 { "position" } else { "force" };
                check(k, || format!("contact {}'s {what}", c.name), v)?;
            }
        }
    }
    let mut ws = Workspace::<f64>::new(model);
    kinematics(model, &mut ws, &nodes[0].q);
    let scale = robot_scale(model, &ws);
    let visuals = input.urdf.map(visual::visuals).unwrap_or_default();
    let (drawn, bodies) = shapes(model, &ws, &visuals, scale);
    if nodes.len() > MAX_FRAMES || nodes.len().saturating_mul(drawn.len()) > MAX_PLACEMENTS {
        return Err(PlayerError::TooLarge {
            frames: nodes.len(),
            bodies: drawn.len(),
        });
    }
    let mut phases: Vec<String> = Vec::new();
    let mut contacts: Vec<String> = Vec::new();
    let (mut poses, mut forces, mut phase) = (Vec::new(), Vec::new(), Vec::new());
    for (k, n) in nodes.iter().enumerate() {
        kinematics(model, &mut ws, &n.q);
        let mut pose = Vec::with_capacity(12 * drawn.len());
        for &b in &drawn {
            let m = flat(&ws.x_world[b]);
            for (i, &v) in m.iter().enumerate() {
                pose.push(check(
                    k,
                    || format!("body {}'s placement [{i}]", model.bodies[b].name),
                    v,
                )?);
            }
        }
        poses.push(pose);
        let mut fk = Vec::new();
        for c in &n.contacts {
            let i = contacts
                .iter()
                .position(|x| *x == c.name)
                .unwrap_or_else(|| {
                    contacts.push(c.name.clone());
                    contacts.len() - 1
                });
            let (p, f) = (c.position, c.force);
            fk.push([
                i as f64,
                round(p[0]),
                round(p[1]),
                round(p[2]),
                round(f[0]),
                round(f[1]),
                round(f[2]),
            ]);
        }
        forces.push(fk);
        phase.push(
            phases
                .iter()
                .position(|x| *x == n.phase)
                .unwrap_or_else(|| {
                    phases.push(n.phase.clone());
                    phases.len() - 1
                }),
        );
    }
    let data = Data {
        title: input.title,
        robot: &model.name,
        ground: round(input.ground),
        scale: round(scale),
        weight: round(model.total_mass() * GRAVITY),
        times: nodes.iter().map(|n| round(n.time)).collect(),
        phase,
        phases,
        impact: nodes.iter().map(|n| u8::from(n.impact)).collect(),
        bodies,
        poses,
        contacts,
        forces,
    };
    let json = serde_json::to_string(&data)?;
    // `<` only occurs inside JSON strings, where `\u003c` means the same:
    // no name can close the script element
    let json = json.replace('<', "\\u003c");
    Ok(page(&json))
}

/// The template with the data and the script in place (split at the
/// markers, so nothing in the data is ever taken for a marker).
fn page(json: &str) -> String {
    let (head, rest) = TEMPLATE.split_once("/*DATA*/").unwrap_or((TEMPLATE, ""));
    let (mid, tail) = rest.split_once("/*SCRIPT*/").unwrap_or((rest, ""));
    let mut s = String::with_capacity(TEMPLATE.len() + SCRIPT.len() + json.len());
    for part in [head, json, mid, SCRIPT, tail] {
        s.push_str(part);
    }
    s
}

/// The frames of a solver's trajectory on `model` (the full model of the
/// solver's robot): one per state, the contact forces of each running node
/// at its contact points (the last state repeats the last running node's
/// forces at its own points), none at impacts and in flight.
pub fn solver_nodes<R: ResidualDerivatives>(s: &DdpSolver<R>, model: &Model) -> Vec<PlayerNode> {
    let p = s.problem();
    let times = p.times();
    let nv = model.nv();
    let mut ws = Workspace::<f64>::new(model);
    let mut out: Vec<PlayerNode> = Vec::new();
    let mut last_forces: Vec<(String, [f64; 3])> = Vec::new();
    for (k, x) in s.states().iter().enumerate() {
        let q: Vec<f64> = x.iter().take(nv).copied().collect();
        if q.len() < nv {
            continue;
        }
        kinematics(model, &mut ws, &q);
        let (phase, impact) = match p.nodes().get(k) {
            Some(&NodeKind::Running { phase }) => {
                let l = &s.forces()[k];
                let mut row = 0;
                last_forces.clear();
                for c in p.phase_contacts(phase) {
                    let mut f = [0.0; 3];
                    for a in c.axes.indices() {
                        f[a] = l.get(row).copied().unwrap_or(0.0);
                        row += 1;
                    }
                    last_forces.push((c.name.clone(), f));
                }
                (phase, false)
            }
            Some(&NodeKind::Impact { phase }) => (phase, true),
            None => (p.phase_count().saturating_sub(1), false),
        };
        let contacts = if impact {
            Vec::new()
        } else {
            last_forces
                .iter()
                .filter_map(|(name, f)| {
                    let c = model.contacts.iter().find(|c| c.name == *name)?;
                    let site = model.contact_site(c)?;
                    let position = match site.body {
                        Some(b) => ws.x_world[b].act_point(site.point),
                        None => site.point,
                    };
                    Some(ContactForce {
                        name: name.clone(),
                        position,
                        force: *f,
                    })
                })
                .collect()
        };
        out.push(PlayerNode {
            time: times.get(k).copied().unwrap_or(0.0),
            q,
            phase: if p.phase_count() > 0 {
                p.phase_name(phase).to_string()
            } else {
                String::new()
            },
            impact,
            contacts,
        });
    }
    out
}

/// The player of a solver's trajectory on the shipped robot `robot`.
pub fn shipped_player<R: ResidualDerivatives>(
    s: &DdpSolver<R>,
    robot: &str,
    title: &str,
) -> Result<String, PlayerError> {
    let shipped =
        crate::robots::find(robot).ok_or_else(|| PlayerError::UnknownRobot(robot.to_string()))?;
    let model = crate::robots::model(shipped);
    let nodes = solver_nodes(s, &model);
    player_html(&PlayerInput {
        title,
        model: &model,
        urdf: Some(shipped.urdf),
        ground: s.problem().ground_height(),
        nodes: &nodes,
    })
}
