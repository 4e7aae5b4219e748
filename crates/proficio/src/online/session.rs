//! A session: the paper's rounds loop as one serialisable value.
//!
//! A [`Session`] holds a round template (a problem whose jobs, precedences and
//! deadlines repeat every round), the strategy, the number of rounds, every
//! round so far (schedule, announcement, what was expected, and once recorded
//! the observed times and makespan), and every agent's current skills with
//! their learning state. Each round is the paper's loop: *estimate* (the
//! skills), *search* (the strategy's objective, bounded by generations so the
//! same session gives the same schedules), *execute* (outside: people, or
//! [`super::team::Team`]), *observe* ([`Session::record`]), *update* (every
//! observed skill re-estimated, practice carried forward, and the next round
//! planned).
//!
//! The value is plain data plus a validated problem: [`Session::to_json`]
//! writes the versioned document of `FORMAT.md` ("Session file"), and
//! [`Session::from_json`] reads and checks it, so a file, a database row or a
//! server's memory can keep it, and a session read back continues exactly as
//! the one that was written. [`Session::record`] works on a copy and replaces
//! the session only when everything succeeded: a bad round of times leaves it
//! unchanged.

use std::time::Duration;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::strategy::{PAPER_LAMBDA, Strategy, lambda_scale};
use crate::Method;
use crate::error::InputError;
use crate::evaluation::{DeadlineAtRisk, EvaluateOptions, deadlines_at_risk, evaluate};
use crate::format::{
    AgentKind, FORMAT_VERSION, ObservationEntry, ObservationsFile, ProblemFile, ScheduleFile,
    SkillEntry,
};
use crate::ids::{AgentId, JobId};
use crate::learning::{self, Estimator, PersonEffect, PosteriorConfig, SkillState, UpdateConfig};
use crate::model::{LearningCurve, Problem};
use crate::observations::{Observation, validate_observations};
use crate::schedule::Schedule;
use crate::search::evolution::{Evolution, Limits, SearchProblem, run};
use crate::search::greedy::earliest_deadline_first;
use crate::search::objective::{Objective, Scorer};
use crate::timing::Plan;

/// The session document's version.
pub const SESSION_VERSION: u32 = 1;

/// Default generations of each round's search.
pub const DEFAULT_GENERATIONS: usize = 300;

/// Default population of each round's search.
pub const DEFAULT_POPULATION: usize = 24;

/// How each round's schedule is searched for and each person's curve learned.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Settings {
    /// Generations of the evolutionary search per round (the same session gives
    /// the same schedules).
    #[serde(default = "default_generations")]
    pub generations: usize,
    /// Population of the search.
    #[serde(default = "default_population")]
    pub population: usize,
    /// An optional wall-clock limit per round's search, seconds (the search
    /// stops at whichever limit comes first; with it, schedules depend on the
    /// machine's speed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_limit: Option<f64>,
    /// The estimator that writes each skill's curve: `posterior`, `map` or `kalman`.
    #[serde(default = "default_estimator")]
    pub estimator: String,
    /// Learning across tasks: the share of how people differ that is common to
    /// all of a person's tasks (`learning::person`), so that what a person did
    /// at some tasks informs the estimates of their others. The default is the
    /// generator's; `{"share": [0, 0, 0]}` learns each task on its own.
    #[serde(default = "PersonEffect::generator_default")]
    pub person_effect: PersonEffect,
    /// The diversity weight of the exploring rounds of `explore-exploit` and
    /// `annealed`, in the paper's units (scaled by the session's
    /// `lambda_scale`); the paper's is 50 ([`PAPER_LAMBDA`]).
    #[serde(default = "default_lambda", skip_serializing_if = "is_paper_lambda")]
    pub lambda: f64,
}

fn default_lambda() -> f64 {
    PAPER_LAMBDA
}

fn is_paper_lambda(lambda: &f64) -> bool {
    *lambda == PAPER_LAMBDA
}

fn is_zero(n: &u32) -> bool {
    *n == 0
}

fn default_generations() -> usize {
    DEFAULT_GENERATIONS
}
fn default_population() -> usize {
    DEFAULT_POPULATION
}
fn default_estimator() -> String {
    Estimator::default().as_str().into()
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            generations: DEFAULT_GENERATIONS,
            population: DEFAULT_POPULATION,
            time_limit: None,
            estimator: default_estimator(),
            person_effect: PersonEffect::generator_default(),
            lambda: PAPER_LAMBDA,
        }
    }
}

/// What a round's schedule was expected to achieve, under the estimates it was planned with.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Expected {
    /// The makespan with every duration at its expected value, seconds.
    pub makespan: f64,
    /// The `1 - risk` quantile of the makespan (the Gaussian upper bound), seconds.
    pub quantile: Option<f64>,
    /// Whether every deadline is met at its share of the risk (by the bound).
    pub robust: bool,
    /// The deadlines missed at their share, and by how much (empty when robust).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub at_risk: Vec<DeadlineAtRisk>,
}

/// One round of a session.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RoundEntry {
    /// The round, from 1.
    pub round: u32,
    /// Whether the round explores: whether `explored` is not empty.
    pub explore: bool,
    /// The jobs that the round's schedule gives to another agent than the
    /// exploiting schedule for the same estimates would (`lambda = 0`, the same
    /// search seed): what exploring moved. Empty when nothing moved, and then
    /// the robot says the exploiting line whatever the strategy.
    #[serde(default)]
    pub explored: Vec<String>,
    /// The diversity weight of the round's search (0 when exploiting).
    pub lambda: f64,
    /// What the robot says about the schedule.
    pub announcement: String,
    /// The round's schedule.
    pub schedule: ScheduleFile,
    /// What it was expected to achieve.
    pub expected: Expected,
    /// How many times the round was re-planned while it ran ([`Session::replan`]).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub replans: u32,
    /// The schedule as first planned, when re-planning changed it (`schedule`
    /// is then the one the round ran by).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub planned: Option<ScheduleFile>,
    /// The recorded times, one per job, in each agent's order (absent until recorded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub times: Option<Vec<ObservationEntry>>,
    /// The observed makespan, seconds: the timing semantics of `FORMAT.md` on the
    /// recorded durations (absent until recorded).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub makespan: Option<f64>,
}

