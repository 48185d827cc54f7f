//! "Flocking", the cross-framework agent-based-modelling workload (JuliaDynamics'
//! ABMFrameworksComparison, the boids model of Agents.jl and Mesa), built from the library's
//! public API alone: the neighbour queries are `altruist_sim::NeighbourGrid` (its wrap-around
//! query), and a bird's steering is the model's vector combination `altruist_model::combine`
//! (Algorithm 1 line 9, `V = γ1·V_goal + γ2·V_obs + γ3·V_alt`) with cohesion, separation and
//! alignment in the three slots and the three factors as the three gains.
//!
//! ```text
//! cargo run --release --example flocking -- small          # 200 birds, 100×100, vision 5, 100 steps
//! cargo run --release --example flocking -- large          # 400 birds, 150×150, vision 15, 100 steps
//! cargo run --release --example flocking -- krabmaga       # 1k/10k/100k birds, 0.1 per unit², vision 10, 200 steps
//! cargo run --release --example flocking -- --birds N --side L --vision V --steps S [--runs 20] [--seed S]
//! cargo run --release --example flocking -- --check        # the flock's behaviour is right (exit 1 if not)
//! ```
//!
//! The rules, as in ABMFrameworksComparison's `Flocking/README.md` and its Agents.jl and Mesa
//! code (`Flocking/Agents/Flocking.jl`, `Flocking/Mesa/boid.py`):
//!
//! - a periodic square of side `L`; birds start at uniform random positions with a velocity
//!   uniform in `[-1, 1]²`;
//! - every step the birds are activated one by one in a new random order; an activated bird sees
//!   the birds (itself excluded) whose nearest periodic image is within the vision `V` (distance
//!   ≤ `V`), as they are at that moment (earlier birds of the step have moved already);
//! - with `d_j` the displacement to neighbour `j` and `N` their number (at least 1):
//!   `cohere = Σ d_j`, `separate = −Σ_{|d_j| < separation} d_j`, `match = Σ vel_j`, and
//!   `vel ← normalise(vel + (0.03·cohere + 0.015·separate + 0.05·match) / N)`;
//! - the bird moves `speed · vel` and wraps.
//!
//! Constants (the same in Agents.jl's `flocking_model` and Mesa's `BoidFlockers`): speed 1.0,
//! cohere factor 0.03, separation (minimum distance) 1.0, separate factor 0.015, match factor 0.05.
//! One difference: positions and velocities are `f32` (the library's `glam::Vec2`), not `f64`.
//!
//! Timing is the one of the comparison's Mesa script: the model is built outside the clock, the
//! clock runs over the steps, and the median over the seeded runs is reported; one thread.

use std::process::ExitCode;
use std::time::{Duration, Instant};

use altruist_sim::NeighbourGrid;
use altruist_sim::model::{ModelParams, combine};
use glam::{Vec2, Vec4};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg32;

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

/// The birds' constants (Agents.jl / Mesa defaults of the comparison).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rules {
    /// Distance moved per step.
    pub speed: f32,
    /// Minimum distance a bird keeps from the others.
    pub separation: f32,
    /// Weight of cohesion (toward the neighbours' mean position).
    pub cohere_factor: f32,
    /// Weight of separation (away from the too-close neighbours).
    pub separate_factor: f32,
    /// Weight of alignment (toward the neighbours' mean heading).
    pub match_factor: f32,
}

impl Default for Rules {
    fn default() -> Self {
        Rules { speed: 1.0, separation: 1.0, cohere_factor: 0.03, separate_factor: 0.015, match_factor: 0.05 }
    }
}

/// A flock in a periodic square.
///
/// The birds are stored by columns (`x`, `y`, `vx`, `vy`) in the neighbour grid's cell order,
/// re-sorted at every step, so that the birds of a run of cells are a run of the arrays: a query
/// is a few contiguous slices, scanned four birds at a time (`glam::Vec4`, SSE2). Birds carry no
/// identity in this model, so the sort changes nothing but the seeded sequence of activation
/// orders.
#[derive(Clone, Debug)]
pub struct Flock {
    config: Config,
    rules: Rules,
    /// krABMaga's flockers rules instead of Agents.jl's (see [`Flock::krabmaga`]).
    krabmaga: bool,
    /// The next state of a synchronous step (krABMaga's rules): `x`, `y`, `vx`, `vy`.
    next: [Vec<f32>; 4],
    /// The three factors as the gains of line 9: `γ1` cohesion, `γ2` separation, `γ3` alignment.
    gains: ModelParams,
    /// Positions in `[0, side)²` at the start of a step (not wrapped during it), then
    /// velocities; each with [`PAD`] trailing entries that no query counts.
    x: Vec<f32>,
    y: Vec<f32>,
    vx: Vec<f32>,
    vy: Vec<f32>,
    /// Activation order.
    order: Vec<u32>,
    grid: NeighbourGrid,
    rng: Pcg32,
    scratch: Vec<f32>,
    scratch_pos: Vec<Vec2>,
}

/// Trailing entries of the bird arrays, so that a run's last four lanes can always be loaded.
const PAD: usize = 3;

