//! The sampler's arithmetic: the inverse CDFs that map a uniform u in (0, 1) to a
//! dispersed parameter (docs/dispersions.md), the normal distribution's functions they
//! need, and the c.g. offset's components.
//!
//! The uniforms are drawn by the Python layer (NumPy's PCG64: integer operations and an
//! exact conversion to a double); from them on, a sample's inputs are computed here,
//! with [`crate::math`] for every elementary function, so that a seed gives the same bits
//! on every machine (docs/distributed.md, "Reproducibility").
//!
//! - [`normal_quantile`]: Phi^-1(p) by Wichura's algorithm AS 241 (PPND16: *Applied
//!   Statistics* 37 (1988) 477-484), rational approximations of degree 7 on
//!   |p - 1/2| <= 0.425 and in r = sqrt(-ln min(p, 1 - p)) on r <= 5 and r > 5, relative
//!   error about 1e-16; [`normal_quantile_of_log`] the same from ln p (for p below the
//!   smallest double and for 1 - p from ln p without cancellation), polished by Newton's
//!   method in log space beyond r = [`NEWTON_POLISH_R`], where AS 241 was not fitted.
//! - [`normal_cdf`], [`log_normal_cdf`]: Phi(x) from erfc and ln Phi(x) from erfc, its
//!   complement, or the asymptotic series of Mills' ratio (Abramowitz & Stegun 26.2.12)
//!   below x = [`LOG_CDF_ASYMPTOTIC_X`], so that ln Phi keeps its precision in far tails.
//! - [`truncated_normal_quantile`]: the inverse CDF of N(0, 1) truncated to [a, b], in log
//!   space as SciPy's `truncnorm.ppf` (the mass on [a, b] as ln(Phi(b) - Phi(a)) from
//!   ln Phi(b) and ln Phi(a)): x = Phi^-1(Phi(a) + q mass) when x lies below 0, and from the
//!   complement Phi_c(x) = Phi_c(b) + (1 - q) mass when it lies above, so that neither end
//!   loses precision to the cancellation of 1 - Phi.
//! - [`Distribution::quantile`]: the six distributions of a dispersion specification.
//! - [`cg_offset_components`], [`cg_offset_polar`]: the c.g. offset's (dy, dz) from its
//!   magnitude and angle (measured from body z toward body y) and back.

use crate::error::{CoreError, Result};
use crate::math;
use serde::Deserialize;

/// |p - 1/2| up to which AS 241's central approximation is used (`split1`).
const SPLIT1: f64 = 0.425;
/// r = sqrt(-ln p) up to which its intermediate tail approximation is used (`split2`).
const SPLIT2: f64 = 5.0;
/// SPLIT1^2 (`const1`): the central approximation's variable is CONST1 - (p - 1/2)^2.
const CONST1: f64 = 0.180625;
/// The intermediate tail approximation's variable is r - CONST2 (`const2`).
const CONST2: f64 = 1.6;
/// ln(1/2 - SPLIT1) = ln 0.075: below it ln p takes the lower tail.
const LN_LOWER_TAIL: f64 = -2.5902671654458267;
/// r beyond which [`normal_quantile_of_log`] polishes AS 241 by Newton's method (p below
/// about e^-676 = 1e-294: Wichura fitted the approximation for p down to 1e-300).
pub const NEWTON_POLISH_R: f64 = 26.0;
/// x at and below which [`log_normal_cdf`] sums the asymptotic series (erfc(-x / sqrt 2)
/// comes near its underflow, 1e-308, at x = -37.5).
pub const LOG_CDF_ASYMPTOTIC_X: f64 = -37.0;
/// ln sqrt(2 pi).
const LN_SQRT_2PI: f64 = 0.9189385332046727;
/// Terms of the asymptotic series at most (at x = -37 the tenth is below 1e-22).
const ASYMPTOTIC_TERMS: usize = 30;

