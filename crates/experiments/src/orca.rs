//! ORCA side by side (not in the paper): the `orca` robot type ([`altruist_orca::Orca`]) in the
//! paper's worlds, with the same seeds and start placements as the paper's robots.
//!
//! - In `corridor` it is a fifth type beside the four of §4.2 ([`ORCA_TYPE`]: pure ORCA, the goal
//!   as preferred velocity, no signals).
//! - In `deadlock` it gives two more arms per situation ([`DEADLOCK_ARMS`]): pure ORCA, and the
//!   hybrid — ORCA with the paper's signals (altruism and repulsion) in its preferred velocity.
//! - `altruist experiment orca` (this module): the extractor scenario of §4.1 (Fig. 5),
//!   volume delivered at the horizon (2000 steps) by the paper's robots (`α = 0.7`), by pure ORCA,
//!   and by the hybrid for `α = 0, 0.1, …, 1` (α weighs the hybrid's altruism; pure ORCA has none).

use altruist_model::Features;
use altruist_orca::{Orca, OrcaRobots};
use altruist_sim::{Scenario, Simulation};
use serde::Serialize;

use crate::alpha::{REFERENCE_ALPHA, alphas};
use crate::corridor::{Arrival, first_arrival};
use crate::experiment::{Context, ExperimentError, ExperimentReport, Header, build, to_json, unknown_knob};
use crate::measures::{Stats, clean};
use crate::output::Table;
use crate::stats::{improvement, welch_t_test};

/// Pure ORCA: no mechanism of the paper; ORCA avoids the robots and the walls.
pub const PURE: Features = Features { sliding: false, signals: false, altruism_goal: false, repulsion: false };

/// The hybrid: the paper's signals (altruism as goal, repulsion) in ORCA's preferred velocity;
/// ORCA, not sliding, takes care of the walls.
pub const HYBRID: Features = Features { sliding: false, signals: true, altruism_goal: true, repulsion: true };

/// The corridor's fifth type.
pub const ORCA_TYPE: (&str, Features) = ("orca", PURE);

/// The deadlock experiment's ORCA arms, after its own two.
pub const DEADLOCK_ARMS: [(&str, Features); 2] = [("orca", PURE), ("orca-signals", HYBRID)];

/// Builds an ORCA simulation, attributing a failure to its arm and run.
pub fn build_orca(
    scenario: &Scenario,
    arm: &str,
    run: u64,
    seed: u64,
) -> Result<Simulation<OrcaRobots>, ExperimentError> {
    Orca::simulation(scenario).map_err(|source| ExperimentError::Sim { arm: arm.into(), run, seed, source })
}

/// The corridor runs of the `orca` type on `base`.
pub(crate) fn corridor_runs(ctx: &Context<'_>, base: &Scenario) -> Result<Vec<(u64, Arrival)>, ExperimentError> {
    let (name, features) = ORCA_TYPE;
    ctx.batch(&format!("corridor {name}"), |run, seed| {
        let mut s = base.clone();
        s.seed = seed;
        s.features = features;
        let mut sim = build_orca(&s, name, run, seed)?;
        Ok((seed, first_arrival(&mut sim)))
    })
}

/// One extractor run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Delivery {
    /// Delivered at the base by the horizon.
    pub delivered: f64,
    /// Taken out of the mines.
    pub extracted: f64,
    /// Overlaps seen (must be 0).
    pub overlaps: u64,
}

/// An arm of the extractor comparison.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arm {
    /// Name in tables.
    pub name: &'static str,
    /// ORCA robots (else the paper's).
    pub orca: bool,
    /// Features.
    pub features: Features,
    /// `α`.
    pub alpha: f32,
}

/// The arms: the paper's robots at `α = 0.7`, pure ORCA, the hybrid at every `α` of the sweep.
pub fn extractor_arms() -> Vec<Arm> {
    let mut arms = vec![
        Arm { name: "paper", orca: false, features: Features::default(), alpha: REFERENCE_ALPHA },
        Arm { name: "orca", orca: true, features: PURE, alpha: REFERENCE_ALPHA },
    ];
    arms.extend(alphas().into_iter().map(|alpha| Arm { name: "orca-signals", orca: true, features: HYBRID, alpha }));
    arms
}

