//! Clark's moment matching with correlations (`--method clark`): an *estimate*,
//! not a bound.
//!
//! Every start and finish time is a Gaussian in *canonical first-order form*,
//! as in statistical static timing analysis (Visweswariah et al. 2004):
//!
//! ```text
//! T = mean + sum_k a_k e_k,    e_k independent standard normal sources,
//! ```
//!
//! so that `var T = |a|^2` and `cov(T, U) = a . b` for any two times. Because
//! the sources are shared, two finishes that both follow a job carry that job's
//! variance in common, and the max of them sees their correlation.
//!
//! **Sums.** A duration `clamp(N(m, s^2), lo, hi)` is replaced by the Gaussian
//! with the clamped variable's mean and variance
//! ([`normal::clamped_moments`](crate::normal::clamped_moments)); it is one new
//! source of its own. A finish is its start plus that duration: means add, and
//! the duration's coefficient is appended. A wait shifts the mean.
//!
//! **Maxes.** A start is the max of the agent's previous finish and the
//! precedences' releases (a job with no input starts at 0). Two inputs
//! `X_1 = (m_1, a_1)` and `X_2 = (m_2, a_2)` are combined by Clark's (1961)
//! exact first two moments of the max of two correlated Gaussians:
//!
//! ```text
//! theta = sqrt(s1^2 + s2^2 - 2 rho s1 s2) = |a_1 - a_2|,   alpha = (m1 - m2) / theta,
//! E[max]   = m1 Phi(alpha) + m2 Phi(-alpha) + theta phi(alpha),
//! E[max^2] = (m1^2 + s1^2) Phi(alpha) + (m2^2 + s2^2) Phi(-alpha) + (m1 + m2) theta phi(alpha),
//! ```
//!
//! and the max is matched by a canonical form whose sensitivities are the
//! tightness-weighted blend `a = T a_1 + (1 - T) a_2`, `T = Phi(alpha)`, plus a
//! *new* source for the variance the blend does not explain, with coefficient
//! `sqrt(max(0, var - |a|^2))`. (The second moment is computed with the means
//! shifted by `m2`, which is the same formula without its cancellation.) When
//! `theta` is negligible next to the inputs' spreads, `X_1 - X_2` is a
//! constant and the max is the input with the larger mean. More than two
//! inputs are folded pairwise in a fixed order: the agent's previous finish,
//! then the precedences in the problem's order.
//!
//! **Truncation.** A form keeps at most `K` sensitivities
//! ([`DEFAULT_SENSITIVITIES`], or the limit given to [`run_truncated`]): when a
//! sum or a max makes more, the `K - 1` largest by absolute value stay and the
//! others are lumped into one new source with their summed variance. The
//! form's variance is kept; what is lost is the correlation that the small
//! sensitivities carried to other forms, which then counts as independence.
//! On generated problems of up to 400 jobs the `1 - risk` quantile moves by
//! less than 0.1% at `K = 64` (BENCHMARKS.md, "Clark's truncated sensitivities").
//!
//! **Memory.** Sensitivities are stored sparsely, by source. A finish is freed
//! as soon as its last successor (the agent's next job and every precedence
//! successor) has read it, so memory follows the live frontier of the pass,
//! not the whole plan. Sinks are folded into the makespan as soon as they are
//! computed, in slot order, which is the order of [`Plan::sinks`]: the same
//! fold as keeping them to the end.
//!
//! **Outputs.** The makespan is the Clark max over the sinks; its `1 - risk`
//! quantile is `mean + sd * Phi^-1(1 - risk)`. An absolute deadline is missed
//! with probability `P(F > by)` of its finish's Gaussian. A relative deadline
//! `finish(to) - start(from) <= within` is the difference of two canonical
//! forms, whose variance `|a_to - a_from|^2` uses their covariance: the part of
//! the history they share cancels, which is why the start forms of `from` jobs
//! are kept until their `to` is known. There is no joint probability of all
//! deadlines (`p_all_met` is `None`).
//!
//! # What it promises
//!
//! Nothing: it is an estimate. Clark's moments are exact for the max of two
//! Gaussians, but the max is not Gaussian, and matching it by one (then
//! feeding it to further maxes) makes errors that may go either way; clamped
//! durations are not Gaussian either. It is usually close in the mean and
//! tends to understate upper quantiles of maxes of many near-equal inputs
//! (their right skew is lost). Use `bound` for a guarantee and `montecarlo`
//! for the truth.
//!
//! **Cost.** Every sum and max touches the sensitivities of its inputs, at
//! most `K` each, so the pass takes `O((jobs + precedences) K log K)` time
//! (the `log K` only when a form is truncated) and `O(live frontier x K)`
//! memory (the frontier is small on a chain). Untruncated, a long chain costs
//! `O(jobs^2)` time, as every job adds a source that every later form keeps.
//!
//! References: C. E. Clark (1961), "The greatest of a finite set of random
//! variables", Operations Research 9(2), 145-162; C. Visweswariah, K. Ravindran,
//! K. Kalafala, S. G. Walker, S. Narayan (2004), "First-order incremental
//! block-based statistical timing analysis", DAC 2004 (canonical forms and
//! tightness probabilities).

