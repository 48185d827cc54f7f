//! `altruist sweep` through the binary: the grid's files, shards merged byte for byte, resumable
//! shards, Slurm scripts, and bad input (one line, exit code 2, nothing written); and the
//! provenance, series and trajectories of `run`.

use std::path::Path;

use assert_cmd::Command;
use serde_json::Value;

fn altruist() -> Command {
    Command::cargo_bin("altruist").unwrap()
}

fn ok(args: &[&str]) -> String {
    let out = altruist().args(args).output().unwrap();
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The sweep: α from 0 to 1 by 0.25, 8 runs, 500 steps.
const SWEEP: [&str; 10] =
    ["sweep", "--scenario", "extractor", "--vary", "model.alpha=0:1:0.25", "--runs", "8", "--steps", "500", "--out"];

#[test]
fn sweep_writes_one_row_per_run_and_shards_merge_to_the_same_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = tmp.path().join("S");
    let mut args = SWEEP.to_vec();
    let whole_s = whole.to_str().unwrap();
    args.extend([whole_s, "--threads", "2"]);
    ok(&args);
    let csv = read(&whole.join("runs.csv"));
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 41, "a header and 40 rows");
    assert_eq!(lines[0], "point,run,seed,model.alpha,delivered,first_arrival,mean_personal,mean_interactive");
    let alphas: Vec<&str> = lines[1..].iter().map(|l| l.split(',').nth(3).unwrap()).collect();
    assert_eq!(alphas[0], "0.0");
    assert_eq!(alphas[8], "0.25");
    assert_eq!(alphas[39], "1.0");
    // Run i of every point has the same seed (a paired design).
    let seed = |row: usize| lines[row].split(',').nth(2).unwrap().to_owned();
    assert_eq!(seed(1), seed(9));
    assert_ne!(seed(1), seed(2));
    let summary: Value = serde_json::from_str(&read(&whole.join("summary.json"))).unwrap();
    let points = summary["points"].as_array().unwrap();
    assert_eq!(points.len(), 5);
    assert_eq!(points[2]["values"]["model.alpha"], 0.5);
    assert_eq!(points[2]["runs"], 8);
    let d = &points[2]["measures"]["delivered"];
    assert!(d["ci95_low"].as_f64().unwrap() <= d["mean"].as_f64().unwrap());
    assert!(d["mean"].as_f64().unwrap() <= d["ci95_high"].as_f64().unwrap());
    assert_eq!(summary["provenance"]["scenario"]["steps"], 500);
    assert_eq!(summary["sweep"]["total_runs"], 40);
    assert!(whole.join("chart-delivered.png").exists());
    assert!(whole.join("timing.json").exists());

    // Three shards on one thread each, into three folders, then merged.
    let mut dirs = Vec::new();
    for i in 0..3 {
        let dir = tmp.path().join(format!("part{i}"));
        let shard = format!("{i}/3");
        let mut args = SWEEP.to_vec();
        args.extend([dir.to_str().unwrap(), "--shard", &shard, "--threads", "1"]);
        ok(&args);
        dirs.push(dir);
    }
    let merged = tmp.path().join("merged");
    let mut args = vec!["sweep", "merge"];
    args.extend(dirs.iter().map(|d| d.to_str().unwrap()));
    args.extend(["--out", merged.to_str().unwrap()]);
    ok(&args);
    for f in ["runs.csv", "summary.json"] {
        assert_eq!(read(&whole.join(f)), read(&merged.join(f)), "{f} differs after the merge");
    }

    // A completed shard is not run again.
    let manifest = dirs[1].join("shard-00001-of-00003.json");
    let before = std::fs::metadata(&manifest).unwrap().modified().unwrap();
    let mut args = SWEEP.to_vec();
    args.extend([dirs[1].to_str().unwrap(), "--shard", "1/3"]);
    assert!(ok(&args).contains("already complete"));
    assert_eq!(std::fs::metadata(&manifest).unwrap().modified().unwrap(), before);

    // A missing shard, and a shard of another sweep, are refused.
    let mut args = vec!["sweep", "merge", dirs[0].to_str().unwrap(), dirs[2].to_str().unwrap(), "--out"];
    let refused = tmp.path().join("refused");
    args.push(refused.to_str().unwrap());
    let out = altruist().args(&args).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("missing shard 1/3"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let other = tmp.path().join("other");
    let other_s = other.to_str().unwrap();
    ok(&[
        "sweep",
        "--vary",
        "model.alpha=0:1:0.25",
        "--runs",
        "8",
        "--steps",
        "499",
        "--out",
        other_s,
        "--shard",
        "1/3",
    ]);
    let out = altruist()
        .args(["sweep", "merge", dirs[0].to_str().unwrap(), other_s, dirs[2].to_str().unwrap(), "--out"])
        .arg(&refused)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("of another sweep"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!refused.exists(), "nothing written");
}

