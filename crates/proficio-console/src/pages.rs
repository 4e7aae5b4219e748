//! Server-rendered pages: the session list with a create form, and a round
//! page with the announcement, the schedule as an SVG Gantt chart and a form
//! of one seconds field per job, and a summary page ([`summary`]) with the
//! makespan by round, each person's learning curves and the questionnaire.
//! Everything user-supplied goes through [`escape`].

pub mod live;
pub mod summary;

/// The charts, drawn by the lab's chart module (the console's own line
/// charts moved there); kept under their old path.
pub use proficio_lab::chart as plot;
/// Escapes text for HTML content and quoted attribute values: the chart
/// module's, so that pages and charts escape alike.
pub use proficio_lab::chart::escape;
/// The colour of a label on a bar (black or white), as the Gantt chart picks it.
pub use proficio_lab::chart::label_ink;

use std::fmt::Write as _;

use axum::Router;
use axum::extract::rejection::PathRejection;
use axum::extract::{Form, Multipart, Path, State};
use axum::http::StatusCode;
use axum::response::{Html, IntoResponse, Redirect, Response};
use axum::routing::{get, post};
use proficio::format::{FORMAT_VERSION, ObservationEntry, ObservationsFile};
use proficio::online::session::match_times;
use proficio::online::{Session, Strategy};
use proficio::{InputError, Plan};
use proficio_lab::chart::{Bar, Gantt, Lane};

use crate::api::{self, CreateRequest, SessionSummary, form_authorized, session_id};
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
svg{max-width:100%;height:auto}";

fn page(title: &str, body: &str) -> String {
    styled_page(title, "", body)
}

/// A page with `extra` style rules after the shared ones (for rules only one
/// page needs).
fn styled_page(title: &str, extra: &str, body: &str) -> String {
    format!(
        "<!doctype html><html lang=\"en\"><head><meta charset=\"utf-8\">\
         <meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\
         <title>{}</title><style>{STYLE}{extra}</style></head><body>{body}</body></html>",
        escape(title)
    )
}

fn token_field(state: &AppState) -> &'static str {
    if state.config.token.is_some() {
        "<label>Token <input type=\"password\" name=\"token\" autocomplete=\"current-password\"></label>"
    } else {
        ""
    }
}

fn error_page(error: ApiError) -> Response {
    let body = format!(
        "<h1>Error</h1><p class=\"error\">{}</p><p><a href=\"/\">Sessions</a></p>",
        escape(&error.message)
    );
    (error.status, Html(page("Error", &body))).into_response()
}

fn index_html(state: &AppState, sessions: &[StoredSession], message: Option<&str>) -> String {
    let mut body = String::from("<h1>proficio sessions</h1>");
    if sessions.is_empty() {
        body.push_str("<p>No sessions yet.</p>");
    } else {
        body.push_str(
            "<table><tr><th>id</th><th>name</th><th>strategy</th><th>round</th><th></th></tr>",
        );
        for stored in sessions {
            let s = SessionSummary::of(stored);
            let progress = if s.finished {
                format!("finished ({} rounds)", s.rounds)
            } else {
                format!("{} of {}", s.round, s.rounds)
            };
            let _ = write!(
                body,
                "<tr><td>{id}</td><td>{name}</td><td>{strategy}{drawn}</td><td>{progress}</td>\
                 <td><a href=\"/sessions/{id}\">open</a> · <a href=\"/sessions/{id}/summary\">summary</a></td></tr>",
                id = s.id,
                name = escape(&s.name),
                strategy = escape(&s.strategy),
                drawn = if s.drawn { " (drawn)" } else { "" },
            );
        }
        body.push_str("</table>");
    }
    body.push_str(
        "<p><a href=\"/api/export.csv\">Export every session (study CSV)</a></p><h2>New session</h2>",
    );
    if let Some(message) = message {
        let _ = write!(body, "<p class=\"error\">{}</p>", escape(message));
    }
    let strategies: String = Strategy::ALL
        .iter()
        .map(|s| format!("<option>{}</option>", s.as_str()))
        .collect();
    let _ = write!(
        body,
        "<form method=\"post\" action=\"/sessions\" enctype=\"multipart/form-data\">\
         <label>Name <input name=\"name\" maxlength=\"{max}\"></label>\
         <label>Problem <select name=\"source\"><option value=\"lego\">the bundled LEGO cell</option>\
         <option value=\"upload\">the uploaded file</option></select>\
         <input type=\"file\" name=\"problem\" accept=\".json,application/json\"></label>\
         {people}\
         <label>Strategy <select name=\"strategy\"><option>random</option>{strategies}</select></label>\
         <label>Rounds <input type=\"number\" name=\"rounds\" value=\"5\" min=\"1\" max=\"{rounds}\"></label>\
         {token}<button type=\"submit\">Create</button></form>",
        max = api::MAX_NAME,
        rounds = crate::MAX_ROUNDS,
        token = token_field(state),
        people = people_field(),
    );
    page("proficio sessions", &body)
}

