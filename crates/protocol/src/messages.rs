//! The messages between the page and the server (the axum server, or the WebAssembly module in
//! the page's Web Worker, which speaks as one).
//!
//! * **Page → server**: JSON text messages, one [`Command`] each, tagged by `"cmd"`
//!   (`{"cmd":"play"}`, `{"cmd":"set","alpha":0.5}`, …). Unknown commands and unknown fields are
//!   refused; every value is range-checked by [`Command::validate`].
//! * **Server → page**: JSON text messages tagged by `"type"` ([`ServerMessage`]: `hello`, `state`,
//!   `robot`, `error`) and binary messages whose first four bytes say what they are:
//!   [`FRAME_MAGIC`] (a frame, [`encode_frame`]), [`RASTER_MAGIC`] (the map, [`encode_raster`], once
//!   per reset) and [`Z_MAGIC`] (the coarse `Z(X, Y)` grid, [`encode_z_grid`]). Every number is
//!   little-endian.
//!
//! Flow control: the server sends at most [`FRAME_WINDOW`] frames that the page has not
//! acknowledged with `{"cmd":"ack"}`; the page acknowledges a frame once it has drawn it. The
//! simulation keeps stepping meanwhile, and only the latest frame is kept for sending, so a slow
//! page gets fewer frames, never a queue.

use altruist_model::{ModelParams, Vec2, dissatisfaction_grid};
use altruist_sim::{ACTIVITY_KINDS, ACTIVITY_NAMES, Frame, Metrics, Raster, Scenario, activity_index};
use serde::{Deserialize, Deserializer, Serialize};

use crate::Caps;

/// Version of this protocol, sent in the `hello` message.
pub const PROTOCOL_VERSION: u32 = 1;

/// First bytes of a binary frame message.
pub const FRAME_MAGIC: [u8; 4] = *b"ALTF";
/// First bytes of a binary raster (map) message.
pub const RASTER_MAGIC: [u8; 4] = *b"ALTR";
/// First bytes of a binary `Z(X, Y)` grid message.
pub const Z_MAGIC: [u8; 4] = *b"ALTZ";

/// Bytes of a frame's fixed header; mines and robots follow (see [`encode_frame`]).
pub const FRAME_HEADER_BYTES: usize = 152;

/// Frames the server sends ahead of the page's acknowledgements.
pub const FRAME_WINDOW: u32 = 2;

/// Largest `steps_per_second` a page may ask for (`null` asks for as fast as possible).
pub const MAX_STEPS_PER_SECOND: f64 = 10_000.0;
/// Smallest `steps_per_second`: one step every ten seconds. Slower is no use to a viewer, and the
/// interval between two steps must stay a representable duration.
pub const MIN_STEPS_PER_SECOND: f64 = 0.1;
/// Most characters of the page's input quoted back in an error message.
pub const MAX_QUOTED_CHARS: usize = 80;
/// Largest number of steps one `step` command may ask for.
pub const MAX_STEP_COUNT: u32 = 1000;
/// Largest `k` (`model.k_altruism`) a page may set.
pub const MAX_K: f64 = 50.0;
/// Largest `γ1`, `γ2`, `γ3` a page may set.
pub const MAX_GAMMA: f64 = 10.0;
/// Neighbours listed at most in a `robot` message.
pub const MAX_LISTED_NEIGHBOURS: usize = 256;

/// The robot types of the corridor study (§4.2): the model's presets.
pub use altruist_model::RobotType;

/// A change of parameters (`{"cmd":"set", …}`): every field is optional. `alpha`, `k_altruism`,
/// the gammas and `robot_type` apply live, from the next step; `robots` and `seed` apply on the
/// next reset.
#[derive(Clone, Debug, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamChange {
    /// `α` in `[0, 1]`.
    pub alpha: Option<f64>,
    /// `k` of eq. 1 (`model.k_altruism`), in `[0, MAX_K]`.
    pub k_altruism: Option<f64>,
    /// `γ1`, weight of `V_goal`, in `[0, MAX_GAMMA]`.
    pub gamma_goal: Option<f64>,
    /// `γ2`, weight of `V_obs`, in `[0, MAX_GAMMA]`.
    pub gamma_obstacle: Option<f64>,
    /// `γ3`, weight of `V_alt`, in `[0, MAX_GAMMA]`.
    pub gamma_altruism: Option<f64>,
    /// The corridor study's robot type (sets the features).
    pub robot_type: Option<RobotType>,
    /// Number of robots, `1 ..= caps.max_robots`.
    pub robots: Option<u32>,
    /// Seed of the run.
    pub seed: Option<u64>,
}

/// A command from the page.
#[derive(Clone, Debug, PartialEq, Deserialize)]
#[serde(tag = "cmd", rename_all = "snake_case", deny_unknown_fields)]
#[non_exhaustive]
pub enum Command {
    /// Run at the current speed.
    Play {},
    /// Stop stepping.
    Pause {},
    /// Pause, then do `count` steps (default 1, at most [`MAX_STEP_COUNT`]).
    Step {
        /// Steps to do.
        #[serde(default = "one")]
        count: u32,
    },
    /// Rebuild the simulation from its scenario with the pending robot count and seed.
    Reset {},
    /// Set the speed: `steps_per_second` in `[MIN_STEPS_PER_SECOND, MAX_STEPS_PER_SECOND]`, or
    /// `null` for as fast as possible. The field is required: a missing value is an error, not a
    /// request for full speed.
    Speed {
        /// Steps per second, or `None` for as fast as possible.
        #[serde(deserialize_with = "nullable")]
        steps_per_second: Option<f64>,
    },
    /// Play on after a stop (the horizon, or the end of the robots' work): that stop does not
    /// come back until the next reset.
    Continue {},
    /// Ask for a file of the current run: the reply is an `export` message.
    Export {
        /// What to export.
        what: ExportKind,
    },
    /// Change parameters.
    Set(ParamChange),
    /// Switch to a built-in scenario (and reset).
    Scenario {
        /// One of [`Scenario::builtin_names`].
        name: String,
    },
    /// Load a scenario from TOML text (and reset). Map files cannot be loaded this way.
    LoadScenario {
        /// The scenario file's text.
        toml: String,
    },
    /// Switch the `Z(X, Y)` overlay on or off (the server sends the grid with each frame when on).
    Overlay {
        /// Whether to send the `Z` grid.
        z: bool,
    },
    /// Select a robot to follow in `robot` messages, or `None` to stop.
    Inspect {
        /// The robot's index.
        robot: Option<u32>,
    },
    /// The page has drawn a frame: one more may be sent.
    Ack {},
}

