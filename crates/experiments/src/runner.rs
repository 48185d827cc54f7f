//! Running a batch of independent, seeded runs in parallel.

use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use thiserror::Error;

use crate::seeding::run_seed;

/// Errors of [`run_batch`].
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RunError {
    /// `Some(0)` threads.
    #[error("the thread count must be at least 1")]
    ZeroThreads,
    /// More runs than this platform can index.
    #[error("{0} runs do not fit in memory on this platform")]
    TooManyRuns(u64),
    /// The thread pool could not be built.
    #[error("cannot build the thread pool: {0}")]
    ThreadPool(#[from] rayon::ThreadPoolBuildError),
}

/// Whether to show a progress bar.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum Progress {
    /// A bar on stderr with this label, drawn only when stderr is a terminal.
    Stderr(String),
    /// No bar.
    Hidden,
}

impl Progress {
    /// A bar on stderr labelled `label` (hidden when stderr is not a terminal).
    pub fn stderr(label: impl Into<String>) -> Self {
        Self::Stderr(label.into())
    }

    fn bar(&self, len: u64) -> ProgressBar {
        match self {
            Self::Stderr(label) if std::io::stderr().is_terminal() => {
                let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
                let style =
                    ProgressStyle::with_template("{msg} [{elapsed_precise}] {wide_bar} {pos}/{len} (eta {eta})")
                        .unwrap_or_else(|_| ProgressStyle::default_bar());
                bar.set_style(style);
                bar.set_message(label.clone());
                bar
            }
            _ => ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::hidden()),
        }
    }
}

/// Runs `f(run_index, seed)` for `run_index` in `0..runs`, with `seed = run_seed(base_seed,
/// run_index)`, on a dedicated pool of `threads` threads (`None`: rayon's default, one per core).
///
/// Results come back in run-index order, so they depend only on `f`, `runs` and `base_seed`,
/// never on the thread count. A panic in `f` is propagated once the pool stops.
pub fn run_batch<R, F>(
    runs: u64,
    base_seed: u64,
    threads: Option<usize>,
    progress: Progress,
    f: F,
) -> Result<Vec<R>, RunError>
where
    R: Send,
    F: Fn(u64, u64) -> R + Sync,
{
    let count = usize::try_from(runs).map_err(|_| RunError::TooManyRuns(runs))?;
    let mut builder = rayon::ThreadPoolBuilder::new();
    match threads {
        Some(0) => return Err(RunError::ZeroThreads),
        Some(n) => builder = builder.num_threads(n),
        None => {}
    }
    let pool = builder.build()?;
    let bar = progress.bar(runs);
    let results = pool.install(|| {
        (0..count)
            .into_par_iter()
            .map(|i| {
                // usize → u64 is lossless on every supported target (pointers ≤ 64 bits).
                let index = i as u64;
                let r = f(index, run_seed(base_seed, index));
                bar.inc(1);
                r
            })
            .collect::<Vec<R>>()
    });
    bar.finish_and_clear();
    Ok(results)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::seeding::SplitMix64;

    /// A pseudo-random "simulation" whose cost varies with the seed, so threads finish out of
    /// order.
    fn fake_run(index: u64, seed: u64) -> (u64, u64, f64) {
        let mut g = SplitMix64::new(seed);
        let steps = 100 + g.next_below(5_000);
        let mut acc = 0.0;
        for _ in 0..steps {
            acc += g.next_f64();
        }
        (index, seed, acc)
    }

    #[test]
    fn same_results_for_any_thread_count() {
        let one = run_batch(300, 11, Some(1), Progress::Hidden, fake_run).unwrap();
        let four = run_batch(300, 11, Some(4), Progress::Hidden, fake_run).unwrap();
        let default = run_batch(300, 11, None, Progress::Hidden, fake_run).unwrap();
        assert_eq!(one.len(), 300);
        assert_eq!(one, four);
        assert_eq!(one, default);
        for (i, (index, seed, _)) in one.iter().enumerate() {
            assert_eq!(*index, i as u64);
            assert_eq!(*seed, run_seed(11, i as u64));
        }
    }

    #[test]
    fn base_seed_changes_results() {
        let a = run_batch(20, 1, Some(2), Progress::Hidden, fake_run).unwrap();
        let b = run_batch(20, 2, Some(2), Progress::Hidden, fake_run).unwrap();
        assert_ne!(a, b);
    }

    #[test]
    fn zero_runs_and_zero_threads() {
        let empty = run_batch(0, 1, Some(2), Progress::Hidden, fake_run).unwrap();
        assert!(empty.is_empty());
        let err = run_batch(5, 1, Some(0), Progress::Hidden, fake_run).unwrap_err();
        assert!(matches!(err, RunError::ZeroThreads));
    }

    #[test]
    fn stderr_progress_runs_without_terminal() {
        // Under the test harness stderr is usually captured; either way the batch completes.
        let r = run_batch(10, 3, Some(2), Progress::stderr("test"), |i, _| i * 2).unwrap();
        assert_eq!(r, (0..10).map(|i| i * 2).collect::<Vec<_>>());
    }
}
