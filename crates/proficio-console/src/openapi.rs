//! The OpenAPI document of the JSON API (`GET /api/openapi.json`), generated
//! by utoipa from the handlers' `#[utoipa::path]` attributes and the
//! `ToSchema` types of [`crate::api`]; this module owns the document's frame
//! (title, the optional bearer token) and the schemas of the library's file
//! formats that the API carries, which the library itself does not describe.
//!
//! A route added to the API is described by adding its handler to
//! [`ApiDoc`]'s `paths`; `tests/openapi.rs` checks the document with a real
//! OpenAPI validator and the API's real answers against its schemas.

use std::collections::BTreeMap;
use std::sync::LazyLock;

use proficio::online::Strategy;
use proficio::survey::ANSWER_RANGE;
use utoipa::openapi::schema::{ObjectBuilder, Type};
use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityRequirement, SecurityScheme};
use utoipa::openapi::{RefOr, Schema};
use utoipa::{Modify, OpenApi, PartialSchema, ToSchema};

use crate::api;

/// The API's description.
#[derive(OpenApi)]
#[openapi(
    info(
        title = "proficio operator console",
        version = "1",
        description = "Sessions of real people, run by proficio's online session (FORMAT.md, \
            \"Session file\"). When the console was started with a token, every request but \
            this document and `/api/health` needs `Authorization: Bearer TOKEN` (reads too). \
            Errors answer {\"error\": \"...\"}; bodies over 1 MiB are refused (413)."
    ),
    paths(
        api::openapi,
        api::health,
        api::list_sessions,
        api::create_session,
        api::get_session,
        api::record_times,
        api::export_session,
        api::export_all,
        api::list_surveys,
        api::submit_survey_json,
        api::export_session_surveys,
        api::export_all_surveys,
    ),
    components(responses(crate::ErrorBody)),
    modifiers(&BearerToken)
)]
pub struct ApiDoc;

/// The document as JSON, built once.
pub fn json() -> &'static str {
    static JSON: LazyLock<String> = LazyLock::new(|| {
        ApiDoc::openapi()
            .to_pretty_json()
            .expect("the OpenAPI document serialises")
    });
    &JSON
}

/// The bearer token: a security scheme, needed by every operation that does
/// not say otherwise, and only when the console has a token (the empty
/// requirement beside it).
struct BearerToken;

impl Modify for BearerToken {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        let components = openapi.components.get_or_insert_with(Default::default);
        components.add_security_scheme(
            "bearer",
            SecurityScheme::Http(
                HttpBuilder::new()
                    .scheme(HttpAuthScheme::Bearer)
                    .description(Some(
                        "The token `proficio serve` was started with (`--token` or \
                         `PROFICIO_TOKEN`); without one, nothing is needed.",
                    ))
                    .build(),
            ),
        );
        openapi.security = Some(vec![
            SecurityRequirement::new("bearer", Vec::<String>::new()),
            SecurityRequirement::default(),
        ]);
    }
}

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

// The library's file formats as the API carries them (FORMAT.md). These
// types only describe: the values are the library's own (`ScheduleFile`,
// `ObservationsFile`, `Expected`, `Scores`), and `tests/openapi.rs` checks
// real answers against these schemas.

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
        let doc: serde_json::Value = serde_json::from_str(json()).unwrap();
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
