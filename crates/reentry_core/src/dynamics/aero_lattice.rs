//! The flight-condition parts of the moments and the side force for the coupled 6-DOF
//! model, on a per-sample lattice in (ln Mach, log10 Re/m) filled lazily as the flight
//! condition moves through it (`docs/six_dof.md`, section "Speed").
//!
//! In the 7-state model the flight condition is a known function of time, so the
//! station quadratures of Eq. (2)-(3) (two table lookups per station) are precomputed at
//! the trajectory nodes ([`super::timeline::AeroTimeline`]). In the coupled model the
//! flight condition comes from the state, so the same parts are precomputed instead at the
//! nodes of a lattice: node (i, j) sits at Mach exp(i du) and unit Reynolds number
//! 10^(j dw), and holds
//!
//! - C_N(90 deg) of Eq. (5), C_mq(90 deg) of Eq. (2), the two end estimates of C_mq;
//! - the Eq. (3) station weights ws_k = w_k C_s,k, wd_k = w_k C_d,k and their series moments
//!   S_j, D_j ([`yaw_series_moments`]);
//! - the same series moments with the side-force weights fw_k = -sign(x_k - x_cg) d / |x_k - x_cg|
//!   (the force of Eq. (3)'s strips instead of their moment, see [`side_force_weights`]).
//!
//! A Runge-Kutta stage interpolates them bilinearly between the four nodes around its
//! (ln M, log10 Re), exactly equal at the nodes; the error is set by the spacing
//! ([`LatticeSpacing`], checked by the convergence test in `six_dof.rs`). A node's values
//! are a function of (i, j) and the sample alone, so the result does not depend on the
//! order in which nodes are filled: a sample is deterministic whatever the thread count.
//! Nodes are computed once each and kept in a per-sample table (no allocation per step
//! beyond the table's amortised growth).
//!
//! How a node sums the stations is the timeline's [`NodeSums`] (the scheme's): station by
//! station (`legacy`: the lattice of reentry-mc's first 6-DOF release, bit for bit), or by
//! diameter group with the vehicle's tabulated segment sums ([`series_and_pitch_sums`],
//! `scheduled`: one lookup per segment of varying diameter away from the c.g. for the yaw
//! series and C_mq(90), one per diameter group for the side-force series). The per-station
//! weights that the exact Eq. (3) sum needs (beyond the series' range of kr) are then
//! computed only for the nodes where a stage needs them, as the 7-state timeline does.
//! The groups' table lookups C_s(Re_g) and c(Re_g) depend on the Reynolds number alone, so
//! when summed by group they are computed once per Reynolds-number node (j, zone) and reused
//! by every node of that row ([`group_lookups`], [`series_and_pitch_sums_from_lookups`]: the
//! same operations on the same values, the same bits); nodes above both fade bands, which
//! read no lookup, keep [`series_and_pitch_sums`].

