//! U.S. Standard Atmosphere 1976 (USSA-1976, NASA-TM-X-74335 / NOAA-S/T 76-1562),
//! geometric altitude -5 km to 150 km, SI units (docs/model.md section 2).
//!
//! # Lower region, Z <= 86 km (closed form)
//! * Geopotential altitude `H = r0 Z / (r0 + Z)` (eq. 18), `r0` =
//!   [`EARTH_RADIUS_M`].
//! * Seven layers of linear molecular temperature `T_M = T_b + L_b (H - H_b)`
//!   (eq. 23, Table 4: [`LAYER_BASE_GEOPOTENTIAL_M`], [`LAYER_LAPSE_RATE_K_M`]).
//! * Hydrostatic pressure (eqs. 33a/33b):
//!   `p = p_b [T_b / (T_b + L_b (H - H_b))]^(g0 M0 / (R* L_b))` if `L_b != 0`,
//!   `p = p_b exp(-g0 M0 (H - H_b) / (R* T_b))` if `L_b = 0`;
//!   the layer bases `p_b` follow from the same formulas chained up from
//!   101 325 Pa (they reproduce Table 4).
//! * Density `rho = p M0 / (R* T_M)` (eq. 42).
//! * Kinetic temperature `T = T_M (M / M0)` (the standard's definition of
//!   the molecular-scale temperature `T_M = T M0 / M`) with the `M/M0` ratio of
//!   Table 8 between 80 and 86 km (0.5 km steps, linear interpolation,
//!   [`MOLAR_MASS_RATIO`]); `M/M0 = 1` below 80 km.
//! * Speed of sound `a = sqrt(gamma R* T_M / M0)` (eq. 50).
//! * Dynamic viscosity, Sutherland `mu = beta T^1.5 / (T + S)` (eq. 51) with
//!   the kinetic temperature.
//!
//! # Upper region, 86 km < Z <= 150 km
//! * Kinetic temperature from the four segments of Table 5 / eqs. (25),
//!   (27), (29), (31):
//!   isothermal to 91 km, elliptical 91-110 km, +12 K/km 110-120 km,
//!   exponential approach to `T_inf` = 1000 K above 120 km.
//! * Pressure and density come from the species number-density integration
//!   of the standard (diffusion equations above 86 km, with `f_i` of its
//!   eq. 36 and the flux term of eq. 37). It is done offline by
//!   `scripts/make_ussa76_upper_table.py` and shipped as
//!   `data/ussa76_upper.csv` (0.25 km grid, 86-150 km, 10 significant digits).
//!   That script uses the constants of the `ussa1976` PyPI package but fixes
//!   two departures of the package from the standard (mean molar mass of the
//!   atomic-oxygen mixing term below 100 km, and of the Ar/He background
//!   above 100 km); with them fixed the table reproduces Table I of the
//!   standard at 91/110/120 km within 4e-5 (p) and 8e-5 (rho), while the raw
//!   package is 1.3 % high in p at 120 km.
//! * Interpolation: cubic Hermite on the uniform grid, in `ln p` and in
//!   `ln M` where `M = rho R* T / p` is the mean molar mass (smooth, unlike
//!   `rho`, which inherits the curvature of `T` near 110 km); slopes are
//!   centred finite differences, one-sided at the grid ends and on each side
//!   of 100 km, where the standard switches the mean molar mass of its
//!   N2 and O/O2 equations from M0 to M(N2)
//!   and `ln p` has a slope break. The lookup is O(1); the cubic
//!   coefficients are precomputed once (`OnceLock`). Interpolation error
//!   against the full integration, measured every 13.7 m from 91 to 150 km:
//!   6.7e-7 (p), 6.9e-7 (rho).
//! * Continuity at 86 km: the standard's species densities at 86 km give a
//!   pressure 1.08e-5 and a density 8.1e-6 above the hydrostatic lower
//!   formula at the same altitude (the standard's own step between its
//!   tabulated 86 km number densities and its hydrostatic pressure; the
//!   `ussa1976` package shows it too). The step is removed by adding to
//!   `ln p` and
//!   `ln M` a correction that fades smoothly (smoothstep) from the step at
//!   86 km to zero at 91 km, so p, rho and the speed of sound are continuous
//!   at 86 km to rounding; the kinetic temperature has a residual jump of
//!   -1.0e-4 K (5e-7 relative) between `T_M (M/M0)` = 186.86720 K and the
//!   standard's `T7` = 186.8673 K.
//! * Speed of sound `sqrt(gamma p / rho)` and Sutherland viscosity above
//!   86 km are extensions: the standard defines both only below 86 km.
//!
//! Below sea level the first-layer formulas are used unchanged, as the
//! standard itself does for its tables, which begin at Z = -5 km.
//!
//! Every function is allocation-free and panic-free per call: the embedded
//! table is parsed and validated once; if it were malformed, altitudes above
//! 86 km would return `None` (a unit test checks that it is not).

use crate::math;
use std::sync::OnceLock;

use crate::constants::{EARTH_RADIUS_M, G0_M_S2, GAMMA_AIR};
use crate::limits::ALTITUDE_M;
use crate::tables::CellIndex;

/// Properties of the standard atmosphere at one geometric altitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AtmosphereState {
    /// Kinetic temperature T, K (equals the molecular temperature `T_M`
    /// below 80 km).
    pub temperature_k: f64,
    /// Static pressure, Pa.
    pub pressure_pa: f64,
    /// Mass density, kg/m^3.
    pub density_kg_m3: f64,
    /// Speed of sound, m/s (USSA-1976 eq. 50 below 86 km; `sqrt(gamma p /
    /// rho)` above, an extension).
    pub speed_of_sound_m_s: f64,
    /// Dynamic viscosity (Sutherland, kinetic temperature), Pa s; above
    /// 86 km an extension of the standard.
    pub dynamic_viscosity_pa_s: f64,
}

/// The validity range of the model, [`MIN_ALTITUDE_M`, `MAX_ALTITUDE_M`] (-5 km to
/// 150 km), defined with the other limits in [`crate::limits`].
pub use crate::limits::{MAX_ALTITUDE_M, MIN_ALTITUDE_M};

