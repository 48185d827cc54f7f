//! [`scenario_for_map`]: a runnable scenario on a loaded map, with the base and the mines at given
//! points or placed automatically on free space reachable from the base, seeded.
//!
//! # How automatic placement works
//!
//! 1. **Room for a robot.** A free cell is *clear* when a robot's disc centred on it touches no
//!    obstacle (the simulator's own test, `Raster::disc_is_free`, with a 1 % margin). Clear cells
//!    joined side by side form *robot regions*: the free space a robot can actually drive through.
//! 2. **The base.** Given, it must lie inside the map on a free cell, and some clear cell must lie
//!    within its radius that a robot reaches from the base's cell without crossing a wall; its
//!    region is the robot region of the nearest such cell. Automatic, it goes in the
//!    largest robot region, on a cell drawn by the seed among the region's roomy cells (those at
//!    least half as far from any obstacle as the region's most open cell).
//! 3. **Distances.** A breadth-first search over the region's clear cells, from the clear cells of
//!    the region within the base radius (reached from the base's cell), gives every cell's path
//!    length from the base.
//! 4. **The mines.** Given, each must lie inside the map on a free cell, and at least one must have
//!    a clear cell of the base's region within its radius, reached from the mine's cell (else the
//!    base is walled off from every mine). Automatic, they are drawn by the seed among the region's cells in the farthest third of
//!    the path lengths from the base (capped at a quarter of the distance a full battery drives, so
//!    that robots can come back), outside the base, at least `max(2 × mine radius, perception
//!    range)` apart; when the region is too small for that, the spacing and then the distance band
//!    are relaxed step by step.
//! 5. **The robots' start.** Explicit start positions, one per robot, on clear cell centres taken in
//!    breadth-first order from the base (nearest first), each at least `2.1 ×` the robot radius from
//!    the others: a compact crowd around the base, inside the base's region. Too few of them is an
//!    error naming how many fit.
//!
//! The same map, scenario, seed and placement always give the same scenario.

use std::collections::HashMap;
use std::fmt;
use std::path::Path;

use altruist_sim::model::Vec2;
use altruist_sim::{BaseSignal, BaseSpec, MapSpec, MineSpec, Raster, Scenario, StartSpec, WorldSpec};
use serde::{Deserialize, Serialize};

use crate::{AsciiMap, CellKind, GridMap, MapFormat};

/// Number of mines placed when none are given (as in the built-in extractor world).
pub const AUTO_MINES: u32 = 3;
/// Robot radius on a map measured in cells (MovingAI, ASCII, images at 1 unit per pixel), in cells:
/// the built-in worlds' 0.45, a robot that passes a corridor one cell wide.
pub const ROBOT_RADIUS_CELLS: f64 = 0.45;
/// Smallest robot radius on a map measured in metres (ROS, images given a resolution), in metres:
/// a small indoor robot (a TurtleBot3 Burger's footprint is about 0.14 × 0.18 m).
pub const ROBOT_RADIUS_MIN_METRES: f64 = 0.18;

/// A point of a map, as a user gives it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Spot {
    /// World coordinates in the map's own frame: for a ROS map the frame its `origin` is given in
    /// (the simulator's frame shifted by `origin`), for the other formats (0, 0) at the map's
    /// lower-left corner, `y` up.
    World([f64; 2]),
    /// A cell: column from the left and row from the top (MovingAI and image pixel order), from 0.
    /// The point is the cell's centre.
    Cell([u32; 2]),
}

impl fmt::Display for Spot {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Spot::World([x, y]) => write!(f, "[{}, {}]", number(*x), number(*y)),
            Spot::Cell([column, row]) => write!(f, "cell [{column}, {row}]"),
        }
    }
}

/// Where the mines go.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum MinePlacement {
    /// `count` mines placed automatically, far from the base in its region.
    Auto {
        /// How many.
        count: u32,
    },
    /// At these points.
    At(Vec<Spot>),
}

/// Whether the robots (and the scenario's other lengths) are scaled to the map.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RobotScale {
    /// Robot radius [`auto_robot_radius`], and every length of the base scenario scaled by the same
    /// factor (see [`scenario_for_map`]).
    #[default]
    Auto,
    /// The base scenario's robots, base and mine radii as they are.
    Keep,
}

/// Where [`scenario_for_map`] puts the base and the mines.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Placement {
    /// The base's centre; `None` places it automatically.
    pub base: Option<Spot>,
    /// The mines.
    pub mines: MinePlacement,
    /// Robot size and the scenario's lengths.
    pub scale: RobotScale,
}

