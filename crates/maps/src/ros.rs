//! ROS map_server maps: a YAML file of metadata naming a PGM or PNG occupancy image.

use std::path::{Path, PathBuf};

use crate::error::{MapError, MapErrorKind, Position, quoted_excerpt, utf8_text};
use crate::raster::{Pixel, decode_image};
use crate::yaml::{Entry, Scalar, Value, parse_flat_mapping};
use crate::{CellKind, GridMap, MapFormat};

/// How map_server turns pixels into occupancy (the YAML `mode` key).
///
/// The rules follow Nav2's `nav2_map_server` (`map_io.cpp`), which wrote the maps in
/// `tests/data/maps/ros`:
///
/// * A pixel's *shade* is the mean of its red, green and blue samples (grey images: the grey value)
///   over the maximum sample value. In `trinary` mode an alpha channel, when present, is averaged in
///   as a fourth channel, as map_server does.
/// * Occupancy `p = 1 - shade` (`p = shade` when `negate`); for 8-bit images `(255 - value) / 255`.
/// * [`Trinary`](Self::Trinary): `p > occupied_thresh` occupied, `p < free_thresh` free, else unknown.
/// * [`Scale`](Self::Scale): a pixel that is not fully opaque is unknown, otherwise as trinary.
///   map_server grades the band between the thresholds as occupancy 1..99; a three-state grid cannot
///   hold that, so those cells are unknown here too.
/// * [`Raw`](Self::Raw): the pixel value `round(shade * 255)` is the occupancy in percent and `negate`
///   is ignored (as in map_server); above 100 is unknown. map_server passes the number on; here it is
///   classified with the thresholds (`value / 100 > occupied_thresh` occupied, `< free_thresh` free,
///   else unknown), so a `map_saver` raw map (0 free, 100 occupied, 255 unknown) reads back as saved.
///
/// The origin's yaw is kept in [`RosMapMeta`] but not applied to the grid (map_server notes that
/// much of ROS ignores it too).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum RosMode {
    /// Free, occupied or unknown by the two thresholds (the default).
    #[default]
    Trinary,
    /// Like trinary, but transparent pixels are unknown and the band between thresholds is graded.
    Scale,
    /// Pixel values are occupancy percentages.
    Raw,
}

/// The contents of a ROS map YAML file.
#[derive(Debug, Clone, PartialEq)]
pub struct RosMapMeta {
    /// The image path as written (relative to the YAML's folder, or absolute).
    pub image: String,
    /// Metres per pixel.
    pub resolution: f64,
    /// Pose `[x, y, yaw]` of the lower-left pixel.
    pub origin: [f64; 3],
    /// Whether white means occupied.
    pub negate: bool,
    /// Occupancy above which a cell is occupied.
    pub occupied_thresh: f64,
    /// Occupancy below which a cell is free.
    pub free_thresh: f64,
    /// Pixel interpretation.
    pub mode: RosMode,
}

/// The keys read from the YAML file; any other key is ignored.
const KEYS: [&str; 7] = ["image", "resolution", "origin", "negate", "occupied_thresh", "free_thresh", "mode"];

impl RosMapMeta {
    /// Where the image is: `image` if absolute, else `image` in the folder of `yaml_path`.
    pub fn image_path(&self, yaml_path: &Path) -> PathBuf {
        let image = Path::new(&self.image);
        if image.is_absolute() {
            image.to_path_buf()
        } else {
            yaml_path.parent().unwrap_or_else(|| Path::new("")).join(image)
        }
    }

    fn classify(&self, pixel: &Pixel) -> CellKind {
        let by_thresholds = |occupancy: f64| {
            if occupancy > self.occupied_thresh {
                CellKind::Occupied
            } else if occupancy < self.free_thresh {
                CellKind::Free
            } else {
                CellKind::Unknown
            }
        };
        let occupancy_of = |mean: f64| if self.negate { mean / pixel.max } else { (pixel.max - mean) / pixel.max };
        match self.mode {
            RosMode::Trinary => {
                let mean = match pixel.alpha {
                    Some(alpha) => (pixel.rgb.iter().sum::<f64>() + alpha) / 4.0,
                    None => pixel.rgb_mean(),
                };
                by_thresholds(occupancy_of(mean))
            }
            RosMode::Scale => {
                if pixel.alpha.is_some_and(|alpha| alpha != pixel.max) {
                    CellKind::Unknown
                } else {
                    by_thresholds(occupancy_of(pixel.rgb_mean()))
                }
            }
            RosMode::Raw => {
                let percent = (pixel.rgb_mean() / pixel.max * 255.0).round();
                if (0.0..=100.0).contains(&percent) { by_thresholds(percent / 100.0) } else { CellKind::Unknown }
            }
        }
    }
}

