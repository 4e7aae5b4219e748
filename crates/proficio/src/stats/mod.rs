//! The statistical tests of the experiments and of the study analysis, in one
//! place: Shapiro-Wilk, Kruskal-Wallis, Dunn with Holm's adjustment, the
//! Wilcoxon signed-rank test, the comparisons of means and the mixed model of
//! the questionnaire analysis, and the special functions behind them.
//!
//! Written here rather than taken from a crate: no maintained Rust crate offers
//! Shapiro-Wilk with Royston's (1995) p-values, Kruskal-Wallis with the tie
//! correction, or Dunn's test, and the general statistics crates' incomplete
//! gamma functions are not documented to the accuracy we want (statrs 0.19's
//! normal cdf, for one, is off by up to 1e-10 relative; see [`crate::normal`]).
//! Every test here is checked against values published for R
//! (`shapiro.test`, `kruskal.test`, `rstatix::dunn_test`) in this module's tests.
//!
//! - [`shapiro_wilk`]: W and its p-value by algorithm AS R94 (Royston 1995), 3 to
//!   5000 values; the same algorithm as R's `shapiro.test`.
//! - [`kruskal_wallis`]: the tie-corrected H and its chi-squared p-value, as R's
//!   `kruskal.test`.
//! - [`dunn`]: Dunn's (1964) pairwise z tests on the joint ranks, with the tie
//!   correction, two-sided p-values and Holm's step-down adjustment ([`holm`]).
//! - [`wilcoxon_signed_rank`]: the paired test of the learning experiment.
//! - [`chi_squared_sf`] and [`gamma_q`]: the regularized upper incomplete gamma
//!   function, by its series and its continued fraction (1e-14 to 1e-13 relative).
//!
//! Two submodules, re-exported here, hold the questionnaire analysis' tests:
//!
//! - `anova`: [`one_way_anova`], [`levene`] (Brown-Forsythe), [`tukey_hsd`]
//!   with the studentized range ([`studentized_range_cdf`],
//!   [`studentized_range_quantile`]), [`friedman`], and the incomplete beta
//!   function [`beta_inc`] with the F and t tails [`f_sf`] and
//!   [`t_sf_two_sided`].
//! - `mixed`: [`random_intercept_reml`], the linear mixed model with one random
//!   intercept per group fitted by REML, and [`MixedFit::f_test`] with
//!   Satterthwaite's degrees of freedom as lmerTest computes them.
//!
//! ```
//! use proficio::stats::{dunn, kruskal_wallis};
//!
//! let a = [2.9, 3.0, 2.5, 2.6, 3.2];
//! let b = [3.8, 2.7, 4.0, 2.4];
//! let c = [2.8, 3.4, 3.7, 2.2, 2.0];
//! let kw = kruskal_wallis(&[&a, &b, &c])?;
//! assert_eq!(kw.df, 2);
//! assert!(kw.p > 0.5);
//! let pairs = dunn(&[&a, &b, &c])?;
//! assert_eq!(pairs.len(), 3);
//! assert!(pairs.iter().all(|pair| pair.p_holm >= pair.p));
//! # Ok::<(), proficio::stats::StatsError>(())
//! ```

use serde::Serialize;
use thiserror::Error;

use crate::normal;

mod anova;
mod mixed;

pub use anova::{
    Friedman, Levene, OneWayAnova, TukeyPair, beta_inc, f_sf, friedman, levene, one_way_anova,
    studentized_range_cdf, studentized_range_quantile, t_sf_two_sided, tukey_hsd,
};
pub use mixed::{FTest, MixedFit, random_intercept_reml};

/// Why a test cannot be computed on the values given.
#[derive(Clone, Debug, PartialEq, Error)]
#[non_exhaustive]
pub enum StatsError {
    /// Fewer values than the test needs.
    #[error("{test} needs at least {needed} values, found {found}")]
    TooFew {
        /// The test.
        test: &'static str,
        /// The fewest values it accepts.
        needed: usize,
        /// The number given.
        found: usize,
    },
    /// More values than the test's approximation covers.
    #[error("{test} accepts at most {allowed} values, found {found}")]
    TooMany {
        /// The test.
        test: &'static str,
        /// The most values it accepts.
        allowed: usize,
        /// The number given.
        found: usize,
    },
    /// Fewer groups than the test compares.
    #[error("{test} needs at least {needed} groups, found {found}")]
    TooFewGroups {
        /// The test.
        test: &'static str,
        /// The fewest groups it accepts.
        needed: usize,
        /// The number given.
        found: usize,
    },
    /// A group without values.
    #[error("{test}: group {group} has no values")]
    EmptyGroup {
        /// The test.
        test: &'static str,
        /// The group's index (from 0).
        group: usize,
    },
    /// A value that is NaN or infinite.
    #[error("{test}: value {index} is not a finite number ({value})")]
    NonFinite {
        /// The test.
        test: &'static str,
        /// The value's index (from 0, over all groups in order).
        index: usize,
        /// The value.
        value: f64,
    },
    /// Every value is the same, so nothing can be ranked or scaled.
    #[error("{test}: all values are equal")]
    AllEqual {
        /// The test.
        test: &'static str,
    },
    /// Inputs that must have one length do not.
    #[error("{test}: {what} has {found} values, expected {expected}")]
    LengthMismatch {
        /// The test.
        test: &'static str,
        /// The input that disagrees.
        what: &'static str,
        /// The length the others give.
        expected: usize,
        /// Its length.
        found: usize,
    },
    /// A design matrix whose columns are not linearly independent.
    #[error(
        "{test}: column {column} of the design matrix is a linear combination of the columns before it"
    )]
    RankDeficient {
        /// The model.
        test: &'static str,
        /// The first such column (from 0).
        column: usize,
    },
    /// A parameter outside its range.
    #[error("{test}: {what} is out of range ({value})")]
    OutOfRange {
        /// The test.
        test: &'static str,
        /// The parameter.
        what: &'static str,
        /// Its value.
        value: f64,
    },
}

