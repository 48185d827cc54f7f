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
//!     [--rules agents|krabmaga] [--path baseline|avx2|avx512]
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
//!
//! The neighbour scans run 16 lanes wide on the fastest instruction set the CPU has (AVX-512F,
//! AVX2, else the build's baseline; `--path` chooses), all giving the same flock to the bit; the
//! library's [`NeighbourGrid::for_each_within_periodic`] is the bird-by-bird reference they are
//! checked against (`--check`).
// The one place of the workspace with `unsafe`: the SIMD intrinsics of the scans and the
// prefetch, each behind a run-time check of the instruction set (`[workspace.lints]` denies it
// everywhere else).
#![allow(unsafe_code)]

use std::process::ExitCode;
use std::time::{Duration, Instant};

use altruist_sim::NeighbourGrid;
use altruist_sim::model::{ModelParams, combine};
use glam::{BVec4A, Vec2, Vec4};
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
/// The birds are stored by columns (`x`, `y`, `vx`, `vy`) in cell order ([`Cells`]), re-sorted
/// at every step, so that the birds of a run of cells are a run of the arrays: a query is a few
/// contiguous slices (a fixed stencil of cells), scanned 16 birds at a time on the fastest
/// [`Path`] the CPU has. Birds carry no identity in this model, so the sort changes nothing but
/// the seeded sequence of activation orders.
#[derive(Clone, Debug)]
pub struct Flock {
    config: Config,
    rules: Rules,
    /// krABMaga's flockers rules instead of Agents.jl's (see [`Flock::krabmaga`]).
    krabmaga: bool,
    /// Scratch columns `x`, `y`, `vx`, `vy`: the sort's target, and the next state of a
    /// synchronous step (krABMaga's rules).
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
    /// The reference query's grid (and the wrap).
    grid: NeighbourGrid,
    /// The lane steps' cells.
    cells: Cells,
    rng: Pcg32,
    scratch_pos: Vec<Vec2>,
    /// A query's slot ranges and their shifts (reused).
    ranges: Vec<(std::ops::Range<usize>, Vec2)>,
    /// Cell `c`'s ranges are `ranges[first_range[c]..first_range[c + 1]]` (Agents.jl rules).
    first_range: Vec<u32>,
    /// The scans' sums of a synchronous step (reused).
    krab_sums: Vec<KrabSums>,
    /// The instruction set of the lane scans.
    path: Path,
}

