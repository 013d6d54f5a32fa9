//! Stations along the body for the strip integrals of Eq. (2) and Eq. (3) (docs/model.md sections 4-5):
//! Gauss-Legendre nodes cut at the c.g., with the weights of each integral
//! precomputed so that the hot loop is one multiply-add per station.

use super::station_tables::SampleTables;
use super::Aerodynamics;
use crate::math;

pub use super::station_tables::{STATION_LOG_STEP, STATION_TIP_FRACTION};

/// The stations of one sample grouped by local diameter, for the sums of Eq. (2) and (3) at
/// one flight condition: C_s and C_d depend on a station only through its local Reynolds
/// number, hence its diameter, so each group needs one table lookup. Per group (and over
/// all stations, `total`), the weights of the sums
/// [sum w_y, sum w_y arm^2, sum w_y arm^4, sum w_y arm, sum w_y arm^3, sum w_y arm^5, sum w_p],
/// w_y the Eq. (3) station weight ([`Stations::yaw_w`]), w_p the Eq. (2) one
/// ([`Stations::pitch_w`]), arm = |x - x_cg|.
#[derive(Debug, Clone)]
pub struct DiameterGroups {
    /// log10 of each group's diameter d_L, log10(m).
    pub log10_d: Vec<f64>,
    /// Each group's weights (see the type's documentation).
    pub weights: Vec<[f64; 7]>,
    /// The weights over all stations.
    pub total: [f64; 7],
    /// The segments summed from the vehicle's tables (not in `weights`).
    pub tables: SampleTables,
}

/// The stations of one vehicle for one axial c.g. position.
#[derive(Debug, Clone)]
pub struct Stations {
    /// Axial c.g. station, m from the nose.
    pub x_cg: f64,
    /// Axial stations, m from the nose.
    pub x: Vec<f64>,
    /// log10 of the local diameter d_L, log10(m).
    pub log10_d: Vec<f64>,
    /// True where the station has the same diameter as the previous one (reuse lookups).
    pub same_d: Vec<bool>,
    /// |x - x_cg|, m.
    pub arm: Vec<f64>,
    /// Eq. (2) weights: -4 w d_L (x_cg - x)^2 / (A d^2).
    pub pitch_w: Vec<f64>,
    /// Eq. (3) weights: w d_L |x - x_cg| / (A d).
    pub yaw_w: Vec<f64>,
    /// Sum of `pitch_w` (the Eq. (2) integral for C_d = 1).
    pub pitch_w_sum: f64,
}

impl Stations {
    /// Stations of `aero`'s body for a c.g. at `x_cg` with the default spacing.
    pub fn new(aero: &Aerodynamics, x_cg: f64) -> Self {
        Self::with_log_step(aero, x_cg, STATION_LOG_STEP)
    }

    /// Stations with sub-intervals `log_step` wide in ln(d_L) on cones and frusta.
    pub fn with_log_step(aero: &Aerodynamics, x_cg: f64, log_step: f64) -> Self {
        let nodes = aero.body.station_nodes(log_step, STATION_TIP_FRACTION, Some(x_cg));
        let (a, d) = (aero.area, aero.d);
        let mut s = Stations {
            x_cg,
            x: Vec::with_capacity(nodes.len()),
            log10_d: Vec::with_capacity(nodes.len()),
            same_d: Vec::with_capacity(nodes.len()),
            arm: Vec::with_capacity(nodes.len()),
            pitch_w: Vec::with_capacity(nodes.len()),
            yaw_w: Vec::with_capacity(nodes.len()),
            pitch_w_sum: 0.0,
        };
        let mut prev = f64::NAN;
        for n in &nodes {
            let dl = 2.0 * n.r;
            let l = n.x - x_cg;
            s.x.push(n.x);
            s.log10_d.push(math::log10(dl.max(1e-12)));
            s.same_d.push(dl == prev);
            prev = dl;
            s.arm.push(l.abs());
            s.pitch_w.push(-4.0 * n.w * dl * l * l / (a * d * d));
            s.yaw_w.push(n.w * dl * l.abs() / (a * d));
        }
        s.pitch_w_sum = s.pitch_w.iter().sum();
        s
    }

    /// The stations grouped by diameter for the per-node sums of Eq. (2) and (3)
    /// ([`DiameterGroups`]).
    pub fn diameter_groups(&self) -> DiameterGroups {
        self.diameter_groups_with(SampleTables::default())
    }

    /// [`Stations::diameter_groups`] with the segments that `tables` covers summed from
    /// the vehicle's [`super::station_tables::StationTables`] instead of by group (their
    /// stations are in the totals only).
    pub fn diameter_groups_with(&self, tables: SampleTables) -> DiameterGroups {
        let mut g = DiameterGroups {
            log10_d: Vec::new(),
            weights: Vec::new(),
            total: [0.0; 7],
            tables,
        };
        let mut open = false;
        for i in 0..self.len() {
            let x = self.x[i];
            let covered = g.tables.covered.iter().any(|&(x0, x1)| x > x0 && x < x1);
            if covered || !self.same_d[i] {
                open = false; // a new diameter (or a gap) starts a new group
            }
            let (a, w) = (self.arm[i], self.yaw_w[i]);
            let a2 = a * a;
            let row = [
                w,
                w * a2,
                w * a2 * a2,
                w * a,
                w * a * a2,
                w * a * a2 * a2,
                self.pitch_w[i],
            ];
            for (t, r) in g.total.iter_mut().zip(&row) {
                *t += r;
            }
            if !covered {
                if !open {
                    g.log10_d.push(self.log10_d[i]);
                    g.weights.push([0.0; 7]);
                    open = true;
                }
                let last = g.weights.last_mut().expect("a group");
                for (t, r) in last.iter_mut().zip(&row) {
                    *t += r;
                }
            }
        }
        g
    }

    /// Number of stations.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True when there are no stations.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
}
