//! What a sweep is: a base scenario, the keys it varies and their values, the runs per point, the
//! measures and when a run stops. [`SweepSpec`] is the plain data (what a shard records and a
//! merge reads back); [`SweepPlan`] is a spec checked once, with every point's scenario built.

use altruist_sim::{Raster, Scenario, scenario::overrides};
use serde::{Deserialize, Serialize};

use super::SweepError;

/// Largest number of points a grid may have.
pub const MAX_POINTS: usize = 100_000;
/// Largest number of runs a sweep may have (points × runs).
pub const MAX_RUNS: u64 = 100_000_000;

/// One varied key and its values, as text the `--set` applier accepts.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Axis {
    /// The dotted scenario key, e.g. `model.alpha`.
    pub key: String,
    /// Its values in sweep order.
    pub values: Vec<String>,
}

impl Axis {
    /// Parses `KEY=LIST|RANGE`: a list `50,100,200` (any values `--set` accepts), or an inclusive
    /// range `START:STOP:STEP` (`0:1:0.25` is 0, 0.25, 0.5, 0.75, 1).
    pub fn parse(text: &str) -> Result<Axis, SweepError> {
        let bad = |why: String| SweepError::Vary { text: text.to_owned(), why };
        let (key, values) = match text.split_once('=') {
            Some((k, v)) if !k.trim().is_empty() => (k.trim(), v.trim()),
            _ => return Err(bad("expected KEY=LIST or KEY=START:STOP:STEP, e.g. model.alpha=0:1:0.1".into())),
        };
        if key == "seed" || key.starts_with("seed.") {
            return Err(bad("the seed is not varied: run i of every point is seeded from --seed and i".into()));
        }
        let values = if values.contains(':') { range(values).map_err(bad)? } else { list(values).map_err(bad)? };
        Ok(Axis { key: key.to_owned(), values })
    }
}

fn list(text: &str) -> Result<Vec<String>, String> {
    let values: Vec<String> = text.split(',').map(|v| v.trim().to_owned()).collect();
    if values.iter().any(String::is_empty) {
        return Err("empty value in the list".into());
    }
    for (i, v) in values.iter().enumerate() {
        if values[..i].contains(v) {
            return Err(format!("`{v}` is listed twice"));
        }
    }
    Ok(values)
}

/// Decimals written in a number's text (`0.25` → 2, `1e-3` is refused by the caller's parse).
fn decimals(text: &str) -> usize {
    text.split_once('.').map_or(0, |(_, f)| f.len())
}

fn range(text: &str) -> Result<Vec<String>, String> {
    let parts: Vec<&str> = text.split(':').map(str::trim).collect();
    let [start, stop, step] = parts.as_slice() else {
        return Err(format!("range `{text}`: expected START:STOP:STEP"));
    };
    let number = |s: &str| -> Result<f64, String> {
        let plain = !s.is_empty() && s.chars().all(|c| c.is_ascii_digit() || c == '.' || c == '-');
        match s.parse::<f64>() {
            Ok(v) if plain && v.is_finite() => Ok(v),
            _ => Err(format!("range `{text}`: `{s}` is not a plain decimal number")),
        }
    };
    let (a, b, d) = (number(start)?, number(stop)?, number(step)?);
    if d <= 0.0 {
        return Err(format!("range `{text}`: the step must be > 0"));
    }
    if b < a {
        return Err(format!("range `{text}` is empty: STOP is below START"));
    }
    let digits = decimals(start).max(decimals(stop)).max(decimals(step));
    let count = ((b - a) / d + 1e-9).floor() + 1.0;
    if count > MAX_POINTS as f64 {
        return Err(format!("range `{text}` has more than {MAX_POINTS} values"));
    }
    // `count` is a positive integer below MAX_POINTS here.
    Ok((0..count as usize).map(|k| format!("{:.digits$}", a + k as f64 * d)).collect())
}

/// What a run reports.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Measure {
    /// Material unloaded at the base by the end (volume).
    Delivered,
    /// Material taken from the mines by the end (volume).
    Extracted,
    /// Material in the containers at the end (volume).
    Carried,
    /// Material left in the mines at the end (volume).
    MineVolumeLeft,
    /// First step at whose end a robot was at a mine (steps; empty when none did).
    FirstArrival,
    /// Mean `P` at the end.
    MeanPersonal,
    /// Mean `I` at the end.
    MeanInteractive,
    /// Robots with no energy left at the end.
    Exhausted,
    /// Robot overlaps seen (must be 0).
    Overlaps,
    /// Robots at a mine at the end.
    AtMines,
    /// Robots emitting their signal at the end.
    Emitting,
    /// Steps run (the horizon, or fewer when the stop condition was met).
    StepsRun,
    /// First step at whose end the delivered volume reached this (steps; empty when never).
    TimeToDeliver(f64),
}