impl RoundEntry {
    /// The jobs exploring moved, each with the agent that does it in the
    /// round's schedule as first planned: `(job, agent)`, in `explored`'s order.
    pub fn explored_moves(&self) -> Vec<(String, String)> {
        let schedule = self.planned.as_ref().unwrap_or(&self.schedule);
        self.explored
            .iter()
            .map(|job| {
                let agent = schedule
                    .agents
                    .0
                    .iter()
                    .find(|(_, jobs)| jobs.contains(job))
                    .map_or_else(String::new, |(agent, _)| agent.clone());
                (job.clone(), agent)
            })
            .collect()
    }
}

/// The session document (`FORMAT.md`, "Session file"): plain serde data.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SessionFile {
    /// Must be [`SESSION_VERSION`].
    pub version: u32,
    /// A name for people to tell sessions apart.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    /// The strategy's name.
    pub strategy: String,
    /// The number of rounds.
    pub rounds: u32,
    /// The seed of every random choice the session makes.
    #[serde(default)]
    pub seed: u64,
    /// Search and learning settings.
    #[serde(default)]
    pub settings: Settings,
    /// The factor that turns the paper's `lambda` into this session's (its first
    /// round's expected makespan over 360 s).
    pub lambda_scale: f64,
    /// The round template as given.
    pub template: ProblemFile,
    /// Every skill's current estimate and learning state (the template's skills,
    /// updated by every recorded round).
    pub skills: Vec<SkillEntry>,
    /// The rounds so far; the last one is open until its times are recorded.
    pub history: Vec<RoundEntry>,
}

/// How to start a session.
#[derive(Clone, Debug, PartialEq)]
pub struct SessionConfig {
    /// The strategy.
    pub strategy: Strategy,
    /// The number of rounds (at least 1).
    pub rounds: u32,
    /// The seed.
    pub seed: u64,
    /// An optional name.
    pub name: Option<String>,
    /// Search and learning settings.
    pub settings: Settings,
}

impl Default for SessionConfig {
    fn default() -> Self {
        SessionConfig {
            strategy: Strategy::default(),
            rounds: 5,
            seed: 0,
            name: None,
            settings: Settings::default(),
        }
    }
}

/// A session: its document and the validated problem of its current skills.
#[derive(Clone, Debug)]
pub struct Session {
    file: SessionFile,
    strategy: Strategy,
    estimator: Estimator,
    problem: Problem,
}

fn invalid(place: impl Into<String>, message: impl Into<String>) -> InputError {
    InputError::Invalid {
        place: place.into(),
        message: message.into(),
    }
}

/// A seed for one purpose of one round, from the session's seed (SplitMix64
/// finaliser, so nearby seeds and rounds give unrelated streams).
fn round_seed(seed: u64, round: u32, purpose: u64) -> u64 {
    let mut z = seed
        ^ (u64::from(round).wrapping_mul(0x9E37_79B9_7F4A_7C15))
        ^ purpose.wrapping_mul(0xD1B5_4A32_D192_ED69);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

const SEARCH_SEED: u64 = 1;
const THOMPSON_SEED: u64 = 2;

/// The most jobs that the rounds a posterior sample is planned over may have.
pub const MAX_HORIZON_JOBS: usize = 240;
const REPLAN_SEED: u64 = 3;

/// A job of the open round that has started ([`Session::replan`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct JobProgress {
    /// The job's name.
    pub job: String,
    /// When it started, seconds from the round's start.
    pub start: f64,
    /// How long it took, once finished.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duration: Option<f64>,
}

fn check_settings(settings: &Settings) -> Result<Estimator, InputError> {
    if settings.generations == 0 {
        return Err(invalid("settings.generations", "must be at least 1"));
    }
    if settings.population == 0 {
        return Err(invalid("settings.population", "must be at least 1"));
    }
    if let Some(t) = settings.time_limit
        && !(t.is_finite() && t > 0.0)
    {
        return Err(InputError::OutOfRange {
            place: "settings.time_limit".into(),
            value: t,
            expected: "a positive number of seconds".into(),
        });
    }
    if !(settings.lambda.is_finite() && settings.lambda >= 0.0) {
        return Err(InputError::OutOfRange {
            place: "settings.lambda".into(),
            value: settings.lambda,
            expected: "a finite weight >= 0 (the paper's is 50)".into(),
        });
    }
    for (i, &share) in settings.person_effect.share.iter().enumerate() {
        if !(0.0..=learning::person::MAX_SHARE).contains(&share) {
            return Err(InputError::OutOfRange {
                place: format!("settings.person_effect.share[{i}]"),
                value: share,
                expected: format!("a share in [0, {}]", learning::person::MAX_SHARE),
            });
        }
    }
    Estimator::from_name(&settings.estimator).ok_or_else(|| {
        invalid(
            "settings.estimator",
            format!(
                "unknown estimator `{}` (expected posterior, map or kalman)",
                settings.estimator
            ),
        )
    })
}

/// The template with its skills replaced by `skills`.
fn with_skills(template: &ProblemFile, skills: &[SkillEntry]) -> ProblemFile {
    let mut file = template.clone();
    file.skills = skills.to_vec();
    file
}

impl Session {
    /// Starts a session on a round template: checks the template, plans round 1
    /// (the fastest schedule under the prior) and sets the scale of `lambda`
    /// from its expected makespan.
    pub fn new(template: ProblemFile, config: SessionConfig) -> Result<Session, InputError> {
        if config.rounds == 0 {
            return Err(invalid("rounds", "a session needs at least 1 round"));
        }
        let estimator = check_settings(&config.settings)?;
        let problem = Problem::from_file(template.clone())?;
        // Every skill's learning state must be readable before the first round.
        for (i, entry) in template.skills.iter().enumerate() {
            SkillState::read(&format!("skills[{i}]"), entry, agent_kind(&template, entry))?;
        }
        let mut session = Session {
            file: SessionFile {
                version: SESSION_VERSION,
                name: config.name,
                strategy: config.strategy.as_str().into(),
                rounds: config.rounds,
                seed: config.seed,
                settings: config.settings,
                lambda_scale: 1.0,
                skills: template.skills.clone(),
                template,
                history: Vec::new(),
            },
            strategy: config.strategy,
            estimator,
            problem,
        };
        let first = session.plan_round(1);
        session.file.lambda_scale = lambda_scale(first.expected.makespan);
        session.file.history.push(first);
        Ok(session)
    }

