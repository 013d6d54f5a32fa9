//! The attitude run of one sample (docs/model.md section 7): the seven attitude equations
//! of Eq. (6)-(11) ([`attitude`]), their moments from the sample's precomputed
//! [`timeline`], integrated by fixed-step RK4 ([`crate::rk4`]) from the entry to
//! parachute deployment (the standard pressure at 15 kft), with the run summary kept by
//! the [`observer`].
//!
//! A run stops early when |theta| reaches the Euler limit (alpha near 0 or 180 deg,
//! [`EULER_LIMIT_RAD`]) or a state becomes non-finite; its [`Status`] and a sentence
//! (`status_detail`) say why.

pub mod aero_angles;
pub mod aero_lattice;
pub mod attitude;
pub mod line_stretch;
pub mod observer;
pub mod rigid_body;
pub mod schedule;
pub mod six_dof;
pub mod timeline;
pub mod trigger;

use crate::aero::moments::{MomentModel, SampleAero};
use crate::limits::{self, EULER_LIMIT_DEG, EULER_LIMIT_RAD};
use crate::rk4::{rk4_step, rk4_step_pair};
use crate::scheme::{Scheme, ENTRY_PHASE_QBAR_FRACTION, ENTRY_STEP_MULTIPLIER};
use crate::tables::Lookup;
use crate::trajectory::Trajectory;
use crate::trig::Trig;
use crate::vehicle::Vehicle;
pub use attitude::{AttitudeSystem, State, N_STATES};
pub use observer::{History, Summary, SummaryObserver};
pub use schedule::{DescentPlan, DescentSteps, StepPlan, StepSchedule};
pub use timeline::{AeroTimeline, NodeSums, StageConstants, StageState, TimelineAt};

/// A last step shorter than this (s) is not taken: the run is at its stop time up to
/// the rounding of the step grid.
pub const MIN_LAST_STEP_S: f64 = 1e-12;

/// How a sample ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Reached parachute deployment.
    Ok,
    /// |theta| reached the Euler singularity (alpha near 0 or 180 deg).
    EulerSingularity,
    /// A state or derivative became NaN or infinite.
    NonFinite,
    /// The trajectory never reached the deployment pressure.
    NotDeployed,
    /// The sample's inputs were outside their allowed ranges.
    InvalidInput,
}

impl Status {
    /// The status as it appears in result tables.
    pub fn as_str(&self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::EulerSingularity => "euler_singularity",
            Status::NonFinite => "non_finite",
            Status::NotDeployed => "not_deployed",
            Status::InvalidInput => "invalid_input",
        }
    }
    /// All statuses, in code order.
    pub const ALL: [Status; 5] = [
        Status::Ok,
        Status::EulerSingularity,
        Status::NonFinite,
        Status::NotDeployed,
        Status::InvalidInput,
    ];

    /// The status's code: its index in [`Status::ALL`].
    pub fn code(&self) -> i8 {
        Status::ALL
            .iter()
            .position(|s| s == self)
            .expect("every status is in ALL") as i8
    }
}

/// Inputs of one attitude simulation beyond the vehicle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationInputs {
    /// Sample aerodynamic parameters.
    pub aero: SampleAero,
    /// Axial c.g. station, m from the nose.
    pub x_cg_m: f64,
    /// Initial state [p, q, r, phi, theta, psi, phi_b].
    pub initial: [f64; 7],
}

impl SimulationInputs {
    /// The vehicle's nominal case.
    pub fn nominal(v: &Vehicle) -> Self {
        let c = &v.config;
        let i = &c.initial;
        SimulationInputs {
            aero: SampleAero {
                cg_dy_m: c.cg.dy_m,
                cg_dz_m: c.cg.dz_m,
                clp: c.aero.clp,
                cnr: c.aero.cnr,
                separation_side: limits::NOMINAL_SEPARATION_SIDE,
                cs_scale: 1.0,
            },
            x_cg_m: v.x_cg_m,
            initial: [
                i.p_dps.to_radians(),
                i.q_dps.to_radians(),
                i.r_dps.to_radians(),
                i.phi_deg.to_radians(),
                i.theta_deg.to_radians(),
                i.psi_deg.to_radians(),
                i.phib_deg.to_radians(),
            ],
        }
    }
}

