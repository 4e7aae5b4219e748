//! The exact baseline: exhaustive enumeration and the MILP agree with each other,
//! with hand-computed optima, and with the timing semantics; the greedy heuristic
//! never beats them.

use std::time::Duration;

use proficio::benchmarks::hri_benchmark;
use proficio::format::{
    AgentEntry, AgentKind, DeadlineEntry, FORMAT_VERSION, JobEntry, PrecedenceEntry, ProblemFile,
    SkillEntry,
};
use proficio::search::cp::{CpConfig, CpOutcome};
use proficio::search::exact::{
    ExactError, ExactSolution, ExhaustiveLimits, MilpOutcome, exhaustive, milp,
};
use proficio::search::greedy::earliest_deadline_first;
use proficio::{Plan, Problem};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const LIMIT: Duration = Duration::from_secs(60);

fn parse(json: &str) -> Problem {
    Problem::from_json(json).unwrap()
}

/// The exhaustive optimum, `None` when infeasible.
fn enumerate(problem: &Problem) -> Option<ExactSolution> {
    exhaustive(problem, ExhaustiveLimits::default()).unwrap()
}

/// The MILP's proven optimum, `None` when infeasible.
fn solve(problem: &Problem) -> Option<ExactSolution> {
    match milp(problem, LIMIT).unwrap() {
        MilpOutcome::Optimal(solution) => Some(solution),
        MilpOutcome::Infeasible => None,
        other => panic!("not solved within {LIMIT:?}: {other:?}"),
    }
}

/// The solution re-evaluates to its makespan and meets every deadline.
fn check_reevaluates(problem: &Problem, solution: &ExactSolution) {
    let timing = Plan::new(problem, &solution.schedule).expected_timing();
    assert!(
        (timing.makespan - solution.makespan).abs() <= 1e-6,
        "{} re-evaluates to {}",
        solution.makespan,
        timing.makespan
    );
    assert!(timing.deadline_slack.iter().all(|&s| s >= -1e-6));
}

/// The greedy schedule is never better than the optimum, and never meets the
/// deadlines of an infeasible problem.
fn check_greedy_law(problem: &Problem, optimum: Option<f64>) {
    let timing = Plan::new(problem, &earliest_deadline_first(problem)).expected_timing();
    let meets = timing.deadline_slack.iter().all(|&s| s >= 0.0);
    match optimum {
        Some(best) => assert!(!meets || timing.makespan >= best - 1e-9),
        None => assert!(
            !meets,
            "greedy meets deadlines the exact solvers call infeasible"
        ),
    }
}

fn skill(agent: &str, task: &str, c: f64) -> SkillEntry {
    SkillEntry {
        agent: agent.into(),
        task: task.into(),
        c,
        k: 0.0,
        beta: 0.0,
        sd: 0.0,
        practice: 0,
        extra: Default::default(),
    }
}

/// A random deterministic problem of 2 to 7 jobs and 2 or 3 agents, with
/// precedences, waits, absolute and relative deadlines (some unmeetable),
/// clamps, and agents lacking skills.
fn tiny_problem(seed: u64) -> Problem {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let n_agents = rng.random_range(2..=3usize);
    let n_jobs = rng.random_range(2..=7usize);
    let agents: Vec<AgentEntry> = (0..n_agents)
        .map(|a| AgentEntry {
            id: format!("a{a}"),
            kind: if a == 0 {
                AgentKind::Robot
            } else {
                AgentKind::Human
            },
        })
        .collect();
    let mut skills = Vec::new();
    let mut jobs = Vec::new();
    for j in 0..n_jobs {
        let task = format!("t{j}");
        let always = rng.random_range(0..n_agents);
        for a in 0..n_agents {
            if a == always || rng.random_bool(0.7) {
                skills.push(skill(
                    &format!("a{a}"),
                    &task,
                    f64::from(rng.random_range(1u32..=20)),
                ));
            }
        }
        let clamp = rng.random_bool(0.2);
        jobs.push(JobEntry {
            id: format!("j{j}"),
            task,
            min: clamp.then_some(5.0),
            max: clamp.then_some(15.0),
        });
    }
    let mut precedence = Vec::new();
    for after in 1..n_jobs {
        for before in 0..after {
            if rng.random_bool(0.2) {
                precedence.push(PrecedenceEntry {
                    before: format!("j{before}"),
                    after: format!("j{after}"),
                    wait: if rng.random_bool(0.5) {
                        f64::from(rng.random_range(1u32..=10))
                    } else {
                        0.0
                    },
                });
            }
        }
    }
    let mut deadlines = Vec::new();
    for j in 0..n_jobs {
        if rng.random_bool(0.25) {
            deadlines.push(DeadlineEntry {
                job: Some(format!("j{j}")),
                by: Some(f64::from(rng.random_range(5u32..=60))),
                ..DeadlineEntry::default()
            });
        }
    }
    if rng.random_bool(0.3) {
        let from = rng.random_range(0..n_jobs);
        let to = rng.random_range(0..n_jobs);
        deadlines.push(DeadlineEntry {
            from: Some(format!("j{from}")),
            to: Some(format!("j{to}")),
            within: Some(f64::from(rng.random_range(10u32..=50))),
            ..DeadlineEntry::default()
        });
    }
    Problem::from_file(ProblemFile {
        version: FORMAT_VERSION,
        risk: 0.05,
        agents,
        skills,
        jobs,
        precedence,
        deadlines,
    })
    .unwrap()
}

