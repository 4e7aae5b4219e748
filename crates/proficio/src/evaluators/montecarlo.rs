//! Seeded Monte Carlo evaluation of the exact model.
//!
//! Each sample draws every duration from its normal, clamps it, and runs the
//! timing pass of [`Plan::propagate`], so correlations through shared
//! predecessors and agents are sampled exactly. Samples are cut into fixed
//! chunks of [`CHUNK`]; chunk `i` uses ChaCha8 stream `i` of the seed, so the
//! result is the same whatever the number of threads that rayon uses.
//!
//! **Resolution.** `n` samples cannot estimate a quantile at a level with
//! fewer than [`RESOLUTION_SAMPLES`] of them above it, nor a probability
//! observed fewer than that many times. Such a quantile is not finite
//! (written `null`), with the reason in [`MakespanSummary::quantile_reason`];
//! such a miss probability is replaced by its one-sided upper confidence limit
//! at [`UPPER_LIMIT_CONFIDENCE`] ([`crate::stats::binomial_upper_limit`]), never
//! by 0, and `p_all_met` by the matching lower limit. [`Resolution`] lists them.
//! A plan without a random duration has one outcome, sampled exactly: none of
//! this applies to it.
//!
//! **Cost.** Time `O(samples x (jobs + precedences + deadlines))`; memory one
//! makespan per sample (8 bytes) plus two arrays of the plan's length per
//! thread.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;

use crate::estimate::{Estimate, MakespanSummary, QuantilePoint, Resolution};
use crate::model::Problem;
use crate::stats::binomial_upper_limit;
use crate::timing::Plan;

/// Samples per chunk (one random stream each).
pub const CHUNK: usize = 4096;

/// Default number of samples.
pub const DEFAULT_SAMPLES: usize = 100_000;

/// A quantile needs at least this many samples above it, and a probability
/// this many observed events, to be estimated (see the module documentation).
pub const RESOLUTION_SAMPLES: u64 = 10;

/// The confidence of the upper limits that replace unresolved miss probabilities.
pub const UPPER_LIMIT_CONFIDENCE: f64 = 0.95;

/// Quantile levels reported besides `1 - risk`.
const REPORTED_LEVELS: [f64; 5] = [0.5, 0.9, 0.95, 0.99, 0.999];

/// Monte Carlo settings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MonteCarlo {
    /// Number of samples (at least 1).
    pub samples: usize,
    /// Seed of the random streams.
    pub seed: u64,
}

impl Default for MonteCarlo {
    fn default() -> Self {
        MonteCarlo {
            samples: DEFAULT_SAMPLES,
            seed: 0,
        }
    }
}

/// Raw output of a Monte Carlo run: every makespan and the deadline misses.
#[derive(Clone, Debug, PartialEq)]
pub struct Samples {
    /// The sampled makespans, in sample order.
    pub makespans: Vec<f64>,
    /// How many samples missed each deadline.
    pub misses: Vec<u64>,
    /// How many samples missed at least one deadline.
    pub any_missed: u64,
}

/// Draws `config.samples` executions of the plan.
pub fn sample(plan: &Plan, config: MonteCarlo) -> Samples {
    let n = plan.len();
    let n_deadlines = plan.deadlines().len();
    let mut makespans = vec![0.0f64; config.samples];
    let per_chunk: Vec<(Vec<u64>, u64)> = makespans
        .par_chunks_mut(CHUNK)
        .enumerate()
        .map(|(chunk, out)| {
            let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
            rng.set_stream(chunk as u64);
            let mut start = vec![0.0f64; n];
            let mut finish = vec![0.0f64; n];
            let mut misses = vec![0u64; n_deadlines];
            let mut any_missed = 0u64;
            let sds = plan.sds();
            for makespan in out.iter_mut() {
                *makespan = plan.propagate(
                    |s| {
                        // A job without noise is exactly deterministic; skipping
                        // the draw also saves time for robots with `sd = 0`.
                        let z: f64 = if sds[s] > 0.0 {
                            rng.sample(StandardNormal)
                        } else {
                            0.0
                        };
                        plan.sampled_duration(s, z)
                    },
                    &mut start,
                    &mut finish,
                );
                let mut missed_one = false;
                for (d, deadline) in plan.deadlines().iter().enumerate() {
                    if deadline.slack(&start, &finish) < 0.0 {
                        misses[d] += 1;
                        missed_one = true;
                    }
                }
                any_missed += u64::from(missed_one);
            }
            (misses, any_missed)
        })
        .collect();
    let mut misses = vec![0u64; n_deadlines];
    let mut any_missed = 0;
    for (chunk_misses, chunk_any) in per_chunk {
        for (total, m) in misses.iter_mut().zip(chunk_misses) {
            *total += m;
        }
        any_missed += chunk_any;
    }
    Samples {
        makespans,
        misses,
        any_missed,
    }
}

/// The empirical `p` quantile of sorted values: the `ceil(p n)`-th smallest.
pub fn empirical_quantile(sorted: &[f64], p: f64) -> f64 {
    let n = sorted.len();
    let rank = (p * n as f64).ceil() as usize;
    sorted[rank.clamp(1, n) - 1]
}

