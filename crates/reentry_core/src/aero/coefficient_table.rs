//! Static and pitch-damping coefficients from a user table (`[coefficients]`;
//! docs/model.md section 3a): the strict reader of its long-format CSV, the checks of its
//! grid, and its bilinear interpolation.
//!
//! The file: `#` comment lines skipped, a header naming the columns, one row per grid
//! point (alpha_deg, mach) with `ca`, `cn`, `cm` and optionally `cmq`; other columns are
//! ignored. The points must form a rectangular grid (every alpha of the file at every Mach
//! number of the file, each once), alpha from 0 to 180 deg. Errors name the file, the line
//! (and data row) and the column, or the missing grid point.
//!
//! Interpolation: bilinear in (alpha, Mach). It is exact at the
//! grid points, continuous, linear in the data (a table scaled by 2 gives exactly twice the
//! coefficient: scaling by 2 is exact in binary floating point), and never overshoots
//! the data (a cubic in alpha would overshoot near the C_N peak and the sign changes of C_m,
//! and would move the trim point between grid angles). C_m is about the table's `x_ref_m`;
//! at another station x, C_m(x) = C_m(x_ref) + C_N (x - x_ref)/d (the transfer the built-in
//! estimate obeys too: test `the_transfer_is_the_estimates_own`). C_mq is held as given for
//! a dispersed axial c.g. (its transfer needs the normal force due to pitch rate, which no
//! table gives; for the default 1 cm c.g. spread the change is second order).

use crate::config::{CoefficientData, CoefficientsConfig, MachOutside};
use crate::csv_text;
use crate::error::{CoreError, Result};
use std::path::Path;

/// The columns of a coefficient file (cmq optional).
pub const COLUMNS: [&str; 6] = ["alpha_deg", "mach", "ca", "cn", "cm", "cmq"];

fn bad(file: &str, reason: String) -> CoreError {
    CoreError::Table {
        table: "coefficients.file".into(),
        reason: format!("{file} {reason}"),
    }
}

