//! The seven attitude equations of the paper, Eq. (6)-(11) (MODEL.md section 7),
//! in aeroballistic axes (which share the body's pitch and yaw rates, not its
//! roll rate), integrated by fixed-step RK4 from the entry to parachute deployment.
//!
//! dp/dt = L/Ix                                                    (9a)
//! dq/dt = (M - r p Ix)/Iy                                         (9b)
//! dr/dt = (N + q p Ix)/Iy                                         (9c)
//! dphi/dt = (q sin(phi) + r cos(phi)) tan(theta)                  (8a)
//! dtheta/dt = q cos(phi) - r sin(phi)                             (8b, printed with sin(theta): a typo)
//! dpsi/dt = (q sin(phi) + r cos(phi)) / cos(theta)                (8c)
//! dphi_b/dt = p                                                   (10)
//!
//! The inertial z axis is along the (nominal) velocity, so alpha = 90 deg + theta.
//! State vector order: [p, q, r, phi, theta, psi, phi_b], rad and rad/s.

use crate::aero::moments::{AeroTimeline, MomentModel, SampleAero};
use crate::rk4::{rk4_step, OdeSystem};
use crate::trajectory::Trajectory;
use crate::vehicle::Vehicle;
use nalgebra::SVector;

/// The attitude state [p, q, r, phi, theta, psi, phi_b].
pub type State = SVector<f64, 7>;

/// Default attitude step, s, from the convergence study in `docs/convergence.md`
/// (halving it changes the deployment rates by less than 0.01 deg/s).
pub const DEFAULT_DT_S: f64 = 0.05;

/// |theta| at which a sample is stopped as having reached the Euler singularity
/// of the 3-2-1 angles (alpha within 0.5 deg of 0 or 180 deg).
pub const EULER_LIMIT_RAD: f64 = 89.5 * std::f64::consts::PI / 180.0;

/// Fraction of the peak dynamic pressure that bounds the "maximum dynamic pressure
/// window" used for the peak roll rate there.
pub const MAXQ_WINDOW_FRACTION: f64 = 0.8;

/// Fraction of the peak dynamic pressure that marks "re-entry has started", after
/// which the peak pitch deviation |alpha - 90 deg| is taken.
pub const REENTRY_QBAR_FRACTION: f64 = 0.1;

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
    pub const ALL: [Status; 5] = [Status::Ok, Status::EulerSingularity, Status::NonFinite, Status::NotDeployed, Status::InvalidInput];
}

/// The attitude ODE of one sample.
pub struct AttitudeSystem<'a> {
    /// Moment model (vehicle aero, stations, sample parameters).
    pub model: MomentModel<'a>,
    /// The flight-condition parts of the moments at the trajectory nodes.
    pub timeline: AeroTimeline,
    /// Ix, kg m^2.
    pub ix: f64,
    /// Iy = Iz, kg m^2.
    pub iy: f64,
    /// False to switch the aerodynamic moments off (torque-free verification).
    pub aerodynamics: bool,
}

impl OdeSystem<7> for AttitudeSystem<'_> {
    #[inline]
    fn derivative(&self, t: f64, y: &State) -> State {
        let (p, q, r, phi, theta, phib) = (y[0], y[1], y[2], y[3], y[4], y[6]);
        let (st, ct) = theta.sin_cos();
        // alpha = 90 deg + theta: sin(alpha) = cos(theta), cos(alpha) = -sin(theta)
        let [l, m, n] = if self.aerodynamics { self.model.moments_at_sc(&self.timeline, t, ct, -st, p, q, r, phib) } else { [0.0; 3] };
        let (sf, cf) = phi.sin_cos();
        let a = q * sf + r * cf;
        State::from([l / self.ix, (m - r * p * self.ix) / self.iy, (n + q * p * self.ix) / self.iy, a * st / ct, q * cf - r * sf, a / ct, p])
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
            aero: SampleAero { dy_m: c.cg.dy_m, dz_m: c.cg.dz_m, clp: c.aero.clp, cnr: c.aero.cnr, side: 1.0, cs_scale: 1.0 },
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
    /// RK4 step, s.
    pub dt_s: f64,
    /// Record the history every this many steps (0: no history).
    pub history_every: usize,
    /// Aerodynamic moments on (false only for verification).
    pub aerodynamics: bool,
    /// Stop time, s (None: the deployment time).
    pub t_stop_s: Option<f64>,
}

