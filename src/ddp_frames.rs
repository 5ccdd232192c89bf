//! Stick figures for the DDP motion figure (drawing only, not problem
//! knowledge): the planar quadruped's and the Mini Cheetah's side views,
//! `(x, z)` per state, as `figures::motion` takes them.

use nalgebra::DVector;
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
#[derive(Clone, Debug)]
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
