//! Helpers shared by the library's integration tests: compiling a problem and
//! schedule from JSON, the problems several test files are built on, and
//! reading an estimate. Each test file uses only some of them.
#![allow(dead_code)]

use proficio::evaluation::Estimate;
use proficio::normal::{cdf, pdf};
use proficio::{Plan, Problem, Schedule};

/// Parses a problem and a schedule for it and builds their plan.
pub fn compile(problem_json: &str, schedule_json: &str) -> (Problem, Plan) {
    let problem = Problem::from_json(problem_json).expect("valid problem");
    let schedule = Schedule::from_json(&problem, schedule_json).expect("valid schedule");
    let plan = Plan::new(&problem, &schedule);
    (problem, plan)
}

/// The estimate's makespan quantile at level `p` (which it must report).
pub fn quantile_at(estimate: &Estimate, p: f64) -> f64 {
    estimate
        .quantiles
        .iter()
        .find(|q| (q.p - p).abs() < 1e-12)
        .unwrap_or_else(|| panic!("no reported quantile at {p}"))
        .makespan
}

/// A generated problem of `jobs` jobs on 3 agents, the generator's defaults
/// otherwise.
pub fn generated_problem(jobs: usize, seed: u64) -> Problem {
    proficio::generate::generated_problem(jobs, 3, seed)
}

/// A problem of two people, ann and bob, and a robot, robo, with the given
/// skills, jobs, precedences and deadlines (the items of each JSON list).
pub fn people_and_robot(skills: &str, jobs: &str, precedence: &str, deadlines: &str) -> String {
    format!(
        r#"{{
          "version": 1,
          "agents": [{{"id": "ann", "kind": "human"}}, {{"id": "bob", "kind": "human"}},
                     {{"id": "robo", "kind": "robot"}}],
          "skills": [{skills}],
          "jobs": [{jobs}],
          "precedence": [{precedence}],
          "deadlines": [{deadlines}]
        }}"#
    )
}

/// Two agents of `kind` without learning: ann does a1, of duration `a`
/// (mean, sd), and bob b1, of duration `b`. `rest` adds top-level fields
/// (such as `, "precedence": [...]`).
pub fn ann_and_bob(kind: &str, a: (f64, f64), b: (f64, f64), rest: &str) -> (Problem, Plan) {
    let ((a_mean, a_sd), (b_mean, b_sd)) = (a, b);
    compile(
        &format!(
            r#"{{
              "version": 1,
              "agents": [{{"id": "ann", "kind": "{kind}"}}, {{"id": "bob", "kind": "{kind}"}}],
              "skills": [
                {{"agent": "ann", "task": "a", "c": {a_mean}, "k": 0, "beta": 0, "sd": {a_sd}}},
                {{"agent": "bob", "task": "b", "c": {b_mean}, "k": 0, "beta": 0, "sd": {b_sd}}}
              ],
              "jobs": [{{"id": "a1", "task": "a"}}, {{"id": "b1", "task": "b"}}]{rest}
            }}"#
        ),
        r#"{"version": 1, "agents": {"ann": ["a1"], "bob": ["b1"]}}"#,
    )
}

/// The chain on one agent: ann welds (learning: 60 + 60 e^{-p/2}, sd 8) and
/// glues (100, sd 5), alternating w1 g1 w2 g2 w3, under the given deadlines
/// (the items of the JSON list). `fields` adds top-level fields (such as
/// `"risk": 0.3,`) and `last_weld` fields of w3 (such as `, "min": 0`).
pub fn weld_glue_chain(fields: &str, last_weld: &str, deadlines: &str) -> (Problem, Plan) {
    let problem_json = format!(
        r#"{{
          "version": 1,
          {fields}
          "agents": [{{"id": "ann", "kind": "human"}}],
          "skills": [
            {{"agent": "ann", "task": "weld", "c": 60, "k": 60, "beta": 0.5, "sd": 8}},
            {{"agent": "ann", "task": "glue", "c": 100, "k": 0, "beta": 0, "sd": 5}}
          ],
          "jobs": [
            {{"id": "w1", "task": "weld"}}, {{"id": "g1", "task": "glue"}},
            {{"id": "w2", "task": "weld"}}, {{"id": "g2", "task": "glue"}},
            {{"id": "w3", "task": "weld"{last_weld}}}
          ],
          "deadlines": [{deadlines}]
        }}"#
    );
    compile(
        &problem_json,
        r#"{"version": 1, "agents": {"ann": ["w1", "g1", "w2", "g2", "w3"]}}"#,
    )
}

/// Clark's exact mean and sd of the max of two independent normals
/// N(`m1`, `s1`^2) and N(`m2`, `s2`^2): with theta = sqrt(s1^2 + s2^2) and
/// alpha = (m1 - m2) / theta,
/// E[M]   = m1 Phi(alpha) + m2 Phi(-alpha) + theta phi(alpha),
/// E[M^2] = (m1^2 + s1^2) Phi(alpha) + (m2^2 + s2^2) Phi(-alpha) + (m1 + m2) theta phi(alpha).
pub fn max_of_two_normals(m1: f64, s1: f64, m2: f64, s2: f64) -> (f64, f64) {
    let theta = (s1 * s1 + s2 * s2).sqrt();
    let alpha = (m1 - m2) / theta;
    let mean = m1 * cdf(alpha) + m2 * cdf(-alpha) + theta * pdf(alpha);
    let second = (m1 * m1 + s1 * s1) * cdf(alpha)
        + (m2 * m2 + s2 * s2) * cdf(-alpha)
        + (m1 + m2) * theta * pdf(alpha);
    (mean, (second - mean * mean).sqrt())
}
