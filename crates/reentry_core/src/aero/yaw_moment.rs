//! Worst-case flat-spin yawing moment, Eq. (3) (docs/model.md section 5, Eq. 3).
//!
//! C_n = sin(a) * integral [ s C_s(Re_L) F(M_c) cos(g) - C_d(Re_L, M_c) sin(g) ] |x - x_cg| d_L dx / (A d),
//! tan(g) = |x - x_cg| r / V,
//!
//! with Re_L = rho V d_L / mu the local Reynolds number (the paper's definition; Eq. (3) is a
//! model for alpha near 90 deg, so the local flow is taken at the alpha = 90 deg crossflow
//! condition, M_c = M, and only the sin(a) factor carries alpha), s the separation side (+1, -1, or 0 for symmetric flow),
//! F(M_c) the fade of the side force with crossflow Mach (`side_force_fade_mach`), C_s the
//! 2-D side-force table and C_d the 2-D crossflow drag through the crisis.
//!
//! The printed Eq. (3) lost a bracket; this is the intended form. The side-force term drives
//! the spin in the sense set by s on both halves of the body (hence |x - x_cg|); the drag
//! term is the crossflow drag of the spinning body and opposes r whatever s is: with
//! tan(g) signed by r, |x - x_cg| sin(g) has the sign of r. Symmetries: C_n(-s, -r) = -C_n(s, r);
//! at r = 0, C_n is odd in s and zero for s = 0.
//!
//! Two evaluations of the station sum, both here:
//!
//! - [`yaw_station_sum`], the exact strip sum sum_i (s' ws_i - wd_i t_i) / sqrt(1 + t_i^2) with
//!   t_i = arm_i r / V, s' = s cs_scale, ws_i = w_i C_s,i and wd_i = w_i C_d,i (w_i the Eq. (3)
//!   station weights): the one kernel of both the direct path ([`Aerodynamics::yaw_moment`]) and
//!   the integrator's path (`dynamics::timeline`);
//! - [`yaw_series_sum`], the integrator's shortcut for small tan(gamma): with
//!   1/sqrt(1 + t^2) = 1 - t^2/2 + 3 t^4/8 - ..., the sum becomes
//!   s' (S_0 - k^2 S_2 / 2 + 3 k^4 S_4 / 8) - k (D_1 - k^2 D_3 / 2 + 3 k^4 D_5 / 8), k = r / V,
//!   with the station moments S_j = sum ws_i arm_i^j and D_j = sum wd_i arm_i^j
//!   ([`yaw_series_moments`]) precomputed per flight condition. It is used while
//!   max_i tan(gamma_i) <= [`YAW_SERIES_MAX_TAN_GAMMA`].

use super::stations::{DiameterGroups, Stations};
use super::Aerodynamics;
use crate::math;
use crate::tables::fade_out;

/// Largest tan(gamma) = |x - x_cg| r / V for which Eq. (3) is summed by its series in
/// t = tan(gamma): 1/sqrt(1 + t^2) = 1 - t^2/2 + 3 t^4/8 - 5 t^6/16 + ..., truncated after
/// the t^4 term, whose remainder is below 5 t^6/16 = 3.2e-7 relative at t = 0.1. Above it
/// the exact station loop runs. (At the paper's deployment, t is about 0.015.)
pub const YAW_SERIES_MAX_TAN_GAMMA: f64 = 0.1;

/// Coefficient of t^2 in the series of 1/sqrt(1 + t^2) (with a minus sign).
const SERIES_T2: f64 = 0.5;
/// Coefficient of t^4 in the series of 1/sqrt(1 + t^2): 3/8.
const SERIES_T4: f64 = 0.375;

/// Eq. (3)'s exact station sum: sum over `stations` = (arm_i, ws_i, wd_i) of
/// (drive ws_i - wd_i t_i) / sqrt(1 + t_i^2), t_i = arm_i kr, where drive = s cs_scale and
/// kr = r / V. C_n is sin(alpha) times this sum.
#[inline(always)]
pub fn yaw_station_sum(drive: f64, kr: f64, stations: impl Iterator<Item = (f64, f64, f64)>) -> f64 {
    stations.fold(0.0, |acc, (arm, ws, wd)| {
        let t = arm * kr;
        acc + (drive * ws - wd * t) / (1.0 + t * t).sqrt()
    })
}