impl Flock {
    /// Birds at uniform random positions with velocities uniform in `[-1, 1]²`, seeded.
    pub fn new(config: Config, rules: Rules, seed: u64) -> Flock {
        let mut rng = Pcg32::seed_from_u64(seed);
        let n = config.birds as usize;
        let l = config.side;
        // A neighbour moved at most `speed` since the grid was built: query that much further.
        let reach = config.vision + rules.speed;
        let grid = NeighbourGrid::new(Vec2::splat(l), reach / CELLS_PER_REACH);
        // `random::<f32>() * l` may round up to `l`: wrap.
        let pos: Vec<Vec2> =
            (0..n).map(|_| grid.wrap(Vec2::new(rng.random::<f32>() * l, rng.random::<f32>() * l))).collect();
        let vel: Vec<Vec2> =
            (0..n).map(|_| Vec2::new(rng.random::<f32>() * 2.0 - 1.0, rng.random::<f32>() * 2.0 - 1.0)).collect();
        let gains = ModelParams {
            gamma_goal: rules.cohere_factor,
            gamma_obstacle: rules.separate_factor,
            gamma_altruism: rules.match_factor,
            ..ModelParams::default()
        };
        let column = |f: &dyn Fn(usize) -> f32| (0..n).map(f).chain([0.0; PAD]).collect::<Vec<f32>>();
        Flock {
            config,
            rules,
            krabmaga: false,
            next: Default::default(),
            gains,
            x: column(&|i| pos[i].x),
            y: column(&|i| pos[i].y),
            vx: column(&|i| vel[i].x),
            vy: column(&|i| vel[i].y),
            order: (0..n as u32).collect(),
            grid,
            rng,
            scratch: Vec::with_capacity(n + PAD),
            scratch_pos: Vec::with_capacity(n),
        }
    }

    /// krABMaga's flockers (krABMaga/examples, `flockers/src/model/bird.rs`): every bird sees the
    /// birds within the vision as they were at the start of the step (a double-buffered field: a
    /// synchronous update), and with `d` the displacement from each neighbour to the bird, `N` their
    /// number, moves `0.7` along
    /// `cohesion + avoidance + consistency + randomness + momentum`, where
    /// `cohesion = −Σd/N/10`, `avoidance = 400·Σ d/(|d|⁴+1)/N`, `consistency = Σ last_j/N²`,
    /// `randomness` = 0.05 × a random unit vector, `momentum` = its own last move (all weights 1;
    /// `last` starts at 0). Same positions draw as [`Flock::new`].
    pub fn krabmaga(config: Config, seed: u64) -> Flock {
        let rules = Rules { speed: KRABMAGA_JUMP, ..Rules::default() };
        let mut flock = Flock::new(config, rules, seed);
        flock.krabmaga = true;
        flock.gains =
            ModelParams { gamma_goal: 1.0, gamma_obstacle: 1.0, gamma_altruism: 1.0, ..ModelParams::default() };
        let n = flock.len();
        flock.vx[..n].fill(0.0);
        flock.vy[..n].fill(0.0);
        // Synchronous: the grid is exact at the vision itself.
        flock.grid = NeighbourGrid::new(Vec2::splat(config.side), config.vision / CELLS_PER_REACH);
        flock
    }

    /// One synchronous step of krABMaga's rules (four lanes, or bird by bird with `scalar`).
    fn step_krabmaga(&mut self, scalar: bool) {
        self.sort_by_cell();
        let n = self.len();
        let vision = self.config.vision;
        let vision2 = vision * vision;
        for column in &mut self.next {
            column.clear();
            column.resize(n + PAD, 0.0);
        }
        let cols = Columns { x: &self.x, y: &self.y, vx: &self.vx, vy: &self.vy };
        // For the bird-by-bird query: the slot of the grid's robot j.
        let mut slot_of = vec![0usize; if scalar { n } else { 0 }];
        if scalar {
            for (k, &j) in self.grid.cell_order().iter().enumerate() {
                slot_of[j as usize] = k;
            }
        }
        for i in 0..n {
            let (p, last) = (Vec2::new(self.x[i], self.y[i]), Vec2::new(self.vx[i], self.vy[i]));
            let sums = if scalar {
                let mut s = KrabSums::default();
                self.grid.for_each_within_periodic(p, vision, |j, d, d2| {
                    let k = slot_of[j as usize];
                    s.count += 1.0;
                    s.cohere += d;
                    s.avoid += d / (d2 * d2 + 1.0);
                    s.consistency += Vec2::new(cols.vx[k], cols.vy[k]);
                });
                s
            } else {
                let mut lanes = KrabLanes::default();
                let ranged = self.grid.for_each_slot_range_periodic(p, vision, |range, shift| {
                    lanes.scan(&cols, range, p - shift, vision2);
                });
                if ranged { lanes.sums() } else { krabmaga_nearest_image_sums(&cols, n, p, self.config.side, vision2) }
            };
            // The bird saw itself (d = 0, no avoidance, no cohesion): take out its count and its move.
            let count = sums.count - 1.0;
            let (cohesion, avoidance, consistency) = if count > 0.0 {
                (sums.cohere / count / 10.0, -400.0 * sums.avoid / count, (sums.consistency - last) / (count * count))
            } else {
                (Vec2::ZERO, Vec2::ZERO, Vec2::ZERO)
            };
            let r = Vec2::new(self.rng.random::<f32>() * 2.0 - 1.0, self.rng.random::<f32>() * 2.0 - 1.0);
            let randomness = 0.05 * r.normalize_or_zero();
            let d = combine(&self.gains, cohesion, avoidance, consistency) + randomness + last;
            let d = d.normalize_or_zero() * KRABMAGA_JUMP;
            let q = self.grid.wrap(p + d);
            (self.next[0][i], self.next[1][i], self.next[2][i], self.next[3][i]) = (q.x, q.y, d.x, d.y);
        }
        let [x, y, vx, vy] = &mut self.next;
        std::mem::swap(&mut self.x, x);
        std::mem::swap(&mut self.y, y);
        std::mem::swap(&mut self.vx, vx);
        std::mem::swap(&mut self.vy, vy);
    }

