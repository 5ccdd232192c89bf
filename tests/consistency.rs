//! Finite-difference and cross-algorithm consistency checks of the generic
//! backend (`GenericRobot`): RNEA, CRBA, contact Jacobian and drift, mRNEAc,
//! forward contact dynamics and the impact map must agree with each other and
//! with finite differences of simpler quantities (contact-point positions,
//! potential and kinetic energy), on every model here.
//!
//! Tolerances (relative max-norm errors, `common::rel_err`, or residuals
//! relative to the largest term they cancel):
//! * `EXACT` (1e-12): identities that hold in exact arithmetic and involve a
//!   handful of O(n) sums of O(1..100) terms: rounding is ~1e-15 relative.
//! * `FD` (1e-7): central differences with step `H` = 1e-6 have truncation
//!   error h²/6 |f'''| ~ 1e-13 and rounding ε|f|/h ~ 2e-10 |f| (|f| ~ 10..100
//!   here against |f'| ~ 1..10), so ~1e-8 relative; 1e-7 leaves a 10x margin
//!   while a wrong sign, frame or missing term gives O(1) errors.
//!   mRNEAc is linear in `a` and `lambda`, so there central differences have
//!   no truncation error at any step: they use `H_LINEAR` = 1e-3, cutting the
//!   rounding error ε|f|/h (|f| ~ 1e2..1e3 with lambda ~ 20) to ~1e-11.
//! * `KKT` (1e-10): residuals of solved linear systems, bounded by
//!   cond(KKT) ε; the states here have cond ~1e3..1e5.

mod common;

use common::alloc::allocations_in;
use common::{Rng, rel_err};
use nalgebra::{DMatrix, DVector};
use rbdgen_codegen::algo::{self, Workspace, kinematics};
use rbdgen_codegen::pendubot::{pendubot_sidecar, pendubot_urdf};
use rbdgen_codegen::{
    GenericRobot, LoadOptions, Model, SidecarSource, load, load_str, load_with, parse_sidecar,
};
use rbdgen_runtime::{Axes, Contact, ContactDynamics, DynamicsError, GRAVITY, Robot, RootKind};
use std::path::Path;

const EXACT: f64 = 1e-12;
const FD: f64 = 1e-7;
const KKT: f64 = 1e-10;
/// Finite-difference step.
const H: f64 = 1e-6;
/// Finite-difference step for functions linear in the variable.
const H_LINEAR: f64 = 1e-3;
/// Random states per model.
const STATES: usize = 3;

// ---------------------------------------------------------------------------
// models and states

fn contact(name: &str, link: &str, point: [f64; 3], axes: &str) -> Contact {
    Contact {
        name: name.into(),
        link: link.into(),
        point,
        axes: Axes::parse(axes).unwrap(),
    }
}

fn fixture(file: &str, root: RootKind) -> Model {
    let opts = LoadOptions {
        sidecar: SidecarSource::None,
        root: Some(root),
        ..Default::default()
    };
    load_with(common::repo(format!("tests/fixtures/urdf/{file}")), &opts)
        .unwrap_or_else(|e| panic!("{file}: {e}"))
}

fn pendubot_model(n: usize) -> Model {
    let side =
        parse_sidecar(&pendubot_sidecar(n), Path::new("pendubot.toml")).expect("pendubot sidecar");
    load_str(&pendubot_urdf(n), Path::new("pendubot.urdf"), &side, None).expect("pendubot urdf")
}

struct Case {
    name: &'static str,
    robot: GenericRobot,
    pendubot: bool,
}

impl Case {
    fn model(&self) -> &Model {
        self.robot.model()
    }
}

