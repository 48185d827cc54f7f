//! [`map_info`]: what was read from a map file, as text for `altruist map info FILE`.

use std::fmt::Write as _;
use std::path::Path;

use crate::placement::{auto_robot_radius, is_metric, number};
use crate::scenario_file::robot_regions;
use crate::{GridMap, LoadOptions, MapError, MapFormat, UnknownCells, to_raster};

/// Largest map whose robot regions [`describe_map`] computes (2^24 cells).
const ROBOT_REGION_LIMIT: u64 = 1 << 24;

/// Loads the map file and describes it ([`describe_map`]), after a `file:` line.
pub fn map_info(path: impl AsRef<Path>, options: &LoadOptions) -> Result<String, MapError> {
    let path = path.as_ref();
    crate::load::check_memory(path, options, crate::load::Estimate::Info)?;
    let map = crate::load::load_unchecked(path, options)?;
    Ok(format!("{:<14}{}\n{}", "file:", path.display(), describe_map(&map)))
}

/// What a map holds, one fact per line: the format; the size in cells and in world units with
/// the resolution; the origin; free, obstacle and unknown cell counts with their shares; the free
/// regions (side-connected) and the largest of them; and how much of the free space a robot of the
/// automatic radius can drive through ([`crate::auto_robot_radius`], unknown cells as obstacles).
pub fn describe_map(map: &GridMap) -> String {
    let stats = map.stats();
    let (unit, one_unit) = if is_metric(map) { ("m", "m") } else { ("units", "unit") };
    let total = stats.free + stats.occupied + stats.unknown;
    let share =
        |count: usize, of: usize| if of == 0 { "0".to_owned() } else { number(100.0 * count as f64 / of as f64) };
    let format = match map.source {
        MapFormat::Ros => "ROS map_server (YAML + image)",
        MapFormat::MovingAi => "MovingAI grid (.map)",
        MapFormat::Image => "image (dark pixels are obstacles)",
        MapFormat::Ascii => "ASCII art",
    };
    let mut text = String::new();
    let mut line = |label: &str, value: String| {
        let _ = writeln!(text, "{:<14}{value}", format!("{label}:"));
    };
    line("format", format.to_owned());
    line(
        "size",
        format!(
            "{} x {} cells, {} x {} {unit} ({} {one_unit} per cell)",
            stats.width,
            stats.height,
            number(stats.world_width),
            number(stats.world_height),
            number(map.resolution)
        ),
    );
    line(
        "origin",
        format!(
            "lower-left corner at ({}, {}) {unit} in the map's frame; the simulator puts it at (0, 0)",
            number(map.origin[0]),
            number(map.origin[1])
        ),
    );
    line(
        "cells",
        format!(
            "{total}: {} free ({} %), {} obstacle ({} %), {} unknown ({} %)",
            stats.free,
            share(stats.free, total),
            stats.occupied,
            share(stats.occupied, total),
            stats.unknown,
            share(stats.unknown, total)
        ),
    );
    let area = stats.largest_free_region as f64 * map.resolution * map.resolution;
    line(
        "free regions",
        format!(
            "{} (side-connected); the largest has {} cells ({} % of the free cells, {} % of the map, {} {unit}²)",
            stats.regions,
            stats.largest_free_region,
            share(stats.largest_free_region, stats.free),
            share(stats.largest_free_region, total),
            number(area)
        ),
    );
    let radius = auto_robot_radius(map);
    let robots = if u64::from(map.width) * u64::from(map.height) > ROBOT_REGION_LIMIT {
        format!("not computed for maps above {ROBOT_REGION_LIMIT} cells")
    } else {
        match to_raster(map, UnknownCells::Obstacle) {
            Ok(raster) => {
                let (largest, regions) = robot_regions(&raster, radius);
                format!(
                    "a robot of radius {} {one_unit} (the automatic size) drives through {}; the largest has {largest} cells ({} % of the free cells)",
                    number(f64::from(radius)),
                    plural(regions, "region"),
                    share(largest, stats.free)
                )
            }
            Err(err) => format!("no simulator raster: {err}"),
        }
    };
    line("robot room", robots);
    text
}

/// `1 region`, `3 regions`.
fn plural(count: usize, noun: &str) -> String {
    if count == 1 { format!("1 {noun}") } else { format!("{count} {noun}s") }
}
