//! What a run shows: metrics, per-step frames, and the observer hook that receives them.
//! The recorded run is the contract between the simulator, the renderer and the viewer.

use altruist_model::{Activity, ExtractorTask, Signal};
use glam::Vec2;
use serde::{Deserialize, Serialize};

use crate::Simulation;

/// Reports from a running simulation. Metrics, traces, pictures and the viewer are observers.
pub trait Observer {
    /// Called after every step, with the state at the end of it.
    fn on_step(&mut self, _sim: &Simulation) {}
}

impl Observer for () {}

impl<A: Observer, B: Observer> Observer for (A, B) {
    fn on_step(&mut self, sim: &Simulation) {
        self.0.on_step(sim);
        self.1.on_step(sim);
    }
}

impl<O: Observer> Observer for Option<O> {
    fn on_step(&mut self, sim: &Simulation) {
        if let Some(o) = self {
            o.on_step(sim);
        }
    }
}

impl<O: Observer + ?Sized> Observer for &mut O {
    fn on_step(&mut self, sim: &Simulation) {
        (**self).on_step(sim);
    }
}

/// Number of activity kinds: the seven extractor tasks, altruism and idle.
pub const ACTIVITY_KINDS: usize = 9;

/// The names of the activity kinds, indexed by [`activity_index`].
pub const ACTIVITY_NAMES: [&str; ACTIVITY_KINDS] = [
    "recharge",
    "move-to-base",
    "explore",
    "move-to-mine",
    "load-container",
    "return-to-base",
    "unload",
    "altruism",
    "idle",
];

/// A dense index for an activity: the task id, then altruism (7) and idle (8).
pub fn activity_index(activity: Activity) -> usize {
    match activity {
        Activity::Task(id) if (id as usize) < ExtractorTask::ALL.len() => id as usize,
        Activity::Task(_) | Activity::Idle => 8,
        Activity::Altruism => 7,
    }
}

/// Totals at the end of a step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Steps done.
    pub step: u64,
    /// Material taken out of the mines so far.
    pub extracted: f64,
    /// Material unloaded at the base so far.
    pub delivered: f64,
    /// Material in the robots' containers now.
    pub carried: f64,
    /// Material left in the mines now.
    pub mine_volume_left: f64,
    /// Robot pairs closer than a diameter seen so far (checked at every step; must be 0). A robot
    /// cannot touch an obstacle: start positions and accepted targets are checked free
    /// ([`crate::Simulation::overlaps_now`] counts both kinds for the current state).
    pub overlaps: u64,
    /// Mean `P` over the robots now.
    pub mean_personal: f64,
    /// Mean `I` over the robots now.
    pub mean_interactive: f64,
    /// Robots emitting their signal now.
    pub emitting: u32,
    /// Robots in each activity now, indexed by [`activity_index`].
    pub activities: [u32; ACTIVITY_KINDS],
    /// Robots at some mine now.
    pub at_mines: u32,
    /// The first step at whose end a robot was at a mine.
    pub first_arrival: Option<u64>,
    /// Robots with no energy left.
    pub exhausted: u32,
}

/// One robot in a frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RobotFrame {
    /// Its index.
    pub robot_id: u32,
    /// Centre.
    pub position: Vec2,
    /// Displacement in the last step.
    pub velocity: Vec2,
    /// What it does.
    pub activity: Activity,
    /// `P`.
    pub personal: f32,
    /// `I`, `ΔI` and `S`.
    pub signal: Signal,
    /// Whether `I` is emitted.
    pub emitting: bool,
    /// Energy.
    pub energy: f32,
    /// Load.
    pub load: f32,
}

/// One mine in a frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MineFrame {
    /// Centre.
    pub position: Vec2,
    /// Radius.
    pub radius: f32,
    /// Material left.
    pub volume: f32,
    /// Material at the start.
    pub initial_volume: f32,
}

/// The state of a run at the end of a step: everything a picture or a viewer needs besides the
/// raster ([`Simulation::world`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// Steps done.
    pub step: u64,
    /// The robots.
    pub robots: Vec<RobotFrame>,
    /// The mines.
    pub mines: Vec<MineFrame>,
    /// Base centre.
    pub base_position: Vec2,
    /// Base radius.
    pub base_radius: f32,
    /// Robot radius.
    pub robot_radius: f32,
    /// Signal range.
    pub signal_range: f32,
    /// Totals.
    pub metrics: Metrics,
}

impl Frame {
    /// `Z(X, Y)` of §4.2 at `point`, from this frame's emitted signals.
    pub fn dissatisfaction_at(&self, point: Vec2) -> f32 {
        altruist_model::dissatisfaction_at(
            point,
            self.robots.iter().filter(|r| r.emitting).map(|r| (r.position, r.signal.intensity)),
            self.signal_range,
        )
    }
}

/// An observer that keeps every `every`-th frame (and the last one).
#[derive(Clone, Debug, Default)]
pub struct Recorder {
    /// Keep one frame in this many steps (1 = all).
    pub every: u64,
    /// The frames kept.
    pub frames: Vec<Frame>,
}

impl Recorder {
    /// A recorder keeping one frame in `every` steps.
    pub fn every(every: u64) -> Recorder {
        Recorder { every: every.max(1), frames: Vec::new() }
    }
}

impl Observer for Recorder {
    fn on_step(&mut self, sim: &Simulation) {
        if sim.step_count().is_multiple_of(self.every) {
            self.frames.push(sim.frame());
        }
    }
}

/// An observer that keeps the metrics of every step (for charts).
#[derive(Clone, Debug, Default)]
pub struct MetricsLog {
    /// One entry per step.
    pub steps: Vec<Metrics>,
}

impl Observer for MetricsLog {
    fn on_step(&mut self, sim: &Simulation) {
        self.steps.push(*sim.metrics());
    }
}
