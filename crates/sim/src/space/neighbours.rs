//! The neighbour queries of one sensing robot over the step's uniform grid, one by one or in
//! SIMD lanes, and the slot-ordered copies of the robots the lane scans read. Nothing here
//! allocates per query.

use altruist_model::fast::lanes::LANE_INDEX;
use glam::Vec2;

use crate::space::grid::{NeighbourGrid, nearest_image};
use crate::space::ids::RobotId;
use crate::space::robots::{Columns, RobotState};

/// One neighbour as a robot senses it.
#[derive(Clone, Copy, Debug)]
pub struct Neighbour<'a, S> {
    /// Its id.
    pub robot_id: RobotId,
    /// Vector from the sensing robot to it.
    pub offset: Vec2,
    /// `|offset|²`.
    pub distance_squared: f32,
    /// The step's part of its state.
    pub state: &'a RobotState,
    /// The behaviour's part of its state.
    pub own: &'a S,
}

/// The neighbour queries of one sensing robot (the step's uniform grid; nothing is allocated).
pub struct Neighbours<'a, S> {
    pub(crate) grid: &'a NeighbourGrid,
    pub(crate) robots: &'a Columns<S>,
    /// The robots' positions and behaviour states in `grid`'s slot order.
    pub(crate) by_slot: &'a BySlot<S>,
    pub(crate) me: u32,
    pub(crate) origin: Vec2,
    pub(crate) periodic: bool,
    /// The behaviour declared [`Behaviour::SENSES_NEIGHBOURS`](crate::Behaviour::SENSES_NEIGHBOURS): without it the grid may be stale,
    /// and a query fails a debug assertion.
    pub(crate) declared: bool,
}

impl<S> Clone for Neighbours<'_, S> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<S> Copy for Neighbours<'_, S> {}

impl<S> Neighbours<'_, S> {
    /// Calls `f` for every other robot within `radius`, in an order fixed by positions and ids.
    /// Only for behaviours with [`Behaviour::SENSES_NEIGHBOURS`](crate::Behaviour::SENSES_NEIGHBOURS) (otherwise the grid may be stale).
    #[inline]
    pub fn for_each_within(&self, radius: f32, mut f: impl FnMut(Neighbour<'_, S>)) {
        debug_assert!(self.declared, "a behaviour that reads its neighbours must declare SENSES_NEIGHBOURS");
        let robots = self.robots;
        let mut visit = |j: u32, offset: Vec2, d2: f32| {
            if j != self.me {
                let k = j as usize;
                f(Neighbour {
                    robot_id: robots.ids[k],
                    offset,
                    distance_squared: d2,
                    state: &robots.states[k],
                    own: &robots.own[k],
                });
            }
        };
        if self.periodic {
            self.grid.for_each_within_periodic(self.origin, radius, &mut visit);
        } else {
            self.grid.for_each_within(self.origin, radius, |j, q, d2| visit(j, q - self.origin, d2));
        }
    }
}

/// The SIMD vector of the lane scans ([`Neighbours::for_each_lanes_within`], the sensing in lanes):
/// eight `f32` lanes, from the `wide` crate (SSE2 pairs on x86-64 without AVX, NEON on AArch64,
/// plain arrays elsewhere); every operation is the lane-wise IEEE one, so a lane gives what the
/// scalar code gives. The width of the lanes, [`LANES`], is the model's.
pub use altruist_model::fast::lanes::{LANES, f32x8};

/// The sum of eight lanes in the lane scan's one fixed tree: `(l0 + l4) + (l2 + l6)` plus
/// `(l1 + l5) + (l3 + l7)`, i.e. lanes `l` and `l + 4`, then `+ 2`, then `+ 1`. A behaviour that
/// sums a quantity over its neighbours in lanes ([`Neighbours::for_each_lanes_within`]) and the same
/// quantity over [`Neighbours::for_each_within_by_lane`], lane by lane, gets the same total to the
/// bit when both reduce with this.
#[inline]
pub fn lane_sum(v: [f32; LANES]) -> f32 {
    let s4 = [v[0] + v[4], v[1] + v[5], v[2] + v[6], v[3] + v[7]];
    let s2 = [s4[0] + s4[2], s4[1] + s4[3]];
    s2[0] + s2[1]
}

