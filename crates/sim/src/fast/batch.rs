//! Sensing in batches: up to [`LANES`] robots in consecutive slots of one row of grid cells perceive
//! their neighbours at once, a SIMD lane per sensing robot, each candidate neighbour read once for
//! the whole batch.
//!
//! The candidates are the slots of the rows of cells around the batch's robots; every lane sees
//! its own neighbours among them in the order in which [`Neighbours::for_each_within_by_lane`](crate::Neighbours::for_each_within_by_lane)
//! reports them to that robot alone, with the same offsets and `d²` to the bit. A behaviour that
//! adds a term per neighbour in each lane (masked lanes adding `+0`) therefore gets, lane by lane,
//! the sum that a plain sequential loop over that query gives: [`Batches::sense_batch`](crate::fast::Batches::sense_batch) and a
//! per-robot scalar reference agree to the bit, on every [`Isa`] (the lanes' instruction set,
//! [`crate::space::simd`]).

use altruist_model::fast::lanes::LANE_INDEX;
use glam::Vec2;

use crate::physics::nearest_image;
use crate::space::grid::NeighbourGrid;
use crate::space::ids::RobotId;
use crate::space::neighbours::{BySlot, LANES};
use crate::space::robots::{Columns, RobotState};
use crate::space::simd::{Counts, F32x8, Isa};

/// Up to [`LANES`] robots of one row of grid cells sensing together, in lanes of the instruction
/// set `K`: lane `l` is the robot in grid slot `first + l`.
#[derive(Clone, Copy, Debug)]
pub struct SenseBatch<'a, S, K: Isa> {
    grid: &'a NeighbourGrid,
    robots: &'a Columns<S>,
    by_slot: &'a BySlot<S>,
    periodic: bool,
    first: usize,
    len: usize,
    isa: K,
    /// The sensing robots' positions (NaN in the lanes past `len`, so that no candidate is
    /// their neighbour without a mask of the lanes in use).
    x: F32x8<K>,
    y: F32x8<K>,
}

/// One candidate neighbour as the batch's robots see it: lane `l` holds the vector from robot `l`
/// to the candidate (its nearest image in a periodic world) and whether it is a neighbour of
/// robot `l` (within the radius, not robot `l` itself). The lanes past the batch's robots hold
/// NaN offsets and a zero mask.
#[derive(Clone, Copy, Debug)]
pub struct CandidateLanes<'a, S, K: Isa> {
    /// `x` of the vector from each sensing robot to the candidate.
    pub offset_x: F32x8<K>,
    /// `y` of that vector.
    pub offset_y: F32x8<K>,
    /// `offset_x² + offset_y²`.
    pub distance_squared: F32x8<K>,
    /// All bits set in the lanes of the robots the candidate is a neighbour of, zero elsewhere.
    pub mask: F32x8<K>,
    /// Bit `l` set when the candidate is a neighbour of lane `l`'s robot (never zero from
    /// [`SenseBatch::for_each_candidate`]; maybe zero from
    /// [`SenseBatch::for_each_candidate_in_block`]).
    pub bits: u32,
    slot: usize,
    shown: Vec2,
    entries: &'a [u32],
    ids: &'a [RobotId],
    states: &'a [RobotState],
    by_slot: &'a BySlot<S>,
}

impl<'a, S, K: Isa> CandidateLanes<'a, S, K> {
    /// `v` in the lanes of the robots the candidate is a neighbour of, `+0` in the others.
    #[inline(always)]
    pub fn keep(&self, v: F32x8<K>) -> F32x8<K> {
        v & self.mask
    }

    /// `v` in every lane, masked as [`CandidateLanes::keep`].
    #[inline(always)]
    pub fn keep_splat(&self, v: f32) -> F32x8<K> {
        self.mask.splat_like(v) & self.mask
    }

    /// `v` in every lane, unmasked.
    #[inline(always)]
    pub fn splat(&self, v: f32) -> F32x8<K> {
        self.mask.splat_like(v)
    }

    /// One more in `counts` in the lanes of the robots the candidate is a neighbour of.
    #[inline(always)]
    pub fn count(&self, counts: &mut Counts<K>) {
        counts.add_mask(self.mask);
    }

    /// The candidate's id.
    pub fn robot_id(&self) -> RobotId {
        self.ids[self.entries[self.slot] as usize]
    }

    /// The candidate's step state.
    pub fn state(&self) -> &'a RobotState {
        &self.states[self.entries[self.slot] as usize]
    }

    /// The candidate's behaviour state.
    pub fn own(&self) -> &'a S {
        &self.by_slot.own[self.slot]
    }

    /// The vector the candidate shows ([`Batches::shown`](crate::fast::Batches::shown)).
    #[inline(always)]
    pub fn shown(&self) -> Vec2 {
        self.shown
    }
}

