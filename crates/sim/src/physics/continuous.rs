//! The continuous world: robots as discs that never overlap each other or an obstacle.

use super::*;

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
    #[cfg(test)]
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
            crate::space::ids::indices_where(&self.outcomes, |m| m.pending, |i| i, true, &mut self.pending);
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
