//! Normal-distribution primitives used by the evaluators.
//!
//! The cdf is computed from `libm::erfc`, which is accurate to a few ulp; the
//! lower tail uses the survival form `erfc(-x / sqrt 2) / 2` directly so that
//! small probabilities keep their relative accuracy (statrs 0.19's `Normal::cdf`
//! is off by up to ~1e-10 relative, which is why it is not used here).
//! The `bound` evaluator's inner loops use cheaper tails instead
//! ([`sf_upper`], [`cdf_upper`], [`log_cdf_lower`]): a one-`exp`
//! approximation within [`FAST_SF_ERROR`], rounded so that they stay bounds.

use std::f64::consts::{FRAC_1_SQRT_2, PI};

/// Density of the standard normal distribution at `x`.
#[inline]
pub fn pdf(x: f64) -> f64 {
    (-0.5 * x * x).exp() / (2.0 * PI).sqrt()
}

/// Cumulative distribution function of the standard normal, `P(Z <= x)`.
#[inline]
pub fn cdf(x: f64) -> f64 {
    0.5 * libm::erfc(-x * FRAC_1_SQRT_2)
}

/// Survival function of the standard normal, `P(Z > x)`.
#[inline]
pub fn sf(x: f64) -> f64 {
    0.5 * libm::erfc(x * FRAC_1_SQRT_2)
}

/// Relative error bound of the fast tail (`fast_sf`, behind [`sf_upper`] and
/// [`log_cdf_lower`]): the approximation's own 1.2e-7 (its
/// authors' Chebyshev fit; 1.071e-7 is the largest error against 30-digit
/// arithmetic on a grid of step 0.004 over `[0, 38]`, and a test checks it
/// against `libm` over both tails), plus 5e-9 for rounding (the exponent
/// `-x^2 / 2` is rounded to about 1e-13 relative of the result at `x = 38`).
pub const FAST_SF_ERROR: f64 = 1.25e-7;

/// `ln(2 P(Z > x) / t) + x^2 / 2` for `x >= 0`, with `t = 1 / (1 + x / (2 sqrt 2))`:
/// the exponent of Press et al.'s approximation of `erfc` (Numerical Recipes,
/// 2nd ed., section 6.2, `erfcc`), `erfc(u) ~ t exp(-u^2 + P(t))` with
/// `t = 1 / (1 + u / 2)`, fractional error below 1.2e-7 for every `u >= 0`.
#[inline]
fn fast_exponent(x: f64) -> (f64, f64) {
    let t = 1.0 / (1.0 + 0.5 * FRAC_1_SQRT_2 * x);
    let p = -1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    (t, p)
}

/// `P(Z > x)` for `x >= 0` to within [`FAST_SF_ERROR`] relative, with one
/// `exp` (a third of `libm::erfc`'s cost): the inner loops' tail probability,
/// always rounded outwards by its callers.
#[inline]
fn fast_sf(x: f64) -> f64 {
    debug_assert!(x >= 0.0);
    if x > 38.0 {
        // P(Z > 38) = 2.9e-316: the smallest normal number bounds it, where
        // `exp` would take its slow path to underflow.
        return f64::MIN_POSITIVE;
    }
    let (t, p) = fast_exponent(x);
    0.5 * t * (p - 0.5 * x * x).exp()
}

/// An upper bound of `P(Z > x)`, within [`FAST_SF_ERROR`] relative of it in
/// both tails (the upper tail from the fast tail rounded up, the lower one as
/// one minus it rounded down): for charges and miss probabilities, where
/// only an upper bound matters, at a third of [`sf`]'s cost.
#[inline]
pub fn sf_upper(x: f64) -> f64 {
    if x >= 0.0 {
        fast_sf(x) * (1.0 + FAST_SF_ERROR)
    } else if x.is_nan() {
        f64::NAN
    } else {
        1.0 - fast_sf(-x) * (1.0 - FAST_SF_ERROR)
    }
}

