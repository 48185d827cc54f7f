//! Every number of `docs/REPRODUCTION.md`, in one run: the corridor's calibration, the corridor
//! study and its sensitivity table, the deadlock, recruitment and α experiments. Prints the
//! tables as Markdown on stdout (each with the command that reruns it) and writes every
//! experiment's `runs.csv` and `summary.json` under `OUT` (default `reproduce-out/`).
//!
//! ```text
//! cargo run --release -p altruist-experiments --example reproduce -- [OUT] [--quick]
//! ```
//!
//! `--quick` divides every run count by 10, for a smoke test.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use altruist_experiments::corridor::{CORRIDOR_LENGTH, Calibration, calibrate};
use altruist_experiments::experiment::{self, ExperimentOptions, ExperimentReport};

type Error = Box<dyn std::error::Error>;

/// One row of the corridor's sensitivity table.
struct Row {
    label: &'static str,
    reading: &'static str,
    sets: &'static [&'static str],
    seed: u64,
    runs: u64,
}

const fn row(label: &'static str, reading: &'static str, sets: &'static [&'static str]) -> Row {
    Row { label, reading, sets, seed: 1, runs: 500 }
}

const ROWS: &[Row] = &[
    row(
        "default",
        "the model's readings (line 4 as printed, plain sliding, random ties, new heading at a wall, silent relaxation, range 8)",
        &[],
    ),
    row("wall: reflect", "a type-1 robot at a wall reflects its heading", &["robots.wall_reaction=reflect"]),
    row("wall: keep", "a type-1 robot at a wall keeps its heading", &["robots.wall_reaction=keep"]),
    row(
        "wall: reflect, length 54",
        "reflect, on a corridor recalibrated the same way for it (random alone)",
        &["robots.wall_reaction=reflect", "world.map.length=54"],
    ),
    row(
        "who emits: relaxing robots emit",
        "a robot whose I relaxes toward 0 keeps emitting it",
        &["experiment.emit_relaxing=true"],
    ),
    row(
        "who emits: slow relaxation",
        "silent I relaxes at 0.05 per step (default 0.2)",
        &["model.k_interactive_relax=0.05"],
    ),
    row("who emits: instant relaxation", "silent I drops to 0 at once", &["model.k_interactive_relax=1"]),
    row(
        "line 4: trap rule",
        "an altruistic task also ends when its move was blocked (an option)",
        &["experiment.trap_rule=true"],
    ),
    row("line 4: continuity", "line 4 compares S, the sign with continuity", &["model.line4=continuity"]),
    row(
        "line 4: continuity and trap rule",
        "the readings before issue #12 for line 4",
        &["model.line4=continuity", "model.trap_rule=true"],
    ),
    row(
        "sliding: boost and heading",
        "slide at full speed on a kept side; explorers take the sliding direction",
        &["model.slide_boost=true", "extractor.slide_heading=tangent"],
    ),
    row("eq. 1: direction", "the altruism vector's direction at full speed", &["model.eq1=direction"]),
    row("ties: lowest id", "equal signals: the lowest emitter id", &["model.ties=lowest-id"]),
    row(
        "robot reaction: new heading, length 57",
        "an explorer blocked by a robot draws a new heading, on a corridor recalibrated for it",
        &["robots.robot_reaction=new-heading", "world.map.length=57"],
    ),
    row("signal range 2", "signals reach only the adjacent robots", &["robots.signal_range=2"]),
    row("signal range 4", "", &["robots.signal_range=4"]),
    row("signal range 16", "", &["robots.signal_range=16"]),
    row("width 2", "corridor 2 cells wide: the start area cannot hold 30 robots", &["world.map.width=2"]),
    row("width 4", "corridor 4 cells wide (start and mine re-centred)", &["world.map.width=4"]),
    row("width 5", "", &["world.map.width=5"]),
    row("radius 0.35", "robots 0.7 across (default 0.9)", &["robots.radius=0.35"]),
    row("radius 0.4", "", &["robots.radius=0.4"]),
    row("radius 0.5", "robots 1.0 across", &["robots.radius=0.5"]),
    row(
        "start area 20",
        "start area over the first 20 cells (reference for the next row)",
        &["experiment.start_length=20"],
    ),
    row(
        "radius 0.5, start area 20",
        "robots 1.0 across: 30 of them do not fit the 16-cell start area",
        &["robots.radius=0.5", "experiment.start_length=20"],
    ),
    row(
        "explore turn 0.3",
        "not in READING.md: the random walk's turn per step, 0.3 rad (default 0.1)",
        &["extractor.explore_turn=0.3"],
    ),
    row("explore turn 1", "", &["extractor.explore_turn=1"]),
    Row { label: "seed 2", reading: "the default, other seeds", sets: &[], seed: 2, runs: 500 },
    Row { label: "seed 3", reading: "", sets: &[], seed: 3, runs: 500 },
    Row { label: "2000 runs", reading: "statistical power: four times the runs", sets: &[], seed: 1, runs: 2000 },
];

