//! Flocking as a [`Behaviour`] of the library: krABMaga's flockers (krABMaga/examples,
//! `flockers/src/model/bird.rs`), run by `altruist_sim::Simulation` in a periodic world
//! (`world.physics = "periodic"`: birds are points, moves and neighbour queries wrap).
//!
//! Every bird senses the birds within the vision as they were at the end of the last step (the
//! step is synchronous, like krABMaga's double-buffered field). With `o` the offset from the bird
//! to a neighbour and `N` their number:
//!
//! - cohesion `Σo/N/10` (toward the neighbours), avoidance `−400·Σ o·(1/(|o|⁴+1))/N` (away from the
//!   close ones), consistency `Σ last_j/N²` (their last moves);
//! - the three are combined as Algorithm 1's line 9, `altruist_model::combine`
//!   (`γ1·V_goal + γ2·V_obs + γ3·V_alt`, the weights as the gains), and with `randomness` (0.05 × a
//!   random unit vector) and `momentum` (its own last move) give the flock task's goal vector,
//!   normalised;
//! - the step runs Algorithm 1 with that single task: `V = γ1·V_goal` (no obstacles, no signals,
//!   `γ1 = 1`), and the bird moves `speed = 0.7` along it, across the wrap.

use altruist_sim::StepRng;
use altruist_sim::fast::{Batches, InBatchesAndLanes, Lanes};
use altruist_sim::model::fast::lanes::{Lane, Vec2Lanes};
use altruist_sim::model::fast::motion::combine_lanes;
use altruist_sim::model::fast::selection::TaskLanes;
use altruist_sim::model::{Activity, Candidate, Features, Interaction, ModelParams, PersonalRule, TaskInfo, TaskSet};
use altruist_sim::scenario::PhysicsKind;
use altruist_sim::{
    Behaviour, Counts, Effects, Env, Isa, LANES, LaneRobots, MapSpec, Moved, NeighbourGrid, Neighbours, RobotId,
    RobotParams, RobotState, RobotsView, Scenario, SenseBatch, Sensing, SimError, Simulation, StartSpec, SwarmMetrics,
    World, f32x8, lane_sum,
};
use glam::Vec2;
use rand::RngExt;

/// The workload: how many birds, where, how far they see, how long.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// Number of birds.
    pub birds: u32,
    /// Side of the periodic square.
    pub side: f32,
    /// Vision radius.
    pub vision: f32,
    /// Steps per run.
    pub steps: u32,
}

impl Config {
    /// ABMFrameworksComparison's `small`: 200 birds, 100×100, vision 5, 100 steps.
    pub const SMALL: Config = Config { birds: 200, side: 100.0, vision: 5.0, steps: 100 };
    /// ABMFrameworksComparison's `large`: 400 birds, 150×150, vision 15, 100 steps.
    pub const LARGE: Config = Config { birds: 400, side: 150.0, vision: 15.0, steps: 100 };

    /// krABMaga's flockers workload: `birds` at 0.1 birds per unit², vision 10, 200 steps.
    pub fn krabmaga(birds: u32) -> Config {
        Config { birds, side: (birds as f32 / 0.1).sqrt(), vision: 10.0, steps: 200 }
    }

    /// Bird-steps of one run.
    pub fn bird_steps(&self) -> u64 {
        self.birds as u64 * self.steps as u64
    }
}

/// The weights and the jump of krABMaga's flockers: its constants `COHESION`, `AVOIDANCE`,
/// `CONSISTENCY`, `RANDOMNESS`, `MOMENTUM` and `JUMP` (flockers/src/main.rs) are the defaults.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlockRules {
    /// Distance moved per step. (default: 0.7)
    pub jump: f32,
    /// Weight of cohesion, `γ1` of the combination. (default: 0.8)
    pub cohesion: f32,
    /// Weight of avoidance, `γ2`. (default: 1.0)
    pub avoidance: f32,
    /// Weight of consistency (alignment), `γ3`. (default: 0.7)
    pub consistency: f32,
    /// Weight of the random unit vector (times 0.05). (default: 1.1)
    pub randomness: f32,
    /// Weight of the bird's own last move. (default: 1.0)
    pub momentum: f32,
}

impl Default for FlockRules {
    fn default() -> Self {
        FlockRules { jump: 0.7, cohesion: 0.8, avoidance: 1.0, consistency: 0.7, randomness: 1.1, momentum: 1.0 }
    }
}

