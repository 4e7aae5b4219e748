//! What an evaluator computes of a plan, before the risk is split over the
//! deadlines: the one type that every evaluator returns and that
//! [`crate::evaluation`] turns into the output format.
//!
//! It sits below both the evaluators (which fill it) and the dispatcher
//! (which reads it), so that neither depends on the other's module.

use serde::Serialize;

/// Levels at which the analytical and numerical methods report quantiles.
pub const REPORTED_LEVELS: [f64; 4] = [0.5, 0.9, 0.95, 0.99];

/// What an evaluator computes, before the risk is split over the deadlines.
#[derive(Clone, Debug, PartialEq)]
pub struct Estimate {
    /// The makespan distribution; `quantile` is at level `1 - risk`.
    pub makespan: MakespanSummary,
    /// Each deadline's miss probability (or its upper bound), in problem order.
    pub p_miss: Vec<f64>,
    /// The probability that every deadline is met (or its lower bound), if known.
    pub p_all_met: Option<f64>,
    /// Makespan quantiles at a few levels, if computed.
    pub quantiles: Vec<QuantilePoint>,
    /// Samples used, for sampling methods.
    pub samples: Option<usize>,
    /// Seed used, for sampling methods.
    pub seed: Option<u64>,
    /// A probability common to every deadline's `p_miss` (the bound's charge:
    /// one union of events that Boole's inequality needs to count only once).
    /// 0 for methods without one.
    pub charge: f64,
    /// For `bound`: the Gaussian that dominates the makespan on its central
    /// range (the method's own parameter, not the makespan's moments).
    pub dominating_gaussian: Option<GaussianSummary>,
    /// For sampling methods: what the samples cannot resolve, and why.
    pub resolution: Option<Resolution>,
}

impl Estimate {
    /// The estimate of a method that computes a makespan quantile function
    /// and per-deadline miss probabilities (no sampling, no common charge).
    pub fn from_quantiles(
        mean: f64,
        sd: f64,
        risk: f64,
        quantile: impl Fn(f64) -> f64,
        p_miss: Vec<f64>,
        p_all_met: Option<f64>,
    ) -> Estimate {
        Estimate {
            makespan: MakespanSummary::new(mean, sd, quantile(1.0 - risk)),
            p_miss,
            p_all_met,
            quantiles: REPORTED_LEVELS
                .iter()
                .map(|&p| QuantilePoint {
                    p,
                    makespan: quantile(p),
                })
                .collect(),
            samples: None,
            seed: None,
            charge: 0.0,
            dominating_gaussian: None,
            resolution: None,
        }
    }
}

/// Summary of the makespan distribution. What each number is (exact, an
/// estimate, an upper or a lower bound) depends on the method; `FORMAT.md`
/// has the table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct MakespanSummary {
    /// The makespan's expected value, or a bound of it.
    pub mean: f64,
    /// The makespan's standard deviation, or a bound of it.
    pub sd: f64,
    /// The `1 - risk` quantile (not finite, written `null`, where the method
    /// cannot give it).
    pub quantile: f64,
    /// For `montecarlo`: the standard error of `mean`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean_se: Option<f64>,
    /// For `montecarlo`: the standard error of `quantile`, where it is resolved.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub quantile_se: Option<f64>,
    /// Why `quantile` is `null`, where a method says.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub quantile_reason: Option<String>,
}

impl MakespanSummary {
    /// A summary with no standard errors and no reason.
    pub fn new(mean: f64, sd: f64, quantile: f64) -> MakespanSummary {
        MakespanSummary {
            mean,
            sd,
            quantile,
            mean_se: None,
            quantile_se: None,
            quantile_reason: None,
        }
    }
}

/// A Gaussian by its mean and standard deviation.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct GaussianSummary {
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub sd: f64,
}

/// One point of the makespan's quantile function.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct QuantilePoint {
    /// Probability level.
    pub p: f64,
    /// Makespan at that level (not finite, written `null`, where the method
    /// cannot give it).
    pub makespan: f64,
}

/// What a sampling method's samples can resolve.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Resolution {
    /// The confidence of the upper limits that replace miss probabilities of
    /// which too few samples were seen (for example 0.95).
    pub confidence: f64,
    /// The deadlines (by position) whose `p_miss` is such an upper limit, not
    /// an estimate: fewer misses were sampled than an estimate needs.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub p_miss_upper_limits: Vec<usize>,
    /// Human-readable notes, one per quantity that the samples cannot resolve.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub notes: Vec<String>,
}
