//! Typed errors: what went wrong ([`MapErrorKind`]), in which file and where ([`MapError`]).

use std::fmt;
use std::path::{Path, PathBuf};

/// A 1-based line and column (columns count characters, not bytes).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Position {
    /// 1-based line number.
    pub line: usize,
    /// 1-based column, in characters.
    pub column: usize,
}

impl Position {
    /// A position from 1-based line and column numbers.
    pub const fn new(line: usize, column: usize) -> Self {
        Self { line, column }
    }
}

/// A map that could not be read: the problem, plus the file and position it was found at.
///
/// Displayed compiler-style: `path:line:column: message`, `path: message`, `line L, column C: message`
/// (parsed from memory) or just `message`.
#[derive(Debug)]
pub struct MapError {
    file: Option<PathBuf>,
    position: Option<Position>,
    kind: MapErrorKind,
}

impl MapError {
    /// An error with no file or position yet.
    pub fn new(kind: MapErrorKind) -> Self {
        Self { file: None, position: None, kind }
    }

    /// An error at a position of the parsed text.
    pub fn at(kind: MapErrorKind, position: Position) -> Self {
        Self { file: None, position: Some(position), kind }
    }

    /// Names the file the error was found in (file-reading wrappers call this).
    #[must_use]
    pub fn in_file(mut self, file: impl Into<PathBuf>) -> Self {
        self.file = Some(file.into());
        self
    }

    /// The same error at `position` (for errors found before their position was known).
    pub(crate) fn located(mut self, position: Position) -> Self {
        self.position = Some(position);
        self
    }

    /// What went wrong.
    pub fn kind(&self) -> &MapErrorKind {
        &self.kind
    }

    /// The file the problem is in, when the input came from a file.
    pub fn file(&self) -> Option<&Path> {
        self.file.as_deref()
    }

    /// Line and column of the problem, for text formats.
    pub fn position(&self) -> Option<Position> {
        self.position
    }
}

impl fmt::Display for MapError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match (&self.file, self.position) {
            (Some(file), Some(pos)) => write!(f, "{}:{}:{}: {}", file.display(), pos.line, pos.column, self.kind),
            (Some(file), None) => write!(f, "{}: {}", file.display(), self.kind),
            (None, Some(pos)) => write!(f, "line {}, column {}: {}", pos.line, pos.column, self.kind),
            (None, None) => write!(f, "{}", self.kind),
        }
    }
}

impl std::error::Error for MapError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match &self.kind {
            MapErrorKind::Io(source) | MapErrorKind::RosImageIo { source, .. } => Some(source),
            _ => None,
        }
    }
}

impl From<MapErrorKind> for MapError {
    fn from(kind: MapErrorKind) -> Self {
        Self::new(kind)
    }
}

/// The part of a map's load that a memory estimate is for ([`MapErrorKind::OverMemory`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum MemoryStage {
    /// Decoding an image: its pixel buffer and the grid.
    Decoding,
    /// Reading a text map (MovingAI) into its grid.
    Reading,
    /// Loading the map and placing a scenario on it.
    Loading,
    /// `map info`: loading and describing it.
    Describing,
}

impl MemoryStage {
    /// What the width and height count.
    pub fn unit(self) -> &'static str {
        if self == MemoryStage::Decoding { "pixels" } else { "cells" }
    }
}

impl std::fmt::Display for MemoryStage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            MemoryStage::Decoding => "decoding",
            MemoryStage::Reading => "reading a map of",
            MemoryStage::Loading => "loading and placing a scenario on",
            MemoryStage::Describing => "describing a map of",
        })
    }
}

