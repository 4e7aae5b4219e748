//! Tests of the learning models: convergence, statistical improvement with
//! data, positive definite noise estimates, the prior's recovery of known
//! population parameters, and `update` on problems.
//!
//! Statistical checks run over fixed seeds and compare means with tolerances of
//! a few standard errors computed from the same draws, never one draw.

use nalgebra::{Matrix3, Vector3};
use proficio::format::{AgentKind, ProblemFile, SkillEntry};
use proficio::learning::curve::{self, is_positive_definite};
use proficio::learning::posterior::map_fit;
use proficio::learning::prior::{PersonData, PopulationPrior, TaskData, fit_task_prior};
use proficio::learning::{
    self, Estimator, KalmanConfig, KalmanState, Posterior, PosteriorConfig, PriorConfig, Sample,
    SkillState, UpdateConfig,
};
use proficio::observations::{Observation, validate_observations};
use proficio::{InputError, Problem};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

const LEGO: &str = include_str!("../../../examples/lego-cell.json");
const LEGO_OBSERVATIONS: &str = include_str!("../../../examples/lego-cell.observations.json");

fn normal(rng: &mut ChaCha8Rng) -> f64 {
    StandardNormal.sample(rng)
}

/// A population like the generator's: `ln (c, k, beta)` normal around
/// `ln (60, 40, 0.4)` with sds 0.18, 0.22, 0.22, noise sd 6 s.
fn population() -> PopulationPrior {
    PopulationPrior {
        log_mean: Vector3::new(60f64.ln(), 40f64.ln(), 0.4f64.ln()),
        log_covariance: Matrix3::from_diagonal(&Vector3::new(0.18f64.powi(2), 0.05, 0.05)),
        noise_sd: 6.0,
        people: 0,
    }
}

fn draw_person(prior: &PopulationPrior, rng: &mut ChaCha8Rng) -> Vector3<f64> {
    let l = prior.log_covariance.cholesky().unwrap().l();
    let z = Vector3::from_fn(|_, _| normal(rng));
    (prior.log_mean + l * z).map(f64::exp)
}

fn filter_for(prior: &PopulationPrior, theta: Vector3<f64>) -> KalmanState {
    let p = prior.parameter_covariance();
    KalmanState::new(
        theta,
        p,
        p * proficio::learning::prior::DEFAULT_PROCESS_NOISE_SCALE,
        prior.noise_sd * prior.noise_sd,
        false,
    )
}

// ---------------------------------------------------------------- convergence

#[test]
fn the_filter_converges_to_the_true_parameters_on_noise_free_data() {
    let truth = Vector3::new(60.0, 40.0, 0.4);
    let prior = population();
    for alpha in [0.0, 0.5, 0.9, 1.0] {
        // Start 10% off in every parameter; the filter is told the data are accurate.
        let mut kalman = filter_for(&prior, Vector3::new(66.0, 36.0, 0.44));
        kalman.observation_noise = 0.01;
        let config = KalmanConfig { alpha };
        for p in 0..80 {
            let p = f64::from(p);
            kalman.update(p, curve::value(&truth, p), &config);
        }
        // `c` is observed at every repetition; `k` and `beta` only while
        // exp(-0.4 p) is not negligible (the first 15 or so), so they settle
        // within about a percent.
        let rel = (kalman.mean - truth).component_div(&truth).abs();
        assert!(
            rel[0] < 1e-6,
            "alpha {alpha}: {:?} vs {truth:?}",
            kalman.mean
        );
        assert!(
            rel.amax() < 0.015,
            "alpha {alpha}: {:?} vs {truth:?}",
            kalman.mean
        );
        // The next prediction is exact to a hundredth of a second.
        assert!((kalman.predict(80.0) - curve::value(&truth, 80.0)).abs() < 0.01);
    }
}

#[test]
fn the_batch_estimators_converge_on_noise_free_data() {
    let truth = Vector3::new(52.0, 47.0, 0.33);
    let history: Vec<Sample> = (0..40)
        .map(|p| Sample {
            p: f64::from(p),
            y: curve::value(&truth, f64::from(p)),
        })
        .collect();
    // Accurate data, and estimators told so.
    let prior = PopulationPrior {
        noise_sd: 0.5,
        ..population()
    };
    let map = map_fit(&prior, &history).theta();
    let posterior = Posterior::new(&prior, &history, &PosteriorConfig::default());
    let mean = posterior.parameter_mean();
    for (name, theta) in [("map", map), ("posterior", mean)] {
        let rel = (theta - truth).component_div(&truth).amax();
        assert!(rel < 0.02, "{name}: {theta:?} vs {truth:?}");
    }
    assert!((posterior.predict(40.0).0 - curve::value(&truth, 40.0)).abs() < 0.2);
}

