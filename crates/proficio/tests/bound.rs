//! The Gaussian bound against Monte Carlo and quadrature: a bound must never
//! fall below the truth beyond sampling error, on any small DAG.

use proficio::evaluation::{Estimate, EvaluateOptions, estimate, evaluate};
use proficio::format::{
    AgentEntry, AgentKind, DeadlineEntry, FORMAT_VERSION, JobEntry, PrecedenceEntry, ProblemFile,
    SkillEntry,
};
use proficio::generate::{GeneratorConfig, generate};
use proficio::montecarlo::{MonteCarlo, empirical_quantile, quantile_standard_error, sample};
use proficio::risk::RiskAllocation;
use proficio::search::greedy::earliest_deadline_first;
use proficio::{Method, Plan, Problem};
use proptest::prelude::*;

/// A small problem: `jobs` jobs of one task each, precedences to earlier jobs,
/// an absolute deadline on the last job and a relative one over the whole.
#[derive(Clone, Debug)]
struct Spec {
    agents: usize,
    /// Per job: mean, sd, min, earlier job it waits for (if any), wait.
    jobs: Vec<(f64, f64, f64, Option<usize>, f64)>,
}

fn spec() -> impl Strategy<Value = Spec> {
    (1usize..=3, 2usize..=7).prop_flat_map(|(agents, n)| {
        let job = |i: usize| {
            (
                20.0..120.0f64,
                0.5..25.0f64,
                prop_oneof![Just(0.0), 5.0..60.0f64],
                if i == 0 {
                    Just(None).boxed()
                } else {
                    prop::option::of(0..i).boxed()
                },
                prop_oneof![Just(0.0), 0.0..30.0f64],
            )
        };
        let jobs: Vec<_> = (0..n).map(job).collect();
        (Just(agents), jobs).prop_map(|(agents, jobs)| Spec { agents, jobs })
    })
}

fn build(spec: &Spec) -> Problem {
    let agent = |a: usize| format!("a{a}");
    let task = |j: usize| format!("t{j}");
    let job = |j: usize| format!("j{j}");
    let n = spec.jobs.len();
    let mut skills = Vec::new();
    for a in 0..spec.agents {
        for (j, &(mean, sd, ..)) in spec.jobs.iter().enumerate() {
            skills.push(SkillEntry {
                agent: agent(a),
                task: task(j),
                c: mean * (1.0 + 0.15 * a as f64),
                k: 0.0,
                beta: 0.0,
                sd,
                practice: 0,
                extra: Default::default(),
            });
        }
    }
    let file = ProblemFile {
        version: FORMAT_VERSION,
        risk: 0.05,
        agents: (0..spec.agents)
            .map(|a| AgentEntry {
                id: agent(a),
                kind: AgentKind::Human,
            })
            .collect(),
        skills,
        jobs: spec
            .jobs
            .iter()
            .enumerate()
            .map(|(j, &(_, _, min, ..))| JobEntry {
                id: job(j),
                task: task(j),
                min: Some(min),
                max: None,
            })
            .collect(),
        precedence: spec
            .jobs
            .iter()
            .enumerate()
            .filter_map(|(j, &(.., before, wait))| {
                before.map(|b| PrecedenceEntry {
                    before: job(b),
                    after: job(j),
                    wait,
                })
            })
            .collect(),
        deadlines: vec![
            DeadlineEntry {
                job: Some(job(n - 1)),
                by: Some(spec.jobs.iter().map(|j| j.0).sum::<f64>() * 0.6),
                ..DeadlineEntry::default()
            },
            DeadlineEntry {
                from: Some(job(0)),
                to: Some(job(n - 1)),
                within: Some(spec.jobs.iter().map(|j| j.0).sum::<f64>() * 0.5),
                ..DeadlineEntry::default()
            },
        ],
    };
    Problem::from_file(file).expect("the construction is valid")
}

/// Monte Carlo's 0.95 quantile with its standard error, and its miss rates.
fn reference(plan: &Plan, samples: usize, seed: u64) -> (f64, f64, Vec<f64>) {
    let mut s = sample(plan, MonteCarlo { samples, seed });
    s.makespans.sort_unstable_by(f64::total_cmp);
    let n = samples as f64;
    let p = 0.95;
    let q = empirical_quantile(&s.makespans, p);
    let se = quantile_standard_error(&s.makespans, p, 0.01);
    (q, se, s.misses.iter().map(|&m| m as f64 / n).collect())
}

/// The bound's claims are at least Monte Carlo's less 3 standard errors.
fn check_covers(bound: &Estimate, q: f64, se: f64, mc_miss: &[f64], samples: usize) {
    assert!(
        bound.makespan.quantile >= q - 3.0 * se - 1e-9 * q,
        "bound quantile {} below Monte Carlo {q} (se {se})",
        bound.makespan.quantile
    );
    let n = samples as f64;
    for (d, (&p, &mc)) in bound.p_miss.iter().zip(mc_miss).enumerate() {
        // Binomial standard error, floored at one sample's worth at 0 and 1.
        let se = ((mc * (1.0 - mc)).max(1.0 / n) / n).sqrt();
        assert!(
            p >= mc - 3.0 * se,
            "deadline {d}: bound {p} below Monte Carlo {mc} (se {se})"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 48,
        failure_persistence: None,
        rng_seed: proptest::test_runner::RngSeed::Fixed(20261213),
        ..ProptestConfig::default()
    })]

    #[test]
    fn the_bound_is_never_below_monte_carlo(spec in spec()) {
        let problem = build(&spec);
        let schedule = earliest_deadline_first(&problem);
        let plan = Plan::new(&problem, &schedule);
        let bound = estimate(&problem, &plan, Method::Bound, &EvaluateOptions::default());
        let samples = 20_000;
        let (q, se, mc_miss) = reference(&plan, samples, 7);
        check_covers(&bound, q, se, &mc_miss, samples);
    }
}

