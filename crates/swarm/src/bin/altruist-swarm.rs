//! `altruist-swarm world` and `altruist-swarm robot`: the extractor robots as processes over
//! Zenoh, lock-step (see docs/DISTRIBUTED.md).

use std::process::ExitCode;
use std::time::Duration;

use altruist_swarm::keys::Keys;
use altruist_swarm::run::{Options, run_robots, run_world};
use altruist_swarm::{SwarmError, scenario};
use clap::{Args, Parser, Subcommand};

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
    /// The longest wait for one phase of a step, in seconds.
    #[arg(long, default_value_t = 30)]
    timeout: u64,
}

impl Common {
    fn options(&self) -> Result<Options, SwarmError> {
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
        })
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::World { common, steps } => common.options().and_then(|o| {
            let summary = run_world(&o, *steps)?;
            println!("{}", serde_json::to_string(&summary).unwrap_or_default());
            Ok(())
        }),
        Command::Robot { common, ids } => common.options().and_then(|o| {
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
            let bad_input =
                matches!(e, SwarmError::UnknownScenario(_) | SwarmError::Endpoint { .. } | SwarmError::Sim(_));
            ExitCode::from(if bad_input { 2 } else { 1 })
        }
    }
}
