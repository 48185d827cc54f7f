//! One tab's simulation without I/O: the loop that both the axum server (on a blocking thread, with
//! channels and `Instant`) and the WebAssembly module (in a Web Worker, with `performance.now()`)
//! drive. It takes commands and the time in milliseconds, steps when [`Session::tick`] is called
//! at or after the time [`Session::wait_ms`] names, and queues what it sends.

use std::collections::VecDeque;
use std::fmt::Write as _;

use altruist_model::ModelParams;
use altruist_sim::{ACTIVITY_NAMES, MapSpec, Metrics, Raster, Scenario, SimError, Simulation};

use crate::{
    Caps, Command, ExportKind, LiveParams, Note, OverMemory, ParamChange, Pending, RobotType, ServerMessage, State,
    Stop, StopReason, WorldInfo, ZGrid, bounded, describe, encode_frame, encode_raster, encode_z_grid, quote,
    robot_info, trim,
};

/// Flat out, step at most this long (ms) between two looks at the commands.
const CHUNK_MS: f64 = 10.0;
/// Publish frames at most this often while running, ms.
const PUBLISH_INTERVAL_MS: f64 = 15.0;
/// When too slow for the rate by more than this (ms), drop the backlog instead of catching up.
const BACKLOG_MS: f64 = 250.0;
/// The default speed, steps per second.
pub const DEFAULT_RATE: f64 = 30.0;

/// Rows of the metrics log at most; beyond, every other row is dropped and the interval doubles,
/// so a long run keeps its whole history at a coarser step.
pub const MAX_LOG_ROWS: usize = 20_000;

/// A message for the page, in order.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Outgoing {
    /// JSON text.
    Text(String),
    /// A binary message: the map (the frames and the `Z` grid come as [`Published`]).
    Binary(Vec<u8>),
}

/// The latest frame and what goes with it; a transport sends it when the page has acknowledged
/// enough frames, and a newer one replaces it meanwhile.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Published {
    /// The encoded frame.
    pub frame: Vec<u8>,
    /// The `Z` grid, when the overlay is on.
    pub z: Option<Vec<u8>>,
    /// The selected robot, as a JSON `robot` message.
    pub robot: Option<String>,
}

/// What [`Session::command_text`] did with a message.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Received {
    /// An acknowledgement of a frame (`{"cmd":"ack"}`): flow control, the transport's business.
    Acknowledged,
    /// Handled, or refused with an `error` message.
    Handled,
}

/// What a simulation is made from.
#[derive(Clone, Debug)]
pub struct Origin {
    /// The scenario.
    pub scenario: Scenario,
    /// Its map, when the scenario names a map file (loaded by the caller, `altruist-maps`).
    pub raster: Option<Raster>,
}

impl Origin {
    /// A scenario whose map is built in (not a file).
    pub fn new(scenario: Scenario) -> Origin {
        Origin { scenario, raster: None }
    }

    /// A scenario with `raster` as its map.
    pub fn with_raster(scenario: Scenario, raster: Raster) -> Origin {
        Origin { scenario, raster: Some(raster) }
    }
}

