//! [`load_map`]: one entry point that picks the parser from the file extension.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::error::{MapError, MapErrorKind, MemoryStage};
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
    /// Where [`LoadOptions::max_memory`] comes from, for the refusal: `--max-memory`, or the
    /// process's budget and the limit it is taken from ([`LoadOptions::with_memory_limit`]).
    #[serde(skip)]
    pub max_memory_source: Option<String>,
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

    /// These options with the memory limit every front end checks: `--max-memory`, or the
    /// process's budget ([`altruist_io::budget::MemoryLimit::process_default`]), named in the
    /// refusal.
    #[must_use]
    pub fn with_memory_limit(mut self, limit: altruist_io::budget::MemoryLimit) -> Self {
        self.max_memory = Some(limit.bytes);
        self.max_memory_source = Some(if limit.from_flag {
            "--max-memory".to_owned()
        } else {
            altruist_io::budget::default_budget().source
        });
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
/// With [`LoadOptions::max_memory`], the header is read first and a map whose decoding (the pixel
/// buffer of its image and the grid, [`crate::MapExtent::decode_bytes`]) or load
/// ([`crate::MapExtent::load_bytes`]) would take more is refused ([`MapErrorKind::OverMemory`])
/// before the file is read.
pub fn load_map(path: impl AsRef<Path>, options: &LoadOptions) -> Result<GridMap, MapError> {
    let path = path.as_ref();
    check_memory(path, options, Estimate::Load)?;
    load_unchecked(path, options)
}

/// What a memory check estimates, besides the decoding it always checks first.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum Estimate {
    /// Loading the map and placing a scenario on it.
    Load,
    /// `map info`.
    Info,
}

/// Refuses the map at `path` when decoding it, or the whole of `estimate`, would take more than
/// `options.max_memory`.
pub(crate) fn check_memory(path: &Path, options: &LoadOptions, estimate: Estimate) -> Result<(), MapError> {
    let Some(limit) = options.max_memory else { return Ok(()) };
    // A header that cannot be probed is left to the loader, whose error says more.
    let Ok(Some(extent)) = crate::probe_map(path, options) else { return Ok(()) };
    let first = if extent.decoded_bytes_per_cell > 0 { MemoryStage::Decoding } else { MemoryStage::Reading };
    let whole = match estimate {
        Estimate::Load => (MemoryStage::Loading, extent.load_bytes()),
        Estimate::Info => (MemoryStage::Describing, extent.info_bytes()),
    };
    for (stage, needed) in [(first, extent.decode_bytes()), whole] {
        if needed > limit {
            let kind = MapErrorKind::OverMemory {
                stage,
                width: extent.width,
                height: extent.height,
                needed,
                limit,
                limit_source: options.max_memory_source.as_deref().map(Box::from),
            };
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

#[cfg(test)]
mod tests {
    use super::*;

    /// A PNG whose `IHDR` says 16384 × 16384 8-bit grey pixels, and nothing after it: the probe
    /// reads the header only.
    fn huge_png_header(path: &Path) {
        let mut png = b"\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR".to_vec();
        png.extend_from_slice(&16384u32.to_be_bytes());
        png.extend_from_slice(&16384u32.to_be_bytes());
        png.extend_from_slice(&[8, 0, 0, 0, 0, 0, 0, 0, 0]);
        std::fs::write(path, png).unwrap();
    }

    #[test]
    fn decoding_is_estimated_from_the_header_and_refused_with_the_need_and_the_budget() {
        let dir = std::env::temp_dir().join(format!("altruist-maps-decode-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("white.png");
        huge_png_header(&path);
        let options = LoadOptions::default().with_memory_limit(altruist_io::budget::MemoryLimit::flag(64 << 20));
        let e = load_map(&path, &options).unwrap_err();
        let MapErrorKind::OverMemory { stage, needed, limit, .. } = e.kind() else { panic!("{e}") };
        // 2^28 pixels of 1 byte, and the grid's byte a cell, and the 33-byte file.
        assert_eq!((*stage, *needed, *limit), (MemoryStage::Decoding, (1u64 << 29) + 33, 64 << 20));
        assert_eq!(
            e.to_string(),
            format!(
                "{}: decoding 16384 × 16384 pixels needs about 537 MB; the memory budget is 67 MB (--max-memory)",
                path.display()
            )
        );
        // A budget the decoding fits but the whole load does not: refused for the load.
        let options = LoadOptions::default().with_max_memory(1 << 30);
        let e = load_map(&path, &options).unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "{}: loading and placing a scenario on 16384 × 16384 cells needs about 8.9 GB; the memory budget is 1.1 GB (LoadOptions::max_memory)",
                path.display()
            )
        );
        let e = crate::map_info(&path, &options).unwrap_err();
        assert!(e.to_string().contains("describing a map of 16384 × 16384 cells needs about 3.0 GB"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
