//! Comparisons of group means and their distributions: the one-way analysis of
//! variance, Levene's test in its Brown-Forsythe form, Tukey's honestly
//! significant differences, the Friedman rank test of repeated measures, and
//! the special functions behind them (the regularized incomplete beta function
//! with Fisher's F and Student's t tails, and the studentized range).
//!
//! Each test reproduces an R function: [`one_way_anova`] is
//! `anova(aov(y ~ g))`, [`levene`] is `car::leveneTest(y ~ g)` (centred on the
//! group medians, its default), [`tukey_hsd`] is `TukeyHSD(aov(y ~ g))` and
//! [`friedman`] is `friedman.test`; [`studentized_range_cdf`] and
//! [`studentized_range_quantile`] are `ptukey` and `qtukey` with one range.
//! The tests check them against R's published outputs and against SciPy.
//!
//! # References
//!
//! - W. H. Press, S. A. Teukolsky, W. T. Vetterling and B. P. Flannery (2007),
//!   *Numerical Recipes*, 3rd ed., section 6.4: the continued fraction of the
//!   incomplete beta function, evaluated by the modified Lentz method.
//! - A. R. DiDonato and A. H. Morris (1992), "Algorithm 708: significant digit
//!   computation of the incomplete beta function ratios", *ACM Transactions on
//!   Mathematical Software* 18, 360-373: the prefactor `x^a y^b / B(a, b)`
//!   through Stirling's series, which keeps large parameters accurate.
//! - M. M. Copenhaver and B. Holland (1988), "Computation of the distribution
//!   of the maximum studentized range statistic with application to multiple
//!   significance testing of simple effects", *Journal of Statistical
//!   Computation and Simulation* 30, 1-15: the studentized range's cdf as a
//!   double integral by Gauss-Legendre quadrature, the algorithm of R's
//!   `ptukey`.
//! - C. Y. Kramer (1956), "Extension of multiple range tests to group means
//!   with unequal numbers of replications", *Biometrics* 12, 307-310.
//! - M. B. Brown and A. B. Forsythe (1974), "Robust tests for the equality of
//!   variances", *Journal of the American Statistical Association* 69, 364-367.
//! - M. Friedman (1937), "The use of ranks to avoid the assumption of normality
//!   implicit in the analysis of variance", *JASA* 32, 675-701; the tie
//!   correction as in Hollander and Wolfe (1973), *Nonparametric Statistical
//!   Methods*, and R's `friedman.test`.

use std::sync::OnceLock;

use serde::Serialize;

use super::{StatsError, check_finite, chi_squared_sf, grouped_values, mean, median, mid_ranks};
use crate::normal;

// ---------------------------------------------------------------------------
// The incomplete beta function and the F and t tails.

/// `ln Gamma(z) - ((z - 1/2) ln z - z + ln(2 pi) / 2)`, the remainder of
/// Stirling's approximation, for `z > 0`.
fn stirling_remainder(z: f64) -> f64 {
    if z >= 10.0 {
        // The asymptotic series; its first omitted term, 1 / (156 z^13), is
        // below 1e-15 from z = 10 on.
        let r = 1.0 / (z * z);
        let series = [
            1.0 / 12.0,
            -1.0 / 360.0,
            1.0 / 1260.0,
            -1.0 / 1680.0,
            1.0 / 1188.0,
            -691.0 / 360_360.0,
        ];
        series.iter().rev().fold(0.0, |acc, c| acc * r + c) / z
    } else {
        libm::lgamma(z) - ((z - 0.5) * z.ln() - z + 0.5 * (2.0 * std::f64::consts::PI).ln())
    }
}

/// `ln(x^a y^b / B(a, b))` with `y = 1 - x`, written (as DiDonato and Morris
/// do) so that nothing large cancels: with Stirling's approximation of the
/// three gamma functions the power terms become `a ln(x (a + b) / a) + b ln(y
/// (a + b) / b)`, each the logarithm of a number near 1 where the
/// distribution has its mass, taken by `ln_1p`.
fn ln_beta_prefactor(a: f64, b: f64, x: f64, y: f64) -> f64 {
    let s = a + b;
    // x (a + b) / a - 1 = (x b - y a) / a, and likewise for b.
    let d = x * b - y * a;
    // Each term by ln_1p where its ratio is near 1 (where ln would lose the
    // digits of the ratio's distance from 1), by ln elsewhere (where ln_1p
    // would lose those of a ratio near 0).
    let term = |p: f64, ratio: f64, excess: f64| {
        if (0.5..2.0).contains(&ratio) {
            p * (excess / p).ln_1p()
        } else {
            p * ratio.ln()
        }
    };
    term(a, x * s / a, d)
        + term(b, y * s / b, -d)
        + 0.5 * (a * b / (2.0 * std::f64::consts::PI * s)).ln()
        + stirling_remainder(s)
        - stirling_remainder(a)
        - stirling_remainder(b)
}

/// The continued fraction of `I_x(a, b)` (Numerical Recipes' `betacf`), by the
/// modified Lentz method; converges fast for `x < (a + 1) / (a + b + 2)`.
fn beta_continued_fraction(a: f64, b: f64, x: f64, y: f64) -> f64 {
    const EPS: f64 = 1e-16;
    const TINY: f64 = 1e-300;
    const MAX_TERMS: usize = 10_000;
    let guard = |v: f64| if v.abs() < TINY { TINY } else { v };
    let (qab, qap, qam) = (a + b, a + 1.0, a - 1.0);
    let mut c = 1.0;
    // 1 - (a + b) x / (a + 1), written as (a y + 1 - b x) / (a + 1) because
    // near the switch point, for large a, the difference cancels.
    let mut d = 1.0 / guard((a * y + (1.0 - b * x)) / qap);
    let mut h = d;
    for m in 1..=MAX_TERMS {
        let m = m as f64;
        let m2 = 2.0 * m;
        // The even step of the fraction.
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 / guard(1.0 + aa * d);
        c = guard(1.0 + aa / c);
        h *= d * c;
        // The odd step.
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 / guard(1.0 + aa * d);
        c = guard(1.0 + aa / c);
        let delta = d * c;
        h *= delta;
        if (delta - 1.0).abs() < EPS {
            break;
        }
    }
    h
}