/// Why a scenario cannot run in a session.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BuildError {
    /// The scenario is not valid.
    #[error("invalid scenario: {0}")]
    Scenario(String),
    /// The scenario's map is a file that was not loaded.
    #[error(
        "the scenario's map is a file ({0}); the browser cannot load map files: start `altruist serve --scenario FILE` with it instead"
    )]
    MapFile(String),
    /// More robots than the cap.
    #[error("{count} robots is above this server's cap of {cap}")]
    TooManyRobots {
        /// Asked for.
        count: u32,
        /// The cap.
        cap: u32,
    },
    /// A map larger than the cap.
    #[error("a map of {cells} cells is above this server's cap of {cap} cells")]
    MapTooLarge {
        /// Cells asked for.
        cells: u64,
        /// The cap.
        cap: u64,
    },
    /// The simulation would not fit the memory limit (the command line's message).
    #[error(transparent)]
    OverMemory(#[from] OverMemory),
    /// The simulation could not be built.
    #[error("cannot build the simulation: {0}")]
    Simulation(#[from] SimError),
}

/// Checks `scenario` against `caps` and validity before building it (`raster`: a loaded map).
pub fn check_scenario(scenario: &Scenario, raster: Option<&Raster>, caps: &Caps) -> Result<(), BuildError> {
    // The command line's message for a value out of range (it quotes the value given).
    scenario
        .validate()
        .map_err(|e| BuildError::Scenario(altruist_sim::scenario::explain::param_error(&e, scenario)))?;
    if scenario.robots.count > caps.max_robots {
        return Err(BuildError::TooManyRobots { count: scenario.robots.count, cap: caps.max_robots });
    }
    let cells = match (scenario.world.map.cells(), raster) {
        (_, Some(r)) => u64::from(r.width()) * u64::from(r.height()),
        (Some(c), None) => c,
        (None, None) => {
            let file = match &scenario.world.map {
                MapSpec::File { file } => file.clone(),
                _ => String::from("unknown"),
            };
            return Err(BuildError::MapFile(file));
        }
    };
    if cells > caps.max_map_cells {
        return Err(BuildError::MapTooLarge { cells, cap: caps.max_map_cells });
    }
    // The command line's estimate and limit (`altruist run` refuses the same scenario the same way).
    if let Some((what, bytes)) = altruist_sim::scenario::capacity::simulation_estimate(scenario, raster, 0) {
        caps.max_memory.check(&what, bytes)?;
    }
    Ok(())
}

/// Builds a simulation, checking the caps first.
pub fn build(origin: &Origin, caps: &Caps) -> Result<Simulation, BuildError> {
    check_scenario(&origin.scenario, origin.raster.as_ref(), caps)?;
    let sim = match &origin.raster {
        Some(r) => Simulation::with_raster(&origin.scenario, r.clone())?,
        None => Simulation::new(&origin.scenario)?,
    };
    Ok(sim)
}

/// The metrics of the current run, one row every `every` steps (and step 0).
#[derive(Debug)]
struct MetricsRows {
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
    fn to_csv(&self) -> String {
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

/// One tab's simulation and the state the page sees.
#[derive(Debug)]
pub struct Session {
    caps: Caps,
    origin: Origin,
    sim: Simulation,
    /// Whether rebuilt simulations step on threads (a page has none); `None`: the simulator's
    /// default.
    parallel: Option<bool>,
    epoch: u32,
    playing: bool,
    rate: Option<f64>,
    pending: Pending,
    z: bool,
    selected: Option<u32>,
    out: VecDeque<Outgoing>,
    latest: Option<Published>,
    next_due: f64,
    last_publish: Option<f64>,
    dirty: bool,
    log: MetricsRows,
    /// The stop the simulation stands at, if any.
    stop: Option<Stop>,
    /// Stops passed with `continue` since the last reset, indexed like [`StopReason::ALL`].
    passed: [bool; 3],
    /// The mines' volume at the start of the run.
    initial_volume: f64,
}

impl Session {
    /// A session running `sim` (built from `origin`, see [`build`]) from time `now` (ms), playing
    /// at [`DEFAULT_RATE`]; its first messages (`hello`, the map, `state`) and first frame are
    /// queued.
    pub fn new(origin: Origin, sim: Simulation, caps: Caps, now: f64) -> Session {
        let mut s = Session {
            caps,
            origin,
            parallel: None,
            sim,
            epoch: 1,
            playing: true,
            rate: Some(DEFAULT_RATE),
            pending: Pending::default(),
            z: false,
            selected: None,
            out: VecDeque::new(),
            latest: None,
            next_due: now,
            last_publish: None,
            dirty: true,
            log: MetricsRows::new(&Metrics::default()),
            stop: None,
            passed: [false; 3],
            initial_volume: 0.0,
        };
        s.start_run();
        s.text(ServerMessage::hello(&caps));
        s.send_world();
        s.send_state(None);
        s.publish(now);
        s
    }

    /// Builds the simulation of `origin` after checking it against `caps`, then [`Session::new`].
    pub fn start(origin: Origin, caps: Caps, now: f64) -> Result<Session, BuildError> {
        let sim = build(&origin, &caps)?;
        Ok(Session::new(origin, sim, caps, now))
    }

    /// Whether the simulation, and every one rebuilt by a reset or a new scenario, steps on
    /// threads (the results are the same to the bit either way).
    pub fn set_parallel(&mut self, parallel: bool) {
        self.parallel = Some(parallel);
        self.sim.set_parallel(parallel);
    }

    /// The running simulation.
    pub fn simulation(&self) -> &Simulation {
        &self.sim
    }

    /// The caps.
    pub fn caps(&self) -> &Caps {
        &self.caps
    }

    /// Handles one message from the page at time `now` (ms): parsed and checked against the caps;
    /// a refused one queues an `error` message.
    pub fn command_text(&mut self, text: &str, now: f64) -> Received {
        match Command::parse(text, &self.caps) {
            Ok(Command::Ack {}) => Received::Acknowledged,
            Ok(command) => {
                self.command(command, now);
                Received::Handled
            }
            Err(e) => {
                self.text(ServerMessage::error(e.code(), e.to_string()));
                Received::Handled
            }
        }
    }

    /// Handles one parsed command at time `now` (ms); paused, the frame it changed is published.
    pub fn command(&mut self, command: Command, now: f64) {
        if matches!(command, Command::Ack {}) {
            // Acknowledgements are the transport's business.
            return;
        }
        self.handle(command, now);
        if !self.playing && self.dirty {
            self.publish(now);
        }
    }

    /// Steps if a step is due at `now` (ms), and publishes a frame if one is due. `clock` tells
    /// the time while running flat out, which steps for about 10 ms.
    pub fn tick(&mut self, now: f64, mut clock: impl FnMut() -> f64) {
        if self.playing && self.next_due <= now {
            self.advance(now, &mut clock);
        }
        let now = clock();
        if self.dirty && (!self.playing || self.publish_due(now)) {
            self.publish(now);
        }
    }

    /// Milliseconds from `now` until [`Session::tick`] has work, `None` when only a command can
    /// bring some (paused, frame published).
    pub fn wait_ms(&self, now: f64) -> Option<f64> {
        if !self.playing {
            return self.dirty.then_some(0.0);
        }
        let mut wait = (self.next_due - now).max(0.0);
        if self.dirty {
            let publish_in = self.last_publish.map_or(0.0, |t| (t + PUBLISH_INTERVAL_MS - now).max(0.0));
            wait = wait.min(publish_in);
        }
        Some(wait)
    }

    /// The next reply for the page, in order (text, or the map).
    pub fn next_output(&mut self) -> Option<Outgoing> {
        self.out.pop_front()
    }

    /// The latest frame published since the last call, if any.
    pub fn take_published(&mut self) -> Option<Published> {
        self.latest.take()
    }

    fn publish_due(&self, now: f64) -> bool {
        self.last_publish.is_none_or(|t| now - t >= PUBLISH_INTERVAL_MS)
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

    /// Steps while playing: one step at a set rate, a chunk of about [`CHUNK_MS`] flat out; stops
    /// at the horizon or the end of the robots' work (and sends the state).
    fn advance(&mut self, now: f64, clock: &mut impl FnMut() -> f64) {
        match self.rate {
            Some(rate) => {
                self.step_once();
                self.next_due += 1000.0 / rate;
                // Too slow for the rate: do not try to catch up a backlog.
                let after = clock();
                if self.next_due + BACKLOG_MS < after {
                    self.next_due = after;
                }
            }
            None => {
                loop {
                    self.step_once();
                    if self.check_stop() || clock() - now >= CHUNK_MS {
                        break;
                    }
                }
                self.next_due = clock();
            }
        }
        self.dirty = true;
        if self.stop.is_none() && !self.check_stop() {
            return;
        }
        let text = self.stop.as_ref().map(|s| s.text.clone()).unwrap_or_default();
        self.send_state(Some(Note { applied: "stopped".into(), fields: Vec::new(), text }));
    }

    fn publish(&mut self, now: f64) {
        let frame = self.sim.frame();
        let bytes = encode_frame(&frame, self.epoch, self.playing);
        let z = self.z.then(|| {
            let grid = ZGrid::compute(&frame, self.sim.world().raster.world_size());
            encode_z_grid(&grid, self.epoch, frame.step)
        });
        let robot = self.selected.and_then(|id| robot_info(&frame, id)).map(|r| ServerMessage::Robot(r).to_json());
        self.latest = Some(Published { frame: bytes, z, robot });
        self.last_publish = Some(now);
        self.dirty = false;
    }

    fn text(&mut self, message: ServerMessage) {
        self.out.push_back(Outgoing::Text(message.to_json()));
    }

    fn send_error(&mut self, code: &str, message: impl Into<String>) {
        self.text(ServerMessage::error(code, message));
    }

    fn send_world(&mut self) {
        let bytes = encode_raster(&self.sim.world().raster, self.epoch);
        self.out.push_back(Outgoing::Binary(bytes));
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

    fn send_state(&mut self, note: Option<Note>) {
        let state = self.state(note);
        self.text(ServerMessage::State(state));
    }

    /// Handles one command (not an acknowledgement).
    fn handle(&mut self, command: Command, now: f64) {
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
                self.next_due = now;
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
                self.text(ServerMessage::Export { what, file_name, mime: mime.into(), text });
                return;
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
            Command::Reset {} => self.reset(now),
            Command::Speed { steps_per_second } => {
                self.rate = steps_per_second;
                self.next_due = now;
                None
            }
            Command::Set(change) => match self.apply(change) {
                Ok(note) => Some(note),
                Err(message) => {
                    self.send_error("out_of_range", message);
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
                    self.load(Origin::new(scenario), text, now)
                }
                None => {
                    self.send_error("scenario", format!("no built-in scenario named {:?}", quote(&name)));
                    None
                }
            },
            Command::LoadScenario { toml } => match Scenario::from_toml_str(&toml) {
                Ok(scenario) => {
                    let text = format!("scenario {} loaded from a file", quote(&scenario.name));
                    self.load(Origin::new(scenario), text, now)
                }
                Err(e) => {
                    self.send_error("scenario", bounded(&format!("the scenario file is not valid: {e}")));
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
                    self.send_error("out_of_range", format!("robot = {id} is out of range: allowed 0 ≤ robot < {n}"));
                    None
                }
                _ => {
                    self.selected = robot;
                    None
                }
            },
            Command::Ack {} => return,
        };
        self.send_state(note);
    }

    /// Rebuilds the run with the pending robot count and seed, keeping the live changes.
    fn reset(&mut self, now: f64) -> Option<Note> {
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
        match self.rebuild(origin, now) {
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
                self.send_error("simulation", bounded(&format!("reset failed: {e}")));
                None
            }
        }
    }

    /// Switches to a new scenario, deselecting the robot (it belonged to the old world); the
    /// note, or `None` after queueing an error.
    fn load(&mut self, origin: Origin, text: String, now: f64) -> Option<Note> {
        self.pending = Pending::default();
        match self.rebuild(origin, now) {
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
    fn rebuild(&mut self, origin: Origin, now: f64) -> Result<(), BuildError> {
        let mut sim = build(&origin, &self.caps)?;
        if let Some(parallel) = self.parallel {
            sim.set_parallel(parallel);
        }
        self.sim = sim;
        self.origin = origin;
        self.epoch = self.epoch.wrapping_add(1);
        if self.selected.is_some_and(|id| id >= self.sim.scenario().robots.count) {
            self.selected = None;
        }
        self.next_due = now;
        // A frame of the old world must not follow the new map.
        self.latest = None;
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
                // -0.0 is 0: never shown, sent or stored as "-0".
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
    use crate::MemoryLimit;

    fn paused(name: &str) -> Session {
        let mut s = Session::start(Origin::new(Scenario::builtin(name).unwrap()), Caps::default(), 0.0).unwrap();
        while s.next_output().is_some() {}
        s.command_text(r#"{"cmd":"pause"}"#, 1.0);
        while s.next_output().is_some() {}
        s
    }

    fn state(s: &mut Session) -> serde_json::Value {
        let texts: Vec<serde_json::Value> = std::iter::from_fn(|| s.next_output())
            .filter_map(|m| match m {
                Outgoing::Text(t) => Some(serde_json::from_str(&t).unwrap()),
                Outgoing::Binary(_) => None,
            })
            .collect();
        texts.into_iter().rev().find(|v| v["type"] == "state").expect("a state")
    }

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
    fn minus_zero_is_stored_and_sent_as_zero() {
        let mut s = paused("corridor");
        s.command_text(r#"{"cmd":"set","alpha":-0.0,"gamma_goal":-0.0}"#, 2.0);
        let v = state(&mut s);
        assert_eq!(v["note"]["applied"], "live");
        assert!(v["note"]["text"].as_str().unwrap().contains("α = 0,"), "{}", v["note"]);
        for field in ["alpha", "gamma_goal"] {
            let sent = v["params"][field].as_f64().unwrap();
            assert!(sent == 0.0 && sent.is_sign_positive(), "{field}: {sent}");
        }
        let model = s.simulation().scenario().model;
        assert!(model.alpha.is_sign_positive() && model.gamma_goal.is_sign_positive());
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

    #[test]
    fn scenarios_are_checked_against_the_caps() {
        let caps = Caps { max_robots: 40, max_map_cells: 10_000, ..Caps::default() };
        let mut s = Scenario::builtin("corridor").unwrap();
        assert!(check_scenario(&s, None, &caps).is_ok());
        s.robots.count = 41;
        assert!(matches!(check_scenario(&s, None, &caps), Err(BuildError::TooManyRobots { count: 41, cap: 40 })));
        let s = Scenario::builtin("extractor").unwrap();
        assert!(matches!(
            check_scenario(&s, None, &Caps { max_map_cells: 10_000, ..Caps::default() }),
            Err(BuildError::MapTooLarge { cells: 16_000, .. })
        ));
        let mut s = Scenario::builtin("extractor").unwrap();
        s.world.map = MapSpec::File { file: "maps/x.yaml".into() };
        let e = check_scenario(&s, None, &Caps::default()).unwrap_err();
        assert!(e.to_string().contains("maps/x.yaml"), "{e}");
        let mut s = Scenario::builtin("extractor").unwrap();
        s.model.alpha = 2.0;
        assert!(matches!(check_scenario(&s, None, &Caps::default()), Err(BuildError::Scenario(_))));
        assert_eq!(
            check_scenario(&s, None, &Caps::default()).unwrap_err().to_string(),
            "invalid scenario: model.alpha = 2 is out of range: allowed 0 ≤ alpha ≤ 1"
        );
    }

    #[test]
    fn scenarios_are_checked_against_the_memory_limit() {
        let s = Scenario::builtin("extractor").unwrap();
        let caps = Caps { max_memory: MemoryLimit::flag(100_000), ..Caps::default() };
        let e = check_scenario(&s, None, &caps).unwrap_err();
        let (what, bytes) = altruist_sim::scenario::capacity::simulation_estimate(&s, None, 0).unwrap();
        assert!(bytes > 100_000);
        assert_eq!(e.to_string(), MemoryLimit::flag(100_000).check(&what, bytes).unwrap_err().to_string());
        assert!(e.to_string().contains("above --max-memory 100 KB"), "{e}");
        let caps = Caps { max_memory: MemoryLimit::flag(bytes), ..Caps::default() };
        assert!(check_scenario(&s, None, &caps).is_ok());
    }

    #[test]
    fn playing_stops_at_the_horizon_and_continue_passes_it() {
        let mut scenario = Scenario::builtin("corridor").unwrap();
        scenario.steps = 30;
        let mut s = Session::start(Origin::new(scenario), Caps::default(), 0.0).unwrap();
        s.command_text(r#"{"cmd":"speed","steps_per_second":null}"#, 0.0);
        let mut now = 0.0;
        while s.wait_ms(now).is_some() && now < 10_000.0 {
            s.tick(now, || now);
            now += 1.0;
        }
        assert_eq!(s.simulation().step_count(), 30, "stopped at the horizon");
        let v = state(&mut s);
        assert_eq!((v["playing"].clone(), v["note"]["applied"].clone()), (false.into(), "stopped".into()));
        assert_eq!(v["stop"]["reason"], "horizon");
        s.command_text(r#"{"cmd":"continue"}"#, now);
        s.tick(now, || now);
        assert!(s.simulation().step_count() > 30, "continue passes the stop");
    }

    #[test]
    fn exports_name_the_run_and_a_reset_starts_a_new_log() {
        let mut s = paused("corridor");
        s.command_text(r#"{"cmd":"step","count":7}"#, 2.0);
        s.command_text(r#"{"cmd":"export","what":"metrics_csv"}"#, 3.0);
        let texts: Vec<serde_json::Value> = std::iter::from_fn(|| s.next_output())
            .filter_map(|m| if let Outgoing::Text(t) = m { serde_json::from_str(&t).ok() } else { None })
            .collect();
        let export = texts.iter().find(|v| v["type"] == "export").expect("an export");
        assert!(export["file_name"].as_str().unwrap().ends_with("-step7.csv"), "{export}");
        assert_eq!(export["text"].as_str().unwrap().lines().count(), 1 + 8, "a header and steps 0 to 7");
        s.command_text(r#"{"cmd":"reset"}"#, 4.0);
        s.command_text(r#"{"cmd":"export","what":"metrics_csv"}"#, 5.0);
        let csv = std::iter::from_fn(|| s.next_output())
            .filter_map(|m| {
                if let Outgoing::Text(t) = m { serde_json::from_str::<serde_json::Value>(&t).ok() } else { None }
            })
            .find(|v| v["type"] == "export")
            .expect("an export");
        assert_eq!(csv["text"].as_str().unwrap().lines().count(), 2, "the new run's step 0");
    }
}
