//! The generic core of the experiments of *altruist*: seeded batches of independent runs executed
//! in parallel, their statistics, and their result files.
//!
//! - [`seeding`]: the seed of each run, a function of the batch seed and the run index alone;
//! - [`runner`]: [`run_batch`] runs them on a dedicated thread pool, results in run order;
//! - [`stats`]: mean, sd, median, Student-t intervals, the improvement of a robot type over a
//!   reference with its interval (the paper's §4.2 table), and Welch's test;
//! - [`output`]: `runs.csv` and `summary.json`, each written whole, and text tables;
//! - [`experiment`]: the paper's experiments behind one entry point, [`experiment::run`]
//!   (`altruist experiment NAME`): [`corridor`] (§4.2, Fig. 6), [`deadlock`] (§2.3, Fig. 2b),
//!   [`recruitment`] (§2.3, Fig. 2a), [`alpha`] (§5) and [`extractor`] (§4.2's claims on the
//!   extractor), and [`network`] (the corridor and the extractor over a lossy, late network);
//!   [`overrides`] applies `--set KEY=VALUE`;
//! - [`sweep`]: grids over any scenario keys × seeded runs (`altruist sweep`), in shards that merge
//!   byte for byte;
//! - [`series`]: a run's metrics per step and every robot's trajectory, as observers;
//! - [`provenance`]: the version, commit, resolved scenario, overrides and seed of a result.
//!
//! Everything is deterministic: the same batch seed gives the same files on any number of threads.
//!
//! ```
//! use altruist_experiments::{Progress, Summary, improvement, run_batch};
//!
//! // 95 % interval of a mean: 5 ± t(0.975, 7)·s/√8.
//! let s = Summary::of(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0])?;
//! assert_eq!(s.mean, 5.0);
//! let ci = s.ci95.expect("two values or more");
//! assert!((ci.low - 3.2125).abs() < 1e-3 && (ci.high - 6.7875).abs() < 1e-3);
//!
//! // A batch whose runs are a pure function of their seed; then type x against a reference.
//! let reference: Vec<f64> = run_batch(200, 7, Some(2), Progress::Hidden, |_, seed| {
//!     200.0 + (seed % 50) as f64
//! })?;
//! let x: Vec<f64> = reference.iter().map(|t| 0.9 * t).collect();
//! let imp = improvement(&reference, &x)?;
//! assert!((imp.percent - 10.0).abs() < 1e-9);
//! assert!(imp.ci95.contains(10.0));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

#![forbid(unsafe_code)]
// Library code reports errors; it never unwraps (tests may).
#![cfg_attr(not(test), deny(clippy::unwrap_used))]
#![warn(missing_docs)]

pub mod alpha;
mod arrow_ipc;
pub mod corridor;
pub mod deadlock;
pub mod experiment;
pub mod extractor;
pub mod limits;
pub mod measures;
pub mod network;
pub mod orca;
pub mod output;
pub mod overrides;
pub mod provenance;
pub mod recruitment;
pub mod runner;
pub mod seeding;
pub mod series;
pub mod stats;
pub mod sweep;

pub use experiment::{EXPERIMENTS, ExperimentError, ExperimentOptions, ExperimentReport, write_outputs};
pub use output::{OutputError, RUNS_CSV, SUMMARY_JSON, Table, Value, write_atomic, write_runs_csv, write_summary_json};
pub use runner::{Progress, RunError, run_batch};
pub use seeding::{SplitMix64, run_seed};
pub use stats::{
    Improvement, ImprovementMethod, Interval, StatsError, Summary, WelchTest, improvement, improvement_bootstrap,
    improvement_delta, improvement_fieller, mean_confidence_interval, welch_t_test,
};

/// Any error of this crate.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// From [`stats`].
    #[error(transparent)]
    Stats(#[from] StatsError),
    /// From [`runner`].
    #[error(transparent)]
    Run(#[from] RunError),
    /// From [`output`].
    #[error(transparent)]
    Output(#[from] OutputError),
}
