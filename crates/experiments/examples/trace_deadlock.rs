//! One run of the `deadlock` experiment's head-on situation, printed every `EVERY` steps: each
//! robot's goal, position, activity and `I` (`*` when emitted). Shows where a run that is not
//! released ends: robots held in an altruistic task whose move is blocked.
//!
//! ```text
//! cargo run --release -p altruist-experiments --example trace_deadlock -- [RUN] [SEED] [BAY_WIDTH] [EVERY]
//! ```

use altruist_experiments::deadlock::{
    ARMS, BAY_WIDTH, Goal, LANE, PER_SIDE, Passage, Situation, run_release, set_tasks,
};
use altruist_experiments::run_seed;
use altruist_sim::{ACTIVITY_NAMES, Simulation, activity_index};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let run: u64 = args.next().map_or(Ok(0), |s| s.parse())?;
    let seed: u64 = args.next().map_or(Ok(1), |s| s.parse())?;
    let bay_width: u32 = args.next().map_or(Ok(BAY_WIDTH), |s| s.parse())?;
    let every: u64 = args.next().map_or(Ok(100), |s| s.parse())?;
    let passage = Passage::new(LANE, PER_SIDE, bay_width);
    let mut s = passage.scenario(Situation::HeadOn);
    s.seed = run_seed(seed, run);
    s.features = ARMS[1].1;
    let goals: Vec<Goal> = passage.robots(Situation::HeadOn).iter().map(|(_, g)| *g).collect();
    let mut sim = Simulation::new(&s)?;
    set_tasks(&mut sim, &goals);
    let horizon = s.steps;
    while sim.step_count() < horizon {
        if sim.step_count() % every == 0 {
            let r = sim.robots();
            print!("t={:<5}", sim.step_count());
            for (i, g) in goals.iter().enumerate() {
                let (st, at) = (r.state(i as u32), r.position(i as u32));
                print!(
                    " | {g:?} ({:.1}, {:.1}) {} I={:.2}{}{}",
                    at.x,
                    at.y,
                    ACTIVITY_NAMES[activity_index(st.activity)],
                    st.signal.intensity,
                    if st.emitting { "*" } else { "" },
                    if st.altruism_blocked { " blocked" } else { "" },
                );
            }
            println!();
        }
        sim.step(&mut ());
    }
    // The experiment's own measure of the same run, for comparison.
    let mut sim = Simulation::new(&s)?;
    set_tasks(&mut sim, &goals);
    println!("{:?}", run_release(&mut sim, &goals, &passage));
    Ok(())
}