/// `(I_x(a, b), 1 - I_x(a, b))` with `y = 1 - x` given separately, so that
/// callers who know `1 - x` exactly (the F and t tails) lose nothing to it,
/// and each of the pair is computed directly where it is the small one.
fn beta_inc_pair(a: f64, b: f64, x: f64, y: f64) -> (f64, f64) {
    if x <= 0.0 {
        return (0.0, 1.0);
    }
    if y <= 0.0 {
        return (1.0, 0.0);
    }
    // The symmetry I_x(a, b) = 1 - I_y(b, a) puts the fraction where it converges.
    if x < (a + 1.0) / (a + b + 2.0) {
        let lower = ln_beta_prefactor(a, b, x, y).exp() * beta_continued_fraction(a, b, x, y) / a;
        (lower, 1.0 - lower)
    } else {
        let upper = ln_beta_prefactor(b, a, y, x).exp() * beta_continued_fraction(b, a, y, x) / b;
        (1.0 - upper, upper)
    }
}

/// The regularized incomplete beta function
/// `I_x(a, b) = B(x; a, b) / B(a, b)` for `a, b > 0` and `0 <= x <= 1`.
///
/// The continued fraction of Numerical Recipes (section 6.4) by the modified
/// Lentz method, on whichever side of `x = (a + 1) / (a + b + 2)` it converges
/// fast (the symmetry `I_x(a, b) = 1 - I_{1-x}(b, a)`), with the prefactor
/// `x^a (1-x)^b / B(a, b)` through Stirling's series as DiDonato and Morris
/// (1992) write it, so that large `a` and `b` lose nothing to cancelling
/// log-gamma values. Against closed forms and SciPy's `betainc` the relative
/// error is below 1e-13 for values above 1e-100 (see the tests; measured on a
/// grid of `a, b` from 0.5 to 5e4). The exception is one parameter above about
/// 1e4 with the other small and `x` near the switch point, where the fraction
/// keeps about 12 digits (an F tail with 1e5 denominator degrees of freedom is
/// off by 1.5e-12 relative); DiDonato and Morris's asymptotic expansions for
/// that corner are not implemented. NaN outside the domain.
pub fn beta_inc(a: f64, b: f64, x: f64) -> f64 {
    if !(a > 0.0 && b > 0.0 && (0.0..=1.0).contains(&x)) || a.is_infinite() || b.is_infinite() {
        return f64::NAN;
    }
    beta_inc_pair(a, b, x, 1.0 - x).0
}

/// The upper tail `P(F > f)` of Fisher's F distribution with `df1` and `df2`
/// degrees of freedom (positive, not necessarily integer):
/// `I_{df2 / (df2 + df1 f)}(df2 / 2, df1 / 2)`. 1 for `f <= 0`, NaN for
/// degrees of freedom that are not positive.
pub fn f_sf(f: f64, df1: f64, df2: f64) -> f64 {
    if !(df1 > 0.0 && df2 > 0.0) || f.is_nan() {
        return f64::NAN;
    }
    if f <= 0.0 {
        return 1.0;
    }
    if f.is_infinite() {
        return 0.0;
    }
    let denominator = df2 + df1 * f;
    beta_inc_pair(
        0.5 * df2,
        0.5 * df1,
        df2 / denominator,
        df1 * f / denominator,
    )
    .0
}

/// The two-sided tail `P(|T| > |t|)` of Student's t distribution with `df`
/// degrees of freedom (positive, not necessarily integer):
/// `I_{df / (df + t^2)}(df / 2, 1 / 2)`. NaN for `df` not positive.
pub fn t_sf_two_sided(t: f64, df: f64) -> f64 {
    if df.is_nan() || df <= 0.0 || t.is_nan() {
        return f64::NAN;
    }
    if t.is_infinite() {
        return 0.0;
    }
    let t2 = t * t;
    let denominator = df + t2;
    beta_inc_pair(0.5 * df, 0.5, df / denominator, t2 / denominator).0
}

// ---------------------------------------------------------------------------
// One-way analysis of variance and Levene's test.

/// The one-way analysis of variance: R's `anova(aov(y ~ g))`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct OneWayAnova {
    /// `MS_between / MS_within`.
    pub f: f64,
    /// Groups minus 1.
    pub df_between: f64,
    /// Values minus groups.
    pub df_within: f64,
    /// `P(F > f)` under equal means.
    pub p: f64,
    /// The pooled within-group variance (the residual mean square).
    pub ms_within: f64,
}

/// The groups' checks common to the tests of group means: at least two groups,
/// none empty, every value finite, and more values than groups.
fn check_groups(test: &'static str, groups: &[&[f64]]) -> Result<(), StatsError> {
    let all = grouped_values(test, groups)?;
    if all.len() <= groups.len() {
        return Err(StatsError::TooFew {
            test,
            needed: groups.len() + 1,
            found: all.len(),
        });
    }
    Ok(())
}

/// The analysis of variance once the groups are checked.
fn anova_of(test: &'static str, groups: &[&[f64]]) -> Result<OneWayAnova, StatsError> {
    let n: usize = groups.iter().map(|g| g.len()).sum();
    let grand = groups.iter().flat_map(|g| g.iter()).sum::<f64>() / n as f64;
    let (mut ss_between, mut ss_within) = (0.0, 0.0);
    for g in groups {
        let m = mean(g);
        ss_between += g.len() as f64 * (m - grand) * (m - grand);
        ss_within += g.iter().map(|x| (x - m) * (x - m)).sum::<f64>();
    }
    let df_between = (groups.len() - 1) as f64;
    let df_within = (n - groups.len()) as f64;
    let ms_within = ss_within / df_within;
    // A perfect fit inside the groups (every group constant) leaves F undefined
    // when the groups agree too, and infinite otherwise, as R says it.
    let scale = groups
        .iter()
        .flat_map(|g| g.iter())
        .fold(0.0f64, |m, x| m.max(x.abs()));
    if ss_between <= (1e-15 * scale).powi(2) * n as f64 && ss_within == 0.0 {
        return Err(StatsError::AllEqual { test });
    }
    let f = (ss_between / df_between) / ms_within;
    Ok(OneWayAnova {
        f,
        df_between,
        df_within,
        p: f_sf(f, df_between, df_within),
        ms_within,
    })
}

