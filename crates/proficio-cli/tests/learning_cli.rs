//! Integration tests of `proficio prior`, `proficio update` and
//! `proficio experiment learning`: outputs, exit statuses, and messages that
//! name the file, the place in it and the problem.

use crate::common;

use common::{describe, example, fails, run_in as proficio, write};
use serde_json::{Value, json};
use std::path::Path;
use tempfile::TempDir;

fn succeeds(dir: &Path, args: &[&str]) -> Value {
    let output = proficio(dir, args);
    assert_eq!(output.status.code(), Some(0), "{}", describe(&output));
    serde_json::from_slice(&output.stdout).expect("JSON on stdout")
}

fn pilot() -> String {
    example("lego-pilot.csv").display().to_string()
}

// ---------------------------------------------------------------- prior

#[test]
fn prior_gives_a_skill_per_task_with_its_learning_state() {
    let dir = TempDir::new().unwrap();
    let out = succeeds(
        dir.path(),
        &["prior", &pilot(), "--agent=newcomer", "--bootstrap=10"],
    );
    let skills = out["skills"].as_array().unwrap();
    assert_eq!(skills.len(), 6);
    for s in skills {
        assert_eq!(s["agent"], "newcomer");
        assert_eq!(s["practice"], 0);
        for field in ["c", "k", "beta", "sd", "observation_noise"] {
            assert!(s[field].as_f64().unwrap() > 0.0, "{field}: {s}");
        }
        assert_eq!(s["covariance"].as_array().unwrap().len(), 3);
        assert_eq!(s["process_noise"].as_array().unwrap().len(), 3);
        assert!(s["population"]["log_covariance"].is_array());
        assert_eq!(s["population"]["people"], 20);
        assert_eq!(s["history"], json!([]));
        // The pilot's durations are about two minutes at first.
        let first = s["c"].as_f64().unwrap() + s["k"].as_f64().unwrap();
        assert!(first > 60.0 && first < 250.0, "{s}");
    }
    // Six tasks of the same people: the person effect is reported.
    let share = out["person_effect"]["share"].as_array().unwrap();
    assert_eq!(share.len(), 3);
    for s in share {
        assert!((0.0..1.0).contains(&s.as_f64().unwrap()), "{share:?}");
    }
    let pilot = pilot();
    let two_tasks = ["prior", &pilot, "--agent=n", "--tasks=build-car,build-boat"];
    let one = succeeds(dir.path(), &two_tasks);
    let tasks: Vec<&str> = one["skills"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["task"].as_str().unwrap())
        .collect();
    assert_eq!(tasks, ["build-car", "build-boat"]);
    // Deterministic.
    let again = succeeds(dir.path(), &two_tasks);
    assert_eq!(one, again);
}

/// A population file of `people` people doing `reps` repetitions of 3 tasks,
/// each person in a shuffled order of their own, learning with transfer `tau`
/// (durations `c + 50 exp(-0.35 (p_own + tau p_elsewhere))` plus noise).
fn interleaved_population(tau: f64, people: usize, reps: usize, seed: u64) -> String {
    // splitmix64: a fixed, dependency-free stream of numbers.
    let mut state = seed;
    let mut next = move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        (z ^ (z >> 31)) as f64 / u64::MAX as f64
    };
    let mut csv = String::from("person,task,repetition,duration\n");
    for i in 0..people {
        let level = 0.8 + 0.4 * next();
        let mut sequence: Vec<usize> = (0..3 * reps).map(|n| n % 3).collect();
        for j in (1..sequence.len()).rev() {
            sequence.swap(j, ((next() * (j + 1) as f64) as usize).min(j));
        }
        let mut done = [0usize; 3];
        for (n, &t) in sequence.iter().enumerate() {
            let p_eff = done[t] as f64 + tau * (n - done[t]) as f64;
            let noise = 6.0 * (next() + next() + next() - 1.5);
            let y = level * (60.0 + 10.0 * t as f64) + 50.0 * (-0.35 * p_eff).exp() + noise;
            csv.push_str(&format!("p{i},task{t},{},{y:.2}\n", done[t]));
            done[t] += 1;
        }
    }
    csv
}

