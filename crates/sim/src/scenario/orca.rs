//! The parameters of the `orca` robot type (ORCA collision avoidance, not in the paper): the
//! scenario's `[orca]` table, plain data, always present in a [`Scenario`](crate::Scenario) so that
//! a scenario file reads and validates the same whichever crates are linked. The behaviour itself,
//! `Orca`, is in the crate `altruist-orca` (it needs `dodgy_2d`, which does not build for the
//! WebAssembly module); this crate gives it only the generic layer
//! [`WithAvoidance`](crate::WithAvoidance) and its [`Avoidance`](crate::Avoidance) trait.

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
