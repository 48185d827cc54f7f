//! One tab's simulation: a loop on a blocking thread that takes commands, steps at the requested
//! rate and publishes the latest frame.

use std::fmt::Write as _;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::sync::mpsc::{Receiver, RecvTimeoutError, TryRecvError};
use std::time::{Duration, Instant};

use altruist_model::ModelParams;
use altruist_sim::{ACTIVITY_NAMES, Metrics, Raster, Scenario, Simulation};
use axum::body::Bytes;
use tokio::sync::{mpsc, watch};

use crate::protocol::{
    Command, ExportKind, LiveParams, Note, ParamChange, Pending, RobotType, ServerMessage, State, Stop, StopReason,
    WorldInfo, ZGrid, bounded, describe, encode_frame, encode_raster, encode_z_grid, quote, robot_info, trim,
};
use crate::{Caps, ViewerError, check_scenario};

/// A message for the connection to send, in order.
#[derive(Debug)]
pub(crate) enum Outgoing {
    /// JSON text.
    Text(String),
    /// A binary message (the raster).
    Binary(Bytes),
}

/// The latest frame and what goes with it.
#[derive(Debug, Default)]
pub(crate) struct Published {
    /// The encoded frame.
    pub frame: Bytes,
    /// The `Z` grid, when the overlay is on.
    pub z: Option<Bytes>,
    /// The selected robot, as a JSON `robot` message.
    pub robot: Option<String>,
}

/// Steps at most this long between two looks at the command queue when running flat out.
const CHUNK: Duration = Duration::from_millis(10);
/// Publish frames at most this often while running.
const PUBLISH_INTERVAL: Duration = Duration::from_millis(15);
/// The default speed, steps per second.
pub(crate) const DEFAULT_RATE: f64 = 30.0;

/// Rows of the metrics log at most; beyond, every other row is dropped and the interval doubles,
/// so a long run keeps its whole history at a coarser step.
pub(crate) const MAX_LOG_ROWS: usize = 20_000;

/// The metrics of the current run, one row every `every` steps (and step 0).
#[derive(Debug)]
pub(crate) struct MetricsRows {
    every: u64,
    rows: Vec<Metrics>,
}

impl MetricsRows {
    fn new(first: &Metrics) -> MetricsRows {
        MetricsRows { every: 1, rows: vec![*first] }
    }

    fn record(&mut self, m: &Metrics) {
        if !m.step.is_multiple_of(self.every) {
            return;
        }
        self.rows.push(*m);
        if self.rows.len() > MAX_LOG_ROWS {
            self.every *= 2;
            let every = self.every;
            self.rows.retain(|r| r.step.is_multiple_of(every));
        }
    }

    /// The rows as CSV, with a header line.
    pub(crate) fn to_csv(&self) -> String {
        let mut out = String::from(
            "step,extracted,delivered,carried,mine_volume_left,mean_personal,mean_interactive,emitting,at_mines,exhausted,overlaps",
        );
        for name in ACTIVITY_NAMES {
            out.push_str(",robots_");
            out.push_str(&name.replace('-', "_"));
        }
        out.push('\n');
        for m in &self.rows {
            let _ = write!(
                out,
                "{},{},{},{},{},{},{},{},{},{},{}",
                m.step,
                m.extracted,
                m.delivered,
                m.carried,
                m.mine_volume_left,
                m.mean_personal,
                m.mean_interactive,
                m.emitting,
                m.at_mines,
                m.exhausted,
                m.overlaps
            );
            for a in m.activities {
                let _ = write!(out, ",{a}");
            }
            out.push('\n');
        }
        out
    }
}

/// What a simulation is made from.
#[derive(Clone, Debug)]
pub(crate) struct Origin {
    pub scenario: Scenario,
    pub raster: Option<Raster>,
}

/// Builds a simulation, checking the caps first.
pub(crate) fn build(origin: &Origin, caps: &Caps) -> Result<Simulation, ViewerError> {
    check_scenario(&origin.scenario, origin.raster.as_ref(), caps)?;
    let sim = match &origin.raster {
        Some(r) => Simulation::with_raster(&origin.scenario, r.clone())?,
        None => Simulation::new(&origin.scenario)?,
    };
    Ok(sim)
}

struct Session {
    caps: Caps,
    origin: Origin,
    sim: Simulation,
    epoch: u32,
    playing: bool,
    rate: Option<f64>,
    pending: Pending,
    z: bool,
    selected: Option<u32>,
    out: mpsc::Sender<Outgoing>,
    frames: watch::Sender<Option<Arc<Published>>>,
    next_due: Instant,
    last_publish: Option<Instant>,
    dirty: bool,
    log: MetricsRows,
    /// The stop the simulation stands at, if any.
    stop: Option<Stop>,
    /// Stops passed with `continue` since the last reset, indexed like [`StopReason::ALL`].
    passed: [bool; 3],
    /// The mines' volume at the start of the run.
    initial_volume: f64,
}