/// Mean absolute error of each estimator's prediction of the true curve at a
/// fixed later repetition (25) after `n` observations, over people drawn from
/// the prior: it must fall from 1 to 5 to 20 observations.
#[test]
fn prediction_error_shrinks_as_observations_accumulate() {
    let prior = population();
    const TARGET: f64 = 25.0;
    let checkpoints = [1usize, 5, 20];
    let people = 200;
    let config = PosteriorConfig {
        particles: 400,
        ..PosteriorConfig::default()
    };
    // errors[estimator][checkpoint][person]
    let mut errors = vec![vec![Vec::with_capacity(people); checkpoints.len()]; 3];
    for seed in 0..people as u64 {
        let mut rng = ChaCha8Rng::seed_from_u64(1000 + seed);
        let truth = draw_person(&prior, &mut rng);
        let start = prior.parameter_mean();
        let mut kalman = filter_for(&prior, start);
        let mut history = Vec::new();
        for n in 0..=*checkpoints.last().unwrap() {
            let p = n as f64;
            if let Some(c) = checkpoints.iter().position(|&x| x == n) {
                let target = curve::value(&truth, TARGET);
                let predictions = [
                    kalman.predict(TARGET),
                    curve::value(&map_fit(&prior, &history).theta(), TARGET),
                    Posterior::new(&prior, &history, &config).predict(TARGET).0,
                ];
                for (e, prediction) in predictions.iter().enumerate() {
                    errors[e][c].push((prediction - target).abs());
                }
            }
            let y = curve::value(&truth, p) + prior.noise_sd * normal(&mut rng);
            kalman.update(p, y, &KalmanConfig::default());
            history.push(Sample { p, y });
        }
    }
    for (e, name) in ["kalman", "map", "posterior"].iter().enumerate() {
        for c in 1..checkpoints.len() {
            // Paired differences, earlier minus later: their mean must exceed 3 standard errors.
            let d: Vec<f64> = errors[e][c - 1]
                .iter()
                .zip(&errors[e][c])
                .map(|(a, b)| a - b)
                .collect();
            let mean = d.iter().sum::<f64>() / d.len() as f64;
            let var = d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (d.len() - 1) as f64;
            let se = (var / d.len() as f64).sqrt();
            assert!(
                mean > 3.0 * se,
                "{name}: error after {} observations is not below that after {}: \
                 mean decrease {mean:.3} s, se {se:.3} s",
                checkpoints[c],
                checkpoints[c - 1]
            );
        }
    }
}

#[test]
fn adaptive_noise_covariances_stay_positive_definite() {
    let prior = population();
    for alpha in [0.05, 0.25, 0.5, 0.75, 0.9, 1.0] {
        for seed in 0..20 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let truth = draw_person(&prior, &mut rng);
            let mut kalman = filter_for(&prior, prior.parameter_mean());
            let config = KalmanConfig { alpha };
            for n in 0..150 {
                let p = f64::from(n);
                let mut y = curve::value(&truth, p) + prior.noise_sd * normal(&mut rng);
                // Outliers: ten times, and a tenth of, the prediction.
                if n % 13 == 5 {
                    y = 10.0 * kalman.predict(p);
                } else if n % 17 == 3 {
                    y = 0.1 * kalman.predict(p);
                }
                kalman.update(p, y.max(0.1), &config);
                let where_ = format!("alpha {alpha}, seed {seed}, step {n}");
                assert!(is_positive_definite(&kalman.covariance), "P: {where_}");
                assert!(is_positive_definite(&kalman.process_noise), "Q: {where_}");
                assert!(
                    kalman.observation_noise.is_finite() && kalman.observation_noise > 0.0,
                    "R: {where_}"
                );
                let m = kalman.mean;
                assert!(
                    m.iter().all(|x| x.is_finite()) && m[0] > 0.0 && m[1] >= 0.0 && m[2] > 0.0,
                    "{m:?}: {where_}"
                );
            }
        }
    }
}

// ---------------------------------------------------------------- prior

/// Durations of `people` people drawn from `truth`, `reps` repetitions each.
fn synthetic_task(truth: &PopulationPrior, people: usize, reps: u32, seed: u64) -> TaskData {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    TaskData {
        name: "weld".into(),
        people: (0..people)
            .map(|i| {
                let theta = draw_person(truth, &mut rng);
                PersonData {
                    name: format!("p{i}"),
                    durations: (0..reps)
                        .map(|p| {
                            let f = curve::value(&theta, f64::from(p));
                            (p, (f + truth.noise_sd * normal(&mut rng)).max(1.0))
                        })
                        .collect(),
                    elsewhere: Vec::new(),
                }
            })
            .collect(),
    }
}

