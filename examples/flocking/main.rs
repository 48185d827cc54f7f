//! "Flocking", the cross-framework agent-based-modelling workload (JuliaDynamics'
//! ABMFrameworksComparison and krABMaga's flockers), on the library's public API alone.
//!
//! krABMaga's rules run on `altruist_sim::Simulation` with flocking as a `Behaviour`
//! ([`flock::Flocking`], its one task's goal vector through Algorithm 1); the Agents.jl / Mesa
//! rules, whose birds move one by one within a step, run on a sequential reference loop outside
//! `Simulation` ([`sequential::SequentialFlock`]). Their behaviour is checked by
//! `cargo test --test flocking`.
//!
//! ```text
//! cargo run --release --example flocking -- small          # 200 birds, 100×100, vision 5, 100 steps (Agents.jl rules)
//! cargo run --release --example flocking -- large          # 400 birds, 150×150, vision 15, 100 steps (Agents.jl rules)
//! cargo run --release --example flocking -- krabmaga       # 1k/10k/100k birds, 0.1 per unit², vision 10, 200 steps
//! cargo run --release --example flocking -- --birds N --side L --vision V --steps S [--runs 20] [--seed S]
//!     [--rules agents|krabmaga] [--peers FILE] [--simd off|sse2|avx2]
//! ```
//!
//! `--simd` forces the instruction set of `Simulation`'s batch scan (krABMaga's rules; default:
//! the widest the CPU has); every path gives the same flock to the bit.
//!
//! Ratios against peers: with `--peers FILE` (written by `scripts/flocking-peers.sh`, which runs
//! krABMaga 0.6's flockers and Mesa 3.3 just before), against the figures measured in that run;
//! without it, against fixed figures, each printed as "published figure, issue 13 … not measured
//! in this run".
//!
//! Timing is the one of the comparison's Mesa script: the model is built outside the clock, the
//! clock runs over the steps, and the median over the seeded runs is reported; one thread.

// Shared with `tests/flocking.rs` and `benches/flocking.rs`, which use parts this binary does not.
#[allow(dead_code)]
mod flock;
#[allow(dead_code)]
mod sequential;

use std::process::ExitCode;
use std::time::{Duration, Instant};

use altruist_sim::SimdPath;
use flock::{Config, FlockRules, Shape};
use sequential::{Rules, SequentialFlock};

/// Which rules a run follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum RuleSet {
    /// Agents.jl / Mesa, sequential ([`SequentialFlock`]).
    Agents,
    /// krABMaga's flockers on `Simulation` ([`flock::Flocking`]).
    Krabmaga,
}

impl RuleSet {
    fn label(self) -> &'static str {
        match self {
            RuleSet::Agents => "Agents.jl rules, sequential",
            RuleSet::Krabmaga => "krABMaga rules, Simulation",
        }
    }
}

/// Runs one seeded flock for `config.steps` steps; returns the wall time of the steps and the
/// mean neighbours per bird at the start and the end (untimed).
fn run_once(
    config: Config,
    rules: RuleSet,
    seed: u64,
    simd: SimdPath,
    measure: bool,
) -> Result<(Duration, f32, f32), String> {
    match rules {
        RuleSet::Agents => {
            let mut flock = SequentialFlock::new(config, Rules::default(), seed);
            let start = if measure { flock.shape().neighbours } else { 0.0 };
            let t = Instant::now();
            flock.run();
            let elapsed = t.elapsed();
            std::hint::black_box(flock.positions());
            Ok((elapsed, start, if measure { flock.shape().neighbours } else { 0.0 }))
        }
        RuleSet::Krabmaga => {
            let rules = FlockRules::default();
            let mut sim = flock::simulation(&config, rules, seed).map_err(|e| e.to_string())?;
            sim.set_parallel(false);
            sim.set_simd_path(simd).map_err(|e| e.to_string())?;
            let shape = |sim: &altruist_sim::Simulation<flock::Flocking>| {
                let (p, v) = flock::birds(sim);
                Shape::of(config.side, config.vision, 1.0, &p, &v).neighbours
            };
            let start = if measure { shape(&sim) } else { 0.0 };
            let t = Instant::now();
            sim.run(config.steps as u64, &mut ());
            let elapsed = t.elapsed();
            std::hint::black_box(sim.metrics());
            Ok((elapsed, start, if measure { shape(&sim) } else { 0.0 }))
        }
    }
}