/// The radius of a bird (the periodic physics treats robots as points; a scenario needs a positive
/// radius).
const BIRD_RADIUS: f32 = 1e-3;

/// What a bird senses of its neighbours: their number and sums.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FlockNeighbourhood {
    /// Neighbours within the vision (itself excluded).
    pub count: u32,
    /// `Σ o`.
    pub cohere: Vec2,
    /// `Σ o·(1/(|o|⁴+1))`.
    pub avoid: Vec2,
    /// `Σ last_j`.
    pub consistency: Vec2,
}

/// What a bird perceives: its neighbours' sums and its own last move.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FlockSums {
    /// Neighbours within the vision (itself excluded).
    pub count: u32,
    /// `Σ o`.
    pub cohere: Vec2,
    /// `Σ o·(1/(|o|⁴+1))`.
    pub avoid: Vec2,
    /// `Σ last_j`.
    pub consistency: Vec2,
    /// Its own last move.
    pub last: Vec2,
    /// A random unit vector (or zero).
    pub random: Vec2,
}

impl FlockSums {
    /// The neighbours' part from `n`.
    fn set_neighbourhood(&mut self, n: &FlockNeighbourhood) {
        (self.count, self.cohere, self.avoid, self.consistency) = (n.count, n.cohere, n.avoid, n.consistency);
    }
}

/// The flock's one primitive behaviour: fly with the neighbours.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlockTasks {
    /// The weights.
    pub rules: FlockRules,
}

/// The flock task set's tasks.
const FLOCK_TASKS: [TaskInfo; 1] =
    [TaskInfo { name: "flock", survival: false, motion: true, personal: PersonalRule::Progress }];

impl FlockTasks {
    /// The goal vector of the flock task: cohesion, avoidance and consistency through line 9's
    /// combination, plus randomness and momentum, normalised (zero when they cancel).
    pub fn goal(&self, s: &FlockSums) -> Vec2 {
        let v = |v: Vec2| Vec2Lanes::<f32>::from(v);
        let sums = (s.count as f32, v(s.cohere), v(s.avoid), v(s.consistency));
        self.goal_lanes(sums, v(s.random), v(s.last)).into()
    }

    /// [`FlockTasks::goal`] in lanes (one bird: `L = f32`): from the neighbours' number and sums
    /// `(N, Σo, Σ o·(1/(|o|⁴+1)), Σ last_j)`, the random unit vector and the bird's last move.
    #[inline(always)]
    pub fn goal_lanes<L: Lane>(
        &self,
        (count, cohere, avoid, consistency): (L, Vec2Lanes<L>, Vec2Lanes<L>, Vec2Lanes<L>),
        random: Vec2Lanes<L>,
        last: Vec2Lanes<L>,
    ) -> Vec2Lanes<L> {
        let r = &self.rules;
        let gains = ModelParams {
            gamma_goal: r.cohesion,
            gamma_obstacle: r.avoidance,
            gamma_altruism: r.consistency,
            ..ModelParams::default()
        };
        // One division: `1/N` (the sums' means are products with it); none without neighbours.
        let inv = L::splat(1.0) / count;
        let seen = count.gt(L::splat(0.0));
        let zero = Vec2Lanes::zero();
        let mean = |v: Vec2Lanes<L>, k: L| Vec2Lanes::select(seen, v.scale(k), zero);
        let cohesion = mean(cohere, L::splat(0.1) * inv);
        let avoidance = mean(avoid, L::splat(-400.0) * inv);
        let consistency = mean(consistency, inv * inv);
        let d = combine_lanes(&gains, cohesion, avoidance, consistency)
            .plus(random.scale(L::splat(r.randomness * 0.05)))
            .plus(last.scale(L::splat(r.momentum)));
        d.normalize_or_zero()
    }
}

impl TaskSet for FlockTasks {
    type Perception = FlockSums;

    fn tasks(&self) -> &[TaskInfo] {
        &FLOCK_TASKS
    }

    fn evaluate(&self, perception: &FlockSums, out: &mut [Candidate]) {
        out[0] = Candidate {
            task: 0,
            survival: false,
            motion: true,
            triggered: true,
            intensity: 1.0,
            goal: self.goal(perception),
        };
    }
}

/// The flock's totals at the end of a step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FlockMetrics {
    /// Steps done.
    pub step: u64,
    /// Length of the mean heading: 0 for random headings, 1 for a flock flying one way.
    pub polarisation: f32,
}

