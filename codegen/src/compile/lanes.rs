//! Lane-vectorized forward mode: the tangents of [`ad::forward`], computed
//! [`W`] lanes at a time.
//!
//! Forward mode runs the same rule in every tangent lane: `d(ab) = b da +
//! a db` with the primal `a`, `b` shared. Lanes are grouped in blocks of
//! `W` (lane `l` in block `l / W`); a node's block holding one live lane
//! stays a scalar in the primal [`Graph`] (folding as before), a block
//! holding more becomes one node of a [`LaneGraph`], a vector of `W`
//! lanes. Every vector operation is linear in tangents (scale by a primal
//! scalar, add, subtract, negate, pack scalars), so the lane graph never
//! multiplies two vectors. [`LaneProgram`] cuts the scalar and vector code
//! the outputs need out of both graphs; the emitter writes its vectors
//! with `rbdgen_runtime::lanes`.
//!
//! [`ad::forward`]: crate::compile::ad::forward

use crate::compile::ir::{Graph, Node, NodeId};
use crate::compile::program::{Operand, Program};
use std::collections::HashMap;

/// Lanes per vector (`rbdgen_runtime::lanes::LANES`).
pub const W: usize = 4;

/// A lane-graph node id.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct VId(pub u32);

/// A vector of `W` lanes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum VNode {
    /// Lane `k` is scalar node `k`.
    Pack([NodeId; W]),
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
#[derive(Clone, Debug, Default)]
pub struct LaneGraph {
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
    /// An empty lane graph.
    pub fn new() -> Self {
        Self::default()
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

    fn constants(&self, g: &Graph, v: VId) -> Option<[f64; W]> {
        match self.nodes[v.0 as usize] {
            VNode::Pack(e) => {
                let mut c = [0.0; W];
                for (k, x) in e.iter().enumerate() {
                    c[k] = g.as_const(*x)?;
                }
                Some(c)
            }
            _ => None,
        }
    }

    fn pack(&mut self, g: &mut Graph, e: [NodeId; W]) -> Option<VId> {
        let mut mask = 0u8;
        for (k, x) in e.iter().enumerate() {
            if !g.is_zero(*x) {
                mask |= 1 << k;
            }
        }
        (mask != 0).then(|| self.intern(VNode::Pack(e), mask))
    }

    fn const_pack(&mut self, g: &mut Graph, c: [f64; W]) -> Option<VId> {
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
            let c: [f64; W] = std::array::from_fn(|k| if minus { x[k] - y[k] } else { x[k] + y[k] });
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
                let mut e = [z; W];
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
    let mut tan: Vec<Tan> = vec![Vec::new(); n];
    let one = g.constant(1.0);
    for &(node, lane) in seeds {
        if node.index() < n {
            let seed = vec![(lane / W as u16, Block::One((lane as usize % W) as u8, one))];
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
                let base = b * W as u16;
                match *blk {
                    Block::One(k, x) => out.push((base + k as u16, Elem::Scalar(x))),
                    Block::Vec(v) => {
                        let m = lg.masks[v.0 as usize];
                        for k in 0..W {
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

/// A vector instruction (operands: `Operand`s of the scalar part, vector
/// registers by index).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VInstr {
    /// Lanes from scalars.
    Pack([Operand; W]),
    /// `s * v`.
    Scale(Operand, u32),
    /// `a + b`.
    Add(u32, u32),
    /// `a - b`.
    Sub(u32, u32),
    /// `-a`.
    Neg(u32),
}

/// An output of a [`LaneProgram`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LaneOut {
    /// A scalar operand.
    Scalar(Operand),
    /// Lane `.1` of vector register `.0`.
    Lane(u32, u8),
}

/// Straight-line code over scalars and lane vectors: the scalar part
/// first (its [`Program::outputs`] are the scalars the vectors and the
/// outputs read), then the vector instructions.
#[derive(Clone, Debug)]
pub struct LaneProgram {
    /// The scalar instructions; `outputs` are the operands referred to by
    /// `scalar_refs`.
    pub scalar: Program,
    /// The vector instructions, operands before users.
    pub vinstrs: Vec<VInstr>,
    /// The outputs.
    pub outputs: Vec<LaneOut>,
}

impl LaneProgram {
    /// A program without vectors.
    pub fn scalar_only(p: Program) -> LaneProgram {
        let outputs = p.outputs.iter().map(|o| LaneOut::Scalar(*o)).collect();
        LaneProgram {
            scalar: p,
            vinstrs: Vec::new(),
            outputs,
        }
    }

    /// Cuts the code computing `outputs` out of `g` and `lg`.
    pub fn extract(g: &Graph, lg: &LaneGraph, n_inputs: usize, outputs: &[Elem]) -> LaneProgram {
        let mut need = vec![false; lg.nodes.len()];
        for o in outputs {
            if let Elem::Lane(v, _) = o {
                need[v.0 as usize] = true;
            }
        }
        for i in (0..lg.nodes.len()).rev() {
            if !need[i] {
                continue;
            }
            match lg.nodes[i] {
                VNode::Pack(_) => {}
                VNode::Scale(_, a) | VNode::Neg(a) => need[a.0 as usize] = true,
                VNode::Add(a, b) | VNode::Sub(a, b) => {
                    need[a.0 as usize] = true;
                    need[b.0 as usize] = true;
                }
            }
        }
        // every scalar the program reads, in one list for the scalar cut
        let mut roots: Vec<NodeId> = Vec::new();
        let mut root_of: HashMap<NodeId, usize> = HashMap::new();
        let mut root = |x: NodeId, roots: &mut Vec<NodeId>| -> usize {
            *root_of.entry(x).or_insert_with(|| {
                roots.push(x);
                roots.len() - 1
            })
        };
        let mut vreg = vec![u32::MAX; lg.nodes.len()];
        let mut pending: Vec<(usize, Vec<usize>)> = Vec::new();
        for i in (0..lg.nodes.len()).filter(|&i| need[i]) {
            let refs = match lg.nodes[i] {
                VNode::Pack(e) => e.iter().map(|x| root(*x, &mut roots)).collect(),
                VNode::Scale(s, _) => vec![root(s, &mut roots)],
                _ => Vec::new(),
            };
            vreg[i] = pending.len() as u32;
            pending.push((i, refs));
        }
        let out_refs: Vec<Option<usize>> = outputs
            .iter()
            .map(|o| match o {
                Elem::Scalar(x) => Some(root(*x, &mut roots)),
                Elem::Lane(..) => None,
            })
            .collect();
        let scalar = Program::extract(g, n_inputs, &roots);
        let opd = |r: usize| scalar.outputs[r];
        let vinstrs = pending
            .iter()
            .map(|(i, refs)| {
                let reg = |v: VId| vreg[v.0 as usize];
                match lg.nodes[*i] {
                    VNode::Pack(_) => VInstr::Pack(std::array::from_fn(|k| opd(refs[k]))),
                    VNode::Scale(_, a) => VInstr::Scale(opd(refs[0]), reg(a)),
                    VNode::Add(a, b) => VInstr::Add(reg(a), reg(b)),
                    VNode::Sub(a, b) => VInstr::Sub(reg(a), reg(b)),
                    VNode::Neg(a) => VInstr::Neg(reg(a)),
                }
            })
            .collect();
        let outputs = outputs
            .iter()
            .zip(&out_refs)
            .map(|(o, r)| match (o, r) {
                (Elem::Lane(v, k), _) => LaneOut::Lane(vreg[v.0 as usize], *k),
                (Elem::Scalar(_), Some(r)) => LaneOut::Scalar(opd(*r)),
                (Elem::Scalar(_), None) => unreachable!("scalar outputs have a root"),
            })
            .collect();
        LaneProgram {
            scalar,
            vinstrs,
            outputs,
        }
    }

    /// Scalar operations plus vector operations (each counted once).
    pub fn ops(&self) -> (usize, usize) {
        (self.scalar.instrs.len(), self.vinstrs.len())
    }

    /// Evaluates the program in `f64` (tests, checks): the outputs.
    pub fn eval(&self, inputs: &[f64]) -> Vec<f64> {
        let mut it = self.scalar.compile();
        it.run(inputs);
        let s: Vec<f64> = (0..self.scalar.outputs.len()).map(|k| it.output(k)).collect();
        // a scalar operand's value: every operand the vectors and outputs
        // read is one of the scalar program's outputs
        let pos: HashMap<(u8, u64), usize> = self
            .scalar
            .outputs
            .iter()
            .enumerate()
            .map(|(k, o)| (key(o), k))
            .collect();
        let val = |o: &Operand| s[pos[&key(o)]];
        let mut v: Vec<[f64; W]> = Vec::with_capacity(self.vinstrs.len());
        for i in &self.vinstrs {
            let r = match *i {
                VInstr::Pack(e) => e.map(|o| val(&o)),
                VInstr::Scale(c, a) => {
                    let c = val(&c);
                    v[a as usize].map(|x| c * x)
                }
                VInstr::Add(a, b) => std::array::from_fn(|k| v[a as usize][k] + v[b as usize][k]),
                VInstr::Sub(a, b) => std::array::from_fn(|k| v[a as usize][k] - v[b as usize][k]),
                VInstr::Neg(a) => v[a as usize].map(|x| -x),
            };
            v.push(r);
        }
        self.outputs
            .iter()
            .map(|o| match *o {
                LaneOut::Scalar(x) => val(&x),
                LaneOut::Lane(r, k) => v[r as usize][k as usize],
            })
            .collect()
    }
}

fn key(o: &Operand) -> (u8, u64) {
    match *o {
        Operand::Const(x) => (0, x.to_bits()),
        Operand::Input(k) => (1, k as u64),
        Operand::Reg(r) => (2, r as u64),
    }
}
