//! A uniform grid for fixed-radius neighbour queries, rebuilt each step by a counting sort (or,
//! when no robot changed cell, by copying the positions into the slots the robots hold).
//!
//! Robots are bucketed by cell in index order, so a query visits neighbours in a fixed order
//! (cell by cell, then by robot index) whatever the threads. Rebuilding reuses its buffers and a
//! query allocates nothing.

use glam::Vec2;

/// Robots bucketed by square cells of side `cell_size`.
#[derive(Clone, Debug, Default)]
pub struct NeighbourGrid {
    /// The extent given to [`NeighbourGrid::new`]: the period of the wrap-around queries.
    extent: Vec2,
    cell_size: f32,
    inv_cell: f32,
    columns: u32,
    rows: u32,
    /// `starts[c]..starts[c+1]` is cell `c`'s slice of `entries`.
    starts: Vec<u32>,
    /// Robot indices sorted by cell.
    entries: Vec<u32>,
    /// Their positions, in the same order (read without a second indirection).
    positions: Vec<Vec2>,
    /// Each robot's cell, for the sort.
    cell_of_robot: Vec<u32>,
    /// How the robots of a cell are ordered in `entries`, for a rebuild that may keep them.
    order: EntryOrder,
}

/// The order of each cell's robots in the grid's slots.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
enum EntryOrder {
    /// Never built.
    #[default]
    NotBuilt,
    /// By robot index ([`NeighbourGrid::rebuild`]).
    Index,
    /// By key, the keys of generation `Some(g)` (a caller's count of its re-orderings), or keys
    /// the grid cannot tell from others (`None`).
    Keys(Option<u64>),
}

impl NeighbourGrid {
    /// A grid over `[0, extent]` with cells of side at least `cell_size`.
    pub fn new(extent: Vec2, cell_size: f32) -> NeighbourGrid {
        let cell_size = cell_size.max(1e-3);
        let columns = ((extent.x / cell_size).ceil() as u32).max(1);
        let rows = ((extent.y / cell_size).ceil() as u32).max(1);
        NeighbourGrid {
            extent,
            cell_size,
            inv_cell: 1.0 / cell_size,
            columns,
            rows,
            starts: vec![0; columns as usize * rows as usize + 1],
            ..NeighbourGrid::default()
        }
    }

    /// Side of one cell.
    pub fn cell_size(&self) -> f32 {
        self.cell_size
    }

    /// The extent the grid was made for (the period of [`NeighbourGrid::for_each_within_periodic`]).
    pub fn extent(&self) -> Vec2 {
        self.extent
    }

    /// `p` wrapped into the periodic world `[0, extent.x) × [0, extent.y)`.
    #[inline]
    pub fn wrap(&self, p: Vec2) -> Vec2 {
        Vec2::new(wrap_coordinate(p.x, self.extent.x), wrap_coordinate(p.y, self.extent.y))
    }

    #[inline]
    fn cell_coords(&self, p: Vec2) -> (u32, u32) {
        use crate::space::raster::clamped_cell;
        (clamped_cell(p.x * self.inv_cell, self.columns - 1), clamped_cell(p.y * self.inv_cell, self.rows - 1))
    }

    /// The `(column, row)` of the cell holding `p` (clamped into the grid).
    pub fn cell_of(&self, p: Vec2) -> (u32, u32) {
        self.cell_coords(p)
    }

    /// Every cell that a query of `radius` around `p` reads, `(column, row)`, row by row: those
    /// of [`NeighbourGrid::for_each_within`], or in a periodic world the ones of the block across
    /// the edges (a cell more on each side, since the wrap rounds; every cell when the block
    /// spans the period).
    pub fn cells_within(&self, p: Vec2, radius: f32, periodic: bool) -> Vec<(u32, u32)> {
        let axis = |c: f32, n: u32| -> Vec<u32> {
            if !periodic {
                return Vec::new();
            }
            let (lo, hi) =
                (((c - radius) * self.inv_cell).floor() as i64 - 1, ((c + radius) * self.inv_cell).floor() as i64 + 1);
            if hi - lo + 1 >= n as i64 {
                return (0..n).collect();
            }
            let mut cells: Vec<u32> = (lo..=hi).map(|k| k.rem_euclid(n as i64) as u32).collect();
            cells.sort_unstable();
            cells
        };
        if periodic {
            let (xs, ys) = (axis(p.x, self.columns), axis(p.y, self.rows));
            return ys.iter().flat_map(|&y| xs.iter().map(move |&x| (x, y))).collect();
        }
        let (x0, y0) = self.cell_coords(p - radius);
        let (x1, y1) = self.cell_coords(p + radius);
        (y0..=y1).flat_map(|y| (x0..=x1).map(move |x| (x, y))).collect()
    }

    /// The row-major index of the cell holding `p` (clamped into the grid).
    #[inline]
    fn cell_index(&self, p: Vec2) -> u32 {
        let (cx, cy) = self.cell_coords(p);
        cy * self.columns + cx
    }

    /// Re-buckets the robots at `positions`.
    ///
    /// The grid is a function of each robot's cell and of the positions: when no robot changed
    /// cell since the last rebuild (robots at rest, jammed, or moving within their cells), only
    /// the positions are copied again, into the slots the robots already hold.
    pub fn rebuild(&mut self, positions: &[Vec2]) {
        if self.compute_cells(positions) {
            if self.order == EntryOrder::Index {
                self.refresh_positions(positions);
                return;
            }
            self.count_cells(positions.len());
        }
        self.sort_by_cells(positions);
        self.order = EntryOrder::Index;
    }

