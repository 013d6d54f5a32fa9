//! The run summary, observed step by step (the quantities of the paper's results,
//! docs/model.md section 8): the step loop of
//! `simulate` (module `dynamics`) hands every accepted RK4 step to a
//! [`SummaryObserver`] (like the `solout` hook of an ODE solver), which keeps
//!
//! - the spin-stop time: the first time p crosses zero from its initial sign,
//!   linear within the step;
//! - the peak |p| in the maximum dynamic pressure window [t_a, t_b], where
//!   qbar >= [`MAXQ_WINDOW_FRACTION`] of its peak; the window's edges are
//!   interpolated between trajectory nodes, |p| is sampled at the steps inside it
//!   and, interpolated within the step, at its edges (second-order in dt);
//! - the peak |r| over the flight;
//! - the peak |alpha - 90 deg| = |theta| once re-entry has started (qbar first
//!   reaching [`REENTRY_QBAR_FRACTION`] of its peak);
//! - the decimated history: the first state, the states on the step grid t0 + n dt whose
//!   index n is a multiple of `history_every` (every `history_every` dt seconds, and, in
//!   an entry phase of longer steps, at those of them the steps land on), and the last.
//!
//! The windows depend on the trajectory alone.

use super::attitude::State;
use crate::limits::{MAXQ_WINDOW_FRACTION, REENTRY_QBAR_FRACTION};
use crate::trajectory::Trajectory;

/// Decimated time history of one simulation.
#[derive(Debug, Clone, Default)]
pub struct History {
    /// Time, s.
    pub t: Vec<f64>,
    /// States at those times.
    pub y: Vec<[f64; 7]>,
}

/// The summary quantities of one run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// First time the spin p reached zero (sign change from the initial spin), s; NaN if never or p0 = 0.
    pub t_spin_stop_s: f64,
    /// Peak |p| in the maximum dynamic pressure window, rad/s.
    pub p_peak_maxq_rad_s: f64,
    /// Peak |r| over the flight, rad/s.
    pub r_peak_rad_s: f64,
    /// Peak |alpha - 90 deg| = |theta| after re-entry started, rad.
    pub alpha_dev_peak_rad: f64,
}

impl Summary {
    /// The summary before the first step from the initial state `y0`.
    pub fn at_start(y0: &[f64; 7]) -> Self {
        Summary {
            t_spin_stop_s: f64::NAN,
            p_peak_maxq_rad_s: 0.0,
            r_peak_rad_s: y0[2].abs(),
            alpha_dev_peak_rad: 0.0,
        }
    }
}

/// Observes the accepted steps of one run; see the module documentation.
#[derive(Debug, Clone)]
pub struct SummaryObserver {
    /// Start of the max-q window, s.
    t_a: f64,
    /// End of the max-q window, s.
    t_b: f64,
    /// Time re-entry starts, s.
    t_reentry: f64,
    /// Sign of the initial spin (0 for no spin).
    spin0: f64,
    /// Record every this many steps (0: no history).
    history_every: usize,
    /// The summary so far.
    pub summary: Summary,
    /// The history so far.
    pub history: History,
}

impl SummaryObserver {
    /// Set up for a run on `traj` (at least 2 nodes) from (`t0`, `y0`); records the first
    /// state when `history_every > 0`.
    pub fn new(traj: &Trajectory, t0: f64, y0: &State, history_every: usize) -> Self {
        let imax = traj.max_qbar_index();
        let qmax = traj.qbar_pa[imax];
        let q_w = MAXQ_WINDOW_FRACTION * qmax;
        let first = traj.qbar_pa.iter().position(|&q| q >= q_w).unwrap_or(imax);
        let last = traj.qbar_pa.iter().rposition(|&q| q >= q_w).unwrap_or(imax);
        let cross = |k0: usize, k1: usize| {
            let (a, b) = (traj.qbar_pa[k0], traj.qbar_pa[k1]);
            traj.t[k0] + (q_w - a) / (b - a) * (traj.t[k1] - traj.t[k0])
        };
        let t_a = if first > 0 { cross(first - 1, first) } else { traj.t[0] };
        let t_b = if last + 1 < traj.len() {
            cross(last, last + 1)
        } else {
            traj.t_end()
        };
        let t_reentry = traj
            .qbar_pa
            .iter()
            .position(|&q| q >= REENTRY_QBAR_FRACTION * qmax)
            .map_or(traj.t0, |k| traj.t[k]);
        let spin0 = y0[0].signum() * (y0[0] != 0.0) as i32 as f64;
        let y0a: [f64; 7] = y0.as_slice().try_into().expect("7 states");
        let mut o = SummaryObserver {
            t_a,
            t_b,
            t_reentry,
            spin0,
            history_every,
            summary: Summary::at_start(&y0a),
            history: History::default(),
        };
        if history_every > 0 {
            o.record(t0, y0);
        }
        o
    }

    fn record(&mut self, t: f64, y: &State) {
        self.history.t.push(t);
        self.history.y.push(y.as_slice().try_into().expect("7 states"));
    }

    /// An accepted step of size `h` from (`t`, `y`) to (`t_new`, `y_new`); `grid_index` is
    /// the index n of `t_new` on the step grid t0 + n dt (None for the last, shorter step).
    #[inline]
    pub fn step(&mut self, grid_index: Option<u64>, t: f64, y: &State, t_new: f64, y_new: &State, h: f64) {
        let s = &mut self.summary;
        if self.spin0 != 0.0 && s.t_spin_stop_s.is_nan() && y_new[0] * self.spin0 <= 0.0 {
            let (a, b) = (y[0], y_new[0]);
            s.t_spin_stop_s = t + h * a / (a - b);
        }
        s.r_peak_rad_s = s.r_peak_rad_s.max(y_new[2].abs());
        if t_new >= self.t_a && t_new <= self.t_b {
            s.p_peak_maxq_rad_s = s.p_peak_maxq_rad_s.max(y_new[0].abs());
        }
        for edge in [self.t_a, self.t_b] {
            if edge > t && edge <= t_new {
                let f = (edge - t) / h;
                s.p_peak_maxq_rad_s = s.p_peak_maxq_rad_s.max((y[0] + f * (y_new[0] - y[0])).abs());
            }
        }
        if t_new >= self.t_reentry {
            s.alpha_dev_peak_rad = s.alpha_dev_peak_rad.max(y_new[4].abs());
        }
        if self.history_every > 0 && grid_index.is_some_and(|n| n % self.history_every as u64 == 0) {
            self.record(t_new, y_new);
        }
    }

    /// The run ended at (`t`, `y`): records the last state if not yet recorded.
    pub fn finish(mut self, t: f64, y: &State) -> (Summary, History) {
        if self.history_every > 0 && self.history.t.last() != Some(&t) {
            self.record(t, y);
        }
        (self.summary, self.history)
    }
}
