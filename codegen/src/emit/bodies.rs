//! The straight-line bodies: one `mod NAME_impl` per compiled function, its
//! statements in `#[inline(never)]` chunks of at most [`CHUNK`] statements
//! (in unoptimized builds a vector statement counting as its lane count),
//! values crossing chunks in the caller-owned scratch array, single-use
//! values inlined into their user's expression (to [`MAX_DEPTH`] levels),
//! `a*b+c` as fused multiply-add. Model names reach this text only as the
//! comment text of a [`Layout`] (the module header, and at the top of each
//! chunk the inputs it reads and the scratch slots it writes and reads).

use super::layout::Layout;
use crate::compile::lane_program::{LaneOut, LaneProgram, VInstr};
use crate::compile::program::{Op, Operand};
use std::cell::RefCell;
use std::collections::BTreeSet;
use std::fmt::Write;

/// Statements per emitted chunk function.
pub const CHUNK: usize = 2000;
/// Deepest expression tree inlined into one statement.
const MAX_DEPTH: u32 = 6;

pub(super) fn lit(x: f64) -> String {
    let s = if x.fract() == 0.0 && x.abs() < 1e15 {
        format!("{x:.1}")
    } else {
        format!("{x:?}")
    };
    if x < 0.0 { format!("({s})") } else { s }
}

/// Which nodes become statements, in which chunk, under which local name
/// (`t{local}`) or scratch slot (`w[slot]`).
struct Plan {
    /// Per node, the outputs it is: `(output, lane)`.
    out_of: Vec<Vec<(usize, u8)>>,
    /// Per node, whether it is a statement (else inlined into its user).
    mat: Vec<bool>,
    /// The statements, in order.
    order: Vec<usize>,
    /// Where each chunk starts in `order`, then `order.len()`.
    starts: Vec<usize>,
    chunk_of: Vec<usize>,
    local: Vec<u32>,
    /// Per node, its scratch slot (`u32::MAX`: none).
    slot: Vec<u32>,
    /// Scratch size in `f64`s.
    nslots: u32,
}

impl Plan {
    fn new(nodes: &Nodes) -> Plan {
        let (out_of, mat) = materialized(nodes);
        let order: Vec<usize> = (0..mat.len()).filter(|&k| mat[k]).collect();
        let mut plan = Plan {
            out_of,
            mat,
            order,
            starts: Vec::new(),
            chunk_of: Vec::new(),
            local: Vec::new(),
            slot: Vec::new(),
            nslots: 0,
        };
        plan.chunk(nodes);
        plan.assign_slots(nodes);
        plan
    }

    fn chunks(&self) -> usize {
        if self.order.is_empty() {
            0
        } else {
            self.starts.len() - 1
        }
    }

    /// Chunks of at most [`CHUNK`] statement weights; in unoptimized builds
    /// a vector statement weighs its lane count (its temporaries are that
    /// much wider), which bounds their stack frames as scalar chunks are
    /// bounded.
    fn chunk(&mut self, nodes: &Nodes) {
        let m = self.mat.len();
        self.chunk_of = vec![usize::MAX; m];
        self.local = vec![0u32; m];
        let vector_weight = if optimized() { 1 } else { nodes.p.width };
        let mut starts = vec![0usize];
        let mut used = 0usize;
        for (s, &k) in self.order.iter().enumerate() {
            let weight = if k < nodes.ms { 1 } else { vector_weight };
            if used + weight > CHUNK && used > 0 {
                starts.push(s);
                used = 0;
            }
            used += weight;
            self.chunk_of[k] = starts.len() - 1;
            self.local[k] = (s - starts[starts.len() - 1]) as u32;
        }
        starts.push(self.order.len());
        self.starts = starts;
    }