impl Default for Placement {
    /// Everything automatic: base, [`AUTO_MINES`] mines, robots scaled to the map.
    fn default() -> Self {
        Placement { base: None, mines: MinePlacement::Auto { count: AUTO_MINES }, scale: RobotScale::Auto }
    }
}

impl Placement {
    /// The placement an ASCII map's markers give: the base on the first `B` cell (automatic if there
    /// is none), a mine on every `M` cell ([`AUTO_MINES`] automatic ones if there is none). `S`
    /// cells are not used: the start area is always built around the base.
    pub fn from_markers(map: &AsciiMap) -> Placement {
        let base = map.positions_of('B').next().map(|(x, y)| Spot::Cell([x, y]));
        let mines: Vec<Spot> = map.positions_of('M').map(|(x, y)| Spot::Cell([x, y])).collect();
        let mines = if mines.is_empty() { MinePlacement::Auto { count: AUTO_MINES } } else { MinePlacement::At(mines) };
        Placement { base, mines, scale: RobotScale::Auto }
    }
}

/// Why no scenario could be built on a map. Each message is one line naming what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum PlacementError {
    /// The raster was not built from this map.
    #[error("the raster ({raster}) does not match the map ({map}): build it with `to_raster` from the same map")]
    MapMismatch {
        /// The raster's size.
        raster: String,
        /// The map's size.
        map: String,
    },
    /// Every cell is an obstacle.
    #[error("the map has no free cell{}", unknown_note(*.unknown))]
    NoFreeCell {
        /// Unknown cells, which counted as obstacles.
        unknown: usize,
    },
    /// Free cells, but none wide enough for a robot.
    #[error("no free space in the map is wide enough for a robot of radius {}", number(f64::from(*.radius)))]
    NoRoomForARobot {
        /// The robot radius, world units.
        radius: f32,
    },
    /// A given point is not on the map.
    #[error("{what} at {spot} is outside the map ({allowed})")]
    OutsideMap {
        /// `the base`, `mine 2`...
        what: String,
        /// The point as given.
        spot: Spot,
        /// The map's extent.
        allowed: String,
    },
    /// A given point is on an obstacle.
    #[error("{what} at {spot} is on {on} (cell column {column}, row {row} from the top)")]
    OnObstacle {
        /// `the base`, `mine 2`...
        what: String,
        /// The point as given.
        spot: Spot,
        /// `an obstacle` or `unknown space, which counts as an obstacle`.
        on: &'static str,
        /// Column of its cell.
        column: u32,
        /// Row of its cell, from the top.
        row: u32,
    },
    /// A given base with no room for a robot inside it.
    #[error(
        "the base at {spot} has no room for a robot of radius {} within its radius {}",
        number(f64::from(*.radius)),
        number(f64::from(*.base_radius))
    )]
    NoRoomAtBase {
        /// The base as given.
        spot: Spot,
        /// The robot radius.
        radius: f32,
        /// The base radius.
        base_radius: f32,
    },
    /// No given mine can be reached from the base.
    #[error(
        "the base at {base} is walled off from every mine: no free path wide enough for a robot of radius {} leads to any of them",
        number(f64::from(*.radius))
    )]
    WalledOff {
        /// The base, in the map's frame.
        base: Spot,
        /// The robot radius.
        radius: f32,
    },
    /// The base's region cannot hold the robots.
    #[error(
        "no room for {count} robots of radius {}: the free space reachable from the base at {base} holds only {fit}",
        number(f64::from(*.radius))
    )]
    NoRoomForRobots {
        /// Robots asked for.
        count: u32,
        /// Robots that fit.
        fit: usize,
        /// The robot radius.
        radius: f32,
        /// The base, in the map's frame.
        base: Spot,
    },
    /// The base's region has no room for the mines asked for.
    #[error(
        "room for only {placed} of {count} mines: the free space reachable from the base at {base} has no more cells outside the base"
    )]
    NoRoomForMines {
        /// Mines asked for.
        count: u32,
        /// Mines placed.
        placed: usize,
        /// The base, in the map's frame.
        base: Spot,
    },
    /// The base scenario, or the scenario built from it, does not validate.
    #[error("the scenario for the map is invalid: {0}")]
    Invalid(String),
}

fn unknown_note(unknown: usize) -> String {
    if unknown == 0 {
        String::new()
    } else {
        format!(" (its {unknown} unknown cells count as obstacles; let unknown cells be free to use them)")
    }
}

