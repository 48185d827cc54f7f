//! `recruitment` — §2.3, Fig. 2a: "when an agent perceives an increasing signal, it may decide to
//! follow the call. In this case, the agent also emits an attractive signal in order to call its
//! own acquaintances (implicit recruitment)", with `I = I_p/2` (§4.1).
//!
//! The world: an open field of [`FIELD`] × [`FIELD`] cells, one mine in its centre (volume and rate
//! large enough never to run out or saturate), robot 0 placed on the mine and loading, the other
//! robots exploring, placed uniformly at random (seeded) at least [`CLEAR`] units from the mine so
//! that nobody perceives it at the start (perception 5 + mine radius 1.5 = 6.5). Containers hold
//! 10⁶, so nobody leaves the mine full; energy is unlimited.
//!
//! Measures: the step at which the 2nd, 3rd, 4th and 5th robot reached the mine (robot 0 is the
//! 1st; a robot has reached it the first time its centre is inside the mine's disc, whatever it
//! does afterwards). A run in which the k-th robot has not arrived by the horizon is censored: it
//! enters the statistics of that k with the horizon as its time, and is counted.
//!
//! Three arms:
//!
//! - `relay`: the model as it is: calls, and followers of a rising call relay it (`I = I_p/2`);
//! - `no-relay`: calls, but a robot that follows a rising call does not relay it
//!   (`model.relay_calls = false`): its `I` is not emitted and relaxes to 0;
//! - `no-signals`: no signal at all (`features.signals = false`): robots find the mine by exploring.

use altruist_model::{Activity, ExtractorTask, Features};
use altruist_sim::{BaseSignal, BaseSpec, MapSpec, MineSpec, PhysicsKind, Scenario, Simulation, StartSpec};
use serde::Serialize;

use crate::experiment::{Context, ExperimentError, ExperimentReport, Header, build, to_json, unknown_knob};
use crate::measures::{Stats, clean};
use crate::output::Table;
use crate::seeding::SplitMix64;

/// Side of the open field, cells.
pub const FIELD: u32 = 50;
/// Robots, the loader included.
pub const ROBOTS: u32 = 25;
/// Explorers start at least this far from the mine's centre.
pub const CLEAR: f32 = 7.0;
/// Arrivals measured: the 2nd to the 5th robot.
pub const ARRIVALS: usize = 4;
/// Horizon, steps.
pub const HORIZON: u64 = 2000;

/// The arms.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Arm {
    /// Calls, relayed.
    Relay,
    /// Calls, not relayed (followers silenced).
    NoRelay,
    /// No signals.
    NoSignals,
}

impl Arm {
    /// All arms.
    pub const ALL: [Arm; 3] = [Arm::Relay, Arm::NoRelay, Arm::NoSignals];

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Arm::Relay => "relay",
            Arm::NoRelay => "no-relay",
            Arm::NoSignals => "no-signals",
        }
    }

    fn features(self) -> Features {
        match self {
            Arm::Relay | Arm::NoRelay => Features::default(),
            Arm::NoSignals => Features { signals: false, ..Features::default() },
        }
    }
}

/// The field's scenario for run seed `seed`: explorers placed at random (from `seed`), robot 0 on
/// the mine.
pub fn scenario(base: &Scenario, seed: u64) -> Scenario {
    let mut s = base.clone();
    s.seed = seed;
    let n = s.robots.count.max(1) as usize;
    let r = s.robots.radius;
    let size = match &s.world.map {
        MapSpec::Ascii { rows, cell_size } => {
            [rows.first().map_or(0, |l| l.chars().count()) as f32 * cell_size, rows.len() as f32 * cell_size]
        }
        _ => [FIELD as f32, FIELD as f32],
    };
    let mine = s.world.mines.first().map_or([size[0] / 2.0, size[1] / 2.0], |m| m.position);
    // On the pixel world a robot is a cell: no two start positions in one cell.
    let pixel = s.world.physics == PhysicsKind::Pixel;
    let cell = match &s.world.map {
        MapSpec::Ascii { cell_size, .. } => *cell_size,
        _ => 1.0,
    };
    let same_cell = |p: [f32; 2], q: [f32; 2]| {
        (p[0] / cell).floor() == (q[0] / cell).floor() && (p[1] / cell).floor() == (q[1] / cell).floor()
    };
    let mut rng = SplitMix64::new(seed ^ 0x0052_4543_5255_4954);
    let mut positions = vec![mine];
    let mut tries = 0u32;
    while positions.len() < n && tries < 1_000_000 {
        tries += 1;
        let p = [r + (size[0] - 2.0 * r) * rng.next_f64() as f32, r + (size[1] - 2.0 * r) * rng.next_f64() as f32];
        let far = (p[0] - mine[0]).hypot(p[1] - mine[1]) >= CLEAR;
        let free = positions
            .iter()
            .all(|q| (p[0] - q[0]).hypot(p[1] - q[1]) >= 2.0 * r + 0.05 && !(pixel && same_cell(p, *q)));
        if far && free {
            positions.push(p);
        }
    }
    s.world.start.positions = positions;
    s
}

