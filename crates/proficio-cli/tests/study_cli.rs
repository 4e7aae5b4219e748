//! Integration tests of `proficio study analyze` and `study power`: tables,
//! JSON, the report files, and messages that name the file and the line;
//! and of `experiment power` on a few simulated teams.
//!
//! `examples/study-example.csv` is synthetic: made-up durations of three
//! sessions of each of two strategies (two people and a robot, three rounds),
//! not recorded data.

use crate::common;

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
        "Improvement, the last round's makespan against the first's",
        "improvement (%)",
        "improvement (s)",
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
        // The paper's percentage, and the seconds beside it.
        let seconds = s["improvement_s"].as_f64().unwrap();
        assert!((first - last - seconds).abs() < 1e-9, "{s}");
        let percent = s["improvement"].as_f64().unwrap();
        assert!(
            (100.0 * (first - last) / first - percent).abs() < 1e-9,
            "{s}"
        );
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
    assert_eq!(
        lines[0],
        "session,strategy,first,last,improvement,improvement_s,pairs"
    );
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
    // 100 s to 80 s: 20 s, 20%; 90 s to 85 s: 5 s, 5.56%.
    assert_eq!(json["sessions"][0]["improvement_s"], 20.0);
    assert_eq!(json["sessions"][0]["improvement"], 20.0);
    let b = json["sessions"][1]["improvement"].as_f64().unwrap();
    assert!((b - 500.0 / 90.0).abs() < 1e-12, "{b}");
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

/// A study file of `sessions` sessions per strategy in which strategy `y`
/// improves by `shift` points more than `x`, give or take.
fn two_strategies(sessions: usize, shift: f64) -> String {
    let mut csv = String::from("session,strategy,round,agent,task,duration\n");
    for (strategy, extra) in [("x", 0.0), ("y", shift)] {
        for s in 0..sessions {
            // Last rounds spread from 70 to 89 s (of a first round of 100 s).
            let last = 70.0 + ((s * 7) % 20) as f64 - extra;
            csv.push_str(&format!("{strategy}{s},{strategy},1,ann,weld,100\n"));
            csv.push_str(&format!("{strategy}{s},{strategy},2,ann,weld,{last}\n"));
        }
    }
    csv
}

#[test]
fn study_power_answers_how_many_sessions() {
    let dir = TempDir::new().unwrap();
    write(dir.path(), "pilot.csv", &two_strategies(12, 6.0));
    let args = [
        "study",
        "power",
        "pilot.csv",
        "--sessions",
        "4,12,40",
        "--replicates",
        "400",
        "--json",
    ];
    let out = succeeds(dir.path(), &args);
    let json: Value = serde_json::from_str(&out).expect("JSON on stdout");
    let sizes = json.as_array().expect("one object per size");
    assert_eq!(sizes.len(), 3);
    let power: Vec<f64> = sizes.iter().map(|s| s["power"].as_f64().unwrap()).collect();
    let sessions: Vec<u64> = sizes
        .iter()
        .map(|s| s["sessions"].as_u64().unwrap())
        .collect();
    assert_eq!(sessions, [4, 12, 40]);
    // A 6-point shift against an sd of about 6: power grows with the size.
    assert!(power[0] < power[1] && power[1] < power[2], "{power:?}");
    assert!(power[2] > 0.9, "{power:?}");
    assert_eq!(sizes[2]["reaches_target"], true);
    assert_eq!(sizes[0]["smallest"], sizes[2]["smallest"]);
    assert_eq!(sizes[0]["pairs"][0]["a"], "x");
    // The same seed gives the same answer.
    assert_eq!(succeeds(dir.path(), &args), out);
    // Tables and the report.
    let tables = succeeds(
        dir.path(),
        &[
            "study",
            "power",
            "pilot.csv",
            "--replicates",
            "200",
            "--out",
            "report",
        ],
    );
    assert!(
        tables.contains("Kruskal-Wallis") && tables.contains("x vs y"),
        "{tables}"
    );
    let report = std::fs::read_to_string(dir.path().join("report/report.md")).unwrap();
    assert!(
        report.contains("![power by sessions per strategy](power.svg)"),
        "{report}"
    );
    let csv = std::fs::read_to_string(dir.path().join("report/power.csv")).unwrap();
    assert!(csv.starts_with("design,sessions,test,power,se,detectable\nbetween,10,overall,"));
    assert!(
        std::fs::read_to_string(dir.path().join("report/power.svg"))
            .unwrap()
            .starts_with("<svg")
    );
}

#[test]
fn study_power_refuses_bad_settings_and_data() {
    let dir = TempDir::new().unwrap();
    write(dir.path(), "pilot.csv", &two_strategies(5, 3.0));
    let h = "session,strategy,round,agent,task,duration\n";
    write(
        dir.path(),
        "one.csv",
        &format!("{h}a,x,1,ann,t,10\na,x,2,ann,t,9\n"),
    );
    for (args, expected) in [
        (
            vec!["pilot.csv", "--alpha", "0"],
            "--alpha must lie in (0, 1), found 0",
        ),
        (
            vec!["pilot.csv", "--sessions", "1"],
            "--sessions must be numbers of sessions from 2",
        ),
        (
            vec!["pilot.csv", "--replicates", "0"],
            "--replicates must be from 1",
        ),
        (
            vec!["one.csv"],
            "one.csv: the sessions: a power analysis compares strategies",
        ),
        (vec!["missing.csv"], "missing.csv: cannot read"),
    ] {
        let mut all = vec!["study", "power"];
        all.extend(args);
        fails(dir.path(), &all, &[expected]);
    }
}

