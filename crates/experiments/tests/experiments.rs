//! The paper's experiments through their public entry point: the seeding rule (same files for any
//! thread count; run `i` depends on `(seed, i)` alone), and every experiment on tiny run counts
//! giving sane values.

use altruist_experiments::experiment::{self, ExperimentError, ExperimentOptions, ExperimentReport};
use altruist_experiments::output::Value;
use altruist_experiments::run_seed;

fn opts(runs: u64, threads: Option<usize>, overrides: &[&str]) -> ExperimentOptions {
    ExperimentOptions {
        runs: Some(runs),
        seed: 7,
        threads,
        overrides: overrides.iter().map(|s| s.to_string()).collect(),
        ..ExperimentOptions::default()
    }
}

fn column(report: &ExperimentReport, name: &str) -> Vec<Value> {
    let j = report.runs.columns().iter().position(|c| c == name).unwrap_or_else(|| panic!("no column {name}"));
    report.runs.rows().iter().map(|r| r[j].clone()).collect()
}

fn json_text(report: &ExperimentReport) -> String {
    serde_json::to_string_pretty(&report.summary).unwrap()
}

#[test]
fn corridor_is_the_same_on_one_and_three_threads() {
    let one = experiment::run("corridor", &opts(6, Some(1), &[])).unwrap();
    let three = experiment::run("corridor", &opts(6, Some(3), &[])).unwrap();
    assert_eq!(json_text(&one), json_text(&three));
    assert_eq!(one.runs.to_csv(), three.runs.to_csv());
    assert_eq!(one.text_table, three.text_table);
}

#[test]
fn every_experiment_is_the_same_on_one_and_three_threads() {
    let short = ["steps=150"];
    for name in ["deadlock", "recruitment", "alpha"] {
        let one = experiment::run(name, &opts(3, Some(1), &short)).unwrap();
        let three = experiment::run(name, &opts(3, Some(3), &short)).unwrap();
        assert_eq!(json_text(&one), json_text(&three), "{name}");
        assert_eq!(one.runs.to_csv(), three.runs.to_csv(), "{name}");
    }
}

#[test]
fn run_i_depends_on_the_seed_and_its_index_alone() {
    // Seeds follow run_seed(S, i), and the first runs of a longer batch are the runs of a shorter one.
    let short = experiment::run("corridor", &opts(3, Some(2), &[])).unwrap();
    let long = experiment::run("corridor", &opts(5, Some(2), &[])).unwrap();
    let seeds = column(&short, "seed");
    for (k, s) in seeds.iter().enumerate() {
        assert_eq!(*s, Value::UInt(run_seed(7, (k % 3) as u64)), "row {k}");
    }
    let rows_of = |r: &ExperimentReport, ty: &str| -> Vec<Vec<Value>> {
        r.runs.rows().iter().filter(|row| row[0] == Value::Text(ty.into())).cloned().collect()
    };
    for ty in ["random", "sliding", "altruism-goal", "repulsion"] {
        assert_eq!(rows_of(&short, ty)[..], rows_of(&long, ty)[..3], "{ty}");
    }
    // Another base seed gives other runs.
    let other = experiment::run("corridor", &ExperimentOptions { seed: 8, ..opts(3, Some(2), &[]) }).unwrap();
    assert_ne!(column(&other, "seed"), seeds);
}