/// Whether the series shortcut of [`yaw_series_sum`] is accurate: the largest tan(gamma)
/// = `arm_max` |kr| is at most [`YAW_SERIES_MAX_TAN_GAMMA`].
#[inline(always)]
pub fn yaw_series_applies(kr: f64, arm_max: f64) -> bool {
    (kr * arm_max).abs() <= YAW_SERIES_MAX_TAN_GAMMA
}

/// The station moments of the series: [S_0, S_2, S_4, D_1, D_3, D_5] with
/// S_j = sum ws_i arm_i^j and D_j = sum wd_i arm_i^j.
pub fn yaw_series_moments(arm: &[f64], ws: &[f64], wd: &[f64]) -> [f64; 6] {
    let mut sums = [0.0; 6];
    for i in 0..arm.len() {
        let a = arm[i];
        let a2 = a * a;
        sums[0] += ws[i];
        sums[1] += ws[i] * a2;
        sums[2] += ws[i] * a2 * a2;
        sums[3] += wd[i] * a;
        sums[4] += wd[i] * a * a2;
        sums[5] += wd[i] * a * a2 * a2;
    }
    sums
}

/// The series moments [S_0, S_2, S_4, D_1, D_3, D_5] of [`yaw_series_moments`] and
/// C_mq(90 deg) of Eq. (2) at one flight condition from the stations' [`DiameterGroups`],
/// by linearity: with F the side-force fade, C_s,i = F C_s(Re_i), and the drag through the
/// crisis C_d,i = sub (1 - w) + sub w c(Re_i) (sub the subcritical C_dn, w the crisis
/// weight, c the crisis factor),
///
/// S_j = F sum_g C_s(Re_g) W_g,j,   D_j = sub [(1 - w) W_j + w sum_g c(Re_g) W_g,j],
///
/// one lookup per diameter group g, none for the side force above its fade (F = 0, at
/// Mach 1 and above for the paper's vehicle) nor for the crisis once compressibility
/// removed it (w = 0). The segments that `g.tables` covers (those of varying diameter
/// that do not hold the c.g.) come from the vehicle's tabulation instead, with one lookup
/// per segment ([`super::station_tables`]). Without tables, the same sums as
/// [`yaw_series_moments`] over [`Aerodynamics::station_coefficients`] in another order
/// (equal to rounding).
pub fn series_and_pitch_sums(
    aero: &Aerodynamics,
    g: &DiameterGroups,
    mach: f64,
    reynolds_per_m: f64,
) -> ([f64; 6], f64) {
    let fade = fade_out(mach, aero.side_force_fade[0], aero.side_force_fade[1]);
    let sub = aero.crossflow_drag_subcritical(mach);
    let w = aero.crisis_weight(mach);
    let lre = math::log10(reynolds_per_m.max(1.0));
    let mut s = [0.0; 3];
    let mut crisis = [0.0; 4];
    if !g.tables.covered.is_empty() {
        aero.station_tables()
            .add_sums(&g.tables, lre, fade != 0.0, w != 0.0, &mut s, &mut crisis);
    }
    if fade != 0.0 {
        for (l, wt) in g.log10_d.iter().zip(&g.weights) {
            let cs = aero.side_force_fast.eval(lre + l);
            for j in 0..3 {
                s[j] += wt[j] * cs;
            }
        }
    }
    if w != 0.0 {
        for (l, wt) in g.log10_d.iter().zip(&g.weights) {
            let c = aero.crisis_factor(lre + l);
            for j in 0..4 {
                crisis[j] += wt[3 + j] * c;
            }
        }
    }
    let drag = |j: usize| sub * ((1.0 - w) * g.total[3 + j] + w * crisis[j]);
    (
        [fade * s[0], fade * s[1], fade * s[2], drag(0), drag(1), drag(2)],
        drag(3),
    )
}

