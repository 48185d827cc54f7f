//! One tab's simulation driven from outside: the same commands, replies and frames as the
//! server's session (`crates/viewer/src/session.rs`), without its thread, channels or clock. The
//! host (the Web Worker) passes each command and the current time in milliseconds, calls
//! [`Bench::tick`] when [`Bench::wait_ms`] says, and sends on whatever [`Bench::next_message`]
//! yields.

use std::collections::VecDeque;

use altruist_model::ModelParams;
use altruist_sim::{MapSpec, Scenario, SimError, Simulation};

use crate::Caps;
use crate::protocol::{
    Command, CommandError, FRAME_WINDOW, LiveParams, Note, ParamChange, Pending, RobotType, ServerMessage, State,
    WorldInfo, ZGrid, describe, encode_frame, encode_raster, encode_z_grid, robot_info,
};

/// Flat out, step this long (ms) between two looks at the commands, as the server does.
const CHUNK_MS: f64 = 10.0;
/// Publish frames at most this often while running, ms.
const PUBLISH_INTERVAL_MS: f64 = 15.0;
/// When too slow for the rate by more than this (ms), drop the backlog instead of catching up.
const BACKLOG_MS: f64 = 250.0;
/// The default speed, steps per second (the server's).
pub const DEFAULT_RATE: f64 = 30.0;

/// A message for the page, in order.
#[derive(Clone, Debug, PartialEq)]
pub enum Outgoing {
    /// JSON text.
    Text(String),
    /// A binary message: the map, a frame or the `Z` grid.
    Binary(Vec<u8>),
}

/// The latest frame and what goes with it.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Published {
    /// The encoded frame.
    pub frame: Vec<u8>,
    /// The `Z` grid, when the overlay is on.
    pub z: Option<Vec<u8>>,
    /// The selected robot, as a JSON `robot` message.
    pub robot: Option<String>,
}

/// Why a scenario cannot run in the page.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum BenchError {
    /// The scenario is not valid.
    #[error("invalid scenario: {0}")]
    Scenario(String),
    /// The scenario's map is a file, which the page cannot read.
    #[error(
        "the scenario's map is a file ({0}); the page without a server cannot load map files: use `altruist serve --scenario FILE`"
    )]
    MapFile(String),
    /// More robots than the cap.
    #[error("{count} robots is above this page's cap of {cap}")]
    TooManyRobots {
        /// Asked for.
        count: u32,
        /// The cap.
        cap: u32,
    },
    /// A map larger than the cap.
    #[error("a map of {cells} cells is above this page's cap of {cap} cells")]
    MapTooLarge {
        /// Cells asked for.
        cells: u64,
        /// The cap.
        cap: u64,
    },
    /// The simulation could not be built.
    #[error("cannot build the simulation: {0}")]
    Simulation(#[from] SimError),
}

/// Cells of the map `spec` describes, or `None` for a map file.
fn map_cells(spec: &MapSpec) -> Option<u64> {
    match spec {
        MapSpec::Extractor { tiles_x, tiles_y } => {
            let (tw, th) = altruist_sim::scenario::EXTRACTOR_TILE;
            Some(*tiles_x as u64 * tw as u64 * *tiles_y as u64 * th as u64)
        }
        MapSpec::Corridor { length, width } => Some((*length as u64 + 2) * (*width as u64 + 2)),
        MapSpec::Ascii { rows, .. } => Some(rows.len() as u64 * rows.first().map_or(0, |r| r.chars().count() as u64)),
        _ => None,
    }
}