use super::timeline::NodeSums;
use crate::aero::stations::{DiameterGroups, Stations};
use crate::aero::yaw_moment::{
    group_lookups, series_and_pitch_sums, series_and_pitch_sums_from_lookups, yaw_series_moments,
};
use crate::aero::Aerodynamics;
use crate::math;
use crate::tables::fade_out;
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// Lowest Mach number of the lattice (the flow is taken at this Mach below it).
pub const LATTICE_MIN_MACH: f64 = 1e-3;
/// Lowest unit Reynolds number of the lattice, 1/m.
pub const LATTICE_MIN_REYNOLDS_PER_M: f64 = 1.0;
/// Default lattice spacing in ln(Mach) below [`LATTICE_MACH_BREAK`]: 0.5 % in Mach (0.002
/// at the paper's deployment Mach 0.41, inside the drag-crisis fade band 0.40-0.50).
/// Chosen by the convergence test `lattice_spacing_converges` (six_dof.rs): halving every
/// spacing changes the nominal deployment rates by less than 0.01 deg/s. (At 1 % the yaw
/// rate at deployment is 0.016 deg/s low: the Mach spacing dominates the error, through
/// the fade bands of the side force, the drag crisis and eta, all below Mach 1.2.)
pub const DEFAULT_LATTICE_DLN_MACH: f64 = 0.005;
/// Above this Mach number the lattice is [`LATTICE_COARSE_FACTOR`] times coarser in ln(Mach):
/// every fade band of the model lies below it (side force 0.40-1.00, drag crisis
/// 0.40-0.50, eta 0.80-1.20, C_mq end estimates 0.9-1.1 for the paper vehicle), and above it
/// the coefficients vary smoothly with Mach (C_dn(M) table, Cp_max of the Newtonian C_mq).
pub const LATTICE_MACH_BREAK: f64 = 1.3;
/// Default lattice spacing in log10(Re/m), decades, above [`LATTICE_RE_BREAK_PER_M`] (same
/// convergence test; halving it alone moves the yaw rate at deployment by 0.007 deg/s).
pub const DEFAULT_LATTICE_DLOG10_RE: f64 = 0.01;
/// Below this unit Reynolds number, 1/m, the lattice is [`LATTICE_COARSE_FACTOR`] times
/// coarser in log10(Re/m): the local Reynolds numbers rho V d_L / mu of the stations (d_L up
/// to the body diameter, 1 m for the paper vehicle) are then below the critical bands of the
/// side force and the drag crisis (from 1.5e5), where the tables are flat; the flight spends
/// this part of the lattice above 60 km, at negligible dynamic pressure.
pub const LATTICE_RE_BREAK_PER_M: f64 = 3e4;
/// How much coarser the lattice is beyond its breaks.
pub const LATTICE_COARSE_FACTOR: f64 = 4.0;
/// Above [`LATTICE_MACH_BREAK`] the Reynolds-number spacing is this many times the fine
/// one at every Re: with the freestream (= crossflow, at alpha = 90 deg) Mach number above the
/// end of every fade band, the side force and the drag crisis are gone and the parts do not
/// depend on Re at all, so the Re axis only needs to be resolved below the break.
pub const LATTICE_SUPERSONIC_RE_FACTOR: f64 = 8.0;

/// Spacing of the lattice (the fine spacings; beyond the breaks [`LATTICE_MACH_BREAK`] and
/// [`LATTICE_RE_BREAK_PER_M`] each axis is [`LATTICE_COARSE_FACTOR`] times coarser).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatticeSpacing {
    /// Spacing in ln(Mach) below the Mach break.
    pub dln_mach: f64,
    /// Spacing in log10(Re/m) above the Re break.
    pub dlog10_re: f64,
}

/// A lattice axis: fine spacing `fine` on one side of `at` (below it when `fine_below`),
/// `fine * LATTICE_COARSE_FACTOR` on the other; the coordinate is continuous and piecewise
/// linear in the variable, so nodes are exact and bilinear weights stay in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq)]
struct Axis {
    at: f64,
    /// Spacing below and above `at`.
    below: f64,
    above: f64,
    /// The fractional index of `at`, at / below (computed once: the same bits as per call).
    b: f64,
}

impl Axis {
    fn new(at: f64, fine: f64, fine_below: bool) -> Self {
        let coarse = fine * LATTICE_COARSE_FACTOR;
        let (below, above) = if fine_below { (fine, coarse) } else { (coarse, fine) };
        Self::with_spacings(at, below, above)
    }
    fn with_spacings(at: f64, below: f64, above: f64) -> Self {
        Axis {
            at,
            below,
            above,
            b: at / below,
        }
    }
    /// The fractional node index of the variable value `x`.
    #[inline(always)]
    fn index(&self, x: f64) -> f64 {
        if x <= self.at {
            x / self.below
        } else {
            self.b + (x - self.at) / self.above
        }
    }
    /// The variable value of node `i`.
    #[inline(always)]
    fn value(&self, i: i64) -> f64 {
        let (below, above, b) = (self.below, self.above, self.b);
        let u = i as f64;
        if u <= b {
            u * below
        } else {
            self.at + (u - b) * above
        }
    }
}

impl Default for LatticeSpacing {
    fn default() -> Self {
        LatticeSpacing {
            dln_mach: DEFAULT_LATTICE_DLN_MACH,
            dlog10_re: DEFAULT_LATTICE_DLOG10_RE,
        }
    }
}

