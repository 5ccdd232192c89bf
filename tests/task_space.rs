//! Task-space kinematics (`TaskSpace`): frame positions and velocities and
//! the centre of mass with their q-Jacobians and the contracted Hessian,
//! for the generic backend and the generated robots, against finite
//! differences, analytic identities (contact rows, `ṗ = J v`, the gravity
//! vector `g(q) = M g₀ ∂c_z/∂q`) and each other; sidecar `[[frames]]`; no
//! allocation. Pinocchio's values are checked in `task_fixtures.rs`.
//!
//! Tolerances: generated vs generic run the same folded operations, so
//! 1e-12 relative. Central differences with step 1e-6 of functions whose
//! scale is O(1) err by O(h²) + O(1e-16/h) ≈ 1e-10, so 1e-6 relative
//! (max-norm) is loose yet a wrong entry (off by O(1)) fails it.

mod common;

use common::alloc::allocations_in;
use common::{Rng, fd_jacobian, rel_err};
use nalgebra::DMatrix;
use rbdgen::robots::MODELS;
use rbdgen::with_robot;
use rbdgen_codegen::{GenericRobot, load, load_str, parse_sidecar};
use rbdgen_runtime::{GRAVITY, Robot, TaskKinematics, TaskSpace, TaskWeights};

const SAME: f64 = 1e-12;
const FD_TOL: f64 = 1e-6;
const H: f64 = 1e-6;

/// Everything `task_kinematics` returns.
#[derive(Debug)]
struct Kin {
    pos: Vec<f64>,
    vel: Vec<f64>,
    com: [f64; 3],
    pos_dq: DMatrix<f64>,
    vel_dq: DMatrix<f64>,
    com_dq: DMatrix<f64>,
}

fn kin<R: TaskSpace>(r: &mut R, q: &[f64], v: &[f64]) -> Kin {
    let (n, t) = (r.nv(), 3 * r.frames().len());
    let mut k = Kin {
        pos: vec![0.0; t],
        vel: vec![0.0; t],
        com: [0.0; 3],
        pos_dq: DMatrix::zeros(t, n),
        vel_dq: DMatrix::zeros(t, n),
        com_dq: DMatrix::zeros(3, n),
    };
    r.task_kinematics(
        q,
        v,
        TaskKinematics {
            pos: &mut k.pos,
            vel: &mut k.vel,
            com: &mut k.com,
            pos_dq: k.pos_dq.as_view_mut(),
            vel_dq: k.vel_dq.as_view_mut(),
            com_dq: k.com_dq.as_view_mut(),
        },
    );
    k
}

/// Weights of the contracted Hessian.
struct W {
    pos: Vec<f64>,
    vel: Vec<f64>,
    com: [f64; 3],
}

impl W {
    fn random(t: usize, rng: &mut Rng) -> W {
        let c = rng.vec(3, -1.0, 1.0);
        W {
            pos: rng.vec(t, -1.0, 1.0),
            vel: rng.vec(t, -1.0, 1.0),
            com: [c[0], c[1], c[2]],
        }
    }
    fn view(&self) -> TaskWeights<'_> {
        TaskWeights {
            pos: &self.pos,
            vel: &self.vel,
            com: &self.com,
        }
    }
}

fn hess<R: TaskSpace>(r: &mut R, q: &[f64], v: &[f64], w: &W) -> (DMatrix<f64>, DMatrix<f64>) {
    let n = r.nv();
    let (mut qq, mut qv) = (DMatrix::zeros(n, n), DMatrix::zeros(n, n));
    r.task_hess(q, v, w.view(), qq.as_view_mut(), qv.as_view_mut());
    (qq, qv)
}

