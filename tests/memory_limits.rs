//! The memory budget from the process's real limit, through the binary: under an address-space
//! limit of 2 GiB (`prlimit --as`, util-linux) and under a cgroup with a small `memory.max`, work
//! that would not fit is refused with exit code 2 and a line naming the limit; nothing aborts
//! (exit 134) or is killed.

use std::path::Path;
use std::process::{Command, Output};

const TWO_GIB: &str = "--as=2147483648";

fn altruist_path() -> std::path::PathBuf {
    assert_cmd::cargo::cargo_bin("altruist")
}

/// Whether `prlimit` runs here. Where it must (`ALTRUIST_REQUIRE_PRLIMIT` set, as on CI), its
/// absence fails the test; elsewhere the caller skips with the printed reason.
fn have_prlimit() -> bool {
    let found = Command::new("prlimit").arg("--version").output().is_ok_and(|o| o.status.success());
    if !found && std::env::var_os("ALTRUIST_REQUIRE_PRLIMIT").is_some() {
        panic!("prlimit (util-linux) is not installed, and ALTRUIST_REQUIRE_PRLIMIT says it must be");
    }
    found
}

/// A PNG of nothing but a header saying `w × h` 8-bit grey pixels: 33 bytes, whose decoding
/// would take `w × h` bytes and the grid as many again.
fn png_header_only(path: &Path, w: u32, h: u32) {
    let mut png = b"\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR".to_vec();
    png.extend_from_slice(&w.to_be_bytes());
    png.extend_from_slice(&h.to_be_bytes());
    png.extend_from_slice(&[8, 0, 0, 0, 0, 0, 0, 0, 0]);
    std::fs::write(path, png).unwrap();
}

/// Exit 2 and one line on stderr; the line.
fn one_line_refusal(out: &Output, what: &str) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{what}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{what}: one line expected: {err}");
    err
}

