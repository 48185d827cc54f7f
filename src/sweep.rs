//! `altruist sweep` and `altruist sweep merge`: the arguments (and a sweep file) into a checked
//! [`SweepPlan`], then the library's sweep; `--slurm` writes job scripts instead of running.

use std::path::{Path, PathBuf};

use altruist_experiments::sweep::{
    self, Axis, DEFAULT_MEASURES, Shard, SweepError, SweepOptions, SweepPlan, SweepSpec,
};
use serde::Deserialize;

use crate::args::{MapArgs, SweepArgs, SweepCommand};
use crate::plan::{InputError, load_scenario, on_map};

fn bad(message: impl Into<String>) -> anyhow::Error {
    InputError(message.into()).into()
}

/// Input errors of the library are the user's; the rest are not.
fn classify(e: SweepError) -> anyhow::Error {
    if e.is_input() { bad(e.to_string()) } else { e.into() }
}

/// A sweep file: the same settings as the options, e.g.
/// `vary = ["model.alpha=0:1:0.25"]`, `runs = 8`, `steps = 500`.
#[derive(Debug, Default, Deserialize)]
#[serde(default, deny_unknown_fields)]
struct SweepFile {
    scenario: Option<String>,
    map: Option<PathBuf>,
    set: Vec<String>,
    vary: Vec<String>,
    runs: Option<u64>,
    seed: Option<u64>,
    steps: Option<u64>,
    until: Option<String>,
    measures: Vec<String>,
}

/// A checked `sweep`.
pub struct SweepJob {
    plan: SweepPlan,
    threads: Option<usize>,
    shard: Option<Shard>,
    out: PathBuf,
    slurm: Option<(u64, Vec<String>)>,
    json: bool,
}

impl SweepJob {
    /// Checks the arguments and builds the plan (every point's scenario): nothing is written.
    pub fn from_args(a: &SweepArgs, limits: &crate::limits::Limits) -> anyhow::Result<SweepJob> {
        let file = match &a.file {
            Some(path) => {
                let text = std::fs::read_to_string(path).map_err(|e| bad(format!("{}: {e}", path.display())))?;
                let f: SweepFile =
                    toml::from_str(&text).map_err(|e| bad(format!("{}: {}", path.display(), e.message())))?;
                let near = |p: &str| -> String {
                    let dir = path.parent().unwrap_or(Path::new(""));
                    if altruist_sim::Scenario::builtin(p).is_some() || Path::new(p).is_absolute() {
                        p.to_owned()
                    } else {
                        dir.join(p).to_string_lossy().into_owned()
                    }
                };
                SweepFile {
                    scenario: f.scenario.as_deref().map(near),
                    map: f.map.map(|m| PathBuf::from(near(&m.to_string_lossy()))),
                    ..f
                }
            }
            None => SweepFile::default(),
        };
        let source = a.scenario.clone().or(file.scenario).unwrap_or_else(|| "extractor".into());
        let (mut scenario, mut raster) = load_scenario(&source, limits)?;
        let seed = a.seed.or(file.seed).unwrap_or(1);
        let mut overrides = Vec::new();
        if let Some(steps) = a.steps.or(file.steps) {
            if steps == 0 {
                return Err(bad("--steps 0: expected a number of steps ≥ 1"));
            }
            scenario.steps = steps;
        }
        let robot_type = a.robot_type.map(|t| t.assignment());
        for assignment in robot_type.iter().chain(&file.set).chain(&a.set) {
            let (key, _) =
                altruist_sim::scenario::overrides::split_assignment(assignment).map_err(|e| bad(e.to_string()))?;
            if key == "seed" {
                return Err(bad(format!("--set `{assignment}`: run i of every point is seeded from --seed and i")));
            }
            scenario = crate::plan::apply_set(&scenario, assignment)?;
            overrides.push(assignment.clone());
        }
        let map = MapArgs { map: a.map.map.clone().or(file.map), ..a.map.clone() };
        let mut scenario_source = source.clone();
        if let Some(m) = &map.map {
            scenario.seed = seed;
            let (placed, r) = on_map(&scenario, &map, limits)?;
            scenario = placed;
            raster = Some(r);
            scenario_source = format!("{source} --map {}", m.display());
        } else if map.map_image.is_some() || map.unknown_free {
            return Err(bad("--map-image and --unknown-free go with --map FILE"));
        }
        // The base's own seed is not used: every run has its own.
        scenario.seed = seed;
        let vary =
            file.vary.iter().chain(&a.vary).map(|v| Axis::parse(v)).collect::<Result<Vec<_>, _>>().map_err(classify)?;
        let measures: Vec<String> = if !a.measure.is_empty() {
            a.measure.iter().map(|m| m.trim().to_owned()).collect()
        } else if !file.measures.is_empty() {
            file.measures.clone()
        } else {
            DEFAULT_MEASURES.iter().map(|m| m.to_string()).collect()
        };
        let spec = SweepSpec {
            scenario_source,
            scenario,
            overrides,
            vary,
            runs: a.runs.or(file.runs).unwrap_or(10),
            seed,
            measures,
            until: a.until.clone().or(file.until),
        };
        let plan = SweepPlan::new(spec, raster).map_err(classify)?;
        if a.threads == Some(0) {
            return Err(bad("--threads 0: expected at least 1 thread"));
        }
        crate::limits::check_threads(a.threads)?;
        let shard = a.shard.as_deref().map(Shard::parse).transpose().map_err(classify)?;
        if a.slurm && shard.is_some() {
            return Err(bad("--slurm writes one array task per shard: leave out --shard"));
        }
        let slurm = if a.slurm {
            let shards = a.shards.unwrap_or(8).min(plan.total_runs());
            if shards == 0 {
                return Err(bad("--shards 0: expected at least 1 shard"));
            }
            Some((shards, a.sbatch.clone()))
        } else {
            if a.shards.is_some() || !a.sbatch.is_empty() {
                return Err(bad("--shards and --sbatch go with --slurm"));
            }
            None
        };
        let out = a.out.clone().unwrap_or_else(|| Path::new("altruist-out").join("sweep"));
        Ok(SweepJob { plan, threads: a.threads, shard, out, slurm, json: a.json })
    }
}

