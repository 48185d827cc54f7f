//! From map files to runnable worlds: rasters, automatic placement, golden runs on the real maps,
//! scenario files and `map info`.

mod common;

use altruist_maps::{
    ImageOptions, LoadOptions, MapFileOptions, MinePlacement, Placement, PlacementError, RobotScale, Spot,
    UnknownCells, describe_map, load_map, load_scenario_file, load_scenario_file_with, map_info, parse_ascii,
    parse_image_map, parse_ros, scenario_for_map, to_raster,
};
use altruist_sim::model::Vec2;
use altruist_sim::{MapSpec, Scenario, Simulation};
use common::{ScratchDir, data};

/// The extractor scenario with `count` robots: the base scenario the CLI starts from.
fn extractor(count: u32) -> Scenario {
    let mut scenario = Scenario::builtin("extractor").unwrap();
    scenario.robots.count = count;
    scenario
}

/// Loads `relative`, builds the automatic scenario with 20 robots, runs 300 steps and checks that
/// nothing ever overlapped. Returns the scenario.
fn golden_run(relative: &str, seed: u64) -> Scenario {
    let path = data(relative);
    let map = load_map(&path, &LoadOptions::default()).unwrap();
    let raster = to_raster(&map, UnknownCells::Obstacle).unwrap();
    let scenario = scenario_for_map(&extractor(20), relative, &map, &raster, seed, &Placement::default())
        .unwrap_or_else(|err| panic!("{relative}: {err}"));
    assert_eq!(scenario.world.map, MapSpec::File { file: relative.to_owned() });
    assert_eq!(scenario.world.mines.len(), 3, "{relative}");
    assert_eq!(scenario.world.start.positions.len(), 20, "{relative}");
    let mut sim = Simulation::with_raster(&scenario, raster).unwrap_or_else(|err| panic!("{relative}: {err}"));
    sim.run(300, &mut ());
    assert_eq!(sim.step_count(), 300);
    assert_eq!(sim.metrics().overlaps, 0, "{relative}");
    assert_eq!(sim.overlaps_now(), 0, "{relative}");
    scenario
}

#[test]
fn golden_run_ros_depot() {
    let scenario = golden_run("ros/depot.yaml", 1);
    // A metric map: robots of 0.18 m, every length scaled by 0.18 / 0.45 = 0.4.
    assert_eq!(scenario.robots.radius, 0.18);
    assert!((scenario.robots.speed - 0.2).abs() < 1e-6);
    assert!((scenario.robots.perception_range - 2.0).abs() < 1e-6);
    assert!((scenario.world.base.radius - 1.2).abs() < 1e-6);
    assert!((scenario.model.obstacle_safety_distance - 0.4).abs() < 1e-6);
    assert!(scenario.world.mines.iter().all(|m| (m.radius - 0.8).abs() < 1e-6));
}

#[test]
fn golden_run_ros_tb3_sandbox() {
    // Mostly unknown space (obstacle here): everything lands in the 7,903 free cells.
    let scenario = golden_run("ros/tb3_sandbox.yaml", 1);
    let map = load_map(data("ros/tb3_sandbox.yaml"), &LoadOptions::default()).unwrap();
    for p in std::iter::once(scenario.world.base.position).chain(scenario.world.mines.iter().map(|m| m.position)) {
        // Back to the map's cells (row from the top) through the resolution.
        let (column, row_from_bottom) = ((p[0] / 0.05) as u32, (p[1] / 0.05) as u32);
        assert_eq!(map.get(column, 383 - row_from_bottom), altruist_maps::CellKind::Free);
    }
}

#[test]
fn golden_runs_movingai() {
    for name in ["room-32-32-4", "maze-32-32-2", "random-32-32-10", "arena", "den312d"] {
        let scenario = golden_run(&format!("movingai/{name}.map"), 1);
        // A map in cells: the built-in robots unchanged.
        assert_eq!(scenario.robots, extractor(20).robots, "{name}");
        assert_eq!(scenario.model, extractor(20).model, "{name}");
    }
}

