//! `evaluate` with every method on small generated problems: every number
//! is finite or `null` with a reason, probabilities lie in [0, 1], and the
//! upper bounds (`bound`, `grid-bound`) are never below the Monte Carlo
//! estimate by more than four of its standard errors.

#![no_main]

use libfuzzer_sys::fuzz_target;
use proficio::evaluation::{EvaluateOptions, try_evaluate};
use proficio::{Evaluation, Method, MonteCarlo, Plan};

const METHODS: [Method; 7] = Method::ALL;

/// Monte Carlo samples: enough for a quantile at risk 0.001 to have twenty
/// samples above it, few enough for thousands of executions a minute.
const SAMPLES: usize = 20_000;

/// How many standard errors a bound may fall below the Monte Carlo estimate
/// before it counts as a violation (a false alarm about once in 30,000 checks).
const TOLERANCE_SE: f64 = 4.0;

/// Rounding slack of a probability: the grid's cdf is a product and sum of
/// many cells, so a miss that every sample sees can come out as `1 - 1e-12`.
const ROUNDING: f64 = 1e-9;

fn check_numbers(method: Method, e: &Evaluation) {
    let m = &e.makespan;
    assert!(m.mean.is_finite(), "{method:?}: mean {}", m.mean);
    assert!(m.sd.is_finite() && m.sd >= 0.0, "{method:?}: sd {}", m.sd);
    assert!(
        m.quantile.is_finite() || m.quantile_reason.is_some(),
        "{method:?}: quantile {} without a reason",
        m.quantile
    );
    // A quantile the method cannot give is not finite (written `null`), as
    // `bound` does beyond the level its charge leaves; a number is never
    // negative or NaN-by-accident among finite ones.
    for q in &e.quantiles {
        assert!(
            !q.makespan.is_finite() || q.makespan >= 0.0,
            "{method:?}: quantile at {} is {}",
            q.p,
            q.makespan
        );
        assert!(
            q.makespan != f64::NEG_INFINITY,
            "{method:?}: quantile at {} is -inf",
            q.p
        );
    }
    for d in &e.deadlines {
        assert!(
            (0.0..=1.0).contains(&d.p_miss),
            "{method:?}: p_miss {}",
            d.p_miss
        );
        assert!(
            (0.0..=1.0).contains(&d.risk),
            "{method:?}: share {}",
            d.risk
        );
    }
    if let Some(p) = e.p_all_met {
        assert!((0.0..=1.0).contains(&p), "{method:?}: p_all_met {p}");
    }
}

/// The quantile is compared only where at least this many samples lie above
/// it: with fewer, Monte Carlo's standard error of a tail quantile understates
/// its error (at risk 0.001, 20 samples above, an estimate 4.8 reported
/// standard errors above the 10^6-sample value was seen).
const SAMPLES_ABOVE: f64 = 100.0;

fn check_above_montecarlo(method: Method, e: &Evaluation, mc: &Evaluation) {
    let resolved = mc.risk * SAMPLES as f64 >= SAMPLES_ABOVE;
    if let (true, Some(se)) = (
        resolved && mc.makespan.quantile.is_finite(),
        mc.makespan.quantile_se,
    ) {
        assert!(
            e.makespan.quantile
                >= mc.makespan.quantile - TOLERANCE_SE * se - ROUNDING * mc.makespan.quantile,
            "{method:?}: quantile {} below Monte Carlo {} (se {se})",
            e.makespan.quantile,
            mc.makespan.quantile
        );
    }
    let upper_limits = mc
        .resolution
        .as_ref()
        .map(|r| r.p_miss_upper_limits.clone())
        .unwrap_or_default();
    for (d, m) in e.deadlines.iter().zip(&mc.deadlines) {
        if upper_limits.contains(&d.index) {
            continue;
        }
        // The binomial standard error, with one sample's worth of variance
        // added: an estimate of 0 or 1 has an error of about 1/n, not 0
        // (a true 1 - 1e-7 shows as 1 in 20,000 samples).
        let n = SAMPLES as f64;
        let se = ((m.p_miss * (1.0 - m.p_miss) + 1.0 / n) / n).sqrt();
        assert!(
            d.p_miss >= m.p_miss - TOLERANCE_SE * se - ROUNDING,
            "{method:?}: deadline {} p_miss {} below Monte Carlo {} (se {se})",
            d.index,
            d.p_miss,
            m.p_miss
        );
    }
}

fuzz_target!(|data: &[u8]| {
    let Some((problem, schedule, seed)) = proficio_fuzz::small_problem(data) else {
        return;
    };
    let plan = Plan::new(&problem, &schedule);
    let mut options = EvaluateOptions {
        montecarlo: MonteCarlo {
            samples: SAMPLES,
            seed,
        },
        ..EvaluateOptions::default()
    };
    options.grid.memory_budget = Some(256 << 20);
    let mut results = Vec::new();
    for method in METHODS {
        // A grid method may refuse over its budget; that is an answer, not a failure.
        if let Ok(evaluation) = try_evaluate(&problem, &plan, method, &options) {
            check_numbers(method, &evaluation);
            results.push((method, evaluation));
        }
    }
    let mc = &results
        .iter()
        .find(|(m, _)| *m == Method::MonteCarlo)
        .expect("Monte Carlo never refuses")
        .1;
    for (method, evaluation) in &results {
        if matches!(method, Method::Bound | Method::GridBound) {
            check_above_montecarlo(*method, evaluation, mc);
        }
    }
});
