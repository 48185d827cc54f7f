//! Scenarios: the complete, serialisable description of a run (map, base, mines, robots, model
//! parameters, features, seed and horizon), and the built-in ones.

pub mod capacity;
pub mod explain;
pub(crate) mod map_size;
pub mod network;
pub mod orca;
pub mod overrides;
pub(crate) mod placement;
pub(crate) mod robot_kind;
pub mod text;
pub mod world;

use altruist_model::{ExtractorParams, Features, ModelParams, ParamError, params::check_range};
use glam::Vec2;
use serde::{Deserialize, Serialize};

/// The robots' bodies, sensors, energy and container (§4.1; values not given by the paper).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RobotParams {
    /// Number of robots `N`. (default: 50)
    pub count: u32,
    /// Radius of a robot's disc, world units. (default: 0.45)
    pub radius: f32,
    /// Largest displacement in one step, world units. (default: 0.5)
    pub speed: f32,
    /// Range within which a robot scans mines and the base ("a short bounded distance", §4.1). (default: 5.0)
    pub perception_range: f32,
    /// Range of the broadcast `I` signal (§2.1, "within a bounded distance"). (default: 8.0)
    pub signal_range: f32,
    /// `E_max`, the energy a full battery holds. (default: 800.0)
    pub energy_max: f32,
    /// Energy spent every step, moving or not. (default: 0.1)
    pub energy_per_step: f32,
    /// Energy spent per world unit travelled. (default: 0.5)
    pub energy_per_distance: f32,
    /// Energy gained per step of recharging at the base. (default: 20.0)
    pub recharge_rate: f32,
    /// `V_max`, the container's volume. (default: 1.0)
    pub load_max: f32,
    /// `r`, the robot's extraction rate, volume per step. (default: 0.05)
    pub extraction_rate: f32,
    /// Volume unloaded per step at the base. (default: 0.25)
    pub unload_rate: f32,
    /// What an exploring robot does when a step would take it into a wall (reading, see MODEL.md).
    /// (default: "reflect")
    pub wall_reaction: WallReaction,
    /// What an exploring robot does after another robot blocked its move (reading, see MODEL.md).
    /// (default: "keep")
    pub robot_reaction: RobotReaction,
    /// Which robots: `random`, `sliding`, `altruism-goal`, `repulsion` (§4.2's types, which set
    /// `[features]`) or `orca` (ORCA robots, not in the paper); absent, the paper's robots with
    /// `[features]` as given (see [`crate::RobotKind`]). (default: absent)
    #[serde(rename = "type", skip_serializing_if = "Option::is_none")]
    pub robot_type: Option<crate::RobotKind>,
}

impl Default for RobotParams {
    fn default() -> Self {
        RobotParams {
            count: 50,
            radius: 0.45,
            speed: 0.5,
            perception_range: 5.0,
            signal_range: 8.0,
            energy_max: 800.0,
            energy_per_step: 0.1,
            energy_per_distance: 0.5,
            recharge_rate: 20.0,
            load_max: 1.0,
            extraction_rate: 0.05,
            unload_rate: 0.25,
            wall_reaction: WallReaction::Reflect,
            robot_reaction: RobotReaction::Keep,
            robot_type: None,
        }
    }
}

/// What an exploring robot does when another robot blocked its move (`robots.robot_reaction`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RobotReaction {
    /// Keep the heading: the hindered robot's remedy is its signal (§2.3), the random walk turns it.
    Keep,
    /// Draw a new, uniformly random heading.
    NewHeading,
}

/// What an exploring robot does when its step is cut short by a wall.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum WallReaction {
    /// Draw a new, uniformly random heading.
    NewHeading,
    /// Reflect the heading on the wall, like a billiard ball.
    Reflect,
    /// Keep the heading: the random walk alone turns it away.
    Keep,
}

/// How the base's localisation signal tells a robot where the base is (§4.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BaseSignal {
    /// A wave spread from the base through free space: robots follow its gradient around
    /// obstacles, and its value is the path length home.
    Gradient,
    /// A beacon: the straight-line direction and distance to the base.
    Beacon,
}