/// The one-way analysis of variance of the groups' means, as R's
/// `anova(aov(y ~ g))`: `F = (SS_between / (k - 1)) / (SS_within / (N - k))`
/// with the upper tail of F(k - 1, N - k) as the p-value.
///
/// Errors: fewer than two groups, an empty group, a value not finite, no more
/// values than groups, or all values equal. When only the groups are constant
/// (but differ), F is infinite and p is 0.
pub fn one_way_anova(groups: &[&[f64]]) -> Result<OneWayAnova, StatsError> {
    const TEST: &str = "the analysis of variance";
    check_groups(TEST, groups)?;
    anova_of(TEST, groups)
}

/// Levene's test of equal variances in the groups.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Levene {
    /// The analysis of variance's F on the absolute deviations.
    pub f: f64,
    /// Groups minus 1.
    pub df1: f64,
    /// Values minus groups.
    pub df2: f64,
    /// `P(F > f)` under equal spreads.
    pub p: f64,
}

/// Levene's test of equal variances in Brown and Forsythe's (1974) robust form:
/// the one-way analysis of variance of the absolute deviations from each
/// group's median. This is the default of R's `car::leveneTest` (`center =
/// median`) and SciPy's `levene(center = 'median')`.
///
/// Errors: as [`one_way_anova`] on the values, and [`StatsError::AllEqual`]
/// when every value equals its group's median.
pub fn levene(groups: &[&[f64]]) -> Result<Levene, StatsError> {
    const TEST: &str = "Levene's test";
    check_groups(TEST, groups)?;
    let deviations: Vec<Vec<f64>> = groups
        .iter()
        .map(|g| {
            let centre = median(g);
            g.iter().map(|x| (x - centre).abs()).collect()
        })
        .collect();
    let refs: Vec<&[f64]> = deviations.iter().map(Vec::as_slice).collect();
    let anova = anova_of(TEST, &refs)?;
    Ok(Levene {
        f: anova.f,
        df1: anova.df_between,
        df2: anova.df_within,
        p: anova.p,
    })
}

// ---------------------------------------------------------------------------
// The studentized range.

/// The nodes and weights of 16-point Gauss-Legendre quadrature on [-1, 1],
/// found once by Newton's method on the Legendre polynomial (to rounding).
fn gauss_legendre_16() -> &'static [(f64, f64); 16] {
    static RULE: OnceLock<[(f64, f64); 16]> = OnceLock::new();
    RULE.get_or_init(|| {
        const N: usize = 16;
        let mut rule = [(0.0, 0.0); N];
        for i in 0..N / 2 {
            // Tricomi's initial guess of the i-th largest root.
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (N as f64 + 0.5)).cos();
            let mut derivative = 0.0;
            for _ in 0..100 {
                // P_N(x) and P_{N-1}(x) by the three-term recurrence.
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=N {
                    let k = k as f64;
                    let p2 = ((2.0 * k - 1.0) * x * p1 - (k - 1.0) * p0) / k;
                    p0 = p1;
                    p1 = p2;
                }
                derivative = N as f64 * (x * p1 - p0) / (x * x - 1.0);
                let step = p1 / derivative;
                x -= step;
                if step.abs() < 1e-16 {
                    break;
                }
            }
            let weight = 2.0 / ((1.0 - x * x) * derivative * derivative);
            rule[i] = (x, weight);
            rule[N - 1 - i] = (-x, weight);
        }
        rule
    })
}

/// `integral of f over [lo, hi]` by the 16-point rule.
fn gauss_legendre(lo: f64, hi: f64, f: impl Fn(f64) -> f64) -> f64 {
    let (centre, half) = (0.5 * (lo + hi), 0.5 * (hi - lo));
    half * gauss_legendre_16()
        .iter()
        .map(|&(x, w)| w * f(centre + half * x))
        .sum::<f64>()
}

/// `P(R < w)` for the range `R` of `groups` independent standard normal values.
///
/// With `x` the largest value, `P(R < w) = k integral phi(x) (Phi(x) -
/// Phi(x - w))^(k - 1) dx`, the inner probability of Copenhaver and Holland's
/// double integral. The integrand is negligible beyond `|x| = 8.5` (where the
/// density is below 1e-16), and over [-8.5, 8.5] panels of width 1/2 resolve
/// it for any `w`. `Phi(x) - Phi(x - w)` is taken as a difference of upper
/// tails right of `w / 2` so that it keeps its digits when both are near 1.
fn range_cdf(w: f64, groups: f64) -> f64 {
    if w <= 0.0 {
        return 0.0;
    }
    const LIMIT: f64 = 8.5;
    const PANEL: f64 = 0.5;
    let integrand = |x: f64| {
        let inside = if x > 0.5 * w {
            normal::sf(x - w) - normal::sf(x)
        } else {
            normal::cdf(x) - normal::cdf(x - w)
        };
        normal::pdf(x) * inside.powf(groups - 1.0)
    };
    let panels = (2.0 * LIMIT / PANEL).round() as usize;
    let total: f64 = (0..panels)
        .map(|i| {
            let lo = -LIMIT + i as f64 * PANEL;
            gauss_legendre(lo, lo + PANEL, integrand)
        })
        .sum();
    (groups * total).min(1.0)
}