/// A benchmark-shaped problem cut to three agents (the humans can do everything).
fn hri_three_agents(tasks: usize, seed: u64) -> Problem {
    let mut file = hri_benchmark(tasks, seed);
    file.agents.retain(|a| a.id != "robot-2");
    file.skills.retain(|s| s.agent != "robot-2");
    Problem::from_file(file).unwrap()
}

/// Solves `problem` exhaustively and by the MILP and checks that the two
/// agree on feasibility and (to 1e-6) on the makespan, that both solutions
/// re-evaluate to the makespan they claim, and the greedy law against the
/// optimum. `case` names the problem in failure messages. Returns whether the
/// problem is feasible.
fn check_exhaustive_and_milp_agree(problem: &Problem, case: &str) -> bool {
    let by_enumeration = enumerate(problem);
    let by_milp = solve(problem);
    let feasible = match (&by_enumeration, &by_milp) {
        (Some(e), Some(m)) => {
            assert!(
                (e.makespan - m.makespan).abs() <= 1e-6,
                "{case}: exhaustive {} but MILP {}",
                e.makespan,
                m.makespan
            );
            check_reevaluates(problem, e);
            check_reevaluates(problem, m);
            true
        }
        (None, None) => false,
        _ => panic!(
            "{case}: exhaustive {:?} but MILP {:?}",
            by_enumeration.map(|s| s.makespan),
            by_milp.map(|s| s.makespan)
        ),
    };
    check_greedy_law(problem, by_enumeration.map(|s| s.makespan));
    feasible
}

#[test]
fn exhaustive_and_milp_agree_on_tiny_random_problems() {
    let (mut feasible, mut infeasible) = (0, 0);
    for seed in 0..300 {
        if check_exhaustive_and_milp_agree(&tiny_problem(seed), &format!("seed {seed}")) {
            feasible += 1;
        } else {
            infeasible += 1;
        }
    }
    // Both kinds of outcome were exercised.
    assert!(
        feasible >= 150 && infeasible >= 25,
        "{feasible} feasible, {infeasible} infeasible"
    );
}

#[test]
fn the_cp_engine_finds_the_exhaustive_optimum_of_tiny_random_problems() {
    let config = CpConfig {
        time_limit: Duration::from_secs(10),
        ..CpConfig::default()
    };
    let (mut feasible, mut infeasible) = (0, 0);
    for seed in 0..40 {
        let problem = tiny_problem(seed);
        let expected = enumerate(&problem);
        match (
            expected,
            proficio::search::cp::solve(&problem, &config).unwrap(),
        ) {
            (Some(e), CpOutcome::Optimal(s)) => {
                assert_eq!(s.makespan, e.makespan, "seed {seed}");
                check_reevaluates(&problem, &s);
                feasible += 1;
            }
            (None, CpOutcome::Infeasible) => infeasible += 1,
            (e, o) => panic!("seed {seed}: exhaustive {e:?}, CP {o:?}"),
        }
    }
    // Both kinds of answer were exercised.
    assert!(feasible > 12 && infeasible > 2, "{feasible} / {infeasible}");
}