#[test]
fn prior_estimates_transfer_across_tasks_from_the_order_of_the_rows() {
    let dir = TempDir::new().unwrap();
    let d = dir.path();
    let file = write(d, "interleaved.csv", &interleaved_population(0.5, 24, 6, 3));
    let output = proficio(d, &["prior", &file, "--agent=n", "--bootstrap=5"]);
    assert_eq!(output.status.code(), Some(0), "{}", describe(&output));
    let out: Value = serde_json::from_slice(&output.stdout).unwrap();
    let transfer = &out["transfer"];
    assert_eq!(transfer["identified"], true, "{transfer}");
    assert!(transfer.get("note").is_none(), "{transfer}");
    let tau = transfer["tau"].as_f64().unwrap();
    let se = transfer["se"].as_f64().unwrap();
    assert!(se > 0.0 && se < 0.3, "{transfer}");
    assert!((tau - 0.5).abs() < 3.0 * se, "{transfer}");
    let skills = out["skills"].as_array().unwrap();
    assert_eq!(skills.len(), 3);
    for s in skills {
        assert_eq!(s["transfer"].as_f64(), Some(tau), "{s}");
    }
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.starts_with("proficio: transfer across tasks ") && stderr.contains(" ± "),
        "{}",
        describe(&output)
    );
    // A skill with the field is still a valid skill (here alex's at build-car).
    let mut problem: Value =
        serde_json::from_str(&std::fs::read_to_string(example("lego-cell.json")).unwrap()).unwrap();
    let mut skill = skills[0].clone();
    skill["agent"] = json!("alex");
    skill["task"] = json!("build-car");
    let list = problem["skills"].as_array_mut().unwrap();
    list.retain(|s| !(s["agent"] == "alex" && s["task"] == "build-car"));
    list.push(skill);
    let problem_file = write(d, "problem.json", &problem.to_string());
    let check = proficio(d, &["validate", &problem_file]);
    assert_eq!(check.status.code(), Some(0), "{}", describe(&check));

    // The pilot's people did the tasks in the same blocks: not identified.
    let output = proficio(d, &["prior", &pilot(), "--agent=n", "--bootstrap=2"]);
    assert_eq!(output.status.code(), Some(0), "{}", describe(&output));
    let out: Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(
        out["transfer"],
        json!({
            "tau": 0.0,
            "se": null,
            "identified": false,
            "note": "the rows do not say in what order people did the tasks (every person did \
                     them in the same blocks), so transfer is left at 0"
        })
    );
    for s in out["skills"].as_array().unwrap() {
        assert!(s.get("transfer").is_none(), "{s}");
    }
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        stderr.contains("proficio: transfer across tasks not estimated: the rows do not say"),
        "{}",
        describe(&output)
    );
}

#[test]
fn bad_population_files_name_the_row() {
    let dir = TempDir::new().unwrap();
    let d = dir.path();
    let h = "person,task,repetition,duration\n";
    let mut good = String::from(h);
    for i in 0..6 {
        for p in 0..4 {
            good.push_str(&format!("p{i},weld,{p},{}\n", 60 + 10 * i - 5 * p));
        }
    }
    for (text, expected) in [
        (format!("{good}p9,weld,0\n"), "line 26: expected 4 fields"),
        (
            format!("{good}p9,weld,0,-4\n"),
            "line 26, duration: -4 is out of range",
        ),
        (
            format!("{good}p9,weld,0,0\n"),
            "line 26, duration: 0 is out of range",
        ),
        (format!("{good}p9,weld,x,10\n"), "line 26: repetition `x`"),
        (
            format!("{good}p0,weld,0,10\n"),
            "line 26: person `p0` has repetition 0",
        ),
        ("who,what\n".to_string(), "line 1: the header must be"),
        (
            format!("{good}q1,cut,0,5\nq1,cut,1,4\nq1,cut,2,3\n"),
            "task `cut`: 1 person is recorded",
        ),
    ] {
        let file = write(d, "bad-population.csv", &text);
        fails(
            d,
            &["prior", &file, "--agent=n"],
            &["bad-population.csv", expected],
        );
    }
    let mut huge = String::from(h);
    for i in 0..6 {
        for p in 0..4 {
            huge.push_str(&format!("p{i},weld,{p},1e300\n"));
        }
    }
    let file = write(d, "bad-population.csv", &huge);
    fails(
        d,
        &["prior", &file, "--agent=n", "--bootstrap=2"],
        &["bad-population.csv", "task `weld`", "too large"],
    );
    let file = write(d, "population.csv", &good);
    // One task: no person effect.
    let one = succeeds(d, &["prior", &file, "--agent=n", "--bootstrap=2"]);
    assert!(one.get("person_effect").is_none(), "{one}");
    fails(
        d,
        &["prior", &file, "--agent=n", "--tasks=paint"],
        &["unknown task `paint`"],
    );
    fails(
        d,
        &["prior", "missing.csv", "--agent=n"],
        &["missing.csv", "cannot read"],
    );
}

// ---------------------------------------------------------------- update

#[test]
fn the_readme_update_example_works() {
    let dir = TempDir::new().unwrap();
    let problem = example("lego-cell.json").display().to_string();
    let observations = example("lego-cell.observations.json").display().to_string();
    for estimator in ["posterior", "map", "kalman"] {
        let out = succeeds(
            dir.path(),
            &["update", &problem, &observations, "--estimator", estimator],
        );
        let skills = out["skills"].as_array().unwrap();
        let car = skills
            .iter()
            .find(|s| s["agent"] == "alex" && s["task"] == "build-car")
            .unwrap();
        assert_eq!(car["practice"], 1);
        assert_eq!(car["estimator"], estimator);
        assert_eq!(car["history"], json!([[0.0, 131.0]]));
        // The output is a valid problem.
        let file = write(dir.path(), "updated.json", &out.to_string());
        let check = proficio(dir.path(), &["validate", &file]);
        assert_eq!(check.status.code(), Some(0), "{}", describe(&check));
    }
}

