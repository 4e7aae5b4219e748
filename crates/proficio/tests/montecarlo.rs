//! Statistical tests of the Monte Carlo evaluator against exact distributions.
//!
//! Every seed is fixed and every tolerance is three standard errors of the
//! estimator being checked (computed from the exact distribution, or from the
//! sample where no closed form exists); none is tuned to the seed.

use std::f64::consts::PI;

use crate::common;

use common::{ann_and_bob, compile, max_of_two_normals, weld_glue_chain};
use proficio::evaluation::evaluate_montecarlo;
use proficio::evaluation::{Evaluation, evaluate_mean};
use proficio::montecarlo::{CHUNK, Samples, sample};
use proficio::normal::{cdf, clamped_mean, pdf, sf};
use proficio::{MonteCarlo, Plan, Problem, Schedule};

/// Tolerance in standard errors.
const Z: f64 = 3.0;

/// Standard normal quantiles `Phi^-1(p)` (checked against [`cdf`] below).
const NORMAL_QUANTILES: [(f64, f64); 4] = [
    (0.5, 0.0),
    (0.9, 1.281_551_565_544_600_4),
    (0.95, 1.644_853_626_951_472_2),
    (0.99, 2.326_347_874_040_840_8),
];

fn run(problem: &Problem, plan: &Plan, samples: usize, seed: u64) -> Evaluation {
    evaluate_montecarlo(problem, plan, MonteCarlo { samples, seed })
}

/// Asserts `|got - want| <= Z * se`.
fn assert_within(what: &str, got: f64, want: f64, se: f64) {
    let z = (got - want) / se;
    assert!(
        z.abs() <= Z,
        "{what}: got {got}, exact {want}, se {se}: {z:.2} standard errors off"
    );
}

/// The binomial standard error of a proportion `p` estimated from `n` samples.
fn binomial_se(p: f64, n: usize) -> f64 {
    (p * (1.0 - p) / n as f64).sqrt()
}

fn quantile_at(eval: &Evaluation, p: f64) -> f64 {
    eval.quantiles
        .iter()
        .find(|q| (q.p - p).abs() < 1e-12)
        .unwrap_or_else(|| panic!("no reported quantile at {p}"))
        .makespan
}

#[test]
fn the_normal_quantile_table_is_right() {
    for (p, z) in NORMAL_QUANTILES {
        assert!((cdf(z) - p).abs() < 1e-15, "Phi({z}) = {}, not {p}", cdf(z));
    }
}

// ---------------------------------------------------------------------------
// A chain on one agent: the makespan is exactly a sum of independent normals.
// ---------------------------------------------------------------------------

/// ann welds (learning: 60 + 60 e^{-p/2}, sd 8) and glues (100, sd 5), alternating:
/// w1 g1 w2 g2 w3. Every mean is at least 10 sd above the clamp at 0, so the
/// clamp has probability below 1e-23 and the makespan is Normal(sum of means,
/// sum of variances).
struct Chain {
    problem: Problem,
    plan: Plan,
    mean: f64,
    sd: f64,
    /// Exact miss probabilities of the deadlines, in problem order.
    p_miss: [f64; 3],
}

fn chain() -> Chain {
    let weld = |p: f64| 60.0 + 60.0 * (-0.5 * p).exp();
    let (w1, g1, w2, g2, w3) = (weld(0.0), 100.0, weld(1.0), 100.0, weld(2.0));
    let (v_weld, v_glue) = (64.0f64, 25.0f64);
    let mean = w1 + g1 + w2 + g2 + w3;
    let sd = (3.0 * v_weld + 2.0 * v_glue).sqrt();
    // Deadline 0: finish(w3) = makespan, by mean + 1 sd: missed with probability sf(1).
    let by_last = mean + sd;
    // Deadline 1: finish(g2) - start(g1) = d(g1) + d(w2) + d(g2) (no waiting in a chain),
    // within its mean + 0.5 sd: missed with probability sf(0.5).
    let window_sd = (2.0 * v_glue + v_weld).sqrt();
    let within = g1 + w2 + g2 + 0.5 * window_sd;
    // Deadline 2: finish(w2) = d(w1) + d(g1) + d(w2), by its mean - 1 sd: sf(-1).
    let by_w2 = (w1 + g1 + w2) - (2.0 * v_weld + v_glue).sqrt();
    let (problem, plan) = weld_glue_chain(
        r#""risk": 0.3,"#,
        r#", "min": 0"#,
        &format!(
            r#"{{"job": "w3", "by": {by_last}}},
               {{"from": "g1", "to": "g2", "within": {within}}},
               {{"job": "w2", "by": {by_w2}}}"#
        ),
    );
    Chain {
        problem,
        plan,
        mean,
        sd,
        p_miss: [sf(1.0), sf(0.5), sf(-1.0)],
    }
}

