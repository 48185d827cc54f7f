//! The cross-framework "Flocking" workload (see `examples/flocking.rs`, whose model this bench
//! runs): ABMFrameworksComparison's `small` (200 birds, 100×100, vision 5) and `large` (400 birds,
//! 150×150, vision 15), 100 steps each, and krABMaga's flockers sizes (0.1 birds per unit², vision
//! 10, 200 steps) at 1,000, 10,000 and 100,000 birds. One thread; each iteration is one whole
//! seeded run, the flock built outside the clock. Throughput is in bird-steps.
//!
//! `cargo bench --bench flocking`.

use std::time::Duration;

use criterion::{BatchSize, BenchmarkId, Criterion, SamplingMode, Throughput, criterion_group, criterion_main};

#[path = "../examples/flocking.rs"]
#[allow(dead_code)]
mod flocking;

use flocking::{Config, Flock, Rules};

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("flocking");
    group.sampling_mode(SamplingMode::Flat);
    group.warm_up_time(Duration::from_secs(1));
    let cases = [
        ("small".to_string(), Config::SMALL),
        ("large".to_string(), Config::LARGE),
        ("krabmaga".to_string(), Config::krabmaga(1_000)),
        ("krabmaga".to_string(), Config::krabmaga(10_000)),
        ("krabmaga".to_string(), Config::krabmaga(100_000)),
    ];
    for (name, config) in cases {
        group.sample_size(if config.birds >= 10_000 { 10 } else { 20 });
        group.measurement_time(Duration::from_secs(if config.birds >= 100_000 { 20 } else { 4 }));
        group.throughput(Throughput::Elements(config.bird_steps()));
        let mut seed = 0u64;
        group.bench_with_input(BenchmarkId::new(name, config.birds), &config, |b, &config| {
            b.iter_batched(
                || {
                    seed += 1;
                    Flock::new(config, Rules::default(), seed)
                },
                |mut flock| {
                    flock.run();
                    flock
                },
                BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