impl Default for SimulationOptions {
    fn default() -> Self {
        SimulationOptions { dt_s: DEFAULT_DT_S, history_every: 0, aerodynamics: true, t_stop_s: None }
    }
}

/// Decimated time history of one simulation.
#[derive(Debug, Clone, Default)]
pub struct History {
    /// Time, s.
    pub t: Vec<f64>,
    /// States at those times.
    pub y: Vec<[f64; 7]>,
}

/// Summary of one simulation.
#[derive(Debug, Clone)]
pub struct SimulationResult {
    /// How it ended.
    pub status: Status,
    /// Time reached (deployment time when ok), s.
    pub t_end_s: f64,
    /// State at `t_end_s`.
    pub y_end: [f64; 7],
    /// First time the spin p reached zero (sign change from the initial spin), s; NaN if never or p0 = 0.
    pub t_spin_stop_s: f64,
    /// Peak |p| in the maximum dynamic pressure window, rad/s.
    pub p_peak_maxq: f64,
    /// Peak |r| over the flight, rad/s.
    pub r_peak: f64,
    /// Peak |alpha - 90 deg| = |theta| after re-entry started, rad.
    pub alpha_dev_peak: f64,
    /// Number of RK4 steps taken.
    pub steps: usize,
    /// Recorded history (empty unless requested).
    pub history: History,
}