fn one() -> u32 {
    1
}

/// A field that must be present but may be `null`.
fn nullable<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
    Option::<f64>::deserialize(d)
}

/// A file the page can ask for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ExportKind {
    /// The current run's metrics, one row per logged step, as CSV.
    MetricsCsv,
    /// The current scenario with the live parameters, as TOML.
    ScenarioToml,
}

/// `text` as quoted in an error message: at most [`MAX_QUOTED_CHARS`] characters, an ellipsis
/// and the full length when cut.
/// Control characters (line breaks) become spaces: a quote stays on one line.
pub fn quote(text: &str) -> String {
    let n = text.chars().count();
    let head: String = text.chars().take(MAX_QUOTED_CHARS).map(|c| if c.is_control() { ' ' } else { c }).collect();
    if n <= MAX_QUOTED_CHARS { head } else { format!("{head}… ({n} characters)") }
}

/// An error message built from a library's text that may quote the input (serde's
/// "unknown variant `…`, expected one of …", a TOML key): the input is the part between the first
/// quote mark and the last "`, expected" (or "\", expected", or the end), and is cut to
/// [`MAX_QUOTED_CHARS`] characters, whatever quote marks it holds itself; the library's words
/// around it stay, each line and the whole text bounded.
pub fn bounded(message: &str) -> String {
    // One pass over the whole text: the input may hold line breaks of its own.
    bounded_line(message)
}

fn bounded_line(line: &str) -> String {
    let (body, position) = match line.rfind(" at line ") {
        Some(at) if line[at..].len() < 40 => line.split_at(at),
        _ => (line, ""),
    };
    let Some(open) = body.find(['`', '"']) else { return clip(body, 4 * MAX_QUOTED_CHARS) + position };
    let q = &body[open..=open];
    let (head, rest) = body.split_at(open + 1);
    let (input, tail) = match rest.rfind(&format!("{q}, expected")) {
        Some(end) => rest.split_at(end),
        None => match rest.rfind(q) {
            Some(end) => rest.split_at(end),
            None => (rest, ""),
        },
    };
    format!("{}{}{}{position}", clip(head, 2 * MAX_QUOTED_CHARS), quote(input), clip(tail, 4 * MAX_QUOTED_CHARS))
}

/// `text` cut to `most` characters, an ellipsis marking the cut.
fn clip(text: &str, most: usize) -> String {
    if text.chars().count() <= most {
        text.to_string()
    } else {
        let head: String = text.chars().take(most).collect();
        format!("{head}…")
    }
}

/// Why a command was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum CommandError {
    /// Not a JSON command this protocol knows.
    #[error("malformed command: {0}")]
    Malformed(String),
    /// Longer than the configured cap.
    #[error("message of {size} bytes is larger than the limit of {limit} bytes")]
    TooLarge {
        /// Its size.
        size: usize,
        /// The cap.
        limit: usize,
    },
    /// A value outside its allowed range.
    #[error("{name} = {value} is out of range: allowed {allowed}")]
    OutOfRange {
        /// The field.
        name: &'static str,
        /// The value, as text.
        value: String,
        /// The allowed range, in words.
        allowed: String,
    },
    /// A binary message: the page sends text only.
    #[error("binary messages are not accepted; send JSON text")]
    Binary,
}

impl CommandError {
    /// The short code sent in the `error` message.
    pub fn code(&self) -> &'static str {
        match self {
            CommandError::Malformed(_) => "malformed",
            CommandError::TooLarge { .. } => "too_large",
            CommandError::OutOfRange { .. } => "out_of_range",
            CommandError::Binary => "binary",
        }
    }
}

fn check_f64(name: &'static str, value: Option<f64>, lo: f64, hi: f64) -> Result<(), CommandError> {
    match value {
        Some(v) if !(v.is_finite() && v >= lo && v <= hi) => {
            Err(CommandError::OutOfRange { name, value: number(v), allowed: format!("{lo} ≤ {name} ≤ {hi}") })
        }
        _ => Ok(()),
    }
}

/// A number as quoted in an error: plain when short, else in exponent form (`1e300`, not 301
/// digits).
fn number(v: f64) -> String {
    let plain = v.to_string();
    if plain.len() <= 24 { plain } else { format!("{v:e}") }
}

impl Command {
    /// Parses one text message, refusing it when it is longer than `caps.max_message_bytes`, is
    /// not a known command, or holds a value out of range.
    pub fn parse(text: &str, caps: &Caps) -> Result<Command, CommandError> {
        if text.len() > caps.max_message_bytes {
            return Err(CommandError::TooLarge { size: text.len(), limit: caps.max_message_bytes });
        }
        let command: Command =
            serde_json::from_str(text).map_err(|e| CommandError::Malformed(bounded(&e.to_string())))?;
        command.validate(caps)?;
        Ok(command)
    }

