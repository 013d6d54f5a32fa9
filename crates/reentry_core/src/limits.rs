//! One home for every default and every allowed range that the core checks and the
//! binding exports: the integration steps, the 24 dispersion parameters (in sampling
//! order: the paper's 18, then the parachute's four, then the wind's two), the entry
//! state, the atmosphere's altitude range and the fixed settings of
//! the run summary.
//!
//! A [`Limit`] is a named setting with its unit, default (if it has one) and allowed
//! range; a [`Parameter`] is a dispersion parameter in the user's unit (degrees, deg/s)
//! with its range. The vehicle file (`[initial]`, `[entry]`, `[aero]`, `[cg]`), the
//! samples, the trajectory and the binding all check against these entries, so each
//! range is written once. Messages follow [`crate::CoreError::InvalidParameter`]:
//! `invalid cs_scale: -0.31 (allowed: a finite number in [0, 10])`.

use crate::error::{CoreError, Result};

/// A named setting: its default and allowed range `[low, high]` (inclusive).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limit {
    /// Name, as the binding's keyword argument or result key.
    pub name: &'static str,
    /// Unit (`-` for none).
    pub unit: &'static str,
    /// Default value, if the setting has one.
    pub default: Option<f64>,
    /// Lowest allowed value.
    pub low: f64,
    /// Highest allowed value.
    pub high: f64,
    /// What it is and where the numbers come from.
    pub doc: &'static str,
}

/// A dispersion parameter in its user unit, with its allowed range `[low, high]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parameter {
    /// Name (the dispersion specification's key).
    pub name: &'static str,
    /// User unit (`-` for none).
    pub unit: &'static str,
    /// Lowest allowed value, in `unit`.
    pub low: f64,
    /// Highest allowed value, in `unit`.
    pub high: f64,
    /// What it is.
    pub doc: &'static str,
}

/// Relative slack of a range check on a value converted back to the user's unit
/// (radians to degrees, two c.g. components to their magnitude): the conversion may
/// move a value that sits exactly on a bound by an ulp or two, which must not make it
/// invalid.
pub const CONVERSION_SLACK: f64 = 1e-12;

/// Significant digits of a value in an error message: enough to show the user's value,
/// few enough to hide the last-bit noise of a unit conversion (4000 deg/s, not
/// 4000.0000000000005 deg/s).
pub const MESSAGE_SIGNIFICANT_DIGITS: usize = 12;

/// `value` rounded to [`MESSAGE_SIGNIFICANT_DIGITS`], as an error message shows it.
pub fn display_value(value: f64) -> String {
    if !value.is_finite() {
        return format!("{value}");
    }
    let rounded: f64 = format!("{value:.prec$e}", prec = MESSAGE_SIGNIFICANT_DIGITS - 1)
        .parse()
        .unwrap_or(value);
    format!("{rounded}")
}

/// `value` with its unit, as an error message shows it.
fn with_unit(value: f64, unit: &str) -> String {
    let v = display_value(value);
    if unit == "-" {
        v
    } else {
        format!("{v} {unit}")
    }
}

/// The allowed range in words.
fn range_words(low: f64, high: f64, unit: &str) -> String {
    if unit == "-" {
        format!("a finite number in [{low}, {high}]")
    } else {
        format!("a finite number in [{low}, {high}] {unit}")
    }
}

impl Limit {
    /// A setting with a default and a range.
    pub const fn new(
        name: &'static str,
        unit: &'static str,
        default: Option<f64>,
        low: f64,
        high: f64,
        doc: &'static str,
    ) -> Self {
        Limit {
            name,
            unit,
            default,
            low,
            high,
            doc,
        }
    }

    /// A fixed setting (not user-settable): default = low = high = `value`.
    pub const fn fixed(name: &'static str, unit: &'static str, value: f64, doc: &'static str) -> Self {
        Limit {
            name,
            unit,
            default: Some(value),
            low: value,
            high: value,
            doc,
        }
    }

    /// Whether `value` is finite and inside the range.
    pub fn contains(&self, value: f64) -> bool {
        value.is_finite() && value >= self.low && value <= self.high
    }

    /// `value` if allowed, else an error naming this setting.
    pub fn check(&self, value: f64) -> Result<f64> {
        self.check_as(self.name, value)
    }

