//! Aggregation, a behaviour of one's own on `altruist_sim::Simulation` in under 150 lines: robots
//! wander; a robot with two others close by rests there and its `I` rises (§4.1's rule for a
//! satisfying place), so it calls; wanderers that hear a call answer it through Algorithm 1's
//! altruism (line 6) and walk to the caller, where they rest too. (Wanderers never signal that
//! they are hindered: a repulsive signal would make resting robots flee, and scatter the clusters.)
//!
//! `cargo run --release --example aggregation -- [STEPS] [signals|silent]`

use altruist_sim::model::{Activity, Candidate, Interaction, PersonalRule, TaskInfo, TaskSet, Vec2};
use altruist_sim::{
    Behaviour, Effects, Env, MapSpec, Moved, RobotsView, Scenario, Sensing, Simulation, SwarmMetrics, World,
};
use rand::RngExt;
use rand_pcg::Pcg32;
use std::f32::consts::PI;

const WANDER: u8 = 0;
const REST: u8 = 1;
const TASKS: [TaskInfo; 2] = [
    TaskInfo { name: "wander", survival: false, motion: true, personal: PersonalRule::Relaxation },
    TaskInfo { name: "rest", survival: false, motion: false, personal: PersonalRule::Static },
];

/// What a robot perceives: its heading and how many robots stand within reach.
pub struct Seen {
    heading: Vec2,
    crowd: u32,
}

/// The two primitive behaviours.
#[derive(Clone, Copy, Debug)]
pub struct Tasks;

impl TaskSet for Tasks {
    type Perception = Seen;
    fn tasks(&self) -> &[TaskInfo] {
        &TASKS
    }
    fn evaluate(&self, seen: &Seen, out: &mut [Candidate]) {
        out[0] = Candidate {
            task: WANDER,
            motion: true,
            triggered: true,
            intensity: 0.3,
            goal: seen.heading,
            ..Default::default()
        };
        out[1] = Candidate { task: REST, triggered: seen.crowd >= 2, intensity: 1.0, ..Default::default() };
    }
}

/// Aggregating robots: `reach` is how close the others must be to rest.
#[derive(Clone, Copy, Debug)]
pub struct Aggregation {
    /// Distance within which a neighbour counts for the crowd.
    pub reach: f32,
}

/// Robots resting now (the behaviour's totals).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Resting(pub u32);

impl Behaviour for Aggregation {
    type Tasks = Tasks;
    type Candidates = [Candidate; 2];
    type State = Vec2; // the wandering heading
    type Scratch = Vec2; // this step's heading
    type Metrics = Resting;
    type Tally = ();
    const SENSES_NEIGHBOURS: bool = true;

    fn tasks(&self) -> &Tasks {
        &Tasks
    }
    fn start(&self, _: &Scenario, _: altruist_sim::RobotId, rng: &mut Pcg32) -> (Activity, Vec2) {
        (Activity::Task(WANDER), Vec2::from_angle(rng.random_range(-PI..PI)))
    }
    fn perceive(&self, _: &Env<'_>, robot: &Sensing<'_, Self>, rng: &mut Pcg32, heading: &mut Vec2) -> Seen {
        let mut crowd = 0;
        robot.neighbours.for_each_within(self.reach, |_| crowd += 1);
        // A correlated random walk; a new direction after bumping into a wall.
        let turn = if robot.state.wall_cut { rng.random_range(-PI..PI) } else { rng.random_range(-0.2f32..0.2) };
        *heading = Vec2::from_angle(turn).rotate(*robot.own);
        Seen { heading: *heading, crowd }
    }
    fn update(&self, _: &Env<'_>, robot: &Moved, own: &mut Vec2, heading: &Vec2) -> Effects {
        *own = *heading;
        Effects::interaction(match robot.activity {
            Activity::Task(REST) => Interaction::AtExploitableMine, // a satisfying place: I rises
            _ => robot.rising_call.map_or(Interaction::None, Interaction::Relaying),
        })
    }
    fn metrics(&self, _: &World, _: &SwarmMetrics, _: &(), robots: RobotsView<'_, Self>, m: &mut Resting) {
        m.0 = robots.states().iter().filter(|s| s.activity == Activity::Task(REST)).count() as u32;
    }
}

/// A 40 × 40 arena with `robots` robots spread over it; `signals` switches the calls on.
pub fn arena(robots: u32, signals: bool, seed: u64) -> Scenario {
    let mut s = Scenario::builtin("extractor").expect("built in");
    let row = |inner: char| format!("#{}#", inner.to_string().repeat(38));
    let mut rows = vec![row('#')];
    rows.extend((0..38).map(|_| row('.')));
    rows.push(row('#'));
    s.world.map = MapSpec::Ascii { rows, cell_size: 1.0 };
    s.world.mines.clear();
    s.world.base.position = [2.0, 2.0];
    s.world.start.position = [20.0, 20.0];
    s.world.start.radius = 18.0;
    s.robots.count = robots;
    s.robots.signal_range = 10.0;
    s.features.signals = signals;
    s.seed = seed;
    s
}

/// Runs the arena and returns the robots resting at the end.
pub fn resting_after(steps: u64, signals: bool, seed: u64) -> u32 {
    let scenario = arena(40, signals, seed);
    let mut sim = Simulation::with_behaviour(&scenario, Aggregation { reach: 1.5 }).expect("builds");
    sim.run(steps, &mut ());
    sim.metrics().0
}

#[allow(dead_code)]
fn main() {
    let steps = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(1500);
    let signals = std::env::args().nth(2).as_deref() != Some("silent");
    for seed in 1..=5 {
        println!("seed {seed}: {} of 40 robots resting after {steps} steps", resting_after(steps, signals, seed));
    }
}
