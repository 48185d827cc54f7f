//! Fig. 2b: in a one-lane corridor a blocked robot's dissatisfaction makes the robot that hinders
//! it move away, and the chain passes on until a robot can move.

use altruist_model::{Activity, ExtractorTask};
use altruist_sim::{BaseSpec, MapSpec, Scenario, Simulation, StartSpec};

/// A corridor one cell wide (robots are 0.9 across), 30 cells long, base at the right end.
fn lane(positions: Vec<[f32; 2]>) -> Scenario {
    let mut s = Scenario::builtin("extractor").unwrap();
    s.world.map =
        MapSpec::Ascii { rows: vec!["#".repeat(32), format!("#{}#", ".".repeat(30)), "#".repeat(32)], cell_size: 1.0 };
    s.world.base = BaseSpec { position: [30.5, 1.5], radius: 0.5 };
    s.world.mines.clear();
    s.robots.count = positions.len() as u32;
    s.world.start = StartSpec { position: [5.0, 1.5], radius: 5.0, positions };
    s
}

#[test]
fn the_hindered_robots_signal_moves_the_chain_in_front_of_it() {
    // A (robot 0) carries a full load home to the right; B and C stand in front of it.
    let s = lane(vec![[2.5, 1.5], [3.45, 1.5], [4.4, 1.5]]);
    let mut found_chain = 0;
    for seed in 1..=8 {
        let mut s = s.clone();
        s.seed = seed;
        let mut sim = Simulation::new(&s).unwrap();
        let mut a = *sim.robots().state(0);
        let mut a_own = *sim.robots().own(0);
        a_own.load = 1.0;
        a.activity = Activity::Task(ExtractorTask::ReturnToBase.id());
        sim.set_robot_state(0, a);
        sim.set_robot_own(0, a_own);
        let (mut b_followed_a, mut c_followed_b) = (None, None);
        for _ in 0..60 {
            sim.step(&mut ());
            let robots = sim.robots();
            let st = |i: u32| robots.state(i);
            let v = |i: u32| st(i).velocity.x;
            if st(1).activity == Activity::Altruism && st(1).followed.map(|f| f.source) == Some(0) && v(1) >= 0.0 {
                b_followed_a.get_or_insert(sim.step_count());
            }
            if st(2).activity == Activity::Altruism && st(2).followed.map(|f| f.source) == Some(1) {
                assert!(v(2) >= 0.0, "C moves away from B, never toward it");
                c_followed_b.get_or_insert(sim.step_count());
            }
        }
        if let (Some(b), Some(c)) = (b_followed_a, c_followed_b) {
            // B answers A's repulsion before C answers B's: the dissatisfaction is passed on.
            assert!(b <= c, "seed {seed}: B at {b}, C at {c}");
            found_chain += 1;
        }
        assert_eq!(sim.overlaps_now(), 0);
        assert_eq!(sim.metrics().overlaps, 0);
        assert!(sim.robots().position(0).x > 2.5, "A made progress");
    }
    assert!(found_chain >= 4, "the chain formed in {found_chain} of 8 seeds");
}

#[test]
fn a_blocked_robot_emits_a_falling_signal() {
    // A explores straight to the right (no turning); B stands against a wall right in front of it.
    let mut s = lane(vec![[2.5, 1.5], [3.45, 1.5]]);
    s.world.map = MapSpec::Ascii {
        rows: vec!["#".repeat(32), format!("#...{}", "#".repeat(28)), "#".repeat(32)],
        cell_size: 1.0,
    };
    s.world.base = BaseSpec { position: [1.5, 1.5], radius: 0.5 };
    s.extractor.explore_turn = 0.0;
    let mut sim = Simulation::new(&s).unwrap();
    let mut a = *sim.robots().own(0);
    a.heading = glam::Vec2::X;
    sim.set_robot_own(0, a);
    sim.step(&mut ());
    let a = *sim.robots().state(0);
    assert_eq!(a.activity, Activity::Task(ExtractorTask::Explore.id()));
    assert_eq!(sim.robots().position(0).x, 2.5, "A is blocked by B");
    assert!(a.emitting, "hindered: I is emitted");
    // I ← I − K'(1 + I) from 0 with K' = 0.2: −0.2, a falling (repulsive) signal.
    assert!((a.signal.intensity + 0.2).abs() < 1e-6, "{:?}", a.signal);
    assert!(a.signal.is_repulsive());
    // Explore is an "other moving task": P ← P − K(1 + P) = −0.2 when it cannot move.
    assert!((a.personal + 0.2).abs() < 1e-6, "{}", a.personal);
}
