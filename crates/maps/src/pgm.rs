//! Netpbm greymap (PGM) reader: binary `P5` and ASCII `P2`, `#` comments anywhere in the header,
//! maxval up to 65535 (16-bit binary samples are big-endian, as the format defines).
//!
//! Hand-written rather than taken from `image` so that errors can say exactly what was expected
//! and found, and so that a header declaring a huge size fails before anything is allocated.

use crate::error::{MapError, MapErrorKind, Position, position_of_offset};
use crate::{MAX_CELLS, check_dimensions};

/// A decoded greymap: `width * height` samples in row-major order, row 0 at the top.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PgmImage {
    /// Columns.
    pub width: u32,
    /// Rows.
    pub height: u32,
    /// The white level: samples run from 0 (black) to `maxval` (white).
    pub maxval: u16,
    /// Grey values, `0..=maxval`.
    pub samples: Vec<u16>,
}

/// Parses PGM (`P5` binary or `P2` ASCII) bytes.
///
/// Header errors carry a line and column; a short raster reports how much data the header
/// promised and how much is there. Data after the first image is ignored.
pub fn parse_pgm(bytes: &[u8]) -> Result<PgmImage, MapError> {
    let mut reader = HeaderReader { bytes, offset: 0 };
    let binary = match bytes.get(..2) {
        Some(b"P5") => true,
        Some(b"P2") => false,
        _ => {
            let found = if bytes.is_empty() {
                "end of file".to_owned()
            } else {
                format!(
                    "\"{}\"",
                    bytes.iter().take(2).flat_map(|b| b.escape_ascii()).map(char::from).collect::<String>()
                )
            };
            return Err(MapError::at(MapErrorKind::PgmBadMagic { found }, Position::new(1, 1)));
        }
    };
    reader.offset = 2;
    match reader.peek() {
        Some(byte) if byte.is_ascii_whitespace() || byte == b'#' => {}
        other => {
            let found = other.map_or_else(|| "end of file".to_owned(), |b| format!("\"{}\"", b.escape_ascii()));
            let kind = MapErrorKind::PgmHeader { expected: "whitespace after the magic number", found };
            return Err(MapError::at(kind, Position::new(1, 3)));
        }
    }
    let width = reader.header_number("the width")?;
    let height = reader.header_number("the height")?;
    let maxval = reader.header_number("maxval")?;
    let maxval = match u16::try_from(maxval) {
        Ok(maxval) if maxval > 0 => maxval,
        _ => {
            let kind = MapErrorKind::PgmHeader { expected: "maxval between 1 and 65535", found: maxval.to_string() };
            return Err(MapError::at(kind, reader.last_token_position()));
        }
    };
    let cell_count = check_dimensions(u64::from(width), u64::from(height))?;
    if binary {
        reader.single_whitespace_after_maxval()?;
        read_binary_raster(reader.rest(), width, height, maxval, cell_count)
    } else {
        read_ascii_raster(bytes, reader.offset, width, height, maxval, cell_count)
    }
}

/// Reads whitespace- and comment-separated decimal header fields.
struct HeaderReader<'a> {
    bytes: &'a [u8],
    offset: usize,
}

impl HeaderReader<'_> {
    fn peek(&self) -> Option<u8> {
        self.bytes.get(self.offset).copied()
    }

    fn rest(&self) -> &[u8] {
        self.bytes.get(self.offset..).unwrap_or_default()
    }

    fn skip_whitespace_and_comments(&mut self) {
        while let Some(byte) = self.peek() {
            if byte.is_ascii_whitespace() {
                self.offset += 1;
            } else if byte == b'#' {
                self.skip_comment();
            } else {
                break;
            }
        }
    }

    /// Skips from `#` to the end of the line, leaving the line break in place.
    fn skip_comment(&mut self) {
        while let Some(byte) = self.peek() {
            if byte == b'\n' || byte == b'\r' {
                break;
            }
            self.offset += 1;
        }
    }

    fn header_number(&mut self, field: &'static str) -> Result<u32, MapError> {
        self.skip_whitespace_and_comments();
        let start = self.offset;
        let (value, end) = read_decimal(self.bytes, start);
        self.offset = end;
        let position = position_of_offset(self.bytes, start);
        match value {
            DecimalRead::Value(value) => Ok(value),
            DecimalRead::Overflow => {
                let kind = MapErrorKind::PgmHeader { expected: field, found: "a number above 4294967295".to_owned() };
                Err(MapError::at(kind, position))
            }
            DecimalRead::NotANumber => {
                let found = match self.bytes.get(start) {
                    None => "end of file".to_owned(),
                    Some(&byte) => format!("\"{}\"", byte.escape_ascii()),
                };
                Err(MapError::at(MapErrorKind::PgmHeader { expected: field, found }, position))
            }
        }
    }

    fn last_token_position(&self) -> Position {
        let start = self
            .bytes
            .get(..self.offset)
            .map_or(0, |head| head.iter().rposition(|b| !b.is_ascii_digit()).map_or(0, |i| i + 1));
        position_of_offset(self.bytes, start)
    }

    /// P5: exactly one whitespace byte separates maxval from the raster; a comment may sit before it.
    fn single_whitespace_after_maxval(&mut self) -> Result<(), MapError> {
        if self.peek() == Some(b'#') {
            self.skip_comment();
        }
        match self.peek() {
            Some(byte) if byte.is_ascii_whitespace() => {
                self.offset += 1;
                Ok(())
            }
            other => {
                let found = other.map_or_else(|| "end of file".to_owned(), |b| format!("\"{}\"", b.escape_ascii()));
                let kind = MapErrorKind::PgmHeader { expected: "whitespace after maxval", found };
                Err(MapError::at(kind, position_of_offset(self.bytes, self.offset)))
            }
        }
    }
}