    /// The workload.
    pub fn config(&self) -> Config {
        self.config
    }

    fn len(&self) -> usize {
        self.x.len() - PAD
    }

    /// Positions, in `[0, side)²`.
    pub fn positions(&self) -> Vec<Vec2> {
        (0..self.len()).map(|i| Vec2::new(self.x[i], self.y[i])).collect()
    }

    /// Velocities (unit after the first step).
    pub fn velocities(&self) -> impl Iterator<Item = Vec2> + '_ {
        (0..self.len()).map(|i| Vec2::new(self.vx[i], self.vy[i]))
    }

    /// Puts bird `i` at `pos` with velocity `vel` (for tests).
    fn set_bird(&mut self, i: usize, pos: Vec2, vel: Vec2) {
        (self.x[i], self.y[i], self.vx[i], self.vy[i]) = (pos.x, pos.y, vel.x, vel.y);
    }

    /// Rebuilds the grid and stores the birds in its cell order: slot `k` is bird `k`.
    fn sort_by_cell(&mut self) {
        let n = self.len();
        self.scratch_pos.clear();
        self.scratch_pos.extend((0..n).map(|i| Vec2::new(self.x[i], self.y[i])));
        self.grid.rebuild(&self.scratch_pos);
        let order = self.grid.cell_order();
        for column in [&mut self.x, &mut self.y, &mut self.vx, &mut self.vy] {
            self.scratch.clear();
            self.scratch.extend(order.iter().map(|&k| column[k as usize]));
            self.scratch.extend([0.0; PAD]);
            std::mem::swap(column, &mut self.scratch);
        }
    }

    /// One step: every bird, in a new random order, steers and moves.
    pub fn step(&mut self) {
        if self.krabmaga {
            return self.step_krabmaga(false);
        }
        self.sort_by_cell();
        shuffle(&mut self.order, &mut self.rng);
        let (vision2, sep2) = (self.config.vision * self.config.vision, self.rules.separation * self.rules.separation);
        let reach = self.config.vision + self.rules.speed;
        let n = self.len();
        for &i in &self.order {
            let i = i as usize;
            let (p, v) = (Vec2::new(self.x[i], self.y[i]), Vec2::new(self.vx[i], self.vy[i]));
            let mut lanes = Lanes::default();
            let cols = Columns { x: &self.x, y: &self.y, vx: &self.vx, vy: &self.vy };
            let ranged = self.grid.for_each_slot_range_periodic(p, reach, |range, shift| {
                lanes.scan(&cols, range, p - shift, vision2, sep2);
            });
            let sums = if ranged {
                lanes.sums()
            } else {
                // The vision spans the world: every bird, nearest image.
                nearest_image_sums(&cols, n, p, Vec2::splat(self.config.side), vision2, sep2)
            };
            // The bird saw itself (at distance 0): take it out.
            let (count, align) = (sums.count - 1.0, sums.align - v);
            let steer = combine(&self.gains, sums.cohere, sums.separate, align) / count.max(1.0);
            let v = (v + steer).normalize_or(v);
            let p = p + v * self.rules.speed;
            (self.x[i], self.y[i], self.vx[i], self.vy[i]) = (p.x, p.y, v.x, v.y);
        }
        for i in 0..n {
            let p = self.grid.wrap(Vec2::new(self.x[i], self.y[i]));
            (self.x[i], self.y[i]) = (p.x, p.y);
        }
    }

    /// The same step, bird by bird with [`NeighbourGrid::for_each_within_periodic`] (no lanes):
    /// the reference the lanes are checked against.
    fn step_scalar(&mut self) {
        if self.krabmaga {
            return self.step_krabmaga(true);
        }
        self.sort_by_cell();
        shuffle(&mut self.order, &mut self.rng);
        let (vision2, sep2) = (self.config.vision * self.config.vision, self.rules.separation * self.rules.separation);
        let reach = self.config.vision + self.rules.speed;
        let n = self.len();
        let start: Vec<Vec2> = self.positions();
        for &i in &self.order {
            let i = i as usize;
            let (p, v) = (Vec2::new(self.x[i], self.y[i]), Vec2::new(self.vx[i], self.vy[i]));
            let (mut cohere, mut separate, mut align, mut count) = (Vec2::ZERO, Vec2::ZERO, Vec2::ZERO, 0u32);
            let order = self.grid.cell_order();
            self.grid.for_each_within_periodic(p, reach, |j, offset, _| {
                // The grid's robot j is slot k = the bird whose start was at start[k].
                let k = order.iter().position(|&o| o == j).unwrap_or(0);
                let d = offset + (Vec2::new(self.x[k], self.y[k]) - start[k]);
                let d2 = d.length_squared();
                if d2 <= vision2 && k != i {
                    count += 1;
                    cohere += d;
                    align += Vec2::new(self.vx[k], self.vy[k]);
                    if d2 < sep2 {
                        separate -= d;
                    }
                }
            });
            let steer = combine(&self.gains, cohere, separate, align) / count.max(1) as f32;
            let v = (v + steer).normalize_or(v);
            let p = p + v * self.rules.speed;
            (self.x[i], self.y[i], self.vx[i], self.vy[i]) = (p.x, p.y, v.x, v.y);
        }
        for i in 0..n {
            let p = self.grid.wrap(Vec2::new(self.x[i], self.y[i]));
            (self.x[i], self.y[i]) = (p.x, p.y);
        }
    }

    /// Runs the configured number of steps.
    pub fn run(&mut self) {
        for _ in 0..self.config.steps {
            self.step();
        }
    }

    /// Polarisation: the length of the mean heading, 0 for random headings, 1 for a flock flying
    /// one way.
    pub fn polarisation(&self) -> f32 {
        let sum: Vec2 = self.velocities().map(|v| v.normalize_or_zero()).sum();
        sum.length() / self.len().max(1) as f32
    }

    /// Measures of the flock's shape now (on a grid of its own, so that measuring changes nothing).
    pub fn shape(&self) -> Shape {
        let mut grid = NeighbourGrid::new(Vec2::splat(self.config.side), self.config.vision);
        let (pos, vel): (Vec<Vec2>, Vec<Vec2>) = (self.positions(), self.velocities().collect());
        grid.rebuild(&pos);
        let (v2, s2) = (self.config.vision * self.config.vision, self.rules.separation * self.rules.separation);
        let (mut neighbours, mut close_pairs, mut order) = (0u64, 0u64, 0.0f64);
        for (i, &p) in pos.iter().enumerate() {
            let mut heading = Vec2::ZERO;
            let mut count = 0u32;
            grid.for_each_within_periodic(p, self.config.vision, |j, _, d2| {
                if d2 <= v2 {
                    heading += vel[j as usize].normalize_or_zero();
                    count += 1;
                    if j as usize != i {
                        neighbours += 1;
                        close_pairs += (d2 < s2) as u64;
                    }
                }
            });
            order += (heading.length() / count.max(1) as f32) as f64;
        }
        let n = pos.len().max(1) as f64;
        Shape {
            polarisation: self.polarisation(),
            local_order: (order / n) as f32,
            neighbours: (neighbours as f64 / n) as f32,
            too_close: (close_pairs as f64 / n) as f32,
        }
    }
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
    /// Mean number of other birds closer than the minimum separation.
    pub too_close: f32,
}

