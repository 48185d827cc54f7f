//! Resource limits, checked before the work: memory (`--max-memory`), time (`--max-time`),
//! threads; and what happens on SIGINT and SIGTERM. Every limit is listed in `docs/LIMITS.md`.

use std::time::Duration;

use clap::Args;

use crate::plan::InputError;

/// The limits every command takes.
#[derive(Debug, Args, Default, Clone)]
pub struct LimitArgs {
    /// Refuse work whose estimated memory is above SIZE (e.g. 512M, 4G, 1.5G; bytes without a
    /// unit). Default: the tightest of the process's limits (RLIMIT_AS, RLIMIT_DATA, its cgroup's
    /// memory.max) and the available memory, less a quarter.
    #[arg(long, global = true, value_name = "SIZE")]
    pub max_memory: Option<String>,
    /// Refuse a run or experiment whose estimated time is above DURATION (e.g. 90s, 10m, 2h, 1d;
    /// seconds without a unit). Without it, a long estimate is only a warning.
    #[arg(long, global = true, value_name = "DURATION")]
    pub max_time: Option<String>,
}

/// An estimate above this, with no `--max-time`, gets a warning (10 minutes).
pub const WARN_AFTER_SECONDS: f64 = 600.0;

/// The checked limits.
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    /// Bytes of memory the work may take.
    pub max_memory: u64,
    /// Whether `max_memory` is the default (for the message).
    pub default_memory: bool,
    /// Seconds the work may take.
    pub max_time: Option<f64>,
}

fn bad(message: String) -> anyhow::Error {
    InputError(message).into()
}

/// `512M`, `4G`, `1.5GB`, `64MiB`, `100000`: bytes (K, M, G, T are powers of 1024, with or without
/// `B` or `iB`).
pub fn parse_size(text: &str) -> Option<u64> {
    let t = text.trim();
    let t = t.strip_suffix(['B', 'b']).unwrap_or(t);
    let t = match t.strip_suffix('i') {
        Some(unit) if unit.ends_with(|c: char| "KMGTkmgt".contains(c)) => unit,
        _ => t,
    };
    let (number, scale) = match t.char_indices().last()? {
        (i, c) if c.is_ascii_alphabetic() => {
            let scale: u64 = match c.to_ascii_uppercase() {
                'K' => 1 << 10,
                'M' => 1 << 20,
                'G' => 1 << 30,
                'T' => 1 << 40,
                _ => return None,
            };
            (&t[..i], scale)
        }
        _ => (t, 1),
    };
    let value: f64 = number.trim().parse().ok()?;
    let bytes = value * scale as f64;
    (value.is_finite() && value > 0.0 && bytes >= 1.0 && bytes < u64::MAX as f64).then_some(bytes as u64)
}

/// `90s`, `10m`, `2h`, `1d`, `3600`: seconds.
pub fn parse_duration(text: &str) -> Option<f64> {
    let t = text.trim();
    let (number, scale) = match t.char_indices().last()? {
        (i, c) if c.is_ascii_alphabetic() => {
            let scale = match c {
                's' => 1.0,
                'm' => 60.0,
                'h' => 3600.0,
                'd' => 86400.0,
                _ => return None,
            };
            (&t[..i], scale)
        }
        _ => (t, 1.0),
    };
    let value: f64 = number.trim().parse().ok()?;
    (value.is_finite() && value > 0.0).then_some(value * scale)
}

/// Seconds for people: `40 s`, `12 minutes`, `3.5 hours`, `145 days`, `3e6 years`.
pub fn human_seconds(s: f64) -> String {
    match s {
        s if s < 120.0 => format!("{s:.0} s"),
        s if s < 7200.0 => format!("{:.0} minutes", s / 60.0),
        s if s < 2.0 * 86400.0 => format!("{:.1} hours", s / 3600.0),
        s if s < 3.0 * 365.0 * 86400.0 => format!("{:.0} days", s / 86400.0),
        s => format!("{:.3} years", s / (365.25 * 86400.0)),
    }
}

impl Limits {
    /// Checks the raw arguments.
    pub fn from_args(a: &LimitArgs) -> anyhow::Result<Limits> {
        let (max_memory, default_memory) = match &a.max_memory {
            Some(text) => match parse_size(text) {
                Some(bytes) => (bytes, false),
                None => return Err(bad(format!("--max-memory {text}: expected a size such as 512M or 4G"))),
            },
            None => {
                let budget = altruist_io::budget::default_budget();
                (budget.bytes, true)
            }
        };
        let max_time = match &a.max_time {
            Some(text) => match parse_duration(text) {
                Some(s) => Some(s),
                None => return Err(bad(format!("--max-time {text}: expected a duration such as 90s, 10m or 2h"))),
            },
            None => None,
        };
        Ok(Limits { max_memory, default_memory, max_time })
    }

