//! Data tables: piecewise-linear tables read from CSV text, periodic tables
//! of an angle, and a fast uniform-grid resampling for the hot loop
//! (docs/model.md section 9 lists every built-in table and its source).
//!
//! The tables themselves live in `crates/reentry_core/data/*.csv`, each with
//! its source in a `#` comment line ([`builtin_table`] by name); the user can
//! replace any of them through the vehicle configuration ([`TableSource`]): by
//! a built-in name, inline values, or a CSV file of their own
//! ([`Table1D::from_csv_file`]). Every CSV table, built-in or the user's, is read by
//! the same strict parser ([`Table1D::from_csv`]): its errors name the file, the line
//! (and data row) and the column.

use crate::config::{TableKey, TableSource, VehicleConfig, TABLE_KEYS};
use crate::csv_text;
use crate::error::{CoreError, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// A built-in table: a data file of this crate and the two columns it reads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuiltinTable {
    /// The name a vehicle file gives (`side_force_table = "cylinder_cs_vs_re_paper"`).
    pub name: &'static str,
    /// The data file, in `crates/reentry_core/data/`.
    pub file: &'static str,
    /// The CSV text (embedded at build time).
    pub text: &'static str,
    /// Column of abscissae.
    pub x_column: &'static str,
    /// Column of ordinates.
    pub y_column: &'static str,
    /// The vehicle file key this table is made for (see [`TABLE_KEYS`]).
    pub key: &'static str,
    /// What it holds and where it comes from, in one sentence.
    pub holds: &'static str,
}

/// The built-in tables.
pub const BUILTIN: &[BuiltinTable] = &[
    BuiltinTable {
        name: "crossflow_cdn_vs_mach",
        file: "crossflow_cdn_vs_mach.csv",
        text: include_str!("../data/crossflow_cdn_vs_mach.csv"),
        x_column: "M_n",
        y_column: "C_dn",
        key: "aero.crossflow_drag_table",
        holds: "crossflow drag of a circular cylinder at subcritical Reynolds number, crossflow Mach 0-7 (Jorgensen, NASA TR R-474, Fig. 1, read by eye +-0.02)",
    },
    BuiltinTable {
        name: "cylinder_cd_vs_re",
        file: "cylinder_cd_vs_re.csv",
        text: include_str!("../data/cylinder_cd_vs_re.csv"),
        x_column: "Re",
        y_column: "Cd",
        key: "aero.cylinder_drag_table",
        holds: "drag of a smooth 2-D circular cylinder through the drag crisis, Re 1e4-4.9e6 (DNV-RP-C205 curve; agrees with Achenbach 1968, Roshko 1961)",
    },
    BuiltinTable {
        name: "eta_vs_fineness",
        file: "eta_vs_fineness.csv",
        text: include_str!("../data/eta_vs_fineness.csv"),
        x_column: "L_over_D",
        y_column: "eta_fig",
        key: "aero.eta_table",
        holds: "finite-length factor of the crossflow drag, fineness 1.46-39.2 (Jorgensen, NASA TR R-474, Fig. 4, from Goldstein)",
    },
    BuiltinTable {
        name: "cylinder_cs_vs_re_paper",
        file: "cylinder_cs_vs_re_paper.csv",
        text: include_str!("../data/cylinder_cs_vs_re_paper.csv"),
        x_column: "Re",
        y_column: "Cs",
        key: "aero.side_force_table",
        holds: "RECONSTRUCTED worst-case side force: a broadened critical band, |C_s| = 0.19 over Re 2e5-1.5e6, calibrated to the paper's 60 deg/s (docs/paper_vehicle.md)",
    },
    BuiltinTable {
        name: "cylinder_cs_vs_re_smooth",
        file: "cylinder_cs_vs_re_smooth.csv",
        text: include_str!("../data/cylinder_cs_vs_re_smooth.csv"),
        x_column: "Re",
        y_column: "Cs",
        key: "aero.side_force_table",
        holds: "the physical variant: a smooth cylinder's one-bubble band, |C_s| = 1 over Re 3.1e5-3.9e5 (Schewe 1983; Bearman 1969)",
    },
    BuiltinTable {
        name: "fairing_cl_vs_roll",
        file: "fairing_cl_vs_roll.csv",
        text: include_str!("../data/fairing_cl_vs_roll.csv"),
        x_column: "phi_deg",
        y_column: "cl",
        key: "aero.fairing_table",
        holds: "RECONSTRUCTED fairing rolling moment C_l = -0.010 sin(phi_b), stable with the fairing trailing (the paper's Fig. 13 is lost)",
    },
    BuiltinTable {
        name: "roll_device_cl_vs_roll",
        file: "roll_device_cl_vs_roll.csv",
        text: include_str!("../data/roll_device_cl_vs_roll.csv"),
        x_column: "phi_deg",
        y_column: "cl",
        key: "aero.roll_device_table",
        holds: "RECONSTRUCTED roll device increment C_l = 0.010 sin(phi_b) + 0.008: a dummy fairing cancels the fairing's restoring term, the modification drives the spin (the paper's Fig. 14 is lost)",
    },
    BuiltinTable {
        name: "axial_force_ca0_nose",
        file: "axial_force_ca0_vs_mach.csv",
        text: include_str!("../data/axial_force_ca0_vs_mach.csv"),
        x_column: "mach",
        y_column: "ca0_nose",
        key: "aero.axial_force_nose_table",
        holds: "ESTIMATE of C_A0 nose first for a 27 deg cone-cylinder, l/d 3.6: skin friction + base drag (Hoerner) + cone wave drag (Newtonian)",
    },
    BuiltinTable {
        name: "axial_force_ca0_base",
        file: "axial_force_ca0_vs_mach.csv",
        text: include_str!("../data/axial_force_ca0_vs_mach.csv"),
        x_column: "mach",
        y_column: "ca0_base",
        key: "aero.axial_force_base_table",
        holds: "ESTIMATE of |C_A0| base first: a flat disk face (Hoerner: 1.17 subsonic; the stagnation pressure coefficient, 1.84, hypersonic)",
    },
];

/// Names of the built-in tables.
pub fn builtin_table_names() -> Vec<&'static str> {
    BUILTIN.iter().map(|b| b.name).collect()
}

/// A built-in table by name.
pub fn builtin_table(name: &str) -> Result<Table1D> {
    let b = BUILTIN.iter().find(|b| b.name == name).ok_or_else(|| {
        CoreError::invalid("table", name, format!("one of the built-in tables {:?}, inline {{x = [...], y = [...]}} or a file {{file = \"table.csv\", x = \"column\", y = \"column\"}}", builtin_table_names()))
    })?;
    Table1D::from_csv(name, b.text, b.x_column, b.y_column)
}

