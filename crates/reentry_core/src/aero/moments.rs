//! All three aerodynamic moments of Eq. (11) for one state: the function the
//! integrator calls on every Runge-Kutta stage. It does not allocate.
//!
//! L = qbar A d [C_l + C_lp p d/(2V)]                                  (11a)
//! M = qbar A d [C_m(a about x_cg) + C_mq(a) q d/(2V)]                 (11b)
//! N = qbar A d [C_n + C_nr r d/(2V)]                                  (11c)
//!
//! As printed in the paper, M acts about the aeroballistic y axis and N about z
//! whatever the Euler roll phi (MODEL section 7).

use super::stations::Stations;
use super::Aerodynamics;
use crate::trajectory::Trajectory;

/// The flight condition at one instant (from the trajectory).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FlightCondition {
    /// Airspeed V, m/s.
    pub speed_m_s: f64,
    /// Dynamic pressure qbar = rho V^2 / 2, Pa.
    pub qbar_pa: f64,
    /// Mach number.
    pub mach: f64,
    /// Unit Reynolds number rho V / mu, 1/m.
    pub re_per_m: f64,
}

/// Per-sample aerodynamic parameters (the dispersed ones).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleAero {
    /// c.g. offset along body y, m.
    pub dy_m: f64,
    /// c.g. offset along body z, m.
    pub dz_m: f64,
    /// Roll damping C_lp.
    pub clp: f64,
    /// Yaw damping C_nr.
    pub cnr: f64,
    /// Separation side s: +1, -1 or 0.
    pub side: f64,
    /// Scale on the side-force coefficient C_s.
    pub cs_scale: f64,
}

/// The moment model of one sample: vehicle aerodynamics, its stations, its parameters.
#[derive(Debug, Clone)]
pub struct MomentModel<'a> {
    /// The vehicle's aerodynamics.
    pub aero: &'a Aerodynamics,
    /// Stations for the sample's c.g.
    pub stations: Stations,
    /// The sample's parameters.
    pub params: SampleAero,
}

/// Moments (L, M, N) in N m, body roll / aeroballistic pitch / yaw axes.
pub type Moments = [f64; 3];

impl<'a> MomentModel<'a> {
    /// Build for a c.g. at `x_cg` (m from the nose).
    pub fn new(aero: &'a Aerodynamics, x_cg: f64, params: SampleAero) -> Self {
        MomentModel { aero, stations: Stations::new(aero, x_cg), params }
    }

    /// Eq. (11) at angle of attack `alpha`, rates p, q, r (rad/s), body roll angle `phib`.
    #[inline]
    pub fn moments(&self, c: &FlightCondition, alpha: f64, p: f64, q: f64, r: f64, phib: f64) -> Moments {
        let a = self.aero;
        let sp = &self.params;
        let qad = c.qbar_pa * a.area * a.d;
        if qad == 0.0 || c.speed_m_s <= 0.0 {
            return [0.0; 3];
        }
        let k = a.d / (2.0 * c.speed_m_s);
        let re = Some(c.re_per_m);
        let cn90 = a.normal_force_90(c.mach, re);
        let cl = a.roll_moment(alpha, phib, cn90, sp.dy_m, sp.dz_m);
        let cm = a.pitching_moment(alpha, c.mach, re, self.stations.x_cg);
        let cmq = a.pitch_damping(&self.stations, alpha, c.mach, re);
        let cn = a.yaw_moment(&self.stations, alpha, c.mach, c.re_per_m, c.speed_m_s, r, sp.side, sp.cs_scale);
        [qad * (cl + sp.clp * p * k), qad * (cm + cmq * q * k), qad * (cn + sp.cnr * r * k)]
    }
}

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

