//! The JSON API (`FORMAT.md`, "Console"): create, list, read, record, export.
//! The handlers here and the pages share [`create`] and [`record`].

use axum::Router;
use axum::body::Bytes;
use axum::extract::rejection::{BytesRejection, PathRejection};
use axum::extract::{Path, State};
use axum::http::{HeaderMap, StatusCode, header};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use proficio::format::{ObservationEntry, ObservationsFile, ProblemFile, ScheduleFile};
use proficio::online::session::{Expected, study_rows};
use proficio::online::{Session, SessionConfig, Settings, Strategy};
use serde::{Deserialize, Serialize};

use proficio::survey::{Answers, Scores, SurveyRow, score, write_survey_csv};

use crate::store::{NewSession, StoredSession, StoredSurvey, SurveyAdded, Update};
use crate::{ApiError, AppState, authorize, blocking};

/// The API's routes.
pub fn routes() -> Router<AppState> {
    Router::new()
        .route("/api/health", get(health))
        .route("/api/sessions", get(list_sessions).post(create_session))
        .route("/api/sessions/{id}", get(get_session))
        .route("/api/sessions/{id}/rounds/{n}/times", post(record_times))
        .route("/api/sessions/{id}/export.csv", get(export_session))
        .route("/api/export.csv", get(export_all))
        .route(
            "/api/sessions/{id}/survey",
            get(list_surveys).post(submit_survey_json),
        )
        .route("/api/sessions/{id}/survey.csv", get(export_session_surveys))
        .route("/api/survey.csv", get(export_all_surveys))
        .fallback(|| async { ApiError::new(StatusCode::NOT_FOUND, "no such page") })
}

/// `GET /api/health`: the console answers (open to all, for a service
/// manager's or a load balancer's checks).
#[utoipa::path(get, path = "/api/health", security(()),
    responses((status = 200, description = "The console is serving", body = Health)))]
pub(crate) async fn health() -> Response {
    axum::Json(Health {
        status: "ok".into(),
    })
    .into_response()
}

/// What `GET /api/health` answers.
#[derive(Debug, Serialize, utoipa::ToSchema)]
pub struct Health {
    /// Always `ok`.
    #[schema(example = "ok")]
    pub status: String,
}

/// The body of `POST /api/sessions`.
#[derive(Clone, Debug, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CreateRequest {
    /// The round template (a FORMAT.md problem).
    #[schema(value_type = Object)]
    pub problem: serde_json::Value,
    /// A strategy's name, or `random`.
    #[schema(value_type = crate::schemas::StrategyChoice)]
    pub strategy: String,
    /// The number of rounds (default 5).
    #[serde(default = "default_rounds")]
    #[schema(minimum = 1, maximum = 100, default = 5)]
    pub rounds: u32,
    /// A name for people to tell sessions apart.
    #[serde(default)]
    #[schema(max_length = 200)]
    pub name: String,
    /// New names for the problem's people (its human agents, in file order),
    /// one per person; empty keeps the problem's ids.
    #[serde(default)]
    pub people: Vec<String>,
    /// Generations of each round's search (default the library's).
    #[serde(default)]
    #[schema(minimum = 1, maximum = 10000)]
    pub generations: Option<usize>,
    /// The seed of every random choice (default: drawn from the clock).
    #[serde(default)]
    pub seed: Option<u64>,
}

fn default_rounds() -> u32 {
    5
}

/// The longest session name accepted, characters.
pub const MAX_NAME: usize = 200;

fn unprocessable(message: impl Into<String>) -> ApiError {
    ApiError::new(StatusCode::UNPROCESSABLE_ENTITY, message)
}

/// A seed from the clock, for sessions created without one (it is recorded
/// in the session, so the session can be replayed).
fn clock_seed() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as u64)
}

/// The JSON path of the first string (or key) in `value` holding U+0000.
fn nul_place(value: &serde_json::Value, place: &str) -> Option<String> {
    match value {
        serde_json::Value::String(text) => text.contains('\0').then(|| place.to_string()),
        serde_json::Value::Array(items) => items
            .iter()
            .enumerate()
            .find_map(|(i, item)| nul_place(item, &format!("{place}[{i}]"))),
        serde_json::Value::Object(map) => map.iter().find_map(|(key, item)| {
            if key.contains('\0') {
                Some(place.to_string())
            } else {
                nul_place(item, &format!("{place}.{key}"))
            }
        }),
        _ => None,
    }
}

