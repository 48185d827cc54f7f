//! Per-step outputs of one run, as observers: the metrics time series (`run --series FILE.csv`)
//! and every robot's trajectory (`run --trajectories FILE`).
//!
//! Both record the steps whose number is a multiple of `every` (and step 0, before the first
//! step, when the caller records it with `record`). Files are written to a temporary name and
//! renamed when finished, so an interrupted run leaves no file that looks complete.
//!
//! ```
//! use altruist_experiments::series::SeriesRecorder;
//! use altruist_sim::{Scenario, Simulation};
//!
//! let mut s = Scenario::builtin("extractor").unwrap();
//! s.robots.count = 5;
//! let mut sim = Simulation::new(&s).unwrap();
//! let mut series = SeriesRecorder::every(10);
//! sim.run(30, &mut series);
//! let csv = series.to_csv();
//! assert_eq!(csv.lines().count(), 1 + 3); // the header, steps 10, 20, 30
//! assert!(csv.starts_with("step,extracted,delivered,"));
//! ```

use std::fs::File;
use std::io::{BufWriter, Write as _};
use std::path::{Path, PathBuf};

use altruist_sim::{ACTIVITY_NAMES, ExtractorRobots, Metrics, Observer, Simulation, activity_index};

use crate::output::{OutputError, write_atomic};

/// The columns of the series before the robots per activity (`robots_<activity>`).
pub const SERIES_COLUMNS: [&str; 12] = [
    "step",
    "extracted",
    "delivered",
    "carried",
    "mine_volume_left",
    "overlaps",
    "mean_personal",
    "mean_interactive",
    "emitting",
    "at_mines",
    "exhausted",
    "first_arrival",
];

/// The metrics of every `every`-th step, in memory (one row of a few dozen bytes per step).
#[derive(Clone, Debug, Default)]
pub struct SeriesRecorder {
    every: u64,
    rows: Vec<Metrics>,
}

impl SeriesRecorder {
    /// Keeps one step in `every` (at least 1).
    pub fn every(every: u64) -> SeriesRecorder {
        SeriesRecorder { every: every.max(1), rows: Vec::new() }
    }

    /// Records `sim`'s metrics now, whatever the step (e.g. step 0).
    pub fn record<B: ExtractorRobots>(&mut self, sim: &Simulation<B>) {
        self.rows.push(*sim.metrics());
    }

    /// The rows kept.
    pub fn rows(&self) -> &[Metrics] {
        &self.rows
    }

    /// The header line's fields.
    pub fn columns() -> Vec<String> {
        SERIES_COLUMNS
            .iter()
            .map(|c| c.to_string())
            .chain(ACTIVITY_NAMES.iter().map(|n| format!("robots_{}", n.replace('-', "_"))))
            .collect()
    }

    /// The series as CSV, a header line first.
    pub fn to_csv(&self) -> String {
        let mut out = Self::columns().join(",");
        out.push('\n');
        for m in &self.rows {
            let first = m.first_arrival.map_or(String::new(), |s| s.to_string());
            out.push_str(&format!(
                "{},{:?},{:?},{:?},{:?},{},{:?},{:?},{},{},{},{first}",
                m.step,
                m.extracted,
                m.delivered,
                m.carried,
                m.mine_volume_left,
                m.overlaps,
                m.mean_personal,
                m.mean_interactive,
                m.emitting,
                m.at_mines,
                m.exhausted,
            ));
            for c in m.activities {
                out.push_str(&format!(",{c}"));
            }
            out.push('\n');
        }
        out
    }

    /// Writes the CSV to `path`, whole.
    pub fn write(&self, path: &Path) -> Result<(), OutputError> {
        write_atomic(path, self.to_csv().as_bytes())
    }
}

impl<B: ExtractorRobots> Observer<B> for SeriesRecorder {
    fn on_step(&mut self, sim: &Simulation<B>) {
        if sim.step_count().is_multiple_of(self.every) {
            self.record(sim);
        }
    }
}

/// The columns of a trajectories file.
pub const TRAJECTORY_COLUMNS: [&str; 7] = ["step", "robot_id", "x", "y", "task", "personal", "interactive"];

