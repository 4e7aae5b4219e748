//! Learning each person's curve: a population prior, and updates of a person's
//! curve from the durations observed.
//!
//! - [`curve`]: the curve `c + k exp(-beta p)`, its gradients, and the
//!   least-squares solver behind every fit (on `ln (c, k, beta)`, so fitted
//!   parameters are positive).
//! - [`prior`]: population files (`person,task,repetition,duration`) and the
//!   hierarchical fit of how people differ ([`prior::PopulationPrior`]), with
//!   the bootstrap over people.
//! - [`kalman`]: the paper's extended Kalman filter with the adaptive noise
//!   covariances of Akhlaghi, Zhou and Huang (2017).
//! - [`posterior`]: the empirical-Bayes MAP refit and the importance-sampled
//!   posterior predictive mean under the population prior.
//! - [`state`]: a skill's learning state in its extra fields.
//! - [`person`]: learning across tasks, a person effect shared by all of a
//!   person's tasks ([`PersonEffect`]), estimated from the population data.
//! - [`transfer`]: transfer across tasks (cross-training), the share `tau` of
//!   a person's practice at their other tasks that counts toward a task,
//!   estimated from the order of a population file's rows.
//! - [`experiment`]: the paper's learning protocol as pure computation.
//!
//! [`prior_skills`] gives a new person's skill entries from a population file
//! (with the transfer across tasks of [`prior_transfer`] when the file
//! identifies it); [`update`] applies observations to a problem. Which
//! estimator writes the curve is an [`Estimator`]; every estimator's state is
//! advanced by every observation, so the choice can change from one update to
//! the next.
//!
//! ```
//! use proficio::learning::{self, PriorConfig};
//!
//! let mut csv = String::from("person,task,repetition,duration\n");
//! for (i, c) in [50.0, 55.0, 60.0, 65.0, 70.0, 58.0].iter().enumerate() {
//!     for p in 0..6 {
//!         let d = c + 40.0 * (-0.5 * p as f64).exp() + (i + p) as f64 % 3.0;
//!         csv.push_str(&format!("person{i},weld,{p},{d:.1}\n"));
//!     }
//! }
//! let config = PriorConfig { bootstrap: 10, ..PriorConfig::default() };
//! let skills = learning::prior_skills(&csv, "newcomer", None, &config)?;
//! assert_eq!(skills.len(), 1);
//! assert!(skills[0].c > 40.0 && skills[0].k > 10.0 && skills[0].beta > 0.0);
//! # Ok::<(), proficio::InputError>(())
//! ```

pub mod curve;
pub mod experiment;
pub mod kalman;
pub mod person;
pub mod posterior;
pub mod prior;
pub mod state;
pub mod transfer;

use std::collections::HashMap;

pub use kalman::{KalmanConfig, KalmanState};
pub use person::PersonEffect;
pub use posterior::{Posterior, PosteriorConfig, Sample};
pub use prior::{PopulationPrior, PriorConfig, TaskPrior};
pub use state::{SkillEstimate, SkillState};
pub use transfer::TransferEstimate;

use crate::error::InputError;
use crate::format::{AgentKind, ProblemFile, SkillEntry};
use crate::model::Problem;
use crate::observations::Observation;

/// Which estimate of a person's curve a skill carries.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Estimator {
    /// The paper's adaptive extended Kalman filter.
    Kalman,
    /// The empirical-Bayes maximum a posteriori refit of all observations.
    Map,
    /// The importance-sampled posterior predictive mean (the most accurate; see `BENCHMARKS.md`).
    #[default]
    Posterior,
}

impl Estimator {
    /// Every estimator, in report order.
    pub const ALL: [Estimator; 3] = [Estimator::Kalman, Estimator::Map, Estimator::Posterior];

    /// The name used in files and on the command line.
    pub fn as_str(self) -> &'static str {
        match self {
            Estimator::Kalman => "kalman",
            Estimator::Map => "map",
            Estimator::Posterior => "posterior",
        }
    }

    /// The estimator of a name, if any.
    pub fn from_name(name: &str) -> Option<Estimator> {
        Estimator::ALL.into_iter().find(|e| e.as_str() == name)
    }
}

