//! The world's map: a raster of free and obstacle cells at a scale in world units.
//!
//! Cell `(x, y)` covers `[x·s, (x+1)·s) × [y·s, (y+1)·s)` in world units, with `y` growing upward
//! (row 0 is the bottom of the world). Everything outside the raster counts as obstacle.

use glam::Vec2;
use serde::{Deserialize, Serialize};

/// A raster of free/obstacle cells, stored one bit per cell.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Raster {
    width: u32,
    height: u32,
    /// Side of one cell in world units, as `f32` bits so that the type stays `Eq`.
    cell_size_bits: u32,
    /// `1 / cell size` as `f32` bits (0 after deserialising: then computed on use).
    #[serde(skip)]
    inv_cell_bits: u32,
    /// Row-major bits, row 0 at the bottom: 1 = obstacle.
    blocked: Vec<u64>,
    /// The same raster dilated by one cell: 1 = this cell or one of its 8 neighbours (or the
    /// border) is an obstacle. A disc no larger than a cell centred in a clear cell touches nothing,
    /// which answers most obstacle queries with one bit. Derived: not serialised.
    #[serde(skip)]
    near: Vec<u64>,
}

/// `x.floor() as i64` without a libm call (the baseline x86-64 target has no rounding instruction).
#[inline]
pub fn floor_to_i64(x: f32) -> i64 {
    let i = x as i64;
    if (i as f32) > x { i - 1 } else { i }
}

/// `floor(x)` clamped to `0..=last` (`0` for NaN), in a few instructions: the index of the cell
/// of a grid of `last + 1` cells that holds coordinate `x` (already divided by the cell side).
/// It equals `floor_to_i64(x).clamp(0, last)`.
#[inline(always)]
pub fn clamped_cell(x: f32, last: u32) -> u32 {
    // For x ≥ 0 truncation is the floor; `max` maps NaN and negatives to 0.
    (x.max(0.0) as u32).min(last)
}

/// Why a raster could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum RasterError {
    /// Width or height is zero, or the cell count overflows.
    #[error("a map must have at least one cell in each direction, got {width}×{height}")]
    Empty {
        /// Requested width.
        width: u32,
        /// Requested height.
        height: u32,
    },
    /// The cell size is not a positive finite number.
    #[error("cell size must be > 0, got {0}")]
    CellSize(f32),
    /// An ASCII row has the wrong length.
    #[error("map row {row} has {found} cells, expected {expected}")]
    RowLength {
        /// Row index from the top, 0-based.
        row: usize,
        /// Its length.
        found: usize,
        /// The first row's length.
        expected: usize,
    },
    /// An ASCII cell is not one of the known characters.
    #[error("map row {row}, column {column}: unknown cell '{found}' (allowed: '.' free, '#' obstacle)")]
    Cell {
        /// Row index from the top, 0-based.
        row: usize,
        /// Column, 0-based.
        column: usize,
        /// The character.
        found: char,
    },
}

impl Raster {
    /// An all-free raster of `width × height` cells of side `cell_size`.
    pub fn new(width: u32, height: u32, cell_size: f32) -> Result<Raster, RasterError> {
        if width == 0 || height == 0 || (width as u64) * (height as u64) > (u32::MAX as u64) {
            return Err(RasterError::Empty { width, height });
        }
        if !(cell_size.is_finite() && cell_size > 0.0) {
            return Err(RasterError::CellSize(cell_size));
        }
        let cells = width as usize * height as usize;
        let mut r = Raster {
            width,
            height,
            cell_size_bits: cell_size.to_bits(),
            inv_cell_bits: (1.0 / cell_size).to_bits(),
            blocked: vec![0; cells.div_ceil(64)],
            near: Vec::new(),
        };
        r.refresh_near();
        Ok(r)
    }

