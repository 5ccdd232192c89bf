//! The straight-line bodies: one `mod NAME_impl` per compiled function, its
//! statements in `#[inline(never)]` chunks of at most [`CHUNK`] statements,
//! values crossing chunks in the caller-owned scratch array, single-use
//! values inlined into their user's expression (to [`MAX_DEPTH`] levels),
//! `a*b+c` as fused multiply-add. No name from the model reaches this text.

use crate::compile::program::{Op, Operand, Program};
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

/// Emits `mod NAME_impl { chunks..., run }`; returns (text, statements, scratch size).
pub(super) fn emit_program(name: &str, p: &Program) -> (String, usize, usize) {
    let m = p.instrs.len();
    let mut uses = vec![0u32; m];
    for i in &p.instrs {
        for o in [i.a, i.b].iter().take(arity(i.op)) {
            if let Operand::Reg(r) = o {
                uses[*r as usize] += 1;
            }
        }
    }
    let mut out_of: Vec<Vec<usize>> = vec![Vec::new(); m];
    for (k, o) in p.outputs.iter().enumerate() {
        if let Operand::Reg(r) = o {
            out_of[*r as usize].push(k);
            uses[*r as usize] += 1;
        }
    }
    // depth of the inlined tree rooted at each node; materialize when shared,
    // an output, or too deep
    let mut depth = vec![0u32; m];
    let mut mat = vec![false; m];
    for (k, i) in p.instrs.iter().enumerate() {
        let mut d = 0;
        for o in [i.a, i.b].iter().take(arity(i.op)) {
            if let Operand::Reg(r) = o
                && !mat[*r as usize]
            {
                d = d.max(depth[*r as usize] + 1);
            }
        }
        depth[k] = d;
        mat[k] = uses[k] != 1 || !out_of[k].is_empty() || d >= MAX_DEPTH;
    }
    let order: Vec<usize> = (0..m).filter(|&k| mat[k]).collect();
    let mut chunk_of = vec![usize::MAX; m];
    let mut local = vec![0u32; m];
    for (s, &k) in order.iter().enumerate() {
        chunk_of[k] = s / CHUNK;
        local[k] = (s % CHUNK) as u32;
    }
    // which materialized values are used in another chunk
    let mut slot = vec![u32::MAX; m];
    let mut nslots = 0u32;
    fn leaves(p: &Program, mat: &[bool], k: usize, f: &mut impl FnMut(usize)) {
        let i = &p.instrs[k];
        for o in [i.a, i.b].iter().take(arity(i.op)) {
            if let Operand::Reg(r) = o {
                let r = *r as usize;
                if mat[r] { f(r) } else { leaves(p, mat, r, f) }
            }
        }
    }
    for &k in &order {
        let c = chunk_of[k];
        leaves(p, &mat, k, &mut |r| {
            if chunk_of[r] != c && slot[r] == u32::MAX {
                slot[r] = nslots;
                nslots += 1;
            }
        });
    }
    let ctx = Ctx {
        p,
        mat: &mat,
        chunk_of: &chunk_of,
        local: &local,
        slot: &slot,
    };
    let nchunks = order.len().div_ceil(CHUNK);
    let mut text = String::new();
    let _ = writeln!(
        text,
        "\n#[allow(clippy::all, unused_parens, unused_variables, unused_imports, unused_mut)]\n#[rustfmt::skip]\nmod {name}_impl {{\nuse super::fma as m;"
    );
    let _ = writeln!(text, "pub(super) const NI: usize = {};", p.n_inputs);
    let _ = writeln!(text, "pub(super) const NO: usize = {};", p.outputs.len());
    let mut buf = String::new();
    for c in 0..nchunks {
        let _ = writeln!(
            text,
            "#[inline(never)]\nfn c{c}(x: &[f64; NI], y: &mut [f64; NO], w: &mut [f64; super::NW]) {{"
        );
        for &k in &order[c * CHUNK..((c + 1) * CHUNK).min(order.len())] {
            buf.clear();
            ctx.expr(c, k, true, &mut buf);
            // a value other chunks read lives in the scratch array only
            let name = if slot[k] != u32::MAX {
                let _ = write!(text, "w[{}]={buf};", slot[k]);
                format!("w[{}]", slot[k])
            } else {
                let _ = write!(text, "let t{}={buf};", local[k]);
                format!("t{}", local[k])
            };
            for &o in &out_of[k] {
                let _ = write!(text, "y[{o}]={name};");
            }
            text.push('\n');
        }
        text.push_str("}\n");
    }
    let _ = writeln!(
        text,
        "/// Runs the function: the outputs, zero where not written.\n#[inline]\npub(super) fn run(x: &[f64; NI], w: &mut [f64; super::NW]) -> [f64; NO] {{\nlet mut y = [0.0; NO];"
    );
    for c in 0..nchunks {
        let _ = writeln!(text, "c{c}(x, &mut y, w);");
    }
    for (k, o) in p.outputs.iter().enumerate() {
        match o {
            Operand::Const(v) if *v == 0.0 => {}
            Operand::Const(v) => {
                let _ = writeln!(text, "y[{k}]={};", lit(*v));
            }
            Operand::Input(i) => {
                let _ = writeln!(text, "y[{k}]=x[{i}];");
            }
            Operand::Reg(_) => {}
        }
    }
    text.push_str("y\n}\n}\n");
    (text, order.len(), nslots as usize)
}

fn arity(op: Op) -> usize {
    match op {
        Op::Add | Op::Sub | Op::Mul => 2,
        Op::Neg | Op::Sin | Op::Cos => 1,
    }
}

/// What expression emission needs to know about every instruction.
struct Ctx<'a> {
    p: &'a Program,
    mat: &'a [bool],
    chunk_of: &'a [usize],
    local: &'a [u32],
    slot: &'a [u32],
}

impl Ctx<'_> {
    /// The inlined multiplication `(a, b)` behind operand `o`, if any.
    fn inlined_mul(&self, o: Operand) -> Option<(Operand, Operand)> {
        match o {
            Operand::Reg(r) if !self.mat[r as usize] => {
                let i = self.p.instrs[r as usize];
                (i.op == Op::Mul).then_some((i.a, i.b))
            }
            _ => None,
        }
    }

    fn operand(&self, chunk: usize, o: Operand, out: &mut String) {
        match o {
            Operand::Const(v) => out.push_str(&lit(v)),
            Operand::Input(i) => {
                let _ = write!(out, "x[{i}]");
            }
            Operand::Reg(r) => {
                let r = r as usize;
                if self.mat[r] {
                    if self.slot[r] == u32::MAX {
                        debug_assert_eq!(self.chunk_of[r], chunk);
                        let _ = write!(out, "t{}", self.local[r]);
                    } else {
                        let _ = write!(out, "w[{}]", self.slot[r]);
                    }
                } else {
                    self.expr(chunk, r, false, out);
                }
            }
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

    fn expr(&self, chunk: usize, k: usize, top: bool, out: &mut String) {
        let i = self.p.instrs[k];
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