#[test]
fn the_bound_is_never_below_quadrature_or_monte_carlo_on_generated_problems() {
    for (jobs, seed) in [(25, 1), (25, 2), (50, 3), (75, 4)] {
        let config = GeneratorConfig {
            jobs,
            ..GeneratorConfig::default()
        };
        let problem = Problem::from_file(generate(&config, seed).unwrap()).unwrap();
        let plan = Plan::new(&problem, &earliest_deadline_first(&problem));
        let options = EvaluateOptions::default();
        let bound = estimate(&problem, &plan, Method::Bound, &options);
        let quadrature = estimate(&problem, &plan, Method::Quadrature, &options);
        // Quadrature is accurate to 0.1% of its quantile, so allow that much.
        assert!(
            bound.makespan.quantile >= quadrature.makespan.quantile * (1.0 - 1e-3),
            "{jobs} jobs: bound {} below quadrature {}",
            bound.makespan.quantile,
            quadrature.makespan.quantile
        );
        let samples = 50_000;
        let (q, se, mc_miss) = reference(&plan, samples, seed);
        check_covers(&bound, q, se, &mc_miss, samples);
    }
}

#[test]
fn optimized_allocation_meets_at_least_as_many_deadlines() {
    for seed in 0..6 {
        let config = GeneratorConfig {
            jobs: 40,
            ..GeneratorConfig::default()
        };
        let mut file = generate(&config, seed).unwrap();
        // Tighten every other deadline so that they differ in slack.
        for (i, d) in file.deadlines.iter_mut().enumerate() {
            if i % 2 == 0 {
                d.by = d.by.map(|b| b * 0.45);
            }
        }
        let problem = Problem::from_file(file).unwrap();
        let plan = Plan::new(&problem, &earliest_deadline_first(&problem));
        let met = |allocation| {
            let options = EvaluateOptions {
                allocation,
                ..EvaluateOptions::default()
            };
            let e = evaluate(&problem, &plan, Method::Bound, &options);
            let shares: f64 = e.deadlines.iter().map(|d| d.risk).sum();
            let charge = e.charge.unwrap_or(0.0);
            let n = e.deadlines.len() as f64;
            // The shares overlap by the common charge, counted once.
            assert!(shares - (n - 1.0) * charge <= 0.05 * (1.0 + 1e-12));
            e.deadlines.iter().filter(|d| d.met).count()
        };
        assert!(met(RiskAllocation::Optimized) >= met(RiskAllocation::Uniform));
    }
}

/// The sample mean and sd of the makespan, with their standard errors (the sd's
/// from the sample's fourth moment: `se(s^2) = sqrt((m4 - s^4) / n)`, and
/// `se(s) = se(s^2) / (2 s)`).
fn moments(plan: &Plan, samples: usize, seed: u64) -> (f64, f64, f64, f64) {
    let s = sample(plan, MonteCarlo { samples, seed });
    let n = samples as f64;
    let mean = s.makespans.iter().sum::<f64>() / n;
    let m2 = s.makespans.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / n;
    let m4 = s.makespans.iter().map(|m| (m - mean).powi(4)).sum::<f64>() / n;
    let sd = m2.sqrt();
    let se_sd = ((m4 - m2 * m2).max(0.0) / n).sqrt() / (2.0 * sd);
    (mean, (m2 / n).sqrt(), sd, se_sd)
}

/// `bound`'s `makespan.mean` and `makespan.sd` are upper bounds of the makespan's
/// own mean and sd (FORMAT.md), the same at every risk, and the mean's bound is
/// within the few per cent that the module documents; the bound's own Gaussian
/// is reported apart, as `dominating_gaussian`.
#[test]
fn the_bounds_moments_bound_the_monte_carlo_moments_at_every_risk() {
    for (jobs, seed) in [(25, 11), (60, 12), (120, 13)] {
        let config = GeneratorConfig {
            jobs,
            ..GeneratorConfig::default()
        };
        let mut file = generate(&config, seed).unwrap();
        let problem = Problem::from_file(file.clone()).unwrap();
        let plan = Plan::new(&problem, &earliest_deadline_first(&problem));
        let samples = 200_000;
        let (mc_mean, se_mean, mc_sd, se_sd) = moments(&plan, samples, seed);
        let mut first_mean = None;
        for risk in [0.05, 1e-3, 1e-6, 1e-12] {
            file.risk = risk;
            let problem = Problem::from_file(file.clone()).unwrap();
            let plan = Plan::new(&problem, &earliest_deadline_first(&problem));
            let bound = estimate(&problem, &plan, Method::Bound, &EvaluateOptions::default());
            let (mean, sd) = (bound.makespan.mean, bound.makespan.sd);
            assert!(
                mean >= mc_mean - 3.0 * se_mean,
                "{jobs} jobs, risk {risk}: mean bound {mean} below Monte Carlo {mc_mean} (se {se_mean})"
            );
            assert!(
                mean <= mc_mean * 1.04,
                "{jobs} jobs, risk {risk}: mean bound {mean} more than 4% above {mc_mean}"
            );
            assert!(
                sd >= mc_sd - 3.0 * se_sd,
                "{jobs} jobs, risk {risk}: sd bound {sd} below Monte Carlo {mc_sd} (se {se_sd})"
            );
            assert_eq!(
                *first_mean.get_or_insert(mean),
                mean,
                "the mean moved with the risk"
            );
            let gaussian = bound
                .dominating_gaussian
                .expect("bound reports its Gaussian");
            assert!(gaussian.mean.is_finite() && gaussian.sd > 0.0);
        }
    }
}