/// Options of an attitude simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationOptions {
    /// RK4 step, s (within [`limits::DT_S`]).
    pub dt_s: f64,
    /// Record the history every this many base steps dt (0: no history; see [`SummaryObserver`]).
    pub history_every: usize,
    /// Aerodynamic moments on (false only for verification).
    pub aerodynamics: bool,
    /// Stop time, s (None: the deployment time).
    pub t_stop_s: Option<f64>,
    /// Where the steps fall (multiples of `dt_s`).
    pub schedule: StepSchedule,
    /// Long steps in the slow descent (the vehicle's `[integration]`; None: none).
    pub descent: Option<DescentSteps>,
    /// How sin and cos of the states are evaluated.
    pub trig: Trig,
    /// How the timeline sums the body stations at each trajectory node.
    pub node_sums: NodeSums,
    /// How a Runge-Kutta stage looks up the tables and divides ([`Lookup`]).
    pub lookup: Lookup,
    /// How a stage interpolates the timeline between trajectory nodes.
    pub interpolation: crate::tables::Interpolation,
}

impl Default for SimulationOptions {
    fn default() -> Self {
        SimulationOptions::for_scheme(Scheme::default())
    }
}

impl SimulationOptions {
    /// The default options of `scheme`: its schedule and trigonometry, the default step,
    /// no history.
    pub fn for_scheme(scheme: Scheme) -> Self {
        let (schedule, node_sums) = match scheme {
            Scheme::Scheduled => (
                StepSchedule::Entry {
                    qbar_fraction: ENTRY_PHASE_QBAR_FRACTION,
                    multiplier: ENTRY_STEP_MULTIPLIER,
                },
                NodeSums::Tabulated,
            ),
            Scheme::Legacy => (StepSchedule::Uniform, NodeSums::PerStation),
        };
        SimulationOptions {
            dt_s: limits::DEFAULT_DT_S,
            history_every: 0,
            aerodynamics: true,
            t_stop_s: None,
            schedule,
            descent: None,
            trig: scheme.trig(),
            node_sums,
            lookup: scheme.lookup(),
            interpolation: scheme.interpolation(),
        }
    }
}

/// Summary of one simulation.
#[derive(Debug, Clone)]
pub struct SimulationResult {
    /// How it ended.
    pub status: Status,
    /// Why, in a sentence, when not ok (empty when ok).
    pub status_detail: String,
    /// Time reached (deployment time when ok), s.
    pub t_end_s: f64,
    /// State at `t_end_s`.
    pub y_end: [f64; 7],
    /// First time the spin p reached zero (sign change from the initial spin), s; NaN if never or p0 = 0.
    pub t_spin_stop_s: f64,
    /// Peak |p| in the maximum dynamic pressure window, rad/s.
    pub p_peak_maxq_rad_s: f64,
    /// Peak |r| over the flight, rad/s.
    pub r_peak_rad_s: f64,
    /// Peak |alpha - 90 deg| = |theta| after re-entry started, rad.
    pub alpha_dev_peak_rad: f64,
    /// Number of RK4 steps taken.
    pub steps: usize,
    /// Recorded history (empty unless requested).
    pub history: History,
    /// Time of line stretch, s: `t_end_s` plus the vehicle's deployment delay (`t_end_s` without one).
    pub t_line_stretch_s: f64,
    /// State at line stretch (`y_end` without a delay).
    pub y_line_stretch: [f64; 7],
}