use crate::estimate::Estimate;
use crate::model::Problem;
use crate::normal::{cdf, clamped_moments, inverse_cdf, pdf, sf};
use crate::timing::{Plan, SlotDeadline};

/// `theta` below this fraction of `s1 + s2` counts as zero: the difference of
/// the two inputs is then a constant (to rounding), and the max is the later one.
const THETA_EPS: f64 = 1e-12;

/// A residual variance below this fraction of the max's variance is rounding,
/// and gets no source.
const RESIDUAL_EPS: f64 = 1e-14;

/// How many sensitivities a canonical form keeps by default (see
/// [`run_truncated`]): on generated problems of 25 to 400 jobs the quantiles
/// move by well under 0.1% against keeping them all (BENCHMARKS.md), while a
/// chain of `n` jobs costs `O(n K)` instead of `O(n^2)`.
pub const DEFAULT_SENSITIVITIES: usize = 64;

/// A time in canonical first-order form: `mean + sum_k a_k e_k`, with the
/// nonzero sensitivities `(k, a_k)` stored sparsely in increasing `k`.
///
/// Sources not listed have coefficient zero, so forms made before a source
/// existed need no padding.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Canonical {
    /// The mean.
    pub mean: f64,
    /// The sensitivities `(source, coefficient)`, sources increasing.
    pub coeffs: Vec<(usize, f64)>,
}

impl Canonical {
    /// A constant time.
    pub fn constant(mean: f64) -> Canonical {
        Canonical {
            mean,
            coeffs: Vec::new(),
        }
    }

    /// `|a|^2`.
    pub fn variance(&self) -> f64 {
        self.coeffs.iter().map(|(_, a)| a * a).sum()
    }

    /// Standard deviation.
    pub fn sd(&self) -> f64 {
        self.variance().sqrt()
    }

    /// `a . b`: the covariance of two times.
    pub fn covariance(&self, other: &Canonical) -> f64 {
        let mut sum = 0.0;
        merge(&self.coeffs, &other.coeffs, |a, b| sum += a * b);
        sum
    }

    /// `|a - b|^2`: the variance of the difference of two times.
    pub fn variance_of_difference(&self, other: &Canonical) -> f64 {
        let mut sum = 0.0;
        merge(&self.coeffs, &other.coeffs, |a, b| sum += (a - b) * (a - b));
        sum
    }

    /// Adds `coeff * e_k` for a source `k` newer than every source listed.
    fn push_source(&mut self, k: usize, coeff: f64) {
        debug_assert!(self.coeffs.last().is_none_or(|&(last, _)| last < k));
        self.coeffs.push((k, coeff));
    }
}

/// Calls `f(a_k, b_k)` for every source listed in `a` or `b` (zero where one
/// of them does not list it), in increasing source order.
fn merge(a: &[(usize, f64)], b: &[(usize, f64)], mut f: impl FnMut(f64, f64)) {
    let (mut i, mut j) = (0, 0);
    while i < a.len() || j < b.len() {
        let ka = a.get(i).map_or(usize::MAX, |e| e.0);
        let kb = b.get(j).map_or(usize::MAX, |e| e.0);
        if ka == kb {
            f(a[i].1, b[j].1);
            i += 1;
            j += 1;
        } else if ka < kb {
            f(a[i].1, 0.0);
            i += 1;
        } else {
            f(0.0, b[j].1);
            j += 1;
        }
    }
}

