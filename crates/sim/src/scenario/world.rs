//! The world a scenario describes: raster, base with its localisation signal, mines.

use std::collections::BinaryHeap;

use glam::Vec2;
use serde::{Deserialize, Serialize};

use crate::SimError;
use crate::scenario::{BaseSignal, EXTRACTOR_TILE, MapSpec, Scenario, extractor_tile_obstacles};
use crate::space::raster::Raster;

/// The base.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Base {
    /// Centre.
    pub position: Vec2,
    /// Radius: a robot whose centre is inside is at the base.
    pub radius: f32,
}

/// A mine and what is left of it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Mine {
    /// Centre.
    pub position: Vec2,
    /// Radius: a robot whose centre is inside is at the mine.
    pub radius: f32,
    /// Material left.
    pub volume: f32,
    /// Material at the start.
    pub initial_volume: f32,
    /// Largest total extraction per step.
    pub max_rate: f32,
}

/// The static world and the mines' volumes.
#[derive(Clone, Debug)]
pub struct World {
    /// The map.
    pub raster: Raster,
    /// The base.
    pub base: Base,
    /// The mines.
    pub mines: Vec<Mine>,
    /// How the base signal works.
    pub base_signal: BaseSignal,
    /// Path length from each cell to the base (gradient signal), `f32::INFINITY` where the base
    /// cannot be reached; empty for a beacon.
    base_distance: Vec<f32>,
    /// For each cell, the index in [`NEIGHBOURS_8`] of the neighbour with the smallest path length
    /// below the cell's own (the first in that order on a tie), or 8 for none.
    base_descent: Vec<u8>,
    /// Mines near each coarse cell, for the mine scan (CSR layout).
    mine_cells: MineIndex,
}

#[derive(Clone, Debug, Default)]
struct MineIndex {
    inv_cell: f32,
    columns: u32,
    rows: u32,
    starts: Vec<u32>,
    mines: Vec<u32>,
}

impl MineIndex {
    fn new(extent: Vec2, mines: &[Mine], reach: f32) -> MineIndex {
        let cell = reach.max(1.0);
        let columns = ((extent.x / cell).ceil() as u32).max(1);
        let rows = ((extent.y / cell).ceil() as u32).max(1);
        let mut lists = vec![Vec::new(); columns as usize * rows as usize];
        for (k, m) in mines.iter().enumerate() {
            let r = reach + m.radius;
            let x0 = ((m.position.x - r) / cell).floor().max(0.0) as u32;
            let y0 = ((m.position.y - r) / cell).floor().max(0.0) as u32;
            let x1 = (((m.position.x + r) / cell).floor().max(0.0) as u32).min(columns - 1);
            let y1 = (((m.position.y + r) / cell).floor().max(0.0) as u32).min(rows - 1);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    lists[(y * columns + x) as usize].push(k as u32);
                }
            }
        }
        let mut starts = Vec::with_capacity(lists.len() + 1);
        let mut flat = Vec::new();
        starts.push(0);
        for l in &lists {
            flat.extend_from_slice(l);
            starts.push(flat.len() as u32);
        }
        MineIndex { inv_cell: 1.0 / cell, columns, rows, starts, mines: flat }
    }

    fn near(&self, p: Vec2) -> &[u32] {
        let k = self.inv_cell;
        let x = crate::space::raster::clamped_cell(p.x * k, self.columns - 1) as usize;
        let y = crate::space::raster::clamped_cell(p.y * k, self.rows - 1) as usize;
        let c = y * self.columns as usize + x;
        &self.mines[self.starts[c] as usize..self.starts[c + 1] as usize]
    }
}

