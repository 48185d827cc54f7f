//! The pixel world (`world.physics = "pixel"`): one robot a cell, never two, never on an
//! obstacle; serial = parallel to the bit; placement on distinct free cells; the paper's two
//! scenarios run on it.

use std::collections::HashSet;

use altruist_sim::{Extractor, Observer, PhysicsKind, PixelSpeed, Scenario, Simulation};
use proptest::prelude::*;

/// Checks after every step that every robot stands at the centre of a free cell of its own.
#[derive(Default)]
struct Cells {
    violations: Vec<String>,
    moves: u64,
    last: Vec<(i64, i64)>,
}

impl Observer<Extractor> for Cells {
    fn on_step(&mut self, sim: &Simulation) {
        let raster = &sim.world().raster;
        let step = sim.step_count();
        let mut seen = HashSet::new();
        let mut cells = Vec::new();
        for (robot_id, (p, _, _)) in sim.robots().by_id().enumerate() {
            let (x, y) = raster.cell_of(p);
            if raster.is_blocked(x, y) {
                self.violations.push(format!("step {step}: robot {robot_id} at {p} on an obstacle cell"));
            }
            if x >= 0 && y >= 0 && raster.cell_centre(x as u32, y as u32) != p {
                self.violations.push(format!("step {step}: robot {robot_id} at {p}, not a cell centre"));
            }
            if !seen.insert((x, y)) {
                self.violations.push(format!("step {step}: robot {robot_id} shares cell ({x}, {y})"));
            }
            cells.push((x, y));
        }
        for (a, b) in self.last.iter().zip(&cells) {
            let (dx, dy) = (b.0 - a.0, b.1 - a.1);
            if dx.abs() > 1 || dy.abs() > 1 {
                self.violations.push(format!("step {step}: a robot jumped from {a:?} to {b:?}"));
            }
            self.moves += u64::from((dx, dy) != (0, 0));
        }
        self.last = cells;
    }
}

fn pixel(name: &str) -> Scenario {
    let mut s = Scenario::builtin(name).expect("built in");
    s.world.physics = PhysicsKind::Pixel;
    s
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn no_two_robots_share_a_cell_and_none_stands_on_a_wall(
        seed in 0u64..1_000_000,
        robots in 5u32..80,
        alpha in 0.0f32..=1.0,
        speed in 0.1f32..1.5,
        probabilistic in any::<bool>(),
        scenario in prop::sample::select(vec!["extractor", "corridor"]),
    ) {
        let mut s = pixel(scenario);
        s.seed = seed;
        s.robots.count = if scenario == "corridor" { robots.min(30) } else { robots };
        s.model.alpha = alpha;
        s.robots.speed = speed;
        if probabilistic {
            s.world.pixel_speed = PixelSpeed::Probabilistic;
        }
        let mut sim = Simulation::new(&s).unwrap();
        let mut check = Cells::default();
        check.on_step(&sim);
        sim.run(300, &mut check);
        prop_assert!(check.violations.is_empty(), "{:?}", &check.violations[..check.violations.len().min(5)]);
        // Robots do move (a world where nobody moves would pass the checks above).
        prop_assert!(check.moves > 0);
    }
}

/// Every robot's position, velocity, `P`, `I` and activity, as bits, by id.
fn bits(sim: &Simulation) -> Vec<u64> {
    let f = sim.frame();
    let mut out = vec![f.step];
    for r in &f.robots {
        for x in [r.position.x, r.position.y, r.velocity.x, r.velocity.y, r.personal, r.signal.intensity, r.energy] {
            out.push(x.to_bits() as u64);
        }
        out.push(altruist_sim::activity_index(r.activity) as u64);
    }
    out.push(f.metrics.delivered.to_bits());
    out
}

