//! ORCA (not in the paper): optimal reciprocal collision avoidance (van den Berg, Guy, Lin &
//! Manocha 2011, as in RVO2), the collision avoidance a roboticist would use today, as the `orca`
//! robot type beside the paper's four.
//!
//! An ORCA robot ([`OrcaRobots`], the sim's `WithAvoidance` of the extractor and the [`Orca`]
//! layer) is an extractor robot of §4.1 (the same tasks, perception, mines, energy and totals)
//! whose displacement is not the paper's `V_obs` sliding but ORCA's: the architecture's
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
//! [`OrcaParams`] (the scenario's `[orca]` table) is plain data of `altruist-sim`, which also has
//! the generic layer [`Avoidance`](altruist_sim::Avoidance) this crate implements. It is
//! a crate of its own because `dodgy_2d` draws from rand's thread generator (in a case [`Orca`]
//! keeps it from reaching), which does not build for the WebAssembly module.
//!
//! ```
//! use altruist_orca::Orca;
//! use altruist_sim::Scenario;
//! use altruist_sim::model::Features;
//!
//! let mut scenario = Scenario::builtin("corridor").unwrap();
//! // Pure ORCA: the task's goal alone is the preferred velocity.
//! scenario.features = Features { sliding: false, signals: false, altruism_goal: false, repulsion: false };
//! let mut sim = Orca::simulation(&scenario).unwrap();
//! sim.run(100, &mut ());
//! assert_eq!(sim.step_count(), 100);
//! assert_eq!(sim.metrics().overlaps, 0);
//! ```

#![forbid(unsafe_code)]
#![warn(missing_docs)]
#![cfg_attr(not(test), deny(clippy::unwrap_used))]

mod avoid;

pub use altruist_sim::OrcaParams;
pub use avoid::{NearWalls, Orca, OrcaRobots, WallRects, wall_rectangles};