/// The create form's field for the people's names: one list, comma-separated,
/// in the order of the problem's people, so that it serves the bundled cell
/// and any uploaded problem alike.
fn people_field() -> String {
    let lego: Vec<String> = serde_json::from_str::<proficio::format::ProblemFile>(LEGO_CELL)
        .map(|p| p.people().iter().map(|s| s.to_string()).collect())
        .unwrap_or_default();
    format!(
        "<label>The people's names <input name=\"people\" size=\"30\" placeholder=\"{}\"> \
         <small>comma-separated, in the order of the problem's people (the LEGO cell's are {}); \
         empty keeps the problem's names</small></label>",
        escape(&lego.join(", ")),
        escape(&lego.join(" and "))
    )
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

async fn index(State(state): State<AppState>) -> Response {
    let listed = {
        let state = state.clone();
        blocking(move || Ok(state.store.list()?)).await
    };
    match listed {
        Ok(sessions) => Html(index_html(&state, &sessions, None)).into_response(),
        Err(e) => error_page(e),
    }
}

async fn create_form(State(state): State<AppState>, multipart: Multipart) -> Response {
    match create_from_form(&state, multipart).await {
        Ok(id) => Redirect::to(&format!("/sessions/{id}")).into_response(),
        Err(error) if error.status.is_client_error() => {
            let state2 = state.clone();
            let sessions = blocking(move || Ok(state2.store.list()?))
                .await
                .unwrap_or_default();
            (
                error.status,
                Html(index_html(&state, &sessions, Some(&error.message))),
            )
                .into_response()
        }
        Err(error) => error_page(error),
    }
}

async fn create_from_form(state: &AppState, mut multipart: Multipart) -> Result<i64, ApiError> {
    let bad =
        |e: axum::extract::multipart::MultipartError| ApiError::new(e.status(), e.body_text());
    let mut people = String::new();
    let (mut name, mut source, mut strategy, mut rounds, mut token) = (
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
            "token" => token = Some(value),
            "problem" => upload = value,
            "people" => people = value,
            _ => {}
        }
    }
    form_authorized(&state.config, token.as_deref())?;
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
    state: &AppState,
    stored: &StoredSession,
    session: &Session,
    values: &[String],
    field_errors: &[Option<String>],
    message: Option<&str>,
) -> String {
    let summary = SessionSummary::of(stored);
    let title = if stored.name.is_empty() {
        format!("Session {}", stored.id)
    } else {
        format!("Session {}: {}", stored.id, stored.name)
    };
    let mut body = format!(
        "<p><a href=\"/\">Sessions</a> · <a href=\"/sessions/{id}/summary\">Summary</a> · \
         <a href=\"/sessions/{id}/live\">Live round</a></p>\
         <h1>{}</h1><p>Strategy {}{}, {} rounds. \
         <a href=\"/api/sessions/{id}/export.csv\">Export (study CSV)</a></p>",
        escape(&title),
        escape(&summary.strategy),
        if summary.drawn { " (drawn)" } else { "" },
        summary.rounds,
        id = stored.id,
    );
    if let Some(message) = message {
        let _ = write!(body, "<p class=\"error\">{}</p>", escape(message));
    }
    match session.current() {
        Some(open) => {
            let _ = write!(
                body,
                "<h2>Round {} of {}</h2><p class=\"announcement\">{}</p>{}\
                 <p>Expected makespan {:.0} s.</p>{}",
                open.round,
                summary.rounds,
                escape(&open.announcement),
                moved_paragraph(&open.explored_moves()),
                open.expected.makespan,
                gantt_svg(session)
            );
            let bad: Vec<usize> = (0..field_errors.len())
                .filter(|&i| field_errors[i].is_some())
                .collect();
            if let Some(&first) = bad.first() {
                // The page comes back at its top; say so there, with a link
                // to the first field to fix.
                let _ = write!(
                    body,
                    "<p class=\"error\" role=\"alert\">Nothing was recorded: {} {} fixing. \
                     <a href=\"#t{first}\">Go to the first</a>.</p>",
                    bad.len(),
                    if bad.len() == 1 {
                        "time needs"
                    } else {
                        "times need"
                    }
                );
            }
            let _ = write!(
                body,
                "<h3>Times (seconds)</h3><form method=\"post\" action=\"/sessions/{}/rounds/{}\"><table class=\"times\">\
                 <tr><th>agent</th><th>job</th><th>seconds</th></tr>",
                stored.id, open.round
            );
            for (i, job) in form_jobs(session).iter().enumerate() {
                let value = values.get(i).map_or("", String::as_str);
                let error = field_errors
                    .get(i)
                    .and_then(Option::as_deref)
                    .map(|e| format!("<span class=\"error\">{}</span>", escape(field_message(e))))
                    .unwrap_or_default();
                let _ = write!(
                    body,
                    "<tr><td>{agent}</td><td><label for=\"t{i}\">{job} ({task})</label></td>\
                     <td><input id=\"t{i}\" name=\"t{i}\" inputmode=\"decimal\" required value=\"{value}\">{error}</td></tr>",
                    agent = escape(&job.agent),
                    job = escape(&job.job),
                    task = escape(&job.task),
                    value = escape(value),
                );
            }
            let _ = write!(
                body,
                "</table>{}<button type=\"submit\">Record round {}</button></form>",
                token_field(state),
                open.round
            );
        }
        None => {
            let _ = write!(
                body,
                "<h2>The session is finished.</h2><p class=\"announcement\">\
                 <a href=\"/sessions/{}/summary\">The summary and the questionnaire</a></p>",
                stored.id
            );
        }
    }
    let finished: Vec<_> = session
        .history()
        .iter()
        .filter_map(|r| Some((r, r.makespan?)))
        .collect();
    if !finished.is_empty() {
        body.push_str(
            "<h2>Rounds</h2><table><tr><th>round</th><th>makespan (s)</th><th>expected (s)</th>\
             <th>moved by exploring</th></tr>",
        );
        for (round, makespan) in finished {
            let moved = round
                .explored_moves()
                .iter()
                .map(|(job, agent)| format!("{} to {}", escape(job), escape(agent)))
                .collect::<Vec<_>>()
                .join(", ");
            let _ = write!(
                body,
                "<tr><td>{}</td><td>{makespan:.1}</td><td>{:.1}</td><td>{}</td></tr>",
                round.round,
                round.expected.makespan,
                if moved.is_empty() {
                    "none".into()
                } else {
                    moved
                }
            );
        }
        body.push_str("</table>");
    }
    page(&title, &body)
}