/// What is wrong with a map file. Messages are lower-case sentences without a final period.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MapErrorKind {
    /// The file could not be read.
    #[error("cannot read file: {0}")]
    Io(std::io::Error),
    /// Decoding or loading the map would take more memory than [`crate::LoadOptions::max_memory`]
    /// allows (estimated from its header, before the file is read or its pixels decoded).
    #[error(
        "{stage} {width} × {height} {} needs about {}; the memory budget is {} ({})",
        stage.unit(),
        altruist_io::budget::human_bytes(*.needed),
        altruist_io::budget::human_bytes(*.limit),
        .limit_source.as_deref().unwrap_or("LoadOptions::max_memory")
    )]
    OverMemory {
        /// What would take the memory.
        stage: MemoryStage,
        /// Columns, from the header.
        width: u64,
        /// Rows, from the header.
        height: u64,
        /// The estimate, bytes.
        needed: u64,
        /// The limit, bytes.
        limit: u64,
        /// Where the limit comes from ([`crate::LoadOptions::max_memory_source`]).
        limit_source: Option<Box<str>>,
    },
    /// The image named by a ROS YAML file could not be read.
    #[error("cannot read the image named in {}: {source}", yaml.display())]
    RosImageIo {
        /// The YAML file that names the image.
        yaml: PathBuf,
        /// The underlying read error.
        source: std::io::Error,
    },
    /// A text format held bytes that are not UTF-8.
    #[error("not valid UTF-8 text")]
    NotUtf8,
    /// [`crate::load_map`] was given a file whose extension it does not know.
    #[error(
        "unsupported map file extension {found}: expected .yaml or .yml (ROS), .map (MovingAI), .png or .pgm (image)"
    )]
    UnsupportedExtension {
        /// The extension as written (`.txt`), or `(none)`.
        found: String,
    },

    /// The ROS YAML file is outside the supported YAML subset or malformed.
    #[error("invalid YAML: {problem}")]
    YamlSyntax {
        /// What the parser could not accept.
        problem: String,
    },
    /// A required ROS YAML key is absent.
    #[error("missing required key `{key}`")]
    MissingKey {
        /// The missing key.
        key: &'static str,
    },
    /// A ROS YAML key is given twice.
    #[error("duplicate key `{key}` (first given on line {first_line})")]
    DuplicateKey {
        /// The repeated key.
        key: &'static str,
        /// Line of the first occurrence.
        first_line: usize,
    },
    /// A key or option has a value of the wrong type or out of range.
    #[error("`{key}` must be {expected}, found {found}")]
    InvalidValue {
        /// The key or option name.
        key: &'static str,
        /// What is accepted.
        expected: &'static str,
        /// What was found, as written.
        found: String,
    },
    /// `free_thresh` is above `occupied_thresh`.
    #[error("`free_thresh` ({free}) must not exceed `occupied_thresh` ({occupied})")]
    ThresholdOrder {
        /// The free threshold.
        free: f64,
        /// The occupied threshold.
        occupied: f64,
    },

    /// Image bytes are neither PNG nor PGM.
    #[error("unrecognised image format: expected PNG or PGM (P2/P5) data")]
    UnknownImageFormat,
    /// A PGM file starts with something other than `P2` or `P5`.
    #[error("bad PGM magic number {found}: expected P2 or P5")]
    PgmBadMagic {
        /// The first bytes, escaped, or `end of file`.
        found: String,
    },
    /// A PGM header field is missing or malformed.
    #[error("invalid PGM header: expected {expected}, found {found}")]
    PgmHeader {
        /// The field that was expected.
        expected: &'static str,
        /// What was there instead.
        found: String,
    },
    /// A PGM file ends before its pixel data does.
    #[error("truncated PGM: expected {expected} {unit}, found {found}")]
    PgmTruncated {
        /// How many units the header promises.
        expected: u64,
        /// How many are present.
        found: u64,
        /// `bytes of pixel data` (P5) or `pixel values` (P2).
        unit: &'static str,
    },
    /// A PGM pixel is larger than the header's maxval.
    #[error("PGM pixel value {value} exceeds maxval {maxval}")]
    PgmSampleTooLarge {
        /// The pixel value.
        value: u32,
        /// The header's maxval.
        maxval: u16,
    },
    /// The PNG decoder refused the data.
    #[error("invalid PNG: {message}")]
    Png {
        /// The decoder's message.
        message: String,
    },
    /// Declared size above [`crate::MAX_CELLS`].
    #[error("map of {width} x {height} cells exceeds the limit of {limit} cells")]
    TooLarge {
        /// Declared width.
        width: u64,
        /// Declared height.
        height: u64,
        /// The cell limit.
        limit: u64,
    },
    /// A map with no cells.
    #[error("map is empty ({width} x {height} cells)")]
    Empty {
        /// Width in cells.
        width: u64,
        /// Height in cells.
        height: u64,
    },

    /// A MovingAI header line is missing or wrong.
    #[error("expected `{expected}`, found {found}")]
    MovingAiHeader {
        /// The header line that was expected, e.g. `height <number>`.
        expected: &'static str,
        /// What was there, quoted, or `end of file`.
        found: String,
    },
    /// A map row does not have the map's width.
    #[error("row {row} has {found} cells, expected {expected}")]
    RowLength {
        /// 1-based row number (row 1 = top).
        row: usize,
        /// Cells in this row.
        found: usize,
        /// The map width.
        expected: usize,
    },
    /// The file ends before all declared rows.
    #[error("expected {expected} map rows, found {found}")]
    MissingRows {
        /// Rows declared by the header.
        expected: usize,
        /// Rows present.
        found: usize,
    },
    /// Non-blank text after the last map row.
    #[error("unexpected text after the last of the {rows} map rows")]
    TrailingText {
        /// Rows declared by the header.
        rows: usize,
    },
    /// A map character outside the format's alphabet.
    #[error("unknown map character {found:?}: expected {allowed}")]
    UnknownChar {
        /// The character found.
        found: char,
        /// The characters the format accepts.
        allowed: &'static str,
    },
}

/// The 1-based position of byte `offset` in `bytes` (columns count UTF-8 characters, invalid bytes as one).
pub(crate) fn position_of_offset(bytes: &[u8], offset: usize) -> Position {
    let prefix = bytes.get(..offset).unwrap_or(bytes);
    let line_start = prefix.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let line = 1 + prefix.iter().filter(|&&b| b == b'\n').count();
    let line_prefix = prefix.get(line_start..).unwrap_or_default();
    let column = 1 + String::from_utf8_lossy(line_prefix).chars().count();
    Position::new(line, column)
}

/// Decodes UTF-8 text, or fails at the position of the first invalid byte.
pub(crate) fn utf8_text(bytes: &[u8]) -> Result<&str, MapError> {
    std::str::from_utf8(bytes)
        .map_err(|err| MapError::at(MapErrorKind::NotUtf8, position_of_offset(bytes, err.valid_up_to())))
}

/// `"text"` quoted and shortened to 40 characters for messages.
pub(crate) fn quoted_excerpt(text: &str) -> String {
    const LIMIT: usize = 40;
    if text.chars().count() > LIMIT {
        let head: String = text.chars().take(LIMIT).collect();
        format!("{head:?}...")
    } else {
        format!("{text:?}")
    }
}
