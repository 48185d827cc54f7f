//! Hostile but fair input (issue 18): every case is refused with exit code 2 and one line on
//! stderr, writes nothing, and runs under a 100 MB address-space limit (so its peak memory stays
//! below 100 MB: past it, an allocation fails and the child aborts with another exit code).
//! Each case says what it did on the main branch before these limits.
#![allow(unsafe_code)] // FFI to libc for FIFOs, signals and rusage in the test harness
#![cfg(unix)]

mod common;

use std::path::Path;

use common::child::{Outcome, Scratch, listing, run_limited};

/// The most memory a refused command may take.
const PEAK_LIMIT: u64 = 100 << 20;

/// Runs `args` in `dir` and checks the refusal: exit code 2, one line on stderr containing
/// `expected`, nothing on stdout, nothing written into `dir`, peak memory under 100 MB.
fn refused(dir: &Path, args: &[&str], expected: &str) -> Outcome {
    let before = listing(dir);
    let out = run_limited(dir, args, PEAK_LIMIT);
    assert_eq!(out.code, Some(2), "{args:?}: {out:?}");
    let lines: Vec<&str> = out.stderr.lines().collect();
    assert_eq!(lines.len(), 1, "{args:?}: one line expected: {}", out.stderr);
    assert!(lines[0].starts_with("error: "), "{args:?}: {}", out.stderr);
    assert!(lines[0].contains(expected), "{args:?}: expected `{expected}` in: {}", out.stderr);
    assert_eq!(out.stdout, "", "{args:?}");
    assert_eq!(listing(dir), before, "{args:?}: something was written");
    out
}

/// A scenario file whose world is the map file `map`.
fn scenario_on(map: &str) -> String {
    format!(
        "name = \"on-map\"\n[world]\nmap = {{ kind = \"file\", file = \"{map}\" }}\n\
         base = {{ position = [1.0, 1.0], radius = 0.5 }}\nstart = {{ position = [1.0, 1.0], radius = 0.5 }}\n"
    )
}

fn mkfifo(path: &Path) {
    let c = std::ffi::CString::new(path.to_str().unwrap()).unwrap();
    // SAFETY: a valid NUL-terminated path.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o600) }, 0);
}

#[test]
fn dev_zero_is_refused_by_type_directly_through_a_symlink_and_from_yaml() {
    // Was: read until the memory cap, 4.1 GB in 3–7 s, then "out of memory".
    let d = Scratch::new("hostile-zero");
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.toml")).unwrap();
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.png")).unwrap();
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.map")).unwrap();
    std::fs::write(
        d.join("map.yaml"),
        "image: /dev/zero\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.2\n",
    )
    .unwrap();
    std::fs::write(d.join("s.toml"), scenario_on("map.yaml")).unwrap();
    let device = "is a character device, not a regular file";
    refused(&d.0, &["run", "--scenario", "/dev/zero"], device);
    refused(&d.0, &["run", "--scenario", "zero.toml"], device);
    refused(&d.0, &["serve", "--scenario", "zero.toml"], device);
    refused(&d.0, &["run", "--map", "zero.png"], device);
    refused(&d.0, &["run", "--map", "zero.map"], device);
    refused(&d.0, &["map", "info", "zero.png"], device);
    refused(&d.0, &["run", "--map", "map.yaml"], device);
    refused(&d.0, &["run", "--scenario", "s.toml"], device);
    refused(&d.0, &["run", "--map", "map.yaml", "--map-image", "/dev/zero"], device);
}

#[test]
fn fifos_are_refused_without_waiting_for_a_writer() {
    // Was: a scenario path that is a FIFO hung for ever.
    let d = Scratch::new("hostile-fifo");
    mkfifo(&d.join("pipe.toml"));
    mkfifo(&d.join("pipe.pgm"));
    let fifo = "is a FIFO (named pipe), not a regular file";
    refused(&d.0, &["run", "--scenario", "pipe.toml"], fifo);
    refused(&d.0, &["run", "--map", "pipe.pgm"], fifo);
    refused(&d.0, &["map", "info", "pipe.pgm"], fifo);
    std::fs::create_dir(d.join("folder.toml")).unwrap();
    refused(&d.0, &["run", "--scenario", "folder.toml"], "is a folder, not a regular file");
}