#[test]
fn corridor_reports_four_types_and_orca_with_sane_values() {
    let r = experiment::run("corridor", &opts(8, None, &[])).unwrap();
    let types = r.summary["types"].as_array().unwrap();
    let names: Vec<&str> = types.iter().map(|t| t["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["random", "sliding", "altruism-goal", "repulsion", "orca"]);
    for t in types {
        let mean = t["mean"].as_f64().unwrap();
        assert!(mean > 0.0 && mean <= 3000.0, "{t}");
        assert!(t["ci95_low"].as_f64().unwrap() <= mean && mean <= t["ci95_high"].as_f64().unwrap());
        assert_eq!(t["runs"], 8);
        assert_eq!(t["overlaps"], 0, "robots never overlap");
        for key in ["improvement_pct", "improvement_ci95_low", "improvement_ci95_high", "timeouts"] {
            assert!(t.get(key).is_some(), "{key} in {t}");
        }
    }
    assert_eq!(types[0]["improvement_pct"], 0.0);
    assert!(types[0]["improvement_ci95_low"].is_null());
    // The corridor itself: robots start at the left end, the mine at the right end.
    assert_eq!(r.summary["geometry"]["map"]["kind"], "corridor");
    assert_eq!(r.runs.rows().len(), 40);
    assert!(r.text_table.contains("altruism-goal"));
}

#[test]
fn corridor_types_runs_the_named_types_only_on_the_same_seeds() {
    let all = experiment::run("corridor", &opts(4, Some(2), &[])).unwrap();
    let some = experiment::run("corridor", &opts(4, Some(2), &["experiment.types=orca,random,sliding"])).unwrap();
    let names: Vec<&str> =
        some.summary["types"].as_array().unwrap().iter().map(|t| t["name"].as_str().unwrap()).collect();
    assert_eq!(names, ["random", "sliding", "orca"], "table order, whatever the order asked");
    // A type's runs do not depend on which other types ran beside it.
    for (k, ty) in names.iter().enumerate() {
        let pick = |r: &ExperimentReport, name: &str| -> Vec<Vec<Value>> {
            r.runs.rows().iter().filter(|row| row[0] == Value::Text(name.into())).cloned().collect()
        };
        assert_eq!(pick(&some, ty), pick(&all, ty), "{ty}");
        let full = all.summary["types"].as_array().unwrap().iter().find(|t| t["name"] == *ty).unwrap();
        assert_eq!(some.summary["types"][k]["improvement_pct"], full["improvement_pct"], "{ty}");
    }
    // Without all four paper types there is no order to judge.
    assert!(some.summary["order_as_paper"].is_null());
    assert_eq!(some.summary["random_within_10pct_of_226"], all.summary["random_within_10pct_of_226"]);
    // Without `random` there is no improvement to measure.
    let alone = experiment::run("corridor", &opts(4, Some(2), &["experiment.types=sliding"])).unwrap();
    let sliding = &alone.summary["types"][0];
    assert!(sliding["improvement_pct"].is_null() && sliding["improvement_ci95_low"].is_null(), "{sliding}");
    assert_eq!(sliding["paper_improvement_pct"], 5.9);
    assert!(alone.summary["random_within_10pct_of_226"].is_null());
    for bad in ["experiment.types=random,random", "experiment.types=random,nope", "experiment.types="] {
        let e = experiment::run("corridor", &opts(2, None, &[bad])).unwrap_err();
        assert!(e.to_string().contains("the corridor experiment expects"), "{bad}: {e}");
    }
}

#[test]
fn corridor_overrides_and_knobs() {
    // A changed width keeps the start and the mine on the corridor's mid-line.
    let r =
        experiment::run("corridor", &opts(2, None, &["world.map.width=4", "robots.wall_reaction=reflect"])).unwrap();
    assert_eq!(r.summary["geometry"]["map"]["width"], 4);
    assert_eq!(r.summary["geometry"]["mine_position"][1], 3.0);
    assert_eq!(r.summary["geometry"]["wall_reaction"], "reflect");
    assert_eq!(r.summary["overrides"][0], "world.map.width=4");
    let r = experiment::run("corridor", &opts(2, None, &["experiment.trap_rule=true"])).unwrap();
    assert_eq!(r.summary["readings"]["trap_rule"], true);
    assert_eq!(r.summary["readings"]["line4"], "sign");
    assert!(r.text_table.contains("readings trap_rule=true"), "{}", r.text_table);
    // The features are the types' own; a bad knob or key says so.
    let e = experiment::run("corridor", &opts(2, None, &["features.sliding=false"])).unwrap_err();
    assert!(matches!(e, ExperimentError::Controlled { .. }), "{e}");
    let e = experiment::run("corridor", &opts(2, None, &["seed=3"])).unwrap_err();
    assert!(e.to_string().contains("--seed"), "{e}");
    let e = experiment::run("corridor", &opts(2, None, &["experiment.nope=1"])).unwrap_err();
    assert!(e.to_string().contains("no knob `nope`"), "{e}");
    let e = experiment::run("corridor", &opts(2, None, &["robots.nope=1"])).unwrap_err();
    assert!(e.to_string().contains("unknown parameter"), "{e}");
}

#[test]
fn bad_names_and_run_counts_are_refused() {
    let e = experiment::run("nope", &opts(5, None, &[])).unwrap_err();
    assert!(e.to_string().contains("corridor, deadlock, recruitment, alpha, orca, extractor"), "{e}");
    assert!(matches!(experiment::run("corridor", &opts(1, None, &[])), Err(ExperimentError::TooFewRuns)));
}

#[test]
fn a_modifier_changes_the_base_scenario() {
    let mut o = opts(2, None, &[]);
    o.modifier = Some(std::sync::Arc::new(|mut s: altruist_sim::Scenario| {
        s.robots.signal_range = 4.0;
        Ok(s)
    }));
    let r = experiment::run("corridor", &o).unwrap();
    assert_eq!(r.summary["geometry"]["signal_range"], 4.0);
    o.modifier = Some(std::sync::Arc::new(|_| Err("refused".into())));
    assert!(matches!(experiment::run("corridor", &o), Err(ExperimentError::Modifier(m)) if m == "refused"));
}

#[test]
fn deadlock_head_on_and_pushing_chain_without_signals_never_move() {
    // On discs (on the pixel world, one robot a cell in a one-cell lane, the chains release less:
    // docs/REPRODUCTION.md, §2).
    let r = experiment::run("deadlock", &opts(3, None, &["world.physics=continuous", "steps=600"])).unwrap();
    let arms = r.summary["arms"].as_array().unwrap();
    assert_eq!(arms.len(), 12, "the paper's two arms and ORCA's two, in each of the three situations");
    let arm = |situation: &str, name: &str| {
        arms.iter().find(|a| a["situation"] == situation && a["arm"] == name).unwrap().clone()
    };
    // Two goal-directed chains nose to nose in a one-lane passage, no signal: nobody ever crosses.
    let stuck = arm("head-on", "no-signals");
    assert_eq!(stuck["deadlocked_at_horizon"]["share"], 1.0);
    assert_eq!(stuck["any_crossing"]["count"], 0);
    // With signal passing, the chain in front of a loaded robot makes way within the horizon.
    let chain = arm("chain", "signals");
    assert_eq!(chain["released"]["count"], 3, "{chain}");
    // Idle robots that push into the loaded robot and never turn: without signals none makes way.
    let pushing = arm("pushing-chain", "no-signals");
    assert_eq!(pushing["any_crossing"]["count"], 0, "{pushing}");
    // With signals the loaded robot's falling I pushes them back out of the passage.
    let released = arm("pushing-chain", "signals");
    assert_eq!(released["released"]["count"], 3, "{released}");
    for a in arms {
        assert_eq!(a["overlaps"], 0);
    }
}

#[test]
fn recruitment_relays_recruit_more_followers() {
    // Replaces `recruitment_arrivals_come_in_order`, which checked an order that holds by
    // construction. Relaying a call (§2.3, I = I_p/2) lets it reach robots beyond the caller's
    // range: more robots follow a call with relays than without, and none without signals.
    let r = experiment::run("recruitment", &opts(4, None, &["steps=600"])).unwrap();
    let arms = r.summary["arms"].as_array().unwrap();
    let names: Vec<&str> = arms.iter().map(|a| a["arm"].as_str().unwrap()).collect();
    assert_eq!(names, ["relay", "no-relay", "no-signals"]);
    let recruited: Vec<f64> = arms.iter().map(|a| a["mean_recruited"].as_f64().unwrap()).collect();
    assert!(recruited[0] > recruited[1] && recruited[1] > 0.0, "{recruited:?}");
    assert_eq!(recruited[2], 0.0, "no signal, no recruit");
}

#[test]
fn extractor_runs_the_set_physics_with_and_without_signals() {
    // Two arms when the physics is set; steps 300 let robots find a mine (the base is ~120 units
    // from the mines at 0.5 a step), and without signals nobody follows a call.
    let r = experiment::run("extractor", &opts(2, Some(2), &["world.physics=pixel", "steps=300"])).unwrap();
    let arms = r.summary["arms"].as_array().unwrap();
    let names: Vec<&str> = arms.iter().map(|a| a["arm"].as_str().unwrap()).collect();
    assert_eq!(names, ["pixel/signals", "pixel/no-signals"]);
    assert_eq!(r.runs.rows().len(), 4);
    let share = arms[0]["free_near_share"].as_f64().unwrap();
    assert!(share > 0.0 && share < 0.5, "{share}");
    assert_eq!(arms[1]["via_relay"]["mean"], 0.0);
    assert_eq!(arms[1]["direct"]["mean"], 0.0);
    assert!(column(&r, "overlaps").iter().all(|v| *v == Value::UInt(0)));
    for claim in ["explorers_not_piled", "signals_deliver_1_5x", "recruitment_seen", "empty_mine_repels"] {
        assert!(r.summary["claims"][claim].is_boolean(), "{claim}");
    }
    let e = experiment::run("extractor", &opts(2, None, &["features.signals=false"])).unwrap_err();
    assert!(matches!(e, ExperimentError::Controlled { .. }), "{e}");
}

#[test]
fn alpha_sweeps_eleven_values() {
    let r = experiment::run("alpha", &opts(2, None, &["steps=150", "robots.count=20"])).unwrap();
    let rows = r.summary["alphas"].as_array().unwrap();
    assert_eq!(rows.len(), 11);
    for (k, a) in rows.iter().enumerate() {
        assert!((a["alpha"].as_f64().unwrap() - k as f64 / 10.0).abs() < 1e-6);
        assert!(a["delivered"]["mean"].as_f64().unwrap() >= 0.0);
    }
    assert_eq!(r.summary["robots"], 20);
    let e = experiment::run("alpha", &opts(2, None, &["model.alpha=0.5"])).unwrap_err();
    assert!(matches!(e, ExperimentError::Controlled { .. }), "{e}");
}

#[test]
fn outputs_are_written_whole() {
    let r = experiment::run("corridor", &opts(2, Some(1), &[])).unwrap();
    let dir = std::env::temp_dir().join(format!("altruist-exp-out-{}", std::process::id()));
    let (csv, json) = experiment::write_outputs(&r, &dir).unwrap();
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(text.starts_with("type,run,seed,first_arrival,time,timeout,overlaps\n"), "{text}");
    assert_eq!(text.lines().count(), 1 + 10);
    // Compared as text: serde_json's default float parser is not always correctly rounded.
    // The summary as serialised, then the digests of the files beside it and its seal.
    let written = std::fs::read_to_string(&json).unwrap();
    let body = json_text(&r);
    let fields = body.strip_suffix("\n}").unwrap();
    assert!(written.starts_with(&format!("{fields},\n  \"files\": {{")), "{written}");
    altruist_io::digest::check_seal(&written).expect("sealed");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_corridor_start_places_every_run_of_a_2000_run_study() {
    // Random sequential placement jammed at 29 of the 30 robots for a run of `--runs 2000 --seed 11`
    // (the command); a jammed attempt now starts again on the next placement stream.
    let base = altruist_experiments::corridor::calibrated_scenario();
    for run in 0..2000 {
        let mut s = base.clone();
        s.seed = run_seed(11, run);
        if let Err(e) = altruist_sim::Simulation::new(&s) {
            panic!("run {run}: {e}");
        }
    }
}

#[test]
fn network_in_process_cell_is_the_corridor_and_extractor_run_to_the_bit() {
    // Cell loss 0, delay 0 is the ordinary run: its corridor times are the corridor experiment's
    // `repulsion` and `sliding` times, run for run; its extractor is the ordinary extractor.
    let grid = ["experiment.loss=0,0.5", "experiment.delay=0,2", "experiment.extractor_runs=3", "steps=300"];
    let net = experiment::run("network", &opts(6, Some(2), &grid)).unwrap();
    let corridor =
        experiment::run("corridor", &opts(6, Some(2), &["experiment.types=sliding,repulsion", "steps=300"])).unwrap();
    let times = |r: &ExperimentReport, part: &str, arm: &str| -> Vec<Value> {
        let (p, a, t) = (col_index(r, "part"), col_index(r, "arm"), col_index(r, "time"));
        r.runs
            .rows()
            .iter()
            .filter(|row| (part.is_empty() || row[p] == Value::Text(part.into())) && row[a] == Value::Text(arm.into()))
            .map(|row| row[t].clone())
            .collect()
    };
    let corridor_times = |ty: &str| -> Vec<Value> {
        let (k, t) = (col_index(&corridor, "type"), col_index(&corridor, "time"));
        corridor.runs.rows().iter().filter(|row| row[k] == Value::Text(ty.into())).map(|row| row[t].clone()).collect()
    };
    assert_eq!(times(&net, "corridor", "loss 0 delay 0 range ×1"), corridor_times("repulsion"));
    assert_eq!(times(&net, "corridor", "sliding (no signal)"), corridor_times("sliding"));
    assert_eq!(times(&net, "corridor", "loss 0 delay 0 range ×1").len(), 6);
    // Four cells and the reference, in each part.
    let arms = net.summary["corridor"].as_array().unwrap();
    assert_eq!(arms.len(), 5);
    assert!(arms[0]["cell"].is_null() && arms[1]["cell"]["loss"] == 0.0 && arms[2]["cell"]["loss"] == 0.5);
    assert_eq!(arms[1]["change_vs_in_process_pct"], 0.0);
    let extractor = net.summary["extractor"].as_array().unwrap();
    assert_eq!(extractor.len(), 5);
    assert_eq!(extractor[0]["signals"], false);
    assert_eq!(extractor[1]["delivered"]["n"], 3);
    // A lossy, late cell changes the run.
    assert_ne!(arms[4]["time"], arms[1]["time"], "loss 0.5 delay 2 = in-process?");
    // The same files on one thread and on three.
    let three = experiment::run("network", &opts(6, Some(3), &grid)).unwrap();
    assert_eq!(json_text(&net), json_text(&three));
    assert_eq!(net.runs.to_csv(), three.runs.to_csv());
}

#[test]
fn network_knobs_and_keys_are_checked() {
    for (bad, says) in [
        ("experiment.loss=2", "loss=P"),
        ("experiment.delay=99", "delay=D"),
        ("experiment.range=0", "range=F"),
        ("experiment.nope=1", "nope"),
        ("network.loss=0.1", "sets this itself"),
        ("features.signals=false", "sets this itself"),
    ] {
        let e = experiment::run("network", &opts(2, None, &[bad])).unwrap_err();
        assert!(e.to_string().contains(says), "{bad}: {e}");
    }
    // A corridor-only override runs with the extractor left out.
    let only = ["experiment.extractor=false", "experiment.loss=0", "experiment.delay=0", "world.map.length=60"];
    let r = experiment::run("network", &opts(2, None, &only)).unwrap();
    assert!(r.summary["extractor"].as_array().unwrap().is_empty());
    assert_eq!(r.summary["corridor"].as_array().unwrap().len(), 2);
}

fn col_index(report: &ExperimentReport, name: &str) -> usize {
    report.runs.columns().iter().position(|c| c == name).unwrap_or_else(|| panic!("no column {name}"))
}