    /// Which statements are read in another chunk: scratch slots (one `f64`
    /// for a scalar, `width` for a vector), numbered in order of first use.
    fn assign_slots(&mut self, nodes: &Nodes) {
        fn leaves(nodes: &Nodes, mat: &[bool], k: usize, f: &mut impl FnMut(usize)) {
            nodes.deps(k, &mut |r| {
                if mat[r] {
                    f(r)
                } else {
                    leaves(nodes, mat, r, f)
                }
            });
        }
        let mut slot = vec![u32::MAX; self.mat.len()];
        let mut nslots = 0u32;
        for &k in &self.order {
            let c = self.chunk_of[k];
            leaves(nodes, &self.mat, k, &mut |r| {
                if self.chunk_of[r] != c && slot[r] == u32::MAX {
                    slot[r] = nslots;
                    nslots += if r < nodes.ms {
                        1
                    } else {
                        nodes.p.width as u32
                    };
                }
            });
        }
        self.slot = slot;
        self.nslots = nslots;
    }
}

/// The outputs each node is (scalars by register, vector lanes by
/// `(output, lane)`), and whether it is materialized: when shared, an
/// output, or its inlined tree would be [`MAX_DEPTH`] deep.
fn materialized(nodes: &Nodes) -> (Vec<Vec<(usize, u8)>>, Vec<bool>) {
    let (p, ms) = (nodes.p, nodes.ms);
    let m = ms + p.vinstrs.len();
    // scalar operands the vector code and the outputs read are the scalar
    // part's outputs; they count as uses through `deps`
    let mut uses = vec![0u32; m];
    for k in 0..m {
        nodes.deps(k, &mut |r| uses[r] += 1);
    }
    let mut out_of: Vec<Vec<(usize, u8)>> = vec![Vec::new(); m];
    for (k, o) in p.outputs.iter().enumerate() {
        let r = match *o {
            LaneOut::Scalar(Operand::Reg(r)) => (r as usize, 0),
            LaneOut::Lane(v, l) => (ms + v as usize, l),
            LaneOut::Scalar(_) => continue,
        };
        if out_of[r.0].is_empty() {
            uses[r.0] += 1;
        }
        out_of[r.0].push((k, r.1));
    }
    let mut depth = vec![0u32; m];
    let mut mat = vec![false; m];
    for k in 0..m {
        let mut d = 0;
        nodes.deps(k, &mut |r| {
            if !mat[r] {
                d = d.max(depth[r] + 1);
            }
        });
        depth[k] = d;
        mat[k] = uses[k] != 1 || !out_of[k].is_empty() || d >= MAX_DEPTH;
    }
    (out_of, mat)
}

/// Emits `mod NAME_impl { chunks..., run }` with `layout`'s comments;
/// returns (text, statements, scratch size in `f64`s).
pub(super) fn emit_program(name: &str, p: &LaneProgram, layout: &Layout) -> (String, usize, usize) {
    let nodes = Nodes {
        p,
        ms: p.scalar.instrs.len(),
    };
    let plan = Plan::new(&nodes);
    let ctx = Ctx {
        nodes,
        mat: &plan.mat,
        chunk_of: &plan.chunk_of,
        local: &plan.local,
        slot: &plan.slot,
        seen: RefCell::default(),
    };
    let mut text = String::new();
    write_module_head(&mut text, name, p, layout);
    for c in 0..plan.chunks() {
        write_chunk(&mut text, &ctx, &plan, c, layout);
    }
    write_run(&mut text, p, plan.chunks(), layout);
    (text, plan.order.len(), plan.nslots as usize)
}

/// The module's opening: attributes, imports, the layout, `NI` and `NO`.
fn write_module_head(text: &mut String, name: &str, p: &LaneProgram, layout: &Layout) {
    let _ = writeln!(
        text,
        "\n#[allow(clippy::all, unused_parens, unused_variables, unused_imports, unused_mut)]\n#[rustfmt::skip]\nmod {name}_impl {{\n{}use super::fma as m;",
        layout.header(name)
    );
    if !p.vinstrs.is_empty() {
        let _ = writeln!(
            text,
            "use rbdgen_runtime::lanes::w{}::{{vpack as vp,vmul as vm,vfma as vf,vfnma as vn,vadd as va,vsub as vs,vneg as vg,vld as vl,vst,vlanes as vx}};",
            p.width
        );
    }
    let _ = writeln!(text, "pub(super) const NI: usize = {};", p.scalar.n_inputs);
    let _ = writeln!(text, "pub(super) const NO: usize = {};", p.outputs.len());
}

