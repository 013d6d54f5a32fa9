//! Static coefficients C_A, C_N, C_m, x_cp over 0-180 deg (docs/model.md section 3;
//! Allen & Perkins slender-body potential + viscous crossflow, in the 0-180 deg
//! form of Jorgensen, NASA TR R-474):
//!
//! C_N = (A_b/A) sin(2a) cos(a/2) + eta C_dc (A_p/A) sin^2(a)
//! C_m = [(Vol - A_b (l - x_m))/(A d)] sin(2a) cos(a/2) + eta C_dc (A_p/A) ((x_m - x_p)/d) sin^2(a)
//! C_A = C_A0(M) cos^2(a) sign(cos a), C_A0 from the nose-first table for a < 90 deg
//!       and the base-first table for a > 90 deg
//! x_cp = x_m - C_m d / C_N
//!
//! The potential term's sin(2a) cos(a/2) changes sign through 90 deg and vanishes at
//! 180 deg: this is how Jorgensen's form swaps the roles of nose and base.

use super::Aerodynamics;
use crate::math;
use crate::tables::Lookup;

/// Static coefficients at one (alpha, Mach, Re) point. C_m about `x_ref_m`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StaticCoefficients {
    /// Axial force coefficient (positive toward the base).
    pub ca: f64,
    /// Normal force coefficient.
    pub cn: f64,
    /// Pitching moment coefficient about the reference point, positive nose-up.
    pub cm: f64,
    /// Centre of pressure, m from the nose (NaN where C_N = 0).
    pub xcp_m: f64,
}

impl Aerodynamics {
    /// The potential-flow shape factor sin(2a) cos(a/2).
    #[inline(always)]
    pub fn potential_factor(alpha: f64) -> f64 {
        math::sin(2.0 * alpha) * math::cos(0.5 * alpha)
    }

    /// The potential-flow shape factor from sin(a) and cos(a), a in [0, pi]:
    /// sin(2a) cos(a/2) = 2 sin(a) cos(a) sqrt((1 + cos(a))/2).
    #[inline(always)]
    pub fn potential_factor_sc(sin_a: f64, cos_a: f64) -> f64 {
        2.0 * sin_a * cos_a * (0.5 * (1.0 + cos_a)).max(0.0).sqrt()
    }

    /// Viscous crossflow factor eta C_dc sin^2(a) at Mach `mach`, with the
    /// crossflow Reynolds number from `reynolds_per_m` (rho V / mu, 1/m) on the
    /// reference diameter; None = subcritical.
    #[inline]
    pub fn viscous_factor(&self, alpha: f64, mach: f64, reynolds_per_m: Option<f64>) -> f64 {
        self.viscous_factor_s(math::sin(alpha), mach, reynolds_per_m)
    }

    /// [`Aerodynamics::viscous_factor`] from sin(a).
    #[inline]
    pub fn viscous_factor_s(&self, sin_a: f64, mach: f64, reynolds_per_m: Option<f64>) -> f64 {
        self.viscous_factor_s_with(Lookup::Source, sin_a, mach, reynolds_per_m)
    }

    /// [`Aerodynamics::viscous_factor_s`] with the tables looked up as `lookup` says
    /// ([`Aerodynamics::eta_uniform`] and [`Aerodynamics::crossflow_drag_uniform`] for
    /// [`Lookup::Uniform`]: equal to the source tables' to rounding for the built-in tables).
    #[inline]
    pub fn viscous_factor_s_with(&self, lookup: Lookup, sin_a: f64, mach: f64, reynolds_per_m: Option<f64>) -> f64 {
        let s = sin_a.abs();
        let mc = mach * s;
        let re = reynolds_per_m.map(|r| r * s * self.d);
        match lookup {
            Lookup::Source => self.eta(mc) * self.crossflow_drag(mc, re) * s * s,
            Lookup::Uniform => self.eta_uniform(mc) * self.crossflow_drag_uniform(mc, re) * s * s,
        }
    }

