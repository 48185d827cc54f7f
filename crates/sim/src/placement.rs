//! Start positions: random, non-overlapping, on free space inside the start disc (or the
//! scenario's explicit list), drawn from the run's placement stream.

use glam::Vec2;
use rand::RngExt;
use rand::SeedableRng;
use rand_pcg::Pcg32;

use crate::SimError;
use crate::scenario::Scenario;
use crate::seeding::{PLACEMENT_STREAM, stream_seed};
use crate::world::World;

/// The first robot of each placement cell (`u32::MAX`: none): a dense table over the start area
/// when it has few cells per robot (small, crowded starts like the corridor's), else a hash map
/// of the cells in use (a start area over a whole large map).
enum CellHeads {
    Dense { x0: i64, y0: i64, columns: i64, rows: i64, heads: Vec<u32> },
    Sparse(std::collections::HashMap<(i64, i64), u32>),
}

impl CellHeads {
    fn new(lo: (i64, i64), hi: (i64, i64), robots: usize) -> CellHeads {
        let (columns, rows) = (hi.0 - lo.0 + 1, hi.1 - lo.1 + 1);
        let cells = columns.saturating_mul(rows);
        if (1..=16 * robots as i64 + 4096).contains(&cells) {
            CellHeads::Dense { x0: lo.0, y0: lo.1, columns, rows, heads: vec![u32::MAX; cells as usize] }
        } else {
            CellHeads::Sparse(std::collections::HashMap::with_capacity(robots))
        }
    }

    fn get(&self, (x, y): (i64, i64)) -> u32 {
        match self {
            CellHeads::Dense { x0, y0, columns, rows, heads } => {
                let (dx, dy) = (x - x0, y - y0);
                if (0..*columns).contains(&dx) && (0..*rows).contains(&dy) {
                    heads[(dy * columns + dx) as usize]
                } else {
                    u32::MAX
                }
            }
            CellHeads::Sparse(map) => map.get(&(x, y)).copied().unwrap_or(u32::MAX),
        }
    }

    /// Makes `id` the first of its cell; returns the previous first.
    fn insert(&mut self, (x, y): (i64, i64), id: u32) -> u32 {
        match self {
            CellHeads::Dense { x0, y0, columns, heads, .. } => {
                let slot = &mut heads[((y - *y0) * *columns + (x - *x0)) as usize];
                std::mem::replace(slot, id)
            }
            CellHeads::Sparse(map) => map.insert((x, y), id).unwrap_or(u32::MAX),
        }
    }
}

/// Random, non-overlapping start positions on free space inside the start disc.
pub(crate) fn place_robots(scenario: &Scenario, world: &World) -> Result<Vec<Vec2>, SimError> {
    let r = &scenario.robots;
    let n = r.count as usize;
    let start = &scenario.world.start;
    let centre = Vec2::from(start.position);
    let size = world.raster.world_size();
    let contact2 = (2.0 * r.radius) * (2.0 * r.radius);
    if !start.positions.is_empty() {
        let placed: Vec<Vec2> = start.positions.iter().map(|&p| Vec2::from(p)).collect();
        for (k, &p) in placed.iter().enumerate() {
            if !world.raster.disc_is_free(p, r.radius) {
                return Err(SimError::Placement(format!(
                    "world.start.positions[{k}] = [{}, {}]: the robot would overlap an obstacle",
                    p.x, p.y
                )));
            }
            if let Some(j) = placed[..k].iter().position(|q| q.distance_squared(p) < contact2) {
                return Err(SimError::Placement(format!("world.start.positions[{k}] overlaps positions[{j}]")));
            }
        }
        return Ok(placed);
    }
    let lo = (centre - start.radius).max(Vec2::splat(r.radius));
    let hi = (centre + start.radius).min(size - r.radius);
    if !(lo.x < hi.x && lo.y < hi.y) {
        return Err(SimError::Placement(format!(
            "world.start (centre [{}, {}], radius {}) does not overlap the map",
            centre.x, centre.y, start.radius
        )));
    }
    let mut rng = Pcg32::seed_from_u64(stream_seed(scenario.seed, PLACEMENT_STREAM));
    // Robots placed so far, bucketed by cells of one diameter in linked lists: insertion is O(1)
    // and a candidate checks the 3×3 cells around it, so placing a million robots costs about a
    // million checks (a grid over the whole map would be rebuilt again and again).
    let cell = (2.0 * r.radius).max(1e-3);
    let key =
        |p: Vec2| -> (i64, i64) { (crate::raster::floor_to_i64(p.x / cell), crate::raster::floor_to_i64(p.y / cell)) };
    let mut heads = CellHeads::new(key(lo), key(hi), n);
    let mut next: Vec<u32> = Vec::with_capacity(n);
    let mut placed: Vec<Vec2> = Vec::with_capacity(n);
    let budget = 200 * n as u64 + 10_000;
    let mut tries = 0u64;
    while placed.len() < n {
        tries += 1;
        if tries > budget {
            return Err(SimError::Placement(format!(
                "the start area has room for only {} of {} robots (world.start radius {})",
                placed.len(),
                n,
                start.radius
            )));
        }
        let q = Vec2::new(rng.random_range(lo.x..=hi.x), rng.random_range(lo.y..=hi.y));
        if q.distance(centre) > start.radius || !world.raster.disc_is_free(q, r.radius) {
            continue;
        }
        let (cx, cy) = key(q);
        let mut clear = true;
        'cells: for dy in -1..=1 {
            for dx in -1..=1 {
                let mut k = heads.get((cx + dx, cy + dy));
                while k != u32::MAX {
                    if placed[k as usize].distance_squared(q) < contact2 {
                        clear = false;
                        break 'cells;
                    }
                    k = next[k as usize];
                }
            }
        }
        if clear {
            let id = placed.len() as u32;
            placed.push(q);
            next.push(heads.insert((cx, cy), id));
        }
    }
    Ok(placed)
}
