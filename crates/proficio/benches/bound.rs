//! Per-core cost of the Gaussian bound on generated problems with
//! earliest-deadline-first schedules (`cargo bench -p proficio --bench bound`):
//! one pass as the search runs it, and the whole default evaluation as
//! `proficio evaluate --method bound` computes it (the quantile, every
//! deadline, the moment bounds), with the tighter moment bounds beside.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use proficio::evaluation::{EvaluateOptions, try_evaluate};
use proficio::evaluators::bound::{BoundConfig, BoundWorkspace, Moments};
use proficio::generate::generated_problem;
use proficio::search::greedy::earliest_deadline_first;
use proficio::{Method, Plan, Problem};

const SIZES: [(usize, usize); 4] = [(25, 3), (100, 3), (1000, 10), (10_000, 20)];

fn plan(jobs: usize, agents: usize, seed: u64) -> (Problem, Plan) {
    let problem = generated_problem(jobs, agents, seed);
    let schedule = earliest_deadline_first(&problem);
    let plan = Plan::new(&problem, &schedule);
    (problem, plan)
}

fn bench_bound(c: &mut Criterion) {
    let mut group = c.benchmark_group("bound");
    for (jobs, agents) in SIZES {
        let (problem, plan) = plan(jobs, agents, 7);
        let mut workspace = BoundWorkspace::default();
        let config = BoundConfig::default();
        group.throughput(Throughput::Elements(jobs as u64));
        group.bench_with_input(
            BenchmarkId::new("jobs", format!("{jobs}x{agents}")),
            &plan,
            |b, plan| b.iter(|| black_box(workspace.run(black_box(plan), problem.risk(), &config))),
        );
    }
    group.finish();
}

fn bench_evaluate(c: &mut Criterion) {
    let mut group = c.benchmark_group("evaluate-bound");
    for (jobs, agents) in SIZES {
        let (problem, plan) = plan(jobs, agents, 7);
        group.throughput(Throughput::Elements(jobs as u64));
        for (name, moments) in [("default", Moments::Fast), ("tight", Moments::Tight)] {
            let options = EvaluateOptions {
                bound: BoundConfig {
                    moments,
                    ..BoundConfig::default()
                },
                ..EvaluateOptions::default()
            };
            group.bench_with_input(
                BenchmarkId::new(name, format!("{jobs}x{agents}")),
                &plan,
                |b, plan| {
                    b.iter(|| {
                        black_box(try_evaluate(
                            &problem,
                            black_box(plan),
                            Method::Bound,
                            &options,
                        ))
                    })
                },
            );
        }
    }
    group.finish();
}

criterion_group!(benches, bench_bound, bench_evaluate);
criterion_main!(benches);
