//! Server-rendered pages: the session list with a create form, and a round
//! page with the announcement, the schedule as an SVG Gantt chart and a form
//! of one seconds field per job, and a summary page ([`summary`]) with the
//! makespan by round, each person's learning curves and the questionnaire.
//! Pages are maud templates, which escape every value they are given; the
//! only markup let through as it is is the charts' SVG (drawn, and escaped,
//! by `proficio_lab::chart`) and the style sheet.

pub mod live;
pub mod login;
pub mod summary;

/// The charts, drawn by the lab's chart module (the console's own line
/// charts moved there); kept under their old path.
pub use proficio_lab::chart as plot;
/// The colour of a label on a bar (black or white), as the Gantt chart picks it.
pub use proficio_lab::chart::label_ink;

use axum::Router;
use axum::extract::rejection::PathRejection;
use axum::extract::{Form, Multipart, Path, State};
use axum::http::StatusCode;
use axum::response::{IntoResponse, Redirect, Response};
use axum::routing::{get, post};
use maud::{DOCTYPE, Markup, PreEscaped, html};
use proficio::format::{FORMAT_VERSION, ObservationEntry, ObservationsFile};
use proficio::online::session::match_times;
use proficio::online::{Session, Strategy};
use proficio::{InputError, Plan};
use proficio_lab::chart::{Bar, Gantt, Lane};

use crate::api::{self, CreateRequest, SessionSummary, session_id};
use crate::auth::{Signed, check_form};
use crate::store::StoredSession;
use crate::{ApiError, AppState, blocking};

/// The bundled LEGO cell, offered by the create form.
pub use proficio::bundled::LEGO_CELL;

/// The pages' routes.
pub fn routes() -> Router<AppState> {
    Router::new()
        .route("/", get(index))
        .route("/sessions", post(create_form))
        .route("/sessions/{id}", get(session_page))
        .route("/sessions/{id}/rounds/{n}", post(record_form))
        .route("/sessions/{id}/summary", get(summary::summary_page))
        .route("/sessions/{id}/survey", post(summary::survey_form_post))
        .merge(login::routes())
}

/// A field's message without the library's place: beside the field the
/// place is the field itself, and `observations[6].duration` means nothing
/// to an operator.
fn field_message(message: &str) -> &str {
    match message.split_once(": ") {
        Some((place, rest)) if place.starts_with("observations[") => rest,
        _ => message,
    }
}

const STYLE: &str = "body{font-family:system-ui,sans-serif;margin:1.5rem;max-width:70rem}\
table{border-collapse:collapse}td,th{padding:.3rem .6rem;border-bottom:1px solid #ccc;text-align:left}\
label{display:block;margin:.5rem 0}input,select,button{font-size:1.1rem;padding:.3rem}\
.error{color:#b00020;margin-left:.5rem}.times label{white-space:nowrap}.announcement{font-size:1.3rem;font-style:italic}\
svg{max-width:100%;height:auto}.signout{float:right}";

/// A page of the console: its title and body, with the shared style sheet.
pub(crate) fn page(title: &str, body: Markup) -> Markup {
    styled_page(title, "", body)
}

/// A page with `extra` style rules after the shared ones (for rules only one
/// page needs).
fn styled_page(title: &str, extra: &'static str, body: Markup) -> Markup {
    html! {
        (DOCTYPE)
        html lang="en" {
            head {
                meta charset="utf-8";
                meta name="viewport" content="width=device-width, initial-scale=1";
                title { (title) }
                style { (PreEscaped(STYLE)) (PreEscaped(extra)) }
            }
            body { (body) }
        }
    }
}

/// An SVG chart of `proficio_lab::chart`, which escapes its own text.
fn chart(svg: String) -> PreEscaped<String> {
    PreEscaped(svg)
}

fn error_page(error: ApiError) -> Response {
    let body = html! {
        h1 { "Error" }
        p.error { (error.message) }
        p { a href="/" { "Sessions" } }
    };
    (error.status, page("Error", body)).into_response()
}

