//! The limits every front end checks before an experiment runs: the thread count and the memory
//! its runs would hold. The command line (`altruist experiment`, `altruist sweep`) and the Python
//! package call the same functions, so a refusal reads the same in both (docs/LIMITS.md).
//!
//! ```
//! use altruist_experiments::limits::{Budget, check_experiment_memory, check_threads, max_threads};
//!
//! assert!(check_threads(Some(max_threads())).is_ok());
//! let e = check_threads(Some(max_threads() + 1)).unwrap_err();
//! assert!(e.to_string().starts_with("at most "));
//! let budget = Budget { bytes: 1 << 30, source: "a test".into() };
//! assert!(check_experiment_memory(1_000, &budget).is_ok());
//! assert!(check_experiment_memory(1_000_000_000_000, &budget).is_err());
//! ```

/// The memory budget of this process, and the type it comes in (from `altruist-io`).
pub use altruist_io::budget::{Budget, MemoryLimit, default_budget, human_bytes};

/// Threads may be at most this many times the cores.
pub const THREADS_PER_CORE: usize = 4;

/// Bytes an experiment holds per run of one arm, with margin: the run's result, its row of the
/// table and of the CSV text.
pub const BYTES_PER_EXPERIMENT_RUN: u64 = 1024;

/// Most arms of an experiment (`orca`: the paper's robots, pure ORCA, and the hybrid for α from 0
/// to 1 by 0.1).
pub const MAX_ARMS: u64 = 13;

/// A request above a limit.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LimitError {
    /// More threads than [`max_threads`].
    #[error("at most {most} ({THREADS_PER_CORE} × the {cores} cores of this machine)")]
    Threads {
        /// Threads asked for.
        given: usize,
        /// The most accepted.
        most: usize,
        /// Cores of this machine.
        cores: usize,
    },
    /// An experiment whose runs would not fit the memory budget.
    #[error("{runs} runs per arm would take about {} of memory, above {limit}", human_bytes(*.bytes))]
    Memory {
        /// Runs per arm asked for.
        runs: u64,
        /// Bytes they would take.
        bytes: u64,
        /// The limit, in words (`the budget of 1.5 GB from …`).
        limit: String,
    },
}

/// The most threads accepted: [`THREADS_PER_CORE`] × the cores.
pub fn max_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get()) * THREADS_PER_CORE
}

/// Refuses a thread count above [`max_threads`].
pub fn check_threads(threads: Option<usize>) -> Result<(), LimitError> {
    let most = max_threads();
    match threads {
        Some(given) if given > most => Err(LimitError::Threads { given, most, cores: most / THREADS_PER_CORE }),
        _ => Ok(()),
    }
}

/// Bytes an experiment of `runs` runs per arm holds at most.
pub fn experiment_bytes(runs: u64) -> u64 {
    runs.saturating_mul(MAX_ARMS * BYTES_PER_EXPERIMENT_RUN)
}

/// Refuses an experiment of `runs` runs per arm whose [`experiment_bytes`] exceed `budget`.
pub fn check_experiment_memory(runs: u64, budget: &Budget) -> Result<(), LimitError> {
    let bytes = experiment_bytes(runs);
    if bytes > budget.bytes {
        let limit = format!("the budget of {} from {}", human_bytes(budget.bytes), budget.source);
        return Err(LimitError::Memory { runs, bytes, limit });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_messages_quote_the_request_and_the_limit() {
        let most = max_threads();
        let e = check_threads(Some(most * 10)).unwrap_err();
        assert_eq!(e, LimitError::Threads { given: most * 10, most, cores: most / THREADS_PER_CORE });
        assert_eq!(e.to_string(), format!("at most {most} (4 × the {} cores of this machine)", most / 4));
        assert_eq!(check_threads(None), Ok(()));
        let budget = Budget { bytes: 2_000_000_000, source: "RLIMIT_AS".into() };
        // 10^12 runs × 13 arms × 1024 bytes = 1.3312e16 bytes.
        let e = check_experiment_memory(1_000_000_000_000, &budget).unwrap_err();
        assert_eq!(
            e.to_string(),
            "1000000000000 runs per arm would take about 13312.0 TB of memory, above the budget of 2.0 GB from RLIMIT_AS"
        );
        // 150,000 runs: 1.9968e9 bytes, just inside.
        assert_eq!(check_experiment_memory(150_000, &budget), Ok(()));
        assert_eq!(experiment_bytes(u64::MAX), u64::MAX);
    }
}