/// `x` with at most 4 decimals and no trailing zeros, for messages.
pub(crate) fn number(x: f64) -> String {
    if !x.is_finite() {
        return x.to_string();
    }
    let text = format!("{x:.4}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" { "0".to_owned() } else { text.to_owned() }
}

/// Whether the map's unit is the metre: ROS maps, and plain images given a resolution other than 1.
pub fn is_metric(map: &GridMap) -> bool {
    match map.source {
        MapFormat::Ros => true,
        MapFormat::Image => map.resolution != 1.0,
        _ => false,
    }
}

/// The robot radius [`RobotScale::Auto`] uses on `map`, in world units: [`ROBOT_RADIUS_CELLS`]
/// cells, and on a metric map ([`is_metric`]) at least [`ROBOT_RADIUS_MIN_METRES`] metres.
///
/// Why: on a map in cells a robot a little under a cell wide matches the built-in worlds and passes
/// the one-cell doors of the MovingAI rooms; on a fine metric map (ROS maps are typically 0.05 m per
/// cell) 0.45 cells would be a 2 cm robot, so the size of a small real robot is used instead, and on
/// a coarse one the robot still fills most of a cell, as the map cannot show anything narrower.
pub fn auto_robot_radius(map: &GridMap) -> f32 {
    let cells = ROBOT_RADIUS_CELLS * map.resolution;
    let radius = if is_metric(map) { cells.max(ROBOT_RADIUS_MIN_METRES) } else { cells };
    radius as f32
}

/// A SplitMix64 generator: the placement's own, so that it never changes with a dependency.
struct SplitMix(u64);

impl SplitMix {
    fn new(seed: u64) -> Self {
        SplitMix(seed ^ 0x6d61_7073_706c_6163) // "mapsplac"
    }

    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (`n > 0`), by multiply-shift.
    fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.next()) * n as u128) >> 64) as usize
    }

    fn pick<T: Copy>(&mut self, items: &[T]) -> Option<T> {
        if items.is_empty() { None } else { items.get(self.below(items.len())).copied() }
    }
}

const NONE: u32 = u32::MAX;

fn get<T: Copy>(values: &[T], index: usize, default: T) -> T {
    values.get(index).copied().unwrap_or(default)
}

fn set<T>(values: &mut [T], index: usize, value: T) {
    if let Some(slot) = values.get_mut(index) {
        *slot = value;
    }
}

/// The free space of a raster as robots of one radius see it. Cells are indexed `y * width + x`,
/// `y` from the bottom (the raster's order).
pub(crate) struct FreeSpace<'a> {
    raster: &'a Raster,
    width: usize,
    height: usize,
    /// Free cells.
    free: Vec<bool>,
    /// Chebyshev distance in cells to the nearest obstacle cell or the outside (0 on obstacles).
    room: Vec<u32>,
    /// Free cells where a robot's disc fits.
    clear: Vec<bool>,
    /// Robot region of each clear cell, `NONE` elsewhere.
    region: Vec<u32>,
    /// Cells per robot region.
    sizes: Vec<usize>,
}

impl<'a> FreeSpace<'a> {
    pub(crate) fn new(raster: &'a Raster, radius: f32) -> Self {
        let (width, height) = (raster.width() as usize, raster.height() as usize);
        let cells = width * height;
        let mut free = vec![false; cells];
        for y in 0..height {
            for x in 0..width {
                set(&mut free, y * width + x, !raster.is_blocked(x as i64, y as i64));
            }
        }
        let room = chebyshev_room(&free, width, height);
        let size = raster.cell_size();
        let margin = radius * 1.01;
        let mut clear = vec![false; cells];
        for y in 0..height {
            for x in 0..width {
                let i = y * width + x;
                let d = get(&room, i, 0);
                // The nearest obstacle cell is `d` cells away in the Chebyshev sense, so at least
                // `(d - 0.5)` cell sides from this centre: no need to ask the raster.
                let fits = d > 0
                    && ((d as f32 - 0.5) * size >= margin
                        || raster.disc_is_free(raster.cell_centre(x as u32, y as u32), margin));
                set(&mut clear, i, fits);
            }
        }
        let (region, sizes) = regions(&clear, width, height);
        FreeSpace { raster, width, height, free, room, clear, region, sizes }
    }

    fn free_count(&self) -> usize {
        self.free.iter().filter(|&&f| f).count()
    }

