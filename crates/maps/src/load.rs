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
    /// Refuse, before reading it, a map whose load would take more bytes of memory than this, as
    /// estimated from its header ([`crate::probe_map`], [`crate::MapExtent::load_bytes`]).
    /// (default: no limit beyond [`crate::MAX_CELLS`])
    pub max_memory: Option<u64>,
}

impl LoadOptions {
    /// These options with a ROS image override.
    #[must_use]
    pub fn with_ros_image_override(mut self, image: impl Into<PathBuf>) -> Self {
        self.ros_image_override = Some(image.into());
        self
    }

    /// These options with a memory limit for the load.
    #[must_use]
    pub fn with_max_memory(mut self, bytes: u64) -> Self {
        self.max_memory = Some(bytes);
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
///
/// With [`LoadOptions::max_memory`], the header is read first and a map whose load would take
/// more is refused ([`MapErrorKind::OverMemory`]) before the file is read.
pub fn load_map(path: impl AsRef<Path>, options: &LoadOptions) -> Result<GridMap, MapError> {
    let path = path.as_ref();
    check_memory(path, options, crate::MapExtent::load_bytes)?;
    load_unchecked(path, options)
}

/// Refuses the map at `path` when `estimate` of its extent is above `options.max_memory`.
pub(crate) fn check_memory(
    path: &Path,
    options: &LoadOptions,
    estimate: fn(&crate::MapExtent) -> u64,
) -> Result<(), MapError> {
    let Some(limit) = options.max_memory else { return Ok(()) };
    // A header that cannot be probed is left to the loader, whose error says more.
    if let Ok(Some(extent)) = crate::probe_map(path, options) {
        let needed = estimate(&extent);
        if needed > limit {
            let kind = MapErrorKind::OverMemory { width: extent.width, height: extent.height, needed, limit };
            return Err(MapError::new(kind).in_file(path));
        }
    }
    Ok(())
}

pub(crate) fn load_unchecked(path: &Path, options: &LoadOptions) -> Result<GridMap, MapError> {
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
