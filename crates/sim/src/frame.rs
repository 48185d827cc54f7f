//! What a run shows: per-step frames, and the observer hook that receives them. The recorded run
//! is the contract between the simulator, the renderer and the viewer; a frame is the extractor
//! robots' (energy, load, mines), other behaviours are read through `Simulation::robots`.

use altruist_model::{Activity, Signal};
use glam::Vec2;
use serde::{Deserialize, Serialize};

use crate::Simulation;
use crate::behaviour::Behaviour;
use crate::extractor::{Extractor, Metrics};

/// Reports from a running simulation of robots of behaviour `B`. Metrics, traces, pictures and
/// the viewer are observers.
pub trait Observer<B: Behaviour = Extractor> {
    /// Called after every step, with the state at the end of it.
    fn on_step(&mut self, _sim: &Simulation<B>) {}
}

impl<B: Behaviour> Observer<B> for () {}

impl<B: Behaviour, X: Observer<B>, Y: Observer<B>> Observer<B> for (X, Y) {
    fn on_step(&mut self, sim: &Simulation<B>) {
        self.0.on_step(sim);
        self.1.on_step(sim);
    }
}

impl<B: Behaviour, O: Observer<B>> Observer<B> for Option<O> {
    fn on_step(&mut self, sim: &Simulation<B>) {
        if let Some(o) = self {
            o.on_step(sim);
        }
    }
}

impl<B: Behaviour, O: Observer<B> + ?Sized> Observer<B> for &mut O {
    fn on_step(&mut self, sim: &Simulation<B>) {
        (**self).on_step(sim);
    }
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
    /// The run is on the pixel world (`world.physics = "pixel"`): each robot fills the map cell
    /// it stands on, and pictures draw it as that cell. (default: false)
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub pixel_world: bool,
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

impl<B: crate::ExtractorRobots> Observer<B> for Recorder {
    fn on_step(&mut self, sim: &Simulation<B>) {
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

impl<B: crate::ExtractorRobots> Observer<B> for MetricsLog {
    fn on_step(&mut self, sim: &Simulation<B>) {
        self.steps.push(*sim.metrics());
    }
}
