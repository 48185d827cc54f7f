//! Tier two: the validated plan. Everything from outside is checked here, once; what leaves this
//! module is trusted.

use std::path::{Path, PathBuf};

use altruist_sim::{Raster, Scenario};

use crate::args::{MapArgs, RunArgs};
use crate::limits::Limits;

/// Bad input: reported on one line, exit code 2.
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct InputError(pub String);

fn bad(message: impl Into<String>) -> anyhow::Error {
    InputError(message.into()).into()
}

/// A checked `run`.
#[derive(Debug, Clone)]
pub struct RunPlan {
    /// The scenario with every override applied, validated.
    pub scenario: Scenario,
    /// The raster of its map, when the map comes from a file.
    pub raster: Option<Raster>,
    /// Print JSON instead of the human summary.
    pub json: bool,
    /// Where to write results.
    pub out: Option<PathBuf>,
    /// Step on one thread.
    pub serial: bool,
    /// Re-sort the robots in memory every this many steps (0: never).
    pub sort_every: u32,
    /// Worker threads of the step (`None`: one per core).
    pub threads: Option<usize>,
    /// A progress bar on a terminal (off with `--quiet`).
    pub progress: bool,
    /// Pictures to write.
    pub pictures: Pictures,
    /// Memory and time limits.
    pub limits: Limits,
    /// What the scenario was given as (name or file, and `--map FILE`).
    pub source: String,
    /// Every override applied, as `KEY=VALUE`: `--seed`, `--steps`, `--robots`, `--alpha`,
    /// `--physics`, `--robot-type`, then `--set`, in that order.
    pub overrides: Vec<String>,
    /// Metrics time series (CSV).
    pub series: Option<PathBuf>,
    /// Trajectories (Arrow IPC or CSV).
    pub trajectories: Option<PathBuf>,
    /// Record one step in this many for the series and trajectories.
    pub every: u64,
}

/// Checked picture outputs.
#[derive(Debug, Clone, Default)]
pub struct Pictures {
    /// Snapshot of the last step.
    pub snapshot: Option<PathBuf>,
    /// A snapshot every N steps into a folder.
    pub snapshot_every: Option<(u64, PathBuf)>,
    /// Surface of the last step.
    pub surface: Option<PathBuf>,
    /// Animated GIF, one frame every N steps.
    pub gif: Option<(PathBuf, u64)>,
    /// Charts folder.
    pub charts: Option<PathBuf>,
    /// Snapshot and surface of the first step with the most robots at one mine, not of the last
    /// (the main job's, so that its pictures show recruitment).
    pub at_busiest_mine: bool,
}

impl Pictures {
    /// Everything, into `dir` (the main job).
    pub fn all_into(dir: &Path) -> Pictures {
        Pictures {
            snapshot: Some(dir.join("snapshot.png")),
            snapshot_every: None,
            surface: Some(dir.join("surface.png")),
            gif: Some((dir.join("run.gif"), 10)),
            charts: Some(dir.to_path_buf()),
            at_busiest_mine: true,
        }
    }

    /// The folders the pictures go into.
    pub fn folders(&self) -> Vec<PathBuf> {
        let parent =
            |p: &PathBuf| p.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new(".")).to_path_buf();
        let mut dirs: Vec<PathBuf> = [&self.snapshot, &self.surface].into_iter().flatten().map(parent).collect();
        dirs.extend(self.gif.as_ref().map(|(p, _)| parent(p)));
        dirs.extend(self.snapshot_every.as_ref().map(|(_, d)| d.clone()));
        dirs.extend(self.charts.clone());
        dirs
    }

    fn from_args(a: &crate::args::PictureArgs) -> anyhow::Result<Pictures> {
        let check_ext = |p: &Option<PathBuf>, flag: &str, ext: &str| -> anyhow::Result<()> {
            match p {
                Some(p)
                    if p.extension().and_then(|e| e.to_str()).map(|e| e.eq_ignore_ascii_case(ext)) != Some(true) =>
                {
                    Err(bad(format!("{flag} {}: expected a .{ext} file", p.display())))
                }
                _ => Ok(()),
            }
        };
        check_ext(&a.snapshot, "--snapshot", "png")?;
        check_ext(&a.surface, "--surface", "png")?;
        check_ext(&a.gif, "--gif", "gif")?;
        if a.gif_every < 1 {
            return Err(bad(format!("--gif-every {}: expected a number of steps ≥ 1", a.gif_every)));
        }
        let snapshot_every = match a.snapshot_every.as_slice() {
            [] => None,
            [n, dir] => match n.parse::<u64>() {
                Ok(n) if n >= 1 => Some((n, PathBuf::from(dir))),
                _ => return Err(bad(format!("--snapshot-every {n}: expected a number of steps ≥ 1"))),
            },
            _ => return Err(bad("--snapshot-every: expected N DIR")),
        };
        Ok(Pictures {
            snapshot: a.snapshot.clone(),
            snapshot_every,
            surface: a.surface.clone(),
            gif: a.gif.clone().map(|g| (g, a.gif_every as u64)),
            charts: a.charts.clone(),
            at_busiest_mine: false,
        })
    }
}