    /// [`NeighbourGrid::rebuild`], then each cell's robots ordered by `keys[robot]`: a query then
    /// visits neighbours in an order fixed by the positions and the keys (robot ids), whatever
    /// the robots' indices, so sums over neighbours do not depend on the memory order.
    pub fn rebuild_keyed<K: Ord + Copy>(&mut self, positions: &[Vec2], keys: &[K]) {
        self.rebuild_keyed_serial(positions, keys, None);
    }

    /// [`NeighbourGrid::rebuild_keyed`] for keys of generation `generation`: the caller counts
    /// the times it re-orders its robots (or changes their keys), and a grid rebuilt on the same
    /// generation whose robots kept their cells only copies the positions again.
    fn rebuild_keyed_serial<K: Ord + Copy>(&mut self, positions: &[Vec2], keys: &[K], generation: Option<u64>) {
        if self.compute_cells(positions) {
            if generation.is_some() && self.order == EntryOrder::Keys(generation) {
                self.refresh_positions(positions);
                return;
            }
            self.count_cells(positions.len());
        }
        self.sort_by_cells(positions);
        for c in 0..self.starts.len() - 1 {
            let (start, end) = (self.starts[c] as usize, self.starts[c + 1] as usize);
            if end > start + 1 {
                order_by_key(&mut self.entries[start..end], &mut self.positions[start..end], keys);
            }
        }
        self.order = EntryOrder::Keys(generation);
    }

    /// Each robot's cell into `cell_of_robot`: whether the robots are those of the last build
    /// (as many) and none changed cell. When one did, the counts of the cells are left in
    /// `starts[c + 1]` for `sort_by_cells`: from the first changed robot on, cells are
    /// computed and counted in one pass, as a rebuild from nothing does.
    fn compute_cells(&mut self, positions: &[Vec2]) -> bool {
        let n = positions.len();
        let same_robots = self.cell_of_robot.len() == n && self.entries.len() == n;
        self.cell_of_robot.resize(n, 0);
        let mut first_changed = 0;
        if same_robots {
            while first_changed < n && self.cell_index(positions[first_changed]) == self.cell_of_robot[first_changed] {
                first_changed += 1;
            }
            if first_changed == n {
                return true;
            }
        }
        self.count_cells(first_changed);
        for (i, &p) in positions.iter().enumerate().skip(first_changed) {
            let c = self.cell_index(p);
            self.cell_of_robot[i] = c;
            self.starts[c as usize + 1] += 1;
        }
        false
    }

    /// The counts of the cells of robots `..robots` (by `cell_of_robot`) into `starts[c + 1]`,
    /// the others cleared.
    fn count_cells(&mut self, robots: usize) {
        self.starts.iter_mut().for_each(|s| *s = 0);
        for &c in &self.cell_of_robot[..robots] {
            self.starts[c as usize + 1] += 1;
        }
    }

    /// The positions copied again into the slots of the last build.
    fn refresh_positions(&mut self, positions: &[Vec2]) {
        for (q, &i) in self.positions.iter_mut().zip(&self.entries) {
            *q = positions[i as usize];
        }
    }

    /// The counting sort of the robots by `cell_of_robot`, each cell in robot-index order, from
    /// the counts in `starts[c + 1]`.
    fn sort_by_cells(&mut self, positions: &[Vec2]) {
        let n = positions.len();
        self.entries.resize(n, 0);
        self.positions.resize(n, Vec2::ZERO);
        for c in 1..self.starts.len() {
            self.starts[c] += self.starts[c - 1];
        }
        // Fill each cell in robot-index order, using `starts[c]` as a cursor and restoring it after.
        for (i, &c) in self.cell_of_robot.iter().enumerate() {
            let slot = self.starts[c as usize] as usize;
            self.entries[slot] = i as u32;
            self.positions[slot] = positions[i];
            self.starts[c as usize] += 1;
        }
        for c in (1..self.starts.len()).rev() {
            self.starts[c] = self.starts[c - 1];
        }
        self.starts[0] = 0;
    }

    /// [`NeighbourGrid::rebuild_keyed`] on rayon's pool when `parallel` and there are enough
    /// robots to pay: the cells are cut into one band of rows per thread, each band counts,
    /// places (in robot-index order) and orders by key the robots of its own cells, reading all
    /// the robots' cells. The grid is the same to the bit as the serial rebuild's, whatever the
    /// number of threads.
    pub fn rebuild_keyed_on<K: Ord + Copy + Sync>(&mut self, positions: &[Vec2], keys: &[K], parallel: bool) {
        self.rebuild_keyed_as(positions, keys, None, parallel);
    }