impl TableSource {
    /// Resolve to a validated table; `field` names it in errors (the vehicle file key,
    /// e.g. `aero.side_force_table`). A file is read relative to the working directory
    /// (a vehicle file's tables are resolved relative to its folder first, by
    /// [`VehicleConfig::resolve_table_files`]).
    pub fn resolve(&self, field: &str) -> Result<Table1D> {
        match self {
            TableSource::Builtin(n) => builtin_table(n).map_err(|e| match e {
                CoreError::InvalidParameter { value, allowed, .. } => CoreError::InvalidParameter {
                    field: field.into(),
                    value,
                    allowed,
                },
                other => other,
            }),
            TableSource::Inline { x, y, .. } => Table1D::new(field, x.clone(), y.clone()),
            TableSource::File { file, x, y } => {
                let key = TABLE_KEYS.iter().find(|k| k.key == field);
                Table1D::read_csv_file(field, key, Path::new("."), file, x, y)
            }
        }
    }
}

impl VehicleConfig {
    /// Read every table given as a file (`{ file = ..., x = ..., y = ... }`, a path relative
    /// to `base_dir`) and put its values inline, recording the file and its columns as the
    /// table's `source`: the configuration then stands alone (its JSON form carries the
    /// values, so a results file reruns without the CSV). Errors name the table key, the
    /// file, the column and the row ([`Table1D::from_csv_file`]). The `[trajectory]` file is
    /// read the same way ([`VehicleConfig::resolve_trajectory_file`]).
    pub fn resolve_table_files(&mut self, base_dir: &Path) -> Result<()> {
        for (key, t) in self.aero.tables_mut() {
            if let TableSource::File { file, x, y } = t {
                let table = Table1D::from_csv_file(key, base_dir, file, x, y)?;
                let source = Some(format!("{file} (columns {x}, {y})"));
                *t = TableSource::Inline {
                    x: table.x,
                    y: table.y,
                    source,
                };
            }
        }
        // the coefficient file of [coefficients] (module aero::coefficient_table) and the
        // trajectory file of [trajectory] (module trajectory_file)
        if let Some(c) = &mut self.coefficients {
            c.resolve(base_dir)?;
        }
        self.resolve_trajectory_file(base_dir)
    }
}

/// A tabulated function y(x), linear between points, held constant beyond
/// the ends. Exact at its data points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Table1D {
    /// Abscissae, strictly increasing.
    pub x: Vec<f64>,
    /// Ordinates, same length as `x`.
    pub y: Vec<f64>,
}

impl Table1D {
    /// Build and validate a table named `name` (used in error messages).
    pub fn new(name: &str, x: Vec<f64>, y: Vec<f64>) -> Result<Self> {
        let t = Table1D { x, y };
        t.validate(name)?;
        Ok(t)
    }

    /// Check: at least two points, equal lengths, finite, strictly increasing x.
    pub fn validate(&self, name: &str) -> Result<()> {
        let bad = |m: String| {
            Err(CoreError::Table {
                table: name.to_string(),
                reason: m,
            })
        };
        if self.x.len() != self.y.len() {
            return bad(format!("x has {} values but y has {}", self.x.len(), self.y.len()));
        }
        if self.x.len() < 2 {
            return bad("needs at least 2 points".into());
        }
        if self.x.iter().chain(self.y.iter()).any(|v| !v.is_finite()) {
            return bad("contains a NaN or infinite value".into());
        }
        if self.x.windows(2).any(|w| w[1] <= w[0]) {
            return bad("x values must be strictly increasing".into());
        }
        Ok(())
    }

    /// Parse columns `xcol`, `ycol` of CSV text: lines starting with `#` (and blank
    /// lines) are comments, the first other line is the header naming the columns
    /// (fields separated by commas, optionally in double quotes), every following line
    /// is a data row. Each row must give a finite number in both columns, x must
    /// increase strictly from row to row, and a row may not have more fields than the
    /// header (other columns may hold notes). At least 2 rows. Errors name the line (and
    /// data row) and the column: `line 9 (data row 7), column cs: 'abc' is not a number`.
    pub fn from_csv(name: &str, text: &str, xcol: &str, ycol: &str) -> Result<Self> {
        Self::parse_csv(text, xcol, ycol).map_err(|reason| CoreError::Table {
            table: name.into(),
            reason,
        })
    }

    /// Read columns `xcol`, `ycol` of the CSV file `file` (a path relative to `base_dir`,
    /// or absolute) for the vehicle file's table `key`, by the rules of
    /// [`Table1D::from_csv`]. A table of an angle in degrees (`x_unit` = `deg`) needs an x
    /// column whose name says so (`*_deg`). Errors are [`CoreError::Table`] naming the key,
    /// then the file, the line and the column.
    pub fn from_csv_file(key: &TableKey, base_dir: &Path, file: &str, xcol: &str, ycol: &str) -> Result<Self> {
        Self::read_csv_file(key.key, Some(key), base_dir, file, xcol, ycol)
    }

    fn read_csv_file(
        table: &str,
        key: Option<&TableKey>,
        base_dir: &Path,
        file: &str,
        xcol: &str,
        ycol: &str,
    ) -> Result<Self> {
        let bad = |reason: String| CoreError::Table {
            table: table.into(),
            reason,
        };
        if let Some(k) = key {
            if k.x_unit == "deg" && !xcol.ends_with("_deg") {
                return Err(bad(format!(
                    "{file}, column {xcol}: the x of this table is the {}; name its column with that unit, ending in _deg (e.g. {})",
                    k.x, k.x_column
                )));
            }
        }
        let path = base_dir.join(file);
        let bytes = std::fs::read(&path).map_err(|e| {
            bad(match e.kind() {
                std::io::ErrorKind::NotFound => format!("{file}: no such file (looked for {})", path.display()),
                std::io::ErrorKind::IsADirectory => format!("{file}: is a folder, not a CSV file"),
                std::io::ErrorKind::PermissionDenied => format!("{file}: permission denied"),
                _ => format!("{file}: cannot be read ({e})"),
            })
        })?;
        if path.is_dir() {
            return Err(bad(format!("{file}: is a folder, not a CSV file")));
        }
        let text = String::from_utf8(bytes).map_err(|e| {
            bad(format!(
                "{file}: not a UTF-8 text file (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ))
        })?;
        Self::parse_csv(&text, xcol, ycol).map_err(|reason| {
            bad(if reason.starts_with(':') {
                format!("{file}{reason}")
            } else {
                format!("{file} {reason}")
            })
        })
    }

    /// The strict CSV reader of [`Table1D::from_csv`]; the error is the reason, starting
    /// with where (`line 9 (data row 7), column cs: ...`, or `: ...` for the whole file).
    fn parse_csv(text: &str, xcol: &str, ycol: &str) -> std::result::Result<Self, String> {
        let mut lines = csv_text::content_lines(text);
        let Some((header_line, names)) = csv_text::header(&mut lines) else {
            return Err(": no header line (the first line that is not a # comment must name the columns)".into());
        };
        if xcol == ycol {
            return Err(format!(": x and y name the same column {xcol}"));
        }
        let col = |c: &str| -> std::result::Result<usize, String> {
            match names.iter().filter(|h| **h == c).count() {
                0 => Err(format!(
                    "line {header_line}: no column {c} in the header (its columns: {})",
                    names.join(", ")
                )),
                1 => Ok(names.iter().position(|h| *h == c).expect("counted once")),
                _ => Err(format!(
                    "line {header_line}: column {c} appears more than once in the header"
                )),
            }
        };
        let (ix, iy) = (col(xcol)?, col(ycol)?);
        let (mut x, mut y) = (Vec::new(), Vec::new());
        let mut prev: Option<(usize, &str)> = None;
        for (row, (n, l)) in lines.enumerate() {
            let at = csv_text::at_line(n, row + 1);
            let f: Vec<&str> = csv_text::fields(l);
            if f.len() != names.len() {
                return Err(csv_text::wrong_field_count(&at, f.len(), names.len()));
            }
            let value = |i: usize, c: &str| -> std::result::Result<f64, String> {
                let s = f.get(i).copied().unwrap_or("");
                if s.is_empty() {
                    return Err(format!("{at}, column {c}: no value"));
                }
                match s.parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(v),
                    Ok(_) => Err(format!("{at}, column {c}: {s} is not a finite number")),
                    Err(_) => Err(format!("{at}, column {c}: '{s}' is not a number")),
                }
            };
            let (a, b) = (value(ix, xcol)?, value(iy, ycol)?);
            if let (Some(&last), Some((pn, ps))) = (x.last(), prev) {
                if a <= last {
                    return Err(format!("{at}, column {xcol}: {} is not greater than {ps} on line {pn} (x must increase strictly from row to row)", f[ix]));
                }
            }
            prev = Some((n, f[ix]));
            x.push(a);
            y.push(b);
        }
        if x.len() < 2 {
            return Err(format!(
                ": {} data row(s) after the header on line {header_line}; a table needs at least 2",
                x.len()
            ));
        }
        Ok(Table1D { x, y })
    }

    /// Linear interpolation, clamped to the end values outside the range.
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        let n = self.x.len();
        if x <= self.x[0] {
            return self.y[0];
        }
        if x >= self.x[n - 1] {
            return self.y[n - 1];
        }
        // partition_point: first index with x_i > x; 1 <= i <= n-1 here.
        let i = self.x.partition_point(|&xi| xi <= x);
        self.lerp_cell(i - 1, x)
    }