/// Reads a built-in scenario by name or a scenario TOML file, with the raster of its map file
/// when it names one.
pub fn load_scenario(name_or_file: &str, limits: &Limits) -> anyhow::Result<(Scenario, Option<Raster>)> {
    if let Some(s) = Scenario::builtin(name_or_file) {
        return Ok((s, None));
    }
    let path = Path::new(name_or_file);
    let looks_like_file = name_or_file.ends_with(".toml") || name_or_file.contains('/') || path.exists();
    if !looks_like_file {
        return Err(bad(format!(
            "unknown scenario `{name_or_file}`: expected one of {} or a .toml file",
            Scenario::builtin_names().join(", ")
        )));
    }
    let load = altruist_maps::LoadOptions::default().with_memory_limit(limits.memory());
    let options = altruist_maps::MapFileOptions::default().with_load(load);
    altruist_maps::load_scenario_file_with(path, &options).map_err(|e| bad(e.to_string()))
}

/// `--map FILE`: the scenario's robots and model on that map, with the base and mines placed
/// automatically (seeded) on free space reachable from the base.
pub(crate) fn on_map(scenario: &Scenario, map: &MapArgs, limits: &Limits) -> anyhow::Result<(Scenario, Raster)> {
    let Some(file) = &map.map else { return Err(bad("internal: no map")) };
    let mut load = altruist_maps::LoadOptions::default().with_memory_limit(limits.memory());
    if let Some(image) = &map.map_image {
        load = load.with_ros_image_override(image.clone());
    }
    let grid = altruist_maps::load_map(file, &load).map_err(|e| bad(e.to_string()))?;
    let unknown =
        if map.unknown_free { altruist_maps::UnknownCells::Free } else { altruist_maps::UnknownCells::Obstacle };
    let raster = altruist_maps::to_raster(&grid, unknown).map_err(|e| bad(e.to_string()))?;
    let placed = altruist_maps::scenario_for_map(
        scenario,
        &file.to_string_lossy(),
        &grid,
        &raster,
        scenario.seed,
        &altruist_maps::Placement::default(),
    )
    .map_err(|e| bad(format!("{}: {e}", file.display())))?;
    Ok((placed, raster))
}

/// The raster of the run, checked against the limits before anything large is built: the memory
/// of the simulation (and of the charts' log) under `--max-memory`, and the start area's room for
/// the robots (a count that cannot fit is refused at once, with the number that fits).
fn within_limits(
    scenario: &Scenario,
    raster: Option<Raster>,
    pictures: &Pictures,
    limits: &Limits,
) -> anyhow::Result<Raster> {
    use altruist_sim::scenario::capacity;
    let log = if pictures.charts.is_some() {
        // One entry per step, in a vector that may double.
        scenario.steps.saturating_mul(2 * std::mem::size_of::<altruist_sim::Metrics>() as u64)
    } else {
        0
    };
    let (what, bytes) = capacity::simulation_estimate(scenario, raster.as_ref(), log)
        .ok_or_else(|| bad("the scenario's map is a file"))?;
    limits.check_memory(&what, bytes)?;
    let raster = match raster {
        Some(r) => r,
        None => altruist_sim::builtin_raster(&scenario.world.map)
            .map_err(|e| bad(e.to_string()))?
            .ok_or_else(|| bad("the scenario's map is a file"))?,
    };
    capacity::check_start_capacity(scenario, &raster).map_err(|e| bad(crate::suggest::sim_error(&e, scenario)))?;
    Ok(raster)
}

/// Applies one `KEY=VALUE` override to `scenario`, refusing unknown keys and bad values.
pub fn apply_set(scenario: &Scenario, assignment: &str) -> anyhow::Result<Scenario> {
    altruist_sim::scenario::overrides::apply_set(scenario, assignment)
        .map_err(|e| bad(crate::suggest::override_error(&e)))
}

