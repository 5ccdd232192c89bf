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
//! multiplies two vectors. [`LaneProgram`] cuts the scalar and vector code
//! the outputs need out of both graphs; the emitter writes its vectors
//! with `rbdgen_runtime::lanes`.
//!
//! [`ad::forward`]: crate::compile::ad::forward

use crate::compile::ir::{Graph, Node, NodeId};
use crate::compile::program::{Operand, Program};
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

/// A vector instruction (operands: `Operand`s of the scalar part, vector
/// registers by index).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum VInstr {
    /// Lanes from scalars.
    Pack([Operand; MAX_W]),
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
    /// Lanes per vector (4 or 8; any when there are no vectors).
    pub width: usize,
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
            width: 4,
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
            width: lg.width,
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
        let s: Vec<f64> = (0..self.scalar.outputs.len())
            .map(|k| it.output(k))
            .collect();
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
        let mut v: Vec<[f64; MAX_W]> = Vec::with_capacity(self.vinstrs.len());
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

/// How the emitted derivative code is vectorized across tangent lanes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LaneWidth {
    /// Scalar code only (one statement per lane).
    Off,
    /// Four lanes per vector (one AVX register; two SSE2 or NEON ones).
    Four,
    /// Eight lanes per vector (one AVX-512 register, else two of four).
    Eight,
    /// Eight where the compilation target has AVX-512F, four elsewhere: in a
    /// build script the target's features (`CARGO_CFG_TARGET_FEATURE`),
    /// elsewhere those this generator was compiled with.
    #[default]
    Auto,
}

impl LaneWidth {
    /// Lanes per vector, `None` for scalar code.
    pub fn lanes(self) -> Option<usize> {
        match self {
            LaneWidth::Off => None,
            LaneWidth::Four => Some(4),
            LaneWidth::Eight => Some(8),
            LaneWidth::Auto => {
                let avx512 = match std::env::var("CARGO_CFG_TARGET_FEATURE") {
                    Ok(list) => list.split(',').any(|f| f == "avx512f"),
                    Err(_) => cfg!(target_feature = "avx512f"),
                };
                Some(if avx512 { 8 } else { 4 })
            }
        }
    }
}

/// The operations one emitted function performs: scalar ones and vector
/// ones (each `width` lanes wide).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EmittedOps {
    /// Scalar operations.
    pub scalar: usize,
    /// Vector operations (packs included).
    pub vector: usize,
    /// Lanes per vector (0: no vectors).
    pub width: usize,
}

impl LaneProgram {
    /// The operations the emitted code performs.
    pub fn emitted(&self) -> EmittedOps {
        EmittedOps {
            scalar: self.scalar.instrs.len(),
            vector: self.vinstrs.len(),
            width: if self.vinstrs.is_empty() {
                0
            } else {
                self.width
            },
        }
    }
}

impl std::fmt::Display for EmittedOps {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        if self.width == 0 {
            write!(f, "{} scalar ops emitted", self.scalar)
        } else {
            write!(
                f,
                "{} scalar + {} {}-lane vector ops emitted",
                self.scalar, self.vector, self.width
            )
        }
    }
}