/// Every model checked, with its contact set (some with no contacts).
fn cases() -> Vec<Case> {
    let mut out = Vec::new();
    let mut add = |name, model: Model, contacts: Option<Vec<Contact>>, pendubot| {
        let robot = match contacts {
            None => GenericRobot::new(model),
            Some(c) => GenericRobot::with_contacts(model, c).unwrap(),
        };
        out.push(Case {
            name,
            robot,
            pendubot,
        });
    };
    add(
        "planar_quadruped",
        load(common::repo("models/planar_quadruped.urdf")).unwrap(),
        None,
        false,
    );
    add(
        "mini_cheetah",
        load(common::repo("models/mini_cheetah.urdf")).unwrap(),
        None,
        false,
    );
    add("pendubot_5", pendubot_model(5), None, true);
    add(
        "a1_planar",
        fixture("a1.urdf", RootKind::Planar),
        Some(vec![
            contact("fl", "FL_foot", [0.0; 3], "xz"),
            contact("rr", "RR_foot", [0.01, 0.0, -0.01], "xz"),
        ]),
        false,
    );
    add(
        "anymal_mixed_axes",
        fixture("anymal.urdf", RootKind::Floating),
        Some(vec![
            contact("lf", "LF_FOOT", [0.0; 3], "xyz"),
            contact("rh", "RH_FOOT", [0.01, 0.0, 0.0], "xy"),
            contact("rf_shank", "RF_SHANK", [0.1, 0.0, -0.2], "yz"),
        ]),
        false,
    );
    add(
        "g1",
        fixture("g1.urdf", RootKind::Floating),
        Some(vec![
            contact(
                "left_sole",
                "left_ankle_roll_link",
                [0.04, 0.02, -0.03],
                "xyz",
            ),
            contact(
                "right_sole",
                "right_ankle_roll_link",
                [0.04, -0.02, -0.03],
                "xyz",
            ),
            contact("left_hand", "left_rubber_hand", [0.0, 0.0, -0.05], "z"),
        ]),
        false,
    );
    add(
        "ur5_tool",
        fixture("ur5.urdf", RootKind::Fixed),
        Some(vec![contact("tool", "tool0", [0.02, -0.01, 0.05], "xyz")]),
        false,
    );
    add(
        "double_pendulum",
        fixture("double_pendulum.urdf", RootKind::Fixed),
        Some(vec![]),
        false,
    );
    out
}

struct State {
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
}

/// A random state: every coordinate in [-1, 1] (so a floating root's root_ry
/// stays away from ±π/2); the pendubot's relative angles have magnitude in
/// [0.3, 1.2], far from a straight chain.
fn state(case: &Case, rng: &mut Rng) -> State {
    let n = case.robot.nv();
    let mut q = rng.vec(n, -1.0, 1.0);
    if case.pendubot {
        for qi in q.iter_mut().skip(1) {
            let mag = rng.range(0.3, 1.2);
            *qi = if rng.uniform() < 0.5 { -mag } else { mag };
        }
    }
    State {
        q,
        v: rng.vec(n, -1.0, 1.0),
        a: rng.vec(n, -1.0, 1.0),
    }
}

// ---------------------------------------------------------------------------
// helpers

/// Records and checks one error against its tolerance.
#[track_caller]
fn check(what: &str, case: &str, err: f64, tol: f64) {
    if std::env::var("CONSISTENCY_VERBOSE").is_ok() {
        eprintln!("{what:32} {case:20} {err:9.2e} (tol {tol:.0e})");
    }
    assert!(err <= tol, "{case}: {what}: error {err:e} exceeds {tol:e}");
}

fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |m, e| m.max(e.abs()))
}

/// `max|Σ terms| / max_k max|term_k|`: a residual relative to what cancels in it.
fn residual(terms: &[&[f64]]) -> f64 {
    let n = terms[0].len();
    let sum: Vec<f64> = (0..n).map(|i| terms.iter().map(|t| t[i]).sum()).collect();
    let scale = terms.iter().map(|t| max_abs(t)).fold(0.0f64, f64::max);
    let r = max_abs(&sum);
    if scale > 0.0 { r / scale } else { r }
}

fn mass_matrix(r: &mut GenericRobot, q: &[f64]) -> DMatrix<f64> {
    let n = r.nv();
    let mut h = DMatrix::zeros(n, n);
    r.mass_matrix(q, h.as_view_mut());
    h
}

fn jacobian(r: &mut GenericRobot, q: &[f64]) -> DMatrix<f64> {
    let mut j = DMatrix::zeros(r.contact_rows(), r.nv());
    r.contact_jacobian(q, j.as_view_mut());
    j
}

fn rnea(r: &mut GenericRobot, q: &[f64], v: &[f64], a: &[f64]) -> Vec<f64> {
    let mut t = vec![0.0; r.nv()];
    r.rnea(q, v, a, &mut t);
    t
}

fn bias(r: &mut GenericRobot, q: &[f64], v: &[f64]) -> Vec<f64> {
    let mut c = vec![0.0; r.nv()];
    r.bias(q, v, &mut c);
    c
}

