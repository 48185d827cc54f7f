//! Pixel-level tests of the pictures: each file is decoded back with the `image` or `gif` crate
//! and its pixels are checked against what it claims to show.

use std::path::{Path, PathBuf};

use altruist_render::{
    ACTIVITY_COLOURS, CHART_SIZE, FREE_COLOUR, GIF_MAX_WIDTH, GifOptions, GifRecorder, OBSTACLE_COLOUR, RUN_CHARTS,
    RenderError, SNAPSHOT_FILE, SURFACE_FILE, SnapshotOptions, SnapshotRenderer, SnapshotSeries, SurfaceGrid,
    SurfaceOptions, Viewport, alpha_chart, corridor_chart, paper_corridor_marks, surface_heatmap, write_gif,
    write_run_charts, write_run_pictures, write_snapshot, write_surface,
};
use altruist_sim::model::{Activity, Signal};
use altruist_sim::{Frame, Metrics, MetricsLog, Raster, Recorder, RobotFrame, Scenario, Simulation};
use glam::Vec2;

/// A fresh folder for one test, removed when the test passes (kept to look at when it fails).
struct OutDir(PathBuf);

impl std::ops::Deref for OutDir {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<Path> for OutDir {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for OutDir {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

fn out_dir(name: &str) -> OutDir {
    let dir = std::env::temp_dir().join(format!("altruist-render-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    OutDir(dir)
}

fn decode(path: &Path) -> image::RgbImage {
    image::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display())).to_rgb8()
}

fn px(img: &image::RgbImage, (x, y): (f32, f32)) -> [u8; 3] {
    img.get_pixel(x.floor() as u32, y.floor() as u32).0
}

fn luminance(c: [u8; 3]) -> f32 {
    0.299 * c[0] as f32 + 0.587 * c[1] as f32 + 0.114 * c[2] as f32
}

/// A 20 × 10 map, one cell per world unit, with an obstacle block at cells x 8..12, y 2..6.
fn small_raster() -> Raster {
    let mut rows = vec![String::from("...................."); 10];
    for row in rows.iter_mut().take(8).skip(4) {
        row.replace_range(8..12, "####");
    }
    Raster::from_ascii(&rows, 1.0).unwrap()
}

fn robot(id: u32, position: Vec2, activity: Activity) -> RobotFrame {
    RobotFrame {
        robot_id: id,
        position,
        velocity: Vec2::ZERO,
        activity,
        personal: 0.5,
        signal: Signal::default(),
        emitting: false,
        energy: 100.0,
        load: 0.0,
    }
}

fn frame(robots: Vec<RobotFrame>) -> Frame {
    Frame {
        step: 42,
        robots,
        mines: vec![],
        base_position: Vec2::new(18.0, 8.0),
        base_radius: 1.0,
        robot_radius: 0.45,
        signal_range: 4.0,
        pixel_world: false,
        metrics: Metrics::default(),
    }
}

fn viewport(raster: &Raster, options: &SnapshotOptions) -> Viewport {
    SnapshotRenderer::new(raster, options).unwrap().viewport()
}

#[test]
fn obstacle_cells_render_dark_and_free_cells_light() {
    let dir = out_dir("cells");
    let raster = small_raster();
    let options = SnapshotOptions::default();
    let path = dir.join("snapshot.png");
    write_snapshot(&frame(vec![]), &raster, &options, &path).unwrap();
    let img = decode(&path);
    let v = viewport(&raster, &options);
    assert_eq!(v.scale, 60.0, "20 cells in 1200 pixels");
    // Row 4 from the top is world row 5: cells 8..12 are obstacles.
    assert!(raster.is_blocked(9, 5) && !raster.is_blocked(3, 5));
    let obstacle = px(&img, v.to_pixel(Vec2::new(9.5, 5.5)));
    let free = px(&img, v.to_pixel(Vec2::new(3.5, 5.5)));
    assert_eq!(obstacle, OBSTACLE_COLOUR);
    assert_eq!(free, FREE_COLOUR);
    assert!(luminance(obstacle) < 80.0 && luminance(free) > 220.0);
    // The y flip: world row 1 (near the bottom of the world) is near the bottom of the map.
    let (_, y_low) = v.to_pixel(Vec2::new(3.5, 1.5));
    assert!(y_low > (v.height / 2) as f32);
    // Every pixel of the obstacle block's cells is dark, the cells around it light.
    for cx in 8..12 {
        for cy in 2..6 {
            assert_eq!(px(&img, v.to_pixel(Vec2::new(cx as f32 + 0.5, cy as f32 + 0.5))), OBSTACLE_COLOUR);
        }
        assert_eq!(px(&img, v.to_pixel(Vec2::new(cx as f32 + 0.5, 1.5))), FREE_COLOUR);
        assert_eq!(px(&img, v.to_pixel(Vec2::new(cx as f32 + 0.5, 6.5))), FREE_COLOUR);
    }
}

#[test]
fn a_robot_colours_the_pixel_under_it_in_its_task_colour() {
    let dir = out_dir("robots");
    let raster = small_raster();
    let options = SnapshotOptions::default();
    let robots = vec![
        robot(0, Vec2::new(2.5, 2.5), Activity::Task(4)),
        robot(1, Vec2::new(15.0, 7.0), Activity::Altruism),
        robot(2, Vec2::new(5.0, 8.0), Activity::Task(2)),
    ];
    let path = dir.join("robots.png");
    write_snapshot(&frame(robots.clone()), &raster, &options, &path).unwrap();
    let img = decode(&path);
    let v = viewport(&raster, &options);
    assert_eq!(px(&img, v.to_pixel(robots[0].position)), ACTIVITY_COLOURS[4], "load-container");
    assert_eq!(px(&img, v.to_pixel(robots[1].position)), ACTIVITY_COLOURS[7], "altruism");
    assert_eq!(px(&img, v.to_pixel(robots[2].position)), ACTIVITY_COLOURS[2], "explore");
    // A little off the centre, still inside the disc; and outside the disc, free space again.
    assert_eq!(px(&img, v.to_pixel(robots[0].position + Vec2::new(0.2, 0.1))), ACTIVITY_COLOURS[4]);
    assert_eq!(px(&img, v.to_pixel(robots[0].position + Vec2::new(0.8, 0.0))), FREE_COLOUR);
}

#[test]
fn on_the_pixel_world_a_robot_is_drawn_as_its_cell() {
    let dir = out_dir("pixel-robots");
    let raster = small_raster();
    let options = SnapshotOptions::default();
    let centre = Vec2::new(2.5, 2.5);
    let mut cells = frame(vec![robot(0, centre, Activity::Task(4))]);
    cells.pixel_world = true;
    let discs = frame(vec![robot(0, centre, Activity::Task(4))]);
    let v = viewport(&raster, &options);
    let (cell_path, disc_path) = (dir.join("cells.png"), dir.join("discs.png"));
    write_snapshot(&cells, &raster, &options, &cell_path).unwrap();
    write_snapshot(&discs, &raster, &options, &disc_path).unwrap();
    let (cell_img, disc_img) = (decode(&cell_path), decode(&disc_path));
    // Near a corner of the cell (0.42 from the centre along both axes, 0.59 away): inside the
    // square, outside the disc of radius 0.45.
    for corner in [Vec2::new(0.42, 0.42), Vec2::new(-0.42, 0.42), Vec2::new(0.42, -0.42), Vec2::new(-0.42, -0.42)] {
        let p = v.to_pixel(centre + corner);
        assert_ne!(px(&cell_img, p), FREE_COLOUR, "cell corner {corner}");
        assert_eq!(px(&disc_img, p), FREE_COLOUR, "disc corner {corner}");
    }
    assert_eq!(px(&cell_img, v.to_pixel(centre)), ACTIVITY_COLOURS[4]);
    // The neighbour cells stay free.
    assert_eq!(px(&cell_img, v.to_pixel(centre + Vec2::new(0.6, 0.0))), FREE_COLOUR);
    assert_eq!(px(&cell_img, v.to_pixel(centre + Vec2::new(0.0, -0.6))), FREE_COLOUR);
}

#[test]
fn a_velocity_vector_points_the_way_the_robot_moved() {
    let dir = out_dir("vectors");
    let raster = small_raster();
    let options = SnapshotOptions::default();
    let mut east = robot(0, Vec2::new(3.0, 3.0), Activity::Task(2));
    east.velocity = Vec2::new(0.5, 0.0);
    let mut north = robot(1, Vec2::new(15.0, 2.0), Activity::Task(2));
    north.velocity = Vec2::new(0.0, 0.5);
    let path = dir.join("vectors.png");
    write_snapshot(&frame(vec![east, north]), &raster, &options, &path).unwrap();
    let img = decode(&path);
    let v = viewport(&raster, &options);
    let dark = |c: [u8; 3]| luminance(c) < 60.0;
    // The vector is velocity × velocity_scale = 2 world units long; its robot's disc covers 0.45.
    for k in 6..=17 {
        let d = k as f32 / 10.0;
        assert!(dark(px(&img, v.to_pixel(east.position + Vec2::new(d, 0.0)))), "east vector at +{d}");
        assert_eq!(px(&img, v.to_pixel(east.position - Vec2::new(d, 0.0))), FREE_COLOUR, "nothing behind at -{d}");
        assert_eq!(px(&img, v.to_pixel(east.position + Vec2::new(0.0, d))), FREE_COLOUR, "nothing above");
        // World up is picture up: the north vector's pixels are above the robot in the picture.
        let (x, y) = v.to_pixel(north.position + Vec2::new(0.0, d));
        assert!(y < v.to_pixel(north.position).1);
        assert!(dark(px(&img, (x, y))), "north vector at +{d}");
        assert_eq!(px(&img, v.to_pixel(north.position - Vec2::new(0.0, d))), FREE_COLOUR);
    }
    // Nothing past the tip.
    assert_eq!(px(&img, v.to_pixel(east.position + Vec2::new(2.4, 0.0))), FREE_COLOUR);
}

/// One robot at a mine emitting a rising `I` (attractive), one hindered robot emitting a falling,
/// negative `I` (repulsive), far apart.
fn pit_and_peak() -> (Frame, Vec2, Vec2) {
    let mut caller = robot(0, Vec2::new(4.0, 5.0), Activity::Task(4));
    caller.signal = Signal { intensity: 0.8, variation: 0.1, sign: 1.0 };
    caller.emitting = true;
    let mut hindered = robot(1, Vec2::new(15.5, 5.0), Activity::Task(3));
    hindered.signal = Signal { intensity: -0.7, variation: -0.2, sign: -1.0 };
    hindered.emitting = true;
    let quiet = robot(2, Vec2::new(10.0, 8.5), Activity::Task(2));
    let (a, b) = (caller.position, hindered.position);
    (frame(vec![caller, hindered, quiet]), a, b)
}

#[test]
fn the_surface_has_a_pit_at_an_attractive_robot_and_a_peak_at_a_hindered_one() {
    let raster = small_raster();
    let (f, pit, peak) = pit_and_peak();
    let grid = SurfaceGrid::new(&f, raster.world_size(), 0.25);
    // The grid is Z of the model, exactly.
    for (c, r) in [(3, 7), (16, 20), (62, 20), (40, 39), (79, 0)] {
        assert_eq!(grid.value(c, r), f.dissatisfaction_at(grid.centre(c, r)), "cell {c},{r}");
    }
    let (lowest, highest) = (0..grid.values.len()).fold((0, 0), |(lo, hi), i| {
        (if grid.values[i] < grid.values[lo] { i } else { lo }, if grid.values[i] > grid.values[hi] { i } else { hi })
    });
    let at = |i: usize| grid.centre(i as u32 % grid.columns, i as u32 / grid.columns);
    assert!(at(lowest).distance(pit) < 0.3, "pit at {:?}", at(lowest));
    assert!(at(highest).distance(peak) < 0.3, "peak at {:?}", at(highest));
    assert!(grid.min() < -0.7 && grid.max() > 0.6);
    assert_eq!(grid.at(Vec2::new(10.0, 5.0)), 0.0, "out of both ranges");

    // The heat map: blue at the pit, red at the peak, white far from both.
    let dir = out_dir("surface");
    let options = SurfaceOptions::default();
    let path = dir.join("surface.png");
    write_surface(&f, &raster, &options, &path).unwrap();
    let img = decode(&path);
    let v = surface_heatmap(&f, &raster, &options).unwrap().viewport().unwrap();
    let beside = Vec2::new(0.0, 1.0); // off the robot's dot, well inside the signal's range
    let blue = px(&img, v.to_pixel(pit + beside));
    let red = px(&img, v.to_pixel(peak + beside));
    let flat = px(&img, v.to_pixel(Vec2::new(10.0, 1.0)));
    assert!(blue[2] as i32 > blue[0] as i32 + 60, "pit is blue: {blue:?}");
    assert!(red[0] as i32 > red[2] as i32 + 60, "peak is red: {red:?}");
    assert!(flat.iter().all(|&c| c > 240), "flat is white: {flat:?}");
    // Deeper is bluer: the pit's colour fades away from the robot.
    let farther = px(&img, v.to_pixel(pit + Vec2::new(0.0, 3.0)));
    assert!(farther[0] > blue[0], "{farther:?} vs {blue:?}");
    // Obstacles stay dark on the heat map.
    assert_eq!(px(&img, v.to_pixel(Vec2::new(9.5, 5.5))), OBSTACLE_COLOUR);
    // The 3-D view is below the heat map and is not blank: it shows the peak's red and the pit's blue.
    let top = v.top + v.height + 40;
    let (mut reds, mut blues) = (0, 0);
    for y in top..img.height() {
        for x in 0..img.width() {
            let c = img.get_pixel(x, y).0;
            reds += (c[0] as i32 > c[2] as i32 + 80) as u32;
            blues += (c[2] as i32 > c[0] as i32 + 80) as u32;
        }
    }
    assert!(reds > 50 && blues > 50, "3-D view: {reds} red and {blues} blue pixels");
}

/// A short extractor run, recorded every 5 steps.
fn recorded_run(steps: u64) -> (Vec<Frame>, Raster, Vec<Metrics>) {
    let mut scenario = Scenario::builtin("extractor").unwrap();
    scenario.robots.count = 12;
    let mut sim = Simulation::new(&scenario).unwrap();
    let mut recorder = Recorder::every(5);
    let mut log = MetricsLog::default();
    sim.run(steps, &mut (&mut recorder, &mut log));
    (recorder.frames, sim.world().raster.clone(), log.steps)
}

#[test]
fn a_gif_of_n_frames_decodes_to_n_frames_of_the_stated_size() {
    let dir = out_dir("gif");
    let (frames, raster, _) = recorded_run(40);
    assert_eq!(frames.len(), 8);
    let path = dir.join("run.gif");
    let summary = write_gif(&frames, &raster, &GifOptions::default(), &path).unwrap();
    assert_eq!((summary.frames, summary.width, summary.height), (8, 800, summary.height));
    assert!(summary.width <= GIF_MAX_WIDTH);

    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options.read_info(std::fs::File::open(&path).unwrap()).unwrap();
    assert_eq!((decoder.width() as u32, decoder.height() as u32), (summary.width, summary.height));
    let mut n = 0;
    let mut first = None;
    while let Some(f) = decoder.read_next_frame().unwrap() {
        assert_eq!((f.width as u32, f.height as u32), (summary.width, summary.height));
        if n == 0 {
            first = Some(f.buffer.to_vec());
        }
        n += 1;
    }
    assert_eq!(n, 8);
    // The palette keeps the drawing colours: an obstacle pixel and a free pixel are exact.
    let first = first.unwrap();
    let v = Viewport::fit(&raster, 800, 600);
    let rgb = |p: Vec2| {
        let (x, y) = v.to_pixel(p);
        let i = (y as usize * summary.width as usize + x as usize) * 4;
        [first[i], first[i + 1], first[i + 2]]
    };
    assert_eq!(rgb(Vec2::new(44.5, 70.5)), OBSTACLE_COLOUR);
    assert_eq!(rgb(Vec2::new(60.5, 50.5)), FREE_COLOUR);
    // The step number is written on the frame: the legend's first row has dark text pixels.
    let dark = (v.height + 10..v.height + 30)
        .flat_map(|y| (0..200).map(move |x| (x, y)))
        .filter(|&(x, y)| first[(y * summary.width + x) as usize * 4] < 80)
        .count();
    assert!(dark > 30, "{dark} text pixels");
}

#[test]
fn the_gif_recorder_writes_one_frame_every_n_steps_like_recorded_frames() {
    let dir = out_dir("recorder");
    let mut scenario = Scenario::builtin("extractor").unwrap();
    scenario.robots.count = 12;
    let mut sim = Simulation::new(&scenario).unwrap();
    let options = GifOptions { every: 5, ..GifOptions::default() };
    let mut gif = GifRecorder::new(dir.join("live.gif"), options.clone());
    let mut recorder = Recorder::every(5);
    sim.run(40, &mut (&mut gif, &mut recorder));
    gif.capture(&sim).unwrap(); // step 40 is already in: not written twice
    assert_eq!(gif.frames(), 8);
    assert!(!dir.join("live.gif").exists(), "the file appears only when finished");
    let live = gif.finish().unwrap();
    assert_eq!(live.frames, 8);
    let replay = write_gif(&recorder.frames, &sim.world().raster, &options, dir.join("replay.gif")).unwrap();
    assert_eq!((live.width, live.height), (replay.width, replay.height));
    assert_eq!(std::fs::read(&live.path).unwrap(), std::fs::read(&replay.path).unwrap());
    let names: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names.len(), 2, "no temporary file left: {names:?}");

