//! Parameter sweeps: a grid over any scenario keys × seeded repetitions, run in parallel, split
//! into shards that run anywhere and merge back byte for byte.
//!
//! The grid is the product of the varied keys' values (the first key varies slowest); run `i` of
//! every point is seeded `run_seed(seed, i)` ([`crate::seeding`]), so the points are paired and a
//! run's result depends on its point and `i` alone: the same files for any thread count and any
//! split into shards. Global run `g` is run `g % runs` of point `g / runs`; shard `I/N` takes a
//! contiguous slice of the global runs.
//!
//! ```
//! use altruist_experiments::sweep::{self, Axis, SweepOptions, SweepPlan, SweepSpec};
//! use altruist_sim::Scenario;
//!
//! let mut scenario = Scenario::builtin("extractor").unwrap();
//! scenario.steps = 20;
//! scenario.robots.count = 8;
//! let spec = SweepSpec {
//!     scenario_source: "extractor".into(),
//!     scenario,
//!     overrides: vec![],
//!     vary: vec![Axis::parse("model.alpha=0:1:0.5")?],
//!     runs: 2,
//!     seed: 1,
//!     measures: vec!["delivered".into(), "mean_personal".into()],
//!     until: None,
//! };
//! let plan = SweepPlan::new(spec, None)?;
//! let result = sweep::run(&plan, &SweepOptions::default())?;
//! assert_eq!(result.records.len(), 6);
//! assert_eq!(sweep::runs_table(&plan, &result.records)?.rows().len(), 6);
//! # Ok::<(), altruist_experiments::sweep::SweepError>(())
//! ```

pub mod plan;

use std::collections::BTreeMap;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use altruist_sim::{Metrics, Simulation};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::measures::Stats;
use crate::output::{OutputError, Table, Value, write_atomic};
use crate::provenance::Provenance;
use crate::seeding::run_seed;

pub use plan::{Axis, DEFAULT_MEASURES, MEASURE_NAMES, Measure, Shard, StopCondition, SweepPlan, SweepSpec};

/// Why a sweep cannot be planned, run or merged. Every variant but [`SweepError::Io`],
/// [`SweepError::Sim`] and [`SweepError::Output`] is the caller's input.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// A `--vary` that cannot be read.
    #[error("--vary `{text}`: {why}")]
    Vary {
        /// As given.
        text: String,
        /// What is wrong.
        why: String,
    },
    /// An unknown or repeated measure.
    #[error("--measure `{name}`: {why}")]
    Measure {
        /// As given.
        name: String,
        /// What is wrong.
        why: String,
    },
    /// A bad stop condition.
    #[error("--until `{text}`: {why}")]
    Until {
        /// As given.
        text: String,
        /// What is wrong.
        why: String,
    },
    /// Zero runs per point.
    #[error("--runs 0: expected at least 1 run per point")]
    Runs,
    /// Too many points or runs.
    #[error("the sweep is too big: {0}")]
    TooBig(String),
    /// The base scenario is not valid.
    #[error("the base scenario: {0}")]
    Scenario(String),
    /// A bad shard.
    #[error("{0}")]
    Shard(String),
    /// Shards that do not make one complete sweep.
    #[error("sweep merge: {0}")]
    Merge(String),
    /// Zero threads.
    #[error("--threads 0: expected at least 1 thread")]
    Threads,
    /// A run's simulation could not be built.
    #[error("point {point}, run {run} (seed {seed}): {message}")]
    Sim {
        /// Point.
        point: usize,
        /// Run.
        run: u64,
        /// Seed.
        seed: u64,
        /// What failed.
        message: String,
    },
    /// A file could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// A file or folder could not be read.
    #[error("{path}: {message}")]
    Io {
        /// Path.
        path: PathBuf,
        /// What failed.
        message: String,
    },
}

impl SweepError {
    /// Whether this is the caller's input (exit code 2 in the command line).
    pub fn is_input(&self) -> bool {
        !matches!(self, SweepError::Io { .. } | SweepError::Sim { .. } | SweepError::Output(_))
    }
}

