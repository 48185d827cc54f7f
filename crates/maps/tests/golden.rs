//! Golden tests on real map files (`tests/data/maps`, see its README for sources and licences).
//!
//! The expected numbers were computed independently of this crate, with python3 reading the file
//! bytes, run from `tests/data/maps`:
//!
//! * ROS cell counts (the trinary rule on the raw P5 bytes, which are the last `w * h` bytes):
//!   `python3 -c "import collections;d=open('ros/depot.pgm','rb').read();w,h=604,307;print(collections.Counter('occupied' if (255-v)/255>0.65 else 'free' if (255-v)/255<0.25 else 'unknown' for v in d[-w*h:]))"`
//!   and the same for `ros/tb3_sandbox.pgm` with `w,h=384,384` and free threshold `0.196`.
//! * MovingAI counts:
//!   `python3 -c "import collections;L=open('movingai/arena.map').read().split('\n');h=int(L[1].split()[1]);print(collections.Counter('free' if c in '.GS' else 'occupied' for c in ''.join(L[4:4+h])))"`
//! * Largest free region and region count: a stack-based 4-neighbour flood fill over the same
//!   free/occupied lists:
//!   ```text
//!   seen=[False]*(w*h); best=regions=0
//!   for s in range(w*h):
//!     if free[s] and not seen[s]:
//!       regions+=1; n=0; q=[s]; seen[s]=True
//!       while q:
//!         k=q.pop(); n+=1; x,y=k%w,k//w
//!         for nx,ny in ((x+1,y),(x-1,y),(x,y+1),(x,y-1)):
//!           if 0<=nx<w and 0<=ny<h and free[ny*w+nx] and not seen[ny*w+nx]: seen[ny*w+nx]=True; q.append(ny*w+nx)
//!       best=max(best,n)
//!   ```

mod common;

use altruist_maps::{
    CellKind, GridMap, ImageOptions, LoadOptions, MapFormat, RosMode, load_image_map, load_map, load_movingai,
    load_ros, parse_ascii, parse_pgm, parse_ros_yaml, ros_grid_from_image,
};
use common::{ScratchDir, data};

/// (width, height, free, occupied, unknown)
fn counts(map: &GridMap) -> (u32, u32, usize, usize, usize) {
    let stats = map.stats();
    (stats.width, stats.height, stats.free, stats.occupied, stats.unknown)
}

#[test]
fn ros_depot() {
    let map = load_ros(data("ros/depot.yaml"), None).unwrap();
    assert_eq!(counts(&map), (604, 307, 179_481, 5_947, 0));
    assert_eq!((map.resolution, map.origin, map.source), (0.05, [0.0, 0.0], MapFormat::Ros));
    let stats = map.stats();
    assert_eq!((stats.largest_free_region, stats.regions), (174_677, 115));
    assert!((stats.world_width - 30.2).abs() < 1e-9 && (stats.world_height - 15.35).abs() < 1e-9);
}

#[test]
fn ros_tb3_sandbox() {
    // The header has a `# CREATOR` comment line; 205 pixels are p = 50/255 = 0.19608, just above
    // free_thresh 0.196, so unknown.
    let map = load_ros(data("ros/tb3_sandbox.yaml"), None).unwrap();
    assert_eq!(counts(&map), (384, 384, 7_903, 870, 138_683));
    assert_eq!((map.resolution, map.origin), (0.05, [-10.0, -10.0]));
    let stats = map.stats();
    assert_eq!((stats.largest_free_region, stats.regions), (7_895, 6));
    // Image row 0 is the top: the first row is all unknown padding.
    assert!((0..384).all(|x| map.get(x, 0) == CellKind::Unknown));
}

#[test]
fn ros_meta_of_real_yaml() {
    let meta = parse_ros_yaml(&std::fs::read_to_string(data("ros/tb3_sandbox.yaml")).unwrap()).unwrap();
    assert_eq!(meta.image, "tb3_sandbox.pgm");
    assert_eq!((meta.origin, meta.negate, meta.mode), ([-10.0, -10.0, 0.0], false, RosMode::Trinary));
    assert_eq!((meta.occupied_thresh, meta.free_thresh), (0.65, 0.196));
}

#[test]
fn movingai_maps() {
    // (file, width, height, free, occupied, largest region, regions)
    let expected = [
        ("room-32-32-4", 32, 32, 682, 342, 682, 1),
        ("maze-32-32-2", 32, 32, 666, 358, 666, 1),
        ("random-32-32-10", 32, 32, 922, 102, 922, 1),
        ("arena", 49, 49, 2_054, 347, 2_054, 1), // no newline after the last row
        ("den312d", 65, 81, 2_445, 2_820, 2_445, 1),
    ];
    for (name, width, height, free, occupied, largest, regions) in expected {
        let map = load_movingai(data(&format!("movingai/{name}.map"))).unwrap();
        assert_eq!(counts(&map), (width, height, free, occupied, 0), "{name}");
        let stats = map.stats();
        assert_eq!((stats.largest_free_region, stats.regions), (largest, regions), "{name}");
        assert_eq!((map.resolution, map.origin, map.source), (1.0, [0.0, 0.0], MapFormat::MovingAi));
    }
}

#[test]
fn movingai_first_row_of_room() {
    // Line 5 of room-32-32-4.map: "@@@.@.@@@.@@@.@@@.@@@.@@@.@@@.@@"
    let map = load_movingai(data("movingai/room-32-32-4.map")).unwrap();
    let row: String = (0..32).map(|x| if map.get(x, 0) == CellKind::Free { '.' } else { '@' }).collect();
    assert_eq!(row, "@@@.@.@@@.@@@.@@@.@@@.@@@.@@@.@@");
}