#[test]
fn bad_sweeps_end_with_one_line_and_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("never");
    let cases: [(&[&str], &str); 8] = [
        (&["--vary", "model.alhpa=0,1"], "unknown parameter `model.alhpa`"),
        (&["--vary", "model.alpha=1:0:0.1"], "is empty"),
        (&["--vary", "model.alpha=0:1"], "expected START:STOP:STEP"),
        (&["--vary", "model.alpha=0:1:0"], "step must be > 0"),
        (&["--vary", "model.alpha=0:2:1"], "model.alpha=2"),
        (&["--shard", "3/3"], "below 3"),
        (&["--measure", "deliverd"], "expected one of"),
        (&["--runs", "0"], "at least 1 run"),
    ];
    for (extra, want) in cases {
        let o = altruist().arg("sweep").args(extra).arg("--out").arg(&out).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {err}");
        assert!(err.contains(want), "{extra:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{extra:?}: {err}");
        assert!(!out.exists(), "{extra:?} wrote {}", out.display());
    }
    let o = altruist().args(["sweep", "merge"]).arg(tmp.path()).arg("--out").arg(&out).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no shard found"));
    assert!(!out.exists());
}

#[test]
fn slurm_scripts_run_this_sweep_as_a_job_array_and_merge_after_it() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("S");
    ok(&[
        "sweep",
        "--vary",
        "robots.count=5,10",
        "--runs",
        "3",
        "--steps",
        "20",
        "--slurm",
        "--shards",
        "4",
        "--out",
        out.to_str().unwrap(),
    ]);
    let array = read(&out.join("slurm/array.sbatch"));
    assert!(array.contains("#SBATCH --array=0-3"), "{array}");
    assert!(array.contains("'--vary' 'robots.count=5,10' '--runs' '3' '--steps' '20'"), "{array}");
    assert!(array.contains("--shard \"${SLURM_ARRAY_TASK_ID}/4\""), "{array}");
    let exec = array.lines().find(|l| l.starts_with("exec ")).unwrap();
    assert!(!exec.contains("--slurm") && !exec.contains("--shards"), "{exec}");
    let merge = read(&out.join("slurm/merge.sbatch"));
    assert!(merge.contains("sweep merge"), "{merge}");
    let submit = read(&out.join("slurm/submit.sh"));
    assert!(submit.contains("--dependency=afterok:"), "{submit}");
    assert!(!out.join("runs.csv").exists(), "--slurm does not run the sweep");
}

#[test]
fn a_sweep_file_names_the_same_sweep_as_the_options() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("sweep.toml");
    std::fs::write(
        &file,
        "scenario = \"extractor\"\nvary = [\"robots.count=5,10\"]\nruns = 2\nsteps = 30\nmeasures = [\"delivered\", \"steps_run\"]\n",
    )
    .unwrap();
    let a = tmp.path().join("a");
    let b = tmp.path().join("b");
    ok(&["sweep", "--file", file.to_str().unwrap(), "--out", a.to_str().unwrap()]);
    ok(&[
        "sweep",
        "--vary",
        "robots.count=5,10",
        "--runs",
        "2",
        "--steps",
        "30",
        "--measure",
        "delivered,steps_run",
        "--out",
        b.to_str().unwrap(),
    ]);
    assert_eq!(read(&a.join("runs.csv")), read(&b.join("runs.csv")));
    assert_eq!(read(&a.join("runs.csv")).lines().count(), 5);
    assert!(read(&a.join("runs.csv")).lines().nth(1).unwrap().ends_with(",30"), "steps_run is the horizon");
}