/// The measures' plain names, as `--measure` takes them (and `time_to_deliver:X`).
pub const MEASURE_NAMES: [&str; 12] = [
    "delivered",
    "extracted",
    "carried",
    "mine_volume_left",
    "first_arrival",
    "mean_personal",
    "mean_interactive",
    "exhausted",
    "overlaps",
    "at_mines",
    "emitting",
    "steps_run",
];

/// The default measures.
pub const DEFAULT_MEASURES: [&str; 4] = ["delivered", "first_arrival", "mean_personal", "mean_interactive"];

impl Measure {
    /// Parses a measure name.
    pub fn parse(name: &str) -> Result<Measure, SweepError> {
        let name = name.trim();
        let unknown = || SweepError::Measure {
            name: name.to_owned(),
            why: format!("expected one of {} or time_to_deliver:VOLUME", MEASURE_NAMES.join(", ")),
        };
        if let Some(x) = name.strip_prefix("time_to_deliver:") {
            return match x.parse::<f64>() {
                Ok(v) if v.is_finite() && v >= 0.0 => Ok(Measure::TimeToDeliver(v)),
                _ => Err(SweepError::Measure { name: name.to_owned(), why: "expected a volume ≥ 0".into() }),
            };
        }
        let k = MEASURE_NAMES.iter().position(|n| *n == name).ok_or_else(unknown)?;
        Ok([
            Measure::Delivered,
            Measure::Extracted,
            Measure::Carried,
            Measure::MineVolumeLeft,
            Measure::FirstArrival,
            Measure::MeanPersonal,
            Measure::MeanInteractive,
            Measure::Exhausted,
            Measure::Overlaps,
            Measure::AtMines,
            Measure::Emitting,
            Measure::StepsRun,
        ][k])
    }

    /// Whether its values are whole numbers (steps, robot counts).
    pub fn is_integer(self) -> bool {
        !matches!(
            self,
            Measure::Delivered
                | Measure::Extracted
                | Measure::Carried
                | Measure::MineVolumeLeft
                | Measure::MeanPersonal
                | Measure::MeanInteractive
        )
    }
}

/// When a run stops before its horizon (`--until`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StopCondition {
    /// At the end of the first step a robot is at a mine.
    FirstArrival,
    /// Once the delivered volume reaches this.
    Delivered(f64),
    /// Once the mines are empty.
    MinesEmpty,
}

impl StopCondition {
    /// Parses `first_arrival`, `delivered:VOLUME` or `mines_empty`.
    pub fn parse(text: &str) -> Result<StopCondition, SweepError> {
        let text = text.trim();
        let bad = |why: &str| SweepError::Until { text: text.to_owned(), why: why.to_owned() };
        match text {
            "first_arrival" => Ok(StopCondition::FirstArrival),
            "mines_empty" => Ok(StopCondition::MinesEmpty),
            _ => match text.strip_prefix("delivered:").map(str::parse::<f64>) {
                Some(Ok(v)) if v.is_finite() && v >= 0.0 => Ok(StopCondition::Delivered(v)),
                Some(_) => Err(bad("expected delivered:VOLUME with a volume ≥ 0")),
                None => Err(bad("expected first_arrival, delivered:VOLUME or mines_empty")),
            },
        }
    }
}

/// A sweep as plain data: everything that decides its results, and nothing else (no thread count,
/// no shard). Two sweeps with equal specs give equal files; [`SweepSpec::hash`] ties shards to one.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// What the base scenario was given as: a built-in name, a TOML file, with `--map FILE`.
    pub scenario_source: String,
    /// The base scenario, every override and the map placement applied (every parameter).
    pub scenario: Scenario,
    /// The `--set KEY=VALUE` overrides applied to it, in order.
    pub overrides: Vec<String>,
    /// The varied keys; the grid is their product, the first key varying slowest.
    pub vary: Vec<Axis>,
    /// Runs per point.
    pub runs: u64,
    /// Base seed `S`: run `i` of every point is seeded `run_seed(S, i)`.
    pub seed: u64,
    /// Measure names, in column order.
    pub measures: Vec<String>,
    /// Stop condition (`--until`), besides the horizon `scenario.steps`.
    pub until: Option<String>,
}

