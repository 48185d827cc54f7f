//! A robot lost mid-run in lock-step: ten robot processes, one killed (`Child::kill`) once the
//! world has sent it the perception of step 100. The world stops waiting for it after
//! `--lost-after`, holds it still, stops telling it its perception, plays every step, exits 0
//! and names it, with the step it was lost at, in its summary. And a robot that says ready but
//! never signals nor commands (played by the test): the robots waiting for its signal are told
//! to stop waiting, and it alone is lost; when it comes back, it is ignored.

mod common;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::channel;
use std::thread;
use std::time::{Duration, Instant};

use altruist_sim::step::remote::RemoteRobot;
use altruist_sim::{Extractor, ExtractorState, Simulation, builtin_raster};
use altruist_swarm::keys::Keys;
use altruist_swarm::run::still;
use altruist_swarm::scenario;
use altruist_swarm::schema::{Message, WireScratch, decode, encode, map_command, map_report};
use common::{Run, drain, summary, until_step};
use zenoh::Wait;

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
    children.expect_success(Some(victim));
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

#[test]
fn a_robot_silent_after_its_ready_is_lost_alone() {
    let (robots, steps, silent) = (10u32, 30u64, 9u32);
    // At step 0 some robot hears the silent one's cell: it waits for a signal that never comes.
    let scenario = scenario("extractor", robots, 3).expect("scenario");
    let (reports, _) = Simulation::new(&scenario).expect("sim").begin_remote_step().expect("step 0");
    let raster = builtin_raster(&scenario.world.map).expect("map").expect("a built-in map");
    let cells = RemoteRobot::new(&scenario, raster, Extractor::new(&scenario)).expect("robot");
    let position_of = |id: u32| reports.iter().find(|r| r.robot_id == id).expect("a report").position;
    let waiting = (0..robots)
        .filter(|&id| id != silent && cells.cells_heard(position_of(id)).contains(&cells.cell_of(position_of(silent))))
        .count();
    assert!(waiting > 0, "no robot hears robot {silent} at step 0");

    let run = Run::new("silent", robots, &[]);
    let started = Instant::now();
    let world = run.world(&["--steps", &steps.to_string(), "--lost-after", "1"]);
    let mut children = run.robot_processes(0..silent);
    // The silent robot: hello, then ready for every perception; no signal, no command.
    let session = run.client();
    let keys = Keys::new(&run.swarm);
    let (tx, rx) = channel();
    let listen = |key: String| {
        let tx = tx.clone();
        session
            .declare_subscriber(key)
            .callback(move |sample| {
                let _ = tx.send(sample.payload().to_bytes().into_owned());
            })
            .wait()
            .expect("a subscriber")
    };
    let _subscribers = [listen(keys.perception(silent)), listen(keys.go())];
    let done = Arc::new(AtomicBool::new(false));
    // Once lost (from step 1 on), it comes back: ready and a command for every step it sees go.
    let silent_robot = {
        let (done, keys, session) = (done.clone(), keys.clone(), session.clone());
        thread::spawn(move || {
            let (mut readies, mut last_report) = (0u32, None);
            let put = |key: String, m: Message| session.put(key, encode(&m)).wait().expect("put");
            while !done.load(Ordering::Relaxed) {
                match rx.recv_timeout(Duration::from_millis(200)).map(|bytes| decode(&bytes)) {
                    Ok(Ok(Message::Perception { report, .. })) => {
                        put(keys.ready(silent), Message::Ready { step: report.step, robot_id: silent });
                        readies += 1;
                        last_report = Some(map_report(&report, ExtractorState::from));
                    }
                    Ok(Ok(Message::Go { step })) if step > 0 => {
                        let Some(report) = last_report else { continue };
                        put(keys.ready(silent), Message::Ready { step, robot_id: silent });
                        let mut command = map_command(&still(&report), WireScratch::from);
                        command.step = step;
                        put(keys.command(silent), Message::Command(command));
                    }
                    Err(_) if last_report.is_none() => put(keys.ready(silent), Message::Hello { robot_id: silent }),
                    _ => {}
                }
            }
            readies
        })
    };

    let out = world.wait_with_output().expect("world ends");
    done.store(true, Ordering::Relaxed);
    let readies = silent_robot.join().expect("the silent robot");
    let elapsed = started.elapsed();
    let summary = summary(&out);
    children.expect_success(None);
    assert_eq!(summary["steps"], steps, "{summary}");
    assert_eq!(summary["lost"], 1, "{summary}");
    assert_eq!(summary["lost_robots"][0]["robot_id"], silent, "{summary}");
    assert_eq!(summary["lost_robots"][0]["step"], 0, "{summary}");
    // It was perceived at step 0 only (perhaps twice: the world told it, too, to stop waiting).
    assert!((1..=2).contains(&readies), "{readies} readies");
    // Back from step 1 on, it was ignored: its readies and commands are stale, never used.
    assert_eq!(summary["on_time"].as_u64(), Some((robots as u64 - 1) * steps), "{summary}");
    assert!(summary["stale"].as_u64().is_some_and(|s| s >= 2 * (steps - 2)), "{summary}");
    eprintln!("{waiting} robots waited for the silent one; {steps} steps in {elapsed:?}: {summary}");
}
