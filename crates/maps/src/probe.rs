//! [`probe_map`]: a map file's size from its header alone, so that the memory a load will take can
//! be checked before the file is read and decoded.

use std::path::Path;

use crate::error::{MapError, MapErrorKind, utf8_text};
use crate::{LoadOptions, parse_ros_yaml};

/// Bytes per cell that loading a map and placing a scenario on it hold, besides the decoded
/// pixels: the grid (1), placement's free, clear, distance, room and region tables and its queue
/// (about 22) and the statistics' visited table and queue (about 9).
pub const LOAD_BYTES_PER_CELL: u64 = 32;

/// Bytes per cell that `map info` holds besides the decoded pixels: the grid and its statistics.
pub const INFO_BYTES_PER_CELL: u64 = 10;

/// A map file's size, read from its header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MapExtent {
    /// Columns.
    pub width: u64,
    /// Rows.
    pub height: u64,
    /// Bytes per pixel of the decoded image (0 for text formats, whose text is the file).
    pub decoded_bytes_per_cell: u64,
    /// Size of the file (of the image, for ROS maps).
    pub file_bytes: u64,
}

impl MapExtent {
    /// The cells.
    pub fn cells(&self) -> u64 {
        self.width.saturating_mul(self.height)
    }

    /// An estimate, from above, of the memory of decoding the map: the file's bytes, the decoded
    /// pixel buffer (`decoded_bytes_per_cell` a pixel) and the grid (1 byte a cell).
    pub fn decode_bytes(&self) -> u64 {
        self.file_bytes.saturating_add(self.cells().saturating_mul(self.decoded_bytes_per_cell + 1))
    }

    /// An estimate, from above, of the memory of loading the map and placing a scenario on it
    /// (the simulation built on it apart).
    pub fn load_bytes(&self) -> u64 {
        self.file_bytes.saturating_add(self.cells().saturating_mul(self.decoded_bytes_per_cell + LOAD_BYTES_PER_CELL))
    }

    /// An estimate, from above, of the memory of `map info` on it.
    pub fn info_bytes(&self) -> u64 {
        self.file_bytes.saturating_add(self.cells().saturating_mul(self.decoded_bytes_per_cell + INFO_BYTES_PER_CELL))
    }
}

/// How much of a file the probe reads: headers are short.
const HEAD_BYTES: u64 = 4096;

/// The size of the map in `path` from its header (PNG `IHDR`, PGM header, MovingAI `height` and
/// `width` lines, or the image a ROS YAML names), reading at most a few KB and refusing what is
/// not a regular file. `Ok(None)` when the header cannot be read: the loader then reports why.
pub fn probe_map(path: &Path, options: &LoadOptions) -> Result<Option<MapExtent>, MapError> {
    let io = |err: std::io::Error| MapError::new(MapErrorKind::Io(err)).in_file(path);
    let extension = path.extension().map(|ext| ext.to_string_lossy().to_ascii_lowercase());
    match extension.as_deref() {
        Some("yaml" | "yml") => {
            let bytes = altruist_io::read_capped(path, altruist_io::MAX_SCENARIO_FILE_BYTES).map_err(io)?;
            let Ok(meta) = utf8_text(&bytes).and_then(parse_ros_yaml) else { return Ok(None) };
            let image = options.ros_image_override.clone().unwrap_or_else(|| meta.image_path(path));
            probe_image(&image)
        }
        Some("map") => {
            let file_bytes = altruist_io::regular_file_len(path).map_err(io)?;
            let head = altruist_io::read_head(path, HEAD_BYTES).map_err(io)?;
            Ok(movingai_size(&head).map(|(width, height)| MapExtent {
                width,
                height,
                decoded_bytes_per_cell: 0,
                file_bytes,
            }))
        }
        Some("png" | "pgm") => probe_image(path),
        _ => Ok(None),
    }
}

fn probe_image(path: &Path) -> Result<Option<MapExtent>, MapError> {
    let io = |err: std::io::Error| MapError::new(MapErrorKind::Io(err)).in_file(path);
    let file_bytes = altruist_io::regular_file_len(path).map_err(io)?;
    let head = altruist_io::read_head(path, HEAD_BYTES).map_err(io)?;
    let size = png_size(&head).or_else(|| pgm_size(&head));
    Ok(size.map(|(width, height, decoded_bytes_per_cell)| MapExtent {
        width,
        height,
        decoded_bytes_per_cell,
        file_bytes,
    }))
}