/// Runs `body` (a tab's session), and when it panics logs the panic on stderr and tells the tab
/// with an `internal` error before its connection closes; a panic never ends silently.
pub(crate) fn guarded(out: &mpsc::Sender<Outgoing>, body: impl FnOnce()) {
    if let Err(panic) = catch_unwind(AssertUnwindSafe(body)) {
        let what = panic
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "no message".to_string());
        eprintln!("altruist viewer: the simulation of a tab panicked: {what}");
        let message = format!(
            "the simulation stopped on an internal error ({}); it was logged on the server. Reload to start a new one.",
            quote(&what)
        );
        let _ = out.blocking_send(Outgoing::Text(ServerMessage::error("internal", message).to_json()));
    }
}

/// Runs one tab's simulation until the connection goes away (its command sender is dropped or
/// its outgoing receiver closed).
pub(crate) fn run(
    caps: Caps,
    origin: Origin,
    sim: Simulation,
    commands: Receiver<Command>,
    out: mpsc::Sender<Outgoing>,
    frames: watch::Sender<Option<Arc<Published>>>,
) {
    let mut s = Session {
        caps,
        origin,
        sim,
        epoch: 1,
        playing: true,
        rate: Some(DEFAULT_RATE),
        pending: Pending::default(),
        z: false,
        selected: None,
        out,
        frames,
        next_due: Instant::now(),
        last_publish: None,
        dirty: true,
        log: MetricsRows::new(&Metrics::default()),
        stop: None,
        passed: [false; 3],
        initial_volume: 0.0,
    };
    s.start_run();
    if !s.send_world() || !s.send_state(None) {
        return;
    }
    s.publish();
    loop {
        let now = Instant::now();
        let received = if !s.playing {
            if s.dirty {
                s.publish();
            }
            commands.recv().map_err(|_| RecvTimeoutError::Disconnected)
        } else if s.next_due > now {
            let wait = s.next_due - now;
            // Publish a throttled frame before sleeping.
            if s.dirty && s.publish_due(now) {
                s.publish();
            }
            commands.recv_timeout(if s.dirty { wait.min(PUBLISH_INTERVAL) } else { wait })
        } else {
            commands.try_recv().map_err(|e| match e {
                TryRecvError::Empty => RecvTimeoutError::Timeout,
                TryRecvError::Disconnected => RecvTimeoutError::Disconnected,
            })
        };
        match received {
            Ok(command) => {
                if !s.handle(command) {
                    return;
                }
                continue;
            }
            Err(RecvTimeoutError::Disconnected) => return,
            Err(RecvTimeoutError::Timeout) => {}
        }
        let now = Instant::now();
        if s.playing && s.next_due <= now && !s.advance(now) {
            return;
        }
        let now = Instant::now();
        if s.dirty && s.publish_due(now) {
            s.publish();
        }
    }
}

impl Session {
    fn publish_due(&self, now: Instant) -> bool {
        self.last_publish.is_none_or(|t| now.duration_since(t) >= PUBLISH_INTERVAL)
    }

    /// Resets what belongs to one run: the log, the stops, the initial volume.
    fn start_run(&mut self) {
        self.log = MetricsRows::new(self.sim.metrics());
        self.stop = None;
        self.passed = [false; 3];
        self.initial_volume = self.sim.frame().mines.iter().map(|m| f64::from(m.volume)).sum();
    }

    /// One step, logged.
    fn step_once(&mut self) {
        self.sim.step(&mut ());
        self.log.record(self.sim.metrics());
    }

    /// Stops playing when the run calls for it; `true` when it stopped.
    fn check_stop(&mut self) -> bool {
        let sc = self.sim.scenario();
        let stop = Stop::check(self.sim.metrics(), sc.robots.count, sc.steps, self.initial_volume, self.passed);
        match stop {
            Some(stop) => {
                self.playing = false;
                self.stop = Some(stop);
                true
            }
            None => false,
        }
    }

