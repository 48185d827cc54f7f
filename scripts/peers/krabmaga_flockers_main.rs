//! A headless timing harness for krABMaga's flockers (krABMaga/examples `flockers/`), put in place
//! of its `src/main.rs` by `scripts/flocking-peers.sh`: the birds of the example's own model
//! (`src/model/`, unchanged) at 0.1 per unit², 200 steps, one thread; the state and its schedule
//! built outside the clock, the clock over the steps, as `simulate_old!` times them.
//!
//! Usage: `flockers BIRDS [RUNS]`. Prints `krabmaga BIRDS MEDIAN_SECONDS BIRD_STEPS_PER_SECOND`.

use krabmaga::engine::schedule::Schedule;
use krabmaga::engine::state::State;

use crate::model::state::Flocker;

mod model;

pub static COHESION: f32 = 0.8;
pub static AVOIDANCE: f32 = 1.0;
pub static RANDOMNESS: f32 = 1.1;
pub static CONSISTENCY: f32 = 0.7;
pub static MOMENTUM: f32 = 1.0;
pub static JUMP: f32 = 0.7;
pub static DISCRETIZATION: f32 = 10.0 / 1.5;
pub static TOROIDAL: bool = true;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let birds: u32 = args.first().and_then(|a| a.parse().ok()).unwrap_or(1000);
    let runs: usize = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(5).max(1);
    let steps = 200u64;
    let side = (birds as f32 / 0.1).sqrt();
    let mut times = Vec::with_capacity(runs);
    for _ in 0..runs {
        let mut state = Flocker::new((side, side), birds);
        let mut schedule = Schedule::new();
        state.init(&mut schedule);
        let t = std::time::Instant::now();
        for _ in 0..steps {
            schedule.step(&mut state);
        }
        times.push(t.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    println!("krabmaga {birds} {median:.6} {:.0}", birds as f64 * steps as f64 / median);
}
