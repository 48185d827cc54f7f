//! `deadlock` — §2.3, Fig. 2b: "if an agent is immobilized by another, it can emit a
//! dissatisfaction signal to query a movement of the hindering agent. But, if this other agent is
//! also immobilized, a chain process of dissatisfaction emission is performed until an agent is
//! able to move. This implicit passing of dissatisfaction … releases the deadlock situation."
//!
//! The world: two bays of [`BAY_LENGTH`] × [`BAY_WIDTH`] cells (three robots abreast) joined by a
//! one-lane passage (1 cell wide, robots 0.9 across, so nobody can pass anybody inside it),
//! [`LANE`] cells long, all on one axis. The base is at the far end of the left bay, the mine in the
//! right bay, both on the axis. Energy is unlimited; containers hold 1000 so that nobody finishes
//! unloading or loading within the horizon (no robot comes back).
//!
//! Why bays rather than open rooms: move-to-mine follows the straight line to a perceived mine (no
//! path planning, §4.1), so a robot pushed back into a wide room away from the axis slides along
//! the wall beside the passage and can be pinned in the room's corner by a neighbour's repulsion —
//! a potential-field local minimum, not the deadlock under study. `experiment.bay_width=9` builds
//! open rooms and shows it.
//!
//! Two situations, each with and without signal passing (`sliding` on in both):
//!
//! - **`head-on`**: [`PER_SIDE`] loaded robots in the right half of the passage return to the base
//!   (return-to-base, following the base's gradient) while [`PER_SIDE`] empty robots in its left
//!   half go to the mine (move-to-mine; their perception range is raised to 25 so that they see the
//!   mine through the passage). The two chains meet nose to nose in the middle.
//! - **`chain`**: one loaded robot at the right end of the passage returns to the base; [`PER_SIDE`]
//!   idle robots (exploring) stand in the passage in front of it, the first one touching it. No
//!   mine.
//! - **`pushing-chain`**: the chain, but the idle robots head into the loaded robot (+x) and do
//!   not turn (`extractor.explore_turn = 0`; a robot blocked by a robot keeps its heading under the
//!   default `robots.robot_reaction`): without signals nothing ever turns them, so this variant
//!   shows whether the signals are needed to release the chain.
//!
//! Measures. A goal robot has *crossed* once its centre has left the passage on its goal's side
//! (x below the passage's left end for the robots going to the base, above its right end for the
//! robots going to the mine). A run is *released* at the step its last goal robot crossed; it is
//! *deadlocked at the horizon* if it is not released by then. A run is also said to be *stalled*
//! when no goal robot crossed in the last [`STALL_WINDOW`] steps before the horizon (for a run
//! that is not released). *One chain through* is the step at which every robot of one of the two
//! chains has crossed (the passage has been given to one direction). The horizon is the scenario's
//! `steps` (2000).
//!
//! Knobs: `experiment.lane=N` (passage length, cells), `experiment.per_side=N` (robots per
//! chain).

use altruist_model::{Activity, ExtractorTask, Features};
use altruist_sim::{
    BaseSignal, BaseSpec, Behaviour, ExtractorState, MapSpec, Metrics, MineSpec, Scenario, Simulation, StartSpec,
};
use serde::Serialize;

use crate::experiment::{Context, ExperimentError, ExperimentReport, Header, build, to_json, unknown_knob};
use crate::measures::{Proportion, Stats};
use crate::output::Table;
use crate::overrides::OverrideError;

/// Passage length, cells.
pub const LANE: u32 = 12;
/// Robots per chain.
pub const PER_SIDE: u32 = 4;
/// Length of each bay, cells.
pub const BAY_LENGTH: u32 = 12;
/// Width of each bay, cells.
pub const BAY_WIDTH: u32 = 3;
/// A run not released whose last crossing is older than this is stalled.
pub const STALL_WINDOW: u64 = 200;
/// Horizon, steps.
pub const HORIZON: u64 = 2000;

