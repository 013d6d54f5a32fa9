//! The vehicle file schema: [`VehicleConfig`] and its sections, as a vehicle file
//! (TOML) or the Python layer (JSON) writes them, in SI units with angles in degrees
//! at this edge; and the parsers of both forms. The reference of every key is
//! `docs/vehicle_file.md` (generated from module `schema`); the model it describes,
//! docs/model.md sections 1-7.
//!
//! Parsing only checks the shape (keys, types); `Vehicle::new` (module `vehicle`)
//! checks the values. Parse errors name the key as the user wrote it (a dotted path
//! such as `mass.mass_kg`, found with `serde_path_to_error`) and, for TOML, the line;
//! unknown keys are refused (`deny_unknown_fields`) and named.

use crate::error::{CoreError, Result};
use crate::geometry::SegmentConfig;
use serde::{Deserialize, Serialize};

/// The reconstructed paper vehicle, as a TOML document (data file).
pub const PAPER_VEHICLE_TOML: &str = include_str!("../data/paper_vehicle.toml");

/// Where a table comes from: a built-in data file by name, inline values, or a CSV file
/// of the user's (resolved by `TableSource::resolve` in module `tables`; the forms are
/// documented in `docs/vehicle_file.md`).
///
/// A vehicle file writes `side_force_table = "cylinder_cs_vs_re_paper"`,
/// `side_force_table = { x = [1e5, 2e5], y = [0.0, 0.2] }` or
/// `side_force_table = { file = "cs_vs_re.csv", x = "re", y = "cs" }`. A file path is
/// relative to the vehicle file's folder (`VehicleConfig::resolve_table_files`, module `tables`, turns
/// every file table into an inline one that records its `source`, so that a vehicle's
/// JSON form, and a results file's metadata, stand without the CSV next to them).
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
#[serde(untagged)]
pub enum TableSource {
    /// Name of a built-in table (see `builtin_table` in module `tables`).
    Builtin(String),
    /// Inline abscissae and ordinates.
    Inline {
        /// Abscissae (Mach, Re, deg or fineness ratio, as the table requires).
        x: Vec<f64>,
        /// Ordinates.
        y: Vec<f64>,
        /// Where the values came from (set when a table file is resolved; not read by the model).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        source: Option<String>,
    },
    /// Columns `x` and `y` of a CSV file.
    File {
        /// Path of the CSV file, relative to the vehicle file's folder (or absolute).
        file: String,
        /// Name of the column of abscissae (with its unit, e.g. `re`, `mach`, `phi_deg`).
        x: String,
        /// Name of the column of ordinates.
        y: String,
    },
}

impl TableSource {
    /// Inline values without a recorded source.
    pub fn inline(x: Vec<f64>, y: Vec<f64>) -> Self {
        TableSource::Inline { x, y, source: None }
    }
}

/// What a vehicle file may write for a table, for messages.
pub const TABLE_FORMS: &str =
    "a built-in table name (a string), inline values { x = [...], y = [...] }, or a CSV file { file = \"table.csv\", x = \"column\", y = \"column\" }";

/// The keys of a table written as a mapping.
const TABLE_MAP_KEYS: [&str; 4] = ["x", "y", "file", "source"];

/// An axis of a table written as a mapping: values (inline) or a column name (file).
#[derive(Deserialize)]
#[serde(
    untagged,
    expecting = "an array of numbers (inline table) or a column name (with file = ...)"
)]
enum TableAxis {
    Values(Vec<f64>),
    Column(String),
}

