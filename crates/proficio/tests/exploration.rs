//! Exploration that explores: the diversity term over the choices that exist,
//! honest announcements, and cross-training transfer in the simulated world
//! and in the scheduler's model. Each test fails on the behaviour before
//! these changes (a weight that could not move a kit, "mix it up" said when
//! nothing moved, practice that stayed with its task).

use proficio::format::ProblemFile;
use proficio::learning::{self, UpdateConfig};
use proficio::observations::Observation;
use proficio::online::experiment::pairs_tried;
use proficio::online::session::Settings;
use proficio::online::simulate::{SimulationConfig, with_model_transfer};
use proficio::online::strategy::{EXPLOITING, EXPLORING, OPENING};
use proficio::online::{SessionConfig, Strategy, Team, TeamConfig, simulate};
use proficio::{Plan, Problem, Schedule};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde_json::Value;

const LEGO: &str = include_str!("../../../examples/lego-cell.json");

fn lego() -> ProblemFile {
    proficio::parse::from_text(LEGO).unwrap()
}

/// A simulated session with the command line's defaults but a shorter search.
fn simulation(strategy: Strategy, transfer: f64, generations: usize) -> SimulationConfig {
    SimulationConfig {
        session: SessionConfig {
            strategy,
            rounds: 5,
            seed: 0,
            name: None,
            settings: Settings {
                generations,
                ..Settings::default()
            },
        },
        team: TeamConfig {
            transfer,
            ..TeamConfig::default()
        },
        replan: false,
        model_transfer: Some(transfer),
    }
}

/// Ten explore-exploit sessions on the bundled cell (seeds 0 to 9), shared by
/// the tests that read them.
fn explore_exploit_traces() -> &'static [proficio::online::Trace] {
    static TRACES: std::sync::OnceLock<Vec<proficio::online::Trace>> = std::sync::OnceLock::new();
    TRACES.get_or_init(|| {
        let config = simulation(Strategy::ExploreExploit, 0.0, 100);
        (0..10)
            .map(|seed| simulate(&lego(), &config, seed).unwrap())
            .collect()
    })
}

#[test]
fn explore_exploit_moves_a_kit_by_round_three_on_most_seeds() {
    let moved: Vec<bool> = explore_exploit_traces()
        .iter()
        .map(|trace| trace.rounds[1..3].iter().any(|r| !r.explored.is_empty()))
        .collect();
    let n = moved.iter().filter(|&&m| m).count();
    assert!(
        n > 5,
        "a kit moved by round 3 on {n} of 10 seeds: {moved:?}"
    );
}

