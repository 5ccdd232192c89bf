//! A traced function, cut out of its graph: the nodes its outputs need (dead
//! code eliminated), in topological order, ready to be interpreted (the
//! generic backend) or emitted as Rust (the generator).

use crate::compile::ir::{Graph, Node, NodeId};
use std::collections::HashMap;
use std::fmt;

/// An operand of an instruction or an output.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Operand {
    /// A literal.
    Const(f64),
    /// Input slot.
    Input(u32),
    /// The result of instruction `k`.
    Reg(u32),
}

/// An operation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Op {
    /// `a + b`.
    Add,
    /// `a - b`.
    Sub,
    /// `a * b`.
    Mul,
    /// `-a`.
    Neg,
    /// `sin a`.
    Sin,
    /// `cos a`.
    Cos,
}

/// One instruction: `reg[k] = op(a, b)` (`b` unused by unary ops).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Instr {
    /// The operation.
    pub op: Op,
    /// First operand.
    pub a: Operand,
    /// Second operand (unary ops: a copy of `a`).
    pub b: Operand,
}

/// Operation counts of a program: the work the emitted code does.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OpCounts {
    /// Additions and subtractions.
    pub add: usize,
    /// Multiplications.
    pub mul: usize,
    /// Negations.
    pub neg: usize,
    /// Sines and cosines.
    pub trig: usize,
    /// Operations folded away while tracing ([`Graph::folded`]).
    pub folded: usize,
    /// Operations shared with an equal one while tracing ([`Graph::shared`]).
    pub shared: usize,
}

impl OpCounts {
    /// All operations.
    pub fn total(&self) -> usize {
        self.add + self.mul + self.neg + self.trig
    }
}

impl fmt::Display for OpCounts {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} ops ({} add/sub, {} mul, {} neg, {} sin/cos)",
            self.total(),
            self.add,
            self.mul,
            self.neg,
            self.trig
        )
    }
}

/// A straight-line program: `inputs` → instructions → `outputs`.
#[derive(Clone, Debug)]
pub struct Program {
    /// Number of input slots.
    pub n_inputs: usize,
    /// The instructions, operands before users.
    pub instrs: Vec<Instr>,
    /// The outputs.
    pub outputs: Vec<Operand>,
    /// Operations of the traced graph that folded away ([`Graph::folded`]).
    pub folded: usize,
    /// Operations of the traced graph that CSE shared ([`Graph::shared`]).
    pub shared: usize,
}

impl Program {
    /// Cuts the program computing `outputs` out of `g` (`n_inputs` input slots).
    pub fn extract(g: &Graph, n_inputs: usize, outputs: &[NodeId]) -> Program {
        let top = outputs.iter().map(|o| o.index() + 1).max().unwrap_or(0);
        let mut need = vec![false; top];
        for o in outputs {
            need[o.index()] = true;
        }
        for i in (0..top).rev() {
            if need[i] {
                for o in g.nodes[i].operands() {
                    need[o.index()] = true;
                }
            }
        }
        let mut map: HashMap<u32, Operand> = HashMap::new();
        let mut instrs = Vec::new();
        for (i, _) in need.iter().enumerate().filter(|(_, n)| **n) {
            let opd = |id: NodeId| map[&id.0];
            let operand = match g.nodes[i] {
                Node::Const(b) => Operand::Const(f64::from_bits(b)),
                Node::Input(k) => Operand::Input(k),
                n => {
                    let (op, a, b) = match n {
                        Node::Add(a, b) => (Op::Add, opd(a), opd(b)),
                        Node::Sub(a, b) => (Op::Sub, opd(a), opd(b)),
                        Node::Mul(a, b) => (Op::Mul, opd(a), opd(b)),
                        Node::Neg(a) => (Op::Neg, opd(a), opd(a)),
                        Node::Sin(a) => (Op::Sin, opd(a), opd(a)),
                        Node::Cos(a) => (Op::Cos, opd(a), opd(a)),
                        Node::Const(_) | Node::Input(_) => unreachable!(),
                    };
                    instrs.push(Instr { op, a, b });
                    Operand::Reg(instrs.len() as u32 - 1)
                }
            };
            map.insert(i as u32, operand);
        }
        let outputs = outputs.iter().map(|o| map[&o.0]).collect();
        Program {
            n_inputs,
            instrs,
            outputs,
            folded: g.folded,
            shared: g.shared,
        }
    }

