//! Runs `STEPS` serial steps of `extractor-large` with `ROBOTS` robots, the paper's (`paper`) or
//! pure ORCA ones (`orca`), and prints what it ran: for instruction counts under callgrind, two
//! runs that differ only in `STEPS` give the instructions of the steps between them.
//!
//! ```text
//! cargo build --release -p altruist-orca --example orca_steps
//! valgrind --tool=callgrind target/release/examples/orca_steps orca 20 10000
//! valgrind --tool=callgrind target/release/examples/orca_steps orca 40 10000
//! ```

use std::process::ExitCode;

use altruist_orca::Orca;
use altruist_sim::model::Features;
use altruist_sim::{Scenario, Simulation};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let parsed = match args.as_slice() {
        [kind, steps, robots] if kind == "paper" || kind == "orca" => {
            steps.parse::<u64>().ok().zip(robots.parse::<u32>().ok()).map(|(s, n)| (kind.as_str(), s, n))
        }
        _ => None,
    };
    let Some((kind, steps, robots)) = parsed else {
        eprintln!("usage: orca_steps paper|orca STEPS ROBOTS");
        return ExitCode::from(2);
    };
    let mut s = match Scenario::builtin("extractor-large") {
        Some(s) => s,
        None => return ExitCode::FAILURE,
    };
    s.set_robot_count(robots);
    let delivered = if kind == "paper" {
        let Ok(mut sim) = Simulation::new(&s) else { return ExitCode::FAILURE };
        sim.set_parallel(false);
        sim.run(steps, &mut ());
        sim.metrics().delivered
    } else {
        s.features = Features { sliding: false, signals: false, altruism_goal: false, repulsion: false };
        let Ok(mut sim) = Orca::simulation(&s) else { return ExitCode::FAILURE };
        sim.set_parallel(false);
        sim.run(steps, &mut ());
        sim.metrics().delivered
    };
    println!("{kind}: {steps} steps of {robots} robots, delivered {delivered}");
    ExitCode::SUCCESS
}
