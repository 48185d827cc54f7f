//! The simulator of the satisfaction–altruism robots: a raster world, robots as discs in
//! continuous 2-D space that never overlap an obstacle or each other, a uniform neighbour grid, and
//! a synchronous step (sense → decide → move → update) that reports through an [`Observer`].
//!
//! The model itself (Algorithm 1, eq. 1–2, `P` and `I`) lives in `altruist-model`; this crate runs
//! it for many robots. It does no file I/O: map files are read by `altruist-maps`.
//!
//! ```
//! use altruist_sim::{Scenario, Simulation};
//!
//! let mut scenario = Scenario::builtin("extractor").unwrap();
//! scenario.robots.count = 10;
//! let mut sim = Simulation::new(&scenario).unwrap();
//! sim.run(50, &mut ());
//! assert_eq!(sim.step_count(), 50);
//! assert_eq!(sim.metrics().overlaps, 0);
//! ```

#![forbid(unsafe_code)]
#![cfg_attr(not(test), deny(clippy::unwrap_used))]
#![warn(missing_docs)]

pub mod avoidance;
pub mod batch;
pub mod behaviour;
pub mod capacity;
pub mod exact;
pub mod explain;
pub mod extractor;
pub mod frame;
pub mod grid;
mod ids;
mod map_size;
pub mod metrics;
pub mod orca;
pub mod overrides;
pub mod physics;
mod placement;
pub mod raster;
pub mod robot;
mod robot_kind;
mod robots;
pub mod scenario;
pub mod seeding;
mod sense;
mod sim;
mod update;
pub mod world;

pub use avoidance::{Avoidance, WithAvoidance};
pub use batch::{CandidateLanes, SenseBatch};
pub use behaviour::{
    Behaviour, Effects, Env, ExchangeRobots, LANES, LaneRobots, Moved, Neighbour, NeighbourLanes, Neighbours, Sensing,
    f32x8, lane_sum,
};
pub use extractor::{
    ACTIVITY_KINDS, ACTIVITY_NAMES, Extractor, ExtractorScratch, ExtractorState, ExtractorTally, Metrics, NO_MINE,
    activity_index,
};
pub use frame::{Frame, MetricsLog, MineFrame, Observer, Recorder, RobotFrame};
pub use grid::NeighbourGrid;
pub use ids::{RobotId, Slot};
pub use metrics::{Merge, SwarmMetrics};
pub use orca::OrcaParams;
pub use physics::{Aim, ContinuousDiscs, MoveContext, MoveOutcome, MoveRequest, Physics};
pub use raster::{Raster, RasterError};
pub use robot::{ROBOT_MAX_TASKS, Robot};
pub use robot_kind::{ORCA_FEATURES, RobotKind, features_conflict};
pub use robots::{RobotState, RobotsView};
pub use scenario::{
    BaseSignal, BaseSpec, MapSpec, MineSpec, PhysicsKind, PixelMoves, PixelSpeed, RobotParams, RobotReaction, Scenario,
    StartSpec, StepParams, WallReaction, WorldSpec,
};
pub use seeding::StepRng;
pub use sim::{DEFAULT_SORT_EVERY, ExtractorRobots, MemoryPerRobot, Simulation};
pub use world::{Base, Mine, World, builtin_raster};

pub use altruist_model as model;

/// The workspace README's Rust examples ("As a library", "My first robot"), compiled and run as
/// this crate's doctests.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
pub struct ReadmeDoctests;

/// Why a simulation could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A parameter is out of range.
    #[error(transparent)]
    Param(#[from] altruist_model::ParamError),
    /// The map is not valid.
    #[error(transparent)]
    Raster(RasterError),
    /// The base, a mine or the robots cannot be placed.
    #[error("{0}")]
    Placement(String),
    /// The scenario names a map file; load it with `altruist-maps` and use `Simulation::with_raster`.
    #[error("the scenario's map is a file: load it first")]
    MapNotLoaded,
    /// The behaviour's task set lists more tasks than its candidate buffer holds.
    #[error("the behaviour lists {tasks} primitive behaviours; its candidate buffer holds {capacity}")]
    TooManyTasks {
        /// Tasks listed by the task set.
        tasks: usize,
        /// Entries of the candidate buffer.
        capacity: usize,
    },
}