/// The standard error of the empirical `p` quantile of sorted values:
/// `sqrt(p (1 - p) / n) / density`, the density at the quantile estimated by
/// a central difference of the quantile function over `p +- half_width`.
pub fn quantile_standard_error(sorted: &[f64], p: f64, half_width: f64) -> f64 {
    let (lo, hi) = ((p - half_width).max(0.0), (p + half_width).min(1.0));
    let slope =
        (empirical_quantile(sorted, hi) - empirical_quantile(sorted, lo)) / (hi - lo).max(1e-300);
    (p * (1.0 - p) / sorted.len() as f64).sqrt() * slope
}

/// A schedule judged by Monte Carlo, as the experiments compare schedules of
/// different searches: the makespan's `1 - risk` quantile and the probability
/// that every deadline is met (1 without deadlines), from `samples` samples.
pub fn judge(
    problem: &Problem,
    schedule: &crate::Schedule,
    samples: usize,
    seed: u64,
) -> (f64, f64) {
    let plan = Plan::new(problem, schedule);
    let e = estimate_montecarlo(problem, &plan, MonteCarlo { samples, seed });
    (e.makespan.quantile, e.p_all_met.unwrap_or(1.0))
}

/// Estimates by Monte Carlo (see the module documentation).
pub fn estimate_montecarlo(problem: &Problem, plan: &Plan, config: MonteCarlo) -> Estimate {
    let config = MonteCarlo {
        samples: config.samples.max(1),
        ..config
    };
    let Samples {
        mut makespans,
        misses,
        any_missed,
    } = sample(plan, config);
    let n = makespans.len() as f64;
    let mean = makespans.iter().sum::<f64>() / n;
    let variance = if makespans.len() > 1 {
        makespans
            .iter()
            .map(|m| (m - mean) * (m - mean))
            .sum::<f64>()
            / (n - 1.0)
    } else {
        0.0
    };
    makespans.sort_unstable_by(f64::total_cmp);
    let samples = config.samples as u64;
    // Without a random duration every sample is the same exact outcome, and
    // nothing is beyond the samples' resolution.
    let random = (0..plan.len()).any(|s| plan.sds()[s] > 0.0 && plan.mins()[s] < plan.maxs()[s]);
    let resolve = |above_or_seen: Option<String>| above_or_seen.filter(|_| random);
    let mut notes = Vec::new();
    let level = 1.0 - problem.risk();
    let mut makespan = MakespanSummary::new(mean, variance.sqrt(), f64::NAN);
    makespan.mean_se = Some((variance / n).sqrt());
    match resolve(unresolved_quantile(samples, level)) {
        None => {
            makespan.quantile = empirical_quantile(&makespans, level);
            makespan.quantile_se = Some(quantile_standard_error(&makespans, level, 0.01));
        }
        Some(reason) => {
            notes.push(format!("makespan quantile: {reason}"));
            makespan.quantile_reason = Some(reason);
        }
    }
    let quantiles = REPORTED_LEVELS
        .iter()
        .map(|&p| QuantilePoint {
            p,
            makespan: match resolve(unresolved_quantile(samples, p)) {
                None => empirical_quantile(&makespans, p),
                Some(_) => f64::NAN,
            },
        })
        .collect();
    let mut p_miss_upper_limits = Vec::new();
    let p_miss = misses
        .iter()
        .enumerate()
        .map(|(d, &m)| {
            if m >= RESOLUTION_SAMPLES || !random {
                return m as f64 / n;
            }
            let limit = binomial_upper_limit(m, samples, UPPER_LIMIT_CONFIDENCE);
            notes.push(format!(
                "deadline {d}: missed in {m} of {samples} samples, too few to estimate; \
                 p_miss is the {}% upper confidence limit {limit:.3e}",
                100.0 * UPPER_LIMIT_CONFIDENCE
            ));
            p_miss_upper_limits.push(d);
            limit
        })
        .collect();
    let p_all_met = if any_missed >= RESOLUTION_SAMPLES || misses.is_empty() || !random {
        1.0 - any_missed as f64 / n
    } else {
        1.0 - binomial_upper_limit(any_missed, samples, UPPER_LIMIT_CONFIDENCE)
    };
    let resolution = (!notes.is_empty()).then_some(Resolution {
        confidence: UPPER_LIMIT_CONFIDENCE,
        p_miss_upper_limits,
        notes,
    });
    Estimate {
        makespan,
        p_miss,
        p_all_met: Some(p_all_met),
        quantiles,
        samples: Some(config.samples),
        seed: Some(config.seed),
        charge: 0.0,
        dominating_gaussian: None,
        resolution,
    }
}

/// Why `samples` samples cannot estimate the quantile at `level`, if they
/// cannot: fewer than [`RESOLUTION_SAMPLES`] of them lie above it.
pub fn unresolved_quantile(samples: u64, level: f64) -> Option<String> {
    let rank = ((level * samples as f64).ceil() as u64).clamp(1, samples);
    let above = samples - rank;
    if above >= RESOLUTION_SAMPLES {
        return None;
    }
    let needed = (RESOLUTION_SAMPLES as f64 / (1.0 - level)).ceil();
    Some(format!(
        "the {level} quantile has {above} of {samples} samples above it, fewer than \
         {RESOLUTION_SAMPLES}; it needs about {needed:.1e} samples (--samples), or a bound \
         (--method bound)"
    ))
}
