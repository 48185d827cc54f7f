//! `network` — the paper's open question (§5, "experiments with real robots"): what happens to the
//! cooperation when signals arrive late or not at all. The paper's robots hear every signal in
//! range at once; here the signals travel over a network that loses each message with
//! probability `loss` and delivers it `delay` steps late (`[network]`, `altruist_sim`'s
//! `NetworkParams`), and the signal range may be scaled.
//!
//! For every cell of the grid loss × delay × range, two measures, each beside the in-process run
//! (the cell loss 0, delay 0, range × 1 is the ordinary run, to the bit) and beside the robots that
//! use no signal at all (which no network can change):
//!
//! - **corridor** (§4.2): the time until a robot reaches the mine, for the `repulsion` type (every
//!   mechanism on), on the corridor experiment's own world (the calibrated pixel corridor unless
//!   `--physics` says otherwise); `sliding` is the no-signal reference;
//! - **extractor** (§4.2): the volume delivered by step 2000 and the recruitment measures of the
//!   `extractor` experiment (robots reaching a found mine within 200 steps of its first loading,
//!   steps with three robots or more at one mine), on the built-in `extractor` scenario (continuous
//!   unless `--physics` says otherwise); the same robots with `features.signals = false` are the
//!   reference.
//!
//! Runs are paired: run `i` of every cell is seeded `run_seed(S, i)`, so the cells share start
//! placements; which messages are lost is a hash of the run's seed, the step and the pair.
//!
//! Knobs (`--set experiment.KEY=VALUE`; lists as `a,b,c` or a TOML array):
//!
//! - `loss=…` (default `0,0.1,0.25,0.5`), `delay=…` steps (default `0,1,2,5`), `range=…` factors of
//!   each world's own signal range (default `1`);
//! - `extractor_runs=N`: runs per cell of the extractor (default [`EXTRACTOR_RUNS`]; `--runs` sets
//!   the corridor's, default 200);
//! - `corridor=false` / `extractor=false` leaves that part out.

use altruist_model::{Features, ROBOT_TYPES};
use altruist_sim::{NetworkParams, Scenario};
use serde::Serialize;

use crate::corridor::{self, first_arrival};
use crate::experiment::{
    Context, ExperimentError, ExperimentOptions, ExperimentReport, Header, bad_knob_value, build, knob_bool, to_json,
    unknown_knob,
};
use crate::extractor::{Outcome, measure, physics_name};
use crate::measures::{Stats, clean};
use crate::output::{Table, Value};
use crate::overrides::split_assignment;
use crate::stats::improvement;

/// Runs per cell of the extractor part unless `experiment.extractor_runs` says otherwise.
pub const EXTRACTOR_RUNS: u64 = 20;

const PAPER: &str = "§5: \"experiments with real robots\" are the paper's future work; its robots hear every \
                     signal within range at once. Not a result of the paper: the network's effect, measured";

const KNOBS: &str = "loss, delay, range, extractor_runs, corridor, extractor";

/// The grid and what to run.
#[derive(Debug, Clone, PartialEq)]
struct Knobs {
    loss: Vec<f32>,
    delay: Vec<u32>,
    range: Vec<f32>,
    extractor_runs: u64,
    corridor: bool,
    extractor: bool,
}

/// `a,b,c` or `[a, b, c]`, each parsed by `parse`; at least one.
fn list<T>(key: &str, v: &str, expected: &str, parse: impl Fn(&str) -> Option<T>) -> Result<Vec<T>, ExperimentError> {
    let inner = v.trim().strip_prefix('[').and_then(|l| l.strip_suffix(']')).unwrap_or(v);
    let items: Option<Vec<T>> = inner.split(',').map(|x| parse(x.trim())).collect();
    match items {
        Some(items) if !items.is_empty() => Ok(items),
        _ => Err(bad_knob_value("network", key, v, expected)),
    }
}

