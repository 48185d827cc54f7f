//! Animated GIFs of snapshots.
//!
//! [`GifRecorder`] is an observer that renders and encodes one snapshot every `N` steps while the
//! run goes on, so memory stays at one frame whatever the length of the run or the number of
//! robots (a recorded run of the large world would hold every robot of every kept step). For a
//! run already recorded (a [`altruist_sim::Recorder`] or a trace), [`write_gif`] does the same
//! from the frames.
//!
//! Colours go through one fixed global palette: every colour a snapshot is drawn with is in it
//! exactly, the anti-aliased edges and text take the nearest of a 6×6×6 colour cube and a grey
//! ramp. The palette never changes from frame to frame, so nothing flickers, and the output is
//! the same bytes for the same frames.

use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::LazyLock;

use altruist_sim::{Frame, Observer, Raster, Simulation};

use crate::RenderError;
use altruist_io::TempFile;

use crate::io::{io_error, write_error};
use crate::palette::fixed_colours;
use crate::picture::Picture;
use crate::snapshot::{SnapshotOptions, SnapshotRenderer};

/// The widest an animation's frames may be, pixels.
pub const GIF_MAX_WIDTH: u32 = 800;

/// How an animation is made.
#[derive(Clone, Debug, PartialEq)]
pub struct GifOptions {
    /// [`GifRecorder`] keeps the frame of every step that is a multiple of `every` (the
    /// `--gif-every N` flag; default 10, 0 counts as 1). [`write_gif`] writes all the frames it
    /// is given.
    pub every: u64,
    /// Width of the frames at most, pixels (default and upper bound [`GIF_MAX_WIDTH`]).
    pub max_width: u32,
    /// Time each frame is shown, hundredths of a second (default 8).
    pub delay_cs: u16,
    /// Loop forever (default true) or play once.
    pub repeat: bool,
    /// How each snapshot is drawn; its `max_width` is capped by `max_width` above, and its legend
    /// (which carries the step number) is always drawn.
    pub snapshot: SnapshotOptions,
}

impl Default for GifOptions {
    fn default() -> Self {
        GifOptions {
            every: 10,
            max_width: GIF_MAX_WIDTH,
            delay_cs: 8,
            repeat: true,
            snapshot: SnapshotOptions { max_height: 600, ..SnapshotOptions::default() },
        }
    }
}

impl GifOptions {
    fn snapshot_options(&self) -> SnapshotOptions {
        let max_width = self.max_width.clamp(16, GIF_MAX_WIDTH).min(self.snapshot.max_width.max(16));
        SnapshotOptions { max_width, legend: true, ..self.snapshot.clone() }
    }
}

/// What an animation holds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct GifSummary {
    /// The file written.
    pub path: PathBuf,
    /// Frames in it.
    pub frames: u32,
    /// Frame width, pixels.
    pub width: u32,
    /// Frame height, pixels.
    pub height: u32,
}

struct Open {
    renderer: SnapshotRenderer,
    encoder: gif::Encoder<BufWriter<TempFile>>,
}

/// An observer that writes an animated GIF of the run: one snapshot every
/// [`GifOptions::every`] steps, rendered and encoded at once.
///
/// The file is written under a temporary name and appears whole at [`GifRecorder::finish`];
/// dropped without `finish`, the recorder removes its temporary file. An error while the run goes
/// on (the observer cannot return one) stops the recording and is returned by `finish`.
///
/// ```no_run
/// use altruist_render::{GifOptions, GifRecorder};
/// use altruist_sim::{Scenario, Simulation};
///
/// let mut sim = Simulation::new(&Scenario::builtin("extractor").unwrap()).unwrap();
/// let mut gif = GifRecorder::new("altruist-out/run.gif", GifOptions { every: 20, ..GifOptions::default() });
/// gif.capture(&sim).unwrap(); // the start, step 0
/// sim.run(2000, &mut gif);
/// let summary = gif.finish().unwrap();
/// println!("{} frames in {}", summary.frames, summary.path.display());
/// ```
pub struct GifRecorder {
    path: PathBuf,
    options: GifOptions,
    open: Option<Open>,
    frames: u32,
    last_step: Option<u64>,
    error: Option<String>,
}

