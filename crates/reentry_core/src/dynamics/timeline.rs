//! The flight-condition parts of Eq. (11) precomputed at every trajectory node for one
//! sample, and the integrator's evaluation of Eq. (11) from them (docs/model.md section 7, Eq. 11).
//!
//! Per node k (the trajectory's uniform time grid) the timeline holds the flight
//! condition, C_N(90 deg) of Eq. (5), C_mq(90 deg) of Eq. (2), the two end estimates of
//! C_mq, the Eq. (3) station weights ws_i = w_i C_s,i and wd_i = w_i C_d,i, and their
//! series moments S_j, D_j (see [`crate::aero::yaw_moment`]). A Runge-Kutta stage at time
//! t interpolates them linearly between the two nodes around t (exactly equal at the
//! nodes) and adds the state-dependent parts: the alpha and roll-angle dependence and
//! Eq. (3)'s rate terms, summed by the series while tan(gamma) <= 0.1 and by the exact
//! station sum above. Eq. (11) is then the same [`eq11`] assembly as the direct path's
//! [`MomentModel::moments`]. Nothing here allocates after [`AeroTimeline::new`].
//!
//! (Here rather than in `aero`: it is built from a [`Trajectory`], and aerodynamics
//! sits below the trajectory.)

use crate::aero::moments::{eq11, Coefficients, MomentModel, Moments};
use crate::aero::stations::Stations;
use crate::aero::yaw_moment::{yaw_series_applies, yaw_series_moments, yaw_series_sum, yaw_station_sum};
use crate::aero::{Aerodynamics, FlightCondition};
use crate::tables::grid_cell;
use crate::trajectory::Trajectory;

/// The flight-condition parts of the moments precomputed at every trajectory node
/// for one sample (its stations), so that a Runge-Kutta stage only interpolates them
/// in time and adds the state-dependent parts: Eq. (3)'s rate terms, the alpha and
/// roll-angle dependence. Nodes are the trajectory's (uniform in time).
#[derive(Debug, Clone)]
pub struct AeroTimeline {
    t0: f64,
    inv_dt: f64,
    n_st: usize,
    cond: Vec<FlightCondition>,
    /// Per node: [C_N(90), C_mq(90), C_mq,end nose first, C_mq,end base first].
    scalars: Vec<[f64; 4]>,
    /// Per node and station: the side-force weights ws_i, then the drag weights wd_i.
    station: Vec<f64>,
    /// Per node: sums S_j = sum ws_i arm_i^j (j = 0, 2, 4) and D_j = sum wd_i arm_i^j (j = 1, 3, 5).
    series: Vec<[f64; 6]>,
    /// Largest station arm |x - x_cg|, m.
    arm_max: f64,
}

impl AeroTimeline {
    /// Precompute for `traj`'s nodes and the stations of `st`.
    pub fn new(aero: &Aerodynamics, st: &Stations, traj: &Trajectory) -> Self {
        let n = traj.len();
        let m = st.len();
        let mut tl = AeroTimeline {
            t0: traj.t0,
            inv_dt: 1.0 / traj.dt,
            n_st: m,
            cond: Vec::with_capacity(n),
            scalars: Vec::with_capacity(n),
            station: vec![0.0; n * 2 * m],
            series: Vec::with_capacity(n),
            arm_max: st.arm.iter().fold(0.0, |a, &b| a.max(b)),
        };
        for k in 0..n {
            let c = FlightCondition { speed_m_s: traj.speed_m_s[k], qbar_pa: traj.qbar_pa[k], mach: traj.mach[k], reynolds_per_m: traj.reynolds_per_m[k] };
            let re = Some(c.reynolds_per_m);
            let (ws, wd) = tl.station[2 * m * k..2 * m * (k + 1)].split_at_mut(m);
            // one pass over the stations for Eq. (3)'s weights and Eq. (2)
            let mut cmq90 = 0.0;
            for (i, (cs, cd)) in aero.station_coefficients(st, c.mach, c.reynolds_per_m, true).enumerate() {
                ws[i] = st.yaw_w[i] * cs;
                wd[i] = st.yaw_w[i] * cd;
                cmq90 += st.pitch_w[i] * cd;
            }
            tl.scalars.push([
                aero.normal_force_90(c.mach, re),
                cmq90,
                aero.pitch_damping_end(0.0, c.mach, st.x_cg),
                aero.pitch_damping_end(std::f64::consts::PI, c.mach, st.x_cg),
            ]);
            tl.series.push(yaw_series_moments(&st.arm, ws, wd));
            tl.cond.push(c);
        }
        tl
    }

    /// Node index and fraction for time t (clamped to the last interval).
    #[inline(always)]
    fn locate(&self, t: f64) -> (usize, f64) {
        grid_cell((t - self.t0) * self.inv_dt, self.cond.len())
    }
}

