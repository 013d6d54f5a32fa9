//! Pitch damping C_mq(alpha, M) (docs/model.md section 4, Eq. 1-2; the paper's Fig. 8).
//!
//! - At alpha near 90 deg, Eq. (2): C_mq = -4/(A d^2) * integral C_d(Re_L, M_c) (x_cg - x)^2 d_L dx,
//!   a strip quadrature with the local 2-D crossflow drag (see [`super::crossflow`]).
//! - Near 0 and 180 deg, subsonic: slender-body theory about x_m,
//!   C_mq = -4 (S_t/A) (arm/d)^2 with S_t the area of the trailing end and arm its distance
//!   from x_m (nose first: the base, l - x_m; base first: the nose tip, whose area is zero).
//! - Near 0 and 180 deg, supersonic: Newtonian theory with Cp_max from the Rayleigh pitot
//!   formula (the "gamma correction"). Nose first, over the windward surfaces:
//!   C_mq = -(4 pi Cp_max/(A d^2)) integral r tan(delta) ((x - x_m) cos(delta) + r sin(delta))^2 dx,
//!   which for a sharp cone reduces to the closed form of docs/model.md section 12; base first, the flat
//!   base disk of radius R_b gives C_mq = -Cp_max pi R_b^4 / (A d^2) (the body behind it is shadowed).
//!
//! The end estimates are merged across Mach 0.9-1.1 (linear-in-smoothstep) and over alpha by
//! C_mq = sin^2(a) C_mq(90) + cos^2(a) C_mq,end, ignoring the 30-60 deg vortex-shedding
//! nonlinearity as the paper does. Nondimensional rate q d/(2V).

use super::stations::Stations;
use super::Aerodynamics;
use crate::constants::GAMMA_AIR;
use crate::math;
use crate::tables::fade_out;

/// Mach band over which the subsonic slender-body estimate hands over to the Newtonian one.
pub const END_ESTIMATE_BLEND_MACH: [f64; 2] = [0.9, 1.1];

/// Stagnation pressure coefficient Cp_max at freestream Mach `m` (ratio of specific heats
/// `gamma`): isentropic for M <= 1, Rayleigh pitot formula behind a normal shock for M > 1.
/// Limit 1.839 as M -> infinity for gamma = 1.4 (plain Newtonian: 2).
pub fn stagnation_pressure_coefficient(m: f64, gamma: f64) -> f64 {
    let m = m.max(1e-6);
    let g = gamma;
    let m2 = m * m;
    let ratio = if m <= 1.0 {
        math::powf(1.0 + 0.5 * (g - 1.0) * m2, g / (g - 1.0))
    } else {
        math::powf(
            math::powi(g + 1.0, 2) * m2 / (4.0 * g * m2 - 2.0 * (g - 1.0)),
            g / (g - 1.0),
        ) * (1.0 - g + 2.0 * g * m2)
            / (g + 1.0)
    };
    2.0 / (g * m2) * (ratio - 1.0)
}

impl Aerodynamics {
    /// Eq. (2): C_mq at alpha = 90 deg for crossflow Mach `mc` and crossflow
    /// Reynolds number per metre `reynolds_per_m` (rho V sin(a) / mu; None = subcritical).
    #[inline]
    pub fn pitch_damping_90(&self, st: &Stations, mc: f64, reynolds_per_m: Option<f64>) -> f64 {
        let sub = self.crossflow_drag_subcritical(mc);
        match reynolds_per_m {
            None => sub * st.pitch_w_sum,
            Some(re) => st
                .pitch_w
                .iter()
                .zip(self.station_coefficients(st, mc, re, false))
                .fold(0.0, |acc, (&w, (_, cd))| acc + w * cd),
        }
    }

    /// Slender-body C_mq about `x_m`, nose first (`nose_first`) or base first.
    pub fn pitch_damping_slender_body(&self, x_m: f64, nose_first: bool) -> f64 {
        if nose_first {
            -4.0 * (self.base_area / self.area) * math::powi((self.length - x_m) / self.d, 2)
        } else {
            0.0 // the trailing end is the nose tip, of zero area
        }
    }

    /// Newtonian C_mq about `x_m` at Mach `mach` with the gamma correction.
    pub fn pitch_damping_newtonian(&self, x_m: f64, mach: f64, nose_first: bool) -> f64 {
        self.pitch_damping_newtonian_cp(x_m, stagnation_pressure_coefficient(mach, GAMMA_AIR), nose_first)
    }

