//! A counting global allocator: counts allocations made by a thread while it
//! measures, so tests can check that evaluation code never allocates.
//!
//! A test binary installs it with [`count_allocations!`](crate::count_allocations)
//! (a library cannot choose a binary's allocator); [`allocations_in`]
//! panics when it is not installed rather than report zero.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The system allocator, counting the calling thread's allocations while
/// [`allocations_in`] measures.
pub struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static MEASURING: Cell<bool> = const { Cell::new(false) };
}

fn note_alloc() {
    if MEASURING.try_with(|m| m.get()).unwrap_or(false) {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note_alloc();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note_alloc();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note_alloc();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// Installs [`Counting`] as the test binary's global allocator (once per
/// binary, at any module level).
#[macro_export]
macro_rules! count_allocations {
    () => {
        #[global_allocator]
        static RBDGEN_TESTKIT_COUNTING: $crate::alloc::Counting = $crate::alloc::Counting;
    };
}

fn measure(f: impl FnOnce()) -> usize {
    let before = ALLOCS.load(Ordering::SeqCst);
    MEASURING.with(|m| m.set(true));
    f();
    MEASURING.with(|m| m.set(false));
    ALLOCS.load(Ordering::SeqCst) - before
}

/// Allocations made by this thread while running `f`. Panics unless
/// [`count_allocations!`](crate::count_allocations) installed the counter.
pub fn allocations_in(f: impl FnOnce()) -> usize {
    let probe = measure(|| drop(std::hint::black_box(Box::new(0u64))));
    assert!(
        probe >= 1,
        "the counting allocator is not installed: add `rbdgen_testkit::count_allocations!();`"
    );
    measure(f)
}