    /// [`NeighbourGrid::rebuild_keyed_on`] for keys of generation `generation` (see
    /// `rebuild_keyed_serial`): the serial path keeps the slots when no robot changed cell.
    pub(crate) fn rebuild_keyed_as<K: Ord + Copy + Sync>(
        &mut self,
        positions: &[Vec2],
        keys: &[K],
        generation: Option<u64>,
        parallel: bool,
    ) {
        let bands = rayon::current_num_threads().min(MAX_BANDS);
        if !parallel || bands < 2 || positions.len() < PARALLEL_REBUILD_FROM {
            self.rebuild_keyed_serial(positions, keys, generation);
            return;
        }
        use rayon::prelude::*;
        let n = positions.len();
        self.cell_of_robot.resize(n, 0);
        self.entries.resize(n, 0);
        self.positions.resize(n, Vec2::ZERO);
        let cells = self.starts.len() - 1;
        // Every robot's cell, in parallel.
        let mut cell_of_robot = std::mem::take(&mut self.cell_of_robot);
        {
            let grid = &*self;
            cell_of_robot.par_chunks_mut(8192).zip(positions.par_chunks(8192)).for_each(|(cells_out, ps)| {
                for (c, &p) in cells_out.iter_mut().zip(ps) {
                    *c = grid.cell_index(p);
                }
            });
        }
        let band_cells = cells.div_ceil(bands);
        // Each band counts its cells' robots into its part of `starts` (`starts[c]` = count of c).
        let of_robot = &cell_of_robot;
        self.starts[..cells].par_chunks_mut(band_cells).enumerate().for_each(|(b, counts)| {
            counts.iter_mut().for_each(|k| *k = 0);
            let (lo, hi) = ((b * band_cells) as u32, (b * band_cells + counts.len()) as u32);
            for &c in of_robot {
                if (lo..hi).contains(&c) {
                    counts[(c - lo) as usize] += 1;
                }
            }
        });
        // Band offsets, then each band's exclusive prefix sums.
        let mut offsets = [0u32; MAX_BANDS + 1];
        for b in 0..bands {
            let (lo, hi) = ((b * band_cells).min(cells), ((b + 1) * band_cells).min(cells));
            offsets[b + 1] = offsets[b] + self.starts[lo..hi].iter().sum::<u32>();
        }
        self.starts[cells] = n as u32;
        // The bands' slices of the slots, cut at the offsets.
        let mut parts: [Band<'_>; MAX_BANDS] = std::array::from_fn(|_| (0, &mut [][..], &mut [][..], &mut [][..]));
        {
            let (mut starts, mut entries, mut slots) =
                (&mut self.starts[..cells], &mut self.entries[..], &mut self.positions[..]);
            for (b, part) in parts.iter_mut().enumerate().take(bands) {
                let band = band_cells.min(starts.len());
                let len = (offsets[b + 1] - offsets[b]) as usize;
                let (s, s_rest) = std::mem::take(&mut starts).split_at_mut(band);
                let (e, e_rest) = std::mem::take(&mut entries).split_at_mut(len);
                let (q, q_rest) = std::mem::take(&mut slots).split_at_mut(len);
                *part = (b, s, e, q);
                (starts, entries, slots) = (s_rest, e_rest, q_rest);
            }
        }
        parts[..bands].par_iter_mut().for_each(|(b, starts, entries, slots)| {
            let (lo, offset) = ((*b * band_cells) as u32, offsets[*b]);
            // Exclusive prefix sums (relative to the band), used as cursors.
            let mut sum = 0u32;
            for k in starts.iter_mut() {
                let count = *k;
                *k = sum;
                sum += count;
            }
            let hi = lo + starts.len() as u32;
            for (i, &c) in of_robot.iter().enumerate() {
                if (lo..hi).contains(&c) {
                    let cursor = &mut starts[(c - lo) as usize];
                    entries[*cursor as usize] = i as u32;
                    slots[*cursor as usize] = positions[i];
                    *cursor += 1;
                }
            }
            // The cursors now end their cells: shift them back to the starts, and order each cell
            // by key (as `rebuild_keyed`).
            let band_end = sum;
            for k in (1..starts.len()).rev() {
                starts[k] = starts[k - 1];
            }
            if let Some(first) = starts.first_mut() {
                *first = 0;
            }
            for c in 0..starts.len() {
                let (start, end) = (starts[c] as usize, starts.get(c + 1).map_or(band_end, |&e| e) as usize);
                if end > start + 1 {
                    order_by_key(&mut entries[start..end], &mut slots[start..end], keys);
                }
            }
            starts.iter_mut().for_each(|k| *k += offset);
        });
        self.cell_of_robot = cell_of_robot;
        self.order = EntryOrder::Keys(generation);
    }

    /// Calls `f(robot_index, position, distance²)` for every robot within `radius` of `p`
    /// (the robot at `p` itself included, if it is in the grid).
    #[inline(always)]
    pub fn for_each_within(&self, p: Vec2, radius: f32, mut f: impl FnMut(u32, Vec2, f32)) {
        self.any_within(p, radius, |robot, q, d2| {
            f(robot, q, d2);
            false
        });
    }

    /// Whether `pred(robot_index, position, distance²)` holds for some robot within `radius` of
    /// `p`, asked in the order of [`NeighbourGrid::for_each_within`] and stopping at the first yes.
    #[inline(always)]
    pub fn any_within(&self, p: Vec2, radius: f32, mut pred: impl FnMut(u32, Vec2, f32) -> bool) -> bool {
        let r2 = radius * radius;
        let (x0, y0) = self.cell_coords(p - radius);
        let (x1, y1) = self.cell_coords(p + radius);
        for cy in y0..=y1 {
            let row = cy as usize * self.columns as usize;
            let (start, end) = (self.starts[row + x0 as usize] as usize, self.starts[row + x1 as usize + 1] as usize);
            // Cells x0..=x1 of one row are contiguous in `entries`.
            for (&q, &robot) in self.positions[start..end].iter().zip(&self.entries[start..end]) {
                let d2 = q.distance_squared(p);
                if d2 <= r2 && pred(robot, q, d2) {
                    return true;
                }
            }
        }
        false
    }

    /// Like [`NeighbourGrid::for_each_within`] in a periodic (wrap-around, toroidal) world of
    /// period [`NeighbourGrid::extent`]: calls `f(robot_index, offset, distance²)` for every robot
    /// whose nearest periodic image is within `radius` of `p`, where `offset` is that image minus `p`
    /// (the shortest displacement from `p` to the robot across the wrap). Each robot is reported at
    /// most once, with its nearest image, even when `radius` is half the period or more.
    ///
    /// The positions given to [`NeighbourGrid::rebuild`] and `p` must lie in
    /// `[0, extent.x) × [0, extent.y)` (see [`NeighbourGrid::wrap`]). The order of the calls is
    /// fixed by the positions and the robot indices, as with `for_each_within`.
    #[inline]
    pub fn for_each_within_periodic(&self, p: Vec2, radius: f32, mut f: impl FnMut(u32, Vec2, f32)) {
        let r2 = radius * radius;
        let (Some(xs), Some(ys)) = (
            self.periodic_segments(p.x, radius, self.extent.x, self.columns),
            self.periodic_segments(p.y, radius, self.extent.y, self.rows),
        ) else {
            self.for_each_within_min_image(p, r2, f);
            return;
        };
        for &(y0, y1, sy) in ys.as_slice() {
            for &(x0, x1, sx) in xs.as_slice() {
                // A robot at q in this block is seen at q + shift: measure from p − shift.
                let origin = p - Vec2::new(sx, sy);
                for cy in y0..=y1 {
                    let row = cy as usize * self.columns as usize;
                    let (start, end) =
                        (self.starts[row + x0 as usize] as usize, self.starts[row + x1 as usize + 1] as usize);
                    for k in start..end {
                        let offset = self.positions[k] - origin;
                        let d2 = offset.length_squared();
                        if d2 <= r2 {
                            f(self.entries[k], offset, d2);
                        }
                    }
                }
            }
        }
    }

    /// The slots of the robots that may lie within `radius` of `p` in the periodic world of
    /// period [`NeighbourGrid::extent`], as contiguous ranges of slots, each with the shift to add
    /// to the positions of its robots to get their images on `p`'s side of the wrap. Slot `k` holds
    /// robot [`NeighbourGrid::cell_order`]`()[k]` at [`NeighbourGrid::slot_positions`]`()[k]`.
    ///
    /// This is the query for callers that keep their robots' data in the grid's cell order and
    /// scan it themselves (in SIMD lanes, say): it reports every robot within `radius` (and others
    /// near it), never one twice. It needs `2·radius` below both sides of the extent, and returns
    /// `false` without calling `f` otherwise (then use [`NeighbourGrid::for_each_within_periodic`]).
    #[inline]
    pub fn for_each_slot_range_periodic(
        &self,
        p: Vec2,
        radius: f32,
        mut f: impl FnMut(std::ops::Range<usize>, Vec2),
    ) -> bool {
        let Some(ys) = self.periodic_segments(p.y, radius, self.extent.y, self.rows) else {
            return false;
        };
        if 2.0 * radius >= self.extent.x {
            return false;
        }
        let r2 = radius * radius;
        for &(y0, y1, sy) in ys.as_slice() {
            for cy in y0..=y1 {
                // Only the cells of the row that the disc's chord over the row can reach (the row's
                // band taken a thousandth of a cell wider against rounding).
                let lo = cy as f32 * self.cell_size + sy;
                let dy = ((lo - p.y).max(p.y - lo - self.cell_size) - 1e-3 * self.cell_size).max(0.0);
                let half = (r2 - dy * dy).max(0.0).sqrt();
                let row = cy as usize * self.columns as usize;
                let xs = self.periodic_segments(p.x, half, self.extent.x, self.columns);
                for &(x0, x1, sx) in xs.as_ref().map_or(&[][..], Segments::as_slice) {
                    let (start, end) =
                        (self.starts[row + x0 as usize] as usize, self.starts[row + x1 as usize + 1] as usize);
                    if start < end {
                        f(start..end, Vec2::new(sx, sy));
                    }
                }
            }
        }
        true
    }

    /// The positions of the last [`NeighbourGrid::rebuild`] in slot order (see
    /// [`NeighbourGrid::cell_order`]).
    pub fn slot_positions(&self) -> &[Vec2] {
        &self.positions
    }

    /// The cell ranges (first, last, shift) that cover `[c − r, c + r]` on one periodic axis of
    /// length `len` and `cells` cells; `None` when `2r ≥ len` (one range could hold two images).
    #[inline(always)]
    fn periodic_segments(&self, c: f32, r: f32, len: f32, cells: u32) -> Option<Segments> {
        if 2.0 * r >= len {
            return None;
        }
        Some(self.segments_between(c - r, c + r, len, cells))
    }

    /// The cell ranges (first, last, shift) that cover `[lo, hi]` on one periodic axis, for
    /// `hi − lo` below `len`: one range, or two when the interval crosses `0` (the low part
    /// first) or `len` (the part below `len` first).
    #[inline(always)]
    fn segments_between(&self, lo: f32, hi: f32, len: f32, cells: u32) -> Segments {
        let cell = |x: f32| crate::space::raster::clamped_cell(x * self.inv_cell, cells - 1);
        let mut s = Segments { ranges: [(0, 0, 0.0); 2], len: 1 };
        if lo < 0.0 {
            s.ranges = [(0, cell(hi), 0.0), (cell(lo + len), cells - 1, -len)];
            s.len = 2;
        } else if hi >= len {
            s.ranges = [(cell(lo), cells - 1, 0.0), (0, cell(hi - len), len)];
            s.len = 2;
        } else {
            s.ranges[0] = (cell(lo), cell(hi), 0.0);
        }
        s
    }

    /// The periodic query for a radius of half the period or more: every robot, nearest image.
    fn for_each_within_min_image(&self, p: Vec2, r2: f32, mut f: impl FnMut(u32, Vec2, f32)) {
        let nearest = |d: f32, len: f32| {
            if len <= 0.0 {
                return d;
            }
            let k = crate::space::raster::floor_to_i64(d / len + 0.5);
            d - k as f32 * len
        };
        for k in 0..self.entries.len() {
            let d = self.positions[k] - p;
            let offset = Vec2::new(nearest(d.x, self.extent.x), nearest(d.y, self.extent.y));
            let d2 = offset.length_squared();
            if d2 <= r2 {
                f(self.entries[k], offset, d2);
            }
        }
    }

    /// Robot indices in the grid's cell order (row by row of cells, then by index): the order in
    /// which to store robots so that the robots of one cell lie together in memory.
    pub fn cell_order(&self) -> &[u32] {
        &self.entries
    }

    /// Bytes held per robot by the grid's buffers (entries, positions, cells).
    pub fn bytes_per_robot() -> usize {
        4 + 8 + 4
    }

    /// Bytes held by the cell table.
    pub fn cell_table_bytes(&self) -> usize {
        self.starts.len() * 4
    }
}

impl NeighbourGrid {
    /// Number of rows of cells.
    pub(crate) fn row_count(&self) -> usize {
        self.rows as usize
    }

