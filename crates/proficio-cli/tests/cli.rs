//! Integration tests of the `proficio` binary: exit statuses, messages that
//! name the file and the place, determinism, and the shape of the output.
//!
//! Every bad-input case starts from the valid example `examples/lego-cell.json`
//! (and its schedule) and changes one thing, so that the message under test is
//! the only thing wrong with the file.

use crate::common;

use std::io::{Read, Write};
use std::path::PathBuf;
use std::process::{Output, Stdio};

use serde_json::{Value, json};
use tempfile::TempDir;

use common::{
    LEGO_PATH, LEGO_SCHEDULE_PATH, assert_status, describe, proficio, run_in, stderr, stdout,
};

const LEGO: &str = include_str!("../../../examples/lego-cell.json");
const LEGO_SCHEDULE: &str = include_str!("../../../examples/lego-cell.schedule.json");

/// Name of the file that the `rejects*` helpers write; every message must contain it.
const BAD_PROBLEM: &str = "bad-problem.json";
const BAD_SCHEDULE: &str = "bad-schedule.json";
const BAD_OBSERVATIONS: &str = "bad-observations.json";

// ---------------------------------------------------------------- helpers

/// Runs `proficio ARGS` with `input` on standard input.
fn run_with_stdin(args: &[&str], input: &[u8]) -> Output {
    let mut child = proficio()
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let mut stdin = child.stdin.take().expect("stdin is piped");
    let input = input.to_vec();
    // Write on another thread so that a large input cannot dead-lock against a full stdout pipe.
    let writer = std::thread::spawn(move || {
        let _ = stdin.write_all(&input);
    });
    let output = child.wait_with_output().expect("the binary finishes");
    writer.join().expect("the writer thread finishes");
    output
}

/// Asserts exit status 2, no panic, and that stderr names `file` and contains
/// every fragment; failures name `case`.
fn assert_invalid(case: &str, output: &Output, file: &str, fragments: &[&str]) {
    let err = stderr(output);
    assert!(
        !err.contains("panicked"),
        "{case}: the binary panicked\n{}",
        describe(output)
    );
    assert_eq!(
        output.status.code(),
        Some(2),
        "{case}: expected exit status 2\n{}",
        describe(output)
    );
    let mut expected = vec![file];
    expected.extend_from_slice(fragments);
    let missing: Vec<&&str> = expected.iter().filter(|f| !err.contains(**f)).collect();
    assert!(
        missing.is_empty(),
        "{case}: stderr lacks {missing:?}\nexpected fragments: {expected:?}\nactual stderr:\n{err}"
    );
}

fn lego() -> Value {
    serde_json::from_str(LEGO).expect("the example problem is JSON")
}

fn lego_schedule() -> Value {
    serde_json::from_str(LEGO_SCHEDULE).expect("the example schedule is JSON")
}

/// The example problem with one change.
fn lego_with(change: impl FnOnce(&mut Value)) -> String {
    let mut value = lego();
    change(&mut value);
    serde_json::to_string_pretty(&value).expect("a value serialises")
}

/// The example schedule with one change.
fn schedule_with(change: impl FnOnce(&mut Value)) -> String {
    let mut value = lego_schedule();
    change(&mut value);
    serde_json::to_string_pretty(&value).expect("a value serialises")
}

fn write(dir: &TempDir, name: &str, text: &str) -> PathBuf {
    let path = dir.path().join(name);
    std::fs::write(&path, text).expect("the temporary file is written");
    path
}

