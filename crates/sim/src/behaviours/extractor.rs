//! The extractor robots of §4.1 as a [`Behaviour`]: explore, find a mine, load, carry back, unload,
//! recharge. Their mines, energy, load, totals and activity names live here; the primitive
//! behaviours themselves are the model's [`ExtractorTasks`].

use crate::seeding::StepRng;
use altruist_model::fast::extractor::{ExtractorSenses, turned_heading_lanes, unit_at_angle_lanes};
use altruist_model::fast::lanes::{LANES, Lane, Vec2Lanes, f32x8};
use altruist_model::fast::selection::TaskLanes;
use altruist_model::{
    Activity, Candidate, Decision, ExtractorEvents, ExtractorPerception, ExtractorTask, ExtractorTasks, MineSighting,
    Motion, SlideHeading,
    extractor::{explore_heading, explore_turn_angle, extractor_interaction, random_heading},
};
use glam::Vec2;
use serde::{Deserialize, Serialize};
use wide::CmpNe;

use crate::fast::{InLanes, Lanes};
use crate::scenario::world::World;
use crate::scenario::{RobotReaction, Scenario, WallReaction};
use crate::space::exact::ExactSum;
use crate::space::ids::Slot;
use crate::space::robots::{RobotState, RobotsView};
use crate::step::behaviour::{Behaviour, Effects, Env, ExchangeRobots, LaneRobots, Moved, Sensing};
use crate::step::metrics::{Merge, SwarmMetrics};

/// No mine (`ExtractorState::mine`, `ExtractorScratch::load_mine`).
pub const NO_MINE: u32 = u32::MAX;

/// Number of activity kinds: the seven extractor tasks, altruism and idle.
pub const ACTIVITY_KINDS: usize = 9;

/// The names of the activity kinds, indexed by [`activity_index`].
pub const ACTIVITY_NAMES: [&str; ACTIVITY_KINDS] = [
    "recharge",
    "move-to-base",
    "explore",
    "move-to-mine",
    "load-container",
    "return-to-base",
    "unload",
    "altruism",
    "idle",
];

/// A dense index for an extractor's activity: the task id, then altruism (7) and idle (8).
pub fn activity_index(activity: Activity) -> usize {
    match activity {
        Activity::Task(id) if (id as usize) < ExtractorTask::ALL.len() => id as usize,
        Activity::Task(_) | Activity::Idle => 8,
        Activity::Altruism => 7,
    }
}

/// An extractor robot's own state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExtractorState {
    /// Explore heading (unit).
    pub heading: Vec2,
    /// Energy `E`.
    pub energy: f32,
    /// Load `V`.
    pub load: f32,
    /// The mine it is at ([`NO_MINE`] for none).
    pub mine: u32,
    /// Another robot blocked its last move (for `robots.robot_reaction`).
    pub hindered: bool,
    /// Line 8 slid it along an obstacle last step, exploring (for `extractor.slide_heading`).
    pub slid: bool,
}

/// What an extractor's sensing hands on to the exchange and the update.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExtractorScratch {
    /// The heading after this step's turn (and the sliding direction, when it slid).
    pub heading: Vec2,
    /// Inside a mine that is empty.
    pub in_empty_mine: bool,
    /// The usable mine it stands in ([`NO_MINE`] for none).
    pub at_mine: u32,
    /// The mine it loads at this step ([`NO_MINE`] for none).
    pub load_mine: u32,
    /// Material it extracted this step.
    pub extracted: f32,
    /// Line 8 slid it along an obstacle this step, exploring, and its walk reacts next step.
    pub slid: bool,
}

impl Default for ExtractorScratch {
    fn default() -> Self {
        ExtractorScratch {
            heading: Vec2::X,
            in_empty_mine: false,
            at_mine: NO_MINE,
            load_mine: NO_MINE,
            extracted: 0.0,
            slid: false,
        }
    }
}

