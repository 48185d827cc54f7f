//! The size of a built-in map, known from its [`MapSpec`] without building it: for the caps of a
//! server, a memory budget, or a page that lays out a world before its raster arrives.

use crate::scenario::{EXTRACTOR_TILE, MapSpec};

impl MapSpec {
    /// Width and height in cells of the raster this spec builds (as [`crate::builtin_raster`]
    /// does), in `u64` so that no size overflows; `None` for a map file, whose size is known only
    /// once it is loaded.
    pub fn grid_size(&self) -> Option<(u64, u64)> {
        match self {
            MapSpec::Extractor { tiles_x, tiles_y } => {
                let (tw, th) = EXTRACTOR_TILE;
                Some((u64::from(*tiles_x) * u64::from(tw), u64::from(*tiles_y) * u64::from(th)))
            }
            MapSpec::Corridor { length, width } => Some((u64::from(*length) + 2, u64::from(*width) + 2)),
            MapSpec::Ascii { rows, .. } => {
                Some((rows.first().map_or(0, |r| r.chars().count() as u64), rows.len() as u64))
            }
            MapSpec::File { .. } => None,
        }
    }

    /// Cells of the raster this spec builds, `None` for a map file.
    pub fn cells(&self) -> Option<u64> {
        self.grid_size().map(|(w, h)| w.saturating_mul(h))
    }
}

#[cfg(test)]
mod tests {
    use crate::{MapSpec, Scenario, builtin_raster};

    #[test]
    fn sizes_match_the_built_rasters() {
        let ascii = MapSpec::Ascii { rows: vec!["..#.".into(), "....".into(), "#...".into()], cell_size: 1.0 };
        let mut specs: Vec<MapSpec> =
            Scenario::builtin_names().iter().map(|n| Scenario::builtin(n).unwrap().world.map).collect();
        specs.extend([
            MapSpec::Extractor { tiles_x: 2, tiles_y: 3 },
            MapSpec::Corridor { length: 31, width: 3 },
            ascii,
        ]);
        for spec in specs {
            let r = builtin_raster(&spec).unwrap().unwrap();
            assert_eq!(spec.grid_size(), Some((r.width() as u64, r.height() as u64)), "{spec:?}");
        }
        assert_eq!(MapSpec::Extractor { tiles_x: 2, tiles_y: 3 }.grid_size(), Some((320, 300)));
        assert_eq!(MapSpec::Corridor { length: 31, width: 3 }.cells(), Some(33 * 5));
        // Beyond u32 without overflow.
        assert_eq!(MapSpec::Extractor { tiles_x: 65_536, tiles_y: 65_536 }.cells(), Some(65_536 * 160 * 65_536 * 100));
        assert_eq!(MapSpec::File { file: "m.yaml".into() }.grid_size(), None);
    }
}