/// Chunk `c`: its comment (inputs read, scratch written and read), then one
/// line per statement with the outputs it is.
fn write_chunk(text: &mut String, ctx: &Ctx, plan: &Plan, c: usize, layout: &Layout) {
    let (ms, width) = (ctx.nodes.ms, ctx.nodes.p.width as u32);
    let mut body = String::new();
    let mut buf = String::new();
    let mut writes = Vec::new();
    *ctx.seen.borrow_mut() = Seen::default();
    for &k in &plan.order[plan.starts[c]..plan.starts[c + 1]] {
        buf.clear();
        ctx.expr(c, k, true, &mut buf);
        let (slot, local) = (plan.slot[k], plan.local[k]);
        let name = if k < ms && slot != u32::MAX {
            // a scalar other chunks read lives in the scratch array only
            writes.push(slot);
            let _ = write!(body, "w[{slot}]={buf};");
            format!("w[{slot}]")
        } else {
            let _ = write!(body, "let t{local}={buf};");
            if slot != u32::MAX {
                writes.extend(slot..slot + width);
                let _ = write!(body, "vst(w,{slot},t{local});");
            }
            format!("t{local}")
        };
        if k < ms {
            for &(o, _) in &plan.out_of[k] {
                let _ = write!(body, "y[{o}]={name};");
            }
        } else if !plan.out_of[k].is_empty() {
            let _ = write!(body, "let a=vx({name});");
            for &(o, l) in &plan.out_of[k] {
                let _ = write!(body, "y[{o}]=a[{l}];");
            }
        }
        body.push('\n');
    }
    let seen = ctx.seen.take();
    let inputs: Vec<usize> = seen.inputs.into_iter().collect();
    let reads: Vec<u32> = seen.reads.into_iter().collect();
    let _ = writeln!(
        text,
        "#[inline(never)]\nfn c{c}(x: &[f64; NI], y: &mut [f64; NO], w: &mut [f64; super::NW]) {{"
    );
    text.push_str(&layout.chunk_comment(&inputs, &writes, &reads));
    text.push_str(&body);
    text.push_str("}\n");
}

/// `run`: the chunks in order, then the outputs that are constants or
/// inputs.
fn write_run(text: &mut String, p: &LaneProgram, nchunks: usize, layout: &Layout) {
    let _ = writeln!(
        text,
        "/// Runs the function: the outputs, zero where not written.\n#[inline]\npub(super) fn run(x: &[f64; NI], w: &mut [f64; super::NW]) -> [f64; NO] {{"
    );
    let copied: BTreeSet<usize> = p
        .outputs
        .iter()
        .filter_map(|o| match o {
            LaneOut::Scalar(Operand::Input(i)) => Some(*i as usize),
            _ => None,
        })
        .collect();
    let copied: Vec<usize> = copied.into_iter().collect();
    text.push_str(&layout.chunk_comment(&copied, &[], &[]));
    text.push_str("let mut y = [0.0; NO];\n");
    for c in 0..nchunks {
        let _ = writeln!(text, "c{c}(x, &mut y, w);");
    }
    for (k, o) in p.outputs.iter().enumerate() {
        match o {
            LaneOut::Scalar(Operand::Const(v)) if *v == 0.0 => {}
            LaneOut::Scalar(Operand::Const(v)) => {
                let _ = writeln!(text, "y[{k}]={};", lit(*v));
            }
            LaneOut::Scalar(Operand::Input(i)) => {
                let _ = writeln!(text, "y[{k}]=x[{i}];");
            }
            LaneOut::Scalar(Operand::Reg(_)) | LaneOut::Lane(..) => {}
        }
    }
    text.push_str("y\n}\n}\n");
}

/// The inputs and other chunks' scratch slots a chunk's expressions read.
#[derive(Default)]
struct Seen {
    inputs: BTreeSet<usize>,
    reads: BTreeSet<u32>,
}