fn index_html(
    state: &AppState,
    signed: &Signed,
    sessions: &[StoredSession],
    message: Option<&str>,
) -> Markup {
    let body = html! {
        @if state.config.token.is_some() {
            form.signout method="post" action="/logout" {
                (signed.field())
                button type="submit" { "Sign out" }
            }
        }
        h1 { "proficio sessions" }
        @if sessions.is_empty() {
            p { "No sessions yet." }
        } @else {
            table {
                tr { th { "id" } th { "name" } th { "strategy" } th { "round" } th {} }
                @for stored in sessions {
                    @let s = SessionSummary::of(stored);
                    tr {
                        td { (s.id) }
                        td { (s.name) }
                        td { (s.strategy) @if s.drawn { " (drawn)" } }
                        td {
                            @if s.finished {
                                "finished (" (s.rounds) " rounds)"
                            } @else {
                                (s.round) " of " (s.rounds)
                            }
                        }
                        td {
                            a href={ "/sessions/" (s.id) } { "open" }
                            " · "
                            a href={ "/sessions/" (s.id) "/summary" } { "summary" }
                        }
                    }
                }
            }
        }
        p { a href="/api/export.csv" { "Export every session (study CSV)" } }
        h2 { "New session" }
        @if let Some(message) = message {
            p.error { (message) }
        }
        form method="post" action="/sessions" enctype="multipart/form-data" {
            label { "Name " input name="name" maxlength=(api::MAX_NAME); }
            label {
                "Problem "
                select name="source" {
                    option value="lego" { "the bundled LEGO cell" }
                    option value="upload" { "the uploaded file" }
                }
                input type="file" name="problem" accept=".json,application/json";
            }
            (people_field())
            label {
                "Strategy "
                select name="strategy" {
                    option { "random" }
                    @for strategy in Strategy::ALL {
                        option { (strategy.as_str()) }
                    }
                }
            }
            label {
                "Rounds "
                input type="number" name="rounds" value="5" min="1" max=(crate::MAX_ROUNDS);
            }
            (signed.field())
            button type="submit" { "Create" }
        }
    };
    page("proficio sessions", body)
}

/// The create form's field for the people's names: one list, comma-separated,
/// in the order of the problem's people, so that it serves the bundled cell
/// and any uploaded problem alike.
fn people_field() -> Markup {
    let lego: Vec<String> = serde_json::from_str::<proficio::format::ProblemFile>(LEGO_CELL)
        .map(|p| p.people().iter().map(|s| s.to_string()).collect())
        .unwrap_or_default();
    html! {
        label {
            "The people's names "
            input name="people" size="30" placeholder=(lego.join(", "));
            " "
            small {
                "comma-separated, in the order of the problem's people (the LEGO cell's are "
                (lego.join(" and "))
                "); empty keeps the problem's names"
            }
        }
    }
}

/// The names of the create form's `people` field: empty for a blank field,
/// else each comma-separated name trimmed (the library checks them).
fn people_names(field: &str) -> Vec<String> {
    if field.trim().is_empty() {
        Vec::new()
    } else {
        field.split(',').map(|n| n.trim().to_string()).collect()
    }
}

async fn index(State(state): State<AppState>, signed: Signed) -> Response {
    let listed = {
        let state = state.clone();
        blocking(move || Ok(state.store.list()?)).await
    };
    match listed {
        Ok(sessions) => index_html(&state, &signed, &sessions, None).into_response(),
        Err(e) => error_page(e),
    }
}

async fn create_form(
    State(state): State<AppState>,
    signed: Signed,
    multipart: Multipart,
) -> Response {
    match create_from_form(&state, &signed, multipart).await {
        Ok(id) => Redirect::to(&format!("/sessions/{id}")).into_response(),
        Err(error) if error.status.is_client_error() => {
            let state2 = state.clone();
            let sessions = blocking(move || Ok(state2.store.list()?))
                .await
                .unwrap_or_default();
            (
                error.status,
                index_html(&state, &signed, &sessions, Some(&error.message)),
            )
                .into_response()
        }
        Err(error) => error_page(error),
    }
}