#[test]
fn placement_is_deterministic_and_follows_the_seed() {
    let map = load_map(data("movingai/arena.map"), &LoadOptions::default()).unwrap();
    let raster = to_raster(&map, UnknownCells::Obstacle).unwrap();
    let build = |seed| scenario_for_map(&extractor(20), "arena.map", &map, &raster, seed, &Placement::default());
    let first = build(5).unwrap();
    assert_eq!(build(5).unwrap(), first);
    assert_eq!(build(5).unwrap().to_toml_string(), first.to_toml_string());
    let others: Vec<Scenario> = (6..10).map(|seed| build(seed).unwrap()).collect();
    assert!(others.iter().any(|s| s.world.base != first.world.base), "the seed moves the base");
    assert!(others.iter().any(|s| s.world.mines != first.world.mines), "the seed moves the mines");
    // The run's own seed is the base scenario's.
    assert!(others.iter().all(|s| s.seed == extractor(20).seed));
}

#[test]
fn mines_are_far_from_the_base_along_the_free_space() {
    let map = load_map(data("movingai/den312d.map"), &LoadOptions::default()).unwrap();
    let raster = to_raster(&map, UnknownCells::Obstacle).unwrap();
    let s = scenario_for_map(&extractor(20), "den312d.map", &map, &raster, 3, &Placement::default()).unwrap();
    let base = Vec2::from(s.world.base.position);
    for (k, m) in s.world.mines.iter().enumerate() {
        assert!(Vec2::from(m.position).distance(base) > s.world.base.radius + m.radius, "mine {k}");
        for other in &s.world.mines[k + 1..] {
            let gap = Vec2::from(m.position).distance(Vec2::from(other.position));
            assert!(gap >= s.robots.perception_range.max(2.0 * m.radius) / 4.0, "mines {k} too close: {gap}");
        }
    }
}

#[test]
fn given_coordinates_in_the_ros_frame_and_in_cells() {
    // tb3_sandbox's origin is (-10, -10): the map point (0, 0) is the simulator's (10, 10).
    let map = load_map(data("ros/tb3_sandbox.yaml"), &LoadOptions::default()).unwrap();
    let raster = to_raster(&map, UnknownCells::Obstacle).unwrap();
    // Find a free map point near the centre and give it in the map's frame.
    let (column, row) = (0..384u32 * 384)
        .map(|i| (i % 384, i / 384))
        .filter(|&(x, y)| map.get(x, y) == altruist_maps::CellKind::Free)
        .min_by_key(|&(x, y)| (x as i64 - 192).pow(2) + (y as i64 - 192).pow(2))
        .unwrap();
    let [wx, wy] = map.cell_center(column, row);
    let placement = Placement {
        base: Some(Spot::World([wx, wy])),
        mines: MinePlacement::Auto { count: 2 },
        ..Placement::default()
    };
    let s = scenario_for_map(&extractor(5), "tb3.yaml", &map, &raster, 1, &placement).unwrap();
    let expected = [(wx + 10.0) as f32, (wy + 10.0) as f32];
    assert!((Vec2::from(s.world.base.position) - Vec2::from(expected)).length() < 1e-4);
    let by_cell =
        Placement { base: Some(Spot::Cell([column, row])), mines: MinePlacement::Auto { count: 2 }, ..placement };
    let t = scenario_for_map(&extractor(5), "tb3.yaml", &map, &raster, 1, &by_cell).unwrap();
    assert!((Vec2::from(t.world.base.position) - Vec2::from(expected)).length() < 1e-4);
    assert_eq!(t.world.mines, s.world.mines);
    let mut sim = Simulation::with_raster(&t, raster).unwrap();
    sim.run(50, &mut ());
    assert_eq!(sim.overlaps_now(), 0);
}

#[test]
fn ascii_markers_give_the_placement() {
    let ascii = parse_ascii(
        "
        ##########
        #B...#..M#
        #....#...#
        #........#
        ##########
        ",
    )
    .unwrap();
    let placement = Placement::from_markers(&ascii);
    assert_eq!(placement.base, Some(Spot::Cell([1, 1])));
    assert_eq!(placement.mines, MinePlacement::At(vec![Spot::Cell([8, 1])]));
    let raster = to_raster(&ascii.grid, UnknownCells::Obstacle).unwrap();
    let s = scenario_for_map(&extractor(6), "rooms", &ascii.grid, &raster, 1, &placement).unwrap();
    // Cell (1, 1 from the top) of a 5-row map: centre (1.5, 3.5) in the simulator's frame.
    assert_eq!(s.world.base.position, [1.5, 3.5]);
    assert_eq!(s.world.mines[0].position, [8.5, 3.5]);
    let mut sim = Simulation::with_raster(&s, raster).unwrap();
    sim.run(100, &mut ());
    assert_eq!((sim.metrics().overlaps, sim.overlaps_now()), (0, 0));
}

