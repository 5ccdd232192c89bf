//! Stick figures for the DDP motion figure (drawing only, not problem
//! knowledge): any robot's kinematic tree ([`tree_frames`]: trunk, hips,
//! knees, feet from the model's body placements, side and front views), and
//! the planar quadruped's and the Mini Cheetah's own drawings, `(x, z)` per
//! state, as `figures::motion` takes them.

use nalgebra::DVector;
use rbdgen_codegen::Model;
use rbdgen_codegen::algo::{Workspace, kinematics};
use rbdgen_gaits::problems::mini_cheetah::NV;
use rbdgen_runtime::Robot;

/// Which part of a stick figure a line is (drawn in its own colour).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    /// The trunk.
    Body,
    /// A right leg (or a planar robot's legs).
    Right,
    /// A left leg.
    Left,
}

/// One state's stick figure in the side view `(x, z)` (m).
#[derive(Clone, Debug, PartialEq)]
pub struct Stick {
    /// Polylines and what they are.
    pub lines: Vec<(Side, Vec<(f64, f64)>)>,
    /// The feet: contact name and position.
    pub feet: Vec<(String, (f64, f64))>,
    /// The front view `(y, z)` (m), empty for a planar robot.
    pub front: Vec<(Side, Vec<(f64, f64)>)>,
    /// The feet in the front view.
    pub front_feet: Vec<(String, (f64, f64))>,
}

/// Stick figures per state of the planar quadruped: the body, each leg
/// hip - knee - foot.
pub fn planar_frames(xs: &[DVector<f64>]) -> Vec<Stick> {
    let mut out = Vec::new();
    for x in xs {
        let (px, pz, th) = (x[0], x[1], x[2]);
        // rotation about +y: (x, z) ↦ (x cos + z sin, -x sin + z cos)
        let rot = |a: f64, v: (f64, f64)| {
            (
                v.0 * a.cos() + v.1 * a.sin(),
                -v.0 * a.sin() + v.1 * a.cos(),
            )
        };
        let hip = |dx: f64| {
            let r = rot(th, (dx, 0.0));
            (px + r.0, pz + r.1)
        };
        let knee = |dx: f64, qh: f64| {
            let h = hip(dx);
            let r = rot(th + qh, (0.0, -0.209));
            (h.0 + r.0, h.1 + r.1)
        };
        let foot = |dx: f64, qh: f64, qk: f64| {
            let k = knee(dx, qh);
            let r = rot(th + qh + qk, (0.0, -0.195));
            (k.0 + r.0, k.1 + r.1)
        };
        let (fb, ff) = (foot(-0.19, x[5], x[6]), foot(0.19, x[3], x[4]));
        out.push(Stick {
            lines: vec![
                (Side::Body, vec![hip(-0.19), hip(0.19)]),
                (Side::Right, vec![hip(-0.19), knee(-0.19, x[5]), fb]),
                (Side::Right, vec![hip(0.19), knee(0.19, x[3]), ff]),
            ],
            feet: vec![("back_foot".into(), fb), ("front_foot".into(), ff)],
            front: Vec::new(),
            front_feet: Vec::new(),
        });
    }
    out
}

