//! The intermediate representation: a flat, topologically ordered list of
//! scalar operations with hash-consing (CSE) and constant folding at node
//! creation, and the recording scalar [`Sym`] that builds it.
//!
//! Invariants: every operand of node `i` has an id `< i` (the list is
//! topologically ordered by construction); no two nodes are equal (after
//! canonical ordering of commutative operands); no operation has only
//! constant operands (it is folded); `x + 0`, `x * 1`, `x * 0`, `x - x`,
//! `--x` never appear.

use crate::dynamics::scalar::Scalar;
use std::cell::RefCell;
use std::collections::HashMap;
use std::ops::{Add, AddAssign, Mul, Neg, Sub, SubAssign};

/// Handle of a node in a [`Graph`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct NodeId(pub u32);

impl NodeId {
    /// Index into [`Graph::nodes`].
    #[inline]
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// One scalar operation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Node {
    /// A constant (its bit pattern, so the node can be hashed).
    Const(u64),
    /// Input slot `k` of the function being traced.
    Input(u32),
    /// `a + b` (operands ordered).
    Add(NodeId, NodeId),
    /// `a - b`.
    Sub(NodeId, NodeId),
    /// `a * b` (operands ordered).
    Mul(NodeId, NodeId),
    /// `-a`.
    Neg(NodeId),
    /// `sin a`.
    Sin(NodeId),
    /// `cos a`.
    Cos(NodeId),
}

impl Node {
    /// The operands of this node.
    pub fn operands(&self) -> impl Iterator<Item = NodeId> {
        let (a, b) = match *self {
            Node::Const(_) | Node::Input(_) => (None, None),
            Node::Add(a, b) | Node::Sub(a, b) | Node::Mul(a, b) => (Some(a), Some(b)),
            Node::Neg(a) | Node::Sin(a) | Node::Cos(a) => (Some(a), None),
        };
        a.into_iter().chain(b)
    }
}

/// A hash-consed expression graph.
#[derive(Clone, Debug, Default)]
pub struct Graph {
    /// The nodes, operands before users.
    pub nodes: Vec<Node>,
    map: HashMap<Node, NodeId>,
    /// Operations requested that folded away (a constant, an operand, or a
    /// rewrite onto existing nodes: `x * 0`, `c + (1 - c)` is not one).
    pub folded: usize,
    /// Operations requested that an existing node already computed (CSE).
    pub shared: usize,
    depth: u32,
    created: usize,
    hits: usize,
}

impl Graph {
    /// An empty graph.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// True if there are no nodes.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The node `id`.
    #[inline]
    pub fn node(&self, id: NodeId) -> Node {
        self.nodes[id.index()]
    }

    /// The constant value of `id`, if it is a constant.
    #[inline]
    pub fn as_const(&self, id: NodeId) -> Option<f64> {
        match self.node(id) {
            Node::Const(b) => Some(f64::from_bits(b)),
            _ => None,
        }
    }

    fn intern(&mut self, n: Node) -> NodeId {
        let op = !matches!(n, Node::Const(_) | Node::Input(_));
        if let Some(&id) = self.map.get(&n) {
            self.hits += usize::from(op);
            return id;
        }
        self.created += usize::from(op);
        let id = NodeId(u32::try_from(self.nodes.len()).expect("IR over 4G nodes"));
        self.nodes.push(n);
        self.map.insert(n, id);
        id
    }

    /// Runs one requested operation `f`, counting it in [`Graph::folded`]
    /// or [`Graph::shared`] when it creates no node (outermost request
    /// only: the rewrites call each other).
    fn counted(&mut self, f: impl FnOnce(&mut Self) -> NodeId) -> NodeId {
        let (created, hits) = (self.created, self.hits);
        self.depth += 1;
        let r = f(self);
        self.depth -= 1;
        if self.depth == 0 && self.created == created {
            if self.hits > hits {
                self.shared += 1;
            } else {
                self.folded += 1;
            }
        }
        r
    }

