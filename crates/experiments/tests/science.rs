//! Tests that pin the science (issue #12): at a fixed seed and a modest number of runs, fast in
//! debug. "Two altruists holding each other": both in the altruistic task, each following the
//! other, both blocked, without a break for at least `HOLD_STEPS` (100) steps at the end of a run.
//! Under the default readings (line 4 as printed, no trap rule) no corridor run and no head-on
//! deadlock run ends so; under the continuity reading of line 4 head-on runs do (see
//! `head_on_holds_at_default_alpha_by_reading_of_line_4`).

use altruist_experiments::corridor::{ROBOT_TYPES, calibrated_scenario};
use altruist_experiments::deadlock::{
    BAY_WIDTH, Goal, HOLD_STEPS, Holds, LANE, PER_SIDE, Passage, Situation, run_release, set_tasks,
};
use altruist_experiments::run_seed;
use altruist_model::Line4;
use altruist_sim::{Scenario, Simulation};

const SEED: u64 = 11;

/// Mutual holds at the end of `runs` corridor runs of the two signal types, with `edit` applied.
fn corridor_holds(runs: u64, edit: impl Fn(&mut Scenario)) -> Vec<u32> {
    let mut out = Vec::new();
    for (_, features) in &ROBOT_TYPES[2..] {
        for i in 0..runs {
            let mut s = calibrated_scenario();
            s.seed = run_seed(SEED, i);
            s.features = *features;
            edit(&mut s);
            let mut sim = Simulation::new(&s).unwrap();
            let mut holds = Holds::default();
            while sim.step_count() < s.steps && sim.metrics().first_arrival.is_none() {
                sim.step(&mut ());
                holds.observe(&sim);
            }
            assert_eq!(sim.metrics().overlaps, 0);
            out.push(holds.held_for(&sim, HOLD_STEPS));
        }
    }
    out
}

/// Mutual holds at the end of `runs` head-on deadlock runs with signals, with `edit` applied.
fn head_on_holds(runs: u64, edit: impl Fn(&mut Scenario)) -> Vec<u32> {
    let passage = Passage::new(LANE, PER_SIDE, BAY_WIDTH);
    let goals: Vec<Goal> = passage.robots(Situation::HeadOn).iter().map(|(_, g)| *g).collect();
    (0..runs)
        .map(|i| {
            let mut s = passage.scenario(Situation::HeadOn);
            // The holds of issue #12 were found on discs; on the pixel world the chains rarely
            // get as far as holding each other (docs/REPRODUCTION.md, §2).
            s.world.physics = altruist_sim::PhysicsKind::Continuous;
            s.seed = run_seed(SEED, i);
            s.steps = 800;
            edit(&mut s);
            let mut sim = Simulation::new(&s).unwrap();
            set_tasks(&mut sim, &goals);
            let r = run_release(&mut sim, &goals, &passage);
            assert_eq!(r.overlaps, 0);
            r.mutual_holds
        })
        .collect()
}

#[test]
fn no_corridor_run_at_default_alpha_ends_with_two_altruists_holding_each_other() {
    let holds =
        corridor_holds(6, |s| assert_eq!((s.model.alpha, s.model.line4, s.model.trap_rule), (0.7, Line4::Sign, false)));
    assert!(holds.iter().all(|&h| h == 0), "{holds:?}");
}

#[test]
fn head_on_holds_at_default_alpha_by_reading_of_line_4() {
    // 12 head-on runs of 800 steps with signals, α = 0.7, on discs. Under the default readings
    // (line 4 as printed) no run ends with two altruists holding each other (READING.md: "test that
    // no such trap survives at the default α"); with line 4 comparing `S` (the continuity
    // reading) a saturated signal keeps its sign for ever and 8 of the 12 runs end so. The trap
    // rule frees them under either reading.
    let held = |line4: Line4, trap: bool| {
        let holds = head_on_holds(12, |s| {
            assert_eq!(s.model.alpha, 0.7);
            s.model.line4 = line4;
            s.model.trap_rule = trap;
        });
        holds.iter().filter(|&&h| h > 0).count()
    };
    let (sign, continuity) = (held(Line4::Sign, false), held(Line4::Continuity, false));
    assert_eq!(sign, 0, "line 4 as printed leaves holds");
    assert!(continuity >= 4, "the continuity reading holds in {continuity} of 12");
    assert_eq!(held(Line4::Sign, true), 0);
    assert_eq!(held(Line4::Continuity, true), 0);
}

