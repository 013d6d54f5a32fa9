//! All three aerodynamic moments of Eq. (11) for one state:
//!
//! L = qbar A d [C_l + C_lp p d/(2V)]                                  (11a)
//! M = qbar A d [C_m(a about x_cg) + C_mq(a) q d/(2V)]                 (11b)
//! N = qbar A d [C_n + C_nr r d/(2V)]                                  (11c)
//!
//! As printed in the paper, M acts about the aeroballistic y axis and N about z
//! whatever the Euler roll phi (docs/model.md section 7, Eq. 11).
//!
//! [`eq11`] is the one assembly of Eq. (11): [`MomentModel::moments`] (the direct path,
//! coefficients from the tables at one flight condition) and the integrator's path
//! (`dynamics::timeline`, coefficients from the precomputed timeline) both call it. It
//! does not allocate.

use super::stations::Stations;
use super::{Aerodynamics, FlightCondition};
use crate::columns::Column;

/// Per-sample aerodynamic parameters (the dispersed ones).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleAero {
    /// c.g. offset along body y, m (vehicle file `cg.dy_m`).
    pub cg_dy_m: f64,
    /// c.g. offset along body z, m (vehicle file `cg.dz_m`).
    pub cg_dz_m: f64,
    /// Roll damping C_lp.
    pub clp: f64,
    /// Yaw damping C_nr.
    pub cnr: f64,
    /// Separation side s: +1, -1 or 0.
    pub separation_side: f64,
    /// Scale on the side-force coefficient C_s.
    pub cs_scale: f64,
}

impl SampleAero {
    /// The name -> field table of the parameters, in order.
    pub const COLUMNS: [Column<SampleAero>; 6] = [
        Column {
            name: "cg_dy_m",
            get: |s| s.cg_dy_m,
            set: |s, x| s.cg_dy_m = x,
        },
        Column {
            name: "cg_dz_m",
            get: |s| s.cg_dz_m,
            set: |s, x| s.cg_dz_m = x,
        },
        Column {
            name: "clp",
            get: |s| s.clp,
            set: |s, x| s.clp = x,
        },
        Column {
            name: "cnr",
            get: |s| s.cnr,
            set: |s, x| s.cnr = x,
        },
        Column {
            name: "separation_side",
            get: |s| s.separation_side,
            set: |s, x| s.separation_side = x,
        },
        Column {
            name: "cs_scale",
            get: |s| s.cs_scale,
            set: |s, x| s.cs_scale = x,
        },
    ];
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

/// The coefficients Eq. (11) assembles: static C_l, C_m, C_n and the damping derivatives
/// C_lp, C_mq, C_nr (per unit nondimensional rate p d/(2V), q d/(2V), r d/(2V)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coefficients {
    /// Rolling moment coefficient C_l (Eq. 4-5).
    pub cl: f64,
    /// Pitching moment coefficient C_m about x_cg.
    pub cm: f64,
    /// Yawing moment coefficient C_n (Eq. 3).
    pub cn: f64,
    /// Roll damping C_lp.
    pub clp: f64,
    /// Pitch damping C_mq (Eq. 2 merged).
    pub cmq: f64,
    /// Yaw damping C_nr.
    pub cnr: f64,
}

/// Eq. (11): the moments at dynamic pressure `qbar_pa` and speed `speed_m_s` with body rates
/// `rates` = [p, q, r] (rad/s), on the reference area `area` (m^2) and length `d` (m). The
/// coefficients are computed by `coefficients` only when the flow is not at rest: for
/// qbar A d = 0 or V <= 0 the moments are zero (and nothing divides by V).
#[inline(always)]
pub fn eq11(
    area: f64,
    d: f64,
    qbar_pa: f64,
    speed_m_s: f64,
    rates: [f64; 3],
    coefficients: impl FnOnce() -> Coefficients,
) -> Moments {
    let qad = qbar_pa * area * d;
    if qad == 0.0 || speed_m_s <= 0.0 {
        return [0.0; 3];
    }
    let c = coefficients();
    let k = d / (2.0 * speed_m_s);
    let [p, q, r] = rates;
    [
        qad * (c.cl + c.clp * p * k),
        qad * (c.cm + c.cmq * q * k),
        qad * (c.cn + c.cnr * r * k),
    ]
}