/// Runs `s` with the arm's robots to the horizon.
pub fn deliver(s: &Scenario, arm: &Arm, run: u64) -> Result<Delivery, ExperimentError> {
    let (delivered, extracted, overlaps) = if arm.orca {
        let mut sim = build_orca(s, arm.name, run, s.seed)?;
        sim.run(s.steps, &mut ());
        let m = sim.metrics();
        (m.delivered, m.extracted, m.overlaps)
    } else {
        let mut sim = build(s, arm.name, run, s.seed)?;
        sim.run(s.steps, &mut ());
        let m = sim.metrics();
        (m.delivered, m.extracted, m.overlaps)
    };
    Ok(Delivery { delivered, extracted, overlaps })
}

#[derive(Debug, Serialize)]
struct ArmSummary {
    arm: &'static str,
    orca: bool,
    features: Features,
    alpha: f64,
    runs: usize,
    delivered: Stats,
    extracted: Stats,
    /// `100·(mean/mean_paper − 1)` with Fieller's 95 % interval.
    change_vs_paper_pct: Option<f64>,
    change_ci95_low: Option<f64>,
    change_ci95_high: Option<f64>,
    welch_p_vs_paper: Option<f64>,
    overlaps: u64,
}

#[derive(Debug, Serialize)]
struct OrcaSummary {
    #[serde(flatten)]
    header: Header,
    scenario: String,
    robots: u32,
    horizon: u64,
    initial_mine_volume: f64,
    orca: altruist_sim::OrcaParams,
    arms: Vec<ArmSummary>,
}

const PAPER: &str = "not in the paper: the extractor of §4.1 (Fig. 5) with ORCA robots (van den Berg et al. 2011, \
                     dodgy_2d) beside the paper's, delivered volume at the horizon";

