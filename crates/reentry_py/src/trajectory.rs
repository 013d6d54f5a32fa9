//! The point-mass trajectory and the atmosphere, as arrays.

use crate::arrays::f64_vec;
use crate::errors::{guarded, to_py};
use crate::vehicle::PyVehicle;
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use reentry_core::atmosphere;
use reentry_core::scheme::Scheme;
use reentry_core::trajectory::{Trajectory, TrajectoryParams};

/// Standard pressure at the parachute switch altitude (4572 m), Pa.
#[pyfunction]
pub fn deployment_pressure_pa() -> f64 {
    Trajectory::deployment_pressure_pa()
}

/// Point-mass trajectory histories as a dict of arrays. The scales, the flight-path
/// angle (None: the vehicle's), the step (None: the vehicle's `trajectory_dt_s` under the
/// scheme, `Vehicle::default_steps`) and the
/// stop altitude are checked by the core (InvalidParameterError).
#[pyfunction]
#[pyo3(signature = (vehicle, mass_scale=1.0, drag_scale=1.0, density_scale=1.0, flight_path_deg=None, dt_s=None, stop_altitude_m=0.0, scheme=None))]
#[allow(clippy::too_many_arguments)]
pub fn trajectory<'py>(
    py: Python<'py>,
    vehicle: &PyVehicle,
    mass_scale: f64,
    drag_scale: f64,
    density_scale: f64,
    flight_path_deg: Option<f64>,
    dt_s: Option<f64>,
    stop_altitude_m: f64,
    scheme: Option<&str>,
) -> PyResult<Bound<'py, PyDict>> {
    let v = vehicle.inner.clone();
    let mut p = TrajectoryParams::nominal(&v);
    let scheme = scheme.map_or(Ok(Scheme::default()), Scheme::from_name).map_err(to_py)?;
    (p.atmosphere, p.trig, p.lookup) = (scheme.atmosphere(), scheme.trig(), scheme.lookup());
    p.mass_scale = mass_scale;
    p.drag_scale = drag_scale;
    p.density_scale = density_scale;
    if let Some(g) = flight_path_deg {
        p.entry_flight_path_rad = g.to_radians();
    }
    p.dt_s = dt_s.unwrap_or(v.default_steps(scheme).1);
    p.stop_altitude_m = stop_altitude_m;
    let tr = py
        .detach(|| guarded(|| reentry_core::trajectory_resample::vehicle_trajectory(&v, &p)))?
        .map_err(to_py)?;
    let d = PyDict::new(py);
    d.set_item("t_s", tr.t.into_pyarray(py))?;
    d.set_item("altitude_m", tr.altitude_m.into_pyarray(py))?;
    d.set_item("speed_m_s", tr.speed_m_s.into_pyarray(py))?;
    d.set_item(
        "flight_path_deg",
        tr.flight_path_rad
            .iter()
            .map(|g| g.to_degrees())
            .collect::<Vec<_>>()
            .into_pyarray(py),
    )?;
    d.set_item("range_m", tr.range_m.into_pyarray(py))?;
    d.set_item("mach", tr.mach.into_pyarray(py))?;
    d.set_item("qbar_pa", tr.qbar_pa.into_pyarray(py))?;
    d.set_item("density_kg_m3", tr.density_kg_m3.into_pyarray(py))?;
    d.set_item("viscosity_pa_s", tr.viscosity_pa_s.into_pyarray(py))?;
    d.set_item("pressure_pa", tr.pressure_pa.into_pyarray(py))?;
    d.set_item("reynolds_per_m", tr.reynolds_per_m.into_pyarray(py))?;
    d.set_item("drag_coefficient", tr.drag_coefficient.into_pyarray(py))?;
    Ok(d)
}

/// Five float64 arrays.
type Arrays5<'py> = (
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

/// USSA-1976 at geometric altitudes (m): (T, p, rho, a, mu) arrays.
#[pyfunction]
pub fn atmosphere_arrays<'py>(py: Python<'py>, altitude_m: &Bound<'py, PyAny>) -> PyResult<Arrays5<'py>> {
    let h = f64_vec("altitude_m", altitude_m)?;
    let mut cols: [Vec<f64>; 5] = Default::default();
    for c in cols.iter_mut() {
        c.reserve(h.len());
    }
    for &z in &h {
        let s = atmosphere::us76_checked(z).map_err(to_py)?;
        cols[0].push(s.temperature_k);
        cols[1].push(s.pressure_pa);
        cols[2].push(s.density_kg_m3);
        cols[3].push(s.speed_of_sound_m_s);
        cols[4].push(s.dynamic_viscosity_pa_s);
    }
    let [t, p, r, a, m] = cols;
    Ok((
        t.into_pyarray(py),
        p.into_pyarray(py),
        r.into_pyarray(py),
        a.into_pyarray(py),
        m.into_pyarray(py),
    ))
}
