//! The core's elementary functions: every transcendental on the way from a sample's
//! inputs to its results row is evaluated here, by code that is part of the build.
//!
//! Why: `f64::sin`, `exp`, `ln`, `powf`, `atan2`, `hypot`, ... of the standard library
//! call the C library, and glibc picks its kernels by the CPU's features at run time
//! (an FMA, an AVX2 and an SSE2 variant of exp, log, pow, sin, cos, atan2, ...), which
//! differ in the last bit for some arguments. A run would then give other bits on
//! another machine, and a replay there would refuse rows that are right. The functions
//! below are the pure-Rust `libm` crate's (the FreeBSD msun / musl algorithms, compiled
//! into the core, with no run-time dispatch on the CPU): the same bits on every x86-64
//! machine, for every thread count, chunk size and Dask worker.
//!
//! What else a result depends on, and why it is the same everywhere:
//!
//! - `+ - * /`, `sqrt`, `abs`, `floor`, `round`, comparisons and integer <-> float
//!   conversions are exact IEEE 754 operations (x86-64's SSE2 instructions, the
//!   baseline of the `x86_64-unknown-linux-gnu` target). Rust never contracts `a * b + c`
//!   into a fused multiply-add nor reorders a float sum, whatever the target CPU, and the
//!   project builds for the baseline: it sets no `target-cpu` (no `.cargo/config.toml`,
//!   no `RUSTFLAGS` in its scripts; `f64::mul_add` is disallowed).
//! - `%` on floats (and `rem_euclid`) lowers to the C library's `fmod`, whose result is
//!   exact by definition (the remainder is representable), whichever kernel runs.
//! - [`powi`] is a loop of multiplications here (binary powering: the same operations
//!   as LLVM's expansion of `f64::powi` for a constant exponent and as compiler-rt's
//!   `__powidf2` for another, so the same bits as before, and none of them the C library's).
//! - nalgebra evaluates its own elementary functions (norms, rotations, the symmetric
//!   eigenvalues of the inertia tensor) through `simba`, built with its `libm-force`
//!   feature (the workspace's `Cargo.toml`): the same `libm` crate.
//! - `libm`'s `fma` (used inside its `cbrt` only) picks the FMA instruction or its own
//!   software fma by the CPU, and both are the correctly rounded fused multiply-add:
//!   the same bits.
//!
//! The project's own kernels for the hot angles (the `trig` module: sin, cos and atan2
//! of the states) stay where they are used; their fallbacks are these.
//!
//! `clippy.toml` at the workspace root disallows the standard library's methods, so
//! that none comes back (`cargo clippy -- -D warnings` in `scripts/test.sh`). The
//! accuracy: msun's, within 2 ulp of the C library's for each function (the test prints
//! the worst case of each: 1 ulp but log10's 2 on 50,000 arguments).

/// sin x.
#[inline]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

/// cos x.
#[inline]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// (sin x, cos x).
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

/// tan x.
#[inline]
pub fn tan(x: f64) -> f64 {
    libm::tan(x)
}

/// asin x, rad, in [-pi/2, pi/2].
#[inline]
pub fn asin(x: f64) -> f64 {
    libm::asin(x)
}

/// acos x, rad, in [0, pi].
#[inline]
pub fn acos(x: f64) -> f64 {
    libm::acos(x)
}

/// atan x, rad.
#[inline]
pub fn atan(x: f64) -> f64 {
    libm::atan(x)
}

/// atan2(y, x), rad, in [-pi, pi].
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}

/// e^x.
#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// e^x - 1, accurate near x = 0.
#[inline]
pub fn exp_m1(x: f64) -> f64 {
    libm::expm1(x)
}

/// ln x.
#[inline]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}

/// ln(1 + x), accurate near x = 0.
#[inline]
pub fn ln_1p(x: f64) -> f64 {
    libm::log1p(x)
}

/// log10 x.
#[inline]
pub fn log10(x: f64) -> f64 {
    libm::log10(x)
}

/// log2 x.
#[inline]
pub fn log2(x: f64) -> f64 {
    libm::log2(x)
}

/// x^y.
#[inline]
pub fn powf(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}

/// x^n by binary powering: the product of the squarings x, x^2, x^4, ... that n's bits
/// select, lowest first (1/x^|n| for n < 0). The same operations in the same order as
/// compiler-rt's `__powidf2` and LLVM's expansion of `f64::powi` (1 * y = y exactly).
#[inline]
pub fn powi(x: f64, n: i32) -> f64 {
    let mut base = x;
    let mut e = n.unsigned_abs();
    let mut acc = 1.0;
    loop {
        if e & 1 == 1 {
            acc *= base;
        }
        e >>= 1;
        if e == 0 {
            break;
        }
        base *= base;
    }
    if n < 0 {
        1.0 / acc
    } else {
        acc
    }
}

