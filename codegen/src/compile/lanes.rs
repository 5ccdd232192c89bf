//! Lane-vectorized forward mode: the tangents of [`ad::forward`], computed
//! four or eight lanes at a time ([`LaneGraph::width`]).
//!
//! Forward mode runs the same rule in every tangent lane: `d(ab) = b da +
//! a db` with the primal `a`, `b` shared. Lanes are grouped in blocks of
//! `width` (lane `l` in block `l / width`); a node's block holding one live
//! lane stays a scalar in the primal [`Graph`] (folding as before), a block
//! holding more becomes one node of a [`LaneGraph`], a vector of `width`
//! lanes. Every vector operation is linear in tangents (scale by a primal
//! scalar, add, subtract, negate, pack scalars), so the lane graph never
//! multiplies two vectors. [`LaneProgram`](crate::compile::lane_program::LaneProgram)
//! cuts the scalar and vector code the outputs need out of both graphs; the emitter writes its vectors
//! with `rbdgen_runtime::lanes`.
//!
//! [`ad::forward`]: crate::compile::ad::forward

use crate::compile::ir::{Graph, Node, NodeId};
use std::collections::HashMap;

/// The widest lane vector (`rbdgen_runtime::lanes::w8`).
pub const MAX_W: usize = 8;

/// A lane-graph node id.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct VId(pub u32);

/// A vector of [`LaneGraph::width`] lanes (array entries past the width
/// are the constant zero).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum VNode {
    /// Lane `k` is scalar node `k`.
    Pack([NodeId; MAX_W]),
    /// `s * v`.
    Scale(NodeId, VId),
    /// `a + b`.
    Add(VId, VId),
    /// `a - b`.
    Sub(VId, VId),
    /// `-a`.
    Neg(VId),
}

/// The hash-consed vector nodes, beside a primal [`Graph`].
#[derive(Clone, Debug)]
pub struct LaneGraph {
    /// Lanes per vector: 4 or 8.
    pub width: usize,
    /// The nodes, operands before users.
    pub nodes: Vec<VNode>,
    /// Which lanes of each node may be nonzero (bit `k`: lane `k`).
    pub masks: Vec<u8>,
    map: HashMap<VNode, VId>,
}

/// One tangent lane's value: a primal-graph scalar or a lane of a vector.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Elem {
    /// A scalar node.
    Scalar(NodeId),
    /// Lane `.1` of vector `.0`.
    Lane(VId, u8),
}

/// A node's tangent: `(lane, value)` for its live lanes, ascending.
pub type LaneTangent = Vec<(u16, Elem)>;

/// One block of a tangent during propagation.
#[derive(Clone, Debug)]
enum Block {
    /// At most one live lane, as a scalar: `(lane in block, node)`.
    One(u8, NodeId),
    /// A vector.
    Vec(VId),
}

impl LaneGraph {
    /// An empty lane graph of `width` lanes per vector.
    ///
    /// # Panics
    /// Unless `width` is 4 or 8 (the vectors of `rbdgen_runtime::lanes`).
    pub fn new(width: usize) -> Self {
        assert!(width == 4 || width == 8, "lane width {width} is not 4 or 8");
        LaneGraph {
            width,
            nodes: Vec::new(),
            masks: Vec::new(),
            map: HashMap::new(),
        }
    }

    fn intern(&mut self, n: VNode, mask: u8) -> VId {
        if let Some(&id) = self.map.get(&n) {
            return id;
        }
        let id = VId(u32::try_from(self.nodes.len()).expect("lane graph over 4G nodes"));
        self.nodes.push(n);
        self.masks.push(mask);
        self.map.insert(n, id);
        id
    }

    fn constants(&self, g: &Graph, v: VId) -> Option<[f64; MAX_W]> {
        match self.nodes[v.0 as usize] {
            VNode::Pack(e) => {
                let mut c = [0.0; MAX_W];
                for (k, x) in e.iter().enumerate() {
                    c[k] = g.as_const(*x)?;
                }
                Some(c)
            }
            _ => None,
        }
    }

    fn pack(&mut self, g: &mut Graph, e: [NodeId; MAX_W]) -> Option<VId> {
        let mut mask = 0u8;
        for (k, x) in e.iter().enumerate() {
            if !g.is_zero(*x) {
                mask |= 1 << k;
            }
        }
        (mask != 0).then(|| self.intern(VNode::Pack(e), mask))
    }