/// How [`update`] estimates.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct UpdateConfig {
    /// The estimator that writes `c`, `k`, `beta` and `sd`.
    pub estimator: Estimator,
    /// The Kalman filter's settings.
    pub kalman: KalmanConfig,
    /// The posterior's sampling.
    pub posterior: PosteriorConfig,
}

/// A new person's skill entries (`practice` 0, the learning state in the extra
/// fields) from a population file, for every task (in order of first
/// appearance) or for the `tasks` given. The curve is the population-average
/// curve (the average of people's curves, not the curve of the average
/// parameters) and `sd` the predictive sd of a first repetition, between-person
/// spread included. When the file identifies transfer across tasks
/// ([`prior_transfer`]), every entry also carries its share in the extra field
/// `"transfer"` ([`transfer::TRANSFER_FIELD`]).
///
/// Errors name the file's line, or the task (too few people or repetitions, a
/// task of `tasks` that the file does not have).
pub fn prior_skills(
    csv: &str,
    agent: &str,
    tasks: Option<&[String]>,
    config: &PriorConfig,
) -> Result<Vec<SkillEntry>, InputError> {
    prior_skills_with_transfer(csv, agent, tasks, config).map(|(skills, _)| skills)
}

/// [`prior_skills`], with the estimate of transfer across tasks that its
/// entries carry (from every task of the file, whatever `tasks` selects).
pub fn prior_skills_with_transfer(
    csv: &str,
    agent: &str,
    tasks: Option<&[String]>,
    config: &PriorConfig,
) -> Result<(Vec<SkillEntry>, TransferEstimate), InputError> {
    let data = prior::parse_population_csv(csv)?;
    let transfer = transfer::estimate_transfer(&data)?;
    let chosen: Vec<&prior::TaskData> = match tasks {
        None => data.tasks.iter().collect(),
        Some(names) => names
            .iter()
            .map(|name| {
                data.tasks.iter().find(|t| t.name == *name).ok_or_else(|| {
                    InputError::unknown_reference("--tasks".into(), "task", name.clone())
                })
            })
            .collect::<Result<_, _>>()?,
    };
    let posterior = PosteriorConfig::default();
    let skills = chosen
        .into_iter()
        .map(|task| {
            let task_prior = prior::fit_task_prior(task, config)?;
            let mut entry =
                skill_from_prior(&task_prior, agent, config.process_noise_scale, &posterior);
            transfer.write(&mut entry);
            if state::is_finite_entry(&entry) {
                Ok(entry)
            } else {
                Err(InputError::Invalid {
                    place: format!("task `{}`", task.name),
                    message: "the durations are too large or too small for a finite prior \
                              (its variances overflow)"
                        .into(),
                })
            }
        })
        .collect::<Result<_, _>>()?;
    Ok((skills, transfer))
}

/// What `proficio prior` prints (and the Python `prior` returns): a new
/// person's skills, the transfer across tasks, and the person effect when two
/// or more tasks can be fitted. Fields in the order the JSON writes them.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PriorOutput {
    /// [`person_effect`] of the file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub person_effect: Option<PersonEffect>,
    /// [`prior_skills`] of the file.
    pub skills: Vec<SkillEntry>,
    /// [`prior_transfer`] of the file.
    pub transfer: TransferEstimate,
}

/// The whole output of a population file for a new person ([`PriorOutput`]).
/// Errors name the file's line, as [`prior_skills`]'s do.
pub fn prior_output(
    csv: &str,
    agent: &str,
    tasks: Option<&[String]>,
    config: &PriorConfig,
) -> Result<PriorOutput, InputError> {
    let (skills, transfer) = prior_skills_with_transfer(csv, agent, tasks, config)?;
    Ok(PriorOutput {
        person_effect: person_effect(csv, config)?,
        skills,
        transfer,
    })
}

/// The transfer across tasks of a population file
/// ([`transfer::estimate_transfer`]): the share of a person's practice at their
/// other tasks that counts toward a task, with its standard error, or 0 and a
/// note when the order of the rows does not identify it.
///
/// Errors name the file's line, as [`prior_skills`]'s do.
pub fn prior_transfer(csv: &str) -> Result<TransferEstimate, InputError> {
    transfer::estimate_transfer(&prior::parse_population_csv(csv)?)
}

