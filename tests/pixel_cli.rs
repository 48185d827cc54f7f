//! The pixel world through the binary: `--physics pixel|continuous` on `run` and `experiment`,
//! the same as `--set world.physics=...`; the corridor on pixels reaches the mine.

use assert_cmd::Command;
use serde_json::Value;

fn altruist() -> Command {
    Command::cargo_bin("altruist").unwrap()
}

fn json(args: &[&str]) -> Value {
    let out = altruist().args(args).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The run's results: the JSON without its timing and provenance.
fn results(mut v: Value) -> Value {
    let o = v.as_object_mut().unwrap();
    o.remove("timing");
    o.remove("provenance");
    v
}

#[test]
fn the_corridor_on_pixels_reaches_the_mine() {
    let v = json(&["run", "-s", "corridor", "--physics", "pixel", "--steps", "400", "--json"]);
    assert_eq!(v["provenance"]["scenario"]["world"]["physics"], "pixel");
    assert_eq!(v["provenance"]["scenario"]["world"]["pixel_speed"], "probabilistic");
    assert_eq!(v["provenance"]["scenario"]["world"]["pixel_moves"], "synchronous");
    assert_eq!(v["provenance"]["overrides"], serde_json::json!(["steps=400", "world.physics=pixel"]));
    assert_eq!(v["robots"].as_u64(), Some(30));
    // 73 cells from the start's right end (x = 17) to the mine's disc (x = 90), one cell a step
    // at best.
    let first = v["first_arrival"].as_u64().expect("a robot reached the mine");
    assert!((73..400).contains(&first), "first arrival at {first}");
    assert_eq!(v["overlaps"].as_u64(), Some(0));
    assert!(v["activities"]["load-container"].as_u64().unwrap() + v["activities"]["altruism"].as_u64().unwrap() > 0);
    // The flag is the key.
    let set = json(&["run", "-s", "corridor", "--set", "world.physics=pixel", "--steps", "400", "--json"]);
    assert_eq!(results(v.clone()), results(set));
    // And the continuous physics is another run.
    let discs = json(&["run", "-s", "corridor", "--physics", "continuous", "--steps", "400", "--json"]);
    assert_eq!(discs["provenance"]["scenario"]["world"]["physics"], "continuous");
    assert_ne!(discs["first_arrival"], v["first_arrival"]);
}

#[test]
fn fig_5_on_pixels_delivers_and_a_bad_physics_is_refused() {
    let v = json(&["run", "--physics", "pixel", "--json"]);
    assert_eq!(v["scenario"], "extractor");
    assert_eq!(v["robots"].as_u64(), Some(50));
    assert!(v["delivered"].as_f64().unwrap() > 1.0, "delivered {}", v["delivered"]);
    let (e, d, c) =
        (v["extracted"].as_f64().unwrap(), v["delivered"].as_f64().unwrap(), v["carried"].as_f64().unwrap());
    assert!((e - d - c).abs() < 1e-3, "material conserved: {e} = {d} + {c}");
    let out = altruist().args(["run", "--physics", "hexagons"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("possible values: continuous, pixel"));
    let out = altruist().args(["run", "--set", "world.pixel_speed=sometimes"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn the_corridor_study_runs_on_pixels() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("corridor");
    let v = json(&[
        "experiment",
        "corridor",
        "--physics",
        "pixel",
        "--runs",
        "20",
        "--seed",
        "11",
        "--json",
        "-q",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(v["overrides"], serde_json::json!(["world.physics=pixel"]));
    let types = v["types"].as_array().unwrap();
    let names: Vec<&str> = types.iter().map(|t| t["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["random", "sliding", "altruism-goal", "repulsion", "orca"]);
    for t in types {
        assert_eq!(t["runs"].as_u64(), Some(20));
        assert_eq!(t["timeouts"].as_u64(), Some(0), "{}", t["name"]);
        assert_eq!(t["overlaps"].as_u64(), Some(0));
        assert!(t["mean"].as_f64().unwrap() >= 13.0, "{}: {}", t["name"], t["mean"]);
    }
    // The arms differ from the continuous physics' at the same seed.
    let discs_out = dir.path().join("discs");
    let discs = json(&[
        "experiment",
        "corridor",
        "--physics",
        "continuous",
        "--runs",
        "20",
        "--seed",
        "11",
        "--json",
        "-q",
        "-o",
        discs_out.to_str().unwrap(),
    ]);
    assert_ne!(discs["types"][0]["mean"], types[0]["mean"]);
}