/// Grid cells per query reach (`vision + speed`, or the vision for krABMaga's rules): the fewest
/// instructions on `small`, `large` and krABMaga's 1,000 birds among 1, 1.5, 2, 3, 4 and 6
/// (callgrind): finer cells scan fewer birds but more, shorter runs.
const CELLS_PER_REACH: f32 = 1.5;

/// The bird arrays, borrowed for a scan.
struct Columns<'a> {
    x: &'a [f32],
    y: &'a [f32],
    vx: &'a [f32],
    vy: &'a [f32],
}

/// What a bird sums over the birds it sees (itself included).
#[derive(Clone, Copy, Debug, Default)]
struct Sums {
    count: f32,
    cohere: Vec2,
    separate: Vec2,
    align: Vec2,
}

/// [`Sums`] in four lanes.
#[derive(Clone, Copy, Debug, Default)]
struct Lanes {
    count: Vec4,
    cohere_x: Vec4,
    cohere_y: Vec4,
    separate_x: Vec4,
    separate_y: Vec4,
    align_x: Vec4,
    align_y: Vec4,
}

impl Lanes {
    /// Adds the birds of slots `range` seen from `origin` (the bird's position minus the range's
    /// periodic shift).
    #[inline(always)]
    fn scan(&mut self, c: &Columns<'_>, range: std::ops::Range<usize>, origin: Vec2, vision2: f32, sep2: f32) {
        let (ox, oy) = (Vec4::splat(origin.x), Vec4::splat(origin.y));
        let (v2, s2) = (Vec4::splat(vision2), Vec4::splat(sep2));
        // Chunks of four from the range's start; the last may run past its end (into the next
        // slots, or the padding), and its extra lanes are masked off.
        let len = range.len();
        let span = range.start..range.start + ((len + 3) & !3);
        let (x, y, vx, vy) = (&c.x[span.clone()], &c.y[span.clone()], &c.vx[span.clone()], &c.vy[span]);
        let chunks = x.chunks_exact(4).zip(y.chunks_exact(4)).zip(vx.chunks_exact(4)).zip(vy.chunks_exact(4));
        let full = len / 4;
        let tail = Vec4::new(0.0, 1.0, 2.0, 3.0).cmplt(Vec4::splat((len % 4) as f32));
        for (k, (((x, y), vx), vy)) in chunks.enumerate() {
            let dx = Vec4::from_slice(x) - ox;
            let dy = Vec4::from_slice(y) - oy;
            let d2 = dx * dx + dy * dy;
            let mut seen = d2.cmple(v2);
            if k == full {
                seen &= tail;
            }
            let close = d2.cmplt(s2) & seen;
            self.count += Vec4::select(seen, Vec4::ONE, Vec4::ZERO);
            self.cohere_x += Vec4::select(seen, dx, Vec4::ZERO);
            self.cohere_y += Vec4::select(seen, dy, Vec4::ZERO);
            self.separate_x -= Vec4::select(close, dx, Vec4::ZERO);
            self.separate_y -= Vec4::select(close, dy, Vec4::ZERO);
            self.align_x += Vec4::select(seen, Vec4::from_slice(vx), Vec4::ZERO);
            self.align_y += Vec4::select(seen, Vec4::from_slice(vy), Vec4::ZERO);
        }
    }

