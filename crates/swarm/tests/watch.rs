//! The watcher over a real run: a world process and robot processes in lock-step on loopback, and
//! a [`Watcher`] subscribed to every signal. Its table holds every robot, its steps advance while
//! the run goes, ages are never negative, garbage on a signal key is counted, and the last step's
//! signals are the in-process run's robots at that step, to the bit (lock-step is the in-process
//! run), under the keys of their cells.

use std::process::{Command, Stdio};
use std::thread;
use std::time::{Duration, Instant};

use altruist_sim::step::remote::RemoteRobot;
use altruist_sim::{Extractor, builtin_raster};
use altruist_swarm::keys::Keys;
use altruist_swarm::watch::Watcher;
use altruist_swarm::{in_process, scenario};
use zenoh::Wait;

mod common;
use common::{BIN, Killed, WAIT, free_port};

fn process_args(swarm: &str, robots: u32, endpoint: &str) -> Vec<String> {
    let robots = robots.to_string();
    ["--swarm", swarm, "--robots", &robots, "--seed", "5", "--endpoints", endpoint, "--timeout", "60"]
        .iter()
        .map(|s| s.to_string())
        .collect()
}

#[test]
fn the_watcher_keeps_every_robots_last_signal_as_the_run_published_it() {
    let (robots, steps) = (8u32, 120u64);
    let port = free_port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let swarm = format!("watch{}", std::process::id());
    let started = Instant::now();
    let mut children = Killed(Vec::new());
    let world = Command::new(BIN)
        .arg("world")
        .args(process_args(&swarm, robots, &endpoint))
        .args(["--steps", &steps.to_string()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("world starts");
    // Subscribed before any robot connects (it keeps trying until the world listens): it hears
    // the run from step 0.
    let watcher = Watcher::open(std::slice::from_ref(&endpoint), &swarm, WAIT).expect("the watcher connects");
    assert_eq!(watcher.snapshot().newest_step, None);
    for id in 0..robots {
        let robot = Command::new(BIN)
            .arg("robot")
            .args(process_args(&swarm, robots, &endpoint))
            .args(["--ids", &id.to_string()])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("robot starts");
        children.0.push(robot);
    }
    // Garbage on a signal key, which the watcher subscribes to as well.
    let keys = Keys::new(&swarm);
    let noise = altruist_swarm::net::open(altruist_swarm::net::Role::Robot, std::slice::from_ref(&endpoint), WAIT)
        .expect("a client session");
    for _ in 0..5 {
        noise.put(keys.signal((0, 0), 999), b"not a signal".to_vec()).wait().expect("put");
    }
    // Watch while it runs: the newest step never goes back, and it moves.
    let mut newest_seen = Vec::new();
    let mut world = Some(world);
    let mut out = None;
    while out.is_none() {
        let snap = watcher.snapshot();
        if let Some(n) = snap.newest_step {
            newest_seen.push(n);
        }
        for r in &snap.robots {
            assert!(r.age_seconds >= 0.0, "{r:?}");
            assert_eq!(snap.newest_step.map(|n| n - r.step), Some(r.age_steps), "{r:?}");
        }
        let w = world.as_mut().expect("world");
        if w.try_wait().expect("world status").is_some() {
            out = Some(world.take().expect("world").wait_with_output().expect("world ends"));
        } else {
            thread::sleep(Duration::from_millis(25));
        }
    }
    let out = out.expect("world output");
    assert!(out.status.success(), "world: {}", String::from_utf8_lossy(&out.stderr));
    for c in &mut children.0 {
        assert!(c.wait().expect("robot ends").success());
    }
    // The last signals are out before the world's last step ends; give the watcher's link a moment.
    let deadline = Instant::now() + Duration::from_secs(10);
    let snap = loop {
        let snap = watcher.snapshot();
        if snap.robots.len() == robots as usize && snap.robots.iter().all(|r| r.step == steps - 1) {
            break snap;
        }
        assert!(Instant::now() < deadline, "the watcher never heard the last step: {snap:?}");
        thread::sleep(Duration::from_millis(20));
    };
    let elapsed = started.elapsed();
    watcher.close().expect("closes");

    assert!(newest_seen.windows(2).all(|w| w[0] <= w[1]), "the newest step went back");
    let distinct = {
        let mut d = newest_seen.clone();
        d.dedup();
        d.len()
    };
    assert!(distinct >= 3, "the steps did not advance while watched: {newest_seen:?}");
    assert_eq!(snap.newest_step, Some(steps - 1));
    assert_eq!(snap.malformed, 5, "{snap:?}");
    assert_eq!(snap.signals, robots as u64 * steps, "every signal of every step, once");

    // The signals of step `steps - 1` carry the robots at its start: the in-process run after
    // `steps - 1` steps.
    let sc = scenario("extractor", robots, 5).expect("scenario");
    let alone = in_process(&sc, steps - 1).expect("runs").frame();
    let raster = builtin_raster(&sc.world.map).expect("map").expect("a built-in map");
    let cells = RemoteRobot::new(&sc, raster, Extractor::new(&sc)).expect("a remote robot");
    let ids: Vec<u32> = snap.robots.iter().map(|r| r.robot_id).collect();
    assert_eq!(ids, (0..robots).collect::<Vec<_>>());
    for (row, want) in snap.robots.iter().zip(&alone.robots) {
        assert_eq!(row.robot_id, want.robot_id);
        assert_eq!(
            (row.x.to_bits(), row.y.to_bits()),
            (want.position.x.to_bits(), want.position.y.to_bits()),
            "{row:?}"
        );
        assert_eq!(row.intensity.to_bits(), want.signal.intensity.to_bits(), "{row:?}");
        assert_eq!(row.variation.to_bits(), want.signal.variation.to_bits(), "{row:?}");
        assert_eq!(row.sign.to_bits(), want.signal.sign.to_bits(), "{row:?}");
        assert_eq!(row.emitting, want.emitting, "{row:?}");
        let (cx, cy) = cells.cell_of(want.position);
        assert_eq!(row.cell, [cx, cy], "{row:?}");
        assert_eq!(row.age_steps, 0);
    }
    eprintln!("{robots} robots, {steps} steps watched in {elapsed:?}: {} snapshots", newest_seen.len());
}
