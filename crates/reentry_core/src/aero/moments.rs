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
}