    /// Reads a session document and checks it whole: the template, the skills
    /// (the template's agent-task pairs), each round's schedule and times.
    pub fn from_json(text: &str) -> Result<Session, InputError> {
        // The session document shares the file formats' version number.
        Session::from_file(crate::parse::from_text(text)?)
    }

    /// Checks a session document (see [`Session::from_json`]).
    pub fn from_file(file: SessionFile) -> Result<Session, InputError> {
        if file.version != SESSION_VERSION {
            return Err(InputError::Version {
                found: file.version.to_string(),
            });
        }
        let strategy = Strategy::from_document_name(&file.strategy).ok_or_else(|| {
            invalid(
                "strategy",
                format!(
                    "unknown strategy `{}` (expected one of {}, custom)",
                    file.strategy,
                    Strategy::ALL.map(Strategy::as_str).join(", ")
                ),
            )
        })?;
        if file.rounds == 0 {
            return Err(invalid("rounds", "a session needs at least 1 round"));
        }
        if !(file.lambda_scale.is_finite() && file.lambda_scale > 0.0) {
            return Err(InputError::OutOfRange {
                place: "lambda_scale".into(),
                value: file.lambda_scale,
                expected: "a finite number > 0".into(),
            });
        }
        let estimator = check_settings(&file.settings)?;
        let template =
            Problem::from_file(file.template.clone()).map_err(|e| nest("template", e))?;
        let mut pairs: Vec<(&str, &str)> = file
            .template
            .skills
            .iter()
            .map(|s| (s.agent.as_str(), s.task.as_str()))
            .collect();
        let mut current: Vec<(&str, &str)> = file
            .skills
            .iter()
            .map(|s| (s.agent.as_str(), s.task.as_str()))
            .collect();
        pairs.sort_unstable();
        current.sort_unstable();
        if pairs != current {
            return Err(invalid(
                "skills",
                "the skills must be those of the template (the same agent-task pairs)",
            ));
        }
        let problem = Problem::from_file(with_skills(&file.template, &file.skills))
            .map_err(|e| nest("skills", e))?;
        for (i, entry) in file.skills.iter().enumerate() {
            SkillState::read(
                &format!("skills[{i}]"),
                entry,
                agent_kind(&file.template, entry),
            )?;
        }
        if file.history.is_empty() {
            return Err(invalid("history", "a session has at least its first round"));
        }
        if file.history.len() > file.rounds as usize {
            return Err(invalid(
                "history",
                format!(
                    "{} rounds recorded in a session of {}",
                    file.history.len(),
                    file.rounds
                ),
            ));
        }
        let last = file.history.len() - 1;
        for (i, round) in file.history.iter().enumerate() {
            let place = format!("history[{i}]");
            if round.round as usize != i + 1 {
                return Err(invalid(
                    format!("{place}.round"),
                    format!("expected round {}, found {}", i + 1, round.round),
                ));
            }
            let schedule = Schedule::from_file(&template, &round.schedule)
                .map_err(|e| nest(&format!("{place}.schedule"), e))?;
            for (j, name) in round.explored.iter().enumerate() {
                if template.job_by_name(name).is_none() {
                    return Err(InputError::UnknownReference {
                        place: format!("{place}.explored[{j}]"),
                        what: "job",
                        name: name.clone(),
                    });
                }
            }
            match (&round.times, round.makespan) {
                (Some(times), Some(makespan)) => {
                    let file = ObservationsFile {
                        version: FORMAT_VERSION,
                        round: Some(round.round),
                        observations: times.clone(),
                    };
                    match_times(&template, &schedule, &file)
                        .map_err(|e| nest(&format!("{place}.times"), e))?;
                    if !(makespan.is_finite() && makespan >= 0.0) {
                        return Err(InputError::OutOfRange {
                            place: format!("{place}.makespan"),
                            value: makespan,
                            expected: "a finite number >= 0".into(),
                        });
                    }
                }
                (None, None) if i == last => {}
                (None, None) => {
                    return Err(invalid(
                        format!("{place}.times"),
                        "only the last round may be without times",
                    ));
                }
                _ => {
                    return Err(invalid(
                        place,
                        "`times` and `makespan` go together: both or neither",
                    ));
                }
            }
        }
        let finished_rounds = file.history.iter().filter(|r| r.times.is_some()).count();
        if finished_rounds == file.history.len() && file.history.len() < file.rounds as usize {
            return Err(invalid(
                "history",
                "the next round is missing: every recorded round but the last is followed by one",
            ));
        }
        Ok(Session {
            file,
            strategy,
            estimator,
            problem,
        })
    }