#[test]
fn parallel_step_equals_serial_step_to_the_bit_on_pixels() {
    let mut s = pixel("extractor-large");
    s.set_robot_count(6000);
    let mut cases = vec![s.clone()];
    s.world.pixel_speed = PixelSpeed::Probabilistic;
    cases.push(s);
    for s in cases {
        let mut serial = Simulation::new(&s).unwrap();
        serial.set_parallel(false);
        let mut parallel = serial.clone();
        parallel.set_parallel(true);
        for step in 0..40 {
            serial.step(&mut ());
            parallel.step(&mut ());
            assert!(bits(&serial) == bits(&parallel), "{:?}: step {} differs", s.world.pixel_speed, step + 1);
        }
        // The robots moved: the comparison is not of two frozen worlds.
        let start = Simulation::new(&s).unwrap();
        let moved = (0..s.robots.count).filter(|&k| start.robots().position(k) != serial.robots().position(k)).count();
        assert!(moved > 3000, "{moved} of 6000 robots moved");
    }
}

#[test]
fn the_memory_order_changes_no_result_on_pixels() {
    let s = pixel("corridor");
    let mut a = Simulation::new(&s).unwrap();
    a.set_sort_every(0);
    let mut b = Simulation::new(&s).unwrap();
    b.set_sort_every(3);
    a.run(300, &mut ());
    b.run(300, &mut ());
    assert_eq!(bits(&a), bits(&b));
}

#[test]
fn robots_start_on_distinct_free_cells_of_the_start_disc() {
    // The corridor's start: 16 cells by 3 = 48 cells for 30 robots.
    let s = pixel("corridor");
    let sim = Simulation::new(&s).unwrap();
    let centre = glam::Vec2::from(s.world.start.position);
    let mut cells = HashSet::new();
    for k in 0..s.robots.count {
        let p = sim.robots().position(k);
        assert!(p.distance(centre) <= s.world.start.radius, "robot {k} at {p}");
        assert!(cells.insert(sim.world().raster.cell_of(p)));
    }
    // Every cell of the start can be filled; one robot more is refused with the number.
    let mut full = s.clone();
    full.robots.count = 48;
    assert!(Simulation::new(&full).is_ok());
    full.robots.count = 49;
    let err = Simulation::new(&full).unwrap_err().to_string();
    assert!(err.contains("room for at most 48 robots (one a cell), not 49"), "{err}");
}

#[test]
fn explicit_start_positions_go_to_the_centres_of_their_cells() {
    let mut s = pixel("corridor");
    s.robots.count = 2;
    s.world.start.positions = vec![[3.2, 2.9], [4.7, 1.1]];
    let sim = Simulation::new(&s).unwrap();
    assert_eq!(sim.robots().position(0), glam::Vec2::new(3.5, 2.5));
    assert_eq!(sim.robots().position(1), glam::Vec2::new(4.5, 1.5));
    s.world.start.positions = vec![[3.2, 2.9], [3.7, 2.1]];
    let err = Simulation::new(&s).unwrap_err().to_string();
    assert!(err.contains("positions[1] is on the cell of positions[0]"), "{err}");
    s.world.start.positions = vec![[3.2, 2.9], [0.5, 0.5]];
    let err = Simulation::new(&s).unwrap_err().to_string();
    assert!(err.contains("positions[1] = [0.5, 0.5]: its cell is an obstacle"), "{err}");
}

#[test]
fn the_corridor_on_pixels_reaches_the_mine_and_fig_5_delivers() {
    let mut sim = Simulation::new(&pixel("corridor")).unwrap();
    sim.run(400, &mut ());
    let first = sim.metrics().first_arrival.expect("a robot reaches the mine");
    // The start disc reaches the cell centred at x = 16.5, the mine's disc the one at 29.5: 13
    // cells, one a step at best.
    assert!((13..400).contains(&first), "first arrival at step {first}");
    let s = pixel("extractor");
    assert_eq!(s.robots.count, 50);
    let mut sim = Simulation::new(&s).unwrap();
    sim.run(2000, &mut ());
    assert!(sim.metrics().delivered > 1.0, "delivered {}", sim.metrics().delivered);
}
