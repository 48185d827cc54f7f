//! The command line, through the binary: the main job, `run --json`, `scenario list/show`, and
//! bad input (one line, exit code 2, nothing written).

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

/// The JSON without its timing group, which measures the machine, not the run.
fn without_timing(mut v: Value) -> Value {
    let o = v.as_object_mut().unwrap();
    o.remove("timing");
    v
}

#[test]
fn run_json_has_the_promised_fields_and_delivers_without_overlaps() {
    let v = run_json(&[]);
    for key in [
        "scenario",
        "seed",
        "steps",
        "robots",
        "alpha",
        "extracted",
        "delivered",
        "carried",
        "mine_volume_left",
        "overlaps",
        "provenance",
        "timing",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["scenario"], "extractor");
    assert_eq!((v["seed"].as_u64(), v["steps"].as_u64(), v["robots"].as_u64()), (Some(1), Some(2000), Some(50)));
    assert!((v["alpha"].as_f64().unwrap() - 0.7).abs() < 1e-6);
    assert!(v["delivered"].as_f64().unwrap() > 0.0);
    assert_eq!(v["overlaps"].as_u64(), Some(0));
    let (e, d, c) =
        (v["extracted"].as_f64().unwrap(), v["delivered"].as_f64().unwrap(), v["carried"].as_f64().unwrap());
    assert!((e - d - c).abs() < 1e-3, "material conserved: {e} = {d} + {c}");
}

#[test]
fn same_seed_same_json_other_seed_other_json() {
    let a = without_timing(run_json(&["--steps", "400", "--seed", "7"]));
    let b = without_timing(run_json(&["--steps", "400", "--seed", "7"]));
    assert_eq!(a.to_string(), b.to_string());
    let serial = without_timing(run_json(&["--steps", "400", "--seed", "7", "--serial"]));
    assert_eq!(a.to_string(), serial.to_string());
    let c = without_timing(run_json(&["--steps", "400", "--seed", "8"]));
    assert_ne!(a.to_string(), c.to_string());
}

#[test]
fn overrides_reach_the_run() {
    let v = run_json(&["--steps", "50", "--robots", "12", "--alpha", "0.25", "--set", "model.k_altruism=3"]);
    assert_eq!(v["robots"].as_u64(), Some(12));
    assert!((v["alpha"].as_f64().unwrap() - 0.25).abs() < 1e-6);
}

#[test]
fn main_job_writes_summary_json() {
    let dir = tempfile::tempdir().unwrap();
    let out = altruist().current_dir(dir.path()).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("scenario `extractor`, 50 robots, α = 0.7, seed 1, 2000 steps"), "{text}");
    let summary: Value =
        serde_json::from_slice(&std::fs::read(dir.path().join("altruist-out/summary.json")).unwrap()).unwrap();
    assert!(summary["delivered"].as_f64().unwrap() > 0.0);
    assert_eq!(summary["overlaps"].as_u64(), Some(0));
}

#[test]
fn scenario_show_round_trips_through_run() {
    for name in ["extractor", "corridor", "extractor-large"] {
        let shown = altruist().args(["scenario", "show", name]).output().unwrap();
        assert!(shown.status.success());
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join(format!("{name}.toml"));
        std::fs::write(&file, &shown.stdout).unwrap();
        // Everything but what the scenario was given as: the resolved scenarios are the same too.
        let source = |mut v: Value| {
            let given = v["provenance"].as_object_mut().unwrap().remove("scenario_source").unwrap();
            (v, given)
        };
        let (a, given_a) = source(without_timing(run_json(&[
            "--scenario",
            file.to_str().unwrap(),
            "--steps",
            "30",
            "--robots",
            "20",
        ])));
        let (b, given_b) = source(without_timing(run_json(&["--scenario", name, "--steps", "30", "--robots", "20"])));
        assert_eq!(a.to_string(), b.to_string(), "{name}: the shown TOML is the scenario");
        assert_eq!((given_a.as_str(), given_b.as_str()), (file.to_str(), Some(name)));
    }
    let list = altruist().args(["scenario", "list"]).output().unwrap();
    let text = String::from_utf8_lossy(&list.stdout);
    assert!(text.contains("extractor") && text.contains("corridor"), "{text}");
}