fn drift(r: &mut GenericRobot, q: &[f64], v: &[f64]) -> Vec<f64> {
    let mut d = vec![0.0; r.contact_rows()];
    r.contact_drift(q, v, &mut d);
    d
}

fn mv(m: &DMatrix<f64>, x: &[f64]) -> Vec<f64> {
    (m * DVector::from_column_slice(x)).as_slice().to_vec()
}

fn mtv(m: &DMatrix<f64>, x: &[f64]) -> Vec<f64> {
    (m.transpose() * DVector::from_column_slice(x))
        .as_slice()
        .to_vec()
}

fn axpy(a: f64, x: &[f64], y: &[f64]) -> Vec<f64> {
    x.iter().zip(y).map(|(xi, yi)| a * xi + yi).collect()
}

fn sub(x: &[f64], y: &[f64]) -> Vec<f64> {
    axpy(-1.0, y, x)
}

fn neg(x: &[f64]) -> Vec<f64> {
    x.iter().map(|e| -e).collect()
}

fn dotv(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).map(|(a, b)| a * b).sum()
}

/// Central difference of the vector function `f` along `dir` at `x`.
fn fd_dir(x: &[f64], dir: &[f64], f: impl FnMut(&[f64]) -> Vec<f64>) -> Vec<f64> {
    fd_dir_step(x, dir, H, f)
}

/// Central difference with step `h`.
fn fd_dir_step(x: &[f64], dir: &[f64], h: f64, mut f: impl FnMut(&[f64]) -> Vec<f64>) -> Vec<f64> {
    let fp = f(&axpy(h, dir, x));
    let fm = f(&axpy(-h, dir, x));
    fp.iter()
        .zip(&fm)
        .map(|(p, m)| (p - m) / (2.0 * h))
        .collect()
}

/// Central difference of the scalar function `f` in each coordinate of `x`.
fn fd_grad(x: &[f64], h: f64, mut f: impl FnMut(&[f64]) -> f64) -> Vec<f64> {
    (0..x.len())
        .map(|i| {
            let mut e = vec![0.0; x.len()];
            e[i] = 1.0;
            fd_dir_step(x, &e, h, |y| vec![f(y)])[0]
        })
        .collect()
}

/// World positions of the contact points, stacked in contact-then-axis order,
/// from forward kinematics alone.
fn contact_positions(
    model: &Model,
    contacts: &[Contact],
    ws: &mut Workspace<f64>,
    q: &[f64],
) -> Vec<f64> {
    kinematics(model, ws, q);
    let mut out = Vec::new();
    for c in contacts {
        let site = model.contact_site(c).expect("contact resolves");
        let p = match site.body {
            Some(b) => ws.x_world[b].act_point(site.point),
            None => site.point,
        };
        out.extend(c.axes.indices().map(|ax| p[ax]));
    }
    out
}

/// Potential energy `Σ m_i g z_i` of the body centres of mass.
fn potential_energy(model: &Model, ws: &mut Workspace<f64>, q: &[f64]) -> f64 {
    kinematics(model, ws, q);
    model
        .bodies
        .iter()
        .enumerate()
        .map(|(i, b)| {
            let x = &ws.x_world[i];
            // m z_com = (R h + m p)_z, with h = m c the first moment
            let rh: f64 = (0..3).map(|k| x.r[2][k] * b.inertia.h[k]).sum();
            GRAVITY * (rh + b.inertia.m * x.p[2])
        })
        .sum()
}

/// Kinetic energy `Σ ½ v_iᵀ I_i v_i` from the body velocities of an RNEA pass.
fn kinetic_energy_bodies(model: &Model, ws: &mut Workspace<f64>, q: &[f64], v: &[f64]) -> f64 {
    let mut tau = vec![0.0; model.nv()];
    algo::rnea(model, ws, q, v, None, &mut tau);
    model
        .bodies
        .iter()
        .enumerate()
        .map(|(i, b)| 0.5 * ws.v[i].dot_force(b.inertia.apply(ws.v[i])))
        .sum()
}

fn quad(h: &DMatrix<f64>, x: &[f64]) -> f64 {
    dotv(x, &mv(h, x))
}

// ---------------------------------------------------------------------------
// 1. RNEA is affine in a with slope H; bias is RNEA at a = 0

