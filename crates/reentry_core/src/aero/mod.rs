//! Aerodynamics of a cone-cylinder body over 0-180 deg and all Mach numbers
//! (docs/model.md sections 3-6):
//!
//! - [`crossflow`]: crossflow drag C_dc(M_c, Re) and the finite-length factor eta;
//! - [`static_coeffs`]: C_A, C_N, C_m, x_cp by slender-body potential + viscous crossflow (Figs. 3-6);
//! - [`pitch_damping`]: C_mq by the Eq. (2) quadrature, slender-body and Newtonian theory (Fig. 8);
//! - [`yaw_moment`]: the worst-case flat-spin yawing moment of Eq. (3);
//! - [`roll_moment`]: the rolling moment of Eq. (4)-(5);
//! - [`stations`]: the strip-integral stations of Eq. (2)-(3);
//! - [`station_tables`]: their sums over the segments away from the c.g., tabulated in Re;
//! - [`moments`]: all three moments L, M, N of Eq. (11) for one state: the one Eq. (11)
//!   assembly, used by the direct path here and by the integrator's timeline path
//!   (`dynamics::timeline`).
//!
//! Built from a [`Body`] and an [`AeroConfig`] alone (no dependency on the vehicle).
//!
//! Reference area A = pi d^2/4, reference length d; angles in radians;
//! C_m positive nose-up (increasing alpha).

pub mod coefficient_table;
pub mod crossflow;
pub mod moments;
pub mod pitch_damping;
pub mod roll_moment;
pub mod static_coeffs;
pub mod station_tables;
pub mod stations;
pub mod yaw_moment;

use crate::config::AeroConfig;
use crate::error::{CoreError, Result};
use crate::geometry::Body;
use crate::math;
use crate::tables::{IndexedTable, PeriodicTable, Table1D, UniformPeriodicTable, UniformTable};
use station_tables::StationTables;
use std::sync::OnceLock;

/// The flight condition at one instant (from the trajectory).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FlightCondition {
    /// Airspeed V, m/s.
    pub speed_m_s: f64,
    /// Dynamic pressure qbar = rho V^2 / 2, Pa.
    pub qbar_pa: f64,
    /// Mach number.
    pub mach: f64,
    /// Unit Reynolds number rho V / mu, 1/m.
    pub reynolds_per_m: f64,
}

/// Range of log10(Re) covered by the fast uniform tables.
pub const LOG10_RE_RANGE: (f64, f64) = (3.0, 9.0);
/// Points of the fast uniform tables in log10(Re): 0.002 decade spacing.
pub const LOG10_RE_POINTS: usize = 3001;
/// Gauss sub-intervals per segment of the Newtonian nose integrals (see [`pitch_damping`]).
pub const NEWTONIAN_SUBINTERVALS: usize = 32;