    /// (cells in the largest robot region, number of robot regions).
    pub(crate) fn region_summary(&self) -> (usize, usize) {
        (self.sizes.iter().copied().max().unwrap_or(0), self.sizes.len())
    }

    fn centre(&self, i: usize) -> Vec2 {
        let (x, y) = (i % self.width.max(1), i / self.width.max(1));
        self.raster.cell_centre(x as u32, y as u32)
    }

    /// The clear cells a robot reaches from `p` without leaving the disc (`p`, `radius`): a
    /// side-connected search over the free cells whose centre is in the disc, from the cell of `p`
    /// (which must be free), nearest first. Walls inside the disc are respected.
    fn clear_near(&self, p: Vec2, radius: f32) -> Vec<usize> {
        let (cx, cy) = self.raster.cell_of(p);
        if cx < 0 || cy < 0 || cx >= self.width as i64 || cy >= self.height as i64 {
            return Vec::new();
        }
        let start = cy as usize * self.width + cx as usize;
        if !get(&self.free, start, false) {
            return Vec::new();
        }
        let mut seen: HashMap<usize, ()> = HashMap::from([(start, ())]);
        let mut queue = vec![start];
        let mut next = 0;
        while let Some(&i) = queue.get(next) {
            next += 1;
            for j in neighbours(i, self.width, self.height).into_iter().flatten() {
                if get(&self.free, j, false) && !seen.contains_key(&j) && self.centre(j).distance(p) <= radius {
                    seen.insert(j, ());
                    queue.push(j);
                }
            }
        }
        queue.retain(|&i| get(&self.clear, i, false));
        queue.sort_by(|&a, &b| self.centre(a).distance(p).total_cmp(&self.centre(b).distance(p)).then(a.cmp(&b)));
        queue
    }

    /// Breadth-first path lengths (in cells, side steps) over the clear cells of `region` from
    /// `sources`, and the cells in the order they were reached.
    fn distances(&self, sources: &[usize], region: u32) -> (Vec<u32>, Vec<usize>) {
        let mut distance = vec![NONE; self.width * self.height];
        let mut order = Vec::new();
        for &i in sources {
            if get(&self.region, i, NONE) == region && get(&distance, i, 0) == NONE {
                set(&mut distance, i, 0);
                order.push(i);
            }
        }
        let mut next = 0;
        while let Some(&i) = order.get(next) {
            next += 1;
            let d = get(&distance, i, 0);
            for j in neighbours(i, self.width, self.height).into_iter().flatten() {
                if get(&self.region, j, NONE) == region && get(&distance, j, 0) == NONE {
                    set(&mut distance, j, d + 1);
                    order.push(j);
                }
            }
        }
        (distance, order)
    }
}

/// The four side neighbours of cell `i` inside a `width × height` grid.
fn neighbours(i: usize, width: usize, height: usize) -> [Option<usize>; 4] {
    let (x, y) = (i % width.max(1), i / width.max(1));
    [
        (x > 0).then(|| i - 1),
        (x + 1 < width).then(|| i + 1),
        (y > 0).then(|| i - width),
        (y + 1 < height).then(|| i + width),
    ]
}

/// Chebyshev distance of every free cell to the nearest obstacle cell or to the outside of the
/// grid (which counts as obstacle), by the two-pass chamfer transform with unit 8-neighbour steps
/// (exact for this metric). Obstacles get 0.
fn chebyshev_room(free: &[bool], width: usize, height: usize) -> Vec<u32> {
    let mut room = vec![0u32; width * height];
    for y in 0..height {
        for x in 0..width {
            let i = y * width + x;
            if get(free, i, false) {
                let border = (x + 1).min(y + 1).min(width - x).min(height - y);
                set(&mut room, i, u32::try_from(border).unwrap_or(u32::MAX));
            }
        }
    }
    let mut relax = |x: usize, y: usize, steps: &[(i64, i64)]| {
        let i = y * width + x;
        let mut best = get(&room, i, 0);
        if best == 0 {
            return;
        }
        for &(dx, dy) in steps {
            let (nx, ny) = (x as i64 + dx, y as i64 + dy);
            if nx >= 0 && ny >= 0 && (nx as usize) < width && (ny as usize) < height {
                best = best.min(get(&room, ny as usize * width + nx as usize, 0).saturating_add(1));
            }
        }
        set(&mut room, i, best);
    };
    for y in 0..height {
        for x in 0..width {
            relax(x, y, &[(-1, 0), (-1, -1), (0, -1), (1, -1)]);
        }
    }
    for y in (0..height).rev() {
        for x in (0..width).rev() {
            relax(x, y, &[(1, 0), (1, 1), (0, 1), (-1, 1)]);
        }
    }
    room
}

