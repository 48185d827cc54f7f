//! `extractor` — §4.2, on the extractor of §4.1 (Fig. 5): "In every simulation run, robots
//! efficiently explore the environment, slide around obstacles … When a robot finds an exploitable
//! mine, its interactive satisfaction increases and, as expected, neighbor robots are attracted,
//! and by propagation they attract remote robots. If a mine is empty or saturated, the robots
//! close to it emit a decreasing interactive satisfaction which repel new arriving robots."
//!
//! The built-in `extractor` scenario as it is (50 robots, 2000 steps, `α = 0.7`, three mines of
//! volume 40 on the left, the base on the right), in four arms: {`pixel`, `continuous`} ×
//! {`signals`, `no-signals`}, where `no-signals` is `features.signals = false` and nothing else
//! changes. When the caller sets `world.physics` (`--physics`, `--set world.physics=…`), only that
//! physics' two arms run. Run `i` of every arm has the seed `run_seed(seed, i)` (paired).
//!
//! Every measure is taken on the state at the end of a step ("step `t`" is the state after `t`
//! calls of [`Simulation::step`]; step 0 is the start). The measures are pure functions of those
//! per-step observations ([`RobotObs`], [`MineObs`]), so they are tested without a world.
//!
//! 1. **Exploration without pile-up.** A point is *near a wall* when it lies within [`NEAR`]
//!    (1 world unit) of an obstacle cell or of the map's edge:
//!    `raster.nearest_obstacle(p, 1.0).is_some()` (the raster counts every cell off the map as
//!    an obstacle, so the edge is included; a point exactly 1 away may go either way, and no cell
//!    centre is). At the steps `t = 200, 210, …, 2000`
//!    ([`EXPLORE_FROM`], every [`SAMPLE_EVERY`]), every robot whose activity is the explore task is
//!    one *explorer sample*; `explorer_near_share` is the share of explorer samples near a wall.
//!    `free_near_share` is the share of the map's free cells whose centre is near a wall (computed
//!    on the raster alone, the same for both physics). `pile_up_ratio` is
//!    `explorer_near_share / free_near_share`: 1 when explorers are spread like the free area, above
//!    when they crowd along walls (the claim read as: ≤ [`PILE_UP_LIMIT`], 2).
//! 2. **Recruitment and propagation.** For each mine `k`, `t0(k)` is the first step at which a robot
//!    is loading there (activity load-container with its `mine` = `k`); the *first loader* is the
//!    lowest id loading at `k` at `t0(k)`. A mine with a `t0` is *found* (`mines_found`). A robot
//!    *reaches* `k` at the first step `t` in `[t0(k), t0(k) + 200]` ([`RECRUIT_WINDOW`]) at which
//!    its centre is in `k`'s disc (distance ≤ radius); `arrivals` counts, summed over the mines, the
//!    robots other than the first loader that reach their mine so (each robot at most once a mine).
//!    A robot *follows a call* at step `t` when its activity is altruism and the signal it follows
//!    (`RobotState::followed`) has `sign > 0` (a rising, attractive signal). The signal's emitter
//!    is classified by the emitter's state at step `t − 1` (the state whose signal the follower
//!    perceived during step `t`): a *relay* if the emitter itself followed a call then, a *loader
//!    at `k`* if it was loading at mine `k` then. An arrival at `k` at step `t_a` is `via_relay` if
//!    at some step in `[t0(k), t_a]` the robot followed a call whose emitter was a relay (any relay:
//!    a chain is not traced back to its mine), else `direct` if at some step in that interval it
//!    followed a call whose emitter was a loader at `k`; otherwise it was not recruited (it
//!    explored into the disc, or moved to a mine it perceived). `via_relay + direct ≤ arrivals`.
//!    `peak_heading` is the largest number, over all steps, of robots at once that are at a usable
//!    mine (their `mine` is set: the disc of a mine with volume left), or moving to a mine, or
//!    following a call. `peak_at_one_mine` is the largest number of robots at once at one usable
//!    mine, over all steps; `crowded_samples` counts the steps `t = 10, 20, …, 2000` at which some
//!    usable mine holds ≥ [`CROWD`] (3) robots.
//! 3. **Repulsion from an empty mine.** A robot *arrives at an empty mine* at step `t` when its
//!    centre is in the mine's disc at step `t`, was not at step `t − 1`, and the mine's volume was 0
//!    at step `t − 1` (so a robot already inside when the mine runs dry does not count; a robot
//!    that leaves and enters again counts again). `empty_arrivals` counts them over the run, over
//!    the mines; `empty_mine_steps` counts the (mine, step) pairs `t = 1…2000` whose mine was empty
//!    at `t − 1`, the exposure; `mines_emptied` the mines empty at the horizon and `first_empty`
//!    the first step at which a mine was empty.
//! 4. **Delivered volume** at the horizon, `metrics().delivered`.
//!
//! The claims (in `summary.json`, each as measured): `explorers_not_piled` — the mean
//! `pile_up_ratio` of every arm is ≤ 2; `signals_deliver_1_5x` — for every physics run, the mean
//! delivered volume with signals is ≥ 1.5 × that without ([`DELIVERY_FACTOR`]);
//! `recruitment_seen` — in every `signals` arm, the mean of `crowded_samples` is > 0;
//! `empty_mine_repels` — for every physics run, the mean `empty_arrivals` is lower with signals
//! than without. A claim is also listed in `claims_untested` when there was nothing to measure it
//! on: `empty_mine_repels` when in some arm no mine ran out in any run (it then reads `false`).

