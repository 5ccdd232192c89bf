//! Which source of the contact inverse-dynamics residual tensor
//! (`∂²r_c/∂z∂y` for every component `c` of `r = [τ_c; a_c]`, the blocks the
//! tensor baseline needs: `qq` one triangle, `qv`, `vv` one triangle, `qa`,
//! `qλ`) is cheaper on the Mini Cheetah: `n + r` generated mRNEAc Hessians at
//! unit multipliers (what `ContactPartials::forward_hess_tensor` calls), or
//! one generated function for the whole tensor (traced here the way the
//! generator traces its functions: reverse in the multipliers for `r`, then
//! sparse forward mode twice). Compared by the operation counts of the
//! dead-code-free programs (the emitted code's work); the tensor program is
//! checked against the mRNEAc Hessian program (contracted with random
//! multipliers, 1e-10 relative). Run with `--nocapture` to read the counts.

use rbdgen_codegen::algo::{self, Workspace, resolve_contacts};
use rbdgen_codegen::functions::{Function, build};
use rbdgen_codegen::ir::{NodeId, Sym, trace};
use rbdgen_codegen::program::Program;
use rbdgen_codegen::{ad, load};

fn lcg(state: &mut u64) -> f64 {
    *state = state
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407);
    ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
}

#[test]
fn mini_cheetah_residual_tensor_sources() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/mini_cheetah.urdf");
    let model = load(&path).expect("shipped model loads");
    let rows = resolve_contacts(&model, &model.contacts).expect("shipped contacts");
    let n = model.nv();
    let r: usize = rows.iter().map(|c| c.axes.count()).sum();
    let k = n + r;
    // s = μᵀ τ_c + πᵀ a_c over inputs [q, v, a, λ, μ, π]
    let nt = 4 * n + 2 * r;
    let ((s, ins), mut g) = trace(|| {
        let x: Vec<Sym> = (0..nt).map(Sym::input).collect();
        let mut ws = Workspace::<Sym>::new(&model);
        let (q, v, a) = (&x[..n], &x[n..2 * n], &x[2 * n..3 * n]);
        let lam = &x[3 * n..3 * n + r];
        let (mu, pi) = (&x[3 * n + r..4 * n + r], &x[4 * n + r..]);
        let s = algo::mrneac(&model, &mut ws, q, v, a, &rows, lam, mu, pi);
        (s.0, x.iter().map(|s| s.0).collect::<Vec<NodeId>>())
    });
    // the residual r = ∂s/∂(μ, π), free of the multipliers
    let res = ad::reverse(&mut g, s, &ins[3 * n + r..]);
    // first derivatives in lanes q 0..n, v n..2n, a 2n..3n, λ 3n..
    let seeds: Vec<(NodeId, u16)> = (0..3 * n + r).map(|j| (ins[j], j as u16)).collect();
    let d1 = ad::forward(&mut g, &seeds, &res);
    let zero = g.constant(0.0);
    let lane =
        |t: &ad::Tangent, l: usize| t.iter().find(|e| e.0 as usize == l).map_or(zero, |e| e.1);
    // dense first derivatives d1[c][l]
    let dense1: Vec<Vec<NodeId>> = d1
        .iter()
        .map(|t| (0..3 * n + r).map(|l| lane(t, l)).collect())
        .collect();
    // second derivatives: q lanes over every first derivative, v lanes over ∂/∂v
    let q_seeds: Vec<(NodeId, u16)> = (0..n).map(|j| (ins[j], j as u16)).collect();
    let v_seeds: Vec<(NodeId, u16)> = (0..n).map(|j| (ins[n + j], j as u16)).collect();
    let flat: Vec<NodeId> = dense1.iter().flatten().copied().collect();
    let dq = ad::forward(&mut g, &q_seeds, &flat);
    let vflat: Vec<NodeId> = dense1.iter().flat_map(|d| d[n..2 * n].to_vec()).collect();
    let dv = ad::forward(&mut g, &v_seeds, &vflat);
    let w = 3 * n + r;
    let mut outs = Vec::new();
    for c in 0..k {
        let d2q = |l: usize, j: usize| lane(&dq[c * w + l], j);
        for j in 0..n {
            for i in j..n {
                outs.push(d2q(i, j)); // qq lower
            }
        }
        for j in 0..n {
            for i in 0..n {
                outs.push(d2q(n + j, i)); // qv[(i, j)] = ∂(∂r/∂v_j)/∂q_i
            }
        }
        for j in 0..n {
            for i in j..n {
                outs.push(lane(&dv[c * n + i], j)); // vv lower
            }
        }
        for j in 0..n {
            for i in 0..n {
                outs.push(d2q(2 * n + j, i)); // qa
            }
        }
        for m in 0..r {
            for i in 0..n {
                outs.push(d2q(3 * n + m, i)); // qλ
            }
        }
    }
    let tensor = Program::extract(&g, 3 * n + r, &outs);
    let hess = build(&model, &rows, Function::MrneacHess);
    let (t_ops, h_ops) = (tensor.counts().total(), hess.counts().total());
    println!(
        "mini_cheetah (n = {n}, r = {r}): generated residual tensor {} ({} outputs); \
         mrneac_hess {}; {k} mrneac_hess calls = {} ops; ratio (calls / tensor) = {:.2}",
        tensor.counts(),
        outs.len(),
        hess.counts(),
        k * h_ops,
        (k * h_ops) as f64 / t_ops as f64
    );
    // the tensor contracted with (μ, π) is mRNEAc's Hessian at (μ, π)
    let mut st = 7u64;
    let x: Vec<f64> = (0..nt).map(|_| lcg(&mut st)).collect();
    let mut th = hess.compile();
    th.run(&x);
    let mut tt = tensor.compile();
    tt.run(&x[..3 * n + r]);
    let per = outs.len() / k;
    let mut want = Vec::new();
    for j in 0..n {
        for i in j..n {
            want.push(th.output(i + n * j));
        }
    }
    for b in 1..4 {
        for e in 0..n * n {
            if b == 2 && e % n < e / n {
                continue; // vv: lower triangle only
            }
            want.push(th.output(b * n * n + e));
        }
    }
    for e in 0..n * r {
        want.push(th.output(4 * n * n + e));
    }
    assert_eq!(want.len(), per);
    let scale = want.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    for (e, wv) in want.iter().enumerate() {
        let got: f64 = (0..k)
            .map(|c| x[3 * n + r + c] * tt.output(c * per + e))
            .sum();
        assert!(
            (got - wv).abs() <= 1e-10 * scale,
            "entry {e}: tensor contracted {got} vs mrneac_hess {wv}"
        );
    }
}