/// AS 241's central numerator a0..a7 (ascending powers).
#[allow(clippy::excessive_precision)]
const A: [f64; 8] = [
    3.3871328727963666080e0,
    1.3314166789178437745e+2,
    1.9715909503065514427e+3,
    1.3731693765509461125e+4,
    4.5921953931549871457e+4,
    6.7265770927008700853e+4,
    3.3430575583588128105e+4,
    2.5090809287301226727e+3,
];
/// The central denominator 1, b1..b7.
#[allow(clippy::excessive_precision)]
const B: [f64; 8] = [
    1.0,
    4.2313330701600911252e+1,
    6.8718700749205790830e+2,
    5.3941960214247511077e+3,
    2.1213794301586595867e+4,
    3.9307895800092710610e+4,
    2.8729085735721942674e+4,
    5.2264952788528545610e+3,
];
/// The intermediate tail's numerator c0..c7 (r <= 5).
#[allow(clippy::excessive_precision)]
const C: [f64; 8] = [
    1.42343711074968357734e0,
    4.63033784615654529590e0,
    5.76949722146069140550e0,
    3.64784832476320460504e0,
    1.27045825245236838258e0,
    2.41780725177450611770e-1,
    2.27238449892691845833e-2,
    7.74545014278341407640e-4,
];
/// Its denominator 1, d1..d7.
#[allow(clippy::excessive_precision)]
const D: [f64; 8] = [
    1.0,
    2.05319162663775882187e0,
    1.67638483018380384940e0,
    6.89767334985100004550e-1,
    1.48103976427480074590e-1,
    1.51986665636164571966e-2,
    5.47593808499534494600e-4,
    1.05075007164441684324e-9,
];
/// The far tail's numerator e0..e7 (r > 5).
#[allow(clippy::excessive_precision)]
const E: [f64; 8] = [
    6.65790464350110377720e0,
    5.46378491116411436990e0,
    1.78482653991729133580e0,
    2.96560571828504891230e-1,
    2.65321895265761230930e-2,
    1.24266094738807843860e-3,
    2.71155556874348757815e-5,
    2.01033439929228813265e-7,
];
/// Its denominator 1, f1..f7.
#[allow(clippy::excessive_precision)]
const F: [f64; 8] = [
    1.0,
    5.99832206555887937690e-1,
    1.36929880922735805310e-1,
    1.48753612908506148525e-2,
    7.86869131145613259100e-4,
    1.84631831751005468180e-5,
    1.42151175831644588870e-7,
    2.04426310338993978564e-15,
];

/// c0 + c1 x + ... + c7 x^7 in AS 241's nested order (((c7 x + c6) x + c5) ... ) x + c0.
#[inline]
fn poly(c: &[f64; 8], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &k| acc * x + k)
}

/// Phi^-1(1/2 + q) for |q| <= SPLIT1.
#[inline]
fn central(q: f64) -> f64 {
    let r = CONST1 - q * q;
    q * poly(&A, r) / poly(&B, r)
}

/// -Phi^-1(p) >= 0 for r = sqrt(-ln p), p < 1/2 - SPLIT1.
#[inline]
fn tail(r: f64) -> f64 {
    if r <= SPLIT2 {
        let s = r - CONST2;
        poly(&C, s) / poly(&D, s)
    } else {
        let s = r - SPLIT2;
        poly(&E, s) / poly(&F, s)
    }
}

/// The standard normal quantile Phi^-1(p): -inf at 0, +inf at 1, NaN outside [0, 1].
pub fn normal_quantile(p: f64) -> f64 {
    if !(p > 0.0 && p < 1.0) {
        return if p == 0.0 {
            f64::NEG_INFINITY
        } else if p == 1.0 {
            f64::INFINITY
        } else {
            f64::NAN
        };
    }
    let q = p - 0.5;
    if q.abs() <= SPLIT1 {
        return central(q);
    }
    // 1 - p is exact for p >= 1/2
    let r = (-math::ln(if q < 0.0 { p } else { 1.0 - p })).sqrt();
    if r > NEWTON_POLISH_R {
        return normal_quantile_of_log(math::ln(p));
    }
    if q < 0.0 {
        -tail(r)
    } else {
        tail(r)
    }
}