    /// Steps while playing: one step at a set rate, a chunk of about [`CHUNK`] flat out; stops
    /// at the horizon or the end of the robots' work (and sends the state).
    fn advance(&mut self, now: Instant) -> bool {
        match self.rate {
            Some(rate) => {
                self.step_once();
                // The rate is range-checked; the fallback keeps a bad one from ever panicking.
                self.next_due += Duration::try_from_secs_f64(1.0 / rate).unwrap_or(Duration::from_secs(10));
                // Too slow for the rate: do not try to catch up a backlog.
                if self.next_due + Duration::from_millis(250) < Instant::now() {
                    self.next_due = Instant::now();
                }
            }
            None => {
                loop {
                    self.step_once();
                    if self.check_stop() || now.elapsed() >= CHUNK {
                        break;
                    }
                }
                self.next_due = Instant::now();
            }
        }
        self.dirty = true;
        if self.stop.is_none() && !self.check_stop() {
            return true;
        }
        let text = self.stop.as_ref().map(|s| s.text.clone()).unwrap_or_default();
        self.send_state(Some(Note { applied: "stopped".into(), fields: Vec::new(), text }))
    }

    fn publish(&mut self) {
        let frame = self.sim.frame();
        let bytes = encode_frame(&frame, self.epoch, self.playing);
        let z = self.z.then(|| {
            let grid = ZGrid::compute(&frame, self.sim.world().raster.world_size());
            Bytes::from(encode_z_grid(&grid, self.epoch, frame.step))
        });
        let robot = self.selected.and_then(|id| robot_info(&frame, id)).map(|r| ServerMessage::Robot(r).to_json());
        self.frames.send_replace(Some(Arc::new(Published { frame: Bytes::from(bytes), z, robot })));
        self.last_publish = Some(Instant::now());
        self.dirty = false;
    }

    fn send(&self, message: Outgoing) -> bool {
        self.out.blocking_send(message).is_ok()
    }

    fn send_error(&self, code: &str, message: impl Into<String>) -> bool {
        self.send(Outgoing::Text(ServerMessage::error(code, message).to_json()))
    }

    fn send_world(&self) -> bool {
        self.send(Outgoing::Binary(Bytes::from(encode_raster(&self.sim.world().raster, self.epoch))))
    }

    fn state(&self, note: Option<Note>) -> State {
        let sc = self.sim.scenario();
        let r = &self.sim.world().raster;
        State {
            scenario: sc.name.clone(),
            description: describe(sc),
            about: sc.description.clone(),
            horizon: sc.steps,
            stop: self.stop.clone(),
            epoch: self.epoch,
            world: WorldInfo { width: r.width(), height: r.height(), cell_size: r.cell_size() },
            playing: self.playing,
            steps_per_second: self.rate,
            step: self.sim.step_count(),
            params: LiveParams::from(&sc.model),
            robot_type: RobotType::of(sc.features),
            robots: sc.robots.count,
            seed: sc.seed,
            pending: self.pending,
            z: self.z,
            selected: self.selected,
            note,
        }
    }

    fn send_state(&self, note: Option<Note>) -> bool {
        self.send(Outgoing::Text(ServerMessage::State(self.state(note)).to_json()))
    }

