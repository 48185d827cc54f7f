//! The flocking example's behaviour checks (`examples/flocking/`): krABMaga's flockers as a
//! `Behaviour` on `Simulation`, against a brute-force synchronous reference, and the Agents.jl
//! rules' sequential reference loop.

#[path = "../examples/flocking/flock.rs"]
#[allow(dead_code)]
mod flock;
#[path = "../examples/flocking/sequential.rs"]
#[allow(dead_code)]
mod sequential;

use altruist_sim::{Observer, RobotState, SimdPath, Simulation, SwarmMetrics};
use flock::{Config, FlockMetrics, FlockRules, FlockSums, FlockTasks, Flocking, Scan, Shape};
use glam::Vec2;
use sequential::{Rules, SequentialFlock, SequentialScan};

/// The `Simulation` flock after `steps` steps.
fn krabmaga_run(config: &Config, rules: FlockRules, seed: u64, steps: u64) -> Simulation<Flocking> {
    let mut sim = flock::simulation(config, rules, seed).expect("the flock's scenario is valid");
    sim.run(steps, &mut ());
    sim
}

fn inside(p: Vec2, l: f32) -> bool {
    p.x >= 0.0 && p.x < l && p.y >= 0.0 && p.y < l
}

/// One synchronous step of krABMaga's rules over every pair of birds (nearest periodic image),
/// without the library's grid or step: the positions and moves after it.
fn brute_force_step(config: &Config, tasks: &FlockTasks, pos: &[Vec2], vel: &[Vec2]) -> (Vec<Vec2>, Vec<Vec2>) {
    let l = config.side;
    let image = |d: f32| d - l * (d / l).round();
    let v2 = config.vision * config.vision;
    let mut next = (Vec::new(), Vec::new());
    for (i, &p) in pos.iter().enumerate() {
        let mut s = FlockSums { last: vel[i], ..FlockSums::default() };
        for (j, &q) in pos.iter().enumerate() {
            let o = Vec2::new(image(q.x - p.x), image(q.y - p.y));
            let d2 = o.length_squared();
            if j != i && d2 <= v2 {
                s.count += 1;
                s.cohere += o;
                s.avoid += o / (d2 * d2 + 1.0);
                s.consistency += vel[j];
            }
        }
        let d = tasks.goal(&s) * tasks.rules.jump;
        let q = p + d;
        next.0.push(Vec2::new(q.x.rem_euclid(l), q.y.rem_euclid(l)));
        next.1.push(d);
    }
    next
}

#[test]
fn a_simulation_step_is_krabmagas_synchronous_step() {
    // Without the random term both sides are deterministic functions of the state.
    let config = Config::krabmaga(1000);
    let rules = FlockRules { randomness: 0.0, ..FlockRules::default() };
    let tasks = FlockTasks { rules };
    let mut sim = krabmaga_run(&config, rules, 11, 20);
    for _ in 0..3 {
        let (pos, vel) = flock::birds(&sim);
        let (want_pos, want_vel) = brute_force_step(&config, &tasks, &pos, &vel);
        sim.step(&mut ());
        let (got_pos, got_vel) = flock::birds(&sim);
        let l = config.side;
        let worst_pos = got_pos
            .iter()
            .zip(&want_pos)
            .map(|(a, b)| {
                let d = *a - *b;
                Vec2::new(d.x - l * (d.x / l).round(), d.y - l * (d.y / l).round()).length()
            })
            .fold(0.0f32, f32::max);
        let worst_vel = got_vel.iter().zip(&want_vel).map(|(a, b)| (*a - *b).length()).fold(0.0f32, f32::max);
        // The sums are added in another order: a few ulps.
        assert!(worst_pos < 1e-3 && worst_vel < 1e-3, "|Δp| ≤ {worst_pos:e}, |Δv| ≤ {worst_vel:e}");
    }
}

#[test]
fn krabmaga_birds_move_the_jump_and_stay_in_the_square() {
    let config = Config::krabmaga(1000);
    let sim = krabmaga_run(&config, FlockRules::default(), 3, 40);
    let (pos, vel) = flock::birds(&sim);
    assert_eq!(pos.len(), 1000);
    assert!(pos.iter().all(|&p| inside(p, config.side)));
    assert!(vel.iter().all(|v| (v.length() - 0.7).abs() < 1e-4), "every bird moves 0.7 per step");
    assert_eq!(sim.metrics().step, 40);
}