/// Checks a create request, starts the session (the library plans round 1)
/// and stores it. Blocking: call it through [`blocking`].
pub fn create(state: &AppState, request: CreateRequest) -> Result<StoredSession, ApiError> {
    if request.name.chars().count() > MAX_NAME {
        return Err(unprocessable(format!(
            "name: at most {MAX_NAME} characters"
        )));
    }
    if request.name.chars().any(char::is_control) {
        return Err(unprocessable(
            "name: control characters (tabs, line breaks, NUL, ...) are not allowed",
        ));
    }
    // PostgreSQL's text cannot hold U+0000, so a problem that carries one
    // would be a server error on one store and not on the other; refuse it
    // on both, with its place.
    if let Some(place) = nul_place(&request.problem, "problem") {
        return Err(unprocessable(format!(
            "{place}: a NUL character (U+0000) is not allowed"
        )));
    }
    let seed = request.seed.unwrap_or_else(clock_seed);
    let (strategy, drawn) = if request.strategy == "random" {
        // The study's random assignment: one seeded draw, recorded.
        (Strategy::draw(seed), true)
    } else {
        let strategy = Strategy::from_name(&request.strategy).ok_or_else(|| {
            unprocessable(format!(
                "strategy: unknown strategy `{}` (expected one of {}, random)",
                request.strategy,
                Strategy::ALL.map(Strategy::as_str).join(", ")
            ))
        })?;
        (strategy, false)
    };
    let mut template: ProblemFile = proficio::parse::from_value(request.problem)
        .map_err(|e| unprocessable(format!("problem: {e}")))?;
    if !request.people.is_empty() {
        // The library rewrites every reference to each person and checks the names.
        template = template
            .rename_people(&request.people)
            .map_err(|e| unprocessable(e.to_string()))?;
    }
    let defaults = Settings::default();
    let config = SessionConfig {
        strategy,
        rounds: request.rounds,
        seed,
        name: (!request.name.is_empty()).then(|| request.name.clone()),
        settings: Settings {
            generations: request.generations.unwrap_or(defaults.generations),
            time_limit: Some(state.config.time_limit),
            ..defaults
        },
    };
    // The library's limits, with each setting named as the request names it.
    config.check().map_err(|e| unprocessable(e.to_string()))?;
    let session =
        Session::new(template, config).map_err(|e| unprocessable(format!("problem: {e}")))?;
    Ok(state.store.create(NewSession {
        name: request.name,
        strategy: strategy.as_str().into(),
        drawn,
        rounds: request.rounds,
        document: session.to_json(),
    })?)
}

/// Reads a stored session's document (a document the store cannot give back
/// whole is a server error, not the client's).
pub fn load(stored: &StoredSession) -> Result<Session, ApiError> {
    Session::from_json(&stored.document).map_err(|e| {
        ApiError::new(
            StatusCode::INTERNAL_SERVER_ERROR,
            format!("stored session {} is unreadable: {e}", stored.id),
        )
    })
}

/// Session `id` as stored and as a session (404 when there is none). Blocking.
pub fn fetch(state: &AppState, id: i64) -> Result<(StoredSession, Session), ApiError> {
    let stored = state
        .store
        .get(id)?
        .ok_or_else(|| ApiError::no_session(id))?;
    let session = load(&stored)?;
    Ok((stored, session))
}

