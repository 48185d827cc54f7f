//! `altruist`: the command line. Thin glue: clap arguments → a validated plan → library calls.
//! Every error is handled once, here: one line on stderr; exit code 2 for bad input, 1 otherwise.

mod args;
mod experiment;
mod plan;
mod run;
mod serve;
mod slurm;
mod sweep;

use std::path::PathBuf;
use std::process::ExitCode;

use altruist_sim::Scenario;
use clap::Parser;

use args::{Cli, Command, MapCommand, RunArgs, ScenarioCommand};
use plan::{InputError, RunPlan};

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            use clap::error::ErrorKind;
            if matches!(e.kind(), ErrorKind::DisplayHelp | ErrorKind::DisplayVersion) {
                print!("{e}");
                return ExitCode::SUCCESS;
            }
            // clap's message, on one line.
            let text = e.to_string();
            let first = text.lines().next().unwrap_or("invalid arguments").trim_start_matches("error: ");
            eprintln!("error: {first}");
            return ExitCode::from(2);
        }
    };
    // A panic, in this program or a library (one contained by a library, such as the png crate's
    // on some malformed files, too), must not print a backtrace: it is reported once, below, on
    // one line.
    std::panic::set_hook(Box::new(|_| {}));
    match std::panic::catch_unwind(|| dispatch(cli)) {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e)) => {
            let bad_input = e.downcast_ref::<InputError>().is_some();
            eprintln!("error: {}", one_line(&format!("{e:#}")));
            ExitCode::from(if bad_input { 2 } else { 1 })
        }
        Err(payload) => {
            let what = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown".into());
            eprintln!("error: internal error (please report): {}", one_line(&what));
            ExitCode::from(1)
        }
    }
}

fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

fn dispatch(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        None => main_job(),
        Some(Command::Run(args)) => run_command(&args),
        Some(Command::Serve(args)) => serve::execute(&args),
        Some(Command::Map(MapCommand::Info { file })) => {
            let text = altruist_maps::map_info(&file, &altruist_maps::LoadOptions::default())
                .map_err(|e| InputError(e.to_string()))?;
            print!("{text}");
            Ok(())
        }
        Some(Command::Sweep(args)) => sweep::execute(&args),
        Some(Command::Experiment(args)) => experiment::execute(&experiment::ExperimentPlan::from_args(&args)?),
        Some(Command::Scenario(ScenarioCommand::List)) => {
            for name in Scenario::builtin_names() {
                let s = Scenario::builtin(name).ok_or_else(|| anyhow::anyhow!("built-in `{name}` missing"))?;
                println!("{name:<16} {}", s.description);
            }
            Ok(())
        }
        Some(Command::Scenario(ScenarioCommand::Show { name })) => {
            let s = Scenario::builtin(&name).ok_or_else(|| {
                InputError(format!(
                    "unknown scenario `{name}`: expected one of {}",
                    Scenario::builtin_names().join(", ")
                ))
            })?;
            print!("{}", s.to_toml_string());
            Ok(())
        }
    }
}

/// `altruist` alone: the default scenario, 2,000 steps, seed 1, results in `altruist-out/`.
fn main_job() -> anyhow::Result<()> {
    let out = PathBuf::from("altruist-out");
    let args = RunArgs { scenario: "extractor".into(), out: Some(out.clone()), ..RunArgs::default() };
    let mut plan = RunPlan::from_args(&args)?;
    plan.pictures = plan::Pictures::all_into(&out);
    let (_, summary, written) = run::execute(&plan)?;
    println!("{}", run::human(&summary));
    let path = out.join("summary.json");
    run::write_whole(&path, serde_json::to_string_pretty(&summary)?.as_bytes())?;
    println!("  wrote {}", path.display());
    for file in written {
        println!("  wrote {}", file.display());
    }
    Ok(())
}

fn run_command(args: &RunArgs) -> anyhow::Result<()> {
    let plan = RunPlan::from_args(args)?;
    let (_, summary, written) = run::execute(&plan)?;
    let json = serde_json::to_string(&summary)?;
    if plan.json {
        println!("{json}");
    } else {
        println!("{}", run::human(&summary));
    }
    if let Some(out) = &plan.out {
        let path = out.join("summary.json");
        run::write_whole(&path, serde_json::to_string_pretty(&summary)?.as_bytes())?;
        if !plan.json {
            println!("  wrote {}", path.display());
        }
    }
    if !plan.json {
        for file in written {
            println!("  wrote {}", file.display());
        }
    }
    Ok(())
}
