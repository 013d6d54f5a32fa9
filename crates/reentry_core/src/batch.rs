//! The Monte Carlo batch runner: samples in, one outcome per sample out, in
//! parallel with rayon. Each sample's outcome depends only on its own inputs, so
//! the results are identical for any number of threads and any chunking.
//! A failed sample keeps its place with a status that says why.

use crate::aero::moments::SampleAero;
use crate::dynamics::{simulate, SimulationInputs, SimulationOptions, SimulationResult, Status};
use crate::trajectory::{Trajectory, TrajectoryParams};
use crate::vehicle::Vehicle;
use crate::constants::DEPLOYMENT_ALTITUDE_M;
use rayon::prelude::*;

/// A sample's trajectory stops this far below the parachute switch altitude (the
/// switch reads the standard pressure, which no dispersion changes, so deployment
/// always happens above this stop).
pub const TRAJECTORY_STOP_MARGIN_M: f64 = 1000.0;

/// The dispersed inputs of one sample (absolute values, SI, radians).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Axial c.g. shift from the vehicle's c.g., m (positive aft).
    pub dx_cg_m: f64,
    /// c.g. offset along body y, m.
    pub dy_m: f64,
    /// c.g. offset along body z, m.
    pub dz_m: f64,
    /// Roll damping C_lp.
    pub clp: f64,
    /// Yaw damping C_nr.
    pub cnr: f64,
    /// Separation side: +1, -1 or 0.
    pub side: f64,
    /// Scale on C_s.
    pub cs_scale: f64,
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
}

impl Sample {
    /// The vehicle's nominal case as a sample.
    pub fn nominal(v: &Vehicle) -> Self {
        let s = SimulationInputs::nominal(v);
        Sample {
            dx_cg_m: 0.0,
            dy_m: s.aero.dy_m,
            dz_m: s.aero.dz_m,
            clp: s.aero.clp,
            cnr: s.aero.cnr,
            side: s.aero.side,
            cs_scale: s.aero.cs_scale,
            initial: s.initial,
            mass_scale: 1.0,
            drag_scale: 1.0,
            density_scale: 1.0,
            flight_path_rad: v.config.entry.flight_path_deg.to_radians(),
        }
    }

    /// Whether every input is inside its allowed range.
    pub fn is_valid(&self, v: &Vehicle) -> bool {
        let f = |x: f64| x.is_finite();
        let x_cg = v.x_cg_m + self.dx_cg_m;
        let r_local = v.body.local_diameter(x_cg) / 2.0;
        self.initial.iter().all(|&x| f(x))
            && self.initial[4].abs() < crate::dynamics::EULER_LIMIT_RAD
            && f(self.clp)
            && f(self.cnr)
            && [-1.0, 0.0, 1.0].contains(&self.side)
            && f(self.cs_scale)
            && self.cs_scale >= 0.0
            && x_cg > 0.0
            && x_cg < v.body.length_m
            && self.dy_m.hypot(self.dz_m) < r_local
            && self.mass_scale > 0.0
            && f(self.mass_scale)
            && (1e-3..=100.0).contains(&self.drag_scale)
            && (1e-3..=100.0).contains(&self.density_scale)
            && (-90f64.to_radians()..=-0.1f64.to_radians()).contains(&self.flight_path_rad)
    }

    fn trajectory_params(&self, v: &Vehicle, dt_s: f64) -> TrajectoryParams {
        let mut p = TrajectoryParams::nominal(v);
        p.mass_kg *= self.mass_scale;
        p.drag_scale = self.drag_scale;
        p.density_scale = self.density_scale;
        p.entry_flight_path_rad = self.flight_path_rad;
        p.dt_s = dt_s;
        // the attitude run ends at the pressure switch: no need to fly the trajectory further down
        p.stop_altitude_m = (DEPLOYMENT_ALTITUDE_M - TRAJECTORY_STOP_MARGIN_M).max(0.0);
        p
    }
}

/// Options of a batch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatchOptions {
    /// Attitude simulation options (the history decimation applies to samples with `history` set).
    pub simulation: SimulationOptions,
    /// Trajectory step, s.
    pub trajectory_dt_s: f64,
}

impl Default for BatchOptions {
    fn default() -> Self {
        BatchOptions { simulation: SimulationOptions::default(), trajectory_dt_s: crate::trajectory::DEFAULT_TRAJECTORY_DT_S }
    }
}

/// Everything a sample returns.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The attitude simulation's result (status, final state, summary, history).
    pub sim: SimulationResult,
    /// Altitude at the end (deployment), m.
    pub altitude_m: f64,
    /// Speed at the end, m/s.
    pub speed_m_s: f64,
    /// Mach at the end.
    pub mach: f64,
    /// Dynamic pressure at the end, Pa.
    pub qbar_pa: f64,
    /// Time of maximum dynamic pressure, s.
    pub t_maxq_s: f64,
    /// Maximum dynamic pressure, Pa.
    pub qbar_max_pa: f64,
    /// Time the flight became subsonic, s.
    pub t_subsonic_s: f64,
}

