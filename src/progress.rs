//! A progress bar on stderr for the steps of a run: drawn only on a terminal, only without
//! `--quiet`, and only once the run has lasted a second (a short run stays silent).

use std::io::IsTerminal;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// How long a run goes before its bar appears.
const DELAY: Duration = Duration::from_secs(1);

/// The bar of one run.
pub struct Steps {
    bar: ProgressBar,
    started: Instant,
    /// Still to decide whether to draw: on a terminal, not quiet, not yet shown.
    pending: bool,
}

impl Steps {
    /// A bar of `len` steps, which may appear when `enabled` and stderr is a terminal.
    pub fn new(len: u64, label: &str, enabled: bool) -> Steps {
        let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::hidden());
        let style = ProgressStyle::with_template("{msg} [{elapsed_precise}] {wide_bar} {pos}/{len} steps (eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar());
        bar.set_style(style);
        bar.set_message(label.to_owned());
        Steps { bar, started: Instant::now(), pending: enabled && std::io::stderr().is_terminal() }
    }

    /// One more step done.
    pub fn inc(&mut self) {
        self.bar.inc(1);
        if self.pending && self.started.elapsed() >= DELAY {
            self.pending = false;
            self.bar.set_draw_target(ProgressDrawTarget::stderr());
        }
    }

    /// Removes the bar, leaving the terminal as it was.
    pub fn finish(self) {
        self.bar.finish_and_clear();
    }
}