/// The per-node scalars and series: [C_N(90), C_mq(90), C_mq,end nose first, C_mq,end
/// base first], the yaw series [S_0, S_2, S_4, D_1, D_3, D_5], the side-force series.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LatticeParts {
    /// [C_N(90), C_mq(90), C_mq,end nose first, C_mq,end base first].
    pub scalars: [f64; 4],
    /// Series moments of the yaw moment's station sum.
    pub series: [f64; 6],
    /// Series moments of the side force's station sum.
    pub force_series: [f64; 6],
}

/// The four nodes around a flight condition and their bilinear weights.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Corners {
    /// Node indices.
    pub nodes: [u32; 4],
    /// Weights (sum 1).
    pub weights: [f64; 4],
}

/// A multiply-shift hasher for the lattice's (i, j) keys (a fixed function: the table's
/// layout never changes a result, only where a node is stored).
#[derive(Default)]
pub struct CellHasher(u64);

impl Hasher for CellHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(8) ^ b as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (self.0 ^ x).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    }
}

/// The side-force weights fw_k = -sign(x_k - x_cg) d / |x_k - x_cg|: Eq. (3)'s station sum
/// with the weights ws_k fw_k, wd_k fw_k is the side-force coefficient C_Y (along y_A) divided
/// by sin(alpha), the same strips' force instead of their moment about z_A (a strip aft of
/// the c.g., x_k > x_cg, that drives +r pushes toward -y_A).
pub fn side_force_weights(st: &Stations, d: f64) -> Vec<f64> {
    st.x.iter()
        .zip(&st.arm)
        .map(|(&x, &arm)| {
            if arm > 0.0 {
                -(x - st.x_cg).signum() * d / arm
            } else {
                0.0
            }
        })
        .collect()
}

/// The lattice of one sample (see the module documentation).
#[derive(Debug, Clone)]
pub struct AeroLattice {
    mach_axis: Axis,
    re_axis: Axis,
    re_axis_supersonic: Axis,
    n_st: usize,
    force_w: Vec<f64>,
    index: HashMap<u64, u32, BuildHasherDefault<CellHasher>>,
    parts: Vec<LatticeParts>,
    /// Per node: (Mach, Re/m).
    cond: Vec<(f64, f64)>,
    /// The diameter groups of the yaw sums (with the tabulated segments) and of the
    /// side-force sums (weights yaw_w_k fw_k), when the nodes are summed by group.
    groups: Option<Box<(DiameterGroups, DiameterGroups)>>,
    /// Per node: where its station weights start in `station` ([`NO_STATIONS`]: not computed).
    station_at: Vec<u32>,
    /// Per node with station weights: ws_k then wd_k.
    station: Vec<f64>,
    scratch: Vec<f64>,
    cell: Option<(i64, i64, [u32; 4])>,
    /// Per Reynolds-number node (j, zone), when the nodes are summed by group: where its
    /// entry starts in `re_lookups`.
    re_index: HashMap<u64, u32, BuildHasherDefault<CellHasher>>,
    /// Per Reynolds-number node: log10(Re/m), then the [`group_lookups`] of the yaw groups
    /// and of the side-force groups (functions of Re alone: every node of that Re reuses them).
    re_lookups: Vec<f64>,
}

/// floor(x) for |x| < 2^52, inline (`f64::floor` is a library call on the baseline x86-64
/// target); the lattice's indices are far below that (NaN gives 0, as the cast does).
#[inline(always)]
fn floor(x: f64) -> f64 {
    let t = x as i64 as f64;
    if t > x {
        t - 1.0
    } else {
        t
    }
}

/// A node whose station weights are not computed yet.
const NO_STATIONS: u32 = u32::MAX;

/// The key of node (i, j) of the subsonic (zone false) or supersonic (true) Re axis.
fn key(i: i64, j: i64, supersonic: bool) -> u64 {
    ((i as u32 as u64) << 32) | ((j as u32 as u64) & 0x7fff_ffff) | ((supersonic as u64) << 31)
}

impl AeroLattice {
    /// An empty lattice for the stations `st` of `aero`'s body, summed station by station.
    pub fn new(aero: &Aerodynamics, st: &Stations, spacing: LatticeSpacing) -> Self {
        Self::with_sums(aero, st, spacing, NodeSums::PerStation)
    }

