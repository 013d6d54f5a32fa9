//! A trajectory from a file (`[trajectory] file = "traj.csv"`; docs/model.md section 2b):
//! the strict reader of its CSV and the checks of its rows. The resampling onto the
//! uniform time grid of a `Trajectory` (module `trajectory`) is in module
//! `trajectory_resample`.
//!
//! The file: `#` comment lines and blank lines are skipped, the first other line names
//! the columns, every following line is a row with as many fields as the header. Required
//! columns `t_s, altitude_m, speed_m_s, flight_path_deg`; optional `density_kg_m3,
//! pressure_pa, temperature_k, viscosity_pa_s, speed_of_sound_m_s` (the standard
//! atmosphere at the row's altitude otherwise); any other
//! column is ignored (a `mach` or `qbar_pa` column is recomputed from the atmosphere, so
//! that the flight condition is one consistent set). Every error names the file, the
//! line (and data row) and the column, on one line:
//! `traj.csv line 9 (data row 7), column speed_m_s: 'abc' is not a number`.

use crate::config::{EntryConfig, TrajectoryColumns, TrajectoryConfig, VehicleConfig};
use crate::csv_text;
use crate::error::{CoreError, Result};
use crate::limits::{MAX_ALTITUDE_M, MIN_ALTITUDE_M};
use std::path::Path;

/// The required columns, in the file's units.
pub const REQUIRED_COLUMNS: [&str; 4] = ["t_s", "altitude_m", "speed_m_s", "flight_path_deg"];
/// The optional columns (the standard atmosphere's values when absent).
pub const OPTIONAL_COLUMNS: [&str; 5] = [
    "density_kg_m3",
    "pressure_pa",
    "temperature_k",
    "viscosity_pa_s",
    "speed_of_sound_m_s",
];
/// Fewest rows of a trajectory file.
pub const MIN_ROWS: usize = 2;
/// How closely a written `[entry]` must match the file's first row, relative to the value
/// (at least 1 in its unit): an `[entry]` copied from the row with 7 significant digits
/// matches it; any other is a second, contradicting entry and is refused.
pub const ENTRY_MATCH_RELATIVE: f64 = 1e-6;

fn bad(file: &str, reason: String) -> CoreError {
    CoreError::Table {
        table: "trajectory.file".into(),
        reason: format!("{file} {reason}"),
    }
}

/// Parse the text of trajectory file `file` (the name for messages); the rows are then
/// checked by [`check_columns`] with their line numbers.
pub fn parse(file: &str, text: &str) -> Result<TrajectoryColumns> {
    let mut lines = csv_text::content_lines(text);
    let Some((header_line, names)) = csv_text::header(&mut lines) else {
        return Err(bad(
            file,
            "has no header line (the first line that is not a # comment must name the columns)".into(),
        ));
    };
    let col = |c: &str| -> Result<Option<usize>> {
        match names.iter().filter(|h| **h == c).count() {
            0 => Ok(None),
            1 => Ok(names.iter().position(|h| *h == c)),
            _ => Err(bad(
                file,
                format!("line {header_line}, column {c}: appears more than once in the header"),
            )),
        }
    };
    let mut req = [0usize; 4];
    for (k, c) in REQUIRED_COLUMNS.iter().enumerate() {
        req[k] = col(c)?.ok_or_else(|| {
            bad(
                file,
                format!(
                    "line {header_line}, column {c}: missing from the header (its columns: {}; required: {})",
                    names.join(", "),
                    REQUIRED_COLUMNS.join(", ")
                ),
            )
        })?;
    }
    let mut opt = [None; 5];
    for (k, c) in OPTIONAL_COLUMNS.iter().enumerate() {
        opt[k] = col(c)?;
    }
    let mut req_v: [Vec<f64>; 4] = Default::default();
    let mut opt_v: [Vec<f64>; 5] = Default::default();
    let mut lines_of_rows = Vec::new();
    for (row, (n, l)) in lines.enumerate() {
        let at = csv_text::at_line(n, row + 1);
        let f: Vec<&str> = csv_text::fields(l);
        if f.len() != names.len() {
            return Err(bad(file, csv_text::wrong_field_count(&at, f.len(), names.len())));
        }
        let value = |i: usize, c: &str| -> Result<f64> {
            let s = f.get(i).copied().unwrap_or("");
            if s.is_empty() {
                return Err(bad(file, format!("{at}, column {c}: missing value")));
            }
            let x: f64 = s
                .parse()
                .map_err(|_| bad(file, format!("{at}, column {c}: '{s}' is not a number")))?;
            if !x.is_finite() {
                return Err(bad(file, format!("{at}, column {c}: {s} is not a finite number")));
            }
            Ok(x)
        };
        for k in 0..4 {
            req_v[k].push(value(req[k], REQUIRED_COLUMNS[k])?);
        }
        for k in 0..5 {
            if let Some(i) = opt[k] {
                opt_v[k].push(value(i, OPTIONAL_COLUMNS[k])?);
            }
        }
        lines_of_rows.push(n);
    }
    let [t_s, altitude_m, speed_m_s, flight_path_deg] = req_v;
    let [rho, p, temp, mu, a] = opt_v;
    let keep = |k: usize, v: Vec<f64>| opt[k].map(|_| v);
    let cols = TrajectoryColumns {
        t_s,
        altitude_m,
        speed_m_s,
        flight_path_deg,
        density_kg_m3: keep(0, rho),
        pressure_pa: keep(1, p),
        temperature_k: keep(2, temp),
        viscosity_pa_s: keep(3, mu),
        speed_of_sound_m_s: keep(4, a),
    };
    check_columns(&cols, &|row| csv_text::at_line(lines_of_rows[row], row + 1)).map_err(|e| bad(file, e))?;
    Ok(cols)
}