#[test]
fn the_flock_keeps_its_satisfactions_as_they_start_and_is_refused_signals() {
    let config = Config::krabmaga(200);
    let sim = krabmaga_run(&config, FlockRules::default(), 3, 20);
    let start = RobotState::at_rest(sim.robots().by_id().next().expect("birds").1.activity);
    for (_, s, _) in sim.robots().by_id() {
        assert_eq!((s.personal.to_bits(), s.signal, s.emitting), (start.personal.to_bits(), start.signal, false));
    }
    // Nothing reads them: the birds whose `P` and `I` the step updates fly the same flock.
    let scenario = flock::scenario(&config, &FlockRules::default(), 3);
    let birds = Flocking::new(FlockRules::default(), config.vision).with_satisfaction();
    let mut satisfied = Simulation::with_behaviour(&scenario, birds).expect("valid");
    satisfied.run(20, &mut ());
    assert_eq!(flock_bits(&satisfied), flock_bits(&sim));
    assert!(satisfied.robots().by_id().any(|(_, s, _)| s.personal != start.personal), "P is updated");
    // Signals would have the birds read `I`, which the flock does not update.
    let mut scenario = scenario;
    scenario.features.signals = true;
    let refused = Simulation::with_behaviour(&scenario, Flocking::new(FlockRules::default(), config.vision));
    assert_eq!(refused.err(), Some(altruist_sim::SimError::SatisfactionRead { tasks: 1, signals: true }));
}

#[test]
fn krabmaga_same_seed_same_flock() {
    let config = Config::krabmaga(1000);
    let (a, b) =
        (krabmaga_run(&config, FlockRules::default(), 5, 30), krabmaga_run(&config, FlockRules::default(), 5, 30));
    assert_eq!(flock::birds(&a), flock::birds(&b));
    let other = krabmaga_run(&config, FlockRules::default(), 6, 30);
    assert_ne!(flock::birds(&a).0, flock::birds(&other).0);
}

#[test]
fn krabmaga_results_do_not_depend_on_threads_or_memory_order() {
    // Enough birds for the parallel pass to split the batches' cells (past 2,048 slots).
    let config = Config::krabmaga(10_000);
    let mut serial = flock::simulation(&config, FlockRules::default(), 8).expect("valid");
    let mut parallel = serial.clone();
    serial.set_parallel(false);
    serial.set_sort_every(0);
    // The baseline's lanes on one thread, the widest on the pool (each thread dispatches its own).
    serial.set_simd_path(SimdPath::Sse2).expect("every CPU has the baseline");
    parallel.set_parallel(true);
    parallel.set_sort_every(1);
    serial.run(12, &mut ());
    parallel.run(12, &mut ());
    assert_eq!(flock::birds(&serial), flock::birds(&parallel));
    assert_eq!(serial.metrics(), parallel.metrics());
}

/// The flock's totals each step, as an observer that reads them (`wants`) or says it does not.
struct Totals {
    wants: bool,
    seen: Vec<FlockMetrics>,
    swarm: Vec<SwarmMetrics>,
}

impl<const S: bool> Observer<Flocking<S>> for Totals {
    fn on_step(&mut self, sim: &Simulation<Flocking<S>>) {
        self.seen.push(*sim.metrics());
        self.swarm.push(*sim.swarm_metrics());
    }

    fn wants_metrics(&self) -> bool {
        self.wants
    }
}