/// The map of a scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum MapSpec {
    /// The built-in extractor world of Fig. 5: an open field with dark obstacles, `tiles_x × tiles_y`
    /// copies of a 160×100-cell tile.
    Extractor {
        /// Copies of the tile along x. (default: 1)
        #[serde(default = "one")]
        tiles_x: u32,
        /// Copies of the tile along y. (default: 1)
        #[serde(default = "one")]
        tiles_y: u32,
    },
    /// A long narrow corridor (Fig. 6): `length × width` free cells inside a wall one cell thick.
    Corridor {
        /// Free length in cells.
        length: u32,
        /// Free width in cells.
        width: u32,
    },
    /// Rows of `.` (free) and `#` (obstacle), the first row at the top.
    Ascii {
        /// The rows.
        rows: Vec<String>,
        /// Side of a cell in world units. (default: 1.0)
        #[serde(default = "unit")]
        cell_size: f32,
    },
    /// A map file (ROS map_server YAML, MovingAI `.map`, PNG or PGM), loaded by `altruist-maps`.
    File {
        /// Path of the file, relative to the scenario file.
        file: String,
    },
}

fn one() -> u32 {
    1
}
fn unit() -> f32 {
    1.0
}

/// The base: a disc where robots unload and recharge.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseSpec {
    /// Centre, world units.
    pub position: [f32; 2],
    /// Radius, world units.
    pub radius: f32,
}

/// A mine: a disc of raw material of limited volume and limited total extraction rate (§4.1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MineSpec {
    /// Centre, world units.
    pub position: [f32; 2],
    /// Radius, world units: a robot whose centre is inside is at the mine.
    pub radius: f32,
    /// Initial volume of material.
    pub volume: f32,
    /// Largest total extraction per step, shared by the robots loading there.
    pub max_rate: f32,
}

/// Where the robots start: a disc, filled at random on free space without overlaps, or the
/// given positions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartSpec {
    /// Centre, world units.
    pub position: [f32; 2],
    /// Radius, world units.
    pub radius: f32,
    /// Explicit start positions, one per robot (the disc is then ignored). (default: [])
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub positions: Vec<[f32; 2]>,
}

/// The world: map, base, mines and the start area.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldSpec {
    /// The map.
    pub map: MapSpec,
    /// How the base signal works. (default: "gradient")
    #[serde(default = "gradient")]
    pub base_signal: BaseSignal,
    /// The base.
    pub base: BaseSpec,
    /// The mines.
    #[serde(default)]
    pub mines: Vec<MineSpec>,
    /// The start area.
    pub start: StartSpec,
    /// How moves are executed. (default: "continuous")
    #[serde(default)]
    pub physics: PhysicsKind,
    /// On the pixel world, how a displacement shorter than a cell becomes a move (reading, see
    /// MODEL.md, "Pixel world"). (default: "probabilistic")
    #[serde(default)]
    pub pixel_speed: PixelSpeed,
    /// On the pixel world, which cells a robot may enter in a step (reading, see MODEL.md, "Pixel
    /// world"). (default: "synchronous")
    #[serde(default)]
    pub pixel_moves: PixelMoves,
}

/// How a robot of the pixel world turns its displacement (`V` clipped to 1, times
/// `robots.speed`) into a move of one cell or none.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PixelSpeed {
    /// Every non-zero displacement moves the robot one cell, to the neighbour in its direction,
    /// whatever its size.
    WholeCell,
    /// The robot moves one cell in its direction with probability `min(1, |d| / cell side)`,
    /// drawn from the robot's seeded generator, else stays: the mean speed is `|d|` per step, so
    /// that the size of line 9's `V` sets the speed ("plotted with its velocity vector", Fig. 5).
    #[default]
    Probabilistic,
}

/// Which cells a robot of the pixel world may enter in a step (`world.pixel_moves`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PixelMoves {
    /// Every robot decides from the state at `t − 1`: a cell occupied at `t − 1` blocks, so the
    /// robot behind a robot that moves away waits one iteration and is hindered (§2.3's chain).
    #[default]
    Synchronous,
    /// A robot may enter a cell that its occupant leaves in the same iteration: a line of robots
    /// advances as one (a swap or a cycle does not move).
    Chain,
}