/// Largest tan(gamma) = |x - x_cg| r / V for which Eq. (3) is summed by its series in
/// t = tan(gamma): 1/sqrt(1 + t^2) = 1 - t^2/2 + 3 t^4/8 - 5 t^6/16 + ..., truncated after
/// the t^4 term, whose remainder is below 5 t^6/16 = 3.2e-7 relative at t = 0.1. Above it
/// the exact station loop runs. (At the paper's deployment, t is about 0.015.)
pub const YAW_SERIES_MAX_TAN_GAMMA: f64 = 0.1;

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
            let c = FlightCondition { speed_m_s: traj.speed_m_s[k], qbar_pa: traj.qbar_pa[k], mach: traj.mach[k], re_per_m: traj.re_per_m[k] };
            let re = Some(c.re_per_m);
            let (ws, wd) = tl.station[2 * m * k..2 * m * (k + 1)].split_at_mut(m);
            // one pass over the stations for Eq. (3)'s weights and Eq. (2)
            let mut cmq90 = 0.0;
            aero.for_each_station(st, c.mach, c.re_per_m, true, |i, cs, cd| {
                ws[i] = st.yaw_w[i] * cs;
                wd[i] = st.yaw_w[i] * cd;
                cmq90 += st.pitch_w[i] * cd;
            });
            tl.scalars.push([
                aero.normal_force_90(c.mach, re),
                cmq90,
                aero.pitch_damping_end(0.0, c.mach, st.x_cg),
                aero.pitch_damping_end(std::f64::consts::PI, c.mach, st.x_cg),
            ]);
            let mut sums = [0.0; 6];
            for i in 0..m {
                let a = st.arm[i];
                let a2 = a * a;
                sums[0] += ws[i];
                sums[1] += ws[i] * a2;
                sums[2] += ws[i] * a2 * a2;
                sums[3] += wd[i] * a;
                sums[4] += wd[i] * a * a2;
                sums[5] += wd[i] * a * a2 * a2;
            }
            tl.series.push(sums);
            tl.cond.push(c);
        }
        tl
    }

    /// Node index and fraction for time t (clamped to the last interval).
    #[inline(always)]
    fn locate(&self, t: f64) -> (usize, f64) {
        crate::tables::grid_cell((t - self.t0) * self.inv_dt, self.cond.len())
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
            re_per_m: g * c0.re_per_m + f * c1.re_per_m,
        };
        let qad = c.qbar_pa * a.area * a.d;
        if qad == 0.0 || c.speed_m_s <= 0.0 {
            return [0.0; 3];
        }
        let (s0, s1) = (&tl.scalars[k], &tl.scalars[k + 1]);
        let lerp = |j: usize| g * s0[j] + f * s1[j];
        let kk = a.d / (2.0 * c.speed_m_s);
        let sa = sin_a;
        let s2 = sa * sa;
        let cl = a.roll_moment_s2(s2, phib, lerp(0), sp.dy_m, sp.dz_m);
        let cm = a.pitching_moment_sc(sa, cos_a, c.mach, Some(c.re_per_m), self.stations.x_cg);
        let end = if cos_a > 0.0 { lerp(2) } else { lerp(3) };
        let cmq = s2 * lerp(1) + (1.0 - s2) * end;
        let drive = sp.side * sp.cs_scale;
        let kr = r / c.speed_m_s;
        let acc = if (kr * tl.arm_max).abs() <= YAW_SERIES_MAX_TAN_GAMMA {
            let (e0, e1) = (&tl.series[k], &tl.series[k + 1]);
            let sm = |j: usize| g * e0[j] + f * e1[j];
            let k2 = kr * kr;
            drive * (sm(0) - 0.5 * k2 * sm(1) + 0.375 * k2 * k2 * sm(2)) - kr * (sm(3) - 0.5 * k2 * sm(4) + 0.375 * k2 * k2 * sm(5))
        } else {
            let m = tl.n_st;
            let (b0, b1) = (&tl.station[2 * m * k..2 * m * (k + 1)], &tl.station[2 * m * (k + 1)..2 * m * (k + 2)]);
            let mut acc = 0.0;
            for i in 0..m {
                let ws = g * b0[i] + f * b1[i];
                let wd = g * b0[m + i] + f * b1[m + i];
                let tt = self.stations.arm[i] * kr;
                acc += (drive * ws - wd * tt) / (1.0 + tt * tt).sqrt();
            }
            acc
        };
        let cn = sa * acc;
        [qad * (cl + sp.clp * p * kk), qad * (cm + cmq * q * kk), qad * (cn + sp.cnr * r * kk)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::Vehicle;

    #[test]
    fn moments_assemble_eq11() {
        let v = Vehicle::paper();
        let p = SampleAero { dy_m: 0.0, dz_m: 0.0036, clp: -10.0, cnr: -2.0, side: 1.0, cs_scale: 1.0 };
        let m = MomentModel::new(&v.aero, v.x_cg_m, p);
        let c = FlightCondition { speed_m_s: 200.0, qbar_pa: 20_000.0, mach: 0.6, re_per_m: 3e6 };
        let (alpha, pr, q, r, phib) = (1.4, 0.5, 0.2, 0.3, 0.7);
        let got = m.moments(&c, alpha, pr, q, r, phib);
        let a = &v.aero;
        let qad = c.qbar_pa * a.area * a.d;
        let k = a.d / (2.0 * c.speed_m_s);
        let cn90 = a.normal_force_90(c.mach, Some(c.re_per_m));
        let l = qad * (a.roll_moment(alpha, phib, cn90, 0.0, 0.0036) - 10.0 * pr * k);
        let mm = qad * (a.pitching_moment(alpha, c.mach, Some(c.re_per_m), v.x_cg_m) + a.pitch_damping(&m.stations, alpha, c.mach, Some(c.re_per_m)) * q * k);
        let n = qad * (a.yaw_moment(&m.stations, alpha, c.mach, c.re_per_m, c.speed_m_s, r, 1.0, 1.0) - 2.0 * r * k);
        assert_eq!(got, [l, mm, n]);
        assert_eq!(m.moments(&FlightCondition::default(), alpha, pr, q, r, phib), [0.0; 3]);
    }

    #[test]
    fn timeline_equals_direct_evaluation_at_nodes_and_interpolates_between() {
        use crate::trajectory::{Trajectory, TrajectoryParams};
        let v = Vehicle::paper();
        let traj = Trajectory::integrate(&v, &TrajectoryParams::nominal(&v)).unwrap();
        let p = SampleAero { dy_m: 0.001, dz_m: 0.0036, clp: -10.0, cnr: -1.0, side: -1.0, cs_scale: 1.3 };
        let m = MomentModel::new(&v.aero, v.x_cg_m + 0.01, p);
        let tl = AeroTimeline::new(&v.aero, &m.stations, &traj);
        for k in (0..traj.len() - 1).step_by(97) {
            let c = traj.condition(traj.t[k]);
            // r = 0.4 and -1.1 rad/s use the series, 30 rad/s the exact station loop
            for (alpha, r) in [(1.3, 0.4), (1.9, -1.1), (1.5707, 0.0), (1.5, 30.0)] {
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