impl<'de> Deserialize<'de> for TableSource {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = TableSource;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str(TABLE_FORMS)
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> std::result::Result<TableSource, E> {
                Ok(TableSource::Builtin(v.to_string()))
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(self, mut map: A) -> std::result::Result<TableSource, A::Error> {
                use serde::de::Error;
                let (mut x, mut y, mut file, mut source) = (None, None, None, None);
                while let Some(key) = map.next_key::<String>()? {
                    match key.as_str() {
                        "x" => x = Some(map.next_value::<TableAxis>()?),
                        "y" => y = Some(map.next_value::<TableAxis>()?),
                        "file" => file = Some(map.next_value::<String>()?),
                        "source" => source = Some(map.next_value::<String>()?),
                        other => return Err(A::Error::unknown_field(other, &TABLE_MAP_KEYS)),
                    }
                }
                let (Some(x), Some(y)) = (x, y) else {
                    return Err(A::Error::custom(format!("a table needs both x and y: {TABLE_FORMS}")));
                };
                match (file, x, y) {
                    (Some(file), TableAxis::Column(x), TableAxis::Column(y)) => {
                        if source.is_some() {
                            return Err(A::Error::custom("source belongs to an inline table, not to a table file"));
                        }
                        Ok(TableSource::File { file, x, y })
                    }
                    (Some(_), _, _) => Err(A::Error::custom("with file = \"...\", x and y name the file's columns (e.g. x = \"re\", y = \"cs\")")),
                    (None, TableAxis::Values(x), TableAxis::Values(y)) => Ok(TableSource::Inline { x, y, source }),
                    (None, _, _) => Err(A::Error::custom(
                        "x and y name columns only in a table file: add file = \"table.csv\", or give x and y as arrays of numbers",
                    )),
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// A table key of the vehicle file: the quantities and units of its two columns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableKey {
    /// The key, as the vehicle file writes it (`aero.side_force_table`).
    pub key: &'static str,
    /// The abscissa: what it is.
    pub x: &'static str,
    /// Unit of the abscissa (`-` for none); `deg` requires a file column named `*_deg`.
    pub x_unit: &'static str,
    /// The ordinate: what it is.
    pub y: &'static str,
    /// A column name for the abscissa, carrying its unit (for examples and messages).
    pub x_column: &'static str,
    /// A column name for the ordinate.
    pub y_column: &'static str,
    /// True for a table of the body roll angle, periodic over 360 deg.
    pub periodic: bool,
}

/// Every table of the vehicle file, in the order of [`AeroConfig`].
pub const TABLE_KEYS: [TableKey; 8] = [
    TableKey {
        key: "aero.side_force_table",
        x: "local Reynolds number Re_L = rho V d_L / mu",
        x_unit: "-",
        y: "2-D side-force coefficient |C_s| of a circular cylinder (Eq. 3)",
        x_column: "re",
        y_column: "cs",
        periodic: false,
    },
    TableKey {
        key: "aero.fairing_table",
        x: "body roll angle phi_b, 0-360 deg",
        x_unit: "deg",
        y: "rolling moment coefficient C_l of the fairing at alpha = 90 deg (Eq. 4)",
        x_column: "phi_deg",
        y_column: "cl",
        periodic: true,
    },
    TableKey {
        key: "aero.roll_device_table",
        x: "body roll angle phi_b, 0-360 deg",
        x_unit: "deg",
        y: "rolling moment coefficient increment C_l of the roll device at alpha = 90 deg (Eq. 4)",
        x_column: "phi_deg",
        y_column: "cl",
        periodic: true,
    },
    TableKey {
        key: "aero.crossflow_drag_table",
        x: "crossflow Mach number M_c = M sin(alpha)",
        x_unit: "-",
        y: "crossflow drag coefficient C_dn of a circular cylinder, subcritical Reynolds number",
        x_column: "mach_c",
        y_column: "cdn",
        periodic: false,
    },
    TableKey {
        key: "aero.cylinder_drag_table",
        x: "Reynolds number Re on the cylinder diameter",
        x_unit: "-",
        y: "2-D drag coefficient C_d of a circular cylinder through the drag crisis",
        x_column: "re",
        y_column: "cd",
        periodic: false,
    },
    TableKey {
        key: "aero.eta_table",
        x: "fineness ratio l/d",
        x_unit: "-",
        y: "crossflow drag finite-length factor eta",
        x_column: "fineness",
        y_column: "eta",
        periodic: false,
    },
    TableKey {
        key: "aero.axial_force_nose_table",
        x: "Mach number M",
        x_unit: "-",
        y: "zero-alpha axial force coefficient C_A0, nose first",
        x_column: "mach",
        y_column: "ca0_nose",
        periodic: false,
    },
    TableKey {
        key: "aero.axial_force_base_table",
        x: "Mach number M",
        x_unit: "-",
        y: "zero-alpha axial force coefficient magnitude |C_A0|, base first",
        x_column: "mach",
        y_column: "ca0_base",
        periodic: false,
    },
];

/// Mass properties. The paper's (7-state) equations of motion assume Iy = Iz and no
/// products of inertia; the 6-DOF model takes the full tensor (docs/six_dof.md).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MassConfig {
    /// Mass of the re-entering payload.
    pub mass_kg: f64,
    /// Moment of inertia Ix about the long (roll) axis, through the c.g.
    pub ix_kg_m2: f64,
    /// Transverse moment of inertia Iy about the c.g. (= Iz unless `iz_kg_m2` is given; the 7-state model requires Iy = Iz).
    pub iy_kg_m2: f64,
    /// Transverse moment of inertia Iz, kg m^2; omitted = `iy_kg_m2`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iz_kg_m2: Option<f64>,
    /// Product of inertia Ixy = -integral x y dm, kg m^2 (body axes; omitted = 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ixy_kg_m2: Option<f64>,
    /// Product of inertia Ixz = -integral x z dm, kg m^2 (omitted = 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ixz_kg_m2: Option<f64>,
    /// Product of inertia Iyz = -integral y z dm, kg m^2 (omitted = 0).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub iyz_kg_m2: Option<f64>,
}

/// The principal moments of inertia (eigenvalues of a symmetric tensor given by rows), ascending.
pub fn principal_moments(rows: &[[f64; 3]; 3]) -> [f64; 3] {
    let t = nalgebra::Matrix3::from_fn(|i, j| rows[i][j]);
    let e = nalgebra::SymmetricEigen::new(t).eigenvalues;
    let mut v = [e[0], e[1], e[2]];
    v.sort_by(|a, b| a.total_cmp(b));
    v
}

impl MassConfig {
    /// Iz, kg m^2 (`iz_kg_m2`, or `iy_kg_m2` when omitted).
    pub fn iz(&self) -> f64 {
        self.iz_kg_m2.unwrap_or(self.iy_kg_m2)
    }

    /// The inertia tensor in body axes, kg m^2, rows [Ix, Ixy, Ixz], [Ixy, Iy, Iyz],
    /// [Ixz, Iyz, Iz] (the products as the tensor's off-diagonal entries).
    pub fn tensor(&self) -> [[f64; 3]; 3] {
        let (xy, xz, yz) = (
            self.ixy_kg_m2.unwrap_or(0.0),
            self.ixz_kg_m2.unwrap_or(0.0),
            self.iyz_kg_m2.unwrap_or(0.0),
        );
        [[self.ix_kg_m2, xy, xz], [xy, self.iy_kg_m2, yz], [xz, yz, self.iz()]]
    }

    /// The principal moments of inertia of the tensor, ascending, kg m^2.
    pub fn principal_moments(&self) -> [f64; 3] {
        principal_moments(&self.tensor())
    }

    /// True when the tensor is the paper's: Iz = Iy and no products of inertia.
    pub fn is_axisymmetric(&self) -> bool {
        let t = self.tensor();
        t[2][2] == t[1][1] && t[0][1] == 0.0 && t[0][2] == 0.0 && t[1][2] == 0.0
    }
}

/// Geometry: the body of revolution as a list of segments from the nose aft.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GeometryConfig {
    /// The segments, nose first, each starting at the diameter where the previous one ended: a spherical cap or a sharp cone first, then frusta and cylinders; the base is flat. The largest diameter is the reference length d (reference area A = pi d^2 / 4).
    pub segments: Vec<SegmentConfig>,
}

/// Centre of gravity: its axial station and its radial offset from the axis, in the body
/// y and z axes (in a Monte Carlo sample the offsets are the columns `cg_dy_m`, `cg_dz_m`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CgConfig {
    /// Axial c.g. station, measured from the nose tip aft. Omit it to put the c.g. where C_m(90 deg) = 0, the planform centroid (trim at 90 deg, the paper's design rule).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub x_m: Option<f64>,
    /// Radial c.g. offset along the body y axis (Eq. 5).
    pub dy_m: f64,
    /// Radial c.g. offset along the body z axis (Eq. 5).
    pub dz_m: f64,
}

