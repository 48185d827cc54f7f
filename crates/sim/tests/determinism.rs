//! The same seed and parameters give the same run to the bit, whatever the threads; another seed
//! gives another run.

use altruist_sim::{Scenario, Simulation};

mod common;
use common::bits;

fn run(scenario: &Scenario, steps: u64, parallel: bool) -> Vec<Vec<u64>> {
    run_sensing(scenario, steps, parallel, true)
}

/// [`run`], sensing eight robots at a time in SIMD lanes (`lanes`) or each robot alone.
fn run_sensing(scenario: &Scenario, steps: u64, parallel: bool, lanes: bool) -> Vec<Vec<u64>> {
    let mut sim = Simulation::new(scenario).unwrap();
    sim.set_parallel(parallel);
    sim.set_sensing_in_lanes(lanes);
    let mut trace = Vec::new();
    for _ in 0..steps {
        sim.step(&mut ());
        let mut b = bits(&sim.frame());
        // The architecture's totals (tallied in the update, on the threads when parallel).
        let w = sim.swarm_metrics();
        b.extend([w.mean_personal.to_bits(), w.mean_interactive.to_bits(), w.emitting as u64, w.altruists as u64]);
        trace.push(b);
    }
    trace
}

#[test]
fn same_seed_same_run_to_the_bit() {
    let s = Scenario::builtin("extractor").unwrap();
    assert_eq!(run(&s, 300, false), run(&s, 300, false));
}

#[test]
fn another_seed_another_run() {
    let s = Scenario::builtin("extractor").unwrap();
    let t = Scenario { seed: 2, ..s.clone() };
    assert_ne!(run(&s, 50, false).last(), run(&t, 50, false).last());
}

#[test]
fn parallel_step_equals_serial_step_to_the_bit() {
    let mut s = Scenario::builtin("extractor-large").unwrap();
    s.set_robot_count(6000);
    let serial = run(&s, 40, false);
    let parallel = run(&s, 40, true);
    assert_eq!(serial.len(), parallel.len());
    for (k, (a, b)) in serial.iter().zip(&parallel).enumerate() {
        assert!(a == b, "step {} differs", k + 1);
    }
    // And with an explicit pool of another size.
    let pool = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap();
    let three = pool.install(|| run(&s, 40, true));
    assert!(three == serial);
}

#[test]
fn sensing_in_lanes_equals_each_robot_sensed_alone_to_the_bit() {
    use altruist_sim::{PhysicsKind, RobotReaction, WallReaction};
    let extractor = Scenario::builtin("extractor").unwrap();
    // Every explore heading a reaction (drawn robot by robot, taken into the lanes), the ties by
    // id (no draw before the turn), no signals (the lanes' scan not used).
    let mut reacting = extractor.clone();
    reacting.robots.wall_reaction = WallReaction::Reflect;
    reacting.robots.robot_reaction = RobotReaction::NewHeading;
    reacting.model.ties = altruist_sim::model::Ties::LowestId;
    let mut silent = extractor.clone();
    silent.features.signals = false;
    let mut large = Scenario::builtin("extractor-large").unwrap();
    large.set_robot_count(3000);
    let corridor = Scenario::builtin("corridor").unwrap();
    let mut corridor_pixel = corridor.clone();
    corridor_pixel.world.physics = PhysicsKind::Pixel;
    // Lines 7 and 8 off (no sliding, no repulsion): the lanes compute line 9 and the speed's
    // clamp too, with the signals and lines 4–6 on, on discs and on pixels (priorities drawn).
    let mut unslid = extractor.clone();
    (unslid.features.sliding, unslid.features.repulsion) = (false, false);
    let mut corridor_unslid = corridor_pixel.clone();
    corridor_unslid.features.sliding = false;
    corridor_unslid.features.repulsion = false;
    for (name, s, steps) in [
        ("extractor", &extractor, 1500),
        ("reacting", &reacting, 600),
        ("silent", &silent, 300),
        ("extractor-large-3000", &large, 60),
        ("corridor", &corridor, 400),
        ("corridor-pixel", &corridor_pixel, 300),
        ("unslid", &unslid, 1000),
        ("corridor-pixel-unslid", &corridor_unslid, 300),
    ] {
        let alone = run_sensing(s, steps, false, false);
        for parallel in [false, true] {
            let lanes = run_sensing(s, steps, parallel, true);
            for (k, (a, b)) in alone.iter().zip(&lanes).enumerate() {
                assert!(a == b, "{name}, parallel {parallel}: step {} differs", k + 1);
            }
        }
        // The run did something the lanes decide: robots left the start task.
        let last = alone.last().unwrap();
        assert_ne!(last, &alone[0], "{name} stood still");
    }
}

#[test]
fn the_parallel_grid_rebuild_changes_no_bit_of_a_large_run() {
    // 66,000 robots: above the banded parallel rebuild's threshold (65,536); step 0 re-sorts the
    // robots, so both rebuild paths and the permutation run. Serial, the default pool and 3 threads.
    let mut s = Scenario::builtin("extractor-large").unwrap();
    s.set_robot_count(66_000);
    let serial = run(&s, 3, false);
    assert!(run(&s, 3, true) == serial);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(3).build().unwrap();
    assert!(pool.install(|| run(&s, 3, true)) == serial);
}