    /// Checks every value against its range.
    pub fn validate(&self, caps: &Caps) -> Result<(), CommandError> {
        match self {
            Command::Step { count } if *count == 0 || *count > MAX_STEP_COUNT => Err(CommandError::OutOfRange {
                name: "count",
                value: count.to_string(),
                allowed: format!("1 ≤ count ≤ {MAX_STEP_COUNT}"),
            }),
            Command::Speed { steps_per_second: Some(r) }
                if !(r.is_finite() && *r >= MIN_STEPS_PER_SECOND && *r <= MAX_STEPS_PER_SECOND) =>
            {
                Err(CommandError::OutOfRange {
                    name: "steps_per_second",
                    value: number(*r),
                    allowed: format!(
                        "{MIN_STEPS_PER_SECOND} ≤ steps_per_second ≤ {MAX_STEPS_PER_SECOND}, or null for as fast as possible"
                    ),
                })
            }
            Command::Set(change) => {
                check_f64("alpha", change.alpha, 0.0, 1.0)?;
                check_f64("k_altruism", change.k_altruism, 0.0, MAX_K)?;
                check_f64("gamma_goal", change.gamma_goal, 0.0, MAX_GAMMA)?;
                check_f64("gamma_obstacle", change.gamma_obstacle, 0.0, MAX_GAMMA)?;
                check_f64("gamma_altruism", change.gamma_altruism, 0.0, MAX_GAMMA)?;
                match change.robots {
                    Some(n) if n == 0 || n > caps.max_robots => Err(CommandError::OutOfRange {
                        name: "robots",
                        value: n.to_string(),
                        allowed: format!("1 ≤ robots ≤ {} (this server's cap)", caps.max_robots),
                    }),
                    _ => Ok(()),
                }
            }
            Command::Scenario { name } if !Scenario::builtin_names().contains(&name.as_str()) => {
                Err(CommandError::OutOfRange {
                    name: "name",
                    value: format!("{:?}", quote(name)),
                    allowed: format!("one of {}", Scenario::builtin_names().join(", ")),
                })
            }
            _ => Ok(()),
        }
    }
}

/// The model parameters the page controls, as sent in `state` messages.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LiveParams {
    /// `α`.
    pub alpha: f32,
    /// `k` (`model.k_altruism`).
    pub k_altruism: f32,
    /// `γ1`.
    pub gamma_goal: f32,
    /// `γ2`.
    pub gamma_obstacle: f32,
    /// `γ3`.
    pub gamma_altruism: f32,
}

impl From<&ModelParams> for LiveParams {
    fn from(m: &ModelParams) -> Self {
        LiveParams {
            alpha: m.alpha,
            k_altruism: m.k_altruism,
            gamma_goal: m.gamma_goal,
            gamma_obstacle: m.gamma_obstacle,
            gamma_altruism: m.gamma_altruism,
        }
    }
}

/// Changes waiting for the next reset.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pending {
    /// The robot count to build with.
    pub robots: Option<u32>,
    /// The seed to build with.
    pub seed: Option<u64>,
}

/// Size of the world, for the page's view.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorldInfo {
    /// Raster width, cells.
    pub width: u32,
    /// Raster height, cells.
    pub height: u32,
    /// Side of a cell, world units.
    pub cell_size: f32,
}

/// What the last change did.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Note {
    /// `"live"` (from the next step), `"reset"` (waiting for a reset), `"reset-done"` (the
    /// simulation was rebuilt) or `"none"`.
    pub applied: String,
    /// The fields concerned.
    pub fields: Vec<String>,
    /// One line for the page.
    pub text: String,
}

/// Why the simulation stopped by itself.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The scenario's horizon (`steps`) is reached.
    Horizon,
    /// Every robot is out of energy: nothing can move any more.
    OutOfEnergy,
    /// The mines are empty and everything extracted is delivered: the work is done.
    MinesEmpty,
}

impl StopReason {
    /// All reasons.
    pub const ALL: [StopReason; 3] = [StopReason::Horizon, StopReason::OutOfEnergy, StopReason::MinesEmpty];
}

/// A stop of the simulation by itself, with the page's choices: `reset` (run again) or
/// `continue`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Stop {
    /// Why.
    pub reason: StopReason,
    /// The step it stopped at.
    pub step: u64,
    /// One line for the page.
    pub text: String,
}

impl Stop {
    /// The stop that `metrics` of a `robots`-robot run with `horizon` calls for, among the
    /// reasons not yet passed with `continue` (`passed`, indexed like [`StopReason::ALL`]);
    /// `initial_volume` is the mines' volume at the start.
    pub fn check(metrics: &Metrics, robots: u32, horizon: u64, initial_volume: f64, passed: [bool; 3]) -> Option<Stop> {
        let step = metrics.step;
        let delivered = trim(metrics.delivered as f32);
        let (reason, text) = if !passed[1] && robots > 0 && metrics.exhausted >= robots {
            (
                StopReason::OutOfEnergy,
                format!(
                    "all {robots} robots are out of energy at step {step} (delivered {delivered}): nothing moves any more"
                ),
            )
        } else if !passed[2] && initial_volume > 0.0 && metrics.mine_volume_left <= 0.0 && metrics.carried <= 0.0 {
            (
                StopReason::MinesEmpty,
                format!("the mines are empty and everything is delivered ({delivered}) at step {step}"),
            )
        } else if !passed[0] && step >= horizon {
            (StopReason::Horizon, format!("the scenario's horizon of {horizon} steps is reached"))
        } else {
            return None;
        };
        Some(Stop { reason, step, text })
    }
}

/// A parameter value as the page shows it: up to three decimals, no trailing zeros, never "-0".
pub fn trim(v: f32) -> String {
    let s = format!("{v:.3}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s.is_empty() || s == "-" || s == "-0" { "0".into() } else { s.to_string() }
}

/// The one line the page shows for a scenario: its name and robots, then the live parameters.
pub fn describe(scenario: &Scenario) -> String {
    let m = &scenario.model;
    let kind = match RobotType::of(scenario.features) {
        Some(t) => format!("robot type {}", t.name()),
        None => "custom robot type".to_string(),
    };
    format!(
        "{} · {} robots · α = {} · k = {} · γ1 {} γ2 {} γ3 {} · {kind} · seed {} · horizon {} steps",
        scenario.name,
        scenario.robots.count,
        trim(m.alpha),
        trim(m.k_altruism),
        trim(m.gamma_goal),
        trim(m.gamma_obstacle),
        trim(m.gamma_altruism),
        scenario.seed,
        scenario.steps,
    )
}

/// The simulation's state after a command: the server-confirmed values the page shows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct State {
    /// Scenario name.
    pub scenario: String,
    /// One line generated from the live parameters ([`describe`]).
    pub description: String,
    /// The scenario file's own description.
    pub about: String,
    /// The scenario's horizon, steps.
    pub horizon: u64,
    /// Why the simulation stopped by itself, while it stands at that stop.
    pub stop: Option<Stop>,
    /// Increases at every reset; frames carry it too.
    pub epoch: u32,
    /// The world's size.
    pub world: WorldInfo,
    /// Stepping or not.
    pub playing: bool,
    /// Steps per second, `None` = as fast as possible.
    pub steps_per_second: Option<f64>,
    /// Steps done.
    pub step: u64,
    /// The live model parameters.
    pub params: LiveParams,
    /// The corridor robot type the features match, `None` when they match none.
    pub robot_type: Option<RobotType>,
    /// Robots in the running simulation.
    pub robots: u32,
    /// Seed of the running simulation.
    pub seed: u64,
    /// Changes that apply on the next reset.
    pub pending: Pending,
    /// Whether the `Z` grid is sent.
    pub z: bool,
    /// The selected robot.
    pub selected: Option<u32>,
    /// What the command that led to this state did.
    pub note: Option<Note>,
}