use altruist_model::{Activity, ExtractorTask, Features, Vec2};
use altruist_sim::{NO_MINE, PhysicsKind, Raster, RobotState, Scenario, Simulation, World};
use serde::Serialize;

use crate::experiment::{Context, ExperimentError, ExperimentReport, Header, build, to_json, unknown_knob};
use crate::measures::{Stats, clean};
use crate::output::Table;
use crate::overrides::split_assignment;
use crate::stats::improvement;

/// "Near a wall": within this distance of an obstacle cell or the edge, world units.
pub const NEAR: f32 = 1.0;
/// First step of the exploration samples.
pub const EXPLORE_FROM: u64 = 200;
/// Sampling period of the exploration and crowding samples, steps.
pub const SAMPLE_EVERY: u64 = 10;
/// Steps after a mine's first loading within which arrivals count.
pub const RECRUIT_WINDOW: u64 = 200;
/// Robots at one mine that make a crowded sample.
pub const CROWD: u32 = 3;
/// The largest `pile_up_ratio` that reads as "no pile-up".
pub const PILE_UP_LIMIT: f64 = 2.0;
/// The delivery factor of signals over no signals that the claim is read as.
pub const DELIVERY_FACTOR: f64 = 1.5;

/// Whether `p` lies within [`NEAR`] of an obstacle cell or the map's edge.
pub fn near_wall(raster: &Raster, p: Vec2) -> bool {
    raster.nearest_obstacle(p, NEAR).is_some()
}

/// The share of the free cells of `raster` whose centre is near a wall ([`near_wall`]).
pub fn free_near_share(raster: &Raster) -> f64 {
    let (mut free, mut near) = (0u64, 0u64);
    for y in 0..raster.height() {
        for x in 0..raster.width() {
            if raster.is_blocked(x as i64, y as i64) {
                continue;
            }
            free += 1;
            near += near_wall(raster, raster.cell_centre(x, y)) as u64;
        }
    }
    if free == 0 { 0.0 } else { near as f64 / free as f64 }
}

/// One robot at the end of a step, as the measures see it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotObs {
    /// Centre.
    pub position: [f32; 2],
    /// Its activity.
    pub activity: Activity,
    /// The emitter of the call it follows (see [`following_call`]).
    pub call: Option<u32>,
    /// The usable mine it stands in (`ExtractorState::mine`; [`NO_MINE`] for none).
    pub mine: u32,
}

/// One mine at the end of a step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MineObs {
    /// Centre.
    pub position: [f32; 2],
    /// Radius.
    pub radius: f32,
    /// Volume left.
    pub volume: f32,
}

impl MineObs {
    fn holds(&self, p: [f32; 2]) -> bool {
        (p[0] - self.position[0]).hypot(p[1] - self.position[1]) <= self.radius
    }
}

/// The emitter a robot in state `s` follows when it follows a call: altruism toward a signal
/// whose `S(ΔI) > 0`.
pub fn following_call(s: &RobotState) -> Option<u32> {
    match (s.activity, s.followed) {
        (Activity::Altruism, Some(f)) if f.sign > 0.0 => Some(f.source),
        _ => None,
    }
}

/// Every robot of `sim`, in id order, into `out`.
pub fn observe_robots(sim: &Simulation, out: &mut Vec<RobotObs>) {
    out.clear();
    out.extend(sim.robots().by_id().map(|(p, s, own)| RobotObs {
        position: [p.x, p.y],
        activity: s.activity,
        call: following_call(s),
        mine: own.mine,
    }));
}

/// Every mine of `world`, into `out`.
pub fn observe_mines(world: &World, out: &mut Vec<MineObs>) {
    out.clear();
    out.extend(world.mines.iter().map(|m| MineObs {
        position: [m.position.x, m.position.y],
        radius: m.radius,
        volume: m.volume,
    }));
}

/// Measure 1's count: explorer samples, and those near a wall.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PileUp {
    /// Explorer samples.
    pub samples: u64,
    /// Of them, near a wall.
    pub near: u64,
}

impl PileUp {
    /// Adds the explorers of one sampled step.
    pub fn add(&mut self, raster: &Raster, robots: &[RobotObs]) {
        let explore = Activity::Task(ExtractorTask::Explore.id());
        for r in robots.iter().filter(|r| r.activity == explore) {
            self.samples += 1;
            self.near += near_wall(raster, Vec2::from(r.position)) as u64;
        }
    }

    /// The share of explorer samples near a wall (`None` without samples).
    pub fn share(&self) -> Option<f64> {
        (self.samples > 0).then(|| self.near as f64 / self.samples as f64)
    }
}

