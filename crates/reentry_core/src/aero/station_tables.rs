//! The station sums of Eq. (2) and (3) over the body's segments of varying diameter,
//! tabulated once per vehicle in log10 of the unit Reynolds number.
//!
//! At one flight condition the timeline needs, over the stations i of the body,
//!
//! sum_i c_i arm_i^p F(lre + log10 d_i),   p = 1 .. 6,   F = C_s or the crisis factor c,
//!
//! with c_i = w_i d_i / (A d) (so that the Eq. (3) weight is c_i arm_i and the Eq. (2) one
//! -(4/d) c_i arm_i^2), arm_i = |x_i - x_cg| and lre = log10(rho V / mu) (see
//! `yaw_moment::series_and_pitch_sums`). On a segment that does not contain the
//! c.g. the stations x_i, w_i, d_i are the same for every sample (they are cut at the c.g.
//! only where it lies, [`crate::geometry::Body::station_nodes`]); only the arms move with it.
//! With a fixed reference x_r (the planform centroid), v_i = x_r - x_i, delta = x_cg - x_r and
//! the segment on side sigma of the c.g. (+1 ahead of it, -1 behind), arm_i = sigma (delta + v_i)
//! and the binomial theorem gives
//!
//! sum_i c_i arm_i^p F_i = sigma^p sum_{q <= p} C(p, q) delta^(p - q) T_q(lre),
//! T_q(lre) = sum_i c_i v_i^q F(lre + log10 d_i),
//!
//! so T_0..T_5 of C_s and T_0..T_6 of c, tabulated per segment on the grid of the fast Re
//! tables ([`super::LOG10_RE_RANGE`], [`super::LOG10_RE_POINTS`]), replace a lookup per
//! station by one per segment. Between grid points T is interpolated linearly, like the
//! fast tables themselves: the two differ only in a cell that holds a kink of a source
//! table (by at most h/4 times the kink's slope jump, h = 0.002 decade), the same
//! departure as the fast tables' from their source.

use super::{Aerodynamics, LOG10_RE_POINTS, LOG10_RE_RANGE};
use crate::math;
use crate::tables::grid_cell;

/// Width of a sub-interval in ln(d_L) on a segment of varying diameter (4 Gauss
/// points each). Chosen by the convergence test `yaw_quadrature_converges`.
pub const STATION_LOG_STEP: f64 = 0.35;

/// A cone's stations stop at this fraction of its base radius; the rest to the tip
/// is one plain Gauss interval (its weight, ~ d_L |x - x_cg|, is ~1e-4 of the cone's).
pub const STATION_TIP_FRACTION: f64 = 0.01;

/// Grid points of the tables over [`LOG10_RE_RANGE`]: 0.001 decade, half the fast tables'
/// spacing, which halves the departure at the source tables' kinks (to 1e-3 deg/s in the
/// deployment yaw rate at most over 500 dispersed samples, docs/convergence.md).
pub const STATION_TABLE_POINTS: usize = 2 * (LOG10_RE_POINTS - 1) + 1;

/// Tabulated moments of the side-force coefficient: T_0 .. T_5 (for p = 1, 3, 5).
pub const SIDE_FORCE_MOMENTS: usize = 6;
/// Tabulated moments of the crisis factor: T_0 .. T_6 (for p = 2, 4, 6).
pub const CRISIS_MOMENTS: usize = 7;
/// One grid row: the side-force moments, then the crisis-factor moments.
const ROW: usize = SIDE_FORCE_MOMENTS + CRISIS_MOMENTS;

/// The tabulated station sums of one vehicle (see the module documentation).
#[derive(Debug, Clone)]
pub struct StationTables {
    /// Reference station x_r, m from the nose.
    x_ref: f64,
    /// First grid point, log10(1/m), and inverse spacing.
    lo: f64,
    inv_h: f64,
    /// Per segment of varying diameter: its span [x0, x1] and its grid rows.
    segments: Vec<SegmentTable>,
}

#[derive(Debug, Clone)]
struct SegmentTable {
    x0: f64,
    x1: f64,
    rows: Vec<[f64; ROW]>,
}

/// How one sample combines one segment's T_q into its sums.
#[derive(Debug, Clone, Copy)]
struct SegmentUse {
    /// The segment's index.
    segment: usize,
    /// Coefficients of the side-force moments for p = 1, 3, 5.
    side: [[f64; SIDE_FORCE_MOMENTS]; 3],
    /// Coefficients of the crisis moments for p = 2, 4, 6, and for Eq. (2) (p = 2, times -4/d).
    crisis: [[f64; CRISIS_MOMENTS]; 4],
}

/// How one sample uses the tables: for each segment that does not contain its c.g., the
/// coefficients that combine the segment's T_q into its sums, and the spans it covers.
#[derive(Debug, Clone, Default)]
pub struct SampleTables {
    /// The segments summed from the tables.
    uses: Vec<SegmentUse>,
    /// The spans [x0, x1] of those segments (their stations are not summed one by one).
    pub covered: Vec<(f64, f64)>,
}

/// The binomial coefficient C(p, q) (p <= 6).
fn binomial(p: usize, q: usize) -> f64 {
    (0..q).fold(1.0, |acc, k| acc * (p - k) as f64 / (k + 1) as f64)
}

