//! ORCA (not in the paper): optimal reciprocal collision avoidance (van den Berg, Guy, Lin &
//! Manocha 2011, as in RVO2), the collision avoidance a roboticist would use today, as the `orca`
//! robot type beside the paper's four.
//!
//! An [`Orca`] robot is an extractor robot of §4.1 (the same tasks, perception, mines, energy and
//! totals) whose displacement is not the paper's `V_obs` sliding but ORCA's: the architecture's
//! displacement (Algorithm 1 lines 7–9) is ORCA's *preferred velocity*, and `dodgy_2d` (the Rust
//! port of RVO2) returns the velocity closest to it that avoids, for [`OrcaParams::time_horizon`]
//! steps, the nearest [`OrcaParams::neighbour_count`] robots within
//! [`OrcaParams::neighbour_distance`] (from the step's neighbour grid, with their last
//! displacement as velocity), and, for [`OrcaParams::obstacle_time_horizon`] steps, the map's walls
//! (the raster's obstacle cells merged into rectangles, plus the world's edges). The continuous
//! physics then executes it like any other move.
//!
//! With `features` all off, the preferred velocity is the task's goal alone: pure ORCA. With the
//! signals on (`sliding` off: ORCA takes care of the walls), the paper's altruism (the goal towards
//! a call) and repulsion (`V_alt`) are in the preferred velocity: the hybrid. For the signals of the
//! hybrid an ORCA robot that chose a moving task and did not move (§4.1's "cannot move") counts as
//! hindered, since ORCA, not the physics, holds it back.
//!
//! [`OrcaParams`] (the scenario's `[orca]` table) is plain data and always present; the behaviour
//! needs the crate's `orca` feature.

use altruist_model::ParamError;
use altruist_model::params::{check_positive, check_range};
use serde::{Deserialize, Serialize};

/// ORCA's parameters (scenario keys `orca.*`), with RVO2's usual defaults (its examples'
/// `setAgentDefaults(15, 10, 10, 10, radius, maxSpeed)`), time in steps and lengths in world units.
/// The radius is `robots.radius`, and walls are kept `robots.radius` away.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OrcaParams {
    /// How far ahead collisions with other robots are avoided, steps (RVO2's `timeHorizon`).
    /// (default: 10)
    pub time_horizon: f32,
    /// How far ahead collisions with walls are avoided, steps (RVO2's `timeHorizonObst`).
    /// (default: 10)
    pub obstacle_time_horizon: f32,
    /// At most this many nearest robots are avoided (RVO2's `maxNeighbors`). (default: 10)
    pub neighbour_count: u32,
    /// Robots within this distance of the centre are avoided, world units (RVO2's
    /// `neighborDist`). (default: 15)
    pub neighbour_distance: f32,
    /// ORCA's top speed as a fraction of `robots.speed` (RVO2's `maxSpeed`, the agent's own top
    /// speed); the move is never longer than `robots.speed`. (default: 1)
    pub max_speed: f32,
}

impl Default for OrcaParams {
    fn default() -> Self {
        OrcaParams {
            time_horizon: 10.0,
            obstacle_time_horizon: 10.0,
            neighbour_count: 10,
            neighbour_distance: 15.0,
            max_speed: 1.0,
        }
    }
}

impl OrcaParams {
    /// Checks every value (horizons and distance positive, at most 1000 neighbours, speed in
    /// `(0, 1]`).
    pub fn validate(&self) -> Result<(), ParamError> {
        check_positive("orca.time_horizon", self.time_horizon)?;
        check_positive("orca.obstacle_time_horizon", self.obstacle_time_horizon)?;
        check_positive("orca.neighbour_distance", self.neighbour_distance)?;
        if self.neighbour_count > 1000 {
            return Err(ParamError::out_of_range("orca.neighbour_count", self.neighbour_count as f64, "≤ 1000"));
        }
        check_positive("orca.max_speed", self.max_speed)?;
        check_range("orca.max_speed", self.max_speed, 0.0, 1.0, "0 < value ≤ 1")
    }
}

#[cfg(feature = "orca")]
mod avoid;
#[cfg(feature = "orca")]
pub use avoid::{Orca, WallRects, wall_rectangles};
