//! Physical constants, SI units, with their sources (docs/model.md sections 2 and 4).

/// Standard gravity g0, m/s^2 (USSA-1976, NASA-TM-X-74335 Table 2).
pub const G0_M_S2: f64 = 9.80665;
/// Effective Earth radius r0 used by USSA-1976 for geopotential altitude, m.
pub const EARTH_RADIUS_M: f64 = 6_356_766.0;
/// Ratio of specific heats of air (USSA-1976).
pub const GAMMA_AIR: f64 = 1.4;
/// Pressure altitude of the parachute pressure switch: 15 kft = 4572 m (paper).
pub const DEPLOYMENT_ALTITUDE_M: f64 = 4572.0;