fn main() -> Result<(), Error> {
    let mut out = PathBuf::from("reproduce-out");
    let mut quick = false;
    for a in std::env::args().skip(1) {
        if a == "--quick" {
            quick = true;
        } else {
            out = PathBuf::from(a);
        }
    }
    let scale = |runs: u64| if quick { (runs / 10).max(2) } else { runs };
    let mut md = String::new();

    // 1. Calibration (random alone).
    writeln!(md, "### Calibration (random type alone, seed 2000, {} runs per length)\n", scale(2000))?;
    writeln!(
        md,
        "`cargo run --release -p altruist-experiments --example calibrate_corridor -- --runs 2000 --seed 2000 30 31 32 33 34`\n"
    )?;
    writeln!(md, "| length | mean | 95 % CI | median | timeouts |\n|---:|---:|---|---:|---:|")?;
    for Calibration { length, summary: s, timeouts, .. } in
        calibrate(&[30, 31, 32, 33, 34], scale(2000), 2000, None, &[])?
    {
        let ci = s.ci95.map_or(String::new(), |c| format!("[{:.1}, {:.1}]", c.low, c.high));
        let mark = if length == CORRIDOR_LENGTH { " **(chosen)**" } else { "" };
        writeln!(md, "| {length}{mark} | {:.1} | {ci} | {:.1} | {timeouts} |", s.mean, s.median)?;
    }
    let sets = ["robots.wall_reaction=reflect".to_string()];
    writeln!(md, "\nThe same for `--set robots.wall_reaction=reflect` (for the sensitivity table only):\n")?;
    writeln!(md, "| length | mean | 95 % CI | median | timeouts |\n|---:|---:|---|---:|---:|")?;
    for Calibration { length, summary: s, timeouts, .. } in calibrate(&[52, 54, 56], scale(2000), 2000, None, &sets)? {
        let ci = s.ci95.map_or(String::new(), |c| format!("[{:.1}, {:.1}]", c.low, c.high));
        writeln!(md, "| {length} | {:.1} | {ci} | {:.1} | {timeouts} |", s.mean, s.median)?;
    }

    // 2. The corridor study, timed, and the same on one thread.
    let opts = ExperimentOptions { runs: Some(scale(500)), ..ExperimentOptions::default() };
    let t = Instant::now();
    let corridor = experiment::run("corridor", &opts)?;
    let wall = t.elapsed().as_secs_f64();
    save(&corridor, &out.join("corridor"))?;
    let t = Instant::now();
    let one = experiment::run("corridor", &ExperimentOptions { threads: Some(1), ..opts.clone() })?;
    let wall_one = t.elapsed().as_secs_f64();
    let same = one.summary == corridor.summary && one.runs.to_csv() == corridor.runs.to_csv();
    writeln!(
        md,
        "\n### Corridor study\n\n`altruist experiment corridor --runs 500 --json` \
                  (`cargo run --release -p altruist-experiments --example experiment -- corridor --runs 500 --json`)\n"
    )?;
    corridor_table(&mut md, &corridor)?;
    writeln!(
        md,
        "\nWall time of the study (4 × {} runs, release): {wall:.2} s on the default threads, {wall_one:.2} s on one; \
         `--threads 1` gives {} `summary.json` and `runs.csv`.",
        scale(500),
        if same { "the same" } else { "**different**" }
    )?;

    // 3. Sensitivity.
    writeln!(md, "\n### Corridor sensitivity\n")?;
    writeln!(
        md,
        "| reading changed | random mean [95 % CI] | sliding % | altruism-goal % | repulsion % | means | timeouts | order | command |\n\
         |---|---|---|---|---|---|---|---|---|"
    )?;
    for r in ROWS {
        let o = ExperimentOptions {
            runs: Some(scale(r.runs)),
            seed: r.seed,
            overrides: r.sets.iter().map(|s| s.to_string()).collect(),
            ..ExperimentOptions::default()
        };
        let mut cmd = String::from("`altruist experiment corridor");
        if r.runs != 500 {
            write!(cmd, " --runs {}", r.runs)?;
        }
        if r.seed != 1 {
            write!(cmd, " --seed {}", r.seed)?;
        }
        for s in r.sets {
            write!(cmd, " --set {s}")?;
        }
        cmd.push('`');
        let label = if r.reading.is_empty() { r.label.to_string() } else { format!("{} — {}", r.label, r.reading) };
        match experiment::run("corridor", &o) {
            Ok(rep) => {
                save(&rep, &out.join("sensitivity").join(r.label.replace([' ', ':', ','], "_")))?;
                let ty = rep.summary["types"].as_array().cloned().unwrap_or_default();
                let f = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
                let imp = |t: &serde_json::Value| {
                    format!(
                        "{:.1} [{:.1}, {:.1}]",
                        f(&t["improvement_pct"]),
                        f(&t["improvement_ci95_low"]),
                        f(&t["improvement_ci95_high"])
                    )
                };
                let means: Vec<String> = ty.iter().map(|t| format!("{:.0}", f(&t["mean"]))).collect();
                let timeouts: Vec<String> = ty.iter().map(|t| t["timeouts"].to_string()).collect();
                writeln!(
                    md,
                    "| {label} | {:.1} [{:.1}, {:.1}] | {} | {} | {} | {} | {} | {} | {cmd} |",
                    f(&ty[0]["mean"]),
                    f(&ty[0]["ci95_low"]),
                    f(&ty[0]["ci95_high"]),
                    imp(&ty[1]),
                    imp(&ty[2]),
                    imp(&ty[3]),
                    means.join(" / "),
                    timeouts.join("/"),
                    if rep.summary["order_as_paper"] == true { "yes" } else { "no" },
                )?;
            }
            Err(e) => writeln!(md, "| {label} | not measurable: {e} | | | | | | | {cmd} |")?,
        }
    }

    // 4. The other experiments.
    for (name, sets, runs) in [
        ("deadlock", &[][..], 200),
        ("deadlock", &["experiment.bay_width=9"][..], 200),
        ("deadlock", &["experiment.lane=6", "experiment.per_side=2"][..], 200),
        ("recruitment", &[][..], 200),
        ("alpha", &[][..], 40),
        ("alpha", &[][..], 200),
        ("alpha", &["robots.count=100"][..], 40),
    ] {
        let o = ExperimentOptions {
            runs: Some(scale(runs)),
            overrides: sets.iter().map(|s: &&str| s.to_string()).collect(),
            ..ExperimentOptions::default()
        };
        let t = Instant::now();
        let rep = experiment::run(name, &o)?;
        let wall = t.elapsed().as_secs_f64();
        let tag = if sets.is_empty() { format!("{name}-{runs}") } else { format!("{name}-{}", sets.join("-")) };
        save(&rep, &out.join(tag))?;
        let set_args: String = sets.iter().map(|s| format!(" --set {s}")).collect();
        writeln!(md, "\n### {name}{set_args} ({} runs per arm, {wall:.1} s)\n", scale(runs))?;
        writeln!(md, "`altruist experiment {name} --runs {runs}{set_args}`\n\n```text\n{}```", rep.text_table)?;
    }
    print!("{md}");
    Ok(())
}

