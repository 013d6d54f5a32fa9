//! The Monte Carlo batch runner: samples in, one outcome per sample out, in
//! parallel with rayon (one sample: docs/model.md sections 2 and 7). Each sample's outcome depends only on its own inputs, so
//! the results are identical for any number of threads and any chunking.
//! A failed sample keeps its place with a status that says why, and a sentence
//! (`status_detail`): for an invalid sample, the first failing check of
//! [`Sample::validate`], naming the sample column in user terms and its range.
//!
//! The inputs and outputs are also reachable by name: [`Sample::COLUMNS`] (the
//! per-sample input columns, SI and radians) and [`OUTPUT_COLUMNS`] are the name ->
//! field tables the binding uses, so nothing above the core depends on a position.

use crate::aero::moments::SampleAero;
use crate::atmosphere::Evaluation;
use crate::columns::{rows_from_columns, Column, OutputColumn};
use crate::dynamics::six_dof::{simulate_six_dof, MomentAxes, SixDofInputs, SixDofOptions};
use crate::dynamics::{
    simulate, simulate_marked, simulate_pair, DescentSteps, History, SimulationInputs, SimulationOptions,
    SimulationResult, Status,
};
use crate::error::{CoreError, Result};
use crate::limits;
use crate::math;
use crate::scheme::Scheme;
use crate::shared_trajectories::SharedTrajectories;
use crate::tables::Lookup;
use crate::trajectory::{Trajectory, TrajectoryParams};
use crate::trajectory_resample::vehicle_trajectory;
use crate::trig::Trig;
use crate::vehicle::Vehicle;
use crate::wind::{SampleWind, WindProfile};
use rayon::prelude::*;
use std::borrow::Cow;

/// The dispersed inputs of one sample (absolute values, SI, radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Axial c.g. shift from the vehicle's c.g., m (positive aft).
    pub cg_dx_m: f64,
    /// The sample's aerodynamic parameters (c.g. offsets, damping, separation side, C_s scale).
    pub aero: SampleAero,
    /// Initial [p, q, r, phi, theta, psi, phi_b], rad/s and rad.
    pub initial: [f64; 7],
    /// Scale on the mass (trajectory).
    pub mass_scale: f64,
    /// Scale on the drag coefficient (trajectory).
    pub drag_scale: f64,
    /// Scale on the atmospheric density (trajectory and moments).
    pub density_scale: f64,
    /// Entry flight-path angle, rad.
    pub flight_path_rad: f64,
    /// Scale on the wind profile (6-DOF model; the 7-state model has no wind).
    pub wind_scale: f64,
    /// Rotation of the wind profile, rad, clockwise from north (6-DOF model).
    pub wind_direction_rad: f64,
}

fn aero_get<const K: usize>(s: &Sample) -> f64 {
    (SampleAero::COLUMNS[K].get)(&s.aero)
}
fn aero_set<const K: usize>(s: &mut Sample, x: f64) {
    (SampleAero::COLUMNS[K].set)(&mut s.aero, x)
}
/// The sample column of the K-th [`SampleAero`] column.
const fn aero_column<const K: usize>() -> Column<Sample> {
    Column {
        name: SampleAero::COLUMNS[K].name,
        get: aero_get::<K>,
        set: aero_set::<K>,
    }
}
fn initial_get<const K: usize>(s: &Sample) -> f64 {
    s.initial[K]
}
fn initial_set<const K: usize>(s: &mut Sample, x: f64) {
    s.initial[K] = x
}
/// The sample column `name` of the K-th initial state.
const fn initial_column<const K: usize>(name: &'static str) -> Column<Sample> {
    Column {
        name,
        get: initial_get::<K>,
        set: initial_set::<K>,
    }
}

impl Sample {
    /// The per-sample input columns (SI, radians), by name, in this order.
    pub const COLUMNS: [Column<Sample>; 20] = [
        Column {
            name: "cg_dx_m",
            get: |s| s.cg_dx_m,
            set: |s, x| s.cg_dx_m = x,
        },
        aero_column::<0>(),
        aero_column::<1>(),
        aero_column::<2>(),
        aero_column::<3>(),
        aero_column::<4>(),
        aero_column::<5>(),
        initial_column::<0>("p0_rad_s"),
        initial_column::<1>("q0_rad_s"),
        initial_column::<2>("r0_rad_s"),
        initial_column::<3>("phi0_rad"),
        initial_column::<4>("theta0_rad"),
        initial_column::<5>("psi0_rad"),
        initial_column::<6>("phib0_rad"),
        Column {
            name: "mass_scale",
            get: |s| s.mass_scale,
            set: |s, x| s.mass_scale = x,
        },
        Column {
            name: "drag_scale",
            get: |s| s.drag_scale,
            set: |s, x| s.drag_scale = x,
        },
        Column {
            name: "density_scale",
            get: |s| s.density_scale,
            set: |s, x| s.density_scale = x,
        },
        Column {
            name: "flight_path_rad",
            get: |s| s.flight_path_rad,
            set: |s, x| s.flight_path_rad = x,
        },
        Column {
            name: "wind_scale",
            get: |s| s.wind_scale,
            set: |s, x| s.wind_scale = x,
        },
        Column {
            name: "wind_direction_rad",
            get: |s| s.wind_direction_rad,
            set: |s, x| s.wind_direction_rad = x,
        },
    ];

    /// The vehicle's nominal case as a sample.
    pub fn nominal(v: &Vehicle) -> Self {
        let s = SimulationInputs::nominal(v);
        Sample {
            cg_dx_m: 0.0,
            aero: s.aero,
            initial: s.initial,
            mass_scale: 1.0,
            drag_scale: 1.0,
            density_scale: 1.0,
            flight_path_rad: v.config.entry.flight_path_deg.to_radians(),
            wind_scale: 1.0,
            wind_direction_rad: 0.0,
        }
    }

    /// Samples from name-keyed columns of equal length (every name of
    /// [`Sample::COLUMNS`], once, and no other); errors name the column.
    pub fn from_columns(columns: &[(&str, &[f64])]) -> Result<Vec<Sample>> {
        let nan = Sample {
            cg_dx_m: f64::NAN,
            aero: SampleAero {
                cg_dy_m: f64::NAN,
                cg_dz_m: f64::NAN,
                clp: f64::NAN,
                cnr: f64::NAN,
                separation_side: f64::NAN,
                cs_scale: f64::NAN,
            },
            initial: [f64::NAN; 7],
            mass_scale: f64::NAN,
            drag_scale: f64::NAN,
            density_scale: f64::NAN,
            flight_path_rad: f64::NAN,
            wind_scale: f64::NAN,
            wind_direction_rad: f64::NAN,
        };
        rows_from_columns(&Self::COLUMNS, nan, columns)
    }

    /// Check the sample against the dispersion parameters' ranges ([`limits::PARAMETERS`],
    /// compared in their user units: the c.g. offset magnitude hypot(cg_dy_m, cg_dz_m),
    /// degrees, deg/s), in sampling order (the separation side must be one of -1, 0, +1;
    /// the c.g. offset angle is unrestricted); then the c.g. inside the vehicle's body
    /// (axially, and radially within the local radius) and |theta0| below the Euler
    /// limit. The first failing check wins; its error names the parameter and the
    /// allowed range.
    pub fn validate(&self, v: &Vehicle) -> Result<()> {
        use limits::*;
        let a = &self.aero;
        let offset = math::hypot(a.cg_dy_m, a.cg_dz_m);
        CG_OFFSET_M.check(offset)?;
        CG_DX_M.check(self.cg_dx_m)?;
        CLP.check(a.clp)?;
        CNR.check(a.cnr)?;
        if !SEPARATION_SIDES.contains(&a.separation_side) {
            return Err(CoreError::invalid(
                SEPARATION_SIDE.name,
                a.separation_side,
                "one of -1, 0, +1",
            ));
        }
        CS_SCALE.check(a.cs_scale)?;
        let [p, q, r, phi, theta, psi, phib] = self.initial;
        THETA0_DEG.check(theta.to_degrees())?;
        PSI0_DEG.check(psi.to_degrees())?;
        PHI0_DEG.check(phi.to_degrees())?;
        PHIB0_DEG.check(phib.to_degrees())?;
        P0_DPS.check(p.to_degrees())?;
        Q0_DPS.check(q.to_degrees())?;
        R0_DPS.check(r.to_degrees())?;
        MASS_SCALE.check(self.mass_scale)?;
        DRAG_SCALE.check(self.drag_scale)?;
        DENSITY_SCALE.check(self.density_scale)?;
        FLIGHT_PATH_DEG.check(self.flight_path_rad.to_degrees())?;
        WIND_SCALE.check(self.wind_scale)?;
        WIND_DIRECTION_DEG.check(self.wind_direction_rad.to_degrees())?;
        let x_cg = v.x_cg_m + self.cg_dx_m;
        let length = v.body.length_m;
        if !(x_cg > 0.0 && x_cg < length) {
            return Err(CoreError::invalid(
                CG_DX_M.name,
                format!("{} m", self.cg_dx_m),
                format!("a c.g. inside the body: x_cg = {x_cg} m must lie in (0, {length}) m"),
            ));
        }
        let r_local = v.body.local_diameter(x_cg) / 2.0;
        if offset >= r_local {
            return Err(CoreError::invalid(
                CG_OFFSET_M.name,
                format!("{offset} m"),
                format!("less than the local body radius {r_local} m at x_cg = {x_cg} m"),
            ));
        }
        if theta.abs() >= EULER_LIMIT_RAD {
            return Err(CoreError::invalid(
                THETA0_DEG.name,
                format!("{} deg", theta.to_degrees()),
                format!("|theta0| below the Euler limit {EULER_LIMIT_DEG} deg"),
            ));
        }
        Ok(())
    }