    fn const_pack(&mut self, g: &mut Graph, c: [f64; MAX_W]) -> Option<VId> {
        let e = c.map(|x| g.constant(x));
        self.pack(g, e)
    }

    /// `s * v`; `None` when it is zero.
    fn scale(&mut self, g: &mut Graph, s: NodeId, v: VId) -> Option<VId> {
        match g.as_const(s) {
            Some(0.0) => return None,
            Some(1.0) => return Some(v),
            Some(-1.0) => return Some(self.neg(g, v)),
            _ => {}
        }
        if let Some(c) = self.constants(g, v) {
            // a constant pack times a scalar: a pack of folded products
            let e = c.map(|x| {
                let x = g.constant(x);
                g.mul(s, x)
            });
            return self.pack(g, e);
        }
        let m = self.masks[v.0 as usize];
        Some(self.intern(VNode::Scale(s, v), m))
    }

    fn neg(&mut self, g: &mut Graph, v: VId) -> VId {
        if let Some(c) = self.constants(g, v) {
            return self.const_pack(g, c.map(|x| -x)).expect("nonzero pack");
        }
        if let VNode::Neg(a) = self.nodes[v.0 as usize] {
            return a;
        }
        let m = self.masks[v.0 as usize];
        self.intern(VNode::Neg(v), m)
    }

    /// `a + b` or `a - b`; `None` when it is zero.
    fn add_sub(&mut self, g: &mut Graph, a: VId, b: VId, minus: bool) -> Option<VId> {
        if let (Some(x), Some(y)) = (self.constants(g, a), self.constants(g, b)) {
            let c: [f64; MAX_W] =
                std::array::from_fn(|k| if minus { x[k] - y[k] } else { x[k] + y[k] });
            return self.const_pack(g, c);
        }
        if minus && a == b {
            return None;
        }
        let m = self.masks[a.0 as usize] | self.masks[b.0 as usize];
        let n = if minus {
            VNode::Sub(a, b)
        } else {
            // one order for a commutative operation
            let (a, b) = if a <= b { (a, b) } else { (b, a) };
            VNode::Add(a, b)
        };
        Some(self.intern(n, m))
    }

    fn promote(&mut self, g: &mut Graph, b: &Block) -> Option<VId> {
        match *b {
            Block::Vec(v) => Some(v),
            Block::One(k, x) => {
                let z = g.constant(0.0);
                let mut e = [z; MAX_W];
                e[k as usize] = x;
                self.pack(g, e)
            }
        }
    }

    /// `c * b` (`c = None`: 1).
    fn scale_block(&mut self, g: &mut Graph, c: Option<NodeId>, b: &Block) -> Option<Block> {
        let Some(c) = c else { return Some(b.clone()) };
        match *b {
            Block::One(k, x) => {
                let y = g.mul(c, x);
                (!g.is_zero(y)).then_some(Block::One(k, y))
            }
            Block::Vec(v) => self.scale(g, c, v).map(Block::Vec),
        }
    }

    /// `ca * x ± cb * y`.
    fn combine_block(
        &mut self,
        g: &mut Graph,
        (ca, x): (Option<NodeId>, &Block),
        (cb, y): (Option<NodeId>, &Block),
        minus: bool,
    ) -> Option<Block> {
        let sx = self.scale_block(g, ca, x);
        let sy = self.scale_block(g, cb, y);
        match (sx, sy) {
            (None, None) => None,
            (Some(a), None) => Some(a),
            (None, Some(b)) => self.negate_block(g, &b, minus),
            (Some(Block::One(k, a)), Some(Block::One(l, b))) if k == l => {
                let r = if minus { g.sub(a, b) } else { g.add(a, b) };
                (!g.is_zero(r)).then_some(Block::One(k, r))
            }
            (Some(a), Some(b)) => {
                let (va, vb) = (self.promote(g, &a)?, self.promote(g, &b)?);
                self.add_sub(g, va, vb, minus).map(Block::Vec)
            }
        }
    }

    fn negate_block(&mut self, g: &mut Graph, b: &Block, minus: bool) -> Option<Block> {
        if !minus {
            return Some(b.clone());
        }
        Some(match *b {
            Block::One(k, x) => Block::One(k, g.neg(x)),
            Block::Vec(v) => Block::Vec(self.neg(g, v)),
        })
    }
}

