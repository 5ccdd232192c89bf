//! The compiler stage: tracing the algorithms into a hash-consed IR
//! ([`ir`]), reverse and forward-over-reverse AD on it ([`ad`]), the compiled
//! functions and their layouts ([`functions`]), the task-space ones ([`task`]), and the dead-code-free
//! straight-line [`program::Program`] with its interpreter.

pub mod ad;
pub mod functions;
pub mod ir;
pub mod lane_program;
pub mod lanes;
pub mod program;
pub mod signature;
mod tangents;
pub mod task;
mod trace;
