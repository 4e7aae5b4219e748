//! Parsing never panics, and whatever parses can be compiled and evaluated
//! without panicking or producing NaN times.
//!
//! Inputs are random bytes, random JSON-like text, and random mutations of the
//! valid example `examples/lego-cell.json` and its schedule.

use proficio::evaluation::evaluate_mean;
use proficio::evaluation::evaluate_montecarlo;
use proficio::{MonteCarlo, Plan, Problem, Schedule};
use proptest::prelude::*;
use serde_json::{Value, json};

const LEGO: &str = include_str!("../../../examples/lego-cell.json");
const LEGO_SCHEDULE: &str = include_str!("../../../examples/lego-cell.schedule.json");

fn lego_problem() -> Problem {
    Problem::from_json(LEGO).expect("the example problem is valid")
}

/// Calls every text entry point; only panics matter here.
fn parse_everything(problem: &Problem, text: &str) {
    let _ = Problem::from_json(text);
    let _ = proficio::parse::parse_value(text);
    if let Ok(value) = proficio::parse::parse_value(text) {
        let _ = proficio::parse::detect_kind(&value);
    }
    let _ = Schedule::from_json(problem, text);
}

/// Builds, compiles and evaluates; checks what must hold of any valid input.
fn check_problem_and_schedule(problem_text: &str, schedule_text: &str) {
    let Ok(problem) = Problem::from_json(problem_text) else {
        return;
    };
    // A valid problem survives its own file format.
    let again = Problem::from_file(problem.to_file());
    assert!(
        again.is_ok(),
        "to_file of a valid problem is invalid: {again:?}"
    );
    let Ok(schedule) = Schedule::from_json(&problem, schedule_text) else {
        return;
    };
    check_evaluation(&problem, &schedule);
}

fn check_evaluation(problem: &Problem, schedule: &Schedule) {
    let plan = Plan::new(problem, schedule);
    assert_eq!(plan.len(), problem.jobs().len());
    let timing = plan.expected_timing();
    for (j, job) in problem.jobs().iter().enumerate() {
        let (start, finish) = (timing.start[j], timing.finish[j]);
        assert!(
            start >= 0.0 && finish >= start,
            "job `{}`: start {start}, finish {finish} (NaN or backwards)",
            job.name
        );
    }
    let result = evaluate_mean(problem, &plan);
    let makespan = result.makespan.mean;
    assert!(
        makespan >= 0.0 && !makespan.is_nan(),
        "makespan {makespan} is NaN or negative"
    );
    let latest = timing.finish.iter().copied().fold(0.0f64, f64::max);
    assert_eq!(makespan, latest, "the makespan is the latest finish");
    assert_eq!(result.makespan.quantile, makespan);
    assert_eq!(result.deadlines.len(), problem.deadlines().len());
    for d in &result.deadlines {
        assert!(d.p_miss == 0.0 || d.p_miss == 1.0, "{d:?}");
    }
    // A few samples: only that sampling does not panic and stays ordered.
    let mc = evaluate_montecarlo(
        problem,
        &plan,
        MonteCarlo {
            samples: 8,
            seed: 1,
        },
    );
    assert_eq!(mc.deadlines.len(), problem.deadlines().len());
    assert!(mc.makespan.mean >= 0.0, "{:?}", mc.makespan);
}

// ---------------------------------------------------------------- mutations

/// The values that a "set" mutation writes.
fn replacement(index: usize) -> Value {
    match index % 12 {
        0 => Value::Null,
        1 => json!(-1),
        2 => json!(0),
        3 => json!(1e308),
        4 => json!(-1e308),
        5 => json!(""),
        6 => json!("x"),
        7 => json!([]),
        8 => json!({}),
        9 => json!(true),
        10 => json!(u64::MAX),
        _ => json!(i64::MIN),
    }
}

/// One step from a node to a child.
#[derive(Clone, Debug)]
enum Step {
    Key(String),
    Index(usize),
}

fn paths(value: &Value, here: &mut Vec<Step>, out: &mut Vec<Vec<Step>>) {
    out.push(here.clone());
    match value {
        Value::Object(map) => {
            for (key, child) in map {
                here.push(Step::Key(key.clone()));
                paths(child, here, out);
                here.pop();
            }
        }
        Value::Array(list) => {
            for (i, child) in list.iter().enumerate() {
                here.push(Step::Index(i));
                paths(child, here, out);
                here.pop();
            }
        }
        _ => {}
    }
}

fn node_mut<'a>(value: &'a mut Value, path: &[Step]) -> &'a mut Value {
    path.iter().fold(value, |node, step| match step {
        Step::Key(key) => &mut node[key.as_str()],
        Step::Index(i) => &mut node[*i],
    })
}

/// A mutation: what to do, which node (modulo the candidates), and a parameter.
#[derive(Clone, Debug)]
struct Mutation {
    kind: u8,
    node: usize,
    a: usize,
    b: usize,
    /// Mutate the schedule instead of the problem.
    on_schedule: bool,
}