/// How to run a sweep (nothing here changes its results).
#[derive(Clone, Debug, Default)]
pub struct SweepOptions {
    /// Worker threads; `None`: one per core.
    pub threads: Option<usize>,
    /// Only this shard's runs; `None`: all of them.
    pub shard: Option<Shard>,
    /// A progress bar on stderr (done/total, runs per second, time left), drawn only on a terminal.
    pub progress: bool,
}

/// One run's result.
#[derive(Clone, Debug, PartialEq)]
pub struct RunRecord {
    /// Point index in the grid.
    pub point: usize,
    /// Run index within the point.
    pub run: u64,
    /// Its seed.
    pub seed: u64,
    /// One value per measure (`Missing` when it did not happen, e.g. no arrival).
    pub values: Vec<Value>,
}

/// What [`run`] produced: the records of the runs it ran, in global run order.
#[derive(Clone, Debug)]
pub struct SweepResult {
    /// Records, in global order.
    pub records: Vec<RunRecord>,
    /// Wall time, seconds.
    pub wall_seconds: f64,
}

/// Runs the plan's runs (those of `opts.shard`, or all) in parallel; results in global order.
pub fn run(plan: &SweepPlan, opts: &SweepOptions) -> Result<SweepResult, SweepError> {
    let total = plan.total_runs();
    let (start, end) = opts.shard.map_or((0, total), |s| s.range(total));
    let mut builder = rayon::ThreadPoolBuilder::new();
    match opts.threads {
        Some(0) => return Err(SweepError::Threads),
        Some(n) => builder = builder.num_threads(n),
        None => {}
    }
    let pool = builder.build().map_err(|e| SweepError::Io { path: PathBuf::new(), message: e.to_string() })?;
    let bar = progress_bar(opts.progress, end - start);
    let started = Instant::now();
    let records = pool.install(|| {
        (start..end)
            .into_par_iter()
            .map(|g| {
                let r = run_one(plan, g);
                bar.inc(1);
                r
            })
            .collect::<Result<Vec<_>, _>>()
    });
    bar.finish_and_clear();
    Ok(SweepResult { records: records?, wall_seconds: started.elapsed().as_secs_f64() })
}

fn progress_bar(show: bool, len: u64) -> ProgressBar {
    if !(show && std::io::stderr().is_terminal()) {
        return ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::hidden());
    }
    let bar = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    let style =
        ProgressStyle::with_template("sweep [{elapsed_precise}] {wide_bar} {pos}/{len} runs, {per_sec}, eta {eta}")
            .unwrap_or_else(|_| ProgressStyle::default_bar());
    bar.set_style(style);
    bar
}

/// Global run `g`: run `g % runs` of point `g / runs`.
fn run_one(plan: &SweepPlan, g: u64) -> Result<RunRecord, SweepError> {
    let runs = plan.spec().runs;
    let point = (g / runs) as usize;
    let run = g % runs;
    let seed = run_seed(plan.spec().seed, run);
    let mut scenario = plan.points()[point].clone();
    scenario.seed = seed;
    let failed = |e: altruist_sim::SimError| SweepError::Sim { point, run, seed, message: e.to_string() };
    let m = if scenario.robots.robot_type.is_some_and(altruist_sim::RobotKind::is_orca) {
        let built = match plan.raster() {
            Some(r) => altruist_orca::Orca::simulation_on(&scenario, r.clone()),
            None => altruist_orca::Orca::simulation(&scenario),
        };
        run_to_end(plan, &scenario, built.map_err(failed)?)
    } else {
        let built = match plan.raster() {
            Some(r) => Simulation::with_raster(&scenario, r.clone()),
            None => Simulation::new(&scenario),
        };
        run_to_end(plan, &scenario, built.map_err(failed)?)
    };
    Ok(RunRecord { point, run, seed, values: m })
}

