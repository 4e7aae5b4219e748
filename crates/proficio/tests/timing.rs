//! Timing semantics of `FORMAT.md`, checked against times computed by hand.
//!
//! Every skill here has `sd = 0`, so each expected duration is exactly the
//! learning-curve mean clamped to the job's `[min, max]`. The learning rate
//! `beta = ln 2` makes `exp(-beta * p) = 2^-p`, so every curve mean is a short
//! decimal that can be written down by hand:
//!
//! | skill        | curve                      | p = 0 | p = 1 | p = 2 | p = 3 |
//! | ------------ | -------------------------- | ----- | ----- | ----- | ----- |
//! | ann / weld   | 50 + 40 * 2^-p             | 90    | 70    | 60    | 55    |
//! | ann / glue   | 10 (k = 0)                 | 10    | 10    | 10    | 10    |
//! | bob / weld   | 30 + 60 * 2^-p, practice 1 | (90)  | 60    | 45    | 37.5  |
//! | robo / fetch | 5 (k = 0)                  | 5     | 5     | 5     | 5     |
//!
//! (bob has already done one weld, p = 0, so his first weld in a list is p = 1.)

use crate::common;

use common::{compile, people_and_robot};
use proficio::evaluation::evaluate_mean;
use proficio::evaluation::evaluate_montecarlo;
use proficio::{MonteCarlo, Timing};

/// `ln 2` as written in the JSON below.
const LN2: &str = "0.6931471805599453";

/// Absolute tolerance for hand-computed times (the only rounding is in `exp`).
const TOL: f64 = 1e-9;

/// The standard skills of the table in the module documentation.
fn skills() -> String {
    format!(
        r#"{{"agent": "ann",  "task": "weld",  "c": 50, "k": 40, "beta": {LN2}, "sd": 0}},
           {{"agent": "ann",  "task": "glue",  "c": 10, "k": 0,  "beta": 0,     "sd": 0}},
           {{"agent": "bob",  "task": "weld",  "c": 30, "k": 60, "beta": {LN2}, "sd": 0, "practice": 1}},
           {{"agent": "robo", "task": "fetch", "c": 5,  "k": 0,  "beta": 0,     "sd": 0}}"#
    )
}

/// A problem with agents ann, bob (humans) and robo (robot) and the given lists.
fn problem(skills: &str, jobs: &str, precedence: &str, deadlines: &str) -> String {
    people_and_robot(skills, jobs, precedence, deadlines)
}

/// Checks the expected timing against `(job, start, finish)` triples computed by
/// hand, and that the makespan is the largest of those finishes (every job of
/// the problem must be listed); failures name `case`. Returns the timing for
/// further checks.
fn check(
    case: &str,
    problem_json: &str,
    schedule_json: &str,
    expected: &[(&str, f64, f64)],
) -> Timing {
    let (problem, plan) = compile(problem_json, schedule_json);
    let timing = plan.expected_timing();
    assert_eq!(
        expected.len(),
        problem.jobs().len(),
        "{case}: the expectation must list every job"
    );
    for &(name, start, finish) in expected {
        let job = problem
            .job_by_name(name)
            .unwrap_or_else(|| panic!("{case}: no job {name}"))
            .index();
        assert_close(timing.start[job], start, &format!("{case}: start({name})"));
        assert_close(
            timing.finish[job],
            finish,
            &format!("{case}: finish({name})"),
        );
    }
    let makespan = expected.iter().map(|e| e.2).fold(0.0, f64::max);
    assert_close(timing.makespan, makespan, &format!("{case}: makespan"));
    timing
}

fn assert_close(got: f64, want: f64, what: &str) {
    assert!((got - want).abs() < TOL, "{what} = {got}, expected {want}");
}

/// The robot fetches parts for two welds and must wait for the first weld
/// before its second fetch: agents wait on each other in both directions.
const HANDOVER_JOBS: &str = r#"{"id": "f1", "task": "fetch"}, {"id": "f2", "task": "fetch"},
                               {"id": "w1", "task": "weld"},  {"id": "w2", "task": "weld"}"#;