/// An upper bound of `P(Z <= x)`, the mirror of [`sf_upper`].
#[inline]
pub fn cdf_upper(x: f64) -> f64 {
    sf_upper(-x)
}

/// A lower bound of `ln Phi(x)`, within about [`FAST_SF_ERROR`] of it
/// (absolute, so within that much relative in `Phi`), usable where `Phi(x)`
/// underflows: below 0 the logarithm of the fast tail at `-x` is taken term by
/// term (one `ln`, no `exp`), above 0 it is `ln(1 - sf_upper(x))`. For the
/// bound's products of cdfs, which stay valid when rounded down.
#[inline]
pub fn log_cdf_lower(x: f64) -> f64 {
    if x > 0.0 {
        (-sf_upper(x)).ln_1p()
    } else if x == f64::NEG_INFINITY {
        f64::NEG_INFINITY
    } else {
        let (t, p) = fast_exponent(-x);
        let value = (0.5 * t).ln() + p - 0.5 * x * x;
        // ln(1 - e) >= -e (1 + e) for the approximation's error, and a few
        // rounding units of the terms added.
        value - FAST_SF_ERROR * (1.0 + FAST_SF_ERROR) - 1e-15 * (1.0 - value)
    }
}

/// Expected value of `clamp(X, lo, hi)` for `X ~ Normal(mean, sd^2)`.
///
/// With `a = (lo - mean) / sd` and `b = (hi - mean) / sd`:
/// `E = lo * Phi(a) + hi * (1 - Phi(b)) + mean * (Phi(b) - Phi(a)) + sd * (phi(a) - phi(b))`,
/// the first two terms being the clamped mass at the ends and the last two the
/// mean of the normal restricted to `[lo, hi]`. An infinite `hi` contributes
/// nothing; `sd = 0` gives `clamp(mean, lo, hi)` exactly.
pub fn clamped_mean(mean: f64, sd: f64, lo: f64, hi: f64) -> f64 {
    // A point mass, or a curve mean so large that it overflowed (c and k are
    // only required to be finite): the clamp is the whole answer.
    if sd == 0.0 || !mean.is_finite() {
        return mean.clamp(lo, hi);
    }
    let a = (lo - mean) / sd;
    let b = (hi - mean) / sd;
    let below = if lo.is_finite() { lo * cdf(a) } else { 0.0 };
    let above = if hi.is_finite() { hi * sf(b) } else { 0.0 };
    let inside_mass = cdf(b) - cdf(a);
    let inside = mean * inside_mass + sd * (pdf(a) - pdf(b));
    below + above + inside
}

/// Natural logarithm of `Phi(x)`, accurate where `Phi(x)` underflows.
///
/// For `x > -30`, `ln(erfc(-x / sqrt 2) / 2)` (or `ln_1p(-sf(x))` above 0, which
/// keeps the tiny distance from 1); further down, the asymptotic series
/// `ln Phi(x) = -x^2/2 - ln(-x) - ln(2 pi)/2 + ln(1 - 1/x^2 + 3/x^4 - 15/x^6)`,
/// whose truncation error there is below 1e-14 relative.
pub fn log_cdf(x: f64) -> f64 {
    if x > 0.0 {
        (-sf(x)).ln_1p()
    } else if x > -30.0 {
        cdf(x).ln()
    } else if x == f64::NEG_INFINITY {
        f64::NEG_INFINITY
    } else {
        let r = 1.0 / (x * x);
        -0.5 * x * x - (-x).ln() - 0.5 * (2.0 * PI).ln()
            + (1.0 - r + 3.0 * r * r - 15.0 * r * r * r + 105.0 * r * r * r * r).ln()
    }
}

