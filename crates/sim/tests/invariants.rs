//! Invariants over many seeds and parameters: no overlaps, bounded energy, load, `P` and `I`,
//! material conserved.

use altruist_sim::{Extractor, Observer, Scenario, Simulation};
use proptest::prelude::*;

struct Check {
    energy_max: f32,
    load_max: f32,
    violations: Vec<String>,
}

impl Observer<Extractor> for Check {
    fn on_step(&mut self, sim: &Simulation) {
        let m = sim.metrics();
        let step = sim.step_count();
        let (raster, radius) = (&sim.world().raster, sim.scenario().robots.radius);
        let robots = sim.robots();
        for (i, p, s) in robots.iter() {
            let own = robots.own(i);
            // The step counts robot pairs closer than a diameter; a robot on an obstacle is
            // impossible by construction (every accepted target is free), checked here.
            if !raster.disc_is_free(p, radius) {
                self.violations.push(format!("step {step} robot {i} at {p} touches an obstacle"));
            }
            if !(0.0..=self.energy_max).contains(&own.energy) {
                self.violations.push(format!("step {step} robot {i}: E = {}", own.energy));
            }
            if !(0.0..=self.load_max).contains(&own.load) {
                self.violations.push(format!("step {step} robot {i}: V = {}", own.load));
            }
            if !(-1.0..=1.0).contains(&s.personal) || !(-1.0..=1.0).contains(&s.signal.intensity) {
                self.violations.push(format!("step {step} robot {i}: P = {}, I = {}", s.personal, s.signal.intensity));
            }
        }
        for mine in &sim.world().mines {
            if mine.volume < 0.0 {
                self.violations.push(format!("step {step}: a mine below 0: {}", mine.volume));
            }
        }
        let balance = m.extracted - (m.delivered + m.carried);
        if balance.abs() > 1e-4 * (1.0 + m.extracted) {
            self.violations.push(format!(
                "step {step}: extracted {} ≠ delivered {} + carried {}",
                m.extracted, m.delivered, m.carried
            ));
        }
        let initial: f64 = sim.world().mines.iter().map(|m| m.initial_volume as f64).sum();
        if (initial - m.mine_volume_left - m.extracted).abs() > 1e-3 * (1.0 + initial) {
            self.violations.push(format!(
                "step {step}: mines lost {} but {} was extracted",
                initial - m.mine_volume_left,
                m.extracted
            ));
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn invariants_hold(seed in 0u64..1_000_000, robots in 5u32..80, alpha in 0.0f32..=1.0, speed in 0.1f32..1.0,
                       scenario in prop::sample::select(vec!["extractor", "corridor"])) {
        let mut s = Scenario::builtin(scenario).unwrap();
        s.seed = seed;
        s.robots.count = if scenario == "corridor" { robots.min(30) } else { robots };
        s.model.alpha = alpha;
        s.robots.speed = speed;
        // Small mines and a cheap battery so that mines empty and robots recharge within the run.
        for m in &mut s.world.mines { m.volume = 3.0; }
        s.robots.energy_max = s.robots.energy_max.min(300.0);
        let mut sim = Simulation::new(&s).unwrap();
        let mut check = Check { energy_max: s.robots.energy_max, load_max: s.robots.load_max, violations: Vec::new() };
        sim.run(400, &mut check);
        prop_assert!(check.violations.is_empty(), "{:?}", &check.violations[..check.violations.len().min(5)]);
        prop_assert_eq!(sim.metrics().overlaps, 0);
        prop_assert_eq!(sim.overlaps_now(), 0);
    }
}

#[test]
fn the_default_scenario_delivers_within_2000_steps() {
    let s = Scenario::builtin("extractor").unwrap();
    assert_eq!((s.robots.count, s.model.alpha, s.steps, s.seed), (50, 0.7, 2000, 1));
    let mut sim = Simulation::new(&s).unwrap();
    sim.run(2000, &mut ());
    let m = sim.metrics();
    assert!(m.delivered > 0.0, "delivered {}", m.delivered);
    assert_eq!(m.overlaps, 0);
}