    /// The trajectory inputs of the sample, integrated with step `opts.trajectory_dt_s`.
    pub fn trajectory_params(&self, v: &Vehicle, opts: &BatchOptions) -> TrajectoryParams {
        let mut p = TrajectoryParams::nominal(v);
        p.mass_scale = self.mass_scale;
        p.drag_scale = self.drag_scale;
        p.density_scale = self.density_scale;
        p.entry_flight_path_rad = self.flight_path_rad;
        p.dt_s = opts.trajectory_dt_s;
        p.atmosphere = opts.atmosphere;
        p.trig = opts.trajectory_trig;
        p.lookup = opts.trajectory_lookup;
        // the attitude run ends at the trigger (the pressure switch by default): no need to fly the
        // trajectory further down (module `deployment`)
        p.stop_altitude_m = v.deployment.trajectory_stop_altitude_m();
        p
    }

    /// The attitude run's inputs of the sample.
    pub fn simulation_inputs(&self, v: &Vehicle) -> SimulationInputs {
        SimulationInputs {
            aero: self.aero,
            x_cg_m: v.x_cg_m + self.cg_dx_m,
            initial: self.initial,
        }
    }
}

/// Options of a batch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatchOptions {
    /// Attitude simulation options (the history decimation applies to samples with `history` set).
    pub simulation: SimulationOptions,
    /// Trajectory step, s.
    pub trajectory_dt_s: f64,
    /// How the trajectory evaluates the atmosphere.
    pub atmosphere: Evaluation,
    /// How the trajectory evaluates sin and cos.
    pub trajectory_trig: Trig,
    /// How the trajectory looks up the drag's tables.
    pub trajectory_lookup: Lookup,
}

impl Default for BatchOptions {
    fn default() -> Self {
        BatchOptions::for_scheme(Scheme::default())
    }
}

impl BatchOptions {
    /// The default options of `scheme` (its step layout, the default steps, no history).
    pub fn for_scheme(scheme: Scheme) -> Self {
        BatchOptions {
            simulation: SimulationOptions::for_scheme(scheme),
            trajectory_dt_s: limits::DEFAULT_TRAJECTORY_DT_S,
            atmosphere: scheme.atmosphere(),
            trajectory_trig: scheme.trig(),
            trajectory_lookup: scheme.lookup(),
        }
    }

    /// Options of `scheme` for vehicle `v` from the optional steps (None: the vehicle's,
    /// [`Vehicle::default_steps`]) and the history decimation (>= 1), all checked.
    pub fn new(
        v: &Vehicle,
        scheme: Scheme,
        dt_s: Option<f64>,
        trajectory_dt_s: Option<f64>,
        history_every: usize,
    ) -> Result<Self> {
        let mut o = BatchOptions::for_scheme(scheme);
        let (dt, tdt) = v.default_steps(scheme);
        o.simulation.dt_s = limits::DT_S.check(dt_s.unwrap_or(dt))?;
        o.trajectory_dt_s = limits::TRAJECTORY_DT_S.check(trajectory_dt_s.unwrap_or(tdt))?;
        o.simulation.descent = v
            .descent_long_step_below_r_rad_s(scheme)
            .map(|below_r_rad_s| DescentSteps { below_r_rad_s });
        if (history_every as f64) < limits::HISTORY_EVERY.low {
            return Err(CoreError::invalid(
                limits::HISTORY_EVERY.name,
                history_every,
                "an integer >= 1",
            ));
        }
        o.simulation.history_every = history_every;
        Ok(o)
    }

    /// Check the steps against their limits.
    pub fn validate(&self) -> Result<()> {
        limits::DT_S.check(self.simulation.dt_s)?;
        limits::TRAJECTORY_DT_S.check(self.trajectory_dt_s)?;
        Ok(())
    }
}

/// Everything a sample returns.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The attitude simulation's result (status and its detail, final state, summary, history).
    pub sim: SimulationResult,
    /// Altitude at the end (deployment), m.
    pub altitude_deploy_m: f64,
    /// Speed at the end, m/s.
    pub speed_deploy_m_s: f64,
    /// Mach at the end.
    pub mach_deploy: f64,
    /// Dynamic pressure at the end, Pa.
    pub qbar_deploy_pa: f64,
    /// Time of maximum dynamic pressure, s.
    pub t_maxq_s: f64,
    /// Maximum dynamic pressure, Pa.
    pub qbar_max_pa: f64,
    /// Time the flight became subsonic, s.
    pub t_subsonic_s: f64,
    /// Altitude (m), speed (m/s), Mach number and dynamic pressure (Pa) at line stretch
    /// (the deployment's without a delay).
    pub line_stretch: [f64; 4],
}

/// The float output columns of a batch, by name (the state at the end is NaN for a
/// failed sample; `steps` as a float).
pub const OUTPUT_COLUMNS: [OutputColumn<Outcome>; 32] = [
    OutputColumn {
        name: "t_end_s",
        get: |o| o.sim.t_end_s,
    },
    OutputColumn {
        name: "p_deploy_rad_s",
        get: |o| o.sim.y_end[0],
    },
    OutputColumn {
        name: "q_deploy_rad_s",
        get: |o| o.sim.y_end[1],
    },
    OutputColumn {
        name: "r_deploy_rad_s",
        get: |o| o.sim.y_end[2],
    },
    OutputColumn {
        name: "phi_deploy_rad",
        get: |o| o.sim.y_end[3],
    },
    OutputColumn {
        name: "theta_deploy_rad",
        get: |o| o.sim.y_end[4],
    },
    OutputColumn {
        name: "psi_deploy_rad",
        get: |o| o.sim.y_end[5],
    },
    OutputColumn {
        name: "phib_deploy_rad",
        get: |o| o.sim.y_end[6],
    },
    OutputColumn {
        name: "altitude_deploy_m",
        get: |o| o.altitude_deploy_m,
    },
    OutputColumn {
        name: "speed_deploy_m_s",
        get: |o| o.speed_deploy_m_s,
    },
    OutputColumn {
        name: "mach_deploy",
        get: |o| o.mach_deploy,
    },
    OutputColumn {
        name: "qbar_deploy_pa",
        get: |o| o.qbar_deploy_pa,
    },
    OutputColumn {
        name: "t_spin_stop_s",
        get: |o| o.sim.t_spin_stop_s,
    },
    OutputColumn {
        name: "p_peak_maxq_rad_s",
        get: |o| o.sim.p_peak_maxq_rad_s,
    },
    OutputColumn {
        name: "r_peak_rad_s",
        get: |o| o.sim.r_peak_rad_s,
    },
    OutputColumn {
        name: "alpha_dev_peak_rad",
        get: |o| o.sim.alpha_dev_peak_rad,
    },
    OutputColumn {
        name: "t_maxq_s",
        get: |o| o.t_maxq_s,
    },
    OutputColumn {
        name: "qbar_max_pa",
        get: |o| o.qbar_max_pa,
    },
    OutputColumn {
        name: "t_subsonic_s",
        get: |o| o.t_subsonic_s,
    },
    OutputColumn {
        name: "steps",
        get: |o| o.sim.steps as f64,
    },
    OutputColumn {
        name: "t_line_stretch_s",
        get: |o| o.sim.t_line_stretch_s,
    },
    OutputColumn {
        name: "p_line_stretch_rad_s",
        get: |o| o.sim.y_line_stretch[0],
    },
    OutputColumn {
        name: "q_line_stretch_rad_s",
        get: |o| o.sim.y_line_stretch[1],
    },
    OutputColumn {
        name: "r_line_stretch_rad_s",
        get: |o| o.sim.y_line_stretch[2],
    },
    OutputColumn {
        name: "phi_line_stretch_rad",
        get: |o| o.sim.y_line_stretch[3],
    },
    OutputColumn {
        name: "theta_line_stretch_rad",
        get: |o| o.sim.y_line_stretch[4],
    },
    OutputColumn {
        name: "psi_line_stretch_rad",
        get: |o| o.sim.y_line_stretch[5],
    },
    OutputColumn {
        name: "phib_line_stretch_rad",
        get: |o| o.sim.y_line_stretch[6],
    },
    OutputColumn {
        name: "altitude_line_stretch_m",
        get: |o| o.line_stretch[0],
    },
    OutputColumn {
        name: "speed_line_stretch_m_s",
        get: |o| o.line_stretch[1],
    },
    OutputColumn {
        name: "mach_line_stretch",
        get: |o| o.line_stretch[2],
    },
    OutputColumn {
        name: "qbar_line_stretch_pa",
        get: |o| o.line_stretch[3],
    },
];

