//! A uniform grid for fixed-radius neighbour queries, rebuilt each step by a counting sort.
//!
//! Robots are bucketed by cell in index order, so a query visits neighbours in a fixed order
//! (cell by cell, then by robot index) whatever the threads. Rebuilding reuses its buffers and a
//! query allocates nothing.

use glam::Vec2;

/// Robots bucketed by square cells of side `cell_size`.
#[derive(Clone, Debug, Default)]
pub struct NeighbourGrid {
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
}

impl NeighbourGrid {
    /// A grid over `[0, extent]` with cells of side at least `cell_size`.
    pub fn new(extent: Vec2, cell_size: f32) -> NeighbourGrid {
        let cell_size = cell_size.max(1e-3);
        let columns = ((extent.x / cell_size).ceil() as u32).max(1);
        let rows = ((extent.y / cell_size).ceil() as u32).max(1);
        NeighbourGrid {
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

    #[inline]
    fn cell_coords(&self, p: Vec2) -> (i64, i64) {
        let cx = crate::raster::floor_to_i64(p.x * self.inv_cell).clamp(0, self.columns as i64 - 1);
        let cy = crate::raster::floor_to_i64(p.y * self.inv_cell).clamp(0, self.rows as i64 - 1);
        (cx, cy)
    }

    /// Re-buckets the robots at `positions`.
    pub fn rebuild(&mut self, positions: &[Vec2]) {
        let n = positions.len();
        self.cell_of_robot.resize(n, 0);
        self.entries.resize(n, 0);
        self.positions.resize(n, Vec2::ZERO);
        self.starts.iter_mut().for_each(|s| *s = 0);
        for (i, &p) in positions.iter().enumerate() {
            let (cx, cy) = self.cell_coords(p);
            let c = (cy as u32) * self.columns + cx as u32;
            self.cell_of_robot[i] = c;
            self.starts[c as usize + 1] += 1;
        }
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

    /// Calls `f(robot_index, position, distance²)` for every robot within `radius` of `p`
    /// (the robot at `p` itself included, if it is in the grid).
    #[inline]
    pub fn for_each_within(&self, p: Vec2, radius: f32, mut f: impl FnMut(u32, Vec2, f32)) {
        let r2 = radius * radius;
        let (x0, y0) = self.cell_coords(p - radius);
        let (x1, y1) = self.cell_coords(p + radius);
        for cy in y0..=y1 {
            let row = cy as usize * self.columns as usize;
            let (start, end) = (self.starts[row + x0 as usize] as usize, self.starts[row + x1 as usize + 1] as usize);
            // Cells x0..=x1 of one row are contiguous in `entries`.
            for k in start..end {
                let q = self.positions[k];
                let d2 = q.distance_squared(p);
                if d2 <= r2 {
                    f(self.entries[k], q, d2);
                }
            }
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn query_finds_exactly_the_points_within_radius() {
        let pts: Vec<Vec2> =
            (0..200).map(|i| Vec2::new((i * 37 % 101) as f32 * 0.5, (i * 53 % 97) as f32 * 0.5)).collect();
        let mut g = NeighbourGrid::new(Vec2::new(51.0, 49.0), 3.0);
        g.rebuild(&pts);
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
    fn points_outside_the_extent_are_clamped_into_border_cells() {
        let pts = [Vec2::new(-5.0, -5.0), Vec2::new(100.0, 100.0)];
        let mut g = NeighbourGrid::new(Vec2::new(10.0, 10.0), 2.0);
        g.rebuild(&pts);
        let mut n = 0;
        g.for_each_within(Vec2::new(-5.0, -4.0), 1.5, |_, _, _| n += 1);
        assert_eq!(n, 1);
    }
}
