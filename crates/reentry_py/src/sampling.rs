//! The sampler's arithmetic (`reentry_core::sampling`) over float64 arrays: the inverse
//! CDF of a distribution, the normal distribution's functions (for tests and for
//! `reentry_mc.distributions`), the c.g. offset's components; and the build's identity.

use crate::arrays::{f64_vec, same_length};
use crate::errors::to_py;
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use reentry_core::sampling::{self, Distribution};

/// A float64 array.
type Array<'py> = Bound<'py, PyArray1<f64>>;

/// `f` applied to each element of the float64 array `x` (argument `name`).
fn map<'py>(py: Python<'py>, name: &str, x: &Bound<'py, PyAny>, f: impl Fn(f64) -> f64) -> PyResult<Array<'py>> {
    Ok(f64_vec(name, x)?
        .into_iter()
        .map(f)
        .collect::<Vec<f64>>()
        .into_pyarray(py))
}

/// The values that the uniforms `u` map to under the distribution `dist_json` (a JSON
/// object as a dispersion specification states it: `{"dist": "normal", "mean": ..., "std": ...}`).
#[pyfunction]
pub fn inverse_cdf<'py>(py: Python<'py>, dist_json: &str, u: &Bound<'py, PyAny>) -> PyResult<Array<'py>> {
    let d = Distribution::from_json(dist_json).map_err(to_py)?;
    map(py, "u", u, |x| d.quantile(x))
}

/// Phi^-1(p), elementwise (AS 241).
#[pyfunction]
pub fn normal_quantile<'py>(py: Python<'py>, p: &Bound<'py, PyAny>) -> PyResult<Array<'py>> {
    map(py, "p", p, sampling::normal_quantile)
}

/// Phi^-1(exp(y)), elementwise.
#[pyfunction]
pub fn normal_quantile_of_log<'py>(py: Python<'py>, y: &Bound<'py, PyAny>) -> PyResult<Array<'py>> {
    map(py, "y", y, sampling::normal_quantile_of_log)
}

/// Phi(x), elementwise.
#[pyfunction]
pub fn normal_cdf<'py>(py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<Array<'py>> {
    map(py, "x", x, sampling::normal_cdf)
}

/// ln Phi(x), elementwise.
#[pyfunction]
pub fn log_normal_cdf<'py>(py: Python<'py>, x: &Bound<'py, PyAny>) -> PyResult<Array<'py>> {
    map(py, "x", x, sampling::log_normal_cdf)
}

/// The quantiles at `q` of N(0, 1) truncated to [a, b].
#[pyfunction]
pub fn truncated_normal_quantile<'py>(py: Python<'py>, q: &Bound<'py, PyAny>, a: f64, b: f64) -> PyResult<Array<'py>> {
    map(py, "q", q, |x| sampling::truncated_normal_quantile(x, a, b))
}

/// `f` applied to each pair of elements of the float64 arrays `x` and `y` of the same
/// length (arguments named by `names`), its two results as two arrays.
fn map2<'py>(
    py: Python<'py>,
    names: [&str; 2],
    x: &Bound<'py, PyAny>,
    y: &Bound<'py, PyAny>,
    f: impl Fn(f64, f64) -> (f64, f64),
) -> PyResult<(Array<'py>, Array<'py>)> {
    let (x, y) = (f64_vec(names[0], x)?, f64_vec(names[1], y)?);
    same_length(&[(names[0], x.len()), (names[1], y.len())])?;
    let (a, b): (Vec<f64>, Vec<f64>) = x.iter().zip(&y).map(|(&x, &y)| f(x, y)).unzip();
    Ok((a.into_pyarray(py), b.into_pyarray(py)))
}

/// (cg_dy_m, cg_dz_m) of the c.g. offsets `offset_m` at the angles `angle_deg`.
#[pyfunction]
pub fn cg_offset_components<'py>(
    py: Python<'py>,
    offset_m: &Bound<'py, PyAny>,
    angle_deg: &Bound<'py, PyAny>,
) -> PyResult<(Array<'py>, Array<'py>)> {
    map2(
        py,
        ["offset_m", "angle_deg"],
        offset_m,
        angle_deg,
        sampling::cg_offset_components,
    )
}

/// (offset_m, angle_deg) of the c.g. offsets with components `dy_m`, `dz_m`.
#[pyfunction]
pub fn cg_offset_polar<'py>(
    py: Python<'py>,
    dy_m: &Bound<'py, PyAny>,
    dz_m: &Bound<'py, PyAny>,
) -> PyResult<(Array<'py>, Array<'py>)> {
    map2(py, ["dy_m", "dz_m"], dy_m, dz_m, sampling::cg_offset_polar)
}

/// The build of the core: {"target": the Rust target triple, "rustc": the compiler's version}.
#[pyfunction]
pub fn build_info(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("target", reentry_core::build::TARGET)?;
    d.set_item("rustc", reentry_core::build::RUSTC)?;
    Ok(d)
}
