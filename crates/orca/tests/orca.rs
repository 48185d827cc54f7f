//! The `orca` robot type (ORCA by dodgy_2d, not in the paper): robots never overlap each other or
//! a wall in the corridor and the extractor world, two robots meeting head-on in open space pass
//! each other, and runs repeat to the bit.

use altruist_orca::{Orca, OrcaRobots};
use altruist_sim::model::{Activity, ExtractorTask, Features, Vec2};
use altruist_sim::{BaseSignal, BaseSpec, MapSpec, MineSpec, Scenario, Simulation, StartSpec};
use proptest::prelude::*;

const PURE: Features = Features { sliding: false, signals: false, altruism_goal: false, repulsion: false };
const HYBRID: Features = Features { sliding: false, signals: true, altruism_goal: true, repulsion: true };

/// Every robot's disc is clear of the walls and of every other robot's disc.
fn assert_apart(sim: &mut Simulation<OrcaRobots>) {
    let r = sim.scenario().robots.radius;
    let positions: Vec<Vec2> = (0..sim.scenario().robots.count).map(|i| sim.robots().position(i)).collect();
    for (i, p) in positions.iter().enumerate() {
        assert!(sim.world().raster.disc_is_free(*p, r), "robot {i} at {p} touches a wall at step {}", sim.step_count());
        for (j, q) in positions.iter().enumerate().skip(i + 1) {
            assert!(p.distance(*q) >= 2.0 * r - 1e-4, "robots {i} and {j} overlap at step {}", sim.step_count());
        }
    }
    assert_eq!(sim.overlaps_now(), 0);
    assert_eq!(sim.metrics().overlaps, 0);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 6, ..ProptestConfig::default() })]

    #[test]
    fn orca_robots_never_overlap_each_other_or_walls(seed in 0u64..1_000_000,
                                                      world in prop::sample::select(vec!["extractor", "corridor"]),
                                                      hybrid in any::<bool>()) {
        let mut s = Scenario::builtin(world).unwrap();
        s.seed = seed;
        s.features = if hybrid { HYBRID } else { PURE };
        let mut sim = Orca::simulation(&s).unwrap();
        for _ in 0..6 {
            sim.run(50, &mut ());
            assert_apart(&mut sim);
        }
    }
}

/// An open room 40 × 11 with a border wall; robot 0 at `(12, y0)` goes to a mine on the right,
/// robot 1 at `(28, y1)` carries a load back to the base on the left, both on straight lines.
fn head_on(y0: f32, y1: f32) -> Simulation<OrcaRobots> {
    let rows: Vec<String> = (0..11)
        .map(|r| (0..40).map(|c| if r == 0 || r == 10 || c == 0 || c == 39 { '#' } else { '.' }).collect::<String>())
        .collect();
    let mut s = Scenario::builtin("extractor").unwrap();
    s.world.map = MapSpec::Ascii { rows, cell_size: 1.0 };
    s.world.base_signal = BaseSignal::Beacon;
    s.world.base = BaseSpec { position: [3.0, 5.5], radius: 1.5 };
    s.world.mines = vec![MineSpec { position: [36.0, 5.5], radius: 2.0, volume: 1e6, max_rate: 100.0 }];
    s.world.start = StartSpec { position: [20.0, 5.5], radius: 15.0, positions: vec![[12.0, y0], [28.0, y1]] };
    s.robots.count = 2;
    s.robots.perception_range = 30.0;
    s.robots.energy_max = 1e9;
    s.robots.energy_per_step = 0.0;
    s.robots.energy_per_distance = 0.0;
    s.robots.load_max = 1000.0;
    s.features = PURE;
    let mut sim = Orca::simulation(&s).unwrap();
    let mut state = *sim.robots().state(0u32);
    state.activity = Activity::Task(ExtractorTask::MoveToMine.id());
    sim.set_robot_state(0u32, state);
    let mut state = *sim.robots().state(1u32);
    let mut own = *sim.robots().own(1u32);
    own.load = 1000.0;
    state.activity = Activity::Task(ExtractorTask::ReturnToBase.id());
    sim.set_robot_state(1u32, state);
    sim.set_robot_own(1u32, own);
    sim
}

#[test]
fn two_robots_head_on_in_open_space_pass_each_other() {
    // Exactly on one line, and slightly off it.
    for (y0, y1) in [(5.5, 5.5), (5.4, 5.6)] {
        let mut sim = head_on(y0, y1);
        let mut closest = f32::INFINITY;
        for _ in 0..120 {
            sim.step(&mut ());
            closest = closest.min(sim.robots().position(0u32).distance(sim.robots().position(1u32)));
            assert_apart(&mut sim);
        }
        let (a, b) = (sim.robots().position(0u32), sim.robots().position(1u32));
        assert!(a.x > 28.0 && b.x < 12.0, "they passed: robot 0 at {a}, robot 1 at {b} (from y {y0}, {y1})");
        // They did meet: at the crossing they were within two diameters of each other.
        assert!(closest < 4.0 * sim.scenario().robots.radius, "closest {closest}");
    }
}

#[test]
fn orca_runs_repeat_to_the_bit_serial_and_parallel() {
    let mut s = Scenario::builtin("extractor").unwrap();
    s.features = HYBRID;
    let run = |parallel: bool| {
        let mut sim = Orca::simulation(&s).unwrap();
        sim.set_parallel(parallel);
        sim.run(500, &mut ());
        let positions: Vec<[u32; 2]> = (0..s.robots.count)
            .map(|i| {
                let p = sim.robots().position(i);
                [p.x.to_bits(), p.y.to_bits()]
            })
            .collect();
        (positions, *sim.metrics())
    };
    let (a, b) = (run(false), run(true));
    assert_eq!(a, b);
    // Under the literal readings the first extraction comes between steps 300 and 400 here.
    assert!(a.1.extracted > 0.0, "ORCA robots found a mine within 500 steps: {:?}", a.1);
}

#[test]
fn the_orca_keys_are_scenario_keys_with_rvo2_defaults() {
    let s = Scenario::builtin("corridor").unwrap();
    let toml = s.to_toml_string();
    assert!(toml.contains("[orca]"), "{toml}");
    let back = Scenario::from_toml_str(&toml).unwrap();
    assert_eq!(back.orca, s.orca);
    assert_eq!(
        (s.orca.time_horizon, s.orca.obstacle_time_horizon, s.orca.neighbour_count, s.orca.neighbour_distance),
        (10.0, 10.0, 10, 15.0)
    );
    let bad = toml.replace("neighbour_distance = 15.0", "neighbour_distance = -1.0");
    let e = Scenario::from_toml_str(&bad).unwrap_err();
    assert!(e.message.contains("orca.neighbour_distance"), "{}", e.message);
}