/// `altruist sweep …` and `altruist sweep merge …`.
pub fn execute(a: &SweepArgs, limits: &crate::limits::Limits) -> anyhow::Result<()> {
    if let Some(SweepCommand::Merge { dirs, out }) = &a.command {
        return merge(dirs, out);
    }
    let job = SweepJob::from_args(a, limits)?;
    if let Some((shards, sbatch)) = &job.slurm {
        let files = crate::slurm::write_scripts(&job.out, *shards, sbatch)?;
        for f in files {
            println!("  wrote {}", f.display());
        }
        println!("submit with: bash {}", job.out.join("slurm").join("submit.sh").display());
        return Ok(());
    }
    let opts = SweepOptions { threads: job.threads, shard: job.shard, progress: true };
    if let Some(s) = job.shard
        && sweep::shard_done(&job.plan, s, &job.out)
    {
        println!(
            "shard {}/{} of sweep {} is already complete in {}",
            s.index,
            s.count,
            job.plan.hash(),
            job.out.display()
        );
        return Ok(());
    }
    let result = sweep::run(&job.plan, &opts).map_err(classify)?;
    match job.shard {
        Some(s) => {
            let path = sweep::write_shard(&job.plan, s, &result.records, &job.out).map_err(classify)?;
            println!(
                "shard {}/{}: {} runs of sweep {} in {:.2} s",
                s.index,
                s.count,
                result.records.len(),
                job.plan.hash(),
                result.wall_seconds
            );
            println!("  wrote {}", path.display());
        }
        None => {
            // The charts before summary.json, which records their digests.
            let charts = write_charts(&sweep::summary(&job.plan, &result.records), &job.out)?;
            let summary = sweep::write_outputs(&job.plan, &result.records, &job.out).map_err(classify)?;
            sweep::write_timing(&result, job.threads, &job.out).map_err(classify)?;
            if job.json {
                println!("{}", serde_json::to_string(&summary)?);
            } else {
                println!(
                    "sweep {}: {} points × {} runs in {:.2} s",
                    job.plan.hash(),
                    job.plan.points().len(),
                    job.plan.spec().runs,
                    result.wall_seconds
                );
                for name in ["runs.csv", "summary.json", "timing.json"] {
                    println!("  wrote {}", job.out.join(name).display());
                }
                for c in charts {
                    println!("  wrote {}", c.display());
                }
            }
        }
    }
    Ok(())
}

fn merge(dirs: &[PathBuf], out: &Path) -> anyhow::Result<()> {
    let (plan, records) = sweep::merge(dirs).map_err(classify)?;
    // The charts before summary.json, which records their digests.
    let charts = write_charts(&sweep::summary(&plan, &records), out)?;
    sweep::write_outputs(&plan, &records, out).map_err(classify)?;
    println!("sweep {}: merged {} runs of {} points", plan.hash(), records.len(), plan.points().len());
    for name in ["runs.csv", "summary.json"] {
        println!("  wrote {}", out.join(name).display());
    }
    for c in charts {
        println!("  wrote {}", c.display());
    }
    Ok(())
}

/// One chart per measure against the first varied key, with the 95 % intervals.
fn write_charts(summary: &sweep::SweepSummary, dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let Some(first) = summary.sweep.vary.first() else { return Ok(Vec::new()) };
    let mut written = Vec::new();
    for (measure, points) in sweep::chart_points(summary) {
        if points.is_empty() {
            continue;
        }
        let name = measure.replace([':', '.', '/'], "_");
        let path = dir.join(format!("chart-{name}.png"));
        altruist_render::measure_chart(&first.key, &measure, &points, &path)?;
        written.push(path);
    }
    Ok(written)
}
