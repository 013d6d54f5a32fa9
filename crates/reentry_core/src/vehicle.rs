//! The vehicle: a validated [`VehicleConfig`] with its derived data (body integrals,
//! aerodynamic tables, trim c.g.; docs/model.md sections 1 and 3).
//!
//! [`Vehicle::new`] checks every value of the configuration: mass properties
//! (positive, the triangle inequalities of the principal moments), the c.g. inside the body, and the entry state, nominal
//! attitude, damping derivatives and c.g. offset inside the ranges of the dispersion
//! parameters ([`crate::limits`]: `initial.p_dps` against `p0_dps`, `initial.theta_deg`
//! against `theta0_deg`, `entry.flight_path_deg` against `flight_path_deg`, ...,
//! `parachute.cx` against `parachute_cx`), so that the vehicle's nominal case is a
//! valid sample. Every refusal names the field
//! and the allowed range.

use crate::aero::Aerodynamics;
use crate::config::VehicleConfig;
use crate::deployment::Deployment;
use crate::error::{check_finite, check_positive, check_range, CoreError, Result};
use crate::geometry::Body;
use crate::limits;
use crate::scheme::Scheme;

/// Refuse moments of inertia that no mass distribution inside the body can have
/// (`check` warns of merely unusual ones). About the body axis, every mass element lies
/// within the largest radius R = d/2: Ix <= m R^2 (all the mass on the outer skin). About
/// a transverse axis through the c.g. at x_cg of a body of length l, the axial spread of a
/// mass on [0, l] with mean x_cg is at most x_cg (l - x_cg) (the Bhatia-Davis inequality
/// for the variance of a bounded variable), and the radial part at most R^2:
/// Iy <= m (x_cg (l - x_cg) + R^2), the same for Iz.
fn check_inertia_fits_body(m: &crate::config::MassConfig, body: &Body, x_cg_m: f64) -> Result<()> {
    let r = body.reference_diameter_m / 2.0;
    let l = body.length_m;
    let ix_max = m.mass_kg * r * r;
    if m.ix_kg_m2 > ix_max {
        return Err(CoreError::invalid(
            "mass.ix_kg_m2",
            format!("{} kg m^2", m.ix_kg_m2),
            format!(
                "at most m (d/2)^2 = {} kg m^2 for this body (mass {} kg, largest diameter d = {} m): even the \
                 whole mass on the outer skin has no more; check the value and its unit",
                limits::display_value(ix_max),
                m.mass_kg,
                limits::display_value(body.reference_diameter_m)
            ),
        ));
    }
    let iy_max = m.mass_kg * (x_cg_m * (l - x_cg_m) + r * r);
    for (key, i) in [("mass.iy_kg_m2", m.iy_kg_m2), ("mass.iz_kg_m2", m.iz())] {
        if i > iy_max {
            return Err(CoreError::invalid(
                key,
                format!("{i} kg m^2"),
                format!(
                    "at most m (x_cg (l - x_cg) + (d/2)^2) = {} kg m^2 for this body (mass {} kg, length l = {} m, \
                     x_cg = {} m, d = {} m): no mass inside it has more about its c.g.; check the value and its unit",
                    limits::display_value(iy_max),
                    m.mass_kg,
                    limits::display_value(l),
                    limits::display_value(x_cg_m),
                    limits::display_value(body.reference_diameter_m)
                ),
            ));
        }
    }
    Ok(())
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
    /// The deployment trigger and the delay to line stretch (`[deployment]`, or the paper's).
    pub deployment: Deployment,
}

