//! One step of the extractor scenario at scale (`extractor-large`): 1,000 to 1,000,000 robots at
//! one fixed density, on the parallel (rayon, default pool) and the serial step.
//!
//! Density: 200 robots per 160×100-cell extractor tile, i.e. one robot per 80 cells of the map
//! (`Scenario::set_robot_count` tiles the map to keep it; free cells are about 88 % of a tile, so
//! about one robot per 70 free cells). Throughput is in robot-steps (`Throughput::Elements(n)`).
//!
//! `cargo bench --bench step` (all), `cargo bench --bench step -- serial/10000` (one case);
//! `ALTRUIST_BENCH_ROBOTS=10000,100000` builds and measures only those counts.
//! The placement and 20 warm-up steps (`ALTRUIST_BENCH_WARMUP`) happen outside the timed loop;
//! every timed iteration is step 21 of a copy of that run (copied outside the clock), so every
//! count and mode times the same moment of a run. The steps are bit-identical in both modes.

use std::hint::black_box;
use std::time::Duration;

use altruist_sim::{Scenario, Simulation};
use criterion::{BatchSize, BenchmarkId, Criterion, SamplingMode, Throughput, criterion_group, criterion_main};

/// Robot counts measured (`ALTRUIST_BENCH_ROBOTS`, comma-separated, overrides them).
fn counts() -> Vec<u32> {
    match std::env::var("ALTRUIST_BENCH_ROBOTS") {
        Ok(list) => list.split(',').filter_map(|n| n.trim().replace('_', "").parse().ok()).collect(),
        Err(_) => vec![1_000, 10_000, 100_000, 1_000_000],
    }
}
/// Steps run before timing (`ALTRUIST_BENCH_WARMUP` overrides it: two instruction counts under
/// callgrind with `--bench nomatch` and different warm-ups give the instructions of a step).
fn warm_up_steps() -> u64 {
    std::env::var("ALTRUIST_BENCH_WARMUP").ok().and_then(|v| v.parse().ok()).unwrap_or(20)
}

/// The extractor-large scenario with `n` robots, placed and warmed up.
fn simulation(n: u32, parallel: bool) -> Simulation {
    let mut scenario = Scenario::builtin("extractor-large").expect("built-in scenario");
    scenario.set_robot_count(n);
    let mut sim = Simulation::new(&scenario).expect("extractor-large builds");
    sim.set_parallel(parallel);
    sim.run(warm_up_steps(), &mut ());
    sim
}

fn step(c: &mut Criterion) {
    for n in counts() {
        let mut group = c.benchmark_group("step");
        group.throughput(Throughput::Elements(n as u64));
        if n >= 100_000 {
            // About 10–500 ms a step: few samples, each of a fixed number of steps.
            group.sampling_mode(SamplingMode::Flat);
            group.sample_size(10);
            group.warm_up_time(Duration::from_secs(1));
            group.measurement_time(Duration::from_secs(if n >= 1_000_000 { 4 } else { 3 }));
        } else {
            group.sample_size(30);
            group.warm_up_time(Duration::from_secs(1));
            group.measurement_time(Duration::from_secs(3));
        }
        // One warmed-up run per count; every timed iteration is the same next step of a copy of it
        // (the copy is made outside the clock), so that every count and mode times the same
        // moment of its run: robots crowd mines and the base as a run goes on, and a step costs
        // more then.
        let mut sim = simulation(n, true);
        report_memory(&sim, n);
        for (mode, parallel) in [("parallel", true), ("serial", false)] {
            sim.set_parallel(parallel);
            group.bench_with_input(BenchmarkId::new(mode, n), &n, |b, _| {
                b.iter_batched(
                    || sim.clone(),
                    |mut run| {
                        run.step(&mut ());
                        black_box(run.metrics().delivered);
                        run
                    },
                    BatchSize::LargeInput,
                )
            });
        }
        group.finish();
    }
}

/// Prints the memory figures of issue 7 (robots' state, step scratch and grid per robot; the map
/// and the grid's cell table apart).
fn report_memory(sim: &Simulation, n: u32) {
    let world = sim.world();
    let m = sim.memory_per_robot();
    eprintln!(
        "memory at {n} robots: {} bytes/robot = state {} + step scratch {} + neighbour grid {}; grid cell table \
         {:.2} bytes/robot; map {} bytes ({} bytes raster, {:.2} bytes/robot); {} robot-steps so far",
        sim.bytes_per_robot(),
        m.state,
        m.scratch,
        m.grids,
        sim.grid_cell_table_bytes() as f64 / n as f64,
        world.map_bytes(),
        world.raster.memory_bytes(),
        world.map_bytes() as f64 / n as f64,
        sim.step_count() * n as u64,
    );
}

criterion_group!(benches, step);
criterion_main!(benches);
