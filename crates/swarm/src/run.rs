//! The two processes' loops: [`run_world`] and [`run_robots`], under either [`Clock`].
//!
//! **Lock-step** waits for every robot each step: with no robot lost it is the in-process run to
//! the bit. A robot whose `Ready` or `Command` does not come within [`Options::lost_after`] is
//! **lost**: from then on it is not waited for, not told its perception, stays still (the world
//! gives it [`still`]'s command), and the `expected` counts the world sends the others leave it
//! out. A lost robot that comes back is ignored: its messages are dropped as stale.
//!
//! **Free-running** steps at a fixed period without waiting: each tick the world sends the
//! perceptions and, at the tick's end, moves every robot with the latest command it has for it
//! ([`replay`]); a robot with no new command keeps its last one. A robot no command came from for
//! [`Options::lost_after`] is lost, as in lock-step.

use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::sync::mpsc::{Receiver, RecvTimeoutError, TryRecvError, channel};
use std::time::{Duration, Instant};

use altruist_sim::model::{Activity, Vec2};
use altruist_sim::step::remote::{Command, RemoteRobot, RobotReport, SignalReport};
use altruist_sim::{
    Extractor, ExtractorScratch, ExtractorState, NO_MINE, Raster, Scenario, Simulation, builtin_raster,
};
use serde::Serialize;
use zenoh::Wait;
use zenoh::pubsub::Subscriber;

use crate::keys::Keys;
use crate::net::{Role, open};
use crate::schema::{Message, WireScratch, WireState, decode, encode, map_command, map_report};
use crate::{SwarmError, frame_hash};

/// How often a robot says hello again until the world answers.
const HELLO_EVERY: Duration = Duration::from_millis(200);

/// How the world keeps time. Every process of a run must be given the same.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Clock {
    /// The world waits for every (not lost) robot's `Ready` and `Command` each step.
    LockStep,
    /// The world steps every `period` without waiting; robots decide on their latest perception.
    Free {
        /// The time between two steps.
        period: Duration,
    },
}

impl Clock {
    /// The summary's name of the clock: `lock-step` or `free`.
    pub fn name(&self) -> &'static str {
        match self {
            Clock::LockStep => "lock-step",
            Clock::Free { .. } => "free",
        }
    }
}

/// What both processes are given.
#[derive(Clone, Debug)]
pub struct Options {
    /// The swarm's name: the second chunk of every key.
    pub swarm: String,
    /// The scenario (both kinds of process build the same one).
    pub scenario: Scenario,
    /// Zenoh endpoints: the world listens on them, robots connect to them.
    pub endpoints: Vec<String>,
    /// The longest wait for the robots to connect (the world) or for the world (a robot).
    pub timeout: Duration,
    /// How long the world waits for one robot's message of a step before it counts it lost
    /// (unused by a robot process).
    pub lost_after: Duration,
    /// The clock.
    pub clock: Clock,
}

/// A robot the world stopped waiting for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct LostRobot {
    /// The robot.
    pub robot_id: u32,
    /// The first step it was held still for.
    pub step: u64,
}

/// What the world reports at the end.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WorldSummary {
    /// Steps done.
    pub steps: u64,
    /// Robots.
    pub robots: u32,
    /// The clock: `lock-step` or `free`.
    pub clock: &'static str,
    /// [`frame_hash`] of the last frame, as 16 hex digits.
    pub frame_hash: String,
    /// Material delivered to the base.
    pub delivered: f64,
    /// Messages that did not decode, dropped.
    pub malformed: u64,
    /// Messages of another step or phase, or from a lost robot, dropped.
    pub stale: u64,
    /// Robots lost.
    pub lost: u32,
    /// Each lost robot and the step it was lost at, in the order they were lost.
    pub lost_robots: Vec<LostRobot>,
    /// Commands used at the step they were decided for (robot-steps).
    pub on_time: u64,
    /// Commands decided for an older step, used once when they came (free clock).
    pub late: u64,
    /// Robot-steps a robot's last command was kept for want of a new one (free clock; before a
    /// robot's first command, its last command is to stay still).
    pub kept: u64,
    /// Ticks the world itself ended after their period (free clock).
    pub overran: u64,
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