/// What measures 2 and 3 counted over a run (see the module doc).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Counts {
    /// Per mine: the first loading step `t0`.
    pub first_load: Vec<Option<u64>>,
    /// Mines with a first loading step.
    pub mines_found: u32,
    /// Robots (not the first loader) that reached a found mine within the window, over the mines.
    pub arrivals: u32,
    /// Of them, followed a relay's call in `[t0, arrival]`.
    pub via_relay: u32,
    /// Of them, not via a relay, followed the call of a loader at that mine.
    pub direct: u32,
    /// Most robots at once at a usable mine, moving to a mine or following a call.
    pub peak_heading: u32,
    /// Most robots at once at one usable mine.
    pub peak_at_one_mine: u32,
    /// Sampled steps with ≥ `crowd` robots at one usable mine.
    pub crowded_samples: u32,
    /// Entries into the disc of a mine that was empty.
    pub empty_arrivals: u32,
    /// (mine, step) pairs whose mine was empty at the step before.
    pub empty_mine_steps: u64,
    /// Mines empty at the last step observed.
    pub mines_emptied: u32,
    /// First step at which a mine was empty.
    pub first_empty: Option<u64>,
}

/// Measures 2 and 3, fed the observations of every step in order.
#[derive(Debug, Clone)]
pub struct Tracker {
    window: u64,
    sample_every: u64,
    crowd: u32,
    prev_robots: Vec<RobotObs>,
    prev_mines: Vec<MineObs>,
    /// Per mine: `(t0, first loader)`.
    first: Vec<Option<(u64, u32)>>,
    /// Per mine, per robot: reached within the window (or is the first loader).
    reached: Vec<Vec<bool>>,
    /// Per mine, per robot: followed a relay since `t0`.
    relay: Vec<Vec<bool>>,
    /// Per mine, per robot: followed a loader at that mine since `t0`.
    loader: Vec<Vec<bool>>,
    counts: Counts,
}

/// Who emitted a followed call, as the follower perceived it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Emitter {
    Relay,
    Loader(u32),
    Other,
}

impl Tracker {
    /// A tracker starting from the observations of step 0; arrivals count within `window` steps
    /// of a first loading, and crowding is sampled every `sample_every` steps, at `crowd` robots.
    pub fn new(robots: &[RobotObs], mines: &[MineObs], window: u64, sample_every: u64, crowd: u32) -> Tracker {
        let (n, m) = (robots.len(), mines.len());
        Tracker {
            window,
            sample_every: sample_every.max(1),
            crowd,
            prev_robots: robots.to_vec(),
            prev_mines: mines.to_vec(),
            first: vec![None; m],
            reached: vec![vec![false; n]; m],
            relay: vec![vec![false; n]; m],
            loader: vec![vec![false; n]; m],
            counts: Counts { first_load: vec![None; m], ..Counts::default() },
        }
    }

    fn emitter(&self, source: u32) -> Emitter {
        let load = Activity::Task(ExtractorTask::LoadContainer.id());
        match self.prev_robots.get(source as usize) {
            Some(e) if e.activity == Activity::Altruism && e.call.is_some() => Emitter::Relay,
            Some(e) if e.activity == load && e.mine != NO_MINE => Emitter::Loader(e.mine),
            _ => Emitter::Other,
        }
    }