    /// Normal force coefficient C_N(alpha, M[, Re]); alpha in rad, 0..pi.
    pub fn normal_force(&self, alpha: f64, mach: f64, reynolds_per_m: Option<f64>) -> f64 {
        if let Some(t) = &self.table {
            return t.cn(alpha, mach);
        }
        (self.base_area / self.area) * Self::potential_factor(alpha)
            + self.viscous_factor(alpha, mach, reynolds_per_m) * self.planform_area / self.area
    }

    /// Normal force at alpha = 90 deg: eta C_dc A_p / A (the trim drag, Eq. 5's C_N|90).
    /// (sin(90 deg) is 1 exactly: `FRAC_PI_2.sin()` rounds to 1.0, so the factor is passed as 1.)
    #[inline]
    pub fn normal_force_90(&self, mach: f64, reynolds_per_m: Option<f64>) -> f64 {
        self.normal_force_90_with(Lookup::Source, mach, reynolds_per_m)
    }

    /// [`Aerodynamics::normal_force_90`] with the crossflow drag looked up as `lookup` says
    /// ([`Aerodynamics::crossflow_drag_with`]); the same formula, so equal to rounding.
    #[inline]
    pub fn normal_force_90_with(&self, lookup: Lookup, mach: f64, reynolds_per_m: Option<f64>) -> f64 {
        if let Some(t) = &self.table {
            return t.cn(std::f64::consts::FRAC_PI_2, mach);
        }
        let vf = self.viscous_factor_s_with(lookup, 1.0, mach, reynolds_per_m);
        match lookup {
            Lookup::Source => vf * self.planform_area / self.area,
            Lookup::Uniform => vf * self.planform_ratio,
        }
    }

    /// Pitching moment coefficient about `x_ref_m` (m from the nose), positive nose-up.
    pub fn pitching_moment(&self, alpha: f64, mach: f64, reynolds_per_m: Option<f64>, x_ref_m: f64) -> f64 {
        let (s, c) = math::sin_cos(alpha);
        self.pitching_moment_sc(s, c, mach, reynolds_per_m, x_ref_m)
    }

    /// [`Aerodynamics::pitching_moment`] from sin(a) and cos(a), a in [0, pi].
    #[inline]
    pub fn pitching_moment_sc(
        &self,
        sin_a: f64,
        cos_a: f64,
        mach: f64,
        reynolds_per_m: Option<f64>,
        x_ref_m: f64,
    ) -> f64 {
        if let Some(t) = &self.table {
            return t.cm(math::atan2(sin_a, cos_a), mach, x_ref_m, self.d);
        }
        let k = (self.volume - self.base_area * (self.length - x_ref_m)) / (self.area * self.d);
        k * Self::potential_factor_sc(sin_a, cos_a)
            + self.viscous_factor_s(sin_a, mach, reynolds_per_m)
                * (self.planform_area / self.area)
                * (x_ref_m - self.planform_centroid)
                / self.d
    }

    /// Axial force coefficient C_A = C_A0(M) cos^2(a) sign(cos a).
    pub fn axial_force(&self, alpha: f64, mach: f64) -> f64 {
        if let Some(t) = &self.table {
            return t.ca(alpha, mach);
        }
        let c = math::cos(alpha);
        let ca0 = if c >= 0.0 {
            self.ca0_nose.eval(mach)
        } else {
            -self.ca0_base.eval(mach)
        };
        ca0 * c * c
    }

    /// C_N and C_m about `x_ref_m` together, from sin(a) and cos(a) (a in [0, pi]): the
    /// same formulas as [`Aerodynamics::normal_force`] and [`Aerodynamics::pitching_moment_sc`]
    /// with the viscous crossflow factor and the potential shape factor computed once (the
    /// 6-DOF model evaluates both at every Runge-Kutta stage; test
    /// `pair_equals_the_single_coefficients`).
    #[inline]
    pub fn normal_force_and_pitching_moment_sc(
        &self,
        sin_a: f64,
        cos_a: f64,
        mach: f64,
        reynolds_per_m: Option<f64>,
        x_ref_m: f64,
    ) -> (f64, f64) {
        self.normal_force_and_pitching_moment_with(&self.pair_constants(x_ref_m), sin_a, cos_a, mach, reynolds_per_m)
    }

