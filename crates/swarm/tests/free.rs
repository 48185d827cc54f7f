//! The free-running clock: ten robot processes, the world at 50 steps a second for 150 steps
//! (3 s). The world keeps its rate, the robots' commands are used and move them, and a robot
//! killed mid-run has its last command kept until, `--lost-after` later, it is lost.

mod common;

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use common::{Run, Seen, drain, summary, until_step};

#[test]
fn ten_robots_on_a_free_clock_move_and_a_killed_one_is_kept_then_lost() {
    let (robots, steps, rate, victim, kill_at, lost_after) = (10u32, 150u64, 50.0, 7u32, 40u64, 1.0);
    let run = Run::new("free", robots, &["--clock", "free", "--rate", "50"]);
    let started = Instant::now();
    let world = run.world(&["--steps", &steps.to_string(), "--lost-after", &lost_after.to_string()]);
    let (_watch, perceptions) = run.watch_perceptions("*");
    let mut children = run.robots();

    let (seen, mut all) = until_step(&perceptions, victim, kill_at, Duration::from_secs(90));
    children.0[victim as usize].kill().expect("the robot is killed");

    let out = world.wait_with_output().expect("world ends");
    let elapsed = started.elapsed();
    let summary = summary(&out);
    children.expect_success(Some(victim));
    all.extend(drain(&perceptions));

    assert_eq!(summary["steps"], steps, "{summary}");
    assert_eq!(summary["clock"], "free");
    // The killed robot is lost, after its kill, and told nothing more.
    assert_eq!(summary["lost"], 1, "{summary}");
    assert_eq!(summary["lost_robots"][0]["robot_id"], victim, "{summary}");
    let lost_at = summary["lost_robots"][0]["step"].as_u64().expect("a step");
    assert!(lost_at > seen.step && lost_at < steps, "lost at {lost_at}, killed after step {}", seen.step);
    let victim_last = all.iter().filter(|s| s.robot_id == victim).map(|s| s.step).max();
    assert_eq!(victim_last, Some(lost_at), "{summary}");

    // Each robot-step is one of: a new command (on time or late), a kept one, or a lost robot's.
    let count = |k: &str| summary[k].as_u64().unwrap_or_else(|| panic!("{k} in {summary}"));
    let (on_time, late, kept) = (count("on_time"), count("late"), count("kept"));
    assert_eq!(on_time + late + kept + (steps - lost_at), robots as u64 * steps, "{summary}");
    // The robots' commands drive the run: most robot-steps have a new one.
    assert!(on_time + late > kept && on_time + late >= robots as u64 * steps / 2, "{summary}");
    // The victim's last command was kept from its kill until it was lost, a second later.
    assert!(lost_at - seen.step >= 10 && kept >= lost_at - seen.step - 3, "{summary}, killed after {}", seen.step);

    // The robots moved (the victim too, before its kill).
    let robots_moved = moved(&all);
    assert!(robots_moved >= robots as usize - 1, "{robots_moved} robots moved: {summary}");
    // The world keeps its rate: no faster than 50 steps a second, from step 0 to the last.
    let at = |step: u64| all.iter().filter(|s| s.step == step).map(|s| s.at).min().expect("seen");
    let ticking = at(steps - 1).duration_since(at(0)).as_secs_f64();
    assert!(ticking >= 0.95 * (steps - 1) as f64 / rate, "steps 0 to {} in {ticking} s at {rate} Hz", steps - 1);
    eprintln!("{robots} robots, {steps} steps at {rate} Hz in {elapsed:?}: {summary}");
}

/// How many robots' first and last perceived positions are more than a radius apart.
fn moved(all: &[Seen]) -> usize {
    let mut ends: BTreeMap<u32, (Seen, Seen)> = BTreeMap::new();
    for &s in all {
        let e = ends.entry(s.robot_id).or_insert((s, s));
        if s.step < e.0.step {
            e.0 = s;
        }
        if s.step > e.1.step {
            e.1 = s;
        }
    }
    ends.values().filter(|(a, b)| a.position.distance(b.position) > 0.45).count()
}

#[test]
fn a_rate_or_a_lost_after_that_is_not_a_positive_time_ends_with_exit_code_2() {
    for args in [
        &["world", "--clock", "free", "--rate", "0"][..],
        &["robot", "--clock", "free", "--rate", "inf", "--ids", "0"][..],
        &["world", "--lost-after", "0"][..],
        &["world", "--lost-after=-1"][..],
    ] {
        let out = std::process::Command::new(common::BIN).args(args).output().expect("runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.starts_with("altruist-swarm: bad --"), "{stderr}");
    }
}