fn error(map: &altruist_maps::GridMap, count: u32, placement: &Placement) -> String {
    let raster = to_raster(map, UnknownCells::Obstacle).unwrap();
    scenario_for_map(&extractor(count), "m", map, &raster, 1, placement).unwrap_err().to_string()
}

#[test]
fn a_map_with_no_free_cell_is_refused() {
    let black = parse_image_map(b"P2 3 2 255  0 0 0  0 10 0", &ImageOptions::default()).unwrap();
    assert_eq!(error(&black, 1, &Placement::default()), "the map has no free cell");
    // A ROS map of unknown space only (205 = p 0.196, between the thresholds).
    let yaml =
        "image: u.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n";
    let unknown = parse_ros(yaml, b"P5 3 2 255\n\xcd\xcd\xcd\xcd\xcd\xcd").unwrap();
    assert_eq!(
        error(&unknown, 1, &Placement::default()),
        "the map has no free cell (its 6 unknown cells count as obstacles; let unknown cells be free to use them)"
    );
    // With unknown cells free the map is usable, but 0.3 x 0.2 m is too small for a 0.18 m robot.
    let raster = to_raster(&unknown, UnknownCells::Free).unwrap();
    let err = scenario_for_map(&extractor(1), "u.yaml", &unknown, &raster, 1, &Placement::default()).unwrap_err();
    assert_eq!(err.to_string(), "no free space in the map is wide enough for a robot of radius 0.18");
}

#[test]
fn a_base_walled_off_from_every_mine_is_refused() {
    let ascii = parse_ascii("#######\n#B.#.M#\n#..#..#\n#######\n").unwrap();
    let placement = Placement::from_markers(&ascii);
    assert_eq!(
        error(&ascii.grid, 1, &placement),
        "the base at [1.5, 2.5] is walled off from every mine: no free path wide enough for a robot of radius 0.45 leads to any of them"
    );
    // The same from a PGM image (black wall down the middle).
    let pgm = b"P2 5 3 255\n255 255 0 255 255\n255 255 0 255 255\n255 255 0 255 255\n";
    let image = parse_image_map(pgm, &ImageOptions::default()).unwrap();
    let placement = Placement {
        base: Some(Spot::Cell([0, 1])),
        mines: MinePlacement::At(vec![Spot::Cell([4, 0]), Spot::Cell([3, 2])]),
        scale: RobotScale::Keep,
    };
    assert_eq!(
        error(&image, 1, &placement),
        "the base at [0.5, 1.5] is walled off from every mine: no free path wide enough for a robot of radius 0.45 leads to any of them"
    );
    // One reachable mine is enough, as for the simulator.
    let reachable =
        Placement { mines: MinePlacement::At(vec![Spot::Cell([4, 0]), Spot::Cell([1, 2])]), ..placement.clone() };
    let raster = to_raster(&image, UnknownCells::Obstacle).unwrap();
    assert!(scenario_for_map(&extractor(1), "m", &image, &raster, 1, &reachable).is_ok());
    // A gap too narrow for a robot walls the base off too: a diagonal pinch.
    let pinch = parse_ascii("#####\n#B#.#\n##.M#\n#####\n").unwrap();
    assert!(error(&pinch.grid, 1, &Placement::from_markers(&pinch)).contains("is walled off from every mine"));
}

#[test]
fn no_room_for_the_robots_or_the_mines() {
    let small = parse_ascii("#####\n#...#\n#...#\n#####\n").unwrap();
    assert_eq!(
        error(
            &small.grid,
            20,
            &Placement { base: Some(Spot::Cell([1, 1])), mines: MinePlacement::At(Vec::new()), ..Placement::default() }
        ),
        "no room for 20 robots of radius 0.45: the free space reachable from the base at [1.5, 2.5] holds only 6"
    );
    let placement = Placement::default();
    let err = error(&small.grid, 1, &placement);
    assert!(err.starts_with("room for only 0 of 3 mines: the free space reachable from the base at"), "{err}");
}