/// The person effect of a population file ([`PersonEffect::estimate`]), from
/// every task whose prior can be fitted (the others are left out, without an
/// error); `None` when fewer than two tasks can be. The priors are fitted with
/// `config` but without the bootstrap, which the estimate does not use.
///
/// Errors name the file's line, as [`prior_skills`]'s do.
pub fn person_effect(csv: &str, config: &PriorConfig) -> Result<Option<PersonEffect>, InputError> {
    let data = prior::parse_population_csv(csv)?;
    if data.tasks.len() < 2 {
        return Ok(None);
    }
    let config = PriorConfig {
        bootstrap: 0,
        ..*config
    };
    let priors: Vec<TaskPrior> = data
        .tasks
        .iter()
        .filter_map(|task| prior::fit_task_prior(task, &config).ok())
        .collect();
    if priors.len() < 2 {
        return Ok(None);
    }
    Ok(Some(PersonEffect::estimate(&data, &priors)))
}

/// The skill entry of a new person from a task's prior (see [`prior_skills`]).
pub fn skill_from_prior(
    task_prior: &TaskPrior,
    agent: &str,
    process_noise_scale: f64,
    config: &PosteriorConfig,
) -> SkillEntry {
    let population = Posterior::new(&task_prior.population, &[], config);
    let theta = population.curve_fit(0.0, config);
    let state = SkillState::from_prior(task_prior, theta, process_noise_scale);
    let mut entry = SkillEntry {
        agent: agent.to_string(),
        task: task_prior.task.clone(),
        c: theta[0],
        k: theta[1],
        beta: theta[2],
        sd: population.predictive_sd(0.0),
        practice: 0,
        extra: Default::default(),
    };
    state.write(&mut entry, Estimator::default());
    entry
}

