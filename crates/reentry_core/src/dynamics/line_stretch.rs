//! The line-stretch delay of the 7-state model (docs/model.md section 2a): from the
//! deployment trigger the payload keeps flying `delay_s` under the same equations (the
//! same attitude system on the same trajectory: the canopy's force is not modelled before
//! line stretch), integrated by RK4 in n = ceil(delay / dt) equal steps of at most the
//! run's step. The state at the trigger stays the run's end state (`y_end`); the state
//! at line stretch is `y_line_stretch` at `t_line_stretch_s`.
//!
//! A sample whose delay reaches the Euler limit, a non-finite state or the trajectory's
//! end (the ground) before line stretch fails with that status and a detail that says
//! "during the line-stretch delay".

use super::attitude::{AttitudeSystem, State};
use super::{SimulationResult, Status};
use crate::limits::{EULER_LIMIT_DEG, EULER_LIMIT_RAD};
use crate::rk4::rk4_step;
use crate::trajectory::Trajectory;

/// Fly `delay_s` from the end of `res` (the trigger) and record the state at line stretch
/// in `res` (or its failure).
pub fn fly_delay(sys: &AttitudeSystem, traj: &Trajectory, res: &mut SimulationResult, delay_s: f64, dt_s: f64) {
    let t0 = res.t_end_s;
    let t_ls = t0 + delay_s;
    if t_ls > traj.t_end() {
        res.status = Status::NotDeployed;
        res.status_detail = format!(
            "line stretch at t = {t_ls:.3} s ({delay_s} s after the trigger at {t0:.3} s) lies after the trajectory's end at t = {:.3} s (altitude {:.0} m)",
            traj.t_end(),
            traj.altitude_m.last().copied().unwrap_or(f64::NAN)
        );
        return;
    }
    let n = (delay_s / dt_s).ceil().max(1.0) as usize;
    let h = delay_s / n as f64;
    let mut y = State::from(res.y_end);
    for k in 0..n {
        let t = t0 + k as f64 * h;
        y = rk4_step(sys, t, &y, h);
        res.steps += 1;
        if !y.iter().all(|c| c.is_finite()) {
            res.status = Status::NonFinite;
            res.status_detail =
                format!("a state became non-finite during the line-stretch delay, in the step from t = {t:.3} s");
            return;
        }
        if y[4].abs() >= EULER_LIMIT_RAD {
            res.status = Status::EulerSingularity;
            res.status_detail = format!(
                "|theta| reached the Euler limit {EULER_LIMIT_DEG} deg during the line-stretch delay at t = {:.3} s (theta = {:.3} deg)",
                t + h,
                y[4].to_degrees()
            );
            return;
        }
    }
    res.t_line_stretch_s = t_ls;
    res.y_line_stretch = y.as_slice().try_into().expect("7 states");
}
