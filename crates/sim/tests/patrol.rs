//! A robot defined only here, in a test, on the narrow seam (`Robot`): patrolling robots that
//! shuttle between two waypoints across an arena, crossing each other's paths. It runs through `Simulation` with the paper's
//! signals (a robot blocked by another emits a falling `I`, eq. 1 pushes its neighbours away), and
//! the test asserts what it achieves: every robot keeps patrolling, nobody overlaps, and the
//! repulsive signals are used.

use altruist_sim::model::{Activity, Candidate, Interaction, PersonalRule, TaskInfo, TaskSet, Vec2};
use altruist_sim::{MapSpec, Moved, Robot, RobotId, Scenario, Sensing, Simulation, StepRng};

/// Shuttles between `waypoints`, heading for the one it has not reached last.
#[derive(Clone, Copy, Debug)]
struct Patrol {
    waypoints: [Vec2; 2],
}

impl TaskSet for Patrol {
    type Perception = Vec2; // to the waypoint
    fn tasks(&self) -> &[TaskInfo] {
        const TASKS: &[TaskInfo] = &[TaskInfo::motion("patrol", PersonalRule::Progress)];
        TASKS
    }
    fn evaluate(&self, to_waypoint: &Vec2, out: &mut [Candidate]) {
        out[0] = Candidate::motion(0, true, 0.5, to_waypoint.normalize_or_zero());
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Leg {
    target: usize,
    done: u32,
}

impl Robot for Patrol {
    type State = Leg; // the waypoint it heads for, and the legs it has done
    fn start(&self, robot_id: RobotId, _: &mut StepRng) -> (Activity, Leg) {
        (Activity::Task(0), Leg { target: robot_id.index() % 2, done: 0 })
    }
    fn perceive(&self, robot: &Sensing<'_, Self::State>, _: &mut StepRng, _: &mut Leg) -> Vec2 {
        self.waypoints[robot.own.target] - robot.position
    }
    fn update(&self, moved: &Moved, leg: &mut Leg) -> Interaction {
        if moved.position.distance(self.waypoints[leg.target]) < 2.0 {
            *leg = Leg { target: 1 - leg.target, done: leg.done + 1 };
        }
        if moved.hindered { Interaction::Hindered } else { Interaction::None }
    }
}

/// Runs `steps` steps; the fewest legs any robot did, and the repulsive signals emitted, summed
/// over the robots and the steps.
fn patrol(sim: &mut Simulation<Patrol>, steps: u64) -> (u32, u64) {
    let mut repulsive = 0;
    for _ in 0..steps {
        sim.step(&mut ());
        repulsive += sim.robots().states().iter().filter(|s| s.emitting && s.signal.is_repulsive()).count() as u64;
    }
    (sim.robots().own_states().iter().map(|leg| leg.done).min().unwrap_or(0), repulsive)
}

fn arena(signals: bool) -> Scenario {
    let mut s = Scenario::builtin("extractor").expect("built in");
    let row = |c: char| format!("#{}#", c.to_string().repeat(38));
    let mut rows = vec![row('#')];
    rows.extend((0..10).map(|_| row('.')));
    rows.push(row('#'));
    s.world.map = MapSpec::Ascii { rows, cell_size: 1.0 };
    s.world.mines.clear();
    s.world.base.position = [2.0, 2.0];
    s.world.start.position = [20.0, 6.0];
    s.world.start.radius = 5.0;
    s.robots.count = 16;
    s.features.signals = signals;
    s
}

#[test]
fn patrolling_robots_of_a_test_file_run_through_the_simulation_with_signals() {
    let robot = Patrol { waypoints: [Vec2::new(4.0, 6.0), Vec2::new(36.0, 6.0)] };
    let mut sim = Simulation::with_behaviour(&arena(true), robot).expect("builds");
    let (fewest_legs, repulsive_signals) = patrol(&mut sim, 2000);
    // 32 cells a leg at 0.5 a step is about 64 steps unhindered: every robot does several legs.
    assert!(fewest_legs >= 4, "fewest legs {fewest_legs}");
    assert!(repulsive_signals > 0, "robots crossing head-on are hindered and signal it");
    assert_eq!(sim.swarm_metrics().overlaps, 0);
    assert_eq!(sim.overlaps_now(), 0);
    // Silent robots still patrol, but never signal.
    let mut silent = Simulation::with_behaviour(&arena(false), robot).expect("builds");
    assert_eq!(patrol(&mut silent, 500).1, 0);
}

#[test]
fn a_robot_that_lists_more_tasks_than_the_seam_holds_is_refused() {
    #[derive(Clone, Copy, Debug)]
    struct Many;
    const TASKS: [TaskInfo; 17] =
        [TaskInfo { name: "t", survival: false, motion: false, personal: PersonalRule::Static }; 17];
    impl TaskSet for Many {
        type Perception = ();
        fn tasks(&self) -> &[TaskInfo] {
            &TASKS
        }
        fn evaluate(&self, _: &(), _: &mut [Candidate]) {}
    }
    impl Robot for Many {
        type State = ();
        fn start(&self, _: RobotId, _: &mut StepRng) -> (Activity, ()) {
            (Activity::Idle, ())
        }
        fn perceive(&self, _: &Sensing<'_, Self::State>, _: &mut StepRng, _: &mut ()) {}
        fn update(&self, _: &Moved, _: &mut ()) -> Interaction {
            Interaction::None
        }
    }
    let Err(err) = Simulation::with_behaviour(&arena(true), Many) else { panic!("17 tasks must be refused") };
    assert_eq!(err.to_string(), "the behaviour lists 17 primitive behaviours; its candidate buffer holds 16");
}