impl SweepSpec {
    /// A 16-hex-digit FNV-1a hash of the spec's JSON: equal for equal specs on any machine.
    pub fn hash(&self) -> String {
        let text = serde_json::to_string(self).unwrap_or_default();
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in text.as_bytes() {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
        format!("{h:016x}")
    }
}

/// A checked sweep, ready to run: the spec, its points' scenarios, parsed measures.
#[derive(Clone, Debug)]
pub struct SweepPlan {
    spec: SweepSpec,
    raster: Option<Raster>,
    points: Vec<Scenario>,
    measures: Vec<Measure>,
    until: Option<StopCondition>,
    hash: String,
}

impl SweepPlan {
    /// Checks `spec` (every point's scenario is built and validated) and keeps the raster of a
    /// map file, when the scenario runs on one.
    pub fn new(spec: SweepSpec, raster: Option<Raster>) -> Result<SweepPlan, SweepError> {
        if spec.runs == 0 {
            return Err(SweepError::Runs);
        }
        if spec.measures.is_empty() {
            return Err(SweepError::Measure { name: String::new(), why: "no measure given".into() });
        }
        let measures = spec.measures.iter().map(|m| Measure::parse(m)).collect::<Result<Vec<_>, _>>()?;
        for (i, m) in spec.measures.iter().enumerate() {
            if spec.measures[..i].contains(m) {
                return Err(SweepError::Measure { name: m.clone(), why: "given twice".into() });
            }
        }
        let until = spec.until.as_deref().map(StopCondition::parse).transpose()?;
        for (i, a) in spec.vary.iter().enumerate() {
            if spec.vary[..i].iter().any(|b| b.key == a.key) {
                return Err(SweepError::Vary { text: a.key.clone(), why: "this key is varied twice".into() });
            }
            if a.values.is_empty() {
                return Err(SweepError::Vary { text: a.key.clone(), why: "no values".into() });
            }
        }
        let count =
            spec.vary.iter().try_fold(1usize, |n, a| n.checked_mul(a.values.len()).filter(|n| *n <= MAX_POINTS));
        let count = count.ok_or(SweepError::TooBig(format!("more than {MAX_POINTS} points")))?;
        if (count as u64).checked_mul(spec.runs).is_none_or(|t| t > MAX_RUNS) {
            return Err(SweepError::TooBig(format!("more than {MAX_RUNS} runs")));
        }
        spec.scenario.validate().map_err(|e| SweepError::Scenario(e.to_string()))?;
        let mut points = Vec::with_capacity(count);
        for p in 0..count {
            let mut s = spec.scenario.clone();
            for (a, v) in spec.vary.iter().zip(point_values(&spec.vary, p)) {
                s = overrides::apply_set(&s, &format!("{}={v}", a.key))
                    .map_err(|e| SweepError::Vary { text: format!("{}={v}", a.key), why: e.message })?;
            }
            points.push(s);
        }
        let hash = spec.hash();
        Ok(SweepPlan { spec, raster, points, measures, until, hash })
    }

    /// The spec.
    pub fn spec(&self) -> &SweepSpec {
        &self.spec
    }

    /// The raster of the map file, if any.
    pub fn raster(&self) -> Option<&Raster> {
        self.raster.as_ref()
    }

    /// Every point's scenario, in grid order.
    pub fn points(&self) -> &[Scenario] {
        &self.points
    }

    /// The measures, in column order.
    pub fn measures(&self) -> &[Measure] {
        &self.measures
    }

    /// The stop condition.
    pub fn until(&self) -> Option<StopCondition> {
        self.until
    }

    /// The spec's hash.
    pub fn hash(&self) -> &str {
        &self.hash
    }

    /// Points × runs.
    pub fn total_runs(&self) -> u64 {
        self.points.len() as u64 * self.spec.runs
    }

    /// The varied values of point `p`, one per axis.
    pub fn values_of(&self, p: usize) -> Vec<&str> {
        point_values(&self.spec.vary, p)
    }
}

/// The values of point `p` of the grid of `axes` (the first axis varies slowest).
fn point_values(axes: &[Axis], mut p: usize) -> Vec<&str> {
    let mut out = vec![""; axes.len()];
    for (k, a) in axes.iter().enumerate().rev() {
        out[k] = &a.values[p % a.values.len()];
        p /= a.values.len();
    }
    out
}

/// Shard `index` of `count`: a contiguous slice of the global run indices.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// From 0.
    pub index: u64,
    /// Number of shards.
    pub count: u64,
}

impl Shard {
    /// Parses `I/N` with `0 ≤ I < N`.
    pub fn parse(text: &str) -> Result<Shard, SweepError> {
        let bad = |why: &str| SweepError::Shard(format!("--shard {text}: {why}"));
        let (i, n) = text.split_once('/').ok_or_else(|| bad("expected I/N, e.g. 0/3"))?;
        let (Ok(index), Ok(count)) = (i.trim().parse::<u64>(), n.trim().parse::<u64>()) else {
            return Err(bad("expected I/N with whole numbers, e.g. 0/3"));
        };
        if count == 0 {
            return Err(bad("N must be at least 1"));
        }
        if index >= count {
            return Err(bad(&format!("the index must be below {count} (shards count from 0)")));
        }
        Ok(Shard { index, count })
    }