/// One robot, as shown by the inspector.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotInfo {
    /// Index.
    pub id: u32,
    /// Step of the frame it comes from.
    pub step: u64,
    /// Task name ([`ACTIVITY_NAMES`]).
    pub task: String,
    /// Activity index.
    pub activity: u8,
    /// Centre.
    pub position: [f32; 2],
    /// `P`.
    pub personal: f32,
    /// `I`.
    pub intensity: f32,
    /// `ΔI`.
    pub variation: f32,
    /// `S(ΔI)`.
    pub sign: f32,
    /// Whether `I` is emitted.
    pub emitting: bool,
    /// Energy.
    pub energy: f32,
    /// Load.
    pub load: f32,
    /// Robots within signal range (at most [`MAX_LISTED_NEIGHBOURS`]).
    pub neighbours: Vec<u32>,
    /// How many robots are within signal range.
    pub neighbour_count: u32,
}

/// Limits the page should know.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CapsInfo {
    /// Largest robot count.
    pub max_robots: u32,
    /// Largest message from the page, bytes.
    pub max_message_bytes: usize,
    /// Largest number of live simulations (tabs).
    pub max_simulations: usize,
    /// Largest `steps_per_second`.
    pub max_steps_per_second: f64,
    /// Largest `k`.
    pub max_k: f64,
    /// Largest `γ`.
    pub max_gamma: f64,
}

/// A JSON message from the server.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case")]
#[non_exhaustive]
pub enum ServerMessage {
    /// First message on a connection.
    Hello {
        /// [`PROTOCOL_VERSION`].
        protocol: u32,
        /// Activity names, indexed like the frames' activity bytes.
        activity_names: Vec<String>,
        /// Their colours, `#rrggbb`.
        activity_colours: Vec<String>,
        /// Built-in scenario names.
        scenarios: Vec<String>,
        /// Robot type names.
        robot_types: Vec<String>,
        /// Map and signal colours, `#rrggbb`, by name (`obstacle`, `free`, `base`, …).
        map_colours: std::collections::BTreeMap<String, String>,
        /// The `Z` overlay's colour stops: `[t, "#rrggbb"]`, `t` from −1 (pit) to +1 (peak).
        surface_stops: Vec<(f32, String)>,
        /// Limits.
        caps: CapsInfo,
    },
    /// The state after a command (and after connecting).
    State(State),
    /// The selected robot, sent with each frame while one is selected.
    Robot(RobotInfo),
    /// A file asked for with `export`.
    Export {
        /// What it is.
        what: ExportKind,
        /// A file name for it.
        file_name: String,
        /// Its MIME type.
        mime: String,
        /// Its text.
        text: String,
    },
    /// A refused command or a failed change; the connection goes on (except after `busy` when
    /// connecting, and `internal`).
    Error {
        /// Short code: `malformed`, `too_large`, `out_of_range`, `binary`, `scenario`, `busy`,
        /// `simulation`, `internal` (the simulation stopped on a bug; the connection closes).
        code: String,
        /// What went wrong.
        message: String,
    },
}

impl ServerMessage {
    /// An `error` message.
    pub fn error(code: &str, message: impl Into<String>) -> ServerMessage {
        ServerMessage::Error { code: code.into(), message: message.into() }
    }

    /// The `hello` message for these caps.
    pub fn hello(caps: &Caps) -> ServerMessage {
        ServerMessage::Hello {
            protocol: PROTOCOL_VERSION,
            activity_names: ACTIVITY_NAMES.iter().map(|s| s.to_string()).collect(),
            activity_colours: crate::ACTIVITY_COLOURS.iter().map(|c| hex(*c)).collect(),
            scenarios: Scenario::builtin_names().iter().map(|s| s.to_string()).collect(),
            robot_types: RobotType::ALL.iter().map(|t| t.name().to_string()).collect(),
            map_colours: {
                let c = crate::MAP_COLOURS;
                [
                    ("obstacle", c.obstacle),
                    ("free", c.free),
                    ("base", c.base),
                    ("base_outline", c.base_outline),
                    ("mine", c.mine),
                    ("mine_empty", c.mine_empty),
                    ("ring_attractive", c.ring_attractive),
                    ("ring_repulsive", c.ring_repulsive),
                ]
                .into_iter()
                .map(|(k, v)| (k.to_string(), hex(v)))
                .collect()
            },
            surface_stops: crate::SURFACE_STOPS.iter().map(|(t, c)| (*t, hex(*c))).collect(),
            caps: CapsInfo {
                max_robots: caps.max_robots,
                max_message_bytes: caps.max_message_bytes,
                max_simulations: caps.max_simulations,
                max_steps_per_second: MAX_STEPS_PER_SECOND,
                max_k: MAX_K,
                max_gamma: MAX_GAMMA,
            },
        }
    }

