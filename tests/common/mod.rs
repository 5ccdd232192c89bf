//! Shared helpers for the root package's integration tests: the workspace's
//! test kit (`rbdgen-testkit`: `Rng`, `fd_jacobian`, `rel_err`, repository
//! paths, the counting allocator, the second-order check's assertions) and
//! the Pinocchio fixtures' reader.
#![allow(dead_code, unused_imports)]

pub mod alloc;
pub mod fixtures;

pub use rbdgen_testkit::ddp_model;
pub use rbdgen_testkit::{Rng, fd_jacobian, rel_err, repo, root};