fn failed(status: Status, t: f64, detail: String) -> Outcome {
    Outcome {
        sim: SimulationResult {
            status,
            status_detail: detail,
            t_end_s: t,
            y_end: [f64::NAN; 7],
            t_spin_stop_s: f64::NAN,
            p_peak_maxq_rad_s: f64::NAN,
            r_peak_rad_s: f64::NAN,
            alpha_dev_peak_rad: f64::NAN,
            steps: 0,
            history: History::default(),
            t_line_stretch_s: t,
            y_line_stretch: [f64::NAN; 7],
        },
        altitude_deploy_m: f64::NAN,
        speed_deploy_m_s: f64::NAN,
        mach_deploy: f64::NAN,
        qbar_deploy_pa: f64::NAN,
        t_maxq_s: f64::NAN,
        qbar_max_pa: f64::NAN,
        t_subsonic_s: f64::NAN,
        line_stretch: [f64::NAN; 4],
    }
}

/// With a user coefficient table whose `mach_outside` is "error": why the flight on `traj`
/// leaves the table's Mach grid before it ends (at the deployment, plus the delay to line
/// stretch; or `opts.t_stop_s`), or None (docs/model.md section 3a).
fn table_mach_error(v: &Vehicle, traj: &Trajectory, opts: &SimulationOptions) -> Option<String> {
    let t = v.aero.table.as_ref()?;
    let t_end = opts
        .t_stop_s
        .or_else(|| {
            crate::dynamics::trigger::deployment_time(&v.deployment.trigger, traj).map(|t| t + v.deployment.delay_s)
        })
        .unwrap_or(traj.t_end());
    // the nodes that bracket the flight up to t_end
    let last = traj
        .t
        .iter()
        .position(|&tk| tk >= t_end)
        .unwrap_or(traj.len().saturating_sub(1));
    (0..=last).find_map(|k| t.mach_error(traj.mach[k], traj.t[k]))
}

/// The sample's trajectory: `shared`'s of the sample's own inputs (`params`) if it holds one, else
/// the vehicle's trajectory for `params` (integrated, or resampled from its file).
fn sample_trajectory<'a>(
    v: &Vehicle,
    shared: Option<&'a SharedTrajectories>,
    params: &TrajectoryParams,
) -> Result<Cow<'a, Trajectory>> {
    match shared_for(shared, params) {
        Some(t) => Ok(Cow::Borrowed(t)),
        None => vehicle_trajectory(v, params).map(Cow::Owned),
    }
}

/// `shared`'s trajectory flown with the sample's own inputs (`params`).
fn shared_for<'a>(shared: Option<&'a SharedTrajectories>, params: &TrajectoryParams) -> Option<&'a Trajectory> {
    shared.and_then(|s| s.get(params))
}

/// Run one sample, on `shared`'s trajectory of its inputs if it holds one.
pub fn run_sample(
    v: &Vehicle,
    shared: Option<&SharedTrajectories>,
    s: &Sample,
    opts: &BatchOptions,
    history: bool,
) -> Outcome {
    run_prepared(v, prepare(v, shared, s, opts, history))
}

/// Two samples' [`run_sample`], their point-mass trajectories and attitude runs interleaved
/// ([`Trajectory::integrate_pair`], [`simulate_pair`]): the same outcomes, bit for bit.
pub fn run_sample_pair(
    v: &Vehicle,
    shared: Option<&SharedTrajectories>,
    s: [&Sample; 2],
    opts: &BatchOptions,
    history: [bool; 2],
) -> [Outcome; 2] {
    match prepare_pair(v, shared, s, opts, history) {
        [Ok((ta, oa, ia)), Ok((tb, ob, ib))] => {
            let [sa, sb] = simulate_pair(v, [&ta, &tb], [&ia, &ib], [&oa, &ob]);
            [outcome(&ta, sa), outcome(&tb, sb)]
        }
        [a, b] => [a, b].map(|p| run_prepared(v, p)),
    }
}

/// Two samples' [`prepare`]: their trajectories integrated as a pair when both are the
/// point-mass integration of their own inputs ([`Trajectory::integrate_pair`]; the same
/// trajectories as one by one), else each as [`prepare`] has it.
fn prepare_pair<'a>(
    v: &Vehicle,
    shared: Option<&'a SharedTrajectories>,
    s: [&Sample; 2],
    opts: &BatchOptions,
    history: [bool; 2],
) -> [Prepared<'a>; 2] {
    // what `sample_trajectory` integrates: not the shared trajectory, and no trajectory file
    // (`vehicle_trajectory` resamples the file's)
    let integrates = |p: &TrajectoryParams| shared_for(shared, p).is_none() && v.config.trajectory.is_none();
    match [checked_params(v, s[0], opts), checked_params(v, s[1], opts)] {
        [Ok(pa), Ok(pb)] if integrates(&pa) && integrates(&pb) => {
            let [ta, tb] = Trajectory::integrate_pair(v, [&pa, &pb]);
            [
                prepare_on(v, ta.map(Cow::Owned), s[0], opts, history[0]),
                prepare_on(v, tb.map(Cow::Owned), s[1], opts, history[1]),
            ]
        }
        [a, b] => {
            let on = |p: std::result::Result<TrajectoryParams, Box<Outcome>>, k: usize| {
                p.and_then(|p| prepare_on(v, sample_trajectory(v, shared, &p), s[k], opts, history[k]))
            };
            [on(a, 0), on(b, 1)]
        }
    }
}

/// What a sample's attitude run needs (see [`prepare`]).
type Prepared<'a> = std::result::Result<(Cow<'a, Trajectory>, SimulationOptions, SimulationInputs), Box<Outcome>>;

/// The outcome of one prepared sample, flown alone (or its failure).
fn run_prepared(v: &Vehicle, p: Prepared) -> Outcome {
    match p {
        Ok((traj, sopts, inputs)) => {
            let sim = simulate(v, &traj, &inputs, &sopts);
            outcome(&traj, sim)
        }
        Err(failed) => *failed,
    }
}

/// What a sample's attitude run needs: its trajectory, options and inputs, or the outcome
/// of a sample that cannot run (boxed: the rare case).
fn prepare<'a>(
    v: &Vehicle,
    shared: Option<&'a SharedTrajectories>,
    s: &Sample,
    opts: &BatchOptions,
    history: bool,
) -> Prepared<'a> {
    let params = checked_params(v, s, opts)?;
    prepare_on(v, sample_trajectory(v, shared, &params), s, opts, history)
}

/// The parameters of a valid sample's trajectory, or the outcome of an invalid sample.
fn checked_params(v: &Vehicle, s: &Sample, opts: &BatchOptions) -> std::result::Result<TrajectoryParams, Box<Outcome>> {
    if let Err(e) = opts.validate().and_then(|_| s.validate(v)) {
        return Err(Box::new(failed(
            Status::InvalidInput,
            v.config.entry.time_s,
            e.to_string(),
        )));
    }
    Ok(s.trajectory_params(v, opts))
}

/// [`prepare`] of a valid sample once its trajectory is there (or why it is not).
fn prepare_on<'a>(
    v: &Vehicle,
    traj: Result<Cow<'a, Trajectory>>,
    s: &Sample,
    opts: &BatchOptions,
    history: bool,
) -> Prepared<'a> {
    let t_entry = v.config.entry.time_s;
    let traj = match traj {
        Ok(t) => t,
        Err(e) => return Err(Box::new(failed(Status::InvalidInput, t_entry, e.to_string()))),
    };
    let mut sopts = opts.simulation;
    if !history {
        sopts.history_every = 0;
    }
    if let Some(why) = table_mach_error(v, &traj, &sopts) {
        return Err(Box::new(failed(Status::InvalidInput, t_entry, why)));
    }
    Ok((traj, sopts, s.simulation_inputs(v)))
}

