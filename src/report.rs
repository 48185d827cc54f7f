//! How the program ends: its exit codes, the one line an error is reported on, and the report of
//! a panic (where it happened, a request for a bug report, the backtrace with `RUST_BACKTRACE=1`).

use std::backtrace::{Backtrace, BacktraceStatus};
use std::process::ExitCode;
use std::sync::Mutex;

use crate::plan::InputError;

/// Success.
pub const OK: u8 = 0;
/// A failure during the work: an I/O error mid-run, an internal error.
pub const FAILURE: u8 = 1;
/// Bad input or an unusable output path; nothing was run.
pub const BAD_INPUT: u8 = 2;

/// Where to report bugs.
pub const ISSUES: &str = concat!(env!("CARGO_PKG_REPOSITORY"), "/issues");

/// The last panic seen by the hook, printed only if it reaches `main` (a library may catch a
/// panic of its own and carry on, which is no bug of this program's).
static LAST_PANIC: Mutex<Option<String>> = Mutex::new(None);

/// Installs the hook that records each panic's message, location and backtrace.
pub fn install_panic_hook() {
    std::panic::set_hook(Box::new(|info| {
        let message = info
            .payload()
            .downcast_ref::<&str>()
            .map(|s| (*s).to_owned())
            .or_else(|| info.payload().downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown".into());
        let place = info.location().map_or_else(|| "an unknown place".into(), |l| l.to_string());
        let mut text = format!("error: internal error at {place}: {}", one_line(&message));
        let backtrace = Backtrace::capture();
        if backtrace.status() == BacktraceStatus::Captured {
            text.push_str(&format!("\nbacktrace:\n{backtrace}"));
        }
        if let Ok(mut last) = LAST_PANIC.lock() {
            *last = Some(text);
        }
    }));
}

/// Reports a panic that reached `main` and returns its exit code.
pub fn panicked() -> ExitCode {
    let text = LAST_PANIC.lock().ok().and_then(|mut last| last.take());
    eprintln!("{}", text.unwrap_or_else(|| "error: internal error".into()));
    eprintln!("This is a bug in altruist: please report it at {ISSUES} with the command line that caused it.");
    if std::env::var_os("RUST_BACKTRACE").is_none() {
        eprintln!("Run it again with RUST_BACKTRACE=1 for a backtrace.");
    }
    ExitCode::from(FAILURE)
}

/// Reports an error on one line and returns its exit code: 2 for bad input, 1 otherwise.
pub fn failed(e: &anyhow::Error) -> ExitCode {
    eprintln!("error: {}", chain(e));
    ExitCode::from(if e.downcast_ref::<InputError>().is_some() { BAD_INPUT } else { FAILURE })
}

/// The error and its causes on one line, each cause once: an error whose text already includes
/// its source (`path: cause`) does not get the cause again.
fn chain(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let part = one_line(&cause.to_string());
        if part.is_empty() || text.contains(&part) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&part);
    }
    text
}

/// `s` on one line, runs of white space as one space.
pub fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, thiserror::Error)]
    #[error("{path}: {source}")]
    struct WithPath {
        path: String,
        source: std::io::Error,
    }

    #[test]
    fn a_cause_already_in_the_message_is_not_repeated() {
        let io = std::io::Error::from(std::io::ErrorKind::AlreadyExists);
        let shown = io.to_string();
        let e = anyhow::Error::from(WithPath { path: "out".into(), source: io });
        assert_eq!(chain(&e), format!("out: {shown}"));
        let e = anyhow::Error::from(std::io::Error::from(std::io::ErrorKind::NotFound)).context("reading x");
        assert_eq!(chain(&e), format!("reading x: {}", std::io::Error::from(std::io::ErrorKind::NotFound)));
    }
}