    /// The session document as pretty JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(&self.file).expect("a session serialises")
    }

    /// The session document.
    pub fn file(&self) -> &SessionFile {
        &self.file
    }

    /// The strategy.
    pub fn strategy(&self) -> Strategy {
        self.strategy
    }

    /// The number of rounds.
    pub fn rounds(&self) -> u32 {
        self.file.rounds
    }

    /// The current round, from 1: the open one, or the last when finished.
    pub fn round(&self) -> u32 {
        self.file.history.last().map_or(1, |r| r.round)
    }

    /// Whether every round has its times.
    pub fn is_finished(&self) -> bool {
        self.file.history.len() == self.file.rounds as usize
            && self.file.history.iter().all(|r| r.times.is_some())
    }

    /// The open round, if any.
    pub fn current(&self) -> Option<&RoundEntry> {
        self.file.history.last().filter(|r| r.times.is_none())
    }

    /// Every round so far, the open one last.
    pub fn history(&self) -> &[RoundEntry] {
        &self.file.history
    }

    /// The problem of the current round: the template's jobs with the current skills.
    pub fn problem(&self) -> &Problem {
        &self.problem
    }

    /// The schedule of round `round` (from 1), validated against the template.
    pub fn schedule_of(&self, round: u32) -> Option<Schedule> {
        let entry = self.file.history.get((round as usize).checked_sub(1)?)?;
        Schedule::from_file(&self.problem, &entry.schedule).ok()
    }

    /// Records the times of round `round` (it must be the open one) and plans
    /// the next round; on any error the session is unchanged.
    ///
    /// Every job of the round's schedule must have exactly one time, finite and
    /// positive, from the agent the schedule gave it to: an entry with a `job`
    /// goes to that job, the others in order to the jobs of their agent and
    /// task. A `round` in the file must be `round`.
    pub fn record(&mut self, round: u32, times: &ObservationsFile) -> Result<(), InputError> {
        let mut next = self.clone();
        next.record_in_place(round, times)?;
        *self = next;
        Ok(())
    }

    fn record_in_place(&mut self, round: u32, times: &ObservationsFile) -> Result<(), InputError> {
        if times.version != FORMAT_VERSION {
            return Err(InputError::Version {
                found: times.version.to_string(),
            });
        }
        if self.is_finished() {
            return Err(invalid(
                "round",
                format!(
                    "the session is finished: all {} rounds are recorded",
                    self.file.rounds
                ),
            ));
        }
        let open = self.round();
        if round != open {
            return Err(invalid(
                "round",
                format!("these are times for round {round}, but the open round is {open}"),
            ));
        }
        if let Some(stated) = times.round
            && stated != open
        {
            return Err(invalid(
                "round",
                format!("the file's times are for round {stated}, but the open round is {open}"),
            ));
        }
        let entry = self.file.history.last().expect("a session has a round");
        let schedule = Schedule::from_file(&self.problem, &entry.schedule)?;
        let recorded_times = match_times(&self.problem, &schedule, times)?;
        let durations: Vec<f64> = recorded_times.iter().map(|t| t.duration).collect();
        let makespan = if recorded_times.iter().all(|t| t.finish.is_some()) {
            recorded_times
                .iter()
                .filter_map(|t| t.finish)
                .fold(0.0, f64::max)
        } else {
            let plan = Plan::new(&self.problem, &schedule);
            let slot_durations: Vec<f64> = (0..plan.len())
                .map(|s| durations[plan.job(s).index()])
                .collect();
            plan.timing_for(&slot_durations).makespan
        };

        // The times in each agent's order, which is the order each agent performed them.
        let mut recorded = Vec::with_capacity(durations.len());
        let mut observed = Vec::with_capacity(durations.len());
        for (a, list) in schedule.lists().iter().enumerate() {
            let agent = AgentId::from_index(a);
            for &job in list {
                let task = self.problem.job(job).task;
                recorded.push(ObservationEntry {
                    agent: self.problem.agent(agent).name.clone(),
                    task: self.problem.task(task).name.clone(),
                    duration: durations[job.index()],
                    job: Some(self.problem.job(job).name.clone()),
                    finish: recorded_times[job.index()].finish,
                });
                observed.push(Observation {
                    agent,
                    task,
                    duration: durations[job.index()],
                });
            }
        }
        let current = with_skills(&self.file.template, &self.file.skills);
        let config = UpdateConfig {
            estimator: self.estimator,
            ..UpdateConfig::default()
        };
        let mut updated = learning::update(&current, &self.problem, &observed, &config)?;
        inform_across_tasks(
            &self.file.template,
            &mut updated.skills,
            &self.file.settings.person_effect,
            self.estimator,
        )?;
        let problem = Problem::from_file(updated.clone())?;
        let entry = self.file.history.last_mut().expect("a session has a round");
        entry.times = Some(recorded);
        entry.makespan = Some(makespan);
        self.file.skills = updated.skills;
        self.problem = problem;
        if open < self.file.rounds {
            let planned = self.plan_round(open + 1);
            self.file.history.push(planned);
        }
        Ok(())
    }

    /// Replaces the open round's plan by a front end's choice, before any of
    /// its times are recorded: a diversity weight in the paper's units (the
    /// session scales it as it scales the paper strategies' 50, and searches
    /// with it), or a whole schedule, which is checked against the round like
    /// a schedule file. The round is then announced as exploring when the
    /// weight is positive, or when the schedule gives some job to another
    /// agent than the plan it replaces, which for a [`Strategy::Custom`]
    /// session is the exploiting one. A round that was re-planned while it
    /// ran cannot be replaced. On an error the session is unchanged.
    pub fn choose(&mut self, choice: RoundChoice) -> Result<(), InputError> {
        let Some(open) = self.current() else {
            return Err(invalid(
                "round",
                "the session is finished: no round to choose",
            ));
        };
        if open.replans > 0 {
            return Err(invalid(
                "round",
                format!(
                    "round {} was re-planned while it ran: its schedule cannot be replaced",
                    open.round
                ),
            ));
        }
        let round = open.round;
        let (schedule, lambda) = match choice {
            RoundChoice::Lambda(paper_lambda) => {
                if !(paper_lambda.is_finite() && paper_lambda >= 0.0) {
                    return Err(InputError::OutOfRange {
                        place: "lambda".into(),
                        value: paper_lambda,
                        expected: "a finite number >= 0".into(),
                    });
                }
                let lambda = paper_lambda * self.file.lambda_scale;
                let seed = round_seed(self.file.seed, round, SEARCH_SEED);
                (
                    search(&self.problem, lambda, &self.file.settings, seed),
                    lambda,
                )
            }
            RoundChoice::Schedule(file) => {
                let schedule =
                    Schedule::from_file(&self.problem, &file).map_err(|e| nest("schedule", e))?;
                (schedule, 0.0)
            }
        };
        let exploit = self.exploiting_schedule(round);
        let entry = self.round_entry(round, schedule, &exploit, lambda);
        *self.file.history.last_mut().expect("a session has a round") = entry;
        Ok(())
    }

    /// The exploiting schedule of round `round` for the current estimates: the
    /// search with `lambda = 0` and the round's search seed, which every
    /// round's `explored` is measured against.
    fn exploiting_schedule(&self, round: u32) -> Schedule {
        let seed = round_seed(self.file.seed, round, SEARCH_SEED);
        search(&self.problem, 0.0, &self.file.settings, seed)
    }

    /// The entry of an open round that runs `schedule`, searched with
    /// `lambda`, against the exploiting schedule `exploit`: it explores, and
    /// the robot says so, exactly when some job moved.
    fn round_entry(
        &self,
        round: u32,
        schedule: Schedule,
        exploit: &Schedule,
        lambda: f64,
    ) -> RoundEntry {
        let explored = moved_jobs(&self.problem, &schedule, exploit);
        let explore = !explored.is_empty();
        RoundEntry {
            round,
            explore,
            explored,
            lambda,
            announcement: super::strategy::announcement(round, explore).into(),
            expected: expected(&self.problem, &schedule),
            schedule: schedule.to_file(&self.problem),
            replans: 0,
            planned: None,
            times: None,
            makespan: None,
        }
    }

    /// Re-plans the open round at time `now` (seconds from the round's start):
    /// `progress` says, for each job started so far, when it started and, if
    /// it finished, how long it took. Started jobs keep their agent and place
    /// (they and every job before them in their agent's list are pinned);
    /// finished ones count with their observed durations and running ones at
    /// least as long as they have run. The rest are searched again, from the
    /// current schedule, with the round's `lambda`. Returns whether the
    /// schedule changed; on an error the session is unchanged.
    ///
    /// The search's model starts every job at the earliest time the timing
    /// semantics allow, which for a job moved to an agent that has been idle
    /// since before `now` is earlier than it can really start: a re-planned
    /// schedule is judged slightly optimistically.
    pub fn replan(&mut self, now: f64, progress: &[JobProgress]) -> Result<bool, InputError> {
        let Some(open) = self.current() else {
            return Err(invalid(
                "round",
                "the session is finished: nothing to re-plan",
            ));
        };
        if !(now.is_finite() && now >= 0.0) {
            return Err(InputError::OutOfRange {
                place: "now".into(),
                value: now,
                expected: "a finite time >= 0".into(),
            });
        }
        let schedule = Schedule::from_file(&self.problem, &open.schedule)?;
        let mut file = with_skills(&self.file.template, &self.file.skills);
        let mut pinned = vec![false; file.jobs.len()];
        for (i, p) in progress.iter().enumerate() {
            let place = format!("progress[{i}]");
            let job =
                self.problem
                    .job_by_name(&p.job)
                    .ok_or_else(|| InputError::UnknownReference {
                        place: format!("{place}.job"),
                        what: "job",
                        name: p.job.clone(),
                    })?;
            if !(p.start.is_finite() && p.start >= 0.0 && p.start <= now) {
                return Err(InputError::OutOfRange {
                    place: format!("{place}.start"),
                    value: p.start,
                    expected: format!("a start between 0 and now ({now})"),
                });
            }
            let entry = &mut file.jobs[job.index()];
            match p.duration {
                Some(d) if d.is_finite() && d > 0.0 => {
                    (entry.min, entry.max) = (Some(d), Some(d));
                }
                Some(d) => {
                    return Err(InputError::OutOfRange {
                        place: format!("{place}.duration"),
                        value: d,
                        expected: "a duration must be a finite number > 0".into(),
                    });
                }
                None => {
                    let ran = now - p.start;
                    let max = entry.max.unwrap_or(f64::INFINITY);
                    entry.min = Some(entry.min.unwrap_or(0.0).max(ran).min(max));
                }
            }
            let agent = schedule.agent_of(job);
            for &earlier in &schedule.jobs_of(agent)[..=schedule.position_of(job)] {
                pinned[earlier.index()] = true;
            }
        }
        let problem = Problem::from_file(file)?;
        let start = Schedule::new(&problem, schedule.lists().to_vec())?;
        let pinned: Vec<JobId> = (0..pinned.len())
            .filter(|&j| pinned[j])
            .map(JobId::from_index)
            .collect();
        let replans = open.replans + 1;
        let seed = round_seed(self.file.seed, open.round, REPLAN_SEED + u64::from(replans));
        let lambda = open.lambda;
        let best = search_from(&problem, lambda, &self.file.settings, seed, start, pinned);
        if best.lists() == schedule.lists() {
            return Ok(false);
        }
        let best = Schedule::new(&self.problem, best.lists().to_vec())?;
        let replanned = best.to_file(&self.problem);
        let entry = self.file.history.last_mut().expect("an open round");
        if entry.planned.is_none() {
            entry.planned = Some(entry.schedule.clone());
        }
        entry.schedule = replanned;
        entry.replans = replans;
        Ok(true)
    }

    /// Plans round `round` on the current skills: the exploiting schedule,
    /// and the strategy's own when it explores (a diversity weight, or
    /// posterior sampling), judged against it.
    fn plan_round(&self, round: u32) -> RoundEntry {
        let rounds = self.file.rounds;
        let mode = self
            .strategy
            .mode_with(round, rounds, self.file.settings.lambda);
        let lambda = mode.paper_lambda * self.file.lambda_scale;
        let settings = &self.file.settings;
        let search_seed = round_seed(self.file.seed, round, SEARCH_SEED);
        // The exploiting schedule: the reference of `explored`, the round's own
        // unless the strategy explores, and the fallback (and starting point)
        // of posterior sampling.
        let exploit = self.exploiting_schedule(round);
        let (schedule, lambda) = if mode.temperature > 0.0 {
            let mut rng =
                ChaCha8Rng::seed_from_u64(round_seed(self.file.seed, round, THOMPSON_SEED));
            let drawn = self.drawn_skills(mode.temperature, &mut rng);
            let candidate =
                self.posterior_sample_schedule(drawn, &exploit, rounds - round + 1, search_seed);
            // A drawn schedule that misses a deadline under the estimates gives way
            // to the exploiting one when that one meets them.
            let mut scorer = Scorer::default();
            let objective = Objective::default();
            let drawn_robust = scorer.score(&self.problem, &candidate, &objective).robust;
            if drawn_robust || !scorer.score(&self.problem, &exploit, &objective).robust {
                (candidate, 0.0)
            } else {
                (exploit.clone(), 0.0)
            }
        } else if lambda > 0.0 {
            (search(&self.problem, lambda, settings, search_seed), lambda)
        } else {
            (exploit.clone(), 0.0)
        };
        self.round_entry(round, schedule, &exploit, lambda)
    }

    /// The fastest schedule of this round for drawn skills, over the `horizon`
    /// rounds that remain ([`super::horizon::unroll`]): the first of the
    /// copies' schedules, which weighs what this round's practice is worth in
    /// the later ones. The search starts from `exploit` repeated in every
    /// round, so that it departs from exploiting only where the draw says it
    /// pays. The horizon is shortened so that the copies have at most
    /// [`MAX_HORIZON_JOBS`] jobs.
    fn posterior_sample_schedule(
        &self,
        drawn: Vec<SkillEntry>,
        exploit: &Schedule,
        horizon: u32,
        seed: u64,
    ) -> Schedule {
        let n = self.problem.jobs().len().max(1);
        let horizon = horizon.min((MAX_HORIZON_JOBS / n).max(1) as u32).max(1);
        let round = with_skills(&self.file.template, &drawn);
        let unrolled = Problem::from_file(super::horizon::unroll(&round, horizon))
            .expect("copies of a valid round are valid");
        let repeated: Vec<Vec<JobId>> = exploit
            .lists()
            .iter()
            .map(|list| {
                (0..horizon as usize)
                    .flat_map(|k| {
                        list.iter()
                            .map(move |j| JobId::from_index(j.index() + k * n))
                    })
                    .collect()
            })
            .collect();
        let start = Schedule::new(&unrolled, repeated)
            .expect("a round's schedule repeated is valid for its copies");
        let best = search_from(&unrolled, 0.0, &self.file.settings, seed, start, Vec::new());
        // Copy 1's jobs keep the template's indices; they come first in each list.
        let lists = best
            .lists()
            .iter()
            .map(|list| list.iter().copied().filter(|j| j.index() < n).collect())
            .collect();
        Schedule::new(&self.problem, lists).expect("copy 1 of a valid unrolled schedule is valid")
    }

    /// Each person's skills with their learning curves drawn from their
    /// posterior, the draw's deviation from the estimate scaled by
    /// `sqrt(temperature)` (in `ln (c, k, beta)`). Flat curves keep their estimate.
    fn drawn_skills(&self, temperature: f64, rng: &mut ChaCha8Rng) -> Vec<SkillEntry> {
        let mut skills = self.file.skills.clone();
        let states = informed_states(
            &self.file.template,
            &self.file.skills,
            &self.file.settings.person_effect,
        );
        let posterior = PosteriorConfig::default();
        let scale = temperature.clamp(0.0, 1.0).sqrt();
        for (entry, state) in skills.iter_mut().zip(states) {
            let Some(state) = state else {
                continue;
            };
            let sample = learning::Posterior::new(&state.population, &state.history, &posterior);
            let u: f64 = rng.random();
            let mut acc = 0.0;
            let mut pick = sample.particles.len() - 1;
            for (j, w) in sample.weights.iter().enumerate() {
                acc += w;
                if u < acc {
                    pick = j;
                    break;
                }
            }
            let mean_log = sample
                .particles
                .iter()
                .zip(&sample.weights)
                .map(|(t, &w)| t.map(f64::ln) * w)
                .sum::<nalgebra::Vector3<f64>>();
            let drawn = sample.particles[pick].map(f64::ln) - mean_log;
            let estimate = [entry.c, entry.k, entry.beta];
            let [c, k, beta] = std::array::from_fn(|d| {
                if estimate[d] > 0.0 {
                    (estimate[d].ln() + scale * drawn[d]).exp()
                } else {
                    estimate[d]
                }
            });
            if c.is_finite() && k.is_finite() && beta.is_finite() {
                (entry.c, entry.k, entry.beta) = (c, k, beta);
            }
        }
        skills
    }
}