/// `(∂s/∂q, ∂s/∂v)` of `s = wpᵀ p + wvᵀ ṗ + wcᵀ c` from the first derivatives.
fn grad(k: &Kin, w: &W) -> (Vec<f64>, Vec<f64>) {
    let wp = DMatrix::from_column_slice(w.pos.len(), 1, &w.pos);
    let wv = DMatrix::from_column_slice(w.vel.len(), 1, &w.vel);
    let wc = DMatrix::from_column_slice(3, 1, &w.com);
    let gq = k.pos_dq.tr_mul(&wp) + k.vel_dq.tr_mul(&wv) + k.com_dq.tr_mul(&wc);
    let gv = k.pos_dq.tr_mul(&wv);
    (gq.as_slice().to_vec(), gv.as_slice().to_vec())
}

fn check(what: &str, model: &str, got: &[f64], want: &[f64], tol: f64) {
    let e = rel_err(got, want);
    assert!(
        e <= tol,
        "{model}: {what}: relative error {e:.3e} > {tol:.0e}"
    );
}

fn generic(name: &str) -> GenericRobot {
    let model = load(common::repo(format!("models/{name}.urdf"))).expect("shipped model loads");
    let mut r = GenericRobot::new(model);
    r.prepare_derivatives();
    r
}

/// Every first derivative and both Hessian blocks of `r` against central
/// differences, at a few random states.
fn check_against_fd<R: TaskSpace>(r: &mut R, name: &str, rng: &mut Rng) {
    let n = r.nv();
    let t = 3 * r.frames().len();
    for _ in 0..3 {
        let q = rng.vec(n, -1.2, 1.2);
        let v = rng.vec(n, -2.0, 2.0);
        let k = kin(r, &q, &v);
        let fd_pos = fd_jacobian(&q, H, |x| kin(r, x, &v).pos);
        let fd_vel = fd_jacobian(&q, H, |x| kin(r, x, &v).vel);
        let fd_vel_v = fd_jacobian(&v, H, |x| kin(r, &q, x).vel);
        let fd_com = fd_jacobian(&q, H, |x| kin(r, x, &v).com.to_vec());
        check(
            "pos_dq",
            name,
            k.pos_dq.as_slice(),
            fd_pos.as_slice(),
            FD_TOL,
        );
        check(
            "vel_dq",
            name,
            k.vel_dq.as_slice(),
            fd_vel.as_slice(),
            FD_TOL,
        );
        check(
            "J = dvel/dv",
            name,
            k.pos_dq.as_slice(),
            fd_vel_v.as_slice(),
            FD_TOL,
        );
        check(
            "com_dq",
            name,
            k.com_dq.as_slice(),
            fd_com.as_slice(),
            FD_TOL,
        );
        let jv = &k.pos_dq * DMatrix::from_column_slice(n, 1, &v);
        check("vel = J v", name, &k.vel, jv.as_slice(), SAME * 10.0);
        let w = W::random(t, rng);
        let (qq, qv) = hess(r, &q, &v, &w);
        let fd_qq = fd_jacobian(&q, H, |x| grad(&kin(r, x, &v), &w).0);
        let fd_vq = fd_jacobian(&q, H, |x| grad(&kin(r, x, &v), &w).1);
        check("qq", name, qq.as_slice(), fd_qq.as_slice(), FD_TOL);
        check(
            "qq symmetric",
            name,
            qq.as_slice(),
            qq.transpose().as_slice(),
            SAME,
        );
        // fd_vq[(j, i)] = d(∂s/∂v_j)/dq_i = qv[(i, j)]
        check(
            "qv",
            name,
            qv.as_slice(),
            fd_vq.transpose().as_slice(),
            FD_TOL,
        );
    }
}

#[test]
fn generic_derivatives_match_finite_differences() {
    let mut rng = Rng(11);
    for m in MODELS {
        let mut r = generic(m.name);
        check_against_fd(&mut r, m.name, &mut rng);
    }
}