/// Stick figures of the Mini Cheetah per state, side and front views, both sides:
/// the body (hind hip to front hip), each leg hip - knee - foot, the right
/// legs as [`Side::Right`], the left ones as [`Side::Left`]. Hips and knees
/// from the body pose and the model's leg offsets (drawing only); feet
/// from the robot's kinematics.
pub fn side_view<R: Robot>(robot: &mut R, xs: &[DVector<f64>]) -> Vec<Stick> {
    let mut p = vec![0.0; robot.contact_rows()];
    let names: Vec<String> = robot.contacts().iter().map(|c| c.name.clone()).collect();
    let foot = |name: &str| names.iter().position(|c| c == name).unwrap_or(0);
    // (leg index in q, x offset, side sign, contact)
    let legs = [
        (0, 0.19, -1.0, "toe_fr"),
        (1, 0.19, 1.0, "toe_fl"),
        (2, -0.19, -1.0, "toe_hr"),
        (3, -0.19, 1.0, "toe_hl"),
    ];
    let mut out = Vec::new();
    for x in xs {
        let q = &x.as_slice()[..NV];
        robot.contact_positions(q, &mut p);
        let r = rotation(q[3], q[4], q[5]);
        let hip = |dx: f64, sy: f64| {
            let o = apply(&r, [dx, sy * 0.049, 0.0]);
            [q[0] + o[0], q[1] + o[1], q[2] + o[2]]
        };
        let knee = |dx: f64, sy: f64, leg: usize| {
            let (qa, qh) = (q[6 + 3 * leg], q[6 + 3 * leg + 1]);
            // ab/ad about x, then the hip about -y
            let ra = mul(&r, &rotation(0.0, 0.0, qa));
            let rh = mul(&ra, &rotation(0.0, -qh, 0.0));
            let a = apply(&ra, [0.0, sy * 0.062, 0.0]);
            let b = apply(&rh, [0.0, 0.0, -0.209]);
            let h = hip(dx, sy);
            [h[0] + a[0] + b[0], h[1] + a[1] + b[1], h[2] + a[2] + b[2]]
        };
        let (hh, hf) = (hip(-0.19, -1.0), hip(0.19, -1.0));
        let (fr, fl) = (hip(0.19, -1.0), hip(0.19, 1.0));
        let mut stick = Stick {
            lines: vec![(Side::Body, vec![(hh[0], hh[2]), (hf[0], hf[2])])],
            feet: Vec::new(),
            front: vec![(Side::Body, vec![(fr[1], fr[2]), (fl[1], fl[2])])],
            front_feet: Vec::new(),
        };
        for (leg, dx, sy, name) in legs {
            let (h, k) = (hip(dx, sy), knee(dx, sy, leg));
            let f = foot(name);
            let toe = (p[3 * f], p[3 * f + 2]);
            let side = if sy < 0.0 { Side::Right } else { Side::Left };
            stick
                .lines
                .push((side, vec![(h[0], h[2]), (k[0], k[2]), toe]));
            stick.feet.push((name.to_string(), toe));
            let toe_y = (p[3 * f + 1], p[3 * f + 2]);
            stick
                .front
                .push((side, vec![(h[1], h[2]), (k[1], k[2]), toe_y]));
            stick.front_feet.push((name.to_string(), toe_y));
        }
        out.push(stick);
    }
    out
}

/// Where a segment from a body's origin ends.
#[derive(Clone, Copy, Debug)]
enum End {
    /// A child body's origin (its joint).
    Child(usize),
    /// A point in the body's frame (a contact point, a fixed link).
    Point([f64; 3]),
}

/// What is drawn of each body (from the model, once).
struct Tree {
    /// Per body: whether it is a trunk (two or more children): drawn as the
    /// outline of its origin, child joints and contact points.
    trunk: Vec<bool>,
    /// Per body: where its segments end (its children's joints and its
    /// contact points; a leaf with neither: its farthest fixed link), none
    /// at the body's origin in the model's zero configuration.
    ends: Vec<Vec<End>>,
    /// The contacts: name, body (`None`: the world) and point in its frame.
    feet: Vec<(String, Option<usize>, [f64; 3])>,
}

impl Tree {
    fn of(model: &Model) -> Tree {
        let n = model.nb();
        let long = |p: &[f64; 3]| p.iter().map(|x| x * x).sum::<f64>() > 1e-12;
        let mut ends: Vec<Vec<End>> = vec![Vec::new(); n];
        let mut children = vec![0usize; n];
        for (i, b) in model.bodies.iter().enumerate() {
            if let Some(p) = b.parent {
                children[p] += 1;
                if long(&b.x_tree.p) {
                    ends[p].push(End::Child(i));
                }
            }
        }
        let mut feet = Vec::new();
        for c in &model.contacts {
            if let Some(site) = model.contact_site(c) {
                if let Some(b) = site.body.filter(|_| long(&site.point)) {
                    ends[b].push(End::Point(site.point));
                }
                feet.push((c.name.clone(), site.body, site.point));
            }
        }
        for (i, e) in ends.iter_mut().enumerate() {
            if e.is_empty() && children[i] == 0 {
                let far = model
                    .links
                    .iter()
                    .filter(|l| l.body == Some(i))
                    .map(|l| l.placement.p)
                    .filter(long)
                    .max_by(|a, b| norm2(a).total_cmp(&norm2(b)));
                e.extend(far.map(End::Point));
            }
        }
        let trunk = children.iter().map(|&c| c >= 2).collect();
        Tree { trunk, ends, feet }
    }