#[test]
fn rnea_is_affine_in_a_with_slope_h() {
    let mut rng = Rng(1);
    for mut case in cases() {
        for _ in 0..STATES {
            let s = state(&case, &mut rng);
            let n = case.robot.nv();
            let r = &mut case.robot;
            let tau_a = rnea(r, &s.q, &s.v, &s.a);
            let tau_0 = rnea(r, &s.q, &s.v, &vec![0.0; n]);
            let ha = mv(&mass_matrix(r, &s.q), &s.a);
            // rnea(a) - rnea(0) cancels C (gravity can dominate H a): the
            // residual is relative to the largest of the three terms
            check(
                "rnea(a) - rnea(0) == H a",
                case.name,
                residual(&[&tau_a, &neg(&tau_0), &neg(&ha)]),
                EXACT,
            );
            // same code path with a = 0 skipped instead of multiplied by zero
            let c = bias(r, &s.q, &s.v);
            check("bias == rnea(a = 0)", case.name, rel_err(&c, &tau_0), 1e-15);
        }
    }
}

// ---------------------------------------------------------------------------
// 2-4. mRNEAc's partials in a, lambda, mu, pi

struct Multipliers {
    lambda: Vec<f64>,
    mu: Vec<f64>,
    pi: Vec<f64>,
}

fn multipliers(r: &GenericRobot, rng: &mut Rng) -> Multipliers {
    let (n, m) = (r.nv(), r.contact_rows());
    Multipliers {
        lambda: rng.vec(m, -20.0, 20.0),
        mu: rng.vec(n, -1.0, 1.0),
        pi: rng.vec(m, -1.0, 1.0),
    }
}

#[test]
fn mrneac_gradient_in_a_is_h_mu_plus_jct_pi() {
    let mut rng = Rng(2);
    for mut case in cases() {
        for _ in 0..STATES {
            let s = state(&case, &mut rng);
            let k = multipliers(&case.robot, &mut rng);
            let r = &mut case.robot;
            let want = axpy(
                1.0,
                &mv(&mass_matrix(r, &s.q), &k.mu),
                &mtv(&jacobian(r, &s.q), &k.pi),
            );
            // mRNEAc is linear in a: the central difference has no truncation error
            let got = fd_grad(&s.a, H_LINEAR, |a| {
                r.mrneac(&s.q, &s.v, a, &k.lambda, &k.mu, &k.pi)
            });
            check("d mrneac / d a", case.name, rel_err(&got, &want), FD);
        }
    }
}

#[test]
fn mrneac_gradient_in_lambda_is_minus_jc_mu() {
    let mut rng = Rng(3);
    for mut case in cases().into_iter().filter(|c| c.robot.contact_rows() > 0) {
        for _ in 0..STATES {
            let s = state(&case, &mut rng);
            let k = multipliers(&case.robot, &mut rng);
            let r = &mut case.robot;
            let want = neg(&mv(&jacobian(r, &s.q), &k.mu));
            // linear in lambda as well
            let got = fd_grad(&k.lambda, H_LINEAR, |l| {
                r.mrneac(&s.q, &s.v, &s.a, l, &k.mu, &k.pi)
            });
            check("d mrneac / d lambda", case.name, rel_err(&got, &want), FD);
        }
    }
}

#[test]
fn mrneac_is_linear_in_mu_and_pi() {
    let mut rng = Rng(4);
    for mut case in cases() {
        for _ in 0..STATES {
            let s = state(&case, &mut rng);
            let k = multipliers(&case.robot, &mut rng);
            let (n, m) = (case.robot.nv(), case.robot.contact_rows());
            let r = &mut case.robot;
            let jc = jacobian(r, &s.q);
            let g_mu = sub(&rnea(r, &s.q, &s.v, &s.a), &mtv(&jc, &k.lambda));
            let g_pi = axpy(1.0, &mv(&jc, &s.a), &drift(r, &s.q, &s.v));
            // unit multipliers pick out single components exactly
            let got_mu: Vec<f64> = (0..n)
                .map(|i| {
                    let mut e = vec![0.0; n];
                    e[i] = 1.0;
                    r.mrneac(&s.q, &s.v, &s.a, &k.lambda, &e, &vec![0.0; m])
                })
                .collect();
            check("d mrneac / d mu", case.name, rel_err(&got_mu, &g_mu), EXACT);
            if m > 0 {
                let got_pi: Vec<f64> = (0..m)
                    .map(|j| {
                        let mut e = vec![0.0; m];
                        e[j] = 1.0;
                        r.mrneac(&s.q, &s.v, &s.a, &k.lambda, &vec![0.0; n], &e)
                    })
                    .collect();
                // the pass carries the gravity offset (9.81) and removes it
                // again: rounding is relative to that, not to the drift
                let scale = max_abs(&g_pi).max(GRAVITY);
                let err = max_abs(&sub(&got_pi, &g_pi)) / scale;
                check("d mrneac / d pi", case.name, err, EXACT);
            }
            let full = r.mrneac(&s.q, &s.v, &s.a, &k.lambda, &k.mu, &k.pi);
            let want = dotv(&k.mu, &g_mu) + dotv(&k.pi, &g_pi);
            let scale = dotv(
                &k.mu.iter().map(|x| x.abs()).collect::<Vec<_>>(),
                &g_mu.iter().map(|x| x.abs()).collect::<Vec<_>>(),
            ) + dotv(
                &k.pi.iter().map(|x| x.abs()).collect::<Vec<_>>(),
                &g_pi.iter().map(|x| x.abs() + GRAVITY).collect::<Vec<_>>(),
            );
            check(
                "mrneac == mu.g_mu + pi.g_pi",
                case.name,
                (full - want).abs() / scale,
                EXACT,
            );
        }
    }
}