const CHAIN_SAMPLES: usize = 200_000;

#[test]
fn a_chain_has_the_mean_and_sd_of_a_sum_of_normals() {
    let c = chain();
    let n = CHAIN_SAMPLES;
    let eval = run(&c.problem, &c.plan, n, 1);
    // Sanity of the set-up: the deterministic makespan is the sum of the means.
    assert!((c.plan.expected_timing().makespan - c.mean).abs() < 1e-9);
    assert_within(
        "makespan mean",
        eval.makespan.mean,
        c.mean,
        c.sd / (n as f64).sqrt(),
    );
    // The sample sd of n normals has standard error sigma / sqrt(2 (n - 1)).
    assert_within(
        "makespan sd",
        eval.makespan.sd,
        c.sd,
        c.sd / (2.0 * (n as f64 - 1.0)).sqrt(),
    );
}

#[test]
fn a_chain_has_the_quantiles_of_a_normal() {
    let c = chain();
    let n = CHAIN_SAMPLES;
    let eval = run(&c.problem, &c.plan, n, 2);
    for (p, z) in NORMAL_QUANTILES {
        let exact = c.mean + c.sd * z;
        // Asymptotic se of the empirical p-quantile: sqrt(p (1 - p) / n) / f(q),
        // with f(q) = phi(z) / sigma the density of the makespan at the quantile.
        let se = (p * (1.0 - p) / n as f64).sqrt() * c.sd / pdf(z);
        assert_within(&format!("{p} quantile"), quantile_at(&eval, p), exact, se);
    }
    // The headline quantile is the 1 - risk = 0.7 one: z(0.7) = 0.524400512708041.
    let z70 = 0.524_400_512_708_041;
    assert!((cdf(z70) - 0.7).abs() < 1e-15);
    let se = (0.7 * 0.3 / n as f64).sqrt() * c.sd / pdf(z70);
    assert_within(
        "1 - risk quantile",
        eval.makespan.quantile,
        c.mean + c.sd * z70,
        se,
    );
}

#[test]
fn a_chain_misses_deadlines_with_the_normal_tail_probability() {
    let c = chain();
    let n = CHAIN_SAMPLES;
    let eval = run(&c.problem, &c.plan, n, 3);
    assert_eq!(eval.deadlines.len(), 3);
    for (d, &exact) in eval.deadlines.iter().zip(&c.p_miss) {
        assert_within(
            &format!("p_miss of deadline {}", d.index),
            d.p_miss,
            exact,
            binomial_se(exact, n),
        );
        // Three deadlines share risk 0.3 equally.
        assert!((d.risk - 0.1).abs() < 1e-15);
        assert_eq!(d.met, d.p_miss <= d.risk);
    }
    // Deadline 2 (finish(w2) late) is missed in about 84% of samples: not robust.
    assert!(!eval.robust);
    // Missing deadline 2 (w2 late) and meeting deadline 0 are not exclusive, so only
    // Boole's bounds hold for the joint probability.
    let p_all = eval.p_all_met.unwrap();
    let max_miss = eval.deadlines.iter().map(|d| d.p_miss).fold(0.0, f64::max);
    let sum_miss: f64 = eval.deadlines.iter().map(|d| d.p_miss).sum();
    assert!(p_all <= 1.0 - max_miss + 1e-15);
    assert!(p_all >= 1.0 - sum_miss - 1e-15);
}

// ---------------------------------------------------------------------------
// Two parallel jobs: the makespan is the maximum of two independent normals.
// ---------------------------------------------------------------------------