/// Aerodynamic parameters and the tables they use (built-in names, inline values or CSV files).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct AeroConfig {
    /// Roll damping derivative C_lp = dC_l/d(p d / 2V) of Eq. 11a (paper: -10, from flight data).
    pub clp: f64,
    /// Yaw damping derivative C_nr = dC_n/d(r d / 2V) of Eq. 11c (paper: 0, no method to estimate it).
    pub cnr: f64,
    /// Side-force coefficient |C_s| of a 2-D circular cylinder against the local Reynolds number, the worst-case flat-spin model of Eq. 3.
    pub side_force_table: TableSource,
    /// Mach band [start, end] over which the side force of Eq. 3 fades from full to zero (a smooth step; the freestream Mach equals the crossflow Mach at alpha = 90 deg).
    pub side_force_fade_mach: [f64; 2],
    /// Crossflow Mach band [start, end] over which compressibility removes the drag crisis from the crossflow drag.
    pub drag_crisis_fade_mach: [f64; 2],
    /// Crossflow Mach band [start, end] over which the finite-length factor eta goes from its subsonic value to 1 (supersonic crossflow).
    pub eta_fade_mach: [f64; 2],
    /// Rolling moment coefficient of the instrument fairing (a protuberance) against the body roll angle, at alpha = 90 deg (Eq. 4).
    pub fairing_table: TableSource,
    /// Whether the roll device is installed (its table adds to the fairing's, Eq. 4).
    pub roll_device: bool,
    /// Rolling moment increment of the roll device against the body roll angle, at alpha = 90 deg (Eq. 4); used only with roll_device = true.
    pub roll_device_table: TableSource,
    /// Crossflow drag coefficient C_dn of a circular cylinder against the crossflow Mach number (subcritical Reynolds number).
    #[serde(default = "default_crossflow_table")]
    pub crossflow_drag_table: TableSource,
    /// Drag coefficient of a 2-D circular cylinder against the Reynolds number, through the drag crisis (as a factor on its first, subcritical value).
    #[serde(default = "default_cylinder_cd_table")]
    pub cylinder_drag_table: TableSource,
    /// Crossflow drag finite-length factor eta against the fineness ratio l/d.
    #[serde(default = "default_eta_table")]
    pub eta_table: TableSource,
    /// Zero-alpha axial force coefficient C_A0 against Mach, nose first (alpha < 90 deg).
    #[serde(default = "default_ca0_nose_table")]
    pub axial_force_nose_table: TableSource,
    /// Zero-alpha axial force coefficient magnitude |C_A0| against Mach, base first (alpha > 90 deg).
    #[serde(default = "default_ca0_base_table")]
    pub axial_force_base_table: TableSource,
}

