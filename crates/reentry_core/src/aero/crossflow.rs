//! Crossflow drag of a circular cylinder and the finite-length factor (docs/model.md section 3).
//!
//! C_dc(M_c, Re_c) = C_dn(M_c) [1 - w(M_c) (1 - C_d(Re_c) / C_d,sub)]
//!
//! - C_dn(M_c): Jorgensen, NASA TR R-474 (1977), Fig. 1 (subcritical Re curve), table data;
//! - C_d(Re)/C_d,sub: the drag crisis of a smooth 2-D cylinder (DNV-RP-C205; Achenbach 1968),
//!   table data, as a factor on the subcritical value;
//! - w(M_c): 1 below `drag_crisis_fade_mach[0]`, 0 above `[1]` (smooth step): compressibility
//!   removes the drag crisis by crossflow Mach ~0.45-0.5 (TR R-474 Figs. 1, 3).
//!
//! Crossflow Reynolds number Re_c = rho V sin(alpha) d_L / mu (at alpha = 90 deg the paper's
//! Re = rho V d_L / mu). `None` for Re means "subcritical" (no crisis), the condition of
//! Jorgensen's Fig. 1 curve, used for the tables of Figs. 3-6.
//!
//! eta: finite-length factor eta(l/d) (TR R-474 Fig. 4) for subsonic crossflow, going
//! smoothly to 1 over `eta_fade_mach` (supersonic crossflow, Jorgensen).

use super::Aerodynamics;
use crate::math;
use crate::tables::{fade_out, fade_out_scaled, Lookup};
use std::f64::consts::LOG10_E;

impl Aerodynamics {
    /// Drag-crisis factor C_d(Re)/C_d,sub at log10(Re) (fast uniform table).
    #[inline(always)]
    pub fn crisis_factor(&self, log10_re: f64) -> f64 {
        self.crisis_fast.eval(log10_re)
    }

    /// Weight of the drag crisis at crossflow Mach `mc` (1 incompressible, 0 once removed).
    #[inline(always)]
    pub fn crisis_weight(&self, mc: f64) -> f64 {
        fade_out(mc, self.crisis_fade[0], self.crisis_fade[1])
    }

    /// Subcritical crossflow drag C_dn(M_c) of Jorgensen Fig. 1, exact at its data points.
    #[inline]
    pub fn crossflow_drag_subcritical(&self, mc: f64) -> f64 {
        self.cdn_vs_mach.eval(mc.abs())
    }

    /// Crossflow drag coefficient C_dc(M_c, Re_c) of a circular cylinder
    /// (per unit length, on its diameter). `re` None: subcritical.
    /// Valid for M_c >= 0 and Re_c in 1e3-1e9 (clamped outside).
    pub fn crossflow_drag(&self, mc: f64, re: Option<f64>) -> f64 {
        let sub = self.crossflow_drag_subcritical(mc);
        match re {
            None => sub,
            Some(re) => {
                let w = self.crisis_weight(mc);
                if w == 0.0 {
                    // the crisis is removed (M_c above the fade): sub * (1 - 0 * (1 - factor)) is
                    // sub exactly (the factor is finite), so the lookup and its log10 are skipped
                    return sub;
                }
                sub * (1.0 - w * (1.0 - self.crisis_factor(math::log10(re.max(1.0)))))
            }
        }
    }

    /// [`Aerodynamics::crossflow_drag`] by [`Lookup::Uniform`]: C_dn(M_c) from its uniform
    /// grid (equal to the source to rounding for the built-in table), the crisis weight's
    /// division by its band done once, and log10(Re) as
    /// ln(Re) log10(e) (the library's ln is a fraction of its log10's cost; the two differ by
    /// an ulp or so, which moves the crisis factor by ~1e-16 of itself).
    #[inline]
    pub fn crossflow_drag_uniform(&self, mc: f64, re: Option<f64>) -> f64 {
        let sub = self.cdn_fast.eval(mc.abs());
        match re {
            None => sub,
            Some(re) => {
                let w = fade_out_scaled(mc, self.crisis_fade[0], self.crisis_fade[1], self.crisis_fade_inv_width);
                if w == 0.0 {
                    return sub;
                }
                sub * (1.0 - w * (1.0 - self.crisis_factor(math::ln(re.max(1.0)) * LOG10_E)))
            }
        }
    }

    /// [`Aerodynamics::crossflow_drag`] or [`Aerodynamics::crossflow_drag_uniform`], as `lookup` says.
    #[inline]
    pub fn crossflow_drag_with(&self, lookup: Lookup, mc: f64, re: Option<f64>) -> f64 {
        match lookup {
            Lookup::Source => self.crossflow_drag(mc, re),
            Lookup::Uniform => self.crossflow_drag_uniform(mc, re),
        }
    }

    /// The 2-D cylinder drag coefficient of the source table at Re (exact at its points),
    /// incompressible.
    pub fn cylinder_drag_2d(&self, re: f64) -> f64 {
        self.cylinder_cd.eval(re)
    }

    /// The 2-D side-force coefficient |C_s| of the source table at Re (exact at its points).
    pub fn side_force_2d(&self, re: f64) -> f64 {
        self.side_force.eval(re)
    }

    /// Finite-length factor eta at crossflow Mach `mc`: eta(l/d) subsonic, -> 1 supersonic.
    #[inline]
    pub fn eta(&self, mc: f64) -> f64 {
        let f = fade_out(mc, self.eta_fade[0], self.eta_fade[1]);
        self.eta_subsonic * f + (1.0 - f)
    }

