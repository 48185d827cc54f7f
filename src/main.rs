//! `altruist`: the command line. Thin glue: clap arguments → a validated plan → library calls.
//! Every error is handled once, here and in [`report`]: one line on stderr; exit code 2 for bad
//! input or an unusable output path, 1 for a failure during the work.

#![cfg_attr(not(test), deny(clippy::unwrap_used))]

mod args;
mod experiment;
mod limits;
mod manual;
mod outputs;
mod plan;
mod progress;
mod report;
mod run;
mod serve;
mod slurm;
mod suggest;
mod sweep;
mod web;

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
            // clap's own text, tips and usage line; its exit code is 2 for bad arguments, 0 for
            // --help and --version. A bad value is one line, like every other refusal.
            match e.kind() {
                clap::error::ErrorKind::InvalidValue | clap::error::ErrorKind::ValueValidation => {
                    eprintln!("{}", one_line(&e.render().to_string()));
                }
                _ => {
                    let _ = e.print();
                }
            }
            return ExitCode::from(if e.use_stderr() { report::BAD_INPUT } else { report::OK });
        }
    };
    report::install_panic_hook();
    limits::install_interrupt_handler();
    match std::panic::catch_unwind(|| dispatch(cli)) {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e)) => report::failed(&e),
        Err(_) => report::panicked(),
    }
}

/// clap's error text up to its first blank line (the error, the possible values, a tip), on one
/// line: `error: invalid value 'x' for '--robot-type <ROBOT_TYPE>' [possible values: …]`.
fn one_line(text: &str) -> String {
    let head = text.split("\n\n").next().unwrap_or(text);
    head.lines().map(str::trim).filter(|l| !l.is_empty()).collect::<Vec<_>>().join(" ")
}

/// How much the program says besides its results: `-q` and `-v`.
#[derive(Debug, Clone, Copy)]
pub struct Ui {
    /// Errors and the JSON asked for only.
    pub quiet: bool,
    /// Say what is about to run.
    pub verbose: bool,
}

fn dispatch(cli: Cli) -> anyhow::Result<()> {
    let limits = limits::Limits::from_args(&cli.limits)?;
    let ui = Ui { quiet: cli.quiet, verbose: cli.verbose > 0 };
    // How the tests reach the panic report: no input of a user's does.
    if std::env::var_os("ALTRUIST_TEST_PANIC").is_some() {
        panic!("a panic asked for by ALTRUIST_TEST_PANIC");
    }
    match cli.command {
        None => main_job(ui, &limits),
        Some(Command::Run(args)) => run_command(&args, ui, &limits),
        Some(Command::Completions { shell }) => manual::completions(shell),
        Some(Command::Man { dir }) => manual::man_pages(dir.as_deref()),
        Some(Command::Serve(args)) => serve::execute(&args, &limits),
        Some(Command::Web(args)) => web::execute(&args),
        Some(Command::Map(MapCommand::Info { file })) => {
            let load = altruist_maps::LoadOptions::default().with_memory_limit(limits.memory());
            let text = altruist_maps::map_info(&file, &load).map_err(|e| InputError(e.to_string()))?;
            print!("{text}");
            Ok(())
        }
        Some(Command::Sweep(args)) => sweep::execute(&args, &limits),
        Some(Command::Verify { dir }) => verify(&dir, ui),
        Some(Command::Experiment(args)) => {
            experiment::execute(&experiment::ExperimentPlan::from_args(&args, ui, &limits)?, &limits)
        }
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

/// `altruist verify DIR`: every recorded digest rechecked.
fn verify(dir: &std::path::Path, ui: Ui) -> anyhow::Result<()> {
    match altruist_io::verify_dir(dir) {
        Ok(v) => {
            if !ui.quiet {
                println!("{}: {} files match their SHA-256", dir.display(), v.checked.len());
                for file in &v.unrecorded {
                    println!("  not recorded (not checked): {}", file.display());
                }
            }
            Ok(())
        }
        Err(e @ altruist_io::VerifyError::Unreadable { .. }) => Err(InputError(e.to_string()).into()),
        Err(e) => Err(anyhow::anyhow!("verify: {e}")),
    }
}

/// `altruist` alone: the default scenario, 2,000 steps, seed 1, results in `altruist-out/`.
fn main_job(ui: Ui, limits: &limits::Limits) -> anyhow::Result<()> {
    let out = PathBuf::from("altruist-out");
    let args = RunArgs { scenario: "extractor".into(), out: Some(out.clone()), ..RunArgs::default() };
    let mut plan = RunPlan::from_args(&args, limits)?;
    plan.pictures = plan::Pictures::all_into(&out);
    report_run(plan, ui)
}

fn run_command(args: &RunArgs, ui: Ui, limits: &limits::Limits) -> anyhow::Result<()> {
    report_run(RunPlan::from_args(args, limits)?, ui)
}

/// Runs a checked plan, prints its summary (human or JSON) and writes `summary.json`.
fn report_run(mut plan: RunPlan, ui: Ui) -> anyhow::Result<()> {
    plan.progress = !ui.quiet;
    if ui.verbose {
        eprintln!("{}", run::describe(&plan));
    }
    // Every file of the run appears together, or none does.
    let set = altruist_io::Transaction::begin()?;
    let (summary, _) = run::with_threads(plan.threads, || run::execute(&plan))?;
    if plan.json {
        println!("{}", serde_json::to_string(&summary)?);
    } else if !ui.quiet {
        println!("{}", run::human(&summary));
    }
    if let Some(out) = &plan.out {
        let path = out.join("summary.json");
        // With the digests of the files written beside it, and its own (`altruist verify`).
        let text = altruist_io::digest::seal_summary(out, "summary.json", &run::summary_json(&summary)?)?;
        run::write_whole(&path, text.as_bytes())?;
    }
    let written = run::commit(set)?;
    if !plan.json && !ui.quiet {
        for file in written {
            println!("  wrote {}", file.display());
        }
    }
    Ok(())
}