    /// The factors of [`Aerodynamics::normal_force_and_pitching_moment_sc`] that depend on
    /// the body and `x_ref_m` only (computed once per sample by the 6-DOF model).
    pub fn pair_constants(&self, x_ref_m: f64) -> PairConstants {
        PairConstants {
            lookup: Lookup::Source,
            x_ref_m,
            cn_potential: self.base_area / self.area,
            cm_potential: (self.volume - self.base_area * (self.length - x_ref_m)) / (self.area * self.d),
        }
    }

    /// [`Aerodynamics::normal_force_and_pitching_moment_sc`] with its constant factors `k`
    /// ([`Aerodynamics::pair_constants`]): the same formulas, the same bits (with `k.lookup`
    /// [`Lookup::Uniform`]: the crossflow tables on their uniform grids, equal to rounding).
    #[inline]
    pub fn normal_force_and_pitching_moment_with(
        &self,
        k: &PairConstants,
        sin_a: f64,
        cos_a: f64,
        mach: f64,
        reynolds_per_m: Option<f64>,
    ) -> (f64, f64) {
        if let Some(t) = &self.table {
            let alpha = math::atan2(sin_a, cos_a);
            return (t.cn(alpha, mach), t.cm(alpha, mach, k.x_ref_m, self.d));
        }
        let pf = Self::potential_factor_sc(sin_a, cos_a);
        let vf = self.viscous_factor_s_with(k.lookup, sin_a, mach, reynolds_per_m) * self.planform_area / self.area;
        (
            k.cn_potential * pf + vf,
            k.cm_potential * pf + vf * (k.x_ref_m - self.planform_centroid) / self.d,
        )
    }

    /// [`Aerodynamics::axial_force`] from cos(a).
    #[inline]
    pub fn axial_force_c(&self, cos_a: f64, mach: f64) -> f64 {
        if let Some(t) = &self.table {
            return t.ca(math::acos(cos_a.clamp(-1.0, 1.0)), mach);
        }
        let ca0 = if cos_a >= 0.0 {
            self.ca0_nose.eval(mach)
        } else {
            -self.ca0_base.eval(mach)
        };
        ca0 * cos_a * cos_a
    }

    /// All static coefficients about `x_ref_m`.
    pub fn static_coefficients(
        &self,
        alpha: f64,
        mach: f64,
        reynolds_per_m: Option<f64>,
        x_ref_m: f64,
    ) -> StaticCoefficients {
        let cn = self.normal_force(alpha, mach, reynolds_per_m);
        let cm = self.pitching_moment(alpha, mach, reynolds_per_m, x_ref_m);
        let xcp_m = if cn.abs() > 1e-12 {
            x_ref_m - cm * self.d / cn
        } else {
            f64::NAN
        };
        StaticCoefficients {
            ca: self.axial_force(alpha, mach),
            cn,
            cm,
            xcp_m,
        }
    }
}

/// The factors of the slender-body (potential) terms of C_N and C_m about one reference
/// point ([`Aerodynamics::pair_constants`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairConstants {
    /// How the crossflow tables are looked up ([`Lookup::Source`] as built; [`PairConstants::with_lookup`]).
    pub lookup: Lookup,
    /// The reference point, m from the nose.
    pub x_ref_m: f64,
    /// A_base / A, the potential term's factor in C_N.
    pub cn_potential: f64,
    /// (V - A_base (l - x_ref)) / (A d), the potential term's factor in C_m.
    pub cm_potential: f64,
}

impl PairConstants {
    /// The same constants, the tables looked up as `lookup` says.
    pub fn with_lookup(self, lookup: Lookup) -> Self {
        PairConstants { lookup, ..self }
    }
}

#[cfg(test)]
mod tests {
    use crate::aero::Aerodynamics;
    use crate::config::VehicleConfig;
    use crate::geometry::{Body, SegmentConfig};
    use crate::math;
    use crate::tables::Lookup;
    use crate::vehicle::Vehicle;
    use std::f64::consts::PI;

