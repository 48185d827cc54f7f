//! Scenario TOML text: `Scenario::from_toml_str` and its validation, the written form reading back,
//! the file-level reader's world checks, and small accepted worlds built and stepped.
#![no_main]

use std::path::Path;

use altruist_maps::{MapFileOptions, parse_scenario_file};
use altruist_sim::{MapSpec, Scenario, Simulation};
use libfuzzer_sys::fuzz_target;

/// Worlds small enough to build and step on every input.
fn small(scenario: &Scenario) -> bool {
    let cells = match &scenario.world.map {
        MapSpec::Extractor { tiles_x, tiles_y } => 16_000 * u64::from(*tiles_x) * u64::from(*tiles_y),
        MapSpec::Corridor { length, width } => (u64::from(*length) + 2) * (u64::from(*width) + 2),
        MapSpec::Ascii { rows, .. } => rows.len() as u64 * rows.first().map_or(0, |r| r.len() as u64),
        MapSpec::File { .. } => u64::MAX,
    };
    cells <= 20_000 && scenario.robots.count <= 64 && scenario.world.mines.len() <= 64
}

fuzz_target!(|data: &[u8]| {
    let text = String::from_utf8_lossy(data);
    match Scenario::from_toml_str(&text) {
        Ok(scenario) => {
            assert!(scenario.validate().is_ok(), "from_toml_str accepted a scenario that does not validate");
            let written = scenario.to_toml_string();
            let back = Scenario::from_toml_str(&written)
                .unwrap_or_else(|err| panic!("the written scenario does not read back: {err}\n{written}"));
            assert_eq!(back.to_toml_string(), written, "writing is not stable");
            // Map files are never opened here (the text could name any path).
            if !matches!(scenario.world.map, MapSpec::File { .. }) {
                let _ = parse_scenario_file(&text, Path::new("fuzz.toml"), &MapFileOptions::default());
                if small(&scenario) {
                    if let Ok(mut sim) = Simulation::new(&scenario) {
                        sim.run(3, &mut ());
                    }
                }
            }
        }
        Err(err) => {
            let _ = err.to_string();
        }
    }
});
