//! Tier one: the raw command line, as clap parses it. Nothing here is validated beyond syntax;
//! [`crate::plan`] turns it into a checked plan.

use std::path::PathBuf;

use clap::{ArgAction, Args, Parser, Subcommand, ValueEnum};

/// Value parsers for whole numbers whose refusal quotes the range (clap's own says `invalid digit
/// found in string` or `number too large to fit in target type`, without the limit).
macro_rules! whole_number_parser {
    ($name:ident, $t:ty) => {
        #[doc = concat!("A whole number that fits a `", stringify!($t), "`; the error names the range.")]
        pub fn $name(text: &str) -> Result<$t, String> {
            text.trim()
                .parse::<$t>()
                .map_err(|_| format!("expected a whole number from {} to {}", <$t>::MIN, <$t>::MAX))
        }
    };
}
whole_number_parser!(whole_u64, u64);
whole_number_parser!(whole_u32, u32);
whole_number_parser!(whole_usize, usize);
whole_number_parser!(whole_i64, i64);

/// `--alpha`: a number; the plan checks `0 ≤ α ≤ 1`, and this error says so too.
pub fn alpha_number(text: &str) -> Result<f64, String> {
    text.trim().parse::<f64>().map_err(|_| "expected a number, 0 ≤ α ≤ 1".to_string())
}

/// `--physics`: how moves are executed (the scenario key `world.physics`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PhysicsArg {
    /// Robots are discs in continuous space.
    Continuous,
    /// The paper's pixel world: one robot a cell, moves to one of the 8 neighbour cells.
    Pixel,
}

impl PhysicsArg {
    /// The `--set` assignment it stands for.
    pub fn assignment(self) -> &'static str {
        match self {
            PhysicsArg::Continuous => "world.physics=continuous",
            PhysicsArg::Pixel => "world.physics=pixel",
        }
    }
}

/// `--robot-type`: which robots (the scenario key `robots.type`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum RobotTypeArg {
    /// A random walk: no sliding, no signals (§4.2).
    Random,
    /// Sliding along obstacles (§4.2).
    Sliding,
    /// Sliding, signals, and the altruism vector as goal behaviour (§4.2).
    AltruismGoal,
    /// The full architecture, also the repulsive signals (§4.2; the built-ins' robots).
    Repulsion,
    /// ORCA collision avoidance toward the task's goal (not in the paper).
    Orca,
}

impl RobotTypeArg {
    /// The simulator's robot type.
    pub fn kind(self) -> altruist_sim::RobotKind {
        match self {
            RobotTypeArg::Random => altruist_sim::RobotKind::Random,
            RobotTypeArg::Sliding => altruist_sim::RobotKind::Sliding,
            RobotTypeArg::AltruismGoal => altruist_sim::RobotKind::AltruismGoal,
            RobotTypeArg::Repulsion => altruist_sim::RobotKind::Repulsion,
            RobotTypeArg::Orca => altruist_sim::RobotKind::Orca,
        }
    }

    /// The `--set` assignment it stands for.
    pub fn assignment(self) -> String {
        format!("robots.type={}", self.kind())
    }
}

/// What `--help` adds under the commands: the bare command and the exit codes.
const AFTER_HELP: &str = "\
With no command, altruist runs the main job: the `extractor` scenario (50 robots) for 2,000 steps
with seed 1, and writes summary.json, snapshot.png, surface.png, run.gif and four charts (about
3.5 MB) into ./altruist-out/, replacing what is there.

Exit codes: 0 success; 2 bad input or an unusable output path (nothing was run); 1 a failure
during the work (an I/O error mid-run, an internal error).";