/// Universal gas constant R*, J/(kmol K) (USSA-1976, NASA-TM-X-74335,
/// Table 2; the 1976 value, not CODATA).
pub const R_STAR_J_KMOL_K: f64 = 8_314.32;
/// Sea-level mean molar mass of air M0, kg/kmol (NASA-TM-X-74335, Table 3).
pub const M0_KG_KMOL: f64 = 28.9644;
/// Sutherland constant beta, kg/(m s K^0.5) (NASA-TM-X-74335, eq. 51).
pub const SUTHERLAND_BETA: f64 = 1.458e-6;
/// Sutherland constant S, K (NASA-TM-X-74335, eq. 51).
pub const SUTHERLAND_S_K: f64 = 110.4;
/// Sea-level temperature T0, K (NASA-TM-X-74335, Table 4).
pub const SEA_LEVEL_TEMPERATURE_K: f64 = 288.15;
/// Sea-level pressure P0, Pa (NASA-TM-X-74335, Table 4).
pub const SEA_LEVEL_PRESSURE_PA: f64 = 101_325.0;
/// Geopotential altitudes H_b of the bases of the seven lower layers, m'
/// (geopotential metres; NASA-TM-X-74335, Table 4). The seventh layer ends
/// at H = 84 852 m', i.e. Z = 86 km.
pub const LAYER_BASE_GEOPOTENTIAL_M: [f64; 7] = [0.0, 11_000.0, 20_000.0, 32_000.0, 47_000.0, 51_000.0, 71_000.0];
/// Molecular-temperature gradients L_b of the seven lower layers, K/m'
/// (NASA-TM-X-74335, Table 4: -6.5, 0, 1.0, 2.8, 0, -2.8, -2.0 K/km').
pub const LAYER_LAPSE_RATE_K_M: [f64; 7] = [-0.0065, 0.0, 0.0010, 0.0028, 0.0, -0.0028, -0.0020];
/// Geometric altitude Z7 separating the lower (hydrostatic, well mixed) and
/// upper (diffusive) regions, m (NASA-TM-X-74335, section 1.2).
pub const Z7_M: f64 = 86_000.0;
/// Geometric altitude of the first entry of [`MOLAR_MASS_RATIO`], m.
pub const MOLAR_MASS_RATIO_BASE_M: f64 = 80_000.0;
/// Geometric altitude step of [`MOLAR_MASS_RATIO`], m.
pub const MOLAR_MASS_RATIO_STEP_M: f64 = 500.0;
/// Molar-mass ratio M/M0 at Z = 80.0, 80.5, ..., 86.0 km (NASA-TM-X-74335,
/// Table 8), linearly interpolated; 1 below 80 km.
pub const MOLAR_MASS_RATIO: [f64; 13] = [
    1.000000, 0.999996, 0.999989, 0.999971, 0.999941, 0.999909, 0.999870, 0.999829, 0.999786, 0.999741, 0.999694,
    0.999641, 0.999579,
];
/// Kinetic temperature of the isothermal segment 86-91 km, T7, K
/// (NASA-TM-X-74335, eq. 25).
pub const T7_K: f64 = 186.8673;
/// Top of the isothermal segment, Z8, m (NASA-TM-X-74335, eq. 25).
pub const Z8_M: f64 = 91_000.0;
/// Centre temperature Tc of the elliptical segment 91-110 km, K
/// (NASA-TM-X-74335, eq. 27).
pub const ELLIPSE_TC_K: f64 = 263.1905;
/// Amplitude A of the elliptical segment, K (NASA-TM-X-74335, eq. 27).
pub const ELLIPSE_A_K: f64 = -76.3232;
/// Semi-axis a of the elliptical segment, m (NASA-TM-X-74335, eq. 27:
/// -19.9429 km).
pub const ELLIPSE_SEMI_AXIS_M: f64 = -19_942.9;
/// Top of the elliptical segment Z9, m (NASA-TM-X-74335, eq. 27).
pub const Z9_M: f64 = 110_000.0;
/// Temperature T9 at Z9, K (NASA-TM-X-74335, eq. 29).
pub const T9_K: f64 = 240.0;
/// Gradient L_K,9 of the linear segment 110-120 km, K/m (NASA-TM-X-74335,
/// eq. 29: 12 K/km).
pub const LK9_K_M: f64 = 0.012;
/// Top of the linear segment Z10, m (NASA-TM-X-74335, eq. 29).
pub const Z10_M: f64 = 120_000.0;
/// Temperature T10 at Z10, K (NASA-TM-X-74335, eq. 31).
pub const T10_K: f64 = 360.0;
/// Exospheric temperature T_inf, K (NASA-TM-X-74335, eq. 31).
pub const T_INF_K: f64 = 1_000.0;
/// Decay constant lambda of the exponential segment, 1/m (NASA-TM-X-74335,
/// eqs. 31/32: 0.01875 /km; lambda = L_K,9 / (T_inf - T10)).
pub const LAMBDA_PER_M: f64 = 0.01875e-3;
/// Altitude, m, at which the standard switches the mean molar mass of its
/// diffusion equations (M0 below, M(N2) or the background mean above;
/// NASA-TM-X-74335, diffusion equations and eq. 36): the only slope break of
/// `ln p` and `ln M`.
const MOLAR_MASS_SWITCH_M: f64 = 100_000.0;
/// Top of the smooth correction removing the standard's 86 km step, m.
const STEP_TAPER_TOP_M: f64 = Z8_M;

/// Upper-region table (z_km, p_Pa, rho_kg_m3), generated by
/// `scripts/make_ussa76_upper_table.py`; see the module documentation.
const UPPER_TABLE_CSV: &str = include_str!("../data/ussa76_upper.csv");

/// g0 M0 / R*, K/m': hydrostatic constant of eqs. (33a)/(33b).
const GMR_K_M: f64 = G0_M_S2 * M0_KG_KMOL / R_STAR_J_KMOL_K;

/// One lower layer with its chained base values.
#[derive(Debug, Clone, Copy)]
struct Layer {
    h_b: f64,
    t_b: f64,
    lapse: f64,
    p_b: f64,
    /// `GMR / L_b` for gradient layers, `GMR / T_b` for isothermal ones.
    c: f64,
}

impl Layer {
    /// Molecular temperature (K) and pressure (Pa) at geopotential `h` (m').
    #[inline]
    fn t_m_and_p(&self, h: f64) -> (f64, f64) {
        let dh = h - self.h_b;
        if self.lapse == 0.0 {
            (self.t_b, self.p_b * math::exp(-self.c * dh))
        } else {
            let t = self.t_b + self.lapse * dh;
            (t, self.p_b * math::powf(self.t_b / t, self.c))
        }
    }
}

/// Cubic per interval, in the local coordinate `t` in [0, 1].
type Cubic = [f64; 4];

#[inline(always)]
fn horner(c: &Cubic, t: f64) -> f64 {
    c[0] + t * (c[1] + t * (c[2] + t * c[3]))
}

#[derive(Debug)]
struct UpperTable {
    z0_m: f64,
    inv_dz: f64,
    last_interval: usize,
    ln_p: Vec<Cubic>,
    ln_m: Vec<Cubic>,
    /// Relative step of the raw table against the lower formulas at 86 km:
    /// (p_table / p_lower - 1, rho_table / rho_lower - 1), before correction.
    /// Kept for the tests and for inspection in a debugger.
    #[allow(dead_code)]
    raw_step_86: (f64, f64),
}

impl UpperTable {
    #[inline]
    fn locate(&self, z: f64) -> (usize, f64) {
        let u = (z - self.z0_m) * self.inv_dz;
        // `as` saturates; u >= 0 for z > Z7.
        let i = (u as usize).min(self.last_interval);
        (i, u - i as f64)
    }

