//! The Monte Carlo batch, name-keyed: `run_batch` takes one float64 array per sample
//! column and returns one array per output column, the names and their fields coming
//! from the core's tables (`Sample::COLUMNS`, `OUTPUT_COLUMNS`). The GIL is released
//! while the samples run in parallel.

use crate::arrays::{bool_vec, f64_columns, f64_vec, same_length};
use crate::errors::{guarded, internal, to_py};
use crate::vehicle::PyVehicle;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use reentry_core::batch::{
    run_batch_model as core_run_batch, run_batches as core_run_batches, time_stages as core_time_stages, BatchItem,
    BatchOptions, Model, Outcome, Sample, OUTPUT_COLUMNS,
};
use reentry_core::dynamics::{Status, N_STATES};
use reentry_core::limits::DEFAULT_HISTORY_EVERY;
use reentry_core::scheme::Scheme;
use reentry_core::wind::WindProfile;
use reentry_core::Vehicle;
use std::sync::Arc;

/// One recorded history: (sample index, t_s, states (k, 7)).
type HistoryTuple<'py> = (usize, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>);

/// The per-sample input columns of `run_batch` (SI, radians), in the core's order.
#[pyfunction]
pub fn sample_columns() -> Vec<&'static str> {
    Sample::COLUMNS.iter().map(|c| c.name).collect()
}

/// The float output columns of `run_batch`.
#[pyfunction]
pub fn output_columns() -> Vec<&'static str> {
    OUTPUT_COLUMNS.iter().map(|c| c.name).collect()
}

/// The numerical schemes' names, the default first.
#[pyfunction]
pub fn scheme_names() -> Vec<&'static str> {
    Scheme::ALL.iter().map(|s| s.name()).collect()
}

/// Status names by code.
#[pyfunction]
pub fn status_names() -> Vec<&'static str> {
    Status::ALL.iter().map(|s| s.as_str()).collect()
}

/// The vehicle's nominal sample as a dict of the sample columns.
#[pyfunction]
pub fn nominal_sample<'py>(py: Python<'py>, vehicle: &PyVehicle) -> PyResult<Bound<'py, PyDict>> {
    let s = Sample::nominal(&vehicle.inner);
    let d = PyDict::new(py);
    for c in &Sample::COLUMNS {
        d.set_item(c.name, (c.get)(&s))?;
    }
    Ok(d)
}

// The signature's literal default of `history_every` (a literal, so that Python's
// signature shows it) is the core's default.
const _: () = assert!(DEFAULT_HISTORY_EVERY == 1);

