//! ROS map: YAML text and image bytes from one input. The first two bytes (little-endian) give the
//! YAML length; the rest after the YAML is the image. Metadata that fails to parse is replaced by a
//! valid one (mode and negate picked by the first byte) so the image path is always exercised.
#![no_main]

use altruist_maps::{RosMapMeta, RosMode, parse_ros_yaml, ros_grid_from_image};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((length, rest)) = data.split_first_chunk::<2>() else { return };
    let yaml_length = usize::from(u16::from_le_bytes(*length)).min(rest.len());
    let (yaml, image) = rest.split_at(yaml_length);
    let meta = parse_ros_yaml(&String::from_utf8_lossy(yaml)).unwrap_or_else(|_| {
        let selector = length[0];
        RosMapMeta {
            image: "fuzz.pgm".to_owned(),
            resolution: 0.05,
            origin: [0.0, 0.0, 0.0],
            negate: selector & 4 != 0,
            occupied_thresh: 0.65,
            free_thresh: 0.196,
            mode: match selector % 3 {
                0 => RosMode::Trinary,
                1 => RosMode::Scale,
                _ => RosMode::Raw,
            },
        }
    });
    if let Ok(map) = ros_grid_from_image(&meta, image) {
        let _ = map.stats();
    }
});
