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
use crate::aero::yaw_moment::{
    series_and_pitch_sums, yaw_series_applies, yaw_series_moments, yaw_series_sum, yaw_station_sum,
};
use crate::aero::{Aerodynamics, FlightCondition};
use crate::math;
use crate::tables::{cubic_weights, grid_cell, lagrange, Interpolation, Lookup};
use crate::trajectory::Trajectory;
use std::cell::RefCell;

/// The flight-condition parts of the moments precomputed at every trajectory node
/// for one sample (its stations), so that a Runge-Kutta stage only interpolates them
/// in time and adds the state-dependent parts: Eq. (3)'s rate terms, the alpha and
/// roll-angle dependence. Nodes are the trajectory's (uniform in time).
///
/// The per-station weights ws_i, wd_i of Eq. (3) are kept only as their series moments;
/// the exact station loop (tan(gamma) > 0.1, rare) recomputes them for the two nodes
/// around t, by the same function from the same node condition (the same bits), and
/// keeps them for the next stages in the same node interval.
#[derive(Debug, Clone)]
pub struct AeroTimeline {
    t0: f64,
    inv_dt: f64,
    cond: Vec<FlightCondition>,
    /// Per node: [C_N(90), C_mq(90), C_mq,end nose first, C_mq,end base first].
    scalars: Vec<[f64; 4]>,
    /// Per node: sums S_j = sum ws_i arm_i^j (j = 0, 2, 4) and D_j = sum wd_i arm_i^j (j = 1, 3, 5).
    series: Vec<[f64; 6]>,
    /// Largest station arm |x - x_cg|, m.
    arm_max: f64,
    /// How a stage interpolates between the nodes.
    interpolation: Interpolation,
    /// The exact loop's station weights of the nodes of one stencil: (its key, [ws, wd of
    /// each node of the stencil in turn]).
    exact: RefCell<(usize, Vec<f64>)>,
}

/// Eq. (3)'s station weights at one node: ws_i = w_i C_s,i into `ws`, wd_i = w_i C_d,i into
/// `wd`; returns C_mq(90) of Eq. (2) (one pass over the stations for both).
fn station_weights(aero: &Aerodynamics, st: &Stations, c: &FlightCondition, ws: &mut [f64], wd: &mut [f64]) -> f64 {
    let mut cmq90 = 0.0;
    for (i, (cs, cd)) in aero
        .station_coefficients(st, c.mach, c.reynolds_per_m, true)
        .enumerate()
    {
        ws[i] = st.yaw_w[i] * cs;
        wd[i] = st.yaw_w[i] * cd;
        cmq90 += st.pitch_w[i] * cd;
    }
    cmq90
}

/// How the timeline sums the stations at each node.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NodeSums {
    /// Station by station ([`station_weights`], then [`yaw_series_moments`]): the sums of
    /// reentry-mc 0.1.0, bit for bit.
    PerStation,
    /// By diameter group and linearity ([`series_and_pitch_sums`]): a lookup per diameter,
    /// none where the side force or the crisis is faded out. Equal to rounding.
    ByDiameter,
    /// [`NodeSums::ByDiameter`] with the segments of varying diameter away from the c.g.
    /// from the vehicle's tabulation in Re ([`crate::aero::station_tables`]): one lookup
    /// per segment. Equal to the per-station sums to the fast tables' resolution.
    Tabulated,
}

impl AeroTimeline {
    /// Precompute for `traj`'s nodes and the stations of `st`, summed station by station.
    pub fn new(aero: &Aerodynamics, st: &Stations, traj: &Trajectory) -> Self {
        Self::with_sums(aero, st, traj, NodeSums::PerStation)
    }