/// What [`SenseBatch::for_each_candidate`] measures every candidate with: methods rather than
/// closures called from several places, so that each inlines them (into the AVX2 path's function
/// too). With `DENSE`, `f` sees every candidate of the block, its mask maybe zero; without, only
/// the neighbours of some lane.
struct Visit<'a, 'f, S, K: Isa, F, const DENSE: bool> {
    r2: F32x8<K>,
    first: usize,
    len: usize,
    isa: K,
    xs: &'a [f32],
    ys: &'a [f32],
    shown_x: &'a [f32],
    shown_y: &'a [f32],
    entries: &'a [u32],
    ids: &'a [RobotId],
    states: &'a [RobotState],
    by_slot: &'a BySlot<S>,
    f: &'f mut F,
}

impl<'a, S, K: Isa, F: FnMut(&CandidateLanes<'a, S, K>), const DENSE: bool> Visit<'a, '_, S, K, F, DENSE> {
    /// Candidate slot `k`, showing `shown`, against the lanes in `lanes` (every lane when `None`;
    /// the candidate's own lane already cleared), measured as `(offset_x, offset_y)`.
    #[inline(always)]
    fn visit(&mut self, k: usize, shown: Vec2, (offset_x, offset_y): (F32x8<K>, F32x8<K>), lanes: Option<F32x8<K>>) {
        let distance_squared = offset_x * offset_x + offset_y * offset_y;
        // The lanes past the batch's robots are NaN: never within the radius.
        let within = distance_squared.cmp_le(self.r2);
        let mask = match lanes {
            Some(lanes) => within & lanes,
            None => within,
        };
        let bits = mask.move_mask();
        // Dense: no branch on the mask, which a scan of a crowd mispredicts one time in three.
        if DENSE || bits != 0 {
            (self.f)(&CandidateLanes {
                offset_x,
                offset_y,
                distance_squared,
                mask,
                bits,
                slot: k,
                shown,
                entries: self.entries,
                ids: self.ids,
                states: self.states,
                by_slot: self.by_slot,
            });
        }
    }

    /// Every lane but lane `k − first` when slot `k` is one of the batch's robots.
    #[inline(always)]
    fn without_own(&self, k: usize) -> Option<F32x8<K>> {
        let own = k.wrapping_sub(self.first);
        (own < self.len).then(|| self.not_lane(own))
    }

    /// Every bit set but in lane `l` (`l < LANES`).
    #[inline(always)]
    fn not_lane(&self, l: usize) -> F32x8<K> {
        F32x8::from_array(self.isa, NOT_LANE[l % LANES].0.map(f32::from_bits))
    }

    /// The slots of `range`, measured from the lanes' origins `(ox, oy)` as `q − o`, against
    /// the lanes in `lanes` (every lane when `None`): the batch's own slots (a run of at most
    /// [`LANES`]) apart, so that the loop over the others has no test of its own.
    #[inline(always)]
    fn span(&mut self, range: std::ops::Range<usize>, origin: (F32x8<K>, F32x8<K>), lanes: Option<F32x8<K>>) {
        let own_start = self.first.clamp(range.start, range.end);
        let own_end = (self.first + self.len).clamp(range.start, range.end);
        if own_start == own_end {
            // The rows of cells above and below the batch's own.
            self.run(range, origin, lanes);
            return;
        }
        self.run(range.start..own_start, origin, lanes);
        for k in own_start..own_end {
            let (x, y, shown) = (self.xs[k], self.ys[k], Vec2::new(self.shown_x[k], self.shown_y[k]));
            let offsets = (F32x8::splat(self.isa, x) - origin.0, F32x8::splat(self.isa, y) - origin.1);
            // A slot of the batch's own: no test of `without_own` needed.
            let not_own = self.not_lane(k - self.first);
            self.visit(k, shown, offsets, Some(lanes.map_or(not_own, |lanes| lanes & not_own)));
        }
        self.run(own_end..range.end, origin, lanes);
    }