    /// `value` if allowed, else an error naming `field`.
    pub fn check_as(&self, field: &str, value: f64) -> Result<f64> {
        if self.contains(value) {
            Ok(value)
        } else {
            Err(CoreError::invalid(
                field,
                with_unit(value, self.unit),
                range_words(self.low, self.high, self.unit),
            ))
        }
    }

    /// The allowed range in the words of the error messages (`a finite number in [0, 10]`).
    pub fn allowed(&self) -> String {
        range_words(self.low, self.high, self.unit)
    }

    /// The default value, or `value` when given; checked.
    pub fn or_default(&self, value: Option<f64>) -> Result<f64> {
        match value.or(self.default) {
            Some(v) => self.check(v),
            None => Err(CoreError::invalid(
                self.name,
                "none",
                "a value (this setting has no default)",
            )),
        }
    }
}

impl Parameter {
    /// Whether `value` (in the parameter's unit) is finite and inside the range, up to
    /// [`CONVERSION_SLACK`].
    pub fn contains(&self, value: f64) -> bool {
        let lo = self.low - CONVERSION_SLACK * self.low.abs();
        let hi = self.high + CONVERSION_SLACK * self.high.abs();
        value.is_finite() && value >= lo && value <= hi
    }

    /// `value` (in the parameter's unit) if allowed, else an error naming the parameter.
    pub fn check(&self, value: f64) -> Result<f64> {
        self.check_as(self.name, value)
    }

    /// The allowed range in the words of the error messages (`a finite number in [0, 10]`).
    pub fn allowed(&self) -> String {
        range_words(self.low, self.high, self.unit)
    }

    /// `value` if allowed, else an error naming `field` (e.g. a vehicle file key).
    pub fn check_as(&self, field: &str, value: f64) -> Result<f64> {
        if self.contains(value) {
            Ok(value)
        } else {
            Err(CoreError::invalid(
                field,
                with_unit(value, self.unit),
                range_words(self.low, self.high, self.unit),
            ))
        }
    }
}

// ---------------------------------------------------------------------------------------
// Integration steps and run settings

/// Default attitude RK4 step, s: the convergence study in `docs/convergence.md`
/// (against both steps / 4, the deployment rates within 0.01 deg/s over 500 dispersed
/// samples of the paper vehicle). 0.1 s passes that test for seed 12 but not for seed 2
/// (the paper vehicle's own step is 0.08 s, its `[integration]`), nor on the second
/// worked vehicle (examples/slim_payload: 4 of 200 samples end in a spurious Euler
/// singularity, the median flat-spin rate moves by 0.7 deg/s), so the default stays
/// 0.1.0's 0.05 s and the speed comes from the entry schedule and the cheaper steps.
pub const DEFAULT_DT_S: f64 = 0.05;
/// Attitude RK4 step.
pub const DT_S: Limit = Limit::new(
    "dt_s",
    "s",
    Some(DEFAULT_DT_S),
    1e-5,
    1.0,
    "attitude RK4 step; the default is converged (docs/convergence.md: halving it changes the deployment rates by < 0.01 deg/s)",
);

/// Default point-mass trajectory step, s: qbar varies on a scale of seconds; the
/// convergence test `trajectory_step_converges` shows this step is well converged.
pub const DEFAULT_TRAJECTORY_DT_S: f64 = 0.2;
/// Point-mass trajectory RK4 step.
pub const TRAJECTORY_DT_S: Limit = Limit::new(
    "trajectory_dt_s",
    "s",
    Some(DEFAULT_TRAJECTORY_DT_S),
    1e-4,
    5.0,
    "point-mass trajectory RK4 step; qbar varies on a scale of seconds (test trajectory_step_converges)",
);

/// Default history decimation: every step.
pub const DEFAULT_HISTORY_EVERY: usize = 1;
/// History decimation of the samples that record one.
pub const HISTORY_EVERY: Limit = Limit::new(
    "history_every",
    "steps",
    Some(DEFAULT_HISTORY_EVERY as f64),
    1.0,
    f64::INFINITY,
    "record a sample's history every this many attitude steps (an integer >= 1); the first and last states are always recorded",
);