/// How moves are executed (`crates/sim/src/physics/`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PhysicsKind {
    /// Robots are discs in continuous space that never overlap each other or an obstacle; moves
    /// are resolved in rounds with seeded priorities.
    #[default]
    Continuous,
    /// A wrap-around (toroidal) world over the map's extent; robots are points that never block
    /// each other (flocking workloads). Obstacles of the map still stop a move; the sliding of
    /// line 8 does not wrap (it sees the map's edge as a wall), so use it on open maps with
    /// `features.sliding = false`.
    Periodic,
    /// The paper's pixel world (Fig. 5: "1 robot = 1 pixel"): a robot occupies one map cell, at
    /// most one robot a cell, and a step moves it to one of its 8 neighbour cells or leaves it
    /// where it is (`world.pixel_speed`); conflicts for a cell go to the seeded priorities.
    Pixel,
}

fn gradient() -> BaseSignal {
    BaseSignal::Gradient
}

/// How the simulator resolves a step (not part of the paper's model).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StepParams {
    /// Rounds of move resolution per step: a robot blocked in one round retries in the next
    /// against the positions accepted so far. (default: 3)
    pub move_rounds: u32,
    /// A robot whose displacement is below this fraction of `speed` "cannot move" (§4.1). (default: 0.05)
    pub still_fraction: f32,
}

impl Default for StepParams {
    fn default() -> Self {
        StepParams { move_rounds: 3, still_fraction: 0.05 }
    }
}

/// A complete scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Format version of scenario files. (default: 1)
    #[serde(default = "one")]
    pub version: u32,
    /// Name, as listed by `altruist scenario list`.
    pub name: String,
    /// A line saying what it shows.
    #[serde(default)]
    pub description: String,
    /// Seed of the run's generators. (default: 1)
    #[serde(default = "one_u64")]
    pub seed: u64,
    /// Horizon in steps. (default: 2000)
    #[serde(default = "default_steps")]
    pub steps: u64,
    /// The model's gains (§2–§4).
    #[serde(default)]
    pub model: ModelParams,
    /// Which mechanisms are on.
    #[serde(default)]
    pub features: Features,
    /// The extractor behaviours' intensities.
    #[serde(default)]
    pub extractor: ExtractorParams,
    /// The robots.
    #[serde(default)]
    pub robots: RobotParams,
    /// The world.
    pub world: WorldSpec,
    /// Step resolution.
    #[serde(default)]
    pub step: StepParams,
    /// The `orca` robot type's collision avoidance (not in the paper; RVO2's defaults).
    #[serde(default)]
    pub orca: crate::scenario::orca::OrcaParams,
    /// The network the signals travel over (not in the paper; its ideal one by default, and then
    /// left out of a written scenario).
    #[serde(default, skip_serializing_if = "network::NetworkParams::is_ideal")]
    pub network: network::NetworkParams,
}

fn one_u64() -> u64 {
    1
}
fn default_steps() -> u64 {
    2000
}

/// The scenario format version this build reads and writes.
pub const SCENARIO_VERSION: u32 = 1;

