//! Scenario files: TOML read with `FILE:LINE:COLUMN: message` errors, the map files they name
//! loaded relative to them, and the world checked against the map.

use std::collections::{HashMap, VecDeque};
use std::fmt;
use std::path::{Path, PathBuf};

use altruist_sim::model::Vec2;
use altruist_sim::{BaseSignal, MapSpec, Raster, RasterError, Scenario, SimError, builtin_raster};

use crate::error::Position;
use crate::placement::{FreeSpace, number};
use crate::{LoadOptions, MapError, UnknownCells, load_map, to_raster};

/// How the map file of a scenario is read: the settings that scenario files cannot give yet.
#[derive(Debug, Clone, PartialEq, Default)]
#[non_exhaustive]
pub struct MapFileOptions {
    /// Format options ([`LoadOptions`]: ROS image override, plain-image threshold and resolution).
    pub load: LoadOptions,
    /// What unknown cells are (default: obstacles).
    pub unknown: UnknownCells,
}

impl MapFileOptions {
    /// These options with other load options.
    #[must_use]
    pub fn with_load(mut self, load: LoadOptions) -> Self {
        self.load = load;
        self
    }

    /// These options with another rule for unknown cells.
    #[must_use]
    pub fn with_unknown(mut self, unknown: UnknownCells) -> Self {
        self.unknown = unknown;
        self
    }
}

/// A scenario file that could not be read, with the file and the position of the problem.
///
/// Displayed `FILE:LINE:COLUMN: message`, or `FILE: message` when no position applies.
#[derive(Debug)]
pub struct ScenarioFileError(Box<Inner>);

#[derive(Debug)]
struct Inner {
    file: PathBuf,
    position: Option<Position>,
    kind: ScenarioFileErrorKind,
}

/// What is wrong with a scenario file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioFileErrorKind {
    /// The file could not be read.
    #[error("cannot read scenario file: {0}")]
    Io(std::io::Error),
    /// The file is not UTF-8 text.
    #[error("not valid UTF-8 text")]
    NotUtf8,
    /// Not TOML, an unknown key, a missing key, a wrong type or a value out of range (the message
    /// of `Scenario::from_toml_str`).
    #[error("{0}")]
    Invalid(String),
    /// The map file named by `world.map.file` could not be loaded; the map error names the map
    /// file (and its line and column, for text formats).
    #[error("world.map.file = {file:?}: {source}")]
    Map {
        /// The path as written in the scenario.
        file: String,
        /// What went wrong with the map.
        source: MapError,
    },
    /// The base, a mine or the start area does not fit the map.
    #[error("{0}")]
    World(String),
}

impl ScenarioFileError {
    fn new(file: &Path, position: Option<Position>, kind: ScenarioFileErrorKind) -> Self {
        ScenarioFileError(Box::new(Inner { file: file.to_path_buf(), position, kind }))
    }

    /// The scenario file.
    pub fn file(&self) -> &Path {
        &self.0.file
    }

    /// Line and column of the problem in the scenario file, when known.
    pub fn position(&self) -> Option<Position> {
        self.0.position
    }

    /// What went wrong.
    pub fn kind(&self) -> &ScenarioFileErrorKind {
        &self.0.kind
    }
}

impl fmt::Display for ScenarioFileError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let Inner { file, position, kind } = &*self.0;
        match position {
            Some(p) => write!(f, "{}:{}:{}: {}", file.display(), p.line, p.column, kind),
            None => write!(f, "{}: {}", file.display(), kind),
        }
    }
}