impl Knobs {
    fn parse(knobs: &[(String, String)]) -> Result<Knobs, ExperimentError> {
        let mut k = Knobs {
            loss: vec![0.0, 0.1, 0.25, 0.5],
            delay: vec![0, 1, 2, 5],
            range: vec![1.0],
            extractor_runs: EXTRACTOR_RUNS,
            corridor: true,
            extractor: true,
        };
        for (key, v) in knobs {
            match key.as_str() {
                "loss" => {
                    k.loss = list(key, v, "loss=P,… with 0 ≤ P ≤ 1", |x| {
                        x.parse::<f32>().ok().filter(|p| (0.0..=1.0).contains(p))
                    })?
                }
                "delay" => {
                    k.delay = list(key, v, "delay=D,… steps with 0 ≤ D ≤ 16", |x| {
                        x.parse::<u32>().ok().filter(|&d| d <= altruist_sim::scenario::network::MAX_DELAY)
                    })?
                }
                "range" => {
                    k.range = list(key, v, "range=F,… factors of the signal range, 0 < F ≤ 10", |x| {
                        x.parse::<f32>().ok().filter(|f| *f > 0.0 && *f <= 10.0)
                    })?
                }
                "extractor_runs" => match v.parse::<u64>() {
                    Ok(n) if n >= 2 => k.extractor_runs = n,
                    _ => return Err(bad_knob_value("network", key, v, "extractor_runs=N with N ≥ 2")),
                },
                "corridor" => k.corridor = knob_bool("network", key, v)?,
                "extractor" => k.extractor = knob_bool("network", key, v)?,
                _ => return Err(unknown_knob("network", key, v, KNOBS)),
            }
        }
        if !k.corridor && !k.extractor {
            return Err(bad_knob_value("network", "corridor", "false", "at least one of corridor, extractor"));
        }
        Ok(k)
    }

    /// The cells, in table order: range, then delay, then loss.
    fn cells(&self) -> Vec<Cell> {
        let mut cells = Vec::new();
        for &range in &self.range {
            for &delay in &self.delay {
                for &loss in &self.loss {
                    cells.push(Cell { loss, delay, range });
                }
            }
        }
        cells
    }
}

/// One cell of the grid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
struct Cell {
    #[serde(serialize_with = "shortest")]
    loss: f32,
    delay: u32,
    #[serde(serialize_with = "shortest")]
    range: f32,
}

/// An `f32` written as its shortest decimal ([`clean`]).
fn shortest<S: serde::Serializer>(x: &f32, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f64(clean(*x))
}

impl Cell {
    fn is_ideal(self) -> bool {
        self.loss == 0.0 && self.delay == 0 && self.range == 1.0
    }

    fn apply(self, base: &Scenario) -> Scenario {
        let mut s = base.clone();
        s.network = NetworkParams { loss: self.loss, delay: self.delay };
        s.robots.signal_range = base.robots.signal_range * self.range;
        s
    }

    fn name(self) -> String {
        format!("loss {} delay {} range ×{}", clean(self.loss), self.delay, clean(self.range))
    }
}

/// The corridor's first-arrival times of one arm.
#[derive(Debug, Clone, Serialize)]
struct CorridorRow {
    arm: String,
    cell: Option<Cell>,
    robot_type: &'static str,
    time: Stats,
    timeouts: usize,
    /// Change of the mean time against the in-process run of the same type, in percent (negative:
    /// faster), with Fieller's interval.
    change_vs_in_process_pct: Option<f64>,
    change_ci95_low: Option<f64>,
    change_ci95_high: Option<f64>,
}

/// The extractor's measures of one arm.
#[derive(Debug, Clone, Serialize)]
struct ExtractorRow {
    arm: String,
    cell: Option<Cell>,
    signals: bool,
    delivered: Stats,
    arrivals: Stats,
    via_relay: Stats,
    crowded_samples: Stats,
    delivered_vs_in_process_pct: Option<f64>,
    delivered_vs_no_signals: Option<f64>,
}

#[derive(Debug, Serialize)]
struct NetworkSummary {
    #[serde(flatten)]
    header: Header,
    loss_rule: &'static str,
    delay_rule: &'static str,
    corridor_physics: Option<&'static str>,
    corridor_signal_range: Option<f64>,
    corridor: Vec<CorridorRow>,
    extractor_physics: Option<&'static str>,
    extractor_signal_range: Option<f64>,
    extractor_runs_per_cell: Option<u64>,
    extractor: Vec<ExtractorRow>,
}