/// The file format of a trajectories file, chosen by its extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrajectoryFormat {
    /// `.arrow`, `.feather`, `.ipc`: Arrow IPC file (pandas `read_feather`, polars `read_ipc`).
    Arrow,
    /// `.csv`.
    Csv,
}

impl TrajectoryFormat {
    /// The format for `path`'s extension, or `None` for another.
    pub fn of(path: &Path) -> Option<TrajectoryFormat> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "arrow" | "feather" | "ipc" => Some(TrajectoryFormat::Arrow),
            "csv" => Some(TrajectoryFormat::Csv),
            _ => None,
        }
    }
}

/// One recorded step of every robot, as columns.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrajectoryBatch {
    /// Step of every row.
    pub step: u64,
    /// Robot ids.
    pub robot_id: Vec<u32>,
    /// Centre x.
    pub x: Vec<f32>,
    /// Centre y.
    pub y: Vec<f32>,
    /// Activity index into [`ACTIVITY_NAMES`].
    pub task: Vec<u8>,
    /// `P`.
    pub personal: Vec<f32>,
    /// `I`.
    pub interactive: Vec<f32>,
}

impl TrajectoryBatch {
    /// The robots of `sim` now, from its frame.
    pub fn of<B: ExtractorRobots>(sim: &Simulation<B>) -> TrajectoryBatch {
        let frame = sim.frame();
        let n = frame.robots.len();
        let mut b = TrajectoryBatch {
            step: frame.step,
            robot_id: Vec::with_capacity(n),
            x: Vec::with_capacity(n),
            y: Vec::with_capacity(n),
            task: Vec::with_capacity(n),
            personal: Vec::with_capacity(n),
            interactive: Vec::with_capacity(n),
        };
        for r in &frame.robots {
            b.robot_id.push(r.robot_id);
            b.x.push(r.position.x);
            b.y.push(r.position.y);
            // Fewer than 256 activity kinds.
            b.task.push(activity_index(r.activity) as u8);
            b.personal.push(r.personal);
            b.interactive.push(r.signal.intensity);
        }
        b
    }
}

/// Streams trajectories to a file, one batch per recorded step; [`TrajectoryWriter::finish`]
/// renames the finished file into place. A write error is kept and returned by `finish`.
pub struct TrajectoryWriter {
    every: u64,
    path: PathBuf,
    tmp: PathBuf,
    sink: Sink,
    error: Option<OutputError>,
    rows: u64,
}

enum Sink {
    Csv(BufWriter<File>),
    Arrow(Box<crate::arrow_ipc::ArrowWriter>),
    Closed,
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |source| OutputError::Io { path: path.to_path_buf(), source }
}

impl TrajectoryWriter {
    /// Starts `path` (format by extension: see [`TrajectoryFormat`]), keeping one step in `every`.
    pub fn create(path: &Path, every: u64) -> Result<TrajectoryWriter, OutputError> {
        let format = TrajectoryFormat::of(path).ok_or_else(|| OutputError::Io {
            path: path.to_path_buf(),
            source: std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "expected a .arrow, .feather, .ipc or .csv file",
            ),
        })?;
        let name = path.file_name().ok_or_else(|| OutputError::NoFileName(path.to_path_buf()))?;
        let mut tmp_name = std::ffi::OsString::from(".");
        tmp_name.push(name);
        tmp_name.push(format!(".tmp.{}", std::process::id()));
        let tmp = path.with_file_name(tmp_name);
        let file = BufWriter::new(File::create(&tmp).map_err(io_err(&tmp))?);
        let sink = match format {
            TrajectoryFormat::Csv => {
                let mut w = file;
                writeln!(w, "{}", TRAJECTORY_COLUMNS.join(",")).map_err(io_err(&tmp))?;
                Sink::Csv(w)
            }
            TrajectoryFormat::Arrow => Sink::Arrow(Box::new(crate::arrow_ipc::ArrowWriter::new(file, &tmp)?)),
        };
        Ok(TrajectoryWriter { every: every.max(1), path: path.to_path_buf(), tmp, sink, error: None, rows: 0 })
    }

    /// Writes the robots of `sim` now, whatever the step (e.g. step 0).
    pub fn record<B: ExtractorRobots>(&mut self, sim: &Simulation<B>) {
        if self.error.is_some() {
            return;
        }
        let batch = TrajectoryBatch::of(sim);
        self.rows += batch.robot_id.len() as u64;
        let result = match &mut self.sink {
            Sink::Csv(w) => write_csv(w, &batch).map_err(io_err(&self.tmp)),
            Sink::Arrow(a) => a.write(&batch),
            Sink::Closed => Ok(()),
        };
        if let Err(e) = result {
            self.error = Some(e);
        }
    }

    /// Rows written so far.
    pub fn rows(&self) -> u64 {
        self.rows
    }

    /// Finishes the file and renames it into place; returns its path.
    pub fn finish(mut self) -> Result<PathBuf, OutputError> {
        let sink = std::mem::replace(&mut self.sink, Sink::Closed);
        let result = match (self.error.take(), sink) {
            (Some(e), _) => Err(e),
            (None, Sink::Csv(mut w)) => w.flush().map_err(io_err(&self.tmp)),
            (None, Sink::Arrow(a)) => a.finish(),
            (None, Sink::Closed) => Ok(()),
        };
        let result = result.and_then(|()| std::fs::rename(&self.tmp, &self.path).map_err(io_err(&self.path)));
        if result.is_err() {
            let _ = std::fs::remove_file(&self.tmp);
        }
        result.map(|()| self.path.clone())
    }
}

