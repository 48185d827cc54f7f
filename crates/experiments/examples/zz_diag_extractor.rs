use altruist_experiments::extractor::*;
use altruist_model::{Activity, ExtractorTask};
use altruist_sim::{NO_MINE, Scenario, Simulation};
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let physics = args.get(1).cloned().unwrap_or("continuous".into());
    let seed: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(1);
    let mut s = Scenario::builtin("extractor").unwrap();
    s.seed = seed;
    s = altruist_sim::overrides::apply_set(&s, &format!("world.physics={physics}")).unwrap();
    let mut sim = Simulation::new(&s).unwrap();
    let mut robots = Vec::new();
    let load = Activity::Task(ExtractorTask::LoadContainer.id());
    let (mut follow, mut relay_f, mut loader_f, mut other_f, mut emitting_relays) = (0u64, 0u64, 0u64, 0u64, 0u64);
    let mut altr = 0u64;
    let mut altr_neg = 0u64;
    let mut altr_none = 0u64;
    let mut prev: Vec<RobotObs> = Vec::new();
    let mut hist = std::collections::BTreeMap::new();
    while sim.step_count() < s.steps {
        sim.step(&mut ());
        observe_robots(&sim, &mut robots);
        for (_, st, _) in sim.robots().by_id() {
            if st.activity == Activity::Altruism {
                altr += 1;
                match st.followed {
                    Some(f) if f.sign > 0.0 => {}
                    Some(_) => altr_neg += 1,
                    None => altr_none += 1,
                }
                if st.emitting && st.followed.is_some_and(|f| f.sign > 0.0) {
                    emitting_relays += 1;
                }
            }
            *hist.entry(format!("{:?}", st.activity)).or_insert(0u64) += 1;
        }
        if !prev.is_empty() {
            for r in &robots {
                if let Some(src) = r.call {
                    follow += 1;
                    let e = prev[src as usize];
                    if e.activity == Activity::Altruism && e.call.is_some() {
                        relay_f += 1
                    } else if e.activity == load && e.mine != NO_MINE {
                        loader_f += 1
                    } else {
                        other_f += 1;
                    }
                }
            }
        }
        prev = robots.clone();
        let t = sim.step_count();
        if t % 250 == 0 {
            let m = sim.metrics();
            eprintln!(
                "t={t} delivered={} left={} at_mines={} vols={:?}",
                m.delivered,
                m.mine_volume_left,
                m.at_mines,
                sim.world().mines.iter().map(|m| m.volume).collect::<Vec<_>>()
            );
        }
    }
    println!(
        "robot-steps following a call {follow}: emitter relay {relay_f}, loader {loader_f}, other {other_f}; altruism robot-steps {altr} (repulsive followed {altr_neg}, none {altr_none}); emitting relays {emitting_relays}"
    );
    println!("{hist:?}");
}