/// Totals of an extractor run at the end of a step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Steps done.
    pub step: u64,
    /// Material taken out of the mines so far.
    pub extracted: f64,
    /// Material unloaded at the base so far.
    pub delivered: f64,
    /// Material in the robots' containers now.
    pub carried: f64,
    /// Material left in the mines now.
    pub mine_volume_left: f64,
    /// Robot pairs closer than a diameter seen so far (checked at every step; must be 0). A robot
    /// cannot touch an obstacle: start positions and accepted targets are checked free
    /// ([`crate::Simulation::overlaps_now`] counts both kinds for the current state).
    pub overlaps: u64,
    /// Mean `P` over the robots now.
    pub mean_personal: f64,
    /// Mean `I` over the robots now.
    pub mean_interactive: f64,
    /// Robots emitting their signal now.
    pub emitting: u32,
    /// Robots in each activity now, indexed by [`activity_index`].
    pub activities: [u32; ACTIVITY_KINDS],
    /// Robots at some mine now.
    pub at_mines: u32,
    /// The first step at whose end a robot was at a mine.
    pub first_arrival: Option<u64>,
    /// Robots with no energy left.
    pub exhausted: u32,
}

/// Partial totals of [`Metrics`] over some robots (exact sums and counts, merged in any order):
/// the extractor's [`Behaviour::Tally`].
#[derive(Clone, Copy, Debug, Default)]
pub struct ExtractorTally {
    carried: ExactSum,
    at_mines: u32,
    exhausted: u32,
    activities: [u32; ACTIVITY_KINDS],
}

impl Merge for ExtractorTally {
    fn merge(mut self, other: ExtractorTally) -> ExtractorTally {
        self.carried.merge(other.carried);
        self.at_mines += other.at_mines;
        self.exhausted += other.exhausted;
        for (a, b) in self.activities.iter_mut().zip(other.activities) {
            *a += b;
        }
        self
    }
}

/// The extractor robots.
#[derive(Clone, Debug)]
pub struct Extractor {
    tasks: ExtractorTasks,
    /// Loaders per mine this step (scratch of the exchange).
    loaders: Vec<u32>,
    /// The slots that load or unload this step, in id order (scratch of the exchange).
    queue: Vec<Slot>,
}

impl Extractor {
    /// The extractor robots of `scenario` (its `extractor` parameters).
    pub fn new(scenario: &Scenario) -> Extractor {
        Extractor {
            tasks: ExtractorTasks { params: scenario.extractor },
            loaders: vec![0; scenario.world.mines.len()],
            queue: Vec::new(),
        }
    }
}

/// What a robot sees of the mines: the nearest usable one within perception range (its distance
/// and the vector to it), the usable mine it stands in, and whether it stands in an empty one.
struct MinesSeen {
    sighting: Option<(f32, Vec2)>,
    at_mine: u32,
    in_empty_mine: bool,
}

/// Whether an explorer's heading this step is a reaction: to a wall that cut its last step, or
/// (under `robots.robot_reaction = "new-heading"`) to a robot that blocked its last move.
#[inline(always)]
fn reacts(scenario: &Scenario, s: &RobotState, own: &ExtractorState) -> bool {
    s.activity == Activity::Task(ExtractorTask::Explore.id())
        && (s.wall_cut || own.slid || (own.hindered && scenario.robots.robot_reaction == RobotReaction::NewHeading))
}

#[inline(always)]
fn mines_seen(world: &World, perception_range: f32, p: Vec2) -> MinesSeen {
    let mut sighting: Option<(f32, Vec2)> = None;
    let mut at_mine = NO_MINE;
    let mut in_empty_mine = false;
    for &k in world.mines_near(p) {
        let m = &world.mines[k as usize];
        let offset = m.position - p;
        let d = offset.length();
        if d <= m.radius {
            if m.volume > 0.0 {
                at_mine = k;
            } else {
                in_empty_mine = true;
            }
        }
        if m.volume > 0.0 && d <= perception_range + m.radius && sighting.is_none_or(|(best, _)| d < best) {
            sighting = Some((d, offset));
        }
    }
    MinesSeen { sighting, at_mine, in_empty_mine }
}