/// The cdf `P(Q < q)` of the studentized range of `groups` means with `df`
/// degrees of freedom for their standard error: R's `ptukey(q, groups, df)`.
///
/// Following Copenhaver and Holland (1988), the algorithm of R's `ptukey`:
/// `Q = R / s` with `R` the range of `groups` standard normal values and
/// `s^2` an independent chi-squared over `df`, so `P(Q < q) = integral f(s)
/// P(R < q s) ds` with `f` the density of `s`, both integrals by
/// Gauss-Legendre quadrature on panels. Here the outer integral runs over `t
/// = ln s`, where the density `df^(df/2) / (Gamma(df/2) 2^(df/2 - 1)) s^df
/// exp(-df s^2 / 2)` (in `t`) peaks at `t = 0` for every `df` with a width of
/// about `1 / sqrt(2 df)` and decays smoothly on both sides, so panels of a
/// fixed share of that width, taken outward from 0 until they add nothing,
/// need no special case at small `df`; an infinite `df` is the range itself.
/// `groups >= 2` (not necessarily integer), `df > 0`; NaN otherwise. Agrees
/// with SciPy's `studentized_range` to about 1e-12 (see the tests).
pub fn studentized_range_cdf(q: f64, groups: f64, df: f64) -> f64 {
    if !(groups >= 2.0 && df > 0.0) || q.is_nan() || groups.is_infinite() {
        return f64::NAN;
    }
    if q <= 0.0 {
        return 0.0;
    }
    if q.is_infinite() {
        return 1.0;
    }
    if df.is_infinite() {
        return range_cdf(q, groups);
    }
    // ln f(t) up to its constant: df t - df e^(2t) / 2, 0 at the peak t = 0
    // after subtracting -df / 2.
    let log_density = |t: f64| df * t - 0.5 * df * ((2.0 * t).exp() - 1.0);
    let log_norm =
        0.5 * df * (0.5 * df).ln() - libm::lgamma(0.5 * df) + std::f64::consts::LN_2 - 0.5 * df;
    let integrand = |t: f64| (log_norm + log_density(t)).exp() * range_cdf(q * t.exp(), groups);
    let panel = (0.7 / df.sqrt()).min(0.35);
    // A panel adds nothing once the density falls below e^-40 of its peak
    // (the range's probability is at most 1) or, on the left where the
    // integrand rises monotonically towards 0, below 1e-17 of the sum so far.
    const DROP: f64 = -40.0;
    const MAX_PANELS: usize = 2000;
    let mut total = 0.0;
    for i in 0..MAX_PANELS {
        let lo = i as f64 * panel;
        if log_density(lo) < DROP {
            break;
        }
        total += gauss_legendre(lo, lo + panel, integrand);
    }
    for i in 0..MAX_PANELS {
        let hi = -(i as f64) * panel;
        if log_density(hi) < DROP {
            break;
        }
        let part = gauss_legendre(hi - panel, hi, integrand);
        total += part;
        if part < 1e-17 * total {
            break;
        }
    }
    total.clamp(0.0, 1.0)
}

/// The `p` quantile of the studentized range (R's `qtukey(p, groups, df)`):
/// the root of [`studentized_range_cdf`]` = p`, bracketed by doubling and
/// found by Brent's method to 1e-12 relative. NaN for `p` outside (0, 1) or
/// parameters outside the cdf's domain.
pub fn studentized_range_quantile(p: f64, groups: f64, df: f64) -> f64 {
    if !(p > 0.0 && p < 1.0 && groups >= 2.0 && df > 0.0) || groups.is_infinite() {
        return f64::NAN;
    }
    let excess = |q: f64| studentized_range_cdf(q, groups, df) - p;
    let (mut lo, mut hi) = (0.0, 1.0);
    let mut f_hi = excess(hi);
    while f_hi < 0.0 {
        lo = hi;
        hi *= 2.0;
        f_hi = excess(hi);
        if hi > 1e12 {
            return f64::INFINITY;
        }
    }
    brent_root(excess, lo, hi, -p, f_hi, 1e-12)
}

/// A root of `f` in `[a, b]`, where `f(a)` and `f(b)` (given) differ in sign,
/// by Brent's (1973, *Algorithms for Minimization without Derivatives*,
/// chapter 4) method: inverse quadratic interpolation or the secant, falling
/// back to bisection whenever they would converge slower than it; stops when
/// the bracket is below `relative` of the root (plus a tiny absolute floor).
fn brent_root(f: impl Fn(f64) -> f64, a: f64, b: f64, fa: f64, fb: f64, relative: f64) -> f64 {
    let (mut a, mut b, mut fa, mut fb) = (a, b, fa, fb);
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..200 {
        if fb * fc > 0.0 {
            // Keep the root between b and c.
            c = a;
            fc = fa;
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            a = b;
            b = c;
            c = a;
            fa = fb;
            fb = fc;
            fc = fa;
        }
        let tolerance = 2.0 * f64::EPSILON * b.abs() + 0.5 * relative * b.abs() + 1e-300;
        let m = 0.5 * (c - b);
        if m.abs() <= tolerance || fb == 0.0 {
            return b;
        }
        if e.abs() >= tolerance && fa.abs() > fb.abs() {
            let s = fb / fa;
            let (mut p, mut q) = if a == c {
                // The secant.
                (2.0 * m * s, 1.0 - s)
            } else {
                // Inverse quadratic interpolation.
                let q = fa / fc;
                let r = fb / fc;
                (
                    s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0)),
                    (q - 1.0) * (r - 1.0) * (s - 1.0),
                )
            };
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (tolerance * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        a = b;
        fa = fb;
        b += if d.abs() > tolerance {
            d
        } else {
            tolerance.copysign(m)
        };
        fb = f(b);
    }
    b
}

// ---------------------------------------------------------------------------
// Tukey's honestly significant differences.

/// One pairwise comparison of [`tukey_hsd`]: R's row "b-a".
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TukeyPair {
    /// The first group's index.
    pub a: usize,
    /// The second group's index (`a < b`).
    pub b: usize,
    /// `mean[b] - mean[a]`.
    pub diff: f64,
    /// The lower end of the simultaneous confidence interval of `diff`.
    pub lower: f64,
    /// Its upper end.
    pub upper: f64,
    /// The p-value adjusted for all the pairs (the studentized range's upper tail).
    pub p_adj: f64,
}

/// Tukey's honestly significant differences of every pair of group means, as
/// R's `TukeyHSD(aov(y ~ g), conf.level = confidence)`: the Tukey-Kramer form
/// for unequal sizes, with the standard error
/// `sqrt(MS_within / 2 (1 / n_a + 1 / n_b))` of each difference, the interval
/// `diff -+ qtukey(confidence, k, N - k) se` and the adjusted p-value
/// `P(Q > |diff| / se)` for the studentized range of `k` means. Pairs come in
/// R's order: (0, 1), (0, 2), ..., (1, 2), ...
///
/// Errors: as [`one_way_anova`], and a confidence outside (0, 1).
pub fn tukey_hsd(groups: &[&[f64]], confidence: f64) -> Result<Vec<TukeyPair>, StatsError> {
    const TEST: &str = "Tukey's HSD";
    if !(confidence > 0.0 && confidence < 1.0) {
        return Err(StatsError::OutOfRange {
            test: TEST,
            what: "the confidence level",
            value: confidence,
        });
    }
    check_groups(TEST, groups)?;
    let anova = anova_of(TEST, groups)?;
    let k = groups.len() as f64;
    let means: Vec<f64> = groups.iter().map(|g| mean(g)).collect();
    let q_crit = studentized_range_quantile(confidence, k, anova.df_within);
    let mut pairs = Vec::with_capacity(groups.len() * (groups.len() - 1) / 2);
    for a in 0..groups.len() {
        for b in a + 1..groups.len() {
            let diff = means[b] - means[a];
            let se = (0.5
                * anova.ms_within
                * (1.0 / groups[a].len() as f64 + 1.0 / groups[b].len() as f64))
                .sqrt();
            let p_adj = 1.0 - studentized_range_cdf(diff.abs() / se, k, anova.df_within);
            pairs.push(TukeyPair {
                a,
                b,
                diff,
                lower: diff - q_crit * se,
                upper: diff + q_crit * se,
                p_adj: p_adj.clamp(0.0, 1.0),
            });
        }
    }
    Ok(pairs)
}

