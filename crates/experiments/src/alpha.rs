//! `alpha` — §5: "these intensive simulations have also shown (not discussed here) that the group
//! performance is not very sensitive to variations of the altruistic factor".
//!
//! The built-in extractor scenario (§4.1, Fig. 5: 50 robots, three mines, the base), `α` from 0 to 1
//! in steps of 0.1, everything else fixed; the measure is the volume delivered at the base by the
//! horizon (the scenario's `steps`, 2000). Run `i` of every `α` has the same seed, so the sweep is
//! paired.
//!
//! The paper does not say what "not very sensitive" means. This experiment reads it as: the mean
//! delivered volume stays within ±[`TOLERANCE_PCT`] % of its value at the paper's `α = 0.7`; an `α`
//! breaks the claim when its mean lies outside that band *and* Welch's test tells it apart from
//! `α = 0.7` at the 5 % level.

use altruist_sim::Scenario;
use serde::Serialize;

use crate::experiment::{Context, ExperimentError, ExperimentReport, Header, build_on, to_json, unknown_knob};
use crate::measures::{Stats, clean};
use crate::output::Table;
use crate::stats::{improvement, welch_t_test};

/// The values of `α`: 0, 0.1, …, 1.
pub fn alphas() -> Vec<f32> {
    (0..=10).map(|k| k as f32 / 10.0).collect()
}

/// The reference `α` (Fig. 5).
pub const REFERENCE_ALPHA: f32 = 0.7;
/// The band of "not very sensitive", percent of the reference mean.
pub const TOLERANCE_PCT: f64 = 10.0;

/// One run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outcome {
    /// Delivered at the base.
    pub delivered: f64,
    /// Taken out of the mines.
    pub extracted: f64,
    /// Left in the mines.
    pub mine_volume_left: f64,
    /// Robots with no energy left at the horizon.
    pub exhausted: u32,
    /// Overlaps seen (must be 0).
    pub overlaps: u64,
}

#[derive(Debug, Serialize)]
struct AlphaSummary {
    alpha: f64,
    runs: usize,
    delivered: Stats,
    extracted: Stats,
    mine_volume_left: Stats,
    /// `100·(mean/mean_ref − 1)`, with Fieller's 95 % interval.
    change_vs_reference_pct: Option<f64>,
    change_ci95_low: Option<f64>,
    change_ci95_high: Option<f64>,
    welch_p_vs_reference: Option<f64>,
    within_band: Option<bool>,
    breaks_claim: bool,
    mean_exhausted: f64,
    overlaps: u64,
}

#[derive(Debug, Serialize)]
struct SweepSummary {
    #[serde(flatten)]
    header: Header,
    scenario: String,
    robots: u32,
    horizon: u64,
    initial_mine_volume: f64,
    reference_alpha: f64,
    tolerance_pct: f64,
    claim_reading: &'static str,
    alphas: Vec<AlphaSummary>,
    claim_holds_for: Vec<f64>,
    claim_broken_at: Vec<f64>,
}

const PAPER: &str = "§5: the group performance is not very sensitive to variations of the altruistic factor (no \
                     numbers given)";