/// The names of the jobs that `schedule` gives to another agent than
/// `reference` does, in job order.
pub fn moved_jobs(problem: &Problem, schedule: &Schedule, reference: &Schedule) -> Vec<String> {
    (0..problem.jobs().len())
        .map(JobId::from_index)
        .filter(|&j| schedule.agent_of(j) != reference.agent_of(j))
        .map(|j| problem.job(j).name.clone())
        .collect()
}

/// The kind of the agent of a skill entry (human when the template does not say).
fn agent_kind(template: &ProblemFile, entry: &SkillEntry) -> AgentKind {
    template
        .agents
        .iter()
        .find(|a| a.id == entry.agent)
        .map_or(AgentKind::Human, |a| a.kind)
}

/// Prefixes an error's place with the field it was found in.
fn nest(prefix: &str, error: InputError) -> InputError {
    match error {
        InputError::Shape { place, message } => InputError::Shape {
            place: format!("{prefix}.{place}"),
            message,
        },
        InputError::UnknownReference { place, what, name } => InputError::UnknownReference {
            place: format!("{prefix}.{place}"),
            what,
            name,
        },
        InputError::OutOfRange {
            place,
            value,
            expected,
        } => InputError::OutOfRange {
            place: format!("{prefix}.{place}"),
            value,
            expected,
        },
        InputError::Invalid { place, message } => InputError::Invalid {
            place: format!("{prefix}.{place}"),
            message,
        },
        other => invalid(prefix, other.to_string()),
    }
}