const HANDOVER_PRECEDENCE: &str = r#"{"before": "f1", "after": "w1"},
                                     {"before": "w1", "after": "f2"},
                                     {"before": "f2", "after": "w2"}"#;
const HANDOVER_SCHEDULE: &str =
    r#"{"version": 1, "agents": {"robo": ["f1", "f2"], "ann": ["w1", "w2"]}}"#;
/// The handover's times: f1 [0, 5]; w1 waits for f1: [5, 95] (p = 0: 90);
/// robo is free at 5 but f2 waits for w1: [95, 100]; ann is free at 95 but
/// w2 waits for f2: [100, 170] (p = 1: 70).
const HANDOVER_TIMES: &[(&str, f64, f64)] = &[
    ("f1", 0.0, 5.0),
    ("w1", 5.0, 95.0),
    ("f2", 95.0, 100.0),
    ("w2", 100.0, 170.0),
];

/// A problem of the standard agents, the given skills, jobs and precedences
/// (the items of each JSON list, no deadlines), a schedule for it, and the
/// `(job, start, finish)` of every job computed by hand.
struct Case {
    /// What the case shows; failures name it.
    name: &'static str,
    skills: fn() -> String,
    jobs: &'static str,
    precedence: &'static str,
    schedule: &'static str,
    expected: &'static [(&'static str, f64, f64)],
}

/// ann's weld after three earlier ones: `practice` 3.
fn practised_welder() -> String {
    format!(
        r#"{{"agent": "ann", "task": "weld", "c": 50, "k": 40, "beta": {LN2}, "sd": 0, "practice": 3}}"#
    )
}

const TWO_WELDS: &str = r#"{"id": "w1", "task": "weld"}, {"id": "w2", "task": "weld"}"#;
const RELEASE_JOBS: &str = r#"{"id": "f1", "task": "fetch"}, {"id": "f2", "task": "fetch"},
                              {"id": "g1", "task": "glue"}, {"id": "w1", "task": "weld"}"#;
const RELEASE_SCHEDULE: &str =
    r#"{"version": 1, "agents": {"robo": ["f1", "f2"], "ann": ["g1", "w1"]}}"#;

