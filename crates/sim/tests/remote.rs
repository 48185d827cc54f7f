//! Robots deciding away from the world (`step/remote.rs`) give the in-process run to the bit: a
//! world stepped with the commands of one `RemoteRobot` per robot, each hearing only the signals
//! of the cells it would subscribe to, against `Simulation::step`, compared at every step.

use altruist_sim::step::remote::{Command, RemoteError, RemoteRobot, RobotReport, SignalReport};
use altruist_sim::{Extractor, ExtractorState, PhysicsKind, Scenario, Simulation, builtin_raster};

/// Every robot's position (bits), state and own state, by id, as text that tells `-0.0` from `0.0`.
fn snapshot(sim: &Simulation<Extractor>) -> Vec<String> {
    let robots = sim.robots();
    (0..robots.len() as u32)
        .map(|id| {
            let p = robots.position(id);
            format!("{id} {:08x} {:08x} {:?} {:?}", p.x.to_bits(), p.y.to_bits(), robots.state(id), robots.own(id))
        })
        .collect()
}

/// The signals robot `me` hears: those published in the cells it subscribes to.
fn heard(robot: &RemoteRobot<Extractor>, me: &RobotReport<ExtractorState>, all: &[SignalReport]) -> Vec<SignalReport> {
    let cells = robot.cells_heard(me.position);
    all.iter().filter(|s| cells.contains(&robot.cell_of(s.position))).copied().collect()
}

/// Steps `scenario` both ways for `steps` steps; returns how many signals the robots heard in all
/// and how many were published (each robot's to every robot).
fn lock_step_equals_in_process(name: &str, scenario: &Scenario, steps: u64) -> (usize, usize) {
    let mut alone = Simulation::new(scenario).expect("builds");
    let mut world = Simulation::new(scenario).expect("builds");
    let raster = builtin_raster(&scenario.world.map).expect("map").expect("built in");
    let n = scenario.robots.count as usize;
    let mut robots: Vec<RemoteRobot<Extractor>> =
        (0..n).map(|_| RemoteRobot::new(scenario, raster.clone(), Extractor::new(scenario)).expect("robot")).collect();
    let (mut heard_total, mut published_total) = (0, 0);
    for step in 0..steps {
        alone.step(&mut ());
        let (reports, mines) = world.begin_remote_step().expect("begins");
        let signals: Vec<SignalReport> = reports.iter().map(SignalReport::of).collect();
        let commands: Vec<Command<_>> = reports
            .iter()
            .map(|me| {
                let robot = &mut robots[me.robot_id as usize];
                let mine = heard(robot, me, &signals);
                heard_total += mine.len();
                robot.decide(me, &mine, &mines)
            })
            .collect();
        published_total += n * n;
        world.finish_remote_step(&commands, &mut ()).expect("every robot commanded");
        assert_eq!(snapshot(&alone), snapshot(&world), "{name}: robots differ after step {}", step + 1);
        assert_eq!(alone.metrics(), world.metrics(), "{name}: totals differ after step {}", step + 1);
    }
    (heard_total, published_total)
}

#[test]
fn thirty_robots_deciding_apart_give_the_in_process_run_to_the_bit() {
    let mut extractor = Scenario::builtin("extractor").expect("built in");
    extractor.set_robot_count(30);
    let (heard, published) = lock_step_equals_in_process("extractor", &extractor, 500);
    // Each robot hears its cells, not the swarm.
    assert!(heard < published / 2, "heard {heard} of {published}");
    assert!(heard > 0);
}

#[test]
fn the_pixel_corridor_and_the_continuous_one_deciding_apart_give_the_in_process_runs() {
    let corridor = Scenario::builtin("corridor").expect("built in");
    lock_step_equals_in_process("corridor", &corridor, 300);
    let continuous = altruist_sim::scenario::corridor_on(PhysicsKind::Continuous);
    lock_step_equals_in_process("corridor-continuous", &continuous, 300);
    let mut pixel = Scenario::builtin("extractor").expect("built in");
    pixel.world.physics = PhysicsKind::Pixel;
    pixel.set_robot_count(20);
    lock_step_equals_in_process("extractor-pixel", &pixel, 200);
}

/// The run is the same only with every signal in range: a robot that misses its neighbours'
/// signals (here: it hears none) decides otherwise at some step of a crowded corridor.
#[test]
fn a_robot_that_hears_nothing_decides_otherwise() {
    let scenario = Scenario::builtin("corridor").expect("built in");
    let mut world = Simulation::new(&scenario).expect("builds");
    let raster = builtin_raster(&scenario.world.map).expect("map").expect("built in");
    let mut robot = RemoteRobot::new(&scenario, raster, Extractor::new(&scenario)).expect("robot");
    let mut differed = false;
    for _ in 0..200 {
        let (reports, mines) = world.begin_remote_step().expect("begins");
        let signals: Vec<SignalReport> = reports.iter().map(SignalReport::of).collect();
        let commands: Vec<_> =
            reports.iter().map(|me| robot.decide(me, &heard(&robot, me, &signals), &mines)).collect();
        differed |= reports.iter().zip(&commands).any(|(me, c)| robot.decide(me, &[], &mines) != *c);
        world.finish_remote_step(&commands, &mut ()).expect("steps");
    }
    assert!(differed, "the signals never changed a decision: the test would not see a lost one");
}

#[test]
fn a_missing_doubled_or_stale_command_is_refused_and_changes_nothing() {
    let mut scenario = Scenario::builtin("extractor").expect("built in");
    scenario.set_robot_count(5);
    let mut world = Simulation::new(&scenario).expect("builds");
    let raster = builtin_raster(&scenario.world.map).expect("map").expect("built in");
    let mut robot = RemoteRobot::new(&scenario, raster, Extractor::new(&scenario)).expect("robot");
    assert_eq!(world.finish_remote_step(&[], &mut ()), Err(RemoteError::NotBegun));
    let (reports, mines) = world.begin_remote_step().expect("begins");
    let signals: Vec<SignalReport> = reports.iter().map(SignalReport::of).collect();
    let commands: Vec<_> = reports.iter().map(|me| robot.decide(me, &signals, &mines)).collect();
    let before = snapshot(&world);
    let missing = commands[1].robot_id;
    let without: Vec<_> = commands.iter().filter(|c| c.robot_id != missing).copied().collect();
    assert_eq!(world.finish_remote_step(&without, &mut ()), Err(RemoteError::Missing { robot: missing, step: 0 }));
    let mut doubled = commands.clone();
    doubled.push(commands[0]);
    assert_eq!(
        world.finish_remote_step(&doubled, &mut ()),
        Err(RemoteError::Unexpected { robot: commands[0].robot_id })
    );
    let mut stale = commands.clone();
    stale[2].step = 7;
    assert!(matches!(world.finish_remote_step(&stale, &mut ()), Err(RemoteError::WrongStep { got: 7, want: 0, .. })));
    assert_eq!(before, snapshot(&world));
    assert_eq!(world.step_count(), 0);
    world.finish_remote_step(&commands, &mut ()).expect("the whole set steps");
    assert_eq!(world.step_count(), 1);
}