impl GifRecorder {
    /// A recorder that will write `path`; nothing is written before the first frame.
    pub fn new(path: impl Into<PathBuf>, options: GifOptions) -> GifRecorder {
        GifRecorder { path: path.into(), options, open: None, frames: 0, last_step: None, error: None }
    }

    /// Frames written so far.
    pub fn frames(&self) -> u32 {
        self.frames
    }

    /// Adds the simulation's current state as a frame, whatever the step (e.g. step 0 before the
    /// run, or the last step after it); a step already written is not written again.
    pub fn capture<B: altruist_sim::ExtractorRobots>(&mut self, sim: &Simulation<B>) -> Result<(), RenderError> {
        if self.last_step == Some(sim.step_count()) {
            return Ok(());
        }
        self.push(&sim.frame(), &sim.world().raster)
    }

    /// Adds `frame` of the world of `raster` (the same world for every frame).
    pub fn push(&mut self, frame: &Frame, raster: &Raster) -> Result<(), RenderError> {
        if let Some(e) = &self.error {
            return Err(RenderError::Earlier(e.clone()));
        }
        let result = self.push_inner(frame, raster);
        if let Err(e) = &result {
            self.error = Some(e.to_string());
        }
        result
    }

    fn push_inner(&mut self, frame: &Frame, raster: &Raster) -> Result<(), RenderError> {
        if self.open.is_none() {
            let renderer = SnapshotRenderer::new(raster, &self.options.snapshot_options())?;
            let (w, h) = renderer.size();
            let file = TempFile::create(&self.path).map_err(|e| write_error(&self.path, e))?;
            // Dropped on failure, the temporary file is removed.
            let mut encoder = gif::Encoder::new(BufWriter::new(file), w as u16, h as u16, &PALETTE.rgb)?;
            encoder.set_repeat(if self.options.repeat { gif::Repeat::Infinite } else { gif::Repeat::Finite(0) })?;
            self.open = Some(Open { renderer, encoder });
        }
        let open = self.open.as_mut().expect("opened above");
        let picture = open.renderer.render(frame);
        let expected = open.renderer.size();
        if (picture.width(), picture.height()) != expected {
            return Err(RenderError::FrameSize {
                index: self.frames,
                found: (picture.width(), picture.height()),
                expected,
            });
        }
        let indices = PALETTE.indices(&picture);
        let gif_frame = gif::Frame {
            width: expected.0 as u16,
            height: expected.1 as u16,
            delay: self.options.delay_cs,
            buffer: indices.into(),
            ..gif::Frame::default()
        };
        open.encoder.write_frame(&gif_frame)?;
        self.frames += 1;
        self.last_step = Some(frame.step);
        Ok(())
    }

    /// Finishes the file and moves it into place.
    pub fn finish(mut self) -> Result<GifSummary, RenderError> {
        if let Some(e) = self.error.take() {
            return Err(RenderError::Earlier(e));
        }
        let Some(open) = self.open.take() else {
            return Err(RenderError::Empty("the animation has no frame"));
        };
        let (width, height) = open.renderer.size();
        let file = open
            .encoder
            .into_inner()
            .map_err(RenderError::from)
            .and_then(|w| w.into_inner().map_err(|e| io_error(&self.path, e.into_error())))?;
        file.persist().map_err(|e| write_error(&self.path, e))?;
        Ok(GifSummary { path: self.path.clone(), frames: self.frames, width, height })
    }
}

impl<B: altruist_sim::ExtractorRobots> Observer<B> for GifRecorder {
    fn on_step(&mut self, sim: &Simulation<B>) {
        let every = self.options.every.max(1);
        if self.error.is_none() && sim.step_count().is_multiple_of(every) {
            // The error is kept and returned by `finish`.
            let _ = self.capture(sim);
        }
    }
}