/// Reactive cooperation of mobile robots by satisfaction and altruism
/// (Simonin, Liégeois & Rongier, DARS 2000).
#[derive(Debug, Parser)]
#[command(name = "altruist", version, about, long_about = None, after_help = AFTER_HELP)]
pub struct Cli {
    /// What to do (default: the main job, see below).
    #[command(subcommand)]
    pub command: Option<Command>,
    #[command(flatten)]
    pub limits: crate::limits::LimitArgs,
    /// Print only errors and the JSON asked for: no progress bar, summary or list of files.
    #[arg(short, long, global = true, conflicts_with = "verbose")]
    pub quiet: bool,
    /// Also say on stderr what is about to run and where it will be written.
    #[arg(short, long, global = true, action = ArgAction::Count)]
    pub verbose: u8,
}

/// The commands.
#[derive(Debug, Subcommand)]
#[allow(clippy::large_enum_variant, reason = "parsed once per process; boxing would only add noise")]
pub enum Command {
    /// Run one scenario and report what it did.
    Run(RunArgs),
    /// List or show the built-in scenarios.
    #[command(subcommand)]
    Scenario(ScenarioCommand),
    /// Reproduce one of the paper's results: corridor, deadlock, recruitment, alpha, extractor; or orca (ORCA
    /// beside them), network (signals lost or late).
    Experiment(ExperimentArgs),
    /// The live viewer in the browser.
    Serve(ServeArgs),
    /// Write the viewer as a static site (page, worker, WebAssembly simulator): no server needed.
    Web(WebArgs),
    /// Inspect map files.
    #[command(subcommand)]
    Map(MapCommand),
    /// Print a completion script for a shell, e.g. `altruist completions bash > altruist.bash`.
    Completions {
        /// The shell.
        shell: clap_complete::Shell,
    },
    /// Print the manual page (roff), e.g. `altruist man > altruist.1`, or write one page per
    /// command into DIR.
    Man {
        /// A folder for altruist.1, altruist-run.1, … (created if missing).
        dir: Option<PathBuf>,
    },
    /// A parameter sweep: a grid over any scenario keys × seeded runs; shards; Slurm scripts.
    Sweep(SweepArgs),
    /// Recheck a results folder against the SHA-256 digests its summary.json and manifests
    /// record: exit 0 when every file matches, 1 on a mismatch, 2 when nothing can be checked.
    Verify {
        /// A folder written by run --out, experiment or sweep (or a shard's folder).
        dir: PathBuf,
    },
}

/// `altruist sweep`.
#[derive(Debug, Args, Default)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    /// `merge`: shard folders into one sweep.
    #[command(subcommand)]
    pub command: Option<SweepCommand>,
    /// A sweep file (TOML) with the same settings; options given as well override it.
    #[arg(long, value_name = "FILE.toml")]
    pub file: Option<PathBuf>,
    /// A built-in scenario name or a scenario TOML file (default: extractor).
    #[arg(long)]
    pub scenario: Option<String>,
    #[command(flatten)]
    pub map: MapArgs,
    /// Which robots: the same as `--set robots.type=...`, applied to the base scenario before the `--set`s (default:
    /// the scenario's, the paper's full architecture for the built-ins).
    #[arg(long, value_enum)]
    pub robot_type: Option<RobotTypeArg>,
    /// Change a parameter of the base scenario, e.g. model.k_altruism=1.5 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// A varied key: a list `robots.count=50,100,200` or an inclusive range `model.alpha=0:1:0.1`
    /// (repeatable: the grid is the product, the first key varying slowest).
    #[arg(long = "vary", value_name = "KEY=LIST|RANGE")]
    pub vary: Vec<String>,
    /// Runs per point (default: 10).
    #[arg(long, allow_negative_numbers = true, value_parser = whole_u64)]
    pub runs: Option<u64>,
    /// Base seed S: run i of every point is seeded from (S, i) alone (default: 1).
    #[arg(long, allow_negative_numbers = true, value_parser = whole_u64)]
    pub seed: Option<u64>,
    /// Horizon of every run in steps (default: the scenario's).
    #[arg(long, allow_negative_numbers = true, value_parser = whole_u64)]
    pub steps: Option<u64>,
    /// Stop a run early: first_arrival, delivered:VOLUME or mines_empty.
    #[arg(long, value_name = "CONDITION")]
    pub until: Option<String>,
    /// What each run reports, comma-separated or repeated (default: delivered, first_arrival,
    /// mean_personal, mean_interactive); also time_to_deliver:VOLUME.
    #[arg(long = "measure", value_delimiter = ',')]
    pub measure: Vec<String>,
    /// Worker threads (the results are the same to the bit whatever the number).
    #[arg(long, allow_negative_numbers = true, value_parser = whole_usize)]
    pub threads: Option<usize>,
    /// Run only shard I of N (from 0) and write its rows into --out, for `sweep merge`.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Output folder (default: altruist-out/sweep).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write a Slurm job array (one task per shard, the merge as a dependent job) into
    /// OUT/slurm instead of running.
    #[arg(long)]
    pub slurm: bool,
    /// Shards of the Slurm job array (default: 8, at most the number of runs).
    #[arg(long, allow_negative_numbers = true, value_parser = whole_u64)]
    pub shards: Option<u64>,
    /// An extra `#SBATCH` option for the job scripts, e.g. --sbatch=--partition=short (repeatable).
    #[arg(long = "sbatch", value_name = "OPTION", allow_hyphen_values = true)]
    pub sbatch: Vec<String>,
    /// Print summary.json on stdout too.
    #[arg(long)]
    pub json: bool,
}

