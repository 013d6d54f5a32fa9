//! Named columns: the name -> field tables through which the batch's inputs and
//! outputs (and the moment model's sample parameters) are read and written by name,
//! so that no layer above the core depends on a field's position.
//!
//! A table is a `const` slice of [`Column`]s (input: get and set) or [`OutputColumn`]s
//! (output: get). [`rows_from_columns`] and [`record_from_pairs`] build values from
//! name-keyed data, refusing a missing, unknown or repeated name and columns of
//! different lengths, each error naming the column.

use crate::error::{check_same_length, CoreError, Result};

/// One named input field of `T`, a float.
#[derive(Debug)]
pub struct Column<T> {
    /// Name, with its unit (`cg_dx_m`, `theta0_rad`, ...).
    pub name: &'static str,
    /// Read the field.
    pub get: fn(&T) -> f64,
    /// Write the field.
    pub set: fn(&mut T, f64),
}

/// One named output field of `T`, as a float.
#[derive(Debug)]
pub struct OutputColumn<T> {
    /// Name, with its unit (`t_end_s`, `p_deploy_rad_s`, ...).
    pub name: &'static str,
    /// Read the field.
    pub get: fn(&T) -> f64,
}

/// The names of a table, comma-separated.
fn list<T>(table: &[Column<T>]) -> String {
    table.iter().map(|c| c.name).collect::<Vec<_>>().join(", ")
}

/// For each column of `table`, the index of its name in `given`; errors name a missing,
/// unknown or repeated name.
fn positions<T>(table: &[Column<T>], given: &[&str]) -> Result<Vec<usize>> {
    for (k, name) in given.iter().enumerate() {
        if !table.iter().any(|c| c.name == *name) {
            return Err(CoreError::invalid(
                *name,
                "an unknown column",
                format!("only the columns {}", list(table)),
            ));
        }
        if given[..k].contains(name) {
            return Err(CoreError::invalid(*name, "a repeated column", "each column once"));
        }
    }
    table
        .iter()
        .map(|c| {
            given.iter().position(|g| *g == c.name).ok_or_else(|| {
                CoreError::invalid(c.name, "missing", format!("every one of the columns {}", list(table)))
            })
        })
        .collect()
}

/// Rows of `T` from name-keyed columns of equal length: row i is `base` with every
/// column's i-th value set. Every column of `table` must be given, once, and no other.
pub fn rows_from_columns<T: Copy>(table: &[Column<T>], base: T, columns: &[(&str, &[f64])]) -> Result<Vec<T>> {
    let names: Vec<&str> = columns.iter().map(|c| c.0).collect();
    let pos = positions(table, &names)?;
    let lengths: Vec<(&str, usize)> = pos.iter().map(|&k| (columns[k].0, columns[k].1.len())).collect();
    let n = check_same_length(&lengths)?;
    Ok((0..n)
        .map(|i| {
            let mut row = base;
            for (c, &k) in table.iter().zip(&pos) {
                (c.set)(&mut row, columns[k].1[i]);
            }
            row
        })
        .collect())
}

/// One `T` from name-keyed values: `base` with every field of `table` set. Every name
/// of `table` must be given, once, and no other.
pub fn record_from_pairs<T: Copy>(table: &[Column<T>], base: T, pairs: &[(&str, f64)]) -> Result<T> {
    let names: Vec<&str> = pairs.iter().map(|c| c.0).collect();
    let pos = positions(table, &names)?;
    let mut out = base;
    for (c, &k) in table.iter().zip(&pos) {
        (c.set)(&mut out, pairs[k].1);
    }
    Ok(out)
}

/// The fields of `value` as (name, value) pairs, in table order.
pub fn to_pairs<T>(table: &[Column<T>], value: &T) -> Vec<(&'static str, f64)> {
    table.iter().map(|c| (c.name, (c.get)(value))).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Clone, Copy, PartialEq, Default)]
    struct P {
        a: f64,
        b: f64,
    }
    const T: [Column<P>; 2] = [
        Column {
            name: "a_m",
            get: |p| p.a,
            set: |p, x| p.a = x,
        },
        Column {
            name: "b_s",
            get: |p| p.b,
            set: |p, x| p.b = x,
        },
    ];

    #[test]
    fn rows_by_name_in_any_order() {
        let rows = rows_from_columns(&T, P::default(), &[("b_s", &[1.0, 2.0]), ("a_m", &[3.0, 4.0])]).unwrap();
        assert_eq!(rows, vec![P { a: 3.0, b: 1.0 }, P { a: 4.0, b: 2.0 }]);
        assert_eq!(
            record_from_pairs(&T, P::default(), &[("a_m", 1.0), ("b_s", 2.0)]).unwrap(),
            P { a: 1.0, b: 2.0 }
        );
        assert_eq!(to_pairs(&T, &P { a: 1.0, b: 2.0 }), vec![("a_m", 1.0), ("b_s", 2.0)]);
    }

    #[test]
    fn missing_unknown_repeated_and_ragged_columns_are_named() {
        let e = |r: Result<Vec<P>>| r.unwrap_err().to_string();
        assert!(e(rows_from_columns(&T, P::default(), &[("a_m", &[1.0])])).starts_with("invalid b_s: missing"));
        assert!(e(rows_from_columns(
            &T,
            P::default(),
            &[("a_m", &[1.0]), ("b_s", &[1.0]), ("c", &[1.0])]
        ))
        .starts_with("invalid c: an unknown column"));
        assert!(
            e(rows_from_columns(&T, P::default(), &[("a_m", &[1.0]), ("a_m", &[1.0])]))
                .starts_with("invalid a_m: a repeated column")
        );
        assert_eq!(
            e(rows_from_columns(
                &T,
                P::default(),
                &[("a_m", &[1.0, 2.0]), ("b_s", &[1.0])]
            )),
            "invalid b_s: length 1 (allowed: the length 2 of a_m)"
        );
    }
}