    fn sums(&self) -> Sums {
        Sums {
            count: self.count.element_sum(),
            cohere: Vec2::new(self.cohere_x.element_sum(), self.cohere_y.element_sum()),
            separate: Vec2::new(self.separate_x.element_sum(), self.separate_y.element_sum()),
            align: Vec2::new(self.align_x.element_sum(), self.align_y.element_sum()),
        }
    }
}

/// What a bird sums over the birds it sees under krABMaga's rules (itself included), with `d`
/// the displacement from the bird to the neighbour.
#[derive(Clone, Copy, Debug, Default)]
struct KrabSums {
    count: f32,
    cohere: Vec2,
    /// `Σ d/(|d|⁴+1)`.
    avoid: Vec2,
    consistency: Vec2,
}

/// [`KrabSums`] in four lanes.
#[derive(Clone, Copy, Debug, Default)]
struct KrabLanes {
    count: Vec4,
    cohere_x: Vec4,
    cohere_y: Vec4,
    avoid_x: Vec4,
    avoid_y: Vec4,
    consistency_x: Vec4,
    consistency_y: Vec4,
}

impl KrabLanes {
    #[inline(always)]
    fn scan(&mut self, c: &Columns<'_>, range: std::ops::Range<usize>, origin: Vec2, vision2: f32) {
        let (ox, oy, v2) = (Vec4::splat(origin.x), Vec4::splat(origin.y), Vec4::splat(vision2));
        let len = range.len();
        let span = range.start..range.start + ((len + 3) & !3);
        let (x, y, vx, vy) = (&c.x[span.clone()], &c.y[span.clone()], &c.vx[span.clone()], &c.vy[span]);
        let chunks = x.chunks_exact(4).zip(y.chunks_exact(4)).zip(vx.chunks_exact(4)).zip(vy.chunks_exact(4));
        let full = len / 4;
        let tail = Vec4::new(0.0, 1.0, 2.0, 3.0).cmplt(Vec4::splat((len % 4) as f32));
        for (k, (((x, y), vx), vy)) in chunks.enumerate() {
            let dx = Vec4::from_slice(x) - ox;
            let dy = Vec4::from_slice(y) - oy;
            let d2 = dx * dx + dy * dy;
            let mut seen = d2.cmple(v2);
            if k == full {
                seen &= tail;
            }
            let w = Vec4::ONE / (d2 * d2 + Vec4::ONE);
            self.count += Vec4::select(seen, Vec4::ONE, Vec4::ZERO);
            self.cohere_x += Vec4::select(seen, dx, Vec4::ZERO);
            self.cohere_y += Vec4::select(seen, dy, Vec4::ZERO);
            self.avoid_x += Vec4::select(seen, dx * w, Vec4::ZERO);
            self.avoid_y += Vec4::select(seen, dy * w, Vec4::ZERO);
            self.consistency_x += Vec4::select(seen, Vec4::from_slice(vx), Vec4::ZERO);
            self.consistency_y += Vec4::select(seen, Vec4::from_slice(vy), Vec4::ZERO);
        }
    }

    fn sums(&self) -> KrabSums {
        KrabSums {
            count: self.count.element_sum(),
            cohere: Vec2::new(self.cohere_x.element_sum(), self.cohere_y.element_sum()),
            avoid: Vec2::new(self.avoid_x.element_sum(), self.avoid_y.element_sum()),
            consistency: Vec2::new(self.consistency_x.element_sum(), self.consistency_y.element_sum()),
        }
    }
}