/// Whether the code is compiled with optimizations: cargo's `OPT_LEVEL` of
/// the build script's target (outside a build script: assumed not).
fn optimized() -> bool {
    std::env::var("OPT_LEVEL").is_ok_and(|l| l != "0")
}

/// The nodes of a lane program in one index space: scalar instructions
/// `0..ms`, then vector instructions.
#[derive(Clone, Copy)]
struct Nodes<'a> {
    p: &'a LaneProgram,
    ms: usize,
}

impl Nodes<'_> {
    /// Calls `f` with every node `k` reads (with repetition).
    fn deps(&self, k: usize, f: &mut impl FnMut(usize)) {
        let mut reg = |o: &Operand| {
            if let Operand::Reg(r) = o {
                f(*r as usize)
            }
        };
        if k < self.ms {
            let i = &self.p.scalar.instrs[k];
            for o in [i.a, i.b].iter().take(arity(i.op)) {
                reg(o);
            }
            return;
        }
        match self.p.vinstrs[k - self.ms] {
            VInstr::Pack(e) => e.iter().for_each(reg),
            VInstr::Scale(s, a) => {
                reg(&s);
                f(self.ms + a as usize);
            }
            VInstr::Add(a, b) | VInstr::Sub(a, b) => {
                f(self.ms + a as usize);
                f(self.ms + b as usize);
            }
            VInstr::Neg(a) => f(self.ms + a as usize),
        }
    }
}

fn arity(op: Op) -> usize {
    match op {
        Op::Add | Op::Sub | Op::Mul => 2,
        Op::Neg | Op::Sin | Op::Cos => 1,
    }
}

/// What expression emission needs to know about every instruction.
struct Ctx<'a> {
    nodes: Nodes<'a>,
    mat: &'a [bool],
    chunk_of: &'a [usize],
    local: &'a [u32],
    slot: &'a [u32],
    /// What the chunk being written reads (for its comment).
    seen: RefCell<Seen>,
}