/// Side-connected components of the `clear` cells: each cell's component (`NONE` if not clear)
/// and the components' sizes.
fn regions(clear: &[bool], width: usize, height: usize) -> (Vec<u32>, Vec<usize>) {
    let mut region = vec![NONE; width * height];
    let mut sizes = Vec::new();
    let mut stack = Vec::new();
    for start in 0..width * height {
        if !get(clear, start, false) || get(&region, start, 0) != NONE {
            continue;
        }
        let id = u32::try_from(sizes.len()).unwrap_or(NONE - 1);
        set(&mut region, start, id);
        stack.push(start);
        let mut size = 0;
        while let Some(i) = stack.pop() {
            size += 1;
            for j in neighbours(i, width, height).into_iter().flatten() {
                if get(clear, j, false) && get(&region, j, 0) == NONE {
                    set(&mut region, j, id);
                    stack.push(j);
                }
            }
        }
        sizes.push(size);
    }
    (region, sizes)
}

/// A scenario that runs on `map`: `base` with its world replaced by one built on the map.
///
/// * `map_file` becomes `world.map = { kind = "file", file = map_file }` (write it relative to where
///   the scenario will be saved); `raster` is the map as [`crate::to_raster`] built it (its unknown
///   cells already decided).
/// * The base, the mines and the robots' start are placed as [`Placement`] says (see the module
///   documentation for the automatic rules), seeded by `seed`: the same inputs always give the same
///   scenario. `seed` is only the placement's; the run's seed stays `base.seed`.
/// * With [`RobotScale::Auto`] the robot radius becomes [`auto_robot_radius`] and every length of
///   `base` is multiplied by the same factor `k = radius / base.robots.radius`: the robots' speed,
///   perception and signal ranges, the base and mine radii, the model's `k_altruism` (eq. 1's
///   `k·|I|/‖AB‖` must stay dimensionless), `min_signal_distance` and `obstacle_safety_distance`;
///   `energy_per_distance` is divided by `k`. The run then looks the same in robot lengths on any
///   map; times (steps) and volumes are unchanged. On a map in cells with the default robots,
///   `k = 1`.
/// * Mines take their volume and rate from `base`'s first mine (40 and 0.2 if it has none) and a
///   radius of at least the robot radius. The base signal is the gradient, which follows the free
///   space around obstacles.
/// * The robots get explicit start positions, one per robot ([`StartSpec::positions`]), so the
///   scenario's robot count must be final: `base.robots.count` robots are placed.
///
/// Positions in the returned scenario are in the simulator's frame, (0, 0) at the map's lower-left
/// corner: a ROS map's `origin` is subtracted from [`Spot::World`] points.
pub fn scenario_for_map(
    base: &Scenario,
    map_file: &str,
    map: &GridMap,
    raster: &Raster,
    seed: u64,
    placement: &Placement,
) -> Result<Scenario, PlacementError> {
    base.validate().map_err(|err| PlacementError::Invalid(err.to_string()))?;
    if (raster.width(), raster.height()) != (map.width, map.height) {
        return Err(PlacementError::MapMismatch {
            raster: format!("{} x {} cells", raster.width(), raster.height()),
            map: format!("{} x {} cells", map.width, map.height),
        });
    }
    let mut scenario = base.clone();
    let k = match placement.scale {
        RobotScale::Auto => auto_robot_radius(map) / base.robots.radius,
        RobotScale::Keep => 1.0,
    };
    if placement.scale == RobotScale::Auto {
        scale_lengths(&mut scenario, k);
        scenario.robots.radius = auto_robot_radius(map);
    }
    let radius = scenario.robots.radius;
    let space = FreeSpace::new(raster, radius);
    if space.free_count() == 0 {
        return Err(PlacementError::NoFreeCell { unknown: map.stats().unknown });
    }
    if space.sizes.is_empty() {
        return Err(PlacementError::NoRoomForARobot { radius });
    }
    let frame = Frame { map, raster };
    let mut rng = SplitMix::new(seed);
    let base_radius = scenario.world.base.radius;
    let template = scenario.world.mines.first().copied().unwrap_or(MineSpec {
        position: [0.0, 0.0],
        radius: 2.0 * k,
        volume: 40.0,
        max_rate: 0.2,
    });
    let mine_radius = template.radius.max(radius);

    // The base and its region.
    let (base_position, region) = match placement.base {
        Some(spot) => {
            let p = frame.locate(spot, "the base")?;
            // The region of the nearest clear cell the base reaches.
            let region = space.clear_near(p, base_radius).first().map(|&i| get(&space.region, i, NONE));
            let Some(region) = region else {
                return Err(PlacementError::NoRoomAtBase { spot, radius, base_radius });
            };
            (p, region)
        }
        None => {
            let region = (0..space.sizes.len())
                .max_by_key(|&r| (get(&space.sizes, r, 0), std::cmp::Reverse(r)))
                .and_then(|r| u32::try_from(r).ok())
                .unwrap_or(0);
            let cells: Vec<usize> =
                (0..space.region.len()).filter(|&i| get(&space.region, i, NONE) == region).collect();
            let most_room = cells.iter().map(|&i| get(&space.room, i, 0)).max().unwrap_or(1);
            let roomy: Vec<usize> =
                cells.iter().copied().filter(|&i| 2 * get(&space.room, i, 0) >= most_room).collect();
            let cell = rng.pick(&roomy).or_else(|| cells.first().copied()).unwrap_or(0);
            (space.centre(cell), region)
        }
    };
    let base_spot = frame.spot_of(base_position);
    let mut sources = space.clear_near(base_position, base_radius);
    sources.retain(|&i| get(&space.region, i, NONE) == region);
    let (distance, order) = space.distances(&sources, region);

    // The mines.
    let mine = |position: Vec2| MineSpec { position: position.to_array(), radius: mine_radius, ..template };
    let mines: Vec<MineSpec> = match &placement.mines {
        MinePlacement::At(spots) => {
            let mut mines = Vec::with_capacity(spots.len());
            let mut reachable = false;
            for (k, &spot) in spots.iter().enumerate() {
                let p = frame.locate(spot, &format!("mine {}", k + 1))?;
                reachable |= space.clear_near(p, mine_radius).iter().any(|&i| get(&distance, i, NONE) != NONE);
                mines.push(mine(p));
            }
            if !mines.is_empty() && !reachable {
                return Err(PlacementError::WalledOff { base: base_spot, radius });
            }
            mines
        }
        MinePlacement::Auto { count } => {
            let cells = auto_mines(&space, &distance, &order, &scenario, base_position, mine_radius, *count, &mut rng);
            if cells.len() < *count as usize {
                return Err(PlacementError::NoRoomForMines { count: *count, placed: cells.len(), base: base_spot });
            }
            cells.into_iter().map(|i| mine(space.centre(i))).collect()
        }
    };

    // The robots' start.
    let count = scenario.robots.count;
    let positions = start_positions(&space, &order, radius, count as usize);
    if positions.len() < count as usize {
        return Err(PlacementError::NoRoomForRobots { count, fit: positions.len(), radius, base: base_spot });
    }
    let start_radius =
        positions.iter().map(|&p| p.distance(base_position)).fold(0.0f32, f32::max) + radius.max(raster.cell_size());

    let stem =
        Path::new(map_file).file_stem().map_or_else(|| map_file.to_owned(), |s| s.to_string_lossy().into_owned());
    scenario.name = format!("map:{stem}");
    scenario.description = format!(
        "{} cells of {} {} on the map {map_file}; base and mines placed {} (placement seed {seed})",
        format_args!("{} x {}", map.width, map.height),
        number(map.resolution),
        if is_metric(map) { "m" } else { "unit" },
        if placement.base.is_none() && matches!(placement.mines, MinePlacement::Auto { .. }) {
            "automatically"
        } else {
            "as given"
        },
    );
    scenario.world = WorldSpec {
        map: MapSpec::File { file: map_file.to_owned() },
        base_signal: BaseSignal::Gradient,
        base: BaseSpec { position: base_position.to_array(), radius: base_radius },
        mines,
        start: StartSpec {
            position: base_position.to_array(),
            radius: start_radius,
            positions: positions.iter().map(|p| p.to_array()).collect(),
        },
        physics: scenario.world.physics,
        pixel_speed: scenario.world.pixel_speed,
        pixel_moves: scenario.world.pixel_moves,
    };
    scenario.validate().map_err(|err| PlacementError::Invalid(err.to_string()))?;
    Ok(scenario)
}