/// Builds the simulation of `scenario` after checking it against `caps`; single-threaded, as a
/// page has no threads (the results are the same to the bit).
fn build(scenario: &Scenario, caps: &Caps) -> Result<Simulation, BenchError> {
    scenario.validate().map_err(|e| BenchError::Scenario(e.to_string()))?;
    if scenario.robots.count > caps.max_robots {
        return Err(BenchError::TooManyRobots { count: scenario.robots.count, cap: caps.max_robots });
    }
    let Some(cells) = map_cells(&scenario.world.map) else {
        let file = match &scenario.world.map {
            MapSpec::File { file } => file.clone(),
            _ => String::from("unknown"),
        };
        return Err(BenchError::MapFile(file));
    };
    if cells > caps.max_map_cells {
        return Err(BenchError::MapTooLarge { cells, cap: caps.max_map_cells });
    }
    let mut sim = Simulation::new(scenario)?;
    sim.set_parallel(false);
    Ok(sim)
}

/// One tab's simulation and the state the page sees.
pub struct Bench {
    caps: Caps,
    origin: Scenario,
    sim: Simulation,
    epoch: u32,
    playing: bool,
    rate: Option<f64>,
    pending: Pending,
    z: bool,
    selected: Option<u32>,
    out: VecDeque<Outgoing>,
    latest: Option<Published>,
    credits: u32,
    next_due: f64,
    last_publish: Option<f64>,
    dirty: bool,
}

impl Bench {
    /// A bench running `scenario` from time `now` (ms), playing at [`DEFAULT_RATE`]; its first
    /// messages (`hello`, the map, `state`) and first frame are queued.
    pub fn new(scenario: Scenario, caps: Caps, now: f64) -> Result<Bench, BenchError> {
        let sim = build(&scenario, &caps)?;
        let mut bench = Bench {
            caps,
            origin: scenario,
            sim,
            epoch: 1,
            playing: true,
            rate: Some(DEFAULT_RATE),
            pending: Pending::default(),
            z: false,
            selected: None,
            out: VecDeque::new(),
            latest: None,
            credits: FRAME_WINDOW,
            next_due: now,
            last_publish: None,
            dirty: true,
        };
        bench.text(ServerMessage::hello(&caps));
        bench.send_world();
        bench.send_state(None);
        bench.publish(now);
        Ok(bench)
    }

    /// The running simulation.
    pub fn simulation(&self) -> &Simulation {
        &self.sim
    }

    /// Steps done since the last reset.
    pub fn step_count(&self) -> u64 {
        self.sim.step_count()
    }

    /// Handles one message from the page at time `now` (ms): a refused one queues an `error`
    /// message, as the server's connection does.
    pub fn command(&mut self, text: &str, now: f64) {
        match Command::parse(text, &self.caps) {
            Ok(Command::Ack {}) => self.credits = (self.credits + 1).min(FRAME_WINDOW),
            Ok(command) => {
                self.handle(command, now);
                if !self.playing && self.dirty {
                    self.publish(now);
                }
            }
            Err(e) => self.error(&e),
        }
    }

    /// Steps if a step is due at `now` (ms) and publishes a frame if one is due. `clock` tells
    /// the time while running flat out, which stops after about 10 ms.
    pub fn tick(&mut self, now: f64, mut clock: impl FnMut() -> f64) {
        if self.playing && self.next_due <= now {
            match self.rate {
                Some(rate) => {
                    self.sim.step(&mut ());
                    self.next_due += 1000.0 / rate;
                    let after = clock();
                    if self.next_due + BACKLOG_MS < after {
                        self.next_due = after;
                    }
                }
                None => {
                    loop {
                        self.sim.step(&mut ());
                        if clock() - now >= CHUNK_MS {
                            break;
                        }
                    }
                    self.next_due = clock();
                }
            }
            self.dirty = true;
        }
        let now = clock();
        if self.dirty && (!self.playing || self.last_publish.is_none_or(|t| now - t >= PUBLISH_INTERVAL_MS)) {
            self.publish(now);
        }
    }

    /// Milliseconds from `now` until [`Bench::tick`] has work, `None` when only a command can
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