    /// A raster from ASCII rows, the first row at the top: `.` free, `#` obstacle. Other
    /// characters that scenarios use for markers (`B` base, `M` mine, `S` start) are free here.
    pub fn from_ascii(rows: &[impl AsRef<str>], cell_size: f32) -> Result<Raster, RasterError> {
        let height = rows.len();
        let width = rows.first().map_or(0, |r| r.as_ref().chars().count());
        let mut raster = Raster::new(width as u32, height as u32, cell_size)?;
        for (row, line) in rows.iter().enumerate() {
            let found = line.as_ref().chars().count();
            if found != width {
                return Err(RasterError::RowLength { row, found, expected: width });
            }
            let y = (height - 1 - row) as u32;
            for (column, ch) in line.as_ref().chars().enumerate() {
                match ch {
                    '#' => raster.set_blocked(column as u32, y, true),
                    '.' | 'B' | 'M' | 'S' => {}
                    found => return Err(RasterError::Cell { row, column, found }),
                }
            }
        }
        raster.refresh_near();
        Ok(raster)
    }

    /// Width in cells.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in cells.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// Side of one cell in world units.
    pub fn cell_size(&self) -> f32 {
        f32::from_bits(self.cell_size_bits)
    }

    #[inline]
    fn inv_cell(&self) -> f32 {
        if self.inv_cell_bits == 0 { 1.0 / self.cell_size() } else { f32::from_bits(self.inv_cell_bits) }
    }

    /// The world's extent in world units.
    pub fn world_size(&self) -> Vec2 {
        Vec2::new(self.width as f32, self.height as f32) * self.cell_size()
    }

    /// Bytes the raster takes (its bits and their dilated copy).
    pub fn memory_bytes(&self) -> usize {
        (self.blocked.len() + self.near.len()) * 8
    }

    fn index(&self, x: u32, y: u32) -> usize {
        y as usize * self.width as usize + x as usize
    }

    /// Whether cell `(x, y)` is an obstacle; cells outside the raster are.
    pub fn is_blocked(&self, x: i64, y: i64) -> bool {
        if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 {
            return true;
        }
        let i = self.index(x as u32, y as u32);
        self.blocked[i / 64] >> (i % 64) & 1 == 1
    }

    /// Marks cell `(x, y)` (inside the raster) as obstacle or free.
    pub fn set_blocked(&mut self, x: u32, y: u32, blocked: bool) {
        self.set_bit(x, y, blocked);
        // Keep the dilated copy conservative at once (exact again after `refresh_near`).
        if blocked && !self.near.is_empty() {
            for dy in -1..=1i64 {
                for dx in -1..=1i64 {
                    let (nx, ny) = (x as i64 + dx, y as i64 + dy);
                    if nx >= 0 && ny >= 0 && nx < self.width as i64 && ny < self.height as i64 {
                        let i = self.index(nx as u32, ny as u32);
                        self.near[i / 64] |= 1 << (i % 64);
                    }
                }
            }
        } else if !blocked {
            self.refresh_near();
        }
    }

    fn set_bit(&mut self, x: u32, y: u32, blocked: bool) {
        if x >= self.width || y >= self.height {
            return;
        }
        let i = self.index(x, y);
        if blocked {
            self.blocked[i / 64] |= 1 << (i % 64);
        } else {
            self.blocked[i / 64] &= !(1 << (i % 64));
        }
    }

    /// Recomputes the dilated copy from the cells, 64 cells a word: each row is the OR of itself
    /// and its two neighbour rows, widened by one cell to each side; the border counts as obstacle.
    fn refresh_near(&mut self) {
        let (w, h) = (self.width as usize, self.height as usize);
        let words = w.div_ceil(64);
        // Row `y` of the blocked bits, aligned to bit 0 (rows outside the raster are all obstacle).
        let row_of = |y: usize, out: &mut [u64]| {
            let start = y * w;
            for (k, word) in out.iter_mut().enumerate() {
                *word = read_bits(&self.blocked, start + 64 * k, (w - 64 * k).min(64));
            }
        };
        let mut near = vec![0u64; self.blocked.len()];
        let (mut below, mut here, mut above) = (vec![u64::MAX; words], vec![0u64; words], vec![0u64; words]);
        if h > 0 {
            row_of(0, &mut here);
        }
        let mut merged = vec![0u64; words];
        for y in 0..h {
            if y + 1 < h {
                row_of(y + 1, &mut above);
            } else {
                above.iter_mut().for_each(|a| *a = u64::MAX);
            }
            for k in 0..words {
                merged[k] = below[k] | here[k] | above[k];
            }
            for k in 0..words {
                let v = merged[k];
                // Bit x − 1 and bit x + 1 of the merged row, across word boundaries.
                let from_left = (v << 1) | if k > 0 { merged[k - 1] >> 63 } else { 1 };
                let from_right = (v >> 1) | if k + 1 < words { merged[k + 1] << 63 } else { 0 };
                let len = (w - 64 * k).min(64);
                let mut row = v | from_left | from_right;
                if k + 1 == words {
                    // The cell past the right end is the border.
                    row |= 1u64 << (len - 1);
                }
                write_bits(&mut near, y * w + 64 * k, len, row);
            }
            std::mem::swap(&mut below, &mut here);
            std::mem::swap(&mut here, &mut above);
        }
        self.near = near;
    }