    /// As JSON text.
    pub fn to_json(&self) -> String {
        // Plain data with string keys and finite numbers: serialising cannot fail.
        serde_json::to_string(self)
            .unwrap_or_else(|_| r#"{"type":"error","code":"internal","message":"encoding"}"#.into())
    }
}

/// `#rrggbb`.
pub fn hex([r, g, b]: [u8; 3]) -> String {
    format!("#{r:02x}{g:02x}{b:02x}")
}

fn put_u32(out: &mut Vec<u8>, v: u32) {
    out.extend_from_slice(&v.to_le_bytes());
}
fn put_f32(out: &mut Vec<u8>, v: f32) {
    out.extend_from_slice(&v.to_le_bytes());
}
fn put_u64(out: &mut Vec<u8>, v: u64) {
    out.extend_from_slice(&v.to_le_bytes());
}
fn put_f64(out: &mut Vec<u8>, v: f64) {
    out.extend_from_slice(&v.to_le_bytes());
}

/// Flag bit of a frame: the simulation is stepping.
pub const FRAME_FLAG_PLAYING: u32 = 1;
/// Flag bit of a frame: the pixel world; each robot fills the map cell whose centre is its
/// position (draw it as that cell).
pub const FRAME_FLAG_PIXEL: u32 = 2;
/// Flag bit of a robot: it emits its `I` signal.
pub const ROBOT_FLAG_EMITTING: u8 = 1;

/// Encodes a frame as a binary message, little-endian:
///
/// | offset | type | field |
/// | --- | --- | --- |
/// | 0 | `[u8; 4]` | `"ALTF"` |
/// | 4 | u32 | epoch (reset counter) |
/// | 8 | u64 | step |
/// | 16 | u32 | robots `n` |
/// | 20 | u32 | mines `m` |
/// | 24 | f32 × 3 | base x, y, radius |
/// | 36 | f32 | robot radius |
/// | 40 | f32 | signal range |
/// | 44 | f32 | mean `P` |
/// | 48 | f32 | mean `I` |
/// | 52 | u32 | robots emitting |
/// | 56 | f64 | delivered |
/// | 64 | f64 | extracted |
/// | 72 | f64 | carried |
/// | 80 | f64 | volume left in the mines |
/// | 88 | u64 | overlaps |
/// | 96 | i64 | first arrival at a mine (−1: none yet) |
/// | 104 | u32 | robots at mines |
/// | 108 | u32 | exhausted robots |
/// | 112 | u32 × 9 | robots per activity |
/// | 148 | u32 | flags (bit 0: playing; bit 1: the pixel world, robots are cells) |
/// | 152 | f32 × 5m | per mine: x, y, radius, volume, initial volume |
/// | … | f32 × 2n | positions x, y |
/// | … | f32 × 2n | velocities (displacement in the last step) x, y |
/// | … | f32 × n | `I` |
/// | … | u8 × n | activity index |
/// | … | u8 × n | flags (bit 0: emitting) |
///
/// ```
/// use altruist_sim::{Scenario, Simulation};
/// use altruist_protocol::{FRAME_HEADER_BYTES, FrameHeader, encode_frame};
///
/// let sim = Simulation::new(&Scenario::builtin("corridor").unwrap()).unwrap();
/// let bytes = encode_frame(&sim.frame(), 3, false);
/// let header = FrameHeader::decode(&bytes).unwrap();
/// assert_eq!((header.epoch, header.step, header.robots), (3, 0, 30));
/// assert_eq!(bytes.len(), FRAME_HEADER_BYTES + 20 * header.mines as usize + 22 * 30);
/// ```
pub fn encode_frame(frame: &Frame, epoch: u32, playing: bool) -> Vec<u8> {
    let n = frame.robots.len();
    let m = frame.mines.len();
    let mut out = Vec::with_capacity(FRAME_HEADER_BYTES + 20 * m + 22 * n);
    let mt = &frame.metrics;
    out.extend_from_slice(&FRAME_MAGIC);
    put_u32(&mut out, epoch);
    put_u64(&mut out, frame.step);
    put_u32(&mut out, n as u32);
    put_u32(&mut out, m as u32);
    put_f32(&mut out, frame.base_position.x);
    put_f32(&mut out, frame.base_position.y);
    put_f32(&mut out, frame.base_radius);
    put_f32(&mut out, frame.robot_radius);
    put_f32(&mut out, frame.signal_range);
    put_f32(&mut out, mt.mean_personal as f32);
    put_f32(&mut out, mt.mean_interactive as f32);
    put_u32(&mut out, mt.emitting);
    put_f64(&mut out, mt.delivered);
    put_f64(&mut out, mt.extracted);
    put_f64(&mut out, mt.carried);
    put_f64(&mut out, mt.mine_volume_left);
    put_u64(&mut out, mt.overlaps);
    out.extend_from_slice(&mt.first_arrival.map_or(-1i64, |s| s.min(i64::MAX as u64) as i64).to_le_bytes());
    put_u32(&mut out, mt.at_mines);
    put_u32(&mut out, mt.exhausted);
    for a in mt.activities {
        put_u32(&mut out, a);
    }
    let pixel = if frame.pixel_world { FRAME_FLAG_PIXEL } else { 0 };
    put_u32(&mut out, if playing { FRAME_FLAG_PLAYING } else { 0 } | pixel);
    debug_assert_eq!(out.len(), FRAME_HEADER_BYTES);
    for mine in &frame.mines {
        for v in [mine.position.x, mine.position.y, mine.radius, mine.volume, mine.initial_volume] {
            put_f32(&mut out, v);
        }
    }
    for r in &frame.robots {
        put_f32(&mut out, r.position.x);
        put_f32(&mut out, r.position.y);
    }
    for r in &frame.robots {
        put_f32(&mut out, r.velocity.x);
        put_f32(&mut out, r.velocity.y);
    }
    for r in &frame.robots {
        put_f32(&mut out, r.signal.intensity);
    }
    out.extend(frame.robots.iter().map(|r| activity_index(r.activity) as u8));
    out.extend(frame.robots.iter().map(|r| if r.emitting { ROBOT_FLAG_EMITTING } else { 0 }));
    out
}

/// The fixed part of a frame, decoded (for tests and tools; the page decodes it in JavaScript).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameHeader {
    /// Reset counter.
    pub epoch: u32,
    /// Steps done.
    pub step: u64,
    /// Robots.
    pub robots: u32,
    /// Mines.
    pub mines: u32,
    /// Mean `P`.
    pub mean_personal: f32,
    /// Mean `I`.
    pub mean_interactive: f32,
    /// Delivered volume.
    pub delivered: f64,
    /// Robots per activity.
    pub activities: [u32; ACTIVITY_KINDS],
    /// Whether the simulation was stepping.
    pub playing: bool,
    /// Whether the world is the pixel world (robots are cells).
    pub pixel: bool,
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?))
}
fn u64_at(b: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_le_bytes(b.get(at..at + 8)?.try_into().ok()?))
}
fn f32_at(b: &[u8], at: usize) -> Option<f32> {
    u32_at(b, at).map(f32::from_bits)
}