    /// The slots of the robots of row `r` of cells (contiguous: a row's cells follow each other).
    pub(crate) fn row_slots(&self, r: usize) -> std::ops::Range<usize> {
        let c = self.columns as usize;
        self.starts[r * c] as usize..self.starts[(r + 1) * c] as usize
    }

    /// The slot ranges, with their periodic shifts, of the rows of cells that cover the box
    /// `[lo − radius, hi + radius]` (the union of the query boxes of robots in `[lo, hi]`), in the
    /// order in which [`NeighbourGrid::for_each_slot_range_periodic`] (`periodic`) or
    /// [`NeighbourGrid::for_each_slot_range`] reports each such robot's ranges: rows in order
    /// (the low part of a wrapped axis first), then the row's cells in order. Every robot within
    /// `radius` of a point of the box is in a range, once. `false`, without calling `f`, when in a
    /// periodic world the box is a period wide or more.
    #[inline(always)]
    pub(crate) fn for_each_block_range(
        &self,
        (lo, hi): (Vec2, Vec2),
        radius: f32,
        periodic: bool,
        mut f: impl FnMut(std::ops::Range<usize>, Vec2),
    ) -> bool {
        let (blo, bhi) = (lo - radius, hi + radius);
        // The rows and the columns of the box, each as up to two segments with their shifts: one
        // call site of `f`, so that it inlines.
        let (xs, ys) = if periodic {
            if bhi.x - blo.x >= self.extent.x || bhi.y - blo.y >= self.extent.y {
                return false;
            }
            (
                self.segments_between(blo.x, bhi.x, self.extent.x, self.columns),
                self.segments_between(blo.y, bhi.y, self.extent.y, self.rows),
            )
        } else {
            let ((x0, y0), (x1, y1)) = (self.cell_coords(blo), self.cell_coords(bhi));
            (
                Segments { ranges: [(x0, x1, 0.0), (0, 0, 0.0)], len: 1 },
                Segments { ranges: [(y0, y1, 0.0), (0, 0, 0.0)], len: 1 },
            )
        };
        for &(y0, y1, sy) in ys.as_slice() {
            for cy in y0..=y1 {
                let row = cy as usize * self.columns as usize;
                for &(x0, x1, sx) in xs.as_slice() {
                    let (start, end) =
                        (self.starts[row + x0 as usize] as usize, self.starts[row + x1 as usize + 1] as usize);
                    if start < end {
                        f(start..end, Vec2::new(sx, sy));
                    }
                }
            }
        }
        true
    }

