//! Rust errors as Python exceptions.

use std::path::Path;

use pyo3::exceptions::{PyFileNotFoundError, PyValueError};
use pyo3::prelude::*;
use serde::Serialize;

// Declared in module `ftrnav` (where the package re-exports it), so that it
// pickles, e.g. back from a multiprocessing worker.
pyo3::create_exception!(
    ftrnav,
    FtrnavError,
    PyValueError,
    "Input ftrnav rejects (a malformed map, dataset, log or model, a bad task or argument). A ValueError."
);

/// An error and its sources, as one line.
fn chain(e: &(dyn std::error::Error + 'static)) -> String {
    let mut text = e.to_string();
    let mut source = e.source();
    while let Some(s) = source {
        let m = s.to_string();
        if !text.contains(&m) {
            text.push_str(": ");
            text.push_str(&m);
        }
        source = s.source();
    }
    text
}

/// A crate error as [`FtrnavError`].
pub fn to_py<E: std::error::Error + 'static>(e: E) -> PyErr {
    FtrnavError::new_err(chain(&e))
}

/// [`FtrnavError`] with a message.
pub fn bad(message: impl Into<String>) -> PyErr {
    FtrnavError::new_err(message.into())
}

/// `FileNotFoundError` unless `path` exists.
pub fn must_exist(path: &Path) -> PyResult<()> {
    if path.exists() {
        Ok(())
    } else {
        Err(PyFileNotFoundError::new_err(format!("{}: no such file or folder", path.display())))
    }
}

/// A serialisable value as plain Python objects (through JSON, so the
/// field names are exactly those of the crate's JSON output).
pub fn to_object<T: Serialize>(py: Python<'_>, value: &T) -> PyResult<Py<PyAny>> {
    let text = serde_json::to_string(value).map_err(to_py)?;
    Ok(py.import("json")?.call_method1("loads", (text,))?.unbind())
}
