//! A scenario whose world is a map file: the scenario TOML (its `world.map` forced to name the
//! map) and the map's bytes are written to a private folder and read back by
//! `load_scenario_file_with` under a memory limit — the capped reads, the header probe and its
//! estimate, the map parser, `to_raster`, the world checks — then small worlds are built with
//! `Simulation::with_raster` and stepped.
//!
//! Input: 2 bytes little-endian TOML length, the TOML, then one byte choosing the map's format
//! (PNG, PGM, MovingAI, or a ROS YAML naming a PGM written beside it), then the map file.
#![no_main]

use std::path::PathBuf;
use std::sync::LazyLock;

use altruist_maps::{LoadOptions, MapFileOptions, load_scenario_file_with};
use altruist_sim::{MapSpec, Scenario, Simulation, scenario::capacity};
use libfuzzer_sys::fuzz_target;

/// A folder of this fuzzing process.
static DIR: LazyLock<PathBuf> = LazyLock::new(|| {
    let dir = std::env::temp_dir().join(format!("altruist-fuzz-scenario-with-map-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    dir
});

/// Memory limit of a load: large enough for any map a fuzzer writes, small enough to refuse the
/// sizes headers can declare.
const MAX_MEMORY: u64 = 256 << 20;

fuzz_target!(|data: &[u8]| {
    let Some((len, rest)) = data.split_first_chunk::<2>() else { return };
    let len = usize::from(u16::from_le_bytes(*len)).min(rest.len());
    let (toml, map) = rest.split_at(len);
    let Ok(mut scenario) = Scenario::from_toml_str(&String::from_utf8_lossy(toml)) else { return };
    let Some((&kind, map)) = map.split_first() else { return };
    let dir = &*DIR;
    let file = match kind % 4 {
        0 => "map.png",
        1 => "map.pgm",
        2 => "map.map",
        _ => {
            std::fs::write(dir.join("image.pgm"), map).expect("write the image");
            "map.yaml"
        }
    };
    if file == "map.yaml" {
        let yaml = "image: image.pgm\nresolution: 0.5\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.2\n";
        std::fs::write(dir.join(file), yaml).expect("write the YAML");
    } else {
        std::fs::write(dir.join(file), map).expect("write the map");
    }
    scenario.world.map = MapSpec::File { file: file.into() };
    let path = dir.join("scenario.toml");
    std::fs::write(&path, scenario.to_toml_string()).expect("write the scenario");
    let options = MapFileOptions::default().with_load(LoadOptions::default().with_max_memory(MAX_MEMORY));
    match load_scenario_file_with(&path, &options) {
        Ok((scenario, Some(raster))) => {
            let (w, h) = (u64::from(raster.width()), u64::from(raster.height()));
            assert!(w * h <= altruist_maps::MAX_CELLS, "a map above the cell limit was accepted");
            let small = w * h <= 20_000 && scenario.robots.count <= 64 && scenario.world.mines.len() <= 64;
            let bytes = capacity::simulation_bytes(&scenario, w, h, raster.cell_size());
            if small && bytes <= MAX_MEMORY && capacity::check_start_capacity(&scenario, &raster).is_ok() {
                if let Ok(mut sim) = Simulation::with_raster(&scenario, raster) {
                    sim.run(3, &mut ());
                }
            }
        }
        Ok((_, None)) => panic!("a map file scenario came back without its raster"),
        Err(err) => {
            let _ = err.to_string();
        }
    }
});
