//! Rolling moment, Eq. (4)-(5) (docs/model.md section 6, Eq. 4-5).
//!
//! C_l = (C_l,cg + C_l,fairing(phi_b) + C_l,device(phi_b)) sin^2(a)                    (4)
//! C_l,cg = C_N(90 deg) sqrt(dy^2 + dz^2) sin(xi) / d,  xi = atan2(dy, dz) - phi_b       (5)
//!
//! sin(xi) is expanded as (dy cos(phi_b) - dz sin(phi_b)) / sqrt(dy^2 + dz^2), so no
//! atan2 is needed. Both the c.g. term and the fairing act like a pendulum: stable
//! equilibrium with the heavy side / the fairing trailing. The device table is an
//! increment present only when `roll_device` is set. Roll damping C_lp enters Eq. (11a).

use super::Aerodynamics;
use crate::math;
use crate::tables::Lookup;

impl Aerodynamics {
    /// Eq. (4)-(5): C_l at angle of attack `alpha` and body roll angle `phib` (rad),
    /// for the normal force at 90 deg `cn90` (see [`Aerodynamics::normal_force_90`]) and
    /// c.g. offsets `cg_dy_m`, `cg_dz_m` (m) in body axes.
    #[inline]
    pub fn roll_moment(&self, alpha: f64, phib: f64, cn90: f64, cg_dy_m: f64, cg_dz_m: f64) -> f64 {
        let s = math::sin(alpha);
        self.roll_moment_s2(s * s, phib, cn90, cg_dy_m, cg_dz_m)
    }

    /// [`Aerodynamics::roll_moment`] from sin^2(a).
    #[inline]
    pub fn roll_moment_s2(&self, sin2_a: f64, phib: f64, cn90: f64, cg_dy_m: f64, cg_dz_m: f64) -> f64 {
        let (sp, cp) = math::sin_cos(phib);
        self.roll_moment_sc(sin2_a, phib, sp, cp, cn90, cg_dy_m, cg_dz_m)
    }

    /// [`Aerodynamics::roll_moment`] from sin^2(a), phi_b (for the tables) and its sine and
    /// cosine (for the c.g. term), as the integrator computes them.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn roll_moment_sc(
        &self,
        sin2_a: f64,
        phib: f64,
        sin_phib: f64,
        cos_phib: f64,
        cn90: f64,
        cg_dy_m: f64,
        cg_dz_m: f64,
    ) -> f64 {
        let (sp, cp) = (sin_phib, cos_phib);
        let ccg = cn90 * (cg_dy_m * cp - cg_dz_m * sp) / self.d;
        let mut c = ccg + self.fairing.eval(phib);
        if let Some(dev) = &self.roll_device {
            c += dev.eval(phib);
        }
        c * sin2_a
    }

    /// [`Aerodynamics::roll_moment_sc`] with the fairing and roll-device tables looked up as
    /// `lookup` says ([`Lookup::Uniform`]: their sum on one uniform grid by a direct index,
    /// equal to the source tables' sum to rounding for the built-in tables).
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn roll_moment_sc_with(
        &self,
        lookup: Lookup,
        sin2_a: f64,
        phib: f64,
        sin_phib: f64,
        cos_phib: f64,
        cn90: f64,
        cg_dy_m: f64,
        cg_dz_m: f64,
    ) -> f64 {
        match lookup {
            Lookup::Source => self.roll_moment_sc(sin2_a, phib, sin_phib, cos_phib, cn90, cg_dy_m, cg_dz_m),
            Lookup::Uniform => {
                (cn90 * (cg_dy_m * cos_phib - cg_dz_m * sin_phib) / self.d + self.roll_fast.eval(phib)) * sin2_a
            }
        }
    }

    /// The fairing's C_l(phi_b) of the table (at 90 deg).
    pub fn fairing_roll_moment(&self, phib: f64) -> f64 {
        self.fairing.eval(phib)
    }

    /// The roll device's C_l(phi_b) increment (0 when not installed).
    pub fn device_roll_moment(&self, phib: f64) -> f64 {
        self.roll_device.as_ref().map_or(0.0, |d| d.eval(phib))
    }
}