    /// The slots of `range`, none of them the batch's robots.
    #[inline(always)]
    fn run(&mut self, range: std::ops::Range<usize>, (ox, oy): (F32x8<K>, F32x8<K>), lanes: Option<F32x8<K>>) {
        let start = range.start;
        let (xs, ys) = (&self.xs[range.clone()], &self.ys[range.clone()]);
        let (sx, sy) = (&self.shown_x[range.clone()], &self.shown_y[range]);
        for (j, (((&x, &y), &shown_x), &shown_y)) in xs.iter().zip(ys).zip(sx).zip(sy).enumerate() {
            let offsets = (F32x8::splat(self.isa, x) - ox, F32x8::splat(self.isa, y) - oy);
            self.visit(start + j, Vec2::new(shown_x, shown_y), offsets, lanes);
        }
    }
}

impl<'a, S, K: Isa> SenseBatch<'a, S, K> {
    /// The batch of the robots in grid slots `first..first + len` (`1 ≤ len ≤ LANES`, one row of
    /// cells); `by_slot` holds the vectors the robots show.
    #[inline(always)]
    pub(crate) fn new(
        isa: K,
        grid: &'a NeighbourGrid,
        robots: &'a Columns<S>,
        by_slot: &'a BySlot<S>,
        periodic: bool,
        first: usize,
        len: usize,
    ) -> Self {
        assert!(
            by_slot.shown_x.len() == by_slot.x.len() && by_slot.shown_y.len() == by_slot.x.len(),
            "a batch needs the vectors its candidates show"
        );
        // Lanes past `len` are NaN, so that no candidate is their neighbour.
        let (bx, by) = (&by_slot.x[first..first + len], &by_slot.y[first..first + len]);
        let xs = std::array::from_fn(|l| if l < len { bx[l] } else { f32::NAN });
        let ys = std::array::from_fn(|l| if l < len { by[l] } else { f32::NAN });
        SenseBatch {
            grid,
            robots,
            by_slot,
            periodic,
            first,
            len,
            isa,
            x: F32x8::from_array(isa, xs),
            y: F32x8::from_array(isa, ys),
        }
    }

    /// Number of sensing robots (lanes `0..len()`).
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the batch has no robot (never: a batch holds at least one).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The instruction set of its lanes.
    #[inline(always)]
    pub fn isa(&self) -> K {
        self.isa
    }

    /// `v` in every lane.
    #[inline(always)]
    pub fn splat(&self, v: f32) -> F32x8<K> {
        F32x8::splat(self.isa, v)
    }

    /// Lane `l`'s robot's id.
    pub fn robot_id(&self, l: usize) -> RobotId {
        self.robots.ids[self.grid.cell_order()[self.first + l] as usize]
    }

    /// Lane `l`'s robot's position.
    #[inline(always)]
    pub fn position(&self, l: usize) -> Vec2 {
        Vec2::new(self.by_slot.x[self.first + l], self.by_slot.y[self.first + l])
    }

