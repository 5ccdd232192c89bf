//! The player's scene: what is drawn for each body, in its frame (trunk
//! boxes, capsules, joint and foot spheres, the URDF's primitive visuals),
//! and the numbers' rounding.

use super::visual::{Geometry, Visual};
use rbdgen_codegen::Model;
use rbdgen_codegen::algo::Workspace;
use rbdgen_codegen::spatial::Placement;
use serde::Serialize;

/// A drawn primitive in its body's frame.
#[derive(Serialize)]
#[serde(tag = "k", rename_all = "lowercase")]
pub(crate) enum Shape {
    /// A capsule from `a` to `b`.
    Capsule { a: [f64; 3], b: [f64; 3], r: f64 },
    /// A sphere.
    Sphere { c: [f64; 3], r: f64 },
    /// A box: placement `m` (rotation rows, then origin), half sides `h`.
    Box { m: [f64; 12], h: [f64; 3] },
    /// A cylinder along the placement's z: radius, half length.
    Cyl { m: [f64; 12], r: f64, l: f64 },
}

/// A shape and its own colour (`None`: the body's).
#[derive(Serialize)]
pub(crate) struct DrawnShape {
    #[serde(flatten)]
    shape: Shape,
    #[serde(skip_serializing_if = "Option::is_none")]
    col: Option<&'static str>,
}

impl DrawnShape {
    fn own(shape: Shape) -> Self {
        DrawnShape { shape, col: None }
    }
}

/// A drawn body: its name, colour and shapes (its pose per frame is in the
/// page's `poses`).
#[derive(Serialize)]
pub(crate) struct DrawnBody {
    name: String,
    color: &'static str,
    shapes: Vec<DrawnShape>,
}

/// `x` rounded to 1e-5 (positions to 10 µm, rotations to 1e-5): the page
/// stays small and every number short; a number too large to scale is kept.
pub(crate) fn round(x: f64) -> f64 {
    if !(x * 1e5).is_finite() {
        return x;
    }
    let r = (x * 1e5).round() / 1e5;
    if r == 0.0 { 0.0 } else { r }
}

/// A placement as the page reads it: rotation rows, then the origin.
pub(crate) fn flat(x: &Placement<f64>) -> [f64; 12] {
    let mut m = [0.0; 12];
    for i in 0..3 {
        for j in 0..3 {
            m[3 * i + j] = round(x.r[i][j]);
        }
        m[9 + i] = round(x.p[i]);
    }
    m
}

/// The robot's size (m): the diagonal of the box around its body origins and
/// contact points at the first frame, at least 0.1 m.
pub(crate) fn robot_scale(model: &Model, ws: &Workspace<f64>) -> f64 {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    let mut add = |p: [f64; 3]| {
        for i in 0..3 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    };
    for x in &ws.x_world {
        add(x.p);
    }
    for c in &model.contacts {
        if let Some(s) = model.contact_site(c) {
            add(match s.body {
                Some(b) => ws.x_world[b].act_point(s.point),
                None => s.point,
            });
        }
    }
    let d = (0..3).map(|i| (hi[i] - lo[i]).powi(2)).sum::<f64>().sqrt();
    if d.is_finite() { d.max(0.1) } else { 0.1 }
}

const TRUNK: &str = "#3b6bb5";
const LEFT: &str = "#f28e2b";
const RIGHT: &str = "#e0622a";
const VISUAL: &str = "#8c9bb0";