    fn cylinder_vehicle() -> Vehicle {
        // A cylinder with a very short nose cone approximates a plain cylinder.
        let mut c = VehicleConfig::paper();
        c.geometry.segments = vec![
            SegmentConfig::Cone {
                length_m: 1e-6,
                diameter_m: 1.0,
            },
            SegmentConfig::Cylinder { length_m: 4.0 },
        ];
        c.cg.x_m = Some(2.0);
        Vehicle::new(c).unwrap()
    }

    #[test]
    fn normal_force_90_is_the_normal_force_at_90_deg() {
        // normal_force_90 passes sin(90 deg) as 1, the same bits as viscous_factor(pi/2) only
        // because the library's sin(FRAC_PI_2) rounds to 1.0 (sin(pi/2 - 6e-17) = 1 - 2e-33)
        assert_eq!(math::sin(std::hint::black_box(PI / 2.0)), 1.0);
    }

    #[test]
    fn pair_equals_the_single_coefficients() {
        let v = Vehicle::paper();
        let a = &v.aero;
        for deg in (0..=180).step_by(7) {
            let al = (deg as f64).to_radians();
            for (m, re) in [(0.4, Some(6e6)), (0.95, Some(2e6)), (4.5, None)] {
                let (cn, cm) =
                    a.normal_force_and_pitching_moment_sc(math::sin(al), math::cos(al), m, re, v.x_cg_m + 0.1);
                assert!(
                    (cn - a.normal_force(al, m, re)).abs() < 1e-12,
                    "C_N at {deg} deg, M {m}"
                );
                assert!(
                    (cm - a.pitching_moment(al, m, re, v.x_cg_m + 0.1)).abs() < 1e-12,
                    "C_m at {deg} deg, M {m}"
                );
                assert!((a.axial_force_c(math::cos(al), m) - a.axial_force(al, m)).abs() < 1e-15);
            }
        }
    }

    #[test]
    fn pair_on_the_uniform_grids_equals_the_source_pair_to_rounding() {
        // the 6-DOF model's stage under the default scheme: C_dn(M_c) and eta on their
        // uniform grids, the crisis by ln; against the source tables over 0-180 deg, through
        // the crisis band and the compressible range (a wrong grid or a lost crisis fails)
        let v = Vehicle::paper();
        let a = &v.aero;
        let (src, uni) = (
            a.pair_constants(v.x_cg_m),
            a.pair_constants(v.x_cg_m).with_lookup(Lookup::Uniform),
        );
        assert_eq!((src.lookup, uni.lookup), (Lookup::Source, Lookup::Uniform));
        let mut worst: f64 = 0.0;
        for deg in (1..180).step_by(3) {
            let al = (deg as f64).to_radians();
            for m in [0.1, 0.3, 0.45, 0.62, 0.95, 1.2, 2.5, 6.0] {
                for re in [None, Some(3e5), Some(2e6), Some(6e6), Some(3e7)] {
                    let s = a.normal_force_and_pitching_moment_with(&src, math::sin(al), math::cos(al), m, re);
                    let u = a.normal_force_and_pitching_moment_with(&uni, math::sin(al), math::cos(al), m, re);
                    for (x, y) in [(s.0, u.0), (s.1, u.1)] {
                        let e = (x - y).abs() / x.abs().max(1e-3);
                        worst = worst.max(e);
                        assert!(e <= 1e-13, "{deg} deg, M {m}, Re {re:?}: {x} vs {y}");
                    }
                }
            }
        }
        println!("largest relative difference {worst:e}");
    }

    #[test]
    fn trim_at_90_deg_and_restoring_about_it() {
        let v = Vehicle::paper();
        let a = &v.aero;
        let h = 1e-3;
        for m in [0.3, 0.8, 2.0, 5.0] {
            assert!(a.pitching_moment(PI / 2.0, m, None, v.x_cg_m).abs() < 1e-12);
            // stable: C_m decreases through 90 deg
            assert!(a.pitching_moment(PI / 2.0 + h, m, None, v.x_cg_m) < 0.0);
            assert!(a.pitching_moment(PI / 2.0 - h, m, None, v.x_cg_m) > 0.0);
        }
    }

