//! The exception family of `reentry_mc._core` and the mapping of every core error
//! to its own exception, variant by variant:
//!
//! - `ReentryError(ValueError)`: the base (raised itself only for internal errors);
//! - `InvalidParameterError(ReentryError)` from `CoreError::InvalidParameter`,
//!   attributes `field`, `value`, `allowed`;
//! - `ConfigError(ReentryError)` from `CoreError::Parse`, attributes `what`, `key`
//!   (dotted path or None), `line` (int or None), `reason`;
//! - `TableError(ReentryError)` from `CoreError::Table`, attributes `table`, `reason`.
//!
//! `str(e)` is the core's message.

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use reentry_core::CoreError;

create_exception!(
    reentry_mc._core,
    ReentryError,
    PyValueError,
    "Base of the errors of reentry_mc's core (a ValueError)."
);
create_exception!(
    reentry_mc._core,
    InvalidParameterError,
    ReentryError,
    "A parameter is outside its allowed range, NaN, or inconsistent (attributes: field, value, allowed)."
);
create_exception!(
    reentry_mc._core,
    ConfigError,
    ReentryError,
    "A configuration document could not be read (attributes: what, key, line, reason)."
);
create_exception!(
    reentry_mc._core,
    TableError,
    ReentryError,
    "A data table is malformed (attributes: table, reason)."
);

/// `err` with the attributes `attrs` set on its exception instance.
fn with_attributes<'py>(py: Python<'py>, err: PyErr, attrs: &[(&str, Bound<'py, PyAny>)]) -> PyErr {
    let value = err.value(py);
    for (k, v) in attrs {
        if let Err(e) = value.setattr(*k, v) {
            return e;
        }
    }
    err
}

/// The Python exception of a core error.
pub fn to_py(e: CoreError) -> PyErr {
    let message = e.to_string();
    Python::attach(|py| {
        let s = |x: String| -> Bound<'_, PyAny> { x.into_pyobject(py).expect("a str converts").into_any() };
        match e {
            CoreError::InvalidParameter { field, value, allowed } => with_attributes(
                py,
                InvalidParameterError::new_err(message),
                &[("field", s(field)), ("value", s(value)), ("allowed", s(allowed))],
            ),
            CoreError::Parse {
                what,
                key,
                line,
                reason,
            } => {
                let key = key.into_pyobject(py).expect("an optional str converts").into_any();
                let line = line.into_pyobject(py).expect("an optional int converts").into_any();
                with_attributes(
                    py,
                    ConfigError::new_err(message),
                    &[("what", s(what)), ("key", key), ("line", line), ("reason", s(reason))],
                )
            }
            CoreError::Table { table, reason } => with_attributes(
                py,
                TableError::new_err(message),
                &[("table", s(table)), ("reason", s(reason))],
            ),
        }
    })
}

/// An `InvalidParameterError` for a value the binding could not convert (wrong type or shape).
pub fn invalid(field: &str, value: impl std::fmt::Display, allowed: &str) -> PyErr {
    to_py(CoreError::invalid(field, value, allowed))
}

/// A `ReentryError` for a failure that is not the caller's (a panic, a thread pool
/// that cannot start); the message starts with "internal error".
pub fn internal(what: impl std::fmt::Display) -> PyErr {
    ReentryError::new_err(format!("internal error: {what}"))
}

/// Run `f`, turning a panic into a `ReentryError` ("internal error: ...").
///
/// Why: a panic inside a rayon worker is re-raised by `ThreadPool::install` on the
/// calling thread; uncaught, pyo3 would turn it into `pyo3_runtime.PanicException`,
/// which derives from `BaseException`, not `Exception`: it would escape the Python
/// layer's `except Exception` handlers (and a Dask worker's task error handling) and
/// would not belong to the `ReentryError` family. The core does not panic on user
/// input, so such a panic is a bug, reported as one.
pub fn guarded<T>(f: impl FnOnce() -> T) -> PyResult<T> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).map_err(|p| {
        let what = p
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| p.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "a panic in the core".into());
        internal(what)
    })
}

/// Register the exception classes in the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("ReentryError", py.get_type::<ReentryError>())?;
    m.add("InvalidParameterError", py.get_type::<InvalidParameterError>())?;
    m.add("ConfigError", py.get_type::<ConfigError>())?;
    m.add("TableError", py.get_type::<TableError>())?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rayon::prelude::*;

    #[test]
    fn a_panic_in_a_rayon_worker_becomes_an_error_not_an_abort() {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let r = guarded(|| {
            pool.install(|| {
                (0..64)
                    .into_par_iter()
                    .map(|i| if i == 37 { panic!("boom at {i}") } else { i })
                    .sum::<i32>()
            })
        });
        assert!(r.is_err());
        assert_eq!(
            guarded(|| pool.install(|| (0..4).into_par_iter().sum::<i32>())).ok(),
            Some(6)
        );
    }
}