/// Steps `sim` (the paper's robots or ORCA's) to the horizon or the stop condition; its measures.
fn run_to_end<B: altruist_sim::ExtractorRobots>(
    plan: &SweepPlan,
    scenario: &altruist_sim::Scenario,
    mut sim: Simulation<B>,
) -> Vec<Value> {
    // Runs are the parallel unit; the result is the same to the bit either way.
    sim.set_parallel(false);
    let thresholds: Vec<f64> = plan
        .measures()
        .iter()
        .filter_map(|m| if let Measure::TimeToDeliver(x) = m { Some(*x) } else { None })
        .collect();
    let mut reached: Vec<Option<u64>> = vec![None; thresholds.len()];
    for _ in 0..scenario.steps {
        sim.step(&mut ());
        let m = sim.metrics();
        for (r, x) in reached.iter_mut().zip(&thresholds) {
            if r.is_none() && m.delivered >= *x {
                *r = Some(m.step);
            }
        }
        let stop = match plan.until() {
            None => false,
            Some(StopCondition::FirstArrival) => m.first_arrival.is_some(),
            Some(StopCondition::Delivered(x)) => m.delivered >= x,
            Some(StopCondition::MinesEmpty) => m.mine_volume_left <= 0.0,
        };
        if stop {
            break;
        }
    }
    let m = *sim.metrics();
    let mut next_threshold = reached.into_iter();
    plan.measures().iter().map(|k| value_of(*k, &m, &mut next_threshold)).collect()
}

fn value_of(measure: Measure, m: &Metrics, reached: &mut impl Iterator<Item = Option<u64>>) -> Value {
    match measure {
        Measure::Delivered => m.delivered.into(),
        Measure::Extracted => m.extracted.into(),
        Measure::Carried => m.carried.into(),
        Measure::MineVolumeLeft => m.mine_volume_left.into(),
        Measure::FirstArrival => m.first_arrival.into(),
        Measure::MeanPersonal => m.mean_personal.into(),
        Measure::MeanInteractive => m.mean_interactive.into(),
        Measure::Exhausted => m.exhausted.into(),
        Measure::Overlaps => m.overlaps.into(),
        Measure::AtMines => m.at_mines.into(),
        Measure::Emitting => m.emitting.into(),
        Measure::StepsRun => m.step.into(),
        Measure::TimeToDeliver(_) => reached.next().flatten().into(),
    }
}

/// A varied value as a CSV/JSON cell: a number when it reads as one, else text.
fn cell(text: &str) -> Value {
    if let Ok(i) = text.parse::<i64>() {
        return Value::Int(i);
    }
    match text.parse::<f64>() {
        Ok(x) if x.is_finite() => Value::Float(x),
        _ => match text {
            "true" => Value::Bool(true),
            "false" => Value::Bool(false),
            _ => Value::Text(text.to_owned()),
        },
    }
}

/// The fixed columns of `runs.csv` before the varied keys.
const HEAD: [&str; 3] = ["point", "run", "seed"];

/// `runs.csv`: one row per run: point, run, seed, every varied key, every measure.
pub fn runs_table(plan: &SweepPlan, records: &[RunRecord]) -> Result<Table, SweepError> {
    let columns = HEAD
        .iter()
        .map(|c| c.to_string())
        .chain(plan.spec().vary.iter().map(|a| a.key.clone()))
        .chain(plan.spec().measures.iter().cloned());
    let mut table = Table::new(columns)?;
    for r in records {
        let mut row: Vec<Value> = vec![r.point.into(), r.run.into(), r.seed.into()];
        row.extend(plan.values_of(r.point).into_iter().map(cell));
        row.extend(r.values.iter().cloned());
        table.push_row(row)?;
    }
    Ok(table)
}

/// A measure over one point's runs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MeasureSummary {
    /// Runs where it did not happen (no arrival, never delivered that much).
    pub missing: usize,
    /// Mean, sd, median and the 95 % interval of the mean over the others.
    #[serde(flatten)]
    pub stats: Stats,
}

/// One point of the grid in `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PointSummary {
    /// Its index (the `point` column of `runs.csv`).
    pub point: usize,
    /// Its varied values by key.
    pub values: BTreeMap<String, Value>,
    /// Runs.
    pub runs: usize,
    /// Each measure by name.
    pub measures: BTreeMap<String, MeasureSummary>,
}

