//! Errors of the core, one variant per failure family.
//!
//! The binding layer maps each variant to its own Python exception
//! (`InvalidParameter` -> `ValueError`), so a message must name the field and
//! the allowed range in words a user can act on.

use thiserror::Error;

/// Every error the core can return. No function of the core panics on user
/// input: bad values come back as one of these.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum CoreError {
    /// A parameter is outside its allowed range, NaN, or inconsistent.
    #[error("invalid {field}: {value} (allowed: {allowed})")]
    InvalidParameter {
        /// Dotted path of the offending field, e.g. `mass.ix_kg_m2`.
        field: String,
        /// The value that was given, formatted.
        value: String,
        /// The allowed range or rule, in words.
        allowed: String,
    },
    /// A configuration document (TOML/JSON) could not be parsed.
    #[error("could not read {what}: {message}")]
    Parse {
        /// What was being read.
        what: String,
        /// The parser's message.
        message: String,
    },
    /// A data table is malformed (unsorted abscissae, too few points, NaN).
    #[error("bad table {table}: {message}")]
    Table {
        /// Table name.
        table: String,
        /// What is wrong with it.
        message: String,
    },
}

impl CoreError {
    /// Shorthand for [`CoreError::InvalidParameter`].
    pub fn invalid(field: impl Into<String>, value: impl std::fmt::Display, allowed: impl Into<String>) -> Self {
        CoreError::InvalidParameter { field: field.into(), value: value.to_string(), allowed: allowed.into() }
    }
}

/// Result alias of the core.
pub type Result<T> = std::result::Result<T, CoreError>;

/// Check that `value` is finite and within `[lo, hi]`, else an
/// [`CoreError::InvalidParameter`] naming `field`.
pub fn check_range(field: &str, value: f64, lo: f64, hi: f64) -> Result<f64> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(value)
    } else {
        Err(CoreError::invalid(field, value, format!("a finite number in [{lo}, {hi}]")))
    }
}

/// Check that `value` is finite and strictly positive.
pub fn check_positive(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(CoreError::invalid(field, value, "a finite number > 0"))
    }
}

/// Check that `value` is finite.
pub fn check_finite(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(CoreError::invalid(field, value, "a finite number"))
    }
}
