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
//!
//! On top of either, a vehicle may take long steps in its slow descent ([`DescentSteps`]):
//! once qbar, past its peak, has fallen below [`limits::DESCENT_QBAR_FRACTION`] of it, the
//! run goes in blocks of two node intervals (a whole number of long steps) and flies a
//! block in steps of [`limits::DESCENT_STEP_MULTIPLIER`] x dt when the yaw rate |r| at the
//! block's start is below the vehicle's `descent_long_step_below_r_dps`, else in steps of
//! dt. That choice reads the sample's own state (at fixed points of the step grid), so a
//! sample's steps are still a function of its inputs alone, with no error estimate and no
//! rejected step: the same rows on any thread count, in pairs or alone.

use crate::limits;
use crate::trajectory::Trajectory;

/// Long steps in the slow descent (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DescentSteps {
    /// The yaw rate below which a block is flown in long steps, rad/s.
    pub below_r_rad_s: f64,
}

/// [`DescentSteps`] resolved on one trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DescentPlan {
    /// Grid index where the descent starts (a multiple of `block`).
    pub n_start: u64,
    /// Grid indices per block (a multiple of `multiplier`).
    pub block: u64,
    /// The long step, in units of dt.
    pub multiplier: u64,
    /// Long steps below this |r|, rad/s.
    pub below_r_rad_s: f64,
}

impl DescentSteps {
    /// The plan on `traj` with base step `dt`: blocks of two node intervals (rounded to
    /// whole steps, at least two long steps), from the first node past the peak where qbar
    /// is below [`limits::DESCENT_QBAR_FRACTION`] of it, rounded up to a block (None when
    /// qbar never falls that low before the trajectory ends).
    pub fn plan(&self, traj: &Trajectory, dt: f64) -> Option<DescentPlan> {
        if traj.is_empty() {
            return None;
        }
        let m = limits::DESCENT_STEP_MULTIPLIER;
        let per_node = ((traj.dt / dt).round() as u64).max(1);
        let block = (2 * per_node).div_ceil(m) * m;
        let k_peak = traj.max_qbar_index();
        let q_peak = traj.qbar_pa[k_peak];
        let k = (k_peak..traj.len()).find(|&k| traj.qbar_pa[k] < limits::DESCENT_QBAR_FRACTION * q_peak)?;
        let n = ((traj.t[k] - traj.t0) / dt).ceil().max(0.0) as u64;
        Some(DescentPlan {
            n_start: n.div_ceil(block) * block,
            block,
            multiplier: m,
            below_r_rad_s: self.below_r_rad_s,
        })
    }
}