impl Scenario {
    /// Checks every value against its allowed range (the map and placements are checked when the
    /// world is built).
    pub fn validate(&self) -> Result<(), ParamError> {
        if self.version != SCENARIO_VERSION {
            return Err(ParamError::out_of_range("version", self.version as f64, "1"));
        }
        self.model.validate()?;
        self.extractor.validate()?;
        let r = &self.robots;
        if r.count == 0 {
            return Err(ParamError::out_of_range("robots.count", 0.0, "≥ 1"));
        }
        if r.count > MAX_ROBOTS {
            return Err(ParamError::out_of_range("robots.count", r.count as f64, "≤ 16777216"));
        }
        if self.steps == 0 {
            return Err(ParamError::out_of_range("steps", 0.0, "≥ 1"));
        }
        let positive = [
            ("robots.radius", r.radius),
            ("robots.speed", r.speed),
            ("robots.perception_range", r.perception_range),
            ("robots.signal_range", r.signal_range),
            ("robots.energy_max", r.energy_max),
            ("robots.load_max", r.load_max),
            ("world.base.radius", self.world.base.radius),
            ("world.start.radius", self.world.start.radius),
        ];
        for (name, v) in positive {
            altruist_model::params::check_positive(name, v)?;
        }
        let rates = [
            ("robots.energy_per_step", r.energy_per_step),
            ("robots.energy_per_distance", r.energy_per_distance),
            ("robots.recharge_rate", r.recharge_rate),
            ("robots.extraction_rate", r.extraction_rate),
            ("robots.unload_rate", r.unload_rate),
        ];
        for (name, v) in rates {
            check_range(name, v, 0.0, f32::MAX, "≥ 0")?;
        }
        if r.radius > 0.5 * r.signal_range.max(r.perception_range) {
            return Err(ParamError::out_of_range("robots.radius", r.radius as f64, "< half the signal range"));
        }
        for (k, m) in self.world.mines.iter().enumerate() {
            altruist_model::params::check_positive(&format!("world.mines[{k}].radius"), m.radius)?;
            check_range(&format!("world.mines[{k}].volume"), m.volume, 0.0, f32::MAX, "≥ 0")?;
            check_range(&format!("world.mines[{k}].max_rate"), m.max_rate, 0.0, f32::MAX, "≥ 0")?;
        }
        let p = &self.world.start.positions;
        if !p.is_empty() && p.len() != r.count as usize {
            return Err(ParamError::out_of_range(
                "world.start.positions",
                p.len() as f64,
                "one position per robot (robots.count)",
            ));
        }
        let s = &self.step;
        if s.move_rounds == 0 || s.move_rounds > 16 {
            return Err(ParamError::out_of_range("step.move_rounds", s.move_rounds as f64, "1 ≤ value ≤ 16"));
        }
        check_range("step.still_fraction", s.still_fraction, 0.0, 1.0, "0 ≤ value ≤ 1")?;
        self.orca.validate()?;
        self.network.validate()?;
        if let MapSpec::Extractor { tiles_x, tiles_y } = self.world.map
            && (tiles_x == 0 || tiles_y == 0 || tiles_x as u64 * tiles_y as u64 > MAX_EXTRACTOR_TILES)
        {
            return Err(ParamError::out_of_range(
                "world.map.tiles_x",
                tiles_x as f64 * tiles_y as f64,
                "1 ≤ tiles_x·tiles_y ≤ 16777 (2^28 cells)",
            ));
        }
        if let MapSpec::Corridor { length, width } = self.world.map
            && (length == 0 || width == 0 || length as u64 * width as u64 > 1 << 26)
        {
            return Err(ParamError::out_of_range("world.map.length", length as f64, "≥ 1 (and length·width ≤ 2^26)"));
        }
        Ok(())
    }

    /// The names of the built-in scenarios.
    pub fn builtin_names() -> &'static [&'static str] {
        &["extractor", "corridor", "extractor-large"]
    }

    /// A built-in scenario by name.
    pub fn builtin(name: &str) -> Option<Scenario> {
        match name {
            "extractor" => Some(extractor()),
            "corridor" => Some(corridor()),
            "extractor-large" => Some(extractor_large(10_000)),
            _ => None,
        }
    }

    /// Sets the number of robots; the large extractor world grows with it so that the density
    /// stays the same.
    pub fn set_robot_count(&mut self, count: u32) {
        self.robots.count = count;
        if self.name == "extractor-large" {
            self.world = extractor_large(count).world;
        }
    }
}

/// Largest number of robots a scenario may ask for.
pub const MAX_ROBOTS: u32 = 1 << 24;

/// Most tiles of the extractor map: 16,777 tiles of 160 × 100 cells, the 2^28 cells that map
/// files may have too (a world of that size takes several GB).
pub const MAX_EXTRACTOR_TILES: u64 = (1 << 28) / (EXTRACTOR_TILE.0 as u64 * EXTRACTOR_TILE.1 as u64);

/// Width of the extractor tile in cells.
pub const EXTRACTOR_TILE: (u32, u32) = (160, 100);

/// The extractor robots of §4.1, like Fig. 5: 50 robots, `α = 0.7`, three mines on the left, the
/// base on the right, dark obstacles between.
pub fn extractor() -> Scenario {
    Scenario {
        version: SCENARIO_VERSION,
        name: "extractor".into(),
        description: "Extractor robots (§4.1, Fig. 5): 50 robots, α = 0.7, mines on the left, base on the right".into(),
        seed: 1,
        steps: 2000,
        model: ModelParams::default(),
        features: Features::default(),
        extractor: ExtractorParams::default(),
        robots: RobotParams::default(),
        world: WorldSpec {
            map: MapSpec::Extractor { tiles_x: 1, tiles_y: 1 },
            base_signal: BaseSignal::Gradient,
            base: BaseSpec { position: [140.0, 50.0], radius: 3.0 },
            mines: vec![
                MineSpec { position: [18.0, 78.0], radius: 2.0, volume: 40.0, max_rate: 0.2 },
                MineSpec { position: [14.0, 45.0], radius: 2.0, volume: 40.0, max_rate: 0.2 },
                MineSpec { position: [24.0, 16.0], radius: 2.0, volume: 40.0, max_rate: 0.2 },
            ],
            start: StartSpec { position: [136.0, 50.0], radius: 8.0, positions: Vec::new() },
            physics: PhysicsKind::Continuous,
            pixel_speed: PixelSpeed::Probabilistic,
            pixel_moves: PixelMoves::Synchronous,
        },
        step: StepParams::default(),
        orca: crate::scenario::orca::OrcaParams::default(),
        network: network::NetworkParams::default(),
    }
}