impl MomentModel<'_> {
    /// Eq. (11) at time `t` from a precomputed [`AeroTimeline`]: the same model as
    /// [`MomentModel::moments`] with the flight-condition parts interpolated linearly
    /// between trajectory nodes (exactly equal at the nodes).
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn moments_at(&self, tl: &AeroTimeline, t: f64, alpha: f64, p: f64, q: f64, r: f64, phib: f64) -> Moments {
        let (s, c) = alpha.sin_cos();
        self.moments_at_sc(tl, t, s, c, p, q, r, phib)
    }

    /// [`MomentModel::moments_at`] from sin(a) and cos(a) (alpha in [0, pi]): the
    /// integrator passes cos(theta) and -sin(theta), which it computes anyway.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn moments_at_sc(&self, tl: &AeroTimeline, t: f64, sin_a: f64, cos_a: f64, p: f64, q: f64, r: f64, phib: f64) -> Moments {
        let a = self.aero;
        let sp = &self.params;
        let (k, f) = tl.locate(t);
        let g = 1.0 - f;
        let (c0, c1) = (&tl.cond[k], &tl.cond[k + 1]);
        let c = FlightCondition {
            speed_m_s: g * c0.speed_m_s + f * c1.speed_m_s,
            qbar_pa: g * c0.qbar_pa + f * c1.qbar_pa,
            mach: g * c0.mach + f * c1.mach,
            reynolds_per_m: g * c0.reynolds_per_m + f * c1.reynolds_per_m,
        };
        eq11(a.area, a.d, c.qbar_pa, c.speed_m_s, [p, q, r], || {
            let (s0, s1) = (&tl.scalars[k], &tl.scalars[k + 1]);
            let lerp = |j: usize| g * s0[j] + f * s1[j];
            let s2 = sin_a * sin_a;
            let end = if cos_a > 0.0 { lerp(2) } else { lerp(3) };
            let drive = sp.separation_side * sp.cs_scale;
            let kr = r / c.speed_m_s;
            let yaw_sum = if yaw_series_applies(kr, tl.arm_max) {
                let (e0, e1) = (&tl.series[k], &tl.series[k + 1]);
                let moments: [f64; 6] = std::array::from_fn(|j| g * e0[j] + f * e1[j]);
                yaw_series_sum(drive, kr, &moments)
            } else {
                let m = tl.n_st;
                let (b0, b1) = (&tl.station[2 * m * k..2 * m * (k + 1)], &tl.station[2 * m * (k + 1)..2 * m * (k + 2)]);
                let stations = (0..m).map(|i| (self.stations.arm[i], g * b0[i] + f * b1[i], g * b0[m + i] + f * b1[m + i]));
                yaw_station_sum(drive, kr, stations)
            };
            Coefficients {
                cl: a.roll_moment_s2(s2, phib, lerp(0), sp.cg_dy_m, sp.cg_dz_m),
                cm: a.pitching_moment_sc(sin_a, cos_a, c.mach, Some(c.reynolds_per_m), self.stations.x_cg),
                cn: sin_a * yaw_sum,
                clp: sp.clp,
                cmq: a.table_pitch_damping_sc(sin_a, cos_a, c.mach).unwrap_or(s2 * lerp(1) + (1.0 - s2) * end),
                cnr: sp.cnr,
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aero::moments::SampleAero;
    use crate::trajectory::TrajectoryParams;
    use crate::vehicle::Vehicle;

    #[test]
    fn timeline_equals_direct_evaluation_at_nodes_and_interpolates_between() {
        let v = Vehicle::paper();
        let traj = Trajectory::integrate(&v, &TrajectoryParams::nominal(&v)).unwrap();
        let p = SampleAero { cg_dy_m: 0.001, cg_dz_m: 0.0036, clp: -10.0, cnr: -1.0, separation_side: -1.0, cs_scale: 1.3 };
        let m = MomentModel::new(&v.aero, v.x_cg_m + 0.01, p);
        let tl = AeroTimeline::new(&v.aero, &m.stations, &traj);
        let near_90 = std::f64::consts::FRAC_PI_2 - 1e-4;
        for k in (0..traj.len() - 1).step_by(97) {
            let c = traj.condition(traj.t[k]);
            // r = 0.4 and -1.1 rad/s use the series, 30 rad/s the exact station loop
            for (alpha, r) in [(1.3, 0.4), (1.9, -1.1), (near_90, 0.0), (1.5, 30.0)] {
                let a = m.moments(&c, alpha, 0.3, 0.1, r, 0.8);
                let b = m.moments_at(&tl, traj.t[k], alpha, 0.3, 0.1, r, 0.8);
                for j in 0..3 {
                    // series remainder < 3.2e-7 of the yaw terms
                    assert!((a[j] - b[j]).abs() <= 1e-6 * a[j].abs().max(1e-3), "node {k}, moment {j}, r {r}: {} vs {}", a[j], b[j]);
                }
            }
            // midway: between the two node values' direct evaluations (interpolated)
            let tm = traj.t[k] + 0.5 * traj.dt;
            let b = m.moments_at(&tl, tm, 1.5, 0.0, 0.0, 0.3, 0.0);
            let lo = m.moments(&traj.condition(traj.t[k]), 1.5, 0.0, 0.0, 0.3, 0.0);
            let hi = m.moments(&traj.condition(traj.t[k + 1]), 1.5, 0.0, 0.0, 0.3, 0.0);
            for j in 0..3 {
                let (l, h) = (lo[j].min(hi[j]), lo[j].max(hi[j]));
                let tol = 0.05 * (h - l).abs() + 1e-9 * h.abs().max(1e-6);
                assert!(b[j] >= l - tol && b[j] <= h + tol, "mid {k} moment {j}: {} not in [{l}, {h}]", b[j]);
            }
        }
    }
}
