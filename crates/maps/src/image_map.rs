//! Plain images as maps: dark pixels are obstacles.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{MapError, MapErrorKind};
use crate::raster::decode_image;
use crate::{CellKind, GridMap, MapFormat};

/// How a plain PNG or PGM image becomes a map.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive]
pub struct ImageOptions {
    /// Pixels whose luminance (Rec. 709, on a 0..=255 scale) is below this are occupied.
    pub occupied_below: f64,
    /// World units per pixel.
    pub resolution: f64,
}

impl Default for ImageOptions {
    fn default() -> Self {
        Self { occupied_below: 128.0, resolution: 1.0 }
    }
}

impl ImageOptions {
    /// These options with another resolution.
    #[must_use]
    pub fn with_resolution(mut self, resolution: f64) -> Self {
        self.resolution = resolution;
        self
    }

    /// These options with another darkness threshold.
    #[must_use]
    pub fn with_occupied_below(mut self, luminance: f64) -> Self {
        self.occupied_below = luminance;
        self
    }

    fn validate(&self) -> Result<(), MapError> {
        if !(self.resolution.is_finite() && self.resolution > 0.0) {
            let kind = MapErrorKind::InvalidValue {
                key: "resolution",
                expected: "a finite number greater than 0",
                found: self.resolution.to_string(),
            };
            return Err(MapError::new(kind));
        }
        if !self.occupied_below.is_finite() {
            let kind = MapErrorKind::InvalidValue {
                key: "occupied_below",
                expected: "a finite luminance",
                found: self.occupied_below.to_string(),
            };
            return Err(MapError::new(kind));
        }
        Ok(())
    }
}

/// Turns PNG or PGM bytes into a map: luminance below `occupied_below` is occupied, the rest free,
/// and pixels less than half opaque are unknown. Origin (0, 0).
pub fn parse_image_map(bytes: &[u8], options: &ImageOptions) -> Result<GridMap, MapError> {
    options.validate()?;
    let raster = decode_image(bytes)?;
    let cells = raster.classify(|pixel| {
        if pixel.alpha.is_some_and(|alpha| alpha < pixel.max / 2.0) {
            CellKind::Unknown
        } else if pixel.luminance_255() < options.occupied_below {
            CellKind::Occupied
        } else {
            CellKind::Free
        }
    })?;
    Ok(GridMap {
        width: raster.width,
        height: raster.height,
        resolution: options.resolution,
        origin: [0.0, 0.0],
        cells,
        source: MapFormat::Image,
    })
}

/// Reads a PNG or PGM file as a plain image map.
pub fn load_image_map(path: impl AsRef<Path>, options: &ImageOptions) -> Result<GridMap, MapError> {
    let path = path.as_ref();
    let bytes = altruist_io::read_capped(path, altruist_io::MAX_MAP_FILE_BYTES)
        .map_err(|err| MapError::new(MapErrorKind::Io(err)).in_file(path))?;
    parse_image_map(&bytes, options).map_err(|err| err.in_file(path))
}

#[cfg(test)]
mod tests {
    use super::*;
    use CellKind::{Free, Occupied, Unknown};

    #[test]
    fn dark_pixels_are_obstacles() {
        let grid = parse_image_map(b"P2 4 1 255 0 127 128 255", &ImageOptions::default()).unwrap();
        assert_eq!(grid.cells, vec![Occupied, Occupied, Free, Free]);
        assert_eq!((grid.resolution, grid.source), (1.0, MapFormat::Image));
    }

    #[test]
    fn threshold_scales_with_maxval_and_options_apply() {
        let options = ImageOptions::default().with_occupied_below(200.0).with_resolution(0.25);
        // maxval 10: 7 -> 178.5 (occupied below 200), 8 -> 204 (free).
        let grid = parse_image_map(b"P2 2 1 10 7 8", &options).unwrap();
        assert_eq!((grid.cells.as_slice(), grid.resolution), ([Occupied, Free].as_slice(), 0.25));
    }

    #[test]
    fn png_grey_alpha_and_colour() {
        let mut bytes = Vec::new();
        let pixels = image::RgbaImage::from_raw(3, 1, vec![0, 0, 0, 255, 255, 255, 255, 255, 255, 255, 255, 10]);
        let pixels = pixels.map(image::DynamicImage::ImageRgba8).unwrap();
        pixels.write_to(&mut std::io::Cursor::new(&mut bytes), image::ImageFormat::Png).unwrap();
        let grid = parse_image_map(&bytes, &ImageOptions::default()).unwrap();
        assert_eq!(grid.cells, vec![Occupied, Free, Unknown]);
    }

    #[test]
    fn bad_resolution_is_refused() {
        let err = parse_image_map(b"P2 1 1 255 0", &ImageOptions::default().with_resolution(0.0)).unwrap_err();
        assert_eq!(err.to_string(), "`resolution` must be a finite number greater than 0, found 0");
        let err = parse_image_map(b"P2 1 1 255 0", &ImageOptions::default().with_resolution(-1.5)).unwrap_err();
        assert_eq!(err.to_string(), "`resolution` must be a finite number greater than 0, found -1.5");
    }
}