/// `ln Phi(z)` and the inverse Mills ratio `phi(z) / Phi(z)` together, with one
/// `erfc` and one `exp`: what Newton's method on a log-product of cdfs needs.
#[inline]
pub fn log_cdf_and_ratio(z: f64) -> (f64, f64) {
    if z > 0.0 {
        let s = sf(z);
        ((-s).ln_1p(), pdf(z) / (1.0 - s))
    } else if z > -30.0 {
        let c = cdf(z);
        (c.ln(), pdf(z) / c)
    } else if z == f64::NEG_INFINITY {
        (f64::NEG_INFINITY, f64::INFINITY)
    } else {
        // Phi(z) = phi(z) / (-z) (1 - 1/z^2 + 3/z^4 - 15/z^6 + 105/z^8 ...)
        // far in the lower tail, so phi/Phi is -z over that series.
        let r = 1.0 / (z * z);
        let series = 1.0 - r + 3.0 * r * r - 15.0 * r * r * r + 105.0 * r * r * r * r;
        (log_cdf(z), -z / series)
    }
}

/// A cheap approximation of [`log_cdf_and_ratio`] (one `exp`, no `erfc`),
/// within 0.3% relative in the tail probability: for steering Newton
/// iterations whose result is then checked with the exact functions.
///
/// It uses the approximation of Borjesson and Sundberg (1979),
/// `sf(x) ~ phi(x) / ((1 - a) x + a sqrt(x^2 + b))` with `a = 0.339`,
/// `b = 5.510`, for `x >= 0`, and its mirror below 0.
#[inline]
pub fn approx_log_cdf_and_ratio(z: f64) -> (f64, f64) {
    const A: f64 = 0.339;
    const B: f64 = 5.510;
    let x = z.abs();
    let tail_over_pdf = 1.0 / ((1.0 - A) * x + A * (x * x + B).sqrt());
    let density = pdf(z);
    let tail = density * tail_over_pdf;
    if z >= 0.0 {
        // -ln(1 - q) = q + q^2/2 + q^3/3 + ..., whose first three terms are
        // within q^3 / 4 relative below q = 0.01: far inside the
        // approximation's own error, at a fraction of `ln_1p`'s cost.
        let log_cdf = if tail < 0.01 {
            -tail * (1.0 + tail * (0.5 + tail * (1.0 / 3.0)))
        } else {
            (-tail).ln_1p()
        };
        (log_cdf, density / (1.0 - tail))
    } else {
        // Phi(z) = tail, so ln Phi = ln phi + ln(tail / phi).
        (
            -0.5 * z * z - 0.5 * (2.0 * PI).ln() + tail_over_pdf.ln(),
            1.0 / tail_over_pdf,
        )
    }
}

/// The standard normal quantile, `Phi^-1(p)`.
///
/// Written here rather than taken from statrs because the evaluators need the
/// inverse of the survival function with full relative accuracy for tiny upper
/// tails ([`inverse_sf`]) and the inverse of a log-probability
/// ([`inverse_log_cdf`]), neither of which statrs offers. Method: Acklam's
/// rational approximation (relative error below 1.2e-9), then two Halley steps
/// against `erfc`, which bring it to a few ulp.
pub fn inverse_cdf(p: f64) -> f64 {
    if p.is_nan() {
        return f64::NAN;
    }
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    if p > 0.5 {
        -lower_quantile(1.0 - p)
    } else {
        lower_quantile(p)
    }
}

/// The upper quantile, `x` with `P(Z > x) = q`, accurate for tiny `q`.
pub fn inverse_sf(q: f64) -> f64 {
    -inverse_cdf(q)
}

/// `Phi^-1(exp(log_p))`: the quantile of a probability given by its logarithm,
/// usable where the probability itself underflows (`log_p < -700`).
pub fn inverse_log_cdf(log_p: f64) -> f64 {
    if log_p >= 0.0 {
        return f64::INFINITY;
    }
    if log_p > -700.0 {
        let p = log_p.exp();
        return if p > 0.5 {
            // 1 - p from the logarithm keeps its relative accuracy.
            -lower_quantile(-log_p.exp_m1())
        } else {
            lower_quantile(p)
        };
    }
    // Newton's method on ln Phi(x) = log_p, from the leading asymptotic term; the
    // derivative of ln Phi is the inverse Mills ratio, about -x in this range.
    let mut x = -(-2.0 * log_p).sqrt();
    for _ in 0..50 {
        let f = log_cdf(x) - log_p;
        let r = 1.0 / (x * x);
        let slope = -x * (1.0 + r - 2.0 * r * r); // phi(x) / Phi(x) for x << 0
        let step = f / slope;
        x -= step;
        if step.abs() <= 1e-15 * x.abs() {
            break;
        }
    }
    x
}