impl Ctx<'_> {
    /// The inlined multiplication `(a, b)` behind operand `o`, if any.
    fn inlined_mul(&self, o: Operand) -> Option<(Operand, Operand)> {
        match o {
            Operand::Reg(r) if !self.mat[r as usize] => {
                let i = self.nodes.p.scalar.instrs[r as usize];
                (i.op == Op::Mul).then_some((i.a, i.b))
            }
            _ => None,
        }
    }

    fn operand(&self, chunk: usize, o: Operand, out: &mut String) {
        match o {
            Operand::Const(v) => out.push_str(&lit(v)),
            Operand::Input(i) => {
                self.seen.borrow_mut().inputs.insert(i as usize);
                let _ = write!(out, "x[{i}]");
            }
            Operand::Reg(r) => self.reg(chunk, r as usize, out),
        }
    }

    /// `a * b + c` as a fused multiply-add call `m(a, b, c)`.
    fn fma(
        &self,
        chunk: usize,
        (a, b): (Operand, Operand),
        neg: bool,
        c: Operand,
        neg_c: bool,
        out: &mut String,
    ) {
        out.push_str("m(");
        if neg {
            out.push('-');
        }
        self.operand(chunk, a, out);
        out.push(',');
        self.operand(chunk, b, out);
        out.push(',');
        if neg_c {
            out.push('-');
        }
        self.operand(chunk, c, out);
        out.push(')');
    }

    /// Node `r` as an operand: its name, its scratch slot or its inlined
    /// expression.
    fn reg(&self, chunk: usize, r: usize, out: &mut String) {
        if !self.mat[r] {
            return self.expr(chunk, r, false, out);
        }
        let vector = r >= self.nodes.ms;
        if self.slot[r] == u32::MAX || (vector && self.chunk_of[r] == chunk) {
            debug_assert_eq!(self.chunk_of[r], chunk);
            let _ = write!(out, "t{}", self.local[r]);
        } else if vector {
            let s = self.slot[r];
            let width = self.nodes.p.width as u32;
            self.seen.borrow_mut().reads.extend(s..s + width);
            let _ = write!(out, "vl(w,{s})");
        } else {
            if self.chunk_of[r] != chunk {
                self.seen.borrow_mut().reads.insert(self.slot[r]);
            }
            let _ = write!(out, "w[{}]", self.slot[r]);
        }
    }

    /// Vector node `k` (`k >= ms`).
    fn vexpr(&self, chunk: usize, k: usize, out: &mut String) {
        let ms = self.nodes.ms;
        // an inlined `s * v` operand: (s, v)
        let scaled = |v: u32| match self.nodes.p.vinstrs[v as usize] {
            VInstr::Scale(s, a) if !self.mat[ms + v as usize] => Some((s, a)),
            _ => None,
        };
        let call = |name: &str, args: &[&dyn Fn(&mut String)], out: &mut String| {
            out.push_str(name);
            out.push('(');
            for (k, a) in args.iter().enumerate() {
                if k > 0 {
                    out.push(',');
                }
                a(out);
            }
            out.push(')');
        };
        let v = |a: u32| move |out: &mut String| self.reg(chunk, ms + a as usize, out);
        let s = |o: Operand| move |out: &mut String| self.operand(chunk, o, out);
        match self.nodes.p.vinstrs[k - ms] {
            VInstr::Pack(e) => {
                out.push_str("vp([");
                for (j, o) in e[..self.nodes.p.width].iter().enumerate() {
                    if j > 0 {
                        out.push(',');
                    }
                    self.operand(chunk, *o, out);
                }
                out.push_str("])");
            }
            VInstr::Scale(c, a) => call("vm", &[&s(c), &v(a)], out),
            VInstr::Add(a, b) => match (scaled(a), scaled(b)) {
                (Some((c, x)), _) => call("vf", &[&s(c), &v(x), &v(b)], out),
                (None, Some((c, x))) => call("vf", &[&s(c), &v(x), &v(a)], out),
                (None, None) => call("va", &[&v(a), &v(b)], out),
            },
            VInstr::Sub(a, b) => match scaled(b) {
                Some((c, x)) => call("vn", &[&s(c), &v(x), &v(a)], out),
                None => call("vs", &[&v(a), &v(b)], out),
            },
            VInstr::Neg(a) => call("vg", &[&v(a)], out),
        }
    }

    fn expr(&self, chunk: usize, k: usize, top: bool, out: &mut String) {
        if k >= self.nodes.ms {
            return self.vexpr(chunk, k, out);
        }
        let i = self.nodes.p.scalar.instrs[k];
        match i.op {
            Op::Add => {
                if let Some(ab) = self.inlined_mul(i.a) {
                    return self.fma(chunk, ab, false, i.b, false, out);
                }
                if let Some(ab) = self.inlined_mul(i.b) {
                    return self.fma(chunk, ab, false, i.a, false, out);
                }
            }
            Op::Sub => {
                // c - a b = fma(-a, b, c); a b - c = fma(a, b, -c)
                if let Some(ab) = self.inlined_mul(i.b) {
                    return self.fma(chunk, ab, true, i.a, false, out);
                }
                if let Some(ab) = self.inlined_mul(i.a) {
                    return self.fma(chunk, ab, false, i.b, true, out);
                }
            }
            _ => {}
        }
        if !top {
            out.push('(');
        }
        match i.op {
            Op::Add | Op::Sub | Op::Mul => {
                self.operand(chunk, i.a, out);
                out.push(match i.op {
                    Op::Add => '+',
                    Op::Sub => '-',
                    _ => '*',
                });
                self.operand(chunk, i.b, out);
            }
            Op::Neg => {
                out.push('-');
                self.operand(chunk, i.a, out);
            }
            Op::Sin | Op::Cos => {
                out.push_str(if i.op == Op::Sin {
                    "f64::sin("
                } else {
                    "f64::cos("
                });
                self.operand(chunk, i.a, out);
                out.push(')');
            }
        }
        if !top {
            out.push(')');
        }
    }
}