    /// Precompute for `traj`'s nodes and the stations of `st`, summed as `sums` says.
    pub fn with_sums(aero: &Aerodynamics, st: &Stations, traj: &Trajectory, sums: NodeSums) -> Self {
        let n = traj.len();
        let m = st.len();
        let mut tl = AeroTimeline {
            t0: traj.t0,
            inv_dt: 1.0 / traj.dt,
            cond: Vec::with_capacity(n),
            scalars: Vec::with_capacity(n),
            series: Vec::with_capacity(n),
            arm_max: st.arm.iter().fold(0.0, |a, &b| a.max(b)),
            interpolation: Interpolation::Linear,
            exact: RefCell::new((usize::MAX, Vec::new())),
        };
        let mut scratch = vec![0.0; if sums == NodeSums::PerStation { 2 * m } else { 0 }];
        let groups = match sums {
            NodeSums::PerStation => None,
            NodeSums::ByDiameter => Some(st.diameter_groups()),
            NodeSums::Tabulated => Some(st.diameter_groups_with(aero.station_tables().for_cg(st.x_cg, aero.d))),
        };
        for k in 0..n {
            let c = FlightCondition {
                speed_m_s: traj.speed_m_s[k],
                qbar_pa: traj.qbar_pa[k],
                mach: traj.mach[k],
                reynolds_per_m: traj.reynolds_per_m[k],
            };
            let (series, cmq90) = match &groups {
                None => {
                    let (ws, wd) = scratch.split_at_mut(m);
                    let cmq90 = station_weights(aero, st, &c, ws, wd);
                    (yaw_series_moments(&st.arm, ws, wd), cmq90)
                }
                Some(g) => series_and_pitch_sums(aero, g, c.mach, c.reynolds_per_m),
            };
            let [end_nose, end_base] = aero.pitch_damping_ends(c.mach, st.x_cg);
            tl.scalars.push([
                aero.normal_force_90(c.mach, Some(c.reynolds_per_m)),
                cmq90,
                end_nose,
                end_base,
            ]);
            tl.series.push(series);
            tl.cond.push(c);
        }
        tl
    }

    /// The timeline interpolated as `interpolation` says (built linear).
    pub fn interpolated(mut self, interpolation: Interpolation) -> Self {
        self.interpolation = interpolation;
        self
    }

    /// How this timeline interpolates between its nodes.
    pub fn interpolation(&self) -> Interpolation {
        self.interpolation
    }

    /// Node index and fraction for time t (clamped to the last interval).
    #[inline(always)]
    fn locate(&self, t: f64) -> (usize, f64) {
        grid_cell((t - self.t0) * self.inv_dt, self.cond.len())
    }

    /// Eq. (3)'s exact station sum at the time of `at`: the station weights of the nodes of
    /// its stencil (recomputed when the stencil moves) interpolated with its weights.
    #[inline(never)]
    fn exact_yaw_sum(&self, aero: &Aerodynamics, st: &Stations, at: &TimelineAt, drive: f64, kr: f64) -> f64 {
        let m = st.len();
        let (j0, nw) = (at.j0, at.nodes);
        let mut cache = self.exact.borrow_mut();
        let (cached, w) = &mut *cache;
        // the key holds the stencil's size too: a linear and a cubic stencil never share
        let key = j0 * 4 + nw;
        if *cached != key {
            w.resize(2 * m * nw, 0.0);
            for (c, wk) in self.cond[j0..j0 + nw].iter().zip(w.chunks_exact_mut(2 * m)) {
                let (ws, wd) = wk.split_at_mut(m);
                station_weights(aero, st, c, ws, wd);
            }
            *cached = key;
        }
        let w: &[f64] = w;
        let stations = (0..m).map(|i| {
            if nw == 2 {
                let (g, f) = (at.w[0], at.w[1]);
                (st.arm[i], g * w[i] + f * w[2 * m + i], g * w[m + i] + f * w[3 * m + i])
            } else {
                let sum = |o: usize| lagrange(&at.w, |j| w[2 * m * j + o + i]);
                (st.arm[i], sum(0), sum(m))
            }
        });
        yaw_station_sum(drive, kr, stations)
    }
}

/// The attitude state as Eq. (11) needs it at one stage: the body rates (rad/s), the
/// angle of attack by its sine and cosine, and the body roll angle phi_b (rad) with its
/// sine and cosine (computed by the integrator's [`crate::trig::Trig`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StageState {
    /// Roll rate p, rad/s.
    pub p: f64,
    /// Pitch rate q, rad/s.
    pub q: f64,
    /// Yaw rate r, rad/s.
    pub r: f64,
    /// sin(alpha), alpha in [0, pi].
    pub sin_a: f64,
    /// cos(alpha).
    pub cos_a: f64,
    /// Body roll angle phi_b, rad.
    pub phib: f64,
    /// sin(phi_b).
    pub sin_phib: f64,
    /// cos(phi_b).
    pub cos_phib: f64,
}