#[test]
fn a_run_computes_the_flocks_totals_on_the_steps_read_and_on_its_last() {
    let config = Config::krabmaga(1000);
    // Birds whose `P` the step updates, so that the architecture's means change.
    let scenario = flock::scenario(&config, &FlockRules::default(), 5);
    let birds = Flocking::new(FlockRules::default(), config.vision).with_satisfaction();
    let start = Simulation::with_behaviour(&scenario, birds).expect("valid");
    // Step by step: the totals of every step.
    let mut stepped = start.clone();
    let (mut each, mut swarm) = (Vec::new(), Vec::new());
    for _ in 0..20 {
        stepped.step(&mut ());
        each.push(*stepped.metrics());
        swarm.push(*stepped.swarm_metrics());
    }
    assert!(swarm.iter().any(|m| m.mean_personal != swarm[0].mean_personal), "P changes: {swarm:?}");
    assert_ne!(start.swarm_metrics().mean_personal, swarm[0].mean_personal, "P moved from its start");
    assert!(each.windows(2).all(|w| w[0].polarisation != w[1].polarisation), "the flock changes: {each:?}");
    // A run whose observer reads them sees the same, step by step.
    let (mut read, mut reads) = (start.clone(), Totals { wants: true, seen: Vec::new(), swarm: Vec::new() });
    read.run(20, &mut reads);
    assert_eq!(reads.seen, each);
    assert_eq!(reads.swarm, swarm);
    // A run with no observer, or one that reads none, leaves them to its last step: the same
    // flock, the same totals at the end.
    let (mut blind, mut unread) = (start.clone(), Totals { wants: false, seen: Vec::new(), swarm: Vec::new() });
    blind.run(20, &mut ((), &mut unread));
    assert_eq!(flock_bits(&blind), flock_bits(&stepped));
    assert_eq!(blind.metrics(), stepped.metrics());
    assert_eq!(unread.seen[..19], [*start.metrics(); 19], "computed on steps nobody read");
    assert_eq!(unread.seen[19], each[19]);
    // The architecture's means too; its step count and overlaps every step.
    assert_eq!(blind.swarm_metrics(), stepped.swarm_metrics());
    assert_eq!(unread.swarm[19], swarm[19]);
    let start_swarm = *start.swarm_metrics();
    for (k, seen) in unread.swarm[..19].iter().enumerate() {
        assert_eq!((seen.step, seen.overlaps), (k as u64 + 1, swarm[k].overlaps));
        assert_eq!(
            (seen.mean_personal, seen.mean_interactive),
            (start_swarm.mean_personal, start_swarm.mean_interactive)
        );
    }
    let mut alone = start.clone();
    alone.run(20, &mut ());
    assert_eq!(alone.metrics(), stepped.metrics());
}

/// Positions and moves as bits, in id order.
fn flock_bits<const S: bool>(sim: &Simulation<Flocking<S>>) -> Vec<[u32; 4]> {
    let (p, v) = flock::birds(sim);
    p.iter().zip(&v).map(|(p, v)| [p.x, p.y, v.x, v.y].map(f32::to_bits)).collect()
}

#[test]
fn the_lane_scan_and_the_batches_give_their_scalar_references_flock_to_the_bit() {
    // krABMaga's density at 1,000 birds and the comparison's `large` (vision 15 over a 150-unit
    // square), with the random term, over enough steps for the flocks to gather.
    for config in [Config::krabmaga(1000), Config { steps: 60, ..Config::LARGE }] {
        let scenario = flock::scenario(&config, &FlockRules::default(), 21);
        let run = |scan: Scan| {
            let behaviour = Flocking { scan, ..Flocking::new(FlockRules::default(), config.vision) };
            let mut sim = Simulation::with_behaviour(&scenario, behaviour).expect("valid");
            sim.run(60, &mut ());
            sim
        };
        let (lanes, scalar) = (run(Scan::Lanes), run(Scan::Scalar));
        assert_eq!(flock_bits(&lanes), flock_bits(&scalar), "{} birds", config.birds);
        assert_eq!(lanes.metrics(), scalar.metrics());
        // The batches of a cell's birds against each bird's sums in neighbour order.
        let (batch, sequential) = (run(Scan::Batch), run(Scan::Sequential));
        assert_eq!(flock_bits(&batch), flock_bits(&sequential), "{} birds", config.birds);
        assert_eq!(batch.metrics(), sequential.metrics());
        // On every instruction set this CPU has (the default is the widest).
        assert_eq!(batch.simd_path(), SimdPath::detect());
        for path in SimdPath::available() {
            let behaviour = Flocking::new(FlockRules::default(), config.vision);
            let mut on = Simulation::with_behaviour(&scenario, behaviour).expect("valid");
            on.set_simd_path(path).expect("available");
            on.run(60, &mut ());
            assert_eq!(flock_bits(&on), flock_bits(&sequential), "{} birds on {path}", config.birds);
            assert_eq!(on.metrics(), sequential.metrics());
        }
        // Planned eight birds at a time in lanes (the default) or each bird alone, by each scan.
        for scan in [Scan::Batch, Scan::Sequential] {
            let behaviour = Flocking { scan, ..Flocking::new(FlockRules::default(), config.vision) };
            let mut alone = Simulation::with_behaviour(&scenario, behaviour).expect("valid");
            alone.set_sensing_in_lanes(false);
            alone.run(60, &mut ());
            assert_eq!(flock_bits(&alone), flock_bits(&sequential), "{} birds, {scan:?} alone", config.birds);
            assert_eq!(alone.metrics(), sequential.metrics());
        }
        // And the flock moved: not a test of two runs that did nothing.
        let (p0, _) = flock::birds(&flock::simulation(&config, FlockRules::default(), 21).expect("valid"));
        let (p1, _) = flock::birds(&lanes);
        assert!(p0.iter().zip(&p1).filter(|(a, b)| a != b).count() > 990 * config.birds as usize / 1000);
    }
}