/// Check the rows of `c`: at least [`MIN_ROWS`], equal lengths, time strictly
/// increasing, altitudes inside the atmosphere model, speeds > 0, flight-path angles in
/// [-90, 90] deg, optional columns > 0. `at(row)` says where a row is (0-based). The
/// error is the reason, naming the row and the column.
pub fn check_columns(c: &TrajectoryColumns, at: &dyn Fn(usize) -> String) -> std::result::Result<(), String> {
    let n = c.t_s.len();
    if n < MIN_ROWS {
        return Err(format!("has {n} data row(s): a trajectory needs at least {MIN_ROWS}"));
    }
    let all: Vec<(&str, &Vec<f64>)> = [
        ("t_s", Some(&c.t_s)),
        ("altitude_m", Some(&c.altitude_m)),
        ("speed_m_s", Some(&c.speed_m_s)),
        ("flight_path_deg", Some(&c.flight_path_deg)),
    ]
    .into_iter()
    .chain([
        ("density_kg_m3", c.density_kg_m3.as_ref()),
        ("pressure_pa", c.pressure_pa.as_ref()),
        ("temperature_k", c.temperature_k.as_ref()),
        ("viscosity_pa_s", c.viscosity_pa_s.as_ref()),
        ("speed_of_sound_m_s", c.speed_of_sound_m_s.as_ref()),
    ])
    .filter_map(|(k, v)| v.map(|v| (k, v)))
    .collect();
    for (k, v) in &all {
        if v.len() != n {
            return Err(format!("column {k}: {} values for {n} rows of t_s", v.len()));
        }
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(format!("{}, column {k}: {} is not a finite number", at(i), v[i]));
        }
    }
    if let Some(i) = c.t_s.windows(2).position(|w| w[1] <= w[0]) {
        return Err(format!(
            "{}, column t_s: {} s does not increase from the row before ({} s); the time must increase strictly",
            at(i + 1),
            c.t_s[i + 1],
            c.t_s[i]
        ));
    }
    if let Some(i) = c
        .altitude_m
        .iter()
        .position(|h| !(MIN_ALTITUDE_M..=MAX_ALTITUDE_M).contains(h))
    {
        return Err(format!(
            "{}, column altitude_m: {} m is outside the atmosphere model [{MIN_ALTITUDE_M}, {MAX_ALTITUDE_M}] m",
            at(i),
            c.altitude_m[i]
        ));
    }
    if let Some(i) = c.speed_m_s.iter().position(|v| *v <= 0.0) {
        return Err(format!(
            "{}, column speed_m_s: {} m/s (allowed: > 0)",
            at(i),
            c.speed_m_s[i]
        ));
    }
    if let Some(i) = c.flight_path_deg.iter().position(|g| !(-90.0..=90.0).contains(g)) {
        return Err(format!(
            "{}, column flight_path_deg: {} deg (allowed: [-90, 0] deg, a descent)",
            at(i),
            c.flight_path_deg[i]
        ));
    }
    if let Some(i) = c.flight_path_deg.iter().position(|g| *g > 0.0) {
        return Err(format!(
            "{}, column flight_path_deg: +{} deg climbs (allowed: [-90, 0] deg, a descent: start the file after \
             apogee, e.g. at the first row below the entry altitude after RocketPy's flight.apogee_time)",
            at(i),
            c.flight_path_deg[i]
        ));
    }
    let g0 = c.flight_path_deg[0];
    let entry = crate::limits::FLIGHT_PATH_DEG;
    if !(entry.low..=entry.high).contains(&g0) {
        return Err(format!(
            "{}, column flight_path_deg: {g0} deg at the entry (the first row is the entry interface; allowed there: \
             {}, descending: start the file where the descent has begun)",
            at(0),
            entry.allowed()
        ));
    }
    for (k, v) in all.iter().skip(4) {
        if let Some(i) = v.iter().position(|x| *x <= 0.0) {
            return Err(format!("{}, column {k}: {} (allowed: > 0)", at(i), v[i]));
        }
    }
    Ok(())
}