impl DescentPlan {
    /// At grid index `n` with yaw rate `r` (rad/s): whether the block starting there is flown in
    /// long steps, or None when no block starts at `n` (before the descent, or inside a block).
    #[inline]
    pub fn long_block_at(&self, n: u64, r: f64) -> Option<bool> {
        (n >= self.n_start && n % self.block == 0).then(|| r.abs() < self.below_r_rad_s)
    }
}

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
    pub const UNIFORM: StepPlan = StepPlan {
        n_entry: 0,
        multiplier: 1,
    };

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
            StepSchedule::Entry {
                qbar_fraction,
                multiplier,
            } => {
                let m = multiplier.max(1);
                if traj.is_empty() || m == 1 {
                    return StepPlan::UNIFORM;
                }
                let qmax = traj.qbar_pa[traj.max_qbar_index()];
                let k = traj
                    .qbar_pa
                    .iter()
                    .position(|&q| q >= qbar_fraction * qmax)
                    .unwrap_or(0);
                let n = ((traj.t[k] - traj.t0) / dt).floor().max(0.0) as u64;
                StepPlan {
                    n_entry: n / m * m,
                    multiplier: m,
                }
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
        let plan = StepSchedule::Entry {
            qbar_fraction: 0.05,
            multiplier: 2,
        }
        .plan(&traj, dt);
        assert_eq!(plan.n_entry % 2, 0);
        let t_end = traj.t0 + plan.n_entry as f64 * dt;
        let qmax = traj.qbar_pa[traj.max_qbar_index()];
        // the phase ends at the first node where qbar reaches 5 % of its peak, or less than one long step before
        let k = traj.qbar_pa.iter().position(|&q| q >= 0.05 * qmax).unwrap();
        assert!(traj.qbar_pa[k - 1] < 0.05 * qmax);
        assert!(
            t_end <= traj.t[k] + 1e-9 && t_end > traj.t[k] - 2.0 * dt,
            "{t_end} vs node {}",
            traj.t[k]
        );
        // the paper's trajectory: 5 % of the 33.5 kPa peak at 52 km, 19.6 s after entry
        assert!((t_end - traj.t0 - 19.6).abs() < 0.3, "{}", t_end - traj.t0);
        assert_eq!(StepSchedule::Uniform.plan(&traj, dt), StepPlan::UNIFORM);
        assert_eq!(
            (
                plan.multiplier_at(0),
                plan.multiplier_at(plan.n_entry - 2),
                plan.multiplier_at(plan.n_entry)
            ),
            (2, 2, 1)
        );
    }

    #[test]
    fn the_descent_flies_long_steps_while_the_yaw_rate_is_below_its_limit() {
        use crate::dynamics::{simulate, SimulationInputs, SimulationOptions};
        let v = Vehicle::paper();
        let mut tp = TrajectoryParams::nominal(&v);
        tp.dt_s = 0.4;
        let traj = Trajectory::integrate(&v, &tp).unwrap();
        let dt = 0.08;
        // the plan: blocks of two node intervals (10 steps of dt, 5 long ones), from the first
        // block start at or after the node past the peak where qbar < 20 % of it
        let plan = DescentSteps { below_r_rad_s: 1.0 }.plan(&traj, dt).unwrap();
        assert_eq!((plan.block, plan.multiplier, plan.n_start % plan.block), (10, 2, 0));
        let k_peak = traj.max_qbar_index();
        let q_peak = traj.qbar_pa[k_peak];
        let t_start = traj.t0 + plan.n_start as f64 * dt;
        let k = (k_peak..traj.len()).find(|&k| traj.qbar_pa[k] < 0.2 * q_peak).unwrap();
        assert!(
            t_start >= traj.t[k] - 1e-9 && t_start < traj.t[k] + 10.0 * dt,
            "{t_start} vs {}",
            traj.t[k]
        );
        assert!(traj.qbar_pa[k - 1] >= 0.2 * q_peak);
        // a flat spin (c.g. offset): with the limit above every rate the descent is all long
        // steps, with 0 none (the same run as without the rule, bit for bit), in between the
        // steps follow |r|
        let mut inputs = SimulationInputs::nominal(&v);
        inputs.aero.cg_dy_m = 0.005;
        let run = |descent: Option<DescentSteps>| {
            simulate(
                &v,
                &traj,
                &inputs,
                &SimulationOptions {
                    dt_s: dt,
                    descent,
                    ..Default::default()
                },
            )
        };
        let limit = |dps: f64| {
            Some(DescentSteps {
                below_r_rad_s: f64::to_radians(dps),
            })
        };
        let (none, zero, all) = (run(None), run(limit(0.0)), run(limit(1e4)));
        // half the spin's peak: the rate crosses it in the descent
        let half_peak = 0.5 * none.r_peak_rad_s.to_degrees();
        let mid = run(limit(half_peak));
        assert_eq!(
            (zero.steps, zero.y_end.map(f64::to_bits)),
            (none.steps, none.y_end.map(f64::to_bits))
        );
        let descent_steps = ((none.t_end_s - t_start) / dt).floor() as usize;
        assert!(
            none.steps - all.steps >= descent_steps / 2 - 1 && none.steps - all.steps <= descent_steps / 2 + 1,
            "{} {} {descent_steps}",
            none.steps,
            all.steps
        );
        assert!(
            mid.steps > all.steps && mid.steps < none.steps,
            "{} {} {}",
            all.steps,
            mid.steps,
            none.steps
        );
        // the rule only moves the deployment rates by the step error
        for (a, b) in [(&all, &none), (&mid, &none)] {
            for i in 0..3 {
                assert!(
                    (a.y_end[i] - b.y_end[i]).abs().to_degrees() < 0.05,
                    "{:?} vs {:?}",
                    a.y_end,
                    b.y_end
                );
            }
        }
        println!("a flat spin: {} steps with dt throughout, {} with long steps below {half_peak:.0} deg/s, {} with every descent step long", none.steps, mid.steps, all.steps);
        // no descent before the trajectory ends: no plan
        let mut short = tp;
        short.stop_altitude_m = 40_000.0;
        let high = Trajectory::integrate(&v, &short).unwrap();
        assert!(DescentSteps { below_r_rad_s: 1.0 }.plan(&high, dt).is_none());
    }
}