/// The drawn bodies (indices) and their shapes in body frames: a body
/// with two or more children is a trunk box over their joints; any other
/// body has capsules to its children's joints and its contact points (a
/// leaf without either: to its farthest fixed link), a joint sphere, feet;
/// the URDF's primitive visuals are drawn besides, in their own colour.
pub(crate) fn shapes(
    model: &Model,
    ws: &Workspace<f64>,
    visuals: &[Visual],
    scale: f64,
) -> (Vec<usize>, Vec<DrawnBody>) {
    let r = (0.03 * scale).clamp(0.003, 0.2);
    let n = model.nv();
    let long = |p: &[f64; 3]| p.iter().map(|x| x * x).sum::<f64>().sqrt() > 1e-6;
    let mut joints: Vec<Vec<[f64; 3]>> = vec![Vec::new(); n];
    for b in &model.bodies {
        if let Some(p) = b.parent {
            joints[p].push(b.x_tree.p);
        }
    }
    let mut feet: Vec<Vec<[f64; 3]>> = vec![Vec::new(); n];
    for c in &model.contacts {
        if let Some(s) = model.contact_site(c)
            && let Some(b) = s.body
        {
            feet[b].push(s.point);
        }
    }
    let mut vis: Vec<Vec<Shape>> = (0..n).map(|_| Vec::new()).collect();
    for v in visuals {
        let Some(l) = model.link(&v.link) else {
            continue;
        };
        let Some(b) = l.body else { continue };
        let m = flat(&l.placement.compose(&v.origin));
        vis[b].push(match v.geometry {
            Geometry::Box(s) => Shape::Box {
                m,
                h: s.map(|x| x / 2.0),
            },
            Geometry::Cylinder { radius, length } => Shape::Cyl {
                m,
                r: radius,
                l: length / 2.0,
            },
            Geometry::Sphere(radius) => Shape::Sphere {
                c: [m[9], m[10], m[11]],
                r: radius,
            },
        });
    }
    // left / right of the trunk (the first body with two children)
    let trunk_frame = (0..n)
        .find(|&i| joints[i].len() >= 2)
        .map_or(Placement::identity(), |i| ws.x_world[i]);
    let lateral = |p: [f64; 3]| {
        let d = [0, 1, 2].map(|k| p[k] - trunk_frame.p[k]);
        (0..3).map(|k| trunk_frame.r[k][1] * d[k]).sum::<f64>()
    };
    let (mut drawn, mut out) = (Vec::new(), Vec::new());
    for (i, b) in model.bodies.iter().enumerate() {
        let trunk = joints[i].len() >= 2;
        let mut s: Vec<DrawnShape> = Vec::new();
        let mut ends: Vec<[f64; 3]> = joints[i]
            .iter()
            .chain(&feet[i])
            .copied()
            .filter(long)
            .collect();
        if ends.is_empty() {
            let far = model
                .links
                .iter()
                .filter(|l| l.body == Some(i))
                .map(|l| l.placement.p)
                .max_by(|a, b| norm2(a).total_cmp(&norm2(b)));
            ends.extend(far.filter(long));
        }
        if trunk {
            s.push(DrawnShape::own(trunk_box(&joints[i], scale)));
        } else {
            for &p in &ends {
                s.push(DrawnShape::own(Shape::Capsule {
                    a: [0.0; 3],
                    b: p,
                    r,
                }));
            }
            if b.parent.is_some() && !ends.is_empty() {
                let c = [0.0; 3];
                s.push(DrawnShape::own(Shape::Sphere { c, r: 1.5 * r }));
            }
        }
        for &c in &feet[i] {
            s.push(DrawnShape::own(Shape::Sphere { c, r: 1.4 * r }));
        }
        s.extend(
            std::mem::take(&mut vis[i])
                .into_iter()
                .map(|shape| DrawnShape {
                    shape,
                    col: Some(VISUAL),
                }),
        );
        if s.is_empty() {
            continue;
        }
        let color = if trunk {
            TRUNK
        } else if lateral(ws.x_world[i].p) > 1e-6 {
            LEFT
        } else {
            RIGHT
        };
        drawn.push(i);
        out.push(DrawnBody {
            name: b.name.clone(),
            color,
            shapes: s,
        });
    }
    (drawn, out)
}

fn norm2(p: &[f64; 3]) -> f64 {
    p.iter().map(|x| x * x).sum()
}

/// The trunk: a box over the body origin and its attachment points, padded.
fn trunk_box(pts: &[[f64; 3]], scale: f64) -> Shape {
    let mut lo = [0.0f64; 3];
    let mut hi = [0.0f64; 3];
    for p in pts {
        for i in 0..3 {
            lo[i] = lo[i].min(p[i]);
            hi[i] = hi[i].max(p[i]);
        }
    }
    let span = (0..3).map(|i| hi[i] - lo[i]).fold(0.0, f64::max);
    let pad = (0.06 * scale).max(0.01);
    let mut m = [0.0; 12];
    let mut h = [0.0; 3];
    for i in 0..3 {
        m[4 * i] = 1.0;
        m[9 + i] = round((lo[i] + hi[i]) / 2.0);
        h[i] = round(((hi[i] - lo[i]) / 2.0 + pad).max(0.12 * span));
    }
    Shape::Box { m, h }
}