    /// The slots of the robots that may lie within `radius` of `p` (no wrap), as contiguous
    /// ranges, one per row of cells, in the order in which [`NeighbourGrid::for_each_within`]
    /// visits them: the slot-range counterpart of that query, for callers that scan slots in SIMD
    /// lanes. Slot `k` holds robot [`NeighbourGrid::cell_order`]`()[k]` at
    /// [`NeighbourGrid::slot_positions`]`()[k]`. Empty ranges are not reported.
    #[inline]
    pub fn for_each_slot_range(&self, p: Vec2, radius: f32, mut f: impl FnMut(std::ops::Range<usize>)) {
        let (x0, y0) = self.cell_coords(p - radius);
        let (x1, y1) = self.cell_coords(p + radius);
        for cy in y0..=y1 {
            let row = cy as usize * self.columns as usize;
            let (start, end) = (self.starts[row + x0 as usize] as usize, self.starts[row + x1 as usize + 1] as usize);
            if start < end {
                f(start..end);
            }
        }
    }
}

/// Up to two cell ranges `(first, last, shift)` on one axis.
#[derive(Clone, Copy, Debug)]
struct Segments {
    ranges: [(u32, u32, f32); 2],
    len: usize,
}

impl Segments {
    #[inline]
    fn as_slice(&self) -> &[(u32, u32, f32)] {
        &self.ranges[..self.len]
    }
}

/// `x` wrapped into `[0, len)` (`x` itself when `len` is not positive).
#[inline]
fn wrap_coordinate(x: f32, len: f32) -> f32 {
    if len <= 0.0 {
        return x;
    }
    let mut w = x - crate::space::raster::floor_to_i64(x / len) as f32 * len;
    // Rounding can land on `len` itself (or a hair below 0).
    if w >= len {
        w -= len;
    }
    if w < 0.0 {
        w = 0.0;
    }
    w
}

/// Robots at which the parallel rebuild pays for its extra reads (each band reads every robot's
/// cell).
const PARALLEL_REBUILD_FROM: usize = 65_536;

/// One band of the parallel rebuild: its index, its part of the cell starts, of the slots' robot
/// indices and of their positions.
type Band<'a> = (usize, &'a mut [u32], &'a mut [u32], &'a mut [Vec2]);