/// Width, height and decoded bytes per pixel from a PNG's `IHDR` chunk (the image crate expands
/// palettes to RGBA and keeps 16-bit samples).
fn png_size(head: &[u8]) -> Option<(u64, u64, u64)> {
    if head.get(..8)? != b"\x89PNG\r\n\x1a\n" || head.get(12..16)? != b"IHDR" {
        return None;
    }
    let word = |at: usize| head.get(at..at + 4).and_then(|b| b.try_into().ok()).map(u32::from_be_bytes);
    let (width, height) = (word(16)?, word(20)?);
    let depth = u64::from(*head.get(24)?);
    let channels = match head.get(25)? {
        0 => 1,
        2 => 3,
        3 | 6 => 4,
        4 => 2,
        _ => return None,
    };
    Some((u64::from(width), u64::from(height), channels * if depth == 16 { 2 } else { 1 }))
}

/// Width and height from a PGM header (`P2` or `P5`, `#` comments); samples are kept as `u16`.
fn pgm_size(head: &[u8]) -> Option<(u64, u64, u64)> {
    if !matches!(head.get(..2)?, b"P2" | b"P5") {
        return None;
    }
    let mut fields = Vec::new();
    let mut i = 2;
    while fields.len() < 2 {
        match head.get(i)? {
            b'#' => {
                while *head.get(i)? != b'\n' {
                    i += 1;
                }
            }
            b if b.is_ascii_whitespace() => i += 1,
            b if b.is_ascii_digit() => {
                let start = i;
                while head.get(i).is_some_and(u8::is_ascii_digit) {
                    i += 1;
                }
                fields.push(std::str::from_utf8(head.get(start..i)?).ok()?.parse::<u64>().ok()?);
            }
            _ => return None,
        }
    }
    Some((*fields.first()?, *fields.get(1)?, 2))
}

/// Width and height from the `height N` and `width N` lines of a MovingAI header.
fn movingai_size(head: &[u8]) -> Option<(u64, u64)> {
    let text = String::from_utf8_lossy(head);
    let (mut width, mut height) = (None, None);
    for line in text.lines().take(4) {
        let mut words = line.split_whitespace();
        match (words.next(), words.next().and_then(|n| n.parse::<u64>().ok())) {
            (Some("height"), Some(n)) => height = Some(n),
            (Some("width"), Some(n)) => width = Some(n),
            _ => {}
        }
    }
    Some((width?, height?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headers_give_sizes() {
        let mut png = b"\x89PNG\r\n\x1a\n\0\0\0\x0dIHDR".to_vec();
        png.extend_from_slice(&16384u32.to_be_bytes());
        png.extend_from_slice(&100u32.to_be_bytes());
        png.extend_from_slice(&[8, 0, 0, 0, 0]);
        assert_eq!(png_size(&png), Some((16384, 100, 1)));
        png[25] = 6;
        png[24] = 16;
        assert_eq!(png_size(&png), Some((16384, 100, 8)));
        assert_eq!(pgm_size(b"P5\n# made by hand\n640 480\n255\n"), Some((640, 480, 2)));
        assert_eq!(pgm_size(b"P2 3"), None);
        assert_eq!(movingai_size(b"type octile\nheight 2\nwidth 30000\nmap\n"), Some((30000, 2)));
        assert_eq!(movingai_size(b"type octile\nmap\n"), None);
    }

    #[test]
    fn estimates_grow_with_cells() {
        let e = MapExtent { width: 16384, height: 16384, decoded_bytes_per_cell: 1, file_bytes: 295_000 };
        assert_eq!(e.cells(), 1 << 28);
        assert_eq!(e.decode_bytes(), 295_000 + (1 << 28) * 2);
        assert_eq!(e.load_bytes(), 295_000 + (1 << 28) * 33);
        assert_eq!(e.info_bytes(), 295_000 + (1 << 28) * 11);
    }
}