    /// Operation counts.
    pub fn counts(&self) -> OpCounts {
        let mut c = OpCounts {
            folded: self.folded,
            shared: self.shared,
            ..OpCounts::default()
        };
        for i in &self.instrs {
            match i.op {
                Op::Add | Op::Sub => c.add += 1,
                Op::Mul => c.mul += 1,
                Op::Neg => c.neg += 1,
                Op::Sin | Op::Cos => c.trig += 1,
            }
        }
        c
    }

    /// A compact form for interpretation.
    pub fn compile(&self) -> Interpreter {
        // slots: [inputs | constants | registers]
        let mut consts: Vec<f64> = Vec::new();
        let mut const_slot: HashMap<u64, u32> = HashMap::new();
        let ni = self.n_inputs as u32;
        let mut nconst = 0u32;
        // first pass: collect constants
        let mut collect = |o: &Operand| {
            if let Operand::Const(x) = o {
                const_slot.entry(x.to_bits()).or_insert_with(|| {
                    consts.push(*x);
                    nconst += 1;
                    nconst - 1
                });
            }
        };
        for i in &self.instrs {
            collect(&i.a);
            collect(&i.b);
        }
        for o in &self.outputs {
            collect(o);
        }
        let base = ni + consts.len() as u32;
        let slot = |o: &Operand| match *o {
            Operand::Input(k) => k,
            Operand::Const(x) => ni + const_slot[&x.to_bits()],
            Operand::Reg(r) => base + r,
        };
        let code = self
            .instrs
            .iter()
            .map(|i| (i.op, slot(&i.a), slot(&i.b)))
            .collect();
        let outputs = self.outputs.iter().map(slot).collect();
        let mut slots = vec![0.0; base as usize + self.instrs.len()];
        slots[ni as usize..base as usize].copy_from_slice(&consts);
        Interpreter {
            n_inputs: self.n_inputs,
            base: base as usize,
            code,
            outputs,
            slots,
        }
    }
}

/// A program ready to run in `f64`, with its own slot buffer: running it
/// never allocates.
#[derive(Clone, Debug)]
pub struct Interpreter {
    n_inputs: usize,
    base: usize,
    code: Vec<(Op, u32, u32)>,
    outputs: Vec<u32>,
    slots: Vec<f64>,
}

impl Interpreter {
    /// Number of outputs.
    pub fn n_outputs(&self) -> usize {
        self.outputs.len()
    }

    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }

    /// Runs the program; `inputs` are the concatenated input vectors.
    ///
    /// # Panics
    /// If `inputs.len()` differs from the program's input count.
    pub fn run(&mut self, inputs: &[f64]) {
        assert_eq!(inputs.len(), self.n_inputs, "wrong number of inputs");
        self.slots[..self.n_inputs].copy_from_slice(inputs);
        let s = &mut self.slots;
        for (k, &(op, a, b)) in self.code.iter().enumerate() {
            let (x, y) = (s[a as usize], s[b as usize]);
            s[self.base + k] = match op {
                Op::Add => x + y,
                Op::Sub => x - y,
                Op::Mul => x * y,
                Op::Neg => -x,
                Op::Sin => x.sin(),
                Op::Cos => x.cos(),
            };
        }
    }

    /// Output `k` of the last run.
    #[inline]
    pub fn output(&self, k: usize) -> f64 {
        self.slots[self.outputs[k] as usize]
    }
}
