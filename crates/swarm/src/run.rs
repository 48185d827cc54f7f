//! The two processes' loops: [`run_world`] and [`run_robots`], lock-step.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::sync::mpsc::{Receiver, RecvTimeoutError, channel};
use std::time::{Duration, Instant};

use altruist_sim::step::remote::{Command, RemoteRobot, RobotReport, SignalReport};
use altruist_sim::{Extractor, ExtractorScratch, ExtractorState, Scenario, Simulation, builtin_raster};
use serde::Serialize;
use zenoh::Wait;
use zenoh::pubsub::Subscriber;

use crate::keys::Keys;
use crate::net::{Role, open};
use crate::schema::{Message, WireScratch, WireState, decode, encode, map_command, map_report};
use crate::{SwarmError, frame_hash};

/// How often a robot says hello again until the world answers.
const HELLO_EVERY: Duration = Duration::from_millis(200);

/// What both processes are given.
#[derive(Clone, Debug)]
pub struct Options {
    /// The swarm's name: the second chunk of every key.
    pub swarm: String,
    /// The scenario (both kinds of process build the same one).
    pub scenario: Scenario,
    /// Zenoh endpoints: the world listens on them, robots connect to them.
    pub endpoints: Vec<String>,
    /// The longest wait for one phase of a step, or for the robots to connect.
    pub timeout: Duration,
}

/// What the world reports at the end.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WorldSummary {
    /// Steps done.
    pub steps: u64,
    /// Robots.
    pub robots: u32,
    /// [`frame_hash`] of the last frame, as 16 hex digits.
    pub frame_hash: String,
    /// Material delivered to the base.
    pub delivered: f64,
    /// Messages that did not decode, dropped.
    pub malformed: u64,
    /// Messages of another step or phase, dropped.
    pub stale: u64,
}

/// What a robot process reports at the end.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RobotSummary {
    /// Steps decided (by each of its robots).
    pub steps: u64,
    /// Messages that did not decode, dropped.
    pub malformed: u64,
    /// Signals heard in all.
    pub heard: u64,
}

fn subscribe(
    session: &zenoh::Session,
    key: String,
    tx: &std::sync::mpsc::Sender<Vec<u8>>,
) -> Result<Subscriber<()>, SwarmError> {
    let tx = tx.clone();
    session
        .declare_subscriber(key)
        .callback(move |sample| {
            let _ = tx.send(sample.payload().to_bytes().into_owned());
        })
        .wait()
        .map_err(SwarmError::zenoh)
}

fn put(session: &zenoh::Session, key: String, message: &Message) -> Result<(), SwarmError> {
    session.put(key, encode(message)).wait().map_err(SwarmError::zenoh)
}

/// Receives the next message that decodes before `deadline` (`None` at the deadline); counts the
/// others in `malformed`.
fn next(rx: &Receiver<Vec<u8>>, deadline: Instant, malformed: &mut u64) -> Result<Option<Message>, SwarmError> {
    loop {
        let left = deadline.saturating_duration_since(Instant::now());
        match rx.recv_timeout(left) {
            Ok(bytes) => match decode(&bytes) {
                Ok(m) => return Ok(Some(m)),
                Err(_) => *malformed += 1,
            },
            Err(RecvTimeoutError::Timeout) => return Ok(None),
            Err(RecvTimeoutError::Disconnected) => return Err(SwarmError::Zenoh("the session closed".into())),
        }
    }
}

fn timeout(what: String, options: &Options) -> SwarmError {
    SwarmError::Timeout { what, seconds: options.timeout.as_secs() }
}

fn missing(wanted: u32, got: &BTreeSet<u32>) -> String {
    let missing: Vec<String> = (0..wanted).filter(|id| !got.contains(id)).take(8).map(|id| id.to_string()).collect();
    missing.join(", ")
}

/// The robots of the cells `cells_heard` of `me` give: the others whose cell is one of them.
fn in_heard_cells<'a>(
    robot: &RemoteRobot<Extractor>,
    me: &RobotReport<ExtractorState>,
    all: impl IntoIterator<Item = &'a SignalReport>,
) -> Vec<SignalReport> {
    let cells = robot.cells_heard(me.position);
    all.into_iter()
        .filter(|s| s.robot_id != me.robot_id && cells.contains(&robot.cell_of(s.position)))
        .copied()
        .collect()
}