fn check_finite(test: &'static str, values: &[f64]) -> Result<(), StatsError> {
    match values.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(StatsError::NonFinite {
            test,
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

// ---------------------------------------------------------------------------
// Descriptive statistics and ranks.

/// The arithmetic mean (NaN when empty).
pub fn mean(values: &[f64]) -> f64 {
    values.iter().sum::<f64>() / values.len() as f64
}

/// The sample standard deviation (divisor `n - 1`); `None` below two values.
pub fn sample_sd(values: &[f64]) -> Option<f64> {
    if values.len() < 2 {
        return None;
    }
    let m = mean(values);
    let ss: f64 = values.iter().map(|x| (x - m) * (x - m)).sum();
    Some((ss / (values.len() - 1) as f64).sqrt())
}

/// The `q` quantile (`0..=1`) of values by linear interpolation between the
/// order statistics (R's type 7), NaN ignored (NaN when nothing is left).
pub fn percentile(values: &[f64], q: f64) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| !x.is_nan()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let pos = q * (v.len() - 1) as f64;
    let (i, frac) = (pos.floor() as usize, pos - pos.floor());
    if i + 1 < v.len() {
        v[i] * (1.0 - frac) + v[i + 1] * frac
    } else {
        v[i]
    }
}

/// The median of values, NaN ignored (NaN when nothing is left).
pub fn median(values: &[f64]) -> f64 {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| !x.is_nan()).collect();
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len() % 2 == 1 {
        v[m]
    } else {
        0.5 * (v[m - 1] + v[m])
    }
}

/// The geometric mean of positive ratios: NaN when there are none, infinite
/// when one is not a positive finite number (a search with no answer makes
/// the mean meaningless; it is said rather than dropped).
pub fn geometric_mean(values: &[f64]) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    if values.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
        return f64::INFINITY;
    }
    (values.iter().map(|v| v.ln()).sum::<f64>() / values.len() as f64).exp()
}

/// Mid-ranks (from 1) of values, ties sharing the mean of their ranks, and the
/// tie term `sum (t^3 - t)` over the groups of `t` tied values.
fn mid_ranks(values: &[f64]) -> (Vec<f64>, f64) {
    let n = values.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| values[a].total_cmp(&values[b]));
    let mut ranks = vec![0.0; n];
    let mut ties = 0.0;
    let mut i = 0;
    while i < n {
        let mut j = i;
        while j + 1 < n && values[order[j + 1]] == values[order[i]] {
            j += 1;
        }
        let rank = 0.5 * ((i + 1) + (j + 1)) as f64;
        for &k in &order[i..=j] {
            ranks[k] = rank;
        }
        let t = (j - i + 1) as f64;
        ties += t * t * t - t;
        i = j + 1;
    }
    (ranks, ties)
}

// ---------------------------------------------------------------------------
// Special functions.

/// The regularized upper incomplete gamma function
/// `Q(a, x) = Gamma(a, x) / Gamma(a)` for `a > 0`, `x >= 0`.
///
/// Below `x = a + 1` the power series of `P = 1 - Q` converges fast and `Q` is
/// not small, so `1 - P` loses nothing; above it, the continued fraction of `Q`
/// (modified Lentz) gives even tiny tails to full relative accuracy. Both stop
/// at a relative change below `1e-16`; the prefactor `x^a e^-x / Gamma(a)` is
/// taken through logarithms (`libm::lgamma`), whose rounding grows with `x`:
/// against the closed forms for `a = 1/2, 1, 3/2, 2` the relative error is
/// below 2e-14 up to `x = 100` and below 1e-13 up to `x = 700` (where `Q`
/// reaches 1e-300). NaN for arguments outside the domain.
pub fn gamma_q(a: f64, x: f64) -> f64 {
    if !(a > 0.0 && x >= 0.0) || a.is_infinite() || x.is_nan() {
        return f64::NAN;
    }
    if x == 0.0 {
        return 1.0;
    }
    if x.is_infinite() {
        return 0.0;
    }
    const EPS: f64 = 1e-16;
    const TINY: f64 = 1e-300;
    const MAX_TERMS: usize = 100_000;
    let log_prefactor = a * x.ln() - x - libm::lgamma(a);
    if x < a + 1.0 {
        // P(a, x) = x^a e^-x / Gamma(a + 1) * sum_n x^n / ((a + 1) ... (a + n)).
        let mut term = 1.0 / a;
        let mut sum = term;
        let mut ap = a;
        for _ in 0..MAX_TERMS {
            ap += 1.0;
            term *= x / ap;
            sum += term;
            if term.abs() < sum.abs() * EPS {
                break;
            }
        }
        1.0 - sum * log_prefactor.exp()
    } else {
        // Q(a, x) = x^a e^-x / Gamma(a) * 1 / (x + 1 - a - 1 (1 - a) / (x + 3 - a - ...)).
        let mut b = x + 1.0 - a;
        let mut c = 1.0 / TINY;
        let mut d = 1.0 / b;
        let mut h = d;
        for i in 1..=MAX_TERMS {
            let i = i as f64;
            let an = -i * (i - a);
            b += 2.0;
            d = an * d + b;
            if d.abs() < TINY {
                d = TINY;
            }
            c = b + an / c;
            if c.abs() < TINY {
                c = TINY;
            }
            d = 1.0 / d;
            let delta = d * c;
            h *= delta;
            if (delta - 1.0).abs() < EPS {
                break;
            }
        }
        h * log_prefactor.exp()
    }
}

/// The upper tail `P(X > x)` of the chi-squared distribution with `df` degrees
/// of freedom: `Q(df / 2, x / 2)`.
pub fn chi_squared_sf(x: f64, df: f64) -> f64 {
    if x <= 0.0 {
        return 1.0;
    }
    gamma_q(0.5 * df, 0.5 * x)
}

// ---------------------------------------------------------------------------
// Shapiro-Wilk.

/// The Shapiro-Wilk test of normality.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ShapiroWilk {
    /// Number of values.
    pub n: usize,
    /// The statistic W, in (0, 1]; small values indicate non-normality.
    pub w: f64,
    /// Royston's p-value (exact for n = 3; he calls it adequate below 0.1).
    pub p: f64,
}

/// The fewest values [`shapiro_wilk`] accepts.
pub const SHAPIRO_WILK_MIN: usize = 3;
/// The most values [`shapiro_wilk`] accepts (the range of Royston's approximations).
pub const SHAPIRO_WILK_MAX: usize = 5000;

/// `c[0] + c[1] x + c[2] x^2 + ...`.
fn poly(c: &[f64], x: f64) -> f64 {
    c.iter().rev().fold(0.0, |acc, &ci| acc * x + ci)
}