#[test]
fn given_points_outside_or_on_obstacles() {
    let map = load_map(data("ros/tb3_sandbox.yaml"), &LoadOptions::default()).unwrap();
    let at = |spot| Placement { base: Some(spot), ..Placement::default() };
    assert_eq!(
        error(&map, 1, &at(Spot::World([9.2, 0.0]))),
        "the base at [9.2, 0] is outside the map (x from -10 to 9.2, y from -10 to 9.2)"
    );
    assert_eq!(
        error(&map, 1, &at(Spot::World([-9.9, -9.9]))),
        "the base at [-9.9, -9.9] is on unknown space, which counts as an obstacle (cell column 2, row 381 from the top)"
    );
    let mines =
        Placement { mines: MinePlacement::At(vec![Spot::Cell([0, 0]), Spot::Cell([400, 0])]), ..Placement::default() };
    assert_eq!(
        error(&map, 1, &mines),
        "mine 1 at cell [0, 0] is on unknown space, which counts as an obstacle (cell column 0, row 0 from the top)"
    );
}

#[test]
fn raster_and_map_must_match() {
    let a = parse_ascii("...\n...\n").unwrap().grid;
    let b = parse_ascii("....\n....\n").unwrap().grid;
    let raster = to_raster(&b, UnknownCells::Obstacle).unwrap();
    let err = scenario_for_map(&extractor(1), "a", &a, &raster, 1, &Placement::default()).unwrap_err();
    assert!(matches!(err, PlacementError::MapMismatch { .. }), "{err}");
}

#[test]
fn scenario_files_round_trip_with_their_map() {
    let dir = ScratchDir::new("scenario-files");
    std::fs::create_dir_all(dir.path().join("maps")).unwrap();
    std::fs::copy(data("movingai/arena.map"), dir.path().join("maps/arena.map")).unwrap();
    let map = load_map(dir.path().join("maps/arena.map"), &LoadOptions::default()).unwrap();
    let raster = to_raster(&map, UnknownCells::Obstacle).unwrap();
    let scenario = scenario_for_map(&extractor(20), "maps/arena.map", &map, &raster, 1, &Placement::default()).unwrap();
    let path = dir.write("arena.toml", scenario.to_toml_string());
    let (read, loaded) = load_scenario_file(&path).unwrap();
    assert_eq!(read, scenario);
    assert_eq!(loaded, Some(raster));
    // The ROS map through an absolute path, unknown cells free.
    let yaml = data("ros/tb3_sandbox.yaml");
    let mut ros = scenario.clone();
    ros.world.map = MapSpec::File { file: yaml.to_string_lossy().into_owned() };
    let map = load_map(&yaml, &LoadOptions::default()).unwrap();
    let raster = to_raster(&map, UnknownCells::Free).unwrap();
    let ros = scenario_for_map(&ros, &yaml.to_string_lossy(), &map, &raster, 1, &Placement::default()).unwrap();
    let path = dir.write("tb3.toml", ros.to_toml_string());
    let options = MapFileOptions::default().with_unknown(UnknownCells::Free);
    let (_, loaded) = load_scenario_file_with(&path, &options).unwrap();
    assert_eq!(loaded.map(|r| r.free_count()), Some(7_903 + 138_683));
}