/// Run a batch. `columns` maps every name of `sample_columns()` to a float64 array of
/// length n; `history` is a bool mask of length n (or None). Returns (out, histories):
/// `out` has "status_code" (int8), "status_detail" (list of str) and one float64 array
/// per `output_columns()` name; `histories` lists (index, t_s, states (k, 7)).
/// `model` is "7state" (the paper's model) or "6dof"; `wind` is the 6-DOF model's wind
/// profile as (altitude_m, wind_east_m_s, wind_north_m_s) arrays, None for calm air.
#[pyfunction]
#[pyo3(signature = (vehicle, columns, history=None, dt_s=None, trajectory_dt_s=None, history_every=1, threads=None, scheme=None, model="7state", wind=None))]
#[allow(clippy::too_many_arguments)]
pub fn run_batch<'py>(
    py: Python<'py>,
    vehicle: &PyVehicle,
    columns: &Bound<'py, PyDict>,
    history: Option<&Bound<'py, PyAny>>,
    dt_s: Option<f64>,
    trajectory_dt_s: Option<f64>,
    history_every: usize,
    threads: Option<usize>,
    scheme: Option<&str>,
    model: &str,
    wind: Option<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)>,
) -> PyResult<(Bound<'py, PyDict>, Vec<HistoryTuple<'py>>)> {
    let model = Model::parse(model).map_err(to_py)?;
    model.check_vehicle(&vehicle.inner).map_err(to_py)?;
    let wind = match wind {
        None => WindProfile::calm(),
        Some((h, e, n)) => WindProfile::new(
            f64_vec("wind.altitude_m", &h)?,
            f64_vec("wind.wind_east_m_s", &e)?,
            f64_vec("wind.wind_north_m_s", &n)?,
        )
        .map_err(to_py)?,
    };
    let cols = f64_columns("columns", columns)?;
    let refs: Vec<(&str, &[f64])> = cols.iter().map(|(k, v)| (k.as_str(), v.as_slice())).collect();
    let samples = Sample::from_columns(&refs).map_err(to_py)?;
    let n = samples.len();
    let mask = match history.filter(|h| !h.is_none()) {
        Some(h) => bool_vec("history", h)?,
        None => vec![false; n],
    };
    same_length(&[("columns", n), ("history", mask.len())])?;
    let scheme = scheme.map_or(Ok(Scheme::default()), Scheme::from_name).map_err(to_py)?;
    let v = vehicle.inner.clone();
    let opts = BatchOptions::new(&v, scheme, dt_s, trajectory_dt_s, history_every).map_err(to_py)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| internal(format!("could not start the thread pool: {e}")))?;
    let out = py.detach(|| guarded(|| pool.install(|| core_run_batch(&v, &samples, &mask, &opts, model, &wind))))?;

    outcome_arrays(py, out)
}

/// The output of one batch as `run_batch` returns it: (out, histories).
fn outcome_arrays<'py>(py: Python<'py>, out: Vec<Outcome>) -> PyResult<(Bound<'py, PyDict>, Vec<HistoryTuple<'py>>)> {
    let d = PyDict::new(py);
    d.set_item(
        "status_code",
        out.iter()
            .map(|o| o.sim.status.code())
            .collect::<Vec<i8>>()
            .into_pyarray(py),
    )?;
    d.set_item(
        "status_detail",
        out.iter().map(|o| o.sim.status_detail.as_str()).collect::<Vec<&str>>(),
    )?;
    for c in &OUTPUT_COLUMNS {
        d.set_item(c.name, out.iter().map(c.get).collect::<Vec<f64>>().into_pyarray(py))?;
    }
    let mut hist = Vec::new();
    for (i, o) in out.into_iter().enumerate() {
        let h = o.sim.history;
        if h.t.is_empty() {
            continue;
        }
        let k = h.t.len();
        let y =
            h.y.into_iter()
                .flatten()
                .collect::<Vec<f64>>()
                .into_pyarray(py)
                .reshape([k, N_STATES])?;
        hist.push((i, h.t.into_pyarray(py), y));
    }
    Ok((d, hist))
}