// ---------------------------------------------------------------------------
// 5-6. contact Jacobian and drift against contact-point kinematics

#[test]
fn contact_jacobian_is_derivative_of_contact_positions() {
    let mut rng = Rng(5);
    for mut case in cases().into_iter().filter(|c| c.robot.contact_rows() > 0) {
        let model = case.model().clone();
        let contacts = case.robot.contacts().to_vec();
        let mut ws = Workspace::new(&model);
        for _ in 0..STATES {
            let s = state(&case, &mut rng);
            let n = model.nv();
            let jc = jacobian(&mut case.robot, &s.q);
            // the robot's own positions == forward kinematics of the sites
            let mut p = vec![0.0; case.robot.contact_rows()];
            case.robot.contact_positions(&s.q, &mut p);
            let want = contact_positions(&model, &contacts, &mut ws, &s.q);
            check(
                "contact_positions == kinematics",
                case.name,
                rel_err(&p, &want),
                1e-13,
            );
            for j in 0..n {
                let mut e = vec![0.0; n];
                e[j] = 1.0;
                let col = fd_dir(&s.q, &e, |q| {
                    contact_positions(&model, &contacts, &mut ws, q)
                });
                let want: Vec<f64> = jc.column(j).iter().copied().collect();
                // per column, against the largest Jacobian entry (columns of
                // joints that do not move a contact are exactly zero)
                let err = max_abs(&sub(&col, &want)) / max_abs(jc.as_slice());
                check("Jc column == d p / d q_j", case.name, err, FD);
            }
            let pdot = fd_dir(&s.q, &s.v, |q| {
                contact_positions(&model, &contacts, &mut ws, q)
            });
            check(
                "Jc v == d p / dt",
                case.name,
                rel_err(&mv(&jc, &s.v), &pdot),
                FD,
            );
        }
    }
}

#[test]
fn drift_is_jcdot_v() {
    let mut rng = Rng(6);
    for mut case in cases().into_iter().filter(|c| c.robot.contact_rows() > 0) {
        for _ in 0..STATES {
            let s = state(&case, &mut rng);
            let r = &mut case.robot;
            let d = drift(r, &s.q, &s.v);
            let want = fd_dir(&s.q, &s.v, |q| mv(&jacobian(r, q), &s.v));
            check(
                "drift == d/de [Jc(q + e v)] v",
                case.name,
                rel_err(&d, &want),
                FD,
            );
        }
    }
}

// ---------------------------------------------------------------------------
// 7. mass matrix: symmetric positive definite, kinetic and potential energy