/// ann does job a1 (mean `ma`, sd `sa`), bob does job b1 (mean `mb`, sd `sb`), both
/// with an absolute deadline `by`; the makespan is max(a, b).
fn parallel(ma: f64, sa: f64, mb: f64, sb: f64, by: f64) -> (Problem, Plan) {
    ann_and_bob(
        "human",
        (ma, sa),
        (mb, sb),
        &format!(r#", "deadlines": [{{"job": "a1", "by": {by}}}, {{"job": "b1", "by": {by}}}]"#),
    )
}

#[test]
fn two_iid_parallel_jobs_have_the_mean_of_a_maximum() {
    let (mu, sigma) = (100.0, 10.0);
    let n = CHAIN_SAMPLES;
    let (problem, plan) = parallel(mu, sigma, mu, sigma, mu + sigma);
    let eval = run(&problem, &plan, n, 4);
    // E[max] = mu + sigma / sqrt(pi) and Var[max] = sigma^2 (1 - 1/pi) for two iid normals.
    let exact = mu + sigma / PI.sqrt();
    let se = sigma * (1.0 - 1.0 / PI).sqrt() / (n as f64).sqrt();
    assert_within("E[max]", eval.makespan.mean, exact, se);
    // Both deadlines are met iff max(a, b) <= mu + sigma: P = Phi(1)^2, the cdf of
    // the makespan at that point (the product of the two normal cdfs).
    let p_all = cdf(1.0) * cdf(1.0);
    assert_within(
        "P(makespan <= mu + sigma)",
        eval.p_all_met.unwrap(),
        p_all,
        binomial_se(p_all, n),
    );
    for d in &eval.deadlines {
        assert_within(
            &format!("p_miss of deadline {}", d.index),
            d.p_miss,
            sf(1.0),
            binomial_se(sf(1.0), n),
        );
    }
}

#[test]
fn two_different_parallel_jobs_have_the_exact_moments_of_a_maximum() {
    // For independent normals the first two moments of the max are exact (Clark 1961):
    // theta = sqrt(s1^2 + s2^2), alpha = (m1 - m2) / theta,
    // E[M]   = m1 Phi(alpha) + m2 Phi(-alpha) + theta phi(alpha),
    // E[M^2] = (m1^2 + s1^2) Phi(alpha) + (m2^2 + s2^2) Phi(-alpha) + (m1 + m2) theta phi(alpha).
    let (m1, s1, m2, s2) = (100.0, 10.0, 90.0, 20.0);
    let by = 115.0;
    let n = CHAIN_SAMPLES;
    let (problem, plan) = parallel(m1, s1, m2, s2, by);
    let eval = run(&problem, &plan, n, 5);
    let (mean, sd) = max_of_two_normals(m1, s1, m2, s2);
    assert_within("E[max]", eval.makespan.mean, mean, sd / (n as f64).sqrt());
    let p_all = cdf((by - m1) / s1) * cdf((by - m2) / s2);
    assert_within(
        "P(makespan <= 115)",
        eval.p_all_met.unwrap(),
        p_all,
        binomial_se(p_all, n),
    );
}

// ---------------------------------------------------------------------------
// Clamping: the sampled durations are clamped normals.
// ---------------------------------------------------------------------------

fn single_job(mean: f64, sd: f64, min: f64, max: Option<f64>) -> (Problem, Plan) {
    let max = max.map_or(String::new(), |m| format!(r#", "max": {m}"#));
    let problem_json = format!(
        r#"{{
          "version": 1,
          "agents": [{{"id": "ann", "kind": "human"}}],
          "skills": [{{"agent": "ann", "task": "paint", "c": {mean}, "k": 0, "beta": 0, "sd": {sd}}}],
          "jobs": [{{"id": "p", "task": "paint", "min": {min}{max}}}]
        }}"#
    );
    compile(&problem_json, r#"{"version": 1, "agents": {"ann": ["p"]}}"#)
}

/// Checks the clamped masses and the mean of one clamped job's sampled durations.
fn check_clamped(mean: f64, sd: f64, min: f64, max: Option<f64>, seed: u64) {
    let n = CHAIN_SAMPLES;
    let (problem, plan) = single_job(mean, sd, min, max);
    let Samples { makespans, .. } = sample(&plan, MonteCarlo { samples: n, seed });
    let hi = max.unwrap_or(f64::INFINITY);
    assert!(makespans.iter().all(|&m| (min..=hi).contains(&m)));
    // A draw at or below min is reported as exactly min: P = Phi((min - mean) / sd).
    let at_min = makespans.iter().filter(|&&m| m == min).count() as f64 / n as f64;
    let p_min = cdf((min - mean) / sd);
    assert_within("P(at min)", at_min, p_min, binomial_se(p_min, n));
    if let Some(max) = max {
        let at_max = makespans.iter().filter(|&&m| m == max).count() as f64 / n as f64;
        let p_max = sf((max - mean) / sd);
        assert_within("P(at max)", at_max, p_max, binomial_se(p_max, n));
    }
    // The mean is the clamped-normal mean that the deterministic evaluators use;
    // its se uses the sample sd (no simpler closed form is needed).
    let exact = clamped_mean(mean, sd, min, hi);
    assert!((plan.expected_timing().makespan - exact).abs() < 1e-12);
    let eval = run(&problem, &plan, n, seed);
    assert_within(
        "clamped mean",
        eval.makespan.mean,
        exact,
        eval.makespan.sd / (n as f64).sqrt(),
    );
}

#[test]
fn durations_are_clamped_normals_on_both_sides() {
    // mean 100, sd 50 in [80, 150]: 34.5% at min, 15.9% at max.
    check_clamped(100.0, 50.0, 80.0, Some(150.0), 6);
}

#[test]
fn durations_are_clamped_at_zero_by_default() {
    // mean 10, sd 10, min 0: 15.9% of the draws would be negative.
    check_clamped(10.0, 10.0, 0.0, None, 7);
}

// ---------------------------------------------------------------------------
// Determinism.
// ---------------------------------------------------------------------------

const LEGO: &str = include_str!("../../../examples/lego-cell.json");
const LEGO_SCHEDULE: &str = include_str!("../../../examples/lego-cell.schedule.json");

fn lego() -> (Problem, Plan) {
    compile(LEGO, LEGO_SCHEDULE)
}

/// Not a multiple of [`CHUNK`], so that the last chunk is a short one.
const ODD_SAMPLES: usize = 3 * CHUNK + 123;

fn in_pool<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn the_same_seed_gives_the_same_evaluation() {
    let (problem, plan) = lego();
    let a = run(&problem, &plan, ODD_SAMPLES, 42);
    let b = run(&problem, &plan, ODD_SAMPLES, 42);
    assert_eq!(a, b);
    assert_eq!(a.seed, Some(42));
    assert_eq!(a.samples, Some(ODD_SAMPLES));
}

#[test]
fn different_seeds_give_different_samples() {
    let (problem, plan) = lego();
    let a = run(&problem, &plan, ODD_SAMPLES, 1);
    let b = run(&problem, &plan, ODD_SAMPLES, 2);
    assert_ne!(a.makespan.mean, b.makespan.mean);
    let sa = sample(
        &plan,
        MonteCarlo {
            samples: 1000,
            seed: 1,
        },
    );
    let sb = sample(
        &plan,
        MonteCarlo {
            samples: 1000,
            seed: 2,
        },
    );
    let equal = sa
        .makespans
        .iter()
        .zip(&sb.makespans)
        .filter(|(x, y)| x == y)
        .count();
    assert_eq!(equal, 0, "two seeds share {equal} of 1000 makespans");
}

#[test]
fn the_result_does_not_depend_on_the_number_of_threads() {
    let (problem, plan) = lego();
    let config = MonteCarlo {
        samples: ODD_SAMPLES,
        seed: 7,
    };
    let one = in_pool(1, || evaluate_montecarlo(&problem, &plan, config));
    let two = in_pool(2, || evaluate_montecarlo(&problem, &plan, config));
    let five = in_pool(5, || evaluate_montecarlo(&problem, &plan, config));
    assert_eq!(one, two);
    assert_eq!(one, five);
    // The raw samples, in sample order, too.
    let raw_one = in_pool(1, || sample(&plan, config));
    let raw_two = in_pool(2, || sample(&plan, config));
    assert_eq!(raw_one, raw_two);
}

#[test]
fn fewer_samples_are_a_prefix_of_more() {
    // Chunk i always uses stream i of the seed, so the first m samples of any run
    // with the same seed are the same.
    let (_, plan) = lego();
    let short = sample(
        &plan,
        MonteCarlo {
            samples: CHUNK + 10,
            seed: 3,
        },
    );
    let long = sample(
        &plan,
        MonteCarlo {
            samples: ODD_SAMPLES,
            seed: 3,
        },
    );
    assert_eq!(short.makespans[..], long.makespans[..CHUNK + 10]);
}

// ---------------------------------------------------------------------------
// The bundled example.
// ---------------------------------------------------------------------------

#[test]
fn the_lego_quantile_is_stable_across_seeds() {
    let (problem, plan) = lego();
    let q: Vec<f64> = (1..=5)
        .map(|seed| quantile_at(&run(&problem, &plan, 100_000, seed), 0.95))
        .collect();
    let (lo, hi) = q.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &x| {
        (lo.min(x), hi.max(x))
    });
    assert!(
        hi / lo - 1.0 < 0.005,
        "0.95 quantiles over seeds 1..=5: {q:?}"
    );
}

#[test]
fn the_lego_deadline_outcomes_are_consistent() {
    let (problem, plan) = lego();
    let eval = run(&problem, &plan, 100_000, 1);
    let p_all = eval.p_all_met.expect("montecarlo reports p_all_met");
    assert!((0.0..=1.0).contains(&p_all), "p_all_met = {p_all}");
    assert_eq!(eval.deadlines.len(), problem.deadlines().len());
    let share = problem.risk() / problem.deadlines().len() as f64;
    for (i, d) in eval.deadlines.iter().enumerate() {
        assert_eq!(d.index, i);
        assert!((0.0..=1.0).contains(&d.p_miss));
        assert!((d.risk - share).abs() < 1e-15);
        assert_eq!(d.met, d.p_miss <= d.risk);
        // Meeting every deadline implies meeting this one.
        assert!(p_all <= 1.0 - d.p_miss + 1e-12);
    }
    assert_eq!(eval.robust, eval.deadlines.iter().all(|d| d.met));
    let sum_miss: f64 = eval.deadlines.iter().map(|d| d.p_miss).sum();
    assert!(p_all >= 1.0 - sum_miss - 1e-12, "Boole's inequality");
}

#[test]
fn the_lego_mean_makespan_is_at_least_the_expected_duration_makespan() {
    // The makespan is a max of sums of durations, a convex function of them, so by
    // Jensen E[makespan] >= makespan(E[durations]); with two humans in parallel the
    // gap is far larger than the standard error of the estimate.
    let (problem, plan) = lego();
    let deterministic = evaluate_mean(&problem, &plan).makespan.mean;
    assert_eq!(deterministic, plan.expected_timing().makespan);
    let n = 100_000;
    let eval = run(&problem, &plan, n, 1);
    let se = eval.makespan.sd / (n as f64).sqrt();
    assert!(
        eval.makespan.mean - deterministic > Z * se,
        "E[makespan] = {} (se {se}), makespan of expected durations = {deterministic}",
        eval.makespan.mean
    );
}

#[test]
fn no_sample_is_shorter_than_the_all_minimum_makespan() {
    // The makespan is nondecreasing in every duration, and every sampled duration is
    // at least its job's `min`.
    let (_, plan) = lego();
    let floor = plan.timing_for(plan.mins()).makespan;
    let raw = sample(
        &plan,
        MonteCarlo {
            samples: 100_000,
            seed: 1,
        },
    );
    let shortest = raw.makespans.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(shortest >= floor, "sample {shortest} below floor {floor}");
}

// ---------------------------------------------------------------------------
// Resolution: what a number of samples cannot estimate.
// ---------------------------------------------------------------------------

/// One job `N(100, 10^2)` at risk 1e-9, with a deadline 10 sd out (missed with
/// probability 7.6e-24) and one at the mean (missed half the time).
fn far_tail() -> (Problem, Plan) {
    compile(
        r#"{
          "version": 1,
          "risk": 1e-9,
          "agents": [{"id": "ann", "kind": "human"}],
          "skills": [{"agent": "ann", "task": "weld", "c": 100, "k": 0, "beta": 0, "sd": 10}],
          "jobs": [{"id": "w", "task": "weld"}],
          "deadlines": [{"job": "w", "by": 200}, {"job": "w", "by": 100}]
        }"#,
        r#"{"version": 1, "agents": {"ann": ["w"]}}"#,
    )
}

