//! `altruist serve --zenoh ENDPOINT`: the live table of a run of robots as processes. A world and
//! its robots play over Zenoh on loopback (lock-step, on threads of this test through
//! `altruist_swarm::run`), the command line watches them (started before the world, which it
//! waits for), and `GET /live.json` gives every robot, steps that advance, ages never negative,
//! and at the end the last step's signals: the in-process run's robots at that step, to the bit.
//! Bad input is one line and exit code 2.

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{TcpListener, TcpStream};
use std::process::{Child, Command, Stdio};
use std::thread;
use std::time::{Duration, Instant};

use altruist_swarm::run::{Clock, Options, run_robots, run_world};
use altruist_swarm::{in_process, scenario};
use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_altruist");

struct Killed(Child);
impl Drop for Killed {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0").expect("bind").local_addr().expect("addr").port()
}

/// `GET path` on `authority` (`host:port`): the status line and the body.
fn get(authority: &str, path: &str) -> (String, String) {
    let mut s = TcpStream::connect(authority).expect("the viewer answers");
    s.set_read_timeout(Some(Duration::from_secs(10))).expect("timeout");
    write!(s, "GET {path} HTTP/1.1\r\nHost: {authority}\r\nConnection: close\r\n\r\n").expect("request");
    let mut text = String::new();
    s.read_to_string(&mut text).expect("response");
    let (head, body) = text.split_once("\r\n\r\n").expect("a header and a body");
    (head.lines().next().unwrap_or_default().to_string(), body.to_string())
}

fn table(authority: &str) -> Value {
    let (status, body) = get(authority, "/live.json");
    assert!(status.contains("200"), "{status}: {body}");
    serde_json::from_str(&body).expect("live.json is JSON")
}

#[test]
fn serve_zenoh_shows_every_robots_last_signal_as_the_run_published_it() {
    let (robots, steps) = (6u32, 100u64);
    let zport = free_port();
    let endpoint = format!("tcp/127.0.0.1:{zport}");
    let swarm = format!("serve{}", std::process::id());
    let options = Options {
        swarm: swarm.clone(),
        scenario: scenario("extractor", robots, 11).expect("scenario"),
        endpoints: vec![endpoint.clone()],
        timeout: Duration::from_secs(60),
        lost_after: Duration::from_secs(60),
        clock: Clock::LockStep,
    };
    let started = Instant::now();
    // The viewer starts before the world and keeps trying to reach it (`--wait`).
    let mut serve = Killed(
        Command::new(BIN)
            .args(["serve", "--zenoh", &endpoint, "--swarm", &swarm, "--port", "0", "--wait", "60"])
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .expect("serve starts"),
    );
    thread::sleep(Duration::from_millis(300));
    let world = {
        let o = options.clone();
        thread::spawn(move || run_world(&o, steps))
    };
    let mut line = String::new();
    BufReader::new(serve.0.stdout.take().expect("stdout")).read_line(&mut line).expect("serve prints its address");
    let url = line.split_whitespace().find(|w| w.starts_with("http://")).expect("a URL").to_string();
    let authority = url.trim_start_matches("http://").trim_end_matches('/').to_string();
    assert!(line.contains(&format!("swarm `{swarm}`")), "{line}");
    let (status, page) = get(&authority, "/");
    assert!(status.contains("200") && page.contains("live.js"), "{status}: {page}");
    let (status, script) = get(&authority, "/live.js");
    assert!(status.contains("200") && script.contains("live.json"), "{status}");
    let before = table(&authority);
    assert_eq!(before["newest_step"], Value::Null, "{before}");
    assert_eq!(before["robots"].as_array().map(Vec::len), Some(0));

    // The robots, in two "processes" of three.
    let crews: Vec<_> = [vec![0, 1, 2], vec![3, 4, 5]]
        .into_iter()
        .map(|ids| {
            let o = options.clone();
            thread::spawn(move || run_robots(&o, &ids))
        })
        .collect();
    let mut newest = Vec::new();
    while !world.is_finished() {
        let t = table(&authority);
        if let Some(n) = t["newest_step"].as_u64() {
            newest.push(n);
        }
        for r in t["robots"].as_array().expect("robots") {
            assert!(r["age_seconds"].as_f64().is_some_and(|a| a >= 0.0), "{r}");
            assert_eq!(
                t["newest_step"].as_u64().map(|n| n - r["step"].as_u64().expect("step")),
                r["age_steps"].as_u64()
            );
        }
        thread::sleep(Duration::from_millis(30));
    }
    let summary = world.join().expect("world thread").expect("the world's run");
    for crew in crews {
        crew.join().expect("robot thread").expect("the robots' run");
    }
    assert_eq!(summary.steps, steps);
    let deadline = Instant::now() + Duration::from_secs(10);
    let last = loop {
        let t = table(&authority);
        let rows = t["robots"].as_array().cloned().unwrap_or_default();
        if rows.len() == robots as usize && rows.iter().all(|r| r["step"] == steps - 1) {
            break t;
        }
        assert!(Instant::now() < deadline, "the viewer never showed the last step: {t}");
        thread::sleep(Duration::from_millis(20));
    };
    let elapsed = started.elapsed();

    newest.dedup();
    assert!(newest.windows(2).all(|w| w[0] < w[1]), "the newest step went back: {newest:?}");
    assert!(newest.len() >= 3, "the steps did not advance while watched: {newest:?}");
    assert_eq!(last["newest_step"], steps - 1);
    assert_eq!(last["malformed"], 0);
    assert_eq!(last["signals"], robots as u64 * steps);
    assert_eq!(last["source"], format!("{swarm} @ {endpoint}"));
    assert_eq!(last["world"], serde_json::json!([160.0, 100.0]), "the extractor's world");
    let alone = in_process(&options.scenario, steps - 1).expect("runs").frame();
    let f = |v: &Value| v.as_f64().expect("a number") as f32;
    for (row, want) in last["robots"].as_array().expect("robots").iter().zip(&alone.robots) {
        assert_eq!(row["robot_id"], want.robot_id);
        assert_eq!(
            (f(&row["x"]).to_bits(), f(&row["y"]).to_bits()),
            (want.position.x.to_bits(), want.position.y.to_bits())
        );
        assert_eq!(f(&row["intensity"]).to_bits(), want.signal.intensity.to_bits(), "{row}");
        assert_eq!(row["emitting"], want.emitting, "{row}");
        assert_eq!(row["age_steps"], 0);
    }
    eprintln!("{robots} robots, {steps} steps served live in {elapsed:?}");
}

#[test]
fn serve_zenoh_refuses_bad_input_in_one_line() {
    for args in [
        &["serve", "--zenoh", "quic/127.0.0.1:7447", "--port", "0"][..],
        &["serve", "--zenoh", "tcp/127.0.0.1:7447", "--swarm", "a/b", "--port", "0"][..],
    ] {
        let out = Command::new(BIN).args(args).output().expect("runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
    // Nothing listens there: a failure to connect, not bad input; once (`--wait 0`), or after
    // trying for the wait.
    let endpoint = format!("tcp/127.0.0.1:{}", free_port());
    for wait in [0u64, 1] {
        let tried = Instant::now();
        let out = Command::new(BIN)
            .args(["serve", "--zenoh", &endpoint, "--port", "0", "--wait", &wait.to_string()])
            .output()
            .expect("runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
        assert!(stderr.contains(&format!("cannot watch swarm `swarm` at {endpoint} (tried for {wait}s)")), "{stderr}");
        assert!(tried.elapsed() >= Duration::from_secs(wait), "gave up before --wait {wait}");
    }
}