/// Records round `round` of session `id` and stores the advanced session,
/// only if the round is still the open one when it is written. Blocking.
pub fn record(
    state: &AppState,
    id: i64,
    round: u32,
    times: &ObservationsFile,
) -> Result<(StoredSession, Session), ApiError> {
    let (mut stored, mut session) = fetch(state, id)?;
    if session.is_finished() {
        return Err(ApiError::new(
            StatusCode::CONFLICT,
            format!(
                "round {round}: the session is finished (all {} rounds are recorded)",
                session.rounds()
            ),
        ));
    }
    if round != session.round() {
        return Err(ApiError::new(
            StatusCode::CONFLICT,
            format!(
                "round {round} is not open: the open round is {}",
                session.round()
            ),
        ));
    }
    session.record(round, times)?;
    let recorded = stored.recorded + 1;
    let document = session.to_json();
    match state
        .store
        .update_if_recorded(id, stored.recorded, recorded, &document)?
    {
        Update::Done => {
            stored.recorded = recorded;
            stored.document = document;
            Ok((stored, session))
        }
        Update::Conflict => Err(ApiError::new(
            StatusCode::CONFLICT,
            format!("round {round} was recorded by another submission meanwhile"),
        )),
        Update::NotFound => Err(ApiError::no_session(id)),
    }
}

/// A session in a list.
#[derive(Clone, Debug, Serialize, utoipa::ToSchema)]
pub struct SessionSummary {
    /// The id.
    pub id: i64,
    /// The name.
    pub name: String,
    /// The strategy.
    #[schema(value_type = crate::schemas::StrategyName)]
    pub strategy: String,
    /// Whether it was drawn at random.
    pub drawn: bool,
    /// The number of rounds.
    pub rounds: u32,
    /// The current round, from 1 (the last when finished).
    pub round: u32,
    /// Whether every round has its times.
    pub finished: bool,
}

impl SessionSummary {
    /// The summary of a stored session (from its columns).
    pub fn of(stored: &StoredSession) -> SessionSummary {
        SessionSummary {
            id: stored.id,
            name: stored.name.clone(),
            strategy: stored.strategy.clone(),
            drawn: stored.drawn,
            rounds: stored.rounds,
            round: (stored.recorded + 1).min(stored.rounds),
            finished: stored.recorded >= stored.rounds,
        }
    }
}

/// A finished round.
#[derive(Clone, Debug, Serialize, utoipa::ToSchema)]
pub struct RoundView {
    /// The round, from 1.
    pub round: u32,
    /// What the robot said.
    pub announcement: String,
    /// The jobs exploring moved to another agent than the exploiting
    /// schedule's (empty when the round exploited).
    pub explored: Vec<String>,
    /// The schedule the round ran by.
    #[schema(value_type = crate::schemas::Schedule)]
    pub schedule: ScheduleFile,
    /// What it was expected to achieve.
    #[schema(value_type = crate::schemas::Expected)]
    pub expected: Expected,
    /// The recorded times.
    #[schema(value_type = Vec<crate::schemas::Observation>)]
    pub times: Vec<ObservationEntry>,
    /// The observed makespan, seconds.
    pub makespan: f64,
}

/// A session as the API shows it.
#[derive(Clone, Debug, Serialize, utoipa::ToSchema)]
pub struct SessionView {
    /// The summary fields.
    #[serde(flatten)]
    pub summary: SessionSummary,
    /// The open round's schedule (`null` when finished).
    #[schema(value_type = Option<crate::schemas::Schedule>)]
    pub schedule: Option<ScheduleFile>,
    /// The open round's announcement (`null` when finished).
    pub announcement: Option<String>,
    /// The jobs the open round's exploring moved (empty when it exploits or
    /// the session is finished).
    pub explored: Vec<String>,
    /// What the open round's schedule is expected to achieve.
    #[schema(value_type = Option<crate::schemas::Expected>)]
    pub expected: Option<Expected>,
    /// Every finished round.
    pub history: Vec<RoundView>,
}

impl SessionView {
    /// The view of a stored session and its document.
    pub fn of(stored: &StoredSession, session: &Session) -> SessionView {
        let open = session.current();
        SessionView {
            summary: SessionSummary::of(stored),
            schedule: open.map(|r| r.schedule.clone()),
            announcement: open.map(|r| r.announcement.clone()),
            explored: open.map(|r| r.explored.clone()).unwrap_or_default(),
            expected: open.map(|r| r.expected.clone()),
            history: session
                .history()
                .iter()
                .filter_map(|r| {
                    Some(RoundView {
                        round: r.round,
                        announcement: r.announcement.clone(),
                        explored: r.explored.clone(),
                        schedule: r.schedule.clone(),
                        expected: r.expected.clone(),
                        times: r.times.clone()?,
                        makespan: r.makespan?,
                    })
                })
                .collect(),
        }
    }
}