    /// The interpolation formula on cell j (between points j and j + 1): the one formula
    /// of [`Table1D::eval`] and [`IndexedTable::eval`], so that both give the same bits.
    #[inline(always)]
    fn lerp_cell(&self, j: usize, x: f64) -> f64 {
        let (x0, x1, y0, y1) = (self.x[j], self.x[j + 1], self.y[j], self.y[j + 1]);
        y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    }

    /// The same table with every abscissa mapped by `f` (e.g. log10).
    pub fn map_x(&self, name: &str, f: impl Fn(f64) -> f64) -> Result<Self> {
        Table1D::new(name, self.x.iter().map(|&v| f(v)).collect(), self.y.clone())
    }
}

/// Most buckets of a [`CellIndex`] (a table whose points are closer than its span / this
/// gets buckets wider than its closest spacing: its lookups scan a few cells more).
pub const MAX_CELL_INDEX_BUCKETS: usize = 4096;

/// O(1) search for the cell of a strictly increasing abscissa list x_0 < ... < x_{n-1}
/// (n >= 2): a uniform grid of buckets over [x_0, x_{n-1}], about as wide as the closest
/// spacing, each holding the cell where it starts. [`CellIndex::cell`] gives exactly
/// the cell a binary search gives (it corrects the bucket's guess by comparisons), so a
/// table looked up through it returns the same bits as through the binary search.
#[derive(Debug, Clone, PartialEq)]
pub struct CellIndex {
    x0: f64,
    inv_w: f64,
    start: Vec<u32>,
}

impl CellIndex {
    /// The index of `x` (strictly increasing, at least 2 finite points).
    pub fn new(x: &[f64]) -> Self {
        let n = x.len();
        let span = x[n - 1] - x[0];
        let closest = x.windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min);
        let buckets = ((span / closest).ceil() as usize).clamp(1, MAX_CELL_INDEX_BUCKETS);
        let w = span / buckets as f64;
        let start = (0..buckets)
            .map(|b| {
                let lo = x[0] + w * b as f64;
                (x.partition_point(|&xi| xi <= lo).clamp(1, n - 1) - 1) as u32
            })
            .collect();
        CellIndex {
            x0: x[0],
            inv_w: 1.0 / w,
            start,
        }
    }

    /// The cell j of `v` in `x` (the list this index was built from): the largest j with
    /// x_j <= v, for x_0 <= v < x_{n-1}.
    #[inline(always)]
    pub fn cell(&self, x: &[f64], v: f64) -> usize {
        let b = index_below((v - self.x0) * self.inv_w, self.start.len() - 1);
        let mut j = self.start[b] as usize;
        while j > 0 && x[j] > v {
            j -= 1;
        }
        while x[j + 1] <= v {
            j += 1;
        }
        j
    }
}

/// A [`Table1D`] with a [`CellIndex`], for the hot loop: the same values as
/// [`Table1D::eval`], bit for bit, found in O(1).
#[derive(Debug, Clone, PartialEq)]
pub struct IndexedTable {
    table: Table1D,
    index: CellIndex,
}

impl IndexedTable {
    /// Index `table`.
    pub fn new(table: Table1D) -> Self {
        let index = CellIndex::new(&table.x);
        IndexedTable { table, index }
    }

    /// The table.
    pub fn table(&self) -> &Table1D {
        &self.table
    }

    /// [`Table1D::eval`]: linear interpolation, clamped to the end values outside the range.
    #[inline]
    pub fn eval(&self, x: f64) -> f64 {
        let t = &self.table;
        let n = t.x.len();
        if x <= t.x[0] {
            return t.y[0];
        }
        if x >= t.x[n - 1] {
            return t.y[n - 1];
        }
        t.lerp_cell(self.index.cell(&t.x, x), x)
    }
}

/// `a` mod 2 pi in [0, 2 pi), exactly `a.rem_euclid(TAU)` (the same bits), without the
/// software `fmod` for the angles of a run (0 <= a < 2^20 2 pi): binary long division by
/// 2^j 2 pi, each subtraction exact (Sterbenz: m <= r < 2 m), so the result is the exact
/// remainder, which is what `fmod` returns.
#[inline]
pub fn rem_tau(a: f64) -> f64 {
    const TAU: f64 = std::f64::consts::TAU;
    /// Above this multiple of 2 pi the library's fmod is used (more than 20 halvings).
    const LONG_DIVISION_MAX: f64 = (1u64 << 20) as f64 * TAU;
    if (0.0..TAU).contains(&a) {
        return a;
    }
    if !(a > 0.0 && a < LONG_DIVISION_MAX) {
        return a.rem_euclid(TAU);
    }
    let mut m = TAU;
    while m * 2.0 <= a {
        m *= 2.0;
    }
    let mut r = a;
    loop {
        if r >= m {
            r -= m;
        }
        if m == TAU {
            return r;
        }
        m *= 0.5;
    }
}

/// A table of an angle, periodic with period 2 pi. Abscissae in radians,
/// covering less than one period; interpolation wraps from the last point
/// to the first.
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicTable {
    x: Vec<f64>,
    y: Vec<f64>,
    /// O(1) cell search over `x` (None for a single point).
    index: Option<CellIndex>,
}