#[test]
fn files_above_the_size_caps_are_refused_before_reading() {
    // Sparse files: their size is declared, not stored.
    let d = Scratch::new("hostile-size");
    let big = std::fs::File::create(d.join("big.toml")).unwrap();
    big.set_len((16 << 20) + 1).unwrap();
    let huge = std::fs::File::create(d.join("huge.map")).unwrap();
    huge.set_len((1 << 30) + 1).unwrap();
    refused(&d.0, &["run", "--scenario", "big.toml"], "is 16777217 bytes, above the limit of 16777216 bytes");
    refused(&d.0, &["run", "--map", "huge.map"], "is 1073741825 bytes, above the limit of 1073741824 bytes");
}

/// A 16384 × 16384 all-white greyscale PNG (about 300 KB), inside the 2^28-cell limit.
fn white_png(path: &Path) {
    use image::ImageEncoder;
    let pixels = vec![255u8; 16_384 * 16_384];
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let encoder = image::codecs::png::PngEncoder::new_with_quality(
        file,
        image::codecs::png::CompressionType::Best,
        image::codecs::png::FilterType::NoFilter,
    );
    encoder.write_image(&pixels, 16_384, 16_384, image::ExtendedColorType::L8).unwrap();
}

#[test]
fn a_small_png_of_a_huge_map_is_refused_from_its_header() {
    // Was: 3.6 GB in 16 s for `run --map`; `map info` 1.5 GB and not done after 20 s.
    let d = Scratch::new("hostile-png");
    white_png(&d.join("white.png"));
    assert!(std::fs::metadata(d.join("white.png")).unwrap().len() < 1 << 20);
    let out = refused(
        &d.0,
        &["run", "--map", "white.png", "--max-memory", "2G"],
        "white.png: loading and placing a scenario on 16384 × 16384 cells needs about 8.9 GB",
    );
    assert!(out.stderr.contains("the memory budget is 2.1 GB (--max-memory)"), "{}", out.stderr);
    // Below the decoding's own need (2^28 pixels and the grid), the decoding is what is named.
    refused(
        &d.0,
        &["run", "--map", "white.png", "--max-memory", "500M"],
        "white.png: decoding 16384 × 16384 pixels needs about 537 MB; the memory budget is 524 MB (--max-memory)",
    );
    refused(&d.0, &["map", "info", "white.png", "--max-memory", "1G"], "describing a map of 16384 × 16384 cells needs");
    // The same through a scenario file that names it.
    std::fs::write(d.join("s.toml"), scenario_on("white.png")).unwrap();
    refused(&d.0, &["run", "--scenario", "s.toml", "--max-memory", "2G"], "16384 × 16384 cells needs about 8.9 GB");
}

