//! Worlds from files through the binary: real maps run with no overlap, `map info` reports what
//! was read, and every bad file gets one exact line, exit code 2, and nothing written.

use std::path::Path;

use assert_cmd::Command;

fn altruist() -> Command {
    Command::cargo_bin("altruist").unwrap()
}

fn data(path: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/maps").join(path).to_string_lossy().into_owned()
}

#[test]
fn real_maps_run_with_sensible_defaults_and_no_overlap() {
    for map in ["ros/depot.yaml", "ros/tb3_sandbox.yaml", "movingai/arena.map", "movingai/room-32-32-4.map"] {
        let o = altruist()
            .args(["run", "--json", "--steps", "300", "--robots", "20", "--map", &data(map)])
            .output()
            .unwrap();
        assert!(o.status.success(), "{map}: {}", String::from_utf8_lossy(&o.stderr));
        let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(v["overlaps"].as_u64(), Some(0), "{map}");
        assert_eq!(v["robots"].as_u64(), Some(20), "{map}");
        assert_eq!(v["steps"].as_u64(), Some(300), "{map}");
    }
}

#[test]
fn map_info_reports_sizes_and_counts() {
    // Counts computed independently from the PGM bytes (see crates/maps/tests/golden.rs).
    let o = altruist().args(["map", "info", &data("ros/depot.yaml")]).output().unwrap();
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("604 x 307 cells, 30.2 x 15.35 m (0.05 m per cell)"), "{text}");
    assert!(text.contains("179481 free"), "{text}");
    assert!(text.contains("5947 obstacle"), "{text}");
    assert!(text.contains("the largest has 174677 cells"), "{text}");
}

#[test]
fn bad_files_get_one_exact_line_and_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let write = |name: &str, bytes: &[u8]| {
        std::fs::write(d.join(name), bytes).unwrap();
        d.join(name).to_string_lossy().into_owned()
    };
    write("trunc.pgm", b"P5\n10 10\n255\nabc");
    let trunc = write(
        "trunc.yaml",
        b"image: trunc.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
    );
    let nokey = write(
        "nokey.yaml",
        b"image: trunc.pgm\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
    );
    let full = write("full.map", b"type octile\nheight 2\nwidth 3\nmap\n@@@\n@@@\n");
    let short = write("short.map", b"type octile\nheight 2\nwidth 3\nmap\n...\n..\n");
    let unknown_char = write("char.map", b"type octile\nheight 1\nwidth 3\nmap\n.x.\n");
    let header = write("header.map", b"type hexagonal\nheight 1\nwidth 3\nmap\n...\n");
    let mut walled = altruist_sim::Scenario::builtin("extractor").unwrap();
    walled.world.map = altruist_sim::MapSpec::Ascii { rows: vec!["....#.....".into(); 3], cell_size: 1.0 };
    walled.world.base = altruist_sim::BaseSpec { position: [1.5, 1.5], radius: 1.0 };
    walled.world.mines = vec![altruist_sim::MineSpec { position: [8.5, 1.5], radius: 0.5, volume: 5.0, max_rate: 1.0 }];
    walled.world.start = altruist_sim::StartSpec { position: [1.5, 1.5], radius: 1.4, positions: Vec::new() };
    walled.robots.count = 2;
    let walled = write("walled.toml", walled.to_toml_string().as_bytes());
    let missing = d.join("missing.yaml").to_string_lossy().into_owned();
    let cases: Vec<(Vec<String>, String)> = vec![
        (
            vec!["--map".into(), missing.clone()],
            format!("error: {missing}: cannot read file: No such file or directory (os error 2)"),
        ),
        (
            vec!["--map".into(), trunc],
            format!(
                "error: {}: truncated PGM: expected 100 bytes of pixel data, found 3",
                d.join("trunc.pgm").display()
            ),
        ),
        (vec!["--map".into(), nokey.clone()], format!("error: {nokey}: missing required key `resolution`")),
        (vec!["--map".into(), full.clone()], format!("error: {full}: the map has no free cell")),
        (vec!["--map".into(), short.clone()], format!("error: {short}:6:3: row 2 has 2 cells, expected 3")),
        (
            vec!["--map".into(), unknown_char.clone()],
            format!(
                "error: {unknown_char}:5:2: unknown map character 'x': expected `.`, `G`, `S` (passable) or `@`, `O`, `T`, `W` (blocked)"
            ),
        ),
        (vec!["--map".into(), header.clone()], format!("error: {header}:1:")),
        (vec!["--scenario".into(), walled.clone()], format!("error: {walled}:")),
    ];
    let out = d.join("out");
    for (args, expected) in cases {
        let o = altruist().arg("run").args(&args).arg("--out").arg(&out).output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.starts_with(&expected), "{args:?}:\n got  {stderr}\n want {expected}");
        assert!(!out.exists(), "{args:?}: nothing written");
    }
    // The walled-off base says so.
    let o = altruist().args(["run", "--scenario", &walled]).output().unwrap();
    assert!(String::from_utf8_lossy(&o.stderr).contains("walled off"), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Regression: a palette PNG whose transparency outnumbers its palette (found by fuzzing) made
/// the png crate panic; through the binary it is one line and exit code 2.
#[test]
fn a_png_that_panics_the_decoder_is_one_line_of_error() {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("crates/maps/tests/regression-png-trns-panic.png");
    let o = altruist().args(["run", "--map"]).arg(&file).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("the PLTE chunk holds 14 bytes"), "{stderr}");
}
