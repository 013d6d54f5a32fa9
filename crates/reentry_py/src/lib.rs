//! Thin PyO3 binding of `reentry_core`: convert Python inputs to plain Rust
//! values, release the GIL, call the core, convert back. Every core error
//! becomes a `ValueError` whose message names the field and its allowed range.

use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use reentry_core::aero::moments::FlightCondition;
use reentry_core::aero::stations::Stations;
use reentry_core::batch::{run_batch, BatchOptions, Sample};
use reentry_core::dynamics::Status;
use reentry_core::trajectory::{Trajectory, TrajectoryParams};
use reentry_core::{atmosphere, CoreError, Vehicle, VehicleConfig};
use std::sync::Arc;

fn err(e: CoreError) -> PyErr {
    PyValueError::new_err(e.to_string())
}

fn value_error(field: &str, value: impl std::fmt::Display, allowed: &str) -> PyErr {
    err(CoreError::invalid(field, value, allowed))
}

/// A validated vehicle held by Rust.
#[pyclass(name = "CoreVehicle", module = "reentry_mc._core", frozen)]
struct PyVehicle {
    inner: Arc<Vehicle>,
}

#[pymethods]
impl PyVehicle {
    /// Build from a JSON document of the vehicle configuration; ValueError if invalid.
    #[new]
    fn new(config_json: &str) -> PyResult<Self> {
        let cfg = VehicleConfig::from_json(config_json).map_err(err)?;
        Ok(PyVehicle { inner: Arc::new(Vehicle::new(cfg).map_err(err)?) })
    }

