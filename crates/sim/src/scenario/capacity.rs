//! What a scenario will cost before it is built: the cells of its map, the memory of its
//! simulation, and how many robots its start area can hold.
//!
//! Pure functions, cheap next to the work they guard: callers refuse a scenario that cannot fit
//! before allocating a world or placing robots one by one.
//!
//! ```
//! use altruist_sim::{Scenario, builtin_raster, scenario::capacity};
//! let s = Scenario::builtin("extractor").unwrap();
//! let raster = builtin_raster(&s.world.map).unwrap().unwrap();
//! let most = capacity::start_capacity(&s, &raster);
//! assert!(most >= u64::from(s.robots.count) && most < 1_000);
//! ```

use glam::Vec2;

use crate::scenario::{EXTRACTOR_TILE, MapSpec, PhysicsKind, Scenario};
use crate::{Raster, World};

/// Bytes a simulation holds per map cell, at most while it is built: the raster and its dilation
/// (2 bits), the base distances (4), the Dijkstra heap of the base wave (up to 16: two entries of
/// 8 bytes per cell) and the mine index (4).
pub const BYTES_PER_CELL: u64 = 25;

/// Bytes a simulation holds per robot, with margin: its state and grids (112), the step's scratch
/// (97) and placement's buffers (about 40), as `Simulation::memory_per_robot` measures them.
pub const BYTES_PER_ROBOT: u64 = 320;

/// Bytes per cell of a neighbour grid's cell table.
const BYTES_PER_GRID_CELL: u64 = 4;

/// The cells of a built-in or inline map (`None` for a map file, whose size is in the file).
pub fn builtin_cells(map: &MapSpec) -> Option<u64> {
    match map {
        MapSpec::Extractor { tiles_x, tiles_y } => {
            Some(u64::from(EXTRACTOR_TILE.0 * EXTRACTOR_TILE.1) * u64::from(*tiles_x) * u64::from(*tiles_y))
        }
        MapSpec::Corridor { length, width } => Some((u64::from(*length) + 2) * (u64::from(*width) + 2)),
        MapSpec::Ascii { rows, .. } => Some(rows.len() as u64 * rows.first().map_or(0, |r| r.chars().count() as u64)),
        MapSpec::File { .. } => None,
    }
}

/// The cells of a neighbour grid over a `width × height` map of cells of side `cell_size`, with
/// grid cells of side `grid_cell` (as `NeighbourGrid::new` sizes it).
fn grid_cells(width: u64, height: u64, cell_size: f32, grid_cell: f32) -> u64 {
    let g = f64::from(grid_cell.max(1e-3));
    let s = f64::from(cell_size);
    let columns = (width as f64 * s / g).ceil().max(1.0);
    let rows = (height as f64 * s / g).ceil().max(1.0);
    // Saturating: a grid this large is refused anyway.
    (columns * rows).min(u64::MAX as f64 / 8.0) as u64 + 1
}

/// An estimate, from above, of the memory of a simulation of `scenario` on a map of
/// `width × height` cells of side `cell_size`: the world, the robots and the neighbour grids.
pub fn simulation_bytes(scenario: &Scenario, width: u64, height: u64, cell_size: f32) -> u64 {
    let r = &scenario.robots;
    let cells = width.saturating_mul(height);
    let signal_cell = r.signal_range.max(2.0 * r.radius + r.speed);
    let contact_cell = 2.0 * r.radius + r.speed;
    let grids = grid_cells(width, height, cell_size, signal_cell)
        .saturating_add(grid_cells(width, height, cell_size, contact_cell))
        .saturating_mul(BYTES_PER_GRID_CELL);
    cells
        .saturating_mul(BYTES_PER_CELL)
        .saturating_add(u64::from(r.count).saturating_mul(BYTES_PER_ROBOT))
        .saturating_add(grids)
}