/// Several points' batches of the 7-state model, the trajectories shared between
/// vehicles that fly the same one (those that differ only in what the attitude motion
/// alone reads; `reentry_core::batch::run_batches`): `items` lists (vehicle, columns,
/// history, dt_s, trajectory_dt_s), each as `run_batch` takes them. Returns (a list of
/// `run_batch`'s (out, histories), one per item, each bit for bit what `run_batch` gives
/// it alone; the number of trajectories computed for all of them).
#[pyfunction]
#[pyo3(signature = (items, history_every=1, threads=None, scheme=None))]
#[allow(clippy::type_complexity)]
pub fn run_batches<'py>(
    py: Python<'py>,
    items: Vec<(
        PyRef<'py, PyVehicle>,
        Bound<'py, PyDict>,
        Option<Bound<'py, PyAny>>,
        Option<f64>,
        Option<f64>,
    )>,
    history_every: usize,
    threads: Option<usize>,
    scheme: Option<&str>,
) -> PyResult<(Vec<(Bound<'py, PyDict>, Vec<HistoryTuple<'py>>)>, usize)> {
    let scheme = scheme.map_or(Ok(Scheme::default()), Scheme::from_name).map_err(to_py)?;
    let mut runs: Vec<(Arc<Vehicle>, Vec<Sample>, Vec<bool>, BatchOptions)> = Vec::with_capacity(items.len());
    for (vehicle, columns, history, dt_s, trajectory_dt_s) in &items {
        Model::SevenState.check_vehicle(&vehicle.inner).map_err(to_py)?;
        let cols = f64_columns("columns", columns)?;
        let refs: Vec<(&str, &[f64])> = cols.iter().map(|(k, v)| (k.as_str(), v.as_slice())).collect();
        let samples = Sample::from_columns(&refs).map_err(to_py)?;
        let n = samples.len();
        let mask = match history.as_ref().filter(|h| !h.is_none()) {
            Some(h) => bool_vec("history", h)?,
            None => vec![false; n],
        };
        same_length(&[("columns", n), ("history", mask.len())])?;
        let v = vehicle.inner.clone();
        let opts = BatchOptions::new(&v, scheme, *dt_s, *trajectory_dt_s, history_every).map_err(to_py)?;
        runs.push((v, samples, mask, opts));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| internal(format!("could not start the thread pool: {e}")))?;
    let batches = py.detach(|| {
        guarded(|| {
            let items: Vec<BatchItem> = runs
                .iter()
                .map(|(v, samples, history, opts)| BatchItem {
                    vehicle: v,
                    samples,
                    history,
                    opts,
                })
                .collect();
            pool.install(|| core_run_batches(&items))
        })
    })?;
    let outs = batches
        .outcomes
        .into_iter()
        .map(|out| outcome_arrays(py, out))
        .collect::<PyResult<Vec<_>>>()?;
    Ok((outs, batches.trajectories))
}

/// A text that vehicles share when they fly the same trajectory for the same inputs
/// (`reentry_core::shared_trajectories::same_trajectory`: their configurations equal but
/// for what the attitude motion alone reads), for grouping many; `run_batches` shares
/// their trajectories.
#[pyfunction]
pub fn trajectory_fingerprint(vehicle: &PyVehicle) -> String {
    reentry_core::shared_trajectories::trajectory_fingerprint(&vehicle.inner)
}

/// Run the samples of `columns` one after the other on the calling thread (GIL released)
/// and return the wall time of each stage, s: {"trajectory_s", "timeline_s",
/// "integration_s", "samples"} (for benchmarks; invalid samples are skipped).
#[pyfunction]
#[pyo3(signature = (vehicle, columns, dt_s=None, trajectory_dt_s=None, scheme=None))]
pub fn time_stages<'py>(
    py: Python<'py>,
    vehicle: &PyVehicle,
    columns: &Bound<'py, PyDict>,
    dt_s: Option<f64>,
    trajectory_dt_s: Option<f64>,
    scheme: Option<&str>,
) -> PyResult<Bound<'py, PyDict>> {
    let cols = f64_columns("columns", columns)?;
    let refs: Vec<(&str, &[f64])> = cols.iter().map(|(k, v)| (k.as_str(), v.as_slice())).collect();
    let samples = Sample::from_columns(&refs).map_err(to_py)?;
    let scheme = scheme.map_or(Ok(Scheme::default()), Scheme::from_name).map_err(to_py)?;
    let v = vehicle.inner.clone();
    let opts = BatchOptions::new(&v, scheme, dt_s, trajectory_dt_s, DEFAULT_HISTORY_EVERY).map_err(to_py)?;
    let t = py.detach(|| guarded(|| core_time_stages(&v, &samples, &opts)))?;
    let d = PyDict::new(py);
    d.set_item("trajectory_s", t.trajectory_s)?;
    d.set_item("timeline_s", t.timeline_s)?;
    d.set_item("integration_s", t.integration_s)?;
    d.set_item("samples", t.samples)?;
    Ok(d)
}