    /// Calls `f` for every candidate that is a neighbour (within `radius`, another robot) of at
    /// least one of the batch's robots; lane `l` of it sees robot `l`'s neighbours in the order
    /// and with the offsets of [`Neighbours::for_each_within_by_lane`](crate::Neighbours::for_each_within_by_lane)
    /// for that robot alone.
    #[inline(always)]
    pub fn for_each_candidate(&self, radius: f32, f: impl FnMut(&CandidateLanes<'a, S, K>)) {
        self.scan::<false>(radius, f);
    }

    /// [`SenseBatch::for_each_candidate`] for every candidate of the block, also those that are
    /// no lane's neighbour (their mask zero): for a behaviour whose terms are all masked
    /// ([`CandidateLanes::keep`]), which then adds `+0` in their place (a sum that starts at `+0`
    /// keeps its bits), without a branch on the mask. Each lane's neighbours come in the same
    /// order.
    #[inline(always)]
    pub fn for_each_candidate_in_block(&self, radius: f32, f: impl FnMut(&CandidateLanes<'a, S, K>)) {
        self.scan::<true>(radius, f);
    }

    #[inline(always)]
    fn scan<const DENSE: bool>(&self, radius: f32, mut f: impl FnMut(&CandidateLanes<'a, S, K>)) {
        let isa = self.isa;
        let by_slot = self.by_slot;
        let mut visit = Visit::<'a, '_, S, K, _, DENSE> {
            r2: F32x8::splat(isa, radius * radius),
            first: self.first,
            len: self.len,
            isa,
            xs: &by_slot.x[..],
            ys: &by_slot.y[..],
            shown_x: &by_slot.shown_x[..],
            shown_y: &by_slot.shown_y[..],
            entries: self.grid.cell_order(),
            ids: &self.robots.ids[..],
            states: &self.robots.states[..],
            by_slot,
            f: &mut f,
        };
        let extent = self.grid.extent();
        let near = |d: F32x8<K>, e: f32| F32x8::from_array(isa, d.to_array().map(|v| nearest_image(v, e)));
        // Every robot in its nearest image: the per-robot query's case of a radius of half the
        // period or more.
        if self.periodic && (2.0 * radius >= extent.x || 2.0 * radius >= extent.y) {
            for k in 0..by_slot.x.len() {
                let (x, y) = (F32x8::splat(isa, by_slot.x[k]), F32x8::splat(isa, by_slot.y[k]));
                let shown = Vec2::new(by_slot.shown_x[k], by_slot.shown_y[k]);
                let offsets = (near(x - self.x, extent.x), near(y - self.y, extent.y));
                visit.visit(k, shown, offsets, visit.without_own(k));
            }
            return;
        }
        let (lo, hi) = self.bounds();
        let whole = self.grid.for_each_block_range((lo, hi), radius, self.periodic, |range, shift| {
            // `q − (p − shift)`, as the per-robot query measures a shifted range.
            let origin = (self.x - F32x8::splat(isa, shift.x), self.y - F32x8::splat(isa, shift.y));
            visit.span(range, origin, None);
        });
        if whole {
            return;
        }
        // The block is a period wide: each robot on its own ranges, in its own lane.
        for l in 0..self.len {
            let p = self.position(l);
            let lane = F32x8::from_array(isa, LANE_INDEX.map(|k| if k == l as f32 { ALL_BITS } else { 0.0 }));
            self.grid.for_each_slot_range_periodic(p, radius, |range, shift| {
                let origin = (self.x - F32x8::splat(isa, shift.x), self.y - F32x8::splat(isa, shift.y));
                visit.span(range, origin, Some(lane));
            });
        }
    }

    /// The smallest box holding the batch's robots.
    #[inline(always)]
    fn bounds(&self) -> (Vec2, Vec2) {
        let (mut lo, mut hi) = (self.position(0), self.position(0));
        for l in 1..self.len {
            let p = self.position(l);
            (lo, hi) = (lo.min(p), hi.max(p));
        }
        (lo, hi)
    }
}

/// A lane with every bit set (a NaN), for masks.
const ALL_BITS: f32 = f32::from_bits(u32::MAX);

/// A lane mask as bits (all set but in one lane).
#[derive(Clone, Copy)]
struct LaneBits([u32; LANES]);

/// `NOT_LANE[l]`: every bit set except in lane `l`.
const NOT_LANE: [LaneBits; LANES] = {
    let mut m = [LaneBits([u32::MAX; LANES]); LANES];
    let mut l = 0;
    while l < LANES {
        m[l].0[l] = 0;
        l += 1;
    }
    m
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::behaviours::extractor::ExtractorState;
    use crate::space::neighbours::Neighbours;
    use crate::space::simd::{OnIsa, SimdPath};

    /// `n` robots at random in a shuffled memory order (those of the lane scan's tests), with
    /// their slot-order copies (the heading shown).
    fn robots(
        n: usize,
        extent: Vec2,
        cell: f32,
        seed: u64,
    ) -> (Columns<ExtractorState>, NeighbourGrid, BySlot<ExtractorState>) {
        let (columns, grid) = crate::space::neighbours::lane_tests::robots(n, extent, cell, seed);
        let mut by_slot = BySlot::default();
        let heading = |_: &RobotState, o: &ExtractorState| o.heading;
        by_slot.copy(grid.cell_order(), (&columns.positions, &columns.states, &columns.own), (heading, true), false);
        (columns, grid, by_slot)
    }

    /// Count, `Σo`, `Σ o/(d²²+1)` and `Σ heading` as bits.
    type Sums = (u32, [u32; 6]);

    /// Every robot's sums by batches in lanes of `isa`, by memory index.
    #[inline(always)]
    fn batch_sums<K: Isa>(
        isa: K,
        grid: &NeighbourGrid,
        columns: &Columns<ExtractorState>,
        by_slot: &BySlot<ExtractorState>,
        periodic: bool,
        radius: f32,
        in_block: bool,
    ) -> Vec<Sums> {
        let mut out = vec![(0u32, [0u32; 6]); columns.ids.len()];
        for row in 0..grid.row_count() {
            let slots = grid.row_slots(row);
            let mut first = slots.start;
            while first < slots.end {
                let len = (slots.end - first).min(LANES);
                let batch = SenseBatch::new(isa, grid, columns, by_slot, periodic, first, len);
                let z = batch.splat(0.0);
                let one = batch.splat(1.0);
                let (mut count, mut acc) = (Counts::zero(isa), [z; 6]);
                let mut add = |c: &CandidateLanes<'_, ExtractorState, K>| {
                    let inv = one / (c.distance_squared * c.distance_squared + one);
                    let (ox, oy, h) = (c.offset_x, c.offset_y, c.shown());
                    assert_eq!(c.own().heading, h, "shown and own disagree");
                    c.count(&mut count);
                    let terms = [
                        c.keep(ox),
                        c.keep(oy),
                        c.keep(ox * inv),
                        c.keep(oy * inv),
                        c.keep_splat(h.x),
                        c.keep_splat(h.y),
                    ];
                    for (a, t) in acc.iter_mut().zip(terms) {
                        *a += t;
                    }
                };
                if in_block {
                    batch.for_each_candidate_in_block(radius, &mut add);
                } else {
                    batch.for_each_candidate(radius, |c| {
                        assert_ne!(c.bits, 0, "a candidate that is no lane's neighbour");
                        add(c);
                    });
                }
                for l in 0..len {
                    let i = grid.cell_order()[first + l] as usize;
                    assert_eq!(batch.robot_id(l), columns.ids[i]);
                    out[i] = (count.to_array()[l], acc.map(|a| a.to_array()[l].to_bits()));
                }
                first += len;
            }
        }
        out
    }

    /// [`batch_sums`] as work for [`SimdPath::dispatch`].
    struct BatchSums<'a> {
        grid: &'a NeighbourGrid,
        columns: &'a Columns<ExtractorState>,
        by_slot: &'a BySlot<ExtractorState>,
        periodic: bool,
        radius: f32,
        in_block: bool,
    }

    impl OnIsa for BatchSums<'_> {
        type Output = Vec<Sums>;
        #[inline(always)]
        fn run<K: Isa>(self, isa: K) -> Vec<Sums> {
            batch_sums(isa, self.grid, self.columns, self.by_slot, self.periodic, self.radius, self.in_block)
        }
    }

