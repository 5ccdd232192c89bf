//! Stick-figure points for the DDP figures (drawing only, not problem
//! knowledge): the planar quadruped's and the Mini Cheetah's side views,
//! `(x, z)` per state, as `figures::stick_snapshots` and
//! `figures::stick_animation` take them.

use nalgebra::DVector;
use rbdgen_ddp::problems::mini_cheetah::NV;
use rbdgen_runtime::Robot;

/// Stick-figure points (x, z) per state of the planar quadruped: back foot,
/// back knee, back hip, front hip, front knee, front foot.
pub fn planar_frames(xs: &[DVector<f64>]) -> Vec<Vec<(f64, f64)>> {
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
        out.push(vec![
            foot(-0.19, x[5], x[6]),
            knee(-0.19, x[5]),
            hip(-0.19),
            hip(0.19),
            knee(0.19, x[3]),
            foot(0.19, x[3], x[4]),
        ]);
    }
    out
}

/// Side-view stick points `(x, z)` per state: hind foot, hind knee, hind
/// hip, front hip, front knee, front foot (the right legs; the left ones
/// mirror them in a bound). Hips and knees from the body pose and the
/// model's leg offsets (drawing only); feet from the robot's kinematics.
pub fn side_view<R: Robot>(robot: &mut R, xs: &[DVector<f64>]) -> Vec<Vec<(f64, f64)>> {
    let mut p = vec![0.0; robot.contact_rows()];
    let foot = |robot: &R, name: &str| {
        robot
            .contacts()
            .iter()
            .position(|c| c.name == name)
            .unwrap_or(0)
    };
    let (fr, hr) = (foot(robot, "toe_fr"), foot(robot, "toe_hr"));
    let mut out = Vec::new();
    for x in xs {
        let q = &x.as_slice()[..NV];
        robot.contact_positions(q, &mut p);
        let r = rotation(q[3], q[4], q[5]);
        let apply = |r: &[[f64; 3]; 3], v: [f64; 3]| {
            [
                r[0][0] * v[0] + r[0][1] * v[1] + r[0][2] * v[2],
                r[1][0] * v[0] + r[1][1] * v[1] + r[1][2] * v[2],
                r[2][0] * v[0] + r[2][1] * v[1] + r[2][2] * v[2],
            ]
        };
        let hip = |dx: f64| {
            let o = apply(&r, [dx, -0.049, 0.0]);
            [q[0] + o[0], q[1] + o[1], q[2] + o[2]]
        };
        let knee = |dx: f64, leg: usize| {
            let (qa, qh) = (q[6 + 3 * leg], q[6 + 3 * leg + 1]);
            // ab/ad about x, then the hip about -y
            let ra = mul(&r, &rotation(0.0, 0.0, qa));
            let rh = mul(&ra, &rotation(0.0, -qh, 0.0));
            let a = apply(&ra, [0.0, -0.062, 0.0]);
            let b = apply(&rh, [0.0, 0.0, -0.209]);
            let h = hip(dx);
            [h[0] + a[0] + b[0], h[1] + a[1] + b[1], h[2] + a[2] + b[2]]
        };
        let (kh, kf) = (knee(-0.19, 2), knee(0.19, 0));
        let (hh, hf) = (hip(-0.19), hip(0.19));
        out.push(vec![
            (p[3 * hr], p[3 * hr + 2]),
            (kh[0], kh[2]),
            (hh[0], hh[2]),
            (hf[0], hf[2]),
            (kf[0], kf[2]),
            (p[3 * fr], p[3 * fr + 2]),
        ]);
    }
    out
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