/// The corridor of §4.2 (Fig. 6) on the paper's pixel world: 30 robots at the left end of a long
/// passage three cells wide, a mine at the right end. The length is calibrated in
/// `docs/REPRODUCTION.md`; [`corridor_on`] gives it on either physics.
pub fn corridor() -> Scenario {
    corridor_on(PhysicsKind::Pixel)
}

/// The corridor of §4.2 on `physics`, with that physics' calibrated length
/// ([`CORRIDOR_LENGTH_PIXEL`] or [`CORRIDOR_LENGTH`]).
pub fn corridor_on(physics: PhysicsKind) -> Scenario {
    let length = corridor_length(physics);
    let width = CORRIDOR_WIDTH;
    let mid = 1.0 + width as f32 / 2.0;
    Scenario {
        version: SCENARIO_VERSION,
        name: "corridor".into(),
        description: "Narrow corridor (§4.2, Fig. 6): 30 robots, first arrival at the mine on the right".into(),
        seed: 1,
        steps: 3000,
        model: ModelParams::default(),
        features: Features::default(),
        extractor: ExtractorParams::default(),
        robots: RobotParams {
            count: 30,
            signal_range: CORRIDOR_SIGNAL_RANGE,
            energy_max: 1e9,
            energy_per_step: 0.0,
            energy_per_distance: 0.0,
            ..RobotParams::default()
        },
        world: WorldSpec {
            map: MapSpec::Corridor { length, width },
            base_signal: BaseSignal::Beacon,
            base: BaseSpec { position: [2.0, mid], radius: 1.0 },
            mines: vec![MineSpec { position: [length as f32 - 0.5, mid], radius: 1.5, volume: 1000.0, max_rate: 1.0 }],
            start: StartSpec {
                position: [1.0 + CORRIDOR_START as f32 / 2.0, mid],
                radius: CORRIDOR_START as f32 / 2.0,
                positions: Vec::new(),
            },
            physics,
            pixel_speed: PixelSpeed::Probabilistic,
            pixel_moves: PixelMoves::Synchronous,
        },
        step: StepParams::default(),
        orca: crate::scenario::orca::OrcaParams::default(),
        network: network::NetworkParams::default(),
    }
}

/// The calibrated corridor length on `physics` (the periodic world has the continuous one).
pub fn corridor_length(physics: PhysicsKind) -> u32 {
    match physics {
        PhysicsKind::Pixel => CORRIDOR_LENGTH_PIXEL,
        PhysicsKind::Continuous | PhysicsKind::Periodic => CORRIDOR_LENGTH,
    }
}

/// Free length of the corridor on the continuous physics, cells: calibrated so that the corridor
/// study's `random` robots take about 226 iterations (docs/REPRODUCTION.md).
pub const CORRIDOR_LENGTH: u32 = 53;
/// Free length of the corridor on the pixel world, cells, calibrated the same way, on `random`
/// alone (docs/REPRODUCTION.md).
pub const CORRIDOR_LENGTH_PIXEL: u32 = 92;
/// Range of the robots' signals in the corridor, cells: a few robots' widths, so that a signal
/// reaches beyond the adjacent robot and a chain of repulsions passes from robot to robot
/// (Fig. 2b; reading, docs/MODEL.md).
pub const CORRIDOR_SIGNAL_RANGE: f32 = 3.0;
/// Free width of the built-in corridor, cells.
pub const CORRIDOR_WIDTH: u32 = 3;
/// Length of the corridor's left end where the robots start, cells.
pub const CORRIDOR_START: u32 = 16;