/// Each bad input: its exact one-line message, exit code 2, and nothing written to `--out`.
#[test]
fn bad_input_gets_one_line_and_exit_code_2() {
    let dir = tempfile::tempdir().unwrap();
    let bad_toml = dir.path().join("bad.toml");
    std::fs::write(&bad_toml, "name = \"x\"\n[model\nalpha = 0.5\n").unwrap();
    let unknown_key = dir.path().join("unknown.toml");
    let mut text = altruist_sim::Scenario::builtin("extractor").unwrap().to_toml_string();
    text = text.replace("[model]\n", "[model]\nalhpa = 0.5\n");
    std::fs::write(&unknown_key, &text).unwrap();
    let line = text.lines().position(|l| l.starts_with("alhpa")).unwrap() + 1;
    let out = dir.path().join("out");
    let out_arg = out.to_str().unwrap().to_string();
    let cases: Vec<(Vec<String>, String)> = vec![
        (
            vec!["run".into(), "--scenario".into(), "nowhere".into()],
            "error: unknown scenario `nowhere`: expected one of extractor, corridor, extractor-large or a .toml file"
                .into(),
        ),
        (vec!["run".into(), "--alpha".into(), "1.5".into()], "error: --alpha 1.5: expected 0 ≤ α ≤ 1".into()),
        (vec!["run".into(), "--alpha".into(), "-0.1".into()], "error: --alpha -0.1: expected 0 ≤ α ≤ 1".into()),
        (
            vec!["run".into(), "--robots".into(), "0".into()],
            "error: --robots 0: expected a number of robots ≥ 1".into(),
        ),
        (vec!["run".into(), "--steps".into(), "0".into()], "error: --steps 0: expected a number of steps ≥ 1".into()),
        (
            vec!["run".into(), "--set".into(), "model.alhpa=0.3".into()],
            "error: --set `model.alhpa=0.3`: unknown parameter `model.alhpa`".into(),
        ),
        (
            vec!["run".into(), "--set".into(), "robots.count=0".into()],
            "error: --set `robots.count=0`: robots.count = 0 is out of range: allowed ≥ 1".into(),
        ),
        (
            vec!["run".into(), "--set".into(), "model.alpha".into()],
            "error: --set `model.alpha`: expected KEY=VALUE, e.g. robots.signal_range=4".into(),
        ),
        (
            vec!["run".into(), "--scenario".into(), bad_toml.to_str().unwrap().into()],
            format!("error: {}:2:7: unclosed table, expected `]`", bad_toml.display()),
        ),
        (
            vec!["run".into(), "--scenario".into(), unknown_key.to_str().unwrap().into()],
            format!("error: {}:{line}:1: unknown field `alhpa`", unknown_key.display()),
        ),
        (
            vec!["run".into(), "--scenario".into(), "missing.toml".into()],
            "error: missing.toml: cannot read scenario file: No such file or directory (os error 2)".into(),
        ),
        (
            vec!["scenario".into(), "show".into(), "nope".into()],
            "error: unknown scenario `nope`: expected one of extractor, corridor, extractor-large".into(),
        ),
    ];
    for (args, expected) in cases {
        let mut full = args.clone();
        full.extend(["--out".to_string(), out_arg.clone()]);
        let is_run = args[0] == "run";
        let o = altruist().args(if is_run { &full } else { &args }).output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{args:?}: one line: {stderr}");
        let first = stderr.lines().next().unwrap_or("");
        assert!(first.starts_with(&expected), "{args:?}:\n got  {first}\n want {expected}");
        assert!(!stderr.contains("panicked") && !stderr.contains("backtrace"));
        assert!(!out.exists(), "{args:?}: nothing written");
    }
}

#[test]
fn experiment_writes_runs_summary_and_chart_and_ignores_thread_count() {
    let dir = tempfile::tempdir().unwrap();
    let run = |threads: &str, out: &str| {
        let o = altruist()
            .current_dir(dir.path())
            .args(["experiment", "corridor", "--runs", "6", "--threads", threads, "--out", out])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(dir.path().join(out).join("summary.json")).unwrap()
    };
    let one = run("1", "one");
    let two = run("2", "two");
    assert_eq!(one, two, "summary.json does not depend on --threads");
    let summary: Value = serde_json::from_str(&one).unwrap();
    let types: Vec<&str> = summary["types"].as_array().unwrap().iter().map(|t| t["name"].as_str().unwrap()).collect();
    assert_eq!(types, ["random", "sliding", "altruism-goal", "repulsion", "orca"]);
    let csv = std::fs::read_to_string(dir.path().join("one/runs.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 5 * 6, "a header and one row per run");
    let png = image::open(dir.path().join("one/corridor.png")).unwrap();
    assert!(png.width() > 100 && png.height() > 100);
}

#[test]
fn experiment_bad_input_is_refused() {
    for (args, expected) in [
        (
            vec!["experiment", "nope"],
            "error: unknown experiment `nope`: expected one of corridor, deadlock, recruitment, alpha, orca, extractor, network",
        ),
        (vec!["experiment", "corridor", "--runs", "0"], "error: --runs 0: expected at least 2 runs"),
        (vec!["experiment", "corridor", "--threads", "0"], "error: --threads 0: expected at least 1 thread"),
    ] {
        let o = altruist().args(&args).output().unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.trim_end(), expected);
    }
}

#[test]
fn sort_every_changes_no_result_with_repulsion_on() {
    // The re-sort of the robots in memory is speed only: 0 (never), 1 and 16 give the same run.
    let run = |every: &str| {
        let out = Command::cargo_bin("altruist")
            .unwrap()
            .args(["run", "--steps", "400", "--json", "--set", "features.repulsion=true", "--sort-every", every])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let mut v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        v.as_object_mut().unwrap().remove("timing");
        v
    };
    let never = run("0");
    assert!(never["delivered"].is_number() || never.get("metrics").is_some(), "{never}");
    assert_eq!(run("1"), never);
    assert_eq!(run("16"), never);
}