    #[inline]
    fn pressure(&self, z: f64) -> f64 {
        let (i, t) = self.locate(z);
        math::exp(horner(&self.ln_p[i], t))
    }

    #[inline]
    fn state(&self, z: f64) -> AtmosphereState {
        let (i, t) = self.locate(z);
        let p = math::exp(horner(&self.ln_p[i], t));
        let molar_mass = math::exp(horner(&self.ln_m[i], t));
        let temperature = upper_temperature(z);
        let rt_over_m = R_STAR_J_KMOL_K * temperature / molar_mass; // = p / rho
        AtmosphereState {
            temperature_k: temperature,
            pressure_pa: p,
            density_kg_m3: p / rt_over_m,
            speed_of_sound_m_s: (GAMMA_AIR * rt_over_m).sqrt(),
            dynamic_viscosity_pa_s: sutherland(temperature),
        }
    }
}

#[derive(Debug)]
struct Model {
    lower: Lower,
    upper: Result<UpperTable, String>,
    lower_table: LowerTable,
}

/// The closed-form lower region: its seven layers.
#[derive(Debug, Clone, Copy)]
struct Lower {
    layers: [Layer; 7],
}

impl Lower {
    #[inline]
    fn lower_t_m_and_p(&self, z: f64) -> (f64, f64) {
        let h = EARTH_RADIUS_M * z / (EARTH_RADIUS_M + z);
        let mut i = 0;
        while i < 6 && h >= self.layers[i + 1].h_b {
            i += 1;
        }
        self.layers[i].t_m_and_p(h)
    }

    #[inline]
    fn lower_state(&self, z: f64) -> AtmosphereState {
        let (t_m, p) = self.lower_t_m_and_p(z);
        let temperature = t_m * molar_mass_ratio(z);
        AtmosphereState {
            temperature_k: temperature,
            pressure_pa: p,
            density_kg_m3: p * M0_KG_KMOL / (R_STAR_J_KMOL_K * t_m),
            speed_of_sound_m_s: (GAMMA_AIR * R_STAR_J_KMOL_K * t_m / M0_KG_KMOL).sqrt(),
            dynamic_viscosity_pa_s: sutherland(temperature),
        }
    }
}

/// Sutherland's law, Pa s (NASA-TM-X-74335, eq. 51).
#[inline]
fn sutherland(t: f64) -> f64 {
    SUTHERLAND_BETA * t * t.sqrt() / (t + SUTHERLAND_S_K)
}

/// M/M0 at geometric altitude z <= 86 km (Table 8, linear interpolation).
#[inline]
fn molar_mass_ratio(z: f64) -> f64 {
    if z <= MOLAR_MASS_RATIO_BASE_M {
        return 1.0;
    }
    let u = (z - MOLAR_MASS_RATIO_BASE_M) / MOLAR_MASS_RATIO_STEP_M;
    let j = (u as usize).min(MOLAR_MASS_RATIO.len() - 2);
    let f = u - j as f64;
    MOLAR_MASS_RATIO[j] + f * (MOLAR_MASS_RATIO[j + 1] - MOLAR_MASS_RATIO[j])
}

/// Kinetic temperature above 86 km, K (NASA-TM-X-74335, Table 5, eqs. 25,
/// 27, 29, 31).
#[inline]
fn upper_temperature(z: f64) -> f64 {
    if z <= Z8_M {
        T7_K
    } else if z <= Z9_M {
        let x = (z - Z8_M) / ELLIPSE_SEMI_AXIS_M;
        ELLIPSE_TC_K + ELLIPSE_A_K * (1.0 - x * x).sqrt()
    } else if z <= Z10_M {
        T9_K + LK9_K_M * (z - Z9_M)
    } else {
        let xi = (z - Z10_M) * (EARTH_RADIUS_M + Z10_M) / (EARTH_RADIUS_M + z);
        T_INF_K - (T_INF_K - T10_K) * math::exp(-LAMBDA_PER_M * xi)
    }
}

fn build_layers() -> [Layer; 7] {
    let mut layers = [Layer {
        h_b: 0.0,
        t_b: 0.0,
        lapse: 0.0,
        p_b: 0.0,
        c: 0.0,
    }; 7];
    let mut t_b = SEA_LEVEL_TEMPERATURE_K;
    let mut p_b = SEA_LEVEL_PRESSURE_PA;
    for i in 0..7 {
        let lapse = LAYER_LAPSE_RATE_K_M[i];
        let c = if lapse == 0.0 { GMR_K_M / t_b } else { GMR_K_M / lapse };
        layers[i] = Layer {
            h_b: LAYER_BASE_GEOPOTENTIAL_M[i],
            t_b,
            lapse,
            p_b,
            c,
        };
        if i + 1 < 7 {
            let (t_next, p_next) = layers[i].t_m_and_p(LAYER_BASE_GEOPOTENTIAL_M[i + 1]);
            t_b = t_next;
            p_b = p_next;
        }
    }
    layers
}

/// Parsed rows (z_m, p_Pa, rho_kg_m3) of the embedded CSV.
fn parse_upper_csv(text: &str) -> Result<Vec<(f64, f64, f64)>, String> {
    let mut rows = Vec::new();
    for (lineno, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') || line.starts_with("z_km") {
            continue;
        }
        let mut it = line.split(',').map(|s| s.trim().parse::<f64>());
        match (it.next(), it.next(), it.next(), it.next()) {
            (Some(Ok(z)), Some(Ok(p)), Some(Ok(r)), None) => rows.push((z * 1000.0, p, r)),
            _ => return Err(format!("line {}: expected z_km,p_Pa,rho_kg_m3", lineno + 1)),
        }
    }
    Ok(rows)
}

/// Hermite slopes (per unit of the local coordinate) left and right of each
/// node: centred differences, one-sided at the ends and at `kink`.
fn hermite_cubics(f: &[f64], kink: Option<usize>) -> Vec<Cubic> {
    let n = f.len();
    let fwd = |i: usize| 0.5 * (-3.0 * f[i] + 4.0 * f[i + 1] - f[i + 2]);
    let bwd = |i: usize| 0.5 * (3.0 * f[i] - 4.0 * f[i - 1] + f[i - 2]);
    let centred = |i: usize| 0.5 * (f[i + 1] - f[i - 1]);
    // slope used by the interval to the right of node i / left of node i
    let right = |i: usize| {
        if i == 0 || Some(i) == kink {
            fwd(i)
        } else {
            centred(i)
        }
    };
    let left = |i: usize| {
        if i == n - 1 || Some(i) == kink {
            bwd(i)
        } else {
            centred(i)
        }
    };
    (0..n - 1)
        .map(|i| {
            let (f0, f1, m0, m1) = (f[i], f[i + 1], right(i), left(i + 1));
            [f0, m0, 3.0 * (f1 - f0) - 2.0 * m0 - m1, 2.0 * (f0 - f1) + m0 + m1]
        })
        .collect()
}

