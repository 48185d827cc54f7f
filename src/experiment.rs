//! `altruist experiment NAME`: runs one of the paper's experiments, prints its table, writes
//! `runs.csv`, `summary.json` and its chart into the output folder.

use std::path::{Path, PathBuf};

use altruist_experiments::experiment::BaseScenario;
use altruist_experiments::provenance::Provenance;
use altruist_experiments::{ExperimentOptions, ExperimentReport, Table, Value};

use crate::args::ExperimentArgs;
use crate::limits::Limits;
use crate::plan::InputError;

/// A checked `experiment`.
#[derive(Debug)]
pub struct ExperimentPlan {
    name: String,
    options: ExperimentOptions,
    json: bool,
    out: PathBuf,
    ui: crate::Ui,
}

impl ExperimentPlan {
    /// Checks the raw arguments.
    pub fn from_args(a: &ExperimentArgs, ui: crate::Ui, limits: &Limits) -> anyhow::Result<ExperimentPlan> {
        if !altruist_experiments::experiment::names().contains(&a.name.as_str()) {
            return Err(InputError(format!(
                "unknown experiment `{}`: expected one of {}",
                a.name,
                altruist_experiments::experiment::names().join(", ")
            ))
            .into());
        }
        if a.runs == Some(0) || a.runs == Some(1) {
            return Err(InputError(format!("--runs {}: expected at least 2 runs", a.runs.unwrap_or(0))).into());
        }
        if a.threads == Some(0) {
            return Err(InputError("--threads 0: expected at least 1 thread".into()).into());
        }
        crate::limits::check_threads(a.threads)?;
        if let Some(runs) = a.runs {
            let bytes = altruist_experiments::limits::experiment_bytes(runs);
            limits.check_memory(&format!("{runs} runs per arm"), bytes)?;
        }
        let base = if a.scenario.is_some() || a.map.map.is_some() {
            if !altruist_experiments::experiment::takes_base(&a.name) {
                return Err(InputError(format!(
                    "the {} experiment builds its own scenario (change it with --set); --scenario and --map go with alpha",
                    a.name
                ))
                .into());
            }
            let name = a.scenario.clone().unwrap_or_else(|| "extractor".into());
            let (mut scenario, mut raster) = crate::plan::load_scenario(&name, limits)?;
            let mut source = name.clone();
            if let Some(m) = &a.map.map {
                scenario.seed = a.seed;
                let (placed, r) = crate::plan::on_map(&scenario, &a.map, limits)?;
                scenario = placed;
                raster = Some(r);
                source = format!("{name} --map {}", m.display());
            }
            Some(BaseScenario { source, scenario, raster })
        } else {
            if a.map.map_image.is_some() || a.map.unknown_free {
                return Err(InputError("--map-image and --unknown-free go with --map FILE".into()).into());
            }
            None
        };
        let options = ExperimentOptions {
            runs: a.runs,
            seed: a.seed,
            threads: a.threads,
            progress: !ui.quiet,
            overrides: a
                .physics
                .map(|p| p.assignment().to_string())
                .into_iter()
                .chain(types_assignment(&a.types))
                .chain(a.set.iter().cloned())
                .collect(),
            modifier: None,
            base,
        };
        let out = a.out.clone().unwrap_or_else(|| Path::new("altruist-out").join(&a.name));
        crate::outputs::check("--out", &out, crate::outputs::Kind::Folder)?;
        // The temporaries and half-renamed sets that killed runs left here (best effort).
        let _ = altruist_io::clean_stale(&out);
        Ok(ExperimentPlan { name: a.name.clone(), options, json: a.json, out, ui })
    }
}

/// `--types a,b` as the knob `experiment.types=a,b` (none without the flag).
fn types_assignment(types: &[crate::args::RobotTypeArg]) -> Option<String> {
    (!types.is_empty()).then(|| {
        let names: Vec<&str> = types.iter().map(|t| t.kind().name()).collect();
        format!("experiment.types={}", names.join(","))
    })
}

/// Runs asked for above which the experiment's time is estimated first (without `--max-time`).
const CALIBRATE_ABOVE_RUNS: u64 = 2_000;

/// Times two runs of every arm, on one thread, and estimates the whole batch from them.
fn check_time(plan: &ExperimentPlan, limits: &Limits) -> anyhow::Result<()> {
    let Some(runs) = plan.options.runs else { return Ok(()) };
    if runs <= CALIBRATE_ABOVE_RUNS && limits.max_time.is_none() {
        return Ok(());
    }
    let trial = ExperimentOptions { runs: Some(2), threads: Some(1), progress: false, ..plan.options.clone() };
    let started = std::time::Instant::now();
    altruist_experiments::experiment::run(&plan.name, &trial).map_err(classify)?;
    let threads = plan.options.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    let cores = threads.min(std::thread::available_parallelism().map_or(1, |n| n.get())).max(1);
    let estimate = started.elapsed().as_secs_f64() / 2.0 * runs as f64 / cores as f64;
    limits.check_time(&format!("{runs} runs per arm"), estimate, &format!("from 2 runs per arm, on {cores} cores"))
}