    /// Body `i`'s segment ends in the world at the placements `ws`.
    fn world_ends(&self, ws: &Workspace<f64>, i: usize) -> Vec<[f64; 3]> {
        self.ends[i]
            .iter()
            .map(|e| match *e {
                End::Child(c) => ws.x_world[c].p,
                End::Point(p) => ws.x_world[i].act_point(p),
            })
            .collect()
    }

    /// The colour of each body at the placements `ws`: trunks
    /// [`Side::Body`]; the others by the side of the first trunk's `x-z`
    /// plane their segments lie on (near the plane: [`Side::Body`]); all
    /// [`Side::Right`] for a robot with no trunk or nothing off the plane.
    fn sides(&self, ws: &Workspace<f64>) -> Vec<Side> {
        let n = self.trunk.len();
        let Some(t) = (0..n).find(|&i| self.trunk[i]) else {
            return vec![Side::Right; n];
        };
        let frame = ws.x_world[t];
        let lateral = |i: usize| {
            let mut pts = self.world_ends(ws, i);
            pts.push(ws.x_world[i].p);
            let mean = |k: usize| pts.iter().map(|p| p[k]).sum::<f64>() / pts.len() as f64;
            let d = [0, 1, 2].map(|k| mean(k) - frame.p[k]);
            (0..3).map(|k| frame.r[k][1] * d[k]).sum::<f64>()
        };
        let lat: Vec<f64> = (0..n).map(lateral).collect();
        let off = 1e-3 * (1.0 + lat.iter().fold(0.0f64, |a, l| a.max(l.abs())));
        if lat.iter().all(|l| l.abs() <= off) {
            return vec![Side::Right; n];
        }
        (0..n)
            .map(|i| match i {
                _ if self.trunk[i] => Side::Body,
                _ if lat[i] > off => Side::Left,
                _ if lat[i] < -off => Side::Right,
                _ => Side::Body,
            })
            .collect()
    }

    /// One state's figure at the placements `ws`.
    fn stick(&self, ws: &Workspace<f64>, sides: &[Side]) -> Stick {
        let mut s = Stick {
            lines: Vec::new(),
            feet: Vec::new(),
            front: Vec::new(),
            front_feet: Vec::new(),
        };
        let side_of = |p: [f64; 3]| (p[0], p[2]);
        let front_of = |p: [f64; 3]| (p[1], p[2]);
        for (i, &side) in sides.iter().enumerate() {
            let o = ws.x_world[i].p;
            let world = self.world_ends(ws, i);
            if self.trunk[i] {
                let pts: Vec<[f64; 3]> = std::iter::once(o).chain(world).collect();
                let outline =
                    |f: &dyn Fn([f64; 3]) -> (f64, f64)| hull(pts.iter().map(|&p| f(p)).collect());
                s.lines.push((Side::Body, outline(&side_of)));
                s.front.push((Side::Body, outline(&front_of)));
                continue;
            }
            for p in world {
                s.lines.push((side, vec![side_of(o), side_of(p)]));
                s.front.push((side, vec![front_of(o), front_of(p)]));
            }
        }
        for (name, body, p) in &self.feet {
            let w = body.map_or(*p, |b| ws.x_world[b].act_point(*p));
            s.feet.push((name.clone(), side_of(w)));
            s.front_feet.push((name.clone(), front_of(w)));
        }
        s
    }
}