async fn create_from_form(
    state: &AppState,
    signed: &Signed,
    mut multipart: Multipart,
) -> Result<i64, ApiError> {
    let bad =
        |e: axum::extract::multipart::MultipartError| ApiError::new(e.status(), e.body_text());
    let mut people = String::new();
    let (mut name, mut source, mut strategy, mut rounds, mut csrf) = (
        String::new(),
        String::from("lego"),
        String::new(),
        String::from("5"),
        None,
    );
    let mut upload = String::new();
    while let Some(field) = multipart.next_field().await.map_err(bad)? {
        let field_name = field.name().unwrap_or_default().to_string();
        let value = field.text().await.map_err(bad)?;
        match field_name.as_str() {
            "name" => name = value,
            "source" => source = value,
            "strategy" => strategy = value,
            "rounds" => rounds = value,
            "csrf" => csrf = Some(value),
            "problem" => upload = value,
            "people" => people = value,
            _ => {}
        }
    }
    check_form(state, signed, csrf.as_deref())?;
    let text = match source.as_str() {
        "upload" if upload.trim().is_empty() => {
            return Err(ApiError::new(
                StatusCode::UNPROCESSABLE_ENTITY,
                "problem: choose a problem file to upload",
            ));
        }
        "upload" => upload,
        _ => LEGO_CELL.to_string(),
    };
    let problem = proficio::parse::parse_value(&text)
        .map_err(|e| ApiError::new(StatusCode::UNPROCESSABLE_ENTITY, format!("problem: {e}")))?;
    let rounds: u32 = rounds.trim().parse().map_err(|_| {
        ApiError::new(
            StatusCode::UNPROCESSABLE_ENTITY,
            format!("rounds: `{rounds}` is not a whole number"),
        )
    })?;
    let request = CreateRequest {
        problem,
        strategy,
        rounds,
        name,
        people: people_names(&people),
        generations: None,
        seed: None,
    };
    let state = state.clone();
    blocking(move || Ok(api::create(&state, request)?.id)).await
}

/// One job of the open round's form, in the schedule's order.
struct FormJob {
    agent: String,
    task: String,
    job: String,
}

fn form_jobs(session: &Session) -> Vec<FormJob> {
    let problem = session.problem();
    let Some(schedule) = session.schedule_of(session.round()) else {
        return Vec::new();
    };
    let mut jobs = Vec::new();
    for (a, list) in schedule.lists().iter().enumerate() {
        for &j in list {
            let job = problem.job(j);
            jobs.push(FormJob {
                agent: problem.agents()[a].name.clone(),
                task: problem.task(job.task).name.clone(),
                job: job.name.clone(),
            });
        }
    }
    jobs
}

/// The schedule of the session's current round as an SVG Gantt chart: one
/// lane per agent, each job at its expected start and finish (from
/// [`Plan::expected_timing`]), coloured by task.
pub fn gantt_svg(session: &Session) -> String {
    let problem = session.problem();
    let Some(schedule) = session.schedule_of(session.round()) else {
        return String::new();
    };
    let timing = Plan::new(problem, &schedule).expected_timing();
    let lanes = schedule
        .lists()
        .iter()
        .enumerate()
        .map(|(a, list)| Lane {
            name: problem.agents()[a].name.clone(),
            bars: list
                .iter()
                .map(|&j| {
                    let (start, finish) = (timing.start[j.index()], timing.finish[j.index()]);
                    let job = problem.job(j);
                    Bar {
                        start,
                        finish,
                        label: job.name.clone(),
                        colour: plot::colour(job.task.index()),
                        tooltip: format!("{}: {start:.0} s to {finish:.0} s", job.name),
                    }
                })
                .collect(),
        })
        .collect();
    Gantt {
        title: format!("schedule of round {}", session.round()),
        lanes,
        horizon: timing.makespan.max(1.0),
        unit: "s".into(),
        width: 900.0,
    }
    .svg()
}