/// Robots per tile of the large extractor world (one robot per 160 free cells... see below).
pub const LARGE_ROBOTS_PER_TILE: u32 = 200;

/// The extractor at scale: `count` robots on as many 160×100 tiles as keep 200 robots per tile
/// (one robot per 80 cells), three mines per tile, one base in the middle, a beacon base signal.
pub fn extractor_large(count: u32) -> Scenario {
    let tiles = count.div_ceil(LARGE_ROBOTS_PER_TILE).max(1);
    let tiles_x = (tiles as f64).sqrt().ceil() as u32;
    let tiles_y = tiles.div_ceil(tiles_x);
    let (tw, th) = (EXTRACTOR_TILE.0 as f32, EXTRACTOR_TILE.1 as f32);
    let mut mines = Vec::new();
    for ty in 0..tiles_y {
        for tx in 0..tiles_x {
            let o = [tx as f32 * tw, ty as f32 * th];
            for m in extractor().world.mines {
                mines.push(MineSpec { position: [m.position[0] + o[0], m.position[1] + o[1]], ..m });
            }
        }
    }
    let centre_tile = [(tiles_x / 2) as f32 * tw, (tiles_y / 2) as f32 * th];
    let size = [tiles_x as f32 * tw, tiles_y as f32 * th];
    Scenario {
        name: "extractor-large".into(),
        description: "The extractor at scale: 200 robots per 160×100 tile, spread over the map, no energy spent".into(),
        // One base for the whole map: robots far from it would spend their lives going home, so
        // energy is not spent here (the scale study measures the step, not the battery).
        robots: RobotParams { count, energy_per_step: 0.0, energy_per_distance: 0.0, ..RobotParams::default() },
        world: WorldSpec {
            map: MapSpec::Extractor { tiles_x, tiles_y },
            base_signal: BaseSignal::Beacon,
            base: BaseSpec { position: [centre_tile[0] + 140.0, centre_tile[1] + 50.0], radius: 3.0 },
            mines,
            start: StartSpec {
                position: [size[0] / 2.0, size[1] / 2.0],
                radius: size[0].hypot(size[1]),
                positions: Vec::new(),
            },
            physics: PhysicsKind::Continuous,
            pixel_speed: PixelSpeed::Probabilistic,
            pixel_moves: PixelMoves::Synchronous,
        },
        ..extractor()
    }
}

/// The obstacles of one extractor tile, as world-unit rectangles `(min, max)`.
pub fn extractor_tile_obstacles() -> [(Vec2, Vec2); 7] {
    [
        (Vec2::new(40.0, 60.0), Vec2::new(48.0, 92.0)),
        (Vec2::new(40.0, 8.0), Vec2::new(48.0, 38.0)),
        (Vec2::new(70.0, 40.0), Vec2::new(90.0, 56.0)),
        (Vec2::new(62.0, 74.0), Vec2::new(96.0, 80.0)),
        (Vec2::new(64.0, 14.0), Vec2::new(100.0, 20.0)),
        (Vec2::new(112.0, 26.0), Vec2::new(118.0, 74.0)),
        (Vec2::new(24.0, 56.0), Vec2::new(32.0, 64.0)),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtins_validate_and_round_trip_through_toml() {
        for name in Scenario::builtin_names() {
            let s = Scenario::builtin(name).unwrap();
            s.validate().unwrap();
            let text = toml::to_string(&s).unwrap();
            let back: Scenario = toml::from_str(&text).unwrap();
            assert_eq!(back, s, "{name} round-trips");
        }
    }

    #[test]
    fn unknown_keys_are_refused() {
        let mut text = toml::to_string(&extractor()).unwrap();
        text = text.replace("[model]\n", "[model]\nbogus = 1\n");
        let err = toml::from_str::<Scenario>(&text).unwrap_err().to_string();
        assert!(err.contains("unknown field `bogus`"), "{err}");
    }

    #[test]
    fn large_scales_the_map_with_the_count() {
        let mut s = Scenario::builtin("extractor-large").unwrap();
        s.set_robot_count(1_000_000);
        let MapSpec::Extractor { tiles_x, tiles_y } = s.world.map else { panic!("extractor map") };
        assert!(tiles_x * tiles_y >= 5000);
        assert_eq!(s.world.mines.len() as u32, 3 * tiles_x * tiles_y);
        assert_eq!(s.robots.count, 1_000_000);
    }
}