#[test]
fn mass_matrix_is_spd_and_matches_energies() {
    let mut rng = Rng(7);
    for mut case in cases() {
        let model = case.model().clone();
        let mut ws = Workspace::new(&model);
        for _ in 0..STATES {
            let s = state(&case, &mut rng);
            let n = model.nv();
            let h = mass_matrix(&mut case.robot, &s.q);
            let asym = max_abs((&h - h.transpose()).as_slice()) / max_abs(h.as_slice());
            check("H symmetric", case.name, asym, 0.0);
            let eig = h.clone().symmetric_eigen().eigenvalues;
            let (lo, hi) = (eig.min(), eig.max());
            assert!(
                lo > 1e-12 * hi,
                "{}: H not positive definite: eigenvalues in [{lo:e}, {hi:e}]",
                case.name
            );
            assert!(
                h.clone().cholesky().is_some(),
                "{}: H has no Cholesky factor",
                case.name
            );
            // ½ vᵀ H v from CRBA vs Σ ½ v_iᵀ I_i v_i from RNEA's body velocities
            let ke_h = 0.5 * quad(&h, &s.v);
            let ke_b = kinetic_energy_bodies(&model, &mut ws, &s.q, &s.v);
            check(
                "1/2 v'Hv == sum 1/2 v_i'I_i v_i",
                case.name,
                rel_err(&[ke_h], &[ke_b]),
                EXACT,
            );
            // gravity: C(q, 0) = d PE / d q
            let g = bias(&mut case.robot, &s.q, &vec![0.0; n]);
            let dpe = fd_grad(&s.q, H, |q| potential_energy(&model, &mut ws, q));
            check("C(q, 0) == d PE / d q", case.name, rel_err(&g, &dpe), FD);
            // Coriolis and centrifugal terms from Lagrange's equations:
            // C(q, v) - C(q, 0) = Ḣ v - ½ ∂/∂q (vᵀ H v), with Ḣ v = d/dε H(q + ε v) v
            let cv = sub(&bias(&mut case.robot, &s.q, &s.v), &g);
            let r = &mut case.robot;
            let hdot_v = fd_dir(&s.q, &s.v, |q| mv(&mass_matrix(r, q), &s.v));
            let dke = fd_grad(&s.q, H, |q| 0.5 * quad(&mass_matrix(r, q), &s.v));
            check(
                "C(q,v)-C(q,0) == Hdot v - dKE/dq",
                case.name,
                rel_err(&cv, &sub(&hdot_v, &dke)),
                FD,
            );
        }
    }
}

// ---------------------------------------------------------------------------
// 8. forward dynamics satisfies the KKT system

#[test]
fn forward_dynamics_satisfies_kkt() {
    let mut rng = Rng(8);
    for mut case in cases() {
        let mut cd = ContactDynamics::for_robot(&case.robot);
        let mut free = GenericRobot::with_contacts(case.model().clone(), vec![]).unwrap();
        let mut cd_free = ContactDynamics::for_robot(&free);
        for _ in 0..STATES {
            let s = state(&case, &mut rng);
            let n = case.robot.nv();
            let tau = rng.vec(n, -10.0, 10.0);
            let r = &mut case.robot;
            cd.forward(r, &s.q, &s.v, &tau)
                .unwrap_or_else(|e| panic!("{}: {e}", case.name));
            let (qdd, lambda) = (cd.qdd.as_slice(), cd.lambda.as_slice());
            let h = mass_matrix(r, &s.q);
            let jc = jacobian(r, &s.q);
            let c = bias(r, &s.q, &s.v);
            let (hq, jtl) = (mv(&h, qdd), mtv(&jc, lambda));
            check(
                "H qdd + C - tau - Jc'lambda = 0",
                case.name,
                residual(&[&hq, &c, &neg(&tau), &neg(&jtl)]),
                KKT,
            );
            if r.contact_rows() > 0 {
                let d = drift(r, &s.q, &s.v);
                check(
                    "Jc qdd + drift = 0",
                    case.name,
                    residual(&[&mv(&jc, qdd), &d]),
                    KKT,
                );
            }
            let k = multipliers(r, &mut rng);
            // at the solution mRNEAc = muᵀ (H qdd + C - Jcᵀ lambda) + piᵀ (Jc qdd + drift) = muᵀ tau
            let val = r.mrneac(&s.q, &s.v, qdd, lambda, &k.mu, &k.pi) - dotv(&k.mu, &tau);
            let row1 = [max_abs(&hq), max_abs(&c), max_abs(&tau), max_abs(&jtl)]
                .into_iter()
                .fold(0.0, f64::max);
            let row2 = max_abs(&mv(&jc, qdd)) + GRAVITY;
            let scale = k.mu.iter().map(|x| x.abs()).sum::<f64>() * row1
                + k.pi.iter().map(|x| x.abs()).sum::<f64>() * row2;
            check(
                "mrneac(forward sol) == mu.tau",
                case.name,
                val.abs() / scale,
                KKT,
            );
            // without contacts forward dynamics inverts RNEA
            cd_free.forward(&mut free, &s.q, &s.v, &tau).unwrap();
            let back = rnea(&mut free, &s.q, &s.v, cd_free.qdd.as_slice());
            check(
                "rnea(forward(tau)) == tau",
                case.name,
                residual(&[&back, &neg(&tau)]) * max_abs(&back).max(max_abs(&tau)) / max_abs(&tau),
                KKT,
            );
        }
    }
}

