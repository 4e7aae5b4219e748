//! Integration tests of `proficio study analyze`: tables, JSON, the report
//! files, and messages that name the file and the line.
//!
//! `examples/study-example.csv` is synthetic: made-up durations of three
//! sessions of each of two strategies (two people and a robot, three rounds),
//! not recorded data.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Output, Stdio};

use common::{ROOT, describe, fails, proficio_in, write};
use serde_json::Value;
use tempfile::TempDir;

fn example() -> String {
    Path::new(ROOT)
        .join("examples")
        .join("study-example.csv")
        .display()
        .to_string()
}

/// Runs `proficio ARGS` in `dir` with `stdin` (if any) on standard input.
fn proficio(dir: &Path, args: &[&str], stdin: Option<&str>) -> Output {
    let mut command = proficio_in(dir, args);
    command.stdout(Stdio::piped()).stderr(Stdio::piped());
    match stdin {
        None => command.output().expect("the binary runs"),
        Some(text) => {
            use std::io::Write;
            let mut child = command
                .stdin(Stdio::piped())
                .spawn()
                .expect("the binary runs");
            child
                .stdin
                .take()
                .unwrap()
                .write_all(text.as_bytes())
                .unwrap();
            child.wait_with_output().unwrap()
        }
    }
}

fn succeeds(dir: &Path, args: &[&str]) -> String {
    let output = proficio(dir, args, None);
    assert_eq!(output.status.code(), Some(0), "{}", describe(&output));
    String::from_utf8(output.stdout).unwrap()
}

#[test]
fn the_example_is_analysed_as_tables() {
    let dir = TempDir::new().unwrap();
    let out = succeeds(dir.path(), &["study", "analyze", &example()]);
    for expected in [
        "162 jobs, 6 sessions, 2 strategies",
        "Makespan by round",
        "round 3",
        "explore-exploit",
        "Improvement, first round minus last",
        "Shapiro-Wilk, residuals of improvement ~ strategy: W = ",
        "Kruskal-Wallis, improvement across strategies: H = ",
        "exploit vs explore-exploit",
    ] {
        assert!(out.contains(expected), "missing `{expected}`:\n{out}");
    }
}

#[test]
fn json_holds_the_analysis() {
    let dir = TempDir::new().unwrap();
    let out = succeeds(dir.path(), &["study", "analyze", &example(), "--json"]);
    let json: Value = serde_json::from_str(&out).expect("JSON on stdout");
    assert_eq!(json["rows"], 162);
    assert_eq!(json["makespan_from"], "finish");
    let sessions = json["sessions"].as_array().unwrap();
    assert_eq!(sessions.len(), 6);
    for s in sessions {
        let (first, last) = (s["first"].as_f64().unwrap(), s["last"].as_f64().unwrap());
        let improvement = s["improvement"].as_f64().unwrap();
        assert!((first - last - improvement).abs() < 1e-9, "{s}");
        assert_eq!(s["rounds"].as_array().unwrap().len(), 3);
    }
    let strategies = json["strategies"].as_array().unwrap();
    assert_eq!(strategies.len(), 2);
    assert_eq!(strategies[0]["strategy"], "exploit");
    assert_eq!(strategies[0]["by_round"].as_array().unwrap().len(), 3);
    let kw = &json["kruskal_wallis"]["result"];
    assert_eq!(kw["df"], 1);
    assert!(kw["p"].as_f64().unwrap() > 0.0);
    assert_eq!(json["dunn"]["result"].as_array().unwrap().len(), 1);
    assert!(json["residual_normality"]["result"]["w"].as_f64().unwrap() <= 1.0);
}