// ---------------------------------------------------------------------------
// Friedman.

/// The Friedman rank sum test of repeated measures.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Friedman {
    /// The statistic (chi-squared under no treatment effect), corrected for ties.
    pub statistic: f64,
    /// Treatments minus 1.
    pub df: usize,
    /// The upper tail of the chi-squared distribution with `df` degrees of freedom.
    pub p: f64,
}

/// The Friedman test that `k` treatments do not differ, from blocks (one
/// subject's values under the `k` treatments each, in the same order), as
/// R's `friedman.test` on the matrix with one row per block.
///
/// Each block's values are replaced by their mid-ranks, `R_j` is treatment
/// `j`'s rank sum over the `n` blocks, and
/// `statistic = 12 sum (R_j - n (k + 1) / 2)^2 / (n k (k + 1) - sum (t^3 - t) / (k - 1))`
/// over the groups of `t` tied values within blocks; the p-value is the
/// chi-squared upper tail with `k - 1` degrees of freedom.
///
/// Errors: no blocks, fewer than two treatments, blocks of different lengths,
/// a value not finite, or every block with all its values equal.
pub fn friedman(blocks: &[&[f64]]) -> Result<Friedman, StatsError> {
    const TEST: &str = "the Friedman test";
    if blocks.is_empty() {
        return Err(StatsError::TooFew {
            test: TEST,
            needed: 1,
            found: 0,
        });
    }
    let k = blocks[0].len();
    if k < 2 {
        return Err(StatsError::TooFewGroups {
            test: TEST,
            needed: 2,
            found: k,
        });
    }
    if let Some(block) = blocks.iter().find(|b| b.len() != k) {
        return Err(StatsError::LengthMismatch {
            test: TEST,
            what: "a block",
            expected: k,
            found: block.len(),
        });
    }
    let all: Vec<f64> = blocks.iter().flat_map(|b| b.iter().copied()).collect();
    check_finite(TEST, &all)?;
    let mut rank_sums = vec![0.0; k];
    let mut ties = 0.0;
    for block in blocks {
        let (ranks, block_ties) = mid_ranks(block);
        for (sum, r) in rank_sums.iter_mut().zip(ranks) {
            *sum += r;
        }
        ties += block_ties;
    }
    let (n, kf) = (blocks.len() as f64, k as f64);
    let denominator = n * kf * (kf + 1.0) - ties / (kf - 1.0);
    if denominator <= 0.0 {
        return Err(StatsError::AllEqual { test: TEST });
    }
    let centre = n * (kf + 1.0) / 2.0;
    let spread: f64 = rank_sums.iter().map(|r| (r - centre) * (r - centre)).sum();
    let statistic = 12.0 * spread / denominator;
    Ok(Friedman {
        statistic,
        df: k - 1,
        p: chi_squared_sf(statistic, (k - 1) as f64),
    })
}

#[cfg(test)]
mod tests {
    use super::super::check::{close, close_rel};
    use super::*;

    // R's `PlantGrowth` data set: dried weight of plants under a control and
    // two treatments, as printed by R (datasets package).
    const CTRL: [f64; 10] = [4.17, 5.58, 5.18, 6.11, 4.50, 4.61, 5.17, 4.53, 5.33, 5.14];
    const TRT1: [f64; 10] = [4.81, 4.17, 4.41, 3.59, 5.87, 3.83, 6.03, 4.89, 4.32, 4.69];
    const TRT2: [f64; 10] = [6.31, 5.12, 5.54, 5.50, 5.37, 5.29, 4.92, 6.15, 5.80, 5.26];

    fn plant_growth() -> [&'static [f64]; 3] {
        [&CTRL, &TRT1, &TRT2]
    }

    // Four unequal groups of our making, for the Tukey-Kramer form and the
    // unweighted centring of Levene's test.
    const UNEQUAL: [&[f64]; 4] = [
        &[4.17, 5.58, 5.18, 6.11, 4.50, 4.61],
        &[4.81, 4.17, 4.41, 3.59, 5.87, 3.83, 6.03, 4.89],
        &[6.31, 5.12, 5.54, 5.50, 5.37],
        &[5.0, 5.9, 4.4, 4.8],
    ];

    #[test]
    fn beta_inc_matches_closed_forms() {
        // I_x(a, 1) = x^a; I_x(1, b) = 1 - (1 - x)^b; I_x(1/2, 1/2) = 2 asin(sqrt x) / pi.
        for x in [1e-8, 0.01, 0.2, 0.5, 0.77, 0.99, 1.0 - 1e-9] {
            for a in [0.3, 1.0, 2.5, 17.0, 300.0] {
                close_rel(
                    beta_inc(a, 1.0, x),
                    x.powf(a),
                    1e-13,
                    &format!("I({x}; {a}, 1)"),
                );
                let expected = -(a * (-x).ln_1p()).exp_m1();
                close_rel(
                    beta_inc(1.0, a, x),
                    expected,
                    1e-13,
                    &format!("I({x}; 1, {a})"),
                );
            }
            // Near 1 the complement's form keeps the reference's digits.
            let arcsine = if x < 0.5 {
                2.0 * x.sqrt().asin() / std::f64::consts::PI
            } else {
                1.0 - 2.0 * (1.0 - x).sqrt().asin() / std::f64::consts::PI
            };
            close_rel(beta_inc(0.5, 0.5, x), arcsine, 1e-13, "arcsine");
        }
        // Integer parameters: I_x(a, b) = P(Bin(a + b - 1, x) >= a).
        for (a, b, x) in [(3, 4, 0.3f64), (5, 5, 0.5), (12, 3, 0.9), (20, 30, 0.35)] {
            let n = a + b - 1;
            let choose = |j: i32| {
                (libm::lgamma(f64::from(n + 1))
                    - libm::lgamma(f64::from(j + 1))
                    - libm::lgamma(f64::from(n - j + 1)))
                .exp()
            };
            let tail: f64 = (a..=n)
                .map(|j| choose(j) * x.powi(j) * (1.0 - x).powi(n - j))
                .sum();
            close_rel(
                beta_inc(f64::from(a), f64::from(b), x),
                tail,
                1e-13,
                &format!("I({x}; {a}, {b})"),
            );
        }
        assert_eq!(beta_inc(2.0, 3.0, 0.0), 0.0);
        assert_eq!(beta_inc(2.0, 3.0, 1.0), 1.0);
        assert!(beta_inc(0.0, 1.0, 0.5).is_nan() && beta_inc(1.0, 1.0, 1.5).is_nan());
    }