const CASES: &[Case] = &[
    // ann's first weld: 50 + 40 * 2^0 = 90.
    Case {
        name: "a single job starts at zero",
        skills,
        jobs: r#"{"id": "w1", "task": "weld"}"#,
        precedence: "",
        schedule: r#"{"version": 1, "agents": {"ann": ["w1"]}}"#,
        expected: &[("w1", 0.0, 90.0)],
    },
    // p = 0: 90 -> [0, 90]; p = 1: 50 + 20 = 70 -> [90, 160]; p = 2: 50 + 10 = 60 -> [160, 220].
    Case {
        name: "repetitions in one list get faster",
        skills,
        jobs: r#"{"id": "w1", "task": "weld"}, {"id": "w2", "task": "weld"}, {"id": "w3", "task": "weld"}"#,
        precedence: "",
        schedule: r#"{"version": 1, "agents": {"ann": ["w1", "w2", "w3"]}}"#,
        expected: &[("w1", 0.0, 90.0), ("w2", 90.0, 160.0), ("w3", 160.0, 220.0)],
    },
    // ann does w2 first (weld p = 0: 90), then g1 (10), then w1 (weld p = 1: 70; the glue
    // in between does not count as a weld), then g2 (10):
    // w2 [0, 90], g1 [90, 100], w1 [100, 170], g2 [170, 180].
    Case {
        name: "repetitions count per task in list order, not file order",
        skills,
        jobs: r#"{"id": "w1", "task": "weld"}, {"id": "w2", "task": "weld"},
                 {"id": "g1", "task": "glue"}, {"id": "g2", "task": "glue"}"#,
        precedence: "",
        schedule: r#"{"version": 1, "agents": {"ann": ["w2", "g1", "w1", "g2"]}}"#,
        expected: &[
            ("w2", 0.0, 90.0),
            ("g1", 90.0, 100.0),
            ("w1", 100.0, 170.0),
            ("g2", 170.0, 180.0),
        ],
    },
    // bob (practice 1): w1 is p = 1: 30 + 60/2 = 60 -> [0, 60]; w3 is p = 2: 30 + 60/4 = 45
    // -> [60, 105]. ann's welds do not teach bob, nor bob's ann: ann's w2 is her p = 0 (90)
    // -> [0, 90], w4 her p = 1 (70) -> [90, 160].
    Case {
        name: "practice shifts the curve and learning is per agent",
        skills,
        jobs: r#"{"id": "w1", "task": "weld"}, {"id": "w2", "task": "weld"},
                 {"id": "w3", "task": "weld"}, {"id": "w4", "task": "weld"}"#,
        precedence: "",
        schedule: r#"{"version": 1, "agents": {"bob": ["w1", "w3"], "ann": ["w2", "w4"]}}"#,
        expected: &[
            ("w1", 0.0, 60.0),
            ("w3", 60.0, 105.0),
            ("w2", 0.0, 90.0),
            ("w4", 90.0, 160.0),
        ],
    },
    // p = 3: 50 + 40/8 = 55 -> [0, 55]; p = 4: 50 + 40/16 = 52.5 -> [55, 107.5].
    Case {
        name: "a large practice is far down the curve",
        skills: practised_welder,
        jobs: TWO_WELDS,
        precedence: "",
        schedule: r#"{"version": 1, "agents": {"ann": ["w1", "w2"]}}"#,
        expected: &[("w1", 0.0, 55.0), ("w2", 55.0, 107.5)],
    },
    // f1 [0, 5]; w1 may start at 5 + 7 = 12 and takes 90 -> [12, 102].
    Case {
        name: "a precedence waits for finish plus wait",
        skills,
        jobs: r#"{"id": "f1", "task": "fetch"}, {"id": "w1", "task": "weld"}"#,
        precedence: r#"{"before": "f1", "after": "w1", "wait": 7}"#,
        schedule: r#"{"version": 1, "agents": {"robo": ["f1"], "ann": ["w1"]}}"#,
        expected: &[("f1", 0.0, 5.0), ("w1", 12.0, 102.0)],
    },
    Case {
        name: "a cross-agent precedence makes an agent wait",
        skills,
        jobs: HANDOVER_JOBS,
        precedence: HANDOVER_PRECEDENCE,
        schedule: HANDOVER_SCHEDULE,
        expected: HANDOVER_TIMES,
    },
    // w1: p = 0 mean 90 above max 80 -> 80 -> [0, 80].
    // w2: p = 1 mean 70 below min 75 -> 75 -> [80, 155] (the clamp does not change p).
    // w3: p = 2 mean 60 inside [50, 65] -> 60 -> [155, 215].
    // g1: mean 10 below min 12 -> 12 -> [215, 227].
    Case {
        name: "durations are clamped to min and max",
        skills,
        jobs: r#"{"id": "w1", "task": "weld", "max": 80},
                 {"id": "w2", "task": "weld", "min": 75},
                 {"id": "w3", "task": "weld", "min": 50, "max": 65},
                 {"id": "g1", "task": "glue", "min": 12, "max": 12.5}"#,
        precedence: "",
        schedule: r#"{"version": 1, "agents": {"ann": ["w1", "w2", "w3", "g1"]}}"#,
        expected: &[
            ("w1", 0.0, 80.0),
            ("w2", 80.0, 155.0),
            ("w3", 155.0, 215.0),
            ("g1", 215.0, 227.0),
        ],
    },
];

#[test]
fn hand_computed_timings() {
    for case in CASES {
        let p = problem(&(case.skills)(), case.jobs, case.precedence, "");
        check(case.name, &p, case.schedule, case.expected);
    }
}