/// Phi^-1(e^y) for y = ln p <= 0: -inf at y = -inf, +inf at y = 0, NaN for y > 0.
pub fn normal_quantile_of_log(y: f64) -> f64 {
    if y >= 0.0 || y.is_nan() {
        return if y == 0.0 { f64::INFINITY } else { f64::NAN };
    }
    if y == f64::NEG_INFINITY {
        return f64::NEG_INFINITY;
    }
    if y < LN_LOWER_TAIL {
        let r = (-y).sqrt();
        let x = -tail(r);
        return if r > NEWTON_POLISH_R { newton_polish(x, y) } else { x };
    }
    let q = math::exp(y) - 0.5;
    if q <= SPLIT1 {
        return central(q);
    }
    // 1 - p = -(e^y - 1), without the cancellation of 1 - e^y
    tail((-math::ln(-math::exp_m1(y))).sqrt())
}

/// Newton's method on ln Phi(x) = y from x (far lower tail, x < -30): the steps
/// x -= (ln Phi(x) - y) Phi(x) / phi(x), until the step is below an ulp of x.
fn newton_polish(mut x: f64, y: f64) -> f64 {
    for _ in 0..4 {
        let lc = log_normal_cdf(x);
        // Phi / phi = exp(ln Phi + x^2 / 2 + ln sqrt(2 pi))
        let step = (lc - y) * math::exp(lc + 0.5 * x * x + LN_SQRT_2PI);
        x -= step;
        if step.abs() <= f64::EPSILON * x.abs() {
            break;
        }
    }
    x
}

/// The standard normal CDF Phi(x) = erfc(-x / sqrt 2) / 2 (SciPy's `ndtr`: erf near 0).
pub fn normal_cdf(x: f64) -> f64 {
    let t = x * std::f64::consts::FRAC_1_SQRT_2;
    let z = t.abs();
    if z < std::f64::consts::FRAC_1_SQRT_2 {
        0.5 + 0.5 * math::erf(t)
    } else {
        let y = 0.5 * math::erfc(z);
        if t > 0.0 {
            1.0 - y
        } else {
            y
        }
    }
}

/// ln Phi(x), to full relative precision for every x: ln(erfc(-x / sqrt 2) / 2) for
/// x < 0, ln(1 - erfc(x / sqrt 2) / 2) by `ln_1p` for x >= 0, and below
/// [`LOG_CDF_ASYMPTOTIC_X`] -x^2/2 - ln(-x) - ln sqrt(2 pi) + ln(1 - 1/x^2 + 3/x^4 - ...)
/// (Mills' ratio's asymptotic series, A&S 26.2.12, summed while its terms decrease and
/// matter).
pub fn log_normal_cdf(x: f64) -> f64 {
    if x.is_nan() {
        return x;
    }
    if x <= LOG_CDF_ASYMPTOTIC_X {
        if x == f64::NEG_INFINITY {
            return x;
        }
        let z = 1.0 / (x * x);
        let (mut sum, mut term) = (1.0, 1.0);
        for k in 1..=ASYMPTOTIC_TERMS {
            let next = -term * (2 * k - 1) as f64 * z;
            if next.abs() >= term.abs() || next.abs() < 0.25 * f64::EPSILON {
                break;
            }
            term = next;
            sum += term;
        }
        return -0.5 * x * x - math::ln(-x) - LN_SQRT_2PI + math::ln(sum);
    }
    let t = x * std::f64::consts::FRAC_1_SQRT_2;
    if x < 0.0 {
        math::ln(0.5 * math::erfc(-t))
    } else {
        math::ln_1p(-0.5 * math::erfc(t))
    }
}

