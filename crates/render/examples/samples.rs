//! Renders sample pictures of the default run into a folder (default `/tmp/render-samples`):
//! `cargo run -p altruist-render --example samples -- [DIR] [STEPS]`.

use altruist_render::{
    GifOptions, GifRecorder, SnapshotOptions, SurfaceOptions, alpha_chart, corridor_chart, paper_corridor_marks,
    write_run_charts, write_snapshot, write_surface,
};
use altruist_sim::{MetricsLog, Scenario, Simulation};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let dir = std::path::PathBuf::from(args.next().unwrap_or_else(|| "/tmp/render-samples".into()));
    let steps: u64 = args.next().map(|s| s.parse()).transpose()?.unwrap_or(600);
    std::fs::create_dir_all(&dir)?;

    let scenario = Scenario::builtin("extractor").ok_or("no extractor scenario")?;
    let mut sim = Simulation::new(&scenario)?;
    let mut log = MetricsLog::default();
    let mut gif = GifRecorder::new(dir.join("run.gif"), GifOptions { every: 10, ..GifOptions::default() });
    gif.capture(&sim)?;
    // Keep the frame with the most emitting robots for the surface picture.
    let mut busiest = sim.frame();
    for _ in 0..steps {
        sim.step(&mut (&mut log, &mut gif));
        if sim.metrics().emitting > busiest.metrics.emitting {
            busiest = sim.frame();
        }
    }
    gif.capture(&sim)?;
    let summary = gif.finish()?;
    println!("{}: {} frames of {}×{}", summary.path.display(), summary.frames, summary.width, summary.height);

    let frame = sim.frame();
    let raster = &sim.world().raster;
    write_snapshot(&frame, raster, &SnapshotOptions::default(), dir.join("snapshot.png"))?;
    write_snapshot(
        &frame,
        raster,
        &SnapshotOptions { signal_rings: true, ..SnapshotOptions::default() },
        dir.join("snapshot-rings.png"),
    )?;
    write_surface(&frame, raster, &SurfaceOptions::default(), dir.join("surface.png"))?;
    println!("busiest step {} with {} emitting", busiest.step, busiest.metrics.emitting);
    write_surface(&busiest, raster, &SurfaceOptions::default(), dir.join("surface-busiest.png"))?;
    write_snapshot(
        &busiest,
        raster,
        &SnapshotOptions { signal_rings: true, ..SnapshotOptions::default() },
        dir.join("snapshot-busiest.png"),
    )?;
    for p in write_run_charts(&log.steps, dir.join("charts"))? {
        println!("{}", p.display());
    }

    // The corridor.
    let corridor = Scenario::builtin("corridor").ok_or("no corridor scenario")?;
    let mut sim = Simulation::new(&corridor)?;
    sim.run(60, &mut ());
    write_snapshot(
        &sim.frame(),
        &sim.world().raster,
        &SnapshotOptions { signal_rings: true, ..SnapshotOptions::default() },
        dir.join("corridor.png"),
    )?;
    write_surface(&sim.frame(), &sim.world().raster, &SurfaceOptions::default(), dir.join("corridor-surface.png"))?;

    // Experiment charts on made-up data shaped like the paper's.
    let types: Vec<(String, Vec<f64>)> = paper_corridor_marks()
        .iter()
        .enumerate()
        .map(|(k, (name, mean))| {
            let runs = (0..200).map(|i| mean * (0.6 + 0.8 * (((i * 37 + k * 11) % 101) as f64 / 100.0))).collect();
            (name.clone(), runs)
        })
        .collect();
    corridor_chart(&types, &paper_corridor_marks(), dir.join("corridor-chart.png"))?;
    let alpha: Vec<(f64, f64, f64, f64)> =
        (0..=10).map(|k| k as f64 / 10.0).map(|a| (a, 30.0 + 4.0 * a, 27.0 + 4.0 * a, 33.0 + 4.0 * a)).collect();
    alpha_chart(&alpha, dir.join("alpha-chart.png"))?;
    // One frame of the animation, decoded back, to look at.
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options.read_info(std::fs::File::open(dir.join("run.gif"))?)?;
    let mut kept = None;
    let mut index = 0;
    while let Some(f) = decoder.read_next_frame()? {
        if index == summary.frames / 2 {
            kept = Some((f.width as u32, f.height as u32, f.buffer.to_vec()));
        }
        index += 1;
    }
    if let Some((w, h, rgba)) = kept {
        image::RgbaImage::from_raw(w, h, rgba).ok_or("bad frame")?.save(dir.join("run-middle-frame.png"))?;
    }
    // The large world: 10 000 robots, a fraction of a pixel per cell.
    let large = Scenario::builtin("extractor-large").ok_or("no large scenario")?;
    let mut sim = Simulation::new(&large)?;
    sim.run(20, &mut ());
    let started = std::time::Instant::now();
    write_snapshot(&sim.frame(), &sim.world().raster, &SnapshotOptions::default(), dir.join("large.png"))?;
    write_surface(&sim.frame(), &sim.world().raster, &SurfaceOptions::default(), dir.join("large-surface.png"))?;
    println!("large world pictures in {:.2} s", started.elapsed().as_secs_f64());
    println!("samples in {}", dir.display());
    Ok(())
}
