//! `--robot-type` on `run`, `sweep` and `serve`, and the scenario key `robots.type`, through the
//! binary: ORCA robots are ORCA's (the same numbers as the library's `Orca` simulation), the paper's
//! types set the features, and an unknown type is refused with the list of types.

use altruist_orca::Orca;
use altruist_sim::{ORCA_FEATURES, RobotKind, Scenario};
use assert_cmd::Command;
use serde_json::Value;

fn altruist() -> Command {
    Command::cargo_bin("altruist").unwrap()
}

fn run_json(args: &[&str]) -> Value {
    let out = altruist().arg("run").arg("--json").args(args).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn orca_runs_orca_robots() {
    let v = run_json(&["--robot-type", "orca", "--steps", "300", "--seed", "3", "--robots", "20"]);
    assert_eq!(v["provenance"]["scenario"]["robots"]["type"], "orca");
    assert_eq!(v["provenance"]["scenario"]["features"]["sliding"], false);
    // The same run in the library, with ORCA's behaviour.
    let mut s = Scenario::builtin("extractor").unwrap();
    s.steps = 300;
    s.seed = 3;
    s.set_robot_count(20);
    s.features = ORCA_FEATURES;
    s.robots.robot_type = Some(RobotKind::Orca);
    let mut sim = Orca::simulation(&s).unwrap();
    sim.run(300, &mut ());
    let m = sim.metrics();
    assert_eq!(v["extracted"].as_f64().unwrap(), m.extracted);
    assert_eq!(v["mean_personal"].as_f64().unwrap(), m.mean_personal);
    assert_eq!(v["overlaps"], 0);
    // The paper's robots with the same (all-off) features are another run.
    let paper = run_json(&[
        "--steps",
        "300",
        "--seed",
        "3",
        "--robots",
        "20",
        "--set",
        "features.sliding=false",
        "--set",
        "features.signals=false",
        "--set",
        "features.altruism_goal=false",
        "--set",
        "features.repulsion=false",
    ]);
    assert_ne!(paper["mean_personal"], v["mean_personal"], "ORCA's robots move otherwise than a random walk");
}

#[test]
fn a_paper_type_sets_its_features_and_equals_the_set_key() {
    let flag = run_json(&["--robot-type", "sliding", "--steps", "200"]);
    let features = &flag["provenance"]["scenario"]["features"];
    assert_eq!(
        (&features["sliding"], &features["signals"], &features["altruism_goal"], &features["repulsion"]),
        (&Value::Bool(true), &Value::Bool(false), &Value::Bool(false), &Value::Bool(false))
    );
    let key = run_json(&["--set", "robots.type=sliding", "--steps", "200"]);
    assert_eq!(flag["delivered"], key["delivered"]);
    assert_eq!(flag["mean_personal"], key["mean_personal"]);
    // repulsion is the built-ins' own robots: the same run as no type at all.
    let repulsion = run_json(&["--robot-type", "repulsion", "--steps", "200"]);
    let none = run_json(&["--steps", "200"]);
    assert_eq!(repulsion["mean_personal"], none["mean_personal"]);
    assert!(none["provenance"]["scenario"]["robots"].get("type").is_none(), "no key unless given");
}

#[test]
fn an_unknown_type_exits_2_and_lists_the_types() {
    let out = altruist().args(["run", "--robot-type", "nonsense"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("random, sliding, altruism-goal, repulsion, orca"), "{err}");
    let out = altruist().args(["run", "--set", "robots.type=nonsense"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("unknown robot type `nonsense`: expected one of random, sliding, altruism-goal, repulsion, orca"),
        "{err}"
    );
}

#[test]
fn help_lists_every_type_on_run_sweep_and_serve() {
    for command in ["run", "sweep", "serve"] {
        let out = altruist().args([command, "--help"]).output().unwrap();
        let help = String::from_utf8_lossy(&out.stdout);
        for name in RobotKind::ALL.map(RobotKind::name) {
            assert!(help.contains(&format!("- {name}:")), "{command} --help lacks {name}");
        }
    }
}

#[test]
fn a_sweep_over_types_runs_each() {
    let dir = tempfile::tempdir().unwrap();
    let out = altruist()
        .args(["sweep", "--vary", "robots.type=random,orca", "--runs", "2", "--steps", "150", "--robots", "10"])
        .args(["--measure", "mean_personal", "--out"])
        .arg(dir.path())
        .output();
    let out = out.unwrap();
    // `--robots` is not a sweep flag: the count goes through --set.
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    let out = altruist()
        .args(["sweep", "--vary", "robots.type=random,orca", "--runs", "2", "--steps", "150"])
        .args(["--set", "robots.count=10", "--measure", "mean_personal", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let csv = std::fs::read_to_string(dir.path().join("runs.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 4, "{csv}");
    assert!(rows[0].contains("random") && rows[2].contains("orca"), "{csv}");
    let orca_flag = tempfile::tempdir().unwrap();
    let out = altruist()
        .args(["sweep", "--robot-type", "orca", "--runs", "2", "--steps", "150"])
        .args(["--set", "robots.count=10", "--measure", "mean_personal", "--out"])
        .arg(orca_flag.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let flag_csv = std::fs::read_to_string(orca_flag.path().join("runs.csv")).unwrap();
    let last = |line: &str| line.rsplit(',').next().unwrap().to_string();
    let flag_rows: Vec<&str> = flag_csv.lines().skip(1).collect();
    assert_eq!(last(flag_rows[0]), last(rows[2]), "the flag and the varied key give the same ORCA run");
}

#[test]
fn serve_refuses_orca_with_the_command_that_runs_it() {
    let out = altruist().args(["serve", "--robot-type", "orca", "--port", "0"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("altruist run --robot-type orca"), "{err}");
}

#[test]
fn a_scenario_file_may_name_its_type() {
    let dir = tempfile::tempdir().unwrap();
    let mut s = Scenario::builtin("extractor").unwrap();
    s.steps = 100;
    let text = s.to_toml_string();
    let mut table: toml::Table = toml::from_str(&text).unwrap();
    table.remove("features");
    table["robots"].as_table_mut().unwrap().insert("type".into(), "orca".into());
    let file = dir.path().join("orca.toml");
    std::fs::write(&file, toml::to_string(&table).unwrap()).unwrap();
    let from_file = run_json(&["--scenario", file.to_str().unwrap()]);
    let from_flag = run_json(&["--robot-type", "orca", "--steps", "100"]);
    assert_eq!(from_file["mean_personal"], from_flag["mean_personal"]);
    assert_eq!(from_file["provenance"]["scenario"]["robots"]["type"], "orca");
}