    /// Derived geometric and mass quantities (SI).
    fn derived<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let v = &self.inner;
        let b = &v.body;
        let d = PyDict::new(py);
        d.set_item("x_cg_m", v.x_cg_m)?;
        d.set_item("x_cg_trim_m", v.x_cg_trim_m)?;
        d.set_item("length_m", b.length_m)?;
        d.set_item("reference_diameter_m", b.reference_diameter_m)?;
        d.set_item("reference_area_m2", b.reference_area_m2())?;
        d.set_item("base_area_m2", b.base_area_m2())?;
        d.set_item("planform_area_m2", b.planform_area_m2)?;
        d.set_item("planform_centroid_m", b.planform_centroid_m)?;
        d.set_item("volume_m3", b.volume_m3)?;
        d.set_item("volume_centroid_m", b.volume_centroid_m)?;
        d.set_item("fineness_ratio", b.fineness_ratio())?;
        d.set_item("eta_subsonic", v.aero.eta_subsonic)?;
        Ok(d)
    }

    /// Local diameter d_L(x) at stations x (m).
    fn local_diameter<'py>(&self, py: Python<'py>, x_m: PyReadonlyArray1<'py, f64>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let x = x_m.as_slice()?;
        Ok(x.iter().map(|&x| self.inner.body.local_diameter(x)).collect::<Vec<_>>().into_pyarray(py))
    }

    /// C_A, C_N, C_m (about x_ref_m) and x_cp at each (alpha_rad, mach[, re_per_m]).
    #[pyo3(signature = (alpha_rad, mach, re_per_m=None, x_ref_m=None))]
    fn static_coefficients<'py>(
        &self,
        py: Python<'py>,
        alpha_rad: PyReadonlyArray1<'py, f64>,
        mach: PyReadonlyArray1<'py, f64>,
        re_per_m: Option<PyReadonlyArray1<'py, f64>>,
        x_ref_m: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (a, m) = (alpha_rad.as_slice()?, mach.as_slice()?);
        let re = re_per_m.as_ref().map(|r| r.as_slice()).transpose()?;
        let x_ref = x_ref_m.unwrap_or(self.inner.x_cg_m);
        let n = a.len();
        let (mut ca, mut cn, mut cm, mut xcp) = (Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n), Vec::with_capacity(n));
        for i in 0..n {
            let s = self.inner.aero.static_coefficients(a[i], m[i], re.map(|r| r[i]), x_ref);
            ca.push(s.ca);
            cn.push(s.cn);
            cm.push(s.cm);
            xcp.push(s.xcp_m);
        }
        let d = PyDict::new(py);
        d.set_item("ca", ca.into_pyarray(py))?;
        d.set_item("cn", cn.into_pyarray(py))?;
        d.set_item("cm", cm.into_pyarray(py))?;
        d.set_item("xcp_m", xcp.into_pyarray(py))?;
        Ok(d)
    }

    /// Crossflow drag C_dc(M_c[, Re_c]) of a circular cylinder.
    #[pyo3(signature = (mach_c, re_c=None))]
    fn crossflow_drag<'py>(&self, py: Python<'py>, mach_c: PyReadonlyArray1<'py, f64>, re_c: Option<PyReadonlyArray1<'py, f64>>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let m = mach_c.as_slice()?;
        let re = re_c.as_ref().map(|r| r.as_slice()).transpose()?;
        Ok((0..m.len()).map(|i| self.inner.aero.crossflow_drag(m[i], re.map(|r| r[i]))).collect::<Vec<_>>().into_pyarray(py))
    }

    /// C_mq(alpha, M[, Re/m]) about x_cg_m (Eq. 2 merged with slender-body / Newtonian).
    #[pyo3(signature = (alpha_rad, mach, re_per_m=None, x_cg_m=None))]
    fn pitch_damping<'py>(
        &self,
        py: Python<'py>,
        alpha_rad: PyReadonlyArray1<'py, f64>,
        mach: PyReadonlyArray1<'py, f64>,
        re_per_m: Option<PyReadonlyArray1<'py, f64>>,
        x_cg_m: Option<f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (a, m) = (alpha_rad.as_slice()?, mach.as_slice()?);
        let re = re_per_m.as_ref().map(|r| r.as_slice()).transpose()?;
        let st = Stations::new(&self.inner.aero, x_cg_m.unwrap_or(self.inner.x_cg_m));
        Ok((0..a.len()).map(|i| self.inner.aero.pitch_damping(&st, a[i], m[i], re.map(|r| r[i]))).collect::<Vec<_>>().into_pyarray(py))
    }

    /// C_n of Eq. (3).
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (alpha_rad, mach, re_per_m, speed_m_s, r_rad_s, side, cs_scale, x_cg_m=None))]
    fn yaw_moment<'py>(
        &self,
        py: Python<'py>,
        alpha_rad: PyReadonlyArray1<'py, f64>,
        mach: PyReadonlyArray1<'py, f64>,
        re_per_m: PyReadonlyArray1<'py, f64>,
        speed_m_s: PyReadonlyArray1<'py, f64>,
        r_rad_s: PyReadonlyArray1<'py, f64>,
        side: PyReadonlyArray1<'py, f64>,
        cs_scale: PyReadonlyArray1<'py, f64>,
        x_cg_m: Option<f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (a, m, re, v, r, s, c) = (alpha_rad.as_slice()?, mach.as_slice()?, re_per_m.as_slice()?, speed_m_s.as_slice()?, r_rad_s.as_slice()?, side.as_slice()?, cs_scale.as_slice()?);
        let st = Stations::new(&self.inner.aero, x_cg_m.unwrap_or(self.inner.x_cg_m));
        Ok((0..a.len()).map(|i| self.inner.aero.yaw_moment(&st, a[i], m[i], re[i], v[i], r[i], s[i], c[i])).collect::<Vec<_>>().into_pyarray(py))
    }

    /// C_l of Eq. (4)-(5).
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (alpha_rad, phib_rad, mach, re_per_m, dy_m, dz_m))]
    fn roll_moment<'py>(
        &self,
        py: Python<'py>,
        alpha_rad: PyReadonlyArray1<'py, f64>,
        phib_rad: PyReadonlyArray1<'py, f64>,
        mach: PyReadonlyArray1<'py, f64>,
        re_per_m: Option<PyReadonlyArray1<'py, f64>>,
        dy_m: PyReadonlyArray1<'py, f64>,
        dz_m: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (a, p, m, dy, dz) = (alpha_rad.as_slice()?, phib_rad.as_slice()?, mach.as_slice()?, dy_m.as_slice()?, dz_m.as_slice()?);
        let re = re_per_m.as_ref().map(|r| r.as_slice()).transpose()?;
        let ae = &self.inner.aero;
        Ok((0..a.len()).map(|i| ae.roll_moment(a[i], p[i], ae.normal_force_90(m[i], re.map(|r| r[i])), dy[i], dz[i])).collect::<Vec<_>>().into_pyarray(py))
    }

    /// All three moments (L, M, N), N m, at each state: an (n, 3) array.
    #[allow(clippy::too_many_arguments)]
    fn moments<'py>(
        &self,
        py: Python<'py>,
        states: PyReadonlyArray1<'py, f64>,
        sample: PyReadonlyArray1<'py, f64>,
        x_cg_m: f64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        // states: flat [speed, qbar, mach, re_per_m, alpha, p, q, r, phib] * n; sample: [dy, dz, clp, cnr, side, cs_scale]
        let s = states.as_slice()?;
        let p = sample.as_slice()?;
        if s.len() % 9 != 0 || p.len() != 6 {
            return Err(value_error("states", s.len(), "9 values per state and 6 sample parameters"));
        }
        let params = reentry_core::aero::moments::SampleAero { dy_m: p[0], dz_m: p[1], clp: p[2], cnr: p[3], side: p[4], cs_scale: p[5] };
        let model = reentry_core::aero::moments::MomentModel::new(&self.inner.aero, x_cg_m, params);
        let out: Vec<Vec<f64>> = s
            .chunks(9)
            .map(|c| {
                let fc = FlightCondition { speed_m_s: c[0], qbar_pa: c[1], mach: c[2], re_per_m: c[3] };
                model.moments(&fc, c[4], c[5], c[6], c[7], c[8]).to_vec()
            })
            .collect();
        PyArray2::from_vec2(py, &out).map_err(|e| PyValueError::new_err(e.to_string()))
    }
}