// ---------------------------------------------------------------------------
// 9. impact map

#[test]
fn impact_map_is_inelastic_projection() {
    let mut rng = Rng(9);
    for mut case in cases().into_iter().filter(|c| c.robot.contact_rows() > 0) {
        let mut cd = ContactDynamics::for_robot(&case.robot);
        for _ in 0..STATES {
            let s = state(&case, &mut rng);
            let v_minus = s.v.clone();
            let r = &mut case.robot;
            cd.impact(r, &s.q, &v_minus)
                .unwrap_or_else(|e| panic!("{}: {e}", case.name));
            let (v_plus, big_l) = (
                cd.v_plus.as_slice().to_vec(),
                cd.impulse.as_slice().to_vec(),
            );
            let h = mass_matrix(r, &s.q);
            let jc = jacobian(r, &s.q);
            // Jc v⁺ = 0, relative to the pre-impact contact velocity it removed
            let jv_minus = max_abs(&mv(&jc, &v_minus));
            check(
                "Jc v+ = 0",
                case.name,
                max_abs(&mv(&jc, &v_plus)) / jv_minus,
                KKT,
            );
            let dv = sub(&v_plus, &v_minus);
            let (hdv, jtl) = (mv(&h, &dv), mtv(&jc, &big_l));
            check(
                "H (v+ - v-) = Jc' Lambda",
                case.name,
                rel_err(&hdv, &jtl),
                KKT,
            );
            // energy: KE⁻ - KE⁺ = ½ Δvᵀ H Δv ≥ 0 (inelastic: the jump's own energy is lost)
            let (ke_m, ke_p) = (0.5 * quad(&h, &v_minus), 0.5 * quad(&h, &v_plus));
            assert!(
                ke_p <= ke_m * (1.0 + 1e-12),
                "{}: impact gained energy {ke_m} -> {ke_p}",
                case.name
            );
            check(
                "KE- - KE+ == 1/2 dv'H dv",
                case.name,
                ((ke_m - ke_p) - 0.5 * quad(&h, &dv)).abs() / ke_m,
                KKT,
            );
            // idempotent: a second impact changes nothing
            cd.impact(r, &s.q, &v_plus).unwrap();
            check(
                "impact(v+) == v+",
                case.name,
                rel_err(cd.v_plus.as_slice(), &v_plus),
                KKT,
            );
            check(
                "impact(v+) impulse = 0",
                case.name,
                max_abs(cd.impulse.as_slice()) / max_abs(&big_l),
                KKT,
            );
        }
    }
}

// ---------------------------------------------------------------------------
// 10. degenerate contact sets

fn expect_rank_deficient(
    name: &str,
    robot: &mut GenericRobot,
    q: &[f64],
    contact: &str,
    axis: Option<char>,
) {
    let n = robot.nv();
    let mut cd = ContactDynamics::for_robot(robot);
    let v = vec![0.3; n];
    let results = [
        cd.forward(robot, q, &v, &vec![1.0; n]),
        cd.impact(robot, q, &v),
    ];
    for (what, res) in ["forward", "impact"].iter().zip(results) {
        match res {
            Err(DynamicsError::RankDeficientContacts {
                contact: c,
                axis: a,
            }) => {
                assert_eq!(
                    c, contact,
                    "{name} {what}: dependent row attributed to the wrong contact"
                );
                if let Some(ax) = axis {
                    assert_eq!(
                        a, ax,
                        "{name} {what}: dependent row attributed to the wrong axis"
                    );
                }
            }
            other => panic!(
                "{name} {what}: expected RankDeficientContacts, got {other:?} (qdd {:?})",
                cd.qdd.as_slice()
            ),
        }
    }
}