    /// The next message for the page: replies in order, then the latest frame (with its `Z` grid
    /// and `robot` message) while the page has acknowledged enough frames.
    pub fn next_message(&mut self) -> Option<Outgoing> {
        if self.out.is_empty()
            && self.credits > 0
            && let Some(p) = self.latest.take()
        {
            self.credits -= 1;
            self.out.push_back(Outgoing::Binary(p.frame));
            if let Some(z) = p.z {
                self.out.push_back(Outgoing::Binary(z));
            }
            if let Some(robot) = p.robot {
                self.out.push_back(Outgoing::Text(robot));
            }
        }
        self.out.pop_front()
    }

    fn text(&mut self, message: ServerMessage) {
        self.out.push_back(Outgoing::Text(message.to_json()));
    }

    fn error(&mut self, e: &CommandError) {
        self.text(ServerMessage::error(e.code(), e.to_string()));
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
            // The worker does not stop at the horizon by itself yet (the served viewer does).
            stop: None,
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

    fn send_error(&mut self, code: &str, message: impl Into<String>) {
        self.text(ServerMessage::error(code, message));
    }

    fn handle(&mut self, command: Command, now: f64) {
        self.dirty = true;
        let note = match command {
            Command::Play {} => {
                self.playing = true;
                self.next_due = now;
                None
            }
            Command::Pause {} => {
                self.playing = false;
                None
            }
            Command::Step { count } => {
                self.playing = false;
                for _ in 0..count {
                    self.sim.step(&mut ());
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
                        text = format!("{text} with {} robots (this page's cap)", self.caps.max_robots);
                    }
                    self.load(scenario, text, now)
                }
                None => {
                    self.send_error("scenario", format!("no built-in scenario named {name:?}"));
                    None
                }
            },
            Command::LoadScenario { toml } => match Scenario::from_toml_str(&toml) {
                Ok(scenario) => {
                    let text = format!("scenario {} loaded from a file", scenario.name);
                    self.load(scenario, text, now)
                }
                Err(e) => {
                    self.send_error("scenario", format!("the scenario file is not valid: {e}"));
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
            #[allow(unreachable_patterns)]
            _ => {
                self.send_error("malformed", "this page does not handle that command");
                return;
            }
        };
        self.send_state(note);
    }

    fn reset(&mut self, now: f64) -> Option<Note> {
        let mut origin = self.origin.clone();
        let model = self.sim.scenario().model;
        let features = self.sim.scenario().features;
        if let Some(n) = self.pending.robots {
            origin.set_robot_count(n);
        }
        if let Some(seed) = self.pending.seed {
            origin.seed = seed;
        }
        // Live changes survive a reset (set_robot_count may rebuild the scenario).
        origin.model = model;
        origin.features = features;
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
                self.send_error("simulation", format!("reset failed: {e}"));
                None
            }
        }
    }

    /// Switches to a new scenario; the note, or `None` after queueing an error.
    fn load(&mut self, scenario: Scenario, text: String, now: f64) -> Option<Note> {
        self.pending = Pending::default();
        match self.rebuild(scenario, now) {
            Ok(()) => Some(Note { applied: "reset-done".into(), fields: vec!["scenario".into()], text }),
            Err(e) => {
                self.send_error("scenario", e.to_string());
                None
            }
        }
    }

    /// Rebuilds the simulation from `origin`; on failure the old one goes on.
    fn rebuild(&mut self, origin: Scenario, now: f64) -> Result<(), BenchError> {
        self.sim = build(&origin, &self.caps)?;
        self.origin = origin;
        self.epoch = self.epoch.wrapping_add(1);
        if self.selected.is_some_and(|id| id >= self.sim.scenario().robots.count) {
            self.selected = None;
        }
        self.next_due = now;
        // A frame of the old world must not follow the new map.
        self.latest = None;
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
                *slot = v as f32;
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

/// A parameter value as the page shows it: up to three decimals, no trailing zeros.
fn trim(v: f32) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() || s == "-" { "0".into() } else { s.to_string() }
}