/// The built-in paper vehicle's configuration as JSON.
#[pyfunction]
fn paper_vehicle_json() -> String {
    VehicleConfig::paper().to_json()
}

/// Parse a vehicle TOML document into its JSON form (validating field names).
#[pyfunction]
fn vehicle_toml_to_json(text: &str) -> PyResult<String> {
    Ok(VehicleConfig::from_toml(text).map_err(err)?.to_json())
}

/// Names of the built-in tables.
#[pyfunction]
fn builtin_tables() -> Vec<&'static str> {
    reentry_core::aero::builtin_table_names()
}

/// A pair of float64 arrays.
type ArrayPair<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// A built-in table's (x, y).
#[pyfunction]
fn builtin_table<'py>(py: Python<'py>, name: &str) -> PyResult<ArrayPair<'py>> {
    let t = reentry_core::aero::builtin_table(name).map_err(err)?;
    Ok((t.x.into_pyarray(py), t.y.into_pyarray(py)))
}

/// USSA-1976 at geometric altitudes (m): (T, p, rho, a, mu) arrays.
#[pyfunction]
#[allow(clippy::type_complexity)]
fn atmosphere_arrays<'py>(
    py: Python<'py>,
    altitude_m: PyReadonlyArray1<'py, f64>,
) -> PyResult<(Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>)> {
    let h = altitude_m.as_slice()?;
    let n = h.len();
    let mut cols: [Vec<f64>; 5] = Default::default();
    for c in cols.iter_mut() {
        c.reserve(n);
    }
    for &z in h {
        let s = atmosphere::us76(z).ok_or_else(|| {
            value_error("altitude_m", z, &format!("a finite geometric altitude in [{}, {}] m", atmosphere::MIN_ALTITUDE_M, atmosphere::MAX_ALTITUDE_M))
        })?;
        cols[0].push(s.temperature_k);
        cols[1].push(s.pressure_pa);
        cols[2].push(s.density_kg_m3);
        cols[3].push(s.speed_of_sound_m_s);
        cols[4].push(s.dynamic_viscosity_pa_s);
    }
    let [t, p, r, a, m] = cols;
    Ok((t.into_pyarray(py), p.into_pyarray(py), r.into_pyarray(py), a.into_pyarray(py), m.into_pyarray(py)))
}