/// The raster of a built-in or inline map; `None` for a map file (load it with `altruist-maps`).
pub fn builtin_raster(map: &MapSpec) -> Result<Option<Raster>, SimError> {
    match map {
        MapSpec::Extractor { tiles_x, tiles_y } => {
            let (tw, th) = EXTRACTOR_TILE;
            let mut r = Raster::new(tw * tiles_x, th * tiles_y, 1.0).map_err(SimError::Raster)?;
            for ty in 0..*tiles_y {
                for tx in 0..*tiles_x {
                    let o = Vec2::new((tx * tw) as f32, (ty * th) as f32);
                    for (min, max) in extractor_tile_obstacles() {
                        r.fill_rect(min + o, max + o, true);
                    }
                }
            }
            Ok(Some(r))
        }
        MapSpec::Corridor { length, width } => {
            let mut r = Raster::new(length + 2, width + 2, 1.0).map_err(SimError::Raster)?;
            // The walls as four rectangles of cells (unit cells: world units are cells).
            let (w, h) = ((length + 2) as f32, (width + 2) as f32);
            r.fill_rect(Vec2::ZERO, Vec2::new(w, 1.0), true);
            r.fill_rect(Vec2::new(0.0, h - 1.0), Vec2::new(w, h), true);
            r.fill_rect(Vec2::ZERO, Vec2::new(1.0, h), true);
            r.fill_rect(Vec2::new(w - 1.0, 0.0), Vec2::new(w, h), true);
            Ok(Some(r))
        }
        MapSpec::Ascii { rows, cell_size } => Raster::from_ascii(rows, *cell_size).map(Some).map_err(SimError::Raster),
        MapSpec::File { .. } => Ok(None),
    }
}

impl World {
    /// Builds the world of `scenario` on `raster`, checking that the base and every mine lie inside
    /// the map on free space and that the base can reach a mine.
    pub fn new(scenario: &Scenario, raster: Raster) -> Result<World, SimError> {
        let spec = &scenario.world;
        let size = raster.world_size();
        let base = Base { position: Vec2::from(spec.base.position), radius: spec.base.radius };
        let on_free = |p: Vec2| {
            let (x, y) = raster.cell_of(p);
            p.is_finite() && p.x >= 0.0 && p.y >= 0.0 && p.x < size.x && p.y < size.y && !raster.is_blocked(x, y)
        };
        if !on_free(base.position) {
            return Err(SimError::Placement(format!(
                "world.base.position = [{}, {}] is not on free space inside the {}×{} map",
                base.position.x, base.position.y, size.x, size.y
            )));
        }
        let mut mines = Vec::with_capacity(spec.mines.len());
        for (k, m) in spec.mines.iter().enumerate() {
            let p = Vec2::from(m.position);
            if !on_free(p) {
                return Err(SimError::Placement(format!(
                    "world.mines[{k}].position = [{}, {}] is not on free space inside the {}×{} map",
                    p.x, p.y, size.x, size.y
                )));
            }
            mines.push(Mine {
                position: p,
                radius: m.radius,
                volume: m.volume,
                initial_volume: m.volume,
                max_rate: m.max_rate,
            });
        }
        let base_distance = match spec.base_signal {
            BaseSignal::Gradient => wavefront(&raster, base.position),
            BaseSignal::Beacon => Vec::new(),
        };
        if spec.base_signal == BaseSignal::Gradient && !mines.is_empty() {
            let reachable = mines.iter().any(|m| {
                let (x, y) = raster.cell_of(m.position);
                base_distance[(y as usize) * raster.width() as usize + x as usize].is_finite()
            });
            if !reachable {
                return Err(SimError::Placement("the base is walled off from every mine".into()));
            }
        }
        let reach = scenario.robots.perception_range.max(scenario.robots.radius);
        let mine_cells = MineIndex::new(size, &mines, reach);
        let base_descent = descent(&raster, &base_distance);
        Ok(World { raster, base, mines, base_signal: spec.base_signal, base_distance, base_descent, mine_cells })
    }

