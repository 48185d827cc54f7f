//! ORCA beside the paper's robots, through the binary: the corridor's JSON has a fifth type `orca`
//! with the fields of the others, the deadlock's JSON has the ORCA arms for both situations, and
//! `experiment orca` compares the extractor's delivered volume.

use assert_cmd::Command;
use serde_json::Value;

fn experiment_json(args: &[&str]) -> Value {
    let dir = tempfile::tempdir().unwrap();
    let o = Command::cargo_bin("altruist")
        .unwrap()
        .current_dir(dir.path())
        .arg("experiment")
        .args(args)
        .args(["--json", "--out", "out"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).unwrap()
}

#[test]
fn corridor_json_has_orca_beside_the_four_paper_types() {
    let v = experiment_json(&["corridor", "--runs", "20"]);
    let types = v["types"].as_array().unwrap();
    assert_eq!(types.len(), 5);
    let orca = &types[4];
    assert_eq!(orca["name"], "orca");
    let features = &orca["features"];
    for f in ["sliding", "signals", "altruism_goal", "repulsion"] {
        assert_eq!(features[f], false, "pure ORCA has none of the paper's mechanisms: {f}");
    }
    assert_eq!(orca["runs"], 20);
    assert_eq!(orca["overlaps"], 0);
    assert_eq!(orca["paper_improvement_pct"], Value::Null);
    // The same fields as the paper's types, with values: times within the horizon, an interval
    // around the mean, an improvement over random with its interval.
    let keys = |t: &Value| t.as_object().unwrap().keys().cloned().collect::<Vec<_>>();
    assert_eq!(keys(orca), keys(&types[3]));
    let (mean, lo, hi) =
        (orca["mean"].as_f64().unwrap(), orca["ci95_low"].as_f64().unwrap(), orca["ci95_high"].as_f64().unwrap());
    assert!(lo <= mean && mean <= hi && mean > 0.0 && orca["max"].as_f64().unwrap() <= 3000.0, "{orca}");
    assert!(orca["improvement_pct"].is_f64() && orca["improvement_ci95_low"].is_f64(), "{orca}");
    assert!(orca["welch_p_vs_previous"].is_f64(), "{orca}");
}

#[test]
fn deadlock_json_has_the_orca_arms_for_both_situations() {
    let v = experiment_json(&["deadlock", "--runs", "2"]);
    let arms: Vec<(String, String)> = v["arms"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| (a["situation"].as_str().unwrap().to_owned(), a["arm"].as_str().unwrap().to_owned()))
        .collect();
    for situation in ["head-on", "chain"] {
        for arm in ["no-signals", "signals", "orca", "orca-signals"] {
            assert!(arms.contains(&(situation.to_owned(), arm.to_owned())), "{situation} {arm} in {arms:?}");
        }
    }
    for a in v["arms"].as_array().unwrap() {
        assert_eq!(a["overlaps"], 0, "{a}");
        assert!(a["deadlocked_at_horizon"].is_object() && a["release_time"].is_object(), "{a}");
    }
    let hybrid = v["arms"].as_array().unwrap().iter().find(|a| a["arm"] == "orca-signals").unwrap();
    assert_eq!(hybrid["features"]["sliding"], false);
    assert_eq!(hybrid["features"]["signals"], true);
}

#[test]
fn experiment_orca_compares_delivered_volume() {
    let v = experiment_json(&["orca", "--runs", "2"]);
    let arms = v["arms"].as_array().unwrap();
    assert_eq!(arms.len(), 13, "paper, orca, and the hybrid at 11 values of α");
    assert_eq!((arms[0]["arm"].as_str(), arms[0]["orca"].as_bool()), (Some("paper"), Some(false)));
    assert_eq!((arms[1]["arm"].as_str(), arms[1]["orca"].as_bool()), (Some("orca"), Some(true)));
    let alphas: Vec<f64> = arms[2..].iter().map(|a| a["alpha"].as_f64().unwrap()).collect();
    assert_eq!(alphas, (0..=10).map(|k| k as f64 / 10.0).collect::<Vec<_>>());
    for a in arms {
        assert_eq!(a["overlaps"], 0, "{a}");
        assert_eq!(a["runs"], 2);
        assert!(a["delivered"]["mean"].as_f64().unwrap() >= 0.0, "{a}");
    }
    assert_eq!(v["orca"]["neighbour_count"], 10);
}