/// Up to [`LANES`] candidate neighbours of one sensing robot: the robots of consecutive grid slots
/// of one slot range, lane `l` holding the candidate at offset `o` of its range with `o mod 8 = l`.
///
/// The lanes outside [`NeighbourLanes::mask`] (farther than the radius, the robot itself, or past
/// the end of the range) hold some robot's data: mask what a lane contributes with
/// [`NeighbourLanes::keep`].
#[derive(Clone, Copy, Debug)]
pub struct NeighbourLanes<'a, S> {
    /// `x` of the vector from the sensing robot to each candidate (its nearest image in a periodic
    /// world).
    pub offset_x: f32x8,
    /// `y` of that vector.
    pub offset_y: f32x8,
    /// `offset_x² + offset_y²`.
    pub distance_squared: f32x8,
    /// All bits set in the lanes of neighbours (within the radius, not the robot itself), zero in
    /// the others.
    pub mask: f32x8,
    /// Bit `l` set when lane `l` holds a neighbour (never zero: empty chunks are skipped).
    pub bits: u32,
    /// The memory slot of each lane's robot.
    slots: [u32; LANES],
    /// The grid slot of lane 0; lane `l` holds grid slot `min(first + l, last)`.
    first: usize,
    last: usize,
    ids: &'a [RobotId],
    states: &'a [RobotState],
    own: &'a [S],
    own_by_slot: &'a [S],
    shown_x: &'a [f32],
    shown_y: &'a [f32],
}

impl<'a, S> NeighbourLanes<'a, S> {
    /// `v` in the lanes of neighbours, `+0` in the others (a bitwise and: adding it to an
    /// accumulator that started at `+0` is the same as not adding it).
    #[inline(always)]
    pub fn keep(&self, v: f32x8) -> f32x8 {
        v & self.mask
    }

    /// Number of neighbours in the lanes.
    #[inline(always)]
    pub fn count(&self) -> u32 {
        self.bits.count_ones()
    }

    /// `f` of every lane's robot (its step state and the behaviour's state), as two lane vectors
    /// (`x`, `y`); mask the result with [`NeighbourLanes::keep`].
    #[inline(always)]
    pub fn gather(&self, f: impl Fn(&'a RobotState, &'a S) -> Vec2) -> (f32x8, f32x8) {
        let (mut x, mut y) = ([0.0f32; LANES], [0.0f32; LANES]);
        for l in 0..LANES {
            let k = self.slots[l] as usize;
            let v = f(&self.states[k], &self.own[k]);
            x[l] = v.x;
            y[l] = v.y;
        }
        (f32x8::from(x), f32x8::from(y))
    }