#[test]
fn the_prior_reproduces_known_population_parameters() {
    let mut truth = population();
    truth.log_covariance[(0, 1)] = 0.5 * 0.18 * 0.05f64.sqrt();
    truth.log_covariance[(1, 0)] = truth.log_covariance[(0, 1)];
    let n = 200;
    let task = synthetic_task(&truth, n, 15, 7);
    let config = PriorConfig {
        bootstrap: 0,
        ..PriorConfig::default()
    };
    let fitted = fit_task_prior(&task, &config).unwrap().population;
    for i in 0..3 {
        let sd = truth.log_covariance[(i, i)].sqrt();
        // The mean of n people's log-parameters: se = sd / sqrt(n) (plus a little
        // of each person's fitting noise); 4 se.
        let se = sd / (n as f64).sqrt();
        assert!(
            (fitted.log_mean[i] - truth.log_mean[i]).abs() < 4.0 * se,
            "log mean {i}: {} vs {}",
            fitted.log_mean[i],
            truth.log_mean[i]
        );
        // A standard deviation from n people: relative se about 1 / sqrt(2 n); 4 se.
        let fitted_sd = fitted.log_covariance[(i, i)].sqrt();
        assert!(
            (fitted_sd - sd).abs() < 4.0 * sd / (2.0 * n as f64).sqrt(),
            "log sd {i}: {fitted_sd} vs {sd}"
        );
    }
    // The correlation of ln c and ln k (0.5): se about (1 - r^2) / sqrt(n) = 0.053; 4 se.
    let r = fitted.log_covariance[(0, 1)]
        / (fitted.log_covariance[(0, 0)] * fitted.log_covariance[(1, 1)]).sqrt();
    assert!((r - 0.5).abs() < 0.21, "correlation {r}");
    // The noise sd from 3000 residuals: relative se 1 / sqrt(2 * 3000) = 1.3%; 4 se.
    assert!(
        (fitted.noise_sd / truth.noise_sd - 1.0).abs() < 0.052,
        "noise {}",
        fitted.noise_sd
    );
}

#[test]
fn the_filter_covariance_is_between_people_not_the_standard_error() {
    let truth = population();
    let n = 40;
    let task = synthetic_task(&truth, n, 12, 3);
    let config = PriorConfig {
        bootstrap: 40,
        ..PriorConfig::default()
    };
    let prior = fit_task_prior(&task, &config).unwrap();
    let between = prior.population.parameter_covariance();
    let expected = truth.parameter_covariance();
    for i in 0..3 {
        // Within 40% of the true between-person variance (se of a variance from 40
        // people is about sqrt(2 / 40) = 22%).
        assert!(
            (between[(i, i)] / expected[(i, i)] - 1.0).abs() < 0.45,
            "{i}: {} vs {}",
            between[(i, i)],
            expected[(i, i)]
        );
        // The bootstrap's covariance of the mean is about n times smaller.
        let ratio = between[(i, i)] / prior.mean_covariance[(i, i)];
        assert!(
            ratio > 0.25 * n as f64 && ratio < 4.0 * n as f64,
            "{i}: ratio {ratio}"
        );
    }
    let p = prior.filter_covariance();
    assert!(is_positive_definite(&p));
    assert!(p[(0, 0)] > between[(0, 0)]);
}

#[test]
fn the_population_prediction_is_the_average_of_curves() {
    // A wide spread of learning rates: the average curve decays more slowly than
    // the curve of the average person.
    let truth = PopulationPrior {
        log_mean: Vector3::new(50f64.ln(), 50f64.ln(), 0.5f64.ln()),
        log_covariance: Matrix3::from_diagonal(&Vector3::new(0.01, 0.01, 0.6f64.powi(2))),
        noise_sd: 2.0,
        people: 0,
    };
    let task = synthetic_task(&truth, 150, 12, 11);
    let mut csv = String::from("person,task,repetition,duration\n");
    for person in &task.people {
        for (p, y) in &person.durations {
            csv.push_str(&format!("{},weld,{p},{y}\n", person.name));
        }
    }
    let config = PriorConfig {
        bootstrap: 0,
        ..PriorConfig::default()
    };
    let skills = learning::prior_skills(&csv, "new", None, &config).unwrap();
    let skill = &skills[0];
    let theta = Vector3::new(skill.c, skill.k, skill.beta);
    // The true average of curves at p = 4, by 200000 draws (se < 0.02 s).
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let draws = 200_000;
    let average: f64 = (0..draws)
        .map(|_| curve::value(&draw_person(&truth, &mut rng), 4.0))
        .sum::<f64>()
        / f64::from(draws);
    let at_mean = curve::value(&truth.parameter_mean(), 4.0);
    let written = curve::value(&theta, 4.0);
    assert!(
        (average - at_mean).abs() > 2.0,
        "the test needs distinct curves: {average} vs {at_mean}"
    );
    // 150 people: the estimate's own se at p = 4 is about sd / sqrt(150) ~ 0.8 s.
    assert!(
        (written - average).abs() < 2.5,
        "written {written}, average of curves {average}, curve of mean parameters {at_mean}"
    );
    assert!((written - average).abs() < (written - at_mean).abs());
}

#[test]
fn too_few_people_or_repetitions_name_the_task() {
    let truth = population();
    let few = synthetic_task(&truth, 3, 10, 1);
    let e = fit_task_prior(&few, &PriorConfig::default()).unwrap_err();
    assert!(e.to_string().contains("task `weld`"), "{e}");
    assert!(e.to_string().contains("at least 5 people"), "{e}");
    let short = synthetic_task(&truth, 10, 2, 1);
    let e = fit_task_prior(&short, &PriorConfig::default()).unwrap_err();
    assert!(e.to_string().contains("distinct repetitions"), "{e}");
}

// ---------------------------------------------------------------- update

fn lego() -> (ProblemFile, Problem) {
    let file: ProblemFile = proficio::parse::from_text(LEGO).unwrap();
    let problem = Problem::from_file(file.clone()).unwrap();
    (file, problem)
}

