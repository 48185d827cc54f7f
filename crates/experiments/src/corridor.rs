//! `corridor` — §4.2, Fig. 6: a long narrow corridor, 30 robots starting at its left end, one mine
//! at its right end; the time (iterations) until at least one robot reaches the mine, for four
//! robot types that switch the architecture's mechanisms on cumulatively:
//!
//! | type | `sliding` | `signals` | `altruism_goal` | `repulsion` |
//! |---|---|---|---|---|
//! | `random` | – | – | – | – |
//! | `sliding` | ✓ | – | – | – |
//! | `altruism-goal` | ✓ | ✓ | ✓ | – |
//! | `repulsion` | ✓ | ✓ | ✓ | ✓ |
//!
//! Everything else — geometry, parameters, horizon, seeds — is the same for the four types. The
//! paper gives no dimensions; the length was calibrated once, on `random` alone, so that `random`
//! takes about 226 iterations (see [`CORRIDOR_LENGTH`] and `docs/REPRODUCTION.md`).
//!
//! A run that has no robot at the mine by the horizon is a *timeout*: it enters the statistics
//! with the horizon as its time (a lower bound of its real time, so means with timeouts are lower
//! bounds too), and the timeouts are counted per type.
//!
//! Knobs (`--set experiment.KEY=VALUE`), kept as short names for two model switches (the same as
//! `--set model.KEY=VALUE`):
//!
//! - `experiment.emit_relaxing=true`: `model.emit_relaxing`, a robot whose `I` relaxes toward 0
//!   keeps emitting it (the model's reading, §4.1, is that it does not);
//! - `experiment.trap_rule=true`: `model.trap_rule`, an altruistic task also ends when the
//!   altruistic move was blocked (an option; the default, `false`, is line 4 as printed).
//!
//! and `experiment.start_length=N`, the length of the start area in cells (default
//! [`CORRIDOR_START`]), for geometries whose default start area cannot hold the 30 robots;
//! `experiment.orca=false` leaves out the fifth type, ORCA (not in the paper), which costs more
//! than the four paper types together; `experiment.types=random,sliding,…` (the command line's
//! `--types`) runs the named types only, in table order, and takes precedence over
//! `experiment.orca`. Improvements are then measured against `random` when it is among them, and
//! the paper's order is judged only when all four of its types are.

use altruist_model::Features;
use altruist_sim::{Behaviour, MapSpec, Metrics, RobotKind, Scenario, Simulation, StartSpec};
use serde::Serialize;

use crate::experiment::{
    Context, ExperimentError, ExperimentReport, Header, bad_knob_value, build, knob_bool, to_json, unknown_knob,
};
use crate::measures::clean;
use crate::output::{Table, Value};
use crate::stats::{Interval, Summary, improvement, improvement_bootstrap, welch_t_test};

/// The calibrated corridor of the built-in `corridor` scenario: free length (`random` takes
/// about 226 iterations; calibrated on `random` alone, 2000 runs, seed 2000, mean 228.7; see
/// `docs/REPRODUCTION.md`), width (three robots abreast at most) and start area, in cells.
pub use altruist_sim::scenario::{CORRIDOR_LENGTH, CORRIDOR_LENGTH_PIXEL, CORRIDOR_START, CORRIDOR_WIDTH};

/// The four robot types of §4.2, in the paper's order: the model's presets.
pub use altruist_model::ROBOT_TYPES;

/// The paper's improvements over `random`, in percent, for the types after it.
pub const PAPER_IMPROVEMENT: [f64; 3] = [5.9, 13.6, 17.5];
/// The paper's mean time of `random`, iterations.
pub const PAPER_RANDOM_MEAN: f64 = 226.0;

/// The built-in corridor scenario on a `length × width` corridor: the start disc covers the
/// first [`CORRIDOR_START`] cells, the mine sits 1.5 cells from the right end wall, both on the
/// corridor's mid-line.
pub fn corridor_scenario(length: u32, width: u32) -> Scenario {
    let mut s = altruist_sim::scenario::corridor();
    s.world.map = MapSpec::Corridor { length, width };
    place_on_corridor(&mut s, CORRIDOR_START);
    s
}

/// The calibrated corridor scenario, on the paper's pixel world (the built-in `corridor`).
pub fn calibrated_scenario() -> Scenario {
    altruist_sim::scenario::corridor()
}

