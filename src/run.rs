//! Runs a plan and reports: the human summary, the JSON object, `summary.json`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use altruist_orca::Orca;
use altruist_render::{GifOptions, GifRecorder, SnapshotOptions, SnapshotSeries, SurfaceOptions};
use altruist_sim::{ACTIVITY_NAMES, ExtractorRobots, Metrics, MetricsLog, Observer, RobotKind, Simulation};
use serde::Serialize;

use altruist_experiments::provenance::Provenance;
use altruist_experiments::series::{SeriesRecorder, TrajectoryWriter};

use crate::plan::{InputError, RunPlan};

/// What `altruist run --json` prints and `summary.json` holds.
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// Scenario name.
    pub scenario: String,
    /// Seed.
    pub seed: u64,
    /// Steps run.
    pub steps: u64,
    /// Robots.
    pub robots: u32,
    /// α.
    pub alpha: f32,
    /// Material taken from the mines.
    pub extracted: f64,
    /// Material unloaded at the base.
    pub delivered: f64,
    /// Material in the containers at the end.
    pub carried: f64,
    /// Material left in the mines.
    pub mine_volume_left: f64,
    /// Overlaps seen during the run (must be 0).
    pub overlaps: u64,
    /// First step at whose end a robot was at a mine.
    pub first_arrival: Option<u64>,
    /// Mean `P` at the end.
    pub mean_personal: f64,
    /// Mean `I` at the end.
    pub mean_interactive: f64,
    /// Robots per activity at the end.
    pub activities: std::collections::BTreeMap<String, u32>,
    /// Robots with no energy left at the end.
    pub exhausted: u32,
    /// Version, commit, the resolved scenario, the overrides and the seed.
    pub provenance: Provenance,
    /// What the machine did: the only part that differs between two identical runs.
    pub timing: RunTiming,
}

/// The timing group of a run's summary.
#[derive(Debug, Clone, Serialize)]
pub struct RunTiming {
    /// Wall time of the steps, seconds.
    pub wall_seconds: f64,
    /// Robot-steps per second of wall time.
    pub robot_steps_per_sec: f64,
}

/// Steps timed at most before the length of the whole run is estimated.
const CALIBRATION_STEPS: u64 = 1000;

/// Builds and runs the simulation of `plan`, writing the pictures it asks for. Returns the
/// simulation, its summary and the files written.
pub fn execute(plan: &RunPlan) -> anyhow::Result<(RunSummary, Vec<PathBuf>)> {
    let refused = |e: altruist_sim::SimError| crate::plan::InputError(crate::suggest::sim_error(&e, &plan.scenario));
    if plan.scenario.robots.robot_type.is_some_and(RobotKind::is_orca) {
        let built = match &plan.raster {
            Some(raster) => Orca::simulation_on(&plan.scenario, raster.clone()),
            None => Orca::simulation(&plan.scenario),
        };
        return execute_on(plan, built.map_err(refused)?);
    }
    let built = match &plan.raster {
        Some(raster) => Simulation::with_raster(&plan.scenario, raster.clone()),
        None => Simulation::new(&plan.scenario),
    };
    execute_on(plan, built.map_err(refused)?)
}

