//! The gait tests' shared helpers: the workspace's test kit
//! (`rbdgen-testkit`, its counting allocator installed in every binary that
//! declares `mod common;`) and the short ANYmal problems of [`fixtures`].
#![allow(dead_code, unused_imports)]

pub mod fixtures;

pub use rbdgen_testkit::*;

rbdgen_testkit::count_allocations!();