impl SimulationResult {
    /// A run that ended at `t` in state `y` with `summary`.
    pub(crate) fn new(
        status: Status,
        status_detail: String,
        t: f64,
        y: [f64; 7],
        summary: Summary,
        steps: usize,
        history: History,
    ) -> Self {
        SimulationResult {
            status,
            status_detail,
            t_end_s: t,
            y_end: y,
            t_spin_stop_s: summary.t_spin_stop_s,
            p_peak_maxq_rad_s: summary.p_peak_maxq_rad_s,
            r_peak_rad_s: summary.r_peak_rad_s,
            alpha_dev_peak_rad: summary.alpha_dev_peak_rad,
            steps,
            history,
            t_line_stretch_s: t,
            y_line_stretch: y,
        }
    }
}

/// The stop time of a run on `traj`: `opts.t_stop_s` or the time `trigger` fires, or why none.
fn stop_time(trigger: &trigger::DeploymentTrigger, traj: &Trajectory, opts: &SimulationOptions) -> Result<f64, String> {
    if traj.len() < 2 {
        return Err(format!("the trajectory has {} node(s), too few to fly", traj.len()));
    }
    let t = match opts.t_stop_s {
        Some(t) => t,
        None => trigger::deployment_time(trigger, traj).ok_or_else(|| {
            format!(
                "the trajectory never reached {} (it ended at t = {:.3} s, altitude {:.0} m)",
                trigger.describe(),
                traj.t_end(),
                traj.altitude_m.last().copied().unwrap_or(f64::NAN)
            )
        })?,
    };
    if t <= traj.t_end() {
        Ok(t)
    } else {
        Err(format!(
            "the stop time {t} s lies after the trajectory's end at t = {:.3} s",
            traj.t_end()
        ))
    }
}

/// Simulate one sample from the trajectory's first node to deployment.
pub fn simulate(
    v: &Vehicle,
    traj: &Trajectory,
    inputs: &SimulationInputs,
    opts: &SimulationOptions,
) -> SimulationResult {
    simulate_marked(v, traj, inputs, opts, &mut || {})
}

/// [`simulate`], calling `timeline_built` once the sample's timeline is precomputed, before
/// the first RK4 step (where a benchmark splits the run's time, `batch::time_stages`).
pub fn simulate_marked(
    v: &Vehicle,
    traj: &Trajectory,
    inputs: &SimulationInputs,
    opts: &SimulationOptions,
    timeline_built: &mut dyn FnMut(),
) -> SimulationResult {
    let f = match Flight::start(v, traj, inputs, opts) {
        Ok(f) => f,
        Err(not_run) => return *not_run,
    };
    timeline_built();
    f.fly_to_end(v, opts)
}

/// Two samples' [`simulate`], their RK4 steps interleaved stage by stage
/// ([`rk4_step_pair`]) while both fly, then the longer one alone: the same results as two
/// [`simulate`] calls, bit for bit (each sample's arithmetic is the same, only its order in
/// time on the core differs), in less time. A stage's work is a chain of dependent
/// operations (the state's sines, the moments, the derivative), and the core runs the
/// other sample's chain in the gaps of this one's.
pub fn simulate_pair(
    v: &Vehicle,
    traj: [&Trajectory; 2],
    inputs: [&SimulationInputs; 2],
    opts: [&SimulationOptions; 2],
) -> [SimulationResult; 2] {
    let (mut a, mut b) = match (
        Flight::start(v, traj[0], inputs[0], opts[0]),
        Flight::start(v, traj[1], inputs[1], opts[1]),
    ) {
        (Ok(a), Ok(b)) => (a, b),
        (Err(a), Err(b)) => return [*a, *b],
        (Err(a), Ok(b)) => return [*a, b.fly_to_end(v, opts[1])],
        (Ok(a), Err(b)) => return [a.fly_to_end(v, opts[0]), *b],
    };
    // `accept` ends a flight that failed or reached its stop time (next_step: None)
    while let (Some(sa), Some(sb)) = (a.next_step(), b.next_step()) {
        let (ya, yb) = rk4_step_pair((&a.sys, a.t, &a.y, sa.h), (&b.sys, b.t, &b.y, sb.h));
        a.accept(&sa, ya);
        b.accept(&sb, yb);
    }
    [a.fly_to_end(v, opts[0]), b.fly_to_end(v, opts[1])]
}