type Tan = Vec<(u16, Block)>;

/// `ca * ta ± cb * tb`, block by block.
fn combine(
    g: &mut Graph,
    lg: &mut LaneGraph,
    (ca, ta): (Option<NodeId>, &Tan),
    (cb, tb): (Option<NodeId>, &Tan),
    minus: bool,
) -> Tan {
    let mut out = Tan::new();
    let (mut i, mut j) = (0, 0);
    while i < ta.len() || j < tb.len() {
        let bi = ta.get(i).map_or(u16::MAX, |x| x.0);
        let bj = tb.get(j).map_or(u16::MAX, |x| x.0);
        let r = if bi < bj {
            i += 1;
            (bi, lg.scale_block(g, ca, &ta[i - 1].1))
        } else if bj < bi {
            j += 1;
            let s = lg.scale_block(g, cb, &tb[j - 1].1);
            (bj, s.and_then(|s| lg.negate_block(g, &s, minus)))
        } else {
            i += 1;
            j += 1;
            (
                bi,
                lg.combine_block(g, (ca, &ta[i - 1].1), (cb, &tb[j - 1].1), minus),
            )
        };
        if let (b, Some(v)) = r {
            out.push((b, v));
        }
    }
    out
}

/// Sparse forward mode over `W`-lane blocks: the tangent of each target in
/// the lanes `seeds` start (`(input node, lane)`), as [`ad::forward`] but
/// with blocks of two or more live lanes as vectors in `lg`.
///
/// [`ad::forward`]: crate::compile::ad::forward
pub fn forward(
    g: &mut Graph,
    lg: &mut LaneGraph,
    seeds: &[(NodeId, u16)],
    targets: &[NodeId],
) -> Vec<LaneTangent> {
    let Some(top) = targets.iter().map(|t| t.index()).max() else {
        return Vec::new();
    };
    let n = top + 1;
    let need = crate::compile::ad::cone(g, targets, n);
    let mut tan: Vec<Tan> = vec![Vec::new(); n];
    let one = g.constant(1.0);
    for &(node, lane) in seeds {
        if node.index() < n {
            let w = lg.width as u16;
            let seed = vec![(lane / w, Block::One((lane % w) as u8, one))];
            let t = std::mem::take(&mut tan[node.index()]);
            tan[node.index()] = combine(g, lg, (None, &t), (None, &seed), false);
        }
    }
    let empty = Tan::new();
    for i in 0..n {
        if !need[i] {
            continue;
        }
        let t = match g.nodes[i] {
            Node::Const(_) | Node::Input(_) => continue,
            Node::Add(a, b) | Node::Sub(a, b) => {
                let minus = matches!(g.nodes[i], Node::Sub(..));
                let (ta, tb) = (tan[a.index()].clone(), tan[b.index()].clone());
                combine(g, lg, (None, &ta), (None, &tb), minus)
            }
            Node::Mul(a, b) => {
                let (ta, tb) = (tan[a.index()].clone(), tan[b.index()].clone());
                combine(g, lg, (Some(b), &ta), (Some(a), &tb), false)
            }
            Node::Neg(a) => {
                let ta = tan[a.index()].clone();
                combine(g, lg, (None, &empty), (None, &ta), true)
            }
            Node::Sin(a) => {
                let c = g.cos(a);
                let ta = tan[a.index()].clone();
                combine(g, lg, (Some(c), &ta), (None, &empty), false)
            }
            Node::Cos(a) => {
                let s = g.sin(a);
                let ms = g.neg(s);
                let ta = tan[a.index()].clone();
                combine(g, lg, (Some(ms), &ta), (None, &empty), false)
            }
        };
        tan[i] = t;
    }
    targets
        .iter()
        .map(|t| {
            let mut out = LaneTangent::new();
            for (b, blk) in &tan[t.index()] {
                let base = b * lg.width as u16;
                match *blk {
                    Block::One(k, x) => out.push((base + k as u16, Elem::Scalar(x))),
                    Block::Vec(v) => {
                        let m = lg.masks[v.0 as usize];
                        for k in 0..lg.width {
                            if m & (1 << k) != 0 {
                                out.push((base + k as u16, Elem::Lane(v, k as u8)));
                            }
                        }
                    }
                }
            }
            out
        })
        .collect()
}