/// The memory check of a simulation of `scenario` on `raster` (or, without one, on its built-in
/// map), as every front end states it: what is estimated, in words, and its bytes
/// ([`simulation_bytes`]) plus `log_bytes` for a log of every step (0: none). `None` for a map
/// file without its raster.
///
/// ```
/// use altruist_sim::{Scenario, scenario::capacity};
/// let s = Scenario::builtin("extractor").unwrap();
/// let (what, bytes) = capacity::simulation_estimate(&s, None, 0).unwrap();
/// assert_eq!(what, format!("the simulation (160 × 100 cells, {} robots)", s.robots.count));
/// assert!(bytes > 160 * 100 * capacity::BYTES_PER_CELL);
/// ```
pub fn simulation_estimate(scenario: &Scenario, raster: Option<&Raster>, log_bytes: u64) -> Option<(String, u64)> {
    let (w, h, cell) = match raster {
        Some(r) => (u64::from(r.width()), u64::from(r.height()), r.cell_size()),
        None => builtin_extent(&scenario.world.map)?,
    };
    let bytes = simulation_bytes(scenario, w, h, cell).saturating_add(log_bytes);
    let what = format!(
        "the simulation ({w} × {h} cells, {} robots{})",
        scenario.robots.count,
        if log_bytes > 0 { ", the charts' log of every step" } else { "" }
    );
    Some((what, bytes))
}

/// The map size in cells (`width`, `height`) and cell side of a built-in or inline map, without
/// building it (`None` for a map file).
pub fn builtin_extent(map: &MapSpec) -> Option<(u64, u64, f32)> {
    match map {
        MapSpec::Extractor { tiles_x, tiles_y } => Some((
            u64::from(EXTRACTOR_TILE.0) * u64::from(*tiles_x),
            u64::from(EXTRACTOR_TILE.1) * u64::from(*tiles_y),
            1.0,
        )),
        MapSpec::Corridor { length, width } => Some((u64::from(*length) + 2, u64::from(*width) + 2, 1.0)),
        MapSpec::Ascii { rows, cell_size } => {
            Some((rows.first().map_or(0, |r| r.chars().count() as u64), rows.len() as u64, *cell_size))
        }
        MapSpec::File { .. } => None,
    }
}

/// The raster's cells under the square `centre ± reach`, clipped to the raster: `(x0, y0, x1, y1)`
/// inclusive (empty when `x0 > x1` or `y0 > y1`).
fn cells_under(raster: &Raster, centre: Vec2, reach: f32) -> (i64, i64, i64, i64) {
    let (x0, y0) = raster.cell_of(centre - reach);
    let (x1, y1) = raster.cell_of(centre + reach);
    (x0.max(0), y0.max(0), x1.min(i64::from(raster.width()) - 1), y1.min(i64::from(raster.height()) - 1))
}

/// An upper bound on the robots of `radius` that fit, disjoint and on free space, with their
/// centres in the disc (`centre`, `start_radius`): the free area within `start_radius + radius` of
/// the centre over a robot's area. Per row of cells under the disc: the run of cells it reaches
/// (two binary searches, the distance to a cell being monotone along the row on each side of the
/// centre), its obstacles counted 64 cells a word.
pub fn disc_capacity(raster: &Raster, centre: Vec2, start_radius: f32, radius: f32) -> u64 {
    let s = raster.cell_size();
    let outer = start_radius + radius;
    if !(centre.is_finite() && outer.is_finite()) {
        return 0;
    }
    let (x0, y0, x1, y1) = cells_under(raster, centre, outer);
    if x0 > x1 {
        return 0;
    }
    let reaches = |x: i64, y: i64| {
        let low = Vec2::new(x as f32, y as f32) * s;
        centre.clamp(low, low + s).distance(centre) <= outer
    };
    let mut cells = 0u64;
    // The column nearest the centre; the reached cells of a row are a run around it.
    let middle = raster.cell_of(centre).0.clamp(x0, x1);
    for y in y0..=y1 {
        if !reaches(middle, y) {
            continue;
        }
        // First reached cell in [x0, middle] and last in [middle, x1].
        let (mut lo, mut hi) = (x0, middle);
        while lo < hi {
            let m = lo + (hi - lo) / 2;
            if reaches(m, y) { hi = m } else { lo = m + 1 }
        }
        let first = lo;
        let (mut lo, mut hi) = (middle, x1);
        while lo < hi {
            let m = lo + (hi - lo + 1) / 2;
            if reaches(m, y) { lo = m } else { hi = m - 1 }
        }
        let last = lo;
        let run = (last - first + 1) as u64;
        cells += run - raster.blocked_in_row(y as u32, first as u32, last as u32);
    }
    let robot_area = std::f64::consts::PI * f64::from(radius) * f64::from(radius);
    (cells as f64 * f64::from(s) * f64::from(s) / robot_area).floor() as u64
}