    /// The constant `x` (`-0.0` is stored as `0.0`).
    pub fn constant(&mut self, x: f64) -> NodeId {
        let x = if x == 0.0 { 0.0 } else { x };
        self.intern(Node::Const(x.to_bits()))
    }

    /// Input slot `k`.
    pub fn input(&mut self, k: u32) -> NodeId {
        self.intern(Node::Input(k))
    }

    fn is(&self, id: NodeId, x: f64) -> bool {
        self.as_const(id) == Some(x)
    }

    /// `a + b`, folded.
    pub fn add(&mut self, a: NodeId, b: NodeId) -> NodeId {
        self.counted(|g| g.add_raw(a, b))
    }

    fn add_raw(&mut self, a: NodeId, b: NodeId) -> NodeId {
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) => return self.constant(x + y),
            (Some(0.0), None) => return b,
            (None, Some(0.0)) => return a,
            _ => {}
        }
        if let Node::Neg(x) = self.node(b) {
            return self.sub(a, x);
        }
        if let Node::Neg(x) = self.node(a) {
            return self.sub(b, x);
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.intern(Node::Add(a, b))
    }

    /// `a - b`, folded.
    pub fn sub(&mut self, a: NodeId, b: NodeId) -> NodeId {
        self.counted(|g| g.sub_raw(a, b))
    }

    fn sub_raw(&mut self, a: NodeId, b: NodeId) -> NodeId {
        if a == b {
            return self.constant(0.0);
        }
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) => return self.constant(x - y),
            (None, Some(0.0)) => return a,
            (Some(0.0), None) => return self.neg(b),
            _ => {}
        }
        if let Node::Neg(x) = self.node(b) {
            return self.add(a, x);
        }
        if let Node::Neg(x) = self.node(a) {
            // -x - b = -(x + b)
            let s = self.add(x, b);
            return self.neg(s);
        }
        self.intern(Node::Sub(a, b))
    }

    /// `a * b`, folded.
    pub fn mul(&mut self, a: NodeId, b: NodeId) -> NodeId {
        self.counted(|g| g.mul_raw(a, b))
    }

    fn mul_raw(&mut self, a: NodeId, b: NodeId) -> NodeId {
        let (a, b) = if self.as_const(a).is_some() {
            (b, a)
        } else {
            (a, b)
        };
        // now a constant, if any, is b
        match (self.as_const(a), self.as_const(b)) {
            (Some(x), Some(y)) => return self.constant(x * y),
            (None, Some(y)) => {
                if y == 0.0 {
                    return self.constant(0.0);
                }
                if y == 1.0 {
                    return a;
                }
                if y == -1.0 {
                    return self.neg(a);
                }
                if let Node::Neg(x) = self.node(a) {
                    let c = self.constant(-y);
                    return self.mul(x, c);
                }
            }
            _ => {}
        }
        match (self.node(a), self.node(b)) {
            (Node::Neg(x), Node::Neg(y)) => return self.mul(x, y),
            (Node::Neg(x), _) => {
                let m = self.mul(x, b);
                return self.neg(m);
            }
            (_, Node::Neg(y)) => {
                let m = self.mul(a, y);
                return self.neg(m);
            }
            _ => {}
        }
        let (a, b) = if a <= b { (a, b) } else { (b, a) };
        self.intern(Node::Mul(a, b))
    }

    /// `-a`, folded.
    pub fn neg(&mut self, a: NodeId) -> NodeId {
        self.counted(|g| g.neg_raw(a))
    }

    fn neg_raw(&mut self, a: NodeId) -> NodeId {
        match self.node(a) {
            Node::Const(b) => self.constant(-f64::from_bits(b)),
            Node::Neg(x) => x,
            Node::Sub(x, y) => self.sub(y, x),
            _ => self.intern(Node::Neg(a)),
        }
    }

    /// `sin a`, folded.
    pub fn sin(&mut self, a: NodeId) -> NodeId {
        self.counted(|g| g.sin_raw(a))
    }

    fn sin_raw(&mut self, a: NodeId) -> NodeId {
        match self.as_const(a) {
            Some(x) => self.constant(x.sin()),
            None => self.intern(Node::Sin(a)),
        }
    }

    /// `cos a`, folded.
    pub fn cos(&mut self, a: NodeId) -> NodeId {
        self.counted(|g| g.cos_raw(a))
    }

    fn cos_raw(&mut self, a: NodeId) -> NodeId {
        match self.as_const(a) {
            Some(x) => self.constant(x.cos()),
            None => self.intern(Node::Cos(a)),
        }
    }

    /// True if `id` is the constant zero.
    pub fn is_zero(&self, id: NodeId) -> bool {
        self.is(id, 0.0)
    }

    /// Evaluates every node up to `upto` (exclusive) with `inputs`, into `vals`.
    pub fn eval_all(&self, inputs: &[f64], vals: &mut Vec<f64>) {
        vals.clear();
        vals.reserve(self.nodes.len());
        for n in &self.nodes {
            let x = match *n {
                Node::Const(b) => f64::from_bits(b),
                Node::Input(k) => inputs[k as usize],
                Node::Add(a, b) => vals[a.index()] + vals[b.index()],
                Node::Sub(a, b) => vals[a.index()] - vals[b.index()],
                Node::Mul(a, b) => vals[a.index()] * vals[b.index()],
                Node::Neg(a) => -vals[a.index()],
                Node::Sin(a) => vals[a.index()].sin(),
                Node::Cos(a) => vals[a.index()].cos(),
            };
            vals.push(x);
        }
    }
}