    /// `f` of every lane's robot's step state (its last move, say), as two lane vectors (`x`, `y`):
    /// [`NeighbourLanes::gather`] without the behaviour's state.
    #[inline(always)]
    pub fn gather_state(&self, f: impl Fn(&'a RobotState) -> Vec2) -> (f32x8, f32x8) {
        self.gather_from(self.states, f)
    }

    /// `f` of every lane's robot's behaviour state, as two lane vectors (`x`, `y`), read from the
    /// states' copy in slot order (contiguous for a whole chunk).
    #[inline(always)]
    pub fn gather_own(&self, f: impl Fn(&'a S) -> Vec2) -> (f32x8, f32x8) {
        let (mut x, mut y) = ([0.0f32; LANES], [0.0f32; LANES]);
        if self.last == self.first + LANES - 1 {
            let chunk = &self.own_by_slot[self.first..self.first + LANES];
            for l in 0..LANES {
                let v = f(&chunk[l]);
                x[l] = v.x;
                y[l] = v.y;
            }
        } else {
            for l in 0..LANES {
                let v = f(&self.own_by_slot[(self.first + l).min(self.last)]);
                x[l] = v.x;
                y[l] = v.y;
            }
        }
        (f32x8::from(x), f32x8::from(y))
    }

    /// Every lane's robot's shown vector ([`Batches::shown`](crate::fast::Batches::shown)), as two
    /// lane vectors (`x`, `y`): two loads for a whole chunk. Zero when the behaviour shows none.
    #[inline(always)]
    pub fn shown(&self) -> (f32x8, f32x8) {
        if let (Some(x), Some(y)) = (as_lanes(self.shown_x, self.first), as_lanes(self.shown_y, self.first))
            && self.last == self.first + LANES - 1
        {
            return (f32x8::from(*x), f32x8::from(*y));
        }
        if self.shown_x.is_empty() {
            return (f32x8::ZERO, f32x8::ZERO);
        }
        let (mut x, mut y) = ([0.0f32; LANES], [0.0f32; LANES]);
        for l in 0..LANES {
            let k = (self.first + l).min(self.last);
            (x[l], y[l]) = (self.shown_x[k], self.shown_y[k]);
        }
        (f32x8::from(x), f32x8::from(y))
    }

    /// `f` of every lane's robot's entry of one column (one slice indexed per lane).
    #[inline(always)]
    fn gather_from<T>(&self, column: &'a [T], f: impl Fn(&'a T) -> Vec2) -> (f32x8, f32x8) {
        let (mut x, mut y) = ([0.0f32; LANES], [0.0f32; LANES]);
        for l in 0..LANES {
            let v = f(&column[self.slots[l] as usize]);
            x[l] = v.x;
            y[l] = v.y;
        }
        (f32x8::from(x), f32x8::from(y))
    }

    /// The neighbour in lane `l`, if that lane holds one.
    pub fn neighbour(&self, l: usize) -> Option<Neighbour<'a, S>> {
        if l >= LANES || self.bits >> l & 1 == 0 {
            return None;
        }
        let k = self.slots[l] as usize;
        Some(Neighbour {
            robot_id: self.ids[k],
            offset: Vec2::new(self.offset_x.to_array()[l], self.offset_y.to_array()[l]),
            distance_squared: self.distance_squared.to_array()[l],
            state: &self.states[k],
            own: &self.own[k],
        })
    }
}

/// `s[k..k + LANES]` as an array, if `s` has that many items from `k`.
#[inline(always)]
fn as_lanes<T>(s: &[T], k: usize) -> Option<&[T; LANES]> {
    s.get(k..k + LANES).and_then(|c| c.try_into().ok())
}

/// The robots' positions (by field), behaviour states and shown vectors (by field) in the signal
/// grid's slot order, copied after each rebuild for a behaviour that senses its neighbours: slot
/// `k` holds robot `cell_order[k]`. The lane scan loads a chunk's `x`, `y`, states and shown
/// vectors as contiguous runs instead of deinterleaving `Vec2`s and following the slot → memory
/// map.
#[derive(Clone, Debug)]
pub(crate) struct BySlot<S> {
    pub x: Vec<f32>,
    pub y: Vec<f32>,
    pub own: Vec<S>,
    /// Empty unless the behaviour shows a vector.
    pub shown_x: Vec<f32>,
    pub shown_y: Vec<f32>,
}

impl<S> Default for BySlot<S> {
    fn default() -> Self {
        BySlot { x: Vec::new(), y: Vec::new(), own: Vec::new(), shown_x: Vec::new(), shown_y: Vec::new() }
    }
}

impl<S: Copy + Send + Sync> BySlot<S> {
    /// Copies `positions` and `own` into `order` (the grid's cell order), and `shown` of each
    /// robot's states when `with_shown`.
    pub fn copy(
        &mut self,
        order: &[u32],
        (positions, states, own): (&[Vec2], &[RobotState], &[S]),
        (shown, with_shown): (impl Fn(&RobotState, &S) -> Vec2 + Sync, bool),
        parallel: bool,
    ) {
        use rayon::prelude::*;
        let n = order.len();
        if self.own.len() != n {
            // Once: the number of robots does not change.
            self.own = order.iter().map(|&i| own[i as usize]).collect();
            self.x = vec![0.0; n];
            self.y = vec![0.0; n];
        }
        let copy = |(((x, y), o), &i): (((&mut f32, &mut f32), &mut S), &u32)| {
            let i = i as usize;
            (*x, *y, *o) = (positions[i].x, positions[i].y, own[i]);
        };
        let (xs, ys, os) = (&mut self.x, &mut self.y, &mut self.own);
        if parallel {
            xs.par_iter_mut()
                .zip(ys.par_iter_mut())
                .zip(os.par_iter_mut())
                .zip(order)
                .with_min_len(4096)
                .for_each(copy);
        } else {
            xs.iter_mut().zip(ys.iter_mut()).zip(os.iter_mut()).zip(order).for_each(copy);
        }
        if !with_shown {
            return;
        }
        self.shown_x.resize(n, 0.0);
        self.shown_y.resize(n, 0.0);
        let copy = |((x, y), &i): ((&mut f32, &mut f32), &u32)| {
            let v = shown(&states[i as usize], &own[i as usize]);
            (*x, *y) = (v.x, v.y);
        };
        let (xs, ys) = (&mut self.shown_x, &mut self.shown_y);
        if parallel {
            xs.par_iter_mut().zip(ys.par_iter_mut()).zip(order).with_min_len(4096).for_each(copy);
        } else {
            xs.iter_mut().zip(ys.iter_mut()).zip(order).for_each(copy);
        }
    }