/// The sweep's own part of `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepHeader {
    /// Ties shards to one sweep.
    pub plan_hash: String,
    /// The varied keys and values.
    pub vary: Vec<Axis>,
    /// Runs per point.
    pub runs_per_point: u64,
    /// Points.
    pub points: usize,
    /// Points × runs.
    pub total_runs: u64,
    /// Horizon of every run (unless varied).
    pub steps: u64,
    /// Stop condition.
    pub until: Option<String>,
    /// Measures, in column order.
    pub measures: Vec<String>,
    /// The seeding rule.
    pub seeding: &'static str,
}

/// `summary.json` of a sweep: provenance, the sweep, one entry per point. No timings: they go to
/// `timing.json`, so that the same sweep gives the same file on any machine and any split.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepSummary {
    /// Version, commit, resolved scenario, overrides, seed.
    pub provenance: Provenance,
    /// The sweep.
    pub sweep: SweepHeader,
    /// Per point.
    pub points: Vec<PointSummary>,
}

/// The summary of `records` (all of the plan's runs).
pub fn summary(plan: &SweepPlan, records: &[RunRecord]) -> SweepSummary {
    let spec = plan.spec();
    let mut points: Vec<PointSummary> = (0..plan.points().len())
        .map(|p| PointSummary {
            point: p,
            values: spec.vary.iter().zip(plan.values_of(p)).map(|(a, v)| (a.key.clone(), cell(v))).collect(),
            runs: 0,
            measures: BTreeMap::new(),
        })
        .collect();
    let mut samples: Vec<Vec<Vec<f64>>> = vec![vec![Vec::new(); spec.measures.len()]; points.len()];
    let mut missing: Vec<Vec<usize>> = vec![vec![0; spec.measures.len()]; points.len()];
    for r in records {
        points[r.point].runs += 1;
        for (k, v) in r.values.iter().enumerate() {
            match v.as_f64() {
                Some(x) => samples[r.point][k].push(x),
                None => missing[r.point][k] += 1,
            }
        }
    }
    for (p, point) in points.iter_mut().enumerate() {
        for (k, name) in spec.measures.iter().enumerate() {
            point
                .measures
                .insert(name.clone(), MeasureSummary { missing: missing[p][k], stats: Stats::of(&samples[p][k]) });
        }
    }
    SweepSummary {
        provenance: Provenance::new(&spec.scenario_source, &spec.scenario, &spec.overrides, spec.seed),
        sweep: SweepHeader {
            plan_hash: plan.hash().to_owned(),
            vary: spec.vary.clone(),
            runs_per_point: spec.runs,
            points: plan.points().len(),
            total_runs: plan.total_runs(),
            steps: spec.scenario.steps,
            until: spec.until.clone(),
            measures: spec.measures.clone(),
            seeding: "run i of every point is seeded run_seed(seed, i) (SplitMix64): points are paired",
        },
        points,
    }
}

/// A chart's lines: `(label, points)`, points `(x, mean, low, high)`.
pub type ChartLines = Vec<(String, Vec<(f64, f64, f64, f64)>)>;

/// Per measure, the points against the first varied key: one line per combination of the other
/// keys (labelled `key=value, …`), each point `(x, mean, low, high)` with the 95 % interval
/// (points whose first value is not a number, or with no value, are left out).
pub fn chart_points(summary: &SweepSummary) -> Vec<(String, ChartLines)> {
    let Some(first) = summary.sweep.vary.first() else { return Vec::new() };
    let others: Vec<&str> = summary.sweep.vary[1..].iter().map(|a| a.key.as_str()).collect();
    summary
        .sweep
        .measures
        .iter()
        .map(|name| {
            let mut lines: ChartLines = Vec::new();
            for p in &summary.points {
                let label = others
                    .iter()
                    .map(|k| format!("{k}={}", p.values.get(*k).map_or(String::new(), value_text)))
                    .collect::<Vec<_>>()
                    .join(", ");
                let point = (|| {
                    let x = p.values.get(&first.key).and_then(Value::as_f64)?;
                    let s = p.measures.get(name)?.stats;
                    let m = s.mean?;
                    Some((x, m, s.ci95_low.unwrap_or(m), s.ci95_high.unwrap_or(m)))
                })();
                let Some(point) = point else { continue };
                match lines.iter_mut().find(|(l, _)| *l == label) {
                    Some((_, pts)) => pts.push(point),
                    None => lines.push((label, vec![point])),
                }
            }
            (name.clone(), lines)
        })
        .collect()
}

