//! Golden runs: a hash of the whole recorded state (every robot's position, velocity, task, `P`,
//! signal, energy and load, by id; every mine's volume; the totals) after a fixed number of steps of
//! each built-in scenario, pinned across commits in `tests/golden/runs.txt`.
//!
//! A change that moves any bit of any robot fails here. When the change is meant (a reading fixed,
//! an order of summation changed), refresh the file deliberately with
//! `ALTRUIST_BLESS_GOLDEN=1 cargo test -p altruist-sim --test golden` and say why in the commit.

use std::collections::BTreeMap;
use std::path::PathBuf;

use altruist_sim::{Frame, Scenario, Simulation};

/// FNV-1a over 64-bit words: stable across platforms and Rust versions.
fn fnv(hash: &mut u64, word: u64) {
    for byte in word.to_le_bytes() {
        *hash ^= byte as u64;
        *hash = hash.wrapping_mul(0x0000_0100_0000_01B3);
    }
}

/// The hash of every number of a frame, bit for bit, in id order.
fn frame_hash(f: &Frame) -> u64 {
    let mut h = 0xCBF2_9CE4_8422_2325u64;
    fnv(&mut h, f.step);
    for r in &f.robots {
        fnv(&mut h, r.robot_id as u64);
        for x in [r.position.x, r.position.y, r.velocity.x, r.velocity.y, r.personal, r.energy, r.load] {
            fnv(&mut h, x.to_bits() as u64);
        }
        for x in [r.signal.intensity, r.signal.variation, r.signal.sign] {
            fnv(&mut h, x.to_bits() as u64);
        }
        fnv(&mut h, r.emitting as u64);
        fnv(&mut h, altruist_sim::activity_index(r.activity) as u64);
    }
    for m in &f.mines {
        fnv(&mut h, m.volume.to_bits() as u64);
    }
    for x in [f.metrics.delivered, f.metrics.extracted, f.metrics.carried] {
        fnv(&mut h, x.to_bits());
    }
    fnv(&mut h, f.metrics.overlaps);
    h
}

/// The golden cases: (name, scenario, robots, steps).
fn cases() -> Vec<(&'static str, Scenario, u64)> {
    let extractor = Scenario::builtin("extractor").expect("built in");
    let corridor = Scenario::builtin("corridor").expect("built in");
    let mut large = Scenario::builtin("extractor-large").expect("built in");
    large.set_robot_count(10_000);
    let corridor_continuous = altruist_sim::scenario::corridor_on(altruist_sim::PhysicsKind::Continuous);
    let mut extractor_pixel = extractor.clone();
    extractor_pixel.world.physics = altruist_sim::PhysicsKind::Pixel;
    vec![
        ("extractor", extractor, 2_000),
        ("extractor-pixel", extractor_pixel, 1_000),
        ("corridor", corridor, 400),
        ("corridor-continuous", corridor_continuous, 400),
        ("extractor-large-10000", large, 300),
    ]
}

fn golden_file() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden/runs.txt")
}

fn read_golden() -> BTreeMap<String, String> {
    let text = std::fs::read_to_string(golden_file()).unwrap_or_default();
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .filter_map(|l| l.split_once(' '))
        .map(|(k, v)| (k.to_string(), v.trim().to_string()))
        .collect()
}

#[test]
fn built_in_scenarios_reproduce_their_golden_runs() {
    let mut measured = BTreeMap::new();
    for (name, scenario, steps) in cases() {
        let mut sim = Simulation::new(&scenario).expect("builds");
        sim.run(steps, &mut ());
        measured.insert(name.to_string(), format!("{:016x}", frame_hash(&sim.frame())));
    }
    if std::env::var_os("ALTRUIST_BLESS_GOLDEN").is_some() {
        let mut text = String::from(
            "# Golden runs: scenario, then the hash of its whole frame after the golden number of steps\n\
             # (see tests/golden.rs). Refresh only deliberately: ALTRUIST_BLESS_GOLDEN=1, and say why.\n",
        );
        for (k, v) in &measured {
            text.push_str(&format!("{k} {v}\n"));
        }
        std::fs::write(golden_file(), text).expect("golden file written");
        return;
    }
    let golden = read_golden();
    assert_eq!(golden.len(), measured.len(), "tests/golden/runs.txt must list every golden case");
    for (name, hash) in &measured {
        assert_eq!(Some(hash), golden.get(name), "golden run `{name}` changed");
    }
}

#[test]
fn the_frame_hash_sees_a_single_bit() {
    let scenario = Scenario::builtin("extractor").expect("built in");
    let mut sim = Simulation::new(&scenario).expect("builds");
    sim.run(10, &mut ());
    let frame = sim.frame();
    let mut moved = frame.clone();
    moved.robots[17].position.x = f32::from_bits(moved.robots[17].position.x.to_bits() ^ 1);
    assert_ne!(frame_hash(&frame), frame_hash(&moved));
}
