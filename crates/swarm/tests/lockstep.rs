//! Lock-step over a real Zenoh network on loopback: a world process and robot processes (each its
//! own OS process, talking only through Zenoh on explicit loopback endpoints, no scouting) give
//! the in-process run of the same scenario and seed to the bit; garbage published on the world's
//! and the robots' keys mid-run is counted and dropped, and the run goes on.

use std::process::{Command, Stdio};
use std::thread;
use std::time::{Duration, Instant};

use altruist_swarm::keys::Keys;
use altruist_swarm::{frame_hash, in_process, scenario};
use zenoh::Wait;

mod common;
use common::{BIN, Killed, WAIT, free_port, summary};

fn process_args(swarm: &str, robots: u32, endpoint: &str) -> Vec<String> {
    ["--swarm", swarm, "--scenario", "extractor", "--robots", &robots.to_string(), "--seed", "3"]
        .iter()
        .map(|s| s.to_string())
        .chain(["--endpoints".to_string(), endpoint.to_string(), "--timeout".to_string(), "60".to_string()])
        .collect()
}

#[test]
fn thirty_robot_processes_in_lock_step_give_the_in_process_run_to_the_bit() {
    let (robots, steps) = (30u32, 500u64);
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    let swarm = format!("lockstep{}", std::process::id());
    let started = Instant::now();
    // The robots start before the world: each keeps trying to reach it (for `--timeout`).
    let mut children = Killed(Vec::new());
    for id in 0..robots {
        let robot = Command::new(BIN)
            .arg("robot")
            .args(process_args(&swarm, robots, &endpoint))
            .args(["--ids", &id.to_string()])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("robot starts");
        children.0.push(robot);
    }
    thread::sleep(Duration::from_millis(300));
    let world = Command::new(BIN)
        .arg("world")
        .args(process_args(&swarm, robots, &endpoint))
        .args(["--steps", &steps.to_string()])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("world starts");
    // Garbage on a command key and on a signal key, every 20 ms until the world is done.
    let keys = Keys::new(&swarm);
    let config = altruist_swarm::net::config(altruist_swarm::net::Role::Robot, std::slice::from_ref(&endpoint), WAIT)
        .expect("config");
    let session = zenoh::open(config).wait().expect("a client session");
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    let noise = {
        let (stop, keys, session) = (stop.clone(), keys.clone(), session.clone());
        thread::spawn(move || {
            let mut sent = 0u32;
            while !stop.load(std::sync::atomic::Ordering::Relaxed) {
                session.put(keys.command(0), vec![0xff, 0x13, 0x37]).wait().expect("put");
                session.put(keys.signal((0, 0), 999), b"not a signal".to_vec()).wait().expect("put");
                sent += 1;
                thread::sleep(Duration::from_millis(20));
            }
            sent
        })
    };
    let out = world.wait_with_output().expect("world ends");
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let sent = noise.join().expect("noise");
    let elapsed = started.elapsed();
    children.expect_success(None);
    let summary = summary(&out);

    let alone = in_process(&scenario("extractor", robots, 3).expect("scenario"), steps).expect("runs");
    assert_eq!(summary["steps"], steps);
    assert_eq!(summary["frame_hash"], format!("{:016x}", frame_hash(&alone.frame())), "{summary}");
    assert_eq!(summary["delivered"].as_f64(), Some(alone.metrics().delivered));
    // The garbage reached the world and was counted, never taken for a command.
    assert!(summary["malformed"].as_u64().is_some_and(|m| m > 0), "{summary} after {sent} garbage puts");
    eprintln!("{robots} robot processes, {steps} steps in {elapsed:?}: {summary}");
}

#[test]
fn bad_input_ends_with_one_line_and_exit_code_2() {
    for args in [
        &["world", "--scenario", "no-such-scenario"][..],
        &["world", "--endpoints", "quic/127.0.0.1"][..],
        &["robot", "--robots", "4", "--ids", "9"][..],
        &["world", "--swarm", "a/b"][..],
    ] {
        let out = Command::new(BIN).args(args).output().expect("runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.starts_with("altruist-swarm: "), "{stderr}");
    }
}