    /// The base signal at `p`: the unit direction in which the base lies and the distance to it
    /// (path length for the gradient, straight line for the beacon).
    #[inline]
    pub fn base_signal_at(&self, p: Vec2) -> (Vec2, f32) {
        let straight = self.base.position - p;
        if self.base_distance.is_empty() {
            return (straight.normalize_or_zero(), straight.length());
        }
        let (x, y) = self.raster.cell_of(p);
        let w = self.raster.width() as i64;
        let h = self.raster.height() as i64;
        if x < 0 || y < 0 || x >= w || y >= h {
            return (straight.normalize_or_zero(), straight.length());
        }
        let here = self.base_distance[(y * w + x) as usize];
        if !here.is_finite() || here < 1.5 * self.raster.cell_size() {
            return (straight.normalize_or_zero(), if here.is_finite() { here } else { straight.length() });
        }
        // Steepest descent, toward the centre of the neighbour cell found when the map was built.
        match NEIGHBOURS_8.get(self.base_descent[(y * w + x) as usize] as usize) {
            Some(&(dx, dy)) => {
                ((self.raster.cell_centre((x + dx) as u32, (y + dy) as u32) - p).normalize_or_zero(), here)
            }
            None => (Vec2::ZERO, here),
        }
    }

    /// Whether [`World::base_signal_at`] is the straight line to the base everywhere (no map
    /// field of distances: a beacon).
    #[inline]
    pub fn base_signal_is_straight(&self) -> bool {
        self.base_distance.is_empty()
    }

    /// The mines that may lie within perception range of `p`.
    #[inline]
    pub fn mines_near(&self, p: Vec2) -> &[u32] {
        self.mine_cells.near(p)
    }

    /// Total material left in the mines.
    pub fn mine_volume_left(&self) -> f64 {
        self.mines.iter().map(|m| m.volume as f64).sum()
    }

    /// Bytes of the static map data (raster, base field, mine index).
    pub fn map_bytes(&self) -> usize {
        self.raster.memory_bytes()
            + self.base_distance.len() * 4
            + self.base_descent.len()
            + self.mine_cells.starts.len() * 4
            + self.mine_cells.mines.len() * 4
    }
}