#[test]
fn a_huge_png_is_refused_before_it_is_decoded_naming_the_need_and_the_budget() {
    let dir = tempfile::tempdir().unwrap();
    png_header_only(&dir.path().join("huge.png"), 16384, 16384);
    let out = Command::new(altruist_path())
        .args(["run", "--map", "huge.png", "--steps", "1", "--max-memory", "64MiB"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    let err = one_line_refusal(&out, "--max-memory 64MiB");
    // 2^28 pixels of 1 byte, the grid's byte a cell and the 33-byte file: 536,870,945 bytes.
    assert_eq!(
        err.trim_end(),
        "error: huge.png: decoding 16384 × 16384 pixels needs about 537 MB; the memory budget is 67 MB (--max-memory)"
    );

    if !have_prlimit() {
        eprintln!("skipped the part under prlimit: prlimit (util-linux) is not installed");
        return;
    }
    // Without --max-memory, under 2 GiB of address space: the budget is the limit's, and the
    // refusal names it; no abort (134).
    let out = under_2_gib(&["run", "--map", "huge.png", "--steps", "1"], dir.path());
    let err = one_line_refusal(&out, "under prlimit --as");
    assert!(err.contains("16384 × 16384") && err.contains("needs about "), "{err}");
    assert!(err.contains("the memory budget is ") && err.contains("the address-space limit (RLIMIT_AS"), "{err}");
}

fn under_2_gib(args: &[&str], dir: &Path) -> Output {
    Command::new("prlimit").arg(TWO_GIB).arg(altruist_path()).args(args).current_dir(dir).output().unwrap()
}

/// A PNG of `w × h` white pixels (8-bit grey), small on disk, huge decoded.
fn white_png(path: &Path, w: u32, h: u32) {
    let file = std::fs::File::create(path).unwrap();
    let encoder = image::codecs::png::PngEncoder::new(std::io::BufWriter::new(file));
    let row = vec![255u8; w as usize];
    let mut all = Vec::with_capacity((w * h) as usize);
    for _ in 0..h {
        all.extend_from_slice(&row);
    }
    use image::ImageEncoder;
    encoder.write_image(&all, w, h, image::ExtendedColorType::L8).unwrap();
}

/// Exit 0, or exit 2 with one line naming the limit; never a signal or an abort.
fn ran_or_refused(out: &Output, what: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    match out.status.code() {
        Some(0) => {}
        Some(2) => assert!(
            err.contains("address-space limit") || err.contains("above the limit of") || err.contains("budget"),
            "{what}: exit 2 without naming the limit: {err}"
        ),
        other => panic!("{what}: exit {other:?} (134 is an abort, None a kill): {err}"),
    }
}

#[test]
fn under_an_address_space_limit_nothing_aborts() {
    if !have_prlimit() {
        eprintln!("skipped: prlimit (util-linux) is not installed");
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    white_png(&dir.path().join("white.png"), 16384, 16384);
    let out = under_2_gib(&["run", "--map", "white.png", "--steps", "1"], dir.path());
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    ran_or_refused(&out, "the 16384 × 16384 PNG");

    let out = under_2_gib(
        &["run", "--steps", "1", "--set", "world.map.tiles_x=100", "--set", "world.map.tiles_y=100"],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("the address-space limit (RLIMIT_AS, ulimit -v) of 2.1 GB"), "{err}");

    // 512 × 512 tiles is above the scenario's own limit: refused before any estimate.
    let out = under_2_gib(
        &["run", "--steps", "1", "--set", "world.map.tiles_y=512", "--set", "world.map.tiles_x=512"],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("512 × 512 = 262,144 tiles; at most 16,777"));

    for args in [
        &["experiment", "corridor", "--runs", "1000000000000"][..],
        &["sweep", "--runs", "1000000000000", "--out", "sw"][..],
    ] {
        let out = under_2_gib(args, dir.path());
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    }
    let out = under_2_gib(&["experiment", "corridor", "--runs", "1000000000000"], dir.path());
    assert!(String::from_utf8_lossy(&out.stderr).contains("address-space limit"));
}

#[test]
fn max_memory_still_overrides_the_default() {
    let out = Command::new(altruist_path()).args(["--max-memory", "10K", "run", "--steps", "1"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("above --max-memory 10 KB"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn under_a_small_cgroup_the_budget_is_the_cgroup_s() {
    // Needs a writable cgroup v2 tree with the memory controller (root in a container that
    // delegates it, or a systemd user slice); skipped with the reason elsewhere.
    let own = std::fs::read_to_string("/proc/self/cgroup").unwrap_or_default();
    let Some(rel) = own.lines().find_map(|l| l.strip_prefix("0::")) else {
        eprintln!("skipped: no cgroup v2 line in /proc/self/cgroup");
        return;
    };
    let root = Path::new("/sys/fs/cgroup");
    let parent = root.join(rel.trim_start_matches('/'));
    let controllers = std::fs::read_to_string(parent.join("cgroup.controllers")).unwrap_or_default();
    if !controllers.split_whitespace().any(|c| c == "memory") {
        eprintln!("skipped: the memory controller is not available in {}", parent.display());
        return;
    }
    let group = parent.join(format!("altruist-test-{}", std::process::id()));
    if let Err(e) = std::fs::create_dir(&group) {
        eprintln!("skipped: cannot create a cgroup in {}: {e}", parent.display());
        return;
    }
    let cleanup = scopeguard(group.clone());
    if let Err(e) = std::fs::write(group.join("memory.max"), "300000000") {
        eprintln!("skipped: cannot set memory.max: {e}");
        return;
    }
    // The child moves itself into the cgroup, then runs altruist.
    let script = format!(
        "echo $$ > {}/cgroup.procs && exec {} run --steps 1 --set world.map.tiles_x=40 --set world.map.tiles_y=40",
        group.display(),
        altruist_path().display()
    );
    let out = Command::new("sh").arg("-c").arg(&script).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    if err.contains("cgroup.procs") {
        eprintln!("skipped: cannot move a process into the cgroup: {err}");
        return;
    }
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("memory limit of cgroup"), "{err}");
    drop(cleanup);
}

/// Removes the cgroup when dropped (after its processes ended).
fn scopeguard(dir: std::path::PathBuf) -> impl Drop {
    struct Guard(std::path::PathBuf);
    impl Drop for Guard {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir(&self.0);
        }
    }
    Guard(dir)
}
