//! The accuracy and time cost of keeping only the largest sensitivities of
//! each canonical form in Clark's evaluator (`BENCHMARKS.md`): generated
//! problems of 25, 100 and 400 jobs on three agents, their earliest-deadline-
//! first schedules, evaluated by Clark's pass with each limit and without one.
//!
//! ```sh
//! cargo run --release -p proficio --example clark_truncation [SEEDS]
//! ```
//!
//! prints, per size and limit, the median and largest relative difference of
//! the makespan's `1 - risk` quantile and of its sd from the untruncated
//! pass, the largest absolute difference of a deadline's miss probability,
//! and the median time of one pass.

use std::time::Instant;

use proficio::evaluators::clark::{self, ClarkSummary};
use proficio::generate::{GeneratorConfig, generate};
use proficio::normal::inverse_cdf;
use proficio::search::greedy::earliest_deadline_first;
use proficio::{Plan, Problem};

fn quantile(summary: &ClarkSummary, risk: f64) -> f64 {
    summary.makespan.mean + summary.makespan.sd() * inverse_cdf(1.0 - risk)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let seeds: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(20);
    println!("jobs\tlimit\tmedian_dq\tmax_dq\tmax_dsd\tmax_dp_miss\tmedian_ms");
    for jobs in [25, 100, 400] {
        let plans: Vec<(Problem, Plan)> = (0..seeds)
            .map(|seed| {
                let config = GeneratorConfig {
                    jobs,
                    agents: 3,
                    ..GeneratorConfig::default()
                };
                let problem = Problem::from_file(generate(&config, seed).expect("in range"))
                    .expect("a generated problem is valid");
                let plan = Plan::new(&problem, &earliest_deadline_first(&problem));
                (problem, plan)
            })
            .collect();
        let exact: Vec<ClarkSummary> = plans
            .iter()
            .map(|(_, plan)| clark::run_truncated(plan, usize::MAX))
            .collect();
        for limit in [8, 16, 32, clark::DEFAULT_SENSITIVITIES, usize::MAX] {
            let (mut dq, mut dsd, mut dp, mut ms) = (Vec::new(), Vec::new(), 0f64, Vec::new());
            for ((problem, plan), exact) in plans.iter().zip(&exact) {
                let started = Instant::now();
                let summary = clark::run_truncated(plan, limit);
                ms.push(started.elapsed().as_secs_f64() * 1e3);
                let (q, q0) = (
                    quantile(&summary, problem.risk()),
                    quantile(exact, problem.risk()),
                );
                dq.push((q - q0).abs() / q0);
                let (sd, sd0) = (summary.makespan.sd(), exact.makespan.sd());
                dsd.push((sd - sd0).abs() / sd0.max(f64::MIN_POSITIVE));
                for (p, p0) in summary.p_miss.iter().zip(&exact.p_miss) {
                    dp = dp.max((p - p0).abs());
                }
            }
            let max_dq = dq.iter().copied().fold(0.0, f64::max);
            let max_dsd = dsd.iter().copied().fold(0.0, f64::max);
            let name = if limit == usize::MAX {
                "all".to_string()
            } else {
                limit.to_string()
            };
            println!(
                "{jobs}\t{name}\t{:.2e}\t{max_dq:.2e}\t{max_dsd:.2e}\t{dp:.2e}\t{:.2}",
                median(dq),
                median(ms)
            );
        }
    }
}