fn value_text(v: &Value) -> String {
    match v {
        Value::Text(t) => t.clone(),
        Value::Bool(b) => b.to_string(),
        Value::Int(i) => i.to_string(),
        Value::UInt(u) => u.to_string(),
        Value::Float(x) => x.to_string(),
        Value::Missing => String::new(),
    }
}

/// Writes `runs.csv` and `summary.json` of a complete sweep into `dir` (created), each whole.
pub fn write_outputs(plan: &SweepPlan, records: &[RunRecord], dir: &Path) -> Result<SweepSummary, SweepError> {
    let table = runs_table(plan, records)?;
    let summary = summary(plan, records);
    crate::output::write_runs_csv(dir, &table)?;
    crate::output::write_summary_json(dir, &summary)?;
    Ok(summary)
}

/// `timing.json`: what the machine did, kept out of `summary.json`.
#[derive(Clone, Debug, Serialize)]
pub struct Timing {
    /// Runs done by this process.
    pub runs: usize,
    /// Wall time, seconds.
    pub wall_seconds: f64,
    /// Runs per second.
    pub runs_per_second: f64,
    /// Threads asked for (`null`: one per core).
    pub threads: Option<usize>,
}

/// Writes `timing.json` into `dir`.
pub fn write_timing(result: &SweepResult, threads: Option<usize>, dir: &Path) -> Result<PathBuf, SweepError> {
    let t = Timing {
        runs: result.records.len(),
        wall_seconds: result.wall_seconds,
        runs_per_second: if result.wall_seconds > 0.0 {
            result.records.len() as f64 / result.wall_seconds
        } else {
            0.0
        },
        threads,
    };
    let mut text = serde_json::to_string_pretty(&t).map_err(OutputError::Json)?;
    text.push('\n');
    let text = altruist_io::digest::seal_json(&text);
    let path = dir.join("timing.json");
    write_atomic(&path, text.as_bytes())?;
    Ok(path)
}

/// A shard's manifest, written after its rows: present means complete.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardManifest {
    /// Plan hash.
    pub plan_hash: String,
    /// Which shard.
    pub shard: Shard,
    /// Its global runs `[start, end)`.
    pub start: u64,
    /// End (exclusive).
    pub end: u64,
    /// Name of its rows file in the same folder.
    pub rows: String,
    /// The whole sweep, so that a merge needs nothing else.
    pub spec: SweepSpec,
    /// SHA-256 of the rows file, header included (absent in manifests of older versions, which
    /// `merge` refuses).
    #[serde(default)]
    pub rows_sha256: Option<String>,
    /// The first 16 hex digits of the SHA-256 of each row (its line without the newline), in
    /// order: what names the row that changed.
    #[serde(default)]
    pub row_sha256: Vec<String>,
    /// The manifest's own seal ([`altruist_io::digest::seal_json`]), written after the rest.
    #[serde(default, skip_serializing)]
    pub self_sha256: Option<String>,
}

/// The digest of one row, as the manifest records it.
fn row_digest(line: &str) -> String {
    altruist_io::digest::sha256_hex(line.as_bytes())[..16].to_owned()
}

/// File names of shard `s`: its manifest and its rows.
pub fn shard_files(s: Shard) -> (String, String) {
    let stem = format!("shard-{:05}-of-{:05}", s.index, s.count);
    (format!("{stem}.json"), format!("{stem}.csv"))
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> SweepError + '_ {
    move |e| SweepError::Io { path: path.to_path_buf(), message: e.to_string() }
}