/// The outcome of the attitude run `sim` on `traj`: the flight condition at deployment and
/// at line stretch, the trajectory's landmarks; a failed run's states NaN.
fn outcome(traj: &Trajectory, sim: SimulationResult) -> Outcome {
    let ok = sim.status == Status::Ok;
    let at = |c: &[f64]| {
        if ok && !traj.is_empty() {
            traj.interpolate(c, sim.t_end_s)
        } else {
            f64::NAN
        }
    };
    let at_ls = |c: &[f64]| {
        if ok && !traj.is_empty() {
            traj.interpolate(c, sim.t_line_stretch_s)
        } else {
            f64::NAN
        }
    };
    let imax = traj.max_qbar_index();
    let mut out = Outcome {
        altitude_deploy_m: at(&traj.altitude_m),
        speed_deploy_m_s: at(&traj.speed_m_s),
        mach_deploy: at(&traj.mach),
        qbar_deploy_pa: at(&traj.qbar_pa),
        t_maxq_s: traj.t.get(imax).copied().unwrap_or(f64::NAN),
        qbar_max_pa: traj.qbar_pa.get(imax).copied().unwrap_or(f64::NAN),
        t_subsonic_s: traj.time_subsonic().unwrap_or(f64::NAN),
        line_stretch: [
            at_ls(&traj.altitude_m),
            at_ls(&traj.speed_m_s),
            at_ls(&traj.mach),
            at_ls(&traj.qbar_pa),
        ],
        sim,
    };
    if !ok {
        out.sim.y_end = [f64::NAN; 7];
        out.sim.y_line_stretch = [f64::NAN; 7];
    }
    out
}

/// Run `samples` in parallel on the current rayon pool; `history[i]` asks for
/// sample i's history. The output has one outcome per sample, in order. Samples 2k and
/// 2k + 1 run as a pair ([`run_sample_pair`]; the same outcomes as one by one, bit for bit,
/// so the grouping by sample index is only a matter of speed). A trajectory that several
/// samples fly (equal trajectory inputs: a Sobol' design's rows of attitude parameters) is
/// integrated once for them ([`SharedTrajectories::of_repeated`]; the same outcomes again).
pub fn run_batch(v: &Vehicle, samples: &[Sample], history: &[bool], opts: &BatchOptions) -> Vec<Outcome> {
    let params: Vec<Option<TrajectoryParams>> = samples.iter().map(|s| checked_params(v, s, opts).ok()).collect();
    run_batch_on(v, samples, history, opts, &SharedTrajectories::of_repeated(v, &params))
}

/// [`run_batch`] with the trajectories of `shared` (each sample's own one where it holds none).
fn run_batch_on(
    v: &Vehicle,
    samples: &[Sample],
    history: &[bool],
    opts: &BatchOptions,
    shared: &SharedTrajectories,
) -> Vec<Outcome> {
    let shared_ref = (!shared.is_empty()).then_some(shared);
    let wants = |i: usize| history.get(i).copied().unwrap_or(false);
    let pairs: Vec<Vec<Outcome>> = samples
        .par_chunks(2)
        .enumerate()
        .map(|(k, c)| match c {
            [a, b] => run_sample_pair(v, shared_ref, [a, b], opts, [wants(2 * k), wants(2 * k + 1)]).into(),
            _ => c
                .iter()
                .map(|s| run_sample(v, shared_ref, s, opts, wants(2 * k)))
                .collect(),
        })
        .collect();
    pairs.into_iter().flatten().collect()
}

/// One vehicle's batch in [`run_batches`]: its samples, the history mask (as
/// [`run_batch`]'s) and its options.
#[derive(Debug, Clone, Copy)]
pub struct BatchItem<'a> {
    /// The vehicle.
    pub vehicle: &'a Vehicle,
    /// Its samples.
    pub samples: &'a [Sample],
    /// `history[i]` asks for sample i's history (shorter: false for the rest).
    pub history: &'a [bool],
    /// Its options.
    pub opts: &'a BatchOptions,
}

/// What [`run_batches`] gives back.
#[derive(Debug, Clone)]
pub struct Batches {
    /// One outcome per sample of each item, in the items' order.
    pub outcomes: Vec<Vec<Outcome>>,
    /// The trajectories computed (integrated, or resampled from a file) for all the items
    /// together: with sharing, fewer than their valid samples.
    pub trajectories: usize,
}

/// Samples per sharing span of [`run_batches`]: the trajectories of one span of sample
/// indices are held at a time (about 30 kB each on the paper vehicle).
pub const SHARING_SPAN: usize = 1024;

/// Several vehicles' [`run_batch`] (7-state model), the trajectories shared between
/// vehicles that fly the same one ([`crate::shared_trajectories::same_trajectory`]: those
/// that differ only in what the attitude motion alone reads, the points of a study over
/// the roll device, C_lp, the c.g., the side force or the initial attitude): a trajectory
/// that samples of several such vehicles fly (equal [`TrajectoryParams`], common random
/// numbers giving sample i the same trajectory inputs at every point) is integrated once,
/// span by span of [`SHARING_SPAN`] sample indices. Each outcome is bit for bit that of
/// [`run_batch`] on its own vehicle.
pub fn run_batches(items: &[BatchItem]) -> Batches {
    run_batches_in_spans(items, SHARING_SPAN)
}

/// [`run_batches`] in spans of `span` sample indices.
fn run_batches_in_spans(items: &[BatchItem], span_len: usize) -> Batches {
    // the classes of vehicles that fly the same trajectories, each led by its first
    let mut classes: Vec<Vec<usize>> = Vec::new();
    for (i, it) in items.iter().enumerate() {
        match classes
            .iter_mut()
            .find(|c| crate::shared_trajectories::same_trajectory(items[c[0]].vehicle, it.vehicle))
        {
            Some(c) => c.push(i),
            None => classes.push(vec![i]),
        }
    }
    let mut outcomes: Vec<Vec<Outcome>> = items.iter().map(|it| Vec::with_capacity(it.samples.len())).collect();
    let mut trajectories = 0;
    for class in &classes {
        let lead = items[class[0]].vehicle;
        let longest = class.iter().map(|&i| items[i].samples.len()).max().unwrap_or(0);
        for a in (0..longest).step_by(span_len.max(1)) {
            let span = |n: usize| a.min(n)..(a + span_len.max(1)).min(n);
            let params: Vec<Option<TrajectoryParams>> = class
                .iter()
                .flat_map(|&i| {
                    let it = &items[i];
                    it.samples[span(it.samples.len())]
                        .iter()
                        .map(move |s| checked_params(it.vehicle, s, it.opts).ok())
                })
                .collect();
            let shared = SharedTrajectories::of_repeated(lead, &params);
            trajectories += shared.len() + params.iter().flatten().filter(|p| shared.get(p).is_none()).count();
            for &i in class {
                let it = &items[i];
                let history = &it.history[span(it.history.len())];
                let out = run_batch_on(
                    it.vehicle,
                    &it.samples[span(it.samples.len())],
                    history,
                    it.opts,
                    &shared,
                );
                outcomes[i].extend(out);
            }
        }
    }
    Batches { outcomes, trajectories }
}

/// Wall time of the stages of a batch run on the calling thread, s (for benchmarks).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StageTimes {
    /// Validation and the trajectory integrations.
    pub trajectory_s: f64,
    /// The timelines (stations, per-node coefficients).
    pub timeline_s: f64,
    /// The attitude integrations and the outcomes.
    pub integration_s: f64,
    /// Samples that ran (valid ones).
    pub samples: usize,
}

/// Run `samples` one after the other on this thread, as [`run_sample`] does (without the
/// shared nominal trajectory), and time each stage: a benchmark's split of the time per
/// sample ([`StageTimes`]). Invalid samples are skipped.
pub fn time_stages(v: &Vehicle, samples: &[Sample], opts: &BatchOptions) -> StageTimes {
    use std::time::Instant;
    let mut t = StageTimes::default();
    let mut sopts = opts.simulation;
    sopts.history_every = 0;
    for s in samples {
        let t0 = Instant::now();
        if opts.validate().and_then(|_| s.validate(v)).is_err() {
            continue;
        }
        let Ok(traj) = vehicle_trajectory(v, &s.trajectory_params(v, opts)) else {
            continue;
        };
        let t1 = Instant::now();
        let mut t2 = t1;
        let sim = simulate_marked(v, &traj, &s.simulation_inputs(v), &sopts, &mut || t2 = Instant::now());
        std::hint::black_box(&sim);
        let t3 = Instant::now();
        t.trajectory_s += (t1 - t0).as_secs_f64();
        t.timeline_s += (t2 - t1).as_secs_f64();
        t.integration_s += (t3 - t2).as_secs_f64();
        t.samples += 1;
    }
    t
}

// ---------------------------------------------------------------------------------------
// The model of a run: the paper's 7-state model (the default) or the coupled
// 6-DOF model (`dynamics::six_dof`), with the wind profile the 6-DOF model flies through.

