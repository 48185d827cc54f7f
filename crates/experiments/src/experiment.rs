//! The paper's experiments behind one entry point, [`run`], for `altruist experiment NAME`.
//!
//! Every experiment is a few *arms* (robot types, with and without a mechanism, values of `α`),
//! each a batch of independent runs. Run `i` of every arm is seeded from `(seed, i)` alone with
//! [`crate::run_seed`], so the arms of one experiment start from the same placements (a paired
//! design), and the results are the same to the bit for any number of threads.
//!
//! Overrides (`--set KEY=VALUE`) change the experiment's base scenario before the arms apply
//! their own settings; a key an experiment varies itself (the features of the corridor's robot
//! types, `α` in the `alpha` sweep, the seed) is refused rather than silently overwritten. Keys
//! under `experiment.` are knobs of the experiment rather than of the scenario (see each module).
//!
//! ```no_run
//! use altruist_experiments::experiment::{ExperimentOptions, run, write_outputs};
//!
//! let opts = ExperimentOptions { runs: Some(500), ..ExperimentOptions::default() };
//! let report = run("corridor", &opts)?;
//! print!("{}", report.text_table);
//! write_outputs(&report, std::path::Path::new("out/corridor"))?;
//! # Ok::<(), altruist_experiments::experiment::ExperimentError>(())
//! ```

use std::path::{Path, PathBuf};
use std::sync::Arc;

use altruist_sim::{Raster, Scenario, SimError};
use serde::Serialize;

use crate::output::{OutputError, Table, write_runs_csv, write_summary_json};
use crate::overrides::{OverrideError, apply_set, split_assignment};
use crate::runner::{Progress, RunError, run_batch};
use crate::stats::StatsError;
use crate::{alpha, corridor, deadlock, extractor, network, orca, recruitment};

/// A caller's own scenario modifier, applied after the `KEY=VALUE` overrides.
pub type Modifier = Arc<dyn Fn(Scenario) -> Result<Scenario, String> + Send + Sync>;

/// A caller's own base scenario (`altruist experiment alpha --scenario … --map …`), for the
/// experiments that run on any extractor world (see [`takes_base`]).
#[derive(Clone, Debug)]
pub struct BaseScenario {
    /// What it was given as (a built-in name or a file, and the map file).
    pub source: String,
    /// The scenario (its map placed when it runs on a map file).
    pub scenario: Scenario,
    /// The raster of its map file, if any.
    pub raster: Option<Raster>,
}

/// Whether experiment `name` accepts a caller's base scenario: `alpha` does (any world with a
/// base and mines); the corridor, deadlock and recruitment experiments build their own geometry,
/// which `--set` changes.
pub fn takes_base(name: &str) -> bool {
    name == "alpha"
}

/// How to run an experiment.
#[derive(Clone)]
pub struct ExperimentOptions {
    /// Runs per arm; `None`: the experiment's default (see [`EXPERIMENTS`]).
    pub runs: Option<u64>,
    /// Batch seed `S`: run `i` is seeded `run_seed(S, i)`. (default: 1)
    pub seed: u64,
    /// Worker threads; `None`: one per core.
    pub threads: Option<usize>,
    /// Show a progress bar on stderr (only drawn when stderr is a terminal).
    pub progress: bool,
    /// `KEY=VALUE` overrides of the base scenario, applied in order (or `experiment.KEY=VALUE`
    /// knobs).
    pub overrides: Vec<String>,
    /// Applied to the base scenario after `overrides`, for callers with their own `--set`.
    pub modifier: Option<Modifier>,
    /// The caller's base scenario instead of the experiment's own (only where [`takes_base`]).
    pub base: Option<BaseScenario>,
}

impl Default for ExperimentOptions {
    fn default() -> Self {
        ExperimentOptions {
            runs: None,
            seed: 1,
            threads: None,
            progress: false,
            overrides: Vec::new(),
            modifier: None,
            base: None,
        }
    }
}

impl std::fmt::Debug for ExperimentOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ExperimentOptions")
            .field("runs", &self.runs)
            .field("seed", &self.seed)
            .field("threads", &self.threads)
            .field("progress", &self.progress)
            .field("overrides", &self.overrides)
            .field("modifier", &self.modifier.as_ref().map(|_| "<fn>"))
            .field("base", &self.base.as_ref().map(|b| &b.source))
            .finish()
    }
}

/// What an experiment produced.
#[derive(Debug, Clone)]
pub struct ExperimentReport {
    /// The experiment's name.
    pub name: String,
    /// The table to print.
    pub text_table: String,
    /// `summary.json`.
    pub summary: serde_json::Value,
    /// `runs.csv`: one row per run of every arm, every measured quantity.
    pub runs: Table,
    /// The base scenario after the overrides (of the first situation, for `deadlock`), before
    /// each arm's own settings.
    pub scenario: Scenario,
}