/// `altruist sweep merge`.
#[derive(Debug, Subcommand)]
pub enum SweepCommand {
    /// Check that shard folders hold one complete sweep and write its runs.csv and summary.json,
    /// the same bytes as the unsharded sweep.
    Merge {
        /// Folders with shard files (`shard-*-of-*.json` and `.csv`).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
    },
}

/// `altruist map …`.
#[derive(Debug, Subcommand)]
pub enum MapCommand {
    /// What was read: size in cells and world units, free/obstacle/unknown counts, the largest
    /// connected free region.
    Info {
        /// A ROS YAML, MovingAI .map, PNG or PGM file.
        file: PathBuf,
    },
}

/// `altruist serve`.
#[derive(Debug, Args)]
pub struct ServeArgs {
    /// A built-in scenario name or a scenario TOML file (built-in or inline maps).
    #[arg(long, default_value = "extractor")]
    pub scenario: String,
    /// Which robots: the same as `--set robots.type=...` (default: the
    /// scenario's; the viewer runs the paper's four types, not orca).
    #[arg(long, value_enum)]
    pub robot_type: Option<RobotTypeArg>,
    /// Address to listen on; anything but loopback is reachable from other machines.
    #[arg(long, default_value = "127.0.0.1")]
    pub host: String,
    /// Port (0: any free port).
    #[arg(long, default_value_t = 8080)]
    pub port: u16,
    /// Open the page in the desktop's browser.
    #[arg(long)]
    pub open: bool,
    /// A secret (8–128 characters of A–Z a–z 0–9 - _ .) the page's URL must carry; required,
    /// or --allow-host, with a --host that is not loopback.
    #[arg(long)]
    pub token: Option<String>,
    /// A host name the page may be reached by (repeatable); with a --host that is not loopback,
    /// requests naming another host are refused.
    #[arg(long = "allow-host")]
    pub allow_host: Vec<String>,
    /// Watch a run of robots as processes instead: connect as a Zenoh client to the world's
    /// endpoint (e.g. tcp/127.0.0.1:7447) and show each robot's last signal and its age.
    #[arg(long, value_name = "ENDPOINT", conflicts_with_all = ["robot_type"])]
    pub zenoh: Option<String>,
    /// The swarm's name to watch, with --zenoh (as given to altruist-swarm).
    #[arg(long, requires = "zenoh", default_value = "swarm")]
    pub swarm: String,
    /// With --zenoh, how long to keep trying to reach the world before giving up, in seconds
    /// (0: one try), so the viewer may start before the world does.
    #[arg(long, value_name = "SECONDS", requires = "zenoh", default_value_t = 30)]
    pub wait: u64,
}

