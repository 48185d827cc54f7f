//! Rust panics as Python exceptions: [`guard`] runs a closure and turns a panic into
//! [`InternalError`], so a bug in the library never takes the interpreter down.

use std::panic::{AssertUnwindSafe, catch_unwind};

use pyo3::create_exception;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

create_exception!(
    altruist,
    InternalError,
    PyRuntimeError,
    "A bug inside altruist (a Rust panic), with the panic's message. The object it happened on is unusable afterwards."
);

/// The message of a panic's payload.
pub fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_owned()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "a panic without a message".to_owned()
    }
}

/// Runs `f`, turning a panic into `Err(message)`.
pub fn catch<T>(f: impl FnOnce() -> T) -> Result<T, String> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|payload| panic_message(payload.as_ref()))
}

/// Runs `f`, turning a panic into [`InternalError`].
pub fn guard<T>(f: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    catch(f).unwrap_or_else(|message| Err(internal(&message)))
}

/// An [`InternalError`] for a panic with `message`.
pub fn internal(message: &str) -> PyErr {
    InternalError::new_err(format!("internal error (a bug in altruist, please report it): {message}"))
}

/// Panics with `message` inside [`guard`]: lets the tests check that a panic becomes an
/// exception. Not part of the API.
#[pyfunction]
#[pyo3(name = "_panic")]
pub fn raise_panic(message: &str) -> PyResult<()> {
    guard(|| panic!("{message}"))
}