    /// Bytes per robot, with or without the shown vectors.
    pub fn bytes_per_robot(with_shown: bool) -> usize {
        (2 + 2 * with_shown as usize) * std::mem::size_of::<f32>() + std::mem::size_of::<S>()
    }
}

/// How one range of grid slots is measured from the sensing robot.
#[derive(Clone, Copy, Debug)]
enum RangeFrame {
    /// `offset = q − origin` (`origin` is the robot's centre minus the range's periodic shift).
    Shifted(Vec2),
    /// The nearest image of `q − p` in a periodic world of this extent (the radius is half the
    /// period or more, so ranges cannot be shifted as a whole).
    NearestImage(Vec2, Vec2),
}

impl RangeFrame {
    /// The offset of a robot at `q` (the scalar reference of [`RangeFrame::lanes`]).
    #[inline(always)]
    fn offset(self, q: Vec2) -> Vec2 {
        match self {
            RangeFrame::Shifted(origin) => Vec2::new(q.x - origin.x, q.y - origin.y),
            RangeFrame::NearestImage(p, extent) => {
                Vec2::new(nearest_image(q.x - p.x, extent.x), nearest_image(q.y - p.y, extent.y))
            }
        }
    }

    /// The offsets of robots at `(x, y)`, lane by lane as [`RangeFrame::offset`].
    #[inline(always)]
    fn lanes(self, x: f32x8, y: f32x8) -> (f32x8, f32x8) {
        use wide::{CmpGt, CmpLt};
        match self {
            RangeFrame::Shifted(origin) => (x - f32x8::splat(origin.x), y - f32x8::splat(origin.y)),
            RangeFrame::NearestImage(p, extent) => {
                let near = |d: f32x8, e: f32| {
                    let (half, e) = (f32x8::splat(0.5 * e), f32x8::splat(e));
                    let low = d.cmp_lt(-half).blend(d + e, d);
                    d.cmp_gt(half).blend(d - e, low)
                };
                (near(x - f32x8::splat(p.x), extent.x), near(y - f32x8::splat(p.y), extent.y))
            }
        }
    }
}