/// Where a robot wants to go.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Goal {
    /// Through the passage to the left room (the base).
    Left,
    /// Through the passage to the right room (the mine).
    Right,
    /// No goal (an idle, exploring robot).
    Idle,
}

/// The two situations.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Situation {
    /// Two goal-directed chains nose to nose.
    HeadOn,
    /// A goal-directed robot behind a chain of idle ones.
    Chain,
    /// The chain, with the idle robots heading into the goal robot and not turning
    /// (`extractor.explore_turn = 0`): their random walk alone never clears the passage, so only a
    /// signal can release it.
    PushingChain,
}

impl Situation {
    fn name(self) -> &'static str {
        match self {
            Situation::HeadOn => "head-on",
            Situation::Chain => "chain",
            Situation::PushingChain => "pushing-chain",
        }
    }
}

/// The passage world's geometry.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Passage {
    /// Passage length, cells.
    pub lane: u32,
    /// Robots per chain.
    pub per_side: u32,
    /// Width of the bays, cells.
    pub bay_width: u32,
    /// x of the passage's left end.
    pub x0: f32,
    /// x of the passage's right end.
    pub x1: f32,
    /// y of the passage's axis.
    pub y: f32,
}

impl Passage {
    /// The geometry for a passage of `lane` cells, `per_side` robots per chain, bays `bay_width`
    /// cells wide.
    pub fn new(lane: u32, per_side: u32, bay_width: u32) -> Passage {
        let x0 = 1.0 + BAY_LENGTH as f32;
        let (height, lane_row) = (2 + bay_width, 1 + bay_width / 2);
        let y = (height - 1 - lane_row) as f32 + 0.5;
        Passage { lane, per_side, bay_width, x0, x1: x0 + lane as f32, y }
    }

    /// The map: a border wall, two bays, and the one-cell passage between them.
    pub fn rows(&self) -> Vec<String> {
        let width = 2 + 2 * BAY_LENGTH + self.lane;
        let height = 2 + self.bay_width;
        let lane_row = 1 + self.bay_width / 2; // from the top
        let (c0, c1) = (1 + BAY_LENGTH, 1 + BAY_LENGTH + self.lane);
        (0..height)
            .map(|r| {
                (0..width)
                    .map(|c| {
                        let border = r == 0 || r == height - 1 || c == 0 || c == width - 1;
                        let wall = (c0..c1).contains(&c) && r != lane_row;
                        if border || wall { '#' } else { '.' }
                    })
                    .collect()
            })
            .collect()
    }

    /// The start positions and goals of `situation`.
    pub fn robots(&self, situation: Situation) -> Vec<([f32; 2], Goal)> {
        let mid = 0.5 * (self.x0 + self.x1);
        let n = self.per_side as usize;
        match situation {
            Situation::HeadOn => {
                let right = (0..n).map(|k| ([mid - 0.5 - k as f32, self.y], Goal::Right));
                let left = (0..n).map(|k| ([mid + 0.5 + k as f32, self.y], Goal::Left));
                right.chain(left).collect()
            }
            Situation::Chain | Situation::PushingChain => {
                let carrier = std::iter::once(([self.x1 - 0.5, self.y], Goal::Left));
                let idle = (0..n).map(|k| ([self.x1 - 1.5 - k as f32, self.y], Goal::Idle));
                carrier.chain(idle).collect()
            }
        }
    }