    /// Whether the 3×3 block around the cell of `p` is free of obstacles (inside the raster).
    #[inline(always)]
    fn clear_around(&self, p: Vec2) -> bool {
        let k = self.inv_cell();
        let (fx, fy) = (p.x * k, p.y * k);
        // Float comparisons: false for NaN, and for anything outside the raster.
        if !(fx >= 0.0 && fy >= 0.0 && fx < self.width as f32 && fy < self.height as f32) || self.near.is_empty() {
            return false;
        }
        let i = self.index((fx as u32).min(self.width - 1), (fy as u32).min(self.height - 1));
        self.near[i / 64] >> (i % 64) & 1 == 0
    }

    /// Fills the cells of the world-unit rectangle `[min, max]` with `blocked`.
    pub fn fill_rect(&mut self, min: Vec2, max: Vec2, blocked: bool) {
        let s = self.cell_size();
        let (x0, y0) = ((min.x / s).floor().max(0.0) as u32, (min.y / s).floor().max(0.0) as u32);
        let (x1, y1) = ((max.x / s).ceil().max(0.0) as u32, (max.y / s).ceil().max(0.0) as u32);
        for y in y0..y1.min(self.height) {
            for x in x0..x1.min(self.width) {
                self.set_bit(x, y, blocked);
            }
        }
        if !blocked {
            self.refresh_near();
            return;
        }
        // An obstacle rectangle dilates into the near copy as the rectangle grown by one cell.
        let (nx0, ny0) = (x0.saturating_sub(1), y0.saturating_sub(1));
        let (nx1, ny1) = ((x1 + 1).min(self.width), (y1 + 1).min(self.height));
        for y in ny0..ny1 {
            for x in nx0..nx1 {
                let i = self.index(x, y);
                self.near[i / 64] |= 1 << (i % 64);
            }
        }
    }

    /// The cell that holds world point `p`.
    #[inline]
    pub fn cell_of(&self, p: Vec2) -> (i64, i64) {
        let k = self.inv_cell();
        (floor_to_i64(p.x * k), floor_to_i64(p.y * k))
    }

    /// The centre of cell `(x, y)` in world units.
    pub fn cell_centre(&self, x: u32, y: u32) -> Vec2 {
        (Vec2::new(x as f32, y as f32) + 0.5) * self.cell_size()
    }

    /// Number of obstacle cells.
    pub fn blocked_count(&self) -> u64 {
        self.blocked.iter().map(|w| w.count_ones() as u64).sum()
    }

    /// Number of obstacle cells among cells `x0..=x1` of row `y` (all inside the raster).
    pub fn blocked_in_row(&self, y: u32, x0: u32, x1: u32) -> u64 {
        let start = self.index(x0, y);
        let len = (x1 - x0 + 1) as usize;
        (0..len.div_ceil(64))
            .map(|k| read_bits(&self.blocked, start + 64 * k, (len - 64 * k).min(64)).count_ones() as u64)
            .sum()
    }

    /// Number of free cells.
    pub fn free_count(&self) -> u64 {
        self.width as u64 * self.height as u64 - self.blocked_count()
    }

    /// Bit `k` set when cell `(x0 + k, y)` is an obstacle, for `k < n ≤ 56` (cells outside the
    /// raster are obstacles): one row of a neighbourhood, read from a word or two of the bitset.
    #[inline]
    fn row_bits(&self, x0: i64, y: i64, n: u32) -> u64 {
        let all = (1u64 << n) - 1;
        if y < 0 || y >= self.height as i64 {
            return all;
        }
        let (lo, hi) = (x0.max(0), (x0 + n as i64).min(self.width as i64));
        if lo >= hi {
            return all;
        }
        let start = (y * self.width as i64 + lo) as usize;
        let (len, offset) = ((hi - lo) as u32, (lo - x0) as u32);
        let (word, shift) = (start / 64, (start % 64) as u32);
        let mut bits = self.blocked[word] >> shift;
        if shift + len > 64 {
            bits |= self.blocked[word + 1] << (64 - shift);
        }
        let inside = ((1u64 << len) - 1) << offset;
        ((bits << offset) & inside) | (all & !inside)
    }