/// One step of a [`Flight`]: its length and where it ends on the step grid.
struct Step {
    /// Length, s.
    h: f64,
    /// True for the last step (to the stop time, off the grid).
    last: bool,
    /// The grid index the step ends on.
    n_next: u64,
}

/// One sample's attitude run between its steps: the system, the state, the step plan and
/// the observer (what [`simulate_marked`] and [`simulate_pair`] step through).
struct Flight<'a> {
    sys: AttitudeSystem<'a>,
    traj: &'a Trajectory,
    y: State,
    t: f64,
    observer: SummaryObserver,
    status: Status,
    detail: String,
    steps: usize,
    dt: f64,
    t_stop: f64,
    plan: schedule::StepPlan,
    /// The descent's long steps, and whether the current block takes them.
    descent: Option<DescentPlan>,
    long: bool,
    /// The step grid t0 + n dt: full steps of multiplier(n) dt up to n_full, then the last
    /// one to t_stop.
    n_full: u64,
    n: u64,
    done: bool,
}

impl<'a> Flight<'a> {
    /// The run of `inputs` on `traj` before its first step, or the result of a run that
    /// cannot start (boxed: it is the rare case).
    fn start(
        v: &'a Vehicle,
        traj: &'a Trajectory,
        inputs: &SimulationInputs,
        opts: &SimulationOptions,
    ) -> Result<Self, Box<SimulationResult>> {
        let y0 = inputs.initial;
        let not_run = |status, detail| {
            Box::new(SimulationResult::new(
                status,
                detail,
                traj.t0,
                y0,
                Summary::at_start(&y0),
                0,
                History::default(),
            ))
        };
        if let Err(e) = limits::DT_S.check(opts.dt_s) {
            return Err(not_run(Status::InvalidInput, e.to_string()));
        }
        let t_stop = match stop_time(&v.deployment.trigger, traj, opts) {
            Ok(t) => t,
            Err(why) => return Err(not_run(Status::NotDeployed, why)),
        };
        let model = MomentModel::new(&v.aero, inputs.x_cg_m, inputs.aero);
        let timeline =
            AeroTimeline::with_sums(&v.aero, &model.stations, traj, opts.node_sums).interpolated(opts.interpolation);
        let uniform = (opts.lookup == Lookup::Uniform).then(|| StageConstants::new(&model));
        let sys = AttitudeSystem {
            model,
            timeline,
            ix: v.config.mass.ix_kg_m2,
            iy: v.config.mass.iy_kg_m2,
            aerodynamics: opts.aerodynamics,
            trig: opts.trig,
            uniform,
            last_at: std::cell::RefCell::new(None),
        };
        let y = State::from(y0);
        let t = traj.t0;
        let dt = opts.dt_s;
        let descent = opts.descent.and_then(|d| d.plan(traj, dt));
        Ok(Flight {
            sys,
            traj,
            y,
            t,
            observer: SummaryObserver::new(traj, t, &y, opts.history_every),
            status: Status::Ok,
            detail: String::new(),
            steps: 0,
            dt,
            t_stop,
            plan: opts.schedule.plan(traj, dt),
            long: descent.and_then(|d| d.long_block_at(0, y[2])).unwrap_or(false),
            descent,
            n_full: ((t_stop - t) / dt).floor() as u64,
            n: 0,
            done: false,
        })
    }

    /// The next step, None once the run is over.
    #[inline]
    fn next_step(&self) -> Option<Step> {
        if self.done {
            return None;
        }
        let last = self.n >= self.n_full;
        let m = match self.descent {
            Some(d) if self.long && self.n >= self.plan.n_entry => d.multiplier,
            _ => self.plan.multiplier_at(self.n),
        };
        let n_next = if last {
            self.n_full
        } else {
            (self.n + m).min(self.n_full)
        };
        let h = if last {
            self.t_stop - self.t
        } else {
            (n_next - self.n) as f64 * self.dt
        };
        (h > MIN_LAST_STEP_S).then_some(Step { h, last, n_next })
    }