/// Simulate one sample from the trajectory's first node to deployment.
pub fn simulate(v: &Vehicle, traj: &Trajectory, inputs: &SimulationInputs, opts: &SimulationOptions) -> SimulationResult {
    let y0 = inputs.initial;
    let mut res = SimulationResult {
        status: Status::Ok,
        t_end_s: traj.t0,
        y_end: y0,
        t_spin_stop_s: f64::NAN,
        p_peak_maxq: 0.0,
        r_peak: y0[2].abs(),
        alpha_dev_peak: 0.0,
        steps: 0,
        history: History::default(),
    };
    let t_stop = match opts.t_stop_s.or_else(|| traj.time_of_pressure(Trajectory::deployment_pressure_pa())) {
        Some(t) if traj.len() >= 2 && t <= traj.t_end() => t,
        _ => {
            res.status = Status::NotDeployed;
            return res;
        }
    };
    let model = MomentModel::new(&v.aero, inputs.x_cg_m, inputs.aero);
    let timeline = AeroTimeline::new(&v.aero, &model.stations, traj);
    let sys = AttitudeSystem {
        model,
        timeline,
        ix: v.config.mass.ix_kg_m2,
        iy: v.config.mass.iy_kg_m2,
        aerodynamics: opts.aerodynamics,
    };
    // Windows of the summary, from the trajectory alone.
    let imax = traj.max_qbar_index();
    let qmax = traj.qbar_pa[imax];
    // The window [t_a, t_b] where qbar >= MAXQ_WINDOW_FRACTION * qmax, its edges
    // interpolated between trajectory nodes; |p| is sampled at the steps inside it and,
    // interpolated within the step, at its edges (second-order in dt).
    let q_w = MAXQ_WINDOW_FRACTION * qmax;
    let first = traj.qbar_pa.iter().position(|&q| q >= q_w).unwrap_or(imax);
    let last = traj.qbar_pa.iter().rposition(|&q| q >= q_w).unwrap_or(imax);
    let cross = |k0: usize, k1: usize| {
        let (a, b) = (traj.qbar_pa[k0], traj.qbar_pa[k1]);
        traj.t[k0] + (q_w - a) / (b - a) * (traj.t[k1] - traj.t[k0])
    };
    let t_a = if first > 0 { cross(first - 1, first) } else { traj.t[0] };
    let t_b = if last + 1 < traj.len() { cross(last, last + 1) } else { traj.t_end() };
    let t_reentry = traj.qbar_pa.iter().position(|&q| q >= REENTRY_QBAR_FRACTION * qmax).map_or(traj.t0, |k| traj.t[k]);
    let spin0 = y0[0].signum() * (y0[0] != 0.0) as i32 as f64;

    let mut y = State::from(y0);
    let mut t = traj.t0;
    let dt = opts.dt_s;
    let n_full = ((t_stop - t) / dt).floor() as usize;
    let record = |res: &mut SimulationResult, t: f64, y: &State| {
        res.history.t.push(t);
        res.history.y.push(y.as_slice().try_into().expect("7 states"));
    };
    if opts.history_every > 0 {
        record(&mut res, t, &y);
    }
    for k in 0..=n_full {
        let h = if k < n_full { dt } else { t_stop - t };
        if h <= 1e-12 {
            break;
        }
        let y_new = rk4_step(&sys, t, &y, h);
        let t_new = if k < n_full { traj.t0 + (k + 1) as f64 * dt } else { t_stop };
        res.steps += 1;
        if !y_new.iter().all(|c| c.is_finite()) {
            res.status = Status::NonFinite;
            break;
        }
        if spin0 != 0.0 && res.t_spin_stop_s.is_nan() && y_new[0] * spin0 <= 0.0 {
            let (a, b) = (y[0], y_new[0]);
            res.t_spin_stop_s = t + h * a / (a - b);
        }
        res.r_peak = res.r_peak.max(y_new[2].abs());
        if t_new >= t_a && t_new <= t_b {
            res.p_peak_maxq = res.p_peak_maxq.max(y_new[0].abs());
        }
        for edge in [t_a, t_b] {
            if edge > t && edge <= t_new {
                let f = (edge - t) / h;
                res.p_peak_maxq = res.p_peak_maxq.max((y[0] + f * (y_new[0] - y[0])).abs());
            }
        }
        if t_new >= t_reentry {
            res.alpha_dev_peak = res.alpha_dev_peak.max(y_new[4].abs());
        }
        y = y_new;
        t = t_new;
        if opts.history_every > 0 && (k + 1) % opts.history_every == 0 {
            record(&mut res, t, &y);
        }
        if y[4].abs() >= EULER_LIMIT_RAD {
            res.status = Status::EulerSingularity;
            break;
        }
    }
    if opts.history_every > 0 && res.history.t.last() != Some(&t) {
        record(&mut res, t, &y);
    }
    res.t_end_s = t;
    res.y_end = y.as_slice().try_into().expect("7 states");
    res
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::TrajectoryParams;

    /// Torque-free exact solution (MODEL section 7): p constant, (q, r) rotating at Ix p / Iy.
    fn torque_free_error(dt: f64) -> f64 {
        let v = Vehicle::paper();
        let traj = Trajectory::integrate(&v, &TrajectoryParams::nominal(&v)).unwrap();
        let mut inp = SimulationInputs::nominal(&v);
        let (p0, q0, r0) = (1.5, 0.03, -0.02);
        inp.initial = [p0, q0, r0, 0.0, 0.0, 0.0, 0.0];
        let t_stop = traj.t0 + 40.0;
        let opts = SimulationOptions { dt_s: dt, aerodynamics: false, t_stop_s: Some(t_stop), ..Default::default() };
        let res = simulate(&v, &traj, &inp, &opts);
        assert_eq!(res.status, Status::Ok);
        let w = v.config.mass.ix_kg_m2 * p0 / v.config.mass.iy_kg_m2;
        let tt = t_stop - traj.t0;
        let (q, r) = (q0 * (w * tt).cos() - r0 * (w * tt).sin(), q0 * (w * tt).sin() + r0 * (w * tt).cos());
        assert!((res.y_end[0] - p0).abs() < 1e-12);
        assert!((res.y_end[6] - p0 * tt).abs() < 1e-9);
        ((res.y_end[1] - q).powi(2) + (res.y_end[2] - r).powi(2)).sqrt()
    }

    #[test]
    fn torque_free_rk4_is_fourth_order() {
        let e1 = torque_free_error(0.4);
        let e2 = torque_free_error(0.2);
        let order = (e1 / e2).log2();
        println!("torque-free RK4: errors {e1:e} (dt 0.4 s), {e2:e} (dt 0.2 s), measured order {order:.3}");
        assert!((3.8..=4.2).contains(&order), "measured order {order} (errors {e1:e}, {e2:e})");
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
        let frac = ((res.t_end_s - traj.t0) / DEFAULT_DT_S).fract();
        assert!(frac > 1e-9 && frac < 1.0 - 1e-9 || frac == 0.0);
    }

    #[test]
    fn euler_singularity_is_flagged() {
        let v = Vehicle::paper();
        let traj = Trajectory::integrate(&v, &TrajectoryParams::nominal(&v)).unwrap();
        let mut inp = SimulationInputs::nominal(&v);
        inp.initial = [0.0, 0.5, 0.0, 0.0, 1.4, 0.0, 0.0]; // pitching up through 90 deg
        let res = simulate(&v, &traj, &inp, &SimulationOptions { aerodynamics: false, ..Default::default() });
        assert_eq!(res.status, Status::EulerSingularity);
        assert!(res.t_end_s < traj.t0 + 1.0);
    }
}