/// Trailing entries of the bird arrays, so that a run's last chunk of [`LANES`] can always be loaded.
const PAD: usize = LANES - 1;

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
            cells: Cells::new(l, reach, AGENTS_CELLS_PER_REACH),
            rng,
            scratch_pos: Vec::with_capacity(n),
            ranges: Vec::new(),
            first_range: Vec::new(),
            krab_sums: Vec::new(),
            path: Path::fastest(),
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
        flock.cells = Cells::new(config.side, config.vision, KRABMAGA_CELLS_PER_REACH);
        flock
    }

    /// One synchronous step of krABMaga's rules, bird by bird with
    /// [`NeighbourGrid::for_each_within_periodic`]: the reference the lanes are checked against.
    fn step_krabmaga_scalar(&mut self) {
        self.sort_by_cell();
        self.rebuild_grid();
        let n = self.len();
        let vision = self.config.vision;
        self.clear_next();
        for i in 0..n {
            let p = Vec2::new(self.x[i], self.y[i]);
            let mut s = KrabSums::default();
            let (vx, vy) = (&self.vx, &self.vy);
            self.grid.for_each_within_periodic(p, vision, |j, d, d2| {
                let k = j as usize;
                s.count += 1.0;
                s.cohere += d;
                s.avoid += d / (d2 * d2 + 1.0);
                s.consistency += Vec2::new(vx[k], vy[k]);
            });
            self.krabmaga_move(i, s);
        }
        self.swap_next();
    }

    /// One synchronous step of krABMaga's rules, scanned in [`LANES`] lanes by `S`.
    fn step_krabmaga_lanes<S: Scan>(&mut self) {
        self.sort_by_cell();
        let n = self.len();
        let vision = self.config.vision;
        let vision2 = vision * vision;
        self.clear_next();
        let mut ranges = std::mem::take(&mut self.ranges);
        let mut sums = std::mem::take(&mut self.krab_sums);

        sums.clear();
        sums.resize(n, KrabSums::default());
        // Cell by cell: the birds of a cell share the stencil's ranges.
        for cy in 0..self.cells.rows {
            for cx in 0..self.cells.cols {
                let c = cy * self.cells.cols + cx;
                let birds = self.cells.starts[c] as usize..self.cells.starts[c + 1] as usize;
                if birds.is_empty() {
                    continue;
                }
                ranges.clear();
                let ranged = self.cells.ranges(cx, cy, &mut ranges);
                let cols = Columns { x: &self.x, y: &self.y, vx: &self.vx, vy: &self.vy };
                for i in birds {
                    let p = Vec2::new(self.x[i], self.y[i]);
                    sums[i] = if ranged {
                        S::krabmaga(&cols, &ranges, p, vision2)
                    } else {
                        krabmaga_nearest_image_sums(&cols, n, p, self.config.side, vision2)
                    };
                }
            }
        }
        // The moves apart from the scans: independent birds, so their divisions and square
        // roots overlap.
        for (i, s) in sums.iter().enumerate() {
            self.krabmaga_move(i, *s);
        }
        self.ranges = ranges;
        self.krab_sums = sums;

        self.swap_next();
    }

    /// Bird `i`'s move under krABMaga's rules from its sums (itself included), into `next`.
    #[inline(always)]
    fn krabmaga_move(&mut self, i: usize, sums: KrabSums) {
        let (p, last) = (Vec2::new(self.x[i], self.y[i]), Vec2::new(self.vx[i], self.vy[i]));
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
        let q = self.wrap(p + d);
        (self.next[0][i], self.next[1][i], self.next[2][i], self.next[3][i]) = (q.x, q.y, d.x, d.y);
    }

    fn clear_next(&mut self) {
        let n = self.len();
        for column in &mut self.next {
            column.clear();
            column.resize(n + PAD, 0.0);
        }
    }

    fn swap_next(&mut self) {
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

    /// `p` wrapped into the square: as is when inside (most birds, most steps), else by
    /// [`NeighbourGrid::wrap`].
    #[inline(always)]
    fn wrap(&self, p: Vec2) -> Vec2 {
        let l = self.config.side;
        if p.x >= 0.0 && p.x < l && p.y >= 0.0 && p.y < l { p } else { self.grid.wrap(p) }
    }

    /// Sorts the birds by cell and stores them in that order: slot `k` is bird `k`.
    fn sort_by_cell(&mut self) {
        let n = self.len();
        self.cells.sort(&self.x[..n], &self.y[..n]);
        for column in &mut self.next {
            column.clear();
            column.resize(n + PAD, 0.0);
        }
        let [x, y, vx, vy] = &mut self.next;
        for (k, &i) in self.cells.order.iter().enumerate() {
            let i = i as usize;
            (x[k], y[k], vx[k], vy[k]) = (self.x[i], self.y[i], self.vx[i], self.vy[i]);
        }
        self.swap_next();
    }

    /// Rebuilds the reference grid on the birds as they are: the grid's robot `j` is slot `j`.
    fn rebuild_grid(&mut self) {
        let n = self.len();
        self.scratch_pos.clear();
        self.scratch_pos.extend((0..n).map(|i| Vec2::new(self.x[i], self.y[i])));
        self.grid.rebuild(&self.scratch_pos);
    }

    /// One step: every bird, in a new random order, steers and moves.
    pub fn step(&mut self) {
        match (self.krabmaga, self.path) {
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            (false, Path::Avx512) => self.step_agents_lanes::<Avx512>(),
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            (false, Path::Avx2) => self.step_agents_lanes::<Avx2>(),
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            (true, Path::Avx512) => self.step_krabmaga_lanes::<Avx512>(),
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            (true, Path::Avx2) => self.step_krabmaga_lanes::<Avx2>(),
            (false, _) => self.step_agents_lanes::<Baseline>(),
            (true, _) => self.step_krabmaga_lanes::<Baseline>(),
        }
    }

    /// The scan path of the lane steps (all give the same flock to the bit).
    pub fn path(&self) -> Path {
        self.path
    }

    /// Uses `path` for the lane scans; `false` (and no change) when the CPU lacks it.
    pub fn set_path(&mut self, path: Path) -> bool {
        let ok = path.available();
        if ok {
            self.path = path;
        }
        ok
    }

    /// One step of the Agents.jl rules, scanned in [`LANES`] lanes by `S`.
    fn step_agents_lanes<S: Scan>(&mut self) {
        self.sort_by_cell();
        shuffle(&mut self.order, &mut self.rng);
        let (vision2, sep2) = (self.config.vision * self.config.vision, self.rules.separation * self.rules.separation);
        let n = self.len();
        // Every cell's stencil ranges, once: they hold during the step.
        let mut ranges = std::mem::take(&mut self.ranges);
        let mut first = std::mem::take(&mut self.first_range);
        ranges.clear();
        first.clear();
        let mut ranged = true;
        for cy in 0..self.cells.rows {
            for cx in 0..self.cells.cols {
                first.push(ranges.len() as u32);
                ranged &= self.cells.ranges(cx, cy, &mut ranges);
            }
        }
        first.push(ranges.len() as u32);
        for (k, &i) in self.order.iter().enumerate() {
            let i = i as usize;
            let (p, v) = (Vec2::new(self.x[i], self.y[i]), Vec2::new(self.vx[i], self.vy[i]));
            let cols = Columns { x: &self.x, y: &self.y, vx: &self.vx, vy: &self.vy };
            // The random order defeats the caches: fetch a later bird's candidates now.
            if let Some(&later) = self.order.get(k + PREFETCH_AHEAD) {
                let c = self.cells.slot_cell[later as usize] as usize;
                for (range, _) in ranges.get(first[c] as usize..first[c + 1] as usize).unwrap_or(&[]) {
                    prefetch(&cols, range.start);
                }
            }
            let sums = if ranged {
                let c = self.cells.slot_cell[i] as usize;
                S::agents(&cols, &ranges[first[c] as usize..first[c + 1] as usize], p, vision2, sep2)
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
        self.ranges = ranges;
        self.first_range = first;
        for i in 0..n {
            let p = self.wrap(Vec2::new(self.x[i], self.y[i]));
            (self.x[i], self.y[i]) = (p.x, p.y);
        }
    }

    /// The same step, bird by bird with [`NeighbourGrid::for_each_within_periodic`] (no lanes):
    /// the reference the lanes are checked against.
    fn step_scalar(&mut self) {
        if self.krabmaga {
            return self.step_krabmaga_scalar();
        }
        self.sort_by_cell();
        self.rebuild_grid();
        shuffle(&mut self.order, &mut self.rng);
        let (vision2, sep2) = (self.config.vision * self.config.vision, self.rules.separation * self.rules.separation);
        let reach = self.config.vision + self.rules.speed;
        let n = self.len();
        let start: Vec<Vec2> = self.positions();
        for &i in &self.order {
            let i = i as usize;
            let (p, v) = (Vec2::new(self.x[i], self.y[i]), Vec2::new(self.vx[i], self.vy[i]));
            let (mut cohere, mut separate, mut align, mut count) = (Vec2::ZERO, Vec2::ZERO, Vec2::ZERO, 0u32);
            self.grid.for_each_within_periodic(p, reach, |j, offset, _| {
                // The grid's robot j is slot k, the bird whose start was at start[k].
                let k = j as usize;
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
            let p = self.wrap(Vec2::new(self.x[i], self.y[i]));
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

/// The lane steps' own cell table (a local helper: [`NeighbourGrid`] does not expose its cell
/// starts, and its per-bird query cost more than the scans). Cells tile the period
/// exactly; birds are counting-sorted by cell; a bird's candidates are a fixed stencil of cells
/// around its own, row by row: every cell that any point of the bird's cell could have within
/// `radius` (a thousandth of a cell wider against rounding), so there is no per-bird geometry.
#[derive(Clone, Debug, Default)]
struct Cells {
    period: f32,
    inv_w: f32,
    inv_h: f32,
    cols: usize,
    rows: usize,
    /// `starts[c]..starts[c + 1]` are the slots of cell `c` (row by row).
    starts: Vec<u32>,
    /// Half-width in cells of each stencil row, from `-widths.len()/2` rows below to as many
    /// above; empty when the stencil would wrap onto itself (then every bird is scanned).
    widths: Vec<usize>,
    /// Slot → bird (input index) of the last sort.
    order: Vec<u32>,
    /// Each slot's cell, and each input bird's, of the last sort.
    slot_cell: Vec<u32>,
    cell_of: Vec<u32>,
}

impl Cells {
    /// Cells at least `radius / per_radius.0` wide and `radius / per_radius.1` tall (a little
    /// more, so that a stencil edge never falls exactly at `radius`) over a square of side
    /// `period`.
    fn new(period: f32, radius: f32, per_radius: (f32, f32)) -> Cells {
        let count = |k: f32| ((period / (radius / k * 1.001)).floor() as usize).max(1);
        let (cols, rows) = (count(per_radius.0), count(per_radius.1));
        let (w, h) = (period / cols as f32, period / rows as f32);
        // Row offset `dr` is `(|dr| − 1)·h` away at least, column offsets likewise in `w`.
        let reach = |gap: f32, side: f32| 1 + ((gap + 1e-3 * side) / side).floor() as usize;
        let m = reach(radius, h);
        let widths: Vec<usize> = (0..=2 * m)
            .map(|j| {
                let dr = j.abs_diff(m);
                let gap = (dr.saturating_sub(1) as f32 * h - 1e-3 * h).max(0.0);
                reach((radius * radius - gap * gap).max(0.0).sqrt(), w)
            })
            .collect();
        let fits = 2 * m < rows && widths.iter().all(|&width| 2 * width < cols);
        Cells {
            period,
            inv_w: 1.0 / w,
            inv_h: 1.0 / h,
            cols,
            rows,
            starts: vec![0; cols * rows + 1],
            widths: if fits { widths } else { Vec::new() },
            order: Vec::new(),
            slot_cell: Vec::new(),
            cell_of: Vec::new(),
        }
    }

    /// The cell of a point in `[0, period)²`.
    #[inline(always)]
    fn index(&self, x: f32, y: f32) -> usize {
        let cx = ((x * self.inv_w) as usize).min(self.cols - 1);
        let cy = ((y * self.inv_h) as usize).min(self.rows - 1);
        cy * self.cols + cx
    }

    /// Counting-sorts the birds at `(x[i], y[i])` by cell into [`Cells::order`].
    fn sort(&mut self, x: &[f32], y: &[f32]) {
        let n = x.len().min(y.len());
        self.starts.fill(0);
        self.cell_of.clear();
        for i in 0..n {
            let c = self.index(x[i], y[i]);
            self.cell_of.push(c as u32);
            self.starts[c + 1] += 1;
        }
        for c in 1..self.starts.len() {
            self.starts[c] += self.starts[c - 1];
        }
        self.order.resize(n, 0);
        for (i, &c) in self.cell_of.iter().enumerate() {
            let slot = &mut self.starts[c as usize];
            self.order[*slot as usize] = i as u32;
            *slot += 1;
        }
        self.slot_cell.clear();
        self.slot_cell.extend(self.order.iter().map(|&i| self.cell_of[i as usize]));
        // Each start was moved to the next cell's: shift back.
        let cells = self.starts.len() - 1;
        self.starts.copy_within(0..cells, 1);
        self.starts[0] = 0;
    }

    /// Pushes the stencil's slot ranges around cell `(cx, cy)` with their periodic shifts (add
    /// the shift to a bird's position to get its image near the cell); `false` if there is no
    /// stencil.
    #[inline(always)]
    fn ranges(&self, cx: usize, cy: usize, out: &mut Vec<(std::ops::Range<usize>, Vec2)>) -> bool {
        let (cols, rows, l) = (self.cols, self.rows, self.period);
        let m = self.widths.len() / 2;
        let slots = |a: usize, b: usize| self.starts[a] as usize..self.starts[b] as usize;
        for (j, &w) in self.widths.iter().enumerate() {
            let r = cy + rows + j - m;
            let (r, sy) = if r < rows {
                (r, -l)
            } else if r < 2 * rows {
                (r - rows, 0.0)
            } else {
                (r - 2 * rows, l)
            };
            let base = r * cols;
            if cx >= w && cx + w < cols {
                out.push((slots(base + cx - w, base + cx + w + 1), Vec2::new(0.0, sy)));
            } else if cx < w {
                out.push((slots(base, base + cx + w + 1), Vec2::new(0.0, sy)));
                out.push((slots(base + cols + cx - w, base + cols), Vec2::new(-l, sy)));
            } else {
                out.push((slots(base + cx - w, base + cols), Vec2::new(0.0, sy)));
                out.push((slots(base, base + cx + w + 1 - cols), Vec2::new(l, sy)));
            }
        }
        !self.widths.is_empty()
    }
}

/// Reference grid cells per query reach (`vision + speed`, or the vision for krABMaga's rules).
const CELLS_PER_REACH: f32 = 1.5;

/// Lane-step cells per reach (columns, rows) under the Agents.jl rules: a 3 × 3 stencil. Of
/// square cells of 1, 1.5, 2, 2.5, 3 and 4 per reach, and of (1, 2), the fastest at krABMaga's
/// sizes: finer cells scan fewer birds but in more, shorter ranges, each with a partly empty last
/// chunk of 16.
const AGENTS_CELLS_PER_REACH: (f32, f32) = (1.0, 1.0);

/// The same under krABMaga's rules (a 5 × 5 stencil): the fastest there of the same choices.
const KRABMAGA_CELLS_PER_REACH: (f32, f32) = (2.0, 2.0);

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

/// Lanes of a scan. A candidate at offset `o` of its slot range is summed in lane `o % LANES`,
/// whatever the path, and the lanes are reduced in one fixed tree (lane `l` plus lane `l + 8`,
/// then `+ 4`, `+ 2`, `+ 1`): so every [`Path`] adds the same numbers in the same order and gives
/// the same flock to the bit (no FMA: products and sums are rounded apart on every path).
const LANES: usize = 16;

/// The instruction set a lane scan is compiled for. The code is the same on every path (plain
/// per-lane arithmetic, vectorised by the compiler): 16 lanes are one AVX-512 register, two AVX2
/// ones or four SSE2 ones.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Path {
    /// The build's baseline (SSE2 on x86-64).
    Baseline,
    /// AVX2, detected at run time.
    Avx2,
    /// AVX-512F, detected at run time.
    Avx512,
}

impl Path {
    /// Every path, slowest first.
    pub const ALL: [Path; 3] = [Path::Baseline, Path::Avx2, Path::Avx512];

    /// Whether this CPU runs it.
    pub fn available(self) -> bool {
        match self {
            Path::Baseline => true,
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            Path::Avx2 => std::is_x86_feature_detected!("avx2"),
            #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
            Path::Avx512 => std::is_x86_feature_detected!("avx512f"),
            #[cfg(not(any(target_arch = "x86", target_arch = "x86_64")))]
            _ => false,
        }
    }

    /// The fastest path this CPU runs.
    pub fn fastest() -> Path {
        Path::ALL.into_iter().rev().find(|p| p.available()).unwrap_or(Path::Baseline)
    }
}

/// A slot range and the periodic shift of its birds' images.
type Ranged = (std::ops::Range<usize>, Vec2);

/// One path's lane scans of a bird's slot ranges (with their periodic shifts) from its position
/// `p`. Every implementation adds the same numbers in the same lanes and order (see [`LANES`]).
trait Scan {
    /// [`Sums`] under the Agents.jl rules.
    fn agents(c: &Columns<'_>, ranges: &[Ranged], p: Vec2, vision2: f32, sep2: f32) -> Sums;
    /// [`KrabSums`] under krABMaga's rules.
    fn krabmaga(c: &Columns<'_>, ranges: &[Ranged], p: Vec2, vision2: f32) -> KrabSums;
}

/// The reference path, in four-lane vectors (`glam::Vec4`: SSE2 on x86-64, NEON on AArch64):
/// the 16 lanes as four groups, a group skipped where the range has ended or no bird in it is
/// seen (adding nothing is adding the +0 the other paths add: an accumulator that starts at +0
/// never becomes −0).
struct Baseline;

/// One accumulator's four groups (lanes 0–3, 4–7, 8–11, 12–15), reduced in [`LANES`]'s tree.
#[inline(always)]
fn reduce4(g: [Vec4; 4]) -> f32 {
    let t4 = (g[0] + g[2]) + (g[1] + g[3]);
    (t4.x + t4.z) + (t4.y + t4.w)
}

/// The group of four lanes at slot `k` of a range with `rem` slots left from it: its columns, and
/// the mask of the lanes in the range.
#[inline(always)]
fn group(c: &Columns<'_>, k: usize, rem: usize) -> ([Vec4; 4], BVec4A) {
    let load = |column: &[f32]| Vec4::from_slice(&column[k..k + 4]);
    let mask = Vec4::new(0.0, 1.0, 2.0, 3.0).cmplt(Vec4::splat(rem.min(4) as f32));
    ([load(c.x), load(c.y), load(c.vx), load(c.vy)], mask)
}

impl Scan for Baseline {
    fn agents(c: &Columns<'_>, ranges: &[Ranged], p: Vec2, vision2: f32, sep2: f32) -> Sums {
        let (v2, s2) = (Vec4::splat(vision2), Vec4::splat(sep2));
        // count, cohere x/y, separate x/y, align x/y.
        let mut acc = [[Vec4::ZERO; 7]; 4];
        for (range, shift) in ranges {
            let o = p - *shift;
            let (ox, oy) = (Vec4::splat(o.x), Vec4::splat(o.y));
            let mut k = range.start;
            while k < range.end {
                for (g, a) in acc.iter_mut().enumerate() {
                    let j = k + 4 * g;
                    if j >= range.end {
                        break;
                    }
                    let ([x, y, vx, vy], lanes) = group(c, j, range.end - j);
                    let (dx, dy) = (x - ox, y - oy);
                    let d2 = dx * dx + dy * dy;
                    let seen = d2.cmple(v2) & lanes;
                    if !seen.any() {
                        continue;
                    }
                    let close = d2.cmplt(s2) & seen;
                    let pick = |m: BVec4A, v: Vec4| Vec4::select(m, v, Vec4::ZERO);
                    a[0] += pick(seen, Vec4::ONE);
                    a[1] += pick(seen, dx);
                    a[2] += pick(seen, dy);
                    a[3] -= pick(close, dx);
                    a[4] -= pick(close, dy);
                    a[5] += pick(seen, vx);
                    a[6] += pick(seen, vy);
                }
                k += LANES;
            }
        }
        let r: [f32; 7] = std::array::from_fn(|q| reduce4(acc.map(|a| a[q])));
        Sums {
            count: r[0],
            cohere: Vec2::new(r[1], r[2]),
            separate: Vec2::new(r[3], r[4]),
            align: Vec2::new(r[5], r[6]),
        }
    }

    fn krabmaga(c: &Columns<'_>, ranges: &[Ranged], p: Vec2, vision2: f32) -> KrabSums {
        let v2 = Vec4::splat(vision2);
        // count, cohere x/y, avoid x/y, consistency x/y.
        let mut acc = [[Vec4::ZERO; 7]; 4];
        for (range, shift) in ranges {
            let o = p - *shift;
            let (ox, oy) = (Vec4::splat(o.x), Vec4::splat(o.y));
            let mut k = range.start;
            while k < range.end {
                for (g, a) in acc.iter_mut().enumerate() {
                    let j = k + 4 * g;
                    if j >= range.end {
                        break;
                    }
                    let ([x, y, vx, vy], lanes) = group(c, j, range.end - j);
                    let (dx, dy) = (x - ox, y - oy);
                    let d2 = dx * dx + dy * dy;
                    let seen = d2.cmple(v2) & lanes;
                    if !seen.any() {
                        continue;
                    }
                    let w = Vec4::ONE / (d2 * d2 + Vec4::ONE);
                    let pick = |v: Vec4| Vec4::select(seen, v, Vec4::ZERO);
                    a[0] += pick(Vec4::ONE);
                    a[1] += pick(dx);
                    a[2] += pick(dy);
                    a[3] += pick(dx * w);
                    a[4] += pick(dy * w);
                    a[5] += pick(vx);
                    a[6] += pick(vy);
                }
                k += LANES;
            }
        }
        let r: [f32; 7] = std::array::from_fn(|q| reduce4(acc.map(|a| a[q])));
        KrabSums {
            count: r[0],
            cohere: Vec2::new(r[1], r[2]),
            avoid: Vec2::new(r[3], r[4]),
            consistency: Vec2::new(r[5], r[6]),
        }
    }
}

/// AVX2: the 16 lanes as two 8-lane registers; the upper one is skipped where the chunk's range
/// has ended (adding nothing is adding the +0 the other paths add).
#[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
struct Avx2;

/// AVX-512F: the 16 lanes as one register, masked adds.
#[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
struct Avx512;

#[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
impl Scan for Avx2 {
    fn agents(c: &Columns<'_>, ranges: &[Ranged], p: Vec2, vision2: f32, sep2: f32) -> Sums {
        // SAFETY: `Flock::set_path` and `Path::fastest` choose this path only where AVX2 is.
        unsafe { x86::agents_avx2(c, ranges, p, vision2, sep2) }
    }

    fn krabmaga(c: &Columns<'_>, ranges: &[Ranged], p: Vec2, vision2: f32) -> KrabSums {
        // SAFETY: as above.
        unsafe { x86::krabmaga_avx2(c, ranges, p, vision2) }
    }
}

#[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
impl Scan for Avx512 {
    fn agents(c: &Columns<'_>, ranges: &[Ranged], p: Vec2, vision2: f32, sep2: f32) -> Sums {
        // SAFETY: `Flock::set_path` and `Path::fastest` choose this path only where AVX-512F is.
        unsafe { x86::agents_avx512(c, ranges, p, vision2, sep2) }
    }

    fn krabmaga(c: &Columns<'_>, ranges: &[Ranged], p: Vec2, vision2: f32) -> KrabSums {
        // SAFETY: as above.
        unsafe { x86::krabmaga_avx512(c, ranges, p, vision2) }
    }
}

/// The AVX2 and AVX-512F scans. Each chunk is `LANES` slots from `k`; every column holds at
/// least `range.end + PAD` entries (checked per range), so the loads stay in bounds. The
/// AVX-512 intrinsics and safe `#[target_feature]` functions need Rust 1.89.
#[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
#[clippy::msrv = "1.89"]
mod x86 {
    #[cfg(target_arch = "x86")]
    use std::arch::x86::*;
    #[cfg(target_arch = "x86_64")]
    use std::arch::x86_64::*;

    use super::{Columns, KrabSums, LANES, PAD, Ranged, Sums};
    use glam::Vec2;
    use std::ops::Range;

    /// The columns' common length, and a check that a range's last chunk fits in it.
    fn fits(c: &Columns<'_>, range: &Range<usize>) -> bool {
        let len = c.x.len().min(c.y.len()).min(c.vx.len()).min(c.vy.len());
        range.start <= range.end && range.end + PAD <= len
    }

    /// The tree of [`super::LANES`]: 8 + 8, then 4 + 4, 2 + 2, 1 + 1.
    #[target_feature(enable = "avx2")]
    fn reduce8(t8: __m256) -> f32 {
        let t4 = _mm_add_ps(_mm256_castps256_ps128(t8), _mm256_extractf128_ps::<1>(t8));
        let t2 = _mm_add_ps(t4, _mm_movehl_ps(t4, t4));
        _mm_cvtss_f32(_mm_add_ss(t2, _mm_shuffle_ps::<1>(t2, t2)))
    }

    #[target_feature(enable = "avx2")]
    fn reduce2x8(lo: __m256, hi: __m256) -> f32 {
        reduce8(_mm256_add_ps(lo, hi))
    }

    #[target_feature(enable = "avx512f")]
    fn reduce16(a: __m512) -> f32 {
        let hi = _mm256_castpd_ps(_mm512_extractf64x4_pd::<1>(_mm512_castps_pd(a)));
        reduce8(_mm256_add_ps(_mm512_castps512_ps256(a), hi))
    }

    /// An 8-lane accumulator pair: lanes 0–7 and 8–15 of the 16 of [`super::LANES`].
    #[derive(Clone, Copy)]
    struct Pair(__m256, __m256);

    impl Pair {
        #[target_feature(enable = "avx2")]
        fn zero() -> Pair {
            Pair(_mm256_setzero_ps(), _mm256_setzero_ps())
        }

        /// Adds `v` in the lanes of `mask` to the half `half` (0 or 8).
        #[target_feature(enable = "avx2")]
        #[inline]
        fn add(&mut self, half: usize, mask: __m256, v: __m256) {
            let acc = if half == 0 { &mut self.0 } else { &mut self.1 };
            *acc = _mm256_add_ps(*acc, _mm256_and_ps(mask, v));
        }

        /// Subtracts `v` in the lanes of `mask` from the half `half` (0 or 8).
        #[target_feature(enable = "avx2")]
        #[inline]
        fn sub(&mut self, half: usize, mask: __m256, v: __m256) {
            let acc = if half == 0 { &mut self.0 } else { &mut self.1 };
            *acc = _mm256_sub_ps(*acc, _mm256_and_ps(mask, v));
        }

        #[target_feature(enable = "avx2")]
        fn sum(self) -> f32 {
            reduce2x8(self.0, self.1)
        }
    }

    /// Lane masks of a chunk with `rem` slots left: lanes 0–7 and 8–15.
    #[target_feature(enable = "avx2")]
    fn masks(rem: usize) -> (__m256, __m256) {
        let rem = _mm256_set1_epi32(rem.min(LANES) as i32);
        let lo = _mm256_cmpgt_epi32(rem, _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
        let hi = _mm256_cmpgt_epi32(rem, _mm256_setr_epi32(8, 9, 10, 11, 12, 13, 14, 15));
        (_mm256_castsi256_ps(lo), _mm256_castsi256_ps(hi))
    }

    /// Eight candidate lanes as a bird at `p` sees them: offsets, squared distances, velocities,
    /// and the lanes within the vision.
    struct Lanes8 {
        dx: __m256,
        dy: __m256,
        d2: __m256,
        vx: __m256,
        vy: __m256,
        seen: __m256,
    }

    /// Calls `visit(half, lanes)` for every half-chunk of `ranges` (lanes 0–7, then 8–15 of each
    /// chunk of [`super::LANES`] slots) with a bird within the vision of `p`.
    #[target_feature(enable = "avx2")]
    #[inline]
    fn scan8(c: &Columns<'_>, ranges: &[Ranged], p: Vec2, vision2: f32, mut visit: impl FnMut(usize, &Lanes8)) {
        let v2 = _mm256_set1_ps(vision2);
        for (range, shift) in ranges {
            assert!(fits(c, range), "slot range past the bird arrays");
            let o = p - *shift;
            let (ox, oy) = (_mm256_set1_ps(o.x), _mm256_set1_ps(o.y));
            let mut k = range.start;
            while k < range.end {
                let rem = range.end - k;
                let (m_lo, m_hi) = masks(rem);
                // Lanes 0–7, then 8–15 if the range reaches them.
                for (half, lanes) in [(0, m_lo), (8, m_hi)] {
                    if half == 8 && rem <= 8 {
                        break;
                    }
                    let j = k + half;
                    // SAFETY: `fits`: `j + 8 ≤ range.end + PAD ≤` every column's length.
                    let (x, y, vx, vy) = unsafe {
                        (
                            _mm256_loadu_ps(c.x.as_ptr().add(j)),
                            _mm256_loadu_ps(c.y.as_ptr().add(j)),
                            _mm256_loadu_ps(c.vx.as_ptr().add(j)),
                            _mm256_loadu_ps(c.vy.as_ptr().add(j)),
                        )
                    };
                    let dx = _mm256_sub_ps(x, ox);
                    let dy = _mm256_sub_ps(y, oy);
                    let d2 = _mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy));
                    let seen = _mm256_and_ps(_mm256_cmp_ps::<_CMP_LE_OQ>(d2, v2), lanes);
                    if _mm256_movemask_ps(seen) != 0 {
                        visit(half, &Lanes8 { dx, dy, d2, vx, vy, seen });
                    }
                }
                k += LANES;
            }
        }
    }

    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn agents_avx2(c: &Columns<'_>, ranges: &[Ranged], p: Vec2, vision2: f32, sep2: f32) -> Sums {
        let (s2, one) = (_mm256_set1_ps(sep2), _mm256_set1_ps(1.0));
        let [mut n, mut cx, mut cy, mut sx, mut sy, mut ax, mut ay] = [Pair::zero(); 7];
        scan8(c, ranges, p, vision2, |half, l| {
            let close = _mm256_and_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(l.d2, s2), l.seen);
            n.add(half, l.seen, one);
            cx.add(half, l.seen, l.dx);
            cy.add(half, l.seen, l.dy);
            ax.add(half, l.seen, l.vx);
            ay.add(half, l.seen, l.vy);
            sx.sub(half, close, l.dx);
            sy.sub(half, close, l.dy);
        });
        Sums {
            count: n.sum(),
            cohere: Vec2::new(cx.sum(), cy.sum()),
            separate: Vec2::new(sx.sum(), sy.sum()),
            align: Vec2::new(ax.sum(), ay.sum()),
        }
    }

    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn krabmaga_avx2(c: &Columns<'_>, ranges: &[Ranged], p: Vec2, vision2: f32) -> KrabSums {
        let one = _mm256_set1_ps(1.0);
        let [mut n, mut cx, mut cy, mut wx, mut wy, mut lx, mut ly] = [Pair::zero(); 7];
        scan8(c, ranges, p, vision2, |half, l| {
            let w = _mm256_div_ps(one, _mm256_add_ps(_mm256_mul_ps(l.d2, l.d2), one));
            n.add(half, l.seen, one);
            cx.add(half, l.seen, l.dx);
            cy.add(half, l.seen, l.dy);
            wx.add(half, l.seen, _mm256_mul_ps(l.dx, w));
            wy.add(half, l.seen, _mm256_mul_ps(l.dy, w));
            lx.add(half, l.seen, l.vx);
            ly.add(half, l.seen, l.vy);
        });
        KrabSums {
            count: n.sum(),
            cohere: Vec2::new(cx.sum(), cy.sum()),
            avoid: Vec2::new(wx.sum(), wy.sum()),
            consistency: Vec2::new(lx.sum(), ly.sum()),
        }
    }

    /// The mask of the first `rem` lanes of a chunk.
    #[inline(always)]
    fn mask16(rem: usize) -> __mmask16 {
        if rem >= LANES { 0xffff } else { ((1u32 << rem) - 1) as __mmask16 }
    }

    /// Sixteen candidate lanes as a bird at `p` sees them: offsets, squared distances,
    /// velocities, and the lanes within the vision.
    struct Lanes16 {
        dx: __m512,
        dy: __m512,
        d2: __m512,
        vx: __m512,
        vy: __m512,
        seen: __mmask16,
    }

    /// Calls `visit(lanes)` for every chunk of [`super::LANES`] slots of `ranges` with a bird
    /// within the vision of `p`.
    #[target_feature(enable = "avx512f")]
    #[inline]
    fn scan16(c: &Columns<'_>, ranges: &[Ranged], p: Vec2, vision2: f32, mut visit: impl FnMut(&Lanes16)) {
        let v2 = _mm512_set1_ps(vision2);
        for (range, shift) in ranges {
            assert!(fits(c, range), "slot range past the bird arrays");
            let o = p - *shift;
            let (ox, oy) = (_mm512_set1_ps(o.x), _mm512_set1_ps(o.y));
            let mut k = range.start;
            while k < range.end {
                let lanes = mask16(range.end - k);
                // SAFETY: `fits`: `k + 16 ≤ range.end + PAD ≤` every column's length.
                let (x, y, vx, vy) = unsafe {
                    (
                        _mm512_loadu_ps(c.x.as_ptr().add(k)),
                        _mm512_loadu_ps(c.y.as_ptr().add(k)),
                        _mm512_loadu_ps(c.vx.as_ptr().add(k)),
                        _mm512_loadu_ps(c.vy.as_ptr().add(k)),
                    )
                };
                let dx = _mm512_sub_ps(x, ox);
                let dy = _mm512_sub_ps(y, oy);
                let d2 = _mm512_add_ps(_mm512_mul_ps(dx, dx), _mm512_mul_ps(dy, dy));
                let seen = _mm512_mask_cmp_ps_mask::<_CMP_LE_OQ>(lanes, d2, v2);
                k += LANES;
                if seen != 0 {
                    visit(&Lanes16 { dx, dy, d2, vx, vy, seen });
                }
            }
        }
    }

    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn agents_avx512(c: &Columns<'_>, ranges: &[Ranged], p: Vec2, vision2: f32, sep2: f32) -> Sums {
        let (s2, one) = (_mm512_set1_ps(sep2), _mm512_set1_ps(1.0));
        let [mut n, mut cx, mut cy, mut sx, mut sy, mut ax, mut ay] = [_mm512_setzero_ps(); 7];
        scan16(c, ranges, p, vision2, |l| {
            let close = _mm512_mask_cmp_ps_mask::<_CMP_LT_OQ>(l.seen, l.d2, s2);
            n = _mm512_mask_add_ps(n, l.seen, n, one);
            cx = _mm512_mask_add_ps(cx, l.seen, cx, l.dx);
            cy = _mm512_mask_add_ps(cy, l.seen, cy, l.dy);
            sx = _mm512_mask_sub_ps(sx, close, sx, l.dx);
            sy = _mm512_mask_sub_ps(sy, close, sy, l.dy);
            ax = _mm512_mask_add_ps(ax, l.seen, ax, l.vx);
            ay = _mm512_mask_add_ps(ay, l.seen, ay, l.vy);
        });
        Sums {
            count: reduce16(n),
            cohere: Vec2::new(reduce16(cx), reduce16(cy)),
            separate: Vec2::new(reduce16(sx), reduce16(sy)),
            align: Vec2::new(reduce16(ax), reduce16(ay)),
        }
    }

    #[target_feature(enable = "avx512f")]
    pub(super) unsafe fn krabmaga_avx512(c: &Columns<'_>, ranges: &[Ranged], p: Vec2, vision2: f32) -> KrabSums {
        let one = _mm512_set1_ps(1.0);
        let [mut n, mut cx, mut cy, mut wx, mut wy, mut lx, mut ly] = [_mm512_setzero_ps(); 7];
        scan16(c, ranges, p, vision2, |l| {
            let w = _mm512_div_ps(one, _mm512_add_ps(_mm512_mul_ps(l.d2, l.d2), one));
            n = _mm512_mask_add_ps(n, l.seen, n, one);
            cx = _mm512_mask_add_ps(cx, l.seen, cx, l.dx);
            cy = _mm512_mask_add_ps(cy, l.seen, cy, l.dy);
            wx = _mm512_mask_add_ps(wx, l.seen, wx, _mm512_mul_ps(l.dx, w));
            wy = _mm512_mask_add_ps(wy, l.seen, wy, _mm512_mul_ps(l.dy, w));
            lx = _mm512_mask_add_ps(lx, l.seen, lx, l.vx);
            ly = _mm512_mask_add_ps(ly, l.seen, ly, l.vy);
        });
        KrabSums {
            count: reduce16(n),
            cohere: Vec2::new(reduce16(cx), reduce16(cy)),
            avoid: Vec2::new(reduce16(wx), reduce16(wy)),
            consistency: Vec2::new(reduce16(lx), reduce16(ly)),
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

/// Birds ahead in the activation order whose candidates are prefetched.
const PREFETCH_AHEAD: usize = 2;

/// Asks for the cache lines of slot `k` of every column (a hint: no effect on results).
#[inline(always)]
fn prefetch(c: &Columns<'_>, k: usize) {
    #[cfg(any(target_arch = "x86", target_arch = "x86_64"))]
    {
        #[cfg(target_arch = "x86")]
        use std::arch::x86::{_MM_HINT_T0, _mm_prefetch};
        #[cfg(target_arch = "x86_64")]
        use std::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        for column in [c.x, c.y, c.vx, c.vy] {
            if let Some(v) = column.get(k) {
                // SAFETY: a prefetch of an address inside the slice; it never faults.
                unsafe { _mm_prefetch::<_MM_HINT_T0>((v as *const f32).cast::<i8>()) };
            }
        }
    }
    #[cfg(not(any(target_arch = "x86", target_arch = "x86_64")))]
    let _ = (c, k);
}

/// Fisher–Yates.
fn shuffle(v: &mut [u32], rng: &mut Pcg32) {
    for i in (1..v.len()).rev() {
        let j = rng.random_range(0..=i);
        v.swap(i, j);
    }
}

/// Median wall time of the steps of `runs` seeded runs (the model built outside the clock).
pub fn time_runs(config: Config, krabmaga: bool, runs: u32, seed: u64, path: Path) -> Vec<Duration> {
    let mut times: Vec<Duration> = (0..runs as u64)
        .map(|r| {
            let seed = seed.wrapping_add(r);
            let mut flock =
                if krabmaga { Flock::krabmaga(config, seed) } else { Flock::new(config, Rules::default(), seed) };
            flock.set_path(path);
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

/// How to run the timed workloads.
#[derive(Clone, Copy)]
struct Timing {
    runs: u32,
    seed: u64,
    path: Path,
}

fn report(label: &str, config: Config, krabmaga: bool, timing: Timing, reference: Option<Reference>) {
    let Timing { runs, seed, path } = timing;
    let times = time_runs(config, krabmaga, runs, seed, path);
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
        "{label:>9} ({rules}, {path:?}): {} birds, side {}, vision {}, {} steps: median {ms:.3} ms over {runs} runs (min {:.3}, \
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
    expect("  ... and the lane scan steers them as the bird-by-bird query does", same);
    // The lane scan (the fastest path) against the bird-by-bird query, one step from the same
    // flocks.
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
            &format!("{name}: one step of the lane scan equals the bird-by-bird query (|Δv| ≤ {worst:.1e})"),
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
                "{name}, krABMaga rules: one step of the lane scan equals the bird-by-bird query (|Δv| ≤ {worst:.1e})"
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
    // Every scan path this CPU runs gives the baseline path's flock, to the bit: the same lanes,
    // the same order of additions, no FMA.
    for (name, config) in [("small", Config::SMALL), ("krabmaga-1k", Config::krabmaga(1000))] {
        for krabmaga in [false, true] {
            let run = |path: Path| {
                let mut f = if krabmaga { Flock::krabmaga(config, 5) } else { Flock::new(config, Rules::default(), 5) };
                f.set_path(path);
                for _ in 0..60 {
                    f.step();
                }
                let bits: Vec<[u32; 4]> = f
                    .positions()
                    .iter()
                    .zip(f.velocities())
                    .map(|(p, v)| [p.x.to_bits(), p.y.to_bits(), v.x.to_bits(), v.y.to_bits()])
                    .collect();
                bits
            };
            let reference = run(Path::Baseline);
            let rules = if krabmaga { "krABMaga rules" } else { "Agents.jl rules" };
            for path in [Path::Avx2, Path::Avx512] {
                if path.available() {
                    expect(
                        &format!("{name}, {rules}: the {path:?} scans give the baseline flock to the bit (60 steps)"),
                        run(path) == reference,
                    );
                } else {
                    println!("info {name}, {rules}: no {path:?} on this CPU, not compared");
                }
            }
        }
    }
    ok
}

fn usage() -> ExitCode {
    eprintln!(
        "usage: flocking small | large | krabmaga | --check\n       flocking --birds N --side L --vision V --steps S \
         [--runs 20] [--seed S] [--rules agents|krabmaga] [--path baseline|avx2|avx512]"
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
    let mut path = Path::fastest();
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
            "--path" => match it.next().map(String::as_str) {
                Some("baseline") => path = Path::Baseline,
                Some("avx2") if Path::Avx2.available() => path = Path::Avx2,
                Some("avx512") if Path::Avx512.available() => path = Path::Avx512,
                _ => {
                    eprintln!("--path: baseline, or avx2 / avx512 where the CPU has them");
                    return usage();
                }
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
    let timing = Timing { runs, seed, path };
    let custom_given = custom.birds > 0 || custom.side > 0.0 || custom.vision > 0.0 || custom.steps > 0;
    if custom_given {
        if !(custom.birds > 0 && custom.side > 0.0 && custom.vision > 0.0 && custom.steps > 0) {
            eprintln!("--birds, --side, --vision and --steps go together, each > 0");
            return usage();
        }
        println!("one thread; wall time of the steps, model built outside the clock");
        report("custom", custom, krabmaga_rules, timing, None);
    }
    if presets.is_empty() && !custom_given {
        presets.push("all");
    }
    if !presets.is_empty() && !custom_given {
        println!("one thread; wall time of the steps, model built outside the clock");
    }
    for preset in presets {
        if matches!(preset, "small" | "all") {
            report("small", Config::SMALL, false, timing, Some(Reference::Millis("Mesa 3.3", 774.0)));
        }
        if matches!(preset, "large" | "all") {
            report("large", Config::LARGE, false, timing, Some(Reference::Millis("Mesa 3.3", 2334.0)));
        }
        if matches!(preset, "krabmaga" | "all") {
            for krabmaga in [false, true] {
                for (n, theirs) in [(1_000, 2.3e6), (10_000, 2.3e6), (100_000, 1.2e6)] {
                    report(
                        &format!("krab-{}k", n / 1000),
                        Config::krabmaga(n),
                        krabmaga,
                        timing,
                        Some(Reference::BirdStepsPerSec("krABMaga", theirs)),
                    );
                }
            }
        }
    }
    ExitCode::SUCCESS
}
