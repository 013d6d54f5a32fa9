//! Thin PyO3 binding of `reentry_core` (the module `reentry_mc._core`): convert the
//! Python inputs to plain Rust values, release the GIL, call the core, convert back.
//! No rule (range, default, schema) lives here: they come from the core. Every core
//! error becomes its own exception of the `ReentryError(ValueError)` family
//! (`errors`).
//!
//! - `errors`: the exceptions and the mapping of the core's errors;
//! - `arrays`: argument conversion (arrays, name-keyed dicts);
//! - `vehicle`: `CoreVehicle` and its aerodynamic functions, the vehicle file forms;
//! - `batch`: `run_batch`, `run_batches` (several points sharing their trajectories) and the column names;
//! - `trajectory`: the trajectory and the atmosphere;
//! - `info`: the limits, the dispersion parameters, the built-in tables, the vehicle schema;
//! - `sampling`: the dispersions' inverse CDFs, the c.g. offset's components, the build.

mod arrays;
mod batch;
mod errors;
mod info;
mod sampling;
mod trajectory;
mod vehicle;

use pyo3::prelude::*;

/// The compiled core of reentry_mc.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    errors::register(m)?;
    m.add_class::<vehicle::PyVehicle>()?;
    m.add_function(wrap_pyfunction!(vehicle::paper_vehicle_json, m)?)?;
    m.add_function(wrap_pyfunction!(vehicle::vehicle_toml_to_json, m)?)?;
    m.add_function(wrap_pyfunction!(vehicle::resolve_table_files, m)?)?;
    m.add_function(wrap_pyfunction!(info::vehicle_schema, m)?)?;
    m.add_function(wrap_pyfunction!(info::limits, m)?)?;
    m.add_function(wrap_pyfunction!(info::parameters, m)?)?;
    m.add_function(wrap_pyfunction!(info::builtin_tables, m)?)?;
    m.add_function(wrap_pyfunction!(info::builtin_table, m)?)?;
    m.add_function(wrap_pyfunction!(trajectory::atmosphere_arrays, m)?)?;
    m.add_function(wrap_pyfunction!(trajectory::deployment_pressure_pa, m)?)?;
    m.add_function(wrap_pyfunction!(trajectory::trajectory, m)?)?;
    m.add_function(wrap_pyfunction!(batch::sample_columns, m)?)?;
    m.add_function(wrap_pyfunction!(batch::output_columns, m)?)?;
    m.add_function(wrap_pyfunction!(batch::status_names, m)?)?;
    m.add_function(wrap_pyfunction!(batch::scheme_names, m)?)?;
    m.add_function(wrap_pyfunction!(batch::time_stages, m)?)?;
    m.add_function(wrap_pyfunction!(batch::nominal_sample, m)?)?;
    m.add_function(wrap_pyfunction!(batch::run_batch, m)?)?;
    m.add_function(wrap_pyfunction!(batch::run_batches, m)?)?;
    m.add_function(wrap_pyfunction!(batch::trajectory_fingerprint, m)?)?;
    m.add_function(wrap_pyfunction!(sampling::inverse_cdf, m)?)?;
    m.add_function(wrap_pyfunction!(sampling::normal_quantile, m)?)?;
    m.add_function(wrap_pyfunction!(sampling::normal_quantile_of_log, m)?)?;
    m.add_function(wrap_pyfunction!(sampling::normal_cdf, m)?)?;
    m.add_function(wrap_pyfunction!(sampling::log_normal_cdf, m)?)?;
    m.add_function(wrap_pyfunction!(sampling::truncated_normal_quantile, m)?)?;
    m.add_function(wrap_pyfunction!(sampling::cg_offset_components, m)?)?;
    m.add_function(wrap_pyfunction!(sampling::cg_offset_polar, m)?)?;
    m.add_function(wrap_pyfunction!(sampling::build_info, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