    /// An empty lattice for the stations `st` of `aero`'s body, the nodes summed as `sums` says.
    pub fn with_sums(aero: &Aerodynamics, st: &Stations, spacing: LatticeSpacing, sums: NodeSums) -> Self {
        Self::with_storage(aero, st, spacing, sums, None)
    }

    /// [`AeroLattice::with_sums`] in the tables of `old` (an earlier sample's lattice, of any
    /// vehicle): emptied, their allocations kept, so that a thread's next sample does not
    /// allocate (and fault in) its tables again. The lattice is the one
    /// [`AeroLattice::with_sums`] builds: its nodes are computed anew (test
    /// `a_recycled_lattice_is_a_new_one`).
    pub fn recycled(
        old: AeroLattice,
        aero: &Aerodynamics,
        st: &Stations,
        spacing: LatticeSpacing,
        sums: NodeSums,
    ) -> Self {
        Self::with_storage(aero, st, spacing, sums, Some(old))
    }

    fn with_storage(
        aero: &Aerodynamics,
        st: &Stations,
        spacing: LatticeSpacing,
        sums: NodeSums,
        old: Option<AeroLattice>,
    ) -> Self {
        let m = st.len();
        let force_w = side_force_weights(st, aero.d);
        let groups = match sums {
            NodeSums::PerStation => None,
            NodeSums::ByDiameter | NodeSums::Tabulated => {
                let yaw = if sums == NodeSums::Tabulated {
                    st.diameter_groups_with(aero.station_tables().for_cg(st.x_cg, aero.d))
                } else {
                    st.diameter_groups()
                };
                let mut fst = st.clone();
                fst.yaw_w.iter_mut().zip(&force_w).for_each(|(w, f)| *w *= f);
                Some(Box::new((yaw, fst.diameter_groups())))
            }
        };
        let (index, parts, cond, station, station_at, re_index, re_lookups) = match old {
            Some(mut o) => {
                o.index.clear();
                o.parts.clear();
                o.cond.clear();
                o.station.clear();
                o.station_at.clear();
                o.re_index.clear();
                o.re_lookups.clear();
                (
                    o.index,
                    o.parts,
                    o.cond,
                    o.station,
                    o.station_at,
                    o.re_index,
                    o.re_lookups,
                )
            }
            None => (
                HashMap::with_capacity_and_hasher(1024, Default::default()),
                Vec::with_capacity(1024),
                Vec::with_capacity(1024),
                Vec::with_capacity(if groups.is_none() { 1024 * 2 * m } else { 0 }),
                Vec::with_capacity(1024),
                HashMap::with_capacity_and_hasher(if groups.is_none() { 0 } else { 256 }, Default::default()),
                Vec::new(),
            ),
        };
        AeroLattice {
            mach_axis: Axis::new(math::ln(LATTICE_MACH_BREAK), spacing.dln_mach, true),
            re_axis: Axis::new(math::log10(LATTICE_RE_BREAK_PER_M), spacing.dlog10_re, false),
            re_axis_supersonic: Axis::with_spacings(
                0.0,
                spacing.dlog10_re * LATTICE_SUPERSONIC_RE_FACTOR,
                spacing.dlog10_re * LATTICE_SUPERSONIC_RE_FACTOR,
            ),
            n_st: m,
            force_w,
            index,
            parts,
            cond,
            station,
            station_at,
            groups,
            scratch: vec![0.0; 2 * m],
            cell: None,
            re_index,
            re_lookups,
        }
    }

    /// Number of nodes computed so far.
    pub fn len(&self) -> usize {
        self.parts.len()
    }

    /// True before the first node.
    pub fn is_empty(&self) -> bool {
        self.parts.is_empty()
    }

    /// The side-force weights fw_k.
    pub fn force_weights(&self) -> &[f64] {
        &self.force_w
    }

    /// Mach and Re/m of node (i, j) (j on the supersonic Re axis when `supersonic`).
    pub fn node_condition(&self, i: i64, j: i64, supersonic: bool) -> (f64, f64) {
        let re_axis = if supersonic {
            &self.re_axis_supersonic
        } else {
            &self.re_axis
        };
        (math::exp(self.mach_axis.value(i)), math::powf(10f64, re_axis.value(j)))
    }