    /// The scenario of `situation` (before the arm's features): the extractor robots of §4.1 on the
    /// passage map.
    pub fn scenario(&self, situation: Situation) -> Scenario {
        let mut s = Scenario::builtin("extractor").unwrap_or_else(altruist_sim::scenario::extractor);
        s.name = format!("deadlock-{}", situation.name());
        s.description = "One-lane passage between two bays (§2.3, Fig. 2b)".into();
        s.steps = HORIZON;
        s.world.map = MapSpec::Ascii { rows: self.rows(), cell_size: 1.0 };
        // The paper's world by default (`--physics continuous` for discs).
        s.world.physics = altruist_sim::PhysicsKind::Pixel;
        s.world.base_signal = BaseSignal::Gradient;
        s.world.base = BaseSpec { position: [2.5, self.y], radius: 1.5 };
        s.world.mines = match situation {
            Situation::HeadOn => {
                vec![MineSpec { position: [self.x1 + 6.0, self.y], radius: 2.0, volume: 1e6, max_rate: 100.0 }]
            }
            Situation::Chain | Situation::PushingChain => Vec::new(),
        };
        if situation == Situation::PushingChain {
            s.extractor.explore_turn = 0.0;
        }
        let robots = self.robots(situation);
        s.robots.count = robots.len() as u32;
        s.robots.energy_max = 1e9;
        s.robots.energy_per_step = 0.0;
        s.robots.energy_per_distance = 0.0;
        s.robots.load_max = 1000.0;
        if situation == Situation::HeadOn {
            s.robots.perception_range = 25.0;
        }
        s.world.start = StartSpec {
            position: [0.5 * (self.x0 + self.x1), self.y],
            radius: self.lane as f32,
            positions: robots.iter().map(|(p, _)| *p).collect(),
        };
        s
    }
}

/// Gives the idle robots the explore heading `heading` (the pushing chain: toward the goal robot).
pub fn head_idle_robots<B: Behaviour<State = ExtractorState>>(
    sim: &mut Simulation<B>,
    goals: &[Goal],
    heading: altruist_model::Vec2,
) {
    for (i, g) in goals.iter().enumerate() {
        if *g == Goal::Idle {
            let mut own = *sim.robots().own(i as u32);
            own.heading = heading;
            sim.set_robot_own(i as u32, own);
        }
    }
}

/// One run of `situation` on a built simulation: the goal robots' tasks set (and, in the pushing
/// chain, the idle robots headed into the carrier), then run to release or the horizon.
fn run_situation<B: Behaviour<State = ExtractorState, Metrics = Metrics>>(
    sim: &mut Simulation<B>,
    situation: Situation,
    goals: &[Goal],
    passage: &Passage,
) -> Release {
    set_tasks(sim, goals);
    if situation == Situation::PushingChain {
        head_idle_robots(sim, goals, altruist_model::Vec2::X);
    }
    run_release(sim, goals, passage)
}

/// Sets the goal robots' tasks: loaded and returning for [`Goal::Left`], going to the mine for
/// [`Goal::Right`].
pub fn set_tasks<B: Behaviour<State = ExtractorState>>(sim: &mut Simulation<B>, goals: &[Goal]) {
    let load_max = sim.scenario().robots.load_max;
    for (i, g) in goals.iter().enumerate() {
        let mut s = *sim.robots().state(i as u32);
        let mut own = *sim.robots().own(i as u32);
        match g {
            Goal::Left => {
                own.load = load_max;
                s.activity = Activity::Task(ExtractorTask::ReturnToBase.id());
            }
            Goal::Right => s.activity = Activity::Task(ExtractorTask::MoveToMine.id()),
            Goal::Idle => {}
        }
        sim.set_robot_state(i as u32, s);
        sim.set_robot_own(i as u32, own);
    }
}

/// One run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Release {
    /// The step at which the last goal robot crossed, if by the horizon.
    pub released: Option<u64>,
    /// The step at which the first goal robot crossed.
    pub first_crossing: Option<u64>,
    /// The step at which every robot of one goal (one chain) had crossed.
    pub chain_through: Option<u64>,
    /// The step of the last crossing so far.
    pub last_crossing: Option<u64>,
    /// Goal robots that crossed by the end of the run.
    pub crossed: u32,
    /// Goal robots.
    pub goal_robots: u32,
    /// Robots whose altruistic move was blocked in the last step run (for a run that reached the
    /// horizon: robots held in an altruistic task they cannot perform).
    pub blocked_altruists: u32,
    /// Pairs of altruists holding each other at the end of the run, without a break for at least
    /// [`HOLD_STEPS`] steps ([`holding_pairs`]).
    pub mutual_holds: u32,
    /// The longest such hold seen during the run, steps.
    pub longest_hold: u64,
    /// Steps run.
    pub steps: u64,
    /// Overlaps seen (must be 0).
    pub overlaps: u64,
}

