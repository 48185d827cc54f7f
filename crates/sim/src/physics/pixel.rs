//! The paper's pixel world: one robot, one cell (Fig. 5).

use super::*;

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
        let x = crate::space::raster::clamped_cell(p.x * inv_cell, width - 1);
        let y = crate::space::raster::clamped_cell(p.y * inv_cell, height - 1);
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
