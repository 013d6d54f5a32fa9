//! `CoreVehicle`: a validated vehicle held by Rust, and the aerodynamic functions of
//! the core evaluated on arrays (element by element; the arrays of one call must have
//! one length). Also the vehicle file conversions.

use crate::arrays::{f64_pairs, f64_vec, f64_vec_opt, same_length};
use crate::errors::{invalid, to_py};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use reentry_core::aero::moments::{MomentModel, SampleAero};
use reentry_core::aero::stations::Stations;
use reentry_core::aero::FlightCondition;
use reentry_core::columns::record_from_pairs;
use reentry_core::scheme::Scheme;
use reentry_core::{Vehicle, VehicleConfig};
use std::path::Path;
use std::sync::Arc;

/// A validated vehicle held by Rust.
#[pyclass(name = "CoreVehicle", module = "reentry_mc._core", frozen)]
pub struct PyVehicle {
    pub inner: Arc<Vehicle>,
}

/// The fields of one state of `CoreVehicle.moments`, in their order in the flat array.
const STATE_FIELDS: [&str; 9] = [
    "speed_m_s",
    "qbar_pa",
    "mach",
    "reynolds_per_m",
    "alpha_rad",
    "p_rad_s",
    "q_rad_s",
    "r_rad_s",
    "phib_rad",
];

impl PyVehicle {
    /// The stations for a c.g. at `x_cg_m` (default: the vehicle's).
    fn stations(&self, x_cg_m: Option<f64>) -> Stations {
        Stations::new(&self.inner.aero, x_cg_m.unwrap_or(self.inner.x_cg_m))
    }
}

#[pymethods]
impl PyVehicle {
    /// Build from a JSON document of the vehicle configuration (ConfigError if it does
    /// not parse, InvalidParameterError / TableError if a value is bad).
    #[new]
    fn new(config_json: &str) -> PyResult<Self> {
        let cfg = VehicleConfig::from_json(config_json).map_err(to_py)?;
        Ok(PyVehicle {
            inner: Arc::new(Vehicle::new(cfg).map_err(to_py)?),
        })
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

    /// The steps `(dt_s, trajectory_dt_s)` this vehicle runs with under `scheme` (None: the
    /// default scheme) when none is given: its `[integration]` section's under the scheduled
    /// scheme, else the engine's defaults (docs/convergence.md).
    #[pyo3(signature = (scheme=None))]
    fn default_steps(&self, scheme: Option<&str>) -> PyResult<(f64, f64)> {
        let scheme = scheme.map_or(Ok(Scheme::default()), Scheme::from_name).map_err(to_py)?;
        Ok(self.inner.default_steps(scheme))
    }

    /// The deployment trigger, its parameter and the delay to line stretch, as JSON
    /// (`{"trigger": "pressure_altitude", "altitude_m": 4572.0, "delay_s": 0.0}`).
    fn deployment(&self) -> String {
        self.inner.deployment.to_json()
    }

    /// Local diameter d_L(x) at stations x (m).
    fn local_diameter<'py>(&self, py: Python<'py>, x_m: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let x = f64_vec("x_m", x_m)?;
        Ok(x.iter()
            .map(|&x| self.inner.body.local_diameter(x))
            .collect::<Vec<_>>()
            .into_pyarray(py))
    }

    /// C_A, C_N, C_m (about x_ref_m) and x_cp at each (alpha_rad, mach[, reynolds_per_m]).
    #[pyo3(signature = (alpha_rad, mach, reynolds_per_m=None, x_ref_m=None))]
    fn static_coefficients<'py>(
        &self,
        py: Python<'py>,
        alpha_rad: &Bound<'py, PyAny>,
        mach: &Bound<'py, PyAny>,
        reynolds_per_m: Option<&Bound<'py, PyAny>>,
        x_ref_m: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let (a, m) = (f64_vec("alpha_rad", alpha_rad)?, f64_vec("mach", mach)?);
        let re = f64_vec_opt("reynolds_per_m", reynolds_per_m)?;
        let mut lens = vec![("alpha_rad", a.len()), ("mach", m.len())];
        lens.extend(re.as_ref().map(|r| ("reynolds_per_m", r.len())));
        let n = same_length(&lens)?;
        let x_ref = x_ref_m.unwrap_or(self.inner.x_cg_m);
        let (mut ca, mut cn, mut cm, mut xcp) = (
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        );
        for i in 0..n {
            let s = self
                .inner
                .aero
                .static_coefficients(a[i], m[i], re.as_ref().map(|r| r[i]), x_ref);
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
    fn crossflow_drag<'py>(
        &self,
        py: Python<'py>,
        mach_c: &Bound<'py, PyAny>,
        re_c: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let m = f64_vec("mach_c", mach_c)?;
        let re = f64_vec_opt("re_c", re_c)?;
        let mut lens = vec![("mach_c", m.len())];
        lens.extend(re.as_ref().map(|r| ("re_c", r.len())));
        let n = same_length(&lens)?;
        Ok((0..n)
            .map(|i| self.inner.aero.crossflow_drag(m[i], re.as_ref().map(|r| r[i])))
            .collect::<Vec<_>>()
            .into_pyarray(py))
    }