/// The timeline interpolated at one time: what a Runge-Kutta stage at that time needs of
/// it, whatever the state (RK4's two midpoint stages share it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimelineAt {
    /// The stencil: its first node, its number of nodes (2 linear, 4 cubic) and their weights.
    j0: usize,
    nodes: usize,
    w: [f64; 4],
    /// The flight condition.
    cond: FlightCondition,
    /// 1 / V, s/m (for [`MomentModel::moments_at_state_uniform`]: one division per stage time).
    inv_speed: f64,
    /// [C_N(90), C_mq(90), C_mq,end nose first, C_mq,end base first].
    scalars: [f64; 4],
    /// The series moments [S_0, S_2, S_4, D_1, D_3, D_5].
    series: [f64; 6],
}

impl AeroTimeline {
    /// The timeline at time t, interpolated as [`AeroTimeline::interpolation`] says
    /// (exactly the node values at a node). A cubic timeline of fewer than 4 nodes
    /// interpolates linearly.
    #[inline(always)]
    pub fn at(&self, t: f64) -> TimelineAt {
        let (k, f) = self.locate(t);
        let n = self.cond.len();
        if self.interpolation == Interpolation::Cubic && n >= 4 {
            let j0 = k.saturating_sub(1).min(n - 4);
            return self.cubic_at(j0, cubic_weights((k - j0) as f64 + f));
        }
        let g = 1.0 - f;
        let (c0, c1) = (&self.cond[k], &self.cond[k + 1]);
        let cond = FlightCondition {
            speed_m_s: g * c0.speed_m_s + f * c1.speed_m_s,
            qbar_pa: g * c0.qbar_pa + f * c1.qbar_pa,
            mach: g * c0.mach + f * c1.mach,
            reynolds_per_m: g * c0.reynolds_per_m + f * c1.reynolds_per_m,
        };
        let (s0, s1) = (&self.scalars[k], &self.scalars[k + 1]);
        let (e0, e1) = (&self.series[k], &self.series[k + 1]);
        // by plain loops: `std::array::from_fn` can leave a call per element (callgrind)
        let (mut scalars, mut series) = ([0.0; 4], [0.0; 6]);
        for (j, x) in scalars.iter_mut().enumerate() {
            *x = g * s0[j] + f * s1[j];
        }
        for (j, x) in series.iter_mut().enumerate() {
            *x = g * e0[j] + f * e1[j];
        }
        TimelineAt {
            j0: k,
            nodes: 2,
            w: [g, f, 0.0, 0.0],
            inv_speed: 1.0 / cond.speed_m_s,
            cond,
            scalars,
            series,
        }
    }

    /// The timeline from nodes j0 .. j0 + 3 with the cubic's weights `w`.
    #[inline(always)]
    fn cubic_at(&self, j0: usize, w: [f64; 4]) -> TimelineAt {
        let c = &self.cond[j0..j0 + 4];
        let cond = FlightCondition {
            speed_m_s: lagrange(&w, |i| c[i].speed_m_s),
            qbar_pa: lagrange(&w, |i| c[i].qbar_pa),
            mach: lagrange(&w, |i| c[i].mach),
            reynolds_per_m: lagrange(&w, |i| c[i].reynolds_per_m),
        };
        let (s, e) = (&self.scalars[j0..j0 + 4], &self.series[j0..j0 + 4]);
        let (mut scalars, mut series) = ([0.0; 4], [0.0; 6]);
        for (j, x) in scalars.iter_mut().enumerate() {
            *x = lagrange(&w, |i| s[i][j]);
        }
        for (j, x) in series.iter_mut().enumerate() {
            *x = lagrange(&w, |i| e[i][j]);
        }
        TimelineAt {
            j0,
            nodes: 4,
            w,
            inv_speed: 1.0 / cond.speed_m_s,
            cond,
            scalars,
            series,
        }
    }
}