impl Extractor {
    /// What a robot at `p` with state `s` and `own` perceives ([`Behaviour::perceive`]; the
    /// extractor makes no neighbour queries).
    #[inline(always)]
    fn perceive_at(
        &self,
        env: &Env<'_>,
        p: Vec2,
        s: &RobotState,
        own: &ExtractorState,
        rng: &mut StepRng,
        scratch: &mut ExtractorScratch,
    ) -> ExtractorPerception {
        let (sc, world) = (env.scenario, env.world);
        let r = &sc.robots;

        // The mines and the base.
        let MinesSeen { sighting, at_mine, in_empty_mine } = mines_seen(world, r.perception_range, p);
        let (to_base, base_distance) = world.base_signal_at(p);
        let at_base = p.distance(world.base.position) <= world.base.radius;
        let energy_to_base = base_distance * r.energy_per_distance + base_distance / r.speed * r.energy_per_step;

        // The explore heading: a correlated random walk, with the wall reaction after a cut step
        // (or a slid one, `extractor.slide_heading`) and the robot reaction after a move another
        // robot blocked.
        let turn = sc.extractor.explore_turn;
        let heading = if reacts(sc, s, own) {
            if s.wall_cut || own.slid {
                match r.wall_reaction {
                    WallReaction::NewHeading => random_heading(rng),
                    // The wall is within a step (a cut step) or line 8's safety distance (a slid one).
                    WallReaction::Reflect => match world
                        .raster
                        .nearest_obstacle(p, (r.radius + r.speed).max(sc.model.obstacle_safety_distance))
                    {
                        Some(to_wall) if to_wall.length_squared() > 0.0 => {
                            let n = to_wall.normalize();
                            let mut reflected = own.heading - 2.0 * own.heading.dot(n) * n;
                            // In a corner the mirror of the nearest wall points into the other one:
                            // reflected on both, the walk turns back.
                            let probe = p + reflected.normalize_or_zero() * (r.radius + r.speed);
                            let (x, y) = world.raster.cell_of(probe);
                            if world.raster.is_blocked(x, y) {
                                reflected = -own.heading;
                            }
                            explore_heading(reflected, turn, rng)
                        }
                        _ => random_heading(rng),
                    },
                    WallReaction::Keep => explore_heading(own.heading, turn, rng),
                }
            } else {
                random_heading(rng)
            }
        } else {
            explore_heading(own.heading, turn, rng)
        };
        *scratch =
            ExtractorScratch { heading, in_empty_mine, at_mine, load_mine: NO_MINE, extracted: 0.0, slid: false };

        ExtractorPerception {
            current: s.activity,
            energy: own.energy,
            energy_max: r.energy_max,
            energy_to_base,
            load: own.load,
            load_max: r.load_max,
            at_base,
            to_base,
            at_mine: at_mine != NO_MINE,
            mine: sighting.map(|(d, offset)| MineSighting {
                offset,
                closeness: (1.0 - d / (r.perception_range + 1e-6)).clamp(0.0, 1.0),
            }),
            heading,
        }
    }