    // Nothing recorded: no file, an error.
    let empty = GifRecorder::new(dir.join("empty.gif"), GifOptions::default());
    assert!(matches!(empty.finish(), Err(RenderError::Empty(_))));
    // Dropped before the end: the temporary file goes too.
    let mut dropped = GifRecorder::new(dir.join("dropped.gif"), GifOptions::default());
    dropped.capture(&sim).unwrap();
    drop(dropped);
    let names: Vec<_> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names.len(), 2, "{names:?}");
}

#[test]
fn run_charts_decode_with_the_stated_size_and_show_their_lines() {
    let dir = out_dir("charts");
    let (_, _, metrics) = recorded_run(120);
    let paths = write_run_charts(&metrics, dir.join("charts")).unwrap();
    assert_eq!(paths.len(), RUN_CHARTS.len());
    for p in &paths {
        let img = decode(p);
        assert_eq!(img.dimensions(), CHART_SIZE, "{}", p.display());
    }
    // The activities chart draws the explore line in explore's colour.
    let img = decode(&paths[3]);
    let explore = img.pixels().filter(|p| p.0 == ACTIVITY_COLOURS[2]).count();
    assert!(explore > 100, "{explore} explore pixels");
    // No steps: an error, no file.
    let err = write_run_charts(&[], dir.join("none")).unwrap_err();
    assert!(matches!(err, RenderError::Empty(_)), "{err}");
}

#[test]
fn experiment_charts_decode_with_the_stated_size_and_mark_the_paper() {
    let dir = out_dir("experiments");
    let marks = paper_corridor_marks();
    let types: Vec<(String, Vec<f64>)> = marks
        .iter()
        .map(|(name, mean)| (name.clone(), (0..50).map(|i| mean - 40.0 + 80.0 * (i as f64 / 49.0)).collect()))
        .collect();
    let path = dir.join("corridor.png");
    corridor_chart(&types, &marks, &path).unwrap();
    let img = decode(&path);
    assert_eq!(img.dimensions(), CHART_SIZE);
    let paper = img.pixels().filter(|p| p.0 == [204, 51, 17]).count();
    assert!(paper > 400, "{paper} paper-mark pixels");
    // Without the paper's values: no mark.
    corridor_chart(&types, &[], dir.join("unmarked.png")).unwrap();
    let unmarked = decode(&dir.join("unmarked.png"));
    assert_eq!(unmarked.pixels().filter(|p| p.0 == [204, 51, 17]).count(), 0);

    let points: Vec<(f64, f64, f64, f64)> =
        (0..=10).map(|k| k as f64 / 10.0).map(|a| (a, 20.0 + a, 18.0 + a, 22.0 + a)).collect();
    let path = dir.join("alpha.png");
    alpha_chart(&points, &path).unwrap();
    assert_eq!(decode(&path).dimensions(), CHART_SIZE);
    assert!(matches!(alpha_chart(&[], dir.join("x.png")), Err(RenderError::Empty(_))));
    assert!(matches!(corridor_chart(&[], &marks, dir.join("x.png")), Err(RenderError::Empty(_))));
}

#[test]
fn rendering_the_same_run_twice_gives_the_same_bytes() {
    let dir = out_dir("determinism");
    let (frames, raster, metrics) = recorded_run(30);
    let last = frames.last().unwrap();
    let options = SnapshotOptions { signal_rings: true, ..SnapshotOptions::default() };
    for k in 0..2 {
        write_snapshot(last, &raster, &options, dir.join(format!("snapshot{k}.png"))).unwrap();
        write_surface(last, &raster, &SurfaceOptions::default(), dir.join(format!("surface{k}.png"))).unwrap();
        write_gif(&frames, &raster, &GifOptions::default(), dir.join(format!("run{k}.gif"))).unwrap();
        write_run_charts(&metrics, dir.join(format!("charts{k}"))).unwrap();
    }
    let same = |a: PathBuf, b: PathBuf| assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap(), "{a:?}");
    same(dir.join("snapshot0.png"), dir.join("snapshot1.png"));
    same(dir.join("surface0.png"), dir.join("surface1.png"));
    same(dir.join("run0.gif"), dir.join("run1.gif"));
    for name in RUN_CHARTS {
        same(dir.join("charts0").join(name), dir.join("charts1").join(name));
    }
    // And a later frame is a different picture.
    let other = dir.join("first.png");
    write_snapshot(&frames[0], &raster, &options, &other).unwrap();
    assert_ne!(std::fs::read(other).unwrap(), std::fs::read(dir.join("snapshot0.png")).unwrap());
}