impl AeroConfig {
    /// Every table of the section with its [`TableKey`], in the order of [`TABLE_KEYS`].
    pub fn tables(&self) -> [(&'static TableKey, &TableSource); 8] {
        let k = &TABLE_KEYS;
        [
            (&k[0], &self.side_force_table),
            (&k[1], &self.fairing_table),
            (&k[2], &self.roll_device_table),
            (&k[3], &self.crossflow_drag_table),
            (&k[4], &self.cylinder_drag_table),
            (&k[5], &self.eta_table),
            (&k[6], &self.axial_force_nose_table),
            (&k[7], &self.axial_force_base_table),
        ]
    }

    /// [`AeroConfig::tables`], mutable.
    pub fn tables_mut(&mut self) -> [(&'static TableKey, &mut TableSource); 8] {
        let k = &TABLE_KEYS;
        [
            (&k[0], &mut self.side_force_table),
            (&k[1], &mut self.fairing_table),
            (&k[2], &mut self.roll_device_table),
            (&k[3], &mut self.crossflow_drag_table),
            (&k[4], &mut self.cylinder_drag_table),
            (&k[5], &mut self.eta_table),
            (&k[6], &mut self.axial_force_nose_table),
            (&k[7], &mut self.axial_force_base_table),
        ]
    }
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

/// The state at the entry interface, where the point-mass trajectory starts (docs/model.md section 2); with a `[trajectory]` file, leave the section out: the entry is the file's first row.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct EntryConfig {
    /// Geometric altitude of the entry interface, where the trajectory starts (paper: 91 km).
    pub altitude_m: f64,
    /// Speed at the entry interface (paper: 1.95 km/s).
    pub speed_m_s: f64,
    /// Flight-path angle at the entry interface, negative descending (-90 deg: straight down).
    pub flight_path_deg: f64,
    /// Clock time at the entry interface (the time axis of every result; the paper's is not given).
    pub time_s: f64,
}

impl EntryConfig {
    /// The entry of a file that leaves `[entry]` out: every value NaN until the
    /// `[trajectory]` file's first row fills it in (`VehicleConfig::resolve_trajectory_file`).
    pub fn unset() -> Self {
        EntryConfig {
            altitude_m: f64::NAN,
            speed_m_s: f64::NAN,
            flight_path_deg: f64::NAN,
            time_s: f64::NAN,
        }
    }

    /// True for [`EntryConfig::unset`] (the file gave no `[entry]`).
    pub fn is_unset(&self) -> bool {
        [self.altitude_m, self.speed_m_s, self.flight_path_deg, self.time_s]
            .iter()
            .all(|x| x.is_nan())
    }
}

/// The nominal attitude and rates at the entry interface, in the aeroballistic axes of
/// the equations of motion (docs/model.md section 7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InitialConfig {
    /// Body roll (spin) rate p at the entry interface (paper: 90 deg/s).
    pub p_dps: f64,
    /// Pitch rate q at the entry interface.
    pub q_dps: f64,
    /// Yaw rate r at the entry interface.
    pub r_dps: f64,
    /// Euler roll angle phi of the aeroballistic axes.
    pub phi_deg: f64,
    /// Euler pitch angle theta: alpha = 90 deg + theta (paper: -20 deg, i.e. alpha = 70 deg).
    pub theta_deg: f64,
    /// Euler yaw angle psi.
    pub psi_deg: f64,
    /// Body roll angle phi_b (Eq. 10), from the c.g. offset's reference direction.
    pub phib_deg: f64,
}

/// The parachute deployed at the pressure switch (optional section `[parachute]`):
/// what the handbook estimates of its opening load, fill time and the payload's turns
/// during the fill need (Knacke, *Parachute Recovery Systems Design Manual*, NWC TP
/// 6575, 1991; docs/parachute.md). The estimates are computed per sample in the
/// Python layer; `cds_m2`, `cx`, `x1` and `fill_constant` are also dispersion
/// parameters (`parachute_cds_m2`, ...), whose nominal values these are.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ParachuteConfig {
    /// Drag area C_D S of the fully open canopy, m^2.
    pub cds_m2: f64,
    /// Nominal diameter D_0 of the canopy, m (fill time t_f = n D_0 / V).
    pub d0_m: f64,
    /// Opening-force coefficient C_x at infinite mass (Knacke Table 5-1).
    pub cx: f64,
    /// Opening-force reduction factor X_1 of the finite payload mass, in (0, 1]
    /// (Knacke: read from the mass ratio; 1 at infinite mass).
    pub x1: f64,
    /// Canopy fill constant n (t_f = n D_0 / V).
    pub fill_constant: f64,
}

/// Static and pitch-damping coefficients from a user table in place of the estimates
/// (optional section `[coefficients]`; docs/model.md section 3a). The file is a long-format
/// CSV with one row per (alpha_deg, mach) point of a rectangular grid: columns `alpha_deg`,
/// `mach`, `ca`, `cn`, `cm` (about `x_ref_m`) and optionally `cmq` (about `x_ref_m`, held as
/// given for a dispersed c.g.). Interpolated bilinearly; alpha must cover 0-180 deg.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CoefficientsConfig {
    /// CSV file of the coefficients (path relative to the vehicle file's folder): columns alpha_deg, mach, ca, cn, cm and optionally cmq, one row per grid point.
    pub file: String,
    /// Axial station of the moment reference point of the table's cm (and cmq), m from the nose; C_m is transferred to the sample's c.g. by C_m(x2) = C_m(x1) + C_N (x2 - x1)/d.
    pub x_ref_m: f64,
    /// What a Mach number outside the table's grid does at run time: "error" (the sample fails as invalid_input, naming the Mach number and the grid, the default) or "clamp" (the edge of the grid is used).
    #[serde(default)]
    pub mach_outside: MachOutside,
    /// The file's grid and values (written when the vehicle is loaded; not a key to write by hand).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(skip)]
    pub data: Option<CoefficientData>,
}

/// What a Mach number outside a coefficient table's grid does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum MachOutside {
    /// The sample fails as invalid_input, naming the Mach number and the grid's range.
    #[default]
    Error,
    /// The value at the edge of the grid is used.
    Clamp,
}

/// A coefficient table on a rectangular grid: values[i_mach * n_alpha + i_alpha].
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoefficientData {
    /// Angles of attack of the grid, deg, strictly increasing from 0 to 180.
    pub alpha_deg: Vec<f64>,
    /// Mach numbers of the grid, strictly increasing.
    pub mach: Vec<f64>,
    /// Axial force coefficient C_A.
    pub ca: Vec<f64>,
    /// Normal force coefficient C_N.
    pub cn: Vec<f64>,
    /// Pitching moment coefficient C_m about x_ref_m.
    pub cm: Vec<f64>,
    /// Pitch damping C_mq about x_ref_m (None: the Eq. 2 estimate).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cmq: Option<Vec<f64>>,
}

