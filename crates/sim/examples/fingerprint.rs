//! Scratch: a hash of the whole state after a run, to check that optimisations keep results to the bit.
use altruist_sim::{Scenario, Simulation};
use std::hash::{Hash, Hasher};

fn main() {
    for (name, steps, robots) in
        [("extractor", 2000u64, None), ("corridor", 400, None), ("extractor-large", 300, Some(10_000u32))]
    {
        let mut s = Scenario::builtin(name).unwrap();
        if let Some(n) = robots {
            s.set_robot_count(n);
        }
        if let Some(v) = std::env::var("SORT").ok().and_then(|v| v.parse().ok()) {
            s.step.sort_every = v;
        }
        let mut sim = Simulation::new(&s).unwrap();
        sim.run(steps, &mut ());
        let mut h = std::collections::hash_map::DefaultHasher::new();
        let v = sim.robots();
        for id in 0..v.len() as u32 {
            let (p, st) = (v.position(id), v.state(id));
            p.x.to_bits().hash(&mut h);
            p.y.to_bits().hash(&mut h);
            format!("{st:?}").hash(&mut h);
        }
        let m = sim.metrics();
        format!("{m:?}").hash(&mut h);
        println!("{name}: {:016x} delivered {} overlaps {}", h.finish(), m.delivered, m.overlaps);
    }
}