    /// Handles one command; `false` when the connection is gone.
    fn handle(&mut self, command: Command) -> bool {
        self.dirty = true;
        let note = match command {
            // Play at a stop passes it, as `continue` does; so does playing on from a point past
            // one (after single steps beyond the horizon).
            Command::Play {} | Command::Continue {} => {
                self.stop = None;
                let sc = self.sim.scenario();
                let (robots, horizon) = (sc.robots.count, sc.steps);
                while let Some(stop) =
                    Stop::check(self.sim.metrics(), robots, horizon, self.initial_volume, self.passed)
                {
                    let k = StopReason::ALL.iter().position(|r| *r == stop.reason).unwrap_or(0);
                    self.passed[k] = true;
                }
                self.playing = true;
                self.next_due = Instant::now();
                None
            }
            Command::Export { what } => {
                let sc = self.sim.scenario();
                let (file_name, mime, text) = match what {
                    ExportKind::MetricsCsv => (
                        format!("{}-seed{}-step{}.csv", sc.name, sc.seed, self.sim.step_count()),
                        "text/csv",
                        self.log.to_csv(),
                    ),
                    ExportKind::ScenarioToml => (format!("{}.toml", sc.name), "application/toml", sc.to_toml_string()),
                };
                let message = ServerMessage::Export { what, file_name, mime: mime.into(), text };
                return self.send(Outgoing::Text(message.to_json()));
            }
            Command::Pause {} => {
                self.playing = false;
                None
            }
            Command::Step { count } => {
                self.playing = false;
                self.stop = None;
                for _ in 0..count {
                    self.step_once();
                }
                None
            }
            Command::Reset {} => {
                let mut origin = self.origin.clone();
                let model = self.sim.scenario().model;
                let features = self.sim.scenario().features;
                if let Some(n) = self.pending.robots {
                    origin.scenario.set_robot_count(n);
                }
                if let Some(seed) = self.pending.seed {
                    origin.scenario.seed = seed;
                }
                // Live changes survive a reset (set_robot_count may rebuild the scenario).
                origin.scenario.model = model;
                origin.scenario.features = features;
                let mut fields = Vec::new();
                if self.pending.robots.is_some() {
                    fields.push("robots".to_string());
                }
                if self.pending.seed.is_some() {
                    fields.push("seed".to_string());
                }
                self.pending = Pending::default();
                match self.rebuild(origin) {
                    Ok(()) => {
                        let text = if fields.is_empty() {
                            "reset: the simulation was rebuilt".to_string()
                        } else {
                            format!(
                                "reset: rebuilt with {} robots, seed {}",
                                self.sim.scenario().robots.count,
                                self.sim.scenario().seed
                            )
                        };
                        Some(Note { applied: "reset-done".into(), fields, text })
                    }
                    Err(e) => {
                        if !self.send_error("simulation", bounded(&format!("reset failed: {e}"))) {
                            return false;
                        }
                        None
                    }
                }
            }
            Command::Speed { steps_per_second } => {
                self.rate = steps_per_second;
                self.next_due = Instant::now();
                None
            }
            Command::Set(change) => match self.apply(change) {
                Ok(note) => Some(note),
                Err(message) => {
                    if !self.send_error("out_of_range", message) {
                        return false;
                    }
                    None
                }
            },
            Command::Scenario { name } => match Scenario::builtin(&name) {
                Some(mut scenario) => {
                    let mut text = format!("scenario {name} loaded");
                    if scenario.robots.count > self.caps.max_robots {
                        scenario.set_robot_count(self.caps.max_robots);
                        text = format!("{text} with {} robots (this server's cap)", self.caps.max_robots);
                    }
                    self.load(Origin { scenario, raster: None }, text)
                }
                None => {
                    if !self.send_error("scenario", format!("no built-in scenario named {:?}", quote(&name))) {
                        return false;
                    }
                    None
                }
            },
            Command::LoadScenario { toml } => match Scenario::from_toml_str(&toml) {
                Ok(scenario) => {
                    let text = format!("scenario {} loaded from a file", quote(&scenario.name));
                    self.load(Origin { scenario, raster: None }, text)
                }
                Err(e) => {
                    if !self.send_error("scenario", bounded(&format!("the scenario file is not valid: {e}"))) {
                        return false;
                    }
                    None
                }
            },
            Command::Overlay { z } => {
                self.z = z;
                None
            }
            Command::Inspect { robot } => match robot {
                Some(id) if id >= self.sim.scenario().robots.count => {
                    let n = self.sim.scenario().robots.count;
                    if !self
                        .send_error("out_of_range", format!("robot = {id} is out of range: allowed 0 ≤ robot < {n}"))
                    {
                        return false;
                    }
                    None
                }
                _ => {
                    self.selected = robot;
                    None
                }
            },
            // Acknowledgements are the connection's business.
            Command::Ack {} => return true,
        };
        self.send_state(note)
    }

    /// Switches to a new scenario, deselecting the robot (it belonged to the old world); the
    /// note, or `None` after sending an error.
    fn load(&mut self, origin: Origin, text: String) -> Option<Note> {
        self.pending = Pending::default();
        match self.rebuild(origin) {
            Ok(()) => {
                self.selected = None;
                Some(Note { applied: "reset-done".into(), fields: vec!["scenario".into()], text })
            }
            Err(e) => {
                self.send_error("scenario", bounded(&e.to_string()));
                None
            }
        }
    }

    /// Rebuilds the simulation from `origin`; on failure the old one goes on.
    fn rebuild(&mut self, origin: Origin) -> Result<(), ViewerError> {
        let sim = build(&origin, &self.caps)?;
        self.sim = sim;
        self.origin = origin;
        self.epoch = self.epoch.wrapping_add(1);
        if self.selected.is_some_and(|id| id >= self.sim.scenario().robots.count) {
            self.selected = None;
        }
        self.next_due = Instant::now();
        self.start_run();
        self.send_world();
        Ok(())
    }

