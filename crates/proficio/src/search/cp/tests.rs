//! The CP engine's unit tests: proven optima against the MILP, the solver's
//! times against the timing, pins, repair, the scaled surrogate of learning
//! problems, and the typed errors of bad inputs.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::frame::Frame;
use super::solve::run;
use super::surrogate::Data;
use super::*;
use crate::benchmarks::hri_benchmark;
use crate::search::exact::{self, MilpOutcome};
use crate::search::greedy::earliest_deadline_first;
use crate::timing::Plan;

const LIMIT: Duration = Duration::from_secs(20);

fn config() -> CpConfig {
    CpConfig {
        time_limit: LIMIT,
        ..CpConfig::default()
    }
}

fn hri(tasks: usize, seed: u64) -> Problem {
    Problem::from_file(hri_benchmark(tasks, seed)).unwrap()
}

fn meets_deadlines(problem: &Problem, schedule: &Schedule) -> bool {
    let timing = Plan::new(problem, schedule).expected_timing();
    timing.deadline_slack.iter().all(|&s| s >= 0.0)
}

#[test]
fn proven_optima_match_the_milp_on_benchmark_problems() {
    let mut compared = 0;
    for (tasks, seed) in [(9, 0), (9, 1), (10, 2), (12, 0), (12, 2)] {
        let problem = hri(tasks, seed);
        let cp = solve(&problem, &config()).unwrap();
        let milp = exact::milp(&problem, LIMIT).unwrap();
        if let (CpOutcome::Optimal(c), MilpOutcome::Optimal(m)) = (&cp, &milp) {
            assert_eq!(c.makespan, m.makespan, "{tasks} tasks, seed {seed}");
            compared += 1;
        }
        assert!(cp.is_optimal(), "{tasks} tasks, seed {seed}: {cp:?}");
    }
    assert!(compared >= 4, "only {compared} comparisons");
}

#[test]
fn the_solver_times_are_the_timing_of_its_schedules() {
    // Without a warm start that the solver cannot beat, every best schedule
    // comes from the solver; its own times must be the re-timing's.
    let mut checked = 0;
    for (tasks, seed) in [(9, 0), (10, 1), (12, 0), (12, 3), (14, 2)] {
        let problem = hri(tasks, seed);
        let frame = Frame::pinned(&problem, &config()).unwrap();
        let run = run(&problem, &config(), &frame, None).unwrap();
        let best = run.best.unwrap();
        if best.cp_start.is_empty() {
            continue;
        }
        let timing = Plan::new(&problem, &best.solution.schedule).expected_timing();
        for j in 0..problem.jobs().len() {
            assert_eq!(best.cp_start[j] as f64, timing.start[j], "job {j}");
            assert_eq!(best.cp_finish[j] as f64, timing.finish[j], "job {j}");
        }
        assert_eq!(
            best.cp_finish.iter().copied().max().unwrap() as f64,
            best.solution.makespan
        );
        checked += 1;
    }
    assert!(
        checked >= 3,
        "only {checked} schedules came from the solver"
    );
}

#[test]
fn pinned_jobs_keep_their_agent_and_place() {
    let problem = hri(14, 4);
    let warm = earliest_deadline_first(&problem);
    // Pin the second job of each list (and so the first).
    let pinned: Vec<JobId> = warm
        .lists()
        .iter()
        .filter_map(|list| list.get(1).copied())
        .collect();
    let config = CpConfig {
        warm_start: Some(warm.clone()),
        pinned: pinned.clone(),
        ..config()
    };
    let outcome = solve(&problem, &config).unwrap();
    let solution = outcome.solution().unwrap();
    for (a, list) in warm.lists().iter().enumerate() {
        let head = &list[..list.len().min(2)];
        assert_eq!(&solution.schedule.lists()[a][..head.len()], head);
    }
    assert!(meets_deadlines(&problem, &solution.schedule));
    // Pins only restrict: never better than the free optimum.
    let free = solve(&problem, &self::config()).unwrap();
    assert!(free.solution().unwrap().makespan <= solution.makespan);
}

#[test]
fn repair_improves_or_declines_and_keeps_the_other_jobs() {
    let problem = hri(24, 0);
    let start = earliest_deadline_first(&problem);
    let mut current = start.clone();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let config = CpConfig {
        time_limit: Duration::from_millis(300),
        ..CpConfig::default()
    };
    let mut improved = 0;
    for _ in 0..6 {
        let free = neighbourhood(&problem, &current, 8, &mut rng);
        let before = Plan::new(&problem, &current).expected_timing().makespan;
        if let Some((schedule, makespan)) = repair(&problem, &current, &free, &config) {
            assert!(makespan < before);
            assert_eq!(
                makespan,
                Plan::new(&problem, &schedule).expected_timing().makespan
            );
            assert!(meets_deadlines(&problem, &schedule));
            for (a, list) in current.lists().iter().enumerate() {
                let kept: Vec<JobId> = list.iter().copied().filter(|j| !free.contains(j)).collect();
                let now: Vec<JobId> = schedule.lists()[a]
                    .iter()
                    .copied()
                    .filter(|j| !free.contains(j))
                    .collect();
                assert_eq!(kept, now, "agent {a}");
            }
            current = schedule;
            improved += 1;
        }
    }
    assert!(improved >= 1, "no repair improved the greedy schedule");
}

