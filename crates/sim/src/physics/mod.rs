//! Executing the moves: the seam between the step and the world's physics.
//!
//! Sensing and Algorithm 1 give each robot a requested displacement; a [`Physics`] turns it into a
//! target ([`Physics::aim`]) and then resolves all robots' moves at once ([`Physics::execute`]):
//! which robots move, which are blocked, and by whom. One file a physics: `continuous.rs`
//! ([`continuous::ContinuousDiscs`], discs that never overlap), `periodic.rs`
//! ([`periodic::PeriodicPoints`], points on a torus) and `pixel.rs` ([`pixel::PixelGrid`], the
//! paper's pixel world: one robot, one cell); `dispatch.rs` ([`dispatch::PhysicsModel`]) is the
//! one a scenario asks for. The module is the crate's own: the step uses it through the closed
//! enum, not as an extension point.

use glam::Vec2;
use rand::{Rng, RngExt};
use rayon::prelude::*;

use crate::scenario::world::World;
use crate::scenario::{PixelMoves, PixelSpeed, RobotParams};
use crate::space::grid::NeighbourGrid;
use crate::space::ids::RobotId;

/// Where a robot asks to go this step (slot by slot).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MoveRequest {
    /// The target position, or the robot's own position when it does not move.
    pub target: Vec2,
    /// Rank in move conflicts (higher wins, ties by robot id); set when `wants_move`, if the
    /// physics reads it ([`Physics::reads_priorities`]; 0 otherwise).
    pub priority: u64,
    /// The target differs from the position.
    pub wants_move: bool,
}

/// What became of a robot's request this step (slot by slot).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MoveOutcome {
    /// Still waiting for its way to clear (it did not move).
    pub pending: bool,
    /// It moved to its target.
    pub accepted: bool,
    /// Another robot blocked it at least once this step.
    pub blocked_by_robot: bool,
    /// Refused for the rest of the step (see [`ContinuousDiscs`]).
    pub stuck: bool,
}

/// The target of one robot's requested displacement.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aim {
    /// Where it will try to go.
    pub target: Vec2,
    /// The displacement was cut short by an obstacle.
    pub wall_cut: bool,
}

/// What the moves of one step are resolved against.
pub struct MoveContext<'a> {
    /// The robots' parameters (radius, speed).
    pub robots: &'a RobotParams,
    /// The robot id of each slot (ties between equal priorities).
    pub ids: &'a [RobotId],
    /// The neighbour grid built on the positions at the start of the step.
    pub grid: &'a NeighbourGrid,
    /// Rounds of resolution.
    pub rounds: u32,
    /// Use rayon's pool.
    pub parallel: bool,
}

/// A way of executing the moves.
pub trait Physics {
    /// The target of a robot at `from` that asks for `displacement`; `rng` is the robot's seeded
    /// generator of the step, for a physics whose moves are random (the others draw nothing).
    fn aim<R: Rng>(&self, world: &World, robots: &RobotParams, from: Vec2, displacement: Vec2, rng: &mut R) -> Aim;

    /// Builds what the step's queries need on the positions at the start of the step.
    fn prepare(&mut self, positions: &[Vec2]);

    /// The grid that answers contact queries, when the physics keeps one of its own.
    fn contacts(&self) -> Option<&NeighbourGrid>;

    /// Whether [`Physics::execute`] reads the step's grid ([`MoveContext::grid`]), so that the
    /// step must build it even when nothing else needs it.
    fn needs_step_grid(&self) -> bool {
        self.contacts().is_none()
    }

    /// Resolves every request: moves the accepted robots in `positions` and records each outcome.
    fn execute(&mut self, ctx: &MoveContext<'_>, requests: &[MoveRequest], positions: &mut [Vec2]);

    /// The outcome of each slot's request, after [`Physics::execute`].
    fn outcomes(&self) -> &[MoveOutcome];

    /// Whether the world wraps around (neighbours are seen across the edges).
    fn periodic(&self) -> bool {
        false
    }

    /// Whether [`Physics::execute`] reads the requests' [`MoveRequest::priority`] (to resolve
    /// conflicts): the step draws no priority for a physics whose moves never conflict.
    fn reads_priorities(&self) -> bool {
        true
    }

    /// Whether robots are discs that must never overlap (the step then counts overlaps).
    fn solid(&self) -> bool {
        true
    }

    /// The displacement of a robot that went from `from` to `to` this step (across the wrap, the
    /// shortest one).
    #[inline]
    fn displacement(&self, from: Vec2, to: Vec2) -> Vec2 {
        to - from
    }
}

/// The outcome of one round of the move resolution for one pending robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Verdict {
    /// Not asked yet this step.
    New,
    /// The target is clear: the robot moves.
    Accepted,
    /// Refused by the position of this pending robot (a slot), which may still move: ask again
    /// next round if it has.
    Retry(u32),
    /// Refused for good: it would be refused in every later round of this step.
    Refused,
}

pub use crate::space::grid::nearest_image;

/// `p` wrapped into `[0, extent.x) × [0, extent.y)`.
#[inline]
pub fn wrap(p: Vec2, extent: Vec2) -> Vec2 {
    let w = |x: f32, e: f32| {
        // Within a period of the square (every move of a robot slower than the period), one
        // compare and add: the same value as `rem_euclid`, whose `x % e` is `x` or the exact `x − e`
        // there (and `x + e` rounds alike).
        let r = if x > -e && x < 2.0 * e {
            if x < 0.0 {
                x + e
            } else if x >= e {
                x - e
            } else {
                x
            }
        } else {
            x.rem_euclid(e)
        };
        if r >= e { 0.0 } else { r }
    };
    Vec2::new(w(p.x, extent.x), w(p.y, extent.y))
}

pub(crate) mod continuous;
pub(crate) mod dispatch;
pub(crate) mod periodic;
pub(crate) mod pixel;

#[cfg(test)]
mod wrap_tests {
    use super::*;

    /// The wrap by `rem_euclid` alone: the reference of [`wrap`]'s compare-and-add path.
    fn by_rem_euclid(x: f32, e: f32) -> f32 {
        let r = x.rem_euclid(e);
        if r >= e { 0.0 } else { r }
    }

    #[test]
    fn the_wrap_equals_rem_euclid_at_the_edges_of_its_fast_path() {
        for e in [1.0f32, 100.0, 316.227_77, 3_162.277_7, 0.3] {
            let up = |x: f32| f32::from_bits(x.to_bits() + 1);
            let down = |x: f32| if x > 0.0 { f32::from_bits(x.to_bits() - 1) } else { -up(-x) };
            for x in
                [-e, up(-e), down(-e), -0.0, 0.0, down(0.0), e, down(e), up(e), 2.0 * e, down(2.0 * e), 1e-30, -1e-30]
            {
                let got = wrap(Vec2::new(x, 0.5 * e), Vec2::splat(e)).x;
                assert_eq!(got.to_bits(), by_rem_euclid(x, e).to_bits(), "x = {x:e}, period {e}");
            }
        }
    }

    proptest::proptest! {
        #[test]
        fn the_wrap_equals_rem_euclid(x in -1.0e4f32..1.0e4, y in -3.0f32..7.0, e in 0.01f32..5_000.0) {
            let got = wrap(Vec2::new(x, y * e), Vec2::new(e, e));
            proptest::prop_assert_eq!(got.x.to_bits(), by_rem_euclid(x, e).to_bits());
            proptest::prop_assert_eq!(got.y.to_bits(), by_rem_euclid(y * e, e).to_bits());
        }
    }
}