#[test]
fn scenario_file_errors_name_the_file_line_and_key() {
    let dir = ScratchDir::new("scenario-errors");
    std::fs::copy(data("movingai/room-32-32-4.map"), dir.path().join("room.map")).unwrap();
    let scenario = |map: &str, base: &str, mines: &str| {
        format!(
            "name = \"test\"\n[robots]\ncount = 5\n[world]\nmap = {{ kind = \"file\", file = \"{map}\" }}\n[world.base]\nposition = {base}\nradius = 1.0\n{mines}[world.start]\nposition = [1.5, 1.5]\nradius = 4.0\n"
        )
    };
    let mine = |p: &str| format!("[[world.mines]]\nposition = {p}\nradius = 1.0\nvolume = 10.0\nmax_rate = 0.1\n");
    let run = |name: &str, text: String| {
        let path = dir.write(name, text);
        (load_scenario_file(&path).unwrap_err().to_string(), path.display().to_string())
    };
    // Room-32-32-4: cell (1, 1 from the top) is free, (0, 0) is a wall.
    let (err, file) = run("missing.toml", scenario("nowhere.map", "[1.5, 30.5]", ""));
    let map_file = dir.path().join("nowhere.map");
    assert_eq!(
        err,
        format!(
            "{file}:5:1: world.map.file = \"nowhere.map\": {}: cannot read file: No such file or directory (os error 2)",
            map_file.display()
        )
    );
    let (err, file) = run("wall.toml", scenario("room.map", "[0.5, 31.5]", ""));
    assert_eq!(
        err,
        format!(
            "{file}:7:1: world.base.position = [0.5, 31.5] is on an obstacle (cell column 0, row 0 from the top): it must be on free space"
        )
    );
    let (err, file) = run("outside.toml", scenario("room.map", "[1.5, 30.5]", &mine("[1.5, 40]")));
    assert_eq!(
        err,
        format!(
            "{file}:10:1: world.mines[0].position = [1.5, 40] is outside the map: allowed 0 ≤ x < 32, 0 ≤ y < 32 ((0, 0) is the map's lower-left corner)"
        )
    );
    let (err, file) = run("crowded.toml", scenario("room.map", "[1.5, 30.5]", "").replace("count = 5", "count = 500"));
    assert!(
        err.starts_with(&format!("{file}:11:1: world.start (centre [1.5, 1.5], radius 4) has room for at most ")),
        "{err}"
    );
    let (err, file) =
        run("bogus.toml", scenario("room.map", "[1.5, 30.5]", "").replace("count = 5", "count = 5\nbogus = 1"));
    assert!(err.starts_with(&format!("{file}:4:1: unknown field `bogus`")), "{err}");
    let (err, file) = run("range.toml", scenario("room.map", "[1.5, 30.5]", "").replace("count = 5", "count = 0"));
    assert_eq!(err, format!("{file}:3:1: robots.count = 0 is out of range: allowed ≥ 1"));
    // A map file with a bad line: both files are named, each with its position.
    dir.write("bad.map", "type octile\nheight 1\nwidth 3\nmap\n.x.\n");
    let (err, file) = run("badmap.toml", scenario("bad.map", "[1.5, 0.5]", ""));
    assert_eq!(
        err,
        format!(
            "{file}:5:1: world.map.file = \"bad.map\": {}:5:2: unknown map character 'x': expected `.`, `G`, `S` (passable) or `@`, `O`, `T`, `W` (blocked)",
            dir.path().join("bad.map").display()
        )
    );
    let missing = dir.path().join("absent.toml");
    let err = load_scenario_file(&missing).unwrap_err().to_string();
    assert_eq!(
        err,
        format!("{}: cannot read scenario file: No such file or directory (os error 2)", missing.display())
    );
}

#[test]
fn inline_ascii_scenarios_are_checked_too() {
    let dir = ScratchDir::new("scenario-ascii");
    let text = "name = \"walled\"\n[world]\nmap = { kind = \"ascii\", rows = [\"#######\", \"#..#..#\", \"#######\"] }\n[world.base]\nposition = [1.5, 1.5]\nradius = 0.5\n[[world.mines]]\nposition = [4.5, 1.5]\nradius = 0.5\nvolume = 1.0\nmax_rate = 0.1\n[world.start]\nposition = [1.5, 1.5]\nradius = 1.0\n[robots]\ncount = 1\n";
    let path = dir.write("walled.toml", text);
    let err = load_scenario_file(&path).unwrap_err().to_string();
    assert_eq!(
        err,
        format!(
            "{}:5:1: the base at world.base.position is walled off from every mine: no free path leads to any world.mines position",
            path.display()
        )
    );
    // The simulator says the same, without the file.
    let scenario = Scenario::from_toml_str(text).unwrap();
    assert_eq!(Simulation::new(&scenario).err().unwrap().to_string(), "the base is walled off from every mine");
    let open = dir.write("open.toml", text.replace("#..#..#", "#.....#"));
    let (scenario, raster) = load_scenario_file(&open).unwrap();
    assert!(raster.is_none(), "inline maps are built by the simulator");
    assert!(Simulation::new(&scenario).is_ok());
}