/// |theta| at which a sample stops as having reached the Euler singularity of the
/// 3-2-1 angles (alpha within 0.5 deg of 0 or 180 deg), deg.
pub const EULER_LIMIT_DEG: f64 = 89.5;
/// [`EULER_LIMIT_DEG`] in radians.
pub const EULER_LIMIT_RAD: f64 = EULER_LIMIT_DEG * std::f64::consts::PI / 180.0;
/// The pitch Euler angle range of the attitude run.
pub const EULER_LIMIT: Limit = Limit::new(
    "euler_limit_deg",
    "deg",
    None,
    -EULER_LIMIT_DEG,
    EULER_LIMIT_DEG,
    "(fixed) range of theta = alpha - 90 deg in the attitude run; a sample reaching its edge stops with status euler_singularity",
);

/// Fraction of the peak dynamic pressure that bounds the "maximum dynamic pressure
/// window" used for the peak roll rate there.
pub const MAXQ_WINDOW_FRACTION: f64 = 0.8;
/// Fraction of the peak dynamic pressure that marks "re-entry has started", after
/// which the peak pitch deviation |alpha - 90 deg| is taken.
pub const REENTRY_QBAR_FRACTION: f64 = 0.1;
/// A sample's trajectory stops at its first node this far below the parachute switch
/// altitude, m (the switch reads the standard pressure, which no dispersion changes, so
/// deployment always happens above this stop, and the node interval around it, the last
/// that any output interpolates in, is always integrated; 100 m is 0.7 s of the paper's
/// descent there: 3 nodes).
pub const TRAJECTORY_STOP_MARGIN_M: f64 = 100.0;
/// Relative slack of the triangle inequality of the principal moments of inertia
/// (a + b >= c): a thin disk or rod sits exactly on it, which the eigenvalue
/// computation may miss by rounding.
pub const INERTIA_TRIANGLE_SLACK: f64 = 1e-12;
/// Longest simulated flight after entry, s (guards a skip-out or a bad input).
pub const MAX_FLIGHT_TIME_S: f64 = 3600.0;

/// Fraction of a sample's peak dynamic pressure below which (before the peak is first
/// approached) the attitude run is in its near-vacuum entry phase. Below it the moments
/// are under 5 % of their peak and the motion is nearly torque-free coning (0.2 rad/s at
/// the paper's spin), which the longer step integrates to the accuracy of the rest: in the
/// convergence study (docs/convergence.md, 500 samples against both steps / 4) entry
/// phases up to 20 % stay within the scatter of the uniform step; 5 % keeps a margin.
pub const ENTRY_PHASE_QBAR_FRACTION: f64 = 0.05;

/// The attitude step of the entry phase, in units of `dt_s`: 2 (0.1 s at the default
/// step; a long step still divides the trajectory's 0.2 s node spacing, so no step
/// straddles a node of the interpolated flight condition; 4 at a 0.1 s base step
/// already moves a deployment rate by 0.03 deg/s, docs/convergence.md).
pub const ENTRY_STEP_MULTIPLIER: u64 = 2;

/// Fraction of a sample's peak dynamic pressure below which, once past the peak, the
/// attitude run is in its descent: from there a vehicle whose `[integration]` names a
/// `descent_long_step_below_r_dps` takes [`DESCENT_STEP_MULTIPLIER`] x dt steps while its
/// yaw rate is below that rate (docs/convergence.md, "Long steps in the slow descent").
/// Around the peak the pitch motion is at its stiffest and most of a sample's step error
/// is made there (the paper vehicle's fastest flat spin: 0.45 deg/s in q at dt 0.08 s, damped
/// to 5e-3 deg/s by deployment); past 50 % of the peak the long steps already cost that
/// sample 2e-3 deg/s more.
pub const DESCENT_QBAR_FRACTION: f64 = 0.2;

/// The descent's long step, in units of `dt_s`.
pub const DESCENT_STEP_MULTIPLIER: u64 = 2;

/// The yaw rate below which the descent takes long steps (a vehicle's `[integration]`).
pub const DESCENT_LONG_STEP_BELOW_R_DPS: Limit = Limit::new(
    "descent_long_step_below_r_dps",
    "deg/s",
    None,
    0.0,
    10_000.0,
    "yaw rate |r| below which the attitude run takes steps of 2 x dt_s in the descent (past the peak, once qbar is below 20 % of it); choose it by a step study (docs/convergence.md)",
);

// ---------------------------------------------------------------------------------------
// Atmosphere and entry state

