//! One tab's simulation: a loop on a blocking thread that takes commands, steps at the requested
//! rate and publishes the latest frame.

use std::sync::Arc;
use std::sync::mpsc::{Receiver, RecvTimeoutError, TryRecvError};
use std::time::{Duration, Instant};

use altruist_model::ModelParams;
use altruist_sim::{Raster, Scenario, Simulation};
use axum::body::Bytes;
use tokio::sync::{mpsc, watch};

use crate::protocol::{
    Command, LiveParams, Note, ParamChange, Pending, RobotType, ServerMessage, State, WorldInfo, ZGrid, encode_frame,
    encode_raster, encode_z_grid, robot_info,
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
    };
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
        if s.playing && s.next_due <= now {
            s.advance(now);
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

    /// Steps while playing: one step at a set rate, a chunk of about [`CHUNK`] flat out.
    fn advance(&mut self, now: Instant) {
        match self.rate {
            Some(rate) => {
                self.sim.step(&mut ());
                self.next_due += Duration::from_secs_f64(1.0 / rate);
                // Too slow for the rate: do not try to catch up a backlog.
                if self.next_due + Duration::from_millis(250) < Instant::now() {
                    self.next_due = Instant::now();
                }
            }
            None => {
                loop {
                    self.sim.step(&mut ());
                    if now.elapsed() >= CHUNK {
                        break;
                    }
                }
                self.next_due = Instant::now();
            }
        }
        self.dirty = true;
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
            description: sc.description.clone(),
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
            Command::Play {} => {
                self.playing = true;
                self.next_due = Instant::now();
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
                        if !self.send_error("simulation", format!("reset failed: {e}")) {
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
                    if !self.send_error("scenario", format!("no built-in scenario named {name:?}")) {
                        return false;
                    }
                    None
                }
            },
            Command::LoadScenario { toml } => match Scenario::from_toml_str(&toml) {
                Ok(scenario) => {
                    let text = format!("scenario {} loaded from a file", scenario.name);
                    self.load(Origin { scenario, raster: None }, text)
                }
                Err(e) => {
                    if !self.send_error("scenario", format!("the scenario file is not valid: {e}")) {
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

    /// Switches to a new scenario; the note, or `None` after sending an error.
    fn load(&mut self, origin: Origin, text: String) -> Option<Note> {
        self.pending = Pending::default();
        match self.rebuild(origin) {
            Ok(()) => Some(Note { applied: "reset-done".into(), fields: vec!["scenario".into()], text }),
            Err(e) => {
                self.send_error("scenario", e.to_string());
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

#[cfg(test)]
mod tests {
    use super::trim;

    #[test]
    fn values_are_trimmed() {
        assert_eq!(trim(0.5), "0.5");
        assert_eq!(trim(0.35), "0.35");
        assert_eq!(trim(2.0), "2");
        assert_eq!(trim(0.0), "0");
        assert_eq!(trim(0.1234), "0.123");
    }
}