    /// [`Aerodynamics::eta`] with the fade's division done once (for [`Lookup::Uniform`]).
    #[inline(always)]
    pub fn eta_uniform(&self, mc: f64) -> f64 {
        let f = fade_out_scaled(mc, self.eta_fade[0], self.eta_fade[1], self.eta_fade_inv_width);
        self.eta_subsonic * f + (1.0 - f)
    }

    /// eta(l/d) of the source table (Jorgensen Fig. 4), exact at its points.
    pub fn eta_of_fineness(&self, fineness: f64) -> f64 {
        self.eta_table.eval(fineness)
    }
}

#[cfg(test)]
mod tests {
    use crate::math;
    use crate::vehicle::Vehicle;

    fn csv_rows(text: &str) -> Vec<Vec<String>> {
        text.lines()
            .filter(|l| !l.trim().is_empty() && !l.starts_with('#'))
            .skip(1)
            .map(|l| l.split(',').map(|s| s.trim().to_string()).collect())
            .collect()
    }

    #[test]
    fn jorgensen_crossflow_table_reproduced_at_its_points() {
        let v = Vehicle::paper();
        let rows = csv_rows(include_str!("../../data/crossflow_cdn_vs_mach.csv"));
        let mut n = 0;
        for r in rows {
            let m: f64 = r[0].parse().unwrap();
            if !m.is_finite() {
                continue;
            }
            let c: f64 = r[1].parse().unwrap();
            assert_eq!(v.aero.crossflow_drag(m, None), c, "M_n = {m}");
            n += 1;
        }
        assert!(n >= 20);
    }

    #[test]
    fn uniform_lookup_equals_the_source_lookup_to_rounding() {
        // the uniform C_dn grid holds every Jorgensen abscissa and ln(Re)/ln(10) is log10(Re)
        // to an ulp: the two paths agree to ~1e-15 over crossflow Mach 0-8 and Re_c 1e2-1e10,
        // through the crisis and its fade (M_c 0.40-0.50)
        let v = Vehicle::paper();
        let a = &v.aero;
        for i in 0..=1600 {
            let mc = i as f64 * 0.005 + 1e-4 * (i % 7) as f64;
            for e in 0..=80 {
                let re = math::powf(10f64, 2.0 + 0.1 * e as f64);
                for r in [None, Some(re)] {
                    let (u, s) = (a.crossflow_drag_uniform(mc, r), a.crossflow_drag(mc, r));
                    assert!((u - s).abs() <= 2e-15 * s, "M_c {mc}, Re {r:?}: {u} vs {s}");
                    assert!((a.eta_uniform(mc) - a.eta(mc)).abs() <= 1e-15, "eta at M_c {mc}");
                }
            }
        }
    }

    #[test]
    fn eta_table_reproduced_and_fit_agrees() {
        let v = Vehicle::paper();
        for r in csv_rows(include_str!("../../data/eta_vs_fineness.csv")) {
            let (x, fig, fit): (f64, f64, f64) = (r[0].parse().unwrap(), r[1].parse().unwrap(), r[2].parse().unwrap());
            assert_eq!(v.aero.eta_of_fineness(x), fig);
            // Jorgensen's fit, independent of the digitized curve.
            let f = 1.0 - 23.009 / (x + 122.769) - math::powi(13.0065 / (x + 24.3676), 2);
            assert!((f - fit).abs() < 2e-3, "fit at {x}: {f} vs {fit}");
            assert!((f - fig).abs() < 0.01, "fit vs figure at {x}");
        }
    }

    #[test]
    fn eta_goes_to_one_supersonic() {
        let v = Vehicle::paper();
        assert_eq!(v.aero.eta(2.0), 1.0);
        assert!((v.aero.eta(0.3) - v.aero.eta_subsonic).abs() < 1e-15);
        assert!(v.aero.eta_subsonic > 0.55 && v.aero.eta_subsonic < 0.65);
    }

    #[test]
    fn drag_crisis_follows_the_cylinder_table_at_low_mach_and_vanishes_by_mach_half() {
        let v = Vehicle::paper();
        let sub = v.aero.crossflow_drag_subcritical(0.1);
        for r in csv_rows(include_str!("../../data/cylinder_cd_vs_re.csv")) {
            let (re, cd): (f64, f64) = (r[0].parse().unwrap(), r[1].parse().unwrap());
            let got = v.aero.crossflow_drag(0.1, Some(re));
            let want = sub * cd / 1.208;
            // the fast table's resampling (0.002 decade) rounds the kink at the crisis
            // minimum by at most h |slope change| / 4 ~ 0.3 %
            assert!((got - want).abs() < 5e-3 * want, "Re {re}: {got} vs {want}");
            assert_eq!(v.aero.cylinder_drag_2d(re), cd);
        }
        // compressibility removes the crisis
        assert_eq!(
            v.aero.crossflow_drag(0.6, Some(6.4e5)),
            v.aero.crossflow_drag(0.6, None)
        );
    }

    #[test]
    fn supercritical_drag_near_jorgensen_fig3() {
        // TR R-474 Fig. 3 (read +-0.02), a check of the crisis/Mach blend, not a fit:
        // within 0.2 in C_dn at M_n 0.25-0.40 on the supercritical branch.
        let v = Vehicle::paper();
        for r in csv_rows(include_str!("../../data/jorgensen_fig3_supercritical.csv")) {
            let (m, re, c): (f64, f64, f64) = (r[0].parse().unwrap(), r[1].parse().unwrap(), r[2].parse().unwrap());
            if m <= 0.40 {
                let got = v.aero.crossflow_drag(m, Some(re));
                assert!((got - c).abs() < 0.21, "M {m} Re {re}: {got} vs {c}");
            }
        }
    }
}