impl<'a, S> Neighbours<'a, S> {
    /// The neighbours within `radius` of the sensing robot in chunks of [`LANES`] SIMD lanes,
    /// rather than one call per neighbour: the grid's contiguous slot ranges that may hold them
    /// (rows of cells, cut to the disc's chord in a periodic world), each scanned eight slots at a
    /// time, with offsets, `d²` and the mask computed in lanes. A chunk without a neighbour is
    /// skipped. Every neighbour is in exactly one lane of one chunk, and chunks come in an order
    /// fixed by positions and ids, as with [`Neighbours::for_each_within`].
    ///
    /// [`Neighbours::for_each_within_by_lane`] is its scalar reference: the same neighbours with
    /// the same offsets, each with its lane. Only for behaviours with
    /// [`Behaviour::SENSES_NEIGHBOURS`](crate::Behaviour::SENSES_NEIGHBOURS).
    #[inline]
    pub fn for_each_lanes_within(&self, radius: f32, mut f: impl FnMut(&NeighbourLanes<'a, S>)) {
        debug_assert!(self.declared, "a behaviour that reads its neighbours must declare SENSES_NEIGHBOURS");
        use wide::{CmpEq, CmpLe, CmpLt};
        let (positions, entries) = (self.grid.slot_positions(), self.grid.cell_order());
        let r2 = f32x8::splat(radius * radius);
        let me = wide::i32x8::splat(self.me as i32);
        let (robots, own_by_slot) = (self.robots, &self.by_slot.own[..]);
        let (slot_x, slot_y) = (&self.by_slot.x[..], &self.by_slot.y[..]);
        let (shown_x, shown_y) = (&self.by_slot.shown_x[..], &self.by_slot.shown_y[..]);
        let scan = |range: std::ops::Range<usize>, frame: RangeFrame| {
            let mut k = range.start;
            while k < range.end {
                let n = (range.end - k).min(LANES);
                let (mut xs, mut ys, mut slots) = ([0.0f32; LANES], [0.0f32; LANES], [0u32; LANES]);
                // Eight whole slots whenever the grid has them (the lanes past the range's end,
                // masked below, hold the next slots' robots); the last slots clamped otherwise.
                let last = if let (Some(x), Some(y), Some(e)) =
                    (as_lanes(slot_x, k), as_lanes(slot_y, k), as_lanes(entries, k))
                {
                    (xs, ys, slots) = (*x, *y, *e);
                    k + LANES - 1
                } else {
                    for l in 0..LANES {
                        let j = (k + l).min(range.end - 1);
                        (xs[l], ys[l], slots[l]) = (positions[j].x, positions[j].y, entries[j]);
                    }
                    range.end - 1
                };
                let (offset_x, offset_y) = frame.lanes(f32x8::from(xs), f32x8::from(ys));
                let distance_squared = offset_x * offset_x + offset_y * offset_y;
                let slot_lanes = wide::i32x8::from(slots.map(|s| s as i32));
                // −1.0 in the robot's own lane, 0.0 elsewhere: keep the lanes equal to zero.
                let not_me = slot_lanes.cmp_eq(me).round_float().cmp_eq(f32x8::ZERO);
                let mut mask = distance_squared.cmp_le(r2) & not_me;
                if n < LANES {
                    mask &= f32x8::from(LANE_INDEX).cmp_lt(f32x8::splat(n as f32));
                }
                let bits = mask.move_mask() as u32;
                if bits != 0 {
                    f(&NeighbourLanes {
                        offset_x,
                        offset_y,
                        distance_squared,
                        mask,
                        bits,
                        slots,
                        first: k,
                        last,
                        ids: &robots.ids,
                        states: &robots.states,
                        own: &robots.own,
                        own_by_slot,
                        shown_x,
                        shown_y,
                    });
                }
                k += LANES;
            }
        };
        self.for_each_range(radius, scan);
    }

    /// The scalar reference of [`Neighbours::for_each_lanes_within`]: calls `f(lane, neighbour)`
    /// for every other robot within `radius`, in the same order, with the same offset and `d²` to
    /// the bit, and the lane `o mod 8` of its offset `o` in its slot range. A sum kept per lane
    /// and reduced with [`lane_sum`] equals the lane scan's to the bit.
    #[inline]
    pub fn for_each_within_by_lane(&self, radius: f32, mut f: impl FnMut(usize, Neighbour<'_, S>)) {
        debug_assert!(self.declared, "a behaviour that reads its neighbours must declare SENSES_NEIGHBOURS");
        let (positions, entries) = (self.grid.slot_positions(), self.grid.cell_order());
        let r2 = radius * radius;
        let robots = self.robots;
        self.for_each_range(radius, |range, frame| {
            for k in range.clone() {
                let offset = frame.offset(positions[k]);
                let d2 = offset.x * offset.x + offset.y * offset.y;
                let j = entries[k];
                if d2 <= r2 && j != self.me {
                    let s = j as usize;
                    f(
                        (k - range.start) % LANES,
                        Neighbour {
                            robot_id: robots.ids[s],
                            offset,
                            distance_squared: d2,
                            state: &robots.states[s],
                            own: &robots.own[s],
                        },
                    );
                }
            }
        });
    }

    /// The slot ranges of the lane scan and how each is measured.
    #[inline(always)]
    fn for_each_range(&self, radius: f32, mut f: impl FnMut(std::ops::Range<usize>, RangeFrame)) {
        let p = self.origin;
        if !self.periodic {
            self.grid.for_each_slot_range(p, radius, |range| f(range, RangeFrame::Shifted(p)));
        } else if !self
            .grid
            .for_each_slot_range_periodic(p, radius, |range, shift| f(range, RangeFrame::Shifted(p - shift)))
        {
            // The radius reaches half the period: every robot, at its nearest image.
            let all = 0..self.grid.slot_positions().len();
            f(all, RangeFrame::NearestImage(p, self.grid.extent()));
        }
    }
}

#[cfg(test)]
pub(crate) mod lane_tests {
    use super::*;
    use crate::behaviours::extractor::{ExtractorState, NO_MINE};
    use altruist_model::Activity;

    /// A small deterministic generator for the tests (xorshift64*), uniform in `[0, 1)`.
    fn uniform(state: &mut u64) -> f32 {
        *state ^= *state >> 12;
        *state ^= *state << 25;
        *state ^= *state >> 27;
        (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Robots at random in `extent` with random velocities and headings, in a grid of `cell`,
    /// stored in a shuffled memory order with their ids.
    pub(crate) fn robots(n: usize, extent: Vec2, cell: f32, seed: u64) -> (Columns<ExtractorState>, NeighbourGrid) {
        let mut s = seed | 1;
        let positions: Vec<Vec2> =
            (0..n).map(|_| Vec2::new(uniform(&mut s) * extent.x, uniform(&mut s) * extent.y)).collect();
        let states = (0..n)
            .map(|_| RobotState {
                velocity: Vec2::new(uniform(&mut s) - 0.5, uniform(&mut s) - 0.5),
                ..RobotState::at_rest(Activity::Idle)
            })
            .collect();
        let own = (0..n)
            .map(|_| ExtractorState {
                heading: Vec2::new(uniform(&mut s) * 2.0 - 1.0, uniform(&mut s)),
                energy: 1.0,
                load: 0.0,
                mine: NO_MINE,
                hindered: false,
                slid: false,
            })
            .collect();
        let mut columns = Columns::new(positions, states, own);
        // A memory order that is neither the ids' nor the cells' (a permutation for n prime to 3).
        assert!(!n.is_multiple_of(3), "the shuffle needs a robot count prime to 3, not {n}");
        let order: Vec<u32> = (0..n as u32).map(|k| (k * 3 + 1) % n as u32).collect();
        columns.permute(&order);
        let mut grid = NeighbourGrid::new(extent, cell);
        grid.rebuild_keyed(&columns.positions, &columns.ids);
        (columns, grid)
    }

    /// What a flocking bird sums over its neighbours: count, `Σo`, `Σ o/(d²²+1)`, `Σ velocity`,
    /// `Σ heading`, the sums as bits.
    type Sums = (u32, [u32; 8]);

    fn bits(v: [f32; 8]) -> [u32; 8] {
        v.map(f32::to_bits)
    }

    fn lanes(n: &Neighbours<'_, ExtractorState>, radius: f32) -> Sums {
        let z = f32x8::ZERO;
        let (mut count, mut acc) = (0, [z; 8]);
        n.for_each_lanes_within(radius, |c| {
            count += c.count();
            let inv = f32x8::ONE / (c.distance_squared * c.distance_squared + f32x8::ONE);
            let (vx, vy) = c.gather_state(|s| s.velocity);
            let (hx, hy) = c.gather_own(|o| o.heading);
            let (gvx, ghy) = (c.gather(|s, _| s.velocity).0, c.gather(|_, o| o.heading).1);
            let same = |a: f32x8, b: f32x8| a.to_array().map(f32::to_bits) == b.to_array().map(f32::to_bits);
            assert!(same(gvx, vx) && same(ghy, hy), "gather, gather_state and gather_own disagree");
            let (sx, sy) = c.shown();
            assert!(same(sx, hx) && same(sy, hy), "shown and gather_own disagree");
            let terms = [c.offset_x, c.offset_y, c.offset_x * inv, c.offset_y * inv, vx, vy, hx, hy];
            for (a, t) in acc.iter_mut().zip(terms) {
                *a += c.keep(t);
            }
        });
        (count, bits(acc.map(|a| lane_sum(a.to_array()))))
    }

    fn scalar(n: &Neighbours<'_, ExtractorState>, radius: f32) -> Sums {
        let (mut count, mut acc) = (0, [[0.0f32; LANES]; 8]);
        n.for_each_within_by_lane(radius, |l, nb| {
            count += 1;
            let inv = 1.0 / (nb.distance_squared * nb.distance_squared + 1.0);
            let (o, v, h) = (nb.offset, nb.state.velocity, nb.own.heading);
            let terms = [o.x, o.y, o.x * inv, o.y * inv, v.x, v.y, h.x, h.y];
            for (a, t) in acc.iter_mut().zip(terms) {
                a[l] += t;
            }
        });
        (count, bits(acc.map(lane_sum)))
    }

    #[test]
    fn the_lane_scan_equals_its_scalar_reference_to_the_bit() {
        // Periodic and bounded worlds; radii of a cell, below it, and past half the period (the
        // nearest-image fallback); extents that are not multiples of the cell.
        for (extent, cell, radius, periodic) in [
            (Vec2::new(100.0, 100.0), 10.0, 10.0f32, true),
            (Vec2::new(31.6, 25.0), 5.0, 3.7, true),
            (Vec2::new(12.0, 9.5), 4.0, 5.0, true),
            (Vec2::new(100.0, 100.0), 10.0, 10.0, false),
            (Vec2::new(31.6, 25.0), 2.5, 2.5, false),
        ] {
            let (columns, grid) = robots(700, extent, cell, extent.x.to_bits() as u64 ^ radius.to_bits() as u64);
            let mut by_slot = BySlot::default();
            // The heading, shown as the lanes' vector.
            let heading = |_: &RobotState, o: &ExtractorState| o.heading;
            let columns_ = (&columns.positions[..], &columns.states[..], &columns.own[..]);
            by_slot.copy(grid.cell_order(), columns_, (heading, true), false);
            let mut neighbours_seen = 0u64;
            for i in 0..columns.positions.len() {
                let n = Neighbours::<ExtractorState> {
                    grid: &grid,
                    robots: &columns,
                    by_slot: &by_slot,
                    me: i as u32,
                    origin: columns.positions[i],
                    periodic,
                    declared: true,
                };
                let (a, b) = (lanes(&n, radius), scalar(&n, radius));
                assert_eq!(a, b, "robot {i}, extent {extent}, radius {radius}, periodic {periodic}");
                // The same neighbours as the per-neighbour query, at the same offsets (up to the
                // rounding of where each measures from).
                let mut want = Vec::new();
                n.for_each_within(radius, |nb| want.push((nb.robot_id, nb.offset)));
                let mut got = Vec::new();
                n.for_each_lanes_within(radius, |c| {
                    got.extend((0..LANES).filter_map(|l| c.neighbour(l)).map(|nb| (nb.robot_id, nb.offset)));
                });
                want.sort_by_key(|w| w.0);
                got.sort_by_key(|g| g.0);
                assert_eq!(want.len(), got.len(), "robot {i}: neighbour count");
                for (w, g) in want.iter().zip(&got) {
                    assert_eq!(w.0, g.0);
                    assert!((w.1 - g.1).length() < 1e-4, "robot {i}: offset {} vs {}", w.1, g.1);
                }
                assert_eq!(a.0 as usize, got.len());
                neighbours_seen += a.0 as u64;
            }
            assert!(neighbours_seen > 2 * columns.positions.len() as u64, "too sparse to test: {neighbours_seen}");
        }
    }

    #[test]
    fn lane_sum_is_the_fixed_tree() {
        let v = [1e8, 1.0, -1e8, 1.0, 1.0, 0.5, 0.25, 3.0];
        // (l0 + l4) + (l2 + l6) = (1e8 + 1) + (−1e8 + 0.25) = 0 in f32; (l1 + l5) + (l3 + l7) = 5.5.
        assert_eq!(lane_sum(v), 5.5);
        assert_eq!(lane_sum([0.0; LANES]).to_bits(), 0);
    }
}