/// The equations of motion of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Model {
    /// The paper's 7-state aeroballistic model (Eq. 6-11) on the point-mass trajectory.
    #[default]
    SevenState,
    /// The coupled quaternion 6-DOF model.
    SixDof,
    /// Verification (step 2 of `docs/six_dof.md`): the 6-DOF attitude equations with the
    /// velocity direction held fixed and the sample's point-mass flight condition, moments
    /// in the plane of alpha (`paper_axes` false) or in the paper's frame (true).
    SixDofFixed {
        /// Moments and rates in the paper's frame (rolled by phi_b from the body).
        paper_axes: bool,
    },
}

impl Model {
    /// The model's name as the binding, the metadata and the command line spell it.
    pub fn as_str(&self) -> &'static str {
        match self {
            Model::SevenState => "7state",
            Model::SixDof => "6dof",
            Model::SixDofFixed { paper_axes: false } => "6dof-fixed",
            Model::SixDofFixed { paper_axes: true } => "6dof-fixed-paper",
        }
    }

    /// The model of a name (`7state` or `6dof`).
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "7state" => Ok(Model::SevenState),
            "6dof" => Ok(Model::SixDof),
            "6dof-fixed" => Ok(Model::SixDofFixed { paper_axes: false }),
            "6dof-fixed-paper" => Ok(Model::SixDofFixed { paper_axes: true }),
            other => Err(CoreError::invalid(
                "model",
                format!("{other:?}"),
                "\"7state\" (the paper's model, the default) or \"6dof\" (or the verification configurations \"6dof-fixed\", \"6dof-fixed-paper\")",
            )),
        }
    }

    /// Whether `v` can be flown by this model: the 7-state model needs Iz = Iy and no
    /// products of inertia (its Eq. 9 assumes them); the error names the key.
    pub fn check_vehicle(&self, v: &Vehicle) -> Result<()> {
        let m = &v.config.mass;
        if *self == Model::SevenState && !m.is_axisymmetric() {
            let t = m.tensor();
            let (key, value, allowed) = if t[2][2] != t[1][1] {
                (
                    "mass.iz_kg_m2",
                    t[2][2],
                    format!(
                        "equal to mass.iy_kg_m2 = {} for the 7-state model (use the 6-DOF model)",
                        t[1][1]
                    ),
                )
            } else {
                let (k, x) = [
                    ("mass.ixy_kg_m2", t[0][1]),
                    ("mass.ixz_kg_m2", t[0][2]),
                    ("mass.iyz_kg_m2", t[1][2]),
                ]
                .into_iter()
                .find(|(_, x)| *x != 0.0)
                .unwrap_or(("mass.ixy_kg_m2", t[0][1]));
                (k, x, "0 for the 7-state model (use the 6-DOF model)".to_string())
            };
            return Err(CoreError::invalid(key, value, allowed));
        }
        if *self == Model::SixDof && v.config.trajectory.is_some() {
            return Err(CoreError::invalid(
                "trajectory.file",
                format!("{:?}", v.config.trajectory.as_ref().map_or("", |t| t.file.as_str())),
                "no file with the coupled 6-DOF model (it integrates its own trajectory; use the 7-state model)",
            ));
        }
        if *self != Model::SevenState && v.deployment.delay_s > 0.0 {
            return Err(CoreError::invalid(
                "deployment.delay_s",
                format!("{} s", v.deployment.delay_s),
                "0 with the 6-DOF model (the line-stretch delay is flown by the 7-state model only)",
            ));
        }
        Ok(())
    }
}

/// Run one sample with the 6-DOF model through `wind`.
pub fn run_sample_six_dof(v: &Vehicle, s: &Sample, opts: &BatchOptions, history: bool, wind: &WindProfile) -> Outcome {
    let t_entry = v.config.entry.time_s;
    if let Err(e) = opts
        .validate()
        .and_then(|_| s.validate(v))
        .and_then(|_| Model::SixDof.check_vehicle(v))
    {
        return failed(Status::InvalidInput, t_entry, e.to_string());
    }
    let mut tp = s.trajectory_params(v, opts);
    if let Err(e) = tp.validate() {
        return failed(Status::InvalidInput, t_entry, e.to_string());
    }
    tp.stop_altitude_m = 0.0;
    let mut sopts = opts.simulation;
    if !history {
        sopts.history_every = 0;
    }
    let inputs = SixDofInputs {
        attitude: s.simulation_inputs(v),
        trajectory: tp,
        wind: SampleWind::new(wind, s.wind_scale, s.wind_direction_rad),
    };
    let mut six_opts = SixDofOptions::coupled(sopts);
    six_opts.trigger = v.deployment.trigger;
    six_opts.atmosphere = opts.atmosphere;
    let res = simulate_six_dof(v, &Trajectory::default(), &inputs, &six_opts);
    if let Some(t) = &v.aero.table {
        // the coupled flight is known only once flown: a Mach number outside the grid fails the sample
        if let Some(why) = (0..res.flight.len()).find_map(|k| t.mach_error(res.flight.mach[k], res.flight.t[k])) {
            return failed(Status::InvalidInput, t_entry, why);
        }
    }
    let ok = res.sim.status == Status::Ok;
    let f = &res.flight;
    let imax = f.max_qbar_index();
    let [h, speed, mach, qbar] = if ok { res.deploy_condition } else { [f64::NAN; 4] };
    let mut out = Outcome {
        altitude_deploy_m: h,
        speed_deploy_m_s: speed,
        mach_deploy: mach,
        qbar_deploy_pa: qbar,
        t_maxq_s: f.t.get(imax).copied().unwrap_or(f64::NAN),
        qbar_max_pa: f.qbar_pa.get(imax).copied().unwrap_or(f64::NAN),
        t_subsonic_s: f.time_subsonic().unwrap_or(f64::NAN),
        line_stretch: [h, speed, mach, qbar],
        sim: res.sim,
    };
    crate::dynamics::six_dof::recycle_flight(res.flight);
    if !ok {
        out.sim.y_end = [f64::NAN; 7];
        out.sim.y_line_stretch = [f64::NAN; 7];
    }
    out
}

/// Run one sample with `model` (the 7-state model ignores `wind`).
pub fn run_sample_model(
    v: &Vehicle,
    shared: Option<&SharedTrajectories>,
    s: &Sample,
    opts: &BatchOptions,
    history: bool,
    model: Model,
    wind: &WindProfile,
) -> Outcome {
    match model {
        Model::SevenState => match model.check_vehicle(v) {
            Ok(()) => run_sample(v, shared, s, opts, history),
            Err(e) => failed(Status::InvalidInput, v.config.entry.time_s, e.to_string()),
        },
        Model::SixDof => run_sample_six_dof(v, s, opts, history, wind),
        Model::SixDofFixed { paper_axes } => run_sample_six_dof_fixed(v, shared, s, opts, history, paper_axes),
    }
}

/// Run one sample with the 6-DOF attitude equations on the sample's point-mass flight
/// (velocity direction fixed): the verification configuration [`Model::SixDofFixed`].
pub fn run_sample_six_dof_fixed(
    v: &Vehicle,
    shared: Option<&SharedTrajectories>,
    s: &Sample,
    opts: &BatchOptions,
    history: bool,
    paper_axes: bool,
) -> Outcome {
    let t_entry = v.config.entry.time_s;
    if let Err(e) = opts
        .validate()
        .and_then(|_| s.validate(v))
        .and_then(|_| Model::SixDofFixed { paper_axes }.check_vehicle(v))
    {
        return failed(Status::InvalidInput, t_entry, e.to_string());
    }
    let params = s.trajectory_params(v, opts);
    let traj = match sample_trajectory(v, shared, &params) {
        Ok(t) => t,
        Err(e) => return failed(Status::InvalidInput, t_entry, e.to_string()),
    };
    let traj: &Trajectory = &traj;
    let mut sopts = opts.simulation;
    if !history {
        sopts.history_every = 0;
    }
    let calm = WindProfile::calm();
    let inputs = SixDofInputs {
        attitude: s.simulation_inputs(v),
        trajectory: params,
        wind: SampleWind::new(&calm, 0.0, 0.0),
    };
    let axes = if paper_axes {
        MomentAxes::Paper
    } else {
        MomentAxes::AlphaPlane
    };
    let mut six_opts = SixDofOptions::prescribed(sopts, axes);
    six_opts.trigger = v.deployment.trigger;
    six_opts.atmosphere = opts.atmosphere;
    let sim = simulate_six_dof(v, traj, &inputs, &six_opts).sim;
    let ok = sim.status == Status::Ok;
    let at = |c: &[f64]| {
        if ok && !traj.is_empty() {
            traj.interpolate(c, sim.t_end_s)
        } else {
            f64::NAN
        }
    };
    let imax = traj.max_qbar_index();
    let mut out = Outcome {
        altitude_deploy_m: at(&traj.altitude_m),
        speed_deploy_m_s: at(&traj.speed_m_s),
        mach_deploy: at(&traj.mach),
        qbar_deploy_pa: at(&traj.qbar_pa),
        t_maxq_s: traj.t.get(imax).copied().unwrap_or(f64::NAN),
        qbar_max_pa: traj.qbar_pa.get(imax).copied().unwrap_or(f64::NAN),
        t_subsonic_s: traj.time_subsonic().unwrap_or(f64::NAN),
        line_stretch: [f64::NAN; 4],
        sim,
    };
    out.line_stretch = [
        out.altitude_deploy_m,
        out.speed_deploy_m_s,
        out.mach_deploy,
        out.qbar_deploy_pa,
    ];
    if !ok {
        out.sim.y_end = [f64::NAN; 7];
        out.sim.y_line_stretch = [f64::NAN; 7];
    }
    out
}