#[test]
fn a_large_world_fits_and_its_robots_are_single_pixels() {
    let dir = out_dir("large");
    let raster = Raster::new(3000, 1500, 1.0).unwrap();
    let options = SnapshotOptions::default();
    let r = robot(0, Vec2::new(1500.3, 700.2), Activity::Task(5));
    let mut f = frame(vec![r]);
    f.base_position = Vec2::new(100.0, 100.0);
    let path = dir.join("large.png");
    write_snapshot(&f, &raster, &options, &path).unwrap();
    let img = decode(&path);
    let v = viewport(&raster, &options);
    assert_eq!((v.width, v.height), (1200, 600));
    assert!(img.width() == 1200 && img.height() > 600);
    let (x, y) = v.to_pixel(r.position);
    let near: Vec<[u8; 3]> = (-1..=1)
        .flat_map(|dy| (-1..=1).map(move |dx| (dx, dy)))
        .map(|(dx, dy)| img.get_pixel((x as i32 + dx) as u32, (y as i32 + dy) as u32).0)
        .collect();
    assert!(near.contains(&ACTIVITY_COLOURS[5]), "{near:?}");
}

#[test]
fn a_file_that_cannot_be_written_is_an_io_error() {
    let dir = out_dir("io");
    std::fs::write(dir.join("file"), b"x").unwrap();
    let err = write_snapshot(&frame(vec![]), &small_raster(), &SnapshotOptions::default(), dir.join("file/a.png"))
        .unwrap_err();
    assert!(matches!(err, RenderError::Io { .. }), "{err}");
    assert!(err.to_string().contains("file"), "{err}");
}