fn build_upper(layers: &[Layer; 7]) -> Result<UpperTable, String> {
    let rows = parse_upper_csv(UPPER_TABLE_CSV)?;
    let n = rows.len();
    if n < 4 {
        return Err(format!("upper table has {n} rows, need >= 4"));
    }
    let z0 = rows[0].0;
    // spacing from the whole span (exact for the 0.25 km grid: 64 km / 256)
    let dz = (rows[n - 1].0 - z0) / (n - 1) as f64;
    if (z0 - Z7_M).abs() > 1e-3 || dz.is_nan() || dz <= 0.0 {
        return Err("upper table must start at 86 km with increasing z".into());
    }
    for (i, &(z, p, r)) in rows.iter().enumerate() {
        if (z - (z0 + i as f64 * dz)).abs() > 1e-3 {
            return Err(format!("upper table row {i}: z = {z} m is off the uniform grid"));
        }
        if !(p > 0.0 && r > 0.0 && p.is_finite() && r.is_finite()) {
            return Err(format!("upper table row {i}: p and rho must be positive"));
        }
        if i > 0 && p >= rows[i - 1].1 {
            return Err(format!("upper table row {i}: pressure not decreasing"));
        }
    }
    if z0 + (n - 1) as f64 * dz < MAX_ALTITUDE_M - 1e-3 {
        return Err("upper table ends below MAX_ALTITUDE_M".into());
    }
    let z_node = |i: usize| Z7_M + i as f64 * dz;

    // Lower-region values at 86 km, to which the table is joined.
    let low = Lower { layers: *layers }.lower_state(Z7_M);
    let mut ln_p: Vec<f64> = rows.iter().map(|r| math::ln(r.1)).collect();
    let mut ln_m: Vec<f64> = rows
        .iter()
        .enumerate()
        .map(|(i, r)| math::ln(r.2 * R_STAR_J_KMOL_K * upper_temperature(z_node(i)) / r.1))
        .collect();
    let raw_step_86 = (rows[0].1 / low.pressure_pa - 1.0, rows[0].2 / low.density_kg_m3 - 1.0);
    // Smoothstep correction: the full step at 86 km, zero (with zero slope)
    // at 91 km.
    let d_ln_p = math::ln(low.pressure_pa) - ln_p[0];
    let d_ln_m = math::ln(low.density_kg_m3 * R_STAR_J_KMOL_K * T7_K / low.pressure_pa) - ln_m[0];
    for i in 0..n {
        let s = (z_node(i) - Z7_M) / (STEP_TAPER_TOP_M - Z7_M);
        if s >= 1.0 {
            break;
        }
        let w = 1.0 - s * s * (3.0 - 2.0 * s);
        ln_p[i] += d_ln_p * w;
        ln_m[i] += d_ln_m * w;
    }
    let k = (MOLAR_MASS_SWITCH_M - Z7_M) / dz;
    let kink = if (k - k.round()).abs() < 1e-9 && k >= 2.0 && (k as usize) + 2 < n {
        Some(k.round() as usize)
    } else {
        None
    };
    Ok(UpperTable {
        z0_m: Z7_M,
        inv_dz: 1.0 / dz,
        last_interval: n - 2,
        ln_p: hermite_cubics(&ln_p, kink),
        ln_m: hermite_cubics(&ln_m, kink),
        raw_step_86,
    })
}

fn model() -> &'static Model {
    static MODEL: OnceLock<Model> = OnceLock::new();
    MODEL.get_or_init(|| {
        let layers = build_layers();
        let upper = build_upper(&layers);
        let lower_table = LowerTable::new(&layers);
        Model {
            lower: Lower { layers },
            upper,
            lower_table,
        }
    })
}

// ---------------------------------------------------------------------------------------
// The lower region tabulated, for the trajectory's hot loop

/// Cell width of the tabulated lower region ([`us76_tabulated`]), m: cubic Hermite
/// interpolation over 100 m of quantities that vary on the 6-8 km scale height is
/// accurate to about (100 m / 6.3 km)^4 / 384 = 2e-10 relative (the test measures it).
pub const LOWER_TABLE_STEP_M: f64 = 100.0;

/// The quantities of the lower region tabulated per cell, in [`AtmosphereState`] order:
/// T, p, rho, a, mu.
const TABULATED: usize = 5;

/// The lower region (-5 to 86 km) as cubics in the geometric altitude: cells of
/// [`LOWER_TABLE_STEP_M`] on the grid from `MIN_ALTITUDE_M`, cut also at the layer bases
/// (where the temperature gradient, hence every curvature, jumps), each a cubic
/// Hermite interpolant of the closed-form values and their exact derivatives at its ends
/// (one-sided: those of the cell's own layer and molar-mass interval).
#[derive(Debug)]
struct LowerTable {
    /// Cell edges, m (increasing; the last is Z7).
    edges: Vec<f64>,
    /// O(1) search of `edges`.
    index: CellIndex,
    /// 1 / width of each cell, 1/m.
    inv_width: Vec<f64>,
    /// Per cell, the cubic of each tabulated quantity in the local coordinate u in [0, 1].
    cubics: Vec<[Cubic; TABULATED]>,
}

/// The closed-form lower state [T, p, rho, a, mu] at geometric altitude z in layer
/// `layer` and molar-mass interval `j` (None below 80 km), and its derivatives d/dz
/// (the layer's and the interval's formulas, also slightly beyond their ends).
fn lower_state_and_slopes(layer: &Layer, j: Option<usize>, z: f64) -> ([f64; TABULATED], [f64; TABULATED]) {
    let r = EARTH_RADIUS_M / (EARTH_RADIUS_M + z);
    let h = EARTH_RADIUS_M * z / (EARTH_RADIUS_M + z);
    let dh_dz = r * r;
    let (t_m, p) = layer.t_m_and_p(h);
    let dt_m = layer.lapse * dh_dz;
    let (mmr, dmmr) = match j {
        None => (1.0, 0.0),
        Some(j) => {
            let slope = (MOLAR_MASS_RATIO[j + 1] - MOLAR_MASS_RATIO[j]) / MOLAR_MASS_RATIO_STEP_M;
            (
                MOLAR_MASS_RATIO[j] + slope * (z - (MOLAR_MASS_RATIO_BASE_M + j as f64 * MOLAR_MASS_RATIO_STEP_M)),
                slope,
            )
        }
    };
    let t = t_m * mmr;
    let dt = dt_m * mmr + t_m * dmmr;
    let rho = p * M0_KG_KMOL / (R_STAR_J_KMOL_K * t_m);
    let a = (GAMMA_AIR * R_STAR_J_KMOL_K * t_m / M0_KG_KMOL).sqrt();
    let mu = sutherland(t);
    let dp = -p * GMR_K_M / t_m * dh_dz; // hydrostatic, eq. (33) differentiated
    let drho = rho * (dp / p - dt_m / t_m);
    let da = 0.5 * a * dt_m / t_m;
    let dmu = mu * (1.5 / t - 1.0 / (t + SUTHERLAND_S_K)) * dt;
    ([t, p, rho, a, mu], [dt, dp, drho, da, dmu])
}

