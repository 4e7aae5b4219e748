//! The source paper's Gaussian "upper bound" (`--method bound-paper`),
//! reproduced as published, for comparison.
//!
//! Liu, Natarajan and Gombolay represent every start and finish by one
//! Gaussian. **Sums** are exact: a finish is its start plus an independent
//! duration `N(curve mean, sd^2)`, so means and variances add (the duration's
//! clamp to `[min, max]` is ignored, as in the paper; a duration without noise
//! is the point `clamp(mean, min, max)`, which is exact). A wait shifts the mean.
//!
//! **Maxes.** For `Y = max_i X_i` the inputs are treated as independent, so
//! `F_Y(y) = prod_i F_Xi(y)` (for the positively associated finish times of a
//! schedule, the product is below the true cdf, so this side is conservative).
//! The paper starts from `G = N(max_i mu_i, (mean_i sigma_i)^2)` and line-searches
//! `mu` in steps `alpha` and `sigma` in steps `beta`, scaled as `sigma / c`,
//! until `F_G(y) <= prod_i F_Xi(y)` holds at 12 points spaced uniformly in
//! `[mu - 3 sigma, mu + 3 sigma]`.
//!
//! # The reading of the line search
//!
//! The text does not say how the two steps are combined, and the obvious
//! reading, stepping `mu` and `sigma` together, need not terminate: the 12
//! points sit at the fixed standard scores `z_k = -3 + 6k/11`, where `F_G` is
//! `Phi(z_k)` whatever `mu` and `sigma` are, so a point passes iff
//! `P(mu + sigma z_k) >= Phi(z_k)` for the product `P`. Raising `mu` helps every
//! point; raising `sigma` helps the upper half (`z_k > 0`) and hurts the lower
//! half, whose lowest point `mu - 3 sigma` moves left by `3 beta - alpha` per
//! joint step, into the region where one Gaussian's lower tail always exceeds
//! the product's (which decays like `exp(-sum (y - mu_i)^2 / (2 sigma_i^2))`).
//!
//! This module reads it as the line search that lets each failing point pick
//! the one move that can cure it:
//!
//! - `c = 10`; `alpha = sigma / c` with the *current* `sigma` (the mean moves in
//!   steps of a tenth of the current width); `beta = sigma_0 / c` with the
//!   starting `sigma_0 = mean_i sigma_i` (the width grows linearly).
//! - Each iteration checks the 12 points. If one in the lower half fails, `mu`
//!   grows by `alpha` (the only move that helps it); otherwise, if one in the
//!   upper half fails, `sigma` grows by `beta` (the move that lets `G`'s upper
//!   tail follow the widest input); when all 12 pass, `G` is returned.
//!
//! It terminates: with `mu >= mu_0` a `sigma` step needs an upper point with
//! `mu_0 + sigma z_6 < Q_P(Phi(3))` (`Q_P` the product's quantile), which
//! bounds `sigma`; a `mu` step needs a lower point with
//! `mu < Q_P(Phi(-3/11)) + 3 sigma`, which then bounds `mu`; every step is at
//! least `sigma_0 / c`. As a guard against extreme spreads of the inputs'
//! widths (a step count of order `c sigma_max / sigma_0`) the search stops
//! after 1000 iterations; it then restarts from
//! `N(max_i (mu_i + 3 sigma_i), (max_i sigma_i)^2)` and doubles a `mu` step
//! until the 12 points pass (raising `mu` alone always ends, since `P -> 1`).
//!
//! The other order (widen first while an upper point fails, then shift) also
//! terminates, but it widens at `mu = max mu_i`, where the upper points are
//! far from passing, and ends much looser: for the max of ten standard normals
//! it gives `N(18.9, 6.1^2)` (0.95 quantile 28.9) against `N(3.1, 1.0^2)`
//! (4.7) here, the true 0.95 quantile being 2.57; for two, `N(7.0, 2.9^2)`
//! against `N(1.3, 1.0^2)`. Neither reading is closer to the text, so the
//! tighter one is kept.
//!
//! **Deadlines and makespan**, as in the paper: an absolute deadline is missed
//! with probability `sf((by - mu) / sigma)` of its finish's Gaussian. A
//! relative deadline `finish(to) - start(from) <= within` compares `finish(to)`'s
//! Gaussian with `start(from)`'s *mean* only (the paper's `mean + z sigma` of
//! the finish): `sf((within + mean start(from) - mu) / sigma)`. The makespan is
//! the same max over the sinks, its quantile `mu + sigma Phi^-1(1 - risk)`.
//! `p_all_met` is `None`.
//!
//! # What it promises
//!
//! Less than its name. The check covers 12 points of `[mu - 3 sigma,
//! mu + 3 sigma]`, not the line: between the points and outside the interval
//! `G` may fall below the max, and the sums then carry that error forward. No
//! risk budget pays for those gaps (compare [`super::bound`], which charges
//! them), so its "bound" is not guaranteed; ignoring the clamp also lets a
//! duration's Gaussian differ from the clamped duration. The relative deadline
//! ignores the spread of `start(from)` and its correlation with `finish(to)`.
//!
//! **Cost.** `O(jobs + precedences)` Gaussians, each max with up to 1000
//! iterations of 12 cdf products over its inputs; `O(jobs)` memory.
//!
//! Reference: R. Liu, M. Natarajan, M. C. Gombolay, "Human-Robot Team
//! Coordination with Dynamic and Latent Human Task Proficiencies: Scheduling
//! with Learning Curves" (arXiv:2007.01921, 2020), and its journal version
//! "Coordinating Human-Robot Teams with Dynamic and Stochastic Task
//! Proficiencies", ACM THRI 11(1) (2021).

