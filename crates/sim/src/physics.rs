//! Executing the moves: the seam between the step and the world's physics.
//!
//! Sensing and Algorithm 1 give each robot a requested displacement; a [`Physics`] turns it into a
//! target ([`Physics::aim`]) and then resolves all robots' moves at once ([`Physics::execute`]):
//! which robots move, which are blocked, and by whom. [`ContinuousDiscs`] is the continuous world
//! of discs that never overlap; [`PixelGrid`] is the paper's pixel world (one robot, one cell).

use glam::Vec2;
use rand::{Rng, RngExt};
use rayon::prelude::*;

use crate::grid::NeighbourGrid;
use crate::ids::RobotId;
use crate::scenario::{PixelMoves, PixelSpeed, RobotParams};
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
        let start = |(m, request): (&mut MoveOutcome, &MoveRequest)| {
            *m = MoveOutcome { pending: request.wants_move, ..MoveOutcome::default() };
        };
        if ctx.parallel {
            self.outcomes.par_iter_mut().zip(requests).with_min_len(COMMIT_GRAIN).for_each(start);
            crate::ids::indices_where(&self.outcomes, |m| m.pending, |i| i, true, &mut self.pending);
        } else {
            self.pending.clear();
            for (i, (m, request)) in self.outcomes.iter_mut().zip(requests).enumerate() {
                start((m, request));
                if request.wants_move {
                    self.pending.push(i as u32);
                }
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
            // Commit the accepted moves; the robots to retry stay pending for the next round, in
            // slot order.
            let outcomes = &mut self.outcomes;
            let kept =
                commit_round(&mut self.pending, &mut self.verdicts, requests, positions, outcomes, 0, ctx.parallel);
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

/// Pending robots from which the commits of a round are made on rayon's pool, and per task there.
const COMMIT_GRAIN: usize = 4096;

/// Applies a round's verdict to one pending robot: an accepted robot moves to its `target`; a
/// refused one is stuck for the step (still pending for the others: its target keeps blocking
/// the robots of lower priority that aim near it, as in every round); one to retry stays pending.
#[inline(always)]
fn commit(verdict: Verdict, target: Vec2, position: &mut Vec2, m: &mut MoveOutcome) {
    match verdict {
        Verdict::Accepted => {
            *position = target;
            m.pending = false;
            m.accepted = true;
        }
        Verdict::Refused => {
            m.blocked_by_robot = true;
            m.stuck = true;
        }
        Verdict::Retry(_) | Verdict::New => m.blocked_by_robot = true,
    }
}

/// Whether a robot with this verdict is asked again next round.
#[inline(always)]
fn stays_pending(verdict: Verdict) -> bool {
    matches!(verdict, Verdict::Retry(_) | Verdict::New)
}

/// [`commit`] for each of the `pending` robots, whose verdicts are `verdicts`, and the robots to
/// retry moved to the front of both lists, in slot order: returns how many. `positions` and
/// `outcomes` start at slot `base`. With `parallel`, on rayon's pool: `pending` is in ascending
/// slot order, so each half of it writes a range of slots of its own, and the upper half's robots
/// to retry then follow the lower half's.
fn commit_round(
    pending: &mut [u32],
    verdicts: &mut [Verdict],
    requests: &[MoveRequest],
    positions: &mut [Vec2],
    outcomes: &mut [MoveOutcome],
    base: usize,
    parallel: bool,
) -> usize {
    if parallel && pending.len() > COMMIT_GRAIN {
        let mid = pending.len() / 2;
        let split = pending[mid] as usize - base;
        let (positions_below, positions_above) = positions.split_at_mut(split);
        let (outcomes_below, outcomes_above) = outcomes.split_at_mut(split);
        let (pending_below, pending_above) = pending.split_at_mut(mid);
        let (verdicts_below, verdicts_above) = verdicts.split_at_mut(mid);
        let (below, above) = rayon::join(
            || commit_round(pending_below, verdicts_below, requests, positions_below, outcomes_below, base, true),
            || {
                commit_round(
                    pending_above,
                    verdicts_above,
                    requests,
                    positions_above,
                    outcomes_above,
                    base + split,
                    true,
                )
            },
        );
        pending.copy_within(mid..mid + above, below);
        verdicts.copy_within(mid..mid + above, below);
        return below + above;
    }
    let mut kept = 0;
    for k in 0..pending.len() {
        let (slot, verdict) = (pending[k], verdicts[k]);
        let local = slot as usize - base;
        commit(verdict, requests[slot as usize].target, &mut positions[local], &mut outcomes[local]);
        if stays_pending(verdict) {
            (pending[kept], verdicts[kept]) = (slot, verdict);
            kept += 1;
        }
    }
    kept
}

impl Physics for ContinuousDiscs {
    #[inline(always)]
    fn aim<R: Rng>(&self, world: &World, robots: &RobotParams, from: Vec2, displacement: Vec2, _rng: &mut R) -> Aim {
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
    fn aim<R: Rng>(&self, world: &World, _robots: &RobotParams, from: Vec2, displacement: Vec2, _rng: &mut R) -> Aim {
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

    #[inline]
    fn displacement(&self, from: Vec2, to: Vec2) -> Vec2 {
        let d = to - from;
        Vec2::new(nearest_image(d.x, self.extent.x), nearest_image(d.y, self.extent.y))
    }
}

/// The radius a point robot is checked against obstacles with.
const POINT: f32 = 1e-3;

/// The nearest image of a coordinate difference `d` in a period of `extent`: `d` moved by one
/// period into `[−extent/2, extent/2]` (a difference of two wrapped coordinates is less than one
/// period).
#[inline(always)]
pub fn nearest_image(d: f32, extent: f32) -> f32 {
    if d > 0.5 * extent {
        d - extent
    } else if d < -0.5 * extent {
        d + extent
    } else {
        d
    }
}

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

/// The paper's pixel world (Fig. 5: "1 robot = 1 pixel"): a robot occupies one cell of the map,
/// at most one robot a cell, always at the cell's centre.
///
/// A step moves a robot to one of its 8 neighbour cells or leaves it where it is: the neighbour is
/// the one in the direction of its displacement (the octant of the vector), and whether it moves
/// at all is [`PixelSpeed`]'s rule. A move into an obstacle cell, or diagonally between two
/// obstacle cells, is not made (`wall_cut`; the physics does not slide, as in
/// [`ContinuousDiscs`]). Conflicts are resolved in the synchronous step: each cell asked for goes
/// to the robot of highest seeded priority (ties by id) among those that ask for it; the others
/// are blocked by a robot. The winner moves when the cell was empty at `t − 1`
/// ([`PixelMoves::Synchronous`]), or also when its occupant moves out in the same step
/// ([`PixelMoves::Chain`]: a line of robots moves as one; a swap or a cycle does not move).
/// "Blocked by a robot" is therefore "its target cell was taken": by a robot of higher priority,
/// or by a robot standing there.
///
/// Occupancy is one bit a cell, kept up to date move by move; moves are integer cell offsets; only
/// the requests for a contested cell are sorted by priority.
#[derive(Clone, Debug)]
pub struct PixelGrid {
    width: u32,
    height: u32,
    inv_cell: f32,
    speed: PixelSpeed,
    moves: PixelMoves,
    /// One bit a cell: a robot stands there.
    occupied: Vec<u64>,
    /// One bit a cell: a robot asked for it this step (scratch, cleared after).
    claimed: Vec<u64>,
    /// One bit a cell: more than one robot asked for it this step (scratch, cleared after).
    contested: Vec<u64>,
    /// Whether `occupied` has been filled from the positions.
    built: bool,
    outcomes: Vec<MoveOutcome>,
    /// The robots that ask to move, by falling priority, then the claim winners (scratch).
    order: Vec<Claim>,
}

/// A robot's request for a cell (scratch of [`PixelGrid`]): its rank, its slot and the cells.
#[derive(Clone, Copy, Debug, Default)]
struct Claim {
    priority: u64,
    id: u32,
    slot: u32,
    from: u32,
    to: u32,
}

/// Moves the elements of `v` for which `first` holds before the others (the order within each
/// part is not kept); returns how many hold.
fn partition<T: Copy>(v: &mut [T], mut first: impl FnMut(&T) -> bool) -> usize {
    let mut k = 0;
    for i in 0..v.len() {
        if first(&v[i]) {
            v.swap(k, i);
            k += 1;
        }
    }
    k
}

/// The claim `c` moves its robot to its target cell.
#[inline]
fn accept(outcomes: &mut [MoveOutcome], positions: &mut [Vec2], requests: &[MoveRequest], c: Claim) {
    let i = c.slot as usize;
    positions[i] = requests[i].target;
    let m = &mut outcomes[i];
    m.pending = false;
    m.accepted = true;
}

/// `tan(π/8)`: a component counts in the octant of a vector when it is at least this fraction of
/// the other.
const TAN_PI_8: f32 = 0.414_213_57;

/// The offset in cells `(dx, dy)`, each in `{-1, 0, 1}`, of the neighbour cell in the direction of
/// `d` (the octant of its angle); `(0, 0)` for a zero vector.
#[inline]
pub fn octant_offset(d: Vec2) -> (i64, i64) {
    let (ax, ay) = (d.x.abs(), d.y.abs());
    let sx = if d.x > 0.0 { 1 } else { -1 };
    let sy = if d.y > 0.0 { 1 } else { -1 };
    let dx = if ax > 0.0 && ax >= TAN_PI_8 * ay { sx } else { 0 };
    let dy = if ay > 0.0 && ay >= TAN_PI_8 * ax { sy } else { 0 };
    (dx, dy)
}

impl PixelGrid {
    /// The pixel world over `world`'s map for `robots`, moves by `speed`'s and `moves`' rules.
    pub fn new(world: &World, robots: &RobotParams, speed: PixelSpeed, moves: PixelMoves) -> PixelGrid {
        let (width, height) = (world.raster.width(), world.raster.height());
        let words = (width as usize * height as usize).div_ceil(64);
        let n = robots.count as usize;
        PixelGrid {
            width,
            height,
            inv_cell: 1.0 / world.raster.cell_size(),
            speed,
            moves,
            occupied: vec![0; words],
            claimed: vec![0; words],
            contested: vec![0; words],
            built: false,
            outcomes: vec![MoveOutcome::default(); n],
            order: Vec::with_capacity(n),
        }
    }

    /// Bytes per robot of its per-robot arrays (outcome and the claims).
    pub fn bytes_per_robot(&self) -> usize {
        std::mem::size_of::<MoveOutcome>() + std::mem::size_of::<Claim>()
    }

    /// Bytes of its three bits a cell.
    pub fn cell_table_bytes(&self) -> usize {
        (self.occupied.len() + self.claimed.len() + self.contested.len()) * 8
    }

    /// The index of the cell that holds `p` (a robot's position is inside the map).
    #[inline]
    fn cell_index(&self, p: Vec2) -> usize {
        Self::index_in(self.inv_cell, self.width, self.height, p)
    }

    #[inline]
    fn index_in(inv_cell: f32, width: u32, height: u32, p: Vec2) -> usize {
        let x = crate::raster::clamped_cell(p.x * inv_cell, width - 1);
        let y = crate::raster::clamped_cell(p.y * inv_cell, height - 1);
        y as usize * width as usize + x as usize
    }

    #[inline]
    fn get(bits: &[u64], i: usize) -> bool {
        bits[i / 64] >> (i % 64) & 1 == 1
    }

    #[inline]
    fn set(bits: &mut [u64], i: usize, on: bool) {
        if on {
            bits[i / 64] |= 1 << (i % 64);
        } else {
            bits[i / 64] &= !(1 << (i % 64));
        }
    }

    /// Whether a robot stands on the cell that holds `p`.
    pub fn is_occupied(&self, p: Vec2) -> bool {
        Self::get(&self.occupied, self.cell_index(p))
    }
}

impl Physics for PixelGrid {
    #[inline]
    fn aim<R: Rng>(&self, world: &World, _robots: &RobotParams, from: Vec2, displacement: Vec2, rng: &mut R) -> Aim {
        let stay = Aim { target: from, wall_cut: false };
        let (dx, dy) = octant_offset(displacement);
        if (dx, dy) == (0, 0) {
            return stay;
        }
        if self.speed == PixelSpeed::Probabilistic {
            let chance = displacement.length() * self.inv_cell;
            if chance < 1.0 && rng.random::<f32>() >= chance {
                return stay;
            }
        }
        let raster = &world.raster;
        let (x, y) = raster.cell_of(from);
        let (tx, ty) = (x + dx, y + dy);
        let squeezed = dx != 0 && dy != 0 && raster.is_blocked(x + dx, y) && raster.is_blocked(x, y + dy);
        if raster.is_blocked(tx, ty) || squeezed {
            return Aim { target: from, wall_cut: true };
        }
        Aim { target: raster.cell_centre(tx as u32, ty as u32), wall_cut: false }
    }

    fn prepare(&mut self, positions: &[Vec2]) {
        if !self.built {
            self.occupied.iter_mut().for_each(|w| *w = 0);
            for &p in positions {
                let c = self.cell_index(p);
                Self::set(&mut self.occupied, c, true);
            }
            self.built = true;
        }
    }

    fn contacts(&self) -> Option<&NeighbourGrid> {
        None
    }

    fn needs_step_grid(&self) -> bool {
        false
    }

    fn execute(&mut self, ctx: &MoveContext<'_>, requests: &[MoveRequest], positions: &mut [Vec2]) {
        self.order.clear();
        let (inv, w, h) = (self.inv_cell, self.width, self.height);
        for (i, (m, request)) in self.outcomes.iter_mut().zip(requests).enumerate() {
            *m = MoveOutcome { pending: request.wants_move, ..MoveOutcome::default() };
            if request.wants_move {
                let from = Self::index_in(inv, w, h, positions[i]) as u32;
                let to = Self::index_in(inv, w, h, request.target) as u32;
                self.order.push(Claim { priority: request.priority, id: ctx.ids[i].0, slot: i as u32, from, to });
            }
        }
        // A cell asked for by one robot is its; the requests for a contested cell go, by falling
        // priority (ties: the higher id), to the first.
        for c in &self.order {
            let t = c.to as usize;
            if Self::get(&self.claimed, t) {
                Self::set(&mut self.contested, t, true);
            } else {
                Self::set(&mut self.claimed, t, true);
            }
        }
        let contested = &self.contested;
        let split = partition(&mut self.order, |c| !Self::get(contested, c.to as usize));
        self.order[split..].sort_unstable_by_key(|c| std::cmp::Reverse((c.priority, c.id)));
        for c in &self.order[split..] {
            Self::set(&mut self.claimed, c.to as usize, false);
        }
        let mut winners = split;
        for k in split..self.order.len() {
            let c = self.order[k];
            if Self::get(&self.claimed, c.to as usize) {
                let m = &mut self.outcomes[c.slot as usize];
                m.blocked_by_robot = true;
                m.stuck = true;
            } else {
                Self::set(&mut self.claimed, c.to as usize, true);
                self.order[winners] = c;
                winners += 1;
            }
        }
        self.order.truncate(winners);
        for c in &self.order {
            Self::set(&mut self.claimed, c.to as usize, false);
            Self::set(&mut self.contested, c.to as usize, false);
        }
        if self.moves == PixelMoves::Synchronous {
            // A winner moves when its cell was empty at `t − 1`. The winners' cells are distinct
            // and were empty, so the moves do not depend on each other: the movers are read off
            // the occupancy as it was, then moved; the others are left in `order`.
            let occupied = &self.occupied;
            let movers = partition(&mut self.order, |c| !Self::get(occupied, c.to as usize));
            for c in &self.order[..movers] {
                Self::set(&mut self.occupied, c.from as usize, false);
            }
            for &c in &self.order[..movers] {
                Self::set(&mut self.occupied, c.to as usize, true);
                accept(&mut self.outcomes, positions, requests, c);
            }
            self.order.drain(..movers);
        } else {
            // A winner moves once its cell is empty. Only its winner may enter a cell, so a cell
            // once empty stays empty for it: the robots that move are those whose line of
            // occupants ends at an empty cell, whatever the order of the passes. Each pass goes
            // the other way through the claims left, so that a line is usually resolved in a pass
            // or two.
            loop {
                let before = self.order.len();
                let mut kept = 0;
                for k in 0..before {
                    let c = self.order[k];
                    if Self::get(&self.occupied, c.to as usize) {
                        self.order[kept] = c;
                        kept += 1;
                    } else {
                        Self::set(&mut self.occupied, c.from as usize, false);
                        Self::set(&mut self.occupied, c.to as usize, true);
                        accept(&mut self.outcomes, positions, requests, c);
                    }
                }
                self.order.truncate(kept);
                if kept == before || kept == 0 {
                    break;
                }
                self.order.reverse();
            }
        }
        // The claims left did not move: blocked by a robot.
        for c in &self.order {
            let m = &mut self.outcomes[c.slot as usize];
            m.blocked_by_robot = true;
            m.stuck = true;
        }
    }

    fn outcomes(&self) -> &[MoveOutcome] {
        &self.outcomes
    }

    /// A robot is a cell: the occupancy keeps two robots off one cell by construction, and the
    /// step's disc-overlap count does not apply.
    fn solid(&self) -> bool {
        false
    }
}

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
    fn solid(&self) -> bool {
        each_physics!(self, p => p.solid())
    }

    #[inline]
    fn displacement(&self, from: Vec2, to: Vec2) -> Vec2 {
        each_physics!(self, p => p.displacement(from, to))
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

#[cfg(test)]
mod pixel_tests {
    use super::*;
    use crate::scenario::{MapSpec, PhysicsKind, Scenario};
    use rand::SeedableRng;
    use rand_pcg::Pcg32;

    /// A pixel world on `rows` (first row at the top) with `count` robots.
    fn world(rows: &[&str], count: u32, speed: PixelSpeed) -> (World, RobotParams, PixelGrid) {
        world_with(rows, count, speed, PixelMoves::Synchronous)
    }

    fn world_with(rows: &[&str], count: u32, speed: PixelSpeed, moves: PixelMoves) -> (World, RobotParams, PixelGrid) {
        let mut s = Scenario::builtin("extractor").expect("built in");
        s.world.map = MapSpec::Ascii { rows: rows.iter().map(|r| r.to_string()).collect(), cell_size: 1.0 };
        s.world.mines.clear();
        // The base on the top-right cell, free in every map here.
        let (w, h) = (rows[0].len() as f32, rows.len() as f32);
        s.world.base = crate::BaseSpec { position: [w - 0.5, h - 0.5], radius: 0.5 };
        s.world.physics = PhysicsKind::Pixel;
        s.robots.count = count;
        let raster = crate::Raster::from_ascii(rows, 1.0).expect("map");
        let world = World::new(&s, raster).expect("world");
        let physics = PixelGrid::new(&world, &s.robots, speed, moves);
        (world, s.robots, physics)
    }

    /// Robots at cell centres `cells`, asking for the cells `targets` (`None`: stay) with
    /// `priorities`; returns the outcomes and the positions after the step.
    fn resolve(
        rows: &[&str],
        cells: &[(u32, u32)],
        targets: &[Option<(u32, u32)>],
        priorities: &[u64],
    ) -> (Vec<MoveOutcome>, Vec<Vec2>) {
        resolve_with(PixelMoves::Synchronous, rows, cells, targets, priorities)
    }

    /// [`resolve`] under the rule `moves`.
    fn resolve_with(
        moves: PixelMoves,
        rows: &[&str],
        cells: &[(u32, u32)],
        targets: &[Option<(u32, u32)>],
        priorities: &[u64],
    ) -> (Vec<MoveOutcome>, Vec<Vec2>) {
        let (world, robots, mut physics) = world_with(rows, cells.len() as u32, PixelSpeed::WholeCell, moves);
        let centre = |(x, y): (u32, u32)| world.raster.cell_centre(x, y);
        let mut positions: Vec<Vec2> = cells.iter().map(|&c| centre(c)).collect();
        let requests: Vec<MoveRequest> = targets
            .iter()
            .zip(&positions)
            .zip(priorities)
            .map(|((t, &p), &priority)| match t {
                Some(c) => MoveRequest { target: centre(*c), priority, wants_move: true },
                None => MoveRequest { target: p, priority: 0, wants_move: false },
            })
            .collect();
        let ids: Vec<RobotId> = (0..cells.len() as u32).map(RobotId).collect();
        let grid = NeighbourGrid::new(world.raster.world_size(), 8.0);
        let ctx = MoveContext { robots: &robots, ids: &ids, grid: &grid, rounds: 3, parallel: false };
        physics.prepare(&positions);
        physics.execute(&ctx, &requests, &mut positions);
        (physics.outcomes().to_vec(), positions)
    }

    const OPEN: [&str; 3] = [".....", ".....", "....."];

    #[test]
    fn two_robots_that_want_one_cell_the_higher_priority_wins() {
        // Robots at (1, 1) and (3, 1) both ask for (2, 1). Robot 1 has the higher priority: it
        // moves to (2.5, 1.5); robot 0 stays at (1.5, 1.5), blocked by a robot.
        let (out, pos) = resolve(&OPEN, &[(1, 1), (3, 1)], &[Some((2, 1)), Some((2, 1))], &[5, 9]);
        assert!(out[1].accepted && !out[1].blocked_by_robot);
        assert!(!out[0].accepted && out[0].blocked_by_robot);
        assert_eq!(pos, vec![Vec2::new(1.5, 1.5), Vec2::new(2.5, 1.5)]);
        // The other way round, and equal priorities go to the higher id.
        let (out, pos) = resolve(&OPEN, &[(1, 1), (3, 1)], &[Some((2, 1)), Some((2, 1))], &[9, 5]);
        assert!(out[0].accepted && out[1].blocked_by_robot && !out[1].accepted);
        assert_eq!(pos[0], Vec2::new(2.5, 1.5));
        let (out, _) = resolve(&OPEN, &[(1, 1), (3, 1)], &[Some((2, 1)), Some((2, 1))], &[7, 7]);
        assert!(out[1].accepted && out[0].blocked_by_robot);
    }

    #[test]
    fn a_cell_held_by_a_robot_that_stays_blocks_under_both_rules() {
        // Robot 1 at (2, 1) stays: robot 0 from (1, 1) is blocked by it.
        for moves in [PixelMoves::Synchronous, PixelMoves::Chain] {
            let (out, pos) = resolve_with(moves, &OPEN, &[(1, 1), (2, 1)], &[Some((2, 1)), None], &[3, 0]);
            assert!(out[0].blocked_by_robot && !out[0].accepted && !out[1].accepted, "{moves:?}");
            assert_eq!(pos[0], Vec2::new(1.5, 1.5));
        }
    }

    #[test]
    fn a_line_of_robots_advances_by_its_head_when_synchronous() {
        // A line of three moving right, the last one first in priority. Synchronously, only the
        // head's cell was empty at t − 1: it moves; the two behind it are hindered by a robot.
        let cells = [(0, 1), (1, 1), (2, 1)];
        let targets = [Some((1, 1)), Some((2, 1)), Some((3, 1))];
        let (out, pos) = resolve(&OPEN, &cells, &targets, &[9, 5, 1]);
        assert!(out[2].accepted && !out[2].blocked_by_robot, "{out:?}");
        assert!(out[..2].iter().all(|m| !m.accepted && m.blocked_by_robot && m.stuck), "{out:?}");
        assert_eq!(pos, vec![Vec2::new(0.5, 1.5), Vec2::new(1.5, 1.5), Vec2::new(3.5, 1.5)]);
        // Whatever the priorities: the result does not depend on them when no cell is contested.
        let (again, pos_again) = resolve(&OPEN, &cells, &targets, &[1, 5, 9]);
        assert_eq!((again, pos_again), (out, pos));
        // A robot may enter a cell left empty at t − 1 beside a mover: (0, 0) → (1, 0) while the
        // robot at (1, 1) goes to (2, 2).
        let (out, pos) = resolve(&OPEN, &[(0, 0), (1, 1)], &[Some((1, 0)), Some((2, 2))], &[1, 2]);
        assert!(out.iter().all(|m| m.accepted && !m.blocked_by_robot), "{out:?}");
        assert_eq!(pos, vec![Vec2::new(1.5, 0.5), Vec2::new(2.5, 2.5)]);
    }

    #[test]
    fn a_line_moves_as_one_under_the_chain_rule() {
        let (out, pos) = resolve_with(
            PixelMoves::Chain,
            &OPEN,
            &[(0, 1), (1, 1), (2, 1)],
            &[Some((1, 1)), Some((2, 1)), Some((3, 1))],
            &[9, 5, 1],
        );
        assert!(out.iter().all(|m| m.accepted && !m.blocked_by_robot), "{out:?}");
        assert_eq!(pos, vec![Vec2::new(1.5, 1.5), Vec2::new(2.5, 1.5), Vec2::new(3.5, 1.5)]);
        // The same line whose head is held by a robot that stays: nobody moves.
        let (out, _) = resolve_with(
            PixelMoves::Chain,
            &OPEN,
            &[(0, 1), (1, 1), (2, 1), (3, 1)],
            &[Some((1, 1)), Some((2, 1)), Some((3, 1)), None],
            &[9, 5, 1, 0],
        );
        assert!(out[..3].iter().all(|m| !m.accepted && m.blocked_by_robot), "{out:?}");
    }

    #[test]
    fn robots_do_not_swap_or_rotate_through_each_other() {
        for moves in [PixelMoves::Synchronous, PixelMoves::Chain] {
            let (out, _) = resolve_with(moves, &OPEN, &[(1, 1), (2, 1)], &[Some((2, 1)), Some((1, 1))], &[1, 2]);
            assert!(out.iter().all(|m| !m.accepted && m.blocked_by_robot));
            // A cycle of four in a 2 × 2 block.
            let (out, _) = resolve_with(
                moves,
                &OPEN,
                &[(1, 0), (2, 0), (2, 1), (1, 1)],
                &[Some((2, 0)), Some((2, 1)), Some((1, 1)), Some((1, 0))],
                &[1, 2, 3, 4],
            );
            assert!(out.iter().all(|m| !m.accepted && m.blocked_by_robot), "{moves:?}");
        }
    }

    #[test]
    fn the_octant_of_a_vector_gives_the_neighbour_cell() {
        assert_eq!(octant_offset(Vec2::new(1.0, 0.0)), (1, 0));
        assert_eq!(octant_offset(Vec2::new(1.0, 0.4)), (1, 0)); // 21.8° < 22.5°
        assert_eq!(octant_offset(Vec2::new(1.0, 0.42)), (1, 1)); // 22.8° > 22.5°
        assert_eq!(octant_offset(Vec2::new(-0.3, -0.3)), (-1, -1));
        assert_eq!(octant_offset(Vec2::new(0.0, -2.0)), (0, -1));
        assert_eq!(octant_offset(Vec2::ZERO), (0, 0));
    }

    #[test]
    fn aim_stops_at_walls_and_diagonal_gaps() {
        // Row 0 is the bottom: "#.#" with an obstacle at (0, 0) and (2, 0); the robot at (1, 1).
        let rows = ["...", "...", "#.#"];
        let (world, robots, physics) = world(&rows, 1, PixelSpeed::WholeCell);
        let mut rng = Pcg32::seed_from_u64(1);
        let from = Vec2::new(1.5, 1.5);
        let aim = |d: Vec2, rng: &mut Pcg32| physics.aim(&world, &robots, from, d, rng);
        assert_eq!(aim(Vec2::new(0.0, -0.2), &mut rng), Aim { target: Vec2::new(1.5, 0.5), wall_cut: false });
        assert_eq!(aim(Vec2::new(-0.3, -0.3), &mut rng), Aim { target: from, wall_cut: true });
        assert_eq!(aim(Vec2::new(0.3, 0.3), &mut rng), Aim { target: Vec2::new(2.5, 2.5), wall_cut: false });
        // Off the map is an obstacle.
        let top = Vec2::new(1.5, 2.5);
        assert_eq!(physics.aim(&world, &robots, top, Vec2::Y, &mut rng), Aim { target: top, wall_cut: true });
        // Squeezing diagonally between two obstacles that touch at a corner is refused.
        let rows = ["...", "#..", ".#."];
        let (world, robots, physics) = self::world(&rows, 1, PixelSpeed::WholeCell);
        let a = physics.aim(&world, &robots, Vec2::new(0.5, 0.5), Vec2::new(0.5, 0.5), &mut rng);
        assert_eq!(a, Aim { target: Vec2::new(0.5, 0.5), wall_cut: true });
    }

    #[test]
    fn a_probabilistic_robot_moves_with_the_chance_of_its_speed() {
        let (world, robots, physics) = world(&OPEN, 1, PixelSpeed::Probabilistic);
        let (whole_world, _, whole) = self::world(&OPEN, 1, PixelSpeed::WholeCell);
        let from = Vec2::new(2.5, 1.5);
        let mut rng = Pcg32::seed_from_u64(7);
        let moves = (0..10_000)
            .filter(|_| physics.aim(&world, &robots, from, Vec2::new(0.3, 0.0), &mut rng).target != from)
            .count();
        // Binomial(10,000, 0.3): sd 46, so 3,000 ± 230 is five sd.
        assert!((2_770..=3_230).contains(&moves), "{moves} moves in 10,000");
        // A displacement of a cell or more always moves, and the whole-cell rule draws nothing.
        let mut a = Pcg32::seed_from_u64(3);
        let b = a.clone();
        assert_ne!(physics.aim(&world, &robots, from, Vec2::new(1.2, 0.0), &mut a).target, from);
        assert_ne!(whole.aim(&whole_world, &robots, from, Vec2::new(0.01, 0.0), &mut a).target, from);
        assert_eq!(rand::Rng::next_u64(&mut a), rand::Rng::next_u64(&mut b.clone()));
    }
}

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

#[cfg(test)]
mod commit_tests {
    use super::*;
    use proptest::prelude::*;

    /// Verdicts drawn from a code: accepted, refused, or retry (behind some slot).
    fn verdict(code: u8, slot: u32) -> Verdict {
        match code % 3 {
            0 => Verdict::Accepted,
            1 => Verdict::Refused,
            _ => Verdict::Retry(slot / 2),
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(48))]
        /// The commit of a round split in halves on the pool (with the robots to retry moved after
        /// each half's) leaves the same positions, outcomes and list to retry as one pass over it.
        #[test]
        fn a_split_commit_equals_one_pass(
            robots in 1usize..20_000,
            stride in 1usize..4,
            codes in proptest::collection::vec(any::<u8>(), 1..20_000),
        ) {
            let pending: Vec<u32> = (0..robots).step_by(stride).map(|k| k as u32).collect();
            let verdicts: Vec<Verdict> =
                pending.iter().zip(codes.iter().cycle()).map(|(&slot, &code)| verdict(code, slot)).collect();
            let requests: Vec<MoveRequest> = (0..robots)
                .map(|k| MoveRequest { target: Vec2::new(k as f32, 1.0), priority: k as u64, wants_move: true })
                .collect();
            let run = |parallel: bool| {
                let (mut pending, mut verdicts) = (pending.clone(), verdicts.clone());
                let mut positions = vec![Vec2::ZERO; robots];
                let mut outcomes = vec![MoveOutcome { pending: true, ..MoveOutcome::default() }; robots];
                let pool = rayon::ThreadPoolBuilder::new().num_threads(3).build().expect("a pool");
                let kept = pool.install(|| {
                    commit_round(&mut pending, &mut verdicts, &requests, &mut positions, &mut outcomes, 0, parallel)
                });
                pending.truncate(kept);
                verdicts.truncate(kept);
                (pending, verdicts, positions, outcomes)
            };
            let one_pass = run(false);
            prop_assert!(one_pass.0.windows(2).all(|w| w[0] < w[1]), "the robots to retry stay in slot order");
            prop_assert!(one_pass.1.iter().all(|&v| stays_pending(v)));
            prop_assert_eq!(run(true), one_pass);
        }
    }

    #[test]
    fn the_list_of_robots_that_want_to_move_is_the_same_found_in_parts() {
        // 70,000 robots (above `INDICES_PARALLEL_FROM`), every third wanting to move: the list found
        // by ranges on the pool equals the serial pass's, and the outcomes are reset alike.
        let robots = 70_000;
        let requests: Vec<MoveRequest> = (0..robots)
            .map(|k| MoveRequest { target: Vec2::ZERO, priority: 0, wants_move: k % 3 == 1 || k == robots - 1 })
            .collect();
        let run = |parallel: bool| {
            let mut physics = ContinuousDiscs {
                contact_grid: None,
                outcomes: vec![MoveOutcome { accepted: true, stuck: true, ..MoveOutcome::default() }; robots],
                pending: Vec::new(),
                verdicts: Vec::new(),
                reference: false,
            };
            let (grid, ids) = (
                NeighbourGrid::new(Vec2::splat(10.0), 1.0),
                (0..robots as u32).map(crate::RobotId).collect::<Vec<_>>(),
            );
            let params = RobotParams::default();
            let ctx = MoveContext { robots: &params, ids: &ids, grid: &grid, rounds: 0, parallel };
            let mut positions = vec![Vec2::ZERO; robots];
            physics.resolve(&ctx, &requests, &mut positions);
            (physics.pending, physics.outcomes)
        };
        let serial = run(false);
        assert_eq!(serial.0.len(), robots / 3 + 1);
        assert_eq!(serial.0.first(), Some(&1));
        assert_eq!(serial.0.last(), Some(&(robots as u32 - 1)));
        assert!(
            serial
                .1
                .iter()
                .zip(&requests)
                .all(|(m, r)| *m == MoveOutcome { pending: r.wants_move, ..MoveOutcome::default() })
        );
        assert_eq!(run(true), serial);
    }
}