/// How a bird scans its neighbours.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scan {
    /// The birds of a row of grid cells eight at a time, a SIMD lane each, every candidate read
    /// once for them (`Batches::sense_batch`); each lane adds its terms in neighbour order.
    Batch,
    /// One neighbour at a time, added in order (`Neighbours::for_each_within_by_lane`, lanes
    /// ignored): the batches' reference, equal to the bit.
    Sequential,
    /// Eight candidates at a time in SIMD lanes (`Neighbours::for_each_lanes_within`).
    Lanes,
    /// One neighbour at a time, each summed in its lane (`Neighbours::for_each_within_by_lane`):
    /// the reference the lanes equal to the bit.
    Scalar,
}

/// krABMaga's birds as a behaviour.
///
/// `S`: whether the step updates the birds' `P` and `I` ([`Behaviour::SATISFACTION`]), which
/// krABMaga's rules never read. (default: false)
#[derive(Clone, Debug)]
pub struct Flocking<const S: bool = false> {
    /// The task set (and the weights).
    pub tasks: FlockTasks,
    /// Vision radius.
    pub vision: f32,
    /// How the neighbours are scanned. (default: batch)
    pub scan: Scan,
}

impl Flocking {
    /// krABMaga's birds seeing `vision` around them.
    pub fn new(rules: FlockRules, vision: f32) -> Flocking {
        Flocking { tasks: FlockTasks { rules }, vision, scan: Scan::Batch }
    }

    /// The same birds, with `P` and `I` updated by the step as for the paper's robots (read by
    /// nothing: for the step's tests).
    pub fn with_satisfaction(self) -> Flocking<true> {
        Flocking { tasks: self.tasks, vision: self.vision, scan: self.scan }
    }
}

impl<const S: bool> Flocking<S> {
    /// The neighbours' sums as the scan reads them: the batch's (`sensed`), or a query of
    /// `neighbours`' (asked for only then).
    #[inline(always)]
    fn neighbourhood<'a>(
        &self,
        neighbours: impl FnOnce() -> Neighbours<'a, Vec2>,
        sensed: &FlockNeighbourhood,
        s: &mut FlockSums,
    ) {
        match self.scan {
            Scan::Batch => s.set_neighbourhood(sensed),
            Scan::Sequential => self.sums_in_order(&neighbours(), s),
            Scan::Lanes => self.sums_in_lanes(&neighbours(), s),
            Scan::Scalar => self.sums_by_lane(&neighbours(), s),
        }
    }

    /// The random unit vector of a bird (or zero), from two draws of its generator.
    #[inline(always)]
    fn random_draws(rng: &mut StepRng) -> Vec2 {
        Vec2::new(rng.random::<f32>() * 2.0 - 1.0, rng.random::<f32>() * 2.0 - 1.0)
    }

    /// The sums over the neighbours in SIMD lanes.
    #[inline]
    fn sums_in_lanes(&self, robot: &Neighbours<'_, Vec2>, s: &mut FlockSums) {
        let z = f32x8::ZERO;
        let (mut cx, mut cy, mut ax, mut ay, mut vx, mut vy) = (z, z, z, z, z, z);
        let mut count = 0;
        robot.for_each_lanes_within(self.vision, |c| {
            count += c.count();
            let (ox, oy) = (c.offset_x, c.offset_y);
            let inv = f32x8::ONE / (c.distance_squared * c.distance_squared + f32x8::ONE);
            let (lx, ly) = c.shown();
            cx += c.keep(ox);
            cy += c.keep(oy);
            ax += c.keep(ox * inv);
            ay += c.keep(oy * inv);
            vx += c.keep(lx);
            vy += c.keep(ly);
        });
        let sum = |v: f32x8| lane_sum(v.to_array());
        s.count = count;
        s.cohere = Vec2::new(sum(cx), sum(cy));
        s.avoid = Vec2::new(sum(ax), sum(ay));
        s.consistency = Vec2::new(sum(vx), sum(vy));
    }

    /// The sums one neighbour at a time, added in order: the batches' reference.
    fn sums_in_order(&self, robot: &Neighbours<'_, Vec2>, s: &mut FlockSums) {
        let mut n = FlockNeighbourhood::default();
        robot.for_each_within_by_lane(self.vision, |_, nb| {
            let (o, d2) = (nb.offset, nb.distance_squared);
            let inv = 1.0 / (d2 * d2 + 1.0);
            n.count += 1;
            n.cohere += o;
            n.avoid += o * inv;
            n.consistency += *nb.own;
        });
        s.set_neighbourhood(&n);
    }

    /// The same sums one neighbour at a time, each added in its lane: the lanes' reference.
    fn sums_by_lane(&self, robot: &Neighbours<'_, Vec2>, s: &mut FlockSums) {
        let mut acc = [[0.0f32; LANES]; 6];
        let mut count = 0;
        robot.for_each_within_by_lane(self.vision, |l, n| {
            count += 1;
            let (o, d2) = (n.offset, n.distance_squared);
            let inv = 1.0 / (d2 * d2 + 1.0);
            let last = *n.own;
            for (a, t) in acc.iter_mut().zip([o.x, o.y, o.x * inv, o.y * inv, last.x, last.y]) {
                a[l] += t;
            }
        });
        let [cx, cy, ax, ay, vx, vy] = acc.map(lane_sum);
        s.count = count;
        s.cohere = Vec2::new(cx, cy);
        s.avoid = Vec2::new(ax, ay);
        s.consistency = Vec2::new(vx, vy);
    }
}