use crate::estimate::Estimate;
pub use crate::evaluators::bound::Gaussian;
use crate::model::Problem;
use crate::normal::{inverse_cdf, log_cdf};
use crate::timing::{Plan, SlotDeadline};

/// The scale of the steps: `alpha = sigma / C`, `beta = sigma_0 / C`.
pub const C: f64 = 10.0;
/// The number of check points in `[mu - 3 sigma, mu + 3 sigma]`.
pub const CHECK_POINTS: usize = 12;
/// Iterations of the line search before the fallback.
pub const MAX_ITERATIONS: usize = 1000;
/// Doublings of the fallback's `mu` step (never reached for finite inputs).
const MAX_DOUBLINGS: u32 = 200;

/// The standard score of check point `k`: `-3 + 6 k / 11`.
pub fn check_score(k: usize) -> f64 {
    -3.0 + 6.0 * k as f64 / (CHECK_POINTS - 1) as f64
}

/// The result of the line search for one max.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperMax {
    /// The Gaussian `G`.
    pub gaussian: Gaussian,
    /// Iterations of the line search (0 when `G` needed none).
    pub iterations: usize,
    /// True when the search hit [`MAX_ITERATIONS`] and used the fallback.
    pub fell_back: bool,
}

/// `ln F_X(y)` for `X ~ N(mean, sd^2)` (a step when `sd = 0`).
fn log_cdf_of(mean: f64, sd: f64, y: f64) -> f64 {
    if sd > 0.0 {
        log_cdf((y - mean) / sd)
    } else if y >= mean {
        0.0
    } else {
        f64::NEG_INFINITY
    }
}

/// `ln prod_i F_Xi(y)` for independent Gaussian inputs.
pub fn log_product(inputs: &[Gaussian], y: f64) -> f64 {
    inputs.iter().map(|x| log_cdf_of(x.mean, x.sd(), y)).sum()
}

/// Which halves of the 12 check points fail for `G = N(mu, sigma^2)`:
/// `(lower half fails, upper half fails)`.
pub fn failing_halves(inputs: &[Gaussian], mu: f64, sigma: f64) -> (bool, bool) {
    let (mut lower, mut upper) = (false, false);
    for k in 0..CHECK_POINTS {
        let z = check_score(k);
        // F_G at the point is Phi(z) by construction.
        if log_cdf(z) > log_product(inputs, mu + sigma * z) {
            if z < 0.0 {
                lower = true;
            } else {
                upper = true;
            }
        }
    }
    (lower, upper)
}

/// The paper's Gaussian for `max_i X_i` of independent Gaussians (see the
/// module documentation for the reading of its line search).
pub fn paper_max(inputs: &[Gaussian]) -> PaperMax {
    assert!(!inputs.is_empty(), "a max of nothing");
    let exact = |gaussian| PaperMax {
        gaussian,
        iterations: 0,
        fell_back: false,
    };
    if inputs.len() == 1 {
        return exact(inputs[0]);
    }
    let mu_0 = inputs
        .iter()
        .map(|x| x.mean)
        .fold(f64::NEG_INFINITY, f64::max);
    let sigma_0 = inputs.iter().map(Gaussian::sd).sum::<f64>() / inputs.len() as f64;
    if sigma_0.is_nan() || sigma_0 <= 0.0 {
        // Constants: the max is the largest, exactly.
        return exact(Gaussian {
            mean: mu_0,
            var: 0.0,
        });
    }
    let beta = sigma_0 / C;
    let (mut mu, mut sigma) = (mu_0, sigma_0);
    for iteration in 0..MAX_ITERATIONS {
        match failing_halves(inputs, mu, sigma) {
            (false, false) => {
                return PaperMax {
                    gaussian: Gaussian {
                        mean: mu,
                        var: sigma * sigma,
                    },
                    iterations: iteration,
                    fell_back: false,
                };
            }
            (true, _) => mu += sigma / C,
            (false, true) => sigma += beta,
        }
    }
    // Fallback: a wide, late Gaussian, shifted right until the points pass.
    let sigma = inputs.iter().map(Gaussian::sd).fold(0.0, f64::max);
    let mut mu = inputs
        .iter()
        .map(|x| x.mean + 3.0 * x.sd())
        .fold(f64::NEG_INFINITY, f64::max);
    let mut step = sigma / C;
    for _ in 0..MAX_DOUBLINGS {
        if failing_halves(inputs, mu, sigma) == (false, false) {
            break;
        }
        mu += step;
        step *= 2.0;
    }
    PaperMax {
        gaussian: Gaussian {
            mean: mu,
            var: sigma * sigma,
        },
        iterations: MAX_ITERATIONS,
        fell_back: true,
    }
}