impl LowerTable {
    fn new(layers: &[Layer; 7]) -> Self {
        let z_of_h = |h: f64| EARTH_RADIUS_M * h / (EARTH_RADIUS_M - h);
        let n = ((Z7_M - MIN_ALTITUDE_M) / LOWER_TABLE_STEP_M).round() as usize;
        let mut edges: Vec<f64> = (0..=n)
            .map(|k| MIN_ALTITUDE_M + k as f64 * LOWER_TABLE_STEP_M)
            .collect();
        edges.extend(LAYER_BASE_GEOPOTENTIAL_M[1..].iter().map(|&h| z_of_h(h)));
        edges.sort_by(|a, b| a.total_cmp(b));
        edges.dedup_by(|a, b| (*a - *b).abs() < 1e-6);
        let mut t = LowerTable {
            index: CellIndex::new(&edges),
            inv_width: Vec::new(),
            cubics: Vec::new(),
            edges: Vec::new(),
        };
        for w in edges.windows(2) {
            let (z0, z1) = (w[0], w[1]);
            let mid = 0.5 * (z0 + z1);
            let h_mid = EARTH_RADIUS_M * mid / (EARTH_RADIUS_M + mid);
            let layer = &layers[layers.iter().rposition(|l| h_mid >= l.h_b).unwrap_or(0)];
            let j = (mid > MOLAR_MASS_RATIO_BASE_M).then(|| {
                (((mid - MOLAR_MASS_RATIO_BASE_M) / MOLAR_MASS_RATIO_STEP_M) as usize).min(MOLAR_MASS_RATIO.len() - 2)
            });
            let width = z1 - z0;
            let (f0, d0) = lower_state_and_slopes(layer, j, z0);
            let (f1, d1) = lower_state_and_slopes(layer, j, z1);
            t.cubics.push(std::array::from_fn(|q| {
                let (m0, m1) = (d0[q] * width, d1[q] * width);
                [
                    f0[q],
                    m0,
                    3.0 * (f1[q] - f0[q]) - 2.0 * m0 - m1,
                    2.0 * (f0[q] - f1[q]) + m0 + m1,
                ]
            }));
            t.inv_width.push(1.0 / width);
        }
        t.edges = edges;
        t
    }

    /// The state at z in [MIN_ALTITUDE_M, Z7_M].
    #[inline]
    fn state(&self, z: f64) -> AtmosphereState {
        let last = self.cubics.len() - 1;
        let i = if z >= self.edges[last + 1] {
            last
        } else {
            self.index.cell(&self.edges, z.max(self.edges[0]))
        };
        let u = (z - self.edges[i]) * self.inv_width[i];
        let c = &self.cubics[i];
        AtmosphereState {
            temperature_k: horner(&c[0], u),
            pressure_pa: horner(&c[1], u),
            density_kg_m3: horner(&c[2], u),
            speed_of_sound_m_s: horner(&c[3], u),
            dynamic_viscosity_pa_s: horner(&c[4], u),
        }
    }
}

/// How a caller evaluates the standard atmosphere.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Evaluation {
    /// [`us76`]: the closed form below 86 km.
    ClosedForm,
    /// [`us76_tabulated`]: its tabulation below 86 km.
    Tabulated,
}

impl Evaluation {
    /// The state at geometric altitude z (None outside the model's range).
    #[inline]
    pub fn state(self, z: f64) -> Option<AtmosphereState> {
        match self {
            Evaluation::ClosedForm => us76(z),
            Evaluation::Tabulated => us76_tabulated(z),
        }
    }
}

/// The properties of the standard atmosphere that a flight condition needs (Mach number,
/// unit Reynolds number and dynamic pressure): density, speed of sound, viscosity.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlowProperties {
    /// Mass density, kg/m^3.
    pub density_kg_m3: f64,
    /// Speed of sound, m/s.
    pub speed_of_sound_m_s: f64,
    /// Dynamic viscosity, Pa s.
    pub dynamic_viscosity_pa_s: f64,
}

impl From<AtmosphereState> for FlowProperties {
    #[inline(always)]
    fn from(a: AtmosphereState) -> Self {
        FlowProperties {
            density_kg_m3: a.density_kg_m3,
            speed_of_sound_m_s: a.speed_of_sound_m_s,
            dynamic_viscosity_pa_s: a.dynamic_viscosity_pa_s,
        }
    }
}

/// A caller's view of the tabulated lower region that remembers the cell of its last
/// lookup: a caller whose altitude moves by a small part of a [`LOWER_TABLE_STEP_M`] cell
/// per call (the 6-DOF model's Runge-Kutta stages) skips the cell search, and evaluates
/// only the three cubics of [`FlowProperties`] (not the temperature and the pressure).
/// The values are those of [`us76_tabulated`], bit for bit (the same cell, the same
/// cubics; test `cursor_is_the_tabulation_bit_for_bit`).
#[derive(Debug, Default, Clone)]
pub struct TabulatedCursor {
    cell: std::cell::Cell<usize>,
}

impl TabulatedCursor {
    /// [`us76_tabulated`]'s density, speed of sound and viscosity at geometric altitude z
    /// (None outside the model's range).
    #[inline]
    pub fn flow(&self, geometric_altitude_m: f64) -> Option<FlowProperties> {
        let z = geometric_altitude_m;
        if !(MIN_ALTITUDE_M..=MAX_ALTITUDE_M).contains(&z) {
            return None;
        }
        if z > Z7_M {
            return us76(z).map(FlowProperties::from);
        }
        let (c, u) = self.lower_cell(z);
        Some(FlowProperties {
            density_kg_m3: horner(&c[2], u),
            speed_of_sound_m_s: horner(&c[3], u),
            dynamic_viscosity_pa_s: horner(&c[4], u),
        })
    }

    /// [`us76_tabulated`] at geometric altitude z, bit for bit.
    #[inline]
    pub fn state(&self, geometric_altitude_m: f64) -> Option<AtmosphereState> {
        let z = geometric_altitude_m;
        if !(MIN_ALTITUDE_M..=MAX_ALTITUDE_M).contains(&z) {
            return None;
        }
        if z > Z7_M {
            return us76(z);
        }
        let (c, u) = self.lower_cell(z);
        Some(AtmosphereState {
            temperature_k: horner(&c[0], u),
            pressure_pa: horner(&c[1], u),
            density_kg_m3: horner(&c[2], u),
            speed_of_sound_m_s: horner(&c[3], u),
            dynamic_viscosity_pa_s: horner(&c[4], u),
        })
    }