#[test]
fn mix_it_up_is_said_exactly_when_some_job_moved() {
    let cell = Problem::from_file(lego()).unwrap();
    let others: Vec<proficio::online::Trace> = [Strategy::Annealed, Strategy::Thompson]
        .into_iter()
        .flat_map(|strategy| {
            (0..2).map(move |seed| simulate(&lego(), &simulation(strategy, 0.0, 30), seed).unwrap())
        })
        .collect();
    for trace in explore_exploit_traces().iter().chain(&others) {
        let (strategy, seed) = (&trace.strategy, trace.seed);
        {
            assert_eq!(trace.rounds[0].announcement, OPENING);
            assert!(trace.rounds[0].explored.is_empty());
            for r in &trace.rounds[1..] {
                let said = if r.explored.is_empty() {
                    EXPLOITING
                } else {
                    EXPLORING
                };
                assert_eq!(
                    r.announcement, said,
                    "{strategy} seed {seed} round {}",
                    r.round
                );
                assert_eq!(r.explore, !r.explored.is_empty());
                for job in &r.explored {
                    assert!(cell.job_by_name(job).is_some(), "unknown job {job}");
                }
            }
            // The session document records the same.
            let document: Value = serde_json::from_str(&trace.session.to_json()).unwrap();
            for (r, entry) in trace
                .rounds
                .iter()
                .zip(document["history"].as_array().unwrap())
            {
                let explored: Vec<&str> = entry["explored"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .map(|j| j.as_str().unwrap())
                    .collect();
                assert_eq!(explored, r.explored);
            }
        }
    }
}

#[test]
fn exploit_never_explores() {
    for seed in 0..3 {
        let trace = simulate(&lego(), &simulation(Strategy::Exploit, 0.0, 40), seed).unwrap();
        for r in &trace.rounds {
            assert!(r.explored.is_empty() && !r.explore);
            assert_ne!(r.announcement, EXPLORING);
        }
    }
}

#[test]
fn explore_exploit_tries_more_person_task_pairs_than_exploit() {
    let explore = explore_exploit_traces()
        .iter()
        .map(|trace| pairs_tried(trace) as f64)
        .sum::<f64>()
        / 10.0;
    let exploit = (0..10)
        .map(|seed| {
            let trace = simulate(&lego(), &simulation(Strategy::Exploit, 0.0, 100), seed).unwrap();
            pairs_tried(&trace) as f64
        })
        .sum::<f64>()
        / 10.0;
    assert!(
        explore >= exploit + 1.0,
        "pairs tried on average: explore-exploit {explore}, exploit {exploit}"
    );
}

/// The trace of a simulated session as the old command line printed it,
/// without the learning states' extra fields (the fixtures were written so).
fn comparable(trace: &proficio::online::Trace) -> Value {
    let mut value = serde_json::to_value(trace).unwrap();
    for round in value["rounds"].as_array_mut().unwrap() {
        let round = round.as_object_mut().unwrap();
        // New in this version; everything else must be as before.
        let explored = round.remove("explored").unwrap();
        assert_eq!(explored, Value::Array(Vec::new()));
        for skill in round["skills"].as_array_mut().unwrap() {
            let skill = skill.as_object_mut().unwrap();
            skill.retain(|k, _| {
                ["agent", "task", "c", "k", "beta", "sd", "practice"].contains(&k.as_str())
            });
        }
    }
    value
}

/// `proficio simulate examples/lego-cell.json --strategy exploit --seed S
/// --json` as it was before transfer and the new diversity term: with
/// transfer 0 every exploit trace is the same, to the bit. (The traces were
/// written again when the search's restart became an iterated local search,
/// which took round 1 of seed 0 and round 5 of seed 1 to other schedules of
/// the same expected makespan, and so to other observations after them.)
#[test]
fn without_transfer_exploit_traces_are_the_old_ones() {
    let fixtures = [
        (include_str!("fixtures/trace-exploit-0.json"), 0, false),
        (include_str!("fixtures/trace-exploit-1.json"), 1, false),
        (
            include_str!("fixtures/trace-exploit-replan-1.json"),
            1,
            true,
        ),
    ];
    for (text, seed, replan) in fixtures {
        let config = SimulationConfig {
            replan,
            ..simulation(Strategy::Exploit, 0.0, Settings::default().generations)
        };
        let trace = simulate(&lego(), &config, seed).unwrap();
        let old: Value = serde_json::from_str(text).unwrap();
        assert_eq!(comparable(&trace), old, "seed {seed}, replan {replan}");
    }
}

/// The first try at a kit after round 1 (a kit the person did not build in
/// round 1), with the true mean duration of the world.
fn first_try_means(transfer: f64, seeds: u64) -> Vec<f64> {
    let config = simulation(Strategy::ExploreExploit, transfer, 30);
    (0..seeds)
        .flat_map(|seed| {
            simulate(&lego(), &config, seed)
                .unwrap()
                .first_tries
                .into_iter()
                .filter(|t| t.round > 1)
                .map(|t| t.true_mean)
        })
        .collect()
}

#[test]
fn with_transfer_first_tries_after_round_one_are_faster_in_the_world() {
    let (with, without) = (first_try_means(0.5, 6), first_try_means(0.0, 6));
    assert!(
        with.len() >= 5 && without.len() >= 5,
        "{} and {} first tries",
        with.len(),
        without.len()
    );
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    let ratio = mean(&with) / mean(&without);
    assert!(
        ratio <= 0.9,
        "first tries with transfer 0.5 take {ratio:.3} of those without"
    );
}

#[test]
fn in_the_world_practice_elsewhere_counts_at_the_transfer_share() {
    let template = lego();
    let cell = Problem::from_file(template.clone()).unwrap();
    let draw = |transfer: f64| {
        let config = TeamConfig {
            transfer,
            ..TeamConfig::default()
        };
        Team::draw(&template, &config, 5).unwrap()
    };
    let (mut plain, mut crossed) = (draw(0.0), draw(0.5));
    // The same people: transfer changes no curve, only what practice counts.
    assert_eq!(
        plain.skill("alex", "build-boat").unwrap().curve,
        crossed.skill("alex", "build-boat").unwrap().curve
    );
    let before = crossed.next_mean("alex", "build-boat").unwrap();
    assert_eq!(before, plain.next_mean("alex", "build-boat").unwrap());
    // Alex builds three other kits.
    let schedule = Schedule::from_file(
        &cell,
        &proficio::parse::from_text(include_str!("../../../examples/lego-cell.schedule.json"))
            .unwrap(),
    )
    .unwrap();
    let alex = cell.agent_by_name("alex").unwrap();
    let others = schedule
        .jobs_of(alex)
        .iter()
        .filter(|&&j| cell.task(cell.job(j).task).name != "build-boat")
        .count() as f64;
    assert!(others > 0.0);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    plain.perform(&cell, &schedule, &mut rng);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    crossed.perform(&cell, &schedule, &mut rng);
    let truth = crossed.skill("alex", "build-boat").unwrap();
    let boat_done = f64::from(truth.practice);
    assert_eq!(
        plain.next_mean("alex", "build-boat").unwrap(),
        truth.mean_after(boat_done)
    );
    let expected = truth.mean_after(boat_done + 0.5 * others);
    let after = crossed.next_mean("alex", "build-boat").unwrap();
    assert!(
        (after - expected).abs() < 1e-9 * expected,
        "{after} against {expected}"
    );
    assert!(after < plain.next_mean("alex", "build-boat").unwrap());
}

/// A person who has practised other kits: the model's planned duration of a
/// first try falls with the skill's transfer, at the effective practice.
#[test]
fn in_the_model_a_first_try_after_practice_elsewhere_is_faster() {
    let mut template = lego();
    for skill in &mut template.skills {
        if skill.agent == "alex" && skill.task != "build-boat" {
            skill.practice = 2;
        }
    }
    let plain = Problem::from_file(template.clone()).unwrap();
    let crossed = Problem::from_file(with_model_transfer(&template, 0.5).unwrap()).unwrap();
    let (alex, boat) = (
        plain.agent_by_name("alex").unwrap(),
        plain.task_by_name("build-boat").unwrap(),
    );
    let skill = crossed.skill(alex, boat).unwrap();
    assert_eq!(skill.elsewhere, 10);
    assert_eq!(skill.transfer, 0.5);
    let curve = skill.curve;
    assert_eq!(
        plain.skill(alex, boat).unwrap().mean_of_repetition(0),
        curve.mean_after(0.0)
    );
    assert_eq!(skill.mean_of_repetition(0), curve.mean_after(5.0));
    assert!(skill.mean_of_repetition(0) < plain.skill(alex, boat).unwrap().mean_of_repetition(0));
    // In a schedule, the boat after two other kits on alex's list counts them too.
    let text = r#"{"version": 1, "agents": {
        "alex": ["build-car#1", "build-plane#1", "build-boat#1"],
        "sam": ["build-robot#1", "build-house#1", "build-tower#1"],
        "sawyer": ["fetch-car#1", "fetch-plane#1", "fetch-boat#1", "fetch-robot#1", "fetch-house#1", "fetch-tower#1"]}}"#;
    let file = proficio::parse::from_text(text).unwrap();
    let mean_of_boat = |problem: &Problem| {
        let schedule = Schedule::from_file(problem, &file).unwrap();
        let plan = Plan::new(problem, &schedule);
        plan.curve_means()[plan.slot(problem.job_by_name("build-boat#1").unwrap())]
    };
    assert_eq!(mean_of_boat(&plain), curve.mean_after(0.0));
    assert_eq!(mean_of_boat(&crossed), curve.mean_after(5.0 + 0.5 * 2.0));
    // A skill's transfer must be a share.
    let mut bad = template.clone();
    bad.skills[0]
        .extra
        .insert("transfer".into(), Value::from(1.5));
    let error = Problem::from_file(bad).unwrap_err().to_string();
    assert!(error.contains("skills[0].transfer"), "{error}");
}

