//! The attitude run's step schedule: where the fixed RK4 steps fall. A schedule is
//! piecewise constant, in whole multiples of the base step dt on the grid t0 + n dt, and
//! decided per sample from its trajectory alone (known before the attitude run), so every
//! run is still a fixed-step RK4 integration: no error estimate, no rejected step.
//!
//! - [`StepSchedule::Uniform`]: dt from entry to deployment.
//! - [`StepSchedule::Entry`]: `multiplier` dt from entry until the dynamic pressure first
//!   reaches `qbar_fraction` of its peak (the node where it does, rounded down to a whole
//!   long step), dt from there to deployment. The default scheme's values are
//!   [`crate::scheme::ENTRY_PHASE_QBAR_FRACTION`] and [`crate::scheme::ENTRY_STEP_MULTIPLIER`].

use crate::trajectory::Trajectory;

/// Where the attitude RK4 steps fall (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepSchedule {
    /// One step dt from entry to deployment.
    Uniform,
    /// `multiplier` dt until qbar first reaches `qbar_fraction` of its peak, then dt.
    Entry {
        /// Fraction of the peak dynamic pressure that ends the entry phase.
        qbar_fraction: f64,
        /// The entry phase's step, in units of dt (>= 1).
        multiplier: u64,
    },
}

/// A schedule resolved on one trajectory: the entry phase covers the grid indices
/// n < `n_entry` (time t0 + n dt) in steps of `multiplier`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct StepPlan {
    /// Grid index where the entry phase ends (a multiple of `multiplier`).
    pub n_entry: u64,
    /// The entry phase's step, in units of dt.
    pub multiplier: u64,
}

impl StepPlan {
    /// The uniform plan.
    pub const UNIFORM: StepPlan = StepPlan { n_entry: 0, multiplier: 1 };

    /// The step, in units of dt, from grid index n.
    #[inline]
    pub fn multiplier_at(&self, n: u64) -> u64 {
        if n < self.n_entry {
            self.multiplier
        } else {
            1
        }
    }
}

impl StepSchedule {
    /// The plan of this schedule on `traj` with base step `dt` (grid from `traj.t0`).
    pub fn plan(&self, traj: &Trajectory, dt: f64) -> StepPlan {
        match *self {
            StepSchedule::Uniform => StepPlan::UNIFORM,
            StepSchedule::Entry { qbar_fraction, multiplier } => {
                let m = multiplier.max(1);
                if traj.is_empty() || m == 1 {
                    return StepPlan::UNIFORM;
                }
                let qmax = traj.qbar_pa[traj.max_qbar_index()];
                let k = traj.qbar_pa.iter().position(|&q| q >= qbar_fraction * qmax).unwrap_or(0);
                let n = ((traj.t[k] - traj.t0) / dt).floor().max(0.0) as u64;
                StepPlan { n_entry: n / m * m, multiplier: m }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::trajectory::TrajectoryParams;
    use crate::vehicle::Vehicle;

    #[test]
    fn the_entry_phase_ends_on_a_long_step_before_qbar_reaches_its_fraction() {
        let v = Vehicle::paper();
        let traj = Trajectory::integrate(&v, &TrajectoryParams::nominal(&v)).unwrap();
        let dt = 0.1;
        let plan = StepSchedule::Entry { qbar_fraction: 0.05, multiplier: 2 }.plan(&traj, dt);
        assert_eq!(plan.n_entry % 2, 0);
        let t_end = traj.t0 + plan.n_entry as f64 * dt;
        let qmax = traj.qbar_pa[traj.max_qbar_index()];
        // the phase ends at the first node where qbar reaches 5 % of its peak, or less than one long step before
        let k = traj.qbar_pa.iter().position(|&q| q >= 0.05 * qmax).unwrap();
        assert!(traj.qbar_pa[k - 1] < 0.05 * qmax);
        assert!(t_end <= traj.t[k] + 1e-9 && t_end > traj.t[k] - 2.0 * dt, "{t_end} vs node {}", traj.t[k]);
        // the paper's trajectory: 5 % of the 33.5 kPa peak at 52 km, 19.6 s after entry
        assert!((t_end - traj.t0 - 19.6).abs() < 0.3, "{}", t_end - traj.t0);
        assert_eq!(StepSchedule::Uniform.plan(&traj, dt), StepPlan::UNIFORM);
        assert_eq!((plan.multiplier_at(0), plan.multiplier_at(plan.n_entry - 2), plan.multiplier_at(plan.n_entry)), (2, 2, 1));
    }
}