    /// [`Lanes::evaluate_lanes`] of the robots at `positions` with states `states` and `own`
    /// (up to [`LANES`] of each): [`Extractor::perceive_at`]
    /// and the task set's `evaluate` for eight robots at once, the mines and the explore turn's
    /// draws robot by robot, the turn, the base, the energy and the candidates in lanes. Explorers
    /// whose heading is a reaction (to a wall or a robot) are left to `perceive`.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn evaluate_lanes_at<R>(
        &self,
        env: &Env<'_>,
        positions: &[Vec2],
        states: &[RobotState],
        own: &[ExtractorState],
        rngs: &mut [StepRng; LANES],
        scratch: &mut [ExtractorScratch; LANES],
        then: impl FnOnce(&[TaskLanes<f32x8>]) -> R,
    ) -> (R, u32) {
        let (sc, world) = (env.scenario, env.world);
        let r = &sc.robots;
        let n = positions.len();
        let mut left = 0u32;
        let last = n.saturating_sub(1);
        let mut lane = [[0.0f32; LANES]; 12];
        let mut flags = [[false; LANES]; 3];
        let mut angles = [0.0f32; LANES];
        for l in 0..LANES {
            let k = l.min(last);
            let (p, s, own) = (positions[k], &states[k], &own[k]);
            if l < n && reacts(sc, s, own) {
                left |= 1 << l;
            }
            let seen = mines_seen(world, r.perception_range, p);
            // Explore's turn: drawn here, turned in lanes below.
            if l < n && left >> l & 1 == 0 {
                angles[l] = explore_turn_angle(sc.extractor.explore_turn, &mut rngs[l]);
            }
            scratch[l] = ExtractorScratch {
                heading: own.heading,
                in_empty_mine: seen.in_empty_mine,
                at_mine: seen.at_mine,
                load_mine: NO_MINE,
                extracted: 0.0,
                slid: false,
            };
            let (d, offset) = seen.sighting.unwrap_or((0.0, Vec2::ZERO));
            let recharging = matches!(
                s.activity,
                Activity::Task(id) if id == ExtractorTask::Recharge.id() || id == ExtractorTask::MoveToBase.id()
            );
            let (to_base, base_distance) =
                if world.base_signal_is_straight() { (Vec2::ZERO, 0.0) } else { world.base_signal_at(p) };
            for (column, v) in lane.iter_mut().zip([
                p.x,
                p.y,
                own.energy,
                own.load,
                own.heading.x,
                own.heading.y,
                d,
                offset.x,
                offset.y,
                to_base.x,
                to_base.y,
                base_distance,
            ]) {
                column[l] = v;
            }
            for (column, v) in flags.iter_mut().zip([recharging, seen.at_mine != NO_MINE, seen.sighting.is_some()]) {
                column[l] = v;
            }
        }
        let [x, y, energy, load, hx, hy, d, ox, oy, bx, by, bd] = lane.map(f32x8::from);
        let heading = turned_heading_lanes(Vec2Lanes::new(hx, hy), unit_at_angle_lanes(f32x8::from(angles)));
        let (heading_x, heading_y) = (heading.x.as_array_ref(), heading.y.as_array_ref());
        for (l, s) in scratch.iter_mut().enumerate() {
            s.heading = Vec2::new(heading_x[l], heading_y[l]);
        }
        let mask = |bits: [bool; LANES]| f32x8::from(bits.map(|b| if b { 1.0f32 } else { 0.0 })).cmp_ne(f32x8::ZERO);
        let [recharging, at_mine, sees_mine] = flags.map(mask);
        let p = Vec2Lanes::new(x, y);
        let base = world.base.position;
        let (to_base, base_distance) = if world.base_signal_is_straight() {
            let straight = Vec2Lanes::new(f32x8::splat(base.x) - p.x, f32x8::splat(base.y) - p.y);
            (straight.normalize_or_zero(), straight.length())
        } else {
            (Vec2Lanes::new(bx, by), bd)
        };
        let from_base = Vec2Lanes::new(p.x - f32x8::splat(base.x), p.y - f32x8::splat(base.y));
        let at_base = from_base.length().le(f32x8::splat(world.base.radius));
        let energy_to_base = base_distance * f32x8::splat(r.energy_per_distance)
            + base_distance / f32x8::splat(r.speed) * f32x8::splat(r.energy_per_step);
        let closeness = (f32x8::ONE - d / f32x8::splat(r.perception_range + 1e-6)).clamp(f32x8::ZERO, f32x8::ONE);
        let senses = ExtractorSenses {
            recharging,
            energy,
            energy_max: f32x8::splat(r.energy_max),
            energy_to_base,
            load,
            load_max: f32x8::splat(r.load_max),
            at_base,
            to_base,
            at_mine,
            sees_mine,
            closeness: sees_mine.blend(closeness, f32x8::ZERO),
            to_mine: Vec2Lanes::select(sees_mine, Vec2Lanes::new(ox, oy).normalize_or_zero(), Vec2Lanes::zero()),
            heading,
        };
        (then(&self.tasks.evaluate_lanes(&senses)), left)
    }
}

