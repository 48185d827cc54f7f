//! The cross-framework "Flocking" workload (see `examples/flocking/`, whose models this bench
//! runs): ABMFrameworksComparison's `small` (200 birds, 100×100, vision 5) and `large` (400 birds,
//! 150×150, vision 15), 100 steps each, with the Agents.jl rules on the sequential reference loop
//! (`small`, `large`, `krabmaga/N`), and krABMaga's flockers sizes (0.1 birds per unit², vision
//! 10, 200 steps) at 1,000, 10,000 and 100,000 birds with krABMaga's own rules on `Simulation`
//! (`krabmaga-rules/N`). One thread; each iteration is one whole seeded run, the flock built
//! outside the clock. Throughput is in bird-steps.
//!
//! `cargo bench --bench flocking`.

use std::time::Duration;

use criterion::{BatchSize, BenchmarkId, Criterion, SamplingMode, Throughput, criterion_group, criterion_main};

#[path = "../examples/flocking/flock.rs"]
#[allow(dead_code)]
mod flock;
#[path = "../examples/flocking/sequential.rs"]
#[allow(dead_code)]
mod sequential;

use flock::{Config, FlockRules};
use sequential::{Rules, SequentialFlock};

fn bench(c: &mut Criterion) {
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
            if krabmaga_rules {
                b.iter_batched(
                    || {
                        seed += 1;
                        let mut sim = flock::simulation(&config, FlockRules::default(), seed)
                            .expect("the flock's scenario is valid");
                        sim.set_parallel(false);
                        sim
                    },
                    |mut sim| {
                        sim.run(config.steps as u64, &mut ());
                        sim
                    },
                    BatchSize::LargeInput,
                )
            } else {
                b.iter_batched(
                    || {
                        seed += 1;
                        SequentialFlock::new(config, Rules::default(), seed)
                    },
                    |mut flock| {
                        flock.run();
                        flock
                    },
                    BatchSize::LargeInput,
                )
            }
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