    fn node(&mut self, aero: &Aerodynamics, st: &Stations, i: i64, j: i64, supersonic: bool) -> u32 {
        if let Some(&k) = self.index.get(&key(i, j, supersonic)) {
            return k;
        }
        let (mach, re) = self.node_condition(i, j, supersonic);
        let k = self.parts.len() as u32;
        let part = match self.groups.as_deref() {
            None => {
                let base = self.station.len();
                let (cmq90, series, force_series) = self.fill_stations(aero, st, mach, re);
                self.station_at.push(base as u32);
                let scalars = [
                    aero.normal_force_90(mach, Some(re)),
                    cmq90,
                    aero.pitch_damping_end(0.0, mach, st.x_cg),
                    aero.pitch_damping_end(std::f64::consts::PI, mach, st.x_cg),
                ];
                LatticeParts {
                    scalars,
                    series,
                    force_series,
                }
            }
            Some((yaw, force)) => {
                let (series, cmq90, force_series) = if fade_out(mach, aero.side_force_fade[0], aero.side_force_fade[1])
                    == 0.0
                    && aero.crisis_weight(mach) == 0.0
                {
                    // above both fades no group lookup is read
                    let (series, cmq90) = series_and_pitch_sums(aero, yaw, mach, re);
                    (series, cmq90, series_and_pitch_sums(aero, force, mach, re).0)
                } else {
                    // the groups' lookups at this node's Re (computed at its first node of that Re)
                    let rk = key(0, j, supersonic);
                    let at = match self.re_index.get(&rk) {
                        Some(&at) => at as usize,
                        None => {
                            let at = self.re_lookups.len();
                            let lre = math::log10(re.max(1.0));
                            self.re_lookups.push(lre);
                            group_lookups(aero, yaw, lre, &mut self.re_lookups);
                            group_lookups(aero, force, lre, &mut self.re_lookups);
                            self.re_index.insert(rk, at as u32);
                            at
                        }
                    };
                    let (ny, nf) = (2 * yaw.log10_d.len(), 2 * force.log10_d.len());
                    let e = &self.re_lookups[at..at + 1 + ny + nf];
                    let (series, cmq90) = series_and_pitch_sums_from_lookups(aero, yaw, mach, e[0], &e[1..1 + ny]);
                    (
                        series,
                        cmq90,
                        series_and_pitch_sums_from_lookups(aero, force, mach, e[0], &e[1 + ny..]).0,
                    )
                };
                self.station_at.push(NO_STATIONS);
                let [end_nose, end_base] = aero.pitch_damping_ends(mach, st.x_cg);
                LatticeParts {
                    scalars: [aero.normal_force_90(mach, Some(re)), cmq90, end_nose, end_base],
                    series,
                    force_series,
                }
            }
        };
        self.parts.push(part);
        self.cond.push((mach, re));
        self.index.insert(key(i, j, supersonic), k);
        k
    }

    /// Append the station weights ws_k, wd_k at (`mach`, `re`) to `station`; returns C_mq(90)
    /// and the yaw and side-force series summed station by station.
    fn fill_stations(&mut self, aero: &Aerodynamics, st: &Stations, mach: f64, re: f64) -> (f64, [f64; 6], [f64; 6]) {
        let m = self.n_st;
        let base = self.station.len();
        self.station.resize(base + 2 * m, 0.0);
        let (ws, wd) = self.station[base..].split_at_mut(m);
        let mut cmq90 = 0.0;
        for (k, (cs, cd)) in aero.station_coefficients(st, mach, re, true).enumerate() {
            ws[k] = st.yaw_w[k] * cs;
            wd[k] = st.yaw_w[k] * cd;
            cmq90 += st.pitch_w[k] * cd;
        }
        let series = yaw_series_moments(&st.arm, ws, wd);
        let (fws, fwd) = self.scratch.split_at_mut(m);
        for k in 0..m {
            fws[k] = self.force_w[k] * ws[k];
            fwd[k] = self.force_w[k] * wd[k];
        }
        (cmq90, series, yaw_series_moments(&st.arm, fws, fwd))
    }

