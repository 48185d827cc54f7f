//! The simulator of the satisfaction–altruism robots: a raster world, robots as discs in
//! continuous 2-D space that never overlap an obstacle or each other, a uniform neighbour grid, and
//! a synchronous step (sense → decide → move → update) that reports through an [`Observer`].
//!
//! The model itself (Algorithm 1, eq. 1–2, `P` and `I`) lives in `altruist-model`; this crate runs
//! it for many robots. It does no file I/O: map files are read by `altruist-maps`. Its batch scan
//! runs on the widest instruction set the CPU has, chosen at run time ([`SimdPath`]), with the same
//! results on each.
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

pub mod behaviours;
pub mod fast;
pub(crate) mod physics;
pub mod scenario;
pub mod seeding;
pub mod space;
pub mod step;

pub use behaviours::extractor::{
    ACTIVITY_KINDS, ACTIVITY_NAMES, Extractor, ExtractorScratch, ExtractorState, ExtractorTally, Metrics, NO_MINE,
    activity_index,
};
pub use behaviours::frame::{ExtractorRobots, Frame, MetricsLog, MineFrame, Recorder, RobotFrame};
pub use fast::batch::{CandidateLanes, SenseBatch};
pub use scenario::network::NetworkParams;
pub use scenario::orca::OrcaParams;
pub use scenario::robot_kind::{ORCA_FEATURES, RobotKind, features_conflict};
pub use scenario::{
    BaseSignal, BaseSpec, MapSpec, MineSpec, PhysicsKind, PixelMoves, PixelSpeed, RobotParams, RobotReaction, Scenario,
    StartSpec, StepParams, WallReaction, WorldSpec,
};
pub use seeding::StepRng;
pub use space::grid::NeighbourGrid;
pub use space::ids::{RobotId, Slot};
pub use space::neighbours::{LANES, Neighbour, NeighbourLanes, Neighbours, f32x8, lane_sum};
pub use space::raster::{Raster, RasterError};
pub use space::robots::{RobotState, RobotsView};
pub use space::simd::{Counts, F32x8, Isa, OnIsa, SimdError, SimdPath};
pub use step::avoidance::{Avoidance, WithAvoidance};
pub use step::behaviour::{Behaviour, Effects, Env, ExchangeRobots, LaneRobots, Moved, Sensing};
pub use step::metrics::{Merge, SwarmMetrics};
pub use step::robot::{ROBOT_MAX_TASKS, Robot};
pub use step::sim::{DEFAULT_SORT_EVERY, MemoryPerRobot, Observer};

/// A running simulation of one scenario, with robots of behaviour `B` (the extractor robots of
/// §4.1 unless said otherwise): [`step::sim::Simulation`].
pub type Simulation<B = Extractor> = step::sim::Simulation<B>;
pub use scenario::world::{Base, Mine, World, builtin_raster};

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
    /// The behaviour does not update its robots' satisfactions ([`Behaviour::SATISFACTION`]),
    /// but they would read them.
    #[error(
        "the behaviour does not update P and I, which its robots would read: it lists {tasks} primitive \
         behaviours (one at most), signals {signals} (off)"
    )]
    SatisfactionRead {
        /// Tasks listed by the task set.
        tasks: usize,
        /// Whether the scenario's robots signal.
        signals: bool,
    },
}
