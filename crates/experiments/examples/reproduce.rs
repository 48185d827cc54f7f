//! Every number of `docs/REPRODUCTION.md`, in one run: the corridor's calibration on both physics,
//! the corridor study on both, its sensitivity to each reading the paper leaves open, and the
//! deadlock, recruitment, extractor and α experiments. Prints the tables as Markdown on stdout
//! (each with the command that reruns it) and writes every experiment's `runs.csv` and
//! `summary.json` under `OUT` (default `reproduce-out/`).
//!
//! ```text
//! cargo run --release -p altruist-experiments --example reproduce -- [OUT] [--quick]
//! ```
//!
//! `--quick` divides every run count by 10, for a smoke test.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use altruist_experiments::corridor::{CORRIDOR_LENGTH, CORRIDOR_LENGTH_PIXEL, Calibration, calibrate};
use altruist_experiments::experiment::{self, ExperimentOptions, ExperimentReport};

type Error = Box<dyn std::error::Error>;

/// One row of the corridor's sensitivity table: a reading changed from its default.
struct Row {
    label: &'static str,
    reading: &'static str,
    sets: &'static [&'static str],
}

const fn row(label: &'static str, reading: &'static str, sets: &'static [&'static str]) -> Row {
    Row { label, reading, sets }
}

/// The sensitivity rows (pixel world, 500 runs a type, seed 11, ORCA left out).
const ROWS: &[Row] = &[
    row("defaults", "every reading as docs/MODEL.md argues it", &[]),
    row("speed: whole cell", "any non-zero V moves a whole cell (the old default)", &["world.pixel_speed=whole-cell"]),
    row("moves: chain", "a line of robots advances as one (the old default)", &["world.pixel_moves=chain"]),
    row(
        "wall: new heading",
        "a walker at a wall draws a new heading (the old default)",
        &["robots.wall_reaction=new-heading"],
    ),
    row(
        "slide heading: keep",
        "an explorer keeps its heading into the wall (the old default)",
        &["extractor.slide_heading=keep"],
    ),
    row(
        "slide heading: wall reaction",
        "a slid explorer reacts as at a cut step (one wall rule for every type)",
        &["extractor.slide_heading=wall-reaction"],
    ),
    row("push: always", "line 8's push at every step near a wall (the old default)", &["model.push=always"]),
    row("signal range 8", "the old corridor range", &["robots.signal_range=8"]),
    row("signal range 2", "signals reach the adjacent robots only", &["robots.signal_range=2"]),
    row("signal range 5", "", &["robots.signal_range=5"]),
    row("eq. 1: direction", "the altruism vector's direction at full speed", &["model.eq1=direction"]),
    row("start area 24", "the robots start spread over the first 24 cells (16)", &["experiment.start_length=24"]),
    row("line 4: continuity", "line 4 compares S, the sign with continuity", &["model.line4=continuity"]),
    row("who emits: relaxing", "a robot whose I relaxes toward 0 keeps emitting it", &["model.emit_relaxing=true"]),
    row(
        "robot reaction: new heading",
        "an explorer blocked by a robot draws a new heading",
        &["robots.robot_reaction=new-heading"],
    ),
    row("safety distance 0.5", "line 8 acts only within half a cell", &["model.obstacle_safety_distance=0.5"]),
    row(
        "start packed",
        "the 30 robots fill the first 10 cells, Fig. 2b's queue from the first step",
        &["experiment.start_length=10"],
    ),
    row(
        "start packed, slide heading: keep",
        "the two readings under which the table is reproduced (§1.5)",
        &["experiment.start_length=10", "extractor.slide_heading=keep"],
    ),
    row(
        "start packed, slide heading: wall reaction",
        "",
        &["experiment.start_length=10", "extractor.slide_heading=wall-reaction"],
    ),
];

/// The start and slide-heading readings under which the corridor table is reproduced (§1.5), and
/// the corridor length calibrated for them on `random` alone.
const PACKED_KEEP: &[&str] = &["experiment.start_length=10", "extractor.slide_heading=keep"];
const PACKED_LENGTH: u32 = 78;