#[test]
fn learning_problems_get_a_scaled_surrogate_and_deadline_meeting_schedules() {
    let generated = crate::generate::GeneratorConfig {
        jobs: 15,
        agents: 3,
        ..Default::default()
    };
    let problem = Problem::from_file(crate::generate::generate(&generated, 3).unwrap()).unwrap();
    let greedy = earliest_deadline_first(&problem);
    let config = CpConfig {
        time_limit: Duration::from_secs(2),
        warm_start: Some(greedy.clone()),
        ..CpConfig::default()
    };
    let data = Data::new(&problem, Surrogate::Mean, &greedy).unwrap();
    assert!(
        data.scale != 1.0,
        "learning curves give fractional durations"
    );
    let padded = Data::new(&problem, Surrogate::Padded { z: 1.0 }, &greedy).unwrap();
    // Padding lengthens every duration (up to the rounding of the two
    // scales, one unit each).
    let longer = padded.dur.iter().zip(&data.dur).all(|(p, d)| match (p, d) {
        (Some(p), Some(d)) => (*p + 1) as f64 / padded.scale >= (*d - 1) as f64 / data.scale,
        (p, d) => p.is_none() && d.is_none(),
    });
    assert!(longer);
    let outcome = solve(&problem, &config).unwrap();
    if let Some(solution) = outcome.solution() {
        assert!(meets_deadlines(&problem, &solution.schedule));
        if meets_deadlines(&problem, &greedy) {
            let greedy_ms = Plan::new(&problem, &greedy).expected_timing().makespan;
            assert!(solution.makespan <= greedy_ms);
        }
    }
}

#[test]
fn bad_inputs_are_typed_errors() {
    let problem = hri(5, 0);
    let pins = CpConfig {
        pinned: vec![JobId::from_index(0)],
        ..config()
    };
    assert_eq!(solve(&problem, &pins), Err(CpError::PinsNeedWarmStart));
    let nan = CpConfig {
        durations: Surrogate::Padded { z: f64::NAN },
        ..config()
    };
    assert!(matches!(
        solve(&problem, &nan),
        Err(CpError::InvalidPadding(_))
    ));
    let other = earliest_deadline_first(&hri(6, 0));
    let mismatch = CpConfig {
        warm_start: Some(other.clone()),
        ..config()
    };
    assert!(matches!(
        solve(&problem, &mismatch),
        Err(CpError::ScheduleMismatch { .. })
    ));
    assert!(repair(&problem, &other, &[], &config()).is_none());
    let zero = CpConfig {
        time_limit: Duration::ZERO,
        ..config()
    };
    // No time: the greedy schedule at best, never a claimed optimum unless
    // the bounds alone prove it.
    match solve(&problem, &zero).unwrap() {
        CpOutcome::Optimal(s) | CpOutcome::Feasible { solution: s, .. } => {
            assert!(meets_deadlines(&problem, &s.schedule))
        }
        CpOutcome::Unknown { .. } => {}
        CpOutcome::Infeasible => panic!("the benchmark problems are feasible"),
    }
}

#[test]
fn a_reference_that_misses_a_deadline_is_the_solvers_first_guess() {
    // Every job due at its finish in the proven optimum: the greedy schedule
    // misses some of them, so it is no incumbent, only the solver's hint.
    let mut file = hri_benchmark(12, 1);
    let problem = Problem::from_file(file.clone()).unwrap();
    let optimum = solve(&problem, &config()).unwrap();
    let optimum = optimum.solution().unwrap().schedule.clone();
    let finish = Plan::new(&problem, &optimum).expected_timing().finish;
    file.deadlines = problem
        .jobs()
        .iter()
        .enumerate()
        .map(|(j, job)| crate::format::DeadlineEntry {
            job: Some(job.name.clone()),
            by: Some(finish[j]),
            ..Default::default()
        })
        .collect();
    let problem = Problem::from_file(file).unwrap();
    let reference = earliest_deadline_first(&problem);
    assert!(!meets_deadlines(&problem, &reference));
    let data = Data::new(&problem, Surrogate::Mean, &reference).unwrap();
    let frame = Frame::pinned(&problem, &config()).unwrap();
    let model = super::model::Model::build(&data, &frame, None)
        .unwrap()
        .unwrap();
    let (vars, values) =
        super::solve::phase_hint(&data, &reference, &model.start, &model.x).unwrap();
    // First each job's assignment literals, 1 for its agent in the reference
    // and 0 for the others (jobs with one possible agent have none)...
    let mut k = 0;
    for (j, options) in model.x.iter().enumerate().filter(|(_, o)| o.len() > 1) {
        let agent = reference.agent_of(JobId::from_index(j)).index();
        for &(a, lit) in options {
            assert_eq!(vars[k], lit.get_integer_variable());
            assert_eq!(values[k], i32::from(a == agent), "job {j}, agent {a}");
            k += 1;
        }
    }
    // ...then every start at the reference's time (unit 1 here), earliest first.
    let timing = Plan::new(&problem, &reference).expected_timing();
    let mut expected: Vec<i32> = timing.start.iter().map(|&s| s as i32).collect();
    expected.sort_unstable();
    assert_eq!(&values[k..], expected.as_slice());
    assert_eq!(vars.len(), values.len());
    // Guided by it, the solver finds a schedule that meets every deadline.
    let outcome = solve(
        &problem,
        &CpConfig {
            warm_start: Some(reference),
            ..config()
        },
    )
    .unwrap();
    let found = outcome.solution().expect("the optimum meets them");
    assert!(meets_deadlines(&problem, &found.schedule));
}