/// Lowest valid geometric altitude, m. USSA-1976 (NASA-TM-X-74335) tabulates
/// its atmosphere from Z = -5 km by extending the first layer's lapse rate
/// below sea level; the formulas here do the same.
pub const MIN_ALTITUDE_M: f64 = -5_000.0;
/// Highest valid geometric altitude, m: top of the embedded upper table. Above
/// 150 km the standard adds atomic hydrogen and drops the flux terms; the
/// entry interface of a re-entry (400 kft = 121.92 km) is well inside.
pub const MAX_ALTITUDE_M: f64 = 150_000.0;
/// Geometric altitude range of the atmosphere model.
pub const ALTITUDE_M: Limit = Limit::new(
    "altitude_m",
    "m",
    None,
    MIN_ALTITUDE_M,
    MAX_ALTITUDE_M,
    "geometric altitude range of the USSA-1976 model (NASA-TM-X-74335 tables start at -5 km)",
);
/// Altitude of the entry interface (vehicle file `entry.altitude_m`).
pub const ENTRY_ALTITUDE_M: Limit = Limit::new(
    "entry_altitude_m",
    "m",
    None,
    10_000.0,
    MAX_ALTITUDE_M,
    "geometric altitude of the entry interface, up to the top of the atmosphere model",
);
/// Speed at the entry interface (vehicle file `entry.speed_m_s`).
pub const ENTRY_SPEED_M_S: Limit = Limit::new(
    "entry_speed_m_s",
    "m/s",
    None,
    1.0,
    12_000.0,
    "speed at the entry interface (below escape speed with margin)",
);

// ---------------------------------------------------------------------------------------
// Deployment (vehicle file `[deployment]`; docs/model.md section 2a)

/// Threshold altitude of the triggers "pressure_altitude" (default: the paper's 15 kft =
/// [`crate::constants::DEPLOYMENT_ALTITUDE_M`]) and "altitude": from the ground (the
/// trajectory's end) to the top of the atmosphere model.
pub const TRIGGER_ALTITUDE_M: Limit = Limit::new(
    "deployment_altitude_m",
    "m",
    Some(crate::constants::DEPLOYMENT_ALTITUDE_M),
    0.0,
    MAX_ALTITUDE_M,
    "deployment trigger altitude (pressure_altitude: the switch fires at the standard pressure there; altitude: the geometric altitude)",
);
/// Time after the entry interface of the trigger "time": within the longest simulated flight.
pub const TRIGGER_TIME_AFTER_ENTRY_S: Limit = Limit::new(
    "deployment_time_after_entry_s",
    "s",
    None,
    0.0,
    MAX_FLIGHT_TIME_S,
    "deployment trigger time after the entry interface (entry.time_s)",
);
/// Mach number of the trigger "mach" (fires below it on the descent after the maximum).
pub const TRIGGER_MACH: Limit = Limit::new(
    "deployment_mach",
    "-",
    None,
    0.01,
    30.0,
    "deployment trigger Mach number (fires when the Mach number falls below it after having been above it)",
);
/// Dynamic pressure of the trigger "dynamic_pressure" (fires below it on the descent after the maximum).
pub const TRIGGER_QBAR_PA: Limit = Limit::new(
    "deployment_qbar_pa",
    "Pa",
    None,
    1.0,
    1.0e6,
    "deployment trigger dynamic pressure (fires when qbar falls below it after having been above it)",
);
/// Longest delay from the trigger to line stretch, s (a mortar or a pilot chute takes
/// about 0.1-2 s; a minute leaves room for a drogue phase flown under the same equations).
pub const MAX_DEPLOYMENT_DELAY_S: f64 = 60.0;
/// Delay from the trigger to line stretch.
pub const DEPLOYMENT_DELAY_S: Limit = Limit::new(
    "deployment_delay_s",
    "s",
    Some(0.0),
    0.0,
    MAX_DEPLOYMENT_DELAY_S,
    "delay from the deployment trigger to line stretch, flown under the same equations of motion",
);

