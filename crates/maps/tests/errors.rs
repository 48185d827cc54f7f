//! Errors from the file loaders: each names the file, and the line and column where that applies.

mod common;

use altruist_maps::{
    ImageOptions, LoadOptions, MapErrorKind, Position, load_image_map, load_map, load_movingai, load_ros,
};
use common::{ScratchDir, data};

const GOOD_YAML: &str =
    "image: map.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.25\n";

fn load_error(path: &std::path::Path) -> String {
    load_map(path, &LoadOptions::default()).unwrap_err().to_string()
}

#[test]
fn unsupported_extension() {
    let dir = ScratchDir::new("ext");
    let path = dir.write("notes.txt", "hello");
    assert_eq!(
        load_error(&path),
        format!(
            "{}: unsupported map file extension `.txt`: expected .yaml or .yml (ROS), .map (MovingAI), .png or .pgm (image)",
            path.display()
        )
    );
    let bare = dir.write("README", "");
    assert_eq!(
        load_error(&bare),
        format!(
            "{}: unsupported map file extension (none): expected .yaml or .yml (ROS), .map (MovingAI), .png or .pgm (image)",
            bare.display()
        )
    );
}

#[test]
fn upper_case_extension_is_accepted() {
    let dir = ScratchDir::new("upper");
    let path = dir.write("ROOM.MAP", std::fs::read(data("movingai/room-32-32-4.map")).unwrap());
    assert_eq!(load_map(&path, &LoadOptions::default()).unwrap().width, 32);
}

#[test]
fn missing_file() {
    let path = std::path::Path::new("/nonexistent/room.map");
    let err = load_movingai(path).unwrap_err();
    assert_eq!(err.to_string(), "/nonexistent/room.map: cannot read file: No such file or directory (os error 2)");
    assert!(matches!(err.kind(), MapErrorKind::Io(_)));
    assert_eq!(err.file(), Some(path));
}

#[test]
fn movingai_errors_name_file_line_and_column() {
    let dir = ScratchDir::new("movingai");
    let cases = [
        (
            "header.map",
            "type octile\nheight 2\nwidht 3\nmap\n...\n...\n",
            "3:1: expected `width <columns>`, found \"widht 3\"",
        ),
        ("long.map", "type octile\nheight 2\nwidth 3\nmap\n...\n....\n", "6:4: row 2 has 4 cells, expected 3"),
        (
            "short.map",
            "type octile\r\nheight 2\r\nwidth 3\r\nmap\r\n.\r\n...\r\n",
            "5:2: row 1 has 1 cells, expected 3",
        ),
        ("rows.map", "type octile\nheight 3\nwidth 3\nmap\n...\n", "6:1: expected 3 map rows, found 1"),
        (
            "char.map",
            "type octile\nheight 1\nwidth 3\nmap\n.#.\n",
            "5:2: unknown map character '#': expected `.`, `G`, `S` (passable) or `@`, `O`, `T`, `W` (blocked)",
        ),
    ];
    for (name, text, message) in cases {
        let path = dir.write(name, text);
        assert_eq!(load_error(&path), format!("{}:{message}", path.display()), "{name}");
    }
    let path = dir.write("latin1.map", b"type octile\nheight 1\nwidth 2\nmap\n.\xe9\n");
    let err = load_movingai(&path).unwrap_err();
    assert_eq!(err.to_string(), format!("{}:5:2: not valid UTF-8 text", path.display()));
    assert_eq!(err.position(), Some(Position::new(5, 2)));
}

#[test]
fn ros_yaml_errors_name_the_yaml_file() {
    let dir = ScratchDir::new("ros");
    dir.write("map.pgm", "P2 1 1 255 0");
    let cases = [
        ("missing.yaml", GOOD_YAML.replace("resolution: 0.05\n", ""), "missing required key `resolution`".to_owned()),
        (
            "negative.yaml",
            GOOD_YAML.replace("0.05", "-0.05"),
            "2:13: `resolution` must be a finite number greater than 0, found \"-0.05\"".to_owned(),
        ),
        (
            "zero.yaml",
            GOOD_YAML.replace("0.05", "0.0"),
            "2:13: `resolution` must be a finite number greater than 0, found \"0.0\"".to_owned(),
        ),
        (
            "origin.yaml",
            GOOD_YAML.replace("[0, 0, 0]", "[0, 0]"),
            "3:9: `origin` must be a sequence of 3 numbers [x, y, yaw], found a sequence of 2 items".to_owned(),
        ),
    ];
    for (name, text, message) in cases {
        let path = dir.write(name, text);
        let separator = if message.starts_with(char::is_numeric) { ":" } else { ": " };
        assert_eq!(load_error(&path), format!("{}{separator}{message}", path.display()), "{name}");
    }
    // Extra keys are ignored.
    let path = dir.write("extra.yaml", format!("{GOOD_YAML}elevation_image: e.pgm\nmin_height: -1.16\n"));
    assert_eq!(load_ros(&path, None).unwrap().width, 1);
}

#[test]
fn image_errors_name_the_image_file() {
    let dir = ScratchDir::new("image");
    dir.write("map.yaml", GOOD_YAML);
    let truncated = dir.write("map.pgm", b"P5\n# a comment\n4 3\n255\n\x00\x00\x00\x00\x00");
    let yaml = dir.path().join("map.yaml");
    assert_eq!(
        load_ros(&yaml, None).unwrap_err().to_string(),
        format!("{}: truncated PGM: expected 12 bytes of pixel data, found 5", truncated.display())
    );
    let magic = dir.write("magic.pgm", b"P6\n1 1\n255\n\x00\x00\x00");
    assert_eq!(load_error(&magic), format!("{}:1:1: bad PGM magic number \"P6\": expected P2 or P5", magic.display()));
    let png = dir.write("broken.png", b"\x89PNG\r\n\x1a\n\x00\x00");
    let err = load_image_map(&png, &ImageOptions::default()).unwrap_err();
    assert!(matches!(err.kind(), MapErrorKind::Png { .. }), "{err}");
    assert!(err.to_string().starts_with(&format!("{}: invalid PNG: ", png.display())), "{err}");
    let huge = dir.write("huge.pgm", b"P5 100000 100000 255\n");
    assert_eq!(
        load_error(&huge),
        format!("{}: map of 100000 x 100000 cells exceeds the limit of 268435456 cells", huge.display())
    );
}

/// Regression: found by `cargo fuzz run image` (crash-57f71175…, CRCs then fixed so that a normal
/// build reads it too): a palette PNG whose PLTE chunk is 14 bytes, not whole 3-byte entries, made
/// the png crate panic inside the decoder (png 0.18.1, transform/palette.rs:74). It must be an
/// error, found before the decoder runs.
#[test]
fn png_with_a_palette_of_partial_entries_is_an_error_not_a_panic() {
    let bytes = include_bytes!("regression-png-trns-panic.png");
    let err = altruist_maps::parse_image_map(bytes, &altruist_maps::ImageOptions::default()).unwrap_err();
    assert_eq!(err.to_string(), "invalid PNG: the PLTE chunk holds 14 bytes: expected 1 to 256 entries of 3 bytes");
}