/// An upper bound on the robots `scenario`'s start area holds on `raster`: more than this cannot
/// be placed, whatever the tries. With explicit start positions, their number.
pub fn start_capacity(scenario: &Scenario, raster: &Raster) -> u64 {
    let start = &scenario.world.start;
    if !start.positions.is_empty() {
        return start.positions.len() as u64;
    }
    if scenario.world.physics == PhysicsKind::Pixel {
        return cell_capacity(raster, Vec2::from(start.position), start.radius);
    }
    disc_capacity(raster, Vec2::from(start.position), start.radius, scenario.robots.radius)
}

/// The robots the pixel world holds with their centres in the disc (`centre`, `start_radius`):
/// the free cells whose centre lies in it, one robot a cell.
pub fn cell_capacity(raster: &Raster, centre: Vec2, start_radius: f32) -> u64 {
    if !(centre.is_finite() && start_radius.is_finite()) {
        return 0;
    }
    let (x0, y0, x1, y1) = cells_under(raster, centre, start_radius);
    let mut cells = 0u64;
    for y in y0..=y1 {
        for x in x0..=x1 {
            if !raster.is_blocked(x, y) && raster.cell_centre(x as u32, y as u32).distance(centre) <= start_radius {
                cells += 1;
            }
        }
    }
    cells
}

/// Refuses, with the number that fits, a robot count above [`start_capacity`]; cheap next to
/// placing the robots, which would try for a long time before giving up.
pub fn check_start_capacity(scenario: &Scenario, raster: &Raster) -> Result<(), crate::SimError> {
    let most = start_capacity(scenario, raster);
    let asked = u64::from(scenario.robots.count);
    if asked > most {
        let s = &scenario.world.start;
        return Err(crate::SimError::Placement(format!(
            "the start area (world.start centre [{}, {}], radius {}) has room for at most {most} robots {}, not {asked}",
            s.position[0],
            s.position[1],
            s.radius,
            if scenario.world.physics == PhysicsKind::Pixel {
                "(one a cell)".to_string()
            } else {
                format!("of radius {}", scenario.robots.radius)
            },
        )));
    }
    Ok(())
}