impl MomentModel<'_> {
    /// Eq. (11) at time `t` from a precomputed [`AeroTimeline`]: the same model as
    /// [`MomentModel::moments`] with the flight-condition parts interpolated linearly
    /// between trajectory nodes (exactly equal at the nodes).
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn moments_at(&self, tl: &AeroTimeline, t: f64, alpha: f64, p: f64, q: f64, r: f64, phib: f64) -> Moments {
        let (sin_a, cos_a) = math::sin_cos(alpha);
        let (sin_phib, cos_phib) = math::sin_cos(phib);
        self.moments_at_state(
            tl,
            &tl.at(t),
            &StageState {
                p,
                q,
                r,
                sin_a,
                cos_a,
                phib,
                sin_phib,
                cos_phib,
            },
        )
    }

    /// [`MomentModel::moments_at`] from the timeline at the stage's time ([`AeroTimeline::at`])
    /// and a [`StageState`] (the integrator passes sin(alpha) = cos(theta) and cos(alpha) =
    /// -sin(theta), which it computes anyway).
    #[inline]
    pub fn moments_at_state(&self, tl: &AeroTimeline, at: &TimelineAt, x: &StageState) -> Moments {
        let a = self.aero;
        let sp = &self.params;
        let (sin_a, cos_a, r) = (x.sin_a, x.cos_a, x.r);
        let c = &at.cond;
        eq11(a.area, a.d, c.qbar_pa, c.speed_m_s, [x.p, x.q, r], || {
            let lerp = |j: usize| at.scalars[j];
            let s2 = sin_a * sin_a;
            let end = if cos_a > 0.0 { lerp(2) } else { lerp(3) };
            let drive = sp.separation_side * sp.cs_scale;
            let kr = r / c.speed_m_s;
            let yaw_sum = if yaw_series_applies(kr, tl.arm_max) {
                yaw_series_sum(drive, kr, &at.series)
            } else {
                tl.exact_yaw_sum(a, &self.stations, at, drive, kr)
            };
            Coefficients {
                cl: a.roll_moment_sc(s2, x.phib, x.sin_phib, x.cos_phib, lerp(0), sp.cg_dy_m, sp.cg_dz_m),
                cm: a.pitching_moment_sc(sin_a, cos_a, c.mach, Some(c.reynolds_per_m), self.stations.x_cg),
                cn: sin_a * yaw_sum,
                clp: sp.clp,
                cmq: a
                    .table_pitch_damping_sc(sin_a, cos_a, c.mach)
                    .unwrap_or(s2 * lerp(1) + (1.0 - s2) * end),
                cnr: sp.cnr,
            }
        })
    }
}

/// The per-sample constants of the stage formulas of [`MomentModel::moments_at_state_uniform`]:
/// what the source path recomputes at every stage, computed once per sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StageConstants {
    /// A d, m^3: Eq. (11)'s qbar A d per pascal.
    area_d: f64,
    /// d / 2, m: Eq. (11)'s rate scale d/(2V) times V.
    half_d: f64,
    /// (Vol - A_b (l - x_cg)) / (A d): C_m's potential-term factor about the sample's c.g.
    pot_cm: f64,
    /// (A_p / A) (x_cg - x_p) / d: C_m's crossflow-term factor per eta C_dc sin^2(a).
    visc_cm: f64,
    /// dy / d and dz / d: Eq. (5)'s c.g. offsets over the reference length.
    dy_d: f64,
    dz_d: f64,
    /// Eq. (3)'s drive s C_s scale.
    drive: f64,
}

impl StageConstants {
    /// The constants of `model`'s sample.
    pub fn new(model: &MomentModel) -> Self {
        let a = model.aero;
        let (x_cg, sp) = (model.stations.x_cg, &model.params);
        StageConstants {
            area_d: a.area * a.d,
            half_d: 0.5 * a.d,
            pot_cm: (a.volume - a.base_area * (a.length - x_cg)) / (a.area * a.d),
            visc_cm: (a.planform_area / a.area) * (x_cg - a.planform_centroid) / a.d,
            dy_d: sp.cg_dy_m / a.d,
            dz_d: sp.cg_dz_m / a.d,
            drive: sp.separation_side * sp.cs_scale,
        }
    }
}