/// Two birds on the flock's scenario at `positions` with last moves `velocities`.
fn pair(rules: FlockRules, positions: [Vec2; 2], velocities: [Vec2; 2]) -> Simulation<Flocking> {
    let config = Config { birds: 2, side: 10.0, vision: 2.0, steps: 1 };
    let mut scenario = flock::scenario(&config, &rules, 1);
    scenario.world.start.positions = positions.iter().map(|p| [p.x, p.y]).collect();
    let mut sim = Simulation::with_behaviour(&scenario, Flocking::new(rules, config.vision)).expect("valid");
    for (id, v) in velocities.into_iter().enumerate() {
        let state = RobotState { velocity: v, ..*sim.robots().state(id as u32) };
        sim.set_robot_state(id as u32, state);
        sim.set_robot_own(id as u32, v);
    }
    sim
}

#[test]
fn two_birds_across_the_wrap_avoid_each_other() {
    // Bird 0 at x = 0.2 sees bird 1 at x = 9.5 as 0.7 to its left: avoidance, 400·0.7/(0.7⁴+1) ≈
    // 226, outweighs everything else and sends them apart along x.
    let rules = FlockRules { randomness: 0.0, ..FlockRules::default() };
    let mut sim = pair(rules, [Vec2::new(0.2, 5.0), Vec2::new(9.5, 5.0)], [Vec2::Y * 0.7, Vec2::X * 0.7]);
    sim.step(&mut ());
    let (pos, _) = flock::birds(&sim);
    assert!((pos[0].x - 0.9).abs() < 1e-2, "bird 0 at {}", pos[0]);
    assert!((pos[1].x - 8.8).abs() < 1e-2, "bird 1 at {}", pos[1]);
}

#[test]
fn avoidance_keeps_close_birds_apart() {
    let apart = |rules: FlockRules| {
        let mut sim = pair(rules, [Vec2::new(5.0, 5.0), Vec2::new(5.5, 5.0)], [Vec2::Y * 0.7, Vec2::Y * 0.7]);
        sim.step(&mut ());
        let (pos, _) = flock::birds(&sim);
        pos[0].distance(pos[1])
    };
    let rules = FlockRules { randomness: 0.0, ..FlockRules::default() };
    let (with, without) = (apart(rules), apart(FlockRules { avoidance: 0.0, ..rules }));
    assert!(with > 1.5, "with avoidance {with}");
    assert!(without < 0.5, "without avoidance {without}");
}

#[test]
fn the_sequential_lanes_give_their_scalar_reference_flock_to_the_bit() {
    // The comparison's small and large, krABMaga's density at 1,000 birds, and a square where the
    // vision plus a move reaches half the side (every bird at its nearest image).
    for config in [
        Config { steps: 40, ..Config::SMALL },
        Config { steps: 40, ..Config::LARGE },
        Config { steps: 20, ..Config::krabmaga(1000) },
        Config { birds: 60, side: 10.0, vision: 4.5, steps: 40 },
    ] {
        let run = |scan: SequentialScan| {
            let mut flock = SequentialFlock::new(config, Rules::default(), 3);
            flock.scan = scan;
            flock.run();
            flock
        };
        let (lanes, scalar) = (run(SequentialScan::Lanes), run(SequentialScan::Scalar));
        let bits = |f: &SequentialFlock| -> Vec<[u32; 4]> {
            f.positions().iter().zip(f.velocities()).map(|(p, v)| [p.x, p.y, v.x, v.y].map(f32::to_bits)).collect()
        };
        assert_eq!(bits(&lanes), bits(&scalar), "{} birds, side {}", config.birds, config.side);
        let start = SequentialFlock::new(config, Rules::default(), 3);
        let moved = start.positions().iter().zip(lanes.positions()).filter(|(a, b)| a != b).count();
        assert_eq!(moved, config.birds as usize, "every bird moved");
    }
}