#[test]
fn the_latest_release_decides_the_start() {
    // f1 [0, 5], f2 [5, 10], g1 [0, 10] whatever the precedences; w1 (90)
    // starts at the latest of its releases and ann's free time, 10.
    let cases = [
        // Releases f1 + 2 = 7 and f2 + 1 = 11: w1 starts at max(10, 7, 11) = 11.
        (
            "a precedence wins",
            r#"{"before": "f1", "after": "w1", "wait": 2}, {"before": "f2", "after": "w1", "wait": 1}"#,
            (11.0, 101.0),
        ),
        // Releases f1 + 30 = 35 and f2 + 0 = 10: the earlier precedence wins
        // although it is listed first.
        (
            "the earlier precedence wins",
            r#"{"before": "f1", "after": "w1", "wait": 30}, {"before": "f2", "after": "w1"}"#,
            (35.0, 125.0),
        ),
        // Releases f1 + 1 = 6 and f2 + 0 = 10, but ann is busy with g1 until
        // 10 (and a wait of 0 releases at the finish).
        (
            "the agent wins",
            r#"{"before": "f1", "after": "w1", "wait": 1}, {"before": "f2", "after": "w1", "wait": 0}"#,
            (10.0, 100.0),
        ),
    ];
    for (case, precedence, (start, finish)) in cases {
        let p = problem(&skills(), RELEASE_JOBS, precedence, "");
        let expected = [
            ("f1", 0.0, 5.0),
            ("f2", 5.0, 10.0),
            ("g1", 0.0, 10.0),
            ("w1", start, finish),
        ];
        check(case, &p, RELEASE_SCHEDULE, &expected);
    }
}

#[test]
fn agents_missing_from_the_schedule_are_idle() {
    let p = problem(&skills(), TWO_WELDS, "", "");
    // bob and robo are idle; ann does both: [0, 90], [90, 160]. An empty
    // list is the same as a missing agent.
    for (case, schedule) in [
        (
            "missing",
            r#"{"version": 1, "agents": {"ann": ["w1", "w2"]}}"#,
        ),
        (
            "empty lists",
            r#"{"version": 1, "agents": {"bob": [], "ann": ["w1", "w2"], "robo": []}}"#,
        ),
    ] {
        check(
            case,
            &p,
            schedule,
            &[("w1", 0.0, 90.0), ("w2", 90.0, 160.0)],
        );
    }
}