    #[test]
    fn a_batch_gives_each_robot_its_sequential_sums_to_the_bit_with_or_without_the_mask_test() {
        // Periodic worlds with a block inside the period, a block a period wide (each robot on
        // its own) and a radius past half the period (nearest images); bounded worlds.
        for (extent, cell, radius, periodic) in [
            (Vec2::new(100.0, 100.0), 10.0, 10.0f32, true),
            (Vec2::new(31.6, 25.0), 5.0, 3.7, true),
            (Vec2::new(16.0, 16.0), 6.0, 6.0, true),
            (Vec2::new(12.0, 9.5), 4.0, 5.0, true),
            (Vec2::new(100.0, 100.0), 10.0, 10.0, false),
            (Vec2::new(31.6, 25.0), 2.5, 2.5, false),
        ] {
            let n = 700;
            let (columns, grid, by_slot) = robots(n, extent, cell, extent.x.to_bits() as u64 ^ radius.to_bits() as u64);
            let mut sequential = vec![(0u32, [0u32; 6]); n];
            for (i, want) in sequential.iter_mut().enumerate() {
                let nb = Neighbours::<ExtractorState> {
                    grid: &grid,
                    robots: &columns,
                    by_slot: &by_slot,
                    me: i as u32,
                    origin: columns.positions[i],
                    periodic,
                    declared: true,
                };
                let (mut count, mut acc) = (0, [0.0f32; 6]);
                nb.for_each_within_by_lane(radius, |_, n| {
                    let inv = 1.0 / (n.distance_squared * n.distance_squared + 1.0);
                    let (o, h) = (n.offset, n.own.heading);
                    count += 1;
                    for (a, t) in acc.iter_mut().zip([o.x, o.y, o.x * inv, o.y * inv, h.x, h.y]) {
                        *a += t;
                    }
                });
                *want = (count, acc.map(f32::to_bits));
            }
            let (mut seen, mut neighbours) = (0, 0u64);
            for (path, in_block) in SimdPath::available().flat_map(|p| [(p, false), (p, true)]) {
                let sums = BatchSums { grid: &grid, columns: &columns, by_slot: &by_slot, periodic, radius, in_block };
                for (i, got) in path.dispatch(sums).iter().enumerate() {
                    assert_eq!(
                        *got, sequential[i],
                        "robot {i}, extent {extent}, radius {radius}, periodic {periodic}, path {path}, \
                         in block {in_block}"
                    );
                    neighbours += got.0 as u64;
                    seen += 1;
                }
            }
            let paths = 2 * SimdPath::available().count();
            assert_eq!(seen, n * paths, "every robot in one batch, on each path and by either call");
            assert!(neighbours > (2 * n * paths) as u64, "too sparse to test: {neighbours}");
        }
    }
}