/// Runs the built simulation `sim` of `plan` (the paper's robots or ORCA's).
fn execute_on<B: ExtractorRobots>(
    plan: &RunPlan,
    mut sim: Simulation<B>,
) -> anyhow::Result<(RunSummary, Vec<PathBuf>)> {
    sim.set_sort_every(plan.sort_every);
    if plan.serial {
        sim.set_parallel(false);
    }
    let pictures = &plan.pictures;
    let mut log = pictures.charts.as_ref().map(|_| MetricsLog::default());
    let mut gif = pictures
        .gif
        .as_ref()
        .map(|(path, every)| GifRecorder::new(path, GifOptions { every: *every, ..GifOptions::default() }));
    let mut series = pictures
        .snapshot_every
        .as_ref()
        .map(|(every, dir)| SnapshotSeries::new(dir, *every, SnapshotOptions::default()));
    if let Some(g) = &mut gif {
        g.capture(&sim)?;
    }
    let mut metrics_series = plan.series.as_ref().map(|_| SeriesRecorder::every(plan.every));
    let mut trajectories = match &plan.trajectories {
        Some(path) => Some(TrajectoryWriter::create(path, plan.every).map_err(|e| InputError(e.to_string()))?),
        None => None,
    };
    if let Some(s) = &mut metrics_series {
        s.record(&sim);
    }
    if let Some(t) = &mut trajectories {
        t.record(&sim);
    }
    let mut busiest = pictures.at_busiest_mine.then(BusiestMine::default);
    // Only the steps are timed, not the observers that draw pictures or write files.
    let mut observers = ((&mut log, (&mut gif, &mut series)), ((&mut metrics_series, &mut trajectories), &mut busiest));
    let mut stepping = std::time::Duration::ZERO;
    let steps = plan.scenario.steps;
    let began = Instant::now();
    let mut calibrated = false;
    let mut bar = crate::progress::Steps::new(steps, &plan.scenario.name, plan.progress);
    for k in 1..=steps {
        let started = Instant::now();
        sim.step(&mut ());
        stepping += started.elapsed();
        observers.on_step(&sim);
        if !calibrated && (k == CALIBRATION_STEPS || began.elapsed() >= crate::limits::CALIBRATION) {
            // The whole run, at the speed of its first steps (pictures included).
            calibrated = true;
            let estimate = began.elapsed().as_secs_f64() / k as f64 * steps as f64;
            let basis = format!("at the speed of its first {k} steps");
            plan.limits.check_time(&format!("the run of {steps} steps"), estimate, &basis)?;
        }
        bar.inc();
    }
    bar.finish();
    let wall = stepping.as_secs_f64();
    let final_overlaps = sim.overlaps_now();
    let m = *sim.metrics();
    let provenance = Provenance::new(&plan.source, &plan.scenario, &plan.overrides, plan.scenario.seed);
    let summary = summarise(&plan.scenario, &m, final_overlaps, wall, provenance);

    let mut written = Vec::new();
    if let (Some(path), Some(s)) = (&plan.series, &metrics_series) {
        s.write(path)?;
        written.push(path.clone());
    }
    if let Some(t) = trajectories {
        written.push(t.finish()?);
    }
    let frame = busiest.and_then(|b| b.frame).unwrap_or_else(|| sim.frame());
    let raster = &sim.world().raster;
    if let Some(path) = &pictures.snapshot {
        let options = SnapshotOptions { signal_rings: true, ..SnapshotOptions::default() };
        altruist_render::write_snapshot(&frame, raster, &options, path)?;
        written.push(path.clone());
    }
    if let Some(path) = &pictures.surface {
        altruist_render::write_surface(&frame, raster, &SurfaceOptions::default(), path)?;
        written.push(path.clone());
    }
    if let Some(mut g) = gif {
        g.capture(&sim)?;
        written.push(g.finish()?.path);
    }
    if let Some(s) = series {
        written.extend(s.finish()?);
    }
    if let (Some(dir), Some(log)) = (&pictures.charts, &log) {
        written.extend(altruist_render::write_run_charts(&log.steps, dir)?);
    }
    Ok((summary, written))
}

/// The frame of the first step with the most robots at one mine (the main job's pictures, so that
/// they show recruitment: "neighbor robots are attracted, and by propagation they attract remote
/// robots", §4.2).
#[derive(Default)]
struct BusiestMine {
    /// Most robots seen at one mine so far.
    most: usize,
    /// The frame of the step that first had them.
    frame: Option<altruist_sim::Frame>,
}

impl<B: ExtractorRobots> Observer<B> for BusiestMine {
    fn on_step(&mut self, sim: &Simulation<B>) {
        let mines = &sim.world().mines;
        let robots = sim.robots();
        let positions = robots.positions();
        let at = |m: &altruist_sim::Mine| positions.iter().filter(|p| p.distance(m.position) <= m.radius).count();
        let most = mines.iter().map(at).max().unwrap_or(0);
        if most > self.most {
            self.most = most;
            self.frame = Some(sim.frame());
        }
    }
}