/// Stick figures of any robot per state from its kinematic tree, as the
/// player draws it: body placements by [`kinematics`] on `model` (whose
/// coordinates are the states' first entries), every body a segment from
/// its joint to each child's joint and each contact point (a leaf with
/// neither: to its farthest fixed link), a trunk (a body with two or more
/// children) the outline of its joints; side view `(x, z)` and front view
/// `(y, z)` (none when no point leaves the `x-z` plane); right legs
/// [`Side::Right`], left ones [`Side::Left`] (by the first trunk's `y`
/// axis), the feet at the model's contact points. A state shorter than the
/// model's coordinates is drawn empty.
pub fn tree_frames(model: &Model, xs: &[DVector<f64>]) -> Vec<Stick> {
    let tree = Tree::of(model);
    let nv = model.nv();
    let mut ws = Workspace::<f64>::new(model);
    let mut sides: Option<Vec<Side>> = None;
    let mut out: Vec<Stick> = xs
        .iter()
        .map(|x| {
            if x.len() < nv {
                return Stick {
                    lines: Vec::new(),
                    feet: Vec::new(),
                    front: Vec::new(),
                    front_feet: Vec::new(),
                };
            }
            kinematics(model, &mut ws, &x.as_slice()[..nv]);
            let sides = sides.get_or_insert_with(|| tree.sides(&ws));
            tree.stick(&ws, sides)
        })
        .collect();
    let ys = out
        .iter()
        .flat_map(|s| s.front.iter().flat_map(|l| l.1.iter().map(|p| p.0)))
        .chain(out.iter().flat_map(|s| s.front_feet.iter().map(|f| f.1.0)));
    let (lo, hi) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |a, y| {
        (a.0.min(y), a.1.max(y))
    });
    let spread = hi - lo;
    if spread.is_nan() || spread <= 1e-9 {
        for s in &mut out {
            s.front.clear();
            s.front_feet.clear();
        }
    }
    out
}

/// The convex outline of `pts` (closed: the first point repeated; collinear
/// points: the segment between the extremes; one point: that point).
fn hull(mut pts: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    pts.dedup_by(|a, b| (a.0 - b.0).abs() < 1e-12 && (a.1 - b.1).abs() < 1e-12);
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: (f64, f64), a: (f64, f64), b: (f64, f64)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut h: Vec<(f64, f64)> = Vec::with_capacity(2 * pts.len());
    for pass in [false, true] {
        let start = h.len();
        let order: Box<dyn Iterator<Item = &(f64, f64)>> = if pass {
            Box::new(pts.iter().rev())
        } else {
            Box::new(pts.iter())
        };
        for &p in order {
            while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], p) <= 0.0 {
                h.pop();
            }
            h.push(p);
        }
        h.pop();
    }
    if h.len() < 3 {
        // collinear: the segment between the extremes
        return vec![pts[0], pts[pts.len() - 1]];
    }
    h.push(h[0]);
    h
}

fn norm2(p: &[f64; 3]) -> f64 {
    p.iter().map(|x| x * x).sum()
}

fn apply(r: &[[f64; 3]; 3], v: [f64; 3]) -> [f64; 3] {
    [
        r[0][0] * v[0] + r[0][1] * v[1] + r[0][2] * v[2],
        r[1][0] * v[0] + r[1][1] * v[1] + r[1][2] * v[2],
        r[2][0] * v[0] + r[2][1] * v[1] + r[2][2] * v[2],
    ]
}

/// `Rz(yaw) Ry(pitch) Rx(roll)`.
fn rotation(yaw: f64, pitch: f64, roll: f64) -> [[f64; 3]; 3] {
    let (cz, sz) = (yaw.cos(), yaw.sin());
    let (cy, sy) = (pitch.cos(), pitch.sin());
    let (cx, sx) = (roll.cos(), roll.sin());
    let rz = [[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]];
    let ry = [[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]];
    let rx = [[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]];
    mul(&mul(&rz, &ry), &rx)
}

fn mul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}