/// sqrt(x^2 + y^2) without undue overflow or underflow.
#[inline]
pub fn hypot(x: f64, y: f64) -> f64 {
    libm::hypot(x, y)
}

/// The cube root of x.
#[inline]
pub fn cbrt(x: f64) -> f64 {
    libm::cbrt(x)
}

/// The error function erf x.
#[inline]
pub fn erf(x: f64) -> f64 {
    libm::erf(x)
}

/// The complementary error function erfc x = 1 - erf x (without the cancellation, to
/// its underflow near x = 26.5).
#[inline]
pub fn erfc(x: f64) -> f64 {
    libm::erfc(x)
}

/// The distance in ulps between a and b (for the crate's tests: the representable doubles
/// between them, across zero too).
#[cfg(test)]
pub(crate) fn ulps(a: f64, b: f64) -> u64 {
    let key = |x: f64| {
        let i = x.to_bits() as i64;
        if i < 0 {
            i64::MIN - i
        } else {
            i
        }
    };
    key(a).abs_diff(key(b))
}

#[cfg(test)]
// the C library's functions are the independent reference here
#[allow(clippy::disallowed_methods)]
mod tests {
    use super::*;

    /// A reproducible stream of uniforms in [0, 1) (xorshift64).
    fn uniforms() -> impl FnMut() -> f64 {
        let mut s: u64 = 0x9e37_79b9_7f4a_7c15;
        move || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    #[test]
    fn within_two_ulp_of_the_c_library() {
        let mut u = uniforms();
        let mut worst = [0u64; 12];
        for _ in 0..50_000 {
            let a = (2.0 * u() - 1.0) * 60.0; // angles, exponents
            let p = 10f64.powf(12.0 * u() - 6.0); // positive magnitudes, 1e-6 to 1e6
            let b = 2.0 * u() - 1.0;
            let cases = [
                (sin(a), a.sin()),
                (cos(a), a.cos()),
                (tan(0.02 * a), (0.02 * a).tan()),
                (asin(b), b.asin()),
                (acos(b), b.acos()),
                (atan(a), a.atan()),
                (atan2(b, a), b.atan2(a)),
                (exp(a), a.exp()),
                (ln(p), p.ln()),
                (log10(p), p.log10()),
                (powf(p, b * 3.5), p.powf(b * 3.5)),
                (hypot(a, p), a.hypot(p)),
            ];
            for (k, (mine, c)) in cases.iter().enumerate() {
                let d = ulps(*mine, *c);
                worst[k] = worst[k].max(d);
                assert!(d <= 2, "case {k}: {mine:e} vs the C library's {c:e} ({d} ulp)");
            }
            assert_eq!(sin_cos(a), (sin(a), cos(a)));
            assert!(ulps(exp_m1(1e-3 * a), (1e-3 * a).exp_m1()) <= 2);
            assert!(ulps(ln_1p(1e-3 * b), (1e-3 * b).ln_1p()) <= 2);
            assert!(ulps(log2(p), p.log2()) <= 2);
            assert!(ulps(cbrt(a), a.cbrt()) <= 2);
        }
        println!("libm vs the C library, worst ulp per function: {worst:?}");
    }

    #[test]
    fn closed_forms() {
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(ln(1.0), 0.0);
        assert_eq!(log10(1000.0), 3.0);
        assert_eq!(log2(1024.0), 10.0);
        assert_eq!(powf(2.0, 10.0), 1024.0);
        assert_eq!(powf(9.0, 0.5), 3.0);
        assert_eq!(hypot(3.0, 4.0), 5.0);
        assert_eq!(cbrt(27.0), 3.0);
        assert_eq!(atan2(1.0, 1.0), std::f64::consts::FRAC_PI_4);
        assert_eq!(erf(0.0), 0.0);
        assert_eq!(erfc(0.0), 1.0);
        // erfc(1) = 0.157299207050285130658... (Abramowitz & Stegun Table 7.1)
        assert!((erfc(1.0) - 0.157_299_207_050_285_13).abs() < 2e-17);
    }

    #[test]
    fn powi_is_the_compilers_powi_bit_for_bit() {
        let mut u = uniforms();
        for _ in 0..20_000 {
            let x = (2.0 * u() - 1.0) * 40.0;
            for n in -9..=9 {
                // f64::powi: LLVM's llvm.powi, a loop of multiplications too (not the C library)
                let want = x.powi(std::hint::black_box(n));
                assert_eq!(powi(x, n).to_bits(), want.to_bits(), "{x:e}^{n}");
            }
            assert_eq!(powi(x, 2), x * x);
            assert_eq!(powi(x, 3), x * x * x);
        }
        assert_eq!(powi(0.0, -1), f64::INFINITY);
        assert_eq!(powi(2.0, -2), 0.25);
        assert_eq!(powi(f64::NAN, 0), 1.0);
    }
}