/// The named settings exported to Python (`_core.limits()`).
pub const LIMITS: [Limit; 22] = [
    DT_S,
    TRAJECTORY_DT_S,
    DESCENT_LONG_STEP_BELOW_R_DPS,
    HISTORY_EVERY,
    EULER_LIMIT,
    Limit::fixed("maxq_window_fraction", "-", MAXQ_WINDOW_FRACTION, "(fixed) the max-q window is where qbar >= this fraction of its peak (peak |p| there)"),
    Limit::fixed("reentry_qbar_fraction", "-", REENTRY_QBAR_FRACTION, "(fixed) re-entry starts when qbar first reaches this fraction of its peak (peak |alpha - 90 deg| after it)"),
    Limit::fixed("trajectory_stop_margin_m", "m", TRAJECTORY_STOP_MARGIN_M, "(fixed) a sample's trajectory stops this far below the parachute switch altitude"),
    Limit::fixed("max_flight_time_s", "s", MAX_FLIGHT_TIME_S, "(fixed) longest simulated flight after entry"),
    Limit::fixed(
        "entry_phase_qbar_fraction",
        "-",
        ENTRY_PHASE_QBAR_FRACTION,
        "(fixed, scheduled scheme) the attitude step is entry_step_multiplier x dt_s until qbar first reaches this fraction of its peak",
    ),
    Limit::fixed("entry_step_multiplier", "-", ENTRY_STEP_MULTIPLIER as f64, "(fixed, scheduled scheme) the entry phase's attitude step in units of dt_s"),
    Limit::fixed(
        "descent_qbar_fraction",
        "-",
        DESCENT_QBAR_FRACTION,
        "(fixed, scheduled scheme) the descent starts when qbar, past its peak, falls below this fraction of it",
    ),
    Limit::fixed("descent_step_multiplier", "-", DESCENT_STEP_MULTIPLIER as f64, "(fixed, scheduled scheme) the descent's long attitude step in units of dt_s"),
    ALTITUDE_M,
    ENTRY_ALTITUDE_M,
    ENTRY_SPEED_M_S,
    PARACHUTE_D0_M,
    TRIGGER_ALTITUDE_M,
    TRIGGER_TIME_AFTER_ENTRY_S,
    TRIGGER_MACH,
    TRIGGER_QBAR_PA,
    DEPLOYMENT_DELAY_S,
];

// ---------------------------------------------------------------------------------------
// The dispersion parameters, in sampling order (do not reorder: the Python sampler
// draws them in this order, which its reproducibility contract fixes).