/// `altruist web`.
#[derive(Debug, Args)]
pub struct WebArgs {
    /// The folder to write the site into (created if missing; its files are overwritten).
    pub dir: PathBuf,
    /// The simulator's module (default: `ALTRUIST_WEB_WASM`, else the one scripts/build-web.sh built).
    #[arg(long)]
    pub wasm: Option<PathBuf>,
}

/// `altruist experiment`.
#[derive(Debug, Args)]
pub struct ExperimentArgs {
    /// corridor (§4.2), deadlock (§2.3, Fig. 2b), recruitment (§2.3, Fig. 2a), alpha (§5), extractor
    /// (§4.2's claims on the extractor), orca, or network (the corridor and the extractor with signals
    /// lost or late).
    pub name: String,
    /// Runs per robot type or arm (default: the experiment's own, e.g. 500 for corridor).
    #[arg(long, allow_negative_numbers = true, value_parser = whole_u64)]
    pub runs: Option<u64>,
    /// Batch seed S: run i is seeded from (S, i) alone.
    #[arg(long, default_value_t = 1, allow_negative_numbers = true, value_parser = whole_u64)]
    pub seed: u64,
    /// Worker threads (the results are the same to the bit whatever the number).
    #[arg(short = 'j', long, allow_negative_numbers = true, value_parser = whole_usize)]
    pub threads: Option<usize>,
    /// Print summary.json on stdout instead of the table.
    #[arg(long)]
    pub json: bool,
    /// Folder for runs.csv, summary.json and the chart (default: altruist-out/NAME), created if
    /// missing.
    #[arg(short, long)]
    pub out: Option<PathBuf>,
    /// Change a scenario parameter for every arm, e.g. robots.wall_reaction=reflect (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// How moves are executed, for every arm: the same as `--set world.physics=...`, applied
    /// before the `--set`s (default: the scenario's, continuous for the built-ins).
    #[arg(long, value_enum)]
    pub physics: Option<PhysicsArg>,
    /// corridor only: the robot types to run, comma-separated, e.g. `random,sliding,altruism-goal,repulsion`
    /// for the paper's four without ORCA (the same as `--set experiment.types=...`; default: all five).
    #[arg(long, value_enum, value_delimiter = ',')]
    pub types: Vec<RobotTypeArg>,
    /// Base scenario (a built-in name or a TOML file) for the experiments built on the
    /// extractor (alpha, recruitment).
    #[arg(long)]
    pub scenario: Option<String>,
    #[command(flatten)]
    pub map: MapArgs,
}

