//! Per-core throughput of the Monte Carlo evaluator on chain-and-fan schedules.
//!
//! Each problem has 3 agents (two learning humans and a robot), 4 tasks, `n` jobs
//! and 4 deadlines. Job `i` depends on job `i - 1` when `i` is even (the chain)
//! and on one earlier job drawn with a fixed-seed ChaCha8 stream (the fan), so
//! the construction is the same on every run. Jobs are dealt to agents round-robin
//! in index order; every precedence points to a lower index, so the schedule is
//! valid. The evaluator runs 10^5 samples inside a one-thread rayon pool.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use proficio::evaluation::evaluate_montecarlo;
use proficio::format::{
    AgentEntry, AgentKind, DeadlineEntry, FORMAT_VERSION, JobEntry, PrecedenceEntry, ProblemFile,
    SkillEntry,
};
use proficio::{JobId, MonteCarlo, Plan, Problem, Schedule};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const SAMPLES: usize = 100_000;

const AGENTS: [(&str, AgentKind); 3] = [
    ("alex", AgentKind::Human),
    ("sam", AgentKind::Human),
    ("sawyer", AgentKind::Robot),
];

/// `(task, c, k, beta, sd)` of the humans; the robot has `k = 0` and `sd = 1`.
const TASKS: [(&str, f64, f64, f64, f64); 4] = [
    ("fetch", 20.0, 10.0, 0.5, 3.0),
    ("build", 80.0, 55.0, 0.6, 12.0),
    ("inspect", 30.0, 20.0, 0.4, 5.0),
    ("pack", 25.0, 15.0, 0.5, 4.0),
];

fn chain_and_fan(n: usize) -> (Problem, Plan) {
    let name = |i: usize| format!("job{i}");
    let mut skills = Vec::new();
    for (a, &(agent, kind)) in AGENTS.iter().enumerate() {
        for &(task, c, k, beta, sd) in &TASKS {
            let robot = kind == AgentKind::Robot;
            skills.push(SkillEntry {
                agent: agent.to_string(),
                task: task.to_string(),
                c: if robot { c * 1.2 } else { c + 5.0 * a as f64 },
                k: if robot { 0.0 } else { k },
                beta,
                sd: if robot { 1.0 } else { sd },
                practice: 0,
                extra: Default::default(),
            });
        }
    }
    let jobs = (0..n)
        .map(|i| JobEntry {
            id: name(i),
            task: TASKS[i % TASKS.len()].0.to_string(),
            min: Some(5.0),
            max: Some(1000.0),
        })
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(2024);
    let mut precedence = Vec::new();
    for i in 1..n {
        if i % 2 == 0 {
            precedence.push(PrecedenceEntry {
                before: name(i - 1),
                after: name(i),
                wait: 0.0,
            });
        }
        let fan = rng.random_range(0..i);
        if fan != i - 1 || i % 2 == 1 {
            precedence.push(PrecedenceEntry {
                before: name(fan),
                after: name(i),
                wait: f64::from(rng.random_range(0..5u32)),
            });
        }
    }
    let absolute = |job: usize, by: f64| DeadlineEntry {
        job: Some(name(job)),
        by: Some(by),
        ..DeadlineEntry::default()
    };
    let relative = |from: usize, to: usize, within: f64| DeadlineEntry {
        from: Some(name(from)),
        to: Some(name(to)),
        within: Some(within),
        ..DeadlineEntry::default()
    };
    let scale = 25.0 * n as f64;
    let deadlines = vec![
        absolute(n - 1, scale),
        absolute(n / 2, scale / 2.0),
        relative(0, n - 1, scale),
        relative(n / 4, n / 2, scale / 3.0),
    ];
    let file = ProblemFile {
        version: FORMAT_VERSION,
        risk: 0.05,
        agents: AGENTS
            .iter()
            .map(|&(id, kind)| AgentEntry {
                id: id.to_string(),
                kind,
            })
            .collect(),
        skills,
        jobs,
        precedence,
        deadlines,
    };
    let problem = Problem::from_file(file).expect("a valid generated problem");
    let mut lists = vec![Vec::new(); AGENTS.len()];
    for i in 0..n {
        lists[i % AGENTS.len()].push(JobId::from_index(i));
    }
    let schedule = Schedule::new(&problem, lists).expect("a valid generated schedule");
    let plan = Plan::new(&problem, &schedule);
    (problem, plan)
}

fn montecarlo(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a one-thread pool");
    let mut group = c.benchmark_group("montecarlo-1-thread");
    group.sample_size(10);
    // 55 iterations of the 100-job case take about 6 s.
    group.measurement_time(Duration::from_secs(10));
    group.throughput(Throughput::Elements(SAMPLES as u64));
    for n in [25, 50, 100] {
        let (problem, plan) = chain_and_fan(n);
        let config = MonteCarlo {
            samples: SAMPLES,
            seed: 1,
        };
        group.bench_with_input(BenchmarkId::new("jobs", n), &plan, |b, plan| {
            b.iter(|| pool.install(|| evaluate_montecarlo(&problem, black_box(plan), config)));
        });
    }
    group.finish();
}

criterion_group!(benches, montecarlo);
criterion_main!(benches);