    /// C_mq(alpha, M[, Re/m]) about x_cg_m (Eq. 2 merged with slender-body / Newtonian).
    #[pyo3(signature = (alpha_rad, mach, reynolds_per_m=None, x_cg_m=None))]
    fn pitch_damping<'py>(
        &self,
        py: Python<'py>,
        alpha_rad: &Bound<'py, PyAny>,
        mach: &Bound<'py, PyAny>,
        reynolds_per_m: Option<&Bound<'py, PyAny>>,
        x_cg_m: Option<f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (a, m) = (f64_vec("alpha_rad", alpha_rad)?, f64_vec("mach", mach)?);
        let re = f64_vec_opt("reynolds_per_m", reynolds_per_m)?;
        let mut lens = vec![("alpha_rad", a.len()), ("mach", m.len())];
        lens.extend(re.as_ref().map(|r| ("reynolds_per_m", r.len())));
        let n = same_length(&lens)?;
        let st = self.stations(x_cg_m);
        Ok((0..n)
            .map(|i| {
                self.inner
                    .aero
                    .pitch_damping(&st, a[i], m[i], re.as_ref().map(|r| r[i]))
            })
            .collect::<Vec<_>>()
            .into_pyarray(py))
    }

    /// C_n of Eq. (3).
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (alpha_rad, mach, reynolds_per_m, speed_m_s, r_rad_s, separation_side, cs_scale, x_cg_m=None))]
    fn yaw_moment<'py>(
        &self,
        py: Python<'py>,
        alpha_rad: &Bound<'py, PyAny>,
        mach: &Bound<'py, PyAny>,
        reynolds_per_m: &Bound<'py, PyAny>,
        speed_m_s: &Bound<'py, PyAny>,
        r_rad_s: &Bound<'py, PyAny>,
        separation_side: &Bound<'py, PyAny>,
        cs_scale: &Bound<'py, PyAny>,
        x_cg_m: Option<f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let names = [
            "alpha_rad",
            "mach",
            "reynolds_per_m",
            "speed_m_s",
            "r_rad_s",
            "separation_side",
            "cs_scale",
        ];
        let objs = [
            alpha_rad,
            mach,
            reynolds_per_m,
            speed_m_s,
            r_rad_s,
            separation_side,
            cs_scale,
        ];
        let c: Vec<Vec<f64>> = names
            .iter()
            .zip(objs)
            .map(|(k, o)| f64_vec(k, o))
            .collect::<PyResult<_>>()?;
        let n = same_length(&names.iter().zip(&c).map(|(k, v)| (*k, v.len())).collect::<Vec<_>>())?;
        let st = self.stations(x_cg_m);
        Ok((0..n)
            .map(|i| {
                self.inner
                    .aero
                    .yaw_moment(&st, c[0][i], c[1][i], c[2][i], c[3][i], c[4][i], c[5][i], c[6][i])
            })
            .collect::<Vec<_>>()
            .into_pyarray(py))
    }

    /// C_l of Eq. (4)-(5), with C_N(90 deg) at (mach[, reynolds_per_m]).
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (alpha_rad, phib_rad, mach, reynolds_per_m, cg_dy_m, cg_dz_m))]
    fn roll_moment<'py>(
        &self,
        py: Python<'py>,
        alpha_rad: &Bound<'py, PyAny>,
        phib_rad: &Bound<'py, PyAny>,
        mach: &Bound<'py, PyAny>,
        reynolds_per_m: Option<&Bound<'py, PyAny>>,
        cg_dy_m: &Bound<'py, PyAny>,
        cg_dz_m: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let (a, p, m) = (
            f64_vec("alpha_rad", alpha_rad)?,
            f64_vec("phib_rad", phib_rad)?,
            f64_vec("mach", mach)?,
        );
        let (dy, dz) = (f64_vec("cg_dy_m", cg_dy_m)?, f64_vec("cg_dz_m", cg_dz_m)?);
        let re = f64_vec_opt("reynolds_per_m", reynolds_per_m)?;
        let mut lens = vec![
            ("alpha_rad", a.len()),
            ("phib_rad", p.len()),
            ("mach", m.len()),
            ("cg_dy_m", dy.len()),
            ("cg_dz_m", dz.len()),
        ];
        lens.extend(re.as_ref().map(|r| ("reynolds_per_m", r.len())));
        let n = same_length(&lens)?;
        let ae = &self.inner.aero;
        Ok((0..n)
            .map(|i| {
                ae.roll_moment(
                    a[i],
                    p[i],
                    ae.normal_force_90(m[i], re.as_ref().map(|r| r[i])),
                    dy[i],
                    dz[i],
                )
            })
            .collect::<Vec<_>>()
            .into_pyarray(py))
    }

    /// All three moments (L, M, N), N m, of Eq. (11) at each state: an (n, 3) array.
    /// `states` is flat, 9 values per state: speed_m_s, qbar_pa, mach, reynolds_per_m,
    /// alpha_rad, p, q, r (rad/s), phib_rad; `sample` maps cg_dy_m, cg_dz_m, clp, cnr,
    /// separation_side, cs_scale to floats.
    fn moments<'py>(
        &self,
        py: Python<'py>,
        states: &Bound<'py, PyAny>,
        sample: &Bound<'py, PyDict>,
        x_cg_m: f64,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let s = f64_vec("states", states)?;
        let per = STATE_FIELDS.len();
        if s.len() % per != 0 {
            return Err(invalid(
                "states",
                format!("length {}", s.len()),
                &format!("{per} values per state ({})", STATE_FIELDS.join(", ")),
            ));
        }
        let pairs = f64_pairs("sample", sample)?;
        let refs: Vec<(&str, f64)> = pairs.iter().map(|(k, x)| (k.as_str(), *x)).collect();
        let nan = SampleAero {
            cg_dy_m: f64::NAN,
            cg_dz_m: f64::NAN,
            clp: f64::NAN,
            cnr: f64::NAN,
            separation_side: f64::NAN,
            cs_scale: f64::NAN,
        };
        let params = record_from_pairs(&SampleAero::COLUMNS, nan, &refs).map_err(to_py)?;
        let model = MomentModel::new(&self.inner.aero, x_cg_m, params);
        let out: Vec<f64> = s
            .chunks(per)
            .flat_map(|c| {
                let fc = FlightCondition {
                    speed_m_s: c[0],
                    qbar_pa: c[1],
                    mach: c[2],
                    reynolds_per_m: c[3],
                };
                model.moments(&fc, c[4], c[5], c[6], c[7], c[8])
            })
            .collect();
        out.into_pyarray(py).reshape([s.len() / per, 3])
    }
}