fn observe(problem: &Problem, entries: &[(&str, &str, f64)]) -> Vec<Observation> {
    let file = proficio::format::ObservationsFile {
        version: 1,
        round: None,
        observations: entries
            .iter()
            .map(|&(a, t, d)| proficio::format::ObservationEntry {
                agent: a.into(),
                task: t.into(),
                duration: d,
                job: None,
                finish: None,
            })
            .collect(),
    };
    validate_observations(problem, &file).unwrap()
}

fn skill<'a>(file: &'a ProblemFile, agent: &str, task: &str) -> &'a SkillEntry {
    file.skills
        .iter()
        .find(|s| s.agent == agent && s.task == task)
        .unwrap()
}

#[test]
fn update_works_on_skills_without_learning_state() {
    let (file, problem) = lego();
    let obs_file = proficio::parse::from_text(LEGO_OBSERVATIONS).unwrap();
    let observations = validate_observations(&problem, &obs_file).unwrap();
    for estimator in Estimator::ALL {
        let config = UpdateConfig {
            estimator,
            ..UpdateConfig::default()
        };
        let out = learning::update(&file, &problem, &observations, &config).unwrap();
        Problem::from_file(out.clone()).expect("the updated problem is valid");
        let car = skill(&out, "alex", "build-car");
        assert_eq!(car.practice, 1);
        assert_eq!(car.extra["estimator"], estimator.as_str());
        assert_eq!(car.extra["history"], serde_json::json!([[0.0, 131.0]]));
        // 131 s observed against a prediction of 132 s: the curve barely moves.
        assert!((car.c + car.k - 132.0).abs() < 6.0, "{car:?}");
        // Skills not observed are untouched.
        assert_eq!(
            skill(&out, "alex", "build-boat"),
            skill(&file, "alex", "build-boat")
        );
    }
    // The same input gives the same output.
    let update = || learning::update(&file, &problem, &observations, &UpdateConfig::default());
    assert_eq!(update().unwrap(), update().unwrap());
}

#[test]
fn robots_keep_a_flat_curve() {
    let (file, problem) = lego();
    let observations = observe(
        &problem,
        &[
            ("sawyer", "fetch-car", 25.0),
            ("sawyer", "fetch-car", 24.0),
            ("sawyer", "fetch-car", 250.0),
        ],
    );
    for estimator in Estimator::ALL {
        let config = UpdateConfig {
            estimator,
            ..UpdateConfig::default()
        };
        let out = learning::update(&file, &problem, &observations, &config).unwrap();
        let s = skill(&out, "sawyer", "fetch-car");
        assert_eq!((s.k, s.beta, s.practice), (0.0, 0.0, 3));
        assert!(s.c > 20.0 && s.c.is_finite() && s.sd.is_finite(), "{s:?}");
        assert_eq!(s.extra["estimator"], "kalman");
    }
}

#[test]
fn repeated_updates_with_outliers_stay_in_range() {
    let (mut file, _) = lego();
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for estimator in Estimator::ALL {
        for round in 0..40 {
            let problem = Problem::from_file(file.clone()).unwrap();
            let s = skill(&file, "sam", "build-tower");
            let predicted = s.c + s.k * (-s.beta * f64::from(s.practice)).exp();
            let duration = match round % 9 {
                4 => 10.0 * predicted,
                7 => 0.1 * predicted,
                _ => 70.0 + 35.0 * (-0.5 * f64::from(round)).exp() + 9.0 * normal(&mut rng),
            };
            let observations = observe(&problem, &[("sam", "build-tower", duration.max(1.0))]);
            let config = UpdateConfig {
                estimator,
                ..UpdateConfig::default()
            };
            let out = learning::update(&file, &problem, &observations, &config).unwrap();
            // Through text, as a user would chain updates.
            let text = serde_json::to_string(&out).unwrap();
            file = proficio::parse::from_text(&text).unwrap();
            let s = skill(&file, "sam", "build-tower");
            assert!(
                s.c > 0.0 && s.k >= 0.0 && s.beta > 0.0 && s.sd > 0.0,
                "{estimator:?} round {round}: {s:?}"
            );
            assert!([s.c, s.k, s.beta, s.sd].iter().all(|x| x.is_finite()));
            Problem::from_file(file.clone()).unwrap();
        }
    }
    let s = skill(&file, "sam", "build-tower");
    assert_eq!(s.practice, 120);
    assert_eq!(s.extra["history"].as_array().unwrap().len(), 120);
}

#[test]
fn a_prior_skill_updates_and_moves_towards_the_person() {
    let truth = population();
    let task = synthetic_task(&truth, 30, 10, 21);
    let config = PriorConfig {
        bootstrap: 10,
        ..PriorConfig::default()
    };
    let prior = fit_task_prior(&task, &config).unwrap();
    let entry = learning::skill_from_prior(&prior, "ann", 0.01, &PosteriorConfig::default());
    let state = SkillState::read("skills[0]", &entry, AgentKind::Human).unwrap();
    assert_eq!(state.population, prior.population);
    assert!(state.history.is_empty());
    // A slow person: 30% slower than the population curve, every time.
    let mut state = state;
    let population_curve = Vector3::new(entry.c, entry.k, entry.beta);
    for p in 0..8 {
        let p = f64::from(p);
        state.observe(
            p,
            1.3 * curve::value(&population_curve, p),
            &KalmanConfig::default(),
        );
    }
    for estimator in Estimator::ALL {
        let e = state.estimate(estimator, 8.0, &PosteriorConfig::default());
        let ratio = curve::value(&e.theta, 8.0) / curve::value(&population_curve, 8.0);
        assert!(ratio > 1.15 && ratio < 1.45, "{estimator:?}: {ratio}");
    }
}