#[test]
fn extractor_tiles_beyond_2_pow_28_cells_are_refused() {
    // Was: `tiles_x = 256, tiles_y = 256` (allowed by docs/SCENARIOS.md) and
    // `--set world.map.tiles_x=65536` took over 4.2 GB after 20 s, still growing.
    let d = Scratch::new("hostile-tiles");
    let limit = "tiles; at most 16,777 (2^28 cells)";
    refused(&d.0, &["run", "--set", "world.map.tiles_x=65536"], limit);
    refused(&d.0, &["run", "--set", "world.map.tiles_x=256", "--set", "world.map.tiles_y=256"], limit);
    let text = scenario_on("x")
        .replace(r#"{ kind = "file", file = "x" }"#, r#"{ kind = "extractor", tiles_x = 256, tiles_y = 256 }"#);
    std::fs::write(d.join("t.toml"), text).unwrap();
    refused(&d.0, &["run", "--scenario", "t.toml"], limit);
    // Inside the cell limit, the memory estimate still applies.
    refused(
        &d.0,
        &["run", "--set", "world.map.tiles_x=16777", "--max-memory", "1G"],
        "the simulation (2684320 × 100 cells",
    );
}

#[test]
fn huge_run_counts_are_refused_by_their_memory() {
    // Was: abort, exit 134, "memory allocation of 88000000000000 bytes failed" and a backtrace.
    let d = Scratch::new("hostile-runs");
    refused(
        &d.0,
        &["experiment", "corridor", "--runs", "1000000000000"],
        "1000000000000 runs per arm would take about",
    );
    refused(&d.0, &["experiment", "alpha", "--runs", "18446744073709551615"], "of memory, above");
}

#[test]
fn thread_counts_far_above_the_cores_are_refused() {
    // Was: 1,786+ threads, still running at 120 s.
    let d = Scratch::new("hostile-threads");
    refused(&d.0, &["experiment", "corridor", "--threads", "100000"], "--threads 100000: at most");
}

#[test]
fn robots_that_cannot_fit_are_refused_before_placement() {
    // Was: over 20 s before "room for only 189" (10^6 robots: 8.7 s).
    let d = Scratch::new("hostile-robots");
    for count in ["5000000", "1000000", "16777216"] {
        // --max-memory above the test's own 100 MB limit: the start area's room is what refuses.
        let out = refused(&d.0, &["--max-memory", "8G", "run", "--robots", count], "has room for at most");
        assert!(out.stderr.contains(&format!("not {count};")), "{}", out.stderr);
    }
    refused(&d.0, &["run", "--robots", "16777217"], "robots.count = 16777217 is out of range");
}

#[test]
fn tiny_neighbour_cells_are_refused_by_their_memory() {
    // A signal range of 0.001 makes the neighbour grid 1.6e10 cells: refused from the estimate.
    let d = Scratch::new("hostile-grid");
    let args = [
        "run",
        "--set",
        "robots.radius=0.0001",
        "--set",
        "robots.speed=0.0001",
        "--set",
        "robots.signal_range=0.001",
        "--set",
        "robots.perception_range=0.001",
    ];
    refused(&d.0, &args, "would take about");
}

#[test]
fn runs_longer_than_max_time_are_refused_and_warned_about_without_it() {
    // Was: `--steps 1000000000000` accepted silently, about 145 days, no progress.
    let d = Scratch::new("hostile-steps");
    let out = refused(
        &d.0,
        &["run", "--steps", "1000000000000", "--max-time", "1h", "--out", "o", "--gif", "o/g.gif"],
        "the run of 1000000000000 steps would take about",
    );
    assert!(out.stderr.contains("above --max-time 60 minutes"), "{}", out.stderr);
    let args = ["experiment", "corridor", "--runs", "1000000", "--max-time", "10s", "--max-memory", "100G"];
    let out = refused(&d.0, &args, "1000000 runs per arm would take about");
    assert!(out.stderr.contains("(from 2 runs per arm, on"), "{}", out.stderr);
    // Without --max-time: a warning with the estimate, early; the run goes on (stopped here).
    let running = common::child::spawn(&d.0, &["run", "--steps", "1000000000000"], &[]);
    std::thread::sleep(std::time::Duration::from_secs(3));
    running.signal(libc::SIGTERM);
    let out = running.wait(std::time::Duration::from_secs(60));
    let warning = out.stderr.lines().next().unwrap_or_default();
    assert!(warning.starts_with("warning: the run of 1000000000000 steps will take about"), "{}", out.stderr);
    assert!(warning.contains("days") || warning.contains("years"), "{warning}");
    assert_eq!(out.code, Some(143), "{out:?}");
}

#[test]
fn bad_limits_are_one_line() {
    let d = Scratch::new("hostile-limits");
    refused(&d.0, &["run", "--max-memory", "lots"], "--max-memory lots: expected a size");
    refused(&d.0, &["run", "--max-time=-3s"], "--max-time -3s: expected a duration");
    refused(&d.0, &["run", "--max-memory", "1K"], "would take about");
}