/// Writes an animated GIF of recorded `frames` (all of them, in order) of the world of `raster`.
pub fn write_gif(
    frames: &[Frame],
    raster: &Raster,
    options: &GifOptions,
    path: impl AsRef<Path>,
) -> Result<GifSummary, RenderError> {
    if frames.is_empty() {
        return Err(RenderError::Empty("no frames to animate"));
    }
    let mut recorder = GifRecorder::new(path.as_ref(), options.clone());
    for frame in frames {
        recorder.push(frame, raster)?;
    }
    recorder.finish()
}

/// The global palette and a lookup from colour to index.
struct Palette {
    /// 256 RGB triples.
    rgb: Vec<u8>,
    /// Nearest entry for each colour at 5 bits per channel.
    nearest: Vec<u8>,
    /// The fixed colours with their entry index, sorted.
    exact: Vec<([u8; 3], u8)>,
}

static PALETTE: LazyLock<Palette> = LazyLock::new(Palette::new);

fn bucket(c: [u8; 3]) -> usize {
    ((c[0] as usize >> 3) << 10) | ((c[1] as usize >> 3) << 5) | (c[2] as usize >> 3)
}

impl Palette {
    fn new() -> Palette {
        let mut colours: Vec<[u8; 3]> = Vec::new();
        for c in fixed_colours() {
            if !colours.contains(&c) {
                colours.push(c);
            }
        }
        let fixed = colours.len();
        for r in 0..6u8 {
            for g in 0..6u8 {
                for b in 0..6u8 {
                    colours.push([r * 51, g * 51, b * 51]);
                }
            }
        }
        let mut grey = 8u8;
        while colours.len() < 256 {
            colours.push([grey; 3]);
            grey = grey.saturating_add(17);
        }
        colours.truncate(256);
        let dist = |a: [u8; 3], b: [u8; 3]| (0..3).map(|k| (a[k] as i32 - b[k] as i32).pow(2)).sum::<i32>();
        let nearest = (0..1 << 15)
            .map(|i: usize| {
                let c = [((i >> 10) & 31) as u8 * 8 + 4, ((i >> 5) & 31) as u8 * 8 + 4, (i & 31) as u8 * 8 + 4];
                (0..colours.len()).min_by_key(|&k| (dist(c, colours[k]), k)).unwrap_or(0) as u8
            })
            .collect();
        let mut exact: Vec<([u8; 3], u8)> =
            colours.iter().take(fixed).enumerate().map(|(k, c)| (*c, k as u8)).collect();
        exact.sort();
        let rgb = colours.iter().flatten().copied().collect();
        Palette { rgb, nearest, exact }
    }

    fn index(&self, c: [u8; 3]) -> u8 {
        match self.exact.binary_search_by(|e| e.0.cmp(&c)) {
            Ok(i) => self.exact[i].1,
            Err(_) => self.nearest[bucket(c)],
        }
    }

    fn indices(&self, picture: &Picture) -> Vec<u8> {
        let mut out = Vec::with_capacity(picture.width() as usize * picture.height() as usize);
        let mut last = ([0u8, 0, 0], self.index([0, 0, 0]));
        for p in picture.pixmap.data().chunks_exact(4) {
            let c = [p[0], p[1], p[2]];
            if c != last.0 {
                last = (c, self.index(c));
            }
            out.push(last.1);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn palette_keeps_the_drawing_colours_exactly() {
        let entry = |k: u8| -> [u8; 3] { std::array::from_fn(|i| PALETTE.rgb[k as usize * 3 + i]) };
        for c in fixed_colours() {
            assert_eq!(entry(PALETTE.index(c)), c);
        }
        assert_eq!(PALETTE.rgb.len(), 256 * 3);
        // Any other colour maps to something close.
        let c = entry(PALETTE.index([100, 101, 99]));
        assert!((0..3).all(|i| (c[i] as i32 - 100).abs() <= 20), "{c:?}");
    }
}