/// The memory the world of `raster` holds once built (for comparing the estimate with the real).
pub fn world_bytes(world: &World) -> u64 {
    world.map_bytes() as u64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Simulation;

    #[test]
    fn capacity_counts_free_area_over_robot_area() {
        // 10 × 10 free cells of side 1: the disc of radius 1 + 0.45 around (5, 5) overlaps the
        // 4 × 4 cells from (3, 3) to (6, 6), area 16, over π·0.45² = 0.636 a robot: 25 robots.
        let raster = Raster::new(10, 10, 1.0).unwrap();
        assert_eq!(disc_capacity(&raster, Vec2::new(5.0, 5.0), 1.0, 0.45), 25);
        assert_eq!(disc_capacity(&raster, Vec2::new(50.0, 50.0), 1.0, 0.45), 0);
    }

    /// The cell-by-cell count the row runs replaced.
    fn disc_capacity_by_cells(raster: &Raster, centre: Vec2, start_radius: f32, radius: f32) -> u64 {
        let s = raster.cell_size();
        let outer = start_radius + radius;
        if !(centre.is_finite() && outer.is_finite()) {
            return 0;
        }
        let (x0, y0, x1, y1) = cells_under(raster, centre, outer);
        let mut cells = 0u64;
        for y in y0..=y1 {
            for x in x0..=x1 {
                let low = Vec2::new(x as f32, y as f32) * s;
                if !raster.is_blocked(x, y) && centre.clamp(low, low + s).distance(centre) <= outer {
                    cells += 1;
                }
            }
        }
        let robot_area = std::f64::consts::PI * f64::from(radius) * f64::from(radius);
        (cells as f64 * f64::from(s) * f64::from(s) / robot_area).floor() as u64
    }

    proptest::proptest! {
        #[test]
        fn the_row_runs_count_what_the_cells_count(
            width in 1u32..220,
            height in 1u32..30,
            cell in proptest::sample::select(vec![0.5f32, 1.0, 1.7]),
            obstacles in proptest::collection::vec((0u32..220, 0u32..30), 0..300),
            centre in (-20.0f32..250.0, -20.0f32..60.0),
            start_radius in 0.0f32..120.0,
            radius in 0.05f32..2.0,
        ) {
            let mut raster = Raster::new(width, height, cell).unwrap();
            for (x, y) in obstacles {
                raster.set_blocked(x % width, y % height, true);
            }
            let centre = Vec2::from(centre);
            proptest::prop_assert_eq!(
                disc_capacity(&raster, centre, start_radius, radius),
                disc_capacity_by_cells(&raster, centre, start_radius, radius)
            );
        }
    }

    #[test]
    fn too_many_robots_are_refused_with_the_number_that_fits() {
        let mut s = Scenario::builtin("extractor").unwrap();
        let raster = crate::builtin_raster(&s.world.map).unwrap().unwrap();
        let most = start_capacity(&s, &raster);
        s.robots.count = most as u32;
        assert!(check_start_capacity(&s, &raster).is_ok());
        s.robots.count = 5_000_000;
        let err = check_start_capacity(&s, &raster).unwrap_err().to_string();
        assert!(err.contains(&format!("room for at most {most} robots")), "{err}");
        assert!(err.ends_with("not 5000000"), "{err}");
    }

    #[test]
    fn the_estimate_is_above_what_a_simulation_holds() {
        for name in ["extractor", "corridor"] {
            let s = Scenario::builtin(name).unwrap();
            let (w, h, size) = builtin_extent(&s.world.map).unwrap();
            assert_eq!(builtin_cells(&s.world.map), Some(w * h));
            let sim = Simulation::new(&s).unwrap();
            let held = world_bytes(sim.world())
                + s.robots.count as u64 * sim.bytes_per_robot() as u64
                + sim.grid_cell_table_bytes() as u64;
            let estimate = simulation_bytes(&s, w, h, size);
            assert!(estimate >= held, "{name}: estimate {estimate} < held {held}");
            assert!(estimate < 8 * held + (1 << 20), "{name}: estimate {estimate} far above held {held}");
        }
    }

    #[test]
    fn tiny_grid_cells_are_counted() {
        let mut s = Scenario::builtin("extractor").unwrap();
        s.robots.signal_range = 0.001;
        s.robots.radius = 0.0001;
        s.robots.speed = 0.0001;
        // 160 × 100 world units in cells of 0.001: 1.6e10 grid cells of 4 bytes, twice.
        assert!(simulation_bytes(&s, 160, 100, 1.0) > 100_000_000_000);
    }

    #[test]
    fn extractor_tiles_are_limited_to_2_pow_28_cells() {
        // Regression: tiles_x = tiles_y = 256 (65,536 tiles, 1.05e9 cells) was allowed and took
        // over 4.2 GB building the world.
        let mut s = Scenario::builtin("extractor").unwrap();
        for (x, y) in [(256, 256), (65_536, 1), (16_778, 1)] {
            s.world.map = MapSpec::Extractor { tiles_x: x, tiles_y: y };
            let err = s.validate().unwrap_err().to_string();
            assert!(err.contains("tiles_x·tiles_y ≤ 16777"), "{x}×{y}: {err}");
        }
        s.world.map = MapSpec::Extractor { tiles_x: 16_777, tiles_y: 1 };
        assert!(s.validate().is_ok());
        assert!(builtin_cells(&s.world.map).unwrap() <= 1 << 28);
    }
}