impl PeriodicTable {
    /// Build from a table whose abscissae are angles in degrees in [0, 360).
    /// A point at 360 deg, if present, must equal the one at 0 deg and is dropped.
    pub fn from_degrees(name: &str, t: &Table1D) -> Result<Self> {
        t.validate(name)?;
        let mut x: Vec<f64> = t.x.iter().map(|d| d.to_radians()).collect();
        let mut y = t.y.clone();
        let tau = std::f64::consts::TAU;
        if x[0] < 0.0 || *x.last().unwrap() > tau + 1e-12 {
            return Err(CoreError::Table {
                table: name.into(),
                reason: "angles must lie in [0, 360] deg".into(),
            });
        }
        if (*x.last().unwrap() - tau).abs() < 1e-9 {
            if x[0] != 0.0 || (y[0] - *y.last().unwrap()).abs() > 1e-12 {
                return Err(CoreError::Table {
                    table: name.into(),
                    reason: "a point at 360 deg must repeat the point at 0 deg".into(),
                });
            }
            x.pop();
            y.pop();
        }
        let index = if x.len() >= 2 { Some(CellIndex::new(&x)) } else { None };
        Ok(PeriodicTable { x, y, index })
    }

    /// Interpolated value at angle `a` (radians, any value).
    #[inline]
    pub fn eval(&self, a: f64) -> f64 {
        let tau = std::f64::consts::TAU;
        let a = rem_tau(a);
        let n = self.x.len();
        // i: the first index with x_i > a (0..=n), as a binary search gives it
        let i = if a < self.x[0] {
            0
        } else if a >= self.x[n - 1] {
            n
        } else {
            self.index
                .as_ref()
                .map_or_else(|| self.x.partition_point(|&xi| xi <= a), |ix| ix.cell(&self.x, a) + 1)
        };
        let (x0, y0, x1, y1) = if i == 0 {
            (self.x[n - 1] - tau, self.y[n - 1], self.x[0], self.y[0])
        } else if i == n {
            (self.x[n - 1], self.y[n - 1], self.x[0] + tau, self.y[0])
        } else {
            (self.x[i - 1], self.y[i - 1], self.x[i], self.y[i])
        };
        y0 + (y1 - y0) * (a - x0) / (x1 - x0)
    }
}

/// How the hot loops (a Runge-Kutta stage of the 7-state model, a step of the point-mass
/// trajectory) look up the vehicle's tables (docs/performance.md).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lookup {
    /// The source tables through their cell index ([`IndexedTable`], [`PeriodicTable`]),
    /// the library's log10 for the drag crisis: the numerics of reentry-mc 0.1.0, bit for bit.
    Source,
    /// Their uniform-grid versions ([`UniformTable::on_grid`], [`UniformPeriodicTable::of_sum`]:
    /// a direct index, no cell search; equal to the source tables to rounding where the
    /// source abscissae lie on the grid, as those of the built-in tables do), ln(Re) / ln(10)
    /// for the drag crisis, and the per-sample constants of the stage formulas precomputed.
    Uniform,
}

/// The most cells a uniform-grid version of a source table may have ([`UniformTable::on_grid`],
/// [`UniformPeriodicTable::of_sum`]): 0.05 deg for a table of the roll angle, 0.001 for
/// C_dn(M_c) over Mach 0-7; 64 KiB of values at most.
pub const UNIFORM_GRID_MAX_CELLS: usize = 7200;

/// A source abscissa counts as a point of a uniform grid when it lies within this fraction
/// of the grid step of one (the degrees-to-radians rounding of a periodic table's abscissae
/// is some 1e-16 of a step).
pub const ON_GRID_TOLERANCE: f64 = 1e-9;

/// The fewest cells n >= `min_cells` (at most [`UNIFORM_GRID_MAX_CELLS`]) of a uniform grid
/// over [x0, x0 + span] that has every abscissa of `xs` among its points (within
/// [`ON_GRID_TOLERANCE`] of a step), or None when no such grid is that fine.
fn commensurate_cells<'a>(
    xs: impl Iterator<Item = &'a f64> + Clone,
    x0: f64,
    span: f64,
    min_cells: usize,
) -> Option<usize> {
    (min_cells.max(1)..=UNIFORM_GRID_MAX_CELLS).find(|&n| {
        let cells_per_x = n as f64 / span;
        xs.clone().all(|&x| {
            let s = (x - x0) * cells_per_x;
            (s - s.round()).abs() <= ON_GRID_TOLERANCE
        })
    })
}

/// The smallest spacing of the strictly increasing `x` (at least 2 points).
fn closest_spacing(x: &[f64]) -> f64 {
    x.windows(2).map(|w| w[1] - w[0]).fold(f64::INFINITY, f64::min)
}

/// A table resampled on a uniform grid for O(1) lookup in the hot loop.
/// Built from a [`Table1D`] by sampling it every `h`; between grid points it
/// is linear, so it departs from the source only inside a grid cell that
/// holds a kink of the source.
///
/// The departure is at most max over cells of (h / 4) sum |s_j+1 - s_j| over the source
/// kinks in the cell (s_j the source slopes): the linear interpolant across a cell with one
/// kink at x_k misses it by |dslope| (x_k - a)(a + h - x_k) / h <= |dslope| h / 4. It is
/// zero (to rounding) when every source abscissa is a grid point ([`UniformTable::on_grid`]).
#[derive(Debug, Clone)]
pub struct UniformTable {
    x0: f64,
    inv_h: f64,
    y: Vec<f64>,
    /// The largest |uniform - source| over the source's range: at the source's abscissae,
    /// where the difference of the two piecewise-linear functions peaks (0 at grid points).
    max_departure: f64,
}

impl UniformTable {
    /// Resample `t` on `[x0, x1]` with `n` points (n >= 2).
    pub fn resample(t: &Table1D, x0: f64, x1: f64, n: usize) -> Self {
        let n = n.max(2);
        let h = (x1 - x0) / (n - 1) as f64;
        let y = (0..n).map(|i| t.eval(x0 + h * i as f64)).collect();
        let mut u = UniformTable {
            x0,
            inv_h: 1.0 / h,
            y,
            max_departure: 0.0,
        };
        u.max_departure =
            t.x.iter()
                .filter(|&&x| x >= x0 && x <= x1)
                .map(|&x| (u.eval(x) - t.eval(x)).abs())
                .fold(0.0, f64::max);
        u
    }

    /// `t` on a uniform grid over its own range: the coarsest grid that holds every source
    /// abscissa (then equal to `t` to rounding everywhere: the same points, linear between
    /// them), else [`UNIFORM_GRID_MAX_CELLS`] cells (departing from `t` by at most
    /// [`UniformTable::max_departure`]). Clamped to the end values outside the range, as
    /// [`Table1D::eval`] is.
    pub fn on_grid(t: &Table1D) -> Self {
        let n = t.x.len();
        let (x0, x1) = (t.x[0], t.x[n - 1]);
        if n < 2 || x1 <= x0 {
            return UniformTable {
                x0,
                inv_h: 1.0,
                y: vec![t.y[0]; 2],
                max_departure: 0.0,
            };
        }
        let span = x1 - x0;
        let min_cells = (span / closest_spacing(&t.x)).round() as usize;
        let cells = commensurate_cells(t.x.iter(), x0, span, min_cells).unwrap_or(UNIFORM_GRID_MAX_CELLS);
        Self::resample(t, x0, x1, cells + 1)
    }

