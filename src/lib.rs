//! rbdgen: a compiler for rigid-body dynamics derivatives.
pub mod eval;
