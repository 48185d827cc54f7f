//! MovingAI benchmark grids (`.map`): `type octile`, `height H`, `width W`, `map`, then H rows of W
//! characters, (0, 0) at the upper left.
//!
//! `.`, `G` (ground) and `S` (swamp) are passable; `@`, `O` (out of bounds), `T` (trees) and `W`
//! (water, passable only from water) are blocked for ground robots.

use std::path::Path;

use crate::error::{MapError, MapErrorKind, Position, quoted_excerpt, utf8_text};
use crate::{CellKind, GridMap, MapFormat, check_dimensions};

const ALLOWED: &str = "`.`, `G`, `S` (passable) or `@`, `O`, `T`, `W` (blocked)";

fn cell_of(c: char) -> Option<CellKind> {
    match c {
        '.' | 'G' | 'S' => Some(CellKind::Free),
        '@' | 'O' | 'T' | 'W' => Some(CellKind::Occupied),
        _ => None,
    }
}

/// Parses MovingAI `.map` text: `type octile`, `height H`, `width W`, `map`, then H rows of W
/// characters. `.`, `G` (ground) and `S` (swamp) are free; `@`, `O` (out of bounds), `T` (trees) and
/// `W` (water) are occupied for ground robots. Resolution 1, origin (0, 0).
///
/// Lines may end in `\r\n`; a final newline and blank lines after the last row are accepted. Errors
/// carry the 1-based line and column.
pub fn parse_movingai(text: &str) -> Result<GridMap, MapError> {
    let mut lines: Vec<&str> = text.split('\n').map(|line| line.strip_suffix('\r').unwrap_or(line)).collect();
    if text.is_empty() || text.ends_with('\n') {
        lines.pop(); // nothing follows the final newline
    }
    let line_at = |index: usize, expected: &'static str| -> Result<&str, MapError> {
        lines.get(index).copied().ok_or_else(|| {
            let kind = MapErrorKind::MovingAiHeader { expected, found: "end of file".to_owned() };
            MapError::at(kind, Position::new(index + 1, 1))
        })
    };
    let header_error = |expected: &'static str, index: usize, line: &str| {
        MapError::at(
            MapErrorKind::MovingAiHeader { expected, found: quoted_excerpt(line) },
            Position::new(index + 1, 1),
        )
    };
    let size_line = |index: usize, name: &'static str, expected: &'static str| -> Result<u32, MapError> {
        let line = line_at(index, expected)?;
        match line.split_whitespace().collect::<Vec<_>>().as_slice() {
            [key, value] if *key == name => value.parse::<u32>().map_err(|_| header_error(expected, index, line)),
            _ => Err(header_error(expected, index, line)),
        }
    };

    let type_line = line_at(0, "type octile")?;
    if type_line.split_whitespace().collect::<Vec<_>>() != ["type", "octile"] {
        return Err(header_error("type octile", 0, type_line));
    }
    let height = size_line(1, "height", "height <rows>")?;
    let width = size_line(2, "width", "width <columns>")?;
    let map_line = line_at(3, "map")?;
    if map_line.trim_end() != "map" {
        return Err(header_error("map", 3, map_line));
    }
    let cell_count =
        check_dimensions(u64::from(width), u64::from(height)).map_err(|err| err.located(Position::new(2, 1)))?;

    let width_cells = width as usize;
    let rows = height as usize;
    let row_lines = lines.get(HEADER_LINES..).unwrap_or_default();
    // Reserve no more than the text can hold: memory follows the input, not the declared size.
    let mut cells = Vec::with_capacity(cell_count.min(text.len()));
    for (row_index, line) in row_lines.iter().enumerate() {
        let line_number = HEADER_LINES + row_index + 1;
        if row_index < rows {
            read_row(line, line_number, row_index + 1, width_cells, &mut cells)?;
        } else if !line.trim().is_empty() {
            return Err(MapError::at(MapErrorKind::TrailingText { rows }, Position::new(line_number, 1)));
        }
    }
    if row_lines.len() < rows {
        let kind = MapErrorKind::MissingRows { expected: rows, found: row_lines.len() };
        return Err(MapError::at(kind, Position::new(HEADER_LINES + row_lines.len() + 1, 1)));
    }
    Ok(GridMap { width, height, resolution: 1.0, origin: [0.0, 0.0], cells, source: MapFormat::MovingAi })
}

/// `type`, `height`, `width` and `map`.
const HEADER_LINES: usize = 4;