/// Applies observations, in order, to a problem: each observed skill's
/// learning state is advanced (repetition numbers from its `practice`), its
/// `practice` grows by the number of its observations, and `c`, `k`, `beta`,
/// `sd` are rewritten by the chosen estimator. Skills without a learning state
/// start from [`SkillState::default_for`]. Unobserved skills are unchanged.
///
/// A skill with a `transfer` share (cross-training,
/// [`crate::model::effective_practice`]) counts the agent's practice at their
/// other tasks: each observation is recorded at the effective practice
/// `own + transfer * elsewhere` it was done at (the agent's earlier
/// observations in this batch included), and the curve is written for the
/// next repetition at the effective practice after the batch, so that the
/// skill's curve reads as the model's ([`crate::model::Skill::mean_of_repetition`]).
///
/// `file` is the problem as read and `problem` its validated form; the
/// observations must have been validated against it. Errors name a skill's
/// learning field that is malformed.
pub fn update(
    file: &ProblemFile,
    problem: &Problem,
    observations: &[Observation],
    config: &UpdateConfig,
) -> Result<ProblemFile, InputError> {
    let mut out = file.clone();
    let kinds: HashMap<&str, AgentKind> = file
        .agents
        .iter()
        .map(|a| (a.id.as_str(), a.kind))
        .collect();
    let index: HashMap<(&str, &str), usize> = file
        .skills
        .iter()
        .enumerate()
        .map(|(i, s)| ((s.agent.as_str(), s.task.as_str()), i))
        .collect();
    // Touched skills in order of first observation: (index, state, observations).
    let mut touched: Vec<(usize, SkillState, u32)> = Vec::new();
    let mut slot: HashMap<usize, usize> = HashMap::new();
    // Each agent's practice at all their tasks before the batch, and their
    // observations so far in it.
    let mut total_before: HashMap<&str, u64> = HashMap::new();
    for entry in &file.skills {
        *total_before.entry(entry.agent.as_str()).or_insert(0) += u64::from(entry.practice);
    }
    let mut seen: HashMap<&str, u64> = HashMap::new();
    for (n, o) in observations.iter().enumerate() {
        let agent = &problem.agent(o.agent).name;
        let task = &problem.task(o.task).name;
        let Some(&i) = index.get(&(agent.as_str(), task.as_str())) else {
            return Err(InputError::Invalid {
                place: format!("observations[{n}]"),
                message: format!("agent `{agent}` has no skill for task `{task}`"),
            });
        };
        let entry = &file.skills[i];
        let t = match slot.get(&i) {
            Some(&t) => t,
            None => {
                let kind = kinds
                    .get(entry.agent.as_str())
                    .copied()
                    .unwrap_or(AgentKind::Human);
                let state = SkillState::read(&format!("skills[{i}]"), entry, kind)?;
                touched.push((i, state, 0));
                slot.insert(i, touched.len() - 1);
                touched.len() - 1
            }
        };
        let (_, state, count) = &mut touched[t];
        let own = f64::from(entry.practice) + f64::from(*count);
        let transfer = problem.skill(o.agent, o.task).map_or(0.0, |s| s.transfer);
        let agent_seen = seen.entry(entry.agent.as_str()).or_insert(0);
        let elsewhere = total_before.get(entry.agent.as_str()).copied().unwrap_or(0) + *agent_seen
            - u64::from(entry.practice)
            - u64::from(*count);
        *agent_seen += 1;
        let p = crate::model::effective_practice(own, elsewhere as f64, transfer);
        state.observe(p, o.duration, &config.kalman);
        *count = count.checked_add(1).ok_or_else(|| InputError::Invalid {
            place: format!("observations[{n}]"),
            message: "too many observations of one skill".into(),
        })?;
    }
    // Every observed skill's practice advances first, so that each estimate
    // below is written at the practice elsewhere after the whole batch.
    for (i, _, count) in &touched {
        let entry = &mut out.skills[*i];
        entry.practice =
            entry
                .practice
                .checked_add(*count)
                .ok_or_else(|| InputError::OutOfRange {
                    place: format!("skills[{i}].practice"),
                    value: f64::from(entry.practice),
                    expected: "practice plus the observations must fit in 32 bits".into(),
                })?;
    }
    for (i, state, _) in touched {
        let p = effective_practice_of(&out.skills, i);
        let entry = &mut out.skills[i];
        let estimate = state.estimate(config.estimator, p, &config.posterior);
        entry.c = estimate.theta[0];
        entry.k = estimate.theta[1];
        entry.beta = estimate.theta[2];
        entry.sd = estimate.sd;
        state.write(entry, config.estimator);
        if !state::is_finite_entry(entry) {
            return Err(InputError::Invalid {
                place: format!("skills[{i}]"),
                message: "its learning state and the observations give a curve or state that is \
                          not finite (durations or variances too large)"
                    .into(),
            });
        }
    }
    Ok(out)
}

/// The practice that counts toward skill `i` of `skills` now
/// ([`crate::model::effective_practice`]): its own `practice` plus its
/// `transfer` share (the entry's optional field, 0 without it) of the
/// agent's practice at their other skills. What an estimate for the next
/// repetition is written at.
pub fn effective_practice_of(skills: &[SkillEntry], i: usize) -> f64 {
    let entry = &skills[i];
    let transfer = entry
        .extra
        .get(crate::model::TRANSFER_FIELD)
        .and_then(serde_json::Value::as_f64)
        .unwrap_or(0.0);
    let elsewhere: u64 = skills
        .iter()
        .enumerate()
        .filter(|&(j, s)| j != i && s.agent == entry.agent)
        .map(|(_, s)| u64::from(s.practice))
        .sum();
    crate::model::effective_practice(f64::from(entry.practice), elsewhere as f64, transfer)
}

/// The expected duration of skill `i`'s next repetition by its entry's curve,
/// at the practice that counts now ([`effective_practice_of`]).
pub fn next_mean_of(skills: &[SkillEntry], i: usize) -> f64 {
    let entry = &skills[i];
    let curve = crate::LearningCurve {
        c: entry.c,
        k: entry.k,
        beta: entry.beta,
    };
    curve.mean_after(effective_practice_of(skills, i))
}
