//! A behaviour defined only here, in a test: patrolling robots that shuttle between two waypoints
//! across an arena, crossing each other's paths. It runs through `Simulation` with the paper's
//! signals (a robot blocked by another emits a falling `I`, eq. 1 pushes its neighbours away), and
//! the test asserts what it achieves: every robot keeps patrolling, nobody overlaps, and the
//! repulsive signals are used.

use altruist_sim::model::{Activity, Candidate, Interaction, PersonalRule, TaskInfo, TaskSet, Vec2};
use altruist_sim::{
    Behaviour, Effects, Env, MapSpec, Moved, RobotsView, Scenario, Sensing, Simulation, SwarmMetrics, World,
};
use rand_pcg::Pcg32;

const PATROL: [TaskInfo; 1] =
    [TaskInfo { name: "patrol", survival: false, motion: true, personal: PersonalRule::Progress }];

#[derive(Clone, Copy, Debug)]
struct Tasks;

impl TaskSet for Tasks {
    type Perception = Vec2;
    fn tasks(&self) -> &[TaskInfo] {
        &PATROL
    }
    fn evaluate(&self, to_waypoint: &Vec2, out: &mut [Candidate]) {
        out[0] = Candidate {
            motion: true,
            triggered: true,
            intensity: 0.5,
            goal: to_waypoint.normalize_or_zero(),
            ..Default::default()
        };
    }
}

/// Shuttles between `waypoints`; a robot's state is the waypoint it heads for and its legs done.
#[derive(Clone, Copy, Debug)]
struct Patrol {
    waypoints: [Vec2; 2],
}

#[derive(Clone, Copy, Debug, PartialEq)]
struct Leg {
    target: usize,
    done: u32,
}

#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Totals {
    fewest_legs: u32,
    repulsive_signals_seen: u64,
}

impl Behaviour for Patrol {
    type Tasks = Tasks;
    type Candidates = [Candidate; 1];
    type State = Leg;
    type Scratch = ();
    type Metrics = Totals;
    type Tally = ();

    fn tasks(&self) -> &Tasks {
        &Tasks
    }
    fn start(&self, _: &Scenario, robot_id: altruist_sim::RobotId, _: &mut Pcg32) -> (Activity, Leg) {
        (Activity::Task(0), Leg { target: robot_id.index() % 2, done: 0 })
    }
    fn perceive(&self, _: &Env<'_>, robot: &Sensing<'_, Self>, _: &mut Pcg32, _: &mut ()) -> Vec2 {
        self.waypoints[robot.own.target] - robot.position
    }
    fn update(&self, _: &Env<'_>, robot: &Moved, leg: &mut Leg, _: &()) -> Effects {
        if robot.position.distance(self.waypoints[leg.target]) < 2.0 {
            *leg = Leg { target: 1 - leg.target, done: leg.done + 1 };
        }
        Effects::interaction(if robot.hindered { Interaction::Hindered } else { Interaction::None })
    }
    fn metrics(&self, _: &World, _: &SwarmMetrics, _: &(), robots: RobotsView<'_, Self>, t: &mut Totals) {
        t.fewest_legs = robots.own_states().iter().map(|l| l.done).min().unwrap_or(0);
        t.repulsive_signals_seen +=
            robots.states().iter().filter(|s| s.emitting && s.signal.is_repulsive()).count() as u64;
    }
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
    let patrol = Patrol { waypoints: [Vec2::new(4.0, 6.0), Vec2::new(36.0, 6.0)] };
    let mut sim = Simulation::with_behaviour(&arena(true), patrol).expect("builds");
    sim.run(2000, &mut ());
    let totals = *sim.metrics();
    // 32 cells a leg at 0.5 a step is about 64 steps unhindered: every robot does several legs.
    assert!(totals.fewest_legs >= 4, "{totals:?}");
    assert!(totals.repulsive_signals_seen > 0, "robots crossing head-on are hindered and signal it: {totals:?}");
    assert_eq!(sim.swarm_metrics().overlaps, 0);
    assert_eq!(sim.overlaps_now(), 0);
    // Silent robots still patrol, but never signal.
    let mut silent = Simulation::with_behaviour(&arena(false), patrol).expect("builds");
    silent.run(500, &mut ());
    assert_eq!(silent.metrics().repulsive_signals_seen, 0);
}