    #[test]
    fn beta_inc_matches_scipy() {
        // SciPy 1.17.1 `scipy.special.betainc(a, b, x)` (the Boost
        // implementation), printed with repr; large parameters included.
        let cases = [
            (0.5, 0.5, 0.3, 0.36901011956554536),
            (10.0, 20.0, 0.3, 0.3640040810719437),
            (500.0, 600.0, 0.45, 0.38169373366484016),
            (1000.0, 1000.0, 0.52, 0.9632205167213604),
            (0.1, 5.0, 0.01, 0.7690889207843462),
            (30.0, 0.5, 0.99, 0.43933436890525074),
            (13.5, 1e4, 1e-3, 0.17018986734008704),
        ];
        for (a, b, x, expected) in cases {
            close_rel(
                beta_inc(a, b, x),
                expected,
                1e-13,
                &format!("I({x}; {a}, {b})"),
            );
        }
        // The complement of the 1000/1000 case, 0.03677948327863957 in SciPy's
        // `betaincc`, keeps its digits through the symmetry.
        close_rel(
            1.0 - beta_inc(1000.0, 1000.0, 0.52),
            0.03677948327863957,
            1e-12,
            "Q",
        );
    }

    #[test]
    fn f_and_t_tails_match_closed_forms_and_scipy() {
        // F(2, d2): P(F > f) = (1 + 2 f / d2)^(-d2 / 2).
        for (f, d2) in [(0.3, 4.0), (3.0, 27.0), (50.0, 7.5)] {
            close_rel(
                f_sf(f, 2.0, d2),
                (1.0 + 2.0 * f / d2).powf(-d2 / 2.0),
                1e-13,
                "F(2, d2)",
            );
        }
        // t with 1 df (Cauchy): 1 - 2 atan|t| / pi; with 2 df: 1 - |t| / sqrt(2 + t^2).
        for t in [0.1f64, 1.0, 7.0, -30.0] {
            let cauchy = 1.0 - 2.0 * t.abs().atan() / std::f64::consts::PI;
            close_rel(t_sf_two_sided(t, 1.0), cauchy, 1e-13, "t(1)");
            let two = 1.0 - t.abs() / (2.0 + t * t).sqrt();
            close_rel(t_sf_two_sided(t, 2.0), two, 1e-12, "t(2)");
        }
        // SciPy 1.17.1 `stats.f.sf(f, df1, df2)` and `2 * stats.t.sf(|t|, df)`.
        let f_cases = [
            (1.1192, 2.0, 27.0, 0.34122211655825874),
            (0.5, 3.5, 7.25, 0.7176727964399874),
            (184.8, 1.0, 161.0, 1.6058103216847882e-28),
        ];
        for (f, d1, d2, expected) in f_cases {
            close_rel(
                f_sf(f, d1, d2),
                expected,
                1e-12,
                &format!("F({d1}, {d2}) at {f}"),
            );
        }
        // With one parameter large and the other small the continued fraction
        // runs close to its switch point, where it keeps about 12 digits.
        close_rel(
            f_sf(10.0, 1.0, 1e5),
            0.0015658698179582301,
            2e-12,
            "F(1, 1e5)",
        );
        let t_cases = [
            (2.0, 5.0, 0.10193947882985835),
            (13.0, 161.0, 7.075783533013846e-27),
            (0.3, 2.5, 0.7873423714951973),
            (40.0, 3.0, 3.4380680789158506e-05),
        ];
        for (t, df, expected) in t_cases {
            close_rel(
                t_sf_two_sided(t, df),
                expected,
                1e-12,
                &format!("t({df}) at {t}"),
            );
        }
        assert_eq!(f_sf(0.0, 1.0, 1.0), 1.0);
        assert_eq!(f_sf(f64::INFINITY, 1.0, 1.0), 0.0);
        assert!(f_sf(1.0, 0.0, 1.0).is_nan() && t_sf_two_sided(1.0, -1.0).is_nan());
        assert_eq!(t_sf_two_sided(0.0, 3.0), 1.0);
    }

    #[test]
    fn one_way_anova_matches_r_and_scipy_on_plant_growth() {
        // R: `anova(aov(weight ~ group, data = PlantGrowth))` prints
        // "group 2 3.7663 1.8832 4.8461 0.01591 *; Residuals 27 10.4921 0.3886".
        // SciPy 1.17.1 `stats.f_oneway`: F = 4.846087862380136,
        // p = 0.015909958325622912.
        let anova = one_way_anova(&plant_growth()).unwrap();
        assert_eq!((anova.df_between, anova.df_within), (2.0, 27.0));
        close(anova.ms_within, 0.3886, 0.00005, "MS within (R)");
        close(anova.f, 4.8461, 0.00005, "F (R)");
        close(anova.p, 0.01591, 0.000005, "p (R)");
        close_rel(anova.f, 4.846087862380136, 1e-13, "F (SciPy)");
        close_rel(anova.p, 0.015909958325622912, 1e-12, "p (SciPy)");
        // Unequal sizes: SciPy 1.17.1 `f_oneway` gives F = 1.4352604155976676,
        // p = 0.2637187461150167.
        let anova = one_way_anova(&UNEQUAL).unwrap();
        assert_eq!((anova.df_between, anova.df_within), (3.0, 19.0));
        close_rel(anova.f, 1.4352604155976676, 1e-13, "F (unequal)");
        close_rel(anova.p, 0.2637187461150167, 1e-12, "p (unequal)");
        // Constant groups that differ: a perfect fit, F infinite.
        let perfect = one_way_anova(&[&[1.0, 1.0], &[2.0, 2.0]]).unwrap();
        assert_eq!((perfect.f, perfect.p), (f64::INFINITY, 0.0));
    }