pub(crate) fn run(ctx: &Context<'_>) -> Result<ExperimentReport, ExperimentError> {
    let base = match &ctx.opts.base {
        Some(b) => b.scenario.clone(),
        None => Scenario::builtin("extractor").unwrap_or_else(altruist_sim::scenario::extractor),
    };
    let raster = ctx.opts.base.as_ref().and_then(|b| b.raster.as_ref());
    let prepared = ctx.prepare("alpha", base, &[("model.alpha", "the sweep sets α")])?;
    if let Some((k, v)) = prepared.knobs.first() {
        return Err(unknown_knob("alpha", k, v, "none"));
    }
    let base = prepared.scenario;
    let mut outcomes: Vec<Vec<(u64, Outcome)>> = Vec::new();
    for alpha in alphas() {
        outcomes.push(ctx.batch(&format!("alpha {alpha:.1}"), |run, seed| {
            let mut s = base.clone();
            s.seed = seed;
            s.model.alpha = alpha;
            let label = format!("alpha {alpha:.1}");
            let mut sim = build_on(&s, raster, &label, run, seed)?;
            sim.run(s.steps, &mut ());
            let m = sim.metrics();
            Ok((
                seed,
                Outcome {
                    delivered: m.delivered,
                    extracted: m.extracted,
                    mine_volume_left: m.mine_volume_left,
                    exhausted: m.exhausted,
                    overlaps: m.overlaps,
                },
            ))
        })?);
    }
    let reference = alphas().iter().position(|a| (*a - REFERENCE_ALPHA).abs() < 1e-6).unwrap_or(7);
    let delivered: Vec<Vec<f64>> = outcomes.iter().map(|o| o.iter().map(|(_, x)| x.delivered).collect()).collect();
    let mut rows = Vec::new();
    for (k, (alpha, o)) in alphas().into_iter().zip(&outcomes).enumerate() {
        let d = &delivered[k];
        let change = if k == reference { None } else { improvement(&delivered[reference], d).ok() };
        let welch = welch_t_test(&delivered[reference], d).ok();
        let stats = Stats::of(d);
        let ref_mean = Stats::of(&delivered[reference]).mean;
        let within = match (stats.mean, ref_mean) {
            (Some(m), Some(r)) if r != 0.0 => Some((100.0 * (m / r - 1.0)).abs() <= TOLERANCE_PCT),
            _ => None,
        };
        let significant = welch.is_some_and(|w| w.significant_at(0.05));
        let n = o.len();
        rows.push(AlphaSummary {
            alpha: clean(alpha),
            runs: n,
            delivered: stats,
            extracted: Stats::of(&o.iter().map(|(_, x)| x.extracted).collect::<Vec<_>>()),
            mine_volume_left: Stats::of(&o.iter().map(|(_, x)| x.mine_volume_left).collect::<Vec<_>>()),
            change_vs_reference_pct: change.map(|c| -c.percent),
            change_ci95_low: change.map(|c| -c.ci95.high),
            change_ci95_high: change.map(|c| -c.ci95.low),
            welch_p_vs_reference: if k == reference { None } else { welch.map(|w| w.p_value) },
            within_band: within,
            breaks_claim: within == Some(false) && significant && k != reference,
            mean_exhausted: o.iter().map(|(_, x)| x.exhausted as f64).sum::<f64>() / n.max(1) as f64,
            overlaps: o.iter().map(|(_, x)| x.overlaps).sum(),
        });
    }

    let mut runs =
        Table::new(["alpha", "run", "seed", "delivered", "extracted", "mine_volume_left", "exhausted", "overlaps"])?;
    for (alpha, o) in alphas().into_iter().zip(&outcomes) {
        for (i, (seed, x)) in o.iter().enumerate() {
            runs.push_row(vec![
                clean(alpha).into(),
                i.into(),
                (*seed).into(),
                x.delivered.into(),
                x.extracted.into(),
                x.mine_volume_left.into(),
                x.exhausted.into(),
                x.overlaps.into(),
            ])?;
        }
    }
    let mut t = Table::new([
        "alpha",
        "runs",
        "delivered",
        "delivered 95% CI",
        "change vs α=0.7 %",
        "change 95% CI",
        "p vs α=0.7",
        "breaks claim",
    ])?;
    for r in &rows {
        t.push_row(vec![
            format!("{:.1}", r.alpha).into(),
            r.runs.into(),
            r.delivered.mean.into(),
            ci(r.delivered.ci95_low, r.delivered.ci95_high, 2).into(),
            r.change_vs_reference_pct.into(),
            ci(r.change_ci95_low, r.change_ci95_high, 1).into(),
            r.welch_p_vs_reference.map(|p| format!("{p:.3}")).into(),
            if r.breaks_claim { "yes" } else { "" }.into(),
        ])?;
    }
    let initial: f64 = base.world.mines.iter().map(|m| m.volume as f64).sum();
    let claim_holds_for: Vec<f64> = rows.iter().filter(|r| !r.breaks_claim).map(|r| r.alpha).collect();
    let claim_broken_at: Vec<f64> = rows.iter().filter(|r| r.breaks_claim).map(|r| r.alpha).collect();
    let text_table = format!(
        "alpha (§5): {} robots, {}, delivered volume at step {} (of {initial} in the mines)\n{}\
         claim read as: within ±{TOLERANCE_PCT} % of α = 0.7, or not distinguishable from it (Welch, 5 %); \
         broken at α = {:?}\n",
        base.robots.count,
        base.name,
        base.steps,
        t.render_text(2),
        claim_broken_at
    );
    let summary = SweepSummary {
        header: ctx.header("alpha", PAPER),
        scenario: base.name.clone(),
        robots: base.robots.count,
        horizon: base.steps,
        initial_mine_volume: initial,
        reference_alpha: clean(REFERENCE_ALPHA),
        tolerance_pct: TOLERANCE_PCT,
        claim_reading: "an α breaks 'not very sensitive' when its mean delivered volume lies more than 10 % from \
                        that of α = 0.7 and Welch's test separates the two at the 5 % level",
        alphas: rows,
        claim_holds_for,
        claim_broken_at,
    };
    Ok(ExperimentReport { name: "alpha".into(), text_table, summary: to_json(&summary)?, runs, scenario: base })
}

fn ci(low: Option<f64>, high: Option<f64>, digits: usize) -> String {
    match (low, high) {
        (Some(l), Some(h)) => format!("[{l:.digits$}, {h:.digits$}]"),
        _ => String::new(),
    }
}