/// Parse the text of coefficient file `file`.
pub fn parse(file: &str, text: &str) -> Result<CoefficientData> {
    let mut lines = csv_text::content_lines(text);
    let Some((hl, names)) = csv_text::header(&mut lines) else {
        return Err(bad(
            file,
            "has no header line (the first line that is not a # comment must name the columns)".into(),
        ));
    };
    let mut idx = [None; 6];
    for (k, c) in COLUMNS.iter().enumerate() {
        match names.iter().filter(|h| *h == c).count() {
            0 if k < 5 => return Err(bad(file, format!("line {hl}, column {c}: missing from the header (its columns: {}; required: alpha_deg, mach, ca, cn, cm)", names.join(", ")))),
            0 => {}
            1 => idx[k] = names.iter().position(|h| h == c),
            _ => return Err(bad(file, format!("line {hl}, column {c}: appears more than once in the header"))),
        }
    }
    let mut rows: Vec<(usize, usize, [f64; 6])> = Vec::new(); // (line, data row, values)
    for (row, (n, l)) in lines.enumerate() {
        let at = csv_text::at_line(n, row + 1);
        let f: Vec<&str> = csv_text::fields(l);
        if f.len() != names.len() {
            return Err(bad(file, csv_text::wrong_field_count(&at, f.len(), names.len())));
        }
        let mut v = [f64::NAN; 6];
        for k in 0..6 {
            let Some(i) = idx[k] else { continue };
            let s = f.get(i).copied().unwrap_or("");
            if s.is_empty() {
                return Err(bad(file, format!("{at}, column {}: missing value", COLUMNS[k])));
            }
            v[k] = s
                .parse()
                .map_err(|_| bad(file, format!("{at}, column {}: '{s}' is not a number", COLUMNS[k])))?;
            if !v[k].is_finite() {
                return Err(bad(
                    file,
                    format!("{at}, column {}: {s} is not a finite number", COLUMNS[k]),
                ));
            }
        }
        rows.push((n, row + 1, v));
    }
    let grid = |k: usize| {
        let mut g: Vec<f64> = rows.iter().map(|r| r.2[k]).collect();
        g.sort_by(f64::total_cmp);
        g.dedup();
        g
    };
    let (alpha, mach) = (grid(0), grid(1));
    if alpha.len() < 2 || mach.len() < 2 {
        return Err(bad(
            file,
            format!(
                "has {} angle(s) of attack and {} Mach number(s): a grid needs at least 2 of each",
                alpha.len(),
                mach.len()
            ),
        ));
    }
    if alpha[0] != 0.0 || alpha[alpha.len() - 1] != 180.0 {
        return Err(bad(file, format!("column alpha_deg: the grid spans {} to {} deg; it must cover 0 to 180 deg (the model flies the whole range)", alpha[0], alpha[alpha.len() - 1])));
    }
    if mach[0] < 0.0 {
        return Err(bad(file, format!("column mach: {} is negative", mach[0])));
    }
    let (na, nm) = (alpha.len(), mach.len());
    let mut seen: Vec<Option<usize>> = vec![None; na * nm];
    let nv = 4;
    let mut vals = vec![vec![0.0; na * nm]; nv];
    for (line, row, v) in &rows {
        let ia = alpha.partition_point(|a| *a < v[0]);
        let im = mach.partition_point(|m| *m < v[1]);
        let j = im * na + ia;
        if let Some(first) = seen[j] {
            return Err(bad(file, format!("line {line} (data row {row}), columns alpha_deg, mach: the point ({}, {}) is also on line {first}; each grid point once", v[0], v[1])));
        }
        seen[j] = Some(*line);
        for k in 0..nv {
            vals[k][j] = v[2 + k];
        }
    }
    if let Some(j) = seen.iter().position(Option::is_none) {
        return Err(bad(
            file,
            format!(
                "columns alpha_deg, mach: no row for alpha_deg = {}, mach = {}: the grid is not rectangular ({} angles x {} Mach numbers need {} rows, the file has {})",
                alpha[j % na],
                mach[j / na],
                na,
                nm,
                na * nm,
                rows.len()
            ),
        ));
    }
    let cmq = vals.pop().expect("four value columns");
    let cm = vals.pop().expect("cm");
    let cn = vals.pop().expect("cn");
    let ca = vals.pop().expect("ca");
    Ok(CoefficientData {
        alpha_deg: alpha,
        mach,
        ca,
        cn,
        cm,
        cmq: idx[5].map(|_| cmq),
    })
}

/// Check a grid given inline (or read): sizes, strictly increasing axes, 0-180 deg, finite values.
pub fn check(d: &CoefficientData) -> std::result::Result<(), String> {
    let (na, nm) = (d.alpha_deg.len(), d.mach.len());
    if na < 2 || nm < 2 {
        return Err(format!(
            "has {na} angle(s) of attack and {nm} Mach number(s): a grid needs at least 2 of each"
        ));
    }
    if d.alpha_deg.windows(2).any(|w| w[1] <= w[0]) || d.mach.windows(2).any(|w| w[1] <= w[0]) {
        return Err("the grid's axes must increase strictly".into());
    }
    if d.alpha_deg[0] != 0.0 || d.alpha_deg[na - 1] != 180.0 {
        return Err("column alpha_deg: the grid must cover 0 to 180 deg".into());
    }
    for (k, v) in [
        ("ca", Some(&d.ca)),
        ("cn", Some(&d.cn)),
        ("cm", Some(&d.cm)),
        ("cmq", d.cmq.as_ref()),
    ] {
        let Some(v) = v else { continue };
        if v.len() != na * nm {
            return Err(format!("column {k}: {} values for {na} x {nm} grid points", v.len()));
        }
        if let Some(j) = v.iter().position(|x| !x.is_finite()) {
            return Err(format!(
                "column {k}: not a finite number at alpha_deg = {}, mach = {}",
                d.alpha_deg[j % na],
                d.mach[j / na]
            ));
        }
    }
    Ok(())
}