impl StationTables {
    /// Tabulate the varying-diameter segments of `aero`'s body.
    pub fn new(aero: &Aerodynamics) -> Self {
        let (lo, hi) = LOG10_RE_RANGE;
        let h = (hi - lo) / (STATION_TABLE_POINTS - 1) as f64;
        let x_ref = aero.planform_centroid;
        let nodes = aero.body.station_nodes(STATION_LOG_STEP, STATION_TIP_FRACTION, None);
        let segments = aero
            .body
            .varying_diameter_spans()
            .into_iter()
            .map(|(x0, x1)| {
                // (c_i, v_i, log10 d_i) of the segment's stations, as `Stations` computes them
                let st: Vec<(f64, f64, f64)> = nodes
                    .iter()
                    .filter(|n| n.x > x0 && n.x < x1)
                    .map(|n| {
                        let dl = 2.0 * n.r;
                        (n.w * dl / (aero.area * aero.d), x_ref - n.x, math::log10(dl.max(1e-12)))
                    })
                    .collect();
                let rows = (0..STATION_TABLE_POINTS)
                    .map(|k| {
                        let lre = lo + h * k as f64;
                        let mut row = [0.0; ROW];
                        for &(c, v, l) in &st {
                            let (cs, cr) = (aero.side_force_fast.eval(lre + l), aero.crisis_factor(lre + l));
                            let mut cv = c;
                            for q in 0..CRISIS_MOMENTS {
                                if q < SIDE_FORCE_MOMENTS {
                                    row[q] += cv * cs;
                                }
                                row[SIDE_FORCE_MOMENTS + q] += cv * cr;
                                cv *= v;
                            }
                        }
                        row
                    })
                    .collect();
                SegmentTable { x0, x1, rows }
            })
            .collect();
        StationTables {
            x_ref,
            lo,
            inv_h: 1.0 / h,
            segments,
        }
    }

    /// The coefficients of a sample with its c.g. at `x_cg` (m from the nose), for the
    /// segments that do not contain it.
    pub fn for_cg(&self, x_cg: f64, d: f64) -> SampleTables {
        let delta = x_cg - self.x_ref;
        let mut out = SampleTables::default();
        for (s, seg) in self.segments.iter().enumerate() {
            let sigma = if seg.x1 <= x_cg {
                1.0
            } else if seg.x0 >= x_cg {
                -1.0
            } else {
                continue; // the c.g. lies on it: its stations move with the c.g.
            };
            let coef = |p: usize, q: usize| {
                if q <= p {
                    sigma_pow(sigma, p) * binomial(p, q) * math::powi(delta, (p - q) as i32)
                } else {
                    0.0
                }
            };
            let side = [1, 3, 5].map(|p| std::array::from_fn(|q| coef(p, q)));
            let mut crisis: [[f64; CRISIS_MOMENTS]; 4] = [2, 4, 6, 2].map(|p| std::array::from_fn(|q| coef(p, q)));
            crisis[3].iter_mut().for_each(|c| *c *= -4.0 / d);
            out.uses.push(SegmentUse {
                segment: s,
                side,
                crisis,
            });
            out.covered.push((seg.x0, seg.x1));
        }
        out
    }

    /// Add the tabulated segments' sums at `lre` to `side` (p = 1, 3, 5, when `with_side`)
    /// and `crisis` (p = 2, 4, 6 and Eq. (2)'s, when `with_crisis`).
    #[inline]
    pub fn add_sums(
        &self,
        sample: &SampleTables,
        lre: f64,
        with_side: bool,
        with_crisis: bool,
        side: &mut [f64; 3],
        crisis: &mut [f64; 4],
    ) {
        if sample.uses.is_empty() || !(with_side || with_crisis) {
            return;
        }
        let (i, f) = grid_cell((lre - self.lo) * self.inv_h, STATION_TABLE_POINTS);
        let g = 1.0 - f;
        for u in &sample.uses {
            let (a, b) = (&u.side, &u.crisis);
            let (r0, r1) = (&self.segments[u.segment].rows[i], &self.segments[u.segment].rows[i + 1]);
            if with_side {
                let t: [f64; SIDE_FORCE_MOMENTS] = std::array::from_fn(|q| g * r0[q] + f * r1[q]);
                for (j, aj) in a.iter().enumerate() {
                    side[j] += aj.iter().zip(&t).map(|(x, y)| x * y).sum::<f64>();
                }
            }
            if with_crisis {
                let t: [f64; CRISIS_MOMENTS] =
                    std::array::from_fn(|q| g * r0[SIDE_FORCE_MOMENTS + q] + f * r1[SIDE_FORCE_MOMENTS + q]);
                for (j, bj) in b.iter().enumerate() {
                    crisis[j] += bj.iter().zip(&t).map(|(x, y)| x * y).sum::<f64>();
                }
            }
        }
    }
}

/// sigma^p for sigma = +-1.
fn sigma_pow(sigma: f64, p: usize) -> f64 {
    if sigma < 0.0 && p % 2 == 1 {
        -1.0
    } else {
        1.0
    }
}