/// The pairs of robots `(i, j)`, `i < j` by id, that hold each other now: both in the altruistic
/// task, each following the other's signal, and both with their altruistic move blocked in the last
/// step.
pub fn holding_pairs<B: Behaviour>(sim: &Simulation<B>) -> Vec<(u32, u32)> {
    // The followed source of every robot held in a blocked altruistic task, by id.
    let held: Vec<Option<u32>> = sim
        .robots()
        .by_id()
        .map(|(_, s, _)| (s.activity == Activity::Altruism && s.altruism_blocked).then_some(()).and(s.followed))
        .map(|f| f.map(|f| f.source))
        .collect();
    held.iter()
        .enumerate()
        .filter_map(|(i, f)| {
            let j = (*f)?;
            ((j as usize) > i && held.get(j as usize).copied().flatten() == Some(i as u32)).then_some((i as u32, j))
        })
        .collect()
}

/// Tracks how long each pair of [`holding_pairs`] has held each other without a break.
#[derive(Debug, Clone, Default)]
pub struct Holds {
    since: std::collections::BTreeMap<(u32, u32), u64>,
    /// The longest hold seen so far, in steps.
    pub longest: u64,
}

impl Holds {
    /// Reads the pairs after step `t` (call once per step).
    pub fn observe<B: Behaviour>(&mut self, sim: &Simulation<B>) {
        let t = sim.step_count();
        let now = holding_pairs(sim);
        self.since.retain(|p, _| now.contains(p));
        for p in now {
            let start = *self.since.entry(p).or_insert(t);
            self.longest = self.longest.max(t + 1 - start);
        }
    }

    /// Pairs holding each other now for at least `steps` steps.
    pub fn held_for<B: Behaviour>(&self, sim: &Simulation<B>, steps: u64) -> u32 {
        let t = sim.step_count();
        self.since.values().filter(|&&start| t + 1 - start >= steps).count() as u32
    }
}

/// Pairs of altruists holding each other at the end of a run for at least [`HOLD_STEPS`] steps.
pub const HOLD_STEPS: u64 = 100;

impl Release {
    /// Not released, and no crossing in the last [`STALL_WINDOW`] steps.
    pub fn stalled(&self) -> bool {
        self.released.is_none() && self.steps.saturating_sub(self.last_crossing.unwrap_or(0)) >= STALL_WINDOW
    }
}

/// Runs until every goal robot crossed, or the horizon.
pub fn run_release<B: Behaviour<Metrics = Metrics>>(
    sim: &mut Simulation<B>,
    goals: &[Goal],
    passage: &Passage,
) -> Release {
    let horizon = sim.scenario().steps;
    let mut crossed = vec![false; goals.len()];
    let goal_robots = goals.iter().filter(|g| **g != Goal::Idle).count() as u32;
    let group = |g: Goal| goals.iter().filter(|x| **x == g).count() as u32;
    let (left, right) = (group(Goal::Left), group(Goal::Right));
    let (mut crossed_left, mut crossed_right) = (0u32, 0u32);
    let mut r = Release {
        released: None,
        first_crossing: None,
        chain_through: None,
        last_crossing: None,
        crossed: 0,
        goal_robots,
        blocked_altruists: 0,
        mutual_holds: 0,
        longest_hold: 0,
        steps: 0,
        overlaps: 0,
    };
    let mut holds = Holds::default();
    while sim.step_count() < horizon && r.crossed < goal_robots {
        sim.step(&mut ());
        holds.observe(sim);
        let t = sim.step_count();
        for (i, g) in goals.iter().enumerate() {
            let x = sim.robots().position(i as u32).x;
            let now = match g {
                Goal::Left => x < passage.x0,
                Goal::Right => x > passage.x1,
                Goal::Idle => false,
            };
            if now && !crossed[i] {
                crossed[i] = true;
                r.crossed += 1;
                r.first_crossing.get_or_insert(t);
                r.last_crossing = Some(t);
                match g {
                    Goal::Left => crossed_left += 1,
                    _ => crossed_right += 1,
                }
            }
        }
        if r.chain_through.is_none() && ((left > 0 && crossed_left == left) || (right > 0 && crossed_right == right)) {
            r.chain_through = Some(t);
        }
    }
    if r.crossed == goal_robots {
        r.released = r.last_crossing;
    }
    r.steps = sim.step_count();
    r.blocked_altruists =
        sim.robots().states().iter().filter(|s| s.activity == Activity::Altruism && s.altruism_blocked).count() as u32;
    r.mutual_holds = holds.held_for(sim, HOLD_STEPS);
    r.longest_hold = holds.longest;
    r.overlaps = sim.metrics().overlaps;
    r
}