impl Drop for TrajectoryWriter {
    fn drop(&mut self) {
        // Not finished (an error elsewhere, a panic): leave nothing behind.
        if !matches!(self.sink, Sink::Closed) {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

impl<B: ExtractorRobots> Observer<B> for TrajectoryWriter {
    fn on_step(&mut self, sim: &Simulation<B>) {
        if sim.step_count().is_multiple_of(self.every) {
            self.record(sim);
        }
    }
}

fn write_csv(w: &mut impl std::io::Write, b: &TrajectoryBatch) -> std::io::Result<()> {
    for i in 0..b.robot_id.len() {
        writeln!(
            w,
            "{},{},{:?},{:?},{},{:?},{:?}",
            b.step, b.robot_id[i], b.x[i], b.y[i], ACTIVITY_NAMES[b.task[i] as usize], b.personal[i], b.interactive[i]
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use altruist_sim::Scenario;

    fn small() -> Simulation {
        let mut s = Scenario::builtin("extractor").unwrap();
        s.robots.count = 6;
        Simulation::new(&s).unwrap()
    }

    #[test]
    fn series_rows_follow_the_metrics() {
        let mut sim = small();
        let mut series = SeriesRecorder::every(5);
        series.record(&sim);
        sim.run(20, &mut series);
        let steps: Vec<u64> = series.rows().iter().map(|m| m.step).collect();
        assert_eq!(steps, [0, 5, 10, 15, 20]);
        assert_eq!(series.rows()[4], *sim.metrics());
        let csv = series.to_csv();
        let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        assert_eq!(header.len(), SERIES_COLUMNS.len() + ACTIVITY_NAMES.len());
        assert_eq!(header[header.len() - 1], "robots_idle");
        let last: Vec<&str> = csv.lines().nth(5).unwrap().split(',').collect();
        assert_eq!(last.len(), header.len());
        assert_eq!(last[0], "20");
        let robots: u32 = last[SERIES_COLUMNS.len()..].iter().map(|c| c.parse::<u32>().unwrap()).sum();
        assert_eq!(robots, 6, "every robot is in one activity");
    }

    #[test]
    fn csv_trajectories_hold_every_robot_of_every_recorded_step() {
        let dir = std::env::temp_dir().join(format!("altruist-traj-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.csv");
        let mut sim = small();
        let mut w = TrajectoryWriter::create(&path, 4).unwrap();
        sim.run(8, &mut w);
        assert_eq!(w.rows(), 12);
        assert!(!path.exists(), "no file under the final name before finish");
        w.finish().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "step,robot_id,x,y,task,personal,interactive");
        assert_eq!(lines.len(), 13);
        let frame = sim.frame();
        let r = &frame.robots[5];
        let want = format!("8,{},{:?},{:?},", r.robot_id, r.position.x, r.position.y);
        assert!(lines[12].starts_with(&want), "{} vs {want}", lines[12]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