    /// Compute the station weights of the corner nodes of `c` that do not have them yet
    /// (before [`AeroLattice::stations`]).
    #[inline(never)]
    pub fn ensure_stations(&mut self, aero: &Aerodynamics, st: &Stations, c: &Corners) {
        for &n in &c.nodes {
            if self.station_at[n as usize] == NO_STATIONS {
                let (mach, re) = self.cond[n as usize];
                let base = self.station.len() as u32;
                self.fill_stations(aero, st, mach, re);
                self.station_at[n as usize] = base;
            }
        }
    }

    /// The four nodes around (`mach`, `reynolds_per_m`) (computed if new) and their weights.
    #[inline]
    pub fn locate(&mut self, aero: &Aerodynamics, st: &Stations, mach: f64, reynolds_per_m: f64) -> Corners {
        let lm = math::ln(mach.max(LATTICE_MIN_MACH));
        let u = self.mach_axis.index(lm);
        let i = floor(u);
        // a cell whose lower Mach node is at or above the break uses the supersonic Re axis
        let supersonic = self.mach_axis.value(i as i64) >= self.mach_axis.at;
        let re_axis = if supersonic {
            &self.re_axis_supersonic
        } else {
            &self.re_axis
        };
        let w = re_axis.index(math::log10(reynolds_per_m.max(LATTICE_MIN_REYNOLDS_PER_M)));
        let j = floor(w);
        let (fu, fw) = (u - i, w - j);
        let (i, j) = (i as i64, j as i64);
        let nodes = match self.cell {
            Some((ci, cj, n)) if ci == i && cj == j + ((supersonic as i64) << 40) => n,
            _ => {
                let z = supersonic;
                let n = [
                    self.node(aero, st, i, j, z),
                    self.node(aero, st, i + 1, j, z),
                    self.node(aero, st, i, j + 1, z),
                    self.node(aero, st, i + 1, j + 1, z),
                ];
                self.cell = Some((i, j + ((supersonic as i64) << 40), n));
                n
            }
        };
        Corners {
            nodes,
            weights: [(1.0 - fu) * (1.0 - fw), fu * (1.0 - fw), (1.0 - fu) * fw, fu * fw],
        }
    }

    /// The interpolated scalars and series at `c`.
    #[inline]
    pub fn parts(&self, c: &Corners) -> LatticeParts {
        let mut out = LatticeParts::default();
        for (&n, &w) in c.nodes.iter().zip(&c.weights) {
            let p = &self.parts[n as usize];
            for k in 0..4 {
                out.scalars[k] += w * p.scalars[k];
            }
            for k in 0..6 {
                out.series[k] += w * p.series[k];
                out.force_series[k] += w * p.force_series[k];
            }
        }
        out
    }