/// Puts the start disc over the first `start_length` cells and the first mine 1.5 cells from the
/// right end, both on the mid-line of the scenario's corridor map (no change for another map).
pub fn place_on_corridor(s: &mut Scenario, start_length: u32) {
    let MapSpec::Corridor { length, width } = s.world.map else { return };
    let mid = 1.0 + width as f32 / 2.0;
    let start = start_length.min(length) as f32;
    s.world.start = StartSpec { position: [1.0 + start / 2.0, mid], radius: start / 2.0, positions: Vec::new() };
    if let Some(m) = s.world.mines.first_mut() {
        m.position = [length as f32 - 0.5, mid];
    }
    s.world.base.position = [2.0, mid];
}

/// The corridor's `experiment.` knobs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Knobs {
    emit_relaxing: Option<bool>,
    trap_rule: Option<bool>,
    start_length: Option<u32>,
    orca: bool,
    types: Option<TypeSet>,
}

/// The robot types a corridor study runs: a subset of [`RobotKind::ALL`], kept in its order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct TypeSet([bool; 5]);

impl TypeSet {
    /// `random,sliding,…`: names of [`RobotKind`], each at most once, at least one; also as a
    /// TOML string or array of strings (`["random", "sliding"]`, as Python's lists arrive).
    fn parse(v: &str) -> Result<TypeSet, ExperimentError> {
        let mut chosen = [false; 5];
        let list = v.trim().strip_prefix('[').and_then(|l| l.strip_suffix(']')).unwrap_or(v);
        for name in list.split(',').map(|n| n.trim().trim_matches('"')) {
            let slot =
                RobotKind::from_name(name).and_then(|kind| RobotKind::ALL.iter().position(|&k| k == kind)).ok_or_else(
                    || bad_knob_value("corridor", "types", v, &format!("types=NAME,… of {}", RobotKind::names())),
                )?;
            if std::mem::replace(&mut chosen[slot], true) {
                return Err(bad_knob_value("corridor", "types", v, "each type at most once"));
            }
        }
        Ok(TypeSet(chosen))
    }

    fn kinds(self) -> impl Iterator<Item = RobotKind> {
        RobotKind::ALL.into_iter().zip(self.0).filter_map(|(k, on)| on.then_some(k))
    }
}

impl Knobs {
    fn parse(knobs: &[(String, String)]) -> Result<Knobs, ExperimentError> {
        let (mut emit_relaxing, mut trap_rule, mut start_length, mut orca, mut types) = (None, None, None, true, None);
        for (k, v) in knobs {
            match k.as_str() {
                "emit_relaxing" => emit_relaxing = Some(knob_bool("corridor", k, v)?),
                "orca" => orca = knob_bool("corridor", k, v)?,
                "types" => types = Some(TypeSet::parse(v)?),
                "trap_rule" => trap_rule = Some(knob_bool("corridor", k, v)?),
                "start_length" => match v.parse::<u32>() {
                    Ok(n) if n >= 1 => start_length = Some(n),
                    _ => return Err(bad_knob_value("corridor", k, v, "start_length=N with N ≥ 1 cells")),
                },
                _ => return Err(unknown_knob("corridor", k, v, "emit_relaxing, trap_rule, start_length, orca, types")),
            }
        }
        Ok(Knobs { emit_relaxing, trap_rule, start_length, orca, types })
    }

    /// The types to run: `types`, or the four of the paper and ORCA unless `orca` is off.
    fn kinds(&self) -> Vec<RobotKind> {
        match self.types {
            Some(set) => set.kinds().collect(),
            None => RobotKind::ALL.into_iter().filter(|k| self.orca || !k.is_orca()).collect(),
        }
    }
}

