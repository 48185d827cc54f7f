//! Pictures of an altruist run, made headless: no display, no system font, no graphics library.
//!
//! - **Snapshots** ([`snapshot`], [`write_snapshot`], [`SnapshotRenderer`], and
//!   [`SnapshotSeries`], an observer writing one every `N` steps), like the paper's Fig. 5:
//!   obstacles dark, free space light, the base and each mine with its remaining volume, every robot
//!   a dot in the colour of its task ([`ACTIVITY_COLOURS`]) with its velocity vector, a legend, and
//!   optionally a ring for the signal range of every emitting robot.
//! - **The dissatisfaction surface** `Z(X,Y)` of §4.2 ([`SurfaceGrid`], [`write_surface`]): a heat map
//!   over the map with a colour bar (red peaks = blocking zones, blue pits = attractive zones) above a
//!   3-D view of the same surface like the paper's.
//! - **Animations** ([`GifRecorder`], an [`Observer`](altruist_sim::Observer) that encodes one
//!   snapshot every `N` steps while the run goes on, or [`write_gif`] from recorded frames), with the
//!   step number on every frame and frames at most [`GIF_MAX_WIDTH`] pixels wide.
//! - **Charts** of a run from its per-step [`Metrics`](altruist_sim::Metrics) ([`write_run_charts`]:
//!   delivered volume, mean `P`, mean `I`, robots per task) and of the experiments
//!   ([`corridor_chart`] with the paper's values marked, [`alpha_chart`] with its 95 % band), all
//!   PNG files of [`CHART_SIZE`] pixels.
//! - **All of a run's pictures at once** ([`write_run_pictures`]): snapshot, surface and charts
//!   of the last frame into one folder (the main job's `altruist-out/`), beside the animation.
//!
//! Rendering reads only what the simulator publishes: a [`Frame`](altruist_sim::Frame) and the
//! [`Raster`](altruist_sim::Raster) of the world. Text is drawn with DejaVu Sans, embedded in the
//! binary ([`FONT_TTF`]). Every file is written whole (a temporary file in the same folder, then a
//! rename), and the same input gives the same bytes.
//!
//! ```
//! use altruist_render::{SnapshotOptions, snapshot, write_snapshot};
//! use altruist_sim::{Scenario, Simulation};
//!
//! let mut scenario = Scenario::builtin("extractor").unwrap();
//! scenario.robots.count = 10;
//! let mut sim = Simulation::new(&scenario).unwrap();
//! sim.run(20, &mut ());
//! let (frame, raster) = (sim.frame(), &sim.world().raster);
//!
//! let picture = snapshot(&frame, raster, &SnapshotOptions::default()).unwrap();
//! // The map is 160 × 100 cells: 7 pixels per cell fit in the default 1200 pixels.
//! assert_eq!(picture.viewport().unwrap().width, 1120);
//! // Cell (44, 70) is inside an obstacle: it is drawn dark.
//! let (x, y) = picture.viewport().unwrap().to_pixel(altruist_sim::model::Vec2::new(44.5, 70.5));
//! assert!(picture.pixel(x as u32, y as u32)[0] < 100);
//!
//! let dir = std::env::temp_dir().join(format!("altruist-render-doc-{}", std::process::id()));
//! write_snapshot(&frame, raster, &SnapshotOptions::default(), dir.join("snapshot.png")).unwrap();
//! assert!(dir.join("snapshot.png").is_file());
//! # std::fs::remove_dir_all(&dir).unwrap();
//! ```

#![forbid(unsafe_code)]
// Library code reports errors; it never unwraps (tests may).
#![cfg_attr(not(test), deny(clippy::unwrap_used))]
#![warn(missing_docs)]

mod animation;
mod charts;
mod draw;
mod font;
mod io;
mod palette;
mod picture;
mod plot;
mod series;
mod snapshot;
mod surface;

pub use animation::{GIF_MAX_WIDTH, GifOptions, GifRecorder, GifSummary, write_gif};
pub use charts::{
    CHART_SIZE, ChartLine, ChartPoint, PAPER_CORRIDOR_IMPROVEMENTS, PAPER_CORRIDOR_RANDOM, RUN_CHARTS,
    activities_chart, alpha_chart, corridor_chart, delivered_chart, mean_interactive_chart, mean_personal_chart,
    measure_chart, paper_corridor_marks, write_run_charts,
};
pub use font::{FONT_FAMILY, FONT_LICENSE, FONT_TTF};
pub use palette::{
    ACTIVITY_COLOURS, BASE_COLOUR, BASE_OUTLINE, FREE_COLOUR, MINE_COLOUR, MINE_EMPTY, OBSTACLE_COLOUR,
    RING_ATTRACTIVE, RING_REPULSIVE, SURFACE_STOPS, activity_colour, surface_colour,
};
pub use picture::{Picture, Viewport};
pub use series::{SNAPSHOT_FILE, SURFACE_FILE, SnapshotSeries, write_run_pictures};
pub use snapshot::{SnapshotOptions, SnapshotRenderer, snapshot, write_snapshot};
pub use surface::{SurfaceGrid, SurfaceOptions, surface_heatmap, surface_picture, surface_view_3d, write_surface};

use std::path::PathBuf;

/// Why a picture could not be made or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RenderError {
    /// A file or folder could not be written.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What went wrong.
        source: std::io::Error,
    },
    /// The PNG encoder failed.
    #[error("cannot encode PNG: {0}")]
    Png(#[from] image::ImageError),
    /// The GIF encoder failed.
    #[error("cannot encode GIF: {0}")]
    Gif(#[from] gif::EncodingError),
    /// Plotting a chart or the 3-D surface failed.
    #[error("cannot draw {what}: {message}")]
    Chart {
        /// Which picture.
        what: &'static str,
        /// The plotting library's message.
        message: String,
    },
    /// There is nothing to draw.
    #[error("nothing to draw: {0}")]
    Empty(&'static str),
    /// The picture would be too large or too small.
    #[error("bad picture size {width}×{height}: {why}")]
    Size {
        /// Width, pixels.
        width: u32,
        /// Height, pixels.
        height: u32,
        /// Why.
        why: &'static str,
    },
    /// The frames of an animation do not all have the same map size.
    #[error("frame {index} has size {found:?}, the animation has {expected:?}")]
    FrameSize {
        /// The frame's index among those written.
        index: u32,
        /// Its size.
        found: (u32, u32),
        /// The first frame's size.
        expected: (u32, u32),
    },
    /// The animation was already finished or had failed before.
    #[error("the animation failed earlier: {0}")]
    Earlier(String),
}