/// A peer's figure: a framework's wall time for one run or its throughput, and where it comes from.
#[derive(Clone)]
enum Reference {
    /// `(framework, ms, provenance)`.
    Millis(&'static str, f64, String),
    /// `(framework, bird-steps per second, provenance)`.
    BirdStepsPerSec(&'static str, f64, String),
}

/// Where the fixed figures come from: printed with each of them, since they are not measurements of
/// this run.
const PUBLISHED: &str = "published figure, issue 13 (measured earlier on this machine kind), not measured in this run";

/// The fixed peer figures (issue 13): krABMaga 0.6's flockers at 1,000 / 10,000 / 100,000 birds, and
/// Mesa 3.3 on ABMFrameworksComparison's Flocking small / large.
const KRABMAGA_PUBLISHED: [(u32, f64); 3] = [(1_000, 2.5e6), (10_000, 2.1e6), (100_000, 1.2e6)];
const MESA_PUBLISHED: [(&str, f64); 2] = [("small", 1084.0), ("large", 2733.0)];

/// Peer figures measured in the same run (`scripts/flocking-peers.sh`), read from `--peers FILE`:
/// lines `krabmaga BIRDS SECONDS BIRD_STEPS_PER_SECOND` and `mesa small|large MILLISECONDS`.
#[derive(Clone, Debug, Default)]
struct Peers {
    source: String,
    krabmaga: Vec<(u32, f64)>,
    mesa: Vec<(String, f64)>,
}

impl Peers {
    fn read(path: &str) -> Result<Peers, String> {
        let text = std::fs::read_to_string(path).map_err(|e| format!("--peers {path}: {e}"))?;
        let mut peers = Peers { source: format!("measured in this run, {path}"), ..Peers::default() };
        for (n, line) in text.lines().enumerate() {
            let words: Vec<&str> = line.split_whitespace().collect();
            let bad = || {
                format!(
                    "--peers {path}, line {}: expected `krabmaga BIRDS SECONDS RATE` or `mesa small|large MS`",
                    n + 1
                )
            };
            let number = |w: Option<&&str>| w.and_then(|w| w.parse::<f64>().ok()).filter(|v| v.is_finite() && *v > 0.0);
            match words.first() {
                None => {}
                Some(&"krabmaga") => {
                    let birds = words.get(1).and_then(|w| w.parse::<u32>().ok()).ok_or_else(bad)?;
                    peers.krabmaga.push((birds, number(words.get(3)).ok_or_else(bad)?));
                }
                Some(&"mesa") if matches!(words.get(1), Some(&"small" | &"large")) => {
                    peers.mesa.push((words[1].to_string(), number(words.get(2)).ok_or_else(bad)?));
                }
                Some(_) => return Err(bad()),
            }
        }
        Ok(peers)
    }

    /// krABMaga's throughput at `birds`: measured if the file has it, else the published figure.
    fn krabmaga(peers: Option<&Peers>, birds: u32) -> Option<Reference> {
        if let Some(p) = peers
            && let Some(&(_, rate)) = p.krabmaga.iter().find(|k| k.0 == birds)
        {
            return Some(Reference::BirdStepsPerSec("krABMaga 0.6", rate, p.source.clone()));
        }
        let &(_, rate) = KRABMAGA_PUBLISHED.iter().find(|k| k.0 == birds)?;
        Some(Reference::BirdStepsPerSec("krABMaga 0.6", rate, PUBLISHED.into()))
    }

    /// Mesa's wall time on `workload`: measured if the file has it, else the published figure.
    fn mesa(peers: Option<&Peers>, workload: &str) -> Option<Reference> {
        if let Some(p) = peers
            && let Some((_, ms)) = p.mesa.iter().find(|m| m.0 == workload)
        {
            return Some(Reference::Millis("Mesa 3.3", *ms, p.source.clone()));
        }
        let &(_, ms) = MESA_PUBLISHED.iter().find(|m| m.0 == workload)?;
        Some(Reference::Millis("Mesa 3.3", ms, PUBLISHED.into()))
    }
}

fn report(
    label: &str,
    config: Config,
    rules: RuleSet,
    runs: u32,
    seed: u64,
    simd: SimdPath,
    reference: Option<Reference>,
) -> Result<(), String> {
    let mut times = Vec::with_capacity(runs as usize);
    for r in 0..runs as u64 {
        times.push(run_once(config, rules, seed.wrapping_add(r), simd, false)?.0);
    }
    times.sort();
    let median = times[times.len() / 2];
    let rate = config.bird_steps() as f64 / median.as_secs_f64();
    let ms = median.as_secs_f64() * 1e3;
    // The flock's crowding at the start and the end of a run (untimed): the work per bird-step.
    let (_, start, end) = run_once(config, rules, seed, simd, true)?;
    // The batch scan's instruction set, for the rules that run on `Simulation`.
    let on = match rules {
        RuleSet::Krabmaga => format!(", {simd}"),
        RuleSet::Agents => String::new(),
    };
    print!(
        "{label:>9} ({}{on}): {} birds, side {}, vision {}, {} steps: median {ms:.3} ms over {runs} runs (min {:.3}, \
         max {:.3}), {:.2} M bird-steps/s, neighbours per bird {start:.1} → {end:.1}",
        rules.label(),
        config.birds,
        config.side,
        config.vision,
        config.steps,
        times[0].as_secs_f64() * 1e3,
        times[times.len() - 1].as_secs_f64() * 1e3,
        rate / 1e6,
    );
    match reference {
        Some(Reference::Millis(who, theirs, from)) => {
            println!("; {who} {theirs:.1} ms ({from}): {:.0}× faster", theirs / ms)
        }
        Some(Reference::BirdStepsPerSec(who, theirs, from)) => {
            println!("; {who} {:.2} M/s ({from}): {:.2}× its speed", theirs / 1e6, rate / theirs)
        }
        None => println!(),
    }
    Ok(())
}

fn usage(why: &str) -> ExitCode {
    eprintln!(
        "flocking: {why}\nusage: flocking small | large | krabmaga\n       flocking --birds N --side L --vision V \
         --steps S [--runs 20] [--seed S] [--rules agents|krabmaga] [--peers FILE] [--simd off|sse2|avx2]"
    );
    ExitCode::from(2)
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut runs = 20u32;
    let mut seed = 42u64;
    let mut custom = Config { birds: 0, side: 0.0, vision: 0.0, steps: 0 };
    let mut presets: Vec<&str> = Vec::new();
    let mut rules = RuleSet::Agents;
    let mut peers: Option<Peers> = None;
    let mut simd = SimdPath::detect();
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut value = || it.next().and_then(|v| v.parse::<f64>().ok()).filter(|v| v.is_finite() && *v >= 0.0);
        match a.as_str() {
            "small" | "large" | "krabmaga" | "all" => presets.push(a.as_str()),
            "--peers" => match it.next() {
                Some(path) => match Peers::read(path) {
                    Ok(p) => peers = Some(p),
                    Err(e) => return usage(&e),
                },
                None => return usage("--peers needs a file"),
            },
            "--simd" => match it.next().map(|v| v.parse::<SimdPath>().and_then(SimdPath::checked)) {
                Some(Ok(path)) => simd = path,
                Some(Err(e)) => return usage(&format!("--simd: {e}")),
                None => return usage("--simd needs off, sse2 or avx2"),
            },
            "--rules" => match it.next().map(String::as_str) {
                Some("agents") => rules = RuleSet::Agents,
                Some("krabmaga") => rules = RuleSet::Krabmaga,
                _ => return usage("--rules: agents or krabmaga"),
            },
            "--birds" | "--side" | "--vision" | "--steps" | "--runs" | "--seed" => {
                let Some(v) = value() else {
                    return usage(&format!("{a} needs a number ≥ 0"));
                };
                match a.as_str() {
                    "--birds" => custom.birds = v as u32,
                    "--side" => custom.side = v as f32,
                    "--vision" => custom.vision = v as f32,
                    "--steps" => custom.steps = v as u32,
                    "--runs" if v >= 1.0 => runs = v as u32,
                    "--runs" => return usage("--runs needs a number ≥ 1"),
                    _ => seed = v as u64,
                }
            }
            _ => return usage(&format!("unknown argument {a}")),
        }
    }
    let custom_given = custom.birds > 0 || custom.side > 0.0 || custom.vision > 0.0 || custom.steps > 0;
    if custom_given && !(custom.birds > 0 && custom.side > 0.0 && custom.vision > 0.0 && custom.steps > 0) {
        return usage("--birds, --side, --vision and --steps go together, each > 0");
    }
    if presets.is_empty() && !custom_given {
        presets.push("all");
    }
    println!("one thread; wall time of the steps, model built outside the clock");
    let mut jobs: Vec<(String, Config, RuleSet, Option<Reference>)> = Vec::new();
    let peers = peers.as_ref();
    if custom_given {
        // Against krABMaga only on its own workload (its birds, its density and vision, 200 steps).
        let k = Config::krabmaga(custom.birds);
        let theirs_workload =
            custom.vision == k.vision && custom.steps == k.steps && (custom.side - k.side).abs() < 1e-3;
        let theirs = if theirs_workload { Peers::krabmaga(peers, custom.birds) } else { None };
        jobs.push(("custom".into(), custom, rules, theirs));
    }
    for preset in presets {
        if matches!(preset, "small" | "all") {
            jobs.push(("small".into(), Config::SMALL, RuleSet::Agents, Peers::mesa(peers, "small")));
        }
        if matches!(preset, "large" | "all") {
            jobs.push(("large".into(), Config::LARGE, RuleSet::Agents, Peers::mesa(peers, "large")));
        }
        if matches!(preset, "krabmaga" | "all") {
            for rules in [RuleSet::Agents, RuleSet::Krabmaga] {
                for n in [1_000, 10_000, 100_000] {
                    jobs.push((format!("krab-{}k", n / 1000), Config::krabmaga(n), rules, Peers::krabmaga(peers, n)));
                }
            }
        }
    }
    for (label, config, rules, reference) in jobs {
        if let Err(e) = report(&label, config, rules, runs, seed, simd, reference) {
            eprintln!("flocking: {e}");
            return ExitCode::from(2);
        }
    }
    ExitCode::SUCCESS
}