/// The best schedule of a search from the earliest-deadline-first start.
fn search(problem: &Problem, lambda: f64, settings: &Settings, seed: u64) -> Schedule {
    let start = earliest_deadline_first(problem);
    search_from(problem, lambda, settings, seed, start, Vec::new())
}

/// The best schedule of a search from `start`, with `pinned` jobs kept in place.
fn search_from(
    problem: &Problem,
    lambda: f64,
    settings: &Settings,
    seed: u64,
    start: Schedule,
    pinned: Vec<JobId>,
) -> Schedule {
    let search_problem = SearchProblem {
        problem,
        objective: Objective {
            lambda,
            ..Objective::default()
        },
        pinned,
    };
    let mut method = Evolution {
        population: settings.population,
        offspring: 2 * settings.population,
        ..Evolution::default()
    };
    let limits = Limits {
        generations: Some(settings.generations),
        time: settings.time_limit.map(Duration::from_secs_f64),
    };
    run(
        &mut method,
        &search_problem,
        start,
        seed,
        limits,
        &mut |_| {},
    )
    .best
    .schedule
}

/// What a schedule is expected to achieve under a problem's estimates.
fn expected(problem: &Problem, schedule: &Schedule) -> Expected {
    let plan = Plan::new(problem, schedule);
    // The search's own score gives the quantile and robustness with one pass
    // of the bound. A whole evaluation would add the bounds of the makespan's
    // mean and sd (milliseconds of integration), which a round does not
    // report; it is run only to say which deadlines are at risk.
    let objective = Objective::default();
    let score = Scorer::default().score_plan(problem, schedule, &plan, &objective);
    let at_risk = if score.robust {
        Vec::new()
    } else {
        let options = EvaluateOptions::default();
        let evaluation = evaluate(problem, &plan, Method::Bound, &options);
        deadlines_at_risk(problem, &plan, &evaluation, &options.bound)
    };
    Expected {
        makespan: plan.expected_timing().makespan,
        quantile: score.z1.is_finite().then_some(score.z1),
        robust: score.robust,
        at_risk,
    }
}