#[test]
fn a_snapshot_series_writes_every_nth_step_and_run_pictures_write_the_set() {
    let dir = out_dir("series");
    let mut scenario = Scenario::builtin("extractor").unwrap();
    scenario.robots.count = 8;
    let mut sim = Simulation::new(&scenario).unwrap();
    let mut series = SnapshotSeries::new(dir.join("snaps"), 10, SnapshotOptions::default());
    let mut log = MetricsLog::default();
    sim.run(35, &mut (&mut series, &mut log));
    let written = series.finish().unwrap();
    let names: Vec<String> = written.iter().map(|p| p.file_name().unwrap().to_string_lossy().into_owned()).collect();
    assert_eq!(names, ["snapshot-000010.png", "snapshot-000020.png", "snapshot-000030.png"]);
    for p in &written {
        assert_eq!(decode(p).width(), 1120);
    }

    let out = dir.join("altruist-out");
    let files = write_run_pictures(&sim.frame(), &sim.world().raster, &log.steps, &out).unwrap();
    assert_eq!(files.len(), 2 + RUN_CHARTS.len());
    assert_eq!(files[0], out.join(SNAPSHOT_FILE));
    assert_eq!(files[1], out.join(SURFACE_FILE));
    for f in &files {
        assert!(decode(f).width() > 0, "{}", f.display());
    }
}