impl<'a> MomentModel<'a> {
    /// Build for a c.g. at `x_cg` (m from the nose).
    pub fn new(aero: &'a Aerodynamics, x_cg: f64, params: SampleAero) -> Self {
        MomentModel {
            aero,
            stations: Stations::new(aero, x_cg),
            params,
        }
    }

    /// Eq. (11) at angle of attack `alpha`, rates p, q, r (rad/s), body roll angle `phib`,
    /// every coefficient from the tables at the flight condition `c` (the direct path).
    #[inline]
    pub fn moments(&self, c: &FlightCondition, alpha: f64, p: f64, q: f64, r: f64, phib: f64) -> Moments {
        let a = self.aero;
        let sp = &self.params;
        eq11(a.area, a.d, c.qbar_pa, c.speed_m_s, [p, q, r], || {
            let re = Some(c.reynolds_per_m);
            let cn90 = a.normal_force_90(c.mach, re);
            Coefficients {
                cl: a.roll_moment(alpha, phib, cn90, sp.cg_dy_m, sp.cg_dz_m),
                cm: a.pitching_moment(alpha, c.mach, re, self.stations.x_cg),
                cn: a.yaw_moment(
                    &self.stations,
                    alpha,
                    c.mach,
                    c.reynolds_per_m,
                    c.speed_m_s,
                    r,
                    sp.separation_side,
                    sp.cs_scale,
                ),
                clp: sp.clp,
                cmq: a.pitch_damping(&self.stations, alpha, c.mach, re),
                cnr: sp.cnr,
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vehicle::Vehicle;

    #[test]
    fn moments_assemble_eq11() {
        let v = Vehicle::paper();
        let p = SampleAero {
            cg_dy_m: 0.0,
            cg_dz_m: 0.0036,
            clp: -10.0,
            cnr: -2.0,
            separation_side: 1.0,
            cs_scale: 1.0,
        };
        let m = MomentModel::new(&v.aero, v.x_cg_m, p);
        let c = FlightCondition {
            speed_m_s: 200.0,
            qbar_pa: 20_000.0,
            mach: 0.6,
            reynolds_per_m: 3e6,
        };
        let (alpha, pr, q, r, phib) = (1.4, 0.5, 0.2, 0.3, 0.7);
        let got = m.moments(&c, alpha, pr, q, r, phib);
        let a = &v.aero;
        let qad = c.qbar_pa * a.area * a.d;
        let k = a.d / (2.0 * c.speed_m_s);
        let cn90 = a.normal_force_90(c.mach, Some(c.reynolds_per_m));
        let l = qad * (a.roll_moment(alpha, phib, cn90, 0.0, 0.0036) - 10.0 * pr * k);
        let mm = qad
            * (a.pitching_moment(alpha, c.mach, Some(c.reynolds_per_m), v.x_cg_m)
                + a.pitch_damping(&m.stations, alpha, c.mach, Some(c.reynolds_per_m)) * q * k);
        let n =
            qad * (a.yaw_moment(&m.stations, alpha, c.mach, c.reynolds_per_m, c.speed_m_s, r, 1.0, 1.0) - 2.0 * r * k);
        assert_eq!(got, [l, mm, n]);
        assert_eq!(m.moments(&FlightCondition::default(), alpha, pr, q, r, phib), [0.0; 3]);
    }

    #[test]
    fn column_names_are_the_field_names() {
        let mut s = SampleAero {
            cg_dy_m: 0.0,
            cg_dz_m: 0.0,
            clp: 0.0,
            cnr: 0.0,
            separation_side: 0.0,
            cs_scale: 0.0,
        };
        for (k, c) in SampleAero::COLUMNS.iter().enumerate() {
            (c.set)(&mut s, k as f64 + 1.0);
        }
        assert_eq!(
            s,
            SampleAero {
                cg_dy_m: 1.0,
                cg_dz_m: 2.0,
                clp: 3.0,
                cnr: 4.0,
                separation_side: 5.0,
                cs_scale: 6.0
            }
        );
        assert!(SampleAero::COLUMNS
            .iter()
            .enumerate()
            .all(|(k, c)| (c.get)(&s) == k as f64 + 1.0));
    }
}