/// A trajectory from a file in place of the point-mass integration (optional section
/// `[trajectory]`; docs/model.md section 2b). The file is a CSV with columns `t_s`,
/// `altitude_m`, `speed_m_s`, `flight_path_deg` (required) and `density_kg_m3`,
/// `pressure_pa`, `temperature_k`, `viscosity_pa_s` (optional: the standard atmosphere at
/// the file's altitudes otherwise); other columns are ignored. Its rows are read into the
/// configuration when the vehicle is loaded (module `trajectory_file`), so a results file
/// reruns without the CSV.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryConfig {
    /// CSV file of the trajectory (path relative to the vehicle file's folder), used in place of the point-mass integration; the trajectory dispersions (mass_scale, drag_scale, density_scale, flight_path_deg) cannot act on it and are refused.
    pub file: String,
    /// The file's rows (written when the vehicle is loaded; not a key to write by hand).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(skip)]
    pub columns: Option<TrajectoryColumns>,
}

/// The columns of a trajectory file, one value per row (SI; the flight-path angle in degrees).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectoryColumns {
    /// Clock time, s (strictly increasing).
    pub t_s: Vec<f64>,
    /// Geometric altitude, m.
    pub altitude_m: Vec<f64>,
    /// Air-relative speed, m/s.
    pub speed_m_s: Vec<f64>,
    /// Flight-path angle, deg (negative descending).
    pub flight_path_deg: Vec<f64>,
    /// Density, kg/m^3 (None: the standard atmosphere's).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub density_kg_m3: Option<Vec<f64>>,
    /// Static pressure, Pa (None: the standard atmosphere's); the pressure switch reads it.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pressure_pa: Option<Vec<f64>>,
    /// Temperature, K (None: the standard atmosphere's); sets the speed of sound and, without viscosity, the viscosity.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub temperature_k: Option<Vec<f64>>,
    /// Dynamic viscosity, Pa s (None: Sutherland's law at the temperature).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscosity_pa_s: Option<Vec<f64>>,
    /// Speed of sound, m/s (None: from the temperature column, else the standard atmosphere's); sets the Mach number.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_of_sound_m_s: Option<Vec<f64>>,
}

/// What fires the deployment (`[deployment] trigger`; docs/model.md section 2a).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum TriggerKind {
    /// The paper's pressure switch: the standard pressure at `altitude_m` (4572 m = 15 kft by default).
    #[default]
    PressureAltitude,
    /// The geometric altitude falls to `altitude_m`.
    Altitude,
    /// `time_after_entry_s` after the entry interface (`entry.time_s`).
    Time,
    /// The Mach number falls below `mach` after it has been above it (the descent after the maximum).
    Mach,
    /// The dynamic pressure falls below `qbar_pa` after it has been above it (the descent after the maximum).
    DynamicPressure,
}

impl TriggerKind {
    /// The name as the vehicle file spells it.
    pub fn as_str(&self) -> &'static str {
        match self {
            TriggerKind::PressureAltitude => "pressure_altitude",
            TriggerKind::Altitude => "altitude",
            TriggerKind::Time => "time",
            TriggerKind::Mach => "mach",
            TriggerKind::DynamicPressure => "dynamic_pressure",
        }
    }
}

/// When the parachute deploys (optional section `[deployment]`; docs/model.md section 2a):
/// the trigger, its one threshold key, and the delay to line stretch during which the
/// payload keeps flying under the same equations. Omitted: the paper's pressure switch
/// at 15 kft, no delay. Each trigger reads its own key only (`altitude_m` for
/// `pressure_altitude` and `altitude`, `time_after_entry_s` for `time`, `mach` for
/// `mach`, `qbar_pa` for `dynamic_pressure`); another threshold key is refused.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DeploymentConfig {
    /// What fires the deployment: "pressure_altitude" (the paper's pressure switch, the default), "altitude", "time" (after the entry interface), "mach" or "dynamic_pressure" (below a threshold on the descent after the maximum, as mortar-deployed systems do).
    #[serde(default)]
    pub trigger: TriggerKind,
    /// Altitude of the trigger "pressure_altitude" (the switch fires at the standard pressure of this altitude; default 4572 m = 15 kft) or "altitude" (required).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub altitude_m: Option<f64>,
    /// Time after the entry interface (`entry.time_s`) of the trigger "time" (required for it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_after_entry_s: Option<f64>,
    /// Mach number of the trigger "mach": fires when the Mach number falls below it after having been above it (required for it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mach: Option<f64>,
    /// Dynamic pressure of the trigger "dynamic_pressure": fires when qbar falls below it after having been above it (required for it).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub qbar_pa: Option<f64>,
    /// Delay from the trigger to line stretch, during which the payload keeps flying under the same equations (the results gain the state at line stretch; the parachute loads use it).
    #[serde(default)]
    pub delay_s: f64,
}

