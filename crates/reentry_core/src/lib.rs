//! # reentry_core
//!
//! The numerical core of reentry-mc: re-entry attitude dynamics of a
//! cone-cylinder payload after "Payload Vehicle Aerodynamic Re-Entry Analysis",
//! as docs/model.md sections 1-12 state it (every equation, numbered as in the paper,
//! with the corrections to the printed text and the sources of the data tables).
//!
//! The modules form one-way layers; each uses only those above it in this list:
//!
//! - [`constants`], [`limits`] (every default and allowed range, the dispersion
//!   parameters), [`error`], [`columns`] (name -> field tables), [`rk4`] (fixed-step RK4),
//!   [`scheme`] (the numerical scheme: where the RK4 steps fall), [`math`] (every
//!   elementary function, the same bits on every CPU), [`trig`] (sin and cos of the states),
//!   [`sampling`] (the dispersions' inverse CDFs);
//! - [`geometry`]: bodies of revolution made of segments; [`config`]: the vehicle file
//!   schema and its parsers; [`tables`]: data tables and the built-in ones;
//!   [`atmosphere`]: U.S. Standard Atmosphere 1976, -5 to 150 km;
//! - [`aero`]: static coefficients, pitch damping (Eq. 2), yaw moment (Eq. 3),
//!   rolling moment (Eq. 4-5), all moments (Eq. 11), from a body and its aero configuration;
//! - [`vehicle`]: the validated vehicle (mass properties, c.g., tables, entry state);
//! - [`trajectory`]: point-mass re-entry (Fig. 2);
//! - [`dynamics`]: the seven attitude equations (Eq. 6-11) from the per-node timeline of
//!   the moments, the run and its summary observer;
//! - [`wind`]: wind profiles (the 6-DOF model's environment);
//! - `dynamics::six_dof`: the coupled quaternion 6-DOF model that checks the 7-state one
//!   (`docs/six_dof.md`);
//! - [`shared_trajectories`]: trajectories that several samples of a batch fly, integrated once;
//! - [`batch`]: the samples, their validation, and the rayon-parallel Monte Carlo runner;
//! - [`schema`]: the vehicle file's schema as data (keys, units, defaults, allowed
//!   ranges, segment kinds, tables), which `docs/vehicle_file.md` is generated from.
//!
//! SI units and radians inside; degrees only at the edges (configuration files and the
//! dispersion parameters' user units).

pub mod aero;
pub mod atmosphere;
pub mod batch;
pub mod columns;
pub mod config;
pub mod constants;
pub mod csv_text;
pub mod deployment;
pub mod dynamics;
pub mod error;
pub mod geometry;
pub mod limits;
pub mod math;
pub mod rk4;
pub mod sampling;
pub mod schema;
pub mod scheme;
pub mod shared_trajectories;
pub mod tables;
pub mod trajectory;
pub mod trajectory_file;
pub mod trajectory_resample;
pub mod trig;
pub mod vehicle;
pub mod wind;

/// The build's identity (from `build.rs`), recorded in a results file's metadata.
pub mod build {
    /// The target triple the core was compiled for, e.g. `x86_64-unknown-linux-gnu`.
    pub const TARGET: &str = env!("REENTRY_BUILD_TARGET");
    /// The compiler's `rustc --version`.
    pub const RUSTC: &str = env!("REENTRY_BUILD_RUSTC");
}

pub use config::VehicleConfig;
pub use error::{CoreError, Result};
pub use vehicle::Vehicle;