#[test]
fn a_prior_skill_goes_through_update() {
    let dir = TempDir::new().unwrap();
    let d = dir.path();
    let prior = succeeds(d, &["prior", &pilot(), "--agent=alex", "--bootstrap=5"]);
    let mut problem: Value =
        serde_json::from_str(&std::fs::read_to_string(example("lego-cell.json")).unwrap()).unwrap();
    // Alex's skills are replaced by the population's.
    let skills = problem["skills"].as_array_mut().unwrap();
    skills.retain(|s| s["agent"] != "alex");
    skills.extend(prior["skills"].as_array().unwrap().iter().cloned());
    let problem_file = write(d, "problem.json", &problem.to_string());
    let observations = json!({"version": 1, "observations": [
        {"agent": "alex", "task": "build-car", "duration": 150.0},
        {"agent": "alex", "task": "build-car", "duration": 130.0},
        {"agent": "sawyer", "task": "fetch-car", "duration": 21.0}
    ]});
    let obs_file = write(d, "obs.json", &observations.to_string());
    let out = succeeds(d, &["update", &problem_file, &obs_file, "--alpha", "0.5"]);
    let skills = out["skills"].as_array().unwrap();
    let car = skills
        .iter()
        .find(|s| s["agent"] == "alex" && s["task"] == "build-car")
        .unwrap();
    assert_eq!(car["practice"], 2);
    assert_eq!(car["history"].as_array().unwrap().len(), 2);
    assert_eq!(car["population"]["people"], 20);
    let robot = skills
        .iter()
        .find(|s| s["agent"] == "sawyer" && s["task"] == "fetch-car")
        .unwrap();
    assert_eq!(robot["k"], 0.0);
    assert_eq!(robot["practice"], 1);
    // Updating the updated problem again works (the state round-trips).
    let again = write(d, "again.json", &out.to_string());
    succeeds(d, &["update", &again, &obs_file]);
}

#[test]
fn bad_observations_and_flags_exit_2() {
    let dir = TempDir::new().unwrap();
    let d = dir.path();
    let problem = example("lego-cell.json").display().to_string();
    for (obs, expected) in [
        (
            json!({"version": 1, "observations": [{"agent": "zoe", "task": "build-car", "duration": 9.0}]}),
            "observations[0].agent: unknown agent `zoe`",
        ),
        (
            json!({"version": 1, "observations": [{"agent": "alex", "task": "build-car", "duration": -9.0}]}),
            "observations[0].duration",
        ),
        (
            json!({"version": 1, "observations": [{"agent": "sawyer", "task": "build-car", "duration": 9.0}]}),
            "agent `sawyer` has no skill for task `build-car`",
        ),
        (
            json!({"version": 1, "observations": [{"agent": "alex", "task": "build-car"}]}),
            "duration",
        ),
    ] {
        let file = write(d, "bad-observations.json", &obs.to_string());
        fails(
            d,
            &["update", &problem, &file],
            &["bad-observations.json", expected],
        );
    }
    let observations = example("lego-cell.observations.json").display().to_string();
    fails(
        d,
        &["update", &problem, &observations, "--alpha", "1.5"],
        &["--alpha must lie in [0, 1]"],
    );
    // A malformed learning state names the problem file and the field.
    let mut bad: Value =
        serde_json::from_str(&std::fs::read_to_string(example("lego-cell.json")).unwrap()).unwrap();
    bad["skills"][0]["covariance"] = json!([[1, 0, 0], [0, -1, 0], [0, 0, 1]]);
    let file = write(d, "bad-problem.json", &bad.to_string());
    fails(
        d,
        &["update", &file, &observations],
        &[
            "bad-problem.json",
            "skills[0].covariance",
            "positive definite",
        ],
    );
}

// ---------------------------------------------------------------- experiment

#[test]
fn a_small_learning_experiment_writes_its_report() {
    let dir = TempDir::new().unwrap();
    let out = dir.path().join("learning");
    let output = proficio(
        dir.path(),
        &[
            "experiment",
            "learning",
            "--out",
            out.to_str().unwrap(),
            "--instances=3",
            "--population=8",
            "--iterations=6",
            "--bootstrap=5",
        ],
    );
    assert_eq!(output.status.code(), Some(0), "{}", describe(&output));
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    for part in [
        "## Class `standard`",
        "## Class `noisy`",
        "## Class `short`",
        "Wilcoxon",
        "## Targets",
    ] {
        assert!(report.contains(part), "{part}:\n{report}");
    }
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    assert!(csv.starts_with("class,instance,seed,"));
    // 3 classes x 3 instances x every model, plus the header.
    assert!(csv.lines().count() > 3 * 3 * 5);
    let svg = std::fs::read_to_string(out.join("boxplot-standard.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("posterior"));
    fails(
        dir.path(),
        &[
            "experiment",
            "learning",
            "--out",
            out.to_str().unwrap(),
            "--instances=1",
        ],
        &["--instances"],
    );
}