/// Parses ROS map YAML text. Unknown keys are ignored; a missing required key, a duplicate or a bad
/// value is an error with its line and column.
///
/// Required: `image`, `resolution` (> 0), `origin` (`[x, y, yaw]`), `negate` (`0`/`1`/`true`/`false`),
/// `occupied_thresh` and `free_thresh` (in `0..=1`, free not above occupied); optional `mode`
/// (`trinary`, `scale` or `raw`, see [`RosMode`]).
///
/// The YAML subset read: one top-level mapping of `key: value` lines whose values are plain or quoted
/// scalars, one-line flow sequences (`[x, y, yaw]`) or block sequences (`- x` lines); `#` comments, a
/// leading `---` and a closing `...`. Other YAML (nested mappings, block scalars, anchors, tags...) is
/// accepted under keys that are not read, and reported only when a key that is read holds it, so
/// extra keys written by other tools never break loading.
pub fn parse_ros_yaml(text: &str) -> Result<RosMapMeta, MapError> {
    let entries = parse_flat_mapping(text)?;
    let mut found: [Option<&Entry>; KEYS.len()] = [None; KEYS.len()];
    for entry in &entries {
        let Some(slot) = KEYS.iter().position(|&key| key == entry.key) else { continue };
        let Some(place) = found.get_mut(slot) else { continue };
        if let Some(first) = place {
            let key = KEYS.get(slot).copied().unwrap_or("?");
            let kind = MapErrorKind::DuplicateKey { key, first_line: first.line };
            return Err(MapError::at(kind, Position::new(entry.line, 1)));
        }
        *place = Some(entry);
    }
    let [image, resolution, origin, negate, occupied_thresh, free_thresh, mode] = found;
    fn require<'a>(entry: Option<&'a Entry>, key: &'static str) -> Result<&'a Value, MapError> {
        entry.map(|entry| &entry.value).ok_or_else(|| MapError::new(MapErrorKind::MissingKey { key }))
    }
    let image_value = require(image, "image")?;
    let resolution_value = require(resolution, "resolution")?;
    let origin_value = require(origin, "origin")?;
    let negate_value = require(negate, "negate")?;
    let occupied_value = require(occupied_thresh, "occupied_thresh")?;
    let free_value = require(free_thresh, "free_thresh")?;

    let image = scalar(image_value, "image", "a file name")?;
    if image.text.is_empty() {
        return Err(invalid(image_value, "image", "a file name"));
    }
    let resolution = number(resolution_value, "resolution", "a finite number greater than 0", |r| r > 0.0)?;
    let origin = origin_pose(origin_value)?;
    let negate = negate_flag(negate_value)?;
    let between_0_and_1 = |t: f64| (0.0..=1.0).contains(&t);
    let occupied_thresh = number(occupied_value, "occupied_thresh", "a number between 0 and 1", between_0_and_1)?;
    let free_thresh = number(free_value, "free_thresh", "a number between 0 and 1", between_0_and_1)?;
    if free_thresh > occupied_thresh {
        let kind = MapErrorKind::ThresholdOrder { free: free_thresh, occupied: occupied_thresh };
        return Err(MapError::at(kind, value_position(free_value)));
    }
    let mode = match mode.map(|entry| &entry.value) {
        None => RosMode::Trinary,
        Some(value) => match scalar(value, "mode", "trinary, scale or raw")?.text.as_str() {
            "trinary" => RosMode::Trinary,
            "scale" => RosMode::Scale,
            "raw" => RosMode::Raw,
            _ => return Err(invalid(value, "mode", "trinary, scale or raw")),
        },
    };
    Ok(RosMapMeta { image: image.text.clone(), resolution, origin, negate, occupied_thresh, free_thresh, mode })
}

fn value_position(value: &Value) -> Position {
    match value {
        Value::Null(position)
        | Value::Sequence(_, position)
        | Value::Unsupported { position, .. }
        | Value::Invalid { position, .. } => *position,
        Value::Scalar(scalar) => scalar.position,
    }
}

fn describe(value: &Value) -> String {
    match value {
        Value::Null(_) => "an empty value".to_owned(),
        Value::Scalar(scalar) => quoted_excerpt(&scalar.text),
        Value::Sequence(items, _) => format!("a sequence of {} items", items.len()),
        Value::Unsupported { what, .. } => (*what).to_owned(),
        Value::Invalid { problem, .. } => format!("malformed YAML ({problem})"),
    }
}

