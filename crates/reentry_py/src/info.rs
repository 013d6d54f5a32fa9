//! The core's tables exported as data: the limits and defaults, the dispersion
//! parameters, the built-in data tables, the vehicle file's schema.

use crate::errors::to_py;
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use reentry_core::limits::{LIMITS, PARACHUTE_PARAMETERS, PARAMETERS};
use reentry_core::tables;

/// Every named default and limit of the core: name -> {default, low, high, unit, doc}
/// (`default` None where there is none).
#[pyfunction]
pub fn limits<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let out = PyDict::new(py);
    for l in &LIMITS {
        let d = PyDict::new(py);
        d.set_item("default", l.default)?;
        d.set_item("low", l.low)?;
        d.set_item("high", l.high)?;
        d.set_item("unit", l.unit)?;
        d.set_item("doc", l.doc)?;
        out.set_item(l.name, d)?;
    }
    Ok(out)
}

/// The dispersion parameters, in sampling order: {name, unit, low, high, doc,
/// requires} (`requires`: the vehicle section a parameter needs, `"parachute"` for the
/// parachute's, else None).
#[pyfunction]
pub fn parameters<'py>(py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
    PARAMETERS
        .iter()
        .map(|p| {
            let d = PyDict::new(py);
            d.set_item("name", p.name)?;
            d.set_item("unit", p.unit)?;
            d.set_item("low", p.low)?;
            d.set_item("high", p.high)?;
            d.set_item("doc", p.doc)?;
            d.set_item(
                "requires",
                if PARACHUTE_PARAMETERS.contains(p) {
                    Some("parachute")
                } else {
                    None
                },
            )?;
            Ok(d)
        })
        .collect()
}

/// Names of the built-in tables.
#[pyfunction]
pub fn builtin_tables() -> Vec<&'static str> {
    tables::builtin_table_names()
}

/// A pair of float64 arrays.
type ArrayPair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// A built-in table's (x, y).
#[pyfunction]
pub fn builtin_table<'py>(py: Python<'py>, name: &str) -> PyResult<ArrayPair<'py>> {
    let t = tables::builtin_table(name).map_err(to_py)?;
    Ok((t.x.into_pyarray(py), t.y.into_pyarray(py)))
}

/// The vehicle file's schema (`reentry_core::schema`): sections, keys with type, unit,
/// default, allowed range and meaning, segment kinds, table keys, built-in tables.
#[pyfunction]
pub fn vehicle_schema(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    py.import("json")?
        .call_method1("loads", (reentry_core::schema::vehicle_schema_json(),))
}