    /// Applies a parameter change: live ones now, the rest on reset.
    fn apply(&mut self, change: ParamChange) -> Result<Note, String> {
        let mut model: ModelParams = self.sim.scenario().model;
        let mut live = Vec::new();
        let mut later = Vec::new();
        let mut live_text = Vec::new();
        let mut later_text = Vec::new();
        let fields: [(&str, &str, Option<f64>, &mut f32); 5] = [
            ("alpha", "α", change.alpha, &mut model.alpha),
            ("k_altruism", "k", change.k_altruism, &mut model.k_altruism),
            ("gamma_goal", "γ1", change.gamma_goal, &mut model.gamma_goal),
            ("gamma_obstacle", "γ2", change.gamma_obstacle, &mut model.gamma_obstacle),
            ("gamma_altruism", "γ3", change.gamma_altruism, &mut model.gamma_altruism),
        ];
        for (name, symbol, value, slot) in fields {
            if let Some(v) = value {
                // -0.0 is 0: never shown as "-0".
                *slot = v as f32 + 0.0;
                live.push(name.to_string());
                live_text.push(format!("{symbol} = {}", trim(v as f32)));
            }
        }
        if !live.is_empty() {
            self.sim.set_model_params(model).map_err(|e| e.to_string())?;
        }
        if let Some(t) = change.robot_type {
            self.sim.set_features(t.features());
            live.push("robot_type".into());
            live_text.push(format!("robot type {}", t.name()));
        }
        if let Some(n) = change.robots {
            self.pending.robots = (n != self.sim.scenario().robots.count).then_some(n);
            later.push("robots".to_string());
            later_text.push(format!("{n} robots"));
        }
        if let Some(seed) = change.seed {
            self.pending.seed = (seed != self.sim.scenario().seed).then_some(seed);
            later.push("seed".to_string());
            later_text.push(format!("seed {seed}"));
        }
        let mut parts = Vec::new();
        if !live_text.is_empty() {
            parts.push(format!("{} applied live", live_text.join(", ")));
        }
        if !later_text.is_empty() {
            parts.push(format!("{} will apply on reset", later_text.join(", ")));
        }
        let applied = match (live.is_empty(), later.is_empty()) {
            (false, true) => "live",
            (true, false) => "reset",
            (false, false) => "live+reset",
            (true, true) => "none",
        };
        let text = if parts.is_empty() { "nothing changed".to_string() } else { parts.join("; ") };
        live.extend(later);
        Ok(Note { applied: applied.into(), fields: live, text })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_are_trimmed() {
        assert_eq!(trim(0.5), "0.5");
        assert_eq!(trim(0.35), "0.35");
        assert_eq!(trim(2.0), "2");
        assert_eq!(trim(0.0), "0");
        assert_eq!(trim(-0.0), "0");
        assert_eq!(trim(-0.0001), "0");
        assert_eq!(trim(0.1234), "0.123");
    }

    #[test]
    fn a_panic_in_the_session_is_logged_and_told_to_the_tab() {
        let (tx, mut rx) = mpsc::channel(4);
        guarded(&tx, || panic!("{}", "boom ".repeat(40)));
        let Some(Outgoing::Text(t)) = rx.try_recv().ok() else { panic!("no message to the tab") };
        let v: serde_json::Value = serde_json::from_str(&t).unwrap();
        assert_eq!(v["type"], "error");
        assert_eq!(v["code"], "internal");
        let m = v["message"].as_str().unwrap();
        assert!(m.contains("boom boom") && m.contains("(200 characters)"), "{m}");
        // A session that ends normally says nothing.
        guarded(&tx, || {});
        assert!(rx.try_recv().is_err());
    }

    #[test]
    fn the_log_keeps_the_whole_run_at_a_coarser_step() {
        let mut log = MetricsRows::new(&Metrics::default());
        for step in 1..=3 * MAX_LOG_ROWS as u64 {
            log.record(&Metrics { step, delivered: step as f64, ..Metrics::default() });
        }
        assert!(log.rows.len() <= MAX_LOG_ROWS && log.rows.len() > MAX_LOG_ROWS / 2, "{}", log.rows.len());
        assert_eq!(log.every, 4);
        assert_eq!(log.rows.first().map(|m| m.step), Some(0));
        assert_eq!(log.rows.last().map(|m| m.step), Some(3 * MAX_LOG_ROWS as u64));
        assert!(log.rows.windows(2).all(|w| w[1].step - w[0].step == 4));
        let csv = log.to_csv();
        let mut lines = csv.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        assert_eq!(header.len(), 11 + ACTIVITY_NAMES.len());
        assert_eq!(header[..3], ["step", "extracted", "delivered"]);
        assert!(header.contains(&"robots_explore"));
        let second: Vec<&str> = lines.nth(1).unwrap().split(',').collect();
        assert_eq!((second[0], second[2]), ("4", "4"));
        assert_eq!(csv.lines().count(), log.rows.len() + 1);
    }
}
