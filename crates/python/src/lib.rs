//! `import altruist`: the simulator, the maps, the pictures and the paper's experiments for Python.
//!
//! This crate is the native half of the Python package (`altruist._native`); the package's own
//! Python files (`python/altruist/`) add what is easier in Python (the `pandas.DataFrame` of an
//! experiment) and the type stubs. Everything goes through the public APIs of the library crates.
//!
//! Three rules hold for every function exposed here:
//!
//! - the library's errors become Python exceptions carrying the library's one-line messages
//!   (`ValueError` for bad input, `FileNotFoundError`/`OSError` for files);
//! - a Rust panic becomes [`InternalError`] (a `RuntimeError`), never a crash of the interpreter;
//! - long work (stepping, experiments) runs with the GIL released, and stepping checks for
//!   signals every [`ROBOT_STEPS_PER_CHECK`] robot-steps so that Ctrl-C stops it.

#![cfg_attr(not(test), deny(clippy::unwrap_used))]

mod convert;
mod experiment;
mod maps;
mod panic;
mod scenario;
mod simulation;

use pyo3::prelude::*;

pub use convert::{leaf_keys, lookup};
pub use panic::InternalError;
pub use simulation::{ROBOT_STEPS_PER_CHECK, steps_per_check};

/// The native module, imported by the package as `altruist._native`.
#[pymodule]
#[pyo3(name = "_native")]
fn native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<simulation::PySimulation>()?;
    m.add_class::<maps::PyMap>()?;
    m.add_function(wrap_pyfunction!(maps::load_map, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::run_experiment, m)?)?;
    m.add_function(wrap_pyfunction!(experiment::experiment_names, m)?)?;
    m.add_function(wrap_pyfunction!(panic::raise_panic, m)?)?;
    m.add("InternalError", m.py().get_type::<InternalError>())?;
    m.add("ACTIVITY_NAMES", altruist_sim::ACTIVITY_NAMES.to_vec())?;
    m.add("ROBOT_STEPS_PER_CHECK", ROBOT_STEPS_PER_CHECK)?;
    Ok(())
}
