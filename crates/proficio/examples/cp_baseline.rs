//! Measures the CP engine (`search::cp`) against the MILP baseline
//! (`search::exact::milp`) and its large-neighbourhood repair, printing
//! markdown tables.
//!
//! ```text
//! cargo run --release -p proficio --example cp_baseline            # everything
//! cargo run --release -p proficio --example cp_baseline -- exact   # CP against MILP only
//! cargo run --release -p proficio --example cp_baseline -- lns     # warm start and repair only
//! ```

use std::time::{Duration, Instant};

use proficio::benchmarks::hri_benchmark;
use proficio::generate::{GeneratorConfig, generate};
use proficio::model::Problem;
use proficio::schedule::Schedule;
use proficio::search::cp::{self, CpConfig};
use proficio::search::exact;
use proficio::search::greedy::earliest_deadline_first;
use proficio::timing::Plan;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const SIZES: [usize; 6] = [9, 12, 16, 20, 30, 44];
const SEEDS: u64 = 5;

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    Some(v[v.len() / 2])
}

fn seconds(v: Option<f64>) -> String {
    v.map_or("-".into(), |s| format!("{s:.2} s"))
}

struct Run {
    proven: bool,
    seconds: f64,
    makespan: Option<f64>,
}

fn cp_run(problem: &Problem, limit: Duration) -> Run {
    let config = CpConfig {
        time_limit: limit,
        ..CpConfig::default()
    };
    let began = Instant::now();
    let outcome = cp::solve(problem, &config).expect("the CP engine answers");
    Run {
        proven: outcome.is_optimal(),
        seconds: began.elapsed().as_secs_f64(),
        makespan: outcome.solution().map(|s| s.makespan),
    }
}

fn milp_run(problem: &Problem, limit: Duration) -> Run {
    let began = Instant::now();
    let outcome = exact::milp(problem, limit).expect("the MILP answers");
    Run {
        proven: outcome.is_optimal(),
        seconds: began.elapsed().as_secs_f64(),
        makespan: outcome.solution().map(|s| s.makespan),
    }
}

fn exact_table() {
    println!("### CP (pumpkin) against the MILP (microlp) on hri_benchmark, seeds 0-4\n");
    println!(
        "| tasks | limit | CP proven | CP median time to prove | MILP proven | MILP median time to prove | CP makespan vs MILP (better / equal / worse) | mean gap |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    for tasks in SIZES {
        for limit in [1u64, 10] {
            let limit = Duration::from_secs(limit);
            let (mut cp_proven, mut milp_proven) = (0, 0);
            let (mut cp_times, mut milp_times) = (Vec::new(), Vec::new());
            let (mut better, mut equal, mut worse) = (0, 0, 0);
            let mut gaps = Vec::new();
            let mut disagreements = Vec::new();
            for seed in 0..SEEDS {
                let problem = Problem::from_file(hri_benchmark(tasks, seed)).expect("valid");
                let c = cp_run(&problem, limit);
                let m = milp_run(&problem, limit);
                if c.proven {
                    cp_proven += 1;
                    cp_times.push(c.seconds);
                }
                if m.proven {
                    milp_proven += 1;
                    milp_times.push(m.seconds);
                }
                if let (Some(a), Some(b)) = (c.makespan, m.makespan) {
                    if a < b - 1e-9 {
                        better += 1;
                    } else if a > b + 1e-9 {
                        worse += 1;
                    } else {
                        equal += 1;
                    }
                    gaps.push(100.0 * (a - b) / b);
                    if c.proven && m.proven && (a - b).abs() > 1e-9 {
                        disagreements.push(format!("seed {seed}: CP {a}, MILP {b}"));
                    }
                }
            }
            let gap = if gaps.is_empty() {
                "-".into()
            } else {
                format!("{:+.1} %", gaps.iter().sum::<f64>() / gaps.len() as f64)
            };
            println!(
                "| {tasks} | {} s | {cp_proven}/{SEEDS} | {} | {milp_proven}/{SEEDS} | {} | {better} / {equal} / {worse} | {gap} |",
                limit.as_secs(),
                seconds(median(cp_times)),
                seconds(median(milp_times)),
            );
            for d in disagreements {
                println!("\nBOTH PROVEN BUT DIFFERENT: {tasks} tasks, {d}\n");
            }
        }
    }
    println!();
}