/// The Shapiro-Wilk test that `x` comes from a normal distribution.
///
/// Algorithm AS R94 (Royston 1995, *Applied Statistics* 44, 547-551), the one
/// behind R's `shapiro.test`: the coefficients from Royston's approximation of
/// the normal order statistics' expected values (polynomial corrections of the
/// two most extreme ones), W as the squared correlation of the sorted values
/// with the coefficients (its complement computed directly, which keeps W near
/// 1 accurate), and the p-value from Royston's normalising transformations:
/// exact for n = 3, one for 4 <= n <= 11 and one for n >= 12. The values are
/// centred on their median and scaled by their range first, which changes
/// nothing in exact arithmetic and keeps data far from 0 accurate.
///
/// Errors: fewer than 3 or more than 5000 values, a value not finite, or all
/// values equal (within `1e-12` of their magnitude).
pub fn shapiro_wilk(x: &[f64]) -> Result<ShapiroWilk, StatsError> {
    const TEST: &str = "the Shapiro-Wilk test";
    let n = x.len();
    if n < SHAPIRO_WILK_MIN {
        return Err(StatsError::TooFew {
            test: TEST,
            needed: SHAPIRO_WILK_MIN,
            found: n,
        });
    }
    if n > SHAPIRO_WILK_MAX {
        return Err(StatsError::TooMany {
            test: TEST,
            allowed: SHAPIRO_WILK_MAX,
            found: n,
        });
    }
    check_finite(TEST, x)?;
    let mut sorted = x.to_vec();
    sorted.sort_by(f64::total_cmp);
    let range = sorted[n - 1] - sorted[0];
    let magnitude = sorted[0].abs().max(sorted[n - 1].abs());
    if range <= 1e-12 * magnitude {
        return Err(StatsError::AllEqual { test: TEST });
    }
    let centre = median(&sorted);
    let y: Vec<f64> = sorted.iter().map(|v| (v - centre) / range).collect();

    // Coefficients a[0..half] of the upper half (a_{n-i} = a[i], a_{i+1} = -a[i]).
    let half = n / 2;
    let nf = n as f64;
    let mut a = vec![0.0; half];
    if n == 3 {
        a[0] = std::f64::consts::FRAC_1_SQRT_2;
    } else {
        const C1: [f64; 6] = [0.0, 0.221157, -0.147981, -2.07119, 4.434685, -2.706056];
        const C2: [f64; 6] = [0.0, 0.042981, -0.293762, -1.752461, 5.682633, -3.582633];
        // m[i]: Blom's approximation of the expected (i+1)-th largest normal order statistic.
        let m: Vec<f64> = (0..half)
            .map(|i| -normal::inverse_cdf((i as f64 + 1.0 - 0.375) / (nf + 0.25)))
            .collect();
        let summ2 = 2.0 * m.iter().map(|v| v * v).sum::<f64>();
        let ssumm2 = summ2.sqrt();
        let rsn = 1.0 / nf.sqrt();
        let a1 = m[0] / ssumm2 + poly(&C1, rsn);
        let (first, fac) = if n > 5 {
            let a2 = m[1] / ssumm2 + poly(&C2, rsn);
            a[1] = a2;
            let fac = ((summ2 - 2.0 * m[0] * m[0] - 2.0 * m[1] * m[1])
                / (1.0 - 2.0 * a1 * a1 - 2.0 * a2 * a2))
                .sqrt();
            (2, fac)
        } else {
            let fac = ((summ2 - 2.0 * m[0] * m[0]) / (1.0 - 2.0 * a1 * a1)).sqrt();
            (1, fac)
        };
        a[0] = a1;
        for i in first..half {
            a[i] = m[i] / fac;
        }
    }

    // W is the squared correlation of the sorted values with the coefficients.
    let coefficient = |i: usize| -> f64 {
        let j = n - 1 - i;
        match i.cmp(&j) {
            std::cmp::Ordering::Less => -a[i],
            std::cmp::Ordering::Greater => a[j],
            std::cmp::Ordering::Equal => 0.0,
        }
    };
    let y_mean = mean(&y);
    let (mut ssa, mut ssy, mut say) = (0.0, 0.0, 0.0);
    for (i, yi) in y.iter().enumerate() {
        // The coefficients sum to 0 by symmetry, so they need no centring.
        let ai = coefficient(i);
        let dy = yi - y_mean;
        ssa += ai * ai;
        ssy += dy * dy;
        say += ai * dy;
    }
    let root = (ssa * ssy).sqrt();
    // 1 - W without cancellation.
    let w1 = ((root - say) * (root + say) / (ssa * ssy)).max(0.0);
    let w = 1.0 - w1;
    Ok(ShapiroWilk {
        n,
        w,
        p: shapiro_wilk_p(w, w1, n),
    })
}

/// Royston's p-value of W (`w1 = 1 - W`) for `n` values.
fn shapiro_wilk_p(w: f64, w1: f64, n: usize) -> f64 {
    let nf = n as f64;
    if n == 3 {
        // Exact: W >= 3/4, p = (6 / pi) (asin(sqrt W) - pi / 3).
        let p = 6.0 / std::f64::consts::PI * (w.sqrt().asin() - std::f64::consts::FRAC_PI_3);
        return p.clamp(0.0, 1.0);
    }
    if w1 <= 0.0 {
        return 1.0;
    }
    let mut y = w1.ln();
    let (m, s) = if n <= 11 {
        const G: [f64; 2] = [-2.273, 0.459];
        const C3: [f64; 4] = [0.544, -0.39978, 0.025054, -6.714e-4];
        const C4: [f64; 4] = [1.3822, -0.77857, 0.062767, -0.0020322];
        let gamma = poly(&G, nf);
        if y >= gamma {
            // Beyond the transformation's range: W is as small as W gets (R: 1e-99).
            return 1e-99;
        }
        y = -(gamma - y).ln();
        (poly(&C3, nf), poly(&C4, nf).exp())
    } else {
        const C5: [f64; 4] = [-1.5861, -0.31082, -0.083751, 0.0038915];
        const C6: [f64; 3] = [-0.4803, -0.082676, 0.0030302];
        let ln_n = nf.ln();
        (poly(&C5, ln_n), poly(&C6, ln_n).exp())
    };
    normal::sf((y - m) / s)
}

// ---------------------------------------------------------------------------
// Kruskal-Wallis and Dunn.

/// The Kruskal-Wallis rank sum test.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct KruskalWallis {
    /// Number of values over all groups.
    pub n: usize,
    /// The statistic H, corrected for ties.
    pub h: f64,
    /// Degrees of freedom: the number of groups minus 1.
    pub df: usize,
    /// The upper tail of the chi-squared distribution with `df` degrees of freedom at `h`.
    pub p: f64,
}