/// ln(e^p + e^q).
#[inline]
fn log_sum(p: f64, q: f64) -> f64 {
    let (hi, lo) = if p >= q { (p, q) } else { (q, p) };
    if lo == f64::NEG_INFINITY {
        return hi;
    }
    hi + math::ln_1p(math::exp(lo - hi))
}

/// ln(e^p - e^q) for q <= p: p + ln(1 - e^(q - p)), by `exp_m1` near q = p and by `ln_1p`
/// far from it (the two accurate forms of ln(1 - e^d)).
#[inline]
fn log_diff(p: f64, q: f64) -> f64 {
    let d = q - p;
    if d > -std::f64::consts::LN_2 {
        p + math::ln(-math::exp_m1(d))
    } else {
        p + math::ln_1p(-math::exp(d))
    }
}

/// ln(Phi(b) - Phi(a)), the standard normal's mass on [a, b] (a < b), from the logs in
/// the tail that holds the interval, and from 1 - Phi(a) - Phi(-b) when it holds the mean.
pub fn log_normal_mass(a: f64, b: f64) -> f64 {
    if b <= 0.0 {
        log_diff(log_normal_cdf(b), log_normal_cdf(a))
    } else if a > 0.0 {
        log_diff(log_normal_cdf(-a), log_normal_cdf(-b))
    } else {
        math::ln_1p(-normal_cdf(a) - normal_cdf(-b))
    }
}

/// The inverse CDF at q of N(0, 1) truncated to [a, b]: a at q = 0, b at q = 1, NaN for q
/// outside [0, 1] or unless a < b; never outside [a, b] (near an end, where the result's
/// absolute error of an ulp or two of 1 could carry it across).
pub fn truncated_normal_quantile(q: f64, a: f64, b: f64) -> f64 {
    if !(a < b && (0.0..=1.0).contains(&q)) {
        return f64::NAN;
    }
    if q == 0.0 {
        return a;
    }
    if q == 1.0 {
        return b;
    }
    let mass = log_normal_mass(a, b);
    if a < 0.0 {
        // ln Phi(x) = ln(Phi(a) + q mass)
        let y = log_sum(log_normal_cdf(a), math::ln(q) + mass);
        if b <= 0.0 || y <= -std::f64::consts::LN_2 {
            return normal_quantile_of_log(y).clamp(a, b);
        }
    }
    // x >= 0: ln Phi_c(x) = ln(Phi_c(b) + (1 - q) mass), Phi_c(x) = Phi(-x)
    let y = log_sum(log_normal_cdf(-b), math::ln_1p(-q) + mass);
    (-normal_quantile_of_log(y)).clamp(a, b)
}

/// A dispersed parameter's distribution, as a dispersion specification states it
/// (`{"dist": "normal", "mean": 90.0, "std": 5.0}`; docs/dispersions.md).
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "dist", rename_all = "lowercase", deny_unknown_fields)]
pub enum Distribution {
    /// Always `value`.
    Fixed { value: f64 },
    /// N(mean, std^2).
    Normal { mean: f64, std: f64 },
    /// N(mean, std^2) truncated to [low, high].
    Truncnormal { mean: f64, std: f64, low: f64, high: f64 },
    /// Uniform on [low, high].
    Uniform { low: f64, high: f64 },
    /// ln x ~ N(ln median, sigma^2).
    Lognormal { median: f64, sigma: f64 },
    /// `values[i]` with probability `probabilities[i]`.
    Choice { values: Vec<f64>, probabilities: Vec<f64> },
}

impl Distribution {
    /// The distribution of a JSON object (the Python layer validated its ranges; the
    /// structure, finiteness, non-negative spreads and ordered bounds are checked here).
    pub fn from_json(text: &str) -> Result<Distribution> {
        let d: Distribution = serde_json::from_str(text)
            .map_err(|e| CoreError::invalid("distribution", text, format!("a distribution ({e})")))?;
        d.check()?;
        Ok(d)
    }