/// What the paper's pass computes.
#[derive(Clone, Debug, PartialEq)]
pub struct PaperSummary {
    /// The makespan's Gaussian.
    pub makespan: Gaussian,
    /// Each deadline's miss probability as the paper computes it.
    pub p_miss: Vec<f64>,
    /// Total line-search iterations over all maxes.
    pub iterations: usize,
    /// Maxes that needed the fallback.
    pub fallbacks: usize,
}

/// Runs the paper's pass over `plan`.
pub fn run(plan: &Plan) -> PaperSummary {
    let n = plan.len();
    let (means, sds, mins, maxs) = (plan.curve_means(), plan.sds(), plan.mins(), plan.maxs());
    let mut start = Vec::with_capacity(n);
    let mut finish: Vec<Gaussian> = Vec::with_capacity(n);
    let mut inputs: Vec<Gaussian> = Vec::new();
    let (mut iterations, mut fallbacks) = (0, 0);
    let mut max_of = |inputs: &[Gaussian]| {
        let m = paper_max(inputs);
        iterations += m.iterations;
        fallbacks += usize::from(m.fell_back);
        m.gaussian
    };
    for s in 0..n {
        inputs.clear();
        if let Some(p) = plan.agent_previous(s) {
            inputs.push(finish[p]);
        }
        let (preds, waits) = plan.predecessors(s);
        for (&p, &w) in preds.iter().zip(waits) {
            let f = finish[p as usize];
            inputs.push(Gaussian {
                mean: f.mean + w,
                var: f.var,
            });
        }
        let g = if inputs.is_empty() {
            Gaussian::default()
        } else {
            max_of(&inputs)
        };
        start.push(g);
        let (m, sd) = (means[s], sds[s]);
        let duration = if sd > 0.0 && m.is_finite() {
            Gaussian {
                mean: m,
                var: sd * sd,
            }
        } else {
            Gaussian {
                mean: m.clamp(mins[s], maxs[s]),
                var: 0.0,
            }
        };
        finish.push(Gaussian {
            mean: g.mean + duration.mean,
            var: g.var + duration.var,
        });
    }
    let makespan = if n == 0 {
        Gaussian::default()
    } else {
        inputs.clear();
        inputs.extend(plan.sinks().iter().map(|&s| finish[s as usize]));
        max_of(&inputs)
    };
    let p_miss = plan
        .deadlines()
        .iter()
        .map(|d| match *d {
            SlotDeadline::Absolute { slot, by } => finish[slot as usize].survival(by),
            SlotDeadline::Relative { from, to, within } => {
                finish[to as usize].survival(within + start[from as usize].mean)
            }
        })
        .collect();
    PaperSummary {
        makespan,
        p_miss,
        iterations,
        fallbacks,
    }
}

