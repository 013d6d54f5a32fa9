//! sin and cos for the attitude equations: `libm`'s ([`crate::math::sin_cos`]) or the
//! core's own kernel, the FreeBSD msun (fdlibm) algorithm:
//!
//! - argument reduction x = n pi/2 + (y0 + y1), |y0 + y1| <= pi/4, by Cody-Waite with pi/2
//!   in three 33-bit parts (`e_rem_pio2.c`, its "medium" case: exact products for |n| < 2^20,
//!   good to 151 bits where cancellation needs it);
//! - the minimax kernels `__kernel_sin` and `__kernel_cos` (`k_sin.c`, `k_cos.c`) on
//!   [-pi/4, pi/4], with the tail y1 of the reduced argument;
//! - the quadrant n mod 4 picks and signs them.
//!
//! Source: FreeBSD `lib/msun/src/{e_rem_pio2.c, k_sin.c, k_cos.c}` (Copyright (C) 1993 by
//! Sun Microsystems, Inc.: "Permission to use, copy, modify, and distribute this software
//! is freely granted, provided that this notice is preserved."); the constants below are
//! theirs, with their hexadecimal bit patterns. Error below 1 ulp (the test compares
//! with the C library's over the run's angles). The kernel is inlined into the attitude
//! equations, cheaper than a call for the roll angle phi_b (tens of radians). Beyond
//! |x| = 2^20 pi/2 [`crate::math::sin_cos`] is used.
//!
//! atan2 likewise (the 6-DOF model's angle of attack and aerodynamic roll angle): `libm`'s
//! or msun's `e_atan2.c` over `s_atan.c` (the same copyright and permission):
//! atan on |x| reduced to [0, 7/16] by the four breakpoints 7/16, 11/16, 19/16, 39/16 and
//! atan(1/2), atan(1), atan(3/2), pi/2 in two parts, an 11-term odd minimax polynomial;
//! the quadrant of (x, y) then places it. Error below 1 ulp (test against the C library's);
//! non-finite arguments go to [`crate::math::atan2`].
//!
//! Both ways give the same bits on every machine (neither calls the C library).

use crate::math;

/// How sin and cos of the states are evaluated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Trig {
    /// [`crate::math::sin_cos`] and [`crate::math::atan2`] (the `libm` crate's, called).
    Libm,
    /// [`sin_cos`], the core's kernel.
    Kernel,
}

impl Trig {
    /// (sin x, cos x).
    #[inline(always)]
    pub fn sin_cos(self, x: f64) -> (f64, f64) {
        match self {
            Trig::Libm => math::sin_cos(x),
            Trig::Kernel => sin_cos(x),
        }
    }

    /// atan2(y, x), rad, in [-pi, pi].
    #[inline(always)]
    pub fn atan2(self, y: f64, x: f64) -> f64 {
        match self {
            Trig::Libm => math::atan2(y, x),
            Trig::Kernel => atan2(y, x),
        }
    }
}

/// 2/pi (`invpio2`, 0x3FE45F306DC9C883).
const INV_PIO2: f64 = f64::from_bits(0x3FE45F306DC9C883); // 6.36619772367581382433e-1
/// The first 33 bits of pi/2 (`pio2_1`, 0x3FF921FB54400000).
const PIO2_1: f64 = f64::from_bits(0x3FF921FB54400000); // 1.57079632673412561417
/// pi/2 - PIO2_1 (`pio2_1t`, 0x3DD0B4611A626331).
const PIO2_1T: f64 = f64::from_bits(0x3DD0B4611A626331); // 6.07710050650619224932e-11
/// The second 33 bits of pi/2 (`pio2_2`, 0x3DD0B4611A600000).
const PIO2_2: f64 = f64::from_bits(0x3DD0B4611A600000); // 6.07710050630396597660e-11
/// pi/2 - (PIO2_1 + PIO2_2) (`pio2_2t`, 0x3BA3198A2E037073).
const PIO2_2T: f64 = f64::from_bits(0x3BA3198A2E037073); // 2.02226624879595063154e-21
/// The third 33 bits of pi/2 (`pio2_3`, 0x3BA3198A2E000000).
const PIO2_3: f64 = f64::from_bits(0x3BA3198A2E000000); // 2.02226624871116645580e-21
/// pi/2 - (PIO2_1 + PIO2_2 + PIO2_3) (`pio2_3t`, 0x397B839A252049C1).
const PIO2_3T: f64 = f64::from_bits(0x397B839A252049C1); // 8.47842766036889956997e-32
/// 1.5 2^52: adding and subtracting it rounds a double below 2^51 to the nearest integer.
const ROUND_TO_INTEGER: f64 = 6_755_399_441_055_744.0;
/// |x| up to which the reduction's products n PIO2_i are exact (2^20 pi/2).
const MEDIUM_MAX: f64 = 1_048_576.0 * std::f64::consts::FRAC_PI_2;
/// |x| below which sin x = x and cos x = 1 to the last bit (2^-27).
const TINY: f64 = 7.450_580_596_923_828e-9;
/// |x| up to which no reduction is needed (pi/4 rounded down: the double just below it).
const PIO4: f64 = std::f64::consts::FRAC_PI_4;

