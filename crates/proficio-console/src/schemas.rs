//! The schemas of what the API carries that is not the console's own type:
//! the library's file formats (FORMAT.md: a schedule, observations, what a
//! round is expected to achieve, a questionnaire's scores, a live round's
//! event and state) and the names and ranges the library fixes (the
//! strategies, an answer, an event's kind and a job's state). The API's
//! types point at these with `#[schema(value_type = ...)]`, and
//! [`crate::openapi`] puts them in the document.
//!
//! The format types only describe: the values are the library's own
//! (`ScheduleFile`, `ObservationsFile`, `Expected`, `Scores`, `EventRequest`,
//! `LiveState`), which cannot derive `ToSchema` without the library
//! depending on utoipa, and `tests/openapi.rs` checks real answers against
//! these schemas, so that a field added to a format and not here fails it.

use std::collections::BTreeMap;

use proficio::online::Strategy;
use proficio::online::live::{EventKind, JobState};
use proficio::survey::ANSWER_RANGE;
use utoipa::openapi::schema::{ObjectBuilder, Type};
use utoipa::openapi::{RefOr, Schema};
use utoipa::{PartialSchema, ToSchema};

/// A strategy's name as a session shows it: one of the library's
/// [`Strategy::ALL`] (the enumeration is built from it, so it cannot drift).
pub struct StrategyName;

impl PartialSchema for StrategyName {
    fn schema() -> RefOr<Schema> {
        strategy_schema(false)
    }
}

impl ToSchema for StrategyName {}

/// A strategy's name in a create request: one of the library's, or
/// `random` (one drawn by the seed).
pub struct StrategyChoice;

impl PartialSchema for StrategyChoice {
    fn schema() -> RefOr<Schema> {
        strategy_schema(true)
    }
}

impl ToSchema for StrategyChoice {}

fn strategy_schema(random: bool) -> RefOr<Schema> {
    let mut names: Vec<&str> = Strategy::ALL.iter().map(|s| s.as_str()).collect();
    if random {
        names.push("random");
    }
    names_schema(names)
}

/// A string that is one of `names`.
fn names_schema<S: Into<String>>(names: impl IntoIterator<Item = S>) -> RefOr<Schema> {
    ObjectBuilder::new()
        .schema_type(Type::String)
        .enum_values(Some(names.into_iter().map(Into::into)))
        .into()
}

/// What happened to a job: the library's [`EventKind`]s by their names.
pub struct EventName;

impl PartialSchema for EventName {
    fn schema() -> RefOr<Schema> {
        names_schema([EventKind::Start, EventKind::Finish].map(EventKind::as_str))
    }
}

impl ToSchema for EventName {}

/// Where a job of a live round stands: the library's [`JobState`]s as it
/// writes them (its own serialisation, so that the names cannot drift).
pub struct JobStateName;

impl PartialSchema for JobStateName {
    fn schema() -> RefOr<Schema> {
        names_schema(
            [JobState::Planned, JobState::Started, JobState::Finished].map(|state| {
                serde_json::to_value(state)
                    .ok()
                    .and_then(|v| v.as_str().map(str::to_string))
                    .expect("a job's state serialises as its name")
            }),
        )
    }
}

impl ToSchema for JobStateName {}

/// A FORMAT.md schedule file.
#[derive(ToSchema)]
#[allow(dead_code)]
pub struct Schedule {
    /// The format's version.
    #[schema(minimum = 1, maximum = 1)]
    version: u32,
    /// Each agent's jobs, in order.
    agents: BTreeMap<String, Vec<String>>,
    /// Jobs already started or done, kept at the head of their agent's list
    /// (absent when none).
    #[schema(nullable = false)]
    pinned: Option<Vec<String>>,
}

/// A FORMAT.md observations file: one time per job of the round's schedule.
#[derive(ToSchema)]
#[allow(dead_code)]
pub struct Observations {
    /// The format's version.
    #[schema(minimum = 1, maximum = 1)]
    version: u32,
    /// The round the times belong to, from 1.
    #[schema(minimum = 1, nullable = false)]
    round: Option<u32>,
    /// The observed durations.
    observations: Vec<Observation>,
}

/// One observed duration of an agent at a task.
#[derive(ToSchema)]
#[allow(dead_code)]
pub struct Observation {
    /// The agent's id.
    agent: String,
    /// The task's name.
    task: String,
    /// The duration, seconds.
    #[schema(exclusive_minimum = 0)]
    duration: f64,
    /// The job performed.
    #[schema(nullable = false)]
    job: Option<String>,
    /// When the job finished, seconds from the round's start.
    #[schema(nullable = false)]
    finish: Option<f64>,
}

/// What a round's schedule is expected to achieve (FORMAT.md, "Session file").
#[derive(ToSchema)]
#[allow(dead_code)]
pub struct Expected {
    /// The makespan with every duration at its expected value, seconds.
    makespan: f64,
    /// The `1 - risk` quantile of the makespan (the Gaussian upper bound), seconds.
    quantile: Option<f64>,
    /// Whether every deadline is met at its share of the risk.
    robust: bool,
    /// The deadlines missed at their share (absent when robust).
    #[schema(nullable = false)]
    at_risk: Option<Vec<DeadlineAtRisk>>,
}

