//! The vehicle: mass properties, geometry, c.g., aerodynamic parameters and
//! tables, the entry state and the nominal initial attitude.
//!
//! A [`VehicleConfig`] is what a vehicle file (TOML) holds, in SI units with
//! angles in degrees at this edge; [`Vehicle::new`] validates it and builds
//! the derived data (body integrals, tables, trim c.g.). Every refusal names
//! the field and the allowed range.

use crate::aero::{Aerodynamics, TableSource};
use crate::error::{check_finite, check_positive, check_range, CoreError, Result};
use crate::geometry::{Body, SegmentConfig};
use serde::{Deserialize, Serialize};

/// The reconstructed paper vehicle, as a TOML document (data file).
pub const PAPER_VEHICLE_TOML: &str = include_str!("../data/paper_vehicle.toml");

/// Mass properties. The paper's equations of motion assume Iy = Iz.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MassConfig {
    /// Mass, kg.
    pub mass_kg: f64,
    /// Axial moment of inertia Ix, kg m^2.
    pub ix_kg_m2: f64,
    /// Transverse moment of inertia Iy = Iz, kg m^2.
    pub iy_kg_m2: f64,
}

/// Geometry: the list of body segments from the nose aft.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeometryConfig {
    /// Segments, nose first.
    pub segments: Vec<SegmentConfig>,
}

/// Centre of gravity: axial station (None = trim at 90 deg) and radial offsets
/// in the body y and z axes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CgConfig {
    /// Axial c.g. station from the nose, m; omitted = where C_m(90 deg) = 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x_m: Option<f64>,
    /// Radial offset along body y, m.
    pub dy_m: f64,
    /// Radial offset along body z, m.
    pub dz_m: f64,
}

/// Aerodynamic parameters and the tables they use (built-in names or inline).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AeroConfig {
    /// Roll damping derivative dC_l/d(p d / 2V) (paper: -10).
    pub clp: f64,
    /// Yaw damping derivative dC_n/d(r d / 2V) (paper: 0).
    pub cnr: f64,
    /// 2-D cylinder side-force coefficient |C_s| vs Re (Eq. 3).
    pub side_force_table: TableSource,
    /// Crossflow Mach band [start, end] over which C_s fades to 0.
    pub side_force_fade_mach: [f64; 2],
    /// Crossflow Mach band over which compressibility removes the drag crisis.
    pub drag_crisis_fade_mach: [f64; 2],
    /// Crossflow Mach band over which eta goes to 1 (supersonic crossflow).
    pub eta_fade_mach: [f64; 2],
    /// Fairing rolling moment C_l vs body roll angle, deg (Eq. 4).
    pub fairing_table: TableSource,
    /// Whether the roll device is installed.
    pub roll_device: bool,
    /// Roll device rolling-moment increment vs body roll angle, deg (Eq. 4).
    pub roll_device_table: TableSource,
    /// Crossflow drag of a circular cylinder C_dn vs crossflow Mach.
    #[serde(default = "default_crossflow_table")]
    pub crossflow_drag_table: TableSource,
    /// 2-D cylinder drag coefficient vs Re through the drag crisis.
    #[serde(default = "default_cylinder_cd_table")]
    pub cylinder_drag_table: TableSource,
    /// Crossflow drag finite-length factor eta vs fineness ratio.
    #[serde(default = "default_eta_table")]
    pub eta_table: TableSource,
    /// Zero-alpha axial force, nose first, vs Mach.
    #[serde(default = "default_ca0_nose_table")]
    pub axial_force_nose_table: TableSource,
    /// Zero-alpha axial force magnitude, base first, vs Mach.
    #[serde(default = "default_ca0_base_table")]
    pub axial_force_base_table: TableSource,
}

fn default_crossflow_table() -> TableSource {
    TableSource::Builtin("crossflow_cdn_vs_mach".into())
}
fn default_cylinder_cd_table() -> TableSource {
    TableSource::Builtin("cylinder_cd_vs_re".into())
}
fn default_eta_table() -> TableSource {
    TableSource::Builtin("eta_vs_fineness".into())
}
fn default_ca0_nose_table() -> TableSource {
    TableSource::Builtin("axial_force_ca0_nose".into())
}
fn default_ca0_base_table() -> TableSource {
    TableSource::Builtin("axial_force_ca0_base".into())
}