/// A front end's plan for the open round ([`Session::choose`]).
#[derive(Clone, Debug, PartialEq)]
pub enum RoundChoice {
    /// Search with this diversity weight, in the paper's units (50 is the
    /// paper's explore-exploit weight).
    Lambda(f64),
    /// Run this schedule.
    Schedule(ScheduleFile),
}

/// Each job's recorded time, indexed by job.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RecordedTime {
    /// The duration, seconds.
    pub duration: f64,
    /// When the job finished, if the time says.
    pub finish: Option<f64>,
}

/// Each job's recorded time (indexed by job), checked against the round's
/// schedule: known agents and tasks, finite positive durations, finish times
/// (where given) finite and no earlier than the duration, every job exactly
/// once, on the agent the schedule gave it.
pub fn match_times(
    problem: &Problem,
    schedule: &Schedule,
    times: &ObservationsFile,
) -> Result<Vec<RecordedTime>, InputError> {
    let observed = validate_observations(problem, times)?;
    for (i, entry) in times.observations.iter().enumerate() {
        if let Some(finish) = entry.finish
            && !(finish.is_finite() && finish >= entry.duration)
        {
            return Err(InputError::OutOfRange {
                place: format!("observations[{i}].finish"),
                value: finish,
                expected: format!(
                    "a finish time, seconds from the round's start, no earlier than the duration ({})",
                    entry.duration
                ),
            });
        }
    }
    let n = problem.jobs().len();
    let mut durations: Vec<Option<f64>> = vec![None; n];
    let mut source: Vec<usize> = vec![usize::MAX; n];
    let mut implicit = Vec::new();
    for (i, (entry, o)) in times.observations.iter().zip(&observed).enumerate() {
        let Some(name) = &entry.job else {
            implicit.push(i);
            continue;
        };
        let job = problem
            .job_by_name(name)
            .ok_or_else(|| InputError::UnknownReference {
                place: format!("observations[{i}].job"),
                what: "job",
                name: name.clone(),
            })?;
        let on = schedule.agent_of(job);
        if on != o.agent {
            return Err(invalid(
                format!("observations[{i}]"),
                format!(
                    "job `{name}` is on `{}` in this round's schedule, not on `{}`",
                    problem.agent(on).name,
                    entry.agent
                ),
            ));
        }
        if problem.job(job).task != o.task {
            return Err(invalid(
                format!("observations[{i}]"),
                format!(
                    "job `{name}` is of task `{}`, not `{}`",
                    problem.task(problem.job(job).task).name,
                    entry.task
                ),
            ));
        }
        if durations[job.index()].is_some() {
            return Err(invalid(
                format!("observations[{i}]"),
                format!(
                    "job `{name}` already has a time (observations[{}])",
                    source[job.index()]
                ),
            ));
        }
        durations[job.index()] = Some(o.duration);
        source[job.index()] = i;
    }
    for i in implicit {
        let o = observed[i];
        let slot = schedule
            .jobs_of(o.agent)
            .iter()
            .find(|&&j| problem.job(j).task == o.task && durations[j.index()].is_none());
        let Some(&job) = slot else {
            let scheduled = schedule
                .jobs_of(o.agent)
                .iter()
                .filter(|&&j| problem.job(j).task == o.task)
                .count();
            return Err(invalid(
                format!("observations[{i}]"),
                format!(
                    "one time too many: this round's schedule gives `{}` {scheduled} job(s) of task \
                     `{}`, and each already has a time",
                    problem.agent(o.agent).name,
                    problem.task(o.task).name
                ),
            ));
        };
        durations[job.index()] = Some(o.duration);
        source[job.index()] = i;
    }
    let missing: Vec<String> = (0..n)
        .filter(|&j| durations[j].is_none())
        .map(|j| {
            let job = JobId::from_index(j);
            format!(
                "`{}` ({})",
                problem.job(job).name,
                problem.agent(schedule.agent_of(job)).name
            )
        })
        .collect();
    if !missing.is_empty() {
        return Err(invalid(
            "observations",
            format!(
                "every job of the round needs one time; missing: {}",
                missing.join(", ")
            ),
        ));
    }
    Ok(durations
        .into_iter()
        .zip(source)
        .map(|(d, i)| RecordedTime {
            duration: d.unwrap_or(0.0),
            finish: times.observations.get(i).and_then(|o| o.finish),
        })
        .collect())
}

/// One recorded time of a person at a task, as a point of their learning curve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObservedRepetition {
    /// Which repetition of the task it was for the agent, from 1, counting the
    /// practice they had before the session.
    pub repetition: u32,
    /// The round it was recorded in, from 1.
    pub round: u32,
    /// The recorded duration, seconds.
    pub duration: f64,
}

/// An agent's learning at one task so far: the session's current estimate of
/// their curve and every time recorded for them at the task.
#[derive(Clone, Debug, PartialEq)]
pub struct SkillProgress {
    /// The agent's id.
    pub agent: String,
    /// The task's name.
    pub task: String,
    /// The current estimate of the curve (what the next round is planned with).
    pub curve: LearningCurve,
    /// The current estimate of the sd of a duration around the curve, seconds.
    pub sd: f64,
    /// Repetitions the agent had completed before the session (the template's
    /// `practice`).
    pub practice_before: u32,
    /// The recorded times, in the order performed (rounds in order, and within
    /// a round the agent's order).
    pub observed: Vec<ObservedRepetition>,
}

impl SkillProgress {
    /// The expected duration of repetition `repetition` (from 1) under the
    /// current estimate: the curve after `repetition - 1` completed ones.
    pub fn expected(&self, repetition: f64) -> f64 {
        self.curve.mean_after((repetition - 1.0).max(0.0))
    }

