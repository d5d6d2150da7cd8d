//! Library results as Python objects: serde types through `pythonize` (the same
//! `Serialize` impls the CLI prints with `serde_json`, so the same keys in the same
//! order), with non-finite floats as `None` as `serde_json` writes them (`null`).

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyFloat, PyList};
use serde::Serialize;

/// `value` as Python dicts, lists, floats, ints, strings and `None`, key for key and
/// number for number what `serde_json::to_string` of it reads back as.
pub fn to_python<'py, T: Serialize + ?Sized>(
    py: Python<'py>,
    value: &T,
) -> PyResult<Bound<'py, PyAny>> {
    let object = pythonize::pythonize(py, value)
        .map_err(|e| PyRuntimeError::new_err(format!("cannot convert the result: {e}")))?;
    null_non_finite(&object)
}

/// Replaces non-finite floats by `None` in nested dicts and lists (serde_json's `null`).
fn null_non_finite<'py>(object: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    let py = object.py();
    if let Ok(f) = object.cast::<PyFloat>() {
        if !f.value().is_finite() {
            return Ok(py.None().into_bound(py));
        }
    } else if let Ok(dict) = object.cast::<PyDict>() {
        for (key, value) in dict.iter() {
            let replaced = null_non_finite(&value)?;
            if !replaced.is(&value) {
                dict.set_item(key, replaced)?;
            }
        }
    } else if let Ok(list) = object.cast::<PyList>() {
        for (i, value) in list.iter().enumerate() {
            let replaced = null_non_finite(&value)?;
            if !replaced.is(&value) {
                list.set_item(i, replaced)?;
            }
        }
    }
    Ok(object.clone())
}