/// Markdown of a calibration on the physics `physics` around `chosen`.
fn calibration(
    md: &mut String,
    physics: &str,
    extra: &[&str],
    lengths: &[u32],
    chosen: u32,
    runs: u64,
) -> Result<(), Error> {
    let mut sets = vec![format!("world.physics={physics}")];
    sets.extend(extra.iter().map(|s| s.to_string()));
    let set_args: String = sets.iter().map(|s| format!(" --set {s}")).collect();
    let list: Vec<String> = lengths.iter().map(u32::to_string).collect();
    let with = if extra.is_empty() { String::new() } else { format!(", {}", extra.join(", ")) };
    writeln!(md, "\n#### Calibration on the {physics} world{with} (random alone, seed 2000, {runs} runs a length)\n")?;
    writeln!(
        md,
        "`cargo run --release -p altruist-experiments --example calibrate_corridor -- --runs {runs} --seed 2000{set_args} {}`\n",
        list.join(" ")
    )?;
    writeln!(md, "| length | mean | 95 % CI | median | timeouts |\n|---:|---:|---|---:|---:|")?;
    for Calibration { length, summary: s, timeouts, .. } in calibrate(lengths, runs, 2000, None, &sets)? {
        let ci = s.ci95.map_or(String::new(), |c| format!("[{:.1}, {:.1}]", c.low, c.high));
        let mark = if length == chosen { " **(chosen)**" } else { "" };
        writeln!(md, "| {length}{mark} | {:.1} | {ci} | {:.1} | {timeouts} |", s.mean, s.median)?;
    }
    Ok(())
}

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

    // 1. Calibration (random alone) on both physics.
    calibration(&mut md, "pixel", &[], &[90, 91, 92, 93, 94], CORRIDOR_LENGTH_PIXEL, scale(2000))?;
    calibration(&mut md, "continuous", &[], &[51, 52, 53, 54, 55], CORRIDOR_LENGTH, scale(2000))?;

    // 2. The corridor study on both physics, at the issue's command; one thread gives the same.
    for physics in ["pixel", "continuous"] {
        let opts = ExperimentOptions {
            runs: Some(scale(2000)),
            seed: 11,
            overrides: vec![format!("world.physics={physics}")],
            ..ExperimentOptions::default()
        };
        let t = Instant::now();
        let corridor = experiment::run("corridor", &opts)?;
        let wall = t.elapsed().as_secs_f64();
        save(&corridor, &out.join(format!("corridor-{physics}")))?;
        let flag = if physics == "pixel" { String::new() } else { " --physics continuous".into() };
        writeln!(md, "\n#### Corridor study, {physics} world ({wall:.1} s)\n")?;
        writeln!(md, "`altruist experiment corridor --runs 2000 --seed 11{flag}`\n")?;
        corridor_table(&mut md, &corridor)?;
    }
    let few = ExperimentOptions { runs: Some(scale(200)), seed: 11, ..ExperimentOptions::default() };
    let (a, b) = (
        experiment::run("corridor", &few)?,
        experiment::run("corridor", &ExperimentOptions { threads: Some(1), ..few.clone() })?,
    );
    let same = a.summary == b.summary && a.runs.to_csv() == b.runs.to_csv();
    writeln!(
        md,
        "\n`--threads 1` gives {} `summary.json` and `runs.csv` as the default threads ({} runs a type).",
        if same { "the same" } else { "**different**" },
        scale(200)
    )?;

    // 3. Sensitivity, on the pixel world.
    writeln!(md, "\n#### Corridor sensitivity (pixel world, {} runs a type, seed 11, ORCA left out)\n", scale(500))?;
    writeln!(
        md,
        "| reading changed | random mean [95 % CI] | sliding % | altruism-goal % | repulsion % | means | order | command |\n\
         |---|---|---|---|---|---|---|---|"
    )?;
    for r in ROWS {
        let mut overrides: Vec<String> = r.sets.iter().map(|s| s.to_string()).collect();
        overrides.push("experiment.orca=false".into());
        let o = ExperimentOptions { runs: Some(scale(500)), seed: 11, overrides, ..ExperimentOptions::default() };
        let mut cmd = String::from("`altruist experiment corridor --seed 11 --set experiment.orca=false");
        for s in r.sets {
            write!(cmd, " --set {s}")?;
        }
        cmd.push('`');
        let label = if r.reading.is_empty() { r.label.to_string() } else { format!("{} — {}", r.label, r.reading) };
        match experiment::run("corridor", &o) {
            Ok(rep) => {
                save(&rep, &out.join("sensitivity").join(r.label.replace([' ', ':', ',', '.'], "_")))?;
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
                writeln!(
                    md,
                    "| {label} | {:.1} [{:.1}, {:.1}] | {} | {} | {} | {} | {} | {cmd} |",
                    f(&ty[0]["mean"]),
                    f(&ty[0]["ci95_low"]),
                    f(&ty[0]["ci95_high"]),
                    imp(&ty[1]),
                    imp(&ty[2]),
                    imp(&ty[3]),
                    means.join(" / "),
                    if rep.summary["order_as_paper"] == true { "yes" } else { "no" },
                )?;
            }
            Err(e) => writeln!(md, "| {label} | not measurable: {e} | | | | | | {cmd} |")?,
        }
    }

    // 3b. The table under the packed start and the kept heading, on a corridor calibrated for them.
    calibration(&mut md, "pixel", &PACKED_KEEP[..1], &[74, 75, 76, 77, 78], PACKED_LENGTH, scale(2000))?;
    let length = format!("world.map.length={PACKED_LENGTH}");
    let mut overrides: Vec<String> = PACKED_KEEP.iter().map(|s| s.to_string()).collect();
    overrides.push(length.clone());
    let opts = ExperimentOptions { runs: Some(scale(2000)), seed: 11, overrides, ..ExperimentOptions::default() };
    let t = Instant::now();
    let packed = experiment::run("corridor", &opts)?;
    let wall = t.elapsed().as_secs_f64();
    save(&packed, &out.join("corridor-packed-keep"))?;
    let set_args: String = PACKED_KEEP.iter().chain([&length.as_str()]).map(|s| format!(" --set {s}")).collect();
    writeln!(md, "\n#### Corridor study, pixel world, packed start and kept heading ({wall:.1} s)\n")?;
    writeln!(md, "`altruist experiment corridor --runs 2000 --seed 11{set_args}`\n")?;
    corridor_table(&mut md, &packed)?;

    // 4. The other experiments, on both physics where they run on either.
    for (name, sets, runs) in [
        ("deadlock", &[][..], 200),
        ("deadlock", &["world.physics=continuous"][..], 200),
        ("recruitment", &[][..], 200),
        ("recruitment", &["world.physics=continuous"][..], 200),
        ("extractor", &[][..], 10),
        ("extractor", &["extractor.slide_heading=keep"][..], 10),
        ("alpha", &[][..], 40),
        ("alpha", &["world.physics=pixel"][..], 40),
        ("alpha", &["robots.count=100"][..], 40),
        ("orca", &[][..], 20),
        // Not in the paper: signals lost or late (the corridor on pixels, the extractor on discs).
        ("network", &[][..], 200),
        ("network", &["world.physics=continuous", "experiment.extractor=false"][..], 200),
        ("network", &["world.physics=pixel", "experiment.corridor=false"][..], 200),
        (
            "network",
            &[
                "world.physics=continuous",
                "experiment.loss=0,0.9,1",
                "experiment.delay=0,16",
                "experiment.range=0.5,1,2",
            ][..],
            200,
        ),
    ] {
        let o = ExperimentOptions {
            runs: Some(scale(runs)),
            seed: 11,
            overrides: sets.iter().map(|s: &&str| s.to_string()).collect(),
            ..ExperimentOptions::default()
        };
        let t = Instant::now();
        let rep = experiment::run(name, &o)?;
        let wall = t.elapsed().as_secs_f64();
        let tag = if sets.is_empty() { format!("{name}-{runs}") } else { format!("{name}-{}", sets.join("-")) };
        save(&rep, &out.join(tag))?;
        let set_args: String = sets.iter().map(|s| format!(" --set {s}")).collect();
        writeln!(md, "\n#### {name}{set_args} ({} runs per arm, {wall:.1} s)\n", scale(runs))?;
        writeln!(
            md,
            "`altruist experiment {name} --runs {runs} --seed 11{set_args}`\n\n```text\n{}```",
            rep.text_table
        )?;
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