#[test]
fn exhaustive_and_milp_agree_on_small_benchmark_shaped_problems() {
    for tasks in [4, 5, 6, 7] {
        for seed in 0..4 {
            let problem = hri_three_agents(tasks, seed);
            check_exhaustive_and_milp_agree(&problem, &format!("{tasks} tasks, seed {seed}"));
        }
    }
}

#[test]
fn the_milp_solves_benchmark_shaped_problems_the_greedy_does_not_beat() {
    for tasks in [9, 10, 11] {
        for seed in 0..4 {
            let problem = Problem::from_file(hri_benchmark(tasks, seed)).unwrap();
            // The recipe's deadlines come from a feasible greedy schedule.
            let optimum = solve(&problem).expect("benchmark problems are feasible");
            check_reevaluates(&problem, &optimum);
            check_greedy_law(&problem, Some(optimum.makespan));
        }
    }
}

/// Two agents, four jobs: `ann` takes 4, 5, 2, 6 and `bob` 6, 3, 2, 5. The best
/// split is {j1, j3} on ann (6) and {j2, j4} on bob (8): no split reaches 7 (bob
/// at most 7 leaves ann at least 9), and the fastest work spread over two is 7.
const TWO_BY_FOUR: &str = r#"{"version": 1,
  "agents": [{"id": "ann", "kind": "human"}, {"id": "bob", "kind": "robot"}],
  "skills": [
    {"agent": "ann", "task": "t1", "c": 4, "k": 0, "beta": 0, "sd": 0},
    {"agent": "ann", "task": "t2", "c": 5, "k": 0, "beta": 0, "sd": 0},
    {"agent": "ann", "task": "t3", "c": 2, "k": 0, "beta": 0, "sd": 0},
    {"agent": "ann", "task": "t4", "c": 6, "k": 0, "beta": 0, "sd": 0},
    {"agent": "bob", "task": "t1", "c": 6, "k": 0, "beta": 0, "sd": 0},
    {"agent": "bob", "task": "t2", "c": 3, "k": 0, "beta": 0, "sd": 0},
    {"agent": "bob", "task": "t3", "c": 2, "k": 0, "beta": 0, "sd": 0},
    {"agent": "bob", "task": "t4", "c": 5, "k": 0, "beta": 0, "sd": 0}],
  "jobs": [{"id": "j1", "task": "t1"}, {"id": "j2", "task": "t2"},
           {"id": "j3", "task": "t3"}, {"id": "j4", "task": "t4"}]"#;

fn two_by_four(rest: &str) -> Problem {
    parse(&format!("{TWO_BY_FOUR}{rest}}}"))
}

#[test]
fn a_hand_computed_optimum_of_two_agents_and_four_jobs() {
    let problem = two_by_four("");
    for solution in [enumerate(&problem).unwrap(), solve(&problem).unwrap()] {
        assert_eq!(solution.makespan, 8.0);
        check_reevaluates(&problem, &solution);
        let ann = problem.agent_by_name("ann").unwrap();
        let mut on_ann: Vec<&str> = solution
            .schedule
            .jobs_of(ann)
            .iter()
            .map(|&j| problem.job(j).name.as_str())
            .collect();
        on_ann.sort();
        assert_eq!(on_ann, ["j1", "j3"]);
    }
}

#[test]
fn a_chain_with_waits_takes_the_fastest_agents_plus_the_waits() {
    // j1 -> j2 -> j3 -> j4 leaves nothing to overlap: 4 + 3 + 2 + 5 plus the waits 1, 0, 7.
    let problem = two_by_four(
        r#", "precedence": [{"before": "j1", "after": "j2", "wait": 1},
                           {"before": "j2", "after": "j3"},
                           {"before": "j3", "after": "j4", "wait": 7}]"#,
    );
    for solution in [enumerate(&problem).unwrap(), solve(&problem).unwrap()] {
        assert_eq!(solution.makespan, 22.0);
        check_reevaluates(&problem, &solution);
    }
}

