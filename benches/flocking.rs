//! The cross-framework "Flocking" workload (see `examples/flocking.rs`, whose model this bench
//! runs): ABMFrameworksComparison's `small` (200 birds, 100×100, vision 5) and `large` (400 birds,
//! 150×150, vision 15), 100 steps each, and krABMaga's flockers sizes (0.1 birds per unit², vision
//! 10, 200 steps) at 1,000, 10,000 and 100,000 birds, with the Agents.jl rules (`krabmaga/N`)
//! and with krABMaga's own flockers rules (`krabmaga-rules/N`, `Flock::krabmaga`). One thread, on
//! the fastest scan path the CPU has (AVX-512F, AVX2 or the baseline; printed first); each
//! iteration is one whole seeded run, the flock built outside the clock. Throughput is in
//! bird-steps.
//!
//! `cargo bench --bench flocking`.

use std::time::Duration;

use criterion::{BatchSize, BenchmarkId, Criterion, SamplingMode, Throughput, criterion_group, criterion_main};

#[path = "../examples/flocking.rs"]
#[allow(dead_code)]
mod flocking;

use flocking::{Config, Flock, Path, Rules};

fn bench(c: &mut Criterion) {
    println!("flocking: scan path {:?}", Path::fastest());
    let mut group = c.benchmark_group("flocking");
    group.sampling_mode(SamplingMode::Flat);
    group.warm_up_time(Duration::from_secs(1));
    let mut cases = vec![("small", Config::SMALL, false), ("large", Config::LARGE, false)];
    for krabmaga_rules in [false, true] {
        let name = if krabmaga_rules { "krabmaga-rules" } else { "krabmaga" };
        cases.extend([1_000, 10_000, 100_000].map(|n| (name, Config::krabmaga(n), krabmaga_rules)));
    }
    for (name, config, krabmaga_rules) in cases {
        group.sample_size(if config.birds >= 10_000 { 10 } else { 20 });
        group.measurement_time(Duration::from_secs(4));
        group.throughput(Throughput::Elements(config.bird_steps()));
        let mut seed = 0u64;
        group.bench_with_input(BenchmarkId::new(name, config.birds), &config, |b, &config| {
            b.iter_batched(
                || {
                    seed += 1;
                    if krabmaga_rules {
                        Flock::krabmaga(config, seed)
                    } else {
                        Flock::new(config, Rules::default(), seed)
                    }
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
