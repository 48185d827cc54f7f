//! The physics a scenario asks for, behind the one [`Physics`] interface.

use super::continuous::ContinuousDiscs;
use super::periodic::PeriodicPoints;
use super::pixel::PixelGrid;
use super::*;

/// The physics a scenario asks for (`world.physics`), behind the one [`Physics`] interface.
#[derive(Clone, Debug)]
pub enum PhysicsModel {
    /// [`ContinuousDiscs`].
    Continuous(ContinuousDiscs),
    /// [`PeriodicPoints`].
    Periodic(PeriodicPoints),
    /// [`PixelGrid`].
    Pixel(PixelGrid),
}

macro_rules! each_physics {
    ($self:expr, $p:ident => $e:expr) => {
        match $self {
            PhysicsModel::Continuous($p) => $e,
            PhysicsModel::Periodic($p) => $e,
            PhysicsModel::Pixel($p) => $e,
        }
    };
}

impl PhysicsModel {
    /// Bytes per robot of its per-robot arrays.
    pub fn bytes_per_robot(&self) -> usize {
        match self {
            PhysicsModel::Continuous(p) => p.bytes_per_robot(),
            PhysicsModel::Periodic(_) => std::mem::size_of::<MoveOutcome>(),
            PhysicsModel::Pixel(p) => p.bytes_per_robot(),
        }
    }

    /// Bytes per robot of its own grid.
    pub fn grid_bytes_per_robot(&self) -> usize {
        match self {
            PhysicsModel::Continuous(p) => p.grid_bytes_per_robot(),
            PhysicsModel::Periodic(_) | PhysicsModel::Pixel(_) => 0,
        }
    }

    /// Bytes of its own grid's cell table.
    pub fn cell_table_bytes(&self) -> usize {
        match self {
            PhysicsModel::Continuous(p) => p.cell_table_bytes(),
            PhysicsModel::Periodic(_) => 0,
            PhysicsModel::Pixel(p) => p.cell_table_bytes(),
        }
    }
}

impl Physics for PhysicsModel {
    #[inline(always)]
    fn aim<R: Rng>(&self, world: &World, robots: &RobotParams, from: Vec2, displacement: Vec2, rng: &mut R) -> Aim {
        each_physics!(self, p => p.aim(world, robots, from, displacement, rng))
    }

    fn prepare(&mut self, positions: &[Vec2]) {
        each_physics!(self, p => p.prepare(positions))
    }

    fn contacts(&self) -> Option<&NeighbourGrid> {
        each_physics!(self, p => p.contacts())
    }

    fn needs_step_grid(&self) -> bool {
        each_physics!(self, p => p.needs_step_grid())
    }

    fn execute(&mut self, ctx: &MoveContext<'_>, requests: &[MoveRequest], positions: &mut [Vec2]) {
        each_physics!(self, p => p.execute(ctx, requests, positions))
    }

    fn outcomes(&self) -> &[MoveOutcome] {
        each_physics!(self, p => p.outcomes())
    }

    #[inline]
    fn periodic(&self) -> bool {
        each_physics!(self, p => p.periodic())
    }

    #[inline]
    fn reads_priorities(&self) -> bool {
        each_physics!(self, p => p.reads_priorities())
    }

    #[inline]
    fn solid(&self) -> bool {
        each_physics!(self, p => p.solid())
    }

    #[inline]
    fn displacement(&self, from: Vec2, to: Vec2) -> Vec2 {
        each_physics!(self, p => p.displacement(from, to))
    }
}