/// Runs the plan.
pub fn execute(plan: &ExperimentPlan, limits: &Limits) -> anyhow::Result<()> {
    check_time(plan, limits)?;
    if plan.ui.verbose {
        let threads = plan.options.threads.unwrap_or_else(rayon::current_num_threads);
        eprintln!(
            "altruist: experiment `{}`, seed {}, on {threads} threads; results into {}",
            plan.name,
            plan.options.seed,
            plan.out.display()
        );
    }
    let started = std::time::Instant::now();
    let mut report = altruist_experiments::experiment::run(&plan.name, &plan.options).map_err(classify)?;
    let wall = started.elapsed().as_secs_f64();
    let source =
        plan.options.base.as_ref().map_or_else(|| format!("the {} experiment's own", plan.name), |b| b.source.clone());
    let provenance = Provenance::new(&source, &report.scenario, &plan.options.overrides, plan.options.seed);
    if let Some(o) = report.summary.as_object_mut() {
        o.insert("provenance".into(), serde_json::to_value(&provenance)?);
    }
    // runs.csv, summary.json and the chart appear together, or none does.
    let set = altruist_io::Transaction::begin()?;
    // summary.json last: it records the digests of the files beside it.
    altruist_experiments::write_runs_csv(&plan.out, &report.runs)?;
    write_chart(&report, &plan.out)?;
    altruist_experiments::write_summary_json(&plan.out, &report.summary)?;
    let written = crate::run::commit(set)?;
    if plan.json {
        println!("{}", serde_json::to_string(&report.summary)?);
    } else if !plan.ui.quiet {
        println!("{}", report.text_table);
        println!("  {:.2} s wall time", wall);
        for file in written {
            println!("  wrote {}", file.display());
        }
    }
    Ok(())
}

/// Bad overrides and unknown names are the user's input; the rest is not.
fn classify(e: altruist_experiments::ExperimentError) -> anyhow::Error {
    use altruist_experiments::ExperimentError as E;
    match e {
        E::Override(o) => InputError(crate::suggest::override_error(&o)).into(),
        E::Unknown(_) | E::TooFewRuns | E::Controlled { .. } | E::Modifier(_) | E::Sim { .. } | E::BaseNotTaken(_) => {
            InputError(e.to_string()).into()
        }
        other => other.into(),
    }
}

fn column(table: &Table, name: &str) -> Option<usize> {
    table.columns().iter().position(|c| c == name)
}

fn label(v: &Value) -> String {
    match v {
        Value::Text(s) => s.clone(),
        other => other.as_f64().map_or_else(String::new, |x| format!("{x}")),
    }
}

/// Values of `value` grouped by `key`, in order of first appearance.
fn grouped(table: &Table, key: &str, value: &str) -> Vec<(String, Vec<f64>)> {
    let (Some(k), Some(v)) = (column(table, key), column(table, value)) else { return Vec::new() };
    let mut groups: Vec<(String, Vec<f64>)> = Vec::new();
    for row in table.rows() {
        let (Some(kv), Some(x)) = (row.get(k), row.get(v).and_then(Value::as_f64)) else { continue };
        let name = label(kv);
        match groups.iter_mut().find(|(n, _)| *n == name) {
            Some((_, xs)) => xs.push(x),
            None => groups.push((name, vec![x])),
        }
    }
    groups
}

/// The corridor's box plot with the paper's values, or the α curve with its 95 % band.
fn write_chart(report: &ExperimentReport, dir: &Path) -> anyhow::Result<Option<PathBuf>> {
    match report.name.as_str() {
        "corridor" => {
            let types = grouped(&report.runs, "type", "time");
            let path = dir.join("corridor.png");
            altruist_render::corridor_chart(&types, &altruist_render::paper_corridor_marks(), &path)?;
            Ok(Some(path))
        }
        "alpha" => {
            let mut points = Vec::new();
            for (alpha, xs) in grouped(&report.runs, "alpha", "delivered") {
                let s = altruist_experiments::stats::Summary::of(&xs)?;
                let (lo, hi) = s.ci95.map_or((s.mean, s.mean), |c| (c.low, c.high));
                points.push((alpha.parse::<f64>().unwrap_or(0.0), s.mean, lo, hi));
            }
            let path = dir.join("alpha.png");
            altruist_render::alpha_chart(&points, &path)?;
            Ok(Some(path))
        }
        _ => Ok(None),
    }
}