    /// The global run indices `[start, end)` of this shard among `total`.
    pub fn range(self, total: u64) -> (u64, u64) {
        let at = |i: u64| (u128::from(total) * u128::from(i) / u128::from(self.count)) as u64;
        (at(self.index), at(self.index + 1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_are_inclusive_and_keep_their_decimals() {
        assert_eq!(Axis::parse("model.alpha=0:1:0.25").unwrap().values, ["0.00", "0.25", "0.50", "0.75", "1.00"]);
        // 0.1 is not exact in binary: eleven values, the last one 1.0, none like 0.30000000000000004.
        let a = Axis::parse("model.alpha=0:1:0.1").unwrap();
        assert_eq!(a.values.len(), 11);
        assert_eq!((a.values[3].as_str(), a.values[10].as_str()), ("0.3", "1.0"));
        assert_eq!(Axis::parse("robots.count=50:200:50").unwrap().values, ["50", "100", "150", "200"]);
        assert_eq!(Axis::parse("robots.count = 50, 100,200").unwrap().values, ["50", "100", "200"]);
    }

    #[test]
    fn bad_ranges_say_why() {
        let why = |t: &str| Axis::parse(t).unwrap_err().to_string();
        assert!(why("model.alpha=1:0:0.1").contains("is empty"), "{}", why("model.alpha=1:0:0.1"));
        assert!(why("model.alpha=0:1").contains("expected START:STOP:STEP"));
        assert!(why("model.alpha=0:1:0").contains("step must be > 0"));
        assert!(why("model.alpha=0:x:0.1").contains("not a plain decimal"));
        assert!(why("model.alpha=").contains("empty value"));
        assert!(why("model.alpha").contains("expected KEY=LIST"));
        assert!(why("seed=1,2").contains("not varied"));
        assert!(why("robots.count=5,5").contains("listed twice"));
    }

    #[test]
    fn grid_order_puts_the_first_key_outermost() {
        let axes = vec![
            Axis { key: "a".into(), values: vec!["1".into(), "2".into()] },
            Axis { key: "b".into(), values: vec!["x".into(), "y".into(), "z".into()] },
        ];
        let all: Vec<Vec<&str>> = (0..6).map(|p| point_values(&axes, p)).collect();
        assert_eq!(all[0], ["1", "x"]);
        assert_eq!(all[2], ["1", "z"]);
        assert_eq!(all[3], ["2", "x"]);
        assert_eq!(all[5], ["2", "z"]);
    }

    #[test]
    fn shards_cover_every_run_once() {
        for total in [0u64, 1, 7, 40, 1000] {
            for count in 1..9u64 {
                let mut next = 0;
                for index in 0..count {
                    let (a, b) = Shard { index, count }.range(total);
                    assert_eq!(a, next);
                    next = b;
                }
                assert_eq!(next, total);
            }
        }
        assert!(Shard::parse("3/3").unwrap_err().to_string().contains("below 3"));
        assert!(Shard::parse("0/0").is_err());
        assert!(Shard::parse("a/3").is_err());
        assert_eq!(Shard::parse("2/3").unwrap(), Shard { index: 2, count: 3 });
    }

    #[test]
    fn measures_and_stop_conditions_parse() {
        assert_eq!(Measure::parse("delivered").unwrap(), Measure::Delivered);
        assert_eq!(Measure::parse("time_to_deliver:12.5").unwrap(), Measure::TimeToDeliver(12.5));
        assert!(Measure::parse("deliverd").unwrap_err().to_string().contains("expected one of"));
        assert_eq!(StopCondition::parse("delivered:30").unwrap(), StopCondition::Delivered(30.0));
        assert!(StopCondition::parse("forever").is_err());
    }

    #[test]
    fn plan_refuses_unknown_keys_and_bad_values_before_running() {
        let spec = |vary: &str| SweepSpec {
            scenario_source: "extractor".into(),
            scenario: Scenario::builtin("extractor").unwrap(),
            overrides: vec![],
            vary: vec![Axis::parse(vary).unwrap()],
            runs: 2,
            seed: 1,
            measures: vec!["delivered".into()],
            until: None,
        };
        let e = SweepPlan::new(spec("model.alhpa=0,1"), None).unwrap_err().to_string();
        assert!(e.contains("unknown parameter `model.alhpa`"), "{e}");
        let e = SweepPlan::new(spec("model.alpha=0:2:1"), None).unwrap_err().to_string();
        assert!(e.contains("model.alpha=2"), "{e}");
        let plan = SweepPlan::new(spec("model.alpha=0:1:0.5"), None).unwrap();
        assert_eq!(plan.points().len(), 3);
        assert_eq!(plan.points()[1].model.alpha, 0.5);
        assert_eq!(plan.total_runs(), 6);
        assert_eq!(plan.hash().len(), 16);
        assert_ne!(plan.hash(), SweepPlan::new(spec("model.alpha=0:1:0.25"), None).unwrap().hash());
    }
}