/// The table lookups of [`series_and_pitch_sums`] for groups `g` at lre = log10(Re/m),
/// appended to `out`: C_s(Re_g) of every group, then the crisis factor c(Re_g) of every
/// group. They depend on the Reynolds number alone, so a lattice computes them once per
/// Reynolds-number node and reuses them at every Mach number
/// ([`series_and_pitch_sums_from_lookups`]).
pub fn group_lookups(aero: &Aerodynamics, g: &DiameterGroups, lre: f64, out: &mut Vec<f64>) {
    out.extend(g.log10_d.iter().map(|l| aero.side_force_fast.eval(lre + l)));
    out.extend(g.log10_d.iter().map(|l| aero.crisis_factor(lre + l)));
}

/// [`series_and_pitch_sums`] at lre = `reynolds_per_m.max(1.0).log10()` from that
/// Reynolds number's [`group_lookups`] `lookups`: the same operations in the same order on
/// the same values, so the same bits (test `sums_from_lookups_are_the_same_bits`).
pub fn series_and_pitch_sums_from_lookups(
    aero: &Aerodynamics,
    g: &DiameterGroups,
    mach: f64,
    lre: f64,
    lookups: &[f64],
) -> ([f64; 6], f64) {
    let fade = fade_out(mach, aero.side_force_fade[0], aero.side_force_fade[1]);
    let sub = aero.crossflow_drag_subcritical(mach);
    let w = aero.crisis_weight(mach);
    let n = g.log10_d.len();
    let (cs, cr) = lookups.split_at(n);
    let mut s = [0.0; 3];
    let mut crisis = [0.0; 4];
    if !g.tables.covered.is_empty() {
        aero.station_tables()
            .add_sums(&g.tables, lre, fade != 0.0, w != 0.0, &mut s, &mut crisis);
    }
    if fade != 0.0 {
        for (c, wt) in cs.iter().zip(&g.weights) {
            for j in 0..3 {
                s[j] += wt[j] * c;
            }
        }
    }
    if w != 0.0 {
        for (c, wt) in cr.iter().zip(&g.weights) {
            for j in 0..4 {
                crisis[j] += wt[3 + j] * c;
            }
        }
    }
    let drag = |j: usize| sub * ((1.0 - w) * g.total[3 + j] + w * crisis[j]);
    (
        [fade * s[0], fade * s[1], fade * s[2], drag(0), drag(1), drag(2)],
        drag(3),
    )
}

/// Eq. (3)'s station sum by its series in tan(gamma) (see the module documentation),
/// from the station moments `m` of [`yaw_series_moments`]; valid where
/// [`yaw_series_applies`].
#[inline(always)]
pub fn yaw_series_sum(drive: f64, kr: f64, m: &[f64; 6]) -> f64 {
    let k2 = kr * kr;
    drive * (m[0] - SERIES_T2 * k2 * m[1] + SERIES_T4 * k2 * k2 * m[2])
        - kr * (m[3] - SERIES_T2 * k2 * m[4] + SERIES_T4 * k2 * k2 * m[5])
}

impl Aerodynamics {
    /// Eq. (3): C_n at angle of attack `alpha` (rad), freestream Mach `mach`,
    /// `reynolds_per_m` = rho V / mu (1/m), speed `speed_m_s` (m/s), yaw rate `r` (rad/s),
    /// separation side `separation_side` and a scale on C_s (`cs_scale`, 1 nominal).
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn yaw_moment(
        &self,
        st: &Stations,
        alpha: f64,
        mach: f64,
        reynolds_per_m: f64,
        speed_m_s: f64,
        r: f64,
        separation_side: f64,
        cs_scale: f64,
    ) -> f64 {
        let coefficients = self.station_coefficients(st, mach, reynolds_per_m, true);
        let stations = st
            .arm
            .iter()
            .zip(&st.yaw_w)
            .zip(coefficients)
            .map(|((&arm, &w), (cs, cd))| (arm, w * cs, w * cd));
        math::sin(alpha) * yaw_station_sum(separation_side * cs_scale, r / speed_m_s, stations)
    }

