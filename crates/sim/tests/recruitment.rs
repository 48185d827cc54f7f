//! Fig. 2a: a robot loading at a mine calls, an idle robot within signal range follows the call
//! and relays a weaker one (`I = I_p / 2`), which recruits a robot further away.

use altruist_model::{Activity, ExtractorTask};
use altruist_sim::{BaseSpec, MapSpec, MineSpec, Scenario, Simulation, StartSpec};

fn open_field(positions: Vec<[f32; 2]>) -> Scenario {
    let mut s = Scenario::builtin("extractor").unwrap();
    s.world.map = MapSpec::Ascii { rows: vec![".".repeat(40); 12], cell_size: 1.0 };
    s.world.base = BaseSpec { position: [38.5, 6.0], radius: 1.0 };
    s.world.mines = vec![MineSpec { position: [4.0, 6.0], radius: 1.0, volume: 100.0, max_rate: 1.0 }];
    s.robots.count = positions.len() as u32;
    s.robots.load_max = 10.0;
    s.world.start = StartSpec { position: [20.0, 6.0], radius: 20.0, positions };
    s
}

#[test]
fn idle_robot_in_range_of_a_loader_follows_and_relays_a_weaker_call() {
    // Robot 0 sits on the mine; robot 1 is 7 units east: beyond perception (5 + mine radius 1) but
    // within signal range (8); robot 2 is 11 units east, beyond the loader's signal.
    let s = open_field(vec![[4.0, 6.0], [11.0, 6.0], [15.0, 6.0]]);
    let mut sim = Simulation::new(&s).unwrap();
    let load = Activity::Task(ExtractorTask::LoadContainer.id());
    let mut followed_at = None;
    let mut relayed_at = None;
    for _ in 0..30 {
        let before = sim.frame();
        sim.step(&mut ());
        let f = sim.frame();
        assert_eq!(f.robots[0].activity, load, "the robot on the mine loads");
        let r1 = f.robots[1];
        if r1.activity == Activity::Altruism && followed_at.is_none() {
            followed_at = Some(f.step);
            assert!(r1.velocity.x < 0.0, "robot 1 moves toward the loader: {:?}", r1.velocity);
            assert!(r1.emitting, "a recruited robot emits");
            // I = I_p / 2, with I_p the loader's signal as robot 1 perceived it at the step's start.
            let call = before.robots[0].signal.intensity;
            assert!((r1.signal.intensity - call / 2.0).abs() < 1e-6, "{} vs {call}/2", r1.signal.intensity);
        }
        if f.robots[2].activity == Activity::Altruism && relayed_at.is_none() {
            relayed_at = Some(f.step);
            assert!(f.robots[2].velocity.x < 0.0, "robot 2 follows the relay toward the mine");
            assert!(f.robots[2].signal.intensity < f.robots[1].signal.intensity, "the relay weakens");
        }
    }
    let followed_at = followed_at.expect("robot 1 was recruited");
    let relayed_at = relayed_at.expect("robot 2 was recruited by the relay");
    assert!(relayed_at > followed_at, "the call propagates: {followed_at} then {relayed_at}");
    // The loader's call rose: I ← I + K'(1 − I) from 0, ten steps at K' = 0.2 give 1 − 0.8^n.
    let f = sim.frame();
    assert!((f.robots[0].signal.intensity - (1.0 - 0.8f32.powi(30))).abs() < 1e-4);
}

#[test]
fn without_signals_nobody_is_recruited() {
    let mut s = open_field(vec![[4.0, 6.0], [11.0, 6.0]]);
    s.features.signals = false;
    let mut sim = Simulation::new(&s).unwrap();
    for _ in 0..30 {
        sim.step(&mut ());
        assert_ne!(sim.frame().robots[1].activity, Activity::Altruism);
        assert!(!sim.frame().robots[0].emitting);
    }
}