/// State at the entry interface (start of the trajectory).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EntryConfig {
    /// Geometric altitude, m (paper: 91 km).
    pub altitude_m: f64,
    /// Speed, m/s (paper: 1.95 km/s).
    pub speed_m_s: f64,
    /// Flight-path angle, deg, negative descending.
    pub flight_path_deg: f64,
    /// Clock time at the entry interface, s.
    pub time_s: f64,
}

/// Nominal initial attitude and rates (aeroballistic axes, MODEL section 7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialConfig {
    /// Body roll rate p, deg/s.
    pub p_dps: f64,
    /// Pitch rate q, deg/s.
    pub q_dps: f64,
    /// Yaw rate r, deg/s.
    pub r_dps: f64,
    /// Euler roll phi of the aeroballistic axes, deg.
    pub phi_deg: f64,
    /// Euler pitch theta, deg (alpha = 90 deg + theta).
    pub theta_deg: f64,
    /// Euler yaw psi, deg.
    pub psi_deg: f64,
    /// Body roll angle phi_b, deg.
    pub phib_deg: f64,
}

/// Everything a vehicle file holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleConfig {
    /// Free-form name.
    pub name: String,
    /// Mass properties.
    pub mass: MassConfig,
    /// Body geometry.
    pub geometry: GeometryConfig,
    /// Centre of gravity.
    pub cg: CgConfig,
    /// Aerodynamic parameters and tables.
    pub aero: AeroConfig,
    /// Entry interface state.
    pub entry: EntryConfig,
    /// Nominal initial attitude and rates.
    pub initial: InitialConfig,
}

impl VehicleConfig {
    /// Parse a TOML document.
    pub fn from_toml(text: &str) -> Result<Self> {
        toml::from_str(text).map_err(|e| {
            // one line: the parser's message and where (its default display spans several lines)
            let at = e.span().map(|s| format!(" at line {}", text[..s.start.min(text.len())].lines().count().max(1))).unwrap_or_default();
            CoreError::Parse { what: "vehicle TOML".into(), message: format!("{}{at}", e.message().trim().replace('\n', "; ")) }
        })
    }
    /// Parse a JSON document (the form the Python layer passes).
    pub fn from_json(text: &str) -> Result<Self> {
        serde_json::from_str(text).map_err(|e| CoreError::Parse { what: "vehicle".into(), message: e.to_string() })
    }
    /// Serialize to JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a VehicleConfig always serializes")
    }
    /// The reconstructed paper vehicle.
    pub fn paper() -> Self {
        Self::from_toml(PAPER_VEHICLE_TOML).expect("the built-in paper vehicle parses")
    }
}

/// A validated vehicle with its derived data.
#[derive(Debug, Clone)]
pub struct Vehicle {
    /// The configuration it was built from.
    pub config: VehicleConfig,
    /// The body of revolution.
    pub body: Body,
    /// Aerodynamic model (tables and body constants).
    pub aero: Aerodynamics,
    /// Axial c.g. station used, m from the nose.
    pub x_cg_m: f64,
    /// Axial c.g. station that trims at alpha = 90 deg, m from the nose.
    pub x_cg_trim_m: f64,
}

impl Vehicle {
    /// Validate `config` and build the vehicle.
    pub fn new(config: VehicleConfig) -> Result<Self> {
        let m = &config.mass;
        check_positive("mass.mass_kg", m.mass_kg)?;
        check_positive("mass.ix_kg_m2", m.ix_kg_m2)?;
        check_positive("mass.iy_kg_m2", m.iy_kg_m2)?;
        // Triangle inequality of principal inertias with Iy = Iz: Ix <= 2 Iy.
        if m.ix_kg_m2 > 2.0 * m.iy_kg_m2 {
            return Err(CoreError::invalid(
                "mass.ix_kg_m2",
                m.ix_kg_m2,
                format!("Ix <= Iy + Iz = {} for a physical body", 2.0 * m.iy_kg_m2),
            ));
        }
        let body = Body::new(&config.geometry.segments)?;
        let aero = Aerodynamics::new(&body, &config.aero)?;
        let x_cg_trim_m = aero.trim_cg_90();
        let x_cg_m = match config.cg.x_m {
            None => x_cg_trim_m,
            Some(x) => check_range("cg.x_m", x, 0.0, body.length_m)?,
        };
        check_finite("cg.dy_m", config.cg.dy_m)?;
        check_finite("cg.dz_m", config.cg.dz_m)?;
        let offset = config.cg.dy_m.hypot(config.cg.dz_m);
        // The c.g. must lie inside the body: within the local radius at x_cg.
        let r_local = body.local_diameter(x_cg_m) / 2.0;
        if offset >= r_local {
            return Err(CoreError::invalid(
                "cg.dy_m/cg.dz_m",
                format!("radial offset {offset} m"),
                format!("less than the local body radius {r_local} m at x_cg = {x_cg_m} m"),
            ));
        }
        let e = &config.entry;
        check_range("entry.altitude_m", e.altitude_m, 10_000.0, crate::atmosphere::MAX_ALTITUDE_M)?;
        check_range("entry.speed_m_s", e.speed_m_s, 1.0, 12_000.0)?;
        check_range("entry.flight_path_deg", e.flight_path_deg, -90.0, -0.1)?;
        check_finite("entry.time_s", e.time_s)?;
        let i = &config.initial;
        for (f, v) in [("initial.p_dps", i.p_dps), ("initial.q_dps", i.q_dps), ("initial.r_dps", i.r_dps)] {
            check_range(f, v, -3600.0, 3600.0)?;
        }
        check_range("initial.theta_deg", i.theta_deg, -89.0, 89.0)?;
        for (f, v) in [("initial.phi_deg", i.phi_deg), ("initial.psi_deg", i.psi_deg), ("initial.phib_deg", i.phib_deg)] {
            check_range(f, v, -360.0, 360.0)?;
        }
        check_finite("aero.clp", config.aero.clp)?;
        check_finite("aero.cnr", config.aero.cnr)?;
        Ok(Vehicle { config, body, aero, x_cg_m, x_cg_trim_m })
    }

