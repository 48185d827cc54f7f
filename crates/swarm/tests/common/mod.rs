//! What the swarm's process tests share: free loopback ports, the world and robot processes of
//! the real binary, and a client session that watches the perceptions the world sends.

#![allow(dead_code)]

use std::net::TcpListener;
use std::process::{Child, Command, Output, Stdio};
use std::sync::mpsc::{Receiver, channel};
use std::time::{Duration, Instant};

use altruist_sim::model::Vec2;
use altruist_swarm::schema::{Message, decode};
use zenoh::Wait;

pub const BIN: &str = env!("CARGO_BIN_EXE_altruist-swarm");

/// How long a test's client session keeps trying to reach the world.
pub const WAIT: Duration = Duration::from_secs(30);

/// A loopback port nothing listens on now.
pub fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0").expect("bind").local_addr().expect("addr").port()
}

/// Child processes, killed and reaped when dropped (a failed assertion leaves none behind).
pub struct Killed(pub Vec<Child>);
impl Killed {
    /// Waits for every child, child `k` being robot `k`: each must have exited 0 but `killed`'s.
    pub fn expect_success(&mut self, killed: Option<u32>) {
        for (robot_id, c) in self.0.iter_mut().enumerate() {
            let status = c.wait().expect("robot ends");
            if Some(robot_id as u32) != killed {
                assert!(status.success(), "robot {robot_id} failed: {status}");
            }
        }
    }
}
impl Drop for Killed {
    fn drop(&mut self) {
        for c in &mut self.0 {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// A run on loopback: its swarm name, its endpoint and the flags every process is given.
pub struct Run {
    pub swarm: String,
    pub endpoint: String,
    pub robots: u32,
    /// Flags given to the world and to every robot (e.g. the clock).
    pub shared: Vec<String>,
}

impl Run {
    pub fn new(name: &str, robots: u32, shared: &[&str]) -> Run {
        Run {
            swarm: format!("{name}{}", std::process::id()),
            endpoint: format!("tcp/127.0.0.1:{}", free_port()),
            robots,
            shared: shared.iter().map(|s| s.to_string()).collect(),
        }
    }

    fn common(&self) -> Vec<String> {
        let robots = self.robots.to_string();
        let fixed = ["--swarm", &self.swarm, "--scenario", "extractor", "--robots", &robots, "--seed", "3"];
        fixed
            .iter()
            .map(|s| s.to_string())
            .chain(["--endpoints", &self.endpoint, "--timeout", "60"].iter().map(|s| s.to_string()))
            .chain(self.shared.iter().cloned())
            .collect()
    }

    /// Starts the world with `args`. Robots and client sessions keep trying to reach it (for
    /// `--timeout` and [`WAIT`]), so nothing waits here.
    pub fn world(&self, args: &[&str]) -> Child {
        Command::new(BIN)
            .arg("world")
            .args(self.common())
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("world starts")
    }

    /// Starts one robot process per robot, `robot_id` its index in the list.
    pub fn robots(&self) -> Killed {
        self.robot_processes(0..self.robots)
    }

    /// Starts one robot process for each of `robot_ids`, in that order.
    pub fn robot_processes(&self, robot_ids: impl IntoIterator<Item = u32>) -> Killed {
        let mut children = Killed(Vec::new());
        for robot_id in robot_ids {
            let robot = Command::new(BIN)
                .arg("robot")
                .args(self.common())
                .args(["--ids", &robot_id.to_string()])
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .expect("robot starts");
            children.0.push(robot);
        }
        children
    }

    /// A client session of the world's (no scouting), once it has reached the world.
    pub fn client(&self) -> zenoh::Session {
        altruist_swarm::net::open(altruist_swarm::net::Role::Robot, std::slice::from_ref(&self.endpoint), WAIT)
            .expect("a client session")
    }

    /// A client session and what it hears of the perceptions under `pattern` (`3` or `*`): each
    /// one's robot, step and position.
    pub fn watch_perceptions(&self, pattern: &str) -> (Watch, Receiver<Seen>) {
        let session = self.client();
        let (tx, rx) = channel();
        let subscriber = session
            .declare_subscriber(format!("altruist/{}/perception/{pattern}", self.swarm))
            .callback(move |sample| {
                if let Ok(Message::Perception { report, .. }) = decode(&sample.payload().to_bytes()) {
                    let (robot_id, step, position) = (report.robot_id, report.step, report.position);
                    let _ = tx.send(Seen { robot_id, step, position, at: Instant::now() });
                }
            })
            .wait()
            .expect("a subscriber");
        (Watch { _subscriber: subscriber, _session: session }, rx)
    }
}

/// A watching session, kept open while held.
pub struct Watch {
    _subscriber: zenoh::pubsub::Subscriber<()>,
    _session: zenoh::Session,
}

/// A perception the test saw go by.
#[derive(Clone, Copy, Debug)]
pub struct Seen {
    pub robot_id: u32,
    pub step: u64,
    pub position: Vec2,
    /// When the test received it.
    pub at: Instant,
}

/// Receives perceptions until one of `robot_id` for step `step` or later; returns it and every
/// one before it.
pub fn until_step(rx: &Receiver<Seen>, robot_id: u32, step: u64, within: Duration) -> (Seen, Vec<Seen>) {
    let deadline = Instant::now() + within;
    let mut seen = Vec::new();
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        let s = rx.recv_timeout(left).unwrap_or_else(|_| panic!("no perception of robot {robot_id} at step {step}"));
        seen.push(s);
        if s.robot_id == robot_id && s.step >= step {
            return (s, seen);
        }
    }
}

/// The world's summary, once it exited 0.
pub fn summary(out: &Output) -> serde_json::Value {
    assert!(out.status.success(), "world: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("the world prints JSON")
}

/// Every perception still coming, until none has for 200 ms.
pub fn drain(rx: &Receiver<Seen>) -> Vec<Seen> {
    std::iter::from_fn(|| rx.recv_timeout(Duration::from_millis(200)).ok()).collect()
}