/// The readings the corridor study reports beside its table: the model and robot switches of the
/// same names, as the run used them (see `docs/MODEL.md`; the knobs above set two of them).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct Readings {
    /// A robot whose `I` relaxes keeps emitting it. (default: false, the model's reading)
    pub emit_relaxing: bool,
    /// Line 4's comparison, `model.line4`. (default: "sign", as printed)
    pub line4: altruist_model::Line4,
    /// An altruistic task ends when its move is blocked, `model.trap_rule`. (default: false)
    pub trap_rule: bool,
    /// Eq. 1 as a velocity or a direction, `model.eq1`. (default: "velocity")
    pub eq1: altruist_model::Eq1,
    /// Sliding at full speed on the kept side, `model.slide_boost`. (default: false)
    pub slide_boost: bool,
    /// What an explorer's heading does after it slid, `extractor.slide_heading`. (default: "tangent")
    pub slide_heading: altruist_model::SlideHeading,
    /// Ties between equal signals, `model.ties`. (default: "random")
    pub ties: altruist_model::Ties,
    /// An explorer blocked by a robot, `robots.robot_reaction`. (default: "keep")
    pub robot_reaction: altruist_sim::RobotReaction,
    /// When line 8's push acts, `model.push`. (default: "sliding")
    pub push: altruist_model::Push,
    /// Sub-cell speed on the pixel world, `world.pixel_speed`. (default: "probabilistic")
    pub pixel_speed: altruist_sim::PixelSpeed,
    /// Which cells a pixel robot may enter, `world.pixel_moves`. (default: "synchronous")
    pub pixel_moves: altruist_sim::PixelMoves,
}

impl Default for Readings {
    fn default() -> Self {
        Readings::of(&altruist_sim::scenario::corridor())
    }
}

impl Readings {
    /// The readings of `scenario`.
    pub fn of(s: &Scenario) -> Readings {
        let m = &s.model;
        Readings {
            emit_relaxing: m.emit_relaxing,
            line4: m.line4,
            trap_rule: m.trap_rule,
            eq1: m.eq1,
            slide_boost: m.slide_boost,
            slide_heading: s.extractor.slide_heading,
            ties: m.ties,
            robot_reaction: s.robots.robot_reaction,
            push: m.push,
            pixel_speed: s.world.pixel_speed,
            pixel_moves: s.world.pixel_moves,
        }
    }

    /// The readings that differ from the defaults, as `key=value` (empty for the defaults).
    pub fn changed(&self) -> Vec<String> {
        let (a, b) = (serde_json::to_value(self).ok(), serde_json::to_value(Readings::default()).ok());
        match (a, b) {
            (Some(serde_json::Value::Object(a)), Some(serde_json::Value::Object(b))) => a
                .iter()
                .filter(|(k, v)| b.get(*k) != Some(*v))
                .map(|(k, v)| format!("{k}={}", v.as_str().map_or_else(|| v.to_string(), str::to_owned)))
                .collect(),
            _ => Vec::new(),
        }
    }
}

/// The part of the mean that runs longer than `cut` steps supply: `Σ_{t > cut} t / Σ t` (0 for no
/// runs or a zero sum).
pub fn share_of_mean_over(times: &[f64], cut: f64) -> f64 {
    let total: f64 = times.iter().sum();
    // A fold from +0.0: `Iterator::sum` of no floats is −0.0.
    let long = times.iter().filter(|&&t| t > cut).fold(0.0, |a, t| a + t);
    if total > 0.0 { long / total } else { 0.0 }
}

/// The step count beyond which a run counts as "long" in the summaries (the jam tail, issue #12).
pub const LONG_RUN: f64 = 300.0;

/// One corridor run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arrival {
    /// The first step at whose end a robot was at the mine, if any by the horizon.
    pub first_arrival: Option<u64>,
    /// The time entered in the statistics: `first_arrival`, or the horizon for a timeout.
    pub time: f64,
    /// Overlaps seen (the simulator's invariant: 0).
    pub overlaps: u64,
}

/// Runs `scenario` until a robot reaches the mine or the horizon (the paper's robots, or any
/// behaviour with the extractor's totals, such as ORCA's).
pub fn first_arrival<B: Behaviour<Metrics = Metrics>>(sim: &mut Simulation<B>) -> Arrival {
    let horizon = sim.scenario().steps;
    while sim.step_count() < horizon && sim.metrics().first_arrival.is_none() {
        sim.step(&mut ());
    }
    let m = sim.metrics();
    Arrival { first_arrival: m.first_arrival, time: m.first_arrival.unwrap_or(horizon) as f64, overlaps: m.overlaps }
}