/// `__kernel_sin` coefficient S1 (0xBFC5555555555549).
const S1: f64 = f64::from_bits(0xBFC5555555555549); // -1.66666666666666324348e-01
/// S2 (0x3F8111111110F8A6).
const S2: f64 = f64::from_bits(0x3F8111111110F8A6); // 8.33333333332248946124e-03
/// S3 (0xBF2A01A019C161D5).
const S3: f64 = f64::from_bits(0xBF2A01A019C161D5); // -1.98412698298579493134e-04
/// S4 (0x3EC71DE357B1FE7D).
const S4: f64 = f64::from_bits(0x3EC71DE357B1FE7D); // 2.75573137070700676789e-06
/// S5 (0xBE5AE5E68A2B9CEB).
const S5: f64 = f64::from_bits(0xBE5AE5E68A2B9CEB); // -2.50507602534068634195e-08
/// S6 (0x3DE5D93A5ACFD57C).
const S6: f64 = f64::from_bits(0x3DE5D93A5ACFD57C); // 1.58969099521155010221e-10

/// `__kernel_cos` coefficient C1 (0x3FA555555555554C).
const C1: f64 = f64::from_bits(0x3FA555555555554C); // 4.16666666666666019037e-02
/// C2 (0xBF56C16C16C15177).
const C2: f64 = f64::from_bits(0xBF56C16C16C15177); // -1.38888888888741095749e-03
/// C3 (0x3EFA01A019CB1590).
const C3: f64 = f64::from_bits(0x3EFA01A019CB1590); // 2.48015872894767294178e-05
/// C4 (0xBE927E4F809C52AD).
const C4: f64 = f64::from_bits(0xBE927E4F809C52AD); // -2.75573143513906633035e-07
/// C5 (0x3E21EE9EBDB4B1C4).
const C5: f64 = f64::from_bits(0x3E21EE9EBDB4B1C4); // 2.08757232129817482790e-09
/// C6 (0xBDA8FAE9BE8838D4).
const C6: f64 = f64::from_bits(0xBDA8FAE9BE8838D4); // -1.13596475577881948265e-11

/// sin(x + y) for |x| <= pi/4, |y| <= ulp(x)/2 (`__kernel_sin`; `y_is_zero` its `iy == 0`).
#[inline(always)]
fn kernel_sin(x: f64, y: f64, y_is_zero: bool) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    let v = z * x;
    if y_is_zero {
        x + v * (S1 + z * r)
    } else {
        x - ((z * (0.5 * y - v * r) - y) - v * S1)
    }
}

/// cos(x + y) for |x| <= pi/4, |y| <= ulp(x)/2 (`__kernel_cos`).
#[inline(always)]
fn kernel_cos(x: f64, y: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    w + (((1.0 - w) - hz) + (z * r - x * y))
}

/// The biased binary exponent of x.
#[inline(always)]
fn exponent(x: f64) -> i64 {
    ((x.to_bits() >> 52) & 0x7ff) as i64
}