/// Whether shard `s` of `plan` is already complete in `dir` (a manifest of the same plan whose
/// rows file is there with every row).
pub fn shard_done(plan: &SweepPlan, s: Shard, dir: &Path) -> bool {
    let (manifest, _) = shard_files(s);
    let Ok(text) = std::fs::read_to_string(dir.join(manifest)) else { return false };
    let Ok(m) = serde_json::from_str::<ShardManifest>(&text) else { return false };
    m.plan_hash == plan.hash() && m.shard == s && read_rows(plan, dir, &m).is_ok()
}

/// Writes shard `s`'s rows then its manifest into `dir` (created), each whole.
pub fn write_shard(plan: &SweepPlan, s: Shard, records: &[RunRecord], dir: &Path) -> Result<PathBuf, SweepError> {
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let (manifest, rows) = shard_files(s);
    let (start, end) = s.range(plan.total_runs());
    let csv = runs_table(plan, records)?.to_csv();
    write_atomic(&dir.join(&rows), csv.as_bytes())?;
    let m = ShardManifest {
        plan_hash: plan.hash().to_owned(),
        shard: s,
        start,
        end,
        rows,
        spec: plan.spec().clone(),
        rows_sha256: Some(altruist_io::digest::sha256_hex(csv.as_bytes())),
        row_sha256: csv.lines().skip(1).map(row_digest).collect(),
        self_sha256: None,
    };
    let mut text = serde_json::to_string_pretty(&m).map_err(OutputError::Json)?;
    text.push('\n');
    let text = altruist_io::digest::seal_json(&text);
    let path = dir.join(manifest);
    write_atomic(&path, text.as_bytes())?;
    Ok(path)
}

/// Reads back a shard's rows, checking each against the plan (indices, seeds, varied values).
fn read_rows(plan: &SweepPlan, dir: &Path, m: &ShardManifest) -> Result<Vec<RunRecord>, SweepError> {
    let path = dir.join(&m.rows);
    let text = std::fs::read_to_string(&path).map_err(io(&path))?;
    let bad = |line: usize, why: &str| SweepError::Merge(format!("{}:{line}: {why}", path.display()));
    let shard = format!("shard {}/{}", m.shard.index, m.shard.count);
    let Some(want) = &m.rows_sha256 else {
        return Err(SweepError::Merge(format!(
            "{shard}: its manifest records no rows_sha256 (written by an older altruist): run the shard again"
        )));
    };
    if altruist_io::digest::sha256_hex(text.as_bytes()) != *want {
        // Name the row that changed, when the rows' own digests tell.
        let changed =
            text.lines().skip(1).enumerate().find(|(k, line)| m.row_sha256.get(*k) != Some(&row_digest(line)));
        return Err(SweepError::Merge(match changed {
            Some((k, _)) => format!(
                "{shard}: {}:{}: row {} (global run {}) differs from what the shard wrote (SHA-256 mismatch)",
                path.display(),
                k + 2,
                k + 1,
                m.start + k as u64
            ),
            None => {
                format!("{shard}: {}: the file differs from what the shard wrote (SHA-256 mismatch)", path.display())
            }
        }));
    }
    let mut lines = text.lines();
    let header = runs_table(plan, &[])?.to_csv();
    if lines.next() != header.lines().next() {
        return Err(bad(1, "the header does not match the sweep"));
    }
    let runs = plan.spec().runs;
    let axes = plan.spec().vary.len();
    let mut records = Vec::new();
    for (k, line) in lines.enumerate() {
        let n = k + 2;
        let g = m.start + k as u64;
        if g >= m.end {
            return Err(bad(n, "more rows than the shard has runs"));
        }
        let fields: Vec<&str> = line.split(',').collect();
        if fields.len() != HEAD.len() + axes + plan.measures().len() {
            return Err(bad(n, "wrong number of fields"));
        }
        let point = (g / runs) as usize;
        let run = g % runs;
        let seed = run_seed(plan.spec().seed, run);
        if fields[..3] != [point.to_string(), run.to_string(), seed.to_string()] {
            return Err(bad(n, "point, run or seed out of order"));
        }
        let mut values = Vec::with_capacity(plan.measures().len());
        for (f, measure) in fields[HEAD.len() + axes..].iter().zip(plan.measures()) {
            let v = match (*f, measure.is_integer()) {
                ("", _) => Value::Missing,
                (f, true) => Value::UInt(f.parse().map_err(|_| bad(n, "not a whole number"))?),
                (f, false) => Value::Float(f.parse().map_err(|_| bad(n, "not a number"))?),
            };
            values.push(v);
        }
        records.push(RunRecord { point, run, seed, values });
    }
    if records.len() as u64 != m.end - m.start {
        return Err(bad(text.lines().count(), "fewer rows than the shard has runs"));
    }
    Ok(records)
}