/// The base scenario of the experiment.
pub fn base_scenario() -> Scenario {
    let mut s = Scenario::builtin("extractor").unwrap_or_else(altruist_sim::scenario::extractor);
    s.name = "recruitment".into();
    s.description = "Open field, one robot loading at a mine, the others exploring (§2.3, Fig. 2a)".into();
    s.steps = HORIZON;
    let f = FIELD as f32;
    s.world.map = MapSpec::Ascii { rows: vec![".".repeat(FIELD as usize); FIELD as usize], cell_size: 1.0 };
    // The paper's world by default (`--physics continuous` for discs).
    s.world.physics = PhysicsKind::Pixel;
    s.world.base_signal = BaseSignal::Beacon;
    s.world.base = BaseSpec { position: [2.0, 2.0], radius: 1.5 };
    // The mine on a cell's centre, so that on the pixel world its disc holds the 9 cells around it
    // (on a cell corner it would hold 4, and the 5th robot could never arrive).
    let centre = f / 2.0 + 0.5;
    s.world.mines = vec![MineSpec { position: [centre, centre], radius: 1.5, volume: 1e6, max_rate: 100.0 }];
    s.robots.count = ROBOTS;
    s.robots.energy_max = 1e9;
    s.robots.energy_per_step = 0.0;
    s.robots.energy_per_distance = 0.0;
    s.robots.load_max = 1e6;
    s.world.start = StartSpec { position: [f / 2.0, f / 2.0], radius: f, positions: Vec::new() };
    s
}

/// One run.
#[derive(Debug, Clone, PartialEq)]
pub struct Arrivals {
    /// Step of the arrival of the 2nd, 3rd, … robot (`None`: not by the horizon).
    pub at: [Option<u64>; ARRIVALS],
    /// Robots that followed a call at some point.
    pub recruited: u32,
    /// Overlaps seen (must be 0).
    pub overlaps: u64,
}

/// Runs until the 5th robot arrives or the horizon.
pub fn run_arrivals(sim: &mut Simulation) -> Arrivals {
    let horizon = sim.scenario().steps;
    let n = sim.robots().len();
    let mut arrived = vec![false; n];
    arrived[0] = true;
    let mut followed = vec![false; n];
    let mut count = 0usize;
    let mut at = [None; ARRIVALS];
    while sim.step_count() < horizon && count < ARRIVALS {
        sim.step(&mut ());
        let t = sim.step_count();
        let robots = sim.robots();
        for i in 1..n {
            let s = robots.state(i as u32);
            if s.activity == Activity::Altruism && s.followed.is_some_and(|f| f.sign > 0.0) {
                followed[i] = true;
            }
            if !arrived[i] && robots.own(i as u32).mine != altruist_sim::NO_MINE {
                arrived[i] = true;
                if count < ARRIVALS {
                    at[count] = Some(t);
                }
                count += 1;
            }
        }
    }
    Arrivals { at, recruited: followed.iter().filter(|f| **f).count() as u32, overlaps: sim.metrics().overlaps }
}

#[derive(Debug, Serialize)]
struct ArmSummary {
    arm: Arm,
    features: Features,
    runs: usize,
    /// Per k = 2..5: statistics of the arrival time with censored runs at the horizon.
    arrivals: Vec<ArrivalSummary>,
    mean_recruited: f64,
    overlaps: u64,
}

#[derive(Debug, Serialize)]
struct ArrivalSummary {
    robot: usize,
    time: Stats,
    not_arrived: usize,
}