/// The statistics of one robot type.
#[derive(Debug, Clone, Serialize)]
pub struct TypeSummary {
    /// Robot type.
    pub name: &'static str,
    /// Its features.
    pub features: Features,
    /// Runs.
    pub runs: usize,
    /// Mean time, timeouts counted at the horizon.
    pub mean: f64,
    /// Standard deviation.
    pub sd: Option<f64>,
    /// Median.
    pub median: f64,
    /// Share of the mean supplied by runs longer than [`LONG_RUN`] (300) steps, in `[0, 1]`.
    pub share_of_mean_over_300: f64,
    /// Share of the runs longer than [`LONG_RUN`] steps, in `[0, 1]`.
    pub runs_over_300: f64,
    /// Shortest time.
    pub min: f64,
    /// Longest time.
    pub max: f64,
    /// 95 % interval of the mean (Student).
    pub ci95_low: Option<f64>,
    /// 95 % interval of the mean (Student).
    pub ci95_high: Option<f64>,
    /// `100·(1 − mean/mean_random)`; 0 for `random`; none when `random` did not run.
    pub improvement_pct: Option<f64>,
    /// Fieller's 95 % interval of the improvement (none for `random`).
    pub improvement_ci95_low: Option<f64>,
    /// Fieller's 95 % interval of the improvement.
    pub improvement_ci95_high: Option<f64>,
    /// Percentile-bootstrap interval of the improvement (10 000 resamples, seeded), a cross-check.
    pub improvement_bootstrap_ci95: Option<Interval>,
    /// The paper's improvement for this type.
    pub paper_improvement_pct: Option<f64>,
    /// Runs with no robot at the mine by the horizon (their time is the horizon).
    pub timeouts: usize,
    /// Welch's two-sided p-value against the previous type (none for `random`).
    pub welch_p_vs_previous: Option<f64>,
    /// Overlaps seen over all runs (must be 0).
    pub overlaps: u64,
}

#[derive(Debug, Serialize)]
struct CorridorSummary {
    #[serde(flatten)]
    header: Header,
    geometry: Geometry,
    horizon: u64,
    readings: Readings,
    timeouts_rule: &'static str,
    improvement_interval: &'static str,
    paper_random_mean: f64,
    types: Vec<TypeSummary>,
    /// Whether the four paper types' means fall in the paper's order; none unless all four ran.
    order_as_paper: Option<bool>,
    /// Whether `random` is within 10 % of 226; none when it did not run.
    random_within_10pct_of_226: Option<bool>,
}

#[derive(Debug, Serialize)]
struct Geometry {
    map: MapSpec,
    start_position: [f64; 2],
    start_radius: f64,
    mine_position: Option<[f64; 2]>,
    mine_radius: Option<f64>,
    robots: u32,
    robot_radius: f64,
    speed: f64,
    perception_range: f64,
    signal_range: f64,
    wall_reaction: altruist_sim::WallReaction,
    explore_turn: f64,
}

const PAPER: &str = "§4.2: 30 robots, long narrow corridor, mine at the right end, mean time over 500 runs per \
                     type until a robot reaches the mine: random 226 iterations; sliding 5.9 %, altruism-goal \
                     13.6 %, repulsion 17.5 % better";

/// The per-run outcomes of one paper type.
fn run_paper_type(
    ctx: &Context<'_>,
    base: &Scenario,
    name: &str,
    features: Features,
) -> Result<Vec<(u64, Arrival)>, ExperimentError> {
    ctx.batch(&format!("corridor {name}"), |run, seed| {
        let mut s = base.clone();
        s.seed = seed;
        s.features = features;
        let mut sim = build(&s, name, run, seed)?;
        Ok((seed, first_arrival(&mut sim)))
    })
}

/// The corridor's base scenario: the calibrated one with the overrides; a changed corridor keeps
/// the start at its left end and the mine at its right end.
pub(crate) fn prepare(ctx: &Context<'_>) -> Result<(Scenario, Readings, Knobs), ExperimentError> {
    let calibrated = calibrated_scenario();
    let prepared = ctx.prepare(
        "corridor",
        calibrated.clone(),
        &[("features", "each robot type switches the features on cumulatively")],
    )?;
    let knobs = Knobs::parse(&prepared.knobs)?;
    let mut base = prepared.scenario;
    // Each physics has its own calibrated length, unless the map was set.
    let map_set = ctx.opts.overrides.iter().any(|o| o.trim_start().starts_with("world.map"));
    if !map_set && let MapSpec::Corridor { width, .. } = base.world.map {
        base.world.map =
            MapSpec::Corridor { length: altruist_sim::scenario::corridor_length(base.world.physics), width };
    }
    if base.world.map != calibrated.world.map || knobs.start_length.is_some() {
        place_on_corridor(&mut base, knobs.start_length.unwrap_or(CORRIDOR_START));
    }
    if let Some(v) = knobs.emit_relaxing {
        base.model.emit_relaxing = v;
    }
    if let Some(v) = knobs.trap_rule {
        base.model.trap_rule = v;
    }
    Ok((base.clone(), Readings::of(&base), knobs))
}