impl<const S: bool> Batches for Flocking<S> {
    /// Its last move, for the neighbours' consistency.
    fn shown(&self, _state: &RobotState, last: &Vec2) -> Vec2 {
        *last
    }

    #[inline(always)]
    fn sense_batch<K: Isa>(
        &self,
        _env: &Env<'_>,
        batch: &SenseBatch<'_, Self::State, K>,
        out: &mut [FlockNeighbourhood],
    ) {
        if self.scan != Scan::Batch {
            return;
        }
        let (z, one) = (batch.splat(0.0), batch.splat(1.0));
        let mut count = Counts::zero(batch.isa());
        let (mut cx, mut cy, mut ax, mut ay, mut vx, mut vy) = (z, z, z, z, z, z);
        // Every term masked: the block's candidates without a branch on the mask.
        batch.for_each_candidate_in_block(
            self.vision,
            #[inline(always)]
            |c| {
                let inv = one / (c.distance_squared * c.distance_squared + one);
                // The offset masked once: `+0 · inv` is `+0` (`inv` is in `[0, 1]`), so the
                // avoidance's terms are `(o · inv)` masked, to the bit.
                let (ox, oy) = (c.keep(c.offset_x), c.keep(c.offset_y));
                let last = c.shown();
                c.count(&mut count);
                cx += ox;
                cy += oy;
                ax += ox * inv;
                ay += oy * inv;
                vx += c.keep_splat(last.x);
                vy += c.keep_splat(last.y);
            },
        );
        let count = count.to_array();
        let [cx, cy, ax, ay, vx, vy] = [cx, cy, ax, ay, vx, vy].map(|v| v.to_array());
        for (l, n) in out.iter_mut().enumerate() {
            *n = FlockNeighbourhood {
                count: count[l],
                cohere: Vec2::new(cx[l], cy[l]),
                avoid: Vec2::new(ax[l], ay[l]),
                consistency: Vec2::new(vx[l], vy[l]),
            };
        }
    }
}

impl<const S: bool> Lanes for Flocking<S> {
    /// The neighbours' sums and the generator's draws bird by bird, then the random unit vector
    /// and the goal in lanes.
    #[inline(always)]
    fn evaluate_lanes<R>(
        &self,
        _env: &Env<'_>,
        robots: &LaneRobots<'_, Vec2>,
        rngs: &mut [StepRng; LANES],
        scratch: &mut [FlockNeighbourhood; LANES],
        then: impl FnOnce(&[TaskLanes<f32x8>]) -> R,
    ) -> R {
        // Lanes past the birds repeat the last one.
        let mut column = [[0.0f32; LANES]; 11];
        for l in 0..LANES {
            let k = l.min(robots.len() - 1);
            let mut s = FlockSums { last: robots.states[k].velocity, ..FlockSums::default() };
            self.neighbourhood(|| robots.neighbours(k), &scratch[l], &mut s);
            let random = Self::random_draws(&mut rngs[l]);
            let values =
                [s.count as f32, s.cohere.x, s.cohere.y, s.avoid.x, s.avoid.y, s.consistency.x, s.consistency.y];
            for (c, v) in column.iter_mut().zip(values.into_iter().chain([random.x, random.y, s.last.x, s.last.y])) {
                c[l] = v;
            }
        }
        let [count, cx, cy, ax, ay, vx, vy, rx, ry, lx, ly] = column.map(f32x8::from);
        let sums = (count, Vec2Lanes::new(cx, cy), Vec2Lanes::new(ax, ay), Vec2Lanes::new(vx, vy));
        let random = Vec2Lanes::new(rx, ry).normalize_or_zero();
        let goal = self.tasks.goal_lanes(sums, random, Vec2Lanes::new(lx, ly));
        let triggered = <f32x8 as Lane>::mask(true);
        then(&[TaskLanes { task: 0, survival: false, motion: true, triggered, intensity: f32x8::ONE, goal }])
    }
}

