//! Automatic differentiation on the IR, as graph transformations: the
//! derivatives are new nodes in the same hash-consed graph, so they fold and
//! share subexpressions with the primal code.
//!
//! * [`reverse`]: one backward pass, the gradient of a scalar node.
//! * [`forward`]: sparse tangent propagation (each node carries only the lanes
//!   it depends on); run over the nodes of a gradient it is
//!   forward-over-reverse, i.e. Hessian rows without any tensor.

use crate::compile::ir::{Graph, Node, NodeId};

/// The gradient of `output` with respect to each node of `wrt` (one
/// backward pass over the nodes `output` depends on).
pub fn reverse(g: &mut Graph, output: NodeId, wrt: &[NodeId]) -> Vec<NodeId> {
    let n = output.index() + 1;
    let mut adj: Vec<Option<NodeId>> = vec![None; n];
    adj[output.index()] = Some(g.constant(1.0));
    fn acc(g: &mut Graph, adj: &mut [Option<NodeId>], at: NodeId, x: NodeId, negate: bool) {
        if g.is_zero(x) {
            return;
        }
        let slot = &mut adj[at.index()];
        *slot = Some(match (*slot, negate) {
            (None, false) => x,
            (None, true) => g.neg(x),
            (Some(y), false) => g.add(y, x),
            (Some(y), true) => g.sub(y, x),
        });
    }
    for i in (0..n).rev() {
        let Some(bar) = adj[i] else { continue };
        if g.is_zero(bar) {
            continue;
        }
        match g.nodes[i] {
            Node::Const(_) | Node::Input(_) => {}
            Node::Add(a, b) => {
                acc(g, &mut adj, a, bar, false);
                acc(g, &mut adj, b, bar, false);
            }
            Node::Sub(a, b) => {
                acc(g, &mut adj, a, bar, false);
                acc(g, &mut adj, b, bar, true);
            }
            Node::Mul(a, b) => {
                let da = g.mul(bar, b);
                acc(g, &mut adj, a, da, false);
                let db = g.mul(bar, a);
                acc(g, &mut adj, b, db, false);
            }
            Node::Neg(a) => acc(g, &mut adj, a, bar, true),
            Node::Sin(a) => {
                let c = g.cos(a);
                let d = g.mul(bar, c);
                acc(g, &mut adj, a, d, false);
            }
            Node::Cos(a) => {
                let s = g.sin(a);
                let d = g.mul(bar, s);
                acc(g, &mut adj, a, d, true);
            }
        }
    }
    let zero = g.constant(0.0);
    wrt.iter()
        .map(|w| adj.get(w.index()).copied().flatten().unwrap_or(zero))
        .collect()
}

/// A sparse tangent: `(lane, node)` pairs sorted by lane, zero lanes absent.
pub type Tangent = Vec<(u16, NodeId)>;

fn combine(
    g: &mut Graph,
    ta: &[(u16, NodeId)],
    tb: &[(u16, NodeId)],
    mut fa: impl FnMut(&mut Graph, NodeId) -> NodeId,
    mut fb: impl FnMut(&mut Graph, NodeId) -> NodeId,
    out: &mut Tangent,
) {
    out.clear();
    let (mut i, mut j) = (0, 0);
    while i < ta.len() || j < tb.len() {
        let li = ta.get(i).map_or(u16::MAX, |x| x.0);
        let lj = tb.get(j).map_or(u16::MAX, |x| x.0);
        let (lane, v) = if li < lj {
            i += 1;
            (li, fa(g, ta[i - 1].1))
        } else if lj < li {
            j += 1;
            (lj, fb(g, tb[j - 1].1))
        } else {
            i += 1;
            j += 1;
            let x = fa(g, ta[i - 1].1);
            let y = fb(g, tb[j - 1].1);
            (li, g.add(x, y))
        };
        if !g.is_zero(v) {
            out.push((lane, v));
        }
    }
}

/// Which of the first `n` nodes `targets` depend on (the targets included).
pub(crate) fn cone(g: &Graph, targets: &[NodeId], n: usize) -> Vec<bool> {
    let mut need = vec![false; n];
    for t in targets {
        need[t.index()] = true;
    }
    for i in (0..n).rev() {
        if need[i] {
            for o in g.nodes[i].operands() {
                need[o.index()] = true;
            }
        }
    }
    need
}