/// [`KrabSums`] over every bird with its nearest periodic image (for a vision that spans the world).
fn krabmaga_nearest_image_sums(c: &Columns<'_>, n: usize, p: Vec2, side: f32, vision2: f32) -> KrabSums {
    let nearest = |d: f32| d - (d / side).round() * side;
    let mut s = KrabSums::default();
    for k in 0..n {
        let d = Vec2::new(nearest(c.x[k] - p.x), nearest(c.y[k] - p.y));
        let d2 = d.length_squared();
        if d2 <= vision2 {
            s.count += 1.0;
            s.cohere += d;
            s.avoid += d / (d2 * d2 + 1.0);
            s.consistency += Vec2::new(c.vx[k], c.vy[k]);
        }
    }
    s
}

/// krABMaga's `JUMP`: the distance a flocker moves per step.
const KRABMAGA_JUMP: f32 = 0.7;

/// [`Sums`] over every bird with its nearest periodic image (for a vision that spans the world).
fn nearest_image_sums(c: &Columns<'_>, n: usize, p: Vec2, period: Vec2, vision2: f32, sep2: f32) -> Sums {
    let nearest = |d: f32, l: f32| d - (d / l).round() * l;
    let mut s = Sums::default();
    for k in 0..n {
        let d = Vec2::new(nearest(c.x[k] - p.x, period.x), nearest(c.y[k] - p.y, period.y));
        let d2 = d.length_squared();
        if d2 <= vision2 {
            s.count += 1.0;
            s.cohere += d;
            s.align += Vec2::new(c.vx[k], c.vy[k]);
            if d2 < sep2 {
                s.separate -= d;
            }
        }
    }
    s
}

/// Fisher–Yates.
fn shuffle(v: &mut [u32], rng: &mut Pcg32) {
    for i in (1..v.len()).rev() {
        let j = rng.random_range(0..=i);
        v.swap(i, j);
    }
}

/// Median wall time of the steps of `runs` seeded runs (the model built outside the clock).
pub fn time_runs(config: Config, krabmaga: bool, runs: u32, seed: u64) -> Vec<Duration> {
    let mut times: Vec<Duration> = (0..runs as u64)
        .map(|r| {
            let seed = seed.wrapping_add(r);
            let mut flock =
                if krabmaga { Flock::krabmaga(config, seed) } else { Flock::new(config, Rules::default(), seed) };
            let t = Instant::now();
            flock.run();
            let elapsed = t.elapsed();
            std::hint::black_box(flock.positions());
            elapsed
        })
        .collect();
    times.sort();
    times
}

