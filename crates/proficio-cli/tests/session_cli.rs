//! `proficio simulate` and `proficio session`: a whole session through the
//! command line, and bad rounds of times refused without touching the file.

use crate::common;

use std::path::Path;
use std::process::Output;

use common::{LEGO_PATH, run_in, scheduled_jobs};
use serde_json::{Value, json};
use tempfile::TempDir;

fn ok(output: &Output) -> String {
    assert!(
        output.status.success(),
        "failed: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    String::from_utf8(output.stdout.clone()).unwrap()
}

/// A new three-round session in `dir/session.json` (a short search keeps it quick).
fn new_session(dir: &Path, strategy: &str) -> Value {
    let out = ok(&run_in(
        dir,
        &[
            "session",
            "new",
            LEGO_PATH,
            "--strategy",
            strategy,
            "--rounds=3",
            "--generations=40",
            "--name=test",
        ],
    ));
    std::fs::write(dir.join("session.json"), &out).unwrap();
    serde_json::from_str(&out).unwrap()
}

/// Times for the open round of a session document: every job `seconds` long.
fn times_for(session: &Value, seconds: f64) -> Value {
    let open = session["history"].as_array().unwrap().last().unwrap();
    let observations: Vec<Value> = scheduled_jobs(&session["template"], &open["schedule"])
        .into_iter()
        .map(|(agent, task, _)| json!({"agent": agent, "task": task, "duration": seconds}))
        .collect();
    json!({"version": 1, "observations": observations})
}

#[test]
fn a_session_runs_round_by_round_through_the_command_line() {
    let dir = TempDir::new().unwrap();
    let mut session = new_session(dir.path(), "explore-exploit");
    assert_eq!(
        session["history"][0]["announcement"],
        "Hi. We will be investigating a different schedule approach today in this session."
    );
    for round in 1..=3 {
        let times = times_for(&session, 50.0 + f64::from(round));
        std::fs::write(dir.path().join("times.json"), times.to_string()).unwrap();
        let shown = ok(&run_in(dir.path(), &["session", "show", "session.json"]));
        assert!(shown.contains(&format!("Round {round} of 3")), "{shown}");
        let output = run_in(
            dir.path(),
            &[
                "session",
                "record",
                "session.json",
                "times.json",
                "--in-place",
            ],
        );
        ok(&output);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(
            stderr.contains(&format!("round {round} recorded")),
            "{stderr}"
        );
        session = serde_json::from_str(
            &std::fs::read_to_string(dir.path().join("session.json")).unwrap(),
        )
        .unwrap();
        assert!(session["history"][round as usize - 1]["makespan"].is_number());
    }
    let shown = ok(&run_in(dir.path(), &["session", "show", "session.json"]));
    assert!(shown.contains("finished"), "{shown}");
    let valid = ok(&run_in(dir.path(), &["validate", "session.json"]));
    assert!(
        valid
            .contains("valid session: strategy explore-exploit, 3 of 3 rounds recorded (finished)"),
        "{valid}"
    );
    let csv = ok(&run_in(dir.path(), &["session", "export", "session.json"]));
    let lines: Vec<&str> = csv.lines().collect();
    assert!(
        lines[0].starts_with("session,strategy,round,agent,task,duration"),
        "{}",
        lines[0]
    );
    // Twelve jobs a round, three rounds.
    assert_eq!(lines.len(), 1 + 36);
    assert!(
        lines[1].starts_with("test,explore-exploit,1,"),
        "{}",
        lines[1]
    );
}

/// Each bad round of times exits 2 with a message naming the times file and
/// the place, and leaves the session file as it was.
#[test]
fn bad_times_exit_2_and_leave_the_session_file_unchanged() {
    let dir = TempDir::new().unwrap();
    let session = new_session(dir.path(), "exploit");
    let before = std::fs::read(dir.path().join("session.json")).unwrap();
    let good = times_for(&session, 60.0);
    let mut missing = good.clone();
    missing["observations"].as_array_mut().unwrap().pop();
    let mut negative = good.clone();
    negative["observations"][0]["duration"] = json!(-4.0);
    let mut text = good.clone();
    text["observations"][0]["duration"] = json!("fast");
    let mut unknown = good.clone();
    unknown["observations"][2]["agent"] = json!("zoe");
    let mut wrong_round = good.clone();
    wrong_round["round"] = json!(2);
    let cases: [(&str, Value, &[&str], &str); 6] = [
        (
            "missing",
            missing,
            &[],
            "every job of the round needs one time",
        ),
        ("negative", negative, &[], "observations[0].duration"),
        ("text", text, &[], "observations[0].duration"),
        ("unknown", unknown, &[], "unknown agent `zoe`"),
        (
            "wrong-round",
            wrong_round,
            &[],
            "for round 2, but the open round is 1",
        ),
        (
            "flag-round",
            good.clone(),
            &["--round", "3"],
            "the open round is 1",
        ),
    ];
    for (name, times, extra, says) in cases {
        let file = format!("{name}.json");
        std::fs::write(dir.path().join(&file), times.to_string()).unwrap();
        let mut args = vec![
            "session",
            "record",
            "session.json",
            file.as_str(),
            "--in-place",
        ];
        args.extend_from_slice(extra);
        let output = run_in(dir.path(), &args);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{name}: {stderr}");
        assert!(stderr.contains(&file), "{name}: names the file: {stderr}");
        assert!(
            stderr.contains(says),
            "{name}: expected `{says}` in {stderr}"
        );
        assert_eq!(
            std::fs::read(dir.path().join("session.json")).unwrap(),
            before,
            "{name}: the session file changed"
        );
    }
    // A damaged session file is refused with its name.
    std::fs::write(dir.path().join("broken.json"), "{\"version\": 1}").unwrap();
    let output = run_in(
        dir.path(),
        &["session", "record", "broken.json", "missing.json"],
    );
    assert_eq!(output.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&output.stderr).contains("broken.json"));
}

