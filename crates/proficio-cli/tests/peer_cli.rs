//! `proficio experiment search --peer cp-sat` without OR-Tools: a missing
//! interpreter, a failing peer and a peer whose schedules are invalid must each
//! give a clear message or a report, never a panic. The real peer needs Python
//! and ortools and runs only when asked, never here.

use std::path::Path;
use std::process::{Command, Output, Stdio};

use tempfile::TempDir;

fn experiment(dir: &Path, extra: &[&str], python: Option<&str>) -> Output {
    let mut command = Command::new(env!("CARGO_BIN_EXE_proficio"));
    command
        .env_remove("RUST_BACKTRACE")
        .env_remove("PROFICIO_PYTHON")
        .current_dir(dir)
        .args(["experiment", "search", "--out", "out", "--peer", "cp-sat"])
        .args(extra)
        .stdin(Stdio::null());
    if let Some(python) = python {
        command.env("PROFICIO_PYTHON", python);
    }
    command.output().expect("the binary runs")
}

fn stderr(output: &Output) -> String {
    String::from_utf8_lossy(&output.stderr).into_owned()
}

#[test]
fn a_missing_interpreter_is_an_error_that_names_the_command() {
    let dir = TempDir::new().unwrap();
    let output = experiment(dir.path(), &[], Some("/nonexistent/python3"));
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    let message = stderr(&output);
    assert!(
        message.starts_with("proficio: error: `/nonexistent/python3 -c "),
        "{message}"
    );
    assert!(
        message.contains("cannot start `/nonexistent/python3`"),
        "{message}"
    );
    assert!(!message.contains("panicked"), "{message}");
    // The flag wins over the environment.
    let output = experiment(
        dir.path(),
        &["--python", "/nonexistent/other"],
        Some("/nonexistent/python3"),
    );
    assert_eq!(output.status.code(), Some(2));
    assert!(stderr(&output).contains("/nonexistent/other"));
}

#[test]
fn peer_options_out_of_range_are_refused() {
    let dir = TempDir::new().unwrap();
    for extra in [
        &["--peer-time-scale=0"][..],
        &["--peer-problems", "0"][..],
        &["--peer-workers", "0"][..],
    ] {
        let output = experiment(dir.path(), extra, Some("/nonexistent/python3"));
        assert_eq!(output.status.code(), Some(2), "{extra:?}");
        assert!(stderr(&output).contains("--peer-"), "{}", stderr(&output));
    }
    let output = Command::new(env!("CARGO_BIN_EXE_proficio"))
        .current_dir(dir.path())
        .args(["experiment", "search", "--out", "out", "--peer-only"])
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    assert!(stderr(&output).contains("--peer-only needs --peer"));
}

/// Writes an executable shell script standing in for the interpreter.
#[cfg(unix)]
fn fake_python(dir: &Path, body: &str) -> String {
    use std::os::unix::fs::PermissionsExt;
    let path = dir.join("fake-python");
    std::fs::write(&path, format!("#!/bin/sh\n{body}\n")).unwrap();
    std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    path.display().to_string()
}

/// The experiment in `dir` with only the peer, on one problem at a hundredth
/// of the time; the interpreter is a fake one that reports OR-Tools 9.15 when
/// asked for its version (`-c`) and otherwise runs `peer` (a shell script).
#[cfg(unix)]
fn one_peer_problem(dir: &Path, peer: &str) -> Output {
    let python = fake_python(
        dir,
        &format!("if [ \"$1\" = \"-c\" ]; then echo 9.15; exit 0; fi\n{peer}"),
    );
    let flags = [
        "--peer-only",
        "--peer-problems",
        "1",
        "--peer-time-scale=0.01",
    ];
    experiment(dir, &flags, Some(&python))
}

#[cfg(unix)]
#[test]
fn a_failing_peer_is_an_error_with_its_stderr() {
    let dir = TempDir::new().unwrap();
    let output = one_peer_problem(
        dir.path(),
        r#"echo "cp_sat_peer: error: something broke" >&2
exit 1"#,
    );
    assert_eq!(output.status.code(), Some(2), "{}", stderr(&output));
    let message = stderr(&output);
    assert!(message.contains("cp_sat_peer.py"), "{message}");
    assert!(message.contains("something broke"), "{message}");
}

#[cfg(unix)]
#[test]
fn invalid_peer_schedules_are_reported_not_fatal() {
    let dir = TempDir::new().unwrap();
    // A peer that answers every problem with a schedule for an unknown agent.
    let output = one_peer_problem(
        dir.path(),
        r#"while [ $# -gt 0 ]; do
  case "$1" in
    --schedule) schedule=$2; shift ;;
    --status) status=$2; shift ;;
  esac
  shift
done
echo '{"version": 1, "agents": {"nobody": ["task-1#1"]}}' > "$schedule"
echo '{"status": "feasible", "objective": 1.0, "bound": 1.0, "wall_time": 0.0}' > "$status""#,
    );
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let out = dir.path().join("out");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("CP-SAT schedules that proficio rejected (9)"),
        "{report}"
    );
    assert!(report.contains("unknown agent"), "{report}");
    assert!(report.contains("### Targets"), "{report}");
    let csv = std::fs::read_to_string(out.join("peer.csv")).unwrap();
    assert_eq!(csv.lines().count(), 10);
    assert!(out.join("cp_sat_peer.py").exists());
    assert!(out.join("problems").read_dir().unwrap().count() == 9);
}