fn save(report: &ExperimentReport, dir: &Path) -> Result<(), Error> {
    experiment::write_outputs(report, dir)?;
    Ok(())
}

fn corridor_table(md: &mut String, r: &ExperimentReport) -> Result<(), Error> {
    writeln!(
        md,
        "| type | runs | mean | sd | median | 95 % CI of mean | improvement % [95 % CI] | paper % | timeouts | Welch p vs previous |\n\
         |---|---:|---:|---:|---:|---|---|---:|---:|---:|"
    )?;
    let f = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
    for t in r.summary["types"].as_array().cloned().unwrap_or_default() {
        let imp = if t["improvement_ci95_low"].is_null() {
            "—".to_string()
        } else {
            format!(
                "{:.1} [{:.1}, {:.1}]",
                f(&t["improvement_pct"]),
                f(&t["improvement_ci95_low"]),
                f(&t["improvement_ci95_high"])
            )
        };
        let paper = if t["paper_improvement_pct"].is_null() {
            "226 it.".into()
        } else {
            format!("{:.1}", f(&t["paper_improvement_pct"]))
        };
        let p = if t["welch_p_vs_previous"].is_null() {
            "—".into()
        } else {
            format!("{:.1e}", f(&t["welch_p_vs_previous"]))
        };
        writeln!(
            md,
            "| {} | {} | {:.1} | {:.1} | {:.1} | [{:.1}, {:.1}] | {imp} | {paper} | {} | {p} |",
            t["name"].as_str().unwrap_or(""),
            t["runs"],
            f(&t["mean"]),
            f(&t["sd"]),
            f(&t["median"]),
            f(&t["ci95_low"]),
            f(&t["ci95_high"]),
            t["timeouts"],
        )?;
    }
    Ok(())
}