/// The world: waits for every robot to say hello, then plays `steps` steps in lock-step.
pub fn run_world(options: &Options, steps: u64) -> Result<WorldSummary, SwarmError> {
    let scenario = &options.scenario;
    let n = scenario.robots.count;
    let mut sim = Simulation::new(scenario)?;
    let raster = builtin_raster(&scenario.world.map)?.ok_or(altruist_sim::SimError::MapNotLoaded)?;
    let cells = RemoteRobot::new(scenario, raster, Extractor::new(scenario))?;
    let session = open(Role::World, &options.endpoints)?;
    let keys = Keys::new(&options.swarm);
    let (tx, rx) = channel();
    let _ready = subscribe(&session, keys.all_ready(), &tx)?;
    let _commands = subscribe(&session, keys.all_commands(), &tx)?;
    let (mut malformed, mut stale) = (0u64, 0u64);

    let deadline = Instant::now() + options.timeout;
    let mut hello = BTreeSet::new();
    while hello.len() < n as usize {
        match next(&rx, deadline, &mut malformed)? {
            Some(Message::Hello { robot_id }) if robot_id < n => {
                hello.insert(robot_id);
            }
            Some(_) => stale += 1,
            None => return Err(timeout(format!("robots to connect (missing {})", missing(n, &hello)), options)),
        }
    }

    for _ in 0..steps {
        let (reports, mines) = sim.begin_remote_step()?;
        let step = reports.first().map_or(sim.step_count(), |r| r.step);
        let signals: Vec<SignalReport> = reports.iter().map(SignalReport::of).collect();
        for r in &reports {
            let me = map_report(r, |o| o);
            let expected = in_heard_cells(&cells, &me, &signals).len() as u32;
            let report = map_report(r, WireState::from);
            put(
                &session,
                keys.perception(r.robot_id),
                &Message::Perception { report, mines: mines.clone(), expected },
            )?;
        }
        let deadline = Instant::now() + options.timeout;
        let mut ready = BTreeSet::new();
        while ready.len() < n as usize {
            match next(&rx, deadline, &mut malformed)? {
                Some(Message::Ready { step: s, robot_id }) if s == step && robot_id < n => {
                    ready.insert(robot_id);
                }
                Some(_) => stale += 1,
                None => return Err(timeout(format!("step {step}'s ready (missing {})", missing(n, &ready)), options)),
            }
        }
        put(&session, keys.go(), &Message::Go { step })?;
        let mut commands: BTreeMap<u32, Command<ExtractorScratch>> = BTreeMap::new();
        while commands.len() < n as usize {
            match next(&rx, deadline + options.timeout, &mut malformed)? {
                Some(Message::Command(c)) if c.step == step && c.robot_id < n => {
                    commands.insert(c.robot_id, map_command(&c, ExtractorScratch::from));
                }
                Some(_) => stale += 1,
                None => {
                    let got = commands.keys().copied().collect();
                    return Err(timeout(format!("step {step}'s commands (missing {})", missing(n, &got)), options));
                }
            }
        }
        let commands: Vec<_> = commands.into_values().collect();
        sim.finish_remote_step(&commands, &mut ())?;
    }
    put(&session, keys.stop(), &Message::Stop)?;
    let frame = sim.frame();
    let summary = WorldSummary {
        steps: sim.step_count(),
        robots: n,
        frame_hash: format!("{:016x}", frame_hash(&frame)),
        delivered: sim.metrics().delivered,
        malformed,
        stale,
    };
    session.close().wait().map_err(SwarmError::zenoh)?;
    Ok(summary)
}

/// One robot of a process, between the messages of a step.
#[derive(Default)]
struct Pending {
    perception: Option<(RobotReport<ExtractorState>, Vec<f32>, u32)>,
    decided: Option<u64>,
}