    /// The cubics of the lower table's cell of z (MIN_ALTITUDE_M <= z <= Z7_M) and the local
    /// coordinate: the cell `LowerTable::state` picks (the last one from its upper edge on,
    /// else the largest i with edges[i] <= max(z, edges[0])), the remembered one when z is in it.
    #[inline(always)]
    fn lower_cell(&self, z: f64) -> (&'static [Cubic; TABULATED], f64) {
        let t = &model().lower_table;
        let (edges, last) = (&t.edges, t.cubics.len() - 1);
        let i = if z >= edges[last + 1] {
            last
        } else {
            let zc = z.max(edges[0]);
            let i = self.cell.get();
            if i <= last && edges[i] <= zc && zc < edges[i + 1] {
                i
            } else {
                let i = t.index.cell(edges, zc);
                self.cell.set(i);
                i
            }
        };
        (&t.cubics[i], (z - edges[i]) * t.inv_width[i])
    }
}

/// [`us76`] with the lower region (below 86 km) from its tabulation: cubic Hermite
/// interpolants of the closed form on [`LOWER_TABLE_STEP_M`] cells (cut at the layer bases),
/// within 1e-9 relative of it (test `tabulated_lower_region_is_the_closed_form`) at a
/// fraction of its cost (no pow or exp per call). Above 86 km it is [`us76`]. The
/// trajectory of the default scheme uses it (the `scheme` module).
#[inline]
pub fn us76_tabulated(geometric_altitude_m: f64) -> Option<AtmosphereState> {
    let z = geometric_altitude_m;
    if !(MIN_ALTITUDE_M..=MAX_ALTITUDE_M).contains(&z) {
        return None;
    }
    if z <= Z7_M {
        Some(model().lower_table.state(z))
    } else {
        us76(z)
    }
}

/// U.S. Standard Atmosphere 1976 at a geometric altitude (m).
///
/// Valid for `MIN_ALTITUDE_M <= z <= MAX_ALTITUDE_M` (-5 km to 150 km);
/// returns `None` for NaN or outside that range. Never panics, never
/// allocates (after the one-time table set-up on first call).
///
/// Below 86 km: closed-form USSA-1976 (eqs. 18, 23, 33a/33b, 42, 50, 51 and
/// Table 8). Above: analytic kinetic temperature (Table 5), tabulated and
/// interpolated p and rho of the species integration (eqs. 36, 37); see the
/// module documentation for accuracy and for the extensions of speed of sound
/// and viscosity above 86 km.
#[inline]
pub fn us76(geometric_altitude_m: f64) -> Option<AtmosphereState> {
    let z = geometric_altitude_m;
    if !(MIN_ALTITUDE_M..=MAX_ALTITUDE_M).contains(&z) {
        return None; // also NaN
    }
    let m = model();
    if z <= Z7_M {
        Some(m.lower.lower_state(z))
    } else {
        m.upper.as_ref().ok().map(|u| u.state(z))
    }
}

/// [`us76`] with an error naming `altitude_m` and the valid range instead of `None`.
pub fn us76_checked(geometric_altitude_m: f64) -> crate::Result<AtmosphereState> {
    ALTITUDE_M.check(geometric_altitude_m)?;
    us76(geometric_altitude_m).ok_or_else(|| {
        crate::CoreError::invalid(
            "altitude_m",
            geometric_altitude_m,
            "an altitude the model covers (its upper table failed to load)",
        )
    })
}