#[test]
fn on_the_pixel_corridor_random_is_calibrated_and_every_paper_type_beats_it() {
    // The paper's world by default: the pixel corridor (92 cells), 40 runs a type at seed 11,
    // ORCA left out. Random's mean lies within 10 % of the paper's 226 iterations; the mean of
    // each of the other three types lies below the lower end of random's 95 % interval, and
    // each one's improvement interval over random excludes 0. (The paper's order among the three
    // does not hold under the default readings: docs/REPRODUCTION.md.)
    use altruist_experiments::experiment::{self, ExperimentOptions};
    let opts = ExperimentOptions {
        runs: Some(40),
        seed: SEED,
        overrides: vec!["experiment.orca=false".into()],
        ..ExperimentOptions::default()
    };
    let report = experiment::run("corridor", &opts).unwrap();
    assert_eq!(report.summary["geometry"]["map"]["length"], 92);
    let types = report.summary["types"].as_array().unwrap();
    assert_eq!(types.len(), 4, "ORCA left out");
    let random = types[0]["mean"].as_f64().unwrap();
    assert!((random - 226.0).abs() <= 22.6, "random {random}");
    let random_low = types[0]["ci95_low"].as_f64().unwrap();
    for t in &types[1..4] {
        let (name, mean) = (t["name"].as_str().unwrap(), t["mean"].as_f64().unwrap());
        assert!(mean < random_low, "{name}: mean {mean} not below random's interval from {random_low}");
        assert!(t["improvement_ci95_low"].as_f64().unwrap() > 0.0, "{name}: {t}");
        assert_eq!(t["timeouts"], 0, "{name}");
    }
}

#[test]
fn the_paper_table_holds_under_a_packed_start_and_a_kept_heading() {
    // docs/REPRODUCTION.md §1.5: the 30 robots packed on the dead end's first 10 cells, the slider
    // keeping its heading, on the corridor calibrated for that start on `random` alone (78 cells).
    // 500 runs a type at seed 11: random within 10 % of 226, each improvement within ±5 points of
    // the paper's, and the paper's order. Not the defaults: this pins the finding, not a claim.
    use altruist_experiments::experiment::{self, ExperimentOptions};
    let opts = ExperimentOptions {
        runs: Some(500),
        seed: SEED,
        overrides: [
            "experiment.types=random,sliding,altruism-goal,repulsion",
            "experiment.start_length=10",
            "extractor.slide_heading=keep",
            "world.map.length=78",
        ]
        .map(String::from)
        .to_vec(),
        ..ExperimentOptions::default()
    };
    let report = experiment::run("corridor", &opts).unwrap();
    assert_eq!(report.summary["random_within_10pct_of_226"], true, "{}", report.text_table);
    assert_eq!(report.summary["order_as_paper"], true, "{}", report.text_table);
    let types = report.summary["types"].as_array().unwrap();
    for (t, paper) in types[1..].iter().zip(altruist_experiments::corridor::PAPER_IMPROVEMENT) {
        let got = t["improvement_pct"].as_f64().unwrap();
        assert!((got - paper).abs() <= 5.0, "{}: {got:.1} % against the paper's {paper} %", t["name"]);
    }
}

#[test]
fn a_line_that_waits_for_the_cell_ahead_is_hindered_and_emits() {
    // The synchronous pixel step: in the corridor, robots behind robots that move on wait, are
    // hindered, and emit a falling signal, so repulsion is heard (Fig. 2b). Under the chain rule a
    // line advances as one and fewer robots are hindered.
    let hindered_steps = |moves: altruist_sim::PixelMoves| {
        let mut s = calibrated_scenario();
        s.world.pixel_moves = moves;
        s.seed = run_seed(SEED, 0);
        let mut sim = Simulation::new(&s).unwrap();
        let mut emitting = 0u64;
        for _ in 0..100 {
            sim.step(&mut ());
            emitting += sim.frame().robots.iter().filter(|r| r.emitting && r.signal.intensity < 0.0).count() as u64;
        }
        emitting
    };
    let (synchronous, chain) =
        (hindered_steps(altruist_sim::PixelMoves::Synchronous), hindered_steps(altruist_sim::PixelMoves::Chain));
    assert!(synchronous > 0, "repulsive signals emitted");
    assert!(synchronous > chain, "synchronous {synchronous} against chain {chain}");
}