/// Receives the next message that decodes before `deadline` (`None` at the deadline; a message
/// already queued is taken even when the deadline has passed); counts the others in `malformed`.
fn next(rx: &Receiver<Vec<u8>>, deadline: Instant, malformed: &mut u64) -> Result<Option<Message>, SwarmError> {
    loop {
        let bytes = match rx.try_recv() {
            Ok(bytes) => bytes,
            Err(TryRecvError::Disconnected) => return Err(SwarmError::Zenoh("the session closed".into())),
            Err(TryRecvError::Empty) => {
                let left = deadline.saturating_duration_since(Instant::now());
                if left.is_zero() {
                    return Ok(None);
                }
                match rx.recv_timeout(left) {
                    Ok(bytes) => bytes,
                    Err(RecvTimeoutError::Timeout) => return Ok(None),
                    Err(RecvTimeoutError::Disconnected) => {
                        return Err(SwarmError::Zenoh("the session closed".into()));
                    }
                }
            }
        };
        match decode(&bytes) {
            Ok(m) => return Ok(Some(m)),
            Err(_) => *malformed += 1,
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

/// The command of a robot that stays where `report` puts it: no move, no exchange, `Idle`, its
/// heading kept. The world gives it to a lost robot, and, under the free clock, to a robot that
/// has sent no command yet.
pub fn still(report: &RobotReport<ExtractorState>) -> Command<ExtractorScratch> {
    Command {
        step: report.step,
        robot_id: report.robot_id,
        origin: report.position,
        goal: Vec2::ZERO,
        activity: Activity::Idle,
        followed: None,
        rising_call: None,
        side: 0,
        wall_cut: false,
        overlaps: 0,
        scratch: ExtractorScratch { heading: report.own.heading, ..ExtractorScratch::default() },
        target: report.position,
        priority: 0,
        wants_move: false,
        takes_part: false,
    }
}

/// A command decided at another position or step, applied now to the robot of `report` (the free
/// clock): the same move (`target − origin`) from where the robot stands, re-aimed on `raster`
/// (a move whose end is not free for a disc of `radius`, a wall or off the map, becomes no move),
/// for this step. A command used for the first time (`first_use`) keeps its exchange (loading,
/// unloading) and its overlap count; a kept one repeats only the move, its action and its heading.
pub fn replay(
    command: &Command<ExtractorScratch>,
    report: &RobotReport<ExtractorState>,
    raster: &Raster,
    radius: f32,
    first_use: bool,
) -> Command<ExtractorScratch> {
    let mut c = *command;
    let here = report.position;
    let target = here + (command.target - command.origin);
    c.step = report.step;
    c.origin = here;
    if command.wants_move && raster.disc_is_free(target, radius) {
        c.target = target;
    } else {
        c.target = here;
        c.wants_move = false;
    }
    if !first_use {
        c.overlaps = 0;
        c.takes_part = false;
        c.scratch.load_mine = NO_MINE;
        c.scratch.extracted = 0.0;
    }
    c
}

/// The world's side of a run: the simulation, the network and the tallies.
struct World<'a> {
    options: &'a Options,
    sim: Simulation<Extractor>,
    cells: RemoteRobot<Extractor>,
    raster: Raster,
    session: zenoh::Session,
    keys: Keys,
    rx: Receiver<Vec<u8>>,
    n: u32,
    lost: BTreeMap<u32, u64>,
    summary: WorldSummary,
}

impl World<'_> {
    fn is_lost(&self, robot_id: u32) -> bool {
        self.lost.contains_key(&robot_id)
    }

    fn lose(&mut self, robot_id: u32, step: u64) {
        if self.lost.insert(robot_id, step).is_none() {
            self.summary.lost_robots.push(LostRobot { robot_id, step });
        }
    }

    /// Each robot not lost, with the signals it must hear: the robots in its cells that are
    /// neither lost nor in `also_left_out`.
    fn expected(&self, reports: &[RobotReport<ExtractorState>], also_left_out: &BTreeSet<u32>) -> BTreeMap<u32, u32> {
        let counted = |id: u32| !self.is_lost(id) && !also_left_out.contains(&id);
        let signals: Vec<SignalReport> = reports.iter().filter(|r| counted(r.robot_id)).map(SignalReport::of).collect();
        reports
            .iter()
            .filter(|r| !self.is_lost(r.robot_id))
            .map(|r| (r.robot_id, in_heard_cells(&self.cells, r, &signals).len() as u32))
            .collect()
    }

    /// Puts the perception of each robot of `expected` whose count differs from `sent`'s.
    fn perceive(
        &self,
        reports: &[RobotReport<ExtractorState>],
        mines: &[f32],
        expected: &BTreeMap<u32, u32>,
        sent: &BTreeMap<u32, u32>,
    ) -> Result<(), SwarmError> {
        for r in reports {
            let Some(&count) = expected.get(&r.robot_id) else { continue };
            if sent.get(&r.robot_id) == Some(&count) {
                continue;
            }
            let report = map_report(r, WireState::from);
            put(
                &self.session,
                self.keys.perception(r.robot_id),
                &Message::Perception { report, mines: mines.to_vec(), expected: count },
            )?;
        }
        Ok(())
    }

    fn next(&mut self, deadline: Instant) -> Result<Option<Message>, SwarmError> {
        next(&self.rx, deadline, &mut self.summary.malformed)
    }

    /// One step in lock-step.
    fn lock_step(&mut self) -> Result<(), SwarmError> {
        let lost_after = self.options.lost_after;
        let (reports, mines) = self.sim.begin_remote_step()?;
        let step = reports.first().map_or(self.sim.step_count(), |r| r.step);
        let none = BTreeSet::new();
        let mut sent = self.expected(&reports, &none);
        self.perceive(&reports, &mines, &sent, &BTreeMap::new())?;

        let deadline = Instant::now() + lost_after;
        let mut ready = BTreeSet::new();
        while ready.len() < sent.len() {
            match self.next(deadline)? {
                Some(Message::Ready { step: s, robot_id }) if s == step && sent.contains_key(&robot_id) => {
                    ready.insert(robot_id);
                }
                Some(_) => self.summary.stale += 1,
                None => {
                    let late: Vec<u32> = sent.keys().filter(|id| !ready.contains(id)).copied().collect();
                    for robot_id in late {
                        self.lose(robot_id, step);
                    }
                    // The others' counts without the lost: they must not wait for their signals.
                    let expected = self.expected(&reports, &none);
                    self.perceive(&reports, &mines, &expected, &sent)?;
                    sent = expected;
                }
            }
        }
        put(&self.session, self.keys.go(), &Message::Go { step })?;

        let mut commands: BTreeMap<u32, Command<ExtractorScratch>> = BTreeMap::new();
        let mut deadline = Instant::now() + lost_after;
        let mut second_chance = false;
        while commands.len() < sent.len() {
            match self.next(deadline)? {
                Some(Message::Command(c))
                    if c.step == step && sent.contains_key(&c.robot_id) && !commands.contains_key(&c.robot_id) =>
                {
                    commands.insert(c.robot_id, map_command(&c, ExtractorScratch::from));
                }
                Some(_) => self.summary.stale += 1,
                None if !second_chance => {
                    // A robot may wait for the signal of one that died after its `Ready`: tell
                    // each robot still deciding to hear none of them, and wait once more.
                    let deciding: BTreeSet<u32> =
                        sent.keys().filter(|id| !commands.contains_key(id)).copied().collect();
                    let expected: BTreeMap<u32, u32> = self
                        .expected(&reports, &deciding)
                        .into_iter()
                        .filter(|(id, _)| deciding.contains(id))
                        .collect();
                    self.perceive(&reports, &mines, &expected, &sent)?;
                    deadline = Instant::now() + lost_after;
                    second_chance = true;
                }
                None => {
                    let late: Vec<u32> = sent.keys().filter(|id| !commands.contains_key(id)).copied().collect();
                    for robot_id in late {
                        self.lose(robot_id, step);
                    }
                    break;
                }
            }
        }
        self.summary.on_time += commands.len() as u64;
        for r in &reports {
            if self.is_lost(r.robot_id) {
                commands.insert(r.robot_id, still(r));
            }
        }
        let commands: Vec<_> = commands.into_values().collect();
        self.sim.finish_remote_step(&commands, &mut ())?;
        Ok(())
    }

    /// `steps` ticks of the free clock, one every `period`.
    fn free(&mut self, steps: u64, period: Duration) -> Result<(), SwarmError> {
        let n = self.n as usize;
        let radius = self.options.scenario.robots.radius;
        let start = Instant::now();
        // Each robot's latest command, whether it was used yet, and when a command last came.
        let mut latest: Vec<Option<(Command<ExtractorScratch>, bool)>> = vec![None; n];
        let mut heard_at = vec![start; n];
        for tick in 0..steps {
            let tick_end = start + period.saturating_mul(u32::try_from(tick + 1).unwrap_or(u32::MAX));
            let (reports, mines) = self.sim.begin_remote_step()?;
            let step = reports.first().map_or(self.sim.step_count(), |r| r.step);
            let expected = self.expected(&reports, &BTreeSet::new());
            self.perceive(&reports, &mines, &expected, &BTreeMap::new())?;
            while let Some(message) = self.next(tick_end)? {
                match message {
                    Message::Command(c) if c.robot_id < self.n && !self.is_lost(c.robot_id) => {
                        let slot = &mut latest[c.robot_id as usize];
                        heard_at[c.robot_id as usize] = Instant::now();
                        if slot.as_ref().is_none_or(|(l, _)| c.step > l.step) {
                            *slot = Some((map_command(&c, ExtractorScratch::from), false));
                        } else {
                            self.summary.stale += 1;
                        }
                    }
                    _ => self.summary.stale += 1,
                }
            }
            if Instant::now() > tick_end + period / 2 {
                self.summary.overran += 1;
            }
            let now = Instant::now();
            let mut commands = Vec::with_capacity(n);
            for r in &reports {
                let id = r.robot_id as usize;
                if !self.is_lost(r.robot_id) && now.duration_since(heard_at[id]) > self.options.lost_after {
                    self.lose(r.robot_id, step);
                }
                if self.is_lost(r.robot_id) {
                    commands.push(still(r));
                    continue;
                }
                match &mut latest[id] {
                    Some((c, used @ false)) => {
                        if c.step == step {
                            self.summary.on_time += 1;
                        } else {
                            self.summary.late += 1;
                        }
                        commands.push(replay(c, r, &self.raster, radius, true));
                        *used = true;
                    }
                    Some((c, true)) => {
                        self.summary.kept += 1;
                        commands.push(replay(c, r, &self.raster, radius, false));
                    }
                    None => {
                        self.summary.kept += 1;
                        commands.push(still(r));
                    }
                }
            }
            self.sim.finish_remote_step(&commands, &mut ())?;
        }
        Ok(())
    }
}

/// The world: waits for every robot to say hello, then plays `steps` steps on the options' clock.
pub fn run_world(options: &Options, steps: u64) -> Result<WorldSummary, SwarmError> {
    let scenario = &options.scenario;
    let n = scenario.robots.count;
    let sim = Simulation::new(scenario)?;
    let raster = builtin_raster(&scenario.world.map)?.ok_or(altruist_sim::SimError::MapNotLoaded)?;
    let cells = RemoteRobot::new(scenario, raster.clone(), Extractor::new(scenario))?;
    let session = open(Role::World, &options.endpoints, Duration::ZERO)?;
    let keys = Keys::new(&options.swarm);
    let (tx, rx) = channel();
    let _ready = subscribe(&session, keys.all_ready(), &tx)?;
    let _commands = subscribe(&session, keys.all_commands(), &tx)?;
    let mut world = World {
        options,
        sim,
        cells,
        raster,
        session,
        keys,
        rx,
        n,
        lost: BTreeMap::new(),
        summary: WorldSummary {
            steps: 0,
            robots: n,
            clock: options.clock.name(),
            frame_hash: String::new(),
            delivered: 0.0,
            malformed: 0,
            stale: 0,
            lost: 0,
            lost_robots: Vec::new(),
            on_time: 0,
            late: 0,
            kept: 0,
            overran: 0,
        },
    };

    let deadline = Instant::now() + options.timeout;
    let mut hello = BTreeSet::new();
    while hello.len() < n as usize {
        match world.next(deadline)? {
            Some(Message::Hello { robot_id }) if robot_id < n => {
                hello.insert(robot_id);
            }
            Some(_) => world.summary.stale += 1,
            None => return Err(timeout(format!("robots to connect (missing {})", missing(n, &hello)), options)),
        }
    }

    match options.clock {
        Clock::LockStep => {
            for _ in 0..steps {
                world.lock_step()?;
            }
        }
        Clock::Free { period } => world.free(steps, period)?,
    }
    put(&world.session, world.keys.stop(), &Message::Stop)?;
    let frame = world.sim.frame();
    let mut summary = world.summary;
    summary.steps = world.sim.step_count();
    summary.frame_hash = format!("{:016x}", frame_hash(&frame));
    summary.delivered = world.sim.metrics().delivered;
    summary.lost = summary.lost_robots.len() as u32;
    world.session.close().wait().map_err(SwarmError::zenoh)?;
    Ok(summary)
}

/// One robot of a process, between the messages of a step.
#[derive(Default)]
struct Pending {
    perception: Option<(RobotReport<ExtractorState>, Vec<f32>, u32)>,
    /// The step it said ready for (lock-step) or published its signal for (free clock).
    ready: Option<u64>,
    /// Free clock: when it decides with whatever it heard.
    decide_by: Option<Instant>,
    decided: Option<u64>,
}

/// A robot process: decides for the robots `ids` until the world says stop.
///
/// Lock-step: on its perception a robot subscribes to its cells and says ready; on `Go` it puts
/// its signal; with the `expected` signals of the step heard it decides. A perception sent again
/// for the same step (the world lost a robot) only changes `expected`.
///
/// Free clock: on its perception a robot subscribes and puts its signal at once, then decides
/// when the `expected` signals of the step have come or half a period has passed, on its latest
/// perception and, of each robot it hears, the latest signal of this step or the one before.
pub fn run_robots(options: &Options, ids: &[u32]) -> Result<RobotSummary, SwarmError> {
    let scenario = &options.scenario;
    let raster = builtin_raster(&scenario.world.map)?.ok_or(altruist_sim::SimError::MapNotLoaded)?;
    let mut robot = RemoteRobot::new(scenario, raster, Extractor::new(scenario))?;
    let session = open(Role::Robot, &options.endpoints, options.timeout)?;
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
    let listen = match options.clock {
        Clock::LockStep => None,
        Clock::Free { period } => Some(period / 2),
    };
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
        let mut wake = if started { deadline } else { deadline.min(Instant::now() + HELLO_EVERY) };
        if let Some(by) = pending.values().filter_map(|p| p.decide_by).min() {
            wake = wake.min(by);
        }
        let message = next(&rx, wake, &mut summary.malformed)?;
        match message {
            None => {
                let now = Instant::now();
                if now >= deadline {
                    return Err(timeout("the world".into(), options));
                }
                if !started {
                    for &id in ids {
                        put(&session, keys.ready(id), &Message::Hello { robot_id: id })?;
                    }
                }
            }
            Some(message) => {
                last = Instant::now();
                started |= matches!(message, Message::Perception { .. });
                match message {
                    Message::Perception { report, mines, expected } => {
                        let step = report.step;
                        let Some(p) = pending.get_mut(&report.robot_id) else { continue };
                        if p.decided.is_some_and(|d| d >= step) || p.ready.is_some_and(|r| r > step) {
                            continue;
                        }
                        let me = map_report(&report, ExtractorState::from);
                        let first = p.ready != Some(step);
                        p.perception = Some((me, mines, expected));
                        if first {
                            // Subscribe to the cells every robot of this process hears, then say
                            // ready (lock-step) or put its signal (free clock).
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
                            let robot_id = me.robot_id;
                            match listen {
                                None => put(&session, keys.ready(robot_id), &Message::Ready { step, robot_id })?,
                                Some(_) => {
                                    let cell = robot.cell_of(me.position);
                                    put(
                                        &session,
                                        keys.signal(cell, robot_id),
                                        &Message::Signal(SignalReport::of(&me)),
                                    )?;
                                }
                            }
                            if let Some(p) = pending.get_mut(&robot_id) {
                                p.ready = Some(step);
                                p.decide_by = listen.map(|listen| Instant::now() + listen);
                            }
                            let oldest = pending.values().filter_map(|p| p.ready).min().unwrap_or(step);
                            signals.retain(|&s, _| s + 1 >= oldest);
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
            }
        }
        let now = Instant::now();
        for p in pending.values_mut() {
            let Some((me, mines, expected)) = &p.perception else { continue };
            let step = me.step;
            if p.decided.is_some_and(|d| d >= step) {
                continue;
            }
            let heard_now = signals.get(&step).map_or(&[][..], Vec::as_slice);
            let mut heard = in_heard_cells(&robot, me, heard_now);
            heard.sort_by_key(|s| s.robot_id);
            heard.dedup_by_key(|s| s.robot_id);
            let complete = heard.len() >= *expected as usize;
            match listen {
                // Lock-step: once the step has begun and every expected signal has come.
                None if go != Some(step) || !complete => continue,
                None => {}
                // Free clock: with every expected signal, or at the end of the wait with the
                // latest signal of each robot heard for this step or the one before.
                Some(_) if complete => {}
                Some(_) if p.decide_by.is_some_and(|by| by > now) => continue,
                Some(_) => {
                    let before = step.checked_sub(1).and_then(|s| signals.get(&s)).map_or(&[][..], Vec::as_slice);
                    for s in in_heard_cells(&robot, me, before) {
                        if heard.binary_search_by_key(&s.robot_id, |h| h.robot_id).is_err() {
                            heard.push(SignalReport { step, ..s });
                            heard.sort_by_key(|h| h.robot_id);
                        }
                    }
                }
            }
            summary.heard += heard.len() as u64;
            let command = robot.decide(me, &heard, mines);
            put(&session, keys.command(me.robot_id), &Message::Command(map_command(&command, WireScratch::from)))?;
            p.decided = Some(step);
            p.decide_by = None;
            summary.steps = summary.steps.max(step + 1);
        }
    }
    drop(cell_subscribers);
    drop(fixed);
    session.close().wait().map_err(SwarmError::zenoh)?;
    Ok(summary)
}
