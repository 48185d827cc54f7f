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
use glam::Vec2;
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

/// Per-bird data read when the bird is someone's neighbour, kept together in memory.
#[derive(Clone, Copy, Debug, Default)]
struct Seen {
    /// Unit heading.
    vel: Vec2,
    /// Displacement since the grid was built (zero until the bird moves in this step).
    moved: Vec2,
}

/// A flock in a periodic square.
#[derive(Clone, Debug)]
pub struct Flock {
    config: Config,
    rules: Rules,
    /// The three factors as the gains of line 9: `γ1` cohesion, `γ2` separation, `γ3` alignment.
    gains: ModelParams,
    /// Positions in `[0, side)²` at the start of a step (unwrapped during it).
    pos: Vec<Vec2>,
    seen: Vec<Seen>,
    /// Activation order.
    order: Vec<u32>,
    grid: NeighbourGrid,
    rng: Pcg32,
    scratch_pos: Vec<Vec2>,
    scratch_seen: Vec<Seen>,
}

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
        let seen: Vec<Seen> = (0..n)
            .map(|_| Seen {
                vel: Vec2::new(rng.random::<f32>() * 2.0 - 1.0, rng.random::<f32>() * 2.0 - 1.0),
                moved: Vec2::ZERO,
            })
            .collect();
        let gains = ModelParams {
            gamma_goal: rules.cohere_factor,
            gamma_obstacle: rules.separate_factor,
            gamma_altruism: rules.match_factor,
            ..ModelParams::default()
        };
        Flock {
            config,
            rules,
            gains,
            pos,
            seen,
            order: (0..n as u32).collect(),
            grid,
            rng,
            scratch_pos: Vec::with_capacity(n),
            scratch_seen: Vec::with_capacity(n),
        }
    }

    /// The workload.
    pub fn config(&self) -> Config {
        self.config
    }

    /// Positions, in `[0, side)²`.
    pub fn positions(&self) -> &[Vec2] {
        &self.pos
    }

    /// Velocities (unit after the first step).
    pub fn velocities(&self) -> impl Iterator<Item = Vec2> + '_ {
        self.seen.iter().map(|s| s.vel)
    }

    /// One step: every bird, in a new random order, steers and moves.
    pub fn step(&mut self) {
        self.sort_by_cell();
        self.grid.rebuild(&self.pos);
        shuffle(&mut self.order, &mut self.rng);
        let (vision2, sep2) = (self.config.vision * self.config.vision, self.rules.separation * self.rules.separation);
        let reach = self.config.vision + self.rules.speed;
        for &i in &self.order {
            let i = i as usize;
            let p = self.pos[i];
            let (mut cohere, mut separate, mut align, mut count) = (Vec2::ZERO, Vec2::ZERO, Vec2::ZERO, 0u32);
            let seen = &self.seen;
            self.grid.for_each_within_periodic(p, reach, |j, offset, _| {
                let s = seen[j as usize];
                // Where j is now: its position when the grid was built, plus what it moved since.
                let d = offset + s.moved;
                let d2 = d.length_squared();
                if d2 <= vision2 && j as usize != i {
                    count += 1;
                    cohere += d;
                    align += s.vel;
                    if d2 < sep2 {
                        separate -= d;
                    }
                }
            });
            let s = &mut self.seen[i];
            let steer = combine(&self.gains, cohere, separate, align) / count.max(1) as f32;
            s.vel = (s.vel + steer).normalize_or(s.vel);
            s.moved = s.vel * self.rules.speed;
            self.pos[i] = p + s.moved;
        }
        for (p, s) in self.pos.iter_mut().zip(self.seen.iter_mut()) {
            *p = self.grid.wrap(*p);
            s.moved = Vec2::ZERO;
        }
    }

    /// Stores the birds in the grid's cell order (by the last build), so that the neighbours of
    /// a bird lie together in memory. Birds carry no identity in this model: only the seeded
    /// sequence of activation orders changes.
    fn sort_by_cell(&mut self) {
        if self.grid.cell_order().len() != self.pos.len() {
            return;
        }
        self.scratch_pos.clear();
        self.scratch_seen.clear();
        for &k in self.grid.cell_order() {
            self.scratch_pos.push(self.pos[k as usize]);
            self.scratch_seen.push(self.seen[k as usize]);
        }
        std::mem::swap(&mut self.pos, &mut self.scratch_pos);
        std::mem::swap(&mut self.seen, &mut self.scratch_seen);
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
        let sum: Vec2 = self.seen.iter().map(|s| s.vel.normalize_or_zero()).sum();
        sum.length() / self.seen.len().max(1) as f32
    }

    /// Measures of the flock's shape now (on a grid of its own, so that measuring changes nothing).
    pub fn shape(&self) -> Shape {
        let mut grid = NeighbourGrid::new(Vec2::splat(self.config.side), self.config.vision);
        grid.rebuild(&self.pos);
        let (v2, s2) = (self.config.vision * self.config.vision, self.rules.separation * self.rules.separation);
        let (mut neighbours, mut close_pairs, mut order) = (0u64, 0u64, 0.0f64);
        for (i, &p) in self.pos.iter().enumerate() {
            let mut heading = Vec2::ZERO;
            let mut count = 0u32;
            grid.for_each_within_periodic(p, self.config.vision, |j, _, d2| {
                if d2 <= v2 {
                    heading += self.seen[j as usize].vel.normalize_or_zero();
                    count += 1;
                    if j as usize != i {
                        neighbours += 1;
                        close_pairs += (d2 < s2) as u64;
                    }
                }
            });
            order += (heading.length() / count.max(1) as f32) as f64;
        }
        let n = self.pos.len().max(1) as f64;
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

/// Grid cells across the query reach (`vision + speed`): 2 scans about 1.6× the disc's area in
/// rows of contiguous cells.
const CELLS_PER_REACH: f32 = 2.0;

/// Fisher–Yates.
fn shuffle(v: &mut [u32], rng: &mut Pcg32) {
    for i in (1..v.len()).rev() {
        let j = rng.random_range(0..=i);
        v.swap(i, j);
    }
}

/// Median wall time of the steps of `runs` seeded runs (the model built outside the clock).
pub fn time_runs(config: Config, runs: u32, seed: u64) -> Vec<Duration> {
    let mut times: Vec<Duration> = (0..runs as u64)
        .map(|r| {
            let mut flock = Flock::new(config, Rules::default(), seed.wrapping_add(r));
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

fn report(label: &str, config: Config, runs: u32, seed: u64, reference: Option<Reference>) {
    let times = time_runs(config, runs, seed);
    let median = times[times.len() / 2];
    let rate = config.bird_steps() as f64 / median.as_secs_f64();
    let ms = median.as_secs_f64() * 1e3;
    print!(
        "{label:>9}: {} birds, side {}, vision {}, {} steps: median {ms:.3} ms over {runs} runs (min {:.3}, max {:.3}), \
         {:.2} M bird-steps/s",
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
        expect(
            &format!(
                "{name}: {:.3} birds closer than the separation per bird ({:.3} at the start), {:.3} without the \
                 separation rule",
                s1.too_close, s0.too_close, apart.too_close
            ),
            s1.too_close < apart.too_close,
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
    pair.pos = vec![Vec2::new(0.2, 5.0), Vec2::new(9.5, 5.0)];
    pair.seen[0].vel = Vec2::Y;
    pair.seen[1].vel = Vec2::X;
    pair.step();
    let turned = pair.velocities().all(|v| v.x > 0.0 && v.y > 0.0);
    expect("two birds across the wrap align with each other", turned);
    ok
}

fn usage() -> ExitCode {
    eprintln!(
        "usage: flocking small | large | krabmaga | --check\n       flocking --birds N --side L --vision V --steps S \
         [--runs 20] [--seed S]"
    );
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut runs = 20u32;
    let mut seed = 42u64;
    let mut custom = Config { birds: 0, side: 0.0, vision: 0.0, steps: 0 };
    let mut presets: Vec<&str> = Vec::new();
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
        report("custom", custom, runs, seed, None);
    }
    if presets.is_empty() && !custom_given {
        presets.push("all");
    }
    println!("one thread; wall time of the steps, model built outside the clock");
    for preset in presets {
        if matches!(preset, "small" | "all") {
            report("small", Config::SMALL, runs, seed, Some(Reference::Millis("Mesa 3.3", 774.0)));
        }
        if matches!(preset, "large" | "all") {
            report("large", Config::LARGE, runs, seed, Some(Reference::Millis("Mesa 3.3", 2334.0)));
        }
        if matches!(preset, "krabmaga" | "all") {
            for (n, theirs) in [(1_000, 2.3e6), (10_000, 2.3e6), (100_000, 1.2e6)] {
                report(
                    &format!("krab-{}k", n / 1000),
                    Config::krabmaga(n),
                    runs,
                    seed,
                    Some(Reference::BirdStepsPerSec("krABMaga", theirs)),
                );
            }
        }
    }
    ExitCode::SUCCESS
}
