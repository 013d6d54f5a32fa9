//! Errors of the core, one variant per failure family.
//!
//! The binding layer maps each variant to its own Python exception
//! (`InvalidParameter` -> `InvalidParameterError`, `Parse` -> `ConfigError`,
//! `Table` -> `TableError`, all `ValueError`s), so a message must name the field
//! (or the configuration key) and the allowed range in words a user can act on.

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
    /// A configuration document (TOML/JSON) could not be parsed: bad syntax, a value of
    /// the wrong type, a missing or unknown key.
    #[error("could not read {what}: {}", parse_detail(.key.as_deref(), *.line, .reason))]
    Parse {
        /// What was being read, e.g. `vehicle TOML`.
        what: String,
        /// Dotted path of the offending key as the user wrote it, e.g. `mass.mass_kg`
        /// or `geometry.segments[1].length_m` (None when the error is not at a key).
        key: Option<String>,
        /// 1-based line in the document (None when unknown, e.g. for JSON built by the
        /// Python layer, whose positions mean nothing to the user).
        line: Option<usize>,
        /// The parser's message, without the location.
        reason: String,
    },
    /// A data table is malformed (unsorted abscissae, too few points, NaN).
    #[error("bad table {table}: {reason}")]
    Table {
        /// Table name.
        table: String,
        /// What is wrong with it.
        reason: String,
    },
}

impl CoreError {
    /// Shorthand for [`CoreError::InvalidParameter`].
    pub fn invalid(field: impl Into<String>, value: impl std::fmt::Display, allowed: impl Into<String>) -> Self {
        CoreError::InvalidParameter {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

/// `key: reason at line N`, each part only when known.
fn parse_detail(key: Option<&str>, line: Option<usize>, reason: &str) -> String {
    let mut s = match key {
        Some(k) => format!("{k}: {reason}"),
        None => reason.to_string(),
    };
    if let Some(l) = line {
        s.push_str(&format!(" at line {l}"));
    }
    s
}

/// Result alias of the core.
pub type Result<T> = std::result::Result<T, CoreError>;

/// Check that `value` is finite and within `[lo, hi]`, else an
/// [`CoreError::InvalidParameter`] naming `field`.
pub fn check_range(field: &str, value: f64, lo: f64, hi: f64) -> Result<f64> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(value)
    } else {
        Err(CoreError::invalid(
            field,
            value,
            format!("a finite number in [{lo}, {hi}]"),
        ))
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

/// Check that named columns have one length; returns it (0 for no column), else an
/// [`CoreError::InvalidParameter`] naming the first column whose length differs from
/// the first one's.
pub fn check_same_length(columns: &[(&str, usize)]) -> Result<usize> {
    let Some(&(first, n)) = columns.first() else {
        return Ok(0);
    };
    match columns.iter().find(|(_, len)| *len != n) {
        None => Ok(n),
        Some((name, len)) => Err(CoreError::invalid(
            *name,
            format!("length {len}"),
            format!("the length {n} of {first}"),
        )),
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
