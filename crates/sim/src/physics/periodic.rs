//! The periodic world: points on a torus over the map's extent.

use super::*;

/// A wrap-around world over the map's extent: robots are points that never block each other, and
/// a move that would end on an obstacle of the map is cut like [`ContinuousDiscs`]'s (full, half,
/// a quarter, else none), the target wrapped into the world.
#[derive(Clone, Debug)]
pub struct PeriodicPoints {
    extent: Vec2,
    /// The map has no obstacle (as built: a run does not change its cells, from which the world's
    /// path lengths are derived too).
    open: bool,
    outcomes: Vec<MoveOutcome>,
}

impl PeriodicPoints {
    /// The physics for `robots` on `world`.
    pub fn new(world: &World, robots: &RobotParams) -> PeriodicPoints {
        PeriodicPoints {
            extent: world.raster.world_size(),
            open: world.raster.blocked_count() == 0,
            outcomes: vec![MoveOutcome::default(); robots.count as usize],
        }
    }

    /// [`Physics::aim`] in a map with obstacles: the move at full, half and quarter length, the
    /// first whose target is free.
    #[inline(never)]
    fn aim_probed(&self, world: &World, from: Vec2, displacement: Vec2) -> Aim {
        let mut aim = Aim { target: from, wall_cut: false };
        for scale in [1.0, 0.5, 0.25] {
            let t = wrap(from + displacement * scale, self.extent);
            // The map's edge is not a wall here: probe the cell just inside it.
            let probe = t.clamp(Vec2::splat(2.0 * POINT), self.extent - 2.0 * POINT);
            if world.raster.disc_is_free(probe, POINT) {
                aim.target = t;
                break;
            }
            aim.wall_cut = true;
        }
        aim
    }
}

impl Physics for PeriodicPoints {
    /// Inlined into the step's plan (the flock's aim is one wrap); the probes of a map with
    /// obstacles are a call of their own.
    #[inline(always)]
    fn aim<R: Rng>(&self, world: &World, _robots: &RobotParams, from: Vec2, displacement: Vec2, _rng: &mut R) -> Aim {
        // A map without obstacles (the flock's square): every target is free, the first scale's.
        if self.open {
            return Aim { target: wrap(from + displacement, self.extent), wall_cut: false };
        }
        self.aim_probed(world, from, displacement)
    }

    fn prepare(&mut self, _positions: &[Vec2]) {}

    fn contacts(&self) -> Option<&NeighbourGrid> {
        None
    }

    fn needs_step_grid(&self) -> bool {
        false
    }

    fn execute(&mut self, _ctx: &MoveContext<'_>, requests: &[MoveRequest], positions: &mut [Vec2]) {
        for ((m, request), p) in self.outcomes.iter_mut().zip(requests).zip(positions.iter_mut()) {
            *m = MoveOutcome { accepted: request.wants_move, ..MoveOutcome::default() };
            if request.wants_move {
                *p = request.target;
            }
        }
    }

    fn outcomes(&self) -> &[MoveOutcome] {
        &self.outcomes
    }

    fn periodic(&self) -> bool {
        true
    }

    /// Points never conflict: every accepted move is taken as it is.
    fn reads_priorities(&self) -> bool {
        false
    }

    fn solid(&self) -> bool {
        false
    }

    #[inline]
    fn displacement(&self, from: Vec2, to: Vec2) -> Vec2 {
        let d = to - from;
        Vec2::new(nearest_image(d.x, self.extent.x), nearest_image(d.y, self.extent.y))
    }
}

/// The radius a point robot is checked against obstacles with.
const POINT: f32 = 1e-3;