/// The options with this experiment's knobs taken out, for the corridor's own preparation.
fn without_knobs(opts: &ExperimentOptions) -> ExperimentOptions {
    let mut o = opts.clone();
    o.overrides.retain(|a| !split_assignment(a).is_ok_and(|(k, _)| k.starts_with("experiment.")));
    o
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

pub(crate) fn run(ctx: &Context<'_>) -> Result<ExperimentReport, ExperimentError> {
    let mut knob_pairs = Vec::new();
    for a in &ctx.opts.overrides {
        let (key, value) = split_assignment(a)?;
        if let Some(k) = key.strip_prefix("experiment.") {
            knob_pairs.push((k.to_owned(), value.to_owned()));
        } else if key == "network" || key.starts_with("network.") {
            return Err(ExperimentError::Controlled {
                experiment: "network",
                key: key.to_owned(),
                why: "the experiment's grid sets the network (experiment.loss, experiment.delay)",
            });
        }
    }
    let knobs = Knobs::parse(&knob_pairs)?;
    let cells = knobs.cells();
    // The extractor's base: the built-in scenario with the overrides (only when it runs, so that
    // a corridor override such as `world.map.length` does not have to fit it).
    let extractor_base = if knobs.extractor {
        let builtin = Scenario::builtin("extractor").unwrap_or_else(altruist_sim::scenario::extractor);
        let controlled = [("features", "the arms set the features (signals on, or off for the reference)")];
        Some(ctx.prepare("network", builtin, &controlled)?.scenario)
    } else {
        None
    };

    let mut runs = Table::new([
        "part",
        "arm",
        "loss",
        "delay",
        "range_factor",
        "signals",
        "run",
        "seed",
        "time",
        "timeout",
        "delivered",
        "arrivals",
        "via_relay",
        "crowded_samples",
        "overlaps",
    ])?;

    // The corridor: `repulsion` in every cell, `sliding` (no signal) once.
    let mut corridor_rows = Vec::new();
    let mut corridor_base = None;
    if knobs.corridor {
        let plain = without_knobs(ctx.opts);
        let sub = Context { runs: ctx.runs, opts: &plain };
        let (base, _, _) = corridor::prepare(&sub)?;
        let [_, sliding, _, repulsion] = ROBOT_TYPES;
        let mut arms: Vec<(String, Option<Cell>, &'static str, Features)> =
            vec![("sliding (no signal)".into(), None, sliding.0, sliding.1)];
        arms.extend(cells.iter().map(|&c| (c.name(), Some(c), repulsion.0, repulsion.1)));
        let mut times: Vec<Vec<f64>> = Vec::new();
        let mut timeouts = Vec::new();
        for (arm, cell, _, features) in &arms {
            let scenario = cell.map_or_else(|| base.clone(), |c| c.apply(&base));
            let outcomes = ctx.batch(&format!("network corridor {arm}"), |run, seed| {
                let mut s = scenario.clone();
                s.seed = seed;
                s.features = *features;
                let mut sim = build(&s, arm, run, seed)?;
                Ok((seed, first_arrival(&mut sim)))
            })?;
            for (i, (seed, a)) in outcomes.iter().enumerate() {
                runs.push_row(run_row(
                    ("corridor", arm, *cell, features.signals),
                    (i, *seed),
                    [
                        a.time.into(),
                        a.first_arrival.is_none().into(),
                        None::<f64>.into(),
                        None::<u32>.into(),
                        None::<u32>.into(),
                        None::<u32>.into(),
                        a.overlaps.into(),
                    ],
                ))?;
            }
            timeouts.push(outcomes.iter().filter(|(_, a)| a.first_arrival.is_none()).count());
            times.push(outcomes.iter().map(|(_, a)| a.time).collect());
        }
        let in_process = cells.iter().position(|c| c.is_ideal()).map(|k| times[k + 1].clone());
        for (k, (arm, cell, robot_type, _)) in arms.iter().enumerate() {
            let change = match (&in_process, cell) {
                (Some(r), Some(_)) => improvement(r, &times[k]).ok(),
                _ => None,
            };
            corridor_rows.push(CorridorRow {
                arm: arm.clone(),
                cell: *cell,
                robot_type,
                time: Stats::of(&times[k]),
                timeouts: timeouts[k],
                // `improvement` is the reduction of the mean time: its opposite is the change.
                // (`+ 0.0` writes the in-process cell's −0 as 0.)
                change_vs_in_process_pct: change.map(|i| -i.percent + 0.0),
                change_ci95_low: change.map(|i| -i.ci95.high + 0.0),
                change_ci95_high: change.map(|i| -i.ci95.low + 0.0),
            });
        }
        corridor_base = Some(base);
    }

    // The extractor: signals in every cell, no signals once.
    let mut extractor_rows = Vec::new();
    if let Some(extractor_base) = &extractor_base {
        let sub = Context { runs: knobs.extractor_runs, opts: ctx.opts };
        let mut arms: Vec<(String, Option<Cell>, bool)> = vec![("no signals".into(), None, false)];
        arms.extend(cells.iter().map(|&c| (c.name(), Some(c), true)));
        let mut outcomes: Vec<Vec<(u64, Outcome)>> = Vec::new();
        for (arm, cell, signals) in &arms {
            let scenario = cell.map_or_else(|| extractor_base.clone(), |c| c.apply(extractor_base));
            let o = sub.batch(&format!("network extractor {arm}"), |run, seed| {
                let mut s = scenario.clone();
                s.seed = seed;
                s.features.signals = *signals;
                let mut sim = build(&s, arm, run, seed)?;
                Ok((seed, measure(&mut sim)))
            })?;
            for (i, (seed, x)) in o.iter().enumerate() {
                runs.push_row(run_row(
                    ("extractor", arm, *cell, *signals),
                    (i, *seed),
                    [
                        None::<f64>.into(),
                        None::<bool>.into(),
                        x.delivered.into(),
                        x.counts.arrivals.into(),
                        x.counts.via_relay.into(),
                        x.counts.crowded_samples.into(),
                        x.overlaps.into(),
                    ],
                ))?;
            }
            outcomes.push(o);
        }
        let of =
            |k: usize, f: &dyn Fn(&Outcome) -> f64| -> Vec<f64> { outcomes[k].iter().map(|(_, x)| f(x)).collect() };
        let delivered: Vec<Vec<f64>> = (0..arms.len()).map(|k| of(k, &|x| x.delivered)).collect();
        let in_process = cells.iter().position(|c| c.is_ideal()).map(|k| mean(&delivered[k + 1]));
        let no_signals = mean(&delivered[0]);
        for (k, (arm, cell, signals)) in arms.iter().enumerate() {
            let m = mean(&delivered[k]);
            extractor_rows.push(ExtractorRow {
                arm: arm.clone(),
                cell: *cell,
                signals: *signals,
                delivered: Stats::of(&delivered[k]),
                arrivals: Stats::of(&of(k, &|x| x.counts.arrivals as f64)),
                via_relay: Stats::of(&of(k, &|x| x.counts.via_relay as f64)),
                crowded_samples: Stats::of(&of(k, &|x| x.counts.crowded_samples as f64)),
                delivered_vs_in_process_pct: in_process
                    .filter(|&r| r > 0.0 && cell.is_some())
                    .map(|r| 100.0 * (m / r - 1.0)),
                delivered_vs_no_signals: (no_signals > 0.0).then(|| m / no_signals),
            });
        }
    }

    let text_table = render(&corridor_rows, corridor_base.as_ref(), &extractor_rows, extractor_base.as_ref())?;
    let physics = |s: &Scenario| physics_name(s.world.physics);
    let summary = NetworkSummary {
        header: ctx.header("network", PAPER),
        loss_rule: "each message (emitter, receiver, step of emission) is lost with probability `loss`, by a seeded \
                    hash of the run's seed, the step and the pair; no robot's generator is drawn from",
        delay_rule: "at step t a robot hears what its neighbours broadcast at t − delay (I, ΔI and where they were \
                     then), if that position was within its signal range; nothing in the first `delay` steps",
        corridor_physics: corridor_base.as_ref().map(physics),
        corridor_signal_range: corridor_base.as_ref().map(|s| clean(s.robots.signal_range)),
        corridor: corridor_rows,
        extractor_physics: extractor_base.as_ref().map(physics),
        extractor_signal_range: extractor_base.as_ref().map(|s| clean(s.robots.signal_range)),
        extractor_runs_per_cell: knobs.extractor.then_some(knobs.extractor_runs),
        extractor: extractor_rows,
    };
    let Some(scenario) = corridor_base.or(extractor_base) else {
        return Err(bad_knob_value("network", "corridor", "false", "at least one of corridor, extractor"));
    };
    Ok(ExperimentReport { name: "network".into(), text_table, summary: to_json(&summary)?, runs, scenario })
}

fn pct(v: Option<f64>, low: Option<f64>, high: Option<f64>) -> String {
    match (v, low, high) {
        (Some(v), Some(l), Some(h)) => format!("{v:+.1} [{l:+.1}, {h:+.1}]"),
        (Some(v), _, _) => format!("{v:+.1}"),
        _ => String::new(),
    }
}

fn render(
    corridor_rows: &[CorridorRow],
    corridor_base: Option<&Scenario>,
    extractor_rows: &[ExtractorRow],
    extractor_base: Option<&Scenario>,
) -> Result<String, ExperimentError> {
    let mut out = String::new();
    if let Some(base) = corridor_base {
        let mut t = Table::new(["arm", "type", "runs", "first arrival", "timeouts", "vs in-process %"])?;
        for r in corridor_rows {
            t.push_row(vec![
                r.arm.as_str().into(),
                r.robot_type.into(),
                r.time.n.into(),
                r.time.text(1).into(),
                r.timeouts.into(),
                pct(r.change_vs_in_process_pct, r.change_ci95_low, r.change_ci95_high).into(),
            ])?;
        }
        out.push_str(&format!(
            "network × corridor (§4.2): {} robots, {}, signal range {} × the factor; mean [95% CI] iterations \
             until a robot reaches the mine\n{}",
            base.robots.count,
            physics_name(base.world.physics),
            clean(base.robots.signal_range),
            t.render_text(1)
        ));
    }
    if let Some(extractor_base) = extractor_base {
        let mut t = Table::new([
            "arm",
            "runs",
            "delivered",
            "vs in-process %",
            "÷ no signals",
            "arrivals ≤200",
            "via relay",
            "steps ≥3 at a mine",
        ])?;
        for r in extractor_rows {
            t.push_row(vec![
                r.arm.as_str().into(),
                r.delivered.n.into(),
                r.delivered.text(1).into(),
                pct(r.delivered_vs_in_process_pct, None, None).into(),
                r.delivered_vs_no_signals.map(|x| format!("{x:.2}")).into(),
                r.arrivals.text(1).into(),
                r.via_relay.text(1).into(),
                r.crowded_samples.text(1).into(),
            ])?;
        }
        if !out.is_empty() {
            out.push('\n');
        }
        out.push_str(&format!(
            "network × extractor (§4.2): {} robots, {}, {} steps, signal range {} × the factor; mean [95% CI] per run\n{}",
            extractor_base.robots.count,
            physics_name(extractor_base.world.physics),
            extractor_base.steps,
            clean(extractor_base.robots.signal_range),
            t.render_text(1)
        ));
    }
    out.push_str(
        "the first cell (loss 0, delay 0, range ×1) is the in-process run; a message is lost or late on its own\n",
    );
    Ok(out)
}

/// A row of `runs.csv`: its study, arm, cell (empty for a reference arm) and whether signals are
/// on, then the run and its seed, then the study's seven measures.
fn run_row(
    (study, arm, cell, signals): (&str, &str, Option<Cell>, bool),
    (run, seed): (usize, u64),
    measures: [Value; 7],
) -> Vec<Value> {
    let mut row = vec![
        study.into(),
        arm.into(),
        cell.map(|c| clean(c.loss)).into(),
        cell.map(|c| c.delay).into(),
        cell.map(|c| clean(c.range)).into(),
        signals.into(),
        run.into(),
        seed.into(),
    ];
    row.extend(measures);
    row
}

#[cfg(test)]
mod tests {
    use super::*;

    fn knobs(pairs: &[(&str, &str)]) -> Result<Knobs, ExperimentError> {
        let owned: Vec<(String, String)> = pairs.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
        Knobs::parse(&owned)
    }

    #[test]
    fn the_default_grid_is_four_losses_by_four_delays() {
        let k = knobs(&[]).unwrap();
        let cells = k.cells();
        assert_eq!(cells.len(), 16);
        assert!(cells[0].is_ideal());
        assert_eq!((cells[1].loss, cells[1].delay), (0.1, 0));
        assert_eq!((cells[15].loss, cells[15].delay), (0.5, 5));
    }

    #[test]
    fn lists_read_as_commas_or_a_toml_array_and_bad_values_are_refused() {
        let k = knobs(&[("loss", "[0, 0.5]"), ("delay", "0,3"), ("range", "0.5,1")]).unwrap();
        assert_eq!((k.loss, k.delay, k.range), (vec![0.0, 0.5], vec![0, 3], vec![0.5, 1.0]));
        for (key, v) in [("loss", "1.5"), ("loss", ""), ("delay", "17"), ("delay", "-1"), ("range", "0"), ("x", "1")] {
            assert!(knobs(&[(key, v)]).is_err(), "{key}={v}");
        }
        assert!(knobs(&[("corridor", "false"), ("extractor", "false")]).is_err());
    }

    #[test]
    fn a_cell_sets_the_network_and_scales_the_range() {
        let base = Scenario::builtin("extractor").unwrap();
        let s = Cell { loss: 0.25, delay: 2, range: 0.5 }.apply(&base);
        assert_eq!((s.network.loss, s.network.delay), (0.25, 2));
        assert_eq!(s.robots.signal_range, base.robots.signal_range * 0.5);
        assert_eq!(Cell { loss: 0.0, delay: 0, range: 1.0 }.apply(&base), base);
    }
}