pub(crate) fn run(ctx: &Context<'_>) -> Result<ExperimentReport, ExperimentError> {
    let (base, readings, knobs) = prepare(ctx)?;
    let kinds = knobs.kinds();
    let mut outcomes = Vec::with_capacity(kinds.len());
    let mut all_types = Vec::with_capacity(kinds.len());
    for &kind in &kinds {
        match ROBOT_TYPES.iter().find(|(name, _)| *name == kind.name()) {
            Some(&(name, features)) => {
                outcomes.push(run_paper_type(ctx, &base, name, features)?);
                all_types.push((name, features));
            }
            // Not in the paper: ORCA as a fifth type, on the same seeds (`orca.rs`).
            None => {
                outcomes.push(crate::orca::corridor_runs(ctx, &base)?);
                all_types.push(crate::orca::ORCA_TYPE);
            }
        }
    }

    let times: Vec<Vec<f64>> = outcomes.iter().map(|o| o.iter().map(|(_, a)| a.time).collect()).collect();
    // Improvements are measured against `random`, when it runs (it is then first).
    let reference = (kinds.first() == Some(&RobotKind::Random)).then(|| times[0].clone());
    let mut types = Vec::new();
    for (k, ((name, features), t)) in all_types.iter().zip(&times).enumerate() {
        let s = Summary::of(t)?;
        let against = reference.as_deref().filter(|_| k > 0);
        let (imp, boot) = match against {
            None => (None, None),
            Some(r) => (improvement(r, t).ok(), improvement_bootstrap(r, t, 10_000, ctx.opts.seed).ok()),
        };
        let paper_improvement_pct = ROBOT_TYPES[1..]
            .iter()
            .position(|(paper, _)| paper == name)
            .and_then(|j| PAPER_IMPROVEMENT.get(j).copied());
        types.push(TypeSummary {
            name,
            features: *features,
            runs: s.count,
            mean: s.mean,
            sd: s.sd,
            median: s.median,
            share_of_mean_over_300: share_of_mean_over(t, LONG_RUN),
            runs_over_300: t.iter().filter(|&&x| x > LONG_RUN).count() as f64 / t.len().max(1) as f64,
            min: s.min,
            max: s.max,
            ci95_low: s.ci95.map(|c| c.low),
            ci95_high: s.ci95.map(|c| c.high),
            improvement_pct: match (k, &reference) {
                (0, Some(_)) => Some(0.0),
                (_, Some(r)) => Some(imp.map_or(100.0 * (1.0 - s.mean / mean(r)), |i| i.percent)),
                (_, None) => None,
            },
            improvement_ci95_low: imp.map(|i| i.ci95.low),
            improvement_ci95_high: imp.map(|i| i.ci95.high),
            improvement_bootstrap_ci95: boot.map(|b| b.ci95),
            paper_improvement_pct,
            timeouts: outcomes[k].iter().filter(|(_, a)| a.first_arrival.is_none()).count(),
            welch_p_vs_previous: if k == 0 { None } else { welch_t_test(&times[k - 1], t).ok().map(|w| w.p_value) },
            overlaps: outcomes[k].iter().map(|(_, a)| a.overlaps).sum(),
        });
    }
    let paper_types = types.iter().filter(|t| t.paper_improvement_pct.is_some() || t.name == "random").count();
    let order_as_paper = (paper_types == ROBOT_TYPES.len())
        .then(|| types[..ROBOT_TYPES.len()].windows(2).all(|w| w[0].mean > w[1].mean));
    let random_ok = reference.as_ref().map(|_| (types[0].mean - PAPER_RANDOM_MEAN).abs() <= 0.1 * PAPER_RANDOM_MEAN);

    let mut runs = Table::new(["type", "run", "seed", "first_arrival", "time", "timeout", "overlaps"])?;
    for ((name, _), o) in all_types.iter().zip(&outcomes) {
        for (i, (seed, a)) in o.iter().enumerate() {
            runs.push_row(vec![
                (*name).into(),
                i.into(),
                (*seed).into(),
                a.first_arrival.into(),
                a.time.into(),
                a.first_arrival.is_none().into(),
                a.overlaps.into(),
            ])?;
        }
    }

    let text_table = render(&types, &base, &readings);
    let summary = CorridorSummary {
        header: ctx.header("corridor", PAPER),
        geometry: Geometry {
            map: base.world.map.clone(),
            start_position: base.world.start.position.map(clean),
            start_radius: clean(base.world.start.radius),
            mine_position: base.world.mines.first().map(|m| m.position.map(clean)),
            mine_radius: base.world.mines.first().map(|m| clean(m.radius)),
            robots: base.robots.count,
            robot_radius: clean(base.robots.radius),
            speed: clean(base.robots.speed),
            perception_range: clean(base.robots.perception_range),
            signal_range: clean(base.robots.signal_range),
            wall_reaction: base.robots.wall_reaction,
            explore_turn: clean(base.extractor.explore_turn),
        },
        horizon: base.steps,
        readings,
        timeouts_rule: "a run with no robot at the mine by the horizon enters every statistic with the horizon as \
                        its time (a lower bound), and is counted in `timeouts`",
        improvement_interval: "Fieller's 95 % interval for the ratio of two independent means (the arms share \
                               seeds and start placements, so treating them as independent is conservative if \
                               anything); a seeded percentile bootstrap is given as a cross-check",
        paper_random_mean: PAPER_RANDOM_MEAN,
        types,
        order_as_paper,
        random_within_10pct_of_226: random_ok,
    };
    Ok(ExperimentReport { name: "corridor".into(), text_table, summary: to_json(&summary)?, runs, scenario: base })
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn interval(low: Option<f64>, high: Option<f64>, digits: usize) -> Value {
    match (low, high) {
        (Some(l), Some(h)) => format!("[{l:.digits$}, {h:.digits$}]").into(),
        _ => Value::Missing,
    }
}

fn render(types: &[TypeSummary], base: &Scenario, readings: &Readings) -> String {
    let mut t = Table::new([
        "type",
        "runs",
        "mean",
        "sd",
        "median",
        ">300 share of mean",
        "95% CI of mean",
        "improvement %",
        "95% CI",
        "paper %",
        "timeouts",
        "p vs prev",
    ])
    .unwrap_or_default();
    for s in types {
        let _ = t.push_row(vec![
            s.name.into(),
            s.runs.into(),
            s.mean.into(),
            s.sd.into(),
            s.median.into(),
            format!("{:.1} %", 100.0 * s.share_of_mean_over_300).into(),
            interval(s.ci95_low, s.ci95_high, 1),
            s.improvement_pct.into(),
            interval(s.improvement_ci95_low, s.improvement_ci95_high, 1),
            s.paper_improvement_pct.into(),
            s.timeouts.into(),
            s.welch_p_vs_previous.map(|p| format!("{p:.2e}")).into(),
        ]);
    }
    let geometry = match base.world.map {
        MapSpec::Corridor { length, width } => format!("corridor {length}×{width} cells"),
        _ => "custom map".into(),
    };
    let mut out = format!(
        "corridor (§4.2): {} robots, {geometry}, horizon {}, wall reaction {}, signal range {}, radius {}{}\n",
        base.robots.count,
        base.steps,
        spelled(&base.robots.wall_reaction),
        base.robots.signal_range,
        base.robots.radius,
        if *readings == Readings::default() {
            String::new()
        } else {
            format!(", readings {}", readings.changed().join(" "))
        },
    );
    out.push_str(&t.render_text(1));
    out.push_str("paper: random 226 iterations; 5.9 %, 13.6 %, 17.5 % better\n");
    out
}

/// A value as TOML and JSON spell it (`new-heading`), for the text a user reads beside them.
fn spelled<T: Serialize>(value: &T) -> String {
    match serde_json::to_value(value) {
        Ok(serde_json::Value::String(s)) => s,
        Ok(other) => other.to_string(),
        Err(_) => String::new(),
    }
}

/// One length of a calibration: `random` alone on a corridor of that length.
#[derive(Debug, Clone)]
pub struct Calibration {
    /// Free length of the corridor, cells.
    pub length: u32,
    /// Mean, median, interval… of `random`'s time.
    pub summary: Summary,
    /// Runs with no arrival by the horizon.
    pub timeouts: usize,
    /// Share of the mean supplied by runs longer than 300 steps.
    pub share_over_300: f64,
}

/// Calibration: the mean time of `random` on corridors of each of `lengths` (width
/// [`CORRIDOR_WIDTH`] unless an override changes it), `runs` runs each, seeded from `seed`.
/// `overrides` are the corridor experiment's `--set KEY=VALUE` (the map's length is then set to
/// each of `lengths`).
pub fn calibrate(
    lengths: &[u32],
    runs: u64,
    seed: u64,
    threads: Option<usize>,
    overrides: &[String],
) -> Result<Vec<Calibration>, ExperimentError> {
    let opts = crate::experiment::ExperimentOptions {
        runs: Some(runs),
        seed,
        threads,
        overrides: overrides.to_vec(),
        ..Default::default()
    };
    let ctx = Context { runs, opts: &opts };
    let (base, _, _) = prepare(&ctx)?;
    let start = match base.world.start.radius {
        r if r > 0.0 => (2.0 * r).round() as u32,
        _ => CORRIDOR_START,
    };
    lengths
        .iter()
        .map(|&length| {
            let mut base = base.clone();
            if let MapSpec::Corridor { width, .. } = base.world.map {
                base.world.map = MapSpec::Corridor { length, width };
                place_on_corridor(&mut base, start);
            }
            let arrivals = ctx.batch(&format!("calibrate {length}"), |run, seed| {
                let mut s = base.clone();
                s.seed = seed;
                s.features = ROBOT_TYPES[0].1;
                let mut sim = build(&s, "random", run, seed)?;
                Ok(first_arrival(&mut sim))
            })?;
            let t: Vec<f64> = arrivals.iter().map(|a| a.time).collect();
            let timeouts = arrivals.iter().filter(|a| a.first_arrival.is_none()).count();
            Ok(Calibration {
                length,
                summary: Summary::of(&t)?,
                timeouts,
                share_over_300: share_of_mean_over(&t, LONG_RUN),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn calibrated_corridor_is_the_builtin_on_the_pixel_world() {
        let c = calibrated_scenario();
        assert_eq!(Scenario::builtin("corridor").unwrap(), c);
        assert_eq!(c.world.physics, altruist_sim::PhysicsKind::Pixel);
        assert_eq!(c.world.map, MapSpec::Corridor { length: CORRIDOR_LENGTH_PIXEL, width: CORRIDOR_WIDTH });
        assert_eq!(c.world.mines[0].position, [CORRIDOR_LENGTH_PIXEL as f32 - 0.5, 2.5]);
        assert_eq!(corridor_scenario(CORRIDOR_LENGTH_PIXEL, CORRIDOR_WIDTH), c);
        assert_eq!(c.world.start.position, [9.0, 2.5]);
        assert_eq!(c.world.start.radius, 8.0);
    }

    #[test]
    fn the_reading_knobs_set_the_model_switches() {
        let knobs = [("trap_rule".to_string(), "true".to_string()), ("emit_relaxing".into(), "true".into())];
        let k = Knobs::parse(&knobs).unwrap();
        assert_eq!((k.trap_rule, k.emit_relaxing, k.orca), (Some(true), Some(true), true));
        assert!(!Knobs::parse(&[("orca".to_string(), "false".to_string())]).unwrap().orca);
        assert_eq!(Knobs::parse(&[]).unwrap().trap_rule, None, "an absent knob leaves --set model.* alone");
        let mut s = altruist_sim::scenario::corridor();
        s.model.trap_rule = true;
        s.robots.robot_reaction = altruist_sim::RobotReaction::NewHeading;
        let r = Readings::of(&s);
        assert!(r.trap_rule && !r.emit_relaxing);
        assert_eq!(r.changed(), ["robot_reaction=new-heading", "trap_rule=true"]);
        assert!(Readings::default().changed().is_empty());
    }

    #[test]
    fn the_share_of_the_mean_from_long_runs_by_hand() {
        // Times 100, 200, 400, 500: sum 1200, runs over 300 supply 900, 75 %.
        assert_eq!(share_of_mean_over(&[100.0, 200.0, 400.0, 500.0], 300.0), 0.75);
        // Exactly 300 is not over 300.
        let none = share_of_mean_over(&[300.0, 100.0], 300.0);
        assert!(none == 0.0 && none.is_sign_positive(), "{none}");
        assert_eq!(share_of_mean_over(&[], 300.0), 0.0);
    }
}
