//! Inline ASCII map text.
#![no_main]

use altruist_maps::parse_ascii;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(map) = parse_ascii(&String::from_utf8_lossy(data)) {
        let _ = map.grid.stats();
    }
});
