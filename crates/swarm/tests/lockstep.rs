//! Lock-step over a real Zenoh network on loopback: a world process and robot processes (each its
//! own OS process, talking only through Zenoh on explicit loopback endpoints, no scouting) give
//! the in-process run of the same scenario and seed to the bit; garbage published on the world's
//! and the robots' keys mid-run is counted and dropped, and the run goes on.

use std::process::Command;
use std::thread;
use std::time::{Duration, Instant};

use altruist_swarm::keys::Keys;
use altruist_swarm::{frame_hash, in_process, scenario};
use zenoh::Wait;

mod common;
use common::{BIN, Run, summary};

#[test]
fn thirty_robot_processes_in_lock_step_give_the_in_process_run_to_the_bit() {
    let (robots, steps) = (30u32, 500u64);
    let run = Run::new("lockstep", robots, &[]);
    let started = Instant::now();
    // The robots start before the world: each keeps trying to reach it (for `--timeout`).
    let mut children = run.robots();
    thread::sleep(Duration::from_millis(300));
    let world = run.world(&["--steps", &steps.to_string()]);
    // Garbage on a command key and on a signal key, every 20 ms until the world is done.
    let keys = Keys::new(&run.swarm);
    let session = run.client();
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