    /// [`Aerodynamics::pitch_damping_newtonian`] for the stagnation pressure coefficient `cp`.
    fn pitch_damping_newtonian_cp(&self, x_m: f64, cp: f64, nose_first: bool) -> f64 {
        let ad2 = self.area * self.d * self.d;
        if nose_first {
            let [i0, i1, i2] = self.newtonian_integrals;
            -4.0 * std::f64::consts::PI * cp / ad2 * (i0 - 2.0 * x_m * i1 + x_m * x_m * i2)
        } else {
            -cp * std::f64::consts::PI * math::powi(self.base_radius, 4) / ad2
        }
    }

    /// C_mq near alpha = 0 (alpha < 90 deg) or 180 deg: slender body below Mach 0.9,
    /// Newtonian above 1.1, blended between.
    pub fn pitch_damping_end(&self, alpha: f64, mach: f64, x_m: f64) -> f64 {
        let nose_first = alpha < std::f64::consts::FRAC_PI_2;
        let f = fade_out(mach, END_ESTIMATE_BLEND_MACH[0], END_ESTIMATE_BLEND_MACH[1]);
        let sb = if f > 0.0 {
            self.pitch_damping_slender_body(x_m, nose_first)
        } else {
            0.0
        };
        let nw = if f < 1.0 {
            self.pitch_damping_newtonian(x_m, mach, nose_first)
        } else {
            0.0
        };
        f * sb + (1.0 - f) * nw
    }

    /// [`Aerodynamics::pitch_damping_end`] nose first and base first at once:
    /// [C_mq,end(alpha < 90 deg), C_mq,end(alpha > 90 deg)], the same bits, with the blend
    /// and the stagnation pressure computed once.
    pub fn pitch_damping_ends(&self, mach: f64, x_m: f64) -> [f64; 2] {
        let f = fade_out(mach, END_ESTIMATE_BLEND_MACH[0], END_ESTIMATE_BLEND_MACH[1]);
        let cp = if f < 1.0 {
            stagnation_pressure_coefficient(mach, GAMMA_AIR)
        } else {
            0.0
        };
        [true, false].map(|nose_first| {
            let sb = if f > 0.0 {
                self.pitch_damping_slender_body(x_m, nose_first)
            } else {
                0.0
            };
            let nw = if f < 1.0 {
                self.pitch_damping_newtonian_cp(x_m, cp, nose_first)
            } else {
                0.0
            };
            f * sb + (1.0 - f) * nw
        })
    }

    /// The merged C_mq(alpha, M, Re) about the stations' c.g. (Fig. 8). Eq. (2) is
    /// evaluated at the alpha = 90 deg crossflow condition (M_c = M, Re_L = rho V d_L / mu).
    pub fn pitch_damping(&self, st: &Stations, alpha: f64, mach: f64, reynolds_per_m: Option<f64>) -> f64 {
        if let Some(c) = self.table.as_ref().and_then(|t| t.cmq(alpha, mach)) {
            return c; // the user's table (docs/model.md section 3a), held as given for the c.g.
        }
        self.pitch_damping_merge(alpha, mach, st.x_cg, self.pitch_damping_90(st, mach, reynolds_per_m))
    }