/// Multiplies every length of `scenario` by `k` (see [`scenario_for_map`]).
fn scale_lengths(scenario: &mut Scenario, k: f32) {
    let robots = &mut scenario.robots;
    robots.radius *= k;
    robots.speed *= k;
    robots.perception_range *= k;
    robots.signal_range *= k;
    robots.energy_per_distance /= k;
    let model = &mut scenario.model;
    model.k_altruism *= k;
    model.min_signal_distance *= k;
    model.obstacle_safety_distance *= k;
    let world = &mut scenario.world;
    world.base.radius *= k;
    world.start.radius *= k;
    for mine in &mut world.mines {
        mine.radius *= k;
    }
}

/// The automatic mines' cells (see the module documentation), fewer than `count` if the region
/// has no room for them.
#[allow(clippy::too_many_arguments)]
fn auto_mines(
    space: &FreeSpace<'_>,
    distance: &[u32],
    order: &[usize],
    scenario: &Scenario,
    base: Vec2,
    mine_radius: f32,
    count: u32,
    rng: &mut SplitMix,
) -> Vec<usize> {
    let robots = &scenario.robots;
    let cell = space.raster.cell_size();
    let farthest = order.last().map_or(0, |&i| get(distance, i, 0));
    // A full battery drives `energy_max / (energy per unit of distance, moving and per step)`.
    let per_distance = robots.energy_per_distance + robots.energy_per_step / robots.speed;
    let limit = if per_distance > 0.0 {
        let cells = 0.25 * robots.energy_max / per_distance / cell;
        if cells.is_finite() { cells.max(1.0) as u32 } else { u32::MAX }
    } else {
        u32::MAX
    };
    let far = farthest.min(limit);
    let spacing = (2.0 * mine_radius).max(robots.perception_range);
    let outside_base = scenario.world.base.radius + mine_radius;
    let mut chosen: Vec<usize> = Vec::new();
    for _ in 0..count {
        let mut pick = None;
        'search: for band in [2.0 / 3.0, 1.0 / 3.0, 0.0] {
            let low = (f64::from(far) * band).ceil() as u32;
            for gap in [spacing, spacing / 2.0, spacing / 4.0, 0.0] {
                let candidates: Vec<usize> = order
                    .iter()
                    .copied()
                    .filter(|&i| {
                        let d = get(distance, i, NONE);
                        let p = space.centre(i);
                        (low..=far).contains(&d)
                            && p.distance(base) > outside_base
                            && !chosen.contains(&i)
                            && chosen.iter().all(|&j| space.centre(j).distance(p) >= gap)
                    })
                    .collect();
                if let Some(i) = rng.pick(&candidates) {
                    pick = Some(i);
                    break 'search;
                }
            }
        }
        match pick {
            Some(i) => chosen.push(i),
            None => break,
        }
    }
    chosen
}