fn invalid(value: &Value, key: &'static str, expected: &'static str) -> MapError {
    MapError::at(MapErrorKind::InvalidValue { key, expected, found: describe(value) }, value_position(value))
}

fn invalid_scalar(scalar: &Scalar, key: &'static str, expected: &'static str) -> MapError {
    let found = quoted_excerpt(&scalar.text);
    MapError::at(MapErrorKind::InvalidValue { key, expected, found }, scalar.position)
}

fn scalar<'a>(value: &'a Value, key: &'static str, expected: &'static str) -> Result<&'a Scalar, MapError> {
    match value {
        Value::Scalar(scalar) => Ok(scalar),
        Value::Invalid { problem, position } => {
            Err(MapError::at(MapErrorKind::YamlSyntax { problem: problem.clone() }, *position))
        }
        _ => Err(invalid(value, key, expected)),
    }
}

/// A finite number accepted by `valid`, from a plain or quoted scalar.
fn parse_number(scalar: &Scalar, valid: impl Fn(f64) -> bool) -> Option<f64> {
    scalar.text.trim().parse::<f64>().ok().filter(|n| n.is_finite() && valid(*n))
}

fn number(
    value: &Value,
    key: &'static str,
    expected: &'static str,
    valid: impl Fn(f64) -> bool,
) -> Result<f64, MapError> {
    let scalar = scalar(value, key, expected)?;
    parse_number(scalar, valid).ok_or_else(|| invalid_scalar(scalar, key, expected))
}

fn origin_pose(value: &Value) -> Result<[f64; 3], MapError> {
    const EXPECTED: &str = "a sequence of 3 numbers [x, y, yaw]";
    let items = match value {
        Value::Sequence(items, _) => items,
        Value::Invalid { problem, position } => {
            return Err(MapError::at(MapErrorKind::YamlSyntax { problem: problem.clone() }, *position));
        }
        _ => return Err(invalid(value, "origin", EXPECTED)),
    };
    let [x, y, yaw] = items.as_slice() else {
        return Err(invalid(value, "origin", EXPECTED));
    };
    let coordinate =
        |item: &Scalar| parse_number(item, |_| true).ok_or_else(|| invalid_scalar(item, "origin", "a finite number"));
    Ok([coordinate(x)?, coordinate(y)?, coordinate(yaw)?])
}

fn negate_flag(value: &Value) -> Result<bool, MapError> {
    const EXPECTED: &str = "0, 1, true or false";
    let scalar = scalar(value, "negate", EXPECTED)?;
    match scalar.text.as_str() {
        "0" | "false" | "False" | "FALSE" => Ok(false),
        "1" | "true" | "True" | "TRUE" => Ok(true),
        _ => Err(invalid_scalar(scalar, "negate", EXPECTED)),
    }
}

/// Builds the grid from parsed metadata and the image's bytes (PGM or PNG, told by content).
pub fn ros_grid_from_image(meta: &RosMapMeta, image_bytes: &[u8]) -> Result<GridMap, MapError> {
    let raster = decode_image(image_bytes)?;
    let cells = raster.classify(|pixel| meta.classify(pixel))?;
    Ok(GridMap {
        width: raster.width,
        height: raster.height,
        resolution: meta.resolution,
        origin: [meta.origin[0], meta.origin[1]],
        cells,
        source: MapFormat::Ros,
    })
}

/// Parses a ROS map from YAML text and the bytes of the image it names.
pub fn parse_ros(yaml_text: &str, image_bytes: &[u8]) -> Result<GridMap, MapError> {
    ros_grid_from_image(&parse_ros_yaml(yaml_text)?, image_bytes)
}

/// Loads a ROS map from its YAML file. The image is the one the YAML names (relative to the YAML's
/// folder, or absolute), unless `image_override` gives another path: real YAML files often carry an
/// absolute path from the machine that made them.
pub fn load_ros(yaml_path: impl AsRef<Path>, image_override: Option<&Path>) -> Result<GridMap, MapError> {
    let yaml_path = yaml_path.as_ref();
    let yaml_bytes = altruist_io::read_capped(yaml_path, altruist_io::MAX_SCENARIO_FILE_BYTES)
        .map_err(|err| MapError::new(MapErrorKind::Io(err)).in_file(yaml_path))?;
    let meta = utf8_text(&yaml_bytes).and_then(parse_ros_yaml).map_err(|err| err.in_file(yaml_path))?;
    let image_path = image_override.map_or_else(|| meta.image_path(yaml_path), Path::to_path_buf);
    let image_bytes = altruist_io::read_capped(&image_path, altruist_io::MAX_MAP_FILE_BYTES).map_err(|source| {
        let kind = match image_override {
            Some(_) => MapErrorKind::Io(source),
            None => MapErrorKind::RosImageIo { yaml: yaml_path.to_path_buf(), source },
        };
        MapError::new(kind).in_file(&image_path)
    })?;
    ros_grid_from_image(&meta, &image_bytes).map_err(|err| err.in_file(&image_path))
}