fn json_created(view: SessionView) -> Response {
    (StatusCode::CREATED, axum::Json(view)).into_response()
}

/// A request's body as text (413 over the limit, 400 when not UTF-8).
pub fn body_text(body: Result<Bytes, BytesRejection>) -> Result<String, ApiError> {
    let body = body.map_err(|e| {
        let status = e.status();
        if status == StatusCode::PAYLOAD_TOO_LARGE {
            ApiError::new(
                status,
                format!("the body is larger than {} bytes", crate::MAX_BODY),
            )
        } else {
            ApiError::new(status, e.body_text())
        }
    })?;
    String::from_utf8(body.to_vec())
        .map_err(|_| ApiError::new(StatusCode::BAD_REQUEST, "the body is not UTF-8 text"))
}

/// The id of a path (a malformed one names no session: 404).
pub fn session_id(text: &str) -> Result<i64, ApiError> {
    text.parse().map_err(|_| ApiError::no_session(text))
}

/// The session id of a route's `{id}` (a path that does not parse is 404).
pub fn path_session_id(path: Result<Path<String>, PathRejection>) -> Result<i64, ApiError> {
    let Path(id) = path.map_err(|e| ApiError::new(StatusCode::NOT_FOUND, e.body_text()))?;
    session_id(&id)
}

/// Creates a session: its round 1 is planned before the answer.
#[utoipa::path(post, path = "/api/sessions",
    request_body(content = CreateRequest, content_type = "application/json"),
    responses((status = 201, description = "The new session", body = SessionView), (status = 400, response = crate::ErrorBody), (status = 401, response = crate::ErrorBody), (status = 413, response = crate::ErrorBody), (status = 422, response = crate::ErrorBody)))]
pub(crate) async fn create_session(
    State(state): State<AppState>,
    headers: HeaderMap,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, ApiError> {
    authorize(&state.config, &headers)?;
    let text = body_text(body)?;
    // The request is not a versioned file: JSON syntax by the library (400,
    // with line and column), its shape by serde (422).
    let value = proficio::parse::parse_value(&text)?;
    let request: CreateRequest =
        serde_json::from_value(value).map_err(|e| unprocessable(format!("the request: {e}")))?;
    let view = blocking(move || {
        let stored = create(&state, request)?;
        let session = load(&stored)?;
        Ok(SessionView::of(&stored, &session))
    })
    .await?;
    Ok(json_created(view))
}

/// Every session.
#[utoipa::path(get, path = "/api/sessions",
    responses((status = 200, description = "Every session", body = Vec<SessionSummary>), (status = 401, response = crate::ErrorBody)))]
pub(crate) async fn list_sessions(State(state): State<AppState>) -> Result<Response, ApiError> {
    let list = blocking(move || Ok(state.store.list()?)).await?;
    let summaries: Vec<SessionSummary> = list.iter().map(SessionSummary::of).collect();
    Ok(axum::Json(summaries).into_response())
}

/// One session.
#[utoipa::path(get, path = "/api/sessions/{id}", params(("id" = i64, Path, description = "The session's id, from 1")),
    responses((status = 200, description = "The session", body = SessionView), (status = 401, response = crate::ErrorBody), (status = 404, response = crate::ErrorBody)))]
pub(crate) async fn get_session(
    State(state): State<AppState>,
    path: Result<Path<String>, PathRejection>,
) -> Result<Response, ApiError> {
    let id = path_session_id(path)?;
    let view = blocking(move || {
        let (stored, session) = fetch(&state, id)?;
        Ok(SessionView::of(&stored, &session))
    })
    .await?;
    Ok(axum::Json(view).into_response())
}