/// A deadline missed at its share of the risk, and by how much.
#[derive(ToSchema)]
#[allow(dead_code)]
pub struct DeadlineAtRisk {
    /// Its place in the problem's list of deadlines.
    index: usize,
    /// The deadline in words.
    constraint: String,
    /// Its share of the risk.
    share: f64,
    /// Its miss probability (an upper bound).
    p_miss: f64,
    /// How late the job finishes at its share's confidence, seconds.
    #[schema(nullable = false)]
    late: Option<f64>,
}

/// A person's three scale scores, each the mean of its items after
/// reversal, 1 to 7.
#[derive(ToSchema)]
#[allow(dead_code)]
pub struct Scores {
    /// Fluency of the team's work.
    fluency: f64,
    /// Trust in the robot's schedules.
    trust: f64,
    /// Difficulty of the work (higher is harder).
    difficulty: f64,
}

/// One questionnaire answer: a whole number in the library's
/// [`ANSWER_RANGE`] (1 strongly disagree to 7 strongly agree).
pub struct Answer;

impl PartialSchema for Answer {
    fn schema() -> RefOr<Schema> {
        let (low, high) = ANSWER_RANGE;
        ObjectBuilder::new()
            .schema_type(Type::Integer)
            .minimum(Some(f64::from(low)))
            .maximum(Some(f64::from(high)))
            .into()
    }
}

impl ToSchema for Answer {}

/// One event of a live round (FORMAT.md, "Live rounds"): checked against
/// the round as it stands; the same `id` again is the same event.
#[derive(ToSchema)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
pub struct EventRequest {
    /// The client's id of the event (no control characters).
    #[schema(min_length = 1, max_length = 200)]
    id: String,
    /// The job's id.
    job: String,
    /// Whether the job started or finished.
    event: EventName,
    /// When, seconds from the round's start: not before the latest event and
    /// not after now (absent: the server's clock).
    #[schema(minimum = 0, nullable = false)]
    at: Option<f64>,
    /// Who starts the job, when not the agent the plan names (a start only).
    #[schema(nullable = false)]
    agent: Option<String>,
}

/// A live round as its team sees it (FORMAT.md, "Live rounds"): every time
/// in seconds from the round's start.
#[derive(ToSchema)]
#[allow(dead_code)]
pub struct LiveState {
    /// The round, from 1.
    #[schema(minimum = 1)]
    round: u32,
    /// Whether its clock runs.
    started: bool,
    /// Whether it has been recorded (every job finished).
    recorded: bool,
    /// Now, seconds since the round's start (0 before it; never before the
    /// latest event).
    #[schema(minimum = 0)]
    now: f64,
    /// Every job, in the plan's order (each agent's list in turn).
    jobs: Vec<LiveJob>,
    /// The round's schedule as it now stands, its started jobs `pinned`.
    plan: Schedule,
    /// Every deadline, in the problem's order.
    deadlines: Vec<LiveDeadline>,
    /// When the round is expected to end.
    end: LiveEnd,
    /// The re-plans made while it ran, in order.
    replans: Vec<LiveReplan>,
}

/// One job of a live round.
#[derive(ToSchema)]
#[allow(dead_code)]
pub struct LiveJob {
    /// The job's id.
    job: String,
    /// Its task.
    task: String,
    /// The agent doing it, or planned to.
    agent: String,
    /// Where it stands.
    state: JobStateName,
    /// Its start: as it happened, or the current plan's expectation.
    start: f64,
    /// Its finish: as it happened, or the current plan's expectation.
    finish: f64,
}

/// One deadline of a live round.
#[derive(ToSchema)]
#[allow(dead_code)]
pub struct LiveDeadline {
    /// Its place in the problem's list of deadlines, from 0.
    #[schema(minimum = 0)]
    index: usize,
    /// The deadline in words (`build-robot#1 by 900`).
    constraint: String,
    /// The bound's probability that it is missed given what has happened
    /// (0 or 1 once the round is recorded: whether it was).
    #[schema(minimum = 0, maximum = 1)]
    p_miss: f64,
    /// Its share of the risk, split as the search splits it.
    #[schema(minimum = 0, maximum = 1)]
    risk: f64,
    /// Whether `p_miss` is within its share.
    met: bool,
}

/// When a live round is expected to end.
#[derive(ToSchema)]
#[allow(dead_code)]
pub struct LiveEnd {
    /// The makespan with expected durations, given what has happened, seconds.
    mean: f64,
    /// The bound's `1 - risk` quantile of the makespan (`null` where the
    /// bound gives none), seconds.
    #[schema(required = true)]
    quantile: Option<f64>,
}

/// A re-plan made while a round ran.
#[derive(ToSchema)]
#[allow(dead_code)]
pub struct LiveReplan {
    /// When, seconds from the round's start.
    #[schema(minimum = 0)]
    at: f64,
    /// Why, in words.
    reason: String,
    /// Whether the search changed the schedule.
    changed: bool,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_strategies_are_the_librarys() {
        let doc: serde_json::Value = serde_json::from_str(crate::openapi::json()).unwrap();
        let schemas = &doc["components"]["schemas"];
        let names: Vec<&str> = Strategy::ALL.iter().map(|s| s.as_str()).collect();
        assert_eq!(schemas["StrategyName"]["enum"], serde_json::json!(names));
        let mut with_random = names.clone();
        with_random.push("random");
        assert_eq!(
            schemas["StrategyChoice"]["enum"],
            serde_json::json!(with_random)
        );
    }
}