/// Most bands of the parallel rebuild.
const MAX_BANDS: usize = 8;

/// One cell's robots ordered by `keys[robot]`: an insertion sort (cells hold a few robots, usually
/// already in order after a re-sort), moving each robot's position copy with it.
#[inline]
fn order_by_key<K: Ord + Copy>(entries: &mut [u32], positions: &mut [Vec2], keys: &[K]) {
    for k in 1..entries.len() {
        let (entry, position) = (entries[k], positions[k]);
        let key = keys[entry as usize];
        let mut j = k;
        while j > 0 && keys[entries[j - 1] as usize] > key {
            entries[j] = entries[j - 1];
            positions[j] = positions[j - 1];
            j -= 1;
        }
        entries[j] = entry;
        positions[j] = position;
    }
}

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

#[cfg(test)]
mod tests {
    use super::*;

    /// The grid's whole layout, to compare a rebuild that kept its slots with a fresh one.
    fn layout(g: &NeighbourGrid) -> (Vec<u32>, Vec<u32>, Vec<Vec2>, Vec<u32>) {
        (g.starts.clone(), g.entries.clone(), g.positions.clone(), g.cell_of_robot.clone())
    }

    proptest::proptest! {
        #[test]
        fn a_rebuild_that_keeps_its_slots_equals_a_fresh_one(
            start in proptest::collection::vec((0.0f32..40.0, 0.0f32..24.0), 1..60),
            steps in proptest::collection::vec(
                (proptest::collection::vec((-0.6f32..0.6, -0.6f32..0.6), 60), 0u8..4, 0u32..3), 1..12),
        ) {
            // Robots that move a little (most steps some or none change cell), rebuilt by index, by
            // key of a generation, or after a re-ordering of the keys; each time the same layout
            // as a grid rebuilt from nothing the same way.
            let extent = Vec2::new(40.0, 24.0);
            let mut positions: Vec<Vec2> = start.iter().map(|&p| Vec2::from(p)).collect();
            let n = positions.len();
            let mut keys: Vec<u32> = (0..n as u32).map(|i| (i * 7 + 3) % n as u32).collect();
            let mut generation = 0u64;
            let mut kept = NeighbourGrid::new(extent, 4.0);
            for (moves, kind, still) in steps {
                for (k, (p, d)) in positions.iter_mut().zip(moves).enumerate() {
                    // Some steps nobody moves; otherwise every third robot stays.
                    if still == 0 || k % 3 == 0 {
                        continue;
                    }
                    *p = (*p + Vec2::from(d) * 0.1).clamp(Vec2::ZERO, extent - 1e-3);
                }
                let mut fresh = NeighbourGrid::new(extent, 4.0);
                match kind {
                    0 => {
                        kept.rebuild(&positions);
                        fresh.rebuild(&positions);
                    }
                    1 | 2 => {
                        if kind == 2 {
                            keys.rotate_left(1);
                            generation += 1;
                        }
                        kept.rebuild_keyed_as(&positions, &keys, Some(generation), false);
                        fresh.rebuild_keyed_as(&positions, &keys, Some(generation), false);
                    }
                    _ => {
                        kept.rebuild_keyed(&positions, &keys);
                        fresh.rebuild_keyed(&positions, &keys);
                    }
                }
                proptest::prop_assert_eq!(layout(&kept), layout(&fresh));
            }
        }
    }

    #[test]
    fn a_grid_whose_robots_kept_their_cells_keeps_its_slots() {
        // The slots stay (only the positions are copied) when no robot changed cell, and are
        // sorted again when one did, when the keys' generation changed, or the order's kind.
        let mut g = NeighbourGrid::new(Vec2::new(10.0, 10.0), 5.0);
        let keys = [2u32, 1, 0];
        let mut p = vec![Vec2::new(1.0, 1.0), Vec2::new(2.0, 1.0), Vec2::new(7.0, 7.0)];
        g.rebuild_keyed_as(&p, &keys, Some(0), false);
        assert_eq!(g.entries, [1, 0, 2]);
        assert_eq!(g.order, EntryOrder::Keys(Some(0)));
        // Within the cells: the slots stay, the positions follow.
        p[0] = Vec2::new(1.5, 2.0);
        g.entries.swap(0, 1); // a marker: a kept layout keeps it, a sort would undo it
        g.rebuild_keyed_as(&p, &keys, Some(0), false);
        assert_eq!(g.entries, [0, 1, 2]);
        assert_eq!(g.positions[0], p[0]);
        // Another generation sorts again.
        g.rebuild_keyed_as(&p, &keys, Some(1), false);
        assert_eq!(g.entries, [1, 0, 2]);
        // By index: a different order, sorted.
        g.rebuild(&p);
        assert_eq!((g.entries.clone(), g.order), (vec![0, 1, 2], EntryOrder::Index));
        // A robot that changes cell sorts again.
        p[0] = Vec2::new(8.0, 8.0);
        g.rebuild(&p);
        assert_eq!(g.entries, [1, 0, 2]);
        assert_eq!(g.starts[..5], [0, 1, 1, 1, 3]);
    }