/// Reads every shard manifest in `dirs`, checks they belong to one sweep with no shard missing or
/// duplicated, and returns the plan and all the records in global order.
pub fn merge(dirs: &[PathBuf]) -> Result<(SweepPlan, Vec<RunRecord>), SweepError> {
    let mut found: Vec<(PathBuf, ShardManifest)> = Vec::new();
    for dir in dirs {
        let entries = std::fs::read_dir(dir).map_err(|e| SweepError::Merge(format!("{}: {e}", dir.display())))?;
        let mut names: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.file_name().and_then(|n| n.to_str()).is_some_and(|n| n.starts_with("shard-") && n.ends_with(".json"))
            })
            .collect();
        names.sort();
        for path in names {
            let text = std::fs::read_to_string(&path).map_err(io(&path))?;
            let m: ShardManifest = serde_json::from_str(&text)
                .map_err(|e| SweepError::Merge(format!("{}: not a shard manifest: {e}", path.display())))?;
            found.push((dir.clone(), m));
        }
    }
    let Some((_, first)) = found.first() else {
        return Err(SweepError::Merge(format!(
            "no shard found in {}",
            dirs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>().join(", ")
        )));
    };
    let hash = first.plan_hash.clone();
    let count = first.shard.count;
    if let Some((dir, other)) = found.iter().find(|(_, m)| m.plan_hash != hash) {
        return Err(SweepError::Merge(format!(
            "{}: shard {}/{} is of another sweep (plan {} ≠ {hash})",
            dir.display(),
            other.shard.index,
            other.shard.count,
            other.plan_hash
        )));
    }
    if let Some((_, other)) = found.iter().find(|(_, m)| m.shard.count != count) {
        return Err(SweepError::Merge(format!("shards split {count} ways and {} ways are mixed", other.shard.count)));
    }
    let mut by_index: Vec<Option<&(PathBuf, ShardManifest)>> = vec![None; count as usize];
    for f in &found {
        let slot = &mut by_index[f.1.shard.index as usize];
        if slot.is_some() {
            return Err(SweepError::Merge(format!("shard {}/{count} is there twice", f.1.shard.index)));
        }
        *slot = Some(f);
    }
    let missing: Vec<String> =
        by_index.iter().enumerate().filter(|(_, f)| f.is_none()).map(|(i, _)| format!("{i}/{count}")).collect();
    if !missing.is_empty() {
        return Err(SweepError::Merge(format!("missing shard {}", missing.join(", "))));
    }
    let spec = first.spec.clone();
    if spec.hash() != hash {
        return Err(SweepError::Merge("the manifest's plan does not match its hash".into()));
    }
    let plan = SweepPlan::new(spec, None)?;
    let mut records = Vec::with_capacity(plan.total_runs() as usize);
    for (dir, m) in by_index.into_iter().flatten() {
        if (m.start, m.end) != m.shard.range(plan.total_runs()) {
            return Err(SweepError::Merge(format!("shard {}/{count}: wrong run range", m.shard.index)));
        }
        records.extend(read_rows(&plan, dir, m)?);
    }
    Ok((plan, records))
}
