//! [`LaneProgram`]: straight-line code over scalars and lane vectors cut
//! out of a [`Graph`] and its [`LaneGraph`] (the emitter's input), its
//! evaluation in `f64` (tests) and operation counts; [`LaneWidth`], the
//! generator's choice of lanes per vector.

use crate::compile::ir::{Graph, NodeId};
use crate::compile::lanes::{Elem, LaneGraph, MAX_W, VId, VNode};
use crate::compile::program::{Operand, Program};
use std::collections::HashMap;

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
    /// Eight where the compilation target has AVX-512F, four where it has
    /// AVX and FMA, scalar code elsewhere (measured on x86-64 without AVX:
    /// the array fallback is slower than scalar code): in a build script
    /// the target's features (`CARGO_CFG_TARGET_FEATURE`), elsewhere those
    /// this generator was compiled with.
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
                let has = |feature: &str| match std::env::var("CARGO_CFG_TARGET_FEATURE") {
                    Ok(list) => list.split(',').any(|f| f == feature),
                    Err(_) => match feature {
                        "avx512f" => cfg!(target_feature = "avx512f"),
                        "avx" => cfg!(target_feature = "avx"),
                        _ => cfg!(target_feature = "fma"),
                    },
                };
                if has("avx512f") {
                    Some(8)
                } else if has("avx") && has("fma") {
                    Some(4)
                } else {
                    None
                }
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
