//! What a run of extractor robots shows: per-step frames and the observers that record them. The
//! recorded run is the contract between the simulator, the renderer and the viewer; a frame is the
//! extractor robots' (energy, load, mines), other behaviours are read through
//! `Simulation::robots`.

use altruist_model::{Activity, Signal};
use glam::Vec2;
use serde::{Deserialize, Serialize};

use crate::behaviours::extractor::{Extractor, ExtractorState, Metrics};
use crate::scenario::PhysicsKind;
use crate::space::raster::Raster;
use crate::step::behaviour::Behaviour;
use crate::step::sim::{Observer, Simulation};
use crate::{Scenario, SimError};

impl Simulation<Extractor> {
    /// A simulation of the extractor robots of `scenario`, whose map must be built in (extractor,
    /// corridor, ASCII).
    pub fn new(scenario: &Scenario) -> Result<Simulation<Extractor>, SimError> {
        Simulation::with_behaviour(scenario, Extractor::new(scenario))
    }

    /// A simulation of the extractor robots of `scenario` on `raster` (a loaded map file).
    pub fn with_raster(scenario: &Scenario, raster: Raster) -> Result<Simulation<Extractor>, SimError> {
        Simulation::with_behaviour_on(scenario, raster, Extractor::new(scenario))
    }
}

impl<B: ExtractorRobots> Simulation<B> {
    /// The state at the end of the last step, robots in id order.
    pub fn frame(&self) -> Frame {
        let robots = self.robots();
        let (world, scenario) = (self.world(), self.scenario());
        Frame {
            step: self.step_count(),
            robots: robots
                .by_id()
                .enumerate()
                .map(|(robot_id, (position, s, own))| RobotFrame {
                    robot_id: robot_id as u32,
                    position,
                    velocity: s.velocity,
                    activity: s.activity,
                    personal: s.personal,
                    signal: s.signal,
                    emitting: s.emitting,
                    energy: own.energy,
                    load: own.load,
                })
                .collect(),
            mines: world
                .mines
                .iter()
                .map(|m| MineFrame {
                    position: m.position,
                    radius: m.radius,
                    volume: m.volume,
                    initial_volume: m.initial_volume,
                })
                .collect(),
            base_position: world.base.position,
            base_radius: world.base.radius,
            robot_radius: scenario.robots.radius,
            signal_range: scenario.robots.signal_range,
            pixel_world: scenario.world.physics == PhysicsKind::Pixel,
            metrics: *self.metrics(),
        }
    }
}

/// Robots that are extractor robots of §4.1 to the outside (their state and metrics): the paper's
/// and ORCA's. Frames, pictures and series are drawn from any of them.
pub trait ExtractorRobots: Behaviour<State = ExtractorState, Metrics = Metrics> {}

impl<B: Behaviour<State = ExtractorState, Metrics = Metrics>> ExtractorRobots for B {}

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

impl<B: ExtractorRobots> Observer<B> for Recorder {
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

impl<B: ExtractorRobots> Observer<B> for MetricsLog {
    fn on_step(&mut self, sim: &Simulation<B>) {
        self.steps.push(*sim.metrics());
    }
}