    /// The largest |self - source| over the source's range (0 up to rounding when the
    /// source abscissae are grid points).
    pub fn max_departure(&self) -> f64 {
        self.max_departure
    }

    /// Number of grid points.
    pub fn len(&self) -> usize {
        self.y.len()
    }

    /// False: a uniform table has at least 2 points.
    pub fn is_empty(&self) -> bool {
        self.y.is_empty()
    }

    /// Linear interpolation on the grid, clamped at the ends; NaN gives the
    /// first value.
    #[inline(always)]
    pub fn eval(&self, x: f64) -> f64 {
        let (i, f) = grid_cell((x - self.x0) * self.inv_h, self.y.len());
        let (a, b) = (self.y[i], self.y[i + 1]);
        a + (b - a) * f
    }
}

/// How a Runge-Kutta stage interpolates the timeline (and with it the flight condition)
/// between the trajectory's nodes, h apart (`dynamics::timeline`). Both are exact at the nodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    /// Linearly between the two nodes around t (reentry-mc 0.1.0): error h^2/8 |f''|,
    /// which at the paper vehicle's 0.2 s nodes was most of its deployment rates' step error
    /// (docs/convergence.md).
    Linear,
    /// The cubic through four consecutive nodes (Lagrange on the uniform grid: the nodes
    /// k - 1 .. k + 2 around t, the first or last four at the ends; [`cubic_weights`]):
    /// error ~ h^4/24 |f''''| where the flight condition is smooth, and of the
    /// linear's order at a kink of a table (C_dn(M), the drag crisis) inside the stencil
    /// (test `cubic_timeline_is_exact_at_nodes_and_an_order_closer_between`).
    Cubic,
}

/// The Lagrange weights of the cubic through nodes 0, 1, 2, 3 of a unit grid at x
/// (0 <= x <= 3): sum_j w_j y_j is the cubic's value at x, exact for every polynomial of
/// degree <= 3, and w = e_j at x = j.
#[inline(always)]
pub fn cubic_weights(x: f64) -> [f64; 4] {
    let (a, b, c, d) = (x, x - 1.0, x - 2.0, x - 3.0);
    let (ab, cd) = (a * b, c * d);
    [
        -(b * cd) * (1.0 / 6.0),
        a * cd * 0.5,
        -(ab * d) * 0.5,
        ab * c * (1.0 / 6.0),
    ]
}

/// sum_j w_j y(j) over a four-node stencil.
#[inline(always)]
pub fn lagrange(w: &[f64; 4], y: impl Fn(usize) -> f64) -> f64 {
    w[0] * y(0) + w[1] * y(1) + w[2] * y(2) + w[3] * y(3)
}

/// 1 / (2 pi).
const INV_TAU: f64 = 1.0 / std::f64::consts::TAU;

/// The sum of one or more [`PeriodicTable`]s on a uniform grid of the period, looked up by a
/// direct index (no cell search, no exact remainder): the fairing's and the roll device's
/// C_l(phi_b) at every Runge-Kutta stage. Equal to the sum to rounding when every source
/// abscissa is a grid point (the built-in tables: every 15 deg); else on
/// [`UNIFORM_GRID_MAX_CELLS`] cells, within [`UniformPeriodicTable::max_departure`] (the
/// bound of [`UniformTable`]).
#[derive(Debug, Clone)]
pub struct UniformPeriodicTable {
    /// Cells per radian, n / (2 pi).
    inv_h: f64,
    /// Values at the n grid points 2 pi j / n, then the first again (n + 1 values).
    y: Vec<f64>,
    max_departure: f64,
}

impl UniformPeriodicTable {
    /// The sum of `tables` on the coarsest uniform grid of [0, 2 pi) holding all their
    /// abscissae (at most [`UNIFORM_GRID_MAX_CELLS`] cells, else that many).
    pub fn of_sum(tables: &[&PeriodicTable]) -> Self {
        let tau = std::f64::consts::TAU;
        let xs = tables.iter().flat_map(|t| t.x.iter());
        let closest = tables
            .iter()
            .map(|t| closest_periodic_spacing(&t.x))
            .fold(tau, f64::min);
        let min_cells = (tau / closest).round() as usize;
        let n = commensurate_cells(xs, 0.0, tau, min_cells).unwrap_or(UNIFORM_GRID_MAX_CELLS);
        let sum = |a: f64| tables.iter().map(|t| t.eval(a)).sum::<f64>();
        let y: Vec<f64> = (0..=n).map(|j| sum(tau * (j % n) as f64 / n as f64)).collect();
        let mut u = UniformPeriodicTable {
            inv_h: n as f64 * INV_TAU,
            y,
            max_departure: 0.0,
        };
        u.max_departure = tables
            .iter()
            .flat_map(|t| t.x.iter())
            .map(|&x| (u.eval(x) - sum(x)).abs())
            .fold(0.0, f64::max);
        u
    }

    /// The largest |self - sum of the sources| (at the source abscissae, where it peaks).
    pub fn max_departure(&self) -> f64 {
        self.max_departure
    }

    /// Number of cells over the period.
    pub fn cells(&self) -> usize {
        self.y.len() - 1
    }

    /// Interpolated value at angle `a` (radians, |a| < 2^62): a - 2 pi floor(a / 2 pi)
    /// then the cell by truncation (the remainder's rounding, some 1e-16 |a|, moves the
    /// value by that fraction of a cell's change).
    #[inline(always)]
    pub fn eval(&self, a: f64) -> f64 {
        let r = a - std::f64::consts::TAU * floor_by_truncation(a * INV_TAU);
        let n = self.y.len() - 1;
        let s = r * self.inv_h;
        let i = index_below(s, n - 1);
        let f = s - i as f64;
        let (y0, y1) = (self.y[i], self.y[i + 1]);
        y0 + (y1 - y0) * f
    }
}

