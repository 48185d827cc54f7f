//! The aggregation example (`examples/aggregation.rs`), a behaviour written only against the public
//! API, runs through `Simulation` and does what it claims: with calls, robots gather in clusters
//! faster than by chance encounters alone.

#[path = "../examples/aggregation.rs"]
mod aggregation;

use aggregation::resting_after;

/// Early enough that chance encounters alone have not gathered everyone yet.
const STEPS: u64 = 600;

#[test]
fn calls_gather_the_robots_faster_than_chance_encounters() {
    let seeds = 1..=16;
    let with: Vec<u32> = seeds.clone().map(|seed| resting_after(STEPS, true, seed)).collect();
    let without: Vec<u32> = seeds.map(|seed| resting_after(STEPS, false, seed)).collect();
    let (w, s): (u32, u32) = (with.iter().sum(), without.iter().sum());
    eprintln!("resting after {STEPS} steps, with calls {with:?}, without {without:?}");
    // Measured under the literal readings (issue 12's defaults; at 300 steps and 4 seeds, the old
    // readings gave [39, 39, 38, 38] against [29, 33, 30, 33], the new ones [31, 38, 32, 28] against
    // [30, 19, 25, 34]): after 600 steps with calls 594 of 640 robot-seeds rest, without 511, and no
    // seed has fewer resting with calls.
    assert!(w > s + 40, "with calls {with:?} against without {without:?}");
    assert!(with.iter().zip(&without).all(|(a, b)| a >= b), "with calls {with:?} against without {without:?}");
}