thread_local! {
    static GRAPH: RefCell<Option<Graph>> = const { RefCell::new(None) };
}

/// Runs `f` with a fresh thread-local graph that [`Sym`] records into, and
/// returns `f`'s result with the graph.
///
/// # Panics
/// If called while another trace is running on this thread.
pub fn trace<R>(f: impl FnOnce() -> R) -> (R, Graph) {
    GRAPH.with(|g| {
        let mut g = g.borrow_mut();
        assert!(g.is_none(), "nested rbdgen trace");
        *g = Some(Graph::new());
    });
    struct Reset;
    impl Drop for Reset {
        fn drop(&mut self) {
            GRAPH.with(|g| *g.borrow_mut() = None);
        }
    }
    let reset = Reset;
    let r = f();
    let graph = GRAPH.with(|g| g.borrow_mut().take()).expect("trace graph");
    std::mem::forget(reset);
    (r, graph)
}

/// Continues recording into `graph` (e.g. to trace a second function that
/// shares nodes with the first), returning it afterwards.
pub fn trace_into<R>(graph: Graph, f: impl FnOnce() -> R) -> (R, Graph) {
    GRAPH.with(|g| {
        let mut g = g.borrow_mut();
        assert!(g.is_none(), "nested rbdgen trace");
        *g = Some(graph);
    });
    let r = f();
    let graph = GRAPH.with(|g| g.borrow_mut().take()).expect("trace graph");
    (r, graph)
}

fn with_graph<R>(f: impl FnOnce(&mut Graph) -> R) -> R {
    GRAPH.with(|g| {
        f(g.borrow_mut()
            .as_mut()
            .expect("Sym used outside rbdgen_codegen::ir::trace"))
    })
}

/// The recording scalar: every operation appends (or finds) a node in the
/// thread-local graph of the running [`trace`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Sym(pub NodeId);

impl Sym {
    /// Input slot `k` of the traced function.
    pub fn input(k: usize) -> Sym {
        Sym(with_graph(|g| g.input(k as u32)))
    }
}