/// floor(x) for |x| < 2^62 by the integer conversion (`f64::floor` is a library call on the
/// baseline x86-64 target, which has no SSE4.1 rounding instruction); NaN gives 0 (a NaN angle stays NaN in the remainder).
#[inline(always)]
fn floor_by_truncation(x: f64) -> f64 {
    let t = (x as i64) as f64;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

/// The smallest spacing of a periodic table's abscissae, the wrap from the last to the
/// first included (2 pi for a single point).
fn closest_periodic_spacing(x: &[f64]) -> f64 {
    let tau = std::f64::consts::TAU;
    if x.len() < 2 {
        return tau;
    }
    closest_spacing(x).min(x[0] + tau - x[x.len() - 1])
}

/// The cell of a uniform grid of `n >= 2` points that holds the fractional index `s`
/// ((x - x0) / h): the index i of its left point and the fraction in [0, 1], clamped to the
/// first and last cells (NaN gives the first point).
#[inline(always)]
pub fn grid_cell(s: f64, n: usize) -> (usize, f64) {
    let s = s.max(0.0);
    let i = index_below(s, n.saturating_sub(2));
    (i, (s - i as i64 as f64).min(1.0))
}

/// trunc(s) clamped to [0, max] (NaN gives 0): the index of a cell, by the signed
/// conversion, which is a few instructions cheaper than `s as usize` on x86-64 and gives
/// the same index for every s.
#[inline(always)]
fn index_below(s: f64, max: usize) -> usize {
    (s as i64).clamp(0, max as i64) as usize
}

/// Smooth step from 1 (x <= lo) to 0 (x >= hi), cubic in between
/// (3t^2 - 2t^3). With lo == hi it is a sharp step.
#[inline]
pub fn fade_out(x: f64, lo: f64, hi: f64) -> f64 {
    if x <= lo {
        1.0
    } else if x >= hi {
        0.0
    } else {
        let t = (x - lo) / (hi - lo);
        1.0 - t * t * (3.0 - 2.0 * t)
    }
}

/// [`fade_out`] with the band's inverse width 1/(hi - lo) given (a product in place of its
/// division; infinite for a sharp step, whose middle branch is never taken): equal to it to
/// rounding.
#[inline(always)]
pub fn fade_out_scaled(x: f64, lo: f64, hi: f64, inv_width: f64) -> f64 {
    if x <= lo {
        1.0
    } else if x >= hi {
        0.0
    } else {
        let t = (x - lo) * inv_width;
        1.0 - t * t * (3.0 - 2.0 * t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cubic_weights_reproduce_cubics_and_the_nodes() {
        // closed form: the weights reproduce every polynomial of degree <= 3 on nodes 0..3
        // (to rounding) and are the unit vectors at the nodes (exactly)
        let cubic = |x: f64| 0.7 - 1.3 * x + 0.45 * x * x - 0.21 * x * x * x;
        for j in 0..=300 {
            let x = 3.0 * j as f64 / 300.0;
            let w = cubic_weights(x);
            let y = lagrange(&w, |i| cubic(i as f64));
            assert!((y - cubic(x)).abs() <= 1e-14, "x {x}: {y} vs {}", cubic(x));
            assert!((w.iter().sum::<f64>() - 1.0).abs() <= 1e-15);
        }
        for n in 0..4 {
            let w = cubic_weights(n as f64);
            assert_eq!(w, std::array::from_fn(|i| if i == n { 1.0 } else { 0.0 }), "node {n}");
        }
    }

    #[test]
    fn linear_table_is_exact_at_points_and_clamped() {
        let t = Table1D::new("t", vec![0.0, 1.0, 3.0], vec![1.0, 3.0, -1.0]).unwrap();
        assert_eq!(t.eval(0.0), 1.0);
        assert_eq!(t.eval(1.0), 3.0);
        assert_eq!(t.eval(3.0), -1.0);
        assert_eq!(t.eval(2.0), 1.0);
        assert_eq!(t.eval(-5.0), 1.0);
        assert_eq!(t.eval(9.0), -1.0);
    }

    #[test]
    fn bad_tables_are_refused() {
        assert!(Table1D::new("t", vec![0.0, 0.0], vec![1.0, 2.0]).is_err());
        assert!(Table1D::new("t", vec![0.0], vec![1.0]).is_err());
        assert!(Table1D::new("t", vec![0.0, 1.0], vec![1.0]).is_err());
        assert!(Table1D::new("t", vec![0.0, f64::NAN], vec![1.0, 2.0]).is_err());
    }

    #[test]
    fn csv_parsing_skips_comments_and_blank_lines() {
        let text = "# source\nM_n,C_dn,note\n0.0,1.2,\n\n# a comment between rows\n1.0,2.0,peak\n";
        let t = Table1D::from_csv("j", text, "M_n", "C_dn").unwrap();
        assert_eq!(t.x, vec![0.0, 1.0]);
        assert_eq!(t.y, vec![1.2, 2.0]);
        assert!(Table1D::from_csv("j", text, "M_n", "nope").is_err());
    }

    fn csv_error(text: &str) -> String {
        match Table1D::from_csv("t", text, "re", "cs").unwrap_err() {
            CoreError::Table { reason, .. } => reason,
            other => panic!("not a table error: {other}"),
        }
    }

    #[test]
    fn every_malformed_csv_names_the_line_and_the_column() {
        let e = csv_error("# only comments\n\n");
        assert!(e.contains("no header line"), "{e}");
        let e = csv_error("re,c_s\n1,2\n3,4\n");
        assert_eq!(e, "line 1: no column cs in the header (its columns: re, c_s)");
        assert_eq!(
            csv_error("re,cs,re\n1,2,3\n"),
            "line 1: column re appears more than once in the header"
        );
        assert_eq!(
            csv_error("# c\nre,cs\n1,2\n3,abc\n"),
            "line 4 (data row 2), column cs: 'abc' is not a number"
        );
        assert_eq!(
            csv_error("re,cs\n1,2\n3,\n"),
            "line 3 (data row 2), column cs: no value"
        );
        assert_eq!(
            csv_error("re,cs\n1,2\n3\n"),
            "line 3 (data row 2) has 1 fields but the header has 2 (every row needs a value in every column of the header)"
        );
        assert_eq!(
            csv_error("re,cs\n1,2\n3,nan\n"),
            "line 3 (data row 2), column cs: nan is not a finite number"
        );
        assert_eq!(
            csv_error("re,cs\ninf,2\n3,1\n"),
            "line 2 (data row 1), column re: inf is not a finite number"
        );
        assert_eq!(
            csv_error("re,cs\n1,2\n5,3\n5,4\n"),
            "line 4 (data row 3), column re: 5 is not greater than 5 on line 3 (x must increase strictly from row to row)"
        );
        assert_eq!(
            csv_error("re,cs\n1,2\n"),
            ": 1 data row(s) after the header on line 1; a table needs at least 2"
        );
        assert!(csv_error("re,cs\n1,000,2\n2,3\n").starts_with("line 2 (data row 1) has 3 fields but the header has 2"));
        // quotes, a byte-order mark and CRLF line ends are read
        let t = Table1D::from_csv("t", "\u{feff}\"re\",\"cs\"\r\n1,2\r\n3,4\r\n", "re", "cs").unwrap();
        assert_eq!((t.x, t.y), (vec![1.0, 3.0], vec![2.0, 4.0]));
    }

    #[test]
    fn table_files_are_read_relative_to_the_base_folder_and_name_the_file() {
        use crate::config::TABLE_KEYS;
        let dir = std::env::temp_dir().join(format!("reentry_core_tables_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("cs.csv"), "re,cs\n1e5,0.0\n2e5,0.5\n").unwrap();
        let side = &TABLE_KEYS[0];
        let t = Table1D::from_csv_file(side, &dir, "cs.csv", "re", "cs").unwrap();
        assert_eq!((t.x, t.y), (vec![1e5, 2e5], vec![0.0, 0.5]));
        let e = Table1D::from_csv_file(side, &dir, "nope.csv", "re", "cs")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("bad table aero.side_force_table: nope.csv: no such file (looked for "),
            "{e}"
        );
        let e = Table1D::from_csv_file(side, &dir, "cs.csv", "re", "c")
            .unwrap_err()
            .to_string();
        assert_eq!(
            e,
            "bad table aero.side_force_table: cs.csv line 1: no column c in the header (its columns: re, cs)"
        );
        let e = Table1D::from_csv_file(side, &dir, ".", "re", "cs")
            .unwrap_err()
            .to_string();
        assert!(e.contains("is a folder"), "{e}");
        // a roll-angle table's x column must say degrees
        let e = Table1D::from_csv_file(&TABLE_KEYS[1], &dir, "cs.csv", "re", "cs")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("cs.csv, column re: the x of this table is the body roll angle") && e.contains("_deg"),
            "{e}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn every_builtin_table_reads_and_is_made_for_a_table_key() {
        use crate::config::TABLE_KEYS;
        for b in BUILTIN {
            let t = builtin_table(b.name).unwrap();
            assert!(t.x.len() >= 2, "{}", b.name);
            assert!(TABLE_KEYS.iter().any(|k| k.key == b.key), "{}: {}", b.name, b.key);
            assert!(
                b.text.lines().next().unwrap().starts_with('#'),
                "{}: the file starts with its source",
                b.name
            );
        }
    }

    #[test]
    fn periodic_table_wraps() {
        let t = Table1D::new(
            "p",
            vec![0.0, 90.0, 180.0, 270.0, 360.0],
            vec![0.0, 1.0, 0.0, -1.0, 0.0],
        )
        .unwrap();
        let p = PeriodicTable::from_degrees("p", &t).unwrap();
        for a in [0.1, 1.0, 2.5, 4.0, 6.0] {
            let tau = std::f64::consts::TAU;
            assert!((p.eval(a) - p.eval(a + tau)).abs() < 1e-12);
            assert!((p.eval(a) - p.eval(a - 3.0 * tau)).abs() < 1e-12);
        }
        assert!((p.eval(std::f64::consts::FRAC_PI_2) - 1.0).abs() < 1e-12);
        // wrap segment between 270 and 360 deg
        assert!((p.eval(315f64.to_radians()) + 0.5).abs() < 1e-12);
    }

    /// A deterministic sequence in [0, 1) (a 64-bit LCG): no dependency for test inputs.
    fn unit_sequence(n: usize) -> Vec<f64> {
        let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
        (0..n)
            .map(|_| {
                s = s
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                (s >> 11) as f64 / (1u64 << 53) as f64
            })
            .collect()
    }

    /// The neighbours of v (one ulp either side; v finite and nonzero).
    fn neighbours(v: f64) -> [f64; 3] {
        [v, f64::from_bits(v.to_bits() + 1), f64::from_bits(v.to_bits() - 1)]
    }

    #[test]
    fn indexed_table_gives_the_binary_search_bits() {
        // uneven spacing (a crowded stretch, a wide gap), queries on and between the points
        let x = vec![0.0, 0.1, 0.1000001, 0.35, 0.5, 0.51, 0.52, 2.0, 7.5, 7.6];
        let y: Vec<f64> = x.iter().map(|v: &f64| (3.0 * v).sin() + 0.1 * v).collect();
        let t = Table1D::new("t", x.clone(), y).unwrap();
        let fast = IndexedTable::new(t.clone());
        let mut queries: Vec<f64> = unit_sequence(20_000).iter().map(|u| -0.5 + 8.6 * u).collect();
        queries.extend(x.iter().filter(|v| **v != 0.0).flat_map(|&v| neighbours(v)));
        for q in queries {
            assert_eq!(fast.eval(q).to_bits(), t.eval(q).to_bits(), "x = {q:e}");
        }
    }

    #[test]
    fn rem_tau_gives_the_rem_euclid_bits() {
        let tau = std::f64::consts::TAU;
        let mut a: Vec<f64> = unit_sequence(50_000).iter().map(|u| -40.0 + 400.0 * u).collect();
        for k in 0..200 {
            let m = k as f64 * tau;
            a.extend([m, 1e7 * m]);
            if m != 0.0 {
                a.extend(neighbours(m));
            }
        }
        a.extend([0.0, -0.0, 1e300, -1e300, f64::MIN_POSITIVE]);
        for v in a {
            assert_eq!(rem_tau(v).to_bits(), v.rem_euclid(tau).to_bits(), "a = {v:e}");
        }
        assert!(rem_tau(f64::NAN).is_nan() && rem_tau(f64::INFINITY).is_nan());
    }

    #[test]
    fn periodic_table_lookup_gives_the_binary_search_bits() {
        // the reference: the former evaluation (rem_euclid and a binary search)
        let t = Table1D::new(
            "p",
            vec![0.0, 15.0, 40.0, 41.0, 180.0, 300.0, 360.0],
            vec![0.0, 0.3, -0.2, 0.1, 0.5, -1.0, 0.0],
        )
        .unwrap();
        let p = PeriodicTable::from_degrees("p", &t).unwrap();
        let reference = |a: f64| {
            let tau = std::f64::consts::TAU;
            let a = a.rem_euclid(tau);
            let n = p.x.len();
            let i = p.x.partition_point(|&xi| xi <= a);
            let (x0, y0, x1, y1) = if i == 0 {
                (p.x[n - 1] - tau, p.y[n - 1], p.x[0], p.y[0])
            } else if i == n {
                (p.x[n - 1], p.y[n - 1], p.x[0] + tau, p.y[0])
            } else {
                (p.x[i - 1], p.y[i - 1], p.x[i], p.y[i])
            };
            y0 + (y1 - y0) * (a - x0) / (x1 - x0)
        };
        let mut a: Vec<f64> = unit_sequence(20_000).iter().map(|u| -30.0 + 100.0 * u).collect();
        a.extend(p.x.iter().filter(|v| **v != 0.0).flat_map(|&v| neighbours(v)));
        a.extend(p.x.iter().map(|&v| v + std::f64::consts::TAU));
        for v in a {
            assert_eq!(p.eval(v).to_bits(), reference(v).to_bits(), "a = {v:e}");
        }
    }

    #[test]
    fn uniform_table_matches_source_on_its_grid() {
        let t = Table1D::new("u", vec![0.0, 1.0, 2.0], vec![0.0, 10.0, 0.0]).unwrap();
        let u = UniformTable::resample(&t, 0.0, 2.0, 201);
        for i in 0..=200 {
            let x = i as f64 * 0.01;
            assert!((u.eval(x) - t.eval(x)).abs() < 1e-9, "x={x}");
        }
        assert_eq!(u.eval(-1.0), 0.0);
        assert_eq!(u.eval(5.0), 0.0);
    }

    /// A deterministic sequence in [0, 1) (golden-ratio steps), for sweeps between table points.
    fn sweep(n: usize) -> impl Iterator<Item = f64> {
        (1..=n).map(|k| (k as f64 * 0.618_033_988_749_894_9).fract())
    }

    #[test]
    fn uniform_table_on_the_source_grid_equals_the_source_everywhere() {
        // C_dn(M_c) of Jorgensen Fig. 1: abscissae 0, 0.2, 0.3, ..., 0.85, 0.97, ..., 4.8, 6, 7,
        // all multiples of 0.01: the grid is 0.01 (700 cells over Mach 0-7)
        let t = builtin_table("crossflow_cdn_vs_mach").unwrap();
        let u = UniformTable::on_grid(&t);
        assert_eq!(u.len(), 701);
        assert!(u.max_departure() <= 1e-15, "{}", u.max_departure());
        for (&x, &y) in t.x.iter().zip(&t.y) {
            assert!(
                (u.eval(x) - y).abs() <= 4e-16 * y.abs(),
                "at M_c {x}: {} vs {y}",
                u.eval(x)
            );
        }
        let span = t.x[t.x.len() - 1] - t.x[0];
        for f in sweep(20_000) {
            let x = t.x[0] + f * span;
            let (a, b) = (u.eval(x), t.eval(x));
            assert!((a - b).abs() <= 1e-15 * b.abs(), "at M_c {x}: {a} vs {b}");
        }
        // clamped to the end values outside the range, as the source is
        assert_eq!((u.eval(-0.5), u.eval(9.0)), (t.eval(-0.5), t.eval(9.0)));
    }

    #[test]
    fn uniform_table_off_the_source_grid_stays_within_its_stated_bound() {
        // irrational abscissae: no grid of at most UNIFORM_GRID_MAX_CELLS holds them
        let x = vec![
            0.0,
            std::f64::consts::SQRT_2,
            std::f64::consts::PI,
            5.0_f64.sqrt() + 3.0,
        ];
        let y = vec![1.0, 3.0, -2.0, 0.5];
        let t = Table1D::new("kinks", x.clone(), y.clone()).unwrap();
        let u = UniformTable::on_grid(&t);
        assert_eq!(u.len(), UNIFORM_GRID_MAX_CELLS + 1);
        let h = (x[3] - x[0]) / UNIFORM_GRID_MAX_CELLS as f64;
        let slope = |j: usize| (y[j + 1] - y[j]) / (x[j + 1] - x[j]);
        let bound = (1..3).map(|j| (slope(j) - slope(j - 1)).abs()).fold(0.0, f64::max) * h / 4.0;
        assert!(
            u.max_departure() > 0.0 && u.max_departure() <= bound * (1.0 + 1e-9),
            "{} vs bound {bound}",
            u.max_departure()
        );
        for f in sweep(50_000) {
            let v = f * x[3];
            assert!((u.eval(v) - t.eval(v)).abs() <= u.max_departure() + 1e-15, "at {v}");
        }
    }

    #[test]
    fn uniform_periodic_sum_equals_the_tables_on_their_grid_at_any_angle() {
        let fairing = PeriodicTable::from_degrees("f", &builtin_table("fairing_cl_vs_roll").unwrap()).unwrap();
        let device = PeriodicTable::from_degrees("d", &builtin_table("roll_device_cl_vs_roll").unwrap()).unwrap();
        let one = UniformPeriodicTable::of_sum(&[&fairing]);
        let both = UniformPeriodicTable::of_sum(&[&fairing, &device]);
        // both tables every 15 deg: 24 cells, exact
        assert_eq!((one.cells(), both.cells()), (24, 24));
        assert!(one.max_departure() <= 1e-17 && both.max_departure() <= 1e-17);
        for f in sweep(20_000) {
            // roll angles of a run: negative spins, and tens to thousands of radians
            for a in [f * std::f64::consts::TAU, -40.0 + 80.0 * f, 5e3 * (f - 0.5)] {
                let want = fairing.eval(a) + device.eval(a);
                // the remainder's rounding: a few ulps of |a| (2.2e-16 |a| rad each), times the
                // tables' slope (at most 0.02 per rad)
                let tol = 1e-17 + 4.0 * f64::EPSILON * a.abs() * 0.02;
                assert!((both.eval(a) - want).abs() <= tol, "at {a}: {} vs {want}", both.eval(a));
                assert!(
                    (one.eval(a) - fairing.eval(a)).abs() <= tol,
                    "at {a}: {} vs {}",
                    one.eval(a),
                    fairing.eval(a)
                );
            }
        }
    }

    #[test]
    fn uniform_periodic_table_off_grid_stays_within_its_bound() {
        let deg = Table1D::new("p", vec![0.0, 100.0 / 3.0f64.sqrt(), 200.0], vec![0.0, 1.0, -1.0]).unwrap();
        let t = PeriodicTable::from_degrees("p", &deg).unwrap();
        let u = UniformPeriodicTable::of_sum(&[&t]);
        assert_eq!(u.cells(), UNIFORM_GRID_MAX_CELLS);
        let h = std::f64::consts::TAU / UNIFORM_GRID_MAX_CELLS as f64;
        // the largest slope change of the three kinks (per radian), times h / 4
        let xr: Vec<f64> = deg.x.iter().map(|d| d.to_radians()).collect();
        let s = [
            1.0 / xr[1],
            -2.0 / (xr[2] - xr[1]),
            1.0 / (std::f64::consts::TAU - xr[2]),
        ];
        let bound = [(s[0] - s[2]).abs(), (s[1] - s[0]).abs(), (s[2] - s[1]).abs()]
            .into_iter()
            .fold(0.0, f64::max)
            * h
            / 4.0;
        assert!(
            u.max_departure() > 0.0 && u.max_departure() <= bound * (1.0 + 1e-9),
            "{} vs {bound}",
            u.max_departure()
        );
        for f in sweep(50_000) {
            let a = 20.0 * (f - 0.5);
            assert!((u.eval(a) - t.eval(a)).abs() <= u.max_departure() + 1e-14, "at {a}");
        }
    }

    #[test]
    fn scaled_fade_is_the_fade_to_rounding() {
        for (lo, hi) in [(0.4, 0.5), (0.8, 1.2), (0.4, 1.0), (0.3, 0.3)] {
            let inv = 1.0 / (hi - lo);
            for i in 0..=2000 {
                let x = 0.2 + 1.2 * i as f64 / 2000.0;
                assert!(
                    (fade_out_scaled(x, lo, hi, inv) - fade_out(x, lo, hi)).abs() <= 4e-16,
                    "{x} in [{lo}, {hi}]"
                );
            }
        }
    }

    #[test]
    fn fade_is_one_below_zero_above_and_monotone() {
        assert_eq!(fade_out(0.3, 0.4, 0.5), 1.0);
        assert_eq!(fade_out(0.5, 0.4, 0.5), 0.0);
        assert!((fade_out(0.45, 0.4, 0.5) - 0.5).abs() < 1e-12);
        let mut prev = 1.0;
        for i in 0..100 {
            let f = fade_out(0.4 + i as f64 * 0.001, 0.4, 0.5);
            assert!(f <= prev + 1e-15);
            prev = f;
        }
    }
}