#[cfg(test)]
mod tests {
    use super::*;

    const DEPOT_YAML: &str = "image: depot.pgm\nmode: trinary\nresolution: 0.05\norigin: [0.0, 0.0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.25\n";

    fn yaml_error(text: &str) -> String {
        parse_ros_yaml(text).unwrap_err().to_string()
    }

    fn pixel(grey: f64, alpha: Option<f64>) -> Pixel {
        Pixel { rgb: [grey; 3], alpha, max: 255.0 }
    }

    #[test]
    fn reads_all_keys_and_ignores_unknown_ones() {
        let text = format!("{DEPOT_YAML}# extra keys from other tools\nelevation_image: e.pgm\nlayers:\n  a: 1\n");
        let meta = parse_ros_yaml(&text).unwrap();
        assert_eq!(meta.image, "depot.pgm");
        assert_eq!((meta.resolution, meta.origin, meta.negate), (0.05, [0.0, 0.0, 0.0], false));
        assert_eq!((meta.occupied_thresh, meta.free_thresh, meta.mode), (0.65, 0.25, RosMode::Trinary));
    }

    #[test]
    fn negate_accepts_booleans_and_block_origin() {
        let text = "image: m.png\nresolution: 1\norigin:\n- -1\n- 2.5\n- 0\nnegate: true\noccupied_thresh: 0.6\nfree_thresh: 0.2\nmode: raw";
        let meta = parse_ros_yaml(text).unwrap();
        assert_eq!((meta.origin, meta.negate, meta.mode), ([-1.0, 2.5, 0.0], true, RosMode::Raw));
    }

    #[test]
    fn missing_key_names_the_key() {
        let text = DEPOT_YAML.replace("resolution: 0.05\n", "");
        assert_eq!(yaml_error(&text), "missing required key `resolution`");
        assert_eq!(yaml_error(""), "missing required key `image`");
        let text = DEPOT_YAML.replace("negate: 0\n", "");
        assert_eq!(yaml_error(&text), "missing required key `negate`");
    }

    #[test]
    fn bad_values_are_errors_at_their_position() {
        let with = |from: &str, to: &str| yaml_error(&DEPOT_YAML.replace(from, to));
        assert_eq!(
            with("resolution: 0.05", "resolution: -0.05"),
            "line 3, column 13: `resolution` must be a finite number greater than 0, found \"-0.05\""
        );
        assert_eq!(
            with("resolution: 0.05", "resolution: 0"),
            "line 3, column 13: `resolution` must be a finite number greater than 0, found \"0\""
        );
        assert_eq!(
            with("resolution: 0.05", "resolution: .inf"),
            "line 3, column 13: `resolution` must be a finite number greater than 0, found \".inf\""
        );
        assert_eq!(
            with("origin: [0.0, 0.0, 0]", "origin: [0.0, 0.0]"),
            "line 4, column 9: `origin` must be a sequence of 3 numbers [x, y, yaw], found a sequence of 2 items"
        );
        assert_eq!(
            with("origin: [0.0, 0.0, 0]", "origin: [0.0, x, 0]"),
            "line 4, column 15: `origin` must be a finite number, found \"x\""
        );
        assert_eq!(
            with("origin: [0.0, 0.0, 0]", "origin: 0"),
            "line 4, column 9: `origin` must be a sequence of 3 numbers [x, y, yaw], found \"0\""
        );
        assert_eq!(
            with("negate: 0", "negate: 2"),
            "line 5, column 9: `negate` must be 0, 1, true or false, found \"2\""
        );
        assert_eq!(
            with("mode: trinary", "mode: fancy"),
            "line 2, column 7: `mode` must be trinary, scale or raw, found \"fancy\""
        );
        assert_eq!(
            with("free_thresh: 0.25", "free_thresh: 1.5"),
            "line 7, column 14: `free_thresh` must be a number between 0 and 1, found \"1.5\""
        );
        assert_eq!(
            with("free_thresh: 0.25", "free_thresh: 0.7"),
            "line 7, column 14: `free_thresh` (0.7) must not exceed `occupied_thresh` (0.65)"
        );
        assert_eq!(
            with("image: depot.pgm", "image:"),
            "line 1, column 7: `image` must be a file name, found an empty value"
        );
        assert_eq!(with("image: depot.pgm", "image: ''"), "line 1, column 8: `image` must be a file name, found \"\"");
        assert_eq!(
            with("origin: [0.0, 0.0, 0]", "origin: [0.0, 0.0, 0"),
            "line 4, column 9: invalid YAML: a flow sequence `[...]` must close at the end of its line"
        );
        assert_eq!(
            with("origin: [0.0, 0.0, 0]", "origin:\n  x: 1"),
            "line 5, column 3: `origin` must be a sequence of 3 numbers [x, y, yaw], found a nested mapping or multi-line value"
        );
    }