/// Radial c.g. offset magnitude.
pub const CG_OFFSET_M: Parameter = Parameter {
    name: "cg_offset_m",
    unit: "m",
    low: 0.0,
    high: 0.25,
    doc: "radial c.g. offset magnitude",
};
/// Direction of the c.g. offset.
pub const CG_OFFSET_ANGLE_DEG: Parameter = Parameter {
    name: "cg_offset_angle_deg",
    unit: "deg",
    low: -360.0,
    high: 360.0,
    doc: "direction of the c.g. offset, from body z toward y (xi + phi_b of Eq. 5)",
};
/// Axial c.g. shift.
pub const CG_DX_M: Parameter = Parameter {
    name: "cg_dx_m",
    unit: "m",
    low: -0.5,
    high: 0.5,
    doc: "axial c.g. shift from the trim position (positive aft)",
};
/// Roll damping.
pub const CLP: Parameter = Parameter {
    name: "clp",
    unit: "-",
    low: -100.0,
    high: 0.0,
    doc: "roll damping C_lp",
};
/// Yaw damping.
pub const CNR: Parameter = Parameter {
    name: "cnr",
    unit: "-",
    low: -100.0,
    high: 0.0,
    doc: "yaw damping C_nr",
};
/// Separation side (the sample also requires one of -1, 0, +1).
pub const SEPARATION_SIDE: Parameter = Parameter {
    name: "separation_side",
    unit: "-",
    low: -1.0,
    high: 1.0,
    doc: "side of the one-sided separation: +1, -1 or 0",
};
/// Scale on C_s.
pub const CS_SCALE: Parameter = Parameter {
    name: "cs_scale",
    unit: "-",
    low: 0.0,
    high: 10.0,
    doc: "scale on the side-force coefficient C_s(Re)",
};
/// Initial pitch Euler angle.
pub const THETA0_DEG: Parameter = Parameter {
    name: "theta0_deg",
    unit: "deg",
    low: -89.0,
    high: 89.0,
    doc: "initial pitch Euler angle (alpha - 90 deg)",
};
/// Initial yaw Euler angle.
pub const PSI0_DEG: Parameter = Parameter {
    name: "psi0_deg",
    unit: "deg",
    low: -360.0,
    high: 360.0,
    doc: "initial yaw Euler angle",
};
/// Initial roll Euler angle.
pub const PHI0_DEG: Parameter = Parameter {
    name: "phi0_deg",
    unit: "deg",
    low: -360.0,
    high: 360.0,
    doc: "initial roll Euler angle of the aeroballistic axes",
};
/// Initial body roll angle.
pub const PHIB0_DEG: Parameter = Parameter {
    name: "phib0_deg",
    unit: "deg",
    low: -720.0,
    high: 720.0,
    doc: "initial body roll angle",
};
/// Initial spin rate.
pub const P0_DPS: Parameter = Parameter {
    name: "p0_dps",
    unit: "deg/s",
    low: -3600.0,
    high: 3600.0,
    doc: "initial spin rate p",
};
/// Initial pitch rate.
pub const Q0_DPS: Parameter = Parameter {
    name: "q0_dps",
    unit: "deg/s",
    low: -3600.0,
    high: 3600.0,
    doc: "initial pitch rate q",
};
/// Initial yaw rate.
pub const R0_DPS: Parameter = Parameter {
    name: "r0_dps",
    unit: "deg/s",
    low: -3600.0,
    high: 3600.0,
    doc: "initial yaw rate r",
};
/// Scale on the mass.
pub const MASS_SCALE: Parameter = Parameter {
    name: "mass_scale",
    unit: "-",
    low: 0.5,
    high: 2.0,
    doc: "scale on the mass (trajectory)",
};
/// Scale on the drag coefficient.
pub const DRAG_SCALE: Parameter = Parameter {
    name: "drag_scale",
    unit: "-",
    low: 0.2,
    high: 5.0,
    doc: "scale on the drag coefficient (trajectory)",
};
/// Scale on the atmospheric density.
pub const DENSITY_SCALE: Parameter = Parameter {
    name: "density_scale",
    unit: "-",
    low: 0.2,
    high: 5.0,
    doc: "scale on the atmospheric density",
};
/// Entry flight-path angle.
pub const FLIGHT_PATH_DEG: Parameter = Parameter {
    name: "flight_path_deg",
    unit: "deg",
    low: -90.0,
    high: -0.1,
    doc: "entry flight-path angle at the entry interface",
};

// The parachute's parameters (vehicle file `[parachute]`), appended after the 18 above
// so that every earlier parameter keeps its random draws. They apply only to a vehicle
// with a `[parachute]` section; the Python layer computes the handbook opening-load
// estimates from them (`python/reentry_mc/parachute.py`, docs/parachute.md).

/// Drag area of the fully open parachute.
pub const PARACHUTE_CDS_M2: Parameter = Parameter {
    name: "parachute_cds_m2",
    unit: "m^2",
    low: 1e-3,
    high: 1e4,
    doc: "drag area C_D S of the fully open parachute (vehicle file parachute.cds_m2)",
};
/// Opening-force coefficient at infinite mass.
pub const PARACHUTE_CX: Parameter = Parameter {
    name: "parachute_cx",
    unit: "-",
    low: 0.5,
    high: 3.0,
    doc: "opening-force coefficient C_x at infinite mass (Knacke Table 5-1: about 1.05 to 1.8 by canopy type)",
};
/// Force-reduction factor.
pub const PARACHUTE_X1: Parameter = Parameter {
    name: "parachute_x1",
    unit: "-",
    low: 0.01,
    high: 1.0,
    doc:
        "opening-force reduction factor X_1 of the finite payload mass (Knacke: from the mass ratio; 1 = infinite mass)",
};
/// Canopy fill constant.
pub const PARACHUTE_FILL_CONSTANT: Parameter = Parameter {
    name: "parachute_fill_constant",
    unit: "-",
    low: 0.1,
    high: 100.0,
    doc: "canopy fill constant n of the fill time t_f = n D_0 / V (Knacke)",
};
/// The parachute's dispersion parameters, in sampling order (the last entries of
/// [`PARAMETERS`]).
pub const PARACHUTE_PARAMETERS: [Parameter; 4] =
    [PARACHUTE_CDS_M2, PARACHUTE_CX, PARACHUTE_X1, PARACHUTE_FILL_CONSTANT];