    #[test]
    fn levene_matches_car_and_scipy() {
        // R: `car::leveneTest(weight ~ group, data = PlantGrowth)` prints
        // "group 2 1.1192 0.3412; 27". SciPy 1.17.1 `stats.levene(...,
        // center='median')`: F = 1.1191856948703909, p = 0.34122662412547355.
        let test = levene(&plant_growth()).unwrap();
        assert_eq!((test.df1, test.df2), (2.0, 27.0));
        close(test.f, 1.1192, 0.00005, "F (car)");
        close(test.p, 0.3412, 0.00005, "p (car)");
        close_rel(test.f, 1.1191856948703909, 1e-13, "F (SciPy)");
        close_rel(test.p, 0.34122662412547355, 1e-12, "p (SciPy)");
        // Unequal sizes, SciPy 1.17.1: F = 1.2121514608288688, p = 0.3323900538114147.
        let test = levene(&UNEQUAL).unwrap();
        close_rel(test.f, 1.2121514608288688, 1e-13, "F (unequal)");
        close_rel(test.p, 0.3323900538114147, 1e-12, "p (unequal)");
    }

    #[test]
    fn studentized_range_matches_scipy_and_closed_forms() {
        // SciPy 1.17.1 `stats.studentized_range.cdf(q, k, df)`.
        let cases = [
            (3.5, 3.0, 12.0, 0.9300045147248164),
            (3.506426, 3.0, 27.0, 0.949999990621936),
            (1.0, 2.0, 1.0, 0.3918265520306073),
            (5.0, 2.0, 1.0, 0.8245203439081782),
            (0.2, 5.0, 3.0, 0.00014780389704863582),
            (4.0, 10.0, 1000.0, 0.8716774240800698),
            (3.0, 4.0, 2.5, 0.6559015534530711),
            (2.0, 20.0, 30.0, 0.005339777953361285),
            (6.0, 3.0, 5.0, 0.9814707585048797),
        ];
        for (q, k, df, expected) in cases {
            let cdf = studentized_range_cdf(q, k, df);
            close_rel(cdf, expected, 1e-10, &format!("ptukey({q}, {k}, {df})"));
            // The upper tail, which Tukey's p-values are, to 1e-12 absolute.
            close(1.0 - cdf, 1.0 - expected, 1e-12, "upper tail");
        }
        // Two means: Q / sqrt 2 is |t| with df degrees of freedom.
        for (q, df) in [(0.5, 1.0), (2.0, 3.5), (4.0, 20.0), (7.0, 200.0)] {
            let expected = 1.0 - t_sf_two_sided(q / std::f64::consts::SQRT_2, df);
            close(studentized_range_cdf(q, 2.0, df), expected, 1e-13, "k = 2");
        }
        // Infinite df: the range of two normals, |Z1 - Z2| < q, 2 Phi(q / sqrt 2) - 1.
        let q = 2.5;
        let expected = 1.0 - 2.0 * normal::sf(q / std::f64::consts::SQRT_2);
        close(
            studentized_range_cdf(q, 2.0, f64::INFINITY),
            expected,
            1e-14,
            "df = inf",
        );
        assert_eq!(studentized_range_cdf(0.0, 3.0, 10.0), 0.0);
        assert!(studentized_range_cdf(1.0, 1.0, 10.0).is_nan());
    }

    #[test]
    fn studentized_range_quantiles_match_r_and_scipy() {
        // R: `qtukey(0.95, 3, 27)` = 3.506426 (printed to 7 digits); SciPy 1.17.1
        // `stats.studentized_range.ppf`: 3.506426123354149, and the others below.
        close(
            studentized_range_quantile(0.95, 3.0, 27.0),
            3.506426,
            5e-7,
            "R",
        );
        let cases = [
            (0.95, 3.0, 27.0, 3.506426123354149),
            (0.99, 5.0, 10.0, 6.13609331339544),
            (0.5, 2.0, 3.0, 1.0817211045845596),
            (0.9, 4.0, 20.0, 3.4615433593564227),
        ];
        for (p, k, df, expected) in cases {
            let q = studentized_range_quantile(p, k, df);
            close_rel(q, expected, 1e-10, &format!("qtukey({p}, {k}, {df})"));
        }
        assert!(studentized_range_quantile(1.0, 3.0, 27.0).is_nan());
    }

    #[test]
    fn tukey_hsd_matches_r_on_plant_growth() {
        // R: `TukeyHSD(aov(weight ~ group, data = PlantGrowth))`, as printed in
        // its documentation's output (diff, lwr, upr, p adj):
        //   trt1-ctrl -0.371 -1.0622161 0.3202161 0.3908711
        //   trt2-ctrl  0.494 -0.1972161 1.1852161 0.1979960
        //   trt2-trt1  0.865  0.1737839 1.5562161 0.0120064
        // SciPy 1.17.1 `stats.tukey_hsd` agrees (lwr -1.0622160514028613,
        // p 0.3908711442021072, ...); we check R's digits and SciPy's to 1e-10.
        let pairs = tukey_hsd(&plant_growth(), 0.95).unwrap();
        let expected = [
            (0, 1, -0.371, -1.0622161, 0.3202161, 0.3908711),
            (0, 2, 0.494, -0.1972161, 1.1852161, 0.1979960),
            (1, 2, 0.865, 0.1737839, 1.5562161, 0.0120064),
        ];
        let scipy = [
            (-1.0622160514028613, 0.32021605140286225, 0.3908711442021072),
            (
                -0.19721605140286114,
                1.1852160514028625,
                0.19799599129957068,
            ),
            (0.17378394859713842, 1.556216051402862, 0.012006423979493142),
        ];
        assert_eq!(pairs.len(), 3);
        for ((pair, r), s) in pairs.iter().zip(expected).zip(scipy) {
            assert_eq!((pair.a, pair.b), (r.0, r.1));
            close(pair.diff, r.2, 1e-12, "diff");
            close(pair.lower, r.3, 5e-8, "lwr (R)");
            close(pair.upper, r.4, 5e-8, "upr (R)");
            close(pair.p_adj, r.5, 5e-8, "p adj (R)");
            close(pair.lower, s.0, 1e-10, "lwr (SciPy)");
            close(pair.upper, s.1, 1e-10, "upr (SciPy)");
            close(pair.p_adj, s.2, 1e-10, "p adj (SciPy)");
        }
    }

