//! `altruist.load_map` and `altruist.Map`: map files (ROS YAML, MovingAI, PNG, PGM) read by
//! `altruist-maps`, with its errors as `FileNotFoundError`, `OSError` or `ValueError`.

use std::path::{Path, PathBuf};

use altruist_maps::{CellKind, GridMap, LoadOptions, MapError, MapErrorKind, Placement, UnknownCells};
use altruist_sim::{Raster, Scenario};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray2};
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::panic::guard;

/// A loaded map file: an occupancy grid, row 0 at the top (image order).
#[pyclass(name = "Map", module = "altruist", from_py_object)]
#[derive(Clone)]
pub struct PyMap {
    grid: GridMap,
    path: PathBuf,
    unknown: UnknownCells,
}

/// A map given to `Simulation.on_map`: loaded, or a path to load.
#[derive(FromPyObject)]
pub enum MapSource {
    /// A `Map`.
    Loaded(PyMap),
    /// A file name.
    Path(PathBuf),
}

fn map_error(e: MapError) -> PyErr {
    let message = e.to_string();
    match e.kind() {
        MapErrorKind::Io(io) | MapErrorKind::RosImageIo { source: io, .. } => match io.kind() {
            std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(message),
            _ => PyOSError::new_err(message),
        },
        _ => PyValueError::new_err(message),
    }
}

impl PyMap {
    /// Reads `path`, unknown cells free or obstacles.
    pub fn load(path: &Path, unknown_free: bool) -> PyResult<PyMap> {
        let grid = guard(|| {
            // The command line's default: the process's memory budget, checked from the header.
            let options =
                LoadOptions::default().with_memory_limit(altruist_experiments::limits::MemoryLimit::process_default());
            altruist_maps::load_map(path, &options).map_err(map_error)
        })?;
        let unknown = if unknown_free { UnknownCells::Free } else { UnknownCells::Obstacle };
        Ok(PyMap { grid, path: path.to_path_buf(), unknown })
    }

    /// `base`'s robots and model on this map, the base and mines placed automatically (seeded by
    /// `base.seed`), as `altruist run --map`.
    pub fn place(&self, base: &Scenario) -> PyResult<(Scenario, Raster)> {
        guard(|| {
            let raster = altruist_maps::to_raster(&self.grid, self.unknown).map_err(map_error)?;
            let name = self.path.to_string_lossy();
            let placed =
                altruist_maps::scenario_for_map(base, &name, &self.grid, &raster, base.seed, &Placement::default())
                    .map_err(|e| PyValueError::new_err(format!("{}: {e}", self.path.display())))?;
            Ok((placed, raster))
        })
    }
}

/// Loads a map file, the format chosen by its extension: ``.yaml``/``.yml`` (ROS map_server),
/// ``.map`` (MovingAI), ``.png``/``.pgm`` (dark = obstacle). ``unknown_free`` makes unknown cells
/// free space (default: obstacles). A missing file raises ``FileNotFoundError``, a malformed one
/// ``ValueError`` with its line and column.
#[pyfunction]
#[pyo3(signature = (path, unknown_free = false))]
pub fn load_map(path: PathBuf, unknown_free: bool) -> PyResult<PyMap> {
    PyMap::load(&path, unknown_free)
}

#[pymethods]
impl PyMap {
    /// Columns.
    #[getter]
    fn width(&self) -> u32 {
        self.grid.width
    }

    /// Rows.
    #[getter]
    fn height(&self) -> u32 {
        self.grid.height
    }

    /// World units (metres for ROS maps) per cell side.
    #[getter]
    fn resolution(&self) -> f64 {
        self.grid.resolution
    }

    /// World position of the map's lower-left corner.
    #[getter]
    fn origin(&self) -> (f64, f64) {
        (self.grid.origin[0], self.grid.origin[1])
    }

    /// The file it was read from.
    #[getter]
    fn path(&self) -> PathBuf {
        self.path.clone()
    }

    /// The cells: ``uint8`` array of shape ``(height, width)``, row 0 at the top (image order),
    /// 0 free, 1 occupied, 2 unknown.
    fn cells<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<u8>> {
        let (w, h) = (self.grid.width as usize, self.grid.height as usize);
        let array = Array2::from_shape_fn((h, w), |(row, column)| match self.grid.get(column as u32, row as u32) {
            CellKind::Free => 0u8,
            CellKind::Occupied => 1,
            CellKind::Unknown => 2,
        });
        array.into_pyarray(py)
    }

    /// Cell counts and free regions, as ``altruist map info``: ``free``, ``occupied``,
    /// ``unknown``, ``largest_free_region``, ``regions``...
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = self.grid.stats();
        let d = PyDict::new(py);
        d.set_item("width", s.width)?;
        d.set_item("height", s.height)?;
        d.set_item("world_width", s.world_width)?;
        d.set_item("world_height", s.world_height)?;
        d.set_item("free", s.free)?;
        d.set_item("occupied", s.occupied)?;
        d.set_item("unknown", s.unknown)?;
        d.set_item("largest_free_region", s.largest_free_region)?;
        d.set_item("regions", s.regions)?;
        Ok(d)
    }

    fn __repr__(&self) -> String {
        format!(
            "Map(path={:?}, width={}, height={}, resolution={})",
            self.path.display().to_string(),
            self.grid.width,
            self.grid.height,
            self.grid.resolution
        )
    }
}