/// The entry interface of a file trajectory: its first row (altitude, speed, flight-path
/// angle and time).
pub fn entry_of(c: &TrajectoryColumns) -> EntryConfig {
    EntryConfig {
        altitude_m: c.altitude_m[0],
        speed_m_s: c.speed_m_s[0],
        flight_path_deg: c.flight_path_deg[0],
        time_s: c.t_s[0],
    }
}

/// Whether `entry` is the first row of `c` (within [`ENTRY_MATCH_RELATIVE`]); else the
/// first key that differs, in words: `entry.time_s = 517.5 s, but the file's first row has
/// t_s = 163.2 s`.
pub fn entry_mismatch(entry: &EntryConfig, c: &TrajectoryColumns) -> Option<String> {
    let row = entry_of(c);
    [
        ("time_s", "t_s", "s", entry.time_s, row.time_s),
        ("altitude_m", "altitude_m", "m", entry.altitude_m, row.altitude_m),
        ("speed_m_s", "speed_m_s", "m/s", entry.speed_m_s, row.speed_m_s),
        (
            "flight_path_deg",
            "flight_path_deg",
            "deg",
            entry.flight_path_deg,
            row.flight_path_deg,
        ),
    ]
    .into_iter()
    .find(|(.., a, b)| {
        let close = (a - b).abs() <= ENTRY_MATCH_RELATIVE * b.abs().max(1.0); // false for a NaN
        !close
    })
    .map(|(k, col, unit, a, b)| format!("entry.{k} = {a} {unit}, but the file's first row has {col} = {b} {unit}"))
}

impl TrajectoryConfig {
    /// Read the file (relative to `base_dir`) into `columns`, unless already read.
    pub fn resolve(&mut self, base_dir: &Path) -> Result<()> {
        if self.columns.is_some() {
            return Ok(());
        }
        let file = self.file.as_str();
        let text = csv_text::read_data_file(base_dir, file).map_err(|reason| bad(file, reason))?;
        self.columns = Some(parse(file, &text)?);
        Ok(())
    }

    /// Check the section of a loaded vehicle: its rows read and valid (errors name the file and the data row).
    pub fn check(&self) -> Result<&TrajectoryColumns> {
        let c = self.columns.as_ref().ok_or_else(|| {
            bad(
                &self.file,
                "was not read: load the vehicle from its file (Vehicle.from_toml, --vehicle) so that the path resolves"
                    .into(),
            )
        })?;
        check_columns(c, &|row| format!("data row {}", row + 1)).map_err(|e| bad(&self.file, e))?;
        Ok(c)
    }
}

