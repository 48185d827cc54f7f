//! Stepping in Rust alone, for the Python tests and the overhead figures of `docs/PYTHON.md`.
//!
//! ```text
//! cargo run --release -p altruist-python --example reference -- positions SCENARIO STEPS SEED
//! cargo run --release -p altruist-python --example reference -- time SCENARIO ROBOTS STEPS [serial]
//! ```
//!
//! `positions` prints `id x y` per robot after `STEPS` steps, `x` and `y` as the hexadecimal bits
//! of their `f32`, so that a test compares them to the bit. `time` prints the wall time of one
//! step, nanoseconds, the best of five runs of `STEPS` steps each (one `sim.step` call per step,
//! as a Python loop of `sim.step()` makes), on all cores or, with `serial`, on one.

use std::process::ExitCode;
use std::time::Instant;

use altruist_sim::{Scenario, Simulation};

fn number<T: std::str::FromStr>(args: &[String], i: usize, what: &str) -> Result<T, String> {
    let text = args.get(i).ok_or_else(|| format!("missing {what}"))?;
    text.parse().map_err(|_| format!("{what} `{text}`: expected a whole number"))
}

fn scenario(args: &[String]) -> Result<Scenario, String> {
    let name = args.get(1).ok_or("missing SCENARIO")?;
    Scenario::builtin(name).ok_or_else(|| format!("unknown scenario `{name}`"))
}

fn run(args: &[String]) -> Result<String, String> {
    match args.first().map(String::as_str) {
        Some("positions") => {
            let mut s = scenario(args)?;
            let steps: u64 = number(args, 2, "STEPS")?;
            s.seed = number(args, 3, "SEED")?;
            let mut sim = Simulation::new(&s).map_err(|e| e.to_string())?;
            sim.run(steps, &mut ());
            let robots = sim.robots();
            let mut lines: Vec<(u32, String)> = robots
                .iter()
                .map(|(id, p, _)| (id, format!("{id} {:08x} {:08x}", p.x.to_bits(), p.y.to_bits())))
                .collect();
            lines.sort_unstable_by_key(|(id, _)| *id);
            Ok(lines.into_iter().map(|(_, l)| l + "\n").collect())
        }
        Some("time") => {
            let mut s = scenario(args)?;
            s.set_robot_count(number(args, 2, "ROBOTS")?);
            let steps: u32 = number(args, 3, "STEPS")?;
            let serial = match args.get(4).map(String::as_str) {
                None => false,
                Some("serial") => true,
                Some(other) => return Err(format!("`{other}`: expected `serial` or nothing")),
            };
            let mut best = f64::INFINITY;
            for _ in 0..5 {
                let mut sim = Simulation::new(&s).map_err(|e| e.to_string())?;
                sim.set_parallel(!serial);
                let started = Instant::now();
                for _ in 0..steps {
                    sim.step(&mut ());
                }
                best = best.min(started.elapsed().as_secs_f64() * 1e9 / f64::from(steps.max(1)));
            }
            Ok(format!("{best:.0}\n"))
        }
        _ => {
            Err("usage: reference positions SCENARIO STEPS SEED | reference time SCENARIO ROBOTS STEPS [serial]".into())
        }
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(&args) {
        Ok(out) => {
            print!("{out}");
            ExitCode::SUCCESS
        }
        Err(message) => {
            eprintln!("reference: {message}");
            ExitCode::from(2)
        }
    }
}
