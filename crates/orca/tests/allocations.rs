//! ORCA's step allocates only inside dodgy_2d: the neighbours and walls this crate hands it sit in
//! stack buffers, but `Agent::compute_avoiding_velocity` (dodgy_2d 0.5.5) collects its constraint
//! lines into new vectors at every call (its lib.rs and obstacles.rs), which no argument avoids.
//! Counted by a global allocator of this test binary, which holds this one test.

#![allow(unsafe_code)] // the counting global allocator of this test binary

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

use altruist_orca::Orca;
use altruist_sim::{PhysicsKind, Scenario};

/// The system allocator, counting the allocations and reallocations it is asked for.
struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

// SAFETY: every call is forwarded to `System` unchanged; the counter has no effect on memory.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: the caller's contract for `alloc`, passed on.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract for `dealloc`, passed on.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: the caller's contract for `realloc`, passed on.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn orca_allocates_about_what_dodgy_2d_allocates_and_no_more() {
    // The extractor on discs, one thread, 100 steps after 40. With this crate's own vectors (the
    // neighbours found, the nearest kept, dodgy_2d's agents, the walls near, its obstacles) it was
    // 9.34 allocations a robot-step; dodgy_2d's own come to 2.36 here.
    let mut scenario = Scenario::builtin("extractor").unwrap();
    scenario.world.physics = PhysicsKind::Continuous;
    let mut sim = Orca::simulation(&scenario).unwrap();
    sim.set_parallel(false);
    for _ in 0..40 {
        sim.step(&mut ());
    }
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    for _ in 0..100 {
        sim.step(&mut ());
    }
    let per_robot_step = (ALLOCATIONS.load(Ordering::Relaxed) - before) as f64 / (100.0 * scenario.robots.count as f64);
    assert!(per_robot_step > 0.5, "dodgy_2d allocates at every call: {per_robot_step:.2} a robot-step counted");
    assert!(per_robot_step < 3.0, "{per_robot_step:.2} allocations a robot-step");
}