/// Forward-mode tangents of `targets`, seeded by `seeds` (`(node, lane)`:
/// `d node / d lane = 1`). Returns one sparse tangent per target.
pub fn forward(g: &mut Graph, seeds: &[(NodeId, u16)], targets: &[NodeId]) -> Vec<Tangent> {
    let Some(top) = targets.iter().map(|t| t.index()).max() else {
        return Vec::new();
    };
    let n = top + 1;
    let need = cone(g, targets, n);
    let mut tan: Vec<Tangent> = vec![Vec::new(); n];
    for &(node, lane) in seeds {
        if node.index() < n {
            let one = g.constant(1.0);
            tan[node.index()].push((lane, one));
        }
    }
    for t in tan.iter_mut() {
        t.sort_by_key(|x| x.0);
    }
    let mut buf = Tangent::new();
    for i in 0..n {
        if !need[i] {
            continue;
        }
        match g.nodes[i] {
            Node::Const(_) | Node::Input(_) => continue,
            Node::Add(a, b) => {
                let (ta, tb) = take2(&mut tan, a, b);
                combine(g, &ta, &tb, |_, x| x, |_, y| y, &mut buf);
                restore(&mut tan, a, ta, b, tb);
            }
            Node::Sub(a, b) => {
                let (ta, tb) = take2(&mut tan, a, b);
                combine(g, &ta, &tb, |_, x| x, |g, y| g.neg(y), &mut buf);
                // a - b on common lanes: x + (-y) folds into x - y
                restore(&mut tan, a, ta, b, tb);
            }
            Node::Mul(a, b) => {
                let (ta, tb) = take2(&mut tan, a, b);
                combine(
                    g,
                    &ta,
                    &tb,
                    |g, x| g.mul(x, b),
                    |g, y| g.mul(a, y),
                    &mut buf,
                );
                restore(&mut tan, a, ta, b, tb);
            }
            Node::Neg(a) => {
                buf.clear();
                for &(l, x) in &tan[a.index()].clone() {
                    let v = g.neg(x);
                    buf.push((l, v));
                }
            }
            Node::Sin(a) => {
                buf.clear();
                let c = g.cos(a);
                for &(l, x) in &tan[a.index()].clone() {
                    let v = g.mul(c, x);
                    buf.push((l, v));
                }
            }
            Node::Cos(a) => {
                buf.clear();
                let s = g.sin(a);
                let ms = g.neg(s);
                for &(l, x) in &tan[a.index()].clone() {
                    let v = g.mul(ms, x);
                    buf.push((l, v));
                }
            }
        }
        tan[i] = buf.clone();
    }
    targets.iter().map(|t| tan[t.index()].clone()).collect()
}

fn take2(tan: &mut [Tangent], a: NodeId, b: NodeId) -> (Tangent, Tangent) {
    let ta = std::mem::take(&mut tan[a.index()]);
    let tb = if a == b {
        ta.clone()
    } else {
        std::mem::take(&mut tan[b.index()])
    };
    (ta, tb)
}

fn restore(tan: &mut [Tangent], a: NodeId, ta: Tangent, b: NodeId, tb: Tangent) {
    if a == b {
        tan[a.index()] = ta;
    } else {
        tan[a.index()] = ta;
        tan[b.index()] = tb;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::compile::ir::{Sym, trace};
    use crate::dynamics::scalar::Scalar;

    fn f<S: Scalar>(x: S, y: S) -> S {
        x * x * y.sin() + y.cos() * x - y
    }

    #[test]
    fn gradient_and_hessian_match_closed_form() {
        let ((s, x, y), mut g) = trace(|| {
            let x = Sym::input(0);
            let y = Sym::input(1);
            (f(x, y), x, y)
        });
        let grad = reverse(&mut g, s.0, &[x.0, y.0]);
        let hess = forward(&mut g, &[(x.0, 0), (y.0, 1)], &grad);
        let (xv, yv) = (0.7, -1.3);
        let mut vals = Vec::new();
        g.eval_all(&[xv, yv], &mut vals);
        let dx = 2.0 * xv * yv.sin() + yv.cos();
        let dy = xv * xv * yv.cos() - yv.sin() * xv - 1.0;
        assert!((vals[grad[0].index()] - dx).abs() < 1e-14);
        assert!((vals[grad[1].index()] - dy).abs() < 1e-14);
        let dense = |t: &Tangent, l: u16| {
            t.iter()
                .find(|e| e.0 == l)
                .map_or(0.0, |e| vals[e.1.index()])
        };
        let hxx = 2.0 * yv.sin();
        let hxy = 2.0 * xv * yv.cos() - yv.sin();
        let hyy = -xv * xv * yv.sin() - yv.cos() * xv;
        assert!((dense(&hess[0], 0) - hxx).abs() < 1e-14);
        assert!((dense(&hess[0], 1) - hxy).abs() < 1e-14);
        assert!((dense(&hess[1], 0) - hxy).abs() < 1e-14);
        assert!((dense(&hess[1], 1) - hyy).abs() < 1e-14);
    }
}