    /// The local 2-D coefficients of Eq. (2)-(3) at every station for one flight condition,
    /// in station order: (cs_i, cd_i) with cs_i = F(M) C_s(Re_i) (the side-force fade applied)
    /// and cd_i = C_d(Re_i, M) through the drag crisis, Re_i = `reynolds_per_m` d_L,i. Stations
    /// of the same diameter as the previous one reuse its lookups. With `side_force` false,
    /// cs_i is 0 and its table is not read (Eq. (2) needs only cd_i).
    #[inline]
    pub fn station_coefficients<'a>(
        &'a self,
        st: &'a Stations,
        mach: f64,
        reynolds_per_m: f64,
        side_force: bool,
    ) -> impl Iterator<Item = (f64, f64)> + 'a {
        let fade = if side_force {
            fade_out(mach, self.side_force_fade[0], self.side_force_fade[1])
        } else {
            0.0
        };
        let sub = self.crossflow_drag_subcritical(mach);
        let w = self.crisis_weight(mach);
        let lre = math::log10(reynolds_per_m.max(1.0));
        st.same_d
            .iter()
            .zip(&st.log10_d)
            .scan((0.0, 0.0), move |c, (&same, &log10_d)| {
                if !same {
                    let l = lre + log10_d;
                    c.0 = if fade != 0.0 {
                        fade * self.side_force_fast.eval(l)
                    } else {
                        0.0
                    };
                    // with the crisis removed (w = 0) the drag is sub exactly (see crossflow_drag)
                    c.1 = if w != 0.0 {
                        sub * (1.0 - w * (1.0 - self.crisis_factor(l)))
                    } else {
                        sub
                    };
                }
                Some(*c)
            })
    }
}

#[cfg(test)]
mod tests {
    use crate::aero::stations::Stations;
    use crate::math;
    use crate::vehicle::Vehicle;
    use std::f64::consts::PI;

    const RE: f64 = 2.0e6; // 1/m: puts the critical band on the cone
    const V: f64 = 150.0;

    /// The lattice's per-Re lookups give [`super::series_and_pitch_sums`] bit for bit, with
    /// the tabulated segments and without, on both sides of every fade band: it fails if
    /// a lookup, an accumulation order or a skipped branch differs.
    #[test]
    fn sums_from_lookups_are_the_same_bits() {
        use super::{group_lookups, series_and_pitch_sums, series_and_pitch_sums_from_lookups};
        let v = Vehicle::paper();
        let a = &v.aero;
        let st = Stations::new(a, v.x_cg_m);
        let tabulated = st.diameter_groups_with(a.station_tables().for_cg(st.x_cg, a.d));
        assert!(!tabulated.tables.covered.is_empty());
        for g in [tabulated, st.diameter_groups()] {
            for re in [0.5, 40.0, 3.0e4, 2.0e5, 1.3e6, 3.0e6, 8.0e7] {
                let lre = math::log10(f64::max(re, 1.0));
                let mut lookups = Vec::new();
                group_lookups(a, &g, lre, &mut lookups);
                assert_eq!(lookups.len(), 2 * g.log10_d.len());
                for mach in [0.1, 0.41, 0.45, 0.49, 0.8, 0.99, 1.2, 2.5] {
                    let (x, y) = (
                        series_and_pitch_sums(a, &g, mach, re),
                        series_and_pitch_sums_from_lookups(a, &g, mach, lre, &lookups),
                    );
                    assert_eq!(x.0.map(f64::to_bits), y.0.map(f64::to_bits), "M {mach} Re {re}");
                    assert_eq!(x.1.to_bits(), y.1.to_bits(), "M {mach} Re {re}");
                }
            }
        }
    }

    #[test]
    fn odd_in_side_and_zero_for_symmetric_flow() {
        let v = Vehicle::paper();
        let st = Stations::new(&v.aero, v.x_cg_m);
        let a = &v.aero;
        let cp = a.yaw_moment(&st, PI / 2.0, 0.4, RE, V, 0.0, 1.0, 1.0);
        let cm = a.yaw_moment(&st, PI / 2.0, 0.4, RE, V, 0.0, -1.0, 1.0);
        assert!(cp > 0.0);
        assert_eq!(cp, -cm);
        assert_eq!(a.yaw_moment(&st, PI / 2.0, 0.4, RE, V, 0.0, 0.0, 1.0), 0.0);
        for r in [0.3, -0.7, 1.5] {
            let x = a.yaw_moment(&st, 1.4, 0.4, RE, V, r, 1.0, 1.0);
            let y = a.yaw_moment(&st, 1.4, 0.4, RE, V, -r, -1.0, 1.0);
            assert!((x + y).abs() < 1e-15, "C_n(-s,-r) = -C_n(s,r)");
            // symmetric flow: only the drag term, which opposes r
            assert!(a.yaw_moment(&st, PI / 2.0, 0.4, RE, V, r, 0.0, 1.0) * r < 0.0);
        }
    }

