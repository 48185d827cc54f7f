//! PGM bytes, straight to the greymap reader and through the plain-image path.
#![no_main]

use altruist_maps::{ImageOptions, parse_image_map, parse_pgm};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = parse_pgm(data);
    if let Ok(map) = parse_image_map(data, &ImageOptions::default()) {
        let _ = map.stats();
    }
});