/// x = n pi/2 + (y0 + y1) for |x| <= [`MEDIUM_MAX`]: (n, y0, y1) (`__ieee754_rem_pio2`, medium case).
#[inline(always)]
fn rem_pio2(x: f64) -> (i64, f64, f64) {
    let f_n = (x * INV_PIO2 + ROUND_TO_INTEGER) - ROUND_TO_INTEGER;
    let mut r = x - f_n * PIO2_1;
    let mut w = f_n * PIO2_1T; // first round, good to 85 bits
    let j = exponent(x);
    let mut y0 = r - w;
    if j - exponent(y0) > 16 {
        // second round, good to 118 bits
        let t = r;
        w = f_n * PIO2_2;
        r = t - w;
        w = f_n * PIO2_2T - ((t - r) - w);
        y0 = r - w;
        if j - exponent(y0) > 49 {
            // third round, good to 151 bits: covers every case
            let t = r;
            w = f_n * PIO2_3;
            r = t - w;
            w = f_n * PIO2_3T - ((t - r) - w);
            y0 = r - w;
        }
    }
    let y1 = (r - y0) - w;
    (f_n as i64, y0, y1)
}

/// (sin x, cos x) by the kernel (see the module documentation).
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    let a = x.abs();
    if a < TINY {
        return (x, 1.0);
    }
    if a <= PIO4 {
        return (kernel_sin(x, 0.0, true), kernel_cos(x, 0.0));
    }
    if a > MEDIUM_MAX || a.is_nan() {
        return math::sin_cos(x); // huge, infinite or NaN
    }
    let (n, y0, y1) = rem_pio2(x);
    let (s, c) = (kernel_sin(y0, y1, false), kernel_cos(y0, y1));
    match n & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// atan of the breakpoints 0.5, 1, 1.5 and of infinity, high parts (`atanhi`, s_atan.c).
#[allow(clippy::excessive_precision, clippy::approx_constant)]
const ATAN_HI: [f64; 4] = [
    4.63647609000806093515e-01,
    7.85398163397448278999e-01,
    9.82793723247329054082e-01,
    1.57079632679489655800e+00,
];
/// The low parts (`atanlo`): ATAN_HI + ATAN_LO is atan to about 2^-107.
#[allow(clippy::excessive_precision)]
const ATAN_LO: [f64; 4] = [
    2.26987774529616870924e-17,
    3.06161699786838301793e-17,
    1.39033110312309984516e-17,
    6.12323399573676603587e-17,
];
/// The odd minimax polynomial of atan on [-7/16, 7/16] (`aT`): atan x = x - x (z aT0 + z^2 aT1 + ...), z = x^2.
#[allow(clippy::excessive_precision)]
const ATAN_T: [f64; 11] = [
    3.33333333333329318027e-01,
    -1.99999999998764832476e-01,
    1.42857142725034663711e-01,
    -1.11111104054623557880e-01,
    9.09088713343650656196e-02,
    -7.69187620504482999495e-02,
    6.66107313738753120669e-02,
    -5.83357013379057348645e-02,
    4.97687799461593236017e-02,
    -3.65315727442169155270e-02,
    1.62858201153657823623e-02,
];
/// pi - PI as a double (`pi_lo`, e_atan2.c).
#[allow(clippy::excessive_precision)]
const PI_LO: f64 = 1.2246467991473531772e-16;
/// |x| above which atan x = pi/2 to the last bit (2^66).
const ATAN_HUGE: f64 = (1u128 << 66) as f64;
/// |x| below which atan x = x to the last bit (2^-27).
const ATAN_TINY: f64 = TINY;

/// atan x by the kernel (msun's s_atan.c; see the module documentation).
#[inline]
pub fn atan(x: f64) -> f64 {
    let a = x.abs();
    if a.is_nan() || a >= ATAN_HUGE {
        return if a.is_nan() {
            x
        } else {
            ATAN_HI[3].copysign(x) + ATAN_LO[3].copysign(x)
        };
    }
    let (id, r) = if a < 0.4375 {
        if a < ATAN_TINY {
            return x;
        }
        (usize::MAX, x)
    } else if a < 0.6875 {
        (0, (2.0 * a - 1.0) / (2.0 + a))
    } else if a < 1.1875 {
        (1, (a - 1.0) / (a + 1.0))
    } else if a < 2.4375 {
        (2, (a - 1.5) / (1.0 + 1.5 * a))
    } else {
        (3, -1.0 / a)
    };
    let z = r * r;
    let w = z * z;
    let t = &ATAN_T;
    let s1 = z * (t[0] + w * (t[2] + w * (t[4] + w * (t[6] + w * (t[8] + w * t[10])))));
    let s2 = w * (t[1] + w * (t[3] + w * (t[5] + w * (t[7] + w * t[9]))));
    if id == usize::MAX {
        return r - r * (s1 + s2);
    }
    let v = ATAN_HI[id] - ((r * (s1 + s2) - ATAN_LO[id]) - r);
    v.copysign(x)
}