    #[test]
    fn zero_above_the_fade_out_when_not_rotating() {
        let v = Vehicle::paper();
        let st = Stations::new(&v.aero, v.x_cg_m);
        let hi = v.aero.side_force_fade[1];
        assert_eq!(v.aero.yaw_moment(&st, PI / 2.0, hi + 0.01, RE, V, 0.0, 1.0, 1.0), 0.0);
        assert_eq!(v.aero.yaw_moment(&st, PI / 2.0, 3.0, RE, V, 0.0, 1.0, 1.0), 0.0);
    }

    #[test]
    fn closed_form_constant_cs_at_zero_rate() {
        // With C_s = c everywhere and r = 0: C_n = c s int |x-x_cg| d_L dx / (A d).
        let mut cfg = crate::config::VehicleConfig::paper();
        cfg.aero.side_force_table = crate::config::TableSource::inline(vec![1.0, 1e10], vec![0.5, 0.5]);
        let v = Vehicle::new(cfg).unwrap();
        let st = Stations::new(&v.aero, v.x_cg_m);
        let n = 100_000;
        let h = v.body.length_m / n as f64;
        let mut s = 0.0;
        for k in 0..n {
            let x = (k as f64 + 0.5) * h;
            s += (x - v.x_cg_m).abs() * v.body.local_diameter(x) * h;
        }
        let want = 0.5 * s / (v.area() * v.d());
        let got = v.aero.yaw_moment(&st, PI / 2.0, 0.3, RE, V, 0.0, 1.0, 1.0);
        assert!((got - want).abs() < 1e-6 * want, "{got} vs {want}");
    }

    #[test]
    fn drag_term_closed_form_on_cylinder_part() {
        // With s = 0, the drag term alone, compared with a fine direct sum of
        // -C_d sin(g) |l| d_L / (A d) using the same local C_d.
        let v = Vehicle::paper();
        let st = Stations::new(&v.aero, v.x_cg_m);
        let r = 0.8;
        let mc = 0.3;
        let n = 200_000;
        let h = v.body.length_m / n as f64;
        let mut s = 0.0;
        for k in 0..n {
            let x = (k as f64 + 0.5) * h;
            let dl = v.body.local_diameter(x);
            let l = (x - v.x_cg_m).abs();
            let cd = v.aero.crossflow_drag(mc, Some(RE * dl));
            let g = math::atan(l * r / V);
            s -= cd * math::sin(g) * l * dl * h;
        }
        let want = s / (v.area() * v.d());
        let got = v.aero.yaw_moment(&st, PI / 2.0, mc, RE, V, r, 0.0, 1.0);
        assert!((got - want).abs() < 5e-3 * want.abs(), "{got} vs {want}");
    }

    #[test]
    fn grouped_sums_equal_the_per_station_sums() {
        use super::{series_and_pitch_sums, yaw_series_moments};
        let v = Vehicle::paper();
        let a = &v.aero;
        for dx in [-0.05, 0.0, 0.03] {
            let st = Stations::new(a, v.x_cg_m + dx);
            let groups = st.diameter_groups();
            assert!(groups.log10_d.len() < st.len(), "the cylinder's stations share a group");
            // supersonic (no side force, no crisis), transonic (side force), subsonic with the crisis
            for (mach, re) in [(3.0, 4e5), (0.8, 3e6), (0.45, 2.5e6), (0.2, 8e5)] {
                let (ws, wd): (Vec<f64>, Vec<f64>) = a
                    .station_coefficients(&st, mach, re, true)
                    .zip(&st.yaw_w)
                    .map(|((cs, cd), w)| (w * cs, w * cd))
                    .unzip();
                let want = yaw_series_moments(&st.arm, &ws, &wd);
                let cmq90: f64 = a
                    .station_coefficients(&st, mach, re, false)
                    .zip(&st.pitch_w)
                    .map(|((_, cd), w)| w * cd)
                    .sum();
                let (got, got_cmq90) = series_and_pitch_sums(a, &groups, mach, re);
                for j in 0..6 {
                    assert!(
                        (got[j] - want[j]).abs() <= 1e-13 * want[j].abs().max(1e-3 * want[3].abs()),
                        "M {mach} moment {j}: {} vs {}",
                        got[j],
                        want[j]
                    );
                }
                assert!((got_cmq90 - cmq90).abs() <= 1e-13 * cmq90.abs());
            }
        }
    }

