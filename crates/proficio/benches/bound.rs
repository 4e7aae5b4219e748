//! Per-core cost of the Gaussian bound on generated problems with
//! earliest-deadline-first schedules (`cargo bench -p proficio --bench bound`).

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use proficio::evaluators::bound::{BoundConfig, BoundWorkspace};
use proficio::generate::generated_problem;
use proficio::search::greedy::earliest_deadline_first;
use proficio::{Plan, Problem};

fn plan(jobs: usize, agents: usize, seed: u64) -> (Problem, Plan) {
    let problem = generated_problem(jobs, agents, seed);
    let schedule = earliest_deadline_first(&problem);
    let plan = Plan::new(&problem, &schedule);
    (problem, plan)
}

fn bench_bound(c: &mut Criterion) {
    let mut group = c.benchmark_group("bound");
    for (jobs, agents) in [(25, 3), (100, 3), (1000, 10), (10_000, 20)] {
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

criterion_group!(benches, bench_bound);
criterion_main!(benches);