    /// Calls `cell` with the vector from `centre` to the nearest point of every obstacle cell that
    /// could lie within `reach` of it, row by row from the bottom, left to right in a row. Before
    /// a row, `row` is asked with the square of the row's nearest offset in `y`: a lower bound of
    /// every squared distance in the row (adding a non-negative square never rounds below it), so
    /// a query may skip the row.
    #[inline]
    fn visit_obstacles_near(
        &self,
        centre: Vec2,
        reach: f32,
        mut row: impl FnMut(f32) -> bool,
        mut cell: impl FnMut(Vec2),
    ) {
        let s = self.cell_size();
        let k = self.inv_cell();
        let (x0, y0) = (floor_to_i64((centre.x - reach) * k), floor_to_i64((centre.y - reach) * k));
        let (x1, y1) = (floor_to_i64((centre.x + reach) * k), floor_to_i64((centre.y + reach) * k));
        for y in y0..=y1 {
            // The row's offset in y, as `Vec2::clamp` computes it for each of its cells.
            let lo_y = y as f32 * s;
            let above = if centre.y > lo_y { centre.y } else { lo_y };
            let dy = (if above < lo_y + s { above } else { lo_y + s }) - centre.y;
            if !row(dy * dy) {
                continue;
            }
            // The row in chunks of at most 56 cells, each one read as bits; only obstacles cost.
            let mut x = x0;
            while x <= x1 {
                let n = (x1 - x + 1).min(56) as u32;
                let mut bits = self.row_bits(x, y, n);
                while bits != 0 {
                    let dx = bits.trailing_zeros() as i64;
                    bits &= bits - 1;
                    let lo = Vec2::new((x + dx) as f32, y as f32) * s;
                    cell(centre.clamp(lo, lo + s) - centre);
                }
                x += n as i64;
            }
        }
    }

    /// Whether a disc of `radius` at `centre` touches no obstacle cell (nor leaves the raster).
    #[inline(always)]
    pub fn disc_is_free(&self, centre: Vec2, radius: f32) -> bool {
        // Most calls are far from obstacles: one bit of the dilated copy answers them.
        (radius <= self.cell_size() && self.clear_around(centre)) || self.disc_is_free_near_obstacles(centre, radius)
    }

    #[inline(never)]
    fn disc_is_free_near_obstacles(&self, centre: Vec2, radius: f32) -> bool {
        if !centre.is_finite() {
            return false;
        }
        let r2 = radius * radius;
        // Every obstacle near is looked at: a branch to stop at the first inside cost more than
        // it saved (most discs asked about are free).
        let mut free = true;
        self.visit_obstacles_near(
            centre,
            radius,
            |_| true,
            |d| {
                if d.length_squared() < r2 {
                    free = false;
                }
            },
        );
        free
    }

    /// The vector from `centre` to the nearest obstacle point within `reach`, if any.
    #[inline(always)]
    pub fn nearest_obstacle(&self, centre: Vec2, reach: f32) -> Option<Vec2> {
        if reach <= self.cell_size() && self.clear_around(centre) {
            return None;
        }
        self.nearest_obstacle_scan(centre, reach)
    }

    /// The first in scan order of the obstacle points nearest `centre` within `reach`. A row whose
    /// nearest offset is already no nearer than the best, or beyond `reach`, cannot change it.
    #[inline(never)]
    fn nearest_obstacle_scan(&self, centre: Vec2, reach: f32) -> Option<Vec2> {
        let reach2 = reach * reach;
        // The best so far and its squared length; read by both visitors, hence a cell.
        let best = std::cell::Cell::new(None::<(Vec2, f32)>);
        let nearer = |d2: f32| best.get().is_none_or(|(_, best2)| d2 < best2);
        self.visit_obstacles_near(
            centre,
            reach,
            |dy2| dy2 <= reach2 && nearer(dy2),
            |d| {
                let d2 = d.length_squared();
                if nearer(d2) && d2 <= reach2 {
                    best.set(Some((d, d2)));
                }
            },
        );
        best.get().map(|(d, _)| d)
    }
}