/// The integration steps this vehicle needs (docs/convergence.md, "A vehicle's steps").
///
/// The fixed RK4 step that converges the deployment rates scales with the vehicle's fastest
/// rates (a payload in a 900 deg/s flat spin needs a much shorter step than one at 100 deg/s),
/// so it belongs to the vehicle, chosen by a step study like the one docs/convergence.md gives
/// for the two worked vehicles. Used by the default scheme ("scheduled"); the "legacy" scheme
/// keeps reentry-mc 0.1.0's defaults. An explicit step (`dt_s=` / `--dt`) overrides it.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct IntegrationConfig {
    /// Attitude RK4 step of this vehicle, s (when omitted: the engine's default, 0.05 s). Choose it by halving until the deployment rates of a few hundred dispersed samples move by less than you need (docs/convergence.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt_s: Option<f64>,
    /// Node spacing of this vehicle's point-mass trajectory, s (when omitted: the engine's default, 0.2 s). The default scheme interpolates the flight condition between nodes by a cubic; make the spacing a whole number of attitude steps (a step across a node loses accuracy: docs/convergence.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectory_dt_s: Option<f64>,
    /// Yaw rate below which the attitude run takes steps of 2 x dt_s in the slow descent (past the peak dynamic pressure, once qbar is below 20 % of it), deg/s; each block of two node intervals is flown in long steps when |r| at its start is below this (when omitted: dt_s throughout). Choose it by a step study (docs/convergence.md, "Long steps in the slow descent").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub descent_long_step_below_r_dps: Option<f64>,
}

/// Everything a vehicle file holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct VehicleConfig {
    /// Free-form name of the vehicle (shown in reports).
    pub name: String,
    /// Mass properties.
    pub mass: MassConfig,
    /// Body geometry.
    pub geometry: GeometryConfig,
    /// Centre of gravity.
    pub cg: CgConfig,
    /// Aerodynamic parameters and tables.
    pub aero: AeroConfig,
    /// Entry interface state: required without a `[trajectory]` file; with one, leave it out (the entry is the file's first row).
    #[serde(default = "EntryConfig::unset")]
    pub entry: EntryConfig,
    /// Nominal initial attitude and rates.
    pub initial: InitialConfig,
    /// The parachute (optional): its opening-load estimates at deployment.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub parachute: Option<ParachuteConfig>,
    /// Static and pitch-damping coefficients from a user table (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coefficients: Option<CoefficientsConfig>,
    /// A trajectory from a file in place of the point-mass integration (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub trajectory: Option<TrajectoryConfig>,
    /// When the parachute deploys (optional): the trigger and the delay to line stretch.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub deployment: Option<DeploymentConfig>,
    /// The integration steps this vehicle needs (optional; default scheme only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub integration: Option<IntegrationConfig>,
}

/// The dotted key of a `serde_path_to_error` path (None for the document root).
fn key_of(path: &serde_path_to_error::Path) -> Option<String> {
    if path.iter().next().is_none() {
        None
    } else {
        Some(path.to_string())
    }
}

/// The first float of a parsed TOML table that is not finite (`nan`, `inf`, `-inf`):
/// its dotted key (`mass.mass_kg`, `aero.side_force_table.y[3]`), its byte offset and
/// its text as written.
fn first_non_finite(table: &toml::de::DeTable<'_>, prefix: &str) -> Option<(String, usize, String)> {
    fn walk(v: &toml::Spanned<toml::de::DeValue<'_>>, key: String) -> Option<(String, usize, String)> {
        match v.get_ref() {
            toml::de::DeValue::Float(f) => {
                let s = f.as_str().to_ascii_lowercase();
                (s.contains("nan") || s.contains("inf")).then(|| (key, v.span().start, f.as_str().to_string()))
            }
            toml::de::DeValue::Array(a) => a.iter().enumerate().find_map(|(i, x)| walk(x, format!("{key}[{i}]"))),
            toml::de::DeValue::Table(t) => first_non_finite(t, &key),
            _ => None,
        }
    }
    table.iter().find_map(|(k, v)| {
        let key = if prefix.is_empty() {
            k.get_ref().to_string()
        } else {
            format!("{prefix}.{}", k.get_ref())
        };
        walk(v, key)
    })
}

/// A serde type message in the vehicle file's words: `invalid type: string "abc",
/// expected f64` becomes `expected a finite number, got the string "abc"` (the same shape
/// as the message for a `nan`); other messages pass unchanged.
fn plain_type_words(reason: &str) -> String {
    let Some(rest) = reason.strip_prefix("invalid type: ") else {
        return reason.to_string();
    };
    let Some((got, expected)) = rest.split_once(", expected ") else {
        return reason.to_string();
    };
    let expected = match expected {
        "f64" | "f32" => "a finite number".to_string(),
        "u8" | "u16" | "u32" | "u64" | "usize" => "a whole number >= 0".to_string(),
        "i8" | "i16" | "i32" | "i64" | "isize" => "a whole number".to_string(),
        "a sequence" => "an array [...]".to_string(),
        "a boolean" => "true or false".to_string(),
        e => e.to_string(),
    };
    let unquote = |s: &str| s.trim_matches('`').to_string();
    let got = if let Some(s) = got.strip_prefix("string ") {
        format!("the string {s}")
    } else if let Some(b) = got.strip_prefix("boolean ") {
        unquote(b)
    } else if let Some(i) = got.strip_prefix("integer ") {
        unquote(i)
    } else if let Some(x) = got.strip_prefix("floating point ") {
        unquote(x)
    } else {
        match got {
            "sequence" => "an array".to_string(),
            "map" => "a table".to_string(),
            g => g.to_string(),
        }
    };
    format!("expected {expected}, got {got}")
}

/// 1-based line of byte offset `at` in `text`.
fn line_of(text: &str, at: usize) -> usize {
    let at = at.min(text.len());
    text.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count() + 1
}