#[test]
fn out_writes_the_report_files() {
    let dir = TempDir::new().unwrap();
    let out_dir = dir.path().join("report");
    let output = proficio(
        dir.path(),
        &[
            "study",
            "analyze",
            &example(),
            "--out",
            out_dir.to_str().unwrap(),
        ],
        None,
    );
    assert_eq!(output.status.code(), Some(0), "{}", describe(&output));
    assert!(String::from_utf8_lossy(&output.stderr).contains("report.md"));
    let read = |name: &str| -> String {
        let path: PathBuf = out_dir.join(name);
        std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    };
    let report = read("report.md");
    for expected in [
        "# Study analysis",
        "study-example.csv",
        "| exploit | 3 |",
        "![average makespan by round](makespan-by-round.svg)",
        "![makespan improvement per strategy](improvement.svg)",
        "Kruskal-Wallis",
        "Shapiro-Wilk",
    ] {
        assert!(report.contains(expected), "missing `{expected}`:\n{report}");
    }
    let csv = read("results.csv");
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines[0], "session,strategy,first,last,improvement,pairs");
    assert_eq!(lines.len(), 7);
    assert!(lines[1].starts_with("x-1,exploit,"));
    for plot in ["makespan-by-round.svg", "improvement.svg"] {
        let svg = read(plot);
        assert!(svg.starts_with("<svg"), "{plot}");
        assert!(svg.contains("explore-exploit"), "{plot}");
    }
}

#[test]
fn standard_input_and_durations_only() {
    let dir = TempDir::new().unwrap();
    let text = "session,strategy,round,agent,task,duration\n\
                a,x,1,ann,weld,100\na,x,2,ann,weld,80\nb,y,1,ann,weld,90\nb,y,2,ann,weld,85\n";
    let output = proficio(dir.path(), &["study", "analyze", "-", "--json"], Some(text));
    assert_eq!(output.status.code(), Some(0), "{}", describe(&output));
    let json: Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(json["makespan_from"], "durations");
    assert_eq!(json["sessions"][0]["improvement"], 20.0);
    // Two sessions: too few for Shapiro-Wilk, which says why.
    assert!(json["residual_normality"]["result"].is_null());
    let reason = json["residual_normality"]["reason"].as_str().unwrap();
    assert!(reason.contains("at least 3"), "{reason}");
}

#[test]
fn bad_rows_name_the_file_and_the_line() {
    let dir = TempDir::new().unwrap();
    let h = "session,strategy,round,agent,task,duration\n";
    let good = "s1,exploit,1,ann,weld,10\n";
    for (text, expected) in [
        (
            format!("{h}{good}s1,exploit,1,ann\n"),
            "bad.csv: line 3: expected 6 fields",
        ),
        (
            format!("{h}{good}s1,exploit,0,ann,weld,10\n"),
            "bad.csv: line 3: round `0`",
        ),
        (
            format!("{h}{good}s1,exploit,two,ann,weld,10\n"),
            "bad.csv: line 3: round `two`",
        ),
        (
            format!("{h}{good}\ns1,exploit,2,ann,weld,-4\n"),
            "bad.csv: line 4, duration: -4 is out of range",
        ),
        (
            format!("{h}s1,exploit,1,ann,weld,abc\n"),
            "bad.csv: line 2: duration `abc`",
        ),
        (
            format!("{h}{good}s1,explore,2,ann,weld,9\n"),
            "bad.csv: line 3: session `s1` has strategy `explore` here but `exploit` at line 2",
        ),
        (
            format!("{h}{good}s1,exploit,2,,weld,9\n"),
            "bad.csv: line 3: the agent is empty",
        ),
        (
            "session,strategy,round,agent,task,duration,finish\ns,e,1,a,t,5,5\ns,e,1,b,t,5,\n"
                .to_string(),
            "bad.csv: line 3: no finish, but line 2 has one",
        ),
        (
            "person,task,repetition,duration\n".to_string(),
            "bad.csv: line 1: unknown column `person`",
        ),
        (
            h.to_string(),
            "bad.csv: line 1: the file has a header but no rows",
        ),
        (
            String::new(),
            "bad.csv: line 1: the file is empty (expected the header",
        ),
    ] {
        write(dir.path(), "bad.csv", &text);
        fails(dir.path(), &["study", "analyze", "bad.csv"], &[expected]);
    }
    fails(
        dir.path(),
        &["study", "analyze", "missing.csv"],
        &["missing.csv: cannot read"],
    );
}

#[test]
fn help_explains_the_format() {
    let dir = TempDir::new().unwrap();
    let out = succeeds(dir.path(), &["study", "analyze", "--help"]);
    for expected in [
        "session,strategy,round,agent,task,duration",
        "finish",
        "Kruskal-Wallis",
        "--json",
        "--out",
    ] {
        assert!(out.contains(expected), "missing `{expected}`:\n{out}");
    }
}