#[test]
fn degenerate_contact_sets_are_reported() {
    // the same toe twice
    let cheetah = load(common::repo("models/mini_cheetah.urdf")).unwrap();
    let mut contacts = cheetah.contacts.clone();
    let mut dup = contacts[0].clone();
    dup.name = "toe_fr_again".into();
    contacts.push(dup);
    let mut r = GenericRobot::with_contacts(cheetah.clone(), contacts).unwrap();
    let q = Rng(10).vec(r.nv(), -0.5, 0.5);
    expect_rank_deficient("duplicate toe", &mut r, &q, "toe_fr_again", Some('x'));

    // the pendubot pinned at a straight configuration: upright (the tip can
    // only move in x) and folded back on itself (sin π ≈ 1e-16, not 0)
    let mut p = GenericRobot::new(pendubot_model(5));
    expect_rank_deficient("straight pendubot", &mut p, &[0.0; 5], "tip", Some('z'));
    let pi = std::f64::consts::PI;
    expect_rank_deficient(
        "folded pendubot",
        &mut p,
        &[0.4, pi, pi, 0.0, -pi],
        "tip",
        None,
    );

    // a contact on a link welded to the fixed world constrains nothing
    let ur5 = fixture("ur5.urdf", RootKind::Fixed);
    let world_link = ur5
        .links
        .iter()
        .find(|l| l.body.is_none())
        .expect("ur5 has world-fixed links")
        .name
        .clone();
    let mut r = GenericRobot::with_contacts(
        ur5,
        vec![contact("welded", &world_link, [0.1, 0.0, 0.0], "xyz")],
    )
    .unwrap();
    expect_rank_deficient(
        "world-fixed contact",
        &mut r,
        &[0.1; 6],
        "welded",
        Some('x'),
    );

    // an unknown link is refused when the contact set is made
    let err = GenericRobot::with_contacts(
        cheetah,
        vec![contact("ghost", "no_such_link", [0.0; 3], "xyz")],
    )
    .unwrap_err();
    assert_eq!(err.link, "no_such_link");
    assert_eq!(err.contact, "ghost");
    assert!(err.to_string().contains("no_such_link"), "{err}");
}

// ---------------------------------------------------------------------------
// 11. no allocation after construction

#[test]
fn generic_backend_does_not_allocate() {
    let mut r = GenericRobot::new(load(common::repo("models/mini_cheetah.urdf")).unwrap());
    let (n, m) = (r.nv(), r.contact_rows());
    let mut rng = Rng(11);
    let s = state(
        &Case {
            name: "mini_cheetah",
            robot: r.clone(),
            pendubot: false,
        },
        &mut rng,
    );
    let k = multipliers(&r, &mut rng);
    let mut cd = ContactDynamics::for_robot(&r);
    let mut tau = vec![0.0; n];
    let mut c = vec![0.0; n];
    let mut d = vec![0.0; m];
    let mut h = DMatrix::zeros(n, n);
    let mut jc = DMatrix::zeros(m, n);
    let mut sink = 0.0;
    let mut report = Vec::new();
    // each operation is warmed up once, then measured alone
    macro_rules! measure {
        ($name:expr, $e:expr) => {{
            $e;
            let count = allocations_in(|| $e);
            if count > 0 {
                report.push(format!("{} allocated {count} times", $name));
            }
        }};
    }
    measure!("rnea", r.rnea(&s.q, &s.v, &s.a, &mut tau));
    measure!("bias", r.bias(&s.q, &s.v, &mut c));
    measure!("mass_matrix", r.mass_matrix(&s.q, h.as_view_mut()));
    measure!(
        "contact_jacobian",
        r.contact_jacobian(&s.q, jc.as_view_mut())
    );
    measure!("contact_drift", r.contact_drift(&s.q, &s.v, &mut d));
    measure!(
        "mrneac",
        sink += r.mrneac(&s.q, &s.v, &s.a, &k.lambda, &k.mu, &k.pi)
    );
    measure!(
        "ContactDynamics::forward",
        cd.forward(&mut r, &s.q, &s.v, &tau).unwrap()
    );
    measure!(
        "ContactDynamics::impact",
        cd.impact(&mut r, &s.q, &s.v).unwrap()
    );
    sink += cd.qdd[0] + cd.v_plus[0];
    assert!(sink.is_finite());
    // the counter itself must work: an allocation on this thread is seen
    let probe = allocations_in(|| drop(std::hint::black_box(vec![1u8; 16])));
    assert!(probe >= 1, "the counting allocator saw no allocation");
    assert!(
        report.is_empty(),
        "allocation after construction: {}",
        report.join("; ")
    );
}