#[test]
fn identical_runs_give_identical_summaries_apart_from_timing() {
    let tmp = tempfile::tempdir().unwrap();
    let mut texts = Vec::new();
    for name in ["a", "b"] {
        let dir = tmp.path().join(name);
        ok(&["run", "--json", "--steps", "200", "--set", "model.k_altruism=1.5", "--out", dir.to_str().unwrap()]);
        let mut v: Value = serde_json::from_str(&read(&dir.join("summary.json"))).unwrap();
        assert!(v["timing"]["wall_seconds"].as_f64().unwrap() >= 0.0);
        v.as_object_mut().unwrap().remove("timing");
        // The file's own digest covers the timing too.
        v.as_object_mut().unwrap().remove("self_sha256");
        texts.push(serde_json::to_string_pretty(&v).unwrap());
        let p = &v["provenance"];
        assert_eq!(p["altruist_version"], env!("CARGO_PKG_VERSION"));
        assert_eq!(p["scenario"]["model"]["k_altruism"], 1.5);
        assert_eq!(p["scenario"]["steps"], 200);
        assert_eq!(p["overrides"], serde_json::json!(["steps=200", "model.k_altruism=1.5"]));
        assert_eq!(p["seed"], 1);
    }
    assert_eq!(texts[0], texts[1]);
}

#[test]
fn run_writes_the_series_and_the_trajectories() {
    let tmp = tempfile::tempdir().unwrap();
    let series = tmp.path().join("series.csv");
    let csv = tmp.path().join("traj.csv");
    let arrow = tmp.path().join("traj.arrow");
    let base = ["run", "--steps", "30", "--robots", "7", "--every", "10"];
    let mut args = base.to_vec();
    args.extend(["--series", series.to_str().unwrap(), "--trajectories", csv.to_str().unwrap()]);
    ok(&args);
    let s = read(&series);
    let steps: Vec<&str> = s.lines().skip(1).map(|l| l.split(',').next().unwrap()).collect();
    assert_eq!(steps, ["0", "10", "20", "30"]);
    let t = read(&csv);
    assert_eq!(t.lines().count(), 1 + 4 * 7);
    assert!(t.lines().last().unwrap().starts_with("30,6,"));
    let mut args = base.to_vec();
    args.extend(["--trajectories", arrow.to_str().unwrap()]);
    ok(&args);
    let bytes = std::fs::read(&arrow).unwrap();
    assert_eq!(&bytes[..6], b"ARROW1", "an Arrow IPC file");
    let o = altruist().args(["run", "--trajectories"]).arg(tmp.path().join("t.parquet")).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let o = altruist().args(["run", "--every", "0", "--series"]).arg(&series).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn experiments_take_a_scenario_where_it_makes_sense_and_record_provenance() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("alpha");
    ok(&[
        "experiment",
        "alpha",
        "--runs",
        "2",
        "--scenario",
        "extractor",
        "--set",
        "steps=20",
        "--set",
        "robots.count=6",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    let v: Value = serde_json::from_str(&read(&out.join("summary.json"))).unwrap();
    assert_eq!(v["provenance"]["scenario_source"], "extractor");
    assert_eq!(v["provenance"]["scenario"]["robots"]["count"], 6);
    assert_eq!(v["provenance"]["overrides"], serde_json::json!(["steps=20", "robots.count=6"]));
    let o = altruist()
        .args(["experiment", "corridor", "--scenario", "extractor", "--out"])
        .arg(tmp.path().join("c"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("builds its own scenario"));
}