/// Static pressure of [`us76`] only, Pa, same validity (`None` for NaN or
/// outside [`MIN_ALTITUDE_M`, `MAX_ALTITUDE_M`]); used for the parachute
/// pressure switch. Bit-identical to `us76(z).map(|s| s.pressure_pa)`.
#[inline]
pub fn pressure_pa(geometric_altitude_m: f64) -> Option<f64> {
    let z = geometric_altitude_m;
    if !(MIN_ALTITUDE_M..=MAX_ALTITUDE_M).contains(&z) {
        return None;
    }
    let m = model();
    if z <= Z7_M {
        Some(m.lower.lower_t_m_and_p(z).1)
    } else {
        m.upper.as_ref().ok().map(|u| u.pressure(z))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const CHECKPOINTS_CSV: &str = include_str!("../data/ussa76_checkpoints.csv");

    fn rel(a: f64, b: f64) -> f64 {
        (a / b - 1.0).abs()
    }

    fn z_from_h(h: f64) -> f64 {
        EARTH_RADIUS_M * h / (EARTH_RADIUS_M - h)
    }

    /// The cursor returns the tabulation's values bit for bit, whatever the order of the
    /// altitudes (steps within a cell, across cells and layer bases, jumps, the region's
    /// ends and outside it): it fails if a remembered cell is used outside its edges.
    #[test]
    fn cursor_is_the_tabulation_bit_for_bit() {
        let cursor = TabulatedCursor::default();
        let mut zs: Vec<f64> = (0..20_000).map(|k| 91_000.0 - k as f64 * 4.7).collect();
        zs.extend(LAYER_BASE_GEOPOTENTIAL_M.iter().map(|&h| z_from_h(h)));
        zs.extend([
            MIN_ALTITUDE_M,
            MIN_ALTITUDE_M - 1.0,
            Z7_M,
            Z7_M + 1e-9,
            30_000.0,
            100.0,
            100.0 + 1e-12,
            99.99999,
            MAX_ALTITUDE_M,
            f64::NAN,
            11_019.0,
            50.0,
        ]);
        let mut state = 12345u64;
        for _ in 0..5000 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            zs.push(MIN_ALTITUDE_M + (state >> 11) as f64 / (1u64 << 53) as f64 * (Z7_M - MIN_ALTITUDE_M + 2000.0));
        }
        for &z in &zs {
            let a = us76_tabulated(z);
            let bits = |f: Option<FlowProperties>| {
                f.map(|f| {
                    [
                        f.density_kg_m3.to_bits(),
                        f.speed_of_sound_m_s.to_bits(),
                        f.dynamic_viscosity_pa_s.to_bits(),
                    ]
                })
            };
            assert_eq!(bits(a.map(FlowProperties::from)), bits(cursor.flow(z)), "altitude {z}");
            let all = |s: Option<AtmosphereState>| {
                s.map(|s| {
                    [
                        s.temperature_k,
                        s.pressure_pa,
                        s.density_kg_m3,
                        s.speed_of_sound_m_s,
                        s.dynamic_viscosity_pa_s,
                    ]
                    .map(f64::to_bits)
                })
            };
            assert_eq!(all(a), all(cursor.state(z)), "altitude {z}");
        }
    }

    #[test]
    fn embedded_upper_table_is_valid() {
        let upper = model().upper.as_ref().expect("embedded upper table must parse");
        assert_eq!(upper.ln_p.len(), 256);
        let (dp, drho) = upper.raw_step_86;
        println!("raw 86 km step of the standard: p {dp:+.3e}, rho {drho:+.3e}");
        assert!(dp.abs() < 5e-5 && drho.abs() < 5e-5, "raw step {dp} {drho}");
    }

    /// NASA-TM-X-74335 Table I checkpoints. Tolerances: p is printed with 5
    /// significant digits (rounding <= 5e-5 relative), so 1e-4; rho with 4-5
    /// digits (rounding <= 5e-4), so 1e-3; T with 5 digits (186.87 is
    /// 186.8673 rounded, 1.4e-5), so 1e-4. Rows below 86 km are the layer
    /// bases, exact in geopotential H (whole kilometres) while their printed
    /// Z is rounded to 1 m (worth up to 6e-5 in p), so Z is taken from H when
    /// H is a whole kilometre.
    #[test]
    fn matches_ussa76_checkpoints() {
        let mut worst = [0.0f64; 3];
        let mut count = 0;
        for line in CHECKPOINTS_CSV.lines() {
            if line.starts_with('#') || line.starts_with("z_km") || line.trim().is_empty() {
                continue;
            }
            let f: Vec<&str> = line.split(',').collect();
            let z_km: f64 = f[0].parse().unwrap();
            let h_km: f64 = f[1].parse().unwrap();
            let (t, p, rho): (f64, f64, f64) = (f[2].parse().unwrap(), f[3].parse().unwrap(), f[4].parse().unwrap());
            let z = if z_km < 86.0 && (h_km - h_km.round()).abs() < 1e-12 {
                z_from_h(h_km * 1000.0)
            } else {
                z_km * 1000.0
            };
            let s = us76(z).unwrap();
            let e = [
                rel(s.temperature_k, t),
                rel(s.pressure_pa, p),
                rel(s.density_kg_m3, rho),
            ];
            println!("z = {z:9.1} m  dT {:.1e}  dp {:.1e}  drho {:.1e}", e[0], e[1], e[2]);
            assert!(e[0] < 1e-4, "T at {z} m: {} vs {t}", s.temperature_k);
            assert!(e[1] < 1e-4, "p at {z} m: {} vs {p}", s.pressure_pa);
            assert!(e[2] < 1e-3, "rho at {z} m: {} vs {rho}", s.density_kg_m3);
            for k in 0..3 {
                worst[k] = worst[k].max(e[k]);
            }
            count += 1;
        }
        assert_eq!(count, 11);
        println!("worst: T {:.2e} p {:.2e} rho {:.2e}", worst[0], worst[1], worst[2]);
    }

    /// USSA-1976 Table I above 86 km as transcribed (p/P0 to 5 digits, rho/rho0
    /// to 4 digits) in the `atmos76` module of Public Domain Aeronautical
    /// Software (R. Carmichael, `DELTA_TABLE` / `SIGMA_TABLE`), an independent
    /// check of the upper table (the raw `ussa1976` package fails it by up to
    /// 2.4 % at 150 km). Tolerances from the printed digits: 1e-4 (p), 1e-3
    /// (rho, 4 digits round to <= 6e-4 here).
    #[test]
    fn matches_table_i_above_86_km() {
        let cases: [(f64, f64, f64); 10] = [
            (86.0, 3.6850e-6, 5.680e-6),
            (93.0, 1.0660e-6, 1.632e-6),
            (100.0, 3.1593e-7, 4.575e-7),
            (107.0, 1.0611e-7, 1.341e-7),
            (114.0, 4.3892e-8, 4.061e-8),
            (121.0, 2.3095e-8, 1.614e-8),
            (128.0, 1.3997e-8, 7.932e-9),
            (135.0, 9.2345e-9, 4.461e-9),
            (142.0, 6.4440e-9, 2.741e-9),
            (150.0, 4.4828e-9, 1.694e-9),
        ];
        for (z_km, delta, sigma) in cases {
            let s = us76(z_km * 1000.0).unwrap();
            let (ep, er) = (
                rel(s.pressure_pa, delta * 101_325.0),
                rel(s.density_kg_m3, sigma * 1.2250),
            );
            assert!(ep < 1e-4, "p at {z_km} km: {ep:.1e}");
            assert!(er < 1e-3, "rho at {z_km} km: {er:.1e}");
        }
    }

    #[test]
    fn layer_base_pressures_match_table_4() {
        // NASA-TM-X-74335 Table 4, P_b (Pa), printed to 5-6 digits.
        let pb = [101_325.0, 22_632.06, 5_474.889, 868.0187, 110.9063, 66.93887, 3.956420];
        let layers = build_layers();
        for (l, &p) in layers.iter().zip(pb.iter()) {
            assert!(rel(l.p_b, p) < 2e-6, "{} vs {}", l.p_b, p);
        }
    }

    #[test]
    fn sea_level_published_values() {
        let s = us76(0.0).unwrap();
        assert_eq!(s.temperature_k, 288.15);
        assert_eq!(s.pressure_pa, 101_325.0);
        assert!(rel(s.density_kg_m3, 1.2250) < 1e-5);
        assert!(
            (s.speed_of_sound_m_s - 340.294).abs() < 5e-4,
            "{}",
            s.speed_of_sound_m_s
        );
        assert!(
            (s.dynamic_viscosity_pa_s - 1.7894e-5).abs() < 5e-10,
            "{}",
            s.dynamic_viscosity_pa_s
        );
    }

    #[test]
    fn kinetic_temperature_80_to_86_km() {
        // T = T_M * M/M0 at the Table 8 nodes; T_M from the layer formula.
        for (j, ratio) in MOLAR_MASS_RATIO.iter().enumerate() {
            let z = MOLAR_MASS_RATIO_BASE_M + j as f64 * MOLAR_MASS_RATIO_STEP_M;
            let h = EARTH_RADIUS_M * z / (EARTH_RADIUS_M + z);
            let t_m = 214.65 - 0.002 * (h - 71_000.0);
            let s = us76(z).unwrap();
            assert!(rel(s.temperature_k, t_m * ratio) < 1e-12);
            // density and speed of sound use T_M, not T
            assert!(rel(s.density_kg_m3, s.pressure_pa * M0_KG_KMOL / (R_STAR_J_KMOL_K * t_m)) < 1e-12);
        }
        assert!(rel(us76(86_000.0).unwrap().temperature_k, T7_K) < 1e-6);
    }

    #[test]
    fn upper_temperature_segments() {
        // Table I (5 digits) and the segment definitions.
        let cases = [
            (91e3, 186.8673),
            (100e3, 195.08),
            (110e3, 240.00),
            (120e3, 360.00),
            (130e3, 469.27),
        ];
        for (z, t) in cases {
            assert!(rel(us76(z).unwrap().temperature_k, t) < 5e-5, "T({z})");
        }
        // continuity of T at the segment joins
        for z in [Z8_M, Z9_M, Z10_M] {
            let a = us76(z).unwrap().temperature_k;
            let b = us76(z + 1e-6).unwrap().temperature_k;
            assert!(rel(a, b) < 2e-6, "T jump at {z}: {a} {b}");
        }
    }

    /// Points between table nodes, from the full species integration
    /// (`upper_atmosphere` of scripts/make_ussa76_upper_table.py, 5 m
    /// Simpson): the interpolation must stay within 1e-5 (above 91 km) or
    /// 5e-5 (86-91 km, where the 86 km step correction of <= 1.1e-5 acts).
    #[test]
    fn interpolation_between_table_nodes() {
        let cases: [(f64, f64, f64); 14] = [
            (86125.0, 3.6517762590e-01, 6.8048259475e-06),
            (90875.0, 1.5724558579e-01, 2.9240624204e-06),
            (95625.0, 6.8086056574e-02, 1.2439504251e-06),
            (99875.0, 3.2695871105e-02, 5.7331750666e-07),
            (100125.0, 3.1361624266e-02, 5.4813989164e-07),
            (104375.0, 1.5930897371e-02, 2.5928839079e-07),
            (109875.0, 7.2204615432e-03, 9.9325640474e-08),
            (110125.0, 6.9900330412e-03, 9.4871352611e-08),
            (115375.0, 3.8612708249e-03, 4.0630465907e-08),
            (119875.0, 2.5646355706e-03, 2.2556087024e-08),
            (120125.0, 2.5121188956e-03, 2.1892984971e-08),
            (121920.0, 2.1769153990e-03, 1.7821912684e-08),
            (135625.0, 9.0429740018e-04, 5.2161819999e-09),
            (149875.0, 4.5665271913e-04, 2.0902348454e-09),
        ];
        for (z, p, rho) in cases {
            let s = us76(z).unwrap();
            let tol = if z < STEP_TAPER_TOP_M { 5e-5 } else { 1e-5 };
            assert!(rel(s.pressure_pa, p) < tol, "p({z}) {} vs {p}", s.pressure_pa);
            assert!(rel(s.density_kg_m3, rho) < tol, "rho({z}) {} vs {rho}", s.density_kg_m3);
        }
    }

    #[test]
    fn continuous_at_86_km() {
        let a = us76(Z7_M).unwrap();
        let b = us76(Z7_M * (1.0 + f64::EPSILON)).unwrap();
        let jumps = [
            rel(b.temperature_k, a.temperature_k),
            rel(b.pressure_pa, a.pressure_pa),
            rel(b.density_kg_m3, a.density_kg_m3),
            rel(b.speed_of_sound_m_s, a.speed_of_sound_m_s),
            rel(b.dynamic_viscosity_pa_s, a.dynamic_viscosity_pa_s),
        ];
        println!(
            "86 km jumps: T {:.2e}, p {:.2e}, rho {:.2e}, a {:.2e}, mu {:.2e}",
            jumps[0], jumps[1], jumps[2], jumps[3], jumps[4]
        );
        assert!(jumps[0] < 1e-6, "T jump {}", jumps[0]);
        for j in &jumps[1..4] {
            assert!(*j < 1e-9, "jump {j}");
        }
        assert!(jumps[4] < 1e-6);
    }

    #[test]
    fn pressure_and_density_decrease_monotonically() {
        let mut prev = us76(MIN_ALTITUDE_M).unwrap();
        let mut z = MIN_ALTITUDE_M;
        while z < MAX_ALTITUDE_M {
            z = (z + 1.0).min(MAX_ALTITUDE_M);
            let s = us76(z).unwrap();
            assert!(s.pressure_pa < prev.pressure_pa, "p not decreasing at {z}");
            assert!(s.density_kg_m3 < prev.density_kg_m3, "rho not decreasing at {z}");
            prev = s;
        }
        // and finely across the 86 km join
        let mut prev = pressure_pa(Z7_M - 0.5).unwrap();
        for k in 1..=1000 {
            let p = pressure_pa(Z7_M - 0.5 + k as f64 * 1e-3).unwrap();
            assert!(p < prev, "p not decreasing at {}", Z7_M - 0.5 + k as f64 * 1e-3);
            prev = p;
        }
    }

    #[test]
    fn none_outside_range_and_for_nan() {
        for z in [
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            MIN_ALTITUDE_M - 1e-6,
            MAX_ALTITUDE_M + 1e-6,
            -1e9,
            1e9,
        ] {
            assert!(us76(z).is_none(), "{z}");
            assert!(pressure_pa(z).is_none(), "{z}");
        }
        assert!(us76(MIN_ALTITUDE_M).is_some());
        assert!(us76(MAX_ALTITUDE_M).is_some());
        let low = us76(MIN_ALTITUDE_M).unwrap();
        assert!(low.temperature_k > 288.15 && low.pressure_pa > 101_325.0);
    }

    #[test]
    fn pressure_pa_matches_us76() {
        let mut z = MIN_ALTITUDE_M;
        while z <= MAX_ALTITUDE_M {
            assert_eq!(pressure_pa(z), us76(z).map(|s| s.pressure_pa), "{z}");
            z += 137.3;
        }
    }

    #[test]
    fn all_fields_finite_and_positive() {
        let mut z = MIN_ALTITUDE_M;
        while z <= MAX_ALTITUDE_M {
            let s = us76(z).unwrap();
            for v in [
                s.temperature_k,
                s.pressure_pa,
                s.density_kg_m3,
                s.speed_of_sound_m_s,
                s.dynamic_viscosity_pa_s,
            ] {
                assert!(v.is_finite() && v > 0.0, "{z}: {s:?}");
            }
            z += 50.0;
        }
    }

    #[test]
    fn tabulated_lower_region_is_the_closed_form() {
        // every 7.3 m from -5 km to 150 km, and either side of each layer base
        let z_of_h = |h: f64| EARTH_RADIUS_M * h / (EARTH_RADIUS_M - h);
        let mut zs: Vec<f64> = (0..)
            .map(|k| MIN_ALTITUDE_M + 7.3 * k as f64)
            .take_while(|&z| z <= MAX_ALTITUDE_M)
            .collect();
        for &h in &LAYER_BASE_GEOPOTENTIAL_M[1..] {
            zs.extend([z_of_h(h) - 1e-3, z_of_h(h), z_of_h(h) + 1e-3]);
        }
        zs.extend([MIN_ALTITUDE_M, Z7_M, MAX_ALTITUDE_M]);
        let mut worst = [0.0f64; 5];
        for z in zs {
            let (a, b) = (us76(z).unwrap(), us76_tabulated(z).unwrap());
            let pairs = [
                (a.temperature_k, b.temperature_k),
                (a.pressure_pa, b.pressure_pa),
                (a.density_kg_m3, b.density_kg_m3),
                (a.speed_of_sound_m_s, b.speed_of_sound_m_s),
                (a.dynamic_viscosity_pa_s, b.dynamic_viscosity_pa_s),
            ];
            for (k, (x, y)) in pairs.into_iter().enumerate() {
                worst[k] = worst[k].max((y / x - 1.0).abs());
            }
        }
        println!("tabulated lower region, worst relative error [T, p, rho, a, mu]: {worst:?}");
        assert!(worst.iter().all(|&e| e < 1e-9), "{worst:?}");
        assert!(us76_tabulated(MIN_ALTITUDE_M - 1.0).is_none() && us76_tabulated(f64::NAN).is_none());
    }
}