/// A validated coefficient table of a vehicle.
#[derive(Debug, Clone, PartialEq)]
pub struct CoefficientTable {
    /// Grid angles, rad.
    alpha: Vec<f64>,
    /// Grid Mach numbers.
    mach: Vec<f64>,
    data: CoefficientData,
    /// Moment reference point of cm and cmq, m from the nose.
    pub x_ref_m: f64,
    /// What a Mach number outside the grid does.
    pub mach_outside: MachOutside,
    /// The file it came from (for messages).
    pub file: String,
}

/// Cell index and fraction of `x` on the increasing grid `g` (clamped to the ends).
#[inline]
fn cell(g: &[f64], x: f64) -> (usize, f64) {
    let n = g.len();
    let i = g.partition_point(|v| *v <= x).clamp(1, n - 1) - 1;
    let f = ((x - g[i]) / (g[i + 1] - g[i])).clamp(0.0, 1.0);
    (i, f)
}

impl CoefficientTable {
    /// The table of a `[coefficients]` section (read: its `data` set).
    pub fn new(c: &CoefficientsConfig) -> Result<Self> {
        let d = c.data.as_ref().ok_or_else(|| {
            bad(
                &c.file,
                "was not read: load the vehicle from its file (Vehicle.from_toml, --vehicle) so that the path resolves"
                    .into(),
            )
        })?;
        check(d).map_err(|e| bad(&c.file, e))?;
        crate::error::check_finite("coefficients.x_ref_m", c.x_ref_m)?;
        Ok(CoefficientTable {
            alpha: d.alpha_deg.iter().map(|a| a.to_radians()).collect(),
            mach: d.mach.clone(),
            data: d.clone(),
            x_ref_m: c.x_ref_m,
            mach_outside: c.mach_outside,
            file: c.file.clone(),
        })
    }

    /// Whether the table gives C_mq.
    pub fn has_cmq(&self) -> bool {
        self.data.cmq.is_some()
    }

    /// The grid's Mach range.
    pub fn mach_range(&self) -> (f64, f64) {
        (self.mach[0], self.mach[self.mach.len() - 1])
    }

    #[inline]
    fn bilinear(&self, v: &[f64], alpha: f64, mach: f64) -> f64 {
        let na = self.alpha.len();
        let (i, f) = cell(&self.alpha, alpha);
        let (j, g) = cell(&self.mach, mach);
        let at = |jj: usize, ii: usize| v[jj * na + ii];
        let lo = at(j, i) + (at(j, i + 1) - at(j, i)) * f;
        let hi = at(j + 1, i) + (at(j + 1, i + 1) - at(j + 1, i)) * f;
        lo + (hi - lo) * g
    }

    /// C_A at (alpha rad, Mach).
    #[inline]
    pub fn ca(&self, alpha: f64, mach: f64) -> f64 {
        self.bilinear(&self.data.ca, alpha, mach)
    }

    /// C_N at (alpha rad, Mach).
    #[inline]
    pub fn cn(&self, alpha: f64, mach: f64) -> f64 {
        self.bilinear(&self.data.cn, alpha, mach)
    }

    /// C_m about `x_m` (m from the nose) at (alpha rad, Mach): C_m(x_ref) + C_N (x - x_ref)/d.
    #[inline]
    pub fn cm(&self, alpha: f64, mach: f64, x_m: f64, d: f64) -> f64 {
        self.bilinear(&self.data.cm, alpha, mach) + self.cn(alpha, mach) * (x_m - self.x_ref_m) / d
    }

    /// C_mq at (alpha rad, Mach), None when the table has none.
    #[inline]
    pub fn cmq(&self, alpha: f64, mach: f64) -> Option<f64> {
        self.data.cmq.as_ref().map(|v| self.bilinear(v, alpha, mach))
    }