    /// Step on alone to the end of the run, and its result.
    fn fly_to_end(mut self, v: &Vehicle, opts: &SimulationOptions) -> SimulationResult {
        while let Some(step) = self.next_step() {
            let y_new = rk4_step(&self.sys, self.t, &self.y, step.h);
            self.accept(&step, y_new);
        }
        self.finish(v, opts)
    }

    /// Take `y_new` as the state at the end of `step`; the run is over (no next step) once
    /// it reached its stop time or failed (with its status).
    #[inline]
    fn accept(&mut self, step: &Step, y_new: State) {
        let t_new = if step.last {
            self.t_stop
        } else {
            self.traj.t0 + step.n_next as f64 * self.dt
        };
        self.n = step.n_next;
        self.steps += 1;
        self.done = true;
        if !y_new.iter().all(|c| c.is_finite()) {
            self.status = Status::NonFinite;
            self.detail = format!(
                "a state became non-finite in the step from t = {:.3} s to {t_new:.3} s",
                self.t
            );
            return;
        }
        self.observer.step(
            if step.last { None } else { Some(self.n) },
            self.t,
            &self.y,
            t_new,
            &y_new,
            step.h,
        );
        self.y = y_new;
        self.t = t_new;
        // a block's steps are chosen at its start, from the yaw rate there
        if let Some(long) = self.descent.and_then(|d| d.long_block_at(self.n, self.y[2])) {
            self.long = long;
        }
        if self.y[4].abs() >= EULER_LIMIT_RAD {
            self.status = Status::EulerSingularity;
            self.detail = format!(
                "|theta| reached the Euler limit {EULER_LIMIT_DEG} deg at t = {t_new:.3} s (theta = {:.3} deg)",
                self.y[4].to_degrees()
            );
            return;
        }
        self.done = step.last;
    }