    fn check(&self) -> Result<()> {
        let bad = |why: &str| Err(CoreError::invalid("distribution", format!("{self:?}"), why));
        let finite = |xs: &[f64]| xs.iter().all(|x| x.is_finite());
        match self {
            Distribution::Fixed { value } if !value.is_finite() => bad("a finite value"),
            Distribution::Normal { mean, std } if !finite(&[*mean, *std]) || *std < 0.0 => {
                bad("a finite mean and std >= 0")
            }
            Distribution::Truncnormal { mean, std, low, high }
                if !finite(&[*mean, *std, *low, *high]) || *std < 0.0 || low > high =>
            {
                bad("a finite mean, std >= 0 and low <= high")
            }
            Distribution::Uniform { low, high } if !finite(&[*low, *high]) || low > high => {
                bad("finite bounds, low <= high")
            }
            Distribution::Lognormal { median, sigma }
                if !finite(&[*median, *sigma]) || *median <= 0.0 || *sigma < 0.0 =>
            {
                bad("median > 0 and sigma >= 0")
            }
            Distribution::Choice { values, probabilities }
                if values.is_empty()
                    || values.len() != probabilities.len()
                    || !finite(values)
                    || !finite(probabilities)
                    || probabilities.iter().any(|p| *p < 0.0) =>
            {
                bad("values and probabilities >= 0 of one non-zero length")
            }
            _ => Ok(()),
        }
    }

    /// The inverse CDF at u in (0, 1): the value a uniform u maps to.
    ///
    /// - normal: mean + std Phi^-1(u); lognormal: median exp(sigma Phi^-1(u));
    /// - truncated normal: mean + std x, x the quantile of N(0, 1) truncated to
    ///   [(low - mean) / std, (high - mean) / std], clipped to [low, high] (mean at std 0);
    /// - uniform: low + (high - low) u;
    /// - choice: the first value whose cumulative probability (summed in order, the last
    ///   taken as 1) exceeds u.
    pub fn quantile(&self, u: f64) -> f64 {
        match self {
            Distribution::Fixed { value } => *value,
            Distribution::Normal { mean, std } => mean + std * normal_quantile(u),
            Distribution::Truncnormal { mean, std, low, high } => {
                if *std == 0.0 {
                    return *mean;
                }
                let (a, b) = ((low - mean) / std, (high - mean) / std);
                (truncated_normal_quantile(u, a, b) * std + mean).clamp(*low, *high)
            }
            Distribution::Uniform { low, high } => low + (high - low) * u,
            Distribution::Lognormal { median, sigma } => median * math::exp(sigma * normal_quantile(u)),
            Distribution::Choice { values, probabilities } => {
                let mut cum = 0.0;
                let last = values.len() - 1;
                for (k, p) in probabilities.iter().enumerate() {
                    cum += p;
                    if k == last {
                        break;
                    }
                    if cum > u {
                        return values[k];
                    }
                }
                values[last]
            }
        }
    }
}

/// The c.g. offset's body components (dy, dz), m, from its magnitude `offset_m` and its
/// angle `angle_deg` measured from body z toward body y (the xi + phi_b of Eq. 5):
/// dy = r sin(angle), dz = r cos(angle).
pub fn cg_offset_components(offset_m: f64, angle_deg: f64) -> (f64, f64) {
    let (s, c) = math::sin_cos(angle_deg.to_radians());
    (offset_m * s, offset_m * c)
}

