//! The Agents.jl / Mesa rules of ABMFrameworksComparison's "Flocking" (`Flocking/Agents/Flocking.jl`,
//! `Flocking/Mesa/boid.py`), kept as a sequential reference outside `Simulation`: there every step
//! activates the birds one by one in a new random order, and a bird sees the earlier birds of the
//! step where they have already moved — which the library's synchronous step cannot express.
//!
//! - a periodic square of side `L`; birds start at uniform random positions with a velocity
//!   uniform in `[-1, 1]²`;
//! - an activated bird sees the birds (itself excluded) whose nearest periodic image is within the
//!   vision `V`, as they are at that moment;
//! - with `d_j` the displacement to neighbour `j` and `N` their number (at least 1):
//!   `cohere = Σ d_j`, `separate = −Σ_{|d_j| < separation} d_j`, `match = Σ vel_j`, and
//!   `vel ← normalise(vel + (0.03·cohere + 0.015·separate + 0.05·match) / N)` — the three through
//!   Algorithm 1's line 9 (`altruist_model::combine`) with the factors as the gains;
//! - the bird moves `speed · vel` and wraps.
//!
//! Constants (Agents.jl's `flocking_model`, Mesa's `BoidFlockers`): speed 1.0, cohere factor
//! 0.03, separation 1.0, separate factor 0.015, match factor 0.05. Positions and velocities are
//! `f32`, not `f64`.

use altruist_sim::NeighbourGrid;
use altruist_sim::model::{ModelParams, combine};
use glam::Vec2;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg32;

use crate::flock::{Config, Shape};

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

/// A flock under the Agents.jl rules, stepped bird by bird.
#[derive(Clone, Debug)]
pub struct SequentialFlock {
    config: Config,
    rules: Rules,
    /// The three factors as the gains of line 9: `γ1` cohesion, `γ2` separation, `γ3` alignment.
    gains: ModelParams,
    /// Positions in `[0, side)²` at the start of a step (not wrapped during it).
    pos: Vec<Vec2>,
    vel: Vec<Vec2>,
    /// Positions at the start of the step (the grid's).
    start: Vec<Vec2>,
    order: Vec<u32>,
    grid: NeighbourGrid,
    rng: Pcg32,
}

impl SequentialFlock {
    /// Birds at uniform random positions with velocities uniform in `[-1, 1]²`, seeded.
    pub fn new(config: Config, rules: Rules, seed: u64) -> SequentialFlock {
        let mut rng = Pcg32::seed_from_u64(seed);
        let n = config.birds as usize;
        let l = config.side;
        // A neighbour moved at most `speed` since the grid was built: query that much further.
        let grid = NeighbourGrid::new(Vec2::splat(l), (config.vision + rules.speed) / 1.5);
        // `random::<f32>() * l` may round up to `l`: wrap.
        let pos: Vec<Vec2> =
            (0..n).map(|_| grid.wrap(Vec2::new(rng.random::<f32>() * l, rng.random::<f32>() * l))).collect();
        let vel = (0..n).map(|_| Vec2::new(rng.random::<f32>() * 2.0 - 1.0, rng.random::<f32>() * 2.0 - 1.0)).collect();
        let gains = ModelParams {
            gamma_goal: rules.cohere_factor,
            gamma_obstacle: rules.separate_factor,
            gamma_altruism: rules.match_factor,
            ..ModelParams::default()
        };
        SequentialFlock {
            config,
            rules,
            gains,
            pos,
            vel,
            start: Vec::with_capacity(n),
            order: (0..n as u32).collect(),
            grid,
            rng,
        }
    }

    /// Positions, in `[0, side)²`.
    pub fn positions(&self) -> &[Vec2] {
        &self.pos
    }

    /// Velocities (unit after the first step).
    pub fn velocities(&self) -> &[Vec2] {
        &self.vel
    }

    /// Puts bird `i` at `pos` with velocity `vel`.
    pub fn set_bird(&mut self, i: usize, pos: Vec2, vel: Vec2) {
        (self.pos[i], self.vel[i]) = (pos, vel);
    }

    /// One step: every bird, in a new random order, steers and moves.
    pub fn step(&mut self) {
        self.start.clear();
        self.start.extend_from_slice(&self.pos);
        self.grid.rebuild(&self.start);
        shuffle(&mut self.order, &mut self.rng);
        let (vision2, sep2) = (self.config.vision * self.config.vision, self.rules.separation * self.rules.separation);
        let reach = self.config.vision + self.rules.speed;
        for &i in &self.order {
            let i = i as usize;
            let (p, v) = (self.pos[i], self.vel[i]);
            let (mut cohere, mut separate, mut align, mut count) = (Vec2::ZERO, Vec2::ZERO, Vec2::ZERO, 0u32);
            let (pos, vel, start) = (&self.pos, &self.vel, &self.start);
            self.grid.for_each_within_periodic(self.start[i], reach, |j, offset, _| {
                // Bird j was at start[j] when the grid was built; it may have moved since (bird i, not
                // yet activated, is still at its start).
                let k = j as usize;
                let d = offset + (pos[k] - start[k]);
                let d2 = d.length_squared();
                if d2 <= vision2 && k != i {
                    count += 1;
                    cohere += d;
                    align += vel[k];
                    if d2 < sep2 {
                        separate -= d;
                    }
                }
            });
            let steer = combine(&self.gains, cohere, separate, align) / count.max(1) as f32;
            let v = (v + steer).normalize_or(v);
            self.pos[i] = p + v * self.rules.speed;
            self.vel[i] = v;
        }
        for p in &mut self.pos {
            *p = self.grid.wrap(*p);
        }
    }

    /// Runs the configured number of steps.
    pub fn run(&mut self) {
        for _ in 0..self.config.steps {
            self.step();
        }
    }

    /// The flock's shape now.
    pub fn shape(&self) -> Shape {
        Shape::of(self.config.side, self.config.vision, self.rules.separation, &self.pos, &self.vel)
    }
}

/// Fisher–Yates.
fn shuffle(v: &mut [u32], rng: &mut Pcg32) {
    for i in (1..v.len()).rev() {
        let j = rng.random_range(0..=i);
        v.swap(i, j);
    }
}