/// Nominal diameter D_0 of the parachute (vehicle file `parachute.d0_m`): the length of
/// the fill time t_f = n D_0 / V. Not dispersed (a geometry, not a handbook factor).
pub const PARACHUTE_D0_M: Limit = Limit::new(
    "parachute_d0_m",
    "m",
    None,
    0.01,
    200.0,
    "nominal diameter D_0 of the parachute canopy (fill time t_f = n D_0 / V)",
);

/// Scale on the wind profile (6-DOF model only).
pub const WIND_SCALE: Parameter = Parameter {
    name: "wind_scale",
    unit: "-",
    low: 0.0,
    high: 10.0,
    doc: "scale on the wind profile's speeds (6-DOF model only; the 7-state model has no wind)",
};
/// Rotation of the wind profile (6-DOF model only).
pub const WIND_DIRECTION_DEG: Parameter = Parameter {
    name: "wind_direction_deg",
    unit: "deg",
    low: -360.0,
    high: 360.0,
    doc: "rotation of the wind profile's vectors about the local vertical, clockwise seen from above (north toward east); 6-DOF model only",
};

/// The dispersion parameters, in sampling order (appended parameters keep every earlier
/// parameter's random draws: the parachute's after the paper's 18, the wind's after those).
pub const PARAMETERS: [Parameter; 24] = [
    CG_OFFSET_M,
    CG_OFFSET_ANGLE_DEG,
    CG_DX_M,
    CLP,
    CNR,
    SEPARATION_SIDE,
    CS_SCALE,
    THETA0_DEG,
    PSI0_DEG,
    PHI0_DEG,
    PHIB0_DEG,
    P0_DPS,
    Q0_DPS,
    R0_DPS,
    MASS_SCALE,
    DRAG_SCALE,
    DENSITY_SCALE,
    FLIGHT_PATH_DEG,
    PARACHUTE_CDS_M2,
    PARACHUTE_CX,
    PARACHUTE_X1,
    PARACHUTE_FILL_CONSTANT,
    WIND_SCALE,
    WIND_DIRECTION_DEG,
];

/// The nominal separation side: +1, the paper's worst case of a one-sided separation.
pub const NOMINAL_SEPARATION_SIDE: f64 = 1.0;

/// The allowed separation sides: +1, -1 (one-sided separation) or 0 (symmetric flow).
pub const SEPARATION_SIDES: [f64; 3] = [-1.0, 0.0, 1.0];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parameter_names_are_unique_and_in_sampling_order() {
        let names: Vec<&str> = PARAMETERS.iter().map(|p| p.name).collect();
        assert_eq!(names[0], "cg_offset_m");
        assert_eq!(names[17], "flight_path_deg");
        assert_eq!(&names[22..], ["wind_scale", "wind_direction_deg"]);
        let mut u = names.clone();
        u.sort();
        u.dedup();
        assert_eq!(u.len(), 24);
        assert!(PARAMETERS.iter().all(|p| p.low <= p.high));
    }

    #[test]
    fn parachute_parameters_come_after_the_papers_so_earlier_draws_stay() {
        assert_eq!(&PARAMETERS[18..22], &PARACHUTE_PARAMETERS[..]);
        assert!(PARACHUTE_PARAMETERS.iter().all(|p| p.name.starts_with("parachute_")));
        assert!(PARACHUTE_X1.check(1.0).is_ok() && PARACHUTE_X1.check(1.01).is_err());
    }

    #[test]
    fn messages_name_the_field_and_the_range() {
        assert_eq!(
            CS_SCALE.check(-0.31).unwrap_err().to_string(),
            "invalid cs_scale: -0.31 (allowed: a finite number in [0, 10])"
        );
        assert_eq!(
            DT_S.check(0.0).unwrap_err().to_string(),
            "invalid dt_s: 0 s (allowed: a finite number in [0.00001, 1] s)"
        );
        assert!(THETA0_DEG.check(89.0).is_ok() && THETA0_DEG.check(89.001).is_err());
        assert!(DT_S.check(f64::NAN).is_err());
        assert_eq!(DT_S.or_default(None).unwrap(), DEFAULT_DT_S);
    }

    #[test]
    fn euler_limit_in_radians_is_the_historical_value() {
        assert_eq!(EULER_LIMIT_RAD, 89.5 * std::f64::consts::PI / 180.0);
    }
}
