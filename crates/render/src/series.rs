//! Pictures of a whole run: a snapshot every `N` steps, and the set of pictures written at the end
//! of a run.

use std::path::{Path, PathBuf};

use altruist_sim::{Frame, Metrics, Observer, Raster, Simulation};

use crate::RenderError;
use crate::charts::write_run_charts;
use crate::io::io_error;
use crate::snapshot::{SnapshotOptions, SnapshotRenderer};
use crate::surface::{SurfaceOptions, write_surface};

/// An observer that writes a snapshot every `every` steps into a folder, as
/// `snapshot-000120.png` (the step, six digits at least): the `--snapshot-every N DIR` flag.
///
/// An error while the run goes on stops the series and is returned by [`SnapshotSeries::finish`].
pub struct SnapshotSeries {
    dir: PathBuf,
    every: u64,
    options: SnapshotOptions,
    renderer: Option<SnapshotRenderer>,
    written: Vec<PathBuf>,
    error: Option<RenderError>,
}

impl SnapshotSeries {
    /// A series into `dir` (created if needed), one snapshot every `every` steps (0 counts as 1).
    pub fn new(dir: impl Into<PathBuf>, every: u64, options: SnapshotOptions) -> SnapshotSeries {
        SnapshotSeries {
            dir: dir.into(),
            every: every.max(1),
            options,
            renderer: None,
            written: Vec::new(),
            error: None,
        }
    }

    /// The file name of the snapshot of `step`.
    pub fn file_name(step: u64) -> String {
        format!("snapshot-{step:06}.png")
    }

    /// Writes the snapshot of `frame` now, whatever its step.
    pub fn write(&mut self, frame: &Frame, raster: &Raster) -> Result<PathBuf, RenderError> {
        if self.renderer.is_none() {
            std::fs::create_dir_all(&self.dir).map_err(|e| io_error(&self.dir, e))?;
            self.renderer = Some(SnapshotRenderer::new(raster, &self.options)?);
        }
        let path = self.dir.join(SnapshotSeries::file_name(frame.step));
        self.renderer.as_ref().expect("made above").render(frame).write_png(&path)?;
        self.written.push(path.clone());
        Ok(path)
    }

    /// The files written so far, in order.
    pub fn written(&self) -> &[PathBuf] {
        &self.written
    }

    /// The files written, or the first error met during the run.
    pub fn finish(self) -> Result<Vec<PathBuf>, RenderError> {
        match self.error {
            Some(e) => Err(e),
            None => Ok(self.written),
        }
    }
}

impl<B: altruist_sim::ExtractorRobots> Observer<B> for SnapshotSeries {
    fn on_step(&mut self, sim: &Simulation<B>) {
        if self.error.is_none()
            && sim.step_count().is_multiple_of(self.every)
            && let Err(e) = self.write(&sim.frame(), &sim.world().raster)
        {
            self.error = Some(e);
        }
    }
}

/// The names of the pictures [`write_run_pictures`] writes, besides the charts
/// ([`crate::RUN_CHARTS`]).
pub const SNAPSHOT_FILE: &str = "snapshot.png";
/// See [`SNAPSHOT_FILE`].
pub const SURFACE_FILE: &str = "surface.png";

/// The pictures of the end of a run, all into `dir` (created if needed): the snapshot of `frame`
/// ([`SNAPSHOT_FILE`], with the signal rings), its dissatisfaction surface ([`SURFACE_FILE`]), and
/// the four charts of `metrics` ([`crate::RUN_CHARTS`]). Returns the files written. (The
/// animation is recorded while the run goes on: [`crate::GifRecorder`].)
pub fn write_run_pictures(
    frame: &Frame,
    raster: &Raster,
    metrics: &[Metrics],
    dir: impl AsRef<Path>,
) -> Result<Vec<PathBuf>, RenderError> {
    let dir = dir.as_ref();
    std::fs::create_dir_all(dir).map_err(|e| io_error(dir, e))?;
    let snapshot = dir.join(SNAPSHOT_FILE);
    let options = SnapshotOptions { signal_rings: true, ..SnapshotOptions::default() };
    SnapshotRenderer::new(raster, &options)?.render(frame).write_png(&snapshot)?;
    let surface = dir.join(SURFACE_FILE);
    write_surface(frame, raster, &SurfaceOptions::default(), &surface)?;
    let mut written = vec![snapshot, surface];
    written.extend(write_run_charts(metrics, dir)?);
    Ok(written)
}