enum DecimalRead {
    Value(u32),
    Overflow,
    NotANumber,
}

/// Reads ASCII digits from `start`; returns the value and the offset after the digits.
fn read_decimal(bytes: &[u8], start: usize) -> (DecimalRead, usize) {
    let mut end = start;
    let mut value: Option<u32> = Some(0);
    while let Some(&byte) = bytes.get(end) {
        if !byte.is_ascii_digit() {
            break;
        }
        value = value.and_then(|v| v.checked_mul(10)).and_then(|v| v.checked_add(u32::from(byte - b'0')));
        end += 1;
    }
    let read = match value {
        _ if end == start => DecimalRead::NotANumber,
        Some(value) => DecimalRead::Value(value),
        None => DecimalRead::Overflow,
    };
    (read, end)
}

fn read_binary_raster(
    raster: &[u8],
    width: u32,
    height: u32,
    maxval: u16,
    cell_count: usize,
) -> Result<PgmImage, MapError> {
    let bytes_per_sample: usize = if maxval < 256 { 1 } else { 2 };
    let needed = cell_count.checked_mul(bytes_per_sample).ok_or_else(|| too_large(width, height))?;
    let Some(data) = raster.get(..needed) else {
        let kind = MapErrorKind::PgmTruncated {
            expected: needed as u64,
            found: raster.len() as u64,
            unit: "bytes of pixel data",
        };
        return Err(MapError::new(kind));
    };
    let samples: Vec<u16> = if bytes_per_sample == 1 {
        data.iter().map(|&b| u16::from(b)).collect()
    } else {
        data.chunks_exact(2).filter_map(|pair| <[u8; 2]>::try_from(pair).ok()).map(u16::from_be_bytes).collect()
    };
    if let Some(&value) = samples.iter().find(|&&value| value > maxval) {
        return Err(MapError::new(MapErrorKind::PgmSampleTooLarge { value: u32::from(value), maxval }));
    }
    Ok(PgmImage { width, height, maxval, samples })
}

fn read_ascii_raster(
    bytes: &[u8],
    start: usize,
    width: u32,
    height: u32,
    maxval: u16,
    cell_count: usize,
) -> Result<PgmImage, MapError> {
    let mut reader = HeaderReader { bytes, offset: start };
    // Grown as values are read: memory follows the input size, not the declared size.
    let mut samples = Vec::new();
    while samples.len() < cell_count {
        reader.skip_whitespace_and_comments();
        let value_start = reader.offset;
        if reader.peek().is_none() {
            let kind = MapErrorKind::PgmTruncated {
                expected: cell_count as u64,
                found: samples.len() as u64,
                unit: "pixel values",
            };
            return Err(MapError::new(kind));
        }
        let (value, end) = read_decimal(bytes, value_start);
        reader.offset = end;
        let position = position_of_offset(bytes, value_start);
        let value = match value {
            DecimalRead::Value(value) => value,
            DecimalRead::Overflow => u32::MAX,
            DecimalRead::NotANumber => {
                let found = bytes.get(value_start).map_or(String::new(), |b| format!("\"{}\"", b.escape_ascii()));
                let kind = MapErrorKind::PgmHeader { expected: "a pixel value", found };
                return Err(MapError::at(kind, position));
            }
        };
        match u16::try_from(value) {
            Ok(sample) if sample <= maxval => samples.push(sample),
            _ => return Err(MapError::at(MapErrorKind::PgmSampleTooLarge { value, maxval }, position)),
        }
    }
    Ok(PgmImage { width, height, maxval, samples })
}

