//! Conversion of the Python arguments: float64 / bool 1-D arrays (any strides) and
//! name-keyed dicts; a value that does not convert is an `InvalidParameterError`
//! naming the argument.

use crate::errors::{invalid, to_py};
use numpy::{PyReadonlyArray1, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use reentry_core::error::check_same_length;

/// A float64 1-D array argument `name` as a vector.
pub fn f64_vec(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    let a: PyReadonlyArray1<'_, f64> = obj
        .extract()
        .map_err(|_| invalid(name, describe(obj), "a float64 1-D numpy array"))?;
    Ok(match a.as_slice() {
        Ok(s) => s.to_vec(),
        Err(_) => a.as_array().iter().copied().collect(),
    })
}

/// An optional float64 1-D array argument.
pub fn f64_vec_opt(name: &str, obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<Vec<f64>>> {
    obj.filter(|o| !o.is_none()).map(|o| f64_vec(name, o)).transpose()
}

/// A bool 1-D array argument `name` as a vector.
pub fn bool_vec(name: &str, obj: &Bound<'_, PyAny>) -> PyResult<Vec<bool>> {
    let a: PyReadonlyArray1<'_, bool> = obj
        .extract()
        .map_err(|_| invalid(name, describe(obj), "a bool 1-D numpy array"))?;
    Ok(a.as_array().iter().copied().collect())
}

/// What a Python object is, for an error message.
fn describe(obj: &Bound<'_, PyAny>) -> String {
    let ty = obj
        .get_type()
        .name()
        .map(|n| n.to_string())
        .unwrap_or_else(|_| "?".into());
    match obj.cast::<numpy::PyUntypedArray>() {
        Ok(a) => format!("a {}-D array of {}", a.ndim(), a.dtype()),
        Err(_) => format!("a {ty}"),
    }
}

/// Check that the named arrays have one length; returns it.
pub fn same_length(columns: &[(&str, usize)]) -> PyResult<usize> {
    check_same_length(columns).map_err(to_py)
}

/// The (key, float) pairs of a dict argument `name`; a key that is not a str or a value
/// that is not a float is an error naming it.
pub fn f64_pairs(name: &str, d: &Bound<'_, PyDict>) -> PyResult<Vec<(String, f64)>> {
    d.iter()
        .map(|(k, v)| {
            let k: String = k
                .extract()
                .map_err(|_| invalid(name, describe(&k), "a dict with str keys"))?;
            let x: f64 = v.extract().map_err(|_| invalid(&k, describe(&v), "a float"))?;
            Ok((k, x))
        })
        .collect()
}

/// The (key, float64 array) pairs of a dict argument `name`.
pub fn f64_columns(name: &str, d: &Bound<'_, PyDict>) -> PyResult<Vec<(String, Vec<f64>)>> {
    d.iter()
        .map(|(k, v)| {
            let k: String = k
                .extract()
                .map_err(|_| invalid(name, describe(&k), "a dict with str keys"))?;
            let x = f64_vec(&k, &v)?;
            Ok((k, x))
        })
        .collect()
}