/// A reference figure: a framework's wall time for one run or its throughput.
#[derive(Clone, Copy)]
enum Reference {
    Millis(&'static str, f64),
    BirdStepsPerSec(&'static str, f64),
}

fn report(label: &str, config: Config, krabmaga: bool, runs: u32, seed: u64, reference: Option<Reference>) {
    let times = time_runs(config, krabmaga, runs, seed);
    let median = times[times.len() / 2];
    let rate = config.bird_steps() as f64 / median.as_secs_f64();
    let ms = median.as_secs_f64() * 1e3;
    // The flock's crowding at the start and the end of a run (untimed): the work per bird-step.
    let mut flock = if krabmaga { Flock::krabmaga(config, seed) } else { Flock::new(config, Rules::default(), seed) };
    let start = flock.shape().neighbours;
    flock.run();
    let end = flock.shape().neighbours;
    let rules = if krabmaga { "krABMaga rules" } else { "Agents.jl rules" };
    print!(
        "{label:>9} ({rules}): {} birds, side {}, vision {}, {} steps: median {ms:.3} ms over {runs} runs (min {:.3}, \
         max {:.3}), {:.2} M bird-steps/s, neighbours per bird {start:.1} → {end:.1}",
        config.birds,
        config.side,
        config.vision,
        config.steps,
        times[0].as_secs_f64() * 1e3,
        times[times.len() - 1].as_secs_f64() * 1e3,
        rate / 1e6,
    );
    match reference {
        Some(Reference::Millis(who, theirs)) => println!("; {who} {theirs} ms: {:.0}× faster", theirs / ms),
        Some(Reference::BirdStepsPerSec(who, theirs)) => {
            println!("; {who} {:.1} M/s: {:.1}× faster", theirs / 1e6, rate / theirs)
        }
        None => println!(),
    }
}

/// The mean shape over the last `last` steps of `seeds` runs.
fn mean_shape(config: Config, rules: Rules, seeds: u64, last: u32) -> (Shape, Shape) {
    let (mut first, mut end) = (Vec::new(), Vec::new());
    for seed in 0..seeds {
        let mut flock = Flock::new(config, rules, 1000 + seed);
        first.push(flock.shape());
        for step in 0..config.steps {
            flock.step();
            if step + last >= config.steps {
                end.push(flock.shape());
            }
        }
    }
    let mean = |v: &[Shape]| {
        let k = v.len().max(1) as f32;
        Shape {
            polarisation: v.iter().map(|s| s.polarisation).sum::<f32>() / k,
            local_order: v.iter().map(|s| s.local_order).sum::<f32>() / k,
            neighbours: v.iter().map(|s| s.neighbours).sum::<f32>() / k,
            too_close: v.iter().map(|s| s.too_close).sum::<f32>() / k,
        }
    };
    (mean(&first), mean(&end))
}

/// The behaviour checks: alignment emerges, the flock gathers, the separation rule keeps birds
/// apart, runs are reproducible, birds stay in the square.
fn check() -> bool {
    let mut ok = true;
    let mut expect = |what: &str, pass: bool| {
        println!("{} {what}", if pass { "ok  " } else { "FAIL" });
        ok &= pass;
    };
    for (name, config) in [("small", Config::SMALL), ("large", Config::LARGE), ("krabmaga-1k", Config::krabmaga(1000))]
    {
        let (s0, s1) = mean_shape(config, Rules::default(), 4, 10);
        let (_, apart) = mean_shape(config, Rules { separate_factor: 0.0, ..Rules::default() }, 4, 10);
        expect(
            &format!("{name}: polarisation rises from {:.3} to {:.3}", s0.polarisation, s1.polarisation),
            s1.polarisation > s0.polarisation,
        );
        expect(
            &format!("{name}: local order rises from {:.3} to {:.3}", s0.local_order, s1.local_order),
            s1.local_order > s0.local_order + 0.1,
        );
        let aligning = Rules { cohere_factor: 0.0, separate_factor: 0.0, ..Rules::default() };
        let (a0, a1) = mean_shape(config, aligning, 4, 10);
        expect(
            &format!(
                "{name}: alignment alone orders the flock: local order {:.3} → {:.3}, polarisation {:.3} → {:.3}",
                a0.local_order, a1.local_order, a0.polarisation, a1.polarisation
            ),
            a1.local_order > a0.local_order + 0.05 && a1.polarisation > 2.0 * a0.polarisation,
        );
        expect(
            &format!(
                "{name}: neighbours within vision rise from {:.2} to {:.2} (cohesion)",
                s0.neighbours, s1.neighbours
            ),
            s1.neighbours > 1.5 * s0.neighbours,
        );
        // Information only: with these factors cohesion (0.03) outweighs separation (0.015) even
        // inside the minimum distance, so birds do come closer than it.
        println!(
            "info {name}: {:.3} birds closer than the separation per bird ({:.3} at the start), {:.3} without the \
             separation rule",
            s1.too_close, s0.too_close, apart.too_close
        );
        let mut flock = Flock::new(config, Rules::default(), 7);
        flock.run();
        let l = config.side;
        expect(
            &format!("{name}: every bird stays in [0, {l})²"),
            flock.positions().iter().all(|p| p.x >= 0.0 && p.x < l && p.y >= 0.0 && p.y < l),
        );
        expect(
            &format!("{name}: velocities are unit vectors"),
            flock.velocities().all(|v| (v.length() - 1.0).abs() < 1e-4),
        );
        let mut again = Flock::new(config, Rules::default(), 7);
        again.run();
        expect(&format!("{name}: the same seed gives the same flock"), again.positions() == flock.positions());
    }
    // Two birds facing each other across the wrap see each other: alignment turns them.
    let config = Config { birds: 2, side: 10.0, vision: 2.0, steps: 1 };
    let mut pair = Flock::new(config, Rules::default(), 1);
    pair.set_bird(0, Vec2::new(0.2, 5.0), Vec2::Y);
    pair.set_bird(1, Vec2::new(9.5, 5.0), Vec2::X);
    let mut scalar = pair.clone();
    pair.step();
    let turned = pair.velocities().all(|v| v.x > 0.0 && v.y > 0.0);
    expect("two birds across the wrap align with each other", turned);
    scalar.step_scalar();
    // Two birds 0.5 apart flying side by side: the separation rule slows their coming together.
    let side_by_side = |rules: Rules| {
        let mut f = Flock::new(config, rules, 1);
        f.set_bird(0, Vec2::new(5.0, 5.0), Vec2::Y);
        f.set_bird(1, Vec2::new(5.5, 5.0), Vec2::Y);
        f.step();
        let p = f.positions();
        (p[0] - p[1]).length()
    };
    let (with, without) =
        (side_by_side(Rules::default()), side_by_side(Rules { separate_factor: 0.0, ..Rules::default() }));
    expect(
        &format!("two birds 0.5 apart: {with:.4} apart after a step, {without:.4} without the separation rule"),
        with > without,
    );
    let same = pair.velocities().zip(scalar.velocities()).all(|(a, b)| (a - b).length() < 1e-5);
    expect("  ... and the four-lane scan steers them as the bird-by-bird query does", same);
    // The four-lane scan against the bird-by-bird query, one step from the same flocks.
    for (name, config, steps) in
        [("small", Config::SMALL, 30), ("large", Config::LARGE, 30), ("krabmaga-1k", Config::krabmaga(1000), 60)]
    {
        let mut flock = Flock::new(config, Rules::default(), 11);
        for _ in 0..steps {
            flock.step();
        }
        let mut scalar = flock.clone();
        flock.step();
        scalar.step_scalar();
        let worst = flock.velocities().zip(scalar.velocities()).map(|(a, b)| (a - b).length()).fold(0.0f32, f32::max);
        expect(
            &format!("{name}: one step of the four-lane scan equals the bird-by-bird query (|Δv| ≤ {worst:.1e})"),
            worst < 1e-4,
        );
        // krABMaga's rules: the same comparison, bounds, reproducibility.
        let mut flock = Flock::krabmaga(config, 11);
        for _ in 0..steps {
            flock.step();
        }
        let mut scalar = flock.clone();
        flock.step();
        scalar.step_scalar();
        let worst = flock.velocities().zip(scalar.velocities()).map(|(a, b)| (a - b).length()).fold(0.0f32, f32::max);
        expect(
            &format!(
                "{name}, krABMaga rules: one step of the four-lane scan equals the bird-by-bird query (|Δv| ≤ {worst:.1e})"
            ),
            worst < 1e-4,
        );
        let l = config.side;
        let moves = flock.velocities().all(|v| (v.length() - KRABMAGA_JUMP).abs() < 1e-4);
        let inside = flock.positions().iter().all(|p| p.x >= 0.0 && p.x < l && p.y >= 0.0 && p.y < l);
        expect(&format!("{name}, krABMaga rules: every bird moves 0.7 and stays in [0, {l})²"), moves && inside);
        let (mut a, mut b) = (Flock::krabmaga(config, 3), Flock::krabmaga(config, 3));
        a.run();
        b.run();
        expect(&format!("{name}, krABMaga rules: the same seed gives the same flock"), a.positions() == b.positions());
    }
    ok
}

fn usage() -> ExitCode {
    eprintln!(
        "usage: flocking small | large | krabmaga | --check\n       flocking --birds N --side L --vision V --steps S \
         [--runs 20] [--seed S] [--rules agents|krabmaga]"
    );
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut runs = 20u32;
    let mut seed = 42u64;
    let mut custom = Config { birds: 0, side: 0.0, vision: 0.0, steps: 0 };
    let mut presets: Vec<&str> = Vec::new();
    let mut krabmaga_rules = false;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = |name: &str| -> Option<f64> {
            let v = it.next().and_then(|v| v.parse::<f64>().ok());
            if v.is_none() {
                eprintln!("{name} needs a number");
            }
            v
        };
        match a.as_str() {
            "small" | "large" | "krabmaga" | "all" => presets.push(a.as_str()),
            "--rules" => match it.next().map(String::as_str) {
                Some("agents") => krabmaga_rules = false,
                Some("krabmaga") => krabmaga_rules = true,
                _ => return usage(),
            },
            "--check" => return if check() { ExitCode::SUCCESS } else { ExitCode::FAILURE },
            "--birds" => match value(a) {
                Some(v) => custom.birds = v as u32,
                None => return usage(),
            },
            "--side" => match value(a) {
                Some(v) => custom.side = v as f32,
                None => return usage(),
            },
            "--vision" => match value(a) {
                Some(v) => custom.vision = v as f32,
                None => return usage(),
            },
            "--steps" => match value(a) {
                Some(v) => custom.steps = v as u32,
                None => return usage(),
            },
            "--runs" => match value(a) {
                Some(v) if v >= 1.0 => runs = v as u32,
                _ => return usage(),
            },
            "--seed" => match value(a) {
                Some(v) => seed = v as u64,
                None => return usage(),
            },
            _ => return usage(),
        }
    }
    let custom_given = custom.birds > 0 || custom.side > 0.0 || custom.vision > 0.0 || custom.steps > 0;
    if custom_given {
        if !(custom.birds > 0 && custom.side > 0.0 && custom.vision > 0.0 && custom.steps > 0) {
            eprintln!("--birds, --side, --vision and --steps go together, each > 0");
            return usage();
        }
        println!("one thread; wall time of the steps, model built outside the clock");
        report("custom", custom, krabmaga_rules, runs, seed, None);
    }
    if presets.is_empty() && !custom_given {
        presets.push("all");
    }
    if !presets.is_empty() && !custom_given {
        println!("one thread; wall time of the steps, model built outside the clock");
    }
    for preset in presets {
        if matches!(preset, "small" | "all") {
            report("small", Config::SMALL, false, runs, seed, Some(Reference::Millis("Mesa 3.3", 774.0)));
        }
        if matches!(preset, "large" | "all") {
            report("large", Config::LARGE, false, runs, seed, Some(Reference::Millis("Mesa 3.3", 2334.0)));
        }
        if matches!(preset, "krabmaga" | "all") {
            for krabmaga in [false, true] {
                for (n, theirs) in [(1_000, 2.3e6), (10_000, 2.3e6), (100_000, 1.2e6)] {
                    report(
                        &format!("krab-{}k", n / 1000),
                        Config::krabmaga(n),
                        krabmaga,
                        runs,
                        seed,
                        Some(Reference::BirdStepsPerSec("krABMaga", theirs)),
                    );
                }
            }
        }
    }
    ExitCode::SUCCESS
}