pub(crate) fn run(ctx: &Context<'_>) -> Result<ExperimentReport, ExperimentError> {
    let base = Scenario::builtin("extractor").unwrap_or_else(altruist_sim::scenario::extractor);
    let prepared = ctx.prepare(
        "orca",
        base,
        &[("model.alpha", "the hybrid's arms sweep α"), ("features", "each arm sets its robots' features")],
    )?;
    if let Some((k, v)) = prepared.knobs.first() {
        return Err(unknown_knob("orca", k, v, "none"));
    }
    let base = prepared.scenario;
    let arms = extractor_arms();
    let label = |a: &Arm| format!("{} α={:.1}", a.name, a.alpha);
    let mut outcomes: Vec<Vec<(u64, Delivery)>> = Vec::new();
    for arm in &arms {
        outcomes.push(ctx.batch(&format!("orca {}", label(arm)), |run, seed| {
            let mut s = base.clone();
            s.seed = seed;
            s.features = arm.features;
            s.model.alpha = arm.alpha;
            Ok((seed, deliver(&s, arm, run)?))
        })?);
    }
    let delivered: Vec<Vec<f64>> = outcomes.iter().map(|o| o.iter().map(|(_, d)| d.delivered).collect()).collect();
    let mut rows = Vec::new();
    for (k, (arm, o)) in arms.iter().zip(&outcomes).enumerate() {
        let d = &delivered[k];
        let change = if k == 0 { None } else { improvement(&delivered[0], d).ok() };
        rows.push(ArmSummary {
            arm: arm.name,
            orca: arm.orca,
            features: arm.features,
            alpha: clean(arm.alpha),
            runs: o.len(),
            delivered: Stats::of(d),
            extracted: Stats::of(&o.iter().map(|(_, x)| x.extracted).collect::<Vec<_>>()),
            change_vs_paper_pct: change.map(|c| -c.percent),
            change_ci95_low: change.map(|c| -c.ci95.high),
            change_ci95_high: change.map(|c| -c.ci95.low),
            welch_p_vs_paper: if k == 0 { None } else { welch_t_test(&delivered[0], d).ok().map(|w| w.p_value) },
            overlaps: o.iter().map(|(_, x)| x.overlaps).sum(),
        });
    }
    let mut runs = Table::new(["arm", "alpha", "run", "seed", "delivered", "extracted", "overlaps"])?;
    for (arm, o) in arms.iter().zip(&outcomes) {
        for (i, (seed, x)) in o.iter().enumerate() {
            runs.push_row(vec![
                arm.name.into(),
                clean(arm.alpha).into(),
                i.into(),
                (*seed).into(),
                x.delivered.into(),
                x.extracted.into(),
                x.overlaps.into(),
            ])?;
        }
    }
    let mut t =
        Table::new(["arm", "alpha", "runs", "delivered [95% CI]", "change vs paper %", "change 95% CI", "p vs paper"])?;
    for r in &rows {
        t.push_row(vec![
            r.arm.into(),
            format!("{:.1}", r.alpha).into(),
            r.runs.into(),
            r.delivered.text(2).into(),
            r.change_vs_paper_pct.into(),
            match (r.change_ci95_low, r.change_ci95_high) {
                (Some(l), Some(h)) => format!("[{l:.1}, {h:.1}]"),
                _ => String::new(),
            }
            .into(),
            r.welch_p_vs_paper.map(|p| format!("{p:.3}")).into(),
        ])?;
    }
    let initial: f64 = base.world.mines.iter().map(|m| m.volume as f64).sum();
    let text_table = format!(
        "orca (not in the paper): {} robots, {}, delivered volume at step {} (of {initial} in the mines); paper's \
         robots at α = {REFERENCE_ALPHA}, pure ORCA, ORCA with the paper's signals (orca-signals) for α = 0…1\n{}",
        base.robots.count,
        base.name,
        base.steps,
        t.render_text(2),
    );
    let summary = OrcaSummary {
        header: ctx.header("orca", PAPER),
        scenario: base.name.clone(),
        robots: base.robots.count,
        horizon: base.steps,
        initial_mine_volume: initial,
        orca: base.orca,
        arms: rows,
    };
    Ok(ExperimentReport { name: "orca".into(), text_table, summary: to_json(&summary)?, runs, scenario: base })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::deadlock::{BAY_WIDTH, Goal, LANE, PER_SIDE, Passage, Release, Situation, run_release, set_tasks};
    use crate::run_seed;

    fn head_on(features: Features) -> Release {
        let passage = Passage::new(LANE, PER_SIDE, BAY_WIDTH);
        let goals: Vec<Goal> = passage.robots(Situation::HeadOn).iter().map(|(_, g)| *g).collect();
        let mut s = passage.scenario(Situation::HeadOn);
        // ORCA's own world: discs in continuous space.
        s.world.physics = altruist_sim::PhysicsKind::Continuous;
        s.seed = run_seed(1, 0);
        s.features = features;
        let mut sim = build_orca(&s, "head-on", 0, s.seed).unwrap();
        set_tasks(&mut sim, &goals);
        run_release(&mut sim, &goals, &passage)
    }

    #[test]
    fn in_the_one_lane_passage_head_on_is_measured_not_assumed() {
        // Today's outcome at the deadlock experiment's first seed, pinned.
        // Pure ORCA: the two chains meet nose to nose and stay so to the horizon, nobody crossing.
        let pure = head_on(PURE);
        assert_eq!((pure.released, pure.first_crossing, pure.crossed, pure.steps), (None, None, 0, 2000));
        assert!(pure.stalled());
        // ORCA with the paper's signals, under the literal readings (line 4 as printed, random
        // ties): one chain gets through (the paper's escape) but one robot of eight never crosses.
        let hybrid = head_on(HYBRID);
        assert_eq!(
            (hybrid.released, hybrid.first_crossing, hybrid.chain_through, hybrid.crossed),
            (None, Some(32), Some(46), 7)
        );
        assert_eq!(pure.overlaps + hybrid.overlaps, 0);
    }
}
