//! A quick look at a built-in scenario:
//! `cargo run --release -p altruist-sim --example quick -- NAME STEPS [ROBOTS] [serial] [scalar]`
//! (`scalar`: every robot sensed alone, the reference of the SIMD lanes).
use altruist_sim::{Scenario, Simulation};

fn main() {
    let name = std::env::args().nth(1).unwrap_or("extractor".into());
    let steps: u64 = std::env::args().nth(2).and_then(|s| s.parse().ok()).unwrap_or(2000);
    let Some(mut s) = Scenario::builtin(&name) else {
        eprintln!("unknown scenario {name}");
        return;
    };
    if let Some(n) = std::env::args().nth(3).and_then(|s| s.parse().ok()) {
        s.set_robot_count(n);
    }
    let built = std::time::Instant::now();
    let Ok(mut sim) = Simulation::new(&s) else {
        eprintln!("cannot build {name}");
        return;
    };
    let build_secs = built.elapsed().as_secs_f64();
    if std::env::args().nth(4).as_deref() == Some("serial") {
        sim.set_parallel(false);
    }
    if std::env::args().nth(5).as_deref() == Some("scalar") {
        sim.set_sensing_in_lanes(false);
    }
    let t = std::time::Instant::now();
    sim.run(steps, &mut ());
    let secs = t.elapsed().as_secs_f64();
    let m = *sim.metrics();
    println!(
        "{name}: {} robots, built and placed in {build_secs:.3} s, {steps} steps in {secs:.3} s ({:.0} robot-steps/s), \
         delivered {:.2}, overlaps {}",
        s.robots.count,
        s.robots.count as f64 * steps as f64 / secs,
        m.delivered,
        m.overlaps + sim.overlaps_now()
    );
    let mem = sim.memory_per_robot();
    println!(
        "{} bytes per robot (state {}, step scratch {}, grids {}); map: {} bytes",
        sim.bytes_per_robot(),
        mem.state,
        mem.scratch,
        mem.grids,
        sim.world().map_bytes()
    );
}