#[test]
fn what_is_drawn_on_the_map_stays_off_the_legend() {
    let raster = small_raster();
    let options = SnapshotOptions { signal_rings: true, ..SnapshotOptions::default() };
    let renderer = SnapshotRenderer::new(&raster, &options).unwrap();
    let mut near_edge = robot(0, Vec2::new(3.0, 0.6), Activity::Task(3));
    near_edge.signal = Signal { intensity: -0.5, variation: -0.1, sign: -1.0 };
    near_edge.emitting = true;
    near_edge.velocity = Vec2::new(0.0, -0.5);
    let with = renderer.render(&frame(vec![near_edge]));
    let without = renderer.render(&frame(vec![]));
    let v = renderer.viewport();
    // The ring (4 units = 240 pixels) and the vector reach past the map's bottom edge; below the
    // legend's status row the two pictures are the same.
    assert!(with.height() > v.height + 40);
    for y in v.height + 32..with.height() {
        for x in 0..with.width() {
            assert_eq!(with.pixel(x, y), without.pixel(x, y), "pixel {x},{y}");
        }
    }
    // On the map, the ring is there.
    let (cx, cy) = v.to_pixel(near_edge.position);
    let ring = with.pixel((cx + 240.0) as u32, cy as u32);
    assert_ne!(ring, FREE_COLOUR);
}