    /// The observations of step `t` (steps 1, 2, … in order).
    pub fn observe(&mut self, t: u64, robots: &[RobotObs], mines: &[MineObs]) {
        let load = Activity::Task(ExtractorTask::LoadContainer.id());
        let to_mine = Activity::Task(ExtractorTask::MoveToMine.id());
        let c = &mut self.counts;

        // First loadings.
        for k in 0..mines.len().min(self.first.len()) {
            if self.first[k].is_none()
                && let Some(i) = robots.iter().position(|r| r.activity == load && r.mine == k as u32)
            {
                self.first[k] = Some((t, i as u32));
                self.reached[k][i] = true;
                c.first_load[k] = Some(t);
                c.mines_found += 1;
            }
        }

        // Calls followed, and arrivals within the window.
        let emitters: Vec<Option<Emitter>> = robots.iter().map(|r| r.call.map(|s| self.emitter(s))).collect();
        let c = &mut self.counts;
        for (k, mine) in mines.iter().enumerate().take(self.first.len()) {
            let Some((t0, _)) = self.first[k] else { continue };
            if t > t0 + self.window {
                continue;
            }
            for (i, r) in robots.iter().enumerate().take(self.reached[k].len()) {
                if self.reached[k][i] {
                    continue;
                }
                match emitters[i] {
                    Some(Emitter::Relay) => self.relay[k][i] = true,
                    Some(Emitter::Loader(j)) if j == k as u32 => self.loader[k][i] = true,
                    _ => {}
                }
                if mine.holds(r.position) {
                    self.reached[k][i] = true;
                    c.arrivals += 1;
                    if self.relay[k][i] {
                        c.via_relay += 1;
                    } else if self.loader[k][i] {
                        c.direct += 1;
                    }
                }
            }
        }

        // Robots at or heading to a mine, and at each mine.
        let heading =
            robots.iter().filter(|r| r.mine != NO_MINE || r.activity == to_mine || r.call.is_some()).count() as u32;
        c.peak_heading = c.peak_heading.max(heading);
        let mut at = vec![0u32; mines.len()];
        for r in robots {
            if let Some(a) = at.get_mut(r.mine as usize) {
                *a += 1;
            }
        }
        let most = at.iter().copied().max().unwrap_or(0);
        c.peak_at_one_mine = c.peak_at_one_mine.max(most);
        if t.is_multiple_of(self.sample_every) && most >= self.crowd {
            c.crowded_samples += 1;
        }

        // Entries into empty mines.
        for (k, mine) in mines.iter().enumerate() {
            let Some(before) = self.prev_mines.get(k) else { continue };
            if before.volume > 0.0 {
                continue;
            }
            c.empty_mine_steps += 1;
            for (r, p) in robots.iter().zip(&self.prev_robots) {
                if mine.holds(r.position) && !before.holds(p.position) {
                    c.empty_arrivals += 1;
                }
            }
        }
        if c.first_empty.is_none() && mines.iter().any(|m| m.volume <= 0.0) {
            c.first_empty = Some(t);
        }
        c.mines_emptied = mines.iter().filter(|m| m.volume <= 0.0).count() as u32;

        self.prev_robots.clear();
        self.prev_robots.extend_from_slice(robots);
        self.prev_mines.clear();
        self.prev_mines.extend_from_slice(mines);
    }

    /// The counts so far.
    pub fn counts(&self) -> &Counts {
        &self.counts
    }
}

/// One run.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// Measure 1's samples.
    pub pile_up: PileUp,
    /// The free area's share near a wall.
    pub free_near_share: f64,
    /// Measures 2 and 3.
    pub counts: Counts,
    /// Delivered at the base by the horizon.
    pub delivered: f64,
    /// Overlaps seen (must be 0).
    pub overlaps: u64,
}

impl Outcome {
    /// `explorer_near_share / free_near_share`.
    pub fn pile_up_ratio(&self) -> Option<f64> {
        self.pile_up.share().filter(|_| self.free_near_share > 0.0).map(|s| s / self.free_near_share)
    }
}

/// Runs `sim` to its scenario's horizon, measuring.
pub fn measure(sim: &mut Simulation) -> Outcome {
    let horizon = sim.scenario().steps;
    let free = free_near_share(&sim.world().raster);
    let (mut robots, mut mines) = (Vec::new(), Vec::new());
    observe_robots(sim, &mut robots);
    observe_mines(sim.world(), &mut mines);
    let mut tracker = Tracker::new(&robots, &mines, RECRUIT_WINDOW, SAMPLE_EVERY, CROWD);
    let mut pile_up = PileUp::default();
    while sim.step_count() < horizon {
        sim.step(&mut ());
        let t = sim.step_count();
        observe_robots(sim, &mut robots);
        observe_mines(sim.world(), &mut mines);
        tracker.observe(t, &robots, &mines);
        if t >= EXPLORE_FROM && t.is_multiple_of(SAMPLE_EVERY) {
            pile_up.add(&sim.world().raster, &robots);
        }
    }
    let m = sim.metrics();
    Outcome {
        pile_up,
        free_near_share: free,
        counts: tracker.counts().clone(),
        delivered: m.delivered,
        overlaps: m.overlaps,
    }
}

/// An arm: a physics, with or without signals.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Arm {
    /// How moves are executed.
    pub physics: PhysicsKind,
    /// `features.signals`.
    pub signals: bool,
}

impl Arm {
    /// Its name, `pixel/signals` and so on.
    pub fn name(self) -> String {
        format!("{}/{}", physics_name(self.physics), if self.signals { "signals" } else { "no-signals" })
    }
}

/// The name of a physics as the scenario key spells it.
pub fn physics_name(p: PhysicsKind) -> &'static str {
    match p {
        PhysicsKind::Continuous => "continuous",
        PhysicsKind::Periodic => "periodic",
        PhysicsKind::Pixel => "pixel",
    }
}

/// The arms: both physics (pixel first), or only `set` when the caller set one.
pub fn arms(set: Option<PhysicsKind>) -> Vec<Arm> {
    let physics = match set {
        Some(p) => vec![p],
        None => vec![PhysicsKind::Pixel, PhysicsKind::Continuous],
    };
    physics.into_iter().flat_map(|physics| [true, false].map(|signals| Arm { physics, signals })).collect()
}