fn summarise(
    s: &altruist_sim::Scenario,
    m: &Metrics,
    final_overlaps: u64,
    wall: f64,
    provenance: Provenance,
) -> RunSummary {
    let robot_steps = s.robots.count as f64 * s.steps as f64;
    RunSummary {
        scenario: s.name.clone(),
        seed: s.seed,
        steps: m.step,
        robots: s.robots.count,
        alpha: s.model.alpha,
        extracted: m.extracted,
        delivered: m.delivered,
        carried: m.carried,
        mine_volume_left: m.mine_volume_left,
        overlaps: m.overlaps + final_overlaps,
        first_arrival: m.first_arrival,
        mean_personal: m.mean_personal,
        mean_interactive: m.mean_interactive,
        activities: ACTIVITY_NAMES.iter().zip(m.activities).map(|(n, c)| (n.to_string(), c)).collect(),
        exhausted: m.exhausted,
        provenance,
        timing: RunTiming {
            wall_seconds: wall,
            robot_steps_per_sec: if wall > 0.0 { robot_steps / wall } else { 0.0 },
        },
    }
}

/// The human summary, a few lines.
pub fn human(summary: &RunSummary) -> String {
    let busy: Vec<String> =
        summary.activities.iter().filter(|(_, c)| **c > 0).map(|(n, c)| format!("{n} {c}")).collect();
    format!(
        "altruist: scenario `{}`, {} robots, α = {}, seed {}, {} steps\n\
         \x20 extracted {:.3}, delivered {:.3}, carried {:.3}, left in mines {:.3}\n\
         \x20 first robot at a mine: {}; overlaps: {}\n\
         \x20 at the end: mean P {:.3}, mean I {:.3}; {}\n\
         \x20 {:.0} robot-steps per second ({:.3} s)",
        summary.scenario,
        summary.robots,
        summary.alpha,
        summary.seed,
        summary.steps,
        summary.extracted,
        summary.delivered,
        summary.carried,
        summary.mine_volume_left,
        summary.first_arrival.map_or("never".to_string(), |s| format!("step {s}")),
        summary.overlaps,
        summary.mean_personal,
        summary.mean_interactive,
        busy.join(", "),
        summary.timing.robot_steps_per_sec,
        summary.timing.wall_seconds,
    )
}

/// `summary.json`: the summary, pretty-printed, ending with a newline.
pub fn summary_json(summary: &RunSummary) -> anyhow::Result<String> {
    Ok(serde_json::to_string_pretty(summary)? + "\n")
}

/// What `-v` says before the run starts.
pub fn describe(plan: &RunPlan) -> String {
    let s = &plan.scenario;
    let threads = match (plan.serial, plan.threads) {
        (true, _) => "1 thread".to_string(),
        (false, Some(n)) => format!("{n} threads"),
        (false, None) => format!("{} threads", rayon::current_num_threads()),
    };
    let out = plan.out.as_ref().map_or_else(String::new, |o| format!("; results into {}", o.display()));
    format!(
        "altruist: running `{}`: {} robots, {} steps, seed {}, α = {}, on {threads}{out}",
        s.name, s.robots.count, s.steps, s.seed, s.model.alpha
    )
}

/// Runs `work` on a pool of `threads` threads (`None`: the global pool, one thread per core).
pub fn with_threads<T: Send>(
    threads: Option<usize>,
    work: impl FnOnce() -> anyhow::Result<T> + Send,
) -> anyhow::Result<T> {
    match threads {
        None => work(),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| anyhow::anyhow!("cannot start {n} threads: {e}"))?
            .install(work),
    }
}

/// Writes `bytes` to `path` whole (creating its folder): to a temporary name in the same folder,
/// then renamed, so an interrupted run never leaves a half-written file that looks complete. The
/// path was checked before the run: a failure here is one during the work (exit code 1).
pub fn write_whole(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    altruist_io::write_atomic(path, bytes)?;
    Ok(())
}

/// Makes the files of `set` appear together; a destination that is a folder is the user's input.
pub fn commit(set: altruist_io::Transaction) -> anyhow::Result<Vec<PathBuf>> {
    // The paths were checked before the work: what fails now fails during the work (exit 1).
    set.commit().map_err(Into::into)
}