fn failed(status: Status, t: f64) -> Outcome {
    Outcome {
        sim: SimulationResult {
            status,
            t_end_s: t,
            y_end: [f64::NAN; 7],
            t_spin_stop_s: f64::NAN,
            p_peak_maxq: f64::NAN,
            r_peak: f64::NAN,
            alpha_dev_peak: f64::NAN,
            steps: 0,
            history: Default::default(),
        },
        altitude_m: f64::NAN,
        speed_m_s: f64::NAN,
        mach: f64::NAN,
        qbar_pa: f64::NAN,
        t_maxq_s: f64::NAN,
        qbar_max_pa: f64::NAN,
        t_subsonic_s: f64::NAN,
    }
}

/// Run one sample, reusing `shared` when the sample's trajectory inputs equal its own.
pub fn run_sample(v: &Vehicle, shared: Option<(&TrajectoryParams, &Trajectory)>, s: &Sample, opts: &BatchOptions, history: bool) -> Outcome {
    if !s.is_valid(v) {
        return failed(Status::InvalidInput, v.config.entry.time_s);
    }
    let params = s.trajectory_params(v, opts.trajectory_dt_s);
    let own;
    let traj = match shared {
        Some((p, t)) if *p == params => t,
        _ => match Trajectory::integrate(v, &params) {
            Ok(t) => {
                own = t;
                &own
            }
            Err(_) => return failed(Status::InvalidInput, v.config.entry.time_s),
        },
    };
    let inputs = SimulationInputs {
        aero: SampleAero { dy_m: s.dy_m, dz_m: s.dz_m, clp: s.clp, cnr: s.cnr, side: s.side, cs_scale: s.cs_scale },
        x_cg_m: v.x_cg_m + s.dx_cg_m,
        initial: s.initial,
    };
    let mut sopts = opts.simulation;
    if !history {
        sopts.history_every = 0;
    }
    let sim = simulate(v, traj, &inputs, &sopts);
    let ok = sim.status == Status::Ok;
    let at = |c: &[f64]| if ok && !traj.is_empty() { traj.interpolate(c, sim.t_end_s) } else { f64::NAN };
    let imax = traj.max_qbar_index();
    let mut out = Outcome {
        altitude_m: at(&traj.altitude_m),
        speed_m_s: at(&traj.speed_m_s),
        mach: at(&traj.mach),
        qbar_pa: at(&traj.qbar_pa),
        t_maxq_s: traj.t.get(imax).copied().unwrap_or(f64::NAN),
        qbar_max_pa: traj.qbar_pa.get(imax).copied().unwrap_or(f64::NAN),
        t_subsonic_s: traj.time_subsonic().unwrap_or(f64::NAN),
        sim,
    };
    if !ok {
        out.sim.y_end = [f64::NAN; 7];
    }
    out
}

/// Run `samples` in parallel on the current rayon pool; `history[i]` asks for
/// sample i's history. The output has one outcome per sample, in order.
pub fn run_batch(v: &Vehicle, samples: &[Sample], history: &[bool], opts: &BatchOptions) -> Vec<Outcome> {
    let nominal = Sample::nominal(v).trajectory_params(v, opts.trajectory_dt_s);
    let shared = Trajectory::integrate(v, &nominal).ok();
    let shared_ref = shared.as_ref().map(|t| (&nominal, t));
    samples
        .par_iter()
        .enumerate()
        .map(|(i, s)| run_sample(v, shared_ref, s, opts, history.get(i).copied().unwrap_or(false)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batch_is_independent_of_thread_count_and_keeps_failed_rows() {
        let v = Vehicle::paper();
        let mut samples = Vec::new();
        for k in 0..6 {
            let mut s = Sample::nominal(&v);
            s.dy_m = 0.001 * k as f64;
            s.side = [-1.0, 0.0, 1.0][k % 3];
            s.density_scale = 1.0 + 0.02 * k as f64;
            samples.push(s);
        }
        samples[3].mass_scale = -1.0; // invalid
        let opts = BatchOptions { simulation: SimulationOptions { dt_s: 0.05, ..Default::default() }, ..Default::default() };
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(|| run_batch(&v, &samples, &[], &opts));
        let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap().install(|| run_batch(&v, &samples, &[], &opts));
        assert_eq!(one.len(), samples.len());
        for (a, b) in one.iter().zip(&two) {
            assert_eq!(a.sim.status, b.sim.status);
            for (x, y) in a.sim.y_end.iter().zip(&b.sim.y_end) {
                assert!(x.to_bits() == y.to_bits());
            }
        }
        assert_eq!(one[3].sim.status, Status::InvalidInput);
        assert!(one[0].sim.status == Status::Ok);
    }

    #[test]
    fn shared_trajectory_equals_own_trajectory() {
        let v = Vehicle::paper();
        let s = Sample::nominal(&v);
        let opts = BatchOptions { simulation: SimulationOptions { dt_s: 0.05, ..Default::default() }, ..Default::default() };
        let p = s.trajectory_params(&v, opts.trajectory_dt_s);
        let t = Trajectory::integrate(&v, &p).unwrap();
        let a = run_sample(&v, Some((&p, &t)), &s, &opts, false);
        let b = run_sample(&v, None, &s, &opts, false);
        assert_eq!(a.sim.y_end, b.sim.y_end);
    }
}