fn mutation() -> impl Strategy<Value = Mutation> {
    (
        0u8..6,
        any::<usize>(),
        any::<usize>(),
        any::<usize>(),
        any::<bool>(),
    )
        .prop_map(|(kind, node, a, b, on_schedule)| Mutation {
            kind,
            node,
            a,
            b,
            on_schedule,
        })
}

/// Applies one mutation to a value; returns a truncation point when that is the mutation.
fn apply(value: &mut Value, m: &Mutation) -> Option<usize> {
    let mut all = Vec::new();
    paths(value, &mut Vec::new(), &mut all);
    let pick = |filter: &dyn Fn(&Value) -> bool, value: &Value| -> Option<Vec<Step>> {
        let candidates: Vec<&Vec<Step>> = all
            .iter()
            .filter(|p| {
                let mut node = value;
                for step in p.iter() {
                    node = match step {
                        Step::Key(k) => &node[k.as_str()],
                        Step::Index(i) => &node[*i],
                    };
                }
                filter(node)
            })
            .collect();
        (!candidates.is_empty()).then(|| candidates[m.node % candidates.len()].clone())
    };
    let non_empty_array = |v: &Value| v.as_array().is_some_and(|a| !a.is_empty());
    match m.kind {
        // Delete a key.
        0 => {
            let path = pick(&|v| v.as_object().is_some_and(|o| !o.is_empty()), value)?;
            let object = node_mut(value, &path).as_object_mut()?;
            let key = object.keys().nth(m.a % object.len())?.clone();
            object.remove(&key);
        }
        // Set a field (any node but the root) to a replacement value.
        1 => {
            if all.len() < 2 {
                return None;
            }
            let path = all[1 + m.node % (all.len() - 1)].clone();
            *node_mut(value, &path) = replacement(m.a);
        }
        // Duplicate an array element.
        2 => {
            let path = pick(&non_empty_array, value)?;
            let list = node_mut(value, &path).as_array_mut()?;
            let i = m.a % list.len();
            let copy = list[i].clone();
            list.insert(m.b % (list.len() + 1), copy);
        }
        // Remove an array element.
        3 => {
            let path = pick(&non_empty_array, value)?;
            let list = node_mut(value, &path).as_array_mut()?;
            let i = m.a % list.len();
            list.remove(i);
        }
        // Swap two array elements.
        4 => {
            let path = pick(&non_empty_array, value)?;
            let list = node_mut(value, &path).as_array_mut()?;
            let (i, j) = (m.a % list.len(), m.b % list.len());
            list.swap(i, j);
        }
        // Truncate the text.
        _ => return Some(m.a),
    }
    None
}

/// Cuts `text` at the char boundary at or before `at % (len + 1)`.
fn truncate(text: &mut String, at: usize) {
    let mut cut = at % (text.len() + 1);
    while !text.is_char_boundary(cut) {
        cut -= 1;
    }
    text.truncate(cut);
}

/// The example problem and schedule after the mutations, as text.
fn mutated(mutations: &[Mutation]) -> (String, String) {
    let mut problem: Value = serde_json::from_str(LEGO).unwrap();
    let mut schedule: Value = serde_json::from_str(LEGO_SCHEDULE).unwrap();
    let (mut cut_problem, mut cut_schedule) = (None, None);
    for m in mutations {
        let (value, cut) = if m.on_schedule {
            (&mut schedule, &mut cut_schedule)
        } else {
            (&mut problem, &mut cut_problem)
        };
        if let Some(at) = apply(value, m) {
            *cut = Some(at);
        }
    }
    let mut problem_text = serde_json::to_string_pretty(&problem).unwrap();
    let mut schedule_text = serde_json::to_string_pretty(&schedule).unwrap();
    if let Some(at) = cut_problem {
        truncate(&mut problem_text, at);
    }
    if let Some(at) = cut_schedule {
        truncate(&mut schedule_text, at);
    }
    (problem_text, schedule_text)
}

// ---------------------------------------------------------------- properties

/// Settings of the properties below; failures are not persisted next to the sources
/// (proptest cannot find this crate's `lib.rs` from an integration test).
fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config(512))]

    #[test]
    fn random_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        let problem = lego_problem();
        parse_everything(&problem, &String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn random_json_like_text_never_panics(
        text in "[\\[\\]{}\":, 0-9.eE+-]{0,40}|\\{\"version\": ?1, ?[\\[\\]{}\":, a-z0-9.eE+-]{0,120}"
    ) {
        let problem = lego_problem();
        parse_everything(&problem, &text);
    }
}