/// `altruist run`.
#[derive(Debug, Args, Default)]
pub struct RunArgs {
    /// A built-in scenario name or a scenario TOML file.
    #[arg(short, long, default_value = "extractor")]
    pub scenario: String,
    /// Seed of the run.
    #[arg(long, allow_negative_numbers = true, value_parser = whole_u64)]
    pub seed: Option<u64>,
    /// Number of steps.
    #[arg(short = 'n', long, allow_negative_numbers = true, value_parser = whole_u64)]
    pub steps: Option<u64>,
    /// Number of robots.
    #[arg(short, long, allow_negative_numbers = true, value_parser = whole_u32)]
    pub robots: Option<u32>,
    /// The altruistic factor α in [0, 1].
    #[arg(short, long, allow_negative_numbers = true, value_parser = alpha_number)]
    pub alpha: Option<f64>,
    /// Set any scenario parameter by its dotted key, e.g. `model.k_altruism=1.5`
    /// (repeatable; `altruist scenario show NAME` lists every key).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// How moves are executed: the same as `--set world.physics=...`, applied before the `--set`s
    /// (default: the scenario's, continuous for the built-ins).
    #[arg(long, value_enum)]
    pub physics: Option<PhysicsArg>,
    /// Which robots: the same as `--set robots.type=...`, applied before the `--set`s (default:
    /// the scenario's, the paper's full architecture for the built-ins).
    #[arg(long, value_enum)]
    pub robot_type: Option<RobotTypeArg>,
    /// Print one JSON object on stdout instead of the human summary.
    #[arg(long)]
    pub json: bool,
    /// Folder for `summary.json`, created if missing (nothing is written without it, except by
    /// the main job).
    #[arg(short, long)]
    pub out: Option<PathBuf>,
    /// Run the step on one thread (the results are the same to the bit).
    #[arg(long, conflicts_with = "threads")]
    pub serial: bool,
    /// Re-sort the robots in memory into grid-cell order every N steps, 0 = never (speed only:
    /// the results are the same to the bit for every N) (default: 16).
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = whole_u32)]
    pub sort_every: Option<u32>,
    /// Worker threads of the step (default: one per core; the results are the same to the bit).
    #[arg(short = 'j', long, allow_negative_numbers = true, value_parser = whole_usize)]
    pub threads: Option<usize>,
    /// Write the metrics of every recorded step (step 0 and every --every-th) as CSV.
    #[arg(long, value_name = "FILE.csv")]
    pub series: Option<PathBuf>,
    /// Write every robot's position, task, P and I at every recorded step: Arrow IPC
    /// (.arrow/.feather/.ipc, read by pandas and polars) or CSV (.csv).
    #[arg(long, value_name = "FILE")]
    pub trajectories: Option<PathBuf>,
    /// Record one step in N for --series and --trajectories (default: 1).
    #[arg(long, value_name = "N", allow_negative_numbers = true, value_parser = whole_i64)]
    pub every: Option<i64>,
    #[command(flatten)]
    pub map: MapArgs,
    #[command(flatten)]
    pub pictures: PictureArgs,
}

/// A map file to run on.
#[derive(Debug, Args, Default, Clone)]
pub struct MapArgs {
    /// A map file: ROS map_server YAML, MovingAI .map, or a PNG/PGM image (dark = obstacle); the
    /// base and mines are placed automatically, seeded, on free space reachable from the base.
    #[arg(long, value_name = "FILE")]
    pub map: Option<PathBuf>,
    /// ROS maps: read this image instead of the one the YAML names.
    #[arg(long, value_name = "FILE")]
    pub map_image: Option<PathBuf>,
    /// Treat unknown cells as free space (default: obstacles).
    #[arg(long)]
    pub unknown_free: bool,
}

/// The pictures a run can write.
#[derive(Debug, Args, Clone)]
pub struct PictureArgs {
    /// A snapshot of the last step (like Fig. 5), as PNG.
    #[arg(long, value_name = "FILE.png")]
    pub snapshot: Option<PathBuf>,
    /// A snapshot every N steps into DIR.
    #[arg(long, num_args = 2, value_names = ["N", "DIR"])]
    pub snapshot_every: Vec<String>,
    /// The dissatisfaction surface Z(X,Y) of the last step (heat map and 3-D view), as PNG.
    #[arg(long, value_name = "FILE.png")]
    pub surface: Option<PathBuf>,
    /// The run as an animated GIF.
    #[arg(long, value_name = "FILE.gif")]
    pub gif: Option<PathBuf>,
    /// One GIF frame every N steps.
    #[arg(long, value_name = "N", default_value_t = 10, allow_negative_numbers = true, value_parser = whole_i64)]
    pub gif_every: i64,
    /// Charts of delivered volume, mean P, mean I and robots per task over time, into DIR.
    #[arg(long, value_name = "DIR")]
    pub charts: Option<PathBuf>,
}

impl Default for PictureArgs {
    fn default() -> Self {
        PictureArgs {
            snapshot: None,
            snapshot_every: Vec::new(),
            surface: None,
            gif: None,
            gif_every: 10,
            charts: None,
        }
    }
}

/// `altruist scenario …`.
#[derive(Debug, Subcommand)]
pub enum ScenarioCommand {
    /// List the built-in scenarios.
    List,
    /// Print a built-in scenario's complete TOML (every parameter), which
    /// `altruist run --scenario FILE.toml` accepts back unchanged.
    Show {
        /// Its name.
        name: String,
    },
}