#[test]
fn load_map_dispatches_by_extension() {
    let options = LoadOptions::default();
    assert_eq!(load_map(data("ros/depot.yaml"), &options).unwrap().source, MapFormat::Ros);
    assert_eq!(load_map(data("movingai/arena.map"), &options).unwrap().source, MapFormat::MovingAi);
    // depot.pgm as a plain image: only the 0 pixels are darker than 128 (254 and 205 are free).
    let plain =
        load_map(data("ros/depot.pgm"), &options.with_image(ImageOptions::default().with_resolution(0.05))).unwrap();
    assert_eq!(counts(&plain), (604, 307, 179_481, 5_947, 0));
    assert_eq!((plain.source, plain.resolution), (MapFormat::Image, 0.05));
}

/// Re-encodes a PGM as an 8-bit grey PNG (and as RGBA) to test the PNG path against the PGM one.
fn depot_as_png(dir: &ScratchDir) -> (std::path::PathBuf, std::path::PathBuf) {
    let pgm = parse_pgm(&std::fs::read(data("ros/depot.pgm")).unwrap()).unwrap();
    let grey: Vec<u8> = pgm.samples.iter().map(|&v| u8::try_from(v).unwrap()).collect();
    let rgba: Vec<u8> = grey.iter().flat_map(|&v| [v, v, v, 255]).collect();
    let grey_png = dir.path().join("depot-grey.png");
    let rgba_png = dir.path().join("depot-rgba.png");
    image::GrayImage::from_raw(pgm.width, pgm.height, grey).unwrap().save(&grey_png).unwrap();
    image::RgbaImage::from_raw(pgm.width, pgm.height, rgba).unwrap().save(&rgba_png).unwrap();
    (grey_png, rgba_png)
}

#[test]
fn ros_with_png_images_matches_the_pgm() {
    let dir = ScratchDir::new("png");
    let (grey_png, rgba_png) = depot_as_png(&dir);
    let expected = (604, 307, 179_481, 5_947, 0);
    assert_eq!(counts(&load_ros(data("ros/depot.yaml"), Some(&grey_png)).unwrap()), expected);
    // Opaque RGBA in trinary mode: alpha is averaged in as a fourth channel, mean = (3v + 255) / 4.
    // v = 0 -> mean 63.75, p = 0.75 > 0.65: still occupied; 205 and 254 stay free.
    let rgba = load_ros(data("ros/depot.yaml"), Some(&rgba_png)).unwrap();
    assert_eq!(counts(&rgba), expected);
    // A plain-image load of the PNG agrees with the PGM.
    assert_eq!(counts(&load_image_map(&grey_png, &ImageOptions::default()).unwrap()), expected);
}

#[test]
fn ros_image_next_to_a_copied_yaml_and_an_absolute_image_path() {
    let dir = ScratchDir::new("abs");
    let (grey_png, _) = depot_as_png(&dir);
    let yaml = std::fs::read_to_string(data("ros/depot.yaml")).unwrap();
    let absolute = yaml.replace("image: depot.pgm", &format!("image: {}", grey_png.display()));
    let yaml_path = dir.write("depot-abs.yaml", absolute);
    assert_eq!(load_ros(&yaml_path, None).unwrap().stats().free, 179_481);
    // An absolute path from another machine fails, naming both files; an override fixes it.
    let foreign = yaml.replace("image: depot.pgm", "image: /home/someone/maps/depot.pgm");
    let yaml_path = dir.write("depot-foreign.yaml", foreign);
    let err = load_ros(&yaml_path, None).unwrap_err();
    assert_eq!(
        err.to_string(),
        format!(
            "/home/someone/maps/depot.pgm: cannot read the image named in {}: No such file or directory (os error 2)",
            yaml_path.display()
        )
    );
    let pgm = data("ros/depot.pgm");
    let map = load_map(&yaml_path, &LoadOptions::default().with_ros_image_override(&pgm)).unwrap();
    assert_eq!(map.stats().occupied, 5_947);
}

#[test]
fn ros_scale_and_raw_modes_on_a_real_image() {
    let yaml = std::fs::read_to_string(data("ros/depot.yaml")).unwrap();
    let image = std::fs::read(data("ros/depot.pgm")).unwrap();
    let scale = parse_ros_yaml(&yaml.replace("mode: trinary", "mode: scale")).unwrap();
    // No alpha channel: scale gives the same three classes as trinary.
    assert_eq!(counts(&ros_grid_from_image(&scale, &image).unwrap()), (604, 307, 179_481, 5_947, 0));
    // raw: 0 is 0 % (free), 205 and 254 are above 100 (unknown).
    let raw = parse_ros_yaml(&yaml.replace("mode: trinary", "mode: raw")).unwrap();
    assert_eq!(counts(&ros_grid_from_image(&raw, &image).unwrap()), (604, 307, 5_947, 0, 179_481));
}

#[test]
fn ascii_map_inside_a_toml_scenario() {
    let scenario = r##"
        name = "two rooms"
        map = """
        ##########
        #B..#...M#
        #S..#....#
        #SS.....M#
        ##########
        """
    "##;
    let table: toml::Table = toml::from_str(scenario).unwrap();
    let text = table.get("map").and_then(|value| value.as_str()).unwrap();
    let map = parse_ascii(text).unwrap();
    assert_eq!((map.grid.width, map.grid.height, map.grid.source), (10, 5, MapFormat::Ascii));
    assert_eq!(map.positions_of('B').collect::<Vec<_>>(), vec![(1, 1)]);
    assert_eq!(map.positions_of('M').collect::<Vec<_>>(), vec![(8, 1), (8, 3)]);
    assert_eq!(map.positions_of('S').count(), 3);
    let stats = map.grid.stats();
    assert_eq!((stats.free, stats.regions, stats.largest_free_region), (22, 1, 22));
}
