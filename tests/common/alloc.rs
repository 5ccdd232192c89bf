//! The counting allocator (`rbdgen_testkit::alloc`) installed in every root
//! test binary that shares these helpers.

rbdgen_testkit::count_allocations!();

pub use rbdgen_testkit::alloc::allocations_in;
