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
//! A bird scans the others by the grid's per-bird query (`SequentialScan::Plain`) in sparse flocks,
//! or eight slots at a time in SIMD lanes over the birds' columns in slot order, which the moves
//! update in place (`SequentialScan::Lanes`, with `SequentialScan::Scalar` its reference to the
//! bit), when a bird's query square holds 16 birds or more on average: chosen from the workload
//! (`SequentialScan::for_workload`).
//!
//! Constants (Agents.jl's `flocking_model`, Mesa's `BoidFlockers`): speed 1.0, cohere factor
//! 0.03, separation 1.0, separate factor 0.015, match factor 0.05. Positions and velocities are
//! `f32`, not `f64`.

use altruist_sim::model::{ModelParams, combine};
use altruist_sim::space::grid::nearest_image;
use altruist_sim::{LANES, NeighbourGrid, f32x8, lane_sum};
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

/// How an activated bird scans the others.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SequentialScan {
    /// One bird at a time through the grid's query (`for_each_within_periodic`, cells of a
    /// third less than the vision plus a move): the cheaper scan in sparse flocks.
    Plain,
    /// Eight slots of the grid's ranges at a time in SIMD lanes, over columns in slot order (cells
    /// of the vision plus a move): the cheaper scan when a bird's query square holds 16 birds or
    /// more on average.
    Lanes,
    /// The same slots one at a time, each added in its lane: the lanes' reference, equal to the
    /// bit.
    Scalar,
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
    /// The birds' current positions (unwrapped during a step) and velocities by field, in the
    /// grid's slot order, updated as each bird moves; and each bird's slot.
    slots: SlotColumns,
    rng: Pcg32,
    /// How a bird scans the others. (default: [`SequentialScan::for_workload`])
    pub scan: SequentialScan,
}

/// The birds' data by field in the grid's slot order.
#[derive(Clone, Debug, Default)]
struct SlotColumns {
    x: Vec<f32>,
    y: Vec<f32>,
    vx: Vec<f32>,
    vy: Vec<f32>,
    slot_of: Vec<u32>,
}

/// What an activated bird sums over the birds within its vision: `Σ d`, `Σ d` of the too close,
/// `Σ vel`, their number.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Sums {
    cohere: Vec2,
    close: Vec2,
    align: Vec2,
    count: u32,
}

impl SequentialScan {
    /// The cheaper scan for `config`: lanes when a bird's query square (side `2·(vision + speed)`)
    /// holds at least 16 birds on average, else plain. A choice from the workload, before any
    /// run: each scan is deterministic, and the two give different roundings of the same rules.
    pub fn for_workload(config: &Config, rules: &Rules) -> SequentialScan {
        let side = 2.0 * (config.vision + rules.speed);
        let per_query = config.birds as f32 * side * side / (config.side * config.side);
        if per_query >= 2.0 * LANES as f32 { SequentialScan::Lanes } else { SequentialScan::Plain }
    }

    /// The grid's cell for this scan.
    fn cell(self, config: &Config, rules: &Rules) -> f32 {
        let reach = config.vision + rules.speed;
        if self == SequentialScan::Plain { reach / 1.5 } else { reach }
    }
}

impl SequentialFlock {
    /// Birds at uniform random positions with velocities uniform in `[-1, 1]²`, seeded.
    pub fn new(config: Config, rules: Rules, seed: u64) -> SequentialFlock {
        let mut rng = Pcg32::seed_from_u64(seed);
        let n = config.birds as usize;
        let l = config.side;
        let scan = SequentialScan::for_workload(&config, &rules);
        let grid = NeighbourGrid::new(Vec2::splat(l), scan.cell(&config, &rules));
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
            slots: SlotColumns::default(),
            rng,
            scan,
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
        let cell = self.scan.cell(&self.config, &self.rules);
        if self.grid.cell_size() != cell {
            // The scan was changed after `new`: its grid (once).
            self.grid = NeighbourGrid::new(Vec2::splat(self.config.side), cell);
        }
        if self.scan == SequentialScan::Plain {
            self.step_plain();
        } else {
            self.step_in_slots();
        }
    }