/// Records the open round's times and plans the next round. Only the open
/// round can be recorded; a stale or repeated submission is 409 and changes
/// nothing.
#[utoipa::path(post, path = "/api/sessions/{id}/rounds/{n}/times",
    params(("id" = i64, Path, description = "The session's id, from 1"), ("n" = u32, Path, description = "The round, from 1")),
    request_body(content = crate::schemas::Observations, content_type = "application/json",
        description = "A FORMAT.md observations file: one time per job of the round's schedule"),
    responses((status = 200, description = "The session, advanced", body = SessionView), (status = 400, response = crate::ErrorBody), (status = 401, response = crate::ErrorBody), (status = 404, response = crate::ErrorBody), (status = 409, response = crate::ErrorBody), (status = 413, response = crate::ErrorBody), (status = 422, response = crate::ErrorBody)))]
pub(crate) async fn record_times(
    State(state): State<AppState>,
    headers: HeaderMap,
    path: Result<Path<(String, String)>, PathRejection>,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, ApiError> {
    authorize(&state.config, &headers)?;
    let Path((id, round)) =
        path.map_err(|e| ApiError::new(StatusCode::NOT_FOUND, e.body_text()))?;
    let id = session_id(&id)?;
    let round: u32 = round
        .parse()
        .map_err(|_| ApiError::new(StatusCode::NOT_FOUND, format!("no round `{round}`")))?;
    let text = body_text(body)?;
    let times: ObservationsFile = proficio::parse::from_text(&text)?;
    let view = blocking(move || {
        let (stored, session) = record(&state, id, round, &times)?;
        Ok(SessionView::of(&stored, &session))
    })
    .await?;
    Ok(axum::Json(view).into_response())
}

/// The label of a session in the study CSV: its id, and its name if it has one.
pub fn study_label(stored: &StoredSession) -> String {
    if stored.name.is_empty() {
        stored.id.to_string()
    } else {
        format!("{} {}", stored.id, stored.name)
    }
}

fn csv(text: String, file: &str) -> Response {
    (
        [
            (header::CONTENT_TYPE, "text/csv; charset=utf-8".to_string()),
            (
                header::CONTENT_DISPOSITION,
                format!("attachment; filename=\"{file}\""),
            ),
        ],
        text,
    )
        .into_response()
}

/// The session's recorded rounds as a study CSV (FORMAT.md, "Study file").
#[utoipa::path(get, path = "/api/sessions/{id}/export.csv", params(("id" = i64, Path, description = "The session's id, from 1")),
    responses((status = 200, description = "The study CSV", content_type = "text/csv", body = String), (status = 401, response = crate::ErrorBody), (status = 404, response = crate::ErrorBody)))]
pub(crate) async fn export_session(
    State(state): State<AppState>,
    path: Result<Path<String>, PathRejection>,
) -> Result<Response, ApiError> {
    let id = path_session_id(path)?;
    let text = blocking(move || {
        let (stored, session) = fetch(&state, id)?;
        let rows = study_rows(&session, &study_label(&stored));
        Ok(proficio::study::write_study_csv(&rows))
    })
    .await?;
    Ok(csv(text, &format!("session-{id}.csv")))
}

/// Every session's recorded rounds as one study CSV.
#[utoipa::path(get, path = "/api/export.csv",
    responses((status = 200, description = "The study CSV", content_type = "text/csv", body = String), (status = 401, response = crate::ErrorBody)))]
pub(crate) async fn export_all(State(state): State<AppState>) -> Result<Response, ApiError> {
    let text = blocking(move || {
        let mut rows = Vec::new();
        for stored in state.store.list()? {
            rows.extend(study_rows(&load(&stored)?, &study_label(&stored)));
        }
        Ok(proficio::study::write_study_csv(&rows))
    })
    .await?;
    Ok(csv(text, "sessions.csv"))
}

/// The body of `POST /api/sessions/{id}/survey`: one person's answers.
#[derive(Clone, Debug, Deserialize, utoipa::ToSchema)]
#[serde(deny_unknown_fields)]
pub struct SurveyRequest {
    /// The person (a human agent of the session's problem).
    pub person: String,
    /// The eighteen answers in item order, each 1 to 7 (checked by
    /// [`Answers::new`], whose messages name the item).
    #[schema(value_type = Vec<crate::schemas::Answer>, min_items = 18, max_items = 18)]
    pub answers: Vec<serde_json::Value>,
}

