//! `altruist.Simulation`: stepping with the GIL released and Ctrl-C honoured, the robots as NumPy
//! arrays (one buffer per quantity, in robot-id order), metrics, frames and pictures.

use altruist_render::{SnapshotOptions, SurfaceGrid, SurfaceOptions};
use altruist_sim::{ACTIVITY_NAMES, Metrics, Raster, RobotState, Scenario, Simulation, activity_index};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::from_json;
use crate::maps::{MapSource, PyMap};
use crate::panic::{catch, guard, internal};
use crate::scenario::PyScenario;

/// Robot-steps between two checks for signals (Ctrl-C) while stepping: a few thousand, so a check
/// comes every millisecond or so whatever the number of robots.
pub const ROBOT_STEPS_PER_CHECK: u64 = 4096;

/// Steps run between two checks for signals with `robots` robots: at least one.
pub fn steps_per_check(robots: usize) -> u64 {
    (ROBOT_STEPS_PER_CHECK / (robots.max(1) as u64)).max(1)
}

/// One `float32` per robot.
type Floats<'py> = Bound<'py, PyArray1<f32>>;

/// A running simulation of a scenario.
///
/// ``step(n)`` runs ``n`` synchronous steps with the GIL released (other Python threads run
/// meanwhile) and stops with ``KeyboardInterrupt`` on Ctrl-C. The robots are read as NumPy arrays
/// indexed by robot id: ``positions()``, ``velocities()``, ``tasks()``, ``satisfaction()``...
#[pyclass(name = "Simulation", module = "altruist")]
pub struct PySimulation {
    sim: Simulation,
    /// Set when a step panicked: the state may be half-updated, so it is not used again.
    broken: Option<String>,
}

fn sim_error(e: altruist_sim::SimError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

impl PySimulation {
    fn sim(&self) -> PyResult<&Simulation> {
        match &self.broken {
            Some(message) => Err(internal(&format!("this simulation panicked earlier ({message})"))),
            None => Ok(&self.sim),
        }
    }

    /// One value per robot, in id order.
    fn per_robot<T: Copy + Default>(
        &self,
        f: impl Fn(altruist_sim::model::Vec2, &RobotState) -> T,
    ) -> PyResult<Vec<T>> {
        let robots = self.sim()?.robots();
        let mut out = vec![T::default(); robots.len()];
        for (id, p, s) in robots.iter() {
            out[id as usize] = f(p, s);
        }
        Ok(out)
    }

    /// One value of each extractor robot's own state, in id order.
    fn per_own<T: Copy + Default>(&self, f: impl Fn(&altruist_sim::ExtractorState) -> T) -> PyResult<Vec<T>> {
        let robots = self.sim()?.robots();
        let mut out = vec![T::default(); robots.len()];
        for (id, _, own) in robots.iter_own() {
            out[id as usize] = f(own);
        }
        Ok(out)
    }

    /// Two values per robot as an `(n, 2)` array, in id order.
    fn pairs<'py>(
        &self,
        py: Python<'py>,
        f: impl Fn(altruist_sim::model::Vec2, &RobotState) -> [f32; 2],
    ) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let n = self.sim()?.robots().len();
        let flat: Vec<f32> = self.per_robot(f)?.into_iter().flatten().collect();
        let array = Array2::from_shape_vec((n, 2), flat).map_err(|e| internal(&e.to_string()))?;
        Ok(array.into_pyarray(py))
    }
}

fn build(scenario: &Scenario, raster: Option<Raster>) -> PyResult<Simulation> {
    guard(|| {
        match raster {
            Some(r) => Simulation::with_raster(scenario, r),
            None => Simulation::new(scenario),
        }
        .map_err(sim_error)
    })
}

fn metrics_dict<'py>(py: Python<'py>, m: &Metrics) -> PyResult<Bound<'py, PyDict>> {
    let json = serde_json::to_value(m).map_err(|e| internal(&e.to_string()))?;
    let dict = from_json(py, &json)?.cast_into::<PyDict>()?;
    let activities = PyDict::new(py);
    for (name, count) in ACTIVITY_NAMES.iter().zip(m.activities) {
        activities.set_item(name, count)?;
    }
    dict.set_item("activities", activities)?;
    Ok(dict)
}

#[pymethods]
impl PySimulation {
    /// A simulation of ``scenario`` (its map must be built in: ``extractor``, ``corridor``,
    /// inline ASCII; for a map file use ``Simulation.on_map``). ``seed`` replaces the scenario's.
    #[new]
    #[pyo3(signature = (scenario, seed = None))]
    fn new(scenario: &PyScenario, seed: Option<u64>) -> PyResult<PySimulation> {
        let mut s = scenario.inner.clone();
        if let Some(seed) = seed {
            s.seed = seed;
        }
        Ok(PySimulation { sim: build(&s, None)?, broken: None })
    }