#[test]
fn frames_are_the_contacts_with_their_rows_and_the_gravity_vector_is_the_com_jacobian() {
    let mut rng = Rng(12);
    for m in MODELS {
        let mut r = generic(m.name);
        let n = r.nv();
        let contacts = r.contacts().to_vec();
        assert!(r.frames().len() >= contacts.len(), "{}", m.name);
        for (f, c) in r.frames().iter().zip(&contacts) {
            assert_eq!((&f.name, &f.link, f.point), (&c.name, &c.link, c.point));
        }
        let q = rng.vec(n, -1.2, 1.2);
        let v = rng.vec(n, -2.0, 2.0);
        let k = kin(&mut r, &q, &v);
        let rows = r.contact_rows();
        let mut p = vec![0.0; rows];
        r.contact_positions(&q, &mut p);
        let mut jc = DMatrix::zeros(rows, n);
        r.contact_jacobian(&q, jc.as_view_mut());
        let mut row = 0;
        for (f, c) in contacts.iter().enumerate() {
            for ax in c.axes.indices() {
                assert_eq!(k.pos[3 * f + ax], p[row], "{}: contact position", m.name);
                let want: Vec<f64> = jc.row(row).iter().copied().collect();
                let got: Vec<f64> = k.pos_dq.row(3 * f + ax).iter().copied().collect();
                check("contact Jacobian row", m.name, &got, &want, SAME);
                row += 1;
            }
        }
        // the gravity vector is the gradient of M g₀ c_z
        let mut g = vec![0.0; n];
        r.bias(&q, &vec![0.0; n], &mut g);
        let want: Vec<f64> = k
            .com_dq
            .row(2)
            .iter()
            .map(|x| x * r.total_mass() * GRAVITY)
            .collect();
        check("g(q) = M g0 dc_z/dq", m.name, &g, &want, 1e-12);
    }
}

#[test]
fn generated_matches_generic() {
    let mut rng = Rng(13);
    for m in MODELS {
        let mut g = generic(m.name);
        let n = g.nv();
        let t = 3 * g.frames().len();
        let q = rng.vec(n, -1.2, 1.2);
        let v = rng.vec(n, -2.0, 2.0);
        let w = W::random(t, &mut rng);
        let want = kin(&mut g, &q, &v);
        let want_h = hess(&mut g, &q, &v, &w);
        let (frames, mass, plim, vlim) = (
            g.frames().to_vec(),
            g.total_mass(),
            g.position_limits().to_vec(),
            g.velocity_limits().to_vec(),
        );
        with_robot!(m.name, |robot| {
            assert_eq!(robot.frames(), &frames[..], "{}: frames", m.name);
            assert_eq!(robot.total_mass(), mass, "{}: mass", m.name);
            assert_eq!(robot.position_limits(), &plim[..], "{}", m.name);
            assert_eq!(robot.velocity_limits(), &vlim[..], "{}", m.name);
            let got = kin(&mut robot, &q, &v);
            check("pos", m.name, &got.pos, &want.pos, SAME);
            check("vel", m.name, &got.vel, &want.vel, SAME);
            check("com", m.name, &got.com, &want.com, SAME);
            check(
                "pos_dq",
                m.name,
                got.pos_dq.as_slice(),
                want.pos_dq.as_slice(),
                SAME,
            );
            check(
                "vel_dq",
                m.name,
                got.vel_dq.as_slice(),
                want.vel_dq.as_slice(),
                SAME,
            );
            check(
                "com_dq",
                m.name,
                got.com_dq.as_slice(),
                want.com_dq.as_slice(),
                SAME,
            );
            let (qq, qv) = hess(&mut robot, &q, &v, &w);
            check("qq", m.name, qq.as_slice(), want_h.0.as_slice(), SAME);
            check("qv", m.name, qv.as_slice(), want_h.1.as_slice(), SAME);
        })
        .expect("a generated robot per model");
    }
}

#[test]
fn generated_derivatives_match_finite_differences() {
    let mut rng = Rng(14);
    for m in MODELS {
        with_robot!(m.name, |robot| check_against_fd(
            &mut robot, m.name, &mut rng
        ))
        .unwrap();
    }
}