impl Lanes for Extractor {
    #[inline]
    fn evaluate_lanes<R>(
        &self,
        env: &Env<'_>,
        robots: &LaneRobots<'_, Self::State>,
        rngs: &mut [StepRng; LANES],
        scratch: &mut [ExtractorScratch; LANES],
        then: impl FnOnce(&[TaskLanes<f32x8>]) -> R,
    ) -> (R, u32) {
        self.evaluate_lanes_at(env, robots.positions, robots.states, robots.own, rngs, scratch, then)
    }
}

impl Behaviour for Extractor {
    type Tasks = ExtractorTasks;
    type Candidates = [Candidate; 7];
    type State = ExtractorState;
    type Scratch = ExtractorScratch;
    type Metrics = Metrics;
    type Tally = ExtractorTally;
    type Fast = InLanes;

    fn tasks(&self) -> &ExtractorTasks {
        &self.tasks
    }

    fn start(&self, scenario: &Scenario, _robot_id: crate::RobotId, rng: &mut StepRng) -> (Activity, ExtractorState) {
        let own = ExtractorState {
            heading: random_heading(rng),
            energy: scenario.robots.energy_max,
            load: 0.0,
            mine: NO_MINE,
            hindered: false,
            slid: false,
        };
        (Activity::Task(ExtractorTask::Explore.id()), own)
    }

    #[inline(always)]
    fn perceive(
        &self,
        env: &Env<'_>,
        robot: &Sensing<'_, Self::State>,
        rng: &mut StepRng,
        scratch: &mut ExtractorScratch,
    ) -> ExtractorPerception {
        self.perceive_at(env, robot.position, robot.state, robot.own, rng, scratch)
    }

    fn decided(&self, robot: &Sensing<'_, Self::State>, decision: &Decision, scratch: &mut ExtractorScratch) -> bool {
        if decision.activity == Activity::Task(ExtractorTask::LoadContainer.id()) {
            scratch.load_mine = scratch.at_mine;
        }
        robot.own.energy > 0.0
    }

    #[inline]
    fn takes_part(&self, activity: Activity, scratch: &ExtractorScratch) -> bool {
        // A robot that loads at a mine or unloads at the base: the exchange visits only these.
        scratch.load_mine != NO_MINE || activity == Activity::Task(ExtractorTask::Unload.id())
    }

    fn steered(&self, decision: &Decision, motion: &Motion, scratch: &mut ExtractorScratch) {
        // `extractor.slide_heading`: what an explorer that slid along an obstacle does with its heading.
        if decision.activity != Activity::Task(ExtractorTask::Explore.id()) {
            return;
        }
        match self.tasks.params.slide_heading {
            // The walk met the obstacle: the wall reaction at the next step, as after a cut step.
            SlideHeading::WallReaction => scratch.slid = motion.slid,
            // The heading becomes the direction it slid in.
            SlideHeading::Tangent if motion.obstacle != Vec2::ZERO => {
                scratch.heading = motion.velocity.normalize_or(scratch.heading);
            }
            SlideHeading::Tangent | SlideHeading::Keep => {}
        }
    }

    fn exchange(
        &mut self,
        scenario: &Scenario,
        world: &mut World,
        robots: &mut ExchangeRobots<'_, Self::State, Self::Scratch>,
        metrics: &mut Metrics,
    ) {
        let r = &scenario.robots;
        // Extraction at the mines (shared by the loaders when saturated) and unloading, by the
        // robots taken in id order: how a mine shared by several robots is divided, and the
        // totals, do not depend on the memory order.
        let unload = Activity::Task(ExtractorTask::Unload.id());
        self.queue.clear();
        self.queue.extend_from_slice(robots.taking_part());
        self.loaders.iter_mut().for_each(|c| *c = 0);
        for &k in &self.queue {
            let load_mine = robots.scratch(k).load_mine;
            if load_mine != NO_MINE {
                self.loaders[load_mine as usize] += 1;
            }
        }
        self.queue.sort_unstable_by_key(|&k| robots.robot_id(k));
        for &k in &self.queue {
            let activity = robots.activity(k);
            let (scratch, own) = robots.get_mut(k);
            if scratch.load_mine != NO_MINE {
                let mine = &mut world.mines[scratch.load_mine as usize];
                let n = self.loaders[scratch.load_mine as usize].max(1) as f32;
                let share = (mine.max_rate / n).min(r.extraction_rate);
                let e = share.min(mine.volume).min(r.load_max - own.load).max(0.0);
                mine.volume = (mine.volume - e).max(0.0);
                own.load += e;
                scratch.extracted = e;
                metrics.extracted += e as f64;
            }
            if activity == unload {
                let u = own.load.min(r.unload_rate);
                own.load -= u;
                metrics.delivered += u as f64;
            }
        }
    }