    #[test]
    fn the_banded_parallel_rebuild_is_the_serial_one_to_the_bit() {
        // 70,000 robots (above the parallel threshold), clustered so that cells hold from none to
        // dozens, keys a scrambled permutation; pools of 2, 3 and 5 threads (bands) and a world
        // whose cell count is not a multiple of the bands.
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_pcg::Pcg32::seed_from_u64(9);
        let extent = Vec2::new(403.0, 211.0);
        let n = 70_000u32;
        let positions: Vec<Vec2> = (0..n)
            .map(|i| {
                let u = Vec2::new(rng.random::<f32>(), rng.random::<f32>());
                if i % 3 == 0 { u * Vec2::new(40.0, 30.0) + Vec2::new(100.0, 50.0) } else { u * extent }
            })
            .collect();
        let keys: Vec<u32> = (0..n).map(|i| i * 7_919 % n).collect();
        let mut serial = NeighbourGrid::new(extent, 8.0);
        serial.rebuild_keyed(&positions, &keys);
        for threads in [2, 3, 5] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            let mut parallel = NeighbourGrid::new(extent, 8.0);
            // Twice: the second time over the buffers of the first.
            for _ in 0..2 {
                pool.install(|| parallel.rebuild_keyed_on(&positions, &keys, true));
                assert_eq!(parallel.starts, serial.starts, "{threads} threads");
                assert_eq!(parallel.entries, serial.entries, "{threads} threads");
                let bits =
                    |g: &NeighbourGrid| g.positions.iter().map(|p| (p.x.to_bits(), p.y.to_bits())).collect::<Vec<_>>();
                assert_eq!(bits(&parallel), bits(&serial), "{threads} threads");
            }
        }
        // Each cell ordered by key, and every robot once.
        let mut seen = vec![false; n as usize];
        for c in 0..serial.starts.len() - 1 {
            let cell = &serial.entries[serial.starts[c] as usize..serial.starts[c + 1] as usize];
            assert!(cell.windows(2).all(|w| keys[w[0] as usize] < keys[w[1] as usize]));
            cell.iter().for_each(|&e| seen[e as usize] = true);
        }
        assert!(seen.iter().all(|&s| s));
    }

    /// 200 scattered points on a 51 × 49 extent, in a grid of cells of 3.
    fn scattered() -> (Vec<Vec2>, NeighbourGrid) {
        let pts: Vec<Vec2> =
            (0..200).map(|i| Vec2::new((i * 37 % 101) as f32 * 0.5, (i * 53 % 97) as f32 * 0.5)).collect();
        let mut g = NeighbourGrid::new(Vec2::new(51.0, 49.0), 3.0);
        g.rebuild(&pts);
        (pts, g)
    }

    #[test]
    fn query_finds_exactly_the_points_within_radius() {
        let (pts, g) = scattered();
        for &p in pts.iter().step_by(7) {
            let mut found = Vec::new();
            g.for_each_within(p, 4.5, |j, _, _| found.push(j));
            found.sort();
            let expected: Vec<u32> =
                (0..pts.len() as u32).filter(|&j| pts[j as usize].distance_squared(p) <= 4.5 * 4.5).collect();
            assert_eq!(found, expected);
        }
    }

    #[test]
    fn any_within_stops_at_the_first_yes_in_query_order() {
        let (pts, g) = scattered();
        for &p in pts.iter().step_by(7) {
            let mut order = Vec::new();
            g.for_each_within(p, 4.5, |j, _, _| order.push(j));
            // Ask for an odd index: the answer, and the robots asked, are those of the full query
            // up to its first odd index.
            let mut asked = Vec::new();
            let found = g.any_within(p, 4.5, |j, _, _| {
                asked.push(j);
                j % 2 == 1
            });
            let first_odd = order.iter().position(|j| j % 2 == 1);
            assert_eq!(found, first_odd.is_some());
            assert_eq!(asked, order[..first_odd.map_or(order.len(), |k| k + 1)]);
        }
    }

    #[test]
    fn points_outside_the_extent_are_clamped_into_border_cells() {
        let pts = [Vec2::new(-5.0, -5.0), Vec2::new(100.0, 100.0)];
        let mut g = NeighbourGrid::new(Vec2::new(10.0, 10.0), 2.0);
        g.rebuild(&pts);
        let mut n = 0;
        g.for_each_within(Vec2::new(-5.0, -4.0), 1.5, |_, _, _| n += 1);
        assert_eq!(n, 1);
    }

    /// Brute force: the nearest-image offset of every point within `r` of `p` on a torus.
    fn brute_periodic(pts: &[Vec2], p: Vec2, r: f32, period: Vec2) -> Vec<(u32, Vec2)> {
        let nearest = |d: f32, len: f32| {
            let mut best = d;
            for k in -2..=2 {
                let c = d + k as f32 * len;
                if c.abs() < best.abs() {
                    best = c;
                }
            }
            best
        };
        (0..pts.len() as u32)
            .filter_map(|j| {
                let d = pts[j as usize] - p;
                let o = Vec2::new(nearest(d.x, period.x), nearest(d.y, period.y));
                (o.length_squared() <= r * r).then_some((j, o))
            })
            .collect()
    }

    /// A small deterministic generator for the tests (xorshift64*).
    fn uniform(state: &mut u64) -> f32 {
        *state ^= *state >> 12;
        *state ^= *state << 25;
        *state ^= *state >> 27;
        (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 40) as f32 / (1u64 << 24) as f32
    }

    #[test]
    fn periodic_query_matches_brute_force_across_the_wrap() {
        // Extents that are not multiples of the cell, radii below and above half the period.
        for (extent, cell, radius) in [
            (Vec2::new(100.0, 100.0), 5.0, 5.0),
            (Vec2::new(10.5, 7.25), 3.0, 2.9),
            (Vec2::new(10.5, 7.25), 1.0, 3.7),
            (Vec2::new(10.5, 7.25), 2.0, 5.0),
            (Vec2::new(20.0, 4.0), 1.5, 2.5),
        ] {
            let mut state = 0x9E37_79B9_7F4A_7C15u64 ^ (extent.x.to_bits() as u64);
            let mut pts: Vec<Vec2> =
                (0..300).map(|_| Vec2::new(uniform(&mut state) * extent.x, uniform(&mut state) * extent.y)).collect();
            // Points on the borders and corners.
            pts.extend([Vec2::ZERO, Vec2::new(extent.x - 1e-3, 0.0), Vec2::new(0.0, extent.y - 1e-3), extent - 1e-3]);
            let mut g = NeighbourGrid::new(extent, cell);
            g.rebuild(&pts);
            for &p in &pts {
                let mut found = Vec::new();
                g.for_each_within_periodic(p, radius, |j, o, d2| {
                    assert!((o.length_squared() - d2).abs() < 1e-4);
                    found.push((j, o));
                });
                found.sort_by_key(|&(j, _)| j);
                let expected = brute_periodic(&pts, p, radius, extent);
                let ids: Vec<u32> = found.iter().map(|&(j, _)| j).collect();
                let want: Vec<u32> = expected.iter().map(|&(j, _)| j).collect();
                assert_eq!(ids, want, "extent {extent}, cell {cell}, radius {radius}, at {p}");
                for ((_, o), (_, e)) in found.iter().zip(&expected) {
                    assert!((*o - *e).length() < 1e-3, "offset {o} vs {e}");
                }
            }
        }
    }

    #[test]
    fn periodic_query_sees_a_neighbour_across_the_corner() {
        let pts = [Vec2::new(0.2, 0.3), Vec2::new(9.9, 9.8), Vec2::new(5.0, 5.0)];
        let mut g = NeighbourGrid::new(Vec2::new(10.0, 10.0), 2.0);
        g.rebuild(&pts);
        let mut seen = Vec::new();
        g.for_each_within_periodic(pts[0], 1.0, |j, o, _| seen.push((j, o)));
        assert_eq!(seen.len(), 2);
        let (j, o) = seen.iter().copied().find(|&(j, _)| j == 1).unwrap();
        assert_eq!(j, 1);
        assert!((o - Vec2::new(-0.3, -0.5)).length() < 1e-5, "{o}");
        // The plain query does not wrap.
        let mut n = 0;
        g.for_each_within(pts[0], 1.0, |_, _, _| n += 1);
        assert_eq!(n, 1);
    }

    #[test]
    fn wrap_brings_points_into_the_period() {
        let g = NeighbourGrid::new(Vec2::new(10.0, 5.0), 1.0);
        assert_eq!(g.wrap(Vec2::new(-0.5, 5.5)), Vec2::new(9.5, 0.5));
        assert_eq!(g.wrap(Vec2::new(23.0, -10.0)), Vec2::new(3.0, 0.0));
        let w = g.wrap(Vec2::new(-1e-9, -1e-9));
        assert!(w.x >= 0.0 && w.x < 10.0 && w.y >= 0.0 && w.y < 5.0, "{w}");
        assert_eq!(g.extent(), Vec2::new(10.0, 5.0));
    }

    #[test]
    fn cell_order_lists_every_robot_once() {
        let pts: Vec<Vec2> = (0..50).map(|i| Vec2::new((i * 7 % 10) as f32, (i * 3 % 10) as f32)).collect();
        let mut g = NeighbourGrid::new(Vec2::new(10.0, 10.0), 2.5);
        g.rebuild(&pts);
        let mut order = g.cell_order().to_vec();
        order.sort();
        assert_eq!(order, (0..50).collect::<Vec<u32>>());
    }

    #[test]
    fn slot_ranges_cover_the_periodic_neighbours_once() {
        let extent = Vec2::new(30.0, 20.0);
        let mut state = 0x1234_5678_9ABC_DEF1u64;
        let pts: Vec<Vec2> =
            (0..400).map(|_| Vec2::new(uniform(&mut state) * extent.x, uniform(&mut state) * extent.y)).collect();
        let mut g = NeighbourGrid::new(extent, 2.5);
        g.rebuild(&pts);
        let (order, slots) = (g.cell_order(), g.slot_positions());
        for (k, &j) in order.iter().enumerate() {
            assert_eq!(slots[k], pts[j as usize]);
        }
        for &p in pts.iter().step_by(3) {
            let mut seen = vec![0u32; pts.len()];
            let mut found = Vec::new();
            assert!(g.for_each_slot_range_periodic(p, 4.0, |range, shift| {
                for k in range {
                    seen[k] += 1;
                    let o = slots[k] + shift - p;
                    if o.length_squared() <= 16.0 {
                        found.push((order[k], o));
                    }
                }
            }));
            assert!(seen.iter().all(|&c| c <= 1), "a slot reported twice");
            found.sort_by_key(|&(j, _)| j);
            let expected = brute_periodic(&pts, p, 4.0, extent);
            assert_eq!(found.len(), expected.len());
            for ((j, o), (e, eo)) in found.iter().zip(&expected) {
                assert_eq!(j, e);
                assert!((*o - *eo).length() < 1e-4);
            }
        }
        assert!(!g.for_each_slot_range_periodic(Vec2::ONE, 10.0, |_, _| {}), "2r ≥ the height");
    }
}