/// [`run_batch`] with `model` (and the 6-DOF model's `wind`).
pub fn run_batch_model(
    v: &Vehicle,
    samples: &[Sample],
    history: &[bool],
    opts: &BatchOptions,
    model: Model,
    wind: &WindProfile,
) -> Vec<Outcome> {
    if model == Model::SevenState {
        return run_batch(v, samples, history, opts);
    }
    let nominal = Sample::nominal(v).trajectory_params(v, opts);
    let shared = if let Model::SixDofFixed { .. } = model {
        SharedTrajectories::of(v, &nominal).ok()
    } else {
        None
    };
    let shared_ref = shared.as_ref();
    samples
        .par_iter()
        .enumerate()
        .map(|(i, s)| {
            run_sample_model(
                v,
                shared_ref,
                s,
                opts,
                history.get(i).copied().unwrap_or(false),
                model,
                wind,
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batch_by_pairs_equals_samples_one_by_one_bit_for_bit() {
        // 7 samples (pairs and a last one alone), an invalid one paired with a valid one,
        // histories for some, every output column compared by its bits
        let v = Vehicle::paper();
        let mut samples: Vec<Sample> = (0..7)
            .map(|k| {
                let mut s = Sample::nominal(&v);
                s.aero.cg_dy_m = 0.0015 * k as f64;
                s.aero.separation_side = [-1.0, 0.0, 1.0][k % 3];
                s.density_scale = 0.9 + 0.04 * k as f64;
                s.flight_path_rad = (-85.0 + 4.0 * k as f64).to_radians();
                s.initial[0] = 0.5 * k as f64;
                s
            })
            .collect();
        samples[2].mass_scale = -1.0; // invalid, paired with sample 3
        let history = [false, true, false, true, true, false, true];
        let mut opts = BatchOptions::default();
        opts.simulation.history_every = 10;
        // and the descent's long steps (blocks of 2 dt while |r| < 0.5 rad/s)
        opts.simulation.descent = Some(DescentSteps { below_r_rad_s: 0.5 });
        let batch = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap()
            .install(|| run_batch(&v, &samples, &history, &opts));
        let plain = BatchOptions {
            simulation: SimulationOptions {
                descent: None,
                ..opts.simulation
            },
            ..opts
        };
        assert!(
            batch[0].sim.steps + 20 < run_sample(&v, None, &samples[0], &plain, false).sim.steps,
            "long blocks taken"
        );
        assert_eq!(batch.len(), samples.len());
        for (i, (b, s)) in batch.iter().zip(&samples).enumerate() {
            let one = run_sample(&v, None, s, &opts, history[i]);
            assert_eq!(
                (b.sim.status, &b.sim.status_detail),
                (one.sim.status, &one.sim.status_detail),
                "sample {i}"
            );
            for c in &OUTPUT_COLUMNS {
                assert_eq!((c.get)(b).to_bits(), (c.get)(&one).to_bits(), "sample {i}, {}", c.name);
            }
            let bits = |h: &History| {
                (
                    h.t.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                    h.y.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>(),
                )
            };
            assert_eq!(bits(&b.sim.history), bits(&one.sim.history), "sample {i}");
            assert_eq!(b.sim.history.t.is_empty(), !history[i] || i == 2, "sample {i}");
        }
        assert_eq!(batch[2].sim.status, Status::InvalidInput);
        assert!(batch
            .iter()
            .enumerate()
            .all(|(i, o)| i == 2 || o.sim.status == Status::Ok));
    }

    #[test]
    fn batch_is_independent_of_thread_count_and_keeps_failed_rows() {
        let v = Vehicle::paper();
        let mut samples = Vec::new();
        for k in 0..6 {
            let mut s = Sample::nominal(&v);
            s.aero.cg_dy_m = 0.001 * k as f64;
            s.aero.separation_side = [-1.0, 0.0, 1.0][k % 3];
            s.density_scale = 1.0 + 0.02 * k as f64;
            samples.push(s);
        }
        samples[3].mass_scale = -1.0; // invalid
        let opts = BatchOptions {
            simulation: SimulationOptions {
                dt_s: 0.05,
                ..Default::default()
            },
            ..Default::default()
        };
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| run_batch(&v, &samples, &[], &opts));
        let two = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap()
            .install(|| run_batch(&v, &samples, &[], &opts));
        assert_eq!(one.len(), samples.len());
        for (a, b) in one.iter().zip(&two) {
            assert_eq!(a.sim.status, b.sim.status);
            for (x, y) in a.sim.y_end.iter().zip(&b.sim.y_end) {
                assert!(x.to_bits() == y.to_bits());
            }
        }
        assert_eq!(one[3].sim.status, Status::InvalidInput);
        assert_eq!(
            one[3].sim.status_detail,
            "invalid mass_scale: -1 (allowed: a finite number in [0.5, 2])"
        );
        assert_eq!(one[0].sim.status_detail, "");
        assert!(one[0].sim.status == Status::Ok);
    }

    #[test]
    fn shared_trajectory_equals_own_trajectory() {
        let v = Vehicle::paper();
        let s = Sample::nominal(&v);
        let opts = BatchOptions {
            simulation: SimulationOptions {
                dt_s: 0.05,
                ..Default::default()
            },
            ..Default::default()
        };
        let p = s.trajectory_params(&v, &opts);
        let t = Trajectory::integrate(&v, &p).unwrap();
        let a = run_sample(&v, Some(&SharedTrajectories::one(p, t)), &s, &opts, false);
        let b = run_sample(&v, None, &s, &opts, false);
        assert_eq!(a.sim.y_end, b.sim.y_end);
    }

    #[test]
    fn a_batch_that_shares_trajectories_equals_its_samples_alone_bit_for_bit() {
        // the rows of a Saltelli group: A, then rows that differ from A in an attitude input
        // only (A's trajectory, shared) or in a trajectory input (their own), then B; pairs
        // mixing a shared and an own trajectory, and an odd last sample
        let v = Vehicle::paper();
        let opts = BatchOptions::new(&v, Scheme::default(), None, None, 1).unwrap();
        let a = {
            let mut s = Sample::nominal(&v);
            s.mass_scale = 1.03;
            s.flight_path_rad = (-83.0f64).to_radians();
            s.aero.cg_dy_m = 0.002;
            s
        };
        let mut rows = vec![a];
        for k in 0..6 {
            let mut s = a;
            match k {
                0 => s.aero.clp = -8.0,
                1 => s.initial[2] = 0.3,
                2 => s.density_scale = 1.05,
                3 => s.aero.separation_side = -1.0,
                4 => s.drag_scale = 0.97,
                _ => s.initial[4] = 0.2,
            }
            rows.push(s);
        }
        let mut b = a;
        b.mass_scale = 0.98;
        b.initial[0] = 1.0;
        rows.push(b);
        rows.push(a);
        let params: Vec<Option<TrajectoryParams>> = rows.iter().map(|s| Some(s.trajectory_params(&v, &opts))).collect();
        assert_eq!(
            SharedTrajectories::of_repeated(&v, &params).len(),
            1,
            "A's trajectory is the one repeated"
        );
        let batch = run_batch(&v, &rows, &[], &opts);
        for (s, out) in rows.iter().zip(&batch) {
            let own = run_sample(&v, None, s, &opts, false);
            assert_eq!(out.sim.status, Status::Ok);
            assert_eq!(out.sim.steps, own.sim.steps);
            for (x, y) in out
                .sim
                .y_end
                .iter()
                .chain(&[out.sim.t_end_s, out.altitude_deploy_m, out.qbar_max_pa])
                .zip(
                    own.sim
                        .y_end
                        .iter()
                        .chain(&[own.sim.t_end_s, own.altitude_deploy_m, own.qbar_max_pa]),
                )
            {
                assert_eq!(x.to_bits(), y.to_bits());
            }
        }
    }

    fn detail(edit: impl Fn(&mut Sample)) -> String {
        let v = Vehicle::paper();
        let mut s = Sample::nominal(&v);
        edit(&mut s);
        s.validate(&v).map_or_else(|e| e.to_string(), |_| String::new())
    }

    #[test]
    fn validation_names_the_parameter_and_range_first_failure_wins() {
        assert_eq!(detail(|_| {}), "");
        assert_eq!(
            detail(|s| s.aero.cs_scale = -0.31),
            "invalid cs_scale: -0.31 (allowed: a finite number in [0, 10])"
        );
        assert_eq!(
            detail(|s| s.aero.cg_dz_m = 0.6),
            "invalid cg_offset_m: 0.6 m (allowed: a finite number in [0, 0.25] m)"
        );
        assert_eq!(
            detail(|s| s.aero.separation_side = 0.5),
            "invalid separation_side: 0.5 (allowed: one of -1, 0, +1)"
        );
        assert_eq!(
            detail(|s| s.initial[4] = 89.5f64.to_radians()),
            "invalid theta0_deg: 89.5 deg (allowed: a finite number in [-89, 89] deg)"
        );
        assert_eq!(
            detail(|s| s.initial[0] = 4000f64.to_radians()),
            "invalid p0_dps: 4000 deg/s (allowed: a finite number in [-3600, 3600] deg/s)"
        );
        assert_eq!(
            detail(|s| s.flight_path_rad = 5f64.to_radians()),
            "invalid flight_path_deg: 5 deg (allowed: a finite number in [-90, -0.1] deg)"
        );
        // the first failing check in sampling order wins
        assert!(detail(|s| {
            s.aero.clp = 1.0;
            s.mass_scale = 0.0;
        })
        .starts_with("invalid clp: 1 "));
        // on the bounds: valid, also after the unit round trip
        assert_eq!(detail(|s| s.initial[4] = (-89f64).to_radians()), "");
        assert_eq!(
            detail(|s| {
                s.aero.cg_dy_m = 0.25 * math::sin(0.3f64);
                s.aero.cg_dz_m = 0.25 * math::cos(0.3f64);
            }),
            ""
        );
        assert_eq!(detail(|s| s.initial[6] = 720f64.to_radians()), "");
    }

    #[test]
    fn the_c_g_must_lie_inside_the_body() {
        let mut cfg = crate::config::VehicleConfig::paper();
        cfg.geometry.segments = vec![crate::geometry::SegmentConfig::Cone {
            length_m: 0.6,
            diameter_m: 0.2,
        }];
        // inertias that fit a 0.2 m cone (the paper vehicle's do not: Ix <= m (d/2)^2)
        (cfg.mass.ix_kg_m2, cfg.mass.iy_kg_m2) = (5.0, 10.0);
        cfg.cg.dz_m = 0.0;
        let v = Vehicle::new(cfg).unwrap();
        let mut s = Sample::nominal(&v);
        s.aero.cg_dz_m = 0.2;
        let e = s.validate(&v).unwrap_err().to_string();
        assert!(
            e.starts_with("invalid cg_offset_m: 0.2 m (allowed: less than the local body radius "),
            "{e}"
        );
        s.aero.cg_dz_m = 0.0;
        s.cg_dx_m = 0.5;
        assert!(s
            .validate(&v)
            .unwrap_err()
            .to_string()
            .starts_with("invalid cg_dx_m: 0.5 m (allowed: a c.g. inside the body"));
    }

    #[test]
    fn columns_by_name() {
        let names: Vec<&str> = Sample::COLUMNS.iter().map(|c| c.name).collect();
        assert_eq!(
            names,
            [
                "cg_dx_m",
                "cg_dy_m",
                "cg_dz_m",
                "clp",
                "cnr",
                "separation_side",
                "cs_scale",
                "p0_rad_s",
                "q0_rad_s",
                "r0_rad_s",
                "phi0_rad",
                "theta0_rad",
                "psi0_rad",
                "phib0_rad",
                "mass_scale",
                "drag_scale",
                "density_scale",
                "flight_path_rad",
                "wind_scale",
                "wind_direction_rad"
            ]
        );
        let v = Vehicle::paper();
        let n = Sample::nominal(&v);
        let cols: Vec<(&str, Vec<f64>)> = Sample::COLUMNS.iter().map(|c| (c.name, vec![(c.get)(&n); 2])).collect();
        let refs: Vec<(&str, &[f64])> = cols.iter().rev().map(|(k, x)| (*k, x.as_slice())).collect();
        assert_eq!(Sample::from_columns(&refs).unwrap(), vec![n, n]);
        let out = run_batch(&v, &[n], &[], &BatchOptions::default());
        let names: Vec<&str> = OUTPUT_COLUMNS.iter().map(|c| c.name).collect();
        assert_eq!(names.len(), 32);
        assert_eq!((OUTPUT_COLUMNS[19].get)(&out[0]), out[0].sim.steps as f64);
    }

    /// The paper vehicle with `[deployment]` = `section` (TOML body).
    fn with_deployment(section: &str) -> Vehicle {
        let text = format!("{}\n[deployment]\n{section}\n", crate::config::PAPER_VEHICLE_TOML);
        Vehicle::new(crate::config::VehicleConfig::from_toml(&text).unwrap()).unwrap()
    }

    #[test]
    fn the_default_deployment_section_gives_the_same_bits() {
        let opts = BatchOptions::default();
        let a = run_batch(&Vehicle::paper(), &[Sample::nominal(&Vehicle::paper())], &[], &opts);
        let v = with_deployment("trigger = \"pressure_altitude\"\naltitude_m = 4572.0\ndelay_s = 0.0");
        let b = run_batch(&v, &[Sample::nominal(&v)], &[], &opts);
        for c in &OUTPUT_COLUMNS {
            assert_eq!((c.get)(&a[0]).to_bits(), (c.get)(&b[0]).to_bits(), "{}", c.name);
        }
        // without a delay, line stretch is the deployment
        assert_eq!(a[0].sim.y_line_stretch, a[0].sim.y_end);
        assert_eq!(a[0].sim.t_line_stretch_s, a[0].sim.t_end_s);
        assert_eq!(
            a[0].line_stretch,
            [
                a[0].altitude_deploy_m,
                a[0].speed_deploy_m_s,
                a[0].mach_deploy,
                a[0].qbar_deploy_pa
            ]
        );
    }

    #[test]
    fn the_delay_flies_on_to_line_stretch() {
        let opts = BatchOptions::default();
        let v0 = Vehicle::paper();
        let a = &run_batch(&v0, &[Sample::nominal(&v0)], &[], &opts)[0];
        let delay = 1.37;
        let v = with_deployment(&format!("delay_s = {delay}"));
        let b = &run_batch(&v, &[Sample::nominal(&v)], &[], &opts)[0];
        assert_eq!(b.sim.status, Status::Ok, "{}", b.sim.status_detail);
        // the state at the trigger is unchanged (the trajectory goes further down, the same nodes above)
        assert_eq!(a.sim.t_end_s, b.sim.t_end_s);
        assert_eq!(a.sim.y_end, b.sim.y_end);
        assert!((b.sim.t_line_stretch_s - (b.sim.t_end_s + delay)).abs() < 1e-12);
        // the state at line stretch: a run stopped at t_deploy + delay on the common step grid
        let traj = Trajectory::integrate(&v, &Sample::nominal(&v).trajectory_params(&v, &opts)).unwrap();
        let stop = SimulationOptions {
            t_stop_s: Some(b.sim.t_line_stretch_s),
            ..opts.simulation
        };
        let direct = simulate(&v, &traj, &Sample::nominal(&v).simulation_inputs(&v), &stop);
        for k in 0..7 {
            assert!(
                (direct.y_end[k] - b.sim.y_line_stretch[k]).abs() < 1e-6,
                "state {k}: {} vs {}",
                direct.y_end[k],
                b.sim.y_line_stretch[k]
            );
        }
        assert!((b.line_stretch[0] - traj.interpolate(&traj.altitude_m, b.sim.t_line_stretch_s)).abs() < 1e-9);
        assert!(
            b.line_stretch[0] < b.altitude_deploy_m - 50.0,
            "it fell on: {} vs {}",
            b.line_stretch[0],
            b.altitude_deploy_m
        );
        // the 6-DOF model refuses a delay, naming the key
        let six = run_batch_model(
            &v,
            &[Sample::nominal(&v)],
            &[],
            &opts,
            Model::SixDof,
            &WindProfile::calm(),
        );
        assert_eq!(six[0].sim.status, Status::InvalidInput);
        assert!(
            six[0]
                .sim
                .status_detail
                .starts_with("invalid deployment.delay_s: 1.37 s"),
            "{}",
            six[0].sim.status_detail
        );
        // a delay past the ground: not deployed, and why
        let v = with_deployment("trigger = \"altitude\"\naltitude_m = 200.0\ndelay_s = 30.0");
        let c = &run_batch(&v, &[Sample::nominal(&v)], &[], &opts)[0];
        assert_eq!(c.sim.status, Status::NotDeployed);
        assert!(
            c.sim.status_detail.contains("line stretch at t = ")
                && c.sim.status_detail.contains("after the trajectory's end"),
            "{}",
            c.sim.status_detail
        );
    }

    #[test]
    fn the_6dof_model_reads_the_same_trigger() {
        let opts = BatchOptions::default();
        let v = with_deployment("trigger = \"altitude\"\naltitude_m = 8000.0");
        let o = &run_batch_model(
            &v,
            &[Sample::nominal(&v)],
            &[],
            &opts,
            Model::SixDof,
            &WindProfile::calm(),
        )[0];
        assert_eq!(o.sim.status, Status::Ok, "{}", o.sim.status_detail);
        assert!((o.altitude_deploy_m - 8000.0).abs() < 0.01, "{}", o.altitude_deploy_m);
        let v = with_deployment("trigger = \"dynamic_pressure\"\nqbar_pa = 8000.0");
        let o = &run_batch_model(
            &v,
            &[Sample::nominal(&v)],
            &[],
            &opts,
            Model::SixDof,
            &WindProfile::calm(),
        )[0];
        assert_eq!(o.sim.status, Status::Ok, "{}", o.sim.status_detail);
        assert!((o.qbar_deploy_pa - 8000.0).abs() < 1.0, "{}", o.qbar_deploy_pa);
        assert!(o.sim.t_end_s > o.t_maxq_s, "after the maximum");
        let s = &run_batch(&v, &[Sample::nominal(&v)], &[], &opts)[0];
        assert!((s.qbar_deploy_pa - 8000.0).abs() < 1e-6, "{}", s.qbar_deploy_pa);
        assert!(
            (s.sim.t_end_s - o.sim.t_end_s).abs() < 1.0,
            "7-state {} vs 6-DOF {}",
            s.sim.t_end_s,
            o.sim.t_end_s
        );
    }

    #[test]
    fn options_are_checked_against_the_limits() {
        let s = Scheme::default();
        let mut v = Vehicle::paper();
        v.config.integration = None;
        assert_eq!(
            BatchOptions::new(&v, s, None, None, 1).unwrap(),
            BatchOptions {
                simulation: SimulationOptions {
                    history_every: 1,
                    ..Default::default()
                },
                ..Default::default()
            }
        );
        assert_eq!(
            BatchOptions::new(&v, s, Some(2.0), None, 1).unwrap_err().to_string(),
            "invalid dt_s: 2 s (allowed: a finite number in [0.00001, 1] s)"
        );
        assert!(BatchOptions::new(&v, s, None, Some(10.0), 1)
            .unwrap_err()
            .to_string()
            .starts_with("invalid trajectory_dt_s: 10 s"));
        assert!(BatchOptions::new(&v, s, None, None, 0)
            .unwrap_err()
            .to_string()
            .starts_with("invalid history_every: 0"));
        let legacy = BatchOptions::new(&v, Scheme::Legacy, Some(0.05), None, 1).unwrap();
        assert_eq!(
            (legacy.simulation.schedule, legacy.simulation.trig),
            (crate::dynamics::StepSchedule::Uniform, crate::trig::Trig::Libm)
        );
        assert_eq!(
            (legacy.simulation.node_sums, legacy.atmosphere, legacy.trajectory_trig),
            (
                crate::dynamics::NodeSums::PerStation,
                Evaluation::ClosedForm,
                Trig::Libm
            )
        );
        assert_eq!(
            (legacy.simulation.lookup, legacy.trajectory_lookup),
            (Lookup::Source, Lookup::Source)
        );
    }

    #[test]
    fn a_vehicles_integration_section_sets_the_default_steps_of_the_scheduled_scheme() {
        let text = format!(
            "{}\n[integration]\ndt_s = 0.025\ntrajectory_dt_s = 0.1\n",
            crate::config::PAPER_VEHICLE_TOML
                .split("\n[integration]")
                .next()
                .unwrap()
        );
        let v = Vehicle::new(crate::config::VehicleConfig::from_toml(&text).unwrap()).unwrap();
        let o = BatchOptions::new(&v, Scheme::Scheduled, None, None, 1).unwrap();
        assert_eq!((o.simulation.dt_s, o.trajectory_dt_s), (0.025, 0.1));
        // an explicit step overrides the vehicle's; the legacy scheme keeps 0.1.0's defaults
        let o = BatchOptions::new(&v, Scheme::Scheduled, Some(0.05), None, 1).unwrap();
        assert_eq!((o.simulation.dt_s, o.trajectory_dt_s), (0.05, 0.1));
        let o = BatchOptions::new(&v, Scheme::Legacy, None, None, 1).unwrap();
        assert_eq!(
            (o.simulation.dt_s, o.trajectory_dt_s),
            (limits::DEFAULT_DT_S, limits::DEFAULT_TRAJECTORY_DT_S)
        );
        // a step outside its range is refused naming the key
        let bad = format!(
            "{}\n[integration]\ndt_s = 2.0\n",
            crate::config::PAPER_VEHICLE_TOML
                .split("\n[integration]")
                .next()
                .unwrap()
        );
        let e = Vehicle::new(crate::config::VehicleConfig::from_toml(&bad).unwrap())
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "invalid integration.dt_s: 2 s (allowed: a finite number in [0.00001, 1] s)"
        );
    }

    #[test]
    fn vehicles_that_share_trajectories_give_each_its_own_batch_bit_for_bit() {
        // the paper vehicle, the same with its roll device and another C_lp (attitude only:
        // the trajectories shared), and a heavier one (its own); 5 samples, one invalid,
        // the fourth vehicle with 3 samples only; spans of 2 samples (pairs across spans)
        let vehicle = |change: fn(&mut crate::VehicleConfig)| {
            let mut c = crate::VehicleConfig::paper();
            change(&mut c);
            Vehicle::new(c).unwrap()
        };
        let vs = [
            Vehicle::paper(),
            vehicle(|c| {
                c.aero.roll_device = true;
                c.aero.clp = -6.0;
            }),
            vehicle(|c| c.mass.mass_kg *= 1.1),
            vehicle(|c| c.initial.p_dps = 150.0),
        ];
        let samples: Vec<Sample> = (0..5)
            .map(|k| {
                let mut s = Sample::nominal(&vs[0]);
                s.mass_scale = 0.97 + 0.02 * k as f64;
                s.flight_path_rad = (-84.0 + 3.0 * k as f64).to_radians();
                s.aero.cg_dy_m = 0.001 * k as f64;
                s.aero.separation_side = [-1.0, 1.0][k % 2];
                if k == 2 {
                    s.density_scale = -1.0;
                }
                s
            })
            .collect();
        let opts: Vec<BatchOptions> = vs
            .iter()
            .map(|v| BatchOptions::new(v, Scheme::default(), None, None, 1).unwrap())
            .collect();
        let history = [false, true];
        let items: Vec<BatchItem> = vs
            .iter()
            .zip(&opts)
            .enumerate()
            .map(|(i, (v, o))| BatchItem {
                vehicle: v,
                samples: if i == 3 { &samples[..3] } else { &samples },
                history: &history,
                opts: o,
            })
            .collect();
        for span in [2, 3, SHARING_SPAN] {
            let got = run_batches_in_spans(&items, span);
            // vehicles 0, 1 and 3 share: 4 valid samples, 4 trajectories; vehicle 2: its own 4
            assert_eq!(got.trajectories, 8, "span {span}");
            for (it, out) in items.iter().zip(&got.outcomes) {
                let own = run_batch(it.vehicle, it.samples, it.history, it.opts);
                assert_eq!(out.len(), own.len());
                for (a, b) in out.iter().zip(&own) {
                    assert_eq!(a.sim.status, b.sim.status);
                    assert_eq!(a.sim.status_detail, b.sim.status_detail);
                    assert_eq!(a.sim.history.t.len(), b.sim.history.t.len());
                    let words = |o: &Outcome| {
                        let mut w: Vec<u64> = OUTPUT_COLUMNS.iter().map(|c| (c.get)(o).to_bits()).collect();
                        w.extend(o.sim.history.y.iter().flatten().map(|x| x.to_bits()));
                        w
                    };
                    assert!(words(a) == words(b), "span {span}");
                }
            }
        }
        // the attitude-only vehicles do move the outcome (the test compares something)
        let [a, b] = [0, 1].map(|i| run_batch(&vs[i], &samples[..1], &[], &opts[i])[0].sim.y_end);
        assert_ne!(a, b);
    }
}