/// With and without signal passing; sliding on in both.
pub const ARMS: [(&str, Features); 2] = [
    ("no-signals", Features { sliding: true, signals: false, altruism_goal: false, repulsion: false }),
    ("signals", Features { sliding: true, signals: true, altruism_goal: true, repulsion: true }),
];

#[derive(Debug, Serialize)]
struct ArmSummary {
    situation: Situation,
    arm: &'static str,
    features: Features,
    runs: usize,
    released: Proportion,
    deadlocked_at_horizon: Proportion,
    any_crossing: Proportion,
    one_chain_through: Proportion,
    one_chain_through_time: Stats,
    stalled_at_horizon: Proportion,
    release_time: Stats,
    first_crossing_time: Stats,
    mean_crossed_at_horizon: f64,
    /// Over the runs not released: mean number of robots whose altruistic move was blocked at the
    /// horizon.
    mean_blocked_altruists_unreleased: Option<f64>,
    /// Runs that end with two altruists holding each other for at least [`HOLD_STEPS`] steps.
    held_at_end: Proportion,
    goal_robots: u32,
    overlaps: u64,
}

#[derive(Debug, Serialize)]
struct DeadlockSummary {
    #[serde(flatten)]
    header: Header,
    passage: Passage,
    horizon: u64,
    definitions: Definitions,
    arms: Vec<ArmSummary>,
}

#[derive(Debug, Serialize)]
struct Definitions {
    crossed: &'static str,
    released: &'static str,
    one_chain_through: &'static str,
    deadlocked_at_horizon: &'static str,
    stalled_at_horizon: String,
    release_time: &'static str,
}

const PAPER: &str = "§2.3, Fig. 2b: a chain of dissatisfaction signals from an immobilised robot to the robots \
                     hindering it, passed on until one can move, releases the deadlock (no numbers given)";

fn knob_u32(key: &str, value: &str, lo: u32, hi: u32) -> Result<u32, ExperimentError> {
    match value.parse::<u32>() {
        Ok(v) if (lo..=hi).contains(&v) => Ok(v),
        _ => Err(ExperimentError::Override(OverrideError {
            assignment: format!("experiment.{key}={value}"),
            message: format!("expected an integer from {lo} to {hi}"),
        })),
    }
}

