//! # reentry_core
//!
//! The numerical core of reentry-mc: re-entry attitude dynamics of a
//! cone-cylinder payload after "Payload Vehicle Aerodynamic Re-Entry Analysis"
//! (restated in `shared/design/MODEL.md`).
//!
//! - [`atmosphere`]: U.S. Standard Atmosphere 1976, 0-120 km;
//! - [`geometry`]: bodies of revolution made of segments;
//! - [`vehicle`]: mass properties, c.g., tables, entry state (validated);
//! - [`aero`]: static coefficients, pitch damping (Eq. 2), yaw moment (Eq. 3),
//!   rolling moment (Eq. 4-5), all moments (Eq. 11);
//! - [`trajectory`]: point-mass re-entry (Fig. 2);
//! - [`dynamics`]: the seven attitude equations (Eq. 6-11) and the fixed-step RK4 ([`rk4`]);
//! - [`batch`]: the rayon-parallel Monte Carlo runner.
//!
//! SI units and radians inside; degrees only at the edges (configuration files).

pub mod aero;
pub mod atmosphere;
pub mod batch;
pub mod constants;
pub mod dynamics;
pub mod error;
pub mod geometry;
pub mod rk4;
pub mod tables;
pub mod trajectory;
pub mod vehicle;

pub use error::{CoreError, Result};
pub use vehicle::{Vehicle, VehicleConfig};