proptest! {
    // Inputs that reach evaluation: twice the cases.
    #![proptest_config(config(1024))]

    #[test]
    fn mutated_examples_never_panic(mutations in proptest::collection::vec(mutation(), 1..=4)) {
        let (problem_text, schedule_text) = mutated(&mutations);
        let problem = lego_problem();
        parse_everything(&problem, &problem_text);
        parse_everything(&problem, &schedule_text);
        check_problem_and_schedule(&problem_text, &schedule_text);
        // The mutated problem with the example's schedule, and the reverse.
        check_problem_and_schedule(&problem_text, LEGO_SCHEDULE);
        check_problem_and_schedule(LEGO, &schedule_text);
    }

    /// Valid but extreme numbers in one skill and one job: the times stay
    /// ordered and free of NaN, whatever the magnitudes.
    #[test]
    fn extreme_valid_numbers_give_no_nan(
        skill in 0usize..18,
        values in proptest::collection::vec(
            prop_oneof![
                Just(0.0), Just(5e-324), Just(1e-300), Just(1.0), Just(1e300),
                Just(1e308), Just(f64::MAX)
            ],
            6,
        ),
        practice in prop_oneof![Just(0u32), Just(1000), Just(u32::MAX - 10)],
    ) {
        let mut problem: Value = serde_json::from_str(LEGO).unwrap();
        let entry = &mut problem["skills"][skill];
        for (field, v) in ["c", "k", "beta", "sd"].iter().zip(&values) {
            entry[*field] = json!(v);
        }
        entry["practice"] = json!(practice);
        if values[0] + values[1] <= 0.0 {
            entry["c"] = json!(1.0);
        }
        let task = entry["task"].as_str().unwrap().to_string();
        let jobs = problem["jobs"].as_array_mut().unwrap();
        let job = jobs.iter_mut().find(|j| j["task"] == json!(task)).unwrap();
        let (lo, hi) = (values[4].min(values[5]), values[4].max(values[5]));
        job["min"] = json!(lo);
        job["max"] = json!(hi);
        let text = problem.to_string();
        let parsed = Problem::from_json(&text);
        prop_assert!(parsed.is_ok(), "{parsed:?}");
        let problem = parsed.unwrap();
        let schedule = Schedule::from_json(&problem, LEGO_SCHEDULE).unwrap();
        check_evaluation(&problem, &schedule);
    }
}

// ---------------------------------------------------------------- regressions

/// `c` and `k` are each finite, but `c + k` overflows to infinity: the
/// expected (clamped) duration of the job is its `max`, not NaN.
#[test]
fn overflowing_curve_mean_is_clamped_not_nan() {
    let mut problem: Value = serde_json::from_str(LEGO).unwrap();
    // skills[0] is alex at build-car; build-car#1 is clamped to [20, 900].
    problem["skills"][0]["c"] = json!(1e308);
    problem["skills"][0]["k"] = json!(1e308);
    let problem = Problem::from_json(&problem.to_string()).expect("c and k are finite and >= 0");
    let schedule = Schedule::from_json(&problem, LEGO_SCHEDULE).unwrap();
    let plan = Plan::new(&problem, &schedule);
    let timing = plan.expected_timing();
    let job = problem.job_by_name("build-car#1").unwrap().index();
    let duration = timing.finish[job] - timing.start[job];
    assert_eq!(duration, 900.0, "timing {timing:?}");
    check_evaluation(&problem, &schedule);
}

/// Two jobs of one task for an agent whose `practice` is the largest u32:
/// the repetition number `practice + 1` must not overflow.
#[test]
fn largest_practice_does_not_overflow() {
    let problem = Problem::from_json(
        &json!({
            "version": 1,
            "agents": [{"id": "ann", "kind": "human"}],
            "skills": [{"agent": "ann", "task": "weld", "c": 50, "k": 30, "beta": 0.5, "sd": 1,
                        "practice": u32::MAX}],
            "jobs": [{"id": "w1", "task": "weld"}, {"id": "w2", "task": "weld"}]
        })
        .to_string(),
    )
    .expect("practice is a u32");
    let schedule = Schedule::from_json(
        &problem,
        r#"{"version": 1, "agents": {"ann": ["w1", "w2"]}}"#,
    )
    .unwrap();
    check_evaluation(&problem, &schedule);
}

/// The mutation machinery itself: no mutation leaves the examples valid, and
/// each kind changes the text.
#[test]
fn mutations_change_the_examples() {
    let (p, s) = mutated(&[]);
    assert!(Problem::from_json(&p).is_ok());
    assert!(Schedule::from_json(&lego_problem(), &s).is_ok());
    for kind in 0..6u8 {
        let m = Mutation {
            kind,
            node: 7,
            a: 3,
            b: 1,
            on_schedule: false,
        };
        let (p2, _) = mutated(&[m]);
        assert_ne!(p2, p, "mutation kind {kind} changes the problem");
    }
    // Some single mutations keep both files valid (so the property reaches
    // the evaluation), most do not.
    let mut valid = 0;
    let mut total = 0;
    for kind in 0..6u8 {
        for node in 0..60 {
            let m = Mutation {
                kind,
                node,
                a: node / 2,
                b: node + 5,
                on_schedule: node % 3 == 0,
            };
            let (p, s) = mutated(&[m]);
            total += 1;
            if let Ok(problem) = Problem::from_json(&p)
                && Schedule::from_json(&problem, &s).is_ok()
            {
                valid += 1;
            }
        }
    }
    assert!(
        valid > total / 20 && valid < total / 2,
        "{valid} of {total} valid"
    );
}