#[derive(Debug, Serialize)]
struct ArmSummary {
    arm: String,
    physics: &'static str,
    signals: bool,
    features: Features,
    runs: usize,
    free_near_share: f64,
    explorer_near_share: Stats,
    pile_up_ratio: Stats,
    mines_found: Stats,
    arrivals: Stats,
    via_relay: Stats,
    direct: Stats,
    peak_heading: Stats,
    peak_at_one_mine: Stats,
    crowded_samples: Stats,
    empty_arrivals: Stats,
    empty_mine_steps: Stats,
    /// `1000·Σ empty_arrivals / Σ empty_mine_steps` over the runs.
    empty_arrivals_per_1000_empty_steps: Option<f64>,
    mines_emptied: Stats,
    runs_with_an_empty_mine: usize,
    delivered: Stats,
    overlaps: u64,
}

#[derive(Debug, Serialize)]
struct PhysicsSummary {
    physics: &'static str,
    delivered_signals: Option<f64>,
    delivered_no_signals: Option<f64>,
    /// Mean with signals / mean without, Fieller's 95 % interval.
    delivered_ratio: Option<f64>,
    delivered_ratio_ci95_low: Option<f64>,
    delivered_ratio_ci95_high: Option<f64>,
    empty_arrivals_signals: Option<f64>,
    empty_arrivals_no_signals: Option<f64>,
}

#[derive(Debug, Serialize)]
struct Claims {
    explorers_not_piled: bool,
    signals_deliver_1_5x: bool,
    recruitment_seen: bool,
    empty_mine_repels: bool,
}

#[derive(Debug, Serialize)]
struct ExtractorSummary {
    #[serde(flatten)]
    header: Header,
    scenario: String,
    robots: u32,
    horizon: u64,
    initial_mine_volume: f64,
    near: f64,
    explore_from: u64,
    sample_every: u64,
    recruit_window: u64,
    crowd: u32,
    definitions: Definitions,
    arms: Vec<ArmSummary>,
    physics: Vec<PhysicsSummary>,
    claims: Claims,
    /// Claims with nothing to measure them on (no mine ran out in an arm of a physics).
    claims_untested: Vec<&'static str>,
}

#[derive(Debug, Serialize)]
struct Definitions {
    pile_up_ratio: &'static str,
    arrivals: &'static str,
    via_relay: &'static str,
    direct: &'static str,
    peak_heading: &'static str,
    crowded_samples: &'static str,
    empty_arrivals: &'static str,
    claims: &'static str,
}

const DEFINITIONS: Definitions = Definitions {
    pile_up_ratio: "share of explorer samples (steps 200, 210, …, horizon) whose centre is within 1 unit of an \
                    obstacle cell or the map's edge, over the share of free cells whose centre is",
    arrivals: "robots other than the first loader whose centre enters a mine's disc within 200 steps of the mine's \
               first loading step, each robot once a mine, summed over the mines",
    via_relay: "arrivals that, between the mine's first loading and their arrival, followed an attractive call \
                whose emitter was itself following a call (at the step before)",
    direct: "arrivals not via a relay that followed the call of a robot loading at that mine",
    peak_heading: "most robots at once at a usable mine, moving to a mine or following an attractive call",
    crowded_samples: "steps 10, 20, …, horizon at which one usable mine holds 3 robots or more",
    empty_arrivals: "entries of a robot's centre into the disc of a mine whose volume was 0 at the step before",
    claims: "explorers_not_piled: mean pile_up_ratio <= 2 in every arm; signals_deliver_1_5x: mean delivered with \
             signals >= 1.5 x without, every physics; recruitment_seen: mean crowded_samples > 0 in every signals \
             arm; empty_mine_repels: mean empty_arrivals lower with signals than without, every physics",
};

const PAPER: &str = "§4.2: robots explore and slide around obstacles; at an exploitable mine I rises and attracts \
                     neighbours, who by propagation attract remote robots; at an empty or saturated mine I falls and \
                     repels new arrivals (no numbers given)";

fn stats_of(results: &[(u64, Outcome)], f: impl Fn(&Outcome) -> Option<f64>) -> Stats {
    Stats::of(&results.iter().filter_map(|(_, o)| f(o)).collect::<Vec<_>>())
}