/// A robot process: decides for the robots `ids` until the world says stop.
pub fn run_robots(options: &Options, ids: &[u32]) -> Result<RobotSummary, SwarmError> {
    let scenario = &options.scenario;
    let raster = builtin_raster(&scenario.world.map)?.ok_or(altruist_sim::SimError::MapNotLoaded)?;
    let mut robot = RemoteRobot::new(scenario, raster, Extractor::new(scenario))?;
    let session = open(Role::Robot, &options.endpoints)?;
    let keys = Keys::new(&options.swarm);
    let (tx, rx) = channel();
    let mut fixed = Vec::new();
    for &id in ids {
        fixed.push(subscribe(&session, keys.perception(id), &tx)?);
    }
    fixed.push(subscribe(&session, keys.go(), &tx)?);
    fixed.push(subscribe(&session, keys.stop(), &tx)?);
    let mut cell_subscribers: HashMap<(u32, u32), Subscriber<()>> = HashMap::new();
    for &id in ids {
        put(&session, keys.ready(id), &Message::Hello { robot_id: id })?;
    }
    let mut pending: BTreeMap<u32, Pending> = ids.iter().map(|&id| (id, Pending::default())).collect();
    let mut signals: BTreeMap<u64, Vec<SignalReport>> = BTreeMap::new();
    let mut go = None;
    let mut summary = RobotSummary { steps: 0, malformed: 0, heard: 0 };
    let mut last = Instant::now();
    let mut started = false;
    loop {
        let deadline = last + options.timeout;
        // Until the first perception, say hello again every 200 ms: the world may not have
        // subscribed yet when the first one left.
        let wake = if started { deadline } else { deadline.min(Instant::now() + HELLO_EVERY) };
        let Some(message) = next(&rx, wake, &mut summary.malformed)? else {
            if Instant::now() >= deadline {
                return Err(timeout("the world".into(), options));
            }
            for &id in ids {
                put(&session, keys.ready(id), &Message::Hello { robot_id: id })?;
            }
            continue;
        };
        last = Instant::now();
        started |= matches!(message, Message::Perception { .. });
        match message {
            Message::Perception { report, mines, expected } => {
                if let Some(p) = pending.get_mut(&report.robot_id) {
                    p.perception = Some((map_report(&report, ExtractorState::from), mines, expected));
                }
                let step = report.step;
                let all_perceived =
                    pending.values().all(|p| p.perception.as_ref().is_some_and(|(r, _, _)| r.step == step));
                if all_perceived {
                    // Subscribe to the cells every robot of this process hears, then say ready.
                    let wanted: BTreeSet<(u32, u32)> = pending
                        .values()
                        .filter_map(|p| p.perception.as_ref())
                        .flat_map(|(r, _, _)| robot.cells_heard(r.position))
                        .collect();
                    cell_subscribers.retain(|cell, _| wanted.contains(cell));
                    for cell in wanted {
                        if let std::collections::hash_map::Entry::Vacant(e) = cell_subscribers.entry(cell) {
                            e.insert(subscribe(&session, keys.signal_cell(cell), &tx)?);
                        }
                    }
                    for &id in ids {
                        put(&session, keys.ready(id), &Message::Ready { step, robot_id: id })?;
                    }
                    signals.retain(|&s, _| s >= step);
                }
            }
            Message::Go { step } => {
                go = Some(step);
                for p in pending.values() {
                    if let Some((r, _, _)) = &p.perception
                        && r.step == step
                    {
                        let cell = robot.cell_of(r.position);
                        put(&session, keys.signal(cell, r.robot_id), &Message::Signal(SignalReport::of(r)))?;
                    }
                }
            }
            Message::Signal(s) => signals.entry(s.step).or_default().push(s),
            Message::Stop => break,
            Message::Hello { .. } | Message::Ready { .. } | Message::Command(_) => {}
        }
        // Decide for every robot whose step has begun and whose signals have all come.
        let Some(step) = go else { continue };
        let heard_now = signals.get(&step).map_or(&[][..], Vec::as_slice);
        for p in pending.values_mut() {
            let Some((me, mines, expected)) = &p.perception else { continue };
            if me.step != step || p.decided == Some(step) {
                continue;
            }
            let mut heard = in_heard_cells(&robot, me, heard_now);
            heard.sort_by_key(|s| s.robot_id);
            heard.dedup_by_key(|s| s.robot_id);
            if heard.len() < *expected as usize {
                continue;
            }
            summary.heard += heard.len() as u64;
            let command = robot.decide(me, &heard, mines);
            put(&session, keys.command(me.robot_id), &Message::Command(map_command(&command, WireScratch::from)))?;
            p.decided = Some(step);
            summary.steps = summary.steps.max(step + 1);
        }
    }
    drop(cell_subscribers);
    drop(fixed);
    session.close().wait().map_err(SwarmError::zenoh)?;
    Ok(summary)
}
