//! The schemas of what the API carries that is not the console's own type:
//! the library's file formats (FORMAT.md: a schedule, observations, what a
//! round is expected to achieve, a questionnaire's scores) and the names and
//! ranges the library fixes (the strategies, an answer). The API's types
//! point at these with `#[schema(value_type = ...)]`, and [`crate::openapi`]
//! puts them in the document.
//!
//! The format types only describe: the values are the library's own
//! (`ScheduleFile`, `ObservationsFile`, `Expected`, `Scores`), which cannot
//! derive `ToSchema` without the library depending on utoipa, and
//! `tests/openapi.rs` checks real answers against these schemas, so that a
//! field added to a format and not here fails it.

use std::collections::BTreeMap;

use proficio::online::Strategy;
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
    ObjectBuilder::new()
        .schema_type(Type::String)
        .enum_values(Some(names))
        .into()
}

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