impl std::error::Error for ScenarioFileError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &self.0.kind {
            ScenarioFileErrorKind::Io(source) => Some(source),
            ScenarioFileErrorKind::Map { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// Reads a scenario file with default map options; see [`load_scenario_file_with`].
pub fn load_scenario_file(path: &Path) -> Result<(Scenario, Option<Raster>), ScenarioFileError> {
    load_scenario_file_with(path, &MapFileOptions::default())
}

/// Reads a scenario file: TOML, unknown keys refused, every value range-checked
/// (`Scenario::from_toml_str`). With `world.map.kind = "file"` the map file is loaded, its path
/// taken relative to the scenario file's folder (or absolute), and returned as a raster for
/// `Simulation::with_raster`; the other map kinds are built in (`Simulation::new` builds them) and
/// give `None`.
///
/// The world is then checked against the map (for files and inline ASCII maps, and built-in maps
/// of at most 2^22 cells): the base and every mine inside the map on free space, the base not
/// walled off from every mine (gradient base signal), and the start area with room for all the
/// robots ([`check_world`]).
///
/// Every error names the scenario file and, where it can, the line and column of the key at fault;
/// map errors name the map file too.
pub fn load_scenario_file_with(
    path: &Path,
    options: &MapFileOptions,
) -> Result<(Scenario, Option<Raster>), ScenarioFileError> {
    let bytes = altruist_io::read_capped(path, altruist_io::MAX_SCENARIO_FILE_BYTES)
        .map_err(|err| ScenarioFileError::new(path, None, ScenarioFileErrorKind::Io(err)))?;
    let text = std::str::from_utf8(&bytes).map_err(|err| {
        let position = crate::error::position_of_offset(&bytes, err.valid_up_to());
        ScenarioFileError::new(path, Some(position), ScenarioFileErrorKind::NotUtf8)
    })?;
    parse_scenario_file(text, path, options)
}

/// [`load_scenario_file_with`] on text already read from `path` (the map file, if any, is read
/// relative to `path`'s folder).
pub fn parse_scenario_file(
    text: &str,
    path: &Path,
    options: &MapFileOptions,
) -> Result<(Scenario, Option<Raster>), ScenarioFileError> {
    let scenario = Scenario::from_toml_str(text).map_err(|err| {
        let position = (err.line > 0).then(|| Position::new(err.line, err.column.max(1)));
        ScenarioFileError::new(path, position, ScenarioFileErrorKind::Invalid(err.message))
    })?;
    let world_error = |problem: WorldProblem| {
        ScenarioFileError::new(path, locate_key(text, &problem.key), ScenarioFileErrorKind::World(problem.message))
    };
    match &scenario.world.map {
        MapSpec::File { file } => {
            let map_error = |source: MapError| {
                let kind = ScenarioFileErrorKind::Map { file: file.clone(), source };
                ScenarioFileError::new(path, locate_key(text, "world.map.file"), kind)
            };
            let map_path = map_path(path, file);
            let map = load_map(&map_path, &options.load).map_err(map_error)?;
            let raster = to_raster(&map, options.unknown).map_err(|err| map_error(err.in_file(&map_path)))?;
            check_world(&scenario, &raster).map_err(world_error)?;
            Ok((scenario, Some(raster)))
        }
        map => {
            if altruist_sim::scenario::capacity::builtin_cells(map).is_some_and(|cells| cells <= 1 << 22) {
                match builtin_raster(map) {
                    Ok(Some(raster)) => check_world(&scenario, &raster).map_err(world_error)?,
                    Ok(None) => {}
                    Err(err) => {
                        let key = match err {
                            SimError::Raster(RasterError::CellSize(_)) => "world.map.cell_size",
                            _ => "world.map.rows",
                        };
                        let problem = WorldProblem { key: key.into(), message: err.to_string() };
                        return Err(world_error(problem));
                    }
                }
            }
            Ok((scenario, None))
        }
    }
}

/// Where a scenario's `world.map.file` is: absolute as written, or relative to the scenario file.
pub fn map_path(scenario_file: &Path, file: &str) -> PathBuf {
    let file = Path::new(file);
    if file.is_absolute() {
        file.to_path_buf()
    } else {
        scenario_file.parent().unwrap_or_else(|| Path::new("")).join(file)
    }
}

/// Cells of a built-in map, without building it (`u64::MAX` for a file).
/// A scenario's world that does not fit its map: the dotted key at fault and the message.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{message}")]
pub struct WorldProblem {
    /// The key at fault (`world.base.position`, `world.mines[2].position`, `world.start`...).
    pub key: String,
    /// One line saying what is wrong and what is allowed.
    pub message: String,
}

/// Checks `scenario`'s world against `raster` as the simulator will, with messages that name the
/// key: the base and every mine inside the map on free space; with the gradient base signal, a free
/// path (8-connected, diagonals only between two free cells, as the simulator's wave) from the base
/// to at least one mine; explicit start positions on free space without overlaps, or a start disc
/// that can hold `robots.count` robots (its free area bounds the count; the simulator's random
/// placement still has the last word).
///
/// Positions are in the simulator's frame: (0, 0) at the map's lower-left corner, world units.
pub fn check_world(scenario: &Scenario, raster: &Raster) -> Result<(), WorldProblem> {
    let world = &scenario.world;
    let size = raster.world_size();
    let problem = |key: String, message: String| WorldProblem { key, message };
    let place = |key: String, p: [f32; 2]| -> Result<(), WorldProblem> {
        let point = Vec2::from(p);
        let shown = format!("{key} = [{}, {}]", number(f64::from(p[0])), number(f64::from(p[1])));
        if !(point.is_finite() && point.x >= 0.0 && point.y >= 0.0 && point.x < size.x && point.y < size.y) {
            let message = format!(
                "{shown} is outside the map: allowed 0 ≤ x < {}, 0 ≤ y < {} ((0, 0) is the map's lower-left corner)",
                number(f64::from(size.x)),
                number(f64::from(size.y))
            );
            return Err(problem(key, message));
        }
        let (x, y) = raster.cell_of(point);
        if raster.is_blocked(x, y) {
            let row = i64::from(raster.height()) - 1 - y;
            let message = format!(
                "{shown} is on an obstacle (cell column {x}, row {row} from the top): it must be on free space"
            );
            return Err(problem(key, message));
        }
        Ok(())
    };
    place("world.base.position".into(), world.base.position)?;
    for (k, mine) in world.mines.iter().enumerate() {
        place(format!("world.mines[{k}].position"), mine.position)?;
    }
    if world.base_signal == BaseSignal::Gradient && !world.mines.is_empty() {
        let goals: Vec<(i64, i64)> = world.mines.iter().map(|m| raster.cell_of(Vec2::from(m.position))).collect();
        if !reaches_any(raster, raster.cell_of(Vec2::from(world.base.position)), &goals) {
            let message = "the base at world.base.position is walled off from every mine: no free path leads to any world.mines position".to_owned();
            return Err(problem("world.base.position".into(), message));
        }
    }
    let robots = &scenario.robots;
    let radius = robots.radius;
    let start = &world.start;
    if !start.positions.is_empty() {
        let spacing = 2.0 * radius;
        let mut buckets: HashMap<(i64, i64), Vec<(usize, Vec2)>> = HashMap::new();
        for (k, &p) in start.positions.iter().enumerate() {
            let key = format!("world.start.positions[{k}]");
            let point = Vec2::from(p);
            if !raster.disc_is_free(point, radius) {
                let message = format!(
                    "{key} = [{}, {}]: a robot of radius {} there would overlap an obstacle or leave the map",
                    number(f64::from(p[0])),
                    number(f64::from(p[1])),
                    number(f64::from(radius))
                );
                return Err(problem("world.start.positions".into(), message));
            }
            let bucket = ((point.x / spacing).floor() as i64, (point.y / spacing).floor() as i64);
            for bx in bucket.0 - 1..=bucket.0 + 1 {
                for by in bucket.1 - 1..=bucket.1 + 1 {
                    let near = buckets.get(&(bx, by)).into_iter().flatten();
                    if let Some((j, _)) = near.into_iter().find(|(_, q)| q.distance_squared(point) < spacing * spacing)
                    {
                        let message = format!(
                            "{key} overlaps world.start.positions[{j}]: robots must be 2 × robots.radius apart"
                        );
                        return Err(problem("world.start.positions".into(), message));
                    }
                }
            }
            buckets.entry(bucket).or_default().push((k, point));
        }
        return Ok(());
    }
    let most =
        altruist_sim::scenario::capacity::disc_capacity(raster, Vec2::from(start.position), start.radius, radius);
    if u64::from(robots.count) > most {
        let message = format!(
            "world.start (centre [{}, {}], radius {}) has room for at most {most} robots of radius {}, but robots.count = {}",
            number(f64::from(start.position[0])),
            number(f64::from(start.position[1])),
            number(f64::from(start.radius)),
            number(f64::from(radius)),
            robots.count
        );
        return Err(problem("world.start.radius".into(), message));
    }
    Ok(())
}

/// Whether some cell of `goals` is reachable from `start` over free cells, 8-connected with
/// diagonal steps only between two free side cells (the simulator's wave).
fn reaches_any(raster: &Raster, start: (i64, i64), goals: &[(i64, i64)]) -> bool {
    let (width, height) = (i64::from(raster.width()), i64::from(raster.height()));
    if raster.is_blocked(start.0, start.1) {
        return false;
    }
    let index = |(x, y): (i64, i64)| (y * width + x) as usize;
    let goal_set: std::collections::HashSet<(i64, i64)> = goals.iter().copied().collect();
    let mut seen = vec![false; (width * height) as usize];
    let mut queue = VecDeque::from([start]);
    if let Some(slot) = seen.get_mut(index(start)) {
        *slot = true;
    }
    while let Some((x, y)) = queue.pop_front() {
        if goal_set.contains(&(x, y)) {
            return true;
        }
        for (dx, dy) in [(-1, 0), (1, 0), (0, -1), (0, 1), (-1, -1), (1, -1), (-1, 1), (1, 1)] {
            let next = (x + dx, y + dy);
            if raster.is_blocked(next.0, next.1) {
                continue;
            }
            if dx != 0 && dy != 0 && (raster.is_blocked(x + dx, y) || raster.is_blocked(x, y + dy)) {
                continue;
            }
            if let Some(slot) = seen.get_mut(index(next))
                && !*slot
            {
                *slot = true;
                queue.push_back(next);
            }
        }
    }
    false
}

/// Where the dotted `key` (`world.map.file`, `world.mines[1].position`) is set in TOML `text`, as
/// well as a line scan can tell: the key's line inside its table (`[world.map]`, the second
/// `[[world.mines]]`, or a dotted key such as `map.file` under `[world]`), else the nearest enclosing
/// key or table that is written out.
pub fn locate_key(text: &str, key: &str) -> Option<Position> {
    let mut target = key.to_owned();
    loop {
        if let Some(position) = locate_exact(text, &target) {
            return Some(position);
        }
        let cut = target.rfind(['.', '['])?;
        target.truncate(cut);
        if target.is_empty() {
            return None;
        }
    }
}

fn locate_exact(text: &str, key: &str) -> Option<Position> {
    let mut prefix = String::new();
    let mut arrays: HashMap<String, usize> = HashMap::new();
    for (n, raw) in text.lines().enumerate() {
        let line = raw.trim_start();
        let column = raw.len() - line.len();
        let column = raw.get(..column).map_or(1, |lead| lead.chars().count() + 1);
        if let Some(rest) = line.strip_prefix("[[") {
            let name = normalise(rest.split("]]").next().unwrap_or(""));
            let count = arrays.entry(name.clone()).or_insert(0);
            prefix = format!("{name}[{count}]");
            *count += 1;
            if prefix == key {
                return Some(Position::new(n + 1, column));
            }
        } else if let Some(rest) = line.strip_prefix('[') {
            prefix = normalise(rest.split(']').next().unwrap_or(""));
            if prefix == key {
                return Some(Position::new(n + 1, column));
            }
        } else if let Some((name, _)) = line.split_once('=') {
            let name = normalise(name);
            if name.is_empty() || name.starts_with('#') {
                continue;
            }
            let full = if prefix.is_empty() { name } else { format!("{prefix}.{name}") };
            if full == key {
                return Some(Position::new(n + 1, column));
            }
        }
    }
    None
}

/// A TOML key or table name without spaces or quotes around its parts.
fn normalise(name: &str) -> String {
    name.split('.').map(|part| part.trim().trim_matches(['"', '\''])).collect::<Vec<_>>().join(".")
}

/// The free space a robot of `radius` drives through on `raster`: (cells of the largest region,
/// number of regions).
pub(crate) fn robot_regions(raster: &Raster, radius: f32) -> (usize, usize) {
    FreeSpace::new(raster, radius).region_summary()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_located_in_tables_arrays_and_dotted_keys() {
        let text = "name = \"x\"\n[world]\nmap.file = \"a\"\n[world.base]\n  position = [1, 2]\n[[world.mines]]\nposition = [0, 0]\n[[world.mines]]\nradius = 1\n";
        assert_eq!(locate_key(text, "name"), Some(Position::new(1, 1)));
        assert_eq!(locate_key(text, "world.map.file"), Some(Position::new(3, 1)));
        assert_eq!(locate_key(text, "world.base.position"), Some(Position::new(5, 3)));
        assert_eq!(locate_key(text, "world.mines[0].position"), Some(Position::new(7, 1)));
        // Not written out: the second mine's table.
        assert_eq!(locate_key(text, "world.mines[1].position"), Some(Position::new(8, 1)));
        assert_eq!(locate_key(text, "world.start.radius"), Some(Position::new(2, 1)));
        assert_eq!(locate_key(text, "robots.count"), None);
    }
}
