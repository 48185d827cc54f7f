//! Every range error quotes the user (issue 29): one row per refusal of a flag of the binary's
//! own or of a scenario key, with the value the user typed and the limit it breaks. Each is exit
//! code 2 and exactly one line on stderr, and writes nothing.

use std::time::Duration;

use assert_cmd::Command;

/// The most threads accepted (`altruist_experiments::limits::max_threads`: 4 × the cores).
fn max_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get()) * 4
}

/// `(arguments, substrings the one line of stderr contains)`.
fn rows() -> Vec<(Vec<String>, Vec<String>)> {
    let most = max_threads();
    let over = (most + 1).to_string();
    let threads_limit = format!("--threads {over}: at most {most} (4 × the ");
    let row = |args: &str, expected: &[&str]| {
        (args.split_whitespace().map(String::from).collect(), expected.iter().map(|s| s.to_string()).collect())
    };
    vec![
        // Whole numbers that do not parse: the text given and the range of the flag's type.
        row("run --steps -1", &["'-1'", "--steps", "expected a whole number from 0 to 18446744073709551615"]),
        row("run --steps 99999999999999999999", &["'99999999999999999999'", "from 0 to 18446744073709551615"]),
        row("run --seed -3", &["'-3'", "--seed", "from 0 to 18446744073709551615"]),
        row("run --robots -5", &["'-5'", "--robots", "from 0 to 4294967295"]),
        row("run --sort-every -1", &["'-1'", "--sort-every", "from 0 to 4294967295"]),
        row("run --threads many", &["'many'", "--threads", "expected a whole number from 0 to "]),
        row("run --alpha x", &["'x'", "--alpha", "0 ≤ α ≤ 1"]),
        row("experiment corridor --runs -2", &["'-2'", "--runs", "from 0 to 18446744073709551615"]),
        row("sweep --shards -1 --slurm --out s", &["'-1'", "--shards", "from 0 to 18446744073709551615"]),
        row("serve --port 70000", &["'70000'", "--port", "0..=65535"]),
        // Values out of the range the plan allows.
        row("run --steps 0", &["--steps 0: expected a number of steps ≥ 1"]),
        row("run --robots 0", &["--robots 0: expected a number of robots ≥ 1"]),
        row("run --robots 4294967295", &["robots.count = 4294967295 is out of range", "≤ 16777216"]),
        row("run --robots 5000", &["room for at most ", "robots of radius 0.45, not 5000"]),
        row("run --alpha 1.5", &["--alpha 1.5: expected 0 ≤ α ≤ 1"]),
        row("run --alpha -0.5", &["--alpha -0.5: expected 0 ≤ α ≤ 1"]),
        row("run --threads 0", &["--threads 0: expected at least 1 thread"]),
        (vec!["run".into(), "--threads".into(), over.clone()], vec![threads_limit.clone()]),
        row("run --every 0 --series s.csv", &["--every 0: expected a number of steps ≥ 1"]),
        row("run --gif-every 0 --gif a.gif", &["--gif-every 0: expected a number of steps ≥ 1"]),
        row("run --snapshot-every 0 pictures", &["--snapshot-every 0: expected a number of steps ≥ 1"]),
        row("run --robot-type nonsense", &["'nonsense'", "random, sliding, altruism-goal, repulsion, orca"]),
        row("run --physics bogus", &["'bogus'", "continuous, pixel"]),
        row("--max-memory 0 run", &["--max-memory 0: expected a size such as 512M or 4G"]),
        row("--max-memory lots run", &["--max-memory lots: expected a size"]),
        row("--max-memory 10K run --steps 1", &["would take about ", "above --max-memory 10 KB"]),
        row("--max-time 0 run", &["--max-time 0: expected a duration"]),
        row("--max-time 1s run --steps 100000000000", &["100000000000 steps", "above --max-time 1 s"]),
        row("experiment nonsense", &["unknown experiment `nonsense`: expected one of corridor, "]),
        row("experiment corridor --runs 1", &["--runs 1: expected at least 2 runs"]),
        row("experiment corridor --types random,random", &["experiment.types=random,random", "each type at most once"]),
        row("experiment deadlock --types random", &["experiment.types=random", "has no knob `types`"]),
        row("experiment corridor --runs 1000000000000", &["1000000000000 runs per arm would take about", "above "]),
        (vec!["experiment".into(), "corridor".into(), "--threads".into(), over.clone()], vec![threads_limit.clone()]),
        row("sweep --runs 0 --out s", &["--runs 0: expected at least 1 run per point"]),
        row("sweep --shard 3/2 --out s", &["--shard 3/2: the index must be below 2"]),
        row("sweep --shard 1/0 --out s", &["--shard 1/0: N must be at least 1"]),
        row("sweep --shards 0 --slurm --out s", &["--shards 0: expected at least 1 shard"]),
        (vec!["sweep".into(), "--out".into(), "s".into(), "--threads".into(), over], vec![threads_limit]),
        // Scenario keys: the value given, not a product, and the limit.
        row("run --set robots.count=0", &["robots.count = 0 is out of range: allowed ≥ 1"]),
        row("run --set model.alpha=2", &["model.alpha = 2 is out of range: allowed 0 ≤ alpha ≤ 1"]),
        row(
            "run --set world.map.tiles_x=512 --set world.map.tiles_y=512",
            &["tiles_x × tiles_y = 512 × 512 = 262,144 tiles; at most 16,777"],
        ),
        row("run --set robots.radius=-1", &["robots.radius = -1 is out of range: allowed > 0"]),
        row("run --set steps=0", &["steps = 0 is out of range: allowed ≥ 1"]),
        row("run --set robots.count=99999999999", &["robots.count = 99999999999 is out of range", "≤ 4294967295"]),
        row("run --scenario corridor --set world.map.length=0", &["world.map.length × width = 0 × 3", "at least 1"]),
        row("run --set robots.type=nonsense", &["unknown robot type `nonsense`", "orca"]),
        row("sweep --vary model.alpha=0:1:0 --out s", &["range `0:1:0`: the step must be > 0"]),
        row("sweep --vary model.alpha=0,2 --out s", &["model.alpha = 2 is out of range", "0 ≤ alpha ≤ 1"]),
    ]
}

#[test]
fn every_range_error_quotes_the_value_given_and_the_limit_on_one_line() {
    let mut failures = Vec::new();
    for (args, expected) in rows() {
        let dir = tempfile::tempdir().unwrap();
        let out = Command::cargo_bin("altruist")
            .unwrap()
            .args(&args)
            .current_dir(dir.path())
            .timeout(Duration::from_secs(60))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        let lines: Vec<&str> = stderr.trim_end().lines().collect();
        let mut wrong = Vec::new();
        if out.status.code() != Some(2) {
            wrong.push(format!("exit {:?}, expected 2", out.status.code()));
        }
        if lines.len() != 1 || !lines[0].starts_with("error: ") {
            wrong.push(format!("{} lines, expected one `error: …` line", lines.len()));
        }
        for e in &expected {
            if !stderr.contains(e.as_str()) {
                wrong.push(format!("no `{e}`"));
            }
        }
        let written: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        if !written.is_empty() {
            wrong.push(format!("{} files written", written.len()));
        }
        if !wrong.is_empty() {
            failures.push(format!("altruist {}: {}\n  stderr: {stderr}", args.join(" "), wrong.join("; ")));
        }
    }
    assert!(failures.is_empty(), "{} rows failed:\n{}", failures.len(), failures.join("\n"));
}
