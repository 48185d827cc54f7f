//! [`to_raster`]: a [`GridMap`] as the simulator's [`Raster`].

use altruist_sim::Raster;
use serde::{Deserialize, Serialize};

use crate::error::{MapError, MapErrorKind};
use crate::{CellKind, GridMap, check_dimensions};

/// What the simulator makes of [`CellKind::Unknown`] cells (ROS unknown space, transparent pixels).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum UnknownCells {
    /// Unknown space is an obstacle: robots stay where the map is known to be free (the default).
    #[default]
    Obstacle,
    /// Unknown space is free.
    Free,
}

impl UnknownCells {
    /// Whether a cell of `kind` is an obstacle under this rule.
    pub fn blocks(self, kind: CellKind) -> bool {
        match kind {
            CellKind::Free => false,
            CellKind::Occupied => true,
            CellKind::Unknown => self == UnknownCells::Obstacle,
        }
    }
}

/// The map as a simulator raster: one raster cell per map cell, of side `map.resolution` (so robot
/// sizes and speeds given in metres stay true on a ROS map), occupied cells blocked and unknown
/// cells as `unknown` says.
///
/// The raster's rows run bottom-up (row 0 at the bottom of the world, `y` up) while the map's run
/// top-down (image order), so map row `r` becomes raster row `height - 1 - r`. The raster's world
/// frame starts at 0 at the map's lower-left corner: a point `(X, Y)` of the map's own frame (a ROS
/// map's `origin` frame) is `(X - origin[0], Y - origin[1])` in the simulator.
///
/// Cells missing from an inconsistent map (`cells` shorter than `width * height`) are obstacles.
/// Errors: an empty or oversized map, or a resolution that is not a positive finite `f32`.
pub fn to_raster(map: &GridMap, unknown: UnknownCells) -> Result<Raster, MapError> {
    check_dimensions(u64::from(map.width), u64::from(map.height))?;
    // `as` saturates: a huge f64 becomes infinity and is refused below, a tiny one becomes 0.
    let cell_size = map.resolution as f32;
    if !(cell_size.is_finite() && cell_size > 0.0) {
        let kind = MapErrorKind::InvalidValue {
            key: "resolution",
            expected: "a finite number greater than 0 (as a 32-bit float)",
            found: format!("{:?}", map.resolution),
        };
        return Err(MapError::new(kind));
    }
    let mut raster = Raster::new(map.width, map.height, cell_size).map_err(|err| {
        let kind =
            MapErrorKind::InvalidValue { key: "map", expected: "a map the simulator can hold", found: err.to_string() };
        MapError::new(kind)
    })?;
    // A fresh raster is all free: only ever set cells to blocked (cheap; freeing a cell would
    // refresh the raster's dilated copy).
    for row in 0..map.height {
        let y = map.height - 1 - row;
        for x in 0..map.width {
            if unknown.blocks(map.get(x, row)) {
                raster.set_blocked(x, y, true);
            }
        }
    }
    Ok(raster)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::MapFormat;

    fn map(width: u32, height: u32, cells: &str) -> GridMap {
        let cells = crate::grid::test_cells(cells);
        GridMap { width, height, resolution: 0.05, origin: [-1.0, 2.0], cells, source: MapFormat::Ros }
    }

    #[test]
    fn rows_are_flipped_and_unknown_follows_the_rule() {
        // Top row "#.?", bottom row "...".
        let grid = map(3, 2, "#.?...");
        let raster = to_raster(&grid, UnknownCells::Obstacle).unwrap();
        assert_eq!((raster.width(), raster.height(), raster.cell_size()), (3, 2, 0.05));
        assert!(raster.is_blocked(0, 1) && !raster.is_blocked(1, 1) && raster.is_blocked(2, 1));
        assert!((0..3).all(|x| !raster.is_blocked(x, 0)));
        let raster = to_raster(&grid, UnknownCells::Free).unwrap();
        assert!(!raster.is_blocked(2, 1));
        assert_eq!(raster.blocked_count(), 1);
    }

    #[test]
    fn missing_cells_are_obstacles_and_bad_resolutions_are_refused() {
        let mut grid = map(2, 2, "....");
        grid.cells.truncate(3);
        let raster = to_raster(&grid, UnknownCells::Free).unwrap();
        assert!(raster.is_blocked(1, 0), "the last cell (bottom right) is missing");
        grid.resolution = 1e300;
        let err = to_raster(&grid, UnknownCells::Free).unwrap_err().to_string();
        assert_eq!(err, "`resolution` must be a finite number greater than 0 (as a 32-bit float), found 1e300");
        grid.resolution = 1e-300;
        assert!(to_raster(&grid, UnknownCells::Free).is_err());
        grid.width = 0;
        assert_eq!(to_raster(&grid, UnknownCells::Free).unwrap_err().to_string(), "map is empty (0 x 2 cells)");
    }
}