/// The 8 neighbour offsets, in the order a steepest descent tries them.
const NEIGHBOURS_8: [(i64, i64); 8] = [(-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (1, -1), (-1, 1), (1, 1)];

/// For each cell of the path-length field, which neighbour a steepest descent steps to (see
/// `World::base_descent`); empty when the field is.
fn descent(raster: &Raster, distance: &[f32]) -> Vec<u8> {
    if distance.is_empty() {
        return Vec::new();
    }
    let (w, h) = (raster.width() as i64, raster.height() as i64);
    let mut out = vec![8u8; distance.len()];
    for y in 0..h {
        for x in 0..w {
            let mut best = distance[(y * w + x) as usize];
            for (k, &(dx, dy)) in NEIGHBOURS_8.iter().enumerate() {
                let (nx, ny) = (x + dx, y + dy);
                if nx < 0 || ny < 0 || nx >= w || ny >= h {
                    continue;
                }
                let d = distance[(ny * w + nx) as usize];
                if d < best {
                    best = d;
                    out[(y * w + x) as usize] = k as u8;
                }
            }
        }
    }
    out
}

/// Path lengths from every free cell to the base cell over 8-connected free cells (a diagonal
/// step only between two free side cells), by Dijkstra.
fn wavefront(raster: &Raster, goal: Vec2) -> Vec<f32> {
    #[derive(PartialEq)]
    struct Item(f32, u32);
    impl Eq for Item {}
    impl PartialOrd for Item {
        fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
            Some(self.cmp(o))
        }
    }
    impl Ord for Item {
        fn cmp(&self, o: &Self) -> std::cmp::Ordering {
            o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
        }
    }
    let (w, h) = (raster.width() as i64, raster.height() as i64);
    let s = raster.cell_size();
    let mut dist = vec![f32::INFINITY; (w * h) as usize];
    let (gx, gy) = raster.cell_of(goal);
    if raster.is_blocked(gx, gy) {
        return dist;
    }
    let mut heap = BinaryHeap::new();
    dist[(gy * w + gx) as usize] = 0.0;
    heap.push(Item(0.0, (gy * w + gx) as u32));
    while let Some(Item(d, c)) = heap.pop() {
        if d > dist[c as usize] {
            continue;
        }
        let (x, y) = (c as i64 % w, c as i64 / w);
        for (dx, dy) in NEIGHBOURS_8 {
            let (nx, ny) = (x + dx, y + dy);
            if raster.is_blocked(nx, ny) {
                continue;
            }
            let diagonal = dx != 0 && dy != 0;
            if diagonal && (raster.is_blocked(x + dx, y) || raster.is_blocked(x, y + dy)) {
                continue;
            }
            let nd = d + if diagonal { s * std::f32::consts::SQRT_2 } else { s };
            let n = (ny * w + nx) as usize;
            if nd < dist[n] {
                dist[n] = nd;
                heap.push(Item(nd, n as u32));
            }
        }
    }
    dist
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{MapSpec, extractor};

    #[test]
    fn the_corridor_walls_are_its_border_cells() {
        // The walls drawn as rectangles equal the border cells set one by one (obstacles and
        // their dilated copy), for lengths around a word of bits.
        for (length, width) in [(1, 1), (31, 3), (62, 3), (63, 5), (102, 3)] {
            let built = builtin_raster(&MapSpec::Corridor { length, width }).unwrap().unwrap();
            let mut by_cells = Raster::new(length + 2, width + 2, 1.0).unwrap();
            for y in 0..width + 2 {
                for x in 0..length + 2 {
                    if x == 0 || y == 0 || x == length + 1 || y == width + 1 {
                        by_cells.set_blocked(x, y, true);
                    }
                }
            }
            assert_eq!(built, by_cells, "corridor {length} × {width}");
            assert_eq!(built.blocked_count(), 2 * u64::from(length + 2) + 2 * u64::from(width));
        }
    }

    #[test]
    fn gradient_leads_around_a_wall() {
        let mut s = extractor();
        s.world.map = MapSpec::Ascii {
            rows: vec![
                "..........".into(),
                "....#.....".into(),
                "....#.....".into(),
                "....#.....".into(),
                "..........".into(),
            ],
            cell_size: 1.0,
        };
        s.world.base.position = [8.5, 2.5];
        s.world.mines.clear();
        let raster = builtin_raster(&s.world.map).unwrap().unwrap();
        let w = World::new(&s, raster).unwrap();
        // From the west side of the wall, straight east is blocked: the gradient goes around.
        let (dir, d) = w.base_signal_at(Vec2::new(3.5, 2.5));
        assert!(dir.y.abs() > 0.5, "{dir}");
        assert!(d > 5.0);
    }

    #[test]
    fn base_on_an_obstacle_is_refused() {
        let mut s = extractor();
        s.world.base.position = [44.0, 70.0];
        let raster = builtin_raster(&s.world.map).unwrap().unwrap();
        let e = World::new(&s, raster).unwrap_err().to_string();
        assert_eq!(e, "world.base.position = [44, 70] is not on free space inside the 160×100 map");
    }

    #[test]
    fn walled_off_base_is_refused() {
        let mut s = extractor();
        s.world.map = MapSpec::Ascii { rows: vec!["..#..".into()], cell_size: 1.0 };
        s.world.base.position = [0.5, 0.5];
        s.world.mines =
            vec![crate::scenario::MineSpec { position: [4.5, 0.5], radius: 0.5, volume: 1.0, max_rate: 1.0 }];
        let raster = builtin_raster(&s.world.map).unwrap().unwrap();
        assert_eq!(World::new(&s, raster).unwrap_err().to_string(), "the base is walled off from every mine");
    }
}