/// Up to `count` robot positions on clear cell centres in `order`, `2.1 ×` the radius apart.
fn start_positions(space: &FreeSpace<'_>, order: &[usize], radius: f32, count: usize) -> Vec<Vec2> {
    let spacing = 2.1 * radius;
    let mut buckets: HashMap<(i64, i64), Vec<Vec2>> = HashMap::new();
    let bucket = |p: Vec2| ((p.x / spacing).floor() as i64, (p.y / spacing).floor() as i64);
    let mut placed = Vec::with_capacity(count);
    for &i in order {
        if placed.len() == count {
            break;
        }
        let p = space.centre(i);
        if !space.raster.disc_is_free(p, radius) {
            continue;
        }
        let (bx, by) = bucket(p);
        let crowded = (bx - 1..=bx + 1).any(|x| {
            (by - 1..=by + 1).any(|y| buckets.get(&(x, y)).is_some_and(|ps| ps.iter().any(|q| q.distance(p) < spacing)))
        });
        if !crowded {
            buckets.entry((bx, by)).or_default().push(p);
            placed.push(p);
        }
    }
    placed
}

/// The map's frames: the user's points (map frame, cells from the top) and the simulator's.
struct Frame<'a> {
    map: &'a GridMap,
    raster: &'a Raster,
}