/// The mean shape at the start and over the last `last` steps of `seeds` sequential runs.
fn sequential_shape(config: Config, rules: Rules, seeds: u64, last: u32) -> (Shape, Shape) {
    let (mut first, mut end) = (Vec::new(), Vec::new());
    for seed in 0..seeds {
        let mut flock = SequentialFlock::new(config, rules, 1000 + seed);
        first.push(flock.shape());
        for step in 0..config.steps {
            flock.step();
            if step + last >= config.steps {
                end.push(flock.shape());
            }
        }
    }
    (Shape::mean(&first), Shape::mean(&end))
}

#[test]
fn the_agents_rules_align_and_gather_the_flock() {
    for config in [Config::SMALL, Config::LARGE] {
        let (s0, s1) = sequential_shape(config, Rules::default(), 2, 10);
        assert!(s1.polarisation > s0.polarisation, "polarisation {} → {}", s0.polarisation, s1.polarisation);
        assert!(s1.local_order > s0.local_order + 0.1, "local order {} → {}", s0.local_order, s1.local_order);
        assert!(s1.neighbours > 1.5 * s0.neighbours, "neighbours {} → {}", s0.neighbours, s1.neighbours);
        let aligning = Rules { cohere_factor: 0.0, separate_factor: 0.0, ..Rules::default() };
        let (a0, a1) = sequential_shape(config, aligning, 2, 10);
        assert!(a1.local_order > a0.local_order + 0.05, "alignment alone: {} → {}", a0.local_order, a1.local_order);
        assert!(a1.polarisation > 2.0 * a0.polarisation, "alignment alone: {} → {}", a0.polarisation, a1.polarisation);
    }
}

#[test]
fn the_agents_rules_keep_unit_headings_in_the_square_and_reproduce() {
    let config = Config::SMALL;
    let (mut a, mut b) =
        (SequentialFlock::new(config, Rules::default(), 7), SequentialFlock::new(config, Rules::default(), 7));
    a.run();
    b.run();
    assert!(a.positions().iter().all(|&p| inside(p, config.side)));
    assert!(a.velocities().iter().all(|v| (v.length() - 1.0).abs() < 1e-4));
    assert_eq!(a.positions(), b.positions());
}

#[test]
fn under_the_agents_rules_two_birds_across_the_wrap_align() {
    let config = Config { birds: 2, side: 10.0, vision: 2.0, steps: 1 };
    let mut pair = SequentialFlock::new(config, Rules::default(), 1);
    pair.set_bird(0, Vec2::new(0.2, 5.0), Vec2::Y);
    pair.set_bird(1, Vec2::new(9.5, 5.0), Vec2::X);
    pair.step();
    assert!(pair.velocities().iter().all(|v| v.x > 0.0 && v.y > 0.0), "{:?}", pair.velocities());
}

#[test]
fn under_the_agents_rules_separation_slows_close_birds_coming_together() {
    let config = Config { birds: 2, side: 10.0, vision: 2.0, steps: 1 };
    let side_by_side = |rules: Rules| {
        let mut f = SequentialFlock::new(config, rules, 1);
        f.set_bird(0, Vec2::new(5.0, 5.0), Vec2::Y);
        f.set_bird(1, Vec2::new(5.5, 5.0), Vec2::Y);
        f.step();
        f.positions()[0].distance(f.positions()[1])
    };
    let (with, without) =
        (side_by_side(Rules::default()), side_by_side(Rules { separate_factor: 0.0, ..Rules::default() }));
    assert!(with > without, "{with} apart with the separation rule, {without} without");
}