#[test]
fn malformed_learning_fields_are_named() {
    let (file, problem) = lego();
    let observations = observe(&problem, &[("alex", "build-car", 120.0)]);
    for (field, value, expected) in [
        (
            "covariance",
            serde_json::json!([[1.0, 0.0], [0.0, 1.0]]),
            "skills[0].covariance: expected a 3x3 array",
        ),
        (
            "covariance",
            serde_json::json!([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]),
            "skills[0].covariance: the matrix must be positive definite",
        ),
        (
            "covariance",
            serde_json::json!([[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
            "symmetric",
        ),
        (
            "observation_noise",
            serde_json::json!(-2.0),
            "skills[0].observation_noise",
        ),
        (
            "estimator",
            serde_json::json!("magic"),
            "skills[0].estimator",
        ),
        (
            "history",
            serde_json::json!([[0.0, -5.0]]),
            "skills[0].history[0]",
        ),
        (
            "population",
            serde_json::json!({"log_mean": [1.0, 2.0, 3.0]}),
            "skills[0].population",
        ),
        (
            "filter_mean",
            serde_json::json!([0.0, 1.0, 1.0]),
            "skills[0].filter_mean",
        ),
    ] {
        let mut bad = file.clone();
        bad.skills[0].extra.insert(field.into(), value);
        let e: InputError =
            learning::update(&bad, &problem, &observations, &UpdateConfig::default()).unwrap_err();
        assert!(e.to_string().contains(expected), "{field}: {e}");
    }
}

// ---------------------------------------------------------------- learning across tasks

/// The generator's people: `curves[task][row] = ((c, k, beta), noise sd)`, from
/// one generated problem of `people` humans and `tasks` tasks.
fn generator_curves(people: usize, tasks: usize, seed: u64) -> Vec<Vec<(Vector3<f64>, f64)>> {
    use proficio::generate::{GeneratorConfig, generate};
    let config = GeneratorConfig {
        jobs: tasks,
        agents: people,
        humans: Some(people),
        repetitions: 1,
        ..GeneratorConfig::default()
    };
    let file = generate(&config, seed).unwrap();
    (1..=tasks)
        .map(|t| {
            let task = format!("task-{t}");
            let column: Vec<_> = file
                .skills
                .iter()
                .filter(|s| s.task == task)
                .map(|s| (Vector3::new(s.c, s.k, s.beta), s.sd))
                .collect();
            assert_eq!(column.len(), people);
            column
        })
        .collect()
}

/// `rows[task][person]`: which row of a task's curves is a person's. Shared:
/// the same row at every task (the generator's people). Not shared: a
/// shuffle per task, which keeps every task's population of curves and
/// removes the person effect.
fn assignment(people: usize, tasks: usize, shared: bool, seed: u64) -> Vec<Vec<usize>> {
    use rand::RngExt;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..tasks)
        .map(|_| {
            let mut rows: Vec<usize> = (0..people).collect();
            if !shared {
                for i in (1..people).rev() {
                    rows.swap(i, rng.random_range(0..=i));
                }
            }
            rows
        })
        .collect()
}

fn durations(curve: &(Vector3<f64>, f64), reps: u32, rng: &mut ChaCha8Rng) -> Vec<Sample> {
    (0..reps)
        .map(|p| {
            let p = f64::from(p);
            Sample {
                p,
                y: (curve::value(&curve.0, p) + curve.1 * normal(rng)).max(1.0),
            }
        })
        .collect()
}

/// Squared errors of the predicted mean of a first repetition, plain and informed prior.
#[derive(Debug, Default)]
struct FirstRepetition {
    /// The estimated person effect (average over problems).
    share: [f64; 3],
    /// Per new person, the mean over the tasks of the squared error against the
    /// true expected duration `c + k`: (plain, informed).
    per_person: Vec<(f64, f64)>,
    /// The same against a sampled first duration (noise included), summed.
    observed: (f64, f64),
}

impl FirstRepetition {
    fn rmse(&self) -> (f64, f64) {
        let n = self.per_person.len() as f64;
        let (p, i) = self
            .per_person
            .iter()
            .fold((0.0, 0.0), |(p, i), e| (p + e.0, i + e.1));
        ((p / n).sqrt(), (i / n).sqrt())
    }

    fn rmse_observed(&self) -> (f64, f64) {
        let n = self.per_person.len() as f64 * TASKS as f64;
        ((self.observed.0 / n).sqrt(), (self.observed.1 / n).sqrt())
    }

    /// Mean over people of (informed - plain) squared error, and its standard error.
    fn difference(&self) -> (f64, f64) {
        let d: Vec<f64> = self.per_person.iter().map(|e| e.1 - e.0).collect();
        let n = d.len() as f64;
        let mean = d.iter().sum::<f64>() / n;
        let var = d.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
        (mean, (var / n).sqrt())
    }

    /// The RMSE ratio informed / plain, and a standard error of it by the
    /// delta method on the per-person squared errors.
    fn ratio(&self) -> (f64, f64) {
        let (plain, informed) = self.rmse();
        let r2 = (informed / plain).powi(2);
        // Var(mean_i / mean_p) ~ Var(e_i - r2 e_p) / (n mean_p^2).
        let n = self.per_person.len() as f64;
        let z: Vec<f64> = self.per_person.iter().map(|e| e.1 - r2 * e.0).collect();
        let mean = z.iter().sum::<f64>() / n;
        let var = z.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
        let se_r2 = (var / n).sqrt() / (plain * plain);
        (r2.sqrt(), se_r2 / (2.0 * r2.sqrt()))
    }

    /// Prints the measurement under `label` (seen with `--nocapture`).
    fn report(&self, label: &str) {
        eprintln!(
            "{label}: estimated share {:.3?}; RMSE of the first repetition's mean (vs c + k) \
             plain {:.2} s, informed {:.2} s, ratio {:.3} (se {:.3}); vs a sampled duration {:.2?}; \
             informed - plain squared error {:.2} (se {:.2})",
            self.share,
            self.rmse().0,
            self.rmse().1,
            self.ratio().0,
            self.ratio().1,
            self.rmse_observed(),
            self.difference().0,
            self.difference().1,
        );
    }
}

/// The claim both settings of the measurement make: where people's speed is
/// shared across tasks, the informed prior's RMSE is at least a quarter lower
/// and significantly lower; where it is not, the informed prior is no worse
/// beyond noise.
fn assert_informed_prior_helps_only_when_shared(with: &FirstRepetition, without: &FirstRepetition) {
    let (ratio, _) = with.ratio();
    assert!(ratio < 0.75, "shared: RMSE ratio {ratio}");
    let (d, se) = with.difference();
    assert!(d < -4.0 * se, "shared: {d} (se {se})");
    let (d, se) = without.difference();
    assert!(d < 3.0 * se, "not shared: {d} (se {se})");
    assert!(
        without.ratio().0 < 1.01,
        "not shared: {:?}",
        without.ratio()
    );
}

/// Tasks of each generated problem of [`first_repetitions`].
const TASKS: usize = 6;

/// The measurement on each generated problem (`seeds`): a pilot of
/// `pilot` people doing `pilot_reps` repetitions of each of the 6 tasks gives
/// the task priors and the person effect; then each of `people` new people
/// does 3 repetitions of 5 tasks, and the mean of their first repetition of
/// the sixth (each task in turn) is predicted by the posterior predictive
/// under the plain prior and under the informed one. Returns (people's speed
/// shared, not shared). Both conditions have the same curves and durations
/// at every task, only who is who differs, so one prior fit serves both.
fn first_repetitions(
    seeds: &[u64],
    pilot: usize,
    pilot_reps: u32,
    people: usize,
) -> [FirstRepetition; 2] {
    use proficio::learning::PersonEffect;
    use proficio::learning::prior::PopulationData;
    let config = PriorConfig {
        bootstrap: 0,
        ..PriorConfig::default()
    };
    let posterior = PosteriorConfig::default();
    let mut out: [FirstRepetition; 2] = Default::default();
    for &seed in seeds {
        let curves = generator_curves(pilot + people, TASKS, seed);
        let mut rng = ChaCha8Rng::seed_from_u64(seed + 1000);
        // Every row's durations: the pilot's repetitions, a new person's 3, and a first repetition.
        let pilot_data: Vec<Vec<Vec<(u32, f64)>>> = curves
            .iter()
            .map(|column| {
                column[..pilot]
                    .iter()
                    .map(|c| {
                        durations(c, pilot_reps, &mut rng)
                            .iter()
                            .map(|s| (s.p as u32, s.y))
                            .collect()
                    })
                    .collect()
            })
            .collect();
        let seen: Vec<Vec<Vec<Sample>>> = curves
            .iter()
            .map(|column| {
                column[pilot..]
                    .iter()
                    .map(|c| durations(c, 3, &mut rng))
                    .collect()
            })
            .collect();
        let first: Vec<Vec<f64>> = curves
            .iter()
            .map(|column| {
                column[pilot..]
                    .iter()
                    .map(|c| c.0[0] + c.0[1] + c.1 * normal(&mut rng))
                    .collect()
            })
            .collect();
        let data_of = |rows: &[Vec<usize>]| PopulationData {
            tasks: (0..TASKS)
                .map(|t| TaskData {
                    name: format!("task-{t}"),
                    people: (0..pilot)
                        .map(|i| PersonData {
                            name: format!("pilot{i}"),
                            durations: pilot_data[t][rows[t][i]].clone(),
                            elsewhere: Vec::new(),
                        })
                        .collect(),
                })
                .collect(),
        };
        let unshuffled = data_of(&assignment(pilot, TASKS, true, 0));
        let priors: Vec<_> = unshuffled
            .tasks
            .iter()
            .map(|t| fit_task_prior(t, &config).unwrap())
            .collect();
        let populations: Vec<PopulationPrior> = priors.iter().map(|p| p.population).collect();
        let plain: Vec<f64> = populations
            .iter()
            .map(|p| Posterior::new(p, &[], &posterior).predict(0.0).0)
            .collect();
        for (shared, result) in [true, false].into_iter().zip(out.iter_mut()) {
            let pilot_rows = assignment(pilot, TASKS, shared, seed + 1);
            let effect = PersonEffect::estimate(&data_of(&pilot_rows), &priors);
            for j in 0..3 {
                result.share[j] += effect.share[j] / seeds.len() as f64;
            }
            let rows = assignment(people, TASKS, shared, seed + 2);
            for person in 0..people {
                let (mut p2, mut i2) = (0.0, 0.0);
                for t in 0..TASKS {
                    let others: Vec<(&PopulationPrior, &[Sample])> = (0..TASKS)
                        .filter(|&s| s != t)
                        .map(|s| (&populations[s], seen[s][rows[s][person]].as_slice()))
                        .collect();
                    let prior = effect.informed_prior(&populations[t], &others);
                    let mean = Posterior::new(&prior, &[], &posterior).predict(0.0).0;
                    let row = rows[t][person];
                    let truth = curves[t][pilot + row].0[0] + curves[t][pilot + row].0[1];
                    p2 += (plain[t] - truth).powi(2) / TASKS as f64;
                    i2 += (mean - truth).powi(2) / TASKS as f64;
                    result.observed.0 += (plain[t] - first[t][row]).powi(2);
                    result.observed.1 += (mean - first[t][row]).powi(2);
                }
                result.per_person.push((p2, i2));
            }
        }
    }
    out
}

/// The measurement of issue 8 with the generator's people: learning across
/// tasks lowers the error of the first-repetition prediction of an untried
/// task by at least a quarter when people's speed is shared, and costs nothing
/// measurable when it is not (the same curves, people shuffled per task). The
/// task priors and the person effect come from a generated pilot of 30 people
/// (6 repetitions of each task), as they would in a cell. Run with
/// `--nocapture` for the numbers.
#[test]
fn learning_across_tasks_predicts_untried_tasks_of_generated_people_better() {
    let [with, without] = first_repetitions(&[11, 12], 30, 6, 100);
    with.report("generator, shared");
    without.report("generator, not shared");
    assert_informed_prior_helps_only_when_shared(&with, &without);
    // Not shared: the estimate also finds (about) no person effect for c and k.
    assert!(
        without.share[0] < 0.2 && without.share[1] < 0.2,
        "{:?}",
        without.share
    );
}

const LEGO_PILOT: &str = include_str!("../../../examples/lego-pilot.csv");

/// The bundled pilot's task priors (no bootstrap), fitted once.
fn lego_pilot_priors() -> &'static (
    proficio::learning::prior::PopulationData,
    Vec<learning::TaskPrior>,
) {
    static PRIORS: std::sync::OnceLock<(
        proficio::learning::prior::PopulationData,
        Vec<learning::TaskPrior>,
    )> = std::sync::OnceLock::new();
    PRIORS.get_or_init(|| {
        let data = proficio::learning::prior::parse_population_csv(LEGO_PILOT).unwrap();
        let config = PriorConfig {
            bootstrap: 0,
            ..PriorConfig::default()
        };
        let priors = data
            .tasks
            .iter()
            .map(|t| fit_task_prior(t, &config).unwrap())
            .collect();
        (data, priors)
    })
}

/// A person's true `(c, k, beta)` at every task, drawn around the tasks'
/// priors with `share` of each whitened deviation common to all tasks (the
/// model of `learning::person`): what a simulated team does.
fn draw_person_across(
    priors: &[PopulationPrior],
    share: f64,
    rng: &mut ChaCha8Rng,
) -> Vec<Vector3<f64>> {
    let w = Vector3::from_fn(|_, _| normal(rng));
    priors
        .iter()
        .map(|p| {
            let eta = Vector3::from_fn(|_, _| normal(rng));
            let u = share.sqrt() * w + (1.0 - share).sqrt() * eta;
            let l = p.log_covariance.cholesky().unwrap().l();
            (p.log_mean + l * u).map(f64::exp)
        })
        .collect()
}

/// The measurement in the simulated study's setting: the scheduler's task
/// priors are the truth (the bundled pilot's), a simulated pilot of 20 people
/// (5 repetitions of each task, like the bundled one) gives the person effect,
/// and each of `people` new people does 3 repetitions of 5 tasks before the
/// first repetition of the sixth is predicted.
fn first_repetitions_simulated(share: f64, people: usize, seed: u64) -> FirstRepetition {
    use proficio::learning::PersonEffect;
    use proficio::learning::prior::PopulationData;
    let (_, fitted) = lego_pilot_priors();
    let priors: Vec<PopulationPrior> = fitted.iter().map(|p| p.population).collect();
    assert_eq!(priors.len(), TASKS);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let pilot: Vec<Vec<Vector3<f64>>> = (0..20)
        .map(|_| draw_person_across(&priors, share, &mut rng))
        .collect();
    let data = PopulationData {
        tasks: (0..TASKS)
            .map(|t| TaskData {
                name: fitted[t].task.clone(),
                people: pilot
                    .iter()
                    .enumerate()
                    .map(|(i, person)| PersonData {
                        name: format!("sim{i}"),
                        durations: durations(&(person[t], priors[t].noise_sd), 5, &mut rng)
                            .iter()
                            .map(|s| (s.p as u32, s.y))
                            .collect(),
                        elsewhere: Vec::new(),
                    })
                    .collect(),
            })
            .collect(),
    };
    let effect = PersonEffect::estimate(&data, fitted);
    let posterior = PosteriorConfig::default();
    let plain: Vec<f64> = priors
        .iter()
        .map(|p| Posterior::new(p, &[], &posterior).predict(0.0).0)
        .collect();
    let mut result = FirstRepetition {
        share: effect.share,
        ..FirstRepetition::default()
    };
    for _ in 0..people {
        let person = draw_person_across(&priors, share, &mut rng);
        let seen: Vec<Vec<Sample>> = (0..TASKS)
            .map(|t| durations(&(person[t], priors[t].noise_sd), 3, &mut rng))
            .collect();
        let (mut p2, mut i2) = (0.0, 0.0);
        for t in 0..TASKS {
            let others: Vec<(&PopulationPrior, &[Sample])> = (0..TASKS)
                .filter(|&s| s != t)
                .map(|s| (&priors[s], seen[s].as_slice()))
                .collect();
            let prior = effect.informed_prior(&priors[t], &others);
            let mean = Posterior::new(&prior, &[], &posterior).predict(0.0).0;
            let truth = person[t][0] + person[t][1];
            let first = truth + priors[t].noise_sd * normal(&mut rng);
            p2 += (plain[t] - truth).powi(2) / TASKS as f64;
            i2 += (mean - truth).powi(2) / TASKS as f64;
            result.observed.0 += (plain[t] - first).powi(2);
            result.observed.1 += (mean - first).powi(2);
        }
        result.per_person.push((p2, i2));
    }
    result
}

/// The same measurement in the simulated study's setting (people drawn around
/// the bundled pilot's priors, a person effect of 0.7 or none, the effect
/// estimated from a simulated pilot of 20 people).
#[test]
fn learning_across_tasks_predicts_untried_tasks_of_simulated_people_better() {
    let with = first_repetitions_simulated(0.7, 200, 21);
    let without = first_repetitions_simulated(0.0, 200, 22);
    with.report("simulated, share 0.7");
    without.report("simulated, share 0");
    assert_informed_prior_helps_only_when_shared(&with, &without);
}

/// The person effect of the bundled pilot: finite, in range, the same from
/// the CSV text as from the parsed data; none for a file of one task.
#[test]
fn the_lego_pilot_has_a_finite_person_effect() {
    use proficio::learning::PersonEffect;
    use proficio::learning::person::MAX_SHARE;
    let (data, priors) = lego_pilot_priors();
    let effect = PersonEffect::estimate(data, priors);
    eprintln!("lego pilot: person effect {:.3?}", effect.share);
    for s in effect.share {
        assert!(
            s.is_finite() && (0.0..=MAX_SHARE).contains(&s),
            "{effect:?}"
        );
    }
    let config = PriorConfig::default();
    assert_eq!(
        learning::person_effect(LEGO_PILOT, &config).unwrap(),
        Some(effect)
    );
    let one: String = LEGO_PILOT
        .lines()
        .filter(|l| l.starts_with("person") || l.contains(",build-car,"))
        .map(|l| format!("{l}\n"))
        .collect();
    assert_eq!(learning::person_effect(&one, &config).unwrap(), None);
    assert!(
        learning::person_effect("person,task,repetition,duration\na,t,0,x\n", &config).is_err()
    );
}

#[test]
fn the_next_mean_is_the_curve_at_the_practice_that_counts() {
    let skill = |task: &str, practice: u32| SkillEntry {
        agent: "ann".into(),
        task: task.into(),
        c: 30.0,
        k: 40.0,
        beta: 0.5,
        sd: 2.0,
        practice,
        extra: Default::default(),
    };
    let mut skills = vec![skill("weld", 2), skill("glue", 4)];
    let curve = proficio::LearningCurve {
        c: 30.0,
        k: 40.0,
        beta: 0.5,
    };
    // Without transfer only the task's own repetitions count.
    assert_eq!(
        proficio::learning::next_mean_of(&skills, 0),
        curve.mean_after(2.0)
    );
    skills[0].extra.insert(
        proficio::model::TRANSFER_FIELD.into(),
        serde_json::json!(0.25),
    );
    // With it, a quarter of the four repetitions of glue counts toward weld.
    assert_eq!(
        proficio::learning::next_mean_of(&skills, 0),
        curve.mean_after(3.0)
    );
    assert_eq!(
        proficio::learning::next_mean_of(&skills, 1),
        curve.mean_after(4.0)
    );
}
