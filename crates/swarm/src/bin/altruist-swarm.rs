//! `altruist-swarm world` and `altruist-swarm robot`: the extractor robots as processes over
//! Zenoh, in lock-step or on a free-running clock (see docs/DISTRIBUTED.md).

use std::process::ExitCode;
use std::time::Duration;

use altruist_swarm::keys::Keys;
use altruist_swarm::run::{Clock, Options, run_robots, run_world};
use altruist_swarm::{SwarmError, scenario};
use clap::{Args, Parser, Subcommand, ValueEnum};

#[derive(Parser)]
#[command(name = "altruist-swarm", about = "Robots as processes over Zenoh: a world and its robots")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The world: plays the physics for the robot processes; prints a JSON summary.
    World {
        #[command(flatten)]
        common: Common,
        /// Steps to play.
        #[arg(long, default_value_t = 500)]
        steps: u64,
        /// Seconds the world waits for one robot's message of a step (`Ready`, `Command`; under
        /// the free clock, any command) before it counts the robot lost and goes on without it.
        #[arg(long, default_value_t = 5.0)]
        lost_after: f64,
    },
    /// A robot process: decides for the robots it is given, until the world stops.
    Robot {
        #[command(flatten)]
        common: Common,
        /// The robots it runs, by id: `3` or `0,1,2`.
        #[arg(long, value_delimiter = ',', required = true)]
        ids: Vec<u32>,
    },
}

#[derive(Args)]
struct Common {
    /// The swarm's name (the second chunk of every key).
    #[arg(long, default_value = "swarm")]
    swarm: String,
    /// A built-in scenario.
    #[arg(long, default_value = "extractor")]
    scenario: String,
    /// Robots in the run.
    #[arg(long, default_value_t = 30)]
    robots: u32,
    /// The run's seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Zenoh endpoints: the world listens on them, robots connect to them.
    #[arg(long, value_delimiter = ',', default_value = "tcp/127.0.0.1:7447")]
    endpoints: Vec<String>,
    /// Seconds the world waits for the robots to connect, and a robot for the world.
    #[arg(long, default_value_t = 30)]
    timeout: u64,
    /// The clock: the world waits for every robot each step (`lock-step`), or steps at `--rate`
    /// without waiting (`free`). Every process of a run must be given the same.
    #[arg(long, value_enum, default_value_t = ClockKind::LockStep)]
    clock: ClockKind,
    /// Steps a second under `--clock free` (every process of a run must be given the same).
    #[arg(long, default_value_t = 10.0)]
    rate: f64,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum ClockKind {
    /// Wait for every robot's ready and command each step.
    LockStep,
    /// Step at a fixed rate; use each robot's latest command.
    Free,
}

/// `secs` seconds, positive and finite, from the value `given` to `flag`.
fn seconds(flag: &'static str, given: f64, secs: f64) -> Result<Duration, SwarmError> {
    Duration::try_from_secs_f64(secs).ok().filter(|d| !d.is_zero()).ok_or_else(|| SwarmError::Flag {
        flag,
        value: given.to_string(),
        reason: "expected a positive, finite number",
    })
}

impl Common {
    fn options(&self, lost_after: f64) -> Result<Options, SwarmError> {
        if !Keys::valid_swarm(&self.swarm) {
            return Err(SwarmError::Endpoint {
                endpoint: self.swarm.clone(),
                reason: "a swarm name is one key chunk: no '/', '*', '$', '?' or '#'".into(),
            });
        }
        Ok(Options {
            swarm: self.swarm.clone(),
            scenario: scenario(&self.scenario, self.robots, self.seed)?,
            endpoints: self.endpoints.clone(),
            timeout: Duration::from_secs(self.timeout),
            lost_after: seconds("--lost-after", lost_after, lost_after)?,
            clock: match self.clock {
                ClockKind::LockStep => Clock::LockStep,
                ClockKind::Free => Clock::Free { period: seconds("--rate", self.rate, 1.0 / self.rate)? },
            },
        })
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::World { common, steps, lost_after } => common.options(*lost_after).and_then(|o| {
            let summary = run_world(&o, *steps)?;
            println!("{}", serde_json::to_string(&summary).unwrap_or_default());
            Ok(())
        }),
        // Only the world counts robots lost: a robot's `lost_after` is unused.
        Command::Robot { common, ids } => common.options(common.timeout.max(1) as f64).and_then(|o| {
            if let Some(&id) = ids.iter().find(|&&id| id >= o.scenario.robots.count) {
                return Err(SwarmError::Endpoint {
                    endpoint: id.to_string(),
                    reason: format!("robot ids run from 0 to {}", o.scenario.robots.count - 1),
                });
            }
            let summary = run_robots(&o, ids)?;
            eprintln!("{}", serde_json::to_string(&summary).unwrap_or_default());
            Ok(())
        }),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("altruist-swarm: {e}");
            let bad_input = matches!(
                e,
                SwarmError::UnknownScenario(_)
                    | SwarmError::Endpoint { .. }
                    | SwarmError::Flag { .. }
                    | SwarmError::Sim(_)
            );
            ExitCode::from(if bad_input { 2 } else { 1 })
        }
    }
}