#[test]
fn deadlines_can_force_a_worse_makespan_or_make_it_infeasible() {
    // j1 by 4 must open ann's list (bob takes 6) and j3 by 2 must then open bob's:
    // ann {j1, j2} = 9 and bob {j3, j4} = 7 is the best (ann {j1, j4} = 10, bob
    // {j3, j2, j4} = 10).
    let forced = two_by_four(r#", "deadlines": [{"job": "j1", "by": 4}, {"job": "j3", "by": 2}]"#);
    for solution in [enumerate(&forced).unwrap(), solve(&forced).unwrap()] {
        assert_eq!(solution.makespan, 9.0);
        check_reevaluates(&forced, &solution);
    }
    // j4 by 5 and j2 by 3 both need to open bob's list (ann takes 6 and 5).
    let infeasible =
        two_by_four(r#", "deadlines": [{"job": "j4", "by": 5}, {"job": "j2", "by": 3}]"#);
    assert!(enumerate(&infeasible).is_none());
    assert_eq!(milp(&infeasible, LIMIT).unwrap(), MilpOutcome::Infeasible);
}

#[test]
fn an_unmeetable_deadline_is_infeasible() {
    // Two 10 s jobs that only ann can do, both due by 15: each alone could make it.
    let problem = parse(
        r#"{"version": 1,
        "agents": [{"id": "ann", "kind": "human"}, {"id": "bob", "kind": "human"}],
        "skills": [{"agent": "ann", "task": "t", "c": 10, "k": 0, "beta": 0, "sd": 0},
                   {"agent": "bob", "task": "u", "c": 10, "k": 0, "beta": 0, "sd": 0}],
        "jobs": [{"id": "a", "task": "t"}, {"id": "b", "task": "t"}, {"id": "c", "task": "u"}],
        "deadlines": [{"job": "a", "by": 15}, {"job": "b", "by": 15}]}"#,
    );
    assert_eq!(
        exhaustive(&problem, ExhaustiveLimits::default()).unwrap(),
        None
    );
    assert_eq!(milp(&problem, LIMIT).unwrap(), MilpOutcome::Infeasible);
    // A deadline below a job's fastest duration.
    let problem = two_by_four(r#", "deadlines": [{"job": "j1", "by": 3.5}]"#);
    assert_eq!(
        exhaustive(&problem, ExhaustiveLimits::default()).unwrap(),
        None
    );
    assert_eq!(milp(&problem, LIMIT).unwrap(), MilpOutcome::Infeasible);
}

/// `x` (only ann, 10 s) must precede `to`; `from` and `to` are bob's (5 s each),
/// and `to` must finish within 10 s of the start of `from`. With free start times
/// `from` would wait until 5 (makespan 15), but jobs start as early as they can:
/// bob doing `from` first starts it at 0 and finishes `to` at 15 (window 15 > 10),
/// so bob does `to` (10-15) then `from` (15-20): the optimum is 20.
const RELATIVE: &str = r#"{"version": 1,
  "agents": [{"id": "ann", "kind": "human"}, {"id": "bob", "kind": "robot"}],
  "skills": [{"agent": "ann", "task": "x", "c": 10, "k": 0, "beta": 0, "sd": 0},
             {"agent": "bob", "task": "y", "c": 5, "k": 0, "beta": 0, "sd": 0}],
  "jobs": [{"id": "x", "task": "x"}, {"id": "from", "task": "y"}, {"id": "to", "task": "y"}],
  "precedence": [{"before": "x", "after": "to"}],
  "deadlines": [{"from": "from", "to": "to", "within": 10}"#;

#[test]
fn relative_deadlines_follow_the_as_early_as_possible_semantics() {
    let problem = parse(&format!("{RELATIVE}]}}"));
    let cp = proficio::search::cp::solve(&problem, &CpConfig::default()).unwrap();
    assert!(cp.is_optimal());
    for solution in [
        enumerate(&problem).unwrap(),
        solve(&problem).unwrap(),
        cp.solution().unwrap().clone(),
    ] {
        assert_eq!(solution.makespan, 20.0);
        check_reevaluates(&problem, &solution);
    }
    // With `from` due by 12 as well, no as-early-as-possible schedule works,
    // although delaying `from` to 5 would.
    let problem = parse(&format!(r#"{RELATIVE}, {{"job": "from", "by": 12}}]}}"#));
    assert!(enumerate(&problem).is_none());
    assert_eq!(milp(&problem, LIMIT).unwrap(), MilpOutcome::Infeasible);
    assert_eq!(
        proficio::search::cp::solve(&problem, &CpConfig::default()).unwrap(),
        CpOutcome::Infeasible
    );
}

#[test]
fn noisy_or_learning_problems_are_rejected_naming_the_skill() {
    for (field, expected_k, expected_sd) in [
        (r#""k": 0, "sd": 1.5"#, 0.0, 1.5),
        (r#""k": 20, "sd": 0"#, 20.0, 0.0),
    ] {
        let problem = parse(&format!(
            r#"{{"version": 1,
            "agents": [{{"id": "ann", "kind": "human"}}, {{"id": "bob", "kind": "human"}}],
            "skills": [{{"agent": "ann", "task": "t", "c": 10, "k": 0, "beta": 0, "sd": 0}},
                       {{"agent": "bob", "task": "t", "c": 10, "beta": 0.3, {field}}}],
            "jobs": [{{"id": "a", "task": "t"}}]}}"#
        ));
        let expected = ExactError::NotDeterministic {
            agent: "bob".into(),
            task: "t".into(),
            k: expected_k,
            sd: expected_sd,
        };
        assert_eq!(
            exhaustive(&problem, ExhaustiveLimits::default()),
            Err(expected.clone())
        );
        assert_eq!(milp(&problem, LIMIT), Err(expected.clone()));
        assert!(expected.to_string().contains("`bob` at task `t`"));
    }
}

#[test]
fn exhaustive_refuses_large_instances() {
    let problem = Problem::from_file(hri_benchmark(9, 0)).unwrap();
    assert!(matches!(
        exhaustive(&problem, ExhaustiveLimits::default()),
        Err(ExactError::TooLarge {
            jobs: 9,
            agents: 4,
            max_jobs: 8,
            max_agents: 3
        })
    ));
    let limits = ExhaustiveLimits {
        max_nodes: 10,
        ..ExhaustiveLimits::default()
    };
    assert_eq!(
        exhaustive(&hri_three_agents(8, 0), limits),
        Err(ExactError::NodeLimit { nodes: 10 })
    );
}

#[test]
fn a_zero_time_limit_claims_no_unproven_optimum() {
    for seed in 0..3 {
        let problem = hri_three_agents(7, seed);
        let optimum = enumerate(&problem).map(|s| s.makespan);
        match milp(&problem, Duration::ZERO).unwrap() {
            MilpOutcome::Optimal(s) => assert_eq!(Some(s.makespan), optimum),
            MilpOutcome::Feasible {
                solution,
                lower_bound,
            } => {
                check_reevaluates(&problem, &solution);
                let optimum = optimum.unwrap();
                assert!(lower_bound <= optimum + 1e-9 && optimum <= solution.makespan + 1e-9);
            }
            MilpOutcome::Unknown { lower_bound } => {
                assert!(optimum.is_none_or(|o| lower_bound <= o + 1e-9));
            }
            MilpOutcome::Infeasible => assert_eq!(optimum, None),
        }
    }
}

#[test]
fn zero_length_jobs_may_start_with_their_dependants() {
    // z1 -> z2 -> w on one agent, z1 and z2 clamped to 0 s: all three start at 0,
    // and z2 comes before z1 in the job list.
    let problem = parse(
        r#"{"version": 1, "agents": [{"id": "ann", "kind": "human"}],
        "skills": [{"agent": "ann", "task": "t", "c": 5, "k": 0, "beta": 0, "sd": 0}],
        "jobs": [{"id": "w", "task": "t"}, {"id": "z2", "task": "t", "max": 0},
                 {"id": "z1", "task": "t", "max": 0}],
        "precedence": [{"before": "z1", "after": "z2"}, {"before": "z2", "after": "w"}],
        "deadlines": [{"job": "w", "by": 5}]}"#,
    );
    for solution in [enumerate(&problem).unwrap(), solve(&problem).unwrap()] {
        assert_eq!(solution.makespan, 5.0);
        check_reevaluates(&problem, &solution);
    }
}

#[test]
fn an_empty_problem_has_makespan_zero() {
    let problem = parse(
        r#"{"version": 1, "agents": [{"id": "ann", "kind": "human"}],
        "skills": [{"agent": "ann", "task": "t", "c": 1, "k": 0, "beta": 0, "sd": 0}],
        "jobs": []}"#,
    );
    assert_eq!(enumerate(&problem).unwrap().makespan, 0.0);
    assert_eq!(solve(&problem).unwrap().makespan, 0.0);
}
