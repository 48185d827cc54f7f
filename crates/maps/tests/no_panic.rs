//! Property tests: any input gives `Ok` or `Err`, never a panic; well-formed generated maps parse
//! to the declared size and their statistics add up.

use altruist_maps::{
    GridMap, ImageOptions, parse_ascii, parse_image_map, parse_movingai, parse_pgm, parse_ros, parse_ros_yaml,
};
use proptest::prelude::*;

const PNG_SIGNATURE: &[u8] = b"\x89PNG\r\n\x1a\n";

fn check_stats(map: &GridMap) {
    let stats = map.stats();
    assert_eq!(stats.free + stats.occupied + stats.unknown, map.cells.len());
    assert_eq!(map.cells.len(), map.width as usize * map.height as usize);
    assert!(stats.largest_free_region <= stats.free);
    assert!(stats.regions <= stats.free);
    assert_eq!(stats.regions == 0, stats.free == 0);
}

/// Lines that look like ROS YAML, to get past the first syntax checks.
fn yamlish_line() -> impl Strategy<Value = String> {
    let key = prop::sample::select(vec![
        "image",
        "resolution",
        "origin",
        "negate",
        "occupied_thresh",
        "free_thresh",
        "mode",
        "extra",
        "- ",
        "  ",
        "---",
    ]);
    let value = prop::sample::select(vec![
        "x.pgm",
        "0.05",
        "-1",
        "[0, 0, 0]",
        "[1,",
        "'q'",
        "\"e\\\"",
        "true",
        "raw",
        "scale",
        "{a: 1}",
        "|",
        "# c",
        "",
        "1e999",
        "[[1]]",
        "~",
    ]);
    (key, value, any::<bool>()).prop_map(|(k, v, colon)| if colon { format!("{k}: {v}") } else { format!("{k}{v}") })
}

fn pgm_header() -> impl Strategy<Value = Vec<u8>> {
    (prop::sample::select(vec!["P5", "P2"]), 0u32..6, 0u32..6, prop::sample::select(vec![1u32, 15, 255, 256, 65535]))
        .prop_map(|(magic, w, h, max)| format!("{magic}\n# c\n{w} {h}\n{max}\n").into_bytes())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn ros_yaml_any_text(text in "(?s).{0,300}") {
        let _ = parse_ros_yaml(&text);
    }

    #[test]
    fn ros_yaml_structured_lines(lines in prop::collection::vec(yamlish_line(), 0..12)) {
        let _ = parse_ros_yaml(&lines.join("\n"));
    }

    #[test]
    fn ros_yaml_and_image_any_bytes(yaml in prop::collection::vec(any::<u8>(), 0..200), image in prop::collection::vec(any::<u8>(), 0..200)) {
        let _ = parse_ros(&String::from_utf8_lossy(&yaml), &image);
    }

    #[test]
    fn pgm_any_bytes(bytes in prop::collection::vec(any::<u8>(), 0..300)) {
        let _ = parse_pgm(&bytes);
        if let Ok(map) = parse_image_map(&bytes, &ImageOptions::default()) { check_stats(&map); }
    }

    #[test]
    fn pgm_valid_header_then_any_bytes(header in pgm_header(), body in prop::collection::vec(any::<u8>(), 0..200)) {
        let bytes = [header, body].concat();
        if let Ok(image) = parse_pgm(&bytes) {
            prop_assert_eq!(image.samples.len(), image.width as usize * image.height as usize);
            prop_assert!(image.samples.iter().all(|&s| s <= image.maxval));
        }
        let yaml = "image: x\nresolution: 1\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.2\nmode: scale";
        if let Ok(map) = parse_ros(yaml, &bytes) { check_stats(&map); }
    }

    #[test]
    fn png_any_bytes(body in prop::collection::vec(any::<u8>(), 0..400)) {
        let _ = parse_image_map(&body, &ImageOptions::default());
        let bytes = [PNG_SIGNATURE, &body].concat();
        if let Ok(map) = parse_image_map(&bytes, &ImageOptions::default()) { check_stats(&map); }
    }

    #[test]
    fn movingai_any_text(text in "(?s).{0,300}") {
        let _ = parse_movingai(&text);
        let _ = parse_movingai(&format!("type octile\nheight 3\nwidth 3\nmap\n{text}"));
    }

    #[test]
    fn movingai_generated_maps_parse(width in 1u32..12, rows in prop::collection::vec("[.GS@OTW]{11}", 1..12), crlf in any::<bool>()) {
        let eol = if crlf { "\r\n" } else { "\n" };
        let body: Vec<&str> = rows.iter().map(|row| &row[..width as usize]).collect();
        let text = format!("type octile{eol}height {}{eol}width {width}{eol}map{eol}{}{eol}", body.len(), body.join(eol));
        let map = parse_movingai(&text).unwrap();
        prop_assert_eq!((map.width, map.height as usize), (width, body.len()));
        check_stats(&map);
    }

    #[test]
    fn ascii_any_text(text in "(?s).{0,300}") {
        let _ = parse_ascii(&text);
    }

    #[test]
    fn ascii_generated_maps_parse(rows in prop::collection::vec("[.#BMS]{7}", 1..10)) {
        let map = parse_ascii(&rows.join("\n")).unwrap();
        let marker_count = rows.concat().chars().filter(|c| matches!(c, 'B' | 'M' | 'S')).count();
        prop_assert_eq!(map.markers.len(), marker_count);
        check_stats(&map.grid);
    }
}