    /// The memory limit as the library states it (the viewer and the map loader check the same).
    pub fn memory(&self) -> altruist_io::budget::MemoryLimit {
        altruist_io::budget::MemoryLimit { bytes: self.max_memory, from_flag: !self.default_memory }
    }

    /// Refuses `what`, estimated at `bytes`, above the memory limit.
    pub fn check_memory(&self, what: &str, bytes: u64) -> anyhow::Result<()> {
        self.memory().check(what, bytes).map_err(|e| bad(e.to_string()))
    }

    /// Refuses `what`, estimated at `seconds` from `basis`, above `--max-time`; warns on stderr
    /// above [`WARN_AFTER_SECONDS`] without it.
    pub fn check_time(&self, what: &str, seconds: f64, basis: &str) -> anyhow::Result<()> {
        match self.max_time {
            Some(max) if seconds > max => Err(bad(format!(
                "{what} would take about {} ({basis}), above --max-time {}",
                human_seconds(seconds),
                human_seconds(max)
            ))),
            None if seconds > WARN_AFTER_SECONDS => {
                eprintln!(
                    "warning: {what} will take about {} ({basis}); --max-time refuses work longer than a limit",
                    human_seconds(seconds)
                );
                Ok(())
            }
            _ => Ok(()),
        }
    }
}

/// Refuses a thread count above `altruist_experiments::limits::max_threads` (the library's check, quoted as a flag).
pub fn check_threads(threads: Option<usize>) -> anyhow::Result<()> {
    altruist_experiments::limits::check_threads(threads)
        .map_err(|e| bad(format!("--threads {}: {e}", threads.unwrap_or_default())))
}

/// How long the first steps of a run are timed before the whole is estimated.
pub const CALIBRATION: Duration = Duration::from_millis(300);

/// On SIGINT or SIGTERM: remove this process's temporary files, say so on one line, and exit
/// with 128 + the signal number (130, 143), as shells do.
pub fn install_interrupt_handler() {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGINT, SIGTERM};
        let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM]) else { return };
        std::thread::spawn(move || {
            if let Some(signal) = signals.forever().next() {
                altruist_io::interrupt();
                let name = if signal == SIGINT { "SIGINT" } else { "SIGTERM" };
                eprintln!("error: interrupted by {name}; temporary files removed");
                std::process::exit(128 + signal);
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use altruist_experiments::limits::human_bytes;

    #[test]
    fn sizes_and_durations_parse() {
        assert_eq!(parse_size("512M"), Some(512 << 20));
        assert_eq!(parse_size("1.5G"), Some(3 << 29));
        assert_eq!(parse_size("4gb"), Some(4 << 30));
        assert_eq!(parse_size("64MiB"), Some(64 << 20));
        assert_eq!(parse_size("2GiB"), Some(2 << 30));
        assert_eq!(parse_size("1iB"), None);
        assert_eq!(parse_size("100000"), Some(100_000));
        assert_eq!(parse_size("0"), None);
        assert_eq!(parse_size("-1G"), None);
        assert_eq!(parse_size("lots"), None);
        assert_eq!(parse_duration("90s"), Some(90.0));
        assert_eq!(parse_duration("10m"), Some(600.0));
        assert_eq!(parse_duration("2h"), Some(7200.0));
        assert_eq!(parse_duration("1d"), Some(86400.0));
        assert_eq!(parse_duration("0"), None);
        assert_eq!(parse_duration("soon"), None);
    }

    #[test]
    fn amounts_read_well() {
        assert_eq!(human_bytes(88_000_000_000_000), "88.0 TB");
        assert_eq!(human_bytes(3_600_000_000), "3.6 GB");
        assert_eq!(human_seconds(145.0 * 86400.0), "145 days");
        assert_eq!(human_seconds(30.0), "30 s");
    }

    #[test]
    fn limits_refuse_above_and_pass_below() {
        let l = Limits { max_memory: 1 << 30, default_memory: false, max_time: Some(60.0) };
        assert!(l.check_memory("x", 1 << 30).is_ok());
        let e = l.check_memory("the run", 2 << 30).unwrap_err().to_string();
        assert_eq!(
            e,
            "the run would take about 2.1 GB of memory, above --max-memory 1.1 GB; raise --max-memory to try"
        );
        assert!(l.check_time("x", 59.0, "b").is_ok());
        let e = l.check_time("the run", 3600.0, "from 20 steps").unwrap_err().to_string();
        assert_eq!(e, "the run would take about 60 minutes (from 20 steps), above --max-time 60 s");
        let most = altruist_experiments::limits::max_threads();
        assert!(check_threads(Some(most)).is_ok());
        let e = check_threads(Some(most + 1)).unwrap_err().to_string();
        assert_eq!(e, format!("--threads {}: at most {most} (4 × the {} cores of this machine)", most + 1, most / 4));
    }
}