/// atan2(y, x) by the kernel (msun's e_atan2.c over [`atan`]), in [-pi, pi].
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    if !(x.is_finite() && y.is_finite()) {
        return math::atan2(y, x);
    }
    if x == 1.0 {
        return atan(y);
    }
    if y == 0.0 {
        // atan2(+-0, x >= +0) = +-0, atan2(+-0, x <= -0) = +-pi
        return if x.is_sign_negative() {
            std::f64::consts::PI.copysign(y)
        } else {
            y
        };
    }
    if x == 0.0 {
        return std::f64::consts::FRAC_PI_2.copysign(y);
    }
    let ex = ((x.to_bits() >> 52) & 0x7ff) as i64;
    let ey = ((y.to_bits() >> 52) & 0x7ff) as i64;
    let k = ey - ex;
    let z = if k > 60 {
        // |y / x| > 2^60
        std::f64::consts::FRAC_PI_2 + 0.5 * PI_LO
    } else if x < 0.0 && k < -60 {
        0.0 // |y| / x < -2^-60
    } else {
        atan((y / x).abs())
    };
    match (x < 0.0, y < 0.0) {
        (false, false) => z,
        (false, true) => -z,
        (true, false) => std::f64::consts::PI - (z - PI_LO),
        (true, true) => (z - PI_LO) - std::f64::consts::PI,
    }
}

#[cfg(test)]
// the C library's functions are the independent reference here
#[allow(clippy::disallowed_methods)]
mod tests {
    use super::*;
    use crate::math::ulps;
    use std::f64::consts::{FRAC_PI_2, PI};

    #[test]
    #[allow(clippy::excessive_precision, clippy::approx_constant)]
    fn constants_are_the_published_ones() {
        // the decimal values printed in msun next to each bit pattern
        for (c, printed) in [
            (INV_PIO2, 6.36619772367581382433e-01),
            (PIO2_1, 1.57079632673412561417e+00),
            (PIO2_1T, 6.07710050650619224932e-11),
            (PIO2_2, 6.07710050630396597660e-11),
            (PIO2_2T, 2.02226624879595063154e-21),
            (PIO2_3, 2.02226624871116645580e-21),
            (PIO2_3T, 8.47842766036889956997e-32),
            (S1, -1.66666666666666324348e-01),
            (S6, 1.58969099521155010221e-10),
            (C1, 4.16666666666666019037e-02),
            (C6, -1.13596475577881948265e-11),
        ] {
            assert!((c - printed).abs() <= 1e-15 * printed.abs(), "{c:e} vs {printed:e}");
        }
        // the three-part split of pi/2: each head has 33 significant bits, and head + tail is pi/2
        assert_eq!(PIO2_1.to_bits() & ((1 << 20) - 1), 0);
        assert_eq!(PIO2_1 + PIO2_1T, FRAC_PI_2);
        assert_eq!(INV_PIO2, std::f64::consts::FRAC_2_PI);
        // the double nearest pi/4 = 0.78539816339744830962 lies below it, inside the kernels' range
        assert_eq!(format!("{PIO4:.20}"), "0.78539816339744827900");
        assert_eq!(TINY, 2f64.powi(-27));
    }