impl<const S: bool> Behaviour for Flocking<S> {
    type Tasks = FlockTasks;
    type Candidates = [Candidate; 1];
    /// The bird's last move (a copy of the step's `velocity`, kept by the behaviour so that the lane
    /// scan gathers it from 8-byte records rather than from the step's whole state).
    type State = Vec2;
    /// What the bird's batch sensed (with `Scan::Batch`).
    type Scratch = FlockNeighbourhood;
    type Metrics = FlockMetrics;
    type Tally = ();

    type Fast = InBatchesAndLanes;
    const SENSES_NEIGHBOURS: bool = true;
    /// Polarisation is a function of the birds' last moves.
    const METRICS_OF_STATE: bool = true;
    /// krABMaga's birds have no satisfaction: one task, no signals, so nothing reads `P` or `I`.
    const SATISFACTION: bool = S;

    fn tasks(&self) -> &FlockTasks {
        &self.tasks
    }

    fn start(&self, _scenario: &Scenario, _robot_id: RobotId, _rng: &mut StepRng) -> (Activity, Vec2) {
        (Activity::Task(0), Vec2::ZERO)
    }

    #[inline(always)]
    fn perceive(
        &self,
        _env: &Env<'_>,
        robot: &Sensing<'_, Self::State>,
        rng: &mut StepRng,
        sensed: &mut FlockNeighbourhood,
    ) -> FlockSums {
        // The periodic physics measures a step's displacement to the nearest image (across the
        // wrap): it is the bird's last move as it is.
        let mut s = FlockSums { last: robot.state.velocity, ..FlockSums::default() };
        self.neighbourhood(|| robot.neighbours, sensed, &mut s);
        s.random = Self::random_draws(rng).normalize_or_zero();
        s
    }

    fn update(&self, _env: &Env<'_>, robot: &Moved, own: &mut Vec2, _scratch: &FlockNeighbourhood) -> Effects {
        *own = robot.displacement;
        Effects::interaction(Interaction::None)
    }

    fn metrics(
        &self,
        world: &World,
        swarm: &SwarmMetrics,
        _: &(),
        robots: RobotsView<'_, Self::State>,
        m: &mut FlockMetrics,
    ) {
        let side = world.raster.world_size();
        // In id order, so that the sum does not depend on the memory order.
        let (sum, n) = robots.by_id().fold((Vec2::ZERO, 0u32), |(sum, n), (_, s, _)| {
            (sum + last_move(s.velocity, side).normalize_or_zero(), n + 1)
        });
        m.step = swarm.step;
        m.polarisation = sum.length() / n.max(1) as f32;
    }
}

/// A bird's last move from the step's last displacement: its nearest image (the periodic physics
/// already measures displacements so, which makes this the identity on them).
pub fn last_move(displacement: Vec2, period: Vec2) -> Vec2 {
    displacement - period * (displacement / period).round()
}

