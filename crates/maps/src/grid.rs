//! The parsers' common output: [`GridMap`], and its summary [`MapStats`].

use serde::{Deserialize, Serialize};

/// What a robot finds in one cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum CellKind {
    /// Passable.
    Free,
    /// Blocked (wall, obstacle, water...).
    Occupied,
    /// Not known to be either (ROS unknown space, transparent pixels).
    Unknown,
}

/// The file format a [`GridMap`] was read from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[non_exhaustive]
pub enum MapFormat {
    /// ROS map_server YAML + PGM/PNG image.
    Ros,
    /// MovingAI benchmark `.map`.
    MovingAi,
    /// Plain PNG or PGM image, dark pixels are obstacles.
    Image,
    /// Inline ASCII art from a scenario file.
    Ascii,
}

/// An occupancy grid in image order, with its placement in the world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridMap {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// World units (metres) per cell side.
    pub resolution: f64,
    /// World position of the lower-left corner of cell (0, bottom row).
    pub origin: [f64; 2],
    /// Row-major cells, row 0 = top row (image order); `width * height` long.
    pub cells: Vec<CellKind>,
    /// Where the map came from.
    pub source: MapFormat,
}

impl GridMap {
    /// The cell at column `x`, row `y_from_top`; cells outside the grid read as
    /// [`CellKind::Occupied`], so the border behaves as a wall.
    pub fn get(&self, x: u32, y_from_top: u32) -> CellKind {
        self.try_get(x, y_from_top).unwrap_or(CellKind::Occupied)
    }

    /// The cell at column `x`, row `y_from_top`, or `None` outside the grid.
    pub fn try_get(&self, x: u32, y_from_top: u32) -> Option<CellKind> {
        if x >= self.width || y_from_top >= self.height {
            return None;
        }
        let index = (y_from_top as usize).checked_mul(self.width as usize)?.checked_add(x as usize)?;
        self.cells.get(index).copied()
    }

    /// World coordinates of the centre of cell (`x`, `y_from_top`); y grows upwards in the world.
    pub fn cell_center(&self, x: u32, y_from_top: u32) -> [f64; 2] {
        let rows_from_bottom = f64::from(self.height) - f64::from(y_from_top) - 1.0;
        [
            self.origin[0] + (f64::from(x) + 0.5) * self.resolution,
            self.origin[1] + (rows_from_bottom + 0.5) * self.resolution,
        ]
    }

    /// Cell counts, world size and free-space connectivity.
    pub fn stats(&self) -> MapStats {
        let count = |kind: CellKind| self.cells.iter().filter(|&&cell| cell == kind).count();
        let (largest_free_region, regions) = free_regions(self);
        MapStats {
            width: self.width,
            height: self.height,
            world_width: f64::from(self.width) * self.resolution,
            world_height: f64::from(self.height) * self.resolution,
            free: count(CellKind::Free),
            occupied: count(CellKind::Occupied),
            unknown: count(CellKind::Unknown),
            largest_free_region,
            regions,
        }
    }
}

/// Summary of a [`GridMap`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapStats {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// Width in world units (`width * resolution`).
    pub world_width: f64,
    /// Height in world units (`height * resolution`).
    pub world_height: f64,
    /// Free cells.
    pub free: usize,
    /// Occupied cells.
    pub occupied: usize,
    /// Unknown cells.
    pub unknown: usize,
    /// Cells in the largest 4-connected component of free cells.
    pub largest_free_region: usize,
    /// Number of 4-connected components of free cells.
    pub regions: usize,
}

/// (largest component size, component count) of free cells, by iterative flood fill.
fn free_regions(map: &GridMap) -> (usize, usize) {
    let width = map.width as usize;
    let height = map.height as usize;
    let cell_count = width.saturating_mul(height).min(map.cells.len());
    let is_free = |index: usize| map.cells.get(index) == Some(&CellKind::Free);
    let mut visited = vec![false; cell_count];
    let mut stack: Vec<usize> = Vec::new();
    let (mut largest, mut regions) = (0, 0);
    for start in 0..cell_count {
        if !is_free(start) || visited.get(start).copied().unwrap_or(true) {
            continue;
        }
        regions += 1;
        let mut size = 0;
        if let Some(seen) = visited.get_mut(start) {
            *seen = true;
        }
        stack.push(start);
        while let Some(index) = stack.pop() {
            size += 1;
            let (x, y) = (index % width, index / width);
            let neighbours = [
                (x > 0).then(|| index - 1),
                (x + 1 < width).then(|| index + 1),
                (y > 0).then(|| index - width),
                (y + 1 < height).then(|| index + width),
            ];
            for next in neighbours.into_iter().flatten() {
                if !is_free(next) {
                    continue;
                }
                if let Some(seen) = visited.get_mut(next)
                    && !*seen
                {
                    *seen = true;
                    stack.push(next);
                }
            }
        }
        largest = largest.max(size);
    }
    (largest, regions)
}

/// Test cells from characters, row-major: `.` free, `?` unknown, anything else occupied.
#[cfg(test)]
pub(crate) fn test_cells(cells: &str) -> Vec<CellKind> {
    cells
        .chars()
        .map(|c| match c {
            '.' => CellKind::Free,
            '?' => CellKind::Unknown,
            _ => CellKind::Occupied,
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(width: u32, height: u32, cells: &str) -> GridMap {
        let cells = test_cells(cells);
        GridMap { width, height, resolution: 0.5, origin: [1.0, 2.0], cells, source: MapFormat::Ascii }
    }

    #[test]
    fn stats_count_regions_with_four_connectivity() {
        // ..#.
        // ..#.    regions: the 2x2 block (4), the right column (2) and the cell at (2, 2),
        // ##.?    which touches the others only diagonally (1).
        let map = grid(4, 3, "..#...#.##.?");
        let stats = map.stats();
        assert_eq!((stats.free, stats.occupied, stats.unknown), (7, 4, 1));
        assert_eq!((stats.largest_free_region, stats.regions), (4, 3));
        assert_eq!((stats.world_width, stats.world_height), (2.0, 1.5));
    }

    #[test]
    fn stats_flood_fill_handles_a_large_open_map_without_recursion() {
        let side = 2000;
        let map = GridMap {
            width: side,
            height: side,
            resolution: 1.0,
            origin: [0.0, 0.0],
            cells: vec![CellKind::Free; (side * side) as usize],
            source: MapFormat::Image,
        };
        let stats = map.stats();
        assert_eq!((stats.largest_free_region, stats.regions), ((side * side) as usize, 1));
    }

    #[test]
    fn get_outside_reads_as_occupied_and_inconsistent_cells_do_not_panic() {
        let mut map = grid(2, 2, ".#..");
        assert_eq!(map.get(1, 0), CellKind::Occupied);
        assert_eq!(map.get(0, 1), CellKind::Free);
        assert_eq!(map.get(2, 0), CellKind::Occupied);
        assert_eq!(map.try_get(0, 2), None);
        map.cells.truncate(1); // e.g. a hand-built or deserialised map
        assert_eq!(map.try_get(1, 1), None);
        assert_eq!(map.stats().regions, 1);
    }

    #[test]
    fn cell_center_puts_row_zero_at_the_top() {
        let map = grid(2, 3, "......");
        assert_eq!(map.cell_center(0, 2), [1.25, 2.25]);
        assert_eq!(map.cell_center(1, 0), [1.75, 3.25]);
    }
}