#[derive(Debug, Serialize)]
struct RecruitmentSummary {
    #[serde(flatten)]
    header: Header,
    field: u32,
    robots: u32,
    horizon: u64,
    signal_range: f64,
    perception_range: f64,
    censoring: &'static str,
    relay_switch: &'static str,
    arms: Vec<ArmSummary>,
}

const PAPER: &str = "§2.3, Fig. 2a and §4.1: a robot following a rising call relays a weaker one (I = I_p/2), which \
                     recruits robots further away (no numbers given)";

pub(crate) fn run(ctx: &Context<'_>) -> Result<ExperimentReport, ExperimentError> {
    let prepared = ctx.prepare(
        "recruitment",
        base_scenario(),
        &[
            ("features", "the arms switch the signals on and off"),
            ("world.start", "robot 0 is placed on the mine, the others at random"),
        ],
    )?;
    if let Some((k, v)) = prepared.knobs.first() {
        return Err(unknown_knob("recruitment", k, v, "none"));
    }
    let base = prepared.scenario;
    let load = Activity::Task(ExtractorTask::LoadContainer.id());
    let mut runs =
        Table::new(["arm", "run", "seed", "robot_2", "robot_3", "robot_4", "robot_5", "recruited", "overlaps"])?;
    let mut arms = Vec::new();
    for arm in Arm::ALL {
        let results = ctx.batch(&format!("recruitment {}", arm.name()), |run, seed| {
            let mut s = scenario(&base, seed);
            s.features = arm.features();
            s.model.relay_calls = arm != Arm::NoRelay;
            let mut sim = build(&s, arm.name(), run, seed)?;
            let mut loader = *sim.robots().state(0);
            loader.activity = load;
            sim.set_robot_state(0, loader);
            Ok((seed, run_arrivals(&mut sim)))
        })?;
        for (i, (seed, a)) in results.iter().enumerate() {
            let mut row = vec![arm.name().into(), i.into(), (*seed).into()];
            row.extend(a.at.iter().map(|t| (*t).into()));
            row.push(a.recruited.into());
            row.push(a.overlaps.into());
            runs.push_row(row)?;
        }
        let horizon = base.steps as f64;
        let arrivals = (0..ARRIVALS)
            .map(|k| {
                let t: Vec<f64> = results.iter().map(|(_, a)| a.at[k].map_or(horizon, |t| t as f64)).collect();
                ArrivalSummary {
                    robot: k + 2,
                    time: Stats::of(&t),
                    not_arrived: results.iter().filter(|(_, a)| a.at[k].is_none()).count(),
                }
            })
            .collect();
        let n = results.len();
        arms.push(ArmSummary {
            arm,
            features: arm.features(),
            runs: n,
            arrivals,
            mean_recruited: results.iter().map(|(_, a)| a.recruited as f64).sum::<f64>() / n.max(1) as f64,
            overlaps: results.iter().map(|(_, a)| a.overlaps).sum(),
        });
    }

    let mut t =
        Table::new(["arm", "runs", "2nd robot", "3rd robot", "4th robot", "5th robot", "not arrived", "recruited"])?;
    for a in &arms {
        let mut row = vec![a.arm.name().into(), a.runs.into()];
        row.extend(a.arrivals.iter().map(|x| x.time.text(1).into()));
        row.push(a.arrivals.iter().map(|x| x.not_arrived.to_string()).collect::<Vec<_>>().join("/").into());
        row.push(a.mean_recruited.into());
        t.push_row(row)?;
    }
    let text_table = format!(
        "recruitment (§2.3, Fig. 2a): {} robots on a {f}×{f} field, robot 0 loading at the central mine, horizon {}; \
         mean step of arrival [95% CI]\n{}",
        base.robots.count,
        base.steps,
        t.render_text(1),
        f = FIELD,
    );
    let summary = RecruitmentSummary {
        header: ctx.header("recruitment", PAPER),
        field: FIELD,
        robots: base.robots.count,
        horizon: base.steps,
        signal_range: clean(base.robots.signal_range),
        perception_range: clean(base.robots.perception_range),
        censoring: "a robot not arrived by the horizon enters the statistics with the horizon as its time",
        relay_switch: "`no-relay` sets model.relay_calls = false: followers of a rising call do not emit",
        arms,
    };
    Ok(ExperimentReport { name: "recruitment".into(), text_table, summary: to_json(&summary)?, runs, scenario: base })
}