fn too_large(width: u32, height: u32) -> MapError {
    MapError::new(MapErrorKind::TooLarge { width: u64::from(width), height: u64::from(height), limit: MAX_CELLS })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message(bytes: &[u8]) -> String {
        match parse_pgm(bytes) {
            Ok(image) => panic!("expected an error, parsed {image:?}"),
            Err(err) => err.to_string(),
        }
    }

    #[test]
    fn binary_pgm_with_comments_in_the_header() {
        let image =
            parse_pgm(b"P5\n# made by hand\n3 # width\n2\n# maxval next\n255\n\x00\x10\xff\x01\x02\x03").unwrap();
        assert_eq!((image.width, image.height, image.maxval), (3, 2, 255));
        assert_eq!(image.samples, vec![0, 16, 255, 1, 2, 3]);
    }

    #[test]
    fn sixteen_bit_binary_samples_are_big_endian() {
        let image = parse_pgm(b"P5 2 1 65535\n\x01\x02\xff\xff").unwrap();
        assert_eq!((image.maxval, image.samples), (65535, vec![0x0102, 0xffff]));
    }

    #[test]
    fn ascii_pgm() {
        let image = parse_pgm(b"P2\n# c\n2 2\n15\n0 15\n# inside the raster\n7\n8").unwrap();
        assert_eq!(image.samples, vec![0, 15, 7, 8]);
    }

    #[test]
    fn bad_magic_is_refused() {
        assert_eq!(
            message(b"P6\n1 1\n255\n\x00\x00\x00"),
            "line 1, column 1: bad PGM magic number \"P6\": expected P2 or P5"
        );
        assert_eq!(message(b""), "line 1, column 1: bad PGM magic number end of file: expected P2 or P5");
        assert_eq!(message(b"\x89P"), "line 1, column 1: bad PGM magic number \"\\x89P\": expected P2 or P5");
    }

    #[test]
    fn magic_number_must_be_followed_by_whitespace() {
        assert_eq!(
            message(b"P54 4 255\n"),
            "line 1, column 3: invalid PGM header: expected whitespace after the magic number, found \"4\""
        );
        assert_eq!(
            message(b"P5"),
            "line 1, column 3: invalid PGM header: expected whitespace after the magic number, found end of file"
        );
        assert!(parse_pgm(b"P5#comment\n1 1 255\n\x07").is_ok());
    }

    #[test]
    fn truncated_binary_raster_says_expected_and_found() {
        assert_eq!(message(b"P5\n4 3\n255\n\x00\x00\x00"), "truncated PGM: expected 12 bytes of pixel data, found 3");
        assert_eq!(message(b"P5\n2 1\n300\n\x00\x00\x00"), "truncated PGM: expected 4 bytes of pixel data, found 3");
    }

    #[test]
    fn truncated_ascii_raster_says_expected_and_found() {
        assert_eq!(message(b"P2 2 2 255 1 2 3"), "truncated PGM: expected 4 pixel values, found 3");
    }

    #[test]
    fn header_errors_have_positions() {
        assert_eq!(
            message(b"P5\n12 x\n255\n"),
            "line 2, column 4: invalid PGM header: expected the height, found \"x\""
        );
        assert_eq!(message(b"P5\n1 1"), "line 2, column 4: invalid PGM header: expected maxval, found end of file");
        assert_eq!(
            message(b"P5 1 1 0\n\x00"),
            "line 1, column 8: invalid PGM header: expected maxval between 1 and 65535, found 0"
        );
        assert_eq!(
            message(b"P5 1 1 65536\n\x00"),
            "line 1, column 8: invalid PGM header: expected maxval between 1 and 65535, found 65536"
        );
        assert_eq!(
            message(b"P5 1 1 255"),
            "line 1, column 11: invalid PGM header: expected whitespace after maxval, found end of file"
        );
        assert_eq!(
            message(b"P5 99999999999 1 255\n"),
            "line 1, column 4: invalid PGM header: expected the width, found a number above 4294967295"
        );
    }

    #[test]
    fn pixel_above_maxval_is_refused() {
        assert_eq!(message(b"P2 2 1 10\n3 11"), "line 2, column 3: PGM pixel value 11 exceeds maxval 10");
        assert_eq!(message(b"P5 1 1 10\n\x0b"), "PGM pixel value 11 exceeds maxval 10");
    }

    #[test]
    fn huge_declared_size_fails_before_allocating() {
        assert_eq!(
            message(b"P5 4294967295 4294967295 255\n\x00"),
            "map of 4294967295 x 4294967295 cells exceeds the limit of 268435456 cells"
        );
        // Under the cell limit but far more than the input holds: truncated, not an allocation.
        assert_eq!(
            message(b"P5 16384 16384 255\n\x00"),
            "truncated PGM: expected 268435456 bytes of pixel data, found 1"
        );
        assert_eq!(message(b"P2 16384 16384 255\n0"), "truncated PGM: expected 268435456 pixel values, found 1");
    }

    #[test]
    fn zero_sized_image_is_refused() {
        assert_eq!(message(b"P5 0 5 255\n"), "map is empty (0 x 5 cells)");
    }
}