fn read_row(
    line: &str,
    line_number: usize,
    row: usize,
    width: usize,
    cells: &mut Vec<CellKind>,
) -> Result<(), MapError> {
    let mut length = 0;
    for (column, c) in line.chars().enumerate() {
        if column == width {
            let found = line.chars().count();
            let kind = MapErrorKind::RowLength { row, found, expected: width };
            return Err(MapError::at(kind, Position::new(line_number, width + 1)));
        }
        let Some(cell) = cell_of(c) else {
            let kind = MapErrorKind::UnknownChar { found: c, allowed: ALLOWED };
            return Err(MapError::at(kind, Position::new(line_number, column + 1)));
        };
        cells.push(cell);
        length += 1;
    }
    if length < width {
        let kind = MapErrorKind::RowLength { row, found: length, expected: width };
        return Err(MapError::at(kind, Position::new(line_number, length + 1)));
    }
    Ok(())
}

/// Reads and parses a MovingAI `.map` file.
pub fn load_movingai(path: impl AsRef<Path>) -> Result<GridMap, MapError> {
    let path = path.as_ref();
    let bytes = altruist_io::read_capped(path, altruist_io::MAX_MAP_FILE_BYTES)
        .map_err(|err| MapError::new(MapErrorKind::Io(err)).in_file(path))?;
    utf8_text(&bytes).and_then(parse_movingai).map_err(|err| err.in_file(path))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn error(text: &str) -> String {
        parse_movingai(text).unwrap_err().to_string()
    }

    #[test]
    fn parses_all_terrain_characters_with_crlf_and_no_final_newline() {
        let grid = parse_movingai("type octile\r\nheight 2\r\nwidth 4\r\nmap\r\n.G@O\r\nTSW.").unwrap();
        use CellKind::{Free as F, Occupied as X};
        assert_eq!((grid.width, grid.height), (4, 2));
        assert_eq!(grid.cells, vec![F, F, X, X, X, F, X, F]);
        assert_eq!((grid.resolution, grid.origin, grid.source), (1.0, [0.0, 0.0], MapFormat::MovingAi));
    }

    #[test]
    fn trailing_blank_lines_are_accepted() {
        assert!(parse_movingai("type octile\nheight 1\nwidth 1\nmap\n.\n\n\n").is_ok());
    }

    #[test]
    fn wrong_header_lines_are_refused_with_their_line() {
        assert_eq!(
            error("type tile\nheight 1\nwidth 1\nmap\n."),
            "line 1, column 1: expected `type octile`, found \"type tile\""
        );
        assert_eq!(
            error("type octile\nwidth 1\nheight 1\nmap\n."),
            "line 2, column 1: expected `height <rows>`, found \"width 1\""
        );
        assert_eq!(
            error("type octile\nheight 1\nwidth -1\nmap\n."),
            "line 3, column 1: expected `width <columns>`, found \"width -1\""
        );
        assert_eq!(error("type octile\nheight 1\nwidth 1\nmop\n."), "line 4, column 1: expected `map`, found \"mop\"");
        assert_eq!(error("type octile\nheight 1\n"), "line 3, column 1: expected `width <columns>`, found end of file");
        assert_eq!(error(""), "line 1, column 1: expected `type octile`, found end of file");
    }

    #[test]
    fn row_of_the_wrong_length_gives_line_and_column() {
        let long = "type octile\nheight 2\nwidth 3\nmap\n...\n....\n";
        assert_eq!(error(long), "line 6, column 4: row 2 has 4 cells, expected 3");
        let short = "type octile\nheight 2\nwidth 3\nmap\n..\n...\n";
        assert_eq!(error(short), "line 5, column 3: row 1 has 2 cells, expected 3");
    }

    #[test]
    fn missing_rows_and_trailing_text() {
        assert_eq!(
            error("type octile\nheight 3\nwidth 1\nmap\n.\n.\n"),
            "line 7, column 1: expected 3 map rows, found 2"
        );
        assert_eq!(
            error("type octile\nheight 1\nwidth 1\nmap\n.\n@\n"),
            "line 6, column 1: unexpected text after the last of the 1 map rows"
        );
    }

    #[test]
    fn unknown_character_gives_line_and_column() {
        assert_eq!(
            error("type octile\nheight 1\nwidth 3\nmap\n.x.\n"),
            "line 5, column 2: unknown map character 'x': expected `.`, `G`, `S` (passable) or `@`, `O`, `T`, `W` (blocked)"
        );
    }

    #[test]
    fn empty_and_huge_sizes_are_refused_without_allocating() {
        assert_eq!(error("type octile\nheight 0\nwidth 3\nmap\n"), "line 2, column 1: map is empty (3 x 0 cells)");
        assert_eq!(
            error("type octile\nheight 4000000000\nwidth 4000000000\nmap\n."),
            "line 2, column 1: map of 4000000000 x 4000000000 cells exceeds the limit of 268435456 cells"
        );
        assert_eq!(
            error("type octile\nheight 16384\nwidth 16384\nmap\n"),
            "line 5, column 1: expected 16384 map rows, found 0"
        );
    }
}
