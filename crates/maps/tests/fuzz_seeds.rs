//! The committed fuzz seeds (`fuzz/seeds/<target>/`) are well-formed maps and scenarios, except
//! those named `truncated*` or `bad*`: checks the seeds keep steering the fuzzers into the parsers'
//! success paths.

use std::path::Path;

use altruist_maps::{
    ImageOptions, parse_ascii, parse_image_map, parse_movingai, parse_pgm, parse_ros_yaml, ros_grid_from_image,
};

fn seeds(target: &str) -> Vec<(String, Vec<u8>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/seeds").join(target);
    let mut seeds: Vec<(String, Vec<u8>)> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|entry| {
            let path = entry.unwrap().path();
            (path.file_name().unwrap().to_string_lossy().into_owned(), std::fs::read(&path).unwrap())
        })
        .collect();
    seeds.sort();
    assert!(seeds.len() >= 2, "{target} has too few seeds");
    seeds
}

#[test]
fn ros_yaml_seeds_parse() {
    for (name, bytes) in seeds("ros_yaml") {
        // Same split as the fuzz target: u16 little-endian YAML length, YAML, image.
        let (length, rest) = bytes.split_first_chunk::<2>().unwrap();
        let (yaml, image) = rest.split_at(usize::from(u16::from_le_bytes(*length)).min(rest.len()));
        let meta = parse_ros_yaml(std::str::from_utf8(yaml).unwrap()).unwrap_or_else(|err| panic!("{name}: {err}"));
        ros_grid_from_image(&meta, image).unwrap_or_else(|err| panic!("{name}: {err}"));
    }
}

#[test]
fn pgm_seeds_parse() {
    for (name, bytes) in seeds("pgm") {
        let result = parse_pgm(&bytes);
        assert_eq!(result.is_ok(), !name.starts_with("truncated"), "{name}: {result:?}");
    }
}

#[test]
fn image_seeds_parse() {
    for (name, bytes) in seeds("image") {
        parse_image_map(&bytes, &ImageOptions::default()).unwrap_or_else(|err| panic!("{name}: {err}"));
    }
}

#[test]
fn movingai_seeds_parse() {
    for (name, bytes) in seeds("movingai") {
        parse_movingai(std::str::from_utf8(&bytes).unwrap()).unwrap_or_else(|err| panic!("{name}: {err}"));
    }
}

#[test]
fn ascii_seeds_parse() {
    for (name, bytes) in seeds("ascii") {
        parse_ascii(std::str::from_utf8(&bytes).unwrap()).unwrap_or_else(|err| panic!("{name}: {err}"));
    }
}

#[test]
fn scenario_toml_seeds_parse() {
    for (name, bytes) in seeds("scenario_toml") {
        let result = altruist_sim::Scenario::from_toml_str(std::str::from_utf8(&bytes).unwrap());
        assert_eq!(result.is_ok(), !name.starts_with("bad"), "{name}: {result:?}");
    }
}

#[test]
fn scenario_with_map_seeds_parse() {
    // Layout: 2 bytes little-endian TOML length, the TOML, a format byte, the map file.
    for (name, bytes) in seeds("scenario_with_map") {
        let len = usize::from(u16::from_le_bytes([bytes[0], bytes[1]]));
        let toml = std::str::from_utf8(&bytes[2..2 + len]).unwrap();
        altruist_sim::Scenario::from_toml_str(toml).unwrap_or_else(|err| panic!("{name}: {err}"));
        let (kind, map) = (bytes[2 + len], &bytes[3 + len..]);
        let parsed = match kind % 4 {
            0 | 1 | 3 => parse_image_map(map, &ImageOptions::default()).map(|_| ()),
            _ => parse_movingai(std::str::from_utf8(map).unwrap()).map(|_| ()),
        };
        parsed.unwrap_or_else(|err| panic!("{name}: {err}"));
    }
}