    /// A simulation on a map file (ROS YAML, MovingAI ``.map``, PNG, PGM) or a loaded ``Map``:
    /// ``scenario``'s robots and model (default: the built-in extractor), the base and mines placed
    /// automatically, seeded, on free space reachable from the base, as ``altruist run --map``.
    #[staticmethod]
    #[pyo3(signature = (map, scenario = None, seed = None, unknown_free = false))]
    fn on_map(
        map: MapSource,
        scenario: Option<&PyScenario>,
        seed: Option<u64>,
        unknown_free: bool,
    ) -> PyResult<PySimulation> {
        let loaded = match map {
            MapSource::Loaded(m) => m,
            MapSource::Path(path) => PyMap::load(&path, unknown_free)?,
        };
        let mut base = match scenario {
            Some(s) => s.inner.clone(),
            None => Scenario::builtin("extractor").ok_or_else(|| internal("no built-in extractor"))?,
        };
        if let Some(seed) = seed {
            base.seed = seed;
        }
        let (placed, raster) = loaded.place(&base)?;
        Ok(PySimulation { sim: build(&placed, Some(raster))?, broken: None })
    }

    /// Runs ``n`` steps with the GIL released; Ctrl-C raises ``KeyboardInterrupt`` within a few
    /// thousand robot-steps (the steps done so far stay done).
    #[pyo3(signature = (n = 1))]
    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        self.sim()?;
        let chunk = steps_per_check(self.sim.robots().len());
        let mut left = n;
        while left > 0 {
            let k = chunk.min(left);
            let sim = &mut self.sim;
            let outcome = py.detach(|| {
                catch(|| {
                    for _ in 0..k {
                        sim.step(&mut ());
                    }
                })
            });
            if let Err(message) = outcome {
                let err = internal(&message);
                self.broken = Some(message);
                return Err(err);
            }
            left -= k;
            py.check_signals()?;
        }
        Ok(())
    }

    /// Steps done so far.
    #[getter]
    fn step_count(&self) -> PyResult<u64> {
        Ok(self.sim()?.step_count())
    }

    /// Number of robots.
    #[getter]
    fn robot_count(&self) -> PyResult<usize> {
        Ok(self.sim()?.robots().len())
    }

    fn __len__(&self) -> PyResult<usize> {
        self.robot_count()
    }

    /// A copy of the scenario this simulation runs (with its map placed, for ``on_map``).
    #[getter]
    fn scenario(&self) -> PyResult<PyScenario> {
        Ok(PyScenario { inner: self.sim()?.scenario().clone() })
    }

    /// Size of the world ``(width, height)``, world units.
    #[getter]
    fn world_size(&self) -> PyResult<(f32, f32)> {
        let s = self.sim()?.world().raster.world_size();
        Ok((s.x, s.y))
    }

    /// Runs the step on all cores (``True``, the default) or on one; the results are the same to
    /// the bit.
    fn set_parallel(&mut self, parallel: bool) -> PyResult<()> {
        self.sim()?;
        self.sim.set_parallel(parallel);
        Ok(())
    }

    /// Robot centres, ``float32`` array of shape ``(n, 2)``, row ``i`` = robot ``i``.
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        self.pairs(py, |p, _| [p.x, p.y])
    }

    /// Velocities (the last step's displacement), ``float32`` array of shape ``(n, 2)``.
    fn velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        self.pairs(py, |_, s| [s.velocity.x, s.velocity.y])
    }

    /// Each robot's activity as an index into ``ACTIVITY_NAMES``, ``uint8`` array of shape ``(n,)``.
    fn tasks<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<u8>>> {
        Ok(self.per_robot(|_, s| activity_index(s.activity) as u8)?.into_pyarray(py))
    }

    /// ``(P, I)``: personal satisfaction and interactive signal of each robot, two ``float32``
    /// arrays of shape ``(n,)``, both in ``[-1, 1]``.
    fn satisfaction<'py>(&self, py: Python<'py>) -> PyResult<(Floats<'py>, Floats<'py>)> {
        let personal = self.per_robot(|_, s| s.personal)?.into_pyarray(py);
        let interactive = self.per_robot(|_, s| s.signal.intensity)?.into_pyarray(py);
        Ok((personal, interactive))
    }

    /// Whether each robot broadcasts its signal, ``bool`` array of shape ``(n,)``.
    fn emitting<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<bool>>> {
        Ok(self.per_robot(|_, s| s.emitting)?.into_pyarray(py))
    }

    /// Energy left in each robot's battery, ``float32`` array of shape ``(n,)``.
    fn energy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f32>>> {
        Ok(self.per_own(|o| o.energy)?.into_pyarray(py))
    }

    /// Material in each robot's container, ``float32`` array of shape ``(n,)``.
    fn load<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray1<f32>>> {
        Ok(self.per_own(|o| o.load)?.into_pyarray(py))
    }

    /// Totals at the end of the last step: ``delivered``, ``extracted``, ``overlaps``,
    /// ``mean_personal``, ``mean_interactive``, ``activities`` (robots per activity name)...
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        metrics_dict(py, self.sim()?.metrics())
    }

    /// The state at the end of the last step, as the renderer and the viewer see it: ``step``,
    /// ``metrics``, ``mines`` (list of dicts), ``base_position``, ``base_radius``,
    /// ``robot_radius``, ``signal_range`` and ``robots``, a dict of arrays in id order
    /// (``position``, ``velocity``, ``activity``, ``personal``, ``interactive``, ``emitting``,
    /// ``energy``, ``load``).
    fn frame<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let f = self.sim()?.frame();
        let d = PyDict::new(py);
        d.set_item("step", f.step)?;
        d.set_item("metrics", metrics_dict(py, &f.metrics)?)?;
        let mines = PyList::empty(py);
        for m in &f.mines {
            let md = PyDict::new(py);
            md.set_item("position", (m.position.x, m.position.y))?;
            md.set_item("radius", m.radius)?;
            md.set_item("volume", m.volume)?;
            md.set_item("initial_volume", m.initial_volume)?;
            mines.append(md)?;
        }
        d.set_item("mines", mines)?;
        d.set_item("base_position", (f.base_position.x, f.base_position.y))?;
        d.set_item("base_radius", f.base_radius)?;
        d.set_item("robot_radius", f.robot_radius)?;
        d.set_item("signal_range", f.signal_range)?;
        let robots = PyDict::new(py);
        robots.set_item("position", self.positions(py)?)?;
        robots.set_item("velocity", self.velocities(py)?)?;
        robots.set_item("activity", self.tasks(py)?)?;
        let (personal, interactive) = self.satisfaction(py)?;
        robots.set_item("personal", personal)?;
        robots.set_item("interactive", interactive)?;
        robots.set_item("emitting", self.emitting(py)?)?;
        robots.set_item("energy", self.energy(py)?)?;
        robots.set_item("load", self.load(py)?)?;
        d.set_item("robots", robots)?;
        Ok(d)
    }

    /// The dissatisfaction surface ``Z(X, Y)`` of §4.2 (minus the emitted ``I`` signals, each
    /// spread over its range) at the centre of every map cell: ``float32`` array of shape
    /// ``(rows, columns)``, row 0 at the bottom (``plt.imshow(z, origin="lower")``).
    fn surface<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let sim = self.sim()?;
        let grid = guard(|| Ok(SurfaceGrid::of_raster(&sim.frame(), &sim.world().raster)))?;
        let shape = (grid.rows as usize, grid.columns as usize);
        let array = Array2::from_shape_vec(shape, grid.values).map_err(|e| internal(&e.to_string()))?;
        Ok(array.into_pyarray(py))
    }

    /// The map's obstacles: ``bool`` array of shape ``(rows, columns)``, row 0 at the bottom,
    /// like ``surface()``.
    fn obstacles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<bool>>> {
        let raster = &self.sim()?.world().raster;
        let (w, h) = (raster.width() as usize, raster.height() as usize);
        let array = Array2::from_shape_fn((h, w), |(row, column)| raster.is_blocked(column as i64, row as i64));
        Ok(array.into_pyarray(py))
    }

    /// Writes a snapshot of the last step as PNG (like the paper's Fig. 5 and
    /// ``altruist run --snapshot``).
    #[pyo3(signature = (path, signal_rings = true))]
    fn snapshot_png(&self, py: Python<'_>, path: std::path::PathBuf, signal_rings: bool) -> PyResult<()> {
        let sim = self.sim()?;
        let options = SnapshotOptions { signal_rings, ..SnapshotOptions::default() };
        let (frame, raster) = (sim.frame(), &sim.world().raster);
        py.detach(|| guard(|| altruist_render::write_snapshot(&frame, raster, &options, &path).map_err(render_error)))
    }

    /// Writes the dissatisfaction surface (heat map above a 3-D view) as PNG, like
    /// ``altruist run --surface``.
    fn surface_png(&self, py: Python<'_>, path: std::path::PathBuf) -> PyResult<()> {
        let sim = self.sim()?;
        let (frame, raster) = (sim.frame(), &sim.world().raster);
        py.detach(|| {
            guard(|| {
                altruist_render::write_surface(&frame, raster, &SurfaceOptions::default(), &path).map_err(render_error)
            })
        })
    }

    fn __repr__(&self) -> String {
        let s = self.sim.scenario();
        format!(
            "Simulation(scenario={:?}, robots={}, seed={}, step={})",
            s.name,
            self.sim.robots().len(),
            s.seed,
            self.sim.step_count()
        )
    }
}

fn render_error(e: altruist_render::RenderError) -> PyErr {
    match e {
        altruist_render::RenderError::Io { .. } => PyOSError::new_err(e.to_string()),
        other => PyValueError::new_err(other.to_string()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_check_every_few_thousand_robot_steps() {
        // 4096 / 50 = 81 steps of the extractor between checks, one step of 10,000 robots.
        assert_eq!(steps_per_check(50), 81);
        assert_eq!(steps_per_check(10_000), 1);
        assert_eq!(steps_per_check(0), 4096);
    }
}
