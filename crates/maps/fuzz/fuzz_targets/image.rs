//! Plain image bytes (PNG seeds; PGM is sniffed too).
#![no_main]

use altruist_maps::{ImageOptions, parse_image_map};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(map) = parse_image_map(data, &ImageOptions::default()) {
        let _ = map.stats();
    }
});