impl RunPlan {
    /// Checks the raw `run` arguments.
    pub fn from_args(args: &RunArgs, limits: &Limits) -> anyhow::Result<RunPlan> {
        let (mut scenario, mut raster) = load_scenario(&args.scenario, limits)?;
        let mut overrides = Vec::new();
        if let Some(seed) = args.seed {
            scenario.seed = seed;
            overrides.push(format!("seed={seed}"));
        }
        if let Some(steps) = args.steps {
            if steps == 0 {
                return Err(bad("--steps 0: expected a number of steps ≥ 1"));
            }
            scenario.steps = steps;
            overrides.push(format!("steps={steps}"));
        }
        if let Some(robots) = args.robots {
            if robots == 0 {
                return Err(bad("--robots 0: expected a number of robots ≥ 1"));
            }
            scenario.set_robot_count(robots);
            overrides.push(format!("robots.count={robots}"));
        }
        if let Some(alpha) = args.alpha {
            if !(alpha.is_finite() && (0.0..=1.0).contains(&alpha)) {
                return Err(bad(format!("--alpha {alpha}: expected 0 ≤ α ≤ 1")));
            }
            scenario.model.alpha = alpha as f32;
            overrides.push(format!("model.alpha={alpha}"));
        }
        let physics = args.physics.map(|p| p.assignment().to_string());
        let robot_type = args.robot_type.map(|t| t.assignment());
        for assignment in physics.iter().chain(&robot_type).chain(&args.set) {
            scenario = apply_set(&scenario, assignment)?;
            overrides.push(assignment.clone());
        }
        let mut source = args.scenario.clone();
        if let Some(m) = &args.map.map {
            source = format!("{source} --map {}", m.display());
        }
        if args.map.map.is_some() {
            let (placed, map_raster) = on_map(&scenario, &args.map, limits)?;
            scenario = placed;
            raster = Some(map_raster);
        } else if args.map.map_image.is_some() || args.map.unknown_free {
            return Err(bad("--map-image and --unknown-free go with --map FILE"));
        }
        scenario.validate().map_err(|e| bad(altruist_sim::scenario::explain::param_error(&e, &scenario)))?;
        let pictures = Pictures::from_args(&args.pictures)?;
        let every = match args.every {
            None => 1,
            Some(n) if n >= 1 => n as u64,
            Some(n) => return Err(bad(format!("--every {n}: expected a number of steps ≥ 1"))),
        };
        if args.every.is_some() && args.series.is_none() && args.trajectories.is_none() {
            return Err(bad("--every goes with --series or --trajectories"));
        }
        if let Some(p) = &args.series
            && p.extension().and_then(|e| e.to_str()).map(|e| e.eq_ignore_ascii_case("csv")) != Some(true)
        {
            return Err(bad(format!("--series {}: expected a .csv file", p.display())));
        }
        if let Some(p) = &args.trajectories
            && altruist_experiments::series::TrajectoryFormat::of(p).is_none()
        {
            return Err(bad(format!("--trajectories {}: expected a .arrow, .feather, .ipc or .csv file", p.display())));
        }
        if args.threads == Some(0) {
            return Err(bad("--threads 0: expected at least 1 thread"));
        }
        // The library's limit, as `experiment` and `sweep` and the Python package check it.
        crate::limits::check_threads(args.threads)?;
        let raster = within_limits(&scenario, raster, &pictures, limits)?;
        let plan = RunPlan {
            scenario,
            raster: Some(raster),
            json: args.json,
            out: args.out.clone(),
            serial: args.serial,
            sort_every: args.sort_every.unwrap_or(altruist_sim::DEFAULT_SORT_EVERY),
            threads: args.threads,
            progress: true,
            pictures,
            limits: *limits,
            source,
            overrides,
            series: args.series.clone(),
            trajectories: args.trajectories.clone(),
            every,
        };
        crate::outputs::check_run(&plan)?;
        for dir in plan.pictures.folders().iter().chain(plan.out.as_ref()) {
            // The temporaries and half-renamed sets that killed runs left here (best effort: an
            // unreadable folder is reported when it is written).
            let _ = altruist_io::clean_stale(dir);
        }
        Ok(plan)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_changes_nested_values_and_refuses_unknown_keys() {
        let s = Scenario::builtin("extractor").unwrap();
        let t = apply_set(&s, "model.alpha=0.25").unwrap();
        assert_eq!(t.model.alpha, 0.25);
        let t = apply_set(&s, "features.sliding=false").unwrap();
        assert!(!t.features.sliding);
        let t = apply_set(&s, "robots.wall_reaction=reflect").unwrap();
        assert_eq!(t.robots.wall_reaction, altruist_sim::WallReaction::Reflect);
        let t = apply_set(&s, "world.mines[1].volume=7").unwrap();
        assert_eq!(t.world.mines[1].volume, 7.0);
        assert!(apply_set(&s, "model.alhpa=0.2").unwrap_err().to_string().contains("unknown parameter `model.alhpa`"));
        assert!(apply_set(&s, "model.alpha=high").unwrap_err().to_string().contains("is not a float"));
        assert!(apply_set(&s, "model.alpha=2").unwrap_err().to_string().contains("allowed 0 ≤ alpha ≤ 1"));
    }
}
