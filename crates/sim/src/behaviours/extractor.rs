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
    extractor::{explore_turn_angle, extractor_interaction, random_heading, unit_at_angle},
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
            // Room for every robot: the exchange never allocates in a step.
            queue: Vec::with_capacity(scenario.robots.count as usize),
        }
    }
}

/// What a robot sees of the mines: the nearest usable one within perception range (its distance
/// and the vector to it), the usable mine it stands in, and whether it stands in an empty one.
#[derive(Clone, Copy)]
struct MinesSeen {
    sighting: Option<(f32, Vec2)>,
    at_mine: u32,
    in_empty_mine: bool,
}

/// How a robot's explore heading changes this step: the correlated walk turns `from` by
/// `angle`, unless a reaction draws a `new` heading.
#[derive(Clone, Copy)]
struct Walk {
    from: Vec2,
    angle: f32,
    new: Option<Vec2>,
}

/// What a robot reads of the world on its own, robot by robot in both paths: the mines, the
/// base signal when it follows the map (zero on the straight line, which [`perceived`] computes)
/// and its walk, with the draws that `perceive` makes.
#[derive(Clone, Copy)]
struct Reading {
    mines: MinesSeen,
    base: (Vec2, f32),
    walk: Walk,
}

/// The inputs of [`perceived`] for one robot (`L = f32`) or eight (`f32x8`, lane `l` robot
/// `l`'s), from their [`Reading`]s.
struct Readings<L: Lane> {
    position: Vec2Lanes<L>,
    /// The base signal off the straight line.
    to_base: Vec2Lanes<L>,
    base_distance: L,
    sees_mine: L::Mask,
    /// The sighted mine's distance (any value without one).
    mine_distance: L,
    walk_from: Vec2Lanes<L>,
    /// The walk's turn as a unit vector.
    turn: Vec2Lanes<L>,
    drawn: L::Mask,
    drawn_heading: Vec2Lanes<L>,
}

/// What [`perceived`] gives: the base, the energy the way back needs, the mine's closeness (zero
/// without one) and the explore heading.
struct Perceived<L: Lane> {
    to_base: Vec2Lanes<L>,
    at_base: L::Mask,
    energy_to_base: L,
    closeness: L,
    heading: Vec2Lanes<L>,
}

/// Fig. 4's perception of what the robots read, written once for one robot and for eight: the
/// scalar path is this in one lane, so the two agree to the bit.
#[inline(always)]
fn perceived<L: Lane>(env: &Env<'_>, x: &Readings<L>) -> Perceived<L> {
    let (r, world) = (&env.scenario.robots, env.world);
    let base = world.base.position;
    let (to_base, base_distance) = if world.base_signal_is_straight() {
        let straight = Vec2Lanes::new(L::splat(base.x) - x.position.x, L::splat(base.y) - x.position.y);
        (straight.normalize_or_zero(), straight.length())
    } else {
        (x.to_base, x.base_distance)
    };
    let from_base = Vec2Lanes::new(x.position.x - L::splat(base.x), x.position.y - L::splat(base.y));
    let at_base = from_base.length().le(L::splat(world.base.radius));
    let energy_to_base = base_distance * L::splat(r.energy_per_distance)
        + base_distance / L::splat(r.speed) * L::splat(r.energy_per_step);
    let (zero, one) = (L::splat(0.0), L::splat(1.0));
    let closeness = (one - x.mine_distance / L::splat(r.perception_range + 1e-6)).clamp(zero, one);
    let turned = turned_heading_lanes(x.walk_from, x.turn);
    Perceived {
        to_base,
        at_base,
        energy_to_base,
        closeness: L::select(x.sees_mine, closeness, zero),
        heading: Vec2Lanes::select(x.drawn, x.drawn_heading, turned),
    }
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

/// The explore heading's change: a correlated random walk, with the wall reaction after a cut
/// step (or a slid one, `extractor.slide_heading`) and the robot reaction after a move another
/// robot blocked.
#[inline(always)]
fn walk(env: &Env<'_>, p: Vec2, s: &RobotState, own: &ExtractorState, rng: &mut StepRng) -> Walk {
    let (sc, world) = (env.scenario, env.world);
    let r = &sc.robots;
    let turn = |from: Vec2, rng: &mut StepRng| Walk {
        from,
        angle: explore_turn_angle(sc.extractor.explore_turn, rng),
        new: None,
    };
    let drawn = |rng: &mut StepRng| Walk { from: own.heading, angle: 0.0, new: Some(random_heading(rng)) };
    if !reacts(sc, s, own) {
        return turn(own.heading, rng);
    }
    if !(s.wall_cut || own.slid) {
        return drawn(rng);
    }
    match r.wall_reaction {
        WallReaction::NewHeading => drawn(rng),
        // The wall is within a step (a cut step) or line 8's safety distance (a slid one).
        WallReaction::Reflect => {
            match world.raster.nearest_obstacle(p, (r.radius + r.speed).max(sc.model.obstacle_safety_distance)) {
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
                    turn(reflected, rng)
                }
                _ => drawn(rng),
            }
        }
        WallReaction::Keep => turn(own.heading, rng),
    }
}

/// What the robot at `p` reads on its own ([`Reading`]).
#[inline(always)]
fn read(env: &Env<'_>, p: Vec2, s: &RobotState, own: &ExtractorState, rng: &mut StepRng) -> Reading {
    let world = env.world;
    let mines = mines_seen(world, env.scenario.robots.perception_range, p);
    let base = if world.base_signal_is_straight() { (Vec2::ZERO, 0.0) } else { world.base_signal_at(p) };
    Reading { mines, base, walk: walk(env, p, s, own, rng) }
}