/// The scenario of a flock: `config.birds` points in an open periodic square of side
/// `config.side`, uniform at random (the start disc covers the square), no signals, no obstacles,
/// no mines, one task whose goal vector Algorithm 1 follows with `γ1 = 1`.
///
/// The square is a map of free cells at least as wide as the step's obstacle reach
/// (`max(model.obstacle_safety_distance, radius + speed)`, 1 here): the step asks the map for the
/// nearest obstacle and the physics whether the target is free for every bird, and in a cell that
/// has no obstacle (nor the map's edge) within one cell the map answers from one bit. A single
/// cell the size of the square would touch the edge everywhere and make both a scan.
pub fn scenario(config: &Config, rules: &FlockRules, seed: u64) -> Scenario {
    let l = config.side;
    let base = altruist_sim::scenario::extractor();
    let mut s = Scenario {
        name: "flocking".into(),
        description: "krABMaga's flockers: birds in a periodic square".into(),
        seed,
        steps: config.steps.max(1) as u64,
        model: ModelParams { gamma_goal: 1.0, gamma_obstacle: 1.0, gamma_altruism: 1.0, ..ModelParams::default() },
        features: Features { sliding: false, signals: false, altruism_goal: false, repulsion: false },
        robots: RobotParams {
            count: config.birds,
            radius: BIRD_RADIUS,
            speed: rules.jump,
            perception_range: config.vision,
            signal_range: config.vision,
            energy_per_step: 0.0,
            energy_per_distance: 0.0,
            ..RobotParams::default()
        },
        ..base
    };
    let reach = s.model.obstacle_safety_distance.max(s.robots.radius + s.robots.speed);
    let cells = ((l / reach).floor() as usize).max(1);
    s.world.map = MapSpec::Ascii { rows: vec![".".repeat(cells); cells], cell_size: l / cells as f32 };
    s.world.physics = PhysicsKind::Periodic;
    s.world.mines.clear();
    s.world.base.position = [0.5 * l, 0.5 * l];
    s.world.base.radius = BIRD_RADIUS;
    s.world.start = StartSpec { position: [0.5 * l, 0.5 * l], radius: l, positions: Vec::new() };
    s
}

/// A flock of `config` under `rules` on [`Simulation`], seeded.
pub fn simulation(config: &Config, rules: FlockRules, seed: u64) -> Result<Simulation<Flocking>, SimError> {
    Simulation::with_behaviour(&scenario(config, &rules, seed), Flocking::new(rules, config.vision))
}

/// The birds' positions and last moves (across the wrap), in id order.
pub fn birds<const S: bool>(sim: &Simulation<Flocking<S>>) -> (Vec<Vec2>, Vec<Vec2>) {
    let period = sim.world().raster.world_size();
    sim.robots().by_id().map(|(p, s, _)| (p, last_move(s.velocity, period))).unzip()
}

/// A flock's shape.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shape {
    /// Length of the mean heading of all birds.
    pub polarisation: f32,
    /// Mean over the birds of the length of the mean heading of the birds within their vision
    /// (themselves included): 1 when every bird flies like its neighbours.
    pub local_order: f32,
    /// Mean number of other birds within the vision.
    pub neighbours: f32,
    /// Mean number of other birds closer than `separation`.
    pub too_close: f32,
}

impl Shape {
    /// The shape of birds at `positions` (in `[0, side)²`) heading along `velocities`, seeing
    /// `vision` around them across the wrap.
    pub fn of(side: f32, vision: f32, separation: f32, positions: &[Vec2], velocities: &[Vec2]) -> Shape {
        let mut grid = NeighbourGrid::new(Vec2::splat(side), vision);
        grid.rebuild(positions);
        let s2 = separation * separation;
        let (mut neighbours, mut close_pairs, mut order) = (0u64, 0u64, 0.0f64);
        let mut sum = Vec2::ZERO;
        for (i, &p) in positions.iter().enumerate() {
            sum += velocities[i].normalize_or_zero();
            let mut heading = Vec2::ZERO;
            let mut count = 0u32;
            grid.for_each_within_periodic(p, vision, |j, _, d2| {
                heading += velocities[j as usize].normalize_or_zero();
                count += 1;
                if j as usize != i {
                    neighbours += 1;
                    close_pairs += (d2 < s2) as u64;
                }
            });
            order += (heading.length() / count.max(1) as f32) as f64;
        }
        let n = positions.len().max(1) as f64;
        Shape {
            polarisation: sum.length() / n as f32,
            local_order: (order / n) as f32,
            neighbours: (neighbours as f64 / n) as f32,
            too_close: (close_pairs as f64 / n) as f32,
        }
    }

    /// The mean of several shapes.
    pub fn mean(shapes: &[Shape]) -> Shape {
        let k = shapes.len().max(1) as f32;
        Shape {
            polarisation: shapes.iter().map(|s| s.polarisation).sum::<f32>() / k,
            local_order: shapes.iter().map(|s| s.local_order).sum::<f32>() / k,
            neighbours: shapes.iter().map(|s| s.neighbours).sum::<f32>() / k,
            too_close: shapes.iter().map(|s| s.too_close).sum::<f32>() / k,
        }
    }
}