    #[test]
    fn within_one_ulp_of_the_platform_over_the_angles_of_a_run() {
        // |x| up to 1e4 rad covers every state angle of a run (phi_b spins at most
        // 3600 deg/s for 1000 s is 6e4 rad: also checked, more sparsely)
        let mut s: u64 = 0x2545_f491_4f6c_dd1d;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut worst = 0;
        for k in 0..400_000 {
            let scale = [1.0, 4.0, 60.0, 1e4, 6e4][k % 5];
            let x = (2.0 * next() - 1.0) * scale;
            let (s, c) = sin_cos(x);
            let (ps, pc) = x.sin_cos();
            // compare where both are well away from zero in ulps of the value
            worst = worst
                .max(ulps(s, ps).min(((s - ps).abs() / f64::EPSILON) as u64))
                .max(ulps(c, pc).min(((c - pc).abs() / f64::EPSILON) as u64));
            assert!(
                (s - ps).abs() <= 1.1 * f64::EPSILON * ps.abs().max(f64::MIN_POSITIVE) || ulps(s, ps) <= 1,
                "sin({x:e}): {s:e} vs {ps:e}"
            );
            assert!(
                (c - pc).abs() <= 1.1 * f64::EPSILON * pc.abs().max(f64::MIN_POSITIVE) || ulps(c, pc) <= 1,
                "cos({x:e}): {c:e} vs {pc:e}"
            );
        }
        println!("kernel vs platform sin/cos: worst {worst} ulp");
    }

    #[test]
    fn exact_values_and_symmetries() {
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        assert_eq!(sin_cos(-0.0).0.to_bits(), (-0.0f64).to_bits());
        assert_eq!(sin_cos(FRAC_PI_2).0, 1.0);
        assert_eq!(sin_cos(PI).1, -1.0);
        assert!(sin_cos(PI).0.abs() < 2e-16 && sin_cos(FRAC_PI_2).1.abs() < 1e-16);
        for x in [0.3, 1.0, 2.5, 7.0, 40.0, 1234.5] {
            let (s, c) = sin_cos(x);
            let (ms, mc) = sin_cos(-x);
            assert_eq!((ms, mc), (-s, c));
            assert!((s * s + c * c - 1.0).abs() < 4e-16);
        }
        assert!(sin_cos(f64::NAN).0.is_nan() && sin_cos(f64::INFINITY).1.is_nan());
        // near multiples of pi/2 the result is tiny and the reduction must keep its relative
        // accuracy (the second and third rounds): within 2 ulp of the platform's
        for k in 1..5000 {
            let x = k as f64 * FRAC_PI_2;
            let (s, c) = sin_cos(x);
            let (ps, pc) = x.sin_cos();
            let tiny = if k % 2 == 1 { (c, pc) } else { (s, ps) };
            assert!(ulps(tiny.0, tiny.1) <= 2, "k = {k}: {:e} vs {:e}", tiny.0, tiny.1);
        }
        let big = 355.0; // 113 pi + 3e-5
        assert!(ulps(sin_cos(big).0, big.sin()) <= 1);
    }

    #[test]
    fn atan2_within_one_ulp_of_the_platform() {
        // every quadrant, every branch of the reduction (|y/x| across the breakpoints and
        // far beyond), the velocity components of a flight (tens to thousands of m/s)
        let mut worst = 0;
        let mut n = 0u64;
        for i in 0..4001 {
            let u = -12.0 + 24.0 * i as f64 / 4000.0;
            for (sx, sy) in [(1.0, 1.0), (-1.0, 1.0), (1.0, -1.0), (-1.0, -1.0)] {
                for scale in [1e-3, 1.0, 2500.0] {
                    let (x, y) = (sx * scale, sy * scale * 10f64.powf(u / 2.0));
                    let (k, p) = (atan2(y, x), y.atan2(x));
                    let d = ulps(k, p);
                    worst = worst.max(d);
                    n += 1;
                    assert!(d <= 1, "atan2({y:e}, {x:e}): {k:e} vs {p:e} ({d} ulp)");
                }
            }
        }
        println!("atan2 kernel: worst {worst} ulp over {n} points");
        for (y, x) in [
            (0.0, 1.0),
            (-0.0, 1.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (1.0, 0.0),
            (-1.0, 0.0),
            (3.0, 1.0),
            (1e-300, -1.0),
            (1e300, 1e-300),
            (f64::NAN, 1.0),
            (1.0, f64::INFINITY),
            (f64::INFINITY, -f64::INFINITY),
        ] {
            let (k, p) = (atan2(y, x), y.atan2(x));
            assert!(
                k.to_bits() == p.to_bits() || ulps(k, p) <= 1 || (k.is_nan() && p.is_nan()),
                "atan2({y:e}, {x:e}): {k:e} vs {p:e}"
            );
        }
        assert_eq!(atan2(1.0, 1.0), std::f64::consts::FRAC_PI_4);
        assert_eq!(atan2(0.0, -1.0), PI);
    }
}
