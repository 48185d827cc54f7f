//! The full corridor study of the paper (§4.2, Fig. 6) end to end: 4 robot types × 500 runs, each
//! run until a robot reaches the mine (or the horizon), the runs in parallel on rayon's pool.
//!
//! The study is written here with the simulator's API, the way `altruist experiment corridor`
//! runs it, with the experiment's robot types and seeding rule: the built-in
//! `corridor` scenario, which is the calibrated corridor of the study (31×3 free cells, the start
//! disc over the first 16 cells, the mine at the right end), the four types switching the features
//! on cumulatively, run `i` of every type seeded `altruist_experiments::run_seed(1, i)`.
//!
//! The same study on the pixel world (`world.physics = "pixel"`, the same corridor) is measured
//! beside it as `corridor-pixel`.
//!
//! `cargo bench --bench corridor_study`. Each iteration is one whole study (2,000 runs): building
//! every simulation, placing its robots and running it are all inside the clock.
//! `ALTRUIST_BENCH_RUNS=N` runs N per type instead of 500 (for a profile under callgrind, say), and
//! `ALTRUIST_BENCH_STUDY=corridor-pixel` (or `corridor`) runs only that study.

use std::hint::black_box;
use std::time::Duration;

use altruist_experiments::corridor::ROBOT_TYPES as TYPES;
use altruist_experiments::run_seed;
use altruist_sim::model::Features;
use altruist_sim::{PhysicsKind, Scenario, Simulation};
use criterion::{BenchmarkId, Criterion, SamplingMode, Throughput, criterion_group, criterion_main};
use rayon::prelude::*;

/// Runs per robot type, as in the paper (`ALTRUIST_BENCH_RUNS` overrides it).
fn runs() -> u64 {
    std::env::var("ALTRUIST_BENCH_RUNS").ok().and_then(|v| v.parse().ok()).unwrap_or(500)
}

/// One run: steps until the first arrival at the mine, or the horizon.
fn run(base: &Scenario, features: Features, seed: u64) -> (u64, u64) {
    let mut s = base.clone();
    s.seed = seed;
    s.features = features;
    let mut sim = Simulation::new(&s).expect("corridor builds");
    while sim.step_count() < s.steps && sim.metrics().first_arrival.is_none() {
        sim.step(&mut ());
    }
    let robot_steps = sim.step_count() * s.robots.count as u64;
    (sim.metrics().first_arrival.unwrap_or(s.steps), robot_steps)
}

/// The whole study: the mean time per type and the robot-steps simulated.
fn study(base: &Scenario, runs: u64) -> ([f64; 4], u64) {
    let mut means = [0.0; 4];
    let mut robot_steps = 0;
    for (k, (_, features)) in TYPES.iter().enumerate() {
        let (sum, rs) = (0..runs)
            .into_par_iter()
            .map(|i| run(base, *features, run_seed(1, i)))
            .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
        means[k] = sum as f64 / runs as f64;
        robot_steps += rs;
    }
    (means, robot_steps)
}

fn corridor_study(c: &mut Criterion) {
    let mut group = c.benchmark_group("corridor_study");
    group.sampling_mode(SamplingMode::Flat);
    group.sample_size(10);
    group.warm_up_time(Duration::from_secs(1));
    group.measurement_time(Duration::from_secs(8));
    let runs = runs();
    let corridor = Scenario::builtin("corridor").expect("built-in scenario");
    let mut pixel = corridor.clone();
    pixel.world.physics = PhysicsKind::Pixel;
    let only = std::env::var("ALTRUIST_BENCH_STUDY").ok();
    for (name, scenario) in [("corridor", corridor), ("corridor-pixel", pixel)] {
        if only.as_deref().is_some_and(|study| study != name) {
            continue;
        }
        let (means, robot_steps) = study(&scenario, runs);
        eprintln!(
            "{name} study, {runs} runs per type: mean first arrival random {:.1}, sliding {:.1}, altruism-goal \
             {:.1}, repulsion {:.1} steps; {robot_steps} robot-steps per study",
            means[0], means[1], means[2], means[3]
        );
        group.throughput(Throughput::Elements(4 * runs));
        group.bench_with_input(BenchmarkId::new(format!("4x{runs}"), name), &scenario, |b, s| {
            b.iter(|| black_box(study(s, runs)))
        });
    }
    group.finish();
}

criterion_group!(benches, corridor_study);
criterion_main!(benches);