/// A bad-input case: its name (failures name it), the text of the file, and
/// the fragments that the message must contain.
type Case = (&'static str, String, &'static [&'static str]);

/// `proficio validate bad-problem.json` exits 2 and names the file and every fragment.
fn rejects(case: &str, problem_text: &str, expected_fragments: &[&str]) {
    let dir = TempDir::new().expect("a temporary directory");
    write(&dir, BAD_PROBLEM, problem_text);
    let output = run_in(dir.path(), &["validate", BAD_PROBLEM]);
    assert_invalid(case, &output, BAD_PROBLEM, expected_fragments);
}

/// [`rejects`] for every case.
fn rejects_each(cases: &[Case]) {
    for (case, problem_text, fragments) in cases {
        rejects(case, problem_text, fragments);
    }
}

/// Both `validate PROBLEM SCHEDULE` and `evaluate PROBLEM SCHEDULE --method mean`
/// reject the schedule with exit 2, naming the schedule file and every fragment.
fn schedule_rejected_for(
    case: &str,
    problem_text: &str,
    schedule_text: &str,
    expected_fragments: &[&str],
) {
    let dir = TempDir::new().expect("a temporary directory");
    write(&dir, "problem.json", problem_text);
    write(&dir, BAD_SCHEDULE, schedule_text);
    let validate = run_in(dir.path(), &["validate", "problem.json", BAD_SCHEDULE]);
    assert_invalid(case, &validate, BAD_SCHEDULE, expected_fragments);
    assert!(
        stdout(&validate).contains("problem.json: valid problem"),
        "{case}: the problem itself is valid\n{}",
        describe(&validate)
    );
    let evaluate = run_in(
        dir.path(),
        &["evaluate", "problem.json", BAD_SCHEDULE, "--method=mean"],
    );
    assert_invalid(case, &evaluate, BAD_SCHEDULE, expected_fragments);
    assert!(
        evaluate.stdout.is_empty(),
        "{case}: no evaluation for an invalid schedule\n{}",
        describe(&evaluate)
    );
}

/// `proficio validate lego.json bad-observations.json` exits 2 and names the file and fragments.
fn observations_rejected(case: &str, observations: &Value, expected_fragments: &[&str]) {
    let dir = TempDir::new().expect("a temporary directory");
    write(&dir, "problem.json", LEGO);
    let text = json!({"version": 1, "observations": observations}).to_string();
    write(&dir, BAD_OBSERVATIONS, &text);
    let output = run_in(dir.path(), &["validate", "problem.json", BAD_OBSERVATIONS]);
    assert_invalid(case, &output, BAD_OBSERVATIONS, expected_fragments);
}

fn parse_json(output: &Output) -> Value {
    serde_json::from_slice(&output.stdout)
        .unwrap_or_else(|e| panic!("stdout is not JSON ({e})\n{}", describe(output)))
}

fn number(value: &Value, pointer: &str) -> f64 {
    value
        .pointer(pointer)
        .and_then(Value::as_f64)
        .unwrap_or_else(|| panic!("{pointer} is not a number in {value:#}"))
}

fn job_names() -> Vec<String> {
    lego()["jobs"]
        .as_array()
        .expect("jobs is a list")
        .iter()
        .map(|j| j["id"].as_str().expect("a job id").to_string())
        .collect()
}

fn agent_names() -> Vec<String> {
    lego()["agents"]
        .as_array()
        .expect("agents is a list")
        .iter()
        .map(|a| a["id"].as_str().expect("an agent id").to_string())
        .collect()
}

// ---------------------------------------------------------------- the helpers themselves

#[test]
fn the_examples_are_valid() {
    let dir = TempDir::new().unwrap();
    let output = run_in(dir.path(), &["validate", LEGO_PATH, LEGO_SCHEDULE_PATH]);
    assert_status(&output, 0);
    let out = stdout(&output);
    assert!(out.contains("valid problem"), "{}", describe(&output));
    assert!(out.contains("valid schedule"), "{}", describe(&output));
    // The round trip through serde_json::Value that every case below uses keeps the file valid.
    write(&dir, "p.json", &lego_with(|_| {}));
    write(&dir, "s.json", &schedule_with(|_| {}));
    assert_status(&run_in(dir.path(), &["validate", "p.json", "s.json"]), 0);
}

// ---------------------------------------------------------------- problems: JSON syntax

#[test]
fn problems_that_are_not_json_objects() {
    let half = &LEGO[..LEGO.len() / 2];
    rejects_each(&[
        (
            "malformed_json",
            "{\"version\": 1,, \"agents\": []}".to_string(),
            &["line 1, column", "invalid JSON"],
        ),
        ("truncated_json", half.to_string(), &["invalid JSON", "EOF"]),
        ("empty_file", String::new(), &["empty"]),
        (
            "whitespace_only_file",
            " \n\t\r\n  ".to_string(),
            &["empty"],
        ),
        (
            "top_level_not_an_object",
            "[1, 2, 3]".to_string(),
            &["top level", "expected a JSON object"],
        ),
    ]);
}

// ---------------------------------------------------------------- problems: version and fields

#[test]
fn problems_with_a_bad_version_or_field() {
    rejects_each(&[
        (
            "version_two",
            lego_with(|p| p["version"] = json!(2)),
            &["version", "unsupported format version 2"],
        ),
        (
            "version_as_a_string",
            lego_with(|p| p["version"] = json!("1")),
            &["version", "unsupported format version \"1\""],
        ),
        (
            "missing_version",
            lego_with(|p| {
                p.as_object_mut().unwrap().remove("version");
            }),
            &["missing field `version`"],
        ),
        (
            "unknown_top_level_field",
            lego_with(|p| p["colour"] = json!("red")),
            &["colour", "unknown field `colour`"],
        ),
        (
            "unknown_field_in_a_job",
            lego_with(|p| p["jobs"][3]["colour"] = json!("red")),
            &["jobs[3]", "unknown field `colour`"],
        ),
        (
            "unknown_field_in_an_agent",
            lego_with(|p| p["agents"][1]["age"] = json!(40)),
            &["agents[1]", "unknown field `age`"],
        ),
        (
            "unknown_field_in_a_precedence",
            lego_with(|p| p["precedence"][2]["lag"] = json!(3)),
            &["precedence[2]", "unknown field `lag`"],
        ),
        (
            "unknown_field_in_a_deadline",
            lego_with(|p| p["deadlines"][0]["soft"] = json!(true)),
            &["deadlines[0]", "unknown field `soft`"],
        ),
        (
            "wrong_type_string_for_a_number",
            lego_with(|p| p["skills"][0]["c"] = json!("fast")),
            &["skills[0].c", "invalid type: string \"fast\""],
        ),
        (
            "wrong_type_number_for_an_id",
            lego_with(|p| p["jobs"][4]["id"] = json!(7)),
            &["jobs[4].id", "invalid type: integer `7`"],
        ),
        (
            "wrong_agent_kind",
            lego_with(|p| p["agents"][2]["kind"] = json!("cyborg")),
            &["agents[2].kind", "unknown variant `cyborg`"],
        ),
    ]);
}

#[test]
fn an_extra_field_in_a_skill_is_allowed() {
    // Skills are extensible (FORMAT.md): the contrast to the cases above.
    let dir = TempDir::new().unwrap();
    write(
        &dir,
        "p.json",
        &lego_with(|p| p["skills"][0]["covariance"] = json!([[1.0, 0.0], [0.0, 1.0]])),
    );
    assert_status(&run_in(dir.path(), &["validate", "p.json"]), 0);
}

// ---------------------------------------------------------------- problems: ids and references

#[test]
fn problems_with_a_bad_id_or_reference() {
    rejects_each(&[
        (
            "duplicate_agent_id",
            lego_with(|p| p["agents"][1]["id"] = json!("alex")),
            &["agents[1].id", "duplicate agent id `alex`", "agents[0]"],
        ),
        (
            "duplicate_job_id",
            lego_with(|p| p["jobs"][2]["id"] = json!("fetch-car#1")),
            &["jobs[2].id", "duplicate job id `fetch-car#1`", "jobs[0]"],
        ),
        (
            "empty_job_id",
            lego_with(|p| p["jobs"][5]["id"] = json!("")),
            &["jobs[5].id", "non-empty"],
        ),
        (
            "duplicate_skill",
            lego_with(|p| {
                let skills = p["skills"].as_array_mut().unwrap();
                let mut copy = skills[1].clone();
                copy["c"] = json!(70.0);
                skills.push(copy);
            }),
            &[
                "skills[18]",
                "duplicate skill",
                "alex",
                "build-boat",
                "skills[1]",
            ],
        ),
        (
            "skill_for_an_unknown_agent",
            lego_with(|p| p["skills"][7]["agent"] = json!("bob")),
            &["skills[7].agent", "unknown agent `bob`"],
        ),
        (
            "precedence_with_an_unknown_job",
            lego_with(|p| p["precedence"][2]["before"] = json!("fetch-ufo#1")),
            &["precedence[2].before", "unknown job `fetch-ufo#1`"],
        ),
        (
            "deadline_with_an_unknown_job",
            lego_with(|p| p["deadlines"][0]["job"] = json!("build-ufo#1")),
            &["deadlines[0].job", "unknown job `build-ufo#1`"],
        ),
        (
            "relative_deadline_with_an_unknown_job",
            lego_with(|p| {
                p["deadlines"]
                    .as_array_mut()
                    .unwrap()
                    .push(json!({"from": "fetch-car#1", "to": "build-ufo#1", "within": 100.0}));
            }),
            &["deadlines[1].to", "unknown job `build-ufo#1`"],
        ),
        (
            "job_whose_task_no_agent_can_do",
            lego_with(|p| p["jobs"][3]["task"] = json!("paint-boat")),
            &[
                "jobs[3].task",
                "no agent is skilled for task `paint-boat`",
                "build-boat#1",
            ],
        ),
    ]);
}

// ---------------------------------------------------------------- problems: numbers

#[test]
fn problems_with_a_number_out_of_range() {
    let text = lego_with(|_| {});
    let needle = "\"c\": 74.0";
    assert!(text.contains(needle), "the example has {needle}");
    rejects_each(&[
        (
            "negative_c",
            lego_with(|p| p["skills"][2]["c"] = json!(-1.0)),
            &["skills[2].c", "-1 is out of range"],
        ),
        (
            "negative_sd",
            lego_with(|p| p["skills"][4]["sd"] = json!(-0.5)),
            &["skills[4].sd", "-0.5 is out of range"],
        ),
        (
            "negative_wait",
            lego_with(|p| p["precedence"][1]["wait"] = json!(-3.0)),
            &["precedence[1].wait", "-3 is out of range"],
        ),
        (
            "negative_min",
            lego_with(|p| p["jobs"][1]["min"] = json!(-20.0)),
            &["jobs[1].min", "-20 is out of range"],
        ),
        (
            "negative_deadline",
            lego_with(|p| p["deadlines"][0]["by"] = json!(-1.0)),
            &["deadlines[0].by", "out of range"],
        ),
        (
            "negative_practice",
            lego_with(|p| p["skills"][0]["practice"] = json!(-1)),
            &["skills[0].practice", "invalid value"],
        ),
        (
            "number_too_large_for_f64",
            text.replacen(needle, "\"c\": 1e999", 1),
            &["line ", "column", "number out of range"],
        ),
        (
            "risk_zero",
            lego_with(|p| p["risk"] = json!(0.0)),
            &["risk", "strictly between 0 and 1"],
        ),
        (
            "risk_one",
            lego_with(|p| p["risk"] = json!(1.0)),
            &["risk", "strictly between 0 and 1"],
        ),
        (
            "risk_one_and_a_half",
            lego_with(|p| p["risk"] = json!(1.5)),
            &["risk", "1.5 is out of range", "strictly between 0 and 1"],
        ),
        (
            "min_above_max",
            lego_with(|p| {
                p["jobs"][1]["min"] = json!(500.0);
                p["jobs"][1]["max"] = json!(100.0);
            }),
            &["jobs[1]", "min (500) exceeds max (100)", "build-car#1"],
        ),
        // skills[12] is sawyer's fetch-car: k = 0 already.
        (
            "c_plus_k_zero",
            lego_with(|p| p["skills"][12]["c"] = json!(0.0)),
            &["skills[12]", "c + k must be positive"],
        ),
    ]);
}

// ---------------------------------------------------------------- problems: precedence graph and deadlines

#[test]
fn problems_with_a_bad_precedence_graph_or_deadline() {
    rejects_each(&[
        // fetch-car#1 -> build-car#1 is in the example; close the loop through fetch-boat#1.
        (
            "precedence_cycle_of_three_jobs",
            lego_with(|p| {
                let list = p["precedence"].as_array_mut().unwrap();
                list.push(json!({"before": "build-car#1", "after": "fetch-boat#1"}));
                list.push(json!({"before": "fetch-boat#1", "after": "fetch-car#1", "wait": 1.0}));
            }),
            &[
                "precedence",
                "cycle",
                "`fetch-car#1`",
                "`build-car#1`",
                "`fetch-boat#1`",
            ],
        ),
        (
            "self_precedence",
            lego_with(|p| {
                p["precedence"]
                    .as_array_mut()
                    .unwrap()
                    .push(json!({"before": "build-car#1", "after": "build-car#1"}));
            }),
            &["precedence", "cycle", "`build-car#1`"],
        ),
        (
            "deadline_with_job_and_within",
            lego_with(|p| p["deadlines"][0] = json!({"job": "build-car#1", "within": 300.0})),
            &["deadlines[0]", "either absolute", "relative"],
        ),
        (
            "deadline_with_all_fields",
            lego_with(|p| {
                p["deadlines"][0] = json!({
                    "job": "build-car#1", "by": 400.0,
                    "from": "fetch-car#1", "to": "build-car#1", "within": 300.0
                });
            }),
            &["deadlines[0]", "either absolute"],
        ),
        (
            "deadline_without_fields",
            lego_with(|p| p["deadlines"][0] = json!({})),
            &["deadlines[0]", "either absolute"],
        ),
    ]);
}

// ---------------------------------------------------------------- schedules

#[test]
fn bad_schedules() {
    let text = schedule_with(|_| {});
    // The same agent twice in the `agents` object. A JSON map keeps only one
    // of the two lists, so this must be reported rather than silently losing
    // jobs (`format::AgentLists` exists for exactly this). Both lists of alex
    // are complete, so keeping either one would pass every other check.
    let needle = "\"sam\": [";
    assert!(text.contains(needle), "the schedule lists sam");
    let doubled = text.replacen(
        needle,
        "\"alex\": [\"build-car#1\", \"build-plane#1\", \"build-tower#1\"],\n    \"sam\": [",
        1,
    );
    let cases: &[Case] = &[
        (
            "schedule_job_missing",
            schedule_with(|s| {
                s["agents"]["alex"].as_array_mut().unwrap().pop();
            }),
            &["agents", "job `build-tower#1` is in no agent's list"],
        ),
        // sam can build cars too, so only the repetition is wrong.
        (
            "schedule_job_listed_twice",
            schedule_with(|s| {
                s["agents"]["sam"]
                    .as_array_mut()
                    .unwrap()
                    .push(json!("build-car#1"));
            }),
            &[
                "agents.sam[3]",
                "job `build-car#1` is listed twice",
                "agents.alex[0]",
            ],
        ),
        (
            "schedule_job_on_an_agent_without_the_skill",
            schedule_with(|s| {
                s["agents"]["alex"].as_array_mut().unwrap().remove(0);
                s["agents"]["sawyer"]
                    .as_array_mut()
                    .unwrap()
                    .push(json!("build-car#1"));
            }),
            &[
                "agents.sawyer[6]",
                "agent `sawyer` has no skill for task `build-car` of job `build-car#1`",
            ],
        ),
        (
            "schedule_unknown_agent",
            schedule_with(|s| s["agents"]["bob"] = json!([])),
            &["agents.bob", "unknown agent `bob`"],
        ),
        (
            "schedule_unknown_job",
            schedule_with(|s| {
                s["agents"]["alex"]
                    .as_array_mut()
                    .unwrap()
                    .push(json!("build-ufo#1"));
            }),
            &["agents.alex[3]", "unknown job `build-ufo#1`"],
        ),
        (
            "schedule_with_unknown_top_level_field",
            schedule_with(|s| s["makespan"] = json!(3)),
            &["unknown field `makespan`"],
        ),
        (
            "schedule_wrong_version",
            schedule_with(|s| s["version"] = json!(2)),
            &["version", "unsupported format version 2"],
        ),
        (
            "schedule_truncated",
            text[..text.len() / 2].to_string(),
            &["invalid JSON"],
        ),
        (
            "schedule_same_agent_key_twice",
            doubled,
            &["duplicate key `alex`"],
        ),
    ];
    for (case, schedule, fragments) in cases {
        schedule_rejected_for(case, LEGO, schedule, fragments);
    }
}

/// An extra precedence `build-car#1 -> fetch-plane#1` is consistent with the
/// example's schedule (sawyer fetches the car first); with sawyer's fetch order
/// reversed, sawyer's order `fetch-plane#1, fetch-boat#1, fetch-car#1` and the
/// precedences `fetch-car#1 -> build-car#1 -> fetch-plane#1` form a cycle.
/// (With the example's precedences alone no order can conflict: every
/// precedence goes from a fetch to a build, and no agent does both.)
#[test]
fn schedule_order_contradicting_the_precedences() {
    let problem = lego_with(|p| {
        p["precedence"]
            .as_array_mut()
            .unwrap()
            .push(json!({"before": "build-car#1", "after": "fetch-plane#1"}));
    });
    let dir = TempDir::new().unwrap();
    write(&dir, "p.json", &problem);
    write(&dir, "s.json", LEGO_SCHEDULE);
    assert_status(&run_in(dir.path(), &["validate", "p.json", "s.json"]), 0);

    let reversed = schedule_with(|s| {
        s["agents"]["sawyer"].as_array_mut().unwrap().reverse();
    });
    schedule_rejected_for(
        "schedule_order_contradicting_the_precedences",
        &problem,
        &reversed,
        &[
            "agents",
            "contradict the precedences",
            "`fetch-plane#1`",
            "`fetch-boat#1`",
            "`fetch-car#1`",
            "`build-car#1`",
        ],
    );
}

// ---------------------------------------------------------------- observations

#[test]
fn observations_valid() {
    let dir = TempDir::new().unwrap();
    write(&dir, "problem.json", LEGO);
    let text = json!({"version": 1, "observations": [
        {"agent": "alex", "task": "build-car", "duration": 95.2},
        {"agent": "sawyer", "task": "fetch-car", "duration": 19.0}
    ]})
    .to_string();
    write(&dir, "obs.json", &text);
    let output = run_in(dir.path(), &["validate", "problem.json", "obs.json"]);
    assert_status(&output, 0);
    assert!(
        stdout(&output).contains("obs.json: valid observations"),
        "{}",
        describe(&output)
    );
}

#[test]
fn bad_observations() {
    let cases: &[(&str, Value, &[&str])] = &[
        (
            "observations_unknown_agent",
            json!([
                {"agent": "alex", "task": "build-car", "duration": 95.2},
                {"agent": "bob", "task": "build-car", "duration": 95.2}
            ]),
            &["observations[1].agent", "unknown agent `bob`"],
        ),
        (
            "observations_unknown_task",
            json!([{"agent": "alex", "task": "build-ufo", "duration": 95.2}]),
            &["observations[0].task", "unknown task `build-ufo`"],
        ),
        (
            "observations_agent_without_the_skill",
            json!([{"agent": "sawyer", "task": "build-car", "duration": 95.2}]),
            &[
                "observations[0]",
                "agent `sawyer` has no skill for task `build-car`",
            ],
        ),
        (
            "observations_zero_duration",
            json!([{"agent": "alex", "task": "build-car", "duration": 0.0}]),
            &["observations[0].duration", "out of range", "> 0"],
        ),
        (
            "observations_negative_duration",
            json!([
                {"agent": "alex", "task": "build-car", "duration": 90.0},
                {"agent": "alex", "task": "build-car", "duration": -4.0}
            ]),
            &["observations[1].duration", "-4 is out of range"],
        ),
        (
            "observations_unknown_field",
            json!([{"agent": "alex", "task": "build-car", "duration": 9.0, "when": "monday"}]),
            &["observations[0]", "unknown field `when`"],
        ),
    ];
    for (case, observations, fragments) in cases {
        observations_rejected(case, observations, fragments);
    }
}

// ---------------------------------------------------------------- files and stdin

#[test]
fn nonexistent_file() {
    let dir = TempDir::new().unwrap();
    let output = run_in(dir.path(), &["validate", "no-such-problem.json"]);
    assert_invalid(
        "nonexistent_file",
        &output,
        "no-such-problem.json",
        &["cannot read"],
    );
    let output = run_in(
        dir.path(),
        &[
            "evaluate",
            LEGO_PATH,
            "no-such-schedule.json",
            "--method=mean",
        ],
    );
    assert_invalid(
        "nonexistent_file",
        &output,
        "no-such-schedule.json",
        &["cannot read"],
    );
}

#[test]
fn every_invalid_file_is_reported() {
    let dir = TempDir::new().unwrap();
    write(&dir, "one.json", "");
    write(&dir, "two.json", &lego_with(|p| p["risk"] = json!(2.0)));
    let output = run_in(dir.path(), &["validate", "one.json", LEGO_PATH, "two.json"]);
    assert_invalid(
        "every_invalid_file_is_reported",
        &output,
        "one.json",
        &["two.json", "empty", "risk"],
    );
    assert!(
        stdout(&output).contains("valid problem"),
        "{}",
        describe(&output)
    );
}

#[test]
fn not_utf8() {
    let dir = TempDir::new().unwrap();
    std::fs::write(
        dir.path().join(BAD_PROBLEM),
        b"{\"version\": 1, \"x\": \"\xff\xfe\"}",
    )
    .unwrap();
    let output = run_in(dir.path(), &["validate", BAD_PROBLEM]);
    assert_invalid("not_utf8", &output, BAD_PROBLEM, &["UTF-8"]);
}

#[test]
fn dash_reads_stdin() {
    let output = run_with_stdin(&["validate", "-"], LEGO.as_bytes());
    assert_status(&output, 0);
    assert!(
        stdout(&output).contains("<stdin>: valid problem: 3 agents"),
        "{}",
        describe(&output)
    );

    let output = run_with_stdin(
        &["evaluate", "-", LEGO_SCHEDULE_PATH, "--method=mean"],
        LEGO.as_bytes(),
    );
    assert_status(&output, 0);
    assert_eq!(parse_json(&output)["method"], json!("mean"));
}

#[test]
fn invalid_stdin_is_named() {
    let output = run_with_stdin(&["validate", "-"], b"{\"version\": 1");
    assert_invalid(
        "invalid_stdin_is_named",
        &output,
        "<stdin>",
        &["invalid JSON"],
    );
}

#[test]
fn stdin_only_once() {
    let output = run_with_stdin(&["validate", "-", "-"], LEGO.as_bytes());
    assert_invalid("stdin_only_once", &output, "-", &["standard input"]);
}

// ---------------------------------------------------------------- flags

#[test]
fn evaluate_zero_samples() {
    let dir = TempDir::new().unwrap();
    let output = run_in(
        dir.path(),
        &[
            "evaluate",
            LEGO_PATH,
            LEGO_SCHEDULE_PATH,
            "--method=montecarlo",
            "--samples=0",
        ],
    );
    assert_invalid("evaluate_zero_samples", &output, "--samples", &["found 0"]);
    assert!(output.stdout.is_empty(), "{}", describe(&output));
}

#[test]
fn generate_zero_jobs() {
    let dir = TempDir::new().unwrap();
    let output = run_in(dir.path(), &["generate", "--jobs=0"]);
    assert_invalid("generate_zero_jobs", &output, "--jobs", &["at least 1"]);
    assert!(output.stdout.is_empty(), "{}", describe(&output));
}

#[test]
fn generate_zero_agents() {
    let dir = TempDir::new().unwrap();
    let output = run_in(dir.path(), &["generate", "--agents=0"]);
    assert_invalid("generate_zero_agents", &output, "--agents", &["at least 1"]);
}

#[test]
fn help_exits_zero() {
    let dir = TempDir::new().unwrap();
    let commands: [&[&str]; 6] = [
        &["--help"],
        &["help"],
        &["generate", "--help"],
        &["validate", "--help"],
        &["evaluate", "--help"],
        &["show", "--help"],
    ];
    for args in commands {
        let output = run_in(dir.path(), args);
        assert_status(&output, 0);
        assert!(
            stdout(&output).contains("Usage: proficio"),
            "{args:?}\n{}",
            describe(&output)
        );
    }
    let output = run_in(dir.path(), &["--version"]);
    assert_status(&output, 0);
}

#[test]
fn unknown_flag_exits_two() {
    let dir = TempDir::new().unwrap();
    let commands: [&[&str]; 5] = [
        &["--frobnicate"],
        &["validate", "--frobnicate", LEGO_PATH],
        &["evaluate", LEGO_PATH, LEGO_SCHEDULE_PATH, "--frobnicate"],
        &["evaluate", LEGO_PATH, LEGO_SCHEDULE_PATH, "--method=guess"],
        &["generate", "--jobs=many"],
    ];
    for args in commands {
        let output = run_in(dir.path(), args);
        assert_status(&output, 2);
        assert!(
            !stderr(&output).is_empty(),
            "{args:?} says why\n{}",
            describe(&output)
        );
    }
}

#[test]
fn no_subcommand_exits_two() {
    let dir = TempDir::new().unwrap();
    assert_status(&run_in(dir.path(), &[]), 2);
    assert_status(&run_in(dir.path(), &["validate"]), 2);
}

// ---------------------------------------------------------------- generate

fn generate(seed: u64) -> Output {
    let output = proficio()
        .args(["generate", "--jobs=100", "--agents=3", "--seed"])
        .arg(seed.to_string())
        .output()
        .expect("the binary runs");
    assert_status(&output, 0);
    output
}

#[test]
fn generated_problems_are_valid() {
    for seed in 1..=50 {
        let problem = generate(seed);
        let output = run_with_stdin(&["validate", "-"], &problem.stdout);
        assert_eq!(
            output.status.code(),
            Some(0),
            "seed {seed}: the generated problem is invalid\n{}",
            describe(&output)
        );
        assert!(
            stdout(&output).contains("<stdin>: valid problem: 3 agents, 25 tasks, 100 jobs"),
            "seed {seed}\n{}",
            describe(&output)
        );
    }
}

#[test]
fn generate_is_deterministic() {
    let a = generate(11);
    let b = generate(11);
    assert!(!a.stdout.is_empty());
    assert!(a.stdout == b.stdout, "the same seed gives the same file");
    let c = generate(12);
    assert!(a.stdout != c.stdout, "different seeds give different files");
}

// ---------------------------------------------------------------- evaluate

fn evaluate(args: &[&str], threads: Option<&str>) -> Output {
    let mut command = proficio();
    command
        .arg("evaluate")
        .arg(LEGO_PATH)
        .arg(LEGO_SCHEDULE_PATH);
    command.args(args);
    match threads {
        Some(n) => command.env("RAYON_NUM_THREADS", n),
        None => command.env_remove("RAYON_NUM_THREADS"),
    };
    let output = command.output().expect("the binary runs");
    assert_status(&output, 0);
    output
}

const MONTECARLO: [&str; 3] = ["--method=montecarlo", "--samples=20000", "--seed=3"];

#[test]
fn evaluate_montecarlo_output_has_the_format_fields() {
    let output = evaluate(&MONTECARLO, None);
    let value = parse_json(&output);
    assert_eq!(value["version"], json!(1), "{value:#}");
    assert_eq!(value["method"], json!("montecarlo"), "{value:#}");
    assert_eq!(value["risk"], json!(0.05), "{value:#}");
    let mean = number(&value, "/makespan/mean");
    let sd = number(&value, "/makespan/sd");
    let quantile = number(&value, "/makespan/quantile");
    // The example's expected makespan is a few hundred seconds, with real spread.
    assert!((300.0..700.0).contains(&mean), "{value:#}");
    assert!(sd > 0.0 && sd < mean, "{value:#}");
    assert!(
        quantile > mean,
        "the 95% quantile exceeds the mean: {value:#}"
    );
    let deadlines = value["deadlines"].as_array().expect("deadlines is a list");
    assert_eq!(deadlines.len(), 1, "{value:#}");
    let deadline = &deadlines[0];
    assert_eq!(deadline["index"], json!(0), "{value:#}");
    assert_eq!(number(deadline, "/risk"), 0.05, "{value:#}");
    let p_miss = number(deadline, "/p_miss");
    assert!((0.0..=1.0).contains(&p_miss), "{value:#}");
    let met = deadline["met"].as_bool().expect("met is a boolean");
    assert_eq!(met, p_miss <= 0.05, "{value:#}");
    assert_eq!(value["robust"].as_bool(), Some(met), "{value:#}");
    let p_all_met = number(&value, "/p_all_met");
    assert!((p_all_met - (1.0 - p_miss)).abs() < 1e-12, "{value:#}");
}

#[test]
fn evaluate_montecarlo_is_deterministic_across_runs_and_threads() {
    let first = evaluate(&MONTECARLO, None);
    let second = evaluate(&MONTECARLO, None);
    assert_eq!(stdout(&first), stdout(&second));
    let one = evaluate(&MONTECARLO, Some("1"));
    let two = evaluate(&MONTECARLO, Some("2"));
    assert_eq!(stdout(&one), stdout(&two));
    assert_eq!(stdout(&one), stdout(&first));
    let mut other_seed = MONTECARLO;
    other_seed[2] = "--seed=4";
    assert_ne!(stdout(&evaluate(&other_seed, None)), stdout(&first));
}

#[test]
fn evaluate_mean_has_no_spread() {
    let value = parse_json(&evaluate(&["--method=mean"], None));
    assert_eq!(value["method"], json!("mean"), "{value:#}");
    let mean = number(&value, "/makespan/mean");
    assert!(mean > 0.0, "{value:#}");
    assert_eq!(number(&value, "/makespan/sd"), 0.0, "{value:#}");
    assert_eq!(number(&value, "/makespan/quantile"), mean, "{value:#}");
    let p_miss = number(&value, "/deadlines/0/p_miss");
    assert!(p_miss == 0.0 || p_miss == 1.0, "{value:#}");
    // Expected durations give about the Monte Carlo mean.
    let mc = parse_json(&evaluate(&MONTECARLO, None));
    let mc_mean = number(&mc, "/makespan/mean");
    assert!(
        (mean - mc_mean).abs() < 0.1 * mc_mean,
        "mean {mean} vs Monte Carlo {mc_mean}"
    );
}

// ---------------------------------------------------------------- show

#[test]
fn show_names_every_job_and_agent() {
    let dir = TempDir::new().unwrap();
    let output = run_in(
        dir.path(),
        &["show", LEGO_PATH, LEGO_SCHEDULE_PATH, "--samples=1000"],
    );
    assert_status(&output, 0);
    let out = stdout(&output);
    for name in job_names().iter().chain(&agent_names()) {
        assert!(out.contains(name.as_str()), "show lacks `{name}`\n{out}");
    }
    assert!(out.contains("Monte Carlo (1000 samples"), "{out}");
}

#[test]
fn show_problem_alone() {
    let dir = TempDir::new().unwrap();
    let output = run_in(dir.path(), &["show", LEGO_PATH]);
    assert_status(&output, 0);
    let out = stdout(&output);
    for name in agent_names() {
        assert!(out.contains(&name), "show lacks `{name}`\n{out}");
    }
    assert!(!out.contains("Monte Carlo"), "{out}");
}

// ---------------------------------------------------------------- no panics

/// `practice` is a u32; at its largest, the repetition numbers that `show`
/// and `Plan::new` compute (`practice + n`, `+ 1`) must not overflow.
#[test]
fn largest_practice_does_not_panic() {
    let dir = TempDir::new().unwrap();
    let problem = json!({
        "version": 1,
        "agents": [{"id": "ann", "kind": "human"}],
        "skills": [{"agent": "ann", "task": "weld", "c": 50, "k": 30, "beta": 0.5, "sd": 1,
                    "practice": u32::MAX}],
        "jobs": [{"id": "w1", "task": "weld"}, {"id": "w2", "task": "weld"}]
    });
    write(&dir, "p.json", &problem.to_string());
    write(
        &dir,
        "s.json",
        &json!({"version": 1, "agents": {"ann": ["w1", "w2"]}}).to_string(),
    );
    assert_status(&run_in(dir.path(), &["validate", "p.json", "s.json"]), 0);
    for args in [
        &["evaluate", "p.json", "s.json", "--method=mean"][..],
        &["evaluate", "p.json", "s.json", "--samples=100"][..],
        &["show", "p.json", "s.json", "--samples=100"][..],
    ] {
        let output = run_in(dir.path(), args);
        assert!(
            output.status.code() != Some(101) && !stderr(&output).contains("panicked"),
            "{args:?} panicked\n{}",
            describe(&output)
        );
        assert_status(&output, 0);
    }
}

#[test]
fn closed_stdout_pipe_is_not_a_panic() {
    let mut child = proficio()
        .args(["generate", "--jobs=5000", "--seed=1"])
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let mut out = child.stdout.take().expect("stdout is piped");
    let mut first = [0u8; 10];
    out.read_exact(&mut first).expect("ten bytes of output");
    assert_eq!(&first[..1], b"{");
    drop(out);
    let output = child.wait_with_output().expect("the binary finishes");
    let err = stderr(&output);
    assert_ne!(output.status.code(), Some(101), "panicked:\n{err}");
    assert!(!err.contains("panicked"), "panicked:\n{err}");
    assert_eq!(
        output.status.code(),
        Some(0),
        "a closed pipe is not an error\n{err}"
    );
}

#[test]
fn evaluate_accepts_every_method_and_allocation() {
    let dir = TempDir::new().unwrap();
    let mut quantiles = Vec::new();
    for method in [
        "bound",
        "bound-paper",
        "grid-bound",
        "clark",
        "quadrature",
        "montecarlo",
        "mean",
    ] {
        for allocation in ["uniform", "optimized"] {
            let output = run_in(
                dir.path(),
                &[
                    "evaluate",
                    LEGO_PATH,
                    LEGO_SCHEDULE_PATH,
                    "--method",
                    method,
                    "--risk-allocation",
                    allocation,
                    "--samples=20000",
                ],
            );
            assert_status(&output, 0);
            let json: serde_json::Value = serde_json::from_str(&stdout(&output)).unwrap();
            assert_eq!(json["method"], method);
            assert_eq!(json["allocation"], allocation);
            for field in ["mean", "sd", "quantile"] {
                assert!(json["makespan"][field].is_number(), "{method}: {field}");
            }
            let d = &json["deadlines"][0];
            assert!(d["p_miss"].is_number() && d["risk"].is_number() && d["met"].is_boolean());
            assert!(json["robust"].is_boolean());
            if allocation == "uniform" {
                quantiles.push((method, json["makespan"]["quantile"].as_f64().unwrap()));
            }
        }
    }
    // The bounds are at least the Monte Carlo quantile (20000 samples: its
    // standard error here is about 0.5 s).
    let mc = quantiles
        .iter()
        .find(|(m, _)| *m == "montecarlo")
        .unwrap()
        .1;
    for (m, q) in &quantiles {
        if m.contains("bound") {
            assert!(*q >= mc - 1.5, "{m}: {q} below Monte Carlo {mc}");
        }
    }
}

#[test]
fn the_default_method_is_the_bound() {
    let dir = TempDir::new().unwrap();
    let output = run_in(dir.path(), &["evaluate", LEGO_PATH, LEGO_SCHEDULE_PATH]);
    assert_status(&output, 0);
    let json: serde_json::Value = serde_json::from_str(&stdout(&output)).unwrap();
    assert_eq!(json["method"], "bound");
}

#[test]
fn a_bad_grid_step_is_refused() {
    let dir = TempDir::new().unwrap();
    let output = run_in(
        dir.path(),
        &[
            "evaluate",
            LEGO_PATH,
            LEGO_SCHEDULE_PATH,
            "--method=quadrature",
            "--grid-step=0",
        ],
    );
    assert_status(&output, 2);
    assert!(stderr(&output).contains("--grid-step"));
}

#[test]
fn experiment_bound_writes_a_report() {
    let dir = TempDir::new().unwrap();
    let out = dir.path().join("report");
    let output = run_in(
        dir.path(),
        &[
            "experiment",
            "bound",
            "--out",
            out.to_str().unwrap(),
            "--problems=2",
            "--sizes=8,12",
            "--samples=2000",
            "--timing-ms=1",
        ],
    );
    assert_status(&output, 0);
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for section in [
        "Time per schedule",
        "Conservatism",
        "Coverage",
        "Risk allocation",
    ] {
        assert!(report.contains(section), "missing {section}");
    }
    for file in ["results.csv", "time.svg", "speedup.svg", "conservatism.svg"] {
        assert!(out.join(file).exists(), "missing {file}");
    }
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    // A header and one row per problem and method.
    assert_eq!(csv.lines().count(), 1 + 2 * 2 * 6);
}

// ---------------------------------------------------------------- evaluate at the edges

/// The LEGO cell with its risk replaced, written into `dir`.
fn lego_at_risk(dir: &TempDir, risk: f64) -> PathBuf {
    let text = lego_with(|problem| problem["risk"] = json!(risk));
    write(dir, &format!("lego-{risk}.json"), &text)
}

/// `proficio evaluate` of the LEGO cell's schedule at `risk`, with more arguments.
fn evaluate_at(dir: &TempDir, risk: f64, args: &[&str]) -> Output {
    let path = lego_at_risk(dir, risk);
    let mut all = vec!["evaluate", path.to_str().unwrap(), LEGO_SCHEDULE_PATH];
    all.extend_from_slice(args);
    run_in(dir.path(), &all)
}

/// [`evaluate_at`] that must succeed, parsed.
fn evaluated_at(dir: &TempDir, risk: f64, args: &[&str]) -> Value {
    let output = evaluate_at(dir, risk, args);
    assert_status(&output, 0);
    parse_json(&output)
}

/// The first report: `bound`'s `makespan.mean` was its dominating
/// Gaussian's mean (452 at risk 0.05, 470 at 1e-12, against a mean of 447.65).
/// Now it is an upper bound of the makespan's mean, the same at every risk,
/// and the Gaussian is `dominating_gaussian`.
#[test]
fn bound_reports_a_bound_of_the_makespan_mean_at_every_risk() {
    let dir = TempDir::new().unwrap();
    let mc = evaluated_at(&dir, 0.05, &["--method=montecarlo", "--samples=200000"]);
    let (mc_mean, se) = (
        number(&mc, "/makespan/mean"),
        number(&mc, "/makespan/mean_se"),
    );
    let mut means = Vec::new();
    let mut gaussian_means = Vec::new();
    for risk in [0.05, 1e-3, 1e-6, 1e-12] {
        let bound = evaluated_at(&dir, risk, &[]);
        let mean = number(&bound, "/makespan/mean");
        assert!(
            mean >= mc_mean - 3.0 * se && mean <= mc_mean * 1.01,
            "risk {risk}: bound {mean} against Monte Carlo {mc_mean} (se {se})"
        );
        means.push(mean);
        gaussian_means.push(number(&bound, "/dominating_gaussian/mean"));
    }
    assert!(means.windows(2).all(|w| w[0] == w[1]), "{means:?}");
    assert!(
        gaussian_means.windows(2).all(|w| w[0] < w[1]),
        "the dominating Gaussian widens as the risk falls: {gaussian_means:?}"
    );
}

/// The second report: at risk 1e-12 a million samples gave the largest
/// sample as the "quantile". It is `null` now, with the reason in the JSON and
/// on stderr, and the deadline never missed gets its upper confidence limit.
#[test]
fn montecarlo_beyond_its_resolution_says_so() {
    let dir = TempDir::new().unwrap();
    let output = evaluate_at(&dir, 1e-12, &["--method=montecarlo", "--samples=20000"]);
    assert_status(&output, 0);
    let value = parse_json(&output);
    assert!(value["makespan"]["quantile"].is_null(), "{value:#}");
    let reason = value["makespan"]["quantile_reason"]
        .as_str()
        .unwrap_or_else(|| panic!("a reason: {value:#}"));
    assert!(reason.contains("samples above it"), "{reason}");
    assert!(stderr(&output).contains(reason), "{}", describe(&output));
    let p_miss = number(&value, "/deadlines/0/p_miss");
    assert!(p_miss > 0.0, "{value:#}");
    assert_eq!(value["resolution"]["confidence"], json!(0.95), "{value:#}");
    assert_eq!(
        value["resolution"]["p_miss_upper_limits"],
        json!([0]),
        "{value:#}"
    );
}

/// A chain of `jobs` jobs alternating between a person and a robot, written
/// into `dir` as `chain.json` and `chain.schedule.json`.
fn long_chain(dir: &TempDir, jobs: usize) -> (PathBuf, PathBuf) {
    let task = |j: usize| {
        if j.is_multiple_of(2) {
            "assemble"
        } else {
            "fetch"
        }
    };
    let problem = json!({
        "version": 1,
        "agents": [{"id": "ann", "kind": "human"}, {"id": "bot", "kind": "robot"}],
        "skills": [
            {"agent": "ann", "task": "assemble", "c": 25, "k": 10, "beta": 0.01, "sd": 4},
            {"agent": "bot", "task": "fetch", "c": 12, "k": 0, "beta": 0, "sd": 1}
        ],
        "jobs": (0..jobs).map(|j| json!({"id": format!("j{j}"), "task": task(j)})).collect::<Vec<_>>(),
        "precedence": (1..jobs)
            .map(|j| json!({"before": format!("j{}", j - 1), "after": format!("j{j}")}))
            .collect::<Vec<_>>(),
    });
    let on = |parity: usize| {
        (0..jobs)
            .filter(|j| j % 2 == parity)
            .map(|j| format!("j{j}"))
            .collect::<Vec<_>>()
    };
    let schedule = json!({"version": 1, "agents": {"ann": on(0), "bot": on(1)}});
    (
        write(dir, "chain.json", &problem.to_string()),
        write(dir, "chain.schedule.json", &schedule.to_string()),
    )
}

/// The third report: the grid methods aborted (signal 6, no message)
/// when a long chain's grid reached 6 GB. Now each fits its memory budget or
/// refuses with what it would need and what to use instead, exit status 2.
#[test]
fn grid_methods_on_a_long_chain_fit_their_budget_or_refuse_clearly() {
    let dir = TempDir::new().unwrap();
    let on_chain = |jobs: usize, method: &str, budget: &str| {
        let (problem, schedule) = long_chain(&dir, jobs);
        let (problem, schedule) = (problem.to_str().unwrap(), schedule.to_str().unwrap());
        let args = [
            "evaluate",
            problem,
            schedule,
            "--method",
            method,
            "--memory-budget",
            budget,
        ];
        run_in(dir.path(), &args)
    };
    for method in ["quadrature", "grid-bound"] {
        let output = on_chain(3000, method, "16M");
        assert_status(&output, 2);
        let message = stderr(&output);
        for fragment in [
            method,
            "memory budget of 16.0 MiB",
            "would need about",
            "--method bound",
        ] {
            assert!(
                message.contains(fragment),
                "{fragment}: {}",
                describe(&output)
            );
        }
        // A shorter chain fits a modest budget, coarsening the step if it must.
        let output = on_chain(300, method, "64M");
        assert_status(&output, 0);
        assert!(number(&parse_json(&output), "/makespan/quantile") > 0.0);
    }
    let (problem, schedule) = long_chain(&dir, 300);
    let (problem, schedule) = (problem.to_str().unwrap(), schedule.to_str().unwrap());
    // A budget that is not a size is a usage error.
    let output = run_in(
        dir.path(),
        &["evaluate", problem, schedule, "--memory-budget", "lots"],
    );
    assert_status(&output, 2);
    assert!(
        stderr(&output).contains("--memory-budget"),
        "{}",
        describe(&output)
    );
}
