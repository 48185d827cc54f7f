//! The paper's step against the ORCA step (not in the paper), per robot-step: `extractor-large` at
//! 1,000 and 10,000 robots, serial, step 21 of a warmed-up run (as `benches/step.rs`), the paper's
//! robots (every mechanism on) and pure ORCA robots (`altruist_orca::Orca`, the goal as preferred
//! velocity) on the same placements and seeds.
//!
//! `cargo bench -p altruist-orca --bench orca`; `ALTRUIST_BENCH_ROBOTS=10000` measures only that count. Instruction
//! counts: `crates/orca/examples/orca_steps.rs` under callgrind (docs/REPRODUCTION.md, "Against ORCA").

use std::hint::black_box;
use std::time::Duration;

use altruist_orca::Orca;
use altruist_sim::model::Features;
use altruist_sim::{Scenario, Simulation};
use criterion::{BatchSize, BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};

fn counts() -> Vec<u32> {
    match std::env::var("ALTRUIST_BENCH_ROBOTS") {
        Ok(list) => list.split(',').filter_map(|n| n.trim().replace('_', "").parse().ok()).collect(),
        Err(_) => vec![1_000, 10_000],
    }
}

fn scenario(n: u32) -> Scenario {
    let mut s = Scenario::builtin("extractor-large").expect("built-in scenario");
    s.set_robot_count(n);
    s
}

fn paper_vs_orca(c: &mut Criterion) {
    for n in counts() {
        let mut group = c.benchmark_group("orca");
        group.throughput(Throughput::Elements(n as u64));
        group.sample_size(20);
        group.warm_up_time(Duration::from_secs(1));
        group.measurement_time(Duration::from_secs(4));
        let s = scenario(n);
        let mut paper = Simulation::new(&s).expect("extractor-large builds");
        paper.set_parallel(false);
        paper.run(20, &mut ());
        let mut pure = s.clone();
        pure.features = Features { sliding: false, signals: false, altruism_goal: false, repulsion: false };
        let mut orca = Orca::simulation(&pure).expect("extractor-large builds with ORCA robots");
        orca.set_parallel(false);
        orca.run(20, &mut ());
        group.bench_with_input(BenchmarkId::new("paper", n), &n, |b, _| {
            b.iter_batched(
                || paper.clone(),
                |mut run| {
                    run.step(&mut ());
                    black_box(run.metrics().delivered);
                    run
                },
                BatchSize::LargeInput,
            )
        });
        group.bench_with_input(BenchmarkId::new("orca", n), &n, |b, _| {
            b.iter_batched(
                || orca.clone(),
                |mut run| {
                    run.step(&mut ());
                    black_box(run.metrics().delivered);
                    run
                },
                BatchSize::LargeInput,
            )
        });
        group.finish();
    }
}

criterion_group!(benches, paper_vs_orca);
criterion_main!(benches);