/// Relative error bound of [`acklam`] (its author's 1.15e-9), with a margin.
const ACKLAM_ERROR: f64 = 2e-9;

/// A value never above `Phi^-1(p)` and within about 2e-9 of it, without the
/// refinement step: for the bound's chords, which stay valid when their
/// probit coordinates are rounded down.
pub fn quantile_below(p: f64) -> f64 {
    if p.is_nan() || p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    let x = if p > 0.5 { -acklam(1.0 - p) } else { acklam(p) };
    // 1 - p is exact for p > 0.5 to within an ulp of p, far below the margin
    // except within 1e-7 of 1, where callers use `upper_quantile_below`.
    x - ACKLAM_ERROR * (1.0 + x.abs())
}

/// A value never above the `x` with `P(Z > x) = q`, within about 2e-9 of it.
pub fn upper_quantile_below(q: f64) -> f64 {
    if q.is_nan() || q >= 1.0 {
        return f64::NEG_INFINITY;
    }
    if q <= 0.0 {
        return f64::INFINITY;
    }
    let x = if q > 0.5 { acklam(1.0 - q) } else { -acklam(q) };
    x - ACKLAM_ERROR * (1.0 + x.abs())
}

/// [`quantile_below`] of `exp(log_p)`, usable where the probability underflows.
pub fn log_quantile_below(log_p: f64) -> f64 {
    if log_p >= 0.0 {
        return f64::INFINITY;
    }
    if log_p > -700.0 {
        let p = log_p.exp();
        let x = if p > 0.5 {
            -acklam(-log_p.exp_m1())
        } else {
            acklam(p)
        };
        return x - ACKLAM_ERROR * (1.0 + x.abs());
    }
    let x = inverse_log_cdf(log_p);
    x - 1e-12 * (1.0 + x.abs())
}

/// Acklam's rational approximation of `Phi^-1(p)` for `0 < p <= 0.5`.
fn acklam(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    if p < 0.024_25 {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    }
}

/// `Phi^-1(p)` for `0 < p <= 0.5`.
fn lower_quantile(p: f64) -> f64 {
    let mut x = acklam(p);
    // One Halley step on Phi(x) - p (cubic convergence: from Acklam's 1.2e-9
    // to well below an ulp); deep tails converge as well as the centre because
    // the step is taken relative to the density.
    for _ in 0..1 {
        let e = cdf(x) - p;
        if e == 0.0 {
            break;
        }
        let u = e / pdf(x);
        if !u.is_finite() {
            break;
        }
        x -= u / (1.0 + 0.5 * x * u);
    }
    x
}