#[test]
fn a_quantile_beyond_the_samples_resolution_is_null_with_the_reason() {
    let (problem, plan) = far_tail();
    let samples = 5000;
    let eval = run(&problem, &plan, samples, 1);
    // The 1 - 1e-9 quantile has no sample above it.
    assert!(eval.makespan.quantile.is_nan(), "{:?}", eval.makespan);
    assert!(eval.makespan.quantile_se.is_none());
    let reason = eval.makespan.quantile_reason.as_deref().expect("a reason");
    assert!(reason.contains("0 of 5000 samples above it"), "{reason}");
    let json = serde_json::to_value(&eval).unwrap();
    assert!(json["makespan"]["quantile"].is_null(), "{json:#}");
    // 0.999 has 5 samples above it (unresolved), 0.99 has 50 (resolved).
    assert!(quantile_at(&eval, 0.999).is_nan());
    assert!((quantile_at(&eval, 0.99) - (100.0 + 10.0 * 2.326_347_874_040_840_8)).abs() < 3.0);
    // The mean is resolved whatever the level: within 3 standard errors of 100.
    let se = eval
        .makespan
        .mean_se
        .expect("Monte Carlo gives the mean's error");
    assert_within("mean", eval.makespan.mean, 100.0, se);
}

#[test]
fn a_miss_probability_below_the_resolution_is_its_upper_confidence_limit() {
    let (problem, plan) = far_tail();
    let samples = 5000;
    let eval = run(&problem, &plan, samples, 2);
    // Never missed: not 0, but the 95% limit 1 - 0.05^(1/n) (about 3 / n), which
    // is above the deadline's share of the risk, so it is not shown to be met.
    let limit = 1.0 - 0.05f64.powf(1.0 / samples as f64);
    assert!(
        (eval.deadlines[0].p_miss - limit).abs() < 1e-15,
        "{:?}",
        eval.deadlines[0]
    );
    assert!(!eval.deadlines[0].met);
    // Missed about half the time: the plain estimate, within its binomial error.
    assert_within(
        "p_miss at the mean",
        eval.deadlines[1].p_miss,
        0.5,
        binomial_se(0.5, samples),
    );
    let resolution = eval
        .resolution
        .as_ref()
        .expect("the resolution is reported");
    assert_eq!(resolution.confidence, 0.95);
    assert_eq!(resolution.p_miss_upper_limits, vec![0]);
    assert_eq!(resolution.notes.len(), 2, "{:?}", resolution.notes);
    // With enough misses everything is an estimate and nothing is noted.
    let c = chain();
    assert!(run(&c.problem, &c.plan, 20_000, 3).resolution.is_none());
}

