//! Executing the moves: the seam between the step and the world's physics.
//!
//! Sensing and Algorithm 1 give each robot a requested displacement; a [`Physics`] turns it into a
//! target ([`Physics::aim`]) and then resolves all robots' moves at once ([`Physics::execute`]):
//! which robots move, which are blocked, and by whom. [`ContinuousDiscs`] is the continuous world
//! of discs that never overlap; a pixel world implements the same two calls.

use glam::Vec2;
use rayon::prelude::*;

use crate::grid::NeighbourGrid;
use crate::ids::RobotId;
use crate::scenario::RobotParams;
use crate::world::World;

/// Where a robot asks to go this step (slot by slot).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MoveRequest {
    /// The target position, or the robot's own position when it does not move.
    pub target: Vec2,
    /// Rank in move conflicts (higher wins, ties by robot id); set when `wants_move`.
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
    /// The target of a robot at `from` that asks for `displacement`.
    fn aim(&self, world: &World, robots: &RobotParams, from: Vec2, displacement: Vec2) -> Aim;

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

    /// Whether robots are discs that must never overlap (the step then counts overlaps).
    fn solid(&self) -> bool {
        true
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

/// Robots as discs in continuous space that never overlap each other or an obstacle.
///
/// A robot stops short of a wall (full, half or a quarter of its displacement, else it stays:
/// sliding is the model's `V_obs`, not the physics'). Moves are resolved in rounds: a pending robot
/// moves if its target is clear of every robot where it stands now, and of the target of every
/// pending robot of higher priority (seeded hashes, ties by id). Two robots that both move
/// therefore never overlap, and a robot that moves never overlaps one that stays.
#[derive(Clone, Debug)]
pub struct ContinuousDiscs {
    /// A finer grid for the contact queries, when robots are dense enough that the signal grid's
    /// cells hold many of them (the corridor); `None`: use the step's grid.
    contact_grid: Option<NeighbourGrid>,
    outcomes: Vec<MoveOutcome>,
    /// The robots whose move is still pending in the current round (scratch).
    pending: Vec<u32>,
    /// The verdict on each of `pending` this round (scratch).
    verdicts: Vec<Verdict>,
    /// Resolve by the plain rounds, without the shortcuts (the reference they are tested against).
    pub(crate) reference: bool,
}

impl ContinuousDiscs {
    /// The physics for `robots` on `world`, whose signal grid has cells of `grid_cell`.
    pub fn new(world: &World, robots: &RobotParams, grid_cell: f32) -> ContinuousDiscs {
        let contact_grid = contact_cell(robots, world.raster.free_count(), world.raster.cell_size(), grid_cell)
            .map(|cell| NeighbourGrid::new(world.raster.world_size(), cell));
        let n = robots.count as usize;
        ContinuousDiscs {
            contact_grid,
            outcomes: vec![MoveOutcome::default(); n],
            pending: Vec::with_capacity(n),
            verdicts: Vec::with_capacity(n),
            reference: false,
        }
    }

    /// Whether it keeps a contact grid of its own.
    pub fn has_contact_grid(&self) -> bool {
        self.contact_grid.is_some()
    }

    /// Drops the contact grid (tests: the step's grid must answer the same).
    #[cfg(test)]
    pub(crate) fn drop_contact_grid(&mut self) {
        self.contact_grid = None;
    }

    /// Bytes per robot of its per-robot arrays (outcome, pending list and verdict).
    pub fn bytes_per_robot(&self) -> usize {
        use std::mem::size_of;
        size_of::<MoveOutcome>() + size_of::<u32>() + size_of::<Verdict>()
    }

    /// Bytes per robot of its grid (0 without one).
    pub fn grid_bytes_per_robot(&self) -> usize {
        self.contact_grid.as_ref().map_or(0, |_| NeighbourGrid::bytes_per_robot())
    }

    /// Bytes of its grid's cell table.
    pub fn cell_table_bytes(&self) -> usize {
        self.contact_grid.as_ref().map_or(0, NeighbourGrid::cell_table_bytes)
    }

    fn resolve(&mut self, ctx: &MoveContext<'_>, requests: &[MoveRequest], positions: &mut [Vec2]) {
        let r = ctx.robots;
        let contact2 = (2.0 * r.radius) * (2.0 * r.radius);
        let reach = 2.0 * r.radius + r.speed + 1e-3;
        self.pending.clear();
        for (i, (m, request)) in self.outcomes.iter_mut().zip(requests).enumerate() {
            *m = MoveOutcome { pending: request.wants_move, ..MoveOutcome::default() };
            if request.wants_move {
                self.pending.push(i as u32);
            }
        }
        self.verdicts.clear();
        self.verdicts.resize(self.pending.len(), Verdict::New);
        for _ in 0..ctx.rounds {
            if self.pending.is_empty() {
                break;
            }
            // One pass per round. A refused robot is asked again next round only if what refused
            // it may change: the position of a robot that may still move. Refused by a robot that
            // no longer moves, or by a higher-priority target (which blocks while pending, and by
            // its position once moved), it would be refused in every later round; it is not asked
            // again and stays pending for the others, as if it had been. A robot to retry
            // remembers one robot whose position refused it: while that one has not moved, the
            // answer is the same without asking.
            {
                let grid = self.contact_grid.as_ref().unwrap_or(ctx.grid);
                let (positions, outcomes, ids) = (&*positions, &self.outcomes, ctx.ids);
                let round = |(&i, verdict): (&u32, &mut Verdict)| {
                    if let Verdict::Retry(blocker) = *verdict {
                        let b = &outcomes[blocker as usize];
                        if b.pending {
                            *verdict = if b.stuck { Verdict::Refused } else { Verdict::Retry(blocker) };
                            return;
                        }
                    }
                    let me = &requests[i as usize];
                    let t = me.target;
                    let mut retry = None;
                    let refused_for_good = grid.any_within(t, reach, |j, _, _| {
                        if j == i {
                            return false;
                        }
                        let (ju, other) = (j as usize, &outcomes[j as usize]);
                        if positions[ju].distance_squared(t) < contact2 {
                            if !other.pending || other.stuck {
                                return true;
                            }
                            retry = retry.or(Some(j));
                            false
                        } else {
                            other.pending
                                && requests[ju].target.distance_squared(t) < contact2
                                && (requests[ju].priority, ids[ju]) > (me.priority, ids[i as usize])
                        }
                    });
                    *verdict = match (refused_for_good, retry) {
                        (true, _) => Verdict::Refused,
                        (false, Some(blocker)) => Verdict::Retry(blocker),
                        (false, None) => Verdict::Accepted,
                    };
                };
                if ctx.parallel {
                    self.pending.par_iter().zip(self.verdicts.par_iter_mut()).with_min_len(512).for_each(round);
                } else {
                    self.pending.iter().zip(self.verdicts.iter_mut()).for_each(round);
                }
            }
            // Commit the accepted moves; the robots to retry stay pending for the next round.
            let mut kept = 0;
            for k in 0..self.pending.len() {
                let i = self.pending[k] as usize;
                let m = &mut self.outcomes[i];
                match self.verdicts[k] {
                    Verdict::Accepted => {
                        positions[i] = requests[i].target;
                        m.pending = false;
                        m.accepted = true;
                    }
                    Verdict::Refused => {
                        // Still pending for the others: its target keeps blocking the robots of
                        // lower priority that aim near it, as in every round.
                        m.blocked_by_robot = true;
                        m.stuck = true;
                    }
                    Verdict::Retry(_) | Verdict::New => {
                        m.blocked_by_robot = true;
                        self.pending[kept] = i as u32;
                        self.verdicts[kept] = self.verdicts[k];
                        kept += 1;
                    }
                }
            }
            self.pending.truncate(kept);
            self.verdicts.truncate(kept);
        }
    }

    /// The move resolution as specified, without its shortcuts: every pending robot is asked in
    /// every round, against every robot in reach of the step's grid.
    fn resolve_reference(&mut self, ctx: &MoveContext<'_>, requests: &[MoveRequest], positions: &mut [Vec2]) {
        let r = ctx.robots;
        let contact2 = (2.0 * r.radius) * (2.0 * r.radius);
        let reach = 2.0 * r.radius + r.speed + 1e-3;
        for (m, request) in self.outcomes.iter_mut().zip(requests) {
            *m = MoveOutcome { pending: request.wants_move, ..MoveOutcome::default() };
        }
        let n = positions.len();
        let mut accepted = vec![false; n];
        for _ in 0..ctx.rounds {
            for (i, acc) in accepted.iter_mut().enumerate() {
                *acc = false;
                if !self.outcomes[i].pending {
                    continue;
                }
                let t = requests[i].target;
                let mut clear = true;
                ctx.grid.for_each_within(t, reach, |j, _, _| {
                    let j = j as usize;
                    if j != i
                        && (positions[j].distance_squared(t) < contact2
                            || (self.outcomes[j].pending
                                && requests[j].target.distance_squared(t) < contact2
                                && (requests[j].priority, ctx.ids[j]) > (requests[i].priority, ctx.ids[i])))
                    {
                        clear = false;
                    }
                });
                *acc = clear;
            }
            for (i, &acc) in accepted.iter().enumerate() {
                let m = &mut self.outcomes[i];
                if acc {
                    positions[i] = requests[i].target;
                    m.pending = false;
                    m.accepted = true;
                } else if m.pending {
                    m.blocked_by_robot = true;
                }
            }
        }
    }
}

impl Physics for ContinuousDiscs {
    #[inline]
    fn aim(&self, world: &World, robots: &RobotParams, from: Vec2, displacement: Vec2) -> Aim {
        let mut aim = Aim { target: from, wall_cut: false };
        for scale in [1.0, 0.5, 0.25] {
            let t = from + displacement * scale;
            if world.raster.disc_is_free(t, robots.radius) {
                aim.target = t;
                break;
            }
            aim.wall_cut = true;
        }
        aim
    }

    fn prepare(&mut self, positions: &[Vec2]) {
        if let Some(g) = self.contact_grid.as_mut() {
            g.rebuild(positions);
        }
    }

    fn contacts(&self) -> Option<&NeighbourGrid> {
        self.contact_grid.as_ref()
    }

    fn needs_step_grid(&self) -> bool {
        self.contact_grid.is_none() || self.reference
    }

    fn execute(&mut self, ctx: &MoveContext<'_>, requests: &[MoveRequest], positions: &mut [Vec2]) {
        if self.reference {
            self.resolve_reference(ctx, requests, positions);
        } else {
            self.resolve(ctx, requests, positions);
        }
    }

    fn outcomes(&self) -> &[MoveOutcome] {
        &self.outcomes
    }
}

/// A wrap-around world over the map's extent: robots are points that never block each other, and
/// a move that would end on an obstacle of the map is cut like [`ContinuousDiscs`]'s (full, half,
/// a quarter, else none), the target wrapped into the world.
#[derive(Clone, Debug)]
pub struct PeriodicPoints {
    extent: Vec2,
    outcomes: Vec<MoveOutcome>,
}

impl PeriodicPoints {
    /// The physics for `robots` on `world`.
    pub fn new(world: &World, robots: &RobotParams) -> PeriodicPoints {
        PeriodicPoints {
            extent: world.raster.world_size(),
            outcomes: vec![MoveOutcome::default(); robots.count as usize],
        }
    }
}

impl Physics for PeriodicPoints {
    #[inline]
    fn aim(&self, world: &World, _robots: &RobotParams, from: Vec2, displacement: Vec2) -> Aim {
        let mut aim = Aim { target: from, wall_cut: false };
        for scale in [1.0, 0.5, 0.25] {
            let t = wrap(from + displacement * scale, self.extent);
            if world.raster.disc_is_free(t, POINT) {
                aim.target = t;
                break;
            }
            aim.wall_cut = true;
        }
        aim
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

    fn solid(&self) -> bool {
        false
    }
}

/// The radius a point robot is checked against obstacles with.
const POINT: f32 = 1e-3;

/// `p` wrapped into `[0, extent.x) × [0, extent.y)`.
#[inline]
pub fn wrap(p: Vec2, extent: Vec2) -> Vec2 {
    let w = |x: f32, e: f32| {
        let r = x.rem_euclid(e);
        if r >= e { 0.0 } else { r }
    };
    Vec2::new(w(p.x, extent.x), w(p.y, extent.y))
}

/// The physics a scenario asks for (`world.physics`), behind the one [`Physics`] interface.
#[derive(Clone, Debug)]
pub enum PhysicsModel {
    /// [`ContinuousDiscs`].
    Continuous(ContinuousDiscs),
    /// [`PeriodicPoints`].
    Periodic(PeriodicPoints),
}

macro_rules! each_physics {
    ($self:expr, $p:ident => $e:expr) => {
        match $self {
            PhysicsModel::Continuous($p) => $e,
            PhysicsModel::Periodic($p) => $e,
        }
    };
}

impl PhysicsModel {
    /// Bytes per robot of its per-robot arrays.
    pub fn bytes_per_robot(&self) -> usize {
        match self {
            PhysicsModel::Continuous(p) => p.bytes_per_robot(),
            PhysicsModel::Periodic(_) => std::mem::size_of::<MoveOutcome>(),
        }
    }

    /// Bytes per robot of its own grid.
    pub fn grid_bytes_per_robot(&self) -> usize {
        match self {
            PhysicsModel::Continuous(p) => p.grid_bytes_per_robot(),
            PhysicsModel::Periodic(_) => 0,
        }
    }

    /// Bytes of its own grid's cell table.
    pub fn cell_table_bytes(&self) -> usize {
        match self {
            PhysicsModel::Continuous(p) => p.cell_table_bytes(),
            PhysicsModel::Periodic(_) => 0,
        }
    }
}

impl Physics for PhysicsModel {
    #[inline]
    fn aim(&self, world: &World, robots: &RobotParams, from: Vec2, displacement: Vec2) -> Aim {
        each_physics!(self, p => p.aim(world, robots, from, displacement))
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
    fn solid(&self) -> bool {
        each_physics!(self, p => p.solid())
    }
}

/// The side of the contact grid's cells, when robots are dense: a contact query's reach, so that
/// a query reads 2×2 to 3×3 small cells. Dense means less free space per robot than a quarter
/// of a signal cell; sparser worlds answer contact queries from the signal grid, whose cells then
/// hold about a robot each (a fine grid over them would cost memory for empty cells).
fn contact_cell(r: &RobotParams, free_cells: u64, cell_size: f32, grid_cell: f32) -> Option<f32> {
    let reach = 2.0 * r.radius + r.speed;
    let free_area = free_cells as f32 * cell_size * cell_size;
    let spacing = (free_area / r.count.max(1) as f32).sqrt();
    (spacing.is_finite() && spacing < 0.5 * grid_cell && reach < 0.5 * grid_cell).then_some(reach)
}