/// Why an experiment could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ExperimentError {
    /// No experiment of that name.
    #[error("unknown experiment `{0}`: expected one of {names}", names = names().join(", "))]
    Unknown(String),
    /// Zero runs asked for.
    #[error("--runs 0: an experiment needs at least 2 runs per arm")]
    TooFewRuns,
    /// A `--set` override is not valid.
    #[error(transparent)]
    Override(#[from] OverrideError),
    /// A `--set` override of a key the experiment sets itself.
    #[error("--set `{key}`: the {experiment} experiment sets this itself ({why})")]
    Controlled {
        /// Experiment.
        experiment: &'static str,
        /// The refused key.
        key: String,
        /// What the experiment does with it.
        why: &'static str,
    },
    /// A base scenario given to an experiment that builds its own.
    #[error("the {0} experiment builds its own scenario (change it with --set); --scenario and --map go with alpha")]
    BaseNotTaken(String),
    /// The caller's modifier refused the scenario.
    #[error("{0}")]
    Modifier(String),
    /// A simulation could not be built (placement, parameters).
    #[error("run {run} (seed {seed}) of `{arm}`: {source}")]
    Sim {
        /// Arm.
        arm: String,
        /// Run index.
        run: u64,
        /// Its seed.
        seed: u64,
        /// The simulator's error.
        source: SimError,
    },
    /// From the batch runner.
    #[error(transparent)]
    Run(#[from] RunError),
    /// From the statistics.
    #[error(transparent)]
    Stats(#[from] StatsError),
    /// From the result files.
    #[error(transparent)]
    Output(#[from] OutputError),
}

/// One experiment of the list.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ExperimentInfo {
    /// Name, as given to [`run`].
    pub name: &'static str,
    /// Runs per arm when none is given.
    pub default_runs: u64,
    /// One line on what it measures.
    pub description: &'static str,
}

/// The experiments, in the paper's order of appearance in the issue.
pub const EXPERIMENTS: [ExperimentInfo; 7] = [
    ExperimentInfo {
        name: "corridor",
        default_runs: 500,
        description: "§4.2 Fig. 6: time until a robot reaches the mine, four cumulative robot types",
    },
    ExperimentInfo {
        name: "deadlock",
        default_runs: 200,
        description: "§2.3 Fig. 2b: head-on meeting and a blocked chain in a one-lane passage, with and without signals",
    },
    ExperimentInfo {
        name: "recruitment",
        default_runs: 200,
        description: "§2.3 Fig. 2a: arrival of the 2nd..5th robot at a found mine, with and without relayed calls",
    },
    ExperimentInfo {
        name: "alpha",
        default_runs: 40,
        description: "§5: delivered volume of the extractor at 2000 steps for α = 0, 0.1, …, 1",
    },
    ExperimentInfo {
        name: "orca",
        default_runs: 40,
        description: "not in the paper: the extractor's delivered volume at 2000 steps, paper's robots against ORCA and ORCA with signals (α = 0, 0.1, …, 1)",
    },
    ExperimentInfo {
        name: "extractor",
        default_runs: 10,
        description: "§4.2: the extractor's exploration along walls, recruitment by relayed calls, repulsion from empty mines and delivered volume, with and without signals, on both physics",
    },
    ExperimentInfo {
        name: "network",
        default_runs: 200,
        description: "not in the paper (its future work): the corridor's first arrival and the extractor's delivery and recruitment when signals are lost (0–50 %) or late (0–5 steps)",
    },
];

/// The experiments' names.
pub fn names() -> Vec<&'static str> {
    EXPERIMENTS.iter().map(|e| e.name).collect()
}

/// Runs experiment `name`.
pub fn run(name: &str, opts: &ExperimentOptions) -> Result<ExperimentReport, ExperimentError> {
    let info = EXPERIMENTS.iter().find(|e| e.name == name).ok_or_else(|| ExperimentError::Unknown(name.into()))?;
    if opts.base.is_some() && !takes_base(info.name) {
        return Err(ExperimentError::BaseNotTaken(info.name.into()));
    }
    let runs = opts.runs.unwrap_or(info.default_runs);
    if runs < 2 {
        return Err(ExperimentError::TooFewRuns);
    }
    let ctx = Context { runs, opts };
    match info.name {
        "corridor" => corridor::run(&ctx),
        "deadlock" => deadlock::run(&ctx),
        "recruitment" => recruitment::run(&ctx),
        "alpha" => alpha::run(&ctx),
        "orca" => orca::run(&ctx),
        "extractor" => extractor::run(&ctx),
        "network" => network::run(&ctx),
        _ => Err(ExperimentError::Unknown(name.into())),
    }
}

/// Writes `runs.csv` and `summary.json` into `dir` (created if needed), each file whole.
pub fn write_outputs(report: &ExperimentReport, dir: &Path) -> Result<(PathBuf, PathBuf), ExperimentError> {
    let csv = write_runs_csv(dir, &report.runs)?;
    let json = write_summary_json(dir, &report.summary)?;
    Ok((csv, json))
}

/// What an experiment module gets from [`run`].
pub(crate) struct Context<'a> {
    pub runs: u64,
    pub opts: &'a ExperimentOptions,
}