/// Standard pressure at the parachute switch altitude (4572 m), Pa.
#[pyfunction]
fn deployment_pressure_pa() -> f64 {
    Trajectory::deployment_pressure_pa()
}

/// Point-mass trajectory histories as a dict of arrays.
#[pyfunction]
#[pyo3(signature = (vehicle, mass_scale=1.0, drag_scale=1.0, density_scale=1.0, flight_path_deg=None, dt_s=None, stop_altitude_m=0.0))]
#[allow(clippy::too_many_arguments)]
fn trajectory<'py>(
    py: Python<'py>,
    vehicle: &PyVehicle,
    mass_scale: f64,
    drag_scale: f64,
    density_scale: f64,
    flight_path_deg: Option<f64>,
    dt_s: Option<f64>,
    stop_altitude_m: f64,
) -> PyResult<Bound<'py, PyDict>> {
    let v = vehicle.inner.clone();
    let mut p = TrajectoryParams::nominal(&v);
    if !(mass_scale.is_finite() && mass_scale > 0.0) {
        return Err(value_error("mass_scale", mass_scale, "a finite number > 0"));
    }
    p.mass_kg *= mass_scale;
    p.drag_scale = drag_scale;
    p.density_scale = density_scale;
    if let Some(g) = flight_path_deg {
        p.entry_flight_path_rad = g.to_radians();
    }
    if let Some(dt) = dt_s {
        p.dt_s = dt;
    }
    p.stop_altitude_m = stop_altitude_m;
    let tr = py.detach(|| Trajectory::integrate(&v, &p)).map_err(err)?;
    let d = PyDict::new(py);
    d.set_item("t_s", tr.t.into_pyarray(py))?;
    d.set_item("altitude_m", tr.altitude_m.into_pyarray(py))?;
    d.set_item("speed_m_s", tr.speed_m_s.into_pyarray(py))?;
    d.set_item("flight_path_deg", tr.flight_path_rad.iter().map(|g| g.to_degrees()).collect::<Vec<_>>().into_pyarray(py))?;
    d.set_item("range_m", tr.range_m.into_pyarray(py))?;
    d.set_item("mach", tr.mach.into_pyarray(py))?;
    d.set_item("qbar_pa", tr.qbar_pa.into_pyarray(py))?;
    d.set_item("density_kg_m3", tr.density_kg_m3.into_pyarray(py))?;
    d.set_item("viscosity_pa_s", tr.viscosity_pa_s.into_pyarray(py))?;
    d.set_item("pressure_pa", tr.pressure_pa.into_pyarray(py))?;
    d.set_item("re_per_m", tr.re_per_m.into_pyarray(py))?;
    d.set_item("drag_coefficient", tr.drag_coefficient.into_pyarray(py))?;
    Ok(d)
}

/// The names of the sample input columns, in the order `run_batch` expects.
const SAMPLE_COLUMNS: [&str; 18] = [
    "dx_cg_m", "dy_m", "dz_m", "clp", "cnr", "side", "cs_scale", "p0_rad_s", "q0_rad_s", "r0_rad_s", "phi0_rad", "theta0_rad", "psi0_rad", "phib0_rad", "mass_scale",
    "drag_scale", "density_scale", "flight_path_rad",
];

/// Sample input column names expected by `run_batch`.
#[pyfunction]
fn sample_columns() -> Vec<&'static str> {
    SAMPLE_COLUMNS.to_vec()
}