#[test]
fn min_equal_to_max_pins_a_noisy_duration() {
    let skills =
        r#"{"agent": "ann", "task": "paint", "c": 30, "k": 0, "beta": 0, "sd": 10}"#.to_string();
    let p = problem(
        &skills,
        r#"{"id": "p1", "task": "paint", "min": 42, "max": 42}, {"id": "p2", "task": "paint"}"#,
        "",
        "",
    );
    // p1: clamp(N(30, 10^2), 42, 42) is 42 whatever the noise -> [0, 42].
    // p2: N(30, 10^2) clamped below at 0 has mean 30 + 0.0038 -> [42, 72.0038];
    // check it separately with the right tolerance.
    let (problem, plan) = compile(&p, r#"{"version": 1, "agents": {"ann": ["p1", "p2"]}}"#);
    let timing = plan.expected_timing();
    let p1 = problem.job_by_name("p1").unwrap().index();
    let p2 = problem.job_by_name("p2").unwrap().index();
    assert_close(timing.start[p1], 0.0, "start(p1)");
    assert_close(timing.finish[p1], 42.0, "finish(p1)");
    assert_close(timing.start[p2], 42.0, "start(p2)");
    // E[max(X, 0)] - 30 = 10 * (phi(3) - 3 * Phi(-3)) = 10 * (0.00443185 - 0.00404969) = 0.0038215.
    let excess = timing.finish[p2] - 72.0;
    assert!(
        (excess - 0.003_821_4).abs() < 1e-6,
        "finish(p2) = 72 + {excess}"
    );
}

#[test]
fn an_empty_problem_has_makespan_zero() {
    let p = problem(&skills(), "", "", "");
    let timing = check(
        "an empty problem",
        &p,
        r#"{"version": 1, "agents": {}}"#,
        &[],
    );
    assert_eq!(timing.makespan, 0.0);
    assert!(timing.deadline_slack.is_empty());
}

/// The handover problem with one deadline of each kind met, missed and tight.
fn handover_with_deadlines() -> String {
    problem(
        &skills(),
        HANDOVER_JOBS,
        HANDOVER_PRECEDENCE,
        r#"{"job": "w2", "by": 200},
           {"job": "f2", "by": 99},
           {"from": "w1", "to": "w2", "within": 150},
           {"from": "f1", "to": "w1", "within": 95}"#,
    )
}

#[test]
fn deadline_slack_is_by_minus_finish_and_within_minus_window() {
    let p = handover_with_deadlines();
    let timing = check("the handover", &p, HANDOVER_SCHEDULE, HANDOVER_TIMES);
    // by - finish(w2) = 200 - 170 = 30.
    // by - finish(f2) = 99 - 100 = -1 (missed).
    // within - (finish(w2) - start(w1)) = 150 - (170 - 5) = -15 (missed).
    // within - (finish(w1) - start(f1)) = 95 - (95 - 0) = 0 (met exactly).
    let want = [30.0, -1.0, -15.0, 0.0];
    assert_eq!(timing.deadline_slack.len(), want.len());
    for (i, (&got, &want)) in timing.deadline_slack.iter().zip(&want).enumerate() {
        assert_close(got, want, &format!("slack of deadline {i}"));
    }
    // The last slack involves only integer durations, so it is exactly zero.
    assert_eq!(timing.deadline_slack[3], 0.0);

    // The deterministic evaluation turns the signs into misses; zero slack is met.
    let (problem, plan) = compile(&p, HANDOVER_SCHEDULE);
    let eval = evaluate_mean(&problem, &plan);
    let missed: Vec<f64> = eval.deadlines.iter().map(|d| d.p_miss).collect();
    assert_eq!(missed, [0.0, 1.0, 1.0, 0.0]);
    assert!(!eval.robust);
    assert_close(eval.makespan.mean, 170.0, "mean makespan");
}

#[test]
fn montecarlo_without_noise_is_the_deterministic_timing() {
    let p = handover_with_deadlines();
    let (problem, plan) = compile(&p, HANDOVER_SCHEDULE);
    let timing = plan.expected_timing();
    let eval = evaluate_montecarlo(
        &problem,
        &plan,
        MonteCarlo {
            samples: 1000,
            seed: 1,
        },
    );
    // Every sample draws no noise, so every sampled makespan is bit-for-bit the
    // deterministic one; the mean of 1000 equal numbers may differ by rounding.
    assert_close(timing.makespan, 170.0, "deterministic makespan");
    assert_eq!(eval.makespan.quantile, timing.makespan);
    for point in &eval.quantiles {
        assert_eq!(point.makespan, timing.makespan, "quantile {}", point.p);
    }
    assert!((eval.makespan.mean - timing.makespan).abs() <= 1e-12 * timing.makespan);
    assert!(
        eval.makespan.sd <= 1e-12 * timing.makespan,
        "sd {}",
        eval.makespan.sd
    );
    // Misses are certain exactly where the deterministic slack is negative.
    let missed: Vec<f64> = eval.deadlines.iter().map(|d| d.p_miss).collect();
    assert_eq!(missed, [0.0, 1.0, 1.0, 0.0]);
    assert_eq!(eval.p_all_met, Some(0.0));
    assert!(!eval.robust);
    assert_eq!(eval.samples, Some(1000));
}

#[test]
fn montecarlo_without_noise_and_with_deadlines_met_is_certain() {
    // Same problem with only the deadlines that are met (one of them exactly).
    let p = problem(
        &skills(),
        HANDOVER_JOBS,
        HANDOVER_PRECEDENCE,
        r#"{"job": "w2", "by": 200}, {"from": "f1", "to": "w1", "within": 95}"#,
    );
    let (problem, plan) = compile(&p, HANDOVER_SCHEDULE);
    let eval = evaluate_montecarlo(
        &problem,
        &plan,
        MonteCarlo {
            samples: 1000,
            seed: 1,
        },
    );
    assert_eq!(eval.p_all_met, Some(1.0));
    assert!(eval.deadlines.iter().all(|d| d.p_miss == 0.0 && d.met));
    assert!(eval.robust);
}