/// The `KEY=VALUE` overrides split into scenario overrides and `experiment.` knobs.
pub(crate) struct Prepared {
    /// The base scenario with every scenario override and the modifier applied.
    pub scenario: Scenario,
    /// `experiment.KEY=VALUE` knobs, key without the prefix.
    pub knobs: Vec<(String, String)>,
}

impl Context<'_> {
    /// Applies the overrides to `base`, refusing keys that start with one of `controlled`.
    pub fn prepare(
        &self,
        experiment: &'static str,
        base: Scenario,
        controlled: &[(&'static str, &'static str)],
    ) -> Result<Prepared, ExperimentError> {
        let mut scenario = base;
        let mut knobs = Vec::new();
        for a in &self.opts.overrides {
            let (key, value) = split_assignment(a)?;
            if let Some(k) = key.strip_prefix("experiment.") {
                knobs.push((k.to_owned(), value.to_owned()));
                continue;
            }
            let refused = std::iter::once(&("seed", "every run gets its own seed from --seed"))
                .chain(controlled)
                .find(|(prefix, _)| key == *prefix || key.starts_with(&format!("{prefix}.")));
            if let Some((_, why)) = refused {
                return Err(ExperimentError::Controlled { experiment, key: key.to_owned(), why });
            }
            scenario = apply_set(&scenario, a)?;
        }
        if let Some(m) = &self.opts.modifier {
            scenario = m(scenario).map_err(ExperimentError::Modifier)?;
        }
        Ok(Prepared { scenario, knobs })
    }

    /// Runs `f(run, seed)` for every run of arm `label`, in run order.
    pub fn batch<R, F>(&self, label: &str, f: F) -> Result<Vec<R>, ExperimentError>
    where
        R: Send,
        F: Fn(u64, u64) -> Result<R, ExperimentError> + Sync,
    {
        let progress = if self.opts.progress { Progress::stderr(label) } else { Progress::Hidden };
        let results = run_batch(self.runs, self.opts.seed, self.opts.threads, progress, f)?;
        results.into_iter().collect()
    }

    /// The common head of every summary.
    pub fn header(&self, experiment: &'static str, paper: &'static str) -> Header {
        Header {
            experiment,
            paper,
            runs_per_arm: self.runs,
            seed: self.opts.seed,
            seeding: "run i of every arm is seeded run_seed(seed, i) (SplitMix64); arms share start placements",
            overrides: self.opts.overrides.clone(),
        }
    }
}

/// The common head of every summary.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct Header {
    pub experiment: &'static str,
    pub paper: &'static str,
    pub runs_per_arm: u64,
    pub seed: u64,
    pub seeding: &'static str,
    pub overrides: Vec<String>,
}

/// Parses a boolean knob.
pub(crate) fn knob_bool(experiment: &'static str, key: &str, value: &str) -> Result<bool, ExperimentError> {
    match value {
        "true" => Ok(true),
        "false" => Ok(false),
        _ => Err(ExperimentError::Override(OverrideError {
            assignment: format!("experiment.{key}={value}"),
            message: format!("the {experiment} experiment expects true or false"),
        })),
    }
}

/// The error for a knob whose value is not one it takes.
pub(crate) fn bad_knob_value(experiment: &'static str, key: &str, value: &str, expected: &str) -> ExperimentError {
    ExperimentError::Override(OverrideError {
        assignment: format!("experiment.{key}={value}"),
        message: format!("the {experiment} experiment expects {expected}"),
    })
}

/// The error for an unknown knob.
pub(crate) fn unknown_knob(experiment: &'static str, key: &str, value: &str, known: &str) -> ExperimentError {
    ExperimentError::Override(OverrideError {
        assignment: format!("experiment.{key}={value}"),
        message: format!("the {experiment} experiment has no knob `{key}` (known: {known})"),
    })
}

/// Serialises a summary struct into the report's JSON value.
pub(crate) fn to_json<T: Serialize>(summary: &T) -> Result<serde_json::Value, ExperimentError> {
    serde_json::to_value(summary).map_err(|e| ExperimentError::Output(OutputError::Json(e)))
}

/// Builds a simulation, attributing a failure to its arm and run.
pub(crate) fn build(
    scenario: &Scenario,
    arm: &str,
    run: u64,
    seed: u64,
) -> Result<altruist_sim::Simulation, ExperimentError> {
    build_on(scenario, None, arm, run, seed)
}

/// [`build`] on the raster of a map file, when there is one.
pub(crate) fn build_on(
    scenario: &Scenario,
    raster: Option<&Raster>,
    arm: &str,
    run: u64,
    seed: u64,
) -> Result<altruist_sim::Simulation, ExperimentError> {
    let built = match raster {
        Some(r) => altruist_sim::Simulation::with_raster(scenario, r.clone()),
        None => altruist_sim::Simulation::new(scenario),
    };
    built.map_err(|source| ExperimentError::Sim { arm: arm.into(), run, seed, source })
}
