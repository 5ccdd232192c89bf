//! The world-frame analytical derivatives (`dynamics::rnea_derivs`) against
//! central finite differences of the primal algorithms in `f64`, and their
//! traced programs against the AD route's programs (interpreted, random
//! states, 1e-12 relative to the output's largest entry), on every shipped
//! model and on pendubots. Run with `--nocapture` for the op counts of both
//! routes.

use rbdgen_codegen::algo::{self, ContactRow, Workspace, resolve_contacts};
use rbdgen_codegen::dynamics::rnea_derivs::{self, WorldWorkspace};
use rbdgen_codegen::functions::{Function, Route, build, build_route};
use rbdgen_codegen::pendubot::{pendubot_sidecar, pendubot_urdf};
use rbdgen_codegen::{Model, load, load_str, parse_sidecar};

fn lcg(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

fn models() -> Vec<Model> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models");
    let mut out: Vec<Model> = [
        "anymal",
        "mini_cheetah",
        "planar_quadruped",
        "pendubot_4",
        "ur5",
    ]
    .iter()
    .map(|m| load(dir.join(format!("{m}.urdf"))).expect("shipped model loads"))
    .collect();
    // two arms on a fixed base: several bodies on the world (the pass stays
    // in world axes), a tilted joint axis, a contact on each tip
    let file = std::path::Path::new("two_arms.urdf");
    let sc = parse_sidecar(TWO_ARMS_SIDECAR, file).expect("two-arm sidecar");
    out.push(load_str(TWO_ARMS_URDF, file, &sc, None).expect("two-arm model loads"));
    for n in [2, 3, 6] {
        let file = std::path::Path::new("pendubot.urdf");
        let sc = parse_sidecar(&pendubot_sidecar(n), file).expect("pendubot sidecar");
        out.push(load_str(&pendubot_urdf(n), file, &sc, None).expect("pendubot loads"));
    }
    out
}

const TWO_ARMS_URDF: &str = r#"<?xml version="1.0"?>
<robot name="two_arms">
  <link name="base"/>
  <joint name="a1" type="revolute">
    <parent link="base"/><child link="a1_link"/>
    <origin xyz="0.1 0.2 0.3" rpy="0.3 -0.2 0.1"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-3" upper="3" effort="10" velocity="10"/>
  </joint>
  <link name="a1_link">
    <inertial><origin xyz="0.1 0 0.4" rpy="0.2 0.1 0"/><mass value="1.3"/>
      <inertia ixx="0.05" ixy="0.01" ixz="0" iyy="0.06" iyz="0.002" izz="0.02"/></inertial>
  </link>
  <joint name="a2" type="prismatic">
    <parent link="a1_link"/><child link="a2_link"/>
    <origin xyz="0 0 0.8" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="10"/>
  </joint>
  <link name="a2_link">
    <inertial><origin xyz="0 0.1 0.3" rpy="0 0 0"/><mass value="0.7"/>
      <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="b1" type="revolute">
    <parent link="base"/><child link="b1_link"/>
    <origin xyz="-0.2 0 0.1" rpy="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="10"/>
  </joint>
  <link name="b1_link">
    <inertial><origin xyz="0 0 0.5" rpy="0 0 0"/><mass value="1"/>
      <inertia ixx="0.08" ixy="0" ixz="0" iyy="0.08" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="b2" type="revolute">
    <parent link="b1_link"/><child link="b2_link"/>
    <origin xyz="0 0 1" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="10"/>
  </joint>
  <link name="b2_link">
    <inertial><origin xyz="0 0 0.5" rpy="0 0 0"/><mass value="1"/>
      <inertia ixx="0.08" ixy="0" ixz="0" iyy="0.08" iyz="0" izz="0.001"/></inertial>
  </link>
</robot>
"#;

const TWO_ARMS_SIDECAR: &str = r#"root = "fixed"
[[contacts]]
name = "a_tip"
link = "a2_link"
point = [0.0, 0.1, 0.6]
axes = "xyz"
[[contacts]]
name = "b_tip"
link = "b2_link"
point = [0.0, 0.0, 1.0]
axes = "xz"
"#;

fn rows(model: &Model) -> Vec<ContactRow> {
    resolve_contacts(model, &model.contacts).expect("model contacts resolve")
}