/// `P(X > t)` for a Gaussian of mean `mean` and standard deviation `sd`
/// (a point mass when `sd = 0`).
fn survival(mean: f64, sd: f64, t: f64) -> f64 {
    if sd > 0.0 {
        sf((t - mean) / sd)
    } else if mean > t {
        1.0
    } else {
        0.0
    }
}

/// Clark's first two moments of `max(X1, X2)` for Gaussians with means `m1`,
/// `m2`, variances `v1`, `v2` and `theta^2 = var(X1 - X2)`; returns the mean,
/// the variance and the tightness `Phi(alpha)`. `theta` must be positive.
fn clark_moments(m1: f64, v1: f64, m2: f64, v2: f64, theta: f64) -> (f64, f64, f64) {
    let d = m1 - m2;
    let alpha = d / theta;
    let (t, t_c, ph) = (cdf(alpha), sf(alpha), pdf(alpha));
    // Moments of max(X1, X2) - m2: the same formulas with m2 = 0.
    let e = d * t + theta * ph;
    let e2 = (d * d + v1) * t + v2 * t_c + d * theta * ph;
    (m2 + e, (e2 - e * e).max(0.0), t)
}

/// The pass over the slots: sources issued so far, and the max of two forms.
#[derive(Debug)]
struct Pass {
    /// Number of sources issued so far (the next source's index).
    sources: usize,
    /// The most sensitivities a form keeps (at least 2).
    limit: usize,
    /// The most sensitivities any form has held after truncation.
    longest: usize,
}

impl Pass {
    /// Keeps the `limit - 1` largest sensitivities of `form` (by absolute
    /// value) and lumps the rest into one new source of the same variance.
    ///
    /// The form's variance is unchanged; what is lost is the correlation
    /// that the dropped sources carried to other forms (their share now
    /// counts as independent, which is why the smallest ones go). The lump
    /// is a source rather than a private variance so that copies of the form
    /// (a finish read by several successors) stay correlated through it.
    fn truncate(&mut self, form: &mut Canonical) {
        if form.coeffs.len() <= self.limit {
            self.longest = self.longest.max(form.coeffs.len());
            return;
        }
        let keep = self.limit - 1;
        form.coeffs
            .select_nth_unstable_by(keep, |a, b| b.1.abs().total_cmp(&a.1.abs()));
        let dropped: f64 = form.coeffs[keep..].iter().map(|(_, a)| a * a).sum();
        form.coeffs.truncate(keep);
        form.coeffs.sort_unstable_by_key(|&(k, _)| k);
        if dropped > 0.0 {
            let k = self.new_source();
            form.push_source(k, dropped.sqrt());
        }
        self.longest = self.longest.max(form.coeffs.len());
    }

    /// A new source, returning its index.
    fn new_source(&mut self) -> usize {
        self.sources += 1;
        self.sources - 1
    }

    /// Clark's max of `x + x_shift` and `y + y_shift`, as a canonical form.
    fn max2(&mut self, x: &Canonical, x_shift: f64, y: &Canonical, y_shift: f64) -> Canonical {
        let (m1, m2) = (x.mean + x_shift, y.mean + y_shift);
        let (v1, v2) = (x.variance(), y.variance());
        let theta = x.variance_of_difference(y).sqrt();
        if theta.is_nan() || theta <= THETA_EPS * (v1.sqrt() + v2.sqrt()) {
            // X1 - X2 is (almost) the constant m1 - m2: the later one is the max.
            let (later, mean) = if m1 >= m2 { (x, m1) } else { (y, m2) };
            return Canonical {
                mean,
                coeffs: later.coeffs.clone(),
            };
        }
        let (mean, var, t) = clark_moments(m1, v1, m2, v2, theta);
        let t_c = sf((m1 - m2) / theta);
        let mut coeffs = Vec::with_capacity(x.coeffs.len().max(y.coeffs.len()) + 1);
        let (mut i, mut j) = (0, 0);
        while i < x.coeffs.len() || j < y.coeffs.len() {
            let kx = x.coeffs.get(i).map_or(usize::MAX, |e| e.0);
            let ky = y.coeffs.get(j).map_or(usize::MAX, |e| e.0);
            let k = kx.min(ky);
            let mut a = 0.0;
            if kx == k {
                a += t * x.coeffs[i].1;
                i += 1;
            }
            if ky == k {
                a += t_c * y.coeffs[j].1;
                j += 1;
            }
            if a != 0.0 {
                coeffs.push((k, a));
            }
        }
        let explained: f64 = coeffs.iter().map(|(_, a)| a * a).sum();
        let residual = var - explained;
        let mut max = Canonical { mean, coeffs };
        if residual > RESIDUAL_EPS * var {
            let k = self.new_source();
            max.push_source(k, residual.sqrt());
        }
        self.truncate(&mut max);
        max
    }
}

