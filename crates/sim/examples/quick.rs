use altruist_sim::{Scenario, Simulation};
fn main() {
    let name = std::env::args().nth(1).unwrap_or("extractor".into());
    let steps: u64 = std::env::args().nth(2).map(|s| s.parse().unwrap()).unwrap_or(2000);
    let s = Scenario::builtin(&name).unwrap();
    let mut sim = Simulation::new(&s).unwrap();
    let t = std::time::Instant::now();
    for k in 0..steps {
        sim.step(&mut ());
        if k % 250 == 0 {
            let m = sim.metrics();
            println!(
                "{k} ext {:.2} del {:.2} car {:.2} P {:.2} I {:.2} emit {} acts {:?} first {:?}",
                m.extracted,
                m.delivered,
                m.carried,
                m.mean_personal,
                m.mean_interactive,
                m.emitting,
                m.activities,
                m.first_arrival
            );
        }
    }
    let m = *sim.metrics();
    println!("final {:?}\n{:.1} ms, overlaps_now {}", m, t.elapsed().as_secs_f64() * 1e3, sim.overlaps_now());
}