impl MomentModel<'_> {
    /// [`MomentModel::moments_at_state`] by [`crate::tables::Lookup::Uniform`]: the same
    /// formulas (Eq. 2-5, 11) with the fairing / roll-device C_l(phi_b) and C_dn(M_c) from their
    /// uniform grids ([`crate::tables::UniformPeriodicTable`], [`crate::tables::UniformTable`]),
    /// log10(Re_c) as ln(Re_c) log10(e), the sample's constants from `k` and 1/V from `at`
    /// (no division in a stage). Equal to the source path to rounding for tables whose
    /// abscissae lie on their grids (the built-in ones; test
    /// `uniform_stage_equals_the_source_stage`). With a user coefficient table
    /// (`[coefficients]`): the source path.
    #[inline]
    pub fn moments_at_state_uniform(
        &self,
        tl: &AeroTimeline,
        at: &TimelineAt,
        x: &StageState,
        k: &StageConstants,
    ) -> Moments {
        let a = self.aero;
        if a.table.is_some() {
            return self.moments_at_state(tl, at, x);
        }
        let c = &at.cond;
        let qad = c.qbar_pa * k.area_d;
        if qad == 0.0 || c.speed_m_s <= 0.0 {
            return [0.0; 3];
        }
        let sp = &self.params;
        let (sin_a, cos_a, r) = (x.sin_a, x.cos_a, x.r);
        let s2 = sin_a * sin_a;
        let [cn90, cmq90, end_nose, end_base] = at.scalars;
        let kr = r * at.inv_speed;
        let yaw_sum = if yaw_series_applies(kr, tl.arm_max) {
            yaw_series_sum(k.drive, kr, &at.series)
        } else {
            tl.exact_yaw_sum(a, &self.stations, at, k.drive, kr)
        };
        // eta C_dc(M_c, Re_c) sin^2(a), M_c = M |sin a|, Re_c = (rho V / mu) |sin a| d
        let viscous = a.viscous_factor_s_with(Lookup::Uniform, sin_a, c.mach, Some(c.reynolds_per_m));
        let cl = (cn90 * (k.dy_d * x.cos_phib - k.dz_d * x.sin_phib) + a.roll_fast.eval(x.phib)) * s2;
        let cm = k.pot_cm * Aerodynamics::potential_factor_sc(sin_a, cos_a) + viscous * k.visc_cm;
        let cn = sin_a * yaw_sum;
        let cmq = s2 * cmq90 + (1.0 - s2) * if cos_a > 0.0 { end_nose } else { end_base };
        let kd = k.half_d * at.inv_speed;
        [
            qad * (cl + sp.clp * x.p * kd),
            qad * (cm + cmq * x.q * kd),
            qad * (cn + sp.cnr * r * kd),
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aero::moments::SampleAero;
    use crate::trajectory::TrajectoryParams;
    use crate::vehicle::Vehicle;

    #[test]
    fn uniform_stage_equals_the_source_stage() {
        // the uniform path is the source path's formulas with the built-in tables on grids
        // that hold their abscissae and the divisions moved out: equal to ~1e-13 (rounding),
        // with and without the roll device, over the flight and alpha 5-175 deg, roll angles
        // of tens of radians either way, and yaw rates through the series and the exact loop
        for device in [false, true] {
            let mut cfg = crate::config::VehicleConfig::paper();
            cfg.aero.roll_device = device;
            let v = Vehicle::new(cfg).unwrap();
            let traj = Trajectory::integrate(&v, &TrajectoryParams::nominal(&v)).unwrap();
            let p = SampleAero {
                cg_dy_m: 0.001,
                cg_dz_m: 0.0036,
                clp: -10.0,
                cnr: -1.0,
                separation_side: -1.0,
                cs_scale: 1.3,
            };
            let m = MomentModel::new(&v.aero, v.x_cg_m + 0.01, p);
            let tl = AeroTimeline::with_sums(&v.aero, &m.stations, &traj, NodeSums::Tabulated);
            let k = StageConstants::new(&m);
            let mut worst: f64 = 0.0;
            for j in 0..400 {
                let t = traj.t0 + (traj.t_end() - traj.t0) * (j as f64 + 0.37) / 400.0;
                let at = tl.at(t);
                let alpha = (5.0 + 170.0 * ((j * 37) % 101) as f64 / 100.0).to_radians();
                let phib = -60.0 + 120.0 * ((j * 53) % 97) as f64 / 96.0;
                for r in [0.3, -2.0, 40.0] {
                    let x = StageState {
                        p: 2.0,
                        q: -0.4,
                        r,
                        sin_a: math::sin(alpha),
                        cos_a: math::cos(alpha),
                        phib,
                        sin_phib: math::sin(phib),
                        cos_phib: math::cos(phib),
                    };
                    let (u, s) = (
                        m.moments_at_state_uniform(&tl, &at, &x, &k),
                        m.moments_at_state(&tl, &at, &x),
                    );
                    for i in 0..3 {
                        let scale = s.iter().fold(0.0f64, |a, b| a.max(b.abs()));
                        let e = (u[i] - s[i]).abs() / scale;
                        worst = worst.max(e);
                        assert!(
                            e <= 1e-13,
                            "t {t}, alpha {alpha}, phib {phib}, r {r}, moment {i}: {} vs {}",
                            u[i],
                            s[i]
                        );
                    }
                }
            }
            println!("roll device {device}: largest relative difference {worst:e}");
        }
    }

    #[test]
    fn cubic_timeline_is_exact_at_nodes_and_an_order_closer_between() {
        // against an independent reference: the same timeline on the trajectory's nodes 32
        // times denser (0.0125 s, linear between them: its own error ~1e-3 of the 0.4 s
        // linear's). The coarse trajectory is every 32nd node of the fine one, so that only
        // the interpolation differs. The cubic through its 0.4 s nodes is the node values at
        // the nodes, and between them closer to the reference than the linear interpolation
        // of the same nodes: an order of magnitude for the flight condition
        let v = Vehicle::paper();
        let mut p = TrajectoryParams::nominal(&v);
        p.dt_s = 0.0125;
        let fine = Trajectory::integrate(&v, &p).unwrap();
        let coarse = fine.every_nth(32);
        let sp = SampleAero {
            cg_dy_m: 0.001,
            cg_dz_m: 0.0036,
            clp: -10.0,
            cnr: -1.0,
            separation_side: -1.0,
            cs_scale: 1.3,
        };
        let m = MomentModel::new(&v.aero, v.x_cg_m, sp);
        let build = |t: &Trajectory| AeroTimeline::with_sums(&v.aero, &m.stations, t, NodeSums::Tabulated);
        let (lin, cub, reference) = (
            build(&coarse),
            build(&coarse).interpolated(Interpolation::Cubic),
            build(&fine),
        );
        assert_eq!(cub.interpolation(), Interpolation::Cubic);
        let values = |a: &TimelineAt| {
            let c = a.cond;
            let mut x = vec![c.speed_m_s, c.qbar_pa, c.mach, c.reynolds_per_m];
            x.extend(a.scalars);
            x.extend(a.series);
            x
        };
        // at a node time (t0 + k dt, whose grid coordinate may round to just below k): the
        // node's values, to rounding of each quantity's largest magnitude
        let node = |k: usize| {
            let c = cub.cond[k];
            [c.speed_m_s, c.qbar_pa, c.mach, c.reynolds_per_m]
                .into_iter()
                .chain(cub.scalars[k])
                .chain(cub.series[k])
                .collect::<Vec<f64>>()
        };
        let node_scale: Vec<f64> = (0..14)
            .map(|i| (0..coarse.len()).map(|k| node(k)[i].abs()).fold(0.0, f64::max))
            .collect();
        for k in 0..coarse.len() {
            for (i, (a, b)) in values(&cub.at(coarse.t[k])).iter().zip(node(k)).enumerate() {
                assert!(
                    (a - b).abs() <= 1e-12 * node_scale[i],
                    "node {k}, quantity {i}: {a} vs {b}"
                );
            }
        }
        // each quantity's mean and worst error over the flight, relative to its largest magnitude
        let (mut mean, mut worst, mut scale) = ([[0.0f64; 14]; 2], [[0.0f64; 14]; 2], [0.0f64; 14]);
        let t_end = coarse.t_end();
        let n = 4000;
        for j in 0..n {
            let t = coarse.t0 + (t_end - coarse.t0) * (j as f64 + 0.5) / n as f64;
            let r = values(&reference.at(t));
            for (m, tl) in [&lin, &cub].into_iter().enumerate() {
                for (i, x) in values(&tl.at(t)).into_iter().enumerate() {
                    scale[i] = scale[i].max(r[i].abs());
                    mean[m][i] += (x - r[i]).abs() / n as f64;
                    worst[m][i] = worst[m][i].max((x - r[i]).abs());
                }
            }
        }
        for i in 0..14 {
            let (l, c) = (mean[0][i] / scale[i], mean[1][i] / scale[i]);
            let (lw, cw) = (worst[0][i] / scale[i], worst[1][i] / scale[i]);
            println!("quantity {i}: mean error linear {l:.2e}, cubic {c:.2e}; worst linear {lw:.2e}, cubic {cw:.2e}");
            // on average over the flight the cubic is closer: V and qbar by more than an order
            // of magnitude, Re by 5x, Mach (the speed of sound's kinks at the lapse-rate
            // changes) by 2x; the parts built from the tables (C_dn(M) and the crisis,
            // piecewise linear) by less, and no worse anywhere; its worst errors, at those
            // kinks inside a stencil, are of the linear's order
            let gain = [10.0, 10.0, 2.0, 5.0].get(i).copied().unwrap_or(1.0);
            assert!(
                mean[1][i] * gain <= mean[0][i],
                "quantity {i}: mean cubic {c:e} vs linear {l:e}"
            );
            assert!(
                worst[1][i] <= 1.2 * worst[0][i],
                "quantity {i}: worst cubic {cw:e} vs linear {lw:e}"
            );
        }
    }

    #[test]
    fn timeline_equals_direct_evaluation_at_nodes_and_interpolates_between() {
        let v = Vehicle::paper();
        let traj = Trajectory::integrate(&v, &TrajectoryParams::nominal(&v)).unwrap();
        let p = SampleAero {
            cg_dy_m: 0.001,
            cg_dz_m: 0.0036,
            clp: -10.0,
            cnr: -1.0,
            separation_side: -1.0,
            cs_scale: 1.3,
        };
        let m = MomentModel::new(&v.aero, v.x_cg_m + 0.01, p);
        for interpolation in [Interpolation::Linear, Interpolation::Cubic] {
            let tl = AeroTimeline::new(&v.aero, &m.stations, &traj).interpolated(interpolation);
            check_nodes_and_midpoints(&m, &traj, &tl);
        }
    }

    fn check_nodes_and_midpoints(m: &MomentModel, traj: &Trajectory, tl: &AeroTimeline) {
        let near_90 = std::f64::consts::FRAC_PI_2 - 1e-4;
        for k in (0..traj.len() - 1).step_by(97) {
            let c = traj.condition(traj.t[k]);
            // r = 0.4 and -1.1 rad/s use the series, 30 rad/s the exact station loop
            for (alpha, r) in [(1.3, 0.4), (1.9, -1.1), (near_90, 0.0), (1.5, 30.0)] {
                let a = m.moments(&c, alpha, 0.3, 0.1, r, 0.8);
                let b = m.moments_at(tl, traj.t[k], alpha, 0.3, 0.1, r, 0.8);
                for j in 0..3 {
                    // series remainder < 3.2e-7 of the yaw terms
                    assert!(
                        (a[j] - b[j]).abs() <= 1e-6 * a[j].abs().max(1e-3),
                        "node {k}, moment {j}, r {r}: {} vs {}",
                        a[j],
                        b[j]
                    );
                }
            }
            // midway (linear): between the two node values' direct evaluations; the cubic's
            // accuracy between nodes is `cubic_timeline_is_exact_at_nodes_and_an_order_closer_between`
            if tl.interpolation() == Interpolation::Cubic {
                continue;
            }
            let tm = traj.t[k] + 0.5 * traj.dt;
            let b = m.moments_at(tl, tm, 1.5, 0.0, 0.0, 0.3, 0.0);
            let lo = m.moments(&traj.condition(traj.t[k]), 1.5, 0.0, 0.0, 0.3, 0.0);
            let hi = m.moments(&traj.condition(traj.t[k + 1]), 1.5, 0.0, 0.0, 0.3, 0.0);
            for j in 0..3 {
                let (l, h) = (lo[j].min(hi[j]), lo[j].max(hi[j]));
                let tol = 0.05 * (h - l).abs() + 1e-9 * h.abs().max(1e-6);
                assert!(
                    b[j] >= l - tol && b[j] <= h + tol,
                    "mid {k} moment {j}: {} not in [{l}, {h}]",
                    b[j]
                );
            }
        }
    }
}