impl VehicleConfig {
    /// Parse a TOML document; errors name the key (dotted path) and the line.
    pub fn from_toml(text: &str) -> Result<Self> {
        let what = "vehicle TOML";
        // one line: the parser's message (its default display spans several lines)
        let one_line = |m: &str| m.trim().replace('\n', "; ");
        let de = toml::Deserializer::parse(text).map_err(|e| CoreError::Parse {
            what: what.into(),
            key: None,
            line: e.span().map(|s| line_of(text, s.start)),
            reason: one_line(e.message()),
        })?;
        let cfg: Self = serde_path_to_error::deserialize(de).map_err(|e| {
            let key = key_of(e.path());
            let inner = e.inner();
            CoreError::Parse {
                what: what.into(),
                key,
                line: inner.span().map(|s| line_of(text, s.start)),
                reason: plain_type_words(&one_line(inner.message())),
            }
        })?;
        // a TOML nan or inf parses as a float: refuse it here, where its line is known
        // (past this point it would travel as JSON null, far from the user's file)
        if let Ok(doc) = toml::de::DeTable::parse(text) {
            if let Some((key, at, got)) = first_non_finite(doc.get_ref(), "") {
                return Err(CoreError::Parse {
                    what: what.into(),
                    key: Some(key),
                    line: Some(line_of(text, at)),
                    reason: format!("expected a finite number, got {got}"),
                });
            }
        }
        if cfg.entry.is_unset() && cfg.trajectory.is_none() {
            return Err(CoreError::Parse {
                what: what.into(),
                key: Some("entry".into()),
                line: None,
                reason: "missing section [entry] (required without a [trajectory] file; with one, the entry is the \
                         file's first row)"
                    .into(),
            });
        }
        Ok(cfg)
    }