impl Frame<'_> {
    /// The simulator point of `spot`, checked to be inside the map on a free cell.
    fn locate(&self, spot: Spot, what: &str) -> Result<Vec2, PlacementError> {
        let (width, height) = (self.raster.width(), self.raster.height());
        let size = self.raster.world_size();
        let [ox, oy] = self.map.origin;
        let outside = |allowed: String| PlacementError::OutsideMap { what: what.to_owned(), spot, allowed };
        let p = match spot {
            Spot::World([x, y]) => Vec2::new((x - ox) as f32, (y - oy) as f32),
            Spot::Cell([column, row]) => {
                if column >= width || row >= height {
                    return Err(outside(format!(
                        "columns 0 to {}, rows 0 to {} from the top",
                        width.saturating_sub(1),
                        height.saturating_sub(1)
                    )));
                }
                self.raster.cell_centre(column, height - 1 - row)
            }
        };
        if !(p.is_finite() && p.x >= 0.0 && p.y >= 0.0 && p.x < size.x && p.y < size.y) {
            return Err(outside(format!(
                "x from {} to {}, y from {} to {}",
                number(ox),
                number(ox + f64::from(size.x)),
                number(oy),
                number(oy + f64::from(size.y))
            )));
        }
        let (x, y) = self.raster.cell_of(p);
        if self.raster.is_blocked(x, y) {
            let (column, row) = (x.clamp(0, i64::from(width) - 1) as u32, (i64::from(height) - 1 - y).max(0) as u32);
            let on = if self.map.get(column, row) == CellKind::Unknown {
                "unknown space, which counts as an obstacle"
            } else {
                "an obstacle"
            };
            return Err(PlacementError::OnObstacle { what: what.to_owned(), spot, on, column, row });
        }
        Ok(p)
    }

    /// A simulator point in the map's frame, for messages.
    fn spot_of(&self, p: Vec2) -> Spot {
        Spot::World([f64::from(p.x) + self.map.origin[0], f64::from(p.y) + self.map.origin[1]])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{UnknownCells, parse_ascii, to_raster};

    fn ascii(text: &str) -> (GridMap, Raster) {
        let map = parse_ascii(text).unwrap().grid;
        let raster = to_raster(&map, UnknownCells::Obstacle).unwrap();
        (map, raster)
    }

    fn small_robots(count: u32) -> Scenario {
        let mut s = Scenario::builtin("extractor").unwrap();
        s.robots.count = count;
        s
    }

    #[test]
    fn chebyshev_room_counts_the_border_as_obstacle() {
        let free = vec![true; 5 * 3];
        let room = chebyshev_room(&free, 5, 3);
        assert_eq!(room, vec![1, 1, 1, 1, 1, 1, 2, 2, 2, 1, 1, 1, 1, 1, 1]);
        let mut free = vec![true; 5 * 5];
        free[0] = false;
        let room = chebyshev_room(&free, 5, 5);
        assert_eq!(room[12], 2, "centre of a 5x5 grid, 2 from the obstacle at (0, 0)");
        assert_eq!(room[18], 2, "(3, 3): 2 from the border");
        assert_eq!(room[6], 1, "next to the obstacle corner");
    }

    #[test]
    fn automatic_placement_on_an_open_room() {
        let (map, raster) = ascii(&format!("{}\n", ".".repeat(40)).repeat(30));
        let s = scenario_for_map(&small_robots(10), "room.map", &map, &raster, 7, &Placement::default()).unwrap();
        assert_eq!(s.world.map, MapSpec::File { file: "room.map".into() });
        assert_eq!(s.world.mines.len(), 3);
        assert_eq!(s.world.start.positions.len(), 10);
        assert_eq!(s.robots.radius, 0.45);
        for m in &s.world.mines {
            let d = Vec2::from(m.position).distance(Vec2::from(s.world.base.position));
            assert!(d > s.world.base.radius + m.radius, "{d}");
        }
        let again = scenario_for_map(&small_robots(10), "room.map", &map, &raster, 7, &Placement::default()).unwrap();
        assert_eq!(again, s);
    }

    #[test]
    fn given_points_are_checked() {
        let (map, raster) = ascii("#####\n#...#\n#.#.#\n#####\n");
        let at = |base: Spot| Placement { base: Some(base), ..Placement::default() };
        let err = |p: &Placement| scenario_for_map(&small_robots(1), "m", &map, &raster, 1, p).unwrap_err().to_string();
        assert_eq!(
            err(&at(Spot::Cell([2, 2]))),
            "the base at cell [2, 2] is on an obstacle (cell column 2, row 2 from the top)"
        );
        assert_eq!(
            err(&at(Spot::Cell([5, 0]))),
            "the base at cell [5, 0] is outside the map (columns 0 to 4, rows 0 to 3 from the top)"
        );
        assert_eq!(
            err(&at(Spot::World([-0.5, 1.0]))),
            "the base at [-0.5, 1] is outside the map (x from 0 to 5, y from 0 to 4)"
        );
    }
}
