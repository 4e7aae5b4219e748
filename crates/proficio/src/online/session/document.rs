//! The session document (`FORMAT.md`, "Session file") as plain serde data:
//! [`SessionFile`] and its parts ([`Settings`], [`RoundEntry`], [`Expected`]),
//! how to start a session ([`SessionConfig`]), the inputs of a round's
//! changes ([`JobProgress`], [`RoundChoice`]), and the checks of the settings
//! that a session makes before it plans with them.

use serde::{Deserialize, Serialize};

use super::invalid;
use crate::error::InputError;
use crate::evaluation::DeadlineAtRisk;
use crate::format::{AgentKind, ObservationEntry, ProblemFile, ScheduleFile, SkillEntry};
use crate::learning::{Estimator, PersonEffect};
use crate::online::limits::SettingError;
use crate::online::strategy::{PAPER_LAMBDA, Strategy};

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
    /// How many times the round was re-planned while it ran
    /// ([`Session::replan`](super::Session::replan)).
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

/// A job of the open round that has started ([`Session::replan`](super::Session::replan)).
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

/// A front end's plan for the open round ([`Session::choose`](super::Session::choose)).
#[derive(Clone, Debug, PartialEq)]
pub enum RoundChoice {
    /// Search with this diversity weight, in the paper's units (50 is the
    /// paper's explore-exploit weight).
    Lambda(f64),
    /// Run this schedule.
    Schedule(ScheduleFile),
}

/// The estimator the settings name, once every setting is checked.
pub(super) fn check_settings(settings: &Settings) -> Result<Estimator, InputError> {
    settings.check().map_err(in_document("settings."))
}

/// A setting out of the library's limits (`online::limits`) as an input error
/// at its place in the document (`prefix` is the path of the setting's parent).
pub(super) fn in_document(prefix: &str) -> impl Fn(SettingError) -> InputError + '_ {
    move |error| {
        invalid(
            format!("{prefix}{}", error.setting),
            format!("must {}, found {}", error.expected, error.found),
        )
    }
}

/// The template with its skills replaced by `skills`.
pub(super) fn with_skills(template: &ProblemFile, skills: &[SkillEntry]) -> ProblemFile {
    let mut file = template.clone();
    file.skills = skills.to_vec();
    file
}

/// The kind of the agent of a skill entry (human when the template does not say).
pub(super) fn agent_kind(template: &ProblemFile, entry: &SkillEntry) -> AgentKind {
    template
        .agents
        .iter()
        .find(|a| a.id == entry.agent)
        .map_or(AgentKind::Human, |a| a.kind)
}