    /// The last repetition recorded, or the practice before the session when
    /// none is.
    pub fn last_repetition(&self) -> u32 {
        self.observed
            .last()
            .map_or(self.practice_before, |o| o.repetition)
    }
}

impl Session {
    /// The learning of `agent` at `task` so far (`None` when the agent has no
    /// skill at the task): the curve every front end shows comes from here.
    pub fn skill_progress(&self, agent: &str, task: &str) -> Option<SkillProgress> {
        let agent_id = self.problem.agent_by_name(agent)?;
        let task_id = self.problem.task_by_name(task)?;
        let skill = self.problem.skill(agent_id, task_id)?;
        let practice_before = self
            .file
            .template
            .skills
            .iter()
            .find(|s| s.agent == agent && s.task == task)
            .map_or(0, |s| s.practice);
        let mut observed = Vec::new();
        for round in &self.file.history {
            for time in round.times.iter().flatten() {
                if time.agent == agent && time.task == task {
                    // The times of a round are kept in each agent's order, the
                    // order they were performed in, so counting them in order
                    // gives each one's repetition.
                    observed.push(ObservedRepetition {
                        repetition: practice_before
                            .saturating_add(observed.len() as u32)
                            .saturating_add(1),
                        round: round.round,
                        duration: time.duration,
                    });
                }
            }
        }
        Some(SkillProgress {
            agent: agent.to_string(),
            task: task.to_string(),
            curve: skill.curve,
            sd: skill.sd,
            practice_before,
            observed,
        })
    }

    /// The learning of every person (human agent) at every task they have a
    /// skill for, in the template's order of skills.
    pub fn people_progress(&self) -> Vec<SkillProgress> {
        let humans: Vec<&str> = self
            .file
            .template
            .agents
            .iter()
            .filter(|a| a.kind == AgentKind::Human)
            .map(|a| a.id.as_str())
            .collect();
        self.file
            .template
            .skills
            .iter()
            .filter(|s| humans.contains(&s.agent.as_str()))
            .filter_map(|s| self.skill_progress(&s.agent, &s.task))
            .collect()
    }
}

/// The recorded rounds of a session as study rows (one per job, `FORMAT.md`,
/// "Study file"), named `name`. Finish times are written only when every
/// recorded time has one (the column is on every row or on none).
pub fn study_rows(session: &Session, name: &str) -> Vec<crate::study::StudyRow> {
    let recorded = || {
        session
            .history()
            .iter()
            .filter_map(|r| r.times.as_ref().map(|t| (r.round, t)))
    };
    let with_finish = recorded().all(|(_, times)| times.iter().all(|t| t.finish.is_some()));
    recorded()
        .flat_map(|(round, times)| {
            times.iter().map(move |t| crate::study::StudyRow {
                session: name.to_string(),
                strategy: session.strategy().as_str().into(),
                round,
                agent: t.agent.clone(),
                task: t.task.clone(),
                duration: t.duration,
                finish: if with_finish { t.finish } else { None },
            })
        })
        .collect()
}

/// Each skill's learning state with its population prior informed by the
/// person's observations at their other tasks (`None` for flat curves and
/// unreadable states). With [`PersonEffect::NONE`] the priors are the skills' own.
pub fn informed_states(
    template: &ProblemFile,
    skills: &[SkillEntry],
    effect: &PersonEffect,
) -> Vec<Option<SkillState>> {
    inform(&own_states(template, skills), skills, effect)
}

/// Each skill's own learning state (`None` for flat curves and unreadable states).
fn own_states(template: &ProblemFile, skills: &[SkillEntry]) -> Vec<Option<SkillState>> {
    skills
        .iter()
        .enumerate()
        .map(|(i, entry)| {
            let kind = agent_kind(template, entry);
            SkillState::read(&format!("skills[{i}]"), entry, kind)
                .ok()
                .filter(|s| !s.is_flat())
        })
        .collect()
}

/// The states of [`own_states`] with each population prior informed by the
/// person's observations at their other tasks.
fn inform(
    base: &[Option<SkillState>],
    skills: &[SkillEntry],
    effect: &PersonEffect,
) -> Vec<Option<SkillState>> {
    base.iter()
        .enumerate()
        .map(|(i, state)| {
            let state = state.as_ref()?;
            let others: Vec<(&learning::PopulationPrior, &[learning::Sample])> = base
                .iter()
                .enumerate()
                .filter(|&(j, other)| {
                    j != i
                        && skills[j].agent == skills[i].agent
                        && other.as_ref().is_some_and(|o| !o.history.is_empty())
                })
                .filter_map(|(_, other)| other.as_ref())
                .map(|o| (&o.population, o.history.as_slice()))
                .collect();
            let mut informed = state.clone();
            informed.population = effect.informed_prior(&state.population, &others);
            Some(informed)
        })
        .collect()
}

/// Rewrites every person's curve and sd (not their learning state, whose
/// population prior stays the task's own) with the estimate under the prior
/// informed by their other tasks. The Kalman filter does not use the
/// population prior and is left as it is.
fn inform_across_tasks(
    template: &ProblemFile,
    skills: &mut [SkillEntry],
    effect: &PersonEffect,
    estimator: Estimator,
) -> Result<(), InputError> {
    if effect.is_none() || estimator == Estimator::Kalman {
        return Ok(());
    }
    let own = own_states(template, skills);
    let informed = inform(&own, skills, effect);
    let config = PosteriorConfig::default();
    let practice: Vec<f64> = (0..skills.len())
        .map(|i| learning::effective_practice_of(skills, i))
        .collect();
    for (i, ((entry, own), informed)) in skills.iter_mut().zip(own).zip(informed).enumerate() {
        let (Some(own), Some(informed)) = (own, informed) else {
            continue;
        };
        if own.population == informed.population {
            continue;
        }
        let estimate = informed.estimate(estimator, practice[i], &config);
        // The state is written first so that a skill without one keeps the prior
        // of its own original curve.
        own.write(entry, estimator);
        entry.c = estimate.theta[0];
        entry.k = estimate.theta[1];
        entry.beta = estimate.theta[2];
        entry.sd = estimate.sd;
        if !learning::state::is_finite_entry(entry) {
            return Err(invalid(
                format!("skills[{i}]"),
                "learning across tasks gave a curve that is not finite",
            ));
        }
    }
    Ok(())
}