    /// Parse a JSON document (the form the Python layer passes); errors name the key.
    /// No line: the JSON is generated, its positions mean nothing to the user.
    pub fn from_json(text: &str) -> Result<Self> {
        let mut de = serde_json::Deserializer::from_str(text);
        let cfg: Self = serde_path_to_error::deserialize(&mut de).map_err(|e| {
            let key = key_of(e.path());
            let inner = e.inner();
            let full = inner.to_string();
            let at = format!(" at line {} column {}", inner.line(), inner.column());
            let reason = full.strip_suffix(&at).unwrap_or(&full).to_string();
            CoreError::Parse {
                what: "vehicle JSON".into(),
                key,
                line: None,
                reason,
            }
        })?;
        de.end().map_err(|e| CoreError::Parse {
            what: "vehicle JSON".into(),
            key: None,
            line: None,
            reason: e.to_string(),
        })?;
        Ok(cfg)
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn toml_json_round_trip() {
        let c = VehicleConfig::paper();
        let j = c.to_json();
        assert_eq!(VehicleConfig::from_json(&j).unwrap(), c);
        let t = toml::to_string(&c).unwrap();
        assert_eq!(VehicleConfig::from_toml(&t).unwrap(), c);
    }

    fn parse_error(r: Result<VehicleConfig>) -> (Option<String>, Option<usize>, String, String) {
        let e = r.unwrap_err();
        let s = e.to_string();
        match e {
            CoreError::Parse { key, line, reason, .. } => (key, line, reason, s),
            other => panic!("not a parse error: {other}"),
        }
    }

    #[test]
    fn the_parachute_section_is_optional_and_round_trips() {
        assert!(VehicleConfig::paper().parachute.is_none());
        assert!(!VehicleConfig::paper().to_json().contains("parachute"));
        let t = format!(
            "{PAPER_VEHICLE_TOML}\n[parachute]\ncds_m2 = 3.0\nd0_m = 2.5\ncx = 1.05\nx1 = 1.0\nfill_constant = 14.0\n"
        );
        let c = VehicleConfig::from_toml(&t).unwrap();
        let p = c.parachute.as_ref().unwrap();
        assert_eq!(
            (p.cds_m2, p.d0_m, p.cx, p.x1, p.fill_constant),
            (3.0, 2.5, 1.05, 1.0, 14.0)
        );
        assert_eq!(VehicleConfig::from_json(&c.to_json()).unwrap(), c);
        let (key, line, _, _) = parse_error(VehicleConfig::from_toml(
            &t.replace("cx = 1.05", "cx = 1.05\nc_x = 1.0"),
        ));
        assert!(key.as_deref().unwrap_or("").starts_with("parachute"), "{key:?}");
        assert_eq!(line, Some(t.lines().position(|l| l.starts_with("cx =")).unwrap() + 2));
    }

    #[test]
    fn unknown_fields_are_refused_and_named() {
        let t = PAPER_VEHICLE_TOML.replace("mass_kg = 915.0", "mass_kg = 915.0\nmass_lb = 3.0");
        let (key, line, reason, s) = parse_error(VehicleConfig::from_toml(&t));
        assert!(s.contains("mass_lb"), "{s}");
        assert!(!s.contains('\n') && s.contains("at line"), "{s}");
        assert!(key.as_deref().unwrap_or("").starts_with("mass"), "{key:?}");
        assert!(line.is_some() && reason.contains("mass_lb"), "{line:?} {reason}");
    }

    #[test]
    fn non_numbers_at_a_numeric_key_say_what_was_written_with_the_line() {
        let line = PAPER_VEHICLE_TOML
            .lines()
            .position(|l| l.starts_with("mass_kg"))
            .unwrap()
            + 1;
        for (value, got) in [
            ("nan", "nan"),
            ("-inf", "-inf"),
            ("\"abc\"", "the string \"abc\""),
            ("true", "true"),
            ("[1, 2]", "an array"),
        ] {
            let t = PAPER_VEHICLE_TOML.replace("mass_kg = 915.0", &format!("mass_kg = {value}"));
            let (key, l, reason, _) = parse_error(VehicleConfig::from_toml(&t));
            assert_eq!(key.as_deref(), Some("mass.mass_kg"), "{value}");
            assert_eq!(l, Some(line), "{value}");
            assert_eq!(reason, format!("expected a finite number, got {got}"), "{value}");
        }
        // inside an inline table's array: the element's key
        let t = PAPER_VEHICLE_TOML.replacen("clp = ", "clp = nan\n# was: clp = ", 1);
        let (key, _, reason, _) = parse_error(VehicleConfig::from_toml(&t));
        assert_eq!(
            (key.as_deref(), reason.as_str()),
            (Some("aero.clp"), "expected a finite number, got nan")
        );
    }

    #[test]
    fn type_errors_name_the_users_key_and_line() {
        let t = PAPER_VEHICLE_TOML.replace("mass_kg = 915.0", "mass_kg = \"abc\"");
        let want_line = t.lines().position(|l| l.starts_with("mass_kg")).unwrap() + 1;
        let (key, line, reason, s) = parse_error(VehicleConfig::from_toml(&t));
        assert_eq!(key.as_deref(), Some("mass.mass_kg"));
        assert_eq!(line, Some(want_line));
        assert_eq!(reason, "expected a finite number, got the string \"abc\"");
        assert!(
            s.starts_with(
                "could not read vehicle TOML: mass.mass_kg: expected a finite number, got the string \"abc\""
            ),
            "{s}"
        );

        let mut v: serde_json::Value = serde_json::from_str(&VehicleConfig::paper().to_json()).unwrap();
        v["geometry"]["segments"][1]["length_m"] = serde_json::json!("x");
        let (key, line, reason, s) = parse_error(VehicleConfig::from_json(&v.to_string()));
        assert_eq!(key.as_deref(), Some("geometry.segments[1]"), "{s}");
        assert_eq!(line, None);
        assert!(!reason.contains("column"), "{reason}");
        v["geometry"]["segments"][1] = serde_json::json!({"kind": "cylinder", "length_m": 1.0});
        v["mass"]["ix_kg_m2"] = serde_json::json!(true);
        let (key, _, reason, _) = parse_error(VehicleConfig::from_json(&v.to_string()));
        assert_eq!(key.as_deref(), Some("mass.ix_kg_m2"));
        assert_eq!(reason, "invalid type: boolean `true`, expected f64");
    }

    #[test]
    fn a_table_is_a_name_inline_values_or_a_file() {
        let with = |table: &str| {
            PAPER_VEHICLE_TOML.replace(
                "side_force_table = \"cylinder_cs_vs_re_paper\"",
                &format!("side_force_table = {table}"),
            )
        };
        let c = VehicleConfig::from_toml(&with("{ file = \"cs.csv\", x = \"re\", y = \"cs\" }")).unwrap();
        assert_eq!(
            c.aero.side_force_table,
            TableSource::File {
                file: "cs.csv".into(),
                x: "re".into(),
                y: "cs".into()
            }
        );
        let c = VehicleConfig::from_toml(&with("{ x = [1.0, 2.0], y = [0.0, 0.5] }")).unwrap();
        assert_eq!(
            c.aero.side_force_table,
            TableSource::inline(vec![1.0, 2.0], vec![0.0, 0.5])
        );
        // an inline table keeps the source of a resolved file through JSON and TOML
        let mut c = VehicleConfig::paper();
        c.aero.side_force_table = TableSource::Inline {
            x: vec![1.0, 2.0],
            y: vec![0.0, 0.1],
            source: Some("cs.csv (columns re, cs)".into()),
        };
        assert_eq!(VehicleConfig::from_json(&c.to_json()).unwrap(), c);
        assert_eq!(VehicleConfig::from_toml(&toml::to_string(&c).unwrap()).unwrap(), c);
        let line = with("")
            .lines()
            .position(|l| l.starts_with("side_force_table"))
            .unwrap()
            + 1;
        for (table, want) in [
            (
                "{ file = \"cs.csv\", x = [1.0], y = \"cs\" }",
                "with file = \"...\", x and y name the file's columns",
            ),
            (
                "{ x = \"re\", y = \"cs\" }",
                "x and y name columns only in a table file",
            ),
            ("{ x = [1.0, 2.0] }", "a table needs both x and y"),
            (
                "{ x = [1.0, 2.0], y = [1.0, 2.0], z = 3 }",
                "unknown field `z`, expected one of `x`, `y`, `file`, `source`",
            ),
            ("3.0", "expected a built-in table name (a string), inline values"),
            (
                "{ file = \"cs.csv\", x = \"re\", y = \"cs\", source = \"s\" }",
                "source belongs to an inline table",
            ),
        ] {
            let (key, l, reason, s) = parse_error(VehicleConfig::from_toml(&with(table)));
            assert_eq!(key.as_deref(), Some("aero.side_force_table"), "{s}");
            assert_eq!(l, Some(line), "{s}");
            assert!(reason.contains(want), "{table}: {reason}");
        }
    }

    #[test]
    fn syntax_errors_have_a_line_but_no_key() {
        let t = PAPER_VEHICLE_TOML.replace("mass_kg = 915.0", "mass_kg = = 915.0");
        let (key, line, _, s) = parse_error(VehicleConfig::from_toml(&t));
        assert_eq!(key, None);
        assert!(line.is_some(), "{s}");
        let (_, line, reason, _) = parse_error(VehicleConfig::from_json("{\"name\": "));
        assert_eq!(line, None);
        assert!(reason.starts_with("EOF while parsing"), "{reason}");
    }
}
