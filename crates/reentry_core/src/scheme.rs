//! The numerical scheme of a run: where the attitude run's fixed RK4 steps fall and how
//! its sines and cosines are evaluated. Both schemes integrate by classical fixed-step
//! RK4 (no error control, no rejected step), and the trajectory the same way in both.
//!
//! - [`Scheme::Scheduled`] (the default, docs/convergence.md): the attitude step is
//!   `dt_s` except in the near-vacuum entry, where it is [`ENTRY_STEP_MULTIPLIER`] times
//!   longer until the dynamic pressure first reaches [`ENTRY_PHASE_QBAR_FRACTION`] of its
//!   peak (a piecewise-constant schedule decided per sample from its trajectory alone);
//!   sin and cos by the core's own inlined kernel ([`crate::trig`]);
//!   the timeline's station sums by diameter group; the trajectory's atmosphere from its
//!   tabulation ([`crate::atmosphere::us76_tabulated`]); the tables of a Runge-Kutta stage
//!   and of a trajectory step on uniform grids ([`Lookup::Uniform`]); the flight condition
//!   between trajectory nodes by the cubic through four nodes ([`Interpolation::Cubic`]).
//! - [`Scheme::Legacy`]: the uniform-step scheme of reentry-mc 0.1.0, with this version's
//!   elementary functions: one attitude step `dt_s` from entry to deployment, `libm`'s sin
//!   and cos (called), the per-station sums, the closed-form atmosphere, the source tables,
//!   linear interpolation between nodes. A run with it and the steps of a 0.1.0 results file
//!   reproduces that file's rows within the tolerance of `tests/test_reference_rows.py`
//!   (0.1.0 called the C library's functions, whose last bits depend on the CPU).
//!
//! Both give the same bits on every x86-64 machine ([`crate::math`]).

use crate::atmosphere::Evaluation;
use crate::error::{CoreError, Result};
use crate::tables::{Interpolation, Lookup};
use crate::trig::Trig;

/// The numerical scheme of a run (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Scheme {
    /// The step schedule of docs/convergence.md (the default).
    #[default]
    Scheduled,
    /// The scheme of reentry-mc 0.1.0 (uniform steps).
    Legacy,
}

impl Scheme {
    /// All schemes, the default first.
    pub const ALL: [Scheme; 2] = [Scheme::Scheduled, Scheme::Legacy];

    /// The scheme's name, as the binding, the CLI and a results file's metadata write it.
    pub fn name(&self) -> &'static str {
        match self {
            Scheme::Scheduled => "scheduled",
            Scheme::Legacy => "legacy",
        }
    }

    /// How the trajectory evaluates the atmosphere: the closed form (legacy) or its
    /// tabulation below 86 km (within 3e-10 of it, a few times cheaper).
    pub fn atmosphere(&self) -> Evaluation {
        match self {
            Scheme::Scheduled => Evaluation::Tabulated,
            Scheme::Legacy => Evaluation::ClosedForm,
        }
    }

    /// How the hot loops look up the vehicle's tables: the source tables (legacy) or their
    /// uniform grids with the stage constants precomputed ([`Lookup`]).
    pub fn lookup(&self) -> Lookup {
        match self {
            Scheme::Scheduled => Lookup::Uniform,
            Scheme::Legacy => Lookup::Source,
        }
    }

    /// How a Runge-Kutta stage interpolates the flight condition and the timeline between
    /// trajectory nodes: linearly (legacy) or by the cubic through four nodes, which lets the
    /// trajectory's nodes lie further apart at the same accuracy (docs/convergence.md).
    pub fn interpolation(&self) -> Interpolation {
        match self {
            Scheme::Scheduled => Interpolation::Cubic,
            Scheme::Legacy => Interpolation::Linear,
        }
    }

    /// How sin and cos are evaluated: `libm`'s, called (legacy), or the core's inlined kernel.
    pub fn trig(&self) -> Trig {
        match self {
            Scheme::Scheduled => Trig::Kernel,
            Scheme::Legacy => Trig::Libm,
        }
    }

    /// The scheme called `name`, or an error listing the names.
    pub fn from_name(name: &str) -> Result<Scheme> {
        Scheme::ALL.into_iter().find(|s| s.name() == name).ok_or_else(|| {
            CoreError::invalid(
                "scheme",
                format!("{name:?}"),
                Scheme::ALL
                    .iter()
                    .map(|s| format!("{:?}", s.name()))
                    .collect::<Vec<_>>()
                    .join(" or "),
            )
        })
    }
}

pub use crate::limits::{ENTRY_PHASE_QBAR_FRACTION, ENTRY_STEP_MULTIPLIER};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_bad_names_say_the_choices() {
        for s in Scheme::ALL {
            assert_eq!(Scheme::from_name(s.name()).unwrap(), s);
        }
        assert_eq!(Scheme::default(), Scheme::Scheduled);
        assert_eq!(
            Scheme::from_name("fast").unwrap_err().to_string(),
            "invalid scheme: \"fast\" (allowed: \"scheduled\" or \"legacy\")"
        );
    }
}