/// The round page's line on what exploring moved: the jobs given to another
/// agent than the exploiting schedule would, each with that agent (nothing
/// when the round exploits).
fn moved_paragraph(moves: &[(String, String)]) -> String {
    if moves.is_empty() {
        return String::new();
    }
    let items: Vec<String> = moves
        .iter()
        .map(|(job, agent)| format!("<b>{}</b> to {}", escape(job), escape(agent)))
        .collect();
    format!(
        "<p class=\"moved\">Moved by exploring: {}.</p>",
        items.join(", ")
    )
}

fn load_by_path(path: Result<Path<String>, PathRejection>) -> Result<i64, ApiError> {
    api::path_session_id(path)
}

async fn session_page(
    State(state): State<AppState>,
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
            Html(session_html(&state, &stored, &session, &[], &[], None)).into_response()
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
    path: Result<Path<(String, String)>, PathRejection>,
    Form(fields): Form<Vec<(String, String)>>,
) -> Response {
    let Ok(Path((id, round))) = path else {
        return error_page(ApiError::new(StatusCode::NOT_FOUND, "no such page"));
    };
    let (Ok(id), Ok(round)) = (session_id(&id), round.parse::<u32>()) else {
        return error_page(ApiError::new(StatusCode::NOT_FOUND, "no such page"));
    };
    let token = fields
        .iter()
        .find(|(k, _)| k == "token")
        .map(|(_, v)| v.clone());
    if let Err(e) = form_authorized(&state.config, token.as_deref()) {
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
            Html(session_html(
                &state,
                &stored,
                &session,
                &values,
                &errors,
                message.as_deref(),
            )),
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