fn makespan(problem: &Problem, schedule: &Schedule) -> f64 {
    Plan::new(problem, schedule).expected_timing().makespan
}

/// Repeated repair from `start` until `budget`; the makespan at each checkpoint.
fn lns(
    problem: &Problem,
    start: &Schedule,
    size: usize,
    step: Duration,
    checkpoints: &[Duration],
) -> (Vec<f64>, usize, usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    let mut current = start.clone();
    let mut best = makespan(problem, start);
    let began = Instant::now();
    let mut out = Vec::new();
    let (mut calls, mut improving) = (0, 0);
    let config = CpConfig {
        time_limit: step,
        ..CpConfig::default()
    };
    for &checkpoint in checkpoints {
        while began.elapsed() < checkpoint {
            let free = cp::neighbourhood(problem, &current, size, &mut rng);
            calls += 1;
            if let Some((schedule, m)) = cp::repair(problem, &current, &free, &config) {
                improving += 1;
                current = schedule;
                best = m;
            }
        }
        out.push(best);
    }
    (out, calls, improving)
}

fn lns_table() {
    println!("### Warm start and repair, from earliest-deadline-first\n");
    let generated = GeneratorConfig {
        jobs: 100,
        agents: 5,
        ..GeneratorConfig::default()
    };
    let problems: Vec<(String, Problem)> = vec![
        (
            "hri_benchmark(44, 0)".into(),
            Problem::from_file(hri_benchmark(44, 0)).expect("valid"),
        ),
        (
            "hri_benchmark(44, 1)".into(),
            Problem::from_file(hri_benchmark(44, 1)).expect("valid"),
        ),
        (
            "generate(100 jobs, 5 agents, seed 0)".into(),
            Problem::from_file(generate(&generated, 0).expect("valid")).expect("valid"),
        ),
    ];
    println!(
        "| problem | EDF | CP warm-started: first improvement | CP 1 s | CP 10 s | LNS 1 s | LNS 10 s | LNS calls (improving) | MILP 10 s |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    for (name, problem) in &problems {
        let edf = earliest_deadline_first(problem);
        let edf_ms = makespan(problem, &edf);
        let mut cp_cells = Vec::new();
        let mut first = String::from("-");
        for limit in [1u64, 10] {
            let config = CpConfig {
                time_limit: Duration::from_secs(limit),
                warm_start: Some(edf.clone()),
                ..CpConfig::default()
            };
            let (outcome, stats) = cp::solve_with_stats(problem, &config).expect("answers");
            if limit == 10 {
                first = match stats.first_solution {
                    Some(t) => format!(
                        "{:.2} s (build {:.2} s, {} solutions)",
                        t.as_secs_f64(),
                        stats.build.as_secs_f64(),
                        stats.solutions
                    ),
                    None => format!("none (build {:.2} s)", stats.build.as_secs_f64()),
                };
            }
            let ms = outcome.solution().map_or(f64::NAN, |s| s.makespan);
            let mark = if outcome.is_optimal() { " (opt)" } else { "" };
            cp_cells.push(format!("{ms:.1}{mark}"));
        }
        let (lns_ms, calls, improving) = lns(
            problem,
            &edf,
            12,
            Duration::from_millis(500),
            &[Duration::from_secs(1), Duration::from_secs(10)],
        );
        let milp = match exact::milp(problem, Duration::from_secs(10)) {
            Ok(outcome) => outcome
                .solution()
                .map_or("-".into(), |s| format!("{:.1}", s.makespan)),
            Err(_) => "n/a (not deterministic)".into(),
        };
        println!(
            "| {name} | {edf_ms:.1} | {first} | {} | {} | {:.1} | {:.1} | {calls} ({improving}) | {milp} |",
            cp_cells[0], cp_cells[1], lns_ms[0], lns_ms[1]
        );
    }
    println!();
}

fn main() {
    let what = std::env::args().nth(1).unwrap_or_else(|| "all".into());
    if what == "all" || what == "exact" {
        exact_table();
    }
    if what == "all" || what == "lns" {
        lns_table();
    }
}