    // Always inline: the update pass is one loop over the robots, and this is most of its body.
    #[inline(always)]
    fn update(&self, env: &Env<'_>, robot: &Moved, own: &mut ExtractorState, scratch: &ExtractorScratch) -> Effects {
        let r = &env.scenario.robots;
        // Energy: a running cost and a cost per distance; recharge at the base.
        own.energy -= r.energy_per_step + r.energy_per_distance * robot.displacement.length();
        if robot.activity == Activity::Task(ExtractorTask::Recharge.id()) {
            own.energy += r.recharge_rate;
        }
        own.energy = own.energy.clamp(0.0, r.energy_max);

        // Which rule gives `I` (§4.1).
        let loading = scratch.load_mine != NO_MINE;
        let room_before = r.load_max - (own.load - scratch.extracted);
        let wanted = r.extraction_rate.min(room_before);
        let served = loading && scratch.extracted >= wanted * (1.0 - 1e-3);
        let events = ExtractorEvents {
            loading_served: served,
            mine_trouble: (loading && !served) || scratch.in_empty_mine,
            hindered: robot.hindered,
            rising_call: robot.rising_call,
        };

        own.heading = scratch.heading;
        own.hindered = robot.hindered;
        own.slid = scratch.slid;
        let p = robot.position;
        let world = env.world;
        own.mine = world
            .mines_near(p)
            .iter()
            .copied()
            .find(|&k| {
                let m = &world.mines[k as usize];
                m.volume > 0.0 && p.distance(m.position) <= m.radius
            })
            .unwrap_or(NO_MINE);
        Effects { extracted: scratch.extracted, rate: r.extraction_rate, interaction: extractor_interaction(&events) }
    }

    #[inline]
    fn tally(&self, t: &mut ExtractorTally, s: &RobotState, own: &ExtractorState) {
        t.carried.add(own.load);
        t.at_mines += (own.mine != NO_MINE) as u32;
        t.exhausted += (own.energy <= 0.0) as u32;
        t.activities[activity_index(s.activity)] += 1;
    }

    fn metrics(
        &self,
        world: &World,
        swarm: &SwarmMetrics,
        tally: &ExtractorTally,
        _robots: RobotsView<'_, Self::State>,
        m: &mut Metrics,
    ) {
        let ExtractorTally { carried, at_mines, exhausted, activities } = *tally;
        m.activities = activities;
        m.step = swarm.step;
        m.overlaps = swarm.overlaps;
        m.mean_personal = swarm.mean_personal;
        m.mean_interactive = swarm.mean_interactive;
        m.emitting = swarm.emitting;
        m.carried = carried.value();
        m.at_mines = at_mines;
        m.exhausted = exhausted;
        m.mine_volume_left = world.mine_volume_left();
        if at_mines > 0 && m.first_arrival.is_none() && swarm.step > 0 {
            m.first_arrival = Some(swarm.step);
        }
    }

