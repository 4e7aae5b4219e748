//! Candidate evaluations per second: what the search's inner loop costs
//! (`cargo bench -p proficio --bench search`).

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use proficio::evaluators::bound::BoundConfig;
use proficio::generate::{GeneratorConfig, generate};
use proficio::search::greedy::earliest_deadline_first;
use proficio::search::objective::{Objective, Scorer};
use proficio::search::screen::NominalScreen;
use proficio::{Plan, Problem, Schedule};

fn problem(jobs: usize, agents: usize) -> Problem {
    let config = GeneratorConfig {
        jobs,
        agents,
        ..GeneratorConfig::default()
    };
    Problem::from_file(generate(&config, 11).expect("valid configuration")).expect("valid problem")
}

fn bench_candidate(c: &mut Criterion) {
    let problem = problem(50, 3);
    let schedule = earliest_deadline_first(&problem);
    let lists = schedule.lists().to_vec();
    let mut group = c.benchmark_group("candidate-50x3");
    group.throughput(Throughput::Elements(1));
    group.bench_function("validate+plan", |b| {
        b.iter(|| {
            let s = Schedule::new(&problem, black_box(lists.clone())).expect("valid");
            black_box(Plan::new(&problem, &s))
        })
    });
    // What the search pays for most children: the screen on the lists alone.
    let mut screen = NominalScreen::default();
    group.bench_function("screen", |b| {
        b.iter(|| black_box(screen.nominal(&problem, black_box(&lists))))
    });
    // And for those that pass it: the schedule, and the plan in reused buffers.
    let mut plan = Plan::default();
    group.bench_function("validate+plan rebuilt", |b| {
        b.iter(|| {
            let s = Schedule::new(&problem, black_box(lists.clone())).expect("valid");
            plan.rebuild(&problem, &s);
            black_box(plan.len())
        })
    });
    for (name, refine) in [("score (screening pass)", false), ("score (refined)", true)] {
        let objective = Objective {
            bound: BoundConfig {
                refine,
                ..BoundConfig::default()
            },
            ..Objective::default()
        };
        let mut scorer = Scorer::default();
        group.bench_function(name, |b| {
            b.iter(|| {
                let s = Schedule::new(&problem, black_box(lists.clone())).expect("valid");
                black_box(scorer.score(&problem, &s, &objective))
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench_candidate);
criterion_main!(benches);