impl Vehicle {
    /// Validate `config` and build the vehicle.
    pub fn new(config: VehicleConfig) -> Result<Self> {
        let m = &config.mass;
        check_positive("mass.mass_kg", m.mass_kg)?;
        check_positive("mass.ix_kg_m2", m.ix_kg_m2)?;
        check_positive("mass.iy_kg_m2", m.iy_kg_m2)?;
        if let Some(iz) = m.iz_kg_m2 {
            check_positive("mass.iz_kg_m2", iz)?;
        }
        for (k, x) in [
            ("mass.ixy_kg_m2", m.ixy_kg_m2),
            ("mass.ixz_kg_m2", m.ixz_kg_m2),
            ("mass.iyz_kg_m2", m.iyz_kg_m2),
        ] {
            if let Some(x) = x {
                check_finite(k, x)?;
            }
        }
        // Triangle inequality of the diagonal inertias: Ix <= Iy + Iz (with Iy = Iz: Ix <= 2 Iy).
        let iz = m.iz();
        if m.ix_kg_m2 > m.iy_kg_m2 + iz {
            return Err(CoreError::invalid(
                "mass.ix_kg_m2",
                m.ix_kg_m2,
                format!("Ix <= Iy + Iz = {} for a physical body", m.iy_kg_m2 + iz),
            ));
        }
        if m.iy_kg_m2 > m.ix_kg_m2 + iz {
            return Err(CoreError::invalid(
                "mass.iy_kg_m2",
                m.iy_kg_m2,
                format!("Iy <= Ix + Iz = {} for a physical body", m.ix_kg_m2 + iz),
            ));
        }
        if iz > m.ix_kg_m2 + m.iy_kg_m2 {
            return Err(CoreError::invalid(
                "mass.iz_kg_m2",
                iz,
                format!("Iz <= Ix + Iy = {} for a physical body", m.ix_kg_m2 + m.iy_kg_m2),
            ));
        }
        // With products of inertia: the principal moments must be positive and obey the
        // same triangle inequalities (a physical mass distribution).
        if !m.is_axisymmetric() {
            let principal = m.principal_moments();
            let [a, b, c] = principal;
            let ok = a > 0.0 && a + b >= c * (1.0 - limits::INERTIA_TRIANGLE_SLACK); // sorted: a <= b <= c
            if !ok {
                return Err(CoreError::invalid(
                    "mass.ixy_kg_m2/ixz_kg_m2/iyz_kg_m2",
                    format!("principal moments {a:.6}, {b:.6}, {c:.6} kg m^2"),
                    "a tensor whose principal moments are positive and satisfy the triangle inequalities (each <= the sum of the other two)",
                ));
            }
        }
        let body = Body::new(&config.geometry.segments)?;
        let mut aero = Aerodynamics::new(&body, &config.aero)?;
        if let Some(c) = &config.coefficients {
            aero.table = Some(std::sync::Arc::new(
                crate::aero::coefficient_table::CoefficientTable::new(c)?,
            ));
        }
        let x_cg_trim_m = aero.trim_cg_90();
        let x_cg_m = match config.cg.x_m {
            None => x_cg_trim_m,
            Some(x) => check_range("cg.x_m", x, 0.0, body.length_m)?,
        };
        check_inertia_fits_body(m, &body, x_cg_m)?;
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
        limits::CG_OFFSET_M.check_as("cg.dy_m/cg.dz_m", offset)?;
        let e = &config.entry;
        match config.trajectory.as_ref().and_then(|t| t.columns.as_ref()) {
            // a file trajectory: the entry is its first row (whose values the file's checks cover)
            Some(c) => {
                if let Some(why) = crate::trajectory_file::entry_mismatch(e, c) {
                    return Err(CoreError::invalid(
                        "entry",
                        why,
                        "the [trajectory] file's first row (leave [entry] out with a trajectory file)",
                    ));
                }
            }
            None => {
                if e.is_unset() && config.trajectory.is_none() {
                    return Err(CoreError::invalid(
                        "entry",
                        "missing",
                        "an [entry] section (required without a [trajectory] file)",
                    ));
                }
                if config.trajectory.is_none() {
                    limits::ENTRY_ALTITUDE_M.check_as("entry.altitude_m", e.altitude_m)?;
                    limits::ENTRY_SPEED_M_S.check_as("entry.speed_m_s", e.speed_m_s)?;
                    limits::FLIGHT_PATH_DEG.check_as("entry.flight_path_deg", e.flight_path_deg)?;
                    check_finite("entry.time_s", e.time_s)?;
                }
            }
        }
        let i = &config.initial;
        limits::P0_DPS.check_as("initial.p_dps", i.p_dps)?;
        limits::Q0_DPS.check_as("initial.q_dps", i.q_dps)?;
        limits::R0_DPS.check_as("initial.r_dps", i.r_dps)?;
        limits::THETA0_DEG.check_as("initial.theta_deg", i.theta_deg)?;
        limits::PHI0_DEG.check_as("initial.phi_deg", i.phi_deg)?;
        limits::PSI0_DEG.check_as("initial.psi_deg", i.psi_deg)?;
        limits::PHIB0_DEG.check_as("initial.phib_deg", i.phib_deg)?;
        limits::CLP.check_as("aero.clp", config.aero.clp)?;
        limits::CNR.check_as("aero.cnr", config.aero.cnr)?;
        if let Some(c) = &config.parachute {
            limits::PARACHUTE_CDS_M2.check_as("parachute.cds_m2", c.cds_m2)?;
            limits::PARACHUTE_D0_M.check_as("parachute.d0_m", c.d0_m)?;
            limits::PARACHUTE_CX.check_as("parachute.cx", c.cx)?;
            limits::PARACHUTE_X1.check_as("parachute.x1", c.x1)?;
            limits::PARACHUTE_FILL_CONSTANT.check_as("parachute.fill_constant", c.fill_constant)?;
        }
        if let Some(i) = &config.integration {
            if let Some(dt) = i.dt_s {
                limits::DT_S.check_as("integration.dt_s", dt)?;
            }
            if let Some(dt) = i.trajectory_dt_s {
                limits::TRAJECTORY_DT_S.check_as("integration.trajectory_dt_s", dt)?;
            }
            if let Some(r) = i.descent_long_step_below_r_dps {
                limits::DESCENT_LONG_STEP_BELOW_R_DPS.check_as("integration.descent_long_step_below_r_dps", r)?;
            }
        }
        let deployment = Deployment::from_config(&config)?;
        if let Some(t) = &config.trajectory {
            t.check()?;
        }
        Ok(Vehicle {
            config,
            body,
            aero,
            x_cg_m,
            x_cg_trim_m,
            deployment,
        })
    }