    fn sanitize(&self, scenario: &Scenario, own: &mut ExtractorState) {
        own.energy = own.energy.clamp(0.0, scenario.robots.energy_max);
        own.load = own.load.clamp(0.0, scenario.robots.load_max);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{BaseSpec, MapSpec, RobotParams, Simulation};

    /// Two robots on an open 20 × 6 map (a wall column at x ∈ [12, 13)), no mines, explore headings
    /// that do not turn, the features of `random` (no sliding, no signals).
    fn open_pair(positions: Vec<[f32; 2]>, headings: [Vec2; 2], edit: impl Fn(&mut Scenario)) -> Simulation {
        let mut s = Scenario::builtin("extractor").expect("built in");
        let row = format!("{}#{}", ".".repeat(12), ".".repeat(7));
        s.world.map = MapSpec::Ascii { rows: vec![row; 6], cell_size: 1.0 };
        s.world.mines.clear();
        s.world.base = BaseSpec { position: [1.0, 1.0], radius: 0.5 };
        s.extractor.explore_turn = 0.0;
        s.features = altruist_model::ROBOT_TYPES[0].1;
        s.robots.count = 2;
        s.world.start.positions = positions;
        edit(&mut s);
        let mut sim = Simulation::new(&s).expect("builds");
        for (id, h) in headings.into_iter().enumerate() {
            let mut own = *sim.robots().own(id as u32);
            own.heading = h;
            sim.set_robot_own(id as u32, own);
        }
        sim
    }

    #[test]
    fn a_robot_blocked_by_a_robot_keeps_or_redraws_its_heading() {
        // Robots 0 and 1 touch (0.9 apart, radius 0.45) and head into each other: both are blocked
        // by a robot at step 1. With `keep` (the default) the heading is unchanged at step 2 (no
        // turn); with `new-heading` robot 1 draws a new one.
        let run = |reaction: RobotReaction| {
            let mut sim = open_pair(vec![[5.9, 3.0], [5.0, 3.0]], [-Vec2::X, Vec2::X], |s| {
                s.robots.robot_reaction = reaction;
            });
            sim.step(&mut ());
            assert_eq!(sim.robots().position(1), Vec2::new(5.0, 3.0), "blocked");
            assert!(sim.robots().own(1).hindered);
            sim.step(&mut ());
            *sim.robots().own(1)
        };
        assert_eq!(RobotParams::default().robot_reaction, RobotReaction::Keep);
        assert_eq!(run(RobotReaction::Keep).heading, Vec2::X);
        let redrawn = run(RobotReaction::NewHeading).heading;
        assert!((redrawn.length() - 1.0).abs() < 1e-5);
        assert!(redrawn.distance(Vec2::X) > 1e-3, "a new heading: {redrawn}");
        // A robot that was not blocked keeps its heading under either reading.
        let mut free = open_pair(vec![[2.0, 1.0], [5.0, 3.0]], [Vec2::Y, Vec2::Y], |s| {
            s.robots.robot_reaction = RobotReaction::NewHeading;
        });
        free.step(&mut ());
        assert!(!free.robots().own(1).hindered);
        free.step(&mut ());
        assert_eq!(free.robots().own(1).heading, Vec2::Y);
    }

    #[test]
    fn the_totals_tallied_in_the_update_equal_a_pass_over_the_robots() {
        // The extractor's totals come from its tally in the update pass: after every step they
        // must equal a count over the robots as they are, on one thread and on the pool.
        let s = Scenario::builtin("extractor").expect("built in");
        for parallel in [false, true] {
            let mut sim = Simulation::new(&s).expect("builds");
            sim.set_parallel(parallel);
            let (mut arrived, mut loaded) = (false, false);
            for _ in 0..2000 {
                sim.step(&mut ());
                let (mut carried, mut at_mines, mut exhausted) = (ExactSum::default(), 0, 0);
                let mut activities = [0u32; ACTIVITY_KINDS];
                for (_, state, own) in sim.robots().by_id() {
                    carried.add(own.load);
                    at_mines += (own.mine != NO_MINE) as u32;
                    exhausted += (own.energy <= 0.0) as u32;
                    activities[activity_index(state.activity)] += 1;
                }
                let m = sim.metrics();
                assert_eq!(m.carried.to_bits(), carried.value().to_bits());
                assert_eq!((m.at_mines, m.exhausted, m.activities), (at_mines, exhausted, activities));
                (arrived, loaded) = (arrived || at_mines > 0, loaded || m.carried > 0.0);
            }
            assert!(arrived && loaded, "robots reached a mine and loaded within the run");
        }
    }

    #[test]
    fn a_walker_heading_into_a_corner_of_the_pixel_world_turns_back() {
        // A type-1 robot (no sliding) on the bottom-left cell of an open pixel map, heading into
        // the corner at (−1, −1)/√2: the step is cut; reflected on one wall the heading would
        // point into the other, so it turns back, to (1, 1)/√2 turned by the walk's draw (0.1 rad
        // of sd, so within 0.5), and the robot leaves the corner.
        let rows = vec![".".repeat(12); 8];
        let mut s = Scenario::builtin("extractor").unwrap();
        s.world.map = crate::MapSpec::Ascii { rows, cell_size: 1.0 };
        s.world.physics = crate::PhysicsKind::Pixel;
        s.world.mines.clear();
        s.world.base = crate::BaseSpec { position: [11.5, 7.5], radius: 0.5 };
        s.robots.count = 1;
        s.world.start.positions = vec![[0.5, 0.5]];
        s.features = altruist_model::RobotType::Random.features();
        s.world.pixel_speed = crate::PixelSpeed::WholeCell;
        let mut sim = Simulation::new(&s).unwrap();
        let mut own = *sim.robots().own(0);
        own.heading = Vec2::new(-1.0, -1.0).normalize();
        sim.set_robot_own(0, own);
        sim.step(&mut ());
        assert_eq!(sim.robots().position(0), Vec2::new(0.5, 0.5), "the step into the corner is cut");
        sim.step(&mut ());
        let back = sim.robots().own(0).heading;
        assert!(back.angle_to(Vec2::new(1.0, 1.0).normalize()).abs() < 0.5, "{back}");
        for _ in 0..3 {
            sim.step(&mut ());
        }
        assert_ne!(sim.robots().position(0), Vec2::new(0.5, 0.5), "it left the corner");
    }

    #[test]
    fn the_slide_heading_reading_reflects_tangents_or_keeps_the_heading() {
        // Robot 1 at x = 11.3 faces the wall column at x = 12 (0.7 away, inside the safety distance
        // 1.0) and heads into it at 45°: with sliding on, the plain projection leaves the +y part.
        let heading = Vec2::new(1.0, 1.0).normalize();
        let run = |slide_heading: SlideHeading, steps: usize| {
            let mut sim = open_pair(vec![[2.0, 1.0], [11.3, 3.0]], [Vec2::Y, heading], |s| {
                s.features.sliding = true;
                s.robots.wall_reaction = WallReaction::Reflect;
                s.extractor.slide_heading = slide_heading;
            });
            for _ in 0..steps {
                sim.step(&mut ());
            }
            (sim.robots().own(1).heading, sim.robots().position(1), sim.robots().own(1).slid)
        };
        // Kept: the heading stays (1, 1)/√2, the robot slides along the wall.
        let (kept, p, slid) = run(SlideHeading::Keep, 1);
        assert!(kept.distance(heading) < 1e-6 && !slid, "{kept}");
        assert!(p.y > 3.0 && p.x <= 11.3 + 1e-6, "slid along the wall to {p}");
        // Tangent: the heading becomes the sliding direction.
        let (aligned, _, _) = run(SlideHeading::Tangent, 1);
        assert!(aligned.y > 0.9 && aligned.x < 0.0, "heading along the wall, pushed off it: {aligned}");
        // The wall reaction: it slides on this step, heading kept, and remembers that it slid...
        let (first, p, slid) = run(SlideHeading::WallReaction, 1);
        assert!(first.distance(heading) < 1e-6 && slid, "{first} {slid}");
        assert!(p.y > 3.0 && p.x <= 11.3 + 1e-6, "slid along the wall to {p}");
        // ...then reflects on the wall's normal (−1, 0), to (−1, 1)/√2 turned by the walk's draw
        // (0.1 rad of sd, so within 0.5 rad).
        let (reflected, _, _) = run(SlideHeading::WallReaction, 2);
        let mirror = Vec2::new(-1.0, 1.0).normalize();
        assert!(reflected.angle_to(mirror).abs() < 0.5, "{reflected}");
    }
}