pub(crate) fn run(ctx: &Context<'_>) -> Result<ExperimentReport, ExperimentError> {
    // The knobs decide the geometry, so read them before building the base scenarios.
    let mut lane = LANE;
    let mut per_side = PER_SIDE;
    let mut bay_width = BAY_WIDTH;
    for a in &ctx.opts.overrides {
        if let Some((k, v)) =
            a.split_once('=').and_then(|(k, v)| Some((k.trim().strip_prefix("experiment.")?, v.trim())))
        {
            match k {
                "lane" => lane = knob_u32(k, v, 4, 200)?,
                "per_side" => per_side = knob_u32(k, v, 1, 100)?,
                "bay_width" => bay_width = knob_u32(k, v, 1, 99)?,
                _ => return Err(unknown_knob("deadlock", k, v, "lane, per_side, bay_width")),
            }
        }
    }
    if 2 * per_side > lane && per_side > 0 {
        return Err(ExperimentError::Override(OverrideError {
            assignment: format!("experiment.per_side={per_side}"),
            message: format!("two chains of {per_side} do not fit a passage of {lane} cells"),
        }));
    }
    let passage = Passage::new(lane, per_side, bay_width);
    let controlled = [
        ("features", "the arms switch signal passing on and off"),
        ("robots.count", "the situation places its robots"),
        ("world.start", "the situation places its robots"),
    ];
    let mut arms = Vec::new();
    let mut runs = Table::new([
        "situation",
        "arm",
        "run",
        "seed",
        "released",
        "release_time",
        "first_crossing",
        "chain_through",
        "crossed",
        "goal_robots",
        "stalled",
        "blocked_altruists",
        "mutual_holds",
        "steps",
        "overlaps",
    ])?;
    let mut horizon = HORIZON;
    let mut first_base = None;
    for situation in [Situation::HeadOn, Situation::Chain, Situation::PushingChain] {
        let base = ctx.prepare("deadlock", passage.scenario(situation), &controlled)?.scenario;
        first_base.get_or_insert_with(|| base.clone());
        horizon = base.steps;
        let goals: Vec<Goal> = passage.robots(situation).iter().map(|(_, g)| *g).collect();
        // The paper's two arms, then ORCA's (not in the paper, `orca.rs`).
        let all_arms = ARMS.iter().map(|a| (*a, false)).chain(crate::orca::DEADLOCK_ARMS.iter().map(|a| (*a, true)));
        for ((arm, features), orca) in all_arms {
            let label = format!("{} {arm}", situation.name());
            let results = ctx.batch(&format!("deadlock {label}"), |run, seed| {
                let mut s = base.clone();
                s.seed = seed;
                s.features = features;
                let release = if orca {
                    run_situation(&mut crate::orca::build_orca(&s, &label, run, seed)?, situation, &goals, &passage)
                } else {
                    run_situation(&mut build(&s, &label, run, seed)?, situation, &goals, &passage)
                };
                Ok((seed, release))
            })?;
            for (i, (seed, r)) in results.iter().enumerate() {
                runs.push_row(vec![
                    situation.name().into(),
                    arm.into(),
                    i.into(),
                    (*seed).into(),
                    r.released.is_some().into(),
                    r.released.into(),
                    r.first_crossing.into(),
                    r.chain_through.into(),
                    r.crossed.into(),
                    r.goal_robots.into(),
                    r.stalled().into(),
                    r.blocked_altruists.into(),
                    r.mutual_holds.into(),
                    r.steps.into(),
                    r.overlaps.into(),
                ])?;
            }
            let n = results.len();
            let released: Vec<f64> = results.iter().filter_map(|(_, r)| r.released.map(|t| t as f64)).collect();
            let first: Vec<f64> = results.iter().filter_map(|(_, r)| r.first_crossing.map(|t| t as f64)).collect();
            let through: Vec<f64> = results.iter().filter_map(|(_, r)| r.chain_through.map(|t| t as f64)).collect();
            arms.push(ArmSummary {
                situation,
                arm,
                features,
                runs: n,
                released: Proportion::new(released.len(), n),
                deadlocked_at_horizon: Proportion::new(n - released.len(), n),
                any_crossing: Proportion::new(first.len(), n),
                one_chain_through: Proportion::new(through.len(), n),
                one_chain_through_time: Stats::of(&through),
                stalled_at_horizon: Proportion::new(results.iter().filter(|(_, r)| r.stalled()).count(), n),
                release_time: Stats::of(&released),
                first_crossing_time: Stats::of(&first),
                mean_crossed_at_horizon: results.iter().map(|(_, r)| r.crossed as f64).sum::<f64>() / n.max(1) as f64,
                mean_blocked_altruists_unreleased: Stats::of(
                    &results
                        .iter()
                        .filter(|(_, r)| r.released.is_none())
                        .map(|(_, r)| r.blocked_altruists as f64)
                        .collect::<Vec<_>>(),
                )
                .mean,
                held_at_end: Proportion::new(results.iter().filter(|(_, r)| r.mutual_holds > 0).count(), n),
                goal_robots: results.first().map_or(0, |(_, r)| r.goal_robots),
                overlaps: results.iter().map(|(_, r)| r.overlaps).sum(),
            });
        }
    }

    let mut t = Table::new([
        "situation",
        "arm",
        "runs",
        "deadlocked at horizon",
        "release time (released runs)",
        "median",
        "one chain through",
        "its time",
        "first crossing",
        "crossed",
        "blocked altruists",
    ])?;
    for a in &arms {
        t.push_row(vec![
            a.situation.name().into(),
            a.arm.into(),
            a.runs.into(),
            a.deadlocked_at_horizon.text().into(),
            a.release_time.text(1).into(),
            a.release_time.median.into(),
            a.one_chain_through.text().into(),
            a.one_chain_through_time.text(1).into(),
            a.first_crossing_time.text(1).into(),
            format!("{:.2}/{}", a.mean_crossed_at_horizon, a.goal_robots).into(),
            a.mean_blocked_altruists_unreleased.into(),
        ])?;
    }
    let text_table = format!(
        "deadlock (§2.3, Fig. 2b): one-lane passage of {} cells between two {BAY_LENGTH}×{} bays, {} robots per \
         chain, horizon {horizon}\n{}",
        passage.lane,
        passage.bay_width,
        passage.per_side,
        t.render_text(1)
    );
    let summary = DeadlockSummary {
        header: ctx.header("deadlock", PAPER),
        passage,
        horizon,
        definitions: Definitions {
            crossed: "a goal robot has crossed once its centre left the passage on its goal's side",
            released: "every goal robot has crossed; the release time is the step of the last crossing",
            one_chain_through: "every robot of one chain (one goal) has crossed; for `chain`, the same as released",
            deadlocked_at_horizon: "not released by the horizon",
            stalled_at_horizon: format!("not released and no crossing in the last {STALL_WINDOW} steps"),
            release_time: "over the released runs only",
        },
        arms,
    };
    let scenario = first_base.unwrap_or_else(|| passage.scenario(Situation::HeadOn));
    Ok(ExperimentReport { name: "deadlock".into(), text_table, summary: to_json(&summary)?, runs, scenario })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn map_has_rooms_and_a_one_cell_passage() {
        let p = Passage::new(6, 2, 3);
        let rows = p.rows();
        assert_eq!(rows.len(), 5);
        assert_eq!(rows[0].len(), 2 + 24 + 6);
        // The passage row is open from bay to bay; the rows around it are walled over the passage.
        assert_eq!(rows[2], format!("#{}#", ".".repeat(30)));
        assert_eq!(rows[1], format!("#{}{}{}#", ".".repeat(12), "#".repeat(6), ".".repeat(12)));
        assert_eq!(rows[3], rows[1]);
        assert_eq!((p.x0, p.x1, p.y), (13.0, 19.0, 2.5));
        let heads = p.robots(Situation::HeadOn);
        assert_eq!(heads.len(), 4);
        assert_eq!(heads[0], ([15.5, 2.5], Goal::Right));
        assert_eq!(heads[2], ([16.5, 2.5], Goal::Left));
        assert_eq!(Passage::new(6, 2, 9).y, 5.5);
        for situation in [Situation::HeadOn, Situation::Chain, Situation::PushingChain] {
            Simulation::new(&p.scenario(situation)).unwrap();
        }
    }
}