fn session_html(
    signed: &Signed,
    stored: &StoredSession,
    session: &Session,
    values: &[String],
    field_errors: &[Option<String>],
    message: Option<&str>,
) -> Markup {
    let summary = SessionSummary::of(stored);
    let title = if stored.name.is_empty() {
        format!("Session {}", stored.id)
    } else {
        format!("Session {}: {}", stored.id, stored.name)
    };
    let id = stored.id;
    let finished: Vec<_> = session
        .history()
        .iter()
        .filter_map(|r| Some((r, r.makespan?)))
        .collect();
    let body = html! {
        p {
            a href="/" { "Sessions" }
            " · "
            a href={ "/sessions/" (id) "/summary" } { "Summary" }
            " · "
            a href={ "/sessions/" (id) "/live" } { "Live round" }
        }
        h1 { (title) }
        p {
            "Strategy " (summary.strategy) @if summary.drawn { " (drawn)" } ", " (summary.rounds) " rounds. "
            a href={ "/api/sessions/" (id) "/export.csv" } { "Export (study CSV)" }
        }
        @if let Some(message) = message {
            p.error { (message) }
        }
        @match session.current() {
            Some(open) => {
                h2 { "Round " (open.round) " of " (summary.rounds) }
                p.announcement { (open.announcement) }
                (moved_paragraph(&open.explored_moves()))
                p { "Expected makespan " (format!("{:.0}", open.expected.makespan)) " s." }
                (chart(gantt_svg(session)))
                (times_form(signed, id, open.round, session, values, field_errors))
            }
            None => {
                h2 { "The session is finished." }
                p.announcement {
                    a href={ "/sessions/" (id) "/summary" } { "The summary and the questionnaire" }
                }
            }
        }
        @if !finished.is_empty() {
            h2 { "Rounds" }
            table {
                tr {
                    th { "round" } th { "makespan (s)" } th { "expected (s)" } th { "moved by exploring" }
                }
                @for (round, makespan) in &finished {
                    @let moves = round.explored_moves();
                    tr {
                        td { (round.round) }
                        td { (format!("{makespan:.1}")) }
                        td { (format!("{:.1}", round.expected.makespan)) }
                        td {
                            @if moves.is_empty() {
                                "none"
                            }
                            @for (i, (job, agent)) in moves.iter().enumerate() {
                                @if i > 0 { ", " }
                                (job) " to " (agent)
                            }
                        }
                    }
                }
            }
        }
    };
    page(&title, body)
}

/// The open round's form: one seconds field per job in the schedule's
/// order, each with what came back wrong beside it, and a line at the top
/// when something did.
fn times_form(
    signed: &Signed,
    id: i64,
    round: u32,
    session: &Session,
    values: &[String],
    field_errors: &[Option<String>],
) -> Markup {
    let bad: Vec<usize> = (0..field_errors.len())
        .filter(|&i| field_errors[i].is_some())
        .collect();
    html! {
        @if let Some(&first) = bad.first() {
            // The page comes back at its top; say so there, with a link to
            // the first field to fix.
            p.error role="alert" {
                "Nothing was recorded: " (bad.len())
                @if bad.len() == 1 { " time needs" } @else { " times need" }
                " fixing. "
                a href={ "#t" (first) } { "Go to the first" }
                "."
            }
        }
        h3 { "Times (seconds)" }
        form method="post" action={ "/sessions/" (id) "/rounds/" (round) } {
            table.times {
                tr { th { "agent" } th { "job" } th { "seconds" } }
                @for (i, job) in form_jobs(session).iter().enumerate() {
                    @let field = format!("t{i}");
                    tr {
                        td { (job.agent) }
                        td { label for=(field) { (job.job) " (" (job.task) ")" } }
                        td {
                            input id=(field) name=(field) inputmode="decimal" required
                                value=(values.get(i).map_or("", String::as_str));
                            @if let Some(error) = field_errors.get(i).and_then(Option::as_deref) {
                                span.error { (field_message(error)) }
                            }
                        }
                    }
                }
            }
            (signed.field())
            button type="submit" { "Record round " (round) }
        }
    }
}

/// The round page's line on what exploring moved: the jobs given to another
/// agent than the exploiting schedule would, each with that agent (nothing
/// when the round exploits).
fn moved_paragraph(moves: &[(String, String)]) -> Markup {
    html! {
        @if !moves.is_empty() {
            p.moved {
                "Moved by exploring: "
                @for (i, (job, agent)) in moves.iter().enumerate() {
                    @if i > 0 { ", " }
                    b { (job) } " to " (agent)
                }
                "."
            }
        }
    }
}

fn load_by_path(path: Result<Path<String>, PathRejection>) -> Result<i64, ApiError> {
    api::path_session_id(path)
}

async fn session_page(
    State(state): State<AppState>,
    signed: Signed,
    path: Result<Path<String>, PathRejection>,
) -> Response {
    let id = match load_by_path(path) {
        Ok(id) => id,
        Err(e) => return error_page(e),
    };
    let state2 = state.clone();
    let loaded = blocking(move || api::fetch(&state2, id)).await;
    match loaded {
        Ok((stored, session)) => {
            session_html(&signed, &stored, &session, &[], &[], None).into_response()
        }
        Err(e) => error_page(e),
    }
}