#[test]
fn the_questionnaire_is_analysed_beside_the_study() {
    let dir = TempDir::new().unwrap();
    // The example's sessions, with two people each answering.
    let survey_header = "session,strategy,person,fluency,trust,difficulty";
    let mut survey = String::from(survey_header);
    survey.push('\n');
    let people = ["alex", "sam"];
    for (i, (session, strategy)) in [
        ("x-1", "exploit"),
        ("x-2", "exploit"),
        ("x-3", "exploit"),
        ("ee-1", "explore-exploit"),
        ("ee-2", "explore-exploit"),
        ("ee-3", "explore-exploit"),
    ]
    .iter()
    .enumerate()
    {
        for (j, person) in people.iter().enumerate() {
            let v = 3.0 + ((i * 5 + j * 3) % 7) as f64 * 0.5;
            survey.push_str(&format!(
                "{session},{strategy},{person},{v},{},{}\n",
                7.0 - v,
                v / 2.0 + 1.0
            ));
        }
    }
    write(dir.path(), "survey.csv", &survey);
    let out = succeeds(
        dir.path(),
        &[
            "study",
            "analyze",
            &example(),
            "--survey",
            "survey.csv",
            "--json",
        ],
    );
    let json: Value = serde_json::from_str(&out).unwrap();
    let q = &json["questionnaire"];
    assert_eq!(q["respondents"], 12);
    assert_eq!(q["scales"][0]["hypothesis"], "H2");
    assert_eq!(q["scales"][0]["scale"], "trust");
    let fixed = q["scales"][1]["model"]["result"]["fixed"]
        .as_array()
        .unwrap();
    let terms: Vec<&str> = fixed.iter().map(|f| f["term"].as_str().unwrap()).collect();
    assert_eq!(
        terms,
        [
            "(intercept)",
            "strategy explore-exploit",
            "total (s)",
            "difference (s)"
        ]
    );
    assert!(q["scales"][1]["levene"]["result"]["p"].as_f64().unwrap() > 0.0);
    assert_eq!(q["scales"][1]["paper"]["strategy_p"], 0.0438);
    // The tables say the same in words.
    let tables = succeeds(
        dir.path(),
        &["study", "analyze", &example(), "--survey", "survey.csv"],
    );
    assert!(
        tables.contains("H3 (fluency)") && tables.contains("Tukey HSD"),
        "{tables}"
    );
    // A survey row of a session the study does not have is named by file and line.
    write(
        dir.path(),
        "bad.csv",
        &format!("{survey_header}\nx-1,exploit,alex,4,4,4\nzz,exploit,alex,4,4,4\n"),
    );
    fails(
        dir.path(),
        &["study", "analyze", &example(), "--survey", "bad.csv"],
        &["bad.csv: line 3: session `zz` is not in the study file"],
    );
}

#[test]
fn experiment_power_compares_the_two_designs() {
    let dir = TempDir::new().unwrap();
    let template = Path::new(ROOT).join("examples").join("lego-cell.json");
    let output = proficio(
        dir.path(),
        &[
            "experiment",
            "power",
            template.to_str().unwrap(),
            "--out",
            "power",
            "--teams",
            "4",
            "--rounds",
            "2",
            "--generations",
            "5",
            "--sessions",
            "3,6",
            "--replicates",
            "100",
            "--strategies",
            "exploit,annealed",
        ],
        None,
    );
    assert_eq!(output.status.code(), Some(0), "{}", describe(&output));
    let read = |name: &str| std::fs::read_to_string(dir.path().join("power").join(name)).unwrap();
    let report = read("report.md");
    assert!(
        report.contains("## Between subjects") && report.contains("## Paired"),
        "{report}"
    );
    let csv = read("power.csv");
    for design in ["between", "paired"] {
        for test in ["overall", "exploit vs annealed"] {
            assert!(csv.contains(&format!("{design},6,{test},")), "{csv}");
        }
    }
    // Its sessions are a study file that `study power` reads.
    let sessions = read("sessions.csv");
    assert_eq!(
        sessions.lines().next().unwrap(),
        "session,strategy,round,agent,task,duration,finish"
    );
    succeeds(
        dir.path(),
        &[
            "study",
            "power",
            "power/sessions.csv",
            "--replicates",
            "50",
            "--sessions",
            "3",
        ],
    );
    // A bad flag is refused before anything is simulated.
    fails(
        dir.path(),
        &[
            "experiment",
            "power",
            "--out",
            "x",
            "--strategies",
            "exploit",
        ],
        &["--strategies must name at least 2 strategies"],
    );
}
