//! Deployment triggers in the two models (the 7-state and the 6-DOF). The definition is
//! [`crate::deployment::DeploymentTrigger`] (re-exported here). In the 7-state model the
//! trajectory is known in advance and the deployment time is found on it
//! ([`deployment_time`]); in the 6-DOF model the trajectory is part of the state, so the
//! event is detected as the loop goes: a trigger is a function of the flight condition at
//! the end of a step ([`TriggerCondition`]) whose residual crosses zero from below at the
//! event (read through a [`TriggerWatch`], which arms a "below a threshold" trigger). The
//! loop interpolates the residual linearly within the step that crosses, then integrates
//! a partial step from that step's start to the interpolated time and refines it (regula
//! falsi on the residual of the integrated state), so the state at the event is
//! integrated, not interpolated.

pub use crate::deployment::{DeploymentTrigger, TriggerCondition, TriggerWatch};
use crate::trajectory::Trajectory;

/// The trigger's view of trajectory node `k`.
fn node_condition(traj: &Trajectory, k: usize) -> TriggerCondition {
    TriggerCondition {
        t_s: traj.t[k],
        altitude_m: traj.altitude_m[k],
        pressure_pa: traj.pressure_pa[k],
        mach: traj.mach[k],
        qbar_pa: traj.qbar_pa[k],
    }
}

/// The time at which `trigger` fires on `traj`, or None if it never does.
///
/// The pressure switch is [`Trajectory::time_of_pressure`] (interpolated in ln p; the
/// paper's rows bit for bit). The time trigger fires exactly at its time when the
/// trajectory covers it. The others: the first node k (scanned with a [`TriggerWatch`])
/// whose residual is >= 0, the time interpolated linearly in the residual within
/// (t_{k-1}, t_k] (the residual is linear in altitude, Mach or qbar, which the trajectory
/// interpolates linearly between nodes, so the quantity at the returned time equals the
/// threshold); at the first node, its time.
pub fn deployment_time(trigger: &DeploymentTrigger, traj: &Trajectory) -> Option<f64> {
    match *trigger {
        DeploymentTrigger::PressureSwitch { pressure_pa } => traj.time_of_pressure(pressure_pa),
        DeploymentTrigger::Time { t_s } => (!traj.is_empty() && t_s >= traj.t0 && t_s <= traj.t_end()).then_some(t_s),
        _ => {
            let watch = TriggerWatch::new(*trigger);
            let mut prev = f64::NEG_INFINITY;
            for k in 0..traj.len() {
                let g = watch.observe(&node_condition(traj, k));
                if g >= 0.0 {
                    if k == 0 {
                        return Some(traj.t[0]);
                    }
                    return Some(traj.t[k - 1] + prev / (prev - g) * traj.dt);
                }
                prev = g;
            }
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::TrajectoryParams;
    use crate::vehicle::Vehicle;

    fn paper_trajectory() -> Trajectory {
        let v = Vehicle::paper();
        let mut p = TrajectoryParams::nominal(&v);
        p.stop_altitude_m = 0.0;
        Trajectory::integrate(&v, &p).unwrap()
    }

    #[test]
    fn each_trigger_fires_where_the_trajectory_says() {
        let tr = paper_trajectory();
        let at = |c: &[f64], t: f64| tr.interpolate(c, t);
        // the paper's switch: the same time as the pressure lookup, bit for bit
        let p = DeploymentTrigger::paper();
        let DeploymentTrigger::PressureSwitch { pressure_pa } = p else {
            unreachable!()
        };
        assert_eq!(
            deployment_time(&p, &tr).unwrap().to_bits(),
            tr.time_of_pressure(pressure_pa).unwrap().to_bits()
        );
        // altitude: the interpolated altitude is the threshold, and every earlier node is above it
        let t = deployment_time(&DeploymentTrigger::Altitude { altitude_m: 8000.0 }, &tr).unwrap();
        assert!(
            (at(&tr.altitude_m, t) - 8000.0).abs() < 1e-6,
            "{}",
            at(&tr.altitude_m, t)
        );
        assert!(tr.t.iter().zip(&tr.altitude_m).all(|(&tk, &h)| tk >= t || h > 8000.0));
        // time: exactly at the time
        let t_fire = tr.t0 + 123.456;
        assert_eq!(
            deployment_time(&DeploymentTrigger::Time { t_s: t_fire }, &tr),
            Some(t_fire)
        );
        assert_eq!(
            deployment_time(&DeploymentTrigger::Time { t_s: tr.t_end() + 1.0 }, &tr),
            None
        );
        // dynamic pressure below 5 kPa: after the maximum (at entry qbar is below it too)
        let imax = tr.max_qbar_index();
        let q_thr = 5000.0;
        assert!(tr.qbar_pa[0] < q_thr && tr.qbar_pa[imax] > q_thr);
        let t = deployment_time(&DeploymentTrigger::QbarBelow { qbar_pa: q_thr }, &tr).unwrap();
        assert!(t > tr.t[imax], "fires after the maximum: {t} vs {}", tr.t[imax]);
        assert!((at(&tr.qbar_pa, t) - q_thr).abs() < 1e-6);
        // the first downward crossing: qbar stays above the threshold from the maximum to t
        assert!((imax..tr.len()).filter(|&k| tr.t[k] < t).all(|k| tr.qbar_pa[k] > q_thr));
        // Mach 0.8 (entry Mach ~6 is above: armed at once)
        let t = deployment_time(&DeploymentTrigger::MachBelow { mach: 0.8 }, &tr).unwrap();
        assert!((at(&tr.mach, t) - 0.8).abs() < 1e-9);
        assert!(tr.t.iter().zip(&tr.mach).all(|(&tk, &m)| tk >= t || m > 0.8));
        // a threshold the flight never falls below: None
        assert_eq!(deployment_time(&DeploymentTrigger::MachBelow { mach: 0.01 }, &tr), None);
        assert_eq!(
            deployment_time(&DeploymentTrigger::QbarBelow { qbar_pa: 1e6 }, &tr),
            None
        );
    }
}