/// `judge` is the estimate's quantile and probability that every deadline is
/// met, the same samples: a deadline the schedule cannot meet is met with
/// probability 0, and one it meets easily with probability 1.
#[test]
fn judging_a_schedule_reads_the_estimate() {
    let mut file: proficio::format::ProblemFile =
        proficio::parse::from_text(include_str!("../../../examples/lego-cell.json")).unwrap();
    let schedule_file: proficio::format::ScheduleFile =
        proficio::parse::from_text(include_str!("../../../examples/lego-cell.schedule.json"))
            .unwrap();
    let problem = Problem::from_file(file.clone()).unwrap();
    let schedule = Schedule::from_file(&problem, &schedule_file).unwrap();
    let plan = Plan::new(&problem, &schedule);
    let e = proficio::montecarlo::estimate_montecarlo(
        &problem,
        &plan,
        MonteCarlo {
            samples: 4_000,
            seed: 3,
        },
    );
    let (q, p) = proficio::montecarlo::judge(&problem, &schedule, 4_000, 3);
    assert_eq!(q, e.makespan.quantile);
    assert_eq!(Some(p), e.p_all_met.or(Some(1.0)));
    // Every deadline far beyond the makespan: met in every sample, so the
    // probability is the confidence limit 2,000 samples resolve (above
    // 1 - 3/n, the rule of three), not below.
    for d in &mut file.deadlines {
        d.by = Some(1e6);
    }
    let easy = Problem::from_file(file.clone()).unwrap();
    let schedule = Schedule::from_file(&easy, &schedule_file).unwrap();
    let met = proficio::montecarlo::judge(&easy, &schedule, 2_000, 1).1;
    assert!((1.0 - 3.0 / 2_000.0..=1.0).contains(&met), "{met}");
    // A deadline before any job can finish: never met.
    file.deadlines[0].by = Some(1.0);
    let impossible = Problem::from_file(file).unwrap();
    let schedule = Schedule::from_file(&impossible, &schedule_file).unwrap();
    assert_eq!(
        proficio::montecarlo::judge(&impossible, &schedule, 2_000, 1).1,
        0.0
    );
}