/// The entry index of a library error's place (`observations[i]...`).
fn entry_of(error: &InputError) -> Option<usize> {
    let text = error.to_string();
    let rest = text.strip_prefix("observations[")?;
    rest[..rest.find(']')?].parse().ok()
}

async fn record_form(
    State(state): State<AppState>,
    signed: Signed,
    path: Result<Path<(String, String)>, PathRejection>,
    Form(fields): Form<Vec<(String, String)>>,
) -> Response {
    let Ok(Path((id, round))) = path else {
        return error_page(ApiError::new(StatusCode::NOT_FOUND, "no such page"));
    };
    let (Ok(id), Ok(round)) = (session_id(&id), round.parse::<u32>()) else {
        return error_page(ApiError::new(StatusCode::NOT_FOUND, "no such page"));
    };
    let csrf = fields
        .iter()
        .find(|(k, _)| k == "csrf")
        .map(|(_, v)| v.as_str());
    if let Err(e) = check_form(&state, &signed, csrf) {
        return error_page(e);
    }
    let state2 = state.clone();
    let outcome = blocking(move || {
        let (stored, session) = api::fetch(&state2, id)?;
        let jobs = form_jobs(&session);
        let values: Vec<String> = (0..jobs.len())
            .map(|i| {
                let key = format!("t{i}");
                fields
                    .iter()
                    .find(|(k, _)| *k == key)
                    .map(|(_, v)| v.trim().to_string())
                    .unwrap_or_default()
            })
            .collect();
        // Each field must be a number before the library sees the round; the
        // library's own checks (positive, finite, ...) come back by entry.
        let mut errors: Vec<Option<String>> = values
            .iter()
            .map(|v| match v.parse::<f64>() {
                _ if v.is_empty() => Some("a time is needed".to_string()),
                Ok(_) => None,
                Err(_) => Some(format!("`{v}` is not a number of seconds")),
            })
            .collect();
        if errors.iter().any(Option::is_some) {
            return Ok(Err((
                stored,
                session,
                values,
                errors,
                None,
                StatusCode::UNPROCESSABLE_ENTITY,
            )));
        }
        let times = ObservationsFile {
            version: FORMAT_VERSION,
            round: Some(round),
            observations: jobs
                .iter()
                .zip(&values)
                .map(|(job, v)| ObservationEntry {
                    agent: job.agent.clone(),
                    task: job.task.clone(),
                    duration: v.parse().unwrap_or(f64::NAN),
                    job: Some(job.job.clone()),
                    finish: None,
                })
                .collect(),
        };
        // The library's check of the times, to put its message beside the field.
        if let Some(schedule) = session.schedule_of(round)
            && let Err(input_error) = match_times(session.problem(), &schedule, &times)
            && let Some(i) = entry_of(&input_error).filter(|&i| i < errors.len())
        {
            errors[i] = Some(input_error.to_string());
            return Ok(Err((
                stored,
                session,
                values,
                errors,
                None,
                StatusCode::UNPROCESSABLE_ENTITY,
            )));
        }
        match api::record(&state2, id, round, &times) {
            Ok((_, recorded)) => Ok(Ok(recorded.is_finished())),
            Err(e) if e.status.is_client_error() => Ok(Err((
                stored,
                session,
                values,
                errors,
                Some(e.message),
                e.status,
            ))),
            Err(e) => Err(e),
        }
    })
    .await;
    match outcome {
        // The last round leads to the summary, where the questionnaire is.
        Ok(Ok(true)) => Redirect::to(&format!("/sessions/{id}/summary")).into_response(),
        Ok(Ok(false)) => Redirect::to(&format!("/sessions/{id}")).into_response(),
        Ok(Err((stored, session, values, errors, message, status))) => (
            status,
            session_html(
                &signed,
                &stored,
                &session,
                &values,
                &errors,
                message.as_deref(),
            ),
        )
            .into_response(),
        Err(e) => error_page(e),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fields_message_loses_only_the_librarys_place() {
        assert_eq!(
            field_message("observations[6].duration: -5 is out of range: a duration must be > 0"),
            "-5 is out of range: a duration must be > 0"
        );
        assert_eq!(field_message("a time is needed"), "a time is needed");
        assert_eq!(field_message("round: not open"), "round: not open");
    }
}
