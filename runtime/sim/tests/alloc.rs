//! No allocation inside a step: a drop with a touchdown, PD control through
//! `step_policy`, sensor noise, a scheduled push, watched frames and the
//! log, all counted by a global allocator.

mod common;

use common::*;
use rbdgen_sim::{EventKind, Plant, PlantOptions, Push, SensorNoise};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static MEASURING: Cell<bool> = const { Cell::new(false) };
}

fn note() {
    if MEASURING.try_with(|m| m.get()).unwrap_or(false) {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations_in(f: impl FnOnce()) -> usize {
    let before = ALLOCS.load(Ordering::SeqCst);
    MEASURING.with(|m| m.set(true));
    f();
    MEASURING.with(|m| m.set(false));
    ALLOCS.load(Ordering::SeqCst) - before
}

#[test]
fn no_step_allocates() {
    let mut robot = quadruped(true);
    let options = PlantOptions {
        noise: Some(SensorNoise::uniform(7, 1e-4, 1e-3, 3)),
        pushes: vec![Push {
            time: 0.3,
            dv: [0.2, 0.0, 0.0],
        }],
        ..drop_options(&mut robot, 0.05)
    };
    let policy = stand_policy(&robot);
    let mut plant = Plant::new(robot, &stand_pose(), &[0.0; 7], options).unwrap();
    plant.watch_frames(None).unwrap();
    let n = allocations_in(|| {
        plant.advance(&policy, 0.5).unwrap();
    });
    assert_eq!(n, 0, "{n} allocations in 500 steps");
    let kinds: Vec<_> = plant.events().iter().map(|e| e.kind).collect();
    assert!(
        kinds
            .iter()
            .any(|k| matches!(k, EventKind::Touchdown { .. }))
    );
    assert!(kinds.iter().any(|k| matches!(k, EventKind::Push { .. })));
    assert_eq!(plant.log().len(), 500);
}