/// Status names by code.
#[pyfunction]
fn status_names() -> Vec<&'static str> {
    Status::ALL.iter().map(|s| s.as_str()).collect()
}

/// The vehicle's nominal sample as a dict of the sample columns.
#[pyfunction]
fn nominal_sample<'py>(py: Python<'py>, vehicle: &PyVehicle) -> PyResult<Bound<'py, PyDict>> {
    let s = Sample::nominal(&vehicle.inner);
    let vals = sample_values(&s);
    let d = PyDict::new(py);
    for (k, v) in SAMPLE_COLUMNS.iter().zip(vals) {
        d.set_item(*k, v)?;
    }
    Ok(d)
}

fn sample_values(s: &Sample) -> [f64; 18] {
    let i = s.initial;
    [s.dx_cg_m, s.dy_m, s.dz_m, s.clp, s.cnr, s.side, s.cs_scale, i[0], i[1], i[2], i[3], i[4], i[5], i[6], s.mass_scale, s.drag_scale, s.density_scale, s.flight_path_rad]
}

/// Run a batch. `columns` maps every name of `sample_columns()` to a float64 array of
/// length n; `history` is a bool mask (or None). Returns (results dict, histories list of
/// (index, t, y[n, 7])). The GIL is released while the samples run in parallel.
#[pyfunction]
#[pyo3(signature = (vehicle, columns, history=None, dt_s=None, trajectory_dt_s=None, history_every=1, threads=None))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn run_batch_py<'py>(
    py: Python<'py>,
    vehicle: &PyVehicle,
    columns: &Bound<'py, PyDict>,
    history: Option<PyReadonlyArray1<'py, bool>>,
    dt_s: Option<f64>,
    trajectory_dt_s: Option<f64>,
    history_every: usize,
    threads: Option<usize>,
) -> PyResult<(Bound<'py, PyDict>, Vec<(usize, Bound<'py, PyArray1<f64>>, Bound<'py, PyArray2<f64>>)>)> {
    let mut cols: Vec<Vec<f64>> = Vec::with_capacity(SAMPLE_COLUMNS.len());
    for name in SAMPLE_COLUMNS {
        let a = columns.get_item(name)?.ok_or_else(|| value_error("columns", name, "every sample column (missing this one)"))?;
        let a: PyReadonlyArray1<f64> = a.extract().map_err(|_| value_error(name, "not a float64 1-D array", "a float64 1-D numpy array"))?;
        cols.push(a.as_slice()?.to_vec());
    }
    let n = cols[0].len();
    if let Some((name, c)) = SAMPLE_COLUMNS.iter().zip(&cols).find(|(_, c)| c.len() != n) {
        return Err(value_error(name, c.len(), &format!("length {n} like the other columns")));
    }
    let mask: Vec<bool> = match &history {
        Some(h) => h.as_slice()?.to_vec(),
        None => Vec::new(),
    };
    let mut opts = BatchOptions::default();
    if let Some(dt) = dt_s {
        if !(dt.is_finite() && dt > 1e-5 && dt <= 1.0) {
            return Err(value_error("dt", dt, "a step in (1e-5, 1] s"));
        }
        opts.simulation.dt_s = dt;
    }
    if let Some(dt) = trajectory_dt_s {
        if !(dt.is_finite() && dt > 1e-4 && dt <= 5.0) {
            return Err(value_error("trajectory_dt", dt, "a step in (1e-4, 5] s"));
        }
        opts.trajectory_dt_s = dt;
    }
    opts.simulation.history_every = history_every.max(1);
    let samples: Vec<Sample> = (0..n)
        .map(|i| {
            let c = |k: usize| cols[k][i];
            Sample {
                dx_cg_m: c(0),
                dy_m: c(1),
                dz_m: c(2),
                clp: c(3),
                cnr: c(4),
                side: c(5),
                cs_scale: c(6),
                initial: [c(7), c(8), c(9), c(10), c(11), c(12), c(13)],
                mass_scale: c(14),
                drag_scale: c(15),
                density_scale: c(16),
                flight_path_rad: c(17),
            }
        })
        .collect();
    let v = vehicle.inner.clone();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads.unwrap_or(0)).build().map_err(|e| PyValueError::new_err(e.to_string()))?;
    let out = py.detach(|| pool.install(|| run_batch(&v, &samples, &mask, &opts)));

    let d = PyDict::new(py);
    let col = |f: &dyn Fn(&reentry_core::batch::Outcome) -> f64| out.iter().map(f).collect::<Vec<f64>>();
    let codes: Vec<i8> = out.iter().map(|o| Status::ALL.iter().position(|s| *s == o.sim.status).unwrap_or(0) as i8).collect();
    d.set_item("status_code", codes.into_pyarray(py))?;
    d.set_item("t_end_s", col(&|o| o.sim.t_end_s).into_pyarray(py))?;
    for (k, name) in ["p_rad_s", "q_rad_s", "r_rad_s", "phi_rad", "theta_rad", "psi_rad", "phib_rad"].iter().enumerate() {
        d.set_item(*name, col(&|o| o.sim.y_end[k]).into_pyarray(py))?;
    }
    d.set_item("altitude_m", col(&|o| o.altitude_m).into_pyarray(py))?;
    d.set_item("speed_m_s", col(&|o| o.speed_m_s).into_pyarray(py))?;
    d.set_item("mach", col(&|o| o.mach).into_pyarray(py))?;
    d.set_item("qbar_pa", col(&|o| o.qbar_pa).into_pyarray(py))?;
    d.set_item("t_spin_stop_s", col(&|o| o.sim.t_spin_stop_s).into_pyarray(py))?;
    d.set_item("p_peak_maxq_rad_s", col(&|o| o.sim.p_peak_maxq).into_pyarray(py))?;
    d.set_item("r_peak_rad_s", col(&|o| o.sim.r_peak).into_pyarray(py))?;
    d.set_item("alpha_dev_peak_rad", col(&|o| o.sim.alpha_dev_peak).into_pyarray(py))?;
    d.set_item("t_maxq_s", col(&|o| o.t_maxq_s).into_pyarray(py))?;
    d.set_item("qbar_max_pa", col(&|o| o.qbar_max_pa).into_pyarray(py))?;
    d.set_item("t_subsonic_s", col(&|o| o.t_subsonic_s).into_pyarray(py))?;
    d.set_item("steps", col(&|o| o.sim.steps as f64).into_pyarray(py))?;
    let mut hist = Vec::new();
    for (i, o) in out.into_iter().enumerate() {
        let h = o.sim.history;
        if h.t.is_empty() {
            continue;
        }
        let rows: Vec<Vec<f64>> = h.y.iter().map(|y| y.to_vec()).collect();
        let y = PyArray2::from_vec2(py, &rows).map_err(|e| PyValueError::new_err(e.to_string()))?;
        hist.push((i, h.t.into_pyarray(py), y));
    }
    Ok((d, hist))
}

/// The compiled core of reentry_mc.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyVehicle>()?;
    m.add_function(wrap_pyfunction!(paper_vehicle_json, m)?)?;
    m.add_function(wrap_pyfunction!(vehicle_toml_to_json, m)?)?;
    m.add_function(wrap_pyfunction!(builtin_tables, m)?)?;
    m.add_function(wrap_pyfunction!(builtin_table, m)?)?;
    m.add_function(wrap_pyfunction!(atmosphere_arrays, m)?)?;
    m.add_function(wrap_pyfunction!(deployment_pressure_pa, m)?)?;
    m.add_function(wrap_pyfunction!(trajectory, m)?)?;
    m.add_function(wrap_pyfunction!(sample_columns, m)?)?;
    m.add_function(wrap_pyfunction!(status_names, m)?)?;
    m.add_function(wrap_pyfunction!(nominal_sample, m)?)?;
    m.add_function(wrap_pyfunction!(run_batch_py, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