/// What a robot hands on to the exchange and the update after perceiving.
#[inline(always)]
fn perceived_scratch(mines: &MinesSeen, heading: Vec2) -> ExtractorScratch {
    ExtractorScratch {
        heading,
        in_empty_mine: mines.in_empty_mine,
        at_mine: mines.at_mine,
        load_mine: NO_MINE,
        extracted: 0.0,
        slid: false,
    }
}

impl Lanes for Extractor {
    /// The readings robot by robot, then the perception and Fig. 4's candidates in lanes.
    #[inline]
    fn evaluate_lanes<R>(
        &self,
        env: &Env<'_>,
        robots: &LaneRobots<'_, Self::State>,
        rngs: &mut [StepRng; LANES],
        scratch: &mut [ExtractorScratch; LANES],
        then: impl FnOnce(&[TaskLanes<f32x8>]) -> R,
    ) -> R {
        let r = &env.scenario.robots;
        let n = robots.len();
        let mut column = [[0.0f32; LANES]; 15];
        let mut flags = [[false; LANES]; 4];
        // Lanes past the robots repeat the last one, with a copy of its generator.
        let last = n - 1;
        for l in 0..LANES {
            let k = l.min(last);
            let (p, s, own) = (robots.positions[k], &robots.states[k], &robots.own[k]);
            let Reading { mines: seen, base: (to_base, base_distance), walk } = read(env, p, s, own, &mut rngs[l]);
            let (d, offset) = seen.sighting.unwrap_or((0.0, Vec2::ZERO));
            let new = walk.new.unwrap_or(Vec2::ZERO);
            let recharging = matches!(
                s.activity,
                Activity::Task(id) if id == ExtractorTask::Recharge.id() || id == ExtractorTask::MoveToBase.id()
            );
            for (c, v) in column.iter_mut().zip([
                p.x,
                p.y,
                to_base.x,
                to_base.y,
                base_distance,
                d,
                offset.x,
                offset.y,
                walk.from.x,
                walk.from.y,
                walk.angle,
                new.x,
                new.y,
                own.energy,
                own.load,
            ]) {
                c[l] = v;
            }
            for (c, v) in
                flags.iter_mut().zip([recharging, seen.at_mine != NO_MINE, seen.sighting.is_some(), walk.new.is_some()])
            {
                c[l] = v;
            }
            // The heading comes from the lanes below.
            scratch[l] = perceived_scratch(&seen, Vec2::ZERO);
        }
        let [x, y, bx, by, bd, d, ox, oy, fx, fy, angle, nx, ny, energy, load] = column.map(f32x8::from);
        let mask = |bits: [bool; LANES]| f32x8::from(bits.map(|b| if b { 1.0f32 } else { 0.0 })).cmp_ne(f32x8::ZERO);
        let [recharging, at_mine, sees_mine, drawn] = flags.map(mask);
        let got = perceived(
            env,
            &Readings {
                position: Vec2Lanes::new(x, y),
                to_base: Vec2Lanes::new(bx, by),
                base_distance: bd,
                sees_mine,
                mine_distance: d,
                walk_from: Vec2Lanes::new(fx, fy),
                turn: unit_at_angle_lanes(angle),
                drawn,
                drawn_heading: Vec2Lanes::new(nx, ny),
            },
        );
        for (l, s) in scratch.iter_mut().enumerate() {
            s.heading = got.heading.lane(l);
        }
        let senses = ExtractorSenses {
            recharging,
            energy,
            energy_max: f32x8::splat(r.energy_max),
            energy_to_base: got.energy_to_base,
            load,
            load_max: f32x8::splat(r.load_max),
            at_base: got.at_base,
            to_base: got.to_base,
            at_mine,
            sees_mine,
            closeness: got.closeness,
            to_mine: Vec2Lanes::select(sees_mine, Vec2Lanes::new(ox, oy).normalize_or_zero(), Vec2Lanes::zero()),
            heading: got.heading,
        };
        then(&self.tasks.evaluate_lanes(&senses))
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
        let (p, s, own, r) = (robot.position, robot.state, robot.own, &env.scenario.robots);
        let Reading { mines, base: (to_base, base_distance), walk } = read(env, p, s, own, rng);
        let got = perceived::<f32>(
            env,
            &Readings {
                position: p.into(),
                to_base: to_base.into(),
                base_distance,
                sees_mine: mines.sighting.is_some(),
                mine_distance: mines.sighting.map_or(0.0, |(d, _)| d),
                walk_from: walk.from.into(),
                turn: unit_at_angle(walk.angle).into(),
                drawn: walk.new.is_some(),
                drawn_heading: walk.new.unwrap_or(Vec2::ZERO).into(),
            },
        );
        let heading = got.heading.into();
        *scratch = perceived_scratch(&mines, heading);
        ExtractorPerception {
            current: s.activity,
            energy: own.energy,
            energy_max: r.energy_max,
            energy_to_base: got.energy_to_base,
            load: own.load,
            load_max: r.load_max,
            at_base: got.at_base,
            to_base: got.to_base.into(),
            at_mine: mines.at_mine != NO_MINE,
            mine: mines.sighting.map(|(_, offset)| MineSighting { offset, closeness: got.closeness }),
            heading,
        }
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