/// Runs the paper's pass and reports it as an [`Estimate`].
pub fn estimate(problem: &Problem, plan: &Plan) -> Estimate {
    let summary = run(plan);
    let g = summary.makespan;
    let quantile = |p: f64| {
        if g.var > 0.0 {
            g.mean + g.sd() * inverse_cdf(p)
        } else {
            g.mean
        }
    };
    Estimate::from_quantiles(
        g.mean,
        g.sd(),
        problem.risk(),
        quantile,
        summary.p_miss,
        None,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::normal::cdf;

    fn g(mean: f64, sd: f64) -> Gaussian {
        Gaussian { mean, var: sd * sd }
    }

    /// The search ended without the fallback, and `F_G <= prod F_Xi` at its 12 points.
    fn check(inputs: &[Gaussian]) -> PaperMax {
        let m = paper_max(inputs);
        assert!(!m.fell_back, "fell back after {} iterations", m.iterations);
        let (mu, sigma) = (m.gaussian.mean, m.gaussian.sd());
        for k in 0..CHECK_POINTS {
            let y = mu + sigma * check_score(k);
            let f_g = cdf((y - mu) / sigma);
            let product = log_product(inputs, y).exp();
            assert!(
                f_g <= product * (1.0 + 1e-12),
                "at y = {y}: F_G = {f_g} > {product}"
            );
        }
        // G is never below the latest input's mean, and never narrower than it started.
        assert!(
            mu >= inputs
                .iter()
                .map(|x| x.mean)
                .fold(f64::NEG_INFINITY, f64::max)
        );
        let sigma_0 = inputs.iter().map(Gaussian::sd).sum::<f64>() / inputs.len() as f64;
        assert!(sigma >= sigma_0);
        m
    }

    #[test]
    fn the_check_points_span_three_sigma_uniformly() {
        assert_eq!(check_score(0), -3.0);
        assert_eq!(check_score(CHECK_POINTS - 1), 3.0);
        let step = 6.0 / 11.0;
        for k in 1..CHECK_POINTS {
            assert!((check_score(k) - check_score(k - 1) - step).abs() < 1e-15);
        }
    }

    #[test]
    fn the_search_terminates_and_holds_for_a_max_of_two() {
        check(&[g(0.0, 1.0), g(0.0, 1.0)]);
        check(&[g(10.0, 3.0), g(11.0, 1.0)]);
        check(&[g(100.0, 20.0), g(130.0, 2.0)]);
        check(&[g(0.0, 1.0), g(0.0, 5.0)]);
        check(&[g(0.0, 100.0), g(1000.0, 0.01)]);
        // A constant input.
        check(&[g(0.0, 1.0), g(0.5, 0.0)]);
    }

    #[test]
    fn the_search_terminates_and_holds_for_a_max_of_ten() {
        let staggered: Vec<Gaussian> = (0..10)
            .map(|i| g(50.0 + 3.0 * i as f64, 2.0 + (i % 4) as f64))
            .collect();
        check(&staggered);
        let equal: Vec<Gaussian> = (0..10).map(|_| g(0.0, 1.0)).collect();
        let m = check(&equal);
        // The figures quoted in the module documentation.
        assert!((m.gaussian.mean - 3.1).abs() < 0.05, "{:?}", m.gaussian);
        assert_eq!(m.gaussian.sd(), 1.0);
        let mut widths: Vec<Gaussian> = (0..9).map(|i| g(i as f64, 0.5)).collect();
        widths.push(g(0.0, 8.0));
        check(&widths);
    }

    #[test]
    fn a_single_input_and_constants_are_exact() {
        let m = paper_max(&[g(5.0, 2.0)]);
        assert_eq!(m.gaussian, g(5.0, 2.0));
        let m = paper_max(&[g(5.0, 0.0), g(7.0, 0.0)]);
        assert_eq!(m.gaussian, g(7.0, 0.0));
    }

    #[test]
    fn a_far_leader_costs_one_step() {
        // The trailing input lowers the product by ~1e-51 relative at every
        // point, which is enough to fail the strict check at z = -3 once: one
        // mu step of sigma / c, and the width stays.
        let m = check(&[g(100.0, 5.0), g(10.0, 5.0)]);
        assert_eq!(m.iterations, 1);
        assert_eq!(m.gaussian, g(100.5, 5.0));
    }

    #[test]
    fn extreme_width_ratios_still_pass() {
        // 99 narrow inputs and one wide one: sigma must grow ~50x in steps of
        // sigma_0 / c (626 iterations).
        let mut inputs: Vec<Gaussian> = (0..99).map(|_| g(0.0, 0.01)).collect();
        inputs.push(g(0.0, 100.0));
        let m = paper_max(&inputs);
        assert!(!m.fell_back, "{m:?}");
        let (mu, sigma) = (m.gaussian.mean, m.gaussian.sd());
        assert_eq!(failing_halves(&inputs, mu, sigma), (false, false), "{m:?}");
        // With 400 narrow ones the width must grow ~200x in steps of a tenth of
        // sigma_0: past the iteration cap, so the fallback answers, and passes.
        let mut inputs: Vec<Gaussian> = (0..400).map(|_| g(0.0, 0.001)).collect();
        inputs.push(g(0.0, 100.0));
        let m = paper_max(&inputs);
        assert!(m.fell_back, "{m:?}");
        let (mu, sigma) = (m.gaussian.mean, m.gaussian.sd());
        assert_eq!(sigma, 100.0);
        assert_eq!(failing_halves(&inputs, mu, sigma), (false, false), "{m:?}");
    }
}
