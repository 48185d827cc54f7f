//! Inline ASCII maps for scenario files: `.` free, `#` obstacle, and free marker cells `B` (base),
//! `M` (mine) and `S` (robot start area) whose positions are returned separately.
//!
//! Written for TOML multi-line strings, so each line may be indented and blank lines before the
//! first row and after the last are skipped; line and column numbers in errors count from the start
//! of the string.

use serde::{Deserialize, Serialize};

use crate::error::{MapError, MapErrorKind, Position};
use crate::{CellKind, GridMap, MapFormat, check_dimensions};

const ALLOWED: &str = "`.`, `#`, `B`, `M` or `S`";

/// An ASCII map: the grid plus its marker cells.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AsciiMap {
    /// The cells; markers are free cells. Resolution 1, origin (0, 0).
    pub grid: GridMap,
    /// `(marker, x, y_from_top)` for every `B`, `M` and `S`, in reading order.
    pub markers: Vec<(char, u32, u32)>,
}

impl AsciiMap {
    /// Positions `(x, y_from_top)` of one marker character, in reading order.
    pub fn positions_of(&self, marker: char) -> impl Iterator<Item = (u32, u32)> + '_ {
        self.markers.iter().filter(move |(c, _, _)| *c == marker).map(|&(_, x, y)| (x, y))
    }
}

/// Parses an ASCII map: `.` free, `#` obstacle, `B` (base), `M` (mine) and `S` (robot start area)
/// free cells returned in [`AsciiMap::markers`]. Rows must all have the same width; any other
/// character is an error with its line and column.
///
/// Made for TOML multi-line strings: lines may be indented (spaces or tabs, stripped along with
/// trailing ones) and blank lines before the first row and after the last are skipped; line and
/// column numbers count from the start of the string. Resolution 1, origin (0, 0).
pub fn parse_ascii(text: &str) -> Result<AsciiMap, MapError> {
    // (line number, column offset of the row's first character, row text)
    let mut rows: Vec<(usize, usize, &str)> = text
        .split('\n')
        .enumerate()
        .map(|(index, line)| {
            let line = line.strip_suffix('\r').unwrap_or(line);
            let row = line.trim_start_matches([' ', '\t']);
            let indent = line.len() - row.len(); // spaces and tabs are one byte and one column each
            (index + 1, indent, row.trim_end_matches([' ', '\t']))
        })
        .collect();
    while rows.last().is_some_and(|(_, _, row)| row.is_empty()) {
        rows.pop();
    }
    let first_row = rows.iter().position(|(_, _, row)| !row.is_empty()).unwrap_or(rows.len());
    let rows = rows.get(first_row..).unwrap_or_default();
    let Some(&(_, _, top_row)) = rows.first() else {
        return Err(MapError::new(MapErrorKind::Empty { width: 0, height: 0 }));
    };
    let width = top_row.chars().count();
    let height = rows.len();
    let (Ok(width_u32), Ok(height_u32)) = (u32::try_from(width), u32::try_from(height)) else {
        let kind = MapErrorKind::TooLarge { width: width as u64, height: height as u64, limit: crate::MAX_CELLS };
        return Err(MapError::new(kind));
    };
    let cell_count = check_dimensions(u64::from(width_u32), u64::from(height_u32))?;

    let mut cells = Vec::with_capacity(cell_count);
    let mut markers = Vec::new();
    for (y, &(line_number, indent, row)) in (0u32..).zip(rows) {
        let mut length = 0;
        for (x, c) in (0u32..).zip(row.chars()) {
            let position = Position::new(line_number, indent + x as usize + 1);
            if x as usize == width {
                let found = row.chars().count();
                let kind = MapErrorKind::RowLength { row: y as usize + 1, found, expected: width };
                return Err(MapError::at(kind, position));
            }
            let cell = match c {
                '.' => CellKind::Free,
                '#' => CellKind::Occupied,
                'B' | 'M' | 'S' => {
                    markers.push((c, x, y));
                    CellKind::Free
                }
                _ => return Err(MapError::at(MapErrorKind::UnknownChar { found: c, allowed: ALLOWED }, position)),
            };
            cells.push(cell);
            length += 1;
        }
        if length < width {
            let kind = MapErrorKind::RowLength { row: y as usize + 1, found: length, expected: width };
            return Err(MapError::at(kind, Position::new(line_number, indent + length + 1)));
        }
    }
    let grid = GridMap {
        width: width_u32,
        height: height_u32,
        resolution: 1.0,
        origin: [0.0, 0.0],
        cells,
        source: MapFormat::Ascii,
    };
    Ok(AsciiMap { grid, markers })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn error(text: &str) -> String {
        parse_ascii(text).unwrap_err().to_string()
    }

    #[test]
    fn markers_are_free_cells_reported_with_their_positions() {
        let map = parse_ascii("\n    #####\n    #B.M#\n    #S.S#\n    #####\n").unwrap();
        assert_eq!((map.grid.width, map.grid.height), (5, 4));
        assert_eq!(map.markers, vec![('B', 1, 1), ('M', 3, 1), ('S', 1, 2), ('S', 3, 2)]);
        assert_eq!(map.grid.get(1, 1), CellKind::Free);
        assert_eq!(map.grid.get(0, 1), CellKind::Occupied);
        assert_eq!(map.positions_of('S').collect::<Vec<_>>(), vec![(1, 2), (3, 2)]);
        let stats = map.grid.stats();
        assert_eq!((stats.free, stats.occupied, stats.regions, stats.largest_free_region), (6, 14, 1, 6));
    }

    #[test]
    fn unknown_character_gives_line_and_column_in_the_string() {
        assert_eq!(
            error("###\n  #x#\n###"),
            "line 2, column 4: unknown map character 'x': expected `.`, `#`, `B`, `M` or `S`"
        );
    }

    #[test]
    fn rows_of_different_length_are_refused() {
        assert_eq!(error("###\n####\n"), "line 2, column 4: row 2 has 4 cells, expected 3");
        assert_eq!(error("###\n##\n"), "line 2, column 3: row 2 has 2 cells, expected 3");
        assert_eq!(error("###\n\n###"), "line 2, column 1: row 2 has 0 cells, expected 3");
    }

    #[test]
    fn empty_text_is_refused() {
        assert_eq!(error(" \n\n"), "map is empty (0 x 0 cells)");
    }
}