/// Mean and variance of `clamp(X, lo, hi)` for `X ~ Normal(mean, sd^2)`.
///
/// With `a`, `b` the standardised bounds and `m = Phi(b) - Phi(a)` the mass
/// inside, the second moment is
/// `lo^2 Phi(a) + hi^2 (1 - Phi(b)) + mean^2 m + 2 mean sd (phi(a) - phi(b))
///  + sd^2 (m + a phi(a) - b phi(b))`.
pub fn clamped_moments(mean: f64, sd: f64, lo: f64, hi: f64) -> (f64, f64) {
    if sd == 0.0 || !mean.is_finite() {
        return (mean.clamp(lo, hi), 0.0);
    }
    let first = clamped_mean(mean, sd, lo, hi);
    let a = (lo - mean) / sd;
    let b = (hi - mean) / sd;
    let (pa, pb) = (pdf(a), pdf(b));
    let inside = cdf(b) - cdf(a);
    let a_pa = if a.is_finite() { a * pa } else { 0.0 };
    let b_pb = if b.is_finite() { b * pb } else { 0.0 };
    let below = if lo.is_finite() {
        lo * lo * cdf(a)
    } else {
        0.0
    };
    let above = if hi.is_finite() { hi * hi * sf(b) } else { 0.0 };
    let second = below
        + above
        + mean * mean * inside
        + 2.0 * mean * sd * (pa - pb)
        + sd * sd * (inside + a_pa - b_pb);
    (first, (second - first * first).max(0.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Asserts that `f` (named `name`) is within relative `tolerance` of each
    /// `(x, want)` reference value.
    fn assert_relative(name: &str, f: fn(f64) -> f64, cases: &[(f64, f64)], tolerance: f64) {
        for &(x, want) in cases {
            let got = f(x);
            assert!(
                ((got - want) / want).abs() < tolerance,
                "{name}({x}) = {got}, want {want}"
            );
        }
    }

    /// Quantiles computed with 50-digit arithmetic (mpmath).
    #[test]
    fn quantile_matches_high_precision_references() {
        let cases = [
            (1e-300, -37.047_096_299_361_2),
            (1e-100, -21.273_453_560_965_324),
            (1e-20, -9.262_340_089_798_408),
            (1e-12, -7.034_483_825_301_132),
            (1e-6, -4.753_424_308_822_899),
            (0.001, -3.090_232_306_167_813_5),
            (0.024_25, -1.972_961_051_311_884_8),
            (0.05, -1.644_853_626_951_472_7),
            (0.3, -0.524_400_512_708_040_8),
            (0.7, 0.524_400_512_708_040_8),
            (0.975, 1.959_963_984_540_054_2),
            (0.999_999, 4.753_424_308_822_899),
        ];
        for (p, want) in cases {
            let got = inverse_cdf(p);
            // 0.999999 is not exactly representable: its error in p is ~1e-17
            // absolute, which moves the quantile by ~1e-11 relative.
            let tolerance = if p > 0.99 { 1e-10 } else { 4e-15 };
            assert!(
                ((got - want) / want).abs() < tolerance,
                "inverse_cdf({p}) = {got}, want {want}"
            );
        }
        assert_eq!(inverse_cdf(0.5), 0.0);
        assert_eq!(inverse_cdf(0.0), f64::NEG_INFINITY);
        assert_eq!(inverse_cdf(1.0), f64::INFINITY);
    }

    #[test]
    fn the_quick_quantiles_are_never_above_the_exact_ones() {
        let mut p = 1e-300;
        while p < 1.0 {
            for q in [p, 1.0 - p] {
                let exact = inverse_cdf(q);
                let quick = quantile_below(q);
                assert!(quick <= exact, "quantile_below({q})");
                if q > 1e-300 && q < 1.0 - 1e-7 {
                    assert!(
                        exact - quick < 1e-8 * (1.0 + exact.abs()),
                        "{q}: {quick} vs {exact}"
                    );
                }
                let log_quick = log_quantile_below(q.ln());
                assert!(log_quick <= exact + 1e-15, "log_quantile_below({q})");
            }
            let up = upper_quantile_below(p);
            assert!(up <= inverse_sf(p) && inverse_sf(p) - up < 1e-8 * (1.0 + up.abs()));
            p *= 3.7;
        }
        assert!(log_quantile_below(-2000.0) <= inverse_log_cdf(-2000.0));
    }

    #[test]
    fn inverse_survival_is_accurate_in_the_upper_tail() {
        for q in [1e-12, 1e-8, 0.01, 0.2] {
            let x = inverse_sf(q);
            assert!(
                ((sf(x) - q) / q).abs() < 1e-13,
                "sf(inverse_sf({q})) = {}",
                sf(x)
            );
        }
    }

    /// ln Phi(x) computed with mpmath.
    #[test]
    fn log_cdf_matches_references_where_the_cdf_underflows() {
        let cases = [
            (-40.0, -804.608_442_013_753_8),
            (-38.0, -726.557_216_018_820_1),
            (-30.0, -454.321_243_956_343_2),
            (-20.0, -203.917_155_371_097_26),
            (-5.0, -15.064_998_393_988_726),
            (0.0, -std::f64::consts::LN_2),
            (5.0, -2.866_516_129_637_636e-7),
            (10.0, -7.619_853_024_160_526e-24),
        ];
        assert_relative("log_cdf", log_cdf, &cases, 1e-13);
    }

    #[test]
    fn log_cdf_and_ratio_agree_with_their_parts() {
        for z in [-35.0, -31.0, -29.0, -6.0, -1.0, 0.0, 0.5, 3.0, 9.0] {
            let (l, r) = log_cdf_and_ratio(z);
            assert!(((l - log_cdf(z)) / l).abs() < 1e-12, "log at {z}");
            let want = (pdf(z).ln() - log_cdf(z)).exp();
            assert!(
                ((r - want) / want).abs() < 1e-9,
                "ratio at {z}: {r} vs {want}"
            );
        }
    }

    #[test]
    fn the_approximation_steers_close_to_the_exact_values() {
        for z in [-40.0, -8.0, -2.0, -0.5, 0.0, 0.5, 2.0, 5.0, 9.0] {
            let (l, r) = log_cdf_and_ratio(z);
            let (al, ar) = approx_log_cdf_and_ratio(z);
            // The smaller of Phi(z) and 1 - Phi(z), to within 0.3% relative.
            let tail = |log_cdf: f64| {
                if z >= 0.0 {
                    -log_cdf.exp_m1()
                } else {
                    log_cdf.exp()
                }
            };
            let (t, at) = (tail(l), tail(al));
            if t > 0.0 {
                assert!(((t - at) / t).abs() < 3e-3, "tail at {z}: {at} vs {t}");
            } else {
                assert!((l - al).abs() < 3e-3 * l.abs(), "log at {z}");
            }
            assert!(((r - ar) / r).abs() < 1e-2, "ratio at {z}: {ar} vs {r}");
        }
    }

    #[test]
    fn inverse_log_cdf_inverts_log_cdf_far_out() {
        for x in [-45.0, -38.5, -30.0, -3.0, 0.5, 4.0] {
            let back = inverse_log_cdf(log_cdf(x));
            assert!(((back - x) / x).abs() < 1e-12, "{x} -> {back}");
        }
    }

    #[test]
    fn clamped_moments_match_numerical_integration() {
        // Trapezoid integration of the clamped variable, fine enough for 1e-7.
        let (m, s, lo, hi) = (10.0, 4.0, 7.0, 15.0);
        let n = 200_000;
        let (x0, x1) = (m - 12.0 * s, m + 12.0 * s);
        let h = (x1 - x0) / n as f64;
        let (mut e1, mut e2) = (0.0, 0.0);
        for i in 0..=n {
            let x: f64 = x0 + i as f64 * h;
            let w = if i == 0 || i == n { 0.5 } else { 1.0 } * h * pdf((x - m) / s) / s;
            let c = x.clamp(lo, hi);
            e1 += w * c;
            e2 += w * c * c;
        }
        let (mean, var) = clamped_moments(m, s, lo, hi);
        assert!((mean - e1).abs() < 1e-7, "{mean} vs {e1}");
        assert!(
            (var - (e2 - e1 * e1)).abs() < 1e-6,
            "{var} vs {}",
            e2 - e1 * e1
        );
        assert_eq!(clamped_moments(5.0, 0.0, 6.0, 9.0), (6.0, 0.0));
        let (_, free) = clamped_moments(3.0, 2.0, f64::NEG_INFINITY, f64::INFINITY);
        assert!((free - 4.0).abs() < 1e-12);
    }

    /// Reference values of Phi computed with 50-digit arithmetic (mpmath).
    #[test]
    fn cdf_matches_high_precision_references() {
        let cases = [
            (0.0, 0.5),
            (1.0, 0.841_344_746_068_542_9),
            (-1.0, 0.158_655_253_931_457_05),
            (1.959_963_984_540_054, 0.975),
            (-5.0, 2.866_515_718_791_939e-7),
            (-10.0, 7.619_853_024_160_527e-24),
        ];
        assert_relative("cdf", cdf, &cases, 1e-14);
    }

    #[test]
    fn the_cheap_tail_bounds_are_upper_bounds_close_to_the_tail() {
        for x in [0.0, 3.0, 7.9, 8.0, 8.5, 12.0, 30.0] {
            let (exact, bound) = (sf(x), sf_upper(x));
            assert!(bound >= exact, "at {x}");
            assert!(
                bound <= exact * (1.0 + 2.0 * FAST_SF_ERROR),
                "at {x}: {bound} vs {exact}"
            );
            assert_eq!(cdf_upper(-x), bound);
        }
    }

    /// The fast tail is within its stated error of `libm`'s over the range
    /// where probabilities are representable (step 1e-3 over `[-38, 38]`),
    /// and the bounds built on it lie on the safe side of `libm`'s values there
    /// and beyond.
    #[test]
    fn the_fast_tail_is_within_its_stated_error_over_the_range() {
        let mut worst: f64 = 0.0;
        for k in 0..=76_000 {
            let x = -38.0 + k as f64 * 1e-3;
            let exact = sf(x);
            if x >= 0.0 {
                worst = worst.max((fast_sf(x) / exact - 1.0).abs());
            }
            let up = sf_upper(x);
            assert!(up >= exact, "sf_upper({x}) = {up} < {exact}");
            assert!(
                up <= exact * (1.0 + 2.0 * FAST_SF_ERROR),
                "sf_upper({x}) = {up} vs {exact}"
            );
            let (log_exact, log_low) = (log_cdf(x), log_cdf_lower(x));
            assert!(
                log_low <= log_exact,
                "log_cdf_lower({x}) = {log_low} > {log_exact}"
            );
            assert!(
                log_exact - log_low <= 3.0 * FAST_SF_ERROR * (1.0 + 1e-6 * log_exact.abs()),
                "log_cdf_lower({x}) = {log_low} vs {log_exact}"
            );
        }
        assert!(worst < 1.1e-7, "largest relative error {worst}");
        for x in [-45.0, -100.0, -1e3] {
            assert!(log_cdf_lower(x) <= log_cdf(x));
            assert!(log_cdf(x) - log_cdf_lower(x) < 1e-12 * log_cdf(x).abs() + 3.0 * FAST_SF_ERROR);
        }
        assert_eq!(log_cdf_lower(f64::NEG_INFINITY), f64::NEG_INFINITY);
    }

    #[test]
    fn survival_is_the_mirror_of_the_cdf() {
        for x in [-3.0, -0.5, 0.0, 0.7, 4.0] {
            assert!((sf(x) - cdf(-x)).abs() < 1e-16);
        }
    }

    #[test]
    fn clamped_mean_without_clamping_is_the_mean() {
        let m = clamped_mean(100.0, 10.0, 0.0, f64::INFINITY);
        assert!((m - 100.0).abs() < 1e-9, "{m}");
    }

    #[test]
    fn clamped_mean_at_zero_is_sd_over_root_two_pi_for_a_centred_normal() {
        // E[max(X, 0)] for X ~ N(0, s^2) is s / sqrt(2 pi).
        let s = 3.0;
        let m = clamped_mean(0.0, s, 0.0, f64::INFINITY);
        assert!((m - s / (2.0 * PI).sqrt()).abs() < 1e-12, "{m}");
    }

    #[test]
    fn clamped_mean_of_a_point_mass_is_clamped() {
        assert_eq!(clamped_mean(5.0, 0.0, 10.0, 20.0), 10.0);
        assert_eq!(clamped_mean(25.0, 0.0, 10.0, 20.0), 20.0);
        assert_eq!(clamped_mean(15.0, 0.0, 10.0, 20.0), 15.0);
    }

    #[test]
    fn symmetric_clamping_keeps_the_mean() {
        let m = clamped_mean(50.0, 20.0, 40.0, 60.0);
        assert!((m - 50.0).abs() < 1e-12, "{m}");
    }
}