impl Add for Sym {
    type Output = Sym;
    fn add(self, o: Sym) -> Sym {
        Sym(with_graph(|g| g.add(self.0, o.0)))
    }
}
impl Sub for Sym {
    type Output = Sym;
    fn sub(self, o: Sym) -> Sym {
        Sym(with_graph(|g| g.sub(self.0, o.0)))
    }
}
impl Mul for Sym {
    type Output = Sym;
    fn mul(self, o: Sym) -> Sym {
        Sym(with_graph(|g| g.mul(self.0, o.0)))
    }
}
impl Neg for Sym {
    type Output = Sym;
    fn neg(self) -> Sym {
        Sym(with_graph(|g| g.neg(self.0)))
    }
}
impl AddAssign for Sym {
    fn add_assign(&mut self, o: Sym) {
        *self = *self + o;
    }
}
impl SubAssign for Sym {
    fn sub_assign(&mut self, o: Sym) {
        *self = *self - o;
    }
}

impl Scalar for Sym {
    fn constant(x: f64) -> Self {
        Sym(with_graph(|g| g.constant(x)))
    }
    fn sin(self) -> Self {
        Sym(with_graph(|g| g.sin(self.0)))
    }
    fn cos(self) -> Self {
        Sym(with_graph(|g| g.cos(self.0)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn folding_and_cse() {
        let (out, g) = trace(|| {
            let x = Sym::input(0);
            let y = Sym::input(1);
            let zero = Sym::constant(0.0);
            let one = Sym::constant(1.0);
            let a = x * one + zero; // x
            let b = y * x; // == x * y
            let c = x * y;
            let d = -(-x); // x
            let e = x - x; // 0
            let f = Sym::constant(2.0) * Sym::constant(3.0); // 6
            (a, b, c, d, e, f)
        });
        assert_eq!(out.0, out.3);
        assert_eq!(out.1, out.2);
        assert_eq!(g.as_const(out.4.0), Some(0.0));
        assert_eq!(g.as_const(out.5.0), Some(6.0));
        let muls = g
            .nodes
            .iter()
            .filter(|n| matches!(n, Node::Mul(..)))
            .count();
        assert_eq!(muls, 1, "{:?}", g.nodes);
        // folded: x * 1, + 0, -(-x), x - x, 2 * 3; shared: x * y
        assert_eq!((g.folded, g.shared), (5, 1));
    }

    #[test]
    fn negation_is_pushed_into_constants() {
        let (out, g) = trace(|| {
            let x = Sym::input(0);
            (-x * Sym::constant(2.0), x * Sym::constant(-2.0))
        });
        assert_eq!(out.0, out.1);
        let mut vals = Vec::new();
        g.eval_all(&[3.0], &mut vals);
        assert_eq!(vals[out.0.0.index()], -6.0);
    }

    #[test]
    fn axis_angle_folds_on_coordinate_axes() {
        use crate::dynamics::spatial::axis_angle;
        // about z: the diagonal is [c, c, 1], the z row and column constant
        let (r, g) = trace(|| axis_angle([0.0, 0.0, 1.0], Sym::input(0)));
        assert_eq!(g.as_const(r[2][2].0), Some(1.0));
        for (row, z) in r.iter().take(2).zip(&r[2]) {
            assert_eq!(g.as_const(z.0), Some(0.0));
            assert_eq!(g.as_const(row[2].0), Some(0.0));
        }
        assert_eq!(r[0][0], r[1][1]);
        assert!(
            matches!(g.node(r[0][0].0), Node::Cos(_)),
            "{:?}",
            g.node(r[0][0].0)
        );
        // any unit axis: Rodrigues' rotation, orthonormal, about the axis
        let n = (0.3f64 * 0.3 + 0.5 * 0.5 + 0.8 * 0.8).sqrt();
        let a = [0.3 / n, -0.5 / n, 0.8 / n];
        let t = 0.7f64;
        let r = axis_angle(a, t);
        let (s, c) = t.sin_cos();
        let k = [[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]];
        for i in 0..3 {
            for j in 0..3 {
                let kk: f64 = (0..3).map(|l| k[i][l] * k[l][j]).sum();
                let id = if i == j { 1.0 } else { 0.0 };
                let want = id + s * k[i][j] + (1.0 - c) * kk;
                assert!((r[i][j] - want).abs() < 1e-15, "{i} {j}");
            }
        }
    }
}