    /// The error of a Mach number outside the grid (None inside it, or with "clamp").
    pub fn mach_error(&self, mach: f64, t_s: f64) -> Option<String> {
        let (lo, hi) = self.mach_range();
        if self.mach_outside == MachOutside::Clamp || !mach.is_finite() || (lo..=hi).contains(&mach) {
            return None;
        }
        Some(format!(
            "invalid coefficients.file: the flight reaches Mach {mach:.4} at t = {t_s:.3} s, outside the Mach range [{lo}, {hi}] of {} (allowed: a flight inside the grid, or coefficients.mach_outside = \"clamp\")",
            self.file
        ))
    }
}

impl CoefficientsConfig {
    /// Read the file (relative to `base_dir`) into `data`, unless already read.
    pub fn resolve(&mut self, base_dir: &Path) -> Result<()> {
        if self.data.is_some() {
            return Ok(());
        }
        let file = self.file.as_str();
        let text = csv_text::read_data_file(base_dir, file).map_err(|reason| bad(file, reason))?;
        self.data = Some(parse(file, &text)?);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(rows: &[(f64, f64, f64)]) -> String {
        let mut s = String::from("# test\nalpha_deg,mach,ca,cn,cm\n");
        for (a, m, cn) in rows {
            s += &format!("{a},{m},0.1,{cn},{}\n", -cn);
        }
        s
    }

    fn grid() -> Vec<(f64, f64, f64)> {
        let mut r = Vec::new();
        for m in [0.5, 2.0] {
            for a in [0.0, 90.0, 180.0] {
                r.push((a, m, a / 90.0 + m));
            }
        }
        r
    }

    #[test]
    fn bilinear_is_exact_at_the_nodes_and_linear_between() {
        let d = parse("c.csv", &text(&grid())).unwrap();
        let t = CoefficientTable::new(&CoefficientsConfig {
            file: "c.csv".into(),
            x_ref_m: 1.0,
            mach_outside: MachOutside::Error,
            data: Some(d),
        })
        .unwrap();
        assert_eq!(t.cn(90f64.to_radians(), 2.0), 3.0);
        // cn = a/90 + m is bilinear: reproduced everywhere inside
        let (a, m) = (37.0f64, 1.3);
        assert!((t.cn(a.to_radians(), m) - (a / 90.0 + m)).abs() < 1e-12);
        // the transfer: about x_ref + d, C_m gains C_N
        assert!((t.cm(a.to_radians(), m, 1.5, 0.5) - (-(a / 90.0 + m) + (a / 90.0 + m))).abs() < 1e-12);
        assert!(t
            .mach_error(2.5, 3.0)
            .unwrap()
            .contains("Mach 2.5000 at t = 3.000 s, outside the Mach range [0.5, 2] of c.csv"));
        assert_eq!(t.mach_error(1.0, 3.0), None);
    }

    #[test]
    fn bad_grids_name_the_file_the_row_and_the_column() {
        let g = grid();
        let cases = [
            (
                text(&g[..5]),
                "c.csv columns alpha_deg, mach: no row for alpha_deg = 180, mach = 2: the grid is not rectangular",
            ),
            (
                text(&[g.clone(), vec![g[1]]].concat()),
                "c.csv line 9 (data row 7), columns alpha_deg, mach: the point (90, 0.5) is also on line 4",
            ),
            (
                text(&g).replace("90,2,0.1", "90,2,"),
                "c.csv line 7 (data row 5), column ca: missing value",
            ),
            (
                text(&g).replace("90,2,0.1", "90,2,x"),
                "c.csv line 7 (data row 5), column ca: 'x' is not a number",
            ),
            (
                text(&g).replace("cn,cm", "c_n,cm"),
                "c.csv line 2, column cn: missing from the header",
            ),
            (
                text(&g).replace("180,", "170,"),
                "c.csv column alpha_deg: the grid spans 0 to 170 deg; it must cover 0 to 180 deg",
            ),
        ];
        for (t, want) in cases {
            let e = parse("c.csv", &t).unwrap_err().to_string();
            assert!(
                e.contains(want) && e.contains("coefficients.file") && !e.contains('\n'),
                "want {want:?} in {e:?}"
            );
        }
    }
}