/// One evaluation of both task functions into the given outputs.
type Eval<'a> = dyn FnMut(TaskKinematics<'_>, &mut DMatrix<f64>, &mut DMatrix<f64>) + 'a;

#[test]
fn task_space_does_not_allocate() {
    let mut rng = Rng(15);
    for m in MODELS {
        let mut g = generic(m.name);
        let (n, t) = (g.nv(), 3 * g.frames().len());
        let q = rng.vec(n, -1.2, 1.2);
        let v = rng.vec(n, -2.0, 2.0);
        let w = W::random(t, &mut rng);
        let mut k = kin(&mut g, &q, &v);
        let (mut qq, mut qv) = hess(&mut g, &q, &v, &w);
        let mut run = |r: &mut Eval<'_>| {
            allocations_in(|| {
                r(
                    TaskKinematics {
                        pos: &mut k.pos,
                        vel: &mut k.vel,
                        com: &mut k.com,
                        pos_dq: k.pos_dq.as_view_mut(),
                        vel_dq: k.vel_dq.as_view_mut(),
                        com_dq: k.com_dq.as_view_mut(),
                    },
                    &mut qq,
                    &mut qv,
                )
            })
        };
        let generic_allocs = run(&mut |out, qq, qv| {
            g.task_kinematics(&q, &v, out);
            g.task_hess(&q, &v, w.view(), qq.as_view_mut(), qv.as_view_mut());
        });
        assert_eq!(generic_allocs, 0, "{}: generic", m.name);
        let allocs = with_robot!(m.name, |robot| run(&mut |out, qq, qv| {
            robot.task_kinematics(&q, &v, out);
            robot.task_hess(&q, &v, w.view(), qq.as_view_mut(), qv.as_view_mut());
        }))
        .unwrap();
        assert_eq!(allocs, 0, "{}: generated", m.name);
    }
}

/// A pendubot sidecar with extra `[[frames]]`: they follow the contact, on
/// a merged link too, and their derivatives check like the contacts'.
#[test]
fn sidecar_frames_follow_the_contacts() {
    let file = std::path::Path::new("p3.urdf");
    let mut text = rbdgen_codegen::pendubot::pendubot_sidecar(3);
    text.push_str(
        "\n[[frames]]\nname = \"elbow\"\nlink = \"link_2\"\npoint = [0.1, 0.0, 0.3]\n\n[[frames]]\nlink = \"link_1\"\n",
    );
    let sc = parse_sidecar(&text, file).expect("valid sidecar");
    let model = load_str(&rbdgen_codegen::pendubot::pendubot_urdf(3), file, &sc, None).unwrap();
    let mut r = GenericRobot::new(model);
    let names: Vec<&str> = r.frames().iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, ["tip", "elbow", "link_1"]);
    assert_eq!(r.frame_index("elbow"), Some(1));
    assert_eq!(r.frames()[2].point, [0.0; 3]);
    check_against_fd(&mut r, "pendubot_3 + frames", &mut Rng(16));
}

/// The URDF's limits: ur5's `<limit lower upper velocity>`, and none on a
/// floating root (the Mini Cheetah's root chain).
#[test]
// the URDF's own decimal literals, not approximations of π
#[allow(clippy::approx_constant)]
fn limits_come_from_the_urdf() {
    let ur5 = generic("ur5");
    assert_eq!(ur5.velocity_limits(), &[3.15, 3.15, 3.15, 3.2, 3.2, 3.2]);
    let pl = ur5.position_limits();
    assert_eq!(pl[0], (-6.28318530718, 6.28318530718));
    assert_eq!(pl[2], (-3.14159265359, 3.14159265359));
    let cheetah = generic("mini_cheetah");
    for i in 0..6 {
        assert_eq!(
            cheetah.position_limits()[i],
            (f64::NEG_INFINITY, f64::INFINITY)
        );
        assert_eq!(cheetah.velocity_limits()[i], f64::INFINITY);
    }
}