fn max_abs(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// Asserts `got ≈ want` to `tol` relative to `want`'s largest entry.
fn assert_close(what: &str, got: &[f64], want: &[f64], tol: f64) {
    assert_eq!(got.len(), want.len(), "{what}: lengths");
    let scale = max_abs(want).max(1.0);
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= tol * scale,
            "{what}[{k}]: {g} vs {w} (scale {scale})"
        );
    }
}

/// Central differences of `f` in coordinate block `x[range]`, column-major.
fn fd(
    x: &[f64],
    lanes: std::ops::Range<usize>,
    m: usize,
    f: &dyn Fn(&[f64]) -> Vec<f64>,
) -> Vec<f64> {
    let h = 1e-6;
    let mut out = vec![0.0; m * lanes.len()];
    for (j, l) in lanes.enumerate() {
        let (mut xp, mut xm) = (x.to_vec(), x.to_vec());
        xp[l] += h;
        xm[l] -= h;
        let (fp, fm) = (f(&xp), f(&xm));
        for i in 0..m {
            out[i + m * j] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    out
}

/// `RNEA(q, v, a) - Jcᵀ λ` and `Jc a + Jċ v` at `x = [q, v, a, λ]`.
fn contact_residual(model: &Model, c: &[ContactRow], x: &[f64]) -> Vec<f64> {
    let n = model.nv();
    let r = x.len() - 3 * n;
    let mut ws = Workspace::<f64>::new(model);
    let mut tau = vec![0.0; n];
    let (q, v, a, l) = (&x[..n], &x[n..2 * n], &x[2 * n..3 * n], &x[3 * n..]);
    algo::rnea(model, &mut ws, q, v, Some(a), &mut tau);
    let mut jc = vec![0.0; r * n];
    algo::contact_jacobian(model, &mut ws, q, c, &mut jc);
    let mut acc = vec![0.0; r];
    algo::contact_drift(model, &mut ws, q, v, c, &mut acc);
    for k in 0..r {
        for i in 0..n {
            tau[i] -= jc[k + r * i] * l[k];
            acc[k] += jc[k + r * i] * a[i];
        }
    }
    tau.extend(acc);
    tau
}

/// `H d - Jcᵀ Λ` and `Jc u` at `x = [q, d, u, Λ]`.
fn impact_residual(model: &Model, c: &[ContactRow], x: &[f64]) -> Vec<f64> {
    let n = model.nv();
    let r = x.len() - 3 * n;
    let mut ws = Workspace::<f64>::new(model);
    let (q, d, u, l) = (&x[..n], &x[n..2 * n], &x[2 * n..3 * n], &x[3 * n..]);
    let mut h = vec![0.0; n * n];
    algo::crba(model, &mut ws, q, &mut h);
    let mut jc = vec![0.0; r * n];
    algo::contact_jacobian(model, &mut ws, q, c, &mut jc);
    let mut out = vec![0.0; n + r];
    for i in 0..n {
        for j in 0..n {
            out[i] += h[i + n * j] * d[j];
        }
        for k in 0..r {
            out[i] -= jc[k + r * i] * l[k];
            out[n + k] += jc[k + r * i] * u[i];
        }
    }
    out
}

#[test]
fn analytic_derivatives_match_finite_differences() {
    for model in models() {
        let n = model.nv();
        let c = rows(&model);
        let r: usize = c.iter().map(|c| c.axes.count()).sum();
        let mut st = 11u64;
        for _ in 0..2 {
            let x: Vec<f64> = (0..3 * n + r).map(|_| lcg(&mut st)).collect();
            let name = &model.name;
            // plain RNEA
            let mut ws = WorldWorkspace::<f64>::new(&model);
            let (mut dq, mut dv) = (vec![0.0; n * n], vec![0.0; n * n]);
            let (q, v, a) = (&x[..n], &x[n..2 * n], &x[2 * n..3 * n]);
            rnea_derivs::rnea_derivatives(&model, &mut ws, q, v, a, &mut dq, &mut dv);
            let rnea = |y: &[f64]| {
                let mut w = Workspace::<f64>::new(&model);
                let mut tau = vec![0.0; n];
                algo::rnea(
                    &model,
                    &mut w,
                    &y[..n],
                    &y[n..2 * n],
                    Some(&y[2 * n..3 * n]),
                    &mut tau,
                );
                tau
            };
            assert_close(
                &format!("{name} dtau/dq"),
                &dq,
                &fd(&x, 0..n, n, &rnea),
                1e-6,
            );
            assert_close(
                &format!("{name} dtau/dv"),
                &dv,
                &fd(&x, n..2 * n, n, &rnea),
                1e-6,
            );
            // with contacts
            let mut o = [
                vec![0.0; n * n],
                vec![0.0; n * n],
                vec![0.0; r * n],
                vec![0.0; r * n],
            ];
            let [o0, o1, o2, o3] = &mut o;
            rnea_derivs::contact_id_derivatives(
                &model,
                &mut ws,
                q,
                v,
                a,
                &c,
                &x[3 * n..],
                [o0, o1, o2, o3],
            );
            let res = |y: &[f64]| contact_residual(&model, &c, y);
            let fq = fd(&x, 0..n, n + r, &res);
            let fv = fd(&x, n..2 * n, n + r, &res);
            let split = |f: &[f64]| {
                let (mut t, mut s) = (Vec::new(), Vec::new());
                for j in 0..n {
                    t.extend_from_slice(&f[(n + r) * j..(n + r) * j + n]);
                    s.extend_from_slice(&f[(n + r) * j + n..(n + r) * (j + 1)]);
                }
                (t, s)
            };
            let ((tq, aq), (tv, av)) = (split(&fq), split(&fv));
            assert_close(&format!("{name} dtau_c/dq"), &o[0], &tq, 1e-6);
            assert_close(&format!("{name} dtau_c/dv"), &o[1], &tv, 1e-6);
            assert_close(&format!("{name} dacc/dq"), &o[2], &aq, 1e-6);
            assert_close(&format!("{name} dacc/dv"), &o[3], &av, 1e-6);
            // impact
            let (mut iq, mut vq) = (vec![0.0; n * n], vec![0.0; r * n]);
            rnea_derivs::impact_derivatives(
                &model,
                &mut ws,
                q,
                v,
                a,
                &c,
                &x[3 * n..],
                &mut iq,
                &mut vq,
            );
            let res = |y: &[f64]| impact_residual(&model, &c, y);
            let (ti, vi) = split(&fd(&x, 0..n, n + r, &res));
            assert_close(&format!("{name} dimp/dq"), &iq, &ti, 1e-6);
            assert_close(&format!("{name} dvel/dq"), &vq, &vi, 1e-6);
        }
    }
}

#[test]
fn analytic_programs_match_ad_programs() {
    for model in models() {
        let n = model.nv();
        let c = rows(&model);
        let r: usize = c.iter().map(|c| c.axes.count()).sum();
        for f in [
            Function::RneaDerivatives,
            Function::ContactIdDerivatives,
            Function::ImpactDerivatives,
        ] {
            let an = build_route(&model, &c, f, Route::Analytic);
            let ad = build_route(&model, &c, f, Route::Ad);
            let chosen = build(&model, &c, f);
            let (na, nd) = (an.counts().total(), ad.counts().total());
            println!(
                "{:>18} {:>24}: analytic {na:>6} ops, AD {nd:>6} ops ({:+.1} %)",
                model.name,
                f.name(),
                100.0 * (na as f64 - nd as f64) / nd as f64
            );
            assert_eq!(
                chosen.counts().total(),
                na.min(nd),
                "build keeps the smaller"
            );
            let (mut ia, mut id) = (an.compile(), ad.compile());
            assert_eq!(ia.n_inputs(), id.n_inputs());
            assert_eq!(ia.n_outputs(), id.n_outputs());
            let ni = f.inputs(n, r).iter().map(|x| x.1).sum::<usize>();
            assert_eq!(ia.n_inputs(), ni);
            let mut st = 5u64;
            for _ in 0..3 {
                let x: Vec<f64> = (0..ni).map(|_| 2.0 * lcg(&mut st)).collect();
                ia.run(&x);
                id.run(&x);
                let got: Vec<f64> = (0..ia.n_outputs()).map(|k| ia.output(k)).collect();
                let want: Vec<f64> = (0..id.n_outputs()).map(|k| id.output(k)).collect();
                assert_close(&format!("{} {}", model.name, f.name()), &got, &want, 1e-12);
            }
        }
    }
}