    #[test]
    fn tabulated_sums_equal_the_per_station_sums() {
        // over unit Reynolds numbers sweeping the critical band along the cone, Mach numbers
        // with and without the side force and the crisis, c.g. shifts of the dispersions
        use super::{series_and_pitch_sums, yaw_series_moments};
        let v = Vehicle::paper();
        let a = &v.aero;
        let mut worst = [0.0f64; 7];
        for dx in [-0.05, -0.01, 0.0, 0.02, 0.05] {
            let st = Stations::new(a, v.x_cg_m + dx);
            let tables = a.station_tables().for_cg(st.x_cg, a.d);
            assert_eq!(tables.covered.len(), 1, "the cone is tabulated");
            let groups = st.diameter_groups_with(tables);
            assert_eq!(groups.log10_d.len(), 1, "the cylinder is the one group left");
            for mach in [0.2, 0.45, 0.8] {
                for k in 0..400 {
                    let re = math::powf(10f64, 4.0 + k as f64 * 0.0087);
                    let (ws, wd): (Vec<f64>, Vec<f64>) = a
                        .station_coefficients(&st, mach, re, true)
                        .zip(&st.yaw_w)
                        .map(|((cs, cd), w)| (w * cs, w * cd))
                        .unzip();
                    let want = yaw_series_moments(&st.arm, &ws, &wd);
                    let cmq90: f64 = a
                        .station_coefficients(&st, mach, re, false)
                        .zip(&st.pitch_w)
                        .map(|((_, cd), w)| w * cd)
                        .sum();
                    let (got, got_cmq90) = series_and_pitch_sums(a, &groups, mach, re);
                    for j in 0..6 {
                        // relative to the size of the side-force (j < 3) or drag (j >= 3) sums
                        let scale = if j < 3 {
                            want[0].abs().max(1e-3 * want[3].abs()) * math::powi(v.body.length_m, j as i32 * 2)
                        } else {
                            want[j].abs()
                        };
                        worst[j] = worst[j].max((got[j] - want[j]).abs() / scale);
                    }
                    worst[6] = worst[6].max((got_cmq90 - cmq90).abs() / cmq90.abs());
                }
            }
        }
        println!("tabulated vs per-station sums, worst relative difference [S0 S2 S4 D1 D3 D5 Cmq90]: {worst:?}");
        assert!(worst.iter().all(|&e| e < 1e-3), "{worst:?}");
    }

    #[test]
    fn yaw_quadrature_converges() {
        // Against a 70x finer rule, over unit Reynolds numbers that sweep the critical
        // band along the whole cone: the error is below 1 % of the size of the terms.
        let v = Vehicle::paper();
        let a = &v.aero;
        let fine = Stations::with_log_step(a, v.x_cg_m, 0.005);
        let st = Stations::new(a, v.x_cg_m);
        for k in 0..60 {
            let re = math::powf(10f64, 5.3 + k as f64 * 0.03);
            let f = a.yaw_moment(&fine, PI / 2.0, 0.3, re, V, 0.5, 1.0, 1.0);
            let c = a.yaw_moment(&st, PI / 2.0, 0.3, re, V, 0.5, 1.0, 1.0);
            let scale = a.yaw_moment(&fine, PI / 2.0, 0.3, re, V, 0.0, 1.0, 1.0).abs()
                + a.yaw_moment(&fine, PI / 2.0, 0.3, re, V, 0.5, 0.0, 1.0).abs();
            assert!((f - c).abs() <= 0.01 * scale, "Re/m {re}: {c} vs fine {f}");
        }
    }
}
