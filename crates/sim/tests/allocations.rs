//! "No allocation in the step loop": after a warm-up, a step of the paper's robots allocates
//! nothing, on one thread, on both physics, in the open field and in the corridor. Counted by a
//! global allocator of this test binary, which holds this one test so that nothing else
//! allocates meanwhile.

#![allow(unsafe_code)] // the counting global allocator of this test binary

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

use altruist_sim::{PhysicsKind, Scenario, Simulation};

/// The system allocator, counting the allocations and reallocations it is asked for.
struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);
static TRACE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
thread_local! { static IN: std::cell::Cell<bool> = const { std::cell::Cell::new(false) }; }
fn trace() {
    if TRACE.load(Ordering::Relaxed) && !IN.with(|c| c.replace(true)) {
        TRACE.store(false, Ordering::Relaxed);
        eprintln!("ALLOC {}", std::backtrace::Backtrace::force_capture());
        TRACE.store(true, Ordering::Relaxed);
        IN.with(|c| c.set(false));
    }
}

// SAFETY: every call is forwarded to `System` unchanged; the counter has no effect on memory.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        trace();
        // SAFETY: the caller's contract for `alloc`, passed on.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: the caller's contract for `dealloc`, passed on.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: the caller's contract for `alloc_zeroed`, passed on.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        trace();
        // SAFETY: the caller's contract for `realloc`, passed on.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by `steps` steps of `scenario` on one thread, after `warm_up` steps.
fn allocations_in_steps(scenario: &Scenario, warm_up: u64, steps: u64) -> u64 {
    let mut sim = Simulation::new(scenario).unwrap();
    sim.set_parallel(false);
    for _ in 0..warm_up {
        sim.step(&mut ());
    }
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    TRACE.store(true, Ordering::Relaxed);
    for _ in 0..steps {
        sim.step(&mut ());
    }
    TRACE.store(false, Ordering::Relaxed);
    ALLOCATIONS.load(Ordering::Relaxed) - before
}

#[test]
fn a_step_of_the_papers_robots_allocates_nothing_after_a_warm_up() {
    // rayon's pool starts its threads, and each its work-stealing state, on first use: once, not
    // in a step. Have them do so before anything is counted.
    for _ in 0..3 {
        rayon::broadcast(|_| ());
    }
    let extractor = Scenario::builtin("extractor").unwrap();
    let mut pixel = extractor.clone();
    pixel.world.physics = PhysicsKind::Pixel;
    let corridor = Scenario::builtin("corridor").unwrap();
    let mut corridor_continuous = corridor.clone();
    corridor_continuous.world.physics = PhysicsKind::Continuous;
    for (name, scenario) in [
        ("extractor", &extractor),
        ("extractor, pixel", &pixel),
        ("corridor (pixel)", &corridor),
        ("corridor, continuous", &corridor_continuous),
    ] {
        // The warm-up spans a re-sort of the robots in memory (every 16 steps by default), so
        // the measured steps include one.
        let allocations = allocations_in_steps(scenario, 40, 200);
        assert_eq!(allocations, 0, "{name}: {allocations} allocations in 200 steps");
    }
    // The counter counts: building a simulation allocates.
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    let _sim = Simulation::new(&extractor).unwrap();
    assert!(ALLOCATIONS.load(Ordering::Relaxed) > before);
}