impl FrameHeader {
    /// Decodes the header of a frame message; `None` when it is not a whole frame.
    pub fn decode(bytes: &[u8]) -> Option<FrameHeader> {
        if bytes.get(0..4)? != FRAME_MAGIC {
            return None;
        }
        let robots = u32_at(bytes, 16)?;
        let mines = u32_at(bytes, 20)?;
        let want = FRAME_HEADER_BYTES + 20 * mines as usize + 22 * robots as usize;
        if bytes.len() != want {
            return None;
        }
        let mut activities = [0; ACTIVITY_KINDS];
        for (k, a) in activities.iter_mut().enumerate() {
            *a = u32_at(bytes, 112 + 4 * k)?;
        }
        Some(FrameHeader {
            epoch: u32_at(bytes, 4)?,
            step: u64_at(bytes, 8)?,
            robots,
            mines,
            mean_personal: f32_at(bytes, 44)?,
            mean_interactive: f32_at(bytes, 48)?,
            delivered: f64::from_bits(u64_at(bytes, 56)?),
            activities,
            playing: u32_at(bytes, 148)? & FRAME_FLAG_PLAYING != 0,
            pixel: u32_at(bytes, 148)? & FRAME_FLAG_PIXEL != 0,
        })
    }
}

/// Raster encoding: one bit per cell.
pub const RASTER_BITS: u32 = 0;
/// Raster encoding: run lengths.
pub const RASTER_RUNS: u32 = 1;

/// Encodes the map, little-endian: `"ALTR"`, u32 epoch, u32 width, u32 height, f32 cell size,
/// u32 encoding, u32 payload count, then the payload. Cells are taken row-major from row 0 at the
/// bottom. Encoding [`RASTER_RUNS`]: `count` u32 run lengths alternating free, obstacle, free, …
/// (starting with free, possibly 0); [`RASTER_BITS`]: `count` bytes, cell `i` in bit `i % 8` of
/// byte `i / 8`, 1 = obstacle. The server picks the smaller.
pub fn encode_raster(raster: &Raster, epoch: u32) -> Vec<u8> {
    let (w, h) = (raster.width(), raster.height());
    let cells = w as usize * h as usize;
    let mut runs: Vec<u32> = Vec::new();
    let mut bits = vec![0u8; cells.div_ceil(8)];
    let mut current = false;
    let mut run = 0u32;
    let mut i = 0usize;
    for y in 0..h as i64 {
        for x in 0..w as i64 {
            let b = raster.is_blocked(x, y);
            if b {
                bits[i / 8] |= 1 << (i % 8);
            }
            if b != current {
                runs.push(run);
                run = 0;
                current = b;
            }
            run += 1;
            i += 1;
        }
    }
    runs.push(run);
    let (encoding, count, payload_len) = if runs.len() * 4 < bits.len() {
        (RASTER_RUNS, runs.len(), runs.len() * 4)
    } else {
        (RASTER_BITS, bits.len(), bits.len())
    };
    let mut out = Vec::with_capacity(28 + payload_len);
    out.extend_from_slice(&RASTER_MAGIC);
    put_u32(&mut out, epoch);
    put_u32(&mut out, w);
    put_u32(&mut out, h);
    put_f32(&mut out, raster.cell_size());
    put_u32(&mut out, encoding);
    put_u32(&mut out, count as u32);
    if encoding == RASTER_RUNS {
        for r in runs {
            put_u32(&mut out, r);
        }
    } else {
        out.extend_from_slice(&bits);
    }
    out
}

/// A coarse grid of `Z(X, Y)` (§4.2) over the world.
#[derive(Clone, Debug, PartialEq)]
pub struct ZGrid {
    /// Columns.
    pub cols: u32,
    /// Rows (row 0 at the bottom).
    pub rows: u32,
    /// World size covered, from the origin.
    pub size: Vec2,
    /// `Z` at each cell centre, row-major.
    pub values: Vec<f32>,
}

/// Cells of the `Z` grid along the world's longer side.
pub const Z_GRID_LONG_SIDE: u32 = 96;

impl ZGrid {
    /// `Z` sampled at the centres of a grid of about [`Z_GRID_LONG_SIDE`] cells along the longer
    /// side of a `size` world, from `frame`'s emitted signals: each emitter adds
    /// `−I · signal_spread(d, range)` to the cells within its range, so the cost is per emitter,
    /// not per emitter × cell.
    pub fn compute(frame: &Frame, size: Vec2) -> ZGrid {
        let long = size.x.max(size.y).max(f32::MIN_POSITIVE);
        let cols = ((Z_GRID_LONG_SIDE as f32 * size.x / long).round() as u32).clamp(2, Z_GRID_LONG_SIDE);
        let rows = ((Z_GRID_LONG_SIDE as f32 * size.y / long).round() as u32).clamp(2, Z_GRID_LONG_SIDE);
        let cell = Vec2::new(size.x / cols as f32, size.y / rows as f32);
        let emitted = frame.robots.iter().filter(|r| r.emitting).map(|r| (r.position, r.signal.intensity));
        let values = dissatisfaction_grid(cols, rows, cell, emitted, frame.signal_range);
        ZGrid { cols, rows, size, values }
    }
}