    /// [`SequentialFlock::step`] through the grid's per-bird query.
    fn step_plain(&mut self) {
        self.start.clear();
        self.start.extend_from_slice(&self.pos);
        self.grid.rebuild(&self.start);
        shuffle(&mut self.order, &mut self.rng);
        let (vision2, sep2) = (self.config.vision * self.config.vision, self.rules.separation * self.rules.separation);
        // A neighbour moved at most `speed` since the grid was built: query that much further.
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

    /// [`SequentialFlock::step`] over the birds' columns in slot order, updated as they move.
    fn step_in_slots(&mut self) {
        self.start.clear();
        self.start.extend_from_slice(&self.pos);
        self.grid.rebuild(&self.start);
        let order = self.grid.cell_order();
        let c = &mut self.slots;
        c.slot_of.resize(order.len(), 0);
        for column in [&mut c.x, &mut c.y, &mut c.vx, &mut c.vy] {
            column.clear();
        }
        for (slot, &i) in order.iter().enumerate() {
            let (p, v) = (self.pos[i as usize], self.vel[i as usize]);
            c.x.push(p.x);
            c.y.push(p.y);
            c.vx.push(v.x);
            c.vy.push(v.y);
            c.slot_of[i as usize] = slot as u32;
        }
        shuffle(&mut self.order, &mut self.rng);
        for k in 0..self.order.len() {
            let i = self.order[k] as usize;
            let (p, v) = (self.pos[i], self.vel[i]);
            let me = self.slots.slot_of[i] as usize;
            let s =
                if self.scan == SequentialScan::Lanes { self.sums_in_lanes(p, me) } else { self.sums_by_lane(p, me) };
            let steer = combine(&self.gains, s.cohere, -s.close, s.align) / s.count.max(1) as f32;
            let v = (v + steer).normalize_or(v);
            let q = p + v * self.rules.speed;
            (self.pos[i], self.vel[i]) = (q, v);
            let c = &mut self.slots;
            (c.x[me], c.y[me], c.vx[me], c.vy[me]) = (q.x, q.y, v.x, v.y);
        }
        for p in &mut self.pos {
            *p = self.grid.wrap(*p);
        }
    }

    /// Calls `f(range, origin, nearest)` for the slot ranges that hold every bird that may be
    /// within the vision of a bird at `p` (its start: it has not moved yet), with the point to
    /// measure from (`p` less the range's periodic shift); `nearest` when the vision reaches half
    /// the square and every slot is measured to its nearest image from `p` instead.
    fn for_each_range(&self, p: Vec2, mut f: impl FnMut(std::ops::Range<usize>, Vec2, bool)) {
        // A neighbour moved at most `speed` since the grid was built: ask that much further.
        let reach = self.config.vision + self.rules.speed;
        if !self.grid.for_each_slot_range_periodic(p, reach, |range, shift| f(range, p - shift, false)) {
            f(0..self.slots.x.len(), p, true);
        }
    }

    /// The sums of a bird at `p` in slot `me`, eight slots at a time in SIMD lanes.
    fn sums_in_lanes(&self, p: Vec2, me: usize) -> Sums {
        use wide::{CmpLe, CmpLt};
        let c = &self.slots;
        let (v2, s2) = (self.config.vision * self.config.vision, self.rules.separation * self.rules.separation);
        let (vision2, sep2) = (f32x8::splat(v2), f32x8::splat(s2));
        let side = self.config.side;
        let z = f32x8::ZERO;
        let (mut cx, mut cy, mut sx, mut sy, mut ax, mut ay, mut count) = (z, z, z, z, z, z, 0);
        let lanes_of = |col: &[f32], k: usize, end: usize| -> f32x8 {
            match col.get(k..k + LANES) {
                Some(chunk) => f32x8::from(<[f32; LANES]>::try_from(chunk).unwrap_or([0.0; LANES])),
                None => f32x8::from(std::array::from_fn::<f32, LANES, _>(|l| col[(k + l).min(end - 1)])),
            }
        };
        self.for_each_range(p, |range, origin, nearest| {
            let mut k = range.start;
            while k < range.end {
                let (x, y) = (lanes_of(&c.x, k, range.end), lanes_of(&c.y, k, range.end));
                let (mut dx, mut dy) = (x - f32x8::splat(origin.x), y - f32x8::splat(origin.y));
                if nearest {
                    dx = f32x8::from(dx.to_array().map(|d| nearest_image(d, side)));
                    dy = f32x8::from(dy.to_array().map(|d| nearest_image(d, side)));
                }
                let d2 = dx * dx + dy * dy;
                // The lanes past the range's end and the bird's own are not neighbours.
                let (n, own) = ((range.end - k).min(LANES), me.wrapping_sub(k));
                let valid = if n == LANES && own >= LANES {
                    f32x8::from(ALL_BITS)
                } else {
                    let mut bits = ALL_BITS;
                    bits[n..].fill(0.0);
                    if own < LANES {
                        bits[own] = 0.0;
                    }
                    f32x8::from(bits)
                };
                let within = d2.cmp_le(vision2) & valid;
                let bits = within.move_mask() as u32;
                if bits != 0 {
                    let close = d2.cmp_lt(sep2) & within;
                    let (vx, vy) = (lanes_of(&c.vx, k, range.end), lanes_of(&c.vy, k, range.end));
                    count += bits.count_ones();
                    cx += dx & within;
                    cy += dy & within;
                    sx += dx & close;
                    sy += dy & close;
                    ax += vx & within;
                    ay += vy & within;
                }
                k += LANES;
            }
        });
        let sum = |v: f32x8| lane_sum(v.to_array());
        Sums {
            cohere: Vec2::new(sum(cx), sum(cy)),
            close: Vec2::new(sum(sx), sum(sy)),
            align: Vec2::new(sum(ax), sum(ay)),
            count,
        }
    }

    /// The same sums one slot at a time, each added in its lane (`offset mod 8` in its range):
    /// the lanes' reference.
    fn sums_by_lane(&self, p: Vec2, me: usize) -> Sums {
        let c = &self.slots;
        let (v2, s2) = (self.config.vision * self.config.vision, self.rules.separation * self.rules.separation);
        let side = self.config.side;
        let mut acc = [[0.0f32; LANES]; 6];
        let mut count = 0;
        self.for_each_range(p, |range, origin, nearest| {
            for k in range.clone() {
                let (mut dx, mut dy) = (c.x[k] - origin.x, c.y[k] - origin.y);
                if nearest {
                    (dx, dy) = (nearest_image(dx, side), nearest_image(dy, side));
                }
                let d2 = dx * dx + dy * dy;
                if d2 <= v2 && k != me {
                    let l = (k - range.start) % LANES;
                    count += 1;
                    let close = d2 < s2;
                    let terms = [dx, dy, if close { dx } else { 0.0 }, if close { dy } else { 0.0 }, c.vx[k], c.vy[k]];
                    for (a, t) in acc.iter_mut().zip(terms) {
                        a[l] += t;
                    }
                }
            }
        });
        let [cx, cy, sx, sy, ax, ay] = acc.map(lane_sum);
        Sums { cohere: Vec2::new(cx, cy), close: Vec2::new(sx, sy), align: Vec2::new(ax, ay), count }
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

/// Every bit set, in each lane (a float mask for `&`).
const ALL_BITS: [f32; LANES] = [f32::from_bits(u32::MAX); LANES];

/// Fisher–Yates.
fn shuffle(v: &mut [u32], rng: &mut Pcg32) {
    for i in (1..v.len()).rev() {
        let j = rng.random_range(0..=i);
        v.swap(i, j);
    }
}
