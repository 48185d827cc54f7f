//! The paper's experiments (`altruist experiment NAME`) from Python: the same runner, seeds and
//! numbers as the command line, the per-run table handed over column by column.

use altruist_experiments::experiment::{self, ExperimentError, ExperimentOptions};
use altruist_experiments::limits;
use altruist_experiments::{Table, Value};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::to_toml;
use crate::panic::{catch, internal};

/// The element type of a column of the per-run table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnKind {
    /// Floats (and integers mixed with them).
    Float,
    /// Signed integers.
    Int,
    /// Unsigned integers (seeds).
    UInt,
    /// Booleans.
    Bool,
    /// Text, or values of mixed kinds.
    Text,
}

impl ColumnKind {
    fn name(self) -> &'static str {
        match self {
            ColumnKind::Float => "float",
            ColumnKind::Int => "int",
            ColumnKind::UInt => "uint",
            ColumnKind::Bool => "bool",
            ColumnKind::Text => "str",
        }
    }
}

/// The kind of the column made of `values`, missing values apart (`Float` when all are missing).
pub fn column_kind<'a>(values: impl IntoIterator<Item = &'a Value>) -> ColumnKind {
    let mut kind = None;
    for v in values {
        let k = match v {
            Value::Missing => continue,
            Value::Float(_) => ColumnKind::Float,
            Value::Int(_) => ColumnKind::Int,
            Value::UInt(_) => ColumnKind::UInt,
            Value::Bool(_) => ColumnKind::Bool,
            Value::Text(_) => ColumnKind::Text,
        };
        kind = Some(match (kind, k) {
            (None, k) => k,
            (Some(a), b) if a == b => a,
            (
                Some(ColumnKind::Float | ColumnKind::Int | ColumnKind::UInt),
                ColumnKind::Float | ColumnKind::Int | ColumnKind::UInt,
            ) => ColumnKind::Float,
            _ => ColumnKind::Text,
        });
    }
    kind.unwrap_or(ColumnKind::Float)
}

fn value_to_py<'py>(py: Python<'py>, v: &Value, kind: ColumnKind) -> PyResult<Bound<'py, PyAny>> {
    Ok(match (v, kind) {
        (Value::Missing, _) => py.None().into_bound(py),
        (Value::Float(x), _) => x.into_pyobject(py)?.into_any(),
        (Value::Int(i), ColumnKind::Float) => (*i as f64).into_pyobject(py)?.into_any(),
        (Value::UInt(u), ColumnKind::Float) => (*u as f64).into_pyobject(py)?.into_any(),
        (Value::Int(i), _) => i.into_pyobject(py)?.into_any(),
        (Value::UInt(u), _) => u.into_pyobject(py)?.into_any(),
        (Value::Bool(b), _) => b.into_pyobject(py)?.to_owned().into_any(),
        (Value::Text(s), _) => s.into_pyobject(py)?.into_any(),
    })
}

/// The table as a list of `(name, kind, values)`, missing values as `None`.
fn columns<'py>(py: Python<'py>, table: &Table) -> PyResult<Bound<'py, PyList>> {
    let out = PyList::empty(py);
    for (j, name) in table.columns().iter().enumerate() {
        let kind = column_kind(table.rows().iter().filter_map(|r| r.get(j)));
        let values = PyList::empty(py);
        for row in table.rows() {
            match row.get(j) {
                Some(v) => values.append(value_to_py(py, v, kind)?)?,
                None => values.append(py.None())?,
            }
        }
        out.append((name, kind.name(), values))?;
    }
    Ok(out)
}

fn experiment_error(e: ExperimentError) -> PyErr {
    use ExperimentError as E;
    match e {
        E::Unknown(_) | E::TooFewRuns | E::Override(_) | E::Controlled { .. } | E::Modifier(_) | E::Sim { .. } => {
            PyValueError::new_err(e.to_string())
        }
        other => PyRuntimeError::new_err(other.to_string()),
    }
}

/// The experiments' names.
#[pyfunction]
pub fn experiment_names() -> Vec<&'static str> {
    experiment::names()
}

/// Runs experiment `name` with the GIL released; returns a dict with `name`, `table` (the text
/// table the command line prints), `summary_json` and `columns` (see [`columns`]).
#[pyfunction]
#[pyo3(signature = (name, runs = None, seed = 1, threads = None, overrides = Vec::new()))]
pub fn run_experiment<'py>(
    py: Python<'py>,
    name: &str,
    runs: Option<u64>,
    seed: u64,
    threads: Option<usize>,
    overrides: Vec<(String, Bound<'py, PyAny>)>,
) -> PyResult<Bound<'py, PyDict>> {
    if !experiment::names().contains(&name) {
        return Err(experiment_error(ExperimentError::Unknown(name.to_owned())));
    }
    if let Some(r @ (0 | 1)) = runs {
        return Err(PyValueError::new_err(format!("runs={r}: expected at least 2 runs")));
    }
    if threads == Some(0) {
        return Err(PyValueError::new_err("threads=0: expected at least 1 thread"));
    }
    // The command line's limits, from the same library: too many threads, or more runs than the
    // process's memory holds, are refused before anything runs (the interpreter lives on).
    if let Err(e) = limits::check_threads(threads) {
        return Err(PyValueError::new_err(format!("threads={}: {e}", threads.unwrap_or_default())));
    }
    if let Some(runs) = runs
        && let Err(e) = limits::check_experiment_memory(runs, &limits::default_budget())
    {
        return Err(PyValueError::new_err(format!("runs={runs}: {e}")));
    }
    let assignments = overrides
        .iter()
        .map(|(key, value)| Ok(format!("{key}={}", to_toml(value)?)))
        .collect::<PyResult<Vec<String>>>()?;
    let options =
        ExperimentOptions { runs, seed, threads, progress: false, overrides: assignments, modifier: None, base: None };
    let name = name.to_owned();
    let report = py
        .detach(|| catch(|| experiment::run(&name, &options)))
        .map_err(|message| internal(&message))?
        .map_err(experiment_error)?;
    let summary = serde_json::to_string(&report.summary).map_err(|e| internal(&e.to_string()))?;
    let out = PyDict::new(py);
    out.set_item("name", &report.name)?;
    out.set_item("table", &report.text_table)?;
    out.set_item("summary_json", summary)?;
    out.set_item("columns", columns(py, &report.runs)?)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn column_kinds_ignore_missing_values_and_widen_numbers() {
        use Value::*;
        assert_eq!(column_kind(&[UInt(3), Missing, UInt(4)]), ColumnKind::UInt);
        assert_eq!(column_kind(&[Int(3), Float(0.5)]), ColumnKind::Float);
        assert_eq!(column_kind(&[Text("a".into()), Float(0.5)]), ColumnKind::Text);
        assert_eq!(column_kind(&[Bool(true), Missing]), ColumnKind::Bool);
        assert_eq!(column_kind(&[Missing, Missing]), ColumnKind::Float);
    }
}