/// Aerodynamic model of one vehicle: tables and body constants.
#[derive(Debug, Clone)]
pub struct Aerodynamics {
    /// Reference diameter d, m.
    pub d: f64,
    /// Reference area A = pi d^2/4, m^2.
    pub area: f64,
    /// Body length l, m.
    pub length: f64,
    /// Base area A_b, m^2.
    pub base_area: f64,
    /// Planform area A_p, m^2.
    pub planform_area: f64,
    /// Planform centroid x_p, m from the nose.
    pub planform_centroid: f64,
    /// Volume, m^3.
    pub volume: f64,
    /// Subsonic crossflow finite-length factor eta(l/d).
    pub eta_subsonic: f64,
    /// Newtonian nose integrals (I0, I1, I2), see [`pitch_damping`].
    pub newtonian_integrals: [f64; 3],
    /// Base radius R_b, m.
    pub base_radius: f64,
    /// Subcritical crossflow drag C_dn(M_c), indexed (the hot loop looks it up at every stage).
    pub(crate) cdn_vs_mach: IndexedTable,
    pub(crate) cylinder_cd: Table1D,
    pub(crate) side_force: Table1D,
    pub(crate) eta_table: Table1D,
    /// C_A0(M) nose first and base first, indexed (the 6-DOF model looks them up at every
    /// Runge-Kutta stage; the same bits as the tables' binary search).
    pub(crate) ca0_nose: IndexedTable,
    pub(crate) ca0_base: IndexedTable,
    pub(crate) fairing: PeriodicTable,
    pub(crate) roll_device: Option<PeriodicTable>,
    /// C_dn(M_c) on a uniform grid ([`UniformTable::on_grid`]: every 0.01 in M_c for the
    /// built-in table, equal to `cdn_vs_mach` to rounding), for [`crate::tables::Lookup::Uniform`].
    pub(crate) cdn_fast: UniformTable,
    /// The fairing's C_l(phi_b) plus the roll device's when installed, on a uniform grid of the
    /// roll angle ([`UniformPeriodicTable::of_sum`]), for [`crate::tables::Lookup::Uniform`].
    pub(crate) roll_fast: UniformPeriodicTable,
    /// Drag-crisis factor C_d(Re)/C_d(subcritical), uniform in log10 Re.
    pub(crate) crisis_fast: UniformTable,
    /// Side-force coefficient, uniform in log10 Re.
    pub(crate) side_force_fast: UniformTable,
    /// 1 / (band width) of `crisis_fade` and `eta_fade`, and A_p / A: the divisions of a
    /// [`crate::tables::Lookup::Uniform`] stage done once.
    pub(crate) crisis_fade_inv_width: f64,
    pub(crate) eta_fade_inv_width: f64,
    pub(crate) planform_ratio: f64,
    pub(crate) side_force_fade: [f64; 2],
    pub(crate) crisis_fade: [f64; 2],
    pub(crate) eta_fade: [f64; 2],
    /// Roll damping C_lp.
    pub clp: f64,
    /// Yaw damping C_nr.
    pub cnr: f64,
    /// The body (for station quadratures).
    pub(crate) body: Body,
    /// The station sums over the varying-diameter segments, tabulated on first use.
    station_tables: OnceLock<StationTables>,
    /// The user's coefficient table (`[coefficients]`), in place of the static and (when it
    /// gives C_mq) the pitch-damping estimates; None: the estimates.
    pub table: Option<std::sync::Arc<coefficient_table::CoefficientTable>>,
}

fn check_band(field: &str, b: [f64; 2]) -> Result<[f64; 2]> {
    if b.iter().all(|v| v.is_finite() && *v >= 0.0) && b[0] <= b[1] {
        Ok(b)
    } else {
        Err(CoreError::invalid(
            field,
            format!("{b:?}"),
            "[start, end] with 0 <= start <= end (Mach)",
        ))
    }
}

