//! `altruist experiment` without the binary: the same options, for rerunning the paper's experiments
//! from this crate alone.
//!
//! ```text
//! cargo run --release -p altruist-experiments --example experiment -- \
//!     NAME [--runs N] [--seed S] [--threads N] [--json] [--out DIR] [--set KEY=VALUE]...
//! ```
//!
//! Prints the table (or, with `--json`, the summary) on stdout, the wall time on stderr, and
//! writes `runs.csv` and `summary.json` into `--out`.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use altruist_experiments::experiment::{self, ExperimentOptions};

fn usage() -> String {
    format!(
        "usage: experiment NAME [--runs N] [--seed S] [--threads N] [--json] [--out DIR] [--set KEY=VALUE]...\n\
         experiments: {}",
        experiment::names().join(", ")
    )
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn run() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let mut name = None;
    let mut opts = ExperimentOptions { progress: true, ..ExperimentOptions::default() };
    let mut json = false;
    let mut out: Option<PathBuf> = None;
    while let Some(a) = args.next() {
        let mut value = |flag: &str| args.next().ok_or_else(|| format!("{flag} needs a value\n{}", usage()));
        match a.as_str() {
            "--runs" => opts.runs = Some(value("--runs")?.parse().map_err(|e| format!("--runs: {e}"))?),
            "--seed" => opts.seed = value("--seed")?.parse().map_err(|e| format!("--seed: {e}"))?,
            "--threads" => opts.threads = Some(value("--threads")?.parse().map_err(|e| format!("--threads: {e}"))?),
            "--json" => json = true,
            "--out" => out = Some(PathBuf::from(value("--out")?)),
            "--set" => opts.overrides.push(value("--set")?),
            "-h" | "--help" => {
                println!("{}", usage());
                return Ok(());
            }
            other if other.starts_with('-') => return Err(format!("unknown option {other}\n{}", usage())),
            other if name.is_none() => name = Some(other.to_owned()),
            other => return Err(format!("unexpected argument {other}\n{}", usage())),
        }
    }
    let name = name.ok_or_else(usage)?;
    let start = Instant::now();
    let report = experiment::run(&name, &opts).map_err(|e| e.to_string())?;
    let elapsed = start.elapsed();
    if json {
        println!("{}", serde_json::to_string_pretty(&report.summary).map_err(|e| e.to_string())?);
    } else {
        print!("{}", report.text_table);
    }
    if let Some(dir) = out {
        let (csv, summary) = experiment::write_outputs(&report, &dir).map_err(|e| e.to_string())?;
        eprintln!("wrote {} and {}", csv.display(), summary.display());
    }
    eprintln!("wall time {:.2} s", elapsed.as_secs_f64());
    Ok(())
}
