//! A robot lost mid-run in lock-step: ten robot processes, one killed (`Child::kill`) once the
//! world has sent it the perception of step 100. The world stops waiting for it after
//! `--lost-after`, holds it still, stops telling it its perception, plays every step, exits 0
//! and names it, with the step it was lost at, in its summary.

mod common;

use std::time::{Duration, Instant};

use common::{Run, drain, summary, until_step};

#[test]
fn a_robot_process_killed_mid_run_is_lost_and_the_world_plays_every_step() {
    let (robots, steps, victim, kill_at) = (10u32, 250u64, 4u32, 100u64);
    let run = Run::new("lost", robots, &[]);
    let started = Instant::now();
    let world = run.world(&["--steps", &steps.to_string(), "--lost-after", "1"]);
    let (_watch, perceptions) = run.watch_perceptions(&victim.to_string());
    let mut children = run.robots();

    let (seen, _) = until_step(&perceptions, victim, kill_at, Duration::from_secs(90));
    children.0[victim as usize].kill().expect("the robot is killed");
    let killed_at = started.elapsed();

    let out = world.wait_with_output().expect("world ends");
    let elapsed = started.elapsed();
    let summary = summary(&out);
    for (robot_id, c) in children.0.iter_mut().enumerate() {
        let status = c.wait().expect("robot ends");
        if robot_id as u32 != victim {
            assert!(status.success(), "robot {robot_id} failed: {status}");
        }
    }
    // The last perception the world sent the victim is that of the step it was lost at.
    let last_perceived = drain(&perceptions).iter().map(|s| s.step).max().unwrap_or(seen.step).max(seen.step);

    assert_eq!(summary["steps"], steps, "{summary}");
    assert_eq!(summary["clock"], "lock-step");
    assert_eq!(summary["lost"], 1, "{summary}");
    assert_eq!(summary["lost_robots"][0]["robot_id"], victim, "{summary}");
    let lost_at = summary["lost_robots"][0]["step"].as_u64().expect("a step");
    assert!((seen.step..steps).contains(&lost_at), "lost at {lost_at}, killed after step {}", seen.step);
    assert_eq!(last_perceived, lost_at, "{summary}");
    // Every robot-step but the lost robot's from its loss on used the robot's own command.
    assert_eq!(summary["on_time"].as_u64(), Some(robots as u64 * steps - (steps - lost_at)), "{summary}");
    assert_eq!(summary["late"], 0);
    assert_eq!(summary["kept"], 0);
    eprintln!("{robots} robots, {steps} steps, killed at {killed_at:?}, done in {elapsed:?}: {summary}");
}