/// The c.g. offset's magnitude, m, and angle, deg in [-180, 180], from its components:
/// (hypot(dy, dz), atan2(dy, dz)) (the inverse of [`cg_offset_components`]).
pub fn cg_offset_polar(dy_m: f64, dz_m: f64) -> (f64, f64) {
    (math::hypot(dy_m, dz_m), math::atan2(dy_m, dz_m).to_degrees())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::ulps;

    /// The sum of the coefficients' leading digits as AS 241 prints them (each
    /// coefficient as m 10^e with 1 <= m < 10; the 1 of each denominator left out).
    fn hash_sum(num: &[f64; 8], den: &[f64; 8]) -> f64 {
        let mant = |x: f64| x / math::powi(10.0, math::log10(x.abs()).floor() as i32);
        num.iter().map(|&x| mant(x)).sum::<f64>() + den[1..].iter().map(|&x| mant(x)).sum::<f64>()
    }

    #[test]
    fn coefficients_match_the_published_hash_sums() {
        // AS 241's checksums: "hash sum ab 55.8831928806149014439", "cd 49.33206503301610289036",
        // "ef 47.52583317549289671629"
        assert!((hash_sum(&A, &B) - 55.883_192_880_614_9).abs() < 1e-12);
        assert!((hash_sum(&C, &D) - 49.332_065_033_016_1).abs() < 1e-12);
        assert!((hash_sum(&E, &F) - 47.525_833_175_492_9).abs() < 1e-12);
        assert_eq!(LN_LOWER_TAIL, math::ln(0.5 - SPLIT1));
        assert!((CONST1 - SPLIT1 * SPLIT1).abs() < 1e-16);
        assert_eq!(LN_SQRT_2PI, 0.5 * math::ln(2.0 * std::f64::consts::PI));
    }

    #[test]
    fn normal_quantile_closed_forms_and_symmetry() {
        assert_eq!(normal_quantile(0.5), 0.0);
        assert_eq!(normal_quantile(0.0), f64::NEG_INFINITY);
        assert_eq!(normal_quantile(1.0), f64::INFINITY);
        assert!(normal_quantile(-0.1).is_nan() && normal_quantile(f64::NAN).is_nan());
        // Phi(1) = 0.841344746068542948585..., Phi(1.959963984540054) = 0.975 (A&S Table 26.1, 26.5)
        assert!(ulps(normal_quantile(0.975), 1.959_963_984_540_054) <= 2);
        assert!((normal_quantile(0.841_344_746_068_542_9) - 1.0).abs() < 4e-16);
        // odd about 1/2 exactly where 1 - p is exact
        for k in 1..1024 {
            let p = k as f64 / 1024.0;
            assert_eq!(normal_quantile(p), -normal_quantile(1.0 - p), "{p}");
        }
    }

    #[test]
    fn the_cdf_inverts_the_quantile() {
        // Phi(Phi^-1(p)) = p to the precision of the pair (the relative error of Phi^-1
        // is amplified by |x phi(x) / Phi(x)| <= x^2 + 1)
        let mut s: u64 = 0x2545_f491_4f6c_dd1d;
        for k in 0..200_000 {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            let u = (s >> 11) as f64 / (1u64 << 53) as f64;
            let p = if k % 2 == 0 { u } else { math::powf(u, 30.0) };
            if p == 0.0 {
                continue;
            }
            let x = normal_quantile(p);
            let back = if x < 0.0 { normal_cdf(x) } else { 1.0 - normal_cdf(-x) };
            let tol = 8.0 * f64::EPSILON * (1.0 + x * x);
            assert!(((back - p) / p).abs() <= tol, "p = {p:e}: x = {x:e}, Phi(x) = {back:e}");
            // the log form agrees with the direct one
            let y = normal_quantile_of_log(math::ln(p));
            assert!(
                (y - x).abs() <= 4.0 * f64::EPSILON * (1.0 + x.abs()) * (1.0 + x.abs()),
                "{p:e}: {x:e} vs {y:e}"
            );
        }
    }

    #[test]
    #[allow(clippy::excessive_precision, clippy::inconsistent_digit_grouping)]
    fn far_tails_from_the_log() {
        // ln Phi(x) -> x for x from -30 to -400: Newton's polish and the asymptotic series
        // agree with each other to a few ulp (the pair's conditioning is 1/x^2)
        for k in 0..200 {
            let x = -30.0 - 2.0 * k as f64;
            let y = log_normal_cdf(x);
            let back = normal_quantile_of_log(y);
            assert!(ulps(back, x) <= 4, "x = {x}: ln Phi = {y:e}, back {back:e}");
        }
        // the asymptotic series and erfc meet continuously at x = -37
        let (a, b) = (log_normal_cdf(-37.0), log_normal_cdf(-36.999_999_999_999_99));
        assert!((a - b).abs() < 1e-12 * a.abs());
        // ln Phi(x) against 20-digit values (mpmath 1.4, 40 digits: log(ncdf(x))), to the
        // precision that the rounding of x / sqrt 2 leaves, x^2 ulp (ln Phi(8) = -Phi_c(8) to
        // 1e-31 is the value at 8 (1 + 1e-16) to 7e-15)
        for (x, want) in [
            (-100.0, -5_005.524_208_694_205_088_6),
            (-38.0, -726.557_216_018_820_130_1),
            (-37.0, -689.030_585_576_890_593_6),
            (-20.0, -203.917_155_371_097_263_94),
            (-5.0, -15.064_998_393_988_725_736),
            (-1.0, -1.841_021_645_009_263_505_8),
            (0.0, -std::f64::consts::LN_2),
            (3.0, -0.001_350_809_964_748_193_798_8),
            (8.0, -6.220_960_574_271_786_058_5e-16),
        ] {
            let got = log_normal_cdf(x);
            let tol = 2.0 * f64::EPSILON * (1.0 + x * x) * want.abs();
            assert!((got - want).abs() <= tol, "ln Phi({x}) = {got:e}, want {want:e}");
        }
    }

    #[test]
    fn truncated_normal_closed_forms() {
        // the untruncated limit is the normal quantile
        let x = truncated_normal_quantile(0.975, -40.0, 40.0);
        assert!(ulps(x, 1.959_963_984_540_054) <= 2, "{x:e}");
        // the half-normal [0, inf): x = Phi^-1((1 + q) / 2)
        // (q where 1/2 + q/2 is exact)
        for q in [1.0 / 1048576.0, 0.25, 0.5, 0.75, 1.0 - 1.0 / 1048576.0] {
            let want = normal_quantile(0.5 + 0.5 * q);
            assert!(ulps(truncated_normal_quantile(q, 0.0, 60.0), want) <= 4, "{q}");
        }
        // a symmetric interval's median is 0, and the quantiles are odd about it
        assert!(truncated_normal_quantile(0.5, -2.0, 2.0).abs() < 4.0 * f64::EPSILON);
        for q in [0.01, 0.2, 0.4] {
            let (lo, hi) = (
                truncated_normal_quantile(q, -2.5, 2.5),
                truncated_normal_quantile(1.0 - q, -2.5, 2.5),
            );
            assert!((lo + hi).abs() < 1e-15, "{q}: {lo} {hi}");
        }
        // a narrow interval is nearly uniform: x = a + q (b - a) to second order
        let (a, b) = (0.3, 0.3 + 1e-6);
        let x = truncated_normal_quantile(0.25, a, b);
        assert!((x - (a + 0.25 * (b - a))).abs() < 1e-12 * 0.3, "{x:e}");
        // far tails: the ends, monotone in q, and inside the bounds
        for (a, b) in [(40.0, 50.0), (-50.0, -40.0), (5.0, 9.0), (-8.0, 12.0)] {
            assert_eq!(truncated_normal_quantile(0.0, a, b), a);
            assert_eq!(truncated_normal_quantile(1.0, a, b), b);
            let mut prev = f64::NEG_INFINITY;
            for k in 1..1000 {
                let x = truncated_normal_quantile(k as f64 / 1000.0, a, b);
                assert!(
                    x >= prev && x >= a - 1e-12 * a.abs() && x <= b + 1e-12 * b.abs(),
                    "{a} {b} {k}: {x}"
                );
                prev = x;
            }
        }
        // [40, 50]: nearly all the mass is at 40, Phi_c(x) = (1 - q) Phi_c(40): x = 40 + -ln(1 - q) / 40 + ...
        let x = truncated_normal_quantile(0.5, 40.0, 50.0);
        assert!((x - (40.0 + std::f64::consts::LN_2 / 40.0)).abs() < 1e-3 / 40.0, "{x}");
        assert!(truncated_normal_quantile(0.5, 1.0, 1.0).is_nan() && truncated_normal_quantile(1.5, 0.0, 1.0).is_nan());
    }

    #[test]
    fn distributions() {
        let d = |s: &str| Distribution::from_json(s).unwrap();
        assert_eq!(d(r#"{"dist": "fixed", "value": 2.5}"#).quantile(0.3), 2.5);
        assert_eq!(
            d(r#"{"dist": "uniform", "low": -180.0, "high": 180.0}"#).quantile(0.25),
            -90.0
        );
        assert_eq!(d(r#"{"dist": "normal", "mean": 90.0, "std": 5.0}"#).quantile(0.5), 90.0);
        assert_eq!(
            d(r#"{"dist": "lognormal", "median": 1.2, "sigma": 0.3}"#).quantile(0.5),
            1.2
        );
        let t = d(r#"{"dist": "truncnormal", "mean": 0.0036, "std": 0.0012, "low": 0.0, "high": 0.01}"#);
        assert!((0.0..=0.01).contains(&t.quantile(1e-300)) && t.quantile(1.0 - 1e-16) <= 0.01);
        assert_eq!(
            d(r#"{"dist": "truncnormal", "mean": 2.0, "std": 0.0, "low": 0.0, "high": 3.0}"#).quantile(0.9),
            2.0
        );
        // choice: the first value whose cumulative probability exceeds u; the last at the top
        let c = d(r#"{"dist": "choice", "values": [1.0, -1.0, 0.0], "probabilities": [0.5, 0.25, 0.25]}"#);
        let got: Vec<f64> = [0.0, 0.4999, 0.5, 0.7499, 0.75, 0.9999, 1.0]
            .iter()
            .map(|&u| c.quantile(u))
            .collect();
        assert_eq!(got, vec![1.0, 1.0, -1.0, -1.0, 0.0, 0.0, 0.0]);
        for bad in [
            r#"{"dist": "normal", "mean": 1.0}"#,
            r#"{"dist": "normal", "mean": 1.0, "std": -1.0}"#,
            r#"{"dist": "uniform", "low": 2.0, "high": 1.0}"#,
            r#"{"dist": "choice", "values": [], "probabilities": []}"#,
            r#"{"dist": "choice", "values": [1.0], "probabilities": [0.5, 0.5]}"#,
            r#"{"dist": "gamma", "shape": 1.0}"#,
            r#"{"dist": "fixed", "value": 1.0, "extra": 2.0}"#,
        ] {
            let e = Distribution::from_json(bad).unwrap_err().to_string();
            assert!(e.starts_with("invalid distribution"), "{bad}: {e}");
        }
    }

    #[test]
    fn cg_offset_round_trip() {
        assert_eq!(cg_offset_components(0.01, 0.0), (0.0, 0.01));
        assert_eq!(
            cg_offset_components(0.01, 90.0),
            (0.01, 0.01 * math::cos(std::f64::consts::FRAC_PI_2))
        );
        let (r, ang) = cg_offset_polar(0.003, -0.004);
        assert_eq!(r, 0.005);
        let (dy, dz) = cg_offset_components(r, ang);
        assert!((dy - 0.003).abs() < 1e-18 && (dz + 0.004).abs() < 1e-18);
        assert_eq!(cg_offset_polar(0.0, 0.0), (0.0, 0.0));
    }
}