    /// The reconstructed paper vehicle.
    pub fn paper() -> Self {
        Vehicle::new(VehicleConfig::paper()).expect("the built-in paper vehicle is valid")
    }

    /// Reference diameter d, m.
    pub fn d(&self) -> f64 {
        self.body.reference_diameter_m
    }
    /// Reference area A, m^2.
    pub fn area(&self) -> f64 {
        self.body.reference_area_m2()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_vehicle_builds_and_trims_at_planform_centroid() {
        let v = Vehicle::paper();
        assert!((v.x_cg_m - v.body.planform_centroid_m).abs() < 1e-9);
        assert_eq!(v.config.mass.mass_kg, 915.0);
    }

    #[test]
    fn toml_json_round_trip() {
        let c = VehicleConfig::paper();
        let j = c.to_json();
        assert_eq!(VehicleConfig::from_json(&j).unwrap(), c);
        let t = toml::to_string(&c).unwrap();
        assert_eq!(VehicleConfig::from_toml(&t).unwrap(), c);
    }

    fn refused(mut edit: impl FnMut(&mut VehicleConfig), field: &str) {
        let mut c = VehicleConfig::paper();
        edit(&mut c);
        let e = Vehicle::new(c).unwrap_err().to_string();
        assert!(e.contains(field), "error {e:?} does not name {field}");
    }

    #[test]
    fn bad_values_are_refused_naming_the_field() {
        refused(|c| c.mass.mass_kg = -1.0, "mass.mass_kg");
        refused(|c| c.mass.ix_kg_m2 = 0.0, "mass.ix_kg_m2");
        refused(|c| c.mass.iy_kg_m2 = f64::NAN, "mass.iy_kg_m2");
        refused(|c| c.mass.ix_kg_m2 = 2000.0, "Ix <= Iy + Iz");
        refused(|c| c.cg.x_m = Some(10.0), "cg.x_m");
        refused(|c| c.cg.dz_m = 0.6, "cg.dy_m/cg.dz_m");
        refused(|c| c.cg.dy_m = f64::NAN, "cg.dy_m");
        refused(|c| c.geometry.segments[1] = SegmentConfig::Cylinder { length_m: 0.0 }, "geometry.segments[1].length_m");
        refused(|c| c.entry.flight_path_deg = 10.0, "entry.flight_path_deg");
        refused(|c| c.initial.theta_deg = 95.0, "initial.theta_deg");
        refused(|c| c.aero.clp = f64::INFINITY, "aero.clp");
        refused(|c| c.aero.side_force_table = TableSource::Builtin("nope".into()), "nope");
    }

    #[test]
    fn unknown_fields_are_refused() {
        let t = PAPER_VEHICLE_TOML.replace("mass_kg = 915.0", "mass_kg = 915.0\nmass_lb = 3.0");
        let e = VehicleConfig::from_toml(&t).unwrap_err().to_string();
        assert!(e.contains("mass_lb"), "{e}");
        assert!(!e.contains('\n') && e.contains("at line"), "{e}");
    }
}