/// A stored questionnaire as the API shows it.
#[derive(Clone, Debug, Serialize, utoipa::ToSchema)]
pub struct SurveyView {
    /// The session.
    pub session: i64,
    /// The person.
    pub person: String,
    /// The answers, in item order.
    #[schema(value_type = Vec<crate::schemas::Answer>)]
    pub answers: Answers,
    /// The three scale scores.
    #[schema(value_type = crate::schemas::Scores)]
    pub scores: Scores,
}

impl SurveyView {
    /// The view of a stored questionnaire (answers the store cannot give
    /// back whole are a server error, not the client's).
    pub fn of(stored: &StoredSurvey) -> Result<SurveyView, ApiError> {
        let answers: Answers = serde_json::from_str(&stored.answers).map_err(|e| {
            ApiError::new(
                StatusCode::INTERNAL_SERVER_ERROR,
                format!(
                    "stored answers of `{}` in session {} are unreadable: {e}",
                    stored.person, stored.session
                ),
            )
        })?;
        Ok(SurveyView {
            session: stored.session,
            person: stored.person.clone(),
            scores: score(&answers),
            answers,
        })
    }
}

/// The people of a session: its problem's human agents, in file order.
pub fn people(session: &Session) -> Vec<String> {
    session
        .file()
        .template
        .people()
        .into_iter()
        .map(str::to_string)
        .collect()
}

/// Checks and stores one person's questionnaire in session `id`: only once
/// the session is finished, only for its people, once per person. Blocking.
pub fn submit_survey(
    state: &AppState,
    id: i64,
    request: SurveyRequest,
) -> Result<SurveyView, ApiError> {
    let (_, session) = fetch(state, id)?;
    if !session.is_finished() {
        return Err(ApiError::new(
            StatusCode::CONFLICT,
            format!(
                "the questionnaire comes after the last round: round {} of {} is open",
                session.round(),
                session.rounds()
            ),
        ));
    }
    let people = people(&session);
    if !people.contains(&request.person) {
        return Err(unprocessable(format!(
            "person: `{}` is not a person of this session (its people: {})",
            request.person,
            people.join(", ")
        )));
    }
    let raw = request
        .answers
        .iter()
        .enumerate()
        .map(|(i, v)| {
            v.as_i64().ok_or_else(|| {
                unprocessable(format!(
                    "answers[{i}] (item {}): {v} is not a whole number from 1 to 7",
                    i + 1
                ))
                .about_answer(i)
            })
        })
        .collect::<Result<Vec<i64>, _>>()?;
    let answers = Answers::new(raw).map_err(|e| {
        let error = unprocessable(e.to_string());
        match e {
            proficio::survey::SurveyError::Range { index, .. } => error.about_answer(index),
            proficio::survey::SurveyError::Count(_) => error,
        }
    })?;
    let json = serde_json::to_string(&answers).expect("answers serialise");
    match state.store.add_survey(id, &request.person, &json)? {
        SurveyAdded::Done => Ok(SurveyView {
            session: id,
            person: request.person,
            scores: score(&answers),
            answers,
        }),
        SurveyAdded::Exists => Err(ApiError::new(
            StatusCode::CONFLICT,
            format!(
                "`{}` has already answered the questionnaire of session {id}",
                request.person
            ),
        )),
        SurveyAdded::NotFound => Err(ApiError::no_session(id)),
    }
}

/// Stores one person's post-session questionnaire: once the last round is
/// recorded, once per person.
#[utoipa::path(post, path = "/api/sessions/{id}/survey", params(("id" = i64, Path, description = "The session's id, from 1")),
    request_body(content = SurveyRequest, content_type = "application/json"),
    responses((status = 201, description = "Stored, with the scale scores", body = SurveyView), (status = 400, response = crate::ErrorBody), (status = 401, response = crate::ErrorBody), (status = 404, response = crate::ErrorBody), (status = 409, response = crate::ErrorBody), (status = 413, response = crate::ErrorBody), (status = 422, response = crate::ErrorBody)))]