/// The joint ranks of the groups' values and their tie term, after the checks
/// common to Kruskal-Wallis and Dunn.
struct JointRanks {
    /// Each group's rank sum.
    rank_sums: Vec<f64>,
    /// Each group's size.
    sizes: Vec<usize>,
    /// All values.
    n: usize,
    /// `sum (t^3 - t)` over ties.
    ties: f64,
}

/// The checks every comparison of groups makes (at least two groups, none
/// empty, every value finite), and all the values in group order.
fn grouped_values(test: &'static str, groups: &[&[f64]]) -> Result<Vec<f64>, StatsError> {
    if groups.len() < 2 {
        return Err(StatsError::TooFewGroups {
            test,
            needed: 2,
            found: groups.len(),
        });
    }
    if let Some(group) = groups.iter().position(|g| g.is_empty()) {
        return Err(StatsError::EmptyGroup { test, group });
    }
    let all: Vec<f64> = groups.iter().flat_map(|g| g.iter().copied()).collect();
    check_finite(test, &all)?;
    Ok(all)
}

fn joint_ranks(test: &'static str, groups: &[&[f64]]) -> Result<JointRanks, StatsError> {
    let all = grouped_values(test, groups)?;
    if all.iter().all(|&v| v == all[0]) {
        return Err(StatsError::AllEqual { test });
    }
    let (ranks, ties) = mid_ranks(&all);
    let mut rank_sums = Vec::with_capacity(groups.len());
    let mut start = 0;
    for g in groups {
        rank_sums.push(ranks[start..start + g.len()].iter().sum());
        start += g.len();
    }
    Ok(JointRanks {
        rank_sums,
        sizes: groups.iter().map(|g| g.len()).collect(),
        n: all.len(),
        ties,
    })
}

/// The Kruskal-Wallis test that the groups come from one distribution.
///
/// `H = (12 / (N (N + 1)) sum R_i^2 / n_i - 3 (N + 1)) / (1 - sum (t^3 - t) / (N^3 - N))`
/// with `R_i` the rank sum of group `i` in the joint mid-ranks and `t` the sizes
/// of the groups of tied values; the p-value is the chi-squared upper tail with
/// `k - 1` degrees of freedom, as R's `kruskal.test`.
///
/// Errors: fewer than two groups, an empty group, a value not finite, or all
/// values equal.
pub fn kruskal_wallis(groups: &[&[f64]]) -> Result<KruskalWallis, StatsError> {
    let ranks = joint_ranks("the Kruskal-Wallis test", groups)?;
    let n = ranks.n as f64;
    let between: f64 = ranks
        .rank_sums
        .iter()
        .zip(&ranks.sizes)
        .map(|(r, &size)| r * r / size as f64)
        .sum();
    let h =
        (12.0 * between / (n * (n + 1.0)) - 3.0 * (n + 1.0)) / (1.0 - ranks.ties / (n * n * n - n));
    let df = groups.len() - 1;
    Ok(KruskalWallis {
        n: ranks.n,
        h,
        df,
        p: chi_squared_sf(h, df as f64),
    })
}

/// One pairwise comparison of Dunn's test.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct DunnPair {
    /// The first group's index.
    pub a: usize,
    /// The second group's index (`a < b`).
    pub b: usize,
    /// `(mean rank of a - mean rank of b) / its standard error`: positive when
    /// `a`'s values tend to be larger.
    pub z: f64,
    /// Two-sided p-value, `2 P(Z > |z|)`.
    pub p: f64,
    /// `p` adjusted by Holm's step-down method over all the pairs.
    pub p_holm: f64,
}

/// Dunn's (1964) test of every pair of groups, on the joint ranks of all the
/// values (so it follows a Kruskal-Wallis test).
///
/// For groups `a` and `b`,
/// `z = (Rbar_a - Rbar_b) / sqrt((N (N + 1) / 12 - sum (t^3 - t) / (12 (N - 1))) (1 / n_a + 1 / n_b))`,
/// the standard error corrected for ties as in Dunn's paper and R's
/// `dunn.test`, `rstatix::dunn_test` and `FSA::dunnTest`. The p-values are
/// two-sided (`dunn.test`'s `altp = TRUE`) and [`holm`]-adjusted over the
/// `k (k - 1) / 2` pairs. Pairs come in the order (0, 1), (0, 2), ..., (1, 2), ...
///
/// Errors: as [`kruskal_wallis`].
pub fn dunn(groups: &[&[f64]]) -> Result<Vec<DunnPair>, StatsError> {
    let ranks = joint_ranks("Dunn's test", groups)?;
    let n = ranks.n as f64;
    let variance = n * (n + 1.0) / 12.0 - ranks.ties / (12.0 * (n - 1.0));
    let mean_rank: Vec<f64> = ranks
        .rank_sums
        .iter()
        .zip(&ranks.sizes)
        .map(|(r, &size)| r / size as f64)
        .collect();
    let mut pairs = Vec::new();
    for a in 0..groups.len() {
        for b in a + 1..groups.len() {
            let se =
                (variance * (1.0 / ranks.sizes[a] as f64 + 1.0 / ranks.sizes[b] as f64)).sqrt();
            let z = (mean_rank[a] - mean_rank[b]) / se;
            pairs.push(DunnPair {
                a,
                b,
                z,
                p: (2.0 * normal::sf(z.abs())).min(1.0),
                p_holm: f64::NAN,
            });
        }
    }
    let adjusted = holm(&pairs.iter().map(|pair| pair.p).collect::<Vec<_>>());
    for (pair, p) in pairs.iter_mut().zip(adjusted) {
        pair.p_holm = p;
    }
    Ok(pairs)
}

/// Holm's (1979) step-down adjustment of `m` p-values, in their order: the
/// `i`-th smallest becomes `max over j <= i of min(1, (m - j + 1) p_(j))`, as
/// R's `p.adjust(p, "holm")`.
pub fn holm(p: &[f64]) -> Vec<f64> {
    let m = p.len();
    let mut order: Vec<usize> = (0..m).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
    let mut adjusted = vec![0.0; m];
    let mut running = 0.0f64;
    for (rank, &i) in order.iter().enumerate() {
        running = running.max(((m - rank) as f64 * p[i]).min(1.0));
        adjusted[i] = running;
    }
    adjusted
}

// ---------------------------------------------------------------------------
// Wilcoxon signed-rank.

