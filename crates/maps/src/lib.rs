//! Parsers for robot map files, all producing one occupancy grid type, [`GridMap`].
//!
//! | format | pure parser | file loader |
//! |---|---|---|
//! | ROS map_server (YAML + PGM/PNG) | [`parse_ros_yaml`], [`ros_grid_from_image`], [`parse_ros`] | [`load_ros`] |
//! | MovingAI benchmark `.map` | [`parse_movingai`] | [`load_movingai`] |
//! | plain PNG/PGM image (dark = obstacle) | [`parse_image_map`] | [`load_image_map`] |
//! | inline ASCII art (scenario files) | [`parse_ascii`] | — |
//! | PGM greymap on its own | [`parse_pgm`] | — |
//!
//! [`load_map`] picks the loader from the file extension. Grids are stored in image order (row 0
//! at the top); [`GridMap::origin`] places the lower-left corner in the world. [`GridMap::stats`]
//! counts cells and 4-connected free regions.
//!
//! From a map to a runnable world (see `docs/SCENARIOS.md`):
//!
//! * [`to_raster`] turns a [`GridMap`] into the simulator's `Raster` (one cell per map cell, of side
//!   `resolution`, rows flipped to the simulator's bottom-up order, [`UnknownCells`] deciding what
//!   unknown space is);
//! * [`scenario_for_map`] builds a scenario on it, the base and mines at given [`Spot`]s or placed
//!   automatically on free space reachable from the base (seeded), robots scaled to the map's
//!   resolution, errors as [`PlacementError`];
//! * [`load_scenario_file`] reads a scenario TOML file (`FILE:LINE:COLUMN: message` errors), loads
//!   the map file it names relative to itself and checks the world against the map
//!   ([`check_world`]);
//! * [`map_info`] describes a map file for `altruist map info`.
//!
//! Every parser is total: malformed input of any kind gives a [`MapError`] (file, line and column
//! where they apply, and a typed [`MapErrorKind`]), never a panic, and declared sizes above
//! [`MAX_CELLS`] are refused before anything is allocated. The parsers are fuzzed (see
//! `FUZZING.md`) and property-tested.
//!
//! ROS YAML is read by a small hand-written parser of the flat subset that map files use (see
//! [`parse_ros_yaml`]) rather than a YAML crate: `serde_yaml` is deprecated, its forks are young or
//! wrap a C-to-Rust translation of libyaml, and the seven keys needed fit in a parser that is fuzzed
//! whole, reports exact lines and columns, and adds no dependency. Pixel rules are those of Nav2's
//! map_server (see [`RosMode`]).
//!
//! ```
//! use altruist_maps::{CellKind, parse_movingai};
//!
//! let text = "type octile\nheight 2\nwidth 3\nmap\n.@.\n..T\n";
//! let map = parse_movingai(text)?;
//! assert_eq!((map.width, map.height), (3, 2));
//! assert_eq!(map.get(1, 0), CellKind::Occupied);
//! let stats = map.stats();
//! assert_eq!((stats.free, stats.occupied), (4, 2));
//! assert_eq!((stats.largest_free_region, stats.regions), (3, 2)); // (2, 0) is cut off
//!
//! let err = parse_movingai("type octile\nheight 1\nwidth 3\nmap\n.?.\n").unwrap_err();
//! assert_eq!(err.to_string(), "line 5, column 2: unknown map character '?': expected `.`, `G`, `S` (passable) or `@`, `O`, `T`, `W` (blocked)");
//! # Ok::<(), altruist_maps::MapError>(())
//! ```

// Malformed input must give errors, never panics: keep the panicking shortcuts out of library code.
#![cfg_attr(not(test), deny(clippy::unwrap_used, clippy::expect_used, clippy::panic, clippy::indexing_slicing))]
#![forbid(unsafe_code)]

mod ascii;
mod convert;
mod error;
mod grid;
mod image_map;
mod info;
mod load;
mod movingai;
mod pgm;
mod placement;
mod probe;
mod raster;
mod ros;
mod scenario_file;
mod yaml;

pub use ascii::{AsciiMap, parse_ascii};
pub use convert::{UnknownCells, to_raster};
pub use error::{MapError, MapErrorKind, MemoryStage, Position};
pub use grid::{CellKind, GridMap, MapFormat, MapStats};
pub use image_map::{ImageOptions, load_image_map, parse_image_map};
pub use info::{describe_map, map_info};
pub use load::{LoadOptions, load_map};
pub use movingai::{load_movingai, parse_movingai};
pub use pgm::{PgmImage, parse_pgm};
pub use placement::{
    AUTO_MINES, MinePlacement, Placement, PlacementError, ROBOT_RADIUS_CELLS, ROBOT_RADIUS_MIN_METRES, RobotScale,
    Spot, auto_robot_radius, is_metric, scenario_for_map,
};
pub use probe::{INFO_BYTES_PER_CELL, LOAD_BYTES_PER_CELL, MapExtent, probe_map};
pub use ros::{RosMapMeta, RosMode, load_ros, parse_ros, parse_ros_yaml, ros_grid_from_image};
pub use scenario_file::{
    MapFileOptions, ScenarioFileError, ScenarioFileErrorKind, WorldProblem, check_world, load_scenario_file,
    load_scenario_file_with, locate_key, map_path, parse_scenario_file,
};

/// Largest map accepted, in cells (2^28, a 16384 x 16384 grid): bigger declared sizes are errors.
pub const MAX_CELLS: u64 = 1 << 28;

/// The cell count of a `width` x `height` map, or an error if it is empty or above [`MAX_CELLS`].
pub(crate) fn check_dimensions(width: u64, height: u64) -> Result<usize, MapError> {
    if width == 0 || height == 0 {
        return Err(MapError::new(MapErrorKind::Empty { width, height }));
    }
    let too_large = || MapError::new(MapErrorKind::TooLarge { width, height, limit: MAX_CELLS });
    let cells = width.checked_mul(height).filter(|&cells| cells <= MAX_CELLS).ok_or_else(too_large)?;
    usize::try_from(cells).map_err(|_| too_large())
}