    /// The interpolated station weights (arm_k, ws_k f_k, wd_k f_k) at `c`, with f_k = 1
    /// (`force` false: the yaw moment's sum) or the side-force weight fw_k (`force` true),
    /// for [`crate::aero::yaw_moment::yaw_station_sum`]. The corners must have their station
    /// weights ([`AeroLattice::ensure_stations`]; always, when summed station by station).
    #[inline]
    pub fn stations<'s>(
        &'s self,
        st: &'s Stations,
        c: &Corners,
        force: bool,
    ) -> impl Iterator<Item = (f64, f64, f64)> + 's {
        let m = self.n_st;
        let c = *c;
        (0..m).map(move |k| {
            let (mut ws, mut wd) = (0.0, 0.0);
            for (&n, &w) in c.nodes.iter().zip(&c.weights) {
                let b = &self.station[self.station_at[n as usize] as usize..];
                ws += w * b[k];
                wd += w * b[m + k];
            }
            let f = if force { self.force_w[k] } else { 1.0 };
            (st.arm[k], ws * f, wd * f)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::aero::yaw_moment::yaw_station_sum;
    use crate::vehicle::Vehicle;

    #[test]
    fn exact_at_nodes_and_filled_once() {
        let v = Vehicle::paper();
        let st = Stations::new(&v.aero, v.x_cg_m);
        let mut lat = AeroLattice::new(&v.aero, &st, LatticeSpacing::default());
        // Mach exp(-178 x 0.005) = 0.41; Re/m 10^(log10(3e4) + (312 - log10(3e4) / 0.04) 0.01) = 3.0e6
        let (i, j) = (-178, 312);
        let (mach, re) = lat.node_condition(i, j, false);
        assert!(
            (mach - 0.4107).abs() < 1e-4 && (re / 3.0e6 - 1.0).abs() < 0.01,
            "{mach} {re}"
        );
        let c = lat.locate(&v.aero, &st, mach * (1.0 + 1e-13), re * (1.0 + 1e-13));
        assert_eq!(lat.len(), 4);
        assert!(c.weights[0] > 1.0 - 1e-9);
        let p = lat.parts(&c);
        let a = &v.aero;
        let cmq90 = a.pitch_damping_90(&st, mach, Some(re));
        assert!(
            (p.scalars[1] - cmq90).abs() < 1e-9 * cmq90.abs(),
            "{} vs {cmq90}",
            p.scalars[1]
        );
        assert!((p.scalars[0] - a.normal_force_90(mach, Some(re))).abs() < 1e-9);
        // the yaw moment's station sum at a node equals Eq. (3) of the direct path
        let (speed, r) = (130.0, 1.0);
        let sum = yaw_station_sum(0.7, r / speed, lat.stations(&st, &c, false));
        let direct = a.yaw_moment(&st, std::f64::consts::FRAC_PI_2, mach, re, speed, r, 1.0, 0.7);
        assert!((sum - direct).abs() < 1e-9 * direct.abs(), "{sum} vs {direct}");
        // the same cell again computes nothing new
        lat.locate(&v.aero, &st, mach * 1.001, re * 1.001);
        assert_eq!(lat.len(), 4);
    }

    /// A lattice built in the tables of another one (another c.g., another node sum, nodes
    /// with station weights and per-Re lookups) holds exactly the nodes a new lattice
    /// computes, in any order: it fails if a recycled table keeps a node, a key, a station
    /// weight or a Reynolds-number node's lookups.
    #[test]
    fn a_recycled_lattice_is_a_new_one() {
        let v = Vehicle::paper();
        let st = Stations::new(&v.aero, v.x_cg_m);
        let other = Stations::new(&v.aero, v.x_cg_m + 0.1);
        let conds = [(0.41, 3.0e6), (0.8, 1.0e6), (2.5, 2.0e5), (0.412, 3.1e6), (5.0, 10.0)];
        for (old_sums, sums) in [
            (NodeSums::PerStation, NodeSums::PerStation),
            (NodeSums::PerStation, NodeSums::Tabulated),
            (NodeSums::Tabulated, NodeSums::Tabulated),
        ] {
            let mut old = AeroLattice::with_sums(&v.aero, &other, LatticeSpacing::default(), old_sums);
            for &(m, re) in conds.iter().rev() {
                let c = old.locate(&v.aero, &other, m * 1.01, re);
                old.ensure_stations(&v.aero, &other, &c);
            }
            let mut fresh = AeroLattice::with_sums(&v.aero, &st, LatticeSpacing::default(), sums);
            let mut reused = AeroLattice::recycled(old, &v.aero, &st, LatticeSpacing::default(), sums);
            assert!(reused.is_empty());
            for &(m, re) in &conds {
                let (a, b) = (fresh.locate(&v.aero, &st, m, re), reused.locate(&v.aero, &st, m, re));
                assert_eq!(a, b);
                assert_eq!(fresh.parts(&a), reused.parts(&b));
                fresh.ensure_stations(&v.aero, &st, &a);
                reused.ensure_stations(&v.aero, &st, &b);
                let (x, y): (Vec<_>, Vec<_>) = (
                    fresh.stations(&st, &a, true).collect(),
                    reused.stations(&st, &b, true).collect(),
                );
                assert_eq!(x, y);
            }
            assert_eq!(fresh.len(), reused.len());
        }
    }

    #[test]
    fn side_force_is_the_strip_force_of_the_yaw_moment() {
        // With the same strips, the moment about the c.g. of the side-force strips is the
        // yaw moment: sum_k (-(x_k - x_cg)) * fw_k * arm_k / d = sum_k arm_k (its weight 1).
        let v = Vehicle::paper();
        let st = Stations::new(&v.aero, v.x_cg_m);
        let fw = side_force_weights(&st, v.d());
        for (x, w) in st.x.iter().zip(&fw) {
            let lever = -(x - st.x_cg); // body x forward, stations measured aft
            assert!((lever * w / v.d() - 1.0).abs() < 1e-12);
        }
    }
}