/// Entries of robots into the disc of an empty mine while another robot stood in it at the step
/// before (so that one could emit), and the steps at which some robot stood in it, over `steps`
/// steps of `runs` runs of the recruitment field whose mine holds nothing, robot 0 placed in it.
fn entries_into_an_occupied_empty_mine(runs: u64, steps: u64, features: altruist_model::Features) -> (u64, u64) {
    use altruist_experiments::recruitment::{base_scenario, scenario};
    let mut base = base_scenario();
    base.world.mines[0].volume = 0.0;
    base.robots.count = 60;
    base.features = features;
    let mine = base.world.mines[0];
    let centre = altruist_model::Vec2::from(mine.position);
    let (mut entries, mut occupied) = (0, 0);
    for i in 0..runs {
        let s = scenario(&base, run_seed(SEED, i));
        let mut sim = Simulation::new(&s).unwrap();
        let inside = |sim: &Simulation| -> Vec<bool> {
            sim.robots().by_id().map(|(p, _, _)| p.distance(centre) <= mine.radius).collect()
        };
        let mut was = inside(&sim);
        for _ in 0..steps {
            sim.step(&mut ());
            let now = inside(&sim);
            let before = was.iter().filter(|&&w| w).count();
            if before > 0 {
                occupied += 1;
                entries += now.iter().zip(&was).filter(|&(n, w)| *n && !*w).count() as u64;
            }
            was = now;
        }
        assert_eq!(sim.metrics().overlaps, 0);
    }
    (entries, occupied)
}

#[test]
fn an_empty_mine_repels_arriving_robots_through_the_signals() {
    // §4.2: "If a mine is empty or saturated, the robots close to it emit a decreasing
    // interactive satisfaction which repel new arriving robots." On the pixel field of the
    // recruitment study with its mine emptied (robot 0 placed in it): while a robot stands in the
    // empty mine, and so emits a falling `I`, fewer robots enter it per such step with signals
    // than without (64 runs of 600 steps, 60 robots on the field).
    let (with, with_steps) = entries_into_an_occupied_empty_mine(64, 600, altruist_model::Features::default());
    let (without, without_steps) = entries_into_an_occupied_empty_mine(
        64,
        600,
        altruist_model::Features { signals: false, ..altruist_model::Features::default() },
    );
    assert!(without > 0 && with_steps > 0 && without_steps > 0, "{without} {with_steps} {without_steps}");
    let (rate_with, rate_without) = (with as f64 / with_steps as f64, without as f64 / without_steps as f64);
    eprintln!("entries while occupied: with signals {with}/{with_steps}, without {without}/{without_steps}");
    assert!(
        rate_with < 0.7 * rate_without,
        "entries a step while occupied: with signals {with}/{with_steps}, without {without}/{without_steps}"
    );
}

#[test]
fn signals_recruit_robots_to_a_loading_robot_beyond_exploring_alone() {
    // §2.3, Fig. 2a, on the pixel world (the default) and on discs: the 5th robot reaches the
    // loading robot's mine sooner with signals than without, beyond both intervals (40 runs).
    use altruist_experiments::experiment::{self, ExperimentOptions};
    for physics in ["pixel", "continuous"] {
        let opts = ExperimentOptions {
            runs: Some(40),
            seed: SEED,
            overrides: vec![format!("world.physics={physics}")],
            ..ExperimentOptions::default()
        };
        let report = experiment::run("recruitment", &opts).unwrap();
        let arms = report.summary["arms"].as_array().unwrap();
        let fifth = |name: &str| {
            let arm = arms.iter().find(|a| a["arm"] == name).unwrap();
            let last = &arm["arrivals"].as_array().unwrap()[3];
            assert_eq!(last["robot"], 5);
            (last["time"]["ci95_low"].as_f64().unwrap(), last["time"]["ci95_high"].as_f64().unwrap())
        };
        let (relay, alone) = (fifth("relay"), fifth("no-signals"));
        assert!(relay.1 < alone.0, "{physics}: 5th robot with signals {relay:?}, without {alone:?}");
    }
}

#[test]
fn explorers_do_not_pile_on_walls_on_either_world() {
    // §4.2: "robots efficiently explore the environment, slide around obstacles". The default
    // extractor scenario, 10 runs an arm at seed 11, both physics, with and without signals:
    // the share of explorer samples within 1 unit of a wall or the map's edge is at most twice
    // the share of the free area that lies that close (7.5 %). Before the readings of issue #27,
    // 63 % of them lay there at seed 1 (ratio about 8). The bound is tight on pixels: 1.94 and
    // 1.98 here, 2.01 and 1.99 at seed 1 (docs/REPRODUCTION.md, §4).
    use altruist_experiments::experiment::{self, ExperimentOptions};
    let opts = ExperimentOptions { runs: Some(10), seed: SEED, ..ExperimentOptions::default() };
    let report = experiment::run("extractor", &opts).unwrap();
    let arms = report.summary["arms"].as_array().unwrap();
    assert_eq!(arms.len(), 4, "two physics, with and without signals");
    for arm in arms {
        let ratio = arm["pile_up_ratio"]["mean"].as_f64().unwrap();
        assert!(ratio <= 2.0, "{}: pile-up ratio {ratio}", arm["arm"]);
        assert!(ratio > 0.5, "{}: explorers do meet walls ({ratio})", arm["arm"]);
    }
}