    /// The reconstructed paper vehicle.
    pub fn paper() -> Self {
        Vehicle::new(VehicleConfig::paper()).expect("the built-in paper vehicle is valid")
    }

    /// The steps `(dt_s, trajectory_dt_s)` this vehicle runs with under `scheme` when the
    /// caller gives none: under the scheduled scheme its `[integration]` section's, each
    /// defaulting to [`limits::DEFAULT_DT_S`] / [`limits::DEFAULT_TRAJECTORY_DT_S`]; under the
    /// legacy scheme always those defaults (reentry-mc 0.1.0's).
    pub fn default_steps(&self, scheme: Scheme) -> (f64, f64) {
        let own = match (scheme, &self.config.integration) {
            (Scheme::Scheduled, Some(i)) => (i.dt_s, i.trajectory_dt_s),
            _ => (None, None),
        };
        (
            own.0.unwrap_or(limits::DEFAULT_DT_S),
            own.1.unwrap_or(limits::DEFAULT_TRAJECTORY_DT_S),
        )
    }

    /// The yaw rate below which this vehicle's descent takes long steps under `scheme`,
    /// rad/s (its `[integration]` `descent_long_step_below_r_dps`; the scheduled scheme only).
    pub fn descent_long_step_below_r_rad_s(&self, scheme: Scheme) -> Option<f64> {
        match (scheme, &self.config.integration) {
            (Scheme::Scheduled, Some(i)) => i.descent_long_step_below_r_dps.map(f64::to_radians),
            _ => None,
        }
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
    use crate::config::{ParachuteConfig, TableSource, PAPER_VEHICLE_TOML};
    use crate::geometry::SegmentConfig;

    #[test]
    fn paper_vehicle_builds_and_trims_at_planform_centroid() {
        let v = Vehicle::paper();
        assert!((v.x_cg_m - v.body.planform_centroid_m).abs() < 1e-9);
        assert_eq!(v.config.mass.mass_kg, 915.0);
        assert!(PAPER_VEHICLE_TOML.contains("[initial]"));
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
        refused(|c| c.mass.iz_kg_m2 = Some(-1.0), "mass.iz_kg_m2");
        refused(
            |c| c.mass.iz_kg_m2 = Some(2000.0),
            "invalid mass.iz_kg_m2: 2000 (allowed: Iz <= Ix + Iy = 983 for a physical body)",
        );
        refused(|c| c.mass.ixy_kg_m2 = Some(f64::NAN), "mass.ixy_kg_m2");
        // Ix = 115, Iy = Iz = 868 with Iyz = 800: principal 68, 115, 1668 -> 68 + 115 < 1668
        refused(|c| c.mass.iyz_kg_m2 = Some(800.0), "principal moments");
        refused(|c| c.cg.x_m = Some(10.0), "cg.x_m");
        refused(|c| c.cg.dz_m = 0.6, "cg.dy_m/cg.dz_m");
        refused(
            |c| c.cg.dz_m = 0.3,
            "invalid cg.dy_m/cg.dz_m: 0.3 m (allowed: a finite number in [0, 0.25] m)",
        );
        refused(|c| c.cg.dy_m = f64::NAN, "cg.dy_m");
        refused(
            |c| c.geometry.segments[1] = SegmentConfig::Cylinder { length_m: 0.0 },
            "geometry.segments[1].length_m",
        );
        refused(|c| c.entry.flight_path_deg = 10.0, "entry.flight_path_deg");
        refused(|c| c.entry.altitude_m = 5000.0, "entry.altitude_m");
        refused(|c| c.initial.theta_deg = 95.0, "initial.theta_deg");
        refused(
            |c| c.initial.p_dps = 4000.0,
            "invalid initial.p_dps: 4000 deg/s (allowed: a finite number in [-3600, 3600] deg/s)",
        );
        refused(|c| c.aero.clp = f64::INFINITY, "aero.clp");
        refused(|c| c.aero.cnr = 1.0, "aero.cnr");
        refused(
            |c| c.aero.side_force_table = TableSource::Builtin("nope".into()),
            "nope",
        );
        let chute = || ParachuteConfig {
            cds_m2: 3.0,
            d0_m: 2.5,
            cx: 1.05,
            x1: 1.0,
            fill_constant: 14.0,
        };
        refused(
            |c| c.parachute = Some(ParachuteConfig { cds_m2: 0.0, ..chute() }),
            "invalid parachute.cds_m2: 0 m^2 (allowed: a finite number in [0.001, 10000] m^2)",
        );
        refused(
            |c| c.parachute = Some(ParachuteConfig { d0_m: -1.0, ..chute() }),
            "parachute.d0_m",
        );
        refused(
            |c| {
                c.parachute = Some(ParachuteConfig {
                    cx: f64::NAN,
                    ..chute()
                })
            },
            "parachute.cx",
        );
        refused(
            |c| c.parachute = Some(ParachuteConfig { x1: 1.5, ..chute() }),
            "invalid parachute.x1: 1.5 (allowed: a finite number in [0.01, 1])",
        );
        refused(
            |c| {
                c.parachute = Some(ParachuteConfig {
                    fill_constant: 0.0,
                    ..chute()
                })
            },
            "parachute.fill_constant",
        );
        let mut c = VehicleConfig::paper();
        c.parachute = Some(chute());
        assert!(Vehicle::new(c).is_ok());
    }
}