pub(crate) async fn submit_survey_json(
    State(state): State<AppState>,
    headers: HeaderMap,
    path: Result<Path<String>, PathRejection>,
    body: Result<Bytes, BytesRejection>,
) -> Result<Response, ApiError> {
    authorize(&state.config, &headers)?;
    let id = path_session_id(path)?;
    let text = body_text(body)?;
    let value = proficio::parse::parse_value(&text)?;
    let request: SurveyRequest =
        serde_json::from_value(value).map_err(|e| unprocessable(format!("the request: {e}")))?;
    let view = blocking(move || submit_survey(&state, id, request)).await?;
    Ok((StatusCode::CREATED, axum::Json(view)).into_response())
}

/// The questionnaires of session `id` (404 when there is no such session).
/// Blocking.
pub fn session_surveys(state: &AppState, id: i64) -> Result<Vec<SurveyView>, ApiError> {
    if state.store.get(id)?.is_none() {
        return Err(ApiError::no_session(id));
    }
    state
        .store
        .surveys(Some(id))?
        .iter()
        .map(SurveyView::of)
        .collect()
}

/// The session's questionnaires.
#[utoipa::path(get, path = "/api/sessions/{id}/survey", params(("id" = i64, Path, description = "The session's id, from 1")),
    responses((status = 200, description = "Every stored questionnaire of the session", body = Vec<SurveyView>), (status = 401, response = crate::ErrorBody), (status = 404, response = crate::ErrorBody)))]
pub(crate) async fn list_surveys(
    State(state): State<AppState>,
    path: Result<Path<String>, PathRejection>,
) -> Result<Response, ApiError> {
    let id = path_session_id(path)?;
    let views = blocking(move || session_surveys(&state, id)).await?;
    Ok(axum::Json(views).into_response())
}

/// The survey export's rows for `surveys`, labelled and with the strategy
/// of their sessions as in the study export.
fn survey_rows(
    sessions: &[StoredSession],
    surveys: &[StoredSurvey],
) -> Result<Vec<SurveyRow>, ApiError> {
    surveys
        .iter()
        .map(|stored| {
            let view = SurveyView::of(stored)?;
            let session = sessions
                .iter()
                .find(|s| s.id == stored.session)
                .ok_or_else(|| ApiError::no_session(stored.session))?;
            Ok(SurveyRow {
                session: study_label(session),
                strategy: session.strategy.clone(),
                person: view.person,
                answers: view.answers,
            })
        })
        .collect()
}

/// The session's questionnaires as CSV: session, strategy, person, fluency,
/// trust, difficulty, q1 to q18.
#[utoipa::path(get, path = "/api/sessions/{id}/survey.csv", params(("id" = i64, Path, description = "The session's id, from 1")),
    responses((status = 200, description = "The questionnaire CSV", content_type = "text/csv", body = String), (status = 401, response = crate::ErrorBody), (status = 404, response = crate::ErrorBody)))]
pub(crate) async fn export_session_surveys(
    State(state): State<AppState>,
    path: Result<Path<String>, PathRejection>,
) -> Result<Response, ApiError> {
    let id = path_session_id(path)?;
    let text = blocking(move || {
        let stored = state
            .store
            .get(id)?
            .ok_or_else(|| ApiError::no_session(id))?;
        let surveys = state.store.surveys(Some(id))?;
        Ok(write_survey_csv(&survey_rows(&[stored], &surveys)?))
    })
    .await?;
    Ok(csv(text, &format!("session-{id}-survey.csv")))
}

/// Every session's questionnaires as one CSV.
#[utoipa::path(get, path = "/api/survey.csv",
    responses((status = 200, description = "The questionnaire CSV", content_type = "text/csv", body = String), (status = 401, response = crate::ErrorBody)))]
pub(crate) async fn export_all_surveys(
    State(state): State<AppState>,
) -> Result<Response, ApiError> {
    let text = blocking(move || {
        let sessions = state.store.list()?;
        let surveys = state.store.surveys(None)?;
        Ok(write_survey_csv(&survey_rows(&sessions, &surveys)?))
    })
    .await?;
    Ok(csv(text, "survey.csv"))
}