#[test]
fn map_info_of_the_real_maps() {
    let info = map_info(data("ros/depot.yaml"), &LoadOptions::default()).unwrap();
    let body: Vec<&str> = info.lines().skip(1).collect();
    assert_eq!(
        body,
        [
            "format:       ROS map_server (YAML + image)",
            "size:         604 x 307 cells, 30.2 x 15.35 m (0.05 m per cell)",
            "origin:       lower-left corner at (0, 0) m in the map's frame; the simulator puts it at (0, 0)",
            "cells:        185428: 179481 free (96.7928 %), 5947 obstacle (3.2072 %), 0 unknown (0 %)",
            "free regions: 115 (side-connected); the largest has 174677 cells (97.3234 % of the free cells, 94.2021 % of the map, 436.6925 m²)",
            body[5],
        ]
    );
    assert!(
        body[5].starts_with("robot room:   a robot of radius 0.18 m (the automatic size) drives through "),
        "{}",
        body[5]
    );
    assert!(info.starts_with("file:         "));
    let arena = describe_map(&load_map(data("movingai/arena.map"), &LoadOptions::default()).unwrap());
    assert!(arena.contains("size:         49 x 49 cells, 49 x 49 units (1 unit per cell)"), "{arena}");
    assert!(
        arena.contains("cells:        2401: 2054 free (85.5477 %), 347 obstacle (14.4523 %), 0 unknown (0 %)"),
        "{arena}"
    );
    assert!(
        arena.contains("free regions: 1 (side-connected); the largest has 2054 cells (100 % of the free cells"),
        "{arena}"
    );
    let tb3 = map_info(data("ros/tb3_sandbox.yaml"), &LoadOptions::default()).unwrap();
    assert!(tb3.contains("origin:       lower-left corner at (-10, -10) m"), "{tb3}");
    let err = map_info(data("ros/missing.yaml"), &LoadOptions::default()).unwrap_err().to_string();
    assert!(err.ends_with("missing.yaml: cannot read file: No such file or directory (os error 2)"), "{err}");
}

#[test]
fn the_scenarios_in_the_docs_run() {
    // Every complete scenario (a TOML block with a `name`) in docs/SCENARIOS.md reads, and runs.
    let doc_path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/SCENARIOS.md");
    let doc = std::fs::read_to_string(&doc_path).unwrap();
    let blocks: Vec<&str> = doc.split("```toml\n").skip(1).filter_map(|rest| rest.split("\n```").next()).collect();
    let scenarios: Vec<&&str> = blocks.iter().filter(|b| b.lines().any(|l| l.starts_with("name ="))).collect();
    assert!(scenarios.len() >= 2, "{} scenarios", scenarios.len());
    for text in scenarios {
        let (scenario, raster) = altruist_maps::parse_scenario_file(text, &doc_path, &MapFileOptions::default())
            .unwrap_or_else(|err| panic!("{err}\n{text}"));
        let mut sim = match raster {
            Some(raster) => Simulation::with_raster(&scenario, raster),
            None => Simulation::new(&scenario),
        }
        .unwrap_or_else(|err| panic!("{}: {err}", scenario.name));
        sim.run(50, &mut ());
        assert_eq!((sim.metrics().overlaps, sim.overlaps_now()), (0, 0), "{}", scenario.name);
    }
    // The ASCII snippet is a valid map.
    let ascii = blocks.iter().find(|b| b.starts_with("[world.map]\nkind = \"ascii\"")).unwrap();
    let table: toml::Table = toml::from_str(ascii).unwrap();
    let rows = table["world"]["map"]["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 5);
}

#[test]
fn unknown_key_message_in_the_docs() {
    let err = Scenario::from_toml_str("name = \"x\"\n[robots]\ncount = 1\nbogus = 1\n").unwrap_err();
    assert!(err.message.starts_with("unknown field `bogus`, expected one of `count`, `radius`"), "{}", err.message);
}