/// What the pass computes.
#[derive(Clone, Debug, PartialEq)]
pub struct ClarkSummary {
    /// The makespan's canonical form.
    pub makespan: Canonical,
    /// Each deadline's estimated miss probability, in problem order.
    pub p_miss: Vec<f64>,
    /// Number of independent sources created (durations, max residuals and
    /// the lumps of truncated sensitivities).
    pub sources: usize,
    /// The most sensitivities any canonical form held (at most the limit).
    pub longest_form: usize,
    /// The most canonical forms held at once (finishes, kept starts, makespan).
    pub peak_live_forms: usize,
}

/// Runs Clark's pass over `plan`, each form keeping at most
/// [`DEFAULT_SENSITIVITIES`] sensitivities.
pub fn run(plan: &Plan) -> ClarkSummary {
    run_truncated(plan, DEFAULT_SENSITIVITIES)
}

/// Runs Clark's pass over `plan`, each canonical form keeping at most
/// `max_sensitivities` sensitivities (values below 2 mean 2; `usize::MAX`
/// keeps them all, the untruncated pass).
pub fn run_truncated(plan: &Plan, max_sensitivities: usize) -> ClarkSummary {
    let n = plan.len();
    let (means, sds, mins, maxs) = (plan.curve_means(), plan.sds(), plan.mins(), plan.maxs());

    let mut is_sink = vec![false; n];
    for &s in plan.sinks() {
        is_sink[s as usize] = true;
    }
    // How many successors still have to read each finish.
    let mut readers = vec![0u32; n];
    // The pruned inputs (`Plan::inputs`): an input that can never be the
    // latest is left out, so no max is taken of a job and its own ancestor.
    for s in 0..n {
        for &p in plan.inputs(s).0 {
            readers[p as usize] += 1;
        }
    }

    // Deadlines touching each slot: relative ones keep their two ends until both exist.
    let deadlines = plan.deadlines();
    let mut from_of: Vec<Vec<usize>> = vec![Vec::new(); n];
    let mut to_of: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (d, deadline) in deadlines.iter().enumerate() {
        match *deadline {
            SlotDeadline::Absolute { slot, .. } => to_of[slot as usize].push(d),
            SlotDeadline::Relative { from, to, .. } => {
                from_of[from as usize].push(d);
                to_of[to as usize].push(d);
            }
        }
    }
    let mut kept_start: Vec<Option<Canonical>> = vec![None; deadlines.len()];
    let mut kept_finish: Vec<Option<Canonical>> = vec![None; deadlines.len()];
    let mut p_miss = vec![f64::NAN; deadlines.len()];

    let mut pass = Pass {
        sources: 0,
        limit: max_sensitivities.max(2),
        longest: 0,
    };
    let mut finish: Vec<Option<Canonical>> = vec![None; n];
    let mut makespan: Option<Canonical> = None;
    let mut live = 0usize;
    let mut peak_live = 0usize;

    for s in 0..n {
        // The start: Clark's max of the inputs, folded in a fixed order.
        let (preds, waits) = plan.inputs(s);
        let inputs = preds.iter().zip(waits).map(|(&p, &w)| (p as usize, w));
        let mut start: Option<Canonical> = None;
        for (p, wait) in inputs {
            let x = finish[p].as_ref().expect("a finish is kept until read");
            start = Some(match start {
                None => Canonical {
                    mean: x.mean + wait,
                    coeffs: x.coeffs.clone(),
                },
                Some(acc) => pass.max2(&acc, 0.0, x, wait),
            });
        }
        // Every input has been read: free the finishes no one else needs.
        for p in preds.iter().map(|&p| p as usize) {
            readers[p] -= 1;
            if readers[p] == 0 && finish[p].take().is_some() {
                live -= 1;
            }
        }
        let mut time = start.unwrap_or_else(|| Canonical::constant(0.0));
        for &d in &from_of[s] {
            kept_start[d] = Some(time.clone());
            live += 1;
        }

        // The finish: plus the duration, one new source.
        let (m, var) = clamped_moments(means[s], sds[s], mins[s], maxs[s]);
        time.mean += m;
        if var > 0.0 {
            let k = pass.new_source();
            time.push_source(k, var.sqrt());
            pass.truncate(&mut time);
        }
        for &d in &to_of[s] {
            if let SlotDeadline::Absolute { by, .. } = deadlines[d] {
                p_miss[d] = survival(time.mean, time.sd(), by);
            } else {
                kept_finish[d] = Some(time.clone());
                live += 1;
            }
        }
        for &d in from_of[s].iter().chain(&to_of[s]) {
            if let (SlotDeadline::Relative { within, .. }, Some(a), Some(b)) =
                (deadlines[d], &kept_start[d], &kept_finish[d])
            {
                let mean = b.mean - a.mean;
                let sd = b.variance_of_difference(a).sqrt();
                p_miss[d] = survival(mean, sd, within);
                kept_start[d] = None;
                kept_finish[d] = None;
                live -= 2;
            }
        }

        let pruned = readers[s] == 0 && !is_sink[s];
        if pruned {
            // Left out of every successor's inputs: it can never be the latest.
        } else if readers[s] == 0 {
            // A sink: fold it into the makespan now (the order of `plan.sinks()`).
            makespan = Some(match makespan {
                None => time,
                Some(acc) => {
                    live -= 1;
                    pass.max2(&acc, 0.0, &time, 0.0)
                }
            });
        } else {
            finish[s] = Some(time);
        }
        if !pruned {
            live += 1;
        }
        peak_live = peak_live.max(live);
    }

    ClarkSummary {
        makespan: makespan.unwrap_or_else(|| Canonical::constant(0.0)),
        p_miss,
        sources: pass.sources,
        longest_form: pass.longest,
        peak_live_forms: peak_live,
    }
}