    /// Merge a given C_mq(90 deg) with the end estimates: sin^2 C_mq(90) + cos^2 C_mq,end.
    #[inline]
    pub fn pitch_damping_merge(&self, alpha: f64, mach: f64, x_cg: f64, c90: f64) -> f64 {
        let s = math::sin(alpha);
        let s2 = s * s;
        s2 * c90 + (1.0 - s2) * self.pitch_damping_end(alpha, mach, x_cg)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::VehicleConfig;
    use crate::geometry::SegmentConfig;
    use crate::vehicle::Vehicle;
    use std::f64::consts::PI;

    fn vehicle(segments: Vec<SegmentConfig>, x_cg: f64) -> Vehicle {
        let mut c = VehicleConfig::paper();
        c.geometry.segments = segments;
        c.cg.x_m = Some(x_cg);
        c.cg.dz_m = 0.0;
        Vehicle::new(c).unwrap()
    }

    #[test]
    fn eq2_plain_cylinder_closed_form() {
        // -C_d L^3 / (3 A d) for a cylinder of length L, c.g. at mid-length, constant C_d.
        let (l, d) = (4.0, 1.0);
        let v = vehicle(
            vec![
                SegmentConfig::Cone {
                    length_m: 1e-9,
                    diameter_m: d,
                },
                SegmentConfig::Cylinder { length_m: l },
            ],
            l / 2.0,
        );
        let st = Stations::new(&v.aero, v.x_cg_m);
        let mc = 0.3;
        let cd = v.aero.crossflow_drag_subcritical(mc);
        let got = v.aero.pitch_damping_90(&st, mc, None);
        let a = PI * d * d / 4.0;
        let want = -cd * math::powi(l, 3) / (3.0 * a * d);
        assert!((got - want).abs() < 1e-6 * want.abs(), "{got} vs {want}");
    }

    #[test]
    fn eq2_cone_cylinder_against_direct_integral() {
        // An independent fine midpoint sum of -4/(A d^2) int C_d (x_cg-x)^2 d_L dx.
        let v = Vehicle::paper();
        let st = Stations::new(&v.aero, v.x_cg_m);
        let cd = v.aero.crossflow_drag_subcritical(0.5);
        let n = 200_000;
        let h = v.body.length_m / n as f64;
        let mut s = 0.0;
        for k in 0..n {
            let x = (k as f64 + 0.5) * h;
            s += math::powi(v.x_cg_m - x, 2) * v.body.local_diameter(x) * h;
        }
        let want = -4.0 * cd * s / (v.area() * math::powi(v.d(), 2));
        let got = v.aero.pitch_damping_90(&st, 0.5, None);
        assert!((got - want).abs() < 1e-6 * want.abs(), "{got} vs {want}");
    }

    #[test]
    fn slender_body_closed_form() {
        let v = Vehicle::paper();
        let x_m = 2.0;
        let want = -4.0 * 1.0 * math::powi((3.6 - x_m) / 1.0_f64, 2); // S_b = A for the cone-cylinder
        assert!((v.aero.pitch_damping_slender_body(x_m, true) - want).abs() < 1e-12);
        assert_eq!(v.aero.pitch_damping_end(0.1, 0.5, x_m), want);
    }

    #[test]
    fn newtonian_sharp_cone_closed_form() {
        // docs/model.md section 12: reference S_b and L: C_mq = -Cp [sec^2 t - 8/3 h + 2 h^2 cos^2 t].
        let (len, dia) = (2.0_f64, 1.0_f64);
        let t = math::atan(dia / 2.0 / len);
        for h in [0.5, 0.6, 2.0 / 3.0] {
            let v = vehicle(
                vec![SegmentConfig::Cone {
                    length_m: len,
                    diameter_m: dia,
                }],
                h * len,
            );
            for m in [2.0, 5.0, 20.0] {
                let cp = stagnation_pressure_coefficient(m, 1.4);
                let want_sl = -cp
                    * (1.0 / math::powi(math::cos(t), 2) - 8.0 / 3.0 * h + 2.0 * h * h * math::powi(math::cos(t), 2));
                // convert to reference A = S_b, length d: C_mq,d = C_mq,L (L/d)^2
                let want = want_sl * math::powi(len / dia, 2);
                let got = v.aero.pitch_damping_newtonian(h * len, m, true);
                assert!((got - want).abs() < 1e-9 * want.abs(), "h {h} M {m}: {got} vs {want}");
            }
        }
    }

    #[test]
    fn both_ends_at_once_are_the_bits_of_each() {
        let v = Vehicle::paper();
        for m in [0.3, 0.95, 1.0, 1.05, 2.0, 6.0] {
            let [a, b] = v.aero.pitch_damping_ends(m, 2.01);
            assert_eq!(a.to_bits(), v.aero.pitch_damping_end(0.0, m, 2.01).to_bits());
            assert_eq!(b.to_bits(), v.aero.pitch_damping_end(PI, m, 2.01).to_bits());
        }
    }

    #[test]
    fn rayleigh_pitot_limits() {
        assert!((stagnation_pressure_coefficient(1e4, 1.4) - 1.839).abs() < 1e-3);
        // continuous at M = 1 (both branches give the sonic value)
        let a = stagnation_pressure_coefficient(1.0 - 1e-9, 1.4);
        let b = stagnation_pressure_coefficient(1.0 + 1e-9, 1.4);
        assert!((a - b).abs() < 1e-6);
        // incompressible limit 1
        assert!((stagnation_pressure_coefficient(0.01, 1.4) - 1.0).abs() < 1e-4);
    }

    #[test]
    fn merged_pitch_damping_is_negative_and_equals_eq2_at_90() {
        let v = Vehicle::paper();
        let st = Stations::new(&v.aero, v.x_cg_m);
        for m in [0.3, 0.8, 1.5, 5.0] {
            let c90 = v.aero.pitch_damping(&st, PI / 2.0, m, None);
            assert!((c90 - v.aero.pitch_damping_90(&st, m, None)).abs() < 1e-12);
            for deg in (5..=175).step_by(10) {
                let c = v.aero.pitch_damping(&st, (deg as f64).to_radians(), m, Some(1e6));
                assert!(c < 0.0, "C_mq({deg} deg, M {m}) = {c}");
            }
        }
    }
}