    #[test]
    fn duplicate_key_is_an_error() {
        let text = format!("{DEPOT_YAML}resolution: 0.1\n");
        assert_eq!(yaml_error(&text), "line 8, column 1: duplicate key `resolution` (first given on line 3)");
    }

    #[test]
    fn image_path_is_relative_to_the_yaml_folder_unless_absolute() {
        let mut meta = parse_ros_yaml(DEPOT_YAML).unwrap();
        assert_eq!(meta.image_path(Path::new("maps/ros/depot.yaml")), PathBuf::from("maps/ros/depot.pgm"));
        assert_eq!(meta.image_path(Path::new("depot.yaml")), PathBuf::from("depot.pgm"));
        meta.image = "/elsewhere/depot.pgm".to_owned();
        assert_eq!(meta.image_path(Path::new("maps/depot.yaml")), PathBuf::from("/elsewhere/depot.pgm"));
    }

    #[test]
    fn trinary_rule_with_typical_values_and_negate() {
        let mut meta = parse_ros_yaml(DEPOT_YAML).unwrap();
        meta.free_thresh = 0.196;
        // 254 -> p = 1/255 free; 0 -> p = 1 occupied; 205 -> p = 50/255 = 0.19608 unknown.
        assert_eq!(meta.classify(&pixel(254.0, None)), CellKind::Free);
        assert_eq!(meta.classify(&pixel(0.0, None)), CellKind::Occupied);
        assert_eq!(meta.classify(&pixel(205.0, None)), CellKind::Unknown);
        meta.negate = true;
        assert_eq!(meta.classify(&pixel(254.0, None)), CellKind::Occupied);
        assert_eq!(meta.classify(&pixel(0.0, None)), CellKind::Free);
    }

    #[test]
    fn trinary_averages_alpha_in_and_scale_makes_transparent_unknown() {
        let mut meta = parse_ros_yaml(DEPOT_YAML).unwrap();
        // White but fully transparent: mean (255 * 3 + 0) / 4 = 191.25, p = 0.25 -> unknown (not < 0.25).
        assert_eq!(meta.classify(&pixel(255.0, Some(0.0))), CellKind::Unknown);
        assert_eq!(meta.classify(&pixel(255.0, Some(255.0))), CellKind::Free);
        meta.mode = RosMode::Scale;
        assert_eq!(meta.classify(&pixel(255.0, Some(254.0))), CellKind::Unknown);
        assert_eq!(meta.classify(&pixel(255.0, Some(255.0))), CellKind::Free);
        assert_eq!(meta.classify(&pixel(0.0, None)), CellKind::Occupied);
        assert_eq!(meta.classify(&pixel(127.0, None)), CellKind::Unknown);
    }

    #[test]
    fn raw_mode_reads_values_as_percentages_and_ignores_negate() {
        let mut meta = parse_ros_yaml(DEPOT_YAML).unwrap();
        meta.mode = RosMode::Raw;
        meta.negate = true;
        assert_eq!(meta.classify(&pixel(0.0, None)), CellKind::Free);
        assert_eq!(meta.classify(&pixel(24.0, None)), CellKind::Free);
        assert_eq!(meta.classify(&pixel(50.0, None)), CellKind::Unknown);
        assert_eq!(meta.classify(&pixel(100.0, None)), CellKind::Occupied);
        assert_eq!(meta.classify(&pixel(255.0, None)), CellKind::Unknown);
    }

    #[test]
    fn parse_ros_builds_the_grid_with_origin_and_resolution() {
        let yaml = "image: x.pgm\nresolution: 0.5\norigin: [-2, 3, 0.7]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
        let grid = parse_ros(yaml, b"P2 3 1 255 254 0 205").unwrap();
        assert_eq!((grid.width, grid.height, grid.resolution, grid.origin), (3, 1, 0.5, [-2.0, 3.0]));
        assert_eq!(grid.cells, vec![CellKind::Free, CellKind::Occupied, CellKind::Unknown]);
        assert_eq!(grid.source, MapFormat::Ros);
    }
}