pub(crate) fn run(ctx: &Context<'_>) -> Result<ExperimentReport, ExperimentError> {
    let builtin = Scenario::builtin("extractor").unwrap_or_else(altruist_sim::scenario::extractor);
    let default_physics = builtin.world.physics;
    let prepared =
        ctx.prepare("extractor", builtin, &[("features.signals", "the arms switch the signals on and off")])?;
    if let Some((k, v)) = prepared.knobs.first() {
        return Err(unknown_knob("extractor", k, v, "none"));
    }
    let base = prepared.scenario;
    let physics_set = ctx.opts.overrides.iter().any(|a| split_assignment(a).is_ok_and(|(k, _)| k == "world.physics"))
        || base.world.physics != default_physics;
    let arms = arms(physics_set.then_some(base.world.physics));

    let mut outcomes: Vec<Vec<(u64, Outcome)>> = Vec::new();
    for arm in &arms {
        let name = arm.name();
        outcomes.push(ctx.batch(&format!("extractor {name}"), |run, seed| {
            let mut s = base.clone();
            s.seed = seed;
            s.world.physics = arm.physics;
            s.features.signals = arm.signals;
            let mut sim = build(&s, &name, run, seed)?;
            Ok((seed, measure(&mut sim)))
        })?);
    }

    let mut runs = Table::new([
        "arm",
        "physics",
        "signals",
        "run",
        "seed",
        "explorer_samples",
        "explorer_near_share",
        "free_near_share",
        "pile_up_ratio",
        "mines_found",
        "arrivals",
        "via_relay",
        "direct",
        "peak_heading",
        "peak_at_one_mine",
        "crowded_samples",
        "empty_arrivals",
        "empty_mine_steps",
        "mines_emptied",
        "first_empty",
        "delivered",
        "overlaps",
    ])?;
    let mut rows = Vec::new();
    for (arm, results) in arms.iter().zip(&outcomes) {
        for (i, (seed, o)) in results.iter().enumerate() {
            let c = &o.counts;
            runs.push_row(vec![
                arm.name().into(),
                physics_name(arm.physics).into(),
                arm.signals.into(),
                i.into(),
                (*seed).into(),
                o.pile_up.samples.into(),
                o.pile_up.share().into(),
                o.free_near_share.into(),
                o.pile_up_ratio().into(),
                c.mines_found.into(),
                c.arrivals.into(),
                c.via_relay.into(),
                c.direct.into(),
                c.peak_heading.into(),
                c.peak_at_one_mine.into(),
                c.crowded_samples.into(),
                c.empty_arrivals.into(),
                c.empty_mine_steps.into(),
                c.mines_emptied.into(),
                c.first_empty.into(),
                o.delivered.into(),
                o.overlaps.into(),
            ])?;
        }
        let (arrivals, exposure): (u64, u64) = results
            .iter()
            .fold((0, 0), |(a, e), (_, o)| (a + o.counts.empty_arrivals as u64, e + o.counts.empty_mine_steps));
        let mut s = base.features;
        s.signals = arm.signals;
        rows.push(ArmSummary {
            arm: arm.name(),
            physics: physics_name(arm.physics),
            signals: arm.signals,
            features: s,
            runs: results.len(),
            free_near_share: results.first().map_or(0.0, |(_, o)| o.free_near_share),
            explorer_near_share: stats_of(results, |o| o.pile_up.share()),
            pile_up_ratio: stats_of(results, Outcome::pile_up_ratio),
            mines_found: stats_of(results, |o| Some(o.counts.mines_found.into())),
            arrivals: stats_of(results, |o| Some(o.counts.arrivals.into())),
            via_relay: stats_of(results, |o| Some(o.counts.via_relay.into())),
            direct: stats_of(results, |o| Some(o.counts.direct.into())),
            peak_heading: stats_of(results, |o| Some(o.counts.peak_heading.into())),
            peak_at_one_mine: stats_of(results, |o| Some(o.counts.peak_at_one_mine.into())),
            crowded_samples: stats_of(results, |o| Some(o.counts.crowded_samples.into())),
            empty_arrivals: stats_of(results, |o| Some(o.counts.empty_arrivals.into())),
            empty_mine_steps: stats_of(results, |o| Some(o.counts.empty_mine_steps as f64)),
            empty_arrivals_per_1000_empty_steps: (exposure > 0).then(|| 1000.0 * arrivals as f64 / exposure as f64),
            mines_emptied: stats_of(results, |o| Some(o.counts.mines_emptied.into())),
            runs_with_an_empty_mine: results.iter().filter(|(_, o)| o.counts.first_empty.is_some()).count(),
            delivered: stats_of(results, |o| Some(o.delivered)),
            overlaps: results.iter().map(|(_, o)| o.overlaps).sum(),
        });
    }

    // Per physics: signals against no signals.
    let mut physics = Vec::new();
    // `arms` lists each physics' signals arm, then its no-signals arm.
    for (i, pair) in arms.chunks(2).enumerate() {
        let [with, _] = pair else { continue };
        let (w, wo) = (2 * i, 2 * i + 1);
        let delivered = |k: usize| outcomes[k].iter().map(|(_, o)| o.delivered).collect::<Vec<_>>();
        let ratio = improvement(&delivered(wo), &delivered(w)).ok();
        let (mw, mwo) = (rows[w].delivered.mean, rows[wo].delivered.mean);
        physics.push(PhysicsSummary {
            physics: physics_name(with.physics),
            delivered_signals: mw,
            delivered_no_signals: mwo,
            delivered_ratio: match (mw, mwo) {
                (Some(a), Some(b)) if b != 0.0 => Some(a / b),
                _ => None,
            },
            delivered_ratio_ci95_low: ratio.map(|r| 1.0 - r.ci95.high / 100.0),
            delivered_ratio_ci95_high: ratio.map(|r| 1.0 - r.ci95.low / 100.0),
            empty_arrivals_signals: rows[w].empty_arrivals.mean,
            empty_arrivals_no_signals: rows[wo].empty_arrivals.mean,
        });
    }
    let claims = Claims {
        explorers_not_piled: rows.iter().all(|r| r.pile_up_ratio.mean.is_some_and(|m| m <= PILE_UP_LIMIT)),
        signals_deliver_1_5x: !physics.is_empty()
            && physics.iter().all(|p| p.delivered_ratio.is_some_and(|r| r >= DELIVERY_FACTOR)),
        recruitment_seen: rows.iter().filter(|r| r.signals).all(|r| r.crowded_samples.mean.is_some_and(|m| m > 0.0)),
        empty_mine_repels: !physics.is_empty()
            && physics.iter().all(|p| match (p.empty_arrivals_signals, p.empty_arrivals_no_signals) {
                (Some(a), Some(b)) => a < b,
                _ => false,
            }),
    };

    let emptied_everywhere = rows.iter().all(|r| r.runs_with_an_empty_mine > 0);
    let claims_untested: Vec<&'static str> = if emptied_everywhere { Vec::new() } else { vec!["empty_mine_repels"] };

    let mut t = Table::new([
        "arm",
        "runs",
        "explorers near wall %",
        "pile-up ratio",
        "mines found",
        "arrivals ≤200",
        "via relay",
        "direct",
        "peak heading",
        "steps ≥3 at a mine",
        "empty-mine arrivals",
        "runs mine emptied",
        "delivered",
    ])?;
    for r in &rows {
        t.push_row(vec![
            r.arm.clone().into(),
            r.runs.into(),
            r.explorer_near_share.mean.map(|m| 100.0 * m).into(),
            r.pile_up_ratio.text(2).into(),
            r.mines_found.mean.into(),
            r.arrivals.text(1).into(),
            r.via_relay.text(1).into(),
            r.direct.text(1).into(),
            r.peak_heading.mean.into(),
            r.crowded_samples.text(1).into(),
            r.empty_arrivals.text(1).into(),
            r.runs_with_an_empty_mine.into(),
            r.delivered.text(1).into(),
        ])?;
    }
    let free = rows.first().map_or(0.0, |r| r.free_near_share);
    let mut text_table = format!(
        "extractor (§4.2): {} robots, {}, {} steps, α = {}; mean [95% CI] per run; free area near a wall: {:.1} %\n{}",
        base.robots.count,
        base.name,
        base.steps,
        clean(base.model.alpha),
        100.0 * free,
        t.render_text(1),
    );
    for p in &physics {
        let ci = match (p.delivered_ratio_ci95_low, p.delivered_ratio_ci95_high) {
            (Some(l), Some(h)) => format!(" [{l:.2}, {h:.2}]"),
            _ => String::new(),
        };
        text_table.push_str(&format!(
            "{}: delivered signals / no-signals = {}{ci}\n",
            p.physics,
            p.delivered_ratio.map_or("–".into(), |r| format!("{r:.2}")),
        ));
    }
    text_table.push_str(&format!(
        "claims: explorers_not_piled {}, signals_deliver_1_5x {}, recruitment_seen {}, empty_mine_repels {}\n",
        claims.explorers_not_piled, claims.signals_deliver_1_5x, claims.recruitment_seen, claims.empty_mine_repels
    ));
    if !emptied_everywhere {
        text_table.push_str(
            "empty_mine_repels is untested: in some arm no mine ran out in any run (see runs mine emptied)\n",
        );
    }

    let summary = ExtractorSummary {
        header: ctx.header("extractor", PAPER),
        scenario: base.name.clone(),
        robots: base.robots.count,
        horizon: base.steps,
        initial_mine_volume: base.world.mines.iter().map(|m| m.volume as f64).sum(),
        near: clean(NEAR),
        explore_from: EXPLORE_FROM,
        sample_every: SAMPLE_EVERY,
        recruit_window: RECRUIT_WINDOW,
        crowd: CROWD,
        definitions: DEFINITIONS,
        arms: rows,
        physics,
        claims,
        claims_untested,
    };
    Ok(ExperimentReport { name: "extractor".into(), text_table, summary: to_json(&summary)?, runs, scenario: base })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn explore() -> Activity {
        Activity::Task(ExtractorTask::Explore.id())
    }

    #[test]
    fn free_area_share_by_hand() {
        // 5×5 open: the 16 border cells' centres are 0.5 from the edge, the inner 3×3 are 1.5.
        let open = Raster::from_ascii(&["....."; 5], 1.0).unwrap();
        assert_eq!(free_near_share(&open), 16.0 / 25.0);
        // 7×7 with the centre blocked: 24 border cells, and the centre's 8 neighbours (0.5 and
        // √0.5 from it); the 16 cells of the ring between are 1.5 from both: 32 of 48.
        let rows = [".......", ".......", ".......", "...#...", ".......", ".......", "......."];
        let r = Raster::from_ascii(&rows, 1.0).unwrap();
        assert_eq!(free_near_share(&r), 32.0 / 48.0);
        // Points: 0.9 from the left edge is near, 1.1 is not; 0.9 left of the obstacle's face.
        assert!(near_wall(&r, Vec2::new(0.9, 5.5)));
        assert!(!near_wall(&r, Vec2::new(1.1, 5.5)));
        assert!(near_wall(&r, Vec2::new(2.1, 3.5)));
        assert!(!near_wall(&r, Vec2::new(1.9, 3.5)));
        // Just inside and just outside 1 unit of the edge. (At exactly 1 the raster's fast path
        // answers "clear" where its scan would count it; no cell centre is ever exactly 1 away.)
        assert!(near_wall(&open, Vec2::new(0.99, 2.5)));
        assert!(!near_wall(&open, Vec2::new(1.01, 2.5)));
        let mut p = PileUp::default();
        let at = |x: f32, y: f32, activity| RobotObs { position: [x, y], activity, call: None, mine: NO_MINE };
        p.add(&r, &[at(0.5, 0.5, explore()), at(1.5, 5.5, explore()), at(0.5, 3.5, Activity::Altruism)]);
        assert_eq!(p, PileUp { samples: 2, near: 1 });
        assert_eq!(p.share(), Some(0.5));
        assert_eq!(PileUp::default().share(), None);
    }

    #[test]
    fn recruitment_counter_on_a_hand_made_run() {
        let load = Activity::Task(ExtractorTask::LoadContainer.id());
        let far = |x: f32| RobotObs { position: [x, 50.0], activity: explore(), call: None, mine: NO_MINE };
        let follow = |x: f32, source: u32| RobotObs { call: Some(source), activity: Activity::Altruism, ..far(x) };
        let at0 = |activity| RobotObs { position: [10.0, 10.0], activity, call: None, mine: 0 };
        let in_empty = RobotObs { position: [30.0, 10.0], ..far(0.0) };
        let mine0 = MineObs { position: [10.0, 10.0], radius: 2.0, volume: 5.0 };
        let empty1 = MineObs { position: [30.0, 10.0], radius: 2.0, volume: 0.0 };
        let mines = [mine0, empty1];
        // Robots 0..=4; window 5 steps, crowding sampled every 2 steps.
        let start = [far(60.0), far(70.0), far(80.0), far(90.0), far(40.0)];
        let mut tr = Tracker::new(&start, &mines, 5, 2, 3);
        // Step 1: robot 0 loads at mine 0; robot 1 follows robot 0 (not yet loading at step 0).
        tr.observe(1, &[at0(load), follow(70.0, 0), far(80.0), far(90.0), far(40.0)], &mines);
        assert_eq!(tr.counts().first_load, vec![Some(1), None]);
        // Step 2: robot 1 follows the loader (direct); robot 2 follows robot 1, a relay at step 1;
        // robot 4 enters the empty mine.
        tr.observe(2, &[at0(load), follow(60.0, 0), follow(70.0, 1), far(90.0), in_empty], &mines);
        // Step 3: robot 1 reaches mine 0, directly recruited.
        tr.observe(3, &[at0(load), at0(Activity::Altruism), follow(60.0, 1), far(90.0), in_empty], &mines);
        assert_eq!((tr.counts().arrivals, tr.counts().direct, tr.counts().via_relay), (1, 1, 0));
        // Step 4: robot 2 reaches it (via a relay); robot 4 leaves the empty mine.
        tr.observe(4, &[at0(load), at0(load), at0(Activity::Altruism), far(90.0), far(40.0)], &mines);
        // Step 5: robot 4 enters the empty mine again.
        tr.observe(5, &[at0(load), at0(load), at0(load), far(90.0), in_empty], &mines);
        // Step 7, past the window (t0 + 5 = 6): robot 3 arrives but does not count.
        tr.observe(6, &[at0(load), at0(load), at0(load), far(90.0), in_empty], &mines);
        tr.observe(7, &[at0(load), at0(load), at0(load), at0(explore()), in_empty], &mines);
        let c = tr.counts();
        assert_eq!(c.mines_found, 1);
        assert_eq!((c.arrivals, c.via_relay, c.direct), (2, 1, 1));
        // Step 1: robot 0 at the mine and robot 1 following = 2; step 2: 3 (0 at, 1 and 2 follow);
        // step 3: 0 and 1 at the mine, 2 follows = 3; step 7: 4 at the mine.
        assert_eq!(c.peak_heading, 4);
        assert_eq!(c.peak_at_one_mine, 4);
        // Sampled at steps 2, 4, 6: 3 robots at mine 0 at steps 4 and 6.
        assert_eq!(c.crowded_samples, 2);
        // Robot 4 entered the empty mine at steps 2 and 5; mine 1 was empty at steps 0…6.
        assert_eq!(c.empty_arrivals, 2);
        assert_eq!(c.empty_mine_steps, 7);
        assert_eq!((c.mines_emptied, c.first_empty), (1, Some(1)));
    }

    #[test]
    fn arms_follow_the_physics_set() {
        assert_eq!(
            arms(None).iter().map(|a| a.name()).collect::<Vec<_>>(),
            ["pixel/signals", "pixel/no-signals", "continuous/signals", "continuous/no-signals"]
        );
        assert_eq!(arms(Some(PhysicsKind::Pixel)).len(), 2);
    }
}