/// Encodes a `Z` grid, little-endian: `"ALTZ"`, u32 epoch, u64 step, u32 cols, u32 rows, f32
/// world width, f32 world height, then `cols × rows` f32 row-major from row 0 at the bottom.
pub fn encode_z_grid(grid: &ZGrid, epoch: u32, step: u64) -> Vec<u8> {
    let mut out = Vec::with_capacity(32 + 4 * grid.values.len());
    out.extend_from_slice(&Z_MAGIC);
    put_u32(&mut out, epoch);
    put_u64(&mut out, step);
    put_u32(&mut out, grid.cols);
    put_u32(&mut out, grid.rows);
    put_f32(&mut out, grid.size.x);
    put_f32(&mut out, grid.size.y);
    for v in &grid.values {
        put_f32(&mut out, *v);
    }
    out
}

/// The inspector's view of robot `id` in `frame`, `None` when there is no such robot.
pub fn robot_info(frame: &Frame, id: u32) -> Option<RobotInfo> {
    let r = frame.robots.get(id as usize)?;
    let range2 = frame.signal_range * frame.signal_range;
    let mut neighbours = Vec::new();
    let mut count = 0u32;
    for o in &frame.robots {
        if o.robot_id != id && o.position.distance_squared(r.position) <= range2 {
            count += 1;
            if neighbours.len() < MAX_LISTED_NEIGHBOURS {
                neighbours.push(o.robot_id);
            }
        }
    }
    let activity = activity_index(r.activity);
    Some(RobotInfo {
        id,
        step: frame.step,
        task: ACTIVITY_NAMES[activity].to_string(),
        activity: activity as u8,
        position: [r.position.x, r.position.y],
        personal: r.personal,
        intensity: r.signal.intensity,
        variation: r.signal.variation,
        sign: r.signal.sign,
        emitting: r.emitting,
        energy: r.energy,
        load: r.load,
        neighbours,
        neighbour_count: count,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use altruist_sim::Simulation;

    fn caps() -> Caps {
        Caps::default()
    }

    #[test]
    fn commands_parse_and_unknown_fields_are_refused() {
        let c = caps();
        assert_eq!(Command::parse(r#"{"cmd":"play"}"#, &c), Ok(Command::Play {}));
        assert_eq!(Command::parse(r#"{"cmd":"step"}"#, &c), Ok(Command::Step { count: 1 }));
        assert_eq!(
            Command::parse(r#"{"cmd":"speed","steps_per_second":null}"#, &c),
            Ok(Command::Speed { steps_per_second: None })
        );
        assert_eq!(
            Command::parse(r#"{"cmd":"set","alpha":0.25}"#, &c),
            Ok(Command::Set(ParamChange { alpha: Some(0.25), ..ParamChange::default() }))
        );
        assert_eq!(
            Command::parse(r#"{"cmd":"set","robot_type":"altruism-goal"}"#, &c),
            Ok(Command::Set(ParamChange { robot_type: Some(RobotType::AltruismGoal), ..ParamChange::default() }))
        );
        for bad in [
            r#"{"cmd":"play","x":1}"#,
            r#"{"cmd":"set","alpha":0.5,"beta":1}"#,
            r#"{"cmd":"fly"}"#,
            r#"{"alpha":0.5}"#,
            r#"{"cmd":"set","alpha":"high"}"#,
            r#"{"cmd":"set","alpha":NaN}"#,
            r#"{"cmd":"set","alpha":1e999}"#,
            r#"[1,2]"#,
            "not json",
        ] {
            let e = Command::parse(bad, &c).unwrap_err();
            assert_eq!(e.code(), "malformed", "{bad}: {e}");
        }
    }

    #[test]
    fn errors_quote_at_most_80_characters_whatever_the_input_holds() {
        let c = caps();
        let long = "ab`c\\\"d\\n, expected ".repeat(500);
        for text in [
            format!(r#"{{"cmd":"{long}"}}"#),
            format!(r#"{{"cmd":"play","{long}":1}}"#),
            format!(r#"{{"cmd":"set","robot_type":"{long}"}}"#),
            format!(r#"{{"cmd":"set","alpha":"{long}"}}"#),
            format!(r#"{{"cmd":"scenario","name":"{long}"}}"#),
        ] {
            let e = Command::parse(&text, &c).unwrap_err().to_string();
            // The input's pattern repeats every 21 characters: 100 of them would be 5 copies.
            let copies = e.matches("d, expected ").count();
            assert!(copies <= 5, "{copies} copies in {} chars: {e}", e.chars().count());
            assert!(e.chars().count() <= 700, "{e}");
        }
        let e = Command::parse(r#"{"cmd":"fly"}"#, &c).unwrap_err().to_string();
        assert!(e.contains("unknown variant `fly`, expected one of `play`"), "{e}");
        assert!(e.ends_with("column 12"), "{e}");
        assert_eq!(bounded("plain words"), "plain words");
    }

    #[test]
    fn out_of_range_values_are_refused() {
        let c = Caps { max_robots: 100, ..caps() };
        for bad in [
            r#"{"cmd":"set","alpha":1.5}"#,
            r#"{"cmd":"set","alpha":-0.1}"#,
            r#"{"cmd":"set","robots":101}"#,
            r#"{"cmd":"set","robots":0}"#,
            r#"{"cmd":"set","gamma_goal":11}"#,
            r#"{"cmd":"speed","steps_per_second":0}"#,
            r#"{"cmd":"step","count":0}"#,
            r#"{"cmd":"scenario","name":"nowhere"}"#,
        ] {
            let e = Command::parse(bad, &c).unwrap_err();
            assert_eq!(e.code(), "out_of_range", "{bad}: {e}");
        }
        let big = format!(r#"{{"cmd":"load_scenario","toml":"{}"}}"#, "x".repeat(c.max_message_bytes));
        assert_eq!(Command::parse(&big, &c).unwrap_err().code(), "too_large");
    }

    #[test]
    fn frame_header_round_trips() {
        let mut sim = Simulation::new(&Scenario::builtin("extractor").unwrap()).unwrap();
        sim.run(5, &mut ());
        let f = sim.frame();
        let bytes = encode_frame(&f, 7, true);
        let h = FrameHeader::decode(&bytes).unwrap();
        assert_eq!((h.epoch, h.step, h.robots, h.mines, h.playing), (7, 5, 50, 3, true));
        assert_eq!(h.activities, f.metrics.activities);
        assert_eq!(h.mean_personal, f.metrics.mean_personal as f32);
        assert!(FrameHeader::decode(&bytes[..bytes.len() - 1]).is_none());
        // The first robot's x sits right after the mines.
        let at = FRAME_HEADER_BYTES + 20 * 3;
        assert_eq!(f32_at(&bytes, at), Some(f.robots[0].position.x));
    }

    #[test]
    fn a_pixel_world_frame_says_so_in_its_flags_and_keeps_its_layout() {
        let mut s = Scenario::builtin("corridor").unwrap();
        s.world.physics = altruist_sim::PhysicsKind::Continuous;
        let discs = encode_frame(&Simulation::new(&s).unwrap().frame(), 1, false);
        s.world.physics = altruist_sim::PhysicsKind::Pixel;
        let sim = Simulation::new(&s).unwrap();
        let f = sim.frame();
        let bytes = encode_frame(&f, 1, true);
        assert_eq!(bytes.len(), discs.len());
        let h = FrameHeader::decode(&bytes).unwrap();
        assert!(h.pixel && h.playing);
        assert_eq!(u32_at(&bytes, 148), Some(FRAME_FLAG_PLAYING | FRAME_FLAG_PIXEL));
        assert!(!FrameHeader::decode(&discs).unwrap().pixel);
        // Positions are cell centres.
        let x = f32_at(&bytes, FRAME_HEADER_BYTES + 20).unwrap();
        assert_eq!(x.fract(), 0.5);
    }

    fn decode_raster(bytes: &[u8]) -> (u32, u32, Vec<bool>) {
        let (w, h) = (u32_at(bytes, 8).unwrap(), u32_at(bytes, 12).unwrap());
        let enc = u32_at(bytes, 20).unwrap();
        let count = u32_at(bytes, 24).unwrap() as usize;
        let mut cells = Vec::new();
        if enc == RASTER_RUNS {
            let mut b = false;
            for k in 0..count {
                let run = u32_at(bytes, 28 + 4 * k).unwrap();
                cells.extend(std::iter::repeat_n(b, run as usize));
                b = !b;
            }
        } else {
            for i in 0..(w * h) as usize {
                cells.push(bytes[28 + i / 8] >> (i % 8) & 1 == 1);
            }
        }
        (w, h, cells)
    }

    #[test]
    fn rasters_round_trip_in_both_encodings() {
        // The extractor's large free areas are cheaper as runs; the small corridor may go either way.
        for (name, enc) in [("extractor", Some(RASTER_RUNS)), ("corridor", None)] {
            let sim = Simulation::new(&Scenario::builtin(name).unwrap()).unwrap();
            let r = &sim.world().raster;
            let bytes = encode_raster(r, 1);
            if let Some(enc) = enc {
                assert_eq!(u32_at(&bytes, 20), Some(enc), "{name}");
            }
            let (w, h, cells) = decode_raster(&bytes);
            assert_eq!((w, h), (r.width(), r.height()));
            for y in 0..h {
                for x in 0..w {
                    assert_eq!(cells[(y * w + x) as usize], r.is_blocked(x as i64, y as i64));
                }
            }
        }
        // A checkerboard is cheaper as bits.
        let rows: Vec<String> =
            (0..8).map(|y| (0..16).map(|x| if (x + y) % 2 == 0 { '#' } else { '.' }).collect()).collect();
        let r = Raster::from_ascii(&rows, 1.0).unwrap();
        let bytes = encode_raster(&r, 0);
        assert_eq!(u32_at(&bytes, 20), Some(RASTER_BITS));
        let (w, _, cells) = decode_raster(&bytes);
        for (i, c) in cells.iter().enumerate() {
            assert_eq!(*c, r.is_blocked((i as u32 % w) as i64, (i as u32 / w) as i64));
        }
    }

    #[test]
    fn z_grid_matches_the_model() {
        let mut sim = Simulation::new(&Scenario::builtin("extractor").unwrap()).unwrap();
        sim.run(20, &mut ());
        let mut f = sim.frame();
        // Emitters of both signs, whatever the dynamics did, one of them off the map's edge.
        for (k, r) in f.robots.iter_mut().enumerate().take(12) {
            r.emitting = k % 3 != 0;
            r.signal.intensity = if k % 2 == 0 { 0.8 } else { -0.6 };
        }
        f.robots[1].position = Vec2::new(1.0, 99.0);
        let size = sim.world().raster.world_size();
        let g = ZGrid::compute(&f, size);
        assert_eq!((g.cols, g.rows), (96, 60));
        let (cw, ch) = (size.x / g.cols as f32, size.y / g.rows as f32);
        let mut nonzero = 0;
        for j in 0..g.rows {
            for i in 0..g.cols {
                let c = Vec2::new((i as f32 + 0.5) * cw, (j as f32 + 0.5) * ch);
                let want = f.dissatisfaction_at(c);
                let got = g.values[(j * g.cols + i) as usize];
                assert!((want - got).abs() < 1e-4, "({i},{j}): {got} vs {want}");
                nonzero += (got != 0.0) as u32;
            }
        }
        assert!(nonzero > 0);
        let bytes = encode_z_grid(&g, 2, f.step);
        assert_eq!(bytes.len(), 32 + 4 * 96 * 60);
    }

    #[test]
    fn robot_info_lists_neighbours_in_range() {
        let sim = Simulation::new(&Scenario::builtin("extractor").unwrap()).unwrap();
        let f = sim.frame();
        let info = robot_info(&f, 0).unwrap();
        let want = f.robots[1..].iter().filter(|o| o.position.distance(f.robots[0].position) <= f.signal_range).count();
        assert_eq!(info.neighbour_count as usize, want);
        assert_eq!(info.task, "explore");
        assert!(robot_info(&f, 50).is_none());
    }
}
