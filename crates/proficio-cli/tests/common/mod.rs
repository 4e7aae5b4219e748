//! Helpers shared by the tests of the `proficio` binary: running it in a
//! directory, describing what it printed when an assertion fails, checking
//! refusals, and reading the bundled examples. Each test file uses only some
//! of them.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use serde_json::Value;

/// The repository's root, where `examples/` is.
pub const ROOT: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
pub const LEGO_PATH: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/lego-cell.json");
pub const LEGO_SCHEDULE_PATH: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../examples/lego-cell.schedule.json"
);

/// The path of a bundled example file.
pub fn example(name: &str) -> PathBuf {
    Path::new(ROOT).join("examples").join(name)
}

/// The binary, without `RUST_BACKTRACE`, so that messages are free of
/// backtraces whatever the caller's environment.
pub fn proficio() -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_proficio"));
    command.env_remove("RUST_BACKTRACE");
    command
}

/// The binary with `ARGS`, run in `dir`, with empty standard input.
pub fn proficio_in(dir: &Path, args: &[&str]) -> Command {
    let mut command = proficio();
    command.current_dir(dir).args(args).stdin(Stdio::null());
    command
}

/// Runs `proficio ARGS` in `dir` with empty standard input.
pub fn run_in(dir: &Path, args: &[&str]) -> Output {
    proficio_in(dir, args).output().expect("the binary runs")
}

pub fn stdout(output: &Output) -> String {
    String::from_utf8_lossy(&output.stdout).into_owned()
}

pub fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

/// Describes an output for assertion messages.
pub fn describe(output: &Output) -> String {
    format!(
        "status: {:?}\n--- stdout ---\n{}\n--- stderr ---\n{}",
        output.status.code(),
        stdout(output),
        stderr(output)
    )
}

pub fn assert_status(output: &Output, code: i32) {
    assert_eq!(
        output.status.code(),
        Some(code),
        "expected exit status {code}\n{}",
        describe(output)
    );
}

/// Runs a command in `dir` that must fail with exit status 2 and a message
/// containing every `expected`, without a panic.
pub fn fails(dir: &Path, args: &[&str], expected: &[&str]) {
    let output = run_in(dir, args);
    assert_eq!(output.status.code(), Some(2), "{}", describe(&output));
    let stderr = stderr(&output);
    for e in expected {
        assert!(stderr.contains(e), "missing `{e}`:\n{}", describe(&output));
    }
    assert!(!stderr.contains("panicked"), "{}", describe(&output));
}

/// Writes `text` to `dir/name` and returns `name`, to pass as an argument of
/// a command run in `dir`.
pub fn write(dir: &Path, name: &str, text: &str) -> String {
    std::fs::write(dir.join(name), text).unwrap();
    name.to_string()
}

/// Every job of `schedule` (`{"agents": {agent: [job, ...]}}`) with its agent
/// and its task in `problem`: `(agent, task, job)`, agent by agent.
pub fn scheduled_jobs(problem: &Value, schedule: &Value) -> Vec<(String, Value, String)> {
    let task_of = |job: &str| {
        problem["jobs"]
            .as_array()
            .unwrap()
            .iter()
            .find(|j| j["id"] == job)
            .unwrap()["task"]
            .clone()
    };
    let mut jobs = Vec::new();
    for (agent, list) in schedule["agents"].as_object().unwrap() {
        for job in list.as_array().unwrap() {
            let job = job.as_str().unwrap();
            jobs.push((agent.clone(), task_of(job), job.to_string()));
        }
    }
    jobs
}