    #[test]
    fn tukey_kramer_matches_scipy_on_unequal_groups() {
        // SciPy 1.17.1 `stats.tukey_hsd(*UNEQUAL)`, `confidence_interval(0.9)`:
        // (a, b, diff, low, high, p) with diff = mean b - mean a.
        let expected = [
            (
                0,
                1,
                -0.325,
                -1.298466258058629,
                0.6484662580586288,
                0.8442709776648502,
            ),
            (
                0,
                2,
                0.543,
                -0.5484735576335251,
                1.6344735576335254,
                0.6210122501549878,
            ),
            (0, 3, 0.0, -1.1635147218533701, 1.163514721853372, 1.0),
            (
                1,
                2,
                0.868,
                -0.159588378786093,
                1.8955883787860937,
                0.1969943767189063,
            ),
            (
                1,
                3,
                0.325,
                -0.7788069836581812,
                1.4288069836581834,
                0.8866076275584629,
            ),
            (
                2,
                3,
                -0.543,
                -1.7521599681626447,
                0.6661599681626462,
                0.6920133253460423,
            ),
        ];
        let pairs = tukey_hsd(&UNEQUAL, 0.9).unwrap();
        assert_eq!(pairs.len(), expected.len());
        for (pair, e) in pairs.iter().zip(expected) {
            assert_eq!((pair.a, pair.b), (e.0, e.1));
            close(pair.diff, e.2, 1e-12, "diff");
            close(pair.lower, e.3, 1e-10, "low");
            close(pair.upper, e.4, 1e-10, "high");
            close(pair.p_adj, e.5, 1e-10, "p");
        }
    }

    /// R's `friedman.test` example data (Hollander and Wolfe 1973, p. 140):
    /// times of 22 players rounding first base by three methods.
    const ROUNDING_TIMES: [[f64; 3]; 22] = [
        [5.40, 5.50, 5.55],
        [5.85, 5.70, 5.75],
        [5.20, 5.60, 5.50],
        [5.55, 5.50, 5.40],
        [5.90, 5.85, 5.70],
        [5.45, 5.55, 5.60],
        [5.40, 5.40, 5.35],
        [5.45, 5.50, 5.35],
        [5.25, 5.15, 5.00],
        [5.85, 5.80, 5.70],
        [5.25, 5.20, 5.10],
        [5.65, 5.55, 5.45],
        [5.60, 5.35, 5.45],
        [5.05, 5.00, 4.95],
        [5.50, 5.50, 5.40],
        [5.45, 5.55, 5.50],
        [5.55, 5.55, 5.35],
        [5.45, 5.50, 5.55],
        [5.50, 5.45, 5.25],
        [5.65, 5.60, 5.40],
        [5.70, 5.65, 5.55],
        [6.30, 6.30, 6.25],
    ];

    #[test]
    fn friedman_matches_r_on_rounding_times() {
        // R's documented example `friedman.test(RoundingTimes)`: "Friedman
        // chi-squared = 11.143, df = 2, p-value = 0.003805". SciPy 1.17.1
        // `friedmanchisquare`: 11.142857142857132, p = 0.003805040775511383.
        let blocks: Vec<&[f64]> = ROUNDING_TIMES.iter().map(|b| b.as_slice()).collect();
        let test = friedman(&blocks).unwrap();
        assert_eq!(test.df, 2);
        close(test.statistic, 11.143, 0.0005, "chi-squared (R)");
        close(test.p, 0.003805, 0.0000005, "p (R)");
        close_rel(
            test.statistic,
            11.142857142857132,
            1e-13,
            "chi-squared (SciPy)",
        );
        close_rel(test.p, 0.003805040775511383, 1e-12, "p (SciPy)");
    }

    #[test]
    fn group_mean_tests_reject_what_they_cannot_test() {
        let a: &[f64] = &[1.0, 2.0];
        assert!(matches!(
            one_way_anova(&[a]),
            Err(StatsError::TooFewGroups { found: 1, .. })
        ));
        assert!(matches!(
            levene(&[a, &[]]),
            Err(StatsError::EmptyGroup { group: 1, .. })
        ));
        assert!(matches!(
            tukey_hsd(&[a, &[f64::NAN]], 0.95),
            Err(StatsError::NonFinite { index: 2, .. })
        ));
        assert!(matches!(
            one_way_anova(&[&[1.0], &[2.0]]),
            Err(StatsError::TooFew {
                needed: 3,
                found: 2,
                ..
            })
        ));
        assert!(matches!(
            one_way_anova(&[&[3.0, 3.0], &[3.0]]),
            Err(StatsError::AllEqual { .. })
        ));
        assert!(matches!(
            levene(&[&[1.0, 2.0, 3.0], &[5.0, 6.0, 7.0]]),
            Ok(Levene { f, .. }) if f == 0.0
        ));
        assert!(matches!(
            tukey_hsd(&[a, a], 1.0),
            Err(StatsError::OutOfRange { .. })
        ));
        let message = tukey_hsd(&[a, a], 1.5).unwrap_err().to_string();
        assert_eq!(
            message,
            "Tukey's HSD: the confidence level is out of range (1.5)"
        );
    }

    #[test]
    fn friedman_rejects_what_it_cannot_test() {
        assert!(matches!(friedman(&[]), Err(StatsError::TooFew { .. })));
        assert!(matches!(
            friedman(&[&[1.0]]),
            Err(StatsError::TooFewGroups { found: 1, .. })
        ));
        assert!(matches!(
            friedman(&[&[1.0, 2.0], &[1.0, 2.0, 3.0]]),
            Err(StatsError::LengthMismatch {
                expected: 2,
                found: 3,
                ..
            })
        ));
        assert!(matches!(
            friedman(&[&[1.0, f64::INFINITY]]),
            Err(StatsError::NonFinite { index: 1, .. })
        ));
        assert!(matches!(
            friedman(&[&[1.0, 1.0], &[2.0, 2.0]]),
            Err(StatsError::AllEqual { .. })
        ));
    }
}
