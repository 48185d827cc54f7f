//! Aggregation, a robot of one's own on `altruist_sim::Simulation` (the narrow seam, `Robot`): robots
//! wander; a robot with two others close by rests there and its `I` rises (§4.1's rule for a
//! satisfying place), so it calls; wanderers that hear a call answer it through Algorithm 1's
//! altruism (line 6) and walk to the caller, where they rest too. (Wanderers never signal that
//! they are hindered: a repulsive signal would make resting robots flee, and scatter the clusters.)
//!
//! `cargo run --release --example aggregation -- [STEPS] [signals|silent]`

use altruist_sim::model::{Activity, Candidate, Interaction, PersonalRule, TaskInfo, TaskSet, Vec2};
use altruist_sim::{MapSpec, Moved, Robot, RobotId, Scenario, Sensing, Simulation, StepRng};
use rand::RngExt;
use std::f32::consts::PI;

const REST: u8 = 1; // the second task; the first is wander
const REACH: f32 = 1.5; // a robot rests with two others this close

#[derive(Clone, Copy, Debug)]
pub struct Aggregation; // robots that gather: the task set and the robot

impl TaskSet for Aggregation {
    type Perception = (Vec2, u32); // the heading, the robots within reach
    fn tasks(&self) -> &[TaskInfo] {
        const TASKS: &[TaskInfo] =
            &[TaskInfo::motion("wander", PersonalRule::Relaxation), TaskInfo::action("rest", PersonalRule::Static)];
        TASKS
    }
    fn evaluate(&self, &(heading, crowd): &(Vec2, u32), out: &mut [Candidate]) {
        out[0] = Candidate::motion(0, true, 0.3, heading);
        out[1] = Candidate::action(REST, crowd >= 2, 1.0);
    }
}

impl Robot for Aggregation {
    type State = Vec2; // the wandering heading
    const SENSES_NEIGHBOURS: bool = true;
    fn start(&self, _: RobotId, rng: &mut StepRng) -> (Activity, Vec2) {
        (Activity::Task(0), Vec2::from_angle(rng.random_range(-PI..PI)))
    }
    fn perceive(&self, robot: &Sensing<'_, Self::State>, rng: &mut StepRng, heading: &mut Vec2) -> (Vec2, u32) {
        let mut crowd = 0;
        robot.neighbours.for_each_within(REACH, |_| crowd += 1);
        // A correlated random walk; a new direction after bumping into a wall.
        let turn = if robot.state.wall_cut { rng.random_range(-PI..PI) } else { rng.random_range(-0.2f32..0.2) };
        *heading = Vec2::from_angle(turn).rotate(*heading);
        (*heading, crowd)
    }
    fn update(&self, moved: &Moved, _: &mut Vec2) -> Interaction {
        match moved.activity {
            Activity::Task(REST) => Interaction::AtExploitableMine, // a satisfying place: I rises
            _ => moved.rising_call.map_or(Interaction::None, Interaction::Relaying),
        }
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
    let mut sim = Simulation::with_behaviour(&scenario, Aggregation).expect("builds");
    sim.run(steps, &mut ());
    sim.robots().states().iter().filter(|s| s.activity == Activity::Task(REST)).count() as u32
}

#[allow(dead_code)]
fn main() {
    let steps = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(1500);
    let signals = std::env::args().nth(2).as_deref() != Some("silent");
    for seed in 1..=5 {
        println!("seed {seed}: {} of 40 robots resting after {steps} steps", resting_after(steps, signals, seed));
    }
}