/// `len` (1 to 64) bits of `bits` from bit `start` on, aligned to bit 0. (`Raster::row_bits`, on
/// the obstacle queries' hot path, reads its bits inline: through this it cost 15.7 more
/// instructions per robot-step of extractor-large.)
#[inline]
fn read_bits(bits: &[u64], start: usize, len: usize) -> u64 {
    let (word, shift) = (start / 64, start % 64);
    let mut v = bits[word] >> shift;
    if shift > 0 && shift + len > 64 {
        v |= bits[word + 1] << (64 - shift);
    }
    if len < 64 { v & ((1u64 << len) - 1) } else { v }
}

/// ORs the low `len` (1 to 64) bits of `v` into `bits` from bit `start` on.
#[inline]
fn write_bits(bits: &mut [u64], start: usize, len: usize, v: u64) {
    let v = if len < 64 { v & ((1u64 << len) - 1) } else { v };
    let (word, shift) = (start / 64, start % 64);
    bits[word] |= v << shift;
    if shift > 0 && shift + len > 64 {
        bits[word + 1] |= v >> (64 - shift);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ascii_rows_put_the_first_row_on_top() {
        let r = Raster::from_ascii(&["#..", "..."], 2.0).unwrap();
        assert_eq!((r.width(), r.height()), (3, 2));
        assert!(r.is_blocked(0, 1));
        assert!(!r.is_blocked(0, 0));
        assert!(r.is_blocked(-1, 0) && r.is_blocked(3, 0) && r.is_blocked(0, 2));
        assert_eq!(r.blocked_count(), 1);
        assert_eq!(r.free_count(), 5);
        assert_eq!(r.world_size(), Vec2::new(6.0, 4.0));
        assert_eq!(r.cell_of(Vec2::new(2.5, 3.9)), (1, 1));
    }

    #[test]
    fn ascii_errors_say_where() {
        let e = Raster::from_ascii(&["..", "."], 1.0).unwrap_err();
        assert_eq!(e, RasterError::RowLength { row: 1, found: 1, expected: 2 });
        let e = Raster::from_ascii(&[".x"], 1.0).unwrap_err();
        assert_eq!(e.to_string(), "map row 0, column 1: unknown cell 'x' (allowed: '.' free, '#' obstacle)");
        assert!(Raster::new(0, 3, 1.0).is_err());
        assert!(Raster::new(3, 3, 0.0).is_err());
    }

    #[test]
    fn disc_against_cells_and_border() {
        let mut r = Raster::new(10, 10, 1.0).unwrap();
        r.set_blocked(5, 5, true);
        // Centre 0.4 left of the obstacle cell's face at x = 5.
        assert!(!r.disc_is_free(Vec2::new(4.6, 5.5), 0.45));
        assert!(r.disc_is_free(Vec2::new(4.5, 5.5), 0.45));
        assert!(!r.disc_is_free(Vec2::new(0.3, 5.0), 0.45), "the border is an obstacle");
        let d = r.nearest_obstacle(Vec2::new(4.5, 5.5), 1.0).unwrap();
        assert!((d - Vec2::new(0.5, 0.0)).length() < 1e-6);
        assert_eq!(r.nearest_obstacle(Vec2::new(2.5, 2.5), 1.0), None);
    }

    /// The cell-by-cell scan that the bit-row scan replaced: the reference it must equal.
    fn obstacles_near_by_cells(r: &Raster, centre: Vec2, reach: f32) -> Vec<Vec2> {
        let s = r.cell_size();
        let (x0, y0) = r.cell_of(centre - reach);
        let (x1, y1) = r.cell_of(centre + reach);
        let mut out = Vec::new();
        for y in y0..=y1 {
            for x in x0..=x1 {
                if r.is_blocked(x, y) {
                    let lo = Vec2::new(x as f32, y as f32) * s;
                    out.push(centre.clamp(lo, lo + s) - centre);
                }
            }
        }
        out
    }

    proptest::proptest! {
        #[test]
        fn bit_row_scan_equals_the_cell_by_cell_scan(
            width in 1u32..150,
            height in 1u32..40,
            cells in proptest::collection::vec((0u32..150, 0u32..40), 0..200),
            centre in (-5.0f32..160.0, -5.0f32..50.0),
            reach in 0.0f32..70.0,
        ) {
            let mut r = Raster::new(width, height, 1.0).unwrap();
            for (x, y) in cells {
                r.set_blocked(x % width, y % height, true);
            }
            let centre = Vec2::from(centre);
            let mut got = Vec::new();
            r.visit_obstacles_near(centre, reach, |_| true, |d| got.push(d));
            proptest::prop_assert_eq!(got, obstacles_near_by_cells(&r, centre, reach));
        }

        #[test]
        fn the_pruned_queries_equal_a_full_scan_of_the_cells(
            width in 1u32..60,
            height in 1u32..30,
            cells in proptest::collection::vec((0u32..60, 0u32..30), 0..150),
            centre in (-3.0f32..63.0, -3.0f32..33.0),
            reach in 0.0f32..6.0,
            cell_size in proptest::sample::select(vec![1.0f32, 0.05, 0.3, 2.5]),
        ) {
            // The nearest obstacle is the first in scan order of the least squared length within
            // reach, and a disc is free when no obstacle lies strictly inside it: both from every
            // cell of the block, without the skipped rows.
            let mut r = Raster::new(width, height, cell_size).unwrap();
            for (x, y) in cells {
                r.set_blocked(x % width, y % height, true);
            }
            let (centre, reach) = (Vec2::from(centre) * cell_size, reach * cell_size);
            let all = obstacles_near_by_cells(&r, centre, reach);
            let mut nearest: Option<Vec2> = None;
            for &d in &all {
                let better = nearest.is_none_or(|b| d.length_squared() < b.length_squared());
                if better && d.length_squared() <= reach * reach {
                    nearest = Some(d);
                }
            }
            proptest::prop_assert_eq!(r.nearest_obstacle_scan(centre, reach), nearest);
            let free = !all.iter().any(|d| d.length_squared() < reach * reach);
            proptest::prop_assert_eq!(r.disc_is_free_near_obstacles(centre, reach), free);
        }

        #[test]
        fn the_word_wise_dilation_equals_the_cell_by_cell_one(
            width in 1u32..200,
            height in 1u32..12,
            cells in proptest::collection::vec((0u32..200, 0u32..12), 0..120),
        ) {
            // Widths around the word size (63, 64, 65, 128 …) are inside the range; the reference
            // is the 3 × 3 test of every cell, the border counted as obstacle.
            let mut r = Raster::new(width, height, 1.0).unwrap();
            for (x, y) in cells {
                r.set_blocked(x % width, y % height, true);
            }
            for y in 0..height {
                for x in 0..width {
                    let (x, y) = (x as i64, y as i64);
                    let hit = (-1..=1).any(|dy| (-1..=1).any(|dx| r.is_blocked(x + dx, y + dy)));
                    let i = r.index(x as u32, y as u32);
                    proptest::prop_assert_eq!(r.near[i / 64] >> (i % 64) & 1 == 1, hit, "cell ({}, {})", x, y);
                }
            }
            // Bits past the last cell stay clear.
            let n = width as usize * height as usize;
            for i in n..r.near.len() * 64 {
                proptest::prop_assert_eq!(r.near[i / 64] >> (i % 64) & 1, 0);
            }
        }
    }

    #[test]
    fn a_free_interior_cell_is_clear_and_cells_by_an_obstacle_or_the_border_are_not() {
        // 70 × 3: the middle row's cells 1..=68 are clear except around the obstacle at (40, 1).
        let mut r = Raster::new(70, 3, 1.0).unwrap();
        r.set_blocked(40, 1, true);
        let clear = |x: u32, y: u32| r.near[r.index(x, y) / 64] >> (r.index(x, y) % 64) & 1 == 0;
        assert!(clear(1, 1) && clear(38, 1) && clear(42, 1) && clear(68, 1));
        assert!(!clear(0, 1) && !clear(69, 1) && !clear(39, 1) && !clear(41, 1) && !clear(40, 0) && !clear(5, 0));
    }
}
