//! Interrupted commands never leave a lie on disk (issue 18): SIGINT and SIGTERM remove the
//! temporaries at once; after SIGKILL, at any moment, the next run into the same folder leaves
//! neither a stale temporary nor a mismatched set of results.
#![allow(unsafe_code)] // FFI to libc for FIFOs, signals and rusage in the test harness
#![cfg(unix)]

mod common;

use std::path::Path;
use std::time::Duration;

use common::child::{Scratch, run, spawn};

/// The hidden files under `dir`: temporaries and journals.
fn hidden(dir: &Path) -> Vec<String> {
    common::child::listing(dir)
        .into_iter()
        .filter_map(|(p, _)| p.file_name().and_then(|n| n.to_str()).map(str::to_owned))
        .filter(|n| n.starts_with('.'))
        .collect()
}

fn is_gif(path: &Path) -> bool {
    std::fs::read(path).is_ok_and(|b| b.starts_with(b"GIF89a") && b.ends_with(b";"))
}

/// A run long enough to be interrupted, writing a GIF frame every step.
const LONG_GIF_RUN: [&str; 7] = ["run", "--steps", "1000000", "--gif", "g.gif", "--gif-every", "1"];

#[test]
fn sigint_and_sigterm_remove_the_temporary_gif() {
    // Was: a hidden `.g.gif.PID.tmp` of up to 6.8 MB left by every interruption, never removed.
    let d = Scratch::new("interrupt-term");
    for (signal, code) in [(libc::SIGINT, 130), (libc::SIGTERM, 143)] {
        for delay in [300, 900, 1700] {
            let child = spawn(&d.0, &LONG_GIF_RUN, &[]);
            std::thread::sleep(Duration::from_millis(delay));
            child.signal(signal);
            let out = child.wait(Duration::from_secs(60));
            assert_eq!(out.code, Some(code), "signal {signal} after {delay} ms: {out:?}");
            assert!(out.stderr.contains("temporary files removed"), "{}", out.stderr);
            assert_eq!(hidden(&d.0), Vec::<String>::new(), "signal {signal} after {delay} ms");
            assert!(!d.join("g.gif").exists(), "an unfinished GIF appeared");
        }
    }
}

#[test]
fn after_sigkill_the_next_run_removes_the_stale_temporary() {
    let d = Scratch::new("interrupt-kill");
    for delay in [200, 700, 1500] {
        let child = spawn(&d.0, &LONG_GIF_RUN, &[]);
        std::thread::sleep(Duration::from_millis(delay));
        child.signal(libc::SIGKILL);
        let out = child.wait(Duration::from_secs(60));
        assert_eq!(out.signal, Some(libc::SIGKILL));
        let next = run(&d.0, &["run", "--steps", "20", "--gif", "g.gif"]);
        assert_eq!(next.code, Some(0), "{next:?}");
        assert_eq!(hidden(&d.0), Vec::<String>::new(), "after a kill at {delay} ms and the next run");
        assert!(is_gif(&d.join("g.gif")));
    }
}

/// The number of runs per type that `summary.json` reports (the first `runs` key).
fn summary_runs(v: &serde_json::Value) -> Option<u64> {
    match v {
        serde_json::Value::Object(map) => {
            map.get("runs").and_then(serde_json::Value::as_u64).or_else(|| map.values().find_map(summary_runs))
        }
        serde_json::Value::Array(items) => items.iter().find_map(summary_runs),
        _ => None,
    }
}

/// The runs per type of a corridor result set, after checking that its files agree: `runs.csv`
/// has one row per run of each type `summary.json` lists (the paper's four and ORCA), as it says,
/// and the chart is there.
fn consistent_runs(dir: &Path) -> u64 {
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    let runs = summary_runs(&summary).unwrap();
    let types = summary["types"].as_array().map_or(0, |t| t.len() as u64);
    assert_eq!(types, 5, "the paper's four types and ORCA");
    let rows = std::fs::read_to_string(dir.join("runs.csv")).unwrap().lines().count() as u64 - 1;
    assert_eq!(
        rows,
        types * runs,
        "runs.csv has {rows} rows, summary.json says {runs} runs per type: a mismatched set"
    );
    assert!(dir.join("corridor.png").is_file());
    runs
}

fn experiment(dir: &Path, runs: &str, env: &[(&str, &str)]) -> common::child::Outcome {
    spawn(dir, &["experiment", "corridor", "--runs", runs, "--out", "set"], env).wait(Duration::from_secs(300))
}

#[test]
fn killed_between_the_renames_the_set_is_finished_by_the_next_run() {
    // Was: kill -9 between the renames of `experiment --out` left a new 8,000-row runs.csv beside
    // the old 40-run summary.json and chart: every file valid, the set a lie.
    let d = Scratch::new("interrupt-renames");
    assert_eq!(experiment(&d.0, "10", &[]).code, Some(0));
    assert_eq!(consistent_runs(&d.join("set")), 10);
    // Stopped as by kill -9 after the first of the three renames.
    let out = experiment(&d.0, "20", &[("ALTRUIST_FAULT_AFTER_RENAMES", "1")]);
    assert_eq!(out.signal, Some(libc::SIGABRT), "{out:?}");
    let left = hidden(&d.join("set"));
    assert_eq!(left.iter().filter(|n| n.ends_with(".commit")).count(), 1, "{left:?}");
    // Any next run into the folder finishes the decided set.
    let next = run(&d.0, &["run", "--steps", "5", "--snapshot", "set/snap.png"]);
    assert_eq!(next.code, Some(0), "{next:?}");
    assert_eq!(consistent_runs(&d.join("set")), 20);
    assert_eq!(hidden(&d.0), Vec::<String>::new());
}

#[test]
fn sigkill_at_any_moment_never_leaves_a_mismatched_set() {
    let d = Scratch::new("interrupt-set");
    assert_eq!(experiment(&d.0, "10", &[]).code, Some(0));
    let mut seen = std::collections::BTreeSet::new();
    // Moments spread over the experiment's life, from start-up to the writing of its files.
    for delay in [30, 120, 250, 400, 600, 850, 1100, 1500, 2000, 2600] {
        let child = spawn(&d.0, &["experiment", "corridor", "--runs", "20", "--out", "set"], &[]);
        std::thread::sleep(Duration::from_millis(delay));
        child.signal(libc::SIGKILL);
        child.wait(Duration::from_secs(300));
        let next = run(&d.0, &["run", "--steps", "5", "--snapshot", "set/snap.png"]);
        assert_eq!(next.code, Some(0), "{next:?}");
        let runs = consistent_runs(&d.join("set"));
        assert!(runs == 10 || runs == 20, "{runs}");
        seen.insert(runs);
        assert_eq!(hidden(&d.0), Vec::<String>::new(), "after a kill at {delay} ms and the next run");
    }
    assert!(seen.contains(&10), "no kill landed before the commit");
}