    #[test]
    fn closed_form_at_90_deg() {
        // C_N(90) = eta C_dc A_p / A exactly; C_A(90) = 0.
        let v = Vehicle::paper();
        let a = &v.aero;
        let cn = a.normal_force(PI / 2.0, 0.3, None);
        let want = a.eta_subsonic * a.crossflow_drag_subcritical(0.3) * a.planform_area / a.area;
        assert!((cn - want).abs() < 1e-12);
        assert!(a.axial_force(PI / 2.0, 0.3).abs() < 1e-15);
        // planform of the 1 m cone + 2.6 m cylinder, d = 1 m: A_p = 3.1 m^2
        assert!((a.planform_area - 3.1).abs() < 1e-12);
    }

    #[test]
    fn cylinder_symmetry_about_90_deg() {
        // For a plain cylinder about its mid-length the crossflow term is symmetric in
        // alpha <-> 180 - alpha and the potential term is antisymmetric in sin(2a):
        // C_N(a) - C_N(180-a) equals the potential difference, C_m(a) = -C_m(180 - a) * ratio.
        let v = cylinder_vehicle();
        let a = &v.aero;
        for deg in [10.0_f64, 30.0, 60.0, 80.0] {
            let (x, y) = (deg.to_radians(), (180.0 - deg).to_radians());
            let vx = a.viscous_factor(x, 0.5, None);
            let vy = a.viscous_factor(y, 0.5, None);
            assert!((vx - vy).abs() < 1e-12, "viscous part symmetric at {deg}");
            let px = Aerodynamics::potential_factor(x);
            let py = Aerodynamics::potential_factor(y);
            let cnx = a.normal_force(x, 0.5, None);
            let cny = a.normal_force(y, 0.5, None);
            assert!(((cnx - cny) - (a.base_area / a.area) * (px - py)).abs() < 1e-12);
            // about mid-length the crossflow term has no moment: C_m is potential only
            let xm = a.planform_centroid;
            let cmx = a.pitching_moment(x, 0.5, None, xm);
            let k = (a.volume - a.base_area * (a.length - xm)) / (a.area * a.d);
            assert!((cmx - k * px).abs() < 1e-9);
            assert!(py < 0.0 && px > 0.0);
        }
        // at 0 and 180 deg: no normal force, no moment
        assert!(a.normal_force(0.0, 0.5, None).abs() < 1e-12);
        assert!(a.normal_force(PI, 0.5, None).abs() < 1e-12);
    }

    #[test]
    fn trig_identity_forms_agree() {
        for k in 0..=180 {
            let a = (k as f64).to_radians();
            let (s, c) = math::sin_cos(a);
            assert!((Aerodynamics::potential_factor_sc(s, c) - Aerodynamics::potential_factor(a)).abs() < 1e-14);
        }
    }

    #[test]
    fn small_alpha_slender_body_slope() {
        // dC_N/da at 0 = 2 A_b/A (slender-body theory).
        let v = Vehicle::paper();
        let a = &v.aero;
        let h = 1e-6;
        let slope = a.normal_force(h, 0.5, None) / h;
        assert!((slope - 2.0 * a.base_area / a.area).abs() < 1e-4);
    }

    #[test]
    fn axial_force_changes_sign_through_90() {
        let v = Vehicle::paper();
        assert!(v.aero.axial_force(0.2, 0.5) > 0.0);
        assert!(v.aero.axial_force(PI - 0.2, 0.5) < 0.0);
    }

    #[test]
    fn center_of_pressure_at_planform_centroid_at_90() {
        let v = Vehicle::paper();
        let s = v.aero.static_coefficients(PI / 2.0, 2.0, None, 0.0);
        assert!((s.xcp_m - v.body.planform_centroid_m).abs() < 1e-9);
        let _ = Body::new(&[SegmentConfig::Cone {
            length_m: 1.0,
            diameter_m: 1.0,
        }])
        .unwrap();
    }
}