#[cfg(test)]
mod tests {
    use crate::config::VehicleConfig;
    use crate::math;
    use crate::tables::Lookup;
    use crate::vehicle::Vehicle;
    use std::f64::consts::{PI, TAU};

    #[test]
    fn roll_moment_on_the_uniform_grid_equals_the_source_tables_to_rounding() {
        // with and without the roll device, roll angles of tens of radians either way, a c.g. offset
        for device in [false, true] {
            let mut cfg = VehicleConfig::paper();
            cfg.aero.roll_device = device;
            let v = Vehicle::new(cfg).unwrap();
            let a = &v.aero;
            for j in 0..2000 {
                let phib = -70.0 + 140.0 * j as f64 / 1999.0;
                let (sp, cp) = math::sin_cos(phib);
                let args = (0.8, phib, sp, cp, 1.3, 0.002, -0.003);
                let s = a.roll_moment_sc_with(Lookup::Source, args.0, args.1, args.2, args.3, args.4, args.5, args.6);
                let u = a.roll_moment_sc_with(Lookup::Uniform, args.0, args.1, args.2, args.3, args.4, args.5, args.6);
                assert_eq!(
                    s,
                    a.roll_moment_sc(args.0, args.1, args.2, args.3, args.4, args.5, args.6)
                );
                assert!(
                    (s - u).abs() <= 1e-13 * s.abs().max(1e-3),
                    "device {device}, phi_b {phib}: {s} vs {u}"
                );
            }
        }
    }

    #[test]
    fn periodic_in_roll_angle() {
        let mut c = VehicleConfig::paper();
        c.aero.roll_device = true;
        let v = Vehicle::new(c).unwrap();
        for k in 0..50 {
            let phi = -7.0 + 0.3 * k as f64;
            let a = v.aero.roll_moment(1.3, phi, 2.5, 0.002, 0.003);
            let b = v.aero.roll_moment(1.3, phi + TAU, 2.5, 0.002, 0.003);
            let c = v.aero.roll_moment(1.3, phi - 2.0 * TAU, 2.5, 0.002, 0.003);
            assert!((a - b).abs() < 1e-12 && (a - c).abs() < 1e-12);
        }
    }

    #[test]
    fn eq5_against_the_printed_form() {
        // Without fairing/device: C_l = C_N90 r sin(atan2(dy,dz) - phi_b)/d * sin^2 a.
        let mut c = VehicleConfig::paper();
        c.aero.fairing_table = crate::config::TableSource::inline(vec![0.0, 180.0], vec![0.0, 0.0]);
        let v = Vehicle::new(c).unwrap();
        let (dy, dz, cn): (f64, f64, f64) = (0.003, -0.002, 3.0);
        for k in 0..24 {
            let phi = k as f64 * 0.3;
            let a: f64 = 1.2;
            let want = cn * (dy * dy + dz * dz).sqrt() * math::sin(math::atan2(dy, dz) - phi) / v.d()
                * math::powi(math::sin(a), 2);
            assert!((v.aero.roll_moment(a, phi, cn, dy, dz) - want).abs() < 1e-15);
        }
        // stable equilibrium at xi = 0: C_l = 0 and dC_l/dphi_b < 0
        let eq = math::atan2(dy, dz);
        assert!(v.aero.roll_moment(PI / 2.0, eq, cn, dy, dz).abs() < 1e-15);
        assert!(v.aero.roll_moment(PI / 2.0, eq + 1e-3, cn, dy, dz) < 0.0);
    }

    #[test]
    fn sin_squared_scaling_and_fairing_restores() {
        let v = Vehicle::paper();
        let full = v.aero.roll_moment(PI / 2.0, 0.4, 3.0, 0.0, 0.0036);
        let half = v.aero.roll_moment(PI / 4.0, 0.4, 3.0, 0.0, 0.0036);
        assert!((half - 0.5 * full).abs() < 1e-15);
        assert!(v.aero.fairing_roll_moment(0.3) < 0.0 && v.aero.fairing_roll_moment(-0.3) > 0.0);
        assert_eq!(v.aero.device_roll_moment(0.3), 0.0);
    }
}