/// Runs Clark's pass and reports it as an [`Estimate`] (see the module documentation).
pub fn estimate(problem: &Problem, plan: &Plan) -> Estimate {
    let summary = run(plan);
    let mean = summary.makespan.mean;
    let sd = summary.makespan.sd();
    let quantile = |p: f64| {
        if sd > 0.0 {
            mean + sd * inverse_cdf(p)
        } else {
            mean
        }
    };
    Estimate::from_quantiles(mean, sd, problem.risk(), quantile, summary.p_miss, None)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A form from dense coefficients (zeros are not listed).
    fn form(mean: f64, coeffs: &[f64]) -> Canonical {
        Canonical {
            mean,
            coeffs: coeffs
                .iter()
                .enumerate()
                .filter(|&(_, &a)| a != 0.0)
                .map(|(k, &a)| (k, a))
                .collect(),
        }
    }

    fn untruncated(sources: usize) -> Pass {
        Pass {
            sources,
            limit: usize::MAX,
            longest: 0,
        }
    }

    /// Clark's moments as the textbook writes them (no shift).
    fn textbook(m1: f64, s1: f64, m2: f64, s2: f64, rho: f64) -> (f64, f64) {
        let theta = (s1 * s1 + s2 * s2 - 2.0 * rho * s1 * s2).sqrt();
        let a = (m1 - m2) / theta;
        let e = m1 * cdf(a) + m2 * cdf(-a) + theta * pdf(a);
        let e2 = (m1 * m1 + s1 * s1) * cdf(a)
            + (m2 * m2 + s2 * s2) * cdf(-a)
            + (m1 + m2) * theta * pdf(a);
        (e, e2 - e * e)
    }

    #[test]
    fn the_max_of_two_correlated_forms_has_clarks_moments() {
        // X1 = 10 + 3 e0 + 4 e1, X2 = 11 + 3 e0 + 1 e2: cov 9.
        let (x, y) = (form(10.0, &[3.0, 4.0]), form(11.0, &[3.0, 0.0, 1.0]));
        let mut pass = untruncated(3);
        let max = pass.max2(&x, 0.0, &y, 0.0);
        let (s1, s2) = (5.0, 10f64.sqrt());
        let (e, v) = textbook(10.0, s1, 11.0, s2, 9.0 / (s1 * s2));
        assert!((max.mean - e).abs() < 1e-12, "{} vs {e}", max.mean);
        assert!(
            (max.variance() - v).abs() < 1e-12,
            "{} vs {v}",
            max.variance()
        );
        // The residual went to a new source.
        assert_eq!(pass.sources, 4);
        assert_eq!(max.coeffs.len(), 4);
    }

    #[test]
    fn a_shift_moves_the_max_like_the_mean() {
        let (x, y) = (form(10.0, &[2.0]), form(0.0, &[0.0, 3.0]));
        let mut pass = untruncated(2);
        let shifted = pass.max2(&x, 0.0, &y, 10.5);
        let direct = pass.max2(&x, 0.0, &form(10.5, &[0.0, 3.0]), 0.0);
        assert!((shifted.mean - direct.mean).abs() < 1e-12);
        assert!((shifted.variance() - direct.variance()).abs() < 1e-12);
    }

    #[test]
    fn perfectly_correlated_equal_spreads_give_the_later_input() {
        let (x, y) = (form(10.0, &[2.0, 1.0]), form(12.0, &[2.0, 1.0]));
        let mut pass = untruncated(2);
        let max = pass.max2(&x, 0.0, &y, 0.0);
        assert_eq!(max, y);
        assert_eq!(pass.sources, 2);
        // Two constants.
        let max = pass.max2(
            &Canonical::constant(3.0),
            0.0,
            &Canonical::constant(2.0),
            0.0,
        );
        assert_eq!(max, Canonical::constant(3.0));
    }

    #[test]
    fn a_far_leader_passes_through_without_a_new_source() {
        let (x, y) = (form(1000.0, &[2.0]), form(0.0, &[0.0, 3.0]));
        let mut pass = untruncated(2);
        let max = pass.max2(&x, 0.0, &y, 0.0);
        assert_eq!(max.mean, 1000.0);
        assert_eq!(max.variance(), 4.0);
        assert_eq!(pass.sources, 2);
    }

    #[test]
    fn the_variance_of_a_difference_uses_the_shared_sources() {
        let (x, y) = (form(0.0, &[3.0, 4.0]), form(0.0, &[3.0]));
        assert_eq!(x.variance_of_difference(&y), 16.0);
        assert_eq!(y.variance_of_difference(&x), 16.0);
        assert_eq!(x.covariance(&y), 9.0);
    }

    #[test]
    fn truncation_keeps_the_largest_sensitivities_and_the_variance() {
        let mut pass = Pass {
            sources: 6,
            limit: 3,
            longest: 0,
        };
        let mut x = form(5.0, &[0.5, -4.0, 0.1, 3.0, -0.2, 1.0]);
        let variance = x.variance();
        pass.truncate(&mut x);
        // The two largest by absolute value stay; the rest is one new source.
        let lump = (0.5f64 * 0.5 + 0.1 * 0.1 + 0.2 * 0.2 + 1.0).sqrt();
        assert_eq!(x.coeffs, vec![(1, -4.0), (3, 3.0), (6, lump)]);
        assert!((x.variance() - variance).abs() < 1e-12);
        assert_eq!(pass.sources, 7);
        // A form within the limit is left alone.
        let mut y = form(1.0, &[1.0, 2.0]);
        pass.truncate(&mut y);
        assert_eq!(y, form(1.0, &[1.0, 2.0]));
    }

    #[test]
    fn the_max_of_truncated_forms_stays_within_the_limit() {
        let mut pass = Pass {
            sources: 10,
            limit: 4,
            longest: 0,
        };
        let x = form(10.0, &[1.0, 1.0, 1.0, 0.0, 0.0, 1.0]);
        let y = form(10.5, &[0.0, 0.0, 0.0, 2.0, 2.0, 0.0, 1.0]);
        let max = pass.max2(&x, 0.0, &y, 0.0);
        assert!(max.coeffs.len() <= 4, "{:?}", max.coeffs);
        // The variance is Clark's, whatever was lumped.
        let theta = x.variance_of_difference(&y).sqrt();
        let (_, var, _) = clark_moments(10.0, x.variance(), 10.5, y.variance(), theta);
        assert!(
            (max.variance() - var).abs() < 1e-9,
            "{} vs {var}",
            max.variance()
        );
        assert!(max.coeffs.windows(2).all(|w| w[0].0 < w[1].0));
    }
}
