//! Start positions: random, non-overlapping, on free space inside the start disc (or the
//! scenario's explicit list), drawn from the run's placement stream. On the pixel world, robots
//! stand at the centres of distinct free cells.

use glam::Vec2;
use rand::RngExt;
use rand::SeedableRng;
use rand_pcg::Pcg32;

use crate::SimError;
use crate::scenario::world::World;
use crate::scenario::{PhysicsKind, Scenario};
use crate::seeding::{PLACEMENT_STREAM, stream_seed};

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
    if scenario.world.physics == PhysicsKind::Pixel {
        return place_on_cells(scenario, world);
    }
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
    // Random sequential placement can jam below the area's capacity (a dense start such as the
    // corridor's, 30 robots in a 16 × 3 strip, does so for a few seeds in a thousand): then it starts
    // again on the next placement stream. The first attempt is the placement stream itself, so every
    // run that placed at once keeps its positions.
    let mut most = 0;
    for attempt in 0..PLACEMENT_ATTEMPTS {
        let seed = stream_seed(scenario.seed, PLACEMENT_STREAM.wrapping_add(attempt));
        // The first attempt has the whole budget of tries; the others share one more: a start that
        // cannot hold the robots fails in at most twice the time it took before the retries.
        let whole = 200 * n as u64 + 10_000;
        let budget = if attempt == 0 { whole } else { whole / (PLACEMENT_ATTEMPTS - 1) };
        match place_at_random(seed, n, budget, centre, start.radius, lo, hi, r.radius, world) {
            Ok(placed) => return Ok(placed),
            Err(placed) => most = most.max(placed),
        }
    }
    Err(SimError::Placement(format!(
        "the start area has room for only {most} of {n} robots (world.start radius {}, {PLACEMENT_ATTEMPTS} attempts)",
        start.radius
    )))
}

/// Attempts to draw a random placement from one stream before [`place_robots`] starts again.
const PLACEMENT_ATTEMPTS: u64 = 8;

/// One attempt of random sequential placement of `n` discs of `radius` in the start disc: the
/// positions, or how many fitted before `budget` tries ran out.
#[allow(clippy::too_many_arguments)]
fn place_at_random(
    seed: u64,
    n: usize,
    budget: u64,
    centre: Vec2,
    start_radius: f32,
    lo: Vec2,
    hi: Vec2,
    radius: f32,
    world: &World,
) -> Result<Vec<Vec2>, usize> {
    let mut rng = Pcg32::seed_from_u64(seed);
    let contact2 = (2.0 * radius) * (2.0 * radius);
    // Robots placed so far, bucketed by cells of one diameter in linked lists: insertion is O(1)
    // and a candidate checks the 3×3 cells around it, so placing a million robots costs about a
    // million checks (a grid over the whole map would be rebuilt again and again).
    // Cells of at least a diameter, so that the 3×3 cells around a candidate hold every robot it
    // could touch; larger when the start area is large (about four cells a robot), so that the
    // table stays dense. Which robots a candidate is checked against, and in what order, changes
    // nothing but the time: it is placed when none touches it.
    let area = (hi.x - lo.x) * (hi.y - lo.y);
    let cell = (2.0 * radius).max((area / (4.0 * n.max(1) as f32)).sqrt()).max(1e-3);
    let key = |p: Vec2| -> (i64, i64) {
        (crate::space::raster::floor_to_i64(p.x / cell), crate::space::raster::floor_to_i64(p.y / cell))
    };
    let mut heads = CellHeads::new(key(lo), key(hi), n);
    let mut next: Vec<u32> = Vec::with_capacity(n);
    let mut placed: Vec<Vec2> = Vec::with_capacity(n);
    let mut tries = 0u64;
    while placed.len() < n {
        tries += 1;
        if tries > budget {
            return Err(placed.len());
        }
        let q = Vec2::new(rng.random_range(lo.x..=hi.x), rng.random_range(lo.y..=hi.y));
        if q.distance(centre) > start_radius || !world.raster.disc_is_free(q, radius) {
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

/// Start positions on the pixel world: the centres of distinct free cells whose centre lies in the
/// start disc, drawn uniformly from the placement stream (or the cells that hold the explicit
/// positions, each at most once).
fn place_on_cells(scenario: &Scenario, world: &World) -> Result<Vec<Vec2>, SimError> {
    let raster = &world.raster;
    let n = scenario.robots.count as usize;
    let start = &scenario.world.start;
    let (width, height) = (i64::from(raster.width()), i64::from(raster.height()));
    if !start.positions.is_empty() {
        let mut taken = std::collections::HashMap::with_capacity(start.positions.len());
        let mut placed = Vec::with_capacity(start.positions.len());
        for (k, &p) in start.positions.iter().enumerate() {
            let (x, y) = raster.cell_of(Vec2::from(p));
            if raster.is_blocked(x, y) {
                return Err(SimError::Placement(format!(
                    "world.start.positions[{k}] = [{}, {}]: its cell is an obstacle",
                    p[0], p[1]
                )));
            }
            if let Some(j) = taken.insert((x, y), k) {
                return Err(SimError::Placement(format!(
                    "world.start.positions[{k}] is on the cell of positions[{j}] (one robot a cell on the pixel world)"
                )));
            }
            placed.push(raster.cell_centre(x as u32, y as u32));
        }
        return Ok(placed);
    }
    let centre = Vec2::from(start.position);
    let (x0, y0) = raster.cell_of(centre - start.radius);
    let (x1, y1) = raster.cell_of(centre + start.radius);
    let (x0, y0, x1, y1) = (x0.max(0), y0.max(0), x1.min(width - 1), y1.min(height - 1));
    if x0 > x1 || y0 > y1 {
        return Err(SimError::Placement(format!(
            "world.start (centre [{}, {}], radius {}) does not overlap the map",
            centre.x, centre.y, start.radius
        )));
    }
    let columns = (x1 - x0 + 1) as u64;
    let cells = columns * (y1 - y0 + 1) as u64;
    let mut taken = vec![0u64; cells.div_ceil(64) as usize];
    let mut rng = Pcg32::seed_from_u64(stream_seed(scenario.seed, PLACEMENT_STREAM));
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
        let k = rng.random_range(0..cells);
        let (x, y) = (x0 + (k % columns) as i64, y0 + (k / columns) as i64);
        let (word, bit) = ((k / 64) as usize, k % 64);
        if taken[word] >> bit & 1 == 1 || raster.is_blocked(x, y) {
            continue;
        }
        let q = raster.cell_centre(x as u32, y as u32);
        if q.distance(centre) > start.radius {
            continue;
        }
        taken[word] |= 1 << bit;
        placed.push(q);
    }
    Ok(placed)
}