#[test]
fn simulate_is_reproducible_and_prints_the_trace() {
    let dir = TempDir::new().unwrap();
    let args = [
        "simulate",
        LEGO_PATH,
        "--strategy=thompson",
        "--rounds=3",
        "--seed=4",
        "--generations=40",
        "--json",
    ];
    let a = ok(&run_in(dir.path(), &args));
    let b = ok(&run_in(dir.path(), &args));
    assert_eq!(a, b);
    let trace: Value = serde_json::from_str(&a).unwrap();
    assert_eq!(trace["strategy"], "thompson");
    let rounds = trace["rounds"].as_array().unwrap();
    assert_eq!(rounds.len(), 3);
    for (i, round) in rounds.iter().enumerate() {
        assert_eq!(round["round"], i + 1);
        assert!(round["makespan"].as_f64().unwrap() > 0.0);
        assert_eq!(round["observations"].as_array().unwrap().len(), 12);
        assert!(round["schedule"]["agents"].is_object());
        assert!(round["skills"].as_array().unwrap().len() == 18);
    }
    let text = ok(&run_in(dir.path(), &args[..args.len() - 1]));
    assert!(text.contains("Round 3 of 3") && text.contains("How the estimates moved"));
    let bad = run_in(dir.path(), &["simulate", LEGO_PATH, "--shared", "1.5"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--shared"));
}

/// The README's first command, as written: round 2 explores, says so, and
/// names the kits it moved and to whom; `--transfer` is checked like `--shared`.
#[test]
fn the_readme_simulation_shows_a_round_that_explores() {
    let dir = TempDir::new().unwrap();
    let text = ok(&run_in(
        dir.path(),
        &[
            "simulate",
            LEGO_PATH,
            "--strategy",
            "explore-exploit",
            "--rounds",
            "5",
        ],
    ));
    let round2 = text
        .split("== Round 2 of 5")
        .nth(1)
        .and_then(|rest| rest.split("== Round 3").next())
        .unwrap();
    assert!(round2.starts_with(" (exploring: 2 jobs moved"), "{round2}");
    assert!(
        round2.contains(
            "Robot: \"We're going to try to mix it up and see how people do. Here's the new schedule.\"\n\
             Moved by exploring (to another agent than the exploiting schedule's): \
             build-house#1 -> alex, build-tower#1 -> sam"
        ),
        "{round2}"
    );
    let bad = run_in(dir.path(), &["simulate", LEGO_PATH, "--transfer", "1.5"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--transfer must lie in [0, 1]"));
}

/// The README's session, as written: `session new` with the default search,
/// then the bundled times recorded for round 1.
#[test]
fn the_readme_session_runs_as_written() {
    let dir = TempDir::new().unwrap();
    let times = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/lego-cell.times.json"
    );
    let out = ok(&run_in(
        dir.path(),
        &[
            "session",
            "new",
            LEGO_PATH,
            "--strategy",
            "explore-exploit",
            "--rounds",
            "5",
            "--name",
            "cell A, morning",
        ],
    ));
    std::fs::write(dir.path().join("session.json"), out).unwrap();
    let output = run_in(
        dir.path(),
        &["session", "record", "session.json", times, "--in-place"],
    );
    ok(&output);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("round 1 recorded, makespan 419.2 s (expected 432.0 s). Round 2: \"We're going to try to mix it up and see how people do. Here's the new schedule.\" Expected makespan 373.5 s."),
        "{stderr}"
    );
    // The README's next line: which kits exploring moved, to whom.
    assert!(
        stderr
            .contains("proficio: moved by exploring: build-boat#1 -> alex, build-tower#1 -> sam."),
        "{stderr}"
    );
    let csv = ok(&run_in(dir.path(), &["session", "export", "session.json"]));
    assert!(
        csv.lines()
            .nth(1)
            .unwrap()
            .starts_with("\"cell A, morning\",explore-exploit,1,"),
        "{csv}"
    );
}