/// The Wilcoxon signed-rank test of paired differences.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Wilcoxon {
    /// Non-zero differences (zeros are dropped).
    pub n: usize,
    /// Sum of the ranks of the positive differences.
    pub w_plus: f64,
    /// The normal approximation's statistic (ties and continuity corrected);
    /// negative when the differences tend to be negative.
    pub z: f64,
    /// Two-sided p-value of the normal approximation.
    pub p_value: f64,
}

/// The Wilcoxon signed-rank test that the differences are symmetric about 0
/// (normal approximation with the tie correction and a continuity correction;
/// suitable from about 10 pairs). Zero and non-finite differences are dropped.
pub fn wilcoxon_signed_rank(differences: &[f64]) -> Wilcoxon {
    let d: Vec<f64> = differences
        .iter()
        .copied()
        .filter(|x| *x != 0.0 && x.is_finite())
        .collect();
    let n = d.len();
    if n == 0 {
        return Wilcoxon {
            n,
            w_plus: 0.0,
            z: 0.0,
            p_value: 1.0,
        };
    }
    let magnitudes: Vec<f64> = d.iter().map(|x| x.abs()).collect();
    let (ranks, tie_term) = mid_ranks(&magnitudes);
    let w_plus: f64 = d
        .iter()
        .zip(&ranks)
        .filter(|(x, _)| **x > 0.0)
        .map(|(_, r)| r)
        .sum();
    let nf = n as f64;
    let mean = nf * (nf + 1.0) / 4.0;
    let var = nf * (nf + 1.0) * (2.0 * nf + 1.0) / 24.0 - tie_term / 48.0;
    let diff = w_plus - mean;
    let z = if var > 0.0 {
        (diff - 0.5 * diff.signum()).abs() * diff.signum() / var.sqrt()
    } else {
        0.0
    };
    Wilcoxon {
        n,
        w_plus,
        z,
        p_value: (2.0 * normal::sf(z.abs())).min(1.0),
    }
}