impl Aerodynamics {
    /// Build the model of `body` from `cfg`.
    pub fn new(body: &Body, cfg: &AeroConfig) -> Result<Self> {
        let cdn_vs_mach = cfg.crossflow_drag_table.resolve("aero.crossflow_drag_table")?;
        let cylinder_cd = cfg.cylinder_drag_table.resolve("aero.cylinder_drag_table")?;
        let side_force = cfg.side_force_table.resolve("aero.side_force_table")?;
        let eta_table = cfg.eta_table.resolve("aero.eta_table")?;
        let ca0_nose = cfg.axial_force_nose_table.resolve("aero.axial_force_nose_table")?;
        let ca0_base = cfg.axial_force_base_table.resolve("aero.axial_force_base_table")?;
        let fairing =
            PeriodicTable::from_degrees("aero.fairing_table", &cfg.fairing_table.resolve("aero.fairing_table")?)?;
        let device = PeriodicTable::from_degrees(
            "aero.roll_device_table",
            &cfg.roll_device_table.resolve("aero.roll_device_table")?,
        )?;
        if cylinder_cd.x[0] <= 0.0 || side_force.x[0] <= 0.0 {
            return Err(CoreError::invalid(
                "aero.cylinder_drag_table/side_force_table",
                "Re <= 0",
                "Reynolds numbers > 0",
            ));
        }
        let cylinder_cd_sub = cylinder_cd.y[0];
        let crisis = Table1D::new(
            "crisis",
            cylinder_cd.x.iter().map(|r| math::log10(*r)).collect(),
            cylinder_cd.y.iter().map(|c| c / cylinder_cd_sub).collect(),
        )?;
        let cs_log = side_force.map_x("aero.side_force_table", math::log10)?;
        let (lo, hi) = LOG10_RE_RANGE;
        let d = body.reference_diameter_m;
        let eta_subsonic = eta_table.eval(body.fineness_ratio());
        let nodes = body.nodes(NEWTONIAN_SUBINTERVALS, None);
        let mut ni = [0.0; 3];
        for n in nodes.iter().filter(|n| n.delta > 0.0) {
            let (s, c) = math::sin_cos(n.delta);
            let a = n.x * c + n.r * s;
            let k = n.w * n.r * math::tan(n.delta);
            ni[0] += k * a * a;
            ni[1] += k * a * c;
            ni[2] += k * c * c;
        }
        let roll_device = if cfg.roll_device { Some(device) } else { None };
        let roll_fast = match &roll_device {
            Some(dev) => UniformPeriodicTable::of_sum(&[&fairing, dev]),
            None => UniformPeriodicTable::of_sum(&[&fairing]),
        };
        Ok(Aerodynamics {
            d,
            area: body.reference_area_m2(),
            length: body.length_m,
            base_area: body.base_area_m2(),
            planform_area: body.planform_area_m2,
            planform_centroid: body.planform_centroid_m,
            volume: body.volume_m3,
            eta_subsonic,
            newtonian_integrals: ni,
            base_radius: body.base_diameter_m / 2.0,
            crisis_fast: UniformTable::resample(&crisis, lo, hi, LOG10_RE_POINTS),
            side_force_fast: UniformTable::resample(&cs_log, lo, hi, LOG10_RE_POINTS),
            cdn_fast: UniformTable::on_grid(&cdn_vs_mach),
            cdn_vs_mach: IndexedTable::new(cdn_vs_mach),
            cylinder_cd,
            side_force,
            eta_table,
            ca0_nose: IndexedTable::new(ca0_nose),
            ca0_base: IndexedTable::new(ca0_base),
            fairing,
            roll_device,
            roll_fast,
            crisis_fade_inv_width: 1.0 / (cfg.drag_crisis_fade_mach[1] - cfg.drag_crisis_fade_mach[0]),
            eta_fade_inv_width: 1.0 / (cfg.eta_fade_mach[1] - cfg.eta_fade_mach[0]),
            planform_ratio: body.planform_area_m2 / body.reference_area_m2(),
            side_force_fade: check_band("aero.side_force_fade_mach", cfg.side_force_fade_mach)?,
            crisis_fade: check_band("aero.drag_crisis_fade_mach", cfg.drag_crisis_fade_mach)?,
            eta_fade: check_band("aero.eta_fade_mach", cfg.eta_fade_mach)?,
            clp: cfg.clp,
            cnr: cfg.cnr,
            body: body.clone(),
            station_tables: OnceLock::new(),
            table: None,
        })
    }

    /// The station sums of the varying-diameter segments tabulated in log10 Re
    /// ([`station_tables`]), built on the first call.
    pub fn station_tables(&self) -> &StationTables {
        self.station_tables.get_or_init(|| StationTables::new(self))
    }

    /// Axial c.g. station (m from the nose) at which C_m(90 deg) = 0: at
    /// alpha = 90 deg the potential term vanishes (sin 2 alpha = 0) and the
    /// crossflow term is zero when x_m = x_p, the planform centroid (Fig. 6).
    ///
    /// With a user coefficient table: where the table's C_m(90 deg) transfers to zero at the
    /// grid's lowest Mach number (the subsonic descent where the parachute deploys),
    /// x = x_ref - C_m(x_ref) d / C_N (docs/model.md section 3a).
    pub fn trim_cg_90(&self) -> f64 {
        if let Some(t) = &self.table {
            let (m, a) = (t.mach_range().0, std::f64::consts::FRAC_PI_2);
            return t.x_ref_m - t.cm(a, m, t.x_ref_m, self.d) * self.d / t.cn(a, m);
        }
        self.planform_centroid
    }

    /// C_mq of the user's table at sin(a), cos(a) and Mach (None: no table, or no cmq column).
    #[inline]
    pub fn table_pitch_damping_sc(&self, sin_a: f64, cos_a: f64, mach: f64) -> Option<f64> {
        self.table.as_ref().and_then(|t| t.cmq(math::atan2(sin_a, cos_a), mach))
    }
}
