//! [`load_map`]: one entry point that picks the parser from the file extension.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{MapError, MapErrorKind};
use crate::{GridMap, ImageOptions, load_image_map, load_movingai, load_ros};

/// Options for [`load_map`]; each applies to one format only.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
#[non_exhaustive]
pub struct LoadOptions {
    /// ROS: read this image instead of the one the YAML names.
    pub ros_image_override: Option<PathBuf>,
    /// Plain `.png` / `.pgm` images: threshold and resolution.
    pub image: ImageOptions,
}

impl LoadOptions {
    /// These options with a ROS image override.
    #[must_use]
    pub fn with_ros_image_override(mut self, image: impl Into<PathBuf>) -> Self {
        self.ros_image_override = Some(image.into());
        self
    }

    /// These options with other plain-image options.
    #[must_use]
    pub fn with_image(mut self, image: ImageOptions) -> Self {
        self.image = image;
        self
    }
}

/// Loads a map file, choosing the format by extension (case-insensitive): `.yaml`/`.yml` ROS
/// map_server, `.map` MovingAI, `.png`/`.pgm` plain image. Any other extension is an error.
pub fn load_map(path: impl AsRef<Path>, options: &LoadOptions) -> Result<GridMap, MapError> {
    let path = path.as_ref();
    let extension = path.extension().map(|ext| ext.to_string_lossy().to_ascii_lowercase());
    match extension.as_deref() {
        Some("yaml" | "yml") => load_ros(path, options.ros_image_override.as_deref()),
        Some("map") => load_movingai(path),
        Some("png" | "pgm") => load_image_map(path, &options.image),
        other => {
            let found = other.map_or_else(
                || "(none)".to_owned(),
                |_| format!("`.{}`", path.extension().unwrap_or_default().to_string_lossy()),
            );
            Err(MapError::new(MapErrorKind::UnsupportedExtension { found }).in_file(path))
        }
    }
}