/// The one-sided upper confidence limit of a binomial proportion after `k`
/// successes in `n` trials (Clopper and Pearson 1934): the `p` at which
/// `P(Bin(n, p) <= k) = 1 - confidence`, so that the true proportion is below
/// it with at least that confidence. For `k = 0` it is `1 - (1 -
/// confidence)^(1/n)`, about `3 / n` at 95% (the "rule of three").
///
/// Meant for small `k` (the cdf is summed term by term); found by bisection
/// to a relative `1e-12`.
pub fn binomial_upper_limit(k: u64, n: u64, confidence: f64) -> f64 {
    if n == 0 || k >= n {
        return 1.0;
    }
    let alpha = 1.0 - confidence;
    if k == 0 {
        return -(alpha.ln() / n as f64).exp_m1();
    }
    let (nf, ln_n_fact) = (n as f64, libm::lgamma(n as f64 + 1.0));
    let cdf = |p: f64| {
        let (ln_p, ln_q) = (p.ln(), (-p).ln_1p());
        (0..=k)
            .map(|i| {
                let i = i as f64;
                let ln_choose = ln_n_fact - libm::lgamma(i + 1.0) - libm::lgamma(nf - i + 1.0);
                (ln_choose + i * ln_p + (nf - i) * ln_q).exp()
            })
            .sum::<f64>()
    };
    // The cdf falls as p grows: bisect on a log scale between k / n and 1.
    let (mut lo, mut hi) = (k as f64 / nf, 1.0f64);
    for _ in 0..200 {
        let mid = (lo * hi).sqrt();
        if cdf(mid) > alpha {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-12 * hi {
            break;
        }
    }
    hi
}

/// The closeness checks of this folder's tests.
#[cfg(test)]
mod check {
    /// `|actual - expected| <= tolerance`, with a message.
    pub(super) fn close(actual: f64, expected: f64, tolerance: f64, what: &str) {
        assert!(
            (actual - expected).abs() <= tolerance,
            "{what}: {actual} is not within {tolerance} of {expected}"
        );
    }

    /// Relative closeness.
    pub(super) fn close_rel(actual: f64, expected: f64, relative: f64, what: &str) {
        close(actual, expected, relative * expected.abs(), what);
    }
}

#[cfg(test)]
mod tests {
    use super::check::{close, close_rel};
    use super::*;

    #[test]
    fn geometric_means_say_when_an_answer_is_missing() {
        assert!((geometric_mean(&[0.5, 2.0]) - 1.0).abs() < 1e-12);
        assert!(geometric_mean(&[]).is_nan());
        assert_eq!(geometric_mean(&[1.0, f64::INFINITY]), f64::INFINITY);
    }

    #[test]
    fn percentiles_interpolate_between_order_statistics() {
        let v = [4.0, 1.0, 3.0, 2.0];
        assert_eq!(percentile(&v, 0.0), 1.0);
        assert_eq!(percentile(&v, 1.0), 4.0);
        assert_eq!(percentile(&v, 0.5), 2.5);
        // R: quantile(c(1, 2, 3, 4), 0.9) = 3.7.
        assert!((percentile(&v, 0.9) - 3.7).abs() < 1e-12);
        assert_eq!(percentile(&[f64::NAN, 2.0], 0.5), 2.0);
        assert!(percentile(&[], 0.5).is_nan());
        assert_eq!(percentile(&v, 0.5), median(&v));
    }

    /// Half a unit of the third significant digit of `x`.
    fn half_unit_of_3_digits(x: f64) -> f64 {
        0.005 * 10f64.powf(x.abs().log10().floor())
    }

    // R's `airquality` data set: Ozone (ppb) by Month, May to September, NAs
    // dropped (116 values). Data as distributed with R (datasets package),
    // copied from Rdatasets' csv/datasets/airquality.csv.
    const OZONE_MAY: [f64; 26] = [
        41.0, 36.0, 12.0, 18.0, 28.0, 23.0, 19.0, 8.0, 7.0, 16.0, 11.0, 14.0, 18.0, 14.0, 34.0,
        6.0, 30.0, 11.0, 1.0, 11.0, 4.0, 32.0, 23.0, 45.0, 115.0, 37.0,
    ];
    const OZONE_JUNE: [f64; 9] = [29.0, 71.0, 39.0, 23.0, 21.0, 37.0, 20.0, 12.0, 13.0];
    const OZONE_JULY: [f64; 26] = [
        135.0, 49.0, 32.0, 64.0, 40.0, 77.0, 97.0, 97.0, 85.0, 10.0, 27.0, 7.0, 48.0, 35.0, 61.0,
        79.0, 63.0, 16.0, 80.0, 108.0, 20.0, 52.0, 82.0, 50.0, 64.0, 59.0,
    ];
    const OZONE_AUGUST: [f64; 26] = [
        39.0, 9.0, 16.0, 78.0, 35.0, 66.0, 122.0, 89.0, 110.0, 44.0, 28.0, 65.0, 22.0, 59.0, 23.0,
        31.0, 44.0, 21.0, 9.0, 45.0, 168.0, 73.0, 76.0, 118.0, 84.0, 85.0,
    ];
    const OZONE_SEPTEMBER: [f64; 29] = [
        96.0, 78.0, 73.0, 91.0, 47.0, 32.0, 20.0, 23.0, 21.0, 24.0, 44.0, 21.0, 28.0, 9.0, 13.0,
        46.0, 18.0, 13.0, 24.0, 16.0, 13.0, 23.0, 36.0, 7.0, 14.0, 30.0, 14.0, 18.0, 20.0,
    ];

    // R's `ToothGrowth` data set: tooth length by dose of vitamin C (0.5, 1 and
    // 2 mg/day), 20 guinea pigs each (both supplements, VC then OJ). Data as
    // distributed with R, copied from selva86/datasets' ToothGrowth.csv.
    const TOOTH_05: [f64; 20] = [
        4.2, 11.5, 7.3, 5.8, 6.4, 10.0, 11.2, 11.2, 5.2, 7.0, 15.2, 21.5, 17.6, 9.7, 14.5, 10.0,
        8.2, 9.4, 16.5, 9.7,
    ];
    const TOOTH_1: [f64; 20] = [
        16.5, 16.5, 15.2, 17.3, 22.5, 17.3, 13.6, 14.5, 18.8, 15.5, 19.7, 23.3, 23.6, 26.4, 20.0,
        25.2, 25.8, 21.2, 14.5, 27.3,
    ];
    const TOOTH_2: [f64; 20] = [
        23.6, 18.5, 33.9, 25.5, 26.4, 32.5, 26.7, 21.5, 23.3, 29.5, 25.5, 26.4, 22.4, 24.5, 24.8,
        30.9, 26.4, 27.3, 29.4, 23.0,
    ];

    fn ozone() -> [&'static [f64]; 5] {
        [
            &OZONE_MAY,
            &OZONE_JUNE,
            &OZONE_JULY,
            &OZONE_AUGUST,
            &OZONE_SEPTEMBER,
        ]
    }

    #[test]
    fn kruskal_wallis_matches_r_on_airquality() {
        // R's documented example `kruskal.test(Ozone ~ Month, data = airquality)`:
        // "Kruskal-Wallis chi-squared = 29.267, df = 4, p-value = 6.901e-06"
        // (output published at https://thoughtfulexaminations.com/?p=18959; the
        // same chi2 = 29.27 in easystats/report's test snapshot
        // tests/testthat/_snaps/windows/report.htest-kruskal.md). Tolerances: half
        // a unit of the last published digit.
        let kw = kruskal_wallis(&ozone()).unwrap();
        assert_eq!(kw.n, 116);
        assert_eq!(kw.df, 4);
        close(kw.h, 29.267, 0.0005, "H");
        close(kw.p, 6.901e-6, 0.0005e-6, "p");
    }

    #[test]
    fn kruskal_wallis_without_ties_matches_the_textbook_formula() {
        // Hand computation: ranks of [1, 2, 3] and [4, 5, 6] are the values
        // themselves; H = 12 / 42 (36 / 3 + 225 / 3) - 21 = 27 / 7.
        let kw = kruskal_wallis(&[&[1.0, 2.0, 3.0], &[4.0, 5.0, 6.0]]).unwrap();
        close(kw.h, 27.0 / 7.0, 1e-12, "H");
        // One degree of freedom: P(chi2_1 > h) = erfc(sqrt(h / 2)).
        close_rel(kw.p, libm::erfc((kw.h / 2.0).sqrt()), 1e-12, "p");
    }

    #[test]
    fn dunn_matches_rstatix_on_tooth_growth() {
        // rstatix's documented example `ToothGrowth %>% dunn_test(len ~ dose)`
        // (two-sided, Holm by default; tie-corrected, the same formula as here),
        // in its reference page docs/reference/dunn_test.html:
        //   0.5 vs 1: statistic 3.55, p 3.78e-4,  p.adj 7.56e-4
        //   0.5 vs 2: statistic 6.36, p 1.98e-10, p.adj 5.95e-10
        //   1   vs 2: statistic 2.81, p 4.99e-3,  p.adj 4.99e-3
        // rstatix's statistic is the later group's mean rank minus the earlier
        // one's; ours is a - b, so the signs flip. Tolerances: half a unit of
        // the last published digit (3 significant digits for the p-values).
        let pairs = dunn(&[&TOOTH_05, &TOOTH_1, &TOOTH_2]).unwrap();
        let expected = [
            (0, 1, 3.55, 3.78e-4, 7.56e-4),
            (0, 2, 6.36, 1.98e-10, 5.95e-10),
            (1, 2, 2.81, 4.99e-3, 4.99e-3),
        ];
        assert_eq!(pairs.len(), 3);
        for (pair, (a, b, z, p, p_holm)) in pairs.iter().zip(expected) {
            assert_eq!((pair.a, pair.b), (a, b));
            close(-pair.z, z, 0.005, "z");
            close(pair.p, p, half_unit_of_3_digits(p), "p");
            close(
                pair.p_holm,
                p_holm,
                half_unit_of_3_digits(p_holm),
                "p (Holm)",
            );
        }
    }

    #[test]
    fn dunn_matches_unistat_on_zar_ponds() {
        // pH in four ponds (Zar 2010, Biostatistical Analysis), with the
        // Bonferroni-adjusted p-values that FSA's tests take from UniStat
        // (fishR-Core-Team/FSA tests/testthat/EXS_dunnTest.R and
        // test_dunnTest_VALIDATE.R: 0.1956, 0.0191, 1, 0.0166, 1, 1 for the
        // comparisons 2-1, 3-1, 3-2, 4-1, 4-2, 4-3; two-sided). Bonferroni is
        // m p capped at 1, so the three below 1 give p to 4 digits; from them
        // Holm's adjustment follows by hand: the two smallest p (4-1 and 3-1) get
        // 6 p(4-1) = 0.0166 and max(0.0166, 5 p(3-1)) = 0.0166, the third (2-1)
        // 4 p(2-1) = 0.1304.
        let ponds: [&[f64]; 4] = [
            &[7.68, 7.69, 7.70, 7.70, 7.72, 7.73, 7.73, 7.76],
            &[7.71, 7.73, 7.74, 7.74, 7.78, 7.78, 7.80, 7.81],
            &[7.74, 7.75, 7.77, 7.78, 7.80, 7.81, 7.84],
            &[7.71, 7.71, 7.74, 7.79, 7.81, 7.85, 7.87, 7.91],
        ];
        let pairs = dunn(&ponds).unwrap();
        let find = |a, b| *pairs.iter().find(|p| p.a == a && p.b == b).unwrap();
        let bonferroni = |pair: DunnPair| (6.0 * pair.p).min(1.0);
        close(bonferroni(find(0, 1)), 0.1956, 0.00005, "2-1");
        close(bonferroni(find(0, 2)), 0.0191, 0.00005, "3-1");
        close(bonferroni(find(0, 3)), 0.0166, 0.00005, "4-1");
        for (a, b) in [(1, 2), (1, 3), (2, 3)] {
            assert_eq!(bonferroni(find(a, b)), 1.0, "{a}-{b}");
        }
        close(find(0, 3).p_holm, 0.0166, 0.0001, "Holm 4-1");
        close(find(0, 2).p_holm, 0.0166, 0.0001, "Holm 3-1");
        close(find(0, 1).p_holm, 0.1304, 0.0002, "Holm 2-1");
        // Pond 1 has the lowest pH: every z of a pair with it is negative.
        assert!(pairs.iter().filter(|p| p.a == 0).all(|p| p.z < 0.0));
    }

    #[test]
    fn shapiro_wilk_matches_r_on_tooth_growth() {
        // `shapiro.test(ToothGrowth$len)`: "W = 0.96743, p-value = 0.1091"
        // (published at https://r-stats-lightbridge.netlify.app/stats/normality-test.html).
        let all: Vec<f64> = [TOOTH_05, TOOTH_1, TOOTH_2].concat();
        let sw = shapiro_wilk(&all).unwrap();
        assert_eq!(sw.n, 60);
        close(sw.w, 0.96743, 0.000005, "W");
        close(sw.p, 0.1091, 0.00005, "p");
    }

    #[test]
    fn shapiro_wilk_matches_r_to_many_digits() {
        // R `shapiro.test` with options(digits = 16), quoted in SciPy's test
        // suite (scipy/stats/tests/test_morestats.py, TestShapiro:
        // test_length_3_gh18322 and test_gh14462): n = 3, the exact p-value.
        // Tolerance: one unit of the last published digit (W to 14 decimals, p
        // to 13); we agree to within half of that.
        let sw =
            shapiro_wilk(&[-0.7746653110021126, -0.4344432067942129, 1.8157053280290931]).unwrap();
        close(sw.w, 0.84658770645509, 1e-14, "W");
        close(sw.p, 0.2313666489882, 1e-13, "p");
        // Tiny values: scale-free.
        let sw = shapiro_wilk(&[0.0, 3.39996924e-08, -6.35166875e-09]).unwrap();
        close(sw.w, 0.86468431705371, 1e-14, "W");
        close(sw.p, 0.2805581751566, 1e-13, "p");
        // "Extracted from original paper" in the same SciPy test (test_basic),
        // n = 25: W = 0.83467, p = 0.000914; SciPy checks p to 5 decimals. That p
        // is not R's output, and AS R94 gives 0.00091349, 5.1e-7 below it, so the
        // check is to 1e-6.
        let x = [
            0.139, 0.157, 0.175, 0.256, 0.344, 0.413, 0.503, 0.577, 0.614, 0.655, 0.954, 1.392,
            1.557, 1.648, 1.690, 1.994, 2.174, 2.206, 3.245, 3.510, 3.571, 4.354, 4.980, 6.084,
            8.351,
        ];
        let sw = shapiro_wilk(&x).unwrap();
        close(sw.w, 0.83467, 0.000005, "W");
        close(sw.p, 0.000914, 0.000001, "p");
    }

    #[test]
    fn shapiro_wilk_small_samples_match_the_published_critical_values() {
        // For 4 <= n <= 11 the p-value uses Royston's small-sample transform. At
        // the 5% critical values of W from Shapiro and Wilk's (1965) Table 6 (as
        // tabulated in the US EPA's Unified Guidance, Appendix D, Table 10-3) the
        // p-value must be about 0.05. Royston's approximation (the same in R)
        // gives 0.037 to 0.047 there: it is an approximation of the tabled
        // distribution, fitted for all n at once, and W is tabled to 3 digits. So
        // the check is loose: it catches a wrong coefficient or branch, not the
        // approximation's own error.
        let critical = [
            (4, 0.748),
            (5, 0.762),
            (6, 0.788),
            (7, 0.803),
            (8, 0.818),
            (9, 0.829),
            (10, 0.842),
            (11, 0.850),
        ];
        for (n, w) in critical {
            let p = shapiro_wilk_p(w, 1.0 - w, n);
            close(p, 0.045, 0.01, &format!("p at the 5% point for n = {n}"));
        }
        // And through the whole computation: evenly spaced values are close to
        // normal for small n; one far outlier is not.
        let even = shapiro_wilk(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0]).unwrap();
        assert!(even.p > 0.5 && even.w > 0.95, "{even:?}");
        let outlier = shapiro_wilk(&[1.0, 1.1, 1.2, 1.3, 1.4, 1.5, 1.6, 1.7, 100.0]).unwrap();
        assert!(outlier.p < 0.001, "{outlier:?}");
    }

    #[test]
    fn shapiro_wilk_rejects_what_it_cannot_test() {
        assert!(matches!(
            shapiro_wilk(&[1.0, 2.0]),
            Err(StatsError::TooFew {
                needed: 3,
                found: 2,
                ..
            })
        ));
        assert!(matches!(
            shapiro_wilk(&vec![1.0; 5001]),
            Err(StatsError::TooMany { .. })
        ));
        assert!(matches!(
            shapiro_wilk(&[1.0, f64::NAN, 2.0]),
            Err(StatsError::NonFinite { index: 1, .. })
        ));
        assert!(matches!(
            shapiro_wilk(&[5.0, 5.0, 5.0, 5.0]),
            Err(StatsError::AllEqual { .. })
        ));
        let message = shapiro_wilk(&[1.0]).unwrap_err().to_string();
        assert_eq!(
            message,
            "the Shapiro-Wilk test needs at least 3 values, found 1"
        );
    }

    #[test]
    fn group_tests_reject_what_they_cannot_test() {
        let a: &[f64] = &[1.0, 2.0];
        assert!(matches!(
            kruskal_wallis(&[a]),
            Err(StatsError::TooFewGroups { found: 1, .. })
        ));
        assert!(matches!(
            dunn(&[a, &[]]),
            Err(StatsError::EmptyGroup { group: 1, .. })
        ));
        assert!(matches!(
            kruskal_wallis(&[a, &[f64::INFINITY]]),
            Err(StatsError::NonFinite { index: 2, .. })
        ));
        assert!(matches!(
            dunn(&[&[3.0, 3.0], &[3.0]]),
            Err(StatsError::AllEqual { .. })
        ));
    }

    #[test]
    fn holm_matches_a_hand_computation() {
        // Sorted 0.01, 0.02, 0.03, 0.04 times 4, 3, 2, 1: 0.04, 0.06, 0.06, 0.06
        // (monotone), returned in the input order.
        let adjusted = holm(&[0.03, 0.01, 0.04, 0.02]);
        let expected = [0.06, 0.04, 0.06, 0.06];
        for (a, e) in adjusted.iter().zip(expected) {
            close(*a, e, 1e-15, "Holm");
        }
        assert_eq!(holm(&[0.5, 0.9]), vec![1.0, 1.0]);
        assert!(holm(&[]).is_empty());
    }

    #[test]
    fn gamma_q_matches_closed_forms() {
        // Q(1, x) = e^-x; Q(2, x) = e^-x (1 + x); Q(1/2, x) = erfc(sqrt x);
        // Q(3/2, x) = erfc(sqrt x) + 2 sqrt(x / pi) e^-x; over both branches.
        let pi = std::f64::consts::PI;
        for x in [
            1e-6, 0.01, 0.3, 1.0, 1.4, 2.5, 4.0, 10.0, 30.0, 100.0, 600.0,
        ] {
            close_rel(gamma_q(1.0, x), (-x).exp(), 1e-13, &format!("Q(1, {x})"));
            close_rel(
                gamma_q(2.0, x),
                (-x).exp() * (1.0 + x),
                1e-13,
                &format!("Q(2, {x})"),
            );
            close_rel(
                gamma_q(0.5, x),
                libm::erfc(x.sqrt()),
                1e-12,
                &format!("Q(1/2, {x})"),
            );
            close_rel(
                gamma_q(1.5, x),
                libm::erfc(x.sqrt()) + 2.0 * (x / pi).sqrt() * (-x).exp(),
                1e-12,
                &format!("Q(3/2, {x})"),
            );
        }
        // Integer a: Q(a, x) = e^-x sum_{k < a} x^k / k!.
        for (a, x) in [(5.0, 3.0), (5.0, 9.0), (20.0, 15.0), (20.0, 40.0)] {
            let mut term = 1.0;
            let mut sum = 1.0;
            for k in 1..a as usize {
                term *= x / k as f64;
                sum += term;
            }
            close_rel(
                gamma_q(a, x),
                (-x).exp() * sum,
                1e-12,
                &format!("Q({a}, {x})"),
            );
        }
        assert_eq!(gamma_q(2.0, 0.0), 1.0);
        assert!(gamma_q(0.0, 1.0).is_nan() && gamma_q(1.0, -1.0).is_nan());
        assert_eq!(chi_squared_sf(0.0, 3.0), 1.0);
        // chi2 with 2 df: P(X > x) = e^{-x/2}.
        close_rel(chi_squared_sf(7.0, 2.0), (-3.5f64).exp(), 1e-13, "chi2_2");
    }

    #[test]
    fn ranks_share_ties() {
        let (ranks, ties) = mid_ranks(&[10.0, 20.0, 10.0, 30.0, 10.0]);
        assert_eq!(ranks, vec![2.0, 4.0, 2.0, 5.0, 2.0]);
        assert_eq!(ties, 24.0);
    }

    #[test]
    fn descriptive_statistics() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median(&[]).is_nan());
        assert_eq!(mean(&[1.0, 2.0, 6.0]), 3.0);
        close(
            sample_sd(&[1.0, 2.0, 6.0]).unwrap(),
            7f64.sqrt(),
            1e-15,
            "sd",
        );
        assert_eq!(sample_sd(&[1.0]), None);
    }

    #[test]
    fn wilcoxon_matches_a_hand_computation() {
        // Differences 1..=10 all positive: W+ = 55, mean 27.5, var 96.25.
        let d: Vec<f64> = (1..=10).map(f64::from).collect();
        let w = wilcoxon_signed_rank(&d);
        assert_eq!(w.n, 10);
        assert_eq!(w.w_plus, 55.0);
        assert!((w.z - (27.0 / 96.25f64.sqrt())).abs() < 1e-12);
        assert!(w.p_value < 0.01);
        // Symmetric differences: no evidence.
        let s = wilcoxon_signed_rank(&[1.0, -1.0, 2.0, -2.0, 3.0, -3.0]);
        assert!(s.p_value > 0.9, "{s:?}");
        assert_eq!(wilcoxon_signed_rank(&[0.0, 0.0]).p_value, 1.0);
    }

    #[test]
    fn binomial_upper_limits_solve_their_defining_equation() {
        // No miss in n trials: 1 - 0.05^(1/n), about 3 / n.
        let p = binomial_upper_limit(0, 100_000, 0.95);
        assert!((p - (1.0 - 0.05f64.powf(1e-5))).abs() < 1e-15, "{p}");
        assert!((p * 1e5 - 2.9957).abs() < 1e-3, "{p}");
        // One in ten: P(Bin(10, p) <= 1) = (1 - p)^10 + 10 p (1 - p)^9 = 0.05, at
        // 0.3942 (the one-sided 95% Clopper-Pearson limit, as tabulated).
        let p = binomial_upper_limit(1, 10, 0.95);
        let cdf = (1.0 - p).powi(10) + 10.0 * p * (1.0 - p).powi(9);
        assert!((cdf - 0.05).abs() < 1e-10, "{cdf}");
        assert!((p - 0.3942).abs() < 1e-4, "{p}");
        // Nine in a million: near the Poisson limit chi2(0.95, 20) / 2 / n = 15.705 / n.
        let p = binomial_upper_limit(9, 1_000_000, 0.95);
        assert!((p * 1e6 - 15.705).abs() < 0.01, "{p}");
    }
}