/// The built-in paper vehicle's configuration as JSON.
#[pyfunction]
pub fn paper_vehicle_json() -> String {
    VehicleConfig::paper().to_json()
}

/// Parse a vehicle TOML document into its JSON form (checking its keys and types;
/// ConfigError with the key and the line), with every table file read from `base_dir`
/// (default: the working directory) and put inline (TableError naming the table key,
/// the file, the line and the column).
#[pyfunction]
#[pyo3(signature = (text, base_dir=None))]
pub fn vehicle_toml_to_json(text: &str, base_dir: Option<&str>) -> PyResult<String> {
    let mut cfg = VehicleConfig::from_toml(text).map_err(to_py)?;
    cfg.resolve_table_files(Path::new(base_dir.unwrap_or(".")))
        .map_err(to_py)?;
    Ok(cfg.to_json())
}

/// The JSON form of a vehicle configuration with every table file read from `base_dir`
/// and put inline (its `source` records the file and the columns).
#[pyfunction]
pub fn resolve_table_files(config_json: &str, base_dir: &str) -> PyResult<String> {
    let mut cfg = VehicleConfig::from_json(config_json).map_err(to_py)?;
    cfg.resolve_table_files(Path::new(base_dir)).map_err(to_py)?;
    Ok(cfg.to_json())
}