    /// The run's result, with the line-stretch delay flown after a deployment.
    fn finish(self, v: &Vehicle, opts: &SimulationOptions) -> SimulationResult {
        let (summary, history) = self.observer.finish(self.t, &self.y);
        let y_end = self.y.as_slice().try_into().expect("7 states");
        let mut res = SimulationResult::new(self.status, self.detail, self.t, y_end, summary, self.steps, history);
        if self.status == Status::Ok && opts.t_stop_s.is_none() && v.deployment.delay_s > 0.0 {
            line_stretch::fly_delay(&self.sys, self.traj, &mut res, v.deployment.delay_s, self.dt);
        }
        res
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math;
    use crate::trajectory::TrajectoryParams;

    /// Torque-free exact solution (docs/model.md section 7): p constant, (q, r) rotating at Ix p / Iy.
    fn torque_free_error(dt: f64) -> f64 {
        let v = Vehicle::paper();
        let traj = Trajectory::integrate(&v, &TrajectoryParams::nominal(&v)).unwrap();
        let mut inp = SimulationInputs::nominal(&v);
        let (p0, q0, r0) = (1.5, 0.03, -0.02);
        inp.initial = [p0, q0, r0, 0.0, 0.0, 0.0, 0.0];
        let t_stop = traj.t0 + 40.0;
        let opts = SimulationOptions {
            dt_s: dt,
            aerodynamics: false,
            t_stop_s: Some(t_stop),
            ..Default::default()
        };
        let res = simulate(&v, &traj, &inp, &opts);
        assert_eq!(res.status, Status::Ok);
        let w = v.config.mass.ix_kg_m2 * p0 / v.config.mass.iy_kg_m2;
        let tt = t_stop - traj.t0;
        let (q, r) = (
            q0 * math::cos(w * tt) - r0 * math::sin(w * tt),
            q0 * math::sin(w * tt) + r0 * math::cos(w * tt),
        );
        assert!((res.y_end[0] - p0).abs() < 1e-12);
        assert!((res.y_end[6] - p0 * tt).abs() < 1e-9);
        (math::powi(res.y_end[1] - q, 2) + math::powi(res.y_end[2] - r, 2)).sqrt()
    }

    #[test]
    fn torque_free_rk4_is_fourth_order() {
        let e1 = torque_free_error(0.4);
        let e2 = torque_free_error(0.2);
        let order = math::log2(e1 / e2);
        println!("torque-free RK4: errors {e1:e} (dt 0.4 s), {e2:e} (dt 0.2 s), measured order {order:.3}");
        assert!(
            (3.8..=4.2).contains(&order),
            "measured order {order} (errors {e1:e}, {e2:e})"
        );
    }

    #[test]
    fn deploys_at_the_pressure_switch() {
        let v = Vehicle::paper();
        let traj = Trajectory::integrate(&v, &TrajectoryParams::nominal(&v)).unwrap();
        let res = simulate(&v, &traj, &SimulationInputs::nominal(&v), &SimulationOptions::default());
        assert_eq!(res.status, Status::Ok);
        let pd = Trajectory::deployment_pressure_pa();
        let p_at = traj.interpolate(&traj.pressure_pa, res.t_end_s);
        assert!((p_at - pd).abs() < 1e-3 * pd);
        // the event lies between grid steps, not on one
        let frac = ((res.t_end_s - traj.t0) / limits::DEFAULT_DT_S).fract();
        assert!(frac > 1e-9 && frac < 1.0 - 1e-9 || frac == 0.0);
    }

    /// Every field of two results, floats by their bits.
    fn same_result(a: &SimulationResult, b: &SimulationResult) -> bool {
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<u64>>();
        let hist = |r: &SimulationResult| {
            (
                bits(&r.history.t),
                r.history.y.iter().map(|y| bits(y)).collect::<Vec<_>>(),
            )
        };
        let scalars = |r: &SimulationResult| {
            bits(&[
                r.t_end_s,
                r.t_spin_stop_s,
                r.p_peak_maxq_rad_s,
                r.r_peak_rad_s,
                r.alpha_dev_peak_rad,
                r.t_line_stretch_s,
            ])
        };
        (a.status, &a.status_detail, a.steps) == (b.status, &b.status_detail, b.steps)
            && bits(&a.y_end) == bits(&b.y_end)
            && bits(&a.y_line_stretch) == bits(&b.y_line_stretch)
            && scalars(a) == scalars(b)
            && hist(a) == hist(b)
    }

    #[test]
    fn a_pair_flies_as_two_single_runs_bit_for_bit() {
        // flights of different lengths and step plans (entry phases of their own, the paper
        // vehicle's line-stretch delay), one with its history, one that fails at the Euler limit
        // early (the other then flies on alone), one that cannot start; a line-stretch delay
        let mut v = Vehicle::paper();
        v.deployment.delay_s = 1.5;
        let trajectory = |density: f64, gamma_deg: f64| {
            let mut p = TrajectoryParams::nominal(&v);
            (p.density_scale, p.entry_flight_path_rad) = (density, gamma_deg.to_radians());
            Trajectory::integrate(&v, &p).unwrap()
        };
        let (t1, t2) = (trajectory(1.0, -80.0), trajectory(1.3, -60.0));
        let mut spin = SimulationInputs::nominal(&v);
        spin.initial = [3.0, 0.2, -0.1, 0.3, -0.4, 0.0, 1.0];
        spin.aero.cg_dy_m = 0.004;
        let nominal = SimulationInputs::nominal(&v);
        let mut euler = SimulationInputs::nominal(&v);
        euler.initial = [0.0, 0.5, 0.0, 0.0, 1.4, 0.0, 0.0];
        let opts = SimulationOptions::default();
        // with the descent's long steps (blocks of 2 dt while |r| < 0.5 rad/s) in one lane
        let with_history = SimulationOptions {
            history_every: 7,
            descent: Some(DescentSteps { below_r_rad_s: 0.5 }),
            ..opts
        };
        let bad_step = SimulationOptions { dt_s: -1.0, ..opts };
        let cases: [([&Trajectory; 2], [&SimulationInputs; 2], [&SimulationOptions; 2]); 4] = [
            ([&t1, &t2], [&nominal, &spin], [&opts, &with_history]),
            ([&t2, &t1], [&euler, &nominal], [&opts, &opts]),
            ([&t1, &t1], [&spin, &euler], [&with_history, &opts]),
            ([&t1, &t2], [&nominal, &spin], [&bad_step, &opts]),
        ];
        for (k, (traj, inputs, o)) in cases.into_iter().enumerate() {
            let pair = simulate_pair(&v, traj, inputs, o);
            for i in 0..2 {
                let single = simulate(&v, traj[i], inputs[i], o[i]);
                assert!(
                    same_result(&pair[i], &single),
                    "case {k} lane {i}: {:?} vs {:?}",
                    pair[i],
                    single
                );
            }
            assert!(
                !same_result(&pair[0], &pair[1]),
                "case {k}: the lanes are different flights"
            );
        }
        // the cases hold what they say
        let first = simulate_pair(&v, [&t1, &t2], [&nominal, &spin], [&opts, &with_history]);
        assert!(first[0].steps != first[1].steps && first[1].history.t.len() > 10 && first[0].history.t.is_empty());
        assert!(first[0].t_line_stretch_s > first[0].t_end_s + 1.0);
        let no_descent = simulate(
            &v,
            &t2,
            &spin,
            &SimulationOptions {
                descent: None,
                ..with_history
            },
        );
        assert!(
            first[1].steps + 20 < no_descent.steps,
            "long blocks taken: {} vs {} steps",
            first[1].steps,
            no_descent.steps
        );
        assert_eq!(
            simulate_pair(&v, [&t2, &t1], [&euler, &nominal], [&opts, &opts]).map(|r| r.status),
            [Status::EulerSingularity, Status::Ok]
        );
        assert_eq!(
            simulate_pair(&v, [&t1, &t2], [&nominal, &spin], [&bad_step, &opts]).map(|r| r.status),
            [Status::InvalidInput, Status::Ok]
        );
    }

    #[test]
    fn euler_singularity_is_flagged() {
        let v = Vehicle::paper();
        let traj = Trajectory::integrate(&v, &TrajectoryParams::nominal(&v)).unwrap();
        let mut inp = SimulationInputs::nominal(&v);
        inp.initial = [0.0, 0.5, 0.0, 0.0, 1.4, 0.0, 0.0]; // pitching up through 90 deg
        let res = simulate(
            &v,
            &traj,
            &inp,
            &SimulationOptions {
                aerodynamics: false,
                ..Default::default()
            },
        );
        assert_eq!(res.status, Status::EulerSingularity);
        assert!(res.t_end_s < traj.t0 + 1.0);
        assert!(
            res.status_detail
                .starts_with("|theta| reached the Euler limit 89.5 deg at t = "),
            "{}",
            res.status_detail
        );
    }

    #[test]
    fn not_deployed_and_bad_steps_say_why() {
        let v = Vehicle::paper();
        let mut tp = TrajectoryParams::nominal(&v);
        tp.stop_altitude_m = 20_000.0; // stops above the pressure switch
        let traj = Trajectory::integrate(&v, &tp).unwrap();
        let res = simulate(&v, &traj, &SimulationInputs::nominal(&v), &SimulationOptions::default());
        assert_eq!(res.status, Status::NotDeployed);
        assert!(
            res.status_detail.contains("never reached the deployment pressure"),
            "{}",
            res.status_detail
        );
        let res = simulate(
            &v,
            &traj,
            &SimulationInputs::nominal(&v),
            &SimulationOptions {
                dt_s: 0.0,
                ..Default::default()
            },
        );
        assert_eq!(res.status, Status::InvalidInput);
        assert!(
            res.status_detail.starts_with("invalid dt_s: 0 s"),
            "{}",
            res.status_detail
        );
        assert_eq!(
            Status::ALL.iter().map(|s| s.code()).collect::<Vec<_>>(),
            vec![0, 1, 2, 3, 4]
        );
    }
}
