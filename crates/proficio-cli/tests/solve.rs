//! `proficio solve` through the real binary.

use crate::common;

use std::path::Path;
use std::process::Output;

use common::{LEGO_PATH as LEGO, LEGO_SCHEDULE_PATH as LEGO_SCHEDULE, proficio_in};
use tempfile::TempDir;

fn run(dir: &Path, args: &[&str], threads: Option<&str>) -> Output {
    let mut command = proficio_in(dir, args);
    if let Some(t) = threads {
        command.env("RAYON_NUM_THREADS", t);
    }
    command.output().expect("the binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn check(output: &Output, code: i32) {
    assert_eq!(
        output.status.code(),
        Some(code),
        "stdout:\n{}\nstderr:\n{}",
        text(&output.stdout),
        text(&output.stderr)
    );
}

#[test]
fn solve_prints_a_valid_schedule_and_a_summary() {
    let dir = TempDir::new().unwrap();
    let output = run(
        dir.path(),
        &["solve", LEGO, "--generations=20", "--seed=4", "--quiet"],
        None,
    );
    check(&output, 0);
    let schedule = dir.path().join("s.json");
    std::fs::write(&schedule, &output.stdout).unwrap();
    let valid = run(
        dir.path(),
        &["validate", LEGO, schedule.to_str().unwrap()],
        None,
    );
    check(&valid, 0);
    let summary = text(&output.stderr);
    for needle in [
        "objective z",
        "95% quantile",
        "robust",
        "build-robot#1 by 900",
        // The cell is small enough for the CP start, on padded durations.
        "CP start (durations padded to mean + 1.645 sd)",
    ] {
        assert!(summary.contains(needle), "missing {needle} in\n{summary}");
    }
}

#[test]
fn a_20000_job_problem_gets_a_schedule_within_a_short_time_limit() {
    let dir = TempDir::new().unwrap();
    let generated = run(
        dir.path(),
        &["generate", "--jobs=20000", "--agents=20", "--seed=2"],
        None,
    );
    check(&generated, 0);
    let problem = dir.path().join("p.json");
    std::fs::write(&problem, &generated.stdout).unwrap();
    let problem = problem.to_str().unwrap();
    let output = run(
        dir.path(),
        &["solve", problem, "--time-limit", "1", "--quiet"],
        None,
    );
    check(&output, 0);
    assert!(
        text(&output.stderr).contains("stopped by the time limit"),
        "{}",
        text(&output.stderr)
    );
    let schedule = dir.path().join("s.json");
    std::fs::write(&schedule, &output.stdout).unwrap();
    check(
        &run(
            dir.path(),
            &["validate", problem, schedule.to_str().unwrap()],
            None,
        ),
        0,
    );
}

#[test]
fn the_same_seed_gives_the_same_schedule_on_one_or_two_threads() {
    let dir = TempDir::new().unwrap();
    let args = [
        "solve",
        LEGO,
        "--generations=15",
        "--seed=9",
        "--quiet",
        "--lambda=5",
    ];
    let one = run(dir.path(), &args, Some("1"));
    let two = run(dir.path(), &args, Some("2"));
    check(&one, 0);
    check(&two, 0);
    assert_eq!(one.stdout, two.stdout);
}

#[test]
fn the_search_is_no_worse_than_the_bundled_schedule() {
    let dir = TempDir::new().unwrap();
    let solved = run(
        dir.path(),
        &[
            "solve",
            LEGO,
            "--generations=40",
            "--quiet",
            "--start",
            LEGO_SCHEDULE,
        ],
        None,
    );
    check(&solved, 0);
    let path = dir.path().join("s.json");
    std::fs::write(&path, &solved.stdout).unwrap();
    let quantile = |schedule: &str| {
        let out = run(dir.path(), &["evaluate", LEGO, schedule], None);
        check(&out, 0);
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        json["makespan"]["quantile"].as_f64().unwrap()
    };
    assert!(quantile(path.to_str().unwrap()) <= quantile(LEGO_SCHEDULE) + 1e-9);
}

#[test]
fn pinned_jobs_stay_at_the_head_of_their_agent() {
    let dir = TempDir::new().unwrap();
    let output = run(
        dir.path(),
        &[
            "solve",
            LEGO,
            "--start",
            LEGO_SCHEDULE,
            "--pin",
            "build-plane#1",
            "--generations=30",
            "--quiet",
        ],
        None,
    );
    check(&output, 0);
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    // Pinning alex's second job pins the first as well.
    assert_eq!(json["agents"]["alex"][0], "build-car#1");
    assert_eq!(json["agents"]["alex"][1], "build-plane#1");
    let pinned: Vec<&str> = json["pinned"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(pinned, vec!["build-car#1", "build-plane#1"]);
}

#[test]
fn an_impossible_deadline_ends_with_an_explanation_and_the_best_schedule() {
    let dir = TempDir::new().unwrap();
    let mut problem: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(LEGO).unwrap()).unwrap();
    problem["deadlines"] = serde_json::json!([{"job": "build-robot#1", "by": 60.0}]);
    let path = dir.path().join("p.json");
    std::fs::write(&path, problem.to_string()).unwrap();
    let output = run(
        dir.path(),
        &[
            "solve",
            path.to_str().unwrap(),
            "--generations=10",
            "--quiet",
        ],
        None,
    );
    check(&output, 0);
    let summary = text(&output.stderr);
    assert!(summary.contains("NOT ROBUST"), "{summary}");
    assert!(summary.contains("build-robot#1 by 60"), "{summary}");
    assert!(summary.contains("late"), "{summary}");
    let schedule: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert!(schedule["agents"].is_object());
}

#[test]
fn bad_flags_are_refused_with_status_2() {
    let dir = TempDir::new().unwrap();
    for args in [
        &["solve", LEGO, "--pin", "build-car#1"][..],
        &["solve", LEGO, "--lambda=-1"][..],
        &["solve", LEGO, "--time-limit", "0"][..],
        &["solve", LEGO, "--population=0"][..],
        &[
            "solve",
            LEGO,
            "--start",
            LEGO_SCHEDULE,
            "--pin",
            "no-such-job",
        ][..],
    ] {
        let output = run(dir.path(), args, None);
        check(&output, 2);
        assert!(!text(&output.stderr).is_empty());
    }
}
