//! The corridor's one calibration: the mean time of the `random` robot type (§4.2, type 1) on
//! corridors of several lengths, so that one can be picked where `random` takes about 226
//! iterations. Only `random` is looked at; the other types never enter the calibration.
//!
//! ```text
//! cargo run --release -p altruist-experiments --example calibrate_corridor -- \
//!     [--runs N] [--seed S] [--set KEY=VALUE]... LENGTH...
//! ```

use altruist_experiments::corridor::{Calibration, calibrate};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let (mut runs, mut seed, mut sets, mut lengths) = (500u64, 2000u64, Vec::new(), Vec::new());
    while let Some(a) = args.next() {
        match a.as_str() {
            "--runs" => runs = args.next().ok_or("--runs N")?.parse()?,
            "--seed" => seed = args.next().ok_or("--seed S")?.parse()?,
            "--set" => sets.push(args.next().ok_or("--set KEY=VALUE")?),
            l => lengths.push(l.parse::<u32>()?),
        }
    }
    if lengths.is_empty() {
        lengths = (26..=36).step_by(2).collect();
    }
    println!("random type, {runs} runs per length, seed {seed}, overrides {sets:?}");
    println!("length    mean  95% CI of mean     median  >300 share  timeouts");
    for Calibration { length, summary: s, timeouts, share_over_300 } in calibrate(&lengths, runs, seed, None, &sets)? {
        let ci = s.ci95.map_or(String::new(), |c| format!("[{:.1}, {:.1}]", c.low, c.high));
        let share = 100.0 * share_over_300;
        println!("{length:>6}  {:>6.1}  {ci:<16}  {:>6.1}  {share:>8.1} %  {timeouts:>8}", s.mean, s.median);
    }
    Ok(())
}
