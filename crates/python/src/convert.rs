//! Values between Python and the scenario's TOML tree, and JSON values (metrics, summaries) to
//! Python; dotted keys (`model.alpha`, `world.mines[0].radius`) as `altruist run --set` reads them.

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// One part of a dotted key: a table entry, optionally indexed (`mines[0]`).
fn parts(key: &str) -> Option<Vec<(&str, Option<usize>)>> {
    key.split('.')
        .map(|part| match part.split_once('[') {
            Some((name, rest)) => rest.strip_suffix(']')?.parse::<usize>().ok().map(|i| (name, Some(i))),
            None => Some((part, None)),
        })
        .collect()
}

/// The value at dotted `key` in `root`, or `None` when there is none.
pub fn lookup<'a>(root: &'a toml::Value, key: &str) -> Option<&'a toml::Value> {
    let mut slot = root;
    for (name, index) in parts(key)? {
        slot = slot.as_table()?.get(name)?;
        if let Some(i) = index {
            slot = slot.as_array()?.get(i)?;
        }
    }
    Some(slot)
}

/// Every settable key of `root`, dotted, in the tree's order: tables are walked into, arrays of
/// tables are indexed (`world.mines[0].radius`), other arrays are leaves.
pub fn leaf_keys(root: &toml::Value) -> Vec<String> {
    fn walk(value: &toml::Value, prefix: &str, out: &mut Vec<String>) {
        match value {
            toml::Value::Table(t) => {
                for (name, v) in t {
                    let key = if prefix.is_empty() { name.clone() } else { format!("{prefix}.{name}") };
                    walk(v, &key, out);
                }
            }
            toml::Value::Array(items) if !items.is_empty() && items.iter().all(toml::Value::is_table) => {
                for (i, v) in items.iter().enumerate() {
                    walk(v, &format!("{prefix}[{i}]"), out);
                }
            }
            _ => out.push(prefix.to_owned()),
        }
    }
    let mut out = Vec::new();
    walk(root, "", &mut out);
    out
}

/// A Python value as TOML: `bool`, `int`, `float`, `str`, lists or tuples of them, dicts.
pub fn to_toml(value: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if value.is_instance_of::<PyBool>() {
        return Ok(toml::Value::Boolean(value.extract()?));
    }
    if value.is_instance_of::<PyInt>() {
        return Ok(toml::Value::Integer(value.extract()?));
    }
    if value.is_instance_of::<PyFloat>() {
        return Ok(toml::Value::Float(value.extract()?));
    }
    if value.is_instance_of::<PyString>() {
        return Ok(toml::Value::String(value.extract()?));
    }
    if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = value.extract()?;
        return items.iter().map(to_toml).collect::<PyResult<Vec<_>>>().map(toml::Value::Array);
    }
    if let Ok(dict) = value.cast::<PyDict>() {
        let mut table = toml::Table::new();
        for (k, v) in dict.iter() {
            table.insert(k.extract()?, to_toml(&v)?);
        }
        return Ok(toml::Value::Table(table));
    }
    // NumPy scalars: `numpy.bool_`, then integers, then other numbers through `float`.
    if let Ok(b) = value.extract::<bool>() {
        return Ok(toml::Value::Boolean(b));
    }
    if let Ok(i) = value.extract::<i64>() {
        return Ok(toml::Value::Integer(i));
    }
    if let Ok(x) = value.extract::<f64>() {
        return Ok(toml::Value::Float(x));
    }
    let kind = value.get_type().name()?;
    Err(PyTypeError::new_err(format!(
        "cannot use a {kind} as a scenario value: expected bool, int, float, str or a list"
    )))
}

/// A TOML value as Python.
pub fn from_toml<'py>(py: Python<'py>, value: &toml::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match value {
        toml::Value::String(s) => s.into_pyobject(py)?.into_any(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any(),
        toml::Value::Float(x) => x.into_pyobject(py)?.into_any(),
        toml::Value::Boolean(b) => b.into_pyobject(py)?.to_owned().into_any(),
        toml::Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any(),
        toml::Value::Array(items) => {
            let list = PyList::empty(py);
            for v in items {
                list.append(from_toml(py, v)?)?;
            }
            list.into_any()
        }
        toml::Value::Table(t) => {
            let dict = PyDict::new(py);
            for (k, v) in t {
                dict.set_item(k, from_toml(py, v)?)?;
            }
            dict.into_any()
        }
    })
}

/// A JSON value as Python.
pub fn from_json<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match value {
        serde_json::Value::Null => py.None().into_bound(py),
        serde_json::Value::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        serde_json::Value::Number(n) => {
            if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        serde_json::Value::String(s) => s.into_pyobject(py)?.into_any(),
        serde_json::Value::Array(items) => {
            let list = PyList::empty(py);
            for v in items {
                list.append(from_json(py, v)?)?;
            }
            list.into_any()
        }
        serde_json::Value::Object(map) => {
            let dict = PyDict::new(py);
            for (k, v) in map {
                dict.set_item(k, from_json(py, v)?)?;
            }
            dict.into_any()
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tree() -> toml::Value {
        toml::from_str("name = 'x'\n[model]\nalpha = 0.7\n[[mines]]\nradius = 2.0\n[[mines]]\nradius = 3.0\n[start]\npositions = [[1.0, 2.0]]\n")
            .unwrap()
    }

    #[test]
    fn lookup_follows_dots_and_indices() {
        let t = tree();
        assert_eq!(lookup(&t, "model.alpha"), Some(&toml::Value::Float(0.7)));
        assert_eq!(lookup(&t, "mines[1].radius"), Some(&toml::Value::Float(3.0)));
        assert_eq!(lookup(&t, "mines[2].radius"), None);
        assert_eq!(lookup(&t, "model.beta"), None);
        assert_eq!(lookup(&t, "mines[x].radius"), None);
        assert_eq!(lookup(&t, "name.inner"), None);
    }

    #[test]
    fn leaf_keys_index_arrays_of_tables_only() {
        // Tables are sorted by key; the array of positions is one value.
        let keys = leaf_keys(&tree());
        assert_eq!(keys, ["mines[0].radius", "mines[1].radius", "model.alpha", "name", "start.positions"]);
    }
}