/// The estimators learn on the effective practice: after alex builds other
/// kits, the estimate of a kit they have not built falls with transfer, and
/// an observation is recorded at the practice it was made at.
#[test]
fn updates_record_observations_at_the_effective_practice() {
    let template = with_model_transfer(&lego(), 0.5).unwrap();
    let problem = Problem::from_file(template.clone()).unwrap();
    let alex = problem.agent_by_name("alex").unwrap();
    let task = |name: &str| problem.task_by_name(name).unwrap();
    let observed = [
        Observation {
            agent: alex,
            task: task("build-car"),
            duration: 120.0,
        },
        Observation {
            agent: alex,
            task: task("build-plane"),
            duration: 140.0,
        },
        Observation {
            agent: alex,
            task: task("build-car"),
            duration: 100.0,
        },
    ];
    let updated =
        learning::update(&template, &problem, &observed, &UpdateConfig::default()).unwrap();
    let history = |name: &str| -> Vec<[f64; 2]> {
        let entry = updated
            .skills
            .iter()
            .find(|s| s.agent == "alex" && s.task == name)
            .unwrap();
        serde_json::from_value(entry.extra["history"].clone()).unwrap()
    };
    // The second car came after one car and one plane: 1 + 0.5 * 1.
    assert_eq!(history("build-car"), [[0.0, 120.0], [1.5, 100.0]]);
    assert_eq!(history("build-plane"), [[0.5, 140.0]]);
    // The boat alex never built: its curve is unchanged, but the practice
    // elsewhere (three kits) makes its next repetition faster in the model.
    let next = Problem::from_file(updated).unwrap();
    let boat = task("build-boat");
    assert_eq!(
        next.skill(alex, boat).unwrap().curve,
        problem.skill(alex, boat).unwrap().curve
    );
    assert!(
        next.skill(alex, boat).unwrap().mean_of_repetition(0)
            < problem.skill(alex, boat).unwrap().mean_of_repetition(0)
    );
}
