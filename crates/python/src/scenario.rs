//! `altruist.Scenario`: a built-in or TOML scenario, read and changed by dotted key with the
//! rules and messages of `altruist run --set`.

use altruist_sim::Scenario;
use altruist_sim::scenario::overrides::apply_set;
use pyo3::exceptions::{PyKeyError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{from_toml, leaf_keys, lookup, to_toml};

/// A complete scenario: the model's gains, the features, the robots, the world, the horizon.
///
/// Read a value with ``scenario["model.alpha"]`` and change one with
/// ``scenario.set("model.alpha", 0.4)`` (or ``scenario["model.alpha"] = 0.4``): unknown keys and
/// values of the wrong type or out of range raise ``ValueError`` naming the key and what is allowed,
/// exactly as ``altruist run --set`` refuses them.
#[pyclass(name = "Scenario", module = "altruist", eq)]
#[derive(Clone, PartialEq)]
pub struct PyScenario {
    pub inner: Scenario,
}

/// The scenario as a TOML tree, read back from its text so that `f32` values come out as written
/// (`0.7`, not `0.699999988079071`).
fn tree(s: &Scenario) -> PyResult<toml::Value> {
    toml::from_str(&s.to_toml_string()).map_err(|e: toml::de::Error| PyValueError::new_err(e.to_string()))
}

#[pymethods]
impl PyScenario {
    /// A built-in scenario: ``"extractor"`` (§4.1, Fig. 5), ``"corridor"`` (§4.2) or
    /// ``"extractor-large"`` (the extractor at scale).
    #[staticmethod]
    fn builtin(name: &str) -> PyResult<PyScenario> {
        Scenario::builtin(name).map(|inner| PyScenario { inner }).ok_or_else(|| {
            PyValueError::new_err(format!(
                "unknown scenario `{name}`: expected one of {}",
                Scenario::builtin_names().join(", ")
            ))
        })
    }

    /// The names of the built-in scenarios.
    #[staticmethod]
    fn builtin_names() -> Vec<&'static str> {
        Scenario::builtin_names().to_vec()
    }

    /// A scenario from TOML text (the format of ``altruist scenario show``); unknown keys and
    /// values out of range raise ``ValueError`` with ``LINE:COLUMN: message``.
    #[staticmethod]
    fn from_toml(text: &str) -> PyResult<PyScenario> {
        Scenario::from_toml_str(text)
            .map(|inner| PyScenario { inner })
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// The complete scenario as TOML, every parameter written out; ``from_toml`` reads it back.
    fn to_toml(&self) -> String {
        self.inner.to_toml_string()
    }

    /// Sets the value at dotted ``key`` (``"model.alpha"``, ``"world.mines[0].radius"``) and
    /// validates the whole scenario; on error the scenario is left unchanged.
    fn set(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        let literal = to_toml(value)?.to_string();
        let assignment = format!("{key}={literal}");
        let changed = apply_set(&self.inner, &assignment).map_err(|e| {
            // The message names the key already when the value is out of range or the key unknown.
            let message = if e.message.contains(key) { e.message } else { format!("{key}: {}", e.message) };
            PyValueError::new_err(message)
        })?;
        self.inner = changed;
        Ok(())
    }

    /// Sets the number of robots; the ``extractor-large`` world grows with it so that the density
    /// stays the same.
    fn set_robot_count(&mut self, count: u32) -> PyResult<()> {
        let mut s = self.inner.clone();
        s.set_robot_count(count);
        s.validate().map_err(|e| PyValueError::new_err(e.to_string()))?;
        self.inner = s;
        Ok(())
    }

    fn __getitem__<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        let root = tree(&self.inner)?;
        match lookup(&root, key) {
            Some(v) => from_toml(py, v),
            None => Err(PyKeyError::new_err(format!("unknown parameter `{key}`"))),
        }
    }

    fn __setitem__(&mut self, key: &str, value: &Bound<'_, PyAny>) -> PyResult<()> {
        self.set(key, value)
    }

    fn __contains__(&self, key: &str) -> PyResult<bool> {
        Ok(lookup(&tree(&self.inner)?, key).is_some())
    }

    /// Every key that ``set`` accepts, dotted, sorted.
    fn keys(&self) -> PyResult<Vec<String>> {
        Ok(leaf_keys(&tree(&self.inner)?))
    }

    /// The scenario as nested dicts and lists.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        Ok(from_toml(py, &tree(&self.inner)?)?.cast_into::<PyDict>()?)
    }

    /// An independent copy.
    fn copy(&self) -> PyScenario {
        self.clone()
    }

    fn __copy__(&self) -> PyScenario {
        self.clone()
    }

    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> PyScenario {
        self.clone()
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> &str {
        &self.inner.name
    }

    /// The seed of its generators (and of the automatic placement on a map).
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed
    }

    /// Its horizon in steps (what ``altruist run`` runs).
    #[getter]
    fn steps(&self) -> u64 {
        self.inner.steps
    }

    /// Its number of robots.
    #[getter]
    fn robots(&self) -> u32 {
        self.inner.robots.count
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario(name={:?}, robots={}, seed={}, steps={}, alpha={})",
            self.inner.name, self.inner.robots.count, self.inner.seed, self.inner.steps, self.inner.model.alpha
        )
    }
}