impl VehicleConfig {
    /// Read the trajectory file of `[trajectory]` (relative to `base_dir`) into the
    /// configuration, and take the entry interface from its first row: an omitted
    /// `[entry]` is filled in from it, a written one must match it (else the error names
    /// the first key that differs).
    pub fn resolve_trajectory_file(&mut self, base_dir: &Path) -> Result<()> {
        let Some(t) = &mut self.trajectory else {
            return Ok(());
        };
        t.resolve(base_dir)?;
        let c = t.columns.as_ref().expect("resolved");
        if self.entry.is_unset() {
            self.entry = entry_of(c);
        } else if let Some(why) = entry_mismatch(&self.entry, c) {
            return Err(bad(
                &t.file,
                format!(
                    "is the trajectory from the entry interface on, and [entry] contradicts it: {why} (leave [entry] \
                     out with a [trajectory] file: the entry is the file's first row)"
                ),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const GOOD: &str = "# a trajectory\nt_s,altitude_m,speed_m_s,flight_path_deg,mach\n0,10000,300,-80,0.9\n1,9700,299,-80.5,0.9\n2,9400,298,-81,0.9\n";

    fn err(text: &str) -> String {
        parse("traj.csv", text).unwrap_err().to_string()
    }

    #[test]
    fn a_good_file_reads_and_ignores_other_columns() {
        let c = parse("traj.csv", GOOD).unwrap();
        assert_eq!(c.t_s, vec![0.0, 1.0, 2.0]);
        assert_eq!(c.altitude_m[2], 9400.0);
        assert!(c.density_kg_m3.is_none() && c.pressure_pa.is_none());
    }

    #[test]
    fn the_entry_is_the_first_row_and_a_contradicting_one_is_named() {
        let c = parse("traj.csv", GOOD).unwrap();
        let e = entry_of(&c);
        assert_eq!(
            (e.altitude_m, e.speed_m_s, e.flight_path_deg, e.time_s),
            (10000.0, 300.0, -80.0, 0.0)
        );
        assert_eq!(entry_mismatch(&e, &c), None);
        let mut off = e.clone();
        off.time_s = 517.5;
        assert_eq!(
            entry_mismatch(&off, &c).as_deref(),
            Some("entry.time_s = 517.5 s, but the file's first row has t_s = 0 s")
        );
        assert!(entry_mismatch(&EntryConfig::unset(), &c).is_some());
    }

    #[test]
    fn every_bad_file_names_the_file_the_line_and_the_column() {
        let cases = [
            (
                GOOD.replace("speed_m_s,", "v,"),
                "traj.csv line 2, column speed_m_s: missing from the header",
            ),
            (
                GOOD.replace("1,9700,299,", "1,9700,abc,"),
                "traj.csv line 4 (data row 2), column speed_m_s: 'abc' is not a number",
            ),
            (
                GOOD.replace("1,9700,299,", "1,9700,,"),
                "traj.csv line 4 (data row 2), column speed_m_s: missing value",
            ),
            (
                GOOD.replace("2,9400", "0.5,9400"),
                "traj.csv line 5 (data row 3), column t_s: 0.5 s does not increase",
            ),
            (
                GOOD.replace("2,9400", "2,200000"),
                "traj.csv line 5 (data row 3), column altitude_m: 200000 m is outside the atmosphere model",
            ),
            (
                GOOD.replace("1,9700,299,", "1,9700,-5,"),
                "traj.csv line 4 (data row 2), column speed_m_s: -5 m/s (allowed: > 0)",
            ),
            (
                GOOD.replace("-81,", "-181,"),
                "traj.csv line 5 (data row 3), column flight_path_deg: -181 deg",
            ),
            (
                GOOD.replace("-80.5,", "22,"),
                "traj.csv line 4 (data row 2), column flight_path_deg: +22 deg climbs",
            ),
            (
                GOOD.replace("2,9400,298,-81,0.9", "2,9400,298,-81"),
                "traj.csv line 5 (data row 3) has 4 fields but the header has 5",
            ),
            (
                GOOD.replace(",mach\n", ",mach,density_kg_m3\n")
                    .replace(",0.9\n", ",0.9,0.4\n")
                    .replace("2,9400,298,-81,0.9,0.4", "2,9400,298,-81,0.9,0"),
                "traj.csv line 5 (data row 3), column density_kg_m3: 0 (allowed: > 0)",
            ),
            (
                GOOD.replace("-80,0.9", "-80,0.9,7"),
                "traj.csv line 3 (data row 1) has 6 fields but the header has 5",
            ),
            (
                "# only\nt_s,altitude_m,speed_m_s,flight_path_deg\n0,1,2,-3\n".to_string(),
                "traj.csv has 1 data row(s)",
            ),
            ("".to_string(), "traj.csv has no header line"),
            (
                GOOD.replace(",mach", ",t_s"),
                "traj.csv line 2, column t_s: appears more than once",
            ),
        ];
        for (text, want) in cases {
            let e = err(&text);
            assert!(e.contains(want), "want {want:?} in {e:?}");
            assert!(e.contains("trajectory.file") && !e.contains('\n'), "{e}");
        }
    }
}
